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
    // Reference: SLICOT AB09AD via slycot 0.7.1 (tests/fixtures/reference/c_rand20/out_balred8.json).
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

/// tests/fixtures/design_x_iteration1.json: the default XY-table's iteration-1 x design
/// (`make iteration1`: simulate → identify → bound → weights → synthesize --tune-we, 14-state
/// controller at 0.01 s, γ = 0.99992, closed-loop norm 1.04824 with its continuous
/// generalized plant), with the figure data `xy.transfers` and `xy.omega_rad_s` emptied
/// (13.7 kB instead of 85 kB; reduce does not read them). Building it here through the CLI
/// chain would simulate and identify 22 runs (about a minute): too slow for the suite.
fn x_design_fixture(dir: &Path) -> std::path::PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/design_x_iteration1.json");
    let dst = dir.join("design_x.json");
    std::fs::copy(&src, &dst).unwrap();
    dst
}

fn statespace(v: &Value) -> xytable::lti::StateSpace {
    let time = match v["dt"].as_f64() {
        Some(dt) => xytable::lti::TimeBase::Discrete { dt },
        None => xytable::lti::TimeBase::Continuous,
    };
    let m = |k: &str| {
        let d = matrix(&v[k]);
        if d.nrows() == 0 {
            // An empty matrix keeps its other dimension from D.
            let (p, q) = (matrix(&v["D"]).nrows(), matrix(&v["D"]).ncols());
            let n = matrix(&v["A"]).nrows();
            return match k {
                "B" => DMatrix::zeros(n, q),
                "C" => DMatrix::zeros(p, n),
                _ => DMatrix::zeros(n, n),
            };
        }
        d
    };
    xytable::lti::StateSpace::new(m("A"), m("B"), m("C"), matrix(&v["D"]), time).unwrap()
}

/// max σ of the closed loop of the design's continuous plant with the discrete controller
/// `k` mapped by the inverse Tustin map, over 3000 log-spaced points in [1e-3, 1e4] rad/s,
/// and whether every closed-loop pole is in the open left half plane. Independent of the
/// norms module (a grid: a lower bound of ‖T_zw‖∞).
fn closed_loop_on_grid(design: &Value, k: &Value) -> (f64, bool) {
    let gp = &design["generalized_plant"];
    let p = statespace(gp);
    let kc = xytable::lti::discretize::d2c_tustin(&statespace(k), None).unwrap();
    let (nmeas, ncon) =
        (gp["nmeas"].as_u64().unwrap() as usize, gp["ncon"].as_u64().unwrap() as usize);
    let cl = xytable::lti::connect::lft_lower(&p, &kc, nmeas, ncon).unwrap();
    let stable = xytable::lti::poles::poles(&cl).unwrap().iter().all(|l| l.re < 0.0);
    let w: Vec<f64> = (0..3000).map(|i| 10f64.powf(-3.0 + 7.0 * i as f64 / 2999.0)).collect();
    let peak = xytable::lti::freq::freqresp(&cl, &w)
        .iter()
        .map(|g| g.singular_values()[0])
        .fold(0.0, f64::max);
    (peak, stable)
}

#[test]
fn auto_reduces_the_default_x_controller_to_at_most_12_states_within_5_percent() {
    let dir = tempfile::tempdir().unwrap();
    x_design_fixture(dir.path());
    let args = ["reduce", "design_x.json", "--auto", "-o", "k.json"];
    let out = run_in(dir.path(), &args);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let k = read_json(&dir.path().join("k.json"));
    let design = read_json(&dir.path().join("design_x.json"));
    assert_eq!(k["kind"], "controller");
    let order = k["A"].as_array().unwrap().len();
    let r = &k["reduction"];
    assert_eq!(r["order"].as_u64(), Some(order as u64));
    assert_eq!(r["order_from"].as_u64(), Some(14));
    assert!(order <= 12, "--auto reached {order} states");
    // The method is recorded and reported.
    let (method, weighting) = (r["method"].as_str().unwrap(), r["weighting"].as_str().unwrap());
    let err = stderr(&out);
    assert!(err.contains(&format!("by {method}")) && err.contains(weighting), "{err}");
    // γ within 5 % of the full order's, checked independently on a grid: the full-order
    // peak is a lower bound of its norm, so `1.05 × full` here is no looser than the tool's.
    let (full, full_stable) = closed_loop_on_grid(&design, &design["controller"]);
    assert!(full_stable);
    // The design's own closed-loop check, 1.048240419401924 (flat peak at 8.94 rad/s; the
    // grid's resolution costs < 1e-5 relative there).
    let full_design = design["closed_loop"]["norm"].as_f64().unwrap();
    assert!((full - full_design).abs() <= 1e-5 * full_design, "{full} vs {full_design}");
    let gamma = k["gamma"].as_f64().unwrap();
    let (peak, stable) = closed_loop_on_grid(&design, &k);
    assert!(stable, "the reduced controller's closed loop is unstable");
    assert!(gamma <= 1.05 * full, "γ = {gamma} > 1.05 × {full}");
    // The reported γ is the closed-loop norm: the grid can only find less (to 1e-9), and
    // finds the peak to its resolution (3000 points over 7 decades: 1e-3 relative for a
    // peak of relative width ≥ 0.1).
    assert!(peak <= gamma * (1.0 + 1e-9), "grid {peak} > reported γ {gamma}");
    assert!(peak >= gamma * (1.0 - 1e-3), "grid {peak} ≪ reported γ {gamma}");
    // What is written validates against schemas/controller.schema.json.
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/controller.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).unwrap();
    let errors: Vec<String> = validator.iter_errors(&k).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "{errors:#?}");
}

