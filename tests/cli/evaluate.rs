//! `xytable evaluate`: metrics, the stability verdict on known-stable and known-unstable
//! loops, the exit code of a negative verdict, and bad input.

use crate::support::{assert_fails, code, examples, read_json, run_in, stderr};
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

/// One case: spring 7 (k = 4.6 kN/m) at y = +0.25 m, the sine test: the worst case of
/// plant-model.md.
const ONE_CASE: &str = r#"{"kind":"campaign","schema_version":1,"seed":1,
 "blocks":[{"axis":"x","springs":[7],"y":[0.25],"signals":["sine"]}]}"#;

fn plant_with_omega0x(dir: &Path, omega0: f64) -> String {
    let text = std::fs::read_to_string(examples("xytable.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["first_loop"]["x"]["omega0_rad_s"] = serde_json::json!(omega0);
    // Friction off: with Coulomb friction the slides stick and arrest the small torsion
    // oscillation, so the nonlinear loop at ω0x = 5 comes to rest (measured: ≤ 1 mm of
    // motion at the end of the hold) although its linearisation is unstable.
    v["friction"] = serde_json::json!(false);
    write(dir, "plant.json", &serde_json::to_string(&v).unwrap())
}

fn static_controller(dir: &Path, name: &str, kr: f64, ka: f64) -> String {
    write(
        dir,
        name,
        &format!(
            r#"{{"kind":"controller","schema_version":1,"dt":0.01,"A":[],"B":[],"C":[[]],
 "D":[[{kr},{ka}]],"axis":"x","gamma":1.0,"iteration":1}}"#
        ),
    )
}

#[test]
fn first_loop_verdict_is_stable_at_3_and_unstable_at_5_rad_s() {
    // plant-model.md: at k = 4.6 kN/m, y = +0.25 m the first loop is stable with ω0x = 3
    // and unstable for some ω0x ≤ 5 (the simulator's linearisation: unstable from 3.7).
    let dir = tempfile::tempdir().unwrap();
    let c = write(dir.path(), "c.json", ONE_CASE);
    for (omega0, stable) in [(3.0, true), (5.0, false)] {
        let p = plant_with_omega0x(dir.path(), omega0);
        let out =
            run_in(dir.path(), &["evaluate", "--plant", &p, "--campaign", &c, "-o", "e.json"]);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let e = read_json(&dir.path().join("e.json"));
        let case = &e["cases"][0];
        let verdict = case["first_loop"]["verdict_x"]["verdict"].as_str().unwrap();
        assert_eq!(verdict == "stable", stable, "ω0x = {omega0}: {verdict}");
        // The linearised check agrees with the simulator at the same spring and y.
        let lin = e["linear"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["axis"] == "x" && l["k_n_per_m"] == 4600.0 && l["y_m"] == 0.25)
            .unwrap();
        assert_eq!(lin["first_loop"]["stable"].as_bool().unwrap(), stable, "{lin}");
    }
}

