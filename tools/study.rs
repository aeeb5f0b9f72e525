//! Run time against error: the settings a case can be run at, what each costs and
//! how far it lands from a reference.
//!
//!   cargo run --release -p sieveflow-tools --bin study -- [--only osc|dam|fig3|skip] [--fine] [--png FILE]
//!
//! (a) the Section 3 oscillator (`oscillator_c1`, `oscillator_c4`) across time steps:
//!     max |x − x_exact|/r(0) over every step against wall time;
//! (b) the dam break (`cases/dambreak.toml`) at 32², 64², 128² (256² with `--fine`) to
//!     t = 0.4 s: front error against Martin & Moyce (`validation::martin_moyce_front_error`,
//!     gate delay 0.175) and against the finest grid (the front x(t) up to t = 0.3 s, and the
//!     liquid fraction at t = 0.3 s averaged onto the coarse grid), against wall time;
//! (c) fig3 (`cases/fig3.toml`) at 32², 48², 64² (and 128² with `--fine`) with two time-step
//!     settings, the defaults (`fluid.cfl` = `case::DEFAULT_CFL`, `time.max_dt` 1 ms) and half of both (the
//!     step is the smaller of the two limits, so halving the CFL number alone would not
//!     change it where max_dt rules), with each contact model, to t = 0.35 s: the particle
//!     positions against the finest grid at the half step (of the same model), and the
//!     retention (moving particles past the porous wall; liquid past it).
//!
//! (d) `--only skip` (not in the default run): what a scene skips, per-step wall time of
//!     variants side by side (docs/performance.md, "What each scene skips").
//!
//! Wall time is `Simulation::step` alone (no recording), one thread, on whatever machine
//! runs it: compare rows of one run, not runs of different days. Prints markdown tables
//! (kept in docs/performance.md, "Run time against error") and draws error against wall
//! time, log–log, one panel per study, into a PNG (default `out/study.png`).

use plotters::prelude::*;
use sieveflow::case::{self, LoadedCase};
use sieveflow::particles::spring::damped_oscillator_exact;
use sieveflow::sim::Simulation;
use sieveflow::validation::{martin_moyce_front_error, GATE_DELAY_T};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The repository's folder (the tools' package is its `tools/`).
fn repository() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tools/ sits in the repository")
}

fn load(name: &str, sets: &[String]) -> LoadedCase {
    let path = repository().join("cases").join(format!("{name}.toml"));
    case::load(&path, sets).unwrap_or_else(|e| panic!("{e}"))
}

/// One point of a panel: a label, wall time [s] and error.
struct Point {
    label: String,
    wall: f64,
    error: f64,
}

// ---------------------------------------------------------------------------------------------
// (a) the oscillator

fn oscillator(name: &str, dt: f64) -> (f64, f64, u64) {
    let c = load(name, &[format!("time.max_dt={dt:e}")]);
    let p = c.scene.particles[0].clone();
    let (a, s) = (p.anchor().unwrap(), p.spring().unwrap());
    let omega = (s.stiffness / p.mass()).sqrt();
    let zeta = s.damping / (2.0 * (s.stiffness * p.mass()).sqrt());
    let r0 = p.center[0] - a[0];
    let mut best = f64::INFINITY;
    let (mut err, mut steps) = (0.0f64, 0);
    for _ in 0..3 {
        let mut sim = Simulation::new(c.scene.clone());
        let end = c.scene.end_time;
        let mut max: f64 = 0.0;
        let mut wall = 0.0;
        while sim.t < end - 1e-12 {
            let t0 = Instant::now();
            sim.step().expect("oscillator step");
            wall += t0.elapsed().as_secs_f64();
            let q = sim.bodies.as_ref().unwrap().state(0);
            let ex = damped_oscillator_exact(r0, omega, zeta, sim.t);
            max = max.max(((q.x - a[0] - ex).powi(2) + (q.y - a[1]).powi(2)).sqrt() / r0);
        }
        best = best.min(wall);
        err = max;
        steps = sim.steps;
    }
    (err, best, steps)
}

