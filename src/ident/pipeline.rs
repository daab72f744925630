//! The `identify` stage on one experiment, steps 1–7 of the module documentation of
//! [`crate::ident`], and the order selection over candidate low orders.

use crate::ident::arx::{self, arx_fit_rows, ArxModel, ArxOrders};
use crate::ident::checks::*;
use crate::ident::spectra::log_grid;
use crate::ident::warning::IdentWarning;
use crate::ident::REVERSAL_WIDEN;
use crate::ident::{decimate, oe, reversal, spectra, validation};
use crate::ident::{FrequencyData, IdentError, IdentOptions, Identified, IoData, Validation};
use crate::lti::poles::EigenError;
use crate::lti::poly::poly_roots;
use nalgebra::Complex;
use validation::{CorrelationTest, SimError};

struct Prepared {
    u: Vec<f64>,
    y: Vec<f64>,
    f: Option<Vec<f64>>,
    /// The actuator's excess force (second ARX input), if used.
    x: Option<Vec<f64>>,
}

fn prepare(data: &IoData, opts: &IdentOptions) -> Prepared {
    let run = |x: &[f64]| {
        let mut x = x.to_vec();
        decimate::detrend(&mut x, opts.detrend);
        decimate::decimate(&x, opts.decimate, data.dt)
    };
    Prepared {
        u: run(&data.u),
        y: run(&data.y),
        f: data.actuator.as_deref().map(run),
        x: data.actuator_excess.as_deref().map(run),
    }
}

/// The high-order ARX model: with the actuator's excess force as a second input when it is
/// given and informative; otherwise (it is zero — no saturation, no compensation — or too
/// sparse for the C polynomial: a regressor beyond [`arx::MAX_REGRESSOR_COND`]) the
/// single-input model, with a warning that says why.
fn fit_arx(
    p: &Prepared,
    orders: ArxOrders,
    rows: Option<&[usize]>,
    segment: Option<&[usize]>,
    warnings: &mut Vec<IdentWarning>,
) -> Result<ArxModel, IdentError> {
    let fit = |x: Option<&[f64]>| match (rows, segment) {
        (Some(r), Some(s)) => arx::arx_fit_segments(&p.u, x, &p.y, orders, r, s),
        _ => arx_fit_rows(&p.u, x, &p.y, orders, rows),
    };
    let single = || fit(None);
    let Some(x) = p.x.as_deref() else { return single() };
    if x.iter().all(|v| *v == 0.0) {
        warnings.push(IdentWarning::Note(
            "the actuator's excess force is zero throughout (no saturation, no compensation): the single-input ARX model is used".to_string(),
        ));
        return single();
    }
    match fit(Some(x)) {
        Err(IdentError::NotExciting { cond, .. }) => {
            warnings.push(IdentWarning::Note(format!(
                "the actuator's excess force carries too little information for a second input (regressor condition {cond:.2e}): the single-input ARX model is used"
            )));
            single()
        }
        other => other,
    }
}

/// The rows of an ARX model with orders `o` free of saturation, None when `mask` is None.
fn rows_for(
    mask: Option<&(Vec<bool>, f64)>,
    o: ArxOrders,
    factor: usize,
    margin: usize,
    n_dec: usize,
) -> Option<Vec<usize>> {
    mask.map(|(m, _)| linear_rows(m, factor, margin, o.first_row(), n_dec))
}

/// The ARX model's pole of largest modulus, (|z|, ω = |arg z|/dt), when it lies on or
/// outside the unit circle.
fn unstable_arx_pole(arx: &ArxModel, dt: f64) -> Result<Option<(f64, f64)>, EigenError> {
    let roots = poly_roots(&arx.a)?;
    let Some(z) = roots.into_iter().max_by(|a, b| a.norm().total_cmp(&b.norm())) else {
        return Ok(None);
    };
    Ok((z.norm() >= 1.0).then(|| (z.norm(), z.arg().abs() / dt)))
}

/// A correlation test fails beyond chance when more than this fraction of its lags lie
/// outside the 99 % band. For a white sequence each lag lies outside with probability
/// 1 %, so 9 or more of 25 has probability below 1e-12; the pipeline's models have at most
/// 4 of 25 (whiteness) and 13 of 51 (independence) outside on the estimation data and 6 of 25
/// on the validation data, which the figures in the artifact show without a warning.
pub const RESIDUAL_FAIL_FRACTION: f64 = 1.0 / 3.0;

