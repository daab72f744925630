//! Tests of [`crate::synth::hinf`] against SB10AD values and on the named failures.

use super::*;
use crate::error::Error;
use crate::linalg::Mat;
use crate::test_support::reference_json;

/// A plant from `tests/fixtures/reference/<name>/plant.json` (the reference layout: A, B, C,
/// D, dt, nmeas, ncon).
pub(crate) fn reference_plant(name: &str) -> GeneralizedPlant {
    let v = reference_json(&format!("{name}/plant.json"));
    let sys = crate::test_support::reference_system_of(&v);
    GeneralizedPlant {
        sys,
        nmeas: v["nmeas"].as_u64().unwrap() as usize,
        ncon: v["ncon"].as_u64().unwrap() as usize,
    }
}

/// A figure from `tests/fixtures/reference/<name>/<file>` at the JSON pointer `ptr`.
pub(crate) fn reference_number(name: &str, file: &str, ptr: &str) -> f64 {
    let v = reference_json(&format!("{name}/{file}"));
    v.pointer(ptr).and_then(|x| x.as_f64()).unwrap_or_else(|| panic!("{name}/{file}: {ptr}"))
}

/// γ_opt within 2e-4 relative of SB10AD's (slycot 0.7.1, bisection to 1e-9:
/// `out_hinf_tight.json: gamma_opt`), and the delivered controller verified.
fn check_reference(name: &str) -> HinfDesign {
    let p = reference_plant(name);
    let d = hinfsyn(&p, &HinfOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let want = reference_number(name, "out_hinf_tight.json", "/gamma_opt");
    let rel = (d.gamma - want).abs() / want;
    assert!(rel <= 2e-4, "{name}: γ_opt {} vs SB10AD {want} (rel {rel:.2e})", d.gamma);
    let lo = d.gamma_lower.expect("a bracket");
    assert!(
        lo <= want * (1.0 + 1e-9) && d.gamma >= want * (1.0 - 1e-9),
        "{name}: [{lo}, {}] ∌ {want}",
        d.gamma
    );
    assert!(d.closed_loop_max_pole < 0.0);
    assert!(d.closed_loop_norm <= d.gamma_delivered * (1.0 + 1e-3));
    d
}

/// The central controller at the reference's 1.1·γ_opt (`out_hinf.json: suboptimal`,
/// SB10AD at that γ, closed-loop norm by AB13DD): the same transfer function, so the
/// closed-loop norms agree to the norm computation's accuracy (1e-9 relative, taken 1e-7).
fn check_suboptimal(name: &str) {
    let p = reference_plant(name);
    let g = reference_number(name, "out_hinf.json", "/suboptimal/gamma");
    let want = reference_number(name, "out_hinf.json", "/suboptimal/closed_loop_hinf_norm");
    let (_, check) = hinf_controller_at(&p, g, &HinfOptions::default()).unwrap();
    let rel = (check.norm - want).abs() / want;
    assert!(rel < 1e-7, "{name}: ‖Fl(P, K)‖∞ {} vs {want} (rel {rel:.2e})", check.norm);
}

#[test]
fn suboptimal_controllers_match_sb10ad_closed_loop_norms() {
    for name in ["a_mixsens", "a_mixsens_wu1", "b_2dof_wuconst"] {
        check_suboptimal(name);
    }
}

/// The failure that `hinf_controller_at` reports for `gamma`.
fn failure_at(p: &GeneralizedPlant, gamma: f64) -> GammaFailure {
    match hinf_controller_at(p, gamma, &HinfOptions::default()) {
        Err(SynthError::Infeasible { failure, .. }) => failure,
        other => panic!("expected an infeasible γ = {gamma}, got {other:?}"),
    }
}

#[test]
fn gamma_below_the_d11_bound_is_named() {
    // a_mixsens: D11 = [W1(∞); 0] = [2/3; 0] (W1 = (s/1.5 + 10)/(s + 1e-3)), so no γ ≤ 2/3.
    let p = reference_plant("a_mixsens");
    let f = failure_at(&p, 0.5);
    match &f {
        GammaFailure::BelowD11Bound { bound, .. } => assert!((bound - 2.0 / 3.0).abs() < 1e-12),
        other => panic!("{other}"),
    }
    assert!(f.to_string().contains("feed-through from disturbances to errors"), "{f}");
}

#[test]
fn hamiltonian_eigenvalues_on_the_axis_are_named() {
    // b_2dof_wuconst at γ = 0.3 (γ_opt = 0.892): H∞ has imaginary eigenvalues.
    let f = failure_at(&reference_plant("b_2dof_wuconst"), 0.3);
    assert!(matches!(f, GammaFailure::HamiltonianOnAxis { which: Riccati::X, .. }), "{f}");
    assert!(f.to_string().contains("eigenvalues on the imaginary axis"), "{f}");
}

#[test]
fn indefinite_riccati_solution_is_named() {
    // b_2dof_wuconst at γ = 0.5: H∞ has a stabilizing solution, but it is indefinite.
    let f = failure_at(&reference_plant("b_2dof_wuconst"), 0.5);
    assert!(
        matches!(f, GammaFailure::NotPositiveSemidefinite { which: Riccati::X, min_eig, .. } if min_eig < 0.0),
        "{f}"
    );
    assert!(f.to_string().contains("not positive semidefinite"), "{f}");
}

/// ẋ = x + b1·w1 + u, z = [c1·x; u], y = x + w2 (D12 = [0; 1], D21 = [0 1] already
/// normalised, D11 = 0).
fn scalar_plant(b1: f64, c1: f64) -> GeneralizedPlant {
    let sys = StateSpace::new(
        Mat::from_row_slice(1, 1, &[1.0]),
        Mat::from_row_slice(1, 3, &[b1, 0.0, 1.0]),
        Mat::from_row_slice(3, 1, &[c1, 0.0, 1.0]),
        Mat::from_row_slice(3, 3, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
        TimeBase::Continuous,
    )
    .unwrap();
    GeneralizedPlant { sys, nmeas: 1, ncon: 1 }
}

#[test]
fn riccati_without_a_stabilizing_solution_is_named() {
    // Scalar X∞ equation 2X − g X² + c1² = 0 with g = 1 − γ⁻² b1² (B2B2ᵀ − γ⁻²B1B1ᵀ).
    // With b1 = 2 at γ = 2, g = 1 − 0.25·4 = 0 exactly in floating point, so
    // H∞ = [1 0; −1 −1]: eigenvalues ±1 (off the axis), the stable eigenvector is
    // [0; 1], U1 = 0: the only solution of 2X + 1 = 0 is X = −1/2, which leaves the
    // closed loop A − gX = 1 unstable, so no stabilizing X∞ exists. Dually c1 = 2
    // makes the filter's g = C2ᵀC2 − γ⁻²C1ᵀC1 = 0 and no stabilizing Y∞ exists.
    let f = failure_at(&scalar_plant(2.0, 1.0), 2.0);
    assert!(matches!(f, GammaFailure::NotStabilizing { which: Riccati::X, .. }), "{f}");
    assert!(f.to_string().contains("X∞") && f.to_string().contains("no stabilizing"), "{f}");
    let f = failure_at(&scalar_plant(1.0, 2.0), 2.0);
    assert!(matches!(f, GammaFailure::NotStabilizing { which: Riccati::Y, .. }), "{f}");
    assert!(f.to_string().contains("Y∞") && f.to_string().contains("no stabilizing"), "{f}");
}

#[test]
fn filter_riccati_not_semidefinite_is_named() {
    // The dual of indefinite_riccati_solution_is_named on the scalar plant: with c1 = 2
    // and γ = 1.9, the filter's g = 1 − 4/3.61 < 0, Y∞ = (1 + √(1 + g))/g < 0 (the
    // stabilizing root of 2Y − g Y² + 1 = 0), while X∞ (b1 = 1, g = 1 − 1/3.61 > 0)
    // exists and is positive.
    let f = failure_at(&scalar_plant(1.0, 2.0), 1.9);
    let g = 1.0 - 4.0 / (1.9f64 * 1.9);
    let y = (1.0 + (1.0 + g).sqrt()) / g;
    match &f {
        GammaFailure::NotPositiveSemidefinite { which: Riccati::Y, min_eig, .. } => {
            assert!((min_eig - y).abs() <= 1e-10 * y.abs(), "Y∞ = {min_eig}, expected {y}")
        }
        other => panic!("{other}"),
    }
    assert!(f.to_string().contains("Y∞") && f.to_string().contains("not positive"), "{f}");
}

#[test]
fn coupling_condition_is_named() {
    // ẋ = x + w1 + u, z = [x; u], y = x + w2: X∞ = Y∞ = (1 + √(2 − γ⁻²))/(1 − γ⁻²) (the
    // scalar Riccati equation 2X − (1 − γ⁻²)X² + 1 = 0), both ≥ 0, but at γ = 1.5
    // ρ(X∞Y∞) = X∞² ≈ 16.3 ≥ γ² = 2.25.
    let sys = StateSpace::new(
        Mat::from_row_slice(1, 1, &[1.0]),
        Mat::from_row_slice(1, 3, &[1.0, 0.0, 1.0]),
        Mat::from_row_slice(3, 1, &[1.0, 0.0, 1.0]),
        Mat::from_row_slice(3, 3, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
        TimeBase::Continuous,
    )
    .unwrap();
    let p = GeneralizedPlant { sys, nmeas: 1, ncon: 1 };
    let f = failure_at(&p, 1.5);
    let g2inv: f64 = 1.0 / 2.25;
    let x = (1.0 + (2.0 - g2inv).sqrt()) / (1.0 - g2inv);
    match &f {
        GammaFailure::SpectralRadius { rho, .. } => {
            assert!((rho - x * x).abs() < 1e-10 * x * x, "ρ = {rho}, expected {}", x * x)
        }
        other => panic!("{other}"),
    }
    assert!(
        f.to_string().contains("coupling condition") && f.to_string().contains("ρ(X∞Y∞)"),
        "{f}"
    );
    // And the γ-iteration still finds the optimum of this plant: with X∞ = Y∞ = X(γ),
    // γ_opt solves X(γ) = γ.
    let d = hinfsyn(&p, &HinfOptions::default()).unwrap();
    let xg = |g: f64| {
        let t = 1.0 - 1.0 / (g * g);
        (1.0 + (1.0 + t).sqrt()) / t
    };
    assert!(xg(d.gamma) < d.gamma * (1.0 + 1e-12), "X(γ_opt) ≤ γ_opt");
    let lo = d.gamma_lower.unwrap();
    assert!(xg(lo) >= lo * (1.0 - 1e-12), "X(γ_lower) ≥ γ_lower");
}

#[test]
fn infeasible_up_to_gamma_max_is_a_verdict_with_the_condition() {
    let p = reference_plant("a_mixsens");
    let o = HinfOptions { gamma_max: Some(0.8), ..HinfOptions::default() };
    let e = hinfsyn(&p, &o).unwrap_err();
    assert!(matches!(e, SynthError::Infeasible { gamma_max, .. } if gamma_max == 0.8), "{e}");
    assert!(matches!(Error::from(e.clone()), Error::Verdict(_)));
    // The verdict carries the kernel's typed error to the top, its numbers intact, and a
    // file attached in front keeps it.
    let top = Error::from(e.clone()).at_file("design.json");
    assert_eq!(top.cause_as::<SynthError>(), Some(&e));
    assert_eq!(top.to_string(), format!("design.json: {e}"));
    assert!(e.to_string().contains("no H∞ controller with γ ≤ 0.8"), "{e}");
}

#[test]
fn d22_is_removed_by_loop_shifting_and_restored_in_the_controller() {
    // a_mixsens with D22 = 0.5: Fl(P, K) must still be stable with the same γ_opt, since
    // K = K0 (I + D22 K0)⁻¹ gives the same closed loop as K0 with D22 = 0.
    let mut p = reference_plant("a_mixsens");
    p.sys.d[(2, 1)] = 0.5;
    let d = hinfsyn(&p, &HinfOptions::default()).unwrap();
    let want = reference_number("a_mixsens", "out_hinf_tight.json", "/gamma_opt");
    assert!((d.gamma - want).abs() <= 2e-4 * want, "{}", d.gamma);
    assert!(d.closed_loop_norm <= d.gamma_delivered * (1.0 + 1e-3));
}

/// `P(α s)` in the state coordinates `x = T x̃`, `T = diag(t)`: `(T⁻¹AT/α, T⁻¹B/α, CT, D)`.
fn rescaled(p: &GeneralizedPlant, alpha: f64, t: &[f64]) -> GeneralizedPlant {
    let n = p.sys.nstates();
    let tm = Mat::from_diagonal(&nalgebra::DVector::from_column_slice(t));
    let ti = Mat::from_diagonal(&nalgebra::DVector::from_iterator(n, t.iter().map(|v| 1.0 / v)));
    let sys = StateSpace::new(
        &ti * &p.sys.a * &tm / alpha,
        &ti * &p.sys.b / alpha,
        &p.sys.c * &tm,
        p.sys.d.clone(),
        TimeBase::Continuous,
    )
    .unwrap();
    GeneralizedPlant { sys, ..p.clone() }
}

/// Issue 17 E: γ_opt must not depend on the time unit or the state coordinates. On main
/// at 183b145, a_mixsens with x₁ in units 1e-4 gave γ = 0.93273 (+1 %, silently), and
/// with the states scaled by (1, 1e4, 1e8, 1e-4) it was refused as "(A, B2) not
/// stabilizable: mode λ = 0" (the mode is −0.001). Every reference plant, under time
/// scaling by 10^±3 and diagonal similarities up to 1e±8 (each state alone, and
/// mixed), gives the unscaled γ within the bisection tolerance, and that γ within 2e-4 of
/// SB10AD's (`out_hinf_tight.json`).
#[test]
fn gamma_is_the_same_in_every_time_unit_and_state_coordinates() {
    let o = HinfOptions::default();
    for name in ["a_mixsens", "a_mixsens_wu1", "b_2dof_wuconst"] {
        let p = reference_plant(name);
        let n = p.sys.nstates();
        let want = reference_number(name, "out_hinf_tight.json", "/gamma_opt");
        let base = hinfsyn(&p, &o).unwrap().gamma;
        assert!((base - want).abs() <= 2e-4 * want, "{name}: {base} vs SB10AD {want}");
        let mut cases: Vec<(f64, Vec<f64>)> =
            [1e-3, 1e-1, 10.0, 1e3].iter().map(|&a| (a, vec![1.0; n])).collect();
        for i in 0..n {
            for f in [1e-8, 1e-4, 1e4, 1e8] {
                let mut t = vec![1.0; n];
                t[i] = f;
                cases.push((1.0, t));
            }
        }
        let mixed: Vec<f64> = (0..n).map(|i| [1.0, 1e4, 1e8, 1e-4][i % 4]).collect();
        cases.push((1.0, mixed.clone()));
        cases.push((1e3, mixed));
        for (alpha, t) in cases {
            let d = hinfsyn(&rescaled(&p, alpha, &t), &o)
                .unwrap_or_else(|e| panic!("{name} α = {alpha}, T = {t:?}: {e}"));
            assert!(
                (d.gamma - base).abs() <= o.gamma_tol_rel * base,
                "{name} α = {alpha}, T = {t:?}: γ {} vs {base}",
                d.gamma
            );
            assert!(d.closed_loop_max_pole < 0.0);
        }
    }
}

/// RobustAndOptimalControl.jl's DC-servo example (hinfsynthesize test): G = 11.2/((s +
/// 0.12)(s + 1e-5)) (the integrator moved to −1e-5), WS = (s/1.5 + 20)/(s + 2e-7), WU = 1,
/// the S/KS plant z = [WS e; u], y = e = w − G u. Zeros of P21 at −2e-7, −1e-5, −0.12.
fn dc_servo() -> GeneralizedPlant {
    let (ws0, ws_pole) = (1.0 / 1.5, 20.0 * 1e-8);
    let sys = StateSpace::new(
        Mat::from_row_slice(3, 3, &[-0.12, 0.0, 0.0, 1.0, -1e-5, 0.0, 0.0, -11.2, -ws_pole]),
        Mat::from_row_slice(3, 2, &[0.0, 1.0, 0.0, 0.0, 1.0, 0.0]),
        Mat::from_row_slice(
            3,
            3,
            &[0.0, -11.2 * ws0, 20.0 - ws_pole * ws0, 0.0, 0.0, 0.0, 0.0, -11.2, 0.0],
        ),
        Mat::from_row_slice(3, 2, &[ws0, 0.0, 0.0, 1.0, 1.0, 0.0]),
        TimeBase::Continuous,
    )
    .unwrap();
    GeneralizedPlant { sys, nmeas: 1, ncon: 1 }
}

/// Issue 17 D: on main at 183b145 the DC servo was refused ("P21 has a transmission zero
/// on the imaginary axis at ω = 0", the axis test absolute for small |λ|) and solved with
/// time scaled by 10. SB10AD (slycot 0.7.1, `sb10ad(…, gtol=1e-9)` on this plant built
/// with python-control 0.10.2) gives γ_opt = 4.463187665 at α = 1 and 4.46318768 ± 2e-8
/// at α = 1e-3 … 1e3.
#[test]
fn dc_servo_with_its_integrator_off_the_axis_is_solved_in_every_time_unit() {
    let want = 4.463187665;
    let o = HinfOptions::default();
    let p = dc_servo();
    for alpha in [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3] {
        let d = hinfsyn(&rescaled(&p, alpha, &[1.0; 3]), &o)
            .unwrap_or_else(|e| panic!("α = {alpha}: {e}"));
        let lo = d.gamma_lower.unwrap();
        assert!(lo <= want && want <= d.gamma, "α = {alpha}: [{lo}, {}] ∌ {want}", d.gamma);
        assert!(d.gamma - lo <= o.gamma_tol_rel * d.gamma);
        assert!(d.closed_loop_norm <= d.gamma_delivered * (1.0 + 1e-3));
    }
}

/// Issue 17 F, python-control's hinfsyn test plant (robust_test.py): ẋ = −x + w + u,
/// z = x + u, y = x + w. Its closed loop can be made zero (γ_opt = 0: SB10AD returns
/// 5e-10, its bisection's end) by K = −1/(s + 3) (Octave's and SB10AD's controller, in
/// that test). On main at 183b145 the halving stopped at 7.07e-6, recorded as infeasible
/// because "the Hamiltonian has eigenvalues on the imaginary axis (min |Re λ| = 2.0)":
/// the Hamiltonian [−2, γ⁻²; 0, 2] with Q = 0, whose G block set the scale of the
/// solver's relative test.
#[test]
fn gamma_opt_zero_is_reported_as_zero_not_as_an_axis_eigenvalue() {
    let sys = StateSpace::new(
        Mat::from_row_slice(1, 1, &[-1.0]),
        Mat::from_row_slice(1, 2, &[1.0, 1.0]),
        Mat::from_row_slice(2, 1, &[1.0, 1.0]),
        Mat::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]),
        TimeBase::Continuous,
    )
    .unwrap();
    let p = GeneralizedPlant { sys, nmeas: 1, ncon: 1 };
    for (alpha, t) in [(1.0, 1.0), (1e3, 1.0), (1e-3, 1e8)] {
        let d = hinfsyn(&rescaled(&p, alpha, &[t]), &HinfOptions::default()).unwrap();
        assert_eq!(d.gamma_lower, None, "α = {alpha}: {:?}", d.iterations);
        assert!(d.gamma <= 1e-7, "{}", d.gamma);
        assert!(d.warnings.iter().any(|w| w.contains("zero to working precision")));
        assert!(d.iterations.iter().all(|s| matches!(s.outcome, GammaOutcome::Feasible { .. })));
        // The plant is P0(α s), so K(s) = K0(α s) = −1/(α s + 3) (at s real, ≥ 0).
        let k = &d.controller;
        let ks = |s: f64| k.c[(0, 0)] * k.b[(0, 0)] / (s - k.a[(0, 0)]) + k.d[(0, 0)];
        for s in [0.0, 1.0, 5.0] {
            let want = -1.0 / (alpha * s + 3.0);
            assert!((ks(s) - want).abs() <= 1e-9 * want.abs(), "α = {alpha}: K({s}) = {}", ks(s));
        }
        assert!(d.closed_loop_norm <= 1e-12, "{}", d.closed_loop_norm);
    }
}

/// Issue 17 F: a true integrator in P21 (a_mixsens with W1's pole moved from −1e-3 to
/// 0: the state that the measurement e does not see) was refused on main at 183b145 as
/// "(C2, A) is not detectable: λ = 0", whose hint is about unstable weights in general;
/// its structural reason is P21 losing rank at ω = 0 (SB10AD's INFO = 2), a pole of the
/// performance weight that the measurement does not see.
#[test]
fn an_integrator_the_measurements_do_not_see_is_a_p21_zero_at_dc() {
    let mut p = reference_plant("a_mixsens");
    assert_eq!(p.sys.a[(0, 0)], -0.001);
    p.sys.a[(0, 0)] = 0.0;
    for alpha in [1e-3, 1.0, 1e3] {
        let e = hinfsyn(&rescaled(&p, alpha, &[1.0, 1e4, 1.0, 1e-4]), &HinfOptions::default())
            .unwrap_err();
        match &e {
            SynthError::P21ZeroOnAxis { omega_rad_s, unmeasured_mode: true } => {
                assert!(omega_rad_s.abs() < 1e-9, "{e}")
            }
            other => panic!("α = {alpha}: expected P21ZeroOnAxis, got {other}"),
        }
        let Error::Input(ie) = Error::from(e) else { panic!("bad input") };
        assert!(ie.hint.unwrap().contains("performance (error) weight"));
    }
}

/// σ̄(Π⊥(jω) P11(jω)), Π⊥ = I − P12 (P12ᴴP12)⁻¹ P12ᴴ the projection on the errors that
/// the controls cannot reach at ω: for every controller T_zw(jω) = P11 + P12·Q·P21 for
/// some Q, and Π⊥ T_zw = Π⊥ P11, so ‖T_zw‖∞ ≥ this at every ω (the Parrott row bound;
/// it is also where the Hamiltonian H∞ has the eigenvalue jω: det Φγ(jω) = 0 with
/// Φγ = [P11 P12]ᴴ[P11 P12] − diag(γ²I, 0) means γ = σᵢ(Π⊥P11(jω))). From the
/// frequency response alone, independent of the Riccati algebra.
fn row_parrott_bound(p: &GeneralizedPlant, omega_rad_s: f64) -> f64 {
    let (p1, m1) = (p.sys.noutputs() - p.nmeas, p.sys.ninputs() - p.ncon);
    let g = &crate::lti::freq::freqresp(&p.sys, &[omega_rad_s])[0];
    let p11 = g.view((0, 0), (p1, m1)).into_owned();
    let p12 = g.view((0, m1), (p1, p.ncon)).into_owned();
    let gram = (p12.adjoint() * &p12).try_inverse().expect("P12(jω) has full column rank");
    let proj =
        nalgebra::DMatrix::<nalgebra::Complex<f64>>::identity(p1, p1) - &p12 * gram * p12.adjoint();
    (proj * p11).singular_values().max()
}

/// The bug this test is named after: on `tests/fixtures/gp_belts08.json` (the Fig. 5.4
/// plant of a lightly damped design, 19 states, handed over in debug/; see
/// tests/fixtures/README.md) hinfsyn at 3823d03 reported γ_opt = 0.894096 (bracket
/// [0.894020, 0.894096]), and the central controllers at 1.05, 1.1 and 1.2·γ_opt gave
/// ‖Fl(P, K)‖∞ = 1.1858, 1.1837, 1.1827, so they were delivered only at 1.4·γ_opt
/// with a warning. The Hamiltonian H∞ has a pair of eigenvalues on the axis for every
/// γ below 1.18262 (at γ = 1: ±j26.675, ±j29.003 rad/s, Re λ ≈ 1e-34 in 40-digit mpmath,
/// κ(λ) ≈ 4e7–5e8 in the balanced Hamiltonian), computed at |Re λ| up to about 90 times the
/// fixed boundary tolerance 1e-10·‖H‖, with one pair on each side so that the count of
/// stable eigenvalues came out right. γ_opt is the Parrott row bound
/// max_ω σ̄(Π⊥P11(jω)) = 1.1826228 at 27.8733 rad/s (numpy 2.4.6, bounded scalar search;
/// [`row_parrott_bound`] recomputes it here), below which no controller exists, and no
/// more than 1.18262285: SB10AD's central controller at γ = 1.1826 (slycot 0.7.1, JOB =
/// 4) gives a stable closed loop of norm 1.18262285 (AB13DD, tol 1e-12). So γ_opt must
/// come out within the bisection tolerance of 1.182623, and the controller at
/// 1.05·γ_opt must verify without the margin retry.
#[test]
fn gp_belts08_gamma_is_not_below_the_parrott_bound() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gp_belts08.json");
    let (p, _, _) = crate::io::statespace::read_generalized_plant(std::path::Path::new(path))
        .unwrap_or_else(|e| panic!("{path}: {e}"));
    let bound =
        (0..=150).map(|i| row_parrott_bound(&p, 27.80 + 1e-3 * i as f64)).fold(0.0, f64::max);
    assert!((bound - 1.1826228).abs() <= 1e-6, "Parrott bound {bound}");
    let upper = 1.18262285;
    let o = HinfOptions::default();
    let d = hinfsyn(&p, &o).unwrap();
    let lo = d.gamma_lower.expect("a bracket");
    assert!(d.gamma >= bound, "γ_opt {} below the lower bound {bound}", d.gamma);
    assert!(lo <= upper, "γ_lower {lo} above an achieved closed-loop norm {upper}");
    assert!(d.gamma - lo <= o.gamma_tol_rel * d.gamma, "[{lo}, {}]", d.gamma);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert!((d.gamma_delivered - 1.05 * d.gamma).abs() <= 1e-12 * d.gamma);
    assert!(d.closed_loop_max_pole < 0.0);
    assert!(d.closed_loop_norm <= d.gamma_delivered * (1.0 + o.verify_tol_rel));
    // No controller beats the bound: a check of the verification's norm as well.
    assert!(d.closed_loop_norm >= bound * (1.0 - 1e-9), "{}", d.closed_loop_norm);
    // The steps below γ_opt fail because H∞ has eigenvalues on the axis, and where the
    // fixed tolerance did not see them, their own error bound did.
    let below: Vec<_> = d.iterations.iter().filter(|s| s.gamma < bound).collect();
    assert!(!below.is_empty());
    for s in &below {
        match &s.outcome {
            GammaOutcome::Infeasible(GammaFailure::HamiltonianOnAxis {
                which: Riccati::X, ..
            }) => {}
            other => panic!("γ = {}: {other:?}", s.gamma),
        }
    }
    assert!(below.iter().any(|s| matches!(
        &s.outcome,
        GammaOutcome::Infeasible(GammaFailure::HamiltonianOnAxis { condition: Some(k), .. }) if *k > 1e6
    )));
    // The same verdicts in other time units and state coordinates.
    let n = p.sys.nstates();
    let mixed: Vec<f64> = (0..n).map(|i| [1.0, 1e4, 1e8, 1e-4][i % 4]).collect();
    for (alpha, t) in [(1e-3, vec![1.0; n]), (1e3, vec![1.0; n]), (1.0, mixed)] {
        let e = hinfsyn(&rescaled(&p, alpha, &t), &o)
            .unwrap_or_else(|e| panic!("α = {alpha}, T = {t:?}: {e}"));
        assert!(
            (e.gamma - d.gamma).abs() <= o.gamma_tol_rel * d.gamma,
            "α = {alpha}, T = {t:?}: γ {} vs {}",
            e.gamma,
            d.gamma
        );
        assert!(e.warnings.is_empty(), "α = {alpha}: {:?}", e.warnings);
    }
}

