//! One run of a case, as the command line does it: load, record, simulate, summarise.
//! Errors are values here; `main` alone turns them into messages and exit codes.

use crate::case::{self, LoadedCase};
use crate::memory;
use crate::output::{FrameSink, View};
use crate::record::{self, Outcome, RecordOptions, Recorder};
use crate::sim::{Simulation, Stop};
use crate::summary::{Frame, Summary};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub case: PathBuf,
    pub out: Option<PathBuf>,
    pub summary: Option<PathBuf>,
    pub sets: Vec<String>,
    pub quiet: bool,
    /// Show a progress bar (the caller decides: stderr is a terminal and not quiet).
    pub progress: bool,
    /// `--live`: also serve the recording's channels over Foxglove's WebSocket protocol at
    /// this `host:port` (cargo feature `live`).
    pub live: Option<String>,
    /// `--threads N`: the run's thread pool (`None`: one thread per core; 1: the serial
    /// path). The summary records how many it had.
    pub threads: Option<usize>,
}

#[derive(Debug)]
pub enum RunError {
    /// Bad input: nothing was written (exit code 2).
    Input(String),
    /// The run failed or was interrupted; outputs are valid up to the last good frame.
    Stopped { stop: Stop, outputs: Outputs },
    /// Writing an output failed.
    Output(String),
}

#[derive(Debug, Clone)]
pub struct Outputs {
    pub mcap: PathBuf,
    pub summary: Option<PathBuf>,
    /// Size of the recording [bytes].
    pub mcap_bytes: u64,
    /// Time spent recording (encoding, compression, writing) [s].
    pub record_seconds: f64,
    /// Wall time of the whole run, recording included [s].
    pub run_seconds: f64,
}

/// The default recording path: `out/<case file stem>.mcap`.
pub fn default_mcap_path(case: &Path) -> PathBuf {
    let stem = case
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("out").join(format!("{stem}.mcap"))
}

struct Collector {
    frames: Vec<Frame>,
    /// `summary.particles`: keep each frame's particle list.
    particles: bool,
}

impl FrameSink for Collector {
    fn frame(&mut self, _view: &View, frame: &Frame) {
        let mut f = frame.clone();
        if !self.particles {
            f.particles = Vec::new();
        }
        self.frames.push(f);
    }
}

struct Progress {
    bar: indicatif::ProgressBar,
    started: Instant,
}

impl FrameSink for Progress {
    fn frame(&mut self, view: &View, frame: &Frame) {
        let rate = view.steps as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_position((frame.t * 1e6) as u64);
        self.bar
            .set_message(format!("t = {:.4} s, {:.0} steps/s", frame.t, rate));
    }
}

/// Send: the run, and so its sinks, go to a thread of the run's pool.
struct Sinks<'a>(Vec<&'a mut (dyn FrameSink + Send)>);

impl FrameSink for Sinks<'_> {
    fn frame(&mut self, view: &View, frame: &Frame) {
        for s in self.0.iter_mut() {
            s.frame(view, frame);
        }
    }
}

/// Loads and validates a case (and the `--live` address); no file is touched.
pub fn load(opts: &RunOptions) -> Result<LoadedCase, RunError> {
    if let Some(addr) = &opts.live {
        if !record::LIVE_AVAILABLE {
            return Err(RunError::Input(record::LIVE_UNAVAILABLE.to_string()));
        }
        record::parse_addr(addr).map_err(RunError::Input)?;
    }
    let loaded = case::load(&opts.case, &opts.sets).map_err(|e| RunError::Input(e.to_string()))?;
    memory::check(&loaded.scene, memory::limit())
        .map_err(|m| RunError::Input(format!("{}: {m}", opts.case.display())))?;
    Ok(loaded)
}

/// Runs a loaded case to its end (or until it fails or `interrupt` is set).
pub fn execute(
    opts: &RunOptions,
    case: LoadedCase,
    interrupt: &AtomicBool,
) -> Result<(Summary, Outputs), RunError> {
    let mcap = opts
        .out
        .clone()
        .unwrap_or_else(|| default_mcap_path(&opts.case));
    let run_started = Instant::now();
    let record_options = RecordOptions {
        live: opts.live.clone(),
    };
    let mut recorder =
        Recorder::create_with(&mcap, &case.path, &case.effective_toml, &record_options)
            .map_err(RunError::Output)?;
    if let Some(url) = recorder.live_url() {
        eprintln!("live: {url} (Foxglove: Open connection, Foxglove WebSocket)");
    }
    let pool = crate::par::pool(opts.threads.unwrap_or(0)).map_err(RunError::Output)?;
    let threads = pool.current_num_threads();
    let started = Instant::now();
    let mut sim = pool.install(|| Simulation::new(case.scene.clone()));
    let mut collector = Collector {
        frames: Vec::new(),
        particles: case.scene.summary_particles,
    };
    let mut progress = opts.progress.then(|| {
        let bar = indicatif::ProgressBar::new((case.scene.end_time * 1e6) as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{wide_bar} {percent:>3}% {msg} (ETA {eta})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Progress { bar, started }
    });
    let result = {
        let mut sinks: Vec<&mut (dyn FrameSink + Send)> = vec![&mut recorder, &mut collector];
        if let Some(p) = progress.as_mut() {
            sinks.push(p);
        }
        pool.install(|| sim.run(&mut Sinks(sinks), interrupt))
    };
    if let Some(p) = progress {
        p.bar.finish_and_clear();
    }
    let (status, failure) = match &result {
        Ok(()) => ("completed", None),
        Err(Stop::Failed(why)) => ("failed", Some(why.clone())),
        Err(Stop::Interrupted) => (
            "interrupted",
            Some(format!("interrupted (SIGINT) at t = {:.6} s", sim.t)),
        ),
    };
    let summary = Summary {
        case: case.path.clone(),
        title: case.scene.title.clone(),
        status: status.to_string(),
        failure,
        end_time: sim.t,
        steps: sim.steps,
        wall_seconds: started.elapsed().as_secs_f64(),
        threads,
        particles: sim.particle_info(),
        retention: sim.retention(),
        particles_left: sim.particles_left(),
        filtration: sim.filtration(),
        frames: collector.frames,
    };
    recorder
        .set_outcome(&Outcome {
            status: summary.status.clone(),
            failure: summary.failure.clone(),
            end_time: sim.t,
            steps: sim.steps,
        })
        .map_err(RunError::Output)?;
    let finished = recorder.finish().map_err(RunError::Output)?;
    let mcap = finished.path.clone();
    if let Some(path) = &opts.summary {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| RunError::Output(format!("cannot create {}: {e}", dir.display())))?;
        }
        summary
            .write(path)
            .map_err(|e| RunError::Output(format!("cannot write {}: {e}", path.display())))?;
    }
    let outputs = Outputs {
        mcap,
        summary: opts.summary.clone(),
        mcap_bytes: finished.bytes,
        record_seconds: finished.busy.as_secs_f64(),
        run_seconds: run_started.elapsed().as_secs_f64(),
    };
    match result {
        Ok(()) => Ok((summary, outputs)),
        Err(stop) => Err(RunError::Stopped { stop, outputs }),
    }
}
