//! The pressure Poisson equation of the projection, ∇·((1/ρ)∇p) = ∇·u*/Δt, on the MAC
//! grid, solved by conjugate gradients preconditioned with one geometric multigrid V-cycle,
//! warm-started from the last pressure. Walls and inflows are homogeneous Neumann (a zero
//! face coefficient); an open face fixes p there (Dirichlet): its coefficient is that of a
//! neighbour h/2 away, 2/ρ_cell, with the ghost at zero and the known pressure in the
//! right-hand side. Without an open face the problem is pure Neumann and the mean of the
//! right-hand side is removed.
//!
//! Discretisation (scaled by h², per cell i):  Σ_f a_f (p_i − p_nb) = −h Σ_f ±u*_f / Δt,
//! a_f = 1/ρ_f at the face. With ρ_f the same face density the correction u = u* − Δt a_f
//! ∇p uses, a liquid at rest in gravity is an exact discrete solution (still water).
//!
//! Multigrid: cell-centred, 2×2 agglomeration, piecewise-constant transfer, coarse face
//! coefficient = mean of the two fine faces it covers, red-black Gauss–Seidel smoothing
//! (red-black before, black-red after, so the V-cycle is a symmetric preconditioner). The
//! coarsest level (≤ 2 cells a side, or odd) gets symmetric Gauss–Seidel sweeps. The
//! V-cycle runs in f32 (half the bytes for its memory-bound sweeps); CG, its operator and
//! the velocity correction are f64.

use super::laminate::{cut_face, face_mobility};
use crate::par::{self, Band, Shared};
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Sub};

/// (A x)_c = Σ_f a_f (x_c − x_nb) on the padded layout (stride `s`): `ax[c]` is the east face
/// of cell c (its west face `ax[c − 1]`), `ay[c]` the north face (south: `ay[c − s]`). The
/// hot loop of the solver, in f64 for CG and in f32 for the V-cycle.
#[inline(always)]
fn stencil<T>(ax: &[T], ay: &[T], x: &[T], c: usize, s: usize) -> T
where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<Output = T>,
{
    debug_assert!(c > s && c + s + 1 < x.len() && x.len() == ax.len() && x.len() == ay.len());
    // SAFETY: every vector of a level has (nx + 2)(ny + 2) entries and c is the padded index
    // of an interior cell (row 1..=ny, column 1..=nx), so c − s ≥ 1 and c + s ≤ len − 2:
    // all nine reads are in bounds (checked in debug builds above).
    unsafe {
        let xc = *x.get_unchecked(c);
        *ax.get_unchecked(c - 1) * (xc - *x.get_unchecked(c - 1))
            + *ax.get_unchecked(c) * (xc - *x.get_unchecked(c + 1))
            + *ay.get_unchecked(c - s) * (xc - *x.get_unchecked(c - s))
            + *ay.get_unchecked(c) * (xc - *x.get_unchecked(c + s))
    }
}

/// Padded index of cell (i, j) on an nx-wide level: a ring of ghost cells (stride nx + 2)
/// so the stencil needs no branches; wall faces have coefficient 0, so ghosts never matter.
#[inline]
fn padded(nx: usize, i: usize, j: usize) -> usize {
    (j + 1) * (nx + 2) + i + 1
}

/// The solids on the faces, for `Pressure::set_coefficients_with_solids` (laminate.rs):
/// the cells' solid fraction α (for the faces' fluid density) and, indexed as the velocity
/// faces, the solid fraction α_f of each u- and v-face control volume, its solid mass per
/// unit volume m_f = Σ_k α_f,k σ_k [kg/m³] and the share n² of its direction along the
/// boundary's normal.
#[derive(Clone, Copy)]
pub struct FaceSolids<'a> {
    /// The liquid's and the gas's density [kg/m³].
    pub phases: [f64; 2],
    pub cell_fraction: &'a [f64],
    pub u_fraction: &'a [f64],
    pub u_mass: &'a [f64],
    pub v_fraction: &'a [f64],
    pub v_mass: &'a [f64],
    pub u_normal: &'a [f64],
    pub v_normal: &'a [f64],
}

/// The finest operator in f64, the one CG solves and the velocity correction uses.
#[derive(Clone, Serialize, Deserialize)]
struct Operator {
    nx: usize,
    ny: usize,
    /// Face coefficients 1/ρ_f (see [`stencil`]); 0 on the walls and in the ghosts. One
    /// value per face: half the coefficient traffic of four per cell.
    ax: Vec<f64>,
    ay: Vec<f64>,
    /// Largest diagonal entry Σ_f a_f (the operator's scale).
    max_diag: f64,
}

