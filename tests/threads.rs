//! One run on several threads gives the same results bit for bit as on one (src/par.rs):
//! the summaries of fig3 (rapier and the DEM), the dam break, the flume (open sides) and a
//! fed filtration run at 1, 2 and 3 threads, compared as parsed JSON, every field but
//! `wall_seconds` and `threads`. The grids are large enough that the loops are split (src/par.rs, MIN_WORK:
//! a 128² cell loop is, a 64² one is not) and the runs short. And a sweep runs each of its
//! runs on one thread unless its file says `threads = N`.

mod common;

use serde_json::Value;
use sieveflow::run::{self, RunOptions};
use std::sync::atomic::AtomicBool;

/// The summary of `case` with `sets` on `threads` threads, through `run::execute`.
fn summary(name: &str, case: &str, sets: &[&str], threads: usize) -> Value {
    let dir = common::scratch(&format!("{name}-{threads}"));
    let opts = RunOptions {
        case: common::case_path(case),
        out: Some(dir.join("run.mcap")),
        summary: Some(dir.join("summary.json")),
        sets: sets.iter().map(|s| s.to_string()).collect(),
        quiet: true,
        threads: Some(threads),
        ..RunOptions::default()
    };
    let loaded = run::load(&opts).unwrap_or_else(|e| panic!("{e:?}"));
    run::execute(&opts, loaded, &AtomicBool::new(false)).unwrap_or_else(|e| panic!("{e:?}"));
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The summaries at 1, 2 and 3 threads are the same but for the wall time and `threads`.
fn same_at_1_2_3_threads(name: &str, case: &str, sets: &[&str]) {
    let runs: Vec<Value> = (1..=3).map(|t| summary(name, case, sets, t)).collect();
    let mut stripped = Vec::new();
    for (t, mut s) in (1..=3).zip(runs) {
        assert_eq!(
            s["threads"],
            Value::from(t),
            "{name}: threads in the summary"
        );
        assert_eq!(s["status"], "completed", "{name}");
        let m = s.as_object_mut().unwrap();
        m.remove("threads");
        m.remove("wall_seconds");
        stripped.push(s);
    }
    let frames = stripped[0]["frames"].as_array().unwrap().len();
    assert!(frames >= 3, "{name}: {frames} frames");
    for (t, s) in [2, 3].iter().zip(&stripped[1..]) {
        if s != &stripped[0] {
            let (a, b) = (&stripped[0]["frames"], &s["frames"]);
            let at = (0..frames).find(|&k| a[k] != b[k]);
            panic!(
                "{name}: {t} threads differ from 1; first differing frame {at:?}:\n{}\n{}",
                at.map_or(Value::Null, |k| a[k].clone()),
                at.map_or(Value::Null, |k| b[k].clone())
            );
        }
    }
}

#[test]
fn dam_break_is_bit_identical_at_1_2_3_threads() {
    same_at_1_2_3_threads(
        "dambreak",
        "dambreak",
        &["fluid.cells=[128,128]", "time.end=0.12"],
    );
}

#[test]
fn fig3_with_rapier_is_bit_identical_at_1_2_3_threads() {
    same_at_1_2_3_threads("fig3-rapier", "fig3", &["time.end=0.08"]);
}

#[test]
fn fig3_with_the_dem_is_bit_identical_at_1_2_3_threads() {
    same_at_1_2_3_threads(
        "fig3-dem",
        "fig3",
        &["time.end=0.08", "contact.model=\"dem\""],
    );
}

#[test]
fn flume_with_open_sides_is_bit_identical_at_1_2_3_threads() {
    // 256 × 128 so that its loops split (the case's own 128 × 64 stays serial)
    same_at_1_2_3_threads(
        "flume",
        "flume",
        &[
            "fluid.cells=[256,128]",
            "time.end=0.1",
            "time.output_interval=0.02",
        ],
    );
}

#[test]
fn a_fed_filtration_run_is_bit_identical_at_1_2_3_threads() {
    // 256 × 96 so that its loops split; 200 particles a second, so that 60 are fed, placed
    // among each other, and counted by the filter in every frame
    same_at_1_2_3_threads(
        "filter_channel",
        "filter_channel",
        &[
            "fluid.cells=[256,96]",
            "time.end=0.3",
            "feeds[0].rate=200.0",
            "summary.particles=true",
        ],
    );
}

#[test]
fn the_command_line_takes_threads_and_the_summary_records_them() {
    let dir = common::scratch("cli");
    let out = std::process::Command::new(common::bin())
        .arg(common::case_path("dambreak"))
        .args(["--set", "fluid.cells=[32,32]", "--set", "time.end=0.02"])
        .args(["--threads", "2", "--quiet", "--out"])
        .arg(dir.join("run.mcap"))
        .arg("--summary")
        .arg(dir.join("summary.json"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["threads"], 2);
    let bad = std::process::Command::new(common::bin())
        .arg(common::case_path("dambreak"))
        .args(["--threads", "0"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2), "{bad:?}");
}

#[test]
fn a_sweep_gives_each_run_one_thread_unless_its_file_says_otherwise() {
    let dir = common::scratch("sweep");
    let default = common::fig2_sweep(&dir, "one", "");
    assert_eq!(sieveflow::sweep::plan(&default).unwrap().threads, 1);
    // `threads` is a top-level key: written before the tables
    let text = std::fs::read_to_string(&default).unwrap();
    let two = dir.join("two.toml");
    std::fs::write(&two, format!("threads = 2\n{text}")).unwrap();
    let plan = sieveflow::sweep::plan(&two).unwrap();
    assert_eq!(plan.threads, 2);
    let scripts = sieveflow::sweep::slurm::scripts(&plan, std::path::Path::new("/bin/true"));
    assert!(
        scripts.array.contains("#SBATCH --cpus-per-task=2"),
        "{}",
        scripts.array
    );
    let few = dir.join("few.toml");
    std::fs::write(
        &few,
        format!("threads = 4\n{text}[slurm]\ncpus_per_task = 2\n"),
    )
    .unwrap();
    let e = sieveflow::sweep::plan(&few).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("threads"), "{e:?}");
    // the sweep's runs: each summary says how many threads it had
    let o = common::sieveflow_command()
        .arg("sweep")
        .arg(&default)
        .args(["--jobs", "2"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    for k in 0..4 {
        let path = dir
            .join("one")
            .join(format!("run-{k:04}"))
            .join("summary.json");
        let s: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(s["threads"], 1, "{}", path.display());
    }
}
