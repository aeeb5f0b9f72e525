//! Metric paths: a column of results.csv as a path into a run's summary JSON.
//!
//! `particles[0].max_displacement`, `frames[-1].kinetic_energy` (negative indices count
//! from the end), `end_time`, `retention.moving_downstream`, and over every frame
//! `max(frames[*].max_speed)` (`min`, `mean` likewise), and the filter's
//! `filtration.d50`, `filtration.cake.extent`, `max(frames[*].filtration.pressure_drop)`.
//! They are parsed and checked against
//! the summary's field names when the sweep file is read, so a typo is bad input, not an
//! empty column after a thousand runs.

use serde_json::Value;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Agg {
    Max,
    Min,
    Mean,
}

#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(i64),
    All,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    pub text: String,
    agg: Option<Agg>,
    path: Vec<Seg>,
}

/// Summary fields a metric may end in, by the table they are in (`summary.rs`).
const TOP: &[&str] = &["end_time", "steps"];
const PARTICLE: &[&str] = &[
    "id",
    "diameter",
    "density",
    "mass",
    "max_displacement",
    "appeared",
    "left",
];
const FRAME: &[&str] = &[
    "t",
    "dt",
    "kinetic_energy",
    "liquid_volume",
    "front_x",
    "max_speed",
    "max_liquid_speed",
    "liquid_in",
    "liquid_out",
];
const RETENTION: &[&str] = &[
    "filter_x",
    "moving_downstream",
    "moving_total",
    "liquid_downstream",
];
const LEFT: &[&str] = &["bottom", "top", "left", "right"];
/// The filter's geometry (the top-level block only), then what every frame has too.
const FILTER_GEOMETRY: &[&str] = &["x", "inlet_x", "outlet_x", "band"];
const FILTRATION: &[&str] = &[
    "fed",
    "skipped",
    "in_box",
    "captured",
    "passed",
    "capture_efficiency",
    "d50",
    "liquid_flux",
    "pressure_drop",
];
const CAKE: &[&str] = &["count", "solid_area", "extent"];
const DISPLACEMENT: &[&str] = &["mean", "max"];
const GRADE_BIN: &[&str] = &["d_min", "d_max", "reached", "captured", "efficiency"];

const FORMS: &str = "valid forms: particles[I].FIELD, frames[I].FIELD (I < 0 counts from the end), max(frames[*].FIELD) (or min, mean), end_time, steps, retention.FIELD, particles_left.SIDE, filtration.FIELD (also frames[I].filtration.FIELD), filtration.cake.FIELD, filtration.grade_efficiency[I].FIELD";

