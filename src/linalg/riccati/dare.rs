//! The discrete-time algebraic Riccati equation by the Schur method on the symplectic
//! matrix or its Cayley transform (cf. SB02MD with DICO = 'D').

use crate::linalg::riccati::refine::{finish, newton_refine, Evaluated, NEWTON_STEPS};
use crate::linalg::riccati::solution::{RiccatiError, RiccatiSolution, BOUNDARY_TOL};
use crate::linalg::riccati::steps::{
    balance_and_scale, lu_rcond, reduce, stable_graph, symmetrise, unbalance,
};
use crate::linalg::schur::Region;
use crate::linalg::{Mat, EPS};

/// Solves the discrete-time algebraic Riccati equation by the Schur method on the symplectic
/// matrix (cf. SB02MD with DICO = 'D', SCAL = 'G', SORT = 'S'; the cross term as in SB02OD).
///
/// **Purpose**: `AᵀXA − X − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q = 0` with dimensions as in
/// [`care_schur`] (`R` nonsingular, `R + BᵀXB` nonsingular); returns the stabilizing
/// `X = Xᵀ`, `K = (R + BᵀXB)⁻¹(BᵀXA + Sᵀ)`, the poles of `A − BK`, the relative residual and
/// `rcond(U1)`.
///
/// **Method**: the symplectic matrix `Z = [Â + G Â⁻ᵀ Q̂  −G Â⁻ᵀ; −Â⁻ᵀ Q̂  Â⁻ᵀ]` (SB02MD's
/// form, needs `Â` invertible) or the Cayley transform `(M + L)⁻¹(M − L)` of the symplectic
/// pencil (needs no pencil eigenvalue at −1), whichever inverse is better conditioned;
/// scaled; ordered real Schur form with the n stable eigenvalues first, `X = U2 U1⁻¹`;
/// Newton (Hewer) refinement.
///
/// **Numerical aspects**: as [`care_schur`]; in addition the accuracy degrades with the
/// condition of the inverted matrix (`Â` or `M + L`).
///
/// # Errors
/// As [`care_schur`] (with the unit circle as the boundary), plus
/// [`RiccatiError::SingularA`] when both `Â` and `M + L` are singular to working precision.
pub fn dare_schur(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
) -> Result<RiccatiSolution, RiccatiError> {
    dare_schur_steps(a, b, q, r, s, NEWTON_STEPS, DareRoute::Auto)
}

/// Which matrix carries the stable subspace in the DARE (see [`dare_schur`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum DareRoute {
    /// The better conditioned of the two.
    Auto,
    /// SB02MD's symplectic matrix (needs `Â` invertible).
    #[cfg(test)]
    Symplectic,
    /// The Cayley transform of the symplectic pencil (needs `M + L` invertible).
    #[cfg(test)]
    Cayley,
}

