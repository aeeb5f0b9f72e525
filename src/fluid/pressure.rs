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

/// The finest operator in f64, the one CG solves and the velocity correction uses.
#[derive(Clone)]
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
    /// out = A x over the interior cells.
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        let s = self.nx + 2;
        for j in 0..self.ny {
            let row = padded(self.nx, 0, j);
            for (c, o) in out.iter_mut().enumerate().skip(row).take(self.nx) {
                *o = stencil(&self.ax, &self.ay, x, c, s);
            }
        }
    }
}

/// One multigrid level of the preconditioner, in f32: the V-cycle only has to approximate
/// A⁻¹, and half the bytes is what its memory-bound sweeps need (CG stays in f64).
#[derive(Clone)]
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
        let s = self.stride();
        for j in 0..self.ny {
            for i in 0..self.nx {
                let c = self.at(i, j);
                let d = self.ax[c - 1] + self.ax[c] + self.ay[c - s] + self.ay[c];
                // A cell with no open face would be singular on its own; never happens in
                // a connected box, the guard keeps the smoother finite.
                self.inv_diag[c] = if d > 0.0 { 1.0 / d } else { 0.0 };
            }
        }
    }

    #[inline(always)]
    fn residual_at(&self, c: usize) -> f32 {
        self.b[c] - stencil(&self.ax, &self.ay, &self.x, c, self.stride())
    }

    /// Gauss–Seidel update of the cells of `colour` ((i + j) % 2) in row j.
    #[inline(always)]
    fn relax_row(&mut self, j: usize, colour: usize) {
        let row = self.at(0, j);
        let s = self.stride();
        let mut c = row + (j + colour) % 2;
        while c < row + self.nx {
            // x_c ← (b_c + Σ_f a_f x_nb) / Σ_f a_f, the residual form without x_c itself.
            // SAFETY: c is an interior cell of the padded layout (see `stencil`).
            unsafe {
                let x = &self.x;
                let sum = *self.b.get_unchecked(c)
                    + *self.ax.get_unchecked(c - 1) * *x.get_unchecked(c - 1)
                    + *self.ax.get_unchecked(c) * *x.get_unchecked(c + 1)
                    + *self.ay.get_unchecked(c - s) * *x.get_unchecked(c - s)
                    + *self.ay.get_unchecked(c) * *x.get_unchecked(c + s);
                *self.x.get_unchecked_mut(c) = sum * *self.inv_diag.get_unchecked(c);
            }
            c += 2;
        }
    }

    /// The first red-black sweep from x = 0 (the V-cycle's start on every level): the red
    /// cells' neighbours are all zero, so their update is x = b / Σ a_f; the black update
    /// reads only red neighbours. No fill of x, and half a sweep's stencils saved.
    fn sweep_from_zero(&mut self) {
        for j in 0..=self.ny {
            if j < self.ny {
                let row = self.at(0, j);
                let mut c = row + j % 2;
                while c < row + self.nx {
                    self.x[c] = self.b[c] * self.inv_diag[c];
                    c += 2;
                }
            }
            if j > 0 {
                self.relax_row(j - 1, 1);
            }
        }
    }

    /// One red-black Gauss–Seidel sweep, colour `first` then the other, in one pass over
    /// memory: row j of the first colour, then row j − 1 of the second, whose four
    /// neighbours are all updated by then. The same arithmetic as two full colour passes.
    fn sweep(&mut self, first: usize) {
        let second = 1 - first;
        for j in 0..=self.ny {
            if j < self.ny {
                self.relax_row(j, first);
            }
            if j > 0 {
                self.relax_row(j - 1, second);
            }
        }
    }
}

