//! Bad input, through the binary: exit code 2, a message naming the key or
//! the line and saying what would be valid, no panic, and no output file. Then a property
//! test: no case text and no `--set` value makes `case::load_str` panic.

mod common;

use common::{scratch, scratch_path};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// A valid case with one particle of each kind, so every table is exercised.
const BASE: &str = r#"title = "bad-input base"

[domain]
size = [1.0, 1.0]
gravity = [0.0, -9.81]

[time]
end = 0.01
output_interval = 0.005

[trapping]
diameter = 0.2
density = 1200.0
stiffness = 1.0e4
damping_ratio = 0.5
rest_length = 0.0

[moving]
diameter = 0.1
density = 1100.0

[[particles]]
kind = "trapping"
center = [0.6, 0.5]
anchor = [0.5, 0.5]

[[particles]]
kind = "moving"
center = [0.3, 0.8]

[contact]
restitution = 0.5
friction = 0.3
"#;

/// `BASE` with `from` (which must occur exactly once) replaced by `to`.
fn edit(from: &str, to: &str) -> String {
    assert_eq!(BASE.matches(from).count(), 1, "`{from}` must occur once");
    BASE.replace(from, to)
}

/// 1-based line of the first occurrence of `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    let i = text.find(needle).expect("needle in text");
    text[..i].matches('\n').count() + 1
}

struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    /// Everything in the scratch directory after the run, but the case file.
    left_behind: Vec<String>,
}

/// Runs the binary in a fresh directory on `text` (None: no case file at all), with
/// explicit `--out` and `--summary` paths (in a sub-directory that does not exist yet).
fn run(name: &str, text: Option<&str>, sets: &[&str]) -> Outcome {
    let dir = scratch(name);
    if let Some(t) = text {
        std::fs::write(dir.join("case.toml"), t).unwrap();
    }
    let mut cmd = common::sieveflow_command();
    cmd.current_dir(&dir).arg("case.toml").args([
        "--out",
        "res/run.mcap",
        "--summary",
        "res/run.json",
    ]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = cmd.output().expect("run the binary");
    let mut left_behind: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "case.toml")
        .collect();
    left_behind.sort();
    Outcome {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        left_behind,
    }
}

/// Exit code 2, nothing written, no panic, and every `needle` in the message.
fn rejects(name: &str, text: Option<&str>, sets: &[&str], needles: &[&str]) {
    let o = run(name, text, sets);
    let msg = o.stderr.trim();
    assert_eq!(
        o.code,
        Some(2),
        "{name}: exit code {:?}, stderr:\n{msg}",
        o.code
    );
    assert!(!msg.contains("panicked"), "{name}: panic:\n{msg}");
    assert!(o.stdout.is_empty(), "{name}: stdout: {}", o.stdout);
    assert!(
        o.left_behind.is_empty(),
        "{name}: left behind {:?}",
        o.left_behind
    );
    // One short message.
    assert!(msg.starts_with("error: "), "{name}: {msg}");
    assert_eq!(msg.lines().count(), 1, "{name}: not one line:\n{msg}");
    for n in needles {
        assert!(msg.contains(n), "{name}: message lacks `{n}`:\n{msg}");
    }
}

