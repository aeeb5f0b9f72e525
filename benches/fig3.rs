//! The whole fig3 case (`cases/fig3.toml`, its default 128² grid and 8 particles) to
//! t = 0.35 s, the paper's instant, through `run::execute` as the command line runs it:
//! load, simulate, record the MCAP (into a temporary directory). The target: under 2 s on
//! one core (docs/performance.md, with the numbers).
use criterion::{criterion_group, criterion_main, Criterion};
use sieveflow::run::{self, RunOptions};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

fn fig3(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("sieveflow-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let opts = RunOptions {
        case: PathBuf::from("cases/fig3.toml"),
        out: Some(dir.join("fig3.mcap")),
        sets: vec!["time.end=0.35".into()],
        quiet: true,
        // one thread, as docs/performance.md's table of targets was measured
        threads: Some(1),
        ..RunOptions::default()
    };
    let mut group = c.benchmark_group("case");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(1));
    group.bench_function("fig3_to_0.35s_with_recording", |b| {
        b.iter(|| {
            let loaded = run::load(&opts).expect("cases/fig3.toml");
            run::execute(&opts, loaded, &AtomicBool::new(false)).expect("fig3 run")
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, fig3);
criterion_main!(benches);
