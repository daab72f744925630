//! `xytable reduce SYS.json (--order N | --auto) [--method truncation|spa] -o out.json`:
//! Schur balanced truncation or the balanced singular perturbation approximation of a
//! `statespace`, `controller` or `design` artifact, keeping its unstable part exactly.
//!
//! The output has the input's kind (`statespace` with its input/output names, or
//! `controller` with its axis, γ and iteration), and a `reduction` object with the method,
//! the Hankel singular values of the stable part, the error bound `2 Σ` of the discarded
//! ones, and the orders before and after.

use crate::cli::Context;
use crate::error::Result;
use crate::io::artifact::{read_bytes, write_json_atomic};
use crate::io::controller::{read_controller, write_controller, Controller, ControllerWire};
use crate::io::statespace::{read_statespace, ReductionWire, StateSpaceWire};
use crate::lti::StateSpace;
use crate::reduce::{
    balred, weighted_balred, Method, ReduceError, Reduction, WeightedError, Weighting,
};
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
    crate::io::outputs::Outputs::new()
        .input("INPUT", &args.input)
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
    let (sys, wire, bytes) = read_statespace(&args.input)?;
    let red = reduce(&sys, args, ctx)?;
    let mut out = StateSpaceWire::from_statespace(
        &red.sys,
        Some(provenance(args, ctx, &bytes)),
        red.warnings.clone(),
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
    let (k, _wire, bytes) = read_controller(&args.input)?;
    let red = reduce(&k.sys, args, ctx)?;
    let reduced = Controller { sys: red.sys.clone(), ..k };
    let reduction = ReductionWire::from_reduction(&red);
    let out = ControllerWire::from_controller(
        &reduced,
        Some(reduction),
        Some(provenance(args, ctx, &bytes)),
        red.warnings.clone(),
    );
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
        ctx.warn(w);
    }
    Ok(red)
}

fn provenance(args: &ReduceArgs, ctx: &Context, bytes: &[u8]) -> crate::io::Provenance {
    let mut provenance = ctx.provenance();
    provenance.add_input(&args.input, bytes);
    provenance
}

/// The closed-loop norm of the design's generalized plant with a discrete controller mapped
/// to continuous time (inverse Tustin), or `None` when the loop is unstable.
fn closed_loop_norm(plant: &crate::lti::GeneralizedPlant, k: &StateSpace) -> Result<Option<f64>> {
    closed_loop_norm_against(plant, k, f64::INFINITY)
}

/// As [`closed_loop_norm`], but a norm already above `limit` is returned without the grid
/// refinement (which can only raise it): the order search needs the exact value only of
/// the candidates that may meet the criterion.
fn closed_loop_norm_against(
    plant: &crate::lti::GeneralizedPlant,
    k: &StateSpace,
    limit: f64,
) -> Result<Option<f64>> {
    let kc = match k.time {
        crate::lti::TimeBase::Discrete { .. } => crate::lti::discretize::d2c_tustin(k, None)
            .map_err(|e| {
                crate::Error::Numerical(format!("inverse Tustin map of the controller: {e}"))
            })?,
        crate::lti::TimeBase::Continuous => k.clone(),
    };
    let cl = crate::lti::connect::lft_lower(&plant.sys, &kc, plant.nmeas, plant.ncon)
        .map_err(|e| crate::Error::Numerical(format!("closed loop: {e}")))?;
    // Balanced state scaling first: the closed loop joins the plant's and the mapped
    // controller's coordinates, and without it the Hamiltonians of the norm's level-set
    // test are badly scaled (‖H‖₁ ≈ 3e10 for the default x design), which lost the
    // crossings of a flat peak (a similarity-transformed controller then reported the DC
    // value 1.04688 instead of the peak 1.04824 at 8.9 rad/s).
    let cl = crate::lti::norms::balance_states(&cl);
    // Even so, the level-set test can stop below a flat peak: the grid check catches it.
    match crate::lti::norms::hinf_norm_grid_checked(&cl, limit) {
        Ok(n) => Ok(Some(n)),
        Err(e) if e.is_unstable() => Ok(None),
        Err(e) => Err(e.into()),
    }
}