#[test]
fn spa_keeps_the_dc_gain_of_c_rand20() {
    let dir = tempfile::tempdir().unwrap();
    let input = c_rand20_artifact(dir.path());
    let args = ["reduce", "sys.json", "--order", "8", "--method", "spa", "-o", "red.json"];
    let out = run_in(dir.path(), &args);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let red = read_json(&dir.path().join("red.json"));
    assert_eq!(red["reduction"]["method"], "spa");
    assert_eq!(red["reduction"]["weighting"], "none");
    assert_eq!(red["A"].as_array().unwrap().len(), 8);
    // G(0) kept: residualisation is exact at s = 0 (to the rounding of the projection, and
    // the JSON round trip of shortest-representation floats is exact).
    let full = read_json(&input);
    let (g0, r0) = (response(&full, 0.0), response(&red, 0.0));
    assert!((g0 - r0).norm() <= 1e-12 * g0.norm(), "G(0) = {g0}, G8(0) = {r0}");
    // The bound is the same as truncation's (AB09AD's `error_bound_2sum`).
    let bound_ref =
        read_json(&reference("c_rand20/out_balred8.json"))["error_bound_2sum"].as_f64().unwrap();
    let bound = red["reduction"]["error_bound"].as_f64().unwrap();
    assert!((bound - bound_ref).abs() <= 1e-7 * bound_ref);
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/statespace.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).unwrap();
    let errors: Vec<String> = validator.iter_errors(&red).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "{errors:#?}");
}

#[test]
fn bad_method_and_weighting_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    c_rand20_artifact(dir.path());
    let out_path = dir.path().join("out.json");
    let args = ["reduce", "sys.json", "--order", "8", "--method", "foo", "-o", "out.json"];
    let out = run_in(dir.path(), &args);
    assert_fails(&out, 2, &["--method", "foo", "truncation", "spa"], &out_path);
    let args = ["reduce", "sys.json", "--order", "8", "--weighting", "bar", "-o", "out.json"];
    let out = run_in(dir.path(), &args);
    assert_fails(&out, 2, &["--weighting", "bar", "closed-loop"], &out_path);
    // The closed-loop weighting needs a design (its generalized plant).
    let args =
        ["reduce", "sys.json", "--order", "8", "--weighting", "closed-loop", "-o", "out.json"];
    let out = run_in(dir.path(), &args);
    assert_fails(&out, 2, &["sys.json", "--weighting", "design"], &out_path);
}

#[test]
fn auto_without_weighting_tries_truncation_then_spa_on_the_default_x_design() {
    let dir = tempfile::tempdir().unwrap();
    x_design_fixture(dir.path());
    let design = read_json(&dir.path().join("design_x.json"));
    let (full, _) = closed_loop_on_grid(&design, &design["controller"]);
    for (method, extra) in [("truncation", None), ("spa", Some("spa"))] {
        let mut args =
            vec!["reduce", "design_x.json", "--auto", "--weighting", "none", "-o", "k.json"];
        if let Some(m) = extra {
            args.extend(["--method", m]);
        }
        let out = run_in(dir.path(), &args);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let k = read_json(&dir.path().join("k.json"));
        let r = &k["reduction"];
        assert_eq!((r["method"].as_str(), r["weighting"].as_str()), (Some(method), Some("none")));
        assert!(stderr(&out).contains(&format!("by {method}")), "{}", stderr(&out));
        // Whatever order it reaches (13 of 14 either way on this design), the closed loop
        // meets the criterion by the independent grid.
        let gamma = k["gamma"].as_f64().unwrap();
        let (peak, stable) = closed_loop_on_grid(&design, &k);
        assert!(stable && gamma <= 1.05 * full && peak <= gamma * (1.0 + 1e-9), "{gamma} {peak}");
    }
}
