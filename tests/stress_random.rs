//! Stability under stress: randomized scenes as property tests (fluid or none,
//! disks of both kinds, both contact models): finite, conservative, inside the box and
//! apart, checked after every step (tests/common/stress.rs). `PROPTEST_CASES=300
//! STRESS_VERBOSE=1` for a longer search that prints every scene's numbers.

mod common;

use common::stress::{run_checked, Stats, DEM_ALLOWED, FAST_FLOW, RAPIER_ALLOWED};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

#[derive(Debug, Clone)]
struct RandomDisk {
    slot: usize,
    jitter: [f64; 2],
    trapping: bool,
    diameter: f64,
    density: f64,
    velocity: [f64; 2],
    log_k: f64,
    zeta: f64,
    anchor_offset: [f64; 2],
}

#[derive(Debug, Clone)]
struct RandomScene {
    cells: Option<usize>,
    rho_gas: f64,
    mu: f64,
    no_slip: bool,
    boxes: Vec<([f64; 2], [f64; 2])>,
    gx: f64,
    disks: Vec<RandomDisk>,
    dem: bool,
    restitution: f64,
    friction: f64,
}

fn disk_strategy() -> impl Strategy<Value = RandomDisk> {
    (
        (0usize..9, [-0.04..0.04f64, -0.04..0.04f64]),
        (any::<bool>(), 0.06..0.16f64, 300.0..3000.0f64),
        [-3.0..3.0f64, -3.0..3.0f64],
        (3.0..6.0f64, 0.0..1.0f64, [-0.02..0.02f64, -0.02..0.02f64]),
    )
        .prop_map(
            |((slot, jitter), (trapping, diameter, density), velocity, (log_k, zeta, off))| {
                RandomDisk {
                    slot,
                    jitter,
                    trapping,
                    diameter,
                    density,
                    velocity,
                    log_k,
                    zeta,
                    anchor_offset: off,
                }
            },
        )
}

fn scene_strategy() -> impl Strategy<Value = RandomScene> {
    (
        (
            prop_oneof![1 => Just(None), 5 => prop::sample::select(vec![16usize, 24, 32]).prop_map(Some)],
            prop::sample::select(vec![1.0, 0.1]),
            prop::sample::select(vec![0.0, 1e-3]),
            any::<bool>(),
        ),
        prop::collection::vec(
            ([0.0..0.7f64, 0.0..0.7f64], [0.1..0.6f64, 0.1..0.6f64]),
            1..=2,
        ),
        prop_oneof![2 => Just(0.0), 1 => -3.0..3.0f64],
        prop::collection::vec(disk_strategy(), 0..=4),
        (any::<bool>(), 0.0..1.0f64, 0.0..0.5f64),
    )
        .prop_map(
            |((cells, rho_gas, mu, no_slip), boxes, gx, disks, (dem, restitution, friction))| {
                // one disk per slot of a 3 × 3 lattice (pitch 0.3 m): they never overlap at
                // the start (0.3 − 2·0.04 > 0.16 m) and lie inside the box
                let mut seen = [false; 9];
                let disks = disks
                    .into_iter()
                    .filter(|d| !std::mem::replace(&mut seen[d.slot], true))
                    .collect();
                let boxes = boxes
                    .into_iter()
                    .map(|(lo, size)| (lo, [(lo[0] + size[0]).min(1.0), (lo[1] + size[1]).min(1.0)]))
                    .collect();
                RandomScene {
                    cells,
                    rho_gas,
                    mu,
                    no_slip,
                    boxes,
                    gx,
                    disks,
                    dem,
                    restitution,
                    friction,
                }
            },
        )
}

