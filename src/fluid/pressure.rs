//! The pressure Poisson equation of the projection, ∇·((1/ρ)∇p) = ∇·u*/Δt, on the MAC
//! grid with closed walls (homogeneous Neumann), solved by conjugate gradients
//! preconditioned with one geometric multigrid V-cycle, warm-started from the last pressure.
//!
//! Discretisation (scaled by h², per cell i):  Σ_f a_f (p_i − p_nb) = −h Σ_f ±u*_f / Δt,
//! a_f = 1/ρ_f at the face. With ρ_f the same face density the correction u = u* − Δt a_f
//! ∇p uses, a liquid at rest in gravity is an exact discrete solution (still water).
//!
//! Multigrid: cell-centred, 2×2 agglomeration, piecewise-constant transfer, coarse face
//! coefficient = mean of the two fine faces it covers, red-black Gauss–Seidel smoothing
//! (red-black before, black-red after, so the V-cycle is a symmetric preconditioner). The
//! coarsest level (≤ 8 cells a side, or odd) gets symmetric Gauss–Seidel sweeps.

struct Level {
    nx: usize,
    ny: usize,
    /// 1/ρ on x-faces ((nx+1)·ny, zero on walls) and y-faces (nx·(ny+1)).
    ax: Vec<f64>,
    ay: Vec<f64>,
    diag: Vec<f64>,
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
}

impl Level {
    fn new(nx: usize, ny: usize) -> Self {
        Level {
            nx,
            ny,
            ax: vec![0.0; (nx + 1) * ny],
            ay: vec![0.0; nx * (ny + 1)],
            diag: vec![0.0; nx * ny],
            x: vec![0.0; nx * ny],
            b: vec![0.0; nx * ny],
            r: vec![0.0; nx * ny],
        }
    }

    fn update_diag(&mut self) {
        let (nx, ny) = (self.nx, self.ny);
        for j in 0..ny {
            for i in 0..nx {
                let d = self.ax[j * (nx + 1) + i]
                    + self.ax[j * (nx + 1) + i + 1]
                    + self.ay[j * nx + i]
                    + self.ay[(j + 1) * nx + i];
                // A cell with no open face would be singular on its own; never happens in
                // a connected box, the guard keeps the smoother finite.
                self.diag[j * nx + i] = if d > 0.0 { d } else { 1.0 };
            }
        }
    }

    /// (A x)_i = Σ_f a_f (x_i − x_nb) for cell (i, j).
    #[inline]
    fn apply_at(&self, x: &[f64], i: usize, j: usize) -> f64 {
        let (nx, ny) = (self.nx, self.ny);
        let c = j * nx + i;
        let xc = x[c];
        let mut s = 0.0;
        if i > 0 {
            s += self.ax[j * (nx + 1) + i] * (xc - x[c - 1]);
        }
        if i + 1 < nx {
            s += self.ax[j * (nx + 1) + i + 1] * (xc - x[c + 1]);
        }
        if j > 0 {
            s += self.ay[j * nx + i] * (xc - x[c - nx]);
        }
        if j + 1 < ny {
            s += self.ay[(j + 1) * nx + i] * (xc - x[c + nx]);
        }
        s
    }

    fn apply(&self, x: &[f64], out: &mut [f64]) {
        for j in 0..self.ny {
            for i in 0..self.nx {
                out[j * self.nx + i] = self.apply_at(x, i, j);
            }
        }
    }

    /// One Gauss–Seidel pass over the cells of one colour ((i + j) % 2 == colour).
    fn smooth_colour(&mut self, colour: usize) {
        let nx = self.nx;
        for j in 0..self.ny {
            let start = (j + colour) % 2;
            for i in (start..nx).step_by(2) {
                let c = j * nx + i;
                let ax_ = self.apply_at(&self.x, i, j);
                // x_c ← (b_c + Σ a_f x_nb)/diag_c, written via the residual
                let res = self.b[c] - ax_;
                self.x[c] += res / self.diag[c];
            }
        }
    }

    fn residual(&mut self) {
        for j in 0..self.ny {
            for i in 0..self.nx {
                let c = j * self.nx + i;
                self.r[c] = self.b[c] - self.apply_at(&self.x, i, j);
            }
        }
    }
}

pub struct Pressure {
    levels: Vec<Level>,
    // CG work vectors (finest level size)
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    q: Vec<f64>,
    /// Relative tolerance on ‖r‖₂/‖b‖₂.
    pub tolerance: f64,
    pub last_iterations: usize,
    pub last_residual: f64,
}

const SMOOTH: usize = 2;
const COARSE_SWEEPS: usize = 30;

impl Pressure {
    pub fn new(nx: usize, ny: usize, tolerance: f64) -> Self {
        let mut levels = vec![Level::new(nx, ny)];
        let (mut cx, mut cy) = (nx, ny);
        while cx % 2 == 0 && cy % 2 == 0 && cx > 8 && cy > 8 {
            cx /= 2;
            cy /= 2;
            levels.push(Level::new(cx, cy));
        }
        let n = nx * ny;
        Pressure {
            levels,
            r: vec![0.0; n],
            z: vec![0.0; n],
            d: vec![0.0; n],
            q: vec![0.0; n],
            tolerance,
            last_iterations: 0,
            last_residual: 0.0,
        }
    }

