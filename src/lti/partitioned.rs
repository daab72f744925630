//! A generalized plant: a state space whose last inputs are the controls and whose last
//! outputs are the measurements (the python-control / MATLAB `hinfsyn(P, nmeas, ncon)`
//! convention, pipeline.md's `generalized_plant`).
//!
//! ```text
//!        ┌──────┐
//!  w ───►│      ├───► z
//!        │  P   │
//!  u ───►│      ├───► y        u = K y closes the lower loop (`connect::lft_lower`)
//!        └──────┘
//! ```
//! The partition is part of the domain type; the file form (`generalized_plant` artifact)
//! and its checks live in `io::statespace`.

use crate::lti::StateSpace;

/// A generalized plant: the system and its partition (last `nmeas` outputs measured, last
/// `ncon` inputs controlled).
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralizedPlant {
    /// The whole plant.
    pub sys: StateSpace,
    /// Number of measurements.
    pub nmeas: usize,
    /// Number of controls.
    pub ncon: usize,
}
