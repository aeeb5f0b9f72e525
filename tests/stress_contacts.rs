//! Stability under stress: a particle thrown at 20 m/s at a wall and at another
//! particle (at rest, head-on, a trapping one), with both contact models, without fluid, in
//! gas and in liquid: it stays in the box and never passes through the other (no
//! tunnelling). Checked after every step (tests/common/stress.rs).

mod common;

use common::stress::run_checked;
use sieveflow::case::LoadedCase;
use sieveflow::contact::Partner;

/// A heavy disk (d = 0.1 m, σ = 2000) thrown at 20 m/s along +x at y = 0.3 m; `others` are
/// extra particle tables; `fluid` selects no fluid, a box of gas over liquid to 0.6 m with
/// the throw in the liquid, or the same with the throw in the gas (y = 0.8 m).
fn throw_case(
    model: &str,
    fluid: &str,
    x0: f64,
    v: f64,
    others: &str,
    end: f64,
    sets: &[&str],
) -> LoadedCase {
    let (fluid_text, y) = match fluid {
        "none" => (String::new(), 0.3),
        "liquid" | "gas" => (
            "[fluid]\ncells = [32, 32]\nliquid = { density = 1000.0, viscosity = 0.0 }\n\
             gas = { density = 1.0, viscosity = 0.0 }\n[[fluid.liquid_boxes]]\n\
             min = [0.0, 0.0]\nmax = [1.0, 0.6]\n"
                .to_string(),
            if fluid == "liquid" { 0.3 } else { 0.8 },
        ),
        _ => unreachable!(),
    };
    let others = others.replace("Y", &format!("{y}"));
    let text = format!(
        r#"
[domain]
size = [1.0, 1.0]
gravity = [0.0, -9.81]
[time]
end = {end}
output_interval = {end}
[trapping]
diameter = 0.1
density = 2000.0
stiffness = 5.0e4
damping_ratio = 0.7071068
[moving]
diameter = 0.1
density = 2000.0
[[particles]]
kind = "moving"
center = [{x0}, {y}]
velocity = [{v}, 0.0]
{others}
[contact]
restitution = 0.5
friction = 0.3
model = "{model}"
{fluid_text}
"#
    );
    common::load_text(&text, sets)
}

/// rapier finds a contact at the start of a step (its prediction distance is 2 % of the
/// smallest diameter): a disk approaching at v_n can overlap by up to v_n Δt − prediction at
/// the end of the step it arrives in, before the next step pushes it out. The bound asserted
/// for rapier is that one step's approach, v_n,max Δt_max; the DEM bounds its overlap to
/// `contact.max_overlap` (1 % d) at the impact speed by its choice of stiffness (√2 % head-on).
fn allowed_overlap(model: &str, approach_speed: f64, dt: f64, length: f64) -> f64 {
    match model {
        "rapier" => approach_speed * dt / length,
        _ => 0.015 * 2.0 * 0.05 / length, // 1.5 % of d = 0.1 m
    }
}

/// Both contact models, without fluid (also at a tenth of the step: rapier's overlap
/// scales with Δt), in gas and in liquid.
fn cases() -> Vec<(&'static str, &'static str, &'static [&'static str])> {
    let mut v: Vec<(&str, &str, &[&str])> = Vec::new();
    for model in ["rapier", "dem"] {
        v.push((model, "none", &[]));
        v.push((model, "none", &["time.max_dt=1e-4"]));
        v.push((model, "gas", &[]));
        v.push((model, "liquid", &[]));
    }
    v
}

