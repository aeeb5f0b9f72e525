//! The simulation: owns the parts and advances them in the order of one coupled step.

use crate::contact::{Bodies, Overlap};
use crate::coupling::Coupling;
use crate::feed::Feeder;
use crate::filtration::Tracker;
use crate::fluid::Fluid;
use crate::output::{FrameSink, View};
use crate::scene::{Kind, Particle, Scene, Side, SPEED_LIMIT};
use crate::summary::{
    ContactOverlap, Filtration, FiltrationFrame, Frame, LeftBySide, ParticleFrame, ParticleInfo,
    Retention,
};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};

/// Relative tolerance of a pause time: a time a step lands on (a frame's k × interval)
/// and a multiple of the checkpoint interval computed another way may differ in the last
/// bits (3 × 0.1 is not 30 × 0.01).
pub const PAUSE_TOLERANCE: f64 = 1e-12;

/// The largest disk–disk overlap a run may show without a warning, as a fraction of the
/// smaller radius: a disk 5 % wider than a gap passes it at an overlap of 0.048 of its
/// radius with each neighbour, so beyond this bound the sieving is no longer geometric.
pub const OVERLAP_BOUND: f64 = 0.05;

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Unstable or non-finite: a diagnosis naming the quantity, where and when.
    Failed(String),
    /// SIGINT (Ctrl-C), SIGTERM (a SLURM time limit) or SIGHUP.
    Interrupted,
}

/// Where [`Simulation::run_until`] stopped, when nothing went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reached {
    /// The end time: every frame is out.
    End,
    /// The pause time, before the end.
    Pause,
}

/// The whole state of a run; a checkpoint is this, serialized (src/checkpoint.rs).
#[derive(Serialize, Deserialize)]
pub struct Simulation {
    pub scene: Scene,
    /// `None` when the case has no particles: no rigid-body world at all.
    pub bodies: Option<Bodies>,
    /// `None` when the case has no `[fluid]`: no grid at all.
    pub fluid: Option<Fluid>,
    /// Present when there are both a fluid and particles.
    coupling: Option<Coupling>,
    pub t: f64,
    pub steps: u64,
    last_dt: f64,
    /// Index of the next output frame.
    next_frame: u64,
    /// Particles found outside the box after a step, with the side they left by.
    leaving: Vec<(usize, Side)>,
    /// The scene's feeds (`None` without any).
    feeder: Option<Feeder>,
    /// The filter's judge (`None` without a filter).
    filter: Option<Tracker>,
    /// The deepest disk–disk overlap after any step so far, and the time of the deepest
    /// fraction of a radius.
    deepest_overlap: Overlap,
    deepest_overlap_at: f64,
}

impl Simulation {
    pub fn new(scene: Scene) -> Self {
        let bodies = (!scene.particles.is_empty()).then(|| Bodies::from_scene(&scene));
        let mut fluid = scene
            .fluid
            .as_ref()
            .map(|f| Fluid::new(f, scene.size, scene.gravity));
        let mut coupling = None;
        if let (Some(f), Some(b)) = (fluid.as_mut(), bodies.as_ref()) {
            let mut c = Coupling::new(b, scene.rim_momentum);
            c.rasterize(b, f);
            f.solids_placed();
            f.reset_initial_volume();
            coupling = Some(c);
        }
        Simulation {
            bodies,
            fluid,
            coupling,
            t: 0.0,
            steps: 0,
            last_dt: 0.0,
            next_frame: 0,
            leaving: Vec::new(),
            feeder: (!scene.feeds.is_empty()).then(|| Feeder::new(&scene.feeds)),
            filter: scene
                .filter
                .clone()
                .map(|f| Tracker::new(f, scene.particles.len())),
            deepest_overlap: Overlap::default(),
            deepest_overlap_at: 0.0,
            scene,
        }
    }

