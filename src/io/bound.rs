//! The `bound` artifact (what `bound` writes, pipeline.md and the BRIEF's contract): the
//! nominal model, the cover ΔG,max with and without the bias parts, the per-frequency maxima of
//! the disturbance spectra and of |TF_u|, and which experiment sets each.
//!
//! ```json
//! {"kind": "bound", "schema_version": 1, "axis": "x", "dt": 0.02,
//!  "omega_rad_s": [...], "nominal": {"kind": "statespace", ...}, "nominal_file": "m04.json",
//!  "cover": [...], "cover_variance_only": [...], "disturbance_spectrum_max": [...],
//!  "actuator_gain_max": [...], "models": ["m01.json", ...], ...}
//! ```
//!
//! With models of several outputs of one record (`identify --output-column
//! x_m,enc_r_x,enc_l_x`), two more fields, absent for single-output models (whose artifacts
//! are unchanged): `nominal_channels`, the nominal model file's common-pole model with a row
//! per output (`outputs.low_order`, inputs and outputs named), and `channels`, per output
//! column the cover with and without the bias parts around the nominal's response on that
//! channel, and which experiment sets each (channel 0 repeats the top level, which is the
//! first output's). Each measurement has its own model error: the column ΔG = [ΔG_1 … ΔG_p]ᵀ
//! bounds the additive errors of all of them, and a controller that reads every channel is
//! robustly stable if `Σ_k |M_k(jω)| ΔG_k(ω) < 1`, M_k the transfer from an error entering
//! measurement k to u — exact for independent complex per-channel errors, whose phases can
//! be aligned (see [`crate::ident::bound`]).
//!
//! ```json
//! {..., "nominal_channels": {"kind": "statespace", ..., "outputs": ["x_m", "enc_r_x", "enc_l_x"]},
//!  "channels": [{"column": "x_m", "nominal_response": {"re": [...], "im": [...]},
//!                "cover": [...], "cover_variance_only": [...], "cover_set_by": [...],
//!                "cover_variance_only_set_by": [...]}, ...]}
//! ```

use crate::error::{Error, InputError, Result};
use crate::ident::bound::{Bound, ChannelBound, ChannelCover};
use crate::io::artifact::{read_artifact, Provenance};
use crate::io::model::ComplexWire;
use crate::io::statespace::StateSpaceWire;
use crate::lti::StateSpace;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema versions of `bound` this build reads.
pub const BOUND_VERSIONS: &[u32] = &[1];

/// The `bound` artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundWire {
    /// Always `"bound"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// `"x"`, `"y"`, or null when the models do not say.
    pub axis: Option<String>,
    /// The models' sample time, s.
    pub dt: f64,
    /// The grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// The nominal low-order model (discrete).
    pub nominal: StateSpaceWire,
    /// The model file it came from.
    pub nominal_file: String,
    /// How it was chosen: `"auto"` or `"given"`.
    pub nominal_choice: String,
    /// The auto criterion.
    pub nominal_criterion: String,
    /// The criterion's value for each model (same order as `models`).
    pub nominal_scores: Vec<f64>,
    /// The nominal model's response on the grid.
    pub nominal_response: ComplexWire,
    /// ΔG,max(ω) = max_i(|Ĝ_i − Ĝ_nom| + Δn_i + |Ĝn_i − Ĝl_i|).
    pub cover: Vec<f64>,
    /// ΔG,max(ω) = max_i(|Ĝ_i − Ĝ_nom| + Δn_i).
    pub cover_variance_only: Vec<f64>,
    /// Index into `models` of the experiment setting `cover` at each frequency.
    pub cover_set_by: Vec<usize>,
    /// Index into `models` of the experiment setting `cover_variance_only`.
    pub cover_variance_only_set_by: Vec<usize>,
    /// max_i Φv,i (discrete normalisation, as in the models).
    pub disturbance_spectrum_max: Vec<f64>,
    /// Index of the experiment setting it.
    pub disturbance_set_by: Vec<usize>,
    /// max_i |TF_u,i| (empty when no model has an actuator model).
    pub actuator_gain_max: Vec<f64>,
    /// Index of the experiment setting it.
    pub actuator_set_by: Vec<usize>,
    /// The model files, as given.
    pub models: Vec<String>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// With models of several outputs: the nominal model file's common-pole model, a row per
    /// output column (`outputs.low_order`). Absent for single-output models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_channels: Option<StateSpaceWire>,
    /// With models of several outputs: the cover per output column, the first output first.
    /// Absent for single-output models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<Vec<ChannelCoverWire>>,
}

