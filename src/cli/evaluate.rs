//! `xytable evaluate`: the test campaign on the nonlinear simulator with the first loop alone
//! and with the given controllers; metrics, stability verdicts, linear and robust-stability
//! checks, `eval.json` and SVG figures.

use crate::cli::Context;
use crate::control::SecondLoop;
use crate::error::{Error, InputError, Result};
use crate::eval::case::{evaluate_case, CaseEvaluation, CaseTraces, EvalOptions};
use crate::eval::checks::{
    certify, channel_robust_margin, AxisBound, AxisChannel, CampaignVerdict, CertifiedController,
    LinearCheck, RobustCheck,
};
use crate::eval::linear::{
    closed_loop_any_rate, pole_figure, two_loop_closed_loop, two_loop_closed_loop_named,
};
use crate::eval::margins::{least_damped, loop_margins, loop_margins_multi, robust_margin};
use crate::io::campaign::read_campaign;
use crate::io::controller::read_controller;
use crate::io::eval::{
    AxisSummary, CaseEvaluationWire, CertificateWire, ControllerSummary, EvalWire, LinearCheckWire,
    RobustCheckWire, SignalSummary,
};
use crate::io::model::read_first_loop_model;
use crate::io::outputs::Outputs;
use crate::io::plant::read_plant;
use crate::sim::campaign::{default_threads, run_parallel};
use crate::sim::linearize::{
    first_loop_x, first_loop_x_measured, first_loop_y, first_loop_y_measured,
};
use crate::sim::{Axis, Experiment, Plant};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `xytable evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// The plant file (kind `plant`).
    #[arg(long, value_name = "P.json")]
    pub plant: PathBuf,
    /// A controller (kind `controller`), at most one per axis; repeat for x and y.
    #[arg(long = "controller", value_name = "K.json")]
    pub controllers: Vec<PathBuf>,
    /// The test campaign (kind `campaign`).
    #[arg(long, value_name = "C.json", default_value = "examples/campaigns/test-grid.json")]
    pub campaign: PathBuf,
    /// An extra campaign whose runs are judged for stability and clipping only (e.g.
    /// `examples/campaigns/stability-grid.json`: 7 springs × 5 fixed y × 2 signals).
    #[arg(long, value_name = "C.json")]
    pub stability_campaign: Option<PathBuf>,
    /// Identified models (kind `model`) to check the controllers' robust stability against;
    /// each is checked with the controller of its axis.
    #[arg(long = "model", value_name = "MODEL.json")]
    pub models: Vec<PathBuf>,
    /// The bound of an axis (kind `bound`, from `xytable bound`), repeatable: its nominal model
    /// and cover give the controllers' robust-stability margins `min 1/(|T_u| ΔG)`.
    #[arg(long = "bound", value_name = "BOUND.json")]
    pub bounds: Vec<PathBuf>,
    /// The damping ratio every linearised two-loop pole must have, or the first loop's own
    /// at that point where it is less (the second loop must not take damping away).
    #[arg(long, default_value_t = 0.02, value_name = "ZETA")]
    pub min_damping: f64,
    /// The delay margin the second loop must have at every linearised point (samples).
    #[arg(long, default_value_t = 1.0, value_name = "SAMPLES")]
    pub min_delay_margin: f64,
    /// Fixed y positions (m) of the linearised stability check over every spring.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "-0.25,-0.125,0,0.125,0.25",
        allow_hyphen_values = true
    )]
    pub linear_y: Vec<f64>,
    /// A `friction` artifact whose compensation law replaces the plant file's first-loop
    /// compensation of its axis (first loop alone and with the second loop); repeatable.
    #[arg(long, value_name = "FRICTION.json")]
    pub compensation: Vec<PathBuf>,
    /// Where to write the evaluation (kind `eval`).
    #[arg(short = 'o', long, value_name = "eval.json")]
    pub output: PathBuf,
    /// A folder for the SVG figures (tracking errors, RMS against stiffness, orbit).
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
}

pub(crate) struct LoadedController {
    pub(crate) path: PathBuf,
    pub(crate) axis: Axis,
    pub(crate) sys: crate::lti::StateSpace,
    pub(crate) gamma: f64,
    pub(crate) iteration: u32,
    pub(crate) kept_from_iteration: Option<u32>,
    pub(crate) second_loop: SecondLoop,
    /// The CSV columns it reads (`[r_x, x_m]`, or with encoders).
    pub(crate) inputs: Vec<String>,
    /// The first loop it was designed around, when it records one.
    pub(crate) designed: Option<crate::io::controller::DesignedFirstLoop>,
}

impl LoadedController {
    /// Whether it reads the camera alone (`[r_<axis>, <axis>_m]`).
    fn camera_only(&self) -> bool {
        self.inputs[..] == self.axis.law_columns()[..]
    }

    /// For each input, the output of a system with outputs `outputs` it reads (`None`: the
    /// reference); the first input missing among them is the error.
    fn reads(&self, outputs: &[String]) -> std::result::Result<Vec<Option<usize>>, String> {
        let [r, _] = self.axis.law_columns();
        self.inputs
            .iter()
            .map(|c| match outputs.iter().position(|o| o == c) {
                _ if *c == r => Ok(None),
                Some(i) => Ok(Some(i)),
                None => Err(c.clone()),
            })
            .collect()
    }
}

/// Runs `xytable evaluate`.
pub fn run(args: EvaluateArgs, ctx: &Context) -> Result<()> {
    let mut out = Outputs::new()
        .input("--plant", &args.plant)
        .input("--controller", &args.controllers)
        .input("--campaign", &args.campaign)
        .input("--stability-campaign", &args.stability_campaign)
        .input("--model", &args.models)
        .input("--bound", &args.bounds)
        .input("--compensation", &args.compensation)
        .output("-o", &args.output)
        .folder("--plots", &args.plots, &crate::plot::eval::FIGURE_NAMES)
        .check()?;
    let mut provenance = ctx.provenance();
    let (mut plant, bytes) = read_plant(&args.plant)?;
    provenance.add_input(&args.plant, &bytes);
    crate::io::friction::apply_compensation(&mut plant, &args.compensation, &mut provenance)?;
    let campaign = read_campaign(&args.campaign, &plant)?;
    for f in &campaign.inputs {
        provenance.inputs.push(f.clone());
    }
    let stability = match &args.stability_campaign {
        Some(p) => {
            let c = read_campaign(p, &plant)?;
            provenance.inputs.extend(c.inputs.iter().cloned());
            Some(c)
        }
        None => None,
    };
    let controllers = load_controllers(&args.controllers, &plant, &mut provenance)?;
    // Every run and linearised point has the first loops the controllers were designed around.
    let designed: Vec<_> = controllers.iter().filter_map(|c| c.designed.clone()).collect();
    let first_loop_warnings = crate::io::controller::apply_first_loops(&mut plant, &designed)?;
    for w in &first_loop_warnings {
        ctx.warn(w);
    }
    let mut models = Vec::new();
    for p in &args.models {
        let (wire, sys, bytes) = read_first_loop_model(p, "the robust check")?;
        provenance.add_input(p, &bytes);
        // Each model is checked with the controller of its axis: refused when there is none.
        let axes: Vec<_> = controllers.iter().map(|c| (c.path.as_path(), c.axis.label())).collect();
        crate::io::consistency::model_has_controller(p, wire.axis.as_deref().unwrap_or("x"), &axes)
            .map_err(|e| match e {
                // The library names the controllers; the command line their flag.
                Error::Input(ie) => Error::Input(ie.hint(
                    "give the controller of that axis with --controller, or leave the model out",
                )),
                other => other,
            })?;
        let named = match &wire.outputs {
            Some(o) => Some((
                o.low_order
                    .to_statespace()
                    .map_err(|e| Error::from(e.in_file(p).field(".outputs.low_order")))?,
                o.columns.clone(),
            )),
            None => None,
        };
        models.push(CheckedModel { path: p.clone(), axis: wire.axis.clone(), sys, named });
    }
    let mut bounds: Vec<AxisBound> = Vec::new();
    for p in &args.bounds {
        let (wire, _nominal, bytes) = crate::io::bound::read_bound(p)?;
        provenance.add_input(p, &bytes);
        let axis = wire.axis.as_deref().and_then(Axis::from_label).ok_or_else(|| {
            Error::from(
                InputError::new("the bound does not say its axis (x or y)")
                    .field(".axis")
                    .in_file(p),
            )
        })?;
        if bounds.iter().any(|b| b.axis == axis) {
            return Err(InputError::new(format!("a second bound for axis {}", axis.label()))
                .field(".axis")
                .in_file(p)
                .into());
        }
        let g0 = wire
            .nominal_response
            .to_values(".nominal_response")
            .map_err(|e| Error::from(e.in_file(p)))?;
        let channels = match wire.channel_bound().map_err(|e| Error::from(e.in_file(p)))? {
            Some(cb) => cb
                .covers
                .into_iter()
                .map(|c| AxisChannel { column: c.column, g0: c.nominal_response, cover: c.cover })
                .collect(),
            None => Vec::new(),
        };
        bounds.push(AxisBound {
            axis,
            omega: wire.omega_rad_s.clone(),
            g0,
            cover: wire.cover.clone(),
            channels,
        });
    }
    for (name, v, hi) in [
        ("--min-damping", args.min_damping, 1.0),
        ("--min-delay-margin", args.min_delay_margin, 1e6),
    ] {
        if !(v.is_finite() && v >= 0.0 && v <= hi) {
            return Err(InputError::new(format!("expected a value in [0, {hi}], found {v}"))
                .field(name)
                .into());
        }
    }
    for &y in &args.linear_y {
        if !(y.is_finite() && y.abs() <= plant.y.range_m) {
            return Err(InputError::new(format!(
                "y = {y} m is outside the travel ±{} m",
                plant.y.range_m
            ))
            .field("--linear-y")
            .into());
        }
    }

    let loops: Vec<(Axis, SecondLoop)> =
        controllers.iter().map(|c| (c.axis, c.second_loop.clone())).collect();
    let opts = EvalOptions::default();
    let progress = crate::cli::progress_bar(ctx, campaign.experiments.len() as u64, "evaluate");
    let results = run_cases(&plant, &campaign.experiments, &loops, &opts, &progress);
    progress.finish_and_clear();
    let mut cases = Vec::new();
    let mut traces = Vec::new();
    for r in results {
        let (c, t) = r.map_err(Error::from)?;
        cases.push(c);
        traces.push(t);
    }
    let stability_cases = match &stability {
        Some(c) if !loops.is_empty() => {
            let bar = crate::cli::progress_bar(ctx, c.experiments.len() as u64, "stability");
            let r = run_cases(&plant, &c.experiments, &loops, &opts, &bar);
            bar.finish_and_clear();
            r.into_iter()
                .map(|r| r.map(|(c, _)| c).map_err(Error::from))
                .collect::<Result<Vec<_>>>()?
        }
        _ => Vec::new(),
    };

    let linear = linear_checks(&plant, &controllers, &args.linear_y, &bounds)?;
    let axes: Vec<_> = controllers
        .iter()
        .map(|c| CertifiedController { axis: c.axis, sys: &c.sys, inputs: &c.inputs })
        .collect();
    let certificates = certify(&axes, &linear, &bounds, args.min_damping, args.min_delay_margin);
    let robust = robust_checks(&controllers, &models)?;
    let mut warnings = first_loop_warnings;
    let mut items: Vec<(String, String)> = Vec::new();
    for c in cases.iter().chain(&stability_cases) {
        for w in c.two_loop.iter().flat_map(|l| &l.warnings).chain(&c.first_loop.warnings) {
            let full = format!("{}: {w}", c.name);
            if !warnings.contains(&full) {
                warnings.push(full);
                items.push((c.name.clone(), w.clone()));
            }
        }
    }
    // Printed once per kind over the runs (eval.json records each run's).
    for line in crate::cli::messages::grouped(&items, "runs", "eval.json's warnings") {
        ctx.warn(&line);
    }
    let summary = summarise(&cases);
    let verdict = CampaignVerdict::of(&cases, &stability_cases, &linear, &robust, &certificates);
    let wire = EvalWire {
        kind: "eval".into(),
        schema_version: 1,
        plant: args.plant.display().to_string(),
        campaign: args.campaign.display().to_string(),
        controllers: controllers
            .iter()
            .map(|c| ControllerSummary {
                file: c.path.display().to_string(),
                axis: c.axis.label().into(),
                gamma: c.gamma,
                iteration: c.iteration,
                kept_from_iteration: c.kept_from_iteration,
                order: c.sys.nstates(),
                dt: c.sys.time.dt().unwrap_or(0.0),
                conditioned: c.second_loop.is_conditioned(),
            })
            .collect(),
        options: (&opts).into(),
        all_stable: verdict.all_stable(),
        all_checks_passed: verdict.all_checks_passed(),
        certificates: certificates.iter().map(CertificateWire::from).collect(),
        unstable_cases: verdict.unstable_cases.clone(),
        first_loop_unstable_cases: verdict.first_loop_unstable_cases.clone(),
        robust_failures: verdict.robust_failures.clone(),
        linear_failures: verdict.linear_failures.clone(),
        first_loop_linear_failures: verdict.first_loop_linear_failures.clone(),
        summary,
        cases: cases.iter().map(CaseEvaluationWire::from).collect(),
        stability_cases: stability_cases.iter().map(CaseEvaluationWire::from).collect(),
        linear: linear.iter().map(LinearCheckWire::from).collect(),
        robust: robust.iter().map(RobustCheckWire::from).collect(),
        provenance: Some(provenance),
        warnings,
    };
    for c in std::iter::once(&campaign).chain(&stability) {
        out.add_input("a file a campaign names", &c.input_paths());
    }
    if let Some(dir) = &args.plots {
        for (name, svg) in crate::plot::eval::figures(&wire, &traces, plant.sample_time_s) {
            out.text(&dir.join(name), svg);
        }
    }
    out.json(&args.output, &wire)?;
    out.commit()?;
    match verdict.failed() {
        Some(failed) => Err(Error::verdict(failed).context(args.output.display())),
        None => Ok(()),
    }
}

pub(crate) fn run_cases(
    plant: &Plant,
    experiments: &[Experiment],
    loops: &[(Axis, SecondLoop)],
    opts: &EvalOptions,
    bar: &indicatif::ProgressBar,
) -> Vec<std::result::Result<(CaseEvaluation, CaseTraces), crate::sim::experiment::SimError>> {
    let threads = default_threads(experiments.len());
    run_parallel(
        experiments.len(),
        threads,
        |i| evaluate_case(plant, &experiments[i], loops, opts),
        || bar.inc(1),
    )
}

pub(crate) fn load_controllers(
    paths: &[PathBuf],
    plant: &Plant,
    provenance: &mut crate::io::Provenance,
) -> Result<Vec<LoadedController>> {
    let mut out: Vec<LoadedController> = Vec::new();
    for p in paths {
        let (k, wire, bytes) = read_controller(p)?;
        provenance.add_input(p, &bytes);
        if let Some(prev) = out.iter().find(|c| c.axis == k.axis) {
            return Err(InputError::new(format!(
                "a second controller for axis {}: {} already controls it",
                k.axis.label(),
                prev.path.display()
            ))
            .in_file(p)
            .field(".axis")
            .into());
        }
        crate::sim::experiment::check_readable(plant, k.axis, &k.inputs)
            .map_err(|e| Error::from(InputError::new(e.to_string()).field(".inputs").in_file(p)))?;
        let second_loop = k
            .second_loop(plant.sample_time_s)
            .map_err(|e| Error::from(InputError::new(e.to_string()).in_file(p).field(e.field())))?;
        out.push(LoadedController {
            path: p.clone(),
            axis: k.axis,
            inputs: k.inputs.clone(),
            sys: k.sys,
            gamma: k.gamma,
            iteration: k.iteration,
            kept_from_iteration: wire.kept_from_iteration,
            designed: crate::io::controller::DesignedFirstLoop::of(p, k.axis, &wire),
            second_loop,
        });
    }
    Ok(out)
}

pub(crate) fn linear_checks(
    plant: &Plant,
    controllers: &[LoadedController],
    ys: &[f64],
    bounds: &[AxisBound],
) -> Result<Vec<LinearCheck>> {
    let mut out = Vec::new();
    let numerical = |e: crate::sim::linearize::LinearizeError| Error::numerical(e);
    let check = |axis: Axis,
                 k_n_per_m: f64,
                 y_m: f64,
                 g: &crate::lti::StateSpace|
     -> Result<LinearCheck> {
        let mut lc = LinearCheck {
            axis: axis.label().into(),
            k_n_per_m,
            y_m,
            first_loop: pole_figure(g)?,
            two_loop: None,
            first_loop_damping: least_damped(g)?,
            two_loop_damping: None,
            margins: None,
            robust_margin: None,
        };
        let Some(c) = controllers.iter().find(|c| c.axis == axis) else {
            return Ok(lc);
        };
        if !c.camera_only() {
            return multi_measurement_check(plant, c, lc, g.time, bounds);
        }
        let same = c.sys.time == g.time;
        let cl =
            if same { two_loop_closed_loop(g, &c.sys) } else { closed_loop_any_rate(g, &c.sys) };
        // A breakdown of the closed loop comes from the controller's numbers (e.g. 1e308).
        let cl = cl.map_err(|e| match e {
            e @ Error::Numerical(_) => e.context(c.path.display()),
            other => other.in_file(&c.path),
        })?;
        lc.two_loop = Some(pole_figure(&cl)?);
        lc.two_loop_damping = Some(least_damped(&cl)?);
        if same {
            lc.margins = Some(loop_margins(g, &c.sys));
        }
        if let Some(b) = bounds.iter().find(|b| b.axis == axis) {
            // This plant's difference from the nominal model as the cover.
            let gp = crate::lti::freq::freqresp_siso(g, &b.omega);
            let nyq = g.time.dt().map_or(f64::INFINITY, |t| std::f64::consts::PI / t);
            let diff: Vec<f64> = gp
                .iter()
                .zip(&b.g0)
                .zip(&b.omega)
                .map(|((a, n), &w)| if w < nyq { (a - n).norm() } else { 0.0 })
                .collect();
            lc.robust_margin = Some(robust_margin(&c.sys, &b.omega, &b.g0, &diff).0);
        }
        Ok(lc)
    };
    for &k in &plant.springs_n_per_m {
        for &y in ys {
            let g = first_loop_x(plant, k, y).map_err(numerical)?;
            out.push(check(Axis::X, k, y, &g)?);
        }
    }
    let g = first_loop_y(plant).map_err(numerical)?;
    out.push(check(Axis::Y, 0.0, 0.0, &g)?);
    Ok(out)
}

/// The linearised check of a multi-measurement controller at one point: the first-loop
/// system with its outputs named by the run's columns (`sim::linearize::first_loop_*_measured`)
/// closed by name, its damping and the margins of the loop broken at u. The controller and
/// the first loop share the sample time (checked when the controller was read).
fn multi_measurement_check(
    plant: &Plant,
    c: &LoadedController,
    mut lc: LinearCheck,
    time: crate::lti::TimeBase,
    bounds: &[AxisBound],
) -> Result<LinearCheck> {
    let numerical = |e: crate::sim::linearize::LinearizeError| Error::numerical(e);
    let gm = match c.axis {
        Axis::X => first_loop_x_measured(plant, lc.k_n_per_m, lc.y_m).map_err(numerical)?,
        Axis::Y => first_loop_y_measured(plant).map_err(numerical)?,
    };
    if c.sys.time != time {
        return Err(InputError::new(format!(
            "a controller that reads several measurements must run at the first loop's sample \
             time {:?} s, found {:?}",
            time.dt(),
            c.sys.time.dt()
        ))
        .in_file(&c.path)
        .field(".dt")
        .into());
    }
    let reads = c.reads(&gm.outputs).map_err(|missing| {
        Error::from(
            InputError::new(format!(
                "the controller reads {missing}, which the plant does not measure (it gives {})",
                gm.outputs.join(", ")
            ))
            .in_file(&c.path)
            .field(".inputs"),
        )
    })?;
    let cl =
        two_loop_closed_loop_named(&gm.sys, &gm.outputs, &c.sys, &c.inputs, &c.axis.law_columns())
            .map_err(|e| match e {
                e @ Error::Numerical(_) => e.context(c.path.display()),
                other => other.in_file(&c.path),
            })?;
    lc.two_loop = Some(pole_figure(&cl)?);
    lc.two_loop_damping = Some(least_damped(&cl)?);
    lc.margins = Some(loop_margins_multi(&gm.sys, &c.sys, &reads));
    if let Some(b) = bounds.iter().find(|b| b.axis == c.axis && !b.channels.is_empty()) {
        // This plant's difference from the nominal model, channel by channel, as the cover.
        let nyq = std::f64::consts::PI / c.sys.time.dt().unwrap_or(f64::INFINITY);
        let gp = crate::lti::freq::freqresp(&gm.sys, &b.omega);
        let mut diffs = Vec::with_capacity(b.channels.len());
        for ch in &b.channels {
            let Some(row) = gm.outputs.iter().position(|o| *o == ch.column) else {
                diffs.push(vec![0.0; b.omega.len()]);
                continue;
            };
            diffs.push(
                gp.iter()
                    .zip(&ch.g0)
                    .zip(&b.omega)
                    .map(|((g, n), &w)| if w < nyq { (g[(row, 0)] - n).norm() } else { 0.0 })
                    .collect(),
            );
        }
        let cert = CertifiedController { axis: c.axis, sys: &c.sys, inputs: &c.inputs };
        lc.robust_margin = channel_robust_margin(&cert, b, &diffs).ok().map(|(m, _)| m);
    }
    Ok(lc)
}

/// An identified model the controllers are closed with.
struct CheckedModel {
    path: PathBuf,
    axis: Option<String>,
    /// Its (first output's) low-order model.
    sys: crate::lti::StateSpace,
    /// With several outputs: the common-pole model and its output columns.
    named: Option<(crate::lti::StateSpace, Vec<String>)>,
}

fn robust_checks(
    controllers: &[LoadedController],
    models: &[CheckedModel],
) -> Result<Vec<RobustCheck>> {
    let mut out = Vec::new();
    for m in models {
        let (path, g) = (&m.path, &m.sys);
        let axis = m.axis.as_deref().unwrap_or("x");
        let Some(c) = controllers.iter().find(|c| c.axis.label() == axis) else {
            continue;
        };
        let in_file = |e: Error| match e {
            Error::Input(ie) => Error::Input(ie.in_file(path)),
            other => other,
        };
        let (cl, margins) = if c.camera_only() {
            let cl = closed_loop_any_rate(g, &c.sys).map_err(in_file)?;
            (cl, (g.time == c.sys.time).then(|| loop_margins(g, &c.sys)))
        } else {
            // A multi-measurement controller is closed with the model of every channel it
            // reads: the common-pole model of a multi-output identification.
            let (gm, columns) = multi_output_model(m, c)?;
            let reads = c.reads(columns).expect("checked by multi_output_model");
            if gm.time != c.sys.time {
                return Err(InputError::new(format!(
                    "the model's sample time {:?} s differs from the controller's {:?} s: a \
                     multi-measurement controller is checked at its own rate (identify with \
                     --decimate 1)",
                    gm.time.dt(),
                    c.sys.time.dt()
                ))
                .in_file(path)
                .field(".dt")
                .into());
            }
            let cl =
                two_loop_closed_loop_named(gm, columns, &c.sys, &c.inputs, &c.axis.law_columns())
                    .map_err(in_file)?;
            (cl, Some(loop_margins_multi(gm, &c.sys, &reads)))
        };
        out.push(RobustCheck {
            model: path.display().to_string(),
            axis: axis.to_string(),
            closed_loop: pole_figure(&cl)?,
            model_damping: least_damped(g)?,
            closed_loop_damping: least_damped(&cl)?,
            margins,
        });
    }
    Ok(out)
}

/// The common-pole model of `m` with its output columns, refused (naming the file) when `m`
/// has one output or lacks a channel the controller `c` reads.
fn multi_output_model<'a>(
    m: &'a CheckedModel,
    c: &LoadedController,
) -> Result<(&'a crate::lti::StateSpace, &'a [String])> {
    let Some((gm, columns)) = &m.named else {
        return Err(InputError::new(format!(
            "a model of one output, and {} reads {}: the robust check closes it with a model of \
             every measurement",
            c.path.display(),
            c.inputs.join(", ")
        ))
        .in_file(&m.path)
        .field(".outputs")
        .hint("identify every column the controller reads, --output-column x_m,enc_r_x,enc_l_x")
        .into());
    };
    if let Err(missing) = c.reads(columns) {
        return Err(InputError::new(format!(
            "{} reads {missing}, which this model does not describe (its outputs are {})",
            c.path.display(),
            columns.join(", ")
        ))
        .in_file(&m.path)
        .field(".outputs.columns")
        .into());
    }
    Ok((gm, columns))
}

pub(crate) fn summarise(cases: &[CaseEvaluation]) -> Vec<AxisSummary> {
    let mut out = Vec::new();
    for axis in ["x", "y"] {
        let mut signals: Vec<SignalSummary> = Vec::new();
        for c in cases {
            let Some(two) = &c.two_loop else { continue };
            let (f, t) =
                if axis == "x" { (&c.first_loop.x, &two.x) } else { (&c.first_loop.y, &two.y) };
            let s = match signals.iter_mut().find(|s| s.signal == c.signal) {
                Some(s) => s,
                None => {
                    signals.push(SignalSummary {
                        signal: c.signal.clone(),
                        cases: 0,
                        held_cases: 0,
                        min_improvement: f64::INFINITY,
                        max_improvement: 0.0,
                        min_measured_improvement: f64::INFINITY,
                        worst_case: String::new(),
                        max_two_loop_rms_m: 0.0,
                        max_first_loop_rms_m: 0.0,
                        max_rest_error_two_loop_m: 0.0,
                        max_rest_error_first_loop_m: 0.0,
                        max_rest_error_excess_m: 0.0,
                        worst_rest_case: String::new(),
                    });
                    signals.last_mut().expect("just pushed")
                }
            };
            s.cases += 1;
            s.max_rest_error_two_loop_m = s.max_rest_error_two_loop_m.max(t.rest_error_m);
            s.max_rest_error_first_loop_m = s.max_rest_error_first_loop_m.max(f.rest_error_m);
            s.max_two_loop_rms_m = s.max_two_loop_rms_m.max(t.rms_m);
            s.max_first_loop_rms_m = s.max_first_loop_rms_m.max(f.rms_m);
            if f.reference_rms_m == 0.0 {
                let excess = t.rest_error_m - f.rest_error_m;
                if s.held_cases == 0 || excess > s.max_rest_error_excess_m {
                    s.max_rest_error_excess_m = excess;
                    s.worst_rest_case = c.name.clone();
                }
                s.held_cases += 1;
                continue;
            }
            let ratio = f.rms_m / t.rms_m;
            let measured_ratio = f.measured_rms_m / t.measured_rms_m;
            if ratio < s.min_improvement {
                s.min_improvement = ratio;
                s.worst_case = c.name.clone();
            }
            s.max_improvement = s.max_improvement.max(ratio);
            s.min_measured_improvement = s.min_measured_improvement.min(measured_ratio);
        }
        for s in &mut signals {
            // No moving case: the ratios are undefined (null), not ∞ / 0.
            if s.held_cases == s.cases {
                s.min_improvement = f64::NAN;
                s.max_improvement = f64::NAN;
                s.min_measured_improvement = f64::NAN;
            }
        }
        if !signals.is_empty() {
            out.push(AxisSummary { axis: axis.into(), signals });
        }
    }
    out
}