fn scene_text(s: &RandomScene, end: f64) -> String {
    let mut t = format!(
        "[domain]\nsize = [1.0, 1.0]\ngravity = [{}, -9.81]\n[time]\nend = {end}\noutput_interval = {end}\n\
         [contact]\nrestitution = {}\nfriction = {}\nmodel = \"{}\"\n",
        s.gx,
        s.restitution,
        s.friction,
        if s.dem { "dem" } else { "rapier" }
    );
    if let Some(n) = s.cells {
        t += &format!(
            "[fluid]\ncells = [{n}, {n}]\nwalls = \"{}\"\nliquid = {{ density = 1000.0, viscosity = {} }}\n\
             gas = {{ density = {}, viscosity = {} }}\n",
            if s.no_slip { "no-slip" } else { "free-slip" },
            s.mu,
            s.rho_gas,
            s.mu * 0.018
        );
        for (lo, hi) in &s.boxes {
            t += &format!("[[fluid.liquid_boxes]]\nmin = {lo:?}\nmax = {hi:?}\n");
        }
    }
    for d in &s.disks {
        let c = [
            0.2 + 0.3 * (d.slot % 3) as f64 + d.jitter[0],
            0.2 + 0.3 * (d.slot / 3) as f64 + d.jitter[1],
        ];
        t += &format!(
            "[[particles]]\nkind = \"{}\"\ndiameter = {}\ndensity = {}\ncenter = {c:?}\nvelocity = {:?}\n",
            if d.trapping { "trapping" } else { "moving" },
            d.diameter,
            d.density,
            d.velocity
        );
        if d.trapping {
            t += &format!(
                "stiffness = {}\ndamping_ratio = {}\nanchor = [{}, {}]\n",
                10f64.powf(d.log_k),
                d.zeta,
                c[0] + d.anchor_offset[0],
                c[1] + d.anchor_offset[1]
            );
        }
    }
    t
}

/// A scene a random search found: a light disk (σ = 300) launched at 2.5 m/s up through gas
/// of density 0.1 into the underside of a falling liquid box, on a 24² grid (the disk 2.3
/// cells across). Without the sweeps' limit on a cell's outflow, its rim sweeps a cut cell's
/// liquid into the gas until the cell holds less than none, its density turns negative, and
/// the flow spikes to 193 m/s for a step.
const STRIKE: &str = r#"
[domain]
size = [1.0, 1.0]
gravity = [1.2671603856791167, -9.81]
[time]
end = 0.1
output_interval = 0.1
[contact]
restitution = 0
friction = 0
model = "rapier"
[fluid]
cells = [24, 24]
walls = "free-slip"
liquid = { density = 1000.0, viscosity = 0 }
gas = { density = 0.1, viscosity = 0 }
[[fluid.liquid_boxes]]
min = [0.1230014942615789, 0.6014430929068003]
max = [0.35203241182508077, 0.8297309601581568]
[[particles]]
kind = "moving"
diameter = 0.09779505032411029
density = 300
center = [0.2, 0.4805107053095766]
velocity = [0.0, 2.511995282782608]
[[particles]]
kind = "moving"
diameter = 0.06649857836594995
density = 2922.4657832605094
center = [0.17990957170494662, 0.8088041211522043]
velocity = [2.929716526797991, 2.117677708778227]
"#;

#[test]
fn a_disk_striking_the_liquid_leaves_the_flow_bounded() {
    let c = sieveflow::case::load_str("strike.toml", STRIKE, &[]).unwrap();
    let (sim, st, r) = run_checked(&c, |_| {});
    eprintln!(
        "strike: largest fluid speed {:.1} m/s, {:.1} m/s at the end, volume drift {:.1e}",
        st.max_speed,
        sim.fluid.as_ref().unwrap().max_speed(),
        st.volume_drift
    );
    r.unwrap();
    // the disk at 2.5 m/s, the box's fall from 0.4 m at most 2.8 m/s: nothing drives 10 m/s
    assert!(st.max_speed < 10.0, "{st:?}");
    assert!(st.volume_drift < 1e-10, "{st:?}");
}

/// Found by the random search: a light disk inside a falling column of liquid whose rim
/// sweeps a cut cell's liquid through a face more open than the cell's fluid part. Without
/// the sweeps' limit on a cell's outflow, one such cell is left at φ = −2.8e-4, its density
/// (gas of 0.1 kg/m³) negative: the pressure solve breaks down and the step loses 2.4e-6 of
/// the liquid.
const COLUMN: &str = r#"
[domain]
size = [1.0, 1.0]
gravity = [0, -9.81]
[time]
end = 0.1
output_interval = 0.1
[contact]
restitution = 0
friction = 0
model = "rapier"
[fluid]
cells = [32, 32]
walls = "free-slip"
liquid = { density = 1000.0, viscosity = 0 }
gas = { density = 0.1, viscosity = 0 }
[[fluid.liquid_boxes]]
min = [0.0, 0.6690671391847388]
max = [0.13125257964510342, 1.0]
[[fluid.liquid_boxes]]
min = [0.1296772399421514, 0.5953392294978578]
max = [0.3495023175636686, 0.9518375151623291]
[[particles]]
kind = "moving"
diameter = 0.15872612342700512
density = 300
center = [0.23366406856521005, 0.7778625676444479]
velocity = [-0.7657201519117963, -2.451572725476621]
[[particles]]
kind = "moving"
diameter = 0.08404147263607928
density = 300
center = [0.20822811128716556, 0.2]
velocity = [-2.7816219081589324, -2.205060698050421]
"#;

