//! Debug: the Fig. 5.4 design from bound/weights files, the closed-loop norm three ways.
use xytable::synth::hinf::{hinfsyn, HinfOptions};
use xytable::synth::xy::{fig54_plant, nominal_continuous, tune_we};
fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let (bound, _) = xytable::io::weights::read_bound_view(std::path::Path::new(&a[0])).unwrap();
    let (mut w, _, _) = xytable::io::weights::read_weights(std::path::Path::new(&a[1])).unwrap();
    let g = nominal_continuous(&bound.nominal).unwrap();
    let opts = HinfOptions { verify_tol_rel: 1e6, ..HinfOptions::default() };
    let p0 = fig54_plant(&g, &w).unwrap();
    let mut a0: Vec<_> = xytable::lti::poles::poles(&p0.sys)
        .iter()
        .map(|z| format!("{:.3e}{:+.3e}j", z.re, z.im))
        .collect();
    a0.sort();
    println!("plant poles {a0:?}");
    println!(
        "feasible at spec c: {:?}",
        xytable::synth::hinf::hinf_feasible(&p0, 1.0, &opts).map(|r| r.is_ok())
    );
    for k in -8..4 {
        let mut w2 = w.clone();
        w2.we_scale = w.we_scale * 4f64.powi(k);
        let p2 = fig54_plant(&g, &w2).unwrap();
        println!(
            "c = {:.4e}: {:?}",
            w2.we_scale,
            xytable::synth::hinf::hinf_feasible(&p2, 1.0, &opts).map(|r| r.is_ok())
        );
    }
    let t = match tune_we(&g, &w, &opts, 1e-3) {
        Ok(t) => t,
        Err(e) => {
            println!("tune: {e:?}");
            return;
        }
    };
    w.we_scale = t.we_scale;
    let p = fig54_plant(&g, &w).unwrap();
    println!("plant order {}, c = {}", p.sys.nstates(), t.we_scale);
    if let Some(out) = a.get(2) {
        let wire = xytable::io::statespace::GeneralizedPlantWire::from_plant(&p, None, vec![]);
        xytable::io::write_json_atomic(std::path::Path::new(out), &wire).unwrap();
    }
    let d = hinfsyn(&p, &opts).unwrap();
    println!(
        "γ_opt {} delivered {} verified norm {} at {}",
        d.gamma, d.gamma_delivered, d.closed_loop_norm, d.closed_loop_peak_rad_s
    );
    let cl = xytable::synth::hinf_verify::closed_loop(&p, &d.controller).unwrap();
    let poles = xytable::lti::poles::poles(&cl);
    let mut ps: Vec<_> = poles.iter().map(|z| (z.re, z.im)).collect();
    ps.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    println!("slowest closed-loop poles {:?}", &ps[..6]);
    let omega: Vec<f64> = (0..20000).map(|i| 10f64.powf(-4.0 + 9.0 * i as f64 / 19999.0)).collect();
    let h = xytable::lti::freq::freqresp(&cl, &omega);
    let mut best = (0.0, 0.0);
    for (k, m) in h.iter().enumerate() {
        let s = m.clone().svd(false, false).singular_values[0];
        if s > best.0 {
            best = (s, omega[k]);
        }
    }
    println!("dense grid peak {} at {}", best.0, best.1);
    for f in [1e-4, 1e-3, 1e-2, 0.1, 1.0] {
        let k = omega.iter().position(|&x| x >= f).unwrap();
        println!("  σ̄ at {f}: {}", h[k].clone().svd(false, false).singular_values[0]);
    }
}
