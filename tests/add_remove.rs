//! Particles added and removed in the middle of a run with a fluid, with both contact
//! models: the liquid volume Σφ(1 − α) is unchanged by a disk appearing in the gas and
//! grows by no more than the disk's area when one is removed (the fluid around takes its
//! place), the solid fraction in the grid is exactly that of the disks now in the run (no
//! stale footprint), the run goes on conserving the liquid volume, the frames list only the disks present, the summary's records keep
//! every disk with the times it appeared and left, and the recording deletes the
//! departed disk's entities.

mod common;

use foxglove::messages::SceneUpdate;
use prost::Message;
use sieveflow::coupling::Coupling;
use sieveflow::output::FrameSink;
use sieveflow::record::Recorder;
use sieveflow::scene::{Kind, Particle};
use sieveflow::sim::Simulation;

fn liquid_volume(sim: &Simulation) -> f64 {
    sim.fluid.as_ref().unwrap().liquid_volume()
}

/// α of a fresh rasterization of the disks now in the run, on a copy of the fluid.
fn fresh_solid_fraction(sim: &Simulation) -> Vec<f64> {
    let (bodies, mut fluid) = (sim.bodies.as_ref().unwrap(), sim.fluid.clone().unwrap());
    let solids = fluid.solids_mut();
    solids.cell.fill(0.0);
    solids.mass.fill(0.0);
    Coupling::new(bodies, false).rasterize(bodies, &mut fluid);
    fluid.solid_fraction().to_vec()
}

fn step_to(sim: &mut Simulation, t: f64) {
    while sim.t < t {
        sim.step().expect("step");
    }
}

