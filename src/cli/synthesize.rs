//! `xytable synthesize`: H∞ design by γ-iteration. The generic path reads a
//! `generalized_plant` (`--generalized-plant P.json`); the XY flow (`--bound`, `--weights`)
//! joins the same argument group. Writes a `design` artifact.

use crate::cli::Context;
use crate::error::{Error, InputError, Result};
use crate::io::design::DesignWire;
use crate::io::outputs::Outputs;
use crate::io::statespace::read_generalized_plant;
use crate::synth::hinf::{hinfsyn, HinfOptions};
use clap::ArgGroup;
use std::path::{Path, PathBuf};

/// Arguments of `xytable synthesize`. Exactly one plant source is given (the `source` group).
#[derive(Debug, clap::Args)]
#[command(group(ArgGroup::new("source").required(true).multiple(false).args(["generalized_plant", "bound"])))]
pub struct Args {
    /// A generalized plant (kind `generalized_plant`, continuous or discrete, any size; the
    /// last `nmeas` outputs are measured, the last `ncon` inputs controlled, u = K y).
    #[arg(long, value_name = "P.json")]
    pub generalized_plant: Option<PathBuf>,
    /// XY flow: the bound artifact (kind `bound`): the nominal model (discrete, at the models'
    /// sample time: 100 Hz for both axes in the Makefile) and the grid. The plant of the
    /// thesis' Fig. 5.4 is built from it and `--weights`; the design is in s (inverse Tustin
    /// map of the model) and the controller [Cpf, −Cfb] is delivered at 0.01 s (Tustin).
    #[arg(long, value_name = "bound.json", requires = "weights")]
    pub bound: Option<PathBuf>,
    /// XY flow: the weights artifact (kind `weights`, from `xytable weights`).
    #[arg(long, value_name = "weights.json", requires = "bound")]
    pub weights: Option<PathBuf>,
    /// XY flow, iterations ≥ 2: the previous controller (kind `controller`, 0.01 s);
    /// the result is Cpf = Cpf_k·Cpf_new, Cfb = Cfb_k + Cpf_k·Cfb_new.
    #[arg(long, value_name = "K.json", requires = "bound")]
    pub previous: Option<PathBuf>,
    /// XY flow: tune the scale c of We to the largest value with γ ≤ 1 (bisection on ln c
    /// to 1e-3 relative, starting from the weights' We_scale).
    #[arg(long, requires = "bound")]
    pub tune_we: bool,
    /// XY flow: also write the thesis' Fig. 5.6 as SVG: the six closed-loop transfers of M
    /// (u/r, u/d, u/n, e/r, e/d, e/n; new controller with the nominal model, in s) against
    /// their bounds 1/(|W_out| |V_in|), drawn against the models' true frequency; the title
    /// gives γ_opt, γ delivered (the level the full-order controller is computed at) and its
    /// closed-loop ‖T_zw‖∞.
    #[arg(long, value_name = "SVG", requires = "bound")]
    pub svg: Option<PathBuf>,
    /// Relative width of the final γ bracket, (γ_hi − γ_lo)/γ_hi.
    #[arg(long, value_name = "TOL", default_value_t = 1e-4)]
    pub gamma_tol: f64,
    /// The largest γ to try: if no controller achieves it, exit 1 with the failing condition.
    #[arg(long, value_name = "G")]
    pub gamma_max: Option<f64>,
    /// The delivered controller is the central one at γ delivered = (1 + MARGIN)·γ_opt (at
    /// γ_opt itself it is nearly singular).
    #[arg(long, value_name = "MARGIN", default_value_t = 0.05)]
    pub suboptimal_margin: f64,
    /// The design artifact to write (kind `design`).
    #[arg(short = 'o', long, value_name = "design.json")]
    pub output: PathBuf,
}

/// Narrowest relative γ bracket asked for: 45 rounding steps of f64 (at 1e-16 the bisection
/// never ended: its midpoint rounded onto an end).
const MIN_GAMMA_TOL: f64 = 1e-14;

/// Checks the numeric flags before any file is read, naming the flag.
fn check_flags(args: &Args) -> Result<()> {
    let bad = |flag: &str, msg: String| Err(InputError::new(msg).field(flag).into());
    if !(args.gamma_tol >= MIN_GAMMA_TOL && args.gamma_tol < 1.0) {
        return bad(
            "--gamma-tol",
            format!(
                "expected {MIN_GAMMA_TOL:e} ≤ TOL < 1 (below it the bracket's ends are a few \
                 rounding steps apart and the bisection cannot narrow it), found {}",
                args.gamma_tol
            ),
        );
    }
    if let Some(g) = args.gamma_max {
        if !(g.is_finite() && g > 0.0) {
            return bad("--gamma-max", format!("expected a positive finite γ, found {g}"));
        }
    }
    // (1 + MARGIN)·γ_opt: beyond 100 % the controller is not near-optimal any more, and at
    // 1e308 the scaled γ overflows.
    if !(args.suboptimal_margin > 0.0 && args.suboptimal_margin <= 1.0) {
        return bad(
            "--suboptimal-margin",
            format!("expected 0 < MARGIN ≤ 1, found {}", args.suboptimal_margin),
        );
    }
    Ok(())
}

