//! Phase timing of the dam break: cargo run --release -p sieveflow-tools --bin fluid_profile -- N T_END [KEY=VALUE...]
//! (wall time, per-cell cost, CG iterations, max speed and max liquid speed, volume drift,
//! front error). Environment: WHERE=1 prints where the largest speed is every EVERY steps
//! (default 100) from t = AFTER on (default 0); PATCH=k adds the φ and cell velocities of the
//! (2k + 1)² cells around it. SIEVEFLOW_THREADS=N steps on N threads (default 1; the 1-vs-N
//! table: the thread_scaling tool).
use sieveflow::case;
use sieveflow::sim::Simulation;
use std::time::Instant;

fn main() {
    let threads = sieveflow::par::global_from_env();
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(128);
    let t_end: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.35);
    let mut sets = vec![
        format!("fluid.cells=[{n},{n}]"),
        format!("time.end={t_end}"),
    ];
    sets.extend(args.iter().skip(3).cloned());
    let c = case::load(std::path::Path::new("cases/dambreak.toml"), &sets).expect("case");
    let mut sim = Simulation::new(c.scene);
    let start = Instant::now();
    let mut iters = 0usize;
    let mut max_speed: f64 = 0.0;
    let mut max_liquid: f64 = 0.0;
    let mut front = vec![(0.0, sim.fluid.as_ref().unwrap().front_x())];
    let every: u64 = std::env::var("EVERY")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100)
        .max(1);
    let after: f64 = std::env::var("AFTER")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    while sim.t < t_end - 1e-12 {
        sim.step().expect("step");
        let f = sim.fluid.as_ref().unwrap();
        iters += f.pressure_iterations();
        max_speed = max_speed.max(f.max_speed());
        max_liquid = max_liquid.max(f.max_liquid_speed());
        front.push((sim.t, f.front_x()));
        if std::env::var("WHERE").is_ok() && sim.t >= after && sim.steps % every == 0 {
            let g = *f.grid();
            let (best, [ai, aj]) = f.fastest_cell(|_| true);
            let at = (ai, aj);
            let phi = f.liquid_fraction()[g.c(ai, aj)];
            println!(
                "t={:.3} max {best:.2} at cell {at:?} phi={phi:.3} liquid {:.2} front={:.3}",
                sim.t,
                f.max_liquid_speed(),
                f.front_x()
            );
            if let Some(k) = std::env::var("PATCH")
                .ok()
                .and_then(|s| s.parse::<isize>().ok())
            {
                // φ and cell velocity (u, v) around the fastest cell, top row first.
                for jj in (-k..=k).rev() {
                    let mut line = String::new();
                    for ii in -k..=k {
                        let (a, b) = (at.0 as isize + ii, at.1 as isize + jj);
                        if a < 0 || b < 0 || a >= g.nx as isize || b >= g.ny as isize {
                            line.push_str("        .        ");
                            continue;
                        }
                        let c = g.c(a as usize, b as usize);
                        let [ux, vy] = f.cell_velocity(a as usize, b as usize);
                        line.push_str(&format!(
                            " {:4.2}/{:5.1},{:5.1}",
                            f.liquid_fraction()[c],
                            ux,
                            vy
                        ));
                    }
                    println!("{line}");
                }
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let f = sim.fluid.as_ref().unwrap();
    let (lo, hi) = f.phi_range();
    let ps = f.phase_seconds;
    use sieveflow::validation::{martin_moyce_front_error, GATE_DELAY_T};
    println!(
        "front error vs Martin & Moyce: {:.4} (T delayed {GATE_DELAY_T}), {:.4} (undelayed)",
        martin_moyce_front_error(&front, 0.3, 1.0, 9.81, GATE_DELAY_T),
        martin_moyce_front_error(&front, 0.3, 1.0, 9.81, 0.0)
    );
    println!(
        "phases [s]: vof {:.3} momentum {:.3} forces {:.3} pressure {:.3}",
        ps[0], ps[1], ps[2], ps[3]
    );
    println!(
        "n={n} threads={threads} steps={} wall={wall:.3}s per-step={:.3}ms ns/cell/step={:.1} mean-cg-iters={:.2} max_speed={max_speed:.2} max_liquid_speed={max_liquid:.2} front={:.4} dV/V={:.2e} phi=[{lo:.2e}, {:.12}]",
        sim.steps,
        1e3 * wall / sim.steps as f64,
        1e9 * wall / (sim.steps as f64 * (n * n) as f64),
        iters as f64 / sim.steps as f64,
        f.front_x(),
        f.liquid_volume() / f.initial_volume() - 1.0,
        hi
    );
}
