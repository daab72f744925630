use super::*;

/// The warnings read as the artifacts have always recorded them.
#[test]
fn weight_warnings_read_as_recorded() {
    let w = WeightWarning::FitTolerance {
        weight: WeightName::Wu,
        max_order: 4,
        tolerance_db: 0.55,
        tried: vec![(0, 20.31), (1, 6.4)],
        order: 1,
    };
    assert_eq!(
        w.to_string(),
        "Wu: no order up to 4 overbounds within 0.55 dB (mean overbound 0: 20.3 dB, 1: 6.4 dB); order 1 kept"
    );
    let w = WeightWarning::BoundViolated {
        bound: "|Vd| ≥ sqrt(Φd)".to_string(),
        min_ratio: 0.98765,
        at_rad_s: 12.3456,
    };
    assert_eq!(w.to_string(), "|Vd| ≥ sqrt(Φd) violated: minimum ratio 0.9877 at 12.346 rad/s");
}

#[test]
fn checks_properness_stability_and_phase() {
    assert!(Weight::parse(WeightName::Vr, "2.1/(s+4.6)^2").is_ok());
    let e = Weight::parse(WeightName::We, "30*(s+10)").unwrap_err();
    assert!(matches!(e, WeightError::Improper { num_degree: 1, den_degree: 0, .. }), "{e}");
    let e = Weight::parse(WeightName::Wu, "1/(s-2)").unwrap_err();
    assert!(matches!(e, WeightError::Unstable { .. }), "{e}");
    let e = Weight::parse(WeightName::Vd, "(s-3)/(s+1)").unwrap_err();
    assert!(matches!(e, WeightError::NonMinimumPhase { .. }), "{e}");
    let e = Weight::parse(WeightName::We, "s/(s+1)").unwrap_err();
    assert!(matches!(e, WeightError::NonMinimumPhase { .. }), "{e}");
    let e = Weight::parse(WeightName::Vn, "0*s/(s+1)").unwrap_err();
    assert!(matches!(e, WeightError::Zero { .. }), "{e}");
    let e = Weight::parse(WeightName::Vn, "1/(s+").unwrap_err();
    assert!(e.to_string().contains("column 6"), "{e}");
}

#[test]
fn realisation_matches_the_rational_function() {
    // The realisation's C (jωI − A)⁻¹ B + D against Horner evaluation: both are a few
    // dozen flops on numbers of size ≤ 1e3, so 1e-12 relative is ample.
    let w =
        Weight::parse(WeightName::Vd, "0.005*(s+3)/(s+1)*(s^2+30*s+625)/(s^2+10*s+625)").unwrap();
    let ss = w.statespace();
    for &om in &[0.1, 1.0, 25.0, 300.0] {
        let h = siso_freq(&ss, om);
        let r = w.tf.eval(Complex::new(0.0, om));
        assert!((h - r).norm() <= 1e-12 * r.norm(), "{om}: {h} vs {r}");
    }
    let wu = Weight::parse(WeightName::Wu, "2*(s+2.5)/(s/400+1)").unwrap();
    assert!((wu.statespace().d[(0, 0)] - 800.0).abs() < 1e-12);
    let vn = Weight::parse(WeightName::Vn, "5e-5").unwrap().statespace();
    assert_eq!((vn.nstates(), vn.d[(0, 0)]), (0, 5e-5));
}

fn siso_freq(ss: &StateSpace, om: f64) -> Complex<f64> {
    let n = ss.nstates();
    let m = nalgebra::DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
        let d = if i == j { Complex::new(0.0, om) } else { Complex::new(0.0, 0.0) };
        d - Complex::new(ss.a[(i, j)], 0.0)
    });
    let b = nalgebra::DVector::<Complex<f64>>::from_fn(n, |i, _| Complex::new(ss.b[(i, 0)], 0.0));
    let x = m.lu().solve(&b).unwrap();
    let mut y = Complex::new(ss.d[(0, 0)], 0.0);
    for i in 0..n {
        y += x[i] * ss.c[(0, i)];
    }
    y
}

