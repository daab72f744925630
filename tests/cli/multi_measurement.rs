//! Controllers that read several measurements (issue 18): a `controller` artifact whose
//! `inputs` name the CSV columns it reads (`r_x, x_m, enc_r_x, enc_l_x`) runs in `simulate`
//! and `evaluate`, is closed by name in the linearised checks, and is refused, naming the file
//! and field, where the plant or a model does not give what it reads.

use crate::support::{assert_fails, code, examples, read_json, run_in, stderr};
use std::path::Path;

/// One case: spring 7 (k = 4.6 kN/m) at y = +0.25 m, the sine test.
const ONE_CASE: &str = r#"{"kind":"campaign","schema_version":1,"seed":1,
 "blocks":[{"axis":"x","springs":[7],"y":[0.25],"signals":["sine"]}]}"#;

fn fixture(name: &str) -> serde_json::Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/export").join(name);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The delivered x controller of the export fixtures with the inputs `inputs` (its own two
/// first, as `r_x, x_m`) and the gains `extra` (per further input, on B's and D's columns:
/// B gets `extra[j]` times its x_m column, D `extra[j]` times its x_m entry).
fn padded_controller(dir: &Path, name: &str, inputs: &[&str], extra: &[f64]) -> String {
    let mut k = fixture("controller_x.json");
    for (m, col) in [("B", 1), ("D", 1)] {
        for row in k[m].as_array_mut().unwrap() {
            let r = row.as_array_mut().unwrap();
            let base = r[col].as_f64().unwrap();
            for g in extra {
                r.push(serde_json::json!(g * base));
            }
        }
    }
    k["inputs"] = serde_json::json!(inputs);
    k.as_object_mut().unwrap().remove("provenance");
    std::fs::write(dir.join(name), serde_json::to_string(&k).unwrap()).unwrap();
    name.to_string()
}

fn evaluate(dir: &Path, plant: &str, k: &str, out: &str, more: &[&str]) -> std::process::Output {
    let args = ["evaluate", "--plant", plant, "--campaign", "c.json", "--controller", k];
    run_in(dir, &[&args[..], &["--linear-y", "0.25", "-o", out], more].concat())
}

