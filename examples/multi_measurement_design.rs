//! A multi-measurement x design from a bound of multi-output models (issue 18, the
//! prototype of what `synthesize` will do): the channel weights
//! (`synth::channels::channel_weights`: |Wu Vd_k| ≥ √p m ΔG_k, the camera's at least the axis'
//! Vd), the generalized plant of Fig. 5.4 with a channel per measurement
//! (`synth::xy::fig54_channels`), the γ-iteration, Tustin to 0.01 s, the prefilter scaled for
//! a unit static gain from r to the camera on the nominal model; written as a `controller`
//! whose inputs are the CSV columns, for `xytable evaluate`.
//!
//! Usage: `cargo run --release --example multi_measurement_design -- BOUND.json WEIGHTS.json
//! SPEC.json VN_ENCODER OUT.json` (VN_ENCODER: the encoders' noise weight, e.g. 3e-6).

use xytable::control::{Axis, Controller};
use xytable::io::controller::{write_controller, ControllerWire};
use xytable::lti::discretize::{c2d_tustin, d2c_tustin};
use xytable::lti::{StateSpace, TimeBase};
use xytable::synth::channels::{channel_weights, ChannelDemand};
use xytable::synth::hinf::{hinfsyn, HinfOptions};
use xytable::synth::weights::WeightSource;
use xytable::synth::xy::{fig54_channels, CONTROLLER_DT};

/// The DC gain of output `row` from input `col`.
fn dc(sys: &StateSpace, row: usize, col: usize) -> f64 {
    let n = sys.nstates();
    let m = match sys.time {
        TimeBase::Discrete { .. } => nalgebra::DMatrix::identity(n, n) - &sys.a,
        TimeBase::Continuous => -sys.a.clone(),
    };
    let x = m.lu().solve(&sys.b.column(col).into_owned()).expect("no pole at DC");
    (sys.c.row(row) * x)[(0, 0)] + sys.d[(row, col)]
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let p = |i: usize| std::path::Path::new(&a[i]);
    let (bound, _, _) = xytable::io::bound::read_bound(p(0)).unwrap();
    let channels = bound.channel_bound().unwrap().expect("a bound of multi-output models");
    let (w, _, _) = xytable::io::weights::read_weights(p(1)).unwrap();
    let (spec, _, _) = xytable::io::weights::read_weights_spec(p(2)).unwrap();
    let vn_encoder = &a[3];
    let WeightSource::Fit(directive) = &spec.vd else { panic!("the spec's Vd must be a fit") };
    let dt = bound.dt;
    // The covers on the design's frequency axis (the inverse Tustin image of the models').
    let nyquist = std::f64::consts::PI / dt;
    let keep: Vec<usize> =
        (0..bound.omega_rad_s.len()).filter(|&i| bound.omega_rad_s[i] <= 0.97 * nyquist).collect();
    let omega_c: Vec<f64> =
        keep.iter().map(|&i| 2.0 / dt * (bound.omega_rad_s[i] * dt / 2.0).tan()).collect();
    let vd_axis = w.vd.magnitude(&omega_c);
    let demands: Vec<ChannelDemand> = channels
        .covers
        .iter()
        .enumerate()
        .map(|(k, c)| ChannelDemand {
            column: c.column.clone(),
            cover: keep.iter().map(|&i| c.cover[i]).collect(),
            floor: (k == 0).then(|| vd_axis.clone()),
            vn: if k == 0 { w.vn.text.clone() } else { vn_encoder.clone() },
        })
        .collect();
    let cw = channel_weights(&omega_c, &demands, &w.wu, directive, spec.robust_margin).unwrap();
    for c in &cw {
        eprintln!(
            "{}: Vd {} (order {}), Vn {}, |Wu Vd|/(√p ΔG) ≥ {:.3}",
            c.column, c.vd.text, c.fit.order, c.vn.text, c.margin_cover.min_ratio
        );
    }
    let g = d2c_tustin(&channels.nominal, None).unwrap();
    let chans: Vec<_> = cw.iter().map(|c| c.channel()).collect();
    let build = |c: f64| {
        let we = w.we_shape.tf.scaled(c);
        fig54_channels(&g, &w.vr.tf, &chans, &we, &w.wu.tf, w.reference_noise, &w.reference_model())
            .unwrap()
    };
    // The largest scale of We with γ ≤ 1 (bisection of ln c from the camera-only design's).
    let feasible = |c: f64| {
        xytable::synth::hinf::hinf_feasible(&build(c), 1.0, &HinfOptions::default())
            .unwrap()
            .is_ok()
    };
    let (mut lo, mut hi) = (w.we_scale, w.we_scale);
    while !feasible(lo) {
        lo /= 2.0;
        assert!(lo > w.we_scale * 1e-6, "no We scale reaches γ ≤ 1");
    }
    while feasible(hi * 2.0) && hi < w.we_scale * 1e3 {
        hi *= 2.0;
    }
    hi = if hi > lo { hi * 2.0 } else { lo * 2.0 };
    while hi / lo > 1.001 {
        let mid = (lo * hi).sqrt();
        if feasible(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    eprintln!("We scale {lo:.4} (camera-only design: {:.4})", w.we_scale);
    let plant = build(lo);
    let design = hinfsyn(&plant, &HinfOptions::default()).unwrap();
    eprintln!(
        "plant {} states, γ_opt {:.4}, delivered {:.4}, ‖T_zw‖∞ {:.4}",
        plant.sys.nstates(),
        design.gamma,
        design.gamma_delivered,
        design.closed_loop_norm
    );
    let mut k = c2d_tustin(&design.controller, CONTROLLER_DT, None).unwrap();
    // Unit static gain from r to the camera on the nominal model:
    // y_0(0) = G_0 K_r / (1 − Σ_k K_k G_k) at DC.
    let g0: Vec<f64> = (0..g.noutputs()).map(|row| dc(&g, row, 0)).collect();
    let kr = dc(&k, 0, 0);
    let loop_dc = 1.0 - (0..g0.len()).map(|j| dc(&k, 0, 1 + j) * g0[j]).sum::<f64>();
    let alpha = loop_dc / (g0[0] * kr);
    eprintln!("prefilter scaled by {alpha:.4} for a unit static gain");
    for i in 0..k.nstates() {
        k.b[(i, 0)] *= alpha;
    }
    k.d[(0, 0)] *= alpha;
    let mut inputs = vec!["r_x".to_string()];
    inputs.extend(channels.covers.iter().map(|c| c.column.clone()));
    let controller =
        Controller { sys: k, axis: Axis::X, gamma: design.closed_loop_norm, iteration: 1, inputs };
    let wire = ControllerWire::from_controller(&controller, None, None, vec![]);
    write_controller(p(4), &wire).unwrap();
}
