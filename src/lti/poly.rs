//! Real polynomials in descending powers (`p[0] λⁿ + … + p[n]`): evaluation, sum, product,
//! the polynomial of given roots, and the roots by the eigenvalues of the companion matrix.
//! The one place the crate's transfer functions (lti::tf, the weights parser, the
//! identification's q⁻¹ polynomials) do polynomial arithmetic.

use crate::linalg::{Mat, EPS};
use crate::lti::poles::EigenError;
use nalgebra::Complex;

/// `p` without its leading zero coefficients (`[0.0]` for the zero or empty polynomial).
pub fn strip_leading_zeros(p: &[f64]) -> Vec<f64> {
    let first = p.iter().position(|&c| c != 0.0).unwrap_or(p.len().saturating_sub(1));
    if p.is_empty() {
        vec![0.0]
    } else {
        p[first..].to_vec()
    }
}

/// `p(λ)` by Horner's rule (coefficients descending).
pub fn poly_eval(p: &[f64], lambda: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * lambda + c)
}

/// The product of two polynomials (coefficients descending; empty if either is empty).
pub fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// The sum `a + k·b` (coefficients descending, aligned at the constant term).
pub fn poly_add_scaled(a: &[f64], b: &[f64], k: f64) -> Vec<f64> {
    let n = a.len().max(b.len());
    let mut out = vec![0.0; n];
    for (i, x) in a.iter().enumerate() {
        out[n - a.len() + i] += x;
    }
    for (i, y) in b.iter().enumerate() {
        out[n - b.len() + i] += k * y;
    }
    out
}

/// The sum of two polynomials (coefficients descending, aligned at the constant term).
pub fn poly_add(a: &[f64], b: &[f64]) -> Vec<f64> {
    poly_add_scaled(a, b, 1.0)
}

/// The monic real polynomial `∏ (λ − r_k)` (descending). Complex roots must come in
/// conjugate pairs; the imaginary parts of the product (roundoff) are dropped.
pub fn poly_from_roots(roots: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for &r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, &ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c.into_iter().map(|z| z.re).collect()
}

/// The companion matrix of `p` (leading coefficient `p[0] ≠ 0`, degree d = len − 1):
/// first row `−p[1..]/p[0]`, ones on the subdiagonal; its characteristic polynomial is
/// `p/p[0]`.
pub fn companion(p: &[f64]) -> Mat {
    let d = p.len() - 1;
    let mut comp = Mat::zeros(d, d);
    for j in 0..d {
        comp[(0, j)] = -p[j + 1] / p[0];
    }
    for i in 1..d {
        comp[(i, i - 1)] = 1.0;
    }
    comp
}

/// The roots of a polynomial (coefficients descending; leading zeros ignored), as the
/// eigenvalues of its [`companion`] matrix (cf. MATLAB `roots`). A constant has none.
///
/// # Method
/// Hessenberg reduction and the Francis double-shift QR iteration of nalgebra's real Schur
/// decomposition (convergence test ε, at most 1000·d iterations), eigenvalues read off the
/// quasi-triangular factor. This is the routine the identification's and the weights'
/// roots were computed with; the general eigenvalue entry point
/// [`crate::lti::poles::eigenvalues`] (ordered-Schur's own Francis iteration) agrees to
/// rounding, so the pipeline's artifacts keep nalgebra's.
///
/// # Numerical aspects
/// O(d³) for degree d; the roots are those of a polynomial whose coefficients are within a
/// small multiple of ε‖p‖ of p (Edelman and Murakami, Math. Comp. 64, 1995).
///
/// # Errors
/// [`EigenError::NoConvergence`] if the QR iteration exceeds its iteration budget.
pub fn poly_roots(p: &[f64]) -> Result<Vec<Complex<f64>>, EigenError> {
    let p = strip_leading_zeros(p);
    let d = p.len() - 1;
    if d == 0 {
        return Ok(Vec::new());
    }
    let schur = companion(&p)
        .try_schur(EPS, 1000 * d)
        .ok_or(EigenError::NoConvergence { n: d, routine: "nalgebra's real Schur iteration" })?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_helpers() {
        assert_eq!(poly_mul(&[1.0, 2.0], &[1.0, -3.0]), vec![1.0, -1.0, -6.0]);
        assert_eq!(poly_add(&[1.0, 2.0, 3.0], &[5.0]), vec![1.0, 2.0, 8.0]);
        assert_eq!(poly_add_scaled(&[1.0, 2.0, 3.0], &[5.0], -1.0), vec![1.0, 2.0, -2.0]);
        let z = poly_eval(&[1.0, 0.0, 1.0], Complex::new(0.0, 1.0));
        assert_eq!(z, Complex::new(0.0, 0.0));
        let mut r = poly_roots(&[0.0, 1.0, -1.0, -6.0]).unwrap();
        r.sort_by(|a, b| a.re.total_cmp(&b.re));
        assert!((r[0] + 2.0).norm() < 1e-14 && (r[1] - 3.0).norm() < 1e-14, "{r:?}");
        let back = poly_from_roots(&r);
        for (x, y) in back.iter().zip([1.0, -1.0, -6.0]) {
            assert!((x - y).abs() < 1e-14, "{back:?}");
        }
        assert!(poly_roots(&[5e-5]).unwrap().is_empty());
    }

    #[test]
    fn roots_of_known_polynomials() {
        let r = poly_roots(&[1.0, 9.2, 21.16]).unwrap();
        // Double root −4.6: perturbation of a double root is O(sqrt(ε)) ≈ 1e-8.
        assert!(r.iter().all(|z| (z.re + 4.6).abs() < 1e-6 && z.im.abs() < 1e-6), "{r:?}");
        let r = poly_roots(&[1.0, 10.0, 625.0]).unwrap();
        assert!(r
            .iter()
            .all(|z| (z.re + 5.0).abs() < 1e-12 && (z.im.abs() - 600f64.sqrt()).abs() < 1e-12));
        assert!(poly_roots(&[5e-5]).unwrap().is_empty());
    }
}
