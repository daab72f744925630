//! H∞ synthesis: weights, the generalized plant, γ-iteration and verification (thesis
//! sections 2.3 and 5.1.2).
//!
//! - [`hinf`]: `hinfsyn`, the γ-iteration with the Glover–Doyle central controller for
//!   general D11 / D22 (cf. SLICOT SB10AD / SB10FD), discrete plants via the bilinear map;
//!   inside it [`hinf::scaling`] (normalisation of D12, D21 and loop shifting of D22, cf.
//!   SB10PD), [`hinf::assumptions`] (the standard problem's assumptions, one function each)
//!   and [`hinf::verify`] (the independent closed-loop check).

pub mod hinf;

pub mod channels;
pub mod damping;
pub mod fig54;
pub mod fit;
pub mod tfparse;
pub mod weights;
pub mod xy;
