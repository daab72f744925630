//! The Hamiltonian matrix of a Riccati equation and its stabilizing solution `X = Ric(H)` for
//! indefinite weights, as in H∞ synthesis (cf. SB02MD's Schur step; ZDG §13.1).

use crate::linalg::riccati::refine::{newton_refine, Evaluated, NEWTON_STEPS};
use crate::linalg::riccati::solution::{HamiltonianSolution, RiccatiError, BOUNDARY_TOL};
use crate::linalg::riccati::steps::{
    balance_and_scale, check_dims, stable_graph, symmetrise, unbalance, Reduced,
};
use crate::linalg::schur::Region;
use crate::linalg::Mat;

/// The Hamiltonian `H = [A −G; −Q −Aᵀ]` (2n × 2n) of `AᵀX + XA − XGX + Q = 0`, for `A`, `G`,
/// `Q` n × n (ZDG §13.1; step 1 of the method).
pub fn hamiltonian(a: &Mat, g: &Mat, q: &Mat) -> Mat {
    let n = a.nrows();
    let mut h = Mat::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

/// The stabilizing solution `X = Ric(H)` of a general Hamiltonian matrix (cf. SB02MD's
/// Schur step; Zhou–Doyle–Glover §13.1), for indefinite weights as in H∞ synthesis.
///
/// **Purpose**: `H = [A −G; −Q −Aᵀ]` (2n × 2n, `G`, `Q` symmetric, possibly indefinite, e.g.
/// `G = B R⁻¹ Bᵀ` with `R = diag(−γ²I, I)`); find `X = Xᵀ` with `AᵀX + XA − XGX + Q = 0` and
/// `A − GX` Hurwitz, i.e. `H ∈ dom(Ric)`.
///
/// **Method**: the structure-preserving balancing and SB02MD's scaling
/// `σ = sqrt(‖Q‖_F/‖G‖_F)` of the module documentation, ordered real Schur form with the
/// open-left-half-plane eigenvalues first, `X = σ·U2 U1⁻¹` symmetrised, then the Newton
/// refinement of the module documentation with `A_c = A − GX`.
///
/// **Numerical aspects**: ~25·(2n)³ flops. The boundary test is relative, and it takes
/// each eigenvalue's own accuracy into account: an eigenvalue λ of `H_σ` (the balanced and
/// scaled Hamiltonian, similar to `H`) is reported as on the axis when
/// `|Re λ| ≤ BOUNDARY_TOL·max(1, ‖H_σ‖_F)` (`BOUNDARY_TOL = 1e-10`) or when
/// `|Re λ| ≤ min(2n·ε·κ(λ), 10·√ε)·‖H_σ‖_F`, κ(λ) its condition number
/// ([`crate::linalg::eigcond`]): the first-order error bound of a backward-stable
/// eigenvalue (Stewart & Sun 1990, IV.2; LAPACK's EERRBD with p(2n) = 2n), capped at the
/// error of a nearly defective pair. An eigenvalue on the axis is computed off it by up to
/// that bound, and a Hamiltonian's imaginary eigenvalues can be ill-conditioned: on an H∞
/// Hamiltonian of a lightly damped 19-state plant (`tests/fixtures/gp_belts08.json`) the
/// pair ±j·0.0542 on the axis has κ ≈ 5e8 and was computed at |Re λ| ≈ 6e-9·‖H_σ‖, 60
/// times `BOUNDARY_TOL`, and taken for a stable pair. Only eigenvalues within the cap are
/// examined (one complex 2n × 2n SVD each), so a spectrum off the axis costs nothing more.
/// `min_abs_real_eig` returns the distance found and `rcond_u1` the conditioning of `U1`, so
/// a γ-iteration can apply its own margins.
///
/// # Errors
/// [`RiccatiError::DimensionMismatch`] (H not square of even order), [`RiccatiError::NonFinite`],
/// [`RiccatiError::NotHamiltonian`] (structure violated by more than `1e-10` relative);
/// [`RiccatiError::EigenvaluesOnBoundary`] (with κ(λ) when the eigenvalue's own error bound
/// decided), [`RiccatiError::StableSubspaceDimension`], [`RiccatiError::SingularU1`] when
/// `H ∉ dom(Ric)`.
pub fn hamiltonian_stabilizing_solution(h: &Mat) -> Result<HamiltonianSolution, RiccatiError> {
    hamiltonian_stabilizing_solution_tol(h, BOUNDARY_TOL)
}

/// [`hamiltonian_stabilizing_solution`] with the relative boundary tolerance `tol` in place of
/// [`BOUNDARY_TOL`]: an eigenvalue with `|Re λ| ≤ tol·max(1, ‖H_σ‖_F)` is reported as on the
/// axis (and so is one within its own error bound, as there). A γ-iteration near γ_opt may
/// want `tol ≈ sqrt(ε) ≈ 1e-8`, since eigenvalues that coalesce on the axis (a Jordan block)
/// are computed off it by about `sqrt(ε)‖H‖`.
///
/// # Errors
/// As [`hamiltonian_stabilizing_solution`].
pub fn hamiltonian_stabilizing_solution_tol(
    h: &Mat,
    tol: f64,
) -> Result<HamiltonianSolution, RiccatiError> {
    let n2 = h.nrows();
    let n = n2 / 2;
    if n2 % 2 != 0 || h.ncols() != n2 {
        return Err(RiccatiError::DimensionMismatch {
            name: "H",
            expected_rows: 2 * n.max(1),
            expected_cols: 2 * n.max(1),
            rows: h.nrows(),
            cols: h.ncols(),
        });
    }
    check_dims("H", h, n2, n2)?;
    let a = h.view((0, 0), (n, n)).clone_owned();
    let h12 = h.view((0, n), (n, n)).clone_owned();
    let h21 = h.view((n, 0), (n, n)).clone_owned();
    let h22 = h.view((n, n), (n, n)).clone_owned();
    let departure = ((&h22 + a.transpose()).norm()
        + (&h12 - h12.transpose()).norm()
        + (&h21 - h21.transpose()).norm())
        / h.norm().max(f64::MIN_POSITIVE);
    if departure > 1e-10 {
        return Err(RiccatiError::NotHamiltonian { departure });
    }
    let g = symmetrise(&(-&h12));
    let q = symmetrise(&(-&h21));
    let (d, bal, sigma) =
        balance_and_scale(&Reduced { a_hat: a.clone(), g: g.clone(), q_hat: q.clone() });
    let mut hs = Mat::zeros(n2, n2);
    hs.view_mut((0, 0), (n, n)).copy_from(&bal.a_hat);
    hs.view_mut((0, n), (n, n)).copy_from(&(&bal.g * -sigma));
    hs.view_mut((n, 0), (n, n)).copy_from(&(&bal.q_hat * (-1.0 / sigma)));
    hs.view_mut((n, n), (n, n)).copy_from(&(-bal.a_hat.transpose()));
    let sub = stable_graph(&hs, Region::OpenLeftHalfPlane, tol, true)?;
    let eval = |x: Mat| -> Option<Evaluated> {
        // Residual AᵀX + XA − XGX + Q; closed loop A − GX.
        let atx = a.transpose() * &x;
        let xa = &x * &a;
        let gx = &g * &x;
        let xgx = &x * &gx;
        let res = symmetrise(&(&atx + &xa - &xgx + &q));
        let denom = q.norm() + atx.norm() + xa.norm() + xgx.norm();
        let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
        let acl = &a - gx;
        Some(Evaluated { x, gain: Mat::zeros(0, 0), acl, res, residual_rel })
    };
    let first = eval(unbalance(&sub.y * sigma, &d))
        .ok_or(RiccatiError::SingularU1 { rcond: sub.rcond_u1 })?;
    let best = newton_refine(first, &eval, NEWTON_STEPS, |acl, res| {
        crate::linalg::lyapunov::lyap_continuous(&acl.transpose(), res).ok()
    });
    Ok(HamiltonianSolution {
        x: best.x,
        min_abs_real_eig: sub.distance,
        rcond_u1: sub.rcond_u1,
        residual_rel: best.residual_rel,
    })
}
