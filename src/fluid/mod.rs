//! The grid fluid solver: gas and liquid on one MAC grid (Eqs. 1–3), a one-fluid model
//! with the density ρ = φ ρ_l + (1 − φ) ρ_g of each cell.
//!
//! One fluid step, in order:
//!   1. φⁿ → φⁿ⁺¹ by the conservative PLIC split (vof.rs), Eq. 3
//!   2. momentum carried by the same mass fluxes (advect.rs), ∂(u_i u_j)/∂x_j of Eq. 2
//!   3. gravity (and viscosity, when μ > 0: viscous.rs)            → u*
//!   4. projection ∇·((1/ρ)∇p) = ∇·u*/Δt and u = u* − Δt ∇p/ρ (pressure.rs), Eq. 1

pub mod advect;
pub mod boundary;
mod diagnostics;
mod displace;
pub mod grid;
mod init;
pub mod laminate;
pub mod pressure;
pub mod viscous;
pub mod vof;

use crate::par::{self, Band};
use crate::scene::{FluidParams, Side, Walls};
pub use grid::Grid;
use laminate::{cut_face, fluid_mobility};
use serde::{Deserialize, Serialize};

/// The coupling's view of the solids in the grid (`Fluid::solids_mut`).
pub struct SolidsMut<'a> {
    pub cell: &'a mut [f64],
    pub mass: &'a mut [f64],
    pub u_face: &'a mut [f64],
    pub v_face: &'a mut [f64],
    /// Solid mass per unit volume of every u- and v-face control volume, Σ α_f,k σ_k.
    pub u_mass: &'a mut [f64],
    pub v_mass: &'a mut [f64],
    /// The share n² of each face's direction along the boundary's normal there.
    pub u_normal: &'a mut [f64],
    pub v_normal: &'a mut [f64],
    /// The solids' own volume flux per unit face area, Σ α_f,k u_k [m/s] (u_k the rigid
    /// velocity of disk k at the face).
    pub u_flux: &'a mut [f64],
    pub v_flux: &'a mut [f64],
    /// The cells covered now and before (`Fluid::covered`, `Fluid::vacated`).
    pub covered: &'a mut Vec<usize>,
    pub vacated: &'a mut Vec<usize>,
}

/// The faces the blend of the solids' velocity writes (`Fluid::blend_faces`), and the
/// cells' fluid density ρ and solid fraction α it reads.
pub struct BlendFaces<'a> {
    pub u: &'a mut [f64],
    pub v: &'a mut [f64],
    /// Where the solids slip (`Fluid::slips`): the fluid's own u and v, kept through the blend.
    pub fluid_parts: Option<(&'a mut [f64], &'a mut [f64])>,
    pub rho: &'a [f64],
    pub solid: &'a [f64],
}

