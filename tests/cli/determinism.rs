//! Determinism (issue 7): every subcommand run twice on the same inputs (same seed) writes
//! byte-identical files — the artifact, its sidecars and its SVG figures.
//!
//! The two runs are in two folders with the same relative command line, so the provenance
//! (which records the command line and the inputs' hashes) must be identical too; every file
//! either run leaves in its folder is compared.

use crate::catalogue::{
    gp_reference, pipeline, plant, run_csv, run_text, spec, CAMPAIGN, CONTROLLER, SYS, SYS_D,
};
use crate::support::{code, run_in, stderr};
use std::collections::BTreeMap;
use std::path::Path;

/// Every file under `dir` with its bytes, by relative path.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// Runs `args` twice, each time in a fresh folder holding `inputs`, expecting exit code
/// `expected`; asserts both folders end up with the same files, byte for byte, and that the
/// command wrote at least `min_outputs` files besides its inputs.
fn twice(inputs: &[(&str, String)], args: &[&str], expected: i32, min_outputs: usize) {
    let run = || {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in inputs {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        let o = run_in(dir.path(), args);
        assert_eq!(code(&o), expected, "xytable {}: {}", args.join(" "), stderr(&o));
        (files(dir.path()), stderr(&o))
    };
    let (a, err_a) = run();
    let (b, err_b) = run();
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "file lists differ");
    for (name, bytes) in &a {
        assert!(bytes == &b[name], "{name} differs between two runs of xytable {}", args.join(" "));
    }
    assert_eq!(err_a, err_b, "stderr differs");
    let written = a.len() - inputs.len();
    assert!(written >= min_outputs, "only {written} outputs: {:?}", a.keys());
}

#[test]
fn determinism_simulate_single_run_with_sidecar() {
    let args = ["simulate", "--plant", "plant.json", "--signal", "ident", "--duration", "3"];
    let args = [&args[..], &["--seed", "7", "-o", "run.csv"]].concat();
    twice(&[("plant.json", plant())], &args, 0, 2);
}

#[test]
fn determinism_simulate_campaign_in_parallel() {
    let campaign = r#"{"kind":"campaign","schema_version":1,"seed":3,"blocks":[
      {"axis":"x","springs":[1,7],"y":["var",0.1],"signals":["ident","ident-reversed"],"duration_s":1},
      {"axis":"y","springs":[7],"signals":["sine"],"duration_s":1}]}"#;
    twice(
        &[("plant.json", plant()), ("c.json", campaign.into())],
        &["simulate", "--plant", "plant.json", "--campaign", "c.json", "--out-dir", "out"],
        0,
        18,
    );
}

#[test]
fn determinism_identify_with_validation_and_figure() {
    twice(
        &[("run.csv", run_csv()), ("val.csv", run_text(1000, 50, 1.0, "\n"))],
        &["identify", "run.csv", "--validate", "val.csv", "--svg", "m.svg", "-o", "m.json"],
        0,
        2,
    );
}

#[test]
fn determinism_bound_with_figure() {
    let p = pipeline();
    twice(
        &[("m1.json", p.model.clone()), ("m2.json", p.model2.clone())],
        &["bound", "m1.json", "m2.json", "--svg", "b.svg", "-o", "b.json"],
        0,
        2,
    );
}

#[test]
fn determinism_weights() {
    twice(
        &[("b.json", pipeline().bound.clone()), ("spec.json", spec())],
        &["weights", "b.json", "--spec", "spec.json", "-o", "w.json"],
        0,
        1,
    );
}

#[test]
fn determinism_synthesize_xy_flow_with_we_tuning() {
    twice(
        &[("b.json", pipeline().bound.clone()), ("w.json", pipeline().weights.clone())],
        &["synthesize", "--bound", "b.json", "--weights", "w.json", "--tune-we", "-o", "d.json"],
        0,
        1,
    );
}

#[test]
fn determinism_synthesize_generalized_plant() {
    twice(
        &[("gp.json", gp_reference())],
        &["synthesize", "--generalized-plant", "gp.json", "-o", "d.json"],
        0,
        1,
    );
}

#[test]
fn determinism_reduce_auto_on_a_design_and_order_on_a_statespace() {
    twice(
        &[("d.json", pipeline().design.clone())],
        &["reduce", "d.json", "--auto", "-o", "k.json"],
        0,
        1,
    );
    twice(&[("s.json", SYS.into())], &["reduce", "s.json", "--order", "2", "-o", "r.json"], 0, 1);
}

#[test]
fn determinism_evaluate_with_plots_models_and_a_verdict() {
    let campaign = CAMPAIGN.replace("\"sine\"", "\"sine\",\"sweep\"");
    let args = [
        "evaluate",
        "--plant",
        "plant.json",
        "--campaign",
        "c.json",
        "--controller",
        "k.json",
        "--model",
        "m.json",
        "--linear-y",
        "0",
        "--plots",
        "plots",
        "-o",
        "e.json",
    ];
    // The pass-through controller leaves the first loop alone: at spring 7 and y = 0.25 m it
    // clips (a warning) but is stable, so evaluate exits 0 or 1 depending on the verdicts;
    // either way both runs must agree, so the expected code is the first run's.
    let inputs = [
        ("plant.json", plant()),
        ("c.json", campaign),
        ("k.json", CONTROLLER.to_string()),
        ("m.json", pipeline().model.clone()),
    ];
    let probe = tempfile::tempdir().unwrap();
    for (name, text) in &inputs {
        std::fs::write(probe.path().join(name), text).unwrap();
    }
    let expected = code(&run_in(probe.path(), &args));
    assert!(expected == 0 || expected == 1, "evaluate exited {expected}");
    twice(&inputs, &args, expected, 3);
}

#[test]
fn determinism_analyze() {
    twice(&[("s.json", SYS.into())], &["analyze", "s.json", "-o", "a.json"], 0, 1);
}

#[test]
fn determinism_c2d_tustin_zoh_and_d2c() {
    twice(&[("s.json", SYS.into())], &["c2d", "s.json", "--dt", "0.01", "-o", "d.json"], 0, 1);
    let zoh = ["c2d", "s.json", "--dt", "0.01", "--method", "zoh", "-o", "d.json"];
    twice(&[("s.json", SYS.into())], &zoh, 0, 1);
    twice(&[("s.json", SYS_D.into())], &["d2c", "s.json", "--prewarp", "10", "-o", "c.json"], 0, 1);
}
