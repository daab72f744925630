//! Linear time-invariant systems and pure operations on them: state space (the time base is
//! part of the type), transfer functions, frequency response, discretisation,
//! interconnections, norms and Hankel singular values. No design decisions live here.

pub mod statespace;

pub use statespace::{LtiError, StateSpace, TimeBase};
