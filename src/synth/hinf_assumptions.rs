//! The assumptions of the standard H∞ problem (Glover–Doyle 1988), each a function named
//! after it whose error explains it in plain words (cf. RobustAndOptimalControl.jl's
//! `hinfassumptions`; SLICOT SB10PD checks the first two).
//!
//! # Purpose
//! For `P = [A | B1 B2; C1 | D11 D12; C2 | D21 D22]` a stabilizing controller with
//! ‖T_zw‖∞ < γ can be found from two Riccati equations when
//! - (A1) (A, B2) is stabilizable and (C2, A) detectable ([`stabilizable`], [`detectable`]);
//! - (A2) D12 has full column rank and D21 full row rank ([`d12_full_column_rank`],
//!   [`d21_full_row_rank`]);
//! - (A3) `[A − jωI, B2; C1, D12]` has full column rank for all ω (P12 has no zero on the
//!   imaginary axis, [`p12_no_zeros_on_axis`]);
//! - (A4) `[A − jωI, B1; C2, D21]` has full row rank for all ω ([`p21_no_zeros_on_axis`]).
//!
//! # Method
//! (A1): the PBH test σmin([A − λI, B2]) at every eigenvalue λ of A with Re λ ≥ 0.
//! (A2): the SVD of D12, D21 with a relative tolerance on σmin/σmax (SB10PD's TOL).
//! (A3)/(A4) on the normalised plant (D12 = [0; I], D21 = [0 I]): the zeros of P12 on the
//! axis are the imaginary eigenvalues of the γ → ∞ (H2) Hamiltonian
//! `[A − B2 C̃12, −B2 B2ᵀ; −C̃11ᵀ C̃11, −(A − B2 C̃12)ᵀ]` once (A1) holds (C̃1 = [C̃11; C̃12]
//! split as D12); dually for P21. Such zeros are eigenvalues of the H∞ Hamiltonian for every
//! γ, which is why no γ would work.
//!
//! # References
//! - K. Glover, J. C. Doyle, "State-space formulae for all stabilizing controllers that
//!   satisfy an H∞-norm bound and relations to risk sensitivity", Systems & Control Letters
//!   11, 1988.
//! - K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, 1996, sections 14.1,
//!   chapter 16 and §17.1 (assumptions A1–A4).
//!
//! # Numerical aspects
//! O(n³) per test (one real Schur form, one complex SVD per unstable eigenvalue). A double
//! eigenvalue of a Hamiltonian on the axis is found only to √ε, so the axis test accepts
//! |Re λ| ≤ 1e-6 (1 + |λ|).
//!
//! # Errors
//! One `SynthError` variant per assumption, carrying the numbers (ranks and singular
//! values, the mode λ and its PBH figure, the zero's frequency); `Breakdown` if an
//! eigenvalue computation fails or the data overflows.

use crate::linalg::schur::eigenvalues;
use crate::linalg::{Mat, EPS};
use crate::synth::hinf::SynthError;
use crate::synth::hinf_scaling::NormalisedPlant;
use nalgebra::{Complex, DMatrix, SVD};

/// Relative tolerance of the imaginary-axis test on Hamiltonian eigenvalues (module docs).
pub const AXIS_TOL: f64 = 1e-6;

fn svd_ratio(d: &Mat) -> (f64, f64) {
    let s = d.singular_values();
    (s.min(), s.max())
}

fn rank(s: &nalgebra::DVector<f64>, tol: f64) -> usize {
    let smax = s.max();
    s.iter().filter(|&&v| smax > 0.0 && v > tol * smax).count()
}

/// (A2) D12 (p1 × m2) has full column rank: every control reaches the errors directly, so no
/// control is free (cheap). Returns the SVD. Fails if σmin/σmax ≤ `tol` or D12 = 0.
pub fn d12_full_column_rank(
    d12: &Mat,
    tol: f64,
) -> Result<SVD<f64, nalgebra::Dyn, nalgebra::Dyn>, SynthError> {
    let (p1, m2) = d12.shape();
    let (smin, smax) = if p1 >= m2 { svd_ratio(d12) } else { (0.0, svd_ratio(d12).1) };
    if p1 < m2 || smax == 0.0 || smin <= tol * smax {
        let s = d12.singular_values();
        return Err(SynthError::D12NotFullColumnRank {
            rank: rank(&s, tol),
            ncon: m2,
            sigma_min: smin,
            sigma_max: smax,
        });
    }
    Ok(d12.clone().svd(true, true))
}

