//! The bad-input catalogue (issue 7): every subcommand against every kind of bad input an
//! engineer's files and command lines can hold — empty or truncated files, the wrong `kind`,
//! an unknown `schema_version`, unknown fields, NaN / ±inf / 1e308, text in numeric CSV
//! columns, duplicate column names, huge orders, zero or negative sample times, non-monotone
//! time, a folder where a file belongs, and an output that cannot be written.
//!
//! One table row per case (`catalogue!` below makes each row its own test, so the test
//! output reads as the catalogue). Every row asserts the exit code (2 bad input, 3 numerical
//! breakdown), that stderr names the file and the field (JSON path, CSV column or flag), and
//! that the folder is as it was: every input byte for byte, no output, no temporary. Windows
//! line endings and a UTF-8 BOM are not bad input: the `accepted_*` tests check that they
//! give the same artifact as the clean file (those and the `trust2_*` cases are in
//! `catalogue_trust.rs`).
//!
//! The `trust2_*` cases (issue 14) are what a hostile user found outside the first table:
//! outputs on inputs or on each other, partial outputs, signals, closed or full stdout,
//! non-UTF-8 names, artifacts of the other axis, repeated JSON keys, special files and
//! values beyond their physical range.
//!
//! Fixtures are small and made here: a synthetic first-loop run (1000 samples at 100 Hz),
//! the model, bound, weights and design the binary makes from it (once per test process),
//! and the repository's example plant and weight spec.

use crate::support::{code, examples, run_in, stderr};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::OnceLock;

// ---------------------------------------------------------------------------------------
// Fixtures

use crate::support::lcg;

/// A synthetic first-loop run at 100 Hz (as tests/cli/identify.rs): x_m = G u + noise with
/// a damped second-order G of static gain `g`, and F_pd = 400 (u − x_m). `eol` ends lines.
pub fn run_text(n: usize, seed: u64, g: f64, eol: &str) -> String {
    let u = lcg(seed, n);
    let e = lcg(seed + 77, n);
    let mut x = vec![0.0; n];
    for t in 2..n {
        x[t] = 1.9 * x[t - 1] - 0.938 * x[t - 2] + g * (0.02 * u[t - 1] + 0.018 * u[t - 2]);
    }
    let mut text = format!("t,u_x,x_m,F_pd_x{eol}");
    for t in 0..n {
        let xm = x[t] + 1e-3 * e[t];
        let _ = write!(text, "{},{},{},{}{eol}", t as f64 * 0.01, u[t], xm, 400.0 * (u[t] - xm));
    }
    text
}

/// The clean estimation run.
pub fn run_csv() -> String {
    run_text(1000, 10, 1.0, "\n")
}

/// The run with row `row` (1-based, the header is row 1) replaced by `f(fields)`.
pub fn run_with_row(row: usize, f: impl FnOnce(&mut Vec<String>)) -> String {
    let mut lines: Vec<String> = run_csv().lines().map(str::to_string).collect();
    let mut fields: Vec<String> = lines[row - 1].split(',').map(str::to_string).collect();
    f(&mut fields);
    lines[row - 1] = fields.join(",");
    lines.join("\n") + "\n"
}

/// The run with column `col` (0-based) of every data row replaced by `f(row index, value)`.
pub fn run_with_column(col: usize, f: impl Fn(usize, f64) -> String) -> String {
    let mut out = String::new();
    for (i, line) in run_csv().lines().enumerate() {
        if i == 0 {
            out.push_str(line);
        } else {
            let mut fields: Vec<String> = line.split(',').map(str::to_string).collect();
            fields[col] = f(i - 1, fields[col].parse().unwrap());
            out.push_str(&fields.join(","));
        }
        out.push('\n');
    }
    out
}

/// Runs the binary in a fresh folder holding `files`, asserts success, returns `out`'s text.
pub fn make(files: &[(&str, &str)], args: &[&str], out: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in files {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let o = run_in(dir.path(), args);
    assert_eq!(code(&o), 0, "fixture {args:?}: {}", stderr(&o));
    std::fs::read_to_string(dir.path().join(out)).unwrap()
}

/// What the pipeline makes from the synthetic runs: two models, their bound, the weights
/// for it (examples/weights-x.json) and the design (made once per test process).
pub struct Pipeline {
    pub model: String,
    pub model2: String,
    pub bound: String,
    pub weights: String,
    pub design: String,
}

pub fn pipeline() -> &'static Pipeline {
    static P: OnceLock<Pipeline> = OnceLock::new();
    P.get_or_init(|| {
        let run1 = run_csv();
        let run2 = run_text(1000, 11, 1.1, "\n");
        let model = make(&[("run.csv", &run1)], &["identify", "run.csv", "-o", "m.json"], "m.json");
        let model2 =
            make(&[("run.csv", &run2)], &["identify", "run.csv", "-o", "m.json"], "m.json");
        let bound = make(
            &[("m1.json", &model), ("m2.json", &model2)],
            &["bound", "m1.json", "m2.json", "-o", "b.json"],
            "b.json",
        );
        let spec = std::fs::read_to_string(examples("weights-x.json")).unwrap();
        let weights = make(
            &[("b.json", &bound), ("spec.json", &spec)],
            &["weights", "b.json", "--spec", "spec.json", "-o", "w.json"],
            "w.json",
        );
        let design = make(
            &[("b.json", &bound), ("w.json", &weights)],
            &["synthesize", "--bound", "b.json", "--weights", "w.json", "-o", "d.json"],
            "d.json",
        );
        Pipeline { model, model2, bound, weights, design }
    })
}

pub fn plant() -> String {
    std::fs::read_to_string(examples("xytable.json")).unwrap()
}

pub fn spec() -> String {
    std::fs::read_to_string(examples("weights-x.json")).unwrap()
}

/// One case of plant-model.md's worst case: spring 7 at y = +0.25 m, the sine test.
pub const CAMPAIGN: &str = r#"{"kind":"campaign","schema_version":1,"seed":1,
 "blocks":[{"axis":"x","springs":[7],"y":[0.25],"signals":["sine"]}]}"#;

