//! Open boundaries: liquid flowing in and out through the sides (docs/validation.md,
//! "Open boundaries"). Plane Poiseuille flow against its parabola, still water under an
//! open top, a steady flume, a reservoir level reached from above and below, an inflow
//! (tests/stress_open_boundary.rs: an inflow into the dam break's box with an open top),
//! and the liquid's volume balanced exactly:
//! Σφ h² − its initial value = liquid_in − liquid_out at every frame.
//!
//! `cargo test --release --test open_boundaries -- --nocapture` prints the numbers.

mod common;

use sieveflow::summary::Frame;

// ---------------------------------------------------------------------------------------
// Plane Poiseuille flow

/// A channel H = 1 cm high, 4 H long, full of liquid (ν = 1e-4 m²/s), no-slip floor and
/// lid, a uniform inflow U = 1 cm/s on the left (Re = UH/ν = 1: developed within about
/// 0.6 H), open on the right; run to t = 1.2 H²/ν, when the slowest transient mode,
/// e^(−π²νt/H²), is down to 7e-6. `n` cells across; `profile` the inflow's; the profile
/// error read at x = `station` · H.
fn poiseuille(n: usize, profile: &str, station: f64) -> (f64, f64, f64) {
    let (h_ch, u_mean, mu, rho) = (0.01, 0.01, 0.1, 1000.0);
    let text = format!(
        "[domain]\nsize = [{}, {h_ch}]\ngravity = [0.0, 0.0]\n\
         [time]\nend = {}\noutput_interval = 0.3\n\
         [fluid]\ncells = [{}, {n}]\nwalls = \"no-slip\"\n\
         liquid = {{ density = {rho}, viscosity = {mu} }}\ngas = {{ density = 1.0, viscosity = 1e-5 }}\n\
         [[fluid.liquid_boxes]]\nmin = [0.0, 0.0]\nmax = [{}, {h_ch}]\n\
         [fluid.boundaries]\nleft = {{ kind = \"inflow\", velocity = {u_mean}, profile = \"{profile}\" }}\nright = {{ kind = \"open\" }}\n",
        4.0 * h_ch,
        1.2 * h_ch * h_ch / (mu / rho),
        4 * n,
        4.0 * h_ch
    );
    let loaded = common::load_text(&text, &[]);
    let (sim, _) = common::run(&loaded);
    let f = sim.fluid.as_ref().unwrap();
    let g = *f.grid();
    // the u-faces at the station
    let i = (station * n as f64).round() as usize;
    let peak = 1.5 * u_mean;
    let mut err: f64 = 0.0;
    for j in 0..n {
        let y = (j as f64 + 0.5) * g.h;
        let exact = 6.0 * u_mean * y * (h_ch - y) / (h_ch * h_ch);
        err = err.max((f.u_faces()[g.u(i, j)] - exact).abs());
    }
    // dp/dx from the cell pressures between x = 1.5 H and 3.5 H, the mid row
    let (i0, i1) = (3 * n / 2, 7 * n / 2);
    let p = f.pressure();
    let dpdx = (p[g.c(i1, n / 2)] - p[g.c(i0, n / 2)]) / ((i1 - i0) as f64 * g.h);
    let expected = -12.0 * mu * u_mean / (h_ch * h_ch);
    (err / peak, dpdx / expected - 1.0, sim.steps as f64)
}

#[test]
fn plane_poiseuille_flow_matches_the_parabola_at_second_order() {
    // at x = 3 H (developed, one H from the outlet)
    let (e16, g16, _) = poiseuille(16, "uniform", 3.0);
    let (e32, g32, steps) = poiseuille(32, "uniform", 3.0);
    let order = (e16 / e32).log2();
    eprintln!(
        "Poiseuille: profile error / peak {e16:.3e} (16 across), {e32:.3e} (32, {steps} steps), \
         order {order:.2}; dp/dx error {g16:.2e}, {g32:.2e}"
    );
    assert!(e32 < 0.01, "32 across: profile error {e32:.3e} of the peak");
    assert!(order > 1.8, "order {order:.2} from 16 to 32 cells across");
    assert!(g32.abs() < 0.02, "32 across: dp/dx off by {g32:.2e}");
}

