//! Wire types of the `weights_spec` (input of `xytable weights`) and `weights` (its output,
//! input of `xytable synthesize`) kinds, and the part of `bound.json` the weights stage reads.
//!
//! `weights_spec` (one axis):
//! ```json
//! {"kind": "weights_spec", "schema_version": 1, "axis": "x",
//!  "Vr": "2.1/(s+4.6)^2", "Vn": "5e-5", "We": "(s+20)/(s+1)", "We_scale": 29.5,
//!  "Vd": {"fit": {"max_order": 4, "tolerance_db": 3, "margin": 1.01}},
//!  "Wu": {"fit": {"max_order": 2, "f_rms_n": 100, "floor_below_rad_s": 2.5, "floor_gain": 5}},
//!  "reference_noise": 1e-4}
//! ```
//! `Vd` and `Wu` are each either a transfer function in `s` as text or `{"fit": {...}}`.
//! `f_rms_n` (top level, default 100 N) is the actuator RMS force used for the `Wu` bound
//! when `Wu` is given as text; `reference_noise` defaults to 1e-4.
//!
//! `weights`: every weight as `{"text", "num", "den", "source", ...}` (coefficients in
//! descending powers of s, denominator monic), `We_scale`, the margins (minimum ratio of
//! weight to bound on the 4× denser grid and where it occurs) and the violated bounds.

use crate::error::{Error, InputError, Result};
use crate::io::artifact::{from_value_with_path, read_artifact, Provenance};
use crate::lti::StateSpace;
use crate::synth::channels::ChannelWeights;
use crate::synth::weights::{
    AxisWeights, BoundData, FitDirective, FitInfo, Margin, Weight, WeightName, WeightSource,
    WeightsDesign, WeightsSpec,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema versions of `weights_spec` and `weights` this build reads.
pub const WEIGHTS_VERSIONS: &[u32] = &[1];

/// The `weights_spec` artifact as it is in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsSpecWire {
    /// Always `"weights_spec"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// `"x"` or `"y"` (checked against the bound's axis when both are given).
    #[serde(default)]
    pub axis: Option<String>,
    /// Reference weight (text).
    #[serde(rename = "Vr")]
    pub vr: String,
    /// Noise weight (text).
    #[serde(rename = "Vn")]
    pub vn: String,
    /// Shape of the tracking-error weight (text).
    #[serde(rename = "We")]
    pub we: String,
    /// Scale c of `We` (default 1; `--tune-we` tunes it).
    #[serde(rename = "We_scale", default = "one")]
    pub we_scale: f64,
    /// `Vd`: text or `{"fit": {...}}`.
    #[serde(rename = "Vd")]
    pub vd: serde_json::Value,
    /// `Wu`: text or `{"fit": {...}}`.
    #[serde(rename = "Wu")]
    pub wu: serde_json::Value,
    /// Actuator RMS force in N for the `Wu` bound (default 100 N, thesis 5.1.2).
    #[serde(default = "hundred")]
    pub f_rms_n: f64,
    /// Weight of the fictitious reference-measurement noise (default 1e-4).
    #[serde(default = "reference_noise_default")]
    pub reference_noise: f64,
    /// The robust-stability margin m: `Vd` is fitted so that `|Wu·Vd| ≥ m·ΔG,max`
    /// (default 1, the thesis' bound).
    #[serde(default = "one")]
    pub robust_margin: f64,
    /// The cap R of the margin's growth with the relative cover,
    /// `m·min(R, max(1, ΔG,max/|Ĝ_nom|))` (default 1: no growth).
    #[serde(default = "one")]
    pub robust_margin_relative: f64,
    /// The measurement's latency in model samples: the tracking error is `z^{−L} r − y`
    /// (default 0; `weights --reference-delay` overrides it).
    #[serde(default)]
    pub reference_delay_samples: usize,
    /// The measurement delay the design must tolerate beyond the models' (samples; default
    /// 0): the cover |Wu·Vd| also bounds `|Ĝ_nom|·2 sin(min(ωDT, π)/2)`.
    #[serde(default)]
    pub delay_uncertainty_samples: f64,
    /// The camera latency the design must tolerate beyond the models', inside the first
    /// loop too (samples; default 0): the cover |Wu·Vd| also bounds the change of the
    /// nominal first loop `sup_τ |G_τ − Ĝ_nom|`.
    #[serde(default)]
    pub latency_uncertainty_samples: f64,
    /// The search of `robust_margin_relative` that keeps the resonances' damping, run when
    /// `weights --damping-model` gives the identified models (absent: the spec's value).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_search: Option<DampingSearchWire>,
    /// With a bound of several measurement channels (issue 18): per further channel's column
    /// (`enc_r_x`, …) its noise weight; the camera's is `Vn`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<std::collections::BTreeMap<String, ChannelSpecWire>>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// The `damping_search` object of a weights spec (`synth::damping::DampingSearch`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingSearchWire {
    /// The candidate caps R, tried in this order (the first that keeps the damping is used).
    pub robust_margin_relative: Vec<f64>,
    /// ζ_req: the damping every resonance must keep, or its own if less (default 0.02, the
    /// certificate's).
    #[serde(default = "required_damping_default")]
    pub required_damping: f64,
    /// The factor by which the predicted damping must exceed the requirement (default 1.1).
    #[serde(default = "search_margin_default")]
    pub margin: f64,
    /// φ in [0, 1): the share of an identified resonance's damping the machine may not have
    /// (default 0: the models' damping is the machine's).
    #[serde(default)]
    pub model_damping_excess: f64,
    /// Which passing candidate is kept: `"tracking"` (the default: the one predicted to
    /// track best on the nominal model) or `"least_growth"` (the first in the list, the
    /// smallest R: `synth::damping::Preference`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prefer: Option<String>,
}

