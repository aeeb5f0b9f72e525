//! Eq. 3, ∂φ/∂t + ∂(φ u_j)/∂x_j = 0: geometric PLIC VOF with the conservative operator
//! split of Weymouth & Yue (2010, J. Comput. Phys. 229:2853).
//!
//! Each step is two 1D sweeps (order alternating between steps). A sweep along d is
//!   φ ← φ − (F_{+} − F_{−}) + c (σ_{+} − σ_{−}),   σ = u_d Δt / h,
//! F = the liquid fraction of the cell area carried through a face (from the PLIC line of
//! the donor cell), and c = 1 if φⁿ > ½ else 0, frozen for the whole step. The dilatation
//! terms c(σ₊ − σ₋) of the two sweeps add up to c·Δt·∇·u = 0, so Σφ changes only by the
//! divergence left by the pressure solve; with c frozen the sweeps stay bounded for
//! per-direction CFL ≤ ½. Interface lines are reconstructed only in mixed cells.

use super::boundary::{Boundary, Face};
use super::grid::Grid;
use crate::par::{self, Band};
use crate::scene::Side;
use serde::{Deserialize, Serialize};

/// Fractions closer than this to 0 or 1 are treated as uniform cells (flux = σ φ).
const UNIFORM: f64 = 1e-12;

/// The two components of a normalised normal, smaller first (m1 ≤ m2, m1 + m2 = 1).
#[inline]
fn sorted_components(p: f64, q: f64) -> (f64, f64) {
    if p < q {
        (p, q)
    } else {
        (q, p)
    }
}

/// Area fraction of the unit square where n_x x + n_y y ≤ α (any signs of n).
/// Scardovelli & Zaleski (2000), 2D forms.
pub fn unit_area(nx: f64, ny: f64, alpha: f64) -> f64 {
    // Reflect to n ≥ 0 (x → 1 − x shifts α by −n_x), then normalise |n|₁ = 1.
    let mut a = alpha - nx.min(0.0) - ny.min(0.0);
    let (mx, my) = (nx.abs(), ny.abs());
    let s = mx + my;
    if s <= 0.0 {
        return if a >= 0.0 { 1.0 } else { 0.0 };
    }
    a /= s;
    if a <= 0.0 {
        return 0.0;
    }
    if a >= 1.0 {
        return 1.0;
    }
    let (m1, m2) = sorted_components(mx / s, my / s);
    if a < m1 {
        a * a / (2.0 * m1 * m2)
    } else if a <= m2 {
        (a - 0.5 * m1) / m2
    } else {
        let b = 1.0 - a;
        1.0 - b * b / (2.0 * m1 * m2)
    }
}

/// The line constant α with `unit_area(nx, ny, α) = phi`, inverse of [`unit_area`].
pub fn line_constant(nx: f64, ny: f64, phi: f64) -> f64 {
    let (mx, my) = (nx.abs(), ny.abs());
    let s = mx + my;
    let (m1, m2) = sorted_components(mx / s, my / s);
    let v1 = 0.5 * m1 / m2;
    let a = if phi < v1 {
        (2.0 * m1 * m2 * phi).sqrt()
    } else if phi <= 1.0 - v1 {
        phi * m2 + 0.5 * m1
    } else {
        1.0 - (2.0 * m1 * m2 * (1.0 - phi)).sqrt()
    };
    a * s + nx.min(0.0) + ny.min(0.0)
}

