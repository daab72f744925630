//! Poles (eigenvalues of A), stability, and transmission zeros of a state-space system.

use crate::linalg::schur::eigenvalues as schur_eigenvalues_checked;
use crate::linalg::{Mat, EPS};
use crate::lti::{StateSpace, TimeBase};
use nalgebra::Complex;

/// Why the zeros of a system cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZerosError {
    /// Transmission zeros are computed for square systems only (m = p).
    #[error(
        "transmission zeros: the system must be square, found {outputs} outputs × {inputs} inputs"
    )]
    NotSquare {
        /// Number of outputs p.
        outputs: usize,
        /// Number of inputs m.
        inputs: usize,
    },
    /// The Rosenbrock pencil is singular (det(λN − M) ≡ 0, e.g. a transfer matrix that is
    /// not of full normal rank): its zeros are not isolated. `alpha_beta` is the smallest
    /// `max(|α|, |β|)` of an eigenvalue pair found (relative to ‖M‖).
    #[error("transmission zeros: the system pencil is singular (an eigenvalue pair with |α|, |β| ≤ {alpha_beta:e}); the transfer matrix has no full normal rank")]
    SingularPencil {
        /// The smallest relative `max(|α|, |β|)` found.
        alpha_beta: f64,
    },
    /// The QZ iteration did not converge.
    #[error("transmission zeros: the QZ iteration did not converge")]
    NoConvergence,
}

/// Why the eigenvalues of a matrix (the poles of a system, the roots of a polynomial) could
/// not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EigenError {
    /// Neither eigenvalue iteration converged, or the matrix has a non-finite entry.
    #[error("eigenvalues of a {n} × {n} matrix: {routine} did not converge")]
    NoConvergence {
        /// Order of the matrix.
        n: usize,
        /// The iteration that failed last.
        routine: &'static str,
    },
}

/// Poles of `sys`: the n eigenvalues of A, complex pairs adjacent (positive imaginary part
/// first).
///
/// # Method
/// Real Schur form `A = Q T Qᵀ` ([`crate::linalg::schur::real_schur`], cf. LAPACK DHSEQR);
/// the eigenvalues are read from T's 1 × 1 and 2 × 2 diagonal blocks (cf. LAPACK DLANV2) by
/// [`crate::linalg::schur::eigenvalues`].
/// Should the QR iteration not converge (never observed), faer's eigenvalue solver
/// (a different implementation of the Francis QR iteration) is used instead.
///
/// # Numerical aspects
/// About 10n³ flops. Each eigenvalue is exact for a matrix within ε‖A‖ of A; its error is
/// of order ε‖A‖ times its condition number.
///
/// # Errors
/// [`EigenError::NoConvergence`] if both QR iterations fail (never observed on finite data).
pub fn poles(sys: &StateSpace) -> Result<Vec<Complex<f64>>, EigenError> {
    eigenvalues(&sys.a)
}

/// The eigenvalues of a square matrix (see [`poles`]).
pub fn eigenvalues(a: &Mat) -> Result<Vec<Complex<f64>>, EigenError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    match schur_eigenvalues_checked(a) {
        Ok(ev) => Ok(ev),
        Err(_) => {
            let f = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
            match f.eigenvalues() {
                Ok(ev) => Ok(ev.into_iter().map(|z| Complex::new(z.re, z.im)).collect()),
                Err(_) => Err(EigenError::NoConvergence { n, routine: "faer's eigenvalue solver" }),
            }
        }
    }
}

/// True if every pole is strictly inside the stability region: Re λ < 0 (continuous) or
/// |λ| < 1 (discrete). A system without states is stable.
///
/// # Errors
/// [`EigenError`] if the poles cannot be computed.
pub fn is_stable(sys: &StateSpace) -> Result<bool, EigenError> {
    let p = poles(sys)?;
    Ok(match sys.time {
        TimeBase::Continuous => p.iter().all(|l| l.re < 0.0),
        TimeBase::Discrete { .. } => p.iter().all(|l| l.norm() < 1.0),
    })
}

