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
//!                     and fluid torque: `particles::Props::free_motion`, the same code as
//!                     the rapier path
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
//! meeting head-on, each at V, overlap by at most √2 ε d. The case sets these
//! (`case::resolve`); [`sub_step`] gives h.

use super::{Contact, Engine, Overlap, Partner, WALL_NORMALS};
use crate::particles::{BodyState, Particles, StateMut};
use crate::scene::DemParams;
use serde::{Deserialize, Serialize};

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

/// The largest DEM sub-step: t_c of the lightest pair (m* = m_min/2) over
/// `steps_per_contact`; with ζ ≈ 1 (e = 0) the undamped period. Infinite without disks.
pub fn sub_step(kn: f64, zeta: f64, m_min: f64, steps_per_contact: f64) -> f64 {
    if m_min.is_finite() && kn > 0.0 {
        let z = if zeta < 0.99 { zeta } else { 0.0 };
        contact_duration(kn, 0.5 * m_min, z) / steps_per_contact
    } else {
        f64::INFINITY
    }
}

/// Contacts a disk's history has room for when it enters (six equal disks touch one).
const CONTACTS_PER_DISK: usize = 6;
/// Contacts per disk in the whole list: touching disks in a plane form a planar graph, at
/// most 3 per disk, and a disk touches at most one wall in most scenes.
const CONTACTS_PER_PAIRING: usize = 4;

/// Uniform grid of cells of twice the largest radius: each disk's partners are in the
/// 3×3 cells around its own.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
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

    /// Room for `n` disks.
    fn hold(&mut self, n: usize) {
        self.of.reserve(n.saturating_sub(self.of.len()));
        self.sorted.reserve(n.saturating_sub(self.sorted.len()));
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

/// The DEM's contact state; the disks are the store's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Dem {
    size: [f64; 2],
    /// Which sides are walls (the others let disks out).
    walls: [bool; 4],
    params: DemParams,
    /// Contact force and moment on each disk at the current state.
    force: Vec<[f64; 3]>,
    /// Velocity and spin predicted at the end of the sub-step for the dashpots:
    /// v* = v_{n+½} + ½h F_n/m (the old contact force), so the damping is not half a
    /// step late. The tangential spring grows with the mid-step velocity v_{n+½}, which
    /// is exactly the drift of the positions.
    v_pred: Vec<[f64; 3]>,
    /// Tangential spring ξ of each active contact, listed under disk i (the lower slot of
    /// a pair) as (partner key, ξ): a disk has a handful of contacts, so a short list
    /// beats a hash map. Rebuilt every force evaluation from the previous one.
    history: Vec<Vec<(u32, f64)>>,
    prev_history: Vec<Vec<(u32, f64)>>,
    contacts: Vec<Contact>,
    grid: Grid,
    /// The largest radius the grid was built for.
    r_max: f64,
    substeps: u64,
}

/// Partner key in the history lists: a disk's id, or u32::MAX − wall (ids stay valid when
/// disks are removed; slots do not).
fn key(st: &StateMut, other: Partner) -> u32 {
    match other {
        Partner::Disk(j) => st.props[j].id as u32,
        Partner::Wall(k) => u32::MAX - k as u32,
    }
}

impl Dem {
    /// The contact state of `particles` at rest, with their initial contact forces.
    pub fn new(
        particles: &mut Particles,
        params: DemParams,
        size: [f64; 2],
        walls: [bool; 4],
    ) -> Self {
        let n = particles.len();
        let r_max = particles
            .all_props()
            .iter()
            .map(|p| p.radius)
            .fold(0.0, f64::max);
        let mut dem = Dem {
            size,
            walls,
            params,
            force: vec![[0.0; 3]; n],
            v_pred: vec![[0.0; 3]; n],
            history: vec![Vec::new(); n],
            prev_history: vec![Vec::new(); n],
            contacts: Vec::with_capacity(CONTACTS_PER_PAIRING * n),
            grid: Grid::new(size, r_max.max(1e-300)),
            r_max,
            substeps: 0,
        };
        dem.compute_forces(&particles.state_mut(), 0.0);
        dem
    }

    pub fn params(&self) -> &DemParams {
        &self.params
    }

