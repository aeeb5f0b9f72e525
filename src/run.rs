//! One run of a case, as the command line does it: load, record, simulate, summarise.
//! Errors are values here; `main` alone turns them into messages and exit codes.

use crate::case::{self, LoadedCase};
use crate::checkpoint::{self, Checkpoint};
use crate::memory;
use crate::output::{FrameSink, View};
use crate::record::{self, Outcome, RecordOptions, Recorder};
use crate::sim::{Reached, Simulation, Stop, PAUSE_TOLERANCE};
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
    /// `--checkpoint-every SECONDS`: write a checkpoint each time simulated time passes a
    /// multiple of this (a resumed run keeps its checkpointed run's, unless given).
    pub checkpoint_every: Option<f64>,
    /// `--checkpoint FILE` [default: the recording's path with `.ckpt`; a resumed run: the
    /// checkpoint it resumed from]. Written also when the run is interrupted.
    pub checkpoint: Option<PathBuf>,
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
    /// The run's checkpoint, when it wrote one.
    pub checkpoint: Option<PathBuf>,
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

/// Checks the options every run shares (the `--live` address, the checkpoint interval).
fn check_options(opts: &RunOptions) -> Result<(), RunError> {
    if let Some(addr) = &opts.live {
        if !record::LIVE_AVAILABLE {
            return Err(RunError::Input(record::LIVE_UNAVAILABLE.to_string()));
        }
        record::parse_addr(addr).map_err(RunError::Input)?;
    }
    if let Some(every) = opts.checkpoint_every {
        if !(every.is_finite() && every > 0.0) {
            return Err(RunError::Input(format!(
                "--checkpoint-every {every}: expected a positive number of seconds of simulated time"
            )));
        }
    }
    Ok(())
}

/// Loads and validates a case (and the options); no file is touched.
pub fn load(opts: &RunOptions) -> Result<LoadedCase, RunError> {
    check_options(opts)?;
    let loaded = case::load(&opts.case, &opts.sets).map_err(|e| RunError::Input(e.to_string()))?;
    memory::check(&loaded.scene, memory::limit())
        .map_err(|m| RunError::Input(format!("{}: {m}", opts.case.display())))?;
    Ok(loaded)
}

/// A run read back from a checkpoint, ready to continue.
pub struct Resumed {
    path: PathBuf,
    checkpoint: Checkpoint<Simulation>,
    frames: Vec<Frame>,
}

impl Resumed {
    /// The simulated time it continues from [s].
    pub fn t(&self) -> f64 {
        self.checkpoint.simulation.t
    }

    /// The resolved case text the run was started from.
    pub fn case_toml(&self) -> &str {
        &self.checkpoint.case_toml
    }
}

/// Reads and checks the checkpoint at `path` (and the options); no file is touched.
pub fn load_checkpoint(opts: &RunOptions, path: &Path) -> Result<Resumed, RunError> {
    check_options(opts)?;
    if let Ok(m) = std::fs::metadata(path) {
        memory::check_resume(m.len(), memory::limit())
            .map_err(|m| RunError::Input(format!("--resume {}: {m}", path.display())))?;
    }
    let checkpoint = checkpoint::read(path).map_err(RunError::Input)?;
    let frames = serde_json::from_str(&checkpoint.frames_json).map_err(|e| {
        RunError::Input(format!(
            "--resume {}: its frames do not decode ({e})",
            path.display()
        ))
    })?;
    Ok(Resumed {
        path: path.to_path_buf(),
        checkpoint,
        frames,
    })
}

/// The recording of a run resumed at `t` from `checkpoint`: `out/fig3.ckpt` at 0.25 s →
/// `out/fig3.from-0.25s.mcap`.
pub fn resumed_mcap_path(checkpoint: &Path, t: f64) -> PathBuf {
    let time = format!("{t:.6}");
    let time = time.trim_end_matches('0').trim_end_matches('.');
    checkpoint.with_file_name(format!("{}{time}s.mcap", resumed_mcap_prefix(checkpoint)))
}

