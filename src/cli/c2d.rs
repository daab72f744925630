//! `xytable c2d` (Tustin with optional prewarp, or zero-order hold) and `xytable d2c`
//! (inverse Tustin): read a `statespace`, map it, write a `statespace`.

use crate::cli::Context;
use crate::error::{InputError, Result};
use crate::io::lti_artifact::{read_lti, LtiArtifact};
use crate::io::outputs::Outputs;
use crate::io::statespace::StateSpaceWire;
use crate::lti::discretize::{bilinear_step, c2d_tustin, c2d_zoh, d2c_tustin, DiscretizeError};
use crate::lti::TimeBase;
use std::path::{Path, PathBuf};

/// Discretisation method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Bilinear (Tustin) map s = (2/h)(z − 1)/(z + 1); h = T, or prewarped.
    Tustin,
    /// Zero-order hold (exact for piecewise-constant inputs).
    Zoh,
}

/// Arguments of `xytable c2d`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct C2dArgs {
    /// The continuous-time system (dt: null): a `statespace`, or any artifact that holds one
    /// (generalized_plant, controller, design: its controller, model: its low-order model).
    #[arg(value_name = "SYS.json")]
    pub sys: PathBuf,
    /// Sample time T of the discrete system, in seconds (> 0).
    #[arg(long = "dt", value_name = "T")]
    pub dt_s: f64,
    /// Discretisation method.
    #[arg(long, value_enum, default_value = "tustin")]
    pub method: Method,
    /// Tustin only: prewarp frequency in rad/s (0 < W < π/T), where the discrete response
    /// equals the continuous one exactly. Default: no prewarping.
    #[arg(long = "prewarp", value_name = "W")]
    pub prewarp_rad_s: Option<f64>,
    /// Output `statespace` artifact (discrete, dt = T).
    #[arg(short = 'o', long = "output", value_name = "out.json")]
    pub output: PathBuf,
}

/// Arguments of `xytable d2c`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct D2cArgs {
    /// The discrete-time system (dt > 0): a `statespace`, or any artifact that holds one
    /// (controller, design: its controller, model: its low-order model, generalized_plant).
    #[arg(value_name = "SYS.json")]
    pub sys: PathBuf,
    /// Prewarp frequency in rad/s (0 < W < π/T) used when the system was discretised.
    /// Default: none.
    #[arg(long = "prewarp", value_name = "W")]
    pub prewarp_rad_s: Option<f64>,
    /// Output `statespace` artifact (continuous, dt: null).
    #[arg(short = 'o', long = "output", value_name = "out.json")]
    pub output: PathBuf,
}

/// Attaches the input file to an error of the map (bad input or numerical breakdown).
fn in_file(e: DiscretizeError, path: &Path) -> crate::Error {
    crate::Error::from(e).at_file(path)
}

/// Shortest sample time relative to the system's speed: dt·‖A‖_F ≥ √ε ≈ 1.5e-8. A pole λ
/// maps to z ≈ 1 + dt·λ, and below this product z − 1 keeps fewer than half of λ's digits;
/// at `--dt 1e-300` Ad is the identity exactly and a stable system becomes marginal.
const MIN_DT_TIMES_NORM_A: f64 = 1.4901161193847656e-8;

/// Refuses a sample time too short for the system (see [`MIN_DT_TIMES_NORM_A`]).
fn check_dt_against_a(dt: f64, sys: &crate::lti::StateSpace) -> Result<(), InputError> {
    let norm_a = sys.a.norm();
    if norm_a > 0.0 && norm_a.is_finite() && dt * norm_a < MIN_DT_TIMES_NORM_A {
        return Err(InputError::new(format!(
            "{dt:e} s is too short for this system: dt·‖A‖_F = {:e} is below √ε = \
             {MIN_DT_TIMES_NORM_A:e}, where the discrete poles z ≈ 1 + dt·λ keep fewer than \
             half of the digits of λ (a stable system would turn marginal)",
            dt * norm_a
        ))
        .field("--dt")
        .hint(format!(
            "use a sample time of at least {:e} s for ‖A‖_F = {norm_a:e}",
            MIN_DT_TIMES_NORM_A / norm_a
        )));
    }
    Ok(())
}

