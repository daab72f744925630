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

/// `--if-encoders-on`, how the pipeline applies its blend to any plant: with the encoders
/// on it sets the weights as without it; with them off it writes the plant's own first
/// loops (the camera alone) and says so on stderr and in the file's warnings.
#[test]
fn plant_if_encoders_on_keeps_the_camera_where_there_are_none() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plant = examples("xytable.json").display().to_string();
    let args = ["--encoder-weight-x", "0.4", "--encoder-weight-y", "0.4", "--if-encoders-on"];
    let o = run_in(d, &[&["plant", plant.as_str()][..], &args, &["-o", "on.json"]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let on = read_json(&d.join("on.json"));
    assert_eq!(on["first_loop"]["x"]["encoder_weight"], 0.4);
    assert_eq!(on["first_loop"]["y"]["encoder_weight"], 0.4);
    assert_eq!(on["warnings"], serde_json::json!([]));

    let mut off = read_json(Path::new(&plant));
    off["encoders"] = serde_json::json!({"enabled": false});
    std::fs::write(d.join("off.json"), off.to_string()).unwrap();
    let o = run_in(d, &[&["plant", "off.json"][..], &args, &["-o", "cam.json"]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("warning") && err.contains(".encoders.enabled"), "{err}");
    let cam = read_json(&d.join("cam.json"));
    assert!(cam["first_loop"]["x"].get("encoder_weight").is_none_or(|w| w == 0.0));
    assert!(cam["first_loop"]["y"].get("encoder_weight").is_none_or(|w| w == 0.0));
    let warnings = cam["warnings"].as_array().unwrap();
    assert!(warnings.len() == 1 && warnings[0].as_str().unwrap().contains("off.json"));
    // The file written is a plant the simulator runs.
    let o = run_in(d, &["plant", "cam.json", "-o", "again.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}
