//! Thread scaling of the dam break (`cases/dambreak.toml`), `Simulation::step` alone (no
//! recording): cargo run --release -p sieveflow-tools --bin thread_scaling -- [T_END] [N...]
//! (default 0.6 s at 128 256 512). Environment: THREADS (default "1,2"), REPEAT (default
//! 1; the best of REPEAT runs, thread counts interleaved so the machine's load hits them
//! alike). Prints docs/performance.md's table: wall time per thread count, the speed-up
//! against the first, the parallel fraction it implies (Amdahl) and what that predicts for
//! 8 and 16 cores; then the phases of each run. Checks that every thread count ends in the
//! same state bit for bit.
use sieveflow::case;
use sieveflow::sim::Simulation;
use std::time::Instant;

/// (wall [s], steps, the phases' seconds, a fingerprint of the end state).
fn run(n: usize, t_end: f64, threads: usize) -> (f64, u64, [f64; 4], [u64; 3]) {
    let sets = [
        format!("fluid.cells=[{n},{n}]"),
        format!("time.end={t_end}"),
    ];
    let c = case::load(std::path::Path::new("cases/dambreak.toml"), &sets).expect("case");
    let pool = sieveflow::par::pool(threads).expect("thread pool");
    pool.install(|| {
        let mut sim = Simulation::new(c.scene);
        let start = Instant::now();
        while sim.t < t_end - 1e-12 {
            sim.step().expect("step");
        }
        let wall = start.elapsed().as_secs_f64();
        let f = sim.fluid.as_ref().expect("fluid");
        let print = [
            f.kinetic_energy(),
            f.liquid_volume(),
            f.pressure()[n * n / 2],
        ];
        (wall, sim.steps, f.phase_seconds, print.map(f64::to_bits))
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let t_end: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.6);
    let mut grids: Vec<usize> = args.iter().skip(2).filter_map(|s| s.parse().ok()).collect();
    if grids.is_empty() {
        grids = vec![128, 256, 512];
    }
    let threads: Vec<usize> = std::env::var("THREADS")
        .unwrap_or_else(|_| "1,2".into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let repeat: usize = std::env::var("REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
        .max(1);
    let head: Vec<String> = threads
        .iter()
        .map(|t| format!("{t} thread(s) [s]"))
        .collect();
    let mut table = vec![format!(
        "| grid | steps | {} | speed-up | parallel fraction | predicted 8 / 16 cores |",
        head.join(" | ")
    )];
    table.push(format!(
        "|---|---|{}---|---|---|",
        "---|".repeat(threads.len())
    ));
    let mut phases = Vec::new();
    for &n in &grids {
        let mut best = vec![(f64::INFINITY, 0, [0.0; 4]); threads.len()];
        let mut prints = Vec::new();
        for _ in 0..repeat {
            for (k, &t) in threads.iter().enumerate() {
                let (wall, steps, ph, print) = run(n, t_end, t);
                eprintln!("{n}² {t} thread(s): {wall:.3} s, {steps} steps");
                if wall < best[k].0 {
                    best[k] = (wall, steps, ph);
                }
                prints.push(print);
            }
        }
        assert!(
            prints.windows(2).all(|w| w[0] == w[1]),
            "{n}²: the end states differ between thread counts"
        );
        let (t1, tn, n_thr) = (
            best[0].0,
            best[best.len() - 1].0,
            threads[threads.len() - 1],
        );
        let s = t1 / tn;
        // Amdahl: S = 1 / ((1 − p) + p / n)  ⇒  p = (1 − 1/S) / (1 − 1/n)
        let p = if n_thr > threads[0] {
            (1.0 - 1.0 / s) / (1.0 - threads[0] as f64 / n_thr as f64)
        } else {
            0.0
        };
        let predict = |c: f64| 1.0 / ((1.0 - p) + p / c);
        let walls: Vec<String> = best.iter().map(|b| format!("{:.2}", b.0)).collect();
        table.push(format!(
            "| {n}² | {} | {} | {s:.2}× | {p:.3} | {:.1}× / {:.1}× |",
            best[0].1,
            walls.join(" | "),
            predict(8.0),
            predict(16.0)
        ));
        for (b, t) in best.iter().zip(&threads) {
            let ph = b.2;
            phases.push(format!(
                "| {n}² | {t} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                ph[0],
                ph[1],
                ph[2],
                ph[3],
                b.0 - ph.iter().sum::<f64>()
            ));
        }
    }
    println!("dam break to t = {t_end} s, Simulation::step alone, best of {repeat}:\n");
    println!("{}\n", table.join("\n"));
    println!("| grid | threads | VOF [s] | momentum [s] | gravity, viscosity [s] | pressure [s] | rest [s] |");
    println!("|---|---|---|---|---|---|---|");
    println!("{}", phases.join("\n"));
}
