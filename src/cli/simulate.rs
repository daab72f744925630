//! `xytable simulate`: one experiment (`-o run.csv`) or a campaign (`--campaign C.json
//! --out-dir DIR`, in parallel) on the nonlinear XY-table, optionally with second-loop
//! controllers; writes CSV time series with `run` sidecars.

use crate::cli::Context;
use crate::control::SecondLoop;
use crate::error::{Error, InputError, Result};
use crate::io::artifact::{sha256_hex, InputFile};
use crate::io::campaign::{read_campaign, read_reference};
use crate::io::controller::{read_controller, DesignedFirstLoop};
use crate::io::outputs::Outputs;
use crate::io::plant::read_plant;
use crate::io::run::{sidecar_path, stage_run, write_run, ControllerUse, RunContext};
use crate::sim::campaign::{default_threads, run_parallel};
use crate::sim::experiment::{simulate, Experiment, Signal, SimOptions, YSetting};
use crate::sim::spec::SimError;
use crate::sim::{Axis, Plant};
use clap::Parser;
use std::path::{Path, PathBuf};

/// Simulate experiments on the nonlinear XY-table (first loop of eq. 4.5, optional second loop).
#[derive(Debug, Parser)]
#[command(
    after_help = "Single run: --spring N (or --k KN_PER_M) --signal S -o run.csv. Campaign: --campaign C.json \
--out-dir DIR (one CSV + .json sidecar per run, named like x-k4.6-yvar-ident.csv, the stiffness in kN/m). \
A campaign's warnings are printed once per kind, over its runs; each run's sidecar records its own. \
Exit codes: 0 success; 2 bad input (no output written); 3 numerical breakdown."
)]
pub struct Args {
    /// The plant file (kind `plant`, e.g. examples/xytable.json).
    #[arg(long, value_name = "P.json")]
    pub plant: PathBuf,
    /// A campaign file (kind `campaign`) to run instead of a single experiment.
    #[arg(long, value_name = "C.json", requires = "out_dir", conflicts_with_all = ["output", "spring", "k", "k_n_per_m", "signal", "reference", "axis", "y", "duration"])]
    pub campaign: Option<PathBuf>,
    /// Output folder of a campaign (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Torsion spring number of Table 5.1 (1 … 7) [default: 7].
    #[arg(long, value_name = "N", conflicts_with_all = ["k", "k_n_per_m"])]
    pub spring: Option<usize>,
    /// Torsion stiffness in kN/m instead of a spring number: the unit of the plant file's
    /// `springs_kn_per_m` and of the run names (`--k 4.6` is spring 7, named x-k4.6-…).
    #[arg(
        long,
        visible_alias = "k-kn-per-m",
        value_name = "KN_PER_M",
        conflicts_with = "k_n_per_m"
    )]
    pub k: Option<f64>,
    /// The same stiffness in N/m (`--k-n-per-m 4600` is `--k 4.6`).
    #[arg(long = "k-n-per-m", value_name = "N_PER_M")]
    pub k_n_per_m: Option<f64>,
    /// Reference signal of the driven axis: ident, ident-reversed, legs, legs-reversed, sine,
    /// sweep (legs: the plant's `signals.ident_<axis>_legs`, legs of one direction).
    #[arg(long, value_name = "SIGNAL")]
    pub signal: Option<String>,
    /// A reference CSV (columns t, r_x and/or r_y at the plant's sample time) instead of --signal.
    #[arg(long, value_name = "REF.csv", conflicts_with = "signal")]
    pub reference: Option<PathBuf>,
    /// The driven axis: x (y follows --y) or y (x held at 0).
    #[arg(long, default_value = "x", value_name = "x|y")]
    pub axis: String,
    /// y while x is driven: follow (x reference delayed 1 s; default for sine/sweep), var
    /// (Table 5.1; default for ident), or a fixed position in m within ±0.25.
    #[arg(long, value_name = "follow|var|VALUE", allow_hyphen_values = true)]
    pub y: Option<String>,
    /// Duration in s [default: 50 for ident, 12 for the tests].
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Output CSV of a single run (its sidecar is OUT.json).
    #[arg(short = 'o', long = "output", value_name = "run.csv")]
    pub output: Option<PathBuf>,
    /// Second-loop controller (kind `controller`), repeatable, at most one per axis.
    #[arg(long, value_name = "K.json")]
    pub controller: Vec<PathBuf>,
    /// A `friction` artifact (from `xytable friction`) whose compensation law replaces the
    /// plant file's first-loop compensation of its axis; repeatable, one per axis.
    #[arg(long, value_name = "FRICTION.json")]
    pub compensation: Vec<PathBuf>,
    /// Seed of the random block signal and of the measurement noise.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seed: u64,
}

