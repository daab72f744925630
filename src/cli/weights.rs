//! `xytable weights bound.json --spec weights-spec.json -o weights.json`: the weight filters
//! of thesis section 5.1.2 — `Vr`, `Vn`, `We` as given, `Vd` and `Wu` given or fitted to the
//! bounds of `bound.json` — with their margins against the bounds.

use crate::cli::Context;
use crate::error::{Error, InputError, Result};
use crate::io::outputs::Outputs;
use crate::io::weights::{read_bound_view, read_weights_spec, WeightsWire};
use crate::synth::fit::{dense_grid, FitError};
use crate::synth::weights::{design_weights, WeightError, WeightWarning};
use std::path::{Path, PathBuf};

/// Arguments of `xytable weights`.
#[derive(Debug, clap::Args)]
pub struct WeightsArgs {
    /// The bound artifact (kind `bound`, from `xytable bound`): grid, ΔG,max, Φd, |TF_u|.
    pub bound: PathBuf,
    /// The weights spec (kind `weights_spec`): `Vr`, `Vn`, `We` as text; `Vd`, `Wu` as text
    /// or fit directives.
    #[arg(long)]
    pub spec: PathBuf,
    /// Also write the thesis' Fig. 5.5 as SVG: |Vd| against sqrt(Φd,max), |Wu| against
    /// |TF_u|/F_rms and |Wu·Vd| against ΔG,max on the bound's grid, against the models' true
    /// frequency (the weights evaluated where the bilinear map puts it).
    #[arg(long, value_name = "SVG")]
    pub svg: Option<PathBuf>,
    /// Iterations ≥ 2: the previous controller (kind `controller`). The bound is then of the
    /// two-loop system, which has no actuator model of its own: |TF_u| is taken from
    /// `--first-loop-bound` through the previous controller (see
    /// `synth::weights::actuator_gain_through_previous`). Needs `--first-loop-bound`.
    #[arg(long, value_name = "K.json", requires = "first_loop_bound")]
    pub previous: Option<PathBuf>,
    /// Iterations ≥ 2: iteration 1's bound (first-loop nominal and |TF_u| on the same grid).
    #[arg(long, value_name = "bound.json", requires = "previous")]
    pub first_loop_bound: Option<PathBuf>,
    /// The measurement's latency in samples of the models (e.g. the camera's frame, as
    /// `xytable friction` estimates it in `latency_samples`): the design's tracking error is
    /// `z^{−L} r − y`, so that the true position, which the measurement shows L samples late,
    /// tracks r. Overrides the spec's `reference_delay_samples`.
    #[arg(long, value_name = "L", conflicts_with = "reference_delay_from")]
    pub reference_delay: Option<usize>,
    /// The same, from a `friction` artifact's estimated `latency_samples` (data of the same
    /// sample time as the models).
    #[arg(long, value_name = "FRICTION.json")]
    pub reference_delay_from: Option<PathBuf>,
    /// The identified first-loop models (kind `model`, the bound's) on which the spec's
    /// `damping_search` predicts what each candidate design does to the resonances' damping
    /// (`synth::damping`); without them the spec's `robust_margin_relative` is used as it is.
    /// Repeatable. Not with `--previous` (the models of later iterations are of the two-loop
    /// system).
    #[arg(long = "damping-model", value_name = "MODEL.json", conflicts_with = "previous")]
    pub damping_models: Vec<PathBuf>,
    /// Output file (kind `weights`).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Runs `xytable weights`.
pub fn run(args: WeightsArgs, ctx: &Context) -> Result<()> {
    let mut out = Outputs::new()
        .input("BOUND", &args.bound)
        .input("--damping-model", &args.damping_models)
        .input("--spec", &args.spec)
        .input("--previous", &args.previous)
        .input("--first-loop-bound", &args.first_loop_bound)
        .output("-o", &args.output)
        .output("--svg", &args.svg)
        .check()?;
    let (mut bound, bound_bytes) = read_bound_view(&args.bound)?;
    let extra_inputs = match (&args.previous, &args.first_loop_bound) {
        (Some(kp), Some(bp)) => {
            let axis = bound.axis.clone();
            through_previous(&mut bound.data, &args.bound, axis.as_deref(), kp, bp)?
        }
        _ => Vec::new(),
    };
    let (mut spec, spec_wire, spec_bytes) = read_weights_spec(&args.spec)?;
    let mut delay_input = None;
    let from_friction = match &args.reference_delay_from {
        Some(p) => {
            let (f, bytes) = crate::io::friction::read_friction(p)?;
            delay_input = Some((p.clone(), bytes));
            Some(f.latency_samples)
        }
        None => None,
    };
    if let Some(l) = args.reference_delay.or(from_friction) {
        if l > 1000 {
            return Err(InputError::new(format!("expected at most 1000 samples, found {l}"))
                .field("--reference-delay")
                .into());
        }
        spec.reference_delay_samples = l;
    }
    if let (Some(a), Some(b)) = (&spec_wire.axis, &bound.axis) {
        if a != b {
            return Err(InputError::new(format!(
                "axis {a:?} differs from the bound's axis {b:?} ({})",
                args.bound.display()
            ))
            .field(".axis")
            .in_file(&args.spec)
            .into());
        }
    }
    // The design is continuous through the bilinear map of the model's sample time: the
    // bounds are imposed at the frequencies that map carries them to.
    let dt = bound.nominal.time.dt().expect("read_bound_view checks a discrete nominal");
    let data = bound.data.on_bilinear_axis(dt);
    let weights_error = |e: WeightError| match e {
        // Grid and bound values come from bound.json; everything else from the spec.
        WeightError::Fit(
            f @ (FitError::BadGrid { .. }
            | FitError::ShortGrid(_)
            | FitError::BadValue { .. }
            | FitError::Length { .. }
            | FitError::ZeroBound),
        ) => Error::from(WeightError::Fit(f)).in_file(&args.bound),
        other => Error::from(other).in_file(&args.spec),
    };
    // G_τ = e^{−jωτ}G/(1 − (1 − e^{−jωτ})G) is the first loop's own change (its PD acts on
    // u − p_m); iterations ≥ 2 design around the two-loop system, whose prefilter and
    // feedback differ, so the demand is iteration 1's and not applied to it.
    let latency_dropped = args.previous.is_some() && spec.latency_uncertainty_samples > 0.0;
    if latency_dropped {
        spec.latency_uncertainty_samples = 0.0;
    }
    let mut design = design_weights(&spec, &data).map_err(weights_error)?;
    if latency_dropped {
        design.warnings.push(WeightWarning::Note(
            "latency_uncertainty_samples: with --previous the model is the two-loop system, \
             not a first loop acting on its error, so the latency demand (iteration 1's) is \
             not applied"
                .to_string(),
        ));
    }
    let search = match &spec_wire.damping_search {
        Some(w) => Some(w.to_search().map_err(|e| Error::from(e.in_file(&args.spec)))?),
        None => None,
    };
    let channel_search = channel_search_of(&bound, &spec, &spec_wire, &args)?;
    let xy = crate::synth::xy::XyOptions { tune_we: true, ..Default::default() };
    let mut allocation = None;
    let mut model_inputs = Vec::new();
    let mut search_wire = None;
    match (&search, args.damping_models.is_empty()) {
        (Some(search), false) => {
            let mut models = Vec::new();
            for p in &args.damping_models {
                let (wire, sys, bytes) =
                    crate::io::model::read_first_loop_model(p, "the damping search")?;
                // With channels the prediction closes every channel the controller reads.
                let sys =
                    match (&channel_search, &wire.outputs) {
                        (None, _) => sys,
                        (Some(_), Some(o)) => o
                            .low_order
                            .to_statespace()
                            .map_err(|e| Error::from(e.in_file(p).field(".outputs.low_order")))?,
                        (Some(cs), None) => return Err(InputError::new(format!(
                            "a model of one output, and the bound has the measurement channels {}",
                            cs.channels
                                .iter()
                                .map(|c| c.column.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                        .field(".outputs")
                        .in_file(p)
                        .hint("give the models the bound was made of (identify --output-column …)")
                        .into()),
                    };
                models.push((p.display().to_string(), sys));
                model_inputs.push((p.clone(), bytes));
            }
            let report = crate::synth::damping::search_robust_margin(
                &spec,
                &data,
                &bound.nominal,
                &bound.data.omega_rad_s,
                &models,
                search,
                &xy,
                channel_search.as_ref(),
            )
            .map_err(|e| match e {
                crate::synth::damping::DampingError::Weights { source, .. } => {
                    weights_error(source)
                }
                other => Error::numerical(other).context("damping search").context(format!(
                    "{}, {}",
                    args.bound.display(),
                    args.spec.display()
                )),
            })?;
            let step = &report.steps[report.chosen];
            spec.robust_margin_relative = step.robust_margin_relative;
            let mut latency_note = None;
            if let Some((latency, candidate, error)) = &report.latency_failure {
                latency_note = Some(WeightWarning::Note(format!(
                    "damping search: with latency_uncertainty_samples = {latency} the weights or \
                     the design failed at robust_margin_relative {candidate} ({error}); the \
                     candidates were tried without the latency demand"
                )));
            } else if step.latency_uncertainty_samples < spec.latency_uncertainty_samples {
                let with_latency: Vec<String> = report
                    .steps
                    .iter()
                    .filter(|s| s.latency_uncertainty_samples == spec.latency_uncertainty_samples)
                    .map(|s| {
                        format!(
                            "R {}: tracking {:.2}× the first loop's{}",
                            s.robust_margin_relative,
                            s.tracking_improvement,
                            s.worst.as_ref().map_or(String::new(), |m| format!(
                                ", damping {:.2}× the demand",
                                m.ratio() / search.margin
                            ))
                        )
                    })
                    .collect();
                latency_note = Some(WeightWarning::Note(format!(
                    "damping search: with latency_uncertainty_samples = {} no candidate both keeps the resonances' damping and tracks better than the first loop alone on the nominal model ({}); the design tolerates no camera latency beyond the models' (the first loop with that much more would ring beyond what a useful design can cover)",
                    spec.latency_uncertainty_samples,
                    with_latency.join("; ")
                )));
            }
            spec.latency_uncertainty_samples = step.latency_uncertainty_samples;
            let names = models.iter().map(|(n, _)| n.clone()).collect();
            let wire = crate::io::weights::SearchReportWire::from_report(&report, search, names);
            allocation = report.channels;
            design = report.weights;
            design.warnings.extend(latency_note);
            for (candidate, error) in &report.failed {
                design.warnings.push(WeightWarning::Note(format!(
                    "damping search: robust_margin_relative {candidate} left out: {error}"
                )));
            }
            if !wire.passed {
                let worst = step.worst.as_ref().map_or("no resonance".to_string(), |worst| {
                    format!(
                        "worst: {} at {:.1} rad/s, ζ {:.4} assumed (the model's {:.4}) {:+.4} \
                         from retention {:.3} = {:.4} against {:.4}",
                        worst.model,
                        worst.frequency_rad_s,
                        worst.assumed_zeta,
                        worst.model_zeta,
                        worst.predicted_zeta - worst.assumed_zeta,
                        worst.retention,
                        worst.predicted_zeta,
                        worst.required_zeta
                    )
                });
                design.warnings.push(WeightWarning::Note(format!(
                    "damping search: no robust_margin_relative of {:?} keeps every resonance's \
                     predicted damping {:.2}× above min({}, its own) with a design that tracks \
                     better than the first loop alone; kept {} (tracking {:.2}× the first \
                     loop's on the nominal model; {worst})",
                    search.robust_margin_relative,
                    search.margin,
                    search.required_damping,
                    step.robust_margin_relative,
                    step.tracking_improvement,
                )));
            }
            search_wire = Some(wire);
        }
        // Iterations ≥ 2 design around the two-loop system: the search is iteration 1's.
        (Some(_), true) if args.previous.is_some() => {}
        (Some(_), true) => design.warnings.push(WeightWarning::Note(
            "damping_search: no --damping-model given, the spec's robust_margin_relative is used"
                .to_string(),
        )),
        (None, false) => {
            return Err(InputError::new(
                "the spec has no damping_search: nothing to predict on the models",
            )
            .field("--damping-model")
            .into())
        }
        (None, true) => {}
    }
    // A fit that no order brings within the spec's tolerance is kept as a conservative
    // cover (it still overbounds): expected, one note for the stage in the brief form.
    let loose: Vec<String> = [("Vd", &spec.vd, &design.vd_fit), ("Wu", &spec.wu, &design.wu_fit)]
        .into_iter()
        .filter_map(|(name, source, fit)| match (source, fit) {
            (crate::synth::weights::WeightSource::Fit(d), Some(f)) if !f.tolerance_met => {
                let db = f.tried.iter().find(|(o, _)| *o == f.order).map_or(f64::NAN, |t| t.1);
                Some(format!(
                    "{name} order {} ({db:.1} dB mean overbound, tolerance {} dB)",
                    f.order, d.tolerance_db
                ))
            }
            _ => None,
        })
        .collect();
    for w in &design.warnings {
        let tolerance = matches!(w, WeightWarning::FitTolerance { .. });
        ctx.warn_unless_expected(&w.to_string(), tolerance && !loose.is_empty());
    }
    if ctx.brief && !loose.is_empty() {
        ctx.note(&format!(
            "weights{}: fits kept looser than the spec's tolerance, as conservative covers: \
             {}; a higher max_order or tolerance_db in the spec's fit changes it",
            axis_suffix(spec_wire.axis.as_deref().or(bound.axis.as_deref())),
            loose.join(", ")
        ));
    }
    let mut prov = ctx.provenance();
    prov.add_input(&args.bound, &bound_bytes);
    prov.add_input(&args.spec, &spec_bytes);
    for (p, b) in extra_inputs.iter().chain(&delay_input).chain(&model_inputs) {
        prov.add_input(p, b);
    }
    let f_rms = match &spec.wu {
        crate::synth::weights::WeightSource::Fit(d) => d.f_rms_n.unwrap_or(spec.f_rms_n),
        crate::synth::weights::WeightSource::Given(_) => spec.f_rms_n,
    };
    let axis = spec_wire.axis.clone().or(bound.axis.clone());
    let dense = dense_grid(&data.omega_rad_s).len();
    if let Some(svg) = &args.svg {
        let title = format!("weights{} against their bounds", axis_suffix(axis.as_deref()));
        let text = crate::plot::design::weights_figure(&design.weights, &data, dt, f_rms, &title);
        out.text(svg, text);
    }
    let mut wire = WeightsWire::from_design(
        &design,
        axis,
        f_rms,
        (spec.robust_margin, spec.robust_margin_relative),
        dense,
        Some(prov),
    );
    wire.damping_search = search_wire;
    if let Some(cs) = &channel_search {
        let a = match allocation {
            Some(a) => a,
            None => cs
                .design(&design, spec.robust_margin, spec.robust_margin_relative, &xy)
                .map_err(|e| match e {
                    crate::synth::channels::AllocationError::Weights(w) => weights_error(w),
                    crate::synth::channels::AllocationError::Design(d) => Error::numerical(d)
                        .context("the channels' shares")
                        .context(format!("{}, {}", args.bound.display(), args.spec.display())),
                })?,
        };
        for r in a.rounds.iter().filter_map(|r| r.error.as_ref()) {
            ctx.warn(&format!("the channels' shares: a round failed and the rounds stopped: {r}"));
        }
        wire.channels = Some(
            a.channels.iter().map(crate::io::weights::ChannelWeightsWire::from_weights).collect(),
        );
        wire.channel_allocation = Some(crate::io::weights::AllocationWire::from_allocation(&a));
    }
    out.json(&args.output, &wire)?;
    out.commit()
}

/// The measurement channels of a bound that has several (`synth::damping::ChannelSearch`):
/// each channel's cover and nominal gain on the design's axis, the camera's noise weight the
/// axis' `Vn`, each further channel's from the spec's `channels`, every `Vd_k` fitted with
/// the spec's `Vd` directive.
fn channel_search_of(
    bound: &crate::io::weights::BoundInput,
    spec: &crate::synth::weights::WeightsSpec,
    spec_wire: &crate::io::weights::WeightsSpecWire,
    args: &WeightsArgs,
) -> Result<Option<crate::synth::damping::ChannelSearch>> {
    use crate::synth::damping::{ChannelSearch, SearchChannel};
    let Some(cb) = &bound.channels else {
        if spec_wire.channels.is_some() {
            return Err(InputError::new(format!(
                "the spec gives measurement channels, and {} is a bound of one output",
                args.bound.display()
            ))
            .field(".channels")
            .in_file(&args.spec)
            .hint("bound models of several outputs (identify --output-column x_m,enc_r_x,…)")
            .into());
        }
        return Ok(None);
    };
    let crate::synth::weights::WeightSource::Fit(directive) = &spec.vd else {
        return Err(InputError::new(
            "a given Vd with measurement channels: each channel's Vd is fitted to its cover",
        )
        .field(".Vd")
        .in_file(&args.spec)
        .hint("give Vd as {\"fit\": {…}}")
        .into());
    };
    let dt = bound.nominal.time.dt().expect("read_bound_view checks a discrete nominal");
    let on_axis = |cover: &[f64]| {
        let mut data = bound.data.clone();
        data.cover = cover.to_vec();
        data.on_bilinear_axis(dt).cover
    };
    let omega = bound.data.on_bilinear_axis(dt).omega_rad_s;
    let mut channels = Vec::with_capacity(cb.covers.len());
    for (k, c) in cb.covers.iter().enumerate() {
        let vn = if k == 0 {
            None
        } else {
            match spec_wire.channels.as_ref().and_then(|m| m.get(&c.column)) {
                Some(ch) => Some(ch.vn.clone()),
                None => {
                    return Err(InputError::new(format!(
                        "no noise weight for the measurement channel {} of {}",
                        c.column,
                        args.bound.display()
                    ))
                    .field(format!(".channels.{}.Vn", c.column))
                    .in_file(&args.spec)
                    .into())
                }
            }
        };
        let gain: Vec<f64> = c.nominal_response.iter().map(|g| g.norm()).collect();
        channels.push(SearchChannel {
            column: c.column.clone(),
            cover: on_axis(&c.cover),
            nominal_gain: on_axis(&gain),
            vn,
        });
    }
    if let Some(extra) = spec_wire
        .channels
        .iter()
        .flat_map(|m| m.keys())
        .find(|col| !cb.covers.iter().skip(1).any(|c| c.column == **col))
    {
        return Err(InputError::new(format!(
            "channel {extra} is not a further measurement of {} (its channels: {})",
            args.bound.display(),
            cb.covers.iter().map(|c| c.column.as_str()).collect::<Vec<_>>().join(", ")
        ))
        .field(format!(".channels.{extra}"))
        .in_file(&args.spec)
        .into());
    }
    Ok(Some(ChannelSearch {
        nominal: cb.nominal.clone(),
        omega,
        channels,
        vd_fit: directive.clone(),
    }))
}

/// `" (x)"` for a known axis, empty otherwise.
pub(crate) fn axis_suffix(axis: Option<&str>) -> String {
    axis.map_or(String::new(), |a| format!(" ({a})"))
}

/// Iterations ≥ 2: replaces the two-loop bound's (empty) |TF_u| by iteration 1's taken
/// through the previous controller (`synth::weights::actuator_gain_through_previous`);
/// returns the files read, for the provenance.
fn through_previous(
    data: &mut crate::synth::weights::BoundData,
    bound_path: &Path,
    axis: Option<&str>,
    kp: &Path,
    bp: &Path,
) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let (first, first_bytes) = read_bound_view(bp)?;
    let (k, _, k_bytes) = crate::io::controller::read_controller(kp)?;
    crate::io::consistency::same_axis(&[
        (bound_path, ".axis", axis),
        (bp, ".axis", first.axis.as_deref()),
        (kp, ".axis", Some(k.axis.label())),
    ])?;
    let omega = &data.omega_rad_s;
    if first.data.omega_rad_s.len() != omega.len()
        || first.data.omega_rad_s.iter().zip(omega).any(|(a, b)| (a - b).abs() > 1e-9 * b)
    {
        return Err(InputError::new(format!(
            "its frequency grid differs from {}'s ({} against {} points)",
            bound_path.display(),
            first.data.omega_rad_s.len(),
            omega.len()
        ))
        .field(".omega_rad_s")
        .in_file(bp)
        .into());
    }
    if first.data.actuator_gain_max.iter().all(|&g| g == 0.0) {
        return Err(InputError::new("no actuator model (actuator_gain_max is empty)")
            .field(".actuator_gain_max")
            .in_file(bp)
            .into());
    }
    let g1 = crate::lti::freq::freqresp_siso(&first.nominal, omega);
    let kj = crate::lti::freq::freqresp(&k.sys, omega);
    let cpf: Vec<_> = kj.iter().map(|m| m[(0, 0)]).collect();
    let cfb: Vec<_> = kj.iter().map(|m| -m[(0, 1)]).collect();
    data.actuator_gain_max = crate::synth::weights::actuator_gain_through_previous(
        &first.data.actuator_gain_max,
        &g1,
        &cpf,
        &cfb,
    );
    Ok(vec![(bp.to_path_buf(), first_bytes), (kp.to_path_buf(), k_bytes)])
}
