//! Tests of [`crate::lti::norms`] against reference norms and by invariants.

use super::*;
use crate::test_support::reference_json;
pub(crate) use crate::test_support::reference_system;

fn ss(a: Mat, b: Mat, c: Mat, d: Mat, time: TimeBase) -> StateSpace {
    StateSpace::new(a, b, c, d, time).unwrap()
}

fn reference_value(rel: &str, key: &str) -> f64 {
    reference_json(rel)[key].as_f64().unwrap()
}

/// Checks the defining invariant: `value` is attained at the peak and no grid point
/// exceeds it by more than the level-set tolerance.
fn check_against_grid(sys: &StateSpace, h: &HinfNorm, w_lo: f64, w_hi: f64) {
    let r = HessenbergForm::new(sys);
    let at = |w: f64| sigma_max(&r.eval(crate::lti::freq::frequency_point(sys.time, w)));
    if h.peak_rad_s.is_finite() {
        let s = at(h.peak_rad_s);
        assert!((s - h.value).abs() <= 1e-12 * h.value, "σ(peak) = {s}, value {}", h.value);
    }
    for k in 0..=4000 {
        let w = w_lo * (w_hi / w_lo).powf(k as f64 / 4000.0);
        let s = at(w);
        assert!(s <= h.value * (1.0 + 2.0 * HINF_TOL + 1e-13), "σ({w}) = {s} > {}", h.value);
    }
}

#[test]
fn second_order_resonance_matches_the_formula() {
    // G = ωn²/(s² + 2ζωn s + ωn²): peak 1/(2ζ√(1−ζ²)) at ωn√(1−2ζ²) (ζ < 1/√2).
    let (wn, zeta) = (25.0_f64, 0.05_f64);
    let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
    let b = Mat::from_row_slice(2, 1, &[0.0, wn * wn]);
    let c = Mat::from_row_slice(1, 2, &[1.0, 0.0]);
    let sys = ss(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous);
    let h = hinf_norm(&sys).unwrap();
    let peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
    let w_peak = wn * (1.0 - 2.0 * zeta * zeta).sqrt();
    assert!((h.value - peak).abs() <= 1e-12 * peak, "{h:?} vs {peak}");
    // The peak is flat: a relative error δ in the value allows ~sqrt(δ) in frequency.
    assert!((h.peak_rad_s - w_peak).abs() <= 1e-4 * w_peak, "{h:?} vs {w_peak}");
    check_against_grid(&sys, &h, 1e-2, 1e3);
}

#[test]
fn sharp_resonances_are_found_to_the_tolerance() {
    // ζ = 0.001 (a 0.08 rad/s wide peak at 40 rad/s): the exact peak 1/(2ζ√(1−ζ²)).
    let (wn, zeta) = (40.0_f64, 0.001_f64);
    let mode = |wn: f64, zeta: f64, gain: f64| {
        (
            Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
            Mat::from_row_slice(2, 1, &[0.0, gain * wn * wn]),
        )
    };
    let (a, b) = mode(wn, zeta, 1.0);
    let c = Mat::from_row_slice(1, 2, &[1.0, 0.0]);
    let sys = ss(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous);
    let h = hinf_norm(&sys).unwrap();
    let peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
    assert!((h.value - peak).abs() <= 2.0 * HINF_TOL * peak, "{h:?} vs {peak}");
    // A broad mode (peak ≈ 1.75 at 2.7 rad/s) and a sharp one (peak ≈ 2.5 at 40 rad/s,
    // 0.16 rad/s wide): the value is attained and no grid point exceeds it.
    let (a1, b1) = mode(3.0, 0.3, 1.0);
    let (a2, b2) = mode(40.0, 0.002, 0.01);
    let mut a = Mat::zeros(4, 4);
    a.view_mut((0, 0), (2, 2)).copy_from(&a1);
    a.view_mut((2, 2), (2, 2)).copy_from(&a2);
    let mut b = Mat::zeros(4, 1);
    b.view_mut((0, 0), (2, 1)).copy_from(&b1);
    b.view_mut((2, 0), (2, 1)).copy_from(&b2);
    let c = Mat::from_row_slice(1, 4, &[1.0, 0.0, 1.0, 0.0]);
    let sys = ss(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous);
    let h = hinf_norm(&sys).unwrap();
    // At 40 rad/s the sharp mode gives 0.01/(2·0.002) = 2.5 at −90°, the broad one
    // ≈ 0.006 at ≈ −180°: |G| ≈ 2.500007.
    assert!((h.value - 2.5).abs() < 1e-3 && (h.peak_rad_s - 40.0).abs() < 0.1, "{h:?}");
    check_against_grid(&sys, &h, 1e-2, 1e3);
}