fn study_oscillator() -> Vec<Point> {
    println!("\n### (a) Section 3 oscillator, `solver.spring = \"exact\"`, to t = 2 s\n");
    println!("| case | dt [s] | steps | max error / r(0) | wall [s] (best of 3) |");
    println!("|---|---|---|---|---|");
    let mut points = Vec::new();
    for name in ["oscillator_c1", "oscillator_c4"] {
        for dt in [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4] {
            let (err, wall, steps) = oscillator(name, dt);
            println!("| {name} | {dt:.1e} | {steps} | {err:.2e} | {wall:.4} |");
            points.push(Point {
                label: format!("{}:{dt:.1e}", &name[11..]),
                wall,
                error: err,
            });
        }
    }
    points
}

// ---------------------------------------------------------------------------------------------
// (b) the dam break

struct DamRun {
    n: usize,
    wall: f64,
    steps: u64,
    /// (t, front x) after every step.
    front: Vec<(f64, f64)>,
    /// φ at t = 0.3 s.
    phi: Vec<f64>,
}

fn dam_break(n: usize) -> DamRun {
    let c = load(
        "dambreak",
        &[format!("fluid.cells=[{n},{n}]"), "time.end=0.4".into()],
    );
    let mut sim = Simulation::new(c.scene.clone());
    let mut front = vec![(0.0, sim.fluid.as_ref().unwrap().front_x())];
    let mut phi = Vec::new();
    let mut wall = 0.0;
    // t = 0.3 s is a frame time (output_interval 0.01 s): a step lands on it exactly.
    while sim.t < 0.4 - 1e-12 {
        let t0 = Instant::now();
        sim.step().expect("dam-break step");
        wall += t0.elapsed().as_secs_f64();
        let f = sim.fluid.as_ref().unwrap();
        front.push((sim.t, f.front_x()));
        if phi.is_empty() && sim.t >= 0.3 - 1e-9 {
            phi = f.liquid_fraction().to_vec();
        }
    }
    DamRun {
        n,
        wall,
        steps: sim.steps,
        front,
        phi,
    }
}

/// Mean |x_run(t) − x_ref(t)|/a at t = 0.01, 0.02, … 0.30 s (before the wall), a = 0.3 m.
fn front_difference(run: &DamRun, reference: &DamRun) -> f64 {
    use sieveflow::validation::interpolate;
    let ts: Vec<f64> = (1..=30).map(|k| k as f64 * 0.01).collect();
    ts.iter()
        .map(|&t| (interpolate(&run.front, t) - interpolate(&reference.front, t)).abs() / 0.3)
        .sum::<f64>()
        / ts.len() as f64
}

/// Σ|φ_run − φ_ref averaged onto the run's cells| h² over the liquid area (0.18 m²).
fn phi_difference(run: &DamRun, reference: &DamRun) -> f64 {
    let r = reference.n / run.n;
    let h = 1.0 / run.n as f64;
    let mut sum = 0.0;
    for j in 0..run.n {
        for i in 0..run.n {
            let mut mean = 0.0;
            for jj in 0..r {
                for ii in 0..r {
                    mean += reference.phi[(j * r + jj) * reference.n + i * r + ii];
                }
            }
            mean /= (r * r) as f64;
            sum += (run.phi[j * run.n + i] - mean).abs() * h * h;
        }
    }
    sum / 0.18
}

fn study_dam_break(fine: bool) -> (Vec<Point>, Vec<Point>) {
    let mut grids = vec![32, 64, 128];
    if fine {
        grids.push(256);
    }
    let runs: Vec<DamRun> = grids.iter().map(|&n| dam_break(n)).collect();
    let reference = runs.last().unwrap();
    println!(
        "\n### (b) Dam break to t = 0.4 s (reference: the finest grid, {0}²)\n",
        reference.n
    );
    println!(
        "| grid | steps | wall [s] | front error vs Martin & Moyce (T + 0.175) | undelayed | front vs {0}² (mean \\|Δx\\|/a, t ≤ 0.3 s) | φ vs {0}² at t = 0.3 s (L1 / liquid area) |",
        reference.n
    );
    println!("|---|---|---|---|---|---|---|");
    let (mut mm, mut vs_fine) = (Vec::new(), Vec::new());
    for run in &runs {
        let e = martin_moyce_front_error(&run.front, 0.3, 1.0, 9.81, GATE_DELAY_T);
        let e0 = martin_moyce_front_error(&run.front, 0.3, 1.0, 9.81, 0.0);
        let (df, dp) = if run.n == reference.n {
            ("–".to_string(), "–".to_string())
        } else {
            let (df, dp) = (
                front_difference(run, reference),
                phi_difference(run, reference),
            );
            vs_fine.push(Point {
                label: format!("{}²", run.n),
                wall: run.wall,
                error: dp,
            });
            (format!("{df:.4}"), format!("{dp:.4}"))
        };
        println!(
            "| {0}² | {1} | {2:.2} | {e:.4} | {e0:.4} | {df} | {dp} |",
            run.n, run.steps, run.wall
        );
        mm.push(Point {
            label: format!("{}²", run.n),
            wall: run.wall,
            error: e,
        });
    }
    (mm, vs_fine)
}

