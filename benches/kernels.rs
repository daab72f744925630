//! `make bench`: median wall-clock times of the numerical kernels, of every pipeline stage on
//! the thesis-sized problems, and the scaling of `synthesize`, `reduce`, `identify` and
//! `simulate`, printed as Markdown tables (and written to `bench/results.md` when
//! `XYTABLE_BENCH_OUT` names a file). `XYTABLE_BENCH_FILTER=text` runs only the cases whose
//! name contains `text` (the stage table's setup runs when a stage name contains it).
//!
//! A small harness of our own (criterion's statistics are not needed for medians and would
//! double the build): each case runs for at least `MIN_TIME` and `MIN_RUNS` times after one
//! warm-up call; a case whose warm-up takes longer than `LONG` runs `LONG_RUNS` times in all
//! (the warm-up counted), which keeps the whole run to a few minutes. The median is
//! reported, and in the scaling tables also the minimum (the run least disturbed by other
//! jobs on a shared machine). Times are never asserted: the tables are for comparing ratios (the growth
//! exponents) on one machine.
//!
//! The stage table calls the library function each subcommand calls (`simulate`,
//! `identify`, `compute_bound`, `design_weights`, `design_xy`) on inputs built in the setup
//! by running the x-axis pipeline of `make iteration1` in process in a temporary folder;
//! `reduce --auto` and `evaluate` keep their logic (the order search; the case loop) in the
//! command, so these two run the subcommand in process (`xytable::cli::run`, with its file
//! reading and writing).

use clap::Parser;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use xytable::control::{AxisLaw, ControlLaw, SecondLoop};
use xytable::ident::arx::{arx_fit, ArxOrders};
use xytable::ident::bound::{compute_bound, NominalChoice};
use xytable::ident::{identify, IdentOptions, IoData};
use xytable::io::controller::read_controller;
use xytable::io::plant::read_plant;
use xytable::linalg::lyapunov::lyap_continuous;
use xytable::linalg::riccati::care_schur;
use xytable::linalg::Mat;
use xytable::lti::gram::hankel_singular_values;
use xytable::lti::norms::hinf_norm;
use xytable::lti::GeneralizedPlant;
use xytable::lti::{StateSpace, TimeBase};
use xytable::reduce::{balred_schur, balred_spa};
use xytable::sim::experiment::{simulate, Experiment, RunResult, Signal, SimOptions, YSetting};
use xytable::sim::{Axis, Plant};
use xytable::synth::hinf::{hinfsyn, HinfOptions};
use xytable::synth::weights::design_weights;
use xytable::synth::xy::{design_xy, XyOptions};

const MIN_RUNS: usize = 5;
const MIN_TIME: Duration = Duration::from_millis(300);
const LONG: Duration = Duration::from_millis(500);
const LONG_RUNS: usize = 3;

/// SplitMix64: a deterministic generator for the test matrices.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn mat(&mut self, r: usize, c: usize) -> Mat {
        Mat::from_fn(r, c, |_, _| self.next())
    }
}

/// A random stable system: A = S − 1.5 (‖S‖_F/√n + 0.1) I shifts every eigenvalue into
/// Re < 0.
fn stable_system(n: usize, m: usize, p: usize, seed: u64) -> StateSpace {
    let mut rng = Rng(seed);
    let s = rng.mat(n, n);
    let shift = s.norm() / (n as f64).sqrt() + 0.1;
    let a = &s - Mat::identity(n, n) * (shift * 1.5);
    StateSpace::new(a, rng.mat(n, m), rng.mat(p, n), Mat::zeros(p, m), TimeBase::Continuous)
        .expect("valid system")
}