/// A bound shaped like reference-design.md's x axis: ΔG,max ≈ 0.04 below 3 rad/s, a
/// torsion peak 0.73 at 25 rad/s, a belt bump ≈ 0.2 at 65 rad/s; sqrt(Φd) 10–100× below;
/// |TF_u| of a PD first loop, 160 s (s+6)/(s+3) N/m. Grid 0.1 … 157 rad/s (50 Hz Nyquist).
pub(crate) fn synthetic_bound() -> BoundData {
    let c = crate::test_support::synthetic_bound::synthetic_bound_curves();
    let (omega, cover, phi, gain) = (c.omega, c.cover, c.phi, c.gain);
    BoundData {
        omega_rad_s: omega,
        cover,
        disturbance_spectrum_max: phi,
        actuator_gain_max: gain,
        dt: 0.02,
        nominal_response: Vec::new(),
    }
}

#[test]
fn actuator_gain_through_the_previous_controller() {
    // |TF_u₁| = 10, G₁ = 0.5, Cpf = 2, Cfb = 1: u₁/u_new = 2/(1 + 0.5) and the force per
    // unit u_new is 10·4/3; with Cfb = −2 the loop 1 + Cfb G₁ = 0 leaves it undefined.
    let c = |x: f64| Complex::new(x, 0.0);
    let g = actuator_gain_through_previous(
        &[10.0, 10.0],
        &[c(0.5), c(0.5)],
        &[c(2.0), c(2.0)],
        &[c(1.0), c(-2.0)],
    );
    assert!((g[0] - 40.0 / 3.0).abs() < 1e-13, "{g:?}");
    assert!(!g[1].is_finite());
}

#[test]
fn the_bilinear_axis_warps_the_grid_and_drops_nyquist() {
    // T = 0.02 s: ωc = 100 tan(0.01 ω); 25 rad/s → 25.5342 rad/s (+2 %), the Nyquist point
    // π/T (→ ∞) and everything within 3 % of it is dropped, values follow their points.
    let b = BoundData {
        omega_rad_s: vec![1.0, 25.0, 155.0, 157.07963267948966],
        cover: vec![0.1, 0.7, 0.2, 0.3],
        disturbance_spectrum_max: vec![1e-4, 2e-4, 3e-4, 4e-4],
        actuator_gain_max: vec![10.0, 50.0, 200.0, 900.0],
        dt: 0.02,
        nominal_response: Vec::new(),
    };
    let w = b.on_bilinear_axis(0.02);
    assert_eq!(w.omega_rad_s.len(), 2);
    for (wc, wd) in w.omega_rad_s.iter().zip([1.0f64, 25.0]) {
        let expect = 100.0 * (0.01 * wd).tan();
        assert!((wc - expect).abs() <= 4.0 * crate::linalg::EPS * expect, "{wc} vs {expect}");
    }
    assert!((w.omega_rad_s[1] - 25.534192).abs() < 1e-6);
    assert_eq!(w.cover, vec![0.1, 0.7]);
    assert_eq!(w.disturbance_spectrum_max, vec![1e-4, 2e-4]);
    assert_eq!(w.actuator_gain_max, vec![10.0, 50.0]);
}

/// The spec of the synthetic bound's tests: Vd and Wu fitted, margin 1, no delays.
pub(crate) fn synthetic_spec() -> WeightsSpec {
    WeightsSpec {
        vr: "2.1/(s+4.6)^2".into(),
        vn: "5e-5".into(),
        we: "(s+20)/(s+1)".into(),
        we_scale: 29.5,
        vd: WeightSource::Fit(FitDirective {
            max_order: 4,
            tolerance_db: 3.0,
            margin: 1.01,
            f_rms_n: None,
            floor_below_rad_s: None,
            floor_gain: None,
        }),
        wu: WeightSource::Fit(FitDirective {
            max_order: 2,
            tolerance_db: 3.0,
            margin: 1.01,
            f_rms_n: Some(100.0),
            floor_below_rad_s: Some(1.0),
            floor_gain: None,
        }),
        f_rms_n: 100.0,
        reference_noise: 1e-4,
        robust_margin: 1.0,
        robust_margin_relative: 1.0,
        reference_delay_samples: 0,
        delay_uncertainty_samples: 0.0,
        latency_uncertainty_samples: 0.0,
    }
}

/// The first loop of a mass with a PD on its camera-delayed position, as the thesis' y
/// axis: `G_L(z) = z^{−L} P_m C / (1 + z^{−L} P_m C)` at `z = e^{jωT}`, with `P_m` the ZOH
/// discretisation of `1/(m s²)` and `C = P + D (1 − z⁻¹)/T`.
fn pd_first_loop(omega: f64, latency: f64) -> Complex<f64> {
    let (m, t, w0, beta) = (4.0, 0.01, 20.0, 0.7);
    let (p, d) = (m * w0 * w0, 2.0 * beta * m * w0);
    let z = Complex::from_polar(1.0, omega * t);
    let one = Complex::new(1.0, 0.0);
    let pm = (z + one) * (t * t / (2.0 * m)) / ((z - one) * (z - one));
    let c = p + (one - one / z) * (d / t);
    let h = Complex::from_polar(1.0, -omega * t * latency) * pm * c;
    h / (one + h)
}