    /// Adds a disk between steps and returns its id (never reused). The caller places it
    /// inside the box, apart from the other disks. Its solid fraction is in the grid at once.
    pub fn insert_particle(&mut self, p: &Particle) -> usize {
        let (scene, t) = (&self.scene, self.t);
        let bodies = self.bodies.get_or_insert_with(|| Bodies::new(&[], scene));
        let id = bodies.insert(p, t);
        if let Some(filter) = &mut self.filter {
            filter.admitted(id);
        }
        if let Some(fluid) = &mut self.fluid {
            let rim_momentum = scene.rim_momentum;
            let coupling = self
                .coupling
                .get_or_insert_with(|| Coupling::new(bodies, rim_momentum));
            if coupling.len() < bodies.len() {
                coupling.inserted(bodies, fluid);
            }
            coupling.rasterize(bodies, fluid);
            fluid.solids_moved(); // the new disk displaces the liquid where it appears
        }
        id
    }

    /// Removes particle `id` between steps; its solid fraction leaves the grid at once.
    /// Returns false when no such particle is in the run.
    pub fn remove_particle(&mut self, id: usize) -> bool {
        self.remove(id, None)
    }

    /// Particles that left through each side so far (`None` when every side is a wall
    /// for them).
    pub fn particles_left(&self) -> Option<LeftBySide> {
        if self.scene.particle_walls().iter().all(|&w| w) {
            return None;
        }
        let mut n = LeftBySide::default();
        for r in self.bodies.iter().flat_map(|b| b.particles.records()) {
            n.add(r.left_through);
        }
        Some(n)
    }

    fn remove(&mut self, id: usize, through: Option<Side>) -> bool {
        let Some(bodies) = &mut self.bodies else {
            return false;
        };
        let Some(slot) = bodies.particles.slot_of(id) else {
            return false;
        };
        if let (Some(fluid), Some(coupling)) = (&mut self.fluid, &mut self.coupling) {
            coupling.removing(slot, fluid);
            bodies.remove(slot, self.t, through);
            coupling.rasterize(bodies, fluid);
            fluid.solids_moved();
        } else {
            bodies.remove(slot, self.t, through);
        }
        true
    }

