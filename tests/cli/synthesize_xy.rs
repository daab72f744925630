//! `xytable synthesize --bound --weights [--tune-we] [--previous]`: the XY flow on a
//! synthetic bound with a nominal model like reference-design.md's.

use crate::support::{assert_fails, code, examples, read_json, run_in, stderr};
use crate::weights::synthetic_bound;
use serde_json::json;
use std::path::Path;
use xytable::io::statespace::matrix_to_rows;
use xytable::lti::discretize::c2d_tustin;
use xytable::lti::poly::poly_mul;
use xytable::lti::tf::Tf;
use xytable::lti::TimeBase;

/// reference-design.md's nominal x model: poles −2.29 ± 2.14j, −15.6 ± 40.2j, zeros at 84
/// and 274 rad/s (delay, hold, decimation), D ≈ 0.004, unit DC gain; Tustin at 0.02 s.
fn nominal_discrete() -> serde_json::Value {
    let mul = poly_mul;
    let num = mul(&mul(&[0.004, -0.004 * 84.0], &[1.0, -274.0]), &[1.0, 20.0, 198.3]);
    let den = mul(
        &[1.0, 4.58, 2.29f64.powi(2) + 2.14f64.powi(2)],
        &[1.0, 31.2, 15.6f64.powi(2) + 40.2f64.powi(2)],
    );
    let g = Tf::new(num, den, TimeBase::Continuous).unwrap().to_statespace().unwrap();
    let gd = c2d_tustin(&g, 0.02, None).unwrap();
    let rows = matrix_to_rows;
    json!({"kind": "statespace", "schema_version": 1, "dt": 0.02,
           "A": rows(&gd.a), "B": rows(&gd.b), "C": rows(&gd.c), "D": rows(&gd.d)})
}

