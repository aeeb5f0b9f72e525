//! The viscous term of Eq. 2, (1/ρ) ∂/∂x_j [μ (∂u_i/∂x_j + ∂u_j/∂x_i)], explicit, on the
//! MAC grid: normal stresses at cell centres, shear stress at cell corners. Built only when
//! a phase has μ > 0; an inviscid case never touches this file.
//!
//! Walls: "free-slip" sets the wall shear stress to zero; "no-slip" uses a ghost velocity
//! −u across the wall (u = 0 on it).

use super::grid::Grid;
use super::Fluid;
use crate::case::Walls;

#[derive(Clone)]
pub struct Viscous {
    mu: Vec<f64>,
    du: Vec<f64>,
    dv: Vec<f64>,
}

impl Viscous {
    pub fn new(g: &Grid) -> Self {
        Viscous {
            mu: vec![0.0; g.cells()],
            du: vec![0.0; g.u_faces()],
            dv: vec![0.0; g.v_faces()],
        }
    }

    /// Explicit diffusion limit Δt ≤ h²/(8 ν_max); ν of a mixture cell never exceeds the
    /// larger of the phases' (mediant inequality).
    pub fn stable_dt(&self, f: &Fluid) -> f64 {
        let nu = (f.mu_liquid / f.rho_liquid).max(f.mu_gas / f.rho_gas);
        if nu > 0.0 {
            f.grid.h * f.grid.h / (8.0 * nu)
        } else {
            f64::INFINITY
        }
    }

    /// Shear stress τ_xy at corner (i, j) (x = i h, y = j h).
    fn shear(&self, f: &Fluid, i: usize, j: usize) -> f64 {
        let g = &f.grid;
        let (nx, ny, h) = (g.nx, g.ny, g.h);
        let on_wall = i == 0 || i == nx || j == 0 || j == ny;
        if on_wall && f.walls == Walls::FreeSlip {
            return 0.0;
        }
        if (i == 0 || i == nx) && (j == 0 || j == ny) {
            return 0.0; // box corner: no tangential velocity on either wall
        }
        let mut mu_sum = 0.0;
        let mut n = 0.0;
        for (a, b) in [
            (i.wrapping_sub(1), j.wrapping_sub(1)),
            (i, j.wrapping_sub(1)),
            (i.wrapping_sub(1), j),
            (i, j),
        ] {
            if a < nx && b < ny {
                mu_sum += self.mu[g.c(a, b)];
                n += 1.0;
            }
        }
        let mu = mu_sum / n;
        // ∂u/∂y between u(i, j−1) and u(i, j); ∂v/∂x between v(i−1, j) and v(i, j)
        let du_dy = if j == 0 {
            2.0 * f.u[g.u(i, 0)] / h
        } else if j == ny {
            -2.0 * f.u[g.u(i, ny - 1)] / h
        } else {
            (f.u[g.u(i, j)] - f.u[g.u(i, j - 1)]) / h
        };
        let dv_dx = if i == 0 {
            2.0 * f.v[g.v(0, j)] / h
        } else if i == nx {
            -2.0 * f.v[g.v(nx - 1, j)] / h
        } else {
            (f.v[g.v(i, j)] - f.v[g.v(i - 1, j)]) / h
        };
        mu * (du_dy + dv_dx)
    }

    /// Δt × viscous acceleration on every u- and v-face from the last step.
    pub fn increments(&self) -> (&[f64], &[f64]) {
        (&self.du, &self.dv)
    }

    pub fn apply(&mut self, f: &mut Fluid, dt: f64) {
        let g = f.grid;
        let (nx, ny, h) = (g.nx, g.ny, g.h);
        for (m, &phi) in self.mu.iter_mut().zip(&f.phi) {
            *m = f.mu_gas + (f.mu_liquid - f.mu_gas) * phi;
        }
        let txx = |c_i: usize, j: usize| {
            2.0 * self.mu[g.c(c_i, j)] * (f.u[g.u(c_i + 1, j)] - f.u[g.u(c_i, j)]) / h
        };
        let tyy = |i: usize, c_j: usize| {
            2.0 * self.mu[g.c(i, c_j)] * (f.v[g.v(i, c_j + 1)] - f.v[g.v(i, c_j)]) / h
        };
        for j in 0..ny {
            for i in 1..nx {
                let rho = 0.5 * (f.rho[g.c(i - 1, j)] + f.rho[g.c(i, j)]);
                let div = (txx(i, j) - txx(i - 1, j)) / h
                    + (self.shear(f, i, j + 1) - self.shear(f, i, j)) / h;
                self.du[g.u(i, j)] = dt * div / rho;
            }
        }
        for j in 1..ny {
            for i in 0..nx {
                let rho = 0.5 * (f.rho[g.c(i, j - 1)] + f.rho[g.c(i, j)]);
                let div = (self.shear(f, i + 1, j) - self.shear(f, i, j)) / h
                    + (tyy(i, j) - tyy(i, j - 1)) / h;
                self.dv[g.v(i, j)] = dt * div / rho;
            }
        }
        for (u, d) in f.u.iter_mut().zip(&self.du) {
            *u += d;
        }
        for (v, d) in f.v.iter_mut().zip(&self.dv) {
            *v += d;
        }
    }
}
