//! Tests of [`crate::linalg::schur`]: reconstruction and orthogonality residuals, ordering,
//! and the reference eigenvalues.

use super::*;
use crate::linalg::EPS;
use crate::test_support::SplitMix64;

thread_local! {
    /// (case, n, reconstruction, orthogonality) of every checked decomposition, for the
    /// `measure` report.
    static LOG: std::cell::RefCell<Vec<(String, usize, f64, f64)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// Run by hand: `cargo test --lib linalg::schur::tests::measure -- --ignored --nocapture`
/// prints the worst backward errors (in units of n·ε) of every test case.
#[test]
#[ignore]
fn measure() {
    random_matrices_reconstruct_and_reorder();
    large_random_n100_n200();
    clustered_repeated_and_defective();
    eigenvalues_near_the_boundaries();
    graded_and_badly_scaled();
    special_structures();
    let log = LOG.with(|l| l.borrow().clone());
    let mut worst: Vec<(String, usize, f64, f64)> = Vec::new();
    for (what, n, rec, orth) in log {
        let key = what.split(" (").next().unwrap().to_string();
        match worst.iter_mut().find(|w| w.0 == key) {
            Some(w) => {
                w.1 = w.1.max(n);
                w.2 = w.2.max(rec);
                w.3 = w.3.max(orth);
            }
            None => worst.push((key, n, rec, orth)),
        }
    }
    for (what, n, rec, orth) in worst {
        println!("{what:<28} n≤{n:<4} ‖QTQᵀ−A‖/‖A‖ ≤ {rec:5.2} n·ε   ‖QᵀQ−I‖ ≤ {orth:5.2} n·ε");
    }
    for n in [40, 200] {
        let a = SplitMix64(77).matrix(n, n);
        let t0 = std::time::Instant::now();
        let mut h = a.clone();
        let mut z = francis::hessenberg(&mut h);
        let t1 = t0.elapsed().as_secs_f64() * 1e3;
        francis::hessenberg_qr(&mut h, &mut z).unwrap();
        let t2 = t0.elapsed().as_secs_f64() * 1e3;
        let mut s = RealSchur { t: h, q: z };
        let m = reorder_schur(&mut s, |l| l.re < 0.0).unwrap();
        let t3 = t0.elapsed().as_secs_f64() * 1e3;
        println!(
            "n={n}: Hessenberg {t1:.2} ms, QR {:.2} ms, reorder {:.2} ms ({m} selected)",
            t2 - t1,
            t3 - t2
        );
    }
}

/// (‖Q T Qᵀ − A‖_F / ‖A‖_F, ‖QᵀQ − I‖_F), in units of n·ε.
fn errors(a: &Mat, s: &RealSchur) -> (f64, f64) {
    let n = a.nrows();
    let ne = n as f64 * EPS;
    // Frobenius norms computed after scaling by the largest entry (no underflow of the
    // squares for tiny matrices).
    let fro = |m: &Mat| {
        let s = m.amax();
        if s == 0.0 {
            0.0
        } else {
            s * (m / s).norm()
        }
    };
    let rec = fro(&(&s.q * &s.t * s.q.transpose() - a)) / fro(a).max(f64::MIN_POSITIVE);
    let orth = fro(&(s.q.transpose() * &s.q - Mat::identity(n, n)));
    (rec / ne, orth / ne)
}

/// Checks standard real Schur form: zeros below the subdiagonal, no two consecutive
/// nonzero subdiagonal entries, every 2 × 2 block `[a b; c a]` with `b·c < 0`.
fn assert_standard(t: &Mat) {
    let n = t.nrows();
    for j in 0..n {
        for i in j + 2..n {
            assert_eq!(t[(i, j)], 0.0, "entry ({i},{j}) below the subdiagonal");
        }
    }
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)] != 0.0 {
            assert!(k + 2 >= n || t[(k + 2, k + 1)] == 0.0, "consecutive subdiagonals at {k}");
            assert_eq!(t[(k, k)], t[(k + 1, k + 1)], "2x2 block at {k} not standardised");
            assert!(t[(k, k + 1)] * t[(k + 1, k)] < 0.0, "2x2 block at {k} has real eigs");
            k += 2;
        } else {
            k += 1;
        }
    }
}

