//! What one experiment is (which axis, which signal, the spring, the y setting, the seed) and
//! why it cannot be run; [`crate::sim::experiment`] runs it.

use crate::sim::integrator::IntegratorError;
use crate::sim::plant::Plant;
use crate::sim::prng::derive_seed;
use crate::sim::signals;
use crate::sim::Axis;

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
    #[error("the {axis} axis needs {substeps} sub-steps per sample, more than {MAX_SUBSTEPS}: a stiffness (the torsion stiffness k, .springs_kn_per_m, .{axis}.k_belt_n_per_m) is too large, a mass too small, or .integrator.max_omega_h / .integrator.min_substeps out of range")]
    TooManySubsteps {
        /// Axis.
        axis: &'static str,
        /// The sub-steps needed.
        substeps: usize,
    },
    /// A controller reads a column the simulator does not measure (with this plant).
    #[error("the {axis} axis' controller reads the column {column}, which the simulator does not measure{}: a controller of the {axis} axis reads {}", unmeasured_why(*.encoders_off), .readable.join(", "))]
    UnmeasuredInput {
        /// Axis.
        axis: &'static str,
        /// The column.
        column: String,
        /// The columns it may read: `r_<axis>`, `<axis>_m` and the encoders' when they are on.
        readable: Vec<String>,
        /// Whether the column is an encoder's and the plant's encoders are switched off.
        encoders_off: bool,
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

fn unmeasured_why(encoders_off: bool) -> &'static str {
    if encoders_off {
        " with this plant (its encoders are switched off, .encoders.enabled = false)"
    } else {
        ""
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
