//! `xytable analyze`: norms against the SLICOT references, and one test per kind of bad input
//! (exit 2, stderr naming the file and the field, no output file).

use crate::support::{assert_fails, code, read_json, reference, run_in, stderr};
use serde_json::{json, Value};
use std::path::Path;

/// A `statespace` artifact from a reference system (`{"A","B","C","D","dt"}` plus notes).
fn statespace_from_reference(rel: &str) -> Value {
    let r = read_json(&reference(rel));
    json!({"kind": "statespace", "schema_version": 1, "dt": r["dt"],
           "A": r["A"], "B": r["B"], "C": r["C"], "D": r["D"]})
}

fn write(dir: &Path, name: &str, v: &Value) {
    std::fs::write(dir.join(name), serde_json::to_string_pretty(v).unwrap()).unwrap();
}

fn analyze(dir: &Path, v: &Value) -> Value {
    write(dir, "sys.json", v);
    let out = run_in(dir, &["analyze", "sys.json", "-o", "out.json"]);
    assert_eq!(code(&out), 0, "stderr: {}", stderr(&out));
    read_json(&dir.join("out.json"))
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn analyze_c_rand20_matches_ab13dd_and_ab09ad() {
    let dir = tempfile::tempdir().unwrap();
    let a = analyze(dir.path(), &statespace_from_reference("c_rand20/sys.json"));
    assert_eq!(a["kind"], "analysis");
    assert_eq!(a["schema_version"], 1);
    assert_eq!(a["stable"], true);
    assert_eq!(a["poles"]["re"].as_array().unwrap().len(), 20);
    // tests/fixtures/reference/c_rand20/out_hinfnorm.json: SLICOT AB13DD (slycot 0.7.1), tol 1e-10.
    let r = read_json(&reference("c_rand20/out_hinfnorm.json"));
    let (h, w) = (a["hinf_norm"].as_f64().unwrap(), a["peak_frequency"].as_f64().unwrap());
    assert!(rel_err(h, r["hinf_norm"].as_f64().unwrap()) <= 1e-7, "{h}");
    assert!(rel_err(h, 53.962189) <= 1e-7, "{h}");
    // The maximum is flat: AB13DD's own peak is accurate to about sqrt(tol) relative.
    assert!(rel_err(w, r["peak_frequency"].as_f64().unwrap()) <= 1e-4, "{w}");
    assert!((w - 0.13253).abs() <= 1e-5, "{w}");
    // tests/fixtures/reference/c_rand20/out_balred8.json: `hsv` from SLICOT AB09AD (slycot 0.7.1).
    let hsv_ref = read_json(&reference("c_rand20/out_balred8.json"))["hsv"].clone();
    let hsv = a["hankel_singular_values"].as_array().unwrap();
    assert_eq!(hsv.len(), 20);
    let mut checked = 0;
    for (x, r) in hsv.iter().zip(hsv_ref.as_array().unwrap()) {
        let (x, r) = (x.as_f64().unwrap(), r.as_f64().unwrap());
        if r >= 1e-4 {
            assert!(rel_err(x, r) <= 1e-9, "σ = {x}, AB09AD {r}");
            checked += 1;
        }
    }
    assert_eq!(checked, 16);
    // D = 0 and stable: the H2 norm is finite.
    assert!(a["h2_norm"].as_f64().unwrap() > 0.0);
}

#[test]
fn analyze_e_c2d_and_its_tustin_model() {
    for (sys, out) in [
        ("e_c2d/sys.json", "e_c2d/out_hinfnorm.json"),
        ("e_c2d/sys_tustin_0.01.json", "e_c2d/out_hinfnorm_tustin_0.01.json"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let a = analyze(dir.path(), &statespace_from_reference(sys));
        let r = read_json(&reference(out));
        let h = a["hinf_norm"].as_f64().unwrap();
        // AB13DD with tol 1e-10 (tests/fixtures/reference/PROVENANCE.md): 1e-9 relative.
        assert!(rel_err(h, r["hinf_norm"].as_f64().unwrap()) <= 1e-9, "{sys}: {h}");
        let w = a["peak_frequency"].as_f64().unwrap();
        assert!(rel_err(w, r["peak_frequency"].as_f64().unwrap()) <= 1e-4, "{sys}: {w}");
    }
}

#[test]
fn analyze_prints_to_stdout_without_output_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "sys.json", &statespace_from_reference("e_c2d/sys.json"));
    let a = run_in(dir.path(), &["analyze", "sys.json"]);
    let b = run_in(dir.path(), &["analyze", "sys.json"]);
    assert_eq!(code(&a), 0, "{}", stderr(&a));
    assert_eq!(a.stdout, b.stdout);
    let v: Value = serde_json::from_slice(&a.stdout).unwrap();
    assert_eq!(v["kind"], "analysis");
    let text = String::from_utf8(a.stdout).unwrap();
    assert!(text.trim_start().starts_with("{\n  \"kind\": \"analysis\",\n  \"schema_version\": 1"));
}

