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

use crate::error::{Error, InputError, Result};
use crate::ident::bound::Bound;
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
        }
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
        self.nominal.to_statespace().map_err(|mut e| {
            e.field = Some(format!(".nominal{}", e.field.unwrap_or_default()));
            e
        })
    }
}

/// Reads a `bound` artifact; returns the wire value, the nominal model and the file's bytes.
pub fn read_bound(path: &Path) -> Result<(BoundWire, StateSpace, Vec<u8>)> {
    let (wire, bytes): (BoundWire, _) = read_artifact(path, "bound", BOUND_VERSIONS)?;
    let sys = wire.nominal_statespace().map_err(|e| Error::from(e.in_file(path)))?;
    Ok((wire, sys, bytes))
}