/// Asserts the backward-error bounds of the acceptance criteria (10·n·ε).
fn assert_schur(a: &Mat, s: &RealSchur, what: &str) {
    let (rec, orth) = errors(a, s);
    LOG.with(|l| l.borrow_mut().push((what.to_string(), a.nrows(), rec, orth)));
    assert!(rec <= 10.0, "{what}: reconstruction {rec:.2} n·ε‖A‖ > 10");
    assert!(orth <= 10.0, "{what}: orthogonality {orth:.2} n·ε > 10");
    assert_standard(&s.t);
}

/// Reorders with `select`, checks the invariants and that exactly the selected
/// eigenvalues (judged on the unordered form) lead.
fn assert_reorder(a: &Mat, select: impl Fn(Complex<f64>) -> bool + Copy, what: &str) -> usize {
    let mut s = real_schur(a).unwrap();
    assert_schur(a, &s, what);
    let before = s.eigenvalues();
    let expected = before.iter().filter(|l| select(Complex::new(l.re, l.im.abs()))).count();
    let m = reorder_schur(&mut s, select).unwrap();
    assert_eq!(m, expected, "{what}: count of selected eigenvalues");
    assert_schur(a, &s, &format!("{what} (reordered)"));
    let after = s.eigenvalues();
    for (i, l) in after.iter().enumerate() {
        let sel = select(Complex::new(l.re, l.im.abs()));
        assert_eq!(sel, i < m, "{what}: eigenvalue {i} = {l} on the wrong side (m = {m})");
    }
    // The leading block is not coupled to the rest: T[m.., ..m] = 0.
    if m > 0 && m < a.nrows() {
        assert_eq!(s.t[(m, m - 1)], 0.0, "{what}: leading block not closed");
    }
    m
}

/// Checks that every value of [`eigenvalues`] is an eigenvalue of a nearby matrix:
/// `σ_min(A − λI) ≤ 10·n·ε·‖A‖_F` (the backward error of the acceptance criteria), that
/// complex values come in conjugate pairs and that their sum is the trace.
fn assert_eigenvalues_backward_stable(a: &Mat, what: &str) {
    let n = a.nrows();
    let ev = eigenvalues(a).unwrap();
    assert_eq!(ev.len(), n, "{what}");
    let anorm = a.norm().max(f64::MIN_POSITIVE);
    let ac = a.map(|x| Complex::new(x, 0.0));
    for (k, &l) in ev.iter().enumerate() {
        let shifted = &ac - nalgebra::DMatrix::<Complex<f64>>::identity(n, n) * l;
        let smin = shifted.singular_values().min();
        assert!(
            smin <= 10.0 * n as f64 * EPS * anorm,
            "{what}: eigenvalue {k} = {l}: σ_min(A − λI) = {smin:e} (‖A‖_F = {anorm:e})"
        );
        if l.im > 0.0 {
            assert_eq!(ev[k + 1], l.conj(), "{what}: pair at {k}");
        }
    }
    let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
    let sum: f64 = ev.iter().map(|l| l.re).sum();
    assert!((trace - sum).abs() <= 10.0 * (n * n) as f64 * EPS * anorm, "{what}: trace");
}