#[test]
fn analyze_unstable_system_reports_null_norms_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let sys = json!({"kind": "statespace", "schema_version": 1, "dt": null,
        "A": [[0.5, 1.0], [0.0, -2.0]], "B": [[1.0], [1.0]], "C": [[1.0, 0.0]], "D": [[0.0]]});
    let a = analyze(dir.path(), &sys);
    assert_eq!(a["stable"], false);
    assert!(a["hinf_norm"].is_null() && a["peak_frequency"].is_null() && a["h2_norm"].is_null());
    let warnings = a["warnings"].as_array().unwrap();
    assert!(warnings.iter().any(|w| w.as_str().unwrap().contains("unstable")), "{warnings:?}");
    assert_eq!(a["poles"]["re"][0], 0.5);
}

/// Runs `analyze` on `text` written as sys.json and checks the failure.
fn fails_with(text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sys.json"), text).unwrap();
    let out = run_in(dir.path(), &["analyze", "sys.json", "-o", "out.json"]);
    let mut all = vec!["sys.json"];
    all.extend_from_slice(needles);
    assert_fails(&out, 2, &all, &dir.path().join("out.json"));
}

const GOOD_TAIL: &str = r#""B": [[1.0], [0.0]], "C": [[0.0, 1.0]], "D": [[0.0]]}"#;

#[test]
fn analyze_rejects_non_square_a() {
    fails_with(
        r#"{"kind": "statespace", "schema_version": 1, "dt": null, "A": [[-1.0, 0.0, 1.0], [0.0, -2.0, 0.0]], "B": [[1.0], [0.0]], "C": [[0.0, 1.0]], "D": [[0.0]]}"#,
        &[".A", "square"],
    );
}

#[test]
fn analyze_rejects_inconsistent_dimensions() {
    fails_with(
        r#"{"kind": "statespace", "schema_version": 1, "dt": null, "A": [[-1.0, 0.0], [0.0, -2.0]], "B": [[1.0, 2.0], [0.0, 1.0]], "C": [[0.0, 1.0]], "D": [[0.0]]}"#,
        &[".B", "expected 2 × 1"],
    );
}

#[test]
fn analyze_rejects_an_infinite_entry_as_a_json_error() {
    // JSON has no NaN or Infinity; 1e999 overflows f64 and serde_json refuses it while
    // parsing, naming line and column (the field path is not known at that stage).
    fails_with(
        &format!(
            r#"{{"kind": "statespace", "schema_version": 1, "dt": null, "A": [[-1.0, 1e999], [0.0, -2.0]], {GOOD_TAIL}"#
        ),
        &["invalid JSON", "number out of range", "line 1"],
    );
}

#[test]
fn analyze_rejects_a_huge_entry_that_would_overflow() {
    // 1e200 is a finite f64, but its square (in BBᵀ, Gramians, the Hamiltonian) is not:
    // analyze refuses entries beyond ±1e150 and names the entry.
    fails_with(
        &format!(
            r#"{{"kind": "statespace", "schema_version": 1, "dt": null, "A": [[-1.0, 1e200], [0.0, -2.0]], {GOOD_TAIL}"#
        ),
        &[".A[0][1]", "1e200"],
    );
}

#[test]
fn analyze_rejects_a_missing_field() {
    fails_with(
        r#"{"kind": "statespace", "schema_version": 1, "dt": null, "A": [[-1.0]], "B": [[1.0]], "D": [[0.0]]}"#,
        &["missing field `C`"],
    );
}

#[test]
fn analyze_rejects_the_wrong_kind() {
    // A kind that holds no LTI system (analyze takes statespace, generalized_plant,
    // controller, design and model).
    fails_with(
        &format!(
            r#"{{"kind": "bound", "schema_version": 1, "dt": null, "A": [[-1.0, 0.0], [0.0, -2.0]], {GOOD_TAIL}"#
        ),
        &[".kind", "\"bound\"", "no single LTI system", "statespace", "controller"],
    );
}

#[test]
fn analyze_reads_a_kind_that_holds_a_system_with_that_kind_s_own_strictness() {
    // A controller's fields with a statespace's body: read as a controller, which needs
    // its axis.
    fails_with(
        &format!(
            r#"{{"kind": "controller", "schema_version": 1, "dt": null, "A": [[-1.0, 0.0], [0.0, -2.0]], {GOOD_TAIL}"#
        ),
        &["sys.json", "axis"],
    );
}

