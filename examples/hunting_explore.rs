//! Exploration: does the first loop hunt at rest for a compensation law?
use xytable::eval::case::{evaluate_case, EvalOptions};
use xytable::sim::experiment::{Experiment, Signal, YSetting};
use xytable::sim::plant::FrictionCompensation;
use xytable::sim::Axis;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut plant, _) = xytable::io::plant::read_plant(std::path::Path::new(
        args.first().map(String::as_str).unwrap_or("examples/xytable.json"),
    ))
    .unwrap();
    let base = plant.clone();
    if let Ok(c) = std::env::var("DUMPY") {
        let (fw, _) = xytable::io::friction::read_friction(std::path::Path::new(
            "runs/iteration0/friction_y.json",
        ))
        .unwrap();
        plant.first_loop.y.compensation = fw.compensation_law().unwrap().1;
        dump_y(&plant, &c);
        return;
    }
    if std::env::var("DUMP").is_ok() {
        plant.first_loop.x.compensation = FrictionCompensation::constant(30.0);
        dump(&plant, 4600.0, -0.25, Signal::Sweep);
        return;
    }
    let ramp: f64 = std::env::var("RAMP").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    for (level, ripple) in [
        (30.0, 0.0),
        (31.4, 0.0),
        (33.0, 0.0),
        (28.0, 0.2),
        (30.0, 0.2),
        (31.4, 0.2),
        (33.0, 0.2),
        (35.0, 0.2),
    ] {
        plant.first_loop.x.compensation = FrictionCompensation {
            level_n: level,
            ripple,
            period_m: 0.15,
            phase_rad: 0.0,
            ramp_m_per_s: ramp,
        };
        let mut bad = Vec::new();
        let mut n = 0;
        for &k in &base.springs_n_per_m {
            for y in [-0.25, -0.125, 0.0, 0.125, 0.25] {
                for sig in [Signal::Sine, Signal::Sweep] {
                    let e = Experiment {
                        axis: Axis::X,
                        k_n_per_m: k,
                        spring: None,
                        y: YSetting::Fixed(y),
                        signal: sig.clone(),
                        seed: 1,
                        duration_s: None,
                    };
                    let (c, _) = evaluate_case(&plant, &e, &[], &EvalOptions::default()).unwrap();
                    n += 1;
                    if !c.first_loop.verdict_x.is_stable() {
                        bad.push(format!("k{} y{} {}", k / 1e3, y, sig.label()));
                    }
                }
            }
        }
        println!("level {level} ripple {ripple}: {} of {n} hunt: {:?}", bad.len(), bad);
    }
}

#[allow(dead_code)]
pub fn dump(plant: &xytable::sim::Plant, k: f64, y: f64, sig: Signal) {
    let e = Experiment {
        axis: Axis::X,
        k_n_per_m: k,
        spring: None,
        y: YSetting::Fixed(y),
        signal: sig,
        seed: 1,
        duration_s: None,
    };
    let (run, n) =
        xytable::eval::case::run_with_hold(plant, &e, &[], &EvalOptions::default()).unwrap();
    for i in (n + 200..run.t.len()).step_by(3) {
        println!(
            "{:.2} r {:.5} e {:.5} m {:.5} F {:.2} Fpd {:.2}",
            run.t[i], run.x.r[i], run.x.e[i], run.x.m[i], run.x.f[i], run.x.f_pd[i]
        );
    }
}

#[allow(dead_code)]
pub fn dump_y(plant: &xytable::sim::Plant, ctrl: &str) {
    let (k, _, _) = xytable::io::controller::read_controller(std::path::Path::new(ctrl)).unwrap();
    let sl = xytable::sim::second_loop::SecondLoop::new(&k.sys, plant.sample_time_s).unwrap();
    let e = Experiment {
        axis: Axis::X,
        k_n_per_m: 4600.0,
        spring: None,
        y: YSetting::Follow,
        signal: Signal::Sweep,
        seed: 1,
        duration_s: None,
    };
    let (run, n) =
        xytable::eval::case::run_with_hold(plant, &e, &[(Axis::Y, sl)], &EvalOptions::default())
            .unwrap();
    for i in (n - 100..run.t.len()).step_by(10) {
        println!(
            "{:.2} r {:.5} e {:.5} m {:.5} u {:.5} F {:.2}",
            run.t[i], run.y.r[i], run.y.e[i], run.y.m[i], run.y.u[i], run.y.f[i]
        );
    }
}
