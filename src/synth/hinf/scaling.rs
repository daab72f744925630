//! Normalisation of a generalized plant to D12 = [0; I], D21 = [0 I] and removal of D22 by
//! loop shifting, and the way back for the controller (cf. SLICOT SB10PD, SB10AD).
//!
//! # Purpose
//! For `P = [A | B1 B2; C1 | D11 D12; C2 | D21 D22]` with n states, m1 = m − ncon
//! disturbances, m2 = ncon controls, p1 = p − nmeas errors and p2 = nmeas measurements,
//! find orthogonal U12 (p1 × p1), V21 (m1 × m1) and invertible Tu (m2 × m2), Ty (p2 × p2)
//! such that, with z̃ = U12ᵀ z, w = V21 w̃, u = Tu ũ, ỹ = Ty y,
//! ```text
//! D̃12 = U12ᵀ D12 Tu = [0; I],   D̃21 = Ty D21 V21 = [0 I],
//! B̃1 = B1 V21, B̃2 = B2 Tu, C̃1 = U12ᵀ C1, C̃2 = Ty C2, D̃11 = U12ᵀ D11 V21.
//! ```
//! The orthogonal factors keep ‖T_zw‖∞; a controller K̃ of the normalised plant is the
//! controller `K = Tu K̃ Ty` of the plant with D22 = 0.
//!
//! D22 ≠ 0 is removed first (loop shifting, Safonov–Limebeer–Chiang 1989): the plant with
//! D22 = 0 is designed for, and its controller K0 becomes `K = K0 (I + D22 K0)⁻¹`, which
//! gives the same closed loop `Fl(P, K) = Fl(P0, K0)`.
//!
//! # Method
//! Thin SVDs `D12 = U Σ Vᵀ`, `D21 = U Σ Vᵀ`; the orthogonal complements come from a full QR
//! of the range basis. Tu = V12 Σ12⁻¹, Ty = Σ21⁻¹ U21ᵀ.
//!
//! # References
//! - M. G. Safonov, D. J. N. Limebeer, R. Y. Chiang, "Simplifying the H∞ theory via loop
//!   shifting, matrix pencil and descriptor concepts", Int. J. Control 50(6), 1989.
//! - K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, Prentice Hall, 1996,
//!   §17.1 (the normalised general case), §17.2 (loop shifting).
//!
//! # Numerical aspects
//! O((p1 + m1)³ + n (m + p)²) flops. The reciprocal condition numbers σmin/σmax of D12 and
//! D21 are returned (SB10PD's RCOND(1..2)); small values mean large Tu, Ty and badly scaled
//! B̃2, C̃2.
//!
//! # Errors
//! `SynthError::D12NotFullColumnRank` / `D21NotFullRowRank` (σmin/σmax ≤ tol);
//! `SynthError::IllPosedLoopShift` when I + Dk D22 is singular.

use crate::linalg::Mat;
use crate::lti::StateSpace;
use crate::synth::hinf::assumptions::{d12_full_column_rank, d21_full_row_rank};
use crate::synth::hinf::error::SynthError;
use crate::synth::hinf::normalised::NormalisedPlant;

/// An orthonormal basis of the orthogonal complement of the range of `q` (p × r, orthonormal
/// columns), as a p × (p − r) matrix.
fn orthogonal_complement(q: &Mat) -> Mat {
    let (p, r) = q.shape();
    if r == 0 {
        return Mat::identity(p, p);
    }
    let qr = q.clone().qr();
    let mut full = Mat::identity(p, p);
    // Qᵀ applied to I gives the full orthogonal factor's transpose; its last p − r rows span
    // the complement.
    qr.q_tr_mul(&mut full);
    full.rows(r, p - r).transpose()
}

