//! Exploration: the friction estimate on simulated first-loop runs.
use xytable::ident::friction::{estimate_friction, FrictionOptions, FrictionRecord};
use xytable::sim::experiment::{simulate, Experiment, Signal, SimOptions, YSetting};
use xytable::sim::Axis;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |n: &str, d: f64| {
        args.iter()
            .position(|a| a == n)
            .and_then(|i| args.get(i + 1))
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let scale = get("--scale", 1.0);
    let windows: Vec<f64> = args
        .iter()
        .position(|a| a == "--windows")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.split(',').map(|v| v.parse().unwrap()).collect())
        .unwrap_or(vec![0.4]);
    let yset = args
        .iter()
        .position(|a| a == "--y")
        .and_then(|i| args.get(i + 1))
        .cloned()
        .unwrap_or("0".into());
    let vmin = get("--vmin", 0.03);
    let (mut plant, _) =
        xytable::io::plant::read_plant(std::path::Path::new("examples/xytable.json")).unwrap();
    plant.x.friction_mean_n = plant.x.friction_mean_n.map(|v| v * scale);
    plant.y.friction_mean_n *= scale;
    for &window in &windows {
        let opts = FrictionOptions { window_s: window, v_min: vmin, ..FrictionOptions::default() };
        println!("-- window {window}");
        for axis in [Axis::X, Axis::Y] {
            for sig in ["ident", "legs"] {
                for spring in [1usize, 7] {
                    let mut recs = Vec::new();
                    for s in [sig.to_string(), format!("{sig}-reversed")] {
                        let y = if axis == Axis::X {
                            if yset == "var" {
                                YSetting::Var
                            } else {
                                YSetting::Fixed(yset.parse().unwrap())
                            }
                        } else {
                            YSetting::Var
                        };
                        let e = Experiment::with_spring(
                            &plant,
                            spring,
                            axis,
                            y,
                            Signal::from_name(&s).unwrap(),
                            1,
                        )
                        .unwrap();
                        let r = simulate(&plant, &e, &[], &SimOptions::default()).unwrap();
                        let tr = if axis == Axis::X { &r.x } else { &r.y };
                        recs.push(FrictionRecord {
                            dt: 0.01,
                            force: tr.f.clone(),
                            position: tr.m.clone(),
                            name: s,
                        });
                    }
                    if std::env::var("MODES").is_ok() {
                        let md = modes(&recs[0].force, &recs[0].position, 0.01);
                        println!(
                            "{axis:?} {sig} k{spring} modes: {:?}",
                            md.iter().map(|(w, z)| format!("{w:.1}/{z:.3}")).collect::<Vec<_>>()
                        );
                    }
                    let t0 = std::time::Instant::now();
                    match estimate_friction(&recs, &opts) {
                        Ok(e) => {
                            let truth = if axis == Axis::X { 35.0 * scale } else { 8.0 * scale };
                            let (rt, pt) = if axis == Axis::X { (0.2, 0.15) } else { (0.25, 0.11) };
                            println!(
                            "{:?} {sig:<5} k{spring}: W {:.2}±{:.2} ({:+.1}%) ρ {:.3}±{:.3} ({:+.0}%) P {:.4}±{:.4} ({:+.1}%) φ {:.2} c {:.2}±{:.2} M {:.2}±{:.2} f0 {:.2} L {} res {:.2}/{:.1} N rows {} ({:.0} ms)",
                            axis, e.coulomb_n.value, e.coulomb_n.sigma, 100.0 * (e.coulomb_n.value / truth - 1.0),
                            e.ripple.value, e.ripple.sigma, 100.0 * (e.ripple.value / rt - 1.0),
                            e.ripple_period_m.value, e.ripple_period_m.sigma, 100.0 * (e.ripple_period_m.value / pt - 1.0),
                            e.ripple_phase_rad.value,
                            e.viscous_n_s_per_m.value, e.viscous_n_s_per_m.sigma, e.mass_kg.value, e.mass_kg.sigma,
                            e.offset_n.value, e.latency_samples, e.residual_rms_n, e.force_rms_n, e.rows,
                            t0.elapsed().as_secs_f64() * 1e3
                        );
                        }
                        Err(e) => println!("{axis:?} {sig} k{spring}: {e}"),
                    }
                }
            }
        }
    }
}

#[allow(dead_code)]
pub fn modes(force: &[f64], pos: &[f64], dt: f64) -> Vec<(f64, f64)> {
    use xytable::ident::arx::{arx_fit_segments, ArxOrders};
    use xytable::ident::reversal::{reversal_mask, segments};
    let o = ArxOrders { na: 8, nb: 8, nk: 1 };
    let m = reversal_mask(pos, dt, 0.03, 3);
    let t0 = o.first_row();
    let rows: Vec<usize> = (t0..pos.len()).filter(|&t| (t - t0..=t).all(|k| !m.mask[k])).collect();
    let (kept, seg) = segments(&rows);
    let mean = pos.iter().sum::<f64>() / pos.len() as f64;
    let y: Vec<f64> = pos.iter().map(|p| p - mean).collect();
    let a = arx_fit_segments(force, None, &y, o, &kept, &seg).unwrap();
    let roots = xytable::lti::poly::poly_roots(&a.a).unwrap();
    let mut out: Vec<(f64, f64)> = roots
        .iter()
        .filter(|z| z.im > 1e-6)
        .map(|z| {
            let s = z.ln() / dt;
            (s.norm(), -s.re / s.norm())
        })
        .collect();
    out.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    out
}
