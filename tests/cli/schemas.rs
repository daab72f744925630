//! `schemas/<kind>.schema.json` (JSON Schema draft 2020-12): each file is a valid schema for
//! its kind, and what the binary writes validates against it.

use crate::support::{code, read_json, reference, run_in, stderr};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

const DRAFT_2020_12: &str = "https://json-schema.org/draft/2020-12/schema";

fn schema_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas")
}

fn schema(kind: &str) -> Value {
    read_json(&schema_dir().join(format!("{kind}.schema.json")))
}

/// Validates `instance` against the schema of `kind`, listing every violation.
pub(crate) fn assert_valid(kind: &str, instance: &Value) {
    let validator = jsonschema::draft202012::new(&schema(kind))
        .unwrap_or_else(|e| panic!("{kind}.schema.json does not compile: {e}"));
    let errors: Vec<String> =
        validator.iter_errors(instance).map(|e| format!("{}: {e}", e.instance_path)).collect();
    assert!(errors.is_empty(), "{kind}: {errors:#?}\n{instance:#}");
}

fn is_valid(kind: &str, instance: &Value) -> bool {
    jsonschema::draft202012::new(&schema(kind)).unwrap().is_valid(instance)
}

#[test]
fn every_schema_file_is_a_draft_2020_12_schema_for_its_kind() {
    let mut kinds = Vec::new();
    for entry in std::fs::read_dir(schema_dir()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let kind = name
            .strip_suffix(".schema.json")
            .unwrap_or_else(|| panic!("schemas/{name}: expected <kind>.schema.json"));
        let s = read_json(&path);
        assert_eq!(s["$schema"], DRAFT_2020_12, "{name}");
        assert_eq!(s["title"], kind, "{name}: title");
        assert_eq!(s["properties"]["kind"]["const"], kind, "{name}: properties.kind.const");
        assert_eq!(s["properties"]["schema_version"]["const"], 1, "{name}: schema_version");
        assert!(
            s["required"].as_array().unwrap().iter().any(|r| r == "kind"),
            "{name}: kind must be required"
        );
        if let Err(e) = jsonschema::draft202012::meta::validate(&s) {
            panic!("{name} is not a valid draft 2020-12 schema: {e}");
        }
        // Valid against the meta-schema is not enough: every `$ref` must resolve.
        if let Err(e) = jsonschema::draft202012::new(&s) {
            panic!("{name} does not compile: {e}");
        }
        kinds.push(kind.to_string());
    }
    kinds.sort();
    for k in [
        "analysis",
        "bound",
        "campaign",
        "controller",
        "design",
        "eval",
        "generalized_plant",
        "model",
        "plant",
        "run",
        "statespace",
        "weights",
        "weights_spec",
    ] {
        assert!(kinds.iter().any(|x| x == k), "schemas/{k}.schema.json is missing");
    }
}

fn statespace_from_reference(rel: &str) -> Value {
    let r = read_json(&reference(rel));
    json!({"kind": "statespace", "schema_version": 1, "dt": r["dt"],
           "A": r["A"], "B": r["B"], "C": r["C"], "D": r["D"]})
}

#[test]
fn analysis_written_by_the_binary_validates() {
    let dir = tempfile::tempdir().unwrap();
    let stable = statespace_from_reference("c_rand20/sys.json");
    let unstable = json!({"kind": "statespace", "schema_version": 1, "dt": 0.1,
        "A": [[1.5]], "B": [[1.0]], "C": [[1.0]], "D": [[0.5]]});
    for (name, sys) in [("stable.json", &stable), ("unstable.json", &unstable)] {
        // The input itself is a valid `statespace`.
        assert_valid("statespace", sys);
        std::fs::write(dir.path().join(name), serde_json::to_string(sys).unwrap()).unwrap();
        let out = run_in(dir.path(), &["analyze", name, "-o", "out.json"]);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let a = read_json(&dir.path().join("out.json"));
        assert_valid("analysis", &a);
        // The validator really checks: a wrong kind, a missing field, an extra field fail.
        let mut bad = a.clone();
        bad["kind"] = json!("statespace");
        assert!(!is_valid("analysis", &bad));
        let mut bad = a.clone();
        bad.as_object_mut().unwrap().remove("poles");
        assert!(!is_valid("analysis", &bad));
        let mut bad = a.clone();
        bad["extra"] = json!(1);
        assert!(!is_valid("analysis", &bad));
    }
}

