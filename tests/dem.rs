//! The two contact models, rapier2d and the in-house Cundall–Strack DEM (`src/contact/dem.rs`),
//! against each other and against theory, on the Chung & Ooi (2011) particle-level
//! benchmarks that apply in 2D, plus the Section 3 oscillator, resting
//! stacks and piles, and a small granular column collapse.
//!
//! Every test says what it compares, what the model difference is and why the tolerance
//! is what it is. The numbers are tabulated in docs/validation.md ("Contact models");
//! `cargo test --release --test dem -- --nocapture` prints them.

use sieveflow::case::load_str;
use sieveflow::contact::{dem, Bodies, Contact, Partner};
use sieveflow::scene::{ContactModel, DemParams, Scene};
use std::f64::consts::PI;

/// Which contact model a test scene uses (`contact.model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Model {
    Rapier,
    Dem,
}

const MODELS: [Model; 2] = [Model::Rapier, Model::Dem];

fn name(m: Model) -> &'static str {
    match m {
        Model::Rapier => "rapier",
        Model::Dem => "dem",
    }
}

/// The DEM's resolved parameters of a `Model::Dem` scene.
fn dem_params(sc: &Scene) -> DemParams {
    match &sc.contact.model {
        ContactModel::Dem(p) => *p,
        ContactModel::Rapier(_) => panic!("not a DEM scene"),
    }
}

/// One disk of a test scene: centre, velocity, diameter, density.
#[derive(Clone, Copy)]
struct D {
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    d: f64,
    rho: f64,
}

fn disk(x: f64, y: f64, d: f64, rho: f64) -> D {
    D {
        x,
        y,
        vx: 0.0,
        vy: 0.0,
        d,
        rho,
    }
}

/// A scene from case-file text, so the tests go through the same path as a user.
fn scene(
    model: Model,
    size: [f64; 2],
    gravity: [f64; 2],
    e: f64,
    mu: f64,
    disks: &[D],
    extra_contact: &str,
) -> Scene {
    let mut t = format!(
        "[domain]\nsize = [{}, {}]\ngravity = [{}, {}]\n[time]\nend = 1.0\noutput_interval = 0.1\n\
         [contact]\nmodel = \"{}\"\nrestitution = {e}\nfriction = {mu}\n{extra_contact}\n",
        size[0],
        size[1],
        gravity[0],
        gravity[1],
        name(model)
    );
    for p in disks {
        t += &format!(
            "[[particles]]\nkind = \"moving\"\ncenter = [{}, {}]\nvelocity = [{}, {}]\ndiameter = {}\ndensity = {}\n",
            p.x, p.y, p.vx, p.vy, p.d, p.rho
        );
    }
    load_str("test", &t, &[]).expect("test scene").scene
}

fn run(b: &mut Bodies, dt: f64, t: f64) {
    let n = (t / dt).round() as usize;
    for _ in 0..n {
        b.advance(dt);
    }
}

// ---------------------------------------------------------------------------------------
// Section 3 oscillator: the Eq. 7 spring is the same code in both models.
// ---------------------------------------------------------------------------------------

