//! `xytable reduce`: Schur balanced truncation of a `statespace` artifact.

use crate::support::{assert_fails, code, read_json, reference, run_in, stderr};
use nalgebra::{Complex, DMatrix};
use serde_json::{json, Value};
use std::path::Path;

/// Writes the reference problem `c_rand20/sys.json` ({A, B, C, D, dt}) as a `statespace`
/// artifact.
fn c_rand20_artifact(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(reference("c_rand20/sys.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let art = json!({"kind": "statespace", "schema_version": 1, "dt": v["dt"],
        "A": v["A"], "B": v["B"], "C": v["C"], "D": v["D"]});
    let path = dir.join("sys.json");
    std::fs::write(&path, serde_json::to_string(&art).unwrap()).unwrap();
    path
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().unwrap();
    let cols = if rows.is_empty() { 0 } else { rows[0].as_array().unwrap().len() };
    DMatrix::from_fn(rows.len(), cols, |i, j| rows[i][j].as_f64().unwrap())
}

/// G(jω) of a SISO continuous system given as JSON.
fn response(sys: &Value, omega: f64) -> Complex<f64> {
    let (a, b, c, d) = (matrix(&sys["A"]), matrix(&sys["B"]), matrix(&sys["C"]), matrix(&sys["D"]));
    let n = a.nrows();
    let m =
        DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(0.0, omega) - a.map(Complex::from);
    let x = m.lu().solve(&b.map(Complex::from)).unwrap();
    (c.map(Complex::from) * x)[(0, 0)] + d[(0, 0)]
}

#[test]
fn reduces_c_rand20_to_order_8() {
    let dir = tempfile::tempdir().unwrap();
    let input = c_rand20_artifact(dir.path());
    let out = run_in(dir.path(), &["reduce", "sys.json", "--order", "8", "-o", "red.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let red = read_json(&dir.path().join("red.json"));
    assert_eq!(red["kind"], "statespace");
    assert_eq!(red["dt"], Value::Null);
    assert_eq!(red["A"].as_array().unwrap().len(), 8);
    let r = &red["reduction"];
    assert_eq!((r["order_from"].as_u64(), r["order"].as_u64()), (Some(20), Some(8)));
    // Reference: SLICOT AB09AD via slycot 0.7.1 (shared/reference/c_rand20/out_balred8.json).
    let reference_out = read_json(&reference("c_rand20/out_balred8.json"));
    let bound_ref = reference_out["error_bound_2sum"].as_f64().unwrap();
    let bound = r["error_bound"].as_f64().unwrap();
    assert!((bound - bound_ref).abs() <= 1e-7 * bound_ref, "bound {bound}");
    let hsv = r["hankel_singular_values"].as_array().unwrap();
    for (h, e) in hsv.iter().zip(reference_out["hsv"].as_array().unwrap()) {
        let (h, e) = (h.as_f64().unwrap(), e.as_f64().unwrap());
        if e >= 1e-4 {
            assert!((h - e).abs() <= 1e-9 * e, "σ {h} vs {e}");
        }
    }
    // |G − G8| at AB13DD's peak frequency of the error (0.165774 rad/s) is the H∞ error
    // 0.0518121 (to second order in the frequency offset: the peak is flat).
    let full = read_json(&input);
    let w = reference_out["hinf_error_peak_frequency"].as_f64().unwrap();
    let err = (response(&full, w) - response(&red, w)).norm();
    let err_ref = reference_out["hinf_error"].as_f64().unwrap();
    assert!((err - err_ref).abs() <= 1e-5 * err_ref, "|G − G8|(j{w}) = {err}");
    // Provenance names the input with its hash.
    assert_eq!(red["provenance"]["inputs"][0]["path"], "sys.json");
    // What is written validates against schemas/statespace.schema.json.
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/statespace.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).unwrap();
    let errors: Vec<String> = validator.iter_errors(&red).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "{errors:#?}");
}

/// Two unstable poles (1, 2) and two stable ones (−1, −3).
fn unstable_artifact(dir: &Path) {
    let art = json!({"kind": "statespace", "schema_version": 1, "dt": null,
        "A": [[1.0, 0.5, 0.0, 0.2], [0.0, 2.0, 0.3, 0.0], [0.0, 0.0, -1.0, 1.0], [0.0, 0.0, 0.0, -3.0]],
        "B": [[1.0], [1.0], [1.0], [1.0]], "C": [[1.0, 0.0, 1.0, 1.0]], "D": [[0.0]],
        "inputs": ["r"], "outputs": ["y"]});
    std::fs::write(dir.join("unstable.json"), serde_json::to_string(&art).unwrap()).unwrap();
}

