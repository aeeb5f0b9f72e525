//! The MCAP recording, with Foxglove's well-known schemas (protobuf). Log times and message
//! timestamps are simulation time. The file is written under a temporary name and renamed
//! into place when it is finished, so a reader never sees a half-written recording and a
//! rerun overwrites the old one only once the new one is complete.

mod scene;

use crate::case::LoadedCase;
use crate::sim::{FrameSink, Simulation};
use crate::summary::Frame;
use foxglove::messages::SceneUpdate;
use foxglove::{Context, McapWriteOptions, McapWriterHandle};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub struct Recorder {
    _context: Arc<Context>,
    writer: Option<McapWriterHandle<BufWriter<File>>>,
    scene: foxglove::Channel<SceneUpdate>,
    tmp_path: PathBuf,
    path: PathBuf,
    pub frames: u64,
}

/// Nanoseconds of simulation time, the log time of every message.
pub fn sim_nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

impl Recorder {
    pub fn create(path: &Path, case: &LoadedCase) -> Result<Recorder, String> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        let tmp_path = crate::temp_sibling(path);
        let _ = std::fs::remove_file(&tmp_path);
        let context = Context::new();
        let options = McapWriteOptions::new()
            .compression(Some(foxglove::McapCompression::Zstd))
            .chunk_size(Some(1 << 20));
        let writer = context
            .mcap_writer_with_options(options)
            .create_new_buffered_file(&tmp_path)
            .map_err(|e| format!("cannot create {}: {e}", tmp_path.display()))?;
        let mut meta = BTreeMap::new();
        meta.insert("case_path".to_string(), case.path.clone());
        meta.insert("case_toml".to_string(), case.effective_toml.clone());
        meta.insert(
            "sieveflow_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        writer
            .write_metadata("sieveflow.case", meta)
            .map_err(|e| format!("cannot write MCAP metadata: {e}"))?;
        let scene = context.channel_builder("/scene").build::<SceneUpdate>();
        Ok(Recorder {
            _context: context,
            writer: Some(writer),
            scene,
            tmp_path,
            path: path.to_path_buf(),
            frames: 0,
        })
    }

    /// Finishes the file (summary, footer) and moves it into place.
    pub fn finish(mut self) -> Result<PathBuf, String> {
        if let Some(w) = self.writer.take() {
            w.close()
                .map_err(|e| format!("cannot finish {}: {e}", self.tmp_path.display()))?;
        }
        std::fs::rename(&self.tmp_path, &self.path).map_err(|e| {
            format!(
                "cannot move {} to {}: {e}",
                self.tmp_path.display(),
                self.path.display()
            )
        })?;
        Ok(self.path.clone())
    }
}

impl FrameSink for Recorder {
    fn frame(&mut self, sim: &Simulation, frame: &Frame) {
        let t = sim_nanos(frame.t);
        self.scene
            .log_with_time(&scene::scene_update(sim, frame), t);
        self.frames += 1;
    }
}