fn required_damping_default() -> f64 {
    0.02
}
fn search_margin_default() -> f64 {
    1.1
}

impl DampingSearchWire {
    /// The domain form, checked: candidates positive and finite, at least one; ζ_req in
    /// (0, 1); margin ≥ 1.
    pub fn to_search(&self) -> Result<crate::synth::damping::DampingSearch, InputError> {
        if self.robust_margin_relative.is_empty() {
            return Err(InputError::new("expected at least one candidate, found none")
                .field(".damping_search.robust_margin_relative"));
        }
        for (i, &r) in self.robust_margin_relative.iter().enumerate() {
            if !(r.is_finite() && r >= 1.0) {
                return Err(InputError::new(format!(
                    "expected a finite cap ≥ 1 (1: no growth of the margin), found {r}"
                ))
                .field(format!(".damping_search.robust_margin_relative[{i}]")));
            }
        }
        let z = self.required_damping;
        if !(z > 0.0 && z < 1.0) {
            return Err(InputError::new(format!("expected 0 < ζ < 1, found {z}"))
                .field(".damping_search.required_damping"));
        }
        if !(self.margin.is_finite() && self.margin >= 1.0) {
            return Err(InputError::new(format!(
                "expected a finite factor ≥ 1, found {}",
                self.margin
            ))
            .field(".damping_search.margin"));
        }
        let phi = self.model_damping_excess;
        if !(0.0..1.0).contains(&phi) {
            return Err(InputError::new(format!("expected a share 0 ≤ φ < 1, found {phi}"))
                .field(".damping_search.model_damping_excess"));
        }
        let prefer = match self.prefer.as_deref() {
            None | Some("tracking") => crate::synth::damping::Preference::Tracking,
            Some("least_growth") => crate::synth::damping::Preference::LeastGrowth,
            Some(other) => {
                return Err(InputError::new(format!(
                    "expected \"tracking\" or \"least_growth\", found {other:?}"
                ))
                .field(".damping_search.prefer"))
            }
        };
        Ok(crate::synth::damping::DampingSearch {
            robust_margin_relative: self.robust_margin_relative.clone(),
            required_damping: z,
            margin: self.margin,
            model_damping_excess: phi,
            prefer,
        })
    }
}

fn one() -> f64 {
    1.0
}
fn hundred() -> f64 {
    100.0
}
fn reference_noise_default() -> f64 {
    1e-4
}
fn tolerance_default() -> f64 {
    3.0
}
fn margin_default() -> f64 {
    1.01
}

