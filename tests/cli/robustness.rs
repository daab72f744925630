//! `xytable robustness`: a pass-through controller reproduces the first loop on every
//! sample, shards merged equal the unsharded run, and bad input.

use crate::support::{assert_fails, code, examples, read_json, run_in, stderr};
use std::path::Path;

const PERTURBATIONS: &str = r#"{"kind":"perturbations","schema_version":1,"parameters":[
 {"name":"x friction","paths":["x.friction_mean_n"],"scale_uniform":[0.7,1.3]},
 {"name":"camera latency","paths":["sensor.latency_samples"],"set_choice":[1,2]}]}"#;

/// One case: spring 7 (k = 4.6 kN/m) at y = +0.25 m, the sine test.
const ONE_CASE: &str = r#"{"kind":"campaign","schema_version":1,"seed":1,
 "blocks":[{"axis":"x","springs":[7],"y":[0.25],"signals":["sine"]}]}"#;

/// u = r: the two-loop system is the first loop.
const PASS_THROUGH: &str = r#"{"kind":"controller","schema_version":1,"dt":0.01,"A":[],"B":[],
 "C":[[]],"D":[[1.0,0.0]],"axis":"x","gamma":1.0,"iteration":1}"#;

fn setup(dir: &Path) {
    for (name, text) in [("p.json", PERTURBATIONS), ("c.json", ONE_CASE), ("k.json", PASS_THROUGH)]
    {
        std::fs::write(dir.join(name), text).unwrap();
    }
}

fn robustness(dir: &Path, extra: &[&str]) -> std::process::Output {
    robustness_seeded(dir, "3", extra)
}

/// `xytable robustness` of the set-up with the given seed.
fn robustness_seeded(dir: &Path, seed: &str, extra: &[&str]) -> std::process::Output {
    let plant = examples("xytable.json");
    let mut args = vec![
        "robustness",
        "--plant",
        plant.to_str().unwrap(),
        "--perturbations",
        "p.json",
        "--campaign",
        "c.json",
        "--controller",
        "k.json",
        "--samples",
        "6",
        "--seed",
        seed,
    ];
    args.extend_from_slice(extra);
    run_in(dir, &args)
}

#[test]
fn a_pass_through_controller_is_the_first_loop_on_every_sample() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let out = robustness(dir.path(), &["-o", "r.json", "--svg", "r.svg"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let r = read_json(&dir.path().join("r.json"));
    let samples = r["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 6);
    let mut latencies = std::collections::BTreeSet::new();
    for s in samples {
        // The two-loop run is the first-loop run: improvement 1 to rounding.
        let imp = s["min_improvement"]["x sine"].as_f64().unwrap();
        assert!((imp - 1.0).abs() < 1e-9, "{s}");
        assert_eq!(s["stable"], true, "{s}");
        let f = s["values"]["x friction"].as_f64().unwrap();
        assert!((0.7..=1.3).contains(&f), "{s}");
        latencies.insert(s["values"]["camera latency"].as_i64().unwrap());
    }
    assert_eq!(r["summary"]["stable_share"].as_f64().unwrap(), 1.0);
    assert!(latencies.iter().all(|l| [1, 2].contains(l)), "{latencies:?}");
    let svg = std::fs::read_to_string(dir.path().join("r.svg")).unwrap();
    assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{}", &svg[..40.min(svg.len())]);
}

#[test]
fn shards_merged_equal_the_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    for extra in [
        vec!["-o", "all.json"],
        vec!["--shard", "0/3", "-o", "s0.json"],
        vec!["--shard", "1/3", "-o", "s1.json"],
        vec!["--shard", "2/3", "-o", "s2.json"],
    ] {
        let out = robustness(dir.path(), &extra);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
    }
    // In another order than the shards' numbers.
    let out = run_in(
        dir.path(),
        &["robustness", "--merge", "s2.json", "s0.json", "s1.json", "-o", "merged.json"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let (all, merged) =
        (read_json(&dir.path().join("all.json")), read_json(&dir.path().join("merged.json")));
    assert_eq!(all["samples"], merged["samples"]);
    assert_eq!(all["summary"], merged["summary"]);
    assert_eq!(all["setup_sha256"], merged["setup_sha256"]);
    assert!(merged["warnings"].as_array().unwrap().is_empty(), "{}", merged["warnings"]);
    // A shard missing is said.
    let out =
        run_in(dir.path(), &["robustness", "--merge", "s0.json", "s1.json", "-o", "part.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let part = read_json(&dir.path().join("part.json"));
    let w = part["warnings"].as_array().unwrap();
    assert!(w.iter().any(|w| w.as_str().unwrap().contains("shards missing")), "{w:?}");
}

#[test]
fn bad_input_is_refused_with_the_field_named() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let out = robustness(dir.path(), &["--shard", "3/3", "-o", "r.json"]);
    assert_fails(&out, 2, &["--shard", "3/3"], &dir.path().join("r.json"));
    // A perturbation of a number the plant file does not have.
    std::fs::write(
        dir.path().join("p.json"),
        r#"{"kind":"perturbations","schema_version":1,"parameters":[
 {"name":"nope","paths":["x.no_such_mass_kg"],"scale_uniform":[0.9,1.1]}]}"#,
    )
    .unwrap();
    let out = robustness(dir.path(), &["-o", "r.json"]);
    assert_fails(&out, 2, &["p.json", "x.no_such_mass_kg"], &dir.path().join("r.json"));
    // Shards of different set-ups are not merged.
    setup(dir.path());
    let out = robustness(dir.path(), &["--shard", "0/2", "-o", "a.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let out = robustness_seeded(dir.path(), "4", &["--shard", "1/2", "-o", "b.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let out = run_in(dir.path(), &["robustness", "--merge", "a.json", "b.json", "-o", "m.json"]);
    assert_fails(&out, 2, &["b.json", ".seed", "another set-up"], &dir.path().join("m.json"));
}