    /// What a frame sink sees.
    pub fn view(&self) -> View<'_> {
        View {
            scene: &self.scene,
            particles: self.bodies.as_ref().map(|b| &b.particles),
            fluid: self.fluid.as_ref(),
            steps: self.steps,
        }
    }

    /// Time of output frame `k`: multiples of the interval, and the end time last.
    fn frame_time(&self, k: u64) -> f64 {
        (k as f64 * self.scene.output_interval).min(self.scene.end_time)
    }

    fn frame_count(&self) -> u64 {
        let n = (self.scene.end_time / self.scene.output_interval * (1.0 + 1e-12)).floor() as u64;
        if (n as f64 * self.scene.output_interval - self.scene.end_time).abs()
            <= 1e-12 * self.scene.end_time
        {
            n + 1
        } else {
            n + 2
        }
    }

    /// The time step: every limit that applies, then shortened to land on the next frame
    /// in even steps (n = ⌈remaining / dt⌉, with slack for the round-off in t, so that
    /// frames 5 ms apart at dt = 1 ms take exactly 5 steps, not 5 and a sliver).
    fn next_dt(&self) -> f64 {
        let mut dt = self.scene.max_dt;
        if let Some(f) = &self.fluid {
            dt = dt.min(f.stable_dt());
            if let Some(b) = &self.bodies {
                // the particles move the fluid they cover: same CFL limit on their speed
                let h = f.grid().h;
                for i in 0..b.len() {
                    let s = b.state(i);
                    let r = b.particles.props(i).radius;
                    let speed = s.vx.abs() + s.vy.abs() + s.omega.abs() * r;
                    if speed > 0.0 {
                        dt = dt.min(f.cfl * h / speed);
                    }
                }
            }
        }
        let remaining = self.frame_time(self.next_frame) - self.t;
        if remaining <= 0.0 {
            return dt; // stepped without `run` (no frame pending): never a zero or negative step
        }
        let n = (remaining / dt * (1.0 - 1e-9)).ceil().max(1.0);
        remaining / n
    }

    /// One coupled step (docs/method.md, "How the solid and the fluid are coupled").
    pub fn step(&mut self) -> Result<(), Stop> {
        let dt = self.next_dt();
        match (&mut self.fluid, &mut self.bodies, &mut self.coupling) {
            (Some(fluid), Some(bodies), Some(coupling)) => {
                // α and the mixture ρ at the current positions are the last step's (or
                // Simulation::new's): the bodies have not moved since.
                fluid.predict(dt); // Eq. 3 (φ by the solenoidal uⁿ), then Eq. 2 without pressure → u*
                coupling.impose_rigid_velocity(bodies, fluid, dt); // the solids' free motion on u*
                fluid.project(dt); // Eq. 1: ∇·((1/ρ)∇p) = ∇·u*/Δt, solids as heavy fluid
                coupling.fluid_forces(fluid, bodies, dt); // Eq. 4 (with `rim_momentum`: + what the blend took from the rim)
                bodies.advance(dt); // Eqs. 5–9 (rapier: contacts; Eq. 7 springs)
                coupling.rasterize(bodies, fluid); // α, mixture ρ at the new positions
                fluid.solids_moved(); // the liquid the solids now cover moves aside
            }
            (fluid, bodies, _) => {
                if let Some(fluid) = fluid {
                    fluid.step(dt); // Eqs. 1–3
                }
                if let Some(bodies) = bodies {
                    bodies.advance(dt); // Eqs. 5–9
                }
            }
        }
        self.t += dt;
        if (self.frame_time(self.next_frame) - self.t).abs() <= 1e-9 * dt {
            self.t = self.frame_time(self.next_frame);
        }
        self.steps += 1;
        self.last_dt = dt;
        if let (Some(filter), Some(bodies)) = (&mut self.filter, &self.bodies) {
            filter.observe(&bodies.particles); // before the particles that left are removed
        }
        if let Some(bodies) = &self.bodies {
            let now = bodies.deepest_overlap();
            if now.fraction > self.deepest_overlap.fraction {
                self.deepest_overlap_at = self.t;
            }
            self.deepest_overlap = self.deepest_overlap.max(now);
        }
        self.check()?;
        self.feed();
        Ok(())
    }

    /// Inserts every fed particle due by now (`feed`): each is placed clear of the disks
    /// already in, those of this call included.
    fn feed(&mut self) {
        loop {
            let Some(feeder) = &mut self.feeder else {
                return;
            };
            let particles = self.bodies.as_ref().map(|b| &b.particles);
            let Some(p) = feeder.next_due(self.t, particles, self.fluid.as_ref()) else {
                return;
            };
            self.insert_particle(&p);
        }
    }

    /// Stops a run that went unstable, naming what, where and when.
    fn check(&mut self) -> Result<(), Stop> {
        if let Some(why) = self.fluid.as_ref().and_then(|f| f.diagnose(SPEED_LIMIT)) {
            return Err(Stop::Failed(format!(
                "{why} at t = {:.6} s (step {})",
                self.t, self.steps
            )));
        }
        let Some(bodies) = &mut self.bodies else {
            return Ok(());
        };
        let [w, h] = self.scene.size;
        let particle_walls = self.scene.particle_walls();
        for slot in 0..bodies.len() {
            let s = bodies.state(slot);
            let p = bodies.particles.props(slot);
            let (i, r) = (p.id, p.radius);
            let values = [s.x, s.y, s.vx, s.vy, s.angle, s.omega];
            if values.iter().any(|v| !v.is_finite()) {
                return Err(Stop::Failed(format!(
                    "particle {i}: non-finite state (x, y, vx, vy, angle, omega) = {values:?} at t = {:.6} s",
                    self.t
                )));
            }
            let speed = s.vx.hypot(s.vy); // no overflow to inf for huge components
            if speed > SPEED_LIMIT {
                return Err(Stop::Failed(format!(
                    "particle {i}: speed {speed:e} m/s exceeds {SPEED_LIMIT} m/s at t = {:.6} s, centre ({:.6}, {:.6}) m",
                    self.t, s.x, s.y
                )));
            }
            // A moving disk reaching an open side leaves the run there (as an outlet deletes
            // what touches it: the side's zero-gradient velocity must not meet a rigid one),
            // a tethered one only wholly beyond it; one wholly beyond a wall means the
            // contact model failed.
            let reach = if p.kind == Kind::Moving { r } else { -r };
            let reaching = [
                s.y <= reach,
                s.y >= h - reach,
                s.x <= reach,
                s.x >= w - reach,
            ];
            let beyond = [s.y < -r, s.y > h + r, s.x < -r, s.x > w + r];
            let out = |k: usize| {
                if particle_walls[k] {
                    beyond[k]
                } else {
                    reaching[k]
                }
            };
            if let Some(k) = (0..4).find(|&k| out(k)) {
                if particle_walls[k] {
                    return Err(Stop::Failed(format!(
                        "particle {i} left the box: centre ({:.6}, {:.6}) m at t = {:.6} s",
                        s.x, s.y, self.t
                    )));
                }
                self.leaving.push((i, Side::ALL[k]));
            }
            bodies.particles.track_displacement(slot);
        }
        for k in 0..self.leaving.len() {
            let (id, side) = self.leaving[k];
            self.remove(id, Some(side));
        }
        self.leaving.clear();
        Ok(())
    }

    pub fn frame(&self) -> Frame {
        let mut particles = Vec::new();
        let mut kinetic_energy = 0.0;
        if let Some(b) = &self.bodies {
            let store = &b.particles;
            particles.reserve(store.len());
            for i in 0..store.len() {
                let s = store.state(i);
                let f = self.fluid.as_ref().map(|_| store.fluid_force(i));
                particles.push(ParticleFrame {
                    id: store.props(i).id,
                    x: s.x,
                    y: s.y,
                    vx: s.vx,
                    vy: s.vy,
                    angle: s.angle,
                    omega: s.omega,
                    fx: f.map(|f| f[0]),
                    fy: f.map(|f| f[1]),
                });
            }
            kinetic_energy += store.kinetic_energy();
        }
        let fluid = self.fluid.as_ref();
        if let Some(f) = fluid {
            kinetic_energy += f.kinetic_energy();
        }
        Frame {
            t: self.t,
            dt: self.last_dt,
            kinetic_energy,
            liquid_volume: fluid.map(Fluid::liquid_volume),
            front_x: fluid.map(Fluid::front_x),
            max_speed: fluid.map(Fluid::max_speed),
            particles,
            max_liquid_speed: fluid.map(Fluid::max_liquid_speed),
            liquid_in: fluid
                .filter(|f| f.boundary().is_some())
                .map(|f| f.liquid_in),
            liquid_out: fluid
                .filter(|f| f.boundary().is_some())
                .map(|f| f.liquid_out),
            filtration: self.filtration_now(),
        }
    }

    fn filtration_now(&self) -> Option<FiltrationFrame> {
        let skipped = self.feeder.as_ref().map_or(0, Feeder::skipped);
        let particles = self.bodies.as_ref().map(|b| &b.particles);
        Some(
            self.filter
                .as_ref()?
                .frame(particles, self.fluid.as_ref(), skipped),
        )
    }

    /// The filter's geometry and its state now (`None` without a filter).
    pub fn filtration(&self) -> Option<Filtration> {
        let tracker = self.filter.as_ref()?;
        let f = tracker.filter();
        Some(Filtration {
            x: f.x,
            inlet_x: f.inlet_x,
            outlet_x: f.outlet_x,
            band: f.band,
            at_end: self.filtration_now()?,
        })
    }

    /// The deepest disk–disk overlap over the run so far (`None` without particles), with
    /// the time of its deepest fraction and the bound it is judged against.
    pub fn contact_overlap(&self) -> Option<ContactOverlap> {
        self.bodies.as_ref()?;
        let o = self.deepest_overlap;
        Some(ContactOverlap {
            depth: o.depth,
            fraction: o.fraction,
            at: self.deepest_overlap_at,
            bound: OVERLAP_BOUND,
            exceeded: o.fraction > OVERLAP_BOUND,
        })
    }

    /// Sieving outcome: the porous body's upstream face is the smallest
    /// x_anchor − radius over the trapping particles in the run.
    pub fn retention(&self) -> Option<Retention> {
        let (fluid, bodies) = (self.fluid.as_ref()?, self.bodies.as_ref()?);
        let store = &bodies.particles;
        let filter_x = store
            .all_props()
            .iter()
            .filter_map(|p| p.anchor().map(|a| a[0] - p.radius))
            .fold(f64::INFINITY, f64::min);
        if !filter_x.is_finite() {
            return None;
        }
        let mut moving_total = 0;
        let mut moving_downstream = 0;
        for (p, x) in store.all_props().iter().zip(store.positions()) {
            if p.kind == Kind::Moving {
                moving_total += 1;
                if x[0] > filter_x {
                    moving_downstream += 1;
                }
            }
        }
        let g = fluid.grid();
        let (phi, alpha) = (fluid.liquid_fraction(), fluid.solid_fraction());
        let mut liquid_downstream = 0.0;
        for j in 0..g.ny {
            for i in 0..g.nx {
                if (i as f64 + 0.5) * g.h > filter_x {
                    let c = g.c(i, j);
                    liquid_downstream += phi[c] * (1.0 - alpha[c]) * g.cell_area();
                }
            }
        }
        Some(Retention {
            filter_x,
            moving_downstream,
            moving_total,
            liquid_downstream,
        })
    }

    /// Every particle that was ever in the run, by id.
    pub fn particle_info(&self) -> Vec<ParticleInfo> {
        let Some(b) = &self.bodies else {
            return Vec::new();
        };
        b.particles
            .records()
            .iter()
            .map(|r| {
                let p = &r.props;
                ParticleInfo {
                    id: p.id,
                    kind: p.kind.name(),
                    diameter: p.diameter,
                    density: p.density,
                    mass: p.mass,
                    anchor: p.anchor(),
                    max_displacement: (p.kind == Kind::Trapping).then_some(r.max_displacement),
                    appeared: r.appeared,
                    left: r.left,
                    left_through: r.left_through.map(Side::name),
                }
            })
            .collect()
    }

    /// Runs to the end time, handing every output frame to `sink`. `interrupt` is polled
    /// once per step (set by the SIGINT, SIGTERM and SIGHUP handler).
    pub fn run(&mut self, sink: &mut dyn FrameSink, interrupt: &AtomicBool) -> Result<(), Stop> {
        self.run_until(sink, interrupt, f64::INFINITY).map(|_| ())
    }

    /// [`Simulation::run`], pausing after the first step that reaches `pause_at` [s] (a
    /// checkpoint's time, to within [`PAUSE_TOLERANCE`] relative): the state is then
    /// between two steps, as after an interrupt, and calling again continues exactly as if
    /// it had not paused.
    pub fn run_until(
        &mut self,
        sink: &mut dyn FrameSink,
        interrupt: &AtomicBool,
        pause_at: f64,
    ) -> Result<Reached, Stop> {
        let frames = self.frame_count();
        if self.next_frame == 0 {
            self.feed(); // particles due at t = 0 are in the first frame
                         // The initial state passed validation: record it, then judge it, so even a run
                         // stopped at t = 0 (an absurd initial speed) leaves the frame it started from.
            let f = self.frame();
            sink.frame(&self.view(), &f);
            self.next_frame = 1;
            self.check()?;
        }
        while self.next_frame < frames {
            if interrupt.load(Ordering::Relaxed) {
                return Err(Stop::Interrupted);
            }
            self.step()?;
            if self.t >= self.frame_time(self.next_frame) {
                let f = self.frame();
                sink.frame(&self.view(), &f);
                self.next_frame += 1;
            }
            if self.t >= pause_at * (1.0 - PAUSE_TOLERANCE) && self.next_frame < frames {
                return Ok(Reached::Pause);
            }
        }
        Ok(Reached::End)
    }
}