/// A fit directive as it is in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitDirectiveWire {
    /// Highest order tried.
    pub max_order: usize,
    /// Tightness tolerance in dB (default 3).
    #[serde(default = "tolerance_default")]
    pub tolerance_db: f64,
    /// Minimum weight/bound ratio on the dense grid (default 1.01).
    #[serde(default = "margin_default")]
    pub margin: f64,
    /// Actuator RMS force (N), `Wu` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_rms_n: Option<f64>,
    /// Hold the `Wu` bound constant below this frequency (rad/s), `Wu` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor_below_rad_s: Option<f64>,
    /// The least `Wu` bound below `floor_below_rad_s`, `Wu` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor_gain: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FitObject {
    fit: FitDirectiveWire,
}

fn source_from_value(name: WeightName, v: &serde_json::Value) -> Result<WeightSource, InputError> {
    match v {
        serde_json::Value::String(s) => Ok(WeightSource::Given(s.clone())),
        serde_json::Value::Object(_) => {
            let f: FitObject = from_value_with_path(v.clone()).map_err(|mut e| {
                let inner = e.field.take().unwrap_or_default();
                let inner = if inner == "." { String::new() } else { inner };
                e.field = Some(format!(".{name}{inner}"));
                e
            })?;
            if name == WeightName::Vd
                && (f.fit.f_rms_n.is_some()
                    || f.fit.floor_below_rad_s.is_some()
                    || f.fit.floor_gain.is_some())
            {
                return Err(InputError::new(
                    "f_rms_n, floor_below_rad_s and floor_gain belong to the Wu fit, not to Vd",
                )
                .field(format!(".{name}.fit")));
            }
            Ok(WeightSource::Fit(FitDirective {
                max_order: f.fit.max_order,
                tolerance_db: f.fit.tolerance_db,
                margin: f.fit.margin,
                f_rms_n: f.fit.f_rms_n,
                floor_below_rad_s: f.fit.floor_below_rad_s,
                floor_gain: f.fit.floor_gain,
            }))
        }
        other => Err(InputError::new(format!(
            "expected a transfer function in s as text or {{\"fit\": {{...}}}}, found {other}"
        ))
        .field(format!(".{name}"))),
    }
}

impl WeightsSpecWire {
    /// The domain spec.
    pub fn to_spec(&self) -> Result<WeightsSpec, InputError> {
        if let Some(a) = &self.axis {
            check_axis(a)?;
        }
        Ok(WeightsSpec {
            vr: self.vr.clone(),
            vn: self.vn.clone(),
            we: self.we.clone(),
            we_scale: self.we_scale,
            vd: source_from_value(WeightName::Vd, &self.vd)?,
            wu: source_from_value(WeightName::Wu, &self.wu)?,
            f_rms_n: self.f_rms_n,
            reference_noise: self.reference_noise,
            robust_margin: self.robust_margin,
            robust_margin_relative: self.robust_margin_relative,
            reference_delay_samples: self.reference_delay_samples,
            delay_uncertainty_samples: self.delay_uncertainty_samples,
            latency_uncertainty_samples: self.latency_uncertainty_samples,
        })
    }
}

fn check_axis(a: &str) -> Result<(), InputError> {
    if a == "x" || a == "y" {
        Ok(())
    } else {
        Err(InputError::new(format!("expected \"x\" or \"y\", found {a:?}")).field(".axis"))
    }
}

/// Reads a `weights_spec` file.
pub fn read_weights_spec(path: &Path) -> Result<(WeightsSpec, WeightsSpecWire, Vec<u8>)> {
    let (wire, bytes): (WeightsSpecWire, _) =
        read_artifact(path, "weights_spec", WEIGHTS_VERSIONS)?;
    let spec = wire.to_spec().map_err(|e| Error::from(e.in_file(path)))?;
    Ok((spec, wire, bytes))
}

/// A `bound.json`'s data for the weights stage, its nominal model and its axis.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundInput {
    /// Grid and bounds.
    pub data: BoundData,
    /// The nominal model, discrete with sample time `dt`.
    pub nominal: StateSpace,
    /// The axis, when given.
    pub axis: Option<String>,
    /// The covers per measurement channel, for a bound of multi-output models.
    pub channels: Option<crate::ident::bound::ChannelBound>,
}