/// The reconstructed interface of the mixed cells, kept between sweeps (no allocation).
#[derive(Clone, Serialize, Deserialize)]
pub struct Vof {
    normal_x: Vec<f64>,
    normal_y: Vec<f64>,
    alpha: Vec<f64>,
    /// c of Weymouth & Yue: 1 where φⁿ > ½, frozen for the step.
    compress: Vec<f64>,
    /// Liquid fraction flux through each face in the last step (fraction of h²).
    pub flux_x: Vec<f64>,
    pub flux_y: Vec<f64>,
    /// φ between the two sweeps of the last step, and whether that step swept x first:
    /// the momentum advection repeats the split on the same intermediate masses.
    pub phi_mid: Vec<f64>,
    pub last_x_first: bool,
    x_first: bool,
    /// Liquid that entered and left through the boundary in the last step [fraction of h²].
    pub entered: f64,
    pub left: f64,
    /// With solids: the share of its outflow each cell can give in this sweep, and whether
    /// a row has a cell that gives less than all (`limit_outflow`); scratch, sized on first use.
    #[serde(skip)]
    outflow_scale: Vec<f64>,
    #[serde(skip)]
    limited_rows: Vec<bool>,
    /// With free-slip solids (`Solids::fluid_masses`): the fluid part's volume flux through
    /// each face in the last step (fraction of h², `fluid_flux`), and the cells' liquid ψ
    /// and fluid part between its two sweeps: the momentum advection's masses (advect.rs).
    /// Rewritten every step.
    #[serde(skip)]
    pub open_flux_x: Vec<f64>,
    #[serde(skip)]
    pub open_flux_y: Vec<f64>,
    #[serde(skip)]
    pub liquid_mid: Vec<f64>,
    #[serde(skip)]
    pub open_mid: Vec<f64>,
}

impl Vof {
    pub fn new(g: &Grid) -> Self {
        Vof {
            normal_x: vec![0.0; g.cells()],
            normal_y: vec![0.0; g.cells()],
            alpha: vec![0.0; g.cells()],
            compress: vec![0.0; g.cells()],
            flux_x: vec![0.0; g.u_faces()],
            flux_y: vec![0.0; g.v_faces()],
            phi_mid: vec![0.0; g.cells()],
            last_x_first: true,
            x_first: true,
            entered: 0.0,
            left: 0.0,
            outflow_scale: Vec::new(),
            limited_rows: Vec::new(),
            open_flux_x: Vec::new(),
            open_flux_y: Vec::new(),
            liquid_mid: Vec::new(),
            open_mid: Vec::new(),
        }
    }

    /// Youngs' normal n = −∇φ (3×3 stencil, zero-gradient at walls) and α, mixed cells only.
    fn reconstruct(&mut self, g: &Grid, phi: &[f64]) {
        let (nx, ny) = (g.nx, g.ny);
        let out = (
            Band::new(&mut self.normal_x, 0, nx),
            Band::new(&mut self.normal_y, 0, nx),
            Band::new(&mut self.alpha, 0, nx),
        );
        par::for_rows(
            0..ny,
            nx,
            out,
            move |rows, (mut normal_x, mut normal_y, mut alpha)| {
                // locals, not loads through the closure (stores via a Band may alias those)
                let (g, phi) = (*g, phi);
                for j in rows {
                    let (jm, jp) = (j.saturating_sub(1), (j + 1).min(ny - 1));
                    for i in 0..nx {
                        let c = g.c(i, j);
                        let f = phi[c];
                        if f <= UNIFORM || f >= 1.0 - UNIFORM {
                            continue;
                        }
                        let (im, ip) = (i.saturating_sub(1), (i + 1).min(nx - 1));
                        let p = |a: usize, b: usize| phi[g.c(a, b)];
                        let gx = (p(ip, jp) + 2.0 * p(ip, j) + p(ip, jm))
                            - (p(im, jp) + 2.0 * p(im, j) + p(im, jm));
                        let gy = (p(ip, jp) + 2.0 * p(i, jp) + p(im, jp))
                            - (p(ip, jm) + 2.0 * p(i, jm) + p(im, jm));
                        let (mut mx, mut my) = (-gx, -gy);
                        if mx.abs() + my.abs() < 1e-14 {
                            (mx, my) = (0.0, 1.0); // flat: liquid below
                        }
                        normal_x[c] = mx;
                        normal_y[c] = my;
                        alpha[c] = line_constant(mx, my, f);
                    }
                }
            },
        );
    }

