//! A grid too large for the machine is refused before anything is allocated: exit code 2,
//! both numbers, and the largest grid of the same shape that fits (src/memory.rs).

mod common;

use sieveflow::memory;

#[test]
fn the_largest_grid_offered_fits_and_one_step_larger_does_not() {
    let loaded = common::load("dambreak", &["fluid.cells=[8192,8192]"]);
    let limit = 8.0e9;
    let err = memory::check(&loaded.scene, Some((limit, "a test's limit"))).unwrap_err();
    assert!(err.contains("fluid.cells: [8192, 8192]") && err.contains("8.00 GB of a test's limit"));
    // "… the largest grid of this shape that fits is [n, n]"
    let n: usize = err
        .rsplit('[')
        .next()
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no grid in: {err}"));
    let with = |n: usize| common::load("dambreak", &[&format!("fluid.cells=[{n},{n}]")]).scene;
    assert!(
        memory::check(&with(n), Some((limit, "t"))).is_ok(),
        "{n}² does not fit"
    );
    assert!(
        memory::check(&with(n + 1), Some((limit, "t"))).is_err(),
        "{}² fits",
        n + 1
    );
    // the flume's 2:1 grid keeps its shape
    let flume = common::load("flume", &["fluid.cells=[8192,4096]", "time.max_dt=1e-4"]);
    let err = memory::check(&flume.scene, Some((2.0e9, "t"))).unwrap_err();
    let fit = err.rsplit('[').next().unwrap();
    let nums: Vec<usize> = fit
        .trim_end_matches(']')
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    assert_eq!(nums[0], 2 * nums[1], "{err}");
}

#[test]
fn an_oversized_grid_is_refused_through_the_binary_under_a_ulimit() {
    let dir = common::scratch("memory");
    let out = dir.join("run.mcap");
    // 8192² needs about 25 GB: refused under a 2 GB address-space limit, before allocating
    let script = format!(
        "ulimit -v 2000000 && exec '{}' '{}' --set 'fluid.cells=[8192,8192]' --out '{}'",
        env!("CARGO_BIN_EXE_sieveflow"),
        common::case_path("dambreak").display(),
        out.display()
    );
    let run = std::process::Command::new("sh")
        .arg("-c")
        .arg(&script)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    for needle in ["fluid.cells", "GB", "ulimit -v", "largest grid"] {
        assert!(stderr.contains(needle), "{needle:?} not in: {stderr}");
    }
    assert!(!out.exists(), "nothing is written");
}