/// (A2) D21 (p2 × m1) has full row rank: every measurement is corrupted directly by some
/// disturbance (noise), so no measurement is exact. Returns the SVD.
pub fn d21_full_row_rank(
    d21: &Mat,
    tol: f64,
) -> Result<SVD<f64, nalgebra::Dyn, nalgebra::Dyn>, SynthError> {
    let (p2, m1) = d21.shape();
    let (smin, smax) = if m1 >= p2 { svd_ratio(d21) } else { (0.0, svd_ratio(d21).1) };
    if m1 < p2 || smax == 0.0 || smin <= tol * smax {
        let s = d21.singular_values();
        return Err(SynthError::D21NotFullRowRank {
            rank: rank(&s, tol),
            nmeas: p2,
            sigma_min: smin,
            sigma_max: smax,
        });
    }
    Ok(d21.clone().svd(true, true))
}

/// The smallest σmin([A − λI, B]) over the eigenvalues λ of A with Re λ ≥ 0, relative to
/// ‖[A B]‖, with that λ; None when A has no such eigenvalue.
fn worst_pbh(a: &Mat, b: &Mat) -> Result<Option<(Complex<f64>, f64)>, SynthError> {
    let n = a.nrows();
    let ev = eigenvalues(a).map_err(|e| SynthError::Breakdown {
        step: "eigenvalues of A".into(),
        reason: e.to_string(),
    })?;
    let scale = (a.norm_squared() + b.norm_squared()).sqrt().max(f64::MIN_POSITIVE);
    if !scale.is_finite() {
        return Err(SynthError::Breakdown {
            step: "PBH test".into(),
            reason: "‖[A B]‖ overflows: the plant data is too badly scaled".into(),
        });
    }
    let mut worst: Option<(Complex<f64>, f64)> = None;
    for l in ev.iter().filter(|l| l.re >= -1e2 * EPS * scale && l.im >= 0.0) {
        let mut m: DMatrix<Complex<f64>> = DMatrix::zeros(n, n + b.ncols());
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = Complex::new(a[(i, j)], 0.0);
            }
            m[(i, i)] -= l;
            for j in 0..b.ncols() {
                m[(i, n + j)] = Complex::new(b[(i, j)], 0.0);
            }
        }
        let s = m.singular_values().min() / scale;
        if worst.is_none_or(|(_, w)| s < w) {
            worst = Some((*l, s));
        }
    }
    Ok(worst)
}

/// Relative PBH tolerance: an uncontrollable mode computed in floating point leaves
/// σmin ≈ ε‖A‖ times the eigenvalue's condition; 1e-8 allows condition numbers up to 1e7.
const PBH_TOL: f64 = 1e-8;

/// (A1) (A, B2) is stabilizable: every unstable or marginal mode of A can be moved by the
/// control inputs (PBH test).
pub fn stabilizable(a: &Mat, b2: &Mat) -> Result<(), SynthError> {
    match worst_pbh(a, b2)? {
        Some((l, s)) if s <= PBH_TOL => {
            Err(SynthError::NotStabilizable { re: l.re, im: l.im, sigma_rel: s })
        }
        _ => Ok(()),
    }
}

/// (A1) (C2, A) is detectable: every unstable or marginal mode of A is seen by the
/// measurements (PBH test on the dual).
pub fn detectable(c2: &Mat, a: &Mat) -> Result<(), SynthError> {
    match worst_pbh(&a.transpose(), &c2.transpose())? {
        Some((l, s)) if s <= PBH_TOL => {
            Err(SynthError::NotDetectable { re: l.re, im: l.im, sigma_rel: s })
        }
        _ => Ok(()),
    }
}

