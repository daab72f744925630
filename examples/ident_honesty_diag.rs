//! Diagnostic of issue 4's honesty figure for one fixed-y x experiment: per grid frequency
//! below 60 rad/s, the high-order model's error against the friction-free linearisation
//! `|Ĝn − G_true|`, the two 3σ bounds (from the ARX covariance, used; Zhu's asymptotic one),
//! the low-order error, the bias, Φu and |G_true|; then how many samples the x force was
//! clipped at the actuator limit, and the simulator's output against a linear simulation of
//! G_true on the same input (how far the data are from the linear theory).
//!
//! Usage: `cargo run --release --example ident_honesty_diag -- SPRING Y [on|off] [SEED]`
//! (SPRING 1–7 as in Table 5.1; SEED as ident_campaign uses, 1000 + the experiment's index).
//! Environment: `FLIM=<N>` replaces the x force limit (e.g. 1e9: no saturation),
//! `QUANT=0` switches the camera's quantisation off, `NOISE=1` its white noise on, `SWAP=1`
//! exchanges the estimation and validation runs. At the end, the high-order model's own
//! coverage `|Ĝn − G_true| ≤ Δn` below 60 rad/s, for identify's ARX u → x_m and for an ARX
//! with the actuator's excess force d = F_x − F_pd_x (saturation, friction compensation) as
//! a second, measured input (a prototype of a saturation-aware identification).

use nalgebra::{Complex, DVector};
use xytable::ident::{identify, IdentOptions, IoData};
use xytable::sim::experiment::{simulate, Experiment, Signal, SimOptions, YSetting};
use xytable::sim::Axis;

