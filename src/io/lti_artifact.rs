//! Any artifact that holds one LTI system, for the commands that take a system whatever
//! stage wrote it (`analyze`, `c2d`, `d2c`): a `statespace`, a `generalized_plant` (its
//! whole system), a `controller` (the state space of `[Cpf, −Cfb]`), a `design` (its
//! controller) or a `model` (its low-order model). So a user needs no `jq` to take the
//! matrices out of a pipeline artifact.
//!
//! The file is read once; its `kind` chooses the wire type, which is then read as strictly
//! as its own reader does (unknown fields, schema versions, field paths in errors).

use crate::error::{Error, InputError, Result};
use crate::io::artifact::{
    parse_artifact, parse_json_strict, read_bytes_limited, MAX_ARTIFACT_BYTES,
};
use crate::io::controller::{ControllerWire, CONTROLLER_VERSIONS};
use crate::io::design::{DesignWire, DESIGN_VERSIONS};
use crate::io::model::{ModelWire, MODEL_VERSIONS};
use crate::io::statespace::{GeneralizedPlantWire, StateSpaceWire, STATESPACE_VERSIONS};
use crate::lti::StateSpace;
use std::path::Path;

/// The kinds [`read_lti`] takes, for messages and `--help`.
pub const LTI_KINDS: &str = "statespace, generalized_plant, controller, design (its controller) \
or model (its low-order model)";

/// One system read from an artifact of any kind that holds one.
#[derive(Debug, Clone)]
pub struct LtiArtifact {
    /// The system.
    pub sys: StateSpace,
    /// The artifact's kind.
    pub kind: String,
    /// Which system of the artifact it is, in words (e.g. `the controller [Cpf, −Cfb]`).
    pub what: &'static str,
    /// Input names, when the artifact gives them.
    pub inputs: Option<Vec<String>>,
    /// Output names, when the artifact gives them.
    pub outputs: Option<Vec<String>>,
    /// The file's bytes (for the provenance hash).
    pub bytes: Vec<u8>,
}

/// Reads the LTI system of an artifact of one of the [`LTI_KINDS`] (exit 2 naming the file,
/// the field and the kinds accepted otherwise).
pub fn read_lti(path: &Path) -> Result<LtiArtifact> {
    let bytes = read_bytes_limited(path, MAX_ARTIFACT_BYTES)?;
    let kind = peek_kind(&bytes).map_err(|e| Error::from(e.in_file(path)))?;
    let in_file = |e: InputError| Error::from(e.in_file(path));
    let (sys, what, inputs, outputs) = match kind.as_str() {
        "statespace" => {
            let w: StateSpaceWire =
                parse_artifact(&bytes, "statespace", STATESPACE_VERSIONS).map_err(in_file)?;
            (w.to_statespace().map_err(in_file)?, "the system", w.inputs, w.outputs)
        }
        "generalized_plant" => {
            let w: GeneralizedPlantWire =
                parse_artifact(&bytes, "generalized_plant", STATESPACE_VERSIONS)
                    .map_err(in_file)?;
            let p = w.to_plant().map_err(in_file)?;
            (p.sys, "the whole generalized plant", w.inputs, w.outputs)
        }
        "controller" => {
            let w: ControllerWire =
                parse_artifact(&bytes, "controller", CONTROLLER_VERSIONS).map_err(in_file)?;
            let k = w.to_controller().map_err(in_file)?;
            (k.sys, "the controller [Cpf, −Cfb]", w.inputs, w.outputs)
        }
        "design" => {
            let w: DesignWire =
                parse_artifact(&bytes, "design", DESIGN_VERSIONS).map_err(in_file)?;
            let k = w.controller_statespace().map_err(|e| e.in_file(path))?;
            (k, "the design's controller", w.controller.inputs, w.controller.outputs)
        }
        "model" => {
            let w: ModelWire = parse_artifact(&bytes, "model", MODEL_VERSIONS).map_err(in_file)?;
            let g = w.low_order.to_statespace().map_err(|e| in_file(e.field(".low_order")))?;
            let inputs = Some(vec![w.input.clone()]);
            let outputs = Some(vec![w.output.clone()]);
            (g, "the low-order model", inputs, outputs)
        }
        other => {
            return Err(in_file(
                InputError::new(format!(
                    "\"{other}\" holds no single LTI system: expected {LTI_KINDS}"
                ))
                .field(".kind"),
            ))
        }
    };
    Ok(LtiArtifact { sys, kind, what, inputs, outputs, bytes })
}

/// The `kind` of a JSON artifact, or an error naming `.kind` (the envelope's other checks
/// are the wire reader's).
fn peek_kind(bytes: &[u8]) -> Result<String, InputError> {
    let text =
        std::str::from_utf8(bytes).map_err(|e| InputError::new(format!("not UTF-8 text: {e}")))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(InputError::new(format!("empty file, expected a JSON artifact ({LTI_KINDS})")));
    }
    let value = parse_json_strict(text)?;
    match value.get("kind") {
        Some(serde_json::Value::String(k)) => Ok(k.clone()),
        None if value.is_object() => {
            Err(InputError::new(format!("missing, expected one of {LTI_KINDS}")).field(".kind"))
        }
        None => Err(InputError::new(format!("expected a JSON object (an artifact: {LTI_KINDS})"))),
        Some(other) => {
            Err(InputError::new(format!("expected one of {LTI_KINDS}, found {other}"))
                .field(".kind"))
        }
    }
}
