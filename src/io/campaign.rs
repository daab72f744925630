//! The `campaign` artifact: a list of experiment grids for `xytable simulate --campaign`
//! (and `evaluate`), and reference series read from CSV.
//!
//! ```json
//! {"kind": "campaign", "schema_version": 1, "seed": 1,
//!  "blocks": [{"axis": "x", "springs": [1, 4, 7], "y": ["var", -0.25, 0.25],
//!              "signals": ["ident", "ident-reversed"]}],
//!  "controllers": ["K.json"]}
//! ```
//! Each block is the product springs × y × signals (× `references`, CSV files with a `t`
//! column and `r_x` and/or `r_y`). Paths are relative to the campaign file. Every entry is
//! checked before anything runs; errors name the campaign file and the field
//! (`.blocks[1].springs[2]`).

use crate::error::{Error, InputError, Result};
use crate::io::artifact::{read_artifact, InputFile, Provenance};
use crate::io::timeseries::TimeSeries;
use crate::sim::experiment::{Experiment, Signal, YSetting};
use crate::sim::{Axis, Plant};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest |r_x| of a reference file (m). The plant file gives no x travel; the thesis'
/// x references stay within ±0.3 m (its identification signal, section 5.1.1) and the sine
/// test has 0.2 m, so 1 m is beyond any experiment on the table, and a step of that size
/// asks the first loop for m·ω0²·1 m = 360 N, beyond the 246 N force limit.
pub const MAX_X_REFERENCE_M: f64 = 1.0;

/// Schema versions of `campaign` this build reads.
pub const CAMPAIGN_VERSIONS: &[u32] = &[1];

/// A y setting on the wire: `"follow"`, `"var"` or a number (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum YWire {
    /// A fixed position (m).
    Value(f64),
    /// `"follow"` or `"var"`.
    Label(String),
}

/// One grid of experiments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockWire {
    /// The driven axis, `"x"` (default) or `"y"`.
    #[serde(default = "default_axis")]
    pub axis: String,
    /// Spring numbers of Table 5.1.
    #[serde(default)]
    pub springs: Vec<usize>,
    /// Torsion stiffnesses (N/m), besides the numbered springs.
    #[serde(default)]
    pub k_n_per_m: Vec<f64>,
    /// y settings (default: each signal's default).
    #[serde(default)]
    pub y: Vec<YWire>,
    /// Signal names.
    #[serde(default)]
    pub signals: Vec<String>,
    /// Reference CSV files (relative to the campaign file).
    #[serde(default)]
    pub references: Vec<String>,
    /// Duration (s), default each signal's.
    #[serde(default)]
    pub duration_s: Option<f64>,
}

fn default_axis() -> String {
    "x".into()
}

/// The `campaign` artifact as it is in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignWire {
    /// Always `"campaign"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Seed of every run (the same reference realisation, as in the thesis; the noise
    /// streams differ per run).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The experiment grids.
    pub blocks: Vec<BlockWire>,
    /// Second-loop controllers for every run (relative paths), at most one per axis.
    #[serde(default)]
    pub controllers: Vec<String>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

fn default_seed() -> u64 {
    1
}

/// A campaign ready to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    /// The experiments, in file order (blocks, then springs, y, signals).
    pub experiments: Vec<Experiment>,
    /// Controller files named by the campaign (resolved paths).
    pub controllers: Vec<PathBuf>,
    /// Every file read (the campaign, references) with its hash, for provenance.
    pub inputs: Vec<InputFile>,
}

impl Campaign {
    /// The paths of the files read (the campaign and the references it names), as recorded.
    pub fn input_paths(&self) -> Vec<PathBuf> {
        self.inputs.iter().map(|f| PathBuf::from(&f.path)).collect()
    }
}

/// Reads a reference CSV (`t` and `r_x` and/or `r_y`, sample time = the plant's) into a
/// [`Signal::Series`] named after the file stem; `field` names where it was referred to.
pub fn read_reference(path: &Path, plant: &Plant) -> Result<(Signal, Vec<u8>)> {
    let (ts, bytes) = TimeSeries::read(path)?;
    let err = |e: InputError| Error::from(e.in_file(path));
    let dt = ts.uniform_dt().map_err(err)?;
    if (dt - plant.sample_time_s).abs() > 1e-9 * plant.sample_time_s {
        return Err(err(InputError::new(format!(
            "sample time {dt} s, expected the plant's {} s",
            plant.sample_time_s
        ))
        .field("column t")));
    }
    let r_x = ts.column("r_x").ok().map(<[f64]>::to_vec);
    let r_y = ts.column("r_y").ok().map(<[f64]>::to_vec);
    if r_x.is_none() && r_y.is_none() {
        return Err(err(InputError::new(format!(
            "expected a column r_x or r_y; the columns are: {}",
            ts.names.join(", ")
        ))
        .field("header")));
    }
    // The references' range, named with the row (1-based, the header is row 1).
    let limits = [
        (
            "r_x",
            &r_x,
            MAX_X_REFERENCE_M,
            "the x reference range (the plant file has no x \
          travel; the thesis' x references stay within ±0.3 m)",
        ),
        ("r_y", &r_y, plant.y.range_m, "the y travel (.y.range_m of the plant)"),
    ];
    for (column, values, limit, what) in limits {
        let Some(values) = values else { continue };
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| v.abs() > limit) {
            return Err(err(InputError::new(format!(
                "row {}: {v} m is outside {what}, ±{limit} m",
                i + 2
            ))
            .field(format!("column {column}"))));
        }
    }
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    Ok((Signal::Series { name, r_x, r_y }, bytes))
}

