//! `[[feeds]]`, `[filter]` and `[summary]` resolved: every number checked against the box
//! and the particles (docs/case-format.md, "`[[feeds]]`" and "`[filter]`").

use super::schema::{
    CaseFile, DiameterSpec, DiameterTable, FeedSpec, FilterSpec, SizeBinsSpec, VelocitySpec,
};
use super::{positive, CaseError};
use crate::scene::{Feed, FeedVelocity, Filter, Kind, Particle, Rect, SizeDistribution};

/// Default number of grade-efficiency bins over the fed size range.
pub const DEFAULT_SIZE_BINS: usize = 10;
/// Most bins a filter may ask for.
pub const MAX_SIZE_BINS: usize = 1000;
/// A lognormal feed without `min`/`max` is truncated at median · exp(∓3σ) (99.7 % of it).
pub const LOGNORMAL_SPAN: f64 = 3.0;
/// The pressure drop's bands are this many mean trapping diameters wide.
pub const BAND_DIAMETERS: f64 = 2.0;

fn invalid(key: String, message: String) -> CaseError {
    CaseError::invalid(&key, message)
}

pub fn resolve_feeds(file: &CaseFile, size: [f64; 2], end: f64) -> Result<Vec<Feed>, CaseError> {
    let mut feeds = Vec::with_capacity(file.feeds.len());
    for (i, f) in file.feeds.iter().enumerate() {
        feeds.push(resolve_feed(i, f, file, size, end)?);
    }
    Ok(feeds)
}

fn resolve_feed(
    i: usize,
    f: &FeedSpec,
    file: &CaseFile,
    size: [f64; 2],
    end: f64,
) -> Result<Feed, CaseError> {
    let key = |k: &str| format!("feeds[{i}].{k}");
    let diameter = resolve_diameter(&key("diameter"), &f.diameter)?;
    let largest = diameter.range()[1];
    let (min, max) = (f.region.min, f.region.max);
    let inside = (0..2)
        .all(|a| min[a].is_finite() && max[a].is_finite() && min[a] >= 0.0 && max[a] <= size[a]);
    if !inside || min[0] >= max[0] || min[1] >= max[1] {
        return Err(invalid(
            key("region"),
            format!(
                "must be a box inside [0, {}] x [0, {}] with min < max (got min {min:?}, max {max:?})",
                size[0], size[1]
            ),
        ));
    }
    if max[0] - min[0] <= largest || max[1] - min[1] <= largest {
        return Err(invalid(
            key("region"),
            format!(
                "is {} m x {} m: both sides must exceed the largest fed diameter, {largest} m",
                max[0] - min[0],
                max[1] - min[1]
            ),
        ));
    }
    let rate = positive(&key("rate"), f.rate)?;
    if !(f.start.is_finite() && f.start >= 0.0) {
        return Err(invalid(
            key("start"),
            format!("must be a finite time >= 0 s (got {})", f.start),
        ));
    }
    let stop = f.stop.unwrap_or(end);
    if !(stop.is_finite() && stop > f.start) {
        return Err(invalid(
            key("stop"),
            format!("must be later than start = {} s (got {stop})", f.start),
        ));
    }
    let density = match (f.density, file.moving.density) {
        (Some(d), _) => positive(&key("density"), d)?,
        (None, Some(d)) => d,
        (None, None) => {
            return Err(invalid(
                key("density"),
                "is required (or give moving.density): the fed particles' density [kg/m³]".into(),
            ))
        }
    };
    let velocity = match &f.velocity {
        None => FeedVelocity::Fluid,
        Some(VelocitySpec::Named(s)) if s == "fluid" => FeedVelocity::Fluid,
        Some(VelocitySpec::Named(s)) => {
            return Err(invalid(
                key("velocity"),
                format!("must be \"fluid\" or [vx, vy] in m/s (got \"{s}\")"),
            ))
        }
        Some(VelocitySpec::Given(v)) if v.iter().all(|x| x.is_finite()) => FeedVelocity::Given(*v),
        Some(VelocitySpec::Given(v)) => {
            return Err(invalid(
                key("velocity"),
                format!("must be two finite numbers (got {v:?})"),
            ))
        }
    };
    Ok(Feed {
        region: Rect { min, max },
        rate,
        start: f.start,
        stop,
        diameter,
        density,
        velocity,
        seed: f.seed.unwrap_or(i as u64 + 1),
    })
}

