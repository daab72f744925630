//! The `model` artifact (what `identify` writes, pipeline.md): the high-order ARX model with
//! its covariance, the low-order model as a `statespace`, the frequency grid with responses,
//! spectra and bounds, and the validation figures.
//!
//! ```json
//! {"kind": "model", "schema_version": 1, "axis": "x", "input": "u_x", "output": "x_m",
//!  "dt": 0.02, "arx": {"na": 25, "nb": 25, "nk": 1, "a": [...], "b": [...],
//!  "noise_variance": ..., "covariance": [[...]], ...}, "low_order": {"kind": "statespace", ...},
//!  "grid": {"omega_rad_s": [...], "g_high": {"re": [...], "im": [...]}, ...},
//!  "validation": {...}, "provenance": {...}, "warnings": []}
//! ```

use crate::error::{Error, InputError, Result};
use crate::ident::bound::{BoundChannel, BoundModel, BoundOutputs};
use crate::ident::validation::{CorrelationTest, SimError};
use crate::ident::{arx::ArxModel, IdentOptions, Identified};
use crate::io::artifact::{read_artifact, Provenance};
use crate::io::statespace::{matrix_to_rows, StateSpaceWire, WireMatrix};
use nalgebra::Complex;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema versions of `model` this build reads.
pub const MODEL_VERSIONS: &[u32] = &[1];

/// Largest magnitude `bound` accepts on a model's grid (|Ĝ|, Δn, bias, Φv, |TF_u|).
pub const MAX_MAGNITUDE: f64 = 1e150;

/// How Φu is estimated (recorded in the artifact).
pub const PHI_U_ESTIMATOR: &str = "Welch: Hann window, segments of max(64, N/4) samples, 50 % overlap, DFT at the grid frequencies; floored at ε·max";

/// How Δn is computed (recorded in the artifact).
pub const DELTA_N_METHOD: &str = "3 sqrt(grad^H P grad): the ARX parameter covariance P = lambda (Phi^T Phi)^-1 propagated to Gn = B/A to first order (Ljung 1999, eq. 9.56); delta_n_asymptotic is Zhu's 3 sqrt(n/N Phi_v/Phi_u) (eq. 9.62), for reference";

/// Complex values on a grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComplexWire {
    /// Real parts.
    pub re: Vec<f64>,
    /// Imaginary parts.
    pub im: Vec<f64>,
}

impl ComplexWire {
    /// From complex values.
    pub fn from_values(v: &[Complex<f64>]) -> Self {
        ComplexWire { re: v.iter().map(|c| c.re).collect(), im: v.iter().map(|c| c.im).collect() }
    }
    /// To complex values, checking equal lengths.
    pub fn to_values(&self, field: &str) -> Result<Vec<Complex<f64>>, InputError> {
        if self.re.len() != self.im.len() {
            return Err(InputError::new(format!(
                "{} real parts and {} imaginary parts",
                self.re.len(),
                self.im.len()
            ))
            .field(field.to_string()));
        }
        Ok(self.re.iter().zip(&self.im).map(|(r, i)| Complex::new(*r, *i)).collect())
    }
}

/// An ARX model on the wire (MATLAB's coefficient convention).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArxWire {
    /// A coefficients after the leading 1.
    pub na: usize,
    /// B coefficients.
    pub nb: usize,
    /// Input delay.
    pub nk: usize,
    /// `[1, a₁ … a_na]`.
    pub a: Vec<f64>,
    /// `[0 × nk, b₀ … b_{nb−1}]`.
    pub b: Vec<f64>,
    /// `[0 × nk, c₀ … c_{nb−1}]` of the second input (the model's `second_input`), absent
    /// without one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub c: Vec<f64>,
    /// The intercept of each leg of one direction (`identify --exclude-reversals`), absent
    /// without them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segment_offsets: Vec<f64>,
    /// λ̂ = RSS/(N_eff − d), d the number of parameters.
    pub noise_variance: f64,
    /// Covariance of θ = [a₁ … a_na, b₀ …], rows.
    pub covariance: WireMatrix,
    /// RSS/N_eff.
    pub loss: f64,
    /// Akaike's FPE.
    pub fpe: f64,
    /// AIC = N_eff ln V + 2d.
    pub aic: f64,
    /// Regression rows.
    pub n_eff: usize,
    /// 2-norm condition number of the regressor.
    pub regressor_cond: f64,
    /// The largest |pole| of B/A (≥ 1: unstable; absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pole_modulus: Option<f64>,
}

