//! `xytable identify`: one experiment's CSV → `model.json` (high-order ARX, low-order model,
//! spectra, Zhu's bound, actuator model, validation figures).

use crate::cli::Context;
use crate::error::{Error, InputError, Result};
use crate::ident::arx::ArxOrders;
use crate::ident::decimate::Detrend;
use crate::ident::{identify, IdentError, IdentOptions, IoData, OptionNames};
use crate::io::model::{ModelMeta, ModelWire};
use crate::io::outputs::Outputs;
use crate::io::timeseries::TimeSeries;
use clap::{Args, ValueEnum};
use std::path::{Path, PathBuf};

/// Detrending choices on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DetrendArg {
    /// Keep the data.
    None,
    /// Subtract the means.
    Mean,
    /// Subtract least-squares lines.
    Linear,
}

/// Arguments of `xytable identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// The estimation run: CSV with a uniform `t` column (s) and the input/output columns.
    pub run: PathBuf,
    /// A validation run (same columns and sample time), e.g. the reversed-signal experiment.
    #[arg(long, value_name = "CSV")]
    pub validate: Option<PathBuf>,
    /// Input column (the first loop's reference; the two-loop reference r_<axis> from
    /// iteration 2 on). `--input` is the old spelling.
    #[arg(long = "input-column", alias = "input", value_name = "COLUMN", default_value = "u_x")]
    pub input: String,
    /// Output column (the measured position). Next to `-o FILE`, `--output COLUMN` is the
    /// old spelling of this option (pipeline.md's `--input u_x --output x_m -o model.json`
    /// still works); alone, `--output` names the model file. Several columns, comma
    /// separated (`x_m,enc_r_x,enc_l_x`: the camera and the shaft-end encoders), identify one
    /// low-order model of all of them with common poles, each output with its own
    /// high-order model and bound; the first is the one the artifact's own fields describe.
    #[arg(long = "output-column", value_name = "COLUMN[,COLUMN…]", default_value = "x_m")]
    pub output: String,
    /// Force column for the actuator model TF_u, which `weights` fits Wu to [default:
    /// F_pd_<axis> when the input is u_<axis>]. Without one (other column names, or the
    /// default column absent) TF_u is not identified, with a warning: give Wu in the
    /// weights spec then, or name the column here.
    #[arg(long, value_name = "COLUMN")]
    pub actuator_output: Option<String>,
    /// Applied-force column F (e.g. F_x): the ARX model gets d = F − F_pd (F_pd the actuator
    /// force column) as a second, measured input, so that the force the actuator added to or
    /// cut from the PD force (saturation at its limit, friction compensation) is not fitted
    /// as if u caused it linearly. (Saturation alone is handled by default, by leaving the
    /// saturated rows out: --saturation-column; this is the alternative that models it.)
    #[arg(long, value_name = "COLUMN")]
    pub actuator_excess: Option<String>,
    /// Applied-force column tested for actuator saturation [default: F_<axis> when the run
    /// has that column]. A sample is saturated when |F| is at its extreme value max|F| (to
    /// 1e-12 relative) and at least 3 samples are there; the ARX regression rows whose
    /// window, widened by the anti-alias filter's reach, holds a saturated sample are left
    /// out of the fit (a warning and the artifact's `saturation` say how many). `none`: fit
    /// every row.
    #[arg(long, value_name = "COLUMN|none")]
    pub saturation_column: Option<String>,
    /// Leave out the ARX regression rows near velocity reversals of the output (a measured
    /// position) and fit an intercept per leg of one direction: V is the velocity (output
    /// units per second, e.g. m/s) below which a sample counts as a reversal. Coulomb
    /// friction is a force of fixed sign inside a leg, so the legs describe the
    /// friction-free loop; across a reversal it switches and damps the lightly damped modes.
    /// Needs an identification signal with legs of one direction (the plant's
    /// `ident_<axis>_legs` signals); the artifact's `reversals` says what was left out.
    #[arg(long, value_name = "V")]
    pub exclude_reversals: Option<f64>,
    /// Fit the high-order ARX model to the --validate record as well, a second realisation of
    /// the experiment, and add the two estimates' distance |Ĝn − Ĝn,val| to the bound's bias
    /// parts (`grid.realisation_spread`): what the 3σ bound of one record misses (the
    /// friction's effect on the identified resonances among it). Needs --validate; one
    /// output column.
    #[arg(long)]
    pub realisation_spread: bool,
    /// Input delay (samples) of the actuator model: the PD acts on the current sample.
    #[arg(long, default_value_t = 0)]
    pub actuator_nk: usize,
    /// The axis recorded in the model [default: from the column names, x_m/u_x → x].
    #[arg(long, value_parser = ["x", "y"])]
    pub axis: Option<String>,
    /// ARX: number of A coefficients.
    #[arg(long, default_value_t = 25)]
    pub na: usize,
    /// ARX: number of B coefficients.
    #[arg(long, default_value_t = 25)]
    pub nb: usize,
    /// ARX: input delay in samples.
    #[arg(long, default_value_t = 1)]
    pub nk: usize,
    /// Decimation factor (8th-order anti-alias filter at 0.8 × the new Nyquist frequency,
    /// zero phase); 1 = neither filter nor decimation.
    #[arg(long, default_value_t = 2)]
    pub decimate: usize,
    /// Detrending of the columns before filtering.
    #[arg(long, value_enum, default_value_t = DetrendArg::Mean)]
    pub detrend: DetrendArg,
    /// State-space order of the low-order model, or `auto`: the smallest order up to
    /// min(10, na) whose model stays within the ARX model's 3σ bound at 95 % of the grid and
    /// simulates the validation run (else the estimation run) within 2 points of the best
    /// fit; the candidates are recorded in the model's `order_selection`.
    /// The thesis used 4; the default 6 is the pipeline's (`LOW_ORDER` in the Makefile),
    /// which follows the soft springs' torsion mode within the ARX model's bound.
    #[arg(long, default_value = "6", value_parser = parse_order)]
    pub order: OrderArg,
    /// Lowest frequency of the log grid, rad/s (the grid ends at the Nyquist frequency).
    #[arg(long, default_value_t = 0.1)]
    pub omega_min: f64,
    /// Grid points per decade (1 … 10000).
    #[arg(long, default_value_t = 50)]
    pub points_per_decade: usize,
    /// Also write the thesis' Fig. 5.3b (|Ĝn|, |Ĝl|, Δn, Δn + bias) as SVG.
    #[arg(long, value_name = "SVG")]
    pub svg: Option<PathBuf>,
    /// The model artifact to write (`--out` is the old spelling).
    #[arg(short = 'o', long = "output", alias = "out", value_name = "JSON")]
    pub out: PathBuf,
}

