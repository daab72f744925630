//! One experiment on the nonlinear XY-table: the references, the plant (both axes), the
//! camera, the first loop, optionally a second loop per axis, at 100 Hz.
//!
//! Purpose: simulate `n` samples of period T. At sample k (time kT): the camera delivers
//! `a_m[k]` (the frame of sample k−1, quantised); the second loop (if any) computes the
//! first loop's reference `u`; the first loop computes the force (eq. 4.5), clips and holds
//! it; the plant is integrated over [kT, (k+1)T) in N sub-steps (`sim::integrator`). The
//! row recorded for sample k holds `t, r, u, a_m, F, F_PD, a_e` per axis, `a_e` the true
//! end-effector position at kT.
//!
//! Every run starts at rest with every coordinate of an axis at its reference's initial
//! position. The x axis' mass matrix follows the end-effector's y (λ(y) refreshed each
//! sample).
//!
//! References: plant-model.md; thesis chapters 4–5.

use crate::sim::dynamics::{slide_masses, x_dof, x_mechanism, y_mechanism, Mechanism};
use crate::sim::first_loop::FirstLoopAxis;
use crate::sim::integrator::{substeps, AxisState, IntegratorError, Stepper};
use crate::sim::plant::Plant;
use crate::sim::prng::derive_seed;
use crate::sim::second_loop::SecondLoop;
use crate::sim::sensor::Camera;
use crate::sim::signals;
use crate::sim::Axis;
use nalgebra::{SMatrix, SVector};
use std::f64::consts::PI;

/// Where the end-effector's y goes while x is driven.
#[derive(Debug, Clone, PartialEq)]
pub enum YSetting {
    /// The x reference delayed (test signals: a circle / ellipse).
    Follow,
    /// The "var" motion of Table 5.1.
    Var,
    /// Held at this position (m).
    Fixed(f64),
}

impl YSetting {
    /// The label used in run names and sidecars: `follow`, `var` or the number.
    pub fn label(&self) -> String {
        match self {
            YSetting::Follow => "follow".into(),
            YSetting::Var => "var".into(),
            YSetting::Fixed(v) => format!("{}", v),
        }
    }
}

/// The reference signal of the driven axis.
#[derive(Debug, Clone, PartialEq)]
pub enum Signal {
    /// Identification (estimation data).
    Ident,
    /// Identification, time- and sign-reversed (validation data).
    IdentReversed,
    /// Identification in legs of one direction (the plant's `ident_<axis>_legs`).
    Legs,
    /// The legs signal, time- and sign-reversed (validation data).
    LegsReversed,
    /// Test 1: sine.
    Sine,
    /// Test 2: sweep.
    Sweep,
    /// A reference given sample by sample (from a CSV file): `name` labels it; a missing
    /// `r_y` follows the experiment's y setting.
    Series {
        /// Label (the file stem).
        name: String,
        /// x reference (m), or `None` for x held at 0 / driven by the y setting's rules.
        r_x: Option<Vec<f64>>,
        /// y reference (m).
        r_y: Option<Vec<f64>>,
    },
}

impl Signal {
    /// The label used in run names: `ident`, `ident-reversed`, `sine`, `sweep`, or the name.
    pub fn label(&self) -> String {
        match self {
            Signal::Ident => "ident".into(),
            Signal::IdentReversed => "ident-reversed".into(),
            Signal::Legs => "legs".into(),
            Signal::LegsReversed => "legs-reversed".into(),
            Signal::Sine => "sine".into(),
            Signal::Sweep => "sweep".into(),
            Signal::Series { name, .. } => name.clone(),
        }
    }

    /// The names [`Signal::from_name`] knows, for messages.
    pub const NAMES: &'static str = "ident, ident-reversed, legs, legs-reversed, sine or sweep";

    /// The signal named `ident`, `ident-reversed`, `legs`, `legs-reversed`, `sine` or
    /// `sweep`.
    pub fn from_name(name: &str) -> Option<Signal> {
        Some(match name {
            "ident" => Signal::Ident,
            "ident-reversed" => Signal::IdentReversed,
            "legs" => Signal::Legs,
            "legs-reversed" => Signal::LegsReversed,
            "sine" => Signal::Sine,
            "sweep" => Signal::Sweep,
            _ => return None,
        })
    }

    /// The default y setting for this signal: `var` for identification, `follow` otherwise.
    pub fn default_y(&self) -> YSetting {
        match self {
            Signal::Ident | Signal::IdentReversed | Signal::Legs | Signal::LegsReversed => {
                YSetting::Var
            }
            _ => YSetting::Follow,
        }
    }
}

/// One experiment: which axis is driven by which signal, the spring, the y setting, seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// The driven axis.
    pub axis: Axis,
    /// Torsion stiffness (N/m).
    pub k_n_per_m: f64,
    /// The spring's number in Table 5.1, if it was given by number.
    pub spring: Option<usize>,
    /// The y setting (used when x is driven).
    pub y: YSetting,
    /// The signal.
    pub signal: Signal,
    /// Seed of the reference's random block signal and of the noise.
    pub seed: u64,
    /// Duration (s); `None` = the signal's default.
    pub duration_s: Option<f64>,
}

