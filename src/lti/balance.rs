//! Diagonal balancing of state coordinates and of matrices by powers of 2 (cf. SLICOT TB01ID,
//! LAPACK DGEBAL): exact in floating point, so a balanced system is the same data in other
//! coordinates.

use crate::linalg::Mat;
use crate::lti::StateSpace;

/// The same transfer function in balanced state coordinates `x = D x̃` (cf. SLICOT TB01ID
/// with MAXRED = 0 and no permutations): `D⁻¹AD`, `D⁻¹B`, `CD` with `D` diagonal of powers of
/// 2 chosen by the Parlett–Reinsch sweeps of LAPACK DGEBAL, balancing the off-diagonal
/// 1-norm of column i of `[A; C]` against that of row i of `[A B]` (stop when a sweep
/// reduces no sum by 5 %). Exact in floating point, so the result is the given data in
/// other coordinates. The design flow also balances its generalized plants with it, which
/// keeps the canonical-form blocks' large coefficients from inflating the Hamiltonians of
/// the γ-test.
pub fn balance_states(sys: &StateSpace) -> StateSpace {
    let n = sys.nstates();
    let (mut a, mut b, mut c) = (sys.a.clone(), sys.b.clone(), sys.c.clone());
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let col: f64 = (0..n).filter(|&k| k != i).map(|k| a[(k, i)].abs()).sum::<f64>()
                + c.column(i).abs().sum();
            let row: f64 = (0..n).filter(|&k| k != i).map(|k| a[(i, k)].abs()).sum::<f64>()
                + b.row(i).abs().sum();
            let Some(f) = radix_factor(col, row) else { continue };
            changed = true;
            a.column_mut(i).scale_mut(f);
            c.column_mut(i).scale_mut(f);
            a.row_mut(i).scale_mut(1.0 / f);
            b.row_mut(i).scale_mut(1.0 / f);
        }
        if !changed {
            break;
        }
    }
    StateSpace { a, b, c, d: sys.d.clone(), time: sys.time }
}

/// Diagonal similarity balancing `H ← D⁻¹ H D` of a square matrix in place (LAPACK DGEBAL
/// with JOB = 'S', radix 2, no permutations): the eigenvalues are unchanged exactly.
pub(crate) fn balance_matrix(h: &mut Mat) {
    let n = h.nrows();
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let col: f64 = (0..n).filter(|&k| k != i).map(|k| h[(k, i)].abs()).sum();
            let row: f64 = (0..n).filter(|&k| k != i).map(|k| h[(i, k)].abs()).sum();
            let Some(f) = radix_factor(col, row) else { continue };
            changed = true;
            h.column_mut(i).scale_mut(f);
            h.row_mut(i).scale_mut(1.0 / f);
        }
        if !changed {
            break;
        }
    }
}

/// DGEBAL's step for one index: the power of 2 `f` that brings `col·f` and `row/f` within a
/// factor 2 of each other, if it reduces `col + row` by at least 5 % (and keeps within the
/// exponent range); `None` when nothing is to be done.
fn radix_factor(col: f64, row: f64) -> Option<f64> {
    if col == 0.0 || row == 0.0 || !col.is_finite() || !row.is_finite() {
        return None;
    }
    let (mut cc, mut rr, mut f) = (col, row, 1.0_f64);
    while cc < rr / 2.0 && f < 2f64.powi(300) {
        cc *= 2.0;
        rr /= 2.0;
        f *= 2.0;
    }
    while cc >= rr * 2.0 && f > 2f64.powi(-300) {
        cc /= 2.0;
        rr *= 2.0;
        f /= 2.0;
    }
    (cc + rr < 0.95 * (col + row)).then_some(f)
}