/// `--order`: a number or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrderArg {
    /// A fixed order.
    Fixed(usize),
    /// Chosen from the data.
    Auto,
}

/// The largest order `--order auto` tries (or na when smaller).
pub const AUTO_MAX_ORDER: usize = 10;

fn parse_order(s: &str) -> std::result::Result<OrderArg, String> {
    if s == "auto" {
        return Ok(OrderArg::Auto);
    }
    s.parse::<usize>()
        .map(OrderArg::Fixed)
        .map_err(|_| format!("expected a positive integer or `auto`, found `{s}`"))
}

fn infer_axis(input: &str, output: &str) -> Option<String> {
    match (input, output) {
        (_, "x_m") | ("u_x", _) => Some("x".into()),
        (_, "y_m") | ("u_y", _) => Some("y".into()),
        _ => None,
    }
}

/// Largest |value| accepted in a data column: the least-squares normal quantities are sums
/// of products of two samples over N rows, which overflow beyond about 1e150 (the anti-alias
/// filter and the spectra likewise).
const MAX_VALUE: f64 = 1e150;

/// Shortest sample time accepted, 1 ns: below it the frequency grid up to the Nyquist
/// frequency spans hundreds of decades and the anti-alias filter design overflows.
const MIN_DT: f64 = 1e-9;

