//! A small 2D disk DEM after Cundall & Strack (1979): the second contact model
//! (`contact.model = "dem"`), and the reference rapier's contacts are measured against
//! (tests/dem.rs, docs/validation.md "Contact models").
//!
//! Everything is per unit depth: m = σπd²/4 [kg/m], I = m d²/8 [kg m], k [N/m per m].
//!
//! # Contact law (disk i, partner j = another disk or a wall)
//!
//! ```text
//!   δ   = R_i + R_j − |x_j − x_i|  > 0            overlap
//!   n   = (x_j − x_i)/|x_j − x_i|                 normal, from i towards j
//!   t   = (−n_y, n_x)                              tangent (n rotated by +90°)
//!   v_rel = v_j − v_i + ω_j × (−R_j n) − ω_i × (R_i n)
//!   v_n = v_rel·n  (< 0 approaching),   v_t = (v_j − v_i)·t − R_i ω_i − R_j ω_j
//!
//!   normal:      F_n = k_n δ − c_n v_n        (clipped at 0 when `no_tension`)
//!   tangential:  ξ  += v_t h                   (scalar along t: it turns with n)
//!                F_t = k_t ξ + c_t v_t,  |F_t| ≤ μ F_n   (Coulomb slider; when it slips
//!                ξ = F_t/k_t, the spring holds the whole sliding force)
//!   on i:  −F_n n + F_t t,  moment +R_i F_t;     on j: +F_n n − F_t t,  moment +R_j F_t
//! ```
//! A wall is a half-plane with n its outward normal, v = 0, ω = 0, R_j = 0.
//!
//! # Damping from the restitution coefficient
//!
//! For the linear spring–dashpot m* δ̈ + c_n δ̇ + k_n δ = 0 (m* = m_i m_j/(m_i + m_j), a
//! wall: m* = m_i), with ω₀ = √(k_n/m*) and ζ = c_n/(2√(k_n m*)):
//!
//! ```text
//!   e   = exp(−πζ/√(1−ζ²))       ⇔   ζ = −ln e / √(π² + ln² e),   c_n = 2ζ√(k_n m*)
//!   t_c = π / (ω₀ √(1−ζ²))       contact duration (without `no_tension`)
//!   δ_max ≤ v₀/ω₀                (the undamped value; damping lowers it)
//! ```
//! The tangential dashpot uses the same ζ on the tangential effective mass,
//! 1/m_t* = Σ (1/m + R²/I) = 3/m_i + 3/m_j for solid disks: c_t = 2ζ√(k_t m_t*). With
//! k_t/k_n = 1/3 (the default) the tangential and normal periods are equal, c_t/c_n =
//! k_t/k_n, and F_t/F_n stays constant while the contact sticks (tests/dem.rs, oblique).
//!
//! # Time integration
//!
//! Kick–flow–kick (velocity Verlet with the contact forces split from the rest), per
//! sub-step h:
//!
//! ```text
//!   v += ½h F_c/m,  ω += ½h M_c/I
//!   free flow over h: gravity + fluid force (held over the caller's step) + Eq. 7 spring
//!                     (trapping particles: `bodies::spring::advance_trapping`, RK4, the
//!                     same code as the rapier path), fluid torque
//!   F_c, M_c ← contacts at the new positions (ξ += v_t h)
//!   v += ½h F_c/m,  ω += ½h M_c/I
//! ```
//! Without contacts this is exactly the rapier path's free motion (the Section 3
//! oscillator comes out the same); with contacts it is second order. h = t_c/N with
//! t_c for the lightest pair (m* = m_min/2) and N = `contact.steps_per_contact` (50): far
//! inside the undamped stability limit h < 2/ω₀ = (2/π) t_c.
//!
//! # Default stiffness
//!
//! k_n is chosen so that a disk hitting a wall at the reference speed V overlaps it by at
//! most ε = `contact.max_overlap` (1 %) of its diameter: δ_max = V√(m/k_n) ≤ ε d, so
//! k_n = max_i m_i (V/(ε d_i))². V = `contact.impact_speed`, or else the largest of
//! √(2|g|L) (free fall across the box along g), the initial speeds, and the release speed
//! √(k/m)|r(0) − r_0| of each trapping spring (at least 0.1 m/s). Two equal disks
//! meeting head-on, each at V, overlap by at most √2 ε d.