/// The low-order fit is poor when its NRMSE fit is this many percentage points below the
/// high-order model's on the same data (and its error more than twice as large): the
/// thesis' order 4 on a lightly damped record (a robot arm: 56.7 % against 97.6 %) or order
/// 2 on a two-mode one; the pipeline's order-6 models are within 0.3 points.
pub const POOR_FIT_POINTS: f64 = 20.0;

/// The warnings on the identified model as a whole (issue 17): residual tests failed beyond
/// chance, a low-order fit far below the high-order one, and data in which the output does
/// not depend on the input (Δn ≥ |Ĝn| at every grid frequency: no frequency at which the
/// model is known better than ±100 %).
fn diagnose(
    v: &Validation,
    g_high: &[Complex<f64>],
    delta_n: &[f64],
    order: usize,
    warnings: &mut Vec<IdentWarning>,
) {
    let mut failed = |name: &str, t: &CorrelationTest| {
        if t.lags_outside as f64 > RESIDUAL_FAIL_FRACTION * t.lags_tested as f64 {
            warnings.push(IdentWarning::Note(format!(
                "the residual test {name} fails: {} of {} lags lie outside the 99 % band ±{:.3} (largest {:.3} at lag {}): the ARX model has not captured the data (noise that is not white, feedback, a nonlinearity, or orders too low)",
                t.lags_outside, t.lags_tested, t.band_99, t.max_abs, t.max_lag
            )));
        }
    };
    failed("whiteness (ARX residuals, estimation data)", &v.whiteness);
    failed("independence (input vs ARX residuals, estimation data)", &v.independence);
    if let Some(t) = &v.validation_whiteness {
        failed("whiteness (ARX prediction errors, validation data)", t);
    }
    if let Some(t) = &v.validation_independence {
        failed("independence (input vs ARX prediction errors, validation data)", t);
    }
    let pairs = [
        ("estimation", Some(v.estimation), v.estimation_high),
        ("validation", v.validation, v.validation_high),
    ];
    for (data, low, high) in pairs {
        let (Some(low), Some(high)) = (low, high) else { continue };
        if low.fit_percent < high.fit_percent - POOR_FIT_POINTS && low.rms > 2.0 * high.rms {
            warnings.push(IdentWarning::PoorLowOrderFit {
                order,
                data,
                low_fit_percent: low.fit_percent,
                high_fit_percent: high.fit_percent,
            });
            break;
        }
    }
    let ratio = g_high
        .iter()
        .zip(delta_n)
        .map(|(g, d)| d / g.norm().max(f64::MIN_POSITIVE))
        .fold(f64::INFINITY, f64::min);
    if !delta_n.is_empty() && ratio >= 1.0 {
        warnings.push(IdentWarning::Note(format!(
            "the data are not informative: the 3σ bound Δn is at least |Ĝn| at every grid frequency (smallest Δn/|Ĝn| = {ratio:.2}), so the model cannot be told from zero anywhere: is the output driven by this input (columns, units, an input too small against the noise)? A design on this bound is not meaningful"
        )));
    }
}

/// The fraction of the grid at which `--order auto` wants the low-order model within the
/// high-order model's 3σ bound, |Ĝn − Ĝl| ≤ Δn: the thesis' criterion for the order (the
/// low-order model is then as good as the high-order one within its own uncertainty, and
/// Δl = Δn + bias at most doubles Δn); 95 % leaves room for the grid's few points at a
/// sharp resonance peak.
pub const AUTO_COVERAGE: f64 = 0.95;

/// How far (percentage points of NRMSE fit) below the best candidate's fit the chosen order
/// may be.
pub const AUTO_FIT_POINTS: f64 = 2.0;

/// One candidate order of `--order auto`.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderCandidate {
    /// The order.
    pub order: usize,
    /// NRMSE fit (%) of its simulation on the fit data.
    pub fit_percent: f64,
    /// Fraction of the grid with |Ĝn − Ĝl| ≤ Δn.
    pub bound_coverage: f64,
    /// Its output-error loss.
    pub final_loss: f64,
    /// The reduction stopped at the stability margin.
    pub at_stability_margin: bool,
}

