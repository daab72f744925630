//! The nominal model and the cover over many experiments (thesis section 5.1.1, appendix A).
//!
//! # Purpose
//! Given models `Ĝ_i` (the low-order models of experiments i = 1 … m, on a common grid) with
//! their bounds — `Δ_i = Δn_i + |Ĝn_i − Ĝl_i|` (eq. 3.27, with bias) or `Δn_i` alone
//! (variance only, as the thesis' footnote 2 of section 5.1.1) — and a nominal model `Ĝ_nom`,
//! the cover is
//!
//! ```text
//! ΔG,max(ω) = max_i ( |Ĝ_i(e^{jωT}) − Ĝ_nom(e^{jωT})| + Δ_i(ω) ),
//! ```
//! so that every experiment's uncertainty disk lies inside the nominal's: `|G − Ĝ_nom| ≤
//! ΔG,max` for every G any experiment allows. Also: the per-frequency maxima of the
//! disturbance spectra Φv,i and of the actuator gains |TF_u,i|, and which experiment sets each.
//!
//! # Channels
//! With models of several measurements of one record (`identify --output-column
//! x_m,enc_r_x,enc_l_x`: the camera and the shaft-end encoders, one common-pole low-order model
//! with a row per measurement), each measurement has its own model error: the cover is then
//! also computed per output channel k,
//!
//! ```text
//! ΔG_k(ω) = max_i ( |Ĝ_i,k − Ĝ_nom,k| + Δn_i,k + |Ĝn_i,k − Ĝl_i,k| )    (and variance only),
//! ```
//! around the same nominal experiment (chosen on the first output, as for one output), with
//! Ĝ_nom,k its channel-k low-order response; channel 0 is the first output again, equal to the
//! single cover bit for bit. The column ΔG = [ΔG_1 … ΔG_p]ᵀ bounds the additive errors of all
//! measurements; for a controller that reads every channel, with M_k(jω) the transfer from an
//! error entering measurement k to u, the loop is robustly stable if
//! `Σ_k |M_k(jω)| ΔG_k(ω) < 1` at every ω — exact (necessary as well as sufficient) for
//! independent complex per-channel errors, since their phases can be aligned to make the sum.
//! The models must all be single-output, or all have the same output columns.
//!
//! # Method
//! `--nominal auto` takes the experiment j whose cover (with bias) has the smallest mean of
//! `ln ΔG,max^{(j)}(ω)` over the log-spaced grid, i.e. the smallest
//! `∫ ln ΔG,max d(ln ω)` — a scale-free average that does not let the (huge, equal for all)
//! values near the Nyquist frequency decide. Ties go to the first file. Cost O(m² · grid).
//!
//! A model with a pole the design cannot use is passed over as the nominal (a warning
//! names it), unless every model has one: a real pole at the Nyquist frequency (z near −1),
//! which the design's inverse Tustin map sends beyond [`NYQUIST_POLE_LIMIT`] times the
//! Nyquist frequency into the left half-plane. Such a pole is no mode of the machine (the
//! output-error fit puts it where the data have no power); it adds nothing to the nominal
//! response below the Nyquist frequency, but it makes the generalized plant's scale ‖A‖ that
//! many times the rest, and its tests then take lightly damped zeros for zeros on the axis:
//! a multi-measurement model with z = −0.99986 (s ≈ −2.9e6 rad/s) stopped every candidate of
//! a damping search with "P21 has a transmission zero on the imaginary axis at ω = 0.996",
//! measured, where any other of the 30 experiments designs.
//!
//! # References
//! - Y. C. Zhu, "Estimation of transfer functions: asymptotic theory and a bound of model
//!   uncertainty", Int. J. Control 49(6), 1989.
//! - The thesis, section 5.1.1 (nominal model), appendix A (covers with and without bias).
//!
//! # Errors
//! [`BoundError`]: no models, or models at different sample times, axes, grids or output
//! columns.

use crate::lti::StateSpace;
use nalgebra::Complex;

