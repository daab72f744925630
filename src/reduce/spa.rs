//! Balanced singular perturbation approximation (balanced residualisation) by the
//! balancing-free square-root method (cf. SLICOT AB09BX, the kernel of AB09BD; AB09DD for
//! the residualisation formulas).
//!
//! # Purpose
//! Given a stable G = (A, B, C, D) with n states, its square-root Gramian factors and the
//! SVD `R Sᵀ = U Σ Vᵀ` ([`HankelSvd`]), and an order r ≤ n_min (n_min the number of Hankel
//! singular values above the minimality level), computes G_r = (A_r, B_r, C_r, D_r) with r
//! states: the balanced realisation of the minimal part, partitioned
//! `x = [x₁; x₂]` (x₁ the r dominant states), with `x₂` residualised instead of truncated.
//!
//! Continuous time (ẋ₂ = 0):
//! ```text
//! A_r = A₁₁ − A₁₂ A₂₂⁻¹ A₂₁,   B_r = B₁ − A₁₂ A₂₂⁻¹ B₂,
//! C_r = C₁ − C₂ A₂₂⁻¹ A₂₁,     D_r = D − C₂ A₂₂⁻¹ B₂,
//! ```
//! so `G_r(0) = G(0)`. Discrete time (x₂(k+1) = x₂(k), i.e. residualised at z = 1), with
//! `E = (I − A₂₂)⁻¹`:
//! ```text
//! A_r = A₁₁ + A₁₂ E A₂₁,   B_r = B₁ + A₁₂ E B₂,
//! C_r = C₁ + C₂ E A₂₁,     D_r = D + C₂ E B₂,
//! ```
//! so `G_r(1) = G(1)`. Either way `‖G − G_r‖∞ ≤ 2 Σ_{i>r} σᵢ` (each distinct σ counted
//! once), the bound of balanced truncation; where truncation is exact at infinite
//! frequency (`G_r(∞) = G(∞)`, continuous) SPA is exact at steady state.
//!
//! # Method
//! Balancing-free square-root form (Varga 1991): orthonormal bases
//! `Q_x = [orth(Sᵀ V₁), orth(Sᵀ V₂)]` and `Q_y = [orth(Rᵀ U₁), orth(Rᵀ U₂)]`, where the
//! index sets 1 = {1..r}, 2 = {r+1..n_min} split the dominant singular vectors; each block
//! is orthonormalised separately, so `Q_x = T_bal diag(M₁, M₂)` for the balancing
//! transformation T_bal and some invertible M₁, M₂ (and `U₁ᵀ R Sᵀ V₂ = 0` makes
//! `Q_yᵀ Q_x` block diagonal). The minimal realisation in these coordinates,
//! `(T_l A Q_x, T_l B, C Q_x, D)` with `T_l = (Q_yᵀ Q_x)⁻¹ Q_yᵀ`, is therefore the balanced
//! one up to a block-diagonal state transformation, which the residualisation formulas
//! above are invariant under. The non-minimal states (σ below the minimality level) are
//! truncated, which is exact to working precision.
//!
//! # References
//! - Y. Liu, B. D. O. Anderson, "Singular perturbation approximation of balanced systems",
//!   Int. J. Control 50(4), 1989, pp. 1379–1405 (the method and the bound, continuous).
//! - K. V. Fernando, H. Nicholson, "Singular perturbational model reduction of balanced
//!   systems", IEEE Trans. Autom. Control 27(2), 1982, pp. 466–468.
//! - A. Varga, "Balancing-free square-root algorithm for computing singular perturbation
//!   approximations", Proc. 30th IEEE CDC, Brighton, 1991, pp. 1062–1065 (the algorithm,
//!   continuous and discrete, as implemented in SLICOT AB09BX / AB09DD).
//!
//! # Numerical aspects
//! O(n³) on top of the Gramians: two QR factorisations per side, one LU of the n_min × n_min
//! `Q_yᵀ Q_x` and one of the (n_min − r)-square `A₂₂` (continuous) or `I − A₂₂` (discrete).
//! The conditioning figures are the reciprocal condition numbers of these two matrices;
//! either below ε is reported as an error. `A₂₂` of a balanced stable system is stable when
//! `σ_r > σ_{r+1}` (Pernebo–Silverman), so the residualisation is well posed away from a
//! multiple σ at the split.
//!
//! # Errors
//! [`ReduceError::SingularProjection`] when `Q_yᵀ Q_x` is singular to working precision,
//! [`ReduceError::SingularResidualisation`] when `A₂₂` (continuous) or `I − A₂₂` (discrete)
//! is.

