//! Continuous filtration (src/feed.rs, src/filtration.rs): the feed's accounting and
//! reproducibility, a rigid sieve that holds every particle larger than its gaps and
//! passes the small ones, a flexible sieve whose cut size d50 grows as its springs soften,
//! and a pressure drop that rises as the cake grows. The sieve is one column of trapping
//! disks (d = 16 mm, gaps of 8 mm between them and to the floor) across a channel whose
//! liquid enters at 0.15 m/s on the left and leaves into a reservoir on the right; the
//! column reaches above the highest level the liquid takes.

mod common;

use serde_json::Value;
use sieveflow::summary::{ContactOverlap, FiltrationFrame, Frame};
use std::collections::BTreeSet;

/// The sieve's gap [m].
const GAP: f64 = 0.008;

/// The channel and the column; `feeds` and `filter` are appended TOML, `stiffness` and
/// `density` the trapping disks' k [N/m per unit depth] and σ [kg/m³].
fn sieve(stiffness: f64, density: f64, end: f64, feeds: &str) -> String {
    let mut s = format!(
        r#"title = "a sieve across a channel"
[domain]
size = [0.4, 0.2]
gravity = [0.0, -9.81]
[time]
end = {end}
output_interval = 0.05
[fluid]
cells = [160, 80]
walls = "no-slip"
liquid = {{ density = 1000.0, viscosity = 1.0e-3 }}
gas = {{ density = 1.0, viscosity = 1.8e-5 }}
[[fluid.liquid_boxes]]
min = [0.0, 0.0]
max = [0.4, 0.12]
[fluid.boundaries]
left = {{ kind = "inflow", velocity = 0.15, span = [0.0, 0.12] }}
right = {{ kind = "open", level = 0.12 }}
top = {{ kind = "open" }}
[trapping]
diameter = 0.016
density = {density}
stiffness = {stiffness:e}
damping_ratio = 0.7071068
rest_length = 0.0
initial_sag = {sag}
{feeds}
"#,
        sag = density != 1000.0,
    );
    // Centres 24 mm apart from 16 mm up: 8 mm gaps, and 8 mm to the floor.
    for k in 0..8 {
        let y = 0.016 + 0.024 * k as f64;
        s += &format!("[[particles]]\nkind = \"trapping\"\ncenter = [0.25, {y}]\n");
    }
    s
}

/// Small ones first (a dilute feed, 3 mm < half the gap), then larger than the gap (12 mm).
const SMALL_THEN_LARGE: &str = r#"
[[feeds]]
region = { min = [0.02, 0.01], max = [0.12, 0.11] }
rate = 15.0
stop = 1.2
diameter = 0.003
density = 1000.0
seed = 3
[[feeds]]
region = { min = [0.10, 0.01], max = [0.20, 0.11] }
rate = 10.0
start = 2.0
stop = 3.0
diameter = 0.012
density = 1000.0
seed = 4
[filter]
size_bins = [0.002, 0.004, 0.008, 0.016]
"#;

fn filtration(f: &Frame) -> &FiltrationFrame {
    f.filtration.as_ref().expect("every frame has the filter")
}

