//! Chunk compression of the recording: file size and compression time for none / lz4 / zstd
//! (docs/performance.md, "zstd, not lz4"). A measurement, not a check:
//!
//!     cargo run --release -p sieveflow-tools --bin compression                 # synthetic, 100²
//!     cargo run --release -p sieveflow-tools --bin compression -- --cells 200
//!     cargo run --release -p sieveflow-tools --bin compression -- out/fig3.mcap
//!
//! Without a recording it writes and measures a synthetic dam break (`--cells` N a side,
//! default 100, 71 frames = 0.35 s at 5 ms, to `out/dam_break_N.mcap`): the liquid column
//! collapsing, hydrostatic pressure plus a dynamic part, smooth velocities, four disks, at
//! full FLOAT32 precision. Every message of the input is re-written with the `mcap` crate's
//! writer (1 MiB chunks, default levels) into memory, so only the compression differs.

use sieveflow::output::FrameSink;
use sieveflow::record::grid::FluidFields;
use sieveflow::record::Recorder;
use sieveflow::sim::Simulation;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn synthetic_dam_break(out: &Path, n: usize, frames: usize) {
    // The repository's cases/, found from the tools' folder.
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/oscillator_c4.toml");
    let loaded = sieveflow::case::load(&case, &[]).unwrap();
    let sim = Simulation::new(loaded.scene.clone());
    let mut rec = Recorder::create(out, &loaded.path, &loaded.effective_toml).unwrap();
    let h = 1.0 / n as f64;
    let cells = n * n;
    let (mut phi, mut p, mut alpha, mut u, mut v) = (
        vec![0.0; cells],
        vec![0.0; cells],
        vec![0.0; cells],
        vec![0.0; cells],
        vec![0.0; cells],
    );
    let disks = [(0.55, 0.05), (0.55, 0.16), (0.55, 0.27), (0.55, 0.38)];
    for k in 0..frames {
        let t = k as f64 * 0.005;
        let front = 0.3 + 2.0 * t; // surge front [m]
        for j in 0..n {
            for i in 0..n {
                let (x, y) = ((i as f64 + 0.5) * h, (j as f64 + 0.5) * h);
                let surface = 0.6 * (1.0 - (x / front).powi(2)).max(0.0) + 0.02;
                // A diffuse interface one to two cells wide, as a VOF field has.
                let s = ((surface - y) / h + 0.5).clamp(0.0, 1.0);
                let c = j * n + i;
                phi[c] = s;
                p[c] = 1000.0 * 9.81 * (surface - y).max(0.0)
                    + 50.0 * (3.0 * x + 5.0 * t).sin() * (2.0 * y).cos();
                u[c] = s * 2.0 * (x / front) * (1.0 - y) + 0.1 * (7.0 * y + t).sin();
                v[c] = -s * 0.8 * y * (t + 0.1) + 0.05 * (5.0 * x).cos();
                alpha[c] = disks
                    .iter()
                    .map(|(dx, dy)| {
                        let r = (x - dx).hypot(y - dy);
                        ((0.05 - r) / h + 0.5).clamp(0.0, 1.0)
                    })
                    .sum::<f64>()
                    .min(1.0);
            }
        }
        let mut frame = sim.frame();
        frame.t = t;
        rec.frame(&sim.view(), &frame);
        rec.log_fluid(
            t,
            &FluidFields {
                nx: n,
                ny: n,
                h,
                liquid_fraction: &phi,
                pressure: &p,
                solid_fraction: &alpha,
                u: &u,
                v: &v,
            },
        );
    }
    rec.finish().unwrap();
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut input, mut n) = (None, 100usize);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--cells" => {
                n = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--cells N: cells a side");
            }
            "-h" | "--help" => {
                println!("usage: compression [RECORDING.mcap] [--cells N]");
                return;
            }
            _ => input = Some(PathBuf::from(a)),
        }
    }
    let input: PathBuf = match input {
        Some(p) => p,
        None => {
            let dir = Path::new("out");
            std::fs::create_dir_all(dir).unwrap();
            let p = dir.join(format!("dam_break_{n}.mcap"));
            let started = Instant::now();
            synthetic_dam_break(&p, n, 71);
            println!(
                "synthetic dam break, {n} x {n} cells, 71 frames: recorded in {:.3} s",
                started.elapsed().as_secs_f64()
            );
            p
        }
    };
    let bytes = std::fs::read(&input).unwrap();
    let messages: Vec<mcap::Message> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .collect();
    let raw: usize = messages.iter().map(|m| m.data.len()).sum();
    println!(
        "{}: {} messages, {:.2} MB of message data, file {:.2} MB",
        input.display(),
        messages.len(),
        raw as f64 / 1e6,
        bytes.len() as f64 / 1e6
    );
    println!("| compression | file [MB] | ratio | write time [s] |");
    println!("|---|---|---|---|");
    for (name, c) in [
        ("none", None),
        ("lz4", Some(mcap::Compression::Lz4)),
        ("zstd", Some(mcap::Compression::Zstd)),
    ] {
        let best = (0..3)
            .map(|_| {
                let started = Instant::now();
                let mut w = mcap::WriteOptions::new()
                    .compression(c)
                    .chunk_size(Some(1 << 20))
                    .create(Cursor::new(Vec::new()))
                    .unwrap();
                for m in &messages {
                    w.write(m).unwrap();
                }
                w.finish().unwrap();
                let size = w.into_inner().into_inner().len();
                (started.elapsed().as_secs_f64(), size)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap();
        println!(
            "| {name} | {:.2} | {:.2} | {:.3} |",
            best.1 as f64 / 1e6,
            raw as f64 / best.1 as f64,
            best.0
        );
    }
}