#[derive(Clone, Serialize, Deserialize)]
pub struct Fluid {
    grid: Grid,
    pub rho_liquid: f64,
    pub rho_gas: f64,
    pub cfl: f64,
    gravity: [f64; 2],
    phi: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    p: Vec<f64>,
    rho: Vec<f64>,
    rho_old: Vec<f64>,
    /// Mixture density with the solids, ρ = Σ α_k σ_k + (1 − α) ρ_fluid (docs/method.md, step 2).
    rho_mix: Vec<f64>,
    /// Solid fraction α and solid mass density Σ α_k σ_k of every cell (coupling.rs).
    solid: Vec<f64>,
    solid_mass: Vec<f64>,
    /// Solid fraction of every u- and v-face control volume (coupling.rs).
    solid_u: Vec<f64>,
    solid_v: Vec<f64>,
    /// Solid mass per unit volume of every u- and v-face control volume (coupling.rs).
    solid_u_mass: Vec<f64>,
    solid_v_mass: Vec<f64>,
    /// The share n² of each face's direction along the solid boundary's normal there.
    solid_u_normal: Vec<f64>,
    solid_v_normal: Vec<f64>,
    /// The solids' own volume flux through every u- and v-face per unit area, Σ α_f u_rigid
    /// [m/s]: the face's fluid part carries the rest of its flux (vof.rs).
    solid_u_flux: Vec<f64>,
    solid_v_flux: Vec<f64>,
    /// Free-slip solids: the fluid's own velocity on every face, u where no solid
    /// cuts the face's control volume and its fluid layer's where one does (laminate.rs).
    /// The momentum advection carries it and the blend keeps it (docs/method.md,
    /// "Free-slip particles").
    fluid_u: Vec<f64>,
    fluid_v: Vec<f64>,
    free_slip_particles: bool,
    /// Liquid volume fraction of each whole cell, ψ = φ (1 − α): what the VOF conserves
    /// where solids cut the grid (displace.rs).
    liquid: Vec<f64>,
    /// Each cell's fluid part 1 − α as the last VOF step carried it (displace.rs), and
    /// whether a VOF step ran since the solids last moved.
    carried_open: Vec<f64>,
    transported: bool,
    /// The cells a solid covers now (with repeats where disks share a cell), and those
    /// it covered before the last rasterization.
    covered: Vec<usize>,
    vacated: Vec<usize>,
    displacement: displace::Displacement,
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
    /// The sides that are not walls; `None` in a closed box.
    boundary: Option<boundary::Boundary>,
    /// The pressure each boundary face had in the last projection (open faces), side by side.
    open_pressure: Vec<f64>,
    /// Liquid volume that entered and left through the sides since t = 0 [m² per unit depth].
    pub liquid_in: f64,
    pub liquid_out: f64,
    initial_volume: f64,
    /// Wall time spent per phase [s]: VOF, momentum advection, gravity + viscosity, pressure.
    pub phase_seconds: [f64; 4],
}

impl Fluid {
    pub fn new(spec: &FluidParams, size: [f64; 2], gravity: [f64; 2]) -> Self {
        let [nx, ny] = spec.cells;
        let grid = Grid {
            nx,
            ny,
            h: size[0] / nx as f64,
        };
        let phi = init::liquid_fraction(&grid, &spec.liquid_boxes);
        let sides = boundary::Boundary::new(
            &grid,
            &spec.boundaries,
            [spec.liquid.density, spec.gas.density],
            gravity,
        );
        let kinds = crate::scene::Side::ALL.map(|s| sides.kind(s));
        let boundary = (!sides.is_closed()).then_some(sides);
        let viscous = (spec.liquid.viscosity > 0.0 || spec.gas.viscosity > 0.0)
            .then(|| viscous::Viscous::new(&grid, spec.walls, kinds, spec.liquid, spec.gas));
        let mut fluid = Fluid {
            grid,
            rho_liquid: spec.liquid.density,
            rho_gas: spec.gas.density,
            cfl: spec.cfl,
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
            solid_u: Vec::new(),
            solid_v: Vec::new(),
            solid_u_mass: Vec::new(),
            solid_v_mass: Vec::new(),
            solid_u_normal: Vec::new(),
            solid_v_normal: Vec::new(),
            solid_u_flux: Vec::new(),
            solid_v_flux: Vec::new(),
            fluid_u: Vec::new(),
            fluid_v: Vec::new(),
            free_slip_particles: spec.particle_surfaces == Walls::FreeSlip,
            liquid: Vec::new(),
            carried_open: Vec::new(),
            transported: false,
            covered: Vec::new(),
            vacated: Vec::new(),
            displacement: displace::Displacement::default(),
            has_solids: false,
            accel_x: vec![0.0; grid.u_faces()],
            accel_y: vec![0.0; grid.v_faces()],
            rhs: vec![0.0; grid.cells()],
            vof: vof::Vof::new(&grid),
            momentum: advect::Momentum::new(&grid),
            viscous,
            pressure: pressure::Pressure::new(nx, ny, spec.pressure_tolerance),
            boundary,
            open_pressure: vec![0.0; 2 * (nx + ny)],
            liquid_in: 0.0,
            liquid_out: 0.0,
            initial_volume: 0.0,
            phase_seconds: [0.0; 4],
        };
        fluid.update_density();
        fluid.initial_volume = fluid.liquid_volume();
        if let Some(b) = &fluid.boundary {
            // The inflow starts at t = 0: the initial field is its divergence-free
            // extension, the projection of the inflow alone (open faces at p = 0; the
            // potential it leaves is not a pressure).
            b.set_normal_velocities(&grid, &mut fluid.u, &mut fluid.v);
            fluid.project_velocity(1.0, false);
            fluid.p.fill(0.0);
            fluid.accel_x.fill(0.0);
            fluid.accel_y.fill(0.0);
            fluid.phase_seconds = [0.0; 4];
        }
        fluid
    }

