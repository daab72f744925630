//! The controller room: the digital controller of one axis of the XY-table, from the
//! reference and the measurements to the force command, and the controller artifact's
//! domain type.
//!
//! - [`kernel`]: the law's arithmetic per sample, `core` only (the one definition the
//!   simulator runs and `xytable export` generates);
//! - [`first_loop`]: the first loop's numbers from the plant file (PD of eq. 4.5, friction
//!   compensation, force limit);
//! - [`second_loop`]: a discrete controller of any number of measured inputs around the
//!   first loop, with Hanus' conditioning and a bumpless start at rest;
//! - [`law`]: one axis' whole controller ([`AxisLaw`]), a [`ControlLaw`];
//! - [`export`]: the law as C99 or `no_std` Rust source (`xytable export`).
//!
//! The room sits below `sim`, `eval` and `cli` and above `lti`: the simulator runs a
//! [`ControlLaw`], `io` only reads and writes the [`Controller`]'s wire form.

pub mod export;
pub mod first_loop;
pub mod kernel;
pub mod law;
pub mod second_loop;

pub use kernel::FrictionCompensation;
pub use law::AxisLaw;
pub use second_loop::{Conditioning, SecondLoop, SecondLoopError};

use crate::lti::StateSpace;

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

    /// The CSV column of the axis' motor encoder (`enc_r_x`, the x shaft's motor end θ_R;
    /// `enc_y`, motor 2's pulley), the one a first loop may blend into its measurement.
    pub fn motor_encoder_column(self) -> &'static str {
        match self {
            Axis::X => "enc_r_x",
            Axis::Y => "enc_y",
        }
    }

    /// The CSV columns of `xytable simulate` a law of this axis reads at least: the
    /// reference `r_<axis>` and the measured position `<axis>_m`.
    pub fn law_columns(self) -> [String; 2] {
        [format!("r_{}", self.label()), format!("{}_m", self.label())]
    }
}

/// A digital control law with named inputs and outputs, run sample by sample.
///
/// Implemented by one axis' controller ([`AxisLaw`]: the first loop alone, or with an LTI
/// or multi-measurement second loop) and, in the tests, by the exported code.
pub trait ControlLaw {
    /// The CSV columns of `xytable simulate` that the inputs are, in order (`r_x`, `x_m`, …).
    fn inputs(&self) -> &[String];
    /// The CSV columns the outputs are (`F_x`).
    fn outputs(&self) -> &[String];
    /// Starts at rest at `inputs` (the inputs of the rest position).
    fn reset(&mut self, inputs: &[f64]);
    /// One sample: reads `inputs`, writes `outputs`, advances the memory.
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]);
}

/// A controller for the second loop of one axis (what `reduce` writes and `simulate
/// --controller` runs).
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// The discrete system: its inputs the CSV columns [`Controller::inputs`], output `u`.
    pub sys: StateSpace,
    /// The axis it controls.
    pub axis: Axis,
    /// The augmented norm γ achieved.
    pub gamma: f64,
    /// The iteration.
    pub iteration: u32,
    /// The CSV columns its inputs read, in order: `[r_<axis>, <axis>_m]` for the camera-only
    /// law `[Cpf, −Cfb]`; a multi-measurement law adds encoders (`enc_r_x`, `enc_l_x`, …).
    pub inputs: Vec<String>,
}

impl Controller {
    /// The CSV columns of its inputs.
    pub fn input_columns(&self) -> Vec<String> {
        self.inputs.clone()
    }

    /// Whether it reads the camera alone: inputs `[r_<axis>, <axis>_m]`, the thesis' law.
    pub fn is_camera_only(&self) -> bool {
        self.inputs[..] == self.axis.law_columns()[..]
    }

    /// Its second loop at the first loop's sample time `first_loop_dt`: by position for the
    /// camera-only law, by column name for a multi-measurement one.
    pub fn second_loop(&self, first_loop_dt: f64) -> Result<SecondLoop, SecondLoopError> {
        if self.is_camera_only() {
            SecondLoop::new(&self.sys, first_loop_dt)
        } else {
            SecondLoop::with_inputs(&self.sys, first_loop_dt, &self.inputs, self.axis)
        }
    }
}