/// Runs `synthesize`: read → `hinfsyn` → write.
pub fn run(args: Args, ctx: &Context) -> Result<()> {
    check_flags(&args)?;
    let out = Outputs::new()
        .input("--generalized-plant", &args.generalized_plant)
        .input("--bound", &args.bound)
        .input("--weights", &args.weights)
        .input("--previous", &args.previous)
        .output("-o", &args.output)
        .output("--svg", &args.svg)
        .check()?;
    if args.bound.is_some() {
        let opts = options(&args);
        return run_xy(&args, opts, ctx, out);
    }
    match &args.generalized_plant {
        Some(path) => run_generalized_plant(path, &args, ctx, out),
        // clap's `source` group makes this unreachable from the command line.
        None => Err(Error::input("one plant source is required: --generalized-plant P.json")),
    }
}

fn options(args: &Args) -> HinfOptions {
    HinfOptions {
        gamma_tol_rel: args.gamma_tol,
        gamma_max: args.gamma_max,
        suboptimal_margin: args.suboptimal_margin,
        ..HinfOptions::default()
    }
}

/// The generic path: any `generalized_plant`, no regularisation added.
fn run_generalized_plant(path: &Path, args: &Args, ctx: &Context, mut out: Outputs) -> Result<()> {
    let opts = options(args);
    let mut provenance = ctx.provenance();
    let (plant, wire, bytes) = read_generalized_plant(path)?;
    provenance.add_input(path, &bytes);
    let spinner = crate::cli::kernel_spinner(ctx, plant.sys.nstates(), "synthesize: γ-iteration");
    let design = hinfsyn(&plant, &opts).map_err(|e| Error::from(e).at_file(path))?;
    spinner.finish_and_clear();
    for w in &design.warnings {
        ctx.warn(w);
    }
    let mut d = DesignWire::from_design(&design, &opts, None, Some(provenance));
    d.controller.inputs = wire.outputs.as_ref().map(|o| o[o.len() - plant.nmeas..].to_vec());
    d.controller.outputs = wire.inputs.as_ref().map(|i| i[i.len() - plant.ncon..].to_vec());
    out.json(&args.output, &d)?;
    out.commit()
}

/// The XY flow: bound + weights (+ previous controller) → Fig. 5.4 plant → design.
fn run_xy(args: &Args, hinf: HinfOptions, ctx: &Context, mut files: Outputs) -> Result<()> {
    use crate::io::design::{DesignWire, XyDesignContext};
    use crate::io::weights::{read_bound_view, read_weights};
    use crate::synth::xy::{design_xy, XyOptions, CONTROLLER_DT};
    let (Some(bound_path), Some(weights_path)) = (args.bound.as_deref(), args.weights.as_deref())
    else {
        unreachable!("clap requires --bound and --weights together");
    };
    let mut provenance = ctx.provenance();
    let (bound, bound_bytes) = read_bound_view(bound_path)?;
    provenance.add_input(bound_path, &bound_bytes);
    let (weights, weights_wire, weights_bytes) = read_weights(weights_path)?;
    provenance.add_input(weights_path, &weights_bytes);
    if let (Some(a), Some(b)) = (&weights_wire.axis, &bound.axis) {
        if a != b {
            return Err(crate::error::InputError::new(format!(
                "axis {a:?} differs from the bound's axis {b:?} ({})",
                bound_path.display()
            ))
            .field(".axis")
            .in_file(weights_path)
            .into());
        }
    }
    if let Some(channels) =
        weights_wire.channel_weights().map_err(|e| Error::from(e.in_file(weights_path)))?
    {
        return run_channels(
            args,
            hinf,
            ctx,
            files,
            (bound_path, &bound),
            &weights,
            channels,
            provenance,
        );
    }
    let mut previous_designed_in = None;
    let previous = match args.previous.as_deref() {
        Some(p) => {
            let (k, kw, bytes) = crate::io::controller::read_controller(p)?;
            crate::io::consistency::same_axis(&[
                (bound_path, ".axis", bound.axis.as_deref()),
                (weights_path, ".axis", weights_wire.axis.as_deref()),
                (p, ".axis", Some(k.axis.label())),
            ])?;
            provenance.add_input(p, &bytes);
            previous_designed_in = Some(kw.kept_from_iteration.unwrap_or(k.iteration));
            Some((p, k.sys, k.iteration))
        }
        None => None,
    };
    let opts = XyOptions { hinf, tune_we: args.tune_we, ..XyOptions::default() };
    let omega = &bound.data.omega_rad_s;
    let design = design_xy(&bound.nominal, &weights, omega, previous.as_ref().map(|p| &p.1), &opts)
        .map_err(|e| {
            let in_previous = matches!(
                e,
                crate::synth::xy::XyError::PreviousSampleTime { .. }
                    | crate::synth::xy::XyError::PreviousShape { .. }
            );
            // The library names the search; the command line names its flag.
            if matches!(e, crate::synth::xy::XyError::TuneNoFeasible { .. }) {
                return crate::Error::verdict(e).context("--tune-we");
            }
            let err = crate::Error::from(e);
            match (&previous, in_previous, err) {
                (Some((p, _, _)), true, err) => err.in_file(p),
                // A breakdown comes from the data of both files (e.g. a huge We_scale).
                (_, _, err @ crate::Error::Numerical(_)) => {
                    err.context(format!("{}, {}", bound_path.display(), weights_path.display()))
                }
                (_, _, err) => err.in_file(bound_path),
            }
        })?;
    for w in &design.hinf.warnings {
        ctx.warn(w);
    }
    let axis = weights_wire.axis.clone().or(bound.axis.clone());
    if let Some(svg) = &args.svg {
        let h = &design.hinf;
        let kept = design.combined && design.new_controller.nstates() == 0;
        let title = format!(
            "M against its bounds{}: γ_opt {:.4}, γ delivered {:.4} (closed loop {:.4}){}",
            crate::cli::weights::axis_suffix(axis.as_deref()),
            h.gamma,
            h.gamma_delivered,
            h.closed_loop_norm,
            if kept { ", previous controller kept" } else { "" }
        );
        let dt = bound.nominal.time.dt().unwrap_or(CONTROLLER_DT);
        let text = crate::plot::design::transfers_figure(&design.transfers, omega, dt, &title);
        files.text(svg, text);
    }
    let nominal_continuous = crate::synth::xy::nominal_continuous(&bound.nominal)?;
    let at = XyDesignContext {
        axis: axis.as_deref(),
        iteration: previous.as_ref().map_or(1, |p| p.2 + 1),
        previous: previous.as_ref().map(|(p, k, _)| (*p, k)),
        previous_designed_in,
        nominal_continuous: &nominal_continuous,
        omega_rad_s: omega,
    };
    let out = DesignWire::from_xy_design(&design, &opts.hinf, at, Some(provenance));
    files.json(&args.output, &out)?;
    files.commit()
}