impl ArxWire {
    /// The wire form of a model.
    pub fn from_model(m: &ArxModel) -> Self {
        ArxWire {
            na: m.orders.na,
            nb: m.orders.nb,
            nk: m.orders.nk,
            a: m.a.clone(),
            b: m.b.clone(),
            c: m.c.clone(),
            segment_offsets: m.offsets.clone(),
            noise_variance: m.noise_variance,
            covariance: matrix_to_rows(&m.covariance),
            loss: m.loss,
            fpe: m.fpe,
            aic: m.aic,
            n_eff: m.n_eff,
            regressor_cond: m.cond,
            max_pole_modulus: crate::ident::oe::max_root_modulus(&m.a).ok(),
        }
    }
}

/// Actuator saturation found in the applied force, and the ARX regression rows left out for
/// it (`ident::linear_rows`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SaturationWire {
    /// The applied-force column tested, e.g. `F_x`.
    pub column: String,
    /// Samples (of the data, before decimation) at the force limit.
    pub samples: usize,
    /// The force at the limit, max |F|.
    pub limit: f64,
    /// Samples of the data each regression window was widened by on each side (the
    /// anti-alias filter's reach).
    pub margin_samples: usize,
    /// Regression rows of the high-order ARX model left out (their window holds a
    /// saturated sample).
    pub rows_excluded: usize,
    /// Regression rows kept (`arx.n_eff`).
    pub rows_kept: usize,
}

/// The velocity reversals left out of the ARX fit (`identify --exclude-reversals`,
/// `ident::reversal`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReversalsWire {
    /// The velocity threshold (output units per second).
    pub velocity_threshold: f64,
    /// Sign changes of the output's estimated velocity.
    pub reversals: usize,
    /// Samples of the data (before decimation) in the widened reversal mask.
    pub samples: usize,
    /// Legs of one direction kept, each with its intercept (`arx.segment_offsets`).
    pub segments: usize,
    /// Regression rows kept (`arx.n_eff`), saturation and reversals left out.
    pub rows_kept: usize,
    /// Regression rows of the record.
    pub rows_total: usize,
}

/// The actuator model TF_u on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorWire {
    /// The force column it was identified from.
    pub output: String,
    /// The ARX model u → F_pd.
    pub arx: ArxWire,
}

/// The low-order model's transfer function, powers of q⁻¹.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TfWire {
    /// `[0 × nk, b₁ … b_n]`.
    pub num: Vec<f64>,
    /// `[1, f₁ … f_n]`.
    pub den: Vec<f64>,
}

/// How the output-error reduction went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OeFitWire {
    /// The method.
    pub method: String,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Loss of the initial estimate.
    pub initial_loss: f64,
    /// Final loss.
    pub final_loss: f64,
    /// Final loss over the mean square of the fitted output.
    pub relative_loss: f64,
    /// Final relative gradient.
    pub relative_gradient: f64,
    /// Whether a stopping test was met.
    pub converged: bool,
    /// Why it stopped.
    pub stop_reason: String,
    /// Whether the initial estimate was stabilised.
    pub stabilized_initial: bool,
    /// The initial estimate the result started from.
    pub start: String,
    /// The fit stopped at the stability margin |z| ≤ 1 − 1/(100 N) with the loss still
    /// decreasing towards the unit circle (absent in files written before it was recorded).
    #[serde(default)]
    pub at_stability_margin: bool,
    /// The low-order model's largest |pole| (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pole_modulus: Option<f64>,
}

