//! The two contact models on the same scenes: `cargo bench --bench contact`.
//!
//! Scenes (d = 1 cm ± 0 %, ρ = 2500 kg/m³, e = 0.5, μ = 0.5, g = 9.81, caller step 1 ms):
//!  * `rest/N`: N disks on a square lattice, touching, between walls that fit the lattice
//!    exactly: a pile at rest (every disk in 2–4 contacts). One iteration = 10 ms of
//!    simulated time on a persistent state.
//!  * `collapse/N`: N disks on a loose lattice (pitch 1.15 d, jittered) against the left
//!    wall of a wide box, released; one iteration = the first 20 ms from a fresh state
//!    (the setup is not timed).
//!
//! Throughput is reported in simulated milliseconds per second of wall time: the wall time
//! per simulated second is 1000 / throughput (docs/performance.md, "Contact models").

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use sieveflow::case::load_str;
use sieveflow::contact::Bodies;
use sieveflow::scene::Scene;
use std::time::Duration;

const D: f64 = 0.01;
const DT: f64 = 1e-3;

fn scene_text(model: &str, size: [f64; 2], centers: &[[f64; 2]]) -> Scene {
    let mut t = format!(
        "[domain]\nsize = [{}, {}]\ngravity = [0.0, -9.81]\n[time]\nend = 1.0\noutput_interval = 0.1\n\
         [contact]\nmodel = \"{model}\"\nrestitution = 0.5\nfriction = 0.5\n",
        size[0], size[1]
    );
    for c in centers {
        t += &format!(
            "[[particles]]\nkind = \"moving\"\ncenter = [{}, {}]\ndiameter = {D}\ndensity = 2500.0\n",
            c[0], c[1]
        );
    }
    load_str("bench", &t, &[]).expect("bench scene").scene
}

/// (columns, rows) of each scene size.
fn shape(n: usize) -> (usize, usize) {
    match n {
        8 => (4, 2),
        64 => (8, 8),
        512 => (32, 16),
        _ => unreachable!(),
    }
}

fn rest(model: &str, n: usize) -> Scene {
    let (cols, rows) = shape(n);
    let pitch = D * (1.0 + 1e-6);
    let centers: Vec<[f64; 2]> = (0..rows)
        .flat_map(|r| {
            (0..cols).map(move |c| {
                [
                    0.5 * pitch + c as f64 * pitch,
                    0.5 * pitch + r as f64 * pitch,
                ]
            })
        })
        .collect();
    scene_text(
        model,
        [cols as f64 * pitch * (1.0 + 1e-6), rows as f64 * D * 1.5],
        &centers,
    )
}

fn collapse(model: &str, n: usize) -> Scene {
    let (cols, rows) = shape(n);
    let (cols, rows) = (rows, cols); // tall columns
    let pitch = 1.15 * D;
    let mut state = 12345u64;
    let mut rand = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut centers = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            centers.push([
                0.5 * pitch + c as f64 * pitch + 0.1 * D * rand(),
                0.5 * pitch + r as f64 * pitch + 0.1 * D * rand(),
            ]);
        }
    }
    let h = rows as f64 * pitch * 1.2;
    scene_text(model, [(cols as f64 * pitch * 4.0).max(h), h], &centers)
}

fn bench(c: &mut Criterion) {
    for (kind, sim_ms) in [("rest", 10u64), ("collapse", 20)] {
        let mut g = c.benchmark_group(format!("contact/{kind}"));
        g.sample_size(10)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(3))
            .throughput(Throughput::Elements(sim_ms));
        for n in [8usize, 64, 512] {
            for model in ["rapier", "dem"] {
                let make = || match kind {
                    "rest" => rest(model, n),
                    _ => collapse(model, n),
                };
                let steps = (sim_ms as f64 * 1e-3 / DT).round() as usize;
                let id = format!("{model}/{n}");
                if kind == "rest" {
                    let mut b = Bodies::from_scene(&make());
                    g.bench_function(&id, |bch| {
                        bch.iter(|| {
                            for _ in 0..steps {
                                b.advance(DT);
                            }
                        })
                    });
                } else {
                    let sc = make();
                    g.bench_function(&id, |bch| {
                        bch.iter_batched(
                            || Bodies::from_scene(&sc),
                            |mut b| {
                                for _ in 0..steps {
                                    b.advance(DT);
                                }
                                b
                            },
                            BatchSize::PerIteration,
                        )
                    });
                }
            }
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
