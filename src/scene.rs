//! The resolved scene: what the solvers read. Every default is applied and every number
//! validated (by `case`, which alone knows the TOML keys); the types here are plain Rust.
//! SI units throughout, per unit depth.

use serde::{Deserialize, Serialize};

/// A fluid or particle speed beyond this is taken as a blow-up [m/s] (the dam-break surge
/// is 3.5 m/s; beyond it motion is no longer physics): the run stops with a diagnosis.
pub const SPEED_LIMIT: f64 = 1.0e3;

/// A fully resolved, validated scene.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Scene {
    pub title: String,
    /// Box width and height [m]; walls on all four sides unless the fluid opens one.
    pub size: [f64; 2],
    /// [m/s²]
    pub gravity: [f64; 2],
    pub end_time: f64,
    pub output_interval: f64,
    /// Upper bound of the time step [s].
    pub max_dt: f64,
    /// In id order (the case file's `[[particles]]` order).
    pub particles: Vec<Particle>,
    pub contact: ContactParams,
    /// `None`: no grid at all.
    pub fluid: Option<FluidParams>,
    /// Particles added during the run (`[[feeds]]`).
    pub feeds: Vec<Feed>,
    /// Where and how the filter is judged; present with feeds or a `[filter]` table.
    pub filter: Option<Filter>,
    /// Each summary frame lists the particles in the run (`summary.particles`; off by
    /// default with feeds, so a long fed run keeps a readable summary).
    pub summary_particles: bool,
    /// Eq. 4 takes in the momentum the rigid-velocity blend takes from the liquid in the
    /// disks' cut faces (`solver.rim_momentum`; coupling.rs).
    pub rim_momentum: bool,
}

impl Scene {
    /// Which sides stop particles (all four without a fluid): an open side lets them out.
    pub fn particle_walls(&self) -> [bool; 4] {
        match &self.fluid {
            Some(f) => f.boundaries.map(|b| !b.is_open()),
            None => [true; 4],
        }
    }

    /// The smallest disk the run can hold: the case file's and every feed's (the contact
    /// models scale their tolerances by it).
    pub fn smallest_diameter(&self) -> Option<f64> {
        let d = self
            .particles
            .iter()
            .map(|p| p.diameter)
            .chain(self.feeds.iter().map(|f| f.diameter.range()[0]))
            .fold(f64::INFINITY, f64::min);
        d.is_finite().then_some(d)
    }
}

/// A stream of moving particles added during the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Feed {
    /// New centres lie in this box, shrunk by the new disk's radius [m].
    pub region: Rect,
    /// Particles per second, inserted on the schedule start + (k + ½)/rate.
    pub rate: f64,
    /// [s]
    pub start: f64,
    /// [s]
    pub stop: f64,
    pub diameter: SizeDistribution,
    /// σ [kg/m³]
    pub density: f64,
    pub velocity: FeedVelocity,
    pub seed: u64,
}

impl Feed {
    /// Particles the schedule has due by time `t`.
    pub fn due(&self, t: f64) -> u64 {
        let t = t.min(self.stop);
        if t < self.start {
            return 0;
        }
        ((t - self.start) * self.rate + 0.5).floor() as u64
    }
}

/// The diameters a feed draws [m].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SizeDistribution {
    Fixed(f64),
    Uniform {
        min: f64,
        max: f64,
    },
    /// ln d normal about ln `median` with deviation `sigma`, truncated to [min, max].
    LogNormal {
        median: f64,
        sigma: f64,
        min: f64,
        max: f64,
    },
    /// One of `sizes`, with probabilities in proportion to `weights`.
    Discrete {
        sizes: Vec<f64>,
        weights: Vec<f64>,
    },
}

