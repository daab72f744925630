//! The `controller` artifact (pipeline.md): a discrete `statespace` with inputs `[r, a_m]`
//! and output `u` (`u = Cpf r − Cfb a_m`, the state space of `[Cpf, −Cfb]`), or with the CSV
//! columns it reads as its inputs (`["r_x", "x_m", "enc_r_x", "enc_l_x"]`: a
//! multi-measurement law `u = Cpf r − Σ_k Cfb_k y_k`), plus the axis,
//! the closed-loop γ achieved with it, the iteration (and the one it was kept from, when an
//! iteration kept the previous controller) and an optional reduction record.
//!
//! `reduce` writes it, `simulate --controller` and `evaluate` run it. Reading checks the
//! envelope, the matrices (field paths in errors), that the system is discrete, that it has
//! 1 output and 2 inputs `[r, a_m]` (or unnamed), or inputs named by distinct CSV columns among
//! which the axis' `r_<axis>` and `<axis>_m`; whether its sample time fits the first loop is
//! checked where
//! the plant is known (`control::second_loop`), whose errors are given their field here.

use crate::control::second_loop::{ControllerPart, SecondLoopError};
use crate::control::Axis;
use crate::error::{Error, InputError, Result};
use crate::io::artifact::{read_artifact, write_json_atomic, Provenance};
use crate::io::statespace::{
    matrix_to_rows, statespace_from_parts, WireMatrix, STATESPACE_VERSIONS,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema versions of `controller` this build reads.
pub const CONTROLLER_VERSIONS: &[u32] = STATESPACE_VERSIONS;

/// What `reduce` records about the reduction: the same object as a reduced `statespace`'s.
pub use crate::io::statespace::ReductionWire;

/// The `controller` artifact as it is in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerWire {
    /// Always `"controller"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// Sample time (s); a controller is discrete, so `null` is refused on reading.
    pub dt: Option<f64>,
    /// State matrix rows.
    #[serde(rename = "A")]
    pub a: WireMatrix,
    /// Input matrix rows (columns: r, a_m).
    #[serde(rename = "B")]
    pub b: WireMatrix,
    /// Output matrix rows (one row: u).
    #[serde(rename = "C")]
    pub c: WireMatrix,
    /// Feed-through rows (`[[Cpf(∞), −Cfb(∞)]]`).
    #[serde(rename = "D")]
    pub d: WireMatrix,
    /// Input names: `["r", "a_m"]` for the camera-only law, else the CSV columns read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Output names, `["u"]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// `"x"` or `"y"`.
    pub axis: String,
    /// The closed-loop γ of this (reduced) controller: ‖Fl(P, K)‖∞ with the generalized plant
    /// of the design it was delivered for (for a kept controller, this iteration's plant and
    /// weights). Not the design's γ_opt, nor its γ delivered (`design.json`).
    pub gamma: f64,
    /// The iteration of the identification/design loop that produced it (1, 2, …).
    pub iteration: u32,
    /// Set when the iteration kept the previous controller unchanged (its new design was
    /// predicted to track worse): the iteration it was kept from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kept_from_iteration: Option<u32>,
    /// The motor encoder's weight α in the measurement of the first loop it was designed
    /// around (`first_loop.<axis>.encoder_weight` of that plant file; `reduce --first-loop`
    /// records it). `simulate`, `evaluate`, `robustness` and `export` run the axis' first
    /// loop with it, whatever the plant file given them says (with a warning where it
    /// differs): the second loop is a design for that first loop. Absent: the plant's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_loop_encoder_weight: Option<f64>,
    /// The reduction, when the controller was reduced.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reduction: Option<ReductionWire>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings recorded by the stage that wrote it.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// The first loop a controller was designed around: its axis and the motor encoder's weight
/// (`first_loop_encoder_weight`), with the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignedFirstLoop {
    /// The controller file.
    pub path: std::path::PathBuf,
    /// Its axis.
    pub axis: Axis,
    /// The weight α of the motor encoder in that first loop's measurement.
    pub encoder_weight: f64,
}

impl DesignedFirstLoop {
    /// The first loop the controller read from `path` records, if it records one.
    pub fn of(path: &Path, axis: Axis, wire: &ControllerWire) -> Option<Self> {
        wire.first_loop_encoder_weight.map(|encoder_weight| DesignedFirstLoop {
            path: path.to_path_buf(),
            axis,
            encoder_weight,
        })
    }
}