/// Reads a `bound` artifact (strictly, by the bound stage's reader) and keeps what the
/// weights/synthesize stages need, checking
/// that the nominal model is a discrete SISO system whose sample time equals `dt`.
pub fn read_bound_view(path: &Path) -> Result<(BoundInput, Vec<u8>)> {
    let (v, nominal, bytes) = crate::io::bound::read_bound(path)?;
    let fail = |field: &str, msg: String| -> Error {
        InputError::new(msg).field(field.to_string()).in_file(path).into()
    };
    if let Some(a) = &v.axis {
        check_axis(a).map_err(|e| Error::from(e.in_file(path)))?;
    }
    if !(v.dt.is_finite() && v.dt > 0.0) {
        return Err(fail(".dt", format!("expected a positive sample time in s, found {}", v.dt)));
    }
    match nominal.time.dt() {
        Some(t) if (t - v.dt).abs() <= 1e-9 * v.dt => {}
        other => {
            return Err(fail(
                ".nominal.dt",
                format!(
                    "the nominal model's sample time {} differs from the bound's dt = {} s",
                    other.map_or("null (continuous)".to_string(), |t| format!("{t} s")),
                    v.dt
                ),
            ))
        }
    }
    if nominal.ninputs() != 1 || nominal.noutputs() != 1 {
        return Err(fail(
            ".nominal",
            format!(
                "expected a SISO model (1 input, 1 output), found {} inputs and {} outputs",
                nominal.ninputs(),
                nominal.noutputs()
            ),
        ));
    }
    let n = v.omega_rad_s.len();
    let channels = v.channel_bound().map_err(|e| Error::from(e.in_file(path)))?;
    let nominal_response = v
        .nominal_response
        .to_values(".nominal_response")
        .map_err(|e| Error::from(e.in_file(path)))?;
    // bound.json holds Φv in the discrete normalisation of the models' sample time; the
    // stage keeps it in the weights' continuous one (`BoundData::from_discrete_spectrum`).
    let data = BoundData::from_discrete_spectrum(
        v.omega_rad_s,
        v.cover,
        &v.disturbance_spectrum_max,
        // An empty list: no model had an actuator model (then Wu must be given as text).
        if v.actuator_gain_max.is_empty() { vec![0.0; n] } else { v.actuator_gain_max },
        v.dt,
        nominal_response,
    );
    Ok((BoundInput { data, nominal, axis: v.axis.clone(), channels }, bytes))
}

/// One weight on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightWire {
    /// The transfer function as text.
    pub text: String,
    /// Numerator coefficients, descending powers of s.
    pub num: Vec<f64>,
    /// Denominator coefficients, descending powers of s (monic).
    pub den: Vec<f64>,
    /// `"given"` or `"fit"`.
    pub source: String,
    /// Order of the filter.
    pub order: usize,
    /// For fitted weights: mean overbound (dB) at each order tried.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tried: Vec<TriedWire>,
    /// For fitted weights: whether the chosen order met the tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance_met: Option<bool>,
}

/// One order tried by a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriedWire {
    /// The order.
    pub order: usize,
    /// Mean overbound in dB.
    pub mean_overbound_db: f64,
}

/// A margin on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarginWire {
    /// Minimum ratio weight / bound on the dense grid; `null` in the file when there is no
    /// bound to check (e.g. no actuator model, so |TF_u| is empty): read back as +∞.
    #[serde(deserialize_with = "null_as_infinity")]
    pub min_ratio: f64,
    /// Where it occurs (rad/s).
    pub at_rad_s: f64,
}

/// serde writes a non-finite f64 as `null`; a margin over an empty bound is +∞.
fn null_as_infinity<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// The three margins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarginsWire {
    /// |Vd| / sqrt(Φd).
    pub vd_over_sqrt_disturbance: MarginWire,
    /// |Wu| / (|TF_u| / F_rms).
    pub wu_over_actuator: MarginWire,
    /// |Wu Vd| / ΔG,max.
    pub wu_vd_over_cover: MarginWire,
    /// |Wu Vd| / (m(ω)·ΔG,max + the delay's error): at least 1 when the fit holds (absent
    /// in files written before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wu_vd_over_target: Option<MarginWire>,
    /// Points of the dense grid the margins were checked on.
    pub dense_points: usize,
}

