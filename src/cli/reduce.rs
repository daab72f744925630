//! `xytable reduce SYS.json --order N -o out.json`: Schur balanced truncation of a
//! `statespace` or `controller` artifact, keeping its unstable part exactly.
//!
//! The output has the input's kind (`statespace` with its input/output names, or
//! `controller` with its axis, γ and iteration), and a `reduction` object with the Hankel singular values of the stable part, the error bound
//! `2 Σ` of the discarded ones, and the orders before and after.

use crate::cli::Context;
use crate::error::Result;
use crate::io::artifact::{read_bytes, write_json_atomic};
use crate::io::controller::{self, read_controller, write_controller, Controller, ControllerWire};
use crate::io::statespace::{read_statespace, ReductionWire, StateSpaceWire};
use crate::lti::StateSpace;
use crate::reduce::{balred_schur, Reduction};
use std::path::{Path, PathBuf};

/// Arguments of `xytable reduce`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Reduce a system by Schur balanced truncation (unstable part kept exactly)",
    long_about = "Reduce a `statespace` artifact to --order states by Schur balanced truncation \
(balancing-free square-root method, cf. SLICOT AB09AD); a `controller` artifact is reduced \
the same way and keeps its axis, γ and iteration. Unstable poles are kept exactly and \
count towards the order; only the stable part is reduced, with ‖G − G_r‖∞ ≤ 2 Σ of its \
discarded Hankel singular values. The output keeps the input's kind and adds a `reduction` \
object {hankel_singular_values, error_bound, order_from, order}."
)]
pub struct ReduceArgs {
    /// The system to reduce: a `statespace` or `controller` artifact (JSON).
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
    if input_kind(&args.input)?.as_deref() == Some("controller") {
        return run_controller(args, ctx);
    }
    let (sys, wire, bytes) = read_statespace(&args.input)?;
    let red = reduce(&sys, args, ctx)?;
    let mut out = StateSpaceWire::from_statespace(
        &red.sys,
        Some(provenance(args, ctx, &bytes)),
        red.warnings.clone(),
    );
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

fn run_controller(args: &ReduceArgs, ctx: &Context) -> Result<()> {
    let (k, _wire, bytes) = read_controller(&args.input)?;
    let red = reduce(&k.sys, args, ctx)?;
    let reduced = Controller { sys: red.sys.clone(), ..k };
    let reduction = controller::ReductionWire {
        hankel_singular_values: red.hankel_singular_values.clone(),
        error_bound: red.error_bound,
        order_from: red.order_from,
        order: red.order,
    };
    let out = ControllerWire::from_controller(
        &reduced,
        Some(reduction),
        Some(provenance(args, ctx, &bytes)),
        red.warnings.clone(),
    );
    write_controller(&args.output, &out)
}

/// The `kind` of the input artifact, when it is a JSON object with a string `kind` (the
/// strict reader then reports everything else).
fn input_kind(path: &Path) -> Result<Option<String>> {
    let bytes = read_bytes(path)?;
    let value: Option<serde_json::Value> = serde_json::from_slice(&bytes).ok();
    Ok(value.and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_string)))
}

fn reduce(sys: &StateSpace, args: &ReduceArgs, ctx: &Context) -> Result<Reduction> {
    let red =
        balred_schur(sys, args.order).map_err(|e| crate::Error::from(e).in_file(&args.input))?;
    for w in &red.warnings {
        ctx.warn(w);
    }
    Ok(red)
}

fn provenance(args: &ReduceArgs, ctx: &Context, bytes: &[u8]) -> crate::io::Provenance {
    let mut provenance = ctx.provenance();
    provenance.add_input(&args.input, bytes);
    provenance
}
