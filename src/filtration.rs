//! What the filter does (docs/method.md, "Filtration"): which particles it holds, which
//! pass, its grade efficiency, the liquid flux through it and the pressure drop across it.
//!
//! - **Passed:** a particle whose centre has once gone beyond the body's downstream face
//!   (or the filter plane, if that lies further downstream). It is judged at the outlet,
//!   not at the inlet plane: a particle wedged in a gap of the first column has its centre
//!   past the inlet face while the filter holds it.
//! - **Captured:** a moving particle, not passed, that touches a trapping particle directly
//!   or through a chain of touching moving particles: the cake. Two disks touch when their
//!   gap is at most [`TOUCH`] of the smaller diameter (both contact models hold contacts
//!   at small overlaps or gaps).

use crate::fluid::Fluid;
use crate::particles::Particles;
use crate::scene::{Filter, Kind};
use crate::summary::{Beyond, Cake, D50Bound, Displacement, FiltrationFrame, GradeBin, LeftBySide};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Largest gap between two disks counted as contact, as a fraction of the smaller diameter.
pub const TOUCH: f64 = 0.05;

/// The filter and the one thing it must remember between frames: who has passed.
#[derive(Serialize, Deserialize)]
pub struct Tracker {
    filter: Filter,
    /// By particle id.
    passed: Vec<bool>,
}

impl Tracker {
    /// The filter of a run whose case file holds `particles` disks (ids 0 to n − 1).
    pub fn new(filter: Filter, particles: usize) -> Self {
        Tracker {
            filter,
            passed: vec![false; particles],
        }
    }

    /// Particle `id` entered the run (ids are given in order).
    pub fn admitted(&mut self, id: usize) {
        if self.passed.len() <= id {
            self.passed.resize(id + 1, false);
        }
    }

    pub fn filter(&self) -> &Filter {
        &self.filter
    }

    /// Where a centre counts as passed [m].
    fn pass_x(&self) -> f64 {
        self.filter.x.max(self.filter.outlet_x)
    }

    /// Marks the moving particles now beyond the outlet (every step, before particles that
    /// left the box are removed).
    pub fn observe(&mut self, particles: &Particles) {
        let pass_x = self.pass_x();
        for (p, x) in particles.all_props().iter().zip(particles.positions()) {
            if p.kind == Kind::Moving && x[0] > pass_x {
                if let Some(passed) = self.passed.get_mut(p.id) {
                    *passed = true;
                }
            }
        }
    }

    fn has_passed(&self, id: usize) -> bool {
        self.passed.get(id).copied().unwrap_or(false)
    }

    /// The filter now. `skipped`: the feeds' particles that found no place.
    pub fn frame(
        &self,
        particles: Option<&Particles>,
        fluid: Option<&Fluid>,
        skipped: u64,
    ) -> FiltrationFrame {
        let empty = Particles::default();
        let store = particles.unwrap_or(&empty);
        let in_cake = cake_members(store);
        let edges = &self.filter.bin_edges;
        let mut bins: Vec<GradeBin> = edges
            .windows(2)
            .map(|e| GradeBin {
                d_min: e[0],
                d_max: e[1],
                reached: 0,
                captured: 0,
                efficiency: None,
            })
            .collect();
        let bin_of = |d: f64| {
            let k = edges.partition_point(|&e| e <= d);
            match k {
                0 => None,
                k if k < edges.len() => Some(k - 1),
                _ => (d == edges[edges.len() - 1]).then_some(edges.len() - 2),
            }
        };
        let (mut fed, mut captured, mut passed) = (0, 0, 0);
        let mut left = LeftBySide::default();
        let mut cake = Cake {
            count: 0,
            solid_area: 0.0,
            extent: 0.0,
        };
        for r in store
            .records()
            .iter()
            .filter(|r| r.props.kind == Kind::Moving)
        {
            fed += 1;
            left.add(r.left_through);
            if self.has_passed(r.props.id) {
                passed += 1;
                if let Some(k) = bin_of(r.props.diameter) {
                    bins[k].reached += 1;
                }
            }
        }
        let mut in_box = 0;
        for (slot, (p, x)) in store.all_props().iter().zip(store.positions()).enumerate() {
            if p.kind != Kind::Moving {
                continue;
            }
            in_box += 1;
            if in_cake[slot] && !self.has_passed(p.id) {
                captured += 1;
                cake.count += 1;
                cake.solid_area += 0.25 * PI * p.diameter * p.diameter;
                cake.extent = cake.extent.max(self.filter.x - (x[0] - p.radius));
                if let Some(k) = bin_of(p.diameter) {
                    bins[k].reached += 1;
                    bins[k].captured += 1;
                }
            }
        }
        for b in &mut bins {
            b.efficiency = (b.reached > 0).then(|| b.captured as f64 / b.reached as f64);
        }
        let trapping_displacement = trapping_displacement(store);
        FiltrationFrame {
            fed,
            skipped,
            in_box,
            captured,
            passed,
            left,
            capture_efficiency: (captured + passed > 0)
                .then(|| captured as f64 / (captured + passed) as f64),
            d50: d50(&bins),
            d50_bound: d50_bound(&bins),
            grade_efficiency: bins,
            liquid_flux: fluid.map(|f| liquid_flux(f, self.filter.x)),
            pressure_drop: fluid.and_then(|f| self.pressure_drop(f)),
            cake,
            trapping_displacement,
        }
    }

