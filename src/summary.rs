//! The summary JSON (`--summary FILE`): what was run, and one frame per output interval.
//! Field names are a contract with users' scripts: add, never rename.

use serde::Serialize;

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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LeftBySide {
    pub bottom: usize,
    pub top: usize,
    pub left: usize,
    pub right: usize,
}

/// One particle in one frame: only the particles in the run at that time appear.
#[derive(Debug, Clone, Copy, Serialize)]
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

#[derive(Debug, Clone, Serialize)]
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
    pub frames: Vec<Frame>,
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