impl CampaignWire {
    /// Expands the blocks against the plant; `dir` resolves relative paths.
    pub fn to_campaign(&self, plant: &Plant, dir: &Path) -> Result<Campaign> {
        let mut experiments = Vec::new();
        let mut inputs = Vec::new();
        if self.blocks.is_empty() {
            return Err(InputError::new("expected at least one block").field(".blocks").into());
        }
        for (bi, b) in self.blocks.iter().enumerate() {
            let f = |name: &str| format!(".blocks[{bi}].{name}");
            let axis = Axis::from_label(&b.axis).ok_or_else(|| {
                InputError::new(format!("expected \"x\" or \"y\", found \"{}\"", b.axis))
                    .field(f("axis"))
            })?;
            let mut springs: Vec<(Option<usize>, f64)> = Vec::new();
            for (i, &n) in b.springs.iter().enumerate() {
                let k = plant.spring(n).ok_or_else(|| {
                    InputError::new(format!(
                        "unknown spring number {n}: the plant has springs 1 … {}",
                        plant.springs_n_per_m.len()
                    ))
                    .field(format!(".blocks[{bi}].springs[{i}]"))
                })?;
                springs.push((Some(n), k));
            }
            for (i, &k) in b.k_n_per_m.iter().enumerate() {
                if !(k.is_finite() && k > 0.0) {
                    return Err(InputError::new(format!(
                        "expected a positive stiffness in N/m, found {k}"
                    ))
                    .field(format!(".blocks[{bi}].k_n_per_m[{i}]"))
                    .into());
                }
                springs.push((None, k));
            }
            if springs.is_empty() {
                return Err(InputError::new("expected at least one spring or stiffness")
                    .field(f("springs"))
                    .into());
            }
            let mut signals = Vec::new();
            for (i, s) in b.signals.iter().enumerate() {
                signals.push(Signal::from_name(s).ok_or_else(|| {
                    InputError::new(format!("unknown signal \"{s}\": expected {}", Signal::NAMES))
                        .field(format!(".blocks[{bi}].signals[{i}]"))
                })?);
            }
            for (i, r) in b.references.iter().enumerate() {
                let path = dir.join(r);
                if !path.is_file() {
                    return Err(InputError::new(format!(
                        "reference file {} does not exist",
                        path.display()
                    ))
                    .field(format!(".blocks[{bi}].references[{i}]"))
                    .into());
                }
                let (sig, bytes) = read_reference(&path, plant)?;
                inputs.push(InputFile {
                    path: path.display().to_string(),
                    sha256: crate::io::artifact::sha256_hex(&bytes),
                });
                signals.push(sig);
            }
            if signals.is_empty() {
                return Err(InputError::new("expected at least one signal or reference")
                    .field(f("signals"))
                    .into());
            }
            let mut ys = Vec::new();
            for (i, y) in b.y.iter().enumerate() {
                let field = format!(".blocks[{bi}].y[{i}]");
                ys.push(Some(match y {
                    YWire::Value(v) => {
                        if !(v.is_finite() && v.abs() <= plant.y.range_m) {
                            return Err(InputError::new(format!(
                                "y = {v} m is outside the travel ±{} m",
                                plant.y.range_m
                            ))
                            .field(field)
                            .into());
                        }
                        YSetting::Fixed(*v)
                    }
                    YWire::Label(s) if s == "follow" => YSetting::Follow,
                    YWire::Label(s) if s == "var" => YSetting::Var,
                    YWire::Label(s) => {
                        return Err(InputError::new(format!(
                            "expected \"follow\", \"var\" or a position in m, found \"{s}\""
                        ))
                        .field(field)
                        .into())
                    }
                }));
            }
            if ys.is_empty() || axis == Axis::Y {
                ys = vec![None];
            }
            for &(spring, k) in &springs {
                for y in &ys {
                    for s in &signals {
                        let e = Experiment {
                            axis,
                            k_n_per_m: k,
                            spring,
                            y: y.clone().unwrap_or_else(|| s.default_y()),
                            signal: s.clone(),
                            seed: self.seed,
                            duration_s: b.duration_s,
                        };
                        e.validate(plant).map_err(|err| {
                            // The command line's --k is the file's k_n_per_m.
                            let field = match err.field() {
                                "k" => "k_n_per_m",
                                other => other,
                            };
                            Error::from(InputError::new(err.to_string()).field(f(field)))
                        })?;
                        experiments.push(e);
                    }
                }
            }
        }
        let mut names: Vec<String> = experiments.iter().map(Experiment::name).collect();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(InputError::new(format!("the experiment {} appears twice", w[0]))
                .field(".blocks")
                .into());
        }
        let mut controllers = Vec::new();
        for (i, c) in self.controllers.iter().enumerate() {
            let path = dir.join(c);
            if !path.is_file() {
                return Err(InputError::new(format!(
                    "controller file {} does not exist",
                    path.display()
                ))
                .field(format!(".controllers[{i}]"))
                .into());
            }
            controllers.push(path);
        }
        Ok(Campaign { experiments, controllers, inputs })
    }
}

