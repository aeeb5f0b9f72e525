//! The multigrid-preconditioned CG of `fluid::pressure` against a direct sparse solve
//! (faer's sparse Cholesky) of the same variable-coefficient 5-point operator, on small
//! grids with a 1000:1 density jump (a liquid pool and a drop under a gas).

use faer::prelude::*;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use sieveflow::fluid::pressure::Pressure;

const LIQUID: f64 = 1000.0;
const GAS: f64 = 1.0;

/// Cell densities, row-major (j * nx + i): a liquid pool over the bottom third, a liquid
/// column against the west wall up to two thirds, and a liquid drop in the gas.
fn density(nx: usize, ny: usize) -> Vec<f64> {
    let mut rho = vec![GAS; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = ((i as f64 + 0.5) / nx as f64, (j as f64 + 0.5) / ny as f64);
            let pool = y < 1.0 / 3.0 || (x < 0.25 && y < 2.0 / 3.0);
            let drop = (x - 0.7).powi(2) + (y - 0.7).powi(2) < 0.15f64.powi(2);
            if pool || drop {
                rho[j * nx + i] = LIQUID;
            }
        }
    }
    rho
}

/// A right-hand side with content at every scale and a nonzero mean (the solver removes
/// the mean itself: a closed box's compatibility condition).
fn rhs(nx: usize, ny: usize) -> Vec<f64> {
    (0..nx * ny)
        .map(|k| {
            let (i, j) = ((k % nx) as f64, (k / nx) as f64);
            ((k * 7919) % 101) as f64 - 40.0 + 30.0 * (0.7 * i).sin() * (0.3 * j).cos()
        })
        .collect()
}

/// The operator the solver holds, as triplets (row, col, value) over cells c = j nx + i:
/// (A p)_c = Σ_f a_f (p_c − p_nb), the face coefficients read back from the solver
/// (`x_face_row`, `y_face_row`, the ones its velocity correction uses) and checked against
/// a_f = 2 / (ρ_c + ρ_nb).
fn operator(p: &Pressure, rho: &[f64], nx: usize, ny: usize) -> Vec<(usize, usize, f64)> {
    let mut t = Vec::new();
    let face = |t: &mut Vec<(usize, usize, f64)>, a: usize, b: usize, coef: f64| {
        let expected = 2.0 / (rho[a] + rho[b]);
        assert!(
            (coef - expected).abs() <= 1e-15 * expected,
            "face {a}-{b}: {coef} ≠ {expected}"
        );
        t.extend([(a, a, coef), (b, b, coef), (a, b, -coef), (b, a, -coef)]);
    };
    for j in 0..ny {
        let row = p.x_face_row(j);
        assert_eq!(row.len(), nx - 1);
        for (i, &a) in row.iter().enumerate() {
            face(&mut t, j * nx + i, j * nx + i + 1, a);
        }
    }
    for j in 1..ny {
        let row = p.y_face_row(j);
        assert_eq!(row.len(), nx);
        for (i, &a) in row.iter().enumerate() {
            face(&mut t, (j - 1) * nx + i, j * nx + i, a);
        }
    }
    t
}

fn mat_vec(t: &[(usize, usize, f64)], x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    for &(r, c, v) in t {
        y[r] += v * x[c];
    }
    y
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn remove_mean(x: &mut [f64]) {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter_mut().for_each(|v| *v -= mean);
}

/// Direct solve of A x = b (b of zero mean). A is singular (closed box: the constants are
/// its null space), so cell 0 is pinned (x_0 = 0: its row and column removed), which
/// leaves a symmetric positive definite matrix for a sparse Cholesky; b having zero mean,
/// the dropped equation holds too. The mean is removed afterwards, as for the CG result
/// (the CG solves on the mean-zero range of A, its constant mode left arbitrary).
fn direct(t: &[(usize, usize, f64)], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let reduced: Vec<Triplet<usize, usize, f64>> = t
        .iter()
        .filter(|&&(r, c, _)| r > 0 && c > 0)
        .map(|&(r, c, v)| Triplet::new(r - 1, c - 1, v))
        .collect();
    // Duplicate (row, col) entries are summed.
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n - 1, n - 1, &reduced)
        .expect("triplets");
    let llt = a
        .sp_cholesky(Side::Lower)
        .expect("SPD once one cell is pinned");
    let solve = |r: &[f64]| {
        let mut x = Mat::<f64>::from_fn(n - 1, 1, |k, _| r[k + 1]);
        llt.solve_in_place(x.as_mut());
        std::iter::once(0.0)
            .chain((0..n - 1).map(|k| x[(k, 0)]))
            .collect::<Vec<f64>>()
    };
    let mut out = solve(b);
    // One step of iterative refinement: Cholesky's rounding leaves a relative residual
    // near ε κ (1e-11 on 32×24, above the CG's); one correction brings it below 1e-12
    // (about the rounding of evaluating b − A x itself), so that the comparison measures
    // the CG's error rather than the reference's.
    let ax = mat_vec(t, &out);
    let r: Vec<f64> = b.iter().zip(&ax).map(|(b, a)| b - a).collect();
    out.iter_mut().zip(solve(&r)).for_each(|(x, d)| *x += d);
    remove_mean(&mut out);
    out
}

