//! The rigid bodies: disks in a rapier2d world with the box walls as fixed colliders.
//! rapier resolves every contact; Eqs. 5–9 give the rest.
//!
//! How one step works (default, `solver.spring = "exact"`): the non-contact forces of
//! Eqs. 5 and 8 — gravity, the fluid force f_i (held constant over the step) and, for
//! trapping particles, the Eq. 7 spring–dashpot — are integrated by us over the step
//! (exactly for a constant force, RK4 with the spring). The result is handed to rapier as
//! its end-of-step velocity v_e and a start position x_e − v_e Δt, so rapier's drift
//! x + Δt v lands on the free motion x_e exactly; its contact solver then sees v_e, as in
//! semi-implicit Euler, and adds the contact impulses s_i. With `"rapier-joint"` the
//! spring is rapier's `SpringJoint` and gravity/forces are rapier's own (first order).

pub mod spring;

use crate::case::{Kind, Scene, Spring, SpringIntegrator};
use rapier2d_f64::prelude::*;

/// State of one disk, SI.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyState {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub angle: f64,
    pub omega: f64,
}

#[derive(Debug, Clone)]
struct Disk {
    handle: RigidBodyHandle,
    kind: Kind,
    mass: f64,
    inertia: f64,
    anchor: Option<[f64; 2]>,
    spring: Option<Spring>,
}

pub struct Bodies {
    world: PhysicsWorld,
    disks: Vec<Disk>,
    integrator: SpringIntegrator,
    gravity: [f64; 2],
    /// Fluid force and torque per disk (Eq. 4), held constant over the next step.
    fluid_force: Vec<[f64; 3]>,
}

/// Walls are thick fixed boxes outside the domain, so nothing tunnels through them.
fn wall_colliders(size: [f64; 2], restitution: f64, friction: f64) -> Vec<Collider> {
    let t = 0.5 * size[0].max(size[1]);
    let (w, h) = (size[0], size[1]);
    let boxes = [
        (0.5 * w, -t, 0.5 * w + 2.0 * t, t),    // floor
        (0.5 * w, h + t, 0.5 * w + 2.0 * t, t), // lid
        (-t, 0.5 * h, t, 0.5 * h + 2.0 * t),    // left
        (w + t, 0.5 * h, t, 0.5 * h + 2.0 * t), // right
    ];
    boxes
        .iter()
        .map(|&(cx, cy, hx, hy)| {
            ColliderBuilder::cuboid(hx, hy)
                .translation(Vector::new(cx, cy))
                .restitution(restitution)
                .friction(friction)
                .restitution_combine_rule(CoefficientCombineRule::Average)
                .friction_combine_rule(CoefficientCombineRule::Average)
                .build()
        })
        .collect()
}

impl Bodies {
    pub fn new(scene: &Scene) -> Self {
        let mut world = PhysicsWorld::new();
        let integrator = scene.solver.spring;
        world.gravity = match integrator {
            SpringIntegrator::Exact => Vector::ZERO,
            SpringIntegrator::RapierJoint => Vector::new(scene.gravity[0], scene.gravity[1]),
        };
        let min_d = scene
            .particles
            .iter()
            .map(|p| p.diameter)
            .fold(f64::INFINITY, f64::min);
        let length_unit = if min_d.is_finite() { min_d } else { 1.0 };
        let ip = &mut world.integration_parameters;
        // rapier's tolerances scale with length_unit: slop 0.005, prediction 0.02 of a disk.
        ip.length_unit = length_unit;
        // Its per-substep speed cap is normalized × length_unit: lift it to 1000 m/s.
        ip.normalized_max_linear_velocity = 1000.0 / length_unit;
        ip.num_solver_iterations = scene.solver.rapier_substeps;

        let (e, mu) = (scene.contact.restitution, scene.contact.friction);
        for c in wall_colliders(scene.size, e, mu) {
            world.colliders.insert(c);
        }

        let mut disks = Vec::with_capacity(scene.particles.len());
        for p in &scene.particles {
            let body = RigidBodyBuilder::dynamic()
                .translation(Vector::new(p.center[0], p.center[1]))
                .linvel(Vector::new(p.velocity[0], p.velocity[1]))
                .can_sleep(false) // a sleeping body ignores forces; the surge must move it
                .ccd_enabled(true)
                .build();
            let handle = world.bodies.insert(body);
            let collider = ColliderBuilder::ball(p.radius())
                .density(p.density) // 2D: mass per unit depth = σ π r²
                .restitution(e)
                .friction(mu)
                .restitution_combine_rule(CoefficientCombineRule::Average)
                .friction_combine_rule(CoefficientCombineRule::Average)
                .build();
            world
                .colliders
                .insert_with_parent(collider, handle, &mut world.bodies);
            if let (SpringIntegrator::RapierJoint, Some(a), Some(s)) =
                (integrator, p.anchor, p.spring)
            {
                let anchor = world.bodies.insert(
                    RigidBodyBuilder::fixed()
                        .translation(Vector::new(a[0], a[1]))
                        .build(),
                );
                let joint = SpringJoint::new(s.rest_length, s.stiffness, s.damping);
                world.impulse_joints.insert(anchor, handle, joint, true);
            }
            disks.push(Disk {
                handle,
                kind: p.kind,
                mass: p.mass(),
                inertia: p.inertia(),
                anchor: p.anchor,
                spring: p.spring,
            });
        }
        let n = disks.len();
        Bodies {
            world,
            disks,
            integrator,
            gravity: scene.gravity,
            fluid_force: vec![[0.0; 3]; n],
        }
    }

