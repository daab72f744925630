//! Step 3 of balanced truncation: the balancing-free square-root projection onto the r
//! dominant states (Safonov–Chiang's Schur method in Varga's square-root form; cf. SLICOT
//! AB09AX, the kernel of AB09AD), and the order-0 reduction (the static gain).
//!
//! # Method
//! Orthonormal bases `Qx` of `Sᵀ V₁` and `Qy` of `Rᵀ U₁` (V₁, U₁ the first r singular
//! vectors of `R Sᵀ = U Σ Vᵀ`, [`HankelSvd`]), `T_l = (Qyᵀ Qx)⁻¹ Qyᵀ`, `T_r = Qx`, and
//! `G_r = (T_l A T_r, T_l B, C T_r, D)`.
//!
//! # Errors
//! [`ReduceError::SingularProjection`] when `Qyᵀ Qx` is singular to working precision
//! (reciprocal condition ≤ ε).

use crate::linalg::{Mat, EPS};
use crate::lti::gram::HankelSvd;
use crate::lti::StateSpace;
use crate::reduce::error::ReduceError;

/// Reciprocal 2-norm condition number of a square matrix (0 for an empty or singular one
/// counts as singular; an empty matrix has 1).
pub(crate) fn rcond(m: &Mat) -> f64 {
    if m.nrows() == 0 {
        return 1.0;
    }
    let s = m.singular_values();
    let (smax, smin) = s.iter().fold((0.0f64, f64::INFINITY), |(a, b), x| (a.max(*x), b.min(*x)));
    if smax > 0.0 {
        smin / smax
    } else {
        0.0
    }
}

/// The static gain `D` of `g` as a system without states (the reduction to order 0 of its
/// stable part).
pub(crate) fn static_gain(g: &StateSpace) -> StateSpace {
    let (p, m) = g.d.shape();
    StateSpace::new(Mat::zeros(0, 0), Mat::zeros(0, m), Mat::zeros(p, 0), g.d.clone(), g.time)
        .expect("a static gain is valid")
}

/// Step 3: the balancing-free square-root projection onto r states.
pub(crate) fn project(g: &StateSpace, h: &HankelSvd, r: usize) -> Result<StateSpace, ReduceError> {
    if r == 0 {
        return Ok(static_gain(g));
    }
    let qx = (h.s.transpose() * h.v.columns(0, r)).qr().q();
    let qy = (h.r.transpose() * h.u.columns(0, r)).qr().q();
    let m = qy.transpose() * &qx;
    let rcond = rcond(&m);
    if rcond.is_nan() || rcond <= EPS {
        return Err(ReduceError::SingularProjection { rcond });
    }
    let lu = m.lu();
    let tl = lu.solve(&qy.transpose()).ok_or(ReduceError::SingularProjection { rcond })?;
    let ar = &tl * &g.a * &qx;
    let br = &tl * &g.b;
    let cr = &g.c * &qx;
    StateSpace::new(ar, br, cr, g.d.clone(), g.time)
        .map_err(|_| ReduceError::SingularProjection { rcond })
}