/// Turns a step/prewarp validation error into a bad-input error naming the option.
fn option_error(e: DiscretizeError) -> crate::Error {
    let field = match e {
        DiscretizeError::BadPrewarp { .. } => "--prewarp",
        _ => "--dt",
    };
    InputError::new(e.to_string()).field(field).into()
}

fn write(
    mut out: Outputs,
    path: &Path,
    sys: &crate::lti::StateSpace,
    input: &LtiArtifact,
    input_path: &Path,
    ctx: &Context,
) -> Result<()> {
    let mut prov = ctx.provenance();
    prov.add_input(input_path, &input.bytes);
    let mut wire = StateSpaceWire::from_statespace(sys, Some(prov), Vec::new());
    wire.inputs = input.inputs.clone();
    wire.outputs = input.outputs.clone();
    out.json(path, &wire)?;
    out.commit()
}

/// Runs `xytable c2d`: validates `--dt`/`--prewarp`, reads the continuous system, maps it
/// by [`c2d_tustin`] or [`c2d_zoh`], and writes the discrete system.
pub fn run(args: C2dArgs, ctx: &Context) -> Result<()> {
    let out = Outputs::new().input("SYS", &args.sys).output("-o", &args.output).check()?;
    bilinear_step(args.dt_s, None).map_err(option_error)?;
    if let Some(w) = args.prewarp_rad_s {
        if args.method == Method::Zoh {
            return Err(InputError::new(format!(
                "prewarping applies to the Tustin method only, found --method zoh with --prewarp {w}"
            ))
            .field("--prewarp")
            .hint("drop --prewarp or use --method tustin")
            .into());
        }
        bilinear_step(args.dt_s, Some(w)).map_err(option_error)?;
    }
    let lti = read_lti(&args.sys)?;
    let sys = &lti.sys;
    if let TimeBase::Discrete { dt } = sys.time {
        return Err(InputError::new(format!(
            "expected a continuous-time system (null), found a discrete one with dt = {dt} s"
        ))
        .field(".dt")
        .in_file(&args.sys)
        .hint("use `xytable d2c` to map a discrete system to continuous time")
        .into());
    }
    check_dt_against_a(args.dt_s, sys).map_err(|e| e.in_file(&args.sys))?;
    let d = match args.method {
        Method::Tustin => c2d_tustin(sys, args.dt_s, args.prewarp_rad_s),
        Method::Zoh => c2d_zoh(sys, args.dt_s),
    }
    .map_err(|e| in_file(e, &args.sys))?;
    write(out, &args.output, &d, &lti, &args.sys, ctx)
}

/// Runs `xytable d2c`: reads the discrete system, applies the inverse Tustin map
/// [`d2c_tustin`] (with the optional prewarp) and writes the continuous system.
pub fn run_d2c(args: D2cArgs, ctx: &Context) -> Result<()> {
    let out = Outputs::new().input("SYS", &args.sys).output("-o", &args.output).check()?;
    if let Some(w) = args.prewarp_rad_s {
        if !(w.is_finite() && w > 0.0) {
            return Err(InputError::new(format!(
                "expected a positive frequency in rad/s, found {w}"
            ))
            .field("--prewarp")
            .into());
        }
    }
    let lti = read_lti(&args.sys)?;
    let sys = &lti.sys;
    let TimeBase::Discrete { dt } = sys.time else {
        return Err(InputError::new(
            "expected a discrete-time system (a sample time in seconds), found null (continuous)",
        )
        .field(".dt")
        .in_file(&args.sys)
        .hint("use `xytable c2d` to discretise a continuous system")
        .into());
    };
    if let Some(w) = args.prewarp_rad_s {
        bilinear_step(dt, Some(w)).map_err(|e| {
            crate::Error::from(
                InputError::new(format!("{e} (T = {dt} s from {})", args.sys.display()))
                    .field("--prewarp"),
            )
        })?;
    }
    let c = d2c_tustin(sys, args.prewarp_rad_s).map_err(|e| in_file(e, &args.sys))?;
    write(out, &args.output, &c, &lti, &args.sys, ctx)
}