impl Operator {
    /// out = A x and returns x·out, summed per row and the rows added in order (one pass,
    /// one fork-join: CG's q = A d with d·q). `partials`: at least ny entries.
    fn apply_dot(&self, x: &[f64], out: &mut [f64], partials: &mut [f64]) -> f64 {
        let (nx, ny, s) = (self.nx, self.ny, self.nx + 2);
        let bands = (Band::new(out, s, s), Band::new(&mut partials[..ny], 0, 1));
        par::for_rows(0..ny, nx, bands, move |rows, (mut out, mut part)| {
            for j in rows {
                let row = padded(nx, 0, j);
                let o = out.slice_mut(row..row + nx);
                for (o, c) in o.iter_mut().zip(row..) {
                    *o = stencil(&self.ax, &self.ay, x, c, s);
                }
                part[j] = dot_chunk(&x[row..row + nx], o);
            }
        });
        partials[..ny].iter().sum()
    }
}

/// One multigrid level of the preconditioner, in f32: the V-cycle only has to approximate
/// A⁻¹, and half the bytes is what its memory-bound sweeps need (CG stays in f64).
#[derive(Clone, Serialize, Deserialize)]
struct Level {
    nx: usize,
    ny: usize,
    ax: Vec<f32>,
    ay: Vec<f32>,
    inv_diag: Vec<f32>,
    x: Vec<f32>,
    b: Vec<f32>,
}

impl Level {
    fn new(nx: usize, ny: usize) -> Self {
        let n = (nx + 2) * (ny + 2);
        Level {
            nx,
            ny,
            ax: vec![0.0; n],
            ay: vec![0.0; n],
            inv_diag: vec![0.0; n],
            x: vec![0.0; n],
            b: vec![0.0; n],
        }
    }

    #[inline]
    fn stride(&self) -> usize {
        self.nx + 2
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> usize {
        padded(self.nx, i, j)
    }

    fn update_diag(&mut self) {
        let (nx, s) = (self.nx, self.stride());
        let (ax, ay) = (&self.ax, &self.ay);
        let inv = Band::new(&mut self.inv_diag, s, s);
        par::for_rows(0..self.ny, nx, inv, move |rows, mut inv| {
            for j in rows {
                for i in 0..nx {
                    let c = padded(nx, i, j);
                    let d = ax[c - 1] + ax[c] + ay[c - s] + ay[c];
                    // A cell with no open face would be singular on its own; never happens
                    // in a connected box, the guard keeps the smoother finite.
                    inv[c] = if d > 0.0 { 1.0 / d } else { 0.0 };
                }
            }
        });
    }

    #[inline(always)]
    fn residual_at(&self, c: usize) -> f32 {
        self.b[c] - stencil(&self.ax, &self.ay, &self.x, c, self.stride())
    }

    /// The first red-black sweep from x = 0 (the V-cycle's start on every level): the red
    /// cells' neighbours are all zero, so their update is x = b / Σ a_f; the black update
    /// reads only red neighbours. No fill of x, and half a sweep's stencils saved.
    fn sweep_from_zero(&mut self) {
        self.red_black(0, true, None);
    }

    /// One red-black Gauss–Seidel sweep, colour `first` then the other.
    fn sweep(&mut self, first: usize) {
        self.red_black(first, false, None);
    }

    /// [`Self::sweep`], returning r·x with x as the sweep leaves it (CG's r·z, without a pass
    /// of its own): summed per row as each row is finished, the rows added in order.
    /// `partials`: at least ny entries.
    fn sweep_dot(&mut self, first: usize, r: &[f64], partials: &mut [f64]) -> f64 {
        let ny = self.ny;
        self.red_black(first, false, Some((r, &mut partials[..ny])));
        partials[..ny].iter().sum()
    }

    /// A red-black sweep (colour `first` from zero when `from_zero`) in one pass over
    /// memory per band of rows: row j of the first colour, then row j − 1 of the second,
    /// whose four neighbours are all updated by then; the second colour of each band's
    /// first and last rows (whose neighbours lie in the next band) once every band is
    /// through. Each colour reads only the other, so this is the same arithmetic as two
    /// full colour passes, for any bands.
    fn red_black(&mut self, first: usize, from_zero: bool, dot: Option<(&[f64], &mut [f64])>) {
        let mut bounds: [std::ops::Range<usize>; MAX_BANDS] = std::array::from_fn(|_| 0..0);
        let n = par::bands(0..self.ny, self.nx, &mut bounds);
        let second = 1 - first;
        let rows = Rows {
            x: Shared::new(&mut self.x),
            b: &self.b,
            ax: &self.ax,
            ay: &self.ay,
            inv: &self.inv_diag,
            nx: self.nx,
        };
        let nx = self.nx;
        let dot = dot.map(|(r, partials)| (r, Shared::new(partials)));
        // r·x of row j, once both its colours are done (no band writes it any more)
        let row_dot = |j: usize| {
            if let Some((r, partials)) = dot {
                let row = padded(nx, 0, j);
                debug_assert!(row + nx <= rows.x.len() && j < partials.len());
                // SAFETY: row j of x is finished and no thread writes it again in this
                // sweep; partials[j] is row j's alone.
                unsafe {
                    let z = std::slice::from_raw_parts(rows.x.ptr().add(row), nx);
                    *partials.ptr().add(j) = dot_chunk(&r[row..row + nx], z);
                }
            }
        };
        // SAFETY (all three loops): a band writes the `first` cells of its own rows and the
        // `second` cells of its inner rows; it reads `second` cells only next to its
        // `first` ones (its own rows and the one row either side, which no other band
        // writes the `second` colour of until the edge rows below) and `first` cells only
        // of its own rows. The edge rows run after every band is done, each band's own.
        let band = |r: std::ops::Range<usize>| {
            for j in r.start..=r.end {
                if j < r.end {
                    if from_zero {
                        unsafe { rows.relax_from_zero(j, first) };
                    } else {
                        unsafe { rows.relax(j, first) };
                    }
                }
                if j > r.start + 1 && j < r.end {
                    unsafe { rows.relax(j - 1, second) };
                    row_dot(j - 1);
                }
            }
        };
        if n == 1 {
            band(bounds[0].clone());
        } else {
            use rayon::prelude::*;
            bounds[..n].par_iter().for_each(|r| band(r.clone()));
        }
        for r in &bounds[..n] {
            unsafe { rows.relax(r.start, second) };
            row_dot(r.start);
            if r.end - 1 > r.start {
                unsafe { rows.relax(r.end - 1, second) };
                row_dot(r.end - 1);
            }
        }
    }
}

/// Most bands of rows a red-black sweep is cut into (threads beyond share them).
const MAX_BANDS: usize = 64;

/// A level's arrays for the red-black sweeps: x shared between the bands, the rest read.
struct Rows<'a> {
    x: Shared<f32>,
    b: &'a [f32],
    ax: &'a [f32],
    ay: &'a [f32],
    inv: &'a [f32],
    nx: usize,
}