#[test]
fn eigenvalues_only_path_is_backward_stable() {
    let mut rng = SplitMix64(11);
    for &n in &[1usize, 2, 3, 4, 7, 16, 40, 100] {
        assert_eigenvalues_backward_stable(&rng.matrix(n, n), &format!("random n={n}"));
    }
    // A Hamiltonian (the H∞-norm use case) with eigenvalues near the imaginary axis.
    let h = 30;
    let a = rng.matrix(h, h) - Mat::identity(h, h) * 2.0;
    let b = rng.matrix(h, 2);
    let c = rng.matrix(2, h);
    let mut m = Mat::zeros(2 * h, 2 * h);
    m.view_mut((0, 0), (h, h)).copy_from(&a);
    m.view_mut((0, h), (h, h)).copy_from(&(-(&b * b.transpose()) * 100.0));
    m.view_mut((h, 0), (h, h)).copy_from(&(c.transpose() * &c));
    m.view_mut((h, h), (h, h)).copy_from(&(-a.transpose()));
    assert_eigenvalues_backward_stable(&m, "Hamiltonian 2n=60");
    // A Jordan block (defective) and a graded matrix.
    let mut j = Mat::identity(6, 6) * -1.0;
    for k in 0..5 {
        j[(k, k + 1)] = 1.0;
    }
    assert_eigenvalues_backward_stable(&j, "Jordan block");
    let g = Mat::from_fn(12, 12, |r, c| rng.uniform() * 10f64.powi(r as i32 - c as i32));
    assert_eigenvalues_backward_stable(&g, "graded");
}

#[test]
fn random_matrices_reconstruct_and_reorder() {
    let mut rng = SplitMix64(1);
    for &n in &[1usize, 2, 3, 4, 5, 8, 13, 30, 64] {
        for _ in 0..3 {
            let a = rng.matrix(n, n);
            assert_reorder(&a, |l| l.re < 0.0, &format!("random n={n} lhp"));
            assert_reorder(&a, |l| l.norm() < 0.5, &format!("random n={n} disk"));
            assert_reorder(&a, |l| l.im == 0.0, &format!("random n={n} real first"));
        }
    }
}

#[test]
fn large_random_n100_n200() {
    let mut rng = SplitMix64(7);
    for &n in &[100usize, 200] {
        let a = rng.matrix(n, n);
        assert_reorder(&a, |l| l.re < 0.0, &format!("random n={n}"));
    }
    // A 200 × 200 Hamiltonian [A −G; −Q −Aᵀ]: eigenvalues in ±λ pairs, the stable half
    // interleaved with the unstable one (the Riccati use case, maximal number of swaps).
    let h = 100;
    let a = rng.matrix(h, h);
    let b = rng.matrix(h, 10);
    let c = rng.matrix(10, h);
    let mut m = Mat::zeros(2 * h, 2 * h);
    m.view_mut((0, 0), (h, h)).copy_from(&a);
    m.view_mut((0, h), (h, h)).copy_from(&(-(&b * b.transpose())));
    m.view_mut((h, 0), (h, h)).copy_from(&(-(c.transpose() * &c)));
    m.view_mut((h, h), (h, h)).copy_from(&(-a.transpose()));
    assert_eq!(assert_reorder(&m, |l| l.re < 0.0, "Hamiltonian n=200"), h);
}

#[test]
fn clustered_repeated_and_defective() {
    let mut rng = SplitMix64(3);
    let n = 40;
    let u = rng.orthogonal(n);
    // Clustered: eigenvalues 1 + k·1e-10 and −1 + k·1e-10, plus coupling above.
    let mut t = Mat::zeros(n, n);
    for k in 0..n {
        let base = if k % 2 == 0 { 1.0 } else { -1.0 };
        t[(k, k)] = base + k as f64 * 1e-10;
        for j in k + 1..n {
            t[(k, j)] = rng.uniform();
        }
    }
    let a = &u * &t * u.transpose();
    assert_reorder(&a, |l| l.re < 0.0, "clustered");
    // Repeated: eigenvalue 2 twenty times, −3 twenty times (diagonalisable).
    let mut d = Mat::zeros(n, n);
    for k in 0..n {
        d[(k, k)] = if k < 20 { 2.0 } else { -3.0 };
    }
    let a = &u * &d * u.transpose();
    assert_eq!(assert_reorder(&a, |l| l.re < 0.0, "repeated"), 20);
    // Defective: Jordan blocks J_10(0.5) and J_10(−0.5), and J_20(0) perturbed.
    let mut j = Mat::zeros(n, n);
    for k in 0..n {
        j[(k, k)] = if k < 10 {
            0.5
        } else if k < 20 {
            -0.5
        } else {
            0.0
        };
        if k + 1 < n && k != 9 && k != 19 {
            j[(k, k + 1)] = 1.0;
        }
    }
    let a = &u * &j * u.transpose();
    let s = real_schur(&a).unwrap();
    assert_schur(&a, &s, "defective");
    // Eigenvalues of J_10(±0.5) spread by ~ε^(1/10) ≈ 0.03: the halves stay separated.
    assert_eq!(assert_reorder(&a, |l| l.re < -0.25, "defective"), 10);
}

