//! The `eval` artifact's test cases on the wire: the evaluation's options, each case with the
//! first loop alone and with the second loop, each axis' tracking figures and stability
//! verdict. Mirrors of `eval::case`, `eval::metrics` and `eval::verdict`, written field for
//! field in the domain types' order.

use crate::eval::case::{CaseEvaluation, EvalOptions, LoopEvaluation};
use crate::eval::metrics::AxisMetrics;
use crate::eval::verdict::{Verdict, VerdictOptions};
use serde::Serialize;

/// The evaluation's parameters on the wire (`eval::case::EvalOptions`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalOptionsWire {
    /// The start-up excluded from `rms_after_startup_m` (s): the raised-cosine fade-in.
    pub startup_s: f64,
    /// The stability verdict's parameters.
    pub verdict: VerdictOptionsWire,
}

impl From<&EvalOptions> for EvalOptionsWire {
    fn from(o: &EvalOptions) -> Self {
        EvalOptionsWire { startup_s: o.startup_s, verdict: (&o.verdict).into() }
    }
}

/// The stability verdict's parameters on the wire (`eval::verdict::VerdictOptions`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerdictOptionsWire {
    /// Length of the hold appended to the test signal (s).
    pub hold_s: f64,
    /// The judged window at the end of the hold (s).
    pub window_s: f64,
    /// Peak-to-peak motion allowed in the window (m).
    pub oscillation_m: f64,
    /// Largest tracking error of a bounded response (m).
    pub bound_m: f64,
    /// Largest share of the test samples at a force limit.
    pub max_clipped_share: f64,
    /// Changes between the two force limits that make a limit cycle.
    pub max_limit_reversals: usize,
    /// Window of the moving average the error's fast part is taken against (s).
    pub fast_window_s: f64,
    /// Growth of the fast part's RMS (last second over the median second) that is an
    /// oscillation building up.
    pub growth_ratio: f64,
    /// The least RMS of the fast part in the last second for a growth to count (m).
    pub growth_min_m: f64,
}

impl From<&VerdictOptions> for VerdictOptionsWire {
    fn from(o: &VerdictOptions) -> Self {
        VerdictOptionsWire {
            hold_s: o.hold_s,
            window_s: o.window_s,
            oscillation_m: o.oscillation_m,
            bound_m: o.bound_m,
            max_clipped_share: o.max_clipped_share,
            max_limit_reversals: o.max_limit_reversals,
            fast_window_s: o.fast_window_s,
            growth_ratio: o.growth_ratio,
            growth_min_m: o.growth_min_m,
        }
    }
}

/// A test case with and without the second loop, on the wire (`eval::case::CaseEvaluation`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseEvaluationWire {
    /// The run name (`x-k4.6-yfollow-sine`).
    pub name: String,
    /// The driven axis (`x` or `y`).
    pub axis: String,
    /// Torsion stiffness (N/m).
    pub k_n_per_m: f64,
    /// Spring number of Table 5.1, if given by number (`null` otherwise).
    pub spring: Option<usize>,
    /// The y setting (`follow`, `var` or a position in m).
    pub y: String,
    /// The signal (`sine`, `sweep`, …).
    pub signal: String,
    /// The first loop alone.
    pub first_loop: LoopEvaluationWire,
    /// With the second loop(s), if any controller was given (`null` otherwise).
    pub two_loop: Option<LoopEvaluationWire>,
}

impl From<&CaseEvaluation> for CaseEvaluationWire {
    fn from(c: &CaseEvaluation) -> Self {
        CaseEvaluationWire {
            name: c.name.clone(),
            axis: c.axis.clone(),
            k_n_per_m: c.k_n_per_m,
            spring: c.spring,
            y: c.y.clone(),
            signal: c.signal.clone(),
            first_loop: (&c.first_loop).into(),
            two_loop: c.two_loop.as_ref().map(Into::into),
        }
    }
}

/// One loop configuration (first loop alone, or with second loops) on one case, on the wire
/// (`eval::case::LoopEvaluation`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopEvaluationWire {
    /// x axis figures over the test signal.
    pub x: AxisMetricsWire,
    /// y axis figures over the test signal.
    pub y: AxisMetricsWire,
    /// x axis stability verdict (over the test signal and the hold).
    pub verdict_x: VerdictWire,
    /// y axis stability verdict.
    pub verdict_y: VerdictWire,
    /// The simulator's warnings.
    pub warnings: Vec<String>,
}

