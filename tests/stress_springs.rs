//! Stability under stress: spring stiffness up to 1e7 (the Fig. 2 scene, a spring
//! alone, Fig. 3's trapping particles). Checked after every step (tests/common/stress.rs).

mod common;

use common::stress::run_checked;
use sieveflow::sim::Simulation;

#[test]
fn stiff_springs_up_to_1e7_in_the_fig2_scene_stay_bounded() {
    // m = 9.42 kg/m: k = 1e7 gives ω = 1030 rad/s (a period of 6.1 ms, 6 steps of 1 ms; RK4
    // takes 10 substeps), the static sag m g/k = 9.2 µm.
    for (k, zeta) in [
        ("1.0e5", "0.7071068"),
        ("1.0e7", "0.7071068"),
        ("1.0e7", "0.0"),
    ] {
        let sets = [
            "fluid.cells=[64,64]".to_string(),
            format!("trapping.stiffness={k}"),
            format!("trapping.damping_ratio={zeta}"),
        ];
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let c = common::load("fig2", &sets);
        let (_sim, st, r) = run_checked(&c, |_| {});
        let kf: f64 = k.parse().unwrap();
        let sag = c.scene.particles[0].mass() * 9.81 / kf;
        eprintln!(
            "fig2 64², k = {k}, zeta = {zeta}: {} steps, largest displacement {:.3e} m (sag {sag:.2e} m), \
             largest particle speed {:.3e} m/s, fluid {:.2} m/s, pair overlap {:.4}",
            st.steps, st.max_displacement, st.max_particle_speed, st.max_speed, st.pair_overlap
        );
        r.unwrap_or_else(|e| panic!("k = {k}: {e:?}"));
        // The displacement scales as 1/k: k·d_max is the largest spring force, set by the
        // surge's push on the lowest disk (measured 513, 657 and 1228 N/m; about twice the damped
        // value for the undamped spring, which can overshoot).
        assert!(
            kf * st.max_displacement < 2000.0,
            "k = {k}: displacement {} m, spring force {} N/m",
            st.max_displacement,
            kf * st.max_displacement
        );
        assert!(st.volume_drift < 1e-10);
        assert!(st.max_speed < 10.0);
    }
}

#[test]
fn a_stiff_spring_alone_never_gains_energy() {
    // The Section 3 particle (m = 37.70 kg/m) on k = 1e7: ω = 515 rad/s, 21 RK4 substeps a
    // step; undamped, RK4 loses energy slowly, so the distance from the anchor never exceeds
    // r(0) and the energy never rises.
    let c = common::load(
        "oscillator_c4",
        &[
            "trapping.stiffness=1e7",
            "trapping.damping_ratio=0.0",
            "time.end=0.5",
        ],
    );
    let k = 1e7;
    let m = c.scene.particles[0].mass();
    let energy = |sim: &Simulation| {
        let s = sim.bodies.as_ref().unwrap().state(0);
        0.5 * m * (s.vx * s.vx + s.vy * s.vy)
            + 0.5 * k * ((s.x - 0.5).powi(2) + (s.y - 0.5).powi(2))
    };
    let e0 = 0.5 * k * 0.1f64.powi(2);
    let mut e_max: f64 = 0.0;
    let (sim, st, r) = run_checked(&c, |sim| e_max = e_max.max(energy(sim)));
    r.unwrap();
    eprintln!(
        "k = 1e7 alone: {} steps, largest r {:.6} m (r(0) = 0.1), E_max/E(0) - 1 = {:.2e}, E(end)/E(0) = {:.6}",
        st.steps,
        st.max_displacement,
        e_max / e0 - 1.0,
        energy(&sim) / e0
    );
    assert!(st.max_displacement <= 0.1 * (1.0 + 1e-9));
    assert!(e_max <= e0 * (1.0 + 1e-9));
}

#[test]
fn stiff_trapping_particles_hold_the_moving_ones_in_fig3() {
    let c = common::load(
        "fig3",
        &[
            "fluid.cells=[64,64]",
            "trapping.stiffness=1e7",
            "time.end=0.35",
        ],
    );
    let (sim, st, r) = run_checked(&c, |_| {});
    r.unwrap_or_else(|e| panic!("{e:?}"));
    let ret = sim.retention().unwrap();
    eprintln!(
        "fig3 64², k = 1e7: {} steps, largest displacement {:.3e} m, pair overlap {:.4} (r1 + r2), wall {:.4} r, \
         fluid {:.2} m/s, retention {ret:?}",
        st.steps, st.max_displacement, st.pair_overlap, st.wall_overlap, st.max_speed
    );
    assert_eq!(ret.moving_downstream, 0);
    assert!(st.max_displacement < 1e-3);
    assert!(st.pair_overlap < 0.05);
    assert!(st.volume_drift < 1e-10);
}