/// The `weights` artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsWire {
    /// Always `"weights"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// `"x"` or `"y"`, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<String>,
    /// Reference weight.
    #[serde(rename = "Vr")]
    pub vr: WeightWire,
    /// Disturbance / model-error weight.
    #[serde(rename = "Vd")]
    pub vd: WeightWire,
    /// Noise weight.
    #[serde(rename = "Vn")]
    pub vn: WeightWire,
    /// Shape of the tracking-error weight (`We = We_scale · shape`).
    #[serde(rename = "We")]
    pub we: WeightWire,
    /// Scale c of `We`.
    #[serde(rename = "We_scale")]
    pub we_scale: f64,
    /// Control weight.
    #[serde(rename = "Wu")]
    pub wu: WeightWire,
    /// Actuator RMS force used for the `Wu` bound (N).
    pub f_rms_n: f64,
    /// Weight of the fictitious reference-measurement noise (the D21 regularisation).
    pub reference_noise: f64,
    /// The robust-stability margin m the fit used (`|Wu·Vd| ≥ m·ΔG,max`).
    #[serde(default = "one")]
    pub robust_margin: f64,
    /// The cap R of the margin's growth with the relative cover (1: none).
    #[serde(default = "one")]
    pub robust_margin_relative: f64,
    /// The reference delay of the tracking error (model samples; 0: none).
    #[serde(default)]
    pub reference_delay_samples: usize,
    /// Its sample time (s).
    #[serde(default = "one")]
    pub reference_delay_dt_s: f64,
    /// The measurement delay the cover tolerates beyond the models' (samples; 0: none).
    #[serde(default)]
    pub delay_uncertainty_samples: f64,
    /// The camera latency inside the first loop the cover tolerates beyond the models'
    /// (samples; 0: none).
    #[serde(default)]
    pub latency_uncertainty_samples: f64,
    /// The search of `robust_margin_relative` (absent: none was run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_search: Option<SearchReportWire>,
    /// With a bound of several measurement channels: per channel (the tracked one first) its
    /// model-error and noise weights (`synth::channels`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<Vec<ChannelWeightsWire>>,
    /// How the channels' shares were chosen (with `channels`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channel_allocation: Option<AllocationWire>,
    /// Margins against the bounds (absent when written without a bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margins: Option<MarginsWire>,
    /// Violated bounds, in words (empty when all hold).
    #[serde(default)]
    pub violations: Vec<String>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings (violations included).
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// A resonance's predicted damping (`synth::damping::ModePrediction`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModePredictionWire {
    /// The model file.
    pub model: String,
    /// The resonance's peak (rad/s).
    pub frequency_rad_s: f64,
    /// The model's own damping ratio of the pole.
    pub model_zeta: f64,
    /// The damping kept, `1 + Re L(jω_p)`.
    pub retention: f64,
    /// The machine's own damping assumed, `model_zeta · (1 − model_damping_excess)`
    /// (absent in artifacts older than the excess: `model_zeta`).
    #[serde(default)]
    pub assumed_zeta: Option<f64>,
    /// `assumed_zeta + model_zeta · (retention − 1)`.
    pub predicted_zeta: f64,
    /// `min(required_damping, assumed_zeta)`.
    pub required_zeta: f64,
}

impl ModePredictionWire {
    /// The wire form.
    pub fn from_prediction(m: &crate::synth::damping::ModePrediction) -> Self {
        ModePredictionWire {
            model: m.model.clone(),
            frequency_rad_s: m.frequency_rad_s,
            model_zeta: m.model_zeta,
            retention: m.retention,
            assumed_zeta: Some(m.assumed_zeta),
            predicted_zeta: m.predicted_zeta,
            required_zeta: m.required_zeta,
        }
    }
}

