//! `xytable friction`: the estimate on simulated runs of the default plant and of one with
//! 1.3 times its x friction, the compensation derived from it, determinism, and bad input.

use crate::support::{assert_fails, code, examples, read_json, run_in, stderr};
use std::path::Path;

/// Simulates the iteration-0 x campaign (legs and legs reversed, spring 1, y = 0) of `plant`
/// into `dir/data` and returns the two records.
fn legs_runs(dir: &Path, plant: &str) -> Vec<String> {
    let campaign = examples("campaigns/friction-x.json");
    let out = run_in(
        dir,
        &[
            "simulate",
            "--plant",
            plant,
            "--campaign",
            campaign.to_str().unwrap(),
            "--out-dir",
            "data",
        ],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let mut runs: Vec<String> = std::fs::read_dir(dir.join("data"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .map(|p| p.strip_prefix(dir).unwrap().display().to_string())
        .collect();
    runs.sort();
    assert_eq!(runs.len(), 2, "{runs:?}");
    runs
}

fn plant_with_x_friction(dir: &Path, scale: f64) -> String {
    let text = std::fs::read_to_string(examples("xytable.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let f = &mut v["x"]["friction_mean_n"];
    for w in f.as_array_mut().unwrap() {
        *w = serde_json::json!(w.as_f64().unwrap() * scale);
    }
    std::fs::write(dir.join("plant.json"), serde_json::to_string(&v).unwrap()).unwrap();
    "plant.json".into()
}

#[test]
fn estimates_the_level_ripple_and_period_the_plant_file_sets() {
    // The plant: two slides of 17.5 N each (W = 35 N), ripple 0.2, period 0.15 m. The
    // estimate's standard deviations are 0.06 % of W, 0.002 and 1e-4 m: what is left is the
    // bias of the kernel smoothing and the camera quantisation, measured at −0.7 … −0.1 %
    // over friction 0.7 … 1.3 times (README, "Friction"). The tolerances are 3 times that.
    for scale in [1.0, 1.3] {
        let dir = tempfile::tempdir().unwrap();
        let plant = plant_with_x_friction(dir.path(), scale);
        let runs = legs_runs(dir.path(), &plant);
        let mut args = vec!["friction", "--axis", "x", "-o", "f.json"];
        args.extend(runs.iter().map(String::as_str));
        let out = run_in(dir.path(), &args);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let f = read_json(&dir.path().join("f.json"));
        let w = f["coulomb_n"].as_f64().unwrap();
        let want = 35.0 * scale;
        assert!((w / want - 1.0).abs() < 0.02, "×{scale}: W = {w}, plant {want}");
        let ripple = f["ripple"].as_f64().unwrap();
        assert!((ripple - 0.2).abs() < 0.01, "×{scale}: ripple {ripple}");
        let period = f["ripple_period_m"].as_f64().unwrap();
        assert!((period / 0.15 - 1.0).abs() < 0.01, "×{scale}: period {period}");
        assert_eq!(f["latency_samples"], 1, "the camera's one frame");
        // The compensation: 0.9 of the level by default, the ripple kept, the ramp.
        let c = &f["compensation"];
        assert!((c["level_n"].as_f64().unwrap() - 0.9 * w).abs() <= 1e-12 * w);
        assert_eq!(c["ripple"].as_f64().unwrap(), ripple);
        assert_eq!(c["ramp_m_per_s"].as_f64().unwrap(), 0.05);
        assert!(f["warnings"].as_array().unwrap().is_empty(), "{}", f["warnings"]);
    }
}

/// A y axis whose first loop rings (every mass ×0.85 and two camera frames: the linearised
/// first loop keeps ζ ≈ 0.023 at 39 rad/s, inside the family's ranges) slows its legs
/// below `v_min` every few tenths of a second, so no 0.8 s kernel fits inside a leg of one
/// of the directions. Without `--window` the stage takes the 0.6 s kernel, says so, records
/// it, and still finds the plant's level, ripple, period and latency; a window given is used
/// alone, and with 0.8 s the records are refused naming them.
#[test]
fn a_ringing_first_loop_gets_a_shorter_kernel_unless_a_window_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(examples("xytable.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for axis in ["x", "y"] {
        for (k, m) in v[axis].as_object_mut().unwrap().iter_mut() {
            if k.starts_with("m_") {
                *m = serde_json::json!(m.as_f64().unwrap() * 0.85);
            }
        }
    }
    v["sensor"]["latency_samples"] = serde_json::json!(2);
    std::fs::write(dir.path().join("plant.json"), serde_json::to_string(&v).unwrap()).unwrap();
    let campaign = examples("campaigns/friction-y.json");
    let args = ["simulate", "--plant", "plant.json", "--campaign", campaign.to_str().unwrap()];
    let out = run_in(dir.path(), &[&args[..], &["--out-dir", "data"]].concat());
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let runs = ["data/y-k2135.5-legs.csv", "data/y-k2135.5-legs-reversed.csv"];
    let out =
        run_in(dir.path(), &[&["friction", "--axis", "y", "-o", "f.json"][..], &runs].concat());
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stderr(&out).contains("estimated with a 0.6 s kernel"), "{}", stderr(&out));
    let f = read_json(&dir.path().join("f.json"));
    crate::schemas::assert_valid("friction", &f);
    assert_eq!(f["method"]["window_s"], serde_json::json!(0.6));
    // The plant's y: 8 N, ripple 0.25, period 0.11 m, two frames. Measured: −1.3 %, +0.009,
    // −1e-5 m (the shorter kernel lets more of the ringing in than the default plant's
    // −0.3 %); the tolerances are about twice that.
    let level = f["coulomb_n"].as_f64().unwrap();
    assert!((level - 8.0).abs() < 0.03 * 8.0, "{level}");
    assert!((f["ripple"].as_f64().unwrap() - 0.25).abs() < 0.03, "{}", f["ripple"]);
    assert!(
        (f["ripple_period_m"].as_f64().unwrap() - 0.11).abs() < 0.003,
        "{}",
        f["ripple_period_m"]
    );
    assert_eq!(f["latency_samples"], serde_json::json!(2));
    let args = ["friction", "--axis", "y", "--window", "0.8", "-o", "g.json"];
    let out = run_in(dir.path(), &[&args[..], &runs].concat());
    assert_eq!(code(&out), 2, "{}", stderr(&out));
    assert!(stderr(&out).contains(runs[0]) && stderr(&out).contains(runs[1]), "{}", stderr(&out));
    assert!(!dir.path().join("g.json").exists());
}

/// A y first loop that blends its motor encoder in (weight 0.4) leaves the latency unsure:
/// 2 samples fit its records best (measured), and the Coulomb level comes out 3 % low. With
/// the camera's latency taken from another estimate (`--latency-from`, as the pipeline takes
/// x's) the level is the plant's 8 N (measured 7.998 N on the pipeline's y records; the
/// tolerance is the 0.3 % of the camera-only loop's estimate, README "Friction").
#[test]
fn the_latency_may_come_from_another_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut v = read_json(&examples("xytable.json"));
    v["first_loop"]["y"]["encoder_weight"] = serde_json::json!(0.4);
    std::fs::write(d.join("plant.json"), v.to_string()).unwrap();
    let campaign = examples("campaigns/friction-y.json");
    let args = ["simulate", "--plant", "plant.json", "--campaign", campaign.to_str().unwrap()];
    let out = run_in(d, &[&args[..], &["--out-dir", "data"]].concat());
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let runs = ["data/y-k2135.5-legs.csv", "data/y-k2135.5-legs-reversed.csv"];
    let friction = |extra: &[&str], o: &str| {
        let out = run_in(d, &[&["friction", "--axis", "y"][..], extra, &["-o", o], &runs].concat());
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        read_json(&d.join(o))
    };
    let auto = friction(&[], "auto.json");
    assert_eq!(auto["latency_samples"], 2);
    let one = friction(&["--latency-samples", "1"], "one.json");
    let from = friction(&["--latency-from", "one.json"], "from.json");
    for f in [&one, &from] {
        assert_eq!(f["latency_samples"], 1);
        assert_eq!(f["latency_estimated"], false);
        let level = f["coulomb_n"].as_f64().unwrap();
        assert!((level - 8.0).abs() < 0.003 * 8.0, "{level}");
    }
    assert_eq!(from["coulomb_n"], one["coulomb_n"]);
    let inputs = from["provenance"]["inputs"].as_array().unwrap();
    assert!(inputs.iter().any(|i| i["path"] == "one.json"), "{inputs:?}");
    // Not both.
    let args = ["friction", "--axis", "y", "--latency-samples", "1", "--latency-from", "one.json"];
    let out = run_in(d, &[&args[..], &["-o", "both.json"], &runs].concat());
    assert_eq!(code(&out), 2, "{}", stderr(&out));
    assert!(!d.join("both.json").exists());
}

#[test]
fn same_records_give_byte_identical_artifacts() {
    let dir = tempfile::tempdir().unwrap();
    let runs = legs_runs(dir.path(), examples("xytable.json").to_str().unwrap());
    for o in ["a.json", "b.json"] {
        let mut args = vec!["friction", "--axis", "x", "--compensate", "0.8", "-o", o];
        args.extend(runs.iter().map(String::as_str));
        let out = run_in(dir.path(), &args);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
    }
    let (a, b) = (
        std::fs::read(dir.path().join("a.json")).unwrap(),
        std::fs::read(dir.path().join("b.json")).unwrap(),
    );
    // The provenance records the command, which names the output: compare without it.
    let strip = |bytes: &[u8]| {
        let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
        v["provenance"]["command"] = serde_json::Value::Null;
        serde_json::to_vec(&v).unwrap()
    };
    assert_eq!(strip(&a), strip(&b));
}

#[test]
fn bad_input_is_refused_with_the_file_and_field_named() {
    let dir = tempfile::tempdir().unwrap();
    let runs = legs_runs(dir.path(), examples("xytable.json").to_str().unwrap());
    // A record in which the axis never moves.
    let text = std::fs::read_to_string(dir.path().join(&runs[0])).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let t = header.split(',').position(|c| c == "t").unwrap();
    let mut still = format!("{header}\n");
    for l in lines.take(3000) {
        let row: Vec<&str> =
            l.split(',').enumerate().map(|(j, v)| if j == t { v } else { "0" }).collect();
        still.push_str(&row.join(","));
        still.push('\n');
    }
    std::fs::write(dir.path().join("still.csv"), still).unwrap();
    let out = run_in(dir.path(), &["friction", "still.csv", "--axis", "x", "-o", "f.json"]);
    assert_fails(&out, 2, &["still.csv", "never move"], &dir.path().join("f.json"));
    // A column that is not there.
    let out = run_in(
        dir.path(),
        &["friction", &runs[0], "--axis", "x", "--force-column", "F_nope", "-o", "f.json"],
    );
    assert_fails(&out, 2, &[&runs[0], "F_nope"], &dir.path().join("f.json"));
    // A share beyond the 1.5 that over-compensation experiments may use.
    let out = run_in(
        dir.path(),
        &["friction", &runs[0], &runs[1], "--axis", "x", "--compensate", "2", "-o", "f.json"],
    );
    assert_fails(&out, 2, &["--compensate", "found 2"], &dir.path().join("f.json"));
    // A latency that is not a number of samples.
    let out = run_in(
        dir.path(),
        &["friction", &runs[0], "--axis", "x", "--latency-samples", "two", "-o", "f.json"],
    );
    assert_fails(&out, 2, &["--latency-samples", "two"], &dir.path().join("f.json"));
}
