//! Phase timings of `identify` on one simulated 50 s x run of the default plant (release):
//! `cargo run --release --example ident_profile`.
use std::time::Instant;
use xytable::ident::{arx, decimate, identify, oe, spectra, IdentOptions, IoData};
use xytable::sim::experiment::{simulate, Experiment, Signal, SimOptions, YSetting};
use xytable::sim::Axis;

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/xytable.json");
    let (plant, _) = xytable::io::plant::read_plant(std::path::Path::new(path)).unwrap();
    let e = Experiment::with_spring(&plant, 4, Axis::X, YSetting::Var, Signal::Ident, 1).unwrap();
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
    let opts = IdentOptions::default();
    let t = Instant::now();
    let u = decimate::decimate(&d.u, 2, d.dt);
    let y = decimate::decimate(&d.y, 2, d.dt);
    println!("decimate 2 columns: {:.2} ms", t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let m = arx::arx_fit(&u, &y, opts.orders).unwrap();
    println!("arx 25/25: {:.2} ms", t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let l = oe::reduce_min_variance(&m, &u, 4).unwrap();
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
        let _ = oe::reduce_min_variance(&m, &u, 4).unwrap();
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