#[test]
fn statespace_and_generalized_plant_schemas_accept_what_xytable_reads() {
    // A static gain (no states) and a discrete system with names, as pipeline.md shows them.
    assert_valid(
        "statespace",
        &json!({"kind": "statespace", "schema_version": 1, "dt": 0.01, "A": [], "B": [],
                "C": [[], []], "D": [[1.0, 2.0], [3.0, 4.0]], "inputs": ["r", "y_m"],
                "outputs": ["u", "v"], "warnings": []}),
    );
    let p = read_json(&reference("a_mixsens/plant.json"));
    let gp = json!({"kind": "generalized_plant", "schema_version": 1, "dt": p["dt"],
        "A": p["A"], "B": p["B"], "C": p["C"], "D": p["D"],
        "nmeas": p["nmeas"], "ncon": p["ncon"]});
    assert_valid("generalized_plant", &gp);
    let mut bad = gp.clone();
    bad.as_object_mut().unwrap().remove("nmeas");
    assert!(!is_valid("generalized_plant", &bad));
    let mut bad = gp;
    bad["dt"] = json!(-1.0);
    assert!(!is_valid("generalized_plant", &bad));
}

#[test]
fn statespaces_written_by_c2d_d2c_and_reduce_validate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("g.json"),
        serde_json::to_string(&statespace_from_reference("e_c2d/sys.json")).unwrap(),
    )
    .unwrap();
    std::fs::write(
        d.join("r20.json"),
        serde_json::to_string(&statespace_from_reference("c_rand20/sys.json")).unwrap(),
    )
    .unwrap();
    let runs: [&[&str]; 4] = [
        &["c2d", "g.json", "--dt", "0.01", "-o", "t.json"],
        &["c2d", "g.json", "--dt", "0.01", "--method", "zoh", "-o", "z.json"],
        &["d2c", "t.json", "-o", "back.json"],
        &["reduce", "r20.json", "--order", "8", "-o", "red.json"],
    ];
    for args in runs {
        let out = run_in(d, args);
        assert_eq!(code(&out), 0, "{args:?}: {}", stderr(&out));
        let written = read_json(&d.join(args[args.len() - 1]));
        assert_valid("statespace", &written);
    }
    assert!(read_json(&d.join("red.json"))["reduction"].is_object());
}

#[test]
fn run_sidecar_written_by_simulate_validates() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A pass-through controller u = r (as in tests/cli/simulate.rs); no stage writes a
    // controller from scratch cheaply, so the hand-written one is checked as input.
    let k = json!({"kind": "controller", "schema_version": 1, "dt": 0.01, "A": [], "B": [],
        "C": [[]], "D": [[1.0, 0.0]], "inputs": ["r", "a_m"], "outputs": ["u"],
        "axis": "x", "gamma": 1.0, "iteration": 1});
    assert_valid("controller", &k);
    let mut bad = k.clone();
    bad["axis"] = json!("z");
    assert!(!is_valid("controller", &bad));
    std::fs::write(d.join("k.json"), serde_json::to_string(&k).unwrap()).unwrap();
    let plant = crate::support::examples("xytable.json").display().to_string();
    let base = ["simulate", "--plant", &plant, "--spring", "7", "--signal", "sine", "--duration"];
    for extra in [&["1", "-o", "a.csv"][..], &["1", "--controller", "k.json", "-o", "b.csv"][..]] {
        let out = run_in(d, &[&base[..], extra].concat());
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let csv = extra[extra.len() - 1];
        assert_valid("run", &read_json(&d.join(format!("{csv}.json"))));
    }
}

#[test]
fn shipped_campaigns_and_weight_specs_validate() {
    // Campaigns and weight specs are inputs (no stage writes one): the examples must fit.
    for name in ["ident-x.json", "ident-y.json", "test-grid.json"] {
        let c = read_json(&crate::support::examples(&format!("campaigns/{name}")));
        assert_valid("campaign", &c);
    }
    for name in ["weights-x.json", "weights-y.json"] {
        assert_valid("weights_spec", &read_json(&crate::support::examples(name)));
    }
    let mut bad = read_json(&crate::support::examples("weights-x.json"));
    bad["Vd"] = json!({"fit": {"tolerance_db": 3}});
    assert!(!is_valid("weights_spec", &bad), "a fit needs max_order");
}

