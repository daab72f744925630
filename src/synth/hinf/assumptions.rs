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
//! (A3)/(A4) on the normalised plant (D12 = [0; I], D21 = [0 I]): the zeros of P12 are the
//! eigenvalues of `A − B2 C̃12` that C̃11 does not observe (C̃1 = [C̃11; C̃12] split as D12),
//! dually for P21 ([`p12_no_zeros_on_axis`]); those on the axis are eigenvalues of the H∞
//! Hamiltonian for every γ, which is why no γ would work. They are checked before (A1),
//! which they do not assume: an integrator that the measurements do not see is first of all
//! a zero of P21 on the axis (SB10AD's INFO = 2), and the error says so.
//!
//! # References
//! - K. Glover, J. C. Doyle, "State-space formulae for all stabilizing controllers that
//!   satisfy an H∞-norm bound and relations to risk sensitivity", Systems & Control Letters
//!   11, 1988.
//! - K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, 1996, sections 14.1,
//!   chapter 16 and §17.1 (assumptions A1–A4).
//!
//! # Numerical aspects
//! O(n³) per test (one real Schur form, one complex SVD per unstable eigenvalue). The tests
//! are made on the plant in normalised units (time scaled to a balanced ‖A‖ of 1, states
//! balanced: [`crate::synth::hinf::scaling::normalise_units`]), so their tolerances, relative
//! to the data, give the same verdict in every time unit and state coordinates; the axis
//! test accepts |Re λ| ≤ max([`AXIS_TOL`], 100 n ε κ(λ))·‖A‖, κ(λ) the eigenvalue's
//! condition number.
//!
//! # Errors
//! One `SynthError` variant per assumption, carrying the numbers (ranks and singular
//! values, the mode λ and its PBH figure, the zero's frequency); `Breakdown` if an
//! eigenvalue computation fails or the data overflows.

use crate::linalg::eigcond::eigenvalue_condition;
use crate::linalg::schur::eigenvalues;
use crate::linalg::{Mat, EPS};
use crate::synth::hinf::error::SynthError;
use crate::synth::hinf::normalised::NormalisedPlant;
use nalgebra::{Complex, DMatrix, SVD};

/// Smallest tolerance of the imaginary-axis test on the zeros of P12 and P21, relative to the
/// plant's size: |Re λ| ≤ AXIS_TOL·‖A‖ is on the axis whatever its condition ([`on_axis`]
/// adds each eigenvalue's own error bound). It is the Riccati solver's boundary tolerance
/// (`linalg::riccati::BOUNDARY_TOL`): a zero closer to the axis puts eigenvalues of the
/// Hamiltonians within that tolerance for every γ, so it is reported here, as a zero, and
/// not as an infeasible γ at the largest one tried. The plant is in normalised units
/// ([`crate::synth::hinf::scaling::normalise_units`]), so the verdict does not depend on its
/// time unit.
pub const AXIS_TOL: f64 = 1e-10;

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

/// The eigenvalues λ of `a` on the imaginary axis (Im λ ≥ 0; see [`on_axis`]) at which
/// `[a − λI, b]` loses row rank (relative PBH figure ≤ [`PBH_TOL`]; every such λ when `b`
/// has no columns), smallest ω first. `size` is the plant's scale (‖A‖_F for the axis test,
/// ‖[A B]‖_F of the plant's blocks for the PBH figure), so that an `a` or `b` whose entries
/// cancel to rounding is not its own yardstick.
fn uncontrollable_axis_modes(
    a: &Mat,
    b: &Mat,
    size: f64,
    pbh_size: f64,
) -> Result<Vec<f64>, SynthError> {
    let ev = eigenvalues(a).map_err(|e| SynthError::Breakdown {
        step: "eigenvalues of the zero pencil".into(),
        reason: e.to_string(),
    })?;
    let size = frobenius(a).max(size);
    let scale = frobenius(a).hypot(frobenius(b)).max(pbh_size).max(f64::MIN_POSITIVE);
    let mut w = Vec::new();
    for l in ev.iter().filter(|l| l.im >= 0.0 && on_axis(a, **l, &ev, size)) {
        if b.ncols() > 0 && pbh_sigma(a, b, *l) / scale > PBH_TOL {
            continue;
        }
        w.push(l.im);
    }
    w.sort_by(f64::total_cmp);
    Ok(w)
}