/// Parses and checks a metric path; `particles` is the base case's particle count.
pub fn parse(text: &str, particles: usize) -> Result<Metric, String> {
    let t = text.trim();
    let (agg, inner) = match t.split_once('(') {
        Some((name, rest)) => {
            let agg = match name.trim() {
                "max" => Agg::Max,
                "min" => Agg::Min,
                "mean" => Agg::Mean,
                other => {
                    return Err(format!(
                        "`{other}` is not an aggregate; valid: max, min, mean ({FORMS})"
                    ))
                }
            };
            let inner = rest
                .strip_suffix(')')
                .ok_or_else(|| format!("`{t}`: missing the closing `)` ({FORMS})"))?;
            (Some(agg), inner.trim())
        }
        None => (None, t),
    };
    let mut path = Vec::new();
    for seg in inner.split('.') {
        let (name, index) = match seg.split_once('[') {
            Some((n, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .ok_or_else(|| format!("`{seg}`: missing `]` ({FORMS})"))?;
                let i = match i.trim() {
                    "*" => Seg::All,
                    i => Seg::Index(i.parse::<i64>().map_err(|_| {
                        format!("`{seg}`: the index must be a whole number or * ({FORMS})")
                    })?),
                };
                (n, Some(i))
            }
            None => (seg, None),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("`{t}` is not a metric path ({FORMS})"));
        }
        path.push(Seg::Key(name.to_string()));
        path.extend(index);
    }
    let stars = path.iter().filter(|s| **s == Seg::All).count();
    match (agg.is_some(), stars) {
        (true, 1) | (false, 0) => {}
        (true, _) => return Err(format!("`{t}`: an aggregate takes one `[*]` ({FORMS})")),
        (false, _) => {
            return Err(format!(
                "`{t}`: `[*]` needs an aggregate around it, e.g. max({inner}) ({FORMS})"
            ))
        }
    }
    fn key(s: &Seg) -> Option<&str> {
        match s {
            Seg::Key(k) => Some(k.as_str()),
            _ => None,
        }
    }
    // Inside a `filtration` block; `top`: the summary's, which has the geometry too.
    fn filtration(rest: &[Seg], top: bool) -> bool {
        let is = |s: &Seg, names: &[&str]| key(s).is_some_and(|k| names.contains(&k));
        match rest {
            [f] => is(f, FILTRATION) || (top && is(f, FILTER_GEOMETRY)),
            [Seg::Key(t), f] if t == "cake" => is(f, CAKE),
            [Seg::Key(t), f] if t == "trapping_displacement" => is(f, DISPLACEMENT),
            [Seg::Key(t), f] if t == "left" => is(f, LEFT),
            [Seg::Key(t), Seg::Index(_) | Seg::All, f] if t == "grade_efficiency" => {
                is(f, GRADE_BIN)
            }
            _ => false,
        }
    }
    let ok = match path.as_slice() {
        [Seg::Key(k)] => TOP.contains(&k.as_str()),
        [Seg::Key(t), rest @ ..] if t == "filtration" => filtration(rest, true),
        [Seg::Key(t), _, Seg::Key(f), rest @ ..] if t == "frames" && f == "filtration" => {
            filtration(rest, false)
        }
        [Seg::Key(t), f] if t == "retention" => key(f).is_some_and(|f| RETENTION.contains(&f)),
        [Seg::Key(t), f] if t == "particles_left" => key(f).is_some_and(|f| LEFT.contains(&f)),
        [Seg::Key(t), i, f] if t == "particles" => {
            if let Seg::Index(i) = i {
                if *i < 0 || *i as usize >= particles {
                    return Err(format!(
                        "`{t}[{i}]`: the base case has {particles} particles, valid indices 0..{particles}"
                    ));
                }
            }
            key(f).is_some_and(|f| PARTICLE.contains(&f))
        }
        [Seg::Key(t), _, f] if t == "frames" => key(f).is_some_and(|f| FRAME.contains(&f)),
        _ => false,
    };
    if !ok {
        return Err(format!(
            "`{t}` names no field of the summary; particle fields: {}; frame fields: {}; retention: {}; {FORMS}",
            PARTICLE.join(", "),
            FRAME.join(", "),
            RETENTION.join(", ")
        ));
    }
    Ok(Metric {
        text: t.to_string(),
        agg,
        path,
    })
}

impl Metric {
    /// The metric's value in a summary, as results.csv writes it (the shortest text that
    /// reads back to the same f64; integers as integers); `None` when absent (a particle
    /// without it, a failed run with fewer frames).
    pub fn eval(&self, summary: &Value) -> Option<String> {
        match self.agg {
            None => {
                let v = lookup(summary, &self.path)?;
                format_number(v.first()?)
            }
            Some(agg) => {
                let xs: Vec<f64> = lookup(summary, &self.path)?
                    .iter()
                    .filter_map(|v| v.as_f64())
                    .collect();
                if xs.is_empty() {
                    return None;
                }
                let x = match agg {
                    Agg::Max => xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    Agg::Min => xs.iter().copied().fold(f64::INFINITY, f64::min),
                    Agg::Mean => xs.iter().sum::<f64>() / xs.len() as f64,
                };
                x.is_finite().then(|| format!("{x}"))
            }
        }
    }
}