/// A synthetic first-loop run at 100 Hz (as in tests/cli/identify.rs): x_m = G u + noise,
/// G = g (0.02q⁻¹ + 0.018q⁻²)/(1 − 1.9q⁻¹ + 0.938q⁻²), F_pd = 400 (u − x_m).
fn synthetic_run(dir: &Path, name: &str, n: usize, seed: u64, g: f64) -> String {
    let (u, e) = (crate::support::lcg(seed, n), crate::support::lcg(seed + 77, n));
    let mut x = vec![0.0; n];
    for t in 2..n {
        x[t] = 1.9 * x[t - 1] - 0.938 * x[t - 2] + g * (0.02 * u[t - 1] + 0.018 * u[t - 2]);
    }
    let mut text = String::from("t,u_x,x_m,F_pd_x\n");
    for t in 0..n {
        let xm = x[t] + 1e-3 * e[t];
        text.push_str(&format!("{},{},{},{}\n", t as f64 * 0.01, u[t], xm, 400.0 * (u[t] - xm)));
    }
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

#[test]
fn models_and_bound_written_by_the_binary_validate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut models = Vec::new();
    for (i, g) in [1.0, 1.1].iter().enumerate() {
        let run = synthetic_run(d, &format!("run{i}.csv"), 3000, 10 + i as u64, *g);
        let model = format!("model{i}.json");
        let args = ["identify", &run, "--na", "10", "--nb", "10", "--order", "2", "-o", &model];
        let out = run_in(d, &args);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        assert_valid("model", &read_json(&d.join(&model)));
        models.push(model);
    }
    let out = run_in(d, &["bound", &models[0], &models[1], "-o", "bound.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let b = read_json(&d.join("bound.json"));
    assert_valid("bound", &b);
    assert_valid("statespace", &b["nominal"]);
}

#[test]
fn a_model_with_saturation_validates() {
    // The synthetic run with an applied force F_x = F_pd_x clipped to its value at 246 N in
    // samples 1000 … 1009: the model carries a `saturation` entry.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = synthetic_run(d, "run.csv", 3000, 12, 1.0);
    let text = std::fs::read_to_string(d.join(&run)).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let f = match i {
            0 => "F_x".to_string(),
            _ if (1001..1011).contains(&i) => "246".to_string(),
            _ => line
                .rsplit(',')
                .next()
                .unwrap()
                .parse::<f64>()
                .unwrap()
                .clamp(-200.0, 200.0)
                .to_string(),
        };
        out.push_str(&format!("{line},{f}\n"));
    }
    std::fs::write(d.join("sat.csv"), out).unwrap();
    let args = ["identify", "sat.csv", "--na", "10", "--nb", "10", "--order", "2", "-o", "m.json"];
    let o = run_in(d, &args);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let m = read_json(&d.join("m.json"));
    assert_eq!(m["saturation"]["samples"], 10, "{}", m["saturation"]);
    assert_valid("model", &m);
}

#[test]
fn weights_designs_controllers_and_eval_written_by_the_binary_validate() {
    // The XY chain on the synthetic bound: weights → synthesize (iteration 1) → reduce →
    // synthesize --previous (a combined design) → reduce --auto → evaluate on one case.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    crate::synthesize_xy::setup(d);
    assert_valid("weights", &read_json(&d.join("w.json")));
    let ok = |args: &[&str]| {
        let out = run_in(d, args);
        assert_eq!(code(&out), 0, "{args:?}: {}", stderr(&out));
    };
    ok(&["synthesize", "--bound", "bound.json", "--weights", "w.json", "-o", "d1.json"]);
    assert_valid("design", &read_json(&d.join("d1.json")));
    ok(&["reduce", "d1.json", "--auto", "-o", "k1.json"]);
    assert_valid("controller", &read_json(&d.join("k1.json")));
    ok(&[
        "synthesize",
        "--bound",
        "bound.json",
        "--weights",
        "w.json",
        "--previous",
        "k1.json",
        "-o",
        "d2.json",
    ]);
    let d2 = read_json(&d.join("d2.json"));
    assert_valid("design", &d2);
    ok(&["reduce", "d2.json", "--auto", "-o", "k2.json"]);
    assert_valid("controller", &read_json(&d.join("k2.json")));

    let campaign = json!({"kind": "campaign", "schema_version": 1, "seed": 1,
        "blocks": [{"axis": "x", "springs": [7], "y": [0.25], "signals": ["sine"]}]});
    std::fs::write(d.join("c.json"), campaign.to_string()).unwrap();
    let plant = crate::support::examples("xytable.json");
    let out = run_in(
        d,
        &[
            "evaluate",
            "--plant",
            plant.to_str().unwrap(),
            "--campaign",
            "c.json",
            "--controller",
            "k1.json",
            "-o",
            "e.json",
        ],
    );
    // A stability verdict (exit 1) still writes the artifact.
    assert!(matches!(code(&out), 0 | 1), "{}", stderr(&out));
    let e = read_json(&d.join("e.json"));
    assert_valid("eval", &e);
    // The schemas are not vacuous: a wrong verdict or a missing margin is refused.
    let mut bad = e.clone();
    bad["cases"][0]["first_loop"]["verdict_x"] = json!({"verdict": "fine"});
    assert!(!is_valid("eval", &bad));
    let mut bad = read_json(&d.join("w.json"));
    bad["margins"].as_object_mut().unwrap().remove("wu_vd_over_cover");
    assert!(!is_valid("weights", &bad));
    let mut bad = d2.clone();
    bad["combination"].as_object_mut().unwrap().remove("new");
    assert!(!is_valid("design", &bad));
}