#[test]
fn the_base_case_runs_and_writes_both_outputs() {
    // The control: the harness does see files when the binary writes them.
    let o = run("control", Some(BASE), &[]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert_eq!(o.left_behind, ["res"]);
    let dir = scratch_path("control").join("res");
    assert!(dir.join("run.mcap").is_file() && dir.join("run.json").is_file());
}

#[test]
fn toml_syntax_error_gives_file_line_column() {
    let t = edit("end = 0.01", "end = = 0.01");
    let at = format!("case.toml:{}:7:", line_of(&t, "end = ="));
    rejects("syntax_eq", Some(&t), &[], &[&at, "TOML syntax error"]);
    let t = edit("[contact]", "[contact");
    let at = format!("case.toml:{}:", line_of(&t, "[contact"));
    rejects("syntax_header", Some(&t), &[], &[&at, "TOML syntax error"]);
    let t = edit("title = \"bad-input base\"", "title = \"unterminated");
    rejects(
        "syntax_string",
        Some(&t),
        &[],
        &["case.toml:1:", "TOML syntax error"],
    );
}

#[test]
fn unknown_key_gives_its_dotted_path_and_the_nearest_valid_key() {
    let cases = [
        (
            "stiffness = 1.0e4",
            "stifness = 1.0e4",
            "trapping.stifness",
            "trapping.stiffness",
        ),
        (
            "friction = 0.3",
            "frictoin = 0.3",
            "contact.frictoin",
            "contact.friction",
        ),
        (
            "anchor = [0.5, 0.5]",
            "anchr = [0.5, 0.5]",
            "particles[0].anchr",
            "particles[0].anchor",
        ),
        ("[time]", "[tme]", "tme", "time"),
        (
            "gravity = [0.0, -9.81]",
            "gravty = [0.0, -9.81]",
            "domain.gravty",
            "domain.gravity",
        ),
    ];
    for (i, (from, to, key, nearest)) in cases.iter().enumerate() {
        let t = edit(from, to);
        let at = format!("case.toml:{}:", line_of(&t, to));
        let key = format!(" {key}: unknown key");
        let nearest = format!("the nearest valid key is `{nearest}`");
        rejects(
            &format!("unknown_{i}"),
            Some(&t),
            &[],
            &[&at, &key, &nearest],
        );
    }
}

#[test]
fn wrong_type_names_the_key_and_the_expected_type() {
    let cases = [
        (
            "diameter = 0.2",
            "diameter = \"0.2\"",
            "trapping.diameter",
            "expected a number",
        ),
        (
            "kind = \"moving\"",
            "kind = \"mover\"",
            "particles[1].kind",
            "expected `trapping` or `moving`",
        ),
        (
            "center = [0.3, 0.8]",
            "center = [0.3]",
            "particles[1].center",
            "expected an array of length 2",
        ),
        (
            "stiffness = 1.0e4",
            "stiffness = true",
            "trapping.stiffness",
            "expected a number",
        ),
        (
            "size = [1.0, 1.0]",
            "size = 1.0",
            "domain.size",
            "expected an array",
        ),
    ];
    for (i, (from, to, key, valid)) in cases.iter().enumerate() {
        let t = edit(from, to);
        let key = format!(" {key}: ");
        rejects(&format!("type_{i}"), Some(&t), &[], &[&key, valid]);
    }
    // A table given as a number.
    let t = BASE
        .replace("[time]\nend = 0.01\noutput_interval = 0.005\n", "")
        .replace("title = \"bad-input base\"", "time = 3");
    rejects(
        "type_table",
        Some(&t),
        &[],
        &[" time: ", "expected a table"],
    );
    // The line and column too, where the value is in the file.
    let t = edit("diameter = 0.2", "diameter = \"0.2\"");
    let at = format!("case.toml:{}:12:", line_of(&t, "diameter = \"0.2\""));
    rejects("type_line", Some(&t), &[], &[&at]);
}

#[test]
fn non_finite_or_non_positive_numbers_are_rejected() {
    let keys = [
        ("diameter = 0.2", "diameter", "trapping.diameter"),
        ("density = 1200.0", "density", "trapping.density"),
        ("density = 1100.0", "density", "moving.density"),
        ("stiffness = 1.0e4", "stiffness", "trapping.stiffness"),
        ("end = 0.01", "end", "time.end"),
        (
            "output_interval = 0.005",
            "output_interval",
            "time.output_interval",
        ),
    ];
    for (from, name, key) in keys {
        for (v, shown) in [
            ("0.0", "0"),
            ("-1.0", "-1"),
            ("nan", "NaN"),
            ("inf", "inf"),
            ("-inf", "-inf"),
        ] {
            let to = format!("{name} = {v}");
            let t = edit(from, &to);
            let at = format!("case.toml:{}:", line_of(&t, &to));
            let msg = format!(" {key}: must be a finite number > 0 (got {shown})");
            rejects(&format!("num_{key}_{v}"), Some(&t), &[], &[&at, &msg]);
        }
    }
    // The same in a particle's own table.
    let t = edit(
        "center = [0.3, 0.8]",
        "center = [0.3, 0.8]\ndiameter = -0.1",
    );
    let at = format!("case.toml:{}:", line_of(&t, "diameter = -0.1"));
    rejects(
        "num_particle",
        Some(&t),
        &[],
        &[&at, "particles[1].diameter: must be a finite number > 0"],
    );
}

/// `BASE` with a feed and a filter: `feed` is the `[[feeds]]` table's body, `filter` the
/// `[filter]` table's.
fn with_feed(feed: &str, filter: &str) -> String {
    format!("{BASE}\n[[feeds]]\n{feed}\n\n[filter]\n{filter}\n")
}

const FEED: &str = r#"region = { min = [0.05, 0.05], max = [0.4, 0.4] }
rate = 100.0
start = 0.0
stop = 0.01
diameter = { sizes = [0.02, 0.04], weights = [1.0, 2.0] }
density = 1100.0"#;

fn feed_with(from: &str, to: &str) -> String {
    assert_eq!(FEED.matches(from).count(), 1, "`{from}` must occur once");
    FEED.replace(from, to)
}

#[test]
fn a_valid_feed_runs() {
    let o = run("feed_control", Some(&with_feed(FEED, "size_bins = 4")), &[]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
}

#[test]
fn bad_feeds_and_filters_are_rejected() {
    let region = "region = { min = [0.05, 0.05], max = [0.4, 0.4] }";
    let cases: &[(&str, String, &str, &[&str])] = &[
        (
            "feed_region_outside",
            feed_with(region, "region = { min = [0.05, 0.05], max = [1.5, 0.4] }"),
            "",
            &["feeds[0].region: must be a box inside [0, 1] x [0, 1]"],
        ),
        (
            "feed_region_small",
            feed_with(region, "region = { min = [0.05, 0.05], max = [0.08, 0.4] }"),
            "",
            &["feeds[0].region: ", "largest fed diameter, 0.04 m"],
        ),
        (
            "feed_rate_zero",
            feed_with("rate = 100.0", "rate = 0.0"),
            "",
            &["feeds[0].rate: must be a finite number > 0 (got 0)"],
        ),
        (
            "feed_rate_negative",
            feed_with("rate = 100.0", "rate = -3.0"),
            "",
            &["feeds[0].rate: must be a finite number > 0 (got -3)"],
        ),
        (
            "feed_stop_before_start",
            feed_with("start = 0.0", "start = 0.02"),
            "",
            &["feeds[0].stop: must be later than start = 0.02 s"],
        ),
        (
            "feed_unknown_distribution",
            feed_with(
                "diameter = { sizes = [0.02, 0.04], weights = [1.0, 2.0] }",
                "diameter = { distribution = \"normal\", median = 0.02, sigma = 0.3 }",
            ),
            "",
            &[
                "feeds[0].diameter.distribution: unknown distribution \"normal\"",
                "\"lognormal\"",
            ],
        ),
        (
            "feed_weights_count",
            feed_with("weights = [1.0, 2.0]", "weights = [1.0]"),
            "",
            &["feeds[0].diameter.weights: must give one weight per size: 1 weights for 2 sizes"],
        ),
        (
            "feed_weight_zero",
            feed_with("weights = [1.0, 2.0]", "weights = [1.0, 0.0]"),
            "",
            &["feeds[0].diameter.weights[1]: must be a finite number > 0"],
        ),
        (
            "feed_size_negative",
            feed_with("sizes = [0.02, 0.04]", "sizes = [-0.02, 0.04]"),
            "",
            &["feeds[0].diameter.sizes[0]: must be a finite number > 0"],
        ),
        (
            "feed_diameter_zero",
            feed_with(
                "diameter = { sizes = [0.02, 0.04], weights = [1.0, 2.0] }",
                "diameter = 0.0",
            ),
            "",
            &["feeds[0].diameter: must be a finite number > 0"],
        ),
        (
            "feed_lognormal_no_sigma",
            feed_with(
                "diameter = { sizes = [0.02, 0.04], weights = [1.0, 2.0] }",
                "diameter = { distribution = \"lognormal\", median = 0.02 }",
            ),
            "",
            &["feeds[0].diameter.sigma: is required"],
        ),
        (
            "feed_uniform_reversed",
            feed_with(
                "diameter = { sizes = [0.02, 0.04], weights = [1.0, 2.0] }",
                "diameter = { distribution = \"uniform\", min = 0.04, max = 0.02 }",
            ),
            "",
            &["feeds[0].diameter.max: must exceed min = 0.04 m"],
        ),
        (
            "filter_edges_not_increasing",
            FEED.to_string(),
            "size_bins = [0.01, 0.03, 0.02]",
            &["filter.size_bins[2]: bin edges must increase"],
        ),
        (
            "filter_no_bins",
            FEED.to_string(),
            "size_bins = 0",
            &["filter.size_bins: must be a count in 1..=1000"],
        ),
        (
            "filter_x_outside",
            FEED.to_string(),
            "x = 2.0",
            &["filter.x: must lie inside the box"],
        ),
    ];
    for (name, feed, filter, needles) in cases {
        rejects(name, Some(&with_feed(feed, filter)), &[], needles);
    }
}

#[test]
fn cells_that_are_not_square_are_rejected_with_counts_that_are() {
    // 2.15 × 0.4 m (the cylinder benchmark's proportions): 24 rows make square cells with
    // 129 columns, and the hint must say so (130 would not be square either).
    let t = format!(
        "{}\n[fluid]\ncells = [130, 24]\nliquid = {{ density = 1000.0 }}\ngas = {{ density = 1.0 }}\n",
        edit("size = [1.0, 1.0]", "size = [2.15, 0.4]")
            .replace("center = [0.6, 0.5]", "center = [0.6, 0.2]")
            .replace("anchor = [0.5, 0.5]", "anchor = [0.5, 0.2]")
            .replace("center = [0.3, 0.8]", "center = [0.3, 0.2]")
    );
    rejects(
        "cells_not_square",
        Some(&t),
        &[],
        &[
            "fluid.cells: cells must be square",
            "e.g. cells = [129, 24]",
        ],
    );
    // No whole count on either side: the ratio to meet is named instead.
    let t = t.replace("size = [2.15, 0.4]", "size = [2.15, 0.41]");
    rejects(
        "cells_not_square_no_count",
        Some(&t),
        &[],
        &[
            "fluid.cells: cells must be square",
            "nx/ny must be size[0]/size[1]",
        ],
    );
}

#[test]
fn negative_damping_is_rejected() {
    let t = edit("damping_ratio = 0.5", "damping = -2.0");
    rejects(
        "damping_neg",
        Some(&t),
        &[],
        &["trapping.damping: must be a finite number >= 0 (got -2)"],
    );
    let t = edit("damping_ratio = 0.5", "damping_ratio = -0.5");
    rejects(
        "zeta_neg",
        Some(&t),
        &[],
        &["trapping.damping_ratio: must be a finite number >= 0"],
    );
    let t = edit(
        "anchor = [0.5, 0.5]",
        "anchor = [0.5, 0.5]\ndamping_ratio = -1e-9",
    );
    rejects(
        "zeta_neg_particle",
        Some(&t),
        &[],
        &["particles[0].damping_ratio: must be a finite number >= 0"],
    );
    rejects(
        "damping_nan_set",
        Some(BASE),
        &["particles[0].damping=nan"],
        &["--set particles[0].damping: must be a finite number >= 0"],
    );
}

#[test]
fn free_slip_particles_in_a_viscous_fluid_are_rejected() {
    let fluid = |liquid: &str| {
        format!(
            "{BASE}\n[fluid]\ncells = [8, 8]\nparticle_surfaces = \"free-slip\"\nliquid = {{ {liquid} }}\ngas = {{ density = 1.0 }}\n"
        )
    };
    rejects(
        "free_slip_viscous",
        Some(&fluid("density = 1000.0, viscosity = 1.0e-3")),
        &[],
        &[
            "fluid.particle_surfaces",
            "inviscid",
            "got 0.001 and 0 Pa s",
            "\"no-slip\"",
        ],
    );
    rejects(
        "surfaces_unknown",
        Some(&fluid("density = 1000.0").replace("\"free-slip\"", "\"slippery\"")),
        &[],
        &["particle_surfaces", "free-slip", "no-slip"],
    );
}

#[test]
fn damping_and_damping_ratio_together_are_rejected() {
    let t = edit(
        "damping_ratio = 0.5",
        "damping_ratio = 0.5\ndamping = 300.0",
    );
    rejects("both_defaults", Some(&t), &[], &["trapping.damping: give either trapping.damping (c) or trapping.damping_ratio (zeta), not both"]);
    let t = edit(
        "anchor = [0.5, 0.5]",
        "anchor = [0.5, 0.5]\ndamping = 3.0\ndamping_ratio = 0.1",
    );
    rejects(
        "both_particle",
        Some(&t),
        &[],
        &["particles[0].damping: give either damping (c) or damping_ratio (zeta), not both"],
    );
}

#[test]
fn particles_outside_touching_or_overlapping_are_rejected() {
    let inside = "valid centres are 0.1 < x < 0.9 and 0.1 < y < 0.9";
    for (i, c) in [
        "[1.5, 0.5]",
        "[0.6, -0.2]",
        "[0.9, 0.5]",
        "[0.5, 0.1]",
        "[0.95, 0.5]",
    ]
    .iter()
    .enumerate()
    {
        let t = edit("center = [0.6, 0.5]", &format!("center = {c}"));
        let at = format!("case.toml:{}:", line_of(&t, c));
        rejects(
            &format!("geom_{i}"),
            Some(&t),
            &[],
            &[&at, "particles[0].center: the disk", inside],
        );
    }
    // Moving particle (d = 0.1) at [0.65, 0.55]: 0.0707 m from the trapping one's centre.
    let t = edit("center = [0.3, 0.8]", "center = [0.65, 0.55]");
    rejects(
        "overlap",
        Some(&t),
        &[],
        &[
            "particles[1].center: overlaps particles[0] at the start",
            "< sum of radii 0.150000 m",
        ],
    );
    let t = edit("anchor = [0.5, 0.5]", "anchor = [1.5, 0.5]");
    rejects(
        "anchor_outside",
        Some(&t),
        &[],
        &["particles[0].anchor: must lie inside the box"],
    );
}

#[test]
fn bad_set_paths_and_values_are_rejected() {
    let b = Some(BASE);
    rejects(
        "set_typo",
        b,
        &["trapping.stifness=5e4"],
        &[
            "--set trapping.stifness: unknown key",
            "nearest valid key is `trapping.stiffness`",
        ],
    );
    rejects(
        "set_table",
        b,
        &["nosuch.key=1"],
        &[
            "--set nosuch: unknown key",
            "valid here: title, domain, time",
        ],
    );
    rejects(
        "set_index",
        b,
        &["particles[5].center=[0.5, 0.5]"],
        &[
            "--set particles[5].center: index 5 is out of range",
            "valid indices 0..2",
        ],
    );
    rejects(
        "set_not_table",
        b,
        &["time.end.x=1"],
        &["--set time.end.x: `end` is not a table"],
    );
    rejects(
        "set_bad_path",
        b,
        &["particles[x].center=1"],
        &["is not a dotted key path"],
    );
    rejects(
        "set_unparsable",
        b,
        &["trapping.stiffness=[1,"],
        &["--set trapping.stiffness: value `[1,` does not parse as a TOML value"],
    );
    rejects(
        "set_word",
        b,
        &["trapping.stiffness=5e4x"],
        &["--set trapping.stiffness: invalid type: string \"5e4x\", expected a number"],
    );
    rejects(
        "set_no_eq",
        b,
        &["trapping.stiffness"],
        &["is not KEY=VALUE"],
    );
    rejects(
        "set_invalid",
        b,
        &["time.end=-1"],
        &["--set time.end: must be a finite number > 0"],
    );
    rejects(
        "set_kind",
        b,
        &["particles[0].kind=\"fixed\""],
        &["--set particles[0].kind: unknown variant `fixed`, expected `trapping` or `moving`"],
    );
}

#[test]
fn a_spring_too_stiff_for_the_time_step_is_rejected() {
    // m = 9.4e-22 kg/m: omega = 3e12 rad/s, far beyond what RK4 substeps can follow at 1 ms.
    rejects(
        "stiff",
        Some(BASE),
        &["trapping.diameter=1e-12"],
        &[
            "time.max_dt: particles[0]",
            "RK4 substeps",
            "give time.max_dt <= 3.837e-9 s",
        ],
    );
}

#[test]
fn a_missing_case_file_is_rejected() {
    rejects(
        "missing",
        None,
        &[],
        &[
            "case.toml: cannot read the case file",
            "give the path of a TOML case file",
        ],
    );
}

#[test]
fn bad_input_with_the_default_output_path_writes_nothing() {
    let dir = scratch("default_out");
    std::fs::write(dir.join("case.toml"), edit("end = 0.01", "end = -0.01")).unwrap();
    let out = common::sieveflow_command()
        .current_dir(&dir)
        .arg("case.toml")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.join("out").exists(), "out/ was created");
}

// ---- property tests: nothing panics -------------------------------------------------

/// Dotted keys that exist, and some that do not.
const KEYS: &[&str] = &[
    "title",
    "domain.size",
    "domain.size[0]",
    "domain.gravity",
    "time.end",
    "time.output_interval",
    "time.max_dt",
    "trapping.diameter",
    "trapping.density",
    "trapping.stiffness",
    "trapping.damping",
    "trapping.damping_ratio",
    "trapping.rest_length",
    "moving.diameter",
    "moving.density",
    "moving.stiffness",
    "particles",
    "particles[0]",
    "particles[0].kind",
    "particles[0].center",
    "particles[0].anchor",
    "particles[1].velocity",
    "particles[1].diameter",
    "particles[0].damping",
    "particles[2].center",
    "contact.restitution",
    "contact.friction",
    "contact.model",
    "contact.stiffness",
    "solver.spring",
    "solver.rapier_substeps",
    "fluid",
    "fluid.cells",
    "fluid.liquid.density",
    "fluid.cfl",
    "fluid.particle_surfaces",
    "feeds",
    "feeds[0].rate",
    "feeds[0].region",
    "feeds[0].diameter",
    "feeds[0].diameter.sizes",
    "filter.size_bins",
    "filter.x",
    "summary.particles",
    "domain",
    "time",
    "nosuch.key",
    "a.b.c.d",
    "particles[99999999999999999999].x",
    "",
    ".",
    "time..end",
    "[0]",
    "particles[0][0]",
];

/// TOML values of every type, edge cases included, and some that are not TOML.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        // Plausible magnitudes, so that many edited cases are valid and get simulated.
        3 => (1e-3f64..2.0).prop_map(|v| format!("{v}")),
        3 => ((1e-3f64..1.0), (1e-3f64..1.0)).prop_map(|(a, b)| format!("[{a}, {b}]")),
        1 => any::<f64>().prop_map(|v| format!("{v:e}")),
        1 => any::<i64>().prop_map(|v| v.to_string()),
        2 => prop::sample::select(vec![
            "0",
            "-0.0",
            "nan",
            "-nan",
            "inf",
            "-inf",
            "1e308",
            "1e-308",
            "5e-324",
            "true",
            "\"trapping\"",
            "\"moving\"",
            "\"dem\"",
            "\"exact\"",
            "\"rapier-joint\"",
            "[]",
            "[0.5]",
            "[0.5, 0.5]",
            "[1e300, 1e300]",
            "[0.5, 0.5, 0.5]",
            "[nan, 0.5]",
            "[[0.5, 0.5]]",
            "{}",
            "{ kind = \"moving\", center = [0.2, 0.2] }",
            "[{ kind = \"trapping\", center = [0.5, 0.5] }]",
            "[10, 10]",
            "[4, 4]",
            "{ density = 1000.0 }",
            "1979-05-27",
            "'x'",
            "[1,",
            "{",
            "\"",
            "=",
            "",
        ])
        .prop_map(str::to_string),
        1 => "[ -~]{0,12}",
    ]
}

