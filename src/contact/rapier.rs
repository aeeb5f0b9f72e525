//! rapier2d as the contact model: the disks are rapier bodies, the box walls fixed
//! colliders, and rapier resolves every contact.
//!
//! How one step works (`solver.spring = "exact"`, the default): the free motion of each
//! disk over the step (`particles::Props::free_motion`: gravity, the fluid force held
//! constant, Eq. 7 by RK4) is handed to rapier as its end-of-step velocity v_e and a start
//! position x_e − v_e Δt, so rapier's drift x + Δt v lands on the free motion x_e exactly;
//! its contact solver then sees v_e, as in semi-implicit Euler, and adds the contact
//! impulses s_i. With `"rapier-joint"` the spring is rapier's `SpringJoint` and gravity
//! and forces are rapier's own (first order). After the step the store takes the bodies'
//! state back.

use super::{overlap, Contact, Engine, Overlap, Partner};
use crate::particles::{BodyState, Particles};
use crate::scene::{ContactParams, RapierParams, SpringIntegrator, SPEED_LIMIT};
use rapier2d_f64::prelude::*;
use serde::{Deserialize, Serialize};

/// rapier's contact natural frequency when the case gives none [Hz].
pub fn default_contact_frequency() -> f64 {
    IntegrationParameters::default()
        .contact_softness
        .natural_frequency
}

/// The static overlap, as a fraction of a disk's diameter, the default contact frequency
/// allows the lightest disk under the case's reference load (docs/validation.md, "Sieving
/// at the defaults"). A disk 5 % wider than a gap passes at an overlap of 2.4 % of its
/// diameter with each neighbour; the wedge multiplies the load on its two contacts as it
/// sinks into the gap, and an impact overshoots the static overlap, hence a tenth of that.
pub const LOAD_OVERLAP: f64 = 0.002;

/// The contact frequency [Hz] at which a disk of mass `mass` per unit depth, pressed by a
/// pressure `pressure` across its diameter d (a force p d per unit depth), overlaps by at
/// most [`LOAD_OVERLAP`] d: p d / (m ω²) = ε d, so f = √(p/(ε m))/(2π); never below
/// rapier's own [`default_contact_frequency`].
pub fn contact_frequency_for_load(pressure: f64, mass: f64) -> f64 {
    let f = (pressure / (LOAD_OVERLAP * mass)).sqrt() / (2.0 * std::f64::consts::PI);
    if f.is_finite() {
        f.max(default_contact_frequency())
    } else {
        default_contact_frequency()
    }
}

/// rapier collider user data of the walls: `WALL_TAG + k`, k as in [`Partner::Wall`];
/// a disk's is its particle id.
const WALL_TAG: u128 = 1 << 64;

#[derive(Serialize, Deserialize)]
pub struct Rapier {
    world: Box<PhysicsWorld>,
    /// The body of each slot, and its anchor body with `rapier-joint`.
    bodies: Vec<(RigidBodyHandle, Option<RigidBodyHandle>)>,
    spring: SpringIntegrator,
    restitution: f64,
    friction: f64,
    size: [f64; 2],
    /// The last step [s] (contact impulses → forces).
    last_dt: f64,
}

