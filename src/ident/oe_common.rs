//! One low-order model of several outputs with common poles: the minimum-variance reduction
//! of [`crate::ident::oe`] extended to the high-order ARX models of several measurements of
//! one input (the camera and the shaft-end encoders of one experiment).
//!
//! # Purpose
//! The outputs `y_i` of one experiment are measurements of one linear system: their
//! transfer functions `G_i = B_i/F` share the poles. The models `Ĝl,i = B_i(q)/F(q)`
//! (`F = 1 + f₁q⁻¹ + … + f_n q⁻ⁿ` common, `B_i = b_i,1 q⁻ⁿᵏ + …`) minimise
//!
//! ```text
//! V(θ) = Σ_i (1/λ_i) (1/N) Σ_t ( B̂n,i u(t) − B_i/F Ân,i u(t) )²,
//! ```
//! each output's output-error loss on its own high-order model's filtered input, weighted
//! by the inverse of its ARX noise variance `λ_i`. By Parseval each term is
//! `(1/2π) ∫ |Ĝn,i − Ĝl,i|² |Ân,i|² Φu / λ_i dω` and `var Ĝn,i ≈ (n/N) λ_i/(|Ân,i|² Φu)`
//! (eq. 3.23): the fit weights the distance to each high-order model by the inverse of its
//! variance, so a precise measurement (an encoder) places the poles more than a coarse one
//! (the camera), as the data warrant.
//!
//! # Method
//! 1. Starts: the poles F of each output's own reduction ([`oe::reduce_min_variance`]),
//!    each with every `B_i` fitted by linear least squares for that F fixed (the normal
//!    equations of the B columns, Cholesky).
//! 2. The Levenberg–Marquardt iteration of [`crate::ident::oe`] on V, with the channels'
//!    normal equations summed (the F block shared, one B block per output), the same
//!    stability margin and stopping rules; the start of least loss wins (by more than
//!    [`oe::SAME_MINIMUM`], so that the first output's start keeps ties).
//! 3. [`common_pole_statespace`]: one state-space model, p outputs, n states.
//!
//! # References
//! Y. C. Zhu, T. Backx, *Identification of Multivariable Industrial Processes*, Springer 1993,
//! chapters 6–7 (the multi-output asymptotic method: high-order ARX per output, then a
//! frequency-weighted reduction). L. Ljung, *System Identification*, 2nd ed., 1999, 10.2.
//!
//! # Numerical aspects
//! An iteration costs p times a single output's: O(p N n) filtering and O(p N n²) for JᵀJ,
//! plus a Cholesky of order n(1 + p).

use crate::ident::arx::{filter_qinv, ArxModel};
use crate::ident::oe::{self, Channel, CommonPoleModel, CommonStart};
use crate::ident::IdentError;
use crate::linalg::Mat;
use crate::lti::statespace::StateSpace;
use crate::lti::tf::observable_canonical_qinv;