/// Normalises `sys` (its D22 is ignored: remove it by [`loop_shift_controller`]) for the
/// partition (`nmeas`, `ncon`). Fails when D12 or D21 lose rank (relative tolerance
/// `rank_tol` on σmin/σmax).
pub fn normalise(
    sys: &StateSpace,
    nmeas: usize,
    ncon: usize,
    rank_tol: f64,
) -> Result<NormalisedPlant, SynthError> {
    let (p, m) = (sys.noutputs(), sys.ninputs());
    let (p1, m1, m2, p2) = (p - nmeas, m - ncon, ncon, nmeas);
    let b1 = sys.b.columns(0, m1).into_owned();
    let b2 = sys.b.columns(m1, m2).into_owned();
    let c1 = sys.c.rows(0, p1).into_owned();
    let c2 = sys.c.rows(p1, p2).into_owned();
    let d11 = sys.d.view((0, 0), (p1, m1)).into_owned();
    let d12 = sys.d.view((0, m1), (p1, m2)).into_owned();
    let d21 = sys.d.view((p1, 0), (p2, m1)).into_owned();

    let s12 = d12_full_column_rank(&d12, rank_tol)?;
    let s21 = d21_full_row_rank(&d21, rank_tol)?;

    // D12 = U Σ Vᵀ: U12 = [U⊥ U], Tu = V Σ⁻¹.
    let u = s12.u.as_ref().expect("SVD computed with U");
    let vt = s12.v_t.as_ref().expect("SVD computed with Vᵀ");
    let sinv = Mat::from_diagonal(&s12.singular_values.map(|s| 1.0 / s));
    let tu = vt.transpose() * &sinv;
    let mut u12 = Mat::zeros(p1, p1);
    u12.columns_mut(0, p1 - m2).copy_from(&orthogonal_complement(u));
    u12.columns_mut(p1 - m2, m2).copy_from(u);

    // D21 = U Σ Vᵀ: V21 = [V⊥ V], Ty = Σ⁻¹ Uᵀ.
    let u = s21.u.as_ref().expect("SVD computed with U");
    let vt = s21.v_t.as_ref().expect("SVD computed with Vᵀ");
    let sinv = Mat::from_diagonal(&s21.singular_values.map(|s| 1.0 / s));
    let ty = &sinv * u.transpose();
    let v = vt.transpose();
    let mut v21 = Mat::zeros(m1, m1);
    v21.columns_mut(0, m1 - p2).copy_from(&orthogonal_complement(&v));
    v21.columns_mut(m1 - p2, p2).copy_from(&v);

    let ratio = |s: &nalgebra::DVector<f64>| s.min() / s.max();
    Ok(NormalisedPlant {
        a: sys.a.clone(),
        b1: &b1 * &v21,
        b2: &b2 * &tu,
        c1: u12.transpose() * &c1,
        c2: &ty * &c2,
        d11: u12.transpose() * &d11 * &v21,
        tu,
        ty,
        rcond_d12: ratio(&s12.singular_values),
        rcond_d21: ratio(&s21.singular_values),
    })
}

/// Re-introduces D22: the controller `K = K0 (I + D22 K0)⁻¹` of the plant with feed-through
/// D22 from the controller K0 designed for D22 = 0. With M = (I + Dk D22)⁻¹:
/// `Ak − Bk D22 M Ck`, `Bk (I − D22 M Dk)`, `M Ck`, `M Dk`. Fails when I + Dk D22 is
/// singular (the loop would be ill-posed).
pub fn loop_shift_controller(k0: &StateSpace, d22: &Mat) -> Result<StateSpace, SynthError> {
    if d22.iter().all(|v| *v == 0.0) {
        return Ok(k0.clone());
    }
    let m2 = k0.noutputs();
    let e = Mat::identity(m2, m2) + &k0.d * d22;
    let sv = e.singular_values();
    let rcond = if sv.max() > 0.0 { sv.min() / sv.max() } else { 0.0 };
    let mi = match e.try_inverse() {
        Some(mi) if rcond > 1e2 * crate::linalg::EPS * m2 as f64 => mi,
        _ => return Err(SynthError::IllPosedLoopShift { rcond }),
    };
    let p2 = k0.ninputs();
    let a = &k0.a - &k0.b * d22 * &mi * &k0.c;
    let b = &k0.b * (Mat::identity(p2, p2) - d22 * &mi * &k0.d);
    StateSpace::new(a, b, &mi * &k0.c, &mi * &k0.d, k0.time)
        .map_err(|e| SynthError::Breakdown { step: "loop shifting".into(), reason: e.to_string() })
}

