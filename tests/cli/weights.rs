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

/// The pipeline fixture's model with a torsion-like resonance as its low-order part:
/// `G(s) = ω²/(s² + 2ζω s + ω²)` at ω = 24 rad/s, ζ = 0.02 (ZOH at the model's sample time),
/// and that system.
fn resonant_model() -> (serde_json::Value, xytable::lti::StateSpace) {
    use xytable::linalg::Mat;
    use xytable::lti::{StateSpace, TimeBase};
    let mut m: serde_json::Value =
        serde_json::from_str(&crate::catalogue::pipeline().model).unwrap();
    let dt = m["dt"].as_f64().unwrap();
    let (w, z) = (24.0, 0.02);
    let g = StateSpace::new(
        Mat::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]),
        Mat::from_row_slice(2, 1, &[0.0, w * w]),
        Mat::from_row_slice(1, 2, &[1.0, 0.0]),
        Mat::zeros(1, 1),
        TimeBase::Continuous,
    )
    .unwrap();
    let g = xytable::lti::discretize::c2d_zoh(&g, dt).unwrap();
    let rows = xytable::io::statespace::matrix_to_rows;
    m["low_order"] = json!({"kind": "statespace", "schema_version": 1, "dt": dt,
        "A": rows(&g.a), "B": rows(&g.b), "C": rows(&g.c), "D": rows(&g.d)});
    (m, g)
}

