//! `xytable reduce SYS.json (--order N | --auto) [--method truncation|spa] -o out.json`:
//! Schur balanced truncation or the balanced singular perturbation approximation of a
//! `statespace`, `controller` or `design` artifact, keeping its unstable part exactly.
//!
//! The output has the input's kind (`statespace` with its input/output names, or
//! `controller` with its axis, γ and iteration), and a `reduction` object with the method,
//! the Hankel singular values of the stable part, the error bound `2 Σ` of the discarded
//! ones, and the orders before and after.

use crate::cli::Context;
use crate::control::Axis;
use crate::error::Result;
use crate::io::artifact::{read_bytes, write_json_atomic};
use crate::io::controller::{read_controller, write_controller, Controller, ControllerWire};
use crate::io::statespace::{read_statespace, ReductionWire, StateSpaceWire};
use crate::lti::StateSpace;
use crate::reduce::auto::{AutoError, AutoOptions, AutoReduction};
use crate::reduce::{balred, weighted_balred, Method, ReduceWarning, Reduction, Weighting};
use std::path::{Path, PathBuf};

/// Arguments of `xytable reduce`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Reduce a system by balanced truncation or singular perturbation (unstable part \
kept exactly)",
    long_about = "Reduce a `statespace` artifact to --order states by Schur balanced truncation \
(balancing-free square-root method, cf. SLICOT AB09AD) or, with --method spa, by the balanced \
singular perturbation approximation (residualisation, cf. AB09BD: the steady-state gain, G(0) \
or G(1) in discrete time, is kept exactly); a `controller` artifact is reduced the same way \
and keeps its axis, γ and iteration. Unstable poles are kept exactly and count towards the \
order; only the stable part is reduced, with ‖G − G_r‖∞ ≤ 2 Σ of its discarded Hankel \
singular values for either method. The output keeps the input's kind and adds a `reduction` \
object {method, weighting, hankel_singular_values, error_bound, order_from, order}. For a \
`design` input, --weighting closed-loop balances the controller's Gramians weighted by its \
closed loop with the design's generalized plant (Enns; no error bound), and --auto picks the \
smallest order whose closed loop stays within 5 % of the full-order γ."
)]
pub struct ReduceArgs {
    /// The system to reduce: a `statespace`, `controller` or `design` artifact (JSON).
    pub input: PathBuf,
    /// States of the reduced system, unstable ones included (1 ≤ N ≤ the system's states).
    #[arg(long, value_name = "N", required_unless_present = "auto", conflicts_with = "auto")]
    pub order: Option<usize>,
    /// For a `design` input: the smallest order whose closed loop with the design's
    /// generalized plant is stable with ‖T_zw‖∞ within 5 % of the full-order controller's
    /// (the controller, delivered at its sample time, is mapped to continuous time by the
    /// inverse Tustin map for this check). For a combined design (iteration ≥ 2, from
    /// `synthesize --previous`) the new part is reduced this way against that iteration's
    /// plant and combined with the previous controller, which is kept exactly.
    /// At each order truncation and then singular perturbation are tried with the
    /// controller's own Gramians, then singular perturbation and truncation with the
    /// closed-loop weighted ones (--weighting and --method restrict the candidates); the
    /// first that meets the criterion wins. The method used is printed and recorded.
    #[arg(long)]
    pub auto: bool,
    /// `truncation` (balanced truncation, the default for --order) or `spa` (balanced
    /// singular perturbation approximation: residualisation, exact steady-state gain).
    #[arg(long, value_enum, value_name = "METHOD")]
    pub method: Option<MethodArg>,
    /// `none` (the system's own Gramians, the default for --order) or `closed-loop` (for a
    /// `design` input: Enns' Gramians weighted by the closed loop with the design's
    /// generalized plant, W_o = P12 (I − K P22)⁻¹ and W_i = (I − P22 K)⁻¹ P21; no error
    /// bound, the closed loop decides; it reaches much lower orders with --auto).
    #[arg(long, value_enum, value_name = "WEIGHTING")]
    pub weighting: Option<WeightingArg>,
    /// For a `design` or `controller` input: the plant file whose first loop the design was
    /// made around (the machine the identification records came from). Its axis'
    /// `first_loop.<axis>.encoder_weight` is recorded in the controller
    /// (`first_loop_encoder_weight`), and simulate, evaluate, robustness and export run
    /// that first loop with the controller, whatever plant file they are given. Without it
    /// a controller input's record is kept and a design's controller records none.
    #[arg(long = "first-loop", value_name = "PLANT.json")]
    pub first_loop: Option<PathBuf>,
    /// Output file (written atomically).
    #[arg(short = 'o', long = "output", value_name = "OUT.json")]
    pub output: PathBuf,
}

