//! The grid fluid solver: gas and liquid on one MAC grid (Eqs. 1–3), a one-fluid model
//! with the density ρ = φ ρ_l + (1 − φ) ρ_g of each cell.
//!
//! One fluid step, in order:
//!   1. φⁿ → φⁿ⁺¹ by the conservative PLIC split (vof.rs), Eq. 3
//!   2. momentum carried by the same mass fluxes (advect.rs), ∂(u_i u_j)/∂x_j of Eq. 2
//!   3. gravity (and viscosity, when μ > 0: viscous.rs)            → u*
//!   4. projection ∇·((1/ρ)∇p) = ∇·u*/Δt and u = u* − Δt ∇p/ρ (pressure.rs), Eq. 1

pub mod advect;
pub mod grid;
pub mod pressure;
pub mod viscous;
pub mod vof;

use crate::case::{FluidSpec, Walls};
pub use grid::Grid;

/// Default CFL number (docs/performance.md: the cheapest setting meeting the dam-break
/// accuracy targets).
pub const DEFAULT_CFL: f64 = 0.5;
/// Default relative tolerance of the pressure solve.
pub const DEFAULT_PRESSURE_TOLERANCE: f64 = 3e-8;

#[derive(Clone)]
pub struct Fluid {
    grid: Grid,
    pub rho_liquid: f64,
    pub rho_gas: f64,
    pub mu_liquid: f64,
    pub mu_gas: f64,
    pub walls: Walls,
    pub cfl: f64,
    gravity: [f64; 2],
    phi: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    p: Vec<f64>,
    rho: Vec<f64>,
    rho_old: Vec<f64>,
    /// Mixture density with the solids, ρ = Σ α_k σ_k + (1 − α) ρ_fluid (method.md, step 2).
    rho_mix: Vec<f64>,
    /// Solid fraction α and solid mass density Σ α_k σ_k of every cell (coupling.rs).
    solid: Vec<f64>,
    solid_mass: Vec<f64>,
    has_solids: bool,
    /// Pressure acceleration −(1/ρ_f) ∂p/∂x_i on every face from the last projection (the
    /// operator Eq. 4 integrates).
    pub accel_x: Vec<f64>,
    pub accel_y: Vec<f64>,
    rhs: Vec<f64>,
    vof: vof::Vof,
    momentum: advect::Momentum,
    viscous: Option<viscous::Viscous>,
    pressure: pressure::Pressure,
    initial_volume: f64,
    /// Wall time spent per phase [s]: VOF, momentum advection, gravity + viscosity, pressure.
    pub phase_seconds: [f64; 4],
}

/// Area of the union of `boxes` inside the rectangle [x0, x1] × [y0, y1] (exact:
/// strips between the boxes' x-edges, union of y-intervals in each strip).
fn union_area_in(
    boxes: &[([f64; 2], [f64; 2])],
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    xs: &mut Vec<f64>,
    ys: &mut Vec<(f64, f64)>,
) -> f64 {
    xs.clear();
    xs.push(x0);
    xs.push(x1);
    for (lo, hi) in boxes {
        for x in [lo[0], hi[0]] {
            if x > x0 && x < x1 {
                xs.push(x);
            }
        }
    }
    xs.sort_by(f64::total_cmp);
    let mut area = 0.0;
    for w in xs.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let mid = 0.5 * (a + b);
        ys.clear();
        for (lo, hi) in boxes {
            if lo[0] <= mid && mid <= hi[0] {
                let (c, d) = (lo[1].max(y0), hi[1].min(y1));
                if d > c {
                    ys.push((c, d));
                }
            }
        }
        ys.sort_by(|p, q| p.0.total_cmp(&q.0));
        let (mut len, mut end) = (0.0, f64::NEG_INFINITY);
        for &(c, d) in ys.iter() {
            let c = c.max(end);
            if d > c {
                len += d - c;
                end = d;
            }
        }
        area += (b - a) * len;
    }
    area
}