#[test]
fn first_order_peaks_at_dc_and_biproper_at_infinity() {
    let sys = ss(
        Mat::from_element(1, 1, -2.0),
        Mat::from_element(1, 1, 1.0),
        Mat::from_element(1, 1, 3.0),
        Mat::zeros(1, 1),
        TimeBase::Continuous,
    );
    let h = hinf_norm(&sys).unwrap();
    assert!((h.value - 1.5).abs() <= 1e-15 * 1.5 && h.peak_rad_s == 0.0, "{h:?}");
    // (10s + 1)/(s + 1) = 10 − 9/(s + 1): supremum 10 as ω → ∞.
    let sys = ss(
        Mat::from_element(1, 1, -1.0),
        Mat::from_element(1, 1, 1.0),
        Mat::from_element(1, 1, -9.0),
        Mat::from_element(1, 1, 10.0),
        TimeBase::Continuous,
    );
    let h = hinf_norm(&sys).unwrap();
    assert!((h.value - 10.0).abs() <= 1e-15 * 10.0 && h.peak_rad_s.is_infinite(), "{h:?}");
}

#[test]
fn mimo_norm_bounds_every_grid_point() {
    // A 4-state, 2 × 3 system with two resonances and a feed-through.
    let a = Mat::from_row_slice(
        4,
        4,
        &[-0.2, 5.0, 0.3, 0.0, -5.0, -0.2, 0.0, 0.1, 0.0, 0.0, -1.0, 40.0, 0.0, 0.0, -40.0, -1.0],
    );
    let b =
        Mat::from_row_slice(4, 3, &[1.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.3, 0.2, 1.0, 0.0, 1.0, 0.0]);
    let c = Mat::from_row_slice(2, 4, &[1.0, 0.0, 0.7, 0.0, 0.0, 1.0, 0.0, 2.0]);
    let d = Mat::from_row_slice(2, 3, &[0.1, 0.0, 0.2, 0.0, 0.3, 0.0]);
    let sys = ss(a, b, c, d, TimeBase::Continuous);
    let h = hinf_norm(&sys).unwrap();
    check_against_grid(&sys, &h, 1e-2, 1e3);
}

#[test]
fn discrete_first_order_peaks_at_dc_or_nyquist() {
    let dt = 0.1;
    for (pole, peak_w, value) in
        [(0.5, 0.0, 1.0 / 0.5), (-0.5, std::f64::consts::PI / dt, 1.0 / 0.5)]
    {
        let sys = ss(
            Mat::from_element(1, 1, pole),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            TimeBase::Discrete { dt },
        );
        let h = hinf_norm(&sys).unwrap();
        // |1/(z − a)| at z = ±1 is 1/(1 − |a|).
        assert!((h.value - value).abs() <= 1e-14 * value, "{h:?}");
        assert!((h.peak_rad_s - peak_w).abs() <= 1e-12 * (1.0 + peak_w), "{h:?}");
    }
}

