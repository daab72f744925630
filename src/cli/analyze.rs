//! `xytable analyze SYS.json [-o out.json]`: poles, stability, H∞ norm with its peak
//! frequency, H2 norm and Hankel singular values of the system of any artifact that holds
//! one (`io::lti_artifact`: a statespace, generalized plant, controller, design or model).
//!
//! Without `-o` the `analysis` JSON goes to stdout; with it, the file is written atomically.
//! An unstable system is analysed too: its norms are `null` and a warning says so.

use crate::error::{InputError, Result};
use crate::io::analysis::{to_json_text, AnalysisWire, ComplexList};
use crate::io::lti_artifact::read_lti;
use crate::io::outputs::{write_stdout, Outputs};
use crate::lti::gram::hankel_singular_values;
use crate::lti::norms::{h2_norm, hinf_norm};
use crate::lti::poles::poles;
use crate::lti::StateSpace;
use clap::Args;
use std::path::PathBuf;

/// Largest entry magnitude accepted: products of two entries (Gramians, Hamiltonians,
/// `BBᵀ`) must stay finite, and √(f64::MAX) ≈ 1.3e154.
const MAX_ENTRY: f64 = 1e150;

/// Arguments of `xytable analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The system: any artifact that holds one (statespace, generalized_plant, controller,
    /// design: its controller, model: its low-order model).
    #[arg(value_name = "SYS.json")]
    pub sys: PathBuf,
    /// Where to write the `analysis` JSON (default: print it to stdout).
    #[arg(short = 'o', long = "output", value_name = "OUT.json")]
    pub output: Option<PathBuf>,
}

/// Runs `analyze`: read → analyse → write (or print).
pub fn run(args: &AnalyzeArgs, ctx: &super::Context) -> Result<()> {
    let mut out = Outputs::new().input("SYS", &args.sys).output("-o", &args.output).check()?;
    let lti = read_lti(&args.sys)?;
    let (sys, bytes) = (lti.sys, lti.bytes);
    check_range(&sys).map_err(|e| e.in_file(&args.sys))?;
    // From PROGRESS_STATES states on (on a terminal), each stage is shown as it runs.
    let bar = if sys.nstates() >= crate::cli::PROGRESS_STATES {
        crate::cli::progress_bar(ctx, 4, "")
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.enable_steady_tick(std::time::Duration::from_millis(500));
    let stage = |name: &str| {
        bar.set_prefix(name.to_string());
        bar.inc(1);
    };
    stage("poles");
    let mut provenance = ctx.provenance();
    provenance.add_input(&args.sys, &bytes);
    let mut warnings = Vec::new();

    let mut poles = poles(&sys)?;
    let discrete = sys.time.is_discrete();
    let key = |l: &nalgebra::Complex<f64>| if discrete { l.norm() } else { l.re };
    poles.sort_by(|x, y| key(y).total_cmp(&key(x)).then(y.im.total_cmp(&x.im)));

    stage("H∞ norm");
    let (stable, hinf_norm, peak_frequency) = match hinf_norm(&sys) {
        Ok(h) => {
            let peak = if h.peak_rad_s.is_finite() {
                Some(h.peak_rad_s)
            } else {
                warnings.push(format!(
                    "peak_frequency is null: the supremum {} is σ_max(D), approached as ω → ∞",
                    h.value
                ));
                None
            };
            (true, Some(h.value), peak)
        }
        Err(e) if e.is_unstable() => {
            warnings.push(format!("hinf_norm is null: {e}"));
            (false, None, None)
        }
        Err(e) => return Err(e.into()),
    };
    stage("H2 norm");
    let h2_norm = match h2_norm(&sys) {
        Ok(Some(v)) => Some(v),
        Ok(None) => {
            warnings.push(
                "h2_norm is null: a continuous system with D ≠ 0 has an infinite H2 norm"
                    .to_string(),
            );
            None
        }
        Err(e) if e.is_unstable() => None,
        Err(e) => return Err(e.into()),
    };
    stage("Hankel s.v.");
    let hankel_singular_values = if stable { Some(hankel_singular_values(&sys)?) } else { None };
    bar.finish_and_clear();

    let wire = AnalysisWire {
        kind: "analysis".to_string(),
        schema_version: 1,
        input: args.sys.display().to_string(),
        input_kind: Some(lti.kind.clone()),
        system: Some(lti.what.to_string()),
        dt: sys.time.dt(),
        nstates: sys.nstates(),
        ninputs: sys.ninputs(),
        noutputs: sys.noutputs(),
        poles: ComplexList {
            re: poles.iter().map(|l| l.re).collect(),
            im: poles.iter().map(|l| l.im).collect(),
        },
        stable,
        hinf_norm,
        peak_frequency_rad_s: peak_frequency,
        peak_frequency,
        h2_norm,
        hankel_singular_values,
        provenance,
        warnings,
    };
    for w in &wire.warnings {
        ctx.warn(w);
    }
    let text = to_json_text(&wire)?;
    match &args.output {
        Some(path) => {
            out.text(path, text);
            out.commit()
        }
        None => write_stdout(text.as_bytes()),
    }
}

/// Refuses entries so large that squared quantities overflow (exit 2, naming the entry).
fn check_range(sys: &StateSpace) -> Result<(), InputError> {
    for (what, m) in [("A", &sys.a), ("B", &sys.b), ("C", &sys.c), ("D", &sys.d)] {
        for i in 0..m.nrows() {
            for j in 0..m.ncols() {
                let v = m[(i, j)];
                if v.abs() > MAX_ENTRY {
                    return Err(InputError::new(format!(
                        "{v:e} is beyond ±{MAX_ENTRY:e}, the range in which analyze's products \
                         of entries stay finite"
                    ))
                    .field(format!(".{what}[{i}][{j}]"))
                    .hint("rescale the system's states, inputs or outputs"));
                }
            }
        }
    }
    Ok(())
}
