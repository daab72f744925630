//! Gramians in Cholesky-factor form and Hankel singular values of a stable system
//! (cf. SLICOT AB09AX's square-root step, AB13AD).
//!
//! # Purpose
//! For a stable system (A, B, C, D) with n states:
//! - the controllability Gramian P, `A P + P Aᵀ + B Bᵀ = 0` (continuous) or
//!   `A P Aᵀ − P + B Bᵀ = 0` (discrete), as `P = Sᵀ S` with S n × n upper triangular;
//! - the observability Gramian Q, `Aᵀ Q + Q A + Cᵀ C = 0` or `Aᵀ Q A − Q + Cᵀ C = 0`, as
//!   `Q = Rᵀ R` with R upper triangular;
//! - the Hankel singular values `σᵢ = √λᵢ(P Q)`, descending.
//!
//! # Method
//! The factors come from Hammarling's method ([`lyap_chol_continuous`] /
//! [`lyap_chol_discrete`]) without forming P or Q; `σ` are the singular values of the
//! n × n product `R Sᵀ` (the square-root method: `P Q = Sᵀ S Rᵀ R` has the eigenvalues of
//! `(R Sᵀ)(R Sᵀ)ᵀ`).
//!
//! # References
//! - M. S. Tombs, I. Postlethwaite, "Truncated balanced realization of a stable non-minimal
//!   state-space system", Int. J. Control 46(4), 1987, pp. 1319–1330.
//! - A. Varga, "Efficient minimal realization procedure based on balancing", Proc. IMACS/IFAC
//!   Symp. MCTS, Lille, 1991, vol. 2, pp. 42–46.
//!
//! # Numerical aspects
//! About 60 n³ flops (two Schur forms, two Hammarling sweeps, one SVD). The σᵢ are
//! computed with an absolute error of order n ε σ₁; the small ones are far more accurate than
//! through the eigenvalues of the product of the Gramians.
//!
//! # Errors
//! [`GramError::Unstable`] with the offending eigenvalue when A is not stable (the Gramians
//! are then not defined); [`GramError::Lyapunov`] for other breakdowns.

use crate::linalg::lyapunov::{lyap_chol_continuous, lyap_chol_discrete, LyapunovError};
use crate::linalg::Mat;
use crate::lti::{StateSpace, TimeBase};

/// Errors of the Gramian computations.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GramError {
    /// The system is not stable: Gramians and Hankel singular values are not defined.
    #[error(
        "Gramians / Hankel singular values need a stable system ({boundary}), but A has the \
         eigenvalue {re} {sign} {im_abs}i",
        sign = if *im < 0.0 { "−" } else { "+" },
        im_abs = im.abs()
    )]
    Unstable {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part of the offending eigenvalue.
        im: f64,
        /// The stability region required.
        boundary: &'static str,
    },
    /// Another breakdown of the Lyapunov solver.
    #[error("{0}")]
    Lyapunov(LyapunovError),
    /// The SVD of the factor product did not converge.
    #[error("Hankel singular values: the SVD did not converge")]
    SvdNoConvergence,
}

impl From<LyapunovError> for GramError {
    fn from(e: LyapunovError) -> Self {
        match e {
            LyapunovError::NotStable { re, im, boundary } => {
                GramError::Unstable { re, im, boundary }
            }
            other => GramError::Lyapunov(other),
        }
    }
}

/// The upper-triangular S with controllability Gramian `P = Sᵀ S` (see the module docs).
pub fn controllability_gramian_chol(sys: &StateSpace) -> Result<Mat, GramError> {
    Ok(match sys.time {
        TimeBase::Continuous => lyap_chol_continuous(&sys.a, &sys.b)?,
        TimeBase::Discrete { .. } => lyap_chol_discrete(&sys.a, &sys.b)?,
    })
}

/// The upper-triangular R with observability Gramian `Q = Rᵀ R` (see the module docs).
pub fn observability_gramian_chol(sys: &StateSpace) -> Result<Mat, GramError> {
    let (at, ct) = (sys.a.transpose(), sys.c.transpose());
    Ok(match sys.time {
        TimeBase::Continuous => lyap_chol_continuous(&at, &ct)?,
        TimeBase::Discrete { .. } => lyap_chol_discrete(&at, &ct)?,
    })
}

/// The square-root factors and the SVD `R Sᵀ = U Σ Vᵀ` behind the Hankel singular values,
/// as used by balanced truncation.
#[derive(Debug, Clone)]
pub struct HankelSvd {
    /// Controllability factor S, `P = Sᵀ S`.
    pub s: Mat,
    /// Observability factor R, `Q = Rᵀ R`.
    pub r: Mat,
    /// Left singular vectors of `R Sᵀ` (columns, in the order of `sigma`).
    pub u: Mat,
    /// Hankel singular values, descending.
    pub sigma: Vec<f64>,
    /// Right singular vectors of `R Sᵀ` (columns, in the order of `sigma`).
    pub v: Mat,
}

