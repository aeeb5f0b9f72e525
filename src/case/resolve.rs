//! From the case file to a validated scene: per-particle values resolved against the
//! `[trapping]` / `[moving]` defaults, every number checked, geometry checked.

use super::schema::*;
use super::CaseError;

/// A fully resolved, validated scene. Everything here is SI, per unit depth.
#[derive(Debug, Clone)]
pub struct Scene {
    pub title: String,
    pub size: [f64; 2],
    pub gravity: [f64; 2],
    pub end_time: f64,
    pub output_interval: f64,
    pub max_dt: f64,
    pub particles: Vec<Particle>,
    pub contact: ContactSpec,
    pub fluid: Option<FluidSpec>,
    pub solver: SolverSpec,
}

/// Eq. 7 parameters of one trapping particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// k [N/m per unit depth]
    pub stiffness: f64,
    /// c [N s/m per unit depth]
    pub damping: f64,
    /// r_0 [m]
    pub rest_length: f64,
}

#[derive(Debug, Clone)]
pub struct Particle {
    pub kind: Kind,
    pub diameter: f64,
    pub density: f64,
    pub center: [f64; 2],
    pub velocity: [f64; 2],
    /// Fixed anchor (trapping particles only).
    pub anchor: Option<[f64; 2]>,
    pub spring: Option<Spring>,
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
}

/// Largest number of output frames a case may ask for (they are all held for the summary).
pub const MAX_FRAMES: f64 = 1.0e6;

/// Default upper bound of the time step when nothing else limits it [s]
/// (docs/validation.md, oscillator convergence table).
pub const DEFAULT_MAX_DT: f64 = 1.0e-3;

fn positive(key: &str, v: f64) -> Result<f64, CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CaseError::invalid(
            key,
            format!("must be a finite number > 0 (got {v})"),
        ))
    }
}

fn non_negative(key: &str, v: f64) -> Result<f64, CaseError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(CaseError::invalid(
            key,
            format!("must be a finite number >= 0 (got {v})"),
        ))
    }
}

fn finite2(key: &str, v: [f64; 2]) -> Result<[f64; 2], CaseError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(CaseError::invalid(
            key,
            format!("must be two finite numbers (got {v:?})"),
        ))
    }
}

pub fn resolve(file: &CaseFile) -> Result<Scene, CaseError> {
    let size = finite2("domain.size", file.domain.size)?;
    positive("domain.size[0]", size[0])?;
    positive("domain.size[1]", size[1])?;
    let gravity = finite2("domain.gravity", file.domain.gravity)?;
    let end_time = positive("time.end", file.time.end)?;
    let output_interval = positive("time.output_interval", file.time.output_interval)?;
    // Every frame is kept in memory for the summary: bound their number.
    if end_time / output_interval > MAX_FRAMES {
        return Err(CaseError::invalid(
            "time.output_interval",
            format!(
                "gives {:.3e} frames; at most {MAX_FRAMES:.0e} are allowed, i.e. output_interval >= {:.3e} s for end = {end_time} s",
                end_time / output_interval,
                end_time / MAX_FRAMES
            ),
        ));
    }
    let max_dt = match file.time.max_dt {
        Some(v) => positive("time.max_dt", v)?,
        None => DEFAULT_MAX_DT,
    };
    if !(0.0..=1.0).contains(&file.contact.restitution) {
        return Err(CaseError::invalid(
            "contact.restitution",
            format!("must lie in [0, 1] (got {})", file.contact.restitution),
        ));
    }
    non_negative("contact.friction", file.contact.friction)?;
    if let Some(k) = file.contact.stiffness {
        positive("contact.stiffness", k)?;
    }
    if !(1..=64).contains(&file.solver.rapier_substeps) {
        return Err(CaseError::invalid(
            "solver.rapier_substeps",
            format!(
                "must be an integer in 1..=64 (got {})",
                file.solver.rapier_substeps
            ),
        ));
    }
    for (table, defaults) in [("trapping", &file.trapping), ("moving", &file.moving)] {
        check_defaults(table, defaults)?;
    }
    let moving_only_keys = |d: &KindDefaults| {
        [
            ("stiffness", d.stiffness.is_some()),
            ("damping_ratio", d.damping_ratio.is_some()),
            ("damping", d.damping.is_some()),
            ("rest_length", d.rest_length.is_some()),
        ]
    };
    for (key, given) in moving_only_keys(&file.moving) {
        if given {
            return Err(CaseError::invalid(
                &format!("moving.{key}"),
                "applies to trapping particles only; valid keys of [moving]: diameter, density"
                    .into(),
            ));
        }
    }

    let mut particles = Vec::with_capacity(file.particles.len());
    for (i, p) in file.particles.iter().enumerate() {
        particles.push(resolve_particle(i, p, file)?);
    }
    check_geometry(size, &particles)?;
    if file.solver.spring == SpringIntegrator::Exact {
        check_rk4_substeps(&particles, max_dt)?;
    }

    if let Some(fluid) = &file.fluid {
        check_fluid(fluid, size)?;
    }

    Ok(Scene {
        title: file.title.clone().unwrap_or_default(),
        size,
        gravity,
        end_time,
        output_interval,
        max_dt,
        particles,
        contact: file.contact.clone(),
        fluid: file.fluid.clone(),
        solver: file.solver.clone(),
    })
}