impl SizeDistribution {
    /// The smallest and largest diameter it can give [m].
    pub fn range(&self) -> [f64; 2] {
        match self {
            SizeDistribution::Fixed(d) => [*d, *d],
            SizeDistribution::Uniform { min, max }
            | SizeDistribution::LogNormal { min, max, .. } => [*min, *max],
            SizeDistribution::Discrete { sizes, .. } => [
                sizes.iter().copied().fold(f64::INFINITY, f64::min),
                sizes.iter().copied().fold(0.0, f64::max),
            ],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FeedVelocity {
    /// The fluid's velocity at the new centre (at rest without a fluid).
    Fluid,
    Given([f64; 2]),
}

/// How the filter is judged (`[filter]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Filter {
    /// The filter plane [m]: the liquid flux is taken through it and the cake's extent
    /// measured upstream from it.
    pub x: f64,
    /// The porous body's upstream and downstream faces [m]: the extremes of
    /// x_anchor ∓ radius over the trapping particles (`x` for both without any).
    pub inlet_x: f64,
    pub outlet_x: f64,
    /// Width of the bands beside the body whose mean piezometric pressures give the
    /// pressure drop [m]: two mean trapping diameters.
    pub band: f64,
    /// Increasing edges of the grade-efficiency size bins [m].
    pub bin_edges: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    /// Tied to a fixed anchor by an Eq. 7 spring–dashpot.
    Trapping,
    /// Free, carried by the flow.
    Moving,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Trapping => "trapping",
            Kind::Moving => "moving",
        }
    }
}

/// Eq. 7 parameters of one trapping particle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spring {
    /// k [N/m per unit depth]
    pub stiffness: f64,
    /// c [N s/m per unit depth]
    pub damping: f64,
    /// r_0 [m]
    pub rest_length: f64,
}

/// One disk as it starts.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Particle {
    pub kind: Kind,
    pub diameter: f64,
    /// σ [kg/m³]
    pub density: f64,
    pub center: [f64; 2],
    pub velocity: [f64; 2],
    /// Trapping particles: the fixed anchor and its spring (both or neither).
    pub tether: Option<Tether>,
}

/// A trapping particle's anchor and spring–dashpot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tether {
    pub anchor: [f64; 2],
    pub spring: Spring,
}

impl Particle {
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }
    /// Mass per unit depth, m = σ π d²/4 [kg/m].
    pub fn mass(&self) -> f64 {
        self.density * std::f64::consts::PI * self.diameter * self.diameter / 4.0
    }
    /// Moment of inertia per unit depth of a solid disk, I = m d²/8 [kg m].
    pub fn inertia(&self) -> f64 {
        self.mass() * self.diameter * self.diameter / 8.0
    }
    pub fn anchor(&self) -> Option<[f64; 2]> {
        self.tether.map(|t| t.anchor)
    }
    pub fn spring(&self) -> Option<Spring> {
        self.tether.map(|t| t.spring)
    }
}

/// How contacts are resolved: the coefficients both models share, and the model's own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactParams {
    /// Normal restitution e in [0, 1].
    pub restitution: f64,
    /// Coulomb friction μ.
    pub friction: f64,
    pub model: ContactModel,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ContactModel {
    Rapier(RapierParams),
    Dem(DemParams),
}

impl ContactModel {
    pub fn name(&self) -> &'static str {
        match self {
            ContactModel::Rapier(_) => "rapier",
            ContactModel::Dem(_) => "dem",
        }
    }
}

/// How Eq. 7 is integrated in the rapier model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpringIntegrator {
    /// RK4 over each step (with gravity and the fluid force), handed to rapier as its
    /// end-of-step velocity and start position (docs/method.md, "Eq. 7 integrated by RK4 over each step, handed to rapier").
    Exact,
    /// rapier's `SpringJoint`, first order; kept as the measured baseline.
    RapierJoint,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RapierParams {
    pub spring: SpringIntegrator,
    /// TGS substeps per step (`num_solver_iterations`).
    pub substeps: usize,
    /// The contacts' natural frequency [Hz] (`contact_softness`).
    pub contact_frequency: f64,
}

