//! Model and controller reduction: Schur balanced truncation (Safonov–Chiang) with the
//! unstable part kept exactly (additive stable/unstable decomposition).
//!
//! - [`balred::balred_schur`]: the reduction, its Hankel singular values and the error
//!   bound `‖G − G_r‖∞ ≤ 2 Σ_{i>r} σᵢ`.
//! - [`separate::stable_unstable`]: the additive decomposition `G = G₋ + G₊`.

pub mod balred;
pub mod separate;

pub use balred::{balred_schur, ReduceError, Reduction};