/// Reads a campaign file and expands it against the plant.
pub fn read_campaign(path: &Path, plant: &Plant) -> Result<Campaign> {
    let (wire, bytes): (CampaignWire, _) = read_artifact(path, "campaign", CAMPAIGN_VERSIONS)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut c = wire.to_campaign(plant, &dir).map_err(|e| e.in_file(path))?;
    c.inputs.insert(
        0,
        InputFile {
            path: path.display().to_string(),
            sha256: crate::io::artifact::sha256_hex(&bytes),
        },
    );
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::artifact::{from_value_with_path, parse_artifact_value};

    fn plant() -> Plant {
        let p = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/xytable.json");
        crate::io::plant::read_plant(Path::new(p)).unwrap().0
    }

    fn expand(text: &str) -> Result<Campaign> {
        let v = parse_artifact_value(text.as_bytes(), "campaign", CAMPAIGN_VERSIONS)?;
        let w: CampaignWire = from_value_with_path(v)?;
        w.to_campaign(&plant(), Path::new("."))
    }

    #[test]
    fn the_example_campaigns_expand_to_the_thesis_grids() {
        // Table 5.1's 22 experiments and springs 2, 3, 5, 6 at y = ±0.25 m: 30 ×
        // (estimation, validation) = 60 runs; section 4.3: 12 combinations × 2 test signals =
        // 24 runs.
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/campaigns"));
        let p = plant();
        let x = read_campaign(&dir.join("ident-x.json"), &p).unwrap();
        assert_eq!(x.experiments.len(), 60);
        assert!(x.experiments.iter().any(|e| e.name() == "x-k25.5-y0.25-legs"));
        assert!(x.experiments.iter().any(|e| e.name() == "x-k4.6-yvar-legs"));
        assert!(x.experiments.iter().any(|e| e.name() == "x-k2135.5-y-0.25-legs-reversed"));
        let t = read_campaign(&dir.join("test-grid.json"), &p).unwrap();
        assert_eq!(t.experiments.len(), 24);
        let y = read_campaign(&dir.join("ident-y.json"), &p).unwrap();
        assert!(y.experiments.iter().all(|e| e.axis == Axis::Y));
    }

    #[test]
    fn bad_entries_name_the_field() {
        let head = r#"{"kind":"campaign","schema_version":1,"blocks":"#;
        let e =
            expand(&format!(r#"{head}[{{"springs":[1,9],"signals":["ident"]}}]}}"#)).unwrap_err();
        assert!(e.to_string().contains(".blocks[0].springs[1]"), "{e}");
        let e = expand(&format!(r#"{head}[{{"springs":[1],"signals":["chirp"]}}]}}"#)).unwrap_err();
        assert!(e.to_string().contains(".blocks[0].signals[0]"), "{e}");
        let e = expand(&format!(r#"{head}[{{"springs":[1],"y":[0.3],"signals":["sine"]}}]}}"#))
            .unwrap_err();
        assert!(e.to_string().contains(".blocks[0].y[0]"), "{e}");
        let e = expand(&format!(r#"{head}[{{"springs":[1],"references":["nope.csv"]}}]}}"#))
            .unwrap_err();
        assert!(e.to_string().contains(".blocks[0].references[0]"), "{e}");
        let e = expand(&format!(
            r#"{head}[{{"springs":[1],"signals":["sine"]}}],"controllers":["K.json"]}}"#
        ))
        .unwrap_err();
        assert!(e.to_string().contains(".controllers[0]"), "{e}");
    }
}
