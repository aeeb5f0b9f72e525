mod common;
#[test]
fn probe() {
    let extra: Vec<String> = std::env::var("SETS").unwrap_or_default().split(";").filter(|s| !s.is_empty()).map(String::from).collect(); let mut sets = vec!["fluid.cells=[128,32]".to_string(), "time.end=2.0".to_string()]; sets.extend(extra); let sets: Vec<&str> = sets.iter().map(|s| s.as_str()).collect(); let loaded = common::load("flume", &sets);
    let mut sim = sieveflow::sim::Simulation::new(loaded.scene.clone());
    let mut k = 0;
    while sim.t < 2.0 {
        sim.step().unwrap();
        k += 1;
        if k % 200 == 0 {
            let f = sim.fluid.as_ref().unwrap();
            let (s, [i, j]) = f.fastest_cell(|_| true);
            let (sl, [il, jl]) = f.fastest_cell(|p| p > 0.5);
            let g = f.grid();
            println!("t {:.3} max {:.3} at ({i},{j}) phi {:.3} | liquid {:.3} at ({il},{jl})", sim.t, s, f.liquid_fraction()[g.c(i,j)], sl);
        }
    }
}