/// The column `name`, refusing values beyond ±[`MAX_VALUE`] with the row (1-based, the header
/// is row 1) and the value.
fn column<'a>(ts: &'a TimeSeries, name: &str) -> Result<&'a [f64], InputError> {
    let col = ts.column(name)?;
    if let Some(i) = col.iter().position(|v| v.abs() > MAX_VALUE) {
        return Err(InputError::new(format!(
            "row {}: {:e} is beyond ±{MAX_VALUE:e}, the range in which identify's sums of products stay finite",
            i + 2,
            col[i]
        ))
        .field(format!("column {name}"))
        .hint("rescale the column (e.g. to SI units)"));
    }
    Ok(col)
}

/// Most points of the frequency grid: the model holds a dozen values per point (~400
/// bytes), so 100,000 points are a 40 MB model. `--omega-min 1e-300 --points-per-decade
/// 10000` asked for 3 million: 140 s, 1.7 GB of memory and a 1.1 GB file no reader takes.
const MAX_GRID_POINTS: f64 = 100_000.0;

/// Refuses a grid from `--omega-min` to the Nyquist frequency of the decimated data with more
/// than [`MAX_GRID_POINTS`] points.
fn check_grid_size(args: &IdentifyArgs, dt: f64) -> Result<(), InputError> {
    let nyquist = std::f64::consts::PI / (dt * args.decimate.max(1) as f64);
    let points = (nyquist / args.omega_min).log10() * args.points_per_decade as f64;
    if points > MAX_GRID_POINTS {
        return Err(InputError::new(format!(
            "{:e} rad/s to the Nyquist frequency {nyquist} rad/s at {} points per decade is \
             {points:.3e} grid points, more than the {MAX_GRID_POINTS:e} a model holds",
            args.omega_min, args.points_per_decade
        ))
        .field("--omega-min")
        .hint("raise --omega-min or lower --points-per-decade"));
    }
    Ok(())
}

struct Loaded {
    data: IoData,
    bytes: Vec<u8>,
    /// The run's column names.
    columns: Vec<String>,
    /// The applied-force column tested for saturation, if any.
    saturation_column: Option<String>,
}

/// The saturation column of `ts`: the one named by `--saturation-column` (which must exist),
/// none for `none`, else `F_<axis>` when the run has it.
fn saturation_column(
    ts: &TimeSeries,
    args: &IdentifyArgs,
    axis: Option<&str>,
) -> Result<Option<String>, InputError> {
    match args.saturation_column.as_deref() {
        Some("none") => Ok(None),
        Some(name) => {
            column(ts, name).map_err(|e| {
                e.hint("name the applied-force column, or `--saturation-column none`")
            })?;
            Ok(Some(name.to_string()))
        }
        None => Ok(axis.map(|a| format!("F_{a}")).filter(|n| ts.names.iter().any(|c| c == n))),
    }
}

fn load(
    path: &Path,
    args: &IdentifyArgs,
    output: &str,
    actuator: Option<&str>,
    pd_column: Option<&str>,
    axis: Option<&str>,
    warnings: &mut Vec<String>,
) -> Result<Loaded> {
    // The columns this run reads; any other column may hold text (labels, dates, status).
    let sat_default = axis.map(|a| format!("F_{a}"));
    let needed = |c: &str| {
        c == "t"
            || c == args.input
            || c == output
            || Some(c) == actuator
            || Some(c) == pd_column
            || Some(c) == args.actuator_excess.as_deref()
            || Some(c) == args.saturation_column.as_deref()
            || Some(c) == sat_default.as_deref()
    };
    let (ts, bytes) = TimeSeries::read_keeping(path, &needed)?;
    let in_file = |e: InputError| Error::from(e.in_file(path));
    let dt = ts.uniform_dt().map_err(in_file)?;
    if dt < MIN_DT {
        return Err(in_file(
            InputError::new(format!(
                "sample time {dt:e} s is below {MIN_DT:e} s: the time column is not in seconds?"
            ))
            .field("column t"),
        ));
    }
    let u = column(&ts, &args.input).map_err(in_file)?.to_vec();
    let y = column(&ts, output).map_err(in_file)?.to_vec();
    let sat_name = saturation_column(&ts, args, axis).map_err(in_file)?;
    let saturation_force = match &sat_name {
        Some(name) => Some(column(&ts, name).map_err(in_file)?.to_vec()),
        None => None,
    };
    let act = match actuator {
        Some(name) => match column(&ts, name) {
            Ok(c) => Some(c.to_vec()),
            Err(e) if args.actuator_output.is_some() || ts.names.iter().any(|n| n == name) => {
                return Err(in_file(e))
            }
            Err(_) => {
                warnings.push(format!(
                    "{}: no column `{name}`: the actuator model TF_u is not identified, and `weights` cannot fit Wu to it (name the PD force column with --actuator-output, or give Wu in the weights spec)",
                    path.display()
                ));
                None
            }
        },
        None => None,
    };
    let excess = match (&args.actuator_excess, pd_column) {
        (Some(f_name), Some(pd_name)) => {
            let f = column(&ts, f_name).map_err(in_file)?;
            let pd = column(&ts, pd_name).map_err(|e| {
                in_file(e.hint("--actuator-excess needs the PD force column (--actuator-output)"))
            })?;
            Some(f.iter().zip(pd).map(|(a, b)| a - b).collect())
        }
        (Some(_), None) => {
            return Err(InputError::new(
                "--actuator-excess needs the PD force column: name it with --actuator-output",
            )
            .field("--actuator-excess")
            .into())
        }
        _ => None,
    };
    let data = IoData {
        dt,
        u,
        y,
        actuator: act,
        actuator_excess: excess,
        saturation_force,
        input_name: args.input.clone(),
        output_name: output.to_string(),
    };
    Ok(Loaded { data, bytes, columns: ts.names.clone(), saturation_column: sat_name })
}

