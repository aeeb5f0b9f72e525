//! Stability under stress, the long runs: a 10-second sloshing run with particles
//! (about 7 s), the dam break to t = 1 s at 128² (about 5 s each): its liquid speed after
//! every step, and its frames' `max_speed` against Basilisk's; behind `#[ignore]`
//! (`cargo test --release --test stress_dam_break -- --ignored --nocapture`), the same two at
//! 256². The liquid speed and the sloshing are checked after every step
//! (tests/common/stress.rs), the frame speed at the frames, as the summary has it.

mod common;

use common::stress::{run_checked, where_fastest, Stats, RAPIER_ALLOWED};
use sieveflow::output::{FrameSink, View};
use sieveflow::sim::Simulation;
use sieveflow::summary::Frame;
use std::sync::atomic::AtomicBool;

#[test]
fn ten_seconds_of_sloshing_with_particles() {
    let text = r#"
title = "sloshing: a step of liquid collapses and sloshes between the walls, with 3 disks"
[domain]
size = [1.0, 1.0]
gravity = [0.0, -9.81]
[time]
end = 10.0
output_interval = 0.5
[fluid]
cells = [64, 64]
liquid = { density = 1000.0, viscosity = 1.0e-3 }
gas = { density = 1.0, viscosity = 1.8e-5 }
[[fluid.liquid_boxes]]
min = [0.0, 0.0]
max = [1.0, 0.3]
[[fluid.liquid_boxes]]
min = [0.0, 0.3]
max = [0.4, 0.6]
[trapping]
diameter = 0.1
density = 1200.0
stiffness = 1.0e4
damping_ratio = 0.1767767
initial_sag = true
[[particles]]
kind = "moving"
diameter = 0.1
density = 1500.0
center = [0.15, 0.45]
[[particles]]
kind = "moving"
diameter = 0.08
density = 500.0
center = [0.7, 0.2]
[[particles]]
kind = "trapping"
center = [0.85, 0.15]
[contact]
restitution = 0.5
friction = 0.3
"#;
    let c = common::load_text(text, &[]);
    let started = std::time::Instant::now();
    let mut next = 0.5;
    let mut window = 0.0f64;
    let mut after_impact = 0.0f64;
    let (sim, st, r) = run_checked(&c, |sim| {
        window = window.max(sim.fluid.as_ref().unwrap().max_speed());
        if sim.t > 1.5 {
            after_impact = after_impact.max(sim.fluid.as_ref().unwrap().max_speed());
        }
        if sim.t >= next - 1e-9 {
            let f = sim.fluid.as_ref().unwrap();
            let b = sim.bodies.as_ref().unwrap();
            eprintln!(
                "t = {:.1} s: max speed over the last 0.5 s {window:.2} m/s, KE {:.3} J/m, light disk y {:.3} m, heavy ({:.3}, {:.3}) m",
                sim.t,
                f.kinetic_energy() + b.particles.kinetic_energy(),
                b.state(1).y,
                b.state(0).x,
                b.state(0).y
            );
            window = 0.0;
            next += 0.5;
        }
    });
    eprintln!(
        "10 s sloshing: {} steps in {:.1} s wall; largest fluid speed {:.2} m/s, particle speed {:.2} m/s, \
         liquid volume drift {:.1e}, pair overlap {:.4} (r1 + r2), wall {:.4} r, trapping displacement {:.4} m",
        st.steps,
        started.elapsed().as_secs_f64(),
        st.max_speed,
        st.max_particle_speed,
        st.volume_drift,
        st.pair_overlap,
        st.wall_overlap,
        st.max_displacement
    );
    r.unwrap_or_else(|e| panic!("{e:?}"));
    // stepped without `run`, the last step is not shortened to land on the end time
    assert!(sim.t >= 10.0 - 1e-12 && sim.t < 10.0 + c.scene.max_dt);
    assert!(st.volume_drift < 1e-10);
    assert!(st.pair_overlap < RAPIER_ALLOWED && st.wall_overlap < 2.0 * RAPIER_ALLOWED);
    // The collapse of the step hits the right wall at t ≈ 0.4 s and the gas squeezed there
    // reaches 14 m/s (t < 1 s), the dam break's gas bursts (docs/validation.md, stress); after
    // that the sloshing stays physical (measured ≤ 7.9 m/s in 1–1.5 s, ≤ 4.7 m/s after).
    assert!(
        after_impact < 10.0,
        "fluid speed {after_impact} m/s after t = 1.5 s"
    );
    // the heavy disk rolls on the floor, its centre a radius above it
    let y = sim.bodies.as_ref().unwrap().state(0).y;
    assert!((y - 0.05).abs() < 2e-3, "heavy disk at y = {y}");
}

/// The dam break (`cases/dambreak.toml`) to t = 1 s at n², the largest speed after every
/// step and at every frame (the summary's `max_speed`), with where it is; returns the run's
/// measurements (`max_speed`, gas included, and `max_liquid_speed`).
fn dam_break_speeds(n: usize) -> Stats {
    let cells = format!("fluid.cells=[{n},{n}]");
    let c = common::load("dambreak", &[&cells, "time.end=1.0"]);
    let started = std::time::Instant::now();
    let mut worst = (0.0, 0.0, 0, 0, 0.0, 0.0);
    let mut window = (0.0, 0.0, 0, 0, 0.0, 0.0);
    let mut next = 0.05;
    let (_sim, st, r) = run_checked(&c, |sim| {
        let w = where_fastest(sim.fluid.as_ref().unwrap());
        if w.0 > window.0 {
            window = (w.0, sim.t, w.1, w.2, w.3, w.4);
        }
        if w.0 > worst.0 {
            worst = window;
        }
        if sim.t >= next - 1e-9 {
            let (s, t, i, j, phi, _) = window;
            eprintln!(
                "{n}²: t ≤ {:.2} s: largest speed {s:.2} m/s at t = {t:.4} s, cell ({i}, {j}), phi {phi:.2e}",
                sim.t
            );
            window = (0.0, 0.0, 0, 0, 0.0, 0.0);
            next += 0.05;
        }
    });
    r.unwrap_or_else(|e| panic!("{e:?}"));
    let (s, t, i, j, phi, _) = worst;
    eprintln!(
        "{n}²: {} steps, {:.1} s wall; largest speed {s:.2} m/s at t = {t:.4} s in cell ({i}, {j}), phi = {phi:.2e}; largest liquid speed {:.2} m/s",
        st.steps,
        started.elapsed().as_secs_f64(),
        st.max_liquid_speed
    );
    st
}