/// One candidate of `--order auto`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrderCandidateWire {
    /// The order.
    pub order: usize,
    /// NRMSE fit (%) of its simulation on `fit_data`.
    pub fit_percent: f64,
    /// Fraction of the grid with |Ĝn − Ĝl| ≤ Δn.
    pub bound_coverage: f64,
    /// Its output-error loss.
    pub final_loss: f64,
    /// The reduction stopped at the stability margin.
    pub at_stability_margin: bool,
}

/// How `--order auto` chose the low order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrderSelectionWire {
    /// The rule.
    pub method: String,
    /// The order chosen.
    pub chosen: usize,
    /// `validation` or `estimation`: the data the fits are on.
    pub fit_data: String,
    /// The chosen order meets the rule (else it is the closest candidate, with a warning).
    pub meets_criteria: bool,
    /// Every order tried.
    pub candidates: Vec<OrderCandidateWire>,
}

/// How `--order auto` chooses (recorded in the artifact).
pub const ORDER_SELECTION_METHOD: &str = "the smallest order whose low-order model stays within the ARX model's 3σ bound (|Gn - Gl| <= delta_n) at >= 95 % of the grid, simulates fit_data within 2 points of the best candidate's NRMSE fit, and did not stop at the stability margin";

/// The anti-alias filter used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterWire {
    /// Filter family and mapping.
    pub design: String,
    /// Order.
    pub order: usize,
    /// Cut-off, rad/s.
    pub cutoff_rad_s: f64,
    /// Forward-backward (zero phase) or forward.
    pub zero_phase: bool,
}

/// Responses, spectra and bounds on the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridWire {
    /// Grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// High-order model Ĝn.
    pub g_high: ComplexWire,
    /// Low-order model Ĝl.
    pub g_low: ComplexWire,
    /// Actuator model TF_u, if any.
    pub tf_u: Option<ComplexWire>,
    /// Φv = λ̂/|Ân|² (discrete normalisation: white noise of variance σ² has Φ = σ²).
    pub phi_v: Vec<f64>,
    /// Φu, same normalisation.
    pub phi_u: Vec<f64>,
    /// How Φu was estimated.
    pub phi_u_estimator: String,
    /// The 3σ bound of Ĝn used (see `delta_n_method`).
    pub delta_n: Vec<f64>,
    /// How `delta_n` was computed.
    #[serde(default)]
    pub delta_n_method: String,
    /// Zhu's asymptotic Δn = 3 √(n/N Φv/Φu), for reference (empty in files written before
    /// it was recorded).
    #[serde(default)]
    pub delta_n_asymptotic: Vec<f64>,
    /// |Ĝn − Ĝl|.
    pub bias: Vec<f64>,
    /// `identify --realisation-spread`: |Ĝn − Ĝn,val|, the estimation record's high-order
    /// model against the validation record's; `bound` adds it to the bias.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realisation_spread: Option<Vec<f64>>,
    /// Δl = Δn + bias (eq. 3.27), + the realisation spread where there is one.
    pub delta_low: Vec<f64>,
}

/// A simulation error on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimErrorWire {
    /// RMS error.
    pub rms: f64,
    /// NRMSE fit, %.
    pub fit_percent: f64,
}

impl From<SimError> for SimErrorWire {
    fn from(s: SimError) -> Self {
        SimErrorWire { rms: s.rms, fit_percent: s.fit_percent }
    }
}

/// A correlation test on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrelationWire {
    /// Largest |normalised correlation|.
    pub max_abs: f64,
    /// Its lag.
    pub max_lag: i64,
    /// The 99 % band.
    pub band_99: f64,
    /// Lags outside the band.
    pub lags_outside: usize,
    /// Lags tested.
    pub lags_tested: usize,
    /// No lag outside.
    pub passes: bool,
}

impl From<CorrelationTest> for CorrelationWire {
    fn from(c: CorrelationTest) -> Self {
        CorrelationWire {
            max_abs: c.max_abs,
            max_lag: c.max_lag,
            band_99: c.band_99,
            lags_outside: c.lags_outside,
            lags_tested: c.lags_tested,
            passes: c.passes(),
        }
    }
}

