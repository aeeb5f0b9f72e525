//! The coupled step with about a thousand particles in the box against the same flow
//! without them, at 65 536 cells (256²), on one thread: the filtration target is a step at
//! most 1.5× the particle-free one (docs/performance.md, "Filtration").
//!
//! The flow: a 1 m box, liquid 0.6 m deep entering on the left at 0.1 m/s and leaving into
//! a reservoir on the right, open top. The particles: 1000 disks of 12 mm (3 cells), σ =
//! 1050 kg/m³, on a lattice 21 mm apart in the liquid, carried by the flow; with them, 11
//! trapping disks across the channel at x = 0.9 m. Both scenes are stepped 20 times first,
//! so the flow is going and the particles touch.
use criterion::{criterion_group, criterion_main, Criterion};
use sieveflow::case;
use sieveflow::sim::Simulation;
use std::time::Duration;

const FLOW: &str = r#"
[domain]
size = [1.0, 1.0]
gravity = [0.0, -9.81]
[time]
end = 100.0
output_interval = 100.0
[fluid]
cells = [256, 256]
walls = "no-slip"
liquid = { density = 1000.0, viscosity = 1.0e-3 }
gas = { density = 1.0, viscosity = 1.8e-5 }
[[fluid.liquid_boxes]]
min = [0.0, 0.0]
max = [1.0, 0.6]
[fluid.boundaries]
left = { kind = "inflow", velocity = 0.1, span = [0.0, 0.6] }
right = { kind = "open", level = 0.6 }
top = { kind = "open" }
[trapping]
diameter = 0.04
density = 1200.0
stiffness = 1.0e5
damping_ratio = 0.7
rest_length = 0.0
[moving]
diameter = 0.012
density = 1050.0
"#;

/// The flow, with `n` moving disks on a lattice (and the trapping column) when n > 0.
fn scene(n: usize, model: &str) -> Simulation {
    let mut text = format!("{FLOW}\n[contact]\nmodel = \"{model}\"\n");
    if n > 0 {
        for k in 0..11 {
            let y = 0.03 + 0.052 * k as f64;
            text += &format!("[[particles]]\nkind = \"trapping\"\ncenter = [0.9, {y}]\n");
        }
        let (cols, pitch) = (40, 0.021);
        for k in 0..n {
            let (i, j) = (k % cols, k / cols);
            let (x, y) = (0.02 + pitch * i as f64, 0.02 + pitch * j as f64);
            text += &format!("[[particles]]\nkind = \"moving\"\ncenter = [{x}, {y}]\n");
        }
    }
    let loaded = case::load_str("filtration bench", &text, &[]).expect("the bench's case");
    let mut sim = Simulation::new(loaded.scene);
    for _ in 0..20 {
        sim.step().expect("a stable start");
    }
    sim
}

fn step(c: &mut Criterion) {
    let pool = sieveflow::par::pool(1).expect("a one-thread pool");
    let mut group = c.benchmark_group("filtration_step_256x256");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(2));
    for (name, n, model) in [
        ("no_particles", 0, "rapier"),
        ("1000_particles_rapier", 1000, "rapier"),
        ("1000_particles_dem", 1000, "dem"),
    ] {
        let mut sim = pool.install(|| scene(n, model));
        group.bench_function(name, |b| {
            b.iter(|| pool.install(|| sim.step().expect("a stable step")))
        });
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