mod common;
use common::freqresp;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let spring: usize = args.first().and_then(|s| s.parse().ok()).expect("SPRING 1–7");
    let yv: f64 = args.get(1).and_then(|s| s.parse().ok()).expect("Y in m");
    let friction = args.get(2).is_some_and(|s| s == "on");
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/xytable.json");
    let (mut plant, _) = xytable::io::plant::read_plant(std::path::Path::new(path)).expect("plant");
    plant.friction = friction;
    if let Some(v) = std::env::var("FLIM").ok().and_then(|s| s.parse().ok()) {
        plant.x.force_limit_n = v;
    }
    if std::env::var("QUANT").as_deref() == Ok("0") {
        plant.sensor.quantise = false;
    }
    if std::env::var("NOISE").as_deref() == Ok("1") {
        plant.sensor.noise = true;
    }
    let opts = IdentOptions { order: 6, ..IdentOptions::default() };
    let run = |signal| {
        let e = Experiment::with_spring(&plant, spring, Axis::X, YSetting::Fixed(yv), signal, seed)
            .expect("experiment");
        let r = simulate(&plant, &e, &[], &SimOptions::default()).expect("simulate");
        (e, r)
    };
    // SWAP=1: the reversed run as the estimation run and the ident run as the validation run.
    let swap = std::env::var("SWAP").as_deref() == Ok("1");
    let (sig_est, sig_val) = if swap {
        (Signal::IdentReversed, Signal::Ident)
    } else {
        (Signal::Ident, Signal::IdentReversed)
    };
    let (e, est) = run(sig_est);
    let (_, val) = run(sig_val);
    let io = |r: &xytable::sim::experiment::RunResult| IoData {
        dt: plant.sample_time_s,
        u: r.x.u.clone(),
        y: r.x.m.clone(),
        actuator: None,
        actuator_excess: None,
        saturation_force: None,
        input_name: "u_x".into(),
        output_name: "x_m".into(),
    };
    let (data, vdata) = (io(&est), io(&val));
    let m = identify(&data, Some(&vdata), &opts).expect("identify");
    println!(
        "simulation error of the low-order model: estimation {:.3e} m, validation {:.3e} m (validation run clipped in {} samples)",
        m.validation.estimation.rms,
        m.validation.validation.map_or(f64::NAN, |v| v.rms),
        val.clips[0]
    );
    let f = &m.freq;
    let g0 = xytable::sim::linearize::first_loop_x(&plant, e.k_n_per_m, yv).expect("linearise");
    let gt = freqresp(&g0, &f.omega_rad_s);
    println!("{}: x force clipped in {} samples", e.name(), est.clips[0]);
    // The linear simulation of G_true on the recorded input, from rest.
    let mut x = DVector::<f64>::zeros(g0.nstates());
    let (mut se, mut sy) = (0.0, 0.0);
    for (u, y) in data.u.iter().zip(&data.y) {
        let ylin = (&g0.c * &x)[(0, 0)] + g0.d[(0, 0)] * u;
        se += (y - data.y[0] - ylin).powi(2);
        sy += ylin * ylin;
        x = &g0.a * &x + &g0.b * *u;
    }
    let n = data.u.len() as f64;
    println!(
        "simulator vs linear G_true on the same input: RMS difference {:.3e} m, RMS output {:.3e} m",
        (se / n).sqrt(),
        (sy / n).sqrt()
    );
    println!(
        "{:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "ω", "|Ĝn−G|", "Δn cov", "Δn asym", "|Ĝl−G|", "bias", "Φu", "|G|"
    );
    let (mut total, mut ok, mut ok_asym) = (0, 0, 0);
    for (k, &w) in f.omega_rad_s.iter().enumerate().filter(|(_, w)| **w < 60.0) {
        let el = (f.g_low[k] - gt[k]).norm();
        let inside = el <= f.delta_n[k] + f.bias[k];
        let inside_asym = el <= f.delta_n_asymptotic[k] + f.bias[k];
        total += 1;
        ok += inside as usize;
        ok_asym += inside_asym as usize;
        println!(
            "{w:8.3} {:10.3e} {:10.3e} {:10.3e} {el:10.3e} {:10.3e} {:10.3e} {:10.3e} {}{}",
            (f.g_high[k] - gt[k]).norm(),
            f.delta_n[k],
            f.delta_n_asymptotic[k],
            f.bias[k],
            f.phi_u[k],
            gt[k].norm(),
            if inside { "" } else { " outside" },
            if inside_asym { "" } else { " outside(asym)" }
        );
    }
    println!(
        "honesty below 60 rad/s: covariance Δn {:.1} %, asymptotic Δn {:.1} %",
        100.0 * ok as f64 / total as f64,
        100.0 * ok_asym as f64 / total as f64
    );

    // identify with the actuator's excess force d = F_x − F_pd_x as a second ARX input.
    let excess = |r: &xytable::sim::experiment::RunResult| -> Vec<f64> {
        r.x.f.iter().zip(&r.x.f_pd).map(|(a, b)| a - b).collect()
    };
    let (mut data2, mut vdata2) = (data.clone(), vdata.clone());
    data2.actuator_excess = Some(excess(&est));
    vdata2.actuator_excess = Some(excess(&val));
    let m2 = identify(&data2, Some(&vdata2), &opts).expect("identify with the excess force");
    let f2 = &m2.freq;
    let cover = |g: &[Complex<f64>], delta: &[f64], bias: Option<&[f64]>| {
        let idx: Vec<usize> = (0..g.len()).filter(|&k| f.omega_rad_s[k] < 60.0).collect();
        let ok = idx
            .iter()
            .filter(|&&k| (g[k] - gt[k]).norm() <= delta[k] + bias.map_or(0.0, |b| b[k]))
            .count();
        100.0 * ok as f64 / idx.len() as f64
    };
    println!(
        "high-order coverage |Ĝn − G| ≤ Δn below 60 rad/s: ARX u → x_m {:.1} %, with the excess force as second input {:.1} %",
        cover(&f.g_high, &f.delta_n, None),
        cover(&f2.g_high, &f2.delta_n, None)
    );
    println!(
        "honesty |Ĝl − G| ≤ Δn + bias below 60 rad/s with the excess force as second input: {:.1} % (regressor condition {:.2e}; simulation error estimation {:.3e} m, validation {:.3e} m)",
        cover(&f2.g_low, &f2.delta_n, Some(&f2.bias)),
        m2.arx.cond,
        m2.validation.estimation.rms,
        m2.validation.validation.map_or(f64::NAN, |v| v.rms)
    );
}