// SAFETY: `x` is written only as [`Level::red_black`] describes.
unsafe impl Sync for Rows<'_> {}

impl Rows<'_> {
    /// Gauss–Seidel update of the cells of `colour` ((i + j) % 2) in row j:
    /// x_c ← (b_c + Σ_f a_f x_nb) / Σ_f a_f, the residual form without x_c itself.
    ///
    /// # Safety
    /// No other thread may access these cells, or write their neighbours, meanwhile.
    #[inline(always)]
    unsafe fn relax(&self, j: usize, colour: usize) {
        let (nx, s) = (self.nx, self.nx + 2);
        let row = padded(nx, 0, j);
        let x = self.x.ptr();
        debug_assert!(row + s + nx <= self.x.len() && self.b.len() == self.x.len());
        let mut c = row + (j + colour) % 2;
        while c < row + nx {
            // SAFETY: c is an interior cell of the padded layout (see `stencil`); the
            // access pattern is the caller's to guarantee.
            unsafe {
                let sum = *self.b.get_unchecked(c)
                    + *self.ax.get_unchecked(c - 1) * *x.add(c - 1)
                    + *self.ax.get_unchecked(c) * *x.add(c + 1)
                    + *self.ay.get_unchecked(c - s) * *x.add(c - s)
                    + *self.ay.get_unchecked(c) * *x.add(c + s);
                *x.add(c) = sum * *self.inv.get_unchecked(c);
            }
            c += 2;
        }
    }

    /// The update of the cells of `colour` in row j when all their neighbours are zero.
    ///
    /// # Safety
    /// As [`Self::relax`].
    #[inline(always)]
    unsafe fn relax_from_zero(&self, j: usize, colour: usize) {
        let row = padded(self.nx, 0, j);
        let x = self.x.ptr();
        let mut c = row + (j + colour) % 2;
        while c < row + self.nx {
            unsafe { *x.add(c) = self.b[c] * self.inv[c] };
            c += 2;
        }
    }
}

#[derive(Clone, Serialize, Deserialize)]
pub struct Pressure {
    op: Operator,
    levels: Vec<Level>,
    // CG work vectors, padded layout of the finest level
    xp: Vec<f64>,
    r: Vec<f64>,
    d: Vec<f64>,
    q: Vec<f64>,
    /// The partial sums of a reduction, one per [`par::CHUNK`] of a padded vector (or per
    /// row).
    partials: Vec<f64>,
    /// Relative tolerance on ‖r‖₂/‖b‖₂.
    pub tolerance: f64,
    /// Some boundary face has a fixed pressure (no null space to remove).
    dirichlet: bool,
    pub last_iterations: usize,
    pub last_residual: f64,
    /// The last solve's final residual over its target (≤ 1: converged).
    pub last_shortfall: f64,
}

const SMOOTH: usize = 2;
const COARSE_SWEEPS: usize = 30;
const MAX_ITERATIONS: usize = 200;