/// A static pass-through controller u = r (the first loop alone).
pub const CONTROLLER: &str = r#"{"kind":"controller","schema_version":1,"dt":0.01,"A":[],"B":[],
 "C":[[]],"D":[[1,0]],"axis":"x","gamma":1.0,"iteration":1}"#;

/// A stable continuous 3-state system.
pub const SYS: &str = r#"{"kind":"statespace","schema_version":1,"dt":null,
 "A":[[-1,0.5,0],[0,-2,1],[0,0,-3]],"B":[[1],[0],[1]],"C":[[1,1,0]],"D":[[0]]}"#;

/// A stable discrete 2-state system at 0.01 s.
pub const SYS_D: &str = r#"{"kind":"statespace","schema_version":1,"dt":0.01,
 "A":[[0.9,0.1],[0,0.5]],"B":[[1],[1]],"C":[[1,0]],"D":[[0]]}"#;

/// A small generalized plant (nmeas = ncon = 1; its P21 has a zero at s = 0, but the
/// catalogue only needs a well-formed file to spoil).
pub const GP: &str = r#"{"kind":"generalized_plant","schema_version":1,"dt":null,
 "A":[[-1]],"B":[[1,1]],"C":[[1],[0],[-1]],"D":[[0,0],[0,1],[1,0]],"nmeas":1,"ncon":1}"#;

/// The shared reference problem a_mixsens (tests/fixtures/reference/PROVENANCE.md) as a
/// `generalized_plant` artifact: a plant synthesize solves.
pub fn gp_reference() -> String {
    let v = crate::support::read_json(&crate::support::reference("a_mixsens/plant.json"));
    let art = json!({
        "kind": "generalized_plant", "schema_version": 1, "dt": v["dt"],
        "A": v["A"], "B": v["B"], "C": v["C"], "D": v["D"],
        "nmeas": v["nmeas"], "ncon": v["ncon"],
    });
    serde_json::to_string_pretty(&art).unwrap()
}

/// `text` (JSON) with `edit` applied.
pub fn edit(text: &str, f: impl FnOnce(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(text).unwrap();
    f(&mut v);
    serde_json::to_string_pretty(&v).unwrap()
}

/// `text` with one field `"field": value` replaced by `"field": raw` (for JSON that
/// serde_json cannot write: NaN, Infinity, 1e400).
pub fn raw(text: &str, field: &str, raw: &str) -> String {
    let v: Value = serde_json::from_str(text).unwrap();
    let mut obj = v.as_object().unwrap().clone();
    obj.insert(field.into(), json!("@RAW@"));
    serde_json::to_string(&obj).unwrap().replace("\"@RAW@\"", raw)
}

/// The first `frac` of `text` (a truncated file).
pub fn truncated(text: &str, frac: f64) -> String {
    text.chars().take((text.chars().count() as f64 * frac) as usize).collect()
}

// ---------------------------------------------------------------------------------------
// The case runner

/// What a fixture file is.
pub enum Content {
    Text(String),
    Bytes(Vec<u8>),
    Dir,
    /// A symbolic link to the given path.
    Symlink(String),
    /// A named pipe (nobody reads or writes it).
    Fifo,
    /// A hard link to the given file (made earlier in the list).
    HardLink(String),
}

/// One catalogue row: the files, the command line, the expected exit code, what stderr must
/// name, and the outputs that must not exist afterwards.
pub struct Case {
    files: Vec<(String, Content)>,
    args: Vec<String>,
    code: i32,
    needles: Vec<String>,
    absent: Vec<String>,
    /// Text stderr must not hold.
    lacks: Vec<String>,
    /// For a case that succeeds: the files it must have written.
    written: Vec<String>,
}

/// A case running `args`; the outputs named by -o/--out/--output/--out-dir/--plots/--svg
/// must not exist afterwards (unless they existed before, as a folder or a file).
pub fn case(args: &[&str]) -> Case {
    Case {
        files: Vec::new(),
        args: args.iter().map(|s| s.to_string()).collect(),
        code: 2,
        needles: Vec::new(),
        absent: Vec::new(),
        lacks: Vec::new(),
        written: Vec::new(),
    }
}

/// What a folder holds, recursively, without following links: each path with the file's
/// bytes (`None` for a folder, a link's target as bytes, or a fifo).
pub fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Option<Vec<u8>>> {
    let mut out = std::collections::BTreeMap::new();
    fn go(root: &Path, dir: &Path, out: &mut std::collections::BTreeMap<String, Option<Vec<u8>>>) {
        let Ok(rd) = std::fs::read_dir(dir) else { return };
        for e in rd.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            let content = if meta.file_type().is_symlink() {
                Some(std::fs::read_link(&p).unwrap().to_string_lossy().as_bytes().to_vec())
            } else if meta.is_file() {
                Some(std::fs::read(&p).unwrap())
            } else {
                None
            };
            out.insert(rel, content);
            if meta.is_dir() {
                go(root, &p, out);
            }
        }
    }
    go(dir, dir, &mut out);
    out
}