impl From<&LoopEvaluation> for LoopEvaluationWire {
    fn from(l: &LoopEvaluation) -> Self {
        LoopEvaluationWire {
            x: (&l.x).into(),
            y: (&l.y).into(),
            verdict_x: (&l.verdict_x).into(),
            verdict_y: (&l.verdict_y).into(),
            warnings: l.warnings.clone(),
        }
    }
}

/// Tracking figures of one axis on the wire (`eval::metrics::AxisMetrics`). A figure that is
/// undefined (NaN: a diverged run's) is written as `null`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisMetricsWire {
    /// RMS of `r − a_e` over the test signal (m).
    pub rms_m: f64,
    /// Largest `|r − a_e|` over the test signal (m).
    pub peak_m: f64,
    /// RMS of `r − a_e` after the start-up (m).
    pub rms_after_startup_m: f64,
    /// RMS of the camera figure `r − a_m` over the test signal (m), as the thesis plots it.
    pub measured_rms_m: f64,
    /// Largest `|r − a_m|` over the test signal (m).
    pub measured_peak_m: f64,
    /// RMS of the reference itself about its mean (m): the scale the error is judged on.
    pub reference_rms_m: f64,
    /// Samples at which the first loop clipped its force.
    pub clips: usize,
    /// Largest applied force magnitude (N).
    pub peak_force_n: f64,
    /// The positioning error at rest: `|r − a_e|` at the end of the run, after the hold
    /// (m); the test signal alone when the run has no hold.
    pub rest_error_m: f64,
}

impl From<&AxisMetrics> for AxisMetricsWire {
    fn from(m: &AxisMetrics) -> Self {
        AxisMetricsWire {
            rms_m: m.rms_m,
            peak_m: m.peak_m,
            rms_after_startup_m: m.rms_after_startup_m,
            measured_rms_m: m.measured_rms_m,
            measured_peak_m: m.measured_peak_m,
            reference_rms_m: m.reference_rms_m,
            clips: m.clips,
            peak_force_n: m.peak_force_n,
            rest_error_m: m.rest_error_m,
        }
    }
}

/// The verdict on one axis of one run, on the wire (`eval::verdict::Verdict`): an object
/// whose `verdict` field names the variant in snake case (`"stable"`, `"diverged"`, …),
/// followed by the variant's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum VerdictWire {
    /// Bounded and at rest at the end of the hold.
    Stable {
        /// Peak-to-peak motion in the judged window (m).
        final_motion_m: f64,
    },
    /// The simulator's state left any physical range.
    Diverged {
        /// When (s).
        t_s: f64,
    },
    /// The tracking error exceeded the bound.
    Unbounded {
        /// The largest error (m).
        max_error_m: f64,
        /// When it first exceeded the bound (s).
        t_s: f64,
    },
    /// Still moving at the end of the hold: a growing or sustained oscillation.
    Oscillating {
        /// Peak-to-peak motion in the judged window (m).
        final_motion_m: f64,
    },
    /// While moving, the force banged between its limits: a limit cycle through the
    /// actuator's saturation (the linear loop may be stable and the hold at rest).
    Saturating {
        /// Share of the test signal's samples at a force limit.
        clipped_share: f64,
        /// Changes between the two limits (+F_max ↔ −F_max) over the test signal.
        limit_reversals: usize,
    },
    /// While moving, the tracking error's fast part grew: an oscillation building up.
    Growing {
        /// RMS of the error's fast part in the last second over its median per-second RMS.
        ratio: f64,
        /// Its RMS in the last second of the test signal (m).
        last_rms_m: f64,
    },
}

