//! One fluid step of the dam break at 64² … 512², and the projection alone (the Poisson
//! solve, warm-started from the previous step's pressure, with its set-up and velocity
//! correction) on the same states. The per-phase split over a whole run comes from
//! `cargo run --release -p sieveflow-tools --bin fluid_profile`. Numbers: docs/performance.md.
use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BatchSize, BenchmarkGroup, BenchmarkId, Criterion, Throughput,
};
use sieveflow::case;
use sieveflow::fluid::Fluid;
use std::path::Path;
use std::time::Duration;

fn dam_break(n: usize) -> Fluid {
    let sets = vec![format!("fluid.cells=[{n},{n}]")];
    let c = case::load(Path::new("cases/dambreak.toml"), &sets).expect("cases/dambreak.toml");
    let scene = c.scene;
    let mut f = Fluid::new(scene.fluid.as_ref().unwrap(), scene.size, scene.gravity);
    // Let the column start to fall so the interface is not a straight line.
    for _ in 0..20 {
        let dt = f.stable_dt().min(1e-3);
        f.step(dt);
    }
    f
}

/// 10 samples over 4 s after 1 s of warm-up: the grids up to 512² fit in that.
fn configure(group: &mut BenchmarkGroup<'_, WallTime>) {
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
}

fn fluid_step(c: &mut Criterion) {
    // one thread, as docs/performance.md's table (SIEVEFLOW_THREADS=N for more)
    sieveflow::par::global_from_env();
    let mut group = c.benchmark_group("fluid_step");
    configure(&mut group);
    for n in [64, 128, 256, 512] {
        let mut f = dam_break(n);
        group.throughput(Throughput::Elements((n * n) as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                let dt = f.stable_dt().min(1e-3);
                f.step(dt)
            })
        });
    }
    group.finish();
}

/// The projection of one step: the state after the step's prediction is cloned outside
/// the timing, so every sample solves the same warm-started problem.
fn projection(c: &mut Criterion) {
    sieveflow::par::global_from_env();
    let mut group = c.benchmark_group("projection");
    configure(&mut group);
    for n in [64, 128, 256, 512] {
        let mut f = dam_break(n);
        let dt = f.stable_dt().min(1e-3);
        f.predict(dt);
        group.throughput(Throughput::Elements((n * n) as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_batched(
                || f.clone(),
                |mut g| {
                    g.project(dt);
                    g
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, fluid_step, projection);
criterion_main!(benches);