/// Why an experiment cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExperimentError {
    /// A spring number not in the plant's list.
    #[error("unknown spring number {number}: the plant has springs 1 … {count}")]
    UnknownSpring {
        /// The number asked for.
        number: usize,
        /// How many springs there are.
        count: usize,
    },
    /// A torsion stiffness that is not positive, or above [`MAX_STIFFNESS_N_PER_M`].
    #[error("expected a positive torsion stiffness of at most 1e10 N/m, found {0} N/m")]
    BadStiffness(f64),
    /// A y position outside the travel.
    #[error("y = {y} m is outside the travel ±{range} m")]
    YOutOfRange {
        /// The value.
        y: f64,
        /// The plant's range.
        range: f64,
    },
    /// A duration that is shorter than two samples or longer than [`MAX_SAMPLES`].
    #[error("expected a duration of at least two samples and at most 1e7 samples, found {0} s")]
    BadDuration(f64),
    /// The legs signal of an axis whose plant has none.
    #[error(
        "the plant has no signals.ident_{axis}_legs: the legs signal is not defined for {axis}"
    )]
    NoLegsSignal {
        /// The axis.
        axis: &'static str,
    },
    /// A given reference series is empty or the wrong length.
    #[error("reference {which}: {message}")]
    BadReference {
        /// Which column.
        which: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// The stiffest torsion spring simulated: 1e10 N/m, about 4700 × the stiffest spring of
/// Table 5.1 (2.1355e6 N/m); it needs about 2800 sub-steps per sample (measured), and the
/// count grows with √k, so a larger k would run for hours instead of failing.
pub const MAX_STIFFNESS_N_PER_M: f64 = 1e10;

/// The most sub-steps per sample: 1e5 (a 12 s test at 100 Hz then takes 1.2e8 steps).
pub const MAX_SUBSTEPS: usize = 100_000;

/// The longest experiment, in samples: 1e7 (28 h at 100 Hz, about 1 GB of columns).
pub const MAX_SAMPLES: usize = 10_000_000;

impl ExperimentError {
    /// The command-line option or campaign field it concerns.
    pub fn field(&self) -> &'static str {
        match self {
            ExperimentError::UnknownSpring { .. } => "spring",
            ExperimentError::BadStiffness(_) => "k",
            ExperimentError::YOutOfRange { .. } => "y",
            ExperimentError::BadDuration(_) => "duration",
            ExperimentError::BadReference { which, .. } => which,
            ExperimentError::NoLegsSignal { .. } => "signal",
        }
    }
}

impl From<ExperimentError> for crate::Error {
    fn from(e: ExperimentError) -> Self {
        crate::Error::Input(crate::InputError::new(e.to_string()).field(e.field()))
    }
}

/// Failures of a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The experiment is invalid.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// The integrator could not be set up.
    #[error(transparent)]
    Integrator(#[from] IntegratorError),
    /// The plant is so stiff (or its integrator settings so fine) that one sample needs
    /// more than [`MAX_SUBSTEPS`] sub-steps.
    #[error("the {axis} axis needs {substeps} sub-steps per sample, more than {MAX_SUBSTEPS}: a stiffness (--k, .springs_kn_per_m, .{axis}.k_belt_n_per_m) is too large, a mass too small, or .integrator.max_omega_h / .integrator.min_substeps out of range")]
    TooManySubsteps {
        /// Axis.
        axis: &'static str,
        /// The sub-steps needed.
        substeps: usize,
    },
    /// The simulation left the finite numbers (an unstable loop).
    #[error("the simulation diverged at t = {t} s ({axis} axis): the closed loop is unstable")]
    Diverged {
        /// Time (s).
        t: f64,
        /// Axis.
        axis: &'static str,
    },
}

impl From<SimError> for crate::Error {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Experiment(e) => e.into(),
            SimError::Integrator(e) => e.into(),
            SimError::Diverged { .. } => crate::Error::Numerical(e.to_string()),
            SimError::TooManySubsteps { .. } => crate::Error::input(e.to_string()),
        }
    }
}

impl Experiment {
    /// An experiment on spring `number` of the plant.
    pub fn with_spring(
        plant: &Plant,
        number: usize,
        axis: Axis,
        y: YSetting,
        signal: Signal,
        seed: u64,
    ) -> Result<Self, ExperimentError> {
        let k = plant
            .spring(number)
            .ok_or(ExperimentError::UnknownSpring { number, count: plant.springs_n_per_m.len() })?;
        let e = Experiment {
            axis,
            k_n_per_m: k,
            spring: Some(number),
            y,
            signal,
            seed,
            duration_s: None,
        };
        e.validate(plant)?;
        Ok(e)
    }