/// One candidate of the search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchStepWire {
    /// The candidate R.
    pub robust_margin_relative: f64,
    /// The tuned `We` scale of its design.
    pub we_scale: f64,
    /// Its γ.
    pub gamma: f64,
    /// The latency inside the first loop its cover tolerates (samples).
    #[serde(default)]
    pub latency_uncertainty_samples: f64,
    /// Its worst resonance (null: none).
    pub worst: Option<ModePredictionWire>,
    /// Its predicted tracking improvement over the first loop alone, on the nominal model
    /// (`‖(e/r)·Vr‖₂` with `u = r` over that with the design; null: not recorded).
    #[serde(default)]
    pub tracking_improvement: Option<f64>,
    /// Whether every resonance kept the damping with the margin and the design tracks
    /// better than the first loop alone.
    pub passed: bool,
}

/// The search as recorded in `weights.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchReportWire {
    /// The demand.
    pub required_damping: f64,
    /// The factor over the requirement.
    pub margin: f64,
    /// φ: the share of the models' damping the machine was assumed not to have.
    #[serde(default)]
    pub model_damping_excess: f64,
    /// The identified models the damping was predicted on.
    pub models: Vec<String>,
    /// The candidates tried, in order.
    pub steps: Vec<SearchStepWire>,
    /// The spec's `prefer` when it is not the default `"tracking"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prefer: Option<String>,
    /// The R used (the passing candidate predicted to track best, or the first passing with
    /// `prefer: "least_growth"`, else as `synth::damping` says).
    pub chosen_robust_margin_relative: f64,
    /// Whether a candidate passed.
    pub passed: bool,
}

impl SearchReportWire {
    /// The wire form of a search.
    pub fn from_report(
        r: &crate::synth::damping::SearchReport,
        search: &crate::synth::damping::DampingSearch,
        models: Vec<String>,
    ) -> Self {
        SearchReportWire {
            required_damping: search.required_damping,
            margin: search.margin,
            model_damping_excess: search.model_damping_excess,
            prefer: match search.prefer {
                crate::synth::damping::Preference::Tracking => None,
                crate::synth::damping::Preference::LeastGrowth => Some("least_growth".into()),
            },
            models,
            steps: r
                .steps
                .iter()
                .map(|s| SearchStepWire {
                    robust_margin_relative: s.robust_margin_relative,
                    we_scale: s.we_scale,
                    gamma: s.gamma,
                    latency_uncertainty_samples: s.latency_uncertainty_samples,
                    worst: s.worst.as_ref().map(ModePredictionWire::from_prediction),
                    tracking_improvement: Some(s.tracking_improvement),
                    passed: s.passed,
                })
                .collect(),
            chosen_robust_margin_relative: r.steps[r.chosen].robust_margin_relative,
            passed: r.steps[r.chosen].passed,
        }
    }
}

/// A further measurement channel in the weights spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpecWire {
    /// Its noise weight as text (an encoder's quantisation δ: about δ/√12).
    #[serde(rename = "Vn")]
    pub vn: String,
}

/// One measurement channel's weights on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelWeightsWire {
    /// The CSV column it measures.
    pub column: String,
    /// Its model-error weight, fitted to max(floor, m_k ΔG_k/(α_k |Wu|)) (`synth::channels`).
    #[serde(rename = "Vd")]
    pub vd: WeightWire,
    /// Its noise weight.
    #[serde(rename = "Vn")]
    pub vn: WeightWire,
    /// min over the dense grid of |Wu Vd_k| α_k / ΔG_k (`synth::channels`: at least the
    /// robust margin where the fit holds).
    pub wu_vd_over_cover: MarginWire,
    /// The channel's share `s_k = α_k²` of the column condition on the bound's grid
    /// (absent in artifacts written before the shares: `1/p`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub share: Vec<f64>,
}

/// How the channels' shares were chosen (`synth::channels::allocate_channels`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AllocationWire {
    /// The tuned `We` scale of each round (equal shares first); null where the round failed.
    pub we_scale: Vec<Option<f64>>,
    /// A failed round's error.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<String>,
    /// The kept round.
    pub chosen: usize,
}

impl AllocationWire {
    /// The wire form.
    pub fn from_allocation(a: &crate::synth::channels::Allocation) -> Self {
        AllocationWire {
            we_scale: a.rounds.iter().map(|r| r.we_scale).collect(),
            errors: a.rounds.iter().filter_map(|r| r.error.clone()).collect(),
            chosen: a.chosen,
        }
    }
}