/// The `--method` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Balanced truncation (cf. AB09AD).
    Truncation,
    /// Balanced singular perturbation approximation (cf. AB09BD).
    Spa,
}

impl MethodArg {
    /// The library's method.
    pub fn method(self) -> Method {
        match self {
            MethodArg::Truncation => Method::Truncation,
            MethodArg::Spa => Method::SingularPerturbation,
        }
    }
}

/// The `--weighting` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WeightingArg {
    /// The system's own Gramians.
    None,
    /// Closed-loop weighted Gramians (a `design` input).
    ClosedLoop,
}

impl WeightingArg {
    /// The library's weighting.
    pub fn weighting(self) -> Weighting {
        match self {
            WeightingArg::None => Weighting::None,
            WeightingArg::ClosedLoop => Weighting::ClosedLoop,
        }
    }
}

/// Runs `xytable reduce`.
pub fn run(args: &ReduceArgs, ctx: &Context) -> Result<()> {
    run_input(args, ctx).map_err(order_flag)
}

/// An order out of range as the command line reports it: the library names the order, the
/// command line its flag.
fn order_flag(e: crate::Error) -> crate::Error {
    match e {
        crate::Error::Input(mut ie) if ie.field.as_deref() == Some("order") => {
            ie.field = Some("--order".to_string());
            crate::Error::Input(ie)
        }
        other => other,
    }
}

/// `xytable reduce` on a state-space, controller or design input.
fn run_input(args: &ReduceArgs, ctx: &Context) -> Result<()> {
    crate::io::outputs::Outputs::new()
        .input("INPUT", &args.input)
        .input("--first-loop", &args.first_loop)
        .output("-o", &args.output)
        .check()?;
    match input_kind(&args.input)?.as_deref() {
        Some("controller") => return run_controller(args, ctx),
        Some("design") => return run_design(args, ctx),
        _ => {}
    }
    if args.auto {
        return Err(crate::Error::from(
            crate::InputError::new(
                "--auto needs a `design` input (it holds the generalized plant)",
            )
            .field("--auto")
            .in_file(&args.input),
        ));
    }
    no_weighting_without_design(args)?;
    if args.first_loop.is_some() {
        return Err(crate::Error::from(
            crate::InputError::new(
                "--first-loop needs a `design` or `controller` input (a statespace records no \
                 first loop)",
            )
            .field("--first-loop")
            .in_file(&args.input),
        ));
    }
    let (sys, wire, bytes) = read_statespace(&args.input)?;
    let red = reduce(&sys, args, ctx)?;
    let mut out = StateSpaceWire::from_statespace(
        &red.sys,
        Some(provenance(args, ctx, &bytes)),
        texts(&red.warnings),
    );
    out.inputs = wire.inputs.clone();
    out.outputs = wire.outputs.clone();
    out.reduction = Some(ReductionWire::from_reduction(&red));
    write_json_atomic(&args.output, &out)
}

/// `--weighting closed-loop` needs the generalized plant of a `design` input.
fn no_weighting_without_design(args: &ReduceArgs) -> Result<()> {
    if args.weighting == Some(WeightingArg::ClosedLoop) {
        return Err(crate::Error::from(
            crate::InputError::new(
                "--weighting closed-loop needs a `design` input (it holds the generalized \
                 plant the closed loop is formed with)",
            )
            .field("--weighting")
            .in_file(&args.input),
        ));
    }
    Ok(())
}