#[test]
fn a_particle_thrown_at_20_m_s_at_a_wall_stays_in_the_box() {
    for (model, fluid, sets) in cases() {
        {
            // Through liquid the disk (3.2 cells across) loses 18 of its 20 m/s over 0.45 m
            // to drag, so there it starts 0.25 m short of the wall.
            let x0 = if fluid == "liquid" { 0.7 } else { 0.5 };
            let c = throw_case(model, fluid, x0, 20.0, "", 0.1, sets);
            // Hit: rapier reports the contact at a step's end; the DEM's impact lasts less
            // than a step, so also: vx turned from > 1 m/s to < 0 within one step.
            let mut hit_wall = false;
            let mut vx_min = f64::INFINITY;
            let mut vx = 20.0;
            let (sim, st, r) = run_checked(&c, |sim| {
                let b = sim.bodies.as_ref().unwrap();
                hit_wall |= b.contacts().iter().any(|c| c.other == Partner::Wall(3));
                hit_wall |= vx > 1.0 && b.state(0).vx < 0.0;
                vx = b.state(0).vx;
                vx_min = vx_min.min(vx);
            });
            let s = sim.bodies.as_ref().unwrap().state(0);
            let allowed = allowed_overlap(model, 20.0, st.max_dt, 0.05);
            eprintln!(
                "wall, {model}, fluid {fluid} {sets:?}: {} steps, largest wall overlap {:.4} r (allowed {allowed:.3} r), \
                 end x = {:.4} m, vx = {:.3} m/s, smallest vx {vx_min:.3}",
                st.steps, st.wall_overlap, s.x, s.vx
            );
            r.unwrap_or_else(|e| panic!("{model}, {fluid}: {e:?}"));
            assert!(hit_wall, "{model}, {fluid}: never touched the right wall");
            assert!(
                st.wall_overlap < allowed.max(0.02),
                "{model}, {fluid}: overlap {} r with a wall",
                st.wall_overlap
            );
            assert!(vx_min < 0.0, "{model}, {fluid}: did not bounce back");
        }
    }
}

/// `x0 < x1` along the throw at every step: the thrown disk never passes the other one.
/// It was hit when rapier reports the contact at a step's end, or (the DEM resolves an impact
/// of these disks in ≈ 0.1 ms, inside one step) the other disk's x-velocity jumped by more
/// than 2 m/s in one step (a collision gives it 7.5 m/s or more here).
fn assert_no_tunnelling(
    model: &str,
    fluid: &str,
    sets: &[&str],
    name: &str,
    target: &str,
    v_rel: f64,
) {
    let c = throw_case(model, fluid, 0.2, 20.0, target, 0.08, sets);
    let mut order_kept = true;
    let mut jump: f64 = 0.0;
    let mut vx1 = c.scene.particles[1].velocity[0];
    let (sim, mut st, r) = run_checked(&c, |sim| {
        let b = sim.bodies.as_ref().unwrap();
        order_kept &= b.state(0).x < b.state(1).x;
        jump = jump.max((b.state(1).vx - vx1).abs());
        vx1 = b.state(1).vx;
    });
    if jump > 2.0 && !st.touched.contains(&(0, 1)) {
        st.touched.push((0, 1));
    }
    let b = sim.bodies.as_ref().unwrap();
    let allowed = allowed_overlap(model, v_rel, st.max_dt, 0.1);
    eprintln!(
        "{name}, {model}, fluid {fluid} {sets:?}: {} steps, largest pair overlap {:.4} (r1 + r2) (allowed {allowed:.3}), \
         wall {:.4} r, touched {:?}, largest jump of vx1 {jump:.2} m/s, end vx = {:.3}, {:.3} m/s",
        st.steps,
        st.pair_overlap,
        st.wall_overlap,
        st.touched,
        b.state(0).vx,
        b.state(1).vx
    );
    r.unwrap_or_else(|e| panic!("{model}, {fluid}: {e:?}"));
    assert!(
        order_kept,
        "{model}, {fluid}: the thrown disk passed the other"
    );
    assert!(
        st.touched.contains(&(0, 1)),
        "{model}, {fluid}: the other disk was never hit"
    );
    assert!(
        st.pair_overlap < allowed.max(0.01),
        "{model}, {fluid}: overlap {} (r1 + r2)",
        st.pair_overlap
    );
    assert!(st.wall_overlap < allowed_overlap(model, 20.0, st.max_dt, 0.05).max(0.02));
}

#[test]
fn a_particle_thrown_at_20_m_s_at_another_does_not_pass_through_it() {
    let at_rest = "[[particles]]\nkind = \"moving\"\ncenter = [0.5, Y]\n";
    let head_on = "[[particles]]\nkind = \"moving\"\ncenter = [0.7, Y]\nvelocity = [-20.0, 0.0]\n";
    let trapping = "[[particles]]\nkind = \"trapping\"\ncenter = [0.5, Y]\n";
    for (model, fluid, sets) in cases() {
        {
            assert_no_tunnelling(model, fluid, sets, "at rest", at_rest, 20.0);
            assert_no_tunnelling(model, fluid, sets, "head-on", head_on, 40.0);
            assert_no_tunnelling(model, fluid, sets, "trapping", trapping, 20.0);
        }
    }
}
