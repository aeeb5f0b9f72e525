//! Particles in the flow: the physics a user checks first. Set-ups and tolerances
//! are argued in docs/validation.md ("Particles in the flow").

mod common;

/// A 1 m box with liquid up to `level`, one moving disk of diameter 0.1 m.
fn scene(
    cells: usize,
    level: f64,
    density: f64,
    center: [f64; 2],
    end: f64,
    extra: &str,
) -> String {
    format!(
        r#"
[domain]
size = [1.0, 1.0]
gravity = [0.0, -9.81]
[time]
end = {end}
output_interval = {out}
max_dt = 0.001
[fluid]
cells = [{cells}, {cells}]
liquid = {{ density = 1000.0 }}
gas = {{ density = 1.0 }}
{extra}
[[fluid.liquid_boxes]]
min = [0.0, 0.0]
max = [1.0, {level}]
[moving]
diameter = 0.1
density = {density}
[[particles]]
kind = "moving"
center = [{x}, {y}]
"#,
        out = (end / 50.0).min(0.01),
        x = center[0],
        y = center[1],
    )
}

/// Mean accelerations of a disk released at rest in still liquid, over its first 1, 10 and
/// 40 steps (1 ms each; 40 steps move it 2.6 mm, a third of a cell at 128²).
fn early_accelerations(cells: usize, density: f64, sets: &[&str]) -> [f64; 3] {
    let text = scene(cells, 1.0, density, [0.5, 0.5], 0.04, "");
    let loaded = common::load_text(&text, sets);
    let mut sim = sieveflow::sim::Simulation::new(loaded.scene);
    let mut out = [0.0; 3];
    for step in 1..=40 {
        sim.step().unwrap();
        let slot = match step {
            1 => 0,
            10 => 1,
            40 => 2,
            _ => continue,
        };
        out[slot] = sim.bodies.as_ref().unwrap().state(0).vy / sim.t;
    }
    out
}

#[test]
fn released_disk_starts_with_the_added_mass_acceleration() {
    let g = 9.81;
    // Walls 5 d away raise C_a a little: for a cylinder centred in a circular container of
    // radius b, C_a = (b² + R²)/(b² − R²) = 1.020 with b = 0.5 m, R = 0.05 m.
    let ca = (0.25 + 0.0025) / (0.25 - 0.0025);
    for density in [2000.0, 500.0] {
        let r = density / 1000.0;
        let theory = -(r - 1.0) / (r + ca) * g;
        let buoyancy_only = -(r - 1.0) / r * g;
        let runs: Vec<[f64; 3]> = [64, 128, 256]
            .iter()
            .map(|&n| early_accelerations(n, density, &[]))
            .collect();
        let a: Vec<f64> = runs.iter().map(|r| r[0]).collect();
        let err: Vec<f64> = a.iter().map(|x| ((x - theory) / theory).abs()).collect();
        let extrapolated = 2.0 * a[2] - a[1]; // first order in h
        let later = |k: usize| -> Vec<String> {
            runs.iter()
                .map(|r| format!("{:+.1} %", 100.0 * (r[k] / theory - 1.0)))
                .collect()
        };
        eprintln!(
            "σ = {density}: a = {a:?} m/s², theory {theory:.4} (no added mass {buoyancy_only:.4}); errors {err:?}; extrapolated {extrapolated:.4}; \
             mean over 10 steps {:?}, over 40 steps {:?} (64², 128², 256²)",
            later(1),
            later(2)
        );
        assert!(
            err[2] < err[1] && err[1] < err[0],
            "error must fall with the grid: {err:?}"
        );
        // Measured 1.4 / 0.4 / 0.2 % (σ = 2000) and 2.1 / 1.5 / 0.8 % (σ = 500) at 64² /
        // 128² / 256²: the target is 3 % at 128².
        assert!(err[1] < 0.03, "128² error {} > 3 %", err[1]);
        assert!(err[2] < 0.012, "256² error {} > 1.2 %", err[2]);
        assert!(
            ((extrapolated - theory) / theory).abs() < 0.005,
            "extrapolated {extrapolated} vs {theory}"
        );
        // and clearly not the buoyancy-only value
        assert!(((a[2] - buoyancy_only) / buoyancy_only).abs() > 0.2);
        // The no-slip rim's drag slows it below the potential-flow value over the next
        // steps, and less on each finer grid.
        for k in [1, 2] {
            let lag: Vec<f64> = runs.iter().map(|r| 1.0 - r[k] / theory).collect();
            assert!(
                lag.iter().all(|&l| l > 0.0) && lag[2] < lag[1] && lag[1] < lag[0],
                "σ = {density}: mean acceleration over the first steps {lag:?} below theory"
            );
        }
        // Free-slip particles: the first step is the same (the liquid is at rest), and the
        // liquid beside the disk is no longer dragged along after it.
        let slip: Vec<[f64; 3]> = [64, 128, 256]
            .iter()
            .map(|&n| early_accelerations(n, density, &["fluid.particle_surfaces=\"free-slip\""]))
            .collect();
        let lag = |runs: &[[f64; 3]], k: usize| -> Vec<f64> {
            runs.iter().map(|r| 1.0 - r[k] / theory).collect()
        };
        eprintln!(
            "σ = {density}, free-slip: first step {:?}, lag over 10 steps {:?}, over 40 steps {:?} (no-slip {:?})",
            slip.iter().map(|r| r[0]).collect::<Vec<_>>(),
            lag(&slip, 1),
            lag(&slip, 2),
            lag(&runs, 2)
        );
        assert!(
            slip.iter().zip(&runs).all(|(s, r)| s[0] == r[0]),
            "the first step does not depend on the surface condition"
        );
        // Measured over 40 steps: 2.2 / 0.98 / 0.50 % below theory (σ = 2000) and 1.6 / 0.66
        // / 0.35 % (σ = 500) at 64² / 128² / 256², against 16 / 9 / 4 and 26 / 16 / 7 % no-slip.
        let over_40 = lag(&slip, 2);
        assert!(
            over_40[2].abs() < over_40[1].abs()
                && over_40[1].abs() < over_40[0].abs()
                && over_40[1].abs() < 0.012
                && over_40[2].abs() < 0.0065,
            "σ = {density}, free-slip: mean acceleration over 40 steps {over_40:?} below theory"
        );
    }
}