/// The flag that sets an identification option (`IdentError::BadOrder`'s name of it).
fn option_flag(what: &str) -> Option<&'static str> {
    Some(match what {
        "na" => "--na",
        "nb" => "--nb",
        "decimate" => "--decimate",
        "order" => "--order",
        "points_per_decade" => "--points-per-decade",
        _ => return None,
    })
}

/// The flags that set the options the library's warnings advise on.
const FLAGS: OptionNames = OptionNames {
    arx_orders: "--na/--nb",
    order: "--order",
    auto_order: "--order auto",
    no_decimation: "--decimate 1",
};

/// The flags that set the options an identification error's advice names (the library
/// names the ARX orders, the decimation, the saturation column and the reversal threshold).
fn advice_flags(e: &IdentError) -> Option<&'static str> {
    Some(match e {
        IdentError::NotExciting { .. } => "--na/--nb set the ARX orders",
        IdentError::InputNotExciting { .. } => {
            "--nb and --na set the ARX orders, --decimate the decimation factor"
        }
        IdentError::TooFewLinearRows { .. } => {
            "--na/--nb set the ARX orders; --saturation-column none fits all rows regardless"
        }
        IdentError::TooFewLegRows { .. } => "--exclude-reversals sets the reversal threshold",
        _ => return None,
    })
}

/// An identification error as the command line reports it: an option out of range, or a
/// grid that does not fit, is named by the flag that sets it (the library names the
/// option), advice on an option names its flag; every other error as the library's map
/// has it.
fn ident_error(e: IdentError) -> Error {
    if let Some(flags) = advice_flags(&e) {
        return match Error::from(e) {
            Error::Input(ie) => Error::Input(ie.hint(flags)),
            other => other,
        };
    }
    match e {
        IdentError::BadOrder { what, value, ref expected } => match option_flag(what) {
            Some(flag) => InputError::new(format!(
                "{} = {value}: expected {expected}",
                flag.trim_start_matches("--")
            ))
            .field(flag)
            .into(),
            None => Error::from(e),
        },
        IdentError::BadGrid { nyquist, .. } => InputError::new(e.to_string())
            .field("--omega-min")
            .hint(format!(
                "the sample time after decimation is {:.4e} s: if column t is not in seconds \
                 (milliseconds would make it 1000 times too long), convert it; else lower \
                 --omega-min or --decimate",
                std::f64::consts::PI / nyquist
            ))
            .into(),
        e => Error::from(e),
    }
}

/// Warns when the validation run's applied force saturated (`ident::saturation_mask`): its
/// figures simulate the linear model over the whole record, saturated samples included.
fn warn_validation_saturation(path: &Path, v: &Loaded, warnings: &mut Vec<String>) {
    let (Some(name), Some(f)) = (&v.saturation_column, &v.data.saturation_force) else {
        return;
    };
    if let Some((mask, max)) = crate::ident::saturation_mask(f) {
        warnings.push(format!(
            "{}: the applied force {name} sits at its limit ±{max} in {} of {} samples: the actuator saturated in the validation run, whose simulation errors include the nonlinearity the linear model does not describe",
            path.display(),
            mask.iter().filter(|s| **s).count(),
            f.len()
        ));
    }
}