fn run_controller(args: &ReduceArgs, ctx: &Context) -> Result<()> {
    no_weighting_without_design(args)?;
    let (k, wire, bytes) = read_controller(&args.input)?;
    let red = reduce(&k.sys, args, ctx)?;
    let axis = k.axis;
    let reduced = Controller { sys: red.sys.clone(), ..k };
    let reduction = ReductionWire::from_reduction(&red);
    let mut out = ControllerWire::from_controller(
        &reduced,
        Some(reduction),
        Some(provenance(args, ctx, &bytes)),
        texts(&red.warnings),
    );
    out.first_loop_encoder_weight = wire.first_loop_encoder_weight;
    record_first_loop(args, &mut out, axis)?;
    write_controller(&args.output, &out)
}

/// The `kind` of the input artifact, when it is a JSON object with a string `kind` (the
/// strict reader then reports everything else).
fn input_kind(path: &Path) -> Result<Option<String>> {
    let bytes = read_bytes(path)?;
    let value: Option<serde_json::Value> = serde_json::from_slice(&bytes).ok();
    Ok(value.and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_string)))
}

fn order_arg(args: &ReduceArgs) -> Result<usize> {
    args.order.ok_or_else(|| {
        crate::Error::from(
            crate::InputError::new("--order N is needed for this input").field("--order"),
        )
    })
}

/// A `statespace` or `controller` input (or a design's controller with `--order`), with
/// the system's own Gramians.
fn reduce(sys: &StateSpace, args: &ReduceArgs, ctx: &Context) -> Result<Reduction> {
    let order = order_arg(args)?;
    reduce_to(sys, order, args, ctx)
}

fn reduce_to(
    sys: &StateSpace,
    order: usize,
    args: &ReduceArgs,
    ctx: &Context,
) -> Result<Reduction> {
    let method = args.method.map_or(Method::Truncation, MethodArg::method);
    let spinner = crate::cli::kernel_spinner(ctx, sys.nstates(), "reduce: balancing");
    let red = balred(sys, order, method).map_err(|e| crate::Error::from(e).in_file(&args.input))?;
    spinner.finish_and_clear();
    for w in &red.warnings {
        ctx.warn(&w.to_string());
    }
    Ok(red)
}

fn provenance(args: &ReduceArgs, ctx: &Context, bytes: &[u8]) -> crate::io::Provenance {
    let mut provenance = ctx.provenance();
    provenance.add_input(&args.input, bytes);
    provenance
}

/// `--first-loop PLANT.json`: the motor encoder weight of the axis' first loop in that plant
/// file, recorded in the controller (and the plant file added to its provenance).
fn record_first_loop(args: &ReduceArgs, out: &mut ControllerWire, axis: Axis) -> Result<()> {
    let Some(path) = &args.first_loop else {
        return Ok(());
    };
    let (plant, bytes) = crate::io::plant::read_plant(path)?;
    out.first_loop_encoder_weight = Some(match axis {
        Axis::X => plant.first_loop.x.encoder_weight,
        Axis::Y => plant.first_loop.y.encoder_weight,
    });
    if let Some(p) = out.provenance.as_mut() {
        p.add_input(path, &bytes);
    }
    Ok(())
}

/// The closed-loop norm of a controller with the design's generalized plant (see
/// [`crate::reduce::auto::closed_loop_norm`]).
fn closed_loop_norm(plant: &crate::lti::GeneralizedPlant, k: &StateSpace) -> Result<Option<f64>> {
    Ok(crate::reduce::auto::closed_loop_norm(plant, k)?)
}