#[test]
fn a_mixsens_gamma_opt_matches_sb10ad() {
    check_reference("a_mixsens");
}

#[test]
fn a_mixsens_wu1_gamma_opt_matches_sb10ad() {
    check_reference("a_mixsens_wu1");
}

#[test]
fn b_2dof_wuconst_gamma_opt_matches_sb10ad() {
    check_reference("b_2dof_wuconst");
}

#[cfg(test)]
mod timing {
    use super::super::*;
    use super::reference_plant;

    /// Median wall time of the γ-iteration to 1e-4 (and of the whole `hinfsyn`) on
    /// `b_2dof_wuconst` (the acceptance's speed figure, ≤ 10 ms). Run on demand:
    /// `cargo test --release --lib synth::hinf::tests::timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn b_2dof_wuconst_gamma_iteration_median() {
        let p = reference_plant("b_2dof_wuconst");
        let o = HinfOptions::default();
        let median = |f: &dyn Fn()| {
            let mut t: Vec<f64> = (0..51)
                .map(|_| {
                    let s = std::time::Instant::now();
                    f();
                    s.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        };
        let iter_ms = median(&|| {
            let prep = prepare(&p, &o).unwrap();
            gamma_iteration(&prep, &o).unwrap();
        });
        let full_ms = median(&|| {
            hinfsyn(&p, &o).unwrap();
        });
        eprintln!("b_2dof_wuconst: γ-iteration median {iter_ms:.3} ms, hinfsyn (with delivery and verification) {full_ms:.3} ms");
    }
}