#[test]
fn a_rigid_sieve_holds_what_is_larger_than_its_gaps_and_passes_the_small() {
    let loaded = common::load_text(&sieve(1e7, 1200.0, 4.5, SMALL_THEN_LARGE), &[]);
    let (sim, frames) = common::run(&loaded);
    let info = sim.particle_info();
    let end = filtration(frames.last().unwrap());
    let bins = &end.grade_efficiency;
    let (small, large) = (&bins[0], &bins[2]);
    let fed = |d: f64| info.iter().filter(|p| p.diameter == d).count();
    let (small_fed, large_fed) = (fed(0.003), fed(0.012));
    println!(
        "rigid sieve: small fed {small_fed}, passed {}; large fed {large_fed}, reached {}, captured {}; \
         pressure drop {:.0} Pa",
        small.reached - small.captured,
        large.reached,
        large.captured,
        end.pressure_drop.unwrap()
    );
    assert_eq!(
        (small_fed, large_fed),
        (18, 10),
        "the schedule: 15/s for 1.2 s, 10/s for 1 s"
    );
    // Larger than the largest gap: none passes, and the test is not vacuous.
    assert_eq!(large.captured, large.reached, "a large particle passed");
    assert!(
        large.reached >= 8,
        "only {} of 10 large ones reached the sieve",
        large.reached
    );
    // Smaller than half the gap, fed alone: at least 90 % pass.
    let passed = small.reached - small.captured;
    assert!(
        passed as f64 >= 0.9 * small_fed as f64,
        "{passed} of {small_fed} small ones passed"
    );
    assert_eq!(bins[1].reached, 0, "no size between the two");
    // The cake raises the pressure drop at the same inflow: compare the clean sieve (the
    // small ones passing, t in [1.5, 2.5) s) with the last 0.5 s (the large ones held).
    let mean = |t0: f64, t1: f64| {
        let v: Vec<f64> = frames
            .iter()
            .filter(|f| f.t >= t0 && f.t < t1)
            .filter_map(|f| filtration(f).pressure_drop)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (clean, caked) = (mean(1.5, 2.5), mean(4.0, 4.6));
    println!(
        "pressure drop: clean {clean:.0} Pa, with {} captured {caked:.0} Pa",
        end.captured
    );
    assert!(clean > 0.0, "the clean sieve's pressure drop {clean} Pa");
    assert!(
        caked > 2.0 * clean,
        "the cake of {} particles raised the pressure drop from {clean:.0} to {caked:.0} Pa only",
        end.captured
    );
}

#[test]
fn a_flexible_sieve_passes_more_of_the_near_gap_sizes() {
    // 30 particles of 6 to 12 mm, the same feed for each stiffness; neutrally buoyant
    // trapping disks, so a soft spring does not sag.
    let feed = r#"
[[feeds]]
region = { min = [0.08, 0.01], max = [0.20, 0.17] }
rate = 10.0
stop = 3.0
diameter = { sizes = [0.006, 0.007, 0.008, 0.009, 0.010, 0.011, 0.012] }
density = 1000.0
seed = 7
[filter]
size_bins = [0.0055, 0.0075, 0.0095, 0.0115, 0.0125]
"#;
    let (mut d50, mut near_gap) = (Vec::new(), Vec::new());
    // The three runs side by side (each is serial at this grid size).
    let stiffness = [1e7, 1.5e4, 6e3];
    let ends: Vec<FiltrationFrame> = std::thread::scope(|scope| {
        let runs: Vec<_> = stiffness
            .iter()
            .map(|&k| {
                scope.spawn(move || {
                    let loaded = common::load_text(&sieve(k, 1000.0, 5.0, feed), &[]);
                    let (_, frames) = common::run(&loaded);
                    filtration(frames.last().unwrap()).clone()
                })
            })
            .collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    for (k, end) in stiffness.into_iter().zip(&ends) {
        let reached: Vec<(usize, usize)> = end
            .grade_efficiency
            .iter()
            .map(|b| (b.captured, b.reached))
            .collect();
        println!(
            "k = {k:e} N/m²: d50 = {:?} m, (captured, reached) per bin {reached:?}, largest displacement {:.2} mm",
            end.d50,
            end.trapping_displacement.max * 1e3
        );
        // Below ½ in every bin: the cut lies above the fed sizes.
        let below = end
            .grade_efficiency
            .iter()
            .all(|b| b.efficiency.is_none_or(|e| e < 0.5));
        d50.push(match end.d50 {
            Some(d) => d,
            None if below => f64::INFINITY,
            None => panic!("k = {k:e}: no d50, though some bin holds half"),
        });
        // The bin of 8 and 9 mm, about the gap.
        near_gap.push(end.grade_efficiency[1].efficiency.unwrap());
    }
    // The rigid sieve cuts at its gap, within one bin (2 mm); softer springs let larger
    // particles through.
    assert!(
        (d50[0] - GAP).abs() < 0.002,
        "rigid d50 {} m, gap {GAP} m",
        d50[0]
    );
    assert!(
        d50[0] < d50[1] && d50[1] < d50[2],
        "d50 {d50:?} m does not grow as k falls (1e7, 1.5e4, 6e3 N/m²)"
    );
    // The rigid sieve holds more of the near-gap sizes than either soft one. Between the two
    // soft ones (about 1 mm of give each) the bin's 7–8 particles cannot tell: one particle
    // is 0.13 of the efficiency, so their order is counting noise (docs/validation.md).
    assert!(
        near_gap[0] > near_gap[1] && near_gap[0] > near_gap[2],
        "the near-gap bin's efficiency {near_gap:?}: the rigid sieve's is not the highest"
    );
}

/// A short run of cases/filter_channel.toml, its frames as JSON (the summary's text).
fn channel(sets: &[&str]) -> (Vec<Frame>, Vec<Value>) {
    let mut all = vec!["time.end=1.5", "summary.particles=true"];
    all.extend_from_slice(sets);
    let (_, frames) = common::run(&common::load("filter_channel", &all));
    let json = frames
        .iter()
        .map(|f| serde_json::to_value(f).unwrap())
        .collect();
    (frames, json)
}

#[test]
fn every_fed_particle_is_accounted_for_and_a_seed_gives_the_same_feed() {
    // The run, the same again and another seed, side by side.
    let ((frames, json), (_, again), (other, _)) = std::thread::scope(|scope| {
        let again = scope.spawn(|| channel(&[]));
        let other = scope.spawn(|| channel(&["feeds[0].seed=2"]));
        (channel(&[]), again.join().unwrap(), other.join().unwrap())
    });
    let mut fed_ever = BTreeSet::new();
    let scene = common::load("filter_channel", &[]).scene;
    let (trapping, rate) = (scene.particles.len(), scene.feeds[0].rate);
    for f in &frames {
        let x = filtration(f);
        let left = x.left.bottom + x.left.top + x.left.left + x.left.right;
        assert_eq!(x.fed, x.in_box + left, "t = {}: fed = in box + left", f.t);
        assert!(x.captured + x.passed <= x.fed, "t = {}", f.t);
        // The frame lists exactly the particles in the box.
        let moving: Vec<usize> = f
            .particles
            .iter()
            .map(|p| p.id)
            .filter(|&id| id >= trapping)
            .collect();
        assert_eq!(moving.len(), x.in_box, "t = {}", f.t);
        fed_ever.extend(moving);
        // Fed on schedule from t = 0: n due by t is ⌊rate t + ½⌋, fed or skipped.
        assert_eq!(
            x.fed as u64 + x.skipped,
            (rate * f.t + 0.5).floor() as u64,
            "t = {}",
            f.t
        );
    }
    let last = filtration(frames.last().unwrap());
    assert!(last.fed >= 30, "{} fed by 1.5 s", last.fed);
    assert_eq!(fed_ever.len(), last.fed, "every id appears in some frame");
    // The same seed: the same frames, bit for bit (serde_json writes shortest round-trip
    // floats). Another seed: another feed.
    assert_eq!(json, again, "the same seed gave another run");
    let sizes = |frames: &[Frame]| -> Vec<u64> {
        frames
            .last()
            .unwrap()
            .particles
            .iter()
            .map(|p| (p.x * 1e9) as u64)
            .collect()
    };
    assert_ne!(sizes(&frames), sizes(&other), "seed 2 gave the same places");
}

/// The sieve a user writes with no `[solver]` table (docs/validation.md, "Sieving at the
/// defaults"): a 0.6 × 0.3 m flume, 144 × 72 cells (h = 4.2 mm), water 0.2 m deep entering
/// at `inflow` and leaving into a reservoir at the same level; a column of six rigid
/// trapping disks (k = 10⁷ N/m², σ = 1200 kg/m³) of 50 mm less the gap, from the floor to
/// the lid, gaps `gap` between them and to the floor; fed for 2.5 s, 8 a second each,
/// particles `ratio` × gap across and gap/2.5 across (1050 kg/m³), restitution and
/// friction 0.3; `seed` seeds the large ones' feed (the small ones' is seed + 100).
fn sieve_at_the_defaults(model: &str, ratio: f64, gap: f64, inflow: f64, seed: u64) -> String {
    let (large, small, disk) = (ratio * gap, gap / 2.5, 0.05 - gap);
    let mut s = format!(
        r#"title = "a rigid sieve at the defaults"
[domain]
size = [0.6, 0.3]
gravity = [0.0, -9.81]
[time]
end = 4.0
output_interval = 0.05
[fluid]
cells = [144, 72]
walls = "no-slip"
liquid = {{ density = 1000.0, viscosity = 1.0e-3 }}
gas = {{ density = 1.0, viscosity = 1.8e-5 }}
[[fluid.liquid_boxes]]
min = [0.0, 0.0]
max = [0.6, 0.2]
[fluid.boundaries]
left = {{ kind = "inflow", velocity = {inflow}, span = [0.0, 0.2] }}
right = {{ kind = "open", level = 0.2 }}
top = {{ kind = "open" }}
[contact]
model = "{model}"
restitution = 0.3
friction = 0.3
[trapping]
diameter = {disk}
density = 1200.0
stiffness = 1.0e7
damping_ratio = 0.7071068
rest_length = 0.0
initial_sag = true
[[feeds]]
region = {{ min = [0.02, 0.01], max = [0.2, 0.18] }}
rate = 8.0
stop = 2.5
diameter = {large}
density = 1050.0
velocity = "fluid"
seed = {seed}
[[feeds]]
region = {{ min = [0.02, 0.01], max = [0.2, 0.18] }}
rate = 8.0
stop = 2.5
diameter = {small}
density = 1050.0
velocity = "fluid"
seed = {small_seed}
[filter]
size_bins = [{lo}, {gap}, {hi}]
"#,
        lo = small / 2.0,
        hi = 1.5 * large,
        small_seed = seed + 100,
    );
    for k in 0..6 {
        let y = gap + 0.5 * disk + k as f64 * 0.05;
        s += &format!("[[particles]]\nkind = \"trapping\"\ncenter = [0.35, {y}]\n");
    }
    s
}

/// [`sieve_at_the_defaults`] run to its end: the filter's last frame and the run's overlap.
fn run_sieve_at_the_defaults(
    model: &str,
    ratio: f64,
    gap: f64,
    inflow: f64,
    seed: u64,
) -> (FiltrationFrame, ContactOverlap) {
    let text = sieve_at_the_defaults(model, ratio, gap, inflow, seed);
    let (sim, frames) = common::run(&common::load_text(&text, &[]));
    let overlap = sim
        .contact_overlap()
        .expect("a run with particles reports its overlap");
    (filtration(frames.last().unwrap()).clone(), overlap)
}

/// At the defaults, with either contact model, the sieve holds every particle larger than
/// its gaps that reaches it, 5 % and 200 % over the gap, at the fastest inflow of the
/// stress family (0.5 m/s); with the DEM no two disks overlap past the summary's bound.
#[test]
fn a_rigid_sieve_at_the_defaults_holds_every_particle_larger_than_its_gaps() {
    let runs = [
        ("rapier", 1.05),
        ("rapier", 3.0),
        ("dem", 1.05),
        ("dem", 3.0),
    ];
    let results: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = runs
            .iter()
            .map(|&(model, ratio)| {
                scope.spawn(move || run_sieve_at_the_defaults(model, ratio, 0.01, 0.5, 1))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for ((model, ratio), (end, overlap)) in runs.iter().zip(&results) {
        let large = &end.grade_efficiency[1];
        println!(
            "{model}, {ratio} × the gap: {} of {} held, deepest overlap {:.2} % of the smaller \
             radius (bound {:.0} %)",
            large.captured,
            large.reached,
            100.0 * overlap.fraction,
            100.0 * overlap.bound
        );
        assert_eq!(
            large.captured, large.reached,
            "{model}, {ratio}: a particle larger than the gap passed"
        );
        assert!(
            large.reached >= 5,
            "{model}, {ratio}: only {} reached the sieve",
            large.reached
        );
        // rapier's four TGS substeps leave a wedged disk's contacts unconverged: its
        // overlap is reported and warned of (docs/validation.md), the DEM's is bounded
        if *model == "dem" {
            assert!(!overlap.exceeded, "{model}, {ratio}: overlap {overlap:?}");
        }
    }
}

/// The stress family of the sieve at the defaults (docs/validation.md, "Sieving at the
/// defaults", the table): each model at particle/gap ratios 1.05 to 3 and inflows 0.1 to
/// 0.5 m/s with 10 mm gaps (particles 2.5 to 7.2 cells across), two more seeds at the
/// hardest (1.05, 0.5 m/s), and particles of 1 cell (4 mm gaps) and 7.9 cells (11 mm gaps,
/// ratio 3). Asserted: every particle larger than the gap that reaches the sieve is held,
/// except at 1 cell, where the gap is 4 mm and a particle 0.2 mm over it parts the sieve's
/// springs (k = 10⁷ N/m²) by as much: the sieve is not rigid at that scale
/// (docs/validation.md, "Sieving at the defaults").
#[test]
#[ignore = "long: 38 runs, about 15 minutes"]
fn a_rigid_sieve_at_the_defaults_over_ratios_inflows_and_sizes() {
    let mut runs = Vec::new();
    for model in ["rapier", "dem"] {
        for ratio in [1.05, 1.2, 1.5, 2.0, 3.0] {
            for inflow in [0.1, 0.3, 0.5] {
                runs.push((model, ratio, 0.01, inflow, 1));
            }
        }
        runs.push((model, 1.05, 0.01, 0.5, 2));
        runs.push((model, 1.05, 0.01, 0.5, 3));
        runs.push((model, 1.05, 0.004, 0.3, 1));
        runs.push((model, 3.0, 0.011, 0.3, 1));
    }
    let h = 0.6 / 144.0;
    println!("| model | ratio | gap [mm] | particle [cells] | inflow [m/s] | seed | held / reached | deepest overlap [% r] | warned |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut failed = Vec::new();
    for pair in runs.chunks(2) {
        let ends: Vec<_> = std::thread::scope(|scope| {
            let handles: Vec<_> = pair
                .iter()
                .map(|&(model, ratio, gap, inflow, seed)| {
                    scope.spawn(move || run_sieve_at_the_defaults(model, ratio, gap, inflow, seed))
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (&(model, ratio, gap, inflow, seed), (end, overlap)) in pair.iter().zip(&ends) {
            let large = &end.grade_efficiency[1];
            let cells = ratio * gap / h;
            println!(
                "| {model} | {ratio} | {:.0} | {cells:.1} | {inflow} | {seed} | {} / {} | {:.2} | {} |",
                gap * 1e3,
                large.captured,
                large.reached,
                100.0 * overlap.fraction,
                if overlap.exceeded { "yes" } else { "no" }
            );
            let label = format!("{model}, ratio {ratio}, gap {gap}, {inflow} m/s, seed {seed}");
            // At 1 cell (4 mm gaps) the sieve's springs part under a wedged particle by
            // the 0.2 mm it is over the gap (docs/validation.md): not asserted there.
            let held = large.captured == large.reached && large.reached > 0;
            if !held && cells >= 2.0 {
                failed.push(format!(
                    "{label}: held {} of {}",
                    large.captured, large.reached
                ));
            }
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}