/// How `--order auto` chose the low order.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderSelection {
    /// The order chosen.
    pub chosen: usize,
    /// Which data the fits are on: `validation` when given, else `estimation`.
    pub fit_data: String,
    /// Whether the chosen order meets both criteria (else it is the closest).
    pub meets_criteria: bool,
    /// Every order tried, 1 … max.
    pub candidates: Vec<OrderCandidate>,
}

/// `--order auto`: the low-order models of orders 1 … `max_order` (each the output-error
/// reduction of [`oe::reduce_min_variance`]) and the smallest order whose model
/// (1) stays within the high-order model's 3σ bound, |Ĝn − Ĝl| ≤ Δn, on at least
/// [`AUTO_COVERAGE`] of the grid, (2) simulates the fit data (the validation record when
/// given) within [`AUTO_FIT_POINTS`] of the best candidate's NRMSE fit, and (3) did not stop
/// at the stability margin. When none does, the order of largest coverage (then best fit)
/// is returned with `meets_criteria` false. Cost: `max_order` reductions.
#[allow(clippy::too_many_arguments)]
pub fn select_order(
    arx: &ArxModel,
    u: &[f64],
    max_order: usize,
    omega: &[f64],
    dt: f64,
    g_high: &[Complex<f64>],
    delta_n: &[f64],
    (fu, fy, fit_data): (&[f64], &[f64], &str),
) -> Result<(oe::OeModel, OrderSelection), IdentError> {
    let mut models = Vec::new();
    let mut candidates = Vec::new();
    for order in 1..=max_order.max(1) {
        let low = oe::reduce_min_variance(arx, u, order)?;
        let covered = omega
            .iter()
            .zip(g_high)
            .zip(delta_n)
            .filter(|((w, gh), dn)| {
                let gl = arx::poly_qinv(&low.b, *w * dt) / arx::poly_qinv(&low.f, *w * dt);
                (*gh - gl).norm() <= **dn
            })
            .count();
        let ys = validation::simulate_from_fitted_state(&low.b, &low.f, fu, fy);
        candidates.push(OrderCandidate {
            order,
            fit_percent: validation::simulation_error(fy, &ys).fit_percent,
            bound_coverage: covered as f64 / omega.len().max(1) as f64,
            final_loss: low.report.final_loss,
            at_stability_margin: low.report.at_stability_margin,
        });
        models.push(low);
    }
    let best_fit = candidates.iter().map(|c| c.fit_percent).fold(f64::NEG_INFINITY, f64::max);
    let good = |c: &&OrderCandidate| {
        c.bound_coverage >= AUTO_COVERAGE
            && c.fit_percent >= best_fit - AUTO_FIT_POINTS
            && !c.at_stability_margin
    };
    let (chosen, meets) = match candidates.iter().find(good) {
        Some(c) => (c.order, true),
        None => {
            let closest = |inside_margin: bool| {
                candidates.iter().filter(|c| !(inside_margin && c.at_stability_margin)).max_by(
                    |a, b| {
                        a.bound_coverage
                            .total_cmp(&b.bound_coverage)
                            .then(a.fit_percent.total_cmp(&b.fit_percent))
                            .then(b.order.cmp(&a.order))
                    },
                )
            };
            let c = closest(true).or_else(|| closest(false)).expect("at least one candidate");
            (c.order, false)
        }
    };
    let low = models.swap_remove(chosen - 1);
    Ok((
        low,
        OrderSelection {
            chosen,
            fit_data: fit_data.to_string(),
            meets_criteria: meets,
            candidates,
        },
    ))
}

/// Prediction errors `e` (rows t₀ … of a record) kept at the rows `kept` only, each less the
/// mean of its segment `seg` (the leg's offset), zero at the rows left out.
fn leg_residuals(e: &[f64], t0: usize, kept: &[usize], seg: &[usize]) -> Vec<f64> {
    let nseg = seg.last().map_or(0, |s| s + 1);
    let (mut sum, mut count) = (vec![0.0; nseg], vec![0usize; nseg]);
    for (&t, &s) in kept.iter().zip(seg) {
        if let Some(v) = e.get(t - t0) {
            sum[s] += v;
            count[s] += 1;
        }
    }
    let mut out = vec![0.0; e.len()];
    for (&t, &s) in kept.iter().zip(seg) {
        if t - t0 < e.len() {
            out[t - t0] = e[t - t0] - sum[s] / count[s].max(1) as f64;
        }
    }
    out
}