    /// Sub-steps taken so far.
    pub fn substeps(&self) -> u64 {
        self.substeps
    }

    fn kick(&self, st: &mut StateMut, h: f64) {
        for (i, f) in self.force.iter().enumerate() {
            let p = &st.props[i];
            st.velocity[i][0] += h * f[0] / p.mass;
            st.velocity[i][1] += h * f[1] / p.mass;
            st.omega[i] += h * f[2] / p.inertia;
        }
    }

    /// Free motion over a sub-step (`Props::free_motion`).
    fn free_flow(st: &mut StateMut, h: f64, g: [f64; 2]) {
        for i in 0..st.props.len() {
            let p = &st.props[i];
            let s = BodyState::new(st.position[i], st.velocity[i], st.angle[i], st.omega[i]);
            let e = p.free_motion(s, p.acceleration(g, st.fluid_force[i]), h);
            st.position[i] = [e.x, e.y];
            st.velocity[i] = [e.vx, e.vy];
            st.angle[i] = e.angle;
            st.omega[i] = e.omega;
        }
    }

    /// Contact forces at the current state; `h` is the time since the last evaluation
    /// (the tangential springs grow by v_t h).
    fn compute_forces(&mut self, st: &StateMut, h: f64) {
        std::mem::swap(&mut self.history, &mut self.prev_history);
        self.history.iter_mut().for_each(Vec::clear);
        self.contacts.clear();
        let n = st.props.len();
        for i in 0..n {
            let (f, p) = (self.force[i], &st.props[i]);
            let v = st.velocity[i];
            self.v_pred[i] = [
                v[0] + 0.5 * h * f[0] / p.mass,
                v[1] + 0.5 * h * f[1] / p.mass,
                st.omega[i] + 0.5 * h * f[2] / p.inertia,
            ];
        }
        self.force.iter_mut().for_each(|f| *f = [0.0; 3]);
        // Pairs up to `skin` apart may have their dashpot switched on or off inside this
        // force's half-steps (see `contact`): skin = h max|v| covers |v_n| h/2.
        let v_max = (0..n)
            .map(|i| {
                let v = self.v_pred[i];
                (v[0] * v[0] + v[1] * v[1]).sqrt() + v[2].abs() * st.props[i].radius
            })
            .fold(0.0, f64::max);
        let skin = (h * v_max).min(0.1 * self.grid.cell);
        self.grid.build(st.position);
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
                        let (xi, xj) = (st.position[i], st.position[j]);
                        let d = [xj[0] - xi[0], xj[1] - xi[1]];
                        let dist2 = d[0] * d[0] + d[1] * d[1];
                        let rsum = st.props[i].radius + st.props[j].radius;
                        if dist2 >= (rsum + skin).powi(2) || dist2 == 0.0 {
                            continue;
                        }
                        let dist = dist2.sqrt();
                        let nrm = [d[0] / dist, d[1] / dist];
                        self.contact(st, i, Partner::Disk(j), nrm, rsum - dist, h);
                    }
                }
            }
            let (r, p) = (st.props[i].radius, st.position[i]);
            let gaps = [p[1], self.size[1] - p[1], p[0], self.size[0] - p[0]];
            for (k, gap) in gaps.iter().enumerate() {
                if self.walls[k] && *gap < r + skin {
                    self.contact(st, i, Partner::Wall(k), WALL_NORMALS[k], r - gap, h);
                }
            }
        }
    }

    /// The contact law of the module comment, for one pair.
    fn contact(
        &mut self,
        st: &StateMut,
        i: usize,
        other: Partner,
        n: [f64; 2],
        overlap: f64,
        h: f64,
    ) {
        let p = self.params;
        let t = [-n[1], n[0]];
        let pi_ = &st.props[i];
        let (ri, mi, ii) = (pi_.radius, pi_.mass, pi_.inertia);
        let (vj, pj, rj, inv_mj, inv_mtj) = match other {
            Partner::Disk(j) => {
                let q = &st.props[j];
                (
                    [st.velocity[j][0], st.velocity[j][1], st.omega[j]],
                    self.v_pred[j],
                    q.radius,
                    1.0 / q.mass,
                    1.0 / q.mass + q.radius.powi(2) / q.inertia,
                )
            }
            Partner::Wall(_) => ([0.0; 3], [0.0; 3], 0.0, 0.0, 0.0),
        };
        let vi = [st.velocity[i][0], st.velocity[i][1], st.omega[i]];
        let pi = self.v_pred[i];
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
        let key = key(st, other);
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
}