/// Walls are thick fixed boxes outside the domain, so nothing tunnels through them; an
/// open side (`walls[k]` false) has none.
fn wall_colliders(
    size: [f64; 2],
    walls: [bool; 4],
    restitution: f64,
    friction: f64,
) -> Vec<Collider> {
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
        .filter(|&(k, _)| walls[k])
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

impl Rapier {
    pub fn new(
        particles: &Particles,
        contact: &ContactParams,
        params: &RapierParams,
        size: [f64; 2],
        walls: [bool; 4],
        gravity: [f64; 2],
        length_unit: f64,
    ) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = match params.spring {
            SpringIntegrator::Exact => Vector::ZERO,
            SpringIntegrator::RapierJoint => Vector::new(gravity[0], gravity[1]),
        };
        let ip = &mut world.integration_parameters;
        // rapier's tolerances scale with length_unit: slop 0.005, prediction 0.02 of a disk.
        ip.length_unit = length_unit;
        // Its per-substep speed cap is normalized × length_unit: lift it above the speed at
        // which a run is stopped as unstable, so a runaway body is diagnosed, not clipped.
        ip.normalized_max_linear_velocity = 2.0 * SPEED_LIMIT / length_unit;
        ip.num_solver_iterations = params.substeps;
        // Its contacts are soft constraints, a spring k = m_eff (2π f)² (docs/validation.md,
        // "Contact models"): the static overlap under a load F is F/(m_eff (2π f)²).
        ip.contact_softness.natural_frequency = params.contact_frequency;
        // Contacts with the walls twice as stiff, in rapier's own proportion (60 Hz against
        // 30): a disk pressed between a trapping disk and the floor must not sink into it.
        ip.static_contact_softness.natural_frequency = 2.0 * params.contact_frequency;

        let (e, mu) = (contact.restitution, contact.friction);
        for c in wall_colliders(size, walls, e, mu) {
            world.colliders.insert(c);
        }
        let mut rapier = Rapier {
            world: Box::new(world),
            bodies: Vec::with_capacity(particles.len()),
            spring: params.spring,
            restitution: e,
            friction: mu,
            size,
            last_dt: 0.0,
        };
        for slot in 0..particles.len() {
            rapier.add_body(particles, slot);
        }
        rapier
    }

    fn add_body(&mut self, particles: &Particles, slot: usize) {
        let (p, s) = (particles.props(slot), particles.state(slot));
        let w = &mut *self.world;
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(s.x, s.y))
            .linvel(Vector::new(s.vx, s.vy))
            .can_sleep(false) // a sleeping body ignores forces; the surge must move it
            .ccd_enabled(true)
            .build();
        let handle = w.bodies.insert(body);
        let collider = ColliderBuilder::ball(p.radius)
            .user_data(p.id as u128)
            .density(p.density) // 2D: mass per unit depth = σ π r²
            .restitution(self.restitution)
            .friction(self.friction)
            .restitution_combine_rule(CoefficientCombineRule::Average)
            .friction_combine_rule(CoefficientCombineRule::Average)
            .build();
        w.colliders
            .insert_with_parent(collider, handle, &mut w.bodies);
        let mut anchor_body = None;
        if let (SpringIntegrator::RapierJoint, Some(t)) = (self.spring, p.tether) {
            let a = w.bodies.insert(
                RigidBodyBuilder::fixed()
                    .translation(Vector::new(t.anchor[0], t.anchor[1]))
                    .build(),
            );
            let s = t.spring;
            let joint = SpringJoint::new(s.rest_length, s.stiffness, s.damping);
            w.impulse_joints.insert(a, handle, joint, true);
            anchor_body = Some(a);
        }
        self.bodies.push((handle, anchor_body));
    }

    /// Free motion over the step, as the module comment says; rapier adds the contacts.
    fn hand_free_motion_to_rapier(&mut self, particles: &Particles, gravity: [f64; 2], dt: f64) {
        for (slot, &(handle, _)) in self.bodies.iter().enumerate() {
            let p = particles.props(slot);
            let a = p.acceleration(gravity, particles.fluid_force(slot));
            let end = p.free_motion(particles.state(slot), a, dt);
            let b = &mut self.world.bodies[handle];
            if let Some(t) = p.tether {
                // Over a step, a tethered disk answers an impulse J as backward Euler on
                // Eq. 7 does: Δv = J/(m + c Δt + k Δt²). rapier's contact solver sees
                // that mass, so a contact cannot shove a stiff tether as if it were free
                // (docs/method.md, "Contacts on a tethered disk").
                let s = t.spring;
                let tether_mass = s.damping * dt + s.stiffness * dt * dt;
                b.set_additional_mass_properties(
                    MassProperties::new(Vector::ZERO, tether_mass, 0.0),
                    false,
                );
            }
            let start = Vector::new(end.x - end.vx * dt, end.y - end.vy * dt);
            b.set_position(Pose::new(start, end.angle - end.omega * dt), false);
            b.set_linvel(Vector::new(end.vx, end.vy), false);
            b.set_angvel(end.omega, false);
        }
    }

    /// With `rapier-joint`: the fluid force and torque as rapier forces.
    fn hand_forces_to_rapier(&mut self, particles: &Particles) {
        for (slot, &(handle, _)) in self.bodies.iter().enumerate() {
            let f = particles.fluid_force(slot);
            let b = &mut self.world.bodies[handle];
            b.reset_forces(false);
            b.reset_torques(false);
            b.add_force(Vector::new(f[0], f[1]), false);
            b.add_torque(f[2], false);
        }
    }

    fn body_state(&self, slot: usize) -> BodyState {
        let b = &self.world.bodies[self.bodies[slot].0];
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
}

