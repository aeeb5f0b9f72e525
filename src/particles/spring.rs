//! Eq. 7, the trapping spring–dashpot, and the free (contact-less) motion of a disk over
//! one step under it, gravity and a constant fluid force (Eqs. 5 and 8 without s_i).
//!
//!   h^s = −c dr/dt − k (r − r_0),   along e = (x − x_anchor)/r,  dr/dt = v·e
//!
//! The damping acts on dr/dt only, as the paper writes it: tangential motion around the
//! anchor is not damped. When r → 0 the direction e is taken along the velocity, the
//! limit of a particle passing through its anchor (then (v·e)e = v whatever the sign).
//!
//! Why not rapier's `SpringJoint`: it integrates the spring by backward Euler per substep,
//! first order (4.3e-4·r(0) at dt = 1e-4 s, docs/validation.md). Classical RK4 on the
//! same ODE is fourth order and costs a few dozen flops per particle per step.

use crate::scene::Spring;

/// Acceleration of a trapping particle relative to its anchor (position `x`, velocity `v`),
/// with a constant extra acceleration `a_ext` (gravity + fluid force / m).
#[inline]
fn acceleration(x: [f64; 2], v: [f64; 2], s: &Spring, inv_mass: f64, a_ext: [f64; 2]) -> [f64; 2] {
    let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
    let e = if r > 1e-12 {
        [x[0] / r, x[1] / r]
    } else {
        let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if speed > 0.0 {
            [v[0] / speed, v[1] / speed]
        } else {
            [0.0, 0.0]
        }
    };
    let dr_dt = v[0] * e[0] + v[1] * e[1];
    let h = -s.damping * dr_dt - s.stiffness * (r - s.rest_length); // Eq. 7
    [
        a_ext[0] + h * e[0] * inv_mass,
        a_ext[1] + h * e[1] * inv_mass,
    ]
}

/// Most RK4 substeps one step may take; case validation rejects a `time.max_dt` that
/// would need more (a tiny or very stiff particle), rather than letting RK4 go unstable.
pub const MAX_RK4_SUBSTEPS: usize = 100_000;

/// RK4 substeps (unrounded) that keep ω h ≤ 0.25 over a step `dt`, with ω the fastest
/// rate of the spring and dashpot; RK4 is then well inside its stability region
/// (|λh| < 2.78) and accurate.
pub fn rk4_substeps_needed(s: &Spring, mass: f64, dt: f64) -> f64 {
    let rate = (s.stiffness / mass).sqrt() + s.damping / mass;
    rate * dt / 0.25
}

/// [`rk4_substeps_needed`], rounded up, at least 1 and at most [`MAX_RK4_SUBSTEPS`].
pub fn rk4_substeps(s: &Spring, mass: f64, dt: f64) -> usize {
    (rk4_substeps_needed(s, mass, dt).ceil() as usize).clamp(1, MAX_RK4_SUBSTEPS)
}

/// Advances (x − anchor, v) over `dt` by RK4 with `n` substeps; returns the end state.
pub fn advance_trapping(
    x: [f64; 2],
    v: [f64; 2],
    s: &Spring,
    mass: f64,
    a_ext: [f64; 2],
    dt: f64,
    n: usize,
) -> ([f64; 2], [f64; 2]) {
    let inv_m = 1.0 / mass;
    let h = dt / n as f64;
    let (mut x, mut v) = (x, v);
    let add = |a: [f64; 2], b: [f64; 2], f: f64| [a[0] + f * b[0], a[1] + f * b[1]];
    for _ in 0..n {
        let a1 = acceleration(x, v, s, inv_m, a_ext);
        let (x2, v2) = (add(x, v, 0.5 * h), add(v, a1, 0.5 * h));
        let a2 = acceleration(x2, v2, s, inv_m, a_ext);
        let (x3, v3) = (add(x, v2, 0.5 * h), add(v, a2, 0.5 * h));
        let a3 = acceleration(x3, v3, s, inv_m, a_ext);
        let (x4, v4) = (add(x, v3, h), add(v, a3, h));
        let a4 = acceleration(x4, v4, s, inv_m, a_ext);
        for d in 0..2 {
            x[d] += h / 6.0 * (v[d] + 2.0 * v2[d] + 2.0 * v3[d] + v4[d]);
            v[d] += h / 6.0 * (a1[d] + 2.0 * a2[d] + 2.0 * a3[d] + a4[d]);
        }
    }
    (x, v)
}

/// The paper's Section 3 analytical solution for r_0 = 0, released at rest from r(0):
/// r(t) = r(0) e^(−ζωt) [cos(ω_d t) + ζ/√(1−ζ²) sin(ω_d t)] for ζ < 1, and the critically
/// damped and overdamped forms for ζ = 1 and ζ > 1 (signed displacement along r(0)).
pub fn damped_oscillator_exact(r0: f64, omega: f64, zeta: f64, t: f64) -> f64 {
    if zeta < 1.0 - 1e-9 {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        r0 * (-zeta * omega * t).exp()
            * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
    } else if zeta <= 1.0 + 1e-9 {
        r0 * (-omega * t).exp() * (1.0 + omega * t)
    } else {
        let s = (zeta * zeta - 1.0).sqrt();
        let (r1, r2) = (-omega * (zeta - s), -omega * (zeta + s));
        r0 * (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_fourth_order_on_the_section3_oscillator() {
        let mass = 1200.0 * std::f64::consts::PI * 0.04 / 4.0;
        let k = 1.0e4;
        let zeta = 0.1768;
        let s = Spring {
            stiffness: k,
            damping: 2.0 * zeta * (k * mass).sqrt(),
            rest_length: 0.0,
        };
        let omega = (k / mass).sqrt();
        let err = |dt: f64| {
            let (mut x, mut v) = ([0.1, 0.0], [0.0, 0.0]);
            let steps = (1.0 / dt).round() as usize;
            let mut e: f64 = 0.0;
            for i in 1..=steps {
                (x, v) = advance_trapping(x, v, &s, mass, [0.0, 0.0], dt, 1);
                let exact = damped_oscillator_exact(0.1, omega, zeta, i as f64 * dt);
                e = e.max((x[0] - exact).abs());
            }
            e
        };
        let (e1, e2) = (err(4e-3), err(2e-3));
        let order = (e1 / e2).log2();
        assert!(
            (3.7..4.3).contains(&order),
            "observed order {order} (errors {e1:e}, {e2:e})"
        );
    }
}
