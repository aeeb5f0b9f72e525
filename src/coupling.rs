//! Solid and fluid coupled as in MICS (docs/method.md, "How the solid and the fluid are
//! coupled"): the disks are one more phase of the same flow.
//!
//! - `rasterize`: the solid fraction α of every cell and every staggered face, from each
//!   disk's geometry, only in the cells near it, each set scaled to the disk's exact area;
//!   the solid mass Σ α_k σ_k of the cells and the faces, and each face's share n² of the
//!   boundary's normal, for the projection's face densities (fluid/laminate.rs).
//! - `fluid_forces`: Eq. 4 on the staggered faces, f_i = Σ_faces α_f h² σ_k a_i, with a_i
//!   the acceleration the projection gives the solid part of each face (−(1/σ) ∂p/∂x_i
//!   along the boundary, the face's own across it) plus the viscous increment; with
//!   viscosity the torque Σ r × f_face as well (pressure through a disk's centre exerts
//!   none).
//! - `impose_rigid_velocity`: u* ← (1 − α_f) u* + α_f (v + ω × (x − x_c)) on the faces a
//!   disk covers, before the projection, with (v, ω) the disk's free motion over the step
//!   (gravity and its spring, no fluid force): the projection then treats the solid as a
//!   heavy fluid moving with the body, its pressure gives Eq. 4, and the field it leaves
//!   is divergence-free, so φ is always advected by a solenoidal velocity (docs/method.md,
//!   steps 3–7, with step 6 moved ahead of the projection: one pressure solve per step).
//! - The rim's momentum, with `Scene::rim_momentum`: the blend also moves the liquid in
//!   the fluid part of each cut face, by α_f (u_rigid − u*), and the momentum it takes from
//!   that liquid, Σ (1 − α_f) ρ_fluid α_f (u* − u_rigid) h², goes to the disk (action and
//!   reaction): Eq. 4 sees only the solid part's accelerations, and without this the
//!   liquid loses momentum to the disk that the disk never receives. Shared as in an
//!   inelastic exchange, m/(m + m_rim), so a disk lighter than the liquid its blend moves
//!   cannot overshoot it (docs/method.md, "The rim's momentum, added to Eq. 4").

use crate::contact::Bodies;
use crate::fluid::laminate::{cut_face, face_fluid_density, normal_share, solid_mobility};
use crate::fluid::Fluid;
use serde::{Deserialize, Serialize};

/// Sub-samples per cell side for cells the disk boundary cuts (area error ≲ 1/(2·8²)).
const SUBSAMPLES: usize = 8;

/// Area fraction of the square [x0, x0+h] × [y0, y0+h] inside the disk (centre c, radius r).
fn disk_square_fraction(cx: f64, cy: f64, r: f64, x0: f64, y0: f64, h: f64) -> f64 {
    let (mx, my) = (x0 + 0.5 * h, y0 + 0.5 * h);
    let d = ((mx - cx).powi(2) + (my - cy).powi(2)).sqrt();
    let half_diag = std::f64::consts::FRAC_1_SQRT_2 * h;
    if d >= r + half_diag {
        return 0.0;
    }
    if d <= r - half_diag {
        return 1.0;
    }
    let step = h / SUBSAMPLES as f64;
    let mut inside = 0usize;
    for a in 0..SUBSAMPLES {
        let y = y0 + (a as f64 + 0.5) * step - cy;
        for b in 0..SUBSAMPLES {
            let x = x0 + (b as f64 + 0.5) * step - cx;
            if x * x + y * y <= r * r {
                inside += 1;
            }
        }
    }
    inside as f64 / (SUBSAMPLES * SUBSAMPLES) as f64
}

/// Scales the cut entries (α < 1) of one footprint list so that Σ α = `area` (in cells).
fn scale_to_area(list: &mut [(usize, f64)], area: f64) {
    let (mut full, mut cut) = (0.0, 0.0);
    for &(_, a) in list.iter() {
        if a >= 1.0 {
            full += 1.0;
        } else {
            cut += a;
        }
    }
    if cut > 0.0 {
        let scale = ((area - full) / cut).max(0.0);
        for (_, a) in list.iter_mut() {
            if *a < 1.0 {
                *a = (*a * scale).min(1.0);
            }
        }
    }
}

