//! The liquid beside the solids (docs/method.md, "The liquid beside the solids").
//!
//! Where disks cut cells, the VOF conserves the liquid volume fraction of the whole cell,
//! ψ = φ (1 − α), with φ the liquid fraction of the cell's fluid part. Two things can leave
//! a cell holding more liquid than its fluid part (ψ > 1 − α) or less than none (ψ < 0):
//! the rasterized α moving on with the disks (a disk entering a full cell displaces its
//! liquid), and a sweep through a face more open than its donor cell. `follow` first keeps
//! each cell's composition as its fluid part changes; `settle` then moves any excess (or
//! deficit) to the nearest cells that have room (or liquid): the face neighbours first, in
//! proportion to what each can take, then the ring beyond them, and so on outward until it
//! is placed. No liquid is created or destroyed (Σψ changes by round-off only), and
//! φ = ψ / (1 − α) ∈ [0, 1] follows without clipping. This is the flux redistribution of
//! cut-cell methods (Chern & Colella 1987), applied to the volume the moving solids push
//! aside.

use super::grid::Grid;
use serde::{Deserialize, Serialize};

/// A cell is out of bounds when its liquid leaves [0, 1 − α] by more than this (fraction
/// of h²). Below it the excess is round-off: chasing it would search ever wider rings of
/// cells that are full to round-off themselves.
const SLACK: f64 = 1e-13;

/// How far a cell is out of bounds: > 0 overfull (the excess), < 0 a deficit, 0 in bounds.
#[inline]
fn excess(liquid: f64, open: f64) -> f64 {
    if liquid > open + SLACK {
        liquid - open
    } else if liquid < -SLACK {
        liquid
    } else {
        0.0
    }
}

