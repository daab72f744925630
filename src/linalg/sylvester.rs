//! Sylvester equation `A X + X B = C` by the Bartels–Stewart method (cf. SLICOT SB04MD,
//! LAPACK DTRSYL).
//!
//! # Purpose
//! Solves `A X + X B = C` for X (m × n), with A (m × m), B (n × n) and C (m × n) real.
//! A unique solution exists if and only if A and −B have no eigenvalue in common.
//!
//! # Method
//! 1. Real Schur forms `A = Qa Ta Qaᵀ`, `B = Qb Tb Qbᵀ` ([`real_schur`]).
//! 2. `F = Qaᵀ C Qb`; the equation becomes `Ta Y + Y Tb = F` with `X = Qa Y Qbᵀ`.
//! 3. Back substitution over the 1 × 1 and 2 × 2 diagonal blocks of Ta (bottom to top) and
//!    Tb (left to right): each block `Y_kl` solves a Sylvester equation of order ≤ 2,
//!    `Ta_kk Y_kl + Y_kl Tb_ll = F_kl − Σ_{i>k} Ta_ki Y_il − Σ_{j<l} Y_kj Tb_jl`, written as
//!    a Kronecker system of order ≤ 4 and solved by Gaussian elimination with complete
//!    pivoting (cf. LAPACK DLASY2).
//!
//! # References
//! - R. H. Bartels, G. W. Stewart, "Algorithm 432: Solution of the matrix equation
//!   AX + XB = C", Comm. ACM 15(9), 1972, pp. 820–826.
//! - G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed., 2013, section 7.6.3.
//!
//! # Numerical aspects
//! About 10(m³ + n³) flops for the Schur forms plus (m²n + mn²) for the substitution;
//! backward stable in the sense of Higham (*Accuracy and Stability of Numerical Algorithms*,
//! 2nd ed., section 16.2). The conditioning figure is the separation `sep(A, −B)`, estimated
//! here by the smallest pivot of the small Kronecker systems (an upper bound on the true
//! separation); it is reported when it is too small for a unique solution.
//!
//! # Errors
//! [`SylvesterError::CommonEigenvalues`] when a pivot falls below `10 (m + n) ε ·
//! max(‖A‖_F, ‖B‖_F)`: A and −B then share an eigenvalue to working precision.

use crate::linalg::schur::{real_schur, SchurError};
use crate::linalg::{Mat, EPS};

/// Errors of the Sylvester solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SylvesterError {
    /// The operands do not fit together.
    #[error("Sylvester equation AX + XB = C: {what}: expected {expected}, found {found}")]
    Dimension {
        /// Which operand.
        what: &'static str,
        /// The expected shape.
        expected: String,
        /// The shape found.
        found: String,
    },
    /// A and −B have (to working precision) an eigenvalue in common: the solution is not
    /// unique.
    #[error(
        "Sylvester equation AX + XB = C: A and −B share an eigenvalue (separation estimate \
         {separation:.3e} ≤ threshold {threshold:.3e})"
    )]
    CommonEigenvalues {
        /// Estimate of sep(A, −B) (smallest pivot of the block systems).
        separation: f64,
        /// The threshold it fell below, 10 (m + n) ε max(‖A‖_F, ‖B‖_F).
        threshold: f64,
    },
    /// The Schur form of A or B could not be computed.
    #[error("Sylvester equation AX + XB = C: {0}")]
    Schur(#[from] SchurError),
}

/// Solves `A X + X B = C` (A m × m, B n × n, C m × n) by Bartels–Stewart; cf. SB04MD.
///
/// See the module documentation for the method, references and numerical aspects.
pub fn sylvester(a: &Mat, b: &Mat, c: &Mat) -> Result<Mat, SylvesterError> {
    let (m, n) = (a.nrows(), b.nrows());
    check_shape("A", a, m, m)?;
    check_shape("B", b, n, n)?;
    check_shape("C", c, m, n)?;
    if m == 0 || n == 0 {
        return Ok(Mat::zeros(m, n));
    }
    let sa = real_schur(a)?;
    let sb = real_schur(b)?;
    let f = sa.q.transpose() * c * &sb.q;
    let y = sylvester_quasi_triangular(&sa.t, &sb.t, &f)?;
    Ok(&sa.q * y * sb.q.transpose())
}

