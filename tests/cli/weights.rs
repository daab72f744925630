//! `xytable weights`: fits on a synthetic bound, and bad input (exit 2, no output).

use crate::support::{assert_fails, code, examples, read_json, run_in, stderr};
use crate::synthetic_bound::{synthetic_bound_curves, SyntheticBound};
use serde_json::json;
use std::path::Path;

/// A bound shaped like reference-design.md's x axis (ΔG,max ≈ 0.04 below 3 rad/s, 0.73 at
/// 25 rad/s, ≈ 0.2 at 65 rad/s; sqrt(Φd) 10–100× below; |TF_u| = |160 s (s+6)/(s+3)|),
/// on 0.1 … 157 rad/s, with a one-state discrete nominal model at `nominal_dt`.
pub fn synthetic_bound(nominal_dt: f64) -> serde_json::Value {
    let SyntheticBound { omega, cover, phi, gain } = synthetic_bound_curves();
    let n = omega.len();
    json!({
        "kind": "bound", "schema_version": 1, "axis": "x", "dt": 0.02,
        "omega_rad_s": omega, "cover": cover, "cover_variance_only": cover,
        "disturbance_spectrum_max": phi, "actuator_gain_max": gain,
        "nominal": {"kind": "statespace", "schema_version": 1, "dt": nominal_dt,
                    "A": [[0.9]], "B": [[0.1]], "C": [[1.0]], "D": [[0.0]]},
        "nominal_file": "model.json", "nominal_choice": "given",
        "nominal_criterion": "synthetic", "nominal_scores": [0.0],
        "nominal_response": {"re": vec![0.0; n], "im": vec![0.0; n]},
        "cover_set_by": vec![0; n], "cover_variance_only_set_by": vec![0; n],
        "disturbance_set_by": vec![0; n], "actuator_set_by": vec![0; n],
        "models": ["model.json"], "warnings": []
    })
}

fn write(dir: &Path, name: &str, v: &serde_json::Value) {
    std::fs::write(dir.join(name), serde_json::to_string_pretty(v).unwrap()).unwrap();
}

fn spec_x() -> serde_json::Value {
    read_json(&examples("weights-x.json"))
}

#[test]
fn weights_fits_the_synthetic_bound_with_no_violated_bound() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "bound.json", &synthetic_bound(0.02));
    let spec = examples("weights-x.json");
    let out = run_in(
        dir.path(),
        &["weights", "bound.json", "--spec", spec.to_str().unwrap(), "-o", "w.json"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let w = read_json(&dir.path().join("w.json"));
    assert_eq!(w["kind"], "weights");
    assert_eq!(w["violations"].as_array().unwrap().len(), 0, "{w}");
    assert_eq!(w["Vd"]["source"], "fit");
    assert!(w["Vd"]["order"].as_u64().unwrap() <= 4);
    assert!(w["Wu"]["order"].as_u64().unwrap() <= 4);
    for m in ["vd_over_sqrt_disturbance", "wu_over_actuator", "wu_vd_over_cover"] {
        assert!(w["margins"][m]["min_ratio"].as_f64().unwrap() >= 1.0, "{m}: {w}");
    }
    assert_eq!(w["We_scale"], 10.0);
    assert_eq!(w["reference_noise"], 1e-4);
    // Deterministic: a second run writes the same bytes (same command line, same inputs).
    let first = std::fs::read(dir.path().join("w.json")).unwrap();
    let out = run_in(
        dir.path(),
        &["weights", "bound.json", "--spec", spec.to_str().unwrap(), "-o", "w.json"],
    );
    assert_eq!(code(&out), 0);
    assert_eq!(first, std::fs::read(dir.path().join("w.json")).unwrap());
}

fn run_bad(spec: serde_json::Value, bound: serde_json::Value, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "bound.json", &bound);
    write(dir.path(), "spec.json", &spec);
    let out = run_in(dir.path(), &["weights", "bound.json", "--spec", "spec.json", "-o", "w.json"]);
    assert_fails(&out, 2, needles, &dir.path().join("w.json"));
}

#[test]
fn weights_text_that_does_not_parse_names_file_field_and_column() {
    let mut s = spec_x();
    s["Vr"] = json!("2.1/(s+4.6");
    run_bad(s, synthetic_bound(0.02), &["spec.json", ".Vr", "column 11"]);
}

#[test]
fn weights_unstable_or_improper_weights_are_refused() {
    let mut s = spec_x();
    s["We"] = json!("(s+20)/(s-1)");
    run_bad(s, synthetic_bound(0.02), &["spec.json", ".We", "unstable"]);
    let mut s = spec_x();
    s["Wu"] = json!("2*(s+2.5)*(s+1)/(s/400+1)");
    run_bad(s, synthetic_bound(0.02), &["spec.json", ".Wu", "improper"]);
}

#[test]
fn weights_a_spec_naming_an_unknown_weight_is_refused() {
    let mut s = spec_x();
    s["Vx"] = json!("1");
    run_bad(s, synthetic_bound(0.02), &["spec.json", "Vx"]);
    let mut s = spec_x();
    s["Vd"] = json!({"fit": {"max_order": 2, "orders": 3}});
    run_bad(s, synthetic_bound(0.02), &["spec.json", ".Vd.fit", "orders"]);
}

#[test]
fn weights_mismatched_sample_times_are_refused() {
    run_bad(spec_x(), synthetic_bound(0.01), &["bound.json", ".nominal.dt", "0.01", "0.02"]);
}

#[test]
fn weights_axis_mismatch_and_bad_grid_are_refused() {
    let mut s = spec_x();
    s["axis"] = json!("y");
    run_bad(s, synthetic_bound(0.02), &["spec.json", ".axis"]);
    let mut b = synthetic_bound(0.02);
    b["omega_rad_s"][5] = json!(-1.0);
    run_bad(spec_x(), b, &["bound.json", "omega_rad_s[5]"]);
}