impl From<&Verdict> for VerdictWire {
    fn from(v: &Verdict) -> Self {
        match *v {
            Verdict::Stable { final_motion_m } => VerdictWire::Stable { final_motion_m },
            Verdict::Diverged { t_s } => VerdictWire::Diverged { t_s },
            Verdict::Unbounded { max_error_m, t_s } => VerdictWire::Unbounded { max_error_m, t_s },
            Verdict::Oscillating { final_motion_m } => VerdictWire::Oscillating { final_motion_m },
            Verdict::Saturating { clipped_share, limit_reversals } => {
                VerdictWire::Saturating { clipped_share, limit_reversals }
            }
            Verdict::Growing { ratio, last_rms_m } => VerdictWire::Growing { ratio, last_rms_m },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json<T: Serialize>(v: &T) -> String {
        serde_json::to_string(v).unwrap()
    }

    /// Every verdict is an object tagged `verdict` in snake case, its figures after the tag in
    /// the variant's order; a NaN figure is `null`.
    #[test]
    fn verdicts_are_tagged_objects() {
        let cases = [
            (
                Verdict::Stable { final_motion_m: 0.0 },
                r#"{"verdict":"stable","final_motion_m":0.0}"#,
            ),
            (Verdict::Diverged { t_s: 1.5 }, r#"{"verdict":"diverged","t_s":1.5}"#),
            (
                Verdict::Unbounded { max_error_m: 2.0, t_s: 0.25 },
                r#"{"verdict":"unbounded","max_error_m":2.0,"t_s":0.25}"#,
            ),
            (
                Verdict::Oscillating { final_motion_m: f64::NAN },
                r#"{"verdict":"oscillating","final_motion_m":null}"#,
            ),
            (
                Verdict::Saturating { clipped_share: 0.5, limit_reversals: 7 },
                r#"{"verdict":"saturating","clipped_share":0.5,"limit_reversals":7}"#,
            ),
            (
                Verdict::Growing { ratio: 4.5, last_rms_m: 0.01 },
                r#"{"verdict":"growing","ratio":4.5,"last_rms_m":0.01}"#,
            ),
        ];
        for (v, want) in cases {
            assert_eq!(json(&VerdictWire::from(&v)), want);
        }
    }

    /// A diverged run's case: its NaN figures are `null`, an absent spring and second loop are
    /// `null` (not left out), the fields in the domain type's order.
    #[test]
    fn a_case_keeps_its_fields_order_and_nulls() {
        let nan = AxisMetrics {
            rms_m: f64::NAN,
            peak_m: f64::NAN,
            rms_after_startup_m: f64::NAN,
            measured_rms_m: f64::NAN,
            measured_peak_m: f64::NAN,
            reference_rms_m: 0.0,
            clips: 0,
            peak_force_n: 0.0,
            rest_error_m: f64::NAN,
        };
        let case = CaseEvaluation {
            name: "x-k4.6-y0-sine".into(),
            axis: "x".into(),
            k_n_per_m: 4600.0,
            spring: None,
            y: "0".into(),
            signal: "sine".into(),
            first_loop: LoopEvaluation {
                x: nan.clone(),
                y: nan,
                verdict_x: Verdict::Diverged { t_s: 3.0 },
                verdict_y: Verdict::Stable { final_motion_m: 0.0 },
                warnings: vec!["w".into()],
            },
            two_loop: None,
        };
        let m = r#"{"rms_m":null,"peak_m":null,"rms_after_startup_m":null,"measured_rms_m":null,"measured_peak_m":null,"reference_rms_m":0.0,"clips":0,"peak_force_n":0.0,"rest_error_m":null}"#;
        let want = format!(
            r#"{{"name":"x-k4.6-y0-sine","axis":"x","k_n_per_m":4600.0,"spring":null,"y":"0","signal":"sine","first_loop":{{"x":{m},"y":{m},"verdict_x":{{"verdict":"diverged","t_s":3.0}},"verdict_y":{{"verdict":"stable","final_motion_m":0.0}},"warnings":["w"]}},"two_loop":null}}"#
        );
        assert_eq!(json(&CaseEvaluationWire::from(&case)), want);
    }

    /// The options in the domain types' order.
    #[test]
    fn options_in_order() {
        let want = r#"{"startup_s":2.0,"verdict":{"hold_s":6.0,"window_s":2.0,"oscillation_m":0.001,"bound_m":1.0,"max_clipped_share":0.1,"max_limit_reversals":6,"fast_window_s":0.5,"growth_ratio":4.0,"growth_min_m":0.002}}"#;
        assert_eq!(json(&EvalOptionsWire::from(&EvalOptions::default())), want);
    }
}