    /// Checks the experiment against the plant.
    pub fn validate(&self, plant: &Plant) -> Result<(), ExperimentError> {
        if !(self.k_n_per_m > 0.0 && self.k_n_per_m <= MAX_STIFFNESS_N_PER_M) {
            return Err(ExperimentError::BadStiffness(self.k_n_per_m));
        }
        if let YSetting::Fixed(y) = self.y {
            if !(y.is_finite() && y.abs() <= plant.y.range_m) {
                return Err(ExperimentError::YOutOfRange { y, range: plant.y.range_m });
            }
        }
        if matches!(self.signal, Signal::Legs | Signal::LegsReversed) && self.legs(plant).is_none()
        {
            return Err(ExperimentError::NoLegsSignal { axis: self.axis.label() });
        }
        let dt = plant.sample_time_s;
        if let Some(d) = self.duration_s {
            if !(d >= 2.0 * dt && d <= MAX_SAMPLES as f64 * dt) {
                return Err(ExperimentError::BadDuration(d));
            }
        }
        let d = self.duration(plant);
        if d.is_nan() || d > MAX_SAMPLES as f64 * dt {
            return Err(ExperimentError::BadDuration(d));
        }
        if let Signal::Series { r_x, r_y, .. } = &self.signal {
            let len = r_x.as_ref().or(r_y.as_ref()).map(Vec::len);
            match len {
                None | Some(0 | 1) => {
                    return Err(ExperimentError::BadReference {
                        which: "r_x",
                        message: "expected a column r_x or r_y with at least two samples".into(),
                    })
                }
                Some(n) => {
                    if let (Some(x), Some(y)) = (r_x, r_y) {
                        if x.len() != y.len() {
                            return Err(ExperimentError::BadReference {
                                which: "r_y",
                                message: format!("{} samples, r_x has {n}", y.len()),
                            });
                        }
                    }
                }
            }
            if let Some(y) = r_y {
                if let Some((i, v)) = y.iter().enumerate().find(|(_, v)| v.abs() > plant.y.range_m)
                {
                    return Err(ExperimentError::BadReference {
                        which: "r_y",
                        message: format!(
                            "sample {i}: {v} m is outside the travel ±{} m",
                            plant.y.range_m
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The torsion stiffness in kN/m as written in names (`4.6`, `2135.5`).
    pub fn k_label(&self) -> String {
        format!("{}", (self.k_n_per_m * 1e3).round() / 1e6)
    }

    /// The deterministic run name, e.g. `x-k4.6-yvar-ident` or `y-k4.6-ident`.
    pub fn name(&self) -> String {
        match self.axis {
            Axis::X => format!("x-k{}-y{}-{}", self.k_label(), self.y.label(), self.signal.label()),
            Axis::Y => format!("y-k{}-{}", self.k_label(), self.signal.label()),
        }
    }

    /// The duration in s: the one given, or the signal's default (the plant's ident or test
    /// duration, or the length of a given reference series).
    pub fn duration(&self, plant: &Plant) -> f64 {
        let sig = &plant.signals;
        let default_duration = match &self.signal {
            Signal::Ident | Signal::IdentReversed => match self.axis {
                Axis::X => sig.ident_x.duration_s,
                Axis::Y => sig.ident_y.duration_s,
            },
            Signal::Legs | Signal::LegsReversed => self.legs(plant).map_or(0.0, |l| l.duration_s),
            Signal::Sine | Signal::Sweep => sig.test.duration_s,
            Signal::Series { r_x, r_y, .. } => {
                r_x.as_ref().or(r_y.as_ref()).map_or(0, Vec::len) as f64 * plant.sample_time_s
            }
        };
        self.duration_s.unwrap_or(default_duration)
    }

    /// The references `(r_x, r_y)` of the experiment, one value per sample.
    pub fn references(&self, plant: &Plant) -> (Vec<f64>, Vec<f64>) {
        self.references_for(plant, false)
    }

    /// The references with (`two_loop`) or without a second loop closed: an identification
    /// experiment on the two-loop system uses the plant's `ident_<axis>_two_loop` signal
    /// when it has one. The thesis' block signal steps the reference's velocity every
    /// 30 ms; a second loop's prefilter passes those steps to the PD loop amplified by its
    /// feed-through (≈ 12 for the default x design), and the force sits at its limit.
    pub fn references_for(&self, plant: &Plant, two_loop: bool) -> (Vec<f64>, Vec<f64>) {
        let dt = plant.sample_time_s;
        let sig = &plant.signals;
        let ident_params = match (self.axis, two_loop) {
            (Axis::X, true) => sig.ident_x_two_loop.as_ref().unwrap_or(&sig.ident_x),
            (Axis::Y, true) => sig.ident_y_two_loop.as_ref().unwrap_or(&sig.ident_y),
            (Axis::X, false) => &sig.ident_x,
            (Axis::Y, false) => &sig.ident_y,
        };
        let n = signals::sample_count(self.duration(plant), dt);
        let ident_seed = derive_seed(self.seed, "ident");
        let legs = |two_loop: bool| match self.legs(plant) {
            Some(l) => signals::legs(l, dt, n, ident_seed, two_loop),
            None => vec![0.0; n],
        };
        let driven = match &self.signal {
            Signal::Ident => signals::ident(ident_params, dt, n, ident_seed),
            Signal::IdentReversed => {
                signals::reversed(&signals::ident(ident_params, dt, n, ident_seed))
            }
            Signal::Legs => legs(two_loop),
            Signal::LegsReversed => signals::reversed(&legs(two_loop)),
            Signal::Sine => signals::test_sine(&sig.test, dt, n),
            Signal::Sweep => signals::test_sweep(&sig.test, dt, n),
            Signal::Series { r_x, r_y, .. } => {
                let pick = |v: &Option<Vec<f64>>| {
                    v.as_ref().map(|v| (0..n).map(|k| v[k.min(v.len() - 1)]).collect::<Vec<_>>())
                };
                let (rx, ry) = (pick(r_x), pick(r_y));
                return match self.axis {
                    Axis::Y => {
                        (rx.unwrap_or_else(|| vec![0.0; n]), ry.unwrap_or_else(|| vec![0.0; n]))
                    }
                    Axis::X => {
                        let rx = rx.unwrap_or_else(|| vec![0.0; n]);
                        let ry = ry.unwrap_or_else(|| self.y_reference(plant, &rx));
                        (rx, ry)
                    }
                };
            }
        };
        match self.axis {
            Axis::X => {
                let ry = self.y_reference(plant, &driven);
                (driven, ry)
            }
            Axis::Y => (vec![0.0; n], driven),
        }
    }

    /// The plant's legs signal for the driven axis, if it has one.
    fn legs<'p>(&self, plant: &'p Plant) -> Option<&'p crate::sim::plant::LegsSignal> {
        match self.axis {
            Axis::X => plant.signals.ident_x_legs.as_ref(),
            Axis::Y => plant.signals.ident_y_legs.as_ref(),
        }
    }

    fn y_reference(&self, plant: &Plant, r_x: &[f64]) -> Vec<f64> {
        let dt = plant.sample_time_s;
        match self.y {
            YSetting::Follow => signals::delayed(r_x, plant.signals.test.y_delay_s, dt),
            YSetting::Var => signals::y_var(&plant.signals.y_var, dt, r_x.len()),
            YSetting::Fixed(v) => vec![v; r_x.len()],
        }
    }
}

/// The recorded signals of one axis, one value per sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AxisTrace {
    /// Two-loop reference r (m).
    pub r: Vec<f64>,
    /// First-loop reference u (m) (= r without a second loop).
    pub u: Vec<f64>,
    /// Measured position a_m (m): quantised, delayed.
    pub m: Vec<f64>,
    /// Applied force F after clipping (N).
    pub f: Vec<f64>,
    /// The PD part of the first-loop force (N).
    pub f_pd: Vec<f64>,
    /// True end-effector position a_e (m).
    pub e: Vec<f64>,
}

impl AxisTrace {
    fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        AxisTrace { r: v(), u: v(), m: v(), f: v(), f_pd: v(), e: v() }
    }

    /// RMS of the tracking error `r − a_m` over all samples (m), the thesis' Fig. 4.3 figure.
    pub fn rms_tracking_error(&self) -> f64 {
        rms(self.r.iter().zip(&self.m).map(|(r, m)| r - m))
    }

    /// RMS of `r − a_e` (true position, no camera latency) (m).
    pub fn rms_true_error(&self) -> f64 {
        rms(self.r.iter().zip(&self.e).map(|(r, e)| r - e))
    }
}

fn rms(it: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in it {
        s += v * v;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// What a simulation returns.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// x axis.
    pub x: AxisTrace,
    /// y axis.
    pub y: AxisTrace,
    /// Samples at which the force was clipped, `[x, y]`.
    pub clips: [usize; 2],
    /// Sub-steps per sample `[x, y]`.
    pub substeps: [usize; 2],
    /// The integration steps h `[x, y]` (s).
    pub h_s: [f64; 2],
    /// Warnings (clipping, conditioning, range).
    pub warnings: Vec<String>,
}

/// Options of a simulation that are not part of the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Multiplies the number of sub-steps (2 halves the step; for convergence checks).
    pub substep_factor: usize,
    /// Hanus conditioning of the second loop when the first loop clips (default on; off
    /// shows the windup it prevents).
    pub anti_windup: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions { substep_factor: 1, anti_windup: true }
    }
}

/// The fixed parts of one axis for `N` coordinates (the x mass matrix's slide block varies).
struct AxisSim<const N: usize> {
    m0: SMatrix<f64, N, N>,
    c: SMatrix<f64, N, N>,
    k: SMatrix<f64, N, N>,
    b: SVector<f64, N>,
    contacts: Vec<usize>,
    /// Friction of each contact: mean W̄, ripple, period.
    friction: Vec<(f64, f64, f64)>,
    /// Indices of the slides (x axis): the slide block of M depends on λ.
    slides: Option<[usize; 2]>,
    output: SVector<f64, N>,
    stepper: Stepper<N>,
    state: AxisState<N>,
    lambda: f64,
    h: f64,
}

impl<const N: usize> AxisSim<N> {
    fn new(
        mech: &Mechanism,
        slides: Option<[usize; 2]>,
        friction: Vec<(f64, f64, f64)>,
        h: f64,
        initial: f64,
        lambda: f64,
    ) -> Result<Self, IntegratorError> {
        let m = SMatrix::<f64, N, N>::from_fn(|i, j| mech.m[(i, j)]);
        let mut m0 = m;
        if let Some([i, j]) = slides {
            for (a, b) in [(i, i), (i, j), (j, i), (j, j)] {
                m0[(a, b)] = 0.0;
            }
        }
        let c = SMatrix::<f64, N, N>::from_fn(|i, j| mech.c[(i, j)]);
        let k = SMatrix::<f64, N, N>::from_fn(|i, j| mech.k[(i, j)]);
        let b = SVector::<f64, N>::from_fn(|i, _| mech.b[i]);
        let contacts = if friction.is_empty() { Vec::new() } else { mech.contacts.clone() };
        let stepper = Stepper::from_matrices(&m, &c, &k, &b, &contacts, h)?;
        let output = SVector::<f64, N>::from_fn(|i, _| mech.output[i]);
        Ok(AxisSim {
            m0,
            c,
            k,
            b,
            contacts,
            friction,
            slides,
            output,
            stepper,
            state: AxisState::at_rest(initial),
            lambda,
            h,
        })
    }

    /// Refreshes the λ-dependent mass matrix and output (x axis).
    fn set_lambda(&mut self, plant: &Plant, lambda: f64) -> Result<(), IntegratorError> {
        let Some([i, j]) = self.slides else { return Ok(()) };
        if lambda == self.lambda {
            return Ok(());
        }
        let s = slide_masses(plant, lambda);
        let mut m = self.m0;
        m[(i, i)] += s[0][0];
        m[(i, j)] += s[0][1];
        m[(j, i)] += s[1][0];
        m[(j, j)] += s[1][1];
        self.stepper =
            Stepper::from_matrices(&m, &self.c, &self.k, &self.b, &self.contacts, self.h)?;
        self.output[i] = 1.0 - lambda;
        self.output[j] = lambda;
        self.lambda = lambda;
        Ok(())
    }

    fn position(&self) -> f64 {
        self.output.dot(&self.state.q)
    }

    fn advance(&mut self, force: f64, substeps: usize) {
        for _ in 0..substeps {
            let mut w = [0.0; 2];
            for (slot, (&ci, &(mean, ripple, period))) in
                self.contacts.iter().zip(&self.friction).enumerate()
            {
                w[slot] = mean * (1.0 + ripple * (2.0 * PI * self.state.q[ci] / period).sin());
            }
            self.stepper.step(&mut self.state, force, w);
        }
    }
}

enum XSim {
    Four(Box<AxisSim<4>>),
    Two(Box<AxisSim<2>>),
}

impl XSim {
    fn position(&self) -> f64 {
        match self {
            XSim::Four(a) => a.position(),
            XSim::Two(a) => a.position(),
        }
    }
    fn set_lambda(&mut self, plant: &Plant, lambda: f64) -> Result<(), IntegratorError> {
        match self {
            XSim::Four(a) => a.set_lambda(plant, lambda),
            XSim::Two(a) => a.set_lambda(plant, lambda),
        }
    }
    fn advance(&mut self, force: f64, substeps: usize) {
        match self {
            XSim::Four(a) => a.advance(force, substeps),
            XSim::Two(a) => a.advance(force, substeps),
        }
    }
}

/// The numbers of sub-steps per sample `[x, y]` for torsion stiffness `k` (see
/// `sim::integrator`): from each axis' highest undamped mode (x: over the y range).
pub fn substeps_for(plant: &Plant, k_n_per_m: f64) -> [usize; 2] {
    let range = plant.y.range_m;
    let w_y = y_mechanism(plant).max_natural_frequency().unwrap_or(0.0);
    let mut w_x: f64 = 0.0;
    for i in 0..=4 {
        let y = -range + 2.0 * range * i as f64 / 4.0;
        let mech = x_mechanism(plant, k_n_per_m, plant.lambda(y));
        w_x = w_x.max(mech.max_natural_frequency().unwrap_or(0.0));
    }
    let s = &plant.integrator;
    [w_x, w_y].map(|w| substeps(plant.sample_time_s, w, s.max_omega_h, s.min_substeps))
}

/// Runs an experiment with optional second loops `(axis, controller)` (at most one per axis).
pub fn simulate(
    plant: &Plant,
    exp: &Experiment,
    second_loops: &[(Axis, SecondLoop)],
    options: &SimOptions,
) -> Result<RunResult, SimError> {
    exp.validate(plant)?;
    let dt = plant.sample_time_s;
    let (r_x, r_y) = exp.references_for(plant, !second_loops.is_empty());
    let n = r_x.len();
    let nsub = substeps_for(plant, exp.k_n_per_m).map(|n| n * options.substep_factor.max(1));
    for (axis, &substeps) in ["x", "y"].iter().zip(&nsub) {
        if substeps > MAX_SUBSTEPS {
            return Err(SimError::TooManySubsteps { axis, substeps });
        }
    }
    let [hx, hy] = nsub.map(|n| dt / n as f64);
    let mut warnings = Vec::new();

    let (x0, y0) = (r_x[0], r_y[0]);
    let lambda0 = plant.lambda(y0);
    let fx = &plant.x;
    let x_friction = if plant.friction {
        vec![
            (fx.friction_mean_n[0], fx.friction_ripple, fx.friction_ripple_period_m),
            (fx.friction_mean_n[1], fx.friction_ripple, fx.friction_ripple_period_m),
        ]
    } else {
        Vec::new()
    };
    let y_friction = if plant.friction {
        vec![(plant.y.friction_mean_n, plant.y.friction_ripple, plant.y.friction_ripple_period_m)]
    } else {
        Vec::new()
    };
    let xm = x_mechanism(plant, exp.k_n_per_m, lambda0);
    let mut xsim = if x_dof(plant) == 4 {
        XSim::Four(Box::new(AxisSim::new(&xm, Some([2, 3]), x_friction, hx, x0, lambda0)?))
    } else {
        XSim::Two(Box::new(AxisSim::new(&xm, Some([0, 1]), x_friction, hx, x0, lambda0)?))
    };
    let mut ysim = AxisSim::<2>::new(&y_mechanism(plant), None, y_friction, hy, y0, 0.0)?;

    let noise_x = derive_seed(exp.seed, &format!("{}/noise-x", exp.name()));
    let noise_y = derive_seed(exp.seed, &format!("{}/noise-y", exp.name()));
    let mut cams =
        [Camera::new(&plant.sensor, x0, noise_x), Camera::new(&plant.sensor, y0, noise_y)];
    let fl = &plant.first_loop;
    // Each first loop starts at rest with the camera's frame of the rest position as its
    // previous measurement, so that sample 0 sees no velocity (and no compensation).
    let (xm0, ym0) = (cams[0].quantise(x0), cams[1].quantise(y0));
    let mut loops = [
        FirstLoopAxis::new(&fl.x, plant.x.force_limit_n, dt, x0, xm0, plant.friction),
        FirstLoopAxis::new(&fl.y, plant.y.force_limit_n, dt, y0, ym0, plant.friction),
    ];
    let mut outer: [Option<SecondLoop>; 2] = [None, None];
    for (axis, k) in second_loops {
        let i = axis.index();
        let mut k = k.clone();
        let (r0, a0) = if i == 0 { (x0, cams[0].quantise(x0)) } else { (y0, cams[1].quantise(y0)) };
        k.start_at_rest(r0, a0);
        if !k.is_conditioned() {
            warnings.push(format!(
                "{} controller has no feed-through from r to u: run without anti-windup conditioning",
                axis.label()
            ));
        }
        outer[i] = Some(k);
    }

    let refs = [&r_x, &r_y];
    let mut traces = [AxisTrace::with_capacity(n), AxisTrace::with_capacity(n)];
    let mut t = Vec::with_capacity(n);
    let mut clips = [0usize; 2];
    let mut max_abs_y: f64 = 0.0;
    #[allow(clippy::needless_range_loop)] // k indexes both references and is the sample number
    for k in 0..n {
        let tk = k as f64 * dt;
        t.push(tk);
        let pos = [xsim.position(), ysim.position()];
        let mut forces = [0.0; 2];
        for i in 0..2 {
            let a_e = pos[i];
            if !a_e.is_finite() || a_e.abs() > 1e6 {
                return Err(SimError::Diverged { t: tk, axis: if i == 0 { "x" } else { "y" } });
            }
            let a_m = cams[i].measure(a_e);
            let r = refs[i][k];
            let (u, controller_sample) = match &outer[i] {
                Some(c) if k % c.ratio() == 0 => (c.output(r, a_m), true),
                Some(c) => (c.held(), false),
                None => (r, false),
            };
            let out = loops[i].update(u, a_m);
            if out.clipped {
                clips[i] += 1;
            }
            if let Some(c) = outer[i].as_mut() {
                if controller_sample {
                    let realised = if out.clipped && c.is_conditioned() && options.anti_windup {
                        Some(loops[i].realisable_reference(&out))
                    } else {
                        None
                    };
                    c.update(r, a_m, u, realised);
                }
            }
            let tr = &mut traces[i];
            tr.r.push(r);
            tr.u.push(u);
            tr.m.push(a_m);
            tr.f.push(out.force);
            tr.f_pd.push(out.f_pd);
            tr.e.push(a_e);
            forces[i] = out.force;
        }
        max_abs_y = max_abs_y.max(pos[1].abs());
        xsim.set_lambda(plant, plant.lambda(pos[1]))?;
        xsim.advance(forces[0], nsub[0]);
        ysim.advance(forces[1], nsub[1]);
    }
    for (i, &c) in clips.iter().enumerate() {
        if c > 0 {
            let limit = if i == 0 { plant.x.force_limit_n } else { plant.y.force_limit_n };
            warnings.push(format!(
                "{} force clipped at ±{limit} N in {c} of {n} samples",
                if i == 0 { "x" } else { "y" }
            ));
        }
    }
    if max_abs_y > plant.y.range_m + 0.01 {
        warnings.push(format!(
            "the end-effector reached y = ±{max_abs_y:.4} m, beyond the travel ±{} m",
            plant.y.range_m
        ));
    }
    let [x, y] = traces;
    Ok(RunResult { t, x, y, clips, substeps: nsub, h_s: [hx, hy], warnings })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;
    use crate::lti::StateSpace;
    use crate::sim::dynamics::tests::default_plant;
    use crate::sim::linearize;
    use nalgebra::Complex;

    fn run(plant: &Plant, spring: usize, y: YSetting, signal: Signal, factor: usize) -> RunResult {
        let e = Experiment::with_spring(plant, spring, Axis::X, y, signal, 1).unwrap();
        simulate(plant, &e, &[], &SimOptions { substep_factor: factor, ..SimOptions::default() })
            .unwrap()
    }

    #[test]
    fn first_loop_test_1_rms_errors_are_in_the_bands_of_plant_model_md() {
        // plant-model.md table: x test 1 RMS 50–100 mm (reference simulation ≈ 80 mm, peak
        // force 115 N); y test 1 RMS 2–5 mm (reference ≈ 3.5 mm). Error = r − a_m (Fig. 4.3).
        let p = default_plant();
        for spring in [7, 1] {
            let r = run(&p, spring, YSetting::Follow, Signal::Sine, 1);
            let (ex, ey) = (r.x.rms_tracking_error(), r.y.rms_tracking_error());
            assert!((0.050..0.100).contains(&ex), "spring {spring}: x {ex}");
            assert!((0.002..0.005).contains(&ey), "spring {spring}: y {ey}");
            assert_eq!(r.clips, [0, 0]);
        }
    }

    #[test]
    fn conditioning_against_windup_pays_on_a_saturated_start() {
        // A sine of 0.3 m at 2.75 rad/s that starts at full velocity (0.83 m/s, no raised
        // cosine) saturates F_x at the start; a PI second loop u = r + 3(r − a_m) + 6∫(r − a_m)
        // winds up there without Hanus' conditioning. Measured: RMS 33.5 mm conditioned,
        // 37.6 mm unconditioned (the H∞ controller of iteration 1: 12.0 against 14.1 mm at
        // 0.2 m). The test asks for at least 5 % and that both runs clip.
        let p = default_plant();
        let t = 0.01;
        let pi = StateSpace::new(
            Mat::from_element(1, 1, 1.0),
            Mat::from_row_slice(1, 2, &[6.0 * t, -6.0 * t]),
            Mat::from_element(1, 1, 1.0),
            Mat::from_row_slice(1, 2, &[4.0, -3.0]),
            crate::lti::TimeBase::Discrete { dt: t },
        )
        .unwrap();
        let k = SecondLoop::new(&pi, p.sample_time_s).unwrap();
        assert!(k.is_conditioned());
        let n = 1200;
        let r_x: Vec<f64> = (0..n).map(|i| 0.3 * (2.75 * i as f64 * t).sin()).collect();
        let exp = Experiment {
            axis: Axis::X,
            k_n_per_m: 4600.0,
            spring: None,
            y: YSetting::Fixed(0.0),
            signal: Signal::Series { name: "step-start".into(), r_x: Some(r_x), r_y: None },
            seed: 1,
            duration_s: None,
        };
        let with = |anti_windup: bool| {
            let opts = SimOptions { anti_windup, ..SimOptions::default() };
            simulate(&p, &exp, &[(Axis::X, k.clone())], &opts).unwrap()
        };
        let (on, off) = (with(true), with(false));
        assert!(on.clips[0] > 0 && off.clips[0] > 0, "{:?} {:?}", on.clips, off.clips);
        let (e_on, e_off) = (on.x.rms_tracking_error(), off.x.rms_tracking_error());
        assert!(e_on < 0.95 * e_off, "conditioned {e_on} vs unconditioned {e_off}");
    }

    #[test]
    fn halving_the_step_changes_the_rms_errors_by_less_than_one_percent() {
        // Issue 3, "Convergence": stiffest and softest spring, both test signals' worst case
        // (sine; y follows); halving h (twice the sub-steps).
        let p = default_plant();
        for spring in [1, 7] {
            let a = run(&p, spring, YSetting::Follow, Signal::Sine, 1);
            let b = run(&p, spring, YSetting::Follow, Signal::Sine, 2);
            assert_eq!(b.substeps, a.substeps.map(|n| 2 * n));
            for (ea, eb) in [
                (a.x.rms_tracking_error(), b.x.rms_tracking_error()),
                (a.y.rms_tracking_error(), b.y.rms_tracking_error()),
                (a.x.rms_true_error(), b.x.rms_true_error()),
            ] {
                assert!((ea - eb).abs() < 0.01 * eb, "spring {spring}: {ea} vs {eb}");
            }
        }
    }

    /// A reference that moves 0 → `to` with a raised cosine over 2 s and then holds.
    fn move_and_hold(p: &Plant, to: f64, seconds: f64) -> Signal {
        let n = signals::sample_count(seconds, p.sample_time_s);
        let r = (0..n).map(|k| to * signals::raised_cosine(k as f64 * 0.01, 2.0)).collect();
        Signal::Series { name: "move".into(), r_x: Some(r), r_y: None }
    }

    #[test]
    fn the_end_effector_stops_short_when_the_pd_force_cannot_beat_friction() {
        // Thesis 5.1.1 (Fig. 5.2): at rest the compensation W_c sign(v_m) is off, the PD must
        // overcome the full friction (35 N ± 20 %); with P = 360 N/m a static error up to
        // ≈ 0.1 m remains. Friction off: the error vanishes (to the camera's resolution).
        let p = default_plant();
        let e = |plant: &Plant| {
            let exp = Experiment {
                axis: Axis::X,
                k_n_per_m: 4600.0,
                spring: None,
                y: YSetting::Fixed(0.0),
                signal: move_and_hold(plant, 0.2, 12.0),
                seed: 1,
                duration_s: None,
            };
            simulate(plant, &exp, &[], &SimOptions::default()).unwrap()
        };
        let r = e(&p);
        let n = r.t.len();
        // At rest over the last 3 s: the true position does not change at all.
        let last = &r.x.e[n - 300..];
        assert!(last.iter().all(|&v| v == last[0]), "still moving: {} … {}", last[0], last[299]);
        // The static error is well above the camera's 0.07 mm and within what friction can
        // hold against the PD: P |e| ≤ max W_x1 + W_x2 = 35 N × 1.2.
        let err = (0.2 - last[0]).abs();
        let w_max = 35.0 * 1.2;
        assert!(err > 1e-3 && err * p.first_loop.x.p() <= w_max, "static error {err}");
        let mut free = p.clone();
        free.friction = false;
        let r = e(&free);
        let err_free = (0.2 - r.x.e[n - 1]).abs();
        assert!(err_free < 1e-3, "{err_free}");
    }

    #[test]
    fn same_seed_same_run_different_seed_different_noise() {
        let mut p = default_plant();
        p.sensor.noise = true;
        let mut e =
            Experiment::with_spring(&p, 4, Axis::X, YSetting::Var, Signal::Ident, 5).unwrap();
        e.duration_s = Some(3.0);
        let a = simulate(&p, &e, &[], &SimOptions::default()).unwrap();
        let b = simulate(&p, &e, &[], &SimOptions::default()).unwrap();
        assert_eq!(a, b);
        e.seed = 6;
        let c = simulate(&p, &e, &[], &SimOptions::default()).unwrap();
        assert_ne!(a.x.m, c.x.m);
        assert_ne!(a.x.r, c.x.r);
    }

    /// The Fourier coefficient of `v` at ω over the samples `from..` (whole periods).
    fn fourier(v: &[f64], omega: f64, from: usize, dt: f64) -> Complex<f64> {
        let period = (2.0 * std::f64::consts::PI / omega / dt).round() as usize;
        let len = (v.len() - from) / period * period;
        let mut s = Complex::new(0.0, 0.0);
        for (i, &x) in v[from..from + len].iter().enumerate() {
            let t = (from + i) as f64 * dt;
            s += Complex::new(0.0, -omega * t).exp() * x;
        }
        s / len as f64
    }

    #[test]
    fn simulated_frequency_response_shows_the_torsion_and_belt_peaks() {
        // plant-model.md table: end-effector / rigid body at k = 4.6 kN/m: torsion peak
        // +13.5 dB at 24.9 rad/s at y = +0.25, ≥ 6 dB smaller at −0.25; belt peak +13.6 dB at
        // 69 rad/s at y = −0.25. Here from simulated data (friction and quantiser off, a sine u
        // through the first loop, X_e(ω)/F(ω) after the transient) against the linearisation.
        let mut p = default_plant();
        p.friction = false;
        p.sensor.quantise = false;
        let ratio_db = |y: f64, omega: f64| {
            let n = 800;
            let u: Vec<f64> = (0..n)
                .map(|k| {
                    0.002
                        * signals::raised_cosine(k as f64 * 0.01, 0.5)
                        * (omega * k as f64 * 0.01).sin()
                })
                .collect();
            let exp = Experiment {
                axis: Axis::X,
                k_n_per_m: 4600.0,
                spring: None,
                y: YSetting::Fixed(y),
                signal: Signal::Series { name: "sine".into(), r_x: Some(u), r_y: None },
                seed: 1,
                duration_s: None,
            };
            let r = simulate(&p, &exp, &[], &SimOptions::default()).unwrap();
            // Start after 4 s: the slowest closed-loop pole (|z| = 0.978) has decayed 1e-4.
            let g = fourier(&r.x.e, omega, 400, 0.01) / fourier(&r.x.f, omega, 400, 0.01);
            // ZOH: the staircase force's fundamental is sinc(ωT/2) e^{−jωT/2} of its samples'.
            let h = omega * 0.005;
            let zoh = h.sin() / h;
            20.0 * (g.norm() / zoh * 39.4 * omega * omega).log10()
        };
        let lin_db = |y: f64, omega: f64| {
            let s = linearize::plant_x(&p, 4600.0, y).unwrap();
            let n = s.nstates();
            let m = nalgebra::DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
                Complex::new(0.0, if i == j { omega } else { 0.0 }) - Complex::new(s.a[(i, j)], 0.0)
            });
            let x = m.lu().solve(&s.b.map(|v| Complex::new(v, 0.0))).unwrap();
            let g: Complex<f64> = (0..n).map(|j| x[(j, 0)] * s.c[(0, j)]).sum();
            20.0 * (g.norm() * 39.4 * omega * omega).log10()
        };
        let torsion_plus = ratio_db(0.25, 24.9);
        let torsion_minus = ratio_db(-0.25, 24.9);
        let belt_minus = ratio_db(-0.25, 69.0);
        assert!(torsion_plus > 10.0, "{torsion_plus}");
        assert!(torsion_plus - torsion_minus >= 6.0, "{torsion_plus} vs {torsion_minus}");
        assert!(belt_minus > 10.0, "{belt_minus}");
        // Simulator and linearisation agree: the integrator's (ωh)²/12 frequency warp at
        // h = 1 ms is 0.005 % at 25 rad/s; 0.2 dB covers the sampled Fourier estimate.
        for (sim, lin) in [
            (torsion_plus, lin_db(0.25, 24.9)),
            (torsion_minus, lin_db(-0.25, 24.9)),
            (belt_minus, lin_db(-0.25, 69.0)),
        ] {
            assert!((sim - lin).abs() < 0.2, "{sim} vs {lin}");
        }
    }
}