/// `identify run.csv --output x_m` without `-o`: `--output` names the model file, as in every
/// command, but `x_m` is a column of the run, so the old spelling of `--output-column` was
/// meant (exit 2 before anything is written).
fn refuse_output_named_like_a_column(args: &IdentifyArgs, est: &Loaded) -> Result<()> {
    let name = args.out.to_string_lossy();
    if est.columns.iter().any(|c| *c == name) {
        return Err(InputError::new(format!(
            "`{name}` is a column of {}, but --output names the model file to write",
            args.run.display()
        ))
        .field("--output")
        .hint(format!(
            "name the output column with --output-column {name} and the model file with -o model.json"
        ))
        .into());
    }
    Ok(())
}

/// The output columns of `--output-column`: one, or several comma separated (each named
/// once).
fn output_columns(spec: &str) -> Result<Vec<String>, InputError> {
    let names: Vec<String> = spec.split(',').map(|s| s.trim().to_string()).collect();
    if let Some(i) = names.iter().position(|n| n.is_empty()) {
        return Err(InputError::new(format!(
            "`{spec}`: output {} of the comma-separated list is empty",
            i + 1
        ))
        .field("--output-column"));
    }
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(InputError::new(format!("`{spec}`: column {n} is named twice"))
                .field("--output-column"));
        }
    }
    Ok(names)
}

/// The identification's warnings as the artifact records them: the library's, with the file
/// and column the saturation warning is about.
fn warning_texts(r: &crate::ident::Identified, est: &Loaded, run: &Path) -> Vec<String> {
    r.warnings
        .iter()
        .map(|w| w.text(&FLAGS))
        .map(|w| match (&r.saturation, &est.saturation_column) {
            // The library's saturation warning, with the file and column it is about.
            (Some(_), Some(col)) if w.starts_with("the actuator saturated") => {
                format!("{}: {col}: {w}", run.display())
            }
            _ => w,
        })
        .collect()
}

