//! The gas beside a fast liquid sheet (docs/validation.md, stress: the dam break's run-up
//! jet alone): cargo run --release -p sieveflow-tools --bin sheet_probe -- N [KEY=VALUE...]
//!
//! A sheet 0.01 m thick against the right wall (0.2 ≤ y ≤ 0.5 m) starts at V = 7 m/s upward,
//! interface faces included, without gravity, and runs for 0.03 s on N² cells. Prints the
//! largest gas (φ < 10⁻⁶) and liquid (φ > ½) speeds, and where the fastest gas is relative
//! to the sheet's two ends, every 40 steps. `fluid.gas.density=1000` makes it one fluid.
use sieveflow::case;
use sieveflow::sim::Simulation;

const V: f64 = 7.0;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(256);
    let sets: Vec<String> = args.iter().skip(2).cloned().collect();
    let text = format!(
        "[domain]\nsize = [1.0, 1.0]\ngravity = [0.0, 0.0]\n[time]\nend = 0.03\noutput_interval = 0.03\n\
         [fluid]\ncells = [{n}, {n}]\nliquid = {{ density = 1000.0, viscosity = 0.0 }}\n\
         gas = {{ density = 1.0, viscosity = 0.0 }}\n[[fluid.liquid_boxes]]\nmin = [0.99, 0.2]\nmax = [1.0, 0.5]\n"
    );
    let c = case::load_str("sheet_probe.toml", &text, &sets).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let end = c.scene.end_time;
    let mut sim = Simulation::new(c.scene);
    {
        let f = sim.fluid.as_mut().expect("a fluid");
        let g = *f.grid();
        let phi = f.liquid_fraction().to_vec();
        let (_, v) = f.u_faces_mut();
        for j in 1..g.ny {
            for i in 0..g.nx {
                if phi[g.c(i, j)] > 0.0 || phi[g.c(i, j - 1)] > 0.0 {
                    v[g.v(i, j)] = V;
                }
            }
        }
    }
    let (mut gas_max, mut liquid_max) = (0.0f64, 0.0f64);
    while sim.t < end - 1e-12 {
        sim.step().unwrap_or_else(|e| panic!("{e:?}"));
        let f = sim.fluid.as_ref().unwrap();
        let g = *f.grid();
        let (best, at) = f.fastest_cell(|phi| phi < 1e-6);
        gas_max = gas_max.max(best);
        liquid_max = liquid_max.max(f.max_liquid_speed());
        if sim.steps % 40 == 0 {
            let (tail, head) = ((0.2 + V * sim.t) / g.h, (0.5 + V * sim.t) / g.h);
            let y = at[1] as f64 + 0.5;
            println!(
                "t={:.4} gas {best:.2} m/s in cell {at:?}: {:+.1} cells from the trailing end, {:+.1} from the head",
                sim.t,
                y - tail,
                y - head
            );
        }
    }
    println!(
        "{n}²: largest gas speed {gas_max:.2} m/s ({:.2} V), liquid {liquid_max:.2} m/s, V = {V} m/s",
        gas_max / V
    );
}
