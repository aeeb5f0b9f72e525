//! Shared by the integration tests: load a case by name, run it, keep the frames.
#![allow(dead_code)]

use sieveflow::case::{self, LoadedCase};
use sieveflow::output::{FrameSink, View};
use sieveflow::sim::{Simulation, Stop};
use sieveflow::summary::Frame;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

pub fn case_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(format!("{name}.toml"))
}

pub fn load(name: &str, sets: &[&str]) -> LoadedCase {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    case::load(&case_path(name), &sets).unwrap_or_else(|e| panic!("{e}"))
}

pub fn load_text(text: &str, sets: &[&str]) -> LoadedCase {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    case::load_str("test.toml", text, &sets).unwrap_or_else(|e| panic!("{e}"))
}

pub struct Frames(pub Vec<Frame>);

impl FrameSink for Frames {
    fn frame(&mut self, _view: &View, f: &Frame) {
        self.0.push(f.clone());
    }
}

/// Runs to the end; returns the simulation (final state) and every frame.
pub fn run(loaded: &LoadedCase) -> (Simulation, Vec<Frame>) {
    let mut sim = Simulation::new(loaded.scene.clone());
    let mut frames = Frames(Vec::new());
    let r: Result<(), Stop> = sim.run(&mut frames, &AtomicBool::new(false));
    r.unwrap_or_else(|e| panic!("run stopped: {e:?}"));
    (sim, frames.0)
}

/// An empty folder of its own for one test's outputs.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
