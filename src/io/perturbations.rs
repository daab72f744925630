//! The `perturbations` spec of `xytable robustness`: which plant-file numbers vary, how, and
//! the plant of one Monte-Carlo sample.
//!
//! ```json
//! {"kind": "perturbations", "schema_version": 1,
//!  "parameters": [
//!    {"name": "x friction", "paths": ["x.friction_mean_n"], "scale_uniform": [0.7, 1.3]},
//!    {"name": "damping", "paths": ["x.damping_ratio", "y.damping_ratio"],
//!     "set_uniform": [0.07, 0.2]},
//!    {"name": "latency", "paths": ["sensor.latency_samples"], "set_choice": [1, 2]}]}
//! ```
//! A parameter draws one value per sample and applies it to every path, a dotted path into
//! the plant file (`x.friction_mean_n`; an array's numbers are each scaled): `scale_uniform`
//! multiplies by a factor uniform in [a, b], `set_uniform` sets a value uniform in [a, b],
//! `set_choice` sets one of the listed values (numbers or booleans), each with equal
//! probability. The perturbed file is then read as any plant file, so every range check of
//! the plant applies to the sample.

use crate::error::{Error, InputError, Result};
use crate::io::artifact::{from_value_with_path, read_artifact, Provenance};
use crate::io::plant::PlantWire;
use crate::sim::prng::{derive_seed, Rng};
use crate::sim::Plant;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// Schema versions this build reads.
pub const PERTURBATIONS_VERSIONS: &[u32] = &[1];

/// One varied parameter on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterWire {
    /// A name for tables.
    pub name: String,
    /// Dotted paths into the plant file.
    pub paths: Vec<String>,
    /// Multiply by a factor uniform in [a, b].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_uniform: Option<[f64; 2]>,
    /// Set to a value uniform in [a, b].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub set_uniform: Option<[f64; 2]>,
    /// Set to one of these values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub set_choice: Option<Vec<Value>>,
}

/// The spec on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerturbationsWire {
    /// Always `"perturbations"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The varied parameters.
    pub parameters: Vec<ParameterWire>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// How one parameter is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Draw {
    /// A factor uniform in [a, b].
    Scale(f64, f64),
    /// A value uniform in [a, b].
    Set(f64, f64),
    /// One of the values.
    Choice(Vec<Value>),
}

/// One varied parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Its name.
    pub name: String,
    /// Its paths, split at the dots.
    pub paths: Vec<Vec<String>>,
    /// How it is drawn.
    pub draw: Draw,
}

/// Reads and checks a spec against the plant file's value `plant` (every path must lead to
/// a number, an array of numbers or — for `set_choice` — a boolean).
pub fn read_perturbations(path: &Path, plant: &Value) -> Result<(Vec<Parameter>, Vec<u8>)> {
    let (wire, bytes): (PerturbationsWire, _) =
        read_artifact(path, "perturbations", PERTURBATIONS_VERSIONS)?;
    let mut out = Vec::new();
    for (i, p) in wire.parameters.iter().enumerate() {
        let f = |field: &str| format!(".parameters[{i}].{field}");
        let bad = |field: &str, msg: String| -> Error {
            InputError::new(msg).field(f(field)).in_file(path).into()
        };
        let draw = match (&p.scale_uniform, &p.set_uniform, &p.set_choice) {
            (Some([a, b]), None, None) => Draw::Scale(*a, *b),
            (None, Some([a, b]), None) => Draw::Set(*a, *b),
            (None, None, Some(v)) if !v.is_empty() => Draw::Choice(v.clone()),
            _ => {
                return Err(bad(
                    "scale_uniform",
                    "expected exactly one of scale_uniform [a, b], set_uniform [a, b] or a non-empty set_choice".into(),
                ))
            }
        };
        if let Draw::Scale(a, b) | Draw::Set(a, b) = draw {
            if !(a.is_finite() && b.is_finite() && a <= b) {
                return Err(bad(
                    "scale_uniform",
                    format!("expected finite a ≤ b, found [{a}, {b}]"),
                ));
            }
        }
        if p.paths.is_empty() {
            return Err(bad("paths", "expected at least one path".into()));
        }
        let mut paths = Vec::new();
        for (j, s) in p.paths.iter().enumerate() {
            let parts: Vec<String> = s.split('.').map(str::to_string).collect();
            let target = parts.iter().try_fold(plant, |v, k| v.get(k.as_str()));
            let ok = match (target, &draw) {
                (Some(Value::Number(_)), _) => true,
                (Some(Value::Array(a)), Draw::Scale(..)) => a.iter().all(Value::is_number),
                (Some(Value::Bool(_)), Draw::Choice(_)) => true,
                _ => false,
            };
            if !ok {
                return Err(bad(
                    &format!("paths[{j}]"),
                    format!("\"{s}\" is not a number of the plant file (or an array of numbers to scale, a boolean to choose)"),
                ));
            }
            paths.push(parts);
        }
        out.push(Parameter { name: p.name.clone(), paths, draw });
    }
    Ok((out, bytes))
}