/// Validation figures on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidationWire {
    /// Low-order model on the estimation data.
    pub estimation: SimErrorWire,
    /// High-order model on the estimation data (null when its simulation overflows: an
    /// unstable ARX model).
    #[serde(default)]
    pub estimation_high: Option<SimErrorWire>,
    /// The validation file, if any.
    pub validation_file: Option<String>,
    /// Low-order model on the validation data.
    pub validation: Option<SimErrorWire>,
    /// High-order model on the validation data.
    pub validation_high: Option<SimErrorWire>,
    /// Whiteness of the ARX residuals.
    pub whiteness: CorrelationWire,
    /// Input vs ARX residuals.
    pub independence: CorrelationWire,
    /// Input vs low-order simulation error.
    pub independence_low: CorrelationWire,
    /// Whiteness of the ARX prediction errors on the validation data.
    pub validation_whiteness: Option<CorrelationWire>,
    /// Input vs ARX prediction errors on the validation data.
    pub validation_independence: Option<CorrelationWire>,
}

/// The `model` artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelWire {
    /// Always `"model"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// `"x"`, `"y"`, or null when not known.
    pub axis: Option<String>,
    /// Input column.
    pub input: String,
    /// Output column.
    pub output: String,
    /// Sample time after decimation, s.
    pub dt: f64,
    /// Sample time of the data, s.
    pub dt_data: f64,
    /// Decimation factor.
    pub decimate: usize,
    /// Detrending.
    pub detrend: String,
    /// The anti-alias filter (null without decimation).
    pub anti_alias: Option<FilterWire>,
    /// Samples after decimation.
    pub n_samples: usize,
    /// The ARX model's second, measured input, e.g. `"F_x - F_pd_x"` (the actuator's
    /// excess force); absent for the single-input model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_input: Option<String>,
    /// Actuator saturation and the ARX rows left out for it; absent when no force column
    /// was tested or the force did not saturate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<SaturationWire>,
    /// The velocity reversals left out of the fit; absent when not asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reversals: Option<ReversalsWire>,
    /// High-order ARX model.
    pub arx: ArxWire,
    /// The low-order model (discrete).
    pub low_order: StateSpaceWire,
    /// Its transfer function.
    pub low_order_tf: TfWire,
    /// How it was obtained.
    pub reduction: OeFitWire,
    /// How the low order was chosen (`--order auto`); absent for a fixed order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order_selection: Option<OrderSelectionWire>,
    /// The actuator model TF_u.
    pub actuator: Option<ActuatorWire>,
    /// Responses, spectra and bounds.
    pub grid: GridWire,
    /// Validation figures.
    pub validation: ValidationWire,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// With several outputs identified together (`--output-column x_m,enc_r_x,…`): the
    /// common-pole model of all of them and the models of the further outputs. This
    /// artifact's own fields are the first output's, its low-order model that output's row
    /// of the common-pole model. Absent for a single output.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<OutputsWire>,
}

/// The outputs of a multi-output model beyond the first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputsWire {
    /// Every output column, the first one first.
    pub columns: Vec<String>,
    /// The low-order model of all outputs with common poles: n states, one input, a row per
    /// output in the order of `columns`.
    pub low_order: StateSpaceWire,
    /// Per further output (columns 2 … p), its model as a single-output artifact: its own
    /// high-order ARX model, bound and validation, its row of the common-pole model as its
    /// low-order model (no provenance: this artifact's is theirs).
    pub further: Vec<ModelWire>,
}

/// How the common-pole model of several outputs was fitted.
pub const COMMON_POLE_METHOD: &str = "common poles: output error of every output on its own Ân-filtered input, weighted by the inverse ARX noise variance (minimum variance), Levenberg–Marquardt from each output's own reduction, best kept";