/// One experiment's model as `bound` needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundModel {
    /// Its name (the model file as given).
    pub name: String,
    /// The axis, if known.
    pub axis: Option<String>,
    /// Sample time, s.
    pub dt: f64,
    /// The grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// The low-order model's response Ĝl.
    pub g: Vec<Complex<f64>>,
    /// Zhu's 3σ bound Δn.
    pub delta_n: Vec<f64>,
    /// The bias |Ĝn − Ĝl|.
    pub bias: Vec<f64>,
    /// Disturbance spectrum Φv.
    pub phi_v: Vec<f64>,
    /// |TF_u|, if the model has an actuator model.
    pub actuator_gain: Option<Vec<f64>>,
    /// The low-order model.
    pub low_order: StateSpace,
    /// The output column (the first output's, for a model of several outputs).
    pub output: String,
    /// With several outputs identified together: the further channels; `None` for one output.
    pub outputs: Option<BoundOutputs>,
}

/// The outputs of a model of several measurements of one record, as `bound` needs them.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundOutputs {
    /// Every output column, the first (the model's own, [`BoundModel::output`]) first.
    pub columns: Vec<String>,
    /// The input column.
    pub input: String,
    /// The low-order model of all outputs with common poles: a row per column.
    pub low_order: StateSpace,
    /// Per further output (columns 2 … p), its response, bound and bias on the model's grid.
    pub further: Vec<BoundChannel>,
}

/// One further output channel of a model: its low-order response, 3σ bound and bias.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundChannel {
    /// The low-order model's response Ĝl,k (its row of the common-pole model).
    pub g: Vec<Complex<f64>>,
    /// Zhu's 3σ bound Δn,k.
    pub delta_n: Vec<f64>,
    /// The bias |Ĝn,k − Ĝl,k|.
    pub bias: Vec<f64>,
}

/// One channel of a model, borrowed: what the cover is computed from.
#[derive(Debug, Clone, Copy)]
struct ChannelView<'a> {
    g: &'a [Complex<f64>],
    delta_n: &'a [f64],
    bias: &'a [f64],
}

impl BoundModel {
    /// The output columns: `outputs.columns`, or the one `output`.
    pub fn columns(&self) -> Vec<String> {
        match &self.outputs {
            Some(o) => o.columns.clone(),
            None => vec![self.output.clone()],
        }
    }

    /// Channel `k`: 0 is the model's own (first-output) fields, k ≥ 1 `outputs.further[k − 1]`.
    /// `k` must be below the number of columns (checked by `check_compatible`).
    fn channel(&self, k: usize) -> ChannelView<'_> {
        match k.checked_sub(1).and_then(|i| self.outputs.as_ref().map(|o| &o.further[i])) {
            Some(c) => ChannelView { g: &c.g, delta_n: &c.delta_n, bias: &c.bias },
            None => ChannelView { g: &self.g, delta_n: &self.delta_n, bias: &self.bias },
        }
    }
}

/// How to choose the nominal model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NominalChoice {
    /// The model whose cover has the least log-average (see the module documentation).
    Auto,
    /// The model at this index.
    Index(usize),
}

/// How far beyond the Nyquist frequency π/T a nominal's pole may land in s under the
/// inverse Tustin map `s = (2/T)(z − 1)/(z + 1)` (see the module documentation): 100, i.e.
/// |z + 1| ≳ 0.013 near z = −1; a pole at z = −0.9 (s ≈ −3800 rad/s at T = 0.01 s, 12 times
/// the Nyquist frequency) is kept.
pub const NYQUIST_POLE_LIMIT: f64 = 100.0;

/// Whether a discrete model has a pole the design's inverse Tustin map
/// sends beyond [`NYQUIST_POLE_LIMIT`] × π/T (see the module documentation); its largest
/// such |s| in rad/s.
fn nyquist_pole(sys: &StateSpace) -> Option<f64> {
    let crate::lti::TimeBase::Discrete { dt } = sys.time else {
        return None;
    };
    let poles = crate::lti::poles::poles(sys).ok()?;
    let limit = NYQUIST_POLE_LIMIT * std::f64::consts::PI / dt;
    poles
        .iter()
        .map(|z| 2.0 / dt * (z - 1.0).norm() / (z + 1.0).norm())
        .filter(|s| !(s.is_finite() && *s <= limit))
        .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.max(s))))
}

/// The criterion used by [`NominalChoice::Auto`], as recorded in artifacts.
pub const AUTO_CRITERION: &str =
    "least mean over the log-spaced grid of ln ΔG,max (cover with bias): min ∫ ln ΔG,max d(ln ω)";