impl ChannelWeightsWire {
    /// The wire form of a channel's weights.
    pub fn from_weights(c: &ChannelWeights) -> Self {
        ChannelWeightsWire {
            column: c.column.clone(),
            vd: weight_wire(&c.vd, Some(&c.fit)),
            vn: weight_wire(&c.vn, None),
            wu_vd_over_cover: margin_wire(&c.margin_cover),
            share: c.share.clone(),
        }
    }
}

impl WeightsWire {
    /// The channels' weights, re-checked, when the artifact has them (`.channels[i]` in
    /// errors).
    pub fn channel_weights(&self) -> Result<Option<Vec<ChannelWeights>>, InputError> {
        let Some(channels) = &self.channels else { return Ok(None) };
        channels
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let conv = |name: WeightName, w: &WeightWire, field: &str| {
                    Weight::from_coefficients(name, w.text.clone(), w.num.clone(), w.den.clone())
                        .map_err(|e| {
                            InputError::new(e.to_string()).field(format!(".channels[{i}].{field}"))
                        })
                };
                Ok(ChannelWeights {
                    column: c.column.clone(),
                    vd: conv(WeightName::Vd, &c.vd, "Vd")?,
                    vn: conv(WeightName::Vn, &c.vn, "Vn")?,
                    fit: FitInfo {
                        order: c.vd.order,
                        tried: c.vd.tried.iter().map(|t| (t.order, t.mean_overbound_db)).collect(),
                        tolerance_met: c.vd.tolerance_met.unwrap_or(true),
                    },
                    margin_cover: Margin {
                        min_ratio: c.wu_vd_over_cover.min_ratio,
                        at_rad_s: c.wu_vd_over_cover.at_rad_s,
                    },
                    share: c.share.clone(),
                })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }
}

fn weight_wire(w: &Weight, fit: Option<&FitInfo>) -> WeightWire {
    WeightWire {
        text: w.text.clone(),
        num: w.tf.num.clone(),
        den: w.tf.den.clone(),
        source: if fit.is_some() { "fit" } else { "given" }.to_string(),
        order: w.order(),
        tried: fit
            .map(|f| {
                f.tried
                    .iter()
                    .map(|&(order, db)| TriedWire { order, mean_overbound_db: db })
                    .collect()
            })
            .unwrap_or_default(),
        tolerance_met: fit.map(|f| f.tolerance_met),
    }
}

fn margin_wire(m: &Margin) -> MarginWire {
    MarginWire { min_ratio: m.min_ratio, at_rad_s: m.at_rad_s }
}

impl WeightsWire {
    /// The wire form of a weights design.
    pub fn from_design(
        d: &WeightsDesign,
        axis: Option<String>,
        f_rms_n: f64,
        robust_margin: (f64, f64),
        dense_points: usize,
        provenance: Option<Provenance>,
    ) -> Self {
        let w = &d.weights;
        WeightsWire {
            kind: "weights".to_string(),
            schema_version: 1,
            axis,
            vr: weight_wire(&w.vr, None),
            vd: weight_wire(&w.vd, d.vd_fit.as_ref()),
            vn: weight_wire(&w.vn, None),
            we: weight_wire(&w.we_shape, None),
            we_scale: w.we_scale,
            wu: weight_wire(&w.wu, d.wu_fit.as_ref()),
            f_rms_n,
            reference_noise: w.reference_noise,
            robust_margin: robust_margin.0,
            robust_margin_relative: robust_margin.1,
            reference_delay_samples: w.reference_delay_samples,
            reference_delay_dt_s: w.reference_delay_dt_s,
            delay_uncertainty_samples: d.delay_uncertainty_samples,
            latency_uncertainty_samples: d.latency_uncertainty_samples,
            damping_search: None,
            channels: None,
            channel_allocation: None,
            margins: Some(MarginsWire {
                vd_over_sqrt_disturbance: margin_wire(&d.margin_vd),
                wu_over_actuator: margin_wire(&d.margin_wu),
                wu_vd_over_cover: margin_wire(&d.margin_cover),
                wu_vd_over_target: Some(margin_wire(&d.margin_cover_target)),
                dense_points,
            }),
            violations: d.violations.clone(),
            provenance,
            warnings: d.warnings.iter().map(ToString::to_string).collect(),
        }
    }