fn resolve_diameter(key: &str, d: &DiameterSpec) -> Result<SizeDistribution, CaseError> {
    let t = match d {
        DiameterSpec::Fixed(v) => return Ok(SizeDistribution::Fixed(positive(key, *v)?)),
        DiameterSpec::Table(t) => t,
    };
    let sub = |k: &str| format!("{key}.{k}");
    let only = |allowed: &[&str], form: &str| -> Result<(), CaseError> {
        let given = [
            ("median", t.median.is_some()),
            ("sigma", t.sigma.is_some()),
            ("min", t.min.is_some()),
            ("max", t.max.is_some()),
            ("sizes", t.sizes.is_some()),
            ("weights", t.weights.is_some()),
        ];
        match given.iter().find(|(k, g)| *g && !allowed.contains(k)) {
            Some((k, _)) => Err(invalid(
                sub(k),
                format!(
                    "does not belong to {form}; its keys: {}",
                    allowed.join(", ")
                ),
            )),
            None => Ok(()),
        }
    };
    let required = |k: &str, v: Option<f64>| -> Result<f64, CaseError> {
        match v {
            Some(v) => positive(&sub(k), v),
            None => Err(invalid(sub(k), "is required".into())),
        }
    };
    match (t.distribution.as_deref(), &t.sizes) {
        (Some("uniform"), _) => {
            only(&["min", "max"], "a uniform distribution")?;
            let (min, max) = (required("min", t.min)?, required("max", t.max)?);
            ordered(&sub("max"), min, max)?;
            Ok(SizeDistribution::Uniform { min, max })
        }
        (Some("lognormal"), _) => {
            only(&["median", "sigma", "min", "max"], "a lognormal distribution")?;
            let median = required("median", t.median)?;
            let sigma = required("sigma", t.sigma)?;
            let min = match t.min {
                Some(v) => positive(&sub("min"), v)?,
                None => median * (-LOGNORMAL_SPAN * sigma).exp(),
            };
            let max = match t.max {
                Some(v) => positive(&sub("max"), v)?,
                None => median * (LOGNORMAL_SPAN * sigma).exp(),
            };
            ordered(&sub("max"), min, max)?;
            Ok(SizeDistribution::LogNormal {
                median,
                sigma,
                min,
                max,
            })
        }
        (None, Some(sizes)) => discrete(key, t, sizes),
        (Some(other), _) => Err(invalid(
            sub("distribution"),
            format!(
                "unknown distribution \"{other}\"; valid: \"lognormal\" (median, sigma), \"uniform\" (min, max), \
                 or no distribution with sizes = [...] and weights = [...]"
            ),
        )),
        (None, None) => Err(invalid(
            key.to_string(),
            "must be a number [m], { distribution = \"lognormal\", median, sigma }, \
             { distribution = \"uniform\", min, max } or { sizes = [...], weights = [...] }"
                .into(),
        )),
    }
}

fn ordered(key: &str, min: f64, max: f64) -> Result<(), CaseError> {
    if min < max {
        Ok(())
    } else {
        Err(CaseError::invalid(
            key,
            format!("must exceed min = {min} m (got {max})"),
        ))
    }
}

fn discrete(key: &str, t: &DiameterTable, sizes: &[f64]) -> Result<SizeDistribution, CaseError> {
    let sub = |k: &str| format!("{key}.{k}");
    if t.median.is_some() || t.sigma.is_some() || t.min.is_some() || t.max.is_some() {
        return Err(invalid(
            key.to_string(),
            "a list of sizes takes only sizes and weights".into(),
        ));
    }
    if sizes.is_empty() {
        return Err(invalid(
            sub("sizes"),
            "must list at least one size [m]".into(),
        ));
    }
    for (k, &d) in sizes.iter().enumerate() {
        positive(&format!("{key}.sizes[{k}]"), d)?;
    }
    let weights = t.weights.clone().unwrap_or_else(|| vec![1.0; sizes.len()]);
    if weights.len() != sizes.len() {
        return Err(invalid(
            sub("weights"),
            format!(
                "must give one weight per size: {} weights for {} sizes",
                weights.len(),
                sizes.len()
            ),
        ));
    }
    for (k, &w) in weights.iter().enumerate() {
        positive(&format!("{key}.weights[{k}]"), w)?;
    }
    Ok(SizeDistribution::Discrete {
        sizes: sizes.to_vec(),
        weights,
    })
}