impl ModelWire {
    /// The artifact of a multi-output identify result: the first output's model with the
    /// common-pole model and the further outputs' models. `metas` and `warnings` per output.
    pub fn from_multi(
        r: &crate::ident::multi::MultiIdentified,
        opts: &IdentOptions,
        metas: &[ModelMeta],
        provenance: Option<Provenance>,
        mut warnings: Vec<Vec<String>>,
    ) -> Self {
        let columns: Vec<String> = metas.iter().map(|m| m.output.clone()).collect();
        let mut low_order = StateSpaceWire::from_statespace(&r.common_sys, None, vec![]);
        low_order.inputs = Some(vec![metas[0].input.clone()]);
        low_order.outputs = Some(columns.clone());
        let mut wires: Vec<ModelWire> = r
            .outputs
            .iter()
            .zip(metas)
            .zip(warnings.drain(..))
            .enumerate()
            .map(|(k, ((o, meta), w))| {
                let prov = if k == 0 { provenance.clone() } else { None };
                let mut wire = ModelWire::from_identified(o, opts, meta, prov, w);
                wire.reduction.method = COMMON_POLE_METHOD.into();
                wire
            })
            .collect();
        let further = wires.split_off(1);
        let mut first = wires.pop().expect("at least one output");
        first.outputs = Some(OutputsWire { columns, low_order, further });
        first
    }
}

/// What the command line knows about an identify run besides the result.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelMeta {
    /// Axis, if known.
    pub axis: Option<String>,
    /// Input column.
    pub input: String,
    /// Output column.
    pub output: String,
    /// Actuator force column, if used.
    pub actuator_output: Option<String>,
    /// Sample time of the data.
    pub dt_data: f64,
    /// Validation file, if any.
    pub validation_file: Option<String>,
    /// The second ARX input, e.g. `"F_x - F_pd_x"`, if used.
    pub second_input: Option<String>,
    /// The applied-force column tested for saturation, e.g. `F_x`, if any.
    pub saturation_column: Option<String>,
}