impl Engine for Dem {
    /// Advances by `dt` in ⌈dt/h_max⌉ equal sub-steps, gravity and the store's fluid
    /// forces held constant over `dt`.
    fn advance(&mut self, particles: &mut Particles, gravity: [f64; 2], dt: f64) {
        if dt <= 0.0 {
            return;
        }
        let n = (dt / self.params.h_max).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        let mut st = particles.state_mut();
        for _ in 0..n {
            self.kick(&mut st, 0.5 * h);
            Self::free_flow(&mut st, h, gravity);
            self.compute_forces(&st, h);
            self.kick(&mut st, 0.5 * h);
            self.substeps += 1;
        }
    }

    fn contacts(&self, _particles: &Particles) -> Vec<Contact> {
        self.contacts.clone()
    }

    /// Over the contacts of the last sub-step.
    fn deepest_overlap(&self, particles: &Particles) -> Overlap {
        let mut deepest = Overlap::default();
        for c in &self.contacts {
            if let Partner::Disk(j) = c.other {
                let r_small = particles.props(c.i).radius.min(particles.props(j).radius);
                deepest.include(c.overlap, r_small);
            }
        }
        deepest
    }

    /// A new disk: no force or history yet; a larger radius rebuilds the search grid and a
    /// lighter mass shortens the sub-step.
    fn inserted(&mut self, particles: &Particles) {
        let p = particles.props(particles.len() - 1);
        self.force.push([0.0; 3]);
        self.v_pred.push([0.0; 3]);
        // Room for a disk's usual contacts and for its slot in the cell lists, so the
        // steps after it allocate nothing.
        self.history.push(Vec::with_capacity(CONTACTS_PER_DISK));
        self.prev_history
            .push(Vec::with_capacity(CONTACTS_PER_DISK));
        if p.radius > self.r_max {
            self.r_max = p.radius;
            self.grid = Grid::new(self.size, p.radius);
        }
        self.grid.hold(particles.len());
        let most = CONTACTS_PER_PAIRING * particles.len();
        self.contacts
            .reserve(most.saturating_sub(self.contacts.len()));
        let q = &self.params;
        self.params.h_max =
            self.params
                .h_max
                .min(sub_step(q.kn, q.zeta, p.mass, q.steps_per_contact));
    }

    /// Its force and history go; the contacts it was in are dropped and the slots above
    /// it move down, as in the store.
    fn removing(&mut self, _particles: &Particles, slot: usize) {
        self.force.remove(slot);
        self.v_pred.remove(slot);
        self.history.remove(slot);
        self.prev_history.remove(slot);
        let shift = |k: usize| if k > slot { k - 1 } else { k };
        self.contacts
            .retain(|c| c.i != slot && c.other != Partner::Disk(slot));
        for c in &mut self.contacts {
            c.i = shift(c.i);
            if let Partner::Disk(j) = &mut c.other {
                *j = shift(*j);
            }
        }
    }

    /// The contact history is kept.
    fn state_set(&mut self, _particles: &Particles, _slot: usize) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeta_and_restitution_are_inverse_and_match_the_reference_table() {
        // e → ζ of the linear spring–dashpot, as tabulated by Chung & Ooi (2011)
        for (e, z) in [(0.1, 0.5912), (0.5, 0.2155), (0.9, 0.0335)] {
            assert!((zeta_from_restitution(e) - z).abs() < 1e-4);
            assert!((restitution_from_zeta(zeta_from_restitution(e)) - e).abs() < 1e-12);
        }
    }

    #[test]
    fn max_overlap_reduces_to_v_over_omega_without_damping() {
        let (k, m, v) = (1.0e6, 2.0, 1.5);
        let d = max_overlap(k, m, 1e-9, v);
        assert!((d - v / (k / m).sqrt()).abs() < 1e-6 * d);
    }
}