/// The cells (and faces) one disk covers, with their fractions; reused every step.
#[derive(Default, Serialize, Deserialize)]
struct Footprint {
    cells: Vec<(usize, f64)>,
    u_faces: Vec<(usize, f64)>,
    v_faces: Vec<(usize, f64)>,
    /// The momentum per time the last blend took from the liquid in the cut faces, and its
    /// moment about the centre ([N, N, N m] per unit depth): added to Eq. 4.
    rim: [f64; 3],
    /// The liquid mass the last blend moved, Σ (1 − α_f) ρ_f α_f h², in x and y, and its
    /// moment of inertia about the centre [kg, kg, kg m² per unit depth].
    rim_mass: [f64; 3],
}

/// One footprint per slot of the particle store.
#[derive(Serialize, Deserialize)]
pub struct Coupling {
    footprints: Vec<Footprint>,
    /// Add the rim's momentum to Eq. 4 (`Scene::rim_momentum`).
    rim_momentum: bool,
}

impl Coupling {
    pub fn new(bodies: &Bodies, rim_momentum: bool) -> Self {
        Coupling {
            footprints: (0..bodies.len()).map(|_| Footprint::default()).collect(),
            rim_momentum,
        }
    }

    /// Footprints held (one per slot).
    pub fn len(&self) -> usize {
        self.footprints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.footprints.is_empty()
    }

    /// A disk was appended to the store: α at its position on the next `rasterize`. Its
    /// footprint, and the grid's lists of covered cells, get room for the most cells it can
    /// cover, so no later step allocates for it.
    pub fn inserted(&mut self, bodies: &Bodies, fluid: &mut Fluid) {
        let r = bodies.particles.props(bodies.len() - 1).radius;
        let side = (2.0 * r / fluid.grid().h).ceil() as usize + 4; // the box `rasterize` scans
        let most = side * side;
        self.footprints.push(Footprint {
            cells: Vec::with_capacity(most),
            u_faces: Vec::with_capacity(most),
            v_faces: Vec::with_capacity(most),
            rim: [0.0; 3],
            rim_mass: [0.0; 3],
        });
        let all: usize = self.footprints.iter().map(|f| f.cells.capacity()).sum();
        let solids = fluid.solids_mut();
        solids
            .covered
            .reserve(all.saturating_sub(solids.covered.len()));
        // what was covered, plus what removals vacate before the next settling
        solids
            .vacated
            .reserve((2 * all).saturating_sub(solids.vacated.len()));
    }

    /// The disk in `slot` leaves: its solid fraction and mass leave the grid now, and the
    /// fluid around takes its place (the caller re-rasterizes the rest, which may share
    /// its cells, and settles the liquid: `Fluid::solids_moved`).
    pub fn removing(&mut self, slot: usize, fluid: &mut Fluid) {
        let fp = self.footprints.remove(slot);
        for &(c, a) in &fp.cells {
            fluid.vacate(c, a);
        }
        let solids = fluid.solids_mut();
        for &(c, _) in &fp.cells {
            solids.cell[c] = 0.0;
            solids.mass[c] = 0.0;
            solids.vacated.push(c);
        }
        for &(f, _) in &fp.u_faces {
            solids.u_face[f] = 0.0;
            solids.u_mass[f] = 0.0;
            solids.u_flux[f] = 0.0;
        }
        for &(f, _) in &fp.v_faces {
            solids.v_face[f] = 0.0;
            solids.v_mass[f] = 0.0;
            solids.v_flux[f] = 0.0;
        }
    }

