//! Checkpoints (src/checkpoint.rs) through the binary: a run resumed from its checkpoint
//! writes the summary frames the uninterrupted run wrote, bit for bit, with rapier and
//! with the DEM, with feeds, and after SIGTERM; its recording starts at the checkpoint's
//! time; a damaged or foreign checkpoint is refused with exit code 2 and nothing written.

mod common;

use common::{assert_no_temp_files, read_mcap, scratch, sieveflow};
use serde_json::Value;
use sieveflow::record::sim_nanos;
use std::path::Path;
use std::process::Stdio;

fn summary(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap()
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The resumed run's summary equals the uninterrupted one's in every frame and in every
/// record of the run's end (serde_json reads f64 back exactly: `float_roundtrip`), except
/// the wall time; it says where it resumed.
fn assert_same_run(full: &Value, resumed: &Value, resumed_at: f64) {
    assert_eq!(resumed["resumed_at"].as_f64(), Some(resumed_at));
    let (a, b) = (
        full["frames"].as_array().unwrap(),
        resumed["frames"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len(), "frame count");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x, y, "frame {k} (t = {}) differs", x["t"]);
    }
    for key in [
        "status",
        "end_time",
        "steps",
        "particles",
        "retention",
        "filtration",
    ] {
        assert_eq!(full[key], resumed[key], "{key}");
    }
}

/// Resumes `checkpoint` in `dir` with `extra` flags into `resumed.json`, and returns the
/// summaries of the uninterrupted run (`full.json`) and of the resumed one.
fn resume(dir: &Path, checkpoint: &str, extra: &[&str]) -> (Value, Value) {
    let mut args = vec![
        "--resume",
        checkpoint,
        "--quiet",
        "--summary",
        "resumed.json",
    ];
    args.extend(extra);
    let o = sieveflow(dir, &args);
    assert!(o.status.success(), "{}", text(&o));
    (
        summary(&dir.join("full.json")),
        summary(&dir.join("resumed.json")),
    )
}