/// `--auto`: the order search of [`crate::reduce::auto::auto_order`] with the candidates
/// `--weighting` and `--method` leave, each candidate's static gain on the nominal model
/// (`static_gain`, XY designs) set to 1 before it is judged; prints the result line and the
/// warnings, and records the search's warnings in the reduction's.
fn auto_order(
    plant: &crate::lti::GeneralizedPlant,
    k: &StateSpace,
    args: &ReduceArgs,
    ctx: &Context,
    static_gain: Option<Vec<f64>>,
) -> Result<(Reduction, f64)> {
    let opts = AutoOptions { candidates: auto_candidates(args), ..AutoOptions::default() };
    let correct = |k: &StateSpace| {
        static_gain.as_ref().and_then(|g0| crate::synth::xy::with_unit_static_gain_channels(k, g0))
    };
    let found = crate::reduce::auto::auto_order(plant, k, &opts, correct).map_err(|e| match e {
        AutoError::Reduce(e) => crate::Error::from(e).in_file(&args.input),
        AutoError::ClosedLoop(e) => crate::Error::from(e),
        e @ (AutoError::FullOrderUnstable | AutoError::NoOrder { .. }) => {
            crate::Error::numerical(e).context(args.input.display())
        }
    })?;
    let AutoReduction {
        reduction: mut red,
        gamma: g,
        full_gamma: full,
        warnings,
        passed_over,
        underdamped,
    } = found;
    red.warnings.extend(warnings.iter().map(|w| ReduceWarning::Note(w.to_string())));
    if !passed_over.is_empty() {
        red.warnings.push(ReduceWarning::Note(format!(
            "--auto passed over candidates that could not be computed: {}",
            passed_over.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
        )));
    }
    if !underdamped.is_empty() {
        red.warnings.push(ReduceWarning::Note(format!(
            "--auto passed over candidates that ring at the controller's sample time: {}",
            underdamped.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
        )));
    }
    // The weighted Hankel values' note is expected with the weighting: in the brief form it
    // is part of the result line.
    let weighted_note = |w: &ReduceWarning| matches!(w, ReduceWarning::WeightedHankelValues);
    for w in &red.warnings {
        ctx.warn_unless_expected(&w.to_string(), weighted_note(w));
    }
    let note = if ctx.brief && red.warnings.iter().any(weighted_note) {
        "; `error_bound` is the weighted Hankel sum, not a bound on ‖K − K_r‖∞"
    } else {
        ""
    };
    crate::cli::eprint_line(&format!(
        "xytable: reduce --auto: {} of {} states by {} ({}, weighting {}), the reduced \
         controller's closed-loop γ = {g:.6} ≤ {} × the full order's {full:.6}{note}",
        red.order,
        red.order_from,
        red.method.label(),
        method_name(red.method),
        red.weighting.label(),
        opts.gamma_ratio
    ));
    Ok((red, g))
}

/// The (weighting, method) pairs `--auto` tries at each order
/// ([`AutoOptions::all_candidates`]): `--weighting` keeps only the pair it names and
/// `--method` only the method it names.
fn auto_candidates(args: &ReduceArgs) -> Vec<(Weighting, Method)> {
    AutoOptions::all_candidates()
        .into_iter()
        .filter(|&(w, m)| {
            args.weighting.is_none_or(|a| a.weighting() == w)
                && args.method.is_none_or(|a| a.method() == m)
        })
        .collect()
}

