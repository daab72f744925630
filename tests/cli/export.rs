//! `xytable export`: the generated code replays simulated runs to the simulator's force.
//!
//! The runs are simulated here (`xytable simulate`) on the default plant with the
//! iteration-1 controllers and friction compensation of `tests/fixtures/export/` (copied
//! from `make iteration1`): a sine and a sweep test run and a step reference that clips
//! the force of both axes, with the second loops, and a sine and the step with the first
//! loop alone. The exported law is reset on each run's first row and stepped on every row;
//! its force must be the CSV's `F_x` / `F_y` to 1e-9 N at every sample (the code runs the
//! simulator's operations in the simulator's order, so the difference is in fact 0).
//!
//! The Rust modules of `tests/fixtures/export/` are compiled into this binary (and into the
//! `no_std` example `examples/export_no_std.rs`); a test checks they are what `xytable
//! export --lang rust` writes today. The C is compiled with `cc -std=c99 -Wall -Wextra
//! -Werror -pedantic` with the replay driver `tests/fixtures/export/replay.c` when `cc` is
//! on PATH (the test says so when it is not; `make export-check` fails then).

use crate::support::{code, run_in, stderr};
use std::path::{Path, PathBuf};
use std::process::Command;
use xytable::control::ControlLaw;

#[rustfmt::skip]
#[path = "../fixtures/export/kx.rs"]
mod kx;
#[rustfmt::skip]
#[path = "../fixtures/export/ky.rs"]
mod ky;
#[rustfmt::skip]
#[path = "../fixtures/export/first_y.rs"]
mod first_y;

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/export")
        .join(name)
        .display()
        .to_string()
}

fn plant() -> String {
    crate::support::examples("xytable.json").display().to_string()
}

/// A run of `xytable simulate`: the header and the rows.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        Csv { header, rows }
    }
    fn column(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))
    }
}

/// The runs of the module documentation in `dir`: (with the second loops, first loop alone).
fn simulate_runs(dir: &Path) -> (Vec<PathBuf>, Vec<PathBuf>) {
    let step: String = std::iter::once("t,r_x,r_y".to_string())
        .chain((0..300).map(|k| {
            let t = k as f64 * 0.01;
            format!(
                "{t},{},{}",
                if t >= 0.5 { 0.1 } else { 0.0 },
                if t >= 1.0 { 0.05 } else { 0.0 }
            )
        }))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("step.csv"), step + "\n").unwrap();
    let (p, kx, ky) = (plant(), fixture("controller_x.json"), fixture("controller_y.json"));
    let (fx, fy) = (fixture("friction_x.json"), fixture("friction_y.json"));
    let comp = ["--compensation", &fx, "--compensation", &fy];
    let ctrl = ["--controller", &kx, "--controller", &ky];
    let cases: [(&str, &[&str], bool); 5] = [
        ("sine.csv", &["--spring", "7", "--signal", "sine", "--duration", "4"], true),
        ("sweep.csv", &["--spring", "1", "--signal", "sweep", "--duration", "4"], true),
        ("step.csv", &["--reference", "step.csv"], true),
        ("sine-first.csv", &["--spring", "3", "--signal", "sine", "--duration", "4"], false),
        ("step-first.csv", &["--reference", "step.csv"], false),
    ];
    let (mut with, mut alone) = (Vec::new(), Vec::new());
    for (name, args, second) in cases {
        let out_name = format!("run-{name}");
        let mut all = vec!["simulate", "--plant", &p, "-o", &out_name];
        all.extend_from_slice(args);
        all.extend_from_slice(&comp);
        if second {
            all.extend_from_slice(&ctrl);
        }
        let out = run_in(dir, &all);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        (if second { &mut with } else { &mut alone }).push(dir.join(out_name));
    }
    // The step clips both axes' force (±246 N, ±41 N), with and without the second loops.
    for path in [&with[2], &alone[1]] {
        let csv = Csv::read(path);
        for (col, limit) in [("F_x", 246.0), ("F_y", 41.0)] {
            let j = csv.column(col);
            let clipped = csv.rows.iter().filter(|r| r[j].abs() == limit).count();
            assert!(
                clipped > 0 && clipped < csv.rows.len(),
                "{}: {col} clipped {clipped}",
                path.display()
            );
        }
    }
    (with, alone)
}

