//! A simulated run on disk: the CSV time series (pipeline.md columns, the encoders' last) and its `run`
//! sidecar (`run.csv.json`: plant hash, experiment, seed, sample time, clip counts,
//! warnings).

use crate::error::Result;
use crate::io::artifact::{write_json_atomic, InputFile, Provenance};
use crate::io::outputs::Outputs;
use crate::io::timeseries::TimeSeries;
use crate::sim::experiment::{Experiment, RunResult};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Schema versions of `run` this build reads.
pub const RUN_VERSIONS: &[u32] = &[1];

/// The CSV column names, in file order (pipeline.md, "Time series"); the encoders'
/// columns ([`crate::sim::dynamics::ENCODER_COLUMNS`]) follow when the plant has them on.
pub const COLUMNS: [&str; 13] =
    ["t", "r_x", "u_x", "x_m", "F_x", "F_pd_x", "x_e", "r_y", "u_y", "y_m", "F_y", "F_pd_y", "y_e"];

/// The experiment as recorded in the sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentWire {
    /// The run name (`x-k4.6-yvar-ident`).
    pub name: String,
    /// The driven axis, `"x"` or `"y"`.
    pub axis: String,
    /// Spring number of Table 5.1, if given by number.
    pub spring: Option<usize>,
    /// Torsion stiffness (N/m).
    pub k_n_per_m: f64,
    /// `follow`, `var` or the fixed y (m) as text.
    pub y: String,
    /// `ident`, `ident-reversed`, `sine`, `sweep` or the reference file's name.
    pub signal: String,
    /// The seed.
    pub seed: u64,
    /// Duration (s).
    pub duration_s: f64,
}

/// Clip counts per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipCounts {
    /// Samples with |F_x| clipped.
    pub x: usize,
    /// Samples with |F_y| clipped.
    pub y: usize,
}

/// A second-loop controller used in the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerUse {
    /// Axis.
    pub axis: String,
    /// The file and its hash.
    pub file: InputFile,
    /// Whether anti-windup conditioning was active.
    pub conditioned: bool,
}

/// The `run` sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunWire {
    /// Always `"run"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// The CSV file's name (beside the sidecar).
    pub csv: String,
    /// The plant file and its SHA-256.
    pub plant: InputFile,
    /// The experiment.
    pub experiment: ExperimentWire,
    /// Sample time (s).
    pub dt: f64,
    /// Number of samples.
    pub samples: usize,
    /// Friction, quantisation and noise as simulated.
    pub friction: bool,
    /// Quantisation on.
    pub quantise: bool,
    /// Noise on.
    pub noise: bool,
    /// Integrator sub-steps per sample `[x, y]`.
    pub substeps: [usize; 2],
    /// Samples at which the force was clipped.
    pub clip_counts: ClipCounts,
    /// Second-loop controllers.
    pub controllers: Vec<ControllerUse>,
    /// RMS tracking error `r − a_m` per axis (m), for a quick look.
    pub rms_tracking_error_m: [f64; 2],
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings (clipping, conditioning, range).
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// The run's CSV table.
pub fn to_timeseries(run: &RunResult) -> TimeSeries {
    let mut columns = vec![
        run.t.clone(),
        run.x.r.clone(),
        run.x.u.clone(),
        run.x.m.clone(),
        run.x.f.clone(),
        run.x.f_pd.clone(),
        run.x.e.clone(),
        run.y.r.clone(),
        run.y.u.clone(),
        run.y.m.clone(),
        run.y.f.clone(),
        run.y.f_pd.clone(),
        run.y.e.clone(),
    ];
    let mut names: Vec<String> = COLUMNS.iter().map(|s| s.to_string()).collect();
    for enc in &run.encoders {
        names.push(enc.column.to_string());
        columns.push(enc.values.clone());
    }
    TimeSeries { names, columns }
}

/// What the sidecar needs besides the run.
#[derive(Debug, Clone)]
pub struct RunContext<'a> {
    /// The plant file and hash.
    pub plant: InputFile,
    /// Friction / quantisation / noise flags of the plant.
    pub flags: [bool; 3],
    /// Sample time (s).
    pub dt: f64,
    /// Controllers used.
    pub controllers: Vec<ControllerUse>,
    /// Provenance of the command.
    pub provenance: &'a Provenance,
}

/// The sidecar path for a CSV path: `run.csv` → `run.csv.json`.
pub fn sidecar_path(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Builds the sidecar of a run.
pub fn sidecar(csv: &Path, exp: &Experiment, run: &RunResult, ctx: &RunContext<'_>) -> RunWire {
    let mut provenance = ctx.provenance.clone();
    provenance.seed = Some(exp.seed);
    RunWire {
        kind: "run".into(),
        schema_version: 1,
        csv: csv.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        plant: ctx.plant.clone(),
        experiment: ExperimentWire {
            name: exp.name(),
            axis: exp.axis.label().into(),
            spring: exp.spring,
            k_n_per_m: exp.k_n_per_m,
            y: exp.y.label(),
            signal: exp.signal.label(),
            seed: exp.seed,
            duration_s: run.t.len() as f64 * ctx.dt,
        },
        dt: ctx.dt,
        samples: run.t.len(),
        friction: ctx.flags[0],
        quantise: ctx.flags[1],
        noise: ctx.flags[2],
        substeps: run.substeps,
        clip_counts: ClipCounts { x: run.clips[0], y: run.clips[1] },
        controllers: ctx.controllers.clone(),
        rms_tracking_error_m: [run.x.rms_tracking_error(), run.y.rms_tracking_error()],
        provenance: Some(provenance),
        warnings: run.warnings.clone(),
    }
}

/// Writes the CSV and its sidecar atomically (CSV first: a sidecar always has its data).
pub fn write_run(
    csv: &Path,
    exp: &Experiment,
    run: &RunResult,
    ctx: &RunContext<'_>,
) -> Result<()> {
    to_timeseries(run).write(csv)?;
    write_json_atomic(&sidecar_path(csv), &sidecar(csv, exp, run, ctx))
}

/// Stages the CSV and its sidecar in `out`, to be committed together.
pub fn stage_run(
    out: &mut Outputs,
    csv: &Path,
    exp: &Experiment,
    run: &RunResult,
    ctx: &RunContext<'_>,
) -> Result<()> {
    out.text(csv, to_timeseries(run).to_csv());
    out.json(&sidecar_path(csv), &sidecar(csv, exp, run, ctx))
}