impl ModelWire {
    /// The artifact for an identify result.
    pub fn from_identified(
        r: &Identified,
        opts: &IdentOptions,
        meta: &ModelMeta,
        provenance: Option<Provenance>,
        warnings: Vec<String>,
    ) -> Self {
        let f = &r.freq;
        let mut low_order = StateSpaceWire::from_statespace(&r.low_sys, None, vec![]);
        low_order.inputs = Some(vec![meta.input.clone()]);
        low_order.outputs = Some(vec![meta.output.clone()]);
        let anti_alias = (opts.decimate > 1).then(|| FilterWire {
            design: "Butterworth in s, prewarped Tustin, second-order sections".into(),
            order: crate::ident::decimate::ANTI_ALIAS_ORDER,
            cutoff_rad_s: crate::ident::decimate::ANTI_ALIAS_CUTOFF * std::f64::consts::PI
                / (opts.decimate as f64 * meta.dt_data),
            zero_phase: true,
        });
        let rep = &r.low.report;
        let v = &r.validation;
        ModelWire {
            kind: "model".into(),
            schema_version: 1,
            axis: meta.axis.clone(),
            input: meta.input.clone(),
            output: meta.output.clone(),
            dt: r.dt,
            dt_data: meta.dt_data,
            decimate: opts.decimate,
            detrend: opts.detrend.name().into(),
            anti_alias,
            n_samples: r.n_samples,
            second_input: meta.second_input.clone(),
            saturation: r.saturation.as_ref().map(|s| SaturationWire {
                column: meta.saturation_column.clone().unwrap_or_default(),
                samples: s.samples,
                limit: s.limit,
                margin_samples: s.margin,
                rows_excluded: s.rows_excluded,
                rows_kept: s.rows_kept,
            }),
            reversals: r.reversals.as_ref().map(|s| ReversalsWire {
                velocity_threshold: s.v_min,
                reversals: s.reversals,
                samples: s.samples,
                segments: s.segments,
                rows_kept: s.rows_kept,
                rows_total: s.rows_total,
            }),
            arx: ArxWire::from_model(&r.arx),
            low_order,
            low_order_tf: TfWire { num: r.low.b.clone(), den: r.low.f.clone() },
            reduction: OeFitWire {
                method: "output error on the Ân-filtered input (minimum variance), Levenberg–Marquardt from Steiglitz–McBride and balanced truncation, best kept".into(),
                iterations: rep.iterations,
                initial_loss: rep.initial_loss,
                final_loss: rep.final_loss,
                relative_loss: rep.relative_loss,
                relative_gradient: rep.relative_gradient,
                converged: rep.converged,
                stop_reason: rep.stop_reason.clone(),
                stabilized_initial: rep.stabilized_initial,
                start: rep.start.clone(),
                at_stability_margin: rep.at_stability_margin,
                max_pole_modulus: Some(rep.max_pole_modulus),
            },
            order_selection: r.order_selection.as_ref().map(|o| OrderSelectionWire {
                method: ORDER_SELECTION_METHOD.into(),
                chosen: o.chosen,
                fit_data: o.fit_data.clone(),
                meets_criteria: o.meets_criteria,
                candidates: o
                    .candidates
                    .iter()
                    .map(|c| OrderCandidateWire {
                        order: c.order,
                        fit_percent: c.fit_percent,
                        bound_coverage: c.bound_coverage,
                        final_loss: c.final_loss,
                        at_stability_margin: c.at_stability_margin,
                    })
                    .collect(),
            }),
            actuator: match (&r.actuator, &meta.actuator_output) {
                (Some(m), Some(name)) => {
                    Some(ActuatorWire { output: name.clone(), arx: ArxWire::from_model(m) })
                }
                _ => None,
            },
            grid: GridWire {
                omega_rad_s: f.omega_rad_s.clone(),
                g_high: ComplexWire::from_values(&f.g_high),
                g_low: ComplexWire::from_values(&f.g_low),
                tf_u: f.tf_u.as_deref().map(ComplexWire::from_values),
                phi_v: f.phi_v.clone(),
                phi_u: f.phi_u.clone(),
                phi_u_estimator: PHI_U_ESTIMATOR.into(),
                delta_n: f.delta_n.clone(),
                delta_n_method: DELTA_N_METHOD.into(),
                delta_n_asymptotic: f.delta_n_asymptotic.clone(),
                bias: f.bias.clone(),
                realisation_spread: f.realisation_spread.clone(),
                delta_low: (0..f.delta_n.len())
                    .map(|k| {
                        f.delta_n[k]
                            + f.bias[k]
                            + f.realisation_spread.as_ref().map_or(0.0, |s| s[k])
                    })
                    .collect(),
            },
            validation: ValidationWire {
                estimation: v.estimation.into(),
                estimation_high: v.estimation_high.map(Into::into),
                validation_file: meta.validation_file.clone(),
                validation: v.validation.map(Into::into),
                validation_high: v.validation_high.map(Into::into),
                whiteness: v.whiteness.into(),
                independence: v.independence.into(),
                independence_low: v.independence_low.into(),
                validation_whiteness: v.validation_whiteness.map(Into::into),
                validation_independence: v.validation_independence.map(Into::into),
            },
            provenance,
            warnings,
            outputs: None,
        }
    }

