//! Stability under stress, failures provoked on purpose: an absurd particle speed
//! stops the run with a diagnosis; through the binary, a CFL number set too high is refused
//! as bad input, and a run that goes unstable stops with a diagnosis and valid outputs up to
//! the last good frame.

mod common;

use common::scratch;
use sieveflow::sim::{Simulation, Stop};

#[test]
fn an_absurd_particle_speed_stops_the_run_with_a_diagnosis() {
    // 1e300 m/s: without the check, one step of the hand-off x_end − v Δt would cancel the
    // position (the disk came out at rest half inside the left wall) and, with a fluid, the
    // first step (Δt = 9e-303 s) swallowed its momentum. The run must refuse to go on.
    let no_fluid = "[domain]\nsize = [1.0, 1.0]\n[time]\nend = 0.01\noutput_interval = 1e-3\n\
                    [[particles]]\nkind = \"moving\"\ndiameter = 0.1\ndensity = 1200.0\n\
                    center = [0.5, 0.5]\nvelocity = [1e300, 0.0]\n";
    let fluid = format!(
        "{no_fluid}[fluid]\ncells = [32, 32]\nliquid = {{ density = 1000.0 }}\ngas = {{ density = 1.0 }}\n\
         [[fluid.liquid_boxes]]\nmin = [0.0, 0.0]\nmax = [1.0, 0.4]\n"
    );
    for text in [no_fluid.to_string(), fluid] {
        let c = common::load_text(&text, &[]);
        let mut sim = Simulation::new(c.scene.clone());
        let mut frames = common::Frames(Vec::new());
        let r = sim.run(&mut frames, &std::sync::atomic::AtomicBool::new(false));
        let s = sim.bodies.as_ref().unwrap().state(0);
        match r {
            Err(Stop::Failed(why)) => {
                eprintln!("{why}");
                assert!(
                    why.contains("particle 0: speed") && why.contains("t = 0.000000 s"),
                    "{why}"
                );
            }
            other => panic!(
                "the run went on ({other:?}) with the disk at ({}, {}) m moving at ({}, {}) m/s",
                s.x, s.y, s.vx, s.vy
            ),
        }
    }
}

#[test]
fn a_cfl_number_above_one_half_is_refused() {
    let dir = scratch("cfl");
    let case = common::case_path("dambreak");
    for cfl in ["0.9", "0.51", "2"] {
        let set = format!("fluid.cfl={cfl}");
        let o = common::sieveflow(
            &dir,
            &[
                case.to_str().unwrap(),
                "--set",
                &set,
                "--out",
                "x.mcap",
                "--summary",
                "x.json",
            ],
        );
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "cfl {cfl}: {stderr}");
        assert!(o.stdout.is_empty());
        assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
        for needle in ["--set fluid.cfl", "(0, 0.5]", &format!("got {cfl}")] {
            assert!(
                stderr.contains(needle),
                "cfl {cfl}: no {needle:?} in {stderr}"
            );
        }
        assert!(!dir.join("x.mcap").exists() && !dir.join("x.json").exists());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "a file was written"
        );
    }
    // in the file itself: the message names the line
    let text = std::fs::read_to_string(&case)
        .unwrap()
        .replace("walls = \"free-slip\"", "walls = \"free-slip\"\ncfl = 0.9");
    std::fs::write(dir.join("hot.toml"), &text).unwrap();
    let o = common::sieveflow(&dir, &["hot.toml"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    let line = text.lines().position(|l| l.starts_with("cfl")).unwrap() + 1;
    assert!(
        stderr.contains(&format!("hot.toml:{line}:")) && stderr.contains("fluid.cfl"),
        "{stderr}"
    );
    eprintln!("refused: {}", stderr.trim());
    // the largest valid value runs
    let o = common::sieveflow(
        &dir,
        &[
            case.to_str().unwrap(),
            "--set",
            "fluid.cfl=0.5",
            "--set",
            "fluid.cells=[16,16]",
            "--set",
            "time.end=0.05",
            "--quiet",
            "--out",
            "ok.mcap",
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The run fails; checks the exit code, the one-line diagnosis on stderr and that the
/// summary and the recording are complete and readable, up to the last good frame.
fn provoke(name: &str, text: &str, sets: &[&str], needles: &[&str]) -> serde_json::Value {
    let dir = scratch(name);
    std::fs::write(dir.join("case.toml"), text).unwrap();
    let mut args = vec!["case.toml", "--out", "run.mcap", "--summary", "run.json"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = common::sieveflow(&dir, &args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    eprintln!("{name}: exit {:?}, stderr:\n{stderr}", o.status.code());
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    let first = stderr.lines().next().unwrap_or("");
    assert!(first.starts_with("run failed: "), "{stderr}");
    for needle in needles.iter().chain(&[" at t = "]) {
        assert!(first.contains(needle), "no {needle:?} in {first}");
    }
    assert!(stderr.contains("recording (valid up to the last good frame): run.mcap"));
    assert!(stderr.contains("summary: run.json"));
    common::assert_no_temp_files(&dir);

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap())
            .expect("the summary is valid JSON");
    assert_eq!(summary["status"], "failed");
    let failure = summary["failure"].as_str().unwrap();
    assert_eq!(format!("run failed: {failure}"), first);
    let frames = summary["frames"].as_array().unwrap();
    assert!(!frames.is_empty());
    let end = summary["end_time"].as_f64().unwrap();
    let mut t_prev = -1.0;
    for f in frames {
        let t = f["t"].as_f64().unwrap();
        assert!(
            t > t_prev && t <= end,
            "frame times {t} after {t_prev}, end {end}"
        );
        t_prev = t;
        // every number of a frame after the start is finite (serde_json writes NaN and inf
        // as null; the initial state is as given: ½ m (1e300)² is inf)
        assert!(t == 0.0 || f["kinetic_energy"].is_f64(), "{f}");
        for p in f["particles"].as_array().unwrap() {
            for k in ["x", "y", "vx", "vy", "angle", "omega"] {
                assert!(p[k].is_f64(), "{k} in {p}");
            }
        }
    }
    let recording = common::read_mcap(&dir.join("run.mcap"));
    let (messages, run) = (recording.messages.len(), recording.run());
    assert!(messages > 0);
    assert_eq!(run.get("status").map(String::as_str), Some("failed"));
    assert_eq!(run.get("failure").map(String::as_str), Some(failure));
    eprintln!(
        "{name}: {} frames in the summary (last t = {t_prev:e} s), {messages} messages in the recording",
        frames.len()
    );
    summary
}

#[test]
fn a_run_that_goes_unstable_stops_with_a_diagnosis_and_valid_outputs() {
    // An absurd stiffness far from its anchor (common::UNSTABLE_SPRING_CASE).
    let text = common::UNSTABLE_SPRING_CASE;
    let s = provoke(
        "stiff",
        text,
        &[],
        &["fluid velocity u = ", "on the x-face (", "(step "],
    );
    assert!(s["frames"].as_array().unwrap().len() >= 5);
    // Without fluid the same spring drives the particle itself past the limit.
    let no_fluid = text.replace("[fluid]", "[unused]");
    let no_fluid: String = no_fluid.split("[unused]").next().unwrap().to_string()
        + &text[text.find("[[particles]]").unwrap()..];
    let s = provoke(
        "particle",
        &no_fluid,
        &[],
        &["particle 0: speed ", "exceeds 1000 m/s", "centre ("],
    );
    assert!(s["frames"].as_array().unwrap().len() >= 5);
}