/// The mixed-sensitivity (S / KS) generalized plant of a random stable SISO plant `G` of
/// order `n − 1`: inputs `[w, u]`, outputs `[z1, z2, y]` with `e = w − G u`,
/// `z1 = We e`, `We = 10/(s + 1)`, `z2 = 0.1 u`, `y = e`; order `n`. `D12 = [0; 0.1]` and
/// `D21 = 1` have full rank, and the stable `G` and `We` make the jω-axis rank conditions
/// hold, so the γ-iteration has a solution.
fn mixed_sensitivity(n: usize, seed: u64) -> GeneralizedPlant {
    let g = stable_system(n - 1, 1, 1, seed);
    let ng = n - 1;
    let (wb, k, rho) = (1.0, 10.0, 0.1);
    let mut a = Mat::zeros(n, n);
    a.view_mut((0, 0), (ng, ng)).copy_from(&g.a);
    a.view_mut((ng, 0), (1, ng)).copy_from(&(&g.c * -wb));
    a[(ng, ng)] = -wb;
    let mut b = Mat::zeros(n, 2);
    b[(ng, 0)] = wb;
    b.view_mut((0, 1), (ng, 1)).copy_from(&g.b);
    let mut c = Mat::zeros(3, n);
    c[(0, ng)] = k;
    c.view_mut((2, 0), (1, ng)).copy_from(&(-&g.c));
    let mut d = Mat::zeros(3, 2);
    d[(1, 1)] = rho;
    d[(2, 0)] = 1.0;
    let sys = StateSpace::new(a, b, c, d, TimeBase::Continuous).expect("valid plant");
    GeneralizedPlant { sys, nmeas: 1, ncon: 1 }
}

/// (median, minimum, runs) of the wall-clock times of `f`.
fn median_time(mut f: impl FnMut()) -> (Duration, Duration, usize) {
    let t = Instant::now();
    f();
    let warm = t.elapsed();
    let mut times = Vec::new();
    if warm > LONG {
        times.push(warm);
        while times.len() < LONG_RUNS {
            let t = Instant::now();
            f();
            times.push(t.elapsed());
        }
    } else {
        let start = Instant::now();
        while times.len() < MIN_RUNS || start.elapsed() < MIN_TIME {
            let t = Instant::now();
            f();
            times.push(t.elapsed());
            if times.len() >= 10_000 {
                break;
            }
        }
    }
    times.sort();
    (times[times.len() / 2], times[0], times.len())
}

fn fmt(d: Duration) -> String {
    let us = d.as_secs_f64() * 1e6;
    if us < 1000.0 {
        format!("{us:.1} µs")
    } else {
        format!("{:.2} ms", us / 1000.0)
    }
}

/// Runs the benchmarks whose name passes the filter and collects their medians.
struct Bench {
    filter: Option<String>,
}

impl Bench {
    fn wants(&self, name: &str) -> bool {
        self.filter.as_ref().is_none_or(|s| name.contains(s.as_str()))
    }

    fn run(&self, name: &str, f: &mut dyn FnMut()) -> Option<(Duration, usize)> {
        self.run_min(name, f).map(|(t, _, runs)| (t, runs))
    }

    fn run_min(&self, name: &str, f: &mut dyn FnMut()) -> Option<(Duration, Duration, usize)> {
        if !self.wants(name) {
            return None;
        }
        let (t, min, runs) = median_time(f);
        eprintln!("{name}: {} (min {}, {runs} runs)", fmt(t), fmt(min));
        Some((t, min, runs))
    }
}

/// One scaling table: sizes, medians, runs.
struct Scaling {
    title: String,
    size_name: &'static str,
    expected: &'static str,
    rows: Vec<(f64, Duration, Duration, usize)>,
}

impl Scaling {
    fn new(title: &str, size_name: &'static str, expected: &'static str) -> Self {
        Scaling { title: title.to_string(), size_name, expected, rows: Vec::new() }
    }

    /// Times `f` as the case `name` (when the filter wants it) and adds its row at `size`.
    fn time(&mut self, bench: &Bench, name: &str, size: f64, f: &mut dyn FnMut()) {
        if let Some((t, min, runs)) = bench.run_min(name, f) {
            self.rows.push((size, t, min, runs));
        }
    }

