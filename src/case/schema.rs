//! The case file as written by the user: every key, its type, and nothing else
//! (`deny_unknown_fields` everywhere). Meaning, units and defaults: docs/case-format.md.
//! Resolution into a validated [`crate::scene::Scene`] happens in `resolve.rs`.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    #[serde(default)]
    pub title: Option<String>,
    pub domain: DomainSpec,
    pub time: TimeSpec,
    #[serde(default)]
    pub trapping: KindDefaults,
    #[serde(default)]
    pub moving: KindDefaults,
    #[serde(default)]
    pub particles: Vec<ParticleSpec>,
    #[serde(default)]
    pub contact: ContactSpec,
    #[serde(default)]
    pub fluid: Option<FluidSpec>,
    #[serde(default)]
    pub solver: SolverSpec,
    #[serde(default)]
    pub feeds: Vec<FeedSpec>,
    #[serde(default)]
    pub filter: Option<FilterSpec>,
    #[serde(default)]
    pub summary: SummarySpec,
}

/// `[[feeds]]`: a stream of moving particles.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FeedSpec {
    pub region: BoxSpec,
    pub rate: f64,
    #[serde(default)]
    pub start: f64,
    /// Default: `time.end`.
    #[serde(default)]
    pub stop: Option<f64>,
    pub diameter: DiameterSpec,
    /// Default: `moving.density`.
    #[serde(default)]
    pub density: Option<f64>,
    #[serde(default)]
    pub velocity: Option<VelocitySpec>,
    /// Default: the feed's index + 1.
    #[serde(default)]
    pub seed: Option<u64>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum DiameterSpec {
    Fixed(f64),
    Table(DiameterTable),
}

/// Every key any distribution takes; `resolve` checks which belong together.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DiameterTable {
    pub distribution: Option<String>,
    pub median: Option<f64>,
    pub sigma: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub sizes: Option<Vec<f64>>,
    pub weights: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum VelocitySpec {
    Named(String),
    Given([f64; 2]),
}

/// `[filter]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    pub x: Option<f64>,
    pub size_bins: Option<SizeBinsSpec>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum SizeBinsSpec {
    Count(usize),
    Edges(Vec<f64>),
}

/// `[summary]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SummarySpec {
    /// List the particles in every frame (default: true without feeds, false with).
    pub particles: Option<bool>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    pub size: [f64; 2],
    #[serde(default)]
    pub gravity: [f64; 2],
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub end: f64,
    pub output_interval: f64,
    /// Upper bound on the time step [s]; the clock may take smaller steps.
    #[serde(default)]
    pub max_dt: Option<f64>,
}

/// Defaults shared by every particle of one kind (`[trapping]` or `[moving]`).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct KindDefaults {
    pub diameter: Option<f64>,
    pub density: Option<f64>,
    pub stiffness: Option<f64>,
    pub damping_ratio: Option<f64>,
    pub damping: Option<f64>,
    pub rest_length: Option<f64>,
    /// Trapping only: start displaced from the anchor by the static sag under gravity,
    /// r_0 + m|g|/k along g, instead of at the anchor (no gravity-driven ringing).
    pub initial_sag: Option<bool>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Trapping,
    Moving,
}