/// `latency_in_loop_error` is the change of the first loop itself: from the loop with one
/// frame of latency, the loop with 1 + τ/T frames, computed from G alone, equals the loop
/// computed from the mechanics and the PD (to rounding), and the supremum over (0, DT] is
/// at least the error at τ = DT. On the bilinear axis ωc the discrete ω is taken back.
#[test]
fn the_latency_error_is_the_first_loops_change_computed_from_g_alone() {
    let t = 0.01;
    for omega in [0.5, 5.0, 20.0, 35.0, 80.0, 200.0] {
        let g = pd_first_loop(omega, 1.0);
        let omega_c = 2.0 / t * (omega * t / 2.0).tan();
        for samples in [0.5f64, 1.0, 2.0] {
            let exact = (pd_first_loop(omega, 1.0 + samples) - g).norm();
            // At τ = DT alone: the supremum's last point.
            let tau = samples * t;
            let q = Complex::from_polar(1.0, -omega * tau);
            let one = Complex::new(1.0, 0.0);
            let from_g = (q * g / (one - (one - q) * g) - g).norm();
            // Measured at most 5 ε over these points (at 35 rad/s, near the first loop's
            // resonance, where |1 + H| is small); 32 ε leaves a factor 6 for other libms.
            assert!(
                (from_g - exact).abs() <= 32.0 * crate::linalg::EPS * exact.max(1.0),
                "{omega} rad/s, {samples} samples: {from_g} vs {exact}"
            );
            let sup = latency_in_loop_error(g, omega_c, tau, t).unwrap();
            assert!(sup >= from_g * (1.0 - 1e-12), "{omega}: {sup} < {from_g}");
        }
    }
    // Where the first loop tracks (G ≈ 1) it takes the latency up: the change is far below
    // the output delay's |G|·2 sin(ωT/2) (measured 6.2e-4 of it, which is |1 − G| there).
    let g = pd_first_loop(0.5, 1.0);
    let omega_c = 2.0 / t * (0.5 * t / 2.0).tan();
    let e = latency_in_loop_error(g, omega_c, t, t).unwrap();
    assert!(e < 0.05 * g.norm() * 2.0 * (0.5 * t / 2.0).sin(), "{e}");
}

/// `latency_uncertainty_samples = D`: |Wu Vd| bounds m ΔG,max plus the first loop's change
/// under D frames more latency at every grid point; a negative D, a bound without the
/// nominal response, and a nominal whose first loop reaches its stability boundary within
/// the latency are refused.
#[test]
fn a_latency_in_the_first_loop_raises_the_cover_by_the_loops_change() {
    let mut spec = WeightsSpec { latency_uncertainty_samples: 1.0, ..synthetic_spec() };
    let mut b = synthetic_bound();
    b.dt = 0.01;
    b.nominal_response =
        b.omega_rad_s.iter().map(|&wc| pd_first_loop(true_frequency(wc, b.dt), 1.0)).collect();
    let d = design_weights(&spec, &b).unwrap();
    assert!(d.violations.is_empty(), "{:?}", d.violations);
    assert_eq!(d.latency_uncertainty_samples, 1.0);
    let w = &b.omega_rad_s;
    let wu = d.weights.wu.magnitude(w);
    let vd = d.weights.vd.magnitude(w);
    let mut dominated = false;
    for i in 0..w.len() {
        let lat = latency_in_loop_error(b.nominal_response[i], w[i], b.dt, b.dt).unwrap();
        let need = b.cover[i] + lat;
        dominated |= lat > b.cover[i];
        assert!(
            wu[i] * vd[i] >= need * (1.01 - 1e-9),
            "{} rad/s: {} < {need}",
            w[i],
            wu[i] * vd[i]
        );
    }
    assert!(
        dominated,
        "the latency's error exceeds the cover somewhere, or the test tests nothing"
    );
    spec.latency_uncertainty_samples = f64::NAN;
    assert!(matches!(
        design_weights(&spec, &b),
        Err(WeightError::BadScale { what: "latency_uncertainty_samples", .. })
    ));
    spec.latency_uncertainty_samples = 1.0;
    let saved = std::mem::take(&mut b.nominal_response);
    assert!(matches!(
        design_weights(&spec, &b),
        Err(WeightError::NoNominalResponse { what: "latency_uncertainty_samples" })
    ));
    // G = 1/(1 − q) at one grid point: 1 − (1 − q) G = 0 for τ = DT.
    b.nominal_response = saved;
    let i = 40;
    let omega = true_frequency(w[i], b.dt);
    let q = Complex::from_polar(1.0, -omega * b.dt);
    b.nominal_response[i] = Complex::new(1.0, 0.0) / (Complex::new(1.0, 0.0) - q);
    assert!(matches!(design_weights(&spec, &b), Err(WeightError::LatencyUnbounded { .. })));
}

