//! The stress tests' measurements (tests/stress_*.rs): a run stepped by hand, checked after
//! every step (not only at the output frames). Numbers measured with these tests are in
//! docs/validation.md, "Stability under stress".

use sieveflow::case::LoadedCase;
use sieveflow::contact::Partner;
use sieveflow::fluid::Fluid;
use sieveflow::sim::{Simulation, Stop};

/// A fluid speed no flow of these scenes should reach [m/s]: over twenty times the free
/// fall from the top of the 1 m box (4.4 m/s); a blow-up passes it (docs/validation.md
/// names the one random scene found above it).
pub const FAST_FLOW: f64 = 100.0;

/// What a run did, measured after every step.
#[derive(Debug, Default, Clone)]
pub struct Stats {
    pub steps: u64,
    /// Largest (r_i + r_j − |x_i − x_j|)/(r_i + r_j) over pairs and steps (> 0: overlap).
    pub pair_overlap: f64,
    /// Largest (r − distance to a wall)/r over particles, walls and steps.
    pub wall_overlap: f64,
    /// Largest relative change of the liquid volume Σφ(1 − α)h² (the liquid outside the
    /// solids) over the steps.
    pub volume_drift: f64,
    /// Largest fluid speed at a cell centre, gas included [m/s].
    pub max_speed: f64,
    /// Largest speed at the centre of a liquid cell (φ > ½) [m/s].
    pub max_liquid_speed: f64,
    /// Largest particle speed [m/s].
    pub max_particle_speed: f64,
    /// Largest distance of a trapping particle from its anchor [m].
    pub max_displacement: f64,
    /// Largest time step taken [s].
    pub max_dt: f64,
    /// Pairs (i < j) that were in contact at some step.
    pub touched: Vec<(usize, usize)>,
}

pub fn liquid_volume(sim: &Simulation) -> Option<f64> {
    sim.fluid.as_ref().map(|f| f.liquid_volume())
}

impl Stats {
    pub fn observe(&mut self, sim: &Simulation, volume0: Option<f64>) {
        let [w, h] = sim.scene.size;
        if let Some(b) = &sim.bodies {
            let n = b.len();
            let r: Vec<f64> = sim.scene.particles.iter().map(|p| p.radius()).collect();
            let s: Vec<_> = (0..n).map(|i| b.state(i)).collect();
            for i in 0..n {
                for gap in [s[i].x, w - s[i].x, s[i].y, h - s[i].y] {
                    self.wall_overlap = self.wall_overlap.max((r[i] - gap) / r[i]);
                }
                for j in 0..i {
                    let d = ((s[i].x - s[j].x).powi(2) + (s[i].y - s[j].y).powi(2)).sqrt();
                    let sum = r[i] + r[j];
                    self.pair_overlap = self.pair_overlap.max((sum - d) / sum);
                }
                self.max_particle_speed = self
                    .max_particle_speed
                    .max((s[i].vx * s[i].vx + s[i].vy * s[i].vy).sqrt());
                if let Some(a) = b.particles.props(i).anchor() {
                    let d = ((s[i].x - a[0]).powi(2) + (s[i].y - a[1]).powi(2)).sqrt();
                    self.max_displacement = self.max_displacement.max(d);
                }
            }
            for c in b.contacts() {
                if let Partner::Disk(j) = c.other {
                    let pair = (c.i.min(j), c.i.max(j));
                    if !self.touched.contains(&pair) {
                        self.touched.push(pair);
                    }
                }
            }
        }
        if let (Some(f), Some(p0)) = (&sim.fluid, volume0) {
            let p = liquid_volume(sim).unwrap();
            if p0 > 0.0 {
                self.volume_drift = self.volume_drift.max((p - p0).abs() / p0);
            }
            self.max_speed = self.max_speed.max(f.max_speed());
            self.max_liquid_speed = self.max_liquid_speed.max(f.max_liquid_speed());
        }
        self.steps = sim.steps;
    }
}

/// Runs a scene to its end time step by step, measuring after every step; `each` sees the
/// simulation after every step too.
pub fn run_checked(
    loaded: &LoadedCase,
    mut each: impl FnMut(&Simulation),
) -> (Simulation, Stats, Result<(), Stop>) {
    let mut sim = Simulation::new(loaded.scene.clone());
    let volume0 = liquid_volume(&sim);
    let mut stats = Stats::default();
    stats.observe(&sim, volume0);
    let end = loaded.scene.end_time;
    let mut result = Ok(());
    while sim.t < end - 1e-12 {
        let t0 = sim.t;
        if let Err(e) = sim.step() {
            result = Err(e);
            break;
        }
        stats.observe(&sim, volume0);
        stats.max_dt = stats.max_dt.max(sim.t - t0);
        each(&sim);
    }
    (sim, stats, result)
}

/// Where the largest fluid speed is: (speed, cell i, j, φ there, α there).
pub fn where_fastest(f: &Fluid) -> (f64, usize, usize, f64, f64) {
    let (s, [i, j]) = f.fastest_cell(|_| true);
    let c = f.grid().c(i, j);
    (s, i, j, f.liquid_fraction()[c], f.solid_fraction()[c])
}

/// Overlap each contact model allows in these scenes. Measured, the largest over 600 random
/// scenes (two runs of 300, `PROPTEST_CASES=300 STRESS_VERBOSE=1`): rapier 0.007 (r1 + r2)
/// between disks and 0.033 r at a wall; the DEM 0.0019 and 0.0074 r (docs/validation.md,
/// "Stability under stress"). Allowed: rapier's impact overlap is at most one step's approach
/// v_n Δt (≤ 7 m/s × 1 ms against r1 + r2 ≥ 0.06 m) plus its soft contact's static
/// F/(m_eff (2π·30 Hz)²) ≈ 0.55 mm per disk weight; the DEM's ≤ 1 % d at its reference
/// speed (√2 % head-on).
pub const RAPIER_ALLOWED: f64 = 0.1;
pub const DEM_ALLOWED: f64 = 0.03;
