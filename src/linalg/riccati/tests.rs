//! Tests of [`crate::linalg::riccati`] against SB02MD / SB02OD reference solutions and by
//! residuals.

use super::*;
use crate::linalg::{Mat, EPS};
use crate::test_support::{reference_json, SplitMix64};
use nalgebra::Complex;
use refine::NEWTON_STEPS;

fn reference(name: &str) -> serde_json::Value {
    reference_json(&format!("f_riccati/{name}"))
}

fn mat(v: &serde_json::Value) -> Mat {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn rel(a: &Mat, b: &Mat) -> f64 {
    (a - b).norm() / b.norm()
}

/// Largest distance from each computed pole to the nearest reference pole, relative to
/// the largest modulus.
fn pole_distance(poles: &[Complex<f64>], re: &[f64], im: &[f64]) -> f64 {
    assert_eq!(poles.len(), re.len());
    let scale = poles.iter().map(|l| l.norm()).fold(0.0, f64::max);
    poles
        .iter()
        .map(|l| {
            re.iter()
                .zip(im)
                .map(|(&r, &i)| (l - Complex::new(r, i)).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
        / scale
}

/// Checks against scipy 1.17.1 `solve_continuous_are` / `solve_discrete_are` (reference
/// README; SLICOT SB02MD/SG02AD agree to 5e-15 … 1e-11 relative).
fn check_reference(input: &str, output: &str, discrete: bool) {
    let inp = reference(input);
    let out = reference(output);
    let (a, b, q, r) = (mat(&inp["A"]), mat(&inp["B"]), mat(&inp["Q"]), mat(&inp["R"]));
    let s = inp.get("S").map(mat);
    let sol = if discrete {
        dare_schur(&a, &b, &q, &r, s.as_ref())
    } else {
        care_schur(&a, &b, &q, &r, s.as_ref())
    }
    .unwrap();
    let ex = rel(&sol.x, &mat(&out["X"]));
    let ek = rel(&sol.gain, &mat(&out["K"]));
    let re: Vec<f64> = serde_json::from_value(out["closed_loop_eigs"]["re"].clone()).unwrap();
    let im: Vec<f64> = serde_json::from_value(out["closed_loop_eigs"]["im"].clone()).unwrap();
    let ep = pole_distance(&sol.closed_loop_poles, &re, &im);
    assert!(ex <= 1e-10, "{input}: X relative error {ex:.3e}");
    assert!(ek <= 1e-10, "{input}: K relative error {ek:.3e}");
    assert!(ep <= 1e-10, "{input}: closed-loop poles relative error {ep:.3e}");
    assert!(sol.residual_rel <= 1e-12, "{input}: residual {:.3e}", sol.residual_rel);
    assert_eq!(sol.x, sol.x.transpose());
}

#[test]
fn care_matches_reference() {
    check_reference("care.json", "out_care.json", false);
}

#[test]
fn care_cross_term_matches_reference() {
    check_reference("care_cross.json", "out_care_cross.json", false);
}

#[test]
fn dare_matches_reference() {
    check_reference("dare.json", "out_dare.json", true);
}

/// A random stabilizable/detectable problem: `A = M/sqrt(n/3) − shift·I` with `M` uniform
/// in [−1, 1] (circular law: spectrum ≈ the disk of radius 1 about −shift, about a third
/// of the modes unstable for shift = 0.3), B (n × m) and C (n/2 × n) generic, so
/// controllable and observable with probability 1; Q = CᵀC, R = DᵀD + I, S = CᵀD or 0
/// (then [Q S; Sᵀ R] ≥ 0).
fn random_problem(rng: &mut SplitMix64, n: usize, m: usize, shift: f64, cross: bool) -> [Mat; 5] {
    let a = rng.matrix(n, n) / (n as f64 / 3.0).sqrt() - Mat::identity(n, n) * shift;
    let b = rng.matrix(n, m);
    let c = rng.matrix(n.div_ceil(2), n);
    let d = rng.matrix(n.div_ceil(2), m);
    let q = c.transpose() * &c;
    let r = d.transpose() * &d + Mat::identity(m, m);
    let s = if cross { c.transpose() * &d } else { Mat::zeros(n, m) };
    [a, b, q, r, s]
}

/// Sizes (n, m, cross term) of the random cases: m ≈ n/4 inputs, and two with few inputs
/// (ill-conditioned: small rcond(U1), large ‖X‖), where the Newton step matters.
const RANDOM_CASES: [(usize, usize, bool); 8] = [
    (1, 1, false),
    (3, 1, true),
    (10, 3, true),
    (30, 8, false),
    (60, 15, true),
    (100, 25, true),
    (60, 3, false),
    (100, 5, true),
];

#[test]
fn random_care_residuals() {
    let mut rng = SplitMix64(21);
    for &(n, m, cross) in &RANDOM_CASES {
        let [a, b, q, r, s] = random_problem(&mut rng, n, m, 0.3, cross);
        let sol = care_schur(&a, &b, &q, &r, Some(&s)).unwrap();
        assert!(sol.residual_rel <= 1e-11, "CARE n={n}: residual {:.3e}", sol.residual_rel);
        assert!(sol.closed_loop_poles.iter().all(|l| l.re < 0.0));
        assert!(sol.rcond > 0.0 && sol.rcond <= 1.0);
        assert_eq!(sol.x, sol.x.transpose());
    }
}

#[test]
fn random_dare_residuals() {
    let mut rng = SplitMix64(22);
    for &(n, m, cross) in &RANDOM_CASES {
        // Spectrum ≈ disk of radius 1.2 about 0: some modes outside the unit circle.
        let [a, b, q, r, s] = random_problem(&mut rng, n, m, 0.0, cross);
        let a = a * 1.2;
        let sol = dare_schur(&a, &b, &q, &r, Some(&s)).unwrap();
        assert!(sol.residual_rel <= 1e-11, "DARE n={n}: residual {:.3e}", sol.residual_rel);
        assert!(sol.closed_loop_poles.iter().all(|l| l.norm() < 1.0));
        assert_eq!(sol.x, sol.x.transpose());
    }
}

/// Both DARE routes (symplectic matrix and Cayley-transformed pencil) reproduce the
/// scipy reference of `dare.json` to 1e-10, with and without Newton refinement.
#[test]
fn dare_routes_agree_on_reference() {
    let inp = reference("dare.json");
    let xref = mat(&reference("out_dare.json")["X"]);
    let (a, b, q, r) = (mat(&inp["A"]), mat(&inp["B"]), mat(&inp["Q"]), mat(&inp["R"]));
    for route in [DareRoute::Symplectic, DareRoute::Cayley] {
        for steps in [0, NEWTON_STEPS] {
            let sol = dare_schur_steps(&a, &b, &q, &r, None, steps, route).unwrap();
            let e = rel(&sol.x, &xref);
            assert!(e <= 1e-10, "{route:?}, {steps} steps: X error {e:.3e}");
            assert!(sol.residual_rel <= 1e-12, "{route:?}: residual {:.3e}", sol.residual_rel);
        }
    }
}

/// A discrete plant with input delays (A singular: SB02MD's symplectic matrix cannot be
/// formed) is solved through the Cayley-transformed pencil.
#[test]
fn dare_with_singular_a() {
    let mut rng = SplitMix64(23);
    for &(n, m) in &[(4usize, 1usize), (20, 3), (50, 10)] {
        let [mut a, b, q, r, s] = random_problem(&mut rng, n, m, 0.0, false);
        // Two zero columns: a double eigenvalue at 0 (delay states).
        a.column_mut(0).fill(0.0);
        a.column_mut(n / 2).fill(0.0);
        let a = a * 1.2;
        let sol = dare_schur(&a, &b, &q, &r, Some(&s)).unwrap();
        assert!(sol.residual_rel <= 1e-11, "n={n}: residual {:.3e}", sol.residual_rel);
        assert!(sol.closed_loop_poles.iter().all(|l| l.norm() < 1.0));
        let e = dare_schur_steps(&a, &b, &q, &r, Some(&s), 2, DareRoute::Symplectic);
        assert!(matches!(e, Err(RiccatiError::SingularA { .. })), "{e:?}");
    }
}

/// Badly scaled data: the reference CARE and DARE in state coordinates `x' = T x`,
/// `T = diag(1e3, 1, 1e-2, 1e2)`, with `Q` and `R` scaled by 1e4 (the same
/// problem up to a factor 1e4 on X): `X' = 1e4·T⁻ᵀ X T⁻¹` must follow.
#[test]
fn badly_scaled_reference_problems() {
    let t = Mat::from_diagonal(&nalgebra::DVector::from_vec(vec![1e3, 1.0, 1e-2, 1e2]));
    let ti = t.clone().try_inverse().unwrap();
    for (input, output, discrete) in
        [("care.json", "out_care.json", false), ("dare.json", "out_dare.json", true)]
    {
        let inp = reference(input);
        let xref = mat(&reference(output)["X"]);
        let (a, b, q, r) = (mat(&inp["A"]), mat(&inp["B"]), mat(&inp["Q"]), mat(&inp["R"]));
        let a2 = &t * &a * &ti;
        let b2 = &t * &b;
        let q2 = ti.transpose() * &q * &ti * 1e4;
        let r2 = &r * 1e4;
        let sol = if discrete {
            dare_schur(&a2, &b2, &q2, &r2, None)
        } else {
            care_schur(&a2, &b2, &q2, &r2, None)
        }
        .unwrap();
        let back = t.transpose() * &sol.x * &t / 1e4;
        let e = rel(&back, &xref);
        println!("{input} scaled: X error {e:.2e}, residual {:.2e}", sol.residual_rel);
        assert!(sol.residual_rel <= 1e-12, "{input}: residual {:.3e}", sol.residual_rel);
        assert!(e <= 1e-10, "{input}: X error {e:.3e}");
    }
}

fn is_no_stabilizing_solution(e: &RiccatiError) -> bool {
    matches!(
        e,
        RiccatiError::EigenvaluesOnBoundary { .. }
            | RiccatiError::SingularU1 { .. }
            | RiccatiError::StableSubspaceDimension { .. }
            | RiccatiError::NotStabilizing { .. }
    )
}

#[test]
fn undetectable_mode_on_the_axis_has_no_stabilizing_solution() {
    // Oscillator ẍ = −x + u with Q = 0: the modes ±i are unobservable, so the Hamiltonian
    // has eigenvalues on the imaginary axis.
    let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    let b = Mat::from_row_slice(2, 1, &[0.0, 1.0]);
    let q = Mat::zeros(2, 2);
    let r = Mat::identity(1, 1);
    let e = care_schur(&a, &b, &q, &r, None).unwrap_err();
    assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
    // An integrator with an undetectable mode at 0 and a stable mode.
    let a = Mat::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
    let b = Mat::from_row_slice(2, 1, &[1.0, 1.0]);
    let q = Mat::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
    let e = care_schur(&a, &b, &q, &r, None).unwrap_err();
    assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
    // Discrete: a rotation (|λ| = 1) that is not observed.
    let (c, s) = (0.6_f64, 0.8_f64);
    let a = Mat::from_row_slice(2, 2, &[c, -s, s, c]);
    let e = dare_schur(&a, &b, &Mat::zeros(2, 2), &r, None).unwrap_err();
    assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
    // The error maps to a numerical breakdown (exit 3) that carries the typed error.
    let top = crate::Error::from(e.clone()).context("plant.json");
    assert_eq!(top.exit_code(), 3);
    assert_eq!(top.cause_as::<RiccatiError>(), Some(&e));
    assert!(top.cause_as::<crate::lti::norms::NormError>().is_none());
    assert_eq!(top.to_string(), format!("numerical breakdown: plant.json: {e}"));
    let source = std::error::Error::source(&top).and_then(std::error::Error::source);
    assert_eq!(source.map(|s| s.to_string()), Some(e.to_string()));
}

#[test]
fn unstabilizable_mode_has_no_stabilizing_solution() {
    // Mode at +1 not reachable from u.
    let a = Mat::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    let b = Mat::from_row_slice(2, 1, &[0.0, 1.0]);
    let q = Mat::identity(2, 2);
    let r = Mat::identity(1, 1);
    let e = care_schur(&a, &b, &q, &r, None).unwrap_err();
    assert!(is_no_stabilizing_solution(&e), "{e}");
    let a = Mat::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.5]);
    let e = dare_schur(&a, &b, &q, &r, None).unwrap_err();
    assert!(is_no_stabilizing_solution(&e), "{e}");
}

#[test]
fn bad_data_is_a_typed_input_error() {
    let a = Mat::identity(2, 2);
    let b = Mat::from_row_slice(2, 1, &[1.0, 1.0]);
    let q = Mat::identity(2, 2);
    let r = Mat::identity(1, 1);
    let e = care_schur(&a, &Mat::zeros(3, 1), &q, &r, None).unwrap_err();
    assert!(matches!(e, RiccatiError::DimensionMismatch { name: "B", .. }), "{e}");
    let e = care_schur(&a, &b, &q, &Mat::identity(2, 2), None).unwrap_err();
    assert!(matches!(e, RiccatiError::DimensionMismatch { name: "R", .. }), "{e}");
    let mut qn = q.clone();
    qn[(0, 1)] = f64::NAN;
    let e = care_schur(&a, &b, &qn, &r, None).unwrap_err();
    assert!(matches!(e, RiccatiError::NonFinite { name: "Q", row: 0, col: 1, .. }), "{e}");
    let e = care_schur(&a, &b, &q, &Mat::zeros(1, 1), None).unwrap_err();
    assert!(matches!(e, RiccatiError::SingularR { .. }), "{e}");
    let qa = Mat::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]);
    let e = dare_schur(&a, &b, &qa, &r, None).unwrap_err();
    assert!(matches!(e, RiccatiError::NotSymmetric { name: "Q", .. }), "{e}");
    assert_eq!(crate::Error::from(e).exit_code(), 2);
    // Â = diag(0, −1) singular and, with G = 0 and Q = 0, M + L = diag(1, 0, 1, 0) too.
    let a_sing = Mat::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
    let e = dare_schur(&a_sing, &Mat::zeros(2, 1), &Mat::zeros(2, 2), &r, None).unwrap_err();
    assert!(matches!(e, RiccatiError::SingularA { .. }), "{e}");
    let e = hamiltonian_stabilizing_solution(&Mat::identity(3, 3)).unwrap_err();
    assert!(matches!(e, RiccatiError::DimensionMismatch { name: "H", .. }), "{e}");
    let e = hamiltonian_stabilizing_solution(&Mat::identity(4, 4)).unwrap_err();
    assert!(matches!(e, RiccatiError::NotHamiltonian { .. }), "{e}");
}