/// The cover of one output channel on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelCoverWire {
    /// The output column.
    pub column: String,
    /// The nominal model's response on this channel, on the grid.
    pub nominal_response: ComplexWire,
    /// ΔG_k(ω) = max_i(|Ĝ_i,k − Ĝ_nom,k| + Δn_i,k + |Ĝn_i,k − Ĝl_i,k|).
    pub cover: Vec<f64>,
    /// ΔG_k(ω) = max_i(|Ĝ_i,k − Ĝ_nom,k| + Δn_i,k).
    pub cover_variance_only: Vec<f64>,
    /// Index into `models` of the experiment setting `cover` at each frequency.
    pub cover_set_by: Vec<usize>,
    /// Index into `models` of the experiment setting `cover_variance_only`.
    pub cover_variance_only_set_by: Vec<usize>,
}

impl From<&ChannelCover> for ChannelCoverWire {
    fn from(c: &ChannelCover) -> Self {
        ChannelCoverWire {
            column: c.column.clone(),
            nominal_response: ComplexWire::from_values(&c.nominal_response),
            cover: c.cover.clone(),
            cover_variance_only: c.cover_variance_only.clone(),
            cover_set_by: c.cover_set_by.clone(),
            cover_variance_only_set_by: c.cover_variance_only_set_by.clone(),
        }
    }
}

impl ChannelCoverWire {
    /// The domain cover, checking that every list fits a grid of `n` frequencies; `at` is
    /// the field path of this channel.
    fn to_cover(&self, n: usize, at: &str) -> Result<ChannelCover, InputError> {
        let nominal_response =
            self.nominal_response.to_values(&format!("{at}.nominal_response"))?;
        for (field, len) in [
            ("nominal_response", nominal_response.len()),
            ("cover", self.cover.len()),
            ("cover_variance_only", self.cover_variance_only.len()),
            ("cover_set_by", self.cover_set_by.len()),
            ("cover_variance_only_set_by", self.cover_variance_only_set_by.len()),
        ] {
            if len != n {
                return Err(InputError::new(format!("{len} values for {n} grid frequencies"))
                    .field(format!("{at}.{field}")));
            }
        }
        Ok(ChannelCover {
            column: self.column.clone(),
            nominal_response,
            cover: self.cover.clone(),
            cover_variance_only: self.cover_variance_only.clone(),
            cover_set_by: self.cover_set_by.clone(),
            cover_variance_only_set_by: self.cover_variance_only_set_by.clone(),
        })
    }
}

