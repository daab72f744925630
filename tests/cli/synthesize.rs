//! `xytable synthesize --generalized-plant`: γ-iteration on the reference plants, the design
//! artifact read back, and the exit codes of bad input (2), infeasibility (1) and numerical
//! breakdown (3).

use crate::support::{assert_fails, code, read_json, reference, run_in, stderr};
use std::path::{Path, PathBuf};

/// Writes the reference problem `name/plant.json` (the reference layout) as a
/// `generalized_plant` artifact in `dir`, optionally changing the partition.
fn plant_artifact(dir: &Path, name: &str, partition: Option<(u64, u64)>) -> PathBuf {
    let v = read_json(&reference(&format!("{name}/plant.json")));
    let (nmeas, ncon) =
        partition.unwrap_or((v["nmeas"].as_u64().unwrap(), v["ncon"].as_u64().unwrap()));
    let art = serde_json::json!({
        "kind": "generalized_plant", "schema_version": 1, "dt": v["dt"],
        "A": v["A"], "B": v["B"], "C": v["C"], "D": v["D"],
        "nmeas": nmeas, "ncon": ncon,
    });
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(&art).unwrap()).unwrap();
    path
}

fn number(v: &serde_json::Value, ptr: &str) -> f64 {
    v.pointer(ptr).and_then(|x| x.as_f64()).unwrap_or_else(|| panic!("{ptr} in {v}"))
}

#[test]
fn b_2dof_wuconst_design_matches_sb10ad_and_is_verified() {
    let dir = tempfile::tempdir().unwrap();
    let p = plant_artifact(dir.path(), "b_2dof_wuconst", None);
    let out = dir.path().join("design.json");
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let d = read_json(&out);
    assert_eq!(d["kind"], "design");
    // SB10AD bisection to 1e-9 (slycot 0.7.1): out_hinf_tight.json gamma_opt.
    let want = number(&read_json(&reference("b_2dof_wuconst/out_hinf_tight.json")), "/gamma_opt");
    let gamma = number(&d, "/gamma");
    let lower = number(&d, "/gamma_lower");
    assert!((gamma - want).abs() <= 2e-4 * want, "γ {gamma} vs {want}");
    assert!(lower < want && want <= gamma * (1.0 + 1e-9), "[{lower}, {gamma}] ∌ {want}");
    assert!(gamma - lower <= 1e-4 * gamma);
    let delivered = number(&d, "/gamma_delivered");
    assert!((delivered - 1.05 * gamma).abs() <= 1e-12 * gamma);
    assert!(number(&d, "/closed_loop/norm") <= delivered * (1.0 + 1e-3));
    assert!(number(&d, "/closed_loop/max_pole") < 0.0);
    assert_eq!(d["design_domain"], "continuous");
    let k = &d["controller"];
    assert_eq!(k["kind"], "statespace");
    // The central controller has the plant's order; it maps 2 measurements to 1 control.
    assert_eq!(k["A"].as_array().unwrap().len(), 8);
    assert_eq!(k["D"].as_array().unwrap().len(), 1);
    assert_eq!(k["D"][0].as_array().unwrap().len(), 2);
    let log = d["iterations"].as_array().unwrap();
    assert!(log.iter().any(|s| s["feasible"] == false), "the log has infeasible steps");
    assert_eq!(d["provenance"]["inputs"][0]["sha256"].as_str().unwrap().len(), 64);
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/design.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).expect("design schema compiles");
    let errors: Vec<String> = validator.iter_errors(&d).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "design.json against schemas/design.schema.json: {errors:?}");
    // Deterministic: the same run writes the same bytes.
    let out2 = dir.path().join("design2.json");
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out2.to_str().unwrap()],
    );
    assert_eq!(code(&r), 0);
    let a = std::fs::read_to_string(&out).unwrap();
    let b = std::fs::read_to_string(&out2).unwrap().replace("design2.json", "design.json");
    assert_eq!(a, b);
}