/// Runs each axis' first loop as its controller was designed (see
/// [`ControllerWire::first_loop_encoder_weight`]): sets the plant's
/// `first_loop.<axis>.encoder_weight`, and says so where that changes the plant's (the
/// warnings returned, for the artifact).
///
/// # Errors
/// A controller designed around a blended first loop on a plant whose encoders are off.
pub fn apply_first_loops(
    plant: &mut crate::sim::plant::Plant,
    loops: &[DesignedFirstLoop],
) -> Result<Vec<String>> {
    let mut warnings = Vec::new();
    for l in loops {
        let enabled = plant.encoders.enabled;
        let pd = match l.axis {
            Axis::X => &mut plant.first_loop.x,
            Axis::Y => &mut plant.first_loop.y,
        };
        if pd.encoder_weight == l.encoder_weight {
            continue;
        }
        if l.encoder_weight != 0.0 && !enabled {
            return Err(InputError::new(format!(
                "designed around a {} first loop that blends the motor encoder in at weight {}, \
                 but the plant's encoders are off (.encoders.enabled)",
                l.axis.label(),
                l.encoder_weight
            ))
            .field(".first_loop_encoder_weight")
            .in_file(&l.path)
            .hint("switch the plant's encoders on, or design for the camera alone")
            .into());
        }
        warnings.push(format!(
            "{}: the {} first loop runs with the motor encoder at weight {} in its measurement, \
             the first loop the controller was designed around (.first_loop_encoder_weight), \
             instead of the plant file's {}",
            l.path.display(),
            l.axis.label(),
            l.encoder_weight,
            pd.encoder_weight
        ));
        pd.encoder_weight = l.encoder_weight;
    }
    Ok(warnings)
}

/// The input names of a camera-only controller as xytable writes them.
pub const GENERIC_INPUTS: [&str; 2] = ["r", "a_m"];

/// The domain controller (the controller room's).
pub use crate::control::Controller;

impl SecondLoopError {
    /// The artifact field the error is about (`.dt`, `.D`, `.inputs`).
    pub fn field(&self) -> &'static str {
        match self.part() {
            ControllerPart::SampleTime => ".dt",
            ControllerPart::Shape => ".D",
            ControllerPart::Inputs => ".inputs",
        }
    }
}

impl ControllerWire {
    /// The wire form of a controller.
    pub fn from_controller(
        k: &Controller,
        reduction: Option<ReductionWire>,
        provenance: Option<Provenance>,
        warnings: Vec<String>,
    ) -> Self {
        ControllerWire {
            kind: "controller".to_string(),
            schema_version: 1,
            dt: k.sys.time.dt(),
            a: matrix_to_rows(&k.sys.a),
            b: matrix_to_rows(&k.sys.b),
            c: matrix_to_rows(&k.sys.c),
            d: matrix_to_rows(&k.sys.d),
            inputs: Some(if k.is_camera_only() {
                GENERIC_INPUTS.iter().map(|s| s.to_string()).collect()
            } else {
                k.inputs.clone()
            }),
            outputs: Some(vec!["u".into()]),
            axis: k.axis.label().to_string(),
            gamma: k.gamma,
            iteration: k.iteration,
            kept_from_iteration: None,
            first_loop_encoder_weight: None,
            reduction,
            provenance,
            warnings,
        }
    }

    /// The domain controller, checking discreteness, shape, axis and γ.
    pub fn to_controller(&self) -> Result<Controller, InputError> {
        if self.dt.is_none() {
            return Err(InputError::new(
                "expected the controller's sample time in seconds, found null (continuous time)",
            )
            .field(".dt")
            .hint("discretise it first at the first loop's sample time (the c2d subcommand)"));
        }
        let sys = statespace_from_parts(self.dt, &self.a, &self.b, &self.c, &self.d)?;
        let generic = match &self.inputs {
            None => true,
            Some(n) => n.iter().map(String::as_str).eq(GENERIC_INPUTS),
        };
        if sys.noutputs() != 1 || sys.ninputs() < 2 || (generic && sys.ninputs() != 2) {
            return Err(InputError::new(format!(
                "expected 1 × 2 (output u; inputs r, a_m), or 1 × m with the m inputs named by \
                 the CSV columns they read, found {} × {}",
                sys.noutputs(),
                sys.ninputs()
            ))
            .field(".D"));
        }
        for (field, names, count) in
            [("inputs", &self.inputs, sys.ninputs()), ("outputs", &self.outputs, 1usize)]
        {
            if let Some(n) = names {
                if n.len() != count {
                    return Err(InputError::new(format!(
                        "expected {count} names, found {}",
                        n.len()
                    ))
                    .field(format!(".{field}")));
                }
            }
        }
        let axis = Axis::from_label(&self.axis).ok_or_else(|| {
            InputError::new(format!("expected \"x\" or \"y\", found \"{}\"", self.axis))
                .field(".axis")
        })?;
        if let Some(a) = self.first_loop_encoder_weight {
            if !(a.is_finite() && (0.0..=1.0).contains(&a)) {
                return Err(InputError::new(format!("expected a weight in [0, 1], found {a}"))
                    .field(".first_loop_encoder_weight"));
            }
        }
        if !(self.gamma.is_finite() && self.gamma > 0.0) {
            return Err(InputError::new(format!("expected a positive γ, found {}", self.gamma))
                .field(".gamma"));
        }
        let inputs = match &self.inputs {
            Some(names) if !generic => named_inputs(names, axis)?,
            _ => axis.law_columns().to_vec(),
        };
        Ok(Controller { sys, axis, gamma: self.gamma, iteration: self.iteration, inputs })
    }
}