/// The nominal model, the cover and the per-frequency maxima.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// The axis of the models, if known.
    pub axis: Option<String>,
    /// Sample time, s.
    pub dt: f64,
    /// The grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// The nominal low-order model.
    pub nominal: StateSpace,
    /// Its index in `models`.
    pub nominal_index: usize,
    /// Its name.
    pub nominal_file: String,
    /// Its response on the grid.
    pub nominal_response: Vec<Complex<f64>>,
    /// ΔG,max with the bias parts.
    pub cover: Vec<f64>,
    /// ΔG,max with Δn only.
    pub cover_variance_only: Vec<f64>,
    /// Which model sets `cover` at each frequency.
    pub cover_set_by: Vec<usize>,
    /// Which model sets `cover_variance_only` at each frequency.
    pub cover_variance_only_set_by: Vec<usize>,
    /// max_i Φv,i.
    pub disturbance_spectrum_max: Vec<f64>,
    /// Which model sets it.
    pub disturbance_set_by: Vec<usize>,
    /// max_i |TF_u,i| over the models that have one (empty if none has).
    pub actuator_gain_max: Vec<f64>,
    /// Which model sets it.
    pub actuator_set_by: Vec<usize>,
    /// The model names.
    pub models: Vec<String>,
    /// The auto criterion's value for each candidate (mean ln cover).
    pub nominal_scores: Vec<f64>,
    /// Warnings.
    pub warnings: Vec<String>,
    /// With models of several outputs: the cover per output channel; `None` for one output.
    pub channels: Option<ChannelBound>,
}

/// The cover per output channel of models of several outputs (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelBound {
    /// The input column of the nominal model.
    pub input: String,
    /// The nominal model's common-pole low-order model, a row per channel.
    pub nominal: StateSpace,
    /// Per channel, in the order of the output columns (channel 0 is the first output).
    pub covers: Vec<ChannelCover>,
}

/// The cover of one output channel k around the nominal model.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelCover {
    /// The output column.
    pub column: String,
    /// The nominal model's channel-k low-order response Ĝ_nom,k on the grid.
    pub nominal_response: Vec<Complex<f64>>,
    /// ΔG_k(ω) = max_i(|Ĝ_i,k − Ĝ_nom,k| + Δn_i,k + |Ĝn_i,k − Ĝl_i,k|).
    pub cover: Vec<f64>,
    /// ΔG_k(ω) = max_i(|Ĝ_i,k − Ĝ_nom,k| + Δn_i,k).
    pub cover_variance_only: Vec<f64>,
    /// Which model sets `cover` at each frequency.
    pub cover_set_by: Vec<usize>,
    /// Which model sets `cover_variance_only` at each frequency.
    pub cover_variance_only_set_by: Vec<usize>,
}

/// Models that cannot be combined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BoundError {
    /// No models given.
    #[error("no model files given")]
    NoModels,
    /// A model at another sample time.
    #[error("sample time {found} s differs from {expected} s of {first}: models must share the sample time")]
    SampleTime {
        /// The model.
        model: String,
        /// The first model's name.
        first: String,
        /// The first model's dt.
        expected: f64,
        /// This model's dt.
        found: f64,
    },
    /// A model of another axis.
    #[error(
        "axis {found} differs from axis {expected} of {first}: models must be of the same axis"
    )]
    Axis {
        /// The model.
        model: String,
        /// The first model's name.
        first: String,
        /// The first model's axis.
        expected: String,
        /// This model's axis.
        found: String,
    },
    /// A model on another frequency grid.
    #[error("frequency grid differs from {first}'s ({reason}): identify all experiments with the same grid options")]
    Grid {
        /// The model.
        model: String,
        /// The first model's name.
        first: String,
        /// What differs.
        reason: String,
    },
    /// A model with other output columns than the first model's.
    #[error(
        "output columns [{}] differ from [{}] of {first}: models must all be single-output or all have the same output columns",
        .found.join(", "),
        .expected.join(", ")
    )]
    Outputs {
        /// The model.
        model: String,
        /// The first model's name.
        first: String,
        /// The first model's output columns.
        expected: Vec<String>,
        /// This model's output columns.
        found: Vec<String>,
    },
    /// A model whose further channels do not fit its columns or grid.
    #[error("output channel {column}: {reason}")]
    Channel {
        /// The model.
        model: String,
        /// The channel's column.
        column: String,
        /// What does not fit.
        reason: String,
    },
    /// A nominal index out of range.
    #[error("nominal model index {index} out of range for {count} models")]
    NominalIndex {
        /// The index.
        index: usize,
        /// The number of models.
        count: usize,
    },
}

