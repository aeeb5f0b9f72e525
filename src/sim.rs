//! The simulation: owns the parts and advances them in the order of one coupled step.

use crate::bodies::Bodies;
use crate::fluid::Fluid;
use crate::case::{Kind, Scene};
use crate::summary::{Frame, ParticleFrame, ParticleInfo};
use std::sync::atomic::{AtomicBool, Ordering};

/// Receives every output frame as it is made (recorder, progress bar).
pub trait FrameSink {
    fn frame(&mut self, sim: &Simulation, frame: &Frame);
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Unstable or non-finite: a diagnosis naming the quantity, where and when.
    Failed(String),
    /// SIGINT (Ctrl-C).
    Interrupted,
}

/// A fluid speed beyond this is taken as a blow-up [m/s] (the dam-break surge is 3.5 m/s).
pub const FLUID_SPEED_LIMIT: f64 = 1.0e3;

pub struct Simulation {
    pub scene: Scene,
    /// `None` when the case has no particles: no rigid-body world at all.
    pub bodies: Option<Bodies>,
    /// `None` when the case has no `[fluid]`: no grid at all.
    pub fluid: Option<Fluid>,
    pub t: f64,
    pub steps: u64,
    last_dt: f64,
    /// Index of the next output frame.
    next_frame: u64,
    max_displacement: Vec<f64>,
}

impl Simulation {
    pub fn new(scene: Scene) -> Self {
        let bodies = (!scene.particles.is_empty()).then(|| Bodies::new(&scene));
        let fluid = scene.fluid.as_ref().map(|f| Fluid::new(f, scene.size, scene.gravity));
        let n = scene.particles.len();
        Simulation {
            scene,
            bodies,
            fluid,
            t: 0.0,
            steps: 0,
            last_dt: 0.0,
            next_frame: 0,
            max_displacement: vec![0.0; n],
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
        }
        let remaining = self.frame_time(self.next_frame) - self.t;
        if remaining <= 0.0 {
            return dt; // stepped without `run` (no frame pending): never a zero or negative step
        }
        let n = (remaining / dt * (1.0 - 1e-9)).ceil().max(1.0);
        remaining / n
    }

    /// One coupled step (method.md, "How the solid and the fluid are coupled").
    pub fn step(&mut self) -> Result<(), Stop> {
        let dt = self.next_dt();
        if let Some(fluid) = &mut self.fluid {
            fluid.step(dt); // Eqs. 1–3
        }
        if let Some(bodies) = &mut self.bodies {
            bodies.advance(dt); // Eqs. 5–9
        }
        self.t += dt;
        if (self.frame_time(self.next_frame) - self.t).abs() <= 1e-9 * dt {
            self.t = self.frame_time(self.next_frame);
        }
        self.steps += 1;
        self.last_dt = dt;
        self.check()
    }

    /// Stops a run that went unstable, naming what, where and when.
    fn check(&mut self) -> Result<(), Stop> {
        if let Some(why) = self.fluid.as_ref().and_then(|f| f.diagnose(FLUID_SPEED_LIMIT)) {
            return Err(Stop::Failed(format!("{why} at t = {:.6} s (step {})", self.t, self.steps)));
        }
        let Some(bodies) = &self.bodies else {
            return Ok(());
        };
        let [w, h] = self.scene.size;
        for i in 0..bodies.len() {
            let s = bodies.state(i);
            let values = [s.x, s.y, s.vx, s.vy, s.angle, s.omega];
            if values.iter().any(|v| !v.is_finite()) {
                return Err(Stop::Failed(format!(
                    "particle {i}: non-finite state (x, y, vx, vy, angle, omega) = {values:?} at t = {:.6} s",
                    self.t
                )));
            }
            let r = self.scene.particles[i].radius();
            if s.x < -r || s.x > w + r || s.y < -r || s.y > h + r {
                return Err(Stop::Failed(format!(
                    "particle {i} left the box: centre ({:.6}, {:.6}) m at t = {:.6} s",
                    s.x, s.y, self.t
                )));
            }
            if let Some(a) = bodies.anchor(i) {
                let d = ((s.x - a[0]).powi(2) + (s.y - a[1]).powi(2)).sqrt();
                self.max_displacement[i] = self.max_displacement[i].max(d);
            }
        }
        Ok(())
    }

    pub fn frame(&self) -> Frame {
        let mut particles = Vec::new();
        let mut kinetic_energy = 0.0;
        if let Some(b) = &self.bodies {
            particles.reserve(b.len());
            for i in 0..b.len() {
                let s = b.state(i);
                particles.push(ParticleFrame {
                    id: i,
                    x: s.x,
                    y: s.y,
                    vx: s.vx,
                    vy: s.vy,
                    angle: s.angle,
                    omega: s.omega,
                    fx: None,
                    fy: None,
                });
            }
            kinetic_energy += b.kinetic_energy();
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
        }
    }

    pub fn particle_info(&self) -> Vec<ParticleInfo> {
        self.scene
            .particles
            .iter()
            .enumerate()
            .map(|(id, p)| ParticleInfo {
                id,
                kind: p.kind.name(),
                diameter: p.diameter,
                density: p.density,
                mass: p.mass(),
                anchor: p.anchor,
                max_displacement: (p.kind == Kind::Trapping).then(|| self.max_displacement[id]),
            })
            .collect()
    }

    /// Runs to the end time, handing every output frame to `sink`. `interrupt` is polled
    /// once per step (set by the SIGINT handler).
    pub fn run(&mut self, sink: &mut dyn FrameSink, interrupt: &AtomicBool) -> Result<(), Stop> {
        let frames = self.frame_count();
        if self.next_frame == 0 {
            self.check()?;
            let f = self.frame();
            sink.frame(self, &f);
            self.next_frame = 1;
        }
        while self.next_frame < frames {
            if interrupt.load(Ordering::Relaxed) {
                return Err(Stop::Interrupted);
            }
            self.step()?;
            if self.t >= self.frame_time(self.next_frame) {
                let f = self.frame();
                sink.frame(self, &f);
                self.next_frame += 1;
            }
        }
        Ok(())
    }
}