use crate::bodies::{spring, BodyState};
use crate::case::{Scene, Spring};

/// Parameters of the contact law, resolved for one scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemParams {
    /// Normal stiffness k_n [N/m per unit depth].
    pub kn: f64,
    /// Tangential stiffness k_t [N/m per unit depth].
    pub kt: f64,
    /// Normal restitution e (sets ζ).
    pub restitution: f64,
    /// Damping ratio ζ = −ln e/√(π² + ln² e) of both dashpots.
    pub zeta: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Clip F_n at 0 (no attraction).
    pub no_tension: bool,
    /// Largest sub-step [s].
    pub h_max: f64,
}

/// ζ of the linear spring–dashpot that gives restitution `e` (e = 0 → ζ = 1, critical).
pub fn zeta_from_restitution(e: f64) -> f64 {
    if e <= 0.0 {
        return 1.0;
    }
    let l = e.ln();
    -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}

/// Restitution of a linear spring–dashpot with damping ratio ζ < 1 (with tension).
pub fn restitution_from_zeta(zeta: f64) -> f64 {
    (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
}

/// Contact duration t_c = π/(ω₀√(1−ζ²)) of a pair of effective mass `m_star`.
pub fn contact_duration(kn: f64, m_star: f64, zeta: f64) -> f64 {
    let w0 = (kn / m_star).sqrt();
    std::f64::consts::PI / (w0 * (1.0 - zeta * zeta).max(1e-12).sqrt())
}

/// Largest overlap of a linear spring–dashpot hit at approach speed `v0`, from
/// δ(t) = (v₀/ω_d) e^(−ζω₀t) sin(ω_d t): at ω_d t* = atan(√(1−ζ²)/ζ).
pub fn max_overlap(kn: f64, m_star: f64, zeta: f64, v0: f64) -> f64 {
    let w0 = (kn / m_star).sqrt();
    let s = (1.0 - zeta * zeta).sqrt();
    let t = (s / zeta.max(1e-300)).atan() / (w0 * s);
    v0 / (w0 * s) * (-zeta * w0 * t).exp() * (w0 * s * t).sin()
}

impl DemParams {
    /// The reference impact speed V of the default-stiffness rule (module comment).
    pub fn reference_speed(scene: &Scene) -> f64 {
        if let Some(v) = scene.contact.impact_speed {
            return v;
        }
        let g = scene.gravity;
        let gn = (g[0] * g[0] + g[1] * g[1]).sqrt();
        let mut v: f64 = 0.1;
        if gn > 0.0 {
            let fall = (g[0].abs() * scene.size[0] + g[1].abs() * scene.size[1]) / gn;
            v = v.max((2.0 * gn * fall).sqrt());
        }
        for p in &scene.particles {
            v = v.max((p.velocity[0].powi(2) + p.velocity[1].powi(2)).sqrt());
            if let (Some(a), Some(s)) = (p.anchor, p.spring) {
                let r = ((p.center[0] - a[0]).powi(2) + (p.center[1] - a[1]).powi(2)).sqrt();
                v = v.max((s.stiffness / p.mass()).sqrt() * (r - s.rest_length).abs());
            }
        }
        v
    }

    /// k_n = max_i m_i (V/(ε d_i))² (module comment), or `contact.stiffness`.
    pub fn stiffness(scene: &Scene) -> f64 {
        if let Some(k) = scene.contact.stiffness {
            return k;
        }
        let v = Self::reference_speed(scene);
        let eps = scene.contact.max_overlap;
        scene
            .particles
            .iter()
            .map(|p| p.mass() * (v / (eps * p.diameter)).powi(2))
            .fold(0.0, f64::max)
    }

    pub fn from_scene(scene: &Scene) -> Self {
        let c = &scene.contact;
        let kn = Self::stiffness(scene);
        let zeta = zeta_from_restitution(c.restitution);
        let m_min = scene
            .particles
            .iter()
            .map(|p| p.mass())
            .fold(f64::INFINITY, f64::min);
        let h_max = if m_min.is_finite() && kn > 0.0 {
            // The lightest pair, m* = m_min/2. With ζ = 1 (e = 0) use the undamped period.
            let z = if zeta < 0.99 { zeta } else { 0.0 };
            contact_duration(kn, 0.5 * m_min, z) / c.steps_per_contact
        } else {
            f64::INFINITY
        };
        DemParams {
            kn,
            kt: c.stiffness_ratio * kn,
            restitution: c.restitution,
            zeta,
            friction: c.friction,
            no_tension: c.no_tension,
            h_max,
        }
    }
}

/// What disk `i` touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Partner {
    Disk(usize),
    /// 0 floor (y = 0), 1 lid (y = H), 2 left (x = 0), 3 right (x = W).
    Wall(usize),
}

