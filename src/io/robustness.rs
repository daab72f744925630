//! Wire types of the `robustness` artifact (`xytable robustness`): the samples of a
//! Monte-Carlo run over perturbed plants and their summary.

use crate::io::artifact::Provenance;
use serde::{Deserialize, Serialize};

/// One sample's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampleWire {
    /// Its index (0 … N−1).
    pub index: usize,
    /// The values drawn, by parameter name.
    pub values: serde_json::Map<String, serde_json::Value>,
    /// Stable on the simulator (every two-loop run) and linearised (every point).
    pub stable: bool,
    /// Two-loop runs that are not stable.
    pub unstable_runs: usize,
    /// First-loop-alone runs that are not stable (the machine's own loop).
    pub first_loop_unstable_runs: usize,
    /// Linearised points where the two-loop system is unstable.
    pub linear_failures: usize,
    /// The least damping ratio of the linearised two-loop poles.
    pub min_damping: f64,
    /// Whether the first loop alone is linearly stable at every point.
    pub first_loop_linear_stable: bool,
    /// The smallest improvement (first-loop / two-loop RMS of r − a_e) per axis and signal,
    /// e.g. `"x sine"`.
    pub min_improvement: serde_json::Map<String, serde_json::Value>,
    /// Why it failed, if it did (the simulator's breakdown, a diverged run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The summary over the samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustSummaryWire {
    /// Samples evaluated.
    pub samples: usize,
    /// Share of them stable (simulator and linearised).
    pub stable_share: f64,
    /// Of the samples whose first loop alone is linearly stable, the share stable.
    pub stable_share_first_loop_stable: f64,
    /// The smallest x sine improvement over the samples.
    pub worst_x_sine_improvement: Option<f64>,
    /// The sample with it.
    pub worst_sample: Option<usize>,
    /// Its values.
    pub worst_values: serde_json::Map<String, serde_json::Value>,
    /// Indices of the samples that are not stable.
    pub unstable_samples: Vec<usize>,
}

/// The `robustness` artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustnessWire {
    /// Always `"robustness"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// Samples in all (over every shard).
    pub samples_total: usize,
    /// The seed.
    pub seed: u64,
    /// The shards merged (`i/n` each), or this run's.
    pub shards: Vec<String>,
    /// SHA-256 of the plant, perturbations, campaign, controller and compensation files,
    /// so that shards of different set-ups are not merged.
    pub setup_sha256: String,
    /// The summary.
    pub summary: RobustSummaryWire,
    /// The samples, by index.
    pub samples: Vec<SampleWire>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}
