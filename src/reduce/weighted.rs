//! Closed-loop (frequency-weighted) controller reduction: Enns' method with the weights of
//! the first-order change of the closed loop, by truncation or residualisation (cf. SLICOT
//! SB16AD, frequency-weighted controller reduction, with the performance-preserving
//! weights of Goddard and Glover).
//!
//! # Purpose
//! Given a generalized plant P (inputs `[w; u]`, outputs `[z; y]`, `nmeas` = dim y,
//! `ncon` = dim u) and a stabilising controller K (`u = K y`, n states, n₊ of them
//! unstable), reduces K to r states so that the closed loop
//! `T_zw = P₁₁ + P₁₂ K (I − P₂₂ K)⁻¹ P₂₁` changes little. To first order in `ΔK = K − K_r`,
//! ```text
//! ΔT_zw ≈ W_o ΔK W_i,   W_o = P₁₂ (I − K P₂₂)⁻¹ (from u to z),
//!                        W_i = (I − P₂₂ K)⁻¹ P₂₁ (from w to y),
//! ```
//! both closed-loop transfers, stable because K stabilises P. The stable part K₋ of K is
//! reduced by balancing its input-weighted controllability Gramian against its
//! output-weighted observability Gramian (Enns); the unstable part is kept exactly.
//!
//! # Method
//! 1. P is mapped to K's time base (Tustin at K's sample time when P is continuous and K
//!    discrete: the closed loop of the mapped plant is the Tustin image of the continuous
//!    one, so its H∞ norm is the same).
//! 2. The closed loop with an extra input v added to u and an extra output y gives `W_i`
//!    (w → y) and `W_o` (v → z) with the closed-loop state `x_cl` ([`lft_lower`]).
//! 3. `K₋ W_i` has the state `[x_cl; x_K]`; the K-block of its controllability Gramian is
//!    `P_E = S_Kᵀ S_K`. `W_o K₋` has the state `[x_K; x_cl]`; the K-block of its
//!    observability Gramian is `Q_E = R_Kᵀ R_K` (Hammarling factors of the augmented
//!    systems, the K columns re-triangularised by QR).
//! 4. The SVD `R_K S_Kᵀ = U Σ_E Vᵀ` (the weighted Hankel singular values Σ_E) and the
//!    balancing-free projection of balanced truncation or the residualisation of the
//!    singular perturbation approximation, as in [`crate::reduce::balred`].
//!
//! There is no a-priori bound on `‖K − K_r‖∞` or on the closed loop (Enns' method with
//! two-sided weights need not even keep K_r stable); the caller checks the closed loop.
//! The steady-state gain of K₋ is kept exactly by residualisation, as without weights.
//!
//! # References
//! - D. F. Enns, "Model reduction with balanced realizations: an error bound and a
//!   frequency weighted generalization", Proc. 23rd IEEE CDC, Las Vegas, 1984,
//!   pp. 127–132.
//! - P. J. Goddard, K. Glover, "Controller approximation: approaches for preserving H∞
//!   performance", IEEE Trans. Autom. Control 43(7), 1998, pp. 858–871 (the closed-loop
//!   weights).
//! - G. Obinata, B. D. O. Anderson, *Model Reduction for Control System Design*, Springer,
//!   2001, ch. 5 (controller reduction by frequency-weighted balancing).
//! - A. Varga, B. D. O. Anderson, "Accuracy-enhancing methods for balancing-related
//!   frequency-weighted model and controller reduction", Automatica 39(5), 2003,
//!   pp. 919–927 (the square-root form, SLICOT SB16AD).
//!
//! # Numerical aspects
//! Two Lyapunov equations of order n_cl + n₋ (n_cl = plant + controller states), about
//! 50 (n_cl + n₋)³ flops, plus the projection of [`crate::reduce::balred`]. The
//! conditioning figures are those of the projection and the residualisation.
//!
//! # Errors
//! [`WeightedError::Plant`] for a plant and controller that do not fit (dimensions, time
//! base), [`WeightedError::NotStabilising`] when K does not stabilise P, and the errors of
//! the reduction ([`ReduceError`]).

