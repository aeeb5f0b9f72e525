//! Momentum advection, the ∂(u_i u_j)/∂x_j of Eq. 2, in conservative form and consistent
//! with the VOF mass transport (Rudman 1998; Weymouth & Yue's fluxes): the mass crossing
//! each face of a staggered momentum cell is built from the same liquid fluxes that moved
//! φ, so momentum is carried by exactly the mass that moved. At a density ratio of 1000
//! this is what keeps heavy-liquid momentum from being dumped into light gas cells (the
//! blow-ups of non-conservative schemes after the dam-break wall impact).
//!
//!   (ρu)ⁿ⁺¹ = ρⁿ_u uⁿ − Σ_faces M_f ũ_f,    uⁿ⁺¹ = (ρu)ⁿ⁺¹ / ρⁿ⁺¹_u
//!
//! M_f: the mass per unit depth through a face of the u- (or v-) control volume over the
//! step, the mean of the two cell-face mass fluxes it spans; ũ_f: u at that face from a
//! van Leer limited upwind-biased interpolation (second order, bounded).

use super::grid::Grid;

/// van Leer limiter ψ(r) = (r + |r|)/(1 + |r|).
#[inline]
fn van_leer(r: f64) -> f64 {
    (r + r.abs()) / (1.0 + r.abs())
}

/// Across the interface the stencil mixes liquid and gas velocities, and a second-order
/// face value times a mass flux that changes the control volume's mass by a large factor
/// is not a convex combination of the neighbours any more: with the mass-weighted update
/// uⁿ⁺¹ = (mⁿ u − Σ M_f ũ_f)/mⁿ⁺¹ the correction ũ_f − u_up is multiplied by M_f/mⁿ⁺¹,
/// a "mass Courant number" of up to ρ_l/ρ_g (a liquid-laden CV draining into gas, or liquid
/// entering a gas CV). So the face value is second order (van Leer) only where both control
/// volumes are single-phase, their densities within `SINGLE_PHASE` (as a fraction of φ) of
/// ρ_g or ρ_l, and first-order upwind (a convex, bounded update) in the interface band.
/// Measured, dam break 128² to t = 1 s: with a density-ratio switch at 1.5 instead (which
/// let CVs with φ up to 5·10⁻⁴ of liquid, or liquid CVs with φ > 0.67, take the second-order
/// value), a sustained gas wall jet at 11–13 m/s ran along the walls ahead of the thin
/// run-up sheet (t = 0.40–0.65 s) and the largest speed reached 25.6 m/s; with this test
/// the gas there moves at the liquid's ≈ 7 m/s.
const SINGLE_PHASE: f64 = 1e-6;

/// Face value between `up` and `down` (flow from up to down), `far` one further upwind;
/// second order (van Leer) when the control volumes' densities `rho_up`, `rho_down` both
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

/// Face value between `up` and `down` (flow from up to down), `far` one further upwind.
#[inline]
fn limited(far: f64, up: f64, down: f64) -> f64 {
    let delta = down - up;
    if delta == 0.0 {
        return up;
    }
    up + 0.5 * van_leer((up - far) / delta) * delta
}

#[derive(Clone)]
pub struct Momentum {
    /// Mass fluxes through cell faces over the step [kg/m³ × fraction of h²].
    mass_x: Vec<f64>,
    mass_y: Vec<f64>,
    u_new: Vec<f64>,
    v_new: Vec<f64>,
    /// Density of each u- and v-control volume before the step (mean of its two cells).
    rho_u: Vec<f64>,
    rho_v: Vec<f64>,
    /// Momentum fluxes, each face of a control volume computed once: at cell centres
    /// (nx·ny) and at cell corners ((nx+1)·(ny+1); zero on the walls).
    flux_a: Vec<f64>,
    flux_b: Vec<f64>,
}

impl Momentum {
    pub fn new(g: &Grid) -> Self {
        Momentum {
            mass_x: vec![0.0; g.u_faces()],
            mass_y: vec![0.0; g.v_faces()],
            u_new: vec![0.0; g.u_faces()],
            v_new: vec![0.0; g.v_faces()],
            rho_u: vec![0.0; g.u_faces()],
            rho_v: vec![0.0; g.v_faces()],
            flux_a: vec![0.0; g.cells()],
            flux_b: vec![0.0; (g.nx + 1) * (g.ny + 1)],
        }
    }