#[derive(Clone)]
pub struct Pressure {
    op: Operator,
    levels: Vec<Level>,
    // CG work vectors, padded layout of the finest level
    xp: Vec<f64>,
    r: Vec<f64>,
    d: Vec<f64>,
    q: Vec<f64>,
    /// Relative tolerance on ‖r‖₂/‖b‖₂.
    pub tolerance: f64,
    /// Some boundary face has a fixed pressure (no null space to remove).
    dirichlet: bool,
    pub last_iterations: usize,
    pub last_residual: f64,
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
            tolerance,
            dirichlet: false,
            last_iterations: 0,
            last_residual: 0.0,
        }
    }

    /// All face coefficients from the cell densities: a_f = 1/ρ_f with ρ_f the mean of the
    /// two cells (walls stay 0). Row slices, so the divisions vectorise.
    pub fn set_coefficients(&mut self, rho: &[f64]) {
        let (nx, ny) = (self.op.nx, self.op.ny);
        for j in 0..ny {
            let r = &rho[j * nx..(j + 1) * nx];
            let a = &mut self.op.ax[padded(nx, 0, j)..padded(nx, nx - 1, j)];
            for (a, w) in a.iter_mut().zip(r.windows(2)) {
                *a = 2.0 / (w[0] + w[1]);
            }
        }
        for j in 1..ny {
            let (below, above) = (&rho[(j - 1) * nx..j * nx], &rho[j * nx..(j + 1) * nx]);
            let a = &mut self.op.ay[padded(nx, 0, j - 1)..padded(nx, 0, j - 1) + nx];
            for ((a, &s), &n) in a.iter_mut().zip(below).zip(above) {
                *a = 2.0 / (s + n);
            }
        }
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
        let s = op.nx + 2;
        op.max_diag = 0.0;
        for j in 0..op.ny {
            for i in 0..op.nx {
                let c = padded(op.nx, i, j);
                let d = op.ax[c - 1] + op.ax[c] + op.ay[c - s] + op.ay[c];
                op.max_diag = op.max_diag.max(d);
            }
        }
        for (a, &b) in l0.ax.iter_mut().zip(&op.ax) {
            *a = b as f32;
        }
        for (a, &b) in l0.ay.iter_mut().zip(&op.ay) {
            *a = b as f32;
        }
        l0.update_diag();
        for k in 1..self.levels.len() {
            let (fine, coarse) = self.levels.split_at_mut(k);
            let (f, c) = (&fine[k - 1], &mut coarse[0]);
            for j in 0..c.ny {
                for i in 0..c.nx {
                    let cc = c.at(i, j);
                    let (f10, f01, f11) = (
                        f.at(2 * i + 1, 2 * j),
                        f.at(2 * i, 2 * j + 1),
                        f.at(2 * i + 1, 2 * j + 1),
                    );
                    c.ax[cc] = 0.5 * (f.ax[f10] + f.ax[f11]);
                    c.ay[cc] = 0.5 * (f.ay[f01] + f.ay[f11]);
                }
            }
            // The west and south boundary faces (the east and north ones are the last
            // cells' own, above): the same mean, so a fixed pressure keeps its weight.
            let (fs, cs) = (f.stride(), c.stride());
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
    /// copy, written with r) and z left in `levels[0].x`.
    fn precondition(&mut self) {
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
            for j in 0..c.ny {
                for i in 0..c.nx {
                    let (f00, f11) = (f.at(2 * i, 2 * j), f.at(2 * i + 1, 2 * j + 1));
                    let cc = c.at(i, j);
                    c.b[cc] = f.residual_at(f00) + f.residual_at(f11);
                }
            }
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
            for j in 0..c.ny {
                for i in 0..c.nx {
                    let e = c.x[c.at(i, j)];
                    let (f0, f1) = (f.at(2 * i, 2 * j), f.at(2 * i, 2 * j + 1));
                    f.x[f0] += e;
                    f.x[f0 + 1] += e;
                    f.x[f1] += e;
                    f.x[f1 + 1] += e;
                }
            }
            for _ in 0..SMOOTH {
                f.sweep(1);
            }
        }
    }

    /// Solves A p = rhs (rhs scaled by h² as in the module comment), starting from `p`.
    /// Without a fixed-pressure face the mean of rhs is removed first (compatibility).
    /// The residual target is `tolerance × ‖rhs‖₂`. Returns the CG iterations.
    pub fn solve(&mut self, rhs: &[f64], p: &mut [f64]) -> usize {
        let (nx, ny) = (self.op.nx, self.op.ny);
        let s = nx + 2;
        let mean = if self.dirichlet {
            0.0
        } else {
            rhs.iter().sum::<f64>() / rhs.len() as f64
        };
        // Work in the padded layout: ghosts stay zero in every vector.
        let mut norm_b = 0.0;
        let mut rr = 0.0;
        for j in 0..ny {
            for i in 0..nx {
                self.xp[padded(nx, i, j)] = p[j * nx + i];
            }
        }
        for j in 0..ny {
            for i in 0..nx {
                let c = padded(nx, i, j);
                let b = rhs[j * nx + i] - mean;
                let r = b - stencil(&self.op.ax, &self.op.ay, &self.xp, c, s);
                self.r[c] = r;
                self.levels[0].b[c] = r as f32;
                norm_b += b * b;
                rr += r * r;
            }
        }
        let (norm_b, mut rr) = (norm_b.sqrt(), rr.sqrt());
        // Warm start only when it helps (after an impulsive change, zero can be closer).
        if norm_b < rr {
            for j in 0..ny {
                for i in 0..nx {
                    let c = padded(nx, i, j);
                    self.xp[c] = 0.0;
                    self.r[c] = rhs[j * nx + i] - mean;
                    self.levels[0].b[c] = self.r[c] as f32;
                }
            }
            rr = norm_b;
        }
        // Below ~1e-15 of the operator's scale there is nothing left to resolve.
        let pmax = self.xp.iter().fold(0.0f64, |a, &x| a.max(x.abs())).max(1.0);
        let target = (self.tolerance * norm_b).max(1e-15 * self.op.max_diag * pmax);
        let mut it = 0;
        if rr > target {
            self.precondition();
            let mut rz = dot(&self.r, &self.levels[0].x);
            for (d, &z) in self.d.iter_mut().zip(&self.levels[0].x) {
                *d = z as f64;
            }
            while it < MAX_ITERATIONS {
                it += 1;
                self.op.apply(&self.d, &mut self.q);
                let dq = dot(&self.d, &self.q);
                if dq <= 0.0 {
                    break;
                }
                let step = rz / dq;
                let r32 = &mut self.levels[0].b;
                rr = update_solution(step, &self.d, &self.q, &mut self.xp, &mut self.r, r32).sqrt();
                if rr <= target {
                    break;
                }
                self.precondition();
                let rz_new = dot(&self.r, &self.levels[0].x);
                let beta = rz_new / rz;
                rz = rz_new;
                for (d, &z) in self.d.iter_mut().zip(&self.levels[0].x) {
                    *d = z as f64 + beta * *d;
                }
            }
        }
        for j in 0..ny {
            for i in 0..nx {
                p[j * nx + i] = self.xp[padded(nx, i, j)];
            }
        }
        self.last_iterations = it;
        self.last_residual = if norm_b > 0.0 { rr / norm_b } else { rr };
        it
    }
}

/// Lanes of the reductions below: independent partial sums let the compiler use SIMD
/// (a single running sum is a serial chain it may not reorder).
const LANES: usize = 8;

/// a·b summed in f64, b in f64 (CG's d·q) or f32 (r·z with z the V-cycle's result).
fn dot<T: Copy + Into<f64>>(a: &[f64], b: &[T]) -> f64 {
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

/// The CG update x += s d, r −= s q, with r's f32 copy for the next V-cycle; returns the
/// new ‖r‖².
fn update_solution(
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
}