    /// Liquid fraction (of h²) leaving `donor` through a face moving σ (signed, in cell
    /// widths); `along_x` selects the sweep direction.
    #[inline]
    fn face_flux(&self, phi: &[f64], donor: usize, sigma: f64, along_x: bool) -> f64 {
        sigma * self.slab_liquid(phi, donor, sigma, along_x)
    }

    /// The liquid share of the slab of `donor` next to the face a flux of σ cell widths
    /// crosses (|σ| ≤ 1; its upper side for σ > 0, its lower side for σ < 0).
    #[inline]
    fn slab_liquid(&self, phi: &[f64], donor: usize, sigma: f64, along_x: bool) -> f64 {
        let f = phi[donor];
        if f <= UNIFORM || f >= 1.0 - UNIFORM {
            return f;
        }
        let (mut a, mut b) = (self.normal_x[donor], self.normal_y[donor]);
        if !along_x {
            std::mem::swap(&mut a, &mut b); // a = normal along the sweep
        }
        let alpha = self.alpha[donor];
        let s = sigma.abs();
        if s == 0.0 {
            return 0.0;
        }
        if sigma > 0.0 {
            // slab [1 − σ, 1] along the sweep: n·x ≤ α with x = 1 − σ + σ x'
            unit_area(a * s, b, alpha - a * (1.0 - s))
        } else {
            // slab [0, |σ|]
            unit_area(a * s, b, alpha)
        }
    }

