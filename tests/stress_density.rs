//! Stability under stress: density ratios 1000 and 10000 with heavy and light
//! particles in the dam break, and the gas speed at ratio 10000. Checked after every step
//! (tests/common/stress.rs).

mod common;

use common::stress::{run_checked, where_fastest};
use sieveflow::case::LoadedCase;

/// The dam break at 64² (liquid 1000 kg/m³, gas `rho_gas`) with two disks of density
/// `sigma`: one inside the column, one in the gas beside it; to t = 0.25 s, before the surge
/// hits the far wall.
fn dam_break_with_disks(rho_gas: f64, sigma: f64, end: f64) -> LoadedCase {
    let text = format!(
        r#"
[domain]
size = [1.0, 1.0]
gravity = [0.0, -9.81]
[time]
end = {end}
output_interval = 0.05
[fluid]
cells = [64, 64]
liquid = {{ density = 1000.0, viscosity = 0.0 }}
gas = {{ density = {rho_gas}, viscosity = 0.0 }}
[[fluid.liquid_boxes]]
min = [0.0, 0.0]
max = [0.3, 0.6]
[moving]
diameter = 0.1
density = {sigma}
[[particles]]
kind = "moving"
center = [0.15, 0.25]
[[particles]]
kind = "moving"
center = [0.7, 0.6]
[contact]
restitution = 0.5
friction = 0.3
"#
    );
    common::load_text(&text, &[])
}

#[test]
fn density_ratios_1000_and_10000_with_heavy_and_light_disks() {
    for rho_gas in [1.0, 0.1] {
        let mut column_y = Vec::new();
        for sigma in [2000.0, 300.0] {
            let ratio = 1000.0 / rho_gas;
            let c = dam_break_with_disks(rho_gas, sigma, 0.25);
            let (sim, st, r) = run_checked(&c, |_| {});
            let b = sim.bodies.as_ref().unwrap();
            let (s0, s1) = (b.state(0), b.state(1));
            let f = sim.fluid.as_ref().unwrap();
            let (lo, hi) = f.phi_range();
            eprintln!(
                "ratio {ratio:.0}, sigma {sigma}: {} steps, |dSum(phi)|/Sum(phi) {:.1e}, phi in [{lo:.1e}, 1 + {:.1e}], \
                 max fluid speed {:.2} m/s, max particle speed {:.2} m/s, column disk y {:.4} m, gas disk y {:.4} m, wall {:.4} r",
                st.steps,
                st.volume_drift,
                hi - 1.0,
                st.max_speed,
                st.max_particle_speed,
                s0.y,
                s1.y,
                st.wall_overlap
            );
            r.unwrap_or_else(|e| panic!("ratio {ratio}, sigma {sigma}: {e:?}"));
            assert!(
                st.volume_drift < 1e-10,
                "liquid volume drift {}",
                st.volume_drift
            );
            assert!(
                lo > -1e-12 && hi < 1.0 + 1e-12,
                "phi out of [0, 1]: [{lo}, {hi}]"
            );
            // physical: the surge before the wall impact is ≈ 3.5 m/s; a disk falling 0.6 m
            // in gas reaches ≈ 2.4 m/s.
            assert!(st.max_speed < 10.0, "fluid speed {} m/s", st.max_speed);
            assert!(st.max_particle_speed < 10.0);
            assert!(
                st.wall_overlap < 0.1,
                "a disk is {} r into a wall",
                st.wall_overlap
            );
            // the disk in the gas falls (whatever its density)
            assert!(
                s1.y < 0.45,
                "the disk in the gas did not fall: y = {}",
                s1.y
            );
            column_y.push(s0.y);
        }
        // in the column the heavy disk sinks to the floor, the light one (σ/ρ = 0.3) rides
        // the collapsing column's surface, higher by more than a radius
        assert!(
            column_y[0] < 0.1,
            "the heavy disk did not sink: y = {}",
            column_y[0]
        );
        assert!(
            column_y[1] > column_y[0] + 0.05,
            "the light disk is not above the heavy one: {column_y:?}"
        );
    }
}

#[test]
fn gas_speed_stays_physical_at_density_ratio_10000() {
    // The dam break without particles, gas 0.1 kg/m³; the surge is 3.4 m/s at t = 0.3 s.
    // Measured: the largest speed anywhere is the surge front's, 3.43 m/s (64²) and
    // 3.48 m/s (128²). Before momentum was advected in the VOF's two sweeps, liquid passing
    // through a nearly empty gas control volume within one step gave 26.5 / 29.9 m/s here.
    // 10 m/s: the issue's bound, about 3× the surge.
    let mut worst = Vec::new();
    for n in [64, 128] {
        let cells = format!("fluid.cells=[{n},{n}]");
        let c = common::load(
            "dambreak",
            &[&cells, "fluid.gas.density=0.1", "time.end=0.3"],
        );
        let mut w = (0.0, 0.0, 0, 0, 0.0, 0.0);
        let (_sim, _st, r) = run_checked(&c, |sim| {
            let f = where_fastest(sim.fluid.as_ref().unwrap());
            if f.0 > w.0 {
                w = (f.0, sim.t, f.1, f.2, f.3, f.4);
            }
        });
        r.unwrap();
        let (speed, t, i, j, phi, _) = w;
        eprintln!("{n}²: largest speed {speed:.2} m/s at t = {t:.4} s in cell ({i}, {j}), phi = {phi:.2e}");
        worst.push((n, speed, t, i, j));
    }
    assert!(
        worst.iter().all(|w| w.1 < 10.0),
        "(grid, speed, t, i, j): {worst:?}"
    );
}
