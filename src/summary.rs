//! The summary JSON (`--summary FILE`): what was run, and one frame per output interval.
//! Field names are a contract with users' scripts: add, never rename.

use crate::scene::Side;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize)]
pub struct ParticleInfo {
    pub id: usize,
    pub kind: &'static str,
    pub diameter: f64,
    pub density: f64,
    /// kg per unit depth
    pub mass: f64,
    pub anchor: Option<[f64; 2]>,
    /// Largest distance from the anchor over the run [m] (trapping only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_displacement: Option<f64>,
    /// When it entered the run [s] (0 for the case file's particles).
    pub appeared: f64,
    /// When it was removed [s]; absent while it is still in the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left: Option<f64>,
    /// The open side it left through ("bottom", "top", "left", "right").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_through: Option<&'static str>,
}

/// Particles that left the run through each side.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LeftBySide {
    pub bottom: usize,
    pub top: usize,
    pub left: usize,
    pub right: usize,
}

impl LeftBySide {
    /// Counts a particle that left through `side` (none: it did not leave through one).
    pub fn add(&mut self, side: Option<Side>) {
        match side {
            Some(Side::Bottom) => self.bottom += 1,
            Some(Side::Top) => self.top += 1,
            Some(Side::Left) => self.left += 1,
            Some(Side::Right) => self.right += 1,
            None => {}
        }
    }
}

/// One particle in one frame: only the particles in the run at that time appear.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct ParticleFrame {
    pub id: usize,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub angle: f64,
    pub omega: f64,
    /// Eq. 4 fluid force [N per unit depth] (present when the case has a fluid).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fx: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fy: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Frame {
    pub t: f64,
    /// The step that led to this frame [s].
    pub dt: f64,
    /// Fluid + particles [J per unit depth].
    pub kinetic_energy: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liquid_volume: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub front_x: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    pub particles: Vec<ParticleFrame>,
    /// Largest speed in a liquid cell (φ > ½) [m/s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_liquid_speed: Option<f64>,
    /// Liquid that entered and left through the sides since t = 0 [m² per unit depth]
    /// (present when a side is not a wall). Σφ h² − its initial value = in − out.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liquid_in: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liquid_out: Option<f64>,
    /// The filter at this time (present when the case has feeds or a `[filter]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub filtration: Option<FiltrationFrame>,
}

/// The filter's state at one time. Counts are over the moving particles (fed and the case
/// file's): fed = in_box + left, exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FiltrationFrame {
    /// Moving particles that entered the run so far (the case file's at t = 0 included).
    pub fed: usize,
    /// Feed particles that found no free place.
    pub skipped: u64,
    pub in_box: usize,
    /// In the cake: touching a trapping particle directly or through a chain of contacts,
    /// and not passed.
    pub captured: usize,
    /// Their centre went beyond the filter's downstream face (`outlet_x`) at some time.
    pub passed: usize,
    /// Removed through an open side, by side.
    pub left: LeftBySide,
    /// captured / (captured + passed); absent while both are 0.
    pub capture_efficiency: Option<f64>,
    pub grade_efficiency: Vec<GradeBin>,
    /// Where the grade efficiency first rises through ½, interpolated between bin centres
    /// [m]; absent when it never does (then `d50_bound` says on which side it lies).
    pub d50: Option<f64>,
    /// When `d50` is absent but particles reached the filter: d50 lies below the first
    /// centre of a bin they reached (every size held more than half the time) or above the
    /// last (every size held less than half the time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d50_bound: Option<D50Bound>,
    /// Liquid through the filter plane, downstream positive [m² s⁻¹ per unit depth].
    pub liquid_flux: Option<f64>,
    /// Mean piezometric pressure p − ρ_l g·x upstream minus downstream [Pa]; absent when
    /// a band holds no liquid.
    pub pressure_drop: Option<f64>,
    pub cake: Cake,
    /// The trapping particles' distance from their anchors [m].
    pub trapping_displacement: Displacement,
}

