//! Linear time-invariant systems and pure operations on them: state space (the time base is
//! part of the type), transfer functions, frequency response, discretisation,
//! interconnections, norms and Hankel singular values. No design decisions live here.

pub mod balance;
pub mod connect;
pub mod discretize;
pub mod freq;
pub mod gram;
pub mod minreal;
pub mod norms;
pub mod partitioned;
pub mod poles;
pub mod poly;
pub mod statespace;
pub mod tf;

pub use partitioned::GeneralizedPlant;
pub use statespace::{LtiError, StateSpace, TimeBase};