impl Pressure {
    pub fn new(nx: usize, ny: usize, tolerance: f64) -> Self {
        let mut levels = vec![Level::new(nx, ny)];
        let (mut cx, mut cy) = (nx, ny);
        // Down to a few cells a side, where the Gauss–Seidel sweeps of the coarsest level
        // are an exact solve for the price of a handful of fine-level cell updates.
        while cx % 2 == 0 && cy % 2 == 0 && cx > 2 && cy > 2 {
            cx /= 2;
            cy /= 2;
            levels.push(Level::new(cx, cy));
        }
        let n = (nx + 2) * (ny + 2);
        Pressure {
            op: Operator {
                nx,
                ny,
                ax: vec![0.0; n],
                ay: vec![0.0; n],
                max_diag: 0.0,
            },
            levels,
            xp: vec![0.0; n],
            r: vec![0.0; n],
            d: vec![0.0; n],
            q: vec![0.0; n],
            partials: vec![0.0; par::chunks(n).max(ny)],
            tolerance,
            dirichlet: false,
            last_iterations: 0,
            last_residual: 0.0,
            last_shortfall: 0.0,
        }
    }

    /// All face coefficients from the cell densities: a_f = 1/ρ_f with ρ_f the mean of the
    /// two cells (walls stay 0). Row slices, so the divisions vectorise.
    pub fn set_coefficients(&mut self, rho: &[f64]) {
        let (nx, ny) = (self.op.nx, self.op.ny);
        let s = nx + 2;
        // row j: its x-faces, and the y-faces north of it (j < ny − 1)
        let out = (
            Band::new(&mut self.op.ax, s, s),
            Band::new(&mut self.op.ay, s, s),
        );
        par::for_rows(0..ny, 2 * nx, out, move |rows, (mut ax, mut ay)| {
            for j in rows {
                let r = &rho[j * nx..(j + 1) * nx];
                let a = ax.slice_mut(padded(nx, 0, j)..padded(nx, nx - 1, j));
                for (a, w) in a.iter_mut().zip(r.windows(2)) {
                    *a = 2.0 / (w[0] + w[1]);
                }
                if j + 1 < ny {
                    let (below, above) = (r, &rho[(j + 1) * nx..(j + 2) * nx]);
                    let a = ay.slice_mut(padded(nx, 0, j)..padded(nx, 0, j) + nx);
                    for ((a, &s), &n) in a.iter_mut().zip(below).zip(above) {
                        *a = 2.0 / (s + n);
                    }
                }
            }
        });
    }

    /// All face coefficients with solids in the grid: a_f = 1/ρ_f of each face's own
    /// control volume, solid and fluid (laminate.rs); where no solid is, the same as
    /// `set_coefficients`.
    pub fn set_coefficients_with_solids(&mut self, rho: &[f64], solids: FaceSolids) {
        let (nx, ny) = (self.op.nx, self.op.ny);
        let s = nx + 2;
        let out = (
            Band::new(&mut self.op.ax, s, s),
            Band::new(&mut self.op.ay, s, s),
        );
        let (alpha, phases) = (solids.cell_fraction, solids.phases);
        // the face between cells c0 and c1, with its solids at index f
        let coefficient = move |c0: usize, c1: usize, fraction: f64, mass: f64, normal: f64| {
            if mass == 0.0 {
                return 2.0 / (rho[c0] + rho[c1]); // no solid in the face's control volume
            }
            let (fluid, along) = cut_face(rho, alpha, c0, c1, normal, phases);
            face_mobility(fraction, mass, fluid, along)
        };
        par::for_rows(0..ny, 2 * nx, out, move |rows, (mut ax, mut ay)| {
            for j in rows {
                // the interior x-faces of row j: u-faces (i, j) for i in 1..nx
                let a = ax.slice_mut(padded(nx, 0, j)..padded(nx, nx - 1, j));
                for (i, a) in (1..nx).zip(a.iter_mut()) {
                    let (c, f) = (j * nx + i, j * (nx + 1) + i);
                    let (fraction, mass) = (solids.u_fraction[f], solids.u_mass[f]);
                    *a = coefficient(c - 1, c, fraction, mass, solids.u_normal[f]);
                }
                if j + 1 < ny {
                    // the y-faces north of row j: v-faces (i, j + 1)
                    let a = ay.slice_mut(padded(nx, 0, j)..padded(nx, 0, j) + nx);
                    for (i, a) in a.iter_mut().enumerate() {
                        let (c, f) = (j * nx + i, (j + 1) * nx + i);
                        let (fraction, mass) = (solids.v_fraction[f], solids.v_mass[f]);
                        *a = coefficient(c, c + nx, fraction, mass, solids.v_normal[f]);
                    }
                }
            }
        });
    }

