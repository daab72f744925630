//! Wire types of the `statespace` and `generalized_plant` kinds (pipeline.md) and their
//! conversion to and from [`StateSpace`].
//!
//! ```json
//! {"kind": "statespace", "schema_version": 1, "dt": null,
//!  "A": [[...]], "B": [[...]], "C": [[...]], "D": [[...]],
//!  "inputs": ["r", "y_m"], "outputs": ["u"]}
//! ```
//! `dt: null` is continuous time. With no states, `A` is `[]`, `B` is `[]` and `C` is a list
//! of empty rows; the input count is then taken from `D`.

use crate::error::{Error, InputError, Result};
use crate::io::artifact::{read_artifact, Provenance};
use crate::linalg::Mat;
use crate::lti::partitioned::GeneralizedPlant;
use crate::lti::{StateSpace, TimeBase};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema versions of `statespace` / `generalized_plant` this build reads.
pub const STATESPACE_VERSIONS: &[u32] = &[1];

/// A matrix on the wire: a list of rows.
pub type WireMatrix = Vec<Vec<f64>>;

/// The `statespace` artifact as it is in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateSpaceWire {
    /// Always `"statespace"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// Sample time in seconds, `null` for continuous time.
    pub dt: Option<f64>,
    /// State matrix rows.
    #[serde(rename = "A")]
    pub a: WireMatrix,
    /// Input matrix rows.
    #[serde(rename = "B")]
    pub b: WireMatrix,
    /// Output matrix rows.
    #[serde(rename = "C")]
    pub c: WireMatrix,
    /// Feed-through matrix rows.
    #[serde(rename = "D")]
    pub d: WireMatrix,
    /// Optional input names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Optional output names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// Present when the system was written by `xytable reduce`: what the reduction did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reduction: Option<ReductionWire>,
    /// Where it came from (optional on read: hand-written files have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings recorded by the stage that wrote it.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// The optional `reduction` object of a reduced system (`xytable reduce`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReductionWire {
    /// The method: `"truncation"` (balanced truncation) or `"spa"` (balanced singular
    /// perturbation approximation). Files written before the field existed were truncated.
    #[serde(default = "truncation_label")]
    pub method: String,
    /// The Gramians balanced: `"none"` (the system's own) or `"closed-loop"` (Enns'
    /// closed-loop weighted Gramians of a controller; `error_bound` is then not a bound).
    /// Files written before the field existed used `"none"`.
    #[serde(default = "no_weighting_label")]
    pub weighting: String,
    /// Hankel singular values of the stable part of the original system, descending (the
    /// weighted ones for `weighting = "closed-loop"`).
    pub hankel_singular_values: Vec<f64>,
    /// `2 Σ` of the discarded Hankel singular values, a bound on `‖G − G_r‖∞` (for
    /// `weighting = "none"`, either method).
    pub error_bound: f64,
    /// States of the original system.
    pub order_from: usize,
    /// States of the reduced system (unstable ones included).
    pub order: usize,
}

fn no_weighting_label() -> String {
    crate::reduce::Weighting::None.label().to_string()
}

fn truncation_label() -> String {
    crate::reduce::Method::Truncation.label().to_string()
}

impl ReductionWire {
    /// The wire form of what `reduce::balred` reports.
    pub fn from_reduction(red: &crate::reduce::Reduction) -> Self {
        ReductionWire {
            method: red.method.label().to_string(),
            weighting: red.weighting.label().to_string(),
            hankel_singular_values: red.hankel_singular_values.clone(),
            error_bound: red.error_bound,
            order_from: red.order_from,
            order: red.order,
        }
    }
}

/// The `generalized_plant` artifact: a `statespace` plus the partition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneralizedPlantWire {
    /// Always `"generalized_plant"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// Sample time in seconds, `null` for continuous time.
    pub dt: Option<f64>,
    /// State matrix rows.
    #[serde(rename = "A")]
    pub a: WireMatrix,
    /// Input matrix rows.
    #[serde(rename = "B")]
    pub b: WireMatrix,
    /// Output matrix rows.
    #[serde(rename = "C")]
    pub c: WireMatrix,
    /// Feed-through matrix rows.
    #[serde(rename = "D")]
    pub d: WireMatrix,
    /// Number of measured outputs (the last `nmeas` outputs).
    pub nmeas: usize,
    /// Number of control inputs (the last `ncon` inputs).
    pub ncon: usize,
    /// Optional input names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Optional output names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings recorded by the stage that wrote it.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// Most states of a system read from a file (every artifact's systems are read through
/// [`statespace_from_parts`]): the dense kernels cost O(n³) time and O(n²) memory, and the
/// pipeline's systems have a few dozen states.
pub const MAX_STATES: usize = 2000;

