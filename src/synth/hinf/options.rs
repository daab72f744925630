//! The options of [`crate::synth::hinf::hinfsyn`] and their checks.

use crate::linalg::EPS;
use crate::synth::hinf::error::SynthError;

/// How often [`hinfsyn`] doubles the suboptimal margin when the central controller does
/// not verify (0.05 → 0.1, 0.2, 0.4).
pub const MAX_MARGIN_DOUBLINGS: usize = 3;

/// Options of [`hinfsyn`].
#[derive(Debug, Clone, PartialEq)]
pub struct HinfOptions {
    /// Relative width of the final bracket, (γ_hi − γ_lo)/γ_hi. Default 1e-4.
    pub gamma_tol_rel: f64,
    /// The largest γ to try; `None`: no limit below 2⁶⁰.
    pub gamma_max: Option<f64>,
    /// The delivered controller is computed at (1 + margin)·γ_opt. Default 0.05.
    pub suboptimal_margin: f64,
    /// The closed loop must satisfy ‖T_zw‖∞ ≤ γ (1 + tol). Default 1e-3.
    pub verify_tol_rel: f64,
    /// Rank tolerance on σmin/σmax of D12 and D21 (SB10PD's TOL). Default √ε.
    pub rank_tol: f64,
}

impl Default for HinfOptions {
    fn default() -> Self {
        HinfOptions {
            gamma_tol_rel: 1e-4,
            gamma_max: None,
            suboptimal_margin: 0.05,
            verify_tol_rel: 1e-3,
            rank_tol: EPS.sqrt(),
        }
    }
}

pub(super) fn check_options(o: &HinfOptions) -> Result<(), SynthError> {
    let bad = |what: String| Err(SynthError::InvalidOptions { what });
    if !(o.gamma_tol_rel > 0.0 && o.gamma_tol_rel < 1.0) {
        return bad(format!("gamma_tol_rel must be in (0, 1), found {}", o.gamma_tol_rel));
    }
    if let Some(g) = o.gamma_max {
        if !(g.is_finite() && g > 0.0) {
            return bad(format!("gamma_max must be a positive number, found {g}"));
        }
    }
    if !(o.suboptimal_margin > 0.0 && o.suboptimal_margin.is_finite()) {
        return bad(format!("suboptimal_margin must be > 0, found {}", o.suboptimal_margin));
    }
    if !(o.verify_tol_rel >= 0.0 && o.verify_tol_rel.is_finite()) {
        return bad(format!("verify_tol_rel must be ≥ 0, found {}", o.verify_tol_rel));
    }
    if !(o.rank_tol > 0.0 && o.rank_tol < 1.0) {
        return bad(format!("rank_tol must be in (0, 1), found {}", o.rank_tol));
    }
    Ok(())
}
