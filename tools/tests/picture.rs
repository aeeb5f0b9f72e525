//! The picture tool (`sieveflow-picture`) on recordings: a snapshot of synthetic fluid
//! grids, read back pixel by pixel, and the oscillator's plot against its analytical
//! solution. Here, in the tools' package, because cargo hands a test only its own
//! package's binaries (`CARGO_BIN_EXE_…`).

#[path = "../../tests/common/mod.rs"]
mod common;

use sieveflow::run::{self, RunOptions};
use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;

const PICTURE: &str = env!("CARGO_BIN_EXE_sieveflow-picture");

/// Decodes a PNG (8-bit RGB/RGBA) into (width, height, RGB of a pixel).
fn png_pixels(path: &Path) -> (u32, u32, impl Fn(u32, u32) -> [u8; 3]) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let (w, h) = (info.width, info.height);
    let line = info.line_size;
    (w, h, move |x: u32, y: u32| {
        let o = y as usize * line + x as usize * channels;
        [buf[o], buf[o + 1], buf[o + 2]]
    })
}
#[test]
fn picture_tool_draws_a_snapshot_from_a_recording() {
    let dir = common::scratch("snapshot");
    let out = dir.join("grids.mcap");
    common::synthetic_fluid_recording(&out, 50, 50);
    let png = dir.join("snap.png");
    let o = Command::new(PICTURE)
        .args(["snapshot", out.to_str().unwrap(), "--time", "0", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, px) = png_pixels(&png);
    assert_eq!(w, 800);
    // Find the box outline from inside (a row low in the picture, a column at the right, away
    // from the particle) to map metres to pixels.
    let dark = |c: [u8; 3]| c.iter().all(|&v| v < 60);
    let row = h * 3 / 4;
    let left = (0..w / 2).rev().find(|&x| dark(px(x, row))).unwrap();
    let right = (w / 2..w).find(|&x| dark(px(x, row))).unwrap();
    let col = left + (right - left) * 17 / 20; // x = 0.85 m
    let top = (0..h / 2).rev().find(|&y| dark(px(col, y))).unwrap();
    let bottom = (h / 2..h).find(|&y| dark(px(col, y))).unwrap();
    let at = |x: f64, y: f64| {
        let px_x = left as f64 + x * (right - left) as f64;
        let px_y = bottom as f64 - y * (bottom - top) as f64;
        px(px_x.round() as u32, px_y.round() as u32)
    };
    let blue = |c: [u8; 3]| c[2] > c[0] + 40 && c[2] > 150;
    let white = |c: [u8; 3]| c.iter().all(|&v| v > 240);
    let grey = |c: [u8; 3]| c[0] == c[1] && c[1] == c[2] && (100..200).contains(&c[0]);
    assert!(
        blue(at(0.15, 0.3)),
        "liquid in the column: {:?}",
        at(0.15, 0.3)
    );
    assert!(white(at(0.15, 0.8)), "gas above it: {:?}", at(0.15, 0.8));
    assert!(white(at(0.8, 0.2)), "gas beside it: {:?}", at(0.8, 0.2));
    // The trapping particle (d = 0.2 m at (0.6, 0.5)) is grey, its anchor (0.5, 0.5) black.
    assert!(
        grey(at(0.65, 0.5)),
        "trapping particle: {:?}",
        at(0.65, 0.5)
    );
    assert!(dark(at(0.5, 0.5)), "anchor: {:?}", at(0.5, 0.5));
}

#[test]
fn picture_tool_plots_the_oscillator_against_its_solution() {
    let dir = common::scratch("oscillator");
    let out = dir.join("osc.mcap");
    // Recorded as the command line does it (`sieveflow CASE --out FILE --quiet`).
    let opts = RunOptions {
        case: common::case_path("oscillator_c1"),
        out: Some(out.clone()),
        quiet: true,
        ..RunOptions::default()
    };
    let loaded = run::load(&opts).unwrap_or_else(|e| panic!("{e:?}"));
    run::execute(&opts, loaded, &AtomicBool::new(false)).unwrap_or_else(|e| panic!("{e:?}"));
    let png = dir.join("osc.png");
    let o = Command::new(PICTURE)
        .args(["oscillator", out.to_str().unwrap(), "-o"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    // "max |sieveflow - analytical| = ... m = X r(0)"
    let rel: f64 = stdout
        .lines()
        .find_map(|l| l.strip_suffix(" r(0)")?.rsplit(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no error line in {stdout}"));
    assert!(
        rel < 1e-3,
        "the recorded motion is off the analytical solution: {rel}"
    );
    let (w, h, _) = png_pixels(&png);
    assert_eq!((w, h), (900, 700));
    // Not an oscillator: a clear message, exit 1.
    let bad = Command::new(PICTURE)
        .args(["oscillator", out.to_str().unwrap(), "--particle", "3"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no particle 3"));
}

#[test]
fn picture_tool_plots_a_sweep_table() {
    let dir = common::scratch("sweep");
    let csv = dir.join("results.csv");
    // as `sieveflow sweep` writes it: a quoted cell, a failed row (left out)
    std::fs::write(
        &csv,
        "run,fluid.cells,trapping.damping_ratio,trapping.stiffness,d,status,exit_code,wall_seconds\n\
         0,\"[32, 32]\",0.7,5000.0,0.07,completed,0,1.0\n\
         1,\"[32, 32]\",0.7,10000.0,0.04,completed,0,1.0\n\
         2,\"[32, 32]\",0.18,5000.0,0.086,completed,0,1.0\n\
         3,\"[32, 32]\",0.18,10000.0,,failed,1,1.0\n",
    )
    .unwrap();
    let png = dir.join("plot.png");
    let o = Command::new(PICTURE)
        .args([
            "sweep",
            csv.to_str().unwrap(),
            "--x",
            "trapping.stiffness",
            "--y",
            "d",
        ])
        .args([
            "--group",
            "trapping.damping_ratio",
            "-o",
            png.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 rows left out"));
    let (w, h, px) = png_pixels(&png);
    assert_eq!((w, h), (900, 600));
    // both groups' colours are drawn
    let count = |c: [u8; 3]| {
        (0..w)
            .flat_map(|x| (0..h).map(move |y| (x, y)))
            .filter(|&(x, y)| px(x, y) == c)
            .count()
    };
    assert!(count([31, 119, 180]) > 50 && count([214, 39, 40]) > 50);
    // a column that is not there is named with the ones that are
    let o = Command::new(PICTURE)
        .args([
            "sweep",
            csv.to_str().unwrap(),
            "--x",
            "stiffness",
            "--y",
            "d",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no column `stiffness`"));
}
