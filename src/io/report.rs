//! What the pipeline report (`xytable report`, drawn by `plot::report`) reads of each `eval`
//! artifact.
//!
//! The report reads a *view* of each `eval` artifact (its summaries are `io::eval`'s own
//! types): kind and schema version are checked
//! strictly and the fields it shows are parsed with their paths in errors; fields it does not
//! show are ignored, so that the report keeps reading eval files when evaluate records more.

use crate::error::Result;
use crate::io::artifact::{from_value_with_path, parse_artifact_value, read_bytes};
use crate::io::eval::{AxisSummary, ControllerSummary};
use serde::Deserialize;
use std::path::Path;

/// What the report needs of one `eval` artifact.
#[derive(Debug, Clone, Deserialize)]
pub struct EvalView {
    /// The controllers evaluated.
    pub controllers: Vec<ControllerSummary>,
    /// Every two-loop run, linearised and robust check stable.
    pub all_stable: bool,
    /// Runs whose two-loop verdict is not stable.
    pub unstable_cases: Vec<String>,
    /// Identified models the controllers are not stable with.
    pub robust_failures: Vec<String>,
    /// Linearised cases that are not stable with the controllers.
    pub linear_failures: Vec<String>,
    /// Improvement per axis and signal.
    pub summary: Vec<AxisSummary>,
    /// The test cases (for the clip counts).
    pub cases: Vec<CaseView>,
}

/// One test case (only what the clip count needs).
#[derive(Debug, Clone, Deserialize)]
pub struct CaseView {
    /// The run's name.
    pub name: String,
    /// With the second loop(s).
    pub two_loop: Option<LoopView>,
}

/// The per-axis figures of one configuration (only the clip counts).
#[derive(Debug, Clone, Deserialize)]
pub struct LoopView {
    /// x axis.
    pub x: ClipView,
    /// y axis.
    pub y: ClipView,
}

/// Force clip count of one axis in one run.
#[derive(Debug, Clone, Deserialize)]
pub struct ClipView {
    /// Samples at the force limit during the test signal.
    pub clips: usize,
}

/// Reads the report's view of an `eval` artifact (exit 2 with file and field on bad input).
pub fn read_eval_view(path: &Path) -> Result<(EvalView, Vec<u8>)> {
    let bytes = read_bytes(path)?;
    let value = parse_artifact_value(&bytes, "eval", &[1]).map_err(|e| e.in_file(path))?;
    let view: EvalView = from_value_with_path(value).map_err(|e| e.in_file(path))?;
    Ok((view, bytes))
}