#[test]
fn unstable_and_static_systems() {
    let sys = ss(
        Mat::from_row_slice(2, 2, &[0.1, 1.0, 0.0, -1.0]),
        Mat::from_element(2, 1, 1.0),
        Mat::from_element(1, 2, 1.0),
        Mat::zeros(1, 1),
        TimeBase::Continuous,
    );
    assert!(
        matches!(hinf_norm(&sys), Err(NormError::Unstable { max_real_pole, .. }) if (max_real_pole - 0.1).abs() < 1e-14)
    );
    let sys = ss(
        Mat::from_element(1, 1, -1.5),
        Mat::from_element(1, 1, 1.0),
        Mat::from_element(1, 1, 1.0),
        Mat::zeros(1, 1),
        TimeBase::Discrete { dt: 1.0 },
    );
    assert!(
        matches!(hinf_norm(&sys), Err(NormError::UnstableDiscrete { max_abs_pole, .. }) if max_abs_pole == 1.5)
    );
    // A static gain: σ_max of [[3, 0], [0, 4]] is 4.
    let g =
        StateSpace::gain(Mat::from_row_slice(2, 2, &[3.0, 0.0, 0.0, 4.0]), TimeBase::Continuous)
            .unwrap();
    assert_eq!(hinf_norm(&g).unwrap().value, 4.0);
    // G ≡ 0 (C = 0): the norm is 0.
    let z = ss(
        Mat::from_element(1, 1, -1.0),
        Mat::from_element(1, 1, 1.0),
        Mat::zeros(1, 1),
        Mat::zeros(1, 1),
        TimeBase::Continuous,
    );
    assert_eq!(hinf_norm(&z).unwrap().value, 0.0);
}

#[test]
fn matches_slicot_ab13dd_on_the_references() {
    // tests/fixtures/reference: AB13DD (slycot 0.7.1, tol 1e-10) values in out_hinfnorm*.json.
    for (sys_file, out_file, tol_value) in [
        ("c_rand20/sys.json", "c_rand20/out_hinfnorm.json", 1e-9),
        ("e_c2d/sys.json", "e_c2d/out_hinfnorm.json", 1e-9),
        ("e_c2d/sys_tustin_0.01.json", "e_c2d/out_hinfnorm_tustin_0.01.json", 1e-9),
    ] {
        let sys = reference_system(sys_file);
        let h = hinf_norm(&sys).unwrap();
        let value = reference_value(out_file, "hinf_norm");
        let peak = reference_value(out_file, "peak_frequency");
        assert!((h.value - value).abs() <= tol_value * value, "{sys_file}: {h:?} vs {value}");
        // AB13DD's own peak is only accurate to ~sqrt(tol) relative (flat maximum).
        assert!((h.peak_rad_s - peak).abs() <= 1e-4 * peak, "{sys_file}: {h:?} vs {peak}");
    }
}

#[test]
fn h2_norm_of_first_and_second_order_systems_matches_the_formulas() {
    // 1/(s + a): ‖G‖₂² = 1/(2a).
    let sys = ss(
        Mat::from_element(1, 1, -2.0),
        Mat::from_element(1, 1, 1.0),
        Mat::from_element(1, 1, 1.0),
        Mat::zeros(1, 1),
        TimeBase::Continuous,
    );
    let h2 = h2_norm(&sys).unwrap().unwrap();
    assert!((h2 - 0.5).abs() <= 1e-15, "{h2}");
    // ωn²/(s² + 2ζωn s + ωn²): ‖G‖₂² = ωn/(4ζ).
    let (wn, zeta) = (25.0_f64, 0.05_f64);
    let sys = ss(
        Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
        Mat::from_row_slice(2, 1, &[0.0, wn * wn]),
        Mat::from_row_slice(1, 2, &[1.0, 0.0]),
        Mat::zeros(1, 1),
        TimeBase::Continuous,
    );
    let h2 = h2_norm(&sys).unwrap().unwrap();
    let exact = (wn / (4.0 * zeta)).sqrt();
    assert!((h2 - exact).abs() <= 1e-13 * exact, "{h2} vs {exact}");
    // D ≠ 0 in continuous time: infinite, None.
    let mut with_d = sys.clone();
    with_d.d[(0, 0)] = 0.1;
    assert_eq!(h2_norm(&with_d).unwrap(), None);
    // b/(z − a) + d: impulse response d, b, ba, ba², … : ‖G‖₂² = d² + b²/(1 − a²).
    let (a, b, d) = (0.8_f64, 2.0_f64, 0.5_f64);
    let sys = ss(
        Mat::from_element(1, 1, a),
        Mat::from_element(1, 1, b),
        Mat::from_element(1, 1, 1.0),
        Mat::from_element(1, 1, d),
        TimeBase::Discrete { dt: 0.01 },
    );
    let h2 = h2_norm(&sys).unwrap().unwrap();
    let exact = (d * d + b * b / (1.0 - a * a)).sqrt();
    assert!((h2 - exact).abs() <= 1e-14 * exact, "{h2} vs {exact}");
    let unstable = ss(
        Mat::from_element(1, 1, 1.0),
        Mat::from_element(1, 1, 1.0),
        Mat::from_element(1, 1, 1.0),
        Mat::zeros(1, 1),
        TimeBase::Continuous,
    );
    assert!(h2_norm(&unstable).unwrap_err().is_unstable());
}

