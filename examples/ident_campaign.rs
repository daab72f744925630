//! The x identification campaign of Table 5.1 (22 experiments) on the simulator, identified
//! and bounded in process, with the acceptance figures of issue 4:
//!
//! - honesty: for each fixed-y experiment, the fraction of grid points below 60 rad/s where
//!   `|Ĝl − G_true| ≤ Δn + bias`, G_true the friction-free linearised first loop
//!   (`sim::linearize::first_loop_x`), with friction off and on in the plant;
//! - the fraction of grid points up to 20 rad/s where the low-order model is within Δn of the
//!   high-order one (`|Ĝn − Ĝl| ≤ Δn`);
//! - the validation-run (time- and sign-reversed signal) RMS simulation error over the
//!   estimation-run one;
//! - that the nominal cover contains every model plus its Δ at every grid point;
//! - wall time of identify (in process, without file reading) and of the bound.
//!
//! Usage: `cargo run --release --example ident_campaign [PLANT_JSON] [--friction off|on|both]
//! [--force-limit N] [--out-dir DIR]` (default: examples/xytable.json, both; `--force-limit`
//! replaces the x actuator's limit, e.g. 1e9 to see the campaign without saturation: the
//! `clips` column counts the samples at which the x force was clipped, `excl` the ARX
//! regression rows identify left out for it — its default, the applied force F_x given;
//! `--saturation none` fits all rows; `--actuator-excess`
//! identifies with the actuator's excess force F_x − F_pd_x as a second ARX input, as
//! `xytable identify --actuator-excess F_x` does). With `--out-dir`, the model
//! artifacts (`DIR/<friction>/<experiment>.json`) and the estimation CSVs are written too, for
//! timing `xytable identify` and `xytable bound` on real files.

use std::time::Instant;
use xytable::ident::bound::{compute_bound, BoundModel, NominalChoice};
use xytable::ident::{identify, IdentOptions, IoData};
use xytable::sim::experiment::{simulate, Experiment, Signal, SimOptions, YSetting};
use xytable::sim::Axis;

mod common;
use common::freqresp;

