//! Reference data nobody here wrote, and the error measures the tests, the study tool and
//! docs/validation.md share.

/// Martin & Moyce (1952) Table 2, n² = 2: surge front Z = x/a against T = t √(2g/a).
pub const MARTIN_MOYCE_FRONT_CSV: &str = include_str!("../data/martin_moyce_n2_front.csv");

/// Gate-opening delay added to the simulated T before comparing (Lethe's convention).
pub const GATE_DELAY_T: f64 = 0.175;

/// (T, Z) pairs of a CSV with `#` comments and a header line.
pub fn parse_tz(csv: &str) -> Vec<(f64, f64)> {
    csv.lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| {
            let mut it = l.split(',').map(|s| s.trim().parse::<f64>());
            match (it.next(), it.next()) {
                (Some(Ok(t)), Some(Ok(z))) => Some((t, z)),
                _ => None,
            }
        })
        .collect()
}

/// Linear interpolation of the samples (t, value) at time t (clamped at the ends).
pub fn interpolate(samples: &[(f64, f64)], t: f64) -> f64 {
    match samples.iter().position(|&(ts, _)| ts >= t) {
        None => samples.last().map_or(f64::NAN, |s| s.1),
        Some(0) => samples[0].1,
        Some(k) => {
            let ((t0, v0), (t1, v1)) = (samples[k - 1], samples[k]);
            v0 + (v1 - v0) * (t - t0) / (t1 - t0)
        }
    }
}

/// Front error against Martin & Moyce: mean of |Z_sim(T) − Z_exp| / Z_exp over the
/// experimental points before the front reaches the far wall (Z < wall/a), with the
/// simulated T delayed by `delay_t` (0.175 for the gate opening, 0 for none).
/// `front` holds (t [s], front_x [m]); `a` is the column width, `wall` the box width.
pub fn martin_moyce_front_error(
    front: &[(f64, f64)],
    a: f64,
    wall: f64,
    g: f64,
    delay_t: f64,
) -> f64 {
    let t_scale = (2.0 * g / a).sqrt();
    let z_wall = wall / a;
    let points: Vec<_> = parse_tz(MARTIN_MOYCE_FRONT_CSV)
        .into_iter()
        .filter(|&(_, z)| z < z_wall)
        .collect();
    let sum: f64 = points
        .iter()
        .map(|&(t_exp, z_exp)| {
            let t_sim = (t_exp - delay_t) / t_scale;
            let z_sim = interpolate(front, t_sim) / a;
            (z_sim - z_exp).abs() / z_exp
        })
        .sum();
    sum / points.len() as f64
}