/// A continuous plant in normalised units (see [`normalise_units`]).
#[derive(Debug, Clone)]
pub struct UnitScaledPlant {
    /// `P_α(s) = P(α s)` in balanced state coordinates: `(D⁻¹AD/α, D⁻¹B/α, CD, D)`.
    pub sys: StateSpace,
    /// The time scale α (a power of 2): one unit of the scaled time is α⁻¹ of the plant's.
    pub time_scale: f64,
}

/// The same plant in units in which every verdict of the γ-test is made: time scaled so that
/// the balanced state matrix has unit size, states balanced (cf. SLICOT TB01ID; SB10AD
/// leaves both to the user).
///
/// # Purpose
/// `P_α(s) = P(α s)` has the realization `(A/α, B/α, C, D)` and the same H∞ norm (the
/// frequency axis is only relabelled), and a controller `K_α` of `P_α` gives the controller
/// `K(s) = K_α(s/α)` of `P` with the same closed-loop norm ([`controller_in_plant_units`]).
/// A state similarity changes no transfer function. So γ_opt and every verdict (stabilizable,
/// zeros on the axis, the Hamiltonians' eigenvalues on the axis, semidefiniteness) are
/// properties of the plant, not of its time unit or state coordinates; decided on the
/// normalised data, their tolerances, all relative to the data's size, see the same numbers
/// whatever unit the plant came in.
///
/// # Method
/// 1. α = the power of 2 nearest to `‖D_A⁻¹ A D_A‖_F`, `D_A` the DGEBAL balancing of A
///    alone ([`crate::lti::balance::balance_states`] with no inputs or outputs), which is
///    homogeneous: time scaling A scales its balanced norm by the same factor and leaves
///    `D_A` unchanged, and a state similarity changes it by at most the radix-2 granularity.
///    α = 1 when A = 0.
/// 2. `(A/α, B/α, C, D)` (exact: α is a power of 2), then its states balanced with the
///    inputs and outputs ([`crate::lti::balance::balance_states`]: exact, powers of 2).
///
/// # Numerical aspects
/// O(n²) per balancing sweep; no rounding (every factor is a power of 2).
pub fn normalise_units(sys: &StateSpace) -> UnitScaledPlant {
    use crate::lti::balance::balance_states;
    let n = sys.nstates();
    let a_only = StateSpace {
        a: sys.a.clone(),
        b: Mat::zeros(n, 0),
        c: Mat::zeros(0, n),
        d: Mat::zeros(0, 0),
        time: sys.time,
    };
    let size = crate::synth::hinf::assumptions::frobenius(&balance_states(&a_only).a);
    let time_scale = if size > 0.0 && size.is_finite() {
        2f64.powi(size.log2().round().clamp(-1000.0, 1000.0) as i32)
    } else {
        1.0
    };
    let scaled = StateSpace {
        a: &sys.a / time_scale,
        b: &sys.b / time_scale,
        c: sys.c.clone(),
        d: sys.d.clone(),
        time: sys.time,
    };
    UnitScaledPlant { sys: balance_states(&scaled), time_scale }
}