/// Whether the computed eigenvalue λ of `a` lies on the imaginary axis to within what the
/// computation can tell: `|Re λ| ≤ size · max(AXIS_TOL, err)`, with `err` the eigenvalue's
/// error bound relative to `size`:
/// - a simple one: `100 n ε κ(λ)`, κ(λ) = 1/|yᴴx| its condition number (x, y its unit right
///   and left eigenvectors, here the singular vectors of the smallest singular value of
///   `a − λI`). A computed eigenvalue is within ε‖a‖κ(λ) of the exact one (Wilkinson;
///   Stewart & Sun 1990, IV.2): a simple, well-conditioned zero at −2e-7 of a plant of size
///   1 is off the axis, a zero on it is at the rounding level.
/// - a (nearly) defective one, where the first-order bound no longer holds (κ ≥ 1/√ε): at
///   most `100 n √ε`, the error of a Jordan block of two (computed as λ₀ ± √(ε‖a‖c), c its
///   coupling), and at most twice the distance `d` to the nearest other computed
///   eigenvalue (relative to `size`, and not below `100 n ε`). A cluster's members are each
///   within about its spread of the exact eigenvalues: a Jordan block's computed split *is*
///   the perturbation's effect (so a double zero on the axis, split ±√ε‖a‖ across it, stays
///   on it), and exact eigenvalues δ₀ apart move by ~ε‖a‖c/δ₀ < δ₀ once the split is
///   resolved. So a computed pair at −0.0029 split by 1.5e-9 in a plant of size 107
///   (κ ≈ 6e9: the zero pencil of a multi-measurement x design of order 8, measured) is off
///   the axis, and a double pole well off the axis (a weight's (s + 4.6)²)
///   whose computed eigenvectors are parallel to rounding (κ ≈ 1e9) is not taken for one on
///   it either.
fn on_axis(a: &Mat, l: Complex<f64>, ev: &[Complex<f64>], size: f64) -> bool {
    let n = a.nrows();
    let re = l.re.abs();
    if re <= AXIS_TOL * size {
        return true;
    }
    if re > 1e-4 * size {
        return false;
    }
    let kappa = eigenvalue_condition(a, l);
    let simple = EPS * kappa;
    let err = if simple < EPS.sqrt() {
        1e2 * n as f64 * simple
    } else {
        // The nearest other computed eigenvalue (λ itself appears once in `ev`: skip the
        // first exact match only, so that a computed exact double counts as a neighbour).
        let mut skipped = false;
        let d = ev
            .iter()
            .filter(|m| {
                let same = !skipped && **m == l;
                skipped |= same;
                !same
            })
            .map(|m| (m - l).norm())
            .fold(f64::INFINITY, f64::min);
        let cluster = (2.0 * d / size).max(1e2 * n as f64 * EPS);
        (1e2 * n as f64 * EPS.sqrt()).min(cluster)
    };
    re <= err * size
}

/// ‖M‖_F without overflow (the sum of squares scaled by the largest entry, as DNRM2).
pub fn frobenius(m: &Mat) -> f64 {
    let mx = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if mx == 0.0 || !mx.is_finite() {
        return mx;
    }
    mx * m.iter().map(|v| (v / mx) * (v / mx)).sum::<f64>().sqrt()
}

/// σmin([A − λI, B]).
fn pbh_sigma(a: &Mat, b: &Mat, l: Complex<f64>) -> f64 {
    let n = a.nrows();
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
    m.singular_values().min()
}

/// True when `jω` is (to [`PBH_TOL`]) an eigenvalue of `a` at which `[a − jωI, b]` loses
/// rank: a mode of A on the axis that `b` does not reach.
fn unreached_mode(a: &Mat, b: &Mat, omega: f64) -> bool {
    let scale = frobenius(a).hypot(frobenius(b)).max(f64::MIN_POSITIVE);
    pbh_sigma(a, b, Complex::new(0.0, omega)) / scale <= PBH_TOL
}