/// Gramian factors and the SVD of their product, singular values descending.
pub fn hankel_svd(sys: &StateSpace) -> Result<HankelSvd, GramError> {
    let s = controllability_gramian_chol(sys)?;
    let r = observability_gramian_chol(sys)?;
    hankel_svd_of_factors(s, r)
}

/// The SVD of `R Sᵀ` for Gramian factors `P = Sᵀ S`, `Q = Rᵀ R` (n × n), singular values
/// descending: the plain Gramians' ([`hankel_svd`]) or frequency-weighted ones.
pub fn hankel_svd_of_factors(s: Mat, r: Mat) -> Result<HankelSvd, GramError> {
    let n = s.ncols();
    if n == 0 {
        return Ok(HankelSvd { s, r, u: Mat::zeros(0, 0), sigma: vec![], v: Mat::zeros(0, 0) });
    }
    let prod = &r * s.transpose();
    let svd = prod.try_svd(true, true, crate::linalg::EPS, 100 * n.max(10));
    let svd = svd.ok_or(GramError::SvdNoConvergence)?;
    let (u0, vt0) = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => (u, vt),
        _ => return Err(GramError::SvdNoConvergence),
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let sigma = order.iter().map(|&i| svd.singular_values[i]).collect();
    let u = Mat::from_fn(n, n, |i, j| u0[(i, order[j])]);
    let v = Mat::from_fn(n, n, |i, j| vt0[(order[j], i)]);
    Ok(HankelSvd { s, r, u, sigma, v })
}

/// Hankel singular values of a stable system, descending (continuous or discrete time);
/// square-root method, cf. AB13AD.
pub fn hankel_singular_values(sys: &StateSpace) -> Result<Vec<f64>, GramError> {
    Ok(hankel_svd(sys)?.sigma)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c_rand20() -> StateSpace {
        crate::test_support::reference_system("c_rand20/sys.json")
    }

    fn reference_hsv() -> Vec<f64> {
        let v = crate::test_support::reference_json("c_rand20/out_balred8.json");
        v["hsv"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    }

    #[test]
    fn c_rand20_matches_slicot_ab09ad() {
        // Reference: SLICOT AB09AD via slycot 0.7.1 (tests/fixtures/reference/PROVENANCE.md).
        let sys = c_rand20();
        let hsv = hankel_singular_values(&sys).unwrap();
        let r = reference_hsv();
        assert_eq!(hsv.len(), r.len());
        for (i, (h, e)) in hsv.iter().zip(&r).enumerate() {
            if *e >= 1e-4 {
                assert!((h - e).abs() <= 1e-9 * e, "σ{i}: {h} vs {e}");
            } else {
                // Below 1e-4 only the absolute accuracy n ε σ₁ is claimed.
                assert!((h - e).abs() <= 20.0 * crate::linalg::EPS * r[0] * 10.0, "σ{i}");
            }
        }
    }

    #[test]
    fn discrete_hsv_are_invariant_under_the_bilinear_map() {
        // Hankel singular values are invariant under the bilinear (Tustin) map
        // s = (2/T)(z − 1)/(z + 1) (Glover 1984, section 8), a check by an independent route.
        let sys = c_rand20();
        let n = sys.nstates();
        let t = 0.05;
        let i = Mat::identity(n, n);
        let k = 2.0 / t;
        let m = (&i * k - &sys.a).try_inverse().unwrap();
        let ad = &m * (&i * k + &sys.a);
        let bd = &m * &sys.b * (2.0 * k).sqrt();
        let cd = &sys.c * &m * (2.0 * k).sqrt();
        let dd = &sys.d + &sys.c * &m * &sys.b;
        let sd = StateSpace::new(ad, bd, cd, dd, TimeBase::Discrete { dt: t }).unwrap();
        let hd = hankel_singular_values(&sd).unwrap();
        let r = reference_hsv();
        for (h, e) in hd.iter().zip(&r).filter(|(_, e)| **e >= 1e-4) {
            assert!((h - e).abs() <= 1e-9 * e, "{h} vs {e}");
        }
    }

    #[test]
    fn unstable_system_is_a_typed_error() {
        let sys = StateSpace::new(
            Mat::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 0.5]),
            Mat::from_element(2, 1, 1.0),
            Mat::from_element(1, 2, 1.0),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        )
        .unwrap();
        let e = hankel_singular_values(&sys).unwrap_err();
        assert!(matches!(e, GramError::Unstable { re, .. } if re == 0.5), "{e}");
    }
}