impl BoundWire {
    /// The artifact for a computed bound.
    pub fn from_bound(
        b: &Bound,
        auto: bool,
        provenance: Option<Provenance>,
        warnings: Vec<String>,
    ) -> Self {
        BoundWire {
            kind: "bound".into(),
            schema_version: 1,
            axis: b.axis.clone(),
            dt: b.dt,
            omega_rad_s: b.omega_rad_s.clone(),
            nominal: StateSpaceWire::from_statespace(&b.nominal, None, vec![]),
            nominal_file: b.nominal_file.clone(),
            nominal_choice: if auto { "auto" } else { "given" }.into(),
            nominal_criterion: crate::ident::bound::AUTO_CRITERION.into(),
            nominal_scores: b.nominal_scores.clone(),
            nominal_response: ComplexWire::from_values(&b.nominal_response),
            cover: b.cover.clone(),
            cover_variance_only: b.cover_variance_only.clone(),
            cover_set_by: b.cover_set_by.clone(),
            cover_variance_only_set_by: b.cover_variance_only_set_by.clone(),
            disturbance_spectrum_max: b.disturbance_spectrum_max.clone(),
            disturbance_set_by: b.disturbance_set_by.clone(),
            actuator_gain_max: b.actuator_gain_max.clone(),
            actuator_set_by: b.actuator_set_by.clone(),
            models: b.models.clone(),
            provenance,
            warnings,
            nominal_channels: b.channels.as_ref().map(|c| {
                let mut w = StateSpaceWire::from_statespace(&c.nominal, None, vec![]);
                w.inputs = Some(vec![c.input.clone()]);
                w.outputs = Some(c.covers.iter().map(|k| k.column.clone()).collect());
                w
            }),
            channels: b.channels.as_ref().map(|c| c.covers.iter().map(Into::into).collect()),
        }
    }

    /// The cover per output channel, checked (every list fits the grid, the common-pole
    /// model parses with a row per channel, named as the channels); `None` for a bound of
    /// single-output models.
    pub fn channel_bound(&self) -> Result<Option<ChannelBound>, InputError> {
        let (nominal, channels) = match (&self.nominal_channels, &self.channels) {
            (None, None) => return Ok(None),
            (Some(s), Some(c)) => (s, c),
            (Some(_), None) => {
                return Err(InputError::new("nominal_channels without channels").field(".channels"))
            }
            (None, Some(_)) => {
                return Err(
                    InputError::new("channels without nominal_channels").field(".nominal_channels")
                )
            }
        };
        let sys = nominal.to_statespace().map_err(|mut e| {
            e.field = Some(format!(".nominal_channels{}", e.field.unwrap_or_default()));
            e
        })?;
        let columns: Vec<&String> = channels.iter().map(|c| &c.column).collect();
        if sys.noutputs() != channels.len() || sys.ninputs() != 1 {
            return Err(InputError::new(format!(
                "{} inputs and {} outputs for 1 input and the {} channels",
                sys.ninputs(),
                sys.noutputs(),
                channels.len()
            ))
            .field(".nominal_channels"));
        }
        if let Some(names) = &nominal.outputs {
            if names.iter().ne(columns.iter().copied()) {
                return Err(InputError::new(format!(
                    "outputs {names:?} differ from the channels' columns {columns:?}"
                ))
                .field(".nominal_channels.outputs"));
            }
        }
        let n = self.omega_rad_s.len();
        let covers = channels
            .iter()
            .enumerate()
            .map(|(k, c)| c.to_cover(n, &format!(".channels[{k}]")))
            .collect::<Result<Vec<_>, _>>()?;
        let input = nominal.inputs.as_ref().and_then(|i| i.first()).cloned().unwrap_or_default();
        Ok(Some(ChannelBound { input, nominal: sys, covers }))
    }

    /// The nominal model, checked; and that every per-frequency list fits the grid.
    pub fn nominal_statespace(&self) -> Result<StateSpace, InputError> {
        let n = self.omega_rad_s.len();
        for (field, len) in [
            ("cover", self.cover.len()),
            ("cover_variance_only", self.cover_variance_only.len()),
            ("disturbance_spectrum_max", self.disturbance_spectrum_max.len()),
        ] {
            if len != n {
                return Err(InputError::new(format!("{len} values for {n} grid frequencies"))
                    .field(format!(".{field}")));
            }
        }
        if !self.actuator_gain_max.is_empty() && self.actuator_gain_max.len() != n {
            return Err(InputError::new(format!(
                "{} values for {n} grid frequencies",
                self.actuator_gain_max.len()
            ))
            .field(".actuator_gain_max"));
        }
        self.channel_bound()?;
        self.nominal.to_statespace().map_err(|mut e| {
            e.field = Some(format!(".nominal{}", e.field.unwrap_or_default()));
            e
        })
    }
}

