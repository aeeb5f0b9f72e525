//! Momentum advection, the ∂(u_i u_j)/∂x_j of Eq. 2, in conservative form and consistent
//! with the VOF mass transport (Rudman 1998; Weymouth & Yue's fluxes): the mass crossing
//! each face of a staggered momentum cell is built from the same liquid fluxes that moved
//! φ, so momentum is carried by exactly the mass that moved. At a density ratio of 1000
//! this is what keeps heavy-liquid momentum from being dumped into light gas cells (the
//! blow-ups of non-conservative schemes after the dam-break wall impact).
//!
//! The transport is split exactly as the VOF's (Weymouth & Yue): one sweep per direction,
//! in the VOF's order, each going from the cell densities before that VOF sweep (ρⁿ, then
//! ρ* of the intermediate φ*) to those after it (ρ*, then ρⁿ⁺¹):
//!
//!   m_a u_a = m_b u_b − Σ_faces M_f ũ_f + S u_b,   S = m_a − m_b + Σ_faces M_f,
//!   i.e.  u_a = u_b − Σ_faces M_f (ũ_f − u_b) / m_a
//!
//! M_f: the mass per unit depth through a face of the u- (or v-) control volume in the
//! sweep, the mean of the two cell-face mass fluxes it spans (liquid from the VOF sweep,
//! gas the rest of the volume); m_b, m_a: the control volume's mass (mean of its two cells)
//! before and after the sweep; S: the mass the sweep's dilatation term c(σ₊ − σ₋) adds
//! (W&Y's c-term, which the two sweeps cancel), carried at the control volume's own
//! velocity as W&Y carry a tracer; ũ_f: u at that face, upwind or minmod-limited (below).
//! Why split: in an unsplit update with uⁿ and mⁿ, liquid that enters a nearly empty gas
//! control volume in the first VOF sweep and leaves it in the second is carried out with
//! the control volume's own gas velocity while it came in with the liquid's; the self
//! weight (mⁿ − Σ_out M)/mⁿ⁺¹ of the update goes negative (measured −2 … −8.5 at density
//! ratio 10000, 64², t = 0.27 s: a CV of mass 0.13 kg/m³·h² passing 0.4–1.3) and the gas
//! next to the surge front got ±20–55 m/s kicks in one step (26.5 m/s at 64², 29.9 m/s at
//! 128² before the wall impact). Split, a sweep moves only mass that was there at its
//! start (a one-dimensional geometric flux, bounded by W&Y's per-direction CFL ≤ ½): the
//! same runs stay at the surge's 3.4 m/s.

use super::boundary::{Boundary, SideKind};
use super::grid::Grid;
use super::vof::Vof;
use crate::par::{self, Band};
use crate::scene::Side;
use serde::{Deserialize, Serialize};

/// minmod limiter ψ(r) = max(0, min(1, r)), the most dissipative second-order TVD limiter.
/// Chosen over van Leer's (r + |r|)/(1 + |r|) because inside the gas, at the scale of the
/// grid, the shear layers beside fast liquid are unresolved and the sharper limiter feeds
/// them (docs/method.md, "Momentum advection": the measured gas speeds, steps and front
/// errors with each limiter).
#[inline]
fn minmod(r: f64) -> f64 {
    r.clamp(0.0, 1.0)
}

/// Across the interface the stencil mixes liquid and gas velocities, and a second-order
/// face value times a mass flux that changes the control volume's mass by a large factor
/// is not a convex combination of the neighbours any more: with the mass-weighted update
/// uⁿ⁺¹ = (mⁿ u − Σ M_f ũ_f)/mⁿ⁺¹ the correction ũ_f − u_up is multiplied by M_f/mⁿ⁺¹,
/// a "mass Courant number" of up to ρ_l/ρ_g (a liquid-laden CV draining into gas, or liquid
/// entering a gas CV). So the face value is second order (minmod) only where both control
/// volumes are single-phase, their densities within `SINGLE_PHASE` (as a fraction of φ) of
/// ρ_g or ρ_l, and first-order upwind (a convex, bounded update) in the interface band.
/// A looser switch (a density ratio of 1.5, which let CVs with φ up to 5·10⁻⁴ of liquid take
/// the second-order value) fed a gas wall jet at 11–13 m/s ahead of the dam break's run-up
/// sheet; with this one the gas there moves at the liquid's ≈ 7 m/s.
const SINGLE_PHASE: f64 = 1e-6;