fn check_compatible(models: &[BoundModel]) -> Result<(), BoundError> {
    let first = models.first().ok_or(BoundError::NoModels)?;
    let axis_name = |a: &Option<String>| a.clone().unwrap_or_else(|| "unspecified".into());
    for m in models {
        check_channels(m)?;
    }
    let first_columns = first.outputs.as_ref().map(|o| &o.columns);
    for m in &models[1..] {
        if m.outputs.as_ref().map(|o| &o.columns) != first_columns {
            return Err(BoundError::Outputs {
                model: m.name.clone(),
                first: first.name.clone(),
                expected: first.columns(),
                found: m.columns(),
            });
        }
        if (m.dt - first.dt).abs() > 1e-9 * first.dt {
            return Err(BoundError::SampleTime {
                model: m.name.clone(),
                first: first.name.clone(),
                expected: first.dt,
                found: m.dt,
            });
        }
        if m.axis != first.axis {
            return Err(BoundError::Axis {
                model: m.name.clone(),
                first: first.name.clone(),
                expected: axis_name(&first.axis),
                found: axis_name(&m.axis),
            });
        }
        if m.omega_rad_s.len() != first.omega_rad_s.len() {
            return Err(BoundError::Grid {
                model: m.name.clone(),
                first: first.name.clone(),
                reason: format!(
                    "{} points against {}",
                    m.omega_rad_s.len(),
                    first.omega_rad_s.len()
                ),
            });
        }
        if let Some((i, (a, b))) = m
            .omega_rad_s
            .iter()
            .zip(&first.omega_rad_s)
            .enumerate()
            .find(|(_, (a, b))| (*a - *b).abs() > 1e-9 * b.abs())
        {
            return Err(BoundError::Grid {
                model: m.name.clone(),
                first: first.name.clone(),
                reason: format!("point {i} is {a} rad/s against {b} rad/s"),
            });
        }
    }
    Ok(())
}

/// A model's further channels fit its columns, and each its grid.
fn check_channels(m: &BoundModel) -> Result<(), BoundError> {
    let Some(o) = &m.outputs else { return Ok(()) };
    let fail = |column: &str, reason: String| BoundError::Channel {
        model: m.name.clone(),
        column: column.to_string(),
        reason,
    };
    if o.columns.len() != o.further.len() + 1 {
        return Err(fail(
            o.columns.first().map_or("", String::as_str),
            format!("{} columns for {} further channels", o.columns.len(), o.further.len()),
        ));
    }
    let npts = m.omega_rad_s.len();
    for (c, column) in o.further.iter().zip(&o.columns[1..]) {
        for (what, len) in [("g", c.g.len()), ("delta_n", c.delta_n.len()), ("bias", c.bias.len())]
        {
            if len != npts {
                return Err(fail(column, format!("{len} values of {what} for {npts} frequencies")));
            }
        }
    }
    Ok(())
}