/// The Cundall–Strack contact law, resolved for one scene (`contact::dem`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DemParams {
    /// Normal stiffness k_n [N/m per unit depth].
    pub kn: f64,
    /// Tangential stiffness k_t [N/m per unit depth].
    pub kt: f64,
    /// Normal restitution e (sets ζ).
    pub restitution: f64,
    /// Damping ratio ζ = −ln e/√(π² + ln² e) of both dashpots.
    pub zeta: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Clip F_n at 0 (no attraction).
    pub no_tension: bool,
    /// Sub-steps per contact duration t_c/h.
    pub steps_per_contact: f64,
    /// Largest sub-step [s], t_c of the lightest pair / `steps_per_contact`.
    pub h_max: f64,
}

/// The fluid on its grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FluidParams {
    /// Square cells over `Scene::size`.
    pub cells: [usize; 2],
    pub walls: Walls,
    /// The velocity condition on the particles' surfaces: no-slip (the paper's blend), or,
    /// in an inviscid fluid, free-slip (docs/method.md, "Free-slip particles").
    pub particle_surfaces: Walls,
    /// Advective CFL number in (0, ½].
    pub cfl: f64,
    pub liquid: Phase,
    pub gas: Phase,
    /// The initial liquid: a union of boxes.
    pub liquid_boxes: Vec<Rect>,
    /// Relative residual of the pressure solve.
    pub pressure_tolerance: f64,
    /// What each side of the box is, by [`Side`] index.
    pub boundaries: [SideCondition; 4],
}

/// The four sides of the box, in the order of the contact models' walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    Bottom = 0,
    Top = 1,
    Left = 2,
    Right = 3,
}

impl Side {
    pub const ALL: [Side; 4] = [Side::Bottom, Side::Top, Side::Left, Side::Right];

    pub fn name(self) -> &'static str {
        match self {
            Side::Bottom => "bottom",
            Side::Top => "top",
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// How an inflow's speed varies across its span.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum InflowProfile {
    /// The same speed everywhere.
    #[default]
    Uniform,
    /// Plane Poiseuille: 6 U ξ (1 − ξ) at the fraction ξ across the span, zero at its ends
    /// and 1.5 U in its middle (a channel's fully developed laminar flow).
    Parabolic,
}

impl InflowProfile {
    /// The profile's mean over [a, b] ⊂ [0, 1] (fractions across the span), in units of
    /// the mean speed U.
    pub fn mean_over(self, a: f64, b: f64) -> f64 {
        match self {
            InflowProfile::Uniform => 1.0,
            // ∫ 6ξ(1 − ξ) dξ = 3ξ² − 2ξ³
            InflowProfile::Parabolic => {
                let primitive = |x: f64| 3.0 * x * x - 2.0 * x * x * x;
                (primitive(b) - primitive(a)) / (b - a)
            }
        }
    }

    /// The largest speed across the span over the mean.
    pub fn peak(self) -> f64 {
        match self {
            InflowProfile::Uniform => 1.0,
            InflowProfile::Parabolic => 1.5,
        }
    }
}

/// One side of the box, for the fluid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum SideCondition {
    /// Closed (its slip from `FluidParams::walls`).
    Wall,
    /// Liquid enters at the mean speed `velocity` [m/s] normal to the side through `span`
    /// [m, along the side from its lower or left end], with the speed across the span
    /// `profile` gives; the rest of the side is a wall.
    Inflow {
        velocity: f64,
        span: [f64; 2],
        profile: InflowProfile,
    },
    /// Open to the atmosphere: gauge pressure 0, zero normal derivative of the velocity.
    Open,
    /// Open onto a still reservoir whose surface stands at `level` [m]: hydrostatic
    /// pressure ρ_l |g_y| (level − y) below it, 0 above (left and right sides).
    Reservoir { level: f64 },
}

impl SideCondition {
    /// Particles pass it (and leave the run).
    pub fn is_open(&self) -> bool {
        matches!(self, SideCondition::Open | SideCondition::Reservoir { .. })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    /// [kg/m³]
    pub density: f64,
    /// μ [Pa s]
    pub viscosity: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Walls {
    FreeSlip,
    NoSlip,
}