#[test]
fn eigenvalues_near_the_boundaries() {
    // Distinct eigenvalues within 1e-8 of the imaginary axis and of the unit circle, with
    // random coupling above the diagonal, hidden by a random orthogonal similarity. Their
    // condition numbers are O(1), so the computed ones are within ~1e-14 of the exact
    // ones and each must land on the correct side.
    let mut rng = SplitMix64(11);
    let d = 1e-8;
    let mut blocks: Vec<(f64, f64)> =
        vec![(1.0 + d, 0.0), (-(1.0 - d), 0.0), (-d, 0.0), (0.5, 0.0)];
    for k in 0..6 {
        let sign = if k % 2 == 0 { -1.0 } else { 1.0 };
        blocks.push((sign * d, 2.0 + 3.0 * k as f64)); // near the axis
        let r = 1.0 + sign * d;
        let th = 0.3 + 0.4 * k as f64;
        blocks.push((r * th.cos(), r * th.sin())); // near the circle
    }
    let n: usize = blocks.iter().map(|b| if b.1 == 0.0 { 1 } else { 2 }).sum();
    let mut t = Mat::zeros(n, n);
    let (mut lhp, mut disk, mut k) = (0, 0, 0);
    for &(re, im) in &blocks {
        let mult = if im == 0.0 { 1 } else { 2 };
        if re < 0.0 {
            lhp += mult;
        }
        if re.hypot(im) < 1.0 {
            disk += mult;
        }
        t[(k, k)] = re;
        if im != 0.0 {
            t[(k + 1, k + 1)] = re;
            t[(k, k + 1)] = im;
            t[(k + 1, k)] = -im;
        }
        k += mult;
    }
    for i in 0..n {
        for j in i + 2..n {
            t[(i, j)] = 0.1 * rng.uniform();
        }
    }
    let u = rng.orthogonal(n);
    let a = &u * &t * u.transpose();
    let (s, m) = ordered_schur(&a, Region::OpenLeftHalfPlane).unwrap();
    assert_schur(&a, &s, "near axis");
    assert_eq!(m, lhp, "near the imaginary axis");
    assert!(s.eigenvalues()[..m].iter().all(|l| l.re < 0.0));
    let (s, m) = ordered_schur(&a, Region::InsideUnitDisk).unwrap();
    assert_schur(&a, &s, "near circle");
    assert_eq!(m, disk, "near the unit circle");
    assert!(s.eigenvalues()[..m].iter().all(|l| l.norm() < 1.0));
    assert_reorder(&a, |l| l.re < 0.0, "near axis (generic check)");
    assert_reorder(&a, |l| l.norm() < 1.0, "near circle (generic check)");
}