/// The largest |output − CSV| of `law` replayed on `run`.
fn replay(law: &mut dyn ControlLaw, run: &Path) -> f64 {
    let csv = Csv::read(run);
    let inputs: Vec<usize> = law.inputs().iter().map(|c| csv.column(c)).collect();
    let output = csv.column(&law.outputs()[0]);
    let mut worst: f64 = 0.0;
    let (mut inp, mut out) = (vec![0.0; inputs.len()], [0.0]);
    for (k, row) in csv.rows.iter().enumerate() {
        for (v, &j) in inp.iter_mut().zip(&inputs) {
            *v = row[j];
        }
        if k == 0 {
            law.reset(&inp);
        }
        law.step(&inp, &mut out);
        worst = worst.max((out[0] - row[output]).abs());
        assert!(out[0].is_finite());
    }
    worst
}

/// An exported Rust module as a [`ControlLaw`].
macro_rules! exported {
    ($module:ident, $law:ident) => {
        impl ControlLaw for $module::$law {
            fn inputs(&self) -> &[String] {
                static NAMES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
                NAMES.get_or_init(|| $module::INPUTS.split(',').map(String::from).collect())
            }
            fn outputs(&self) -> &[String] {
                static NAMES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
                NAMES.get_or_init(|| $module::OUTPUTS.split(',').map(String::from).collect())
            }
            fn reset(&mut self, inputs: &[f64]) {
                $module::$law::reset(self, inputs.try_into().unwrap());
            }
            fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) {
                $module::$law::step(self, inputs.try_into().unwrap(), outputs.try_into().unwrap());
            }
        }
    };
}
exported!(kx, Kx);
exported!(ky, Ky);
exported!(first_y, FirstY);

/// `xytable export` with the fixtures' inputs for `axis`, with or without the controller.
fn export(dir: &Path, axis: &str, second: bool, extra: &[&str]) -> std::process::Output {
    export_on(dir, &plant(), axis, second, extra)
}

/// [`export`] on the plant file `p`.
fn export_on(
    dir: &Path,
    p: &str,
    axis: &str,
    second: bool,
    extra: &[&str],
) -> std::process::Output {
    let (k, f) =
        (fixture(&format!("controller_{axis}.json")), fixture(&format!("friction_{axis}.json")));
    let mut args = vec!["export", "--plant", p, "--compensation", &f, "--axis", axis];
    if second {
        args.extend(["--controller", &k]);
    }
    args.extend_from_slice(extra);
    run_in(dir, &args)
}

#[test]
fn the_rust_fixtures_are_what_export_writes() {
    let dir = tempfile::tempdir().unwrap();
    for (axis, second, name) in [("x", true, "kx"), ("y", true, "ky"), ("y", false, "first_y")] {
        let out =
            export(dir.path(), axis, second, &["--lang", "rust", "--name", name, "-o", "gen"]);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let file = format!("{name}.rs");
        let fresh = std::fs::read_to_string(dir.path().join("gen").join(&file)).unwrap();
        let kept = std::fs::read_to_string(fixture(&file)).unwrap();
        assert!(
            fresh == kept,
            "tests/fixtures/export/{file} is stale: regenerate it with `xytable export --plant examples/xytable.json --compensation tests/fixtures/export/friction_{axis}.json --axis {axis}{} --lang rust --name {name} -o tests/fixtures/export`",
            if second { format!(" --controller tests/fixtures/export/controller_{axis}.json") } else { String::new() }
        );
    }
}

#[test]
fn the_rust_module_replays_simulated_runs_to_1e_9_newton() {
    let dir = tempfile::tempdir().unwrap();
    let (with, alone) = simulate_runs(dir.path());
    for run in &with {
        let ex = replay(&mut kx::Kx::new(), run);
        let ey = replay(&mut ky::Ky::new(), run);
        assert!(ex <= 1e-9 && ey <= 1e-9, "{}: F_x {ex:e} N, F_y {ey:e} N", run.display());
    }
    for run in &alone {
        let e = replay(&mut first_y::FirstY::new(), run);
        assert!(e <= 1e-9, "{}: F_y {e:e} N", run.display());
    }
    assert_eq!((kx::INPUTS, kx::OUTPUTS, kx::N_IN, kx::DT), ("r_x,x_m", "F_x", 2, 0.01));
}

/// `cc` on PATH, or a note that the C is not compiled.
fn cc() -> Option<&'static str> {
    let found =
        Command::new("cc").arg("--version").output().map(|o| o.status.success()).unwrap_or(false);
    if !found {
        eprintln!("export tests: no `cc` on PATH, the generated C is not compiled (make export-check fails without one)");
    }
    found.then_some("cc")
}