/// The cover of one channel around model `j` (`channels[i]` is model i's) and the arg max at
/// each frequency.
fn cover_around(channels: &[ChannelView<'_>], j: usize, with_bias: bool) -> (Vec<f64>, Vec<usize>) {
    let npts = channels[j].g.len();
    let mut cover = vec![f64::NEG_INFINITY; npts];
    let mut who = vec![0; npts];
    for (i, m) in channels.iter().enumerate() {
        for k in 0..npts {
            let d = if with_bias { m.delta_n[k] + m.bias[k] } else { m.delta_n[k] };
            let v = (m.g[k] - channels[j].g[k]).norm() + d;
            if v > cover[k] {
                cover[k] = v;
                who[k] = i;
            }
        }
    }
    (cover, who)
}

fn max_with_index<'a>(
    series: impl Iterator<Item = (usize, &'a [f64])>,
    npts: usize,
) -> (Vec<f64>, Vec<usize>) {
    let mut best = vec![f64::NEG_INFINITY; npts];
    let mut who = vec![0; npts];
    let mut any = false;
    for (i, s) in series {
        any = true;
        for k in 0..npts {
            if s[k] > best[k] {
                best[k] = s[k];
                who[k] = i;
            }
        }
    }
    if any {
        (best, who)
    } else {
        (Vec::new(), Vec::new())
    }
}

/// The nominal model, the covers and the maxima. See the module documentation.
pub fn compute_bound(models: &[BoundModel], nominal: NominalChoice) -> Result<Bound, BoundError> {
    check_compatible(models)?;
    let npts = models[0].omega_rad_s.len();
    let channel = |k: usize| models.iter().map(|m| m.channel(k)).collect::<Vec<_>>();
    let first = channel(0);
    let scores: Vec<f64> = (0..models.len())
        .map(|j| {
            let (c, _) = cover_around(&first, j, true);
            c.iter().map(|v| v.max(f64::MIN_POSITIVE).ln()).sum::<f64>() / npts.max(1) as f64
        })
        .collect();
    let mut nominal_warnings = Vec::new();
    let j = match nominal {
        NominalChoice::Index(i) if i < models.len() => i,
        NominalChoice::Index(index) => {
            return Err(BoundError::NominalIndex { index, count: models.len() })
        }
        NominalChoice::Auto => {
            let unusable: Vec<Option<f64>> =
                models.iter().map(|m| nyquist_pole(&m.low_order)).collect();
            let all_unusable = unusable.iter().all(Option::is_some);
            let usable = |i: usize| unusable[i].is_none() || all_unusable;
            let mut best: Option<usize> = None;
            for (i, s) in scores.iter().enumerate() {
                if usable(i) && best.is_none_or(|b| *s < scores[b]) {
                    best = Some(i);
                }
            }
            let best = best.unwrap_or(0);
            if all_unusable {
                nominal_warnings.push(format!(
                    "every model has a pole at the Nyquist frequency (z near −1, beyond \
                     {NYQUIST_POLE_LIMIT} times the Nyquist frequency under the inverse Tustin \
                     map): the nominal {} has one too, and the design may break down on it",
                    models[best].name
                ));
            }
            for (i, s) in unusable.iter().enumerate() {
                if let Some(s) = s.filter(|_| scores[i] < scores[best]) {
                    nominal_warnings.push(format!(
                        "{} has the least cover but a pole at the Nyquist frequency (z near −1, \
                         {s:.3e} rad/s under the inverse Tustin map, beyond {NYQUIST_POLE_LIMIT} \
                         times the Nyquist frequency): not taken as the nominal",
                        models[i].name
                    ));
                }
            }
            best
        }
    };
    let (cover, cover_set_by) = cover_around(&first, j, true);
    let (cover_v, cover_v_set_by) = cover_around(&first, j, false);
    // Per channel, around the same nominal model; channel 0 repeats the first output.
    let channels = models[j].outputs.as_ref().map(|o| ChannelBound {
        input: o.input.clone(),
        nominal: o.low_order.clone(),
        covers: o
            .columns
            .iter()
            .enumerate()
            .map(|(k, column)| {
                let views = channel(k);
                let (cover, cover_set_by) = cover_around(&views, j, true);
                let (cover_v, cover_v_set_by) = cover_around(&views, j, false);
                ChannelCover {
                    column: column.clone(),
                    nominal_response: views[j].g.to_vec(),
                    cover,
                    cover_variance_only: cover_v,
                    cover_set_by,
                    cover_variance_only_set_by: cover_v_set_by,
                }
            })
            .collect(),
    });
    let (dist, dist_by) =
        max_with_index(models.iter().enumerate().map(|(i, m)| (i, m.phi_v.as_slice())), npts);
    let (act, act_by) = max_with_index(
        models.iter().enumerate().filter_map(|(i, m)| m.actuator_gain.as_deref().map(|a| (i, a))),
        npts,
    );
    let mut warnings = nominal_warnings;
    let without: Vec<&str> =
        models.iter().filter(|m| m.actuator_gain.is_none()).map(|m| m.name.as_str()).collect();
    if act.is_empty() {
        // Not an XY-table run (no PD force column): say so once, plainly.
        warnings.push(
            "no model has an actuator model TF_u (identified only when the run has a force column, identify's actuator output): actuator_gain_max is empty, so `weights` cannot fit Wu from this bound".to_string(),
        );
    } else if !without.is_empty() {
        warnings.push(format!(
            "no actuator model (TF_u) in {}: actuator_gain_max is over the others",
            without.join(", ")
        ));
    }
    Ok(Bound {
        axis: models[0].axis.clone(),
        dt: models[0].dt,
        omega_rad_s: models[0].omega_rad_s.clone(),
        nominal: models[j].low_order.clone(),
        nominal_index: j,
        nominal_file: models[j].name.clone(),
        nominal_response: models[j].g.clone(),
        cover,
        cover_variance_only: cover_v,
        cover_set_by,
        cover_variance_only_set_by: cover_v_set_by,
        disturbance_spectrum_max: dist,
        disturbance_set_by: dist_by,
        actuator_gain_max: act,
        actuator_set_by: act_by,
        models: models.iter().map(|m| m.name.clone()).collect(),
        nominal_scores: scores,
        warnings,
        channels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;
    use crate::lti::TimeBase;

    fn model(name: &str, g: f64, delta: f64, bias: f64) -> BoundModel {
        let sys =
            StateSpace::gain(Mat::from_element(1, 1, g), TimeBase::Discrete { dt: 0.02 }).unwrap();
        BoundModel {
            name: name.into(),
            axis: Some("x".into()),
            dt: 0.02,
            omega_rad_s: vec![1.0, 10.0],
            g: vec![Complex::new(g, 0.0), Complex::new(g, 0.5)],
            delta_n: vec![delta; 2],
            bias: vec![bias; 2],
            phi_v: vec![g, 1.0],
            actuator_gain: Some(vec![2.0 * g, 1.0]),
            low_order: sys,
            output: "x_m".into(),
            outputs: None,
        }
    }

    const COLUMNS: [&str; 3] = ["x_m", "enc_r_x", "enc_l_x"];

    /// A model of three outputs: the first as [`model`], the further ones with the gains
    /// `g·s` for the scales `s`, their own Δn and biases.
    fn multi(name: &str, g: f64, delta: f64, bias: f64, scales: [f64; 2]) -> BoundModel {
        let mut m = model(name, g, delta, bias);
        let c = Mat::from_fn(3, 1, |r, _| if r == 0 { g } else { g * scales[r - 1] });
        let further = scales
            .iter()
            .enumerate()
            .map(|(k, s)| BoundChannel {
                g: vec![Complex::new(g * s, 0.1 * k as f64), Complex::new(-g * s, 0.5 * s)],
                delta_n: vec![delta * s, 2.0 * delta],
                bias: vec![bias, bias * s],
            })
            .collect();
        m.outputs = Some(BoundOutputs {
            columns: COLUMNS.iter().map(|c| c.to_string()).collect(),
            input: "u_x".into(),
            low_order: StateSpace::gain(c, TimeBase::Discrete { dt: 0.02 }).unwrap(),
            further,
        });
        m
    }

    #[test]
    fn the_cover_per_channel_is_the_max_over_the_models_around_the_nominal() {
        let ms = [
            multi("a", 1.0, 0.1, 0.01, [0.5, 2.0]),
            multi("b", 1.2, 0.1, 0.01, [0.9, 1.0]),
            multi("c", 1.5, 0.1, 0.01, [0.2, 3.0]),
        ];
        let b = compute_bound(&ms, NominalChoice::Auto).unwrap();
        let single: Vec<BoundModel> =
            ms.iter().map(|m| BoundModel { outputs: None, ..m.clone() }).collect();
        let b1 = compute_bound(&single, NominalChoice::Auto).unwrap();
        // The top level is the first output's, as for single-output models.
        assert_eq!(Bound { channels: None, ..b.clone() }, b1);
        let ch = b.channels.as_ref().expect("channels");
        assert_eq!(ch.input, "u_x");
        assert_eq!(ch.nominal, ms[b.nominal_index].outputs.as_ref().unwrap().low_order);
        assert_eq!(ch.covers.len(), 3);
        // Channel 0 is the top-level cover, bit for bit.
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let c0 = &ch.covers[0];
        assert_eq!(bits(&c0.cover), bits(&b.cover));
        assert_eq!(bits(&c0.cover_variance_only), bits(&b.cover_variance_only));
        assert_eq!(c0.cover_set_by, b.cover_set_by);
        assert_eq!(c0.cover_variance_only_set_by, b.cover_variance_only_set_by);
        assert_eq!(c0.nominal_response, b.nominal_response);
        // Every channel: the direct max over the models of |Ĝ_i,k − Ĝ_nom,k| + Δ_i,k.
        let j = b.nominal_index;
        for (k, c) in ch.covers.iter().enumerate() {
            assert_eq!(c.column, COLUMNS[k]);
            let data = |m: &BoundModel| -> (Vec<Complex<f64>>, Vec<f64>, Vec<f64>) {
                match k {
                    0 => (m.g.clone(), m.delta_n.clone(), m.bias.clone()),
                    _ => {
                        let f = &m.outputs.as_ref().unwrap().further[k - 1];
                        (f.g.clone(), f.delta_n.clone(), f.bias.clone())
                    }
                }
            };
            let g_nom = data(&ms[j]).0;
            assert_eq!(c.nominal_response, g_nom);
            for w in 0..2 {
                let need = |m: &BoundModel, with_bias: bool| {
                    let (g, dn, bias) = data(m);
                    (g[w] - g_nom[w]).norm() + dn[w] + if with_bias { bias[w] } else { 0.0 }
                };
                let (who, max) = ms
                    .iter()
                    .map(|m| need(m, true))
                    .enumerate()
                    .fold((0, f64::NEG_INFINITY), |a, (i, v)| if v > a.1 { (i, v) } else { a });
                assert!((c.cover[w] - max).abs() <= 1e-15 * max, "channel {k} at {w}");
                assert_eq!(c.cover_set_by[w], who);
                let max_v = ms.iter().map(|m| need(m, false)).fold(f64::NEG_INFINITY, f64::max);
                assert!((c.cover_variance_only[w] - max_v).abs() <= 1e-15 * max_v);
                assert!(c.cover[w] >= c.cover_variance_only[w]);
            }
        }
        // The covers differ between channels (the further gains differ per model).
        assert_ne!(ch.covers[1].cover, ch.covers[2].cover);
        // A given nominal: the channels are around it.
        let b2 = compute_bound(&ms, NominalChoice::Index(2)).unwrap();
        let c2 = &b2.channels.unwrap().covers[2];
        assert_eq!(c2.nominal_response, ms[2].outputs.as_ref().unwrap().further[1].g);
    }

    /// `model` with a first-order low-order model: a pole at `z` (dt 0.02 s).
    fn with_pole(name: &str, g: f64, delta: f64, z: f64) -> BoundModel {
        let low_order = StateSpace::new(
            Mat::from_element(1, 1, z),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, g * (1.0 - z)),
            Mat::zeros(1, 1),
            TimeBase::Discrete { dt: 0.02 },
        )
        .unwrap();
        BoundModel { low_order, ..model(name, g, delta, 0.0) }
    }

    /// A model with a real pole at the Nyquist frequency is passed over as the nominal, with
    /// a warning, where its cover is the least; kept where every model has one. The limit
    /// is |s| = 100 π/T under the inverse Tustin map: z = −0.99 (|s| = 127 π/T) is beyond,
    /// z = −0.9 (|s| = 12 π/T) is not.
    #[test]
    fn auto_passes_over_a_nominal_with_a_pole_at_the_nyquist_frequency() {
        let good = [with_pole("a", 1.0, 0.1, 0.9), with_pole("c", 1.5, 0.1, -0.9)];
        let bad = with_pole("b", 1.2, 0.05, -0.99);
        // Without the pole, b (between the others, with the least Δn) has the least cover.
        let plain = [good[0].clone(), with_pole("b", 1.2, 0.05, 0.9), good[1].clone()];
        assert_eq!(compute_bound(&plain, NominalChoice::Auto).unwrap().nominal_index, 1);
        let ms = [good[0].clone(), bad.clone(), good[1].clone()];
        let b = compute_bound(&ms, NominalChoice::Auto).unwrap();
        assert_ne!(b.nominal_index, 1);
        assert!(b.nominal_scores[1] < b.nominal_scores[b.nominal_index]);
        let w = b.warnings.iter().find(|w| w.contains("Nyquist")).expect("a warning");
        assert!(w.starts_with("b has the least cover") && w.contains("not taken"), "{w}");
        // The scores and the covers around the nominal are as without the rule.
        let given = compute_bound(&ms, NominalChoice::Index(b.nominal_index)).unwrap();
        assert_eq!(given.cover, b.cover);
        assert!(!given.warnings.iter().any(|w| w.contains("Nyquist")));
        // A nominal given by index is taken as given.
        assert_eq!(compute_bound(&ms, NominalChoice::Index(1)).unwrap().nominal_index, 1);
        // Every model with one: the least cover, said so.
        let all = [with_pole("a", 1.0, 0.1, -0.999), bad, with_pole("c", 1.5, 0.1, -0.995)];
        let b = compute_bound(&all, NominalChoice::Auto).unwrap();
        assert_eq!(b.nominal_index, 1);
        assert!(b.warnings.iter().any(|w| w.starts_with("every model has a pole")));
        // The limit in z: |s| = (2/T)|z − 1|/|z + 1| against 100 π/T.
        let s = |z: f64| nyquist_pole(&with_pole("p", 1.0, 0.1, z).low_order);
        assert!(s(-0.9).is_none() && s(0.999).is_none());
        let limit = NYQUIST_POLE_LIMIT * std::f64::consts::PI / 0.02;
        assert!(s(-0.99).is_some_and(|v| v > limit && (v - 100.0 * 1.99 / 0.01).abs() < 1e-9 * v));
    }

    #[test]
    fn refuses_models_with_other_output_columns() {
        let one = model("one.json", 1.0, 0.1, 0.0);
        let three = multi("three.json", 1.1, 0.1, 0.0, [1.0, 1.0]);
        for (a, b, found, expected) in [
            (&three, &one, "[x_m]", "[x_m, enc_r_x, enc_l_x]"),
            (&one, &three, "[x_m, enc_r_x, enc_l_x]", "[x_m]"),
        ] {
            let e = compute_bound(&[a.clone(), b.clone()], NominalChoice::Auto).unwrap_err();
            assert!(matches!(&e, BoundError::Outputs { model, .. } if model == &b.name), "{e}");
            let text = e.to_string();
            assert!(text.contains(found) && text.contains(expected), "{text}");
            assert!(text.contains(&a.name), "{text}");
        }
        let mut other = multi("other.json", 1.0, 0.1, 0.0, [1.0, 1.0]);
        other.outputs.as_mut().unwrap().columns[2] = "enc_y".into();
        let e = compute_bound(&[three.clone(), other], NominalChoice::Auto).unwrap_err();
        assert!(e.to_string().contains("[x_m, enc_r_x, enc_y] differ from"), "{e}");
        // Single-output models of different columns are combined, as before.
        let mut enc = model("enc.json", 1.2, 0.1, 0.0);
        enc.output = "enc_r_x".into();
        assert!(compute_bound(&[one, enc], NominalChoice::Auto).unwrap().channels.is_none());
        // Further channels that do not fit the columns or the grid.
        let mut short = three.clone();
        short.outputs.as_mut().unwrap().further[1].bias.pop();
        let e = compute_bound(&[short], NominalChoice::Auto).unwrap_err();
        assert!(matches!(e, BoundError::Channel { ref column, .. } if column == "enc_l_x"), "{e}");
        let mut fewer = three;
        fewer.outputs.as_mut().unwrap().further.pop();
        let e = compute_bound(&[fewer], NominalChoice::Auto).unwrap_err();
        assert!(e.to_string().contains("3 columns for 1 further channels"), "{e}");
    }

    #[test]
    fn auto_picks_the_middle_model_and_the_cover_contains_all() {
        let ms =
            [model("a", 1.0, 0.1, 0.01), model("b", 1.2, 0.1, 0.01), model("c", 1.5, 0.1, 0.01)];
        let b = compute_bound(&ms, NominalChoice::Auto).unwrap();
        // Covers around a, b, c: 0.61, 0.41, 0.61 (+ the Δ of the farthest model): b wins.
        assert_eq!(b.nominal_index, 1);
        assert!((b.cover[0] - (0.3 + 0.11)).abs() < 1e-15, "{:?}", b.cover);
        assert_eq!(b.cover_set_by[0], 2);
        assert!((b.cover_variance_only[0] - 0.4).abs() < 1e-15);
        for m in &ms {
            for k in 0..2 {
                let need = (m.g[k] - b.nominal_response[k]).norm() + m.delta_n[k] + m.bias[k];
                assert!(need <= b.cover[k]);
            }
        }
        assert_eq!(b.disturbance_spectrum_max, vec![1.5, 1.0]);
        assert_eq!(b.actuator_gain_max[0], 3.0);
    }

    #[test]
    fn refuses_mixed_sample_times_and_axes() {
        let mut m2 = model("b", 1.2, 0.1, 0.0);
        m2.dt = 0.01;
        let e = compute_bound(&[model("a", 1.0, 0.1, 0.0), m2], NominalChoice::Auto).unwrap_err();
        assert!(matches!(e, BoundError::SampleTime { .. }), "{e}");
        let mut m2 = model("b", 1.2, 0.1, 0.0);
        m2.axis = Some("y".into());
        let e = compute_bound(&[model("a", 1.0, 0.1, 0.0), m2], NominalChoice::Auto).unwrap_err();
        assert!(matches!(e, BoundError::Axis { .. }), "{e}");
        assert!(matches!(compute_bound(&[], NominalChoice::Auto), Err(BoundError::NoModels)));
    }
}