/// Solves `Ta Y + Y Tb = F` for quasi-upper-triangular Ta (m × m) and Tb (n × n), both in
/// real Schur form (1 × 1 and 2 × 2 diagonal blocks); cf. LAPACK DTRSYL (TRANA = TRANB =
/// 'N', ISGN = 1). Step 3 of [`sylvester`]; used directly where Schur forms are at hand.
pub fn sylvester_quasi_triangular(ta: &Mat, tb: &Mat, f: &Mat) -> Result<Mat, SylvesterError> {
    let (m, n) = (ta.nrows(), tb.nrows());
    check_shape("Ta", ta, m, m)?;
    check_shape("Tb", tb, n, n)?;
    check_shape("F", f, m, n)?;
    let threshold = 10.0 * (m + n) as f64 * EPS * ta.norm().max(tb.norm()).max(f64::MIN_POSITIVE);
    let blocks_a = schur_blocks(ta);
    let blocks_b = schur_blocks(tb);
    let mut y = Mat::zeros(m, n);
    for &(l0, q) in &blocks_b {
        for &(k0, p) in blocks_a.iter().rev() {
            let mut rhs = f.view((k0, l0), (p, q)).clone_owned();
            let k1 = k0 + p;
            if k1 < m {
                rhs -= ta.view((k0, k1), (p, m - k1)) * y.view((k1, l0), (m - k1, q));
            }
            if l0 > 0 {
                rhs -= y.view((k0, 0), (p, l0)) * tb.view((0, l0), (l0, q));
            }
            let akk = ta.view((k0, k0), (p, p)).clone_owned();
            let bll = tb.view((l0, l0), (q, q)).clone_owned();
            let mut kron = [[0.0; 4]; 4];
            // vec(Akk Y + Y Bll) = (I_q ⊗ Akk + Bllᵀ ⊗ I_p) vec(Y), column-major vec.
            for jj in 0..q {
                for ii in 0..p {
                    let row = ii + p * jj;
                    for jc in 0..q {
                        for ic in 0..p {
                            let col = ic + p * jc;
                            let mut v = 0.0;
                            if jc == jj {
                                v += akk[(ii, ic)];
                            }
                            if ic == ii {
                                v += bll[(jc, jj)];
                            }
                            kron[row][col] = v;
                        }
                    }
                }
            }
            let mut r = [0.0; 4];
            for jj in 0..q {
                for ii in 0..p {
                    r[ii + p * jj] = rhs[(ii, jj)];
                }
            }
            let sol = solve_small(&mut kron, &mut r, p * q, threshold).map_err(|separation| {
                SylvesterError::CommonEigenvalues { separation, threshold }
            })?;
            for jj in 0..q {
                for ii in 0..p {
                    y[(k0 + ii, l0 + jj)] = sol[ii + p * jj];
                }
            }
        }
    }
    Ok(y)
}

/// The diagonal blocks of a real Schur form as (start, size), size 1 or 2; a 2 × 2 block
/// starts where the subdiagonal entry is nonzero.
pub(crate) fn schur_blocks(t: &Mat) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut blocks = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            blocks.push((i, 2));
            i += 2;
        } else {
            blocks.push((i, 1));
            i += 1;
        }
    }
    blocks
}