#[test]
fn keeps_the_unstable_part_and_the_names() {
    let dir = tempfile::tempdir().unwrap();
    unstable_artifact(dir.path());
    let out = run_in(dir.path(), &["reduce", "unstable.json", "--order", "3", "-o", "red.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let red = read_json(&dir.path().join("red.json"));
    assert_eq!(red["A"].as_array().unwrap().len(), 3);
    assert_eq!(red["inputs"], json!(["r"]));
    assert_eq!(red["outputs"], json!(["y"]));
    assert_eq!(red["reduction"]["hankel_singular_values"].as_array().unwrap().len(), 2);
}

#[test]
fn bad_orders_and_kinds_exit_2_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    c_rand20_artifact(dir.path());
    unstable_artifact(dir.path());
    let out_path = dir.path().join("out.json");
    let out = run_in(dir.path(), &["reduce", "sys.json", "--order", "21", "-o", "out.json"]);
    assert_fails(&out, 2, &["sys.json", "--order", "≤ 20", "21"], &out_path);
    let out = run_in(dir.path(), &["reduce", "sys.json", "--order", "0", "-o", "out.json"]);
    assert_fails(&out, 2, &["sys.json", "--order", "≥ 1"], &out_path);
    let out = run_in(dir.path(), &["reduce", "unstable.json", "--order", "1", "-o", "out.json"]);
    assert_fails(&out, 2, &["unstable.json", "--order", "unstable", "≥ 2"], &out_path);
    std::fs::write(
        dir.path().join("design.json"),
        r#"{"kind": "bound", "schema_version": 1, "gamma": 1.0}"#,
    )
    .unwrap();
    let out = run_in(dir.path(), &["reduce", "design.json", "--order", "2", "-o", "out.json"]);
    assert_fails(&out, 2, &["design.json", ".kind", "statespace"], &out_path);
    // A design is read strictly: a truncated one names the missing field.
    std::fs::write(
        dir.path().join("d.json"),
        r#"{"kind": "design", "schema_version": 1, "gamma": 1.0}"#,
    )
    .unwrap();
    let out = run_in(dir.path(), &["reduce", "d.json", "--auto", "-o", "out.json"]);
    assert_fails(&out, 2, &["d.json", "gamma_tol_rel"], &out_path);
    let out = run_in(dir.path(), &["reduce", "sys.json", "--order", "x", "-o", "out.json"]);
    assert_fails(&out, 2, &["--order"], &out_path);
}

#[test]
fn a_controller_stays_a_controller() {
    let dir = tempfile::tempdir().unwrap();
    // A discrete 6-state controller [Cpf, −Cfb] (poles 0.95, 0.9, 0.6, 0.5 ± 0.3i, 0.2).
    let art = json!({"kind": "controller", "schema_version": 1, "dt": 0.01,
        "A": [[0.95, 0.1, 0.0, 0.0, 0.0, 0.0], [0.0, 0.9, 0.2, 0.0, 0.0, 0.0],
              [0.0, 0.0, 0.6, 0.1, 0.0, 0.0], [0.0, 0.0, 0.0, 0.5, 0.3, 0.0],
              [0.0, 0.0, 0.0, -0.3, 0.5, 0.1], [0.0, 0.0, 0.0, 0.0, 0.0, 0.2]],
        "B": [[1.0, -1.0], [0.5, -0.2], [0.1, 0.3], [0.2, 0.1], [0.0, 0.4], [0.3, 0.0]],
        "C": [[1.0, 0.2, -0.3, 0.1, 0.05, 0.4]], "D": [[0.5, -0.5]],
        "inputs": ["r", "a_m"], "outputs": ["u"], "axis": "y", "gamma": 0.97, "iteration": 2});
    std::fs::write(dir.path().join("k.json"), serde_json::to_string(&art).unwrap()).unwrap();
    let out = run_in(dir.path(), &["reduce", "k.json", "--order", "3", "-o", "k3.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let k3 = read_json(&dir.path().join("k3.json"));
    assert_eq!(k3["kind"], "controller");
    assert_eq!(
        (k3["axis"].as_str(), k3["gamma"].as_f64(), k3["iteration"].as_u64()),
        (Some("y"), Some(0.97), Some(2))
    );
    assert_eq!(k3["dt"].as_f64(), Some(0.01));
    assert_eq!(k3["A"].as_array().unwrap().len(), 3);
    assert_eq!(k3["reduction"]["order_from"].as_u64(), Some(6));
    assert_eq!(k3["D"], json!([[0.5, -0.5]]));
    let out = run_in(dir.path(), &["reduce", "k.json", "--order", "7", "-o", "bad.json"]);
    assert_fails(&out, 2, &["k.json", "--order", "≤ 6"], &dir.path().join("bad.json"));
}
