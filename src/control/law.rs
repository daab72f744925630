//! One axis' whole digital controller, from the reference and the measurements to the force
//! command: the first loop of eq. 4.5 alone, or with a second loop around it
//! ([`SecondLoop`]). The simulator runs it at every sample; `xytable export` generates it.
//!
//! Purpose: hold the law's numbers (from the plant file's first loop and, optionally, a
//! controller artifact) and its memory, and run [`crate::control::kernel`]'s `reset` and
//! `step` on them. Inputs and outputs are named by the CSV columns of `xytable simulate`
//! (`r_x, x_m` → `F_x`), so a law can be replayed on a recorded run.
//!
//! References: thesis section 4.2, eq. 4.5 (first loop); `control::second_loop` (second
//! loop, conditioning, start at rest).

use crate::control::kernel::{self, FirstLoopParams, LawParams, Memory, Sample};
use crate::control::{Axis, ControlLaw, SecondLoop};

/// The kernel's view of a law (without a second loop the inputs are `[r, p_m]`, and the
/// motor encoder after them when the first loop blends it in; `e_index` its place).
fn params<'a>(
    first: &FirstLoopParams,
    second: Option<&'a SecondLoop>,
    anti_windup: bool,
    e_index: usize,
) -> LawParams<'a> {
    let (r_index, m_index) = second.map_or((0, 1), SecondLoop::indices);
    LawParams {
        r_index,
        m_index,
        e_index,
        first: first.clone(),
        second: second.map(SecondLoop::params),
        anti_windup,
    }
}

/// One axis' digital controller with its memory.
#[derive(Debug, Clone)]
pub struct AxisLaw {
    axis: Axis,
    first: FirstLoopParams,
    second: Option<SecondLoop>,
    anti_windup: bool,
    inputs: Vec<String>,
    e_index: usize,
    outputs: Vec<String>,
    mem: Memory,
    x: Vec<f64>,
    scratch: Vec<f64>,
}

impl AxisLaw {
    /// The law of `axis` with the first loop `first` and an optional second loop, with
    /// anti-windup conditioning; at rest at 0 until [`ControlLaw::reset`]. Its inputs are
    /// the second loop's (or `[r, p_m]`), then the axis' motor encoder when the first loop
    /// blends it in and the second loop does not read it already.
    pub fn new(axis: Axis, first: FirstLoopParams, second: Option<SecondLoop>) -> Self {
        let mut inputs = match &second {
            Some(k) => k.columns(axis),
            None => axis.law_columns().to_vec(),
        };
        let encoder = axis.motor_encoder_column();
        let e_index = match inputs.iter().position(|c| c == encoder) {
            Some(i) => i,
            None if first.encoder_weight != 0.0 => {
                inputs.push(encoder.to_string());
                inputs.len() - 1
            }
            // Not read without a blend (`kernel::measured_position`); any input index.
            None => 1,
        };
        let n = second.as_ref().map_or(0, SecondLoop::nstates);
        AxisLaw {
            axis,
            first,
            second,
            anti_windup: true,
            inputs,
            e_index,
            outputs: vec![format!("F_{}", axis.label())],
            mem: Memory::default(),
            x: vec![0.0; n],
            scratch: vec![0.0; n],
        }
    }

    /// The same law with the second loop's conditioning switched on or off (off only shows
    /// the windup it prevents).
    pub fn with_anti_windup(mut self, on: bool) -> Self {
        self.anti_windup = on;
        self
    }

    /// The axis.
    pub fn axis(&self) -> Axis {
        self.axis
    }

    /// The first loop.
    pub fn first_loop(&self) -> &FirstLoopParams {
        &self.first
    }

    /// The second loop, if any.
    pub fn second_loop(&self) -> Option<&SecondLoop> {
        self.second.as_ref()
    }

    /// The law's numbers for the kernel.
    pub fn params(&self) -> LawParams<'_> {
        params(&self.first, self.second.as_ref(), self.anti_windup, self.e_index)
    }

    /// One sample with everything it computes (the reference sent to the first loop, the
    /// PD part, the force, whether it clipped).
    pub fn sample(&mut self, inputs: &[f64]) -> Sample {
        let law = params(&self.first, self.second.as_ref(), self.anti_windup, self.e_index);
        kernel::step(&law, &mut self.mem, &mut self.x, &mut self.scratch, inputs, f64::sin)
    }

    /// The second loop's state (empty without one).
    pub fn state(&self) -> &[f64] {
        &self.x
    }
}

impl ControlLaw for AxisLaw {
    fn inputs(&self) -> &[String] {
        &self.inputs
    }

    fn outputs(&self) -> &[String] {
        &self.outputs
    }

    fn reset(&mut self, inputs: &[f64]) {
        let law = self.params();
        let mut mem = Memory::default();
        let mut x = vec![0.0; self.x.len()];
        kernel::reset(&law, &mut mem, &mut x, inputs);
        self.mem = mem;
        self.x = x;
    }

    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        outputs[0] = self.sample(inputs).force;
    }
}