    /// Mean piezometric pressure in the band upstream of the inlet face minus that in the
    /// band downstream of the outlet face, over the liquid cells (φ > ½) free of solids.
    fn pressure_drop(&self, fluid: &Fluid) -> Option<f64> {
        let f = &self.filter;
        let up = band_mean(fluid, f.inlet_x - f.band, f.inlet_x)?;
        let down = band_mean(fluid, f.outlet_x, f.outlet_x + f.band)?;
        Some(up - down)
    }
}

/// Slots of the moving particles in the cake: a breadth-first walk from every trapping
/// particle through touching disks, with the disks binned in square buckets one largest
/// diameter wide (so every touching pair lies in neighbouring buckets).
fn cake_members(store: &Particles) -> Vec<bool> {
    let n = store.len();
    let mut member = vec![false; n];
    if n == 0 {
        return member;
    }
    let props = store.all_props();
    let pos = store.positions();
    let reach = props.iter().map(|p| p.diameter).fold(0.0, f64::max) * (1.0 + TOUCH);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for x in pos {
        for a in 0..2 {
            lo[a] = lo[a].min(x[a]);
            hi[a] = hi[a].max(x[a]);
        }
    }
    let dims = [0, 1].map(|a| (((hi[a] - lo[a]) / reach) as usize + 1).min(4096));
    let bucket = |x: &[f64; 2]| {
        let b = [0, 1].map(|a| (((x[a] - lo[a]) / reach) as usize).min(dims[a] - 1));
        (b[0], b[1])
    };
    // Counting sort of the slots by bucket.
    let mut start = vec![0usize; dims[0] * dims[1] + 1];
    for x in pos {
        let (i, j) = bucket(x);
        start[j * dims[0] + i + 1] += 1;
    }
    for k in 1..start.len() {
        start[k] += start[k - 1];
    }
    let mut fill = start.clone();
    let mut sorted = vec![0usize; n];
    for (slot, x) in pos.iter().enumerate() {
        let (i, j) = bucket(x);
        let b = j * dims[0] + i;
        sorted[fill[b]] = slot;
        fill[b] += 1;
    }
    let mut queue: Vec<usize> = (0..n)
        .filter(|&s| props[s].kind == Kind::Trapping)
        .collect();
    let mut seen = vec![false; n];
    for &s in &queue {
        seen[s] = true;
    }
    while let Some(s) = queue.pop() {
        let (i, j) = bucket(&pos[s]);
        for bj in j.saturating_sub(1)..=(j + 1).min(dims[1] - 1) {
            for bi in i.saturating_sub(1)..=(i + 1).min(dims[0] - 1) {
                let b = bj * dims[0] + bi;
                for &o in &sorted[start[b]..start[b + 1]] {
                    if seen[o] || props[o].kind != Kind::Moving {
                        continue;
                    }
                    let (p, q) = (&props[s], &props[o]);
                    let gap =
                        (pos[o][0] - pos[s][0]).hypot(pos[o][1] - pos[s][1]) - p.radius - q.radius;
                    if gap <= TOUCH * p.diameter.min(q.diameter) {
                        seen[o] = true;
                        member[o] = true;
                        queue.push(o);
                    }
                }
            }
        }
    }
    member
}

/// (bin centre, efficiency) of the bins that some particles reached.
fn efficiency_points(bins: &[GradeBin]) -> Vec<(f64, f64)> {
    bins.iter()
        .filter_map(|b| b.efficiency.map(|e| (0.5 * (b.d_min + b.d_max), e)))
        .collect()
}

/// Where the grade efficiency first rises through ½, linear between the centres of the
/// bins that some particles reached (the first such bin's centre if it holds exactly ½).
fn d50(bins: &[GradeBin]) -> Option<f64> {
    let points = efficiency_points(bins);
    if let Some(&(d, 0.5)) = points.first() {
        return Some(d);
    }
    points.windows(2).find_map(|w| {
        let ((d0, e0), (d1, e1)) = (w[0], w[1]);
        (e0 < 0.5 && e1 >= 0.5).then(|| d0 + (d1 - d0) * (0.5 - e0) / (e1 - e0))
    })
}