fn check_defaults(table: &str, d: &KindDefaults) -> Result<(), CaseError> {
    let key = |k: &str| format!("{table}.{k}");
    if let Some(v) = d.diameter {
        positive(&key("diameter"), v)?;
    }
    if let Some(v) = d.density {
        positive(&key("density"), v)?;
    }
    if let Some(v) = d.stiffness {
        positive(&key("stiffness"), v)?;
    }
    if let Some(v) = d.damping_ratio {
        non_negative(&key("damping_ratio"), v)?;
    }
    if let Some(v) = d.damping {
        non_negative(&key("damping"), v)?;
    }
    if let Some(v) = d.rest_length {
        non_negative(&key("rest_length"), v)?;
    }
    if d.damping.is_some() && d.damping_ratio.is_some() {
        return Err(CaseError::invalid(
            &key("damping"),
            format!("give either {table}.damping (c) or {table}.damping_ratio (zeta), not both"),
        ));
    }
    Ok(())
}

fn resolve_particle(i: usize, p: &ParticleSpec, file: &CaseFile) -> Result<Particle, CaseError> {
    let key = |k: &str| format!("particles[{i}].{k}");
    let defaults = match p.kind {
        Kind::Trapping => &file.trapping,
        Kind::Moving => &file.moving,
    };
    let table = p.kind.name();
    let required = |own: Option<f64>, def: Option<f64>, name: &str| -> Result<f64, CaseError> {
        match own.or(def) {
            Some(v) => positive(&key(name), v),
            None => Err(CaseError::invalid(
                &key(name),
                format!("missing: give `{name}` in this particle or in [{table}]"),
            )),
        }
    };
    let diameter = required(p.diameter, defaults.diameter, "diameter")?;
    let density = required(p.density, defaults.density, "density")?;
    let mass = density * std::f64::consts::PI * diameter * diameter / 4.0;
    if !(mass.is_finite() && mass > 0.0) {
        return Err(CaseError::invalid(
            &key("diameter"),
            format!(
                "with density {density} kg/m^3 gives the mass per unit depth {mass} kg/m; \
                 diameter and density must give a finite mass > 0"
            ),
        ));
    }
    let center = finite2(&key("center"), p.center)?;
    let velocity = finite2(&key("velocity"), p.velocity.unwrap_or([0.0, 0.0]))?;

    let (anchor, spring) = match p.kind {
        Kind::Moving => {
            for (name, given) in [
                ("anchor", p.anchor.is_some()),
                ("stiffness", p.stiffness.is_some()),
                ("damping_ratio", p.damping_ratio.is_some()),
                ("damping", p.damping.is_some()),
                ("rest_length", p.rest_length.is_some()),
            ] {
                if given {
                    return Err(CaseError::invalid(
                        &key(name),
                        "applies to trapping particles only (this one has kind = \"moving\")"
                            .into(),
                    ));
                }
            }
            (None, None)
        }
        Kind::Trapping => {
            let anchor = finite2(&key("anchor"), p.anchor.unwrap_or(center))?;
            let stiffness = required(p.stiffness, defaults.stiffness, "stiffness")?;
            if p.damping.is_some() && p.damping_ratio.is_some() {
                return Err(CaseError::invalid(
                    &key("damping"),
                    "give either damping (c) or damping_ratio (zeta), not both".into(),
                ));
            }
            // A particle-level value of either form overrides both forms of the default.
            let (own_c, own_zeta) = (p.damping, p.damping_ratio);
            let (c, zeta) = if own_c.is_some() || own_zeta.is_some() {
                (own_c, own_zeta)
            } else {
                (defaults.damping, defaults.damping_ratio)
            };
            let damping = match (c, zeta) {
                (Some(c), _) => non_negative(&key("damping"), c)?,
                (None, Some(z)) => {
                    2.0 * non_negative(&key("damping_ratio"), z)? * (stiffness * mass).sqrt()
                }
                (None, None) => 0.0,
            };
            if !damping.is_finite() {
                return Err(CaseError::invalid(
                    &key("damping_ratio"),
                    format!("gives a damping c = 2 zeta sqrt(k m) that is not finite ({damping}); give smaller values"),
                ));
            }
            let rest_length = non_negative(
                &key("rest_length"),
                p.rest_length.or(defaults.rest_length).unwrap_or(0.0),
            )?;
            (
                Some(anchor),
                Some(Spring {
                    stiffness,
                    damping,
                    rest_length,
                }),
            )
        }
    };
    Ok(Particle {
        kind: p.kind,
        diameter,
        density,
        center,
        velocity,
        anchor,
        spring,
    })
}