/// The values drawn for sample `index` with `seed` (one per parameter, as JSON), from the
/// sample's own stream: a sample is the same whichever shard runs it.
pub fn draw(params: &[Parameter], seed: u64, index: usize) -> Vec<Value> {
    let mut rng = Rng::new(derive_seed(seed, &format!("robustness/{index}")));
    params
        .iter()
        .map(|p| match &p.draw {
            Draw::Scale(a, b) | Draw::Set(a, b) => {
                let u = rng.uniform();
                serde_json::json!(a + (b - a) * u)
            }
            Draw::Choice(v) => {
                let k = ((rng.uniform() * v.len() as f64) as usize).min(v.len() - 1);
                v[k].clone()
            }
        })
        .collect()
}

/// The plant of one sample: `base` (the plant file's value) with the drawn `values` applied,
/// validated as a plant file.
pub fn perturbed_plant(base: &Value, params: &[Parameter], values: &[Value]) -> Result<Plant> {
    let mut v = base.clone();
    for (p, val) in params.iter().zip(values) {
        for path in &p.paths {
            let mut t = &mut v;
            for k in path {
                t = t.get_mut(k.as_str()).ok_or_else(|| {
                    Error::from(InputError::new(format!("no field {k}")).field(path.join(".")))
                })?;
            }
            match (&p.draw, t) {
                (Draw::Scale(..), Value::Array(a)) => {
                    for x in a.iter_mut() {
                        *x = serde_json::json!(
                            x.as_f64().unwrap_or(0.0) * val.as_f64().unwrap_or(1.0)
                        );
                    }
                }
                (Draw::Scale(..), t) => {
                    *t = serde_json::json!(t.as_f64().unwrap_or(0.0) * val.as_f64().unwrap_or(1.0));
                }
                (_, t) => *t = val.clone(),
            }
        }
    }
    let wire: PlantWire = from_value_with_path(v).map_err(Error::from)?;
    wire.to_plant().map_err(Error::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant_value() -> Value {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/xytable.json");
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    fn spec(dir: &Path, parameters: &str) -> std::path::PathBuf {
        let p = dir.join("p.json");
        std::fs::write(
            &p,
            format!(r#"{{"kind":"perturbations","schema_version":1,"parameters":{parameters}}}"#),
        )
        .unwrap();
        p
    }

    #[test]
    fn draws_are_per_sample_in_range_and_applied_to_every_path() {
        let dir = tempfile::tempdir().unwrap();
        let base = plant_value();
        let p = spec(
            dir.path(),
            r#"[{"name":"f","paths":["x.friction_mean_n"],"scale_uniform":[0.7,1.3]},
                {"name":"z","paths":["x.damping_ratio","y.damping_ratio"],"set_uniform":[0.07,0.2]},
                {"name":"n","paths":["sensor.noise"],"set_choice":[false,true]}]"#,
        );
        let (params, _) = read_perturbations(&p, &base).unwrap();
        let mut noise = [false; 2];
        for index in 0..40 {
            let v = draw(&params, 7, index);
            // A sample's values depend on (seed, index) only: the same in any shard.
            assert_eq!(v, draw(&params, 7, index));
            assert_ne!(v, draw(&params, 8, index));
            let (f, z) = (v[0].as_f64().unwrap(), v[1].as_f64().unwrap());
            assert!((0.7..=1.3).contains(&f) && (0.07..=0.2).contains(&z), "{v:?}");
            noise[v[2].as_bool().unwrap() as usize] = true;
            let plant = perturbed_plant(&base, &params, &v).unwrap();
            let w0 = base["x"]["friction_mean_n"].as_array().unwrap();
            for (got, was) in plant.x.friction_mean_n.iter().zip(w0) {
                assert!((got - f * was.as_f64().unwrap()).abs() <= 1e-12 * got.abs());
            }
            assert_eq!((plant.x.damping_ratio, plant.y.damping_ratio), (z, z));
        }
        assert_eq!(noise, [true, true], "both choices drawn in 40 samples");
    }

    #[test]
    fn refuses_a_path_that_is_not_a_number_and_two_draws() {
        let dir = tempfile::tempdir().unwrap();
        let base = plant_value();
        for (params, needle) in [
            (r#"[{"name":"a","paths":["x.nope"],"scale_uniform":[0.9,1.1]}]"#, "paths[0]"),
            (r#"[{"name":"a","paths":["sensor.noise"],"scale_uniform":[0.9,1.1]}]"#, "paths[0]"),
            (
                r#"[{"name":"a","paths":["x.damping_ratio"],"scale_uniform":[0.9,1.1],"set_uniform":[0,1]}]"#,
                "exactly one of",
            ),
            (r#"[{"name":"a","paths":["x.damping_ratio"],"set_uniform":[0.3,0.1]}]"#, "a ≤ b"),
            (r#"[{"name":"a","paths":[],"set_choice":[1]}]"#, "at least one path"),
        ] {
            let p = spec(dir.path(), params);
            let e = read_perturbations(&p, &base).unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("p.json"), "{params}: {e}");
        }
    }
}