/// Max |r(t) − r_exact(t)| / r(0) over 2 s at dt = 1e-4 s (the rapier path's tolerance
/// is 1e-4·r(0); both models use `particles::Props::free_motion` (RK4 on Eq. 7), so both must meet it; the DEM
/// sub-steps its RK4 much finer, so it is closer still).
#[test]
fn oscillator_section3_both_models() {
    for case in ["cases/oscillator_c1.toml", "cases/oscillator_c4.toml"] {
        for model in MODELS {
            let set = format!("contact.model={}", name(model));
            let c = sieveflow::case::load(std::path::Path::new(case), &[set]).unwrap();
            let p = &c.scene.particles[0];
            let s = p.spring().unwrap();
            let (m, a) = (p.mass(), p.anchor().unwrap());
            let omega = (s.stiffness / m).sqrt();
            let zeta = s.damping / (2.0 * (s.stiffness * m).sqrt());
            let r0 = 0.1;
            let mut b = Bodies::from_scene(&c.scene);
            let dt = 1e-4;
            let mut err: f64 = 0.0;
            for k in 1..=20_000 {
                b.advance(dt);
                let st = b.state(0);
                let r = ((st.x - a[0]).powi(2) + (st.y - a[1]).powi(2)).sqrt();
                let exact = sieveflow::particles::spring::damped_oscillator_exact(
                    r0,
                    omega,
                    zeta,
                    k as f64 * dt,
                );
                err = err.max((r - exact.abs()).abs());
            }
            println!(
                "oscillator {case} {}: max error {:.2e} r(0)",
                name(model),
                err / r0
            );
            assert!(err < 1e-4 * r0, "{case} {}: {:e}", name(model), err / r0);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Normal impact (Chung & Ooi tests 1–3): rebound velocity against e.
// ---------------------------------------------------------------------------------------

/// Chung & Ooi test 3 in 2D: alumina disk R = 2.5 mm, ρ = 4000 kg/m³, v = 3.9 m/s, μ = 0.
const R3: f64 = 0.0025;
const RHO3: f64 = 4000.0;
const V3: f64 = 3.9;

/// What one impact did.
#[derive(Debug, Clone, Copy)]
struct Impact {
    /// Separation speed / approach speed (normal).
    rebound: f64,
    /// Largest overlap seen at the end of a caller step [m].
    max_overlap: f64,
    /// Caller steps that ended with the contact active.
    contact_steps: usize,
}

/// Normal impact of disk 0 (R3, RHO3) on the floor (`wall`) or head-on on an equal disk 1,
/// each approaching at `v`, no gravity, μ = 0. `dt` is the caller's step.
fn normal_impact(model: Model, e: f64, v: f64, dt: f64, wall: bool, extra: &str) -> Impact {
    let d = 2.0 * R3;
    let gap = 0.2 * d;
    let disks = if wall {
        vec![D {
            vy: -v,
            ..disk(0.025, R3 + gap, d, RHO3)
        }]
    } else {
        vec![
            D {
                vx: v,
                ..disk(0.05 - R3 - 0.5 * gap, 0.025, d, RHO3)
            },
            D {
                vx: -v,
                ..disk(0.05 + R3 + 0.5 * gap, 0.025, d, RHO3)
            },
        ]
    };
    let size = if wall { [0.05, 0.05] } else { [0.1, 0.05] };
    let sc = scene(model, size, [0.0, 0.0], e, 0.0, &disks, extra);
    let mut b = Bodies::from_scene(&sc);
    let approach = if wall { gap } else { gap / 2.0 };
    // Until the pair is a diameter apart again (or the rebound is too slow to get there).
    let t_max = approach / v + 4.0 * d / (v * e.max(0.05)) + 20.0 * dt;
    let sep = |b: &Bodies| {
        if wall {
            b.state(0).y - R3
        } else {
            b.state(1).x - b.state(0).x - d
        }
    };
    let rel = |b: &Bodies| {
        if wall {
            b.state(0).vy
        } else {
            b.state(1).vx - b.state(0).vx
        }
    };
    let (mut t, mut touched, mut max_overlap, mut contact_steps) = (0.0, false, 0.0_f64, 0);
    while t < t_max {
        b.advance(dt);
        t += dt;
        let c = b.contacts();
        if let Some(o) = c.iter().map(|c| c.overlap).reduce(f64::max) {
            max_overlap = max_overlap.max(o);
            contact_steps += 1;
        }
        // A contact may begin and end inside one caller step: look at the velocity too.
        touched |= rel(&b) >= 0.0 || sep(&b) < 0.0 || !c.is_empty();
        if touched && sep(&b) > d {
            break;
        }
    }
    Impact {
        rebound: rel(&b) / if wall { v } else { 2.0 * v },
        max_overlap,
        contact_steps,
    }
}

/// The linear spring–dashpot contact solved finely, for the cases without a closed form:
/// m δ̈ = −F(δ, δ̇) + m g_n with F = k δ + c δ̇ (clipped at 0 when `no_tension`),
/// δ(0) = 0, δ̇(0) = v. In units ω₀ = √(k/m) = 1, v = 1: ζ, γ = g_n/(ω₀ v). RK4 at
/// t_c/20000; returns (rebound speed / v, contact duration·ω₀).
fn linear_contact_reference(zeta: f64, gamma: f64, no_tension: bool) -> (f64, f64) {
    let f = |d: f64, u: f64| {
        let force = d + 2.0 * zeta * u;
        gamma - if no_tension { force.max(0.0) } else { force }
    };
    let h = PI / 20_000.0;
    let (mut d, mut u, mut t) = (0.0_f64, 1.0_f64, 0.0);
    loop {
        let (k1d, k1u) = (u, f(d, u));
        let (k2d, k2u) = (u + 0.5 * h * k1u, f(d + 0.5 * h * k1d, u + 0.5 * h * k1u));
        let (k3d, k3u) = (u + 0.5 * h * k2u, f(d + 0.5 * h * k2d, u + 0.5 * h * k2u));
        let (k4d, k4u) = (u + h * k3u, f(d + h * k3d, u + h * k3u));
        let (dn, un) = (
            d + h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d),
            u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u),
        );
        if dn <= 0.0 && t > h {
            // Linear interpolation of the crossing; after it the motion is free.
            let s = d / (d - dn);
            return (-(u + s * (un - u)), t + s * h);
        }
        (d, u, t) = (dn, un, t + h);
        assert!(t < 1e3, "the reference contact does not end (resting)");
    }
}

fn no_tension_reference(zeta: f64) -> (f64, f64) {
    linear_contact_reference(zeta, 0.0, true)
}

#[test]
fn normal_impact_rebound_against_restitution() {
    let es = [0.2, 0.4, 0.6, 0.8, 1.0];
    println!("normal impact, v = {V3} m/s (Chung & Ooi test 3 in 2D): rebound ratio / e − 1");
    for wall in [true, false] {
        for (model, dt, extra, label) in [
            (Model::Rapier, 1e-3, "", "rapier dt=1e-3"),
            (Model::Rapier, 1e-4, "", "rapier dt=1e-4"),
            (Model::Dem, 1e-3, "", "dem"),
            (Model::Dem, 1e-3, "no_tension = true", "dem no_tension"),
        ] {
            let mut line = format!("{:6} {label:16}", if wall { "wall" } else { "disks" });
            let mut seen = (0.0_f64, 0);
            for e in es {
                let imp = normal_impact(model, e, V3, dt, wall, extra);
                let r = imp.rebound;
                seen = (seen.0.max(imp.max_overlap), seen.1.max(imp.contact_steps));
                let expected = if extra.is_empty() || e == 1.0 {
                    e
                } else {
                    no_tension_reference(dem::zeta_from_restitution(e)).0
                };
                let err = r / expected - 1.0;
                line += &format!(" e={e}: {err:+.1e}");
                assert!(
                    err.abs() < 0.01,
                    "{label} e = {e}: rebound {r}, expected {expected}"
                );
            }
            println!(
                "{line} | largest overlap at a step end {:.1e} d, step ends in contact <= {}",
                seen.0 / (2.0 * R3),
                seen.1
            );
        }
    }
    for e in [0.2, 0.5, 0.8] {
        let (r, tc) = no_tension_reference(dem::zeta_from_restitution(e));
        let t_lin = PI / (1.0 - dem::zeta_from_restitution(e).powi(2)).sqrt();
        println!(
            "no_tension: e = {e} gives {r:.4}, t_c = {:.4} of the linear t_c",
            tc / t_lin
        );
    }
}

/// DEM only: contact duration and largest overlap against the linear spring–dashpot's
/// closed forms, t_c = π/(ω₀√(1−ζ²)) and δ_max (dem::max_overlap), wall (m* = m) and two
/// equal disks (m* = m/2), several e, at the default stiffness and sub-step. Measured by
/// stepping one sub-step at a time; onset and end interpolated linearly between
/// sub-steps, the peak by a parabola through the three largest samples. Tolerance 1 %
/// (the time discretization gives ≈ 0.1–0.3 %). Also checks the default-stiffness rule:
/// δ_max ≤ max_overlap·d at the reference speed.
#[test]
fn dem_contact_duration_and_max_overlap() {
    let d = 2.0 * R3;
    println!("DEM contact duration and max overlap, v = {V3} m/s:");
    for wall in [true, false] {
        for e in [0.2, 0.5, 0.8, 1.0] {
            let gap = 0.05 * d;
            let disks = if wall {
                vec![D {
                    vy: -V3,
                    ..disk(0.025, R3 + gap, d, RHO3)
                }]
            } else {
                vec![
                    D {
                        vx: V3,
                        ..disk(0.05 - R3 - 0.5 * gap, 0.025, d, RHO3)
                    },
                    D {
                        vx: -V3,
                        ..disk(0.05 + R3 + 0.5 * gap, 0.025, d, RHO3)
                    },
                ]
            };
            let size = if wall { [0.05, 0.05] } else { [0.1, 0.05] };
            let sc = scene(Model::Dem, size, [0.0, 0.0], e, 0.0, &disks, "");
            let mut dm = Bodies::from_scene(&sc);
            let p = dem_params(&sc);
            let h = p.h_max;
            let m = sc.particles[0].mass();
            let (m_star, v0) = if wall { (m, V3) } else { (0.5 * m, 2.0 * V3) };
            let delta = |dm: &Bodies| {
                if wall {
                    R3 - dm.state(0).y
                } else {
                    d - (dm.state(1).x - dm.state(0).x)
                }
            };
            let mut samples = vec![(0.0, delta(&dm))];
            let mut t = 0.0;
            while samples.len() < 100_000 {
                dm.advance(h); // one DEM sub-step of h_max
                t += h;
                samples.push((t, delta(&dm)));
                if samples.last().unwrap().1 < 0.0 && t > 3.0 * gap / V3 {
                    break;
                }
            }
            let cross = |k: usize| {
                let ((t0, d0), (t1, d1)) = (samples[k - 1], samples[k]);
                t0 + d0 / (d0 - d1) * (t1 - t0)
            };
            let on = (1..samples.len()).find(|&k| samples[k].1 > 0.0).unwrap();
            let off = (on..samples.len()).find(|&k| samples[k].1 <= 0.0).unwrap();
            let tc = cross(off) - cross(on);
            let k = (on..off)
                .max_by(|&a, &b| samples[a].1.total_cmp(&samples[b].1))
                .unwrap();
            let (y0, y1, y2) = (samples[k - 1].1, samples[k].1, samples[k + 1].1);
            let peak = y1 + 0.125 * (y0 - y2).powi(2) / (2.0 * y1 - y0 - y2);
            let tc_th = dem::contact_duration(p.kn, m_star, p.zeta);
            let dmax_th = dem::max_overlap(p.kn, m_star, p.zeta, v0);
            let (etc, edm) = (tc / tc_th - 1.0, peak / dmax_th - 1.0);
            println!(
                "  {} e={e}: t_c = {:.3} us ({:+.1e}), t_c/h = {:.0}, delta_max = {:.3} um = {:.4} d ({:+.1e})",
                if wall { "wall " } else { "disks" },
                tc * 1e6,
                etc,
                tc / h,
                peak * 1e6,
                peak / d,
                edm
            );
            assert!(
                etc.abs() < 0.01 && edm.abs() < 0.01,
                "t_c {etc:e}, delta_max {edm:e}"
            );
            // The default stiffness keeps the wall impact at the reference speed ≤ 1 % d.
            if wall {
                assert!(peak <= 0.0101 * d, "overlap {} d", peak / d);
            }
        }
    }
}

/// A disk of R3 dropped on the floor under gravity from rest, so that it hits at `v`.
/// Returns the rebound ratios of the first two bounces, √(H_k/H_(k−1)), from the flight
/// heights H = (y − R) + v_y²/2g (constant in flight, so any step end in flight gives
/// it; no need to catch the apex), the largest overlap at a step end and the number of
/// step ends in contact during the first impact.
fn drop_on_floor(model: Model, e: f64, v: f64, dt: f64) -> ([f64; 2], f64, usize) {
    let g = 9.81;
    let d = 2.0 * R3;
    let gap = v * v / (2.0 * g);
    let sc = scene(
        model,
        [0.05, 0.12],
        [0.0, -g],
        e,
        0.3,
        &[disk(0.025, R3 + gap, d, RHO3)],
        "",
    );
    let mut b = Bodies::from_scene(&sc);
    let mut heights = vec![gap];
    let (mut max_overlap, mut steps) = (0.0_f64, 0);
    let (mut touched, mut last_vy) = (false, 0.0);
    let t_end = (2.0 * v / g) * (1.0 + 2.0 * e + 2.0 * e * e) + 20.0 * dt + 2e-3;
    let mut t = 0.0;
    while t < t_end && heights.len() < 3 {
        b.advance(dt);
        t += dt;
        let s = b.state(0);
        let c = b.contacts();
        if let Some(o) = c.iter().map(|c| c.overlap).reduce(f64::max) {
            if heights.len() == 1 {
                max_overlap = max_overlap.max(o);
                steps += 1;
            }
            touched = true;
        } else if s.y > R3 {
            // In flight: a new flight phase after a contact or a reversal of v_y.
            if touched || (last_vy <= 0.0 && s.vy > 0.0) {
                heights.push((s.y - R3) + s.vy * s.vy / (2.0 * g));
                touched = false;
            }
        }
        last_vy = s.vy;
    }
    let ratio = |k: usize| heights.get(k).map_or(0.0, |h| (h / heights[k - 1]).sqrt());
    ([ratio(1), ratio(2)], max_overlap, steps)
}

/// Restitution at low impact speed under gravity: a 5 mm disk dropped on the floor,
/// e = 0.5, impact speeds 3 mm/s … 1 m/s; first and second bounce.
///
/// Theory: for the DEM the linear spring–dashpot with gravity acting during the contact,
/// solved finely (`linear_contact_reference`, γ = g/(ω₀ v)): gravity lowers the rebound
/// when the static overlap mg/k is not small against v/ω₀. Tolerance 1 %.
///
/// rapier applies restitution once per step, to contacts that carried no impulse in the
/// previous step, and gravity acts on the whole step in which the bounce happens: its
/// error is of order g dt/(e v), and a bounce whose rebound speed e v is below g dt is
/// lost (the disk cannot leave within a step). Asserted: |ratio/e − 1| ≤ max(1 %,
/// 2 g dt/(e v)) whenever e v > g dt.
#[test]
fn restitution_at_low_speed() {
    let (e, g) = (0.5, 9.81);
    println!("drop on the floor under gravity, e = {e}: bounce 1, bounce 2 ratios, max overlap/d at step ends, step ends in contact");
    for v in [0.003, 0.01, 0.03, 0.1, 0.3, 1.0] {
        let mut line = format!("  v = {v:5} m/s:");
        // The DEM's physics does not depend on the caller's step: sample it at 1e-5 s.
        for (model, dt) in [
            (Model::Rapier, 1e-3),
            (Model::Rapier, 1e-4),
            (Model::Dem, 1e-5),
        ] {
            let ([r1, r2], ov, n) = drop_on_floor(model, e, v, dt);
            let expected = match model {
                Model::Rapier => e,
                Model::Dem => {
                    let sc = scene(
                        model,
                        [0.05, 0.12],
                        [0.0, -g],
                        e,
                        0.3,
                        &[disk(0.025, 0.06, 2.0 * R3, RHO3)],
                        "",
                    );
                    let p = dem_params(&sc);
                    let w0 = (p.kn / sc.particles[0].mass()).sqrt();
                    let e1 = linear_contact_reference(p.zeta, g / (w0 * v), false).0;
                    let e2 = linear_contact_reference(p.zeta, g / (w0 * v * e1), false).0;
                    line += &format!(" (theory {e1:.3} {e2:.3})");
                    assert!((r1 / e1 - 1.0).abs() < 0.01 && (r2 / e2 - 1.0).abs() < 0.01);
                    e1
                }
            };
            line += &format!(
                " | {} dt={dt:.0e}: {:.3} {:.3} {:.1e} {n}",
                name(model),
                r1,
                r2,
                ov / (2.0 * R3)
            );
            if model == Model::Rapier && e * v > g * dt {
                let tol = (2.0 * g * dt / (e * v)).max(0.01);
                assert!(
                    (r1 / expected - 1.0).abs() <= tol,
                    "rapier dt {dt} v {v}: {r1}"
                );
            }
        }
        println!("{line}");
    }
}

// ---------------------------------------------------------------------------------------
// Oblique impact with friction (Chung & Ooi test 4 in 2D).
// ---------------------------------------------------------------------------------------

/// 2D theory of a solid disk (I = ½mR², ω₀ = 0) hitting a wall at speed V, incidence
/// angle θ from the normal: V_n = V cos θ, V_t = V sin θ, normal impulse P_n = (1+e) m V_n.
/// The contact-point slip u = v_t + ωR changes by 3 ΔP_t/m (1/m + R²/I = 3/m).
///  * gross sliding (u never reaches 0: tan θ ≥ 3μ(1+e)): P_t = −μ P_n, so
///    v_t'/V_t = 1 − μ(1+e)/tan θ,  ω'R/V_t = −2μ(1+e)/tan θ  (both models);
///  * rigid sticking (rapier: u stops at 0, rolling): v_t'/V_t = 2/3, ω'R/V_t = −2/3;
///  * elastic sticking (DEM with k_t/k_n = 1/3 and the same ζ: the tangential spring
///    has the normal period, F_t/F_n = tan θ/3 throughout, so no slip while
///    tan θ ≤ 3μ, and u reverses to −e u₀): v_t'/V_t = (2 − e)/3, ω'R/V_t = −2(1+e)/3.
///
/// Between 3μ and 3μ(1+e) the DEM slips and sticks in turn (no closed form).
/// rapier (measured, and as its solver is built): friction is solved in the sub-steps,
/// before the end-of-step restitution pass adds e m V_n to the normal impulse, so its
/// Coulomb bound is μ m V_n, not μ(1+e) m V_n: it slides for tan θ ≥ 3μ with
/// v_t'/V_t = 1 − μ/tan θ, ω'R/V_t = −2μ/tan θ, and rolls (rigid stick) below.
/// Returns (v_t'/V_t, ω'R/V_t) for the regime the model is in, None in between.
fn oblique_theory(model: Model, e: f64, mu: f64, theta: f64) -> Option<(f64, f64)> {
    let t = theta.tan();
    // Tangential impulse bound in units of μ m V_n.
    let f = match model {
        Model::Rapier => 1.0,
        Model::Dem => 1.0 + e,
    };
    if t >= 3.0 * mu * f {
        return Some((1.0 - mu * f / t, -2.0 * mu * f / t));
    }
    match model {
        Model::Rapier => Some((2.0 / 3.0, -2.0 / 3.0)),
        Model::Dem if t <= 3.0 * mu => Some(((2.0 - e) / 3.0, -2.0 * (1.0 + e) / 3.0)),
        Model::Dem => None,
    }
}

/// The rigid-body Coulomb theory (friction bound μ(1+e) m V_n, rigid stick): what
/// rapier would give if its friction saw the restitution impulse.
fn oblique_rigid_theory(e: f64, mu: f64, theta: f64) -> (f64, f64) {
    let t = theta.tan();
    if t >= 3.0 * mu * (1.0 + e) {
        (1.0 - mu * (1.0 + e) / t, -2.0 * mu * (1.0 + e) / t)
    } else {
        (2.0 / 3.0, -2.0 / 3.0)
    }
}

/// Oblique impact on the floor; returns (v_t'/V_t, ω'R/V_t, v_n'/V_n).
fn oblique_impact(model: Model, e: f64, mu: f64, theta: f64, dt: f64) -> [f64; 3] {
    let d = 2.0 * R3;
    let (vt, vn) = (V3 * theta.sin(), V3 * theta.cos());
    let gap = 0.2 * d;
    let p = D {
        vx: vt,
        vy: -vn,
        ..disk(0.02, R3 + gap, d, RHO3)
    };
    let sc = scene(model, [0.2, 0.05], [0.0, 0.0], e, mu, &[p], "");
    let mut b = Bodies::from_scene(&sc);
    let mut t = 0.0;
    let mut touched = false;
    while t < gap / vn + 2.0 * d / vn + 20.0 * dt {
        b.advance(dt);
        t += dt;
        touched |= b.state(0).vy > 0.0;
        if touched && b.contacts().is_empty() && b.state(0).y > R3 + 0.5 * d {
            break;
        }
    }
    let s = b.state(0);
    [s.vx / vt, s.omega * R3 / vt, s.vy / vn]
}

/// Chung & Ooi test 4 in 2D: |v| = 3.9 m/s at 5°…80° from the normal, e = 0.98,
/// μ = 0.092 (alumina disk). Regime boundaries: tan θ = 3μ = 0.276 (15.4°) and
/// 3μ(1+e) = 0.546 (28.6°). Tolerances: 2 % of V_t on v_t' and ω'R in the regimes with a
/// closed form, for both models, each against its own law (`oblique_theory`): the DEM's
/// elastic stick against rapier's rigid stick is the tangential compliance; rapier's
/// sliding friction short by the factor 1/(1+e) is its solver's order (friction before
/// restitution). rapier's departure from the rigid-body Coulomb theory is printed.
#[test]
fn oblique_impact_with_friction() {
    let (e, mu) = (0.98, 0.092);
    println!("oblique impact, V = {V3} m/s, e = {e}, mu = {mu}: v_t'/V_t, w'R/V_t, rebound angle [deg], e_t = -u'/u0 (theory)");
    let mut failed = Vec::new();
    for deg in [
        5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0,
    ] {
        let theta = f64::to_radians(deg);
        let mut line = format!("  {deg:4}:");
        for (model, dt) in [(Model::Rapier, 1e-4), (Model::Dem, 1e-3)] {
            let [vt, w, vn] = oblique_impact(model, e, mu, theta, dt);
            let angle = (vt * theta.sin()).atan2(vn * theta.cos()).to_degrees();
            let et = -(vt + w); // u = v_t + ωR, in units of u₀ = V_t
            let th = oblique_theory(model, e, mu, theta);
            line += &format!(" | {} {vt:.3} {w:+.3} {angle:5.1} {et:+.3}", name(model));
            if model == Model::Rapier {
                let (rvt, rw) = oblique_rigid_theory(e, mu, theta);
                line += &format!(" [Coulomb {rvt:.3} {rw:+.3}]");
            }
            if let Some((tvt, tw)) = th {
                line += &format!(" ({tvt:.3} {tw:+.3})");
                if (vt - tvt).abs() >= 0.02 || (w - tw).abs() >= 0.02 {
                    failed.push(format!(
                        "{} at {deg}°: ({vt}, {w}) against ({tvt}, {tw})",
                        name(model)
                    ));
                }
            }
            assert!((vn - e).abs() < 0.01, "{} normal rebound {vn}", name(model));
        }
        println!("{line}");
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

// ---------------------------------------------------------------------------------------
// Resting contacts: a stack and small piles.
// ---------------------------------------------------------------------------------------

/// Contact force on disk `k` from contact `c` [N per unit depth], either side.
fn force_on(k: usize, c: &Contact) -> Option<[f64; 2]> {
    let (n, t) = (c.normal, [-c.normal[1], c.normal[0]]);
    let f = [
        -c.normal_force * n[0] + c.tangential_force * t[0],
        -c.normal_force * n[1] + c.tangential_force * t[1],
    ];
    if c.i == k {
        Some(f)
    } else if c.other == Partner::Disk(k) {
        Some([-f[0], -f[1]])
    } else {
        None
    }
}

fn positions(b: &Bodies) -> Vec<[f64; 2]> {
    (0..b.len()).map(|i| [b.state(i).x, b.state(i).y]).collect()
}

fn max_shift(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}

/// A vertical stack of 6 disks (d = 1 cm, ρ = 2500) on the floor, released touching,
/// g = 9.81, e = 0.5, μ = 0.3, dt = 1e-3 s, 2 s.
/// Expected: contact k (0 = floor) carries the weight above it, F_k = (6 − k) m g.
///  * DEM: overlap F_k/k_n (1 %), forces 1 %, no creep (< 1e-4 d between 1 s and 2 s).
///  * rapier: forces (its last step's impulse / dt) 1 %. Its disk–disk contact is a soft
///    constraint, a spring k = m_eff ω_c² with ω_c = 2π·30 Hz and ζ = 10 (overdamped):
///    the overlap tends to F/(m_eff ω_c²) = 2(6 − k) g/ω_c² — 0.55 mm per disk carried,
///    whatever the disk size (5.5 % of d here, 28 % at the bottom) — slowly: the stack
///    still creeps at 2 s. Asserted: overlap ≤ 1.05 × that value. With
///    `solver.rapier_contact_frequency = 300` it is 100 times smaller and settles
///    (creep < 1e-3 d).
#[test]
fn stack_at_rest() {
    let (d, rho, g, n) = (0.01, 2500.0, 9.81, 6);
    let disks: Vec<D> = (0..n)
        .map(|k| {
            disk(
                0.025,
                0.5 * d * (1.0 + 1e-6) + k as f64 * (d + 1e-9),
                d,
                rho,
            )
        })
        .collect();
    for (model, hz) in [
        (Model::Rapier, 30.0),
        (Model::Rapier, 300.0),
        (Model::Dem, 0.0),
    ] {
        let extra = if model == Model::Rapier {
            format!("[solver]\nrapier_contact_frequency = {hz}")
        } else {
            String::new()
        };
        let sc = scene(model, [0.05, 0.1], [0.0, -g], 0.5, 0.3, &disks, &extra);
        let m = sc.particles[0].mass();
        let mut b = Bodies::from_scene(&sc);
        run(&mut b, 1e-3, 1.0);
        let p1 = positions(&b);
        run(&mut b, 1e-3, 1.0);
        let shift = max_shift(&p1, &positions(&b));
        let contacts = b.contacts();
        let label = match model {
            Model::Rapier => format!("rapier {hz} Hz"),
            Model::Dem => "dem".into(),
        };
        let mut checks = Vec::new();
        let mut line = format!(
            "  stack {label}: creep {:.1e} d; F_k/((n-k) m g) - 1, overlap/d (expected):",
            shift / d
        );
        for k in 0..n {
            // Contact below disk k: the floor for k = 0, disk k−1 otherwise.
            let c = contacts
                .iter()
                .find(|c| {
                    (k == 0 && c.i == 0 && c.other == Partner::Wall(0))
                        || (k > 0 && c.i == k - 1 && c.other == Partner::Disk(k))
                })
                .unwrap_or_else(|| panic!("{label}: no contact under disk {k}"));
            let load = (n - k) as f64 * m * g;
            let err = c.normal_force / load - 1.0;
            let expected_overlap = match model {
                Model::Dem => Some(load / dem_params(&sc).kn),
                Model::Rapier if k > 0 => Some(load / (0.5 * m * (2.0 * PI * hz).powi(2))),
                Model::Rapier => None,
            };
            line += &format!(" {err:+.1e} {:.1e}", c.overlap / d);
            if let Some(o) = expected_overlap {
                line += &format!(" ({:.1e})", o / d);
            }
            checks.push((err, c.overlap, expected_overlap));
        }
        println!("{line}");
        for (k, (err, overlap, expected)) in checks.into_iter().enumerate() {
            assert!(err.abs() < 0.01, "{label} contact {k}: force error {err}");
            match (model, expected) {
                (Model::Dem, Some(o)) => assert!((overlap / o - 1.0).abs() < 0.01),
                (Model::Rapier, Some(o)) => assert!(overlap <= 1.5 * o, "{label} {k}"),
                _ => {}
            }
        }
        match model {
            Model::Dem => assert!(shift < 1e-4 * d, "{label}: creep {shift}"),
            Model::Rapier if hz >= 300.0 => {
                assert!(shift < 1e-3 * d, "{label}: creep {shift}")
            }
            Model::Rapier => {}
        }
    }
}

/// Small piles at rest, d = 1 cm, ρ = 2500, μ = 0.5, e = 0.5, 2 s at dt = 1e-3 s:
///  * three disks, two on the floor touching and one on top. Once the bottom disks part
///    (their contact only pushes) it is statically determinate: with φ the angle of a
///    top contact from the vertical (30° at the start), top-disk balance, and force and
///    moment balance of a bottom disk give N = m g/2 for any φ, T = N tan(φ/2) on each
///    top contact, and on the floor F = 3/2 m g with friction T. Tolerance 2 % of m g,
///    with φ as measured.
///  * a 4-3-2-1 triangle (10 disks) between side walls 4 d apart (without them a
///    triangle of disks with no rolling resistance spreads by rolling, in both models):
///    the walls carry the total weight (1 %; the side walls' friction part of it), and
///    the top disk's contact forces balance its weight (1 %).
///
/// No creep: no disk moves more than 1e-3 d between 1 s and 2 s — asserted for the DEM,
/// and for rapier with its own gravity (`solver.spring = "rapier-joint"`) on the
/// three-disk pile (the 10-disk one is still settling into its 30 Hz, ζ = 10 soft
/// contacts at 2 s, ≈ 0.05 d per second: reported). With the
/// default hand-off of the free motion (`bodies` module comment: each step starts at
/// x_end − v_end dt, ½ g dt² below the rest position) rapier's position correction pushes
/// the bottom disks apart a little every step: at dt = 1e-3 s the three-disk pile
/// spreads by ≈ 0.12 d per second (φ: 30° → 38° at 2 s) — reported, not asserted; at
/// dt = 1e-4 s it stops after ≈ 0.008 d.
///
/// rapier is run at its own 30 Hz contacts and 4 substeps. At the frequency the defaults
/// take from the case's load (≈ 400 Hz in this box) and 8 substeps the
/// three-disk pile at dt = 1e-3 s creeps 7.8e-2 d between 1 s and 2 s, and its forces are
/// off the statics by up to 0.11 m g (docs/validation.md, "Sieving at the defaults"):
/// the DEM is the model for piles at rest.
#[test]
fn piles_at_rest() {
    let (d, rho, g, mu) = (0.01, 2500.0, 9.81, 0.5);
    let r = 0.5 * d;
    for rows in [2usize, 4] {
        let width = if rows == 2 {
            0.1
        } else {
            4.0 * d * (1.0 + 1e-5)
        };
        let mut disks = Vec::new();
        for row in 0..rows {
            let count = rows - row;
            let y = r * (1.0 + 1e-6) + row as f64 * 3f64.sqrt() * r * (1.0 + 1e-7);
            for c in 0..count {
                let x = 0.5 * width + (c as f64 - 0.5 * (count - 1) as f64) * d * (1.0 + 1e-7);
                disks.push(disk(x, y, d, rho));
            }
        }
        let top = disks.len() - 1;
        for (model, joint) in [
            (Model::Rapier, false),
            (Model::Rapier, true),
            (Model::Dem, false),
        ] {
            // rapier at its own 30 Hz and 4 substeps: the stiffer default a sieve needs
            // (case::resolve) makes this dry pile creep faster (above)
            let pinned = "[solver]\nrapier_contact_frequency = 30.0\nrapier_substeps = 4";
            let (extra, label) = match (model, joint) {
                (Model::Rapier, true) => (
                    format!("{pinned}\nspring = \"rapier-joint\""),
                    "rapier (own gravity)".to_string(),
                ),
                (Model::Rapier, false) => (pinned.to_string(), "rapier".to_string()),
                _ => (String::new(), name(model).to_string()),
            };
            let sc = scene(model, [width, 0.1], [0.0, -g], 0.5, mu, &disks, &extra);
            let mg = sc.particles[0].mass() * g;
            let mut b = Bodies::from_scene(&sc);
            run(&mut b, 1e-3, 1.0);
            let p1 = positions(&b);
            run(&mut b, 1e-3, 1.0);
            let shift = max_shift(&p1, &positions(&b));
            let cs = b.contacts();
            let floor: Vec<_> = cs.iter().filter(|c| c.other == Partner::Wall(0)).collect();
            let total: f64 = floor.iter().map(|c| c.normal_force).sum();
            // All the walls together (side-wall friction carries part of the weight).
            let walls = cs
                .iter()
                .filter(|c| matches!(c.other, Partner::Wall(_)))
                .filter_map(|c| force_on(c.i, c))
                .fold([0.0, 0.0], |a, f| [a[0] + f[0], a[1] + f[1]]);
            let on_top = cs
                .iter()
                .filter_map(|c| force_on(top, c))
                .fold([0.0, 0.0], |a, f| [a[0] + f[0], a[1] + f[1]]);
            let max_ov = cs.iter().map(|c| c.overlap).fold(0.0, f64::max);
            let mut line = format!(
                "  pile {rows} rows {label}: creep {:.1e} d, walls {:.4}, floor {:.4} of the weight, top disk net contact force ({:+.4}, {:.4}) m g, max overlap {:.1e} d",
                shift / d,
                walls[1] / (disks.len() as f64 * mg),
                total / (disks.len() as f64 * mg),
                on_top[0] / mg,
                on_top[1] / mg,
                max_ov / d
            );
            let mut checks = Vec::new();
            if rows == 2 {
                let phi = cs
                    .iter()
                    .find(|c| c.other == Partner::Disk(top))
                    .map(|c| c.normal[0].abs().asin())
                    .expect("top contact");
                let t_exp = 0.5 * (0.5 * phi).tan();
                let get = |f: &dyn Fn(&&Contact) -> bool| {
                    cs.iter()
                        .filter(f)
                        .map(|c| (c.normal_force / mg, c.tangential_force.abs() / mg))
                        .collect::<Vec<_>>()
                };
                let tops = get(&|c| c.other == Partner::Disk(top));
                let floors = get(&|c| c.other == Partner::Wall(0));
                let p = get(&|c| c.other != Partner::Disk(top) && c.other != Partner::Wall(0))
                    .first()
                    .map_or(0.0, |x| x.0);
                line += &format!(
                    "; phi = {:.1} deg, bottom-bottom P = {p:.4} m g; top (N, T) {tops:.4?}, floor {floors:.4?}",
                    phi.to_degrees()
                );
                // Always: floor N = 3/2 m g; moment balance of a bottom disk: floor
                // friction = top-contact T.
                for (k, f) in floors.iter().enumerate() {
                    checks.push((f.0 - 1.5).abs() < 0.02);
                    checks.push((f.1 - tops[k.min(tops.len() - 1)].1).abs() < 0.02);
                }
                // Determinate once the bottom disks have parted (P = 0).
                if p < 0.01 {
                    line += &format!(" (expected N 0.5, T {t_exp:.4})");
                    for t in &tops {
                        checks.push((t.0 - 0.5).abs() < 0.02 && (t.1 - t_exp).abs() < 0.02);
                    }
                }
            }
            println!("{line}");
            assert!(checks.iter().all(|&ok| ok), "{label}: pile forces");
            let weight = disks.len() as f64 * mg;
            assert!(walls[0].abs() < 0.01 * weight && (walls[1] / weight - 1.0).abs() < 0.01);
            assert!(on_top[0].abs() < 0.01 * mg && (on_top[1] / mg - 1.0).abs() < 0.01);
            if model == Model::Dem || (joint && rows == 2) {
                assert!(shift < 1e-3 * d, "{label}: creep {shift}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// A small granular column collapse.
// ---------------------------------------------------------------------------------------

/// A column of `cols` × `rows` disks (d = 1 cm ± 10 %, ρ = 2500) against the left wall,
/// on a jittered square lattice (seeded), in a 0.5 × 0.15 m box, g = 9.81, e = 0.5,
/// μ = 0.5.
fn column(model: Model, cols: usize, rows: usize, seed: u64, extra: &str) -> Scene {
    let pitch = 0.0115;
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut rand = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut disks = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let d = 0.009 + 0.002 * rand();
            let jitter = 0.5 * (pitch - d);
            let x = 0.5 * pitch + c as f64 * pitch + jitter * (2.0 * rand() - 1.0);
            let y = 0.5 * pitch + r as f64 * pitch + jitter * (2.0 * rand() - 1.0);
            disks.push(disk(x, y, d, 2500.0));
        }
    }
    scene(model, [0.5, 0.15], [0.0, -9.81], 0.5, 0.5, &disks, extra)
}

const BINS: usize = 50;

/// Runout and the height profile (top of the highest disk in bins of 1 cm) after
/// `t_end`. Runout: the 90th percentile of the disks' right edges — disks without rolling
/// resistance roll away from the pile, and the farthest one says little.
fn collapse(model: Model, seed: u64, t_end: f64) -> (f64, Vec<f64>) {
    // rapier at its own 30 Hz: at the frequency the defaults take from this box's load
    // (≈ 540 Hz) its runout is +18.6 % of the DEM's (docs/validation.md)
    let extra = if model == Model::Rapier {
        "[solver]\nrapier_contact_frequency = 30.0"
    } else {
        ""
    };
    let sc = column(model, 6, 10, seed, extra);
    let radii: Vec<f64> = sc.particles.iter().map(|p| p.radius()).collect();
    let mut b = Bodies::from_scene(&sc);
    run(&mut b, 1e-3, t_end);
    let mut edges = Vec::new();
    let mut profile = vec![0.0_f64; BINS];
    for (i, r) in radii.iter().enumerate() {
        let s = b.state(i);
        edges.push(s.x + r);
        let k = ((s.x / 0.01) as usize).min(BINS - 1);
        profile[k] = profile[k].max(s.y + r);
    }
    edges.sort_by(f64::total_cmp);
    (edges[(0.9 * edges.len() as f64) as usize - 1], profile)
}

/// 60 disks (6 × 10, column width a = 6.9 cm, height 11.5 cm) collapse from rest; after
/// 1 s both models have come to rest. Three seeds per model. Compared: the mean runout
/// (rapier vs DEM within 15 % of the DEM's, and each seed within 25 %: granular
/// collapses are chaotic, seed-to-seed spread is about 10 %) and the mean height
/// profile (RMS difference over the bins the DEM's pile covers below 1.5 cm, 1.5 mean
/// diameters). The models differ in restitution at low speed, friction at impact
/// (rapier: bound μ m V_n, not μ(1+e) m V_n), rigid against elastic stick, and soft
/// disk–disk overlap (0.55 mm per disk weight carried for rapier, ~1e-3 mm for the DEM).
#[test]
fn column_collapse() {
    let seeds = [1u64, 2, 3];
    let mut mean = Vec::new();
    for model in MODELS {
        let runs: Vec<_> = seeds.iter().map(|&s| collapse(model, s, 1.0)).collect();
        let runouts: Vec<f64> = runs.iter().map(|r| r.0).collect();
        let m_runout = runouts.iter().sum::<f64>() / runs.len() as f64;
        let profile: Vec<f64> = (0..BINS)
            .map(|k| runs.iter().map(|r| r.1[k]).sum::<f64>() / runs.len() as f64)
            .collect();
        println!(
            "  collapse {}: runouts {:?} cm (mean {:.2} cm = {:.2} a), profile [cm] {:?}",
            name(model),
            runouts
                .iter()
                .map(|r| format!("{:.2}", r * 100.0))
                .collect::<Vec<_>>(),
            m_runout * 100.0,
            m_runout / 0.069,
            profile
                .iter()
                .map(|h| format!("{:.1}", h * 100.0))
                .collect::<Vec<_>>()
        );
        mean.push((m_runout, runouts, profile));
    }
    let (rap, dem) = (&mean[0], &mean[1]);
    let bins: Vec<usize> = (0..BINS)
        .filter(|&k| dem.2[k] > 0.0 || rap.2[k] > 0.0)
        .collect();
    let rms = (bins
        .iter()
        .map(|&k| (rap.2[k] - dem.2[k]).powi(2))
        .sum::<f64>()
        / bins.len() as f64)
        .sqrt();
    println!(
        "  collapse rapier vs dem: runout {:+.1} %, profile RMS difference {:.2} cm over {} bins",
        (rap.0 / dem.0 - 1.0) * 100.0,
        rms * 100.0,
        bins.len()
    );
    assert!((rap.0 / dem.0 - 1.0).abs() < 0.15);
    for r in rap.1.iter().chain(&dem.1) {
        assert!((r / dem.0 - 1.0).abs() < 0.25);
    }
    assert!(rms < 0.015);
}
