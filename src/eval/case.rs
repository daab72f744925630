//! One test case: the experiment with the first loop alone and with the second loop(s).

use crate::control::SecondLoop;
use crate::eval::metrics::{axis_metrics, AxisMetrics, AxisSignals};
use crate::eval::verdict::{judge, judge_motion, Verdict, VerdictOptions};
use crate::sim::experiment::SimError;
use crate::sim::{simulate, Axis, Experiment, Plant, RunResult, Signal, SimOptions};

/// Options of an evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// The start-up excluded from `rms_after_startup_m` (s): the raised-cosine fade-in.
    pub startup_s: f64,
    /// The stability verdict's parameters.
    pub verdict: VerdictOptions,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions { startup_s: 2.0, verdict: VerdictOptions::default() }
    }
}

/// One loop configuration (first loop alone, or with second loops) on one case.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopEvaluation {
    /// x axis figures over the test signal.
    pub x: AxisMetrics,
    /// y axis figures over the test signal.
    pub y: AxisMetrics,
    /// x axis stability verdict (over the test signal and the hold).
    pub verdict_x: Verdict,
    /// y axis stability verdict.
    pub verdict_y: Verdict,
    /// The simulator's warnings.
    pub warnings: Vec<String>,
}

impl LoopEvaluation {
    /// True when both axes are stable.
    pub fn is_stable(&self) -> bool {
        self.verdict_x.is_stable() && self.verdict_y.is_stable()
    }
    /// True when the force was clipped on either axis.
    pub fn clipped(&self) -> bool {
        self.x.clips + self.y.clips > 0
    }
}

/// A test case with and without the second loop.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseEvaluation {
    /// The run name (`x-k4.6-yfollow-sine`).
    pub name: String,
    /// The driven axis (`x` or `y`).
    pub axis: String,
    /// Torsion stiffness (N/m).
    pub k_n_per_m: f64,
    /// Spring number of Table 5.1, if given by number.
    pub spring: Option<usize>,
    /// The y setting (`follow`, `var` or a position in m).
    pub y: String,
    /// The signal (`sine`, `sweep`, …).
    pub signal: String,
    /// The first loop alone.
    pub first_loop: LoopEvaluation,
    /// With the second loop(s), if any controller was given.
    pub two_loop: Option<LoopEvaluation>,
}

/// Runs `exp` followed by the verdict's hold; returns the run and the number of samples of
/// the test signal proper.
pub fn run_with_hold(
    plant: &Plant,
    exp: &Experiment,
    loops: &[(Axis, SecondLoop)],
    opts: &EvalOptions,
) -> Result<(RunResult, usize), SimError> {
    exp.validate(plant)?;
    let (mut r_x, mut r_y) = exp.references(plant);
    let n_test = r_x.len();
    let hold = (opts.verdict.hold_s / plant.sample_time_s).round() as usize;
    let dt = plant.sample_time_s;
    crate::eval::verdict::extend_with_stop(&mut r_x, hold, dt);
    crate::eval::verdict::extend_with_stop(&mut r_y, hold, dt);
    let held = Experiment {
        signal: Signal::Series { name: exp.signal.label(), r_x: Some(r_x), r_y: Some(r_y) },
        duration_s: None,
        ..exp.clone()
    };
    let run = simulate(plant, &held, loops, &SimOptions::default())?;
    Ok((run, n_test))
}

/// Evaluates one configuration from a run with hold; `force_limits_n` are the plant's
/// `[x, y]` force limits (a sample at the limit counts as clipped).
pub fn loop_evaluation(
    run: &RunResult,
    n_test: usize,
    dt: f64,
    force_limits_n: [f64; 2],
    opts: &EvalOptions,
) -> LoopEvaluation {
    let startup = (opts.startup_s / dt).round() as usize;
    // Clips are counted over the test signal only (the hold follows a constant reference).
    let clips = |f: &[f64], limit: f64| {
        f[..n_test.min(f.len())].iter().filter(|v| v.abs() >= limit * (1.0 - 1e-12)).count()
    };
    LoopEvaluation {
        x: axis_metrics(
            AxisSignals { r: &run.x.r, a_m: &run.x.m, a_e: &run.x.e, force: &run.x.f },
            n_test,
            startup,
            clips(&run.x.f, force_limits_n[0]),
        ),
        y: axis_metrics(
            AxisSignals { r: &run.y.r, a_m: &run.y.m, a_e: &run.y.e, force: &run.y.f },
            n_test,
            startup,
            clips(&run.y.f, force_limits_n[1]),
        ),
        verdict_x: with_motion(
            judge(&run.x.r, &run.x.e, dt, &opts.verdict),
            &run.x.f,
            force_limits_n[0],
            &run.x.r,
            &run.x.e,
            n_test,
            dt,
            &opts.verdict,
        ),
        verdict_y: with_motion(
            judge(&run.y.r, &run.y.e, dt, &opts.verdict),
            &run.y.f,
            force_limits_n[1],
            &run.y.r,
            &run.y.e,
            n_test,
            dt,
            &opts.verdict,
        ),
        warnings: run.warnings.clone(),
    }
}