#[test]
fn a_parabolic_inflow_enters_as_the_developed_profile() {
    // Half a channel height from the inlet, a uniform inflow is still developing; the
    // parabolic one is the developed flow already, to the grid's own error.
    let (uniform, _, _) = poiseuille(16, "uniform", 0.5);
    let (parabolic, g, _) = poiseuille(16, "parabolic", 0.5);
    eprintln!(
        "at 0.5 H from the inlet, 16 across: profile error / peak {uniform:.3e} (uniform inflow), \
         {parabolic:.3e} (parabolic); dp/dx error {g:.2e}"
    );
    // measured 3.6e-3 (uniform: 3.6e-2); the developed channel's own error at 16 across,
    // 3 H downstream, is 3.85e-3 of the peak
    assert!(
        parabolic < 0.01,
        "parabolic inflow: profile error {parabolic:.3e}"
    );
    assert!(
        uniform > 5.0 * parabolic,
        "the uniform inflow developed by 0.5 H?"
    );
}

#[test]
#[ignore = "long (about a minute): 64 cells across, 39 000 steps"]
fn plane_poiseuille_flow_at_64_cells_across() {
    let (e32, _, _) = poiseuille(32, "uniform", 3.0);
    let (e64, g64, steps) = poiseuille(64, "uniform", 3.0);
    let order = (e32 / e64).log2();
    eprintln!("Poiseuille 64 across: error {e64:.3e} ({steps} steps), order 32→64 {order:.2}, dp/dx {g64:.2e}");
    assert!(order > 1.8 && g64.abs() < 0.02);
}

// ---------------------------------------------------------------------------------------
// Still water under an open top

#[test]
fn still_water_under_an_open_top_stays_still_with_the_hydrostatic_floor_pressure() {
    let depth = 0.296875; // the middle of cell row 9 (h = 1/32)
    let text = format!(
        "[domain]\nsize = [1.0, 1.0]\ngravity = [0.0, -9.81]\n\
         [time]\nend = 1.0\noutput_interval = 0.05\n\
         [fluid]\ncells = [32, 32]\npressure_tolerance = 1e-12\n\
         liquid = {{ density = 1000.0 }}\ngas = {{ density = 1.0 }}\n\
         [[fluid.liquid_boxes]]\nmin = [0.0, 0.0]\nmax = [1.0, {depth}]\n\
         [fluid.boundaries]\ntop = {{ kind = \"open\" }}\n"
    );
    let loaded = common::load_text(&text, &[]);
    let (sim, frames) = common::run(&loaded);
    let worst = frames
        .iter()
        .map(|f| f.max_speed.unwrap())
        .fold(0.0, f64::max);
    // the round-off bound of tests/still_water.rs: ε ρ_l g H per step, through Δt/(ρ_g h)
    let per_step = f64::EPSILON * 1000.0 * 9.81 * depth * frames[1].dt / (1.0 / 32.0);
    let bound = sim.steps as f64 * per_step;
    let f = sim.fluid.as_ref().unwrap();
    let h = 1.0 / 32.0;
    // the bottom row's pressure extrapolated to the floor: ρ_l g d + ρ_g g (1 − d)
    let floor = f.pressure()[5] + 1000.0 * 9.81 * 0.5 * h;
    let expected = 1000.0 * 9.81 * depth + 1.0 * 9.81 * (1.0 - depth);
    let v0 = depth;
    let drift = (f.liquid_volume() - v0).abs() / v0;
    eprintln!(
        "still water, open top: max speed {worst:.2e} m/s (bound {bound:.2e}); floor pressure \
         {floor:.6} Pa vs ρgh {expected:.6} Pa; volume drift {drift:.1e}"
    );
    assert!(worst < bound && worst < 1e-8, "max speed {worst:e}");
    // The discrete hydrostatic pressure is exact; the solve's absolute floor (1e-15 of the
    // operator's scale, weighted by 1/ρ_l in the liquid) leaves about 1e-8 of it.
    assert!(
        (floor / expected - 1.0).abs() < 1e-7,
        "floor pressure {floor} vs {expected}"
    );
    assert!(drift < 1e-13, "volume {drift:e}");
    assert!(frames.iter().all(|fr| fr.liquid_out.unwrap() < 1e-14));
}

// ---------------------------------------------------------------------------------------
// Steady flume