    fn markdown(&self) -> String {
        let mut s = format!(
            "### {}\n\n| {} | median | runs | growth exponent | min | growth of the min | \
             expected |\n|---|---|---|---|---|---|---|\n",
            self.title, self.size_name
        );
        let growth = |i: usize, pick: fn(&(f64, Duration, Duration, usize)) -> Duration| {
            if i == 0 {
                return "–".to_string();
            }
            let (a, b) = (&self.rows[i - 1], &self.rows[i]);
            let e = (pick(b).as_secs_f64() / pick(a).as_secs_f64()).ln() / (b.0 / a.0).ln();
            format!("{e:.2}")
        };
        for (i, (size, t, min, runs)) in self.rows.iter().enumerate() {
            s.push_str(&format!(
                "| {size} | {} | {runs} | {} | {} | {} | {} |\n",
                fmt(*t),
                growth(i, |r| r.1),
                fmt(*min),
                growth(i, |r| r.2),
                self.expected
            ));
        }
        s
    }
}

/// Runs a subcommand in process, as `xytable ARGS…` would.
fn cli(args: &[&str]) {
    let argv: Vec<String> =
        std::iter::once("xytable").chain(args.iter().copied()).map(str::to_string).collect();
    let parsed = xytable::cli::Cli::try_parse_from(&argv).expect("valid command line");
    let ctx = xytable::cli::Context { argv, progress: false, brief: false };
    // A negative verdict (evaluate finding an unstable case) is a complete run, not a failure.
    match xytable::cli::run(parsed.command, &ctx) {
        Ok(()) | Err(xytable::Error::Verdict(_)) => {}
        Err(e) => panic!("the stage runs: {e}"),
    }
}

fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

/// The identification data of one x run, as `identify` reads it from the CSV.
fn io_data(plant: &Plant, r: &RunResult, samples: usize) -> IoData {
    let n = samples.min(r.x.u.len());
    IoData {
        dt: plant.sample_time_s,
        u: r.x.u[..n].to_vec(),
        y: r.x.m[..n].to_vec(),
        actuator: Some(r.x.f_pd[..n].to_vec()),
        actuator_excess: None,
        // As identify reads it by default: the applied force F_x, for the saturation test.
        saturation_force: Some(r.x.f[..n].to_vec()),
        input_name: "u_x".into(),
        output_name: "x_m".into(),
    }
}

fn run_x(plant: &Plant, signal: Signal, duration_s: Option<f64>) -> RunResult {
    let mut e =
        Experiment::with_spring(plant, 4, Axis::X, YSetting::Var, signal, 1).expect("experiment");
    e.duration_s = duration_s;
    simulate(plant, &e, &[], &SimOptions::default()).expect("simulates")
}