/// The controller `K(s) = K_α(s/α)` of the plant from the controller `K_α` of the plant in
/// normalised units ([`normalise_units`]): `(α A_k, α B_k, C_k, D_k)` (exact for a power of 2).
pub fn controller_in_plant_units(k: &StateSpace, time_scale: f64) -> StateSpace {
    StateSpace {
        a: &k.a * time_scale,
        b: &k.b * time_scale,
        c: k.c.clone(),
        d: k.d.clone(),
        time: k.time,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::TimeBase;

    #[test]
    fn unit_normalisation_is_the_same_plant_in_other_units() {
        // P(s) = 1/(s + 100) with a badly scaled state: α = 128 (the power of 2 nearest 100),
        // the scaled plant is 1/(α s' + 100) at s' = s/α, and the controller map undoes it.
        let sys = StateSpace::new(
            Mat::from_row_slice(1, 1, &[-100.0]),
            Mat::from_row_slice(1, 1, &[1e-6]),
            Mat::from_row_slice(1, 1, &[1e6]),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        )
        .unwrap();
        let u = normalise_units(&sys);
        assert_eq!(u.time_scale, 128.0);
        assert!((u.sys.a[(0, 0)] + 100.0 / 128.0).abs() < 1e-15);
        assert!((u.sys.b[(0, 0)] * u.sys.c[(0, 0)] - 1.0 / 128.0).abs() < 1e-15);
        // Balanced: b and c within a factor 2 of each other.
        let r = u.sys.b[(0, 0)].abs() / u.sys.c[(0, 0)].abs();
        assert!((0.25..=4.0).contains(&r), "{r}");
        let back = controller_in_plant_units(&u.sys, u.time_scale);
        assert!((back.a[(0, 0)] + 100.0).abs() < 1e-12);
        assert!((back.b[(0, 0)] * back.c[(0, 0)] - 1.0).abs() < 1e-12);
        // A time unit 1000 times longer: the same normalised plant up to α's power of 2.
        let slow = StateSpace { a: &sys.a * 1e-3, b: &sys.b * 1e-3, ..sys.clone() };
        let v = normalise_units(&slow);
        assert_eq!(v.time_scale, 0.125);
        assert!((v.sys.a[(0, 0)] + 0.1 / 0.125).abs() < 1e-15);
    }

    #[test]
    fn normalised_feedthrough_is_identity_blocks() {
        // D12 = [1 2; 0 0; 3 1] (full column rank), D21 = [0 2 1] → after scaling the
        // invariants D̃12 = [0; I], D̃21 = [0 I] must hold, checked through the transforms.
        let d = Mat::from_row_slice(
            4,
            4,
            &[
                0.5, 0.1, 1.0, 2.0, //
                0.0, 0.3, 0.0, 0.0, //
                0.2, 0.0, 3.0, 1.0, //
                0.0, 2.0, 0.0, 0.0,
            ],
        );
        let d = {
            let mut d = d;
            d[(3, 0)] = 1.0;
            d
        };
        let sys = StateSpace::new(
            Mat::from_row_slice(1, 1, &[-1.0]),
            Mat::from_row_slice(1, 4, &[1.0, 0.0, 1.0, 0.0]),
            Mat::from_row_slice(4, 1, &[1.0, 0.0, 1.0, 1.0]),
            d.clone(),
            TimeBase::Continuous,
        )
        .unwrap();
        let np = normalise(&sys, 1, 2, 1e-8).unwrap();
        // U12ᵀ D12 Tu = [0; I]: recover U12ᵀ from C̃1 = U12ᵀ C1 is not unique, so check
        // D12 Tu has orthonormal columns spanning range(D12) (then U12ᵀ D12 Tu = [0; I]).
        let d12 = d.view((0, 2), (3, 2)).into_owned();
        let g = (&d12 * &np.tu).transpose() * (&d12 * &np.tu);
        assert!((g - Mat::identity(2, 2)).norm() < 1e-14);
        let d21 = d.view((3, 0), (1, 2)).into_owned();
        let h = (&np.ty * &d21) * (&np.ty * &d21).transpose();
        assert!((h - Mat::identity(1, 1)).norm() < 1e-14);
        // The orthogonal factors keep the Frobenius norm of C1.
        assert!((np.c1.norm() - sys.c.rows(0, 3).norm()).abs() < 1e-14);
    }
}