/// Whether `file` is the recording of a run resumed from `checkpoint` (at any time).
pub fn is_resumed_mcap(checkpoint: &Path, file: &Path) -> bool {
    let name = file
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    file.parent() == checkpoint.parent()
        && name.starts_with(&resumed_mcap_prefix(checkpoint))
        && name.ends_with("s.mcap")
}

/// How the names of the recordings resumed from `checkpoint` begin: `fig3.ckpt` → `fig3.from-`.
fn resumed_mcap_prefix(checkpoint: &Path) -> String {
    let stem = checkpoint
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    format!("{stem}.from-")
}

/// Writes `checkpoint` with the summary's `frames` so far.
fn save(
    path: &Path,
    mut checkpoint: Checkpoint<&Simulation>,
    frames: &[Frame],
) -> Result<(), String> {
    checkpoint.frames_json = serde_json::to_string(frames)
        .map_err(|e| format!("cannot encode the frames for the checkpoint: {e}"))?;
    checkpoint::write(path, &checkpoint)
}

/// Where a run starts: a case, or a checkpoint.
enum Start {
    Case(Box<LoadedCase>),
    Resumed(Box<Resumed>),
}

/// Runs a loaded case to its end (or until it fails or `interrupt` is set).
pub fn execute(
    opts: &RunOptions,
    case: LoadedCase,
    interrupt: &AtomicBool,
) -> Result<(Summary, Outputs), RunError> {
    drive(opts, Start::Case(Box::new(case)), interrupt)
}

/// Continues a run from its checkpoint to its end: the summary's frames are those the
/// uninterrupted run would have written, and the recording is a new file that starts at
/// the checkpoint's time.
pub fn resume(
    opts: &RunOptions,
    resumed: Resumed,
    interrupt: &AtomicBool,
) -> Result<(Summary, Outputs), RunError> {
    drive(opts, Start::Resumed(Box::new(resumed)), interrupt)
}

