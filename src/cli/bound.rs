//! `xytable bound`: many `model.json` → `bound.json` (the nominal model, the cover ΔG,max with
//! and without the bias parts, the maxima of Φv and |TF_u|; for models of several outputs, the
//! cover per output channel too).

use crate::cli::Context;
use crate::error::{InputError, Result};
use crate::ident::bound::{compute_bound, NominalChoice};
use crate::io::bound::BoundWire;
use crate::io::model::read_model;
use crate::io::outputs::Outputs;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `xytable bound`.
#[derive(Debug, Args)]
pub struct BoundArgs {
    /// Model artifacts written by `identify` (same axis, sample time, grid and output columns).
    #[arg(required = true, value_name = "MODEL_JSON")]
    pub models: Vec<PathBuf>,
    /// The nominal model: `auto` (the model whose cover has the least mean ln ΔG,max over the
    /// log grid) or one of the model files.
    #[arg(long, default_value = "auto", value_name = "auto|FILE")]
    pub nominal: String,
    /// Also write the thesis' Fig. 5.5c (nominal model and cover) as SVG.
    #[arg(long, value_name = "SVG")]
    pub svg: Option<PathBuf>,
    /// The bound artifact to write (`--out` is the old spelling).
    #[arg(short = 'o', long = "output", alias = "out", value_name = "JSON")]
    pub out: PathBuf,
}

/// Runs `xytable bound`.
pub fn run(args: BoundArgs, ctx: &Context) -> Result<()> {
    let mut out = Outputs::new()
        .input("MODEL_JSON", &args.models)
        .output("-o", &args.out)
        .output("--svg", &args.svg)
        .check()?;
    let mut prov = ctx.provenance();
    let mut models = Vec::with_capacity(args.models.len());
    let mut model_warnings = Vec::with_capacity(args.models.len());
    let mut input_names = Vec::with_capacity(args.models.len());
    for p in &args.models {
        let (wire, bytes) = read_model(p)?;
        let m = wire
            .to_bound_model(&p.display().to_string())
            .map_err(|e| crate::Error::from(e.in_file(p)))?;
        prov.add_input(p, &bytes);
        models.push(m);
        input_names.push(wire.input.clone());
        model_warnings.push(wire.warnings);
    }
    let choice = if args.nominal == "auto" {
        NominalChoice::Auto
    } else {
        let given = PathBuf::from(&args.nominal);
        let same = |p: &PathBuf| {
            p == &given
                || matches!((p.canonicalize(), given.canonicalize()), (Ok(a), Ok(b)) if a == b)
        };
        match args.models.iter().position(same) {
            Some(i) => NominalChoice::Index(i),
            None => {
                return Err(InputError::new(format!(
                    "`{}` is not one of the model files given: {}",
                    args.nominal,
                    args.models
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
                .field("--nominal")
                .into())
            }
        }
    };
    let b = compute_bound(&models, choice)?;
    // The models' expected warnings (the brief form prints none of them in identify), once
    // for the campaign.
    let lists: Vec<&[String]> = model_warnings.iter().map(Vec::as_slice).collect();
    if let Some(line) = crate::cli::messages::models_summary(&lists) {
        ctx.note(&format!("bound: {line}"));
    }
    // Two-loop models (input r_<axis>, iterations ≥ 2) have no TF_u by design: `weights
    // --previous --first-loop-bound` takes it from the first loop's bound.
    let two_loop = input_names.iter().all(|i| i.starts_with("r_"));
    for w in &b.warnings {
        ctx.warn_unless_expected(
            w,
            two_loop && w.starts_with("no model has an actuator model TF_u"),
        );
    }
    let wire =
        BoundWire::from_bound(&b, choice == NominalChoice::Auto, Some(prov), b.warnings.clone());
    if let Some(svg) = &args.svg {
        let text = crate::plot::ident::bound_figure(&wire, "bound: nominal model and cover")?;
        out.text(svg, text);
    }
    out.json(&args.out, &wire)?;
    out.commit()
}
