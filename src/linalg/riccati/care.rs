//! The continuous-time algebraic Riccati equation by the Schur method on the Hamiltonian
//! (cf. SB02MD with DICO = 'C').

use crate::linalg::riccati::hamiltonian::hamiltonian;
use crate::linalg::riccati::refine::{finish, newton_refine, Evaluated, NEWTON_STEPS};
use crate::linalg::riccati::solution::{RiccatiError, RiccatiSolution, BOUNDARY_TOL};
use crate::linalg::riccati::steps::{
    balance_and_scale, reduce, stable_graph, symmetrise, unbalance,
};
use crate::linalg::schur::Region;
use crate::linalg::Mat;

/// Solves the continuous-time algebraic Riccati equation by the Schur method (cf. SB02MD
/// with DICO = 'C', SCAL = 'G', SORT = 'S'; the cross term as in SB02OD).
///
/// **Purpose**: `AᵀX + XA − (XB + S) R⁻¹ (BᵀX + Sᵀ) + Q = 0` with `A` n × n, `B` n × m,
/// `Q = Qᵀ` n × n, `R = Rᵀ` m × m nonsingular, `S` n × m (`None` for zero); returns the
/// stabilizing `X = Xᵀ`, `K = R⁻¹(BᵀX + Sᵀ)`, the poles of `A − BK`, the relative residual and
/// `rcond(U1)`.
///
/// **Method**, **References**, **Numerical aspects**: see the module documentation
/// (Hamiltonian `[Â −G; −Q̂ −Âᵀ]`, scaling, ordered Schur, `X = U2 U1⁻¹`).
///
/// # Errors
/// [`RiccatiError::DimensionMismatch`], [`RiccatiError::NonFinite`],
/// [`RiccatiError::NotSymmetric`] (Q or R), [`RiccatiError::SingularR`] for bad data;
/// [`RiccatiError::EigenvaluesOnBoundary`] (with the distance found),
/// [`RiccatiError::StableSubspaceDimension`], [`RiccatiError::SingularU1`] (with rcond),
/// [`RiccatiError::NotStabilizing`] when no stabilizing solution exists.
pub fn care_schur(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
) -> Result<RiccatiSolution, RiccatiError> {
    care_schur_steps(a, b, q, r, s, NEWTON_STEPS)
}

/// [`care_schur`] with at most `newton_steps` refinement steps (0: the plain Schur method).
pub(super) fn care_schur_steps(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
    newton_steps: usize,
) -> Result<RiccatiSolution, RiccatiError> {
    let (red, q, r, s) = reduce(a, b, q, r, s)?;
    let (d, red, sigma) = balance_and_scale(&red);
    let h = hamiltonian(&red.a_hat, &(&red.g * sigma), &(&red.q_hat * (1.0 / sigma)));
    let sub = stable_graph(&h, Region::OpenLeftHalfPlane, BOUNDARY_TOL, false)?;
    let lu_r = r.clone().lu();
    let eval = |x: Mat| -> Option<Evaluated> {
        // K = R⁻¹ (BᵀX + Sᵀ); residual AᵀX + XA − (XB + S)K + Q.
        let mut btx_st = b.transpose() * &x;
        if let Some(s) = &s {
            btx_st += s.transpose();
        }
        let gain = lu_r.solve(&btx_st)?;
        let atx = a.transpose() * &x;
        let xa = &x * a;
        let quad = btx_st.transpose() * &gain;
        let res = symmetrise(&(&atx + &xa - &quad + &q));
        let denom = q.norm() + atx.norm() + xa.norm() + quad.norm();
        let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
        let acl = a - b * &gain;
        Some(Evaluated { x, gain, acl, res, residual_rel })
    };
    let first =
        eval(unbalance(&sub.y * sigma, &d)).ok_or(RiccatiError::SingularR { rcond: 0.0 })?;
    // Newton (Kleinman) step: A_cᵀ Δ + Δ A_c + Res(X) = 0.
    let best = newton_refine(first, &eval, newton_steps, |acl, res| {
        crate::linalg::lyapunov::lyap_continuous(&acl.transpose(), res).ok()
    });
    finish(best, sub.rcond_u1, Region::OpenLeftHalfPlane)
}
