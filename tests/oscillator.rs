//! The paper's Section 3: one trapping particle, damped free oscillation, no fluid, no
//! gravity, against the analytical solution; and the Eq. 7 spring away from that special
//! case (r_0 > 0, tangential motion).
//!
//! Errors are the distance |(x, y) − (x, y)_exact| of the centre, which bounds |r − r_exact|.

mod common;

use sieveflow::case::LoadedCase;
use sieveflow::output::{FrameSink, View};
use sieveflow::scene::{ContactModel, SpringIntegrator};
use sieveflow::sim::Simulation;
use sieveflow::summary::Frame;
use std::sync::atomic::AtomicBool;

/// r(t) = r(0) e^(−ζωt) [cos(ω_d t) + ζ/√(1−ζ²) sin(ω_d t)] (docs/method.md), written out here
/// rather than taken from the library, so the test does not check the code against itself.
fn exact(r0: f64, omega: f64, zeta: f64, t: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    r0 * (-zeta * omega * t).exp()
        * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
}

/// Collects every output frame's particle 0 state.
struct Track(Vec<(f64, [f64; 4], f64)>);

impl FrameSink for Track {
    fn frame(&mut self, _view: &View, f: &Frame) {
        let p = &f.particles[0];
        self.0.push((f.t, [p.x, p.y, p.vx, p.vy], f.kinetic_energy));
    }
}

fn run(loaded: &LoadedCase) -> Vec<(f64, [f64; 4], f64)> {
    let mut sim = Simulation::new(loaded.scene.clone());
    let mut track = Track(Vec::new());
    sim.run(&mut track, &AtomicBool::new(false))
        .unwrap_or_else(|e| panic!("run stopped: {e:?}"));
    assert!((sim.t - loaded.scene.end_time).abs() < 1e-12);
    track.0
}

/// Maximum error over every frame, over r(0), and the number of natural periods covered.
fn max_error(loaded: &LoadedCase) -> (f64, f64) {
    let p = &loaded.scene.particles[0];
    let (a, s) = (p.anchor().unwrap(), p.spring().unwrap());
    assert_eq!(s.rest_length, 0.0, "the analytical solution is for r_0 = 0");
    assert_eq!(p.velocity, [0.0, 0.0], "... released at rest");
    let m = p.mass();
    let omega = (s.stiffness / m).sqrt();
    let zeta = s.damping / (2.0 * (s.stiffness * m).sqrt());
    let r0 = p.center[0] - a[0];
    assert_eq!(p.center[1], a[1]);
    let track = run(loaded);
    let mut worst: f64 = 0.0;
    for (t, [x, y, _, _], _) in &track {
        let e = ((x - a[0] - exact(r0, omega, zeta, *t)).powi(2) + (y - a[1]).powi(2)).sqrt();
        worst = worst.max(e / r0);
    }
    let periods = loaded.scene.end_time * omega / (2.0 * std::f64::consts::PI);
    (worst, periods)
}

fn with_dt(spring: &str, dt: f64) -> Vec<String> {
    vec![
        format!("solver.spring=\"{spring}\""),
        format!("time.max_dt={dt:e}"),
        // Every step is a frame, so the maximum is over every step.
        format!("time.output_interval={dt:e}"),
    ]
}

#[test]
fn section3_cases_are_the_papers() {
    // ζ = 1/√2 and 1/(4√2): the paper's 0.7071068 and 0.1767767
    let inv_sqrt2 = std::f64::consts::FRAC_1_SQRT_2;
    for (name, zeta) in [
        ("oscillator_c1", inv_sqrt2),
        ("oscillator_c4", inv_sqrt2 / 4.0),
    ] {
        let l = common::load_sets(name, &[]);
        let p = &l.scene.particles[0];
        let s = p.spring().unwrap();
        let m = p.mass();
        assert_eq!((p.diameter, p.density, s.stiffness), (0.2, 1200.0, 1.0e4));
        assert!((m - 37.699).abs() < 1e-3, "m = {m}");
        // c = sqrt(2km) and sqrt(2km)/4, to the 7 digits of the case file.
        let c_paper = (2.0 * s.stiffness * m).sqrt() / if zeta > 0.5 { 1.0 } else { 4.0 };
        assert!(
            (s.damping - c_paper).abs() < 1e-6 * c_paper,
            "{name}: c = {}",
            s.damping
        );
        assert_eq!(l.scene.gravity, [0.0, 0.0]);
        assert!(l.scene.fluid.is_none());
        let ContactModel::Rapier(r) = &l.scene.contact.model else {
            panic!("{name}: the rapier contact model");
        };
        assert_eq!(r.spring, SpringIntegrator::Exact);
    }
}

