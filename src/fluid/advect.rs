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

use super::grid::Grid;
use super::vof::Vof;

/// minmod limiter ψ(r) = max(0, min(1, r)), the most dissipative second-order TVD limiter.
/// Chosen over van Leer's (r + |r|)/(1 + |r|) by measurement (docs/performance.md, third
/// session): inside the gas, at the scale of the grid, the shear layers beside fast liquid
/// are unresolved, and the sharper limiter fed them. Dam break 128² to t = 1 s: largest gas
/// speed 19.4 → 11.2 m/s, 2523 → 2198 steps; 256²: 38.0 → 33.7 m/s; front error against
/// Martin & Moyce 0.0283/0.0461 → 0.0268/0.0451 at 64²/128²; the price, 128² against 256²
/// at t = 0.3 s: φ 0.0019 → 0.0024, front 0.0161 → 0.0178 a.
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
/// Measured (second session, van Leer), dam break 128² to t = 1 s: with a density-ratio switch at 1.5 instead (which
/// let CVs with φ up to 5·10⁻⁴ of liquid, or liquid CVs with φ > 0.67, take the second-order
/// value), a sustained gas wall jet at 11–13 m/s ran along the walls ahead of the thin
/// run-up sheet (t = 0.40–0.65 s) and the largest speed reached 25.6 m/s; with this test
/// the gas there moves at the liquid's ≈ 7 m/s.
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

/// Density of the u-control volume of face (i, j): the mean of its two cells (the one
/// inside cell at a wall face), for the single-phase switch.
#[inline(always)]
fn u_cv_density(g: &Grid, rho: &[f64], i: usize, j: usize) -> f64 {
    0.5 * (rho[g.c(i.saturating_sub(1), j)] + rho[g.c(i.min(g.nx - 1), j)])
}

/// Density of the v-control volume of face (i, j), as [`u_cv_density`].
#[inline(always)]
fn v_cv_density(g: &Grid, rho: &[f64], i: usize, j: usize) -> f64 {
    0.5 * (rho[g.c(i, j.saturating_sub(1))] + rho[g.c(i, j.min(g.ny - 1))])
}