/// The simulation error, or None when the simulation is not finite (an unstable model's
/// response overflowed and has no RMS to report).
fn finite_error(y: &[f64], ysim: &[f64]) -> Option<SimError> {
    ysim.iter().all(|v| v.is_finite()).then(|| validation::simulation_error(y, ysim))
}

/// Runs the identify stage on `est` (and validates on `val`). See the module documentation.
pub fn identify(
    est: &IoData,
    val: Option<&IoData>,
    opts: &IdentOptions,
) -> Result<Identified, IdentError> {
    let high = fit_high_order(est, val, opts)?;
    let (low, order_selection) = if opts.auto_order {
        let fit_data = match &high.val_prepared {
            Some((q, qy)) => (q.u.as_slice(), qy.as_slice(), "validation"),
            None => (high.p.u.as_slice(), high.y_u.as_slice(), "estimation"),
        };
        let (low, sel) = select_order(
            &high.arx,
            &high.p.u,
            opts.order,
            &high.omega,
            high.dt,
            &high.g_high,
            &high.delta_n,
            fit_data,
        )?;
        (low, Some(sel))
    } else {
        (oe::reduce_min_variance(&high.arx, &high.p.u, opts.order)?, None)
    };
    // A second realisation's high-order model, for the spread (fitted as the estimation's;
    // only its response is used, so it is not validated).
    let spread = match val {
        Some(v) if opts.realisation_spread => Some(fit_high_order(v, None, opts)?.g_high),
        _ => None,
    };
    let mut id = finish(high, low, order_selection, val, opts)?;
    id.freq.realisation_spread =
        spread.map(|gv| id.freq.g_high.iter().zip(&gv).map(|(a, b)| (a - b).norm()).collect());
    Ok(id)
}

/// What the identify stage has of one experiment before the low-order model: the prepared
/// data, the high-order ARX model with its responses and bound, the actuator model, and the
/// warnings so far. Every low-order model of the experiment (a fixed order, the candidates
/// of `--order auto`, one row of a common-pole model of several outputs) is finished from it
/// by [`finish`].
pub(crate) struct HighOrder {
    p: Prepared,
    /// The output less the ARX model's response to the second input.
    pub(crate) y_u: Vec<f64>,
    /// The validation record, prepared, and its output less the second input's response.
    val_prepared: Option<(Prepared, Vec<f64>)>,
    pub(crate) arx: ArxModel,
    /// The ARX model's unstable pole (modulus, frequency), if any.
    arx_pole: Option<(f64, f64)>,
    pub(crate) dt: f64,
    n: usize,
    margin: usize,
    pub(crate) omega: Vec<f64>,
    pub(crate) g_high: Vec<Complex<f64>>,
    pub(crate) delta_n: Vec<f64>,
    saturation: Option<SaturationReport>,
    reversals: Option<ReversalReport>,
    actuator: Option<ArxModel>,
    /// The warnings of the data and the high-order model.
    warnings: Vec<IdentWarning>,
    /// The actuator model's warnings, reported after the low-order model's.
    actuator_warnings: Vec<IdentWarning>,
}

impl HighOrder {
    /// The prepared (detrended, decimated) input.
    pub(crate) fn u(&self) -> &[f64] {
        &self.p.u
    }
}