/// `--auto` for a combined design (iteration ≥ 2), `K = K_prev ∘ [K_new; [0 1]]`. The
/// design's plant is that iteration's Fig. 5.4 plant, built on the first loop with the
/// previous controller in it; its control input is the reference of that two-loop system,
/// `u_new`. In that convention the combined controller *is* `K_new` (the combination is an
/// identity on the two-loop system), so the criterion is applied to `K_new`: the
/// smallest order of `K_new` whose closed loop with the plant is stable with γ within 5 %
/// of the full order's; the delivered controller is `K_prev ∘ [K_new,r; [0 1]]` with the
/// previous controller kept exactly (it was reduced and checked in its own iteration).
/// Reducing the combination as a whole cannot be checked against this plant: expressing a
/// reduced combination in the `u_new` convention needs `Cpf_prev⁻¹`, whose poles are the
/// zeros of `Cpf_prev` — outside the unit circle for the default design — and the first
/// loop alone is not modelled at iteration ≥ 2.
fn auto_order_combined(
    plant: &crate::lti::GeneralizedPlant,
    previous: &StateSpace,
    new: &StateSpace,
    k_full: &StateSpace,
    args: &ReduceArgs,
    ctx: &Context,
) -> Result<(Reduction, f64)> {
    if new.nstates() == 0 {
        // synthesize kept the previous controller (K_new = [1, 0]): nothing new to reduce.
        let note = format!(
            "combined design without a new dynamic part (the previous controller was kept): \
             delivered unchanged with its {} states",
            k_full.nstates()
        );
        ctx.warn(&note);
        // The γ of the delivered controller: its closed loop with this iteration's plant.
        let gamma = closed_loop_norm(plant, new)?.ok_or_else(|| {
            crate::Error::numerical(
                "the kept previous controller does not stabilise this iteration's generalized \
                 plant",
            )
            .context(args.input.display())
        })?;
        let red = Reduction {
            sys: k_full.clone(),
            method: Method::Truncation,
            weighting: Weighting::None,
            hankel_singular_values: Vec::new(),
            error_bound: 0.0,
            order_from: k_full.nstates(),
            order: k_full.nstates(),
            unstable_states: 0,
            separation_x_norm: 0.0,
            warnings: vec![ReduceWarning::Note(note)],
        };
        return Ok((red, gamma));
    }
    let (red_new, gamma) = auto_order(plant, new, args, ctx, None)?;
    let sys = crate::synth::xy::combine_with_previous(previous, &red_new.sys)
        .map_err(|e| crate::Error::from(e).in_file(&args.input))?;
    let order = sys.nstates();
    let note = format!(
        "combined design: the new part was reduced from {} to {} states against the design's \
         plant (γ = {gamma:.6}); the previous controller's {} states are kept exactly, so the \
         Hankel singular values and the error bound are those of the new part",
        red_new.order_from,
        red_new.order,
        previous.nstates()
    );
    ctx.warn(&note);
    let mut warnings = red_new.warnings.clone();
    warnings.push(ReduceWarning::Note(note));
    Ok((Reduction { sys, order_from: k_full.nstates(), order, warnings, ..red_new }, gamma))
}

/// The warnings as they are printed and recorded.
fn texts(warnings: &[ReduceWarning]) -> Vec<String> {
    warnings.iter().map(ToString::to_string).collect()
}

/// The long name of a method, for messages.
fn method_name(method: Method) -> &'static str {
    match method {
        Method::Truncation => "balanced truncation",
        Method::SingularPerturbation => "balanced singular perturbation approximation",
    }
}

/// A `design` in, a `controller` out (XY flow), or a `statespace` (generic designs).
/// The DC gain of a design's continuous nominal model (XY designs), for the static gain of
/// the delivered controller.
fn nominal_dc(wire: &crate::io::design::DesignWire) -> Option<Vec<f64>> {
    let xy = wire.xy.as_ref()?;
    let g = xy.nominal_continuous.to_statespace().ok()?;
    // One output per measurement channel (the camera alone: one).
    crate::synth::xy::dc_gains(&g, 0)
}