    /// Advances u, v by the advection term over `dt`, given the VOF liquid fluxes of the
    /// step and the cell densities before (`rho_old`) and after (`rho_new`) it.
    #[allow(clippy::too_many_arguments)]
    pub fn advect(
        &mut self,
        g: &Grid,
        u: &mut [f64],
        v: &mut [f64],
        liquid_flux_x: &[f64],
        liquid_flux_y: &[f64],
        rho_old: &[f64],
        rho_new: &[f64],
        rho_liquid: f64,
        rho_gas: f64,
        dt: f64,
    ) {
        let (nx, ny) = (g.nx, g.ny);
        let k = dt / g.h;
        let band = SINGLE_PHASE * (rho_liquid - rho_gas);
        let pure = (rho_gas + band, rho_liquid - band);
        // Cell-face mass fluxes: liquid part from the VOF, gas part the rest of the volume.
        for f in 0..g.u_faces() {
            let sigma = u[f] * k;
            self.mass_x[f] = rho_liquid * liquid_flux_x[f] + rho_gas * (sigma - liquid_flux_x[f]);
        }
        for f in 0..g.v_faces() {
            let sigma = v[f] * k;
            self.mass_y[f] = rho_liquid * liquid_flux_y[f] + rho_gas * (sigma - liquid_flux_y[f]);
        }
        for j in 0..ny {
            for i in 0..=nx {
                let (a, b) = (i.saturating_sub(1), i.min(nx - 1));
                self.rho_u[g.u(i, j)] = 0.5 * (rho_old[g.c(a, j)] + rho_old[g.c(b, j)]);
            }
        }
        for j in 0..=ny {
            for i in 0..nx {
                let (a, b) = (j.saturating_sub(1), j.min(ny - 1));
                self.rho_v[g.v(i, j)] = 0.5 * (rho_old[g.c(i, a)] + rho_old[g.c(i, b)]);
            }
        }

        let ci = |a: isize, n: usize| a.clamp(0, n as isize) as usize;
        let stride = nx + 1;

        // u control volumes (interior faces i = 1..nx-1, spanning cells i-1 and i).
        // x-fluxes at cell centres, each computed once and shared by its two neighbours.
        for j in 0..ny {
            for c in 0..nx {
                let m = 0.5 * (self.mass_x[g.u(c, j)] + self.mass_x[g.u(c + 1, j)]);
                let uf = |a: isize| u[g.u(ci(a, nx), j)];
                let rf = |a: isize| self.rho_u[g.u(ci(a, nx), j)];
                let (c0, c1) = (c as isize, c as isize + 1);
                let val = if m >= 0.0 {
                    face_value(uf(c0 - 1), uf(c0), uf(c1), rf(c0), rf(c1), pure)
                } else {
                    face_value(uf(c1 + 1), uf(c1), uf(c0), rf(c1), rf(c0), pure)
                };
                self.flux_a[g.c(c, j)] = m * val;
            }
        }
        // y-fluxes at the corners (i, row); zero on the floor and lid
        for row in 1..ny {
            for i in 1..nx {
                let m = 0.5 * (self.mass_y[g.v(i - 1, row)] + self.mass_y[g.v(i, row)]);
                let uc = |b: isize| u[g.u(i, ci(b, ny - 1))];
                let rc = |b: isize| self.rho_u[g.u(i, ci(b, ny - 1))];
                let (r0, r1) = (row as isize - 1, row as isize);
                let val = if m >= 0.0 {
                    face_value(uc(r0 - 1), uc(r0), uc(r1), rc(r0), rc(r1), pure)
                } else {
                    face_value(uc(r1 + 1), uc(r1), uc(r0), rc(r1), rc(r0), pure)
                };
                self.flux_b[row * stride + i] = m * val;
            }
        }
        self.u_new.copy_from_slice(u);
        for j in 0..ny {
            for i in 1..nx {
                let out = self.flux_a[g.c(i, j)] - self.flux_a[g.c(i - 1, j)]
                    + self.flux_b[(j + 1) * stride + i]
                    - self.flux_b[j * stride + i];
                let m_old = 0.5 * (rho_old[g.c(i - 1, j)] + rho_old[g.c(i, j)]);
                let m_new = 0.5 * (rho_new[g.c(i - 1, j)] + rho_new[g.c(i, j)]);
                self.u_new[g.u(i, j)] = (m_old * u[g.u(i, j)] - out) / m_new;
            }
        }

        // v control volumes (interior faces j = 1..ny-1, spanning cells j-1 and j).
        for c in 0..ny {
            for i in 0..nx {
                let m = 0.5 * (self.mass_y[g.v(i, c)] + self.mass_y[g.v(i, c + 1)]);
                let vf = |b: isize| v[g.v(i, ci(b, ny))];
                let rf = |b: isize| self.rho_v[g.v(i, ci(b, ny))];
                let (c0, c1) = (c as isize, c as isize + 1);
                let val = if m >= 0.0 {
                    face_value(vf(c0 - 1), vf(c0), vf(c1), rf(c0), rf(c1), pure)
                } else {
                    face_value(vf(c1 + 1), vf(c1), vf(c0), rf(c1), rf(c0), pure)
                };
                self.flux_a[g.c(i, c)] = m * val;
            }
        }
        // x-fluxes at the corners (col, j); zero on the side walls
        for j in 1..ny {
            for col in 1..nx {
                let m = 0.5 * (self.mass_x[g.u(col, j - 1)] + self.mass_x[g.u(col, j)]);
                let vc = |a: isize| v[g.v(ci(a, nx - 1), j)];
                let rc = |a: isize| self.rho_v[g.v(ci(a, nx - 1), j)];
                let (c0, c1) = (col as isize - 1, col as isize);
                let val = if m >= 0.0 {
                    face_value(vc(c0 - 1), vc(c0), vc(c1), rc(c0), rc(c1), pure)
                } else {
                    face_value(vc(c1 + 1), vc(c1), vc(c0), rc(c1), rc(c0), pure)
                };
                self.flux_b[j * stride + col] = m * val;
            }
        }
        self.v_new.copy_from_slice(v);
        for j in 1..ny {
            for i in 0..nx {
                let out = self.flux_a[g.c(i, j)] - self.flux_a[g.c(i, j - 1)]
                    + self.flux_b[j * stride + i + 1]
                    - self.flux_b[j * stride + i];
                let m_old = 0.5 * (rho_old[g.c(i, j - 1)] + rho_old[g.c(i, j)]);
                let m_new = 0.5 * (rho_new[g.c(i, j - 1)] + rho_new[g.c(i, j)]);
                self.v_new[g.v(i, j)] = (m_old * v[g.v(i, j)] - out) / m_new;
            }
        }
        u.copy_from_slice(&self.u_new);
        v.copy_from_slice(&self.v_new);
    }
}