    /// The fluxes through the boundary faces of the sweep's two sides: upwind from the
    /// cell inside when liquid leaves, the face's inflow fraction when it enters.
    fn boundary_fluxes(
        &mut self,
        g: &Grid,
        phi: &[f64],
        vel: &[f64],
        k: f64,
        boundary: &Boundary,
        along_x: bool,
    ) {
        let sides = if along_x {
            [Side::Left, Side::Right]
        } else {
            [Side::Bottom, Side::Top]
        };
        for side in sides {
            let out = Boundary::outward(side);
            for (n, face) in boundary.faces(side).iter().enumerate() {
                let (f, _) = Boundary::face_index(g, side, n);
                let sigma = vel[f] * k;
                let flux = if sigma * out > 0.0 {
                    self.face_flux(phi, Boundary::cell(g, side, n), sigma, along_x)
                } else {
                    let phi_in = match *face {
                        Face::Wall => 0.0,
                        Face::Inflow(_) => 1.0,
                        Face::Open { phi_in, .. } => phi_in,
                    };
                    sigma * phi_in
                };
                if along_x {
                    self.flux_x[f] = flux;
                } else {
                    self.flux_y[f] = flux;
                }
                let outward_flux = flux * out;
                if outward_flux > 0.0 {
                    self.left += outward_flux;
                } else {
                    self.entered -= outward_flux;
                }
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn sweep(
        &mut self,
        g: &Grid,
        phi: &mut [f64],
        vel: &[f64],
        dt: f64,
        along_x: bool,
        boundary: Option<&Boundary>,
        solids: Option<&mut Solids>,
    ) {
        self.reconstruct(g, phi);
        let k = dt / g.h;
        let (nx, ny) = (g.nx, g.ny);
        if let Some(b) = boundary {
            self.boundary_fluxes(g, phi, vel, k, b, along_x);
        }
        // With solids, a face's fluid part 1 − α_f carries the face's flux less the solids'
        // own (`fluid_flux`), and only it carries liquid.
        let face_solids = solids.as_ref().map(|s| {
            if along_x {
                (s.u_face, s.u_flux, s.cell)
            } else {
                (s.v_face, s.v_flux, s.cell)
            }
        });
        // the faces' fluxes from φ, then φ from the fluxes: two row-parallel passes
        let mut flux = std::mem::take(if along_x {
            &mut self.flux_x
        } else {
            &mut self.flux_y
        });
        let mut open_flux = std::mem::take(if along_x {
            &mut self.open_flux_x
        } else {
            &mut self.open_flux_y
        });
        let record = solids.as_ref().is_some_and(|s| s.fluid_masses);
        open_flux.resize(if record { flux.len() } else { 0 }, 0.0);
        {
            let (this, phi) = (&*self, &*phi);
            let stride = if along_x { nx + 1 } else { nx };
            par::for_rows(
                0..ny,
                nx,
                (
                    Band::new(&mut flux, 0, stride),
                    Band::new(&mut open_flux, 0, stride),
                ),
                move |rows, (mut flux, mut open_flux)| {
                    // locals, not loads through the closure (stores via a Band may alias those)
                    let (g, phi, vel) = (*g, phi, vel);
                    // the liquid through face f between cells `below` and `above`, and with
                    // solids the fluid's volume through it
                    let liquid = |f: usize, below: usize, above: usize| {
                        let Some((solid, solid_flux, cell)) = face_solids else {
                            let sigma = vel[f] * k;
                            let donor = if sigma > 0.0 { below } else { above };
                            return (this.face_flux(phi, donor, sigma, along_x), sigma);
                        };
                        let beside_covered = cell[below] >= 1.0 || cell[above] >= 1.0;
                        let sigma = fluid_flux(vel[f], solid[f], solid_flux[f], beside_covered, k);
                        if sigma == 0.0 {
                            return (0.0, 0.0);
                        }
                        let donor = if sigma > 0.0 { below } else { above };
                        // the slab the fluid itself crosses: its volume over the face's fluid
                        // part 1 − α_f (> 0 where it carries any)
                        let slab = (sigma / (1.0 - solid[f])).clamp(-1.0, 1.0);
                        (sigma * this.slab_liquid(phi, donor, slab, along_x), sigma)
                    };
                    let mut put = |f: usize, (liquid, fluid): (f64, f64)| {
                        flux[f] = liquid;
                        if record {
                            open_flux[f] = fluid;
                        }
                    };
                    for j in rows {
                        if along_x {
                            for i in 1..nx {
                                put(g.u(i, j), liquid(g.u(i, j), g.c(i - 1, j), g.c(i, j)));
                            }
                        } else if j > 0 {
                            for i in 0..nx {
                                put(g.v(i, j), liquid(g.v(i, j), g.c(i, j - 1), g.c(i, j)));
                            }
                        }
                    }
                },
            );
        }
        // ψ ← ψ − (F₊ − F₋) + c (σ₊ − σ₋); ψ is φ itself where no solid cuts the grid
        match solids {
            None => {
                let (compress, fl) = (&self.compress, &flux);
                par::for_rows(0..ny, nx, Band::new(phi, 0, nx), move |rows, mut phi| {
                    // locals, not loads through the closure (stores via a Band may alias those)
                    let (g, compress, fl, vel) = (*g, &compress[..], &fl[..], vel);
                    for j in rows {
                        for i in 0..nx {
                            let (lo, hi) = sweep_faces(&g, along_x, i, j);
                            let c = g.c(i, j);
                            phi[c] += -(fl[hi] - fl[lo]) + compress[c] * (vel[hi] - vel[lo]) * k;
                        }
                    }
                });
            }
            Some(s) => {
                let (face_solid, solid_flux) = if along_x {
                    (s.u_face, s.u_flux)
                } else {
                    (s.v_face, s.v_flux)
                };
                if self.outflow_scale.len() != phi.len() {
                    // (after a checkpoint's restore)
                    self.outflow_scale.resize(phi.len(), 1.0);
                    self.limited_rows.resize(ny, false);
                }
                let work = (&mut self.outflow_scale[..], &mut self.limited_rows[..]);
                limit_outflow(g, &mut flux, phi, s.liquid, along_x, work);
                let (compress, fl, cell) = (&self.compress, &flux, s.cell);
                let out = (
                    Band::new(phi, 0, nx),
                    Band::new(&mut *s.liquid, 0, nx),
                    Band::new(&mut *s.open, 0, nx),
                );
                par::for_rows(
                    0..ny,
                    nx,
                    out,
                    move |rows, (mut phi, mut liquid, mut open)| {
                        let (g, compress, fl, vel) = (*g, &compress[..], &fl[..], vel);
                        for j in rows {
                            for i in 0..nx {
                                let (m, p) = sweep_faces(&g, along_x, i, j);
                                let c = g.c(i, j);
                                let (a, am, ap) = (cell[c], face_solid[m], face_solid[p]);
                                // A covered cell takes nothing: no fluid crosses its faces
                                // (`fluid_flux`), and its dilatation terms add up to 0 anyway.
                                let dilatation = if a < 1.0 { vel[p] - vel[m] } else { 0.0 } * k;
                                liquid[c] += -(fl[p] - fl[m]) + compress[c] * dilatation;
                                if a == 0.0 && am == 0.0 && ap == 0.0 {
                                    phi[c] = liquid[c]; // no solid near: φ = ψ, the fluid part 1
                                    continue;
                                }
                                // The fluid part as the same sweep carries it (what ψ of a full
                                // cell becomes): φ = ψ / that is the next sweep's donor fraction.
                                // (a boundary face has no cell beyond: its flux is the side's)
                                let through = |f: usize, beyond: Option<usize>| {
                                    let beside_covered =
                                        beyond.is_some_and(|b| a >= 1.0 || cell[b] >= 1.0);
                                    fluid_flux(
                                        vel[f],
                                        face_solid[f],
                                        solid_flux[f],
                                        beside_covered,
                                        k,
                                    )
                                };
                                let (below, above) = sweep_neighbours(&g, along_x, i, j);
                                open[c] += -(through(p, above) - through(m, below)) + dilatation;
                                if open[c] > 0.0 {
                                    phi[c] = (liquid[c] / open[c]).clamp(0.0, 1.0);
                                }
                            }
                        }
                    },
                );
            }
        }
        if along_x {
            (self.flux_x, self.open_flux_x) = (flux, open_flux);
        } else {
            (self.flux_y, self.open_flux_y) = (flux, open_flux);
        }
    }

    /// Advances φ over `dt` with the face velocities `u`, `v` (divergence-free); leaves
    /// the face fluxes in `flux_x`, `flux_y` for the mass-consistent momentum advection,
    /// and what crossed the boundary in `entered`, `left`. `boundary`: `None` for a closed
    /// box (no flux through its faces). `solids`: where disks cut the grid, the sweeps
    /// carry the cells' liquid ψ = φ (1 − α) and fluid part 1 − α through the faces' fluid
    /// parts, and leave φ = the ratio of the two (displace.rs takes it from there).
    #[allow(clippy::too_many_arguments)]
    pub fn advect(
        &mut self,
        g: &Grid,
        phi: &mut [f64],
        u: &[f64],
        v: &[f64],
        dt: f64,
        boundary: Option<&Boundary>,
        mut solids: Option<Solids>,
    ) {
        let (nx, phi_in) = (g.nx, &*phi);
        par::for_rows(
            0..g.ny,
            nx,
            Band::new(&mut self.compress, 0, nx),
            move |rows, mut cs| {
                let cells = rows.start * nx..rows.end * nx;
                for (c, &f) in cs.slice_mut(cells.clone()).iter_mut().zip(&phi_in[cells]) {
                    *c = if f > 0.5 { 1.0 } else { 0.0 };
                }
            },
        );
        (self.entered, self.left) = (0.0, 0.0);
        let x_first = self.x_first;
        let (first, second) = if x_first { (u, v) } else { (v, u) };
        self.sweep(g, phi, first, dt, x_first, boundary, solids.as_mut());
        self.phi_mid.copy_from_slice(phi);
        if let Some(s) = solids.as_ref().filter(|s| s.fluid_masses) {
            self.liquid_mid.clear();
            self.liquid_mid.extend_from_slice(s.liquid);
            self.open_mid.clear();
            self.open_mid.extend_from_slice(s.open);
        }
        self.sweep(g, phi, second, dt, !x_first, boundary, solids.as_mut());
        self.last_x_first = x_first;
        self.x_first = !x_first;
    }
}

/// The fluid part's volume flux through a face in a step, in cell areas: the face's flux
/// u Δt / h less the solids' own, α_f u_solid Δt / h. With ∇·u = 0 for the mixture and
/// ∂α/∂t + ∇·(α u_solid) = 0 for the solids, this keeps the fluid part 1 − α in step with
/// the solids' motion; (1 − α_f) u would move the solid part with the fluid wherever the
/// two velocities differ (the cut faces, after the projection). No fluid crosses a face
/// the solids cover whole, nor one beside a covered cell: that face's fluid part lies in
/// the open cell, so an exchange through it is that cell's fluid moving within itself
/// (carried, it pumped gas out of the covered cell, which holds no liquid, into the cut
/// cells beside it).
#[inline]
fn fluid_flux(velocity: f64, solid: f64, solid_flux: f64, beside_covered: bool, k: f64) -> f64 {
    if solid >= 1.0 || beside_covered {
        0.0
    } else {
        (velocity - solid_flux) * k
    }
}

/// The cells before and after (i, j) along a sweep, where the grid has them.
#[inline]
fn sweep_neighbours(g: &Grid, along_x: bool, i: usize, j: usize) -> (Option<usize>, Option<usize>) {
    if along_x {
        (
            (i > 0).then(|| g.c(i - 1, j)),
            (i + 1 < g.nx).then(|| g.c(i + 1, j)),
        )
    } else {
        (
            (j > 0).then(|| g.c(i, j - 1)),
            (j + 1 < g.ny).then(|| g.c(i, j + 1)),
        )
    }
}

/// The faces a sweep along x (or y) crosses at cell (i, j): (low side, high side).
#[inline]
fn sweep_faces(g: &Grid, along_x: bool, i: usize, j: usize) -> (usize, usize) {
    if along_x {
        (g.u(i, j), g.u(i + 1, j))
    } else {
        (g.v(i, j), g.v(i, j + 1))
    }
}

/// A donor this close to φ = 1 counts as full for `limit_outflow`: φ = ψ / (1 − α)* of a
/// cut cell with a small fluid part carries round-off far above 1e-12 (limiting such cells
/// lets a disk resting on the floor creep 7e-7 m in 0.5 s, against 7.5e-12 m).
const FULL: f64 = 1e-6;

/// No cell gives more liquid through its two faces of a sweep than it holds, unless it is
/// full: where a face is more open than its donor's fluid part (a cut cell, or a cell whose
/// fluid part the other sweep carried below 1), the donor fraction φ = ψ / (1 − α)* over
/// the whole face can take more than the ψ the donor has. Both outflows are then scaled
/// down to ψ, so ψ stays ≥ 0 and the density the projection reads stays positive. A full
/// cell (φ = 1) is left alone: its fluid part is overdrawn with its liquid, φ stays 1 and
/// `displace` settles the deficit, where limiting it would hold liquid back against the
/// velocity field (a disk settling in liquid at 16 cells per diameter: 1 % slower). A cell
/// wholly fluid never reaches the limit (its two outgoing slabs are disjoint parts of its
/// own liquid).
fn limit_outflow(
    g: &Grid,
    flux: &mut [f64],
    phi: &[f64],
    liquid: &[f64],
    along_x: bool,
    (scale, limited): (&mut [f64], &mut [bool]),
) {
    let (nx, ny) = (g.nx, g.ny);
    // each cell's share of its outflow that it holds: 1 unless it would give more
    let fl = &*flux;
    let out = (Band::new(scale, 0, nx), Band::new(limited, 0, 1));
    par::for_rows(0..ny, nx, out, move |rows, (mut scale, mut limited)| {
        for j in rows {
            limited[j] = false;
            for i in 0..nx {
                let c = g.c(i, j);
                scale[c] = 1.0;
                if phi[c] >= 1.0 - FULL {
                    continue;
                }
                let (m, p) = sweep_faces(g, along_x, i, j);
                let out = fl[p].max(0.0) - fl[m].min(0.0);
                let held = liquid[c].max(0.0);
                if out > held {
                    scale[c] = held / out;
                    limited[j] = true;
                }
            }
        }
    });
    // each face's flux scaled by its donor's share (the upwind cell inside the box gives
    // what crosses), in the rows that hold a limited donor
    let (scale, limited) = (&*scale, &*limited);
    let stride = if along_x { nx + 1 } else { nx };
    par::for_rows(
        0..ny,
        nx,
        Band::new(flux, 0, stride),
        move |rows, mut flux| {
            let mut limit = |f: usize, below: Option<usize>, above: Option<usize>| {
                let x = flux[f];
                let donor = if x > 0.0 { below } else { above };
                if let (Some(d), true) = (donor, x != 0.0) {
                    flux[f] = x * scale[d];
                }
            };
            for j in rows {
                if along_x {
                    if !limited[j] {
                        continue;
                    }
                    for i in 0..=nx {
                        let west = (i > 0).then(|| g.c(i - 1, j));
                        let east = (i < nx).then(|| g.c(i, j));
                        limit(g.u(i, j), west, east);
                    }
                } else {
                    // row j's south faces (donors in rows j − 1 and j), and the top boundary's
                    // with the last row
                    let last = if j + 1 == ny { 1 } else { 0 };
                    for jj in j..=j + last {
                        let donor_limited = (jj > 0 && limited[jj - 1]) || (jj < ny && limited[jj]);
                        if !donor_limited {
                            continue;
                        }
                        for i in 0..nx {
                            let south = (jj > 0).then(|| g.c(i, jj - 1));
                            let north = (jj < ny).then(|| g.c(i, jj));
                            limit(g.v(i, jj), south, north);
                        }
                    }
                }
            }
        },
    );
}

/// The solids as the sweeps see them: the solid fraction α of every cell and of every
/// u- and v-face control volume, and the solids' own flux through each face; the cells'
/// liquid ψ = φ (1 − α) they carry, and their fluid part 1 − α, which they carry along too
/// (displace.rs).
pub struct Solids<'a> {
    pub cell: &'a [f64],
    pub u_face: &'a [f64],
    pub v_face: &'a [f64],
    /// The solids' own volume flux per unit area of every u- and v-face, Σ α_f u_solid.
    pub u_flux: &'a [f64],
    pub v_flux: &'a [f64],
    pub liquid: &'a mut [f64],
    pub open: &'a mut [f64],
    /// Keep what the momentum advection's fluid masses read (`open_flux_x`, `open_flux_y`,
    /// `liquid_mid`, `open_mid`): free-slip solids only (advect.rs).
    pub fluid_masses: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_constant_inverts_unit_area() {
        for &(nx, ny) in &[
            (0.3, 0.7),
            (-0.2, 0.9),
            (0.5, -0.5),
            (-1.0, -0.1),
            (0.0, 1.0),
            (1.0, 0.0),
            (-0.6, 0.0),
        ] {
            for k in 1..100 {
                let phi = k as f64 / 100.0;
                let a = line_constant(nx, ny, phi);
                let back = unit_area(nx, ny, a);
                assert!(
                    (back - phi).abs() < 1e-12,
                    "n = ({nx}, {ny}), phi = {phi}: got {back}"
                );
            }
        }
    }

    #[test]
    fn unit_area_of_known_lines() {
        // x ≤ 0.25 → 0.25; x + y ≤ 1 → 0.5; y ≥ 0.75 (−y ≤ −0.75) → 0.25
        assert!((unit_area(1.0, 0.0, 0.25) - 0.25).abs() < 1e-15);
        assert!((unit_area(1.0, 1.0, 1.0) - 0.5).abs() < 1e-15);
        assert!((unit_area(0.0, -1.0, -0.75) - 0.25).abs() < 1e-15);
    }
}
