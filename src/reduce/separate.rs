//! Additive stable/unstable decomposition `G = G₋ + G₊` (cf. SLICOT TB01KD, the first step
//! of AB09MD / AB09ED).
//!
//! # Purpose
//! For (A, B, C, D) with n states, finds a state transformation V with
//! `V⁻¹ A V = diag(A₋, A₊)`, `V⁻¹ B = [B₋; B₊]`, `C V = [C₋, C₊]`, where A₋ (n₋ × n₋) holds
//! the stable eigenvalues (continuous: `Re λ < −δ`; discrete: `|λ| < 1 − δ`, with the
//! margin `δ = √ε · max(1, ‖A‖_F)`) and A₊ the others. Then
//! `G = (A₋, B₋, C₋, D) + (A₊, B₊, C₊, 0)`.
//!
//! # Method
//! 1. Real Schur form `A = Z T Zᵀ`, reordered so the stable blocks come first
//!    ([`reorder_schur`]: adjacent blocks swapped by the direct method of Bai and Demmel,
//!    cf. LAPACK DLAEXC / DTRSEN).
//! 2. `T = [T₁₁ T₁₂; 0 T₂₂]`; the Sylvester equation `T₁₁ X − X T₂₂ + T₁₂ = 0`
//!    ([`sylvester_quasi_triangular`]) gives `W = [I X; 0 I]` with
//!    `W⁻¹ T W = diag(T₁₁, T₂₂)`; V = Z W.
//!
//! # References
//! - Z. Bai, J. W. Demmel, "On swapping diagonal blocks in real Schur form", Linear Algebra
//!   Appl. 186, 1993, pp. 73–95.
//! - M. G. Safonov, E. A. Jonckheere, M. Verma, D. J. N. Limebeer, "Synthesis of positive
//!   real multivariable feedback systems", Int. J. Control 45(3), 1987, pp. 817–842
//!   (the additive decomposition used for unstable systems).
//!
//! # Numerical aspects
//! O(n³). The unstable block A₊ is an orthogonal similarity of a diagonal block of the
//! Schur form, so its eigenvalues are those of A to working precision. The conditioning
//! figure is ‖X‖_F (large when stable and unstable eigenvalues are close), returned as
//! [`Decomposition::x_norm`].

use crate::linalg::schur::{real_schur, reorder_schur, SchurError};
use crate::linalg::sylvester::{sylvester_quasi_triangular, SylvesterError};
use crate::linalg::{Mat, EPS};
use crate::lti::{StateSpace, TimeBase};
use nalgebra::Complex;

/// The two parts of an additive decomposition `G = stable + unstable`.
#[derive(Debug, Clone)]
pub struct Decomposition {
    /// The stable part (A₋, B₋, C₋, D), with the feed-through.
    pub stable: StateSpace,
    /// The unstable part (A₊, B₊, C₊, 0), eigenvalues on the boundary included.
    pub unstable: StateSpace,
    /// ‖X‖_F of the block-diagonalising Sylvester solution (the conditioning figure).
    pub x_norm: f64,
}

/// Errors of the decomposition.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeparateError {
    /// The Schur form could not be computed.
    #[error("stable/unstable separation: {0}")]
    Schur(#[from] SchurError),
    /// Stable and unstable eigenvalues too close to separate.
    #[error("stable/unstable separation: {0}")]
    Sylvester(#[from] SylvesterError),
}

/// True when `lam` is strictly inside the stability region by the margin `delta`.
pub fn is_stable_eigenvalue(lam: Complex<f64>, time: TimeBase, delta: f64) -> bool {
    match time {
        TimeBase::Continuous => lam.re < -delta,
        TimeBase::Discrete { .. } => lam.norm() < 1.0 - delta,
    }
}

/// The stability margin δ = √ε · max(1, ‖A‖_F) used to classify eigenvalues.
pub fn stability_margin(a: &Mat) -> f64 {
    EPS.sqrt() * a.norm().max(1.0)
}

/// Splits `sys` into stable and unstable parts (see the module documentation).
pub fn stable_unstable(sys: &StateSpace) -> Result<Decomposition, SeparateError> {
    let n = sys.nstates();
    let delta = stability_margin(&sys.a);
    let mut s = real_schur(&sys.a)?;
    let ns = reorder_schur(&mut s, |lam| is_stable_eigenvalue(lam, sys.time, delta))?;
    let (t, z) = (s.t, s.q);
    let nu = n - ns;
    let t11 = t.view((0, 0), (ns, ns)).clone_owned();
    let t22 = t.view((ns, ns), (nu, nu)).clone_owned();
    let t12 = t.view((0, ns), (ns, nu)).clone_owned();
    let x = sylvester_quasi_triangular(&t11, &(-&t22), &(-&t12))?;
    let zb = z.transpose() * &sys.b;
    let cz = &sys.c * &z;
    let b1 = zb.rows(0, ns) - &x * zb.rows(ns, nu);
    let b2 = zb.rows(ns, nu).clone_owned();
    let c1 = cz.columns(0, ns).clone_owned();
    let c2 = cz.columns(0, ns) * &x + cz.columns(ns, nu);
    let (p, m) = sys.d.shape();
    let build = |a: Mat, b: Mat, c: Mat, d: Mat| {
        StateSpace::new(a, b, c, d, sys.time).expect("dimensions and finiteness follow from sys")
    };
    Ok(Decomposition {
        stable: build(t11, b1, c1, sys.d.clone()),
        unstable: build(t22, b2, c2, Mat::zeros(p, m)),
        x_norm: x.norm(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::SplitMix64 as Rng;

    #[test]
    fn decomposition_reproduces_the_system_and_separates_the_spectrum() {
        let mut rng = Rng(21);
        let n = 13;
        let a = rng.matrix(n, n) * 2.0;
        let sys = StateSpace::new(
            a,
            rng.matrix(n, 2),
            rng.matrix(3, n),
            rng.matrix(3, 2),
            TimeBase::Continuous,
        )
        .unwrap();
        let dec = stable_unstable(&sys).unwrap();
        let ns = dec.stable.nstates();
        assert!(ns > 0 && ns < n, "a random 13 × 13 matrix has eigenvalues on both sides");
        let delta = stability_margin(&sys.a);
        let spec = |m: &Mat| real_schur(m).unwrap().eigenvalues();
        assert!(spec(&dec.stable.a).iter().all(|l| is_stable_eigenvalue(*l, sys.time, delta)));
        assert!(spec(&dec.unstable.a).iter().all(|l| !is_stable_eigenvalue(*l, sys.time, delta)));
        // Markov parameters C Aᵏ B of the sum equal those of the system.
        let mut ak = Mat::identity(n, n);
        let mut a1 = Mat::identity(ns, ns);
        let mut a2 = Mat::identity(n - ns, n - ns);
        for k in 0..6 {
            let full = &sys.c * &ak * &sys.b;
            let parts =
                &dec.stable.c * &a1 * &dec.stable.b + &dec.unstable.c * &a2 * &dec.unstable.b;
            let rel = (&full - &parts).norm() / full.norm();
            assert!(rel <= 1e-11, "Markov parameter {k}: {rel:e}");
            ak = &sys.a * ak;
            a1 = &dec.stable.a * a1;
            a2 = &dec.unstable.a * a2;
        }
    }
}