/// tests/fixtures/gp_belts08.json (see tests/fixtures/README.md): hinfsyn at 3823d03
/// reported γ_opt = 0.894096 and, its central controllers not verifying at 1.05, 1.1 and
/// 1.2·γ_opt (‖Fl(P, K)‖∞ ≈ 1.183–1.186), delivered one at 1.4·γ_opt with a warning. No
/// controller does better than the Parrott row bound max_ω σ̄(Π⊥P11(jω)) = 1.1826228 at
/// 27.873 rad/s (numpy 2.4.6 from P's frequency response), and SB10AD's controller at
/// γ = 1.1826 (slycot 0.7.1) achieves 1.18262285 (AB13DD): γ_opt = 1.182623 to 1e-7.
#[test]
fn lightly_damped_plant_gamma_opt_is_not_below_the_parrott_bound() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("gp_belts08.json");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/gp_belts08.json"), &p)
        .unwrap();
    let out = dir.path().join("design.json");
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert!(!stderr(&r).contains("did not verify"), "{}", stderr(&r));
    let d = read_json(&out);
    let (gamma, lower) = (number(&d, "/gamma"), number(&d, "/gamma_lower"));
    assert!(lower <= 1.18262285 && gamma >= 1.1826228, "[{lower}, {gamma}]");
    assert!(gamma - lower <= 1e-4 * gamma);
    assert_eq!(d["warnings"].as_array().unwrap().len(), 0, "{}", d["warnings"]);
    let delivered = number(&d, "/gamma_delivered");
    assert!((delivered - 1.05 * gamma).abs() <= 1e-12 * gamma);
    let norm = number(&d, "/closed_loop/norm");
    assert!(norm <= delivered * (1.0 + 1e-3) && norm >= 1.1826228 * (1.0 - 1e-9), "{norm}");
    assert!(number(&d, "/closed_loop/max_pole") < 0.0);
}

#[test]
fn partition_that_does_not_fit_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("design.json");
    let p = plant_artifact(dir.path(), "a_mixsens", Some((3, 1)));
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert_fails(&r, 2, &["a_mixsens.json", ".nmeas"], &out);
    let p = plant_artifact(dir.path(), "a_mixsens", Some((1, 2)));
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert_fails(&r, 2, &[".ncon"], &out);
}

#[test]
fn wrong_kind_and_missing_source_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("design.json");
    let p = dir.path().join("ss.json");
    std::fs::write(
        &p,
        r#"{"kind":"statespace","schema_version":1,"dt":null,"A":[[-1]],"B":[[1]],"C":[[1]],"D":[[0]]}"#,
    )
    .unwrap();
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert_fails(&r, 2, &["ss.json", ".kind", "generalized_plant"], &out);
    let r = run_in(dir.path(), &["synthesize", "-o", out.to_str().unwrap()]);
    assert_fails(&r, 2, &["--generalized-plant"], &out);
}

#[test]
fn violated_assumption_is_bad_input_naming_it() {
    // D21 = 0: the measurement is noise-free.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("design.json");
    let p = dir.path().join("p.json");
    std::fs::write(
        &p,
        r#"{"kind":"generalized_plant","schema_version":1,"dt":null,"A":[[-1]],"B":[[1,1]],
            "C":[[1],[0],[1]],"D":[[0,0],[0,1],[0,0]],"nmeas":1,"ncon":1}"#,
    )
    .unwrap();
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert_fails(&r, 2, &["D21", "full row rank"], &out);
}

#[test]
fn infeasible_below_gamma_max_is_a_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("design.json");
    let p = plant_artifact(dir.path(), "a_mixsens", None);
    // γ_opt = 0.9234 (SB10AD): nothing achieves 0.9.
    let r = run_in(
        dir.path(),
        &[
            "synthesize",
            "--generalized-plant",
            p.to_str().unwrap(),
            "--gamma-max",
            "0.9",
            "-o",
            out.to_str().unwrap(),
        ],
    );
    assert_fails(&r, 1, &["no H∞ controller with γ ≤ 0.9", "positive semidefinite"], &out);
}

