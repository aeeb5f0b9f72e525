#!/usr/bin/env python3
"""Reads a sieveflow recording with Foxglove's own Python readers and decodes every message.

    pip install mcap mcap-protobuf-support
    python3 tools/check_mcap.py out/fig3.mcap [more.mcap ...]

For each file: the summary and footer must be there (a finished file), every message must
decode against the schema stored in the file (protobuf, dynamic), every message's own
timestamp must equal its log time (= simulation time), and each channel's count must match
the summary's statistics. Prints one line per channel; exits 1 on the first problem,
2 if the Python packages are missing (tests/record.rs then skips this check).
"""
import sys

try:
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory
except ImportError as e:  # pragma: no cover
    print(f"skip: {e}; pip install mcap mcap-protobuf-support", file=sys.stderr)
    sys.exit(2)


def stamp_ns(msg):
    """The message's own time: Timestamp fields, or the metrics' `t` [s]."""
    ts = getattr(msg, "timestamp", None)
    if ts is not None and msg.HasField("timestamp"):
        return ts.seconds * 1_000_000_000 + ts.nanos
    if hasattr(msg, "entities"):  # SceneUpdate: every entity carries the time
        stamps = {e.timestamp.seconds * 1_000_000_000 + e.timestamp.nanos for e in msg.entities}
        if len(stamps) != 1:
            raise ValueError(f"entities disagree on their timestamps: {sorted(stamps)}")
        return stamps.pop()
    if hasattr(msg, "t"):
        return round(msg.t * 1e9)
    return None


def check(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise ValueError("no summary section: the file was not finished")
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        if "sieveflow.case" not in meta:
            raise ValueError("no sieveflow.case metadata")
        counts, last = {}, {}
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            topic = channel.topic
            counts[topic] = counts.get(topic, 0) + 1
            s = stamp_ns(decoded)
            if s is not None and s != message.log_time:
                raise ValueError(f"{topic}: timestamp {s} ns != log time {message.log_time} ns")
            if message.log_time < last.get(topic, 0):
                raise ValueError(f"{topic}: log times go backwards")
            last[topic] = message.log_time
        for cid, n in summary.statistics.channel_message_counts.items():
            topic = summary.channels[cid].topic
            if counts.get(topic, 0) != n:
                raise ValueError(f"{topic}: {counts.get(topic, 0)} decoded, summary says {n}")
        run = meta.get("sieveflow.run", {})
        print(f"{path}: finished, status {run.get('status', '?')}, "
              f"sieveflow {meta['sieveflow.case'].get('sieveflow_version', '?')}")
        for cid, ch in sorted(summary.channels.items()):
            sch = summary.schemas[ch.schema_id]
            print(f"  {ch.topic:<24} {sch.name:<22} {counts.get(ch.topic, 0):>6} messages decoded, "
                  f"last at t = {last.get(ch.topic, 0) * 1e-9:.6f} s")


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 1
    for path in argv[1:]:
        try:
            check(path)
        except Exception as e:  # noqa: BLE001 - report any reader error as a failed check
            print(f"{path}: FAILED: {type(e).__name__}: {e}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