/// H∞-type Hamiltonian `[A, γ⁻²B1B1ᵀ − B2B2ᵀ; −C1ᵀC1, −Aᵀ]` (Zhou–Doyle–Glover §16.8):
/// for large γ X∞ exists; for small γ the γ-iteration must see a typed error.
fn hinf_hamiltonian(rng: &mut SplitMix64, n: usize, gamma: f64) -> Mat {
    let a = rng.matrix(n, n) * (2.0 / (n as f64).sqrt()) - Mat::identity(n, n);
    let b1 = rng.matrix(n, 2);
    let b2 = rng.matrix(n, 2);
    let c1 = rng.matrix(3, n);
    let g = &b2 * b2.transpose() - &b1 * b1.transpose() / (gamma * gamma);
    let q = c1.transpose() * &c1;
    let mut h = Mat::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

#[test]
fn hamiltonian_with_indefinite_weight() {
    for (seed, n) in [(31u64, 6usize), (32, 40)] {
        let h = hinf_hamiltonian(&mut SplitMix64(seed), n, 100.0);
        let sol = hamiltonian_stabilizing_solution(&h).unwrap();
        assert!(sol.residual_rel <= 1e-11, "n={n}: residual {:.3e}", sol.residual_rel);
        assert!(sol.min_abs_real_eig > 0.0 && sol.rcond_u1 > 0.0);
        // A − GX is Hurwitz.
        let a = h.view((0, 0), (n, n)).clone_owned();
        let g = -h.view((0, n), (n, n)).clone_owned();
        let poles = crate::linalg::schur::eigenvalues(&(a - g * &sol.x)).unwrap();
        assert!(poles.iter().all(|l| l.re < 0.0));
    }
    // γ far below the optimum: no stabilizing solution, a typed error.
    let h = hinf_hamiltonian(&mut SplitMix64(31), 6, 1e-3);
    let e = hamiltonian_stabilizing_solution(&h).unwrap_err();
    assert!(is_no_stabilizing_solution(&e), "{e}");
}

/// `H = [−1, 1 − δ²; −1, 1]` (A = −1, G = −(1 − δ²) indefinite, Q = 1) has eigenvalues
/// ±δ and `X = 1/(1 + δ)` (the root of `−2X + (1 − δ²)X² + 1 = 0` with `A − GX = −δ`).
/// An eigenvalue off the axis by less than its own error bound counts as on it: with
/// `A = [−a 1; 0 −a−s]`, `G = Q = 0`, `H = diag(A, −Aᵀ)` has the eigenvalues −a, −a − s
/// and their mirror images, each of condition κ = √(1 + 1/s²) ≈ 1/s (the eigenvectors of
/// the triangular pair are e1 and (1, −s)/√(1 + s²); Stewart & Sun IV.2). With s = 1e-7,
/// κ ≈ 1e7 and the first-order bound 2n·ε·κ·‖H‖_F ≈ 1.3e-8 (n = 2, ‖H‖_F ≈ √2): a = 5e-9,
/// fifty times `BOUNDARY_TOL·‖H‖`, is within it (a backward error of ε‖H‖ can put that
/// eigenvalue on the axis), a = 1e-6 is not, and X = 0 is the stabilizing solution.
#[test]
fn ill_conditioned_eigenvalue_within_its_error_bound_is_on_the_axis() {
    let h = |a: f64, s: f64| {
        let mut h = Mat::zeros(4, 4);
        h[(0, 0)] = -a;
        h[(0, 1)] = 1.0;
        h[(1, 1)] = -a - s;
        h[(2, 2)] = a;
        h[(3, 2)] = -1.0;
        h[(3, 3)] = a + s;
        h
    };
    let s: f64 = 1e-7;
    let kappa = (1.0 + 1.0 / (s * s)).sqrt();
    match hamiltonian_stabilizing_solution(&h(5e-9, s)).unwrap_err() {
        RiccatiError::EigenvaluesOnBoundary { distance, threshold, condition, .. } => {
            let k = condition.expect("decided by the eigenvalue's own error bound");
            assert!((k - kappa).abs() <= 1e-6 * kappa, "κ = {k:.6e}, want {kappa:.6e}");
            assert!((distance - 5e-9).abs() <= 1e-15, "{distance}");
            let want = 4.0 * EPS * kappa * h(5e-9, s).norm();
            assert!((threshold - want).abs() <= 1e-6 * want, "{threshold} vs {want}");
            assert!(distance > 10.0 * BOUNDARY_TOL * 2f64.sqrt(), "the fixed test alone passes it");
        }
        other => panic!("{other}"),
    }
    let sol = hamiltonian_stabilizing_solution(&h(1e-6, s)).unwrap();
    assert!(sol.x.norm() <= 1e-12, "{}", sol.x);
    assert!((sol.min_abs_real_eig - 1e-6).abs() <= 1e-15);
    // A well-conditioned eigenvalue as close (s = 1: κ ≈ √2) is off the axis.
    let sol = hamiltonian_stabilizing_solution(&h(5e-9, 1.0)).unwrap();
    assert!(sol.x.norm() <= 1e-12, "{}", sol.x);
}

#[test]
fn hamiltonian_near_and_on_the_axis() {
    let h = |delta: f64| Mat::from_row_slice(2, 2, &[-1.0, 1.0 - delta * delta, -1.0, 1.0]);
    let delta = 1e-4;
    let sol = hamiltonian_stabilizing_solution(&h(delta)).unwrap();
    // Eigenvalues ±δ of a nearly defective matrix: computed to ~ε/δ relative.
    assert!((sol.min_abs_real_eig - delta).abs() <= 1e-10, "{}", sol.min_abs_real_eig);
    let e = (sol.x[(0, 0)] - 1.0 / (1.0 + delta)).abs();
    assert!(e <= 1e-10, "X error {e:.3e}");
    // δ = 0: a Jordan block on the axis.
    let e = hamiltonian_stabilizing_solution(&h(0.0)).unwrap_err();
    assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
    // δ = 1e-6 with a tolerance of 1e-5: reported as on the boundary, with the distance.
    match hamiltonian_stabilizing_solution_tol(&h(1e-6), 1e-5).unwrap_err() {
        RiccatiError::EigenvaluesOnBoundary { distance, threshold, .. } => {
            assert!((distance - 1e-6).abs() <= 1e-8 && threshold >= 1e-5, "{distance}");
        }
        other => panic!("{other}"),
    }
}

/// Run by hand (numbers for the report):
/// `cargo test --lib linalg::riccati::tests::measure -- --ignored --nocapture`.
#[test]
#[ignore]
fn measure() {
    for (input, output, discrete) in [
        ("care.json", "out_care.json", false),
        ("care_cross.json", "out_care_cross.json", false),
        ("dare.json", "out_dare.json", true),
    ] {
        let inp = reference(input);
        let out = reference(output);
        let (a, b, q, r) = (mat(&inp["A"]), mat(&inp["B"]), mat(&inp["Q"]), mat(&inp["R"]));
        let s = inp.get("S").map(mat);
        let re: Vec<f64> = serde_json::from_value(out["closed_loop_eigs"]["re"].clone()).unwrap();
        let im: Vec<f64> = serde_json::from_value(out["closed_loop_eigs"]["im"].clone()).unwrap();
        for steps in [0, NEWTON_STEPS] {
            let sol = if discrete {
                dare_schur_steps(&a, &b, &q, &r, s.as_ref(), steps, DareRoute::Auto)
            } else {
                care_schur_steps(&a, &b, &q, &r, s.as_ref(), steps)
            }
            .unwrap();
            println!(
                "{input} steps<={steps}: X rel {:.2e}, K rel {:.2e}, poles rel {:.2e}, residual {:.2e}, rcond {:.2e}",
                rel(&sol.x, &mat(&out["X"])),
                rel(&sol.gain, &mat(&out["K"])),
                pole_distance(&sol.closed_loop_poles, &re, &im),
                sol.residual_rel,
                sol.rcond
            );
        }
    }
    let mut rng_c = SplitMix64(21);
    let mut rng_d = SplitMix64(22);
    for &(n, m, cross) in &RANDOM_CASES {
        let [a, b, q, r, s] = random_problem(&mut rng_c, n, m, 0.3, cross);
        let c0 = care_schur_steps(&a, &b, &q, &r, Some(&s), 0).unwrap();
        let c2 = care_schur(&a, &b, &q, &r, Some(&s)).unwrap();
        let [a, b, q, r, s] = random_problem(&mut rng_d, n, m, 0.0, cross);
        let a = a * 1.2;
        let d0 = dare_schur_steps(&a, &b, &q, &r, Some(&s), 0, DareRoute::Auto).unwrap();
        let d2 = dare_schur(&a, &b, &q, &r, Some(&s)).unwrap();
        println!(
            "n={n} m={m}: CARE residual {:.2e} -> {:.2e} (rcond {:.1e}, |X| {:.1e}); DARE {:.2e} -> {:.2e} (rcond {:.1e})",
            c0.residual_rel, c2.residual_rel, c2.rcond, c2.x.norm(), d0.residual_rel, d2.residual_rel, d2.rcond
        );
    }
}

/// Run by hand: `cargo test --lib linalg::riccati::tests::timing -- --ignored --nocapture`.
#[test]
#[ignore]
fn timing() {
    // On-CPU time of this thread (Linux schedstat, ns): meaningful on a loaded machine,
    // where wall-clock time includes waiting for a core.
    fn cpu_ns() -> Option<f64> {
        let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
        s.split_whitespace().next()?.parse().ok()
    }
    for &n in &[20usize, 100] {
        let [a, b, q, r, _] = random_problem(&mut SplitMix64(99), n, n / 4, 0.3, false);
        let reps = if n <= 20 { 200 } else { 10 };
        for discrete in [false, true] {
            let t0 = std::time::Instant::now();
            let c0 = cpu_ns();
            let mut res = 0.0;
            for _ in 0..reps {
                res = if discrete {
                    dare_schur(&a, &b, &q, &r, None)
                } else {
                    care_schur(&a, &b, &q, &r, None)
                }
                .unwrap()
                .residual_rel;
            }
            let wall = t0.elapsed().as_secs_f64() / reps as f64 * 1e3;
            let cpu = match (c0, cpu_ns()) {
                (Some(a), Some(b)) => (b - a) / reps as f64 * 1e-6,
                _ => f64::NAN,
            };
            let name = if discrete { "DARE" } else { "CARE" };
            println!(
                "{name} n = {n}: {cpu:.3} ms CPU, {wall:.3} ms wall per call (residual {res:.2e})"
            );
        }
    }
}