#[test]
fn fits_the_synthetic_bound_without_violations() {
    let spec = synthetic_spec();
    let b = synthetic_bound();
    let d = design_weights(&spec, &b).unwrap();
    assert!(d.violations.is_empty(), "{:?}", d.violations);
    // The final scaling puts the fitted bound's dense minimum at the margin 1.01; the
    // margins of the three physical bounds are at least that (1e-9: rounding of exp/ln).
    for m in [&d.margin_wu, &d.margin_cover] {
        assert!(m.min_ratio >= 1.01 - 1e-9, "{m:?}");
    }
    assert!(d.margin_vd.min_ratio >= 1.0, "{:?}", d.margin_vd);
    let (vd, wu) = (d.vd_fit.unwrap(), d.wu_fit.unwrap());
    assert!(vd.order <= 4 && wu.order <= 2);
    eprintln!("Vd order {} {:?}: {}", vd.order, vd.tried, d.weights.vd.text);
    eprintln!("Wu order {} {:?}: {}", wu.order, wu.tried, d.weights.wu.text);
    eprintln!("margins {:?} {:?} {:?}", d.margin_vd, d.margin_wu, d.margin_cover);
}

/// `delay_uncertainty_samples = D`: |Wu Vd| bounds m ΔG,max plus the error of D samples
/// of delay on the nominal model, |Ĝ_nom| 2 sin(min(ωDT, π)/2), at every grid point
/// (checked directly, not through the design's own margin); a negative D or a bound
/// without the nominal response is refused.
#[test]
fn an_unmodelled_delay_raises_the_cover_by_its_error_on_the_nominal_model() {
    let mut spec =
        WeightsSpec { robust_margin: 2.0, delay_uncertainty_samples: 1.0, ..synthetic_spec() };
    let mut b = synthetic_bound();
    // A nominal model with a resonance at 25 rad/s (|Ĝ| up to 10), far above the cover.
    b.nominal_response = b
        .omega_rad_s
        .iter()
        .map(|&w| {
            let s = Complex::new(0.0, w);
            625.0 / (s * s + s * 2.5 + 625.0)
        })
        .collect();
    let d = design_weights(&spec, &b).unwrap();
    assert!(d.violations.is_empty(), "{:?}", d.violations);
    assert_eq!(d.delay_uncertainty_samples, 1.0);
    let w = &b.omega_rad_s;
    let product: Vec<f64> = d
        .weights
        .wu
        .magnitude(w)
        .iter()
        .zip(d.weights.vd.magnitude(w))
        .map(|(a, b)| a * b)
        .collect();
    for i in 0..w.len() {
        let delay = b.nominal_response[i].norm()
            * 2.0
            * ((w[i] * b.dt).min(std::f64::consts::PI) / 2.0).sin();
        let need = 2.0 * b.cover[i] + delay;
        // The fit's margin 1.01 on the grid, less the rounding of exp/ln.
        assert!(product[i] >= need * (1.01 - 1e-9), "{} rad/s: {} < {need}", w[i], product[i]);
    }
    // At the resonance the delay's error (10 · 2 sin(0.25)) dominates the cover (2 · 0.73).
    assert!(d.margin_cover.min_ratio > 2.0 * 1.01);
    spec.delay_uncertainty_samples = -1.0;
    assert!(matches!(
        design_weights(&spec, &b),
        Err(WeightError::BadScale { what: "delay_uncertainty_samples", .. })
    ));
    spec.delay_uncertainty_samples = 1.0;
    b.nominal_response.clear();
    assert!(matches!(design_weights(&spec, &b), Err(WeightError::NoNominalResponse { .. })));
}
