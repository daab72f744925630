//! `xytable c2d` / `xytable d2c` on the e_c2d reference plant and on bad input.

use crate::support::{assert_fails, code, read_json, reference, run_in, stderr};
use serde_json::{json, Value};
use std::path::Path;
use xytable::linalg::Mat;
use xytable::lti::freq::freqresp;
use xytable::lti::tf::tf_from_statespace;
use xytable::lti::{StateSpace, TimeBase};

fn mat(v: &Value) -> Mat {
    let rows = v.as_array().unwrap();
    let cols = rows[0].as_array().unwrap().len();
    Mat::from_fn(rows.len(), cols, |i, j| rows[i][j].as_f64().unwrap())
}

/// A system from either a reference file or an artifact (same matrix and `dt` fields).
fn system(v: &Value) -> StateSpace {
    let time = match v["dt"].as_f64() {
        None => TimeBase::Continuous,
        Some(dt) => TimeBase::Discrete { dt },
    };
    StateSpace::new(mat(&v["A"]), mat(&v["B"]), mat(&v["C"]), mat(&v["D"]), time).unwrap()
}

/// Writes a reference system (`e_c2d/<name>`) as a `statespace` artifact in `dir`.
fn artifact(dir: &Path, name: &str) -> String {
    let r = read_json(&reference(&format!("e_c2d/{name}")));
    let a = json!({"kind": "statespace", "schema_version": 1, "dt": r["dt"],
        "A": r["A"], "B": r["B"], "C": r["C"], "D": r["D"], "inputs": ["u"], "outputs": ["y"]});
    std::fs::write(dir.join(name), serde_json::to_string(&a).unwrap()).unwrap();
    name.to_string()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// max |a − b| / max |b| (coefficients aligned at the constant term).
fn coeff_rel(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().max(b.len());
    let pad = |v: &[f64]| [vec![0.0; n - v.len()], v.to_vec()].concat();
    let (a, b) = (pad(a), pad(b));
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

/// Checks a discrete artifact written by `c2d` against a reference `out_*.json`: the monic
/// denominator within 1e-10 (issue 2), the frequency-response samples within 1e-10
/// relative, and the numerator within 2e-10 of scipy's `tf_num` (which carries 1.5e-10 of
/// its own error; see src/lti/discretize.rs) and within 1e-12 of the transfer function of
/// the reference's own realisation.
fn check_against(out_file: &Path, reference_name: &str, dt: f64) {
    let written = read_json(out_file);
    assert_eq!(written["kind"], "statespace");
    assert_eq!(written["dt"].as_f64(), Some(dt));
    assert_eq!(written["inputs"], json!(["u"]));
    let d = system(&written);
    let r = read_json(&reference(&format!("e_c2d/{reference_name}")));
    let tf = tf_from_statespace(&d, 0, 0).unwrap().normalized();
    assert!(coeff_rel(&tf.den, &floats(&r["tf_den"])) < 1e-10, "{:?}", tf.den);
    assert!(coeff_rel(&tf.num, &floats(&r["tf_num"])) < 2e-10, "{:?}", tf.num);
    let theirs = tf_from_statespace(&system(&r["discrete"]), 0, 0).unwrap().normalized();
    assert!(coeff_rel(&tf.num, &theirs.num) < 1e-12);
    for s in r["freq_response"].as_array().unwrap() {
        let g = freqresp(&d, &[s["w"].as_f64().unwrap()])[0][(0, 0)];
        let (re, im) = (s["Gd_re"][0][0].as_f64().unwrap(), s["Gd_im"][0][0].as_f64().unwrap());
        let e = nalgebra::Complex::new(re, im);
        assert!((g - e).norm() < 1e-10 * e.norm(), "ω = {}: {g} vs {e}", s["w"]);
    }
}

#[test]
fn c2d_tustin_prewarp_and_zoh_match_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let sys = artifact(dir.path(), "sys.json");
    let out = run_in(dir.path(), &["c2d", &sys, "--dt", "0.01", "-o", "t.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    check_against(&dir.path().join("t.json"), "out_tustin_0.01.json", 0.01);
    let args = ["c2d", &sys, "--dt", "0.05", "--prewarp", "25", "-o", "p.json"];
    let out = run_in(dir.path(), &args);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    check_against(&dir.path().join("p.json"), "out_tustin_prewarp25_0.05.json", 0.05);
    let out = run_in(dir.path(), &["c2d", &sys, "--dt", "0.01", "--method", "zoh", "-o", "z.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    check_against(&dir.path().join("z.json"), "out_zoh_0.01.json", 0.01);
    // Provenance: the input's hash; the same command writes byte-identical output.
    let w = read_json(&dir.path().join("t.json"));
    let inputs = w["provenance"]["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 1);
    assert_eq!(inputs[0]["path"], "sys.json");
    assert_eq!(inputs[0]["sha256"].as_str().unwrap().len(), 64);
    let first = std::fs::read(dir.path().join("t.json")).unwrap();
    let out = run_in(dir.path(), &["c2d", &sys, "--dt", "0.01", "-o", "t.json"]);
    assert_eq!(code(&out), 0);
    assert_eq!(std::fs::read(dir.path().join("t.json")).unwrap(), first);
}

#[test]
fn d2c_recovers_the_continuous_plant() {
    // sys_tustin_0.01.json is scipy's Tustin model of sys.json, whose "tf" is
    // 5625/(s⁴ + 6.7s³ + 644.5s² + 2647.5s + 5625) (reference README).
    let dir = tempfile::tempdir().unwrap();
    let sys = artifact(dir.path(), "sys_tustin_0.01.json");
    let out = run_in(dir.path(), &["d2c", &sys, "-o", "c.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let c = system(&read_json(&dir.path().join("c.json")));
    assert_eq!(c.time, TimeBase::Continuous);
    let plant = read_json(&reference("e_c2d/sys.json"));
    let tf = tf_from_statespace(&c, 0, 0).unwrap().normalized();
    assert!(coeff_rel(&tf.den, &floats(&plant["tf"]["den"])) < 1e-10, "{:?}", tf.den);
    assert!(coeff_rel(&tf.num, &floats(&plant["tf"]["num"])) < 1e-10, "{:?}", tf.num);
    // c2d then d2c with the same prewarp is the identity on the transfer function.
    let cont = artifact(dir.path(), "sys.json");
    let out =
        run_in(dir.path(), &["c2d", &cont, "--dt", "0.05", "--prewarp", "25", "-o", "p.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let out = run_in(dir.path(), &["d2c", "p.json", "--prewarp", "25", "-o", "back.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let back = tf_from_statespace(&system(&read_json(&dir.path().join("back.json"))), 0, 0)
        .unwrap()
        .normalized();
    assert!(coeff_rel(&back.den, &floats(&plant["tf"]["den"])) < 1e-10, "{:?}", back.den);
}

#[test]
fn bad_input_exits_2_names_file_and_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sys = artifact(d, "sys.json");
    let disc = artifact(d, "sys_tustin_0.01.json");
    let o = d.join("out.json");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["c2d", &sys, "--dt", "0", "-o", "out.json"], vec!["--dt", "0"]),
        (vec!["c2d", &sys, "--dt", "-0.01", "-o", "out.json"], vec!["--dt", "-0.01"]),
        (vec!["c2d", &sys, "--dt", "NaN", "-o", "out.json"], vec!["--dt", "NaN"]),
        (vec!["c2d", &disc, "--dt", "0.01", "-o", "out.json"], vec![&disc, ".dt", "d2c"]),
        (vec!["d2c", &sys, "-o", "out.json"], vec!["sys.json", ".dt", "c2d"]),
        (
            vec!["c2d", &sys, "--dt", "0.05", "--prewarp", "62.9", "-o", "out.json"],
            vec!["--prewarp", "Nyquist", "62.9"],
        ),
        (
            vec![
                "c2d",
                &sys,
                "--dt",
                "0.01",
                "--method",
                "zoh",
                "--prewarp",
                "3",
                "-o",
                "out.json",
            ],
            vec!["--prewarp", "zoh"],
        ),
        (vec!["d2c", &disc, "--prewarp", "400", "-o", "out.json"], vec!["--prewarp", "400"]),
        (vec!["c2d", "missing.json", "--dt", "0.01", "-o", "out.json"], vec!["missing.json"]),
        (vec!["c2d", &sys, "-o", "out.json"], vec!["--dt"]),
    ];
    for (args, needles) in &cases {
        let out = run_in(d, args);
        assert_fails(&out, 2, needles, &o);
    }
    // Bad files: a missing field, a NaN entry, the wrong kind, an unknown version.
    let good: Value = read_json(&d.join("sys.json"));
    let mut files: Vec<(&str, Value, Vec<&str>)> = Vec::new();
    let mut v = good.clone();
    v.as_object_mut().unwrap().remove("B");
    files.push(("nob.json", v, vec!["nob.json", "`B`"]));
    let mut v = good.clone();
    v["kind"] = json!("campaign");
    files.push(("kind.json", v, vec!["kind.json", ".kind", "no single LTI system"]));
    let mut v = good.clone();
    v["schema_version"] = json!(9);
    files.push(("ver.json", v, vec!["ver.json", ".schema_version", "9"]));
    let mut v = good.clone();
    v["A"][0] = json!([1.0, 2.0]);
    files.push(("ragged.json", v, vec!["ragged.json", ".A[1]"]));
    for (name, value, needles) in &files {
        std::fs::write(d.join(name), serde_json::to_string(value).unwrap()).unwrap();
        let out = run_in(d, &["c2d", name, "--dt", "0.01", "-o", "out.json"]);
        assert_fails(&out, 2, needles, &o);
    }
    std::fs::write(d.join("nan.json"), r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[NaN]],"B":[[1]],"C":[[1]],"D":[[0]]}"#).unwrap();
    let out = run_in(d, &["c2d", "nan.json", "--dt", "0.01", "-o", "out.json"]);
    assert_fails(&out, 2, &["nan.json"], &o);
    // An unwritable output path.
    let bad_out = d.join("no-such-dir").join("out.json");
    let out = run_in(d, &["c2d", &sys, "--dt", "0.01", "-o", bad_out.to_str().unwrap()]);
    assert_fails(&out, 2, &["no-such-dir"], &bad_out);
}

#[test]
fn singular_bilinear_map_is_a_numerical_breakdown() {
    // A pole at s = 2/T = 200 makes I − AT/2 singular: exit 3, no output.
    let dir = tempfile::tempdir().unwrap();
    let text = r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[200]],"B":[[1]],"C":[[1]],"D":[[0]]}"#;
    std::fs::write(dir.path().join("pole.json"), text).unwrap();
    let out = run_in(dir.path(), &["c2d", "pole.json", "--dt", "0.01", "-o", "out.json"]);
    assert_fails(&out, 3, &["pole.json", "I − A·h/2", "singular"], &dir.path().join("out.json"));
}