#[test]
fn a_flume_reaches_a_steady_flow_with_its_volume_balanced() {
    // cases/flume.toml at half its resolution (h = 7.8 mm), to 10 s
    let loaded = common::load("flume", &["fluid.cells=[64,32]"]);
    let (sim, frames) = common::run(&loaded);
    let v0 = frames[0].liquid_volume.unwrap();
    let balance = common::balance_error(&frames, v0);
    let q_in = 0.25 * 0.06;
    // the outflow rate over the last 2 s, from liquid_out
    let last = frames.last().unwrap();
    let back = frames
        .iter()
        .rev()
        .find(|f| f.t <= last.t - 2.0 + 1e-9)
        .unwrap();
    let q_out = (last.liquid_out.unwrap() - back.liquid_out.unwrap()) / (last.t - back.t);
    let q_meas_in = (last.liquid_in.unwrap() - back.liquid_in.unwrap()) / (last.t - back.t);
    eprintln!(
        "flume 64×32 to 10 s: inflow {q_meas_in:.6} m²/s (U h_in = {q_in}), outflow {q_out:.6} m²/s \
         ({:+.2} %), balance {balance:.1e}, {} steps",
        100.0 * (q_out / q_in - 1.0),
        sim.steps
    );
    assert!(
        (q_meas_in / q_in - 1.0).abs() < 1e-12,
        "the inflow is U × span"
    );
    assert!(
        (q_out / q_in - 1.0).abs() < 0.005,
        "outflow {q_out} vs inflow {q_in}"
    );
    assert!(balance < 1e-10, "volume balance {balance:e}");
}

// ---------------------------------------------------------------------------------------
// Reservoir level

/// How a box open onto a reservoir settles.
struct Settling {
    /// The first frame time the level is within a quarter cell of the reservoir's [s].
    reached: Option<f64>,
    /// The largest |level − reservoir level| from `settled` on, in cells.
    worst: f64,
    /// The liquid's and any fluid's largest speed over the run [m/s].
    liquid_speed: f64,
    speed: f64,
    /// Σφ h² − V₀ − (in − out), relative (`common::balance_error`).
    balance: f64,
}

/// A 1 × 0.5 m box (`nx` × nx/2 cells), water `start` deep (μ = 1e-3), the right side open
/// onto a reservoir at `level`, the top open or closed, to `end`; the level in the box is
/// Σφ h² / width, judged from `settled` on.
fn reservoir(
    nx: usize,
    start: f64,
    level: f64,
    top_open: bool,
    walls: &str,
    end: f64,
    settled: f64,
) -> Settling {
    let top = if top_open {
        "top = { kind = \"open\" }\n"
    } else {
        ""
    };
    let text = format!(
        "[domain]\nsize = [1.0, 0.5]\ngravity = [0.0, -9.81]\n\
         [time]\nend = {end}\noutput_interval = 0.05\n\
         [fluid]\ncells = [{nx}, {ny}]\nwalls = \"{walls}\"\n\
         liquid = {{ density = 1000.0, viscosity = 1e-3 }}\ngas = {{ density = 1.0, viscosity = 1.8e-5 }}\n\
         [[fluid.liquid_boxes]]\nmin = [0.0, 0.0]\nmax = [1.0, {start}]\n\
         [fluid.boundaries]\nright = {{ kind = \"open\", level = {level} }}\n{top}",
        ny = nx / 2
    );
    let loaded = common::load_text(&text, &[]);
    let (_, frames) = common::run(&loaded);
    let h = 1.0 / nx as f64;
    let v0 = frames[0].liquid_volume.unwrap();
    let depth = |f: &Frame| f.liquid_volume.unwrap(); // Σφ h² over a width of 1 m
    let peak =
        |speed: fn(&Frame) -> Option<f64>| frames.iter().filter_map(speed).fold(0.0, f64::max);
    Settling {
        reached: frames
            .iter()
            .find(|f| (depth(f) - level).abs() < 0.25 * h)
            .map(|f| f.t),
        worst: frames
            .iter()
            .filter(|f| f.t >= settled)
            .map(|f| (depth(f) - level).abs() / h)
            .fold(0.0, f64::max),
        liquid_speed: peak(|f| f.max_liquid_speed),
        speed: peak(|f| f.max_speed),
        balance: common::balance_error(&frames, v0),
    }
}

