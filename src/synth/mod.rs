//! H∞ synthesis: weights, generalized plant, γ-iteration (in progress).

pub mod fit;
pub mod tfparse;
pub mod weights;
