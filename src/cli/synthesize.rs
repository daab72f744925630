//! `xytable synthesize`: H∞ design by γ-iteration. The generic path reads a
//! `generalized_plant` (`--generalized-plant P.json`); the XY flow (`--bound`, `--weights`)
//! joins the same argument group. Writes a `design` artifact.

use crate::cli::Context;
use crate::error::Result;
use crate::io::artifact::write_json_atomic;
use crate::io::design::DesignWire;
use crate::io::statespace::read_generalized_plant;
use crate::synth::hinf::{hinfsyn, HinfOptions};
use clap::ArgGroup;
use std::path::PathBuf;

/// Arguments of `xytable synthesize`. Exactly one plant source is given (the `source` group).
#[derive(Debug, clap::Args)]
#[command(group(ArgGroup::new("source").required(true).multiple(false).args(["generalized_plant"])))]
pub struct Args {
    /// A generalized plant (kind `generalized_plant`, continuous or discrete, any size; the
    /// last `nmeas` outputs are measured, the last `ncon` inputs controlled, u = K y).
    #[arg(long, value_name = "P.json")]
    pub generalized_plant: Option<PathBuf>,
    /// Relative width of the final γ bracket, (γ_hi − γ_lo)/γ_hi.
    #[arg(long, value_name = "TOL", default_value_t = 1e-4)]
    pub gamma_tol: f64,
    /// The largest γ to try: if no controller achieves it, exit 1 with the failing condition.
    #[arg(long, value_name = "G")]
    pub gamma_max: Option<f64>,
    /// The delivered controller is the central one at (1 + MARGIN)·γ_opt (at γ_opt itself it
    /// is nearly singular).
    #[arg(long, value_name = "MARGIN", default_value_t = 0.05)]
    pub suboptimal_margin: f64,
    /// The design artifact to write (kind `design`).
    #[arg(short = 'o', long, value_name = "design.json")]
    pub output: PathBuf,
}

/// Runs `synthesize`: read → `hinfsyn` → write.
pub fn run(args: Args, ctx: &Context) -> Result<()> {
    let opts = HinfOptions {
        gamma_tol_rel: args.gamma_tol,
        gamma_max: args.gamma_max,
        suboptimal_margin: args.suboptimal_margin,
        ..HinfOptions::default()
    };
    let mut provenance = ctx.provenance();
    let Some(path) = args.generalized_plant.as_deref() else {
        unreachable!("clap requires one member of the `source` group");
    };
    let (plant, wire, bytes) = read_generalized_plant(path)?;
    provenance.add_input(path, &bytes);
    let design = hinfsyn(&plant, &opts).map_err(|e| crate::Error::from(e).in_file(path))?;
    for w in &design.warnings {
        ctx.warn(w);
    }
    let mut out = DesignWire::from_design(&design, &opts, None, Some(provenance));
    out.controller.inputs = wire.outputs.as_ref().map(|o| o[o.len() - plant.nmeas..].to_vec());
    out.controller.outputs = wire.inputs.as_ref().map(|i| i[i.len() - plant.ncon..].to_vec());
    write_json_atomic(&args.output, &out)
}
