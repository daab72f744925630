//! `xytable plant`: a plant file checked and written again, with a first loop's motor
//! encoder weight set; bad weights refused with exit 2 and no output.

use crate::support::{assert_fails, code, examples, read_json, run_in, stderr};
use std::path::Path;

#[test]
fn plant_sets_the_encoder_weight_and_refuses_a_bad_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plant = examples("xytable.json").display().to_string();
    let o = run_in(d, &["plant", &plant, "--encoder-weight-x", "0.4", "-o", "p.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let written = read_json(&d.join("p.json"));
    let given = read_json(Path::new(&plant));
    assert_eq!(written["first_loop"]["x"]["encoder_weight"], 0.4);
    assert!(written["first_loop"]["y"].get("encoder_weight").is_none());
    // Everything else is the input's.
    for key in ["x", "y", "sensor", "springs_kn_per_m", "signals"] {
        assert_eq!(written[key], given[key], "{key}");
    }
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/plant.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).expect("plant schema compiles");
    let errors: Vec<String> = validator.iter_errors(&written).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "p.json against its schema: {errors:?}");
    // The written file is a plant the other commands read.
    let o = run_in(d, &["plant", "p.json", "-o", "q.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(read_json(&d.join("q.json"))["first_loop"], written["first_loop"]);
    let out = d.join("bad.json");
    let o = run_in(d, &["plant", &plant, "--encoder-weight-y", "1.5", "-o", "bad.json"]);
    assert_fails(&o, 2, &["--encoder-weight-y", "1.5"], &out);
    let mut off = given.clone();
    off["encoders"] = serde_json::json!({"enabled": false});
    std::fs::write(d.join("off.json"), off.to_string()).unwrap();
    let o = run_in(d, &["plant", "off.json", "--encoder-weight-x", "0.4", "-o", "bad.json"]);
    assert_fails(&o, 2, &["off.json", ".first_loop.x.encoder_weight", ".encoders.enabled"], &out);
}