#[test]
fn section3_cases_match_the_analytical_solution_at_their_defaults() {
    for name in ["oscillator_c1", "oscillator_c4"] {
        let (err, periods) = max_error(&common::load_sets(name, &[]));
        eprintln!("{name}: max error {err:.3e} r(0) over {periods:.2} periods");
        assert!(periods >= 5.0, "{name}: only {periods} periods");
        assert!(err <= 1e-4, "{name}: max error {err:e} r(0) > 1e-4 r(0)");
    }
}

#[test]
fn exact_spring_path_is_fourth_order() {
    // dt = 4, 2, 1 ms: one RK4 substep each (omega h <= 0.25), errors 1e-7..1e-10 r(0),
    // far above round-off (~1e-13 r(0)).
    for name in ["oscillator_c1", "oscillator_c4"] {
        let e: Vec<f64> = [4e-3, 2e-3, 1e-3]
            .iter()
            .map(|&dt| max_error(&common::load_sets(name, &with_dt("exact", dt))).0)
            .collect();
        for w in e.windows(2) {
            let order = (w[0] / w[1]).log2();
            eprintln!(
                "{name} exact: {:.3e} -> {:.3e}, order {order:.3}",
                w[0], w[1]
            );
            assert!(
                (3.7..=4.3).contains(&order),
                "{name}: order {order} ({e:?})"
            );
        }
    }
}

#[test]
fn rapier_joint_path_is_first_order_and_misses_the_tolerance() {
    for name in ["oscillator_c1", "oscillator_c4"] {
        let e1 = max_error(&common::load_sets(name, &with_dt("rapier-joint", 1e-3))).0;
        let e2 = max_error(&common::load_sets(name, &with_dt("rapier-joint", 5e-4))).0;
        let ratio = e1 / e2;
        eprintln!("rapier-joint {name}: {e1:.3e} -> {e2:.3e}, ratio {ratio:.3}");
        assert!((1.8..=2.2).contains(&ratio), "{name}: ratio {ratio}");
        // The reason the cases use the exact path: at the default step the joint is 10x
        // (c1) to 40x (c4) outside the tolerance. If rapier improves, revisit the choice.
        assert!(
            e1 > 1e-4,
            "{name}: rapier joint error {e1:e} now within tolerance"
        );
    }
}

/// Energy per unit depth: kinetic + spring, ½ m v² + ½ k (r − r_0)².
fn energies(loaded: &LoadedCase) -> Vec<(f64, f64, f64)> {
    let p = &loaded.scene.particles[0];
    let (a, s, m) = (p.anchor().unwrap(), p.spring().unwrap(), p.mass());
    run(loaded)
        .into_iter()
        .map(|(t, [x, y, vx, vy], ke)| {
            let (dx, dy) = (x - a[0], y - a[1]);
            let r = (dx * dx + dy * dy).sqrt();
            assert!((ke - 0.5 * m * (vx * vx + vy * vy)).abs() <= 1e-12 * ke.max(1.0));
            let e = ke + 0.5 * s.stiffness * (r - s.rest_length).powi(2);
            let l = m * (dx * vy - dy * vx); // angular momentum about the anchor
            (t, e, l)
        })
        .collect()
}