impl Case {
    pub fn file(mut self, name: &str, text: impl Into<String>) -> Self {
        self.files.push((name.into(), Content::Text(text.into())));
        self
    }
    pub fn bytes(mut self, name: &str, bytes: &[u8]) -> Self {
        self.files.push((name.into(), Content::Bytes(bytes.to_vec())));
        self
    }
    pub fn dir(mut self, name: &str) -> Self {
        self.files.push((name.into(), Content::Dir));
        self
    }
    pub fn symlink(mut self, name: &str, target: &str) -> Self {
        self.files.push((name.into(), Content::Symlink(target.into())));
        self
    }
    pub fn hard_link(mut self, name: &str, target: &str) -> Self {
        self.files.push((name.into(), Content::HardLink(target.into())));
        self
    }
    pub fn fifo(mut self, name: &str) -> Self {
        self.files.push((name.into(), Content::Fifo));
        self
    }
    /// Exit code and what stderr must mention (the file, the field, the value).
    pub fn fails(mut self, code: i32, needles: &[&str]) -> Self {
        self.code = code;
        self.needles = needles.iter().map(|s| s.to_string()).collect();
        self
    }
    /// A case that must succeed, write `written` and print `needles` on stderr.
    pub fn succeeds(mut self, written: &[&str], needles: &[&str]) -> Self {
        self.code = 0;
        self.written = written.iter().map(|s| s.to_string()).collect();
        self.needles = needles.iter().map(|s| s.to_string()).collect();
        self
    }
    /// Text stderr must not hold.
    pub fn lacks(mut self, text: &str) -> Self {
        self.lacks.push(text.into());
        self
    }
    /// A further output that must not exist (e.g. simulate's sidecar).
    pub fn absent(mut self, path: &str) -> Self {
        self.absent.push(path.into());
        self
    }

    pub fn run(self) {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for (name, content) in &self.files {
            let p = d.join(name);
            if let Some(parent) = p.parent() {
                std::fs::create_dir_all(parent).unwrap();
            }
            match content {
                Content::Text(t) => std::fs::write(&p, t).unwrap(),
                Content::Bytes(b) => std::fs::write(&p, b).unwrap(),
                Content::Dir => std::fs::create_dir_all(&p).unwrap(),
                Content::Symlink(target) => std::os::unix::fs::symlink(target, &p).unwrap(),
                Content::HardLink(target) => std::fs::hard_link(d.join(target), &p).unwrap(),
                Content::Fifo => {
                    let ok = std::process::Command::new("mkfifo").arg(&p).status().unwrap();
                    assert!(ok.success(), "mkfifo {}", p.display());
                }
            }
        }
        let mut outputs = self.absent.clone();
        for w in self.args.windows(2) {
            if ["-o", "--out", "--output", "--out-dir", "--plots", "--svg"].contains(&&*w[0]) {
                outputs.push(w[1].clone());
            }
        }
        let before = snapshot(d);
        let args: Vec<&str> = self.args.iter().map(String::as_str).collect();
        let out = run_in(d, &args);
        let err = stderr(&out);
        assert_eq!(code(&out), self.code, "xytable {}\nstderr: {err}", args.join(" "));
        assert!(!err.contains("panicked"), "a panic: {err}");
        for n in &self.needles {
            assert!(err.contains(n.as_str()), "stderr should mention {n:?}: {err}");
        }
        for n in &self.lacks {
            assert!(!err.contains(n.as_str()), "stderr should not hold {n:?}: {err}");
        }
        let after = snapshot(d);
        if self.code == 0 {
            for w in &self.written {
                assert!(d.join(w).is_file(), "{w} was not written");
            }
            // Every file that was there is unchanged, except what the command writes.
            for (name, content) in &before {
                if !self.written.contains(name) && !outputs.contains(name) {
                    assert_eq!(after.get(name), Some(content), "{name} was changed");
                }
            }
        } else {
            // A refusal leaves the folder as it was: every input byte for byte, no output,
            // no folder, no temporary.
            for (name, content) in &before {
                assert_eq!(after.get(name), Some(content), "{name} was changed or removed");
            }
            let new: Vec<&String> = after.keys().filter(|k| !before.contains_key(*k)).collect();
            assert!(new.is_empty(), "a failure left {new:?} behind");
        }
        // No temporary file of an atomic write is left behind either.
        let left: Vec<String> = walk(d).into_iter().filter(|n| n.contains(".tmp-")).collect();
        assert!(left.is_empty(), "temporary files left: {left:?}");
    }
}

/// Every file name under `dir` (recursively).
pub fn walk(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            out.push(e.file_name().to_string_lossy().into_owned());
            if p.is_dir() {
                out.extend(walk(&p));
            }
        }
    }
    out
}