/// Runs `xytable identify`.
pub fn run(args: IdentifyArgs, ctx: &Context) -> Result<()> {
    if !(args.omega_min.is_finite() && args.omega_min > 0.0) {
        return Err(InputError::new(format!(
            "expected a positive frequency, found {}",
            args.omega_min
        ))
        .field("--omega-min")
        .into());
    }
    if let Some(v) = args.exclude_reversals {
        if !(v.is_finite() && v > 0.0) {
            return Err(InputError::new(format!("expected a positive velocity, found {v}"))
                .field("--exclude-reversals")
                .into());
        }
    }
    if args.realisation_spread && args.validate.is_none() {
        return Err(InputError::new(
            "the spread is that of the estimation record's model against the validation record's: give the second realisation with --validate",
        )
        .field("--realisation-spread")
        .into());
    }
    let out = Outputs::new()
        .input("RUN", &args.run)
        .input("--validate", &args.validate)
        .output("-o", &args.out)
        .output("--svg", &args.svg)
        .check()?;
    let opts = IdentOptions {
        orders: ArxOrders { na: args.na, nb: args.nb, nk: args.nk },
        order: match args.order {
            OrderArg::Fixed(n) => n,
            OrderArg::Auto => AUTO_MAX_ORDER.min(args.na),
        },
        auto_order: args.order == OrderArg::Auto,
        decimate: args.decimate,
        detrend: match args.detrend {
            DetrendArg::None => Detrend::None,
            DetrendArg::Mean => Detrend::Mean,
            DetrendArg::Linear => Detrend::Linear,
        },
        actuator_nk: args.actuator_nk,
        omega_min: args.omega_min,
        points_per_decade: args.points_per_decade,
        exclude_reversals: args.exclude_reversals,
        realisation_spread: args.realisation_spread,
    };
    let outputs = output_columns(&args.output)?;
    let output = outputs[0].as_str();
    if let Some(given) = args.axis.as_deref() {
        let columns = std::iter::once(("--input", args.input.as_str()))
            .chain(outputs.iter().map(|o| ("--output", o.as_str())));
        for (flag, col) in columns {
            if let Some(a) = crate::io::consistency::column_axis(col).filter(|a| *a != given) {
                return Err(InputError::new(format!(
                    "{given}, but {flag} {col} is a column of the {a} axis: the model would be \
                     recorded as a {given} model of {a} data"
                ))
                .field("--axis")
                .in_file(&args.run)
                .hint(format!("drop --axis (the columns give {a}), or name the {given} columns"))
                .into());
            }
        }
    }
    let axis = args.axis.clone().or_else(|| infer_axis(&args.input, output));
    let actuator = args
        .actuator_output
        .clone()
        .or_else(|| args.input.strip_prefix("u_").map(|a| format!("F_pd_{a}")));
    let mut warnings = Vec::new();
    // Own data (an input that is neither the first loop's u_<axis> nor the two-loop r_<axis>,
    // whose TF_u `weights --previous --first-loop-bound` takes from the first loop): say that
    // Wu will have nothing to be fitted to.
    let two_loop = args.input.strip_prefix("r_").is_some_and(|a| a == "x" || a == "y");
    if actuator.is_none() && !two_loop {
        warnings.push(format!(
            "no actuator output column: the input `{}` is not a first-loop reference u_<axis>, so the actuator model TF_u is not identified and `weights` cannot fit Wu to it: name the PD force column with --actuator-output, or give Wu in the weights spec",
            args.input
        ));
    }
    let est = load(
        &args.run,
        &args,
        output,
        actuator.as_deref(),
        actuator.as_deref(),
        axis.as_deref(),
        &mut warnings,
    )?;
    refuse_output_named_like_a_column(&args, &est)?;
    crate::ident::check_data(&est.data, &opts).map_err(|e| ident_error(e).in_file(&args.run))?;
    check_grid_size(&args, est.data.dt).map_err(|e| e.in_file(&args.run))?;
    let val = match &args.validate {
        Some(p) => {
            let v =
                load(p, &args, output, None, actuator.as_deref(), axis.as_deref(), &mut warnings)?;
            warn_validation_saturation(p, &v, &mut warnings);
            crate::ident::check_data(&v.data, &opts).map_err(|e| ident_error(e).in_file(p))?;
            if (v.data.dt - est.data.dt).abs() > 1e-9 * est.data.dt {
                return Err(InputError::new(format!(
                    "sample time {} s differs from {} s of {}",
                    v.data.dt,
                    est.data.dt,
                    args.run.display()
                ))
                .in_file(p)
                .field("column t")
                .into());
            }
            Some(v)
        }
        None => None,
    };
    if outputs.len() > 1 {
        if args.realisation_spread {
            return Err(InputError::new(format!(
                "is implemented for one output column, found {}",
                outputs.len()
            ))
            .field("--realisation-spread")
            .into());
        }
        let first = Multi { est, val, axis, actuator, warnings };
        return run_multi(&args, ctx, out, &opts, &outputs, first);
    }
    let r = identify(&est.data, val.as_ref().map(|v| &v.data), &opts)
        .map_err(|e| ident_error(e).in_file(&args.run))?;
    warnings.extend(warning_texts(&r, &est, &args.run));
    for w in &warnings {
        // The brief form leaves the expected ones to `bound`'s summary of the campaign.
        ctx.warn_unless_expected(w, crate::cli::messages::expected_model_warning(w).is_some());
    }
    let mut prov = ctx.provenance();
    prov.add_input(&args.run, &est.bytes);
    if let (Some(p), Some(v)) = (&args.validate, &val) {
        prov.add_input(p, &v.bytes);
    }
    let meta = model_meta(&args, &axis, actuator.as_deref(), output, &r, &est);
    let wire = ModelWire::from_identified(&r, &opts, &meta, Some(prov), warnings);
    write_model(&args, out, &wire)
}