/// Writes `bound.json` (synthetic, with reference-design.md's nominal) and `w.json`
/// (`xytable weights` with examples/weights-x.json) into `dir`.
pub fn setup(dir: &Path) {
    let mut b = synthetic_bound(0.02);
    b["nominal"] = nominal_discrete();
    std::fs::write(dir.join("bound.json"), b.to_string()).unwrap();
    let spec = examples("weights-x.json");
    let out =
        run_in(dir, &["weights", "bound.json", "--spec", spec.to_str().unwrap(), "-o", "w.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
}

#[test]
fn synthesize_xy_tune_we_reaches_gamma_one() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let out = run_in(
        dir.path(),
        &[
            "synthesize",
            "--bound",
            "bound.json",
            "--weights",
            "w.json",
            "--tune-we",
            "-o",
            "d.json",
        ],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let d = read_json(&dir.path().join("d.json"));
    let gamma = d["gamma"].as_f64().unwrap();
    assert!((0.95..=1.0).contains(&gamma), "γ = {gamma}");
    let xy = &d["xy"];
    eprintln!(
        "tuned We_scale = {}, γ = {gamma}, plant order {}, controller order {}",
        xy["We_scale"], xy["plant_order"], xy["controller_order"]
    );
    assert_eq!(d["controller"]["dt"], 0.01);
    assert_eq!(d["controller"]["inputs"], json!(["r", "a_m"]));
    assert_eq!(d["regularisation"]["weight"], 1e-4);
    assert_eq!(xy["transfers"].as_array().unwrap().len(), 6);
    for t in xy["transfers"].as_array().unwrap() {
        // Each weighted transfer is an entry of Fl(P, K): at most the closed-loop norm.
        let r = t["max_ratio"].as_f64().unwrap();
        assert!(r <= d["closed_loop"]["norm"].as_f64().unwrap() * (1.0 + 1e-9), "{t}");
    }

    // Iteration 2: combine with the delivered controller as the previous one.
    let mut k = d["controller"].clone();
    assert_eq!(d["generalized_plant"]["kind"], "generalized_plant");
    assert!(d.get("combination").is_none());
    k["kind"] = json!("controller");
    k["axis"] = json!("x");
    k["gamma"] = d["gamma"].clone();
    k["iteration"] = json!(1);
    std::fs::write(dir.path().join("k1.json"), k.to_string()).unwrap();
    let out = run_in(
        dir.path(),
        &[
            "synthesize",
            "--bound",
            "bound.json",
            "--weights",
            "w.json",
            "--previous",
            "k1.json",
            "-o",
            "d2.json",
        ],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let d2 = read_json(&dir.path().join("d2.json"));
    assert_eq!(d2["xy"]["iteration"], 2);
    let n1 = d["controller"]["A"].as_array().unwrap().len();
    assert_eq!(d2["controller"]["A"].as_array().unwrap().len(), 2 * n1);
    // The combined design records this iteration's plant and both parts, so that
    // `reduce --auto` can reduce the new part against the plant it was designed for.
    assert_eq!(d2["generalized_plant"]["kind"], "generalized_plant");
    assert_eq!(d2["combination"]["previous"]["A"], k["A"]);
    assert_eq!(d2["combination"]["new"]["outputs"], json!(["u_new"]));
    let out = run_in(dir.path(), &["reduce", "d2.json", "--auto", "-o", "k2.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stderr(&out).contains("the previous controller's"), "{}", stderr(&out));
    let k2 = read_json(&dir.path().join("k2.json"));
    assert_eq!((k2["kind"].as_str(), k2["iteration"].as_u64()), (Some("controller"), Some(2)));
    let order = k2["reduction"]["order"].as_u64().unwrap() as usize;
    assert_eq!(k2["A"].as_array().unwrap().len(), order);
    assert!(order > n1 && order <= 2 * n1, "order {order}, previous {n1}");
    assert_eq!(k2["reduction"]["order_from"].as_u64().unwrap() as usize, 2 * n1);
    // The criterion: within 5 % of the full-order new part's closed-loop norm, which is
    // the design's verified closed-loop norm (same plant, same controller up to the
    // Tustin round trip, exact in exact arithmetic; 1e-6 covers its rounding).
    let full = d2["closed_loop"]["norm"].as_f64().unwrap();
    let g2 = k2["gamma"].as_f64().unwrap();
    assert!(g2 <= 1.05 * full * (1.0 + 1e-6), "γ = {g2}, full order {full}");
    assert!(k2.get("kept_from_iteration").is_none(), "a new design is not a kept one");
    assert_eq!(d2["xy"]["previous_designed_in"], 1);

    // A kept controller (issue 15: kept-controller iterations say so). When the new design
    // is predicted to track worse, synthesize delivers the new part K_new = [1, 0] (no
    // states), so the combined controller is the previous one; reduce records the iteration
    // it was kept from (evaluate copies it into eval.json; the summary and the report say it).
    let mut d3 = d2.clone();
    d3["combination"]["new"]["A"] = json!([]);
    d3["combination"]["new"]["B"] = json!([]);
    d3["combination"]["new"]["C"] = json!([[]]);
    d3["combination"]["new"]["D"] = json!([[1.0, 0.0]]);
    for f in ["A", "B", "C", "D"] {
        d3["controller"][f] = k[f].clone();
    }
    std::fs::write(dir.path().join("kept-design.json"), d3.to_string()).unwrap();
    let out = run_in(dir.path(), &["reduce", "kept-design.json", "--auto", "-o", "kept.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let k3 = read_json(&dir.path().join("kept.json"));
    assert_eq!(k3["kept_from_iteration"], 1, "{k3}");
    assert_eq!(k3["iteration"], 2);

    // A previous controller at another sample time is bad input.
    k["dt"] = json!(0.02);
    std::fs::write(dir.path().join("k2.json"), k.to_string()).unwrap();
    let out = run_in(
        dir.path(),
        &[
            "synthesize",
            "--bound",
            "bound.json",
            "--weights",
            "w.json",
            "--previous",
            "k2.json",
            "-o",
            "d3.json",
        ],
    );
    assert_fails(&out, 2, &["k2.json", ".dt", "0.02"], &dir.path().join("d3.json"));
}

#[test]
fn synthesize_xy_needs_bound_and_weights_together() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_in(dir.path(), &["synthesize", "--bound", "bound.json", "-o", "d.json"]);
    assert_fails(&out, 2, &["--weights"], &dir.path().join("d.json"));
}

/// Well-formed XML (the subset SVG text uses): every start tag is closed in order, attribute
/// values are quoted, `&` only starts an entity, and the root is one `<svg>` element.
fn assert_well_formed_svg(text: &str) {
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"), "root element");
    let mut stack: Vec<String> = Vec::new();
    let mut rest = text;
    let mut roots = 0;
    while let Some(i) = rest.find('<') {
        let body = &rest[..i];
        for (k, _) in body.match_indices('&') {
            let ent = &body[k..];
            assert!(
                ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;", "&#"]
                    .iter()
                    .any(|e| ent.starts_with(e)),
                "bare & in text: {}",
                &ent[..ent.len().min(20)]
            );
        }
        let j = rest[i..].find('>').expect("unterminated tag") + i;
        let tag = &rest[i + 1..j];
        assert_eq!(tag.matches('"').count() % 2, 0, "unbalanced quotes in <{tag}>");
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name.trim()), "mismatched </{name}>");
        } else if !tag.starts_with('?') && !tag.starts_with('!') {
            let name = tag.split_whitespace().next().unwrap().trim_end_matches('/').to_string();
            if stack.is_empty() {
                roots += 1;
            }
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
        rest = &rest[j + 1..];
    }
    assert!(stack.is_empty(), "unclosed: {stack:?}");
    assert_eq!(roots, 1);
}

#[test]
fn weights_and_synthesize_write_their_figures() {
    // Fig. 5.5 (weights against their bounds) and Fig. 5.6 (the six transfers of M against
    // theirs): written when asked, well-formed, byte-identical on a rerun.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    setup(d);
    let spec = examples("weights-x.json");
    let weights = |svg: &str| {
        let args = ["weights", "bound.json", "--spec", spec.to_str().unwrap(), "--svg", svg];
        let out = run_in(d, &[&args[..], &["-o", "w.json"]].concat());
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        std::fs::read_to_string(d.join(svg)).unwrap()
    };
    let a = weights("w1.svg");
    assert_well_formed_svg(&a);
    for needle in ["|Vd|", "sqrt(Φd,max)", "|Wu|", "|TF_u| / F_rms", "|Wu·Vd|", "ΔG,max"] {
        assert!(a.contains(needle), "weights figure lacks {needle}");
    }
    assert_eq!(a, weights("w2.svg"), "deterministic");

    let synth = |svg: &str| {
        let out = run_in(
            d,
            &[
                "synthesize",
                "--bound",
                "bound.json",
                "--weights",
                "w.json",
                "--svg",
                svg,
                "-o",
                "d.json",
            ],
        );
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        std::fs::read_to_string(d.join(svg)).unwrap()
    };
    let m = synth("m1.svg");
    assert_well_formed_svg(&m);
    for name in ["u/r", "u/d", "u/n", "e/r", "e/d", "e/n"] {
        assert!(m.contains(&format!("{name}: peak |M|/bound ")), "transfers figure lacks {name}");
    }
    assert_eq!(m, synth("m2.svg"), "deterministic");
}

#[test]
fn synthesize_xy_bad_input_exits_2_and_a_broken_step_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    setup(d);
    let (bound, weights) = (read_json(&d.join("bound.json")), read_json(&d.join("w.json")));
    let try_with = |b: &serde_json::Value, w: &serde_json::Value, code: i32, needles: &[&str]| {
        std::fs::write(d.join("b.json"), b.to_string()).unwrap();
        std::fs::write(d.join("bad.json"), w.to_string()).unwrap();
        let out = run_in(
            d,
            &["synthesize", "--bound", "b.json", "--weights", "bad.json", "-o", "out.json"],
        );
        assert_fails(&out, code, needles, &d.join("out.json"));
    };
    // A weight that is unstable, or improper, where neither is allowed.
    let mut w = weights.clone();
    w["We"]["den"] = json!([1.0, -1.0]);
    try_with(&bound, &w, 2, &["bad.json", ".We", "unstable"]);
    let mut w = weights.clone();
    w["Wu"]["num"] = json!([1.0, 0.0, 0.0, 0.0]);
    try_with(&bound, &w, 2, &["bad.json", ".Wu", "improper"]);
    // A weight the design does not know.
    let mut w = weights.clone();
    w["Wx"] = w["Vr"].clone();
    try_with(&bound, &w, 2, &["bad.json", "Wx"]);
    // Mismatched sample times: the nominal model's against the bound's.
    let mut b = bound.clone();
    b["nominal"]["dt"] = json!(0.01);
    try_with(&b, &weights, 2, &["b.json", ".nominal.dt", "0.01", "0.02"]);
    // A nominal model whose partition does not fit the SISO design (2 inputs).
    let mut b = bound.clone();
    b["nominal"] = json!({"kind": "statespace", "schema_version": 1, "dt": 0.02,
        "A": [[0.5]], "B": [[1.0, 1.0]], "C": [[1.0]], "D": [[0.0, 0.0]]});
    try_with(&b, &weights, 2, &["b.json", ".nominal", "SISO"]);
    // A pole at z = −1 has no continuous-time counterpart: the inverse Tustin map breaks.
    let mut b = bound.clone();
    b["nominal"] = json!({"kind": "statespace", "schema_version": 1, "dt": 0.02,
        "A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]});
    try_with(&b, &weights, 3, &["numerical breakdown", "inverse Tustin", "z = −1"]);
    // A previous controller of the wrong shape (one input).
    let k = json!({"kind": "controller", "schema_version": 1, "dt": 0.01, "A": [], "B": [],
        "C": [[]], "D": [[1.0]], "axis": "x", "gamma": 1.0, "iteration": 1});
    std::fs::write(d.join("k.json"), k.to_string()).unwrap();
    let out = run_in(
        d,
        &[
            "synthesize",
            "--bound",
            "bound.json",
            "--weights",
            "w.json",
            "--previous",
            "k.json",
            "-o",
            "out.json",
        ],
    );
    assert_fails(&out, 2, &["k.json"], &d.join("out.json"));
}