/// Converts wire rows to a matrix of `ncols` columns (used when `rows` is empty), checking
/// that every row has the same length. `what` is the field name for errors.
pub fn matrix_from_rows(
    what: &str,
    rows: &WireMatrix,
    ncols_if_empty: usize,
) -> Result<Mat, InputError> {
    if rows.is_empty() {
        return Ok(Mat::zeros(0, ncols_if_empty));
    }
    let ncols = rows[0].len();
    for (i, row) in rows.iter().enumerate() {
        if row.len() != ncols {
            return Err(InputError::new(format!(
                "row {i} has {} entries, row 0 has {ncols}: rows must have equal length",
                row.len()
            ))
            .field(format!(".{what}[{i}]")));
        }
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(InputError::new(format!("expected a finite number, found {v}"))
                    .field(format!(".{what}[{i}][{j}]")));
            }
        }
    }
    Ok(Mat::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
}

/// A matrix as wire rows.
pub fn matrix_to_rows(m: &Mat) -> WireMatrix {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

/// Builds the domain system from wire matrices and `dt`, naming fields in errors.
pub fn statespace_from_parts(
    dt: Option<f64>,
    a: &WireMatrix,
    b: &WireMatrix,
    c: &WireMatrix,
    d: &WireMatrix,
) -> Result<StateSpace, InputError> {
    let time = match dt {
        None => TimeBase::Continuous,
        Some(dt) if dt.is_finite() && dt > 0.0 => TimeBase::Discrete { dt },
        Some(dt) => {
            return Err(InputError::new(format!(
                "expected a positive sample time in seconds or null, found {dt}"
            ))
            .field(".dt"))
        }
    };
    let dm = matrix_from_rows("D", d, 0)?;
    let n = a.len();
    if n > MAX_STATES {
        return Err(InputError::new(format!(
            "{n} states, more than the {MAX_STATES} xytable takes: its kernels cost O(n³) \
             (analyze takes about 13 min and 0.7 GB at {MAX_STATES} states, a γ-iteration hours)"
        ))
        .field(".A")
        .hint("model the system with fewer states"));
    }
    let am = matrix_from_rows("A", a, 0)?;
    if am.ncols() != n {
        return Err(InputError::new(format!(
            "A must be square: {} rows of {} entries",
            am.nrows(),
            am.ncols()
        ))
        .field(".A"));
    }
    let bm = matrix_from_rows("B", b, dm.ncols())?;
    let cm = matrix_from_rows("C", c, n)?;
    // With no states, C is a list of empty rows; its row count must still match D.
    let cm = if n == 0 && cm.nrows() == 0 && dm.nrows() > 0 && c.is_empty() {
        Mat::zeros(dm.nrows(), 0)
    } else {
        cm
    };
    let check = |field: &str, m: &Mat, rows: usize, cols: usize| -> Result<(), InputError> {
        if m.shape() != (rows, cols) {
            return Err(InputError::new(format!(
                "expected {rows} × {cols} (from A: {n} states, D: {} outputs × {} inputs), found {} × {}",
                dm.nrows(),
                dm.ncols(),
                m.nrows(),
                m.ncols()
            ))
            .field(format!(".{field}")));
        }
        Ok(())
    };
    check("B", &bm, n, dm.ncols())?;
    check("C", &cm, dm.nrows(), n)?;
    StateSpace::new(am, bm, cm, dm, time).map_err(|e| InputError::new(e.to_string()))
}

impl StateSpaceWire {
    /// The wire form of a system, with optional names, provenance and warnings.
    pub fn from_statespace(
        sys: &StateSpace,
        provenance: Option<Provenance>,
        warnings: Vec<String>,
    ) -> Self {
        StateSpaceWire {
            kind: "statespace".to_string(),
            schema_version: 1,
            dt: sys.time.dt(),
            a: matrix_to_rows(&sys.a),
            b: matrix_to_rows(&sys.b),
            c: matrix_to_rows(&sys.c),
            d: matrix_to_rows(&sys.d),
            inputs: None,
            outputs: None,
            reduction: None,
            provenance,
            warnings,
        }
    }

    /// The domain system, with dimension and finiteness checks naming the field.
    pub fn to_statespace(&self) -> Result<StateSpace, InputError> {
        let sys = statespace_from_parts(self.dt, &self.a, &self.b, &self.c, &self.d)?;
        check_names("inputs", self.inputs.as_deref(), sys.ninputs())?;
        check_names("outputs", self.outputs.as_deref(), sys.noutputs())?;
        Ok(sys)
    }
}

fn check_names(field: &str, names: Option<&[String]>, count: usize) -> Result<(), InputError> {
    match names {
        Some(names) if names.len() != count => {
            Err(InputError::new(format!("{} names for {count} {field} of the system", names.len()))
                .field(format!(".{field}")))
        }
        _ => Ok(()),
    }
}

impl GeneralizedPlantWire {
    /// The domain plant, checking that the partition fits.
    pub fn to_plant(&self) -> Result<GeneralizedPlant, InputError> {
        let sys = statespace_from_parts(self.dt, &self.a, &self.b, &self.c, &self.d)?;
        check_names("inputs", self.inputs.as_deref(), sys.ninputs())?;
        check_names("outputs", self.outputs.as_deref(), sys.noutputs())?;
        if self.nmeas == 0 || self.nmeas >= sys.noutputs() {
            return Err(InputError::new(format!(
                "expected 1 ≤ nmeas < {} (the plant's outputs), found {}",
                sys.noutputs(),
                self.nmeas
            ))
            .field(".nmeas"));
        }
        if self.ncon == 0 || self.ncon >= sys.ninputs() {
            return Err(InputError::new(format!(
                "expected 1 ≤ ncon < {} (the plant's inputs), found {}",
                sys.ninputs(),
                self.ncon
            ))
            .field(".ncon"));
        }
        Ok(GeneralizedPlant { sys, nmeas: self.nmeas, ncon: self.ncon })
    }

    /// The wire form of a generalized plant.
    pub fn from_plant(
        p: &GeneralizedPlant,
        provenance: Option<Provenance>,
        warnings: Vec<String>,
    ) -> Self {
        GeneralizedPlantWire {
            kind: "generalized_plant".to_string(),
            schema_version: 1,
            dt: p.sys.time.dt(),
            a: matrix_to_rows(&p.sys.a),
            b: matrix_to_rows(&p.sys.b),
            c: matrix_to_rows(&p.sys.c),
            d: matrix_to_rows(&p.sys.d),
            nmeas: p.nmeas,
            ncon: p.ncon,
            inputs: None,
            outputs: None,
            provenance,
            warnings,
        }
    }
}

/// Reads a `statespace` artifact; returns the system, the wire value and the file's bytes.
pub fn read_statespace(path: &Path) -> Result<(StateSpace, StateSpaceWire, Vec<u8>)> {
    let (wire, bytes): (StateSpaceWire, _) =
        read_artifact(path, "statespace", STATESPACE_VERSIONS)?;
    let sys = wire.to_statespace().map_err(|e| Error::from(e.in_file(path)))?;
    Ok((sys, wire, bytes))
}

/// Reads a `generalized_plant` artifact.
pub fn read_generalized_plant(
    path: &Path,
) -> Result<(GeneralizedPlant, GeneralizedPlantWire, Vec<u8>)> {
    let (wire, bytes): (GeneralizedPlantWire, _) =
        read_artifact(path, "generalized_plant", STATESPACE_VERSIONS)?;
    let p = wire.to_plant().map_err(|e| Error::from(e.in_file(path)))?;
    Ok((p, wire, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::artifact::{from_value_with_path, parse_artifact_value};

    fn parse(text: &str) -> Result<StateSpace, InputError> {
        let v = parse_artifact_value(text.as_bytes(), "statespace", STATESPACE_VERSIONS)?;
        let w: StateSpaceWire = from_value_with_path(v)?;
        w.to_statespace()
    }

    #[test]
    fn reads_a_continuous_system_and_a_static_gain() {
        let s = parse(r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[-1]],"B":[[1]],"C":[[2]],"D":[[0]]}"#).unwrap();
        assert_eq!((s.nstates(), s.ninputs(), s.noutputs()), (1, 1, 1));
        let g = parse(r#"{"kind":"statespace","schema_version":1,"dt":0.01,"A":[],"B":[],"C":[[],[]],"D":[[1,2],[3,4]]}"#).unwrap();
        assert_eq!((g.nstates(), g.ninputs(), g.noutputs()), (0, 2, 2));
        assert_eq!(g.time, TimeBase::Discrete { dt: 0.01 });
    }

    #[test]
    fn errors_name_the_field() {
        let e = parse(r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[-1, 0]],"B":[[1]],"C":[[2]],"D":[[0]]}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".A"), "{e}");
        let e = parse(r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[-1]],"B":[[1]],"C":[[2]],"D":[[0]],"extra":1}"#).unwrap_err();
        assert!(e.message.contains("extra"), "{e}");
        let e = parse(r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[-1]],"B":[[1,2]],"C":[[2]],"D":[[0]]}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".B"), "{e}");
        let e = parse(r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[-1]],"B":[["x"]],"C":[[2]],"D":[[0]]}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".B[0][0]"), "{e}");
        let e = parse(r#"{"kind":"statespace","schema_version":1,"dt":-1,"A":[[-1]],"B":[[1]],"C":[[2]],"D":[[0]]}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".dt"), "{e}");
        let e = parse(
            r#"{"kind":"statespace","schema_version":1,"dt":null,"B":[[1]],"C":[[2]],"D":[[0]]}"#,
        )
        .unwrap_err();
        assert!(e.message.contains("`A`"), "{e}");
    }

    #[test]
    fn round_trips() {
        let s = parse(r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[-1,2],[0,-3]],"B":[[1],[0.5]],"C":[[2,1]],"D":[[0.25]]}"#).unwrap();
        let w = StateSpaceWire::from_statespace(&s, None, vec![]);
        assert_eq!(w.to_statespace().unwrap(), s);
    }
}