    pub fn len(&self) -> usize {
        self.disks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.disks.is_empty()
    }

    pub fn kind(&self, i: usize) -> Kind {
        self.disks[i].kind
    }

    pub fn mass(&self, i: usize) -> f64 {
        self.disks[i].mass
    }

    pub fn anchor(&self, i: usize) -> Option<[f64; 2]> {
        self.disks[i].anchor
    }

    pub fn state(&self, i: usize) -> BodyState {
        let b = &self.world.bodies[self.disks[i].handle];
        let (p, v) = (b.translation(), b.linvel());
        BodyState {
            x: p.x,
            y: p.y,
            vx: v.x,
            vy: v.y,
            angle: b.rotation().angle(),
            omega: b.angvel(),
        }
    }

    /// Fluid force (Eq. 4) and torque on disk `i`, held over the next step.
    pub fn set_fluid_force(&mut self, i: usize, fx: f64, fy: f64, torque: f64) {
        self.fluid_force[i] = [fx, fy, torque];
    }

    /// Adds a velocity change (an impulse / mass) to disk `i`.
    pub fn add_velocity(&mut self, i: usize, dvx: f64, dvy: f64, domega: f64) {
        let b = &mut self.world.bodies[self.disks[i].handle];
        let (v, w) = (b.linvel(), b.angvel());
        b.set_linvel(Vector::new(v.x + dvx, v.y + dvy), false);
        b.set_angvel(w + domega, false);
    }

    pub fn inertia(&self, i: usize) -> f64 {
        self.disks[i].inertia
    }

    pub fn fluid_force(&self, i: usize) -> [f64; 3] {
        self.fluid_force[i]
    }

    /// Translational + rotational kinetic energy of the disks [J per unit depth].
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                let s = self.state(i);
                let d = &self.disks[i];
                0.5 * d.mass * (s.vx * s.vx + s.vy * s.vy) + 0.5 * d.inertia * s.omega * s.omega
            })
            .sum()
    }

    /// Advances every disk by `dt` (Eqs. 5–9).
    pub fn advance(&mut self, dt: f64) {
        self.world.integration_parameters.dt = dt;
        match self.integrator {
            SpringIntegrator::Exact => self.hand_free_motion_to_rapier(dt),
            SpringIntegrator::RapierJoint => {
                for (d, f) in self.disks.iter().zip(&self.fluid_force) {
                    let b = &mut self.world.bodies[d.handle];
                    b.reset_forces(false);
                    b.reset_torques(false);
                    b.add_force(Vector::new(f[0], f[1]), false);
                    b.add_torque(f[2], false);
                }
            }
        }
        self.world.step();
    }

    /// See the module comment: free motion over the step, then rapier adds the contacts.
    fn hand_free_motion_to_rapier(&mut self, dt: f64) {
        let g = self.gravity;
        for (d, f) in self.disks.iter().zip(&self.fluid_force) {
            let b = &mut self.world.bodies[d.handle];
            let (p, v) = (b.translation(), b.linvel());
            let a_ext = [g[0] + f[0] / d.mass, g[1] + f[1] / d.mass];
            let (x_end, v_end) = match (d.anchor, &d.spring) {
                (Some(a), Some(s)) => {
                    let n = spring::rk4_substeps(s, d.mass, dt);
                    let (xr, ve) = spring::advance_trapping(
                        [p.x - a[0], p.y - a[1]],
                        [v.x, v.y],
                        s,
                        d.mass,
                        a_ext,
                        dt,
                        n,
                    );
                    ([xr[0] + a[0], xr[1] + a[1]], ve)
                }
                _ => (
                    [
                        p.x + v.x * dt + 0.5 * a_ext[0] * dt * dt,
                        p.y + v.y * dt + 0.5 * a_ext[1] * dt * dt,
                    ],
                    [v.x + a_ext[0] * dt, v.y + a_ext[1] * dt],
                ),
            };
            let alpha = f[2] / d.inertia;
            let (theta, w) = (b.rotation().angle(), b.angvel());
            let w_end = w + alpha * dt;
            let theta_end = theta + w * dt + 0.5 * alpha * dt * dt;
            let start = Vector::new(x_end[0] - v_end[0] * dt, x_end[1] - v_end[1] * dt);
            b.set_position(Pose::new(start, theta_end - w_end * dt), false);
            b.set_linvel(Vector::new(v_end[0], v_end[1]), false);
            b.set_angvel(w_end, false);
        }
    }
}
