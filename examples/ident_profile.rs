//! Phase timings of `identify` on one simulated 50 s x run of the default plant (release):
//! `cargo run --release --example ident_profile [SPRING] [Y|var] [ORDER]` (default: spring 4,
//! y var, the pipeline's low order 6).
use std::time::Instant;
use xytable::ident::{arx, decimate, identify, oe, spectra, IdentOptions, IoData};
use xytable::sim::experiment::{simulate, Experiment, Signal, SimOptions, YSetting};
use xytable::sim::Axis;

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/xytable.json");
    let (plant, _) = xytable::io::plant::read_plant(std::path::Path::new(path)).unwrap();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let spring: usize = args.first().map_or(4, |a| a.parse().expect("SPRING: 1 to 7"));
    let y = match args.get(1).map(String::as_str) {
        None | Some("var") => YSetting::Var,
        Some(v) => YSetting::Fixed(v.parse().expect("Y: a position in m or var")),
    };
    let order: usize = args.get(2).map_or(6, |a| a.parse().expect("ORDER"));
    let e = Experiment::with_spring(&plant, spring, Axis::X, y, Signal::Ident, 1).unwrap();
    let r = simulate(&plant, &e, &[], &SimOptions::default()).unwrap();
    let d = IoData {
        dt: plant.sample_time_s,
        u: r.x.u.clone(),
        y: r.x.m.clone(),
        actuator: Some(r.x.f_pd.clone()),
        actuator_excess: None,
        saturation_force: None,
        input_name: "u_x".into(),
        output_name: "x_m".into(),
    };
    let opts = IdentOptions { order, ..IdentOptions::default() };
    let t = Instant::now();
    let u = decimate::decimate(&d.u, 2, d.dt);
    let y = decimate::decimate(&d.y, 2, d.dt);
    println!("decimate 2 columns: {:.2} ms", t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let m = arx::arx_fit(&u, &y, opts.orders).unwrap();
    println!("arx 25/25: {:.2} ms", t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let l = oe::reduce_min_variance(&m, &u, order).unwrap();
    println!(
        "oe reduction: {:.2} ms ({} it, start {})",
        t.elapsed().as_secs_f64() * 1e3,
        l.report.iterations,
        l.report.start
    );
    let w = xytable::ident::log_grid(0.1, 0.02, 50).unwrap();
    let wt: Vec<f64> = w.iter().map(|x| x * 0.02).collect();
    let t = Instant::now();
    let _ = spectra::welch(&u, &wt);
    println!("welch: {:.2} ms", t.elapsed().as_secs_f64() * 1e3);
    // CPU time (utime + stime of this process, /proc/self/stat) over repetitions: the machine
    // is shared, so wall time overstates the cost by the load factor.
    let reps = 40;
    let c0 = cpu_ms();
    for _ in 0..reps {
        let _ = identify(&d, None, &opts).unwrap();
    }
    println!("identify (no validation): {:.1} ms CPU per run", (cpu_ms() - c0) / reps as f64);
    let c0 = cpu_ms();
    for _ in 0..reps {
        let _ = identify(&d, Some(&d), &opts).unwrap();
    }
    println!("identify (with validation): {:.1} ms CPU per run", (cpu_ms() - c0) / reps as f64);
    let c0 = cpu_ms();
    for _ in 0..reps {
        let _ = arx::arx_fit(&u, &y, opts.orders).unwrap();
    }
    println!("arx 25/25: {:.1} ms CPU per run", (cpu_ms() - c0) / reps as f64);
    let c0 = cpu_ms();
    for _ in 0..reps {
        let _ = oe::reduce_min_variance(&m, &u, order).unwrap();
    }
    println!("oe reduction: {:.1} ms CPU per run", (cpu_ms() - c0) / reps as f64);
    let c0 = cpu_ms();
    for _ in 0..reps {
        let _ = spectra::welch(&u, &wt);
    }
    println!("welch: {:.1} ms CPU per run", (cpu_ms() - c0) / reps as f64);
}

fn cpu_ms() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap();
    let rest = &s[s.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // Fields 14 and 15 of proc(5) (utime, stime) are at 11 and 12 after the command name.
    let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
    ticks * 10.0
}