/// `--auto`: the smallest order whose closed loop with `plant` is stable with
/// ‖T_zw‖∞ ≤ 1.05 × that of the full-order `k`. At each order the candidates of
/// [`auto_candidates`] are tried in turn (unweighted truncation and singular perturbation,
/// then closed-loop weighted singular perturbation and truncation); returns the first
/// reduction that meets the criterion and its norm.
fn auto_order(
    plant: &crate::lti::GeneralizedPlant,
    k: &StateSpace,
    args: &ReduceArgs,
    ctx: &Context,
    static_gain: Option<f64>,
) -> Result<(Reduction, f64)> {
    let full = closed_loop_norm(plant, k)?.ok_or_else(|| {
        crate::Error::Numerical(format!(
            "{}: the full-order controller does not stabilise the design's plant",
            args.input.display()
        ))
    })?;
    let candidates = auto_candidates(args);
    let limit = AUTO_GAMMA_RATIO * full;
    // Candidates whose projection or residualisation is singular (a multiple σ at the
    // split) are passed over; the search goes on with the others and higher orders.
    let mut passed_over = Vec::new();
    for order in 1..=k.nstates() {
        for &(weighting, method) in &candidates {
            let mut red = match reduce_candidate(plant, k, order, weighting, method) {
                Ok(r) => r,
                Err(WeightedError::Reduce(ReduceError::OrderBelowUnstable { .. })) => break,
                Err(WeightedError::Reduce(
                    e @ (ReduceError::SingularResidualisation { .. }
                    | ReduceError::SingularProjection { .. }),
                )) => {
                    passed_over.push(format!(
                        "order {order}, {} ({} weighting): {e}",
                        method.label(),
                        weighting.label()
                    ));
                    continue;
                }
                Err(e) => return Err(crate::Error::from(e).in_file(&args.input)),
            };
            // Each candidate with its static gain on the nominal model set to 1 (truncation
            // moves it), so that the criterion judges what is delivered; where the corrected
            // candidate misses the criterion and the plain one meets it, the plain one, with
            // a warning.
            let corrected =
                static_gain.and_then(|g0| crate::synth::xy::with_unit_static_gain(&red.sys, g0));
            let g = match corrected {
                Some((k1, alpha)) => match closed_loop_norm_against(plant, &k1, limit)? {
                    Some(g) if g <= limit => {
                        red.sys = k1;
                        Some(g)
                    }
                    _ => {
                        let g = closed_loop_norm_against(plant, &red.sys, limit)?;
                        if g.is_some_and(|g| g <= limit) {
                            red.warnings.push(format!(
                                "the static gain correction (prefilter × {alpha:.4}) would take the closed-loop γ beyond {AUTO_GAMMA_RATIO} × the full order's: delivered without it, T(0) = {:.4} on the nominal model",
                                1.0 / alpha
                            ));
                        }
                        g
                    }
                },
                None => closed_loop_norm_against(plant, &red.sys, limit)?,
            };
            let Some(g) = g else { continue };
            if g <= limit {
                if !passed_over.is_empty() {
                    red.warnings.push(format!(
                        "--auto passed over candidates that could not be computed: {}",
                        passed_over.join("; ")
                    ));
                }
                // The weighted Hankel values' note is expected with the weighting: in the
                // brief form it is part of the result line.
                let weighted_note = |w: &str| w.starts_with(WEIGHTED_NOTE_START);
                for w in &red.warnings {
                    ctx.warn_unless_expected(w, weighted_note(w));
                }
                let note = if ctx.brief && red.warnings.iter().any(|w| weighted_note(w)) {
                    "; `error_bound` is the weighted Hankel sum, not a bound on ‖K − K_r‖∞"
                } else {
                    ""
                };
                crate::cli::eprint_line(&format!(
                    "xytable: reduce --auto: {} of {} states by {} ({}, weighting {}), \
                     the reduced controller's closed-loop γ = {g:.6} ≤ {AUTO_GAMMA_RATIO} × \
                     the full order's {full:.6}{note}",
                    red.order,
                    red.order_from,
                    method.label(),
                    method_name(method),
                    weighting.label()
                ));
                return Ok((red, g));
            }
        }
    }
    Err(crate::Error::Numerical(format!(
        "{}: no order keeps the closed loop stable within 5 % of γ = {full} (tried: {})",
        args.input.display(),
        candidates
            .iter()
            .map(|(w, m)| format!("{} with {} weighting", m.label(), w.label()))
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

/// The (weighting, method) pairs `--auto` tries at each order, in this order: truncation,
/// then singular perturbation, with the controller's own Gramians; then singular
/// perturbation, then truncation, with the closed-loop weighted Gramians.
/// `--weighting` keeps only the pair it names and `--method` only the method it names.
///
/// The weighted pair reaches much lower orders (6 states instead of 13 for the default x
/// design, 8 instead of 12 for y), where keeping the controller's steady-state gain (its
/// near-integral action, where the tracking is decided) matters most: at 6 states both
/// weighted methods meet the γ criterion on x, but only the residualised controller keeps
/// the linearised two-loop checks of `evaluate` stable (worst |z| 0.99968, against 1.00012
/// for the truncated one and 0.99988 at full order); hence singular perturbation first.
/// With the weighted 6- and 8-state controllers `make iteration1` passes every check of
/// `evaluate`, with the tracking of the 13- and 12-state ones.
fn auto_candidates(args: &ReduceArgs) -> Vec<(Weighting, Method)> {
    let pairs = [
        (Weighting::None, Method::Truncation),
        (Weighting::None, Method::SingularPerturbation),
        (Weighting::ClosedLoop, Method::SingularPerturbation),
        (Weighting::ClosedLoop, Method::Truncation),
    ];
    pairs
        .into_iter()
        .filter(|&(w, m)| {
            args.weighting.is_none_or(|a| a.weighting() == w)
                && args.method.is_none_or(|a| a.method() == m)
        })
        .collect()
}

/// One reduction of the design's controller `k` to `order` states.
fn reduce_candidate(
    plant: &crate::lti::GeneralizedPlant,
    k: &StateSpace,
    order: usize,
    weighting: Weighting,
    method: Method,
) -> std::result::Result<Reduction, WeightedError> {
    match weighting {
        Weighting::None => Ok(balred(k, order, method)?),
        Weighting::ClosedLoop => {
            weighted_balred(&plant.sys, plant.nmeas, plant.ncon, k, order, method)
        }
    }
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
            crate::Error::Numerical(format!(
                "{}: the kept previous controller does not stabilise this iteration's \
                 generalized plant",
                args.input.display()
            ))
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
            warnings: vec![note],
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
    warnings.push(note);
    Ok((Reduction { sys, order_from: k_full.nstates(), order, warnings, ..red_new }, gamma))
}

/// The long name of a method, for messages.
fn method_name(method: Method) -> &'static str {
    match method {
        Method::Truncation => "balanced truncation",
        Method::SingularPerturbation => "balanced singular perturbation approximation",
    }
}

/// How `reduce::weighted`'s note on the weighted Hankel singular values begins.
const WEIGHTED_NOTE_START: &str = "closed-loop weighted reduction: the Hankel singular values";

/// `--auto` accepts γ up to this multiple of the full-order controller's.
const AUTO_GAMMA_RATIO: f64 = 1.05;

/// A `design` in, a `controller` out (XY flow), or a `statespace` (generic designs).
/// The DC gain of a design's continuous nominal model (XY designs), for the static gain of
/// the delivered controller.
fn nominal_dc(wire: &crate::io::design::DesignWire) -> Option<f64> {
    let xy = wire.xy.as_ref()?;
    let g = xy.nominal_continuous.to_statespace().ok()?;
    crate::synth::xy::dc_gain(&g, 0)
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
            ctx.warn(w);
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
            let mut warnings = red.warnings.clone();
            let mut sys = red.sys.clone();
            if wire.combination.is_none() && !args.auto {
                match nominal_dc(&wire)
                    .and_then(|g0| crate::synth::xy::with_unit_static_gain(&sys, g0))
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
            let k = Controller { sys, axis, gamma, iteration: xy.iteration };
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
            write_controller(&args.output, &out)
        }
        None => {
            let mut out =
                StateSpaceWire::from_statespace(&red.sys, provenance, red.warnings.clone());
            out.reduction = Some(reduction);
            write_json_atomic(&args.output, &out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-loop norm is a property of the transfer function: the same controller in
    /// its Schur coordinates (what `balred` returns at full order) must give the same value.
    /// Without the balanced state scaling of the closed loop, the norm's level-set test lost
    /// the crossings of the default x design's flat peak in those coordinates and returned
    /// the DC value 1.046883 instead of the peak 1.048240 at 8.94 rad/s.
    #[test]
    fn closed_loop_norm_does_not_depend_on_the_controller_coordinates() {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/design_x_iteration1.json"
        ));
        let (wire, k, _) = crate::io::design::read_design(path).unwrap();
        let plant = wire.generalized_plant.as_ref().unwrap().to_plant().unwrap();
        let full = closed_loop_norm(&plant, &k).unwrap().unwrap();
        // The design's own closed-loop check (synthesize, continuous controller before its
        // Tustin map; the map is exact, so the same to the norm's 2e-10 and the rounding
        // of the map): 1.048240419401924.
        let design = wire.closed_loop.norm;
        assert!((full - design).abs() <= 1e-8 * design, "{full} vs {design}");
        let rotated = balred(&k, k.nstates(), Method::Truncation).unwrap().sys;
        assert!((rotated.a.clone() - &k.a).norm() > 1e-3, "the coordinates differ");
        let g = closed_loop_norm(&plant, &rotated).unwrap().unwrap();
        assert!((g - full).abs() <= 1e-8 * full, "{g} vs {full}");
    }
}