    /// α of every cell and face from the disks' current positions (docs/method.md, step 1–2),
    /// and the disks' own volume flux through each face, Σ α_f u_rigid, from their velocities.
    pub fn rasterize(&mut self, bodies: &Bodies, fluid: &mut Fluid) {
        let g = *fluid.grid();
        let (nx, ny, h) = (g.nx, g.ny, g.h);
        // Clear only what the disks covered last time.
        {
            let solids = fluid.solids_mut();
            solids.vacated.extend_from_slice(solids.covered);
            solids.covered.clear();
            for fp in &self.footprints {
                for &(c, _) in &fp.cells {
                    solids.cell[c] = 0.0;
                    solids.mass[c] = 0.0;
                }
                for &(f, _) in &fp.u_faces {
                    solids.u_face[f] = 0.0;
                    solids.u_mass[f] = 0.0;
                    solids.u_flux[f] = 0.0;
                }
                for &(f, _) in &fp.v_faces {
                    solids.v_face[f] = 0.0;
                    solids.v_mass[f] = 0.0;
                    solids.v_flux[f] = 0.0;
                }
            }
        }
        for (k, fp) in self.footprints.iter_mut().enumerate() {
            let s = bodies.state(k);
            let p = bodies.particles.props(k);
            let (r, sigma) = (p.radius, p.density);
            fp.cells.clear();
            fp.u_faces.clear();
            fp.v_faces.clear();
            let lo = |x: f64| ((x - r) / h - 1.0).floor().max(0.0) as usize;
            let hi = |x: f64, n: usize| (((x + r) / h + 1.0).ceil() as usize).min(n);
            let (i0, i1, j0, j1) = (lo(s.x), hi(s.x, nx), lo(s.y), hi(s.y, ny));
            for j in j0..j1 {
                for i in i0..i1 {
                    let a = disk_square_fraction(s.x, s.y, r, i as f64 * h, j as f64 * h, h);
                    if a > 0.0 {
                        fp.cells.push((g.c(i, j), a));
                    }
                }
            }
            // u-face control volumes: squares centred on (i h, (j + ½) h). Those of the
            // boundary faces hold no velocity to move: what of the disk lies in their inner
            // halves is left out of the faces' share of its area.
            let [mut beside_u, mut beside_v] = [0.0; 2];
            for j in j0..j1 {
                for i in i0..=i1.min(nx) {
                    let a =
                        disk_square_fraction(s.x, s.y, r, (i as f64 - 0.5) * h, j as f64 * h, h);
                    if a > 0.0 {
                        if i == 0 || i == nx {
                            beside_u += a;
                        } else {
                            fp.u_faces.push((g.u(i, j), a));
                        }
                    }
                }
            }
            for j in j0..=j1.min(ny) {
                for i in i0..i1 {
                    let a =
                        disk_square_fraction(s.x, s.y, r, i as f64 * h, (j as f64 - 0.5) * h, h);
                    if a > 0.0 {
                        if j == 0 || j == ny {
                            beside_v += a;
                        } else {
                            fp.v_faces.push((g.v(i, j), a));
                        }
                    }
                }
            }
            // Σ α h² is the disk's exact area π r² on the cells and on each set of faces:
            // the solid mass in the grid, and in the projection, is the body's mass
            // (neutral buoyancy holds exactly).
            let area = std::f64::consts::PI * r * r / (h * h);
            scale_to_area(&mut fp.cells, area);
            scale_to_area(&mut fp.u_faces, area - beside_u);
            scale_to_area(&mut fp.v_faces, area - beside_v);
            let solids = fluid.solids_mut();
            for &(c, a) in &fp.cells {
                solids.cell[c] = (solids.cell[c] + a).min(1.0);
                solids.mass[c] += a * sigma;
                solids.covered.push(c);
            }
            for &(f, a) in &fp.u_faces {
                let (i, j) = (f % (nx + 1), f / (nx + 1));
                let y = (j as f64 + 0.5) * h;
                solids.u_face[f] = (solids.u_face[f] + a).min(1.0);
                solids.u_mass[f] += a * sigma;
                solids.u_normal[f] = normal_share(i as f64 * h - s.x, y - s.y);
                solids.u_flux[f] += a * (s.vx - s.omega * (y - s.y));
            }
            for &(f, a) in &fp.v_faces {
                let (i, j) = (f % nx, f / nx);
                let x = (i as f64 + 0.5) * h;
                solids.v_face[f] = (solids.v_face[f] + a).min(1.0);
                solids.v_mass[f] += a * sigma;
                solids.v_normal[f] = normal_share(j as f64 * h - s.y, x - s.x);
                solids.v_flux[f] += a * (s.vy + s.omega * (x - s.x));
            }
        }
    }