/// The data checks, the high-order ARX model, its responses and bound, and the actuator
/// model of one experiment (steps 1–4 of the module documentation).
pub(crate) fn fit_high_order(
    est: &IoData,
    val: Option<&IoData>,
    opts: &IdentOptions,
) -> Result<HighOrder, IdentError> {
    check_data(est, opts)?;
    if let Some(v) = val {
        check_data(v, opts)?;
        if (v.dt - est.dt).abs() > 1e-9 * est.dt {
            return Err(IdentError::SampleTime { expected: est.dt, found: v.dt });
        }
    }
    let mut warnings = Vec::new();
    let dt = est.dt * opts.decimate as f64;
    let p = prepare(est, opts);
    let n = p.u.len();
    let edge = decimate::edge_samples(opts.decimate, est.dt);
    check_excitation(&p.u, opts.orders.nb, edge).map_err(|e| e.with_column(&est.input_name))?;
    let mask = est.saturation_force.as_deref().and_then(saturation_mask);
    let margin = saturation_margin(opts.decimate, est.dt);
    let rows = rows_for(mask.as_ref(), opts.orders, opts.decimate, margin, n);
    let rev =
        opts.exclude_reversals.map(|v| reversal::reversal_mask(&est.y, est.dt, v, REVERSAL_WIDEN));
    // The rows the fit uses: free of saturation and of reversals, in segments with an
    // intercept each when reversals are left out.
    let combined: Option<(Vec<bool>, f64)> = match (&mask, &rev) {
        (_, None) => mask.clone(),
        (None, Some(r)) => Some((r.mask.clone(), 0.0)),
        (Some((m, limit)), Some(r)) => {
            Some((m.iter().zip(&r.mask).map(|(a, b)| *a || *b).collect(), *limit))
        }
    };
    let rows_of = |o: ArxOrders| -> (Option<Vec<usize>>, Option<Vec<usize>>) {
        let rows = rows_for(combined.as_ref(), o, opts.decimate, margin, n);
        match (rows, &rev) {
            (Some(r), Some(_)) => {
                let (kept, seg) = reversal::segments(&r);
                (Some(kept), Some(seg))
            }
            (r, _) => (r, None),
        }
    };
    let (fit_rows, fit_segments) = rows_of(opts.orders);
    let reversals = match (&rev, &fit_rows, &fit_segments) {
        (Some(r), Some(kept), Some(seg)) => {
            let total = n - opts.orders.first_row();
            let needed = 4 * (opts.orders.nparams() + seg.last().map_or(0, |s| s + 1));
            if kept.len() < needed {
                return Err(IdentError::TooFewLegRows {
                    reversals: r.reversals,
                    v_min: r.v_min,
                    kept: kept.len(),
                    rows: total,
                    needed,
                });
            }
            let report = ReversalReport {
                v_min: r.v_min,
                reversals: r.reversals,
                samples: r.mask.iter().filter(|s| **s).count(),
                segments: seg.last().map_or(0, |s| s + 1),
                rows_kept: kept.len(),
                rows_total: total,
            };
            Some(report)
        }
        _ => None,
    };
    let saturation = match (&mask, &rows) {
        (Some((m, limit)), Some(rows)) => {
            let total = n - opts.orders.first_row();
            let report = SaturationReport {
                samples: m.iter().filter(|s| **s).count(),
                limit: *limit,
                margin,
                rows_excluded: total - rows.len(),
                rows_kept: rows.len(),
            };
            let needed = 4 * opts.orders.nparams();
            if rows.len() < needed {
                return Err(IdentError::TooFewLinearRows {
                    saturated: report.samples,
                    limit: *limit,
                    kept: rows.len(),
                    rows: total,
                    needed,
                    na: opts.orders.na,
                    nb: opts.orders.nb,
                    margin,
                });
            }
            warnings.push(IdentWarning::Note(format!(
                "the actuator saturated: the applied force sits at its limit ±{limit} in {} of {} samples; the {} of {total} ARX regression rows whose window (widened by {margin} samples on each side for the anti-alias filter) contains a saturated sample are left out of the fit ({} kept, N in the covariance and Δn)",
                report.samples,
                m.len(),
                report.rows_excluded,
                report.rows_kept
            )));
            Some(report)
        }
        _ => None,
    };
    let (arx, rows, saturation) = match fit_arx(
        &p,
        opts.orders,
        fit_rows.as_deref(),
        fit_segments.as_deref(),
        &mut warnings,
    ) {
        // The rows free of saturation do not excite the order (the clips fell where the
        // input was richest): the whole record, saturation and all, with a warning.
        Err(IdentError::NotExciting { cond, .. }) if rows.is_some() && rev.is_none() => {
            warnings.push(IdentWarning::Note(format!(
                "the ARX regression rows free of saturation do not excite the model (regressor condition {cond:.2e} > {:.0e}): all rows are used, the saturation is in the fit and the bound may be optimistic",
                arx::MAX_REGRESSOR_COND
            )));
            let arx = fit_arx(&p, opts.orders, None, None, &mut warnings)
                .map_err(|e| e.with_column(&est.input_name))?;
            let report = saturation.map(|r| SaturationReport {
                rows_excluded: 0,
                rows_kept: arx.n_eff,
                ..r
            });
            (arx, None, report)
        }
        other => (other.map_err(|e| e.with_column(&est.input_name))?, fit_rows, saturation),
    };
    let arx_pole = unstable_arx_pole(&arx, dt)?;
    if let Some((modulus, omega)) = arx_pole {
        warnings.push(IdentWarning::UnstableArx {
            modulus,
            omega,
            above_cutoff: omega > decimate::ANTI_ALIAS_CUTOFF * std::f64::consts::PI / dt
                && opts.decimate > 1,
        });
    }
    let omega = log_grid(opts.omega_min, dt, opts.points_per_decade)?;
    let g_high = arx.freqresp(&omega, dt);
    let delta_n = spectra::covariance_bound(&arx, &omega, dt);
    // Simulations from the initial state that fits each record best (validation module), of
    // the output less the ARX model's response C/A d to the second input, if there is one.
    let less_second = |q: &Prepared| -> Vec<f64> {
        let yd = arx.simulate_second_input(q.x.as_deref(), q.y.len());
        q.y.iter().zip(&yd).map(|(a, b)| a - b).collect()
    };
    let y_u = less_second(&p);
    let val_prepared = val.map(|vd| {
        let q = prepare(vd, opts);
        let qy = less_second(&q);
        (q, qy)
    });
    let mut actuator_warnings = Vec::new();
    let actuator = match &p.f {
        Some(f) => {
            let o = ArxOrders { na: opts.orders.na, nb: opts.orders.nb, nk: opts.actuator_nk };
            // F_pd = PD(u − y) carries the loop's saturation like y: the same rows are kept
            // (none left out when the high-order model had to use them all).
            let (rows, segment) = match rows.as_ref() {
                Some(_) => rows_of(o),
                None => (None, None),
            };
            let fit_once = |rows: Option<&[usize]>| match (rows, segment.as_deref()) {
                (Some(r), Some(s)) => arx::arx_fit_segments(&p.u, None, f, o, r, s),
                _ => arx_fit_rows(&p.u, None, f, o, rows),
            };
            let fit = match fit_once(rows.as_deref()) {
                Err(IdentError::NotExciting { cond, .. }) if rows.is_some() => {
                    actuator_warnings.push(IdentWarning::Note(format!(
                        "the actuator model's regression rows free of saturation do not excite it (regressor condition {cond:.2e}): all rows are used for TF_u"
                    )));
                    arx_fit_rows(&p.u, None, f, o, None)
                }
                other => other,
            };
            Some(fit.map_err(|e| e.with_column(&est.input_name))?)
        }
        None => None,
    };

    Ok(HighOrder {
        p,
        y_u,
        val_prepared,
        arx,
        arx_pole,
        dt,
        n,
        margin,
        omega,
        g_high,
        delta_n,
        saturation,
        reversals,
        actuator,
        warnings,
        actuator_warnings,
    })
}