/// The targets for one run: from `settled` on the level stays within a quarter cell; the
/// volume balances to 1e-10 of what passed; and the liquid is never faster than the head
/// difference Δh = |start − level| can drive. Steady, a fall through Δh gives √(2 g Δh)
/// (Torricelli); the start is a dam break of height Δh (the reservoir's head is set against
/// the box at once), whose fastest liquid, the front on a dry bed, moves at 2 √(g Δh)
/// (Ritter 1892), √2 times Torricelli's: the bound asserted at the user's grid. On finer grids
/// the jet's splash as the pool reaches the opening can outrun it (2.01 m/s at 256 × 128,
/// filling): there (`splashes`) the bound is the fall from the highest liquid to the floor,
/// √(2 g max(start, level)), which no parcel exceeds while the free surface stays at the
/// atmosphere's pressure (Bernoulli).
fn judge(label: &str, s: &Settling, start: f64, level: f64, splashes: bool) {
    let torricelli = (2.0 * 9.81 * (start - level).abs()).sqrt();
    let bound = if splashes {
        (2.0 * 9.81 * start.max(level)).sqrt()
    } else {
        2.0 * (9.81 * (start - level).abs()).sqrt()
    };
    eprintln!(
        "{label}: within a quarter cell from t = {:?} s, then at most {:.3} cells off; \
         fastest liquid {:.3} m/s = {:.2} √(2gΔh), any fluid {:.3} m/s; balance {:.1e}",
        s.reached,
        s.worst,
        s.liquid_speed,
        s.liquid_speed / torricelli,
        s.speed,
        s.balance
    );
    assert!(s.worst < 0.25, "{label}: {} cells off the level", s.worst);
    assert!(
        s.liquid_speed <= bound,
        "{label}: liquid at {} m/s, more than the bound {bound}",
        s.liquid_speed
    );
    assert!(s.balance < 1e-10, "{label}: volume balance {:e}", s.balance);
}

/// The set-up a user runs: 128 × 64 (h = 7.8 mm), the top open, no-slip walls, draining
/// 0.3 → 0.2 m and filling 0.15 → 0.25 m, to 6 s (sloshing periods ≈ 1 s).
#[test]
fn a_box_open_onto_a_reservoir_drains_or_fills_to_its_level() {
    for (start, level) in [(0.3, 0.2), (0.15, 0.25)] {
        let s = reservoir(128, start, level, true, "no-slip", 6.0, 3.0);
        judge(
            &format!("128 × 64, {start} → {level} m"),
            &s,
            start,
            level,
            false,
        );
    }
}