/// The hold's verdict, or the motion's ([`judge_motion`]) when the hold found it stable.
#[allow(clippy::too_many_arguments)]
fn with_motion(
    hold: Verdict,
    f: &[f64],
    limit: f64,
    r: &[f64],
    a_e: &[f64],
    n_test: usize,
    dt: f64,
    opts: &VerdictOptions,
) -> Verdict {
    if !hold.is_stable() {
        return hold;
    }
    let e: Vec<f64> = r.iter().zip(a_e).map(|(a, b)| a - b).collect();
    judge_motion(f, limit, r, &e, n_test, dt, opts).unwrap_or(hold)
}

/// The traces of one case, for figures.
#[derive(Debug, Clone)]
pub struct CaseTraces {
    /// The first loop alone.
    pub first_loop: RunResult,
    /// With the second loop(s).
    pub two_loop: Option<RunResult>,
    /// Samples of the test signal proper.
    pub n_test: usize,
}

/// Evaluates `exp` with the first loop alone and, if `loops` is not empty, with them.
/// A diverging simulation is a verdict, not an error.
pub fn evaluate_case(
    plant: &Plant,
    exp: &Experiment,
    loops: &[(Axis, SecondLoop)],
    opts: &EvalOptions,
) -> Result<(CaseEvaluation, CaseTraces), SimError> {
    let dt = plant.sample_time_s;
    let eval_one = |loops: &[(Axis, SecondLoop)]| -> Result<(LoopEvaluation, Option<RunResult>, usize), SimError> {
        match run_with_hold(plant, exp, loops, opts) {
            Ok((run, n_test)) => {
                let limits = [plant.x.force_limit_n, plant.y.force_limit_n];
                Ok((loop_evaluation(&run, n_test, dt, limits, opts), Some(run), n_test))
            }
            Err(SimError::Diverged { t, axis }) => {
                let (r_x, _) = exp.references(plant);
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
                let diverged = Verdict::Diverged { t_s: t };
                let (vx, vy) = if axis == "x" {
                    (diverged, Verdict::Stable { final_motion_m: 0.0 })
                } else {
                    (Verdict::Stable { final_motion_m: 0.0 }, diverged)
                };
                Ok((
                    LoopEvaluation {
                        x: nan.clone(),
                        y: nan,
                        verdict_x: vx,
                        verdict_y: vy,
                        warnings: vec![format!("the simulation diverged on {axis} at t = {t} s")],
                    },
                    None,
                    r_x.len(),
                ))
            }
            Err(e) => Err(e),
        }
    };
    let (first, first_run, n_test) = eval_one(&[])?;
    let (two, two_run) = if loops.is_empty() {
        (None, None)
    } else {
        let (e, run, _) = eval_one(loops)?;
        (Some(e), run)
    };
    let case = CaseEvaluation {
        name: exp.name(),
        axis: exp.axis.label().to_string(),
        k_n_per_m: exp.k_n_per_m,
        spring: exp.spring,
        y: exp.y.label(),
        signal: exp.signal.label(),
        first_loop: first,
        two_loop: two,
    };
    let traces =
        CaseTraces { first_loop: first_run.unwrap_or_else(empty_run), two_loop: two_run, n_test };
    Ok((case, traces))
}

fn empty_run() -> RunResult {
    RunResult {
        t: Vec::new(),
        x: Default::default(),
        y: Default::default(),
        encoders: Vec::new(),
        clips: [0, 0],
        substeps: [0, 0],
        h_s: [0.0, 0.0],
        warnings: Vec::new(),
    }
}