#[test]
fn analyze_rejects_an_unknown_schema_version() {
    fails_with(
        &format!(
            r#"{{"kind": "statespace", "schema_version": 9, "dt": null, "A": [[-1.0, 0.0], [0.0, -2.0]], {GOOD_TAIL}"#
        ),
        &[".schema_version", "9", "reads version 1"],
    );
}

#[test]
fn analyze_rejects_truncated_json() {
    fails_with(
        r#"{"kind": "statespace", "schema_version": 1, "dt": null, "A": [[-1.0, 0.0], [0.0, -2.0]], "B": [[1.0], [0.0"#,
        &["invalid JSON", "EOF"],
    );
}

#[test]
fn analyze_refuses_an_output_in_a_missing_directory() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "sys.json", &statespace_from_reference("e_c2d/sys.json"));
    let out = run_in(dir.path(), &["analyze", "sys.json", "-o", "no-such-dir/out.json"]);
    assert_fails(&out, 2, &["no-such-dir/out.json"], &dir.path().join("no-such-dir"));
}

#[test]
fn analyze_refuses_an_output_path_that_is_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "sys.json", &statespace_from_reference("e_c2d/sys.json"));
    std::fs::create_dir(dir.path().join("out.json")).unwrap();
    let out = run_in(dir.path(), &["analyze", "sys.json", "-o", "out.json"]);
    assert_eq!(code(&out), 2, "{}", stderr(&out));
    assert!(stderr(&out).contains("out.json") && stderr(&out).contains("directory"));
    // Still the empty directory, nothing written into or beside it.
    assert_eq!(std::fs::read_dir(dir.path().join("out.json")).unwrap().count(), 0);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn analyze_and_d2c_take_the_system_of_a_controller_and_of_a_generalized_plant() {
    // Issue 15: no jq needed to take the matrices out of a pipeline artifact. A static
    // controller [Cpf, −Cfb] = [2, −0.5] at 0.01 s: no poles, ‖K‖∞ = ‖[2, −0.5]‖₂ at ω = 0
    // (a constant gain attains its norm at every frequency; the peak is reported where
    // the search starts).
    let dir = tempfile::tempdir().unwrap();
    let k = json!({"kind": "controller", "schema_version": 1, "dt": 0.01, "A": [], "B": [],
                   "C": [[]], "D": [[2.0, -0.5]], "axis": "x", "gamma": 1.0, "iteration": 1});
    let a = analyze(dir.path(), &k);
    assert_eq!(a["input_kind"], "controller");
    assert_eq!(a["system"], "the controller [Cpf, −Cfb]");
    assert_eq!(a["nstates"], 0);
    assert_eq!(a["ninputs"], 2);
    let h = a["hinf_norm"].as_f64().unwrap();
    assert!((h - (4.0f64 + 0.25).sqrt()).abs() <= 1e-12, "{h}");
    // The peak frequency under its unit-carrying name, and the same value under the old one.
    assert_eq!(a["peak_frequency_rad_s"], a["peak_frequency"]);
    // A generalized plant's whole system: 1 state, 2 inputs, 3 outputs, pole at −1.
    let gp = json!({"kind": "generalized_plant", "schema_version": 1, "dt": null,
                    "A": [[-1.0]], "B": [[1.0, 1.0]], "C": [[1.0], [0.0], [-1.0]],
                    "D": [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]], "nmeas": 1, "ncon": 1});
    let a = analyze(dir.path(), &gp);
    assert_eq!(a["input_kind"], "generalized_plant");
    assert_eq!(
        (a["nstates"].as_u64(), a["ninputs"].as_u64(), a["noutputs"].as_u64()),
        (Some(1), Some(2), Some(3))
    );
    assert_eq!(a["poles"]["re"][0].as_f64().unwrap(), -1.0);
    // d2c of the controller: a static gain maps to itself, the names kept.
    let mut k1 = k.clone();
    k1["A"] = json!([[0.5]]);
    k1["B"] = json!([[1.0, 0.0]]);
    k1["C"] = json!([[1.0]]);
    write(dir.path(), "k.json", &k1);
    let out = run_in(dir.path(), &["d2c", "k.json", "-o", "kc.json"]);
    assert_eq!(code(&out), 0, "stderr: {}", stderr(&out));
    let c = read_json(&dir.path().join("kc.json"));
    assert_eq!(c["kind"], "statespace");
    assert_eq!(c["dt"], Value::Null);
    // Inverse Tustin of the pole z = 0.5: s = (2/T)(z − 1)/(z + 1) = −200/3 rad/s.
    let pole = c["A"][0][0].as_f64().unwrap();
    assert!((pole + 200.0 / 3.0).abs() <= 1e-9 * 200.0, "{pole}");
}
