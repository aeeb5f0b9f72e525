//! The sides of the box for the fluid: what each boundary face is (wall, inflow, open), the
//! normal velocity it takes before the projection, its pressure where it is open, and the
//! liquid fraction of what enters through it.
//!
//! - wall: u·n = 0, ∂p/∂n from the momentum balance (a zero face coefficient).
//! - inflow: u·n = −U (into the box) prescribed, ∂p/∂n likewise; liquid enters (φ = 1).
//! - open: p = p_b fixed at the face (a Dirichlet condition): the atmosphere's, gauge 0 at
//!   the height H of the box's top and hydrostatic below it, ρ_g |g_y| (H − y), or under a
//!   reservoir's level the water's, plus (ρ_l − ρ_g) |g_y| (level − y). (A side at p = 0 all
//!   along would not balance the gas column inside and drive a draft of about
//!   √(2 ρ_g g H / ρ_g) through it.) The predictor's normal velocity is copied from the
//!   first interior face (∂u_n/∂n = 0) and the projection then corrects it with the
//!   one-sided gradient (p_cell − p_b)/(h/2). What enters is gas, or below a reservoir's
//!   level, liquid. (Basilisk's `u.n = neumann(0); p = dirichlet(0)`.) Two corrections to
//!   p_b make it a boundary of a large still outside rather than a mirror:
//!   - where an atmospheric side's flow enters, the total pressure: p_b − ½ ρ u_n²
//!     (OpenFOAM's `totalPressure`), or backflow feeds on itself at a corner;
//!   - below a reservoir's level, its long-wave impedance: p_b + ρ_l c u_n, c = √(|g| level),
//!     the pressure of a wave leaving into the reservoir (a radiation condition), so the
//!     box's sloshing is not reflected back at a fixed level.
//!
//! Below a reservoir's level the face's coefficient in the projection takes at least the
//! liquid's density: what crosses it is the reservoir's liquid, and gas in the cell inside
//! would otherwise take the head difference as a jet √(ρ_l/ρ_g) times the liquid's speed.

use super::grid::Grid;
use crate::scene::{Side, SideCondition};
use serde::{Deserialize, Serialize};

/// One face of the box's boundary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Face {
    Wall,
    /// Speed into the box [m/s] (the inflow's, times the part of the face in its span).
    Inflow(f64),
    /// Pressure at the face [Pa] at rest, the liquid fraction of what flows in, and the
    /// face's wave impedance [Pa s/m]: ρ_l c, c = √(|g| level), below a reservoir's level.
    Open {
        pressure: f64,
        phi_in: f64,
        impedance: f64,
    },
}

/// How tangential velocity behaves at a side (the viscous term and the momentum fluxes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SideKind {
    Wall,
    /// No tangential velocity at the face (liquid enters normal to the side).
    Inflow,
    /// Zero normal derivative.
    Open,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Boundary {
    /// Per side ([`Side`] order), one face per cell along it: left and right have ny,
    /// bottom and top nx, from the lower or left end.
    faces: [Vec<Face>; 4],
    kinds: [SideKind; 4],
}