/// The liquid share of the fluid in the face neighbours of cell `c`, Σ ψ / Σ (1 − α)* over
/// those with a fluid part (gas if none has one). `follow` may have moved some of them to
/// their new fluid part already: either way ψ / `open` is their composition.
fn beside_composition(g: &Grid, c: usize, liquid: &[f64], open: &[f64]) -> f64 {
    let (mut held, mut room) = (0.0, 0.0);
    for nb in face_neighbours(g, c) {
        if open[nb] > 0.0 {
            held += liquid[nb].max(0.0);
            room += open[nb];
        }
    }
    if room > 0.0 {
        (held / room).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The cells that share a face with cell `c`.
fn face_neighbours(g: &Grid, c: usize) -> impl Iterator<Item = usize> {
    let (i, j) = (c % g.nx, c / g.nx);
    [
        (i > 0, c.wrapping_sub(1)),
        (i + 1 < g.nx, c + 1),
        (j > 0, c.wrapping_sub(g.nx)),
        (j + 1 < g.ny, c + g.nx),
    ]
    .into_iter()
    .filter_map(|(inside, nb)| inside.then_some(nb))
}

/// The work lists of `settle`, kept between steps (no allocation once warm).
#[derive(Clone, Default, Serialize, Deserialize)]
pub struct Displacement {
    offenders: Vec<usize>,
    /// The cells whose liquid `place` changed.
    touched: Vec<usize>,
    /// The cells near the solids in the last `follow`.
    region: Vec<usize>,
    ring: Vec<usize>,
    next_ring: Vec<usize>,
    /// `visited[c] == search`: cell c is already in the current search.
    visited: Vec<u32>,
    search: u32,
}

impl Displacement {
    pub fn new(g: &Grid) -> Self {
        let mut d = Displacement {
            visited: vec![0; g.cells()],
            ..Default::default()
        };
        d.reserve(g.cells() / 16);
        d
    }

    /// Room for `cells` cells near the solids in every work list (so the step does not
    /// allocate as they grow).
    pub fn reserve(&mut self, cells: usize) {
        for list in [
            &mut self.offenders,
            &mut self.touched,
            &mut self.region,
            &mut self.ring,
            &mut self.next_ring,
        ] {
            list.reserve(cells.saturating_sub(list.len()));
        }
    }

    /// Brings every cell's liquid ψ within its fluid part 1 − α (module comment) and sets
    /// φ = ψ / (1 − α) in the cells it changed, in those the last `follow` did and in
    /// `near`, the cells the solids cover or just left (a covered cell keeps its φ, which
    /// only the interface reconstruction of its neighbours reads). Every cell is looked at:
    /// the sweeps may carry a cut cell's overfill on to any cell within two faces of it.
    pub fn settle(
        &mut self,
        g: &Grid,
        liquid: &mut [f64],
        solid: &[f64],
        phi: &mut [f64],
        near: [&[usize]; 2],
    ) {
        self.offenders.clear();
        for (c, (&l, &a)) in liquid.iter().zip(solid).enumerate() {
            if excess(l, 1.0 - a) != 0.0 {
                self.offenders.push(c);
            }
        }
        // Once a search has met every cell without placing all of an excess (a box full
        // of liquid has no room anywhere), later ones of that sign cannot do better until
        // one of the other sign makes room (or liquid): they stay in their cells instead of
        // each searching the whole grid again.
        let (mut no_room, mut no_liquid) = (false, false);
        for k in 0..self.offenders.len() {
            let c = self.offenders[k];
            let e = excess(liquid[c], 1.0 - solid[c]);
            if e == 0.0 || (e > 0.0 && no_room) || (e < 0.0 && no_liquid) {
                continue;
            }
            liquid[c] -= e;
            self.touched.push(c);
            let placed = self.place(g, c, e, liquid, solid);
            if e > 0.0 {
                (no_room, no_liquid) = (!placed, false);
            } else {
                (no_room, no_liquid) = (false, !placed);
            }
        }
        // φ = ψ / (1 − α) (= ψ where no solid is: there the sweeps keep them equal)
        for list in [near[0], near[1], &self.region, &self.touched] {
            for &c in list {
                let open = 1.0 - solid[c];
                if open > 0.0 {
                    phi[c] = liquid[c] / open;
                }
            }
        }
        self.touched.clear(); // (`follow` may have added to it before)
    }

    /// After a VOF step and the solids' move: every cell near them keeps the composition
    /// the sweeps left, φ = ψ / (1 − α)* with (1 − α)* its fluid part as the sweeps carried
    /// it (`open`), in its new fluid part: ψ ← φ (1 − α). Where the disks' rims lie wholly
    /// in liquid (or gas) this only moves the volume the rasterization and the sweeps
    /// disagree on between fluid parts of the same fluid, conserving ψ; where a rim crosses
    /// the free surface, the liquid it creates or removes is given back to (taken from) the
    /// rim's mixed cells, in proportion to φ (1 − φ)(1 − α). A cell the disks covered whole
    /// and now leave gets the composition of the fluid beside it. `open` is reset to 1 − α.
    pub fn follow(&mut self, g: &Grid, liquid: &mut [f64], solid: &[f64], open: &mut [f64]) {
        self.region.clear();
        let mut created = 0.0;
        for c in 0..g.cells() {
            let (a, carried) = (solid[c], open[c]);
            if a == 0.0 && carried == 1.0 {
                continue; // no solid near before or now
            }
            self.region.push(c);
            open[c] = 1.0 - a;
            if carried > 0.0 {
                let f = (liquid[c] / carried).clamp(0.0, 1.0);
                let l = f * (1.0 - a);
                created += l - liquid[c];
                liquid[c] = l;
            } else if a < 1.0 {
                // a covered cell the disk leaves: the fluid beside it fills its new fluid
                // part (the liquid it takes comes back from the rim's interface, below)
                let l = beside_composition(g, c, liquid, open) * (1.0 - a);
                created += l - liquid[c];
                liquid[c] = l;
            } // a cell covered all along keeps its ψ (≈ 0): `settle` moves any of it out
        }
        if created.abs() <= SLACK {
            return;
        }
        let weight = |c: usize, liquid: &[f64]| {
            let o = 1.0 - solid[c];
            if o > 0.0 {
                let f = (liquid[c] / o).clamp(0.0, 1.0);
                f * (1.0 - f) * o
            } else {
                0.0
            }
        };
        let total: f64 = self.region.iter().map(|&c| weight(c, liquid)).sum();
        if total > 0.0 {
            for k in 0..self.region.len() {
                let c = self.region[k];
                liquid[c] -= created * weight(c, liquid) / total;
            }
            // round-off aside, `settle` takes any cell this pushed out of bounds
        } else if let Some(&c) = self.region.first() {
            self.place(g, c, -created, liquid, solid);
        }
    }

    /// No `follow` before the next `settle` (the solids changed between steps).
    pub fn forget_region(&mut self) {
        self.region.clear();
    }

    /// Places the excess `e` (> 0: liquid to add; < 0: liquid to take) taken out of cell
    /// `from` in the rings of cells around it, nearest first. False when the rings ran
    /// out, every cell met, before all of it was placed.
    fn place(&mut self, g: &Grid, from: usize, e: f64, liquid: &mut [f64], solid: &[f64]) -> bool {
        self.search = self.search.wrapping_add(1);
        if self.search == 0 {
            self.visited.fill(0);
            self.search = 1;
        }
        let search = self.search;
        // What a cell can take: its room for an excess, its liquid for a deficit.
        let capacity = |liquid: &[f64], c: usize| {
            if e > 0.0 {
                (1.0 - solid[c] - liquid[c]).max(0.0)
            } else {
                liquid[c].max(0.0)
            }
        };
        let mut rest = e.abs();
        self.visited[from] = search;
        self.ring.clear();
        self.ring.push(from);
        while rest > SLACK && !self.ring.is_empty() {
            self.next_ring.clear();
            for &c in &self.ring {
                for nb in face_neighbours(g, c) {
                    if self.visited[nb] != search {
                        self.visited[nb] = search;
                        self.next_ring.push(nb);
                    }
                }
            }
            let total: f64 = self.next_ring.iter().map(|&c| capacity(liquid, c)).sum();
            // The whole ring takes its share in proportion to what each cell can take, or
            // fills up and the rest goes on to the next ring.
            let fraction = if total > rest { rest / total } else { 1.0 };
            for &c in &self.next_ring {
                let take = fraction * capacity(liquid, c);
                if take > 0.0 {
                    liquid[c] += e.signum() * take;
                    self.touched.push(c);
                }
            }
            rest -= fraction * total;
            if fraction < 1.0 {
                rest = 0.0;
            }
            std::mem::swap(&mut self.ring, &mut self.next_ring);
        }
        // What is left is round-off (or, in a box the solids and the liquid overfill, what
        // found no room anywhere): it stays where it was.
        liquid[from] += e.signum() * rest;
        rest <= SLACK
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_a_box_full_of_liquid_an_excess_goes_where_there_is_room_and_the_rest_stays() {
        // 16² cells of liquid, no solid: two cells overfull by 1e-11, one elsewhere with
        // 1e-11 of room. The first excess fills that room; the second finds none anywhere
        // and stays in its cell. No liquid is created or destroyed.
        let g = Grid {
            nx: 16,
            ny: 16,
            h: 0.01,
        };
        let solid = vec![0.0; g.cells()];
        let mut liquid = vec![1.0; g.cells()];
        let (first, second, room) = (g.c(2, 3), g.c(12, 12), g.c(8, 1));
        liquid[first] += 1e-11;
        liquid[second] += 1e-11;
        liquid[room] -= 1e-11;
        let before: f64 = liquid.iter().sum();
        let mut phi = liquid.clone();
        let mut d = Displacement::new(&g);
        d.settle(&g, &mut liquid, &solid, &mut phi, [&[], &[]]);
        let after: f64 = liquid.iter().sum();
        assert!((after - before).abs() < 1e-13, "{before} → {after}");
        assert!(
            (liquid[room] - 1.0).abs() < 1e-15,
            "the room is filled: {}",
            liquid[room]
        );
        let over: Vec<usize> = (0..g.cells())
            .filter(|&c| liquid[c] > 1.0 + 1e-13)
            .collect();
        assert_eq!(over.len(), 1, "one excess placed, one left: {over:?}");
        assert!((liquid[over[0]] - 1.0 - 1e-11).abs() < 1e-15);
    }
}