/// Generates the C law `name` in `dir/name`, compiles it with the replay driver, replays
/// `runs`, returns the largest error per run.
fn c_replay(
    dir: &Path,
    cc: &str,
    name: &str,
    export_args: (&str, bool),
    extra: &[&str],
    runs: &[PathBuf],
) -> Vec<f64> {
    c_replay_on(dir, &plant(), cc, name, export_args, extra, runs)
}

/// [`c_replay`] with the law exported for the plant file `p`.
fn c_replay_on(
    dir: &Path,
    p: &str,
    cc: &str,
    name: &str,
    export_args: (&str, bool),
    extra: &[&str],
    runs: &[PathBuf],
) -> Vec<f64> {
    let out_dir = dir.join(name);
    let mut args = vec!["--lang", "c", "--name", name, "-o", out_dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = export_on(dir, p, export_args.0, export_args.1, &args);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let exe = out_dir.join("replay");
    let compiled = Command::new(cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"])
        .arg(format!("-DLAW_HEADER=\"{name}.h\""))
        .arg(format!("-DLAW={name}"))
        .arg(format!("-DLAW_UP={}", name.to_ascii_uppercase()))
        .arg("-I")
        .arg(&out_dir)
        .arg(fixture("replay.c"))
        .arg(out_dir.join(format!("{name}.c")))
        .args(["-lm", "-o"])
        .arg(&exe)
        .output()
        .unwrap();
    assert!(compiled.status.success(), "cc: {}", String::from_utf8_lossy(&compiled.stderr));
    let ran = Command::new(&exe).args(runs).output().unwrap();
    assert!(ran.status.success(), "replay: {}", String::from_utf8_lossy(&ran.stderr));
    let text = String::from_utf8(ran.stdout).unwrap();
    let errors: Vec<f64> = text
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f[3], "max_abs_error", "{l}");
            f[4].parse().unwrap()
        })
        .collect();
    assert_eq!(errors.len(), runs.len(), "{text}");
    errors
}

#[test]
fn the_c_code_compiles_cleanly_and_replays_simulated_runs_to_1e_9_newton() {
    let Some(cc) = cc() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (with, alone) = simulate_runs(dir.path());
    for (name, axis, second, runs) in [
        ("kx", "x", true, &with),
        ("ky", "y", true, &with),
        ("fx", "x", false, &alone),
        ("fy", "y", false, &alone),
    ] {
        let errors = c_replay(dir.path(), cc, name, (axis, second), &[], runs);
        assert!(errors.iter().all(|&e| e <= 1e-9), "{name}: {errors:?} N");
    }
}

