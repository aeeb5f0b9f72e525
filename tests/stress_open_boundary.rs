//! Stability under stress with open boundaries: an inflow into the dam break's box with an
//! open top, to t = 2 s: finite, φ bounded, the liquid's volume balanced at every frame.

mod common;

#[test]
fn an_inflow_into_the_dam_break_box_with_an_open_top_stays_stable_and_balanced() {
    let loaded = common::load(
        "dambreak",
        &[
            "fluid.cells=[64,64]",
            "time.end=2.0",
            "time.output_interval=0.02",
            "fluid.boundaries.left={kind=\"inflow\", velocity=0.5, span=[0.1, 0.3]}",
            "fluid.boundaries.top={kind=\"open\"}",
        ],
    );
    let (sim, frames) = common::run(&loaded);
    let v0 = frames[0].liquid_volume.unwrap();
    let balance = common::balance_error(&frames, v0);
    let f = sim.fluid.as_ref().unwrap();
    let (lo, hi) = f.phi_range();
    let worst = frames
        .iter()
        .map(|f| f.max_liquid_speed.unwrap())
        .fold(0.0, f64::max);
    let last = frames.last().unwrap();
    eprintln!(
        "dam break + inflow 0.5 m/s, open top, 64² to 2 s: {} steps, liquid in {:.4} m², out \
         {:.4} m², φ in [{lo:.1e}, {:.1e}], largest liquid speed {worst:.2} m/s, balance {balance:.1e}",
        sim.steps,
        last.liquid_in.unwrap(),
        last.liquid_out.unwrap(),
        hi - 1.0
    );
    assert!((last.liquid_in.unwrap() - 0.5 * 0.2 * 2.0).abs() < 1e-12);
    assert!(balance < 1e-10, "volume balance {balance:e}");
    assert!(lo > -1e-12 && hi < 1.0 + 1e-12, "φ in [{lo}, {hi}]");
    assert!(worst < 10.0, "liquid speed {worst}");
}