use crate::linalg::lyapunov::{lyap_chol_continuous, lyap_chol_discrete};
use crate::linalg::Mat;
use crate::lti::connect::lft_lower;
use crate::lti::discretize::c2d_tustin;
use crate::lti::gram::{hankel_svd_of_factors, GramError, HankelSvd};
use crate::lti::poles::EigenError;
use crate::lti::{StateSpace, TimeBase};
use crate::reduce::balred::{
    reduce_separated, separate_for_order, Method, ReduceWarning, Reduction, Weighting,
};
use crate::reduce::error::ReduceError;

/// Errors of the closed-loop weighted reduction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightedError {
    /// The plant and the controller do not form a closed loop.
    #[error("closed-loop weighted reduction: {0}")]
    Plant(String),
    /// The controller does not stabilise the plant (the weights are not stable).
    #[error(
        "closed-loop weighted reduction: the controller does not stabilise the plant (a \
         closed-loop pole at {re:.6} {im:+.6}i)"
    )]
    NotStabilising {
        /// Real part of the offending closed-loop pole (of the mapped plant's time base).
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// The closed-loop poles could not be computed.
    #[error("closed-loop weighted reduction: {0}")]
    Poles(#[from] EigenError),
    /// The reduction itself failed.
    #[error("{0}")]
    Reduce(#[from] ReduceError),
}

/// The weights `W_o` (u → z) and `W_i` (w → y) of the closed loop of `p` and `k`, in k's
/// time base (see the module documentation, steps 1–2).
pub fn closed_loop_weights(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    k: &StateSpace,
) -> Result<(StateSpace, StateSpace), WeightedError> {
    let p = match (p.time, k.time) {
        (TimeBase::Continuous, TimeBase::Discrete { dt }) => {
            c2d_tustin(p, dt, None).map_err(|e| WeightedError::Plant(e.to_string()))?
        }
        (a, b) if a == b => p.clone(),
        (a, b) => {
            return Err(WeightedError::Plant(format!(
                "a {a:?} plant and a {b:?} controller (only a continuous plant is mapped)"
            )))
        }
    };
    let (np, mp) = p.d.shape();
    if nmeas > np || ncon > mp {
        return Err(WeightedError::Plant(format!(
            "nmeas × ncon = {nmeas} × {ncon} does not fit the plant's {np} × {mp}"
        )));
    }
    let (nz, nw) = (np - nmeas, mp - ncon);
    // P_aug: inputs [w; v; u], outputs [z; y; y].
    let pick_cols = |m: &Mat| -> Mat {
        let mut o = Mat::zeros(m.nrows(), nw + 2 * ncon);
        o.columns_mut(0, nw + ncon).copy_from(&m.columns(0, nw + ncon));
        o.columns_mut(nw + ncon, ncon).copy_from(&m.columns(nw, ncon));
        o
    };
    let b = pick_cols(&p.b);
    let d0 = pick_cols(&p.d);
    let mut c = Mat::zeros(nz + 2 * nmeas, p.nstates());
    c.rows_mut(0, np).copy_from(&p.c);
    c.rows_mut(np, nmeas).copy_from(&p.c.rows(nz, nmeas));
    let mut d = Mat::zeros(nz + 2 * nmeas, nw + 2 * ncon);
    d.rows_mut(0, np).copy_from(&d0);
    d.rows_mut(np, nmeas).copy_from(&d0.rows(nz, nmeas));
    let paug = StateSpace::new(p.a.clone(), b, c, d, p.time)
        .map_err(|e| WeightedError::Plant(e.to_string()))?;
    let cl = lft_lower(&paug, k, nmeas, ncon).map_err(|e| WeightedError::Plant(e.to_string()))?;
    let poles = crate::lti::poles::poles(&cl)?;
    if let Some(l) = poles.iter().find(|l| match cl.time {
        TimeBase::Continuous => l.re >= 0.0,
        TimeBase::Discrete { .. } => l.norm() >= 1.0,
    }) {
        return Err(WeightedError::NotStabilising { re: l.re, im: l.im });
    }
    // cl: inputs [w; v], outputs [z; y].
    let n = cl.nstates();
    let sub = |rows: (usize, usize), cols: (usize, usize)| -> StateSpace {
        StateSpace::new(
            cl.a.clone(),
            cl.b.columns(cols.0, cols.1).into_owned(),
            cl.c.rows(rows.0, rows.1).into_owned(),
            cl.d.view((rows.0, cols.0), (rows.1, cols.1)).into_owned(),
            cl.time,
        )
        .expect("sub-blocks of a valid system")
    };
    let w_o = sub((0, nz), (nw, ncon));
    let w_i = sub((nz, nmeas), (0, nw));
    debug_assert_eq!(w_o.nstates(), n);
    Ok((w_o, w_i))
}

fn lyap_chol(time: TimeBase, a: &Mat, b: &Mat) -> Result<Mat, ReduceError> {
    let r = match time {
        TimeBase::Continuous => lyap_chol_continuous(a, b),
        TimeBase::Discrete { .. } => lyap_chol_discrete(a, b),
    };
    r.map_err(|e| ReduceError::Gram(GramError::from(e)))
}

/// The weighted Gramian factors and their SVD (steps 3–4) for the stable `g`.
fn weighted_svd(
    g: &StateSpace,
    w_o: &StateSpace,
    w_i: &StateSpace,
) -> Result<HankelSvd, ReduceError> {
    let n = g.nstates();
    let (nci, nco) = (w_i.nstates(), w_o.nstates());
    // K W_i: state [x_cl; x_K], A = [A_i 0; B_K C_i  A_K], B = [B_i; B_K D_i].
    let mut a = Mat::zeros(nci + n, nci + n);
    a.view_mut((0, 0), (nci, nci)).copy_from(&w_i.a);
    a.view_mut((nci, 0), (n, nci)).copy_from(&(&g.b * &w_i.c));
    a.view_mut((nci, nci), (n, n)).copy_from(&g.a);
    let mut b = Mat::zeros(nci + n, w_i.ninputs());
    b.rows_mut(0, nci).copy_from(&w_i.b);
    b.rows_mut(nci, n).copy_from(&(&g.b * &w_i.d));
    let u = lyap_chol(g.time, &a, &b)?;
    let s = u.columns(nci, n).into_owned().qr().r();
    // W_o K: state [x_K; x_cl], A = [A_K 0; B_o C_K  A_o], C = [D_o C_K, C_o].
    let mut a = Mat::zeros(n + nco, n + nco);
    a.view_mut((0, 0), (n, n)).copy_from(&g.a);
    a.view_mut((n, 0), (nco, n)).copy_from(&(&w_o.b * &g.c));
    a.view_mut((n, n), (nco, nco)).copy_from(&w_o.a);
    let mut c = Mat::zeros(w_o.noutputs(), n + nco);
    c.columns_mut(0, n).copy_from(&(&w_o.d * &g.c));
    c.columns_mut(n, nco).copy_from(&w_o.c);
    let v = lyap_chol(g.time, &a.transpose(), &c.transpose())?;
    let r = v.columns(0, n).into_owned().qr().r();
    hankel_svd_of_factors(s, r).map_err(ReduceError::Gram)
}

/// Reduces the controller `k` of the generalized plant `p` (`nmeas`, `ncon`) to `order`
/// states by closed-loop weighted balancing and `method` (truncation or residualisation),
/// keeping its unstable part; see the module documentation. The reduction's
/// `hankel_singular_values` are the weighted ones (Σ_E) and its `error_bound` is
/// `2 Σ` of the discarded ones, which is *not* a bound here (Enns' weighted method has
/// none); a warning says so.
pub fn weighted_balred(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    k: &StateSpace,
    order: usize,
    method: Method,
) -> Result<Reduction, WeightedError> {
    let dec = separate_for_order(k, order)?;
    let (w_o, w_i) = closed_loop_weights(p, nmeas, ncon, k)?;
    let warnings = vec![ReduceWarning::WeightedHankelValues];
    let h =
        if dec.stable.nstates() == 0 { None } else { Some(weighted_svd(&dec.stable, &w_o, &w_i)?) };
    Ok(reduce_separated(&dec, order, method, Weighting::ClosedLoop, h, warnings)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::freq::freqresp;

    /// tests/fixtures/reference/b_2dof_wuconst: its generalized plant (8 states, nmeas 2, ncon 1)
    /// and SB10AD's suboptimal controller at γ = 0.9814 (8 states, closed-loop norm 0.97117
    /// by AB13DD), from out_hinf.json.
    fn plant_and_controller() -> (StateSpace, usize, usize, StateSpace) {
        use crate::test_support::{reference_json, reference_system_of};
        let p = reference_json("b_2dof_wuconst/plant.json");
        let out = reference_json("b_2dof_wuconst/out_hinf.json");
        let k = &out["suboptimal"]["controller"];
        let (nmeas, ncon) = (p["nmeas"].as_u64().unwrap(), p["ncon"].as_u64().unwrap());
        (reference_system_of(&p), nmeas as usize, ncon as usize, reference_system_of(k))
    }

    const OMEGA: [f64; 4] = [0.01, 0.5, 3.0, 40.0];

    #[test]
    fn the_weights_are_the_first_order_change_of_the_closed_loop() {
        let (p, nmeas, ncon, k) = plant_and_controller();
        let (w_o, w_i) = closed_loop_weights(&p, nmeas, ncon, &k).unwrap();
        // ΔK: a static gain; central difference of T_zw(K ± εΔK) with ε = 1e-4.
        let delta = Mat::from_row_slice(ncon, nmeas, &[0.7, -0.4]);
        let eps = 1e-4;
        let shifted = |sign: f64| {
            let mut k2 = k.clone();
            k2.d = &k.d + &delta * (sign * eps);
            freqresp(&lft_lower(&p, &k2, nmeas, ncon).unwrap(), &OMEGA)
        };
        let (tp, tm) = (shifted(1.0), shifted(-1.0));
        let (go, gi) = (freqresp(&w_o, &OMEGA), freqresp(&w_i, &OMEGA));
        for j in 0..OMEGA.len() {
            let lin = &go[j] * delta.map(|x| x.into()) * &gi[j];
            let fd = (&tp[j] - &tm[j]) / nalgebra::Complex::new(2.0 * eps, 0.0);
            // The central difference's remainder is O(ε²) times the loop's sensitivities
            // (1.3e-6 relative at ω = 0.5 rad/s), its rounding the accuracy of the
            // closed-loop response (≈ 1e-11 absolute at low frequency, the controller's
            // poles span 1 to 2e4 rad/s) over 2ε |lin| ≈ 6e-6: ≈ 1e-6 relative either way.
            // 1e-5 still catches a wrong weight (a wrong sign or factor order is O(1)).
            let rel = (&fd - &lin).norm() / lin.norm();
            assert!(rel <= 1e-5, "ω = {}: {rel:e} (|lin| = {:e})", OMEGA[j], lin.norm());
        }
    }

    #[test]
    fn weighted_reduction_keeps_the_gain_and_the_full_order() {
        let (p, nmeas, ncon, k) = plant_and_controller();
        let n = k.nstates();
        let full = weighted_balred(&p, nmeas, ncon, &k, n, Method::Truncation).unwrap();
        assert_eq!((full.order, full.weighting), (n, Weighting::ClosedLoop));
        let (a, b) = (freqresp(&k, &OMEGA), freqresp(&full.sys, &OMEGA));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).norm() <= 1e-9 * x.norm(), "{x} vs {y}");
        }
        // Weighted residualisation keeps K(0) (the controller's poles span 1 to 2e4 rad/s:
        // the residualised block's conditioning costs a few digits, 1e-9 relative).
        let red = weighted_balred(&p, nmeas, ncon, &k, 5, Method::SingularPerturbation).unwrap();
        assert_eq!(red.order, 5);
        let (k0, r0) = (freqresp(&k, &[0.0]), freqresp(&red.sys, &[0.0]));
        let rel = (&k0[0] - &r0[0]).norm() / k0[0].norm();
        assert!(rel <= 1e-9, "K(0) off by {rel:e}");
        assert!(red.warnings.iter().any(|w| w.to_string().contains("not a bound")));
    }

    #[test]
    fn a_discrete_plant_with_a_continuous_controller_is_refused() {
        let (p, nmeas, ncon, k) = plant_and_controller();
        let pd = c2d_tustin(&p, 0.01, None).unwrap();
        let e = closed_loop_weights(&pd, nmeas, ncon, &k).unwrap_err();
        assert!(matches!(e, WeightedError::Plant(_)), "{e}");
        let e = weighted_balred(&p, nmeas, ncon, &k, 0, Method::Truncation).unwrap_err();
        assert_eq!(e, WeightedError::Reduce(ReduceError::OrderZero));
    }
}