/// Runs `case` with `sets` to its end, writing a checkpoint every `every` seconds; resumes
/// the last checkpoint with one thread (the first run has the default pool) and checks
/// the two summaries and the resumed recording.
fn run_and_resume(dir: &Path, case: &str, sets: &[&str], every: f64) {
    let case = common::case_path(case);
    let mut args = vec![case.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let every = every.to_string();
    args.extend([
        "--quiet",
        "--out",
        "a/run.mcap",
        "--summary",
        "full.json",
        "--checkpoint-every",
        &every,
    ]);
    let o = sieveflow(dir, &args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        dir.join("a/run.ckpt").is_file(),
        "the checkpoint beside the recording"
    );
    let (full, resumed) = resume(dir, "a/run.ckpt", &["--threads", "1"]);
    let t = resumed["resumed_at"].as_f64().expect("resumed_at");
    let every: f64 = every.parse().unwrap();
    let end = full["end_time"].as_f64().unwrap();
    // the last checkpoint: the first step at or past the last multiple of the interval
    let last = ((end / every).ceil() - 1.0) * every;
    let last_tolerant = last * (1.0 - sieveflow::sim::PAUSE_TOLERANCE);
    assert!(
        t >= last_tolerant && t < end,
        "resumed at {t}, last multiple {last}"
    );
    assert_same_run(&full, &resumed, t);

    // The resumed recording: its own file, from the checkpoint's time to the end, with
    // the uninterrupted recording's frame times after it.
    let label = format!("{t:.6}");
    let label = label.trim_end_matches('0').trim_end_matches('.');
    let rec = read_mcap(&dir.join(format!("a/run.from-{label}s.mcap")));
    assert_eq!(rec.run()["status"], "completed");
    let stored: f64 = rec.metadata["sieveflow.case"]["resumed_at"]
        .parse()
        .unwrap();
    assert_eq!(stored, t);
    let times = |r: &common::Recording| -> Vec<u64> {
        r.topic(sieveflow::record::metrics::TOPIC)
            .iter()
            .map(|m| m.log_time)
            .collect()
    };
    let resumed_times = times(&rec);
    assert_eq!(resumed_times[0], sim_nanos(t), "starts at the checkpoint");
    let original = read_mcap(&dir.join("a/run.mcap"));
    let after: Vec<u64> = times(&original)
        .into_iter()
        .filter(|&n| n > sim_nanos(t))
        .collect();
    assert_eq!(resumed_times[1..], after[..]);
    assert_no_temp_files(&dir.join("a"));
}

#[test]
fn fig3_resumes_bit_for_bit_with_rapier() {
    run_and_resume(&scratch("fig3_rapier"), "fig3", &[], 0.25);
}

#[test]
fn fig3_resumes_bit_for_bit_with_the_dem() {
    run_and_resume(
        &scratch("fig3_dem"),
        "fig3",
        &["contact.model=\"dem\""],
        0.25,
    );
}

#[test]
fn fig3_resumes_bit_for_bit_with_free_slip_particles() {
    // the fluid's own face velocities, which only this mode keeps, are in the checkpoint
    run_and_resume(
        &scratch("fig3_free_slip"),
        "fig3",
        &["fluid.particle_surfaces=\"free-slip\"", "time.end=0.3"],
        0.15,
    );
}

#[test]
fn a_fed_filtration_run_resumes_bit_for_bit() {
    // feeds' random streams, the filter's records and particles leaving by the open side
    run_and_resume(&scratch("filter"), "filter_channel", &["time.end=1.5"], 0.7);
}

#[test]
fn sigterm_writes_a_checkpoint_and_the_resumed_run_ends_as_the_uninterrupted_one() {
    let dir = scratch("sigterm");
    let case = common::case_path("filter_channel");
    let case = case.to_str().unwrap();
    let sets = ["--set", "time.end=1.2", "--set", "contact.model=\"dem\""];
    let mut child = common::sieveflow_command()
        .current_dir(&dir)
        .args([
            case,
            "--quiet",
            "--out",
            "run.mcap",
            "--summary",
            "stopped.json",
        ])
        .args(sets)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Under way: the temporary recording has its first chunks (a chunk is 1 MiB).
    let tmp = dir.join(format!(".run.mcap.tmp-{}", child.id()));
    common::wait_for_recording(&mut child, &tmp, 1 << 20);
    common::send_signal(child.id(), "TERM");
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--resume run.ckpt"), "{stderr}");
    let stopped = summary(&dir.join("stopped.json"));
    assert_eq!(stopped["status"], "interrupted");
    let t = stopped["end_time"].as_f64().unwrap();
    assert!(t > 0.0 && t < 1.2, "stopped at {t}");

    let o = sieveflow(
        &dir,
        &[
            "--resume",
            "run.ckpt",
            "--quiet",
            "--summary",
            "resumed.json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let mut args = vec![
        case,
        "--quiet",
        "--out",
        "full.mcap",
        "--summary",
        "full.json",
    ];
    args.extend(sets);
    let o = sieveflow(&dir, &args);
    assert!(o.status.success(), "{}", text(&o));
    let (full, resumed) = (
        summary(&dir.join("full.json")),
        summary(&dir.join("resumed.json")),
    );
    assert_same_run(&full, &resumed, t);
    // the stopped run's frames are the first ones of the whole run
    let n = stopped["frames"].as_array().unwrap().len();
    assert_eq!(
        stopped["frames"].as_array().unwrap()[..],
        full["frames"].as_array().unwrap()[..n]
    );
    assert_no_temp_files(&dir);
}

/// A small valid checkpoint: the oscillator (no fluid) to 0.5 s, checkpointed at 0.25 s.
fn small_checkpoint(dir: &Path) -> Vec<u8> {
    let case = common::case_path("oscillator_c1");
    let o = sieveflow(
        dir,
        &[
            case.to_str().unwrap(),
            "--quiet",
            "--set",
            "time.end=0.5",
            "--out",
            "osc.mcap",
            "--summary",
            "full.json",
            "--checkpoint-every",
            "0.25",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    std::fs::read(dir.join("osc.ckpt")).unwrap()
}

#[test]
fn damaged_or_foreign_checkpoints_are_refused_with_exit_2_and_nothing_written() {
    let dir = scratch("refused");
    let good = small_checkpoint(&dir);
    // the good one resumes (a run without fluid)
    let (full, resumed) = resume(&dir, "osc.ckpt", &[]);
    assert_same_run(&full, &resumed, resumed["resumed_at"].as_f64().unwrap());

    let mut other_format = good.clone();
    other_format[8..12].copy_from_slice(&99u32.to_le_bytes());
    // another version of the program, the CRC made right again: its layout may differ
    let mut other_version = good.clone();
    let ours = format!("sieveflow {}", env!("CARGO_PKG_VERSION"));
    let at = other_version
        .windows(ours.len())
        .position(|w| w == ours.as_bytes())
        .expect("the program's name in the state");
    other_version[at + ours.len() - 1] ^= 0x01; // its last digit changed
    let header = 24;
    let crc = crc32fast::hash(&other_version[header..]);
    other_version[20..24].copy_from_slice(&crc.to_le_bytes());
    let mut corrupt = good.clone();
    let middle = good.len() / 2;
    corrupt[middle] ^= 0x10;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", good[..good.len() - 100].to_vec(), "truncated"),
        ("header only", good[..15].to_vec(), "truncated"),
        ("corrupt", corrupt, "corrupt"),
        ("other format", other_format, "format 99"),
        (
            "other version",
            other_version,
            "resumes only in the version that wrote it",
        ),
        (
            "not a checkpoint",
            b"case = 1\n".to_vec(),
            "not a sieveflow checkpoint",
        ),
        ("empty", Vec::new(), "not a sieveflow checkpoint"),
    ];
    for (what, bytes, says) in cases {
        let sub = dir.join(what.replace(' ', "_"));
        std::fs::create_dir_all(&sub).unwrap();
        std::fs::write(sub.join("x.ckpt"), bytes).unwrap();
        let o = sieveflow(&sub, &["--resume", "x.ckpt", "--summary", "s.json"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", text(&o));
        assert!(
            err.contains("x.ckpt") && err.contains(says),
            "{what}: {err}"
        );
        let files: Vec<_> = std::fs::read_dir(&sub)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(files, ["x.ckpt"], "{what}: nothing else written");
    }
    let o = sieveflow(&dir, &["--resume", "missing.ckpt"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.ckpt"));
}

#[test]
fn bad_checkpoint_flags_are_refused_with_exit_2() {
    let dir = scratch("flags");
    let case = common::case_path("oscillator_c1");
    let case = case.to_str().unwrap();
    for every in ["0", "-1", "nan", "inf"] {
        let o = sieveflow(&dir, &[case, "--checkpoint-every", every]);
        assert_eq!(o.status.code(), Some(2), "{every}: {}", text(&o));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--checkpoint-every"),
            "{}",
            text(&o)
        );
    }
    // a resumed run is the checkpointed run: no case file, no --set
    let o = sieveflow(&dir, &["--resume", "x.ckpt", "--set", "time.end=1"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = sieveflow(&dir, &[case, "--resume", "x.ckpt"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    // the checkpoint beside a recording named .ckpt would be the recording itself
    let o = sieveflow(
        &dir,
        &[case, "--out", "run.ckpt", "--checkpoint-every", "0.1"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("would overwrite"),
        "{}",
        text(&o)
    );
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "nothing written"
    );
}

#[test]
fn a_checkpoint_too_large_for_the_memory_limit_is_refused_before_it_is_read() {
    let dir = scratch("too_large");
    // sparse: 4 GiB that take no disk; the size alone refuses it under a 2 GB limit
    let file = std::fs::File::create(dir.join("big.ckpt")).unwrap();
    file.set_len(4 << 30).unwrap();
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 2000000 && exec '{}' --resume big.ckpt",
            common::bin()
        ))
        .current_dir(&dir)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    for needle in ["big.ckpt", "resuming", "GB", "ulimit -v"] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
}
