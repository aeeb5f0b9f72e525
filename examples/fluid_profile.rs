//! Phase timing of the dam break (development aid): cargo run --release --example fluid_profile -- N T
use sieveflow::case;
use sieveflow::sim::Simulation;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(128);
    let t_end: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.35);
    let sets = vec![
        format!("fluid.cells=[{n},{n}]"),
        format!("time.end={t_end}"),
    ];
    let c = case::load(std::path::Path::new("cases/dambreak.toml"), &sets).expect("case");
    let mut sim = Simulation::new(c.scene);
    let start = Instant::now();
    let mut iters = 0usize;
    let mut max_speed: f64 = 0.0;
    while sim.t < t_end - 1e-12 {
        sim.step().expect("step");
        let f = sim.fluid.as_ref().unwrap();
        iters += f.pressure_iterations();
        max_speed = max_speed.max(f.max_speed());
    }
    let wall = start.elapsed().as_secs_f64();
    let f = sim.fluid.as_ref().unwrap();
    let (lo, hi) = f.phi_range();
    println!(
        "n={n} steps={} wall={wall:.3}s per-step={:.3}ms ns/cell/step={:.1} mean-cg-iters={:.2} max_speed={max_speed:.2} front={:.4} dV/V={:.2e} phi=[{lo:.2e}, {:.12}]",
        sim.steps,
        1e3 * wall / sim.steps as f64,
        1e9 * wall / (sim.steps as f64 * (n * n) as f64),
        iters as f64 / sim.steps as f64,
        f.front_x(),
        f.liquid_volume() / f.initial_volume() - 1.0,
        hi
    );
}
