//! A multi-measurement x design from a bound of multi-output models (issue 18, the
//! prototype of what `weights` and `synthesize` do): the channel weights with equal shares
//! (`synth::channels::channel_weights`: |Wu Vd_k| ≥ √p m ΔG_k, the camera's at least the axis'
//! Vd; `weights` allocates the shares instead) and the design (`synth::channels::design_channels`: Fig. 5.4 with a channel per
//! measurement, We tuned to γ ≤ 1, Tustin to 0.01 s, unit static gain); written as a
//! `controller` whose inputs are the CSV columns, for `xytable evaluate`.
//!
//! Usage: `cargo run --release --example multi_measurement_design -- BOUND.json WEIGHTS.json
//! SPEC.json VN_ENCODER OUT.json` (VN_ENCODER: the encoders' noise weight, e.g. 3e-6).

use xytable::control::{Axis, Controller};
use xytable::io::controller::{write_controller, ControllerWire};
use xytable::synth::channels::{channel_weights, design_channels, equal_shares, ChannelDemand};
use xytable::synth::weights::WeightSource;
use xytable::synth::xy::XyOptions;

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
            margin: vec![spec.robust_margin; keep.len()],
            vn: if k == 0 { w.vn.text.clone() } else { vn_encoder.clone() },
        })
        .collect();
    let shares = equal_shares(demands.len(), omega_c.len());
    let cw = channel_weights(&omega_c, &demands, &w.wu, directive, &shares).unwrap();
    for c in &cw {
        eprintln!(
            "{}: Vd {} (order {}), Vn {}, |Wu Vd| α/ΔG ≥ {:.3} (equal shares)",
            c.column, c.vd.text, c.fit.order, c.vn.text, c.margin_cover.min_ratio
        );
    }
    let opts = XyOptions { tune_we: true, ..XyOptions::default() };
    let design = design_channels(&channels.nominal, &w, &cw, &opts).unwrap();
    eprintln!(
        "plant {} states, We scale {:.4} (the axis weights': {:.4}), γ_opt {:.4}, delivered {:.4}, ‖T_zw‖∞ {:.4}, prefilter ×{:?}",
        design.plant.sys.nstates(),
        design.we_scale,
        w.we_scale,
        design.hinf.gamma,
        design.hinf.gamma_delivered,
        design.hinf.closed_loop_norm,
        design.prefilter_scale
    );
    let k = design.controller;
    let mut inputs = vec!["r_x".to_string()];
    inputs.extend(channels.covers.iter().map(|c| c.column.clone()));
    let controller = Controller {
        sys: k,
        axis: Axis::X,
        gamma: design.hinf.closed_loop_norm,
        iteration: 1,
        inputs,
    };
    let wire = ControllerWire::from_controller(&controller, None, None, vec![]);
    write_controller(p(4), &wire).unwrap();
}