    /// Sets the coefficient of the boundary face `k` of side `side` (0 bottom, 1 top,
    /// 2 left, 3 right; k along the side): 2/ρ of the cell inside for a fixed pressure
    /// there, 0 for a wall or an inflow. A nonzero one makes the problem non-singular.
    pub fn set_boundary_face(&mut self, side: usize, k: usize, a: f64) {
        let (nx, ny) = (self.op.nx, self.op.ny);
        let s = nx + 2;
        let at = match side {
            0 => padded(nx, k, 0) - s,
            1 => padded(nx, k, ny - 1),
            2 => padded(nx, 0, k) - 1,
            _ => padded(nx, nx - 1, k),
        };
        match side {
            0 | 1 => self.op.ay[at] = a,
            _ => self.op.ax[at] = a,
        }
        self.dirichlet |= a != 0.0;
    }

    /// The coefficient of boundary face `k` of `side` (as in [`Self::set_boundary_face`]).
    pub fn boundary_face(&self, side: usize, k: usize) -> f64 {
        let (nx, ny) = (self.op.nx, self.op.ny);
        let s = nx + 2;
        match side {
            0 => self.op.ay[padded(nx, k, 0) - s],
            1 => self.op.ay[padded(nx, k, ny - 1)],
            2 => self.op.ax[padded(nx, 0, k) - 1],
            _ => self.op.ax[padded(nx, nx - 1, k)],
        }
    }

    /// The coefficients of the interior x-faces of row j (faces 1..nx, west to east).
    pub fn x_face_row(&self, j: usize) -> &[f64] {
        let nx = self.op.nx;
        &self.op.ax[padded(nx, 0, j)..padded(nx, nx - 1, j)]
    }

    /// The coefficients of the y-faces south of row j (j in 1..ny), west to east.
    pub fn y_face_row(&self, j: usize) -> &[f64] {
        let nx = self.op.nx;
        &self.op.ay[padded(nx, 0, j - 1)..padded(nx, 0, j - 1) + nx]
    }

    /// Sets the coefficient 1/ρ_f of the x-face west of cell (i, j), i in 1..nx.
    #[cfg(test)]
    pub fn set_x_face(&mut self, i: usize, j: usize, a: f64) {
        self.op.ax[padded(self.op.nx, i - 1, j)] = a;
    }

    /// Sets the coefficient 1/ρ_f of the y-face south of cell (i, j), j in 1..ny.
    #[cfg(test)]
    pub fn set_y_face(&mut self, i: usize, j: usize, a: f64) {
        self.op.ay[padded(self.op.nx, i, j - 1)] = a;
    }

    /// The preconditioner's levels from the operator (call after filling it): level 0 its
    /// f32 copy, a coarse face the mean of the two fine faces it covers.
    pub fn update_hierarchy(&mut self) {
        let (op, l0) = (&mut self.op, &mut self.levels[0]);
        let (nx, s) = (op.nx, op.nx + 2);
        let (ax, ay) = (&op.ax, &op.ay);
        op.max_diag = par::max_chunks(op.ny, nx, |j| {
            (0..nx).fold(0.0f64, |m, i| {
                let c = padded(nx, i, j);
                m.max(ax[c - 1] + ax[c] + ay[c - s] + ay[c])
            })
        });
        // the f32 copy, whole padded rows (ghost row 0 with row 0, the last with the last)
        let out = (Band::new(&mut l0.ax, 0, s), Band::new(&mut l0.ay, 0, s));
        par::for_rows(0..op.ny + 2, s, out, move |rows, (mut fx, mut fy)| {
            let r = rows.start * s..rows.end * s;
            for (a, &b) in fx.slice_mut(r.clone()).iter_mut().zip(&ax[r.clone()]) {
                *a = b as f32;
            }
            for (a, &b) in fy.slice_mut(r.clone()).iter_mut().zip(&ay[r]) {
                *a = b as f32;
            }
        });
        l0.update_diag();
        for k in 1..self.levels.len() {
            let (fine, coarse) = self.levels.split_at_mut(k);
            let (f, c) = (&fine[k - 1], &mut coarse[0]);
            let (cnx, cs, fs) = (c.nx, c.stride(), f.stride());
            let out = (Band::new(&mut c.ax, cs, cs), Band::new(&mut c.ay, cs, cs));
            par::for_rows(0..c.ny, 4 * cnx, out, move |rows, (mut cax, mut cay)| {
                for j in rows {
                    for i in 0..cnx {
                        let cc = padded(cnx, i, j);
                        let (f10, f01, f11) = (
                            f.at(2 * i + 1, 2 * j),
                            f.at(2 * i, 2 * j + 1),
                            f.at(2 * i + 1, 2 * j + 1),
                        );
                        cax[cc] = 0.5 * (f.ax[f10] + f.ax[f11]);
                        cay[cc] = 0.5 * (f.ay[f01] + f.ay[f11]);
                    }
                }
            });
            // The west and south boundary faces (the east and north ones are the last
            // cells' own, above): the same mean, so a fixed pressure keeps its weight.
            for j in 0..c.ny {
                let (f0, f1, cc) = (f.at(0, 2 * j), f.at(0, 2 * j + 1), c.at(0, j));
                c.ax[cc - 1] = 0.5 * (f.ax[f0 - 1] + f.ax[f1 - 1]);
            }
            for i in 0..c.nx {
                let (f0, f1, cc) = (f.at(2 * i, 0), f.at(2 * i + 1, 0), c.at(i, 0));
                c.ay[cc - cs] = 0.5 * (f.ay[f0 - fs] + f.ay[f1 - fs]);
            }
            c.update_diag();
        }
    }