    /// The sides' conditions (`None`: a closed box).
    pub fn boundary(&self) -> Option<&boundary::Boundary> {
        self.boundary.as_ref()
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
        let (nx, phi) = (self.grid.nx, &self.phi);
        par::for_rows(
            0..self.grid.ny,
            nx,
            Band::new(&mut self.rho, 0, nx),
            move |rows, mut rho| {
                let cells = rows.start * nx..rows.end * nx;
                for (r, &f) in rho.slice_mut(cells.clone()).iter_mut().zip(&phi[cells]) {
                    *r = rg + (rl - rg) * f;
                }
            },
        );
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

    /// The solid fraction and solid mass of every cell and the solid fraction of every
    /// face control volume, to be filled by the coupling; `solids_placed` or
    /// `solids_moved` must follow.
    pub fn solids_mut(&mut self) -> SolidsMut<'_> {
        if !self.has_solids {
            self.has_solids = true;
            // the arrays only solids need, allocated when the first one appears
            let g = self.grid;
            self.solid_u = vec![0.0; g.u_faces()];
            self.solid_v = vec![0.0; g.v_faces()];
            self.solid_u_mass = vec![0.0; g.u_faces()];
            self.solid_v_mass = vec![0.0; g.v_faces()];
            self.solid_u_normal = vec![0.0; g.u_faces()];
            self.solid_v_normal = vec![0.0; g.v_faces()];
            self.solid_u_flux = vec![0.0; g.u_faces()];
            self.solid_v_flux = vec![0.0; g.v_faces()];
            if self.slips() {
                self.fluid_u = self.u.clone();
                self.fluid_v = self.v.clone();
            }
            self.liquid = self.phi.clone(); // no solid yet: ψ = φ
            self.carried_open = vec![1.0; g.cells()];
            self.displacement = displace::Displacement::new(&g);
        }
        SolidsMut {
            cell: &mut self.solid,
            mass: &mut self.solid_mass,
            u_face: &mut self.solid_u,
            v_face: &mut self.solid_v,
            u_mass: &mut self.solid_u_mass,
            v_mass: &mut self.solid_v_mass,
            u_normal: &mut self.solid_u_normal,
            v_normal: &mut self.solid_v_normal,
            u_flux: &mut self.solid_u_flux,
            v_flux: &mut self.solid_v_flux,
            covered: &mut self.covered,
            vacated: &mut self.vacated,
        }
    }

    /// The solids are in the grid for the first time: they hold no liquid, ψ = φ (1 − α)
    /// (the liquid boxes say where liquid is, the disks cut it out).
    pub fn solids_placed(&mut self) {
        // the work lists near the solids: their cells and a ring around them, with margin
        let near = 4 * self.covered.len();
        self.displacement.reserve(near);
        self.vacated.reserve(near);
        self.covered.reserve(near);
        for ((l, &f), &a) in self.liquid.iter_mut().zip(&self.phi).zip(&self.solid) {
            *l = f * (1.0 - a);
        }
        for (o, &a) in self.carried_open.iter_mut().zip(&self.solid) {
            *o = 1.0 - a;
        }
    }