impl Boundary {
    /// The faces of `sides` on grid `g`; the atmosphere outside is hydrostatic in the gas
    /// (`rho`: liquid, gas), at gauge pressure 0 at the height of the box's top.
    pub fn new(g: &Grid, sides: &[SideCondition; 4], rho: [f64; 2], gravity: [f64; 2]) -> Self {
        let [rho_liquid, rho_gas] = rho;
        let g_y = -gravity[1];
        let top = g.ny as f64 * g.h;
        let faces = Side::ALL.map(|side| {
            let n = match side {
                Side::Bottom | Side::Top => g.nx,
                Side::Left | Side::Right => g.ny,
            };
            (0..n)
                .map(|k| {
                    // the face centre along the side [m], and its height
                    let s = (k as f64 + 0.5) * g.h;
                    let y = match side {
                        Side::Bottom => 0.0,
                        Side::Top => top,
                        Side::Left | Side::Right => s,
                    };
                    let atmosphere = rho_gas * g_y * (top - y);
                    match sides[side as usize] {
                        SideCondition::Wall => Face::Wall,
                        SideCondition::Inflow {
                            velocity,
                            span,
                            profile,
                        } => {
                            // the part of the face inside the span, at the profile's mean
                            // over it: a face the span's end cuts lets in its share, so the
                            // inflow is U × span exactly
                            let (lo, hi) =
                                ((s - 0.5 * g.h).max(span[0]), (s + 0.5 * g.h).min(span[1]));
                            let covered = (hi - lo) / g.h;
                            if covered > 0.0 {
                                let across = |x: f64| (x - span[0]) / (span[1] - span[0]);
                                let mean = profile.mean_over(across(lo), across(hi));
                                Face::Inflow(velocity * covered.min(1.0) * mean)
                            } else {
                                Face::Wall
                            }
                        }
                        SideCondition::Open => Face::Open {
                            pressure: atmosphere,
                            phi_in: 0.0,
                            impedance: 0.0,
                        },
                        SideCondition::Reservoir { level } => {
                            let depth = level - s;
                            Face::Open {
                                pressure: atmosphere
                                    + (rho_liquid - rho_gas) * g_y * depth.max(0.0),
                                phi_in: if depth > 0.0 { 1.0 } else { 0.0 },
                                impedance: if depth > 0.0 {
                                    rho_liquid * (g_y.max(0.0) * level).sqrt()
                                } else {
                                    0.0
                                },
                            }
                        }
                    }
                })
                .collect()
        });
        let kinds = sides.map(|c| match c {
            SideCondition::Wall => SideKind::Wall,
            SideCondition::Inflow { .. } => SideKind::Inflow,
            SideCondition::Open | SideCondition::Reservoir { .. } => SideKind::Open,
        });
        Boundary { faces, kinds }
    }

    /// Every side a wall: the fluid step is the closed box's.
    pub fn is_closed(&self) -> bool {
        self.kinds.iter().all(|k| *k == SideKind::Wall)
    }

    /// Some face has its pressure fixed (the Poisson problem is not pure Neumann).
    pub fn has_open_face(&self) -> bool {
        self.kinds.contains(&SideKind::Open)
    }

    pub fn kind(&self, side: Side) -> SideKind {
        self.kinds[side as usize]
    }

    pub fn faces(&self, side: Side) -> &[Face] {
        &self.faces[side as usize]
    }

    /// Index of boundary face `k` of `side` in the u-faces (left, right) or v-faces
    /// (bottom, top), and of the interior face next to it.
    pub fn face_index(g: &Grid, side: Side, k: usize) -> (usize, usize) {
        match side {
            Side::Left => (g.u(0, k), g.u(1, k)),
            Side::Right => (g.u(g.nx, k), g.u(g.nx - 1, k)),
            Side::Bottom => (g.v(k, 0), g.v(k, 1)),
            Side::Top => (g.v(k, g.ny), g.v(k, g.ny - 1)),
        }
    }

    /// The cell inside the box next to boundary face `k` of `side`.
    pub fn cell(g: &Grid, side: Side, k: usize) -> usize {
        match side {
            Side::Left => g.c(0, k),
            Side::Right => g.c(g.nx - 1, k),
            Side::Bottom => g.c(k, 0),
            Side::Top => g.c(k, g.ny - 1),
        }
    }

    /// +1 where the side's outward normal points along +x or +y (right, top), −1 else.
    pub fn outward(side: Side) -> f64 {
        match side {
            Side::Left | Side::Bottom => -1.0,
            Side::Right | Side::Top => 1.0,
        }
    }

    /// The normal velocity of every boundary face before the projection: inflow faces
    /// their speed into the box, open faces the first interior face's (∂u_n/∂n = 0),
    /// walls 0.
    pub fn set_normal_velocities(&self, g: &Grid, u: &mut [f64], v: &mut [f64]) {
        for side in Side::ALL {
            let vel = match side {
                Side::Left | Side::Right => &mut *u,
                Side::Bottom | Side::Top => &mut *v,
            };
            for (k, face) in self.faces(side).iter().enumerate() {
                let (b, inner) = Self::face_index(g, side, k);
                vel[b] = match *face {
                    Face::Wall => 0.0,
                    Face::Inflow(speed) => -Self::outward(side) * speed,
                    Face::Open { .. } => vel[inner],
                };
            }
        }
    }
}