/// Reads a `bound` artifact; returns the wire value, the nominal model and the file's bytes.
/// The per-channel covers, when present, are checked too: [`BoundWire::channel_bound`] gives
/// them back.
pub fn read_bound(path: &Path) -> Result<(BoundWire, StateSpace, Vec<u8>)> {
    let (wire, bytes): (BoundWire, _) = read_artifact(path, "bound", BOUND_VERSIONS)?;
    let sys = wire.nominal_statespace().map_err(|e| Error::from(e.in_file(path)))?;
    Ok((wire, sys, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::bound::{
        compute_bound, BoundChannel, BoundModel, BoundOutputs, NominalChoice,
    };
    use crate::io::artifact::parse_artifact;
    use crate::linalg::Mat;
    use crate::lti::TimeBase;
    use nalgebra::Complex;

    fn model(name: &str, g: f64, outputs: bool) -> BoundModel {
        let dt = TimeBase::Discrete { dt: 0.02 };
        let row = |r: usize| g * (1.0 + r as f64);
        BoundModel {
            name: name.into(),
            axis: Some("x".into()),
            dt: 0.02,
            omega_rad_s: vec![1.0, 10.0, 100.0],
            g: vec![Complex::new(g, 0.1); 3],
            delta_n: vec![0.1, 0.2, 0.3],
            bias: vec![0.01; 3],
            phi_v: vec![1.0; 3],
            actuator_gain: None,
            low_order: StateSpace::gain(Mat::from_element(1, 1, g), dt).unwrap(),
            output: "x_m".into(),
            outputs: outputs.then(|| BoundOutputs {
                columns: vec!["x_m".into(), "enc_r_x".into()],
                input: "u_x".into(),
                low_order: StateSpace::gain(Mat::from_fn(2, 1, |r, _| row(r)), dt).unwrap(),
                further: vec![BoundChannel {
                    g: vec![Complex::new(row(1), -0.2); 3],
                    delta_n: vec![0.05; 3],
                    bias: vec![0.02, 0.0, 0.1],
                }],
            }),
        }
    }

    fn round_trip(b: &Bound) -> (String, BoundWire) {
        let wire = BoundWire::from_bound(b, true, None, vec![]);
        let text = serde_json::to_string(&wire).unwrap();
        let back: BoundWire = parse_artifact(text.as_bytes(), "bound", BOUND_VERSIONS).unwrap();
        assert_eq!(back, wire);
        back.nominal_statespace().unwrap();
        (text, back)
    }

    #[test]
    fn a_bound_with_channels_round_trips_through_the_reader() {
        let b = compute_bound(&[model("a", 1.0, true), model("b", 1.3, true)], NominalChoice::Auto)
            .unwrap();
        let (text, back) = round_trip(&b);
        assert!(text.contains("\"channels\"") && text.contains("\"nominal_channels\""));
        assert_eq!(back.channel_bound().unwrap(), b.channels);
        let names = back.nominal_channels.as_ref().unwrap();
        assert_eq!(names.inputs, Some(vec!["u_x".to_string()]));
        assert_eq!(names.outputs, Some(vec!["x_m".to_string(), "enc_r_x".to_string()]));
        // A list that does not fit the grid is refused, naming the field.
        let mut bad = back.clone();
        bad.channels.as_mut().unwrap()[1].cover.pop();
        let e = bad.nominal_statespace().unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".channels[1].cover"), "{e}");
        let mut bad = back;
        bad.nominal_channels = None;
        assert!(bad.channel_bound().is_err());
    }

    #[test]
    fn a_bound_of_single_output_models_has_no_channel_fields() {
        let b =
            compute_bound(&[model("a", 1.0, false), model("b", 1.3, false)], NominalChoice::Auto)
                .unwrap();
        let (text, back) = round_trip(&b);
        assert!(!text.contains("channels"), "{text}");
        assert_eq!(back.channel_bound().unwrap(), None);
    }
}