use crate::linalg::{Mat, EPS};
use crate::lti::gram::HankelSvd;
use crate::lti::{StateSpace, TimeBase};
use crate::reduce::error::ReduceError;
use crate::reduce::truncate::{rcond, static_gain};

/// Residualises the stable system `g` (whose square-root factors and Hankel SVD are `h`)
/// onto `r` states, keeping the `nmin` dominant ones before residualising the last
/// `nmin − r`; `r ≤ nmin ≤ n`. See the module documentation (cf. AB09BX with JOB = 'N').
pub fn residualise(
    g: &StateSpace,
    h: &HankelSvd,
    r: usize,
    nmin: usize,
) -> Result<StateSpace, ReduceError> {
    let n = g.nstates();
    debug_assert!(r <= nmin && nmin <= n);
    if nmin == 0 {
        return Ok(static_gain(g));
    }
    let m = g.d.ncols();
    let orth = |x: Mat| if x.ncols() == 0 { x } else { x.qr().q() };
    let mut qx = Mat::zeros(n, nmin);
    let mut qy = Mat::zeros(n, nmin);
    let st = h.s.transpose();
    let rt = h.r.transpose();
    for (start, len) in [(0, r), (r, nmin - r)] {
        qx.columns_mut(start, len).copy_from(&orth(&st * h.v.columns(start, len)));
        qy.columns_mut(start, len).copy_from(&orth(&rt * h.u.columns(start, len)));
    }
    let mproj = qy.transpose() * &qx;
    let rc = rcond(&mproj);
    if rc.is_nan() || rc <= EPS {
        return Err(ReduceError::SingularProjection { rcond: rc });
    }
    let tl =
        mproj.lu().solve(&qy.transpose()).ok_or(ReduceError::SingularProjection { rcond: rc })?;
    let am = &tl * &g.a * &qx;
    let bm = &tl * &g.b;
    let cm = &g.c * &qx;
    let k = nmin - r;
    if k == 0 {
        // Nothing to residualise: the minimal realisation in balancing-free coordinates.
        return StateSpace::new(am, bm, cm, g.d.clone(), g.time)
            .map_err(|_| ReduceError::SingularProjection { rcond: rc });
    }
    let a11 = am.view((0, 0), (r, r));
    let a12 = am.view((0, r), (r, k));
    let a21 = am.view((r, 0), (k, r));
    let a22 = am.view((r, r), (k, k)).clone_owned();
    let (b1, b2) = (bm.rows(0, r), bm.rows(r, k));
    let (c1, c2) = (cm.columns(0, r), cm.columns(r, k));
    // F = A₂₂ − I·[discrete]: continuous x₂ = −A₂₂⁻¹(A₂₁x₁ + B₂u), discrete
    // x₂ = (I − A₂₂)⁻¹(A₂₁x₁ + B₂u); both are x₂ = −F⁻¹(A₂₁x₁ + B₂u).
    let f = match g.time {
        TimeBase::Continuous => a22,
        TimeBase::Discrete { .. } => a22 - Mat::identity(k, k),
    };
    let rf = rcond(&f);
    if rf.is_nan() || rf <= EPS {
        return Err(ReduceError::SingularResidualisation { rcond: rf });
    }
    let mut rhs = Mat::zeros(k, r + m);
    rhs.columns_mut(0, r).copy_from(&a21);
    rhs.columns_mut(r, m).copy_from(&b2);
    // X = −F⁻¹ [A₂₁ B₂]: the residualised states as a function of [x₁; u].
    let x = -f.lu().solve(&rhs).ok_or(ReduceError::SingularResidualisation { rcond: rf })?;
    let (x_a, x_b) = (x.columns(0, r), x.columns(r, m));
    let ar = a11 + a12 * x_a;
    let br = b1 + a12 * x_b;
    let cr = c1 + c2 * x_a;
    let dr = &g.d + c2 * x_b;
    StateSpace::new(ar, br, cr, dr, g.time)
        .map_err(|_| ReduceError::SingularResidualisation { rcond: rf })
}