/// Imaginary-axis eigenvalues (ω ≥ 0) of `[a, −g; −q, −aᵀ]`.
fn axis_frequencies(a: &Mat, g: &Mat, q: &Mat) -> Result<Vec<f64>, SynthError> {
    let n = a.nrows();
    let mut h = Mat::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let ev = eigenvalues(&h).map_err(|e| SynthError::Breakdown {
        step: "H2 Hamiltonian eigenvalues".into(),
        reason: e.to_string(),
    })?;
    let mut w: Vec<f64> = ev
        .iter()
        .filter(|l| l.re.abs() <= AXIS_TOL * (1.0 + l.norm()) && l.im >= 0.0)
        .map(|l| l.im)
        .collect();
    w.sort_by(f64::total_cmp);
    Ok(w)
}

/// (A3) P12 (from the controls to the errors) has no transmission zero on the imaginary axis:
/// `[A − jωI, B2; C1, D12]` keeps full column rank for every ω. Assumes (A1), (A2) and a
/// normalised plant.
pub fn p12_no_zeros_on_axis(np: &NormalisedPlant) -> Result<(), SynthError> {
    let (_, m2, p1, _) = np.dims();
    let c11 = np.c1.rows(0, p1 - m2).into_owned();
    let c12 = np.c1.rows(p1 - m2, m2).into_owned();
    let a = &np.a - &np.b2 * &c12;
    let w = axis_frequencies(&a, &(&np.b2 * np.b2.transpose()), &(c11.transpose() * &c11))?;
    match w.first() {
        Some(&omega) => Err(SynthError::P12ZeroOnAxis { omega_rad_s: omega }),
        None => Ok(()),
    }
}