    /// What `bound` needs from this model, checked (grid lengths, finite values, the
    /// low-order model discrete at `dt`). `name` is the file as given.
    pub fn to_bound_model(&self, name: &str) -> Result<BoundModel, InputError> {
        let g = &self.grid;
        let npts = g.omega_rad_s.len();
        if npts == 0 {
            return Err(InputError::new("empty frequency grid").field(".grid.omega_rad_s"));
        }
        // A grid is positive and strictly increasing: a bound on a descending or repeated
        // grid would be written, and refused only by the next stage.
        for (i, &w) in g.omega_rad_s.iter().enumerate() {
            let field = || format!(".grid.omega_rad_s[{i}]");
            if !(w.is_finite() && w > 0.0) {
                return Err(InputError::new(format!(
                    "expected a positive frequency in rad/s, found {w}"
                ))
                .field(field()));
            }
            if i > 0 && w <= g.omega_rad_s[i - 1] {
                return Err(InputError::new(format!(
                    "{w} rad/s after {} rad/s: the grid must increase strictly",
                    g.omega_rad_s[i - 1]
                ))
                .field(field()));
            }
        }
        let check = |field: &str, len: usize| {
            if len != npts {
                Err(InputError::new(format!("{len} values for {npts} grid frequencies"))
                    .field(format!(".grid.{field}")))
            } else {
                Ok(())
            }
        };
        let gl = g.g_low.to_values(".grid.g_low")?;
        check("g_low", gl.len())?;
        check("delta_n", g.delta_n.len())?;
        check("bias", g.bias.len())?;
        if let Some(s) = &g.realisation_spread {
            check("realisation_spread", s.len())?;
        }
        check("phi_v", g.phi_v.len())?;
        // Bounds, spectra and gains are magnitudes: non-negative, and below 1e150 so that
        // the cover's sums and the weight fits (squares, products) stay finite.
        let magnitudes = |field: &str, v: &mut dyn Iterator<Item = f64>| {
            for (i, x) in v.enumerate() {
                if !(0.0..=MAX_MAGNITUDE).contains(&x) {
                    return Err(InputError::new(format!(
                        "expected a magnitude in [0, {MAX_MAGNITUDE:e}], found {x:e}"
                    ))
                    .field(format!(".grid.{field}[{i}]")));
                }
            }
            Ok(())
        };
        magnitudes("g_low", &mut gl.iter().map(|c| c.norm()))?;
        magnitudes("delta_n", &mut g.delta_n.iter().copied())?;
        magnitudes("bias", &mut g.bias.iter().copied())?;
        if let Some(s) = &g.realisation_spread {
            magnitudes("realisation_spread", &mut s.iter().copied())?;
        }
        magnitudes("phi_v", &mut g.phi_v.iter().copied())?;
        let actuator_gain: Option<Vec<f64>> = match &g.tf_u {
            Some(t) => {
                let v = t.to_values(".grid.tf_u")?;
                check("tf_u", v.len())?;
                magnitudes("tf_u", &mut v.iter().map(|c| c.norm()))?;
                Some(v.iter().map(|c| c.norm()).collect())
            }
            None => None,
        };
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(InputError::new(format!(
                "expected a positive sample time, found {}",
                self.dt
            ))
            .field(".dt"));
        }
        let sys = self.low_order.to_statespace().map_err(|mut e| {
            e.field = Some(format!(".low_order{}", e.field.unwrap_or_default()));
            e
        })?;
        match sys.time.dt() {
            Some(d) if (d - self.dt).abs() <= 1e-9 * self.dt => {}
            other => {
                return Err(InputError::new(format!(
                    "the low-order model's sample time {other:?} differs from .dt = {}",
                    self.dt
                ))
                .field(".low_order.dt"))
            }
        }
        Ok(BoundModel {
            name: name.to_string(),
            axis: self.axis.clone(),
            dt: self.dt,
            omega_rad_s: g.omega_rad_s.clone(),
            g: gl,
            delta_n: g.delta_n.clone(),
            // The bias parts: |Ĝn − Ĝl| and the realisation spread where there is one.
            bias: match &g.realisation_spread {
                Some(s) => g.bias.iter().zip(s).map(|(b, s)| b + s).collect(),
                None => g.bias.clone(),
            },
            phi_v: g.phi_v.clone(),
            actuator_gain,
            low_order: sys,
            output: self.output.clone(),
            outputs: self.to_bound_outputs(name)?,
        })
    }

    /// The further outputs as `bound` needs them, checked: the columns name this model's
    /// output and then each further model's, in order; each further model is a valid
    /// single-output model on this grid at this sample time; the common-pole model is
    /// discrete at `dt`, one input, a row per column. `None` for a single output.
    fn to_bound_outputs(&self, name: &str) -> Result<Option<BoundOutputs>, InputError> {
        let Some(o) = &self.outputs else { return Ok(None) };
        let under = |prefix: String| {
            move |mut e: InputError| {
                e.field = Some(format!("{prefix}{}", e.field.unwrap_or_default()));
                e
            }
        };
        if o.columns.len() != o.further.len() + 1 {
            return Err(InputError::new(format!(
                "{} columns for {} further output models (expected one per column after the first)",
                o.columns.len(),
                o.further.len()
            ))
            .field(".outputs.further"));
        }
        if o.columns[0] != self.output {
            return Err(InputError::new(format!(
                "the first column {:?} is not the model's output {:?}",
                o.columns[0], self.output
            ))
            .field(".outputs.columns[0]"));
        }
        let mut further = Vec::with_capacity(o.further.len());
        for (k, (f, column)) in o.further.iter().zip(&o.columns[1..]).enumerate() {
            let at = format!(".outputs.further[{k}]");
            if &f.output != column {
                return Err(InputError::new(format!(
                    "output {:?} differs from column {:?} of .outputs.columns[{}]",
                    f.output,
                    column,
                    k + 1
                ))
                .field(format!("{at}.output")));
            }
            if f.outputs.is_some() {
                return Err(InputError::new("a further output model has outputs of its own")
                    .field(format!("{at}.outputs")));
            }
            if (f.dt - self.dt).abs() > 1e-9 * self.dt {
                return Err(InputError::new(format!(
                    "sample time {} s differs from .dt = {} s",
                    f.dt, self.dt
                ))
                .field(format!("{at}.dt")));
            }
            let b = f.to_bound_model(name).map_err(under(at.clone()))?;
            let own = &self.grid.omega_rad_s;
            if b.omega_rad_s.len() != own.len()
                || b.omega_rad_s.iter().zip(own).any(|(a, w)| (a - w).abs() > 1e-9 * w)
            {
                return Err(InputError::new(
                    "the further output's frequency grid differs from .grid.omega_rad_s",
                )
                .field(format!("{at}.grid.omega_rad_s")));
            }
            further.push(BoundChannel { g: b.g, delta_n: b.delta_n, bias: b.bias });
        }
        let low_order = o.low_order.to_statespace().map_err(under(".outputs.low_order".into()))?;
        let fits_dt =
            matches!(low_order.time.dt(), Some(d) if (d - self.dt).abs() <= 1e-9 * self.dt);
        if !fits_dt || low_order.ninputs() != 1 || low_order.noutputs() != o.columns.len() {
            return Err(InputError::new(format!(
                "expected a discrete model at dt = {} s with 1 input and {} outputs (one per column), found dt {:?}, {} inputs, {} outputs",
                self.dt,
                o.columns.len(),
                low_order.time.dt(),
                low_order.ninputs(),
                low_order.noutputs()
            ))
            .field(".outputs.low_order"));
        }
        Ok(Some(BoundOutputs {
            columns: o.columns.clone(),
            input: self.input.clone(),
            low_order,
            further,
        }))
    }
}