    /// Eq. 4 over disk k's faces, Σ_faces α_f h² σ_k a_solid, and its moment about the
    /// centre: a_solid is what the solid part of each face control volume takes of the
    /// projection's pressure gradient (laminate.rs; the face's own acceleration where the
    /// disk covers it whole), plus the face's viscous increment / Δt when given.
    fn integrate(
        &self,
        k: usize,
        fluid: &Fluid,
        bodies: &Bodies,
        viscous: Option<(&[f64], &[f64], f64)>,
    ) -> [f64; 3] {
        let g = *fluid.grid();
        let (nx, h) = (g.nx, g.h);
        let s = bodies.state(k);
        let sigma = bodies.particles.props(k).density;
        let solid_density = sigma * g.cell_area();
        let (p, rho, alpha) = (
            fluid.pressure(),
            fluid.fluid_density(),
            fluid.solid_fraction(),
        );
        let phases = [fluid.rho_liquid, fluid.rho_gas];
        let fp = &self.footprints[k];
        // the solid part's acceleration on a face between cells `lo` and `hi`
        let solid_accel = |a: f64, accel: f64, lo: usize, hi: usize, normal: f64| {
            if a >= 1.0 {
                return accel;
            }
            let gradient = (p[hi] - p[lo]) / h;
            let (fluid_density, along) = cut_face(rho, alpha, lo, hi, normal, phases);
            -gradient * solid_mobility(a, a * sigma, fluid_density, along, sigma)
        };
        let [mut fx, mut fy, mut torque] = [0.0; 3];
        for &(f, a) in &fp.u_faces {
            let (i, j) = (f % (nx + 1), f / (nx + 1));
            let (rx, ry) = (i as f64 * h - s.x, (j as f64 + 0.5) * h - s.y);
            let normal = normal_share(rx, ry);
            let mut ax = solid_accel(a, fluid.accel_x[f], g.c(i - 1, j), g.c(i, j), normal);
            if let Some((du, _, dt)) = viscous {
                ax += du[f] / dt;
            }
            fx += a * solid_density * ax;
            torque -= a * solid_density * ry * ax;
        }
        for &(f, a) in &fp.v_faces {
            let (i, j) = (f % nx, f / nx);
            let (rx, ry) = ((i as f64 + 0.5) * h - s.x, j as f64 * h - s.y);
            let normal = normal_share(ry, rx);
            let mut ay = solid_accel(a, fluid.accel_y[f], g.c(i, j - 1), g.c(i, j), normal);
            if let Some((_, dv, dt)) = viscous {
                ay += dv[f] / dt;
            }
            fy += a * solid_density * ay;
            torque += a * solid_density * rx * ay;
        }
        [fx, fy, torque]
    }

    /// Eq. 4 and the rim's momentum (and, with viscosity, the torque) for every disk,
    /// handed to the bodies; uses the footprints of the last `rasterize`, the blend of
    /// `impose_rigid_velocity` and the accelerations of the projection.
    pub fn fluid_forces(&self, fluid: &Fluid, bodies: &mut Bodies, dt: f64) {
        let viscous = fluid.viscous_increments().map(|(du, dv)| (du, dv, dt));
        for (k, fp) in self.footprints.iter().enumerate() {
            let [fx, fy, torque] = self.integrate(k, fluid, bodies, viscous);
            let p = bodies.particles.props(k);
            // the disk's share of the exchange with the liquid its blend moved
            let share = |i: usize, own: f64| own / (own + fp.rim_mass[i]);
            let [rx, ry, rim_torque] = [
                fp.rim[0] * share(0, p.mass),
                fp.rim[1] * share(1, p.mass),
                fp.rim[2] * share(2, p.inertia),
            ];
            // a pressure through a disk's centre exerts no torque: only the viscous one counts
            let torque = if viscous.is_some() {
                torque + rim_torque
            } else {
                0.0
            };
            bodies
                .particles
                .set_fluid_force(k, [fx + rx, fy + ry, torque]);
        }
    }