/// [`dare_schur`] with at most `newton_steps` refinement steps (0: the plain Schur method)
/// and a choice of route.
pub(super) fn dare_schur_steps(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
    newton_steps: usize,
    route: DareRoute,
) -> Result<RiccatiSolution, RiccatiError> {
    let (red, q, r, s) = reduce(a, b, q, r, s)?;
    let n = a.nrows();
    let (d, red, sigma) = balance_and_scale(&red);
    let g = &red.g * sigma;
    let q_hat = &red.q_hat * (1.0 / sigma);
    let (lu_at, rcond_a) = lu_rcond(&red.a_hat.transpose());
    // The symplectic pencil (M, L) = ([Â 0; −Q̂ I], [I G; 0 Âᵀ]) and its Cayley transform
    // C = (M + L)⁻¹(M − L), usable when M + L is invertible (no pencil eigenvalue at −1).
    let mut m_pl = Mat::zeros(2 * n, 2 * n);
    let mut m_mi = Mat::zeros(2 * n, 2 * n);
    let id = Mat::identity(n, n);
    m_pl.view_mut((0, 0), (n, n)).copy_from(&(&red.a_hat + &id));
    m_pl.view_mut((0, n), (n, n)).copy_from(&g);
    m_pl.view_mut((n, 0), (n, n)).copy_from(&(-&q_hat));
    m_pl.view_mut((n, n), (n, n)).copy_from(&(&id + red.a_hat.transpose()));
    m_mi.view_mut((0, 0), (n, n)).copy_from(&(&red.a_hat - &id));
    m_mi.view_mut((0, n), (n, n)).copy_from(&(-&g));
    m_mi.view_mut((n, 0), (n, n)).copy_from(&(-&q_hat));
    m_mi.view_mut((n, n), (n, n)).copy_from(&(&id - red.a_hat.transpose()));
    let (lu_pl, rcond_pl) = lu_rcond(&m_pl);
    let symplectic = match route {
        DareRoute::Auto => rcond_a >= rcond_pl,
        #[cfg(test)]
        DareRoute::Symplectic => true,
        #[cfg(test)]
        DareRoute::Cayley => false,
    };
    let sub = if n == 0 || symplectic {
        if n > 0 && rcond_a < EPS {
            return Err(RiccatiError::SingularA { rcond: rcond_a.max(rcond_pl) });
        }
        // SB02MD's symplectic matrix Z = [Â + G Â⁻ᵀ Q̂  −G Â⁻ᵀ; −Â⁻ᵀ Q̂  Â⁻ᵀ].
        let a_it = lu_at.try_inverse().ok_or(RiccatiError::SingularA { rcond: rcond_a })?;
        let a_it_q = &a_it * &q_hat;
        let mut z = Mat::zeros(2 * n, 2 * n);
        z.view_mut((0, 0), (n, n)).copy_from(&(&red.a_hat + &g * &a_it_q));
        z.view_mut((0, n), (n, n)).copy_from(&(-(&g * &a_it)));
        z.view_mut((n, 0), (n, n)).copy_from(&(-&a_it_q));
        z.view_mut((n, n), (n, n)).copy_from(&a_it);
        stable_graph(&z, Region::InsideUnitDisk, BOUNDARY_TOL, false)?
    } else {
        if rcond_pl < EPS {
            return Err(RiccatiError::SingularA { rcond: rcond_a.max(rcond_pl) });
        }
        // |λ| < 1 ⇔ Re((λ − 1)/(λ + 1)) < 0: the same invariant subspace [I; X].
        let c = lu_pl.solve(&m_mi).ok_or(RiccatiError::SingularA { rcond: rcond_pl })?;
        stable_graph(&c, Region::OpenLeftHalfPlane, BOUNDARY_TOL, false).map_err(|e| match e {
            RiccatiError::EigenvaluesOnBoundary { distance, threshold, condition, .. } => {
                RiccatiError::EigenvaluesOnBoundary {
                    distance,
                    threshold,
                    condition,
                    matrix: "Cayley-transformed symplectic pencil",
                    boundary: "imaginary axis (the unit circle before the transform)",
                }
            }
            other => other,
        })?
    };
    let eval = |x: Mat| -> Option<Evaluated> {
        // K = (R + BᵀXB)⁻¹ (BᵀXA + Sᵀ); residual AᵀXA − X − (AᵀXB + S)K + Q.
        let btx = b.transpose() * &x;
        let mut btxa_st = &btx * a;
        if let Some(s) = &s {
            btxa_st += s.transpose();
        }
        let r_btxb = symmetrise(&(&r + &btx * b));
        let (lu_rb, rcond_rb) = lu_rcond(&r_btxb);
        if rcond_rb < EPS {
            return None;
        }
        let gain = lu_rb.solve(&btxa_st)?;
        let atxa = a.transpose() * &x * a;
        let quad = btxa_st.transpose() * &gain;
        let res = symmetrise(&(&atxa - &x - &quad + &q));
        let denom = q.norm() + atxa.norm() + x.norm() + quad.norm();
        let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
        let acl = a - b * &gain;
        Some(Evaluated { x, gain, acl, res, residual_rel })
    };
    let first =
        eval(unbalance(&sub.y * sigma, &d)).ok_or(RiccatiError::SingularR { rcond: 0.0 })?;
    // Newton (Hewer) step: A_cᵀ Δ A_c − Δ + Res(X) = 0.
    let best = newton_refine(first, &eval, newton_steps, |acl, res| {
        crate::linalg::lyapunov::lyap_discrete(&acl.transpose(), res).ok()
    });
    finish(best, sub.rcond_u1, Region::InsideUnitDisk)
}
