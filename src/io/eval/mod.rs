//! The `eval` artifact (what `xytable evaluate` writes): per test case the first-loop and
//! two-loop tracking figures and stability verdicts, the linearised stability check over
//! every spring and fixed y, the robust-stability check against identified models, and a
//! summary of the improvement per axis and signal.
//!
//! Output only (the pipeline reads it into the report, through `io::report`'s view). The
//! evaluation's results are `eval`'s domain types; what is in the file are their mirrors here
//! ([`cases`], [`checks`]), each converted from its domain type with `From`, field for field.
//! Figures that can be undefined (a diverged run's RMS) are written as `null`.

pub mod cases;
pub mod checks;

pub use cases::{
    AxisMetricsWire, CaseEvaluationWire, EvalOptionsWire, LoopEvaluationWire, VerdictOptionsWire,
    VerdictWire,
};
pub use checks::{
    CertificateWire, DampingWire, LinearCheckWire, LoopMarginsWire, PoleFigureWire, RobustCheckWire,
};

use crate::io::artifact::Provenance;
use serde::{Deserialize, Serialize};

/// The `eval` artifact.
#[derive(Debug, Clone, Serialize)]
pub struct EvalWire {
    /// Always `"eval"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// The plant file.
    pub plant: String,
    /// The test campaign file.
    pub campaign: String,
    /// The controllers evaluated.
    pub controllers: Vec<ControllerSummary>,
    /// The evaluation's parameters (start-up, verdict tolerances).
    pub options: EvalOptionsWire,
    /// True when every two-loop run, linearised check and robust check is stable.
    pub all_stable: bool,
    /// Names of the runs whose two-loop verdict is not stable.
    pub unstable_cases: Vec<String>,
    /// Names of the runs whose first-loop-alone verdict is not stable (the machine's own
    /// loop hunting or saturating: not the second loop's doing, so not in `all_stable`).
    pub first_loop_unstable_cases: Vec<String>,
    /// Models the controllers are not stable with.
    pub robust_failures: Vec<String>,
    /// Linearised cases that are not stable with the controllers.
    pub linear_failures: Vec<String>,
    /// Linearised cases where the first loop alone is not stable (friction-free): the
    /// method's premise — a second loop added to a stable first loop, designed from models
    /// of it — does not hold there, and no certificate can; the first loop must be retuned.
    pub first_loop_linear_failures: Vec<String>,
    /// True when `all_stable` and every certificate holds (damping, delay margin).
    pub all_checks_passed: bool,
    /// Per axis with a controller: the margins against the requirements.
    pub certificates: Vec<CertificateWire>,
    /// Improvement (first-loop RMS / two-loop RMS) per axis and signal.
    pub summary: Vec<AxisSummary>,
    /// The test cases.
    pub cases: Vec<CaseEvaluationWire>,
    /// The stability campaign's cases (if one was given).
    pub stability_cases: Vec<CaseEvaluationWire>,
    /// The linearised (friction-free) first and two-loop systems' pole figures.
    pub linear: Vec<LinearCheckWire>,
    /// The controllers closed with every identified model.
    pub robust: Vec<RobustCheckWire>,
    /// Where it came from.
    pub provenance: Option<Provenance>,
    /// Warnings (clipping, unconditioned controllers, …).
    pub warnings: Vec<String>,
}

/// A controller as evaluated.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerSummary {
    /// The file.
    pub file: String,
    /// Its axis.
    pub axis: String,
    /// The γ recorded in it: its closed-loop γ with the generalized plant of the design it
    /// was delivered for.
    pub gamma: f64,
    /// Its iteration.
    pub iteration: u32,
    /// The iteration it was kept from, when its iteration kept the previous controller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kept_from_iteration: Option<u32>,
    /// Its number of states.
    pub order: usize,
    /// Its sample time (s).
    pub dt: f64,
    /// Whether the simulator can condition it against windup (feed-through from r).
    pub conditioned: bool,
}

/// The improvement over the cases of one signal.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SignalSummary {
    /// The signal (`sine`, `sweep`).
    pub signal: String,
    /// How many cases: every test case of the signal (moving and held).
    pub cases: usize,
    /// Of them, the cases in which this axis' reference is constant (a fixed y while x is
    /// driven): judged by the error at rest, not by an improvement ratio (the first loop
    /// alone holds them exactly where it started).
    #[serde(default)]
    pub held_cases: usize,
    /// The smallest first-loop / two-loop RMS ratio of the true error `r − a_e` over the
    /// moving cases (null when every case is held).
    #[serde(deserialize_with = "null_as_nan")]
    pub min_improvement: f64,
    /// The largest ratio (null when every case is held).
    #[serde(deserialize_with = "null_as_nan")]
    pub max_improvement: f64,
    /// The smallest ratio of the camera figure `r − a_m` (the thesis' measure, which includes
    /// the camera's one-frame latency).
    #[serde(default, deserialize_with = "null_as_nan")]
    pub min_measured_improvement: f64,
    /// The case with the smallest ratio.
    pub worst_case: String,
    /// The largest two-loop RMS error (m).
    pub max_two_loop_rms_m: f64,
    /// The largest first-loop RMS error (m).
    pub max_first_loop_rms_m: f64,
    /// The largest positioning error at rest with both loops, `|r − a_e|` at the end of the
    /// hold, over every case (m).
    #[serde(default)]
    pub max_rest_error_two_loop_m: f64,
    /// The same with the first loop alone (m).
    #[serde(default)]
    pub max_rest_error_first_loop_m: f64,
    /// Over the held cases (the axis' reference constant): the largest excess of the
    /// two-loop rest error over the first loop's in one case (m), positive where the second
    /// loop holds the position worse; 0 without held cases.
    #[serde(default)]
    pub max_rest_error_excess_m: f64,
    /// The held case with that excess (empty without held cases).
    #[serde(default)]
    pub worst_rest_case: String,
}

/// A number that is written as `null` when it is not finite, read back as NaN.
fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The summary of one axis.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AxisSummary {
    /// `x` or `y`.
    pub axis: String,
    /// Per signal.
    pub signals: Vec<SignalSummary>,
}