#[test]
fn overflowing_plant_is_a_numerical_breakdown() {
    // Entries of 1e200 square to +∞ in the Hamiltonians: no result can be trusted.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("design.json");
    let p = dir.path().join("p.json");
    std::fs::write(
        &p,
        r#"{"kind":"generalized_plant","schema_version":1,"dt":null,"A":[[-1e200]],"B":[[1e200,1]],
            "C":[[1e200],[0],[1]],"D":[[0,0],[0,1],[1,0]],"nmeas":1,"ncon":1}"#,
    )
    .unwrap();
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert_fails(&r, 3, &["numerical breakdown"], &out);
}

#[test]
fn discrete_plant_is_designed_through_the_bilinear_map() {
    // a_mixsens mapped by Tustin at 0.01 s: ‖·‖∞ is invariant, so γ_opt stays 0.92339934
    // (SB10AD on the continuous plant) within the bracket tolerance.
    let dir = tempfile::tempdir().unwrap();
    let v = read_json(&reference("a_mixsens/plant.json"));
    let m = |k: &str| -> Vec<Vec<f64>> { serde_json::from_value(v[k].clone()).unwrap() };
    let (a, b, c, d) = (m("A"), m("B"), m("C"), m("D"));
    let disc = tustin(&a, &b, &c, &d, 0.01);
    let art = serde_json::json!({
        "kind": "generalized_plant", "schema_version": 1, "dt": 0.01,
        "A": disc.0, "B": disc.1, "C": disc.2, "D": disc.3, "nmeas": 1, "ncon": 1,
    });
    let p = dir.path().join("pd.json");
    std::fs::write(&p, art.to_string()).unwrap();
    let out = dir.path().join("design.json");
    let r = run_in(
        dir.path(),
        &["synthesize", "--generalized-plant", p.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let dj = read_json(&out);
    let gamma = number(&dj, "/gamma");
    assert!((gamma - 0.92339934).abs() <= 2e-4 * 0.92339934, "{gamma}");
    assert_eq!(dj["design_domain"], "bilinear");
    assert_eq!(dj["controller"]["dt"], 0.01);
    assert!(number(&dj, "/closed_loop/max_pole") < 1.0);
    assert!(number(&dj, "/closed_loop/norm") <= number(&dj, "/gamma_delivered") * (1.0 + 1e-3));
}

type Rows = Vec<Vec<f64>>;

/// Test-side Tustin map (α = 2/T, symmetric √(2α) form): Ad = (αI − A)⁻¹(αI + A),
/// Bd = √(2α)(αI − A)⁻¹B, Cd = √(2α)C(αI − A)⁻¹, Dd = D + C(αI − A)⁻¹B.
fn tustin(a: &Rows, b: &Rows, c: &Rows, d: &Rows, dt: f64) -> (Rows, Rows, Rows, Rows) {
    use nalgebra::DMatrix;
    let to = |r: &Rows| DMatrix::from_fn(r.len(), r[0].len(), |i, j| r[i][j]);
    let back = |m: &DMatrix<f64>| -> Rows {
        (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
    };
    let (a, b, c, d) = (to(a), to(b), to(c), to(d));
    let n = a.nrows();
    let alpha = 2.0 / dt;
    let m = (DMatrix::identity(n, n) * alpha - &a).try_inverse().unwrap();
    let r = (2.0 * alpha).sqrt();
    let ad = &m * (DMatrix::identity(n, n) * alpha + &a);
    let bd = &m * &b * r;
    let cd = &c * &m * r;
    let dd = &d + &c * &m * &b;
    (back(&ad), back(&bd), back(&cd), back(&dd))
}