/// The filter: with a `[filter]` table, or by default when feeds carry particles towards
/// trapping ones.
pub fn resolve_filter(
    spec: Option<&FilterSpec>,
    size: [f64; 2],
    particles: &[Particle],
    feeds: &[Feed],
) -> Result<Option<Filter>, CaseError> {
    let trapping: Vec<&Particle> = particles
        .iter()
        .filter(|p| p.kind == Kind::Trapping)
        .collect();
    let spec = match spec {
        Some(s) => s.clone(),
        None if !feeds.is_empty() && !trapping.is_empty() => FilterSpec::default(),
        None => return Ok(None),
    };
    let face = |sign: f64| {
        trapping
            .iter()
            .map(move |p| p.anchor().unwrap_or(p.center)[0] + sign * p.radius())
    };
    let inlet = face(-1.0).fold(f64::INFINITY, f64::min);
    let outlet = face(1.0).fold(f64::NEG_INFINITY, f64::max);
    let x = match spec.x {
        Some(x) if x.is_finite() && x > 0.0 && x < size[0] => x,
        Some(x) => {
            return Err(CaseError::invalid(
                "filter.x",
                format!("must lie inside the box, 0 < x < {} m (got {x})", size[0]),
            ))
        }
        None if inlet.is_finite() => inlet,
        None => {
            return Err(CaseError::invalid(
                "filter.x",
                "is required when the case has no trapping particles: the filter plane [m]".into(),
            ))
        }
    };
    let (inlet_x, outlet_x) = if inlet.is_finite() {
        (inlet, outlet)
    } else {
        (x, x)
    };
    let band = if trapping.is_empty() {
        let largest = feeds
            .iter()
            .map(|f| f.diameter.range()[1])
            .chain(particles.iter().map(|p| p.diameter))
            .fold(0.0, f64::max);
        BAND_DIAMETERS * largest.max(1e-3)
    } else {
        BAND_DIAMETERS * trapping.iter().map(|p| p.diameter).sum::<f64>() / trapping.len() as f64
    };
    let bin_edges = match &spec.size_bins {
        Some(SizeBinsSpec::Edges(e)) => {
            if e.len() < 2 {
                return Err(CaseError::invalid(
                    "filter.size_bins",
                    "a list of bin edges needs at least two [m]".into(),
                ));
            }
            for (k, &d) in e.iter().enumerate() {
                positive(&format!("filter.size_bins[{k}]"), d)?;
                if k > 0 && d <= e[k - 1] {
                    return Err(invalid(
                        format!("filter.size_bins[{k}]"),
                        format!("bin edges must increase: {d} follows {}", e[k - 1]),
                    ));
                }
            }
            e.clone()
        }
        count => {
            let n = match count {
                Some(SizeBinsSpec::Count(n)) => *n,
                _ => DEFAULT_SIZE_BINS,
            };
            if !(1..=MAX_SIZE_BINS).contains(&n) {
                return Err(CaseError::invalid(
                    "filter.size_bins",
                    format!("must be a count in 1..={MAX_SIZE_BINS} or a list of increasing edges [m] (got {n})"),
                ));
            }
            let [lo, hi] = fed_size_range(particles, feeds);
            (0..=n)
                .map(|k| lo + (hi - lo) * k as f64 / n as f64)
                .collect()
        }
    };
    Ok(Some(Filter {
        x,
        inlet_x,
        outlet_x,
        band,
        bin_edges,
    }))
}

/// The range of sizes that can reach the filter: every feed's and the case file's moving
/// particles', widened by ±5 % when it is one size.
fn fed_size_range(particles: &[Particle], feeds: &[Feed]) -> [f64; 2] {
    let ranges = feeds.iter().map(|f| f.diameter.range()).chain(
        particles
            .iter()
            .filter(|p| p.kind == Kind::Moving)
            .map(|p| [p.diameter, p.diameter]),
    );
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for [a, b] in ranges {
        lo = lo.min(a);
        hi = hi.max(b);
    }
    if !lo.is_finite() {
        return [1e-3, 1e-2];
    }
    if hi <= lo {
        (lo, hi) = (0.95 * lo, 1.05 * hi);
    }
    [lo, hi]
}

/// The lightest and heaviest disks each feed can give, for rules set by the particles the
/// run will hold (the DEM's stiffness and sub-step).
pub fn extreme_particles(feeds: &[Feed]) -> Vec<Particle> {
    feeds
        .iter()
        .flat_map(|f| {
            let v = match f.velocity {
                FeedVelocity::Given(v) => v,
                FeedVelocity::Fluid => [0.0, 0.0],
            };
            f.diameter.range().map(|d| Particle {
                kind: Kind::Moving,
                diameter: d,
                density: f.density,
                center: f.region.min,
                velocity: v,
                tether: None,
            })
        })
        .collect()
}
