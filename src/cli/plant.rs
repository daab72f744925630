//! `xytable plant`: check a plant file and write it again, optionally with the first loops'
//! motor encoder blended into their measurement (`first_loop.<axis>.encoder_weight`, the
//! thesis' recommendation after [Gerwen 1990]; `make iteration1-mm` runs on such a copy of
//! the plant).

use crate::cli::Context;
use crate::error::{InputError, Result};
use crate::io::artifact::read_artifact;
use crate::io::outputs::Outputs;
use crate::io::plant::{PlantWire, PLANT_VERSIONS};
use std::path::PathBuf;

/// Arguments of `xytable plant`.
#[derive(Debug, clap::Args)]
pub struct PlantArgs {
    /// The plant file.
    #[arg(value_name = "PLANT.json")]
    pub plant: PathBuf,
    /// The x first loop's motor encoder weight α in [0, 1]: it acts on
    /// (1 − α) x_m + α enc_r_x instead of the camera alone (0: the thesis' first loop; the
    /// thesis' recommendation, 0.4). Needs the plant's encoders on.
    #[arg(long = "encoder-weight-x", value_name = "ALPHA")]
    pub encoder_weight_x: Option<f64>,
    /// The y first loop's motor encoder weight (enc_y), as for x.
    #[arg(long = "encoder-weight-y", value_name = "ALPHA")]
    pub encoder_weight_y: Option<f64>,
    /// Set the weights only where the plant's encoders are on: with them off the plant is
    /// written with its own weights (the camera alone) and a warning, instead of refused.
    /// How the pipeline applies its default blend to any plant (`make iteration1`).
    #[arg(long = "if-encoders-on")]
    pub if_encoders_on: bool,
    /// The plant file written: the input, checked, with the weights given set.
    #[arg(short = 'o', long = "output", value_name = "out.json")]
    pub output: PathBuf,
}

/// Runs `xytable plant`.
pub fn run(args: PlantArgs, ctx: &Context) -> Result<()> {
    let mut out = Outputs::new().input("PLANT", &args.plant).output("-o", &args.output).check()?;
    for (flag, v) in [
        ("--encoder-weight-x", args.encoder_weight_x),
        ("--encoder-weight-y", args.encoder_weight_y),
    ] {
        if let Some(a) = v {
            if !(a.is_finite() && (0.0..=1.0).contains(&a)) {
                return Err(InputError::new(format!("expected a weight in [0, 1], found {a}"))
                    .field(flag)
                    .into());
            }
        }
    }
    let (mut wire, bytes): (PlantWire, _) = read_artifact(&args.plant, "plant", PLANT_VERSIONS)?;
    let encoders_on = wire.encoders.as_ref().is_none_or(|e| e.enabled);
    let asked = args.encoder_weight_x.is_some() || args.encoder_weight_y.is_some();
    if args.if_encoders_on && !encoders_on && asked {
        let w = format!(
            "{}: the encoders are off (.encoders.enabled), so the first loops keep the \
             plant's own measurement (encoder weights x {}, y {}) instead of the weights given",
            args.plant.display(),
            wire.first_loop.x.encoder_weight,
            wire.first_loop.y.encoder_weight
        );
        ctx.warn(&w);
        wire.warnings.push(w);
    } else {
        if let Some(a) = args.encoder_weight_x {
            wire.first_loop.x.encoder_weight = a;
        }
        if let Some(a) = args.encoder_weight_y {
            wire.first_loop.y.encoder_weight = a;
        }
    }
    wire.to_plant().map_err(|e| crate::Error::from(e.in_file(&args.plant)))?;
    let mut prov = ctx.provenance();
    prov.add_input(&args.plant, &bytes);
    wire.provenance = Some(prov);
    out.json(&args.output, &wire)?;
    out.commit()
}
