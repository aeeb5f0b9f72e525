//! The dam break of the paper's Section 4 (no particles) against Martin & Moyce (1952), the
//! n² = 2 column: a = 0.3 m wide, 0.6 m high, in a 1 m box. Front error and its tolerance
//! are argued in docs/validation.md.

mod common;

use sieveflow::validation::{martin_moyce_front_error, GATE_DELAY_T};

struct DamBreak {
    front_error: f64,
    front_error_unshifted: f64,
    volume_drift: f64,
    phi_min: f64,
    phi_max: f64,
    max_speed: f64,
}

fn dam_break(n: usize, end: f64) -> DamBreak {
    let cells = format!("fluid.cells=[{n},{n}]");
    let end = format!("time.end={end}");
    let loaded = common::load("dambreak", &[&cells, &end, "time.output_interval=0.005"]);
    let v0 = 0.18;
    let mut sim = sieveflow::sim::Simulation::new(loaded.scene.clone());
    let mut frames = common::Frames(Vec::new());
    // Track boundedness every frame (phi_range), not only at the end.
    struct Watch<'a>(&'a mut common::Frames, f64, f64);
    impl sieveflow::output::FrameSink for Watch<'_> {
        fn frame(&mut self, view: &sieveflow::output::View, f: &sieveflow::summary::Frame) {
            let (lo, hi) = view.fluid.unwrap().phi_range();
            self.1 = self.1.min(lo);
            self.2 = self.2.max(hi);
            self.0.frame(view, f);
        }
    }
    let mut w = Watch(&mut frames, f64::INFINITY, f64::NEG_INFINITY);
    sim.run(&mut w, &std::sync::atomic::AtomicBool::new(false))
        .expect("dam break ran");
    let (phi_min, phi_max) = (w.1, w.2);
    let front: Vec<(f64, f64)> = frames.0.iter().map(|f| (f.t, f.front_x.unwrap())).collect();
    let volume_drift = frames
        .0
        .iter()
        .map(|f| (f.liquid_volume.unwrap() - v0).abs() / v0)
        .fold(0.0, f64::max);
    DamBreak {
        front_error: martin_moyce_front_error(&front, 0.3, 1.0, 9.81, GATE_DELAY_T),
        front_error_unshifted: martin_moyce_front_error(&front, 0.3, 1.0, 9.81, 0.0),
        volume_drift,
        phi_min,
        phi_max,
        max_speed: frames
            .0
            .iter()
            .map(|f| f.max_speed.unwrap())
            .fold(0.0, f64::max),
    }
}

#[test]
fn initial_liquid_is_exact_on_any_grid() {
    for n in [7, 64, 100] {
        let cells = format!("fluid.cells=[{n},{n}]");
        let loaded = common::load("dambreak", &[&cells]);
        let sim = sieveflow::sim::Simulation::new(loaded.scene);
        let v = sim.fluid.as_ref().unwrap().liquid_volume();
        assert!((v - 0.18).abs() < 1e-14, "{n}²: {v}");
    }
    // Overlapping boxes count once: [0,0.3]x[0,0.6] ∪ [0.2,0.5]x[0,0.1] = 0.18 + 0.02
    let text = std::fs::read_to_string(common::case_path("dambreak")).unwrap()
        + "\n[[fluid.liquid_boxes]]\nmin = [0.2, 0.0]\nmax = [0.5, 0.1]\n";
    let loaded = common::load_text(&text, &["fluid.cells=[37,37]"]);
    let v = sieveflow::sim::Simulation::new(loaded.scene)
        .fluid
        .unwrap()
        .liquid_volume();
    assert!((v - 0.20).abs() < 1e-14, "union: {v}");
}

#[test]
fn dam_break_front_matches_martin_moyce_and_conserves_volume() {
    let coarse = dam_break(64, 0.6);
    let fine = dam_break(128, 0.6);
    for (n, r) in [(64, &coarse), (128, &fine)] {
        eprintln!(
            "{n}²: front error {:.4} (unshifted {:.4}), volume drift {:.2e}, phi in [{:.2e}, 1 + {:.2e}], max speed {:.2} m/s",
            r.front_error, r.front_error_unshifted, r.volume_drift, r.phi_min, r.phi_max - 1.0, r.max_speed
        );
        assert!(
            r.volume_drift <= 1e-10,
            "{n}²: liquid volume drift {:e}",
            r.volume_drift
        );
        assert!(
            r.phi_min >= -1e-12 && r.phi_max <= 1.0 + 1e-12,
            "{n}²: phi left [0, 1]: [{}, {}]",
            r.phi_min,
            r.phi_max
        );
    }
    // Tolerances (docs/validation.md): the reference solvers score 0.032–0.072 at 128² on
    // this metric; the two transcriptions of Table 2 differ by up to 0.7 % and Fig. 3's
    // digitised points by up to 2.9 %. Measured here: 0.029 (64²), 0.045 (128²).
    assert!(
        fine.front_error <= 0.05,
        "128² front error {}",
        fine.front_error
    );
    assert!(
        coarse.front_error <= 0.05,
        "64² front error {}",
        coarse.front_error
    );
    // Unshifted, every solver runs ahead of the experiment early on (0.10–0.15).
    assert!(
        fine.front_error_unshifted <= 0.15,
        "128² unshifted front error {}",
        fine.front_error_unshifted
    );
}