/// Outward normals of the four walls (from a disk inside towards the wall).
pub const WALL_NORMALS: [[f64; 2]; 4] = [[0.0, -1.0], [0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]];

/// One active contact as the last force evaluation saw it (same fields for rapier,
/// `bodies::Bodies::contacts`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    pub i: usize,
    pub other: Partner,
    /// From i towards the partner.
    pub normal: [f64; 2],
    /// δ > 0 [m].
    pub overlap: f64,
    /// F_n [N per unit depth], > 0 repulsive; the force on i is −F_n n + F_t t.
    pub normal_force: f64,
    /// F_t along t = (−n_y, n_x) [N per unit depth].
    pub tangential_force: f64,
}

/// Uniform grid of cells of twice the largest radius: each disk's partners are in the
/// 3×3 cells around its own.
#[derive(Debug, Clone, Default)]
struct Grid {
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    sorted: Vec<u32>,
    of: Vec<u32>,
    fill: Vec<u32>,
}

impl Grid {
    fn new(size: [f64; 2], r_max: f64) -> Self {
        // 2.2 r_max: room for the dashpot skin (≤ 0.1 cell) of `Dem::compute_forces`.
        let mut cell = 2.2 * r_max;
        // Keep the grid to a few million cells in a huge box of tiny disks.
        while (size[0] / cell).ceil() * (size[1] / cell).ceil() > 4.0e6 {
            cell *= 2.0;
        }
        let nx = ((size[0] / cell).ceil() as usize).max(1);
        let ny = ((size[1] / cell).ceil() as usize).max(1);
        Grid {
            cell,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            ..Default::default()
        }
    }

    fn coords(&self, p: [f64; 2]) -> (usize, usize) {
        let cx = (p[0] / self.cell).floor().clamp(0.0, (self.nx - 1) as f64) as usize;
        let cy = (p[1] / self.cell).floor().clamp(0.0, (self.ny - 1) as f64) as usize;
        (cx, cy)
    }

    /// Counting sort of the disks by cell.
    fn build(&mut self, x: &[[f64; 2]]) {
        self.of.clear();
        self.start.iter_mut().for_each(|s| *s = 0);
        for p in x {
            let (cx, cy) = self.coords(*p);
            let c = cy * self.nx + cx;
            self.of.push(c as u32);
            self.start[c + 1] += 1;
        }
        for c in 0..self.nx * self.ny {
            self.start[c + 1] += self.start[c];
        }
        self.sorted.resize(x.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start);
        for (i, &c) in self.of.iter().enumerate() {
            self.sorted[self.fill[c as usize] as usize] = i as u32;
            self.fill[c as usize] += 1;
        }
    }
}

/// The DEM's disks and contact state.
#[derive(Debug, Clone)]
pub struct Dem {
    size: [f64; 2],
    params: DemParams,
    x: Vec<[f64; 2]>,
    v: Vec<[f64; 2]>,
    theta: Vec<f64>,
    omega: Vec<f64>,
    radius: Vec<f64>,
    mass: Vec<f64>,
    inertia: Vec<f64>,
    /// Anchor and Eq. 7 parameters (trapping particles).
    spring: Vec<Option<([f64; 2], Spring)>>,
    /// Contact force and moment on each disk at the current state.
    force: Vec<[f64; 3]>,
    /// Velocity and spin predicted at the end of the sub-step for the dashpots:
    /// v* = v_{n+½} + ½h F_n/m (the old contact force), so the damping is not half a
    /// step late. The tangential spring grows with the mid-step velocity v_{n+½}, which
    /// is exactly the drift of the positions.
    v_pred: Vec<[f64; 3]>,
    /// Tangential spring ξ of each active contact, listed under disk i (the lower index
    /// of a pair) as (partner key, ξ): a disk has a handful of contacts, so a short list
    /// beats a hash map. Rebuilt every force evaluation from the previous one.
    history: Vec<Vec<(u32, f64)>>,
    prev_history: Vec<Vec<(u32, f64)>>,
    contacts: Vec<Contact>,
    grid: Grid,
    substeps: u64,
}