/// The common-pole reduction of the high-order models `arx` (one per output, all of input
/// `u`) to `order` poles, started from each pole polynomial of `starts` (`[1, f₁ … f_n]`,
/// typically each output's own reduction). See the module documentation.
///
/// # Errors
/// [`IdentError::BadOrder`] for an empty model list, a start of another order, or models
/// of different input delays; the output-error fit's errors.
pub fn reduce_common_poles(
    arx: &[&ArxModel],
    u: &[f64],
    order: usize,
    starts: &[Vec<f64>],
) -> Result<CommonPoleModel, IdentError> {
    let Some(first) = arx.first() else {
        return Err(IdentError::BadOrder {
            what: "outputs",
            value: 0,
            expected: "≥ 1 high-order model".into(),
        });
    };
    let nk = first.orders.nk;
    if let Some(m) = arx.iter().find(|m| m.orders.nk != nk) {
        return Err(IdentError::BadOrder {
            what: "nk",
            value: m.orders.nk,
            expected: format!("the same input delay as the first output's, {nk}"),
        });
    }
    if let Some(f) = starts.iter().find(|f| f.len() != order + 1) {
        return Err(IdentError::BadOrder {
            what: "order",
            value: f.len().saturating_sub(1),
            expected: format!("a start with {order} poles"),
        });
    }
    // Per output: the filtered input Ân u, the high-order model's response B̂n u, and the
    // weight 1/λ (λ floored at ε² of the response's mean square: a noise-free output keeps
    // a finite weight).
    let filtered: Vec<(Vec<f64>, Vec<f64>)> =
        arx.iter().map(|m| (filter_qinv(&m.a, &[1.0], u), filter_qinv(&m.b, &[1.0], u))).collect();
    let weights: Vec<f64> = arx
        .iter()
        .zip(&filtered)
        .map(|(m, (_, yf))| {
            let ms = yf.iter().map(|v| v * v).sum::<f64>() / yf.len().max(1) as f64;
            1.0 / m.noise_variance.max(f64::EPSILON * f64::EPSILON * ms).max(f64::MIN_POSITIVE)
        })
        .collect();
    let channels: Vec<Channel> = filtered
        .iter()
        .zip(&weights)
        .map(|((uf, yf), &weight)| Channel { u: uf, y: yf, weight })
        .collect();
    let mut best: Option<CommonPoleModel> = None;
    for f in starts {
        let Some(start) = fixed_pole_start(&channels, f, order, nk) else { continue };
        let m = oe::levenberg_marquardt(&channels, order, nk, start)?;
        if best
            .as_ref()
            .is_none_or(|b| m.report.final_loss < b.report.final_loss * (1.0 - oe::SAME_MINIMUM))
        {
            best = Some(m);
        }
    }
    best.ok_or(IdentError::BadOrder {
        what: "starts",
        value: starts.len(),
        expected: "a start whose B fits exist (a stable F)".into(),
    })
}

/// The start of poles `f`: every output's B by linear least squares with F fixed (the B
/// block of the output-error normal equations at B = 0, where the error is the output
/// itself). None when F is unstable or a B block is singular.
fn fixed_pole_start(
    channels: &[Channel],
    f: &[f64],
    order: usize,
    nk: usize,
) -> Option<CommonStart> {
    if !oe::is_schur_stable(f) {
        return None;
    }
    let mut b = Vec::with_capacity(channels.len());
    for c in channels {
        let w = filter_qinv(&[1.0], f, c.u);
        let zero = vec![0.0; w.len()];
        let (jtj, jte) = oe::normal_equations(&zero, &w, c.y, order, nk);
        let block: Mat = jtj.view((order, order), (order, order)).into_owned();
        let rhs = jte.rows(order, order).into_owned();
        let x = block.cholesky()?.solve(&rhs);
        let mut bi = vec![0.0; nk];
        bi.extend(x.iter());
        b.push(bi);
    }
    Some(CommonStart { b, f: f.to_vec(), stabilized: false, source: "one output's own poles" })
}

/// The common-pole model as one discrete state-space system of sample time `dt`: n states,
/// one input, an output per B. The controllable canonical form — the transpose of each
/// output's observable canonical realisation ([`observable_canonical_qinv`]), whose A and C
/// depend on F alone: A and B are shared, output i's row of C (and D) is its B's.
///
/// # Panics
/// If `model` has no output or a B longer than F (nk > 1 or a B of more than n
/// coefficients): the pipeline's models have nk ≤ 1.
pub fn common_pole_statespace(model: &CommonPoleModel, dt: f64) -> StateSpace {
    let rows: Vec<StateSpace> =
        model.b.iter().map(|b| observable_canonical_qinv(b, &model.f, dt)).collect();
    let first = &rows[0];
    let n = first.nstates();
    let a = first.a.transpose();
    let b = first.c.transpose();
    let p = rows.len();
    let mut c = Mat::zeros(p, n);
    let mut d = Mat::zeros(p, 1);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.nstates(), n, "every output's realisation has F's order");
        for j in 0..n {
            c[(i, j)] = r.b[(j, 0)];
        }
        d[(i, 0)] = r.d[(0, 0)];
    }
    StateSpace::new(a, b, c, d, first.time).expect("finite realisations of one F")
}