#[derive(Clone)]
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
    ) {
        let k = dt / g.h;
        let band = SINGLE_PHASE * (rho_liquid - rho_gas);
        let pure = (rho_gas + band, rho_liquid - band);
        // Cell-face mass fluxes: liquid part from the VOF, gas part the rest of the volume
        // (both from the advecting velocity uⁿ, before either sweep changes u, v).
        for ((m, &vel), &fl) in self.mass_x.iter_mut().zip(u.iter()).zip(&vof.flux_x) {
            *m = rho_liquid * fl + rho_gas * (vel * k - fl);
        }
        for ((m, &vel), &fl) in self.mass_y.iter_mut().zip(v.iter()).zip(&vof.flux_y) {
            *m = rho_liquid * fl + rho_gas * (vel * k - fl);
        }
        for (r, &f) in self.rho_mid.iter_mut().zip(&vof.phi_mid) {
            *r = rho_gas + (rho_liquid - rho_gas) * f;
        }
        let rho_mid = std::mem::take(&mut self.rho_mid);
        if vof.last_x_first {
            self.sweep_x(g, u, v, rho_old, &rho_mid, pure);
            self.sweep_y(g, u, v, &rho_mid, rho_new, pure);
        } else {
            self.sweep_y(g, u, v, rho_old, &rho_mid, pure);
            self.sweep_x(g, u, v, &rho_mid, rho_new, pure);
        }
        self.rho_mid = rho_mid;
    }

    /// The x-sweep: the x-fluxes of the u- and v-control volumes, their masses going from
    /// `rho_b` (cells before the VOF's x-sweep) to `rho_a` (after it).
    fn sweep_x(
        &mut self,
        g: &Grid,
        u: &mut [f64],
        v: &mut [f64],
        rho_b: &[f64],
        rho_a: &[f64],
        pure: (f64, f64),
    ) {
        let (nx, ny) = (g.nx, g.ny);
        let ci = |a: isize, n: usize| a.clamp(0, n as isize) as usize;
        let stride = nx + 1;
        // u control volumes (interior faces i = 1..nx-1, spanning cells i-1 and i):
        // fluxes at cell centres, each computed once and shared by its two neighbours.
        for j in 0..ny {
            for c in 0..nx {
                let m = 0.5 * (self.mass_x[g.u(c, j)] + self.mass_x[g.u(c + 1, j)]);
                let uf = |a: isize| u[g.u(ci(a, nx), j)];
                let rf = |a: isize| u_cv_density(g, rho_b, ci(a, nx), j);
                let (c0, c1) = (c as isize, c as isize + 1);
                let val = upwind_value(
                    m,
                    [uf(c0 - 1), uf(c0), uf(c1), uf(c1 + 1)],
                    [rf(c0), rf(c1)],
                    pure,
                );
                self.flux_a[g.c(c, j)] = m * val;
                self.mass_a[g.c(c, j)] = m;
            }
        }
        for j in 0..ny {
            for i in 1..nx {
                let (w, e) = (g.c(i - 1, j), g.c(i, j));
                let f = g.u(i, j);
                let m_after = 0.5 * (rho_a[w] + rho_a[e]);
                let out =
                    (self.flux_a[e] - self.flux_a[w]) - (self.mass_a[e] - self.mass_a[w]) * u[f];
                u[f] -= out / m_after;
            }
        }
        // v control volumes: fluxes at the corners (col, j); zero on the side walls.
        for j in 1..ny {
            for col in 1..nx {
                let m = 0.5 * (self.mass_x[g.u(col, j - 1)] + self.mass_x[g.u(col, j)]);
                let vc = |a: isize| v[g.v(ci(a, nx - 1), j)];
                let rc = |a: isize| v_cv_density(g, rho_b, ci(a, nx - 1), j);
                let (c0, c1) = (col as isize - 1, col as isize);
                let val = upwind_value(
                    m,
                    [vc(c0 - 1), vc(c0), vc(c1), vc(c1 + 1)],
                    [rc(c0), rc(c1)],
                    pure,
                );
                self.flux_b[j * stride + col] = m * val;
                self.mass_b[j * stride + col] = m;
            }
        }
        for j in 1..ny {
            for i in 0..nx {
                let f = g.v(i, j);
                let m_after = 0.5 * (rho_a[g.c(i, j - 1)] + rho_a[g.c(i, j)]);
                let (w, e) = (j * stride + i, j * stride + i + 1);
                let out =
                    (self.flux_b[e] - self.flux_b[w]) - (self.mass_b[e] - self.mass_b[w]) * v[f];
                v[f] -= out / m_after;
            }
        }
    }

    /// The y-sweep: the y-fluxes of the u- and v-control volumes, their masses going from
    /// `rho_b` (cells before the VOF's y-sweep) to `rho_a` (after it).
    fn sweep_y(
        &mut self,
        g: &Grid,
        u: &mut [f64],
        v: &mut [f64],
        rho_b: &[f64],
        rho_a: &[f64],
        pure: (f64, f64),
    ) {
        let (nx, ny) = (g.nx, g.ny);
        let ci = |a: isize, n: usize| a.clamp(0, n as isize) as usize;
        let stride = nx + 1;
        // u control volumes: fluxes at the corners (i, row); zero on the floor and lid.
        for row in 1..ny {
            for i in 1..nx {
                let m = 0.5 * (self.mass_y[g.v(i - 1, row)] + self.mass_y[g.v(i, row)]);
                let uc = |b: isize| u[g.u(i, ci(b, ny - 1))];
                let rc = |b: isize| u_cv_density(g, rho_b, i, ci(b, ny - 1));
                let (r0, r1) = (row as isize - 1, row as isize);
                let val = upwind_value(
                    m,
                    [uc(r0 - 1), uc(r0), uc(r1), uc(r1 + 1)],
                    [rc(r0), rc(r1)],
                    pure,
                );
                self.flux_b[row * stride + i] = m * val;
                self.mass_b[row * stride + i] = m;
            }
        }
        for j in 0..ny {
            for i in 1..nx {
                let f = g.u(i, j);
                let m_after = 0.5 * (rho_a[g.c(i - 1, j)] + rho_a[g.c(i, j)]);
                let (s, n) = (j * stride + i, (j + 1) * stride + i);
                let out =
                    (self.flux_b[n] - self.flux_b[s]) - (self.mass_b[n] - self.mass_b[s]) * u[f];
                u[f] -= out / m_after;
            }
        }
        // v control volumes (interior faces j = 1..ny-1, spanning cells j-1 and j):
        // fluxes at cell centres.
        for c in 0..ny {
            for i in 0..nx {
                let m = 0.5 * (self.mass_y[g.v(i, c)] + self.mass_y[g.v(i, c + 1)]);
                let vf = |b: isize| v[g.v(i, ci(b, ny))];
                let rf = |b: isize| v_cv_density(g, rho_b, i, ci(b, ny));
                let (c0, c1) = (c as isize, c as isize + 1);
                let val = upwind_value(
                    m,
                    [vf(c0 - 1), vf(c0), vf(c1), vf(c1 + 1)],
                    [rf(c0), rf(c1)],
                    pure,
                );
                self.flux_a[g.c(i, c)] = m * val;
                self.mass_a[g.c(i, c)] = m;
            }
        }
        for j in 1..ny {
            for i in 0..nx {
                let f = g.v(i, j);
                let (s, n) = (g.c(i, j - 1), g.c(i, j));
                let m_after = 0.5 * (rho_a[s] + rho_a[n]);
                let out =
                    (self.flux_a[n] - self.flux_a[s]) - (self.mass_a[n] - self.mass_a[s]) * v[f];
                v[f] -= out / m_after;
            }
        }
    }
}
