//! The initial liquid: φ of every cell from a union of boxes, exact (no sampling).

use super::grid::Grid;
use crate::scene::Rect;

/// φ of every cell of `g`: the area of the union of `boxes` in the cell over h².
pub fn liquid_fraction(g: &Grid, boxes: &[Rect]) -> Vec<f64> {
    let mut phi = vec![0.0; g.cells()];
    let boxes: Vec<_> = boxes.iter().map(|b| (b.min, b.max)).collect();
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let h = g.h;
    for j in 0..g.ny {
        for i in 0..g.nx {
            let (x0, y0) = (i as f64 * h, j as f64 * h);
            let a = union_area_in(&boxes, x0, x0 + h, y0, y0 + h, &mut xs, &mut ys);
            phi[g.c(i, j)] = (a / (h * h)).clamp(0.0, 1.0);
        }
    }
    phi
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