impl Dem {
    pub fn new(scene: &Scene) -> Self {
        Self::with_params(scene, DemParams::from_scene(scene))
    }

    pub fn with_params(scene: &Scene, params: DemParams) -> Self {
        let ps = &scene.particles;
        let r_max = ps.iter().map(|p| p.radius()).fold(0.0, f64::max);
        let mut dem = Dem {
            size: scene.size,
            params,
            x: ps.iter().map(|p| p.center).collect(),
            v: ps.iter().map(|p| p.velocity).collect(),
            theta: vec![0.0; ps.len()],
            omega: vec![0.0; ps.len()],
            radius: ps.iter().map(|p| p.radius()).collect(),
            mass: ps.iter().map(|p| p.mass()).collect(),
            inertia: ps.iter().map(|p| p.inertia()).collect(),
            spring: ps
                .iter()
                .map(|p| p.anchor.zip(p.spring))
                .collect::<Vec<_>>(),
            force: vec![[0.0; 3]; ps.len()],
            v_pred: vec![[0.0; 3]; ps.len()],
            history: vec![Vec::new(); ps.len()],
            prev_history: vec![Vec::new(); ps.len()],
            contacts: Vec::new(),
            grid: Grid::new(scene.size, r_max.max(1e-300)),
            substeps: 0,
        };
        dem.compute_forces(0.0);
        dem
    }

    pub fn params(&self) -> &DemParams {
        &self.params
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn state(&self, i: usize) -> BodyState {
        BodyState {
            x: self.x[i][0],
            y: self.x[i][1],
            vx: self.v[i][0],
            vy: self.v[i][1],
            angle: self.theta[i],
            omega: self.omega[i],
        }
    }

    /// Sets a disk's state (tests: impacts with spin); contact history is kept.
    pub fn set_state(&mut self, i: usize, s: BodyState) {
        self.x[i] = [s.x, s.y];
        self.v[i] = [s.vx, s.vy];
        self.theta[i] = s.angle;
        self.omega[i] = s.omega;
    }

    /// The contacts of the last force evaluation.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Sub-steps taken so far.
    pub fn substeps(&self) -> u64 {
        self.substeps
    }

    /// Advances by `dt` in ⌈dt/h_max⌉ equal sub-steps. `gravity` and `ext` (fluid force
    /// and torque per disk, [fx, fy, torque]) are held constant over `dt`.
    pub fn advance(&mut self, dt: f64, gravity: [f64; 2], ext: &[[f64; 3]]) {
        if dt <= 0.0 {
            return;
        }
        let n = (dt / self.params.h_max).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            self.kick(0.5 * h);
            self.free_flow(h, gravity, ext);
            self.compute_forces(h);
            self.kick(0.5 * h);
            self.substeps += 1;
        }
    }

    fn kick(&mut self, h: f64) {
        for i in 0..self.x.len() {
            let f = self.force[i];
            self.v[i][0] += h * f[0] / self.mass[i];
            self.v[i][1] += h * f[1] / self.mass[i];
            self.omega[i] += h * f[2] / self.inertia[i];
        }
    }

    /// Exact motion under a constant acceleration, or RK4 with the Eq. 7 spring.
    fn free_flow(&mut self, h: f64, g: [f64; 2], ext: &[[f64; 3]]) {
        for i in 0..self.x.len() {
            let (m, e) = (self.mass[i], ext[i]);
            let a = [g[0] + e[0] / m, g[1] + e[1] / m];
            let (x, v) = (self.x[i], self.v[i]);
            match &self.spring[i] {
                Some((anchor, s)) => {
                    let n = spring::rk4_substeps(s, m, h);
                    let rel = [x[0] - anchor[0], x[1] - anchor[1]];
                    let (xr, ve) = spring::advance_trapping(rel, v, s, m, a, h, n);
                    self.x[i] = [xr[0] + anchor[0], xr[1] + anchor[1]];
                    self.v[i] = ve;
                }
                None => {
                    self.x[i] = [
                        x[0] + v[0] * h + 0.5 * a[0] * h * h,
                        x[1] + v[1] * h + 0.5 * a[1] * h * h,
                    ];
                    self.v[i] = [v[0] + a[0] * h, v[1] + a[1] * h];
                }
            }
            let alpha = e[2] / self.inertia[i];
            self.theta[i] += self.omega[i] * h + 0.5 * alpha * h * h;
            self.omega[i] += alpha * h;
        }
    }