    /// The domain weights, re-checked (nonzero, proper, stable, minimum phase).
    pub fn to_weights(&self) -> Result<AxisWeights, InputError> {
        let conv = |name: WeightName, w: &WeightWire| -> Result<Weight, InputError> {
            Weight::from_coefficients(name, w.text.clone(), w.num.clone(), w.den.clone())
                .map_err(|e| InputError::new(e.to_string()).field(format!(".{name}")))
        };
        let positive = |field: &str, v: f64| -> Result<f64, InputError> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(InputError::new(format!("expected a positive finite number, found {v}"))
                    .field(field.to_string()))
            }
        };
        if let Some(a) = &self.axis {
            check_axis(a)?;
        }
        Ok(AxisWeights {
            vr: conv(WeightName::Vr, &self.vr)?,
            vd: conv(WeightName::Vd, &self.vd)?,
            vn: conv(WeightName::Vn, &self.vn)?,
            we_shape: conv(WeightName::We, &self.we)?,
            we_scale: positive(".We_scale", self.we_scale)?,
            wu: conv(WeightName::Wu, &self.wu)?,
            reference_noise: positive(".reference_noise", self.reference_noise)?,
            reference_delay_samples: if self.reference_delay_samples <= 1000 {
                self.reference_delay_samples
            } else {
                return Err(InputError::new(format!(
                    "expected at most 1000 samples, found {}",
                    self.reference_delay_samples
                ))
                .field(".reference_delay_samples"));
            },
            reference_delay_dt_s: positive(".reference_delay_dt_s", self.reference_delay_dt_s)?,
        })
    }
}

/// Reads a `weights` artifact.
pub fn read_weights(path: &Path) -> Result<(AxisWeights, WeightsWire, Vec<u8>)> {
    let (wire, bytes): (WeightsWire, _) = read_artifact(path, "weights", WEIGHTS_VERSIONS)?;
    let w = wire.to_weights().map_err(|e| Error::from(e.in_file(path)))?;
    Ok((w, wire, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::artifact::parse_artifact_value;

    fn spec(text: &str) -> Result<WeightsSpec, InputError> {
        let v = parse_artifact_value(text.as_bytes(), "weights_spec", WEIGHTS_VERSIONS)?;
        let w: WeightsSpecWire = from_value_with_path(v)?;
        w.to_spec()
    }

    #[test]
    fn reads_text_and_fit_directives() {
        let s = spec(r#"{"kind":"weights_spec","schema_version":1,"Vr":"2.1/(s+4.6)^2","Vn":"5e-5","We":"(s+10)/(s+1)","Vd":{"fit":{"max_order":3}},"Wu":"2*(s+2.5)/(s/400+1)"}"#).unwrap();
        assert_eq!(s.we_scale, 1.0);
        assert_eq!(s.reference_noise, 1e-4);
        assert!(matches!(&s.vd, WeightSource::Fit(d) if d.max_order == 3 && d.margin == 1.01));
        assert!(matches!(&s.wu, WeightSource::Given(t) if t.starts_with("2*")));
    }

    #[test]
    fn errors_name_the_field() {
        let e = spec(r#"{"kind":"weights_spec","schema_version":1,"Vr":"1","Vn":"1","We":"1","Vd":"1","Wu":"1","Vx":"1"}"#).unwrap_err();
        assert!(e.message.contains("Vx"), "{e}");
        let e = spec(r#"{"kind":"weights_spec","schema_version":1,"Vr":"1","Vn":"1","We":"1","Vd":{"fit":{"max_order":2,"order":1}},"Wu":"1"}"#).unwrap_err();
        assert!(e.field.as_deref().unwrap().starts_with(".Vd"), "{e:?}");
        assert!(e.message.contains("order"), "{e}");
        let e = spec(r#"{"kind":"weights_spec","schema_version":1,"Vr":"1","Vn":"1","We":"1","Vd":3,"Wu":"1"}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".Vd"), "{e:?}");
        let e = spec(r#"{"kind":"weights_spec","schema_version":1,"axis":"z","Vr":"1","Vn":"1","We":"1","Vd":"1","Wu":"1"}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".axis"), "{e:?}");
    }
}