/// Face value between `up` and `down` (flow from up to down), `far` one further upwind;
/// second order (minmod) when the control volumes' densities `rho_up`, `rho_down` both
/// lie outside (`lo`, `hi`), i.e. both are single-phase, upwind otherwise.
#[inline]
fn face_value(
    far: f64,
    up: f64,
    down: f64,
    rho_up: f64,
    rho_down: f64,
    (lo, hi): (f64, f64),
) -> f64 {
    let single = |r: f64| r <= lo || r >= hi;
    if single(rho_up) && single(rho_down) {
        limited(far, up, down)
    } else {
        up
    }
}

/// The face value upwind of the mass flux `m`, for the face between positions 1 and 2 of
/// the four velocities `w` along the flux direction (CV densities `r` at 1 and 2).
#[inline]
fn upwind_value(m: f64, w: [f64; 4], r: [f64; 2], pure: (f64, f64)) -> f64 {
    if m >= 0.0 {
        face_value(w[0], w[1], w[2], r[0], r[1], pure)
    } else {
        face_value(w[3], w[2], w[1], r[1], r[0], pure)
    }
}

/// Face value between `up` and `down` (flow from up to down), `far` one further upwind.
#[inline]
fn limited(far: f64, up: f64, down: f64) -> f64 {
    let delta = down - up;
    if delta == 0.0 {
        return up;
    }
    up + 0.5 * minmod((up - far) / delta) * delta
}

/// Whether mass `m` (along +x or +y) through a face of `side` enters the box: what
/// enters (an inflow, or backflow at an open side) brings no tangential velocity, what
/// leaves carries the value inside (OpenFOAM's `pressureInletOutletVelocity`).
#[inline]
fn entering(side: Side, m: f64, kinds: [SideKind; 4]) -> bool {
    kinds[side as usize] == SideKind::Inflow || m * Boundary::outward(side) < 0.0
}

#[derive(Clone, Serialize, Deserialize)]
pub struct Momentum {
    /// Mass fluxes through cell faces over the step [kg/m³ × fraction of h²].
    mass_x: Vec<f64>,
    mass_y: Vec<f64>,
    /// Cell densities between the two sweeps (from the VOF's intermediate φ).
    rho_mid: Vec<f64>,
    /// Momentum fluxes M ũ and mass fluxes M through the control-volume faces of one
    /// sweep, each face computed once: at cell centres (nx·ny) and at cell corners
    /// ((nx+1)·(ny+1); zero on the walls).
    flux_a: Vec<f64>,
    mass_a: Vec<f64>,
    flux_b: Vec<f64>,
    mass_b: Vec<f64>,
    /// With solids: the cells' fluid mass between the sweeps and after them, per unit
    /// volume (from the VOF's ψ and fluid part 1 − α). Rewritten every step.
    #[serde(skip)]
    fluid_mid: Vec<f64>,
    #[serde(skip)]
    fluid_new: Vec<f64>,
}

/// Where solids cut the grid, the cells' liquid ψ and fluid part 1 − α after the VOF
/// step: the momentum advected is the fluid's, carried by the fluid's own mass.
pub struct FluidParts<'a> {
    pub liquid: &'a [f64],
    pub open: &'a [f64],
}

