//! `xytable robustness`: Monte-Carlo robustness of fixed controllers over a family of
//! perturbed plants — per sample the test campaign on the nonlinear simulator with the
//! first loop alone and with the controllers, and the friction-free linearised two-loop
//! system over every spring and fixed y; the share that stays stable, the worst
//! improvement, the worst sample's parameters and a histogram figure. Shardable
//! (`--shard i/n`: sample k runs in shard k mod n, from its own random stream, so a sample
//! is the same whichever shard runs it) and mergeable (`--merge`), so that any batch engine
//! (make -j, GNU parallel, Slurm array jobs) spreads it over machines.

use crate::cli::evaluate::{linear_checks, load_controllers, summarise};
use crate::cli::Context;
use crate::error::{Error, InputError, Result};
use crate::eval::case::EvalOptions;
use crate::io::artifact::{
    parse_artifact_value, read_artifact, read_bytes, sha256_hex, Provenance,
};
use crate::io::campaign::read_campaign;
use crate::io::outputs::Outputs;
use crate::io::perturbations::{draw, perturbed_plant, read_perturbations};
use crate::io::plant::PLANT_VERSIONS;
use crate::io::robustness::{RobustSummaryWire, RobustnessWire, SampleWire};
use crate::sim::Axis;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `xytable robustness`.
#[derive(Debug, Args)]
pub struct RobustnessArgs {
    /// The nominal plant file (kind `plant`); the perturbations apply to its numbers.
    #[arg(long, value_name = "P.json", required_unless_present = "merge")]
    pub plant: Option<PathBuf>,
    /// The perturbations (kind `perturbations`): which numbers of the plant vary and how.
    #[arg(long, value_name = "S.json", required_unless_present = "merge")]
    pub perturbations: Option<PathBuf>,
    /// Number of samples in all (over every shard).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub samples: usize,
    /// Seed of the samples' random streams.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// The controllers (kind `controller`), at most one per axis, kept fixed.
    #[arg(long = "controller", value_name = "K.json")]
    pub controllers: Vec<PathBuf>,
    /// `friction` artifacts whose compensation law every sample's first loop runs, fixed
    /// (one per axis).
    #[arg(long, value_name = "FRICTION.json")]
    pub compensation: Vec<PathBuf>,
    /// The test campaign run on each sample.
    #[arg(long, value_name = "C.json", default_value = "examples/campaigns/test-grid.json")]
    pub campaign: PathBuf,
    /// This run's part: samples k with k mod n = i (0-based), e.g. `0/4`.
    #[arg(long, value_name = "i/n")]
    pub shard: Option<String>,
    /// Merge shard outputs (kind `robustness`) into one instead of running.
    #[arg(long, value_name = "ROBUST.json", num_args = 1.., conflicts_with_all = ["plant", "perturbations", "controllers", "compensation", "shard"])]
    pub merge: Vec<PathBuf>,
    /// Also write the histogram of the x improvement as SVG.
    #[arg(long, value_name = "SVG")]
    pub svg: Option<PathBuf>,
    /// The robustness artifact to write.
    #[arg(short = 'o', long = "output", value_name = "JSON")]
    pub output: PathBuf,
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || -> Error {
        InputError::new(format!("expected i/n with 0 ≤ i < n ≤ 1e6, found \"{s}\""))
            .field("--shard")
            .into()
    };
    let (a, b) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
    if n == 0 || i >= n || n > 1_000_000 {
        return Err(bad());
    }
    Ok((i, n))
}

fn summary_of(samples: &[SampleWire]) -> RobustSummaryWire {
    let n = samples.len();
    let stable = samples.iter().filter(|s| s.stable).count();
    let fl: Vec<&SampleWire> = samples.iter().filter(|s| s.first_loop_linear_stable).collect();
    let stable_fl = fl.iter().filter(|s| s.stable).count();
    let worst = samples
        .iter()
        .filter_map(|s| s.min_improvement.get("x sine").and_then(|v| v.as_f64()).map(|v| (v, s)))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    RobustSummaryWire {
        samples: n,
        stable_share: if n == 0 { 0.0 } else { stable as f64 / n as f64 },
        stable_share_first_loop_stable: if fl.is_empty() {
            0.0
        } else {
            stable_fl as f64 / fl.len() as f64
        },
        worst_x_sine_improvement: worst.map(|w| w.0),
        worst_sample: worst.map(|w| w.1.index),
        worst_values: worst.map(|w| w.1.values.clone()).unwrap_or_default(),
        unstable_samples: samples.iter().filter(|s| !s.stable).map(|s| s.index).collect(),
    }
}

