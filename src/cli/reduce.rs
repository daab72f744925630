//! `xytable reduce SYS.json --order N -o out.json`: Schur balanced truncation of a
//! `statespace` artifact, keeping its unstable part exactly.
//!
//! The output has the input's kind (`statespace`), its input/output names, and a
//! `reduction` object with the Hankel singular values of the stable part, the error bound
//! `2 Σ` of the discarded ones, and the orders before and after.

use crate::cli::Context;
use crate::error::Result;
use crate::io::artifact::write_json_atomic;
use crate::io::statespace::{read_statespace, ReductionWire, StateSpaceWire};
use crate::reduce::balred_schur;
use std::path::PathBuf;

/// Arguments of `xytable reduce`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Reduce a system by Schur balanced truncation (unstable part kept exactly)",
    long_about = "Reduce a `statespace` artifact to --order states by Schur balanced truncation \
(balancing-free square-root method, cf. SLICOT AB09AD). Unstable poles are kept exactly and \
count towards the order; only the stable part is reduced, with ‖G − G_r‖∞ ≤ 2 Σ of its \
discarded Hankel singular values. The output keeps the input's kind and adds a `reduction` \
object {hankel_singular_values, error_bound, order_from, order}."
)]
pub struct ReduceArgs {
    /// The system to reduce: a `statespace` artifact (JSON).
    pub input: PathBuf,
    /// States of the reduced system, unstable ones included (1 ≤ N ≤ the system's states).
    #[arg(long, value_name = "N")]
    pub order: usize,
    /// Output file (written atomically).
    #[arg(short = 'o', long = "output", value_name = "OUT.json")]
    pub output: PathBuf,
}

/// Runs `xytable reduce`.
pub fn run(args: &ReduceArgs, ctx: &Context) -> Result<()> {
    let (sys, wire, bytes) = read_statespace(&args.input)?;
    let red =
        balred_schur(&sys, args.order).map_err(|e| crate::Error::from(e).in_file(&args.input))?;
    for w in &red.warnings {
        ctx.warn(w);
    }
    let mut provenance = ctx.provenance();
    provenance.add_input(&args.input, &bytes);
    let mut out = StateSpaceWire::from_statespace(&red.sys, Some(provenance), red.warnings.clone());
    out.inputs = wire.inputs.clone();
    out.outputs = wire.outputs.clone();
    out.reduction = Some(ReductionWire {
        hankel_singular_values: red.hankel_singular_values.clone(),
        error_bound: red.error_bound,
        order_from: red.order_from,
        order: red.order,
    });
    write_json_atomic(&args.output, &out)
}