#[test]
fn h2_norm_of_e_c2d_matches_the_frequency_integral() {
    // ‖G‖₂² = (1/π) ∫₀^∞ |G(jω)|² dω, with ω = tan t and composite Simpson on [0, π/2]
    // (40 000 panels resolve the ζ = 0.05 resonance at 25 rad/s: its width maps to
    // Δt ≈ 4e-3); quadrature error far below the 1e-9 asserted.
    let sys = reference_system("e_c2d/sys.json");
    let r = HessenbergForm::new(&sys);
    let f = |t: f64| {
        if t >= std::f64::consts::FRAC_PI_2 {
            return 0.0;
        }
        let w = t.tan();
        r.eval(C64::new(0.0, w))[(0, 0)].norm_sqr() * (1.0 + w * w)
    };
    let k = 40_000;
    let h = std::f64::consts::FRAC_PI_2 / k as f64;
    let mut sum = f(0.0) + f(std::f64::consts::FRAC_PI_2);
    for i in 1..k {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
    }
    let integral = (sum * h / 3.0 / std::f64::consts::PI).sqrt();
    let h2 = h2_norm(&sys).unwrap().unwrap();
    assert!((h2 - integral).abs() <= 1e-9 * integral, "{h2} vs {integral}");
}

/// An independent estimate of ‖G‖∞ for a continuous system: σ_max on `npts` log-spaced
/// frequencies in `[w_lo, w_hi]` (and ω = 0), then golden section in ln ω on the two
/// grid intervals beside the largest, to 1e-12 in ln ω. Returns (value, ω). `G(jω)` by
/// a dense complex LU with partial pivoting of `jωI − A` on the data as given: neither
/// the balancing nor the Hessenberg form of [`hinf_norm`] (the Hessenberg evaluation
/// of the unbalanced closed loop below is off by 1e-9 relative; this LU agrees with
/// the balanced one to ~1e-12).
fn dense_grid_peak(sys: &StateSpace, w_lo: f64, w_hi: f64, npts: usize) -> (f64, f64) {
    let n = sys.nstates();
    let cplx = |m: &Mat| m.map(|x| C64::new(x, 0.0));
    let (a, b, c, d) = (cplx(&sys.a), cplx(&sys.b), cplx(&sys.c), cplx(&sys.d));
    let at = |w: f64| {
        let jw_a = CMat::from_diagonal_element(n, n, C64::new(0.0, w)) - &a;
        sigma_max(&(&c * jw_a.lu().solve(&b).expect("a stable system") + &d))
    };
    let (l0, l1) = (w_lo.ln(), w_hi.ln());
    let t: Vec<f64> = (0..npts).map(|i| l0 + (l1 - l0) * i as f64 / (npts - 1) as f64).collect();
    let f: Vec<f64> = t.iter().map(|x| at(x.exp())).collect();
    let imax = (0..npts).max_by(|&i, &j| f[i].total_cmp(&f[j])).unwrap();
    let (mut a, mut b) = (t[imax.saturating_sub(1)], t[(imax + 1).min(npts - 1)]);
    let (mut best, mut w_best) = (f[imax], t[imax].exp());
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    while b - a > 1e-12 {
        let (c, d) = (b - gr * (b - a), a + gr * (b - a));
        let (fc, fd) = (at(c.exp()), at(d.exp()));
        for (x, fx) in [(c, fc), (d, fd)] {
            if fx > best {
                (best, w_best) = (fx, x.exp());
            }
        }
        if fc > fd {
            b = d;
        } else {
            a = c;
        }
    }
    let s0 = at(0.0);
    if s0 > best {
        (best, w_best) = (s0, 0.0);
    }
    (best, w_best)
}