/// Runs `xytable robustness`.
pub fn run(args: RobustnessArgs, ctx: &Context) -> Result<()> {
    let out = Outputs::new()
        .input("--plant", &args.plant)
        .input("--perturbations", &args.perturbations)
        .input("--controller", &args.controllers)
        .input("--compensation", &args.compensation)
        .input("--campaign", &args.campaign)
        .input("--merge", &args.merge)
        .output("-o", &args.output)
        .output("--svg", &args.svg)
        .check()?;
    let mut prov = ctx.provenance();
    if !args.merge.is_empty() {
        return merge(&args, ctx, prov, out);
    }
    let plant_path = args.plant.clone().expect("clap requires --plant");
    let spec_path = args.perturbations.clone().expect("clap requires --perturbations");
    if args.samples == 0 || args.samples > 10_000_000 {
        return Err(InputError::new(format!("expected 1 … 1e7 samples, found {}", args.samples))
            .field("--samples")
            .into());
    }
    let (shard, shards) = match &args.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let plant_bytes = read_bytes(&plant_path)?;
    let base = parse_artifact_value(&plant_bytes, "plant", PLANT_VERSIONS)
        .map_err(|e| Error::from(e.in_file(&plant_path)))?;
    let (mut nominal, _) = crate::io::plant::read_plant(&plant_path)?;
    prov.add_input(&plant_path, &plant_bytes);
    let (params, spec_bytes) = read_perturbations(&spec_path, &base)?;
    prov.add_input(&spec_path, &spec_bytes);
    let campaign = read_campaign(&args.campaign, &nominal)?;
    prov.inputs.extend(campaign.inputs.iter().cloned());
    let controllers = load_controllers(&args.controllers, &nominal, &mut prov)?;
    // Every sample runs the first loops the controllers were designed around.
    let designed: Vec<_> = controllers.iter().filter_map(|c| c.designed.clone()).collect();
    let first_loop_warnings = crate::io::controller::apply_first_loops(&mut nominal, &designed)?;
    for w in &first_loop_warnings {
        ctx.warn(w);
    }
    let mut laws = Vec::new();
    for p in &args.compensation {
        let (w, bytes) = crate::io::friction::read_friction(p)?;
        prov.add_input(p, &bytes);
        laws.push(w.compensation_law().map_err(|e| Error::from(e.in_file(p)))?);
    }
    prov.seed = Some(args.seed);
    let setup = sha256_hex(
        prov.inputs.iter().map(|f| f.sha256.as_str()).collect::<Vec<_>>().join(",").as_bytes(),
    );
    let loops: Vec<(Axis, crate::control::SecondLoop)> =
        controllers.iter().map(|c| (c.axis, c.second_loop.clone())).collect();
    let opts = EvalOptions::default();
    let mine: Vec<usize> = (shard..args.samples).step_by(shards).collect();
    let bar = crate::cli::progress_bar(ctx, mine.len() as u64, "robustness");
    let ys = [-0.25, -0.125, 0.0, 0.125, 0.25];
    let threads = crate::sim::campaign::default_threads(mine.len());
    let samples = crate::sim::campaign::run_parallel(
        mine.len(),
        threads,
        |j| {
            let index = mine[j];
            let values = draw(&params, args.seed, index);
            let named: serde_json::Map<String, serde_json::Value> =
                params.iter().map(|p| p.name.clone()).zip(values.iter().cloned()).collect();
            let mut s = SampleWire {
                index,
                values: named,
                stable: false,
                unstable_runs: 0,
                first_loop_unstable_runs: 0,
                linear_failures: 0,
                min_damping: f64::NAN,
                first_loop_linear_stable: false,
                min_improvement: serde_json::Map::new(),
                error: None,
            };
            let plant = match perturbed_plant(&base, &params, &values) {
                Ok(mut p) => {
                    for (axis, law) in &laws {
                        match axis {
                            Axis::X => p.first_loop.x.compensation = law.clone(),
                            Axis::Y => p.first_loop.y.compensation = law.clone(),
                        }
                    }
                    if let Err(e) = crate::io::controller::apply_first_loops(&mut p, &designed) {
                        s.error = Some(e.to_string());
                        return s;
                    }
                    p
                }
                Err(e) => {
                    s.error = Some(e.to_string());
                    return s;
                }
            };
            // One thread per sample: the campaign runs inside it sequentially.
            let mut cases = Vec::new();
            for e in &campaign.experiments {
                match crate::eval::case::evaluate_case(&plant, e, &loops, &opts) {
                    Ok((c, _)) => cases.push(c),
                    Err(e) => {
                        s.error = Some(e.to_string());
                        return s;
                    }
                }
            }
            s.unstable_runs = cases
                .iter()
                .filter(|c| c.two_loop.as_ref().is_some_and(|l| !l.is_stable()))
                .count();
            s.first_loop_unstable_runs = cases.iter().filter(|c| !c.first_loop.is_stable()).count();
            match linear_checks(&plant, &controllers, &ys, &[]) {
                Ok(lin) => {
                    s.linear_failures = lin
                        .iter()
                        .filter(|l| l.two_loop.as_ref().is_some_and(|f| !f.stable))
                        .count();
                    s.first_loop_linear_stable = lin.iter().all(|l| l.first_loop.stable);
                    s.min_damping = lin
                        .iter()
                        .filter_map(|l| l.two_loop_damping.map(|d| d.zeta))
                        .fold(f64::INFINITY, f64::min);
                }
                Err(e) => s.error = Some(e.to_string()),
            }
            for a in summarise(&cases) {
                for sig in a.signals {
                    if sig.min_improvement.is_finite() {
                        s.min_improvement.insert(
                            format!("{} {}", a.axis, sig.signal),
                            serde_json::json!(sig.min_improvement),
                        );
                    }
                }
            }
            s.stable = s.error.is_none() && s.unstable_runs == 0 && s.linear_failures == 0;
            s
        },
        || bar.inc(1),
    );
    bar.finish_and_clear();
    let summary = summary_of(&samples);
    let wire = RobustnessWire {
        kind: "robustness".into(),
        schema_version: 1,
        samples_total: args.samples,
        seed: args.seed,
        shards: vec![format!("{shard}/{shards}")],
        setup_sha256: setup,
        summary,
        samples,
        provenance: Some(prov),
        warnings: first_loop_warnings,
    };
    write(&args, out, &wire)
}