impl Momentum {
    pub fn new(g: &Grid) -> Self {
        let corners = (g.nx + 1) * (g.ny + 1);
        Momentum {
            mass_x: vec![0.0; g.u_faces()],
            mass_y: vec![0.0; g.v_faces()],
            rho_mid: vec![0.0; g.cells()],
            flux_a: vec![0.0; g.cells()],
            mass_a: vec![0.0; g.cells()],
            flux_b: vec![0.0; corners],
            mass_b: vec![0.0; corners],
            fluid_mid: Vec::new(),
            fluid_new: Vec::new(),
        }
    }

    /// Advances u, v by the advection term over `dt`, given the VOF step (its liquid
    /// fluxes, sweep order and intermediate φ) and the cell densities before (`rho_old`)
    /// and after (`rho_new`) it.
    #[allow(clippy::too_many_arguments)]
    pub fn advect(
        &mut self,
        g: &Grid,
        u: &mut [f64],
        v: &mut [f64],
        vof: &Vof,
        rho_old: &[f64],
        rho_new: &[f64],
        rho_liquid: f64,
        rho_gas: f64,
        dt: f64,
        boundary: Option<&Boundary>,
        parts: Option<FluidParts>,
    ) {
        let k = dt / g.h;
        let band = SINGLE_PHASE * (rho_liquid - rho_gas);
        let pure = (rho_gas + band, rho_liquid - band);
        // Cell-face mass fluxes: liquid part from the VOF, gas part the rest of the volume
        // (both from the advecting velocity uⁿ, before either sweep changes u, v).
        let (nx, ny) = (g.nx, g.ny);
        let out = (
            Band::new(&mut self.mass_x, 0, nx + 1),
            Band::new(&mut self.mass_y, 0, nx),
            Band::new(&mut self.rho_mid, 0, nx),
        );
        let (uu, vv) = (&*u, &*v);
        // with the fluid's own masses, the fluid's volume through the interior faces (vof.rs)
        let open_flux = parts
            .is_some()
            .then_some((&vof.open_flux_x[..], &vof.open_flux_y[..]));
        // rows of u-faces, v-faces (the last band also the top row) and cells
        par::for_rows(0..ny, 3 * nx, out, move |rows, (mut mx, mut my, mut rm)| {
            let last = rows.end == ny;
            let faces = rows.start * (nx + 1)..rows.end * (nx + 1);
            for ((m, &vel), &fl) in mx
                .slice_mut(faces.clone())
                .iter_mut()
                .zip(&uu[faces.clone()])
                .zip(&vof.flux_x[faces])
            {
                *m = rho_liquid * fl + rho_gas * (vel * k - fl);
            }
            if let Some((open_x, _)) = open_flux {
                for j in rows.clone() {
                    for f in j * (nx + 1) + 1..(j + 1) * (nx + 1) - 1 {
                        let fl = vof.flux_x[f];
                        mx[f] = rho_liquid * fl + rho_gas * (open_x[f] - fl);
                    }
                }
            }
            let faces = rows.start * nx..(rows.end + last as usize) * nx;
            for ((m, &vel), &fl) in my
                .slice_mut(faces.clone())
                .iter_mut()
                .zip(&vv[faces.clone()])
                .zip(&vof.flux_y[faces])
            {
                *m = rho_liquid * fl + rho_gas * (vel * k - fl);
            }
            if let Some((_, open_y)) = open_flux {
                for f in (rows.start.max(1) * nx)..(rows.end * nx) {
                    let fl = vof.flux_y[f];
                    my[f] = rho_liquid * fl + rho_gas * (open_y[f] - fl);
                }
            }
            let cells = rows.start * nx..rows.end * nx;
            for (r, &f) in rm
                .slice_mut(cells.clone())
                .iter_mut()
                .zip(&vof.phi_mid[cells])
            {
                *r = rho_gas + (rho_liquid - rho_gas) * f;
            }
        });
        let rho_mid = std::mem::take(&mut self.rho_mid);
        // the control volumes' masses after each sweep: with solids the fluid's alone
        let (mut fluid_mid, mut fluid_new) = (
            std::mem::take(&mut self.fluid_mid),
            std::mem::take(&mut self.fluid_new),
        );
        let fluid_mass = |liquid: &[f64], open: &[f64], out: &mut Vec<f64>| {
            out.clear();
            let mass = |(&l, &o): (&f64, &f64)| rho_gas * o + (rho_liquid - rho_gas) * l;
            out.extend(liquid.iter().zip(open).map(mass));
        };
        let (after_first, after_second): (&[f64], &[f64]) = match &parts {
            Some(parts) => {
                fluid_mass(&vof.liquid_mid, &vof.open_mid, &mut fluid_mid);
                fluid_mass(parts.liquid, parts.open, &mut fluid_new);
                (&fluid_mid, &fluid_new)
            }
            None => (&rho_mid, rho_new),
        };
        // The tangential momentum carried through each side's faces: none on a wall (no
        // mass crosses), zero tangential velocity at an inflow, the value inside at an
        // open side.
        let sides = boundary.map(|b| Side::ALL.map(|s| b.kind(s)));
        if vof.last_x_first {
            self.sweep_x(g, u, v, rho_old, after_first, pure, sides);
            self.sweep_y(g, u, v, &rho_mid, after_second, pure, sides);
        } else {
            self.sweep_y(g, u, v, rho_old, after_first, pure, sides);
            self.sweep_x(g, u, v, &rho_mid, after_second, pure, sides);
        }
        self.rho_mid = rho_mid;
        (self.fluid_mid, self.fluid_new) = (fluid_mid, fluid_new);
    }