impl Engine for Rapier {
    fn advance(&mut self, particles: &mut Particles, gravity: [f64; 2], dt: f64) {
        self.last_dt = dt;
        self.world.integration_parameters.dt = dt;
        match self.spring {
            SpringIntegrator::Exact => self.hand_free_motion_to_rapier(particles, gravity, dt),
            SpringIntegrator::RapierJoint => self.hand_forces_to_rapier(particles),
        }
        self.world.step();
        for slot in 0..self.bodies.len() {
            particles.set_state(slot, self.body_state(slot));
        }
    }

    /// rapier's contacts in the DEM's terms: overlap = the disks' geometric overlap,
    /// forces = impulses of the last step / its dt (normal: the solver's impulse including
    /// restitution).
    fn contacts(&self, particles: &Particles) -> Vec<Contact> {
        let world = &self.world;
        let dt = self.last_dt.max(1e-300);
        let partner = |c: ColliderHandle| -> Option<Partner> {
            let u = world.colliders.get(c)?.user_data;
            Some(if u >= WALL_TAG {
                Partner::Wall((u - WALL_TAG) as usize)
            } else {
                Partner::Disk(particles.slot_of(u as usize)?)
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
                        overlap: overlap(particles, self.size, i, other),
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

    /// Over the narrow phase's pairs of two disks, from their positions.
    fn deepest_overlap(&self, particles: &Particles) -> Overlap {
        let world = &self.world;
        let slot = |c: ColliderHandle| {
            let u = world.colliders.get(c)?.user_data;
            (u < WALL_TAG).then(|| particles.slot_of(u as usize))?
        };
        let mut deepest = Overlap::default();
        for pair in world.contact_pairs() {
            if let (Some(i), Some(j)) = (slot(pair.collider1), slot(pair.collider2)) {
                let r_small = particles.props(i).radius.min(particles.props(j).radius);
                deepest.include(overlap(particles, self.size, i, Partner::Disk(j)), r_small);
            }
        }
        deepest
    }

    fn inserted(&mut self, particles: &Particles) {
        self.add_body(particles, particles.len() - 1);
    }

    fn removing(&mut self, _particles: &Particles, slot: usize) {
        let (body, anchor) = self.bodies.remove(slot);
        self.world.remove_body(body);
        if let Some(a) = anchor {
            self.world.remove_body(a);
        }
    }

    fn state_set(&mut self, particles: &Particles, slot: usize) {
        let s = particles.state(slot);
        let b = &mut self.world.bodies[self.bodies[slot].0];
        b.set_position(Pose::new(Vector::new(s.x, s.y), s.angle), true);
        b.set_linvel(Vector::new(s.vx, s.vy), true);
        b.set_angvel(s.omega, true);
    }
}