/// A first loop that blends the motor encoder into its measurement (`xytable plant
/// --encoder-weight-x 0.4`) exports as it runs: the C law reads `enc_r_x` after its other
/// inputs, acts on 0.6 x_m + 0.4 enc_r_x, follows the camera with its compensation, and
/// replays the simulated runs, first loop alone and with the camera-only second loop, to
/// 1e-9 N (the other laws' bound).
#[test]
fn a_blended_first_loop_exports_and_replays_to_1e_9_newton() {
    let Some(cc) = cc() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = run_in(d, &["plant", &plant(), "--encoder-weight-x", "0.4", "-o", "blend.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let blend = d.join("blend.json").display().to_string();
    let (kx, fx) = (fixture("controller_x.json"), fixture("friction_x.json"));
    let mut runs = Vec::new();
    for (name, second) in [("alone.csv", false), ("with.csv", true)] {
        let mut args = vec![
            "simulate",
            "--plant",
            &blend,
            "--spring",
            "7",
            "--signal",
            "sine",
            "--duration",
            "4",
            "--compensation",
            &fx,
            "-o",
            name,
        ];
        if second {
            args.extend(["--controller", &kx]);
        }
        let o = run_in(d, &args);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        runs.push(d.join(name));
    }
    for (name, second, run) in [("bx", false, &runs[0]), ("bkx", true, &runs[1])] {
        let errors =
            c_replay_on(d, &blend, cc, name, ("x", second), &[], std::slice::from_ref(run));
        assert!(errors.iter().all(|&e| e <= 1e-9), "{name}: {errors:?} N");
        let h = std::fs::read_to_string(d.join(name).join(format!("{name}.h"))).unwrap();
        assert!(h.contains("enc_r_x"), "{h}");
    }
    // The blend changes the force: the same runs replayed by the thesis' first loop miss.
    let errors = c_replay(d, cc, "fx0", ("x", false), &[], std::slice::from_ref(&runs[0]));
    assert!(errors[0] > 1.0, "{errors:?} N");
}

#[test]
fn single_precision_stays_within_the_rounding_bound_of_its_inputs() {
    // The f32 law reads its inputs as float: one unit roundoff u = 2⁻²⁴ on each of the four
    // positions the PD reads (u and p_m now and a sample before) moves the force by up to
    // (2P + 4D/T)·u·max|p| — 1.2e-3 N for x (P = 360 N/m, D = 168 N s/m) at 0.3 m. The
    // second loop's output carries more roundoffs (its dot product of n + m = 11 terms and
    // the state's own): the bound allows 16 times that on the runs that do not clip. After a
    // clip the conditioning feeds u − u_r (as large as the step) into the state through L,
    // whose rounding is then the larger part: 4 times more is allowed on the step run.
    // On the 24 runs of the test campaign (make export-check): 7.0e-3 N for x, 7.6e-4 N
    // for y; on the clipping step 2.4e-2 N and 2.1e-4 N.
    let Some(cc) = cc() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (with, _) = simulate_runs(dir.path());
    let u = f64::from(f32::EPSILON) / 2.0;
    for (name, axis, p, d) in [("sx", "x", 360.0, 168.0), ("sy", "y", 1600.0, 112.0)] {
        let max_p = with
            .iter()
            .map(|r| {
                let csv = Csv::read(r);
                let j = csv.column(&format!("{axis}_m"));
                csv.rows.iter().map(|row| row[j].abs()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        let bound = 16.0 * (2.0 * p + 4.0 * d / 0.01) * u * max_p;
        let errors = c_replay(dir.path(), cc, name, (axis, true), &["--precision", "f32"], &with);
        // with: sine, sweep (no clipping), step (clipping).
        for (i, e) in errors.iter().enumerate() {
            let allowed = if i == 2 { 4.0 * bound } else { bound };
            assert!(*e <= allowed && *e > 0.0, "{name} run {i}: {e:e} N against {allowed:e} N");
        }
    }
}

#[test]
fn bad_input_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A controller at 0.015 s does not fit the plant's 0.01 s.
    let mut k: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("controller_x.json")).unwrap())
            .unwrap();
    k["dt"] = serde_json::json!(0.015);
    std::fs::write(d.join("k15.json"), k.to_string()).unwrap();
    let p = plant();
    let base = ["export", "--plant", &p, "--lang", "c", "-o", "out"];
    let with = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend_from_slice(extra);
        run_in(d, &a)
    };
    crate::support::assert_fails(
        &with(&["--name", "kx", "--controller", "k15.json"]),
        2,
        &["k15.json", ".dt", "0.015"],
        &d.join("out"),
    );
    crate::support::assert_fails(&with(&["--name", "k-x"]), 2, &["--name", "k-x"], &d.join("out"));
    crate::support::assert_fails(
        &with(&["--name", "kx", "--axis", "z"]),
        2,
        &["--axis", "z"],
        &d.join("out"),
    );
    let kx = fixture("controller_x.json");
    crate::support::assert_fails(
        &with(&["--name", "kx", "--axis", "y", "--controller", &kx]),
        2,
        &["controller_x.json", ".axis"],
        &d.join("out"),
    );
    let out = run_in(
        d,
        &[
            "export",
            "--plant",
            &p,
            "--lang",
            "rust",
            "--precision",
            "f32",
            "--name",
            "kx",
            "-o",
            "out",
        ],
    );
    crate::support::assert_fails(&out, 2, &["--precision"], &d.join("out"));
}

#[test]
fn a_multi_measurement_law_exports_all_its_inputs() {
    // A 2-state second loop of three inputs [r_x, x_m, enc_r_x] (as issue 18's controllers
    // will read): the generated C takes all three, in that order, and gives the library
    // law's force at every sample of a record that clips.
    use xytable::control::kernel::FirstLoopParams;
    use xytable::control::{AxisLaw, SecondLoop};
    use xytable::linalg::Mat;
    use xytable::lti::{StateSpace, TimeBase};
    let sys = StateSpace::new(
        Mat::from_row_slice(2, 2, &[0.95, 0.1, -0.05, 0.8]),
        Mat::from_row_slice(2, 3, &[0.2, -0.2, 0.05, 0.1, 0.0, -0.1]),
        Mat::from_row_slice(1, 2, &[0.5, -0.3]),
        Mat::from_row_slice(1, 3, &[1.2, -0.3, 0.1]),
        TimeBase::Discrete { dt: 0.01 },
    )
    .unwrap();
    let columns: Vec<String> = ["r_x", "x_m", "enc_r_x"].map(String::from).to_vec();
    let second = SecondLoop::with_inputs(&sys, 0.01, &columns, xytable::sim::Axis::X).unwrap();
    let first = FirstLoopParams {
        p: 360.0,
        d: 168.0,
        compensation: None,
        f_max: 50.0,
        dt: 0.01,
        encoder_weight: 0.0,
    };
    let law = AxisLaw::new(xytable::sim::Axis::X, first, Some(second));
    assert_eq!(law.inputs(), &columns[..]);
    let generated = xytable::control::export::export(
        &law,
        Some(&sys),
        &xytable::control::export::ExportOptions {
            name: "mm".into(),
            lang: xytable::control::export::Lang::C,
            precision: xytable::control::export::Precision::F64,
            header: vec![],
        },
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (h, c) = (&generated.files[0], &generated.files[1]);
    assert!(
        h.1.contains("#define MM_N_IN 3") && h.1.contains("#define MM_INPUTS \"r_x,x_m,enc_r_x\"")
    );
    // A record: reference steps, position and encoder following with noise; the force from
    // the library's law.
    let mut lib = law.clone();
    let mut rows = vec!["r_x,x_m,enc_r_x,F_x".to_string()];
    let noise = crate::support::lcg(7, 600);
    for (k, e) in noise.iter().enumerate() {
        let r = if k >= 100 { 0.05 } else { 0.0 };
        let x = r * (1.0 - (-(k as f64 - 100.0).max(0.0) / 30.0).exp()) + 1e-4 * e;
        let inputs = [r, x, x + 2e-4 * e];
        if k == 0 {
            lib.reset(&inputs);
        }
        let s = lib.sample(&inputs);
        rows.push(format!("{r},{x},{},{}", inputs[2], s.force));
    }
    assert!(rows.iter().skip(1).any(|r| r.ends_with(",50")), "the record clips");
    std::fs::write(dir.path().join("mm.csv"), rows.join("\n") + "\n").unwrap();
    let Some(cc) = cc() else { return };
    let out_dir = dir.path().join("mm");
    std::fs::create_dir_all(&out_dir).unwrap();
    std::fs::write(out_dir.join(&h.0), &h.1).unwrap();
    std::fs::write(out_dir.join(&c.0), &c.1).unwrap();
    let exe = out_dir.join("replay");
    let compiled = Command::new(cc)
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-DLAW_HEADER=\"mm.h\"",
            "-DLAW=mm",
            "-DLAW_UP=MM",
            "-I",
        ])
        .arg(&out_dir)
        .arg(fixture("replay.c"))
        .arg(out_dir.join("mm.c"))
        .args(["-lm", "-o"])
        .arg(&exe)
        .output()
        .unwrap();
    assert!(compiled.status.success(), "cc: {}", String::from_utf8_lossy(&compiled.stderr));
    let ran = Command::new(&exe).arg(dir.path().join("mm.csv")).output().unwrap();
    let text = String::from_utf8(ran.stdout).unwrap();
    let worst: f64 = text.split_whitespace().nth(4).unwrap().parse().unwrap();
    assert!(worst <= 1e-9, "{text}");
}

