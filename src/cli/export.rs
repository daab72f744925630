//! `xytable export`: one axis' digital controller (the first loop of the plant file, with
//! the compensation of a `friction` artifact if given, and optionally a second-loop
//! controller) as C99 (`DIR/NAME.h`, `DIR/NAME.c`) or a `no_std` Rust module (`DIR/NAME.rs`).

use crate::cli::Context;
use crate::control::export::{export, ExportOptions, Lang, Precision};
use crate::control::{AxisLaw, SecondLoop};
use crate::error::{Error, InputError, Result};
use crate::io::controller::{read_controller, DesignedFirstLoop};
use crate::io::outputs::Outputs;
use crate::io::plant::read_plant;
use crate::sim::Axis;
use std::path::{Path, PathBuf};

/// Arguments of `xytable export`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "The law is the one `xytable simulate` runs, same operations in the same order: \
replaying a simulated run (its CSV's r_<axis>, <axis>_m columns; reset with the first row) gives its F_<axis> \
column to rounding. Exit codes: 0 success; 2 bad input (no output written); 3 numerical breakdown."
)]
pub struct ExportArgs {
    /// The plant file (kind `plant`): the first loop's gains, force limit and sample time.
    #[arg(long, value_name = "P.json")]
    pub plant: PathBuf,
    /// A second-loop controller (kind `controller`); without it, the first loop alone.
    #[arg(long, value_name = "K.json")]
    pub controller: Option<PathBuf>,
    /// A `friction` artifact (from `xytable friction`) whose compensation law replaces the
    /// plant file's, as for `simulate --compensation`; repeatable, one per axis.
    #[arg(long, value_name = "FRICTION.json")]
    pub compensation: Vec<PathBuf>,
    /// The axis (x or y) [default: the controller's, else x].
    #[arg(long, value_name = "x|y")]
    pub axis: Option<String>,
    /// The language: c (NAME.h, NAME.c) or rust (NAME.rs).
    #[arg(long, value_enum)]
    pub lang: LangArg,
    /// The name: file names, the prefix of the C functions and type (NAME_step, NAME_state)
    /// and, in capitals, of the macros (NAME_N_IN); an identifier ([A-Za-z_][A-Za-z0-9_]*).
    #[arg(long, value_name = "NAME")]
    pub name: String,
    /// The floating-point type: f64 (the simulator's arithmetic) or f32 (C only; the second
    /// loop in a balanced realisation).
    #[arg(long, value_enum, default_value = "f64")]
    pub precision: PrecisionArg,
    /// The output folder (created if missing).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

/// `--lang`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LangArg {
    /// C99.
    C,
    /// Rust, `no_std`.
    Rust,
}

/// `--precision`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PrecisionArg {
    /// Double precision.
    F64,
    /// Single precision (C only).
    F32,
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into())
}

/// Runs `xytable export`.
pub fn run(args: ExportArgs, ctx: &Context) -> Result<()> {
    let (lang, precision) = match (args.lang, args.precision) {
        (LangArg::C, p) => {
            (Lang::C, if p == PrecisionArg::F32 { Precision::F32 } else { Precision::F64 })
        }
        (LangArg::Rust, PrecisionArg::F64) => (Lang::Rust, Precision::F64),
        (LangArg::Rust, PrecisionArg::F32) => {
            return Err(InputError::new(
                "expected f64 for --lang rust (single precision is generated for C only)",
            )
            .field("--precision")
            .into())
        }
    };
    crate::control::export::check_name(&args.name)
        .map_err(|e| Error::from(InputError::new(e.to_string()).field("--name")))?;
    let names: Vec<String> = match lang {
        Lang::C => vec![format!("{}.h", args.name), format!("{}.c", args.name)],
        Lang::Rust => vec![format!("{}.rs", args.name)],
    };
    let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut out = Outputs::new()
        .input("--plant", &args.plant)
        .input("--controller", &args.controller)
        .input("--compensation", &args.compensation)
        .folder("-o", &args.output, &name_refs)
        .check()?;
    let (mut plant, plant_bytes) = read_plant(&args.plant)?;
    let mut provenance = ctx.provenance();
    provenance.add_input(&args.plant, &plant_bytes);
    crate::io::friction::apply_compensation(&mut plant, &args.compensation, &mut provenance)?;
    let dt = plant.sample_time_s;

    let controller = match &args.controller {
        Some(path) => {
            let (k, wire, bytes) = read_controller(path)?;
            provenance.add_input(path, &bytes);
            // The first loop exported is the one the controller was designed around.
            let designed: Vec<_> = DesignedFirstLoop::of(path, k.axis, &wire).into_iter().collect();
            for w in crate::io::controller::apply_first_loops(&mut plant, &designed)? {
                ctx.warn(&w);
            }
            let second = SecondLoop::new(&k.sys, dt).map_err(|e| {
                Error::from(InputError::new(e.to_string()).field(e.field()).in_file(path))
            })?;
            Some((k, second, path))
        }
        None => None,
    };
    let axis = match (&args.axis, &controller) {
        (Some(a), k) => {
            let axis = Axis::from_label(a).ok_or_else(|| {
                Error::from(
                    InputError::new(format!("expected x or y, found \"{a}\"")).field("--axis"),
                )
            })?;
            if let Some((k, _, path)) = k {
                if k.axis != axis {
                    return Err(InputError::new(format!(
                        "the controller is for the {} axis, --axis asks for {}",
                        k.axis.label(),
                        axis.label()
                    ))
                    .field(".axis")
                    .in_file(path)
                    .into());
                }
            }
            axis
        }
        (None, Some((k, _, _))) => k.axis,
        (None, None) => Axis::X,
    };
    let (pd, f_max) = match axis {
        Axis::X => (&plant.first_loop.x, plant.x.force_limit_n),
        Axis::Y => (&plant.first_loop.y, plant.y.force_limit_n),
    };
    let first = pd.law(f_max, dt, plant.friction);
    let (second, sys) = match controller {
        Some((k, second, _)) => (Some(second), Some(k.sys)),
        None => (None, None),
    };
    if let Some(k) = &second {
        if !k.is_conditioned() {
            ctx.warn(&format!(
                "{} controller has no feed-through from r to u: exported without anti-windup conditioning, as simulate runs it",
                axis.label()
            ));
        }
    }
    let law = AxisLaw::new(axis, first, second);
    let mut header: Vec<String> = provenance
        .inputs
        .iter()
        .map(|f| format!("From {} (SHA-256 {}).", file_name(Path::new(&f.path)), f.sha256))
        .collect();
    header.push(format!("Precision {}.", if precision == Precision::F32 { "f32" } else { "f64" }));
    let generated = export(
        &law,
        sys.as_ref(),
        &ExportOptions { name: args.name.clone(), lang, precision, header },
    )
    .map_err(|e| match e {
        crate::control::export::ExportError::Realisation { .. } => Error::numerical(e),
        other => Error::from(InputError::new(other.to_string())),
    })?;
    for (name, text) in generated.files {
        out.text(&args.output.join(name), text);
    }
    out.commit()
}
