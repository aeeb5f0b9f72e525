//! Reading a sieveflow MCAP recording back (docs/foxglove.md, "What is in a recording"):
//! the stored case, the `/metrics` frames and the fluid grids. Shared by sieveflow-picture
//! and sieveflow-export (each includes this file with `#[path]`).

// Each binary uses a part: the picture tool its grids read at once, the export the stream.
#![allow(dead_code)]

use foxglove::messages::Grid;
use prost::Message;
use sieveflow::record::metrics::decoded::{self, Metrics};
use sieveflow::scene::Scene;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub type Result<T> = std::result::Result<T, String>;

/// What the tools need from a recording.
pub struct Recording {
    pub path: PathBuf,
    bytes: Vec<u8>,
    /// The scene of the case stored in the `sieveflow.case` metadata record.
    pub scene: Scene,
    /// (log time [ns], metrics), in log-time order.
    pub metrics: Vec<(u64, Metrics)>,
    /// (log time [ns], grid) of each grid topic asked for, in log-time order.
    grids: BTreeMap<String, Vec<(u64, Grid)>>,
}

/// Reads the recording's case and `/metrics`, and every grid of `grid_topics` (the others
/// can be read later, a frame at a time, with [`Recording::stream_grids`]). Errors name the
/// file: not readable, not an MCAP file, no `sieveflow.case` record, no `/metrics`.
pub fn read_recording(path: &Path, grid_topics: &[&str]) -> Result<Recording> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let bad = |e: mcap::McapError| format!("{}: not a valid MCAP file: {e}", path.display());
    let mut case_meta: Option<BTreeMap<String, String>> = None;
    for record in mcap::read::LinearReader::new(&bytes).map_err(bad)? {
        if let mcap::records::Record::Metadata(m) = record.map_err(bad)? {
            if m.name == "sieveflow.case" {
                case_meta = Some(m.metadata);
            }
        }
    }
    let meta = case_meta.ok_or_else(|| {
        format!(
            "{}: no sieveflow.case metadata (not written by sieveflow?)",
            path.display()
        )
    })?;
    let toml = meta
        .get("case_toml")
        .ok_or_else(|| format!("{}: sieveflow.case has no case_toml", path.display()))?;
    let name = meta.get("case_path").cloned().unwrap_or_default();
    let case = sieveflow::case::load_str(&name, toml, &[])
        .map_err(|e| format!("{}: the stored case does not load: {e}", path.display()))?;
    let mut metrics = Vec::new();
    let mut grids: BTreeMap<String, Vec<(u64, Grid)>> = grid_topics
        .iter()
        .map(|t| (t.to_string(), Vec::new()))
        .collect();
    for_each_message(path, &bytes, |m| {
        let topic = m.channel.topic.as_str();
        if topic == sieveflow::record::metrics::TOPIC {
            let decoded = decoded::decode(&m.data).map_err(|e| format!("/metrics: {e}"))?;
            metrics.push((m.log_time, decoded));
        } else if let Some(list) = grids.get_mut(topic) {
            list.push((m.log_time, decode_grid(m)?));
        }
        Ok(())
    })?;
    metrics.sort_by_key(|(t, _)| *t);
    for list in grids.values_mut() {
        list.sort_by_key(|(t, _)| *t);
    }
    if metrics.is_empty() {
        return Err(format!("{}: no /metrics messages", path.display()));
    }
    Ok(Recording {
        path: path.to_path_buf(),
        bytes,
        scene: case.scene,
        metrics,
        grids,
    })
}

impl Recording {
    /// The grids of `topic` read by [`read_recording`] (none if it was not asked for).
    pub fn grids(&self, topic: &str) -> &[(u64, Grid)] {
        self.grids.get(topic).map_or(&[], |g| &g[..])
    }

    /// Hands over each grid of `topics` whose log time `keep` accepts, as (topic, log time
    /// [ns], grid), in the file's order, decoding only those: a frame at a time, without
    /// holding every grid of a long recording.
    pub fn stream_grids<E: From<String>>(
        &self,
        topics: &[&str],
        mut keep: impl FnMut(u64) -> bool,
        mut each: impl FnMut(&str, u64, Grid) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        let mut failure = None;
        let read = for_each_message(&self.path, &self.bytes, |m| {
            let topic = m.channel.topic.as_str();
            if topics.contains(&topic) && keep(m.log_time) {
                if let Err(e) = each(topic, m.log_time, decode_grid(m)?) {
                    failure = Some(e);
                    return Err(String::new()); // stops the reading
                }
            }
            Ok(())
        });
        match failure {
            Some(e) => Err(e),
            None => read.map_err(E::from),
        }
    }
}

fn decode_grid(m: &mcap::Message) -> Result<Grid> {
    let t = &m.channel.topic;
    Grid::decode(&m.data[..]).map_err(|e| format!("{t}: {e}"))
}

fn for_each_message(
    path: &Path,
    bytes: &[u8],
    mut f: impl FnMut(&mcap::Message) -> Result<()>,
) -> Result<()> {
    let bad = |e: mcap::McapError| format!("{}: not a valid MCAP file: {e}", path.display());
    for message in mcap::MessageStream::new(bytes).map_err(bad)? {
        f(&message.map_err(bad)?)?;
    }
    Ok(())
}