fn set_arg() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (prop::sample::select(KEYS), value()).prop_map(|(k, v)| format!("{k}={v}")),
        1 => "[ -~]{0,24}",
        1 => any::<String>(),
    ]
}

/// One random edit of the text: a byte replaced, inserted or deleted, a line dropped or
/// duplicated, or a `key = value` line inserted.
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    DropLine(usize),
    DupLine(usize),
    InsertLine(usize, String),
    /// The value of the k-th `key = value` line replaced: reaches the validation of every key.
    ReplaceValue(usize, String),
}

fn edit_strategy() -> impl Strategy<Value = Edit> {
    let line = (prop::sample::select(KEYS), value()).prop_map(|(k, v)| {
        let k = k.rsplit('.').next().unwrap_or(k).to_string();
        format!("{k} = {v}")
    });
    prop_oneof![
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Replace(i, b)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::DropLine),
        1 => any::<usize>().prop_map(Edit::DupLine),
        1 => (any::<usize>(), line).prop_map(|(i, l)| Edit::InsertLine(i, l)),
        3 => (any::<usize>(), value()).prop_map(|(i, v)| Edit::ReplaceValue(i, v)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for e in edits {
        let n = bytes.len().max(1);
        match e {
            Edit::Replace(i, b) if !bytes.is_empty() => bytes[i % n] = *b,
            Edit::Insert(i, b) => bytes.insert(i % (bytes.len() + 1), *b),
            Edit::Delete(i) if !bytes.is_empty() => {
                bytes.remove(i % n);
            }
            Edit::ReplaceValue(i, v) => {
                let s = String::from_utf8_lossy(&bytes).into_owned();
                let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
                let assignments: Vec<usize> = (0..lines.len())
                    .filter(|&j| lines[j].contains(" = "))
                    .collect();
                if !assignments.is_empty() {
                    let j = assignments[i % assignments.len()];
                    let key = lines[j].split(" = ").next().unwrap_or("").to_string();
                    lines[j] = format!("{key} = {v}");
                }
                bytes = lines.join("\n").into_bytes();
            }
            Edit::DropLine(i) | Edit::DupLine(i) | Edit::InsertLine(i, _) => {
                let s = String::from_utf8_lossy(&bytes).into_owned();
                let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
                let k = i % (lines.len() + 1);
                match e {
                    Edit::DropLine(_) if k < lines.len() => {
                        lines.remove(k);
                    }
                    Edit::DupLine(_) if k < lines.len() => {
                        let l = lines[k].clone();
                        lines.insert(k, l);
                    }
                    Edit::InsertLine(_, l) => lines.insert(k, l.clone()),
                    _ => {}
                }
                bytes = lines.join("\n").into_bytes();
            }
            _ => {}
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Loads, and when the case is valid, builds the simulation and takes a few steps: a
/// validated scene must not panic either.
fn load_never_panics(text: &str, sets: &[String]) {
    match sieveflow::case::load_str("fuzz.toml", text, sets) {
        Ok(case) => {
            let s = &case.scene;
            assert!(s.end_time.is_finite() && s.end_time > 0.0);
            assert!(s.output_interval.is_finite() && s.output_interval > 0.0);
            for p in &s.particles {
                assert!(p.diameter > 0.0 && p.density > 0.0 && p.mass().is_finite());
            }
            let mut sim = sieveflow::sim::Simulation::new(case.scene);
            for _ in 0..3 {
                if sim.step().is_err() {
                    break;
                }
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("fuzz.toml") && msg.len() > "fuzz.toml: ".len());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, failure_persistence: None, rng_seed: common::property_seed().map_or(RngSeed::Random, RngSeed::Fixed), ..ProptestConfig::default() })]

    #[test]
    fn random_edits_of_a_valid_case_never_panic(edits in prop::collection::vec(edit_strategy(), 1..6)) {
        load_never_panics(&apply(BASE, &edits), &[]);
    }

    #[test]
    fn random_set_values_never_panic(sets in prop::collection::vec(set_arg(), 1..4)) {
        load_never_panics(BASE, &sets);
    }

    #[test]
    fn random_edits_and_sets_together_never_panic(
        edits in prop::collection::vec(edit_strategy(), 0..3),
        sets in prop::collection::vec(set_arg(), 0..3),
    ) {
        load_never_panics(&apply(BASE, &edits), &sets);
    }

    #[test]
    fn arbitrary_text_never_panics(text in any::<String>(), sets in prop::collection::vec(any::<String>(), 0..2)) {
        load_never_panics(&text, &sets);
    }
}