#[test]
fn weights_damping_search_records_what_the_delivered_controller_does_to_a_resonance() {
    let dir = tempfile::tempdir().unwrap();
    let p = crate::catalogue::pipeline();
    std::fs::write(dir.path().join("b.json"), &p.bound).unwrap();
    let (model, g) = resonant_model();
    write(dir.path(), "m.json", &model);
    // A demand no candidate meets (every resonance must end up above ζ = 0.5): both
    // are tried, the best is kept with a warning, and the stage still succeeds.
    let mut spec = spec_x();
    spec["damping_search"] = json!({"robust_margin_relative": [1.0, 2.0], "required_damping": 0.5});
    write(dir.path(), "spec.json", &spec);
    let args = ["weights", "b.json", "--spec", "spec.json", "--damping-model", "m.json"];
    let out = run_in(dir.path(), &[&args[..], &["-o", "w.json"]].concat());
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stderr(&out).contains("damping search: no robust_margin_relative"), "{}", stderr(&out));
    let w = read_json(&dir.path().join("w.json"));
    let ds = &w["damping_search"];
    assert_eq!(ds["passed"], false);
    assert_eq!(ds["steps"].as_array().unwrap().len(), 2);
    assert_eq!(ds["models"], json!(["m.json"]));
    assert_eq!(w["robust_margin_relative"], ds["chosen_robust_margin_relative"]);
    // Synthesize delivers the design of the chosen step (same weights, same tuning): the
    // recorded retention is 1 + Re(Cfb·G) of its controller at the recorded peak.
    let out = run_in(
        dir.path(),
        &["synthesize", "--bound", "b.json", "--weights", "w.json", "--tune-we", "-o", "d.json"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let d = read_json(&dir.path().join("d.json"));
    let k: xytable::io::statespace::StateSpaceWire =
        serde_json::from_value(d["controller"].clone()).unwrap();
    let k = k.to_statespace().unwrap();
    let chosen = ds["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["robust_margin_relative"] == ds["chosen_robust_margin_relative"])
        .unwrap();
    let worst = &chosen["worst"];
    let omega = worst["frequency_rad_s"].as_f64().unwrap();
    assert!((omega / 24.0 - 1.0).abs() < 0.05, "the resonance's peak: {worst}");
    let kj = xytable::lti::freq::freqresp(&k, &[omega])[0][(0, 1)];
    let gj = xytable::lti::freq::freqresp_siso(&g, &[omega])[0];
    let expected = 1.0 + (-kj * gj).re;
    let got = worst["retention"].as_f64().unwrap();
    assert!(
        (got - expected).abs() < 1e-9,
        "recorded {got}, from the delivered controller {expected}"
    );
    let zeta = worst["model_zeta"].as_f64().unwrap();
    assert!((zeta - 0.02).abs() < 1e-6, "{worst}");
    assert!((worst["predicted_zeta"].as_f64().unwrap() - zeta * got).abs() < 1e-15);
}

/// `weights` on the y test chain's bound and spec (`write_y_spec`), one frame of reference
/// delay.
const Y_WEIGHTS: [&str; 6] = ["weights", "b.json", "--spec", "spec.json", "--reference-delay", "1"];

/// `dir/spec.json`: the y spec (examples/weights-y.json) with `latency_uncertainty_samples`.
fn write_y_spec(dir: &Path, latency: f64) {
    let mut spec = read_json(&examples("weights-y.json"));
    spec["latency_uncertainty_samples"] = json!(latency);
    write(dir, "spec.json", &spec);
}

/// The y chain of one plant up to `weights` with the y spec and `latency` (and the
/// damping search over the identified model): the weights artifact and the stage's stderr.
fn y_weights_with_latency(dir: &Path, plant: &str, latency: f64) -> (serde_json::Value, String) {
    for (signal, out) in [("legs", "id.csv"), ("legs-reversed", "val.csv")] {
        let o = run_in(
            dir,
            &[
                "simulate", "--plant", plant, "--axis", "y", "--spring", "1", "--signal", signal,
                "-o", out,
            ],
        );
        assert_eq!(code(&o), 0, "{}", stderr(&o));
    }
    let o = run_in(
        dir,
        &[
            "identify",
            "id.csv",
            "--validate",
            "val.csv",
            "--axis",
            "y",
            "--input-column",
            "u_y",
            "--output-column",
            "y_m",
            "--decimate",
            "1",
            "--exclude-reversals",
            "0.05",
            "-o",
            "m.json",
        ],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = run_in(dir, &["bound", "m.json", "-o", "b.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    write_y_spec(dir, latency);
    let o = run_in(dir, &[&Y_WEIGHTS[..], &["--damping-model", "m.json", "-o", "w.json"]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    (read_json(&dir.join("w.json")), stderr(&o))
}

/// With `latency_uncertainty_samples` the search records per step the latency its cover
/// tolerates and the predicted tracking improvement over the first loop alone, and a step
/// passes only with both the damping and an improvement ≥ 1. On the default XY-table's y
/// axis one frame more is kept (the cover grows by the first loop's change, ≈ 6 at its
/// 38 rad/s ring); on the lighter y axis of masses ×0.75 no design with it beats the first
/// loop, so the candidates are tried again without it, the note says so, and the artifact
/// records the latency of the chosen step (with this one experiment's bound no design
/// passes there either: the damping alone chooses among the last round's, as it did before
/// the tracking demand).
#[test]
fn weights_latency_demand_is_kept_while_a_design_with_it_beats_the_first_loop() {
    let check_steps = |w: &serde_json::Value| {
        let steps = w["damping_search"]["steps"].as_array().unwrap().clone();
        for s in &steps {
            let t = s["tracking_improvement"].as_f64().unwrap();
            let damped = s["worst"].is_null()
                || s["worst"]["predicted_zeta"].as_f64().unwrap()
                    >= 1.1 * s["worst"]["required_zeta"].as_f64().unwrap();
            assert_eq!(s["passed"], json!(damped && t >= 1.0), "{s}");
        }
        // The chosen step is the passing one predicted to track best, else one of the last
        // round.
        let t = |s: &serde_json::Value| s["tracking_improvement"].as_f64().unwrap();
        let chosen = steps
            .iter()
            .filter(|s| s["passed"] == json!(true))
            .fold(None, |b: Option<&serde_json::Value>, s| match b {
                Some(b) if t(b) >= t(s) => Some(b),
                _ => Some(s),
            })
            .unwrap_or_else(|| steps.last().unwrap());
        assert_eq!(w["latency_uncertainty_samples"], chosen["latency_uncertainty_samples"]);
        steps
    };
    let dir = tempfile::tempdir().unwrap();
    let default_plant = examples("xytable.json");
    let (w1, err) = y_weights_with_latency(dir.path(), default_plant.to_str().unwrap(), 1.0);
    crate::schemas::assert_valid("weights", &w1);
    let steps = check_steps(&w1);
    assert_eq!(w1["latency_uncertainty_samples"], json!(1.0), "{steps:?}");
    assert_eq!(steps[0]["passed"], json!(true), "{steps:?}");
    assert!(!err.contains("tolerates no camera latency"), "{err}");
    let (w0, _) = y_weights_with_latency(dir.path(), default_plant.to_str().unwrap(), 0.0);
    // The latency's error is in the cover: |Wu·Vd| is larger where the first loop with a
    // frame more rings (30–45 rad/s) than without the demand.
    let product = |w: &serde_json::Value, omega: f64| {
        let mag = |k: &str| {
            let tf = &w[k];
            let eval = |c: &serde_json::Value| {
                let c: Vec<f64> =
                    c.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                let s = nalgebra::Complex::new(0.0, omega);
                c.iter().fold(nalgebra::Complex::new(0.0, 0.0), |acc, &a| acc * s + a)
            };
            (eval(&tf["num"]) / eval(&tf["den"])).norm()
        };
        mag("Wu") * mag("Vd")
    };
    assert!(
        product(&w1, 38.0) > 3.0 * product(&w0, 38.0),
        "{} vs {}",
        product(&w1, 38.0),
        product(&w0, 38.0)
    );
    // Iterations ≥ 2 (`--previous`): the model is the two-loop system, for which G_τ is not
    // the first loop's change, so the demand is not applied, and a note says so. (The
    // iteration-1 bound stands in for the two-loop one: only the demand's handling is
    // checked here.)
    let d = dir.path();
    write_y_spec(d, 1.0);
    let previous = [
        &Y_WEIGHTS[..],
        &["--previous", "k.json", "--first-loop-bound", "b.json", "-o", "w2.json"],
    ]
    .concat();
    for args in [
        &["synthesize", "--bound", "b.json", "--weights", "w.json", "--tune-we", "-o", "d.json"][..],
        &["reduce", "d.json", "--auto", "-o", "k.json"],
        &previous,
    ] {
        let o = run_in(d, args);
        assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
        if args[0] == "weights" {
            assert!(stderr(&o).contains("the latency demand (iteration 1's) is not applied"));
        }
    }
    let w2 = read_json(&d.join("w2.json"));
    assert_eq!(w2["latency_uncertainty_samples"], json!(0.0));
    let light = examples("plants/masses-0.75.json");
    let (w, err) = y_weights_with_latency(dir.path(), light.to_str().unwrap(), 1.0);
    crate::schemas::assert_valid("weights", &w);
    let steps = check_steps(&w);
    assert_eq!(w["latency_uncertainty_samples"], json!(0.0), "{steps:?}");
    let with: Vec<_> =
        steps.iter().filter(|s| s["latency_uncertainty_samples"] == json!(1.0)).collect();
    // The first candidate with the latency already tracks worse than the first loop: a
    // larger R would only be more cautious, so the round without the latency follows.
    assert_eq!(with.len(), 1, "{steps:?}");
    assert!(with[0]["tracking_improvement"].as_f64().unwrap() < 1.0, "{steps:?}");
    assert_eq!(steps.len(), 1 + 5, "then every candidate without it: {steps:?}");
    assert!(err.contains("tolerates no camera latency"), "{err}");
}

#[test]
fn weights_damping_search_bad_input_names_the_field_or_flag() {
    let p = crate::catalogue::pipeline();
    let (model, _) = resonant_model();
    let cases: Vec<(serde_json::Value, &[&str], Vec<&str>)> = vec![
        (
            json!({"robust_margin_relative": []}),
            &["--damping-model", "m.json"],
            vec!["spec.json", ".damping_search.robust_margin_relative", "at least one"],
        ),
        (
            json!({"robust_margin_relative": [0.5]}),
            &["--damping-model", "m.json"],
            vec!["spec.json", ".damping_search.robust_margin_relative[0]", "0.5"],
        ),
        (
            json!({"robust_margin_relative": [1.0], "required_damping": 1.5}),
            &["--damping-model", "m.json"],
            vec!["spec.json", ".damping_search.required_damping", "1.5"],
        ),
        (
            json!({"robust_margin_relative": [1.0], "margin": 0.9}),
            &["--damping-model", "m.json"],
            vec!["spec.json", ".damping_search.margin", "0.9"],
        ),
        (
            json!({"robust_margin_relative": [1.0], "model_damping_excess": 1.0}),
            &["--damping-model", "m.json"],
            vec!["spec.json", ".damping_search.model_damping_excess", "1"],
        ),
        (
            serde_json::Value::Null,
            &["--damping-model", "m.json"],
            vec!["--damping-model", "no damping_search"],
        ),
    ];
    for (search, flags, needles) in cases {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("b.json"), &p.bound).unwrap();
        write(dir.path(), "m.json", &model);
        let mut spec = spec_x();
        match search {
            serde_json::Value::Null => {
                spec.as_object_mut().unwrap().remove("damping_search");
            }
            s => spec["damping_search"] = s,
        }
        write(dir.path(), "spec.json", &spec);
        let args =
            [&["weights", "b.json", "--spec", "spec.json"][..], flags, &["-o", "w.json"]].concat();
        let out = run_in(dir.path(), &args);
        assert_fails(&out, 2, &needles, &dir.path().join("w.json"));
    }
    // A model of the two-loop system (input r_x) is refused.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("b.json"), &p.bound).unwrap();
    let mut m = model;
    m["input"] = json!("r_x");
    write(dir.path(), "m.json", &m);
    let spec = examples("weights-x.json");
    let out = run_in(
        dir.path(),
        &[
            "weights",
            "b.json",
            "--spec",
            spec.to_str().unwrap(),
            "--damping-model",
            "m.json",
            "-o",
            "w.json",
        ],
    );
    assert_fails(&out, 2, &["m.json", ".input", "two-loop"], &dir.path().join("w.json"));
}
