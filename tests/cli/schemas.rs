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
fn assert_valid(kind: &str, instance: &Value) {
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
        kinds.push(kind.to_string());
    }
    kinds.sort();
    for k in ["analysis", "generalized_plant", "statespace"] {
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
