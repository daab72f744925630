//! Model and controller reduction: Schur balanced truncation (Safonov–Chiang) and the
//! balanced singular perturbation approximation (Liu–Anderson), both by the
//! balancing-free square-root method, with the unstable part kept exactly (additive
//! stable/unstable decomposition).
//!
//! - [`balred::balred`] (with [`balred::balred_schur`] for truncation and
//!   [`balred::balred_spa`] for residualisation): the reduction, its Hankel singular values
//!   and the error bound `‖G − G_r‖∞ ≤ 2 Σ_{i>r} σᵢ`.
//! - [`truncate::project`]: the truncation step (the balancing-free projection).
//! - [`spa::residualise`]: the residualisation step (continuous, or discrete at z = 1).
//! - [`error::ReduceError`]: the errors of both.
//! - [`weighted::weighted_balred`]: controller reduction with Enns' closed-loop weighted
//!   Gramians (truncation or residualisation), for a controller and its generalized plant.
//! - [`separate::stable_unstable`]: the additive decomposition `G = G₋ + G₊`.
//! - [`auto::auto_order`]: the order search of `reduce --auto` (the least order whose closed
//!   loop with the design's plant keeps γ within a ratio of the full order's).

pub mod auto;
pub mod balred;
pub mod error;
pub mod separate;
pub mod spa;
pub mod truncate;
pub mod weighted;

pub use balred::{
    balred, balred_schur, balred_spa, Method, ReduceError, ReduceWarning, Reduction, Weighting,
};
pub use weighted::{closed_loop_weights, weighted_balred, WeightedError};
