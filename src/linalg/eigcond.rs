//! The condition number of a computed eigenvalue (cf. LAPACK DTRSNA, JOB = 'E', and the
//! reciprocal RCONDE of DGEEVX).
//!
//! # Purpose
//! For a real n × n matrix `A` and a computed eigenvalue `λ` of it, the condition number
//! `κ(λ) = ‖x‖‖y‖/|yᴴx|` (x, y the right and left eigenvectors): a backward error E in `A`
//! moves a simple eigenvalue by at most about `κ(λ)‖E‖`, so a backward-stable eigenvalue
//! computation has the first-order error bound `p(n)·ε·‖A‖·κ(λ)` (LAPACK's EERRBD =
//! EPS·ANORM/RCONDE, with p(n) = 1 there).
//!
//! # Method
//! The computed `λ` is an exact eigenvalue of `A + E` with `‖E‖ ≈ ε‖A‖`, so `A − λI` has one
//! singular value at the rounding level, and its singular vectors are the right (`v`) and
//! left (`u`) eigenvectors to first order: `κ(λ) = 1/|uᴴv|` from the complex SVD of
//! `A − λI`. (DTRSNA reorders the Schur form instead; the SVD needs no Schur vectors and
//! handles a complex λ of a real matrix directly.)
//!
//! # References
//! - G. W. Stewart, J.-G. Sun, *Matrix Perturbation Theory*, Academic Press 1990, §IV.2
//!   (simple eigenvalues, the condition 1/|yᴴx|).
//! - E. Anderson et al., *LAPACK Users' Guide*, 3rd ed., SIAM 1999, §4.8 (error bounds of
//!   the nonsymmetric eigenproblem).
//!
//! # Numerical aspects
//! One complex n × n SVD, O(n³) flops (about four times a real one), so it is meant for the
//! few eigenvalues whose position a decision depends on. For a (nearly) defective eigenvalue
//! κ is huge (≈ 1/√ε for a computed Jordan block of two) and the first-order bound no longer
//! holds: its error is about `√ε‖A‖`, which is how callers cap it.
//!
//! # Errors
//! None: a non-finite matrix gives `κ = ∞`.

use crate::linalg::Mat;
use nalgebra::{Complex, DMatrix};

/// κ(λ) = 1/|yᴴx| for a computed eigenvalue `lambda` of `a` (module docs); `∞` when the
/// singular vectors are orthogonal to working precision (a defective eigenvalue) or `a` is
/// not finite.
pub fn eigenvalue_condition(a: &Mat, lambda: Complex<f64>) -> f64 {
    let n = a.nrows();
    if n == 0 {
        return 1.0;
    }
    if a.iter().any(|v| !v.is_finite()) || !(lambda.re.is_finite() && lambda.im.is_finite()) {
        return f64::INFINITY;
    }
    let mut m: DMatrix<Complex<f64>> = a.map(|v| Complex::new(v, 0.0));
    for i in 0..n {
        m[(i, i)] -= lambda;
    }
    let svd = m.svd(true, true);
    let (Some(u), Some(vt)) = (&svd.u, &svd.v_t) else { return f64::INFINITY };
    let k = svd.singular_values.imin();
    // yᴴx with y = u_k (left) and x = v_k = conj(row k of Vᴴ) (right), both of unit length.
    let yx: Complex<f64> = (0..n).map(|i| u[(i, k)].conj() * vt[(k, i)].conj()).sum();
    let c = yx.norm();
    if c > 0.0 {
        1.0 / c
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn condition_of_a_triangular_matrix_is_the_textbook_value() {
        // A = [1 t; 0 2]: for λ = 1, x = [1; 0] and y = [1; −t]/√(1 + t²), so
        // κ = √(1 + t²) (Stewart & Sun IV.2); for λ = 2 the same by symmetry.
        for t in [0.0, 1.0, 1e3, 1e6] {
            let a = Mat::from_row_slice(2, 2, &[1.0, t, 0.0, 2.0]);
            let want = (1.0 + t * t).sqrt();
            for l in [1.0, 2.0] {
                let k = eigenvalue_condition(&a, Complex::new(l, 0.0));
                assert!((k - want).abs() <= 1e-9 * want, "t = {t}, λ = {l}: κ = {k}, want {want}");
            }
        }
    }

    #[test]
    fn condition_of_a_complex_pair_of_a_normal_matrix_is_one() {
        // A rotation-like normal matrix [a b; −b a] has orthonormal eigenvectors: κ = 1.
        let a = Mat::from_row_slice(2, 2, &[-0.5, 3.0, -3.0, -0.5]);
        let k = eigenvalue_condition(&a, Complex::new(-0.5, 3.0));
        assert!((k - 1.0).abs() <= 1e-12, "{k}");
    }

    #[test]
    fn a_jordan_block_is_ill_conditioned() {
        // [0 1; 0 0]: x = e1, y = e2, yᴴx = 0 exactly; the computed κ is at least 1/√ε.
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert!(eigenvalue_condition(&a, Complex::new(0.0, 0.0)) >= 1e7);
    }
}