    /// z = M⁻¹ r: one V-cycle from zero, in f32; r is read from `levels[0].b` (its f32
    /// copy, written with r) and z left in `levels[0].x`. Returns r·z.
    fn precondition(&mut self) -> f64 {
        let nl = self.levels.len();
        for k in 0..nl - 1 {
            self.levels[k].sweep_from_zero();
            for _ in 1..SMOOTH {
                self.levels[k].sweep(0);
            }
            // Restriction of the residual, the sum over each 2×2 block. The last sweep
            // ended on the black cells ((i + j) odd), whose residual is then zero: only
            // the two red cells of a block, (2i, 2j) and (2i + 1, 2j + 1), contribute.
            let (fine, coarse) = self.levels.split_at_mut(k + 1);
            let (f, c) = (&fine[k], &mut coarse[0]);
            let (cnx, cs) = (c.nx, c.stride());
            par::for_rows(
                0..c.ny,
                4 * cnx,
                Band::new(&mut c.b, cs, cs),
                move |rows, mut cb| {
                    for j in rows {
                        for i in 0..cnx {
                            let (f00, f11) = (f.at(2 * i, 2 * j), f.at(2 * i + 1, 2 * j + 1));
                            cb[padded(cnx, i, j)] = f.residual_at(f00) + f.residual_at(f11);
                        }
                    }
                },
            );
        }
        {
            let l = &mut self.levels[nl - 1];
            l.sweep_from_zero();
            l.sweep(1);
            for _ in 1..COARSE_SWEEPS {
                l.sweep(0);
                l.sweep(1);
            }
        }
        for k in (0..nl - 1).rev() {
            let (fine, coarse) = self.levels.split_at_mut(k + 1);
            let (f, c) = (&mut fine[k], &coarse[0]);
            // coarse row j adds to the fine rows 2j and 2j + 1
            let fs = f.stride();
            let (fnx, cnx) = (f.nx, c.nx);
            let fx = Band::new(&mut f.x, fs, 2 * fs);
            par::for_rows(0..c.ny, 4 * cnx, fx, move |rows, mut fx| {
                for j in rows {
                    for i in 0..cnx {
                        let e = c.x[c.at(i, j)];
                        let (f0, f1) = (padded(fnx, 2 * i, 2 * j), padded(fnx, 2 * i, 2 * j + 1));
                        fx[f0] += e;
                        fx[f0 + 1] += e;
                        fx[f1] += e;
                        fx[f1 + 1] += e;
                    }
                }
            });
            for n in 0..SMOOTH {
                if k == 0 && n + 1 == SMOOTH {
                    return f.sweep_dot(1, &self.r, &mut self.partials);
                }
                f.sweep(1);
            }
        }
        // one level only (never: levels go down to a few cells a side)
        dot(&self.r, &self.levels[0].x, &mut self.partials)
    }

