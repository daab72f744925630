//! Independent check of an H∞ design: the closed loop Fl(P, K) of the original plant is
//! stable and ‖Fl(P, K)‖∞ ≤ γ (1 + tol).
//!
//! # Purpose
//! The Riccati formulas promise ‖T_zw‖∞ < γ; this check does not trust them: it forms the
//! lower LFT with the delivered controller (u = K y) and computes its poles and H∞ norm by
//! a level-set (Hamiltonian) method that shares no code with the synthesis.
//!
//! # References
//! - S. Boyd, V. Balakrishnan, P. Kabamba, "A bisection method for computing the H∞ norm of
//!   a transfer matrix", Math. Control Signals Systems 2, 1989; N. A. Bruinsma, M.
//!   Steinbuch, "A fast algorithm to compute the H∞-norm of a transfer function matrix",
//!   Systems & Control Letters 14, 1990 (cf. SLICOT AB13DD).
//!
//! # Numerical aspects
//! One (n + nk)-state real Schur form for the poles plus the norm computation, O((n + nk)³)
//! per level-set step. The closed loop is balanced first (DGEBAL, exact), so that its poles
//! do not depend on the state coordinates the plant was given in.
//!
//! # Errors
//! `SynthError::VerificationFailed` (unstable loop, norm above the bound, or no norm),
//! `SynthError::Breakdown` (ill-posed loop, Schur failure).

use crate::linalg::schur::eigenvalues;
use crate::lti::connect::lft_lower;
use crate::lti::norms::hinf_norm;
use crate::lti::GeneralizedPlant;
use crate::lti::{StateSpace, TimeBase};
use crate::synth::hinf::error::SynthError;

/// The figures of the closed-loop check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopCheck {
    /// ‖Fl(P, K)‖∞.
    pub norm: f64,
    /// Frequency of the peak, rad/s.
    pub peak_rad_s: f64,
    /// max Re λ (continuous) or max |λ| (discrete) over the closed-loop poles.
    pub max_pole: f64,
}

/// The closed loop Fl(P, K) with u = K y.
pub fn closed_loop(plant: &GeneralizedPlant, k: &StateSpace) -> Result<StateSpace, SynthError> {
    lft_lower(&plant.sys, k, plant.nmeas, plant.ncon).map_err(|e| SynthError::Breakdown {
        step: "closed loop Fl(P, K)".into(),
        reason: e.to_string(),
    })
}

/// Checks that Fl(P, K) is stable and ‖Fl(P, K)‖∞ ≤ γ (1 + tol); returns the figures.
pub fn verify_closed_loop(
    plant: &GeneralizedPlant,
    k: &StateSpace,
    gamma: f64,
    tol: f64,
) -> Result<ClosedLoopCheck, SynthError> {
    // Balanced first (exact, powers of 2): a plant given in badly scaled state coordinates
    // (states in units 1e8 apart) makes the closed loop's A unbalanced, and its eigenvalues
    // computed from it are off by ε‖A‖ times their condition, enough to put a stable pole in
    // the right half plane.
    let cl = crate::lti::balance::balance_states(&closed_loop(plant, k)?);
    let poles = eigenvalues(&cl.a).map_err(|e| SynthError::Breakdown {
        step: "closed-loop poles".into(),
        reason: e.to_string(),
    })?;
    let (max_pole, stable) = match cl.time {
        TimeBase::Continuous => {
            let m = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
            (m, m < 0.0)
        }
        TimeBase::Discrete { .. } => {
            let m = poles.iter().map(|l| l.norm()).fold(0.0, f64::max);
            (m, m < 1.0)
        }
    };
    if !stable {
        return Err(SynthError::VerificationFailed {
            gamma,
            reason: format!("the closed loop Fl(P, K) is unstable (pole figure {max_pole:.6e})"),
        });
    }
    let hn = hinf_norm(&cl).map_err(|e| SynthError::VerificationFailed {
        gamma,
        reason: format!("closed-loop H∞ norm: {e}"),
    })?;
    if hn.value > gamma * (1.0 + tol) {
        return Err(SynthError::VerificationFailed {
            gamma,
            reason: format!(
                "‖Fl(P, K)‖∞ = {:.6} exceeds γ (1 + {tol:e}) = {:.6}",
                hn.value,
                gamma * (1.0 + tol)
            ),
        });
    }
    Ok(ClosedLoopCheck { norm: hn.value, peak_rad_s: hn.peak_rad_s, max_pole })
}
