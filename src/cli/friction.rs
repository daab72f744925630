//! `xytable friction`: first-loop runs of one axis → `friction.json` (the Coulomb level, the
//! position ripple and its period, viscous friction, each with 1σ, and the first-loop
//! compensation chosen from them).

use crate::cli::Context;
use crate::error::{Error, InputError, Result};
use crate::ident::friction::{
    estimate_friction_fitting_window, FrictionError, FrictionEstimate, FrictionOptions,
    FrictionRecord, SHORTER_WINDOWS_S,
};
use crate::io::friction::{CompensationWire, FrictionMethodWire, FrictionRecordWire, FrictionWire};
use crate::io::outputs::Outputs;
use crate::io::timeseries::TimeSeries;
use crate::sim::Axis;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `xytable friction`.
#[derive(Debug, Args)]
pub struct FrictionArgs {
    /// First-loop runs (CSV with a uniform `t` column, the applied force and the measured
    /// position) in which the axis travels in both directions, e.g. the identification runs
    /// (`simulate --signal legs` and `legs-reversed`: legs of one direction at several
    /// speeds).
    #[arg(required = true, value_name = "RUN.csv")]
    pub runs: Vec<PathBuf>,
    /// The axis: its default columns are F_<axis> and <axis>_m.
    #[arg(long, value_parser = ["x", "y"])]
    pub axis: String,
    /// The applied-force column (N) [default: F_<axis>].
    #[arg(long, value_name = "COLUMN")]
    pub force_column: Option<String>,
    /// The measured-position column (m) [default: <axis>_m].
    #[arg(long, value_name = "COLUMN")]
    pub position_column: Option<String>,
    /// The camera's latency in samples (the position column lags the force by it), or
    /// `auto`: the latency of 0 … 4 with the smallest residual.
    #[arg(long, default_value = "auto", value_name = "N|auto")]
    pub latency_samples: String,
    /// Take the latency from another axis' friction estimate (FRICTION.json's
    /// `latency_samples`) instead: one camera sees both axes, and where this axis' first
    /// loop leaves the latency unsure (a y loop blending in its motor encoder fits 2
    /// samples best; with 1 its Coulomb level is the truth's to 0.03 %, measured), the
    /// other's records fix it.
    #[arg(long, value_name = "FRICTION.json", conflicts_with = "latency_samples")]
    pub latency_from: Option<PathBuf>,
    /// Length of the Hann kernel that smooths the force balance (s). It must be long
    /// enough that the flexible modes (torsion, belts) fall beyond its main lobe 4π/window
    /// (0.8 s: 15.7 rad/s) and short enough to fit inside the legs of one direction.
    /// [default: 0.8, and where the legs of one direction are too short for it (a first
    /// loop that rings), 0.6 then 0.4, with a warning; a window given is used alone]
    #[arg(long, value_name = "S")]
    pub window: Option<f64>,
    /// Velocity below which a sample counts as at rest or reversing (m/s): left out.
    #[arg(long, default_value_t = 0.03, value_name = "M/S")]
    pub v_min: f64,
    /// The share of the estimated level the first loop compensates. All of it makes the
    /// first loop hunt at rest wherever the estimate is high or the friction drifts down;
    /// the default 0.9 was chosen by measurement (README, "Friction").
    #[arg(long, default_value_t = 0.9, value_name = "FRACTION")]
    pub compensate: f64,
    /// The compensation ramps linearly to 0 below this measured velocity (m/s), instead of
    /// switching in fully at the first camera quantum of motion (which feeds a hunting
    /// limit cycle at rest with a soft shaft); 0: `sign(v_m)`, the thesis' law.
    #[arg(long, default_value_t = 0.05, value_name = "M/S")]
    pub ramp: f64,
    /// The friction artifact to write.
    #[arg(short = 'o', long = "output", value_name = "JSON")]
    pub output: PathBuf,
}

/// The ripple is compensated only when the estimate determines it: an amplitude above 3σ,
/// below 0.5 (a friction whose level varies by more than ±50 % along the travel is taken as
/// a failed fit), and a period inside the scanned range.
fn ripple_determined(e: &FrictionEstimate) -> bool {
    let r = e.ripple;
    r.value.is_finite()
        && r.sigma.is_finite()
        && r.value > 3.0 * r.sigma
        && r.value < 0.5
        && e.ripple_period_m.value < 0.5 * e.span_m
}

