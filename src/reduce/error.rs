//! The errors of the balanced reductions (plain and weighted, truncation and residualisation).

use crate::lti::gram::GramError;
use crate::reduce::separate::SeparateError;

/// Errors of the reduction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReduceError {
    /// Order 0 requested.
    #[error("expected an order ≥ 1, found 0")]
    OrderZero,
    /// More states requested than the system has.
    #[error("expected an order ≤ {states} (the system's states), found {order}")]
    OrderTooLarge {
        /// The requested order.
        order: usize,
        /// States of the system.
        states: usize,
    },
    /// Fewer states requested than there are unstable poles (they are all kept).
    #[error(
        "expected an order ≥ {unstable} (the system's unstable poles, which are kept), found \
         {order}"
    )]
    OrderBelowUnstable {
        /// The requested order.
        order: usize,
        /// Unstable poles of the system.
        unstable: usize,
    },
    /// The stable/unstable separation failed.
    #[error("{0}")]
    Separate(#[from] SeparateError),
    /// The Gramians of the stable part failed.
    #[error("{0}")]
    Gram(#[from] GramError),
    /// The projection `Qyᵀ Qx` is singular.
    #[error("balanced reduction: the projection is singular (reciprocal condition {rcond:.3e})")]
    SingularProjection {
        /// Estimate of its reciprocal condition number.
        rcond: f64,
    },
    /// Residualisation: `A₂₂` (continuous) or `I − A₂₂` (discrete) of the discarded
    /// balanced states is singular (a multiple Hankel singular value at the split).
    #[error(
        "singular perturbation approximation: A22 (continuous) / I − A22 (discrete) of the \
         discarded states is singular (reciprocal condition {rcond:.3e})"
    )]
    SingularResidualisation {
        /// Its reciprocal condition number.
        rcond: f64,
    },
}
