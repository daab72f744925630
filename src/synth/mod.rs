//! H∞ synthesis: weights, the generalized plant, γ-iteration and verification (thesis
//! sections 2.3 and 5.1.2).
//!
//! - [`hinf`]: `hinfsyn`, the γ-iteration with the Glover–Doyle central controller for
//!   general D11 / D22 (cf. SLICOT SB10AD / SB10FD), discrete plants via the bilinear map.
//! - [`hinf_scaling`]: normalisation of D12, D21 and loop shifting of D22 (cf. SB10PD).
//! - [`hinf_assumptions`]: the standard problem's assumptions, one function each.
//! - [`hinf_verify`]: the independent closed-loop check.
//! - [`interim`]: stand-ins for other modules' kernels until they land.

pub mod hinf;
pub mod hinf_assumptions;
pub mod hinf_scaling;
pub mod hinf_verify;
pub mod interim;

pub mod fit;
pub mod tfparse;
pub mod weights;
pub mod xy;