/// One `#[test]` per row, named after the row.
macro_rules! catalogue {
    ($($(#[$meta:meta])* $name:ident: $case:expr;)*) => {
        $( $(#[$meta])* #[test] fn $name() { $case.run() } )*
    };
}
pub(crate) use catalogue;

pub const IDENTIFY: &[&str] = &["identify", "run.csv", "-o", "model.json"];

pub fn identify_with(run: String) -> Case {
    case(IDENTIFY).file("run.csv", run)
}

pub fn identify_flags(flags: &[&str]) -> Case {
    let mut args = IDENTIFY.to_vec();
    args.extend_from_slice(flags);
    case(&args).file("run.csv", run_csv())
}

pub fn simulate_with_plant(plant: String, extra: &[&str]) -> Case {
    let mut args = vec!["simulate", "--plant", "plant.json", "--signal", "sine", "--duration", "1"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-o", "run.csv"]);
    case(&args).file("plant.json", plant).absent("run.csv.json")
}

pub fn simulate_flags(flags: &[&str]) -> Case {
    let mut args = vec!["simulate", "--plant", "plant.json", "--signal", "sine"];
    args.extend_from_slice(flags);
    args.extend_from_slice(&["-o", "run.csv"]);
    case(&args).file("plant.json", plant()).absent("run.csv.json")
}

pub fn bound_with(model: String) -> Case {
    case(&["bound", "m1.json", "m2.json", "-o", "bound.json"])
        .file("m1.json", pipeline().model.clone())
        .file("m2.json", model)
}

pub fn weights_with(bound: String, spec: String) -> Case {
    case(&["weights", "bound.json", "--spec", "spec.json", "-o", "weights.json"])
        .file("bound.json", bound)
        .file("spec.json", spec)
}

pub fn spec_with(f: impl FnOnce(&mut Value)) -> Case {
    weights_with(pipeline().bound.clone(), edit(&spec(), f))
}

pub fn synthesize_xy(bound: String, weights: String, extra: &[&str]) -> Case {
    let mut args = vec!["synthesize", "--bound", "bound.json", "--weights", "weights.json"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-o", "design.json"]);
    case(&args).file("bound.json", bound).file("weights.json", weights)
}

pub fn synthesize_gp(gp: String) -> Case {
    case(&["synthesize", "--generalized-plant", "gp.json", "-o", "design.json"]).file("gp.json", gp)
}

pub fn reduce_with(input: String, flags: &[&str]) -> Case {
    let mut args = vec!["reduce", "in.json"];
    args.extend_from_slice(flags);
    args.extend_from_slice(&["-o", "out.json"]);
    case(&args).file("in.json", input)
}

pub fn evaluate_with(plant: String, campaign: String, controller: String, extra: &[&str]) -> Case {
    let mut args = vec![
        "evaluate",
        "--plant",
        "plant.json",
        "--campaign",
        "campaign.json",
        "--controller",
        "k.json",
        "--linear-y",
        "0",
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-o", "eval.json"]);
    case(&args).file("plant.json", plant).file("campaign.json", campaign).file("k.json", controller)
}

pub fn evaluate_controller(controller: String) -> Case {
    evaluate_with(plant(), CAMPAIGN.into(), controller, &[])
}

pub fn analyze_with(sys: String) -> Case {
    case(&["analyze", "sys.json", "-o", "out.json"]).file("sys.json", sys)
}

pub fn c2d_with(sys: String, flags: &[&str]) -> Case {
    let mut args = vec!["c2d", "sys.json"];
    args.extend_from_slice(flags);
    args.extend_from_slice(&["-o", "out.json"]);
    case(&args).file("sys.json", sys)
}

pub fn d2c_with(sys: String, flags: &[&str]) -> Case {
    let mut args = vec!["d2c", "sys.json"];
    args.extend_from_slice(flags);
    args.extend_from_slice(&["-o", "out.json"]);
    case(&args).file("sys.json", sys)
}

// ---------------------------------------------------------------------------------------
// The catalogue

catalogue! {
    // simulate: the plant file, the reference CSV, the campaign and the flags.
    simulate_empty_plant_file:
        simulate_with_plant(String::new(), &[]).fails(2, &["plant.json", "empty"]);
    simulate_truncated_plant_file:
        simulate_with_plant(truncated(&plant(), 0.5), &[]).fails(2, &["plant.json", "invalid JSON", "line"]);
    simulate_plant_of_the_wrong_kind:
        simulate_with_plant(edit(&plant(), |v| v["kind"] = json!("campaign")), &[])
            .fails(2, &["plant.json", ".kind", "\"plant\"", "\"campaign\""]);
    simulate_plant_with_an_unknown_schema_version:
        simulate_with_plant(edit(&plant(), |v| v["schema_version"] = json!(99)), &[])
            .fails(2, &["plant.json", ".schema_version", "99"]);
    simulate_plant_with_an_unknown_field:
        simulate_with_plant(edit(&plant(), |v| v["x"]["colour"] = json!("red")), &[])
            .fails(2, &["plant.json", ".x", "colour"]);
    simulate_plant_with_nan:
        simulate_with_plant(raw(&plant(), "sample_time_s", "NaN"), &[])
            .fails(2, &["plant.json", "invalid JSON", "line 1"]);
    simulate_plant_with_an_out_of_range_number_1e400:
        simulate_with_plant(raw(&plant(), "sample_time_s", "1e400"), &[])
            .fails(2, &["plant.json", "invalid JSON", "out of range"]);
    simulate_plant_with_a_zero_sample_time:
        simulate_with_plant(edit(&plant(), |v| v["sample_time_s"] = json!(0.0)), &[])
            .fails(2, &["plant.json", ".sample_time_s", "positive"]);
    simulate_plant_with_a_negative_sample_time:
        simulate_with_plant(edit(&plant(), |v| v["sample_time_s"] = json!(-0.01)), &[])
            .fails(2, &["plant.json", ".sample_time_s", "-0.01"]);
    simulate_plant_with_a_1e308_spring:
        simulate_with_plant(edit(&plant(), |v| v["springs_kn_per_m"][6] = json!(1e308)), &[])
            .fails(2, &["plant.json", ".springs_kn_per_m[6]", "at most"]);
    simulate_plant_with_a_1e308_belt_stiffness:
        simulate_with_plant(edit(&plant(), |v| v["x"]["k_belt_n_per_m"] = json!(1e308)), &[])
            .fails(2, &["plant.json", ".x.k_belt_n_per_m", "sub-steps"]);
    simulate_plant_with_a_huge_min_substeps:
        simulate_with_plant(edit(&plant(), |v| v["integrator"]["min_substeps"] = json!(100_000_000)), &[])
            .fails(2, &["plant.json", ".integrator.min_substeps", "sub-steps"]);
    simulate_plant_with_a_1e308_ident_duration:
        simulate_with_plant(edit(&plant(), |v| v["signals"]["ident_x"]["duration_s"] = json!(1e308)), &[])
            .fails(2, &["plant.json", ".signals.ident_x.duration_s", "1e7 samples"]);
    simulate_plant_with_a_two_loop_ident_of_another_duration:
        simulate_with_plant(edit(&plant(), |v| v["signals"]["ident_x_two_loop"]["duration_s"] = json!(40.0)), &[])
            .fails(2, &["plant.json", ".signals.ident_x_two_loop.duration_s", "50 s"]);
    simulate_plant_with_a_negative_block_lowpass:
        simulate_with_plant(edit(&plant(), |v| v["signals"]["ident_y_two_loop"]["block_lowpass_rad_s"] = json!(-1.0)), &[])
            .fails(2, &["plant.json", ".signals.ident_y_two_loop.block_lowpass_rad_s", "-1"]);
    simulate_plant_that_is_a_directory:
        case(&["simulate", "--plant", "plant.json", "--signal", "sine", "-o", "run.csv"])
            .dir("plant.json").fails(2, &["plant.json", "directory"]);
    simulate_duration_1e308:
        simulate_flags(&["--duration", "1e308"]).fails(2, &["--duration", "1e7 samples"]);
    simulate_negative_duration:
        simulate_flags(&["--duration=-1"]).fails(2, &["--duration", "-1"]);
    simulate_stiffness_1e308:
        simulate_flags(&["--k", "1e308"]).fails(2, &["--k", "at most 1e10"]);
    simulate_stiffness_infinite:
        simulate_flags(&["--k", "inf"]).fails(2, &["--k", "inf"]);
    simulate_y_nan:
        simulate_flags(&["--y", "NaN"]).fails(2, &["--y", "NaN"]);
    simulate_reference_csv_with_non_monotone_time:
        case(&["simulate", "--plant", "plant.json", "--reference", "ref.csv", "-o", "run.csv"])
            .file("plant.json", plant())
            .file("ref.csv", "t,r_x\n0,0\n0.02,0.1\n0.01,0.2\n0.03,0.3\n")
            .absent("run.csv.json")
            .fails(2, &["ref.csv", "column t", "does not increase"]);
    simulate_campaign_with_a_huge_spring_number:
        case(&["simulate", "--plant", "plant.json", "--campaign", "c.json", "--out-dir", "out"])
            .file("plant.json", plant())
            .file("c.json", CAMPAIGN.replace("[7]", "[100000]"))
            .fails(2, &["c.json", ".blocks[0].springs[0]", "100000"]);
    simulate_output_in_a_missing_folder:
        case(&["simulate", "--plant", "plant.json", "--signal", "sine", "--duration", "1", "-o", "missing/run.csv"])
            .file("plant.json", plant()).absent("missing/run.csv.json").fails(2, &["missing/run.csv"]);

    // identify: the CSV reader and the orders.
    identify_empty_csv: identify_with(String::new()).fails(2, &["run.csv", "empty"]);
    identify_csv_with_only_a_header: identify_with("t,u_x,x_m\n".into()).fails(2, &["run.csv", "no samples"]);
    identify_truncated_csv:
        identify_with(truncated(&run_csv(), 0.6).rsplit_once(',').unwrap().0.to_string())
            .fails(2, &["run.csv", "row 602", "found record with 2 fields"]);
    identify_csv_that_is_not_utf8:
        case(IDENTIFY).bytes("run.csv", b"t,u_x,x_m\n0,\xff\xfe,1\n").fails(2, &["run.csv", "UTF-8"]);
    identify_text_in_a_numeric_column:
        identify_with(run_with_row(10, |f| f[2] = "abc".into())).fails(2, &["run.csv", "column x_m", "row 10", "abc"]);
    identify_nan_in_a_column:
        identify_with(run_with_row(20, |f| f[1] = "NaN".into())).fails(2, &["run.csv", "column u_x", "row 20", "finite"]);
    identify_infinity_in_a_column:
        identify_with(run_with_row(30, |f| f[2] = "inf".into())).fails(2, &["run.csv", "column x_m", "row 30", "finite"]);
    identify_negative_infinity_in_a_column:
        identify_with(run_with_row(30, |f| f[1] = "-inf".into())).fails(2, &["run.csv", "column u_x", "finite"]);
    identify_1e308_in_a_column:
        identify_with(run_with_row(501, |f| f[2] = "1e308".into())).fails(2, &["run.csv", "column x_m", "row 501", "1e308", "1e150"]);
    identify_1e308_in_the_actuator_column:
        identify_with(run_with_row(501, |f| f[3] = "1e308".into())).fails(2, &["run.csv", "column F_pd_x", "1e150"]);
    identify_duplicate_column_names:
        identify_with(run_csv().replacen("F_pd_x", "x_m", 1)).fails(2, &["run.csv", "header", "`x_m` appears twice"]);
    identify_missing_column:
        identify_flags(&["--output", "y_m"]).fails(2, &["run.csv", "column y_m", "t, u_x, x_m, F_pd_x"]);
    identify_non_monotone_time:
        identify_with(run_with_row(100, |f| f[0] = "0.5".into())).fails(2, &["run.csv", "column t"]);
    identify_zero_sample_time:
        identify_with(run_with_column(0, |_, _| "0".into())).fails(2, &["run.csv", "column t", "increase"]);
    identify_negative_sample_time:
        identify_with(run_with_column(0, |i, _| format!("{}", -0.01 * i as f64))).fails(2, &["run.csv", "column t", "increase"]);
    identify_sample_time_of_1e_minus_308_s:
        identify_with(run_with_column(0, |i, _| format!("{:e}", 1e-308 * i as f64))).fails(2, &["run.csv", "column t", "1e-9"]);
    identify_sample_time_of_1e304_s:
        identify_with(run_with_column(0, |i, _| format!("{:e}", 1e304 * i as f64))).fails(2, &["run.csv", "--omega-min", "Nyquist"]);
    identify_huge_na: identify_flags(&["--na", "100000"]).fails(2, &["run.csv", "na = 100000", "too few"]);
    identify_huge_nb: identify_flags(&["--nb", "100000"]).fails(2, &["run.csv", "nb = 100000", "too few"]);
    identify_huge_order: identify_flags(&["--order", "100000"]).fails(2, &["run.csv", "--order", "100000"]);
    identify_huge_points_per_decade:
        identify_flags(&["--points-per-decade", "100000000"]).fails(2, &["run.csv", "--points-per-decade", "100000000"]);
    identify_zero_decimation: identify_flags(&["--decimate", "0"]).fails(2, &["run.csv", "--decimate"]);
    identify_omega_min_nan: identify_flags(&["--omega-min", "NaN"]).fails(2, &["--omega-min", "NaN"]);
    identify_run_that_is_a_directory: case(IDENTIFY).dir("run.csv").fails(2, &["run.csv", "directory"]);
    identify_empty_validation_file:
        identify_flags(&["--validate", "val.csv"]).file("val.csv", "").fails(2, &["val.csv", "empty"]);
    identify_output_that_is_a_directory:
        case(&["identify", "run.csv", "-o", "out"]).file("run.csv", run_csv()).dir("out").fails(2, &["out", "directory"]);
    identify_output_below_a_file:
        case(&["identify", "run.csv", "-o", "run.csv/model.json"]).file("run.csv", run_csv()).fails(2, &["run.csv/model.json"]);

    // bound: the model files.
    bound_empty_model: bound_with(String::new()).fails(2, &["m2.json", "empty"]);
    bound_truncated_model: bound_with(truncated(&pipeline().model, 0.3)).fails(2, &["m2.json", "invalid JSON"]);
    bound_model_of_the_wrong_kind:
        bound_with(pipeline().bound.clone()).fails(2, &["m2.json", ".kind", "\"model\"", "\"bound\""]);
    bound_model_with_an_unknown_schema_version:
        bound_with(edit(&pipeline().model, |v| v["schema_version"] = json!(2))).fails(2, &["m2.json", ".schema_version", "2"]);
    bound_model_with_an_unknown_field:
        bound_with(edit(&pipeline().model, |v| v["arx"]["comment"] = json!("hand-edited"))).fails(2, &["m2.json", ".arx", "comment"]);
    bound_model_with_a_zero_sample_time:
        bound_with(edit(&pipeline().model, |v| v["dt"] = json!(0.0))).fails(2, &["m2.json", ".dt"]);
    bound_model_with_a_1e308_bound_value:
        bound_with(edit(&pipeline().model, |v| v["grid"]["delta_n"][3] = json!(1e308))).fails(2, &["m2.json", ".grid.delta_n[3]"]);
    bound_model_that_is_a_directory:
        case(&["bound", "m.json", "-o", "bound.json"]).dir("m.json").fails(2, &["m.json", "directory"]);
    bound_output_below_a_file:
        case(&["bound", "m.json", "-o", "m.json/bound.json"]).file("m.json", pipeline().model.clone()).fails(2, &["m.json/bound.json"]);

    // weights: the spec (with the transfer-function text) and the bound.
    weights_empty_spec: weights_with(pipeline().bound.clone(), String::new()).fails(2, &["spec.json", "empty"]);
    weights_previous_without_a_first_loop_bound:
        case(&["weights", "bound.json", "--spec", "spec.json", "--previous", "k.json", "-o", "weights.json"])
            .file("bound.json", pipeline().bound.clone()).file("spec.json", spec()).file("k.json", CONTROLLER)
            .fails(2, &["--first-loop-bound"]);
    weights_first_loop_bound_on_another_grid:
        case(&["weights", "bound.json", "--spec", "spec.json", "--previous", "k.json", "--first-loop-bound", "b1.json", "-o", "weights.json"])
            .file("bound.json", pipeline().bound.clone()).file("spec.json", spec()).file("k.json", CONTROLLER)
            .file("b1.json", edit(&pipeline().bound, |v| { v["omega_rad_s"][0] = json!(0.09); }))
            .fails(2, &["b1.json", ".omega_rad_s", "grid"]);
    weights_spec_of_the_wrong_kind:
        spec_with(|v| v["kind"] = json!("weights")).fails(2, &["spec.json", ".kind", "\"weights_spec\""]);
    weights_spec_with_an_unknown_schema_version:
        spec_with(|v| v["schema_version"] = json!(0)).fails(2, &["spec.json", ".schema_version", "0"]);
    weights_spec_with_an_unknown_field:
        spec_with(|v| v["Vx"] = json!("1")).fails(2, &["spec.json", "Vx"]);
    weights_spec_with_unbalanced_parentheses:
        spec_with(|v| v["Vr"] = json!("2.1/(s+4.6")).fails(2, &["spec.json", ".Vr", "column 11"]);
    weights_spec_with_a_huge_exponent:
        spec_with(|v| v["We"] = json!("(s+20)/(s+1)^100000")).fails(2, &["spec.json", ".We", "exponent 100000"]);
    weights_spec_with_an_overflowing_number:
        spec_with(|v| v["Vn"] = json!("1e309")).fails(2, &["spec.json", ".Vn", "not a finite number"]);
    weights_spec_with_a_1e308_fit_margin:
        spec_with(|v| v["Vd"]["fit"]["margin"] = json!(1e308)).fails(2, &["spec.json", "margin"]);
    weights_spec_with_a_negative_we_scale:
        spec_with(|v| v["We_scale"] = json!(-1.0)).fails(2, &["spec.json", "We_scale", "-1"]);
    weights_spec_with_nan:
        weights_with(pipeline().bound.clone(), raw(&spec(), "f_rms_n", "NaN")).fails(2, &["spec.json", "invalid JSON"]);
    weights_truncated_bound:
        weights_with(truncated(&pipeline().bound, 0.5), spec()).fails(2, &["bound.json", "invalid JSON"]);
    weights_bound_with_a_negative_sample_time:
        weights_with(edit(&pipeline().bound, |v| v["dt"] = json!(-0.02)), spec()).fails(2, &["bound.json", ".dt", "-0.02"]);
    weights_bound_with_a_negative_frequency:
        weights_with(edit(&pipeline().bound, |v| v["omega_rad_s"][5] = json!(-1.0)), spec()).fails(2, &["bound.json", "omega_rad_s[5]"]);
    weights_output_that_is_a_directory:
        weights_with(pipeline().bound.clone(), spec()).dir("weights.json").fails(2, &["weights.json", "directory"]);

    // synthesize: the generalized plant, the XY flow's files and the flags.
    synthesize_empty_generalized_plant: synthesize_gp(String::new()).fails(2, &["gp.json", "empty"]);
    synthesize_generalized_plant_of_the_wrong_kind:
        synthesize_gp(SYS.into()).fails(2, &["gp.json", ".kind", "\"generalized_plant\""]);
    synthesize_generalized_plant_with_an_unknown_field:
        synthesize_gp(edit(GP, |v| v["nmeasure"] = json!(1))).fails(2, &["gp.json", "nmeasure"]);
    synthesize_generalized_plant_with_a_negative_sample_time:
        synthesize_gp(edit(GP, |v| v["dt"] = json!(-1.0))).fails(2, &["gp.json", ".dt", "-1"]);
    synthesize_generalized_plant_with_a_huge_nmeas:
        synthesize_gp(edit(GP, |v| v["nmeas"] = json!(100000))).fails(2, &["gp.json", ".nmeas", "100000"]);
    // P21 = 1 − 1e308/(s + 1e308) = s/(s + 1e308): a zero at ω = 0, which the plant in
    // normalised units (issue 17: A/2^1023, exact) shows instead of an overflow.
    synthesize_generalized_plant_with_1e308_entries:
        synthesize_gp(edit(GP, |v| { v["A"] = json!([[-1e308]]); v["B"] = json!([[1e308, 1e308]]); }))
            .fails(2, &["gp.json", "P21", "imaginary axis"]);
    synthesize_weights_with_a_1e308_we_scale:
        synthesize_xy(pipeline().bound.clone(), edit(&pipeline().weights, |v| v["We_scale"] = json!(1e308)), &[])
            .fails(3, &["bound.json", "weights.json", "numerical breakdown", "C[1][0]"]);
    synthesize_weights_with_an_unknown_schema_version:
        synthesize_xy(pipeline().bound.clone(), edit(&pipeline().weights, |v| v["schema_version"] = json!(7)), &[])
            .fails(2, &["weights.json", ".schema_version", "7"]);
    synthesize_bound_given_as_weights:
        synthesize_xy(pipeline().weights.clone(), pipeline().weights.clone(), &[]).fails(2, &["bound.json", ".kind", "\"bound\""]);
    synthesize_previous_controller_of_the_wrong_kind:
        synthesize_xy(pipeline().bound.clone(), pipeline().weights.clone(), &["--previous", "k.json"])
            .file("k.json", SYS_D).fails(2, &["k.json", ".kind", "\"controller\""]);
    synthesize_gamma_tol_zero:
        synthesize_xy(pipeline().bound.clone(), pipeline().weights.clone(), &["--gamma-tol", "0"]).fails(2, &["--gamma-tol", "0"]);
    synthesize_suboptimal_margin_1e308:
        synthesize_xy(pipeline().bound.clone(), pipeline().weights.clone(), &["--suboptimal-margin", "1e308"])
            .fails(2, &["--suboptimal-margin"]);
    synthesize_gamma_max_nan:
        case(&["synthesize", "--generalized-plant", "gp.json", "--gamma-max", "NaN", "-o", "design.json"])
            .file("gp.json", GP).fails(2, &["--gamma-max", "NaN"]);
    synthesize_weights_that_is_a_directory:
        case(&["synthesize", "--bound", "bound.json", "--weights", "weights.json", "-o", "design.json"])
            .file("bound.json", pipeline().bound.clone()).dir("weights.json").fails(2, &["weights.json", "directory"]);

    // reduce: statespace, controller and design inputs, the order.
    reduce_empty_input: reduce_with(String::new(), &["--order", "1"]).fails(2, &["in.json", "empty"]);
    reduce_input_of_the_wrong_kind:
        reduce_with(pipeline().bound.clone(), &["--order", "1"]).fails(2, &["in.json", ".kind", "\"bound\""]);
    reduce_input_with_an_unknown_field:
        reduce_with(edit(SYS, |v| v["E"] = json!([[1]])), &["--order", "1"]).fails(2, &["in.json", "E"]);
    reduce_input_with_a_ragged_matrix:
        reduce_with(edit(SYS, |v| v["A"][1] = json!([0, -2])), &["--order", "1"]).fails(2, &["in.json", ".A"]);
    reduce_huge_order: reduce_with(SYS.into(), &["--order", "100000"]).fails(2, &["in.json", "--order", "100000"]);
    reduce_zero_order: reduce_with(SYS.into(), &["--order", "0"]).fails(2, &["in.json", "--order"]);
    reduce_input_with_a_zero_sample_time:
        reduce_with(edit(SYS_D, |v| v["dt"] = json!(0)), &["--order", "1"]).fails(2, &["in.json", ".dt", "0"]);
    reduce_design_with_a_truncated_controller:
        reduce_with(edit(&pipeline().design, |v| v["controller"]["A"] = json!([[1.0]])), &["--auto"]).fails(2, &["in.json", ".controller"]);
    reduce_output_below_a_file:
        case(&["reduce", "in.json", "--order", "1", "-o", "in.json/out.json"]).file("in.json", SYS).fails(2, &["in.json/out.json"]);

    // evaluate: the controllers, the campaign, the plots folder.
    evaluate_empty_campaign:
        evaluate_with(plant(), String::new(), CONTROLLER.into(), &[]).fails(2, &["campaign.json", "empty"]);
    evaluate_campaign_with_an_unknown_field:
        evaluate_with(plant(), edit(CAMPAIGN, |v| v["blocks"][0]["spring"] = json!([7])), CONTROLLER.into(), &[])
            .fails(2, &["campaign.json", ".blocks[0]", "spring"]);
    evaluate_campaign_with_a_1e308_duration:
        evaluate_with(plant(), edit(CAMPAIGN, |v| v["blocks"][0]["duration_s"] = json!(1e308)), CONTROLLER.into(), &[])
            .fails(2, &["campaign.json", "duration"]);
    evaluate_campaign_with_a_1e308_stiffness:
        evaluate_with(plant(), edit(CAMPAIGN, |v| { v["blocks"][0]["springs"] = json!([]); v["blocks"][0]["k_n_per_m"] = json!([1e308]); }), CONTROLLER.into(), &[])
            .fails(2, &["campaign.json", ".blocks[0].k_n_per_m", "at most 1e10"]);
    evaluate_controller_of_the_wrong_kind: evaluate_controller(SYS_D.into()).fails(2, &["k.json", ".kind", "\"controller\""]);
    evaluate_controller_with_a_zero_sample_time:
        evaluate_controller(edit(CONTROLLER, |v| v["dt"] = json!(0))).fails(2, &["k.json", ".dt"]);
    evaluate_controller_with_a_1e308_gain:
        evaluate_controller(edit(CONTROLLER, |v| v["D"] = json!([[1e308, 0]]))).fails(3, &["k.json", "numerical breakdown"]);
    evaluate_controller_with_infinity:
        evaluate_controller(raw(CONTROLLER, "gamma", "Infinity")).fails(2, &["k.json", "invalid JSON"]);
    evaluate_linear_y_nan:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &["--linear-y", "NaN"]).fails(2, &["--linear-y", "NaN"]);
    evaluate_two_loop_model_for_the_robust_check:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &["--model", "m.json"])
            .file("m.json", edit(&pipeline().model, |v| v["input"] = json!("r_x")))
            .fails(2, &["m.json", ".input", "r_x", "first loop"]);
    evaluate_model_of_the_wrong_kind:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &["--model", "m.json"])
            .file("m.json", pipeline().bound.clone()).fails(2, &["m.json", ".kind", "\"model\""]);
    evaluate_plots_folder_that_is_a_file:
        evaluate_with(plant(), CAMPAIGN.into(), CONTROLLER.into(), &["--plots", "plots"])
            .file("plots", "not a folder").fails(2, &["plots"]);

    // analyze
    analyze_empty_file: analyze_with(String::new()).fails(2, &["sys.json", "empty"]);
    analyze_truncated_file: analyze_with(truncated(SYS, 0.7)).fails(2, &["sys.json", "invalid JSON"]);
    analyze_wrong_kind: analyze_with(edit(SYS, |v| v["kind"] = json!("weights_spec"))).fails(2, &["sys.json", ".kind", "\"weights_spec\"", "statespace"]);
    analyze_unknown_schema_version:
        analyze_with(edit(SYS, |v| v["schema_version"] = json!("1"))).fails(2, &["sys.json", ".schema_version"]);
    analyze_1e308_entry:
        analyze_with(edit(SYS, |v| v["A"][0][0] = json!(-1e308))).fails(2, &["sys.json", ".A[0][0]", "1e150"]);
    analyze_nan_entry: analyze_with(SYS.replace("-2,1", "NaN,1")).fails(2, &["sys.json", "invalid JSON", "line 2"]);
    analyze_negative_sample_time:
        analyze_with(edit(SYS_D, |v| v["dt"] = json!(-0.01))).fails(2, &["sys.json", ".dt", "-0.01"]);
    analyze_input_that_is_a_directory:
        case(&["analyze", "sys.json", "-o", "out.json"]).dir("sys.json").fails(2, &["sys.json", "directory"]);
    analyze_output_in_a_missing_folder:
        case(&["analyze", "sys.json", "-o", "missing/out.json"]).file("sys.json", SYS).fails(2, &["missing/out.json"]);

    // c2d
    c2d_zero_dt: c2d_with(SYS.into(), &["--dt", "0"]).fails(2, &["--dt", "0"]);
    c2d_negative_dt: c2d_with(SYS.into(), &["--dt=-0.01"]).fails(2, &["--dt", "-0.01"]);
    c2d_nan_dt: c2d_with(SYS.into(), &["--dt", "NaN"]).fails(2, &["--dt", "NaN"]);
    c2d_zoh_with_a_1e308_dt: c2d_with(SYS.into(), &["--dt", "1e308", "--method", "zoh"]).fails(3, &["sys.json", "zero-order hold", "A[0][0]"]);
    c2d_tustin_with_an_overflowing_product:
        c2d_with(edit(SYS, |v| { v["C"] = json!([[1e200, 1e200, 0]]); v["B"] = json!([[1e200], [0], [1e200]]); }), &["--dt", "0.01"])
            .fails(3, &["sys.json", "Tustin", "D[0][0]"]);
    c2d_prewarp_above_nyquist: c2d_with(SYS.into(), &["--dt", "0.01", "--prewarp", "1000"]).fails(2, &["--prewarp", "1000"]);
    c2d_discrete_input: c2d_with(SYS_D.into(), &["--dt", "0.01"]).fails(2, &["sys.json", ".dt"]);
    c2d_unknown_field: c2d_with(edit(SYS, |v| v["Ts"] = json!(0.01)), &["--dt", "0.01"]).fails(2, &["sys.json", "Ts"]);

    // d2c
    d2c_continuous_input: d2c_with(SYS.into(), &[]).fails(2, &["sys.json", ".dt", "null"]);
    d2c_zero_sample_time_in_the_file: d2c_with(edit(SYS_D, |v| v["dt"] = json!(0)), &[]).fails(2, &["sys.json", ".dt", "0"]);
    d2c_pole_at_minus_one:
        d2c_with(edit(SYS_D, |v| v["A"] = json!([[-1, 0], [0, 0.5]])), &[]).fails(3, &["sys.json", "I + Ad", "z = −1"]);
    d2c_prewarp_nan: d2c_with(SYS_D.into(), &["--prewarp", "NaN"]).fails(2, &["--prewarp", "NaN"]);
    d2c_wrong_kind: d2c_with(edit(SYS_D, |v| v["kind"] = json!("run")), &[]).fails(2, &["sys.json", ".kind", "\"run\"", "statespace"]);
    d2c_1e308_sample_time:
        d2c_with(edit(SYS_D, |v| v["dt"] = json!(1e308)), &["--prewarp", "1"]).fails(2, &["--prewarp", "sys.json"]);
}

impl Case {
    /// The case with every argument equal to `from` replaced by `to`.
    pub fn args_replace(mut self, from: &str, to: &str) -> Self {
        for a in &mut self.args {
            if a == from {
                *a = to.to_string();
            }
        }
        self
    }
}