// ---------------------------------------------------------------------------------------------
// (c) fig3

struct Fig3Run {
    n: usize,
    model: &'static str,
    setting: &'static str,
    wall: f64,
    steps: u64,
    positions: Vec<[f64; 2]>,
    moving_downstream: usize,
    liquid_downstream: f64,
}

/// (CFL number, max_dt [s]) of a time-step setting: the defaults, or half of both.
fn step_setting(setting: &str) -> (f64, f64) {
    let (cfl, dt) = (
        sieveflow::case::DEFAULT_CFL,
        sieveflow::case::DEFAULT_MAX_DT,
    );
    match setting {
        "default" => (cfl, dt),
        _ => (0.5 * cfl, 0.5 * dt),
    }
}

fn setting_label(setting: &str) -> String {
    let (cfl, dt) = step_setting(setting);
    format!("cfl {cfl}, max_dt {} ms", dt * 1e3)
}

fn fig3(n: usize, model: &'static str, setting: &'static str) -> Fig3Run {
    let (cfl, max_dt) = step_setting(setting);
    let c = load(
        "fig3",
        &[
            format!("fluid.cells=[{n},{n}]"),
            "time.end=0.35".into(),
            format!("fluid.cfl={cfl}"),
            format!("time.max_dt={max_dt}"),
            format!("contact.model=\"{model}\""),
        ],
    );
    let mut sim = Simulation::new(c.scene.clone());
    let mut wall = 0.0;
    while sim.t < 0.35 - 1e-12 {
        let t0 = Instant::now();
        sim.step().expect("fig3 step");
        wall += t0.elapsed().as_secs_f64();
    }
    let b = sim.bodies.as_ref().unwrap();
    let r = sim.retention().unwrap();
    Fig3Run {
        n,
        model,
        setting,
        wall,
        steps: sim.steps,
        positions: (0..b.len()).map(|i| [b.state(i).x, b.state(i).y]).collect(),
        moving_downstream: r.moving_downstream,
        liquid_downstream: r.liquid_downstream,
    }
}

fn study_fig3(fine: bool) -> Vec<Point> {
    let mut grids = vec![32, 48, 64];
    if fine {
        grids.push(128);
    }
    let d = 0.1;
    let mut points = Vec::new();
    for model in ["rapier", "dem"] {
        let mut runs = Vec::new();
        for &n in &grids {
            for setting in ["default", "half"] {
                runs.push(fig3(n, model, setting));
            }
        }
        let reference = runs.last().unwrap();
        println!(
            "\n### (c) fig3 to t = 0.35 s, contact model {model} (reference: {}², half step)\n",
            reference.n
        );
        println!("| grid | time step | steps | wall [s] | particle position vs reference, max (mean) / d | moving past the wall | liquid past the wall [m²] (vs reference) |");
        println!("|---|---|---|---|---|---|---|");
        for run in &runs {
            let dists: Vec<f64> = run
                .positions
                .iter()
                .zip(&reference.positions)
                .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() / d)
                .collect();
            let max = dists.iter().cloned().fold(0.0, f64::max);
            let mean = dists.iter().sum::<f64>() / dists.len() as f64;
            let setting = setting_label(run.setting);
            let is_ref = std::ptr::eq(run, reference);
            println!(
                "| {}² | {setting} | {} | {:.2} | {} | {} of 4 | {:.4} ({:+.1} %) |",
                run.n,
                run.steps,
                run.wall,
                if is_ref {
                    "–".to_string()
                } else {
                    format!("{max:.3} ({mean:.3})")
                },
                run.moving_downstream,
                run.liquid_downstream,
                100.0 * (run.liquid_downstream / reference.liquid_downstream - 1.0)
            );
            if !is_ref {
                points.push(Point {
                    label: format!("{} {}² {}", run.model, run.n, run.setting),
                    wall: run.wall,
                    error: max,
                });
            }
        }
    }
    points
}

