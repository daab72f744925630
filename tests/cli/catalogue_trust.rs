//! The bad-input catalogue, part two (`catalogue.rs` has the fixtures, the runner and the
//! first table): the `trust2_*` cases of issue 14 and the inputs that are not bad (Windows
//! line endings, a UTF-8 BOM).

use crate::catalogue::*;
use crate::support::{code, run_in, stderr};
use serde_json::{json, Value};
use std::fmt::Write as _;

// ---------------------------------------------------------------------------------------
// Trust II (issue 14): nothing the user gave is destroyed, no panic, no partial output, no
// silent nonsense. Every case of the issue, as found on 183b145, is a row here or one of the
// tests after the table; the table's runner checks that a refusal leaves every input byte for
// byte and nothing new behind.

/// The pass-through controller of the y axis.
fn controller_y() -> String {
    CONTROLLER.replace(r#""axis":"x""#, r#""axis":"y""#)
}

/// A continuous statespace of `n` states with A = 0 (a file of about 2n² bytes).
fn zero_sys(n: usize) -> String {
    let row = format!("[{}]", vec!["0"; n].join(","));
    let a = vec![row; n].join(",");
    format!(
        r#"{{"kind":"statespace","schema_version":1,"dt":null,"A":[{a}],"B":[{}],"C":[[{}]],"D":[[0]]}}"#,
        vec!["[1]"; n].join(","),
        vec!["1"; n].join(",")
    )
}

/// A short reference CSV at the plant's 0.01 s with column `col`.
fn reference(col: &str, values: &[&str]) -> String {
    let mut text = format!("t,{col}\n");
    for (i, v) in values.iter().enumerate() {
        let _ = writeln!(text, "{},{v}", i as f64 * 0.01);
    }
    text
}

fn simulate_reference(text: String) -> Case {
    case(&["simulate", "--plant", "plant.json", "--reference", "ref.csv", "-o", "run.csv"])
        .file("plant.json", plant())
        .file("ref.csv", text)
}

/// A campaign of `n` x identification runs (springs 1 … n at y = var), `duration_s` each.
fn ident_campaign(springs: &[usize], duration_s: f64) -> String {
    format!(
        r#"{{"kind":"campaign","schema_version":1,"seed":1,"blocks":[{{"axis":"x","springs":{springs:?},"y":["var"],"signals":["ident"],"duration_s":{duration_s}}}]}}"#
    )
}

catalogue! {
    // Data loss: an output on an input, two outputs on one path.
    trust2_identify_output_is_its_run:
        case(&["identify", "run.csv", "-o", "run.csv"]).file("run.csv", run_csv())
            .fails(2, &["run.csv", "-o", "is the input", "RUN"]);
    trust2_identify_output_through_a_symlink_to_its_run:
        case(&["identify", "run.csv", "-o", "m.json"]).file("run.csv", run_csv()).symlink("m.json", "run.csv")
            .fails(2, &["m.json", "-o", "run.csv"]);
    trust2_identify_output_through_another_spelling_of_its_run:
        case(&["identify", "run.csv", "-o", "sub/../run.csv"]).file("run.csv", run_csv()).dir("sub")
            .fails(2, &["sub/../run.csv", "-o", "run.csv"]);
    trust2_identify_output_is_the_validation_run:
        case(&["identify", "run.csv", "--validate", "val.csv", "-o", "val.csv"])
            .file("run.csv", run_csv()).file("val.csv", run_text(1000, 12, 1.0, "\n"))
            .fails(2, &["val.csv", "-o", "--validate"]);
    trust2_identify_svg_and_output_on_one_path:
        case(&["identify", "run.csv", "--svg", "m.json", "-o", "m.json"]).file("run.csv", run_csv())
            .fails(2, &["m.json", "--svg", "-o", "two outputs"]);
    trust2_bound_output_is_a_model:
        case(&["bound", "m1.json", "m2.json", "-o", "m1.json"])
            .file("m1.json", pipeline().model.clone()).file("m2.json", pipeline().model2.clone())
            .fails(2, &["m1.json", "-o", "MODEL_JSON"]);
    trust2_bound_svg_is_a_model:
        case(&["bound", "m1.json", "m2.json", "--svg", "m2.json", "-o", "b.json"])
            .file("m1.json", pipeline().model.clone()).file("m2.json", pipeline().model2.clone())
            .fails(2, &["m2.json", "--svg", "MODEL_JSON"]);
    trust2_analyze_output_is_its_input:
        case(&["analyze", "sys.json", "-o", "sys.json"]).file("sys.json", SYS).fails(2, &["sys.json", "-o", "SYS"]);
    trust2_reduce_output_is_its_input:
        case(&["reduce", "in.json", "--order", "1", "-o", "in.json"]).file("in.json", SYS).fails(2, &["in.json", "-o", "INPUT"]);
    trust2_reduce_output_is_its_input_through_a_hard_link:
        reduce_with(SYS.into(), &["--order", "1"]).hard_link("out.json", "in.json").fails(2, &["out.json", "in.json"]);
    trust2_reduce_output_is_its_input_through_a_symlink:
        reduce_with(SYS.into(), &["--order", "1"]).symlink("out.json", "in.json").fails(2, &["out.json", "in.json"]);
    trust2_c2d_output_is_its_input:
        case(&["c2d", "sys.json", "--dt", "0.01", "-o", "sys.json"]).file("sys.json", SYS).fails(2, &["sys.json", "-o", "SYS"]);
    trust2_d2c_output_is_its_input:
        case(&["d2c", "sys.json", "-o", "./sys.json"]).file("sys.json", SYS_D).fails(2, &["./sys.json", "-o", "SYS"]);
    trust2_simulate_sidecar_is_the_plant:
        case(&["simulate", "--plant", "plant.json", "--signal", "sine", "--duration", "1", "-o", "plant"])
            .file("plant.json", plant()).fails(2, &["plant.json", "sidecar of -o", "--plant"]);
    trust2_simulate_output_is_the_reference:
        simulate_reference(reference("r_x", &["0", "0.1", "0.2"])).args_replace("run.csv", "ref.csv")
            .fails(2, &["ref.csv", "-o", "--reference"]);
    trust2_weights_svg_is_the_spec:
        case(&["weights", "bound.json", "--spec", "spec.json", "--svg", "spec.json", "-o", "weights.json"])
            .file("bound.json", pipeline().bound.clone()).file("spec.json", spec())
            .fails(2, &["spec.json", "--svg", "--spec"]);
    trust2_synthesize_output_is_the_weights:
        case(&["synthesize", "--bound", "bound.json", "--weights", "weights.json", "-o", "weights.json"])
            .file("bound.json", pipeline().bound.clone()).file("weights.json", pipeline().weights.clone())
            .fails(2, &["weights.json", "-o", "--weights"]);
    trust2_synthesize_svg_and_output_on_one_path:
        synthesize_xy(pipeline().bound.clone(), pipeline().weights.clone(), &["--svg", "design.json"])
            .fails(2, &["design.json", "-o", "--svg"]);
    trust2_evaluate_output_is_a_figure_of_its_plots:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &["--plots", "pl"]).args_replace("eval.json", "pl/tracking-x-sine.svg")
            .fails(2, &["pl/tracking-x-sine.svg", "--plots", "tracking-x-sine.svg"]);
    trust2_evaluate_output_is_the_plant:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &[]).args_replace("eval.json", "plant.json")
            .fails(2, &["plant.json", "-o", "--plant"]);
    trust2_evaluate_plots_folder_is_the_campaign:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &["--plots", "campaign.json"])
            .fails(2, &["campaign.json", "--plots"]);
    trust2_report_output_is_its_eval:
        case(&["report", "e.json", "-o", "e.json"]).file("e.json", "{}").fails(2, &["e.json", "-o", "EVAL"]);
    trust2_simulate_campaign_folder_holding_the_campaign:
        case(&["simulate", "--plant", "plant.json", "--campaign", "out/c.json", "--out-dir", "out"])
            .file("plant.json", plant()).file("out/c.json", CAMPAIGN)
            .fails(2, &["out", "--out-dir", "out/c.json", "--campaign"]);
    trust2_simulate_campaign_folder_with_the_users_files:
        case(&["simulate", "--plant", "plant.json", "--campaign", "c.json", "--out-dir", "out"])
            .file("plant.json", plant()).file("c.json", CAMPAIGN).file("out/notes.txt", "mine")
            .fails(2, &["out", "--out-dir", "notes.txt", "replaces"]);
    trust2_simulate_campaign_folder_that_is_a_file:
        case(&["simulate", "--plant", "plant.json", "--campaign", "c.json", "--out-dir", "out"])
            .file("plant.json", plant()).file("c.json", CAMPAIGN).file("out", "a file")
            .fails(2, &["out", "--out-dir", "not a folder"]);
    trust2_simulate_campaign_folder_is_the_current_folder:
        case(&["simulate", "--plant", "plant.json", "--campaign", "c.json", "--out-dir", "."])
            .file("plant.json", plant()).file("c.json", CAMPAIGN)
            .fails(2, &["--out-dir", "current folder"]);

    // Partial output: a later output that cannot be written stops the earlier ones too.
    trust2_simulate_sidecar_path_is_a_folder:
        simulate_flags(&["--duration", "1"]).dir("run.csv.json").fails(2, &["run.csv.json", "directory"]);
    trust2_evaluate_a_figure_path_is_a_folder:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &["--plots", "pl"]).dir("pl/orbit.svg")
            .fails(2, &["pl/orbit.svg", "--plots", "directory"]);

    // Silently accepted nonsense: artifacts of the other axis, repeated keys, bad grids,
    // extreme values.
    trust2_identify_axis_y_on_x_columns:
        identify_flags(&["--axis", "y"]).fails(2, &["run.csv", "--axis", "u_x", "x axis"]);
    trust2_synthesize_previous_controller_of_the_other_axis:
        synthesize_xy(pipeline().bound.clone(), pipeline().weights.clone(), &["--previous", "k.json"])
            .file("k.json", controller_y()).fails(2, &["k.json", ".axis", "axis y", "bound.json", "axis x"]);
    trust2_weights_previous_controller_of_the_other_axis:
        case(&["weights", "bound.json", "--spec", "spec.json", "--previous", "k.json", "--first-loop-bound", "b1.json", "-o", "weights.json"])
            .file("bound.json", pipeline().bound.clone()).file("spec.json", spec()).file("k.json", controller_y())
            .file("b1.json", pipeline().bound.clone())
            .fails(2, &["k.json", ".axis", "axis y", "bound.json"]);
    trust2_weights_first_loop_bound_of_the_other_axis:
        case(&["weights", "bound.json", "--spec", "spec.json", "--previous", "k.json", "--first-loop-bound", "b1.json", "-o", "weights.json"])
            .file("bound.json", pipeline().bound.clone()).file("spec.json", spec()).file("k.json", CONTROLLER)
            .file("b1.json", edit(&pipeline().bound, |v| v["axis"] = json!("y")))
            .fails(2, &["b1.json", ".axis", "axis y", "bound.json"]);
    trust2_evaluate_model_of_the_other_axis:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &["--model", "m.json"])
            .file("m.json", edit(&pipeline().model, |v| v["axis"] = json!("y")))
            .fails(2, &["m.json", ".axis", "y axis", "k.json"]);
    trust2_analyze_key_given_twice:
        analyze_with(SYS.replacen(r#""A":"#, "\"A\":[[0]],\n \"A\":", 1)).fails(2, &["sys.json", ".A", "twice", "line 3"]);
    trust2_simulate_plant_with_a_key_given_twice:
        simulate_with_plant(plant().replacen(r#""latency_samples": 1,"#, r#""latency_samples": 1, "latency_samples": 5,"#, 1), &[])
            .fails(2, &["plant.json", ".sensor.latency_samples", "twice"]);
    trust2_bound_model_with_a_descending_grid:
        bound_with(edit(&pipeline().model2, |v| {
            let g = v["grid"]["omega_rad_s"].as_array_mut().unwrap();
            g.reverse();
        }))
        .fails(2, &["m2.json", ".grid.omega_rad_s[1]", "increase"]);
    trust2_c2d_dt_of_1e_minus_300:
        c2d_with(SYS.into(), &["--dt", "1e-300"]).fails(2, &["sys.json", "--dt", "1e-300", "√ε"]);
    trust2_simulate_camera_latency_of_100000_samples:
        simulate_with_plant(edit(&plant(), |v| v["sensor"]["latency_samples"] = json!(100_000)), &[])
            .fails(2, &["plant.json", ".sensor.latency_samples", "at most 1 s", "100000"]);
    trust2_simulate_camera_step_of_1e300_m:
        simulate_with_plant(edit(&plant(), |v| v["sensor"]["quantisation_m"] = json!(1e300)), &[])
            .fails(2, &["plant.json", ".sensor.quantisation_m", "at most 0.01 m", "1e300"]);
    trust2_simulate_camera_noise_of_1e300_m:
        simulate_with_plant(edit(&plant(), |v| v["sensor"]["noise_std_m"] = json!(1e300)), &[])
            .fails(2, &["plant.json", ".sensor.noise_std_m", "0.01", "1e300"]);
    trust2_simulate_reference_r_x_step_of_1e6_m:
        simulate_reference(reference("r_x", &["0", "1e6", "1e6"]))
            .fails(2, &["ref.csv", "column r_x", "row 3", "1000000 m", "±1 m"]);
    trust2_simulate_reference_r_y_outside_the_travel:
        simulate_reference(reference("r_y", &["0.5", "0", "0"]))
            .fails(2, &["ref.csv", "column r_y", "row 2", "0.5 m", "±0.25 m"]).lacks("--r_y").lacks("sample 0");

    // Unclear or slow.
    trust2_synthesize_gamma_tol_1e_minus_300:
        case(&["synthesize", "--generalized-plant", "gp.json", "--gamma-tol", "1e-300", "-o", "design.json"])
            .file("gp.json", GP).fails(2, &["--gamma-tol", "1e-300", "1e-14"]);
    trust2_identify_grid_of_millions_of_points:
        identify_flags(&["--omega-min", "1e-300", "--points-per-decade", "10000"])
            .fails(2, &["run.csv", "--omega-min", "1e-300", "grid points", "1e5"]);
    trust2_analyze_output_name_of_250_characters:
        case(&["analyze", "sys.json", "-o", &format!("{}.json", "a".repeat(245))]).file("sys.json", SYS)
            .succeeds(&[&format!("{}.json", "a".repeat(245))], &[]);
    trust2_analyze_output_name_of_256_characters:
        case(&["analyze", "sys.json", "-o", &format!("{}.json", "a".repeat(251))]).file("sys.json", SYS)
            .fails(2, &["aaaa.json", "-o", "256 bytes", "255"]);
    trust2_analyze_dev_zero:
        case(&["analyze", "/dev/zero", "-o", "out.json"]).fails(2, &["/dev/zero", "character device"]);
    trust2_analyze_a_fifo:
        case(&["analyze", "sys.json", "-o", "out.json"]).fifo("sys.json").fails(2, &["sys.json", "fifo"]);
    trust2_identify_a_link_to_dev_zero:
        identify_with(String::new()).symlink("z.csv", "/dev/zero").args_replace("run.csv", "z.csv")
            .fails(2, &["z.csv", "character device"]);
    trust2_identify_semicolon_separated_csv:
        identify_with(run_csv().replace(',', ";")).fails(2, &["run.csv", "header", "semicolons", "commas"]);
    trust2_identify_tab_separated_csv:
        identify_with(run_csv().replace(',', "\t")).fails(2, &["run.csv", "header", "tabs"]);
    trust2_analyze_schema_version_1_0:
        analyze_with(edit(SYS, |v| v["schema_version"] = json!(1.0))).fails(2, &["sys.json", ".schema_version", "whole number", "1.0"]);
    trust2_analyze_schema_version_as_a_string:
        analyze_with(edit(SYS, |v| v["schema_version"] = json!("1"))).fails(2, &["sys.json", ".schema_version", "string"]);
    trust2_analyze_an_unstable_pole_names_the_margin:
        analyze_with(edit(SYS, |v| { v["A"] = json!([[-1e-12, 0], [0, -1e4]]); v["B"] = json!([[1], [1]]); v["C"] = json!([[1, 1]]); }))
            .succeeds(&["out.json"], &["real part -1e-12", "not below −4.44"]).lacks("not below 0");
    trust2_analyze_more_than_2000_states:
        analyze_with(zero_sys(2001)).fails(2, &["sys.json", ".A", "2001 states", "2000"]);
    trust2_reduce_more_than_2000_states:
        reduce_with(zero_sys(2001), &["--order", "1"]).fails(2, &["in.json", ".A", "2001 states", "2000"]);
}

/// `analyze` with stdout on /dev/full: exit 2 naming stdout (was a panic, exit 101).
#[test]
fn trust2_analyze_to_a_full_stdout() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sys.json"), SYS).unwrap();
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let out = crate::support::bin()
        .current_dir(dir.path())
        .args(["analyze", "sys.json"])
        .stdout(full)
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(code(&out), 2, "{err}");
    assert!(err.contains("stdout") && err.contains("No space left"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `analyze | head` with the reader gone: quiet, exit 0 (was a panic on the broken pipe).
#[test]
fn trust2_analyze_into_a_closed_pipe() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sys.json"), SYS).unwrap();
    let mut child = crate::support::bin()
        .current_dir(dir.path())
        .args(["analyze", "sys.json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(code(&out), 0, "{err}");
    assert!(err.is_empty(), "a closed pipe ends quietly: {err}");
}

/// `--help` and `--version` to /dev/full: exit 2 naming stdout (was exit 0).
#[test]
fn trust2_help_to_a_full_stdout() {
    for args in [&["--help"][..], &["analyze", "--help"], &["--version"]] {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let out = crate::support::bin().args(args).stdout(full).output().unwrap();
        let err = stderr(&out);
        assert_eq!(code(&out), 2, "{args:?}: {err}");
        assert!(err.contains("stdout"), "{err}");
    }
}

/// A file name that is not UTF-8: exit 2 naming the argument (was a panic in std::env::args).
#[test]
fn trust2_non_utf8_file_name() {
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let name = std::ffi::OsStr::from_bytes(b"run\xff.csv");
    std::fs::write(dir.path().join(name), run_csv()).unwrap();
    let before = snapshot(dir.path());
    let out = crate::support::bin()
        .current_dir(dir.path())
        .arg("identify")
        .arg(name)
        .args(["-o", "m.json"])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(code(&out), 2, "{err}");
    assert!(err.contains("argument 2") && err.contains("UTF-8"), "{err}");
    assert_eq!(snapshot(dir.path()), before);
}

/// A header of 100,000 columns is refused at once (the duplicate check was O(n²), 20 s).
#[test]
fn trust2_identify_header_of_100000_columns_is_refused_at_once() {
    let mut header: Vec<String> = (0..100_000).map(|j| format!("c{j}")).collect();
    header.push("c5".into());
    let text = format!("{}\n", header.join(","));
    let t0 = std::time::Instant::now();
    identify_with(text).fails(2, &["run.csv", "header", "`c5` appears twice"]).run();
    let secs = t0.elapsed().as_secs_f64();
    assert!(secs < 10.0, "{secs} s");
}

/// Waits until `pred` holds (polling every 2 ms), at most `secs`.
fn wait_for(secs: f64, mut pred: impl FnMut() -> bool) -> bool {
    let t0 = std::time::Instant::now();
    while t0.elapsed().as_secs_f64() < secs {
        if pred() {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    false
}

/// Sends `signal` (by name, e.g. "INT") to the process `pid` with kill(1).
fn send(signal: &str, pid: u32) {
    let ok = std::process::Command::new("kill")
        .args([&format!("-{signal}"), &pid.to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

/// SIGINT while simulate's outputs are being committed: the run's temporary is removed and
/// the process dies of the signal (it left `.run.csv.tmp-PID`, 2–6 MB). The sidecar is a
/// fifo nobody reads, so the commit stops with the CSV's temporary written.
#[test]
fn trust2_sigint_during_simulate_leaves_no_temporary() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("plant.json"), plant()).unwrap();
    assert!(std::process::Command::new("mkfifo")
        .arg(d.join("run.csv.json"))
        .status()
        .unwrap()
        .success());
    let before = snapshot(d);
    let mut child = crate::support::bin()
        .current_dir(d)
        .args([
            "simulate",
            "--plant",
            "plant.json",
            "--signal",
            "sine",
            "--duration",
            "1",
            "-o",
            "run.csv",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let temp_written = wait_for(60.0, || walk(d).iter().any(|n| n.starts_with(".run.csv.tmp-")));
    assert!(temp_written, "the CSV's temporary never appeared: {:?}", walk(d));
    send("INT", child.id());
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(2), "{status:?}");
    assert_eq!(snapshot(d), before, "SIGINT left files behind");
}

/// SIGTERM during `simulate --campaign`: the campaign folder does not appear and its
/// staging folder is gone (it left 52 of 84 files with nothing marking them incomplete).
#[test]
fn trust2_sigterm_during_a_campaign_leaves_no_folder() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("plant.json"), plant()).unwrap();
    std::fs::write(d.join("c.json"), ident_campaign(&[1, 2, 3, 4, 5, 6, 7], 50.0)).unwrap();
    let before = snapshot(d);
    let mut child = crate::support::bin()
        .current_dir(d)
        .args(["simulate", "--plant", "plant.json", "--campaign", "c.json", "--out-dir", "data"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Once the first run is in the staging folder, the campaign is half done.
    let started = wait_for(60.0, || {
        walk(d).iter().any(|n| n.ends_with(".csv.json")) && !d.join("data").exists()
    });
    assert!(started, "no run appeared: {:?}", walk(d));
    send("TERM", child.id());
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(15), "{status:?}");
    assert_eq!(snapshot(d), before, "SIGTERM left files behind");
}

/// A campaign's folder appears complete, and a second campaign into it replaces it whole
/// (the first one's runs were left beside the second's); the Makefile's `.done` goes too.
#[test]
fn trust2_a_second_campaign_replaces_the_first_whole() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("plant.json"), plant()).unwrap();
    std::fs::write(d.join("a.json"), ident_campaign(&[6, 7], 2.0)).unwrap();
    std::fs::write(d.join("b.json"), ident_campaign(&[5], 2.0)).unwrap();
    let sim = |c: &str| {
        let out =
            run_in(d, &["simulate", "--plant", "plant.json", "--campaign", c, "--out-dir", "data"]);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let mut names: Vec<String> = std::fs::read_dir(d.join("data"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    assert_eq!(sim("a.json").len(), 4);
    std::fs::write(d.join("data/.done"), "").unwrap();
    assert_eq!(sim("b.json"), ["x-k8-yvar-ident.csv", "x-k8-yvar-ident.csv.json"]);
    let left: Vec<String> = walk(d).into_iter().filter(|n| n.contains(".tmp-")).collect();
    assert!(left.is_empty(), "{left:?}");
}

// ---------------------------------------------------------------------------------------
// Not bad input: Windows line endings and a UTF-8 BOM give the same artifact.

/// Runs identify on `text` as `run.csv` in a fresh folder and returns the model with the
/// input's hash taken out of the provenance (the bytes differ, the content must not).
fn identify_model(text: &[u8]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("run.csv"), text).unwrap();
    let o = run_in(dir.path(), IDENTIFY);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let mut m: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("model.json")).unwrap())
            .unwrap();
    let inputs = m["provenance"]["inputs"].as_array_mut().unwrap();
    assert_eq!(inputs.len(), 1);
    inputs[0]["sha256"] = json!("(differs)");
    m
}

#[test]
fn accepted_csv_with_windows_line_endings_gives_the_clean_files_model() {
    let clean = identify_model(run_csv().as_bytes());
    let crlf = run_text(1000, 10, 1.0, "\r\n");
    assert!(crlf.contains("\r\n"));
    assert_eq!(identify_model(crlf.as_bytes()), clean);
}

#[test]
fn accepted_csv_with_a_utf8_bom_gives_the_clean_files_model() {
    let clean = identify_model(run_csv().as_bytes());
    let bom = [b"\xef\xbb\xbf".as_slice(), run_csv().as_bytes()].concat();
    assert_eq!(identify_model(&bom), clean);
    let both = [b"\xef\xbb\xbf".as_slice(), run_text(1000, 10, 1.0, "\r\n").as_bytes()].concat();
    assert_eq!(identify_model(&both), clean);
}

#[test]
fn accepted_json_with_a_bom_and_windows_line_endings_gives_the_same_analysis() {
    let analysis = |text: &[u8]| -> Value {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("sys.json"), text).unwrap();
        let o = run_in(dir.path(), &["analyze", "sys.json", "-o", "out.json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let mut v: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("out.json")).unwrap())
                .unwrap();
        v["provenance"]["inputs"][0]["sha256"] = json!("(differs)");
        v
    };
    let clean = analysis(SYS.as_bytes());
    let windows = [b"\xef\xbb\xbf".as_slice(), SYS.replace('\n', "\r\n").as_bytes()].concat();
    assert_eq!(analysis(&windows), clean);
}
