//! From the case file to a validated scene: per-particle values resolved against the
//! `[trapping]` / `[moving]` defaults, every number checked, geometry checked.

use super::schema::{self, CaseFile, FluidSpec, KindDefaults, ParticleSpec};
use super::{positive, CaseError};
use crate::scene::{
    ContactModel, ContactParams, DemParams, FluidParams, InflowProfile, Kind, Particle, Phase,
    RapierParams, Rect, Scene, Side, SideCondition, Spring, SpringIntegrator, Tether, Walls,
};

/// Largest number of output frames a case may ask for (they are all held for the summary).
pub const MAX_FRAMES: f64 = 1.0e6;

/// Default upper bound of the time step when nothing else limits it [s]
/// (docs/validation.md, oscillator convergence table).
pub const DEFAULT_MAX_DT: f64 = 1.0e-3;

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
    let kr = file.contact.stiffness_ratio;
    if !(kr.is_finite() && kr > 0.0 && kr <= 1.0) {
        return Err(CaseError::invalid(
            "contact.stiffness_ratio",
            format!("must lie in (0, 1] (k_t/k_n; 1/3 for equal periods of a disk; got {kr})"),
        ));
    }
    let eps = file.contact.max_overlap;
    if !(eps.is_finite() && eps > 0.0 && eps <= 0.5) {
        return Err(CaseError::invalid(
            "contact.max_overlap",
            format!("must lie in (0, 0.5] (a fraction of the diameter; got {eps})"),
        ));
    }
    if let Some(v) = file.contact.impact_speed {
        positive("contact.impact_speed", v)?;
    }
    let n = file.contact.steps_per_contact;
    if !(n.is_finite() && (10.0..=10_000.0).contains(&n)) {
        return Err(CaseError::invalid(
            "contact.steps_per_contact",
            format!("must lie in [10, 10000] (t_c / h of the DEM; got {n})"),
        ));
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
    if let Some(f) = file.solver.rapier_contact_frequency {
        positive("solver.rapier_contact_frequency", f)?;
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
            ("initial_sag", d.initial_sag.is_some()),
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
    if file.solver.spring == schema::SpringIntegrator::Exact {
        check_rk4_substeps(&particles, max_dt)?;
    }

    let fluid = match &file.fluid {
        Some(f) => Some(resolve_fluid(f, size, max_dt)?),
        None => None,
    };
    let feeds = super::feeds::resolve_feeds(file, size, end_time)?;
    let filter = super::feeds::resolve_filter(file.filter.as_ref(), size, &particles, &feeds)?;
    let c = &file.contact;
    // The defaults of either contact model are set by every disk the run can hold, fed
    // ones too.
    let every_disk = || {
        let mut all = particles.clone();
        all.extend(super::feeds::extreme_particles(&feeds));
        all
    };
    let model = match c.model {
        schema::ContactModel::Rapier => ContactModel::Rapier(RapierParams {
            spring: match file.solver.spring {
                schema::SpringIntegrator::Exact => SpringIntegrator::Exact,
                schema::SpringIntegrator::RapierJoint => SpringIntegrator::RapierJoint,
            },
            substeps: file.solver.rapier_substeps,
            contact_frequency: match file.solver.rapier_contact_frequency {
                Some(f) => f,
                None => {
                    let all = every_disk();
                    let lightest = all
                        .iter()
                        .map(|p| p.density * std::f64::consts::FRAC_PI_4 * p.diameter.powi(2))
                        .fold(f64::INFINITY, f64::min);
                    crate::contact::rapier::contact_frequency_for_load(
                        reference_load(size, gravity, fluid.as_ref(), &all),
                        lightest,
                    )
                }
            },
        }),
        schema::ContactModel::Dem => {
            ContactModel::Dem(resolve_dem(c, size, gravity, max_dt, &every_disk())?)
        }
    };
    Ok(Scene {
        rim_momentum: file.solver.rim_momentum,
        title: file.title.clone().unwrap_or_default(),
        size,
        gravity,
        end_time,
        output_interval,
        max_dt,
        particles,
        contact: ContactParams {
            restitution: c.restitution,
            friction: c.friction,
            model,
        },
        fluid,
        summary_particles: file.summary.particles.unwrap_or(feeds.is_empty()),
        feeds,
        filter,
    })
}

/// The pressure that can press a disk into a gap [Pa]: the deepest hydrostatic head the
/// box holds along g, in the densest of liquid and particles (a filter cannot lose more
/// than the head upstream of it; a pile weighs at most its solid's head), plus the
/// inflow's dynamic pressure ρ_l U².
fn reference_load(
    size: [f64; 2],
    g: [f64; 2],
    fluid: Option<&FluidParams>,
    particles: &[Particle],
) -> f64 {
    let g_norm = g[0].hypot(g[1]);
    let head = if g_norm > 0.0 {
        height_along(size, g, g_norm)
    } else {
        0.0
    };
    let densest_solid = particles.iter().map(|p| p.density).fold(0.0, f64::max);
    let (liquid, inflow) = match fluid {
        Some(f) => {
            let fastest = f
                .boundaries
                .iter()
                .map(|b| match b {
                    SideCondition::Inflow {
                        velocity, profile, ..
                    } => velocity.abs() * profile.peak(),
                    _ => 0.0,
                })
                .fold(0.0, f64::max);
            (f.liquid.density, fastest)
        }
        None => (0.0, 0.0),
    };
    liquid.max(densest_solid) * g_norm * head + liquid * inflow * inflow
}

/// The box's extent along g [m], g of norm `g_norm` > 0: the deepest head it holds, the
/// longest free fall across it.
fn height_along(size: [f64; 2], g: [f64; 2], g_norm: f64) -> f64 {
    (g[0].abs() * size[0] + g[1].abs() * size[1]) / g_norm
}

/// Most DEM sub-steps allowed per time step (`time.max_dt`).
pub const MAX_DEM_SUBSTEPS: f64 = 1.0e6;

/// The reference impact speed V of the DEM's default-stiffness rule (`contact::dem`,
/// "Default stiffness"): `contact.impact_speed`, or the largest of free fall across the
/// box along g, the initial speeds and the trapping springs' release speeds (≥ 0.1 m/s).
fn dem_reference_speed(
    c: &schema::ContactSpec,
    size: [f64; 2],
    g: [f64; 2],
    particles: &[Particle],
) -> f64 {
    if let Some(v) = c.impact_speed {
        return v;
    }
    let gn = (g[0] * g[0] + g[1] * g[1]).sqrt();
    let mut v: f64 = 0.1;
    if gn > 0.0 {
        let fall = height_along(size, g, gn);
        v = v.max((2.0 * gn * fall).sqrt());
    }
    for p in particles {
        v = v.max((p.velocity[0].powi(2) + p.velocity[1].powi(2)).sqrt());
        if let Some(t) = p.tether {
            let (a, s) = (t.anchor, t.spring);
            let r = ((p.center[0] - a[0]).powi(2) + (p.center[1] - a[1]).powi(2)).sqrt();
            v = v.max((s.stiffness / p.mass()).sqrt() * (r - s.rest_length).abs());
        }
    }
    v
}

/// The DEM's parameters: k_n = max_i m_i (V/(ε d_i))² or `contact.stiffness`, and the
/// sub-step of the lightest pair; both must be finite and the sub-steps per step bounded.
fn resolve_dem(
    c: &schema::ContactSpec,
    size: [f64; 2],
    gravity: [f64; 2],
    max_dt: f64,
    particles: &[Particle],
) -> Result<DemParams, CaseError> {
    use crate::contact::dem::{sub_step, zeta_from_restitution};
    let kn = match c.stiffness {
        Some(k) => k,
        None => {
            let v = dem_reference_speed(c, size, gravity, particles);
            let eps = c.max_overlap;
            particles
                .iter()
                .map(|p| p.mass() * (v / (eps * p.diameter)).powi(2))
                .fold(0.0, f64::max)
        }
    };
    let zeta = zeta_from_restitution(c.restitution);
    let m_min = particles
        .iter()
        .map(|p| p.mass())
        .fold(f64::INFINITY, f64::min);
    let p = DemParams {
        kn,
        kt: c.stiffness_ratio * kn,
        restitution: c.restitution,
        zeta,
        friction: c.friction,
        no_tension: c.no_tension,
        steps_per_contact: c.steps_per_contact,
        h_max: sub_step(kn, zeta, m_min, c.steps_per_contact),
    };
    if particles.is_empty() {
        return Ok(p);
    }
    let key = if c.stiffness.is_some() {
        "contact.stiffness"
    } else {
        "contact.impact_speed"
    };
    if !(p.kn.is_finite() && p.kn > 0.0 && p.h_max.is_finite() && p.h_max > 0.0) {
        return Err(CaseError::invalid(
            key,
            format!(
                "gives the DEM normal stiffness k_n = {:e} N/m and sub-step {:e} s; both must be finite and > 0",
                p.kn, p.h_max
            ),
        ));
    }
    let n = max_dt / p.h_max;
    if n > MAX_DEM_SUBSTEPS {
        return Err(CaseError::invalid(
            key,
            format!(
                "gives k_n = {:.3e} N/m and a DEM sub-step of {:.3e} s: {n:.3e} sub-steps per time step of {} s, \
                 more than {MAX_DEM_SUBSTEPS:.0e}; give a smaller contact.stiffness (or impact_speed), \
                 fewer contact.steps_per_contact, or a smaller time.max_dt",
                p.kn, p.h_max, max_dt
            ),
        ));
    }
    Ok(p)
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
        schema::Kind::Trapping => &file.trapping,
        schema::Kind::Moving => &file.moving,
    };
    let table = Kind::from(p.kind).name();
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
    let mut center = finite2(&key("center"), p.center)?;
    let velocity = finite2(&key("velocity"), p.velocity.unwrap_or([0.0, 0.0]))?;

    let tether = match p.kind {
        schema::Kind::Moving => {
            for (name, given) in [
                ("anchor", p.anchor.is_some()),
                ("stiffness", p.stiffness.is_some()),
                ("damping_ratio", p.damping_ratio.is_some()),
                ("damping", p.damping.is_some()),
                ("rest_length", p.rest_length.is_some()),
                ("initial_sag", p.initial_sag.is_some()),
            ] {
                if given {
                    return Err(CaseError::invalid(
                        &key(name),
                        "applies to trapping particles only (this one has kind = \"moving\")"
                            .into(),
                    ));
                }
            }
            None
        }
        schema::Kind::Trapping => {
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
            if p.initial_sag.or(defaults.initial_sag).unwrap_or(false) {
                // k (r − r_0) = m |g| along g: the static equilibrium under gravity
                let [gx, gy] = file.domain.gravity;
                let gmag = (gx * gx + gy * gy).sqrt();
                if gmag > 0.0 {
                    let r = rest_length + mass * gmag / stiffness;
                    center = [anchor[0] + r * gx / gmag, anchor[1] + r * gy / gmag];
                }
            }
            Some(Tether {
                anchor,
                spring: Spring {
                    stiffness,
                    damping,
                    rest_length,
                },
            })
        }
    };
    Ok(Particle {
        kind: p.kind.into(),
        diameter,
        density,
        center,
        velocity,
        tether,
    })
}

