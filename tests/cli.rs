//! The command line's output channels: the report on stdout, the progress bar on stderr
//! only when stderr is a terminal, and `--quiet` silencing both.

mod common;

use common::scratch;
use std::path::Path;
use std::process::Command;

fn case() -> String {
    common::case_path("oscillator_c4").display().to_string()
}

#[test]
fn without_a_terminal_there_is_no_progress_bar_and_quiet_prints_nothing() {
    let dir = scratch("pipes");
    let out = common::sieveflow_command()
        .current_dir(&dir)
        .args([&case(), "--summary", "s.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(stderr.is_empty(), "stderr is a pipe, yet: {stderr}");
    assert!(stdout.contains("in 2000 steps"), "{stdout}");
    assert!(
        stdout.contains("recording: out/oscillator_c4.mcap"),
        "{stdout}"
    );
    assert!(stdout.contains("summary:   s.json"), "{stdout}");
    assert!(dir.join("out/oscillator_c4.mcap").is_file() && dir.join("s.json").is_file());

    let out = common::sieveflow_command()
        .current_dir(&dir)
        .args([&case(), "--quiet", "--out", "q.mcap"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stdout.is_empty() && out.stderr.is_empty());
    assert!(dir.join("q.mcap").is_file());
}

/// Runs the binary under `script(1)`, which gives it a pseudo-terminal for stdout and
/// stderr; returns what it printed, or None when `script` is not installed.
fn on_a_terminal(dir: &Path, args: &str) -> Option<String> {
    let bin = common::bin();
    let out = Command::new("script")
        .current_dir(dir)
        .args(["-qec", &format!("{bin} {} {args}", case()), "/dev/null"])
        .stdin(std::process::Stdio::null())
        .output()
        .ok()?;
    assert!(out.status.success(), "{out:?}");
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn on_a_terminal_the_progress_bar_appears_unless_quiet() {
    let dir = scratch("tty");
    // 200 000 steps, a few tenths of a second: long enough for the bar to draw.
    let long = "--set time.max_dt=1e-5 --out t.mcap";
    let Some(shown) = on_a_terminal(&dir, long) else {
        eprintln!("SKIPPED: script(1) is not installed, no pseudo-terminal to test with");
        return;
    };
    assert!(
        shown.contains("steps/s") && shown.contains("ETA"),
        "no bar: {shown:?}"
    );
    assert!(shown.contains("recording: t.mcap"), "{shown:?}");
    let quiet = on_a_terminal(&dir, &format!("{long} --quiet")).unwrap();
    assert!(quiet.trim().is_empty(), "--quiet printed: {quiet:?}");
}