impl From<Kind> for crate::scene::Kind {
    fn from(k: Kind) -> Self {
        match k {
            Kind::Trapping => crate::scene::Kind::Trapping,
            Kind::Moving => crate::scene::Kind::Moving,
        }
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    pub kind: Kind,
    pub center: [f64; 2],
    #[serde(default)]
    pub anchor: Option<[f64; 2]>,
    #[serde(default)]
    pub velocity: Option<[f64; 2]>,
    #[serde(default)]
    pub diameter: Option<f64>,
    #[serde(default)]
    pub density: Option<f64>,
    #[serde(default)]
    pub stiffness: Option<f64>,
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    #[serde(default)]
    pub damping: Option<f64>,
    #[serde(default)]
    pub rest_length: Option<f64>,
    #[serde(default)]
    pub initial_sag: Option<bool>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    #[default]
    Rapier,
    Dem,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    #[serde(default = "default_restitution")]
    pub restitution: f64,
    #[serde(default = "default_friction")]
    pub friction: f64,
    #[serde(default)]
    pub model: ContactModel,
    /// DEM normal stiffness k_n [N/m per unit depth]; default derived from the particles
    /// (`case::resolve::resolve_dem`: the overlap under an impact at `impact_speed`
    /// stays below `max_overlap` diameters).
    #[serde(default)]
    pub stiffness: Option<f64>,
    /// DEM tangential/normal stiffness ratio k_t/k_n (1/3: equal normal and tangential
    /// periods for a solid disk).
    #[serde(default = "default_stiffness_ratio")]
    pub stiffness_ratio: f64,
    /// DEM: largest overlap, as a fraction of the diameter, under the reference impact
    /// (used only to derive the default `stiffness`).
    #[serde(default = "default_max_overlap")]
    pub max_overlap: f64,
    /// DEM: reference impact speed [m/s] for the default `stiffness`; default from the
    /// case (free fall over the box, initial velocities, spring release speeds).
    #[serde(default)]
    pub impact_speed: Option<f64>,
    /// DEM: sub-steps per contact duration, t_c / h (stable from about 10; 50 default).
    #[serde(default = "default_steps_per_contact")]
    pub steps_per_contact: f64,
    /// DEM: clip the normal force at zero (no attraction at the end of a contact).
    /// Off by default, so that the measured restitution equals `restitution`.
    #[serde(default)]
    pub no_tension: bool,
}

fn default_restitution() -> f64 {
    0.5
}
fn default_friction() -> f64 {
    0.3
}
fn default_stiffness_ratio() -> f64 {
    1.0 / 3.0
}
fn default_max_overlap() -> f64 {
    0.01
}
fn default_steps_per_contact() -> f64 {
    50.0
}

impl Default for ContactSpec {
    fn default() -> Self {
        ContactSpec {
            restitution: default_restitution(),
            friction: default_friction(),
            model: ContactModel::Rapier,
            stiffness: None,
            stiffness_ratio: default_stiffness_ratio(),
            max_overlap: default_max_overlap(),
            impact_speed: None,
            steps_per_contact: default_steps_per_contact(),
            no_tension: false,
        }
    }
}

/// How Eq. 7 (the trapping spring–dashpot) is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpringIntegrator {
    /// Our own RK4 integration of Eq. 7 (+ gravity, fluid force) over each step,
    /// handed to rapier as position offset and end-of-step velocity.
    #[default]
    Exact,
    /// rapier's `SpringJoint` (backward Euler per substep; first order). Kept as the
    /// measured baseline of docs/validation.md.
    RapierJoint,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    #[serde(default)]
    pub spring: SpringIntegrator,
    /// rapier's `num_solver_iterations` (TGS substeps per step).
    #[serde(default = "default_rapier_substeps")]
    pub rapier_substeps: usize,
    /// rapier's contact natural frequency [Hz] between two disks (`contact_softness`).
    /// Static overlap under a load F is F/(m_eff (2π f)²). When absent, chosen from the
    /// case's reference load (`case::resolve`), never below rapier's 30 Hz.
    #[serde(default)]
    pub rapier_contact_frequency: Option<f64>,
    /// Add to Eq. 4 the momentum the rigid-velocity blend takes from the liquid in the cut
    /// faces (docs/method.md, "The rim's momentum, added to Eq. 4"); on unless a case
    /// asks for Eq. 4 alone, as the paper writes it.
    #[serde(default = "default_rim_momentum")]
    pub rim_momentum: bool,
}

/// rapier's own four; a disk wedged between two trapping disks converges its three
/// contacts better in eight (docs/validation.md, "Sieving at the defaults").
fn default_rapier_substeps() -> usize {
    4
}

fn default_rim_momentum() -> bool {
    true
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            spring: SpringIntegrator::Exact,
            rapier_substeps: default_rapier_substeps(),
            rapier_contact_frequency: None,
            rim_momentum: default_rim_momentum(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Walls {
    #[default]
    FreeSlip,
    NoSlip,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    pub density: f64,
    #[serde(default)]
    pub viscosity: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    pub cells: [usize; 2],
    #[serde(default)]
    pub walls: Walls,
    /// The velocity condition on the particles' surfaces; `None`: no-slip.
    #[serde(default)]
    pub particle_surfaces: Option<Walls>,
    #[serde(default)]
    pub cfl: Option<f64>,
    pub liquid: PhaseSpec,
    pub gas: PhaseSpec,
    #[serde(default)]
    pub liquid_boxes: Vec<BoxSpec>,
    /// Relative residual of the pressure solve.
    #[serde(default)]
    pub pressure_tolerance: Option<f64>,
    /// What each side is; a side not named stays a wall.
    #[serde(default)]
    pub boundaries: BoundariesSpec,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoundariesSpec {
    pub left: Option<SideSpec>,
    pub right: Option<SideSpec>,
    pub top: Option<SideSpec>,
    pub bottom: Option<SideSpec>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SideKind {
    Wall,
    Inflow,
    Open,
}

/// An inflow's `profile`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum InflowProfile {
    Uniform,
    Parabolic,
}

/// One side: `kind`, and the keys that kind takes (checked in `resolve`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SideSpec {
    pub kind: SideKind,
    /// inflow: the speed into the box [m/s].
    pub velocity: Option<f64>,
    /// inflow: [from, to] along the side from its lower or left end [m].
    pub span: Option<[f64; 2]>,
    /// inflow: how the speed varies across the span ("uniform" by default).
    pub profile: Option<InflowProfile>,
    /// open, left or right side: the surface of the still reservoir outside [m].
    pub level: Option<f64>,
}