    /// Partner key in the history lists: a disk index, or n + wall.
    fn key(&self, other: Partner) -> u32 {
        match other {
            Partner::Disk(j) => j as u32,
            Partner::Wall(k) => (self.x.len() + k) as u32,
        }
    }

    /// Contact forces at the current state; `h` is the time since the last evaluation
    /// (the tangential springs grow by v_t h).
    fn compute_forces(&mut self, h: f64) {
        std::mem::swap(&mut self.history, &mut self.prev_history);
        self.history.iter_mut().for_each(Vec::clear);
        self.contacts.clear();
        let n = self.x.len();
        for i in 0..n {
            let (f, m, ii) = (self.force[i], self.mass[i], self.inertia[i]);
            self.v_pred[i] = [
                self.v[i][0] + 0.5 * h * f[0] / m,
                self.v[i][1] + 0.5 * h * f[1] / m,
                self.omega[i] + 0.5 * h * f[2] / ii,
            ];
        }
        self.force.iter_mut().for_each(|f| *f = [0.0; 3]);
        // Pairs up to `skin` apart may have their dashpot switched on or off inside this
        // force's half-steps (see `contact`): skin = h max|v| covers |v_n| h/2.
        let v_max = (0..n)
            .map(|i| {
                let v = self.v_pred[i];
                (v[0] * v[0] + v[1] * v[1]).sqrt() + v[2].abs() * self.radius[i]
            })
            .fold(0.0, f64::max);
        let skin = (h * v_max).min(0.1 * self.grid.cell);
        self.grid.build(&self.x);
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        for i in 0..n {
            let c = self.grid.of[i] as usize;
            let (cx, cy) = (c % nx, c / nx);
            for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                    let cell = gy * nx + gx;
                    let (a, b) = (self.grid.start[cell], self.grid.start[cell + 1]);
                    for s in a..b {
                        let j = self.grid.sorted[s as usize] as usize;
                        if j <= i {
                            continue;
                        }
                        let d = [self.x[j][0] - self.x[i][0], self.x[j][1] - self.x[i][1]];
                        let dist2 = d[0] * d[0] + d[1] * d[1];
                        let rsum = self.radius[i] + self.radius[j];
                        if dist2 >= (rsum + skin).powi(2) || dist2 == 0.0 {
                            continue;
                        }
                        let dist = dist2.sqrt();
                        let nrm = [d[0] / dist, d[1] / dist];
                        self.contact(i, Partner::Disk(j), nrm, rsum - dist, h);
                    }
                }
            }
            let (r, p) = (self.radius[i], self.x[i]);
            let gaps = [p[1], self.size[1] - p[1], p[0], self.size[0] - p[0]];
            for (k, gap) in gaps.iter().enumerate() {
                if *gap < r + skin {
                    self.contact(i, Partner::Wall(k), WALL_NORMALS[k], r - gap, h);
                }
            }
        }
    }

    /// The contact law of the module comment, for one pair.
    fn contact(&mut self, i: usize, other: Partner, n: [f64; 2], overlap: f64, h: f64) {
        let p = self.params;
        let t = [-n[1], n[0]];
        let (ri, mi, ii) = (self.radius[i], self.mass[i], self.inertia[i]);
        let (vj, pj, rj, inv_mj, inv_mtj) = match other {
            Partner::Disk(j) => (
                [self.v[j][0], self.v[j][1], self.omega[j]],
                self.v_pred[j],
                self.radius[j],
                1.0 / self.mass[j],
                1.0 / self.mass[j] + self.radius[j].powi(2) / self.inertia[j],
            ),
            Partner::Wall(_) => ([0.0; 3], [0.0; 3], 0.0, 0.0, 0.0),
        };
        let (vi, pi) = ([self.v[i][0], self.v[i][1], self.omega[i]], self.v_pred[i]);
        // Normal and tangential relative velocity of the contact points, from velocity `a`
        // of i and `b` of the partner ([vx, vy, ω]).
        let rel = |a: [f64; 3], b: [f64; 3]| {
            let dv = [b[0] - a[0], b[1] - a[1]];
            (
                dv[0] * n[0] + dv[1] * n[1],
                dv[0] * t[0] + dv[1] * t[1] - ri * a[2] - rj * b[2],
            )
        };
        let (_, vt_mid) = rel(vi, vj); // v_{n+½}: the tangential displacement rate
        let (vn, vt) = rel(pi, pj); // v*: the dashpots

        // Effective masses: normal m*, tangential m_t* (1/m_t* = Σ 1/m + R²/I).
        let m_star = 1.0 / (1.0 / mi + inv_mj);
        let mt_star = 1.0 / (1.0 / mi + ri * ri / ii + inv_mtj);
        let cn = 2.0 * p.zeta * (p.kn * m_star).sqrt();
        let ct = 2.0 * p.zeta * (p.kt * mt_star).sqrt();

        // The force acts over [t − h/2, t + h/2] (the two half kicks). The spring part
        // k δ is continuous at δ = 0, the dashpot c δ̇ is not: weigh it by the part w of
        // that interval during which δ(t + τ) ≈ δ − v_n τ > 0, so a contact beginning or
        // ending inside a sub-step is damped for the time it lasts (first-order error in
        // e otherwise, about 1 % at t_c/h = 50).
        let w = if h > 0.0 && vn != 0.0 {
            ((overlap / vn.abs() + 0.5 * h) / h).clamp(0.0, 1.0)
        } else if overlap > 0.0 {
            1.0
        } else {
            0.0
        };
        if w == 0.0 && overlap <= 0.0 {
            return;
        }
        let mut fnorm = p.kn * overlap.max(0.0) - w * cn * vn;
        if p.no_tension {
            fnorm = fnorm.max(0.0);
        }
        let limit = p.friction * fnorm.max(0.0);
        let key = self.key(other);
        let mut ft;
        if overlap > 0.0 {
            let old = self.prev_history[i]
                .iter()
                .find(|e| e.0 == key)
                .map_or(0.0, |e| e.1);
            let mut xi = old + vt_mid * h;
            ft = p.kt * xi + w * ct * vt;
            if ft.abs() > limit {
                ft = limit.copysign(ft);
                xi = ft / p.kt;
            }
            self.history[i].push((key, xi));
        } else {
            ft = (w * ct * vt).clamp(-limit, limit);
        }

        let f = [-fnorm * n[0] + ft * t[0], -fnorm * n[1] + ft * t[1]];
        self.force[i][0] += f[0];
        self.force[i][1] += f[1];
        self.force[i][2] += ri * ft;
        if let Partner::Disk(j) = other {
            self.force[j][0] -= f[0];
            self.force[j][1] -= f[1];
            self.force[j][2] += rj * ft;
        }
        if overlap <= 0.0 {
            return;
        }
        self.contacts.push(Contact {
            i,
            other,
            normal: n,
            overlap,
            normal_force: fnorm,
            tangential_force: ft,
        });
    }

    /// Translational + rotational kinetic energy [J per unit depth].
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                let v = self.v[i];
                0.5 * self.mass[i] * (v[0] * v[0] + v[1] * v[1])
                    + 0.5 * self.inertia[i] * self.omega[i].powi(2)
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeta_and_restitution_are_inverse_and_match_the_reference_table() {
        // references.md §5: e → ζ
        for (e, z) in [(0.1, 0.5912), (0.5, 0.2155), (0.9, 0.0335)] {
            assert!((zeta_from_restitution(e) - z).abs() < 1e-4);
            assert!((restitution_from_zeta(zeta_from_restitution(e)) - e).abs() < 1e-12);
        }
    }

    #[test]
    fn max_overlap_reduces_to_v_over_omega_without_damping() {
        let (k, m, v) = (1.0e6, 2.0, 1.5);
        let d = max_overlap(k, m, 1e-9, v);
        assert!((d - v / (k / m as f64).sqrt()).abs() < 1e-6 * d);
    }
}
