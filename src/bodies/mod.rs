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
//!
//! With `contact.model = "dem"` the same surface is served by the in-house Cundall–Strack
//! DEM (`crate::dem`) instead of rapier: same free motion (gravity, fluid force, RK4 on
//! Eq. 7), contacts by a linear spring–dashpot with a Coulomb slider, sub-stepped.
//! `solver.spring` and `solver.rapier_substeps` apply to the rapier model only.

pub mod spring;

use crate::case::{ContactModel, Kind, Scene, Spring, SpringIntegrator};
use crate::dem::{Contact, Dem, Partner};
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
    /// rapier body (`RigidBodyHandle::invalid()` with the DEM).
    handle: RigidBodyHandle,
    kind: Kind,
    mass: f64,
    inertia: f64,
    anchor: Option<[f64; 2]>,
    spring: Option<Spring>,
}

impl Disk {
    /// End position and velocity after `dt` of free motion (no contact) from (`x`, `v`)
    /// under a constant acceleration `a_ext`, and the spring–dashpot of a trapping
    /// particle (Eq. 7, RK4; exact for a moving one).
    fn free_motion(
        &self,
        x: [f64; 2],
        v: [f64; 2],
        a_ext: [f64; 2],
        dt: f64,
    ) -> ([f64; 2], [f64; 2]) {
        match (self.anchor, &self.spring) {
            (Some(a), Some(s)) => {
                let n = spring::rk4_substeps(s, self.mass, dt);
                let (xr, ve) = spring::advance_trapping(
                    [x[0] - a[0], x[1] - a[1]],
                    v,
                    s,
                    self.mass,
                    a_ext,
                    dt,
                    n,
                );
                ([xr[0] + a[0], xr[1] + a[1]], ve)
            }
            _ => (
                [
                    x[0] + v[0] * dt + 0.5 * a_ext[0] * dt * dt,
                    x[1] + v[1] * dt + 0.5 * a_ext[1] * dt * dt,
                ],
                [v[0] + a_ext[0] * dt, v[1] + a_ext[1] * dt],
            ),
        }
    }
}

/// Who resolves the contacts.
enum Engine {
    Rapier(Box<PhysicsWorld>),
    Dem(Box<Dem>),
}

pub struct Bodies {
    engine: Engine,
    disks: Vec<Disk>,
    integrator: SpringIntegrator,
    gravity: [f64; 2],
    /// Fluid force and torque per disk (Eq. 4), held constant over the next step.
    fluid_force: Vec<[f64; 3]>,
    /// The last step [s] (rapier's contact impulses → forces).
    last_dt: f64,
    radius: Vec<f64>,
    size: [f64; 2],
}

