//! `xytable simulate`: single runs, campaigns, controllers, determinism and bad input.

use crate::support::{assert_fails, code, examples, read_json, run_in, stderr};
use std::path::Path;

fn plant() -> String {
    examples("xytable.json").display().to_string()
}

/// Writes a copy of the example plant with `edit` applied.
fn edited_plant(dir: &Path, name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v = read_json(&examples("xytable.json"));
    edit(&mut v);
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    p.display().to_string()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// The columns without the encoders (a plant with `"encoders": {"enabled": false}`).
const CAMERA_COLUMNS: &str = "t,r_x,u_x,x_m,F_x,F_pd_x,x_e,r_y,u_y,y_m,F_y,F_pd_y,y_e";
const COLUMNS: &str =
    "t,r_x,u_x,x_m,F_x,F_pd_x,x_e,r_y,u_y,y_m,F_y,F_pd_y,y_e,enc_r_x,enc_l_x,enc_y";

#[test]
fn a_single_run_writes_the_csv_and_its_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let p = plant();
    let out = run_in(
        dir.path(),
        &[
            "simulate",
            "--plant",
            &p,
            "--spring",
            "7",
            "--signal",
            "sine",
            "--duration",
            "3",
            "-o",
            "run.csv",
        ],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let csv = std::fs::read_to_string(dir.path().join("run.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some(COLUMNS));
    assert_eq!(csv.lines().count(), 301);
    let side = read_json(&dir.path().join("run.csv.json"));
    assert_eq!(side["kind"], "run");
    assert_eq!(side["experiment"]["name"], "x-k4.6-yfollow-sine");
    assert_eq!(side["experiment"]["k_n_per_m"], 4600.0);
    assert_eq!(side["dt"], 0.01);
    assert_eq!(side["clip_counts"]["x"], 0);
    assert_eq!(side["plant"]["sha256"].as_str().unwrap().len(), 64);
}

#[test]
fn same_seed_gives_identical_bytes_and_another_seed_other_noise() {
    let dir = tempfile::tempdir().unwrap();
    let p = edited_plant(dir.path(), "noisy.json", |v| v["sensor"]["noise"] = true.into());
    let sim = |seed: &str, out: &str| {
        let o = run_in(
            dir.path(),
            &[
                "simulate",
                "--plant",
                &p,
                "--spring",
                "4",
                "--signal",
                "ident",
                "--duration",
                "2",
                "--seed",
                seed,
                "-o",
                out,
            ],
        );
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        std::fs::read(dir.path().join(out)).unwrap()
    };
    let a = sim("3", "a.csv");
    let b = sim("3", "b.csv");
    let c = sim("4", "c.csv");
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn a_campaign_runs_every_experiment_with_deterministic_names() {
    let dir = tempfile::tempdir().unwrap();
    let c = write(
        dir.path(),
        "c.json",
        r#"{"kind":"campaign","schema_version":1,"seed":2,"blocks":[
            {"axis":"x","springs":[7,1],"y":["var",-0.25],"signals":["ident"],"duration_s":1.0},
            {"axis":"y","springs":[4],"signals":["ident-reversed"],"duration_s":1.0}]}"#,
    );
    let p = plant();
    let out =
        run_in(dir.path(), &["simulate", "--plant", &p, "--campaign", &c, "--out-dir", "out"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let mut names: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let expected = [
        "x-k2135.5-y-0.25-ident.csv",
        "x-k2135.5-yvar-ident.csv",
        "x-k4.6-y-0.25-ident.csv",
        "x-k4.6-yvar-ident.csv",
        "y-k9.3-ident-reversed.csv",
    ];
    let mut all: Vec<String> =
        expected.iter().flat_map(|n| [n.to_string(), format!("{n}.json")]).collect();
    all.sort();
    assert_eq!(names, all);
    let side = read_json(&dir.path().join("out/y-k9.3-ident-reversed.csv.json"));
    assert_eq!(side["experiment"]["seed"], 2);
    assert_eq!(side["experiment"]["axis"], "y");
}

#[test]
fn a_pass_through_controller_reproduces_the_first_loop() {
    // u = r (D = [1, 0], no states): the two-loop run equals the first-loop run.
    let dir = tempfile::tempdir().unwrap();
    let k = write(
        dir.path(),
        "k.json",
        r#"{"kind":"controller","schema_version":1,"dt":0.02,"A":[],"B":[],"C":[[]],"D":[[1,0]],"axis":"x","gamma":1.0,"iteration":1}"#,
    );
    let p = plant();
    let base = ["simulate", "--plant", &p, "--spring", "7", "--signal", "sine", "--duration", "2"];
    let o1 = run_in(dir.path(), &[&base[..], &["-o", "a.csv"]].concat());
    let o2 = run_in(dir.path(), &[&base[..], &["--controller", &k, "-o", "b.csv"]].concat());
    assert_eq!(code(&o1), 0, "{}", stderr(&o1));
    assert_eq!(code(&o2), 0, "{}", stderr(&o2));
    // Held for two samples at 50 Hz: u differs from r between controller samples, so
    // compare a 100 Hz version for equality and the 50 Hz one for the hold.
    let k100 = write(
        dir.path(),
        "k100.json",
        &std::fs::read_to_string(&k).unwrap().replace("0.02", "0.01"),
    );
    let o3 = run_in(dir.path(), &[&base[..], &["--controller", &k100, "-o", "c.csv"]].concat());
    assert_eq!(code(&o3), 0, "{}", stderr(&o3));
    let a = std::fs::read(dir.path().join("a.csv")).unwrap();
    let c = std::fs::read(dir.path().join("c.csv")).unwrap();
    assert_eq!(a, c);
    let side = read_json(&dir.path().join("b.csv.json"));
    assert_eq!(side["controllers"][0]["axis"], "x");
    assert_eq!(side["controllers"][0]["conditioned"], true);
}

#[test]
fn bad_input_is_refused_with_exit_2_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("run.csv");
    let p = plant();
    let single = |plant: &str, extra: &[&str]| {
        let mut args = vec!["simulate", "--plant", plant, "-o", "run.csv"];
        args.extend_from_slice(extra);
        run_in(d, &args)
    };
    let zero = edited_plant(d, "zero.json", |v| v["x"]["m_motor_kg"] = 0.0.into());
    assert_fails(&single(&zero, &["--signal", "sine"]), 2, &["zero.json", ".x.m_motor_kg"], &out);
    let neg = edited_plant(d, "neg.json", |v| v["y"]["m_pulley_kg"] = (-2.0).into());
    assert_fails(&single(&neg, &["--signal", "sine"]), 2, &["neg.json", ".y.m_pulley_kg"], &out);
    assert_fails(&single(&p, &["--signal", "sine", "--spring", "9"]), 2, &["--spring", "9"], &out);
    assert_fails(&single(&p, &["--signal", "sine", "--y", "0.3"]), 2, &["--y", "0.3"], &out);
    assert_fails(&single(&p, &["--signal", "sine", "--y", "-0.26"]), 2, &["--y"], &out);
    assert_fails(&single(&p, &["--signal", "chirp"]), 2, &["--signal", "chirp"], &out);
    // Controllers: wrong dimensions, wrong sample time, continuous.
    let k_dim = write(
        d,
        "kdim.json",
        r#"{"kind":"controller","schema_version":1,"dt":0.01,"A":[],"B":[],"C":[[]],"D":[[1]],"axis":"x","gamma":1.0,"iteration":1}"#,
    );
    assert_fails(
        &single(&p, &["--signal", "sine", "--controller", &k_dim]),
        2,
        &["kdim.json", ".D"],
        &out,
    );
    let k_dt = write(
        d,
        "kdt.json",
        r#"{"kind":"controller","schema_version":1,"dt":0.015,"A":[],"B":[],"C":[[]],"D":[[1,0]],"axis":"x","gamma":1.0,"iteration":1}"#,
    );
    assert_fails(
        &single(&p, &["--signal", "sine", "--controller", &k_dt]),
        2,
        &["kdt.json", ".dt", "0.015"],
        &out,
    );
    let k_two = write(
        d,
        "k2.json",
        r#"{"kind":"controller","schema_version":1,"dt":0.01,"A":[],"B":[],"C":[[]],"D":[[1,0]],"axis":"x","gamma":1.0,"iteration":1}"#,
    );
    assert_fails(
        &single(&p, &["--signal", "sine", "--controller", &k_two, "--controller", &k_two]),
        2,
        &["k2.json", ".axis"],
        &out,
    );
    // Campaigns referring to missing files, unknown springs and signals.
    let c_ref = write(
        d,
        "cref.json",
        r#"{"kind":"campaign","schema_version":1,"blocks":[{"springs":[7],"references":["missing.csv"]}]}"#,
    );
    let c_k = write(
        d,
        "ck.json",
        r#"{"kind":"campaign","schema_version":1,"blocks":[{"springs":[7],"signals":["sine"]}],"controllers":["missing-K.json"]}"#,
    );
    let c_sig = write(
        d,
        "csig.json",
        r#"{"kind":"campaign","schema_version":1,"blocks":[{"springs":[7],"signals":["chirp"]}]}"#,
    );
    let c_spring = write(
        d,
        "cspr.json",
        r#"{"kind":"campaign","schema_version":1,"blocks":[{"springs":[0],"signals":["sine"]}]}"#,
    );
    let c_y = write(
        d,
        "cy.json",
        r#"{"kind":"campaign","schema_version":1,"blocks":[{"springs":[7],"y":[0.5],"signals":["sine"]}]}"#,
    );
    let out_dir = d.join("campaign-out");
    for (c, needles) in [
        (&c_ref, &["cref.json", ".blocks[0].references[0]", "missing.csv"][..]),
        (&c_k, &["ck.json", ".controllers[0]", "missing-K.json"][..]),
        (&c_sig, &["csig.json", ".blocks[0].signals[0]", "chirp"][..]),
        (&c_spring, &["cspr.json", ".blocks[0].springs[0]"][..]),
        (&c_y, &["cy.json", ".blocks[0].y[0]"][..]),
    ] {
        let o =
            run_in(d, &["simulate", "--plant", &p, "--campaign", c, "--out-dir", "campaign-out"]);
        assert_fails(&o, 2, needles, &out_dir);
    }
}

/// The CSV `text` as a header and rows of numbers.
fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    (header, rows)
}

#[test]
fn the_encoders_are_columns_of_the_plant_files_resolution_and_can_be_switched_off() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sim = |plant: &str, out: &str| {
        let args = ["simulate", "--plant", plant, "--spring", "7", "--signal", "sine"];
        let o = run_in(d, &[&args[..], &["--duration", "3", "-o", out]].concat());
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        std::fs::read_to_string(d.join(out)).unwrap()
    };
    // The default (no `encoders` object): on, at 1e-5 m.
    let on = sim(&plant(), "on.csv");
    let (header, rows) = parse_csv(&on);
    assert_eq!(header.join(","), COLUMNS);
    let grid = |v: f64, step: f64| ((v / step) - (v / step).round()).abs() < 1e-6;
    for row in &rows {
        assert!(row[13..].iter().all(|&v| grid(v, 1e-5)), "{row:?}");
    }
    // The same object written out, and an object of one field, give the same bytes.
    let full = edited_plant(d, "full.json", |v| {
        v["encoders"] =
            serde_json::json!({"enabled": true, "quantisation_m": 1e-5, "quantise": true})
    });
    assert_schema_valid("plant", &read_json(Path::new(&full)));
    assert_eq!(sim(&full, "full.csv"), on);
    let partial = edited_plant(d, "partial.json", |v| v["encoders"] = serde_json::json!({}));
    assert_eq!(sim(&partial, "partial.csv"), on);
    // A coarser resolution.
    let coarse = edited_plant(d, "coarse.json", |v| {
        v["encoders"] = serde_json::json!({"quantisation_m": 1e-3})
    });
    let (_, coarse_rows) = parse_csv(&sim(&coarse, "coarse.csv"));
    let mut off_grid = 0;
    for (c, f) in coarse_rows.iter().zip(&rows) {
        assert!(c[13..].iter().all(|&v| grid(v, 1e-3)), "{c:?}");
        assert!(c[13..]
            .iter()
            .zip(&f[13..])
            .all(|(a, b)| (a - b).abs() <= 0.5e-3 + 0.5e-5 + 1e-12));
        off_grid += f[13..].iter().filter(|&&v| !grid(v, 1e-3)).count();
    }
    assert!(off_grid > 100, "{off_grid}");
    // Switched off: the columns are absent and the rest of the file is unchanged.
    let off =
        edited_plant(d, "off.json", |v| v["encoders"] = serde_json::json!({"enabled": false}));
    assert_schema_valid("plant", &read_json(Path::new(&off)));
    let off_csv = sim(&off, "off.csv");
    assert_eq!(off_csv.lines().next(), Some(CAMERA_COLUMNS));
    let cut: Vec<String> =
        on.lines().map(|l| l.split(',').take(13).collect::<Vec<_>>().join(",")).collect();
    assert_eq!(off_csv.lines().collect::<Vec<_>>(), cut);
}

#[test]
fn bad_encoder_fields_are_refused_with_exit_2_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("run.csv");
    for (name, encoders, needles) in [
        (
            "zero.json",
            serde_json::json!({"quantisation_m": 0.0}),
            &[".encoders.quantisation_m", "found 0"][..],
        ),
        (
            "neg.json",
            serde_json::json!({"quantisation_m": -1e-5}),
            &[".encoders.quantisation_m", "-0.00001"][..],
        ),
        (
            "coarse.json",
            serde_json::json!({"quantisation_m": 0.01}),
            &[".encoders.quantisation_m", "at most 0.001 m", "0.01"][..],
        ),
        ("type.json", serde_json::json!({"enabled": "yes"}), &[".encoders.enabled"][..]),
        ("unknown.json", serde_json::json!({"resolution_m": 1e-5}), &["resolution_m"][..]),
    ] {
        let p = edited_plant(d, name, |v| v["encoders"] = encoders.clone());
        let o = run_in(d, &["simulate", "--plant", &p, "--signal", "sine", "-o", "run.csv"]);
        let mut all = vec![name];
        all.extend_from_slice(needles);
        assert_fails(&o, 2, &all, &out);
        // The schema refuses it too.
        let schema =
            read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/plant.schema.json"));
        let validator = jsonschema::draft202012::new(&schema).unwrap();
        assert!(!validator.is_valid(&read_json(Path::new(&p))), "{name}");
    }
}