fn usage(message: impl Into<String>, field: &str) -> Error {
    Error::Input(InputError::new(message).field(field.to_string()))
}

/// A simulation error as the command line reports it: in the plant file, and a plant too
/// stiff to integrate names the flags that override the torsion stiffness (the library names
/// the stiffness).
fn sim_error(e: SimError, plant: &Path) -> Error {
    let stiff = matches!(e, SimError::TooManySubsteps { .. });
    match Error::from(e).in_file(plant) {
        Error::Input(ie) if stiff => {
            Error::Input(ie.hint("--k (kN/m) or --k-n-per-m sets the torsion stiffness k"))
        }
        other => other,
    }
}

fn parse_y(s: &str, plant: &Plant) -> Result<YSetting> {
    match s {
        "follow" => Ok(YSetting::Follow),
        "var" => Ok(YSetting::Var),
        v => {
            let y: f64 = v.parse().map_err(|_| {
                usage(format!("expected follow, var or a position in m, found \"{v}\""), "--y")
            })?;
            if !(y.is_finite() && y.abs() <= plant.y.range_m) {
                return Err(usage(
                    format!("y = {y} m is outside the travel ±{} m", plant.y.range_m),
                    "--y",
                ));
            }
            Ok(YSetting::Fixed(y))
        }
    }
}

/// Largest stiffness accepted, kN/m (the simulator's 1e10 N/m).
const MAX_K_KN_PER_M: f64 = crate::sim::experiment::MAX_STIFFNESS_N_PER_M / 1e3;

/// The stiffness of `--k` (kN/m) or `--k-n-per-m`, in N/m, checked; a `--k` above the
/// plant's stiffest spring (a value in N/m given to `--k`, which took N/m before it took the
/// plant file's kN/m) gets a warning naming both units.
fn stiffness_n_per_m(
    args: &Args,
    plant: &Plant,
    warnings: &mut Vec<String>,
) -> Result<Option<f64>> {
    let check = |v: f64, flag: &str, unit: &str, scale: f64| -> Result<f64> {
        if !(v.is_finite() && v > 0.0 && v * scale <= crate::sim::experiment::MAX_STIFFNESS_N_PER_M)
        {
            return Err(usage(
                format!(
                    "expected a positive torsion stiffness of at most 1e10 N/m ({MAX_K_KN_PER_M:e} kN/m), found {v} {unit}"
                ),
                flag,
            ));
        }
        Ok(v * scale)
    };
    if let Some(v) = args.k_n_per_m {
        return check(v, "--k-n-per-m", "N/m", 1.0).map(Some);
    }
    let Some(v) = args.k else { return Ok(None) };
    let k = check(v, "--k", "kN/m", 1e3)?;
    let stiffest = plant.springs_n_per_m.iter().copied().fold(0.0, f64::max);
    if stiffest > 0.0 && k > stiffest * (1.0 + 1e-9) {
        warnings.push(format!(
            "--k {v} is in kN/m (the plant file's unit and the run names'): {} times the plant's stiffest spring, {} kN/m; for a stiffness in N/m write --k-n-per-m {v}",
            (k / stiffest * 10.0).round() / 10.0,
            stiffest / 1e3
        ));
    }
    Ok(Some(k))
}