/// The default x design (tests/fixtures/design_x_iteration1.json) closed with its
/// controller after `balred` at `order` (`Truncation` at full order: the same
/// controller in its Schur coordinates), as `reduce` forms it but without any state
/// scaling: a badly scaled continuous closed loop (‖H‖₁ ≈ 3e10 unbalanced).
fn x_design_closed_loop(order: Option<usize>, method: crate::reduce::Method) -> StateSpace {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/design_x_iteration1.json"
    ));
    let (wire, k, _) = crate::io::design::read_design(path).unwrap();
    let plant = wire.generalized_plant.as_ref().unwrap().to_plant().unwrap();
    let kr = crate::reduce::balred(&k, order.unwrap_or(k.nstates()), method).unwrap().sys;
    let kc = crate::lti::discretize::d2c_tustin(&kr, None).unwrap();
    crate::lti::connect::lft_lower(&plant.sys, &kc, plant.nmeas, plant.ncon).unwrap()
}

/// The reported defect: in the Schur coordinates of the controller the unbalanced
/// Hamiltonian's eigenvalues came out ~0.1–0.2 off the axis (‖H‖₁ ≈ 3e10, so the
/// unbalanced QR's backward error ε‖H‖ ≈ 6e-6 is amplified by their conditioning), no
/// crossing was found and the DC value 1.046883 was returned. Expected: the peak
/// 1.048240 near 8.94 rad/s (numpy, 20000-point grid: 1.0482404197 at 8.9402 rad/s),
/// here cross-checked by the independent dense grid. Tolerance 1e-9 relative: the grid
/// maximum is refined to 1e-12 in ln ω, so its value is within ~1e-16 of a smooth local
/// peak, the level-set value is within 2·HINF_TOL = 2e-10 below the norm, and the two
/// evaluations of σ_max differ by ~1e-12 (measured), so 1e-9 leaves a factor 4. The
/// second case is the order-13 singular perturbation of the same controller, reported
/// at 1.048389 against 1.048967 (7.49 rad/s) even after reduce's state scaling.
#[test]
fn badly_scaled_closed_loops_find_their_flat_peaks() {
    use crate::reduce::Method;
    for (order, method, w_peak) in
        [(None, Method::Truncation, 8.94), (Some(13), Method::SingularPerturbation, f64::NAN)]
    {
        let cl = x_design_closed_loop(order, method);
        let h = hinf_norm(&cl).unwrap();
        let (grid, w_grid) = dense_grid_peak(&cl, 1e-3, 1e4, 20_000);
        assert!(
            (h.value - grid).abs() <= 1e-9 * grid,
            "{order:?} {method:?}: {h:?} vs grid {grid} at {w_grid}"
        );
        // Not below the grid either (both are values of σ_max; 1e-11: evaluation noise).
        assert!(h.value >= grid * (1.0 - 2e-10 - 1e-11), "{h:?} below the grid {grid}");
        if w_peak.is_finite() {
            assert!((h.value - 1.048240).abs() <= 1e-6 * 1.048240, "{h:?}");
            assert!((h.peak_rad_s - w_peak).abs() < 0.01, "{h:?}");
        }
    }
}