fn drive(
    opts: &RunOptions,
    start: Start,
    interrupt: &AtomicBool,
) -> Result<(Summary, Outputs), RunError> {
    let run_started = Instant::now();
    let (case_path, case_toml, resumed_at, every, wall_before) = match &start {
        Start::Case(case) => (
            case.path.clone(),
            case.effective_toml.clone(),
            None,
            opts.checkpoint_every,
            0.0,
        ),
        Start::Resumed(r) => (
            r.checkpoint.case_path.clone(),
            r.checkpoint.case_toml.clone(),
            Some(r.t()),
            opts.checkpoint_every.or(r.checkpoint.every),
            r.checkpoint.wall_seconds,
        ),
    };
    let mcap = opts.out.clone().unwrap_or_else(|| match &start {
        Start::Case(_) => default_mcap_path(&opts.case),
        Start::Resumed(r) => resumed_mcap_path(&r.path, r.t()),
    });
    let checkpoint_path = opts.checkpoint.clone().unwrap_or_else(|| match &start {
        Start::Case(_) => checkpoint::beside(&mcap),
        Start::Resumed(r) => r.path.clone(),
    });
    if checkpoint_path == mcap || opts.summary.as_ref() == Some(&checkpoint_path) {
        return Err(RunError::Input(format!(
            "the checkpoint {} would overwrite the recording or the summary: give the \
             recording a .mcap name (--out) or the checkpoint its own (--checkpoint FILE.ckpt)",
            checkpoint_path.display()
        )));
    }
    let record_options = RecordOptions {
        live: opts.live.clone(),
        resumed_at,
    };
    let mut recorder = Recorder::create_with(&mcap, &case_path, &case_toml, &record_options)
        .map_err(RunError::Output)?;
    if let Some(url) = recorder.live_url() {
        eprintln!("live: {url} (Foxglove: Open connection, Foxglove WebSocket)");
    }
    let pool = crate::par::pool(opts.threads.unwrap_or(0)).map_err(RunError::Output)?;
    let threads = pool.current_num_threads();
    let started = Instant::now();
    let (mut sim, frames) = match start {
        Start::Case(case) => {
            let scene = case.scene;
            (pool.install(|| Simulation::new(scene)), Vec::new())
        }
        Start::Resumed(r) => {
            let Resumed {
                checkpoint, frames, ..
            } = *r;
            let sim = checkpoint.simulation;
            // The recording starts with the state it resumes from; the summary already
            // holds the frames up to it.
            recorder.frame(&sim.view(), &sim.frame());
            (sim, frames)
        }
    };
    let mut collector = Collector {
        frames,
        particles: sim.scene.summary_particles,
    };
    let end_time = sim.scene.end_time;
    let mut progress = opts.progress.then(|| {
        let bar = indicatif::ProgressBar::new((end_time * 1e6) as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{wide_bar} {percent:>3}% {msg} (ETA {eta})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Progress { bar, started }
    });
    let mut wrote_checkpoint = false;
    let result = loop {
        // The next multiple of the interval after t, where the run pauses for a checkpoint
        // (t a hair under a multiple, as 0.3 is under 3 × 0.1, counts as on it).
        let pause_at = every.map_or(f64::INFINITY, |e| {
            ((sim.t / e * (1.0 + PAUSE_TOLERANCE)).floor() + 1.0) * e
        });
        let reached = {
            let mut sinks: Vec<&mut (dyn FrameSink + Send)> = vec![&mut recorder, &mut collector];
            if let Some(p) = progress.as_mut() {
                sinks.push(p);
            }
            pool.install(|| sim.run_until(&mut Sinks(sinks), interrupt, pause_at))
        };
        let stop = match reached {
            Ok(Reached::End) => break Ok(()),
            Ok(Reached::Pause) => None,
            Err(Stop::Interrupted) => Some(Stop::Interrupted),
            Err(failed) => break Err(failed),
        };
        let checkpoint = Checkpoint {
            program: checkpoint::program(),
            case_path: case_path.clone(),
            case_toml: case_toml.clone(),
            frames_json: String::new(),
            wall_seconds: wall_before + started.elapsed().as_secs_f64(),
            every,
            simulation: &sim,
        };
        match save(&checkpoint_path, checkpoint, &collector.frames) {
            Ok(()) => wrote_checkpoint = true,
            Err(why) => break Err(Stop::Failed(why)),
        }
        if let Some(stop) = stop {
            break Err(stop);
        }
    };
    if let Some(p) = progress {
        p.bar.finish_and_clear();
    }
    let (status, failure) = match &result {
        Ok(()) => ("completed", None),
        Err(Stop::Failed(why)) => ("failed", Some(why.clone())),
        Err(Stop::Interrupted) => (
            "interrupted",
            Some(format!(
                "interrupted (SIGINT, SIGTERM or SIGHUP) at t = {:.6} s; checkpoint {}",
                sim.t,
                checkpoint_path.display()
            )),
        ),
    };
    let summary = Summary {
        case: case_path,
        title: sim.scene.title.clone(),
        status: status.to_string(),
        failure,
        end_time: sim.t,
        steps: sim.steps,
        wall_seconds: wall_before + started.elapsed().as_secs_f64(),
        threads,
        particles: sim.particle_info(),
        retention: sim.retention(),
        particles_left: sim.particles_left(),
        filtration: sim.filtration(),
        contact_overlap: sim.contact_overlap(),
        resumed_at,
        frames: collector.frames,
    };
    if let Some(o) = summary.contact_overlap.filter(|o| o.exceeded) {
        eprintln!("{}", o.warning());
    }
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
        checkpoint: wrote_checkpoint.then_some(checkpoint_path),
        mcap_bytes: finished.bytes,
        record_seconds: finished.busy.as_secs_f64(),
        run_seconds: run_started.elapsed().as_secs_f64(),
    };
    match result {
        Ok(()) => Ok((summary, outputs)),
        Err(stop) => Err(RunError::Stopped { stop, outputs }),
    }
}