/// Solves the `size` × `size` system (size ≤ 4) by Gaussian elimination with complete
/// pivoting. Fails with the smallest pivot when one falls below `threshold`.
#[allow(clippy::needless_range_loop)] // index form mirrors the elimination formulas
pub(crate) fn solve_small(
    m: &mut [[f64; 4]; 4],
    r: &mut [f64; 4],
    size: usize,
    threshold: f64,
) -> Result<[f64; 4], f64> {
    let mut perm = [0usize, 1, 2, 3];
    for k in 0..size {
        let (mut pi, mut pj, mut best) = (k, k, -1.0);
        for (i, row) in m.iter().enumerate().take(size).skip(k) {
            for (j, v) in row.iter().enumerate().take(size).skip(k) {
                if v.abs() > best {
                    best = v.abs();
                    pi = i;
                    pj = j;
                }
            }
        }
        if best.is_nan() || best <= threshold {
            return Err(best.max(0.0));
        }
        m.swap(k, pi);
        r.swap(k, pi);
        if pj != k {
            for row in m.iter_mut() {
                row.swap(k, pj);
            }
            perm.swap(k, pj);
        }
        for i in k + 1..size {
            let factor = m[i][k] / m[k][k];
            if factor != 0.0 {
                for j in k..size {
                    m[i][j] -= factor * m[k][j];
                }
                r[i] -= factor * r[k];
            }
        }
    }
    let mut z = [0.0; 4];
    for k in (0..size).rev() {
        let mut s = r[k];
        for j in k + 1..size {
            s -= m[k][j] * z[j];
        }
        z[k] = s / m[k][k];
    }
    let mut x = [0.0; 4];
    for k in 0..size {
        x[perm[k]] = z[k];
    }
    Ok(x)
}

fn check_shape(
    what: &'static str,
    m: &Mat,
    rows: usize,
    cols: usize,
) -> Result<(), SylvesterError> {
    if m.shape() != (rows, cols) {
        return Err(SylvesterError::Dimension {
            what,
            expected: format!("{rows} × {cols}"),
            found: format!("{} × {}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    use crate::test_support::SplitMix64 as Rng;

    /// ‖AX + XB − C‖_F / ((‖A‖_F + ‖B‖_F) ‖X‖_F + ‖C‖_F).
    fn residual(a: &Mat, b: &Mat, c: &Mat, x: &Mat) -> f64 {
        (a * x + x * b - c).norm() / ((a.norm() + b.norm()) * x.norm() + c.norm())
    }

    #[test]
    fn random_problems_have_small_residuals() {
        let mut rng = Rng(7);
        for &(m, n) in &[(1, 1), (2, 3), (5, 4), (17, 9), (40, 60), (100, 100)] {
            let a = rng.matrix(m, m);
            let b = rng.matrix(n, n) + Mat::identity(n, n) * 3.0;
            let c = rng.matrix(m, n);
            let x = sylvester(&a, &b, &c).unwrap();
            let res = residual(&a, &b, &c, &x);
            // Backward-stable: a modest multiple of (m + n) ε; acceptance 1e-11.
            assert!(res <= 1e-11 && res <= 100.0 * (m + n) as f64 * EPS, "{m}×{n}: {res:e}");
        }
    }

    #[test]
    fn badly_scaled_problem() {
        let mut rng = Rng(11);
        let n = 30;
        let d = Mat::from_diagonal(&crate::linalg::Vector::from_fn(n, |i, _| {
            10f64.powf(-4.0 + 8.0 * i as f64 / (n - 1) as f64)
        }));
        let a = &d * rng.matrix(n, n) * d.try_inverse().unwrap();
        let b = rng.matrix(20, 20) * 1e3;
        let c = rng.matrix(n, 20);
        let x = sylvester(&a, &b, &c).unwrap();
        let res = residual(&a, &b, &c, &x);
        assert!(res <= 1e-11, "{res:e}");
    }

    #[test]
    fn common_eigenvalue_is_a_typed_error() {
        // A has eigenvalue 1 and −B has eigenvalue 1: AX + XB = C is singular.
        let a = Mat::from_row_slice(2, 2, &[1.0, 2.0, 0.0, 3.0]);
        let b = Mat::from_row_slice(2, 2, &[-1.0, 0.0, 5.0, -7.0]);
        let c = Mat::from_element(2, 2, 1.0);
        let e = sylvester(&a, &b, &c).unwrap_err();
        assert!(matches!(e, SylvesterError::CommonEigenvalues { .. }), "{e}");
        assert!(e.to_string().contains("separation"), "{e}");
    }

    #[test]
    fn dimension_mismatch_is_a_typed_error() {
        let e = sylvester(&Mat::zeros(2, 2), &Mat::zeros(3, 3), &Mat::zeros(3, 2)).unwrap_err();
        assert!(matches!(e, SylvesterError::Dimension { what: "C", .. }), "{e}");
    }
}