    /// u* ← (1 − α_f) u* + α_f u_rigid on the faces each disk covers (docs/method.md, step 6),
    /// u_rigid from the disk's free-motion velocity at the end of the step
    /// (`Bodies::free_velocity`). Called between the prediction and the projection: the
    /// projection then adds to the solid the same pressure acceleration Eq. 4 gives the
    /// body, and what it leaves is divergence-free. Keeps the momentum per time the blend
    /// takes from the liquid in each face's fluid part, (1 − α_f) ρ_f α_f (u* − u_rigid) h²
    /// / Δt with ρ_f the face's fluid density (laminate.rs), for `fluid_forces`.
    pub fn impose_rigid_velocity(&mut self, bodies: &Bodies, fluid: &mut Fluid, dt: f64) {
        let g = *fluid.grid();
        let (nx, h) = (g.nx, g.h);
        let area = g.cell_area();
        let per_time = area / dt;
        let faces = fluid.blend_faces();
        let (u, v, rho, solid) = (faces.u, faces.v, faces.rho, faces.solid);
        // Where the solids slip, the fluid part keeps its velocity and the blend takes
        // nothing from it; only the no-slip blend has a rim momentum.
        let rim_on = self.rim_momentum && faces.fluid_parts.is_none();
        if let Some((fluid_u, fluid_v)) = faces.fluid_parts {
            for fp in &self.footprints {
                for &(f, _) in &fp.u_faces {
                    fluid_u[f] = u[f];
                }
                for &(f, _) in &fp.v_faces {
                    fluid_v[f] = v[f];
                }
            }
        }
        let fluid_density =
            |c0: usize, c1: usize| face_fluid_density([rho[c0], rho[c1]], [solid[c0], solid[c1]]);
        for (k, fp) in self.footprints.iter_mut().enumerate() {
            let s = bodies.state(k);
            let [vx, vy, omega] = bodies.free_velocity(k, dt);
            let [mut px, mut py, mut moment] = [0.0; 3];
            let [mut mx, mut my, mut inertia] = [0.0; 3];
            for &(f, a) in &fp.u_faces {
                let (i, j) = (f % (nx + 1), f / (nx + 1));
                let y = (j as f64 + 0.5) * h;
                let rigid = vx - omega * (y - s.y);
                if rim_on {
                    // (1 − α_f) ρ_f: the face's fluid part, mass per h²
                    let fluid_part = (1.0 - a) * fluid_density(g.c(i - 1, j), g.c(i, j));
                    let taken = fluid_part * a * (u[f] - rigid);
                    px += taken;
                    moment -= (y - s.y) * taken;
                    mx += fluid_part * a;
                    inertia += fluid_part * a * (y - s.y).powi(2);
                }
                u[f] = (1.0 - a) * u[f] + a * rigid;
            }
            for &(f, a) in &fp.v_faces {
                let (i, j) = (f % nx, f / nx);
                let x = (i as f64 + 0.5) * h;
                let rigid = vy + omega * (x - s.x);
                if rim_on {
                    let fluid_part = (1.0 - a) * fluid_density(g.c(i, j - 1), g.c(i, j));
                    let taken = fluid_part * a * (v[f] - rigid);
                    py += taken;
                    moment += (x - s.x) * taken;
                    my += fluid_part * a;
                    inertia += fluid_part * a * (x - s.x).powi(2);
                }
                v[f] = (1.0 - a) * v[f] + a * rigid;
            }
            if rim_on {
                fp.rim = [px * per_time, py * per_time, moment * per_time];
                fp.rim_mass = [mx * area, my * area, inertia * area];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::disk_square_fraction;

    #[test]
    fn rasterized_disk_area_is_accurate() {
        let (r, h) = (0.05, 1.0 / 128.0);
        let (cx, cy) = (0.5031, 0.4987);
        let mut area = 0.0;
        for j in 0..128 {
            for i in 0..128 {
                area += disk_square_fraction(cx, cy, r, i as f64 * h, j as f64 * h, h) * h * h;
            }
        }
        let exact = std::f64::consts::PI * r * r;
        assert!(
            ((area - exact) / exact).abs() < 2e-3,
            "area {area} vs {exact}"
        );
    }
}
