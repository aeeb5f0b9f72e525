//! How much memory a run needs, and how much this machine lets it have: a grid too large
//! is refused before anything is allocated, with both numbers and the largest grid that
//! would fit, instead of aborting on an allocation failure.

use crate::scene::{Scene, Walls};

/// Bytes the solver keeps per grid cell (the fields, the VOF's and the momentum advection's
/// work arrays, the multigrid levels, the recorder's buffers), measured as the growth of
/// the address space a run needs from 512² to 1024² cells, 362 (its resident set grows by
/// 330; docs/performance.md, "Memory").
pub const BYTES_PER_CELL: f64 = 365.0;
/// More per cell with a viscous phase (μ, and the two viscous increments).
pub const VISCOUS_BYTES_PER_CELL: f64 = 24.0;
/// More per cell with particles: the u- and v-faces' solid fractions, the cells' liquid and
/// carried fluid part, the settling's marks (fluid/displace.rs): 8 + 8 + 8 + 8 + 4 bytes.
pub const SOLID_BYTES_PER_CELL: f64 = 36.0;
/// More per cell with free-slip particles (`fluid.particle_surfaces`): the fluid's own
/// face velocities, the advection's fluid masses between and after the sweeps, the VOF's
/// fluid-part fluxes and its mid-sweep ψ and 1 − α, 8 bytes each (counted, not measured).
pub const FREE_SLIP_BYTES_PER_CELL: f64 = 64.0;
/// The program, its threads' stacks and arenas, rapier and the recording's chunk buffers,
/// whatever the grid [bytes] (the same measurement: 140 MB of address space).
pub const BASE_BYTES: f64 = 150.0e6;
/// Per particle: its rapier body and collider, or the DEM's contact lists, and the store.
pub const BYTES_PER_PARTICLE: f64 = 4096.0;

/// The estimate for `scene` [bytes].
pub fn estimate(scene: &Scene) -> f64 {
    let fluid = scene.fluid.as_ref().map_or(0.0, |f| {
        let cells = f.cells[0] as f64 * f.cells[1] as f64;
        let viscous = f.liquid.viscosity > 0.0 || f.gas.viscosity > 0.0;
        let solids = !scene.particles.is_empty() || !scene.feeds.is_empty();
        cells
            * (BYTES_PER_CELL
                + if viscous { VISCOUS_BYTES_PER_CELL } else { 0.0 }
                + if solids { SOLID_BYTES_PER_CELL } else { 0.0 }
                + if solids && f.particle_surfaces == Walls::FreeSlip {
                    FREE_SLIP_BYTES_PER_CELL
                } else {
                    0.0
                })
    });
    // every particle the run can hold: the case file's and all that the feeds draw
    let fed: u64 = scene.feeds.iter().map(|f| f.due(f.stop)).sum();
    BASE_BYTES + fluid + (scene.particles.len() as f64 + fed as f64) * BYTES_PER_PARTICLE
}

/// The smallest of what the machine has available, the cgroup's limit and the address
/// space limit (`ulimit -v`), with where it comes from; `None` when none can be read.
pub fn limit() -> Option<(f64, &'static str)> {
    let read = |p: &str| std::fs::read_to_string(p).ok();
    let mut best: Option<(f64, &'static str)> = None;
    let mut take = |bytes: f64, from: &'static str| {
        if bytes.is_finite() && bytes > 0.0 && best.is_none_or(|(b, _)| bytes < b) {
            best = Some((bytes, from));
        }
    };
    if let Some(kb) = read("/proc/meminfo").and_then(|m| field_kb(&m, "MemAvailable:")) {
        take(kb * 1024.0, "available memory (/proc/meminfo)");
    }
    for (path, from) in [
        ("/sys/fs/cgroup/memory.max", "the cgroup's memory.max"),
        (
            "/sys/fs/cgroup/memory/memory.limit_in_bytes",
            "the cgroup's memory.limit_in_bytes",
        ),
    ] {
        if let Some(b) = read(path).and_then(|s| s.trim().parse::<f64>().ok()) {
            take(b, from);
        }
    }
    if let Some(b) = read("/proc/self/limits").and_then(|l| address_space(&l)) {
        take(b, "the address space limit (ulimit -v)");
    }
    best
}

fn field_kb(meminfo: &str, name: &str) -> Option<f64> {
    let line = meminfo.lines().find(|l| l.starts_with(name))?;
    line[name.len()..].split_whitespace().next()?.parse().ok()
}

/// The soft "Max address space" of /proc/self/limits, in bytes (`unlimited`: none).
fn address_space(limits: &str) -> Option<f64> {
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    line["Max address space".len()..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// An error message when `scene` needs more than `limit` bytes: both numbers, and the
/// largest grid of the same shape that would fit.
pub fn check(scene: &Scene, limit: Option<(f64, &str)>) -> Result<(), String> {
    let (Some((limit, from)), Some(f)) = (limit, scene.fluid.as_ref()) else {
        return Ok(());
    };
    let need = estimate(scene);
    if need <= limit {
        return Ok(());
    }
    let per_cell = (need
        - estimate(&Scene {
            fluid: None,
            ..scene.clone()
        }))
        / (f.cells[0] as f64 * f.cells[1] as f64);
    let room = (limit - (need - per_cell * f.cells[0] as f64 * f.cells[1] as f64)).max(0.0);
    // the same shape with square cells: k times the grid's smallest integer shape
    let g = gcd(f.cells[0], f.cells[1]);
    let shape = f.cells.map(|n| n / g);
    let k = (room / per_cell / (shape[0] * shape[1]) as f64)
        .sqrt()
        .floor() as usize;
    let fit = shape.map(|n| n * k);
    Err(format!(
        "fluid.cells: [{}, {}] needs about {:.2} GB ({per_cell:.0} bytes per cell, \
         docs/performance.md \"Memory\"), more than the {:.2} GB of {from}; the largest grid \
         of this shape that fits is [{}, {}]",
        f.cells[0],
        f.cells[1],
        need / 1e9,
        limit / 1e9,
        fit[0],
        fit[1]
    ))
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Refuses to resume a checkpoint of `bytes` that cannot fit: reading it holds the file
/// and the state decoded from it at once, each about the size of the file, with the
/// program's [`BASE_BYTES`] beside them.
pub fn check_resume(bytes: u64, limit: Option<(f64, &str)>) -> Result<(), String> {
    let Some((limit, from)) = limit else {
        return Ok(());
    };
    let need = 2.0 * bytes as f64 + BASE_BYTES;
    if need <= limit {
        return Ok(());
    }
    Err(format!(
        "resuming this {:.2} GB checkpoint needs about {:.2} GB (the file read in and the \
         state decoded from it), more than the {:.2} GB of {from}",
        bytes as f64 / 1e9,
        need / 1e9,
        limit / 1e9
    ))
}