/// The liquid itself (φ > ½) stays below 10 m/s to t = 1 s: the run-up jet on the right wall
/// is its fastest part (7.3 m/s at 128², 9.2 m/s at 256²; twice the 3.5 m/s surge, as the
/// thin jet of a wall impact is; more than 10 m/s at 512², so no test there). A bound on the
/// liquid, not on the gas beside it: see docs/validation.md, stress, for why the gas speed
/// is not grid-converged.
fn dam_break_liquid_speed(n: usize) {
    let st = dam_break_speeds(n);
    assert!(
        st.max_liquid_speed < 10.0,
        "{n}²: largest liquid speed {:.2} m/s",
        st.max_liquid_speed
    );
    assert!(
        st.volume_drift < 1e-10,
        "{n}²: liquid volume drift {:e}",
        st.volume_drift
    );
}

#[test]
fn dam_break_liquid_speed_stays_below_10_m_s_at_128() {
    dam_break_liquid_speed(128);
}

#[test]
#[ignore = "long (1.1 minutes)"]
fn dam_break_liquid_speed_stays_below_10_m_s_at_256() {
    dam_break_liquid_speed(256);
}

/// Basilisk on the same case (`cases/dambreak.toml` to t = 1 s, sampled every 0.01 s): the
/// largest speed of its frames, gas included, at 128² and 256² (in the liquid it reaches 8.2
/// and 12.8 m/s). The gas speed is not grid-converged in either code (a gap closing over a
/// gas pocket drives it, docs/validation.md, stress), so the bound is a reference solver's
/// value at the same grid, not a physical one.
const BASILISK_FRAME_MAX_SPEED: [(usize, f64); 2] = [(128, 19.0), (256, 22.7)];

/// A frame's `max_speed` and `max_liquid_speed` (the summary's), with where the fastest
/// cell is.
#[derive(Clone, Copy)]
struct FrameSpeed {
    t: f64,
    speed: f64,
    liquid: f64,
    cell: [usize; 2],
    phi: f64,
}

struct FrameSpeeds(Vec<FrameSpeed>);

impl FrameSink for FrameSpeeds {
    fn frame(&mut self, view: &View, f: &Frame) {
        let (_, i, j, phi, _) = where_fastest(view.fluid.expect("a fluid"));
        self.0.push(FrameSpeed {
            t: f.t,
            speed: f.max_speed.expect("a fluid"),
            liquid: f.max_liquid_speed.expect("a fluid"),
            cell: [i, j],
            phi,
        });
    }
}

/// The dam break to t = 1 s at n², run as the command line runs it (frames every 0.01 s,
/// the steps landing on them): the largest frame `max_speed` (gas included; not the
/// per-step maximum) is no higher than Basilisk's at the same grid.
fn dam_break_frame_max_speed(n: usize) {
    let basilisk = BASILISK_FRAME_MAX_SPEED
        .iter()
        .find(|b| b.0 == n)
        .unwrap()
        .1;
    let cells = format!("fluid.cells=[{n},{n}]");
    let c = common::load("dambreak", &[&cells, "time.end=1.0"]);
    assert_eq!(c.scene.output_interval, 0.01, "Basilisk's sampling");
    let started = std::time::Instant::now();
    let mut sim = Simulation::new(c.scene.clone());
    let mut frames = FrameSpeeds(Vec::new());
    sim.run(&mut frames, &AtomicBool::new(false))
        .unwrap_or_else(|e| panic!("{e:?}"));
    let frames = frames.0;
    assert_eq!(frames.len(), 101);
    let fastest =
        |k: fn(&FrameSpeed) -> f64| *frames.iter().max_by(|a, b| k(a).total_cmp(&k(b))).unwrap();
    let FrameSpeed {
        t,
        speed,
        cell: [i, j],
        phi,
        ..
    } = fastest(|f| f.speed);
    let FrameSpeed {
        t: t_liquid,
        liquid,
        ..
    } = fastest(|f| f.liquid);
    eprintln!(
        "{n}²: {} steps, {:.1} s wall; largest frame max_speed {speed:.2} m/s at t = {t:.2} s in cell \
         ({i}, {j}), phi {phi:.2e} (Basilisk {basilisk} m/s); largest frame max_liquid_speed \
         {liquid:.2} m/s at t = {t_liquid:.2} s",
        sim.steps,
        started.elapsed().as_secs_f64()
    );
    assert!(
        speed <= basilisk,
        "{n}²: frame max_speed {speed:.2} m/s at t = {t:.2} s, above Basilisk's {basilisk} m/s"
    );
}

#[test]
fn dam_break_frame_max_speed_within_basilisk_at_128() {
    dam_break_frame_max_speed(128);
}

#[test]
#[ignore = "long (72 s in release mode)"]
fn dam_break_frame_max_speed_within_basilisk_at_256() {
    dam_break_frame_max_speed(256);
}