    /// The solids moved, or one was added or removed: after a VOF step each cell near them
    /// keeps its composition in its new fluid part; a disk added or removed between steps
    /// displaces the liquid where it appears (or leaves the fluid that took its place);
    /// then any overfill moves to the nearest room and φ = ψ / (1 − α) (displace.rs).
    pub fn solids_moved(&mut self) {
        let g = self.grid;
        if self.transported {
            self.displacement
                .follow(&g, &mut self.liquid, &self.solid, &mut self.carried_open);
            self.transported = false;
        } else {
            self.displacement.forget_region();
            for (o, &a) in self.carried_open.iter_mut().zip(&self.solid) {
                *o = 1.0 - a;
            }
        }
        self.displacement.settle(
            &g,
            &mut self.liquid,
            &self.solid,
            &mut self.phi,
            [&self.covered, &self.vacated],
        );
        self.vacated.clear();
        self.update_density();
    }

    /// A solid leaves the fraction `share` of cell `c`: the fluid there, as the cell's φ
    /// says, takes its place (the caller then re-rasterizes and calls `solids_moved`).
    pub fn vacate(&mut self, c: usize, share: f64) {
        self.liquid[c] += share * self.phi[c];
    }

    /// Cell mixture density Σ α_k σ_k + (1 − α) ρ [kg/m³]: what an open side's face and the
    /// diagnosis of a failed solve read (the interior faces have their own, laminate.rs).
    pub fn mixture_density(&self) -> &[f64] {
        if self.has_solids {
            &self.rho_mix
        } else {
            &self.rho
        }
    }

    /// The fluid's x-momentum per unit depth, Σ ρ̄ (1 − α_f) w h² over the interior u-faces
    /// (ρ̄ the mean of the two cells' fluid density), with w the fluid's own velocity where
    /// the solids' surfaces slip and the face's where they do not [kg m/s per unit depth].
    pub fn fluid_momentum_x(&self) -> f64 {
        let g = self.grid;
        let w = if self.has_solids && self.slips() {
            &self.fluid_u
        } else {
            &self.u
        };
        let mut p = 0.0;
        for j in 0..g.ny {
            for i in 1..g.nx {
                let f = g.u(i, j);
                let open = 1.0 - self.solid_u.get(f).copied().unwrap_or(0.0);
                p += 0.5 * (self.rho[g.c(i - 1, j)] + self.rho[g.c(i, j)]) * open * w[f];
            }
        }
        p * g.cell_area()
    }