fn run_design(args: &ReduceArgs, ctx: &Context) -> Result<()> {
    let (wire, k_full, bytes) = crate::io::design::read_design(&args.input)?;
    let in_file = |e: crate::InputError| crate::Error::from(e.in_file(&args.input));
    let weighted = args.weighting.map(WeightingArg::weighting) == Some(Weighting::ClosedLoop);
    let plant = || -> Result<crate::lti::GeneralizedPlant> {
        let Some(pw) = &wire.generalized_plant else {
            return Err(in_file(
                crate::InputError::new(
                    "the design holds no generalized plant (a design written before it was \
                     recorded): use --order N without --weighting closed-loop",
                )
                .field(".generalized_plant"),
            ));
        };
        pw.to_plant().map_err(in_file)
    };
    let (red, mut gamma) = if args.auto {
        let plant = plant()?;
        match &wire.combination {
            None => auto_order(&plant, &k_full, args, ctx, nominal_dc(&wire))?,
            Some(c) => {
                let (previous, new) = c.to_statespaces().map_err(|e| e.in_file(&args.input))?;
                auto_order_combined(&plant, &previous, &new, &k_full, args, ctx)?
            }
        }
    } else if weighted {
        if wire.combination.is_some() {
            return Err(in_file(
                crate::InputError::new(
                    "--weighting closed-loop with --order is not available for a combined \
                     design (iteration ≥ 2): use --auto, which reduces its new part against \
                     the design's plant",
                )
                .field("--weighting"),
            ));
        }
        let plant = plant()?;
        let order = order_arg(args)?;
        let method = args.method.map_or(Method::Truncation, MethodArg::method);
        let red = weighted_balred(&plant.sys, plant.nmeas, plant.ncon, &k_full, order, method)
            .map_err(|e| crate::Error::from(e).in_file(&args.input))?;
        for w in &red.warnings {
            ctx.warn(&w.to_string());
        }
        (red, wire.closed_loop.norm)
    } else {
        (reduce(&k_full, args, ctx)?, wire.closed_loop.norm)
    };
    let reduction = ReductionWire::from_reduction(&red);
    let provenance = Some(provenance(args, ctx, &bytes));
    match &wire.xy {
        Some(xy) => {
            let axis_label = xy.axis.as_deref().unwrap_or("x");
            let axis = crate::sim::Axis::from_label(axis_label).ok_or_else(|| {
                in_file(
                    crate::InputError::new(format!("unknown axis {axis_label:?}"))
                        .field(".xy.axis"),
                )
            })?;
            // The reduced controller's static gain on the nominal model, set to 1 again
            // (--auto judged its candidates so corrected; --order is corrected here, and its
            // γ computed again; a combined design's parts were set by synthesize).
            let mut warnings = texts(&red.warnings);
            let mut sys = red.sys.clone();
            if wire.combination.is_none() && !args.auto {
                match nominal_dc(&wire)
                    .and_then(|g0| crate::synth::xy::with_unit_static_gain_channels(&sys, &g0))
                {
                    Some((k, _)) => {
                        if let Some(pw) = &wire.generalized_plant {
                            let plant = pw.to_plant().map_err(in_file)?;
                            if let Some(g) = closed_loop_norm(&plant, &k)? {
                                gamma = g;
                            }
                        }
                        sys = k;
                    }
                    None => warnings.push(
                        "the reduced controller's static gain could not be set to 1 on the nominal model".into(),
                    ),
                }
            }
            for w in warnings.iter().skip(red.warnings.len()) {
                ctx.warn(w);
            }
            // The inputs as the design names them (several measurements), else [r, a_m].
            let inputs = match wire.controller.inputs.as_deref() {
                Some(names) if names.len() > 2 => names.to_vec(),
                _ => axis.law_columns().to_vec(),
            };
            let k = Controller { sys, axis, gamma, iteration: xy.iteration, inputs };
            let mut out =
                ControllerWire::from_controller(&k, Some(reduction), provenance, warnings);
            // synthesize kept the previous controller (K_new = [1, 0], no states of its own).
            let kept = match &wire.combination {
                Some(c) => c.to_statespaces().map_err(|e| e.in_file(&args.input))?.1.nstates() == 0,
                None => false,
            };
            if kept {
                out.kept_from_iteration = xy
                    .previous_designed_in
                    .or_else(|| xy.iteration.checked_sub(1).filter(|&i| i >= 1));
            }
            record_first_loop(args, &mut out, axis)?;
            write_controller(&args.output, &out)
        }
        None => {
            let mut out =
                StateSpaceWire::from_statespace(&red.sys, provenance, texts(&red.warnings));
            out.reduction = Some(reduction);
            write_json_atomic(&args.output, &out)
        }
    }
}