/// The XY flow with several measurements: the weights artifact's channels around the bound's
/// nominal model of every channel (`synth::channels::design_channels`).
#[allow(clippy::too_many_arguments)]
fn run_channels(
    args: &Args,
    hinf: HinfOptions,
    ctx: &Context,
    mut files: Outputs,
    (bound_path, bound): (&Path, &crate::io::weights::BoundInput),
    weights: &crate::synth::weights::AxisWeights,
    channels: Vec<crate::synth::channels::ChannelWeights>,
    provenance: crate::io::Provenance,
) -> Result<()> {
    use crate::synth::xy::XyOptions;
    for (flag, given) in [("--previous", args.previous.is_some()), ("--svg", args.svg.is_some())] {
        if given {
            return Err(InputError::new(
                "a design with several measurements is iteration 1's and has no Fig. 5.6 \
                 (those are the camera-only loop's)",
            )
            .field(flag)
            .into());
        }
    }
    let Some(cb) = &bound.channels else {
        return Err(InputError::new(
            "the weights have measurement channels, and the bound has one output",
        )
        .field(".channels")
        .in_file(bound_path)
        .into());
    };
    let columns: Vec<&str> = cb.covers.iter().map(|c| c.column.as_str()).collect();
    let weighted: Vec<&str> = channels.iter().map(|c| c.column.as_str()).collect();
    if columns != weighted {
        return Err(InputError::new(format!(
            "the weights' channels {weighted:?} differ from the bound's {columns:?}"
        ))
        .field(".channels")
        .in_file(args.weights.as_deref().expect("clap requires --weights"))
        .into());
    }
    let opts = XyOptions { hinf, tune_we: args.tune_we, ..XyOptions::default() };
    let design = crate::synth::channels::design_channels(&cb.nominal, weights, &channels, &opts)
        .map_err(|e| match e {
            crate::synth::xy::XyError::TuneNoFeasible { .. } => {
                crate::Error::verdict(e).context("--tune-we")
            }
            other => crate::Error::from(other).context(bound_path.display()),
        })?;
    for w in &design.hinf.warnings {
        ctx.warn(w);
    }
    if design.prefilter_scale.is_none() {
        ctx.warn("the static gain from r to the tracked measurement could not be set to 1");
    }
    let axis = bound.axis.clone();
    let label = axis.as_deref().unwrap_or("x");
    let mut inputs = vec![format!("r_{label}")];
    inputs.extend(columns.iter().map(|c| c.to_string()));
    let nominal_continuous = crate::lti::discretize::d2c_tustin(&cb.nominal, None)
        .map_err(|e| crate::Error::numerical(e).context(bound_path.display()))?;
    let out = DesignWire::from_channel_design(
        &design,
        &opts.hinf,
        axis.as_deref(),
        inputs,
        &nominal_continuous,
        &bound.data.omega_rad_s,
        Some(provenance),
    );
    files.json(&args.output, &out)?;
    files.commit()
}