/// (A4) P21 (from the disturbances to the measurements) has no transmission zero on the
/// imaginary axis: `[A − jωI, B1; C2, D21]` keeps full row rank for every ω.
pub fn p21_no_zeros_on_axis(np: &NormalisedPlant) -> Result<(), SynthError> {
    let (m1, _, _, p2) = np.dims();
    let b11 = np.b1.columns(0, m1 - p2).into_owned();
    let b12 = np.b1.columns(m1 - p2, p2).into_owned();
    let a = (&np.a - &b12 * &np.c2).transpose();
    let w = axis_frequencies(&a, &(np.c2.transpose() * &np.c2), &(&b11 * b11.transpose()))?;
    match w.first() {
        Some(&omega) => Err(SynthError::P21ZeroOnAxis { omega_rad_s: omega }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use crate::io::statespace::GeneralizedPlant;
    use crate::linalg::Mat;
    use crate::lti::{StateSpace, TimeBase};
    use crate::synth::hinf::{hinfsyn, HinfOptions, SynthError};

    /// A generalized plant from row-major blocks: n states, m inputs, p outputs.
    fn plant(
        n: usize,
        m: usize,
        p: usize,
        a: &[f64],
        b: &[f64],
        c: &[f64],
        d: &[f64],
    ) -> GeneralizedPlant {
        let sys = StateSpace::new(
            Mat::from_row_slice(n, n, a),
            Mat::from_row_slice(n, m, b),
            Mat::from_row_slice(p, n, c),
            Mat::from_row_slice(p, m, d),
            TimeBase::Continuous,
        )
        .unwrap();
        GeneralizedPlant { sys, nmeas: 1, ncon: 1 }
    }

    fn fails(p: &GeneralizedPlant) -> SynthError {
        hinfsyn(p, &HinfOptions::default()).expect_err("an assumption is violated")
    }

    #[test]
    fn d12_rank_loss_is_named() {
        // z = [x; 0·u]: the control is not penalised.
        let p =
            plant(1, 2, 3, &[-1.0], &[1.0, 1.0], &[1.0, 0.0, 1.0], &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let e = fails(&p);
        assert!(matches!(e, SynthError::D12NotFullColumnRank { rank: 0, ncon: 1, .. }), "{e}");
        assert!(e.to_string().contains("D12") && e.to_string().contains("full column rank"), "{e}");
    }

    #[test]
    fn d21_rank_loss_is_named() {
        // y = x exactly: no measurement noise.
        let p =
            plant(1, 2, 3, &[-1.0], &[1.0, 1.0], &[1.0, 0.0, 1.0], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let e = fails(&p);
        assert!(matches!(e, SynthError::D21NotFullRowRank { rank: 0, nmeas: 1, .. }), "{e}");
        assert!(e.to_string().contains("D21") && e.to_string().contains("full row rank"), "{e}");
    }

    #[test]
    fn unstabilizable_mode_is_named() {
        // A = diag(1, −1), B2 = [0; 1]: the unstable mode at 1 is not reachable from u.
        let p = plant(
            2,
            2,
            3,
            &[1.0, 0.0, 0.0, -1.0],
            &[1.0, 0.0, 1.0, 1.0],
            &[1.0, 1.0, 0.0, 0.0, 1.0, 1.0],
            &[0.0, 0.0, 0.0, 1.0, 1.0, 0.0],
        );
        let e = fails(&p);
        match &e {
            SynthError::NotStabilizable { re, im, .. } => {
                assert!((re - 1.0).abs() < 1e-12 && im.abs() < 1e-12, "{e}")
            }
            other => panic!("expected NotStabilizable, got {other}"),
        }
        assert!(e.to_string().contains("not stabilizable"), "{e}");
    }

    #[test]
    fn undetectable_mode_is_named() {
        // A = diag(1, −1), C2 = [0 1]: the unstable mode at 1 is not seen by y.
        let p = plant(
            2,
            2,
            3,
            &[1.0, 0.0, 0.0, -1.0],
            &[1.0, 1.0, 1.0, 1.0],
            &[1.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            &[0.0, 0.0, 0.0, 1.0, 1.0, 0.0],
        );
        let e = fails(&p);
        assert!(matches!(e, SynthError::NotDetectable { .. }), "{e}");
        assert!(e.to_string().contains("not detectable"), "{e}");
    }

    #[test]
    fn p12_zero_on_the_axis_is_named() {
        // P12 = [0; 1 − 1/(s + 1)] = [0; s/(s + 1)]: a zero at s = 0.
        let p = plant(
            1,
            2,
            3,
            &[-1.0],
            &[1.0, 1.0],
            &[0.0, -1.0, 1.0],
            &[0.0, 0.0, 0.0, 1.0, 1.0, 0.0],
        );
        let e = fails(&p);
        match &e {
            SynthError::P12ZeroOnAxis { omega_rad_s } => assert!(omega_rad_s.abs() < 1e-6, "{e}"),
            other => panic!("expected P12ZeroOnAxis, got {other}"),
        }
        assert!(e.to_string().contains("P12") && e.to_string().contains("imaginary axis"), "{e}");
    }

    #[test]
    fn p21_zero_on_the_axis_is_named() {
        // P21 = [0, 1 − 1/(s + 1)]: a zero at s = 0 (the dual of the P12 case).
        let p = plant(
            1,
            3,
            3,
            &[-1.0],
            &[0.0, -1.0, 1.0],
            &[1.0, 0.0, 1.0],
            &[
                0.0, 0.0, 0.0, //
                0.0, 0.0, 1.0, //
                0.0, 1.0, 0.0,
            ],
        );
        let e = fails(&p);
        match &e {
            SynthError::P21ZeroOnAxis { omega_rad_s } => assert!(omega_rad_s.abs() < 1e-6, "{e}"),
            other => panic!("expected P21ZeroOnAxis, got {other}"),
        }
        assert!(e.to_string().contains("P21") && e.to_string().contains("imaginary axis"), "{e}");
    }

    #[test]
    fn partition_that_does_not_fit_is_named() {
        let mut p =
            plant(1, 2, 3, &[-1.0], &[1.0, 1.0], &[1.0, 0.0, 1.0], &[0.0, 0.0, 0.0, 1.0, 1.0, 0.0]);
        p.nmeas = 3;
        let e = fails(&p);
        assert!(matches!(e, SynthError::PartitionDoesNotFit { nmeas: 3, .. }), "{e}");
        assert!(e.to_string().contains("partition does not fit"), "{e}");
    }
}
