//! Tests of [`crate::ident::identify`] on synthetic data.

use super::*;
use crate::test_support::lcg;
use arx::filter_qinv;

/// Synthetic OE data: G0 = (0.05q⁻¹ + 0.04q⁻²)/(1 − 1.6q⁻¹ + 0.7q⁻²) at 100 Hz with white
/// output noise.
fn synthetic(seed: u64, n: usize, noise: f64) -> IoData {
    let u = lcg(seed, n);
    let y0 = filter_qinv(&[0.0, 0.05, 0.04], &[1.0, -1.6, 0.7], &u);
    let e = lcg(seed + 1000, n);
    let y = y0.iter().zip(&e).map(|(a, b)| a + noise * b).collect();
    IoData {
        dt: 0.01,
        u,
        y,
        actuator: None,
        actuator_excess: None,
        saturation_force: None,
        input_name: "u".into(),
        output_name: "y".into(),
    }
}

#[test]
fn identifies_a_known_system_within_its_bound() {
    let opts = IdentOptions {
        orders: ArxOrders { na: 10, nb: 10, nk: 1 },
        order: 2,
        decimate: 1,
        ..IdentOptions::default()
    };
    let est = synthetic(1, 5000, 0.01);
    let val = synthetic(2, 5000, 0.01);
    let r = identify(&est, Some(&val), &opts).unwrap();
    assert!(r.low.report.converged, "{:?}", r.low.report);
    // Truth on the grid; the 3σ bound of the high-order model plus the bias must cover
    // the low-order error at ≥ 95 % of the points (issue 4, honesty).
    let truth: Vec<Complex<f64>> = r
        .freq
        .omega_rad_s
        .iter()
        .map(|w| {
            arx::poly_qinv(&[0.0, 0.05, 0.04], w * r.dt)
                / arx::poly_qinv(&[1.0, -1.6, 0.7], w * r.dt)
        })
        .collect();
    let covered = (0..truth.len())
        .filter(|&i| (r.freq.g_low[i] - truth[i]).norm() <= r.freq.delta_n[i] + r.freq.bias[i])
        .count();
    assert!(covered as f64 >= 0.95 * truth.len() as f64, "{covered}/{}", truth.len());
    let ve = r.validation.validation.unwrap();
    assert!(ve.rms <= 1.5 * r.validation.estimation.rms, "{ve:?}");
    assert!(r.validation.estimation.fit_percent > 90.0);
}

