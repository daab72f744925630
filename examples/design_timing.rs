//! Timing of the XY design with `--tune-we` (the library call `xytable synthesize --bound
//! --weights --tune-we` makes), with its phases:
//! `cargo run --release --example design_timing -- BOUND.json WEIGHTS.json [REPS] [MODEL.json]`
//! (default: `runs/iteration1/bound_x.json`, `runs/iteration1/weights_x.json`, 21 reps;
//! run `make iteration1` first). MODEL.json (a `model` from `identify`) replaces the bound's
//! nominal by its low-order model: with `identify --order 11` on the nominal experiment the
//! plant has 20 states, the thesis' design size. Prints the median of each phase in ms.
use std::path::PathBuf;
use std::time::Instant;
use xytable::io::weights::{read_bound_view, read_weights};
use xytable::synth::hinf::{hinfsyn, HinfOptions};
use xytable::synth::xy::{design_xy, fig54_plant, nominal_continuous, tune_we, XyOptions};

fn median_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let bound = PathBuf::from(args.first().map_or("runs/iteration1/bound_x.json", |s| s));
    let weights = PathBuf::from(args.get(1).map_or("runs/iteration1/weights_x.json", |s| s));
    let reps: usize = args.get(2).map_or(21, |s| s.parse().expect("REPS is a number"));
    let (mut b, _) = read_bound_view(&bound).expect("bound");
    if let Some(m) = args.get(3) {
        let (model, _) = xytable::io::model::read_model(std::path::Path::new(m)).expect("model");
        b.nominal = model.low_order.to_statespace().expect("the model's low-order system");
    }
    let (w, _, _) = read_weights(&weights).expect("weights");
    let opts = XyOptions { tune_we: true, ..XyOptions::default() };
    let omega = &b.data.omega_rad_s;
    let d = design_xy(&b.nominal, &w, omega, None, &opts).expect("design");
    let g = nominal_continuous(&b.nominal).unwrap();
    let tuning = d.tuning.as_ref().unwrap();
    println!(
        "plant order {}, γ = {:.6}, We scale {:.4} after {} tuning steps, {} γ steps",
        d.plant_order,
        d.hinf.gamma,
        tuning.we_scale,
        tuning.steps.len(),
        d.hinf.iterations.len()
    );
    let full = median_ms(reps, || {
        design_xy(&b.nominal, &w, omega, None, &opts).unwrap();
    });
    let tune = median_ms(reps, || {
        tune_we(&g, &w, &HinfOptions::default(), opts.we_tol_rel).unwrap();
    });
    let plant = fig54_plant(&g, &d.weights).unwrap();
    let syn = median_ms(reps, || {
        hinfsyn(&plant, &HinfOptions::default()).unwrap();
    });
    println!("design_xy with --tune-we: {full:.2} ms (median of {reps})");
    println!("  tune_we: {tune:.2} ms; hinfsyn at the tuned scale: {syn:.2} ms");
}
