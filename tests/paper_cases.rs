//! The paper's Section 4 cases, run at 64² so the suite stays fast (the default grid is
//! 128²; its numbers are in docs/validation.md): Fig. 2's trend and Fig. 3's retention.

mod common;

/// Displacement from its anchor of trapping particle `id` at the end time.
fn displacement(frames: &[sieveflow::summary::Frame], anchors: &[[f64; 2]], id: usize) -> f64 {
    let p = frames.last().unwrap().particles[id];
    ((p.x - anchors[id][0]).powi(2) + (p.y - anchors[id][1]).powi(2)).sqrt()
}

#[test]
fn fig2_smaller_k_and_smaller_c_give_larger_displacement() {
    let mut d = Vec::new();
    for k in ["1.0e4", "5.0e3"] {
        for zeta in ["0.7071068", "0.1767767"] {
            let sets = [
                "fluid.cells=[64,64]".to_string(),
                format!("trapping.stiffness={k}"),
                format!("trapping.damping_ratio={zeta}"),
            ];
            let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
            let loaded = common::load("fig2", &sets);
            let anchors: Vec<[f64; 2]> = loaded
                .scene
                .particles
                .iter()
                .map(|p| p.anchor().unwrap())
                .collect();
            let (sim, frames) = common::run(&loaded);
            assert!((sim.t - 0.35).abs() < 1e-12);
            // particle 0 is the one the surge reaches first (the bottom of the wall)
            d.push(displacement(&frames, &anchors, 0));
            eprintln!(
                "k = {k}, zeta = {zeta}: displacement at t = 0.35 s {:.4} m",
                d[d.len() - 1]
            );
        }
    }
    // order: (1e4, c) < (1e4, c/4) < (5e3, c) < (5e3, c/4)
    assert!(d[0] < d[1], "smaller c must move more at k = 1e4: {d:?}");
    assert!(d[2] < d[3], "smaller c must move more at k = 5e3: {d:?}");
    assert!(d[1] < d[2], "smaller k must move more: {d:?}");
}

#[test]
fn fig3_moving_particles_are_held_while_liquid_passes() {
    let loaded = common::load("fig3", &["fluid.cells=[64,64]"]);
    let scene = loaded.scene.clone();
    let mut sim = sieveflow::sim::Simulation::new(scene);
    let mut frames = common::Frames(Vec::new());
    sim.run(&mut frames, &std::sync::atomic::AtomicBool::new(false))
        .expect("fig3 ran");
    let r = sim.retention().expect("fig3 has a porous body and a fluid");
    eprintln!("fig3 at 64², t = {}: {r:?}", sim.t);
    assert_eq!(r.moving_total, 4);
    assert_eq!(
        r.moving_downstream, 0,
        "a moving particle passed the porous body"
    );
    assert!(
        r.liquid_downstream > 0.02,
        "liquid must pass the porous body: {} m²",
        r.liquid_downstream
    );
    // and at t = 0.35 s already (the paper's Fig. 3 instant)
    let at = frames.0.iter().find(|f| (f.t - 0.35).abs() < 1e-9).unwrap();
    let filter_x = r.filter_x;
    let passed = at
        .particles
        .iter()
        .zip(&loaded.scene.particles)
        .filter(|(p, s)| s.kind == sieveflow::scene::Kind::Moving && p.x > filter_x)
        .count();
    assert_eq!(
        passed, 0,
        "at t = 0.35 s a moving particle is past x = {filter_x}"
    );
}