// ---------------------------------------------------------------------------------------------
// (d) what each scene skips

/// Wall time per step [s] of `steps` steps of a scene (after one warm-up step), best of
/// `reps`, the variants interleaved so a busy moment of the shared machine hits them alike;
/// with the pressure solves' share per step [s] (`Fluid::phase_seconds`) of the best rep.
fn per_step(variants: &[(&str, LoadedCase)], steps: usize, reps: usize) -> Vec<(f64, f64)> {
    let mut best = vec![(f64::INFINITY, 0.0); variants.len()];
    for _ in 0..reps {
        for (k, (_, c)) in variants.iter().enumerate() {
            let mut sim = Simulation::new(c.scene.clone());
            sim.step().expect("warm-up step");
            let p0 = sim.fluid.as_ref().map_or(0.0, |f| f.phase_seconds[3]);
            let t0 = Instant::now();
            for _ in 0..steps {
                sim.step().expect("step");
            }
            let t = t0.elapsed().as_secs_f64() / steps as f64;
            let p = sim.fluid.as_ref().map_or(0.0, |f| f.phase_seconds[3]) - p0;
            if t < best[k].0 {
                best[k] = (t, p / steps as f64);
            }
        }
    }
    best
}

fn skip_table(title: &str, variants: Vec<(&str, LoadedCase)>, steps: usize, reps: usize) {
    let t = per_step(&variants, steps, reps);
    println!("\n{title}\n");
    println!("| variant | grid | rigid-body world | viscous terms | per step [µs] | of which pressure solves [µs] | ratio |");
    println!("|---|---|---|---|---|---|---|");
    for (k, (name, c)) in variants.iter().enumerate() {
        let sim = Simulation::new(c.scene.clone());
        let grid = sim
            .fluid
            .as_ref()
            .map_or("none".to_string(), |f| format!("{}²", f.grid().nx));
        let world = if sim.bodies.is_some() { "yes" } else { "none" };
        let viscous = match &sim.fluid {
            Some(f) if f.viscous_increments().is_some() => "yes",
            Some(_) => "none",
            None => "–",
        };
        println!(
            "| {name} | {grid} | {world} | {viscous} | {:.2} | {:.2} | {:.2} |",
            1e6 * t[k].0,
            1e6 * t[k].1,
            t[k].0 / t[0].0
        );
    }
}