/// Identifies the camera and both encoders together on two experiments (spring 7 at
/// y = ±0.25 m, legs and reversed legs) and bounds them per channel into `dir/b.json`.
fn channel_bound(d: &Path, plant: &str) {
    let mut models = Vec::new();
    for y in ["0.25", "-0.25"] {
        let (run, val, m) = (format!("id{y}.csv"), format!("val{y}.csv"), format!("m{y}.json"));
        for (signal, out) in [("legs", &run), ("legs-reversed", &val)] {
            let o = run_in(
                d,
                &[
                    "simulate", "--plant", plant, "--spring", "7", "--y", y, "--signal", signal,
                    "-o", out,
                ],
            );
            assert_eq!(code(&o), 0, "{}", stderr(&o));
        }
        let o = run_in(
            d,
            &[
                "identify",
                &run,
                "--validate",
                &val,
                "--axis",
                "x",
                "--input-column",
                "u_x",
                "--output-column",
                "x_m,enc_r_x,enc_l_x",
                "--decimate",
                "1",
                "--exclude-reversals",
                "0.05",
                "-o",
                &m,
            ],
        );
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        models.push(m);
    }
    let o = run_in(d, &[&["bound"][..], &[&models[0][..], &models[1]], &["-o", "b.json"]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

#[test]
fn a_controller_reading_the_encoders_runs_and_is_closed_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("c.json"), ONE_CASE).unwrap();
    let plant = examples("xytable.json").display().to_string();
    let camera = padded_controller(d, "k2.json", &["r", "a_m"], &[]);
    let four = ["r_x", "x_m", "enc_r_x", "enc_l_x"];
    let zero = padded_controller(d, "k4.json", &four, &[0.0, 0.0]);
    // A bound of models of every measurement: two experiments, three outputs each.
    channel_bound(d, &plant);
    for k in [&camera, &zero] {
        let o = evaluate(d, &plant, k, &format!("e-{k}"), &["--bound", "b.json"]);
        assert!(code(&o) <= 1, "{k}: {}", stderr(&o));
    }
    let (e2, e4) = (read_json(&d.join("e-k2.json")), read_json(&d.join("e-k4.json")));
    // Zero gains on the encoders: the same runs, sample for sample.
    assert_eq!(e2["cases"][0]["two_loop"], e4["cases"][0]["two_loop"]);
    // The same linearised closed loop, closed by position and by name.
    let lin = |e: &serde_json::Value| -> Vec<(f64, f64, f64)> {
        e["linear"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|l| l["axis"] == "x")
            .map(|l| {
                (
                    l["two_loop"]["figure"].as_f64().unwrap(),
                    l["two_loop_damping"]["zeta"].as_f64().unwrap(),
                    l["margins"]["delay_margin_samples"].as_f64().unwrap_or(f64::NAN),
                )
            })
            .collect()
    };
    let (l2, l4) = (lin(&e2), lin(&e4));
    assert_eq!(l2.len(), l4.len());
    assert!(l2.len() >= 7, "{l2:?}");
    for (a, b) in l2.iter().zip(&l4) {
        // Pole radii and damping from eigenvalues of the same matrices assembled in another
        // order: a few ulps of |z| ≈ 1 times the eigenvalues' condition (≤ 1e3 here).
        assert!((a.0 - b.0).abs() < 1e-10, "{a:?} vs {b:?}");
        assert!((a.1 - b.1).abs() < 1e-7, "{a:?} vs {b:?}");
        // The delay margins from the same loop gain evaluated in another order.
        assert!((a.2 - b.2).abs() <= 1e-6 * a.2.abs() || (a.2.is_nan() && b.2.is_nan()));
    }
    assert_eq!(e4["controllers"][0]["file"], "k4.json");
    // Zero gains on the encoders: the channel margin Σ_k |T_k| ΔG_k is the camera's alone,
    // the same figure by another evaluation order (1e-12 relative).
    let margin = |e: &serde_json::Value| e["certificates"][0]["robust_margin"].as_f64().unwrap();
    let (m2, m4) = (margin(&e2), margin(&e4));
    assert!(m2 > 0.0 && (m2 - m4).abs() <= 1e-12 * m2, "{m2} vs {m4}");
    // The artifact is valid against the controller schema.
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/controller.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).expect("controller schema compiles");
    let k4 = read_json(&d.join("k4.json"));
    let errors: Vec<String> = validator.iter_errors(&k4).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "k4.json against its schema: {errors:?}");
    // A gain on the shaft's twist θ_R − θ_L changes the loop the checks judge.
    let twist = padded_controller(d, "kt.json", &four, &[-0.5, 0.5]);
    let o = evaluate(d, &plant, &twist, "e-kt.json", &[]);
    assert!(code(&o) <= 1, "{}", stderr(&o));
    let et = read_json(&d.join("e-kt.json"));
    let moved = lin(&et).iter().zip(&l2).map(|(a, b)| (a.0 - b.0).abs()).fold(0.0, f64::max);
    assert!(moved > 1e-6, "{moved}");
    // simulate runs it too.
    let o = run_in(
        d,
        &[
            "simulate",
            "--plant",
            &plant,
            "--spring",
            "7",
            "--y",
            "0.25",
            "--signal",
            "sine",
            "--duration",
            "2",
            "--controller",
            &twist,
            "-o",
            "run.csv",
        ],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let sidecar = read_json(&d.join("run.csv.json"));
    assert!(sidecar.to_string().contains("kt.json"), "{sidecar}");
}