/// The low-order model's figures of one experiment from its high-order stage: warnings on
/// how the reduction ended, the responses and the bias, the spectra and the validation
/// (steps 5–7 of the module documentation).
pub(crate) fn finish(
    high: HighOrder,
    low: oe::OeModel,
    order_selection: Option<OrderSelection>,
    val: Option<&IoData>,
    opts: &IdentOptions,
) -> Result<Identified, IdentError> {
    let HighOrder {
        p,
        y_u,
        val_prepared,
        arx,
        arx_pole,
        dt,
        n,
        margin,
        omega,
        g_high,
        delta_n,
        saturation,
        reversals,
        actuator,
        mut warnings,
        actuator_warnings,
    } = high;
    if let Some(sel) = &order_selection {
        if !sel.meets_criteria {
            warnings.push(IdentWarning::AutoOrderUnmet {
                max_order: opts.order,
                chosen: sel.chosen,
                coverage: AUTO_COVERAGE,
                fit_points: AUTO_FIT_POINTS,
            });
        }
    }
    let order = low.f.len() - 1;
    if low.report.at_stability_margin {
        warnings.push(IdentWarning::StabilityMargin {
            order,
            reason: low.report.stop_reason.clone(),
            max_pole_modulus: low.report.max_pole_modulus,
        });
    } else if !low.report.converged {
        warnings.push(IdentWarning::Note(format!(
            "the output-error reduction stopped without convergence: {}",
            low.report.stop_reason
        )));
    }
    if low.report.stabilized_initial {
        warnings.push(IdentWarning::Note(
            "the initial low-order estimate was unstable; its poles were reflected into the unit disk"
                .to_string(),
        ));
    }
    let low_sys = crate::lti::tf::observable_canonical_qinv(&low.b, &low.f, dt);
    warnings.extend(actuator_warnings);
    let omega_t: Vec<f64> = omega.iter().map(|w| w * dt).collect();
    let g_low: Vec<Complex<f64>> =
        omega_t.iter().map(|&w| arx::poly_qinv(&low.b, w) / arx::poly_qinv(&low.f, w)).collect();
    let phi_v = spectra::disturbance_spectrum(&arx, &omega, dt);
    let (phi_u, floored) = spectra::floor_spectrum(&spectra::welch(&p.u, &omega_t));
    if floored > 0 {
        warnings.push(IdentWarning::Note(format!(
            "the input spectrum is below ε·max at {floored} grid points: the bound is uninformative there"
        )));
    }
    let n_order = opts.orders.na.max(opts.orders.nb);
    let delta_n_asymptotic = spectra::variance_bound(n_order, arx.n_eff, &phi_v, &phi_u);
    let bias: Vec<f64> = g_high.iter().zip(&g_low).map(|(h, l)| (h - l).norm()).collect();
    let tf_u = actuator.as_ref().map(|m| m.freqresp(&omega, dt));

    // Validation.
    let t0 = opts.orders.first_row();
    let ysim = validation::simulate_from_fitted_state(&low.b, &low.f, &p.u, &y_u);
    let ysim_high = validation::simulate_from_fitted_state(&arx.b, &arx.a, &p.u, &y_u);
    let e_low: Vec<f64> = y_u.iter().zip(&ysim).map(|(a, b)| a - b).collect();
    let mut v = Validation {
        estimation: validation::simulation_error(&y_u, &ysim),
        estimation_high: finite_error(&y_u, &ysim_high),
        validation: None,
        validation_high: None,
        whiteness: validation::whiteness(&arx.residual),
        independence: validation::independence(&p.u[t0..], &arx.residual),
        independence_low: validation::independence(&p.u, &e_low),
        validation_whiteness: None,
        validation_independence: None,
    };
    if v.estimation_high.is_none() && arx_pole.is_none() {
        warnings.push(IdentWarning::Note(
            "the high-order ARX model's simulation overflows: no simulation error is reported for it; the low-order model's figures stand"
                .to_string(),
        ));
    }
    if let Some((q, qy)) = &val_prepared {
        let (q, qy) = (q, qy.as_slice());
        let ys = validation::simulate_from_fitted_state(&low.b, &low.f, &q.u, qy);
        let ys_high = validation::simulate_from_fitted_state(&arx.b, &arx.a, &q.u, qy);
        v.validation = Some(validation::simulation_error(qy, &ys));
        v.validation_high = finite_error(qy, &ys_high);
        let mut e = arx.prediction_errors(&q.u, q.x.as_deref(), &q.y);
        // With the reversals left out, the validation run's prediction errors are taken as
        // the estimation's residuals are: over its legs of one direction only, each less its
        // leg's offset (zero elsewhere, so that the lags keep their meaning).
        if let (Some(vmin), Some(vd)) = (opts.exclude_reversals, val) {
            let rev = reversal::reversal_mask(&vd.y, vd.dt, vmin, REVERSAL_WIDEN);
            let mask = (rev.mask, 0.0);
            if let Some(rows) = rows_for(Some(&mask), opts.orders, opts.decimate, margin, q.y.len())
            {
                let (kept, seg) = reversal::segments(&rows);
                e = leg_residuals(&e, t0, &kept, &seg);
            }
        }
        v.validation_whiteness = Some(validation::whiteness(&e));
        v.validation_independence = Some(validation::independence(&q.u[t0..], &e));
    }
    diagnose(&v, &g_high, &delta_n, order, &mut warnings);
    Ok(Identified {
        order_selection,
        dt,
        n_samples: n,
        arx_max_pole_modulus: oe::max_root_modulus(&arx.a)?,
        saturation,
        reversals,
        arx,
        low,
        low_sys,
        actuator,
        freq: FrequencyData {
            omega_rad_s: omega,
            g_high,
            g_low,
            tf_u,
            phi_v,
            phi_u,
            delta_n,
            delta_n_asymptotic,
            bias,
            realisation_spread: None,
        },
        validation: v,
        warnings,
    })
}