fn orbit(zeta: f64) -> Vec<String> {
    vec![
        "trapping.rest_length=0.05".into(),
        format!("trapping.damping_ratio={zeta}"),
        // At r(0) = 0.1 m, moving across the spring: an orbit around the anchor.
        "particles[0].velocity=[0.0, 0.5]".into(),
        "time.output_interval=1e-3".into(), // every step
    ]
}

#[test]
fn tangential_motion_with_rest_length_damped_energy_decays_monotonically() {
    let h = energies(&common::load_sets("oscillator_c4", &orbit(0.1767767)));
    let (e0, l0) = (h[0].1, h[0].2);
    let mut worst_rise: f64 = 0.0;
    for w in h.windows(2) {
        worst_rise = worst_rise.max(w[1].1 - w[0].1);
    }
    let e_end = h.last().unwrap().1;
    let l_drift = h.iter().map(|x| (x.2 - l0).abs()).fold(0.0, f64::max) / l0.abs();
    eprintln!(
        "damped orbit: E {e0:.6} -> {e_end:.6} J/m, worst one-step rise {worst_rise:.3e} J/m, \
         angular momentum drift {l_drift:.3e}"
    );
    // dE/dt = −c (dr/dt)² <= 0. A rise can only be integration error, O(dt^5) per step:
    // allow 1e-12 E(0), i.e. round-off on the sum of the two energies.
    assert!(
        worst_rise <= 1e-12 * e0,
        "energy rose by {worst_rise:e} J/m"
    );
    assert!(
        e_end < 0.9 * e0,
        "the radial motion must be damped: {e0} -> {e_end}"
    );
    // Eq. 7 acts along the anchor–centre line (spring and dashpot alike): a central force,
    // so the angular momentum about the anchor is an invariant (RK4: to O(dt^4)).
    assert!(l_drift <= 1e-8, "angular momentum drift {l_drift:e}");
}

#[test]
fn tangential_motion_with_rest_length_undamped_energy_is_conserved() {
    let h = energies(&common::load_sets("oscillator_c4", &orbit(0.0)));
    let e0 = h[0].1;
    let drift = h.iter().map(|x| (x.1 - e0).abs()).fold(0.0, f64::max) / e0;
    let l_drift = h.iter().map(|x| (x.2 - h[0].2).abs()).fold(0.0, f64::max) / h[0].2.abs();
    eprintln!("undamped orbit: energy drift {drift:.3e} E(0), angular momentum {l_drift:.3e}");
    // RK4 on a linear oscillator loses (omega dt)^6/72 of the energy per step: 2.6e-13 at
    // omega dt = 0.0163, 5e-10 over these 2000 steps (measured here: 9e-10, the orbit's
    // effective frequency being higher). 1e-8 is 10x that; a first-order or wrong spring
    // force would drift by 1e-3 or more.
    assert!(drift <= 1e-8, "energy drift {drift:e} E(0)");
    assert!(l_drift <= 1e-8, "angular momentum drift {l_drift:e}");
}

#[test]
fn undamped_orbit_without_rest_length_is_the_exact_ellipse() {
    // r_0 = 0, c = 0: the isotropic oscillator, x = r(0) cos(wt), y = (v0/w) sin(wt).
    let sets = vec![
        "trapping.damping_ratio=0.0".into(),
        "particles[0].velocity=[0.0, 0.5]".into(),
        "time.output_interval=1e-3".into(),
    ];
    let l = common::load_sets("oscillator_c1", &sets);
    let p = &l.scene.particles[0];
    let (a, k, m) = (p.anchor().unwrap(), p.spring().unwrap().stiffness, p.mass());
    let w = (k / m).sqrt();
    let (r0, v0) = (p.center[0] - a[0], 0.5);
    let worst = run(&l)
        .iter()
        .map(|(t, [x, y, _, _], _)| {
            ((x - a[0] - r0 * (w * t).cos()).powi(2) + (y - a[1] - v0 / w * (w * t).sin()).powi(2))
                .sqrt()
        })
        .fold(0.0, f64::max);
    eprintln!("ellipse: max error {:.3e} r(0)", worst / r0);
    assert!(worst <= 1e-6 * r0, "max error {:e} r(0)", worst / r0);
}