#[test]
fn what_a_controller_reads_must_be_measured_and_modelled() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("c.json"), ONE_CASE).unwrap();
    let plant = examples("xytable.json").display().to_string();
    let out = d.join("e.json");
    let four = ["r_x", "x_m", "enc_r_x", "enc_l_x"];
    // Inputs: a column named twice, the position missing, a column nobody measures.
    for (name, inputs, needles) in [
        ("dup.json", ["r_x", "x_m", "enc_r_x", "enc_r_x"], &["dup.json", ".inputs", "twice"][..]),
        (
            "nopos.json",
            ["r_x", "enc_l_x", "enc_r_x", "enc_y2"],
            &["nopos.json", ".inputs", "x_m"][..],
        ),
        ("nope.json", ["r_x", "x_m", "enc_r_x", "enc_q"], &["nope.json", "enc_q"][..]),
    ] {
        let k = padded_controller(d, name, &inputs, &[0.0, 0.0]);
        assert_fails(&evaluate(d, &plant, &k, "e.json", &[]), 2, needles, &out);
    }
    // The plant's encoders switched off.
    let mut p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(examples("xytable.json")).unwrap()).unwrap();
    p["encoders"] = serde_json::json!({"enabled": false});
    std::fs::write(d.join("off.json"), p.to_string()).unwrap();
    let k = padded_controller(d, "k4.json", &four, &[0.0, 0.0]);
    assert_fails(&evaluate(d, "off.json", &k, "e.json", &[]), 2, &["k4.json", "enc_r_x"], &out);
    // A model of the camera alone cannot check a controller that reads the encoders.
    let model = d.join("m.json");
    let o = run_in(
        d,
        &[
            "simulate", "--plant", &plant, "--spring", "7", "--y", "0.25", "--signal", "legs",
            "-o", "id.csv",
        ],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = run_in(
        d,
        &["identify", "id.csv", "--input-column", "u_x", "--output-column", "x_m", "-o", "m.json"],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = evaluate(d, &plant, &k, "e.json", &["--model", model.to_str().unwrap()]);
    assert_fails(&o, 2, &["m.json", ".outputs", "--output-column"], &out);
}

/// The stages after `bound` with several measurements: `weights` fits a channel weight per
/// measurement, `synthesize` designs on the plant with a channel each, `reduce` keeps the
/// controller's columns, `evaluate` runs it; a spec whose channels do not fit is refused.
#[test]
fn weights_synthesize_and_reduce_carry_the_channels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plant = examples("xytable.json").display().to_string();
    channel_bound(d, &plant);
    let spec = examples("weights-x-mm.json").display().to_string();
    let o = run_in(d, &["weights", "b.json", "--spec", &spec, "-o", "w.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let w = read_json(&d.join("w.json"));
    let channels = w["channels"].as_array().unwrap();
    let columns: Vec<&str> = channels.iter().map(|c| c["column"].as_str().unwrap()).collect();
    assert_eq!(columns, ["x_m", "enc_r_x", "enc_l_x"]);
    let m = w["robust_margin"].as_f64().unwrap();
    for c in channels {
        // |Wu Vd_k| ≥ √p m ΔG_k on the dense grid, to the fit's interpolation between points.
        assert!(c["wu_vd_over_cover"]["min_ratio"].as_f64().unwrap() >= 0.99 * m, "{c}");
    }
    assert_eq!(channels[1]["Vn"]["text"], "3e-6");
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/weights.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).expect("weights schema compiles");
    let errors: Vec<String> = validator.iter_errors(&w).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "w.json against its schema: {errors:?}");
    let o = run_in(
        d,
        &["synthesize", "--bound", "b.json", "--weights", "w.json", "--tune-we", "-o", "d.json"],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let design = read_json(&d.join("d.json"));
    let four = ["r_x", "x_m", "enc_r_x", "enc_l_x"];
    assert_eq!(design["controller"]["inputs"], serde_json::json!(four));
    assert_eq!(design["controller"]["B"][0].as_array().unwrap().len(), 4);
    let o = run_in(d, &["reduce", "d.json", "--auto", "-o", "k.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let k = read_json(&d.join("k.json"));
    assert_eq!(k["inputs"], serde_json::json!(four));
    assert!(
        k["A"].as_array().unwrap().len() <= design["controller"]["A"].as_array().unwrap().len()
    );
    std::fs::write(d.join("c.json"), ONE_CASE).unwrap();
    let o = evaluate(d, &plant, "k.json", "e.json", &["--bound", "b.json"]);
    assert!(code(&o) <= 1, "{}", stderr(&o));
    let e = read_json(&d.join("e.json"));
    assert!(e["certificates"][0]["robust_margin"].as_f64().unwrap() > 0.0);
    assert_eq!(e["cases"][0]["two_loop"]["verdict_x"]["verdict"], "stable");
    // A spec without an encoder's noise weight, or naming a channel the bound does not have.
    let mut bad: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&spec).unwrap()).unwrap();
    bad["channels"].as_object_mut().unwrap().remove("enc_l_x");
    std::fs::write(d.join("no-vn.json"), bad.to_string()).unwrap();
    let out = d.join("w2.json");
    let o = run_in(d, &["weights", "b.json", "--spec", "no-vn.json", "-o", "w2.json"]);
    assert_fails(&o, 2, &["no-vn.json", ".channels.enc_l_x.Vn"], &out);
    bad["channels"]["enc_q"] = serde_json::json!({"Vn": "1e-6"});
    bad["channels"]["enc_l_x"] = serde_json::json!({"Vn": "3e-6"});
    std::fs::write(d.join("extra.json"), bad.to_string()).unwrap();
    let o = run_in(d, &["weights", "b.json", "--spec", "extra.json", "-o", "w2.json"]);
    assert_fails(&o, 2, &["extra.json", ".channels.enc_q"], &out);
}