/// The second loops to run, how they are recorded in the sidecars, and the warnings of the
/// first loops they set.
type LoadedControllers = (Vec<(Axis, SecondLoop)>, Vec<ControllerUse>, Vec<String>);

/// Reads the controllers and checks them against the plant (one per axis, sample time); the
/// plant's first loops become those the controllers were designed around
/// (`io::controller::apply_first_loops`).
fn load_controllers(paths: &[PathBuf], plant: &mut Plant) -> Result<LoadedControllers> {
    let mut designed = Vec::new();
    let mut loops: Vec<(Axis, SecondLoop)> = Vec::new();
    let mut uses = Vec::new();
    for path in paths {
        let (k, wire, bytes) = read_controller(path)?;
        designed.extend(DesignedFirstLoop::of(path, k.axis, &wire));
        crate::sim::experiment::check_readable(plant, k.axis, &k.inputs).map_err(|e| {
            Error::from(InputError::new(e.to_string()).field(".inputs").in_file(path))
        })?;
        let sl = k.second_loop(plant.sample_time_s).map_err(|e| {
            Error::from(InputError::new(e.to_string()).field(e.field()).in_file(path))
        })?;
        if loops.iter().any(|(a, _)| *a == k.axis) {
            return Err(InputError::new(format!(
                "a second controller for the {} axis (one per axis)",
                k.axis.label()
            ))
            .field(".axis")
            .in_file(path)
            .into());
        }
        uses.push(ControllerUse {
            axis: k.axis.label().into(),
            file: InputFile { path: path.display().to_string(), sha256: sha256_hex(&bytes) },
            conditioned: sl.is_conditioned(),
        });
        loops.push((k.axis, sl));
    }
    let first_loop_warnings = crate::io::controller::apply_first_loops(plant, &designed)?;
    Ok((loops, uses, first_loop_warnings))
}