/// κ = λ_max / λ_2 of A on the mean-zero subspace (λ_1 = 0 the constant mode), from the
/// dense eigenvalues (the grids are small).
fn condition(t: &[(usize, usize, f64)], n: usize) -> f64 {
    let mut dense = Mat::<f64>::zeros(n, n);
    for &(r, c, v) in t {
        dense[(r, c)] += v;
    }
    let eig = dense
        .self_adjoint_eigenvalues(Side::Lower)
        .expect("eigenvalues");
    let scale = eig[n - 1];
    assert!(
        eig[0].abs() < 1e-12 * scale,
        "λ_1 = {} not the null mode",
        eig[0]
    );
    assert!(
        eig[1] > 1e-12 * scale,
        "λ_2 = {}: a disconnected cell",
        eig[1]
    );
    eig[n - 1] / eig[1]
}

/// The CG's relative residual tolerance in this test (the simulator's default is looser).
const TOLERANCE: f64 = 1e-12;

fn compare(nx: usize, ny: usize) {
    let n = nx * ny;
    let rho = density(nx, ny);
    let mut solver = Pressure::new(nx, ny, TOLERANCE);
    solver.set_coefficients(&rho);
    solver.update_hierarchy();
    let t = operator(&solver, &rho, nx, ny);

    let mut b = rhs(nx, ny);
    let mut x_cg = vec![0.0; n];
    let iterations = solver.solve(&b, &mut x_cg);
    remove_mean(&mut b);
    remove_mean(&mut x_cg);
    let x_direct = direct(&t, &b);

    let norm_b = norm(&b);
    let residual = |x: &[f64]| {
        let ax = mat_vec(&t, x);
        norm(&b.iter().zip(&ax).map(|(b, a)| b - a).collect::<Vec<_>>()) / norm_b
    };
    let (r_cg, r_direct) = (residual(&x_cg), residual(&x_direct));
    let kappa = condition(&t, n);
    let diff: Vec<f64> = x_cg.iter().zip(&x_direct).map(|(a, b)| a - b).collect();
    let error = norm(&diff) / norm(&x_direct);
    eprintln!(
        "{nx}×{ny}: {iterations} CG iterations, CG residual {:.2e} (reported {:.2e}), \
         direct residual {r_direct:.2e}, κ = {kappa:.2e}, ‖x_cg − x_direct‖/‖x_direct‖ = {error:.2e}",
        r_cg, solver.last_residual
    );

    assert!(
        iterations > 0 && iterations < 200,
        "{iterations} CG iterations"
    );
    assert!(
        solver.last_residual <= TOLERANCE,
        "reported residual {:.2e}",
        solver.last_residual
    );
    // The residual CG tracks is updated recursively; the true one b − A x may drift from
    // it by rounding (measured: 7.4e-13 against 7.4e-13 reported on 8×8, 9.8e-14 against
    // 3.3e-14 on 16×16), so it is held to twice the tolerance.
    assert!(r_cg <= 2.0 * TOLERANCE, "true CG residual {r_cg:.2e}");
    // The bound: for x, x* of zero mean, A (x − x*) = −r, so ‖x − x*‖ ≤ ‖r‖ / λ_2, and
    // ‖x*‖ ≥ ‖b‖ / λ_max: ‖x − x*‖ / ‖x*‖ ≤ κ ‖r‖ / ‖b‖ (error ≤ cond × residual). Both
    // solutions carry such an error against the exact one (the direct solve its rounding,
    // measured by its own residual), hence the sum; 1.01 for the rounding of the norms.
    let bound = 1.01 * kappa * (r_cg + r_direct);
    assert!(
        error <= bound,
        "{nx}×{ny}: CG differs from the direct solve by {error:.2e} > κ (r_cg + r_direct) = {bound:.2e}"
    );
    // The same bound stated from the tolerance alone (what a caller of the solver knows).
    assert!(
        error <= kappa * (2.0 * TOLERANCE + r_direct),
        "{nx}×{ny}: {error:.2e} above κ × tolerance"
    );
}

#[test]
fn mgpcg_matches_a_direct_solve_8x8() {
    compare(8, 8);
}

#[test]
fn mgpcg_matches_a_direct_solve_16x16() {
    compare(16, 16);
}

#[test]
fn mgpcg_matches_a_direct_solve_32x24() {
    compare(32, 24);
}