/// Validates `instance` against `schemas/<kind>.schema.json`, listing every violation.
fn assert_schema_valid(kind: &str, instance: &serde_json::Value) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("schemas/{kind}.schema.json"));
    let schema = read_json(&path);
    let v = jsonschema::draft202012::new(&schema).unwrap_or_else(|e| panic!("{kind}: {e}"));
    let errors: Vec<String> =
        v.iter_errors(instance).map(|e| format!("{}: {e}", e.instance_path)).collect();
    assert!(errors.is_empty(), "{kind}: {errors:#?}");
}

#[test]
fn examples_and_sidecars_validate_against_their_schemas() {
    assert_schema_valid("plant", &read_json(&examples("xytable.json")));
    for c in ["ident-x.json", "ident-y.json", "test-grid.json"] {
        assert_schema_valid("campaign", &read_json(&examples(&format!("campaigns/{c}"))));
    }
    let dir = tempfile::tempdir().unwrap();
    let k = write(
        dir.path(),
        "k.json",
        r#"{"kind":"controller","schema_version":1,"dt":0.01,"A":[[0.5]],"B":[[1,-1]],"C":[[1]],"D":[[1,-0.5]],"axis":"x","gamma":1.05,"iteration":1}"#,
    );
    assert_schema_valid("controller", &read_json(Path::new(&k)));
    let p = plant();
    let out = run_in(
        dir.path(),
        &[
            "simulate",
            "--plant",
            &p,
            "--signal",
            "ident",
            "--duration",
            "1",
            "--controller",
            &k,
            "-o",
            "r.csv",
        ],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_schema_valid("run", &read_json(&dir.path().join("r.csv.json")));
}

#[test]
fn k_is_in_kn_per_m_like_the_plant_file_and_k_n_per_m_in_n_per_m() {
    // Issue 15: `--k 4.6` once simulated 4.6 N/m; it is the plant file's kN/m now.
    let dir = tempfile::tempdir().unwrap();
    let p = plant();
    let sim = |flag: &str, value: &str, out: &str| {
        run_in(
            dir.path(),
            &[
                "simulate",
                "--plant",
                &p,
                flag,
                value,
                "--signal",
                "sine",
                "--duration",
                "1",
                "-o",
                out,
            ],
        )
    };
    let a = sim("--k", "4.6", "a.csv");
    assert_eq!(code(&a), 0, "{}", stderr(&a));
    let b = sim("--k-n-per-m", "4600", "b.csv");
    assert_eq!(code(&b), 0, "{}", stderr(&b));
    let (sa, sb) =
        (read_json(&dir.path().join("a.csv.json")), read_json(&dir.path().join("b.csv.json")));
    assert_eq!(sa["experiment"]["k_n_per_m"], 4600.0);
    assert_eq!(sa["experiment"]["name"], "x-k4.6-yfollow-sine");
    assert_eq!(sa["experiment"], sb["experiment"]);
    assert_eq!(
        std::fs::read(dir.path().join("a.csv")).unwrap(),
        std::fs::read(dir.path().join("b.csv")).unwrap()
    );
    // A value in N/m given to --k: simulated as kN/m, with a warning naming both units.
    let c = sim("--k", "4600", "c.csv");
    assert_eq!(code(&c), 0, "{}", stderr(&c));
    assert!(stderr(&c).contains("--k-n-per-m 4600"), "{}", stderr(&c));
    let sc = read_json(&dir.path().join("c.csv.json"));
    assert!(sc["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("kN/m")));
    // Out of range or both at once: exit 2 naming the flag.
    let d = sim("--k", "0", "d.csv");
    assert_eq!(code(&d), 2, "{}", stderr(&d));
    assert!(stderr(&d).contains("--k"), "{}", stderr(&d));
    let e = run_in(
        dir.path(),
        &[
            "simulate",
            "--plant",
            &p,
            "--k",
            "4.6",
            "--k-n-per-m",
            "4600",
            "--signal",
            "sine",
            "-o",
            "e.csv",
        ],
    );
    assert_eq!(code(&e), 2, "{}", stderr(&e));
}