/// Runs `xytable simulate`.
pub fn run(args: Args, ctx: &Context) -> Result<()> {
    let sidecar = args.output.as_deref().map(sidecar_path);
    let mut out = Outputs::new()
        .input("--plant", &args.plant)
        .input("--campaign", &args.campaign)
        .input("--reference", &args.reference)
        .input("--controller", &args.controller)
        .input("--compensation", &args.compensation)
        .output("-o", &args.output)
        .output("the sidecar of -o", &sidecar)
        .whole_folder("--out-dir", &args.out_dir)
        .check()?;
    let (mut plant, plant_bytes) = read_plant(&args.plant)?;
    let plant_file =
        InputFile { path: args.plant.display().to_string(), sha256: sha256_hex(&plant_bytes) };
    let mut provenance = ctx.provenance();
    provenance.inputs.push(plant_file.clone());
    crate::io::friction::apply_compensation(&mut plant, &args.compensation, &mut provenance)?;
    provenance.seed = Some(args.seed);
    let flags = [plant.friction, plant.sensor.quantise, plant.sensor.noise];

    if let Some(campaign_path) = &args.campaign {
        let out_dir = args.out_dir.clone().expect("clap requires --out-dir with --campaign");
        let campaign = read_campaign(campaign_path, &plant)?;
        out.add_input("a file the campaign names", &campaign.input_paths());
        out.add_input("a controller the campaign names", &campaign.controllers);
        out = out.check()?;
        let mut controller_paths = campaign.controllers.clone();
        controller_paths.extend(args.controller.iter().cloned());
        let (loops, uses, first_loop_warnings) = load_controllers(&controller_paths, &mut plant)?;
        provenance.inputs.extend(campaign.inputs.iter().cloned());
        provenance.inputs.extend(uses.iter().map(|u| u.file.clone()));
        provenance.seed = campaign.experiments.first().map(|e| e.seed);
        let staging = out.replaced_folder(&out_dir)?;
        let rc = RunContext {
            plant: plant_file,
            flags,
            dt: plant.sample_time_s,
            controllers: uses,
            provenance: &provenance,
        };
        let exps = &campaign.experiments;
        let bar = ctx.progress.then(|| {
            let bar = indicatif::ProgressBar::new(exps.len() as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "simulate {bar:40} {pos}/{len} runs {elapsed}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        });
        let results = run_parallel(
            exps.len(),
            default_threads(exps.len()),
            |i| -> Result<Vec<String>> {
                let e = &exps[i];
                let mut run = simulate(&plant, e, &loops, &SimOptions::default())
                    .map_err(|e| sim_error(e, &args.plant))?;
                run.warnings.splice(0..0, first_loop_warnings.iter().cloned());
                let csv = staging.join(format!("{}.csv", e.name()));
                write_run(&csv, e, &run, &rc)?;
                Ok(run.warnings.clone())
            },
            || {
                if let Some(b) = &bar {
                    b.inc(1);
                }
            },
        );
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let mut items = Vec::new();
        for (e, r) in exps.iter().zip(results) {
            items.extend(r?.into_iter().map(|w| (e.name(), w)));
        }
        for line in crate::cli::messages::grouped(&items, "runs", "each run's sidecar") {
            ctx.warn(&line);
        }
        return out.commit();
    }

    let output = args
        .output
        .clone()
        .ok_or_else(|| usage("expected -o run.csv (or --campaign C.json --out-dir DIR)", "-o"))?;
    let axis = Axis::from_label(&args.axis)
        .ok_or_else(|| usage(format!("expected x or y, found \"{}\"", args.axis), "--axis"))?;
    let signal = match (&args.signal, &args.reference) {
        (Some(s), _) => Signal::from_name(s).ok_or_else(|| {
            usage(format!("unknown signal \"{s}\": expected {}", Signal::NAMES), "--signal")
        })?,
        (None, Some(path)) => {
            let (sig, bytes) = read_reference(path, &plant)?;
            provenance
                .inputs
                .push(InputFile { path: path.display().to_string(), sha256: sha256_hex(&bytes) });
            sig
        }
        (None, None) => return Err(usage("expected --signal or --reference", "--signal")),
    };
    let y = match &args.y {
        Some(s) => parse_y(s, &plant)?,
        None => signal.default_y(),
    };
    let mut k_warnings = Vec::new();
    let (k, spring) = match (args.spring, stiffness_n_per_m(&args, &plant, &mut k_warnings)?) {
        (_, Some(k)) => (k, None),
        (n, None) => {
            let n = n.unwrap_or(7);
            let k = plant.spring(n).ok_or_else(|| {
                usage(
                    format!(
                        "unknown spring number {n}: the plant has springs 1 … {}",
                        plant.springs_n_per_m.len()
                    ),
                    "--spring",
                )
            })?;
            (k, Some(n))
        }
    };
    let exp = Experiment {
        axis,
        k_n_per_m: k,
        spring,
        y,
        signal,
        seed: args.seed,
        duration_s: args.duration,
    };
    exp.validate(&plant).map_err(|e| usage(e.to_string(), &format!("--{}", e.field())))?;
    let (loops, uses, first_loop_warnings) = load_controllers(&args.controller, &mut plant)?;
    provenance.inputs.extend(uses.iter().map(|u| u.file.clone()));
    let mut run = simulate(&plant, &exp, &loops, &SimOptions::default())
        .map_err(|e| sim_error(e, &args.plant))?;
    run.warnings.splice(0..0, first_loop_warnings.into_iter().chain(k_warnings));
    let rc = RunContext {
        plant: plant_file,
        flags,
        dt: plant.sample_time_s,
        controllers: uses,
        provenance: &provenance,
    };
    for w in &run.warnings {
        ctx.warn(w);
    }
    stage_run(&mut out, &output, &exp, &run, &rc)?;
    out.commit()
}