/// (A3) P12 (from the controls to the errors) has no transmission zero on the imaginary axis:
/// `[A − jωI, B2; C1, D12]` keeps full column rank for every ω. Assumes a normalised plant
/// (D12 = [0; I]); nothing else, so it is checked before (A1).
///
/// Method: with C̃1 = [C11; C12] split as D12, `[x; u]` in the kernel at s means
/// `u = −C12 x`, `(A − B2 C12 − sI) x = 0`, `C11 x = 0`: s is an eigenvalue of
/// `Ã = A − B2 C12` unobservable from C11 (every eigenvalue of Ã when D12 is square). So the
/// zeros on the axis are the eigenvalues of Ã on the axis that pass the PBH test of
/// (Ãᵀ, C11ᵀ); eigenvalues are computed to O(ε‖Ã‖), not to the O(√ε) of the Hamiltonian
/// whose eigenvalues they also are.
pub fn p12_no_zeros_on_axis(np: &NormalisedPlant) -> Result<(), SynthError> {
    let (_, m2, p1, _) = np.dims();
    let c11 = np.c1.rows(0, p1 - m2).into_owned();
    let c12 = np.c1.rows(p1 - m2, m2).into_owned();
    let a = &np.a - &np.b2 * &c12;
    let pbh_size = frobenius(&np.a).hypot(frobenius(&np.c1));
    let w =
        uncontrollable_axis_modes(&a.transpose(), &c11.transpose(), frobenius(&np.a), pbh_size)?;
    match w.first() {
        Some(&omega) => Err(SynthError::P12ZeroOnAxis {
            omega_rad_s: omega,
            uncontrolled_mode: unreached_mode(&np.a, &np.b2, omega),
        }),
        None => Ok(()),
    }
}

/// (A4) P21 (from the disturbances to the measurements) has no transmission zero on the
/// imaginary axis: `[A − jωI, B1; C2, D21]` keeps full row rank for every ω. Assumes a
/// normalised plant (D21 = [0 I]); checked before (A1).
///
/// Method: the dual of [`p12_no_zeros_on_axis`]: with B̃1 = [B11 B12] split as D21, the
/// zeros on the axis are the eigenvalues of `Ã = A − B12 C2` on the axis uncontrollable
/// from B11 (every eigenvalue of Ã when D21 is square).
pub fn p21_no_zeros_on_axis(np: &NormalisedPlant) -> Result<(), SynthError> {
    let (m1, _, _, p2) = np.dims();
    let b11 = np.b1.columns(0, m1 - p2).into_owned();
    let b12 = np.b1.columns(m1 - p2, p2).into_owned();
    let a = &np.a - &b12 * &np.c2;
    let pbh_size = frobenius(&np.a).hypot(frobenius(&np.b1));
    let w = uncontrollable_axis_modes(&a, &b11, frobenius(&np.a), pbh_size)?;
    match w.first() {
        Some(&omega) => Err(SynthError::P21ZeroOnAxis {
            omega_rad_s: omega,
            unmeasured_mode: unreached_mode(&np.a.transpose(), &np.c2.transpose(), omega),
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use crate::linalg::Mat;
    use crate::lti::GeneralizedPlant;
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
            SynthError::P12ZeroOnAxis { omega_rad_s, .. } => {
                assert!(omega_rad_s.abs() < 1e-6, "{e}")
            }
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
            SynthError::P21ZeroOnAxis { omega_rad_s, .. } => {
                assert!(omega_rad_s.abs() < 1e-6, "{e}")
            }
            other => panic!("expected P21ZeroOnAxis, got {other}"),
        }
        assert!(e.to_string().contains("P21") && e.to_string().contains("imaginary axis"), "{e}");
    }

    /// The axis test on a nearly defective pair: a Jordan block of two at λ₀ with coupling
    /// 100 inside a 30 × 30 matrix of Frobenius norm ≈ 140 (κ of its computed eigenvalues
    /// ≈ 1e8–1e9).
    /// Off the axis at λ₀ = −0.003 (the √ε cap alone, 100·30·√ε·‖a‖ ≈ 6.2e-3, would put it
    /// on), on it at λ₀ = 0 (computed as ±√(ε‖a‖·100) ≈ ±1.5e-6, straddling the axis).
    #[test]
    fn a_nearly_defective_pair_is_on_the_axis_only_when_it_is_there() {
        let block = |l0: f64| {
            let mut a = Mat::zeros(30, 30);
            for i in 2..30 {
                a[(i, i)] = -1.0 - i as f64;
            }
            a[(0, 0)] = l0;
            a[(1, 1)] = l0;
            a[(0, 1)] = 100.0;
            // Coupled to the rest, so that the block is not computed exactly.
            for i in 2..30 {
                a[(0, i)] = 1.0;
                a[(i, 1)] = 1.0;
            }
            a
        };
        for (l0, want) in [(-0.003, false), (0.0, true)] {
            let a = block(l0);
            let size = super::frobenius(&a);
            let ev = super::eigenvalues(&a).unwrap();
            let pair: Vec<_> = ev.iter().filter(|l| (l.re - l0).abs() < 1e-3).collect();
            assert_eq!(pair.len(), 2, "λ₀ = {l0}: {ev:?}");
            for l in pair {
                assert_eq!(super::on_axis(&a, *l, &ev, size), want, "λ₀ = {l0}: λ = {l}");
            }
        }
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