/// The x-axis pipeline of `make iteration1` in `dir`, in process: the identification
/// campaign (legs records, identified as the Makefile does; without iteration 0's friction
/// compensation), 22 models, bound, weights, design (with --tune-we), reduced controller, and
/// a one-case test campaign. Returns the model files.
fn pipeline_setup(dir: &Path) -> Vec<PathBuf> {
    let plant = manifest("examples/xytable.json");
    let data = dir.join("data-x");
    cli(&[
        "simulate",
        "--plant",
        path_str(&plant),
        "--campaign",
        path_str(&manifest("examples/campaigns/ident-x.json")),
        "--out-dir",
        path_str(&data),
    ]);
    let mut runs: Vec<PathBuf> = std::fs::read_dir(&data)
        .expect("campaign folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| path_str(p).ends_with("-legs.csv"))
        .collect();
    runs.sort();
    let models: Vec<PathBuf> = runs
        .iter()
        .map(|run| {
            let stem = path_str(run).trim_end_matches("-legs.csv").to_string();
            let model = dir.join(format!(
                "{}.json",
                Path::new(&stem).file_name().expect("name").to_string_lossy()
            ));
            cli(&[
                "identify",
                path_str(run),
                "--validate",
                &format!("{stem}-legs-reversed.csv"),
                "--axis",
                "x",
                "--input-column",
                "u_x",
                "--output-column",
                "x_m",
                "--order",
                "6",
                "--exclude-reversals",
                "0.05",
                "--points-per-decade",
                "50",
                "-o",
                path_str(&model),
            ]);
            model
        })
        .collect();
    let mut bound_args = vec!["bound".to_string()];
    bound_args.extend(models.iter().map(|m| path_str(m).to_string()));
    bound_args.extend(["--nominal", "auto", "-o"].map(str::to_string));
    bound_args.push(path_str(&dir.join("bound_x.json")).to_string());
    cli(&bound_args.iter().map(String::as_str).collect::<Vec<_>>());
    let bound = dir.join("bound_x.json");
    let weights = dir.join("weights_x.json");
    let design = dir.join("design_x.json");
    cli(&[
        "weights",
        path_str(&bound),
        "--spec",
        path_str(&manifest("examples/weights-x.json")),
        "-o",
        path_str(&weights),
    ]);
    cli(&[
        "synthesize",
        "--bound",
        path_str(&bound),
        "--weights",
        path_str(&weights),
        "--tune-we",
        "-o",
        path_str(&design),
    ]);
    cli(&["reduce", path_str(&design), "--auto", "-o", path_str(&dir.join("controller_x.json"))]);
    std::fs::write(
        dir.join("one-case.json"),
        r#"{"kind": "campaign", "schema_version": 1, "description": "one test case of Fig. 4.3: spring 4, y following, sine", "seed": 1, "blocks": [{"axis": "x", "springs": [4], "y": ["follow"], "signals": ["sine"]}]}"#,
    )
    .expect("campaign written");
    models
}

fn kernels(bench: &Bench) -> String {
    let mut table = String::from("| case | median | runs |\n|---|---|---|\n");
    let mut row = |name: String, f: &mut dyn FnMut()| {
        if let Some((t, runs)) = bench.run(&name, f) {
            table.push_str(&format!("| {name} | {} | {runs} |\n", fmt(t)));
        }
    };
    for n in [10, 20, 30, 50, 100] {
        let sys = stable_system(n, 2, 2, n as u64);
        let q = &sys.c.transpose() * &sys.c;
        let r = Mat::identity(2, 2);
        row(format!("CARE (care_schur) n = {n}"), &mut || {
            black_box(care_schur(&sys.a, &sys.b, &q, &r, None).expect("CARE solves"));
        });
        let bbt = &sys.b * sys.b.transpose();
        row(format!("Lyapunov (lyap_continuous) n = {n}"), &mut || {
            black_box(lyap_continuous(&sys.a, &bbt).expect("Lyapunov solves"));
        });
        row(format!("H∞ norm (hinf_norm) n = {n}"), &mut || {
            black_box(hinf_norm(&sys).expect("stable"));
        });
        row(format!("Hankel singular values n = {n}"), &mut || {
            black_box(hankel_singular_values(&sys).expect("stable"));
        });
    }
    // The γ-iteration (bisection to 1e-4, then the controller at 1.05 γ_opt and its
    // closed-loop check) on the reference problems of tests/fixtures/reference, as
    // `xytable synthesize --generalized-plant` runs it.
    for name in ["a_mixsens", "a_mixsens_wu1", "b_2dof_wuconst"] {
        let Some(plant) = reference_plant(name) else {
            eprintln!("bench: tests/fixtures/reference/{name}/plant.json not found, skipped");
            continue;
        };
        let order = plant.sys.nstates();
        row(format!("γ-iteration (hinfsyn, tol 1e-4) {name}, order {order}"), &mut || {
            black_box(hinfsyn(&plant, &HinfOptions::default()).expect("γ-iteration"));
        });
    }
    control_law_rows(bench, &mut table);
    table
}

/// The exported x law of `tests/fixtures/export/` (the iteration-1 controller, 9 states).
#[rustfmt::skip]
#[path = "../tests/fixtures/export/kx.rs"]
mod kx;

/// Samples per timed call of the control-law rows.
const LAW_STEPS: usize = 10_000;

/// One axis' digital controller per sample, in ns: the law as `simulate` runs it
/// (`control::AxisLaw`, first loop alone and with the iteration-1 x controller of
/// `tests/fixtures/export/`) and as `xytable export --lang rust` generates it (`kx.rs`), on a
/// 0.2 m sine of 10 000 samples.
fn control_law_rows(bench: &Bench, table: &mut String) {
    let (plant, _) = read_plant(&manifest("examples/xytable.json")).expect("the default plant");
    let dt = plant.sample_time_s;
    let (k, _, _) = read_controller(&manifest("tests/fixtures/export/controller_x.json"))
        .expect("the fixture controller");
    let second = SecondLoop::new(&k.sys, dt).expect("fits the plant");
    let first = plant.first_loop.x.law(plant.x.force_limit_n, dt, plant.friction);
    let inputs: Vec<[f64; 2]> = (0..LAW_STEPS)
        .map(|i| {
            let t = i as f64 * dt;
            [0.2 * t.sin(), 0.2 * (t - 0.02).sin()]
        })
        .collect();
    let mut push = |name: String, f: &mut dyn FnMut()| {
        if let Some((t, runs)) = bench.run(&name, f) {
            let ns = t.as_secs_f64() * 1e9 / LAW_STEPS as f64;
            table.push_str(&format!("| {name} | {ns:.0} ns per step | {runs} |\n"));
        }
    };
    for (label, second) in
        [("first loop alone", None), ("with its 9-state second loop", Some(second))]
    {
        let mut law = AxisLaw::new(Axis::X, first.clone(), second);
        push(format!("control law step (AxisLaw, x, {label})"), &mut || {
            law.reset(&inputs[0]);
            for i in &inputs {
                black_box(law.sample(black_box(i)));
            }
        });
    }
    let mut exported = kx::Kx::new();
    push("control law step (exported kx.rs, x, with its 9-state second loop)".into(), &mut || {
        exported.reset(&inputs[0]);
        let mut out = [0.0];
        for i in &inputs {
            exported.step(black_box(i), &mut out);
            black_box(out);
        }
    });
}

/// The generalized plant of the reference problem `name` (`tests/fixtures/reference/<name>/
/// plant.json`: A, B, C, D, dt, nmeas, ncon), or `None` when the folder is not there.
fn reference_plant(name: &str) -> Option<GeneralizedPlant> {
    let path = manifest(&format!("tests/fixtures/reference/{name}/plant.json"));
    let text = std::fs::read_to_string(path).ok()?;
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("reference plant is JSON");
    let obj = v.as_object_mut().expect("reference plant is an object");
    obj.remove("description");
    v["kind"] = "generalized_plant".into();
    v["schema_version"] = 1.into();
    let wire: xytable::io::statespace::GeneralizedPlantWire =
        serde_json::from_value(v).expect("reference plant fields");
    Some(wire.to_plant().expect("reference plant partition"))
}

/// The rows of the stage table.
const STAGES: [&str; 8] =
    ["simulate", "identify", "bound", "weights", "synthesize", "reduce", "evaluate", "robustness"];

fn stages(bench: &Bench) -> String {
    if !STAGES.iter().any(|s| bench.wants(s)) {
        return String::new();
    }
    let dir = tempfile::tempdir().expect("temporary folder");
    let t0 = Instant::now();
    let models = pipeline_setup(dir.path());
    eprintln!("stage setup (x pipeline in process): {:.1} s", t0.elapsed().as_secs_f64());
    let (plant, _) =
        xytable::io::plant::read_plant(&manifest("examples/xytable.json")).expect("default plant");
    let mut table =
        String::from("| stage | problem | entry point | median | runs |\n|---|---|---|---|---|\n");
    let mut row = |name: &str, problem: &str, entry: &str, f: &mut dyn FnMut()| {
        if let Some((t, runs)) = bench.run(name, f) {
            table.push_str(&format!("| {name} | {problem} | {entry} | {} | {runs} |\n", fmt(t)));
        }
    };
    row(
        "simulate",
        "one 50 s ident run (spring 4, y var, 5000 samples)",
        "`sim::experiment::simulate`",
        &mut || {
            black_box(run_x(&plant, Signal::Ident, None));
        },
    );
    let est = run_x(&plant, Signal::Ident, None);
    let val = run_x(&plant, Signal::IdentReversed, None);
    let (de, dv) = (io_data(&plant, &est, usize::MAX), io_data(&plant, &val, usize::MAX));
    let opts = IdentOptions::default();
    row(
        "identify",
        "one 50 s run, ARX na = nb = 25, reduction to the low order, spectra, bound, validation run",
        "`ident::identify`",
        &mut || {
            black_box(identify(&de, Some(&dv), &opts).expect("identifies"));
        },
    );
    let bound_models: Vec<_> =
        models.iter().map(|p| xytable::io::model::read_bound_model(p).expect("model").0).collect();
    row(
        "bound",
        &format!("{} models of the x campaign, nominal auto", bound_models.len()),
        "`ident::bound::compute_bound`",
        &mut || {
            black_box(compute_bound(&bound_models, NominalChoice::Auto).expect("bound"));
        },
    );
    let (bound, _) =
        xytable::io::weights::read_bound_view(&dir.path().join("bound_x.json")).expect("bound");
    let (spec, _, _) =
        xytable::io::weights::read_weights_spec(&manifest("examples/weights-x.json"))
            .expect("weights spec");
    row(
        "weights",
        "examples/weights-x.json: Vd and Wu fitted to the bound",
        "`synth::weights::design_weights`",
        &mut || {
            black_box(design_weights(&spec, &bound.data).expect("weights"));
        },
    );
    let (weights, _, _) =
        xytable::io::weights::read_weights(&dir.path().join("weights_x.json")).expect("weights");
    let xy = XyOptions { tune_we: true, ..XyOptions::default() };
    let omega = &bound.data.omega_rad_s;
    let order = design_xy(&bound.nominal, &weights, omega, None, &xy).expect("design").plant_order;
    row(
        "synthesize",
        &format!("x axis, --tune-we, generalized plant of order {order}"),
        "`synth::xy::design_xy`",
        &mut || {
            black_box(design_xy(&bound.nominal, &weights, omega, None, &xy).expect("design"));
        },
    );
    let design = dir.path().join("design_x.json");
    let reduced = dir.path().join("reduced_x.json");
    row(
        "reduce",
        "--auto: smallest order within 5 % of the design's closed-loop γ",
        "`xytable reduce` in process",
        &mut || cli(&["reduce", path_str(&design), "--auto", "-o", path_str(&reduced)]),
    );
    let controller = dir.path().join("controller_x.json");
    let campaign = dir.path().join("one-case.json");
    let eval = dir.path().join("eval.json");
    let plant_file = manifest("examples/xytable.json");
    row(
        "evaluate",
        "one case (spring 4, y following, sine) with the reduced x controller, and the \
         friction-free linearised checks at every spring and position of the stability grid",
        "`xytable evaluate` in process",
        &mut || {
            cli(&[
                "evaluate",
                "--plant",
                path_str(&plant_file),
                "--campaign",
                path_str(&campaign),
                "--controller",
                path_str(&controller),
                "-o",
                path_str(&eval),
            ])
        },
    );
    let robust = dir.path().join("robust.json");
    let mut per_sample = None;
    row(
        "robustness",
        "2 Monte-Carlo samples of examples/perturbations.json, the x controller fixed, each \
         the test grid (24 runs) and its linearised checks",
        "`xytable robustness` in process",
        &mut || {
            let t = Instant::now();
            cli(&[
                "robustness",
                "--plant",
                path_str(&plant_file),
                "--perturbations",
                path_str(&manifest("examples/perturbations.json")),
                "--campaign",
                path_str(&manifest("examples/campaigns/test-grid.json")),
                "--samples",
                "2",
                "--controller",
                path_str(&controller),
                "-o",
                path_str(&robust),
            ]);
            per_sample = Some(t.elapsed().as_secs_f64() / 2.0);
        },
    );
    if let Some(t) = per_sample {
        table.push_str(&format!(
            "\nrobustness: {:.2} samples per second on one core (the last run, with the bench \
             pipeline's x controller only; `make -j2 montecarlo` runs both axes' controllers and \
             compensation)\n",
            1.0 / t
        ));
    }
    table
}

fn scaling(bench: &Bench) -> Vec<Scaling> {
    let mut out = Vec::new();

    let mut s = Scaling::new(
        "synthesize: `synth::hinf::hinfsyn` on mixed-sensitivity generalized plants (random stable G)",
        "plant order n",
        "O(n³)",
    );
    for n in [10, 20, 50, 100] {
        let p = mixed_sensitivity(n, 100 + n as u64);
        let opts = HinfOptions::default();
        s.time(bench, &format!("synthesize n = {n}"), n as f64, &mut || {
            black_box(hinfsyn(&p, &opts).expect("a γ-suboptimal controller exists"));
        });
    }
    out.push(s);

    type Reducer =
        fn(&StateSpace, usize) -> Result<xytable::reduce::Reduction, xytable::reduce::ReduceError>;
    let reducers: [(&str, &str, Reducer); 2] = [
        (
            "reduce: `reduce::balred_schur` of a random stable SISO system to 20 states",
            "reduce",
            balred_schur,
        ),
        (
            "reduce: `reduce::balred_spa` (singular perturbation) of the same systems to 20 states",
            "reduce spa",
            balred_spa,
        ),
    ];
    for (title, case, reduce) in reducers {
        let mut s = Scaling::new(title, "states n", "O(n³)");
        for n in [50, 100, 200, 500] {
            let sys = stable_system(n, 1, 1, n as u64);
            s.time(bench, &format!("{case} n = {n}"), n as f64, &mut || {
                black_box(reduce(&sys, 20).expect("reduces"));
            });
        }
        out.push(s);
    }

    let (plant, _) =
        xytable::io::plant::read_plant(&manifest("examples/xytable.json")).expect("default plant");
    let long = run_x(&plant, Signal::Ident, Some(1000.0));
    let mut s = Scaling::new(
        "identify: `ident::identify` at na = nb = 10 (the first N samples of a 1000 s run)",
        "samples N",
        "O(N·(na+nb)²)",
    );
    for n in [2_500, 10_000, 25_000, 100_000] {
        let d = io_data(&plant, &long, n);
        let opts =
            IdentOptions { orders: ArxOrders { na: 10, nb: 10, nk: 1 }, ..IdentOptions::default() };
        s.time(bench, &format!("identify N = {n}"), n as f64, &mut || {
            black_box(identify(&d, None, &opts).expect("identifies"));
        });
    }
    out.push(s);

    let mut s = Scaling::new(
        "identify: `ident::identify` at N = 5,000 samples",
        "na = nb",
        "O(N·(na+nb)²)",
    );
    let d = io_data(&plant, &long, 5_000);
    for na in [10, 25, 50] {
        let opts =
            IdentOptions { orders: ArxOrders { na, nb: na, nk: 1 }, ..IdentOptions::default() };
        s.time(bench, &format!("identify na = nb = {na}"), na as f64, &mut || {
            black_box(identify(&d, None, &opts).expect("identifies"));
        });
    }
    out.push(s);

    let mut s = Scaling::new(
        "ARX kernel alone: `ident::arx::arx_fit` (Householder least squares) at na = nb = 10",
        "samples N",
        "O(N·(na+nb)²)",
    );
    for n in [2_500, 10_000, 25_000, 100_000] {
        let d = io_data(&plant, &long, n);
        let orders = ArxOrders { na: 10, nb: 10, nk: 1 };
        s.time(bench, &format!("arx_fit N = {n}"), n as f64, &mut || {
            black_box(arx_fit(&d.u, &d.y, orders).expect("fits"));
        });
    }
    out.push(s);

    let mut s = Scaling::new(
        "ARX kernel alone: `ident::arx::arx_fit` at N = 5,000 samples",
        "na = nb",
        "O(N·(na+nb)²)",
    );
    for na in [10, 25, 50] {
        let orders = ArxOrders { na, nb: na, nk: 1 };
        s.time(bench, &format!("arx_fit na = nb = {na}"), na as f64, &mut || {
            black_box(arx_fit(&d.u, &d.y, orders).expect("fits"));
        });
    }
    out.push(s);

    let mut s = Scaling::new(
        "simulate: `sim::experiment::simulate`, ident signal, spring 4, y var",
        "duration T (s)",
        "O(T)",
    );
    for secs in [10.0, 100.0, 1000.0] {
        s.time(bench, &format!("simulate T = {secs} s"), secs, &mut || {
            black_box(run_x(&plant, Signal::Ident, Some(secs)));
        });
    }
    out.push(s);
    out
}

/// How to read the scaling tables (what the exponents measure besides the algorithm).
const NOTES: &str = "## Notes\n\n\
- `identify` is the whole stage (decimation, ARX, reduction to the low order by output \
  error iterations, spectra, Zhu's bound on a fixed frequency grid, validation): its fixed \
  and data-dependent costs (the OE iterations) dominate at N = 5,000, so its growth in na is \
  far below the ARX order; the `arx_fit` rows show the O(N·(na+nb)²) kernel alone. Above \
  8192 rows the least squares accumulates its triangular factor over 4096-row blocks, \
  which keeps the cost per row flat up to N = 100,000.\n\
- `simulate`: the first seconds of the identification signal (the block part) are cheaper \
  per sample than the rest, so the 10 → 100 s exponent can come out slightly above 1; from \
  25 s on the cost per sample is constant.\n\
- The dense kernels at n = 500 work on 2 MB matrices, beyond the per-core cache; the \
  unblocked (DLAHQR-style) Francis QR then runs memory-bound and the exponent can come out \
  above 3 (a blocked multishift QR with aggressive early deflation, as LAPACK's DLAQR0, \
  would remove that; not done). Where is machine-dependent: on a 2-core AMD EPYC the \
  balanced reductions grew 21× from n = 100 to 200 (exponent 4.4, the Francis sweeps' \
  `reflect_columns3` and `francis_qr` taking 72 % of the time in `perf`), on a 2-core Intel \
  Xeon 6× (2.6).\n\
- The machine is shared (other jobs run; see the load average above): compare ratios \
  within one run rather than absolute times across runs. The minimum is the run least \
  disturbed by the other jobs; its growth is the better estimate of the algorithm's.\n\
- The ARX regressor is never stored whole (`lstsq_qr_fn` forms it block by block where the \
  QR uses it): storing the 100,000-sample regressor (16 MB) and reading it back three times \
  made the cost per row grow by 20 % between 25,000 and 100,000 samples.\n";

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".to_string());
    format!("{cpu}, {cores} cores, 1-minute load average {load} at the start")
}

