//! A liquid layer at rest in gravity stays at rest: the projection's face density and the
//! Poisson operator are the same, so hydrostatics is an exact discrete solution.

mod common;

const CASE: &str = r#"
[domain]
size = [1.0, 1.0]
gravity = [0.0, -9.81]
[time]
end = 1.0
output_interval = 0.05
[fluid]
cells = [32, 32]
# Tighter than the default 1e-8: the first step's solve (from p = 0) stops at its tolerance
# and, warm-started from then on with nothing left to do, its residual divergence stays
# and moves liquid every step (2.2e-13 of the volume in 1 s at 1e-8). The round-off claims
# below are about the discretisation, so the solve is taken to round-off here.
pressure_tolerance = 1e-12
liquid = { density = 1000.0 }
gas = { density = 1.0 }
[[fluid.liquid_boxes]]   # interface in the middle of cell row 9 (h = 1/32)
min = [0.0, 0.0]
max = [1.0, 0.296875]
"#;

#[test]
fn still_water_stays_still_for_one_second() {
    for ratio in ["1.0", "0.1"] {
        // 1000:1 and 10000:1
        let loaded = common::load_text(CASE, &[&format!("fluid.gas.density={ratio}")]);
        let (sim, frames) = common::run(&loaded);
        let worst = frames
            .iter()
            .map(|f| f.max_speed.unwrap())
            .fold(0.0, f64::max);
        // Round-off bound: each step the gas faces see a pressure difference of two ~ρ_l g H
        // values carrying an absolute error ε ρ_l g H, turned into a velocity by Δt/(ρ_g h);
        // summed over all steps. Exact balance means nothing grows beyond that.
        let rho_g: f64 = ratio.parse().unwrap();
        let p_max = 1000.0 * 9.81 * 0.296875;
        let per_step = f64::EPSILON * p_max * frames[1].dt / (rho_g * (1.0 / 32.0));
        let bound = sim.steps as f64 * per_step;
        eprintln!(
            "gas density {ratio}: max speed {worst:e} m/s over 1 s; round-off bound {bound:e}"
        );
        assert!(
            worst < bound,
            "gas density {ratio}: max speed {worst:e} m/s over 1 s > round-off bound {bound:e}"
        );
        assert!(worst < 1e-8, "gas density {ratio}: max speed {worst:e} m/s");
        let f = sim.fluid.as_ref().unwrap();
        let dv = (f.liquid_volume() - 0.296875).abs() / 0.296875;
        assert!(dv < 1e-13, "volume change {dv:e}"); // round-off of a 1024-term sum
        let phi = f.liquid_fraction();
        assert!(
            (phi[9 * 32 + 5] - 0.5).abs() < 1e-10,
            "the half-full row moved: {}",
            phi[9 * 32 + 5]
        );
    }
}