/// A particle so light or a spring so stiff that one step of `max_dt` would need more RK4
/// substeps than the integrator takes: say so now rather than go unstable later.
fn check_rk4_substeps(particles: &[Particle], max_dt: f64) -> Result<(), CaseError> {
    use crate::particles::spring::{rk4_substeps_needed, MAX_RK4_SUBSTEPS};
    for (i, p) in particles.iter().enumerate() {
        let Some(Tether { spring: s, .. }) = &p.tether else {
            continue;
        };
        let needed = rk4_substeps_needed(s, p.mass(), max_dt);
        if needed.is_nan() || needed > MAX_RK4_SUBSTEPS as f64 {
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
        if let Some([ax, ay]) = p.anchor() {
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

/// Default CFL number (docs/performance.md: the cheapest setting meeting the dam-break
/// accuracy targets).
pub const DEFAULT_CFL: f64 = 0.5;
/// Default relative tolerance of the pressure solve (docs/performance.md).
pub const DEFAULT_PRESSURE_TOLERANCE: f64 = 3e-8;
/// Default with an open or inflow side: the solve's residual divergence moves liquid
/// through Weymouth & Yue's dilatation term every step, and liquid flowing through the box
/// for many steps must still balance in − out to 1e-10 of what passed (docs/validation.md,
/// "Open boundaries": 2.6e-10 at 3e-8, 2.4e-12 at 1e-9, for 12 % more run time).
pub const DEFAULT_OPEN_PRESSURE_TOLERANCE: f64 = 1e-9;

/// The four sides, in [`Side`] order; an inflow must not need a step below `max_dt` on its
/// own (its CFL number `velocity · max_dt / h` at most `cfl`).
fn resolve_boundaries(
    b: &schema::BoundariesSpec,
    size: [f64; 2],
    h: f64,
    cfl: f64,
    max_dt: f64,
) -> Result<[SideCondition; 4], CaseError> {
    let mut out = [SideCondition::Wall; 4];
    for side in Side::ALL {
        let spec = match side {
            Side::Bottom => &b.bottom,
            Side::Top => &b.top,
            Side::Left => &b.left,
            Side::Right => &b.right,
        };
        let Some(s) = spec else { continue };
        let key = |k: &str| format!("fluid.boundaries.{}.{k}", side.name());
        let length = match side {
            Side::Bottom | Side::Top => size[0],
            Side::Left | Side::Right => size[1],
        };
        let refuse = |k: &str, kind: &str, takes: &str| {
            Err(CaseError::invalid(
                &key(k),
                format!("a side of kind \"{kind}\" takes no `{k}` ({takes})"),
            ))
        };
        out[side as usize] = match s.kind {
            schema::SideKind::Wall => {
                for (k, given) in [
                    ("velocity", s.velocity.is_some()),
                    ("span", s.span.is_some()),
                    ("profile", s.profile.is_some()),
                    ("level", s.level.is_some()),
                ] {
                    if given {
                        return refuse(k, "wall", "a wall takes only `kind`");
                    }
                }
                SideCondition::Wall
            }
            schema::SideKind::Inflow => {
                if s.level.is_some() {
                    return refuse(
                        "level",
                        "inflow",
                        "an inflow takes `velocity`, `span` and `profile`",
                    );
                }
                let profile = match s.profile {
                    None | Some(schema::InflowProfile::Uniform) => InflowProfile::Uniform,
                    Some(schema::InflowProfile::Parabolic) => InflowProfile::Parabolic,
                };
                let Some(velocity) = s.velocity else {
                    return Err(CaseError::invalid(
                        &key("velocity"),
                        "missing: an inflow needs its speed into the box [m/s], a finite number > 0".into(),
                    ));
                };
                positive(&key("velocity"), velocity)?;
                // the profile's peak is what the CFL limit sees
                let largest = cfl * h / max_dt / profile.peak();
                if velocity > largest {
                    let peak = velocity * profile.peak();
                    return Err(CaseError::invalid(
                        &key("velocity"),
                        format!(
                            "{velocity} m/s (peak {peak} m/s) alone breaks the CFL limit at time.max_dt = {max_dt} s \
                             (cells of {h:.4e} m, fluid.cfl = {cfl}): give at most {largest:.4e} m/s, \
                             or time.max_dt <= {:.4e} s",
                            cfl * h / peak
                        ),
                    ));
                }
                let span = s.span.unwrap_or([0.0, length]);
                let span = finite2(&key("span"), span)?;
                if !(0.0 <= span[0] && span[0] < span[1] && span[1] <= length) {
                    return Err(CaseError::invalid(
                        &key("span"),
                        format!(
                            "must be [from, to] with 0 <= from < to <= {length} m (the side's length), got {span:?}"
                        ),
                    ));
                }
                if span[1] - span[0] < h {
                    return Err(CaseError::invalid(
                        &key("span"),
                        format!(
                            "{span:?} is narrower than one cell ({h:.4e} m): no face would let liquid in"
                        ),
                    ));
                }
                SideCondition::Inflow {
                    velocity,
                    span,
                    profile,
                }
            }
            schema::SideKind::Open => {
                for (k, given) in [
                    ("velocity", s.velocity.is_some()),
                    ("span", s.span.is_some()),
                    ("profile", s.profile.is_some()),
                ] {
                    if given {
                        return refuse(
                            k,
                            "open",
                            "an open side takes only `level`, on the left or right",
                        );
                    }
                }
                match s.level {
                    None => SideCondition::Open,
                    Some(level) => {
                        if matches!(side, Side::Bottom | Side::Top) {
                            return Err(CaseError::invalid(
                                &key("level"),
                                "a reservoir level applies to the left or right side only".into(),
                            ));
                        }
                        if !(level.is_finite() && level > 0.0 && level < size[1]) {
                            return Err(CaseError::invalid(
                                &key("level"),
                                format!(
                                    "must lie in (0, {}) m, inside the box's height (got {level})",
                                    size[1]
                                ),
                            ));
                        }
                        SideCondition::Reservoir { level }
                    }
                }
            }
        };
    }
    let inflow = Side::ALL
        .into_iter()
        .find(|s| matches!(out[*s as usize], SideCondition::Inflow { .. }));
    if let Some(side) = inflow {
        if !out.iter().any(SideCondition::is_open) {
            return Err(CaseError::invalid(
                &format!("fluid.boundaries.{}", side.name()),
                "an inflow needs an open side for the liquid to leave by (the flow is incompressible): \
                 give another side kind = \"open\""
                    .into(),
            ));
        }
    }
    Ok(out)
}

fn resolve_fluid(f: &FluidSpec, size: [f64; 2], max_dt: f64) -> Result<FluidParams, CaseError> {
    let [nx, ny] = f.cells;
    if !(4..=8192).contains(&nx) || !(4..=8192).contains(&ny) {
        return Err(CaseError::invalid(
            "fluid.cells",
            format!("each count must be in 4..=8192 (got [{nx}, {ny}])"),
        ));
    }
    let (hx, hy) = (size[0] / nx as f64, size[1] / ny as f64);
    let square = |nx: f64, ny: f64| ((size[0] / nx - size[1] / ny) * nx / size[0]).abs() <= 1e-9;
    if !square(nx as f64, ny as f64) {
        // the nearest counts that keep one side's and make the cells square, if any is whole
        let keep_ny = (size[0] / hy).round();
        let keep_nx = (size[1] / hx).round();
        let hint = if keep_ny >= 1.0 && square(keep_ny, ny as f64) {
            format!("; e.g. cells = [{keep_ny}, {ny}]")
        } else if keep_nx >= 1.0 && square(nx as f64, keep_nx) {
            format!("; e.g. cells = [{nx}, {keep_nx}]")
        } else {
            format!("; nx/ny must be size[0]/size[1] = {}", size[0] / size[1])
        };
        return Err(CaseError::invalid(
            "fluid.cells",
            format!("cells must be square: size[0]/nx = {hx} but size[1]/ny = {hy}{hint}"),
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
    let mut liquid_boxes = Vec::with_capacity(f.liquid_boxes.len());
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
        liquid_boxes.push(Rect {
            min: b.min,
            max: b.max,
        });
    }
    let walls = |w: schema::Walls| match w {
        schema::Walls::FreeSlip => Walls::FreeSlip,
        schema::Walls::NoSlip => Walls::NoSlip,
    };
    let particle_surfaces = walls(f.particle_surfaces.unwrap_or(schema::Walls::NoSlip));
    if particle_surfaces == Walls::FreeSlip && (f.liquid.viscosity > 0.0 || f.gas.viscosity > 0.0) {
        return Err(CaseError::invalid(
            "fluid.particle_surfaces",
            format!(
                "\"free-slip\" is the inviscid (Euler) condition: it needs liquid.viscosity = gas.viscosity = 0 (got {} and {} Pa s); a viscous fluid takes \"no-slip\"",
                f.liquid.viscosity, f.gas.viscosity
            ),
        ));
    }
    let cfl = f.cfl.unwrap_or(DEFAULT_CFL);
    let boundaries = resolve_boundaries(&f.boundaries, size, hx, cfl, max_dt)?;
    let phase = |p: &schema::PhaseSpec| Phase {
        density: p.density,
        viscosity: p.viscosity,
    };
    Ok(FluidParams {
        cells: f.cells,
        walls: walls(f.walls),
        particle_surfaces,
        cfl,
        liquid: phase(&f.liquid),
        gas: phase(&f.gas),
        liquid_boxes,
        pressure_tolerance: f.pressure_tolerance.unwrap_or(
            if boundaries.iter().all(|b| *b == SideCondition::Wall) {
                DEFAULT_PRESSURE_TOLERANCE
            } else {
                DEFAULT_OPEN_PRESSURE_TOLERANCE
            },
        ),
        boundaries,
    })
}