#[test]
fn graded_and_badly_scaled() {
    let mut rng = SplitMix64(5);
    let n = 30;
    let r = rng.matrix(n, n);
    // Graded: a_ij = r_ij · 10^(i−j)/2 … spans 30 orders of magnitude.
    let g = Mat::from_fn(n, n, |i, j| r[(i, j)] * 10f64.powf((j as f64 - i as f64) / 2.0));
    assert_reorder(&g, |l| l.re < 0.0, "graded");
    let scaled = &r * 1e150;
    assert_reorder(&scaled, |l| l.re < 0.0, "scaled 1e150");
    let tiny = &r * 1e-150;
    assert_reorder(&tiny, |l| l.re < 0.0, "scaled 1e-150");
}

#[test]
fn special_structures() {
    let n = 12;
    // Zero, identity, already triangular, a 2 × 2 with real eigenvalues, companion.
    let zero = Mat::zeros(n, n);
    let s = real_schur(&zero).unwrap();
    assert_eq!(s.t, zero);
    let id = Mat::identity(n, n);
    assert_reorder(&id, |l| l.re > 0.0, "identity");
    let a2 = Mat::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]);
    let s = real_schur(&a2).unwrap();
    assert_schur(&a2, &s, "2x2 real");
    assert_eq!(s.t[(1, 0)], 0.0);
    // Companion of (x − 1)(x − 2)…(x − 10): ill-conditioned eigenvalues, real.
    let mut poly = vec![1.0];
    for r in 1..=10 {
        let mut next = vec![0.0; poly.len() + 1];
        for (i, &c) in poly.iter().enumerate() {
            next[i] += c;
            next[i + 1] -= r as f64 * c;
        }
        poly = next;
    }
    let m = 10;
    let mut c = Mat::zeros(m, m);
    for j in 0..m {
        c[(0, j)] = -poly[j + 1];
    }
    for i in 1..m {
        c[(i, i - 1)] = 1.0;
    }
    assert_eq!(assert_reorder(&c, |l| l.re < 5.5, "companion"), 5);
    // Rotation generator: purely imaginary pairs.
    let mut rot = Mat::zeros(4, 4);
    rot[(0, 1)] = 1.0;
    rot[(1, 0)] = -1.0;
    rot[(2, 3)] = 3.0;
    rot[(3, 2)] = -3.0;
    let s = real_schur(&rot).unwrap();
    let ev = s.eigenvalues();
    assert!(ev.iter().all(|l| l.re.abs() < 1e-15));
    assert_eq!(assert_reorder(&rot, |l| l.im > 2.0, "rotations"), 2);
}

#[test]
fn schur_eigenvalues_of_general_and_triangular_matrices() {
    let a = Mat::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -6.0, -11.0, -6.0]);
    // Companion of (s + 1)(s + 2)(s + 3).
    let mut ev: Vec<f64> = schur_eigenvalues(&a).unwrap().iter().map(|l| l.re).collect();
    ev.sort_by(f64::total_cmp);
    for (l, e) in ev.iter().zip([-3.0, -2.0, -1.0]) {
        assert!((l - e).abs() < 1e-13, "{l} vs {e}");
    }
    let s = real_schur(&a).unwrap();
    assert_eq!(schur_eigenvalues(&s.t).unwrap(), s.eigenvalues());
    // A matrix that is not finite is a typed failure, not NaN values.
    assert!(schur_eigenvalues(&Mat::from_element(2, 2, f64::NAN)).is_err());
    assert!(schur_eigenvalues(&Mat::zeros(2, 3)).is_err());
}

#[test]
fn bad_input_is_a_typed_error() {
    let a = Mat::zeros(2, 3);
    assert_eq!(real_schur(&a).unwrap_err(), SchurError::NotSquare(2, 3));
    let mut b = Mat::identity(3, 3);
    b[(1, 2)] = f64::NAN;
    assert!(matches!(real_schur(&b), Err(SchurError::NonFinite { row: 1, col: 2, .. })));
    let mut s = RealSchur { t: Mat::from_element(3, 3, 1.0), q: Mat::identity(3, 3) };
    assert!(matches!(reorder_schur(&mut s, |_| true), Err(SchurError::NotQuasiTriangular(_))));
}
