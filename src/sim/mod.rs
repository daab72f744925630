//! The nonlinear XY-table simulator: the ground truth every design is judged on.
//!
//! - [`plant`]: the parameters (all from the plant file, `examples/xytable.json`);
//! - [`dynamics`]: M, C, K of the four-body x axis (or three-body, stiff belts) and the
//!   two-body y axis;
//! - [`friction`]: Coulomb friction as a set-valued force (exact stick-slip);
//! - [`integrator`]: the trapezoidal sub-stepped scheme, stable for every spring;
//! - [`sensor`]: camera quantisation, latency, noise;
//! - the first loop (PD with friction compensation, eq. 4.5) and the second loop around
//!   it are the controller room's (`crate::control`): the simulator runs its law;
//! - [`signals`], [`prng`]: the thesis' references, seeded;
//! - [`experiment`]: one run; [`campaign`]: many, in parallel;
//! - [`linearize`]: the friction-free linearisation of the first loop as a discrete
//!   state space (for the identification and robustness checks).
//!
//! It shares no shortcuts with the design code. Library code never prints.

pub mod campaign;
pub mod dynamics;
pub mod experiment;
pub mod friction;
pub mod integrator;
pub mod linearize;
pub mod plant;
pub mod prng;
pub mod sensor;
pub mod signals;
pub mod spec;

pub use experiment::{simulate, Experiment, RunResult, Signal, SimOptions, YSetting};
pub use plant::Plant;

pub use crate::control::Axis;