/// The same over grids 32 × 16 to 256 × 128, the top open and closed, no-slip and
/// free-slip walls, to 12 s, the level judged from 6 s (about 25 minutes, 2 of them per
/// 256 × 128 run).
#[test]
#[ignore = "long: 32 runs up to 256 × 128, about 25 minutes"]
fn a_reservoir_settles_on_every_grid_with_either_top_and_either_wall() {
    for nx in [32, 64, 128, 256] {
        for (start, level) in [(0.3, 0.2), (0.15, 0.25)] {
            for top_open in [true, false] {
                for walls in ["no-slip", "free-slip"] {
                    // judged from 6 s: at 256 × 128 the filling box is 0.37 of its
                    // (3.9 mm) cells off at 3 s, 0.06 over 6–12 s
                    let s = reservoir(nx, start, level, top_open, walls, 12.0, 6.0);
                    let top = if top_open { "open" } else { "closed" };
                    let label =
                        format!("{nx} × {}, {start} → {level} m, {top} top, {walls}", nx / 2);
                    judge(&label, &s, start, level, true);
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Bad input

const BASE: &str = "[domain]\nsize = [1.0, 0.5]\ngravity = [0.0, -9.81]\n\
    [time]\nend = 0.1\noutput_interval = 0.05\n\
    [fluid]\ncells = [32, 16]\nliquid = { density = 1000.0 }\ngas = { density = 1.0 }\n\
    [fluid.boundaries]\n";

/// The case `BASE` + `sides` must be refused with a message containing every needle.
fn refused(sides: &str, needles: &[&str]) {
    let text = format!("{BASE}{sides}");
    let err = sieveflow::case::load_str("bad.toml", &text, &[])
        .err()
        .unwrap_or_else(|| panic!("accepted:\n{sides}"))
        .to_string();
    for n in needles {
        assert!(err.contains(n), "{sides}\n→ {err}\n(missing {n:?})");
    }
}

#[test]
fn bad_boundaries_are_refused_naming_the_key() {
    let open = "right = { kind = \"open\" }\n";
    refused(
        &format!("{open}right = {{ kind = \"wall\" }}\n"),
        &["bad.toml:", "right"],
    );
    refused(
        "left = { kind = \"outflow\" }\n",
        &["fluid.boundaries.left.kind", "inflow"],
    );
    refused(
        "left = { kind = \"open\", speed = 1.0 }\n",
        &["speed", "velocity"],
    );
    for v in ["0.0", "-0.3", "nan", "inf"] {
        refused(
            &format!("{open}left = {{ kind = \"inflow\", velocity = {v} }}\n"),
            &["fluid.boundaries.left.velocity", "> 0"],
        );
    }
    refused(
        &format!("{open}left = {{ kind = \"inflow\" }}\n"),
        &["left.velocity", "missing"],
    );
    for span in ["[0.1, 0.6]", "[-0.1, 0.2]", "[0.3, 0.2]", "[0.2, 0.2]"] {
        refused(
            &format!("{open}left = {{ kind = \"inflow\", velocity = 0.3, span = {span} }}\n"),
            &["fluid.boundaries.left.span", "0.5"],
        );
    }
    refused(
        &format!("{open}left = {{ kind = \"inflow\", velocity = 0.3, span = [0.1, 0.11] }}\n"),
        &["left.span", "narrower than one cell"],
    );
    refused(
        &format!("{open}left = {{ kind = \"inflow\", velocity = 0.3, profile = \"plug\" }}\n"),
        &["fluid.boundaries.left.profile", "parabolic"],
    );
    refused(
        "top = { kind = \"open\", profile = \"parabolic\" }\n",
        &["top.profile", "takes no"],
    );
    refused(
        "top = { kind = \"open\", velocity = 1.0 }\n",
        &["top.velocity", "takes no"],
    );
    refused(
        "bottom = { kind = \"wall\", span = [0.0, 1.0] }\n",
        &["bottom.span", "takes no"],
    );
    refused(
        &format!("{open}left = {{ kind = \"inflow\", velocity = 0.3, level = 0.2 }}\n"),
        &["left.level", "takes no"],
    );
    refused(
        "top = { kind = \"open\", level = 0.2 }\n",
        &["top.level", "left or right"],
    );
    refused(
        "right = { kind = \"open\", level = 0.7 }\n",
        &["right.level", "(0, 0.5)"],
    );
    // 32 cells over 1 m: h = 1/32; at max_dt = 1 ms and CFL ½ the largest speed is 15.6 m/s
    refused(
        &format!("{open}left = {{ kind = \"inflow\", velocity = 20.0 }}\n"),
        &[
            "left.velocity",
            "CFL",
            "at most 1.5625e1 m/s",
            "time.max_dt <=",
        ],
    );
    refused(
        "left = { kind = \"inflow\", velocity = 0.3 }\n",
        &["fluid.boundaries.left", "open side"],
    );
    // and through the binary: exit code 2, nothing written
    let dir = common::scratch("open_boundaries_bad_input");
    let case = dir.join("bad.toml");
    std::fs::write(
        &case,
        format!("{BASE}left = {{ kind = \"inflow\", velocity = -1.0 }}\n{open}"),
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sieveflow"))
        .arg(&case)
        .arg("--out")
        .arg(dir.join("run.mcap"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("fluid.boundaries.left.velocity"));
    assert!(!dir.join("run.mcap").exists());
}

// ---------------------------------------------------------------------------------------
// Particles leaving through an open side

#[test]
fn a_particle_carried_out_through_an_open_side_leaves_the_run() {
    for model in ["rapier", "dem"] {
        // the flume with a disk riding the stream near its open right end
        let loaded = common::load(
            "flume",
            &[
                "fluid.cells=[64,32]",
                "time.end=2.0",
                "time.output_interval=0.1",
                "moving.diameter=0.012",
                "moving.density=900.0",
                "particles=[{kind=\"moving\", center=[0.4, 0.03]}]",
                &format!("contact.model=\"{model}\""),
            ],
        );
        let (sim, frames) = common::run(&loaded);
        let info = sim.particle_info();
        let left = sim.particles_left().unwrap();
        let gone = frames.iter().position(|f| f.particles.is_empty());
        eprintln!(
            "{model}: particle 0 left through {:?} at t = {:?} s (first frame without it: {gone:?}); \
             counts {left:?}",
            info[0].left_through, info[0].left
        );
        assert_eq!(info[0].left_through, Some("right"), "{model}");
        assert_eq!((left.right, left.left, left.top, left.bottom), (1, 0, 0, 0));
        let t = info[0].left.unwrap();
        assert!(
            frames.iter().all(|f| f.particles.is_empty() == (f.t >= t)),
            "{model}"
        );
        // the solid fraction it left behind is gone from the grid
        let alpha: f64 = sim.fluid.as_ref().unwrap().solid_fraction().iter().sum();
        assert_eq!(alpha, 0.0);
    }
}