    pub fn u_faces_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.u, &mut self.v)
    }

    /// What the blend of the solids' velocity (coupling.rs) reads and writes.
    pub fn blend_faces(&mut self) -> BlendFaces<'_> {
        let slips = self.slips();
        BlendFaces {
            u: &mut self.u,
            v: &mut self.v,
            fluid_parts: slips.then_some((&mut self.fluid_u[..], &mut self.fluid_v[..])),
            rho: &self.rho,
            solid: &self.solid,
        }
    }

    /// Whether the solids' surfaces are free-slip (`FluidParams::particle_surfaces`, an
    /// inviscid fluid only): only their normal velocity binds the fluid, Euler's condition.
    pub fn slips(&self) -> bool {
        self.free_slip_particles
    }

    /// The cells' fluid density ρ = φ ρ_l + (1 − φ) ρ_g, without the solids [kg/m³].
    pub fn fluid_density(&self) -> &[f64] {
        &self.rho
    }

    pub fn gravity(&self) -> [f64; 2] {
        self.gravity
    }

    /// Viscous acceleration increments Δt·a of the last step (None when inviscid).
    pub fn viscous_increments(&self) -> Option<(&[f64], &[f64])> {
        self.viscous.as_ref().map(|v| v.increments())
    }

    /// The largest stable step: advective CFL combined with gravity (Kang, Fedkiw & Liu
    /// 2000), and the explicit viscous limit when μ > 0.
    pub fn stable_dt(&self) -> f64 {
        let h = self.grid.h;
        let max_abs = |w: &[f64]| {
            par::max_chunks(par::chunks(w.len()), par::CHUNK, |k| {
                w[par::chunk(w.len(), k)]
                    .iter()
                    .fold(0.0f64, |a, &x| a.max(x.abs()))
            })
        };
        let (umax, vmax) = (max_abs(&self.u), max_abs(&self.v));
        let c = umax / h + vmax / h;
        let gmag = (self.gravity[0].powi(2) + self.gravity[1].powi(2)).sqrt();
        let rate = 0.5 * (c + (c * c + 4.0 * gmag / h).sqrt());
        let mut dt = if rate > 0.0 {
            self.cfl / rate
        } else {
            f64::INFINITY
        };
        if let Some(v) = &self.viscous {
            dt = dt.min(v.stable_dt(h));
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
        let boundary = self.boundary.as_ref();
        let solids = self.has_solids.then(|| vof::Solids {
            cell: &self.solid,
            u_face: &self.solid_u,
            v_face: &self.solid_v,
            u_flux: &self.solid_u_flux,
            v_flux: &self.solid_v_flux,
            liquid: &mut self.liquid,
            open: &mut self.carried_open,
            fluid_masses: self.free_slip_particles,
        });
        self.transported = self.has_solids;
        let phi = &mut self.phi;
        self.vof
            .advect(&g, phi, &self.u, &self.v, dt, boundary, solids); // 1. Eq. 3
        self.liquid_in += self.vof.entered * g.cell_area();
        self.liquid_out += self.vof.left * g.cell_area();
        self.update_density();
        let t1 = std::time::Instant::now();
        if self.has_solids && self.slips() {
            // the VOF moved φ with the mixture's flux; the momentum is the fluid's own
            self.u.copy_from_slice(&self.fluid_u);
            self.v.copy_from_slice(&self.fluid_v);
        }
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
            self.boundary.as_ref(),
            (self.has_solids && self.free_slip_particles).then_some(advect::FluidParts {
                liquid: &self.liquid,
                open: &self.carried_open,
            }),
        ); // 2.
        let t2 = std::time::Instant::now();
        self.add_gravity(dt); // 3.
        if let Some(visc) = &mut self.viscous {
            visc.apply(&g, &mut self.u, &mut self.v, &self.phi, &self.rho, dt);
        }
        if let Some(b) = &self.boundary {
            b.set_normal_velocities(&g, &mut self.u, &mut self.v); // inflow; open: ∂u_n/∂n = 0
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
        let (g, gravity) = (self.grid, self.gravity);
        let out = (
            Band::new(&mut self.u, 0, g.nx + 1),
            Band::new(&mut self.v, 0, g.nx),
        );
        par::for_rows(0..g.ny, 2 * g.nx, out, move |rows, (mut u, mut v)| {
            for j in rows {
                for i in 1..g.nx {
                    u[g.u(i, j)] += dt * gravity[0];
                }
                if j > 0 {
                    for i in 0..g.nx {
                        v[g.v(i, j)] += dt * gravity[1];
                    }
                }
            }
        });
    }

    /// Step 4, the projection (Eq. 1) with the mixture density; keeps p, and the face
    /// pressure accelerations for Eq. 4 in `accel_x`, `accel_y`.
    ///
    /// Face density: the mean of the two cells, or with solids that of the face's own
    /// control volume (laminate.rs); the solver keeps the coefficients 1/ρ_f it was given
    /// and the correction reads them back (one ρ_f in the Poisson operator and in the
    /// correction, so hydrostatics balance exactly).
    pub fn project(&mut self, dt: f64) {
        self.project_velocity(dt, true);
    }

    /// The projection; `open_pressures`: the open faces at their pressures (else at 0).
    fn project_velocity(&mut self, dt: f64, open_pressures: bool) {
        let t0 = std::time::Instant::now();
        let g = self.grid;
        if self.has_solids {
            let (solid_mass, solid, rho) = (&self.solid_mass, &self.solid, &self.rho);
            let mix = Band::new(&mut self.rho_mix, 0, g.nx);
            par::for_rows(0..g.ny, g.nx, mix, move |rows, mut mix| {
                for c in rows.start * g.nx..rows.end * g.nx {
                    mix[c] = solid_mass[c] + (1.0 - solid[c]) * rho[c];
                }
            });
        }
        let rho: &[f64] = if self.has_solids {
            self.pressure.set_coefficients_with_solids(
                &self.rho,
                pressure::FaceSolids {
                    phases: [self.rho_liquid, self.rho_gas],
                    cell_fraction: &self.solid,
                    u_fraction: &self.solid_u,
                    u_mass: &self.solid_u_mass,
                    v_fraction: &self.solid_v,
                    v_mass: &self.solid_v_mass,
                    u_normal: &self.solid_u_normal,
                    v_normal: &self.solid_v_normal,
                },
            );
            &self.rho_mix
        } else {
            self.pressure.set_coefficients(&self.rho);
            &self.rho
        };
        if let Some(b) = &self.boundary {
            for side in Side::ALL {
                for (k, face) in b.faces(side).iter().enumerate() {
                    if let boundary::Face::Open { phi_in, .. } = *face {
                        // below a reservoir's level what crosses the face is its liquid
                        // (boundary.rs): gas inside must not take the head difference at
                        // its own density, a jet √(ρ_l/ρ_g) times the liquid's speed
                        let outside = if phi_in > 0.0 { self.rho_liquid } else { 0.0 };
                        let c = boundary::Boundary::cell(&g, side, k);
                        self.pressure.set_boundary_face(
                            side as usize,
                            k,
                            2.0 / rho[c].max(outside),
                        );
                    }
                }
            }
        }
        self.pressure.update_hierarchy();
        // h²-scaled: Σ a_f (p_c − p_nb) = −h (net outflow of u*) / Δt
        let (nx, s) = (g.nx, g.h / dt);
        let (uu, vv) = (&self.u, &self.v);
        par::for_rows(
            0..g.ny,
            nx,
            Band::new(&mut self.rhs, 0, nx),
            move |rows, mut rhs| {
                for j in rows {
                    let u = &uu[j * (nx + 1)..(j + 1) * (nx + 1)];
                    let (vs, vn) = (&vv[j * nx..(j + 1) * nx], &vv[(j + 1) * nx..(j + 2) * nx]);
                    let rhs = rhs.slice_mut(j * nx..(j + 1) * nx);
                    for (((r, w), &south), &north) in
                        rhs.iter_mut().zip(u.windows(2)).zip(vs).zip(vn)
                    {
                        *r = -s * (w[1] - w[0] + north - south);
                    }
                }
            },
        );
        // an open face: the known p_b of the neighbour h/2 away, a_b (p_c − p_b)
        if let Some(b) = &self.boundary {
            let mut n = 0;
            for side in Side::ALL {
                for k in 0..b.faces(side).len() {
                    if let Some(p_b) = self.open_face_pressure(b, side, k) {
                        let p_b = if open_pressures { p_b } else { 0.0 };
                        let c = boundary::Boundary::cell(&g, side, k);
                        self.rhs[c] += self.pressure.boundary_face(side as usize, k) * p_b;
                        self.open_pressure[n] = p_b;
                    }
                    n += 1;
                }
            }
        }
        let p = &mut self.p;
        self.pressure.solve(&self.rhs, p);
        // u = u* − Δt a_f ∂p/∂x_i with the solver's own a_f (one ρ_f, exact hydrostatics)
        let inv_h = 1.0 / g.h;
        let out = (
            Band::new(&mut self.u, 0, nx + 1),
            Band::new(&mut self.accel_x, 0, nx + 1),
            Band::new(&mut self.v, 0, nx),
            Band::new(&mut self.accel_y, 0, nx),
        );
        let (pressure, p) = (&self.pressure, &p[..]);
        par::for_rows(
            0..g.ny,
            2 * nx,
            out,
            move |rows, (mut uu, mut ax, mut vv, mut ay)| {
                for j in rows {
                    let row = &p[j * nx..(j + 1) * nx];
                    let faces = j * (nx + 1) + 1..j * (nx + 1) + nx;
                    let (u, acc) = (uu.slice_mut(faces.clone()), ax.slice_mut(faces));
                    let coef = pressure.x_face_row(j);
                    for (((u, acc), &a), w) in u.iter_mut().zip(acc).zip(coef).zip(row.windows(2)) {
                        let accel = -a * (w[1] - w[0]) * inv_h;
                        *u += dt * accel;
                        *acc = accel;
                    }
                    if j == 0 {
                        continue;
                    }
                    let (below, above) = (&p[(j - 1) * nx..j * nx], row);
                    let faces = j * nx..(j + 1) * nx;
                    let (v, acc) = (vv.slice_mut(faces.clone()), ay.slice_mut(faces));
                    let coef = pressure.y_face_row(j);
                    for ((((v, acc), &a), &s), &n) in
                        v.iter_mut().zip(acc).zip(coef).zip(below).zip(above)
                    {
                        let accel = -a * (n - s) * inv_h;
                        *v += dt * accel;
                        *acc = accel;
                    }
                }
            },
        );
        // open faces: u_b = u*_b − Δt a_b (∂p/∂n) with the one-sided (p_b − p_c)/(h/2)
        if let Some(b) = &self.boundary {
            let mut n = 0;
            for side in Side::ALL {
                for (k, face) in b.faces(side).iter().enumerate() {
                    n += 1;
                    if !matches!(face, boundary::Face::Open { .. }) {
                        continue;
                    }
                    let pressure = self.open_pressure[n - 1];
                    let c = boundary::Boundary::cell(&g, side, k);
                    let (f, _) = boundary::Boundary::face_index(&g, side, k);
                    let a = self.pressure.boundary_face(side as usize, k);
                    // along +x (+y): (p_east − p_west)/h with the face's p_b on its side
                    let dp = boundary::Boundary::outward(side) * (pressure - p[c]);
                    let accel = -a * dp * inv_h;
                    let (vel, acc) = match side {
                        Side::Left | Side::Right => (&mut self.u, &mut self.accel_x),
                        Side::Bottom | Side::Top => (&mut self.v, &mut self.accel_y),
                    };
                    vel[f] += dt * accel;
                    acc[f] = accel;
                }
            }
        }
        if self.has_solids && self.slips() {
            self.accelerate_fluid_parts(dt);
            self.extend_fluid_into_covered_faces();
        }
        self.phase_seconds[3] += t0.elapsed().as_secs_f64();
    }

    /// After the projection: the fluid layer of each cut face takes its own share of the
    /// pressure gradient, −Δt ∂p/∂x_i times `fluid_mobility` (laminate.rs; the face's
    /// mobility is α_f times the solid's plus 1 − α_f times this); every other face's
    /// fluid velocity is the face's.
    fn accelerate_fluid_parts(&mut self, dt: f64) {
        let g = self.grid;
        let (nx, inv_h) = (g.nx, 1.0 / g.h);
        let phases = [self.rho_liquid, self.rho_gas];
        let (p, rho, alpha) = (&self.p[..], &self.rho[..], &self.solid[..]);
        let (u, v) = (&self.u[..], &self.v[..]);
        let (solid_u, solid_v) = (&self.solid_u[..], &self.solid_v[..]);
        let (mass_u, mass_v) = (&self.solid_u_mass[..], &self.solid_v_mass[..]);
        let (normal_u, normal_v) = (&self.solid_u_normal[..], &self.solid_v_normal[..]);
        // the fluid layer's acceleration on a face between cells `lo` and `hi`
        let layer = move |a: f64, mass: f64, normal: f64, lo: usize, hi: usize| {
            let (fluid, along) = cut_face(rho, alpha, lo, hi, normal, phases);
            -fluid_mobility(a, mass, fluid, along) * (p[hi] - p[lo]) * inv_h
        };
        let out = (
            Band::new(&mut self.fluid_u, 0, nx + 1),
            Band::new(&mut self.fluid_v, 0, nx),
        );
        par::for_rows(0..g.ny, 2 * nx, out, move |rows, (mut fu, mut fv)| {
            for j in rows {
                for f in g.u(0, j)..=g.u(nx, j) {
                    let (i, a) = (f - g.u(0, j), solid_u[f]);
                    fu[f] = if a > 0.0 && a < 1.0 {
                        fu[f] + dt * layer(a, mass_u[f], normal_u[f], g.c(i - 1, j), g.c(i, j))
                    } else {
                        u[f]
                    };
                }
                for f in g.v(0, j)..g.v(0, j) + nx {
                    let (i, a) = (f - g.v(0, j), solid_v[f]);
                    fv[f] = if a > 0.0 && a < 1.0 {
                        fv[f] + dt * layer(a, mass_v[f], normal_v[f], g.c(i, j - 1), g.c(i, j))
                    } else {
                        v[f]
                    };
                }
            }
        });
        // the top row of v-faces (a wall or a side: no solid in its control volume)
        let top = g.v(0, g.ny)..g.v(0, g.ny) + nx;
        self.fluid_v[top.clone()].copy_from_slice(&self.v[top]);
    }

    /// A face a solid covers whole holds no fluid, but its fluid velocity is what the fluid
    /// there starts with when the solid uncovers it, and what the momentum advection's
    /// stencils read beside it. The solid's own velocity there made the fluid born behind a
    /// moving disk stick to it: no-slip where none is meant, the "fresh cell" of moving
    /// cut-cell boundaries (docs/method.md, "Free-slip particles"). So it is the mean of its
    /// four neighbours' fluid velocities, each weighted by its fluid part 1 − α_f; covered
    /// neighbours weigh nothing, so the pass reads no value it wrote, and faces deep inside
    /// keep the solid's.
    fn extend_fluid_into_covered_faces(&mut self) {
        let g = self.grid;
        let (nx, ny) = (g.nx, g.ny);
        extend_into_covered(&mut self.fluid_u, &self.solid_u, nx + 1, ny, 1..nx, 0..ny);
        extend_into_covered(&mut self.fluid_v, &self.solid_v, nx, ny + 1, 0..nx, 1..ny);
    }

    /// The pressure of open face `k` of `side` for this projection (`boundary`'s module
    /// comment): at rest its own; below a reservoir's level, plus ρ_l c u_n; elsewhere
    /// where the predictor's flow enters, less ½ ρ u_n². `None` on a wall or an inflow.
    fn open_face_pressure(&self, b: &boundary::Boundary, side: Side, k: usize) -> Option<f64> {
        let boundary::Face::Open {
            pressure,
            impedance,
            ..
        } = b.faces(side)[k]
        else {
            return None;
        };
        let (f, _) = boundary::Boundary::face_index(&self.grid, side, k);
        let u_n = match side {
            Side::Left | Side::Right => self.u[f],
            Side::Bottom | Side::Top => self.v[f],
        } * boundary::Boundary::outward(side);
        let rho = self.mixture_density()[boundary::Boundary::cell(&self.grid, side, k)];
        Some(if impedance > 0.0 {
            pressure + impedance * u_n
        } else if u_n < 0.0 {
            pressure - 0.5 * rho * u_n * u_n
        } else {
            pressure
        })
    }
}

/// One set of faces (`width` × `height`, row-major), its fluid velocities `fluid` and solid
/// fractions `solid`: each face in `columns` × `rows` that the solid covers whole takes the
/// (1 − α)-weighted mean of its in-range neighbours (`Fluid::extend_fluid_into_covered_faces`).
fn extend_into_covered(
    fluid: &mut [f64],
    solid: &[f64],
    width: usize,
    height: usize,
    columns: std::ops::Range<usize>,
    rows: std::ops::Range<usize>,
) {
    debug_assert_eq!(fluid.len(), width * height);
    for j in rows.clone() {
        for i in columns.clone() {
            let f = j * width + i;
            if solid[f] < 1.0 {
                continue;
            }
            let (mut weight, mut sum) = (0.0, 0.0);
            let mut add = |k: usize| {
                let w = 1.0 - solid[k];
                weight += w;
                sum += w * fluid[k];
            };
            if i > columns.start {
                add(f - 1);
            }
            if i + 1 < columns.end {
                add(f + 1);
            }
            if j > rows.start {
                add(f - width);
            }
            if j + 1 < rows.end {
                add(f + width);
            }
            if weight > 0.0 {
                fluid[f] = sum / weight;
            }
        }
    }
}