fn main() {
    let bench = Bench { filter: std::env::var("XYTABLE_BENCH_FILTER").ok() };
    let machine = machine();
    let t0 = Instant::now();
    let kernels = kernels(&bench);
    let stages = stages(&bench);
    let scaling = scaling(&bench);
    let mut text = format!(
        "# xytable benchmarks\n\nMachine: {machine}. Release build; medians of at least {MIN_RUNS} \
         runs and {} ms per case, {LONG_RUNS} runs for cases over {} ms (`make bench`, {:.0} s in \
         all).\n\n## Kernels (thesis-sized and larger)\n\n{kernels}\n## Pipeline stages \
         (thesis-sized problems)\n\n{stages}\n## Scaling\n\nGrowth exponent: ln(t₂/t₁) / \
         ln(size₂/size₁) between successive sizes, next to the algorithm's order.\n\n",
        MIN_TIME.as_millis(),
        LONG.as_millis(),
        t0.elapsed().as_secs_f64()
    );
    for s in &scaling {
        text.push_str(&s.markdown());
        text.push('\n');
    }
    text.push_str(NOTES);
    println!("{text}");
    if let Ok(path) = std::env::var("XYTABLE_BENCH_OUT") {
        std::fs::write(&path, text).expect("bench results written");
    }
}