/// What the artifact records of one output's identification besides the result.
fn model_meta(
    args: &IdentifyArgs,
    axis: &Option<String>,
    actuator: Option<&str>,
    output: &str,
    r: &crate::ident::Identified,
    est: &Loaded,
) -> ModelMeta {
    ModelMeta {
        axis: axis.clone(),
        input: args.input.clone(),
        output: output.to_string(),
        actuator_output: if r.actuator.is_some() { actuator.map(str::to_string) } else { None },
        dt_data: est.data.dt,
        validation_file: args.validate.as_ref().map(|p| p.display().to_string()),
        second_input: match (&args.actuator_excess, actuator) {
            (Some(f), Some(pd)) if !r.arx.c.is_empty() => Some(format!("{f} - {pd}")),
            _ => None,
        },
        saturation_column: est.saturation_column.clone(),
    }
}

/// Writes the model artifact and, with `--svg`, its figure.
fn write_model(args: &IdentifyArgs, mut out: Outputs, wire: &ModelWire) -> Result<()> {
    if let Some(svg) = &args.svg {
        let title = format!("identify {}", args.run.display());
        let text = crate::plot::ident::model_figure(wire, &title).map_err(Error::from)?;
        out.text(svg, text);
    }
    out.json(&args.out, wire)?;
    out.commit()
}

/// What `run` has loaded of the first output when several are identified.
struct Multi {
    est: Loaded,
    val: Option<Loaded>,
    axis: Option<String>,
    actuator: Option<String>,
    warnings: Vec<String>,
}

/// `identify` with several output columns: every further output loaded and checked as the
/// first was, one common-pole identification (`ident::multi`), one artifact.
fn run_multi(
    args: &IdentifyArgs,
    ctx: &Context,
    out: Outputs,
    opts: &IdentOptions,
    outputs: &[String],
    first: Multi,
) -> Result<()> {
    let Multi { est, val, axis, actuator, mut warnings } = first;
    let (mut ests, mut vals) = (vec![est], val.map(|v| vec![v]));
    for o in &outputs[1..] {
        // The first output's load said what there is to say of the record's other columns.
        let mut again = Vec::new();
        let (act, ax) = (actuator.as_deref(), axis.as_deref());
        let e = load(&args.run, args, o, act, act, ax, &mut again)?;
        crate::ident::check_data(&e.data, opts).map_err(|e| ident_error(e).in_file(&args.run))?;
        ests.push(e);
        if let (Some(p), Some(vs)) = (&args.validate, vals.as_mut()) {
            let v = load(p, args, o, None, act, ax, &mut again)?;
            crate::ident::check_data(&v.data, opts).map_err(|e| ident_error(e).in_file(p))?;
            vs.push(v);
        }
    }
    let data: Vec<IoData> = ests.iter().map(|e| e.data.clone()).collect();
    let val_data: Option<Vec<IoData>> =
        vals.as_ref().map(|vs| vs.iter().map(|v| v.data.clone()).collect());
    let r = crate::ident::multi::identify_outputs(&data, val_data.as_deref(), opts)
        .map_err(|e| ident_error(e).in_file(&args.run))?;
    let mut per_output = Vec::with_capacity(outputs.len());
    for (k, (o, e)) in r.outputs.iter().zip(&ests).enumerate() {
        let texts = warning_texts(o, e, &args.run);
        if k == 0 {
            warnings.extend(texts);
            per_output.push(std::mem::take(&mut warnings));
        } else {
            per_output.push(texts);
        }
    }
    for (k, ws) in per_output.iter().enumerate() {
        for w in ws {
            let text = if k == 0 { w.clone() } else { format!("{}: {w}", outputs[k]) };
            let expected = crate::cli::messages::expected_model_warning(w).is_some();
            ctx.warn_unless_expected(&text, expected);
        }
    }
    let mut prov = ctx.provenance();
    prov.add_input(&args.run, &ests[0].bytes);
    if let (Some(p), Some(vs)) = (&args.validate, &vals) {
        prov.add_input(p, &vs[0].bytes);
    }
    let metas: Vec<ModelMeta> = outputs
        .iter()
        .zip(&r.outputs)
        .zip(&ests)
        .map(|((o, id), e)| model_meta(args, &axis, actuator.as_deref(), o, id, e))
        .collect();
    let wire = ModelWire::from_multi(&r, opts, &metas, Some(prov), per_output);
    write_model(args, out, &wire)
}