fn write(args: &RobustnessArgs, mut out: Outputs, wire: &RobustnessWire) -> Result<()> {
    if let Some(svg) = &args.svg {
        out.text(svg, crate::plot::robustness::histogram_svg(&wire.samples));
    }
    out.json(&args.output, wire)?;
    out.commit()
}

fn merge(args: &RobustnessArgs, _ctx: &Context, mut prov: Provenance, out: Outputs) -> Result<()> {
    let mut parts: Vec<RobustnessWire> = Vec::new();
    for p in &args.merge {
        let (w, bytes): (RobustnessWire, _) = read_artifact(p, "robustness", &[1])?;
        prov.add_input(p, &bytes);
        if let Some(first) = parts.first() {
            for (field, same) in [
                (".setup_sha256", w.setup_sha256 == first.setup_sha256),
                (".seed", w.seed == first.seed),
                (".samples_total", w.samples_total == first.samples_total),
            ] {
                if !same {
                    return Err(InputError::new(format!(
                        "differs from {}'s: shards of another set-up",
                        args.merge[0].display()
                    ))
                    .field(field)
                    .in_file(p)
                    .into());
                }
            }
        }
        parts.push(w);
    }
    let first = &parts[0];
    let mut samples: Vec<SampleWire> = parts.iter().flat_map(|w| w.samples.clone()).collect();
    samples.sort_by_key(|s| s.index);
    let before = samples.len();
    samples.dedup_by_key(|s| s.index);
    // The shards' own warnings (the first loops the controllers set), once each.
    let mut warnings: Vec<String> = Vec::new();
    for w in parts.iter().flat_map(|w| &w.warnings) {
        if !warnings.contains(w) {
            warnings.push(w.clone());
        }
    }
    if samples.len() != before {
        warnings.push(format!("{} samples were in more than one shard", before - samples.len()));
    }
    if samples.len() != first.samples_total {
        warnings.push(format!(
            "{} of {} samples are present (shards missing)",
            samples.len(),
            first.samples_total
        ));
    }
    let wire = RobustnessWire {
        kind: "robustness".into(),
        schema_version: 1,
        samples_total: first.samples_total,
        seed: first.seed,
        shards: parts.iter().flat_map(|w| w.shards.clone()).collect(),
        setup_sha256: first.setup_sha256.clone(),
        summary: summary_of(&samples),
        samples,
        provenance: Some(prov),
        warnings,
    };
    write(args, out, &wire)
}
