//! `xytable bound` on models of several outputs (issue 18): the cover per output channel next
//! to the first output's, valid against the schema, the same bytes for the same inputs, and
//! a mix of single-output and multi-output models refused.

use crate::support::{assert_fails, code, read_json, run_in, stderr, write_three_output_record};
use serde_json::Value;
use std::path::{Path, PathBuf};

const COLUMNS: [&str; 3] = ["x_m", "enc_r_x", "enc_l_x"];

/// One record of [`write_three_output_record`], its noise seeded 100 after its input.
fn write_record(dir: &Path, name: &str, seed: u64, gains: [f64; 3]) -> PathBuf {
    write_three_output_record(dir, name, seed, seed + 100, gains)
}

fn identify(dir: &Path, run: &Path, columns: &str, out: &str) {
    let args = ["identify", run.to_str().unwrap(), "--input-column", "u_x", "--output-column"];
    let fixed = ["--na", "6", "--nb", "6", "--order", "2", "--decimate", "1", "-o", out];
    let r = run_in(dir, &[&args[..], &[columns], &fixed[..]].concat());
    assert_eq!(code(&r), 0, "{}", stderr(&r));
}

fn numbers(v: &Value) -> Vec<f64> {
    serde_json::from_value(v.clone()).unwrap()
}

#[test]
fn bound_of_multi_output_models_covers_each_channel() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let gains = [[1.0, 1.0, 1.0], [1.1, 0.9, 1.2], [0.95, 1.15, 0.8]];
    let mut models = Vec::new();
    for (i, g) in gains.iter().enumerate() {
        let run = write_record(d, &format!("rec{i}.csv"), 11 + 7 * i as u64, *g);
        let name = format!("m{i}.json");
        identify(d, &run, &COLUMNS.join(","), &name);
        models.push(name);
    }
    let mut args = vec!["bound"];
    args.extend(models.iter().map(String::as_str));
    args.extend(["-o", "b.json"]);
    let r = run_in(d, &args);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let b = read_json(&d.join("b.json"));
    let npts = b["omega_rad_s"].as_array().unwrap().len();
    let nominal = read_json(&d.join(b["nominal_file"].as_str().unwrap()));
    assert_eq!(b["nominal_channels"], nominal["outputs"]["low_order"]);
    assert_eq!(b["nominal_channels"]["outputs"], serde_json::json!(COLUMNS));
    let channels = b["channels"].as_array().expect("channels");
    assert_eq!(channels.len(), 3);
    for (k, (c, column)) in channels.iter().zip(COLUMNS).enumerate() {
        assert_eq!(c["column"], column);
        let cover = numbers(&c["cover"]);
        let variance = numbers(&c["cover_variance_only"]);
        assert_eq!((cover.len(), variance.len()), (npts, npts), "channel {k}");
        for key in ["cover_set_by", "cover_variance_only_set_by"] {
            let by = c[key].as_array().unwrap();
            assert_eq!(by.len(), npts, "channel {k} {key}");
            assert!(by.iter().all(|i| i.as_u64().unwrap() < 3), "channel {k} {key}");
        }
        assert!(cover.iter().zip(&variance).all(|(a, v)| a >= v), "channel {k}");
        let g_nom = match k {
            0 => &nominal["grid"]["g_low"],
            _ => &nominal["outputs"]["further"][k - 1]["grid"]["g_low"],
        };
        assert_eq!(&c["nominal_response"], g_nom, "channel {k}");
    }
    // Channel 0 is the top level, which is computed from the first outputs as before.
    for key in [
        "cover",
        "cover_variance_only",
        "cover_set_by",
        "cover_variance_only_set_by",
        "nominal_response",
    ] {
        assert_eq!(channels[0][key], b[key], "{key}");
    }
    // The records' gains differ per channel, so do the covers.
    assert_ne!(channels[1]["cover"], channels[2]["cover"]);
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/bound.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).expect("bound schema compiles");
    let errors: Vec<String> = validator.iter_errors(&b).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "bound.json against its schema: {errors:?}");
    let first = std::fs::read(d.join("b.json")).unwrap();
    // Same inputs, same bytes.
    let r = run_in(d, &args);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert_eq!(std::fs::read(d.join("b.json")).unwrap(), first);
    // A single-output model among multi-output ones: exit 2 naming the file and both column
    // lists, in either order, and nothing written.
    identify(d, &d.join("rec1.csv"), "x_m", "single.json");
    let lists = ["[x_m]", "[x_m, enc_r_x, enc_l_x]"];
    for (a, b) in [("m0.json", "single.json"), ("single.json", "m0.json")] {
        let r = run_in(d, &["bound", a, b, "-o", "mixed.json"]);
        assert_fails(&r, 2, &[b, a, lists[0], lists[1]], &d.join("mixed.json"));
    }
}