/// Runs `xytable friction`.
pub fn run(args: FrictionArgs, ctx: &Context) -> Result<()> {
    let mut out = Outputs::new()
        .input("RUN", &args.runs)
        .input("--latency-from", &args.latency_from)
        .output("-o", &args.output)
        .check()?;
    let axis = Axis::from_label(&args.axis).expect("clap checks the axis");
    let f_col = args.force_column.clone().unwrap_or_else(|| format!("F_{}", axis.label()));
    let p_col = args.position_column.clone().unwrap_or_else(|| format!("{}_m", axis.label()));
    let latency = match args.latency_samples.as_str() {
        "auto" => None,
        s => Some(s.parse::<usize>().ok().filter(|&l| l <= 1000).ok_or_else(|| {
            InputError::new(format!("expected a number of samples 0 … 1000 or auto, found \"{s}\""))
                .field("--latency-samples")
        })?),
    };
    let window_s = args.window.unwrap_or(FrictionOptions::default().window_s);
    for (name, v, lo, hi) in [
        ("--window", window_s, 0.02, 10.0),
        ("--v-min", args.v_min, 1e-9, 100.0),
        ("--compensate", args.compensate, 0.0, 1.5),
        ("--ramp", args.ramp, 0.0, 100.0),
    ] {
        if !(v.is_finite() && v >= lo && v <= hi) {
            return Err(InputError::new(format!("expected a value in [{lo}, {hi}], found {v}"))
                .field(name)
                .into());
        }
    }
    let mut prov = ctx.provenance();
    let latency = match &args.latency_from {
        Some(p) => {
            let (w, bytes) = crate::io::friction::read_friction(p)?;
            prov.add_input(p, &bytes);
            Some(w.latency_samples)
        }
        None => latency,
    };
    let mut records = Vec::new();
    let mut record_wires = Vec::new();
    for p in &args.runs {
        let (ts, bytes) = TimeSeries::read(p)?;
        prov.add_input(p, &bytes);
        let in_file = |e: InputError| Error::from(e.in_file(p));
        let dt = ts.uniform_dt().map_err(in_file)?;
        let force = ts.column(&f_col).map_err(in_file)?.to_vec();
        let position = ts.column(&p_col).map_err(in_file)?.to_vec();
        record_wires
            .push(FrictionRecordWire { file: p.display().to_string(), samples: force.len() });
        records.push(FrictionRecord { dt, force, position, name: p.display().to_string() });
    }
    let opts =
        FrictionOptions { latency, window_s, v_min: args.v_min, ..FrictionOptions::default() };
    let shorter: &[f64] = if args.window.is_some() { &[] } else { &SHORTER_WINDOWS_S };
    let estimated = estimate_friction_fitting_window(&records, &opts, shorter);
    let (e, window) = estimated.map_err(|e| match e {
        // Errors about the records together name them all (the per-record ones name theirs).
        FrictionError::NotMoving { .. } | FrictionError::NotInformative { .. } => {
            let names: Vec<String> = args.runs.iter().map(|p| p.display().to_string()).collect();
            let ie = InputError::new(format!("{}: {e}", names.join(", ")));
            // The library names the threshold and the window; the command line their flags.
            Error::from(match e {
                FrictionError::NotMoving { .. } => ie.hint("--v-min and --window set them"),
                _ => ie,
            })
        }
        other => Error::from(other),
    })?;
    let mut warnings = Vec::new();
    if window < opts.window_s {
        warnings.push(format!(
            "the legs of one direction are too short for the {} s kernel (the first loop rings, or the legs are brief): estimated with a {window} s kernel, whose main lobe 4π/window = {:.1} rad/s lets the flexible modes below it into the balance",
            opts.window_s,
            4.0 * std::f64::consts::PI / window
        ));
    }
    let determined = ripple_determined(&e);
    if !determined {
        warnings.push(format!(
            "the position ripple is not determined by these records (amplitude {:.3} ± {:.3}, period {:.4} m over a travel of {:.3} m): the compensation leaves it out; slow legs of one direction over the travel determine it",
            e.ripple.value, e.ripple.sigma, e.ripple_period_m.value, e.span_m
        ));
    }
    if e.latency_estimated && e.latency_samples != 1 {
        warnings.push(format!(
            "the latency that fits best is {} samples (a camera frame is usually 1): check the sensor, or give --latency-samples",
            e.latency_samples
        ));
    }
    for w in &warnings {
        ctx.warn(w);
    }
    let compensation = CompensationWire {
        fraction: args.compensate,
        level_n: args.compensate * e.coulomb_n.value.max(0.0),
        ripple: if determined { e.ripple.value } else { 0.0 },
        period_m: e.ripple_period_m.value,
        phase_rad: if determined { e.ripple_phase_rad.value } else { 0.0 },
        ramp_m_per_s: args.ramp,
    };
    let method = FrictionMethodWire {
        description: "least squares on the rigid-body balance F = M a + c v + W(x) sign(v) + f0, W(x) = W (1 + ripple sin(2 pi x / P + phase)), smoothed by a Hann kernel over moving samples of one direction, with quasi-static flexibility columns; P by a log scan and golden section; Newey-West standard deviations (ident::friction)".into(),
        window_s: window,
        v_min_m_per_s: args.v_min,
        period_min_m: opts.period_min_m,
        flexibility: opts.flexibility,
    };
    let wire = FrictionWire::from_estimate(
        axis,
        &e,
        method,
        compensation,
        record_wires,
        Some(prov),
        warnings,
    );
    out.json(&args.output, &wire)?;
    out.commit()
}