#[test]
fn pass_through_controller_reproduces_the_first_loop_and_a_destabilising_one_is_a_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let c = write(dir.path(), "c.json", ONE_CASE);
    let p = plant_with_omega0x(dir.path(), 3.0);
    // u = r: the two-loop system is the first loop.
    let k = static_controller(dir.path(), "k.json", 1.0, 0.0);
    let out = run_in(
        dir.path(),
        &[
            "evaluate",
            "--plant",
            &p,
            "--campaign",
            &c,
            "--controller",
            &k,
            "-o",
            "e.json",
            "--plots",
            "plots",
        ],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let e = read_json(&dir.path().join("e.json"));
    let case = &e["cases"][0];
    let first = case["first_loop"]["x"]["rms_m"].as_f64().unwrap();
    let two = case["two_loop"]["x"]["rms_m"].as_f64().unwrap();
    assert_eq!(first, two, "the same loop must give the same run");
    assert!(e["all_stable"].as_bool().unwrap());
    assert!(dir.path().join("plots/tracking-x-sine.svg").exists());
    // u = r + 2 a_m: positive feedback with loop gain 2 at DC, unstable.
    let bad = static_controller(dir.path(), "bad.json", 1.0, 2.0);
    let out = run_in(
        dir.path(),
        &["evaluate", "--plant", &p, "--campaign", &c, "--controller", &bad, "-o", "bad-e.json"],
    );
    assert_eq!(code(&out), 1, "a negative verdict exits 1: {}", stderr(&out));
    assert!(stderr(&out).contains("x-k4.6-y0.25-sine"), "{}", stderr(&out));
    let e = read_json(&dir.path().join("bad-e.json"));
    assert!(!e["all_stable"].as_bool().unwrap());
    assert_ne!(e["cases"][0]["two_loop"]["verdict_x"]["verdict"], "stable");

    // The report of the two evaluations: the pass-through is "all stable" with its figures
    // inlined, the destabilising one is not, and the second is compared with the first.
    let out = run_in(dir.path(), &["report", "e.json", "bad-e.json", "-o", "r.html"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let page = std::fs::read_to_string(dir.path().join("r.html")).unwrap();
    assert!(page.contains("all stable") && page.contains("not all stable"));
    assert!(page.contains("plots/tracking-x-sine.svg") && page.contains("<svg"));
    assert!(page.contains("worse ×") || page.contains("better ×"), "no comparison");
    // Both are iteration 1: each is labelled with its file, so the rows can be told apart.
    assert!(page.contains("Iteration 1 (e.json)") && page.contains("Iteration 1 (bad-e.json)"));
    // A file of another kind is refused with its field, and nothing is written.
    let out = run_in(dir.path(), &["report", "e.json", &c, "-o", "r2.html"]);
    assert_fails(&out, 2, &["c.json", ".kind", "eval"], &dir.path().join("r2.html"));
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let c = write(dir.path(), "c.json", ONE_CASE);
    let p = plant_with_omega0x(dir.path(), 3.0);
    let k = static_controller(dir.path(), "k.json", 1.0, 0.0);
    let k2 = static_controller(dir.path(), "k2.json", 1.0, 0.0);
    let out_path = dir.path().join("e.json");
    let out = run_in(
        dir.path(),
        &["evaluate", "--plant", "missing.json", "--campaign", &c, "-o", "e.json"],
    );
    assert_fails(&out, 2, &["missing.json"], &out_path);
    let out = run_in(
        dir.path(),
        &[
            "evaluate",
            "--plant",
            &p,
            "--campaign",
            &c,
            "--controller",
            &k,
            "--controller",
            &k2,
            "-o",
            "e.json",
        ],
    );
    assert_fails(&out, 2, &["k2.json", ".axis"], &out_path);
    let wrong_dt = write(
        dir.path(),
        "k3.json",
        r#"{"kind":"controller","schema_version":1,"dt":0.015,"A":[],"B":[],"C":[[]],"D":[[1,0]],"axis":"x","gamma":1.0,"iteration":1}"#,
    );
    let out = run_in(
        dir.path(),
        &["evaluate", "--plant", &p, "--campaign", &c, "--controller", &wrong_dt, "-o", "e.json"],
    );
    assert_fails(&out, 2, &["k3.json", ".dt"], &out_path);
    let out = run_in(
        dir.path(),
        &["evaluate", "--plant", &p, "--campaign", &c, "--linear-y", "0.3", "-o", "e.json"],
    );
    assert_fails(&out, 2, &["--linear-y"], &out_path);
}

#[test]
fn a_first_loop_unstable_alone_is_named_as_outside_the_premise_and_summarised() {
    // ω0x = 5: the first loop alone is linearly unstable at k = 4.6 kN/m, y = +0.25 m
    // (first_loop_verdict_is_stable_at_3_and_unstable_at_5_rad_s); with u = r the two-loop
    // system is that loop. The verdict names the first loop as the cause, and the summary
    // table says it; ω0x = 3 passes.
    let dir = tempfile::tempdir().unwrap();
    let c = write(dir.path(), "c.json", ONE_CASE);
    let k = static_controller(dir.path(), "k.json", 1.0, 0.0);
    for (omega0, sub) in [(3.0, "good"), (5.0, "bad")] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
        let p = plant_with_omega0x(dir.path(), omega0);
        let o = format!("{sub}/eval.json");
        let out = run_in(
            dir.path(),
            &["evaluate", "--plant", &p, "--campaign", &c, "--controller", &k, "-o", &o],
        );
        let e = read_json(&dir.path().join(&o));
        let fl = e["first_loop_linear_failures"].as_array().unwrap();
        if omega0 == 3.0 {
            assert_eq!(code(&out), 0, "{}", stderr(&out));
            assert!(fl.is_empty(), "{fl:?}");
        } else {
            assert_eq!(code(&out), 1, "{}", stderr(&out));
            assert!(
                stderr(&out).contains("first loop alone is linearly unstable"),
                "{}",
                stderr(&out)
            );
            // The linearised checks cover every spring and y, not only the campaign's.
            let names: Vec<&str> = fl.iter().map(|f| f.as_str().unwrap()).collect();
            assert!(names.iter().any(|f| f.starts_with("x k = 4600 N/m, y = 0.25 m")), "{names:?}");
            assert!(
                names.iter().all(|f| f.starts_with("x ")),
                "y's first loop is stable: {names:?}"
            );
        }
    }
    let out = run_in(dir.path(), &["summary", "good/eval.json", "bad/eval.json", "-o", "t.md"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let table = std::fs::read_to_string(dir.path().join("t.md")).unwrap();
    assert_eq!(String::from_utf8_lossy(&out.stdout), table, "stdout is the file's table");
    let rows: Vec<&str> = table.lines().skip(2).collect();
    assert_eq!(rows.len(), 2, "{table}");
    assert!(rows[0].starts_with("| good | pass |"), "{table}");
    assert!(rows[1].starts_with("| bad | FAIL |"), "{table}");
    assert!(rows[1].contains("first loop alone linearly unstable at"), "{table}");
    // A missing evaluation: refused, or listed as failed with --allow-missing.
    let out = run_in(dir.path(), &["summary", "good/eval.json", "none/eval.json"]);
    assert_eq!(code(&out), 2, "{}", stderr(&out));
    assert!(stderr(&out).contains("none/eval.json"), "{}", stderr(&out));
    let out = run_in(dir.path(), &["summary", "--allow-missing", "none/eval.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("| none | FAIL |"));
}

/// A controller records the first loop it was designed around (`reduce --first-loop`), and
/// `simulate` and `evaluate` run that first loop with it whatever plant file they are
/// given: on the thesis' camera-only plant file a controller designed around the blended
/// first loop (motor encoder weight 0.4) runs exactly as on the blended plant file, with a
/// warning naming the change; on a plant with its encoders off it is refused (exit 2, no
/// output).
#[test]
fn a_controller_runs_the_first_loop_it_was_designed_around() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let c = write(d, "c.json", ONE_CASE);
    let camera = plant_with_omega0x(d, 3.0);
    let mut v = read_json(&d.join(&camera));
    v["first_loop"]["x"]["encoder_weight"] = serde_json::json!(0.4);
    let blended = write(d, "blended.json", &v.to_string());
    v["first_loop"]["x"]["encoder_weight"] = serde_json::json!(0.0);
    v["encoders"] = serde_json::json!({"enabled": false});
    let off = write(d, "off.json", &v.to_string());

    // reduce --first-loop records the plant's weight for the controller's axis.
    let design =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/design_x_iteration1.json");
    let design = design.display().to_string();
    let args = ["reduce", &design, "--order", "6", "--first-loop", &blended, "-o", "k.json"];
    let out = run_in(d, &args);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let k = read_json(&d.join("k.json"));
    assert_eq!(k["first_loop_encoder_weight"], 0.4);
    // Reducing the controller again keeps the record; a statespace input has none to keep.
    let out = run_in(d, &["reduce", "k.json", "--order", "5", "-o", "k5.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(read_json(&d.join("k5.json"))["first_loop_encoder_weight"], 0.4);
    let mut plain = k.clone();
    plain.as_object_mut().unwrap().remove("first_loop_encoder_weight");
    std::fs::write(d.join("plain.json"), plain.to_string()).unwrap();

    // (A verdict either way, exit 0 or 1: the design is the thesis' machine's, here on a
    // friction-free plant with another first loop; what matters is that both agree.)
    let eval = |plant: &str, k: &str, o: &str| {
        let args = ["evaluate", "--plant", plant, "--campaign", &c, "--controller", k, "-o", o];
        let out = run_in(d, &args);
        assert!(code(&out) <= 1, "{}", stderr(&out));
        (read_json(&d.join(o)), stderr(&out), code(&out))
    };
    let (on_camera, err, c1) = eval(&camera, "k.json", "e1.json");
    let (on_blend, _, c2) = eval(&blended, "plain.json", "e2.json");
    assert_eq!(c1, c2);
    for run in ["first_loop", "two_loop"] {
        let rms = |e: &serde_json::Value| e["cases"][0][run]["x"]["rms_m"].as_f64().unwrap();
        assert_eq!(rms(&on_camera), rms(&on_blend), "{run}");
    }
    assert_eq!(on_camera["linear"], on_blend["linear"]);
    assert!(err.contains(".first_loop_encoder_weight") && err.contains("0.4"), "{err}");
    let said = |e: &serde_json::Value| {
        e["warnings"].as_array().unwrap().iter().any(|w| {
            w.as_str().unwrap().contains("k.json: the x first loop runs with the motor encoder")
        })
    };
    assert!(said(&on_camera) && !said(&on_blend));

    // simulate: the same run, sample for sample.
    let sim = |plant: &str, k: &str, o: &str| {
        let args =
            ["simulate", "--plant", plant, "--spring", "7", "--signal", "sine", "--y", "0.25"];
        let out = run_in(d, &[&args[..], &["--controller", k, "-o", o]].concat());
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        std::fs::read(d.join(o)).unwrap()
    };
    assert!(sim(&camera, "k.json", "r1.csv") == sim(&blended, "plain.json", "r2.csv"));

    // No encoders: refused, naming the controller's field and the plant's switch.
    let args = ["evaluate", "--plant", &off, "--campaign", &c, "--controller", "k.json"];
    let out = run_in(d, &[&args[..], &["-o", "e3.json"]].concat());
    let needles = ["k.json", ".first_loop_encoder_weight", ".encoders.enabled"];
    assert_fails(&out, 2, &needles, &d.join("e3.json"));
}