#[test]
fn a_light_disk_in_a_falling_column_keeps_every_cell_s_liquid_and_the_total() {
    let c = sieveflow::case::load_str("column.toml", COLUMN, &[]).unwrap();
    let mut least_phi: f64 = 0.0;
    let (_sim, st, r) = run_checked(&c, |sim| {
        let f = sim.fluid.as_ref().unwrap();
        least_phi = least_phi.min(f.phi_range().0);
    });
    eprintln!(
        "column: volume drift {:.1e}, least φ {least_phi:.1e}, {} steps",
        st.volume_drift, st.steps
    );
    r.unwrap();
    assert!(st.volume_drift < 1e-10, "{st:?}");
    assert!(least_phi > -1e-10, "least φ {least_phi}");
}

fn check_random_scene(s: &RandomScene) -> Result<Stats, TestCaseError> {
    let text = scene_text(s, 0.1);
    let c = sieveflow::case::load_str("random.toml", &text, &[])
        .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    // φ is the liquid fraction of a cell's fluid part 1 − α: its round-off is that of the
    // cell's liquid divided by the fluid part, so the bound is on the excursion times the
    // fluid part (the displacement's slack, 1e-13 of a cell), not on φ alone (1.8e-12
    // measured in a cell 2 % fluid).
    let mut phi_excess: f64 = 0.0;
    let (_sim, st, r) = run_checked(&c, |sim| {
        if let Some(f) = &sim.fluid {
            for (&phi, &solid) in f.liquid_fraction().iter().zip(f.solid_fraction()) {
                let outside = (-phi).max(phi - 1.0).max(0.0);
                phi_excess = phi_excess.max(outside * (1.0 - solid));
            }
        }
    });
    let why = |m: String| TestCaseError::fail(format!("{m}\n{text}"));
    r.map_err(|e| why(format!("stopped: {e:?}")))?;
    if st.volume_drift > 1e-10 {
        return Err(why(format!("liquid volume drift {:e}", st.volume_drift)));
    }
    if phi_excess > 1e-13 {
        return Err(why(format!(
            "phi out of [0, 1] by {phi_excess:e} of a cell's fluid part"
        )));
    }
    // Not a physical bound: a falling liquid box drives the gas through gaps a cell wide
    // (up to 24 m/s); a blow-up passes it.
    if st.max_speed > FAST_FLOW {
        return Err(why(format!(
            "fluid speed {} m/s over {FAST_FLOW} m/s",
            st.max_speed
        )));
    }
    let allowed = if s.dem { DEM_ALLOWED } else { RAPIER_ALLOWED };
    if st.wall_overlap > 2.0 * allowed {
        return Err(why(format!("a disk is {} r into a wall", st.wall_overlap)));
    }
    if st.pair_overlap > allowed {
        return Err(why(format!(
            "two disks overlap by {} (r1 + r2)",
            st.pair_overlap
        )));
    }
    Ok(st)
}

proptest! {
    // A fixed seed, so CI judges the same 24 scenes every time; PROPTEST_RNG_SEED=random
    // (or any number) with PROPTEST_CASES=300 searches further.
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, rng_seed: common::property_seed().map_or(RngSeed::Random, RngSeed::Fixed), ..ProptestConfig::default() })]

    #[test]
    fn random_scenes_stay_finite_conservative_inside_and_apart(s in scene_strategy()) {
        let st = check_random_scene(&s)?;
        if std::env::var("STRESS_VERBOSE").is_ok() {
            eprintln!(
                "model {} cells {:?} disks {}: steps {} pair {:.4} wall {:.4} drift {:.1e} speed {:.2} dt {:.1e}",
                if s.dem { "dem" } else { "rapier" }, s.cells, s.disks.len(), st.steps,
                st.pair_overlap, st.wall_overlap, st.volume_drift, st.max_speed, st.max_dt
            );
        }
    }
}