#[test]
fn a_zero_excess_force_falls_back_to_the_single_input_model() {
    let opts = IdentOptions {
        orders: ArxOrders { na: 4, nb: 4, nk: 1 },
        order: 2,
        decimate: 1,
        ..IdentOptions::default()
    };
    let mut d = synthetic(4, 2000, 0.01);
    d.actuator_excess = Some(vec![0.0; 2000]);
    let r = identify(&d, None, &opts).unwrap();
    assert!(r.arx.c.is_empty() && r.arx.theta.len() == 8);
    assert!(
        r.warnings.iter().any(|w| w.to_string().contains("zero throughout")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn refuses_constant_input_and_too_short_data() {
    let mut d = synthetic(3, 200, 0.01);
    let e = identify(&d, None, &IdentOptions::default()).unwrap_err();
    assert!(matches!(e, IdentError::TooFewSamples { .. }), "{e}");
    d.u = vec![0.5; 200];
    let opts = IdentOptions {
        orders: ArxOrders { na: 2, nb: 2, nk: 1 },
        order: 2,
        decimate: 1,
        ..IdentOptions::default()
    };
    let e = identify(&d, None, &opts).unwrap_err();
    assert!(matches!(e, IdentError::ConstantSignal { .. }), "{e}");
}

/// `n` samples at 100 Hz of a sum of sines (rad/s), mean-detrended and decimated by 2 as
/// identify does.
fn decimated_sines(n: usize, omegas: &[f64]) -> Vec<f64> {
    let mut u: Vec<f64> =
        (0..n).map(|t| omegas.iter().map(|w| (w * 0.01 * t as f64 + w).sin()).sum()).collect();
    decimate::detrend(&mut u, Detrend::Mean);
    decimate::decimate(&u, 2, 0.01)
}

#[test]
fn persistent_excitation_counts_sinusoids() {
    let edge = decimate::edge_samples(2, 0.01);
    // 148 samples at 100 Hz for the slowest section to decay by 1e-12: 74 after R = 2.
    assert_eq!(edge, 74);
    // One sine spans 2 directions of the lag space: exciting of order 2, not 4, whatever
    // the record length (400 samples is the CLI test's): its ratio is the rounding of the
    // eigenvalues, a few ε (absolute error ε‖R‖ of a symmetric eigensolver).
    for n in [400, 5000] {
        let one = decimated_sines(n, &[20.0]);
        assert!(check_excitation(&one, 2, edge).unwrap() > 1e-3);
        let e = check_excitation(&one, 4, edge).unwrap_err();
        assert!(
            matches!(e, IdentError::InputNotExciting { ratio, order: 4, .. } if ratio < 1e-14),
            "{e}"
        );
    }
    // Two sines: order 4, not 6.
    let two = decimated_sines(5000, &[5.0, 40.0]);
    assert!(check_excitation(&two, 4, edge).unwrap() > 1e-6);
    assert!(check_excitation(&two, 6, edge).is_err());
    // White noise excites every order.
    let w = lcg(9, 5000);
    assert!(check_excitation(&w, 25, 0).unwrap() > 0.1);
}

#[test]
fn saturation_is_seen_as_samples_at_the_extreme() {
    let f: Vec<f64> = (0..1000).map(|t| 300.0 * (0.01 * t as f64).sin()).collect();
    assert!(saturated_samples(&f).0 < MIN_SATURATED_SAMPLES);
    let clipped: Vec<f64> = f.iter().map(|v| v.clamp(-246.0, 246.0)).collect();
    let (k, max) = saturated_samples(&clipped);
    // sin > 0.82 over 2 × 0.61 rad of each period: 1000 samples of 0.01 rad cover 1.6
    // periods, i.e. a few hundred samples at ±246.
    assert!(k > 100 && max == 246.0, "{k} {max}");
}

#[test]
fn rows_whose_window_sees_a_clip_are_left_out() {
    // One saturated raw sample at k = 100, decimation by 2, margin 3, t₀ = 2: row t's raw
    // window [(t − 2)·2 − 3, 2t + 3] holds k = 100 for t = 49 … 53 only.
    let mut sat = vec![false; 400];
    sat[100] = true;
    let rows = linear_rows(&sat, 2, 3, 2, 200);
    let left_out: Vec<usize> = (2..200).filter(|t| !rows.contains(t)).collect();
    assert_eq!(left_out, vec![49, 50, 51, 52, 53]);
    // No saturation: every row; an unsaturated force: no mask at all.
    assert_eq!(linear_rows(&[false; 400], 2, 3, 2, 200).len(), 198);
    let f: Vec<f64> = (0..1000).map(|t| 300.0 * (0.01 * t as f64).sin()).collect();
    assert!(saturation_mask(&f).is_none());
}

#[test]
fn an_arx_fit_through_a_saturation_recovers_theta_on_the_linear_rows() {
    // y = B/A sat(u), sat at ±0.4 of a uniform u in [−0.5, 0.5): about a fifth of the
    // samples clipped, in short runs. In a row whose lags (t − 2 … t) hold no clip,
    // A y = B u exactly, so the fit over those rows recovers θ to rounding: the
    // least-squares error is bounded by cond(Φ)·ε per unit of θ (the residual is zero),
    // tolerance 10·d·cond·ε. All rows: a biased θ, off by far more.
    let (a, b) = ([1.0, -1.5, 0.7], [0.0, 1.0, 0.5]);
    let u = lcg(11, 6000);
    let f: Vec<f64> = u.iter().map(|v| v.clamp(-0.4, 0.4)).collect();
    let y = filter_qinv(&b, &a, &f);
    let o = ArxOrders { na: 2, nb: 2, nk: 1 };
    let (mask, limit) = saturation_mask(&f).unwrap();
    assert_eq!(limit, 0.4);
    let rows = linear_rows(&mask, 1, 0, o.first_row(), u.len());
    assert!(rows.len() > 2000 && rows.len() < 5000, "{}", rows.len());
    let m = arx::arx_fit_rows(&u, None, &y, o, Some(&rows)).unwrap();
    assert_eq!(m.n_eff, rows.len());
    assert_eq!(m.rows_excluded, u.len() - 2 - rows.len());
    let truth = [-1.5, 0.7, 1.0, 0.5];
    let tol = 10.0 * 4.0 * m.cond * crate::linalg::EPS;
    let err = |th: &[f64]| th.iter().zip(truth).map(|(x, e)| (x - e).abs()).fold(0.0, f64::max);
    assert!(err(&m.theta) < tol, "{:?} (tol {tol:e})", m.theta);
    let all = arx::arx_fit(&u, &y, o).unwrap();
    assert!(err(&all.theta) > 1e6 * tol, "{:?}", all.theta);
    // The residuals stay on t₀ … N−1, zero at the rows left out.
    assert_eq!(m.residual.len(), u.len() - 2);
}

#[test]
fn identify_leaves_saturated_rows_out_and_reports_them() {
    // The synthetic system with its input clipped at ±0.45 (the force, given as the
    // saturation column) and decimation by 2: rows are left out, N counts the kept ones,
    // and the high-order model's B/A at ω → 0 stays the true static gain 0.09/0.1.
    let mut d = synthetic(5, 6000, 1e-4);
    let f: Vec<f64> = d.u.iter().map(|v| v.clamp(-0.45, 0.45)).collect();
    let y0 = filter_qinv(&[0.0, 0.05, 0.04], &[1.0, -1.6, 0.7], &f);
    let e = lcg(77, 6000);
    d.y = y0.iter().zip(&e).map(|(a, b)| a + 1e-4 * b).collect();
    d.saturation_force = Some(f);
    let opts = IdentOptions {
        orders: ArxOrders { na: 6, nb: 6, nk: 1 },
        order: 2,
        decimate: 1,
        ..IdentOptions::default()
    };
    let r = identify(&d, None, &opts).unwrap();
    let s = r.saturation.clone().unwrap();
    assert!(s.samples > 100 && s.rows_excluded > 0, "{s:?}");
    assert_eq!(s.rows_kept, r.arx.n_eff);
    assert_eq!(s.rows_kept + s.rows_excluded, 6000 - opts.orders.first_row());
    assert!(r.warnings.iter().any(|w| w.to_string().contains(&format!("{} kept", s.rows_kept))));
    // Ĝn at the lowest grid frequency within its 3σ bound of the truth; without the
    // saturation column the clipped input's nonlinearity biases it far beyond that.
    let g0 = |w: f64| {
        arx::poly_qinv(&[0.0, 0.05, 0.04], w * 0.01) / arx::poly_qinv(&[1.0, -1.6, 0.7], w * 0.01)
    };
    let w0 = r.freq.omega_rad_s[0];
    assert!((r.freq.g_high[0] - g0(w0)).norm() <= r.freq.delta_n[0], "{:?}", r.freq.g_high[0]);
    let mut plain = d.clone();
    plain.saturation_force = None;
    let p = identify(&plain, None, &opts).unwrap();
    assert!(p.saturation.is_none());
    assert!((p.freq.g_high[0] - g0(w0)).norm() > 10.0 * r.freq.delta_n[0]);
    // Everything clipped: too few linear rows, an error.
    d.saturation_force = Some(d.u.iter().map(|v| v.clamp(-0.05, 0.05)).collect());
    let e = identify(&d, None, &opts).unwrap_err();
    assert!(matches!(e, IdentError::TooFewLinearRows { .. }), "{e}");
}

/// `n` samples of `y = B/F u + noise·e` at 100 Hz from white `u` (seeded).
fn from_filter(b: &[f64], f: &[f64], n: usize, noise: f64, seed: u64) -> IoData {
    let u = lcg(seed, n);
    let y0 = filter_qinv(b, f, &u);
    let scale = y0.iter().map(|v| v * v).sum::<f64>().sqrt() / (n as f64).sqrt();
    let e = lcg(seed + 1000, n);
    let y = y0.iter().zip(&e).map(|(a, b)| a + noise * scale * b).collect();
    IoData {
        dt: 0.01,
        u,
        y,
        actuator: None,
        actuator_excess: None,
        saturation_force: None,
        input_name: "u".into(),
        output_name: "y".into(),
    }
}

/// Two lightly damped modes (poles at 0.995∠0.3 and 0.99∠0.9 rad/sample) and a zero.
fn two_modes() -> (Vec<f64>, Vec<f64>) {
    let pair = |r: f64, th: f64| [1.0, -2.0 * r * th.cos(), r * r];
    let (p1, p2) = (pair(0.995, 0.3), pair(0.99, 0.9));
    let mut f = vec![0.0; 5];
    for i in 0..3 {
        for j in 0..3 {
            f[i + j] += p1[i] * p2[j];
        }
    }
    (vec![0.0, 0.01, 0.004, -0.003], f)
}

/// Issue 17 A and C: closed-loop data of an unstable plant (y = 1.2 y(t−1) + u(t−1),
/// u = r − y): the ARX model is unstable (pole 1.2). On main at 183b145 it gave no
/// warning unless its simulation overflowed, and here its simulation (≈ 1.2^2500 ≈
/// 1e198, finite) had squares that overflow: rms = ∞, written as null, which `bound`
/// refused.
#[test]
fn an_unstable_arx_model_warns_and_its_fit_figures_stay_finite() {
    let n = 2500;
    let r = lcg(21, n);
    let e = lcg(22, n);
    let (mut u, mut y) = (vec![0.0; n], vec![0.0; n]);
    for t in 0..n {
        if t > 0 {
            y[t] = 1.2 * y[t - 1] + u[t - 1] + 1e-3 * e[t];
        }
        u[t] = r[t] - y[t];
    }
    let d = IoData { u, y, ..synthetic(1, n, 0.0) };
    let opts = IdentOptions {
        orders: ArxOrders { na: 2, nb: 2, nk: 1 },
        order: 1,
        decimate: 1,
        ..IdentOptions::default()
    };
    let m = identify(&d, None, &opts).unwrap();
    assert!(m.arx_max_pole_modulus > 1.1, "{}", m.arx_max_pole_modulus);
    assert!(
        m.warnings.iter().any(|w| w.to_string().contains("ARX model is unstable")
            && w.to_string().contains("|z| = 1.2")),
        "{:?}",
        m.warnings
    );
    if let Some(h) = m.validation.estimation_high {
        assert!(h.rms.is_finite() && h.fit_percent.is_finite(), "{h:?}");
    }
}

/// Issue 17 B: an output-error fit whose loss decreases towards the unit circle (data
/// from a system with a pole pair just outside it, 1.002∠0.2, over 600 samples). On main
/// at 183b145 the fit crept to 1 − |z| ≈ 1e-14 and reported `converged: true` ("relative
/// decrease of the loss below 1e-12"); now it stays within the margin 1 − 1/(100 N) and
/// says that it stopped there.
#[test]
fn the_output_error_fit_stops_inside_the_stability_margin_and_says_so() {
    let n = 600;
    let u = lcg(31, n);
    let (r, th) = (1.002f64, 0.2f64);
    let y = filter_qinv(&[0.0, 0.05, 0.03], &[1.0, -2.0 * r * th.cos(), r * r], &u);
    let m = oe::oe_fit(&u, &y, 2, 1).unwrap();
    let pole = oe::max_root_modulus(&m.f).unwrap();
    assert!(1.0 - pole >= 0.99 * oe::stability_margin(n), "1 − |z| = {:e}", 1.0 - pole);
    assert!(!m.report.converged, "{:?}", m.report);
    assert!(m.report.at_stability_margin, "{:?}", m.report);
    assert!(m.report.stop_reason.contains("stability margin"), "{}", m.report.stop_reason);
}

/// Issue 17: a low order that leaves out a lightly damped mode (order 2 for two modes)
/// is warned about; `--order auto` chooses 4 for these data, records the candidates, and
/// fits as well as the ARX model.
#[test]
fn order_auto_finds_the_two_modes_and_a_poor_low_order_fit_warns() {
    let (b, f) = two_modes();
    let est = from_filter(&b, &f, 3000, 0.01, 41);
    let val = from_filter(&b, &f, 3000, 0.01, 42);
    let mut opts = IdentOptions {
        orders: ArxOrders { na: 10, nb: 10, nk: 1 },
        order: 2,
        decimate: 1,
        ..IdentOptions::default()
    };
    let r = identify(&est, Some(&val), &opts).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.to_string().contains("fits the") && w.to_string().contains("far worse")),
        "{:?}",
        r.warnings
    );
    opts.order = 8;
    opts.auto_order = true;
    let r = identify(&est, Some(&val), &opts).unwrap();
    let sel = r.order_selection.clone().unwrap();
    assert_eq!(sel.chosen, 4, "{sel:?}");
    assert!(sel.meets_criteria && sel.fit_data == "validation");
    assert_eq!(sel.candidates.len(), 8);
    assert_eq!(r.low.f.len(), 5);
    assert!(r.validation.validation.unwrap().fit_percent > 95.0);
    assert!(!r.warnings.iter().any(|w| w.to_string().contains("far worse")), "{:?}", r.warnings);
}

/// Issue 17: u and y independent noise: Δn ≥ |Ĝn| everywhere, a warning.
#[test]
fn independent_input_and_output_are_uninformative() {
    let mut d = synthetic(51, 3000, 0.0);
    d.y = lcg(52, 3000);
    let opts = IdentOptions {
        orders: ArxOrders { na: 4, nb: 4, nk: 1 },
        order: 2,
        decimate: 1,
        ..IdentOptions::default()
    };
    let r = identify(&d, None, &opts).unwrap();
    assert!(
        r.warnings.iter().any(|w| w.to_string().contains("not informative")),
        "{:?}",
        r.warnings
    );
    // The known system of `synthetic` is informative.
    let r = identify(&synthetic(53, 3000, 0.01), None, &opts).unwrap();
    assert!(
        !r.warnings.iter().any(|w| w.to_string().contains("not informative")),
        "{:?}",
        r.warnings
    );
}

/// Issue 17: a nonlinear plant (a cubic output map) fails the residual tests far beyond
/// chance: a warning naming the lags.
#[test]
fn failed_residual_tests_warn() {
    let (b, f) = two_modes();
    let mut d = from_filter(&b, &f, 3000, 0.0, 61);
    let s = d.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    d.y.iter_mut().for_each(|v| *v = *v + 2.0 * (*v / s).powi(3) * s);
    let opts = IdentOptions {
        orders: ArxOrders { na: 4, nb: 4, nk: 1 },
        order: 4,
        decimate: 1,
        ..IdentOptions::default()
    };
    let r = identify(&d, None, &opts).unwrap();
    assert!(
        r.warnings.iter().any(|w| w.to_string().contains("residual test whiteness")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn grid_ends_at_nyquist() {
    let g = log_grid(0.1, 0.02, 50).unwrap();
    assert_eq!(*g.last().unwrap(), std::f64::consts::PI / 0.02);
    assert_eq!(g[0], 0.1);
    assert!(g.windows(2).all(|w| w[1] > w[0]));
    assert!(log_grid(200.0, 0.02, 50).is_err());
}