/// Reads a `model` artifact; returns the wire value and the file's bytes.
pub fn read_model(path: &Path) -> Result<(ModelWire, Vec<u8>)> {
    let (wire, bytes): (ModelWire, _) = read_artifact(path, "model", MODEL_VERSIONS)?;
    Ok((wire, bytes))
}

/// Reads a `model` artifact of the first loop (input `u_x` / `u_y`, as identified in
/// iteration 1) for a check that closes a delivered controller `[Cpf, −Cfb]` around it:
/// the wire value, its low-order model and the file's bytes. A model of the two-loop system
/// (input `r_…`, iterations ≥ 2) already contains the previous controller, which the
/// delivered one includes again, so it is refused; `what` names the check in the message.
pub fn read_first_loop_model(
    path: &Path,
    what: &str,
) -> Result<(ModelWire, crate::lti::StateSpace, Vec<u8>)> {
    let (wire, bytes) = read_model(path)?;
    if wire.input.starts_with("r_") {
        return Err(InputError::new(format!(
            "input {:?}: a model of the two-loop system; {what} closes the controller with \
             models of the first loop (input u_x or u_y, as identified in iteration 1)",
            wire.input
        ))
        .field(".input")
        .in_file(path)
        .into());
    }
    let sys = wire
        .low_order
        .to_statespace()
        .map_err(|e| Error::from(e.in_file(path).field(".low_order")))?;
    Ok((wire, sys, bytes))
}

/// Reads a `model` artifact as `bound` needs it.
pub fn read_bound_model(path: &Path) -> Result<(BoundModel, Vec<u8>)> {
    let (wire, bytes) = read_model(path)?;
    let name = path.display().to_string();
    let m = wire.to_bound_model(&name).map_err(|e| Error::from(e.in_file(path)))?;
    Ok((m, bytes))
}