/// The CSV columns of a multi-measurement controller's inputs: each named once, the axis'
/// reference and measured position among them.
fn named_inputs(names: &[String], axis: Axis) -> Result<Vec<String>, InputError> {
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(
                InputError::new(format!("column {n} is named twice in {names:?}")).field(".inputs")
            );
        }
    }
    for needed in axis.law_columns() {
        if !names.contains(&needed) {
            return Err(InputError::new(format!(
                "a controller of the {} axis reads {needed}, found inputs {names:?}",
                axis.label()
            ))
            .field(".inputs")
            .hint(
                "name the inputs by the CSV columns they read, [r, a_m] for the camera-only law",
            ));
        }
    }
    Ok(names.to_vec())
}

/// Reads a `controller` artifact; returns the controller, the wire value and the bytes.
pub fn read_controller(path: &Path) -> Result<(Controller, ControllerWire, Vec<u8>)> {
    let (wire, bytes): (ControllerWire, _) =
        read_artifact(path, "controller", CONTROLLER_VERSIONS)?;
    let k = wire.to_controller().map_err(|e| Error::from(e.in_file(path)))?;
    Ok((k, wire, bytes))
}

/// Writes a `controller` artifact atomically.
pub fn write_controller(path: &Path, wire: &ControllerWire) -> Result<()> {
    write_json_atomic(path, wire)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::artifact::{from_value_with_path, parse_artifact_value};

    fn parse(text: &str) -> Result<Controller, InputError> {
        let v = parse_artifact_value(text.as_bytes(), "controller", CONTROLLER_VERSIONS)?;
        let w: ControllerWire = from_value_with_path(v)?;
        w.to_controller()
    }

    const OK: &str = r#"{"kind":"controller","schema_version":1,"dt":0.01,"A":[[0.5]],"B":[[1,-1]],"C":[[1]],"D":[[2,-0.1]],"axis":"x","gamma":1.05,"iteration":1}"#;

    #[test]
    fn reads_and_round_trips() {
        let k = parse(OK).unwrap();
        assert_eq!((k.axis, k.iteration, k.sys.nstates()), (Axis::X, 1, 1));
        let w = ControllerWire::from_controller(&k, None, None, vec![]);
        let back: ControllerWire =
            serde_json::from_value(serde_json::to_value(&w).unwrap()).unwrap();
        assert_eq!(back.to_controller().unwrap(), k);
    }

    #[test]
    fn inputs_named_by_columns_make_a_multi_measurement_controller() {
        let four = OK
            .replace(r#""B":[[1,-1]]"#, r#""B":[[1,-1,0.5,-0.5]]"#)
            .replace(r#""D":[[2,-0.1]]"#, r#""D":[[2,-0.1,0,0.2]]"#)
            .replace(r#""axis""#, r#""inputs":["r_x","x_m","enc_r_x","enc_l_x"],"axis""#);
        let k = parse(&four).unwrap();
        assert_eq!(k.inputs, ["r_x", "x_m", "enc_r_x", "enc_l_x"]);
        assert!(!k.is_camera_only());
        assert_eq!(k.sys.ninputs(), 4);
        // Written back with its columns; a camera-only one with [r, a_m], as before.
        let w = ControllerWire::from_controller(&k, None, None, vec![]);
        assert_eq!(w.inputs.as_deref(), Some(&k.inputs[..]));
        assert_eq!(w.to_controller().unwrap(), k);
        let camera = parse(OK).unwrap();
        assert!(camera.is_camera_only());
        let w = ControllerWire::from_controller(&camera, None, None, vec![]);
        assert_eq!(w.inputs, Some(vec!["r".to_string(), "a_m".to_string()]));
        // Refused: four inputs unnamed or named generically, the position missing, a
        // column twice, fewer names than inputs.
        for (text, needle) in [
            (four.replace(r#""inputs":["r_x","x_m","enc_r_x","enc_l_x"],"#, ""), "1 × 2"),
            (
                four.replace(r#"["r_x","x_m","enc_r_x","enc_l_x"]"#, r#"["r","a_m","c","d"]"#),
                "reads r_x",
            ),
            (four.replace(r#""x_m","enc_r_x""#, r#""enc_y","enc_r_x""#), "reads x_m"),
            (four.replace(r#""enc_l_x"]"#, r#""enc_r_x"]"#), "named twice"),
            (four.replace(r#","enc_l_x"]"#, "]"), "expected 4 names"),
        ] {
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
        }
    }

    #[test]
    fn refuses_wrong_shape_time_and_axis() {
        let e = parse(
            &OK.replace(r#""B":[[1,-1]]"#, r#""B":[[1]]"#)
                .replace(r#""D":[[2,-0.1]]"#, r#""D":[[2]]"#),
        )
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".D"), "{e}");
        let e = parse(&OK.replace(r#""dt":0.01"#, r#""dt":null"#)).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".dt"), "{e}");
        let e = parse(&OK.replace(r#""axis":"x""#, r#""axis":"z""#)).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".axis"), "{e}");
    }
}