/// A cut size beyond the sizes that reached the filter: d50 < `diameter` (`below`) or
/// d50 > `diameter` (`above`) [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct D50Bound {
    pub relation: Beyond,
    pub diameter: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Beyond {
    Below,
    Above,
}

/// One size bin of the grade efficiency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GradeBin {
    pub d_min: f64,
    pub d_max: f64,
    /// captured + passed
    pub reached: usize,
    pub captured: usize,
    /// captured / reached; absent while none reached the filter.
    pub efficiency: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cake {
    pub count: usize,
    /// Σ π d²/4 of the captured particles [m² per unit depth].
    pub solid_area: f64,
    /// How far the cake reaches upstream of the filter plane [m] (0 without a cake).
    pub extent: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Displacement {
    pub mean: f64,
    pub max: f64,
}

/// The filter's geometry and its state at the end of the run.
#[derive(Debug, Clone, Serialize)]
pub struct Filtration {
    /// The filter plane [m].
    pub x: f64,
    /// The porous body's upstream and downstream faces [m].
    pub inlet_x: f64,
    pub outlet_x: f64,
    /// Width of the pressure-drop bands [m].
    pub band: f64,
    #[serde(flatten)]
    pub at_end: FiltrationFrame,
}

#[derive(Debug, Clone, Serialize)]
pub struct Retention {
    pub filter_x: f64,
    pub moving_downstream: usize,
    pub moving_total: usize,
    pub liquid_downstream: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub case: String,
    pub title: String,
    /// "completed", "failed" or "interrupted".
    pub status: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    pub end_time: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    /// The threads of the run's pool (`--threads`); the results do not depend on it.
    pub threads: usize,
    /// Every particle that was ever in the run, by id.
    pub particles: Vec<ParticleInfo>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub retention: Option<Retention>,
    /// Present when a side is open.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub particles_left: Option<LeftBySide>,
    /// Present when the case has feeds or a `[filter]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub filtration: Option<Filtration>,
    /// The deepest overlap of two disks over the run (present with particles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_overlap: Option<ContactOverlap>,
    /// The simulated time this run was resumed at from a checkpoint (`--resume`); the
    /// frames before it are the checkpointed run's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resumed_at: Option<f64>,
    pub frames: Vec<Frame>,
}

/// The deepest overlap of two disks after any step of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactOverlap {
    /// The largest overlap depth [m].
    pub depth: f64,
    /// The largest overlap as a fraction of the pair's smaller radius.
    pub fraction: f64,
    /// When that fraction was reached [s].
    pub at: f64,
    /// The fraction above which the run warns (`sim::OVERLAP_BOUND`).
    pub bound: f64,
    /// fraction > bound: the contacts let disks sink into each other more than sieving
    /// by geometry allows (stderr said so).
    pub exceeded: bool,
}

impl ContactOverlap {
    /// The line stderr shows when the bound is exceeded.
    pub fn warning(&self) -> String {
        format!(
            "warning: two disks overlapped by {:.3} mm ({:.1} % of the smaller radius, \
             bound {:.0} %) at t = {:.4} s: the contacts are too soft for the load, so a disk \
             may pass a gap narrower than itself (with rapier set solver.rapier_substeps = 8 or \
             raise solver.rapier_contact_frequency; or use contact.model = \"dem\")",
            self.depth * 1e3,
            100.0 * self.fraction,
            100.0 * self.bound,
            self.at
        )
    }
}

impl Summary {
    /// Writes the JSON to a temporary file beside `path`, then renames it into place, so a
    /// reader never sees half a file.
    pub fn write(&self, path: &std::path::Path) -> std::io::Result<()> {
        let tmp = crate::temp_sibling(path);
        let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        serde_json::to_writer(&mut w, self).map_err(std::io::Error::other)?;
        std::io::Write::flush(&mut w)?;
        drop(w);
        std::fs::rename(&tmp, path)
    }
}