    /// Solves A p = rhs (rhs scaled by h² as in the module comment), starting from `p`.
    /// Without a fixed-pressure face the mean of rhs is removed first (compatibility).
    /// The residual target is `tolerance × ‖rhs‖₂`. Returns the CG iterations.
    pub fn solve(&mut self, rhs: &[f64], p: &mut [f64]) -> usize {
        let (nx, ny) = (self.op.nx, self.op.ny);
        let (s, n) = (nx + 2, self.xp.len());
        let mean = if self.dirichlet {
            0.0
        } else {
            let m = rhs.len();
            par::sum_chunks(par::chunks(m), par::CHUNK, &mut self.partials, |k| {
                rhs[par::chunk(m, k)].iter().sum::<f64>()
            }) / m as f64
        };
        // Work in the padded layout: ghosts stay zero in every vector.
        let p_in = &*p;
        par::for_rows(
            0..ny,
            nx,
            Band::new(&mut self.xp, s, s),
            move |rows, mut xp| {
                for j in rows {
                    let row = padded(nx, 0, j);
                    xp.slice_mut(row..row + nx)
                        .copy_from_slice(&p_in[j * nx..(j + 1) * nx]);
                }
            },
        );
        {
            // r = b − A x, its f32 copy for the V-cycle, and b itself in q (for ‖b‖)
            let (op, xp) = (&self.op, &self.xp);
            let out = (
                Band::new(&mut self.r, s, s),
                Band::new(&mut self.levels[0].b, s, s),
                Band::new(&mut self.q, s, s),
            );
            par::for_rows(0..ny, nx, out, move |rows, (mut r, mut r32, mut bq)| {
                for j in rows {
                    for i in 0..nx {
                        let c = padded(nx, i, j);
                        let b = rhs[j * nx + i] - mean;
                        let res = b - stencil(&op.ax, &op.ay, xp, c, s);
                        r[c] = res;
                        r32[c] = res as f32;
                        bq[c] = b;
                    }
                }
            });
        }
        let norm_b = dot(&self.q, &self.q, &mut self.partials).sqrt();
        let mut rr = dot(&self.r, &self.r, &mut self.partials).sqrt();
        // Warm start only when it helps (after an impulsive change, zero can be closer).
        if norm_b < rr {
            let out = (
                Band::new(&mut self.xp, s, s),
                Band::new(&mut self.r, s, s),
                Band::new(&mut self.levels[0].b, s, s),
            );
            par::for_rows(0..ny, nx, out, move |rows, (mut xp, mut r, mut r32)| {
                for j in rows {
                    for i in 0..nx {
                        let c = padded(nx, i, j);
                        xp[c] = 0.0;
                        r[c] = rhs[j * nx + i] - mean;
                        r32[c] = r[c] as f32;
                    }
                }
            });
            rr = norm_b;
        }
        // Below ~1e-15 of the operator's scale there is nothing left to resolve.
        let xp = &self.xp;
        let pmax = par::max_chunks(par::chunks(n), par::CHUNK, |k| {
            xp[par::chunk(n, k)]
                .iter()
                .fold(0.0f64, |a, &x| a.max(x.abs()))
        })
        .max(1.0);
        let target = (self.tolerance * norm_b).max(1e-15 * self.op.max_diag * pmax);
        let mut it = 0;
        if rr > target {
            let mut rz = self.precondition();
            set_direction(&mut self.d, &self.levels[0].x, 0.0);
            while it < MAX_ITERATIONS {
                it += 1;
                let dq = self.op.apply_dot(&self.d, &mut self.q, &mut self.partials);
                if dq <= 0.0 {
                    break;
                }
                let step = rz / dq;
                let r32 = &mut self.levels[0].b;
                let (x, r) = (&mut self.xp, &mut self.r);
                rr = update_solution(step, &self.d, &self.q, x, r, r32, &mut self.partials).sqrt();
                if rr <= target {
                    break;
                }
                let rz_new = self.precondition();
                let beta = rz_new / rz;
                rz = rz_new;
                set_direction(&mut self.d, &self.levels[0].x, beta);
            }
        }
        let xp = &self.xp;
        par::for_rows(0..ny, nx, Band::new(p, 0, nx), move |rows, mut p| {
            for j in rows {
                let row = padded(nx, 0, j);
                p.slice_mut(j * nx..(j + 1) * nx)
                    .copy_from_slice(&xp[row..row + nx]);
            }
        });
        self.last_iterations = it;
        self.last_residual = if norm_b > 0.0 { rr / norm_b } else { rr };
        self.last_shortfall = if target > 0.0 { rr / target } else { 0.0 };
        it
    }
}

/// Lanes of the reductions below: independent partial sums let the compiler use SIMD
/// (a single running sum is a serial chain it may not reorder).
const LANES: usize = 8;

/// a·b summed in f64, b in f64 (CG's d·q) or f32 (r·z with z the V-cycle's result); per
/// [`par::CHUNK`], the chunks added in order (the same sum for any number of threads).
fn dot<T: Copy + Into<f64> + Sync>(a: &[f64], b: &[T], partials: &mut [f64]) -> f64 {
    let n = a.len();
    par::sum_chunks(par::chunks(n), par::CHUNK, partials, |k| {
        let r = par::chunk(n, k);
        dot_chunk(&a[r.clone()], &b[r])
    })
}

#[inline(always)]
fn dot_chunk<T: Copy + Into<f64>>(a: &[f64], b: &[T]) -> f64 {
    let mut acc = [0.0; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, &y)| x * y.into())
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l].into();
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// CG's new direction d = z + β d (z the V-cycle's result).
fn set_direction(d: &mut [f64], z: &[f32], beta: f64) {
    let n = d.len();
    par::for_rows(
        0..par::chunks(n),
        par::CHUNK,
        Band::new(d, 0, par::CHUNK),
        move |ks, mut d| {
            let r = par::chunk(n, ks.start).start..par::chunk(n, ks.end - 1).end;
            for (d, &z) in d.slice_mut(r.clone()).iter_mut().zip(&z[r]) {
                *d = z as f64 + beta * *d;
            }
        },
    );
}