    /// The x-sweep: the x-fluxes of the u- and v-control volumes, their masses going from
    /// `rho_b` (cells before the VOF's x-sweep) to `rho_a` (after it).
    #[allow(clippy::too_many_arguments)]
    fn sweep_x(
        &mut self,
        g: &Grid,
        u: &mut [f64],
        v: &mut [f64],
        rho_b: &[f64],
        rho_a: &[f64],
        pure: (f64, f64),
        sides: Option<[SideKind; 4]>,
    ) {
        let (nx, ny) = (g.nx, g.ny);
        let stride = nx + 1;
        let mass_x = &self.mass_x;
        // u control volumes (interior faces i = 1..nx-1, spanning cells i-1 and i):
        // fluxes at cell centres, each computed once and shared by its two neighbours.
        let out = (
            Band::new(&mut self.flux_a, 0, nx),
            Band::new(&mut self.mass_a, 0, nx),
        );
        let uu = &*u;
        par::for_rows(0..ny, nx, out, move |rows, (mut flux_a, mut mass_a)| {
            // locals, not loads through the closure (stores via a Band may alias those)
            let (uu, mass_x, rho_b) = (uu, &mass_x[..], rho_b);
            for j in rows {
                // row slices: u-faces 0..=nx and cells 0..nx of row j (no per-access indexing)
                let faces = j * (nx + 1)..(j + 1) * (nx + 1);
                let (u_row, m_row) = (&uu[faces.clone()], &mass_x[faces]);
                let rho_row = &rho_b[j * nx..(j + 1) * nx];
                // density of the u-control volume of face a (its two cells; one at a wall)
                let cv = |a: usize| 0.5 * (rho_row[a.saturating_sub(1)] + rho_row[a.min(nx - 1)]);
                let cells = j * nx..(j + 1) * nx;
                let (flux, mass) = (flux_a.slice_mut(cells.clone()), mass_a.slice_mut(cells));
                par::restrict2(flux, mass, |flux, mass| {
                    for c in 0..nx {
                        let m = 0.5 * (m_row[c] + m_row[c + 1]);
                        let w = [
                            u_row[c.saturating_sub(1)],
                            u_row[c],
                            u_row[c + 1],
                            u_row[(c + 2).min(nx)],
                        ];
                        let val = upwind_value(m, w, [cv(c), cv(c + 1)], pure);
                        flux[c] = m * val;
                        mass[c] = m;
                    }
                });
            }
        });
        let (flux_a, mass_a) = (&self.flux_a, &self.mass_a);
        par::for_rows(0..ny, nx, Band::new(u, 0, nx + 1), move |rows, mut u| {
            // locals, not loads through the closure (stores via a Band may alias those)
            let (g, flux_a, mass_a, rho_a) = (*g, &flux_a[..], &mass_a[..], rho_a);
            for j in rows {
                let faces = g.u(0, j)..g.u(0, j) + nx + 1;
                par::restrict(u.slice_mut(faces), |u| {
                    for (i, u) in u.iter_mut().enumerate().take(nx).skip(1) {
                        let (w, e) = (g.c(i - 1, j), g.c(i, j));
                        let m_after = 0.5 * (rho_a[w] + rho_a[e]);
                        let out = (flux_a[e] - flux_a[w]) - (mass_a[e] - mass_a[w]) * *u;
                        if m_after > 0.0 {
                            *u -= out / m_after; // (a covered control volume holds no fluid)
                        }
                    }
                });
            }
        });
        // v control volumes: fluxes at the corners (col, j); zero on the side walls.
        let out = (
            Band::new(&mut self.flux_b, 0, stride),
            Band::new(&mut self.mass_b, 0, stride),
        );
        let vv = &*v;
        par::for_rows(1..ny, nx, out, move |rows, (mut flux_b, mut mass_b)| {
            // locals, not loads through the closure (stores via a Band may alias those)
            let (vv, mass_x, rho_b) = (vv, &mass_x[..], rho_b);
            for j in rows {
                let v_row = &vv[j * nx..(j + 1) * nx];
                let (m_s, m_n) = (
                    &mass_x[(j - 1) * (nx + 1)..j * (nx + 1)],
                    &mass_x[j * (nx + 1)..(j + 1) * (nx + 1)],
                );
                let (below, above) = (&rho_b[(j - 1) * nx..j * nx], &rho_b[j * nx..(j + 1) * nx]);
                let corners = j * stride..(j + 1) * stride;
                let (flux, mass) = (flux_b.slice_mut(corners.clone()), mass_b.slice_mut(corners));
                par::restrict2(flux, mass, |flux, mass| {
                    for col in 1..nx {
                        let m = 0.5 * (m_s[col] + m_n[col]);
                        let w = [
                            v_row[col.saturating_sub(2)],
                            v_row[col - 1],
                            v_row[col],
                            v_row[(col + 1).min(nx - 1)],
                        ];
                        // densities of the v-control volumes of faces col − 1 and col
                        let r = [
                            0.5 * (below[col - 1] + above[col - 1]),
                            0.5 * (below[col] + above[col]),
                        ];
                        let val = upwind_value(m, w, r, pure);
                        flux[col] = m * val;
                        mass[col] = m;
                    }
                });
                if let Some(kinds) = sides {
                    for (col, side, inside) in [(0, Side::Left, 0), (nx, Side::Right, nx - 1)] {
                        if kinds[side as usize] == SideKind::Wall {
                            continue;
                        }
                        let m = 0.5 * (m_s[col] + m_n[col]);
                        let val = if entering(side, m, kinds) {
                            0.0
                        } else {
                            v_row[inside]
                        };
                        flux[col] = m * val;
                        mass[col] = m;
                    }
                }
            }
        });
        let (flux_b, mass_b) = (&self.flux_b, &self.mass_b);
        par::for_rows(1..ny, nx, Band::new(v, 0, nx), move |rows, mut v| {
            // locals, not loads through the closure (stores via a Band may alias those)
            let (g, flux_b, mass_b, rho_a) = (*g, &flux_b[..], &mass_b[..], rho_a);
            for j in rows {
                par::restrict(v.slice_mut(g.v(0, j)..g.v(0, j) + nx), |v| {
                    for i in 0..nx {
                        let m_after = 0.5 * (rho_a[g.c(i, j - 1)] + rho_a[g.c(i, j)]);
                        let (w, e) = (j * stride + i, j * stride + i + 1);
                        let out = (flux_b[e] - flux_b[w]) - (mass_b[e] - mass_b[w]) * v[i];
                        if m_after > 0.0 {
                            v[i] -= out / m_after;
                        }
                    }
                });
            }
        });
    }