/// Every value the path reaches (one, or one per element at `[*]`).
fn lookup<'a>(root: &'a Value, path: &[Seg]) -> Option<Vec<&'a Value>> {
    let mut current = vec![root];
    for seg in path {
        let mut next = Vec::new();
        for v in current {
            match seg {
                Seg::Key(k) => next.extend(v.get(k.as_str())),
                Seg::Index(i) => {
                    let a = v.as_array()?;
                    let n = a.len() as i64;
                    let j = if *i < 0 { n + i } else { *i };
                    if (0..n).contains(&j) {
                        next.push(&a[j as usize]);
                    }
                }
                Seg::All => next.extend(v.as_array()?.iter()),
            }
        }
        current = next;
    }
    (!current.is_empty()).then_some(current)
}

fn format_number(v: &Value) -> Option<String> {
    if let Some(i) = v.as_i64() {
        return Some(i.to_string());
    }
    if let Some(u) = v.as_u64() {
        return Some(u.to_string());
    }
    let x = v.as_f64()?;
    x.is_finite().then(|| format!("{x}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_check_and_evaluate() {
        let s = serde_json::json!({
            "end_time": 0.5, "steps": 12,
            "particles": [{"max_displacement": 0.25}],
            "frames": [{"max_speed": 1.0, "kinetic_energy": 3.0},
                       {"max_speed": 4.0, "kinetic_energy": 2.5}]
        });
        let ev = |t: &str| parse(t, 1).unwrap().eval(&s);
        assert_eq!(ev("particles[0].max_displacement").as_deref(), Some("0.25"));
        assert_eq!(ev("frames[-1].kinetic_energy").as_deref(), Some("2.5"));
        assert_eq!(ev("frames[0].kinetic_energy").as_deref(), Some("3"));
        assert_eq!(ev("max(frames[*].max_speed)").as_deref(), Some("4"));
        assert_eq!(ev("mean(frames[*].max_speed)").as_deref(), Some("2.5"));
        assert_eq!(ev("steps").as_deref(), Some("12"));
        assert_eq!(ev("frames[5].max_speed"), None);
        let f = serde_json::json!({
            "filtration": {"x": 0.4, "d50": 0.012, "cake": {"extent": 0.03},
                           "grade_efficiency": [{"efficiency": 0.25}, {"efficiency": 1.0}]},
            "frames": [{"filtration": {"pressure_drop": 100.0}},
                       {"filtration": {"pressure_drop": 300.0}}]
        });
        let ev = |t: &str| parse(t, 0).unwrap().eval(&f);
        assert_eq!(ev("filtration.d50").as_deref(), Some("0.012"));
        assert_eq!(ev("filtration.x").as_deref(), Some("0.4"));
        assert_eq!(ev("filtration.cake.extent").as_deref(), Some("0.03"));
        assert_eq!(
            ev("filtration.grade_efficiency[-1].efficiency").as_deref(),
            Some("1")
        );
        assert_eq!(
            ev("max(frames[*].filtration.pressure_drop)").as_deref(),
            Some("300")
        );
        assert_eq!(
            ev("frames[0].filtration.pressure_drop").as_deref(),
            Some("100")
        );
        for bad in [
            "filtration.d5",
            "frames[0].filtration.x",
            "filtration.cake.volume",
            "filtration.grade_efficiency.efficiency",
        ] {
            assert!(parse(bad, 0).is_err(), "{bad}");
        }
        for bad in [
            "particles[3].max_displacement",
            "particles[0].max_displacment",
            "frames[*].max_speed",
            "sum(frames[*].max_speed)",
            "max(frames[0].max_speed)",
            "frames[x].t",
            "wall_seconds",
        ] {
            assert!(parse(bad, 1).is_err(), "{bad}");
        }
    }
}