fn table51() -> Vec<(usize, YSetting)> {
    let fixed = [-0.25, -0.125, 0.0, 0.125, 0.25];
    let mut v = Vec::new();
    for s in 1..=7 {
        v.push((s, YSetting::Var));
        if [1, 4, 7].contains(&s) {
            v.extend(fixed.iter().map(|&y| (s, YSetting::Fixed(y))));
        }
    }
    v
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let plant_path =
        args.iter().find(|a| a.ends_with(".json")).cloned().unwrap_or_else(|| {
            concat!(env!("CARGO_MANIFEST_DIR"), "/examples/xytable.json").into()
        });
    let which = args
        .iter()
        .position(|a| a == "--friction")
        .and_then(|i| args.get(i + 1))
        .cloned()
        .unwrap_or_else(|| "both".into());
    let (mut plant0, _) = xytable::io::plant::read_plant(std::path::Path::new(&plant_path))
        .unwrap_or_else(|e| panic!("{e}"));
    if let Some(limit) = args
        .iter()
        .position(|a| a == "--force-limit")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse::<f64>().ok())
    {
        plant0.x.force_limit_n = limit;
    }
    let settings: Vec<bool> = match which.as_str() {
        "off" => vec![false],
        "on" => vec![true],
        _ => vec![false, true],
    };
    let with_excess = args.iter().any(|a| a == "--actuator-excess");
    // identify's default: the applied force F_x is given, and the ARX rows whose window
    // holds a saturated sample are left out; `--saturation none` fits all rows.
    let with_saturation = !args.windows(2).any(|w| w[0] == "--saturation" && w[1] == "none");
    let out_dir = args
        .iter()
        .position(|a| a == "--out-dir")
        .and_then(|i| args.get(i + 1))
        .map(std::path::PathBuf::from);
    let opts = IdentOptions {
        order: std::env::var("XYTABLE_ORDER").ok().and_then(|s| s.parse().ok()).unwrap_or(4),
        ..IdentOptions::default()
    };
    for friction in settings {
        let mut plant = plant0.clone();
        plant.friction = friction;
        println!("\n== friction {}", if friction { "on" } else { "off" });
        println!(
            "{:<22} {:>8} {:>8} {:>6} {:>6} {:>9} {:>9} {:>9} {:>8} {:>7} {:>6} {:>6}",
            "experiment",
            "honest<60",
            "asym<60",
            "clips",
            "excl",
            "low≤Δn<20",
            "rms_est",
            "rms_val",
            "val/est",
            "id_ms",
            "oe_it",
            "conv"
        );
        let mut models = Vec::new();
        let mut models_asym = Vec::new();
        let mut id_ms = Vec::new();
        for (i, (spring, y)) in table51().into_iter().enumerate() {
            let seed = 1000 + i as u64;
            let run = |signal: Signal| {
                let e = Experiment::with_spring(&plant, spring, Axis::X, y.clone(), signal, seed)
                    .expect("experiment");
                let r = simulate(&plant, &e, &[], &SimOptions::default()).expect("simulate");
                (e, r)
            };
            let (exp, est) = run(Signal::Ident);
            let (_, val) = run(Signal::IdentReversed);
            let data = |r: &xytable::sim::experiment::RunResult| IoData {
                dt: plant.sample_time_s,
                u: r.x.u.clone(),
                y: r.x.m.clone(),
                actuator: Some(r.x.f_pd.clone()),
                actuator_excess: with_excess
                    .then(|| r.x.f.iter().zip(&r.x.f_pd).map(|(a, b)| a - b).collect()),
                saturation_force: with_saturation.then(|| r.x.f.clone()),
                input_name: "u_x".into(),
                output_name: "x_m".into(),
            };
            let (de, dv) = (data(&est), data(&val));
            let dir = out_dir.as_ref().map(|d| d.join(if friction { "on" } else { "off" }));
            if let Some(dir) = &dir {
                std::fs::create_dir_all(dir).expect("out dir");
                let mut ts = xytable::io::timeseries::TimeSeries::with_names(
                    ["t", "u_x", "x_m", "F_pd_x", "F_x"].iter().map(|s| s.to_string()).collect(),
                );
                for k in 0..est.t.len() {
                    ts.push_row(&[est.t[k], est.x.u[k], est.x.m[k], est.x.f_pd[k], est.x.f[k]]);
                }
                ts.write(&dir.join(format!("{}.csv", exp.name()))).expect("csv");
            }
            let t0 = Instant::now();
            let m = identify(&de, Some(&dv), &opts).expect("identify");
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            id_ms.push(ms);
            if let Some(dir) = &dir {
                let meta = xytable::io::model::ModelMeta {
                    axis: Some("x".into()),
                    input: "u_x".into(),
                    output: "x_m".into(),
                    actuator_output: Some("F_pd_x".into()),
                    dt_data: plant.sample_time_s,
                    validation_file: None,
                    second_input: (!m.arx.c.is_empty()).then(|| "F_x - F_pd_x".to_string()),
                    saturation_column: with_saturation.then(|| "F_x".to_string()),
                };
                let w = xytable::io::model::ModelWire::from_identified(
                    &m,
                    &opts,
                    &meta,
                    None,
                    m.warnings.iter().map(ToString::to_string).collect(),
                );
                xytable::io::write_json_atomic(&dir.join(format!("{}.json", exp.name())), &w)
                    .expect("model");
            }
            let f = &m.freq;
            let coverage = |delta: &[f64]| match y {
                YSetting::Fixed(yv) => {
                    let g0 = xytable::sim::linearize::first_loop_x(&plant, exp.k_n_per_m, yv)
                        .expect("linearise");
                    let gt = freqresp(&g0, &f.omega_rad_s);
                    let idx: Vec<usize> =
                        (0..f.omega_rad_s.len()).filter(|&k| f.omega_rad_s[k] < 60.0).collect();
                    let ok = idx
                        .iter()
                        .filter(|&&k| (f.g_low[k] - gt[k]).norm() <= delta[k] + f.bias[k])
                        .count();
                    format!("{:.1}%", 100.0 * ok as f64 / idx.len() as f64)
                }
                _ => "-".into(),
            };
            let honest = coverage(&f.delta_n);
            let honest_asym = coverage(&f.delta_n_asymptotic);
            let idx20: Vec<usize> =
                (0..f.omega_rad_s.len()).filter(|&k| f.omega_rad_s[k] <= 20.0).collect();
            let within = idx20.iter().filter(|&&k| f.bias[k] <= f.delta_n[k]).count();
            let ve = m.validation.validation.expect("validation").rms;
            let ee = m.validation.estimation.rms;
            println!(
                "{:<22} {:>8} {:>8} {:>6} {:>6} {:>8.1}% {:>8.2}mm {:>8.2}mm {:>8.2} {:>7.1} {:>6} {:>6}",
                exp.name(),
                honest,
                honest_asym,
                est.clips[0],
                m.arx.rows_excluded,
                100.0 * within as f64 / idx20.len() as f64,
                ee * 1e3,
                ve * 1e3,
                ve / ee,
                ms,
                m.low.report.iterations,
                m.low.report.converged
            );
            models_asym.push(BoundModel {
                name: exp.name(),
                axis: Some("x".into()),
                dt: m.dt,
                omega_rad_s: f.omega_rad_s.clone(),
                g: f.g_low.clone(),
                delta_n: f.delta_n_asymptotic.clone(),
                bias: f.bias.clone(),
                phi_v: f.phi_v.clone(),
                actuator_gain: f.tf_u.as_ref().map(|t| t.iter().map(|c| c.norm()).collect()),
                low_order: m.low_sys.clone(),
                output: "x_m".into(),
                outputs: None,
            });
            models.push(BoundModel {
                name: exp.name(),
                axis: Some("x".into()),
                dt: m.dt,
                omega_rad_s: f.omega_rad_s.clone(),
                g: f.g_low.clone(),
                delta_n: f.delta_n.clone(),
                bias: f.bias.clone(),
                phi_v: f.phi_v.clone(),
                actuator_gain: f.tf_u.as_ref().map(|t| t.iter().map(|c| c.norm()).collect()),
                low_order: m.low_sys.clone(),
                output: "x_m".into(),
                outputs: None,
            });
        }
        let t0 = Instant::now();
        let b = compute_bound(&models, NominalChoice::Auto).expect("bound");
        let bound_ms = t0.elapsed().as_secs_f64() * 1e3;
        let ba = compute_bound(&models_asym, NominalChoice::Auto).expect("bound");
        let max20 = |b: &xytable::ident::bound::Bound| {
            (0..b.cover.len()).filter(|&k| b.omega_rad_s[k] < 20.0).fold((0.0f64, 0.0), |acc, k| {
                if b.cover[k] > acc.0 {
                    (b.cover[k], b.omega_rad_s[k])
                } else {
                    acc
                }
            })
        };
        let ratio20 = (0..b.cover.len())
            .filter(|&k| b.omega_rad_s[k] < 20.0)
            .map(|k| b.cover[k] / ba.cover[k])
            .fold((f64::INFINITY, 0.0f64), |acc, r| (acc.0.min(r), acc.1.max(r)));
        println!(
            "cover max over ω < 20 rad/s: covariance Δn {:.4} at {:.2} rad/s (nominal {}), asymptotic Δn {:.4} at {:.2} rad/s (nominal {}); pointwise ratio new/old over ω < 20: {:.3} … {:.3}",
            max20(&b).0, max20(&b).1, b.nominal_file, max20(&ba).0, max20(&ba).1, ba.nominal_file, ratio20.0, ratio20.1
        );
        let mut worst = f64::NEG_INFINITY;
        for m in &models {
            for k in 0..b.cover.len() {
                let need = (m.g[k] - b.nominal_response[k]).norm() + m.delta_n[k] + m.bias[k];
                worst = worst.max(need / b.cover[k]);
            }
        }
        let at = |w: f64| {
            let k = b.omega_rad_s.iter().position(|&x| x >= w).unwrap_or(b.omega_rad_s.len() - 1);
            (b.omega_rad_s[k], b.cover[k], b.cover_variance_only[k], &b.models[b.cover_set_by[k]])
        };
        println!(
            "nominal {} ; max over models and grid of (|Ĝi−Ĝnom|+Δi)/cover = {worst:.6} (≤ 1: contained)",
            b.nominal_file
        );
        for w in [1.0, 3.0, 10.0, 25.0, 60.0] {
            let (wk, c, cv, who) = at(w);
            println!("  cover at {wk:.2} rad/s: {c:.4} (variance only {cv:.4}), set by {who}");
        }
        let mean = id_ms.iter().sum::<f64>() / id_ms.len() as f64;
        let max = id_ms.iter().copied().fold(0.0, f64::max);
        println!("identify in process: mean {mean:.1} ms, max {max:.1} ms; bound over {} models: {bound_ms:.2} ms", models.len());
    }
}