#[test]
fn neutrally_buoyant_disk_stays_put() {
    let text = scene(64, 1.0, 1000.0, [0.5, 0.5], 0.5, "");
    let (sim, frames) = common::run(&common::load_text(&text, &[]));
    let s = sim.bodies.as_ref().unwrap().state(0);
    let drift = ((s.x - 0.5).powi(2) + (s.y - 0.5).powi(2)).sqrt();
    let speed = frames
        .iter()
        .map(|f| f.max_speed.unwrap())
        .fold(0.0, f64::max);
    eprintln!("neutral disk: drift {drift:e} m after 0.5 s, max fluid speed {speed:e} m/s");
    assert!(drift < 1e-6, "drift {drift} m"); // 1e-5 of the diameter
}

/// The centre height of a floating disk (R = 0.05 m, density ratio `s`) in Archimedes'
/// equilibrium in the 1 m wide box holding `liquid` m² of liquid (per unit depth): the
/// submerged segment holds s π R², and the surface stands at `liquid` + s π R².
fn archimedes_centre(s: f64, liquid: f64) -> f64 {
    let r: f64 = 0.05;
    let segment = |depth: f64| {
        // area below the surface of a disk whose centre is `depth` below it
        let wet = (r + depth).clamp(0.0, 2.0 * r);
        r * r * ((r - wet) / r).acos() - (r - wet) * (2.0 * r * wet - wet * wet).sqrt()
    };
    let target = s * std::f64::consts::PI * r * r;
    let (mut lo, mut hi) = (-r, r);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if segment(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    liquid + target - 0.5 * (lo + hi)
}

/// A floating disk of density ratio `s` on a `cells`² grid, `above` m over Archimedes'
/// centre, in liquid to `level`, to t = `end`. The disk cuts its submerged part out of the
/// liquid box (the boxes say where liquid is, the disks take their place), so the liquid,
/// and with it the centre, depend on where the disk is put: three placements, each reading
/// the scene's own liquid volume, bring it within about 10 µm of the centre (the liquid
/// changes by the chord, 0.1 m, times the move).
fn floating_disk(
    cells: usize,
    s: f64,
    above: f64,
    level: f64,
    end: f64,
    sets: &[&str],
) -> sieveflow::case::LoadedCase {
    let load =
        |y: f64| common::load_text(&scene(cells, level, 1000.0 * s, [0.5, y], end, ""), sets);
    load(archimedes_placement(s, level, above, &load) + above)
}

/// Archimedes' centre of a disk of density ratio `s` placed `above` m over it in liquid to
/// `level`, from the liquid volume of the scene `load` builds at each trial height.
fn archimedes_placement(
    s: f64,
    level: f64,
    above: f64,
    load: &dyn Fn(f64) -> sieveflow::case::LoadedCase,
) -> f64 {
    let liquid = |y: f64| {
        let sim = sieveflow::sim::Simulation::new(load(y).scene);
        sim.fluid.as_ref().unwrap().liquid_volume()
    };
    let mut centre = archimedes_centre(s, level);
    for _ in 0..3 {
        centre = archimedes_centre(s, liquid(centre + above));
    }
    centre
}

/// The disk's heights in the frames from `t0` on, and their mean.
fn heights_from(frames: &[sieveflow::summary::Frame], t0: f64) -> (Vec<f64>, f64) {
    let heights: Vec<f64> = frames
        .iter()
        .filter(|f| f.t >= t0)
        .map(|f| f.particles[0].y)
        .collect();
    let mean = heights.iter().sum::<f64>() / heights.len() as f64;
    (heights, mean)
}

/// The floating disks' density ratios σ/ρ (references §3).
const FLOATING_DENSITY_RATIOS: [f64; 3] = [0.25, 0.5, 0.75];

/// Floating disks (`FLOATING_DENSITY_RATIOS`) on a `cells`² grid, released
/// `above` m over Archimedes' centre, the liquid's surface `phase` cells above the grid line
/// at 0.5 m: a viscous liquid (5 Pa s) damps the release, and the gas currents beside the
/// three-phase cells keep a heave going, so the equilibrium is the mean over 2–6 s. Returns,
/// per density, the mean's offset from Archimedes' centre and the heave's standard
/// deviation, in cells.
fn floating_offsets(cells: usize, above: f64, phase: f64) -> Vec<(f64, f64)> {
    let h = 1.0 / cells as f64;
    let level = 0.5 + phase * h;
    FLOATING_DENSITY_RATIOS
        .iter()
        .map(|&s| {
            let loaded =
                floating_disk(cells, s, above, level, 6.0, &["fluid.liquid.viscosity=5.0"]);
            let (_sim, frames) = common::run(&loaded);
            // the liquid volume stays within 1e-10 (the tests below)
            let liquid = frames[0].liquid_volume.unwrap();
            let expected = archimedes_centre(s, liquid);
            let (late, mean) = heights_from(&frames, 2.0);
            let swing = late.iter().fold(0.0f64, |m, y| m.max((y - mean).abs()));
            let spread =
                (late.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / late.len() as f64).sqrt();
            eprintln!(
                "floating disk σ/ρ = {s}, {cells}², released {above} m above: centre {mean:.5} m, Archimedes {expected:.5} m \
                 (liquid {:.6} m²): {:+.3} cells, heave ±{:.3} cells (standard deviation {:.3})",
                liquid,
                (mean - expected) / h,
                swing / h,
                spread / h
            );
            ((mean - expected) / h, spread / h)
        })
        .collect()
}

/// Asserts every offset within `offset` cells and every standard deviation under `heave`.
fn assert_floating(runs: &[(f64, f64)], offset: f64, heave: f64, what: &str) {
    for (&(off, spread), s) in runs.iter().zip(FLOATING_DENSITY_RATIOS) {
        assert!(
            off.abs() < offset,
            "σ/ρ = {s}, {what}: centre {off:+.3} cells from Archimedes' (bound {offset})"
        );
        assert!(
            spread < heave,
            "σ/ρ = {s}, {what}: still heaving, standard deviation {spread:.3} cells"
        );
    }
}

#[test]
fn light_disks_float_at_their_archimedes_draft() {
    // At the draft: measured +0.12, +0.02, +0.04 cells, standard deviations 0.09, 0.01,
    // 0.09 cells. Released 1 cm (0.64 cells) above: +0.06, +0.01, +0.03 cells, standard
    // deviations 0.10, 0.02, 0.19 (docs/validation.md).
    let at = floating_offsets(64, 0.0, 0.0);
    assert_floating(&at, 0.25, 0.3, "released at the draft");
    let dropped = floating_offsets(64, 0.01, 0.0);
    assert_floating(&dropped, 0.25, 0.3, "released 1 cm above");
}

#[test]
#[ignore = "long (about 14 minutes): six 128² runs to 6 s"]
fn light_disks_float_at_their_archimedes_draft_at_128() {
    // With the waterline on a grid line, as at 64²: measured +0.06, +0.05, +0.12 cells,
    // standard deviations 0.08, 0.03, 0.07 cells (docs/validation.md). The issue's quarter
    // cell.
    let on_grid_line = floating_offsets(128, 0.0, 0.0);
    assert_floating(&on_grid_line, 0.25, 0.3, "waterline on a grid line");
    // The waterline a quarter cell above it: +0.07, +0.08, +0.06 cells, standard deviations
    // 0.07, 0.02, 0.04.
    let off_grid_line = floating_offsets(128, 0.0, 0.25);
    assert_floating(
        &off_grid_line,
        0.25,
        0.3,
        "waterline ¼ cell above a grid line",
    );
}

/// A disk of density ratio `s` held at Archimedes' centre by a stiff spring (k = 10⁴ N/m
/// per unit depth, ten times the waterline's hydrostatic stiffness, critically damped), in
/// liquid whose surface lies `phase` cells above the grid line at 0.5 m, on a `cells`²
/// grid, to 2.5 s. The spring holds it within a few hundredths of a cell, so the flow comes
/// to rest around it, and the small displacement δ it settles to (mean over 1–2.5 s) reads
/// the fluid force's imbalance: the scheme's own equilibrium lies δ (k + K)/K from the
/// anchor, K = ρ g c (1 − c/W) with c the waterline chord and W = 1 m the box. Returns that
/// equilibrium's offset from Archimedes' centre, in cells.
fn held_disk_offset(cells: usize, s: f64, phase: f64) -> f64 {
    let (k, r) = (1.0e4, 0.05);
    let h = 1.0 / cells as f64;
    let level = 0.5 + phase * h;
    let text = |y: f64| {
        scene(cells, level, 1000.0 * s, [0.5, y], 2.5, "")
            .replace(
                "[moving]",
                &format!("[trapping]\nstiffness = {k}\ndamping_ratio = 1.0\nrest_length = 0.0"),
            )
            .replace(
                "kind = \"moving\"",
                &format!("kind = \"trapping\"\nanchor = [0.5, {y}]"),
            )
    };
    let load = |y: f64| common::load_text(&text(y), &["fluid.liquid.viscosity=5.0"]);
    let anchor = archimedes_placement(s, level, 0.0, &load);
    let (sim, frames) = common::run(&load(anchor));
    let liquid = frames[0].liquid_volume.unwrap();
    let expected = archimedes_centre(s, liquid);
    // the waterline: the liquid and the disk's submerged part over the box's 1 m width
    let waterline = liquid + s * std::f64::consts::PI * r * r;
    // gas in the fluid part of the cut cells wholly below the waterline, at the end
    let gas_below = {
        let f = sim.fluid.as_ref().unwrap();
        let g = *f.grid();
        let (phi, alpha) = (f.liquid_fraction(), f.solid_fraction());
        let mut gas = 0.0;
        for j in 0..g.ny {
            if (j as f64 + 1.0) * h > waterline + 1e-9 {
                break;
            }
            for i in 0..g.nx {
                let c = g.c(i, j);
                if alpha[c] > 0.0 && alpha[c] < 1.0 {
                    gas += (1.0 - alpha[c]) * (1.0 - phi[c]) * h * h;
                }
            }
        }
        gas
    };
    let (_, mean) = heights_from(&frames, 1.0);
    let depth = waterline - expected; // of the centre below the waterline
    let chord = 2.0 * (r * r - depth * depth).max(0.0).sqrt();
    let stiffness = 1000.0 * 9.81 * chord * (1.0 - chord);
    let equilibrium = anchor + (mean - anchor) * (k + stiffness) / stiffness;
    let offset = (equilibrium - expected) / h;
    eprintln!(
        "held disk σ/ρ = {s}, {cells}², waterline {phase} cells above a grid line: moved {:+.4} cells, \
         equilibrium {offset:+.3} cells from Archimedes'; gas in the cut cells below the waterline {gas_below:.2e} m² \
         ({:+.3} cells of draft)",
        (mean - anchor) / h,
        gas_below / chord / h
    );
    offset
}

/// The held disks' waterline phases, in cells above a grid line.
const WATERLINE_PHASES: [f64; 4] = [0.0, 0.25, 0.5, 0.75];

#[test]
fn held_disks_feel_archimedes_buoyancy_wherever_the_waterline_lies() {
    // Measured (docs/validation.md), at the waterline phases 0, ¼, ½, ¾: σ/ρ = 0.25 −0.05,
    // +0.09, +0.10, +0.11 cells; 0.5 +0.01, +0.06, +0.02, −0.04; 0.75 −0.02, −0.00, −0.06,
    // −0.15. The bound is the issue's quarter cell.
    let mut worst: f64 = 0.0;
    for s in FLOATING_DENSITY_RATIOS {
        for phase in WATERLINE_PHASES {
            worst = worst.max(held_disk_offset(64, s, phase).abs());
        }
    }
    assert!(
        worst < 0.25,
        "64²: a held disk's equilibrium {worst:.3} cells from Archimedes'"
    );
}

#[test]
#[ignore = "long (about 5 minutes): three 128² runs to 2.5 s"]
fn held_disks_feel_archimedes_buoyancy_wherever_the_waterline_lies_at_128() {
    // The deepest-floating disk (σ/ρ = 0.75), with the waterline ¼, ½, ¾ of a cell above a
    // grid line: measured +0.04, +0.02, +0.05 cells. On the grid line the held reading does
    // not settle at 128² (−0.39 cells over 1–2.5 s, +0.50 over 2–6 s: a mean displacement of
    // ±0.03 cells read 14-fold), so it is not asserted there; the free disk is
    // (`light_disks_float_at_their_archimedes_draft_at_128`: +0.12 cells).
    for &phase in &WATERLINE_PHASES[1..] {
        let offset = held_disk_offset(128, 0.75, phase);
        assert!(
            offset.abs() < 0.25,
            "128², waterline {phase} cells above a grid line: {offset:+.3} cells"
        );
    }
}

#[test]
fn heavy_disk_settles_and_rests_on_the_floor() {
    let text = scene(64, 0.5, 2000.0, [0.5, 0.25], 1.5, "");
    let (_sim, frames) = common::run(&common::load_text(&text, &[]));
    let late: Vec<_> = frames
        .iter()
        .filter(|f| f.t >= 1.0)
        .map(|f| f.particles[0])
        .collect();
    let (first, last) = (late[0], late[late.len() - 1]);
    let creep = ((last.x - first.x).powi(2) + (last.y - first.y).powi(2)).sqrt();
    let jitter = late
        .iter()
        .map(|p| p.vy.abs().max(p.vx.abs()))
        .fold(0.0, f64::max);
    eprintln!("settled disk: y = {:.5} m (R = 0.05), creep {creep:.2e} m over 0.5 s, max speed {jitter:.2e} m/s", last.y);
    // rapier's allowed overlap is 0.5 % of a diameter: the centre sits within 1 mm of R.
    assert!((last.y - 0.05).abs() < 1e-3, "rests at y = {}", last.y);
    assert!(creep < 1e-4, "creeps {creep} m in 0.5 s");
    assert!(jitter < 1e-2, "jitters at {jitter} m/s");
}

#[test]
fn liquid_volume_is_conserved_as_a_disk_falls_through_the_surface() {
    // both surface conditions: the free-slip one advects the fluid's own momentum
    let free_slip = ["fluid.particle_surfaces=\"free-slip\""];
    for (n, sets) in [(32, &[][..]), (64, &[][..]), (64, &free_slip[..])] {
        let text = scene(n, 0.4, 2000.0, [0.5, 0.6], 0.6, "");
        let (sim, frames) = common::run(&common::load_text(&text, sets));
        let fluid = sim.fluid.as_ref().unwrap();
        // The liquid outside the solid, Σ φ (1 − α) h²: the VOF carries ψ = φ (1 − α)
        // and the liquid the disk covers moves aside (fluid/displace.rs), so only
        // round-off changes it.
        let v0 = frames[0].liquid_volume.unwrap();
        let worst = frames
            .iter()
            .map(|f| (f.liquid_volume.unwrap() - v0).abs() / v0)
            .fold(0.0, f64::max);
        // φ, the liquid fraction of each cell's fluid part, stays in [0, 1] unclipped
        // (within the settling's slack of 1e-13 h² over the fluid part).
        let (phi, alpha) = (fluid.liquid_fraction(), fluid.solid_fraction());
        let outside = phi
            .iter()
            .zip(alpha)
            .filter(|(_, &a)| a < 1.0 - 1e-3)
            .map(|(&f, _)| (-f).max(f - 1.0))
            .fold(0.0, f64::max);
        let y_end = frames.last().unwrap().particles[0].y;
        eprintln!("{n}² {sets:?}, falling disk (to y = {y_end:.3}): liquid volume drift {worst:.2e}, φ outside [0, 1] by {outside:.1e}");
        assert!(
            y_end < 0.3,
            "the disk should have crossed the surface (y = {y_end})"
        );
        assert!(worst < 1e-10, "{n}²: liquid volume drift {worst:e}");
        assert!(outside < 1e-9, "{n}²: φ outside [0, 1] by {outside:e}");
    }
}

/// Σ ρ_f u_f h² over the x-faces: the x-momentum of fluid + solids in the one-fluid model.
fn grid_momentum_x(f: &sieveflow::fluid::Fluid) -> f64 {
    let g = *f.grid();
    let rho = f.mixture_density();
    let u = f.u_faces();
    let mut p = 0.0;
    for j in 0..g.ny {
        for i in 1..g.nx {
            p += 0.5 * (rho[g.c(i - 1, j)] + rho[g.c(i, j)]) * u[g.u(i, j)];
        }
    }
    p * g.cell_area()
}

/// A disk (σ = 2000, d = 0.1 m) launched at v₀ = 0.5 m/s in a liquid-filled 1 m box without
/// gravity, from x = 0.4 m to t = `end` on an n² grid: its speed after the first step, at
/// `settled` and at `end`, and the momentum identity's worst relative error (below), with
/// the mixture's momentum and with the fluid's own (`Fluid::fluid_momentum_x`).
fn launched_disk(n: usize, settled: f64, end: f64, sets: &[&str]) -> [f64; 5] {
    let (sigma, rho, v0) = (2000.0, 1000.0, 0.5);
    let volume = std::f64::consts::PI * 0.05 * 0.05;
    let text = scene(n, 1.0, sigma, [0.4, 0.5], end, "");
    let mut all = vec![
        "domain.gravity=[0.0, 0.0]",
        "particles[0].velocity=[0.5, 0.0]",
    ];
    all.extend_from_slice(sets);
    let loaded = common::load_text(&text, &all);
    let mut sim = sieveflow::sim::Simulation::new(loaded.scene);
    let (mut worst_identity, mut worst_fluid_identity): (f64, f64) = (0.0, 0.0);
    let (mut v_first, mut v_settled) = (None, None);
    while sim.t < end - 1e-12 {
        sim.step().unwrap();
        let vp = sim.bodies.as_ref().unwrap().state(0).vx;
        v_first.get_or_insert(vp);
        if sim.t >= settled - 1e-12 {
            v_settled.get_or_insert(vp);
        }
        let fluid = sim.fluid.as_ref().unwrap();
        let scale = sigma * volume * v0;
        let p = grid_momentum_x(fluid);
        worst_identity = worst_identity.max((p - (sigma - rho) * volume * vp).abs() / scale);
        let p = fluid.fluid_momentum_x() + sigma * volume * vp;
        worst_fluid_identity =
            worst_fluid_identity.max((p - (sigma - rho) * volume * vp).abs() / scale);
    }
    let v_end = sim.bodies.as_ref().unwrap().state(0).vx;
    let (v_first, v_settled) = (v_first.unwrap(), v_settled.unwrap());
    [
        v_first,
        v_settled,
        v_end,
        worst_identity,
        worst_fluid_identity,
    ]
}

#[test]
fn momentum_in_a_closed_full_box_is_what_the_walls_allow() {
    // No gravity, a liquid-filled box, a disk (σ = 2000) launched at 0.5 m/s. The walls
    // make ∫u dV = 0 (incompressible, no penetration), so the total momentum of liquid +
    // disk must be (σ − ρ) V v_p at every instant; the impulsive start gives the disk
    // v = σ v₀/(σ + C_a ρ) (the liquid takes its added mass along); inviscid, it then
    // coasts (d'Alembert). The coasting is measured from t = 0.02 s, once the liquid in the
    // cut cells has been set moving, to 0.12 s.
    let (sigma, rho, v0) = (2000.0, 1000.0, 0.5);
    let ca = (0.25 + 0.0025) / (0.25 - 0.0025);
    let expected_start = sigma * v0 / (sigma + ca * rho);
    let (settled, end) = (0.02, 0.12);
    let mut runs = Vec::new();
    for n in [64, 128, 256] {
        let [v1, v2, v_end, worst_identity, _] = launched_disk(n, settled, end, &[]);
        let start_err = (v1 - expected_start).abs() / expected_start;
        let settled_err = (v2 - expected_start) / expected_start;
        let coast_loss = (v2 - v_end) / v2;
        eprintln!(
            "{n}²: first step {v1:.4} m/s ({:+.1} % from theory {expected_start:.4}), at {settled} s {v2:.4} ({:+.1} %), \
             {:.1} % lost from {settled} to {end} s, momentum identity off by ≤ {:.2} % of σVv₀",
            100.0 * (v1 - expected_start) / expected_start,
            100.0 * settled_err,
            100.0 * coast_loss,
            100.0 * worst_identity
        );
        runs.push((start_err, coast_loss, worst_identity));
    }
    // Measured (docs/validation.md); the bounds are the measured values with ~20 % margin.
    // The identity and the impulsive start are first order in h and must fall with the
    // grid (the start 2.2 / 1.4 / 0.7 % below theory at 64² / 128² / 256²).
    let falls = |k: fn(&(f64, f64, f64)) -> f64| runs.windows(2).all(|w| k(&w[1]) < k(&w[0]));
    let finest = runs[2];
    assert!(
        falls(|r| r.0) && runs[0].0 < 0.027 && finest.0 < 0.009,
        "impulsive start: {runs:?}"
    );
    assert!(
        falls(|r| r.2) && finest.2 < 0.013,
        "momentum identity: {runs:?}"
    );
    // The blend makes the disk's surface no-slip, and the disk feels that surface's drag: a
    // coasting disk slows down, the loss falling with the grid towards ≈ 2.5 % per 0.1 s.
    assert!(falls(|r| r.1) && finest.1 < 0.08, "coasting loss: {runs:?}");
}

#[test]
fn a_free_slip_disk_coasts_in_inviscid_liquid() {
    // The same launch with `fluid.particle_surfaces = "free-slip"`: the liquid beside the
    // disk keeps its own velocity through the blend, and the momentum advection carries
    // it with its own mass (docs/method.md, "Free-slip particles"). d'Alembert: no drag.
    let (settled, end) = (0.02, 0.12);
    let expected_start = 2000.0 * 0.5 / (2000.0 + (0.25 + 0.0025) / (0.25 - 0.0025) * 1000.0);
    let mut runs = Vec::new();
    for n in [64, 128, 256] {
        let [v1, v2, v_end, _, identity] =
            launched_disk(n, settled, end, &["fluid.particle_surfaces=\"free-slip\""]);
        let start = (v1 - expected_start) / expected_start;
        let kept = (v2 - expected_start) / expected_start;
        let loss = (v2 - v_end) / v2;
        eprintln!(
            "{n}²: first step {v1:.4} m/s ({:+.1} % from theory), at {settled} s {v2:.4} ({:+.1} %), {:.2} % lost from {settled} to {end} s, \
             momentum identity (the fluid's own) off by ≤ {:.3} % of σVv₀",
            100.0 * start,
            100.0 * kept,
            100.0 * loss,
            100.0 * identity
        );
        runs.push((start, kept, loss, identity));
    }
    // Measured: the first step 3.9 / 2.4 / 1.3 % above theory (Eq. 4 alone, no rim),
    // the speed at 0.02 s within 0.5 % of it, the loss 3.27 / 1.81 / 0.95 % per 0.1 s
    // (observed order 0.85, 0.93); the momentum identity, with the fluid's own velocity,
    // within 0.126 / 0.033 / 0.023 % of σVv₀ (no-slip: 3.4 / 1.9 / 1.0 % with the
    // mixture's). Bounds: the measured values with ~20 % margin; start, loss and identity
    // fall with the grid, the loss by at least a factor 0.65 per halving of h, and under
    // 1 % per 0.1 s at 25.6 cells per diameter: the fraction-weighted boundary is first
    // order (docs/method.md, "Free-slip particles"), and that is the grid where it meets 1 %.
    let falls = |k: fn(&(f64, f64, f64, f64)) -> f64| runs.windows(2).all(|w| k(&w[1]) < k(&w[0]));
    assert!(falls(|r| r.0) && runs[2].0 < 0.016, "first step: {runs:?}");
    assert!(
        runs.iter().all(|r| r.1.abs() < 0.007),
        "speed at {settled} s: {runs:?}"
    );
    assert!(
        runs.windows(2).all(|w| w[1].2 < 0.65 * w[0].2) && runs[1].2 < 0.022 && runs[2].2 < 0.010,
        "coasting loss: {runs:?}"
    );
    assert!(
        falls(|r| r.3) && runs[1].3 < 4e-4 && runs[2].3 < 3e-4,
        "momentum identity: {runs:?}"
    );
}

/// The drag coefficient 2F_x/(ρU²d) of a frame's first particle, a disk of d = 0.1 m in
/// liquid of ρ = 1000 kg/m³ at the stream speed `speed` (both cylinder cases).
fn drag_coefficient(f: &sieveflow::summary::ParticleFrame, speed: f64) -> f64 {
    2.0 * f.fx.unwrap() / (1000.0 * speed * speed * 0.1)
}

/// The frames of cases/cylinder_inviscid.toml on an n × n/2 grid, with `particle_surfaces`
/// as given and the further `sets`.
fn inviscid_channel(n: usize, surfaces: &str, sets: &[&str]) -> Vec<sieveflow::summary::Frame> {
    let cells = format!("fluid.cells=[{n}, {}]", n / 2);
    let surfaces = format!("fluid.particle_surfaces=\"{surfaces}\"");
    let mut all = vec![cells.as_str(), surfaces.as_str()];
    all.extend_from_slice(sets);
    common::run(&common::load("cylinder_inviscid", &all)).1
}

/// The mean drag coefficient 2F_x/(ρU²d) over t = 0.3–0.5 s of cases/cylinder_inviscid.toml's
/// fixed cylinder, on an n × n/2 grid, with `particle_surfaces` as given.
fn inviscid_cylinder_drag(n: usize, surfaces: &str) -> f64 {
    let frames = inviscid_channel(n, surfaces, &[]);
    let late: Vec<f64> = frames
        .iter()
        .filter(|f| f.t >= 0.3 - 1e-9)
        .map(|f| drag_coefficient(&f.particles[0], 0.33))
        .collect();
    late.iter().sum::<f64>() / late.len() as f64
}

#[test]
fn a_fixed_free_slip_cylinder_in_an_inviscid_stream_feels_a_drag_that_vanishes_at_first_order() {
    // d'Alembert: potential flow past a cylinder exerts no drag, in a channel too. The drag
    // the scheme gives is its own error: measured C_D 0.691 / 0.373 / 0.196 at 6.4 / 12.8 /
    // 25.6 cells per diameter (observed order 0.89, 0.93), steady from 0.2 s on. The no-slip
    // blend in the same inviscid stream grows a wake instead: C_D 1.76 at 12.8 cells per
    // diameter and rising. Bounds: ~20 % above the measured values; the drag must fall by a
    // factor of at least 1.7 per halving of h (first order is 2).
    let drag: Vec<f64> = [64, 128, 256]
        .iter()
        .map(|&n| inviscid_cylinder_drag(n, "free-slip"))
        .collect();
    let no_slip = inviscid_cylinder_drag(128, "no-slip");
    eprintln!("C_D at 6.4 / 12.8 / 25.6 cells per diameter: {drag:.4?} (free-slip); {no_slip:.4} at 12.8 (no-slip)");
    assert!(
        drag.windows(2).all(|w| w[1] > 0.0 && w[1] < w[0] / 1.7),
        "free-slip drag should fall at first order: {drag:?}"
    );
    assert!(drag[1] < 0.45 && drag[2] < 0.23, "free-slip drag: {drag:?}");
    assert!(
        no_slip > 3.0 * drag[1],
        "no-slip {no_slip} against free-slip {}",
        drag[1]
    );
}

#[test]
fn a_disk_carried_by_an_inviscid_stream_keeps_its_speed() {
    // The same channel and stream, the cylinder set free and moving with the stream from
    // x = 0.3 m: with no speed relative to the liquid it feels no force, and nothing in the
    // scheme brakes it while it crosses the grid (21 cells at 128² by 0.5 s) and its cut
    // cells change every step. The drag of the two tests above comes with a disk's speed
    // relative to the liquid, not with its speed over the grid. Measured: the velocity stays
    // within 1.1e-12 m/s of the stream's at 64² and 128², either surface, σ = 2000 kg/m³
    // (σ = 1000 the same); the bound, 1e-10 m/s, is round-off over the run's steps.
    for surfaces in ["free-slip", "no-slip"] {
        for n in [64, 128] {
            let set_free = [
                "particles[0].kind=\"moving\"",
                "moving.diameter=0.1",
                "moving.density=2000.0",
                "particles[0].center=[0.3, 0.25]",
                "particles[0].velocity=[0.33, 0.0]",
            ];
            let frames = inviscid_channel(n, surfaces, &set_free);
            let worst = frames
                .iter()
                .map(|f| {
                    let p = &f.particles[0];
                    (p.vx - 0.33).abs().max(p.vy.abs())
                })
                .fold(0.0, f64::max);
            let end = frames.last().unwrap().particles[0].x;
            eprintln!(
                "{surfaces}, {n}²: speed off the stream's by ≤ {worst:.1e} m/s, at x = {end:.4} m by 0.5 s"
            );
            assert!(worst < 1e-10, "{surfaces}, {n}²: off by {worst:e} m/s");
            assert!(
                (end - (0.3 + 0.33 * 0.5)).abs() < 1e-9,
                "{surfaces}, {n}²: x = {end}"
            );
        }
    }
}

#[test]
fn liquid_volume_is_conserved_with_two_hundred_disks_carried_into_the_porous_wall() {
    // fig3's dam break and porous wall, its four moving disks replaced by 200 of d = 0.02 m
    // (2.6 cells at 128²) filling the column 0.01 m apart; to t = 0.35 s the surge carries
    // them into the wall, crowding its cut cells.
    let fig3 = std::fs::read_to_string(common::case_path("fig3")).unwrap();
    let mut text = fig3[..fig3.find("[[particles]]\nkind = \"moving\"").unwrap()].to_string();
    for a in 0..10 {
        for b in 0..20 {
            text += &format!(
                "[[particles]]\nkind = \"moving\"\ndiameter = 0.02\ncenter = [{}, {}]\n",
                0.015 + 0.03 * a as f64,
                0.015 + 0.03 * b as f64
            );
        }
    }
    let loaded = common::load_text(&text, &["time.end=0.35"]);
    let (sim, frames) = common::run(&loaded);
    let v0 = frames[0].liquid_volume.unwrap();
    let worst = frames
        .iter()
        .map(|f| (f.liquid_volume.unwrap() - v0).abs() / v0)
        .fold(0.0, f64::max);
    let fluid = sim.fluid.as_ref().unwrap();
    let outside = fluid
        .liquid_fraction()
        .iter()
        .zip(fluid.solid_fraction())
        .filter(|(_, &a)| a < 1.0 - 1e-3)
        .map(|(&f, _)| (-f).max(f - 1.0))
        .fold(0.0, f64::max);
    let at_wall = frames
        .last()
        .unwrap()
        .particles
        .iter()
        .filter(|p| p.x > 0.5)
        .count();
    eprintln!("200 disks: liquid volume drift {worst:.2e}, φ outside [0, 1] by {outside:.1e}, {at_wall} disks past x = 0.5 m");
    assert!(
        at_wall >= 20,
        "the surge should carry disks to the wall ({at_wall})"
    );
    assert!(worst < 1e-10, "liquid volume drift {worst:e}");
    assert!(outside < 1e-9, "φ outside [0, 1] by {outside:e}");
}

/// Drag coefficient 2F_x/(ρU²d) of cases/cylinder_re20.toml's fixed cylinder after `end`
/// seconds at 7.8 cells per diameter.
fn cylinder_drag(rim_momentum: bool, end: f64) -> f64 {
    let rim = format!("solver.rim_momentum={rim_momentum}");
    let end = format!("time.end={end}");
    let loaded = common::load("cylinder_re20", &["fluid.cells=[172, 32]", &rim, &end]);
    let (_, frames) = common::run(&loaded);
    let f = frames.last().unwrap().particles[0];
    drag_coefficient(&f, 0.2)
}

#[test]
fn a_fixed_cylinder_feels_the_benchmark_drag_with_the_rim_momentum() {
    // Schäfer & Turek (1996), 2D-1 (Re = 20): C_D in [5.57, 5.59]. Measured at 7.8 cells
    // per diameter to 2 s (docs/validation.md, "Flow around a cylinder"): 4.20 from Eq. 4
    // alone, 6.17 with the rim's momentum, which comes within 0.1 % of the reference at 15.6
    // cells per diameter and 0.8 % at 31.2 (to 6 s).
    let reference = 5.58;
    let alone = cylinder_drag(false, 2.0);
    let with_rim = cylinder_drag(true, 2.0);
    eprintln!("C_D at 7.8 cells per diameter: {alone:.4} (Eq. 4 alone), {with_rim:.4} (with the rim's momentum), reference {reference}");
    assert!(
        (with_rim - reference).abs() < 0.12 * reference,
        "with the rim's momentum C_D = {with_rim}"
    );
    assert!((with_rim - reference).abs() < (alone - reference).abs());
}