/// The side d50 lies on when [`d50`] finds no rise through ½: with the first reached
/// bin above ½ it is below that bin's centre; otherwise every reached bin is under ½ (a
/// bin at or above ½ after one under it would be a rise) and it is above the last centre.
fn d50_bound(bins: &[GradeBin]) -> Option<D50Bound> {
    if d50(bins).is_some() {
        return None;
    }
    let points = efficiency_points(bins);
    let (&(first, e_first), &(last, _)) = (points.first()?, points.last()?);
    Some(if e_first > 0.5 {
        D50Bound {
            relation: Beyond::Below,
            diameter: first,
        }
    } else {
        D50Bound {
            relation: Beyond::Above,
            diameter: last,
        }
    })
}

fn trapping_displacement(store: &Particles) -> Displacement {
    let (mut sum, mut max, mut n) = (0.0, 0.0_f64, 0);
    for (p, x) in store.all_props().iter().zip(store.positions()) {
        if let Some(a) = p.anchor() {
            let r = (x[0] - a[0]).hypot(x[1] - a[1]);
            sum += r;
            max = max.max(r);
            n += 1;
        }
    }
    Displacement {
        mean: if n > 0 { sum / n as f64 } else { 0.0 },
        max,
    }
}

/// Liquid crossing the x-face nearest `x`, Σ_j u φ_upwind (1 − α_face) h.
fn liquid_flux(fluid: &Fluid, x: f64) -> f64 {
    let g = fluid.grid();
    let i = ((x / g.h).round() as usize).clamp(1, g.nx - 1);
    let (u, phi, alpha) = (
        fluid.u_faces(),
        fluid.liquid_fraction(),
        fluid.solid_fraction(),
    );
    let mut q = 0.0;
    for j in 0..g.ny {
        let (west, east) = (g.c(i - 1, j), g.c(i, j));
        let uf = u[g.u(i, j)];
        let upwind = if uf >= 0.0 { west } else { east };
        let open = 1.0 - 0.5 * (alpha[west] + alpha[east]);
        q += uf * phi[upwind] * open * g.h;
    }
    q
}

/// Mean of p − ρ_l g·x over the liquid cells (φ > ½, no solid) with centres in [x0, x1).
fn band_mean(fluid: &Fluid, x0: f64, x1: f64) -> Option<f64> {
    let g = fluid.grid();
    let (p, phi, alpha) = (
        fluid.pressure(),
        fluid.liquid_fraction(),
        fluid.solid_fraction(),
    );
    let (rho, gravity) = (fluid.rho_liquid, fluid.gravity());
    let (mut sum, mut n) = (0.0, 0usize);
    for j in 0..g.ny {
        let y = (j as f64 + 0.5) * g.h;
        for i in 0..g.nx {
            let x = (i as f64 + 0.5) * g.h;
            let c = g.c(i, j);
            if x >= x0 && x < x1 && phi[c] > 0.5 && alpha[c] == 0.0 {
                sum += p[c] - rho * (gravity[0] * x + gravity[1] * y);
                n += 1;
            }
        }
    }
    (n > 0).then(|| sum / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bins 2–4, 4–6, 6–8 mm with (reached, captured) each.
    fn bins(counts: [(usize, usize); 3]) -> Vec<GradeBin> {
        counts
            .iter()
            .enumerate()
            .map(|(k, &(reached, captured))| GradeBin {
                d_min: 0.002 * (k + 1) as f64,
                d_max: 0.002 * (k + 2) as f64,
                reached,
                captured,
                efficiency: (reached > 0).then(|| captured as f64 / reached as f64),
            })
            .collect()
    }

    #[test]
    fn d50_is_interpolated_between_centres_or_bounded_by_the_sizes_that_reached() {
        // 0.25 at 3 mm, 0.75 at 5 mm: ½ halfway, at 4 mm; no bound.
        let rising = bins([(4, 1), (4, 3), (0, 0)]);
        assert!((d50(&rising).unwrap() - 0.004).abs() < 1e-15);
        assert_eq!(d50_bound(&rising), None);
        // Every size that reached held more than half the time: below the first centre.
        let all_held = bins([(0, 0), (4, 3), (2, 2)]);
        assert_eq!(d50(&all_held), None);
        assert_eq!(
            d50_bound(&all_held),
            Some(D50Bound {
                relation: Beyond::Below,
                diameter: 0.005
            })
        );
        // Every size passed more than half the time: above the last centre.
        let all_passed = bins([(4, 0), (4, 1), (0, 0)]);
        assert_eq!(d50(&all_passed), None);
        assert_eq!(
            d50_bound(&all_passed),
            Some(D50Bound {
                relation: Beyond::Above,
                diameter: 0.005
            })
        );
        // Nothing reached: neither.
        let none = bins([(0, 0); 3]);
        assert_eq!((d50(&none), d50_bound(&none)), (None, None));
    }
}
