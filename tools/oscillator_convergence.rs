//! Error of the paper's Section 3 oscillator against its analytical solution, for both
//! cases and both treatments of the Eq. 7 spring, at several time steps, with run time.
//!
//!   cargo run --release -p sieveflow-tools --bin oscillator_convergence
//!
//! Every step is an output frame (time.output_interval = dt), so the error is the maximum
//! over every step of |(x, y) − (x, y)_exact| over 2 s (5.2 natural periods), over r(0).
//! Run time: wall time of `Simulation::run` alone (best of three), including making a
//! frame every step. The table it prints is kept in docs/validation.md ("Section 3
//! oscillator").

use sieveflow::case;
use sieveflow::output::{FrameSink, View};
use sieveflow::particles::spring::damped_oscillator_exact;
use sieveflow::sim::Simulation;
use sieveflow::summary::Frame;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

struct MaxError {
    anchor: [f64; 2],
    start: [f64; 2],
    omega: f64,
    zeta: f64,
    max: f64,
}

impl FrameSink for MaxError {
    fn frame(&mut self, _view: &View, f: &Frame) {
        let p = &f.particles[0];
        let r0 = self.start[0] - self.anchor[0];
        let ex = damped_oscillator_exact(r0, self.omega, self.zeta, f.t);
        let e = ((p.x - self.anchor[0] - ex).powi(2) + (p.y - self.anchor[1]).powi(2)).sqrt();
        self.max = self.max.max(e / r0);
    }
}

struct Run {
    err: f64,
    steps: u64,
    wall: f64,
}

fn run(case_path: &Path, spring: &str, dt: f64) -> Result<Run, String> {
    let sets = vec![
        format!("solver.spring=\"{spring}\""),
        format!("time.max_dt={dt:e}"),
        format!("time.output_interval={dt:e}"),
    ];
    let loaded = case::load(case_path, &sets).map_err(|e| e.to_string())?;
    let p = loaded.scene.particles[0].clone();
    let (anchor, s) = (
        p.anchor().ok_or("no anchor")?,
        p.spring().ok_or("no spring")?,
    );
    let omega = (s.stiffness / p.mass()).sqrt();
    let zeta = s.damping / (2.0 * (s.stiffness * p.mass()).sqrt());
    let mut sink = MaxError {
        anchor,
        start: p.center,
        omega,
        zeta,
        max: 0.0,
    };
    let mut sim = Simulation::new(loaded.scene);
    let started = Instant::now();
    sim.run(&mut sink, &AtomicBool::new(false))
        .map_err(|e| format!("{e:?}"))?;
    Ok(Run {
        err: sink.max,
        steps: sim.steps,
        wall: started.elapsed().as_secs_f64(),
    })
}

fn main() {
    // the repository (the tools' package is its tools/)
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let dts = [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4, 5e-5, 2e-5, 1e-5];
    println!("| case | spring | dt [s] | steps | max error / r(0) | order | run time [s] |");
    println!("|---|---|---|---|---|---|---|");
    for name in ["oscillator_c1", "oscillator_c4"] {
        let path = root.join("cases").join(format!("{name}.toml"));
        for spring in ["exact", "rapier-joint"] {
            let mut prev: Option<(f64, f64)> = None;
            for &dt in &dts {
                // Best of three: the machine is shared, the error is deterministic.
                let best = (0..3)
                    .map(|_| run(&path, spring, dt))
                    .reduce(|a, b| match (a, b) {
                        (Ok(a), Ok(b)) => Ok(if b.wall < a.wall { b } else { a }),
                        (Err(e), _) | (_, Err(e)) => Err(e),
                    })
                    .unwrap_or_else(|| Err("no run".into()));
                match best {
                    Ok(r) => {
                        let order = prev
                            .map(|(pdt, perr)| {
                                format!("{:.2}", (perr / r.err).ln() / (pdt / dt).ln())
                            })
                            .unwrap_or_else(|| "".into());
                        println!(
                            "| {name} | {spring} | {dt:.1e} | {} | {:.2e} | {order} | {:.4} |",
                            r.steps, r.err, r.wall
                        );
                        prev = Some((dt, r.err));
                    }
                    Err(e) => println!("| {name} | {spring} | {dt:.1e} | failed: {e} |"),
                }
            }
        }
    }
}
