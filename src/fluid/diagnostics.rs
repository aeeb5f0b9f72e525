//! What the fluid reports and how it is checked: kinetic energy, speeds, the surge
//! front, φ's range, the divergence, and the diagnosis of a run that went unstable.

use super::Fluid;

impl Fluid {
    /// Kinetic energy of the fluid, ½ Σ ρ_f (1 − α_f) u_f² h² over all faces [J per unit depth].
    pub fn kinetic_energy(&self) -> f64 {
        let g = &self.grid;
        // The fluid part of a face's control volume: the solids' share is the bodies' own
        // kinetic energy, counted by them (Frame adds both).
        let fluid_mass = |a: usize, b: usize| {
            let r = 0.5 * (self.rho[a] + self.rho[b]);
            if self.has_solids {
                r * (1.0 - 0.5 * (self.solid[a] + self.solid[b]))
            } else {
                r
            }
        };
        let mut e = 0.0;
        for j in 0..g.ny {
            for i in 1..g.nx {
                e += fluid_mass(g.c(i - 1, j), g.c(i, j)) * self.u[g.u(i, j)].powi(2);
            }
        }
        for j in 1..g.ny {
            for i in 0..g.nx {
                e += fluid_mass(g.c(i, j - 1), g.c(i, j)) * self.v[g.v(i, j)].powi(2);
            }
        }
        0.5 * e * g.cell_area()
    }

    /// Largest speed at a cell centre, gas included [m/s].
    pub fn max_speed(&self) -> f64 {
        self.max_cell_speed(|_| true)
    }

    /// Largest speed at the centre of a liquid cell (φ > ½) [m/s]: the liquid's own motion,
    /// without the gas beside it (docs/validation.md, stress: why the two differ).
    pub fn max_liquid_speed(&self) -> f64 {
        self.max_cell_speed(|phi| phi > 0.5)
    }

    /// Largest cell-centre speed over the cells whose liquid fraction passes `counted`.
    fn max_cell_speed(&self, counted: impl Fn(f64) -> bool) -> f64 {
        self.fastest_cell(counted).0
    }

    /// The fastest cell among those whose liquid fraction passes `counted`: its cell-centre
    /// speed [m/s] and (i, j) (the first one found on a tie; (0, 0) with speed 0 if none).
    pub fn fastest_cell(&self, counted: impl Fn(f64) -> bool) -> (f64, [usize; 2]) {
        let g = self.grid;
        let (mut m, mut at) = (0.0f64, [0, 0]);
        for j in 0..g.ny {
            for i in 0..g.nx {
                if counted(self.phi[g.c(i, j)]) {
                    let [a, b] = self.cell_velocity(i, j);
                    let s2 = a * a + b * b;
                    if s2 > m {
                        (m, at) = (s2, [i, j]);
                    }
                }
            }
        }
        (m.sqrt(), at)
    }

    /// Surge front: centre x of the right-most bottom-row cell with φ > ½ [m].
    pub fn front_x(&self) -> f64 {
        let g = &self.grid;
        (0..g.nx)
            .rev()
            .find(|&i| self.phi[g.c(i, 0)] > 0.5)
            .map_or(0.0, |i| (i as f64 + 0.5) * g.h)
    }

    /// Smallest and largest φ (boundedness check).
    pub fn phi_range(&self) -> (f64, f64) {
        self.phi
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &f| {
                (a.min(f), b.max(f))
            })
    }

    /// Largest |∇·u| h (a face-velocity scale) after the projection [m/s].
    pub fn max_divergence(&self) -> f64 {
        let g = &self.grid;
        let mut m: f64 = 0.0;
        for j in 0..g.ny {
            for i in 0..g.nx {
                let div = self.u[g.u(i + 1, j)] - self.u[g.u(i, j)] + self.v[g.v(i, j + 1)]
                    - self.v[g.v(i, j)];
                m = m.max(div.abs());
            }
        }
        m
    }

    /// A diagnosis when the flow went unstable: the first non-finite value, a speed beyond
    /// `speed_limit`, or a pressure solve that broke down, naming the quantity and the face
    /// or cell.
    pub fn diagnose(&self, speed_limit: f64) -> Option<String> {
        if self.pressure.last_shortfall > PRESSURE_BREAKDOWN {
            return Some(self.pressure_breakdown());
        }
        // Fast path, every step: one branch-free pass (a NaN fails `<=`, and a non-finite
        // φ or p makes its sum non-finite); the scan that names the place runs only when
        // something is wrong.
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a <= b)` is true for NaN, `a > b` is not
        let too_fast = |w: &[f64]| {
            w.iter()
                .fold(false, |bad, x| bad | !(x.abs() <= speed_limit))
        };
        let sum: f64 = self.phi.iter().zip(&self.p).map(|(f, p)| f + p).sum();
        if !too_fast(&self.u) && !too_fast(&self.v) && sum.is_finite() {
            return None;
        }
        let g = &self.grid;
        for j in 0..g.ny {
            for i in 0..=g.nx {
                let u = self.u[g.u(i, j)];
                if !u.is_finite() || u.abs() > speed_limit {
                    return Some(format!("fluid velocity u = {u:e} m/s on the x-face ({i}, {j}) at x = {:.4} m, y = {:.4} m", i as f64 * g.h, (j as f64 + 0.5) * g.h));
                }
            }
        }
        for j in 0..=g.ny {
            for i in 0..g.nx {
                let v = self.v[g.v(i, j)];
                if !v.is_finite() || v.abs() > speed_limit {
                    return Some(format!("fluid velocity v = {v:e} m/s on the y-face ({i}, {j}) at x = {:.4} m, y = {:.4} m", (i as f64 + 0.5) * g.h, j as f64 * g.h));
                }
            }
        }
        for j in 0..g.ny {
            for i in 0..g.nx {
                let (f, p) = (self.phi[g.c(i, j)], self.p[g.c(i, j)]);
                if !f.is_finite() || !p.is_finite() {
                    return Some(format!(
                        "non-finite liquid fraction {f} or pressure {p} in cell ({i}, {j})"
                    ));
                }
            }
        }
        None
    }

    /// What a broken-down pressure solve found: its residual, and the least mixture density
    /// (the projection's operator is positive only while every density is).
    fn pressure_breakdown(&self) -> String {
        let rho = self.mixture_density();
        let (c, least) =
            rho.iter().enumerate().fold(
                (0, f64::INFINITY),
                |m, (c, &r)| if r < m.1 { (c, r) } else { m },
            );
        let g = &self.grid;
        format!(
            "the pressure solve broke down: residual {:e} of its right-hand side after {} iterations (tolerance {:e}); least mixture density {least:e} kg/m³ in cell ({}, {})",
            self.pressure.last_residual,
            self.pressure.last_iterations,
            self.pressure.tolerance,
            c % g.nx,
            c / g.nx
        )
    }
}

/// A solve that ends this many times above its residual target broke down (a converging
/// one ends at or below it, or a few times above after the most iterations).
const PRESSURE_BREAKDOWN: f64 = 1e3;
