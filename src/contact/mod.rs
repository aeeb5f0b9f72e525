//! The rigid bodies and who resolves their contacts (Eqs. 5–9): the particle store and a
//! contact model behind one interface, [`Engine`]: rapier2d (`rapier.rs`, the default) or
//! the in-house Cundall–Strack DEM (`dem.rs`). Both advance the same store with the same
//! free motion (`particles::Props::free_motion`) and add their contact impulses or forces.

pub mod dem;
pub mod rapier;

use crate::particles::{BodyState, Particles};
use crate::scene::{ContactModel, Particle, Scene, Side};
use serde::{Deserialize, Serialize};

/// What disk `i` touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Partner {
    Disk(usize),
    /// 0 floor (y = 0), 1 lid (y = H), 2 left (x = 0), 3 right (x = W).
    Wall(usize),
}

/// Outward normals of the four walls (from a disk inside towards the wall).
pub const WALL_NORMALS: [[f64; 2]; 4] = [[0.0, -1.0], [0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]];

/// One active contact after the last step, in the same terms for both models. `i` and a
/// `Partner::Disk` are slots of the store.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    pub i: usize,
    pub other: Partner,
    /// From i towards the partner.
    pub normal: [f64; 2],
    /// δ > 0 [m].
    pub overlap: f64,
    /// F_n [N per unit depth], > 0 repulsive; the force on i is −F_n n + F_t t.
    pub normal_force: f64,
    /// F_t along t = (−n_y, n_x) [N per unit depth].
    pub tangential_force: f64,
}

/// The deepest overlap of two disks: the largest depth [m] and, over the same pairs, the
/// largest depth as a fraction of the pair's smaller radius (a disk squeezed through a gap
/// narrower than itself shows here first). Both 0 while no two disks overlap.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Overlap {
    pub depth: f64,
    pub fraction: f64,
}

impl Overlap {
    /// Takes in a pair overlapping by `depth` whose smaller radius is `r_small`.
    pub fn include(&mut self, depth: f64, r_small: f64) {
        if depth > 0.0 {
            self.depth = self.depth.max(depth);
            self.fraction = self.fraction.max(depth / r_small);
        }
    }

    /// The deeper of the two, field by field.
    pub fn max(self, other: Overlap) -> Overlap {
        Overlap {
            depth: self.depth.max(other.depth),
            fraction: self.fraction.max(other.fraction),
        }
    }
}

/// A contact model. It keeps only its own contact state; the disks are the store's. Send:
/// a run steps on a thread of its own pool (src/par.rs).
pub trait Engine: Send {
    /// Advances every disk of `particles` by `dt`: free motion under `gravity` and the
    /// store's fluid forces, plus the contacts.
    fn advance(&mut self, particles: &mut Particles, gravity: [f64; 2], dt: f64);
    /// The active contacts after the last step.
    fn contacts(&self, particles: &Particles) -> Vec<Contact>;
    /// The deepest disk–disk overlap after the last step, over the pairs the model has in
    /// contact or about to be; allocates nothing (it runs every step).
    fn deepest_overlap(&self, particles: &Particles) -> Overlap;
    /// The store's last slot is a new disk.
    fn inserted(&mut self, particles: &Particles);
    /// The disk in `slot` is about to leave the store.
    fn removing(&mut self, particles: &Particles, slot: usize);
    /// The store's state of `slot` was overwritten from outside.
    fn state_set(&mut self, particles: &Particles, slot: usize);
}

/// The contact model of a run, as a value a checkpoint can hold.
#[derive(Serialize, Deserialize)]
enum Model {
    Rapier(Box<rapier::Rapier>),
    Dem(Box<dem::Dem>),
}

impl Model {
    fn engine(&mut self) -> &mut dyn Engine {
        match self {
            Model::Rapier(r) => r.as_mut(),
            Model::Dem(d) => d.as_mut(),
        }
    }

    fn engine_ref(&self) -> &dyn Engine {
        match self {
            Model::Rapier(r) => r.as_ref(),
            Model::Dem(d) => d.as_ref(),
        }
    }
}