    /// Finest-level face coefficients 1/ρ_f to fill: (x-faces, y-faces).
    pub fn coefficients_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        let l = &mut self.levels[0];
        (&mut l.ax, &mut l.ay)
    }

    /// Coarse-level coefficients from the finest (call after filling them).
    pub fn update_hierarchy(&mut self) {
        self.levels[0].update_diag();
        for k in 1..self.levels.len() {
            let (fine, coarse) = self.levels.split_at_mut(k);
            let (f, c) = (&fine[k - 1], &mut coarse[0]);
            let (fnx, cnx, cny) = (f.nx, c.nx, c.ny);
            for j in 0..cny {
                for i in 0..=cnx {
                    let a =
                        f.ax[(2 * j) * (fnx + 1) + 2 * i] + f.ax[(2 * j + 1) * (fnx + 1) + 2 * i];
                    c.ax[j * (cnx + 1) + i] = 0.5 * a;
                }
            }
            for j in 0..=cny {
                for i in 0..cnx {
                    let a = f.ay[(2 * j) * fnx + 2 * i] + f.ay[(2 * j) * fnx + 2 * i + 1];
                    c.ay[j * cnx + i] = 0.5 * a;
                }
            }
            c.update_diag();
        }
    }

    /// z = M⁻¹ r: one V-cycle from zero.
    fn precondition(&mut self) {
        let nl = self.levels.len();
        self.levels[0].b.copy_from_slice(&self.r);
        self.levels[0].x.fill(0.0);
        for k in 0..nl {
            if k == nl - 1 {
                let l = &mut self.levels[k];
                for _ in 0..COARSE_SWEEPS {
                    l.smooth_colour(0);
                    l.smooth_colour(1);
                    l.smooth_colour(1);
                    l.smooth_colour(0);
                }
                break;
            }
            {
                let l = &mut self.levels[k];
                for _ in 0..SMOOTH {
                    l.smooth_colour(0);
                    l.smooth_colour(1);
                }
                l.residual();
            }
            let (fine, coarse) = self.levels.split_at_mut(k + 1);
            let (f, c) = (&fine[k], &mut coarse[0]);
            for j in 0..c.ny {
                for i in 0..c.nx {
                    let fi = |a: usize, b: usize| f.r[b * f.nx + a];
                    c.b[j * c.nx + i] = fi(2 * i, 2 * j)
                        + fi(2 * i + 1, 2 * j)
                        + fi(2 * i, 2 * j + 1)
                        + fi(2 * i + 1, 2 * j + 1);
                }
            }
            c.x.fill(0.0);
        }
        for k in (0..nl - 1).rev() {
            let (fine, coarse) = self.levels.split_at_mut(k + 1);
            let (f, c) = (&mut fine[k], &coarse[0]);
            for j in 0..f.ny {
                for i in 0..f.nx {
                    f.x[j * f.nx + i] += c.x[(j / 2) * c.nx + i / 2];
                }
            }
            for _ in 0..SMOOTH {
                f.smooth_colour(1);
                f.smooth_colour(0);
            }
        }
        self.z.copy_from_slice(&self.levels[0].x);
    }

    /// Solves A p = rhs (rhs scaled by h² as in the module comment), starting from `p`.
    /// The mean of rhs is removed first (closed box: compatibility). Returns iterations.
    pub fn solve(&mut self, rhs: &[f64], p: &mut [f64]) -> usize {
        let n = rhs.len();
        let mean = rhs.iter().sum::<f64>() / n as f64;
        let norm_b = rhs
            .iter()
            .map(|b| (b - mean) * (b - mean))
            .sum::<f64>()
            .sqrt();
        self.levels[0].apply(p, &mut self.q);
        for k in 0..n {
            self.r[k] = rhs[k] - mean - self.q[k];
        }
        let mut rr = dot(&self.r, &self.r).sqrt();
        // Below ~1e-15 of the operator's scale there is nothing left to resolve.
        let floor = 1e-15
            * self.levels[0].diag.iter().fold(0.0f64, |a, &d| a.max(d))
            * p.iter().fold(0.0f64, |a, &x| a.max(x.abs())).max(1.0);
        let target = (self.tolerance * norm_b).max(floor);
        let mut it = 0;
        if rr > target {
            self.precondition();
            self.d.copy_from_slice(&self.z);
            let mut rz = dot(&self.r, &self.z);
            while it < 200 {
                it += 1;
                self.levels[0].apply(&self.d, &mut self.q);
                let dq = dot(&self.d, &self.q);
                if dq <= 0.0 {
                    break;
                }
                let step = rz / dq;
                for k in 0..n {
                    p[k] += step * self.d[k];
                    self.r[k] -= step * self.q[k];
                }
                rr = dot(&self.r, &self.r).sqrt();
                if rr <= target {
                    break;
                }
                self.precondition();
                let rz_new = dot(&self.r, &self.z);
                let beta = rz_new / rz;
                rz = rz_new;
                for k in 0..n {
                    self.d[k] = self.z[k] + beta * self.d[k];
                }
            }
        }
        self.last_iterations = it;
        self.last_residual = if norm_b > 0.0 { rr / norm_b } else { rr };
        it
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1000:1 two-layer coefficient field: CG must reach 1e-10 in a few iterations.
    #[test]
    fn mgpcg_converges_on_a_density_jump() {
        let (nx, ny) = (64, 64);
        let mut p = Pressure::new(nx, ny, 1e-10);
        {
            let (ax, ay) = p.coefficients_mut();
            for j in 0..ny {
                for i in 1..nx {
                    ax[j * (nx + 1) + i] = if j < 20 { 1e-3 } else { 1.0 };
                }
            }
            for j in 1..ny {
                for i in 0..nx {
                    ay[j * nx + i] = if j < 20 {
                        1e-3
                    } else if j == 20 {
                        2.0 / 1001.0
                    } else {
                        1.0
                    };
                }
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