/// The CG update x += s d, r −= s q, with r's f32 copy for the next V-cycle; returns the
/// new ‖r‖² (per [`par::CHUNK`], added in order).
fn update_solution(
    s: f64,
    d: &[f64],
    q: &[f64],
    x: &mut [f64],
    r: &mut [f64],
    r32: &mut [f32],
    partials: &mut [f64],
) -> f64 {
    let n = r.len();
    let chunks = par::chunks(n);
    let c = par::CHUNK;
    let out = (
        Band::new(x, 0, c),
        Band::new(r, 0, c),
        Band::new(r32, 0, c),
        Band::new(&mut partials[..chunks], 0, 1),
    );
    par::for_rows(
        0..chunks,
        c,
        out,
        move |ks, (mut x, mut r, mut r32, mut part)| {
            for k in ks {
                let at = par::chunk(n, k);
                let (x, r, r32) = (
                    x.slice_mut(at.clone()),
                    r.slice_mut(at.clone()),
                    r32.slice_mut(at.clone()),
                );
                part[k] = update_chunk(s, &d[at.clone()], &q[at], x, r, r32);
            }
        },
    );
    partials[..chunks].iter().sum()
}

#[inline(always)]
fn update_chunk(
    s: f64,
    d: &[f64],
    q: &[f64],
    x: &mut [f64],
    r: &mut [f64],
    r32: &mut [f32],
) -> f64 {
    let mut acc = [0.0; LANES];
    let n = r.len() - r.len() % LANES;
    for ((((xc, rc), dc), qc), bc) in x[..n]
        .chunks_exact_mut(LANES)
        .zip(r[..n].chunks_exact_mut(LANES))
        .zip(d[..n].chunks_exact(LANES))
        .zip(q[..n].chunks_exact(LANES))
        .zip(r32[..n].chunks_exact_mut(LANES))
    {
        for l in 0..LANES {
            xc[l] += s * dc[l];
            rc[l] -= s * qc[l];
            bc[l] = rc[l] as f32;
            acc[l] += rc[l] * rc[l];
        }
    }
    let mut tail = 0.0;
    for k in n..r.len() {
        x[k] += s * d[k];
        r[k] -= s * q[k];
        r32[k] = r[k] as f32;
        tail += r[k] * r[k];
    }
    acc.iter().sum::<f64>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1000:1 two-layer coefficient field: CG must reach 1e-10 in a few iterations.
    #[test]
    fn mgpcg_converges_on_a_density_jump() {
        let (nx, ny) = (64, 64);
        let mut p = Pressure::new(nx, ny, 1e-10);
        for j in 0..ny {
            for i in 1..nx {
                p.set_x_face(i, j, if j < 20 { 1e-3 } else { 1.0 });
            }
        }
        for j in 1..ny {
            for i in 0..nx {
                p.set_y_face(
                    i,
                    j,
                    if j < 20 {
                        1e-3
                    } else if j == 20 {
                        2.0 / 1001.0
                    } else {
                        1.0
                    },
                );
            }
        }
        p.update_hierarchy();
        let mut rhs: Vec<f64> = (0..nx * ny)
            .map(|k| ((k * 7919) % 101) as f64 - 50.0)
            .collect();
        let mean = rhs.iter().sum::<f64>() / rhs.len() as f64;
        rhs.iter_mut().for_each(|x| *x -= mean);
        let mut x = vec![0.0; nx * ny];
        let it = p.solve(&rhs, &mut x);
        assert!(p.last_residual <= 1e-10, "residual {}", p.last_residual);
        assert!(it < 40, "{it} iterations");
    }

    /// A density field with one negative cell (what a cut cell left with φ < 0 in a light
    /// gas made) is not a positive operator: the solve must end far above its target, where
    /// `Fluid::diagnose` sees it; the same field with the cell positive converges.
    #[test]
    fn a_negative_density_shows_as_a_shortfall() {
        let (nx, ny) = (32, 32);
        let rhs: Vec<f64> = (0..nx * ny)
            .map(|k| ((k * 7919) % 101) as f64 - 50.0)
            .collect();
        let shortfall = |bad: f64| {
            let mut rho: Vec<f64> = (0..nx * ny)
                .map(|k| if k / nx < 12 { 1000.0 } else { 0.1 })
                .collect();
            rho[13 * nx + 4] = bad;
            let mut p = Pressure::new(nx, ny, 3e-8);
            p.set_coefficients(&rho);
            p.update_hierarchy();
            let mut x = vec![0.0; nx * ny];
            p.solve(&rhs, &mut x);
            p.last_shortfall
        };
        let (good, negative) = (shortfall(0.1), shortfall(-0.18));
        assert!(good <= 1.0, "positive densities: shortfall {good}");
        assert!(negative > 1e3, "a negative density: shortfall {negative}");
    }
}
