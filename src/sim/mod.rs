//! The nonlinear XY-table simulator: the ground truth every design is judged on.
//!
//! - [`plant`]: the parameters (all from the plant file, `examples/xytable.json`);
//! - [`dynamics`]: M, C, K of the four-body x axis (or three-body, stiff belts) and the
//!   two-body y axis;
//! - [`friction`]: Coulomb friction as a set-valued force (exact stick-slip);
//! - [`integrator`]: the trapezoidal sub-stepped scheme, stable for every spring;
//! - [`sensor`]: camera quantisation, latency, noise;
//! - [`first_loop`]: the PD with friction compensation of eq. 4.5, force clipping;
//! - [`second_loop`]: a discrete controller around it, with Hanus conditioning;
//! - [`signals`], [`prng`]: the thesis' references, seeded;
//! - [`experiment`]: one run; [`campaign`]: many, in parallel;
//! - [`linearize`]: the friction-free linearisation of the first loop as a discrete
//!   state space (for the identification and robustness checks).
//!
//! It shares no shortcuts with the design code. Library code never prints.

pub mod campaign;
pub mod dynamics;
pub mod experiment;
pub mod first_loop;
pub mod friction;
pub mod integrator;
pub mod linearize;
pub mod plant;
pub mod prng;
pub mod second_loop;
pub mod sensor;
pub mod signals;
pub mod spec;

pub use experiment::{simulate, Experiment, RunResult, Signal, SimOptions, YSetting};
pub use plant::Plant;

/// An axis of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// x: the lower slideways, motor 1, the torsion spring.
    X,
    /// y: the upper slideway, motor 2.
    Y,
}

impl Axis {
    /// `"x"` or `"y"`.
    pub fn label(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
        }
    }

    /// 0 for x, 1 for y.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
        }
    }

    /// Parses `"x"` or `"y"`.
    pub fn from_label(s: &str) -> Option<Axis> {
        match s {
            "x" => Some(Axis::X),
            "y" => Some(Axis::Y),
            _ => None,
        }
    }
}