/// The store and its contact model.
#[derive(Serialize, Deserialize)]
pub struct Bodies {
    pub particles: Particles,
    model: Model,
    gravity: [f64; 2],
}

impl Bodies {
    /// The scene's particles with its contact model.
    pub fn from_scene(scene: &Scene) -> Self {
        Self::new(&scene.particles, scene)
    }

    /// `particles` in the box of `scene` with its contact model and its walls.
    pub fn new(particles: &[Particle], scene: &Scene) -> Self {
        let (contact, size, gravity) = (&scene.contact, scene.size, scene.gravity);
        let walls = scene.particle_walls();
        let mut store = Particles::new(particles);
        // The smallest disk the run can hold, fed ones included (1 m with none at all).
        let length_unit = particles
            .iter()
            .map(|p| p.diameter)
            .chain(scene.smallest_diameter())
            .fold(f64::INFINITY, f64::min);
        let length_unit = if length_unit.is_finite() {
            length_unit
        } else {
            1.0
        };
        let model = match &contact.model {
            ContactModel::Rapier(r) => Model::Rapier(Box::new(rapier::Rapier::new(
                &store,
                contact,
                r,
                size,
                walls,
                gravity,
                length_unit,
            ))),
            ContactModel::Dem(d) => {
                Model::Dem(Box::new(dem::Dem::new(&mut store, *d, size, walls)))
            }
        };
        Bodies {
            particles: store,
            model,
            gravity,
        }
    }

    pub fn len(&self) -> usize {
        self.particles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    pub fn state(&self, slot: usize) -> BodyState {
        self.particles.state(slot)
    }

    /// Overwrites a disk's state (tests: impacts with a given velocity and spin).
    pub fn set_state(&mut self, slot: usize, s: BodyState) {
        self.particles.set_state(slot, s);
        self.model.engine().state_set(&self.particles, slot);
    }

    /// Adds a disk at time `t`; returns its id.
    pub fn insert(&mut self, p: &Particle, t: f64) -> usize {
        let id = self.particles.insert(p, t);
        self.model.engine().inserted(&self.particles);
        id
    }

    /// Removes the disk in `slot` at time `t`, `through` the side it left by (if any).
    pub fn remove(&mut self, slot: usize, t: f64, through: Option<Side>) {
        self.model.engine().removing(&self.particles, slot);
        self.particles.remove(slot, t, through);
    }

    /// Advances every disk by `dt` (Eqs. 5–9).
    pub fn advance(&mut self, dt: f64) {
        self.model
            .engine()
            .advance(&mut self.particles, self.gravity, dt);
    }

    pub fn contacts(&self) -> Vec<Contact> {
        self.model.engine_ref().contacts(&self.particles)
    }

    /// The deepest disk–disk overlap now.
    pub fn deepest_overlap(&self) -> Overlap {
        self.model.engine_ref().deepest_overlap(&self.particles)
    }

    /// The velocity (v_x, v_y, ω) the disk in `slot` would have at the end of a step `dt`
    /// under gravity and its spring–dashpot alone (no fluid force, no contact): what the
    /// coupling imposes on the fluid it covers before the projection (docs/method.md,
    /// "How the solid and the fluid are coupled").
    pub fn free_velocity(&self, slot: usize, dt: f64) -> [f64; 3] {
        let p = self.particles.props(slot);
        let a = [self.gravity[0], self.gravity[1], 0.0];
        let s = p.free_motion(self.particles.state(slot), a, dt);
        [s.vx, s.vy, s.omega]
    }
}

/// Geometric overlap of the disk in `slot` with its partner [m] (< 0: a gap), in a box of
/// `size`.
pub fn overlap(particles: &Particles, size: [f64; 2], slot: usize, other: Partner) -> f64 {
    let (s, r) = (particles.state(slot), particles.props(slot).radius);
    match other {
        Partner::Disk(j) => {
            let o = particles.state(j);
            r + particles.props(j).radius - ((o.x - s.x).powi(2) + (o.y - s.y).powi(2)).sqrt()
        }
        Partner::Wall(k) => {
            let gap = [s.y, size[1] - s.y, s.x, size[0] - s.x][k];
            r - gap
        }
    }
}