/// A particle so light or a spring so stiff that one step of `max_dt` would need more RK4
/// substeps than the integrator takes: say so now rather than go unstable later.
fn check_rk4_substeps(particles: &[Particle], max_dt: f64) -> Result<(), CaseError> {
    use crate::bodies::spring::{rk4_substeps_needed, MAX_RK4_SUBSTEPS};
    for (i, p) in particles.iter().enumerate() {
        let Some(s) = &p.spring else { continue };
        let needed = rk4_substeps_needed(s, p.mass(), max_dt);
        if !(needed <= MAX_RK4_SUBSTEPS as f64) {
            let dt_max = max_dt * MAX_RK4_SUBSTEPS as f64 / needed;
            return Err(CaseError::invalid(
                "time.max_dt",
                format!(
                    "particles[{i}] (k = {:.3e} N/m, c = {:.3e} N s/m, m = {:.3e} kg/m) would need {needed:.3e} RK4 \
                     substeps per step of {max_dt} s, more than {MAX_RK4_SUBSTEPS}: give time.max_dt <= {dt_max:.3e} s, \
                     or a softer spring or heavier particle",
                    s.stiffness,
                    s.damping,
                    p.mass()
                ),
            ));
        }
    }
    Ok(())
}

fn check_geometry(size: [f64; 2], particles: &[Particle]) -> Result<(), CaseError> {
    for (i, p) in particles.iter().enumerate() {
        let r = p.radius();
        let [x, y] = p.center;
        if x - r <= 0.0 || x + r >= size[0] || y - r <= 0.0 || y + r >= size[1] {
            return Err(CaseError::invalid(
                &format!("particles[{i}].center"),
                format!(
                    "the disk (centre [{x}, {y}], radius {r}) must lie strictly inside the box [0, {}] x [0, {}]: \
                     valid centres are {r} < x < {} and {r} < y < {}",
                    size[0],
                    size[1],
                    size[0] - r,
                    size[1] - r
                ),
            ));
        }
        if let Some([ax, ay]) = p.anchor {
            if !(0.0..=size[0]).contains(&ax) || !(0.0..=size[1]).contains(&ay) {
                return Err(CaseError::invalid(
                    &format!("particles[{i}].anchor"),
                    format!(
                        "must lie inside the box [0, {}] x [0, {}] (got [{ax}, {ay}])",
                        size[0], size[1]
                    ),
                ));
            }
        }
    }
    for i in 0..particles.len() {
        for j in 0..i {
            let (a, b) = (&particles[i], &particles[j]);
            let d =
                ((a.center[0] - b.center[0]).powi(2) + (a.center[1] - b.center[1]).powi(2)).sqrt();
            if d < a.radius() + b.radius() {
                return Err(CaseError::invalid(
                    &format!("particles[{i}].center"),
                    format!(
                        "overlaps particles[{j}] at the start (centre distance {d:.6} m < sum of radii {:.6} m)",
                        a.radius() + b.radius()
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn check_fluid(f: &FluidSpec, size: [f64; 2]) -> Result<(), CaseError> {
    let [nx, ny] = f.cells;
    if !(4..=8192).contains(&nx) || !(4..=8192).contains(&ny) {
        return Err(CaseError::invalid(
            "fluid.cells",
            format!("each count must be in 4..=8192 (got [{nx}, {ny}])"),
        ));
    }
    let (hx, hy) = (size[0] / nx as f64, size[1] / ny as f64);
    if ((hx - hy) / hx).abs() > 1e-9 {
        return Err(CaseError::invalid(
            "fluid.cells",
            format!(
                "cells must be square: size[0]/nx = {hx} but size[1]/ny = {hy}; e.g. cells = [{nx}, {}]",
                (size[1] / hx).round()
            ),
        ));
    }
    if let Some(cfl) = f.cfl {
        if !(cfl.is_finite() && cfl > 0.0 && cfl <= 0.5) {
            return Err(CaseError::invalid(
                "fluid.cfl",
                format!(
                    "must lie in (0, 0.5]: the split geometric VOF stays bounded only for a CFL number of at most 1/2 (got {cfl})"
                ),
            ));
        }
    }
    positive("fluid.liquid.density", f.liquid.density)?;
    positive("fluid.gas.density", f.gas.density)?;
    non_negative("fluid.liquid.viscosity", f.liquid.viscosity)?;
    non_negative("fluid.gas.viscosity", f.gas.viscosity)?;
    if let Some(t) = f.pressure_tolerance {
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            return Err(CaseError::invalid(
                "fluid.pressure_tolerance",
                format!("must lie in (0, 1) (got {t})"),
            ));
        }
    }
    for (i, b) in f.liquid_boxes.iter().enumerate() {
        let key = format!("fluid.liquid_boxes[{i}]");
        finite2(&format!("{key}.min"), b.min)?;
        finite2(&format!("{key}.max"), b.max)?;
        if b.max[0] <= b.min[0] || b.max[1] <= b.min[1] {
            return Err(CaseError::invalid(
                &key,
                format!(
                    "needs max > min in x and y (got min {:?}, max {:?})",
                    b.min, b.max
                ),
            ));
        }
    }
    Ok(())
}