fn study_skips() {
    println!("\n### (d) What each scene skips (per-step wall time, best of 5, interleaved)");
    let tiny = "[fluid]\ncells = [8, 8]\nliquid = { density = 1000.0 }\ngas = { density = 1.0 }\n";
    let osc = load("oscillator_c1", &[]);
    let mut osc_fluid_text =
        std::fs::read_to_string(repository().join("cases/oscillator_c1.toml")).unwrap();
    osc_fluid_text.push_str(tiny);
    let osc_fluid = case::load_str("oscillator_c1 + fluid", &osc_fluid_text, &[]).unwrap();
    skip_table(
        "No `[fluid]`: no grid (the oscillator, 2000 steps)",
        vec![
            ("oscillator_c1 (no [fluid])", osc),
            ("oscillator_c1 + an 8² fluid of gas", osc_fluid),
        ],
        2000,
        5,
    );
    for n in [64, 128] {
        let cells = format!("fluid.cells=[{n},{n}]");
        let db = load("dambreak", std::slice::from_ref(&cells));
        let mut text = std::fs::read_to_string(repository().join("cases/dambreak.toml")).unwrap();
        // a trapping particle held in the top right corner, far from the liquid
        text.push_str(
            "\n[[particles]]\nkind = \"trapping\"\ndiameter = 0.05\ndensity = 1200.0\n\
             stiffness = 1.0e4\ndamping_ratio = 0.7071068\ncenter = [0.95, 0.95]\n",
        );
        let with =
            case::load_str("dambreak + 1 particle", &text, std::slice::from_ref(&cells)).unwrap();
        let visc = load(
            "dambreak",
            &[
                cells.clone(),
                "fluid.liquid.viscosity=1e-3".into(),
                "fluid.gas.viscosity=1.8e-5".into(),
            ],
        );
        skip_table(
            &format!("No particles: no rigid-body world; zero viscosity: no viscous terms (dam break {n}², 100 steps from t = 0)"),
            vec![
                ("dambreak", db),
                ("dambreak + 1 far-away particle", with),
                ("dambreak, μ = 1e-3 (liquid), 1.8e-5 (gas)", visc),
            ],
            100,
            5,
        );
    }
    // output work: the same run with frames every 1 ms, every 10 ms, and only at the end,
    // against the bare step loop
    println!("\nNo output work between frames (dam break 64² to t = 0.3 s, through `run::execute` with the recording, best of 3)\n");
    println!("| output_interval | frames | steps | run [s] | per step [µs] | recording [s] | ratio (per step) to the bare step loop | cost per frame [ms] |");
    println!("|---|---|---|---|---|---|---|---|");
    let bare = load(
        "dambreak",
        &["fluid.cells=[64,64]".into(), "time.end=0.3".into()],
    );
    let mut loop_best = (f64::INFINITY, 0u64);
    let dir = std::env::temp_dir().join(format!("study-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let intervals = ["0.3", "0.01", "0.001"];
    let mut best = vec![(f64::INFINITY, 0u64, 0usize, 0.0); intervals.len()];
    for _ in 0..3 {
        let mut sim = Simulation::new(bare.scene.clone());
        let t0 = Instant::now();
        while sim.t < 0.3 - 1e-12 {
            sim.step().expect("step");
        }
        let wall = t0.elapsed().as_secs_f64();
        if wall < loop_best.0 {
            loop_best = (wall, sim.steps);
        }
        for (k, oi) in intervals.iter().enumerate() {
            let opts = sieveflow::run::RunOptions {
                case: repository().join("cases/dambreak.toml"),
                out: Some(dir.join("run.mcap")),
                summary: None,
                sets: vec![
                    "fluid.cells=[64,64]".into(),
                    "time.end=0.3".into(),
                    format!("time.output_interval={oi}"),
                ],
                quiet: true,
                progress: false,
                threads: Some(1),
                ..Default::default()
            };
            let c = sieveflow::run::load(&opts).expect("case");
            let flag = std::sync::atomic::AtomicBool::new(false);
            let (summary, outputs) = sieveflow::run::execute(&opts, c, &flag).expect("run");
            if outputs.run_seconds < best[k].0 {
                best[k] = (
                    outputs.run_seconds,
                    summary.steps,
                    summary.frames.len(),
                    outputs.record_seconds,
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let base = loop_best.0 / loop_best.1 as f64;
    println!(
        "| (bare `Simulation::step` loop, no frames) | 0 | {} | {:.3} | {:.1} | – | 1.00 | – |",
        loop_best.1,
        loop_best.0,
        1e6 * base
    );
    for (k, oi) in intervals.iter().enumerate() {
        let (run, steps, frames, rec) = best[k];
        println!(
            "| {oi} | {frames} | {steps} | {run:.3} | {:.1} | {rec:.3} | {:.2} | {:.2} |",
            1e6 * run / steps as f64,
            run / steps as f64 / base,
            1e3 * (run - steps as f64 * base) / frames as f64
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The plot

fn panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    title: &str,
    y_desc: &str,
    series: &[(&str, &[Point], RGBColor)],
) -> Result<(), String> {
    let pts = series.iter().flat_map(|s| s.1.iter());
    let (mut w0, mut w1, mut e0, mut e1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for p in pts {
        if p.wall > 0.0 && p.error > 0.0 {
            w0 = w0.min(p.wall);
            w1 = w1.max(p.wall);
            e0 = e0.min(p.error);
            e1 = e1.max(p.error);
        }
    }
    if !w0.is_finite() {
        return Ok(());
    }
    let err = |e: DrawingAreaErrorKind<_>| format!("drawing: {e:?}");
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 15))
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(
            (w0 / 2.0..w1 * 2.0).log_scale(),
            (e0 / 3.0..e1 * 3.0).log_scale(),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc("wall time [s]")
        .y_desc(y_desc)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    for (name, points, color) in series {
        let xy: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.wall > 0.0 && p.error > 0.0)
            .map(|p| (p.wall, p.error))
            .collect();
        chart
            .draw_series(LineSeries::new(xy.clone(), color.stroke_width(2)))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        chart
            .draw_series(xy.iter().map(|&p| Circle::new(p, 4, color.filled())))
            .map_err(err)?;
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.wall > 0.0 && p.error > 0.0)
                    .map(|p| {
                        Text::new(
                            format!(" {}", p.label),
                            (p.wall, p.error),
                            ("sans-serif", 11).into_font().color(color),
                        )
                    }),
            )
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}

fn main() -> ExitCode {
    // one thread, as the tables say (SIEVEFLOW_THREADS=N for more)
    sieveflow::par::global_from_env();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut only: Option<String> = None;
    let mut fine = false;
    let mut png = PathBuf::from("out/study.png");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--only" => only = it.next().cloned(),
            "--fine" => fine = true,
            "--png" => png = it.next().map(PathBuf::from).unwrap_or(png),
            _ => {
                eprintln!("usage: study [--only osc|dam|fig3|skip] [--fine] [--png FILE]");
                return ExitCode::from(2);
            }
        }
    }
    if plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .is_err()
    {
        eprintln!("error: the embedded font did not load");
        return ExitCode::from(1);
    }
    let want = |s: &str| only.as_deref().is_none_or(|o| o == s);
    let (mut osc, mut mm, mut dam_fine, mut f3) = (vec![], vec![], vec![], vec![]);
    if want("osc") {
        osc = study_oscillator();
    }
    if want("dam") {
        (mm, dam_fine) = study_dam_break(fine);
    }
    if want("fig3") {
        f3 = study_fig3(fine);
    }
    if only.as_deref() == Some("skip") {
        study_skips();
        return ExitCode::SUCCESS;
    }

    if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
        let _ = std::fs::create_dir_all(dir);
    }
    let root = BitMapBackend::new(&png, (1500, 520)).into_drawing_area();
    let result = (|| -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| format!("{e:?}"))?;
        let panels = root.split_evenly((1, 3));
        let (mut c1, mut c4): (Vec<Point>, Vec<Point>) =
            osc.into_iter().partition(|p| p.label.starts_with("c1"));
        for p in c1.iter_mut().chain(c4.iter_mut()) {
            p.label = p.label[3..].to_string(); // the time step
        }
        panel(
            &panels[0],
            "(a) oscillator: error vs wall time",
            "max |x − x_exact| / r(0)",
            &[
                ("c = √(2km)", &c1, RGBColor(31, 119, 180)),
                ("c = √(2km)/4", &c4, RGBColor(214, 39, 40)),
            ],
        )?;
        panel(
            &panels[1],
            "(b) dam break to 0.4 s",
            "error",
            &[
                ("front vs Martin & Moyce", &mm, RGBColor(31, 119, 180)),
                ("φ vs finest grid (L1)", &dam_fine, RGBColor(44, 160, 44)),
            ],
        )?;
        let mut groups: Vec<Vec<Point>> = (0..4).map(|_| Vec::new()).collect();
        for mut p in f3 {
            let k = usize::from(p.label.starts_with("dem")) * 2
                + usize::from(p.label.ends_with("half"));
            p.label = p.label.split(' ').nth(1).unwrap_or("").to_string(); // the grid
            groups[k].push(p);
        }
        panel(
            &panels[2],
            "(c) fig3 at 0.35 s vs the finest run",
            "max particle position error / d",
            &[
                (
                    &format!("rapier, {}", setting_label("default")),
                    &groups[0],
                    RGBColor(31, 119, 180),
                ),
                (
                    &format!("rapier, {}", setting_label("half")),
                    &groups[1],
                    RGBColor(255, 127, 14),
                ),
                (
                    &format!("DEM, {}", setting_label("default")),
                    &groups[2],
                    RGBColor(44, 160, 44),
                ),
                (
                    &format!("DEM, {}", setting_label("half")),
                    &groups[3],
                    RGBColor(148, 103, 189),
                ),
            ],
        )?;
        root.present().map_err(|e| format!("{e:?}"))
    })();
    match result {
        Ok(()) => {
            println!("\nplot: {}", png.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