/// A diagonal similarity `T⁻¹AT`, `T⁻¹B`, `CT` with `T = diag(1e±6 …)` (not powers of 2,
/// so the balancing does not undo it exactly) leaves the transfer function and the norm
/// unchanged: the same value within 1e-9 relative (the two level-set answers are each
/// within 2e-10 of the norm; the rest is the roundoff of the scaled data, ~ε·κ of the
/// balanced form).
#[test]
fn diagonal_similarity_leaves_the_norm_unchanged() {
    for rel in ["c_rand20/sys.json", "e_c2d/sys.json", "e_c2d/sys_tustin_0.01.json"] {
        let sys = reference_system(rel);
        let n = sys.nstates();
        // t_i from 1e-6 to 1e6, alternating ends: 1e-6, 1e6·…, so neighbours differ most.
        let t: Vec<f64> = (0..n)
            .map(|i| {
                let e = 6.0 * (2.0 * i as f64 / (n - 1).max(1) as f64 - 1.0);
                10f64.powf(if i % 2 == 0 { e } else { -e })
            })
            .collect();
        let a = Mat::from_fn(n, n, |i, j| sys.a[(i, j)] * t[j] / t[i]);
        let b = Mat::from_fn(n, sys.ninputs(), |i, j| sys.b[(i, j)] / t[i]);
        let c = Mat::from_fn(sys.noutputs(), n, |i, j| sys.c[(i, j)] * t[j]);
        let scaled = ss(a, b, c, sys.d.clone(), sys.time);
        let (h0, h1) = (hinf_norm(&sys).unwrap(), hinf_norm(&scaled).unwrap());
        assert!((h0.value - h1.value).abs() <= 1e-9 * h0.value, "{rel}: {h0:?} vs {h1:?}");
    }
}

/// The grid check on the second-order resonance `ωn²/(s² + 2ζωn s + ωn²)`: [`grid_peak`]
/// finds the formula's peak `1/(2ζ√(1−ζ²))` to 1e-11 relative (the golden section stops at
/// 1e-9 in ln ω; the peak is smooth, so the value's error is of second order, far below the
/// ~1e-15 of one σ_max evaluation); [`hinf_norm_grid_checked`] is the larger of the two
/// values, and a `skip_above` below the level-set value returns that value untouched.
#[test]
fn grid_check_finds_the_resonance_and_never_lowers_the_norm() {
    for (wn, zeta) in [(25.0_f64, 0.05_f64), (3.0, 0.3), (1e3, 0.002)] {
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
        let b = Mat::from_row_slice(2, 1, &[0.0, wn * wn]);
        let c = Mat::from_row_slice(1, 2, &[1.0, 0.0]);
        let sys = ss(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous);
        let peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
        let g = grid_peak(&sys).unwrap();
        assert!((g - peak).abs() <= 1e-11 * peak, "ζ {zeta}: grid {g} vs {peak}");
        let level_set = hinf_norm(&sys).unwrap().value;
        let checked = hinf_norm_grid_checked(&sys, f64::INFINITY).unwrap();
        assert_eq!(checked, level_set.max(g));
        assert_eq!(hinf_norm_grid_checked(&sys, 0.5 * level_set).unwrap(), level_set);
    }
    // A static gain has no poles: its σ_max at ω = 0.
    let k = ss(
        Mat::zeros(0, 0),
        Mat::zeros(0, 2),
        Mat::zeros(1, 0),
        Mat::from_row_slice(1, 2, &[3.0, 4.0]),
        TimeBase::Continuous,
    );
    assert!((grid_peak(&k).unwrap() - 5.0).abs() <= 4.0 * EPS * 5.0);
    // Unstable: the level-set norm's own error, which the caller can tell apart.
    let u = ss(
        Mat::from_row_slice(1, 1, &[1.0]),
        Mat::identity(1, 1),
        Mat::identity(1, 1),
        Mat::zeros(1, 1),
        TimeBase::Continuous,
    );
    assert!(hinf_norm_grid_checked(&u, f64::INFINITY).unwrap_err().is_unstable());
}
