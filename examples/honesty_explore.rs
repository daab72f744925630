//! Exploration: honesty of the identified x models with friction on, for several
//! identification experiments and first-loop compensations.
//!
//! Usage: cargo run --release --example honesty_explore -- [--signal default|uni]
//!   [--v0 0.2] [--exc 0.3] [--comp 30] [--ripple 0] [--exclude-below V] [--order 6]

use xytable::ident::{identify, IdentOptions, IoData};
use xytable::sim::experiment::{simulate, Experiment, Signal, SimOptions, YSetting};
use xytable::sim::plant::FrictionCompensation;
use xytable::sim::{signals, Axis};

mod common;
use common::freqresp;

fn arg(args: &[String], name: &str, default: f64) -> f64 {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sig = args
        .iter()
        .position(|a| a == "--signal")
        .and_then(|i| args.get(i + 1))
        .cloned()
        .unwrap_or_else(|| "default".into());
    let v0 = arg(&args, "--v0", 0.2);
    let exc = arg(&args, "--exc", 0.3);
    let amp = arg(&args, "--amp", 0.25);
    let comp = arg(&args, "--comp", 30.0);
    let ripple = arg(&args, "--ripple", 0.0);
    let excl = arg(&args, "--exclude-below", 0.0);
    let order = arg(&args, "--order", 6.0) as usize;
    let friction = arg(&args, "--friction", 1.0) != 0.0;
    let (mut plant, _) =
        xytable::io::plant::read_plant(std::path::Path::new("examples/xytable.json")).unwrap();
    plant.friction = friction;
    plant.first_loop.x.compensation = FrictionCompensation {
        level_n: comp,
        ripple,
        period_m: plant.x.friction_ripple_period_m,
        phase_rad: 0.0,
        ramp_m_per_s: 0.0,
    };
    let dt = plant.sample_time_s;
    let n = signals::sample_count(50.0, dt);
    let reference = |seed: u64, reversed: bool| -> Vec<f64> {
        let r = if sig == "legs" {
            let e = Experiment::with_spring(&plant, 1, Axis::X, YSetting::Var, Signal::Legs, seed)
                .unwrap();
            e.references(&plant).0
        } else if sig == "uni" {
            let mut p = plant.signals.ident_x.clone();
            p.block_part_s = 50.0;
            p.block_amplitude_m_per_s = exc;
            let e = signals::ident(&p, dt, n, seed);
            // Triangle of amplitude `amp` at speed v0, reversals rounded by a raised cosine
            // of the velocity over t_rev.
            let t_rev = 0.4;
            let mut x = -amp * 0.0;
            let mut v_dir = 1.0;
            let mut out = Vec::with_capacity(n);
            let mut t_since = t_rev;
            for &ek in e.iter().take(n) {
                out.push(x + ek);
                // velocity profile
                let v = if t_since < t_rev {
                    let s = t_since / t_rev;
                    v0 * v_dir * (-(std::f64::consts::PI * s).cos())
                } else {
                    v0 * v_dir
                };
                x += v * dt;
                t_since += dt;
                if t_since >= t_rev && ((v_dir > 0.0 && x > amp) || (v_dir < 0.0 && x < -amp)) {
                    v_dir = -v_dir;
                    t_since = 0.0;
                }
            }
            let fade = |k: usize| {
                signals::raised_cosine(k as f64 * dt, 1.0)
                    * signals::raised_cosine((n - 1 - k) as f64 * dt, 1.0)
            };
            out.iter().enumerate().map(|(k, v)| v * fade(k)).collect()
        } else {
            let e = Experiment::with_spring(&plant, 1, Axis::X, YSetting::Var, Signal::Ident, seed)
                .unwrap();
            e.references(&plant).0
        };
        if reversed {
            signals::reversed(&r)
        } else {
            r
        }
    };
    let decimate = arg(&args, "--decimate", 2.0) as usize;
    let opts = IdentOptions {
        order,
        decimate,
        exclude_reversals: (excl > 0.0).then_some(excl),
        ..IdentOptions::default()
    };
    let mut tot = 0.0;
    let mut cnt = 0.0;
    let mut worst: f64 = 100.0;
    for &spring in &[1usize, 4, 7] {
        for &y in &[-0.25, -0.125, 0.0, 0.125, 0.25] {
            let seed = 1000 + spring as u64 * 10 + ((y + 0.25) * 8.0) as u64;
            let run = |rev: bool| {
                let r = reference(seed, rev);
                let e = Experiment {
                    axis: Axis::X,
                    k_n_per_m: plant.spring(spring).unwrap(),
                    spring: Some(spring),
                    y: YSetting::Fixed(y),
                    signal: Signal::Series { name: "id".into(), r_x: Some(r), r_y: None },
                    seed,
                    duration_s: None,
                };
                simulate(&plant, &e, &[], &SimOptions::default()).unwrap()
            };
            let (est, val) = (run(false), run(true));
            let data = |r: &xytable::sim::experiment::RunResult| {
                let sat = r.x.f.clone();
                IoData {
                    dt,
                    u: r.x.u.clone(),
                    y: r.x.m.clone(),
                    actuator: Some(r.x.f_pd.clone()),
                    actuator_excess: None,
                    saturation_force: Some(sat),
                    input_name: "u_x".into(),
                    output_name: "x_m".into(),
                }
            };
            let m = match identify(&data(&est), Some(&data(&val)), &opts) {
                Ok(m) => m,
                Err(e) => {
                    println!("k{spring} y{y}: {e}");
                    continue;
                }
            };
            let f = &m.freq;
            let g0 =
                xytable::sim::linearize::first_loop_x(&plant, plant.spring(spring).unwrap(), y)
                    .unwrap();
            let gt = freqresp(&g0, &f.omega_rad_s);
            let idx: Vec<usize> =
                (0..f.omega_rad_s.len()).filter(|&k| f.omega_rad_s[k] < 60.0).collect();
            let ok = idx
                .iter()
                .filter(|&&k| (f.g_low[k] - gt[k]).norm() <= f.delta_n[k] + f.bias[k])
                .count();
            let pct = 100.0 * ok as f64 / idx.len() as f64;
            if std::env::var("SHOW_FAIL").is_ok() {
                let bad: Vec<String> = idx
                    .iter()
                    .filter(|&&k| (f.g_low[k] - gt[k]).norm() > f.delta_n[k] + f.bias[k])
                    .map(|&k| {
                        format!(
                            "{:.2}:{:.3}/{:.3}",
                            f.omega_rad_s[k],
                            (f.g_low[k] - gt[k]).norm(),
                            f.delta_n[k] + f.bias[k]
                        )
                    })
                    .collect();
                println!("   fails at {}", bad.join(" "));
            }
            let at = |w: f64| {
                let k = f.omega_rad_s.iter().position(|&x| x >= w).unwrap();
                (gt[k].norm(), f.g_high[k].norm(), f.delta_n[k])
            };
            let (t25, h25, d25) = at(24.5);
            let (t10, h10, d10) = at(10.0);
            println!(
                "k{:<7} y{:>6}: honest {:5.1}%  clips {:3}  rows kept {:4}/{:4} | 10 rad/s true {:.3} id {:.3} Δ {:.3} | 24.5: true {:.3} id {:.3} Δ {:.3} | val {:.2} mm",
                plant.spring(spring).unwrap() / 1e3,
                y,
                pct,
                est.clips[0],
                m.arx.n_eff,
                m.n_samples,
                t10,
                h10,
                d10,
                t25,
                h25,
                d25,
                m.validation.validation.as_ref().map_or(f64::NAN, |v| v.rms * 1e3)
            );
            tot += pct;
            cnt += 1.0;
            worst = worst.min(pct);
        }
    }
    println!("mean honest {:.1}%, worst {:.1}%", tot / cnt, worst);
}