impl Fluid {
    pub fn new(spec: &FluidSpec, size: [f64; 2], gravity: [f64; 2]) -> Self {
        let [nx, ny] = spec.cells;
        let grid = Grid {
            nx,
            ny,
            h: size[0] / nx as f64,
        };
        let mut phi = vec![0.0; grid.cells()];
        let boxes: Vec<_> = spec.liquid_boxes.iter().map(|b| (b.min, b.max)).collect();
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        let h = grid.h;
        for j in 0..ny {
            for i in 0..nx {
                let (x0, y0) = (i as f64 * h, j as f64 * h);
                let a = union_area_in(&boxes, x0, x0 + h, y0, y0 + h, &mut xs, &mut ys);
                phi[grid.c(i, j)] = (a / (h * h)).clamp(0.0, 1.0);
            }
        }
        let viscous = (spec.liquid.viscosity > 0.0 || spec.gas.viscosity > 0.0)
            .then(|| viscous::Viscous::new(&grid));
        let mut fluid = Fluid {
            grid,
            rho_liquid: spec.liquid.density,
            rho_gas: spec.gas.density,
            mu_liquid: spec.liquid.viscosity,
            mu_gas: spec.gas.viscosity,
            walls: spec.walls,
            cfl: spec.cfl.unwrap_or(DEFAULT_CFL),
            gravity,
            phi,
            u: vec![0.0; grid.u_faces()],
            v: vec![0.0; grid.v_faces()],
            p: vec![0.0; grid.cells()],
            rho: vec![0.0; grid.cells()],
            rho_old: vec![0.0; grid.cells()],
            rho_mix: vec![0.0; grid.cells()],
            solid: vec![0.0; grid.cells()],
            solid_mass: vec![0.0; grid.cells()],
            has_solids: false,
            accel_x: vec![0.0; grid.u_faces()],
            accel_y: vec![0.0; grid.v_faces()],
            rhs: vec![0.0; grid.cells()],
            vof: vof::Vof::new(&grid),
            momentum: advect::Momentum::new(&grid),
            viscous,
            pressure: pressure::Pressure::new(
                nx,
                ny,
                spec.pressure_tolerance
                    .unwrap_or(DEFAULT_PRESSURE_TOLERANCE),
            ),
            initial_volume: 0.0,
            phase_seconds: [0.0; 4],
        };
        fluid.update_density();
        fluid.initial_volume = fluid.liquid_volume();
        fluid
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    pub fn liquid_fraction(&self) -> &[f64] {
        &self.phi
    }
    pub fn pressure(&self) -> &[f64] {
        &self.p
    }
    pub fn solid_fraction(&self) -> &[f64] {
        &self.solid
    }
    pub fn u_faces(&self) -> &[f64] {
        &self.u
    }
    pub fn v_faces(&self) -> &[f64] {
        &self.v
    }
    pub fn pressure_iterations(&self) -> usize {
        self.pressure.last_iterations
    }
    pub fn initial_volume(&self) -> f64 {
        self.initial_volume
    }

    /// Takes the current liquid volume as the reference (after the solids are rasterized).
    pub fn reset_initial_volume(&mut self) {
        self.initial_volume = self.liquid_volume();
    }

    /// Velocity at the centre of cell (i, j): mean of the two faces in each direction.
    pub fn cell_velocity(&self, i: usize, j: usize) -> [f64; 2] {
        let g = &self.grid;
        [
            0.5 * (self.u[g.u(i, j)] + self.u[g.u(i + 1, j)]),
            0.5 * (self.v[g.v(i, j)] + self.v[g.v(i, j + 1)]),
        ]
    }

    fn update_density(&mut self) {
        let (rl, rg) = (self.rho_liquid, self.rho_gas);
        for (r, &f) in self.rho.iter_mut().zip(&self.phi) {
            *r = rg + (rl - rg) * f;
        }
    }

    /// Liquid volume Σ φ (1 − α) h² [m² per unit depth] (the solids displace liquid).
    pub fn liquid_volume(&self) -> f64 {
        let sum: f64 = if self.has_solids {
            self.phi
                .iter()
                .zip(&self.solid)
                .map(|(f, a)| f * (1.0 - a))
                .sum()
        } else {
            self.phi.iter().sum()
        };
        sum * self.grid.cell_area()
    }

    /// Solid fraction and solid mass per cell, to be filled by the coupling.
    pub fn solids_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        self.has_solids = true;
        (&mut self.solid, &mut self.solid_mass)
    }

    /// Cell mixture density used by the projection [kg/m³].
    pub fn mixture_density(&self) -> &[f64] {
        if self.has_solids {
            &self.rho_mix
        } else {
            &self.rho
        }
    }

