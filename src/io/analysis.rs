//! The `analysis` artifact that `xytable analyze` writes: poles, stability, H∞ norm and
//! peak frequency, H2 norm and Hankel singular values of one system.
//!
//! ```json
//! {"kind": "analysis", "schema_version": 1, "input": "sys.json", "dt": null,
//!  "nstates": 4, "ninputs": 1, "noutputs": 1,
//!  "poles": {"re": [...], "im": [...]}, "stable": true,
//!  "hinf_norm": 1.0006, "peak_frequency_rad_s": 0.5559, "peak_frequency": 0.5559,
//!  "h2_norm": 1.2,
//!  "hankel_singular_values": [...], "provenance": {...}, "warnings": []}
//! ```
//! A quantity that is infinite or undefined is `null` (`hinf_norm` and `h2_norm` of an
//! unstable system, `h2_norm` of a continuous system with D ≠ 0, `peak_frequency` when the
//! supremum is only approached as ω → ∞) and a warning says why. `peak_frequency` is the
//! older name of `peak_frequency_rad_s` (the same value), kept for readers of version 1.

use crate::error::{Error, Result};
use crate::io::artifact::Provenance;
use serde::{Deserialize, Serialize};

/// Schema versions of `analysis` this build reads and writes.
pub const ANALYSIS_VERSIONS: &[u32] = &[1];

/// Complex values as two lists (pipeline.md): `{"re": [...], "im": [...]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComplexList {
    /// Real parts.
    pub re: Vec<f64>,
    /// Imaginary parts.
    pub im: Vec<f64>,
}

/// The `analysis` artifact as it is in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisWire {
    /// Always `"analysis"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// The analysed file, as given on the command line.
    pub input: String,
    /// The kind of the analysed file (`statespace`, `controller`, `design`, `model`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_kind: Option<String>,
    /// Which system of the file was analysed (e.g. `the controller [Cpf, −Cfb]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub system: Option<String>,
    /// Sample time in seconds, `null` for continuous time.
    pub dt: Option<f64>,
    /// Number of states n.
    pub nstates: usize,
    /// Number of inputs m.
    pub ninputs: usize,
    /// Number of outputs p.
    pub noutputs: usize,
    /// Eigenvalues of A, least stable first (descending real part, or modulus for a
    /// discrete system; ties by descending imaginary part).
    pub poles: ComplexList,
    /// All poles in the open left half plane (continuous) or open unit disk (discrete).
    pub stable: bool,
    /// ‖G‖∞; `null` for an unstable system.
    pub hinf_norm: Option<f64>,
    /// Frequency (rad/s) where ‖G‖∞ is attained; `null` when unstable or at ω → ∞.
    pub peak_frequency_rad_s: Option<f64>,
    /// The same value under its first name (no unit in it), kept for version-1 readers.
    pub peak_frequency: Option<f64>,
    /// ‖G‖₂; `null` where it is infinite (unstable, or continuous with D ≠ 0).
    pub h2_norm: Option<f64>,
    /// Hankel singular values, descending (stable systems; `null` otherwise).
    pub hankel_singular_values: Option<Vec<f64>>,
    /// Where it came from.
    pub provenance: Provenance,
    /// Warnings of the analysis.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// Pretty JSON text with a final newline (what `analyze` prints without `-o`, and the same
/// bytes it writes with it).
pub fn to_json_text(wire: &AnalysisWire) -> Result<String> {
    let mut text = serde_json::to_string_pretty(wire)
        .map_err(|e| Error::numerical(e).context("analysis: cannot serialize"))?;
    text.push('\n');
    Ok(text)
}