#[test]
fn a_camera_without_latency_starts_the_law_at_the_first_sample_too() {
    // With latency 0 and noise the first measurement is not the quantised rest position: the
    // simulator starts the law at the first sample's inputs, as an exported law is reset,
    // so the replay still gives the CSV's force (the first loop's numbers are the default
    // plant's, so the fixture module applies).
    let dir = tempfile::tempdir().unwrap();
    let mut plant: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plant()).unwrap()).unwrap();
    plant["sensor"]["latency_samples"] = 0.into();
    plant["sensor"]["noise"] = true.into();
    plant["sensor"]["noise_std_m"] = 5e-4.into();
    std::fs::write(dir.path().join("p0.json"), plant.to_string()).unwrap();
    let fy = fixture("friction_y.json");
    let args =
        ["simulate", "--plant", "p0.json", "--axis", "y", "--signal", "sine", "--duration", "3"];
    let out = run_in(dir.path(), &[&args[..], &["--compensation", &fy, "-o", "run.csv"]].concat());
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let run = dir.path().join("run.csv");
    let csv = Csv::read(&run);
    let (r, m) = (csv.column("r_y"), csv.column("y_m"));
    assert!(csv.rows[0][m] != csv.rows[0][r], "the first frame is noisy: {:?}", csv.rows[0]);
    let e = replay(&mut first_y::FirstY::new(), &run);
    assert!(e <= 1e-9, "{e:e} N");
}