    pub fn u_faces_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.u, &mut self.v)
    }

    pub fn gravity(&self) -> [f64; 2] {
        self.gravity
    }

    /// Viscous acceleration increments Δt·a of the last step (None when inviscid).
    pub fn viscous_increments(&self) -> Option<(&[f64], &[f64])> {
        self.viscous.as_ref().map(|v| v.increments())
    }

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

    /// The largest stable step: advective CFL combined with gravity (Kang, Fedkiw & Liu
    /// 2000), and the explicit viscous limit when μ > 0.
    pub fn stable_dt(&self) -> f64 {
        let h = self.grid.h;
        let umax = self.u.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        let vmax = self.v.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        let c = umax / h + vmax / h;
        let gmag = (self.gravity[0].powi(2) + self.gravity[1].powi(2)).sqrt();
        let rate = 0.5 * (c + (c * c + 4.0 * gmag / h).sqrt());
        let mut dt = if rate > 0.0 {
            self.cfl / rate
        } else {
            f64::INFINITY
        };
        if let Some(v) = &self.viscous {
            dt = dt.min(v.stable_dt(self));
        }
        dt
    }

    /// One fluid step without solids (see the module comment).
    pub fn step(&mut self, dt: f64) {
        self.predict(dt);
        self.project(dt);
    }

    /// Steps 1–3: φ advected, momentum advected, gravity and viscosity → u*.
    pub fn predict(&mut self, dt: f64) {
        let g = self.grid;
        let t0 = std::time::Instant::now();
        self.rho_old.copy_from_slice(&self.rho);
        self.vof.advect(&g, &mut self.phi, &self.u, &self.v, dt); // 1. Eq. 3
        self.update_density();
        let t1 = std::time::Instant::now();
        self.momentum.advect(
            &g,
            &mut self.u,
            &mut self.v,
            &self.vof,
            &self.rho_old,
            &self.rho,
            self.rho_liquid,
            self.rho_gas,
            dt,
        ); // 2.
        let t2 = std::time::Instant::now();
        self.add_gravity(dt); // 3.
        if let Some(mut visc) = self.viscous.take() {
            visc.apply(self, dt);
            self.viscous = Some(visc);
        }
        let t3 = std::time::Instant::now();
        for (acc, (a, b)) in self
            .phase_seconds
            .iter_mut()
            .zip([(t0, t1), (t1, t2), (t2, t3)])
        {
            *acc += (b - a).as_secs_f64();
        }
    }

    fn add_gravity(&mut self, dt: f64) {
        let g = self.grid;
        for j in 0..g.ny {
            for i in 1..g.nx {
                self.u[g.u(i, j)] += dt * self.gravity[0];
            }
        }
        for j in 1..g.ny {
            for i in 0..g.nx {
                self.v[g.v(i, j)] += dt * self.gravity[1];
            }
        }
    }

    /// Step 4, the projection (Eq. 1) with the mixture density; keeps p, and the face
    /// pressure accelerations for Eq. 4 in `accel_x`, `accel_y`.
    ///
    /// Face density: the mean of the two cells; the solver keeps the coefficients 1/ρ_f it
    /// was given and the correction reads them back (one ρ_f in the Poisson operator and
    /// in the correction, so hydrostatics balance exactly).
    pub fn project(&mut self, dt: f64) {
        let t0 = std::time::Instant::now();
        let g = self.grid;
        if self.has_solids {
            for c in 0..g.cells() {
                self.rho_mix[c] = self.solid_mass[c] + (1.0 - self.solid[c]) * self.rho[c];
            }
        }
        let rho: &[f64] = if self.has_solids {
            &self.rho_mix
        } else {
            &self.rho
        };
        self.pressure.set_coefficients(rho);
        self.pressure.update_hierarchy();
        // h²-scaled: Σ a_f (p_c − p_nb) = −h (net outflow of u*) / Δt
        let (nx, s) = (g.nx, g.h / dt);
        for j in 0..g.ny {
            let u = &self.u[j * (nx + 1)..(j + 1) * (nx + 1)];
            let (vs, vn) = (
                &self.v[j * nx..(j + 1) * nx],
                &self.v[(j + 1) * nx..(j + 2) * nx],
            );
            let rhs = &mut self.rhs[j * nx..(j + 1) * nx];
            for (((r, w), &south), &north) in rhs.iter_mut().zip(u.windows(2)).zip(vs).zip(vn) {
                *r = -s * (w[1] - w[0] + north - south);
            }
        }
        let p = &mut self.p;
        self.pressure.solve(&self.rhs, p);
        // u = u* − Δt a_f ∂p/∂x_i with the solver's own a_f (one ρ_f, exact hydrostatics)
        let inv_h = 1.0 / g.h;
        for j in 0..g.ny {
            let row = &p[j * nx..(j + 1) * nx];
            let faces = j * (nx + 1) + 1..j * (nx + 1) + nx;
            let (u, acc) = (&mut self.u[faces.clone()], &mut self.accel_x[faces]);
            let coef = self.pressure.x_face_row(j);
            for (((u, acc), &a), w) in u.iter_mut().zip(acc).zip(coef).zip(row.windows(2)) {
                let accel = -a * (w[1] - w[0]) * inv_h;
                *u += dt * accel;
                *acc = accel;
            }
        }
        for j in 1..g.ny {
            let (below, above) = (&p[(j - 1) * nx..j * nx], &p[j * nx..(j + 1) * nx]);
            let faces = j * nx..(j + 1) * nx;
            let (v, acc) = (&mut self.v[faces.clone()], &mut self.accel_y[faces]);
            let coef = self.pressure.y_face_row(j);
            for ((((v, acc), &a), &s), &n) in v.iter_mut().zip(acc).zip(coef).zip(below).zip(above)
            {
                let accel = -a * (n - s) * inv_h;
                *v += dt * accel;
                *acc = accel;
            }
        }
        self.phase_seconds[3] += t0.elapsed().as_secs_f64();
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
}

impl Fluid {
    /// A diagnosis when the flow went unstable: the first non-finite value, or a speed
    /// beyond `speed_limit`, naming the quantity and the face or cell.
    pub fn diagnose(&self, speed_limit: f64) -> Option<String> {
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
}