/// rapier collider user data of the walls: `WALL_TAG + k`, k as in [`Partner::Wall`].
const WALL_TAG: u128 = 1 << 64;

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
        .enumerate()
        .map(|(k, &(cx, cy, hx, hy))| {
            ColliderBuilder::cuboid(hx, hy)
                .translation(Vector::new(cx, cy))
                .user_data(WALL_TAG + k as u128)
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
        match scene.contact.model {
            ContactModel::Rapier => Self::new_rapier(scene),
            ContactModel::Dem => Self::new_dem(scene),
        }
    }

    fn new_dem(scene: &Scene) -> Self {
        let disks: Vec<Disk> = scene
            .particles
            .iter()
            .map(|p| Disk {
                handle: RigidBodyHandle::invalid(),
                kind: p.kind,
                mass: p.mass(),
                inertia: p.inertia(),
                anchor: p.anchor,
                spring: p.spring,
            })
            .collect();
        let n = disks.len();
        Bodies {
            engine: Engine::Dem(Box::new(Dem::new(scene))),
            disks,
            integrator: SpringIntegrator::Exact,
            gravity: scene.gravity,
            fluid_force: vec![[0.0; 3]; n],
            last_dt: 0.0,
            radius: scene.particles.iter().map(|p| p.radius()).collect(),
            size: scene.size,
        }
    }

    fn new_rapier(scene: &Scene) -> Self {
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
        // Its per-substep speed cap is normalized × length_unit: lift it above the speed at
        // which sim.rs stops a run as unstable, so a runaway body is diagnosed, not clipped.
        ip.normalized_max_linear_velocity = 2.0 * crate::sim::SPEED_LIMIT / length_unit;
        ip.num_solver_iterations = scene.solver.rapier_substeps;
        // Its contacts are soft constraints, a spring k = m_eff (2π f)² (docs/validation.md,
        // "Contact models"): the static overlap under a load F is F/(m_eff (2π f)²).
        if let Some(f) = scene.solver.rapier_contact_frequency {
            ip.contact_softness.natural_frequency = f;
        }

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
                .user_data(disks.len() as u128)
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
            engine: Engine::Rapier(Box::new(world)),
            disks,
            integrator,
            gravity: scene.gravity,
            fluid_force: vec![[0.0; 3]; n],
            last_dt: 0.0,
            radius: scene.particles.iter().map(|p| p.radius()).collect(),
            size: scene.size,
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

    /// Which contact model this is.
    pub fn model(&self) -> ContactModel {
        match self.engine {
            Engine::Rapier(_) => ContactModel::Rapier,
            Engine::Dem(_) => ContactModel::Dem,
        }
    }

    /// The DEM, when it is the contact model (tests, diagnostics).
    pub fn dem(&self) -> Option<&Dem> {
        match &self.engine {
            Engine::Dem(d) => Some(d),
            Engine::Rapier(_) => None,
        }
    }

    /// Overwrites a disk's state (tests: impacts with a given velocity and spin).
    pub fn set_state(&mut self, i: usize, s: BodyState) {
        match &mut self.engine {
            Engine::Dem(d) => d.set_state(i, s),
            Engine::Rapier(w) => {
                let b = &mut w.bodies[self.disks[i].handle];
                b.set_position(Pose::new(Vector::new(s.x, s.y), s.angle), true);
                b.set_linvel(Vector::new(s.vx, s.vy), true);
                b.set_angvel(s.omega, true);
            }
        }
    }

    pub fn state(&self, i: usize) -> BodyState {
        let world = match &self.engine {
            Engine::Dem(d) => return d.state(i),
            Engine::Rapier(w) => w,
        };
        let b = &world.bodies[self.disks[i].handle];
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

    pub fn inertia(&self, i: usize) -> f64 {
        self.disks[i].inertia
    }

    pub fn fluid_force(&self, i: usize) -> [f64; 3] {
        self.fluid_force[i]
    }

    /// The active contacts after the last step, in the DEM's terms for either model.
    /// rapier: overlap = −distance of the contact point, forces = impulses of the last
    /// step / its dt (normal: the solver's impulse including restitution).
    pub fn contacts(&self) -> Vec<Contact> {
        let world = match &self.engine {
            Engine::Dem(d) => return d.contacts().to_vec(),
            Engine::Rapier(w) => w,
        };
        let dt = self.last_dt.max(1e-300);
        let partner = |c: ColliderHandle| -> Option<Partner> {
            let u = world.colliders.get(c)?.user_data;
            Some(if u >= WALL_TAG {
                Partner::Wall((u - WALL_TAG) as usize)
            } else {
                Partner::Disk(u as usize)
            })
        };
        let mut out = Vec::new();
        for pair in world.contact_pairs() {
            let (Some(a), Some(b)) = (partner(pair.collider1), partner(pair.collider2)) else {
                continue;
            };
            let Some(rigid) = pair.rigid() else {
                continue;
            };
            // Make the disk (or the lower index) "i"; n then points from i to the other.
            let (i, other, flip) = match (a, b) {
                (Partner::Disk(i), o) => (i, o, false),
                (o, Partner::Disk(i)) => (i, o, true),
                _ => continue,
            };
            for m in rigid.solver_manifolds() {
                let n = m.data.normal;
                let nrm = if flip { [-n.x, -n.y] } else { [n.x, n.y] };
                for pt in &m.points {
                    // Only points that pushed in the last step (speculative and recycled
                    // points stay in the manifold with a stale distance).
                    if pt.data.impulse == 0.0 {
                        continue;
                    }
                    out.push(Contact {
                        i,
                        other,
                        normal: nrm,
                        overlap: self.overlap(i, other),
                        normal_force: pt.data.impulse.abs() / dt,
                        // Sign found by statics (tests/dem.rs, piles): the force on i along
                        // t = (−n_y, n_x) is −λ_t/dt whichever collider i is.
                        tangential_force: -pt.data.tangent_impulse[0] / dt,
                    });
                }
            }
        }
        out
    }

    /// Geometric overlap of disk `i` with its partner [m] (< 0: a gap).
    fn overlap(&self, i: usize, other: Partner) -> f64 {
        let (s, r) = (self.state(i), self.radius[i]);
        match other {
            Partner::Disk(j) => {
                let o = self.state(j);
                r + self.radius[j] - ((o.x - s.x).powi(2) + (o.y - s.y).powi(2)).sqrt()
            }
            Partner::Wall(k) => {
                let gap = [s.y, self.size[1] - s.y, s.x, self.size[0] - s.x][k];
                r - gap
            }
        }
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

    /// The velocity (v_x, v_y, ω) disk `i` would have at the end of a step `dt` under
    /// gravity and its spring–dashpot alone (no fluid force, no contact): what the
    /// coupling imposes on the fluid it covers before the projection, so that the
    /// projection's pressure acts on the solid as on a heavy fluid with the body's own
    /// free motion (a submerged trapping particle resting at its sag is then an exact
    /// hydrostatic balance).
    pub fn free_velocity(&self, i: usize, dt: f64) -> [f64; 3] {
        let s = self.state(i);
        let (_, v) = self.disks[i].free_motion([s.x, s.y], [s.vx, s.vy], self.gravity, dt);
        [v[0], v[1], s.omega]
    }

    /// Advances every disk by `dt` (Eqs. 5–9).
    pub fn advance(&mut self, dt: f64) {
        self.last_dt = dt;
        if let Engine::Dem(d) = &mut self.engine {
            d.advance(dt, self.gravity, &self.fluid_force);
            return;
        }
        self.world_mut().integration_parameters.dt = dt;
        match self.integrator {
            SpringIntegrator::Exact => self.hand_free_motion_to_rapier(dt),
            SpringIntegrator::RapierJoint => {
                let Engine::Rapier(world) = &mut self.engine else {
                    unreachable!()
                };
                for (d, f) in self.disks.iter().zip(&self.fluid_force) {
                    let b = &mut world.bodies[d.handle];
                    b.reset_forces(false);
                    b.reset_torques(false);
                    b.add_force(Vector::new(f[0], f[1]), false);
                    b.add_torque(f[2], false);
                }
            }
        }
        self.world_mut().step();
    }

    fn world_mut(&mut self) -> &mut PhysicsWorld {
        match &mut self.engine {
            Engine::Rapier(w) => w,
            Engine::Dem(_) => unreachable!("rapier world requested with contact.model = dem"),
        }
    }

    /// See the module comment: free motion over the step, then rapier adds the contacts.
    fn hand_free_motion_to_rapier(&mut self, dt: f64) {
        let g = self.gravity;
        let Engine::Rapier(world) = &mut self.engine else {
            unreachable!()
        };
        for (d, f) in self.disks.iter().zip(&self.fluid_force) {
            let b = &mut world.bodies[d.handle];
            let (p, v) = (b.translation(), b.linvel());
            let a_ext = [g[0] + f[0] / d.mass, g[1] + f[1] / d.mass];
            let (x_end, v_end) = d.free_motion([p.x, p.y], [v.x, v.y], a_ext, dt);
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