    /// The y-sweep: the y-fluxes of the u- and v-control volumes, their masses going from
    /// `rho_b` (cells before the VOF's y-sweep) to `rho_a` (after it).
    #[allow(clippy::too_many_arguments)]
    fn sweep_y(
        &mut self,
        g: &Grid,
        u: &mut [f64],
        v: &mut [f64],
        rho_b: &[f64],
        rho_a: &[f64],
        pure: (f64, f64),
        sides: Option<[SideKind; 4]>,
    ) {
        let (nx, ny) = (g.nx, g.ny);
        let stride = nx + 1;
        if let Some(kinds) = sides {
            for (row, side, inside) in [(0, Side::Bottom, 0), (ny, Side::Top, ny - 1)] {
                if kinds[side as usize] == SideKind::Wall {
                    continue;
                }
                let m_row = &self.mass_y[row * nx..(row + 1) * nx];
                let u_in = &u[inside * (nx + 1)..(inside + 1) * (nx + 1)];
                for i in 1..nx {
                    let m = 0.5 * (m_row[i - 1] + m_row[i]);
                    let val = if entering(side, m, kinds) {
                        0.0
                    } else {
                        u_in[i]
                    };
                    self.flux_b[row * stride + i] = m * val;
                    self.mass_b[row * stride + i] = m;
                }
            }
        }
        let mass_y = &self.mass_y;
        // u control volumes: fluxes at the corners (i, row); zero on the floor and lid.
        let out = (
            Band::new(&mut self.flux_b, 0, stride),
            Band::new(&mut self.mass_b, 0, stride),
        );
        let uu = &*u;
        par::for_rows(1..ny, nx, out, move |rows, (mut flux_b, mut mass_b)| {
            // locals, not loads through the closure (stores via a Band may alias those)
            let (uu, mass_y, rho_b) = (uu, &mass_y[..], rho_b);
            for row in rows {
                let u_row = |b: usize| &uu[b * (nx + 1)..(b + 1) * (nx + 1)];
                let (u_far, u_lo, u_hi, u_next) = (
                    u_row(row.saturating_sub(2)),
                    u_row(row - 1),
                    u_row(row),
                    u_row((row + 1).min(ny - 1)),
                );
                let m_row = &mass_y[row * nx..(row + 1) * nx];
                let (lo, hi) = (
                    &rho_b[(row - 1) * nx..row * nx],
                    &rho_b[row * nx..(row + 1) * nx],
                );
                let corners = row * stride..(row + 1) * stride;
                let (flux, mass) = (flux_b.slice_mut(corners.clone()), mass_b.slice_mut(corners));
                par::restrict2(flux, mass, |flux, mass| {
                    for i in 1..nx {
                        let m = 0.5 * (m_row[i - 1] + m_row[i]);
                        // densities of the u-control volumes of face i in rows row − 1 and row
                        let r = [0.5 * (lo[i - 1] + lo[i]), 0.5 * (hi[i - 1] + hi[i])];
                        let w = [u_far[i], u_lo[i], u_hi[i], u_next[i]];
                        let val = upwind_value(m, w, r, pure);
                        flux[i] = m * val;
                        mass[i] = m;
                    }
                });
            }
        });
        let (flux_b, mass_b) = (&self.flux_b, &self.mass_b);
        par::for_rows(0..ny, nx, Band::new(u, 0, nx + 1), move |rows, mut u| {
            // locals, not loads through the closure (stores via a Band may alias those)
            let (g, flux_b, mass_b, rho_a) = (*g, &flux_b[..], &mass_b[..], rho_a);
            for j in rows {
                par::restrict(u.slice_mut(g.u(0, j)..g.u(0, j) + nx + 1), |u| {
                    for i in 1..nx {
                        let m_after = 0.5 * (rho_a[g.c(i - 1, j)] + rho_a[g.c(i, j)]);
                        let (s, n) = (j * stride + i, (j + 1) * stride + i);
                        let out = (flux_b[n] - flux_b[s]) - (mass_b[n] - mass_b[s]) * u[i];
                        if m_after > 0.0 {
                            u[i] -= out / m_after;
                        }
                    }
                });
            }
        });
        // v control volumes (interior faces j = 1..ny-1, spanning cells j-1 and j):
        // fluxes at cell centres.
        let out = (
            Band::new(&mut self.flux_a, 0, nx),
            Band::new(&mut self.mass_a, 0, nx),
        );
        let vv = &*v;
        par::for_rows(0..ny, nx, out, move |rows, (mut flux_a, mut mass_a)| {
            // locals, not loads through the closure (stores via a Band may alias those)
            let (vv, mass_y, rho_b) = (vv, &mass_y[..], rho_b);
            for c in rows {
                // row slices: the v-face rows c − 1 … c + 2 (clamped to the walls) and the cell
                // rows whose means are the densities of v-control volumes c and c + 1
                let v_row = |b: usize| &vv[b * nx..(b + 1) * nx];
                let (v_far, v_lo, v_hi, v_next) = (
                    v_row(c.saturating_sub(1)),
                    v_row(c),
                    v_row(c + 1),
                    v_row((c + 2).min(ny)),
                );
                let (m_lo, m_hi) = (
                    &mass_y[c * nx..(c + 1) * nx],
                    &mass_y[(c + 1) * nx..(c + 2) * nx],
                );
                let rho_row = |b: usize| &rho_b[b * nx..(b + 1) * nx];
                let (below, centre, above) = (
                    rho_row(c.saturating_sub(1)),
                    rho_row(c),
                    rho_row((c + 1).min(ny - 1)),
                );
                let cells = c * nx..(c + 1) * nx;
                let (flux, mass) = (flux_a.slice_mut(cells.clone()), mass_a.slice_mut(cells));
                par::restrict2(flux, mass, |flux, mass| {
                    for i in 0..nx {
                        let m = 0.5 * (m_lo[i] + m_hi[i]);
                        let r = [0.5 * (below[i] + centre[i]), 0.5 * (centre[i] + above[i])];
                        let w = [v_far[i], v_lo[i], v_hi[i], v_next[i]];
                        let val = upwind_value(m, w, r, pure);
                        flux[i] = m * val;
                        mass[i] = m;
                    }
                });
            }
        });
        let (flux_a, mass_a) = (&self.flux_a, &self.mass_a);
        par::for_rows(1..ny, nx, Band::new(v, 0, nx), move |rows, mut v| {
            // locals, not loads through the closure (stores via a Band may alias those)
            let (g, flux_a, mass_a, rho_a) = (*g, &flux_a[..], &mass_a[..], rho_a);
            for j in rows {
                par::restrict(v.slice_mut(g.v(0, j)..g.v(0, j) + nx), |v| {
                    for (i, v) in v.iter_mut().enumerate() {
                        let (s, n) = (g.c(i, j - 1), g.c(i, j));
                        let m_after = 0.5 * (rho_a[s] + rho_a[n]);
                        let out = (flux_a[n] - flux_a[s]) - (mass_a[n] - mass_a[s]) * *v;
                        if m_after > 0.0 {
                            *v -= out / m_after;
                        }
                    }
                });
            }
        });
    }
}