/// Transmission (invariant) zeros of a square system.
///
/// # Purpose
/// The finite generalized eigenvalues λ of the Rosenbrock system pencil
///
/// `M − λN = [A B; C D] − λ [I 0; 0 0]`, (n + m) × (n + m), m = p,
///
/// i.e. the λ where `[λI − A, −B; C, D]` loses rank. For a minimal SISO system these are the
/// roots of the numerator of its transfer function.
///
/// # Method
/// The pencil is scaled by `1/‖M‖_F` and handed to faer's real QZ algorithm
/// (`linalg::gevd::gevd_real`: generalized Hessenberg reduction, then QZ; cf. LAPACK DGGEV),
/// with the blocked QZ switched off (`blocking_threshold = usize::MAX`, dependencies.md)
/// and the right eigenvectors requested (faer's eigenvalues-only path is defective, see
/// the code).
/// N has rank n, so m eigenvalues are infinite: a pair (α, β) is taken as finite when
/// `|β| > 100·(n + m)·ε·|α|`, i.e. when |λ| < ‖M‖_F/(100(n + m)ε). This is a documented
/// simplification of the staircase reduction of SLICOT AB08ND, which removes the infinite
/// zeros exactly before the QZ step.
///
/// # Numerical aspects
/// About 30(n + m)³ flops. The zeros are exact for a pencil within a small multiple of
/// ε‖M‖ of the given one.
///
/// # Errors
/// [`ZerosError::NotSquare`] if m ≠ p; [`ZerosError::SingularPencil`] if an eigenvalue pair
/// has both |α| and |β| below the threshold (the pencil is not regular);
/// [`ZerosError::NoConvergence`] if QZ fails.
pub fn zeros(sys: &StateSpace) -> Result<Vec<Complex<f64>>, ZerosError> {
    let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
    if m != p {
        return Err(ZerosError::NotSquare { outputs: p, inputs: m });
    }
    let dim = n + m;
    if dim == 0 {
        return Ok(Vec::new());
    }
    let big = crate::lti::connect::block2(&sys.a, &sys.b, &sys.c, &sys.d);
    let scale = big.norm();
    if scale == 0.0 {
        // M = 0: det(M − λN) ≡ 0 unless m = 0, where the zeros are those of λ (n of them at 0).
        if m == 0 {
            return Ok(vec![Complex::new(0.0, 0.0); n]);
        }
        return Err(ZerosError::SingularPencil { alpha_beta: 0.0 });
    }
    let mut fa = faer::Mat::<f64>::from_fn(dim, dim, |i, j| big[(i, j)] / scale);
    let mut fb =
        faer::Mat::<f64>::from_fn(dim, dim, |i, j| if i == j && i < n { 1.0 } else { 0.0 });
    let mut s_re = faer::diag::Diag::<f64>::zeros(dim);
    let mut s_im = faer::diag::Diag::<f64>::zeros(dim);
    let mut beta = faer::diag::Diag::<f64>::zeros(dim);
    use faer::linalg::gevd::{self, ComputeEigenvectors, GevdParams};
    let mut params: faer::Spec<GevdParams, f64> = Default::default();
    params.config.schur.blocking_threshold = usize::MAX;
    let par = faer::Par::Seq;
    // faer 0.24.4 defect: with no eigenvectors requested, gevd_real leaves most of α, β
    // unwritten (zero) once n ≳ 35 (seen at n = 35 … 101, B = I or singular); asking for
    // the right eigenvectors takes the full-Schur path, which is correct.
    let mut ur = faer::Mat::<f64>::zeros(dim, dim);
    let req = gevd::gevd_scratch::<f64>(
        dim,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        par,
        params,
    );
    let mut mem = faer::dyn_stack::MemBuffer::new(req);
    gevd::gevd_real(
        fa.as_mut(),
        fb.as_mut(),
        s_re.as_mut(),
        s_im.as_mut(),
        beta.as_mut(),
        None,
        Some(ur.as_mut()),
        par,
        faer::dyn_stack::MemStack::new(&mut mem),
        params,
    )
    .map_err(|_| ZerosError::NoConvergence)?;
    let tol = 100.0 * dim as f64 * EPS;
    let mut out = Vec::new();
    let mut k = 0;
    while k < dim {
        let alpha = Complex::new(s_re[k], s_im[k]);
        let b = beta[k];
        if alpha.norm() <= tol && b.abs() <= tol {
            return Err(ZerosError::SingularPencil { alpha_beta: alpha.norm().max(b.abs()) });
        }
        let pair = s_im[k] != 0.0 && k + 1 < dim;
        if b.abs() > tol * alpha.norm() {
            let lambda = alpha * (scale / b);
            out.push(lambda);
            if pair {
                // faer 0.24.4 returns a β for the second member of a complex pair that does
                // not belong to its α (the quotient is off by ~10 % in modulus, seen in the
                // test below); the pair is conjugate, so it is taken from the first member.
                out.push(lambda.conj());
            }
        }
        k += if pair { 2 } else { 1 };
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sort(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    }

    #[test]
    fn poles_of_the_reference_plant() {
        // e_c2d/sys.json: G = 625/(s² + 2.5s + 625) · 9/(s² + 4.2s + 9) (reference README),
        // poles −1.25 ± j·sqrt(625 − 1.5625) and −2.1 ± j·sqrt(9 − 4.41).
        let a = Mat::from_row_slice(
            4,
            4,
            &[
                -6.6999999999999975,
                6.444999999999998,
                2.6474999999999937,
                -0.5625,
                -100.0,
                0.0,
                0.0,
                0.0,
                0.0,
                10.0,
                0.0,
                0.0,
                0.0,
                0.0,
                -10.0,
                0.0,
            ],
        );
        let sys = StateSpace::new(
            a,
            Mat::from_column_slice(4, 1, &[-0.1, 0.0, 0.0, 0.0]),
            Mat::from_row_slice(1, 4, &[0.0, 0.0, 0.0, -5.625]),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        )
        .unwrap();
        let got = sort(poles(&sys).unwrap());
        let w1 = (625.0f64 - 1.5625).sqrt();
        let w2 = (9.0f64 - 4.41).sqrt();
        let expected = sort(vec![
            Complex::new(-1.25, w1),
            Complex::new(-1.25, -w1),
            Complex::new(-2.1, w2),
            Complex::new(-2.1, -w2),
        ]);
        for (g, e) in got.iter().zip(&expected) {
            // ‖A‖ ≈ 100 and the poles are simple and well separated: 1e3·ε·‖A‖ margin.
            assert!((g - e).norm() < 1e-11, "{g} vs {e}");
        }
        assert!(is_stable(&sys).unwrap());
        // No finite zeros: 5625/den has relative degree 4.
        assert!(zeros(&sys).unwrap().is_empty());
    }

    #[test]
    fn zeros_of_a_siso_system_and_stability_regions() {
        // Controllable canonical form of (s − 2)(s + 3)/((s + 1)(s + 4)(s + 5)):
        // den = s³ + 10s² + 29s + 20, num = s² + s − 6.
        let a = Mat::from_row_slice(3, 3, &[-10.0, -29.0, -20.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let b = Mat::from_column_slice(3, 1, &[1.0, 0.0, 0.0]);
        let c = Mat::from_row_slice(1, 3, &[1.0, 1.0, -6.0]);
        let sys = StateSpace::new(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous).unwrap();
        let z = sort(zeros(&sys).unwrap());
        assert_eq!(z.len(), 2);
        // QZ backward error ~ε‖M‖ (‖M‖ ≈ 37), zeros well conditioned.
        assert!((z[0] - Complex::new(-3.0, 0.0)).norm() < 1e-12, "{z:?}");
        assert!((z[1] - Complex::new(2.0, 0.0)).norm() < 1e-12, "{z:?}");
        let p = sort(poles(&sys).unwrap());
        for (g, e) in p.iter().zip([-5.0, -4.0, -1.0]) {
            assert!((g.re - e).abs() < 1e-12 && g.im == 0.0, "{p:?}");
        }
        // The same A read as discrete is unstable (|λ| > 1); a scaled one is stable.
        let disc = StateSpace { time: TimeBase::Discrete { dt: 1.0 }, ..sys.clone() };
        assert!(!is_stable(&disc).unwrap());
        let small = StateSpace { a: &disc.a / 6.0, ..disc.clone() };
        assert!(is_stable(&small).unwrap());
        let bad = StateSpace::new(
            Mat::zeros(1, 1),
            Mat::zeros(1, 2),
            Mat::zeros(1, 1),
            Mat::zeros(1, 2),
            TimeBase::Continuous,
        )
        .unwrap();
        assert!(matches!(zeros(&bad), Err(ZerosError::NotSquare { .. })));
    }

    #[test]
    fn zeros_with_feedthrough_and_at_n100() {
        // G = (s + 2)/(s + 1) = 1 + 1/(s + 1): zero at −2 (biproper, D = 1).
        let sys = StateSpace::new(
            Mat::from_element(1, 1, -1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            TimeBase::Continuous,
        )
        .unwrap();
        let z = zeros(&sys).unwrap();
        assert_eq!(z.len(), 1);
        assert!((z[0] - Complex::new(-2.0, 0.0)).norm() < 1e-14);
        // Regression for the faer QZ blocking defect (dependencies.md): n + m = 101. A
        // diagonal system with B = C = 1 and D = 1 has G(s) = 1 + Σ 1/(s − a_i); its zeros
        // interlace the poles. Check that it is fast and that det(M − λN) vanishes there:
        // residual of G(λ) at every zero, relative to Σ|1/(λ − a_i)|.
        let n = 100;
        let poles_v: Vec<f64> = (0..n).map(|i| -1.0 - i as f64).collect();
        let sys = StateSpace::new(
            Mat::from_diagonal(&nalgebra::DVector::from_vec(poles_v.clone())),
            Mat::from_element(n, 1, 1.0),
            Mat::from_element(1, n, 1.0),
            Mat::from_element(1, 1, 1.0),
            TimeBase::Continuous,
        )
        .unwrap();
        let z = zeros(&sys).unwrap();
        assert_eq!(z.len(), n);
        for zk in &z {
            let (mut g, mut mag) = (Complex::new(1.0, 0.0), 1.0);
            for &a in &poles_v {
                let t = 1.0 / (zk - a);
                g += t;
                mag += t.norm();
            }
            assert!(g.norm() < 1e-8 * mag, "zero {zk}: |G| = {}", g.norm());
        }
    }
}