fn add_and_remove(model: &str) {
    let loaded = common::load(
        "fig3",
        &["fluid.cells=[64,64]", &format!("contact.model=\"{model}\"")],
    );
    let mut sim = Simulation::new(loaded.scene.clone());
    let dir = common::scratch(&format!("add_remove_{model}"));
    let mcap = dir.join("run.mcap");
    let mut rec = Recorder::create(&mcap, &loaded.path, &loaded.effective_toml).unwrap();
    rec.frame(&sim.view(), &sim.frame());
    let disk_area = |d: f64| std::f64::consts::PI * 0.25 * d * d;

    step_to(&mut sim, 0.1);
    rec.frame(&sim.view(), &sim.frame());
    let (removed, t_removed) = (5, sim.t); // a moving particle (ids 0–3 are trapping)
    let before = liquid_volume(&sim);
    assert!(sim.remove_particle(removed));
    assert!(!sim.remove_particle(removed), "removed twice");
    let grown = liquid_volume(&sim) - before;
    assert!(
        grown >= -1e-12 && grown <= disk_area(0.1) * (1.0 + 1e-9),
        "{model}: removing a disk of area {} changed the liquid volume by {grown:e}",
        disk_area(0.1)
    );
    assert_eq!(
        sim.fluid.as_ref().unwrap().solid_fraction(),
        &fresh_solid_fraction(&sim)[..],
        "{model}: the removed disk left solid fraction in the grid"
    );

    // A new moving disk in the gas, 2 mm above the top trapping particle (id 3, centre
    // (0.6, 0.48), d = 0.1): it shares cut cells with it, and comes to rest on it.
    let before_insert = liquid_volume(&sim);
    let added = sim.insert_particle(&Particle {
        kind: Kind::Moving,
        diameter: 0.06,
        density: 1500.0,
        center: [0.6, 0.48 + 0.05 + 0.03 + 0.002],
        velocity: [0.0, 0.0],
        tether: None,
    });
    let t_added = sim.t;
    assert_eq!(
        added, 8,
        "ids are never reused: the case has 8 particles, 0–7"
    );
    let change = (liquid_volume(&sim) - before_insert).abs() / before_insert;
    assert!(
        change < 1e-12,
        "{model}: a disk appearing in the gas changed the liquid volume by {change:e}"
    );
    let before = liquid_volume(&sim);
    let alpha = fresh_solid_fraction(&sim);
    assert_eq!(sim.fluid.as_ref().unwrap().solid_fraction(), &alpha[..]);
    let h = 1.0 / 64.0;
    let solid_area: f64 = alpha.iter().sum::<f64>() * h * h;
    let expected: f64 = sim
        .bodies
        .as_ref()
        .unwrap()
        .particles
        .all_props()
        .iter()
        .map(|p| std::f64::consts::PI * p.radius * p.radius)
        .sum();
    // Cut cells are scaled to each disk's exact area; α is clipped at 1 where the
    // trapping disks' footprints touch, so the sum can only fall short.
    assert!(
        solid_area <= expected * (1.0 + 1e-12) && solid_area > 0.99 * expected,
        "Σα h² = {solid_area}, disks' area {expected}"
    );
    rec.frame(&sim.view(), &sim.frame());

    // Remove the trapping particle under it: the cells the two share keep the new disk's α.
    step_to(&mut sim, 0.2);
    let (trapping, t_trapping) = (3, sim.t);
    let drift = (liquid_volume(&sim) - before).abs() / before;
    assert!(
        drift < 1e-10,
        "{model}: liquid volume drifted by {drift:e} in 0.1 s"
    );
    let before = liquid_volume(&sim);
    assert!(sim.remove_particle(trapping));
    let grown = liquid_volume(&sim) - before;
    assert!(
        grown >= -1e-12 && grown <= disk_area(0.1) * (1.0 + 1e-9),
        "{model}: removing the trapping disk changed the liquid volume by {grown:e}"
    );
    let before = liquid_volume(&sim);
    assert_eq!(
        sim.fluid.as_ref().unwrap().solid_fraction(),
        &fresh_solid_fraction(&sim)[..],
        "{model}: removing a disk took its neighbour's solid fraction with it"
    );
    rec.frame(&sim.view(), &sim.frame());

    step_to(&mut sim, 0.3);
    let frame = sim.frame();
    rec.frame(&sim.view(), &frame);
    let ids: Vec<usize> = frame.particles.iter().map(|p| p.id).collect();
    assert_eq!(ids, [0, 1, 2, 4, 6, 7, 8], "{model}: the frame's particles");
    let new = frame.particles.last().unwrap();
    assert!(
        new.y < 0.562 - 0.02,
        "{model}: the added disk falls once its support goes ({})",
        new.y
    );
    // and conserved again after it (docs/validation.md: 1e-10 relative over a whole run)
    let drift = (liquid_volume(&sim) - before).abs() / before;
    assert!(drift < 1e-10, "{model}: liquid volume drifted by {drift:e}");

    let info = sim.particle_info();
    assert_eq!(info.len(), 9);
    assert_eq!(info[removed].left, Some(t_removed));
    assert_eq!(info[trapping].left, Some(t_trapping));
    assert!(info[trapping].max_displacement.is_some());
    assert_eq!(info[added].appeared, t_added);
    assert!(info.iter().enumerate().all(|(k, p)| p.id == k));
    assert!(info
        .iter()
        .filter(|p| p.id != removed && p.id != trapping)
        .all(|p| p.left.is_none()));

    rec.finish().unwrap();
    let bytes = std::fs::read(&mcap).unwrap();
    let scenes: Vec<SceneUpdate> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/scene")
        .map(|m| SceneUpdate::decode(&m.data[..]).unwrap())
        .collect();
    assert_eq!(scenes.len(), 5);
    let entity = |s: &SceneUpdate, id: &str| s.entities.iter().any(|e| e.id == id);
    let deleted =
        |s: &SceneUpdate| -> Vec<String> { s.deletions.iter().map(|d| d.id.clone()).collect() };
    assert!(entity(&scenes[1], "particle/5") && !entity(&scenes[1], "particle/8"));
    assert_eq!(deleted(&scenes[2]), ["particle/5"]);
    assert!(!entity(&scenes[2], "particle/5") && entity(&scenes[2], "particle/8"));
    assert_eq!(deleted(&scenes[3]), ["particle/3", "spring/3"]);
    assert!(!entity(&scenes[3], "spring/3") && entity(&scenes[3], "spring/2"));
    assert!(deleted(&scenes[4]).is_empty(), "deleted once");
}

#[test]
fn particles_added_and_removed_mid_run_with_rapier() {
    add_and_remove("rapier");
}

#[test]
fn particles_added_and_removed_mid_run_with_the_dem() {
    add_and_remove("dem");
}
