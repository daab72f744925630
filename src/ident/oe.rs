//! Output-error estimation and the minimum-variance reduction of a high-order ARX model
//! (Zhu & Backx 1993; thesis section 3.3).
//!
//! # Purpose
//! The low-order model `Ĝl(q) = B(q)/F(q)`, `F = 1 + f₁q⁻¹ + … + f_n q⁻ⁿ`,
//! `B = b₁q⁻ⁿᵏ + … + b_n q⁻⁽ⁿᵏ⁺ⁿ⁻¹⁾`, minimises the output-error loss
//!
//! ```text
//! V(θ) = (1/N) Σ_t ( y_f(t) − B/F u_f(t) )²,   u_f = Ân(q) u,   y_f = Ĝn Ân u = B̂n(q) u,
//! ```
//! i.e. the high-order model's response to the `Ân`-filtered input. By Parseval, as N → ∞,
//! `V = (1/2π) ∫ |Ĝn − Ĝl|² |Ân|² Φu dω`, and since `var Ĝn ≈ (n/N) λ/(|Ân|² Φu)` (eq. 3.23)
//! the fit weights the distance to Ĝn by the inverse of its variance: the minimum-variance
//! low-order estimate (after eq. 3.27).
//!
//! # Method
//! 1. Initial estimates: the Steiglitz–McBride iteration (at most 10 ARX fits of the
//!    `1/F`-prefiltered data, F from the previous fit; unstable roots of F are reflected into
//!    the unit disk, `z → 1/z̄`, radius capped at 0.999; the iterate of least OE loss is kept),
//!    and, for the reduction with nk = 1, the balanced truncation of the high-order model
//!    (cf. AB09AD; [`balred_schur`]) when it succeeds.
//!    Step 2 runs from each; the result of least loss is returned.
//! 2. Levenberg–Marquardt on V: the Jacobian columns are `∂ŷ/∂b_k = q^{−(nk+k−1)}/F u_f` and
//!    `∂ŷ/∂f_k = −q⁻ᵏ/F ŷ`; the step solves `(JᵀJ + μ diag JᵀJ) δ = Jᵀε` (Cholesky). F is
//!    kept strictly inside the unit disk, in `|z| ≤ 1 − 1/(100N)` ([`stability_margin`]:
//!    a pole closer to the circle decays by less than 1 % over the record): a step is taken
//!    if it stays inside (Schur–Cohn test on F(r z)) and lowers V, otherwise μ ← 10μ. Stops when the relative gradient
//!    `‖Jᵀε‖/(‖J‖_F ‖ε‖)` is below 1e-10, or when the relative decrease of V is below 1e-12
//!    or μ exceeds 1e12 (no descent direction left); the latter two are a minimum (converged)
//!    only with the relative gradient below [`STALL_GRADIENT`] and F off the margin,
//!    otherwise the report says that the steps stalled, or that the fit reached the
//!    stability margin with the loss still decreasing towards the unit circle; at most 100
//!    iterations.
//!
//! # References
//! - Y. C. Zhu, T. Backx, *Identification of Multivariable Industrial Processes*, Springer
//!   1993, chapter 6.
//! - L. Ljung, *System Identification*, 2nd ed., 1999, sections 4.2 (OE), 10.2 (Gauss–Newton /
//!   Levenberg–Marquardt), 10.4 (Steiglitz–McBride).
//! - K. Steiglitz, L. E. McBride, IEEE Trans. Automatic Control 10(4), 1965.
//!
//! # Numerical aspects
//! Each iteration costs O(N n) for the filtering and O(N n²) for JᵀJ (n ≤ 10 in practice).
//! The result is a local minimum; the report says how the iteration ended.

use crate::ident::arx::{arx_fit, dot, filter_qinv, ArxModel, ArxOrders};
use crate::ident::IdentError;
use crate::linalg::Mat;
use crate::lti::poles::EigenError;
use crate::lti::poly::{poly_from_roots, poly_roots};
use crate::lti::tf::{observable_canonical_qinv, tf_from_statespace};
// The one stage this stage uses, one way: a balanced truncation of the ARX model is a start
// of the output-error search (reduce imports nothing of ident).
use crate::reduce::balred_schur;
use nalgebra::Complex;

/// How the output-error iteration went.
#[derive(Debug, Clone, PartialEq)]
pub struct OeReport {
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
    /// Loss V of the initial (Steiglitz–McBride) estimate.
    pub initial_loss: f64,
    /// Loss V at the end.
    pub final_loss: f64,
    /// V divided by the mean square of the fitted output (0 = perfect fit).
    pub relative_loss: f64,
    /// The relative gradient ‖Jᵀε‖/(‖J‖_F ‖ε‖) at the end.
    pub relative_gradient: f64,
    /// True when a stopping test was met (not the iteration limit).
    pub converged: bool,
    /// Why the iteration stopped.
    pub stop_reason: String,
    /// True when the initial estimate had roots of F reflected into the unit disk.
    pub stabilized_initial: bool,
    /// The initial estimate the returned model started from.
    pub start: String,
    /// True when the fit stopped at the stability margin ([`stability_margin`]) without a
    /// minimum: the loss still decreases towards the unit circle.
    pub at_stability_margin: bool,
    /// The largest |pole| of the model, max |root of F|.
    pub max_pole_modulus: f64,
}

/// An output-error model `B/F` with its fit report.
#[derive(Debug, Clone, PartialEq)]
pub struct OeModel {
    /// `[0 × nk, b₁ … b_n]` in powers of q⁻¹.
    pub b: Vec<f64>,
    /// `[1, f₁ … f_n]` in powers of q⁻¹.
    pub f: Vec<f64>,
    /// How the fit went.
    pub report: OeReport,
}

const MAX_ITER: usize = 100;
const SM_ITER: usize = 10;

/// Minimum-variance reduction of a high-order ARX model to order `order` (see the module
/// documentation): output-error fit of `B̂n u` to `Ân u`.
pub fn reduce_min_variance(arx: &ArxModel, u: &[f64], order: usize) -> Result<OeModel, IdentError> {
    let uf = filter_qinv(&arx.a, &[1.0], u);
    let yf = filter_qinv(&arx.b, &[1.0], u);
    let mut starts = vec![steiglitz_mcbride(&uf, &yf, order, arx.orders.nk)?];
    if arx.orders.nk == 1 {
        if let Some(bt) = balanced_truncation_start(arx, order) {
            starts.push(bt);
        }
    }
    oe_from_starts(&uf, &yf, order, arx.orders.nk, starts)
}

/// `(B, F)` of the balanced truncation of the high-order model B̂n/Ân to `order` (strictly
/// proper since B̂n has b₀ = 0 at nk = 1), or None when it fails or is unstable.
fn balanced_truncation_start(arx: &ArxModel, order: usize) -> Option<Start> {
    let high = observable_canonical_qinv(&arx.b, &arx.a, 1.0);
    let red = balred_schur(&high, order).ok()?;
    let tf = tf_from_statespace(&red.sys, 0, 0).ok()?;
    let lead = *tf.den.first()?;
    let n = tf.den.len() - 1;
    if n != order || lead == 0.0 || tf.num.len() > n {
        return None;
    }
    let f: Vec<f64> = tf.den.iter().map(|v| v / lead).collect();
    if !is_schur_stable(&f) {
        return None;
    }
    // num has degree ≤ n − 1 in z: in q⁻¹ it starts at q^{−(n − deg)}.
    let mut b = vec![0.0; n + 1 - tf.num.len()];
    b.extend(tf.num.iter().map(|v| v / lead));
    Some(Start { b, f, stabilized: false, source: "balanced truncation" })
}

/// An initial estimate for the Levenberg–Marquardt iteration.
#[derive(Debug, Clone)]
struct Start {
    b: Vec<f64>,
    f: Vec<f64>,
    stabilized: bool,
    source: &'static str,
}

impl Start {
    /// The start of a fit with one output.
    fn common(self) -> CommonStart {
        CommonStart { b: vec![self.b], f: self.f, stabilized: self.stabilized, source: self.source }
    }
}

/// An initial estimate of a common-pole fit: one F, a B per output.
#[derive(Debug, Clone)]
pub(crate) struct CommonStart {
    pub(crate) b: Vec<Vec<f64>>,
    pub(crate) f: Vec<f64>,
    pub(crate) stabilized: bool,
    pub(crate) source: &'static str,
}

/// One output of an output-error fit: the (filtered) input, the output it is fitted to, and
/// the weight of its squared errors in the loss.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Channel<'a> {
    pub(crate) u: &'a [f64],
    pub(crate) y: &'a [f64],
    pub(crate) weight: f64,
}

/// Output-error models `B_i/F` of several outputs with common poles, fitted together: the
/// loss is `Σ_i weight_i · V_i`.
#[derive(Debug, Clone, PartialEq)]
pub struct CommonPoleModel {
    /// Per output `[0 × nk, b₁ … b_n]` in powers of q⁻¹.
    pub b: Vec<Vec<f64>>,
    /// `[1, f₁ … f_n]` in powers of q⁻¹, common to every output.
    pub f: Vec<f64>,
    /// How the fit went (losses are the weighted sums).
    pub report: OeReport,
}

impl CommonPoleModel {
    /// The model of one output (a fit with one channel).
    fn into_single(mut self) -> OeModel {
        let b = self.b.swap_remove(0);
        OeModel { b, f: self.f, report: self.report }
    }
}

/// Output-error fit of `y ≈ B/F u` with `n = order` poles and `order` B coefficients from
/// delay `nk`, from zero initial conditions, started from Steiglitz–McBride. See the module
/// documentation.
pub fn oe_fit(u: &[f64], y: &[f64], order: usize, nk: usize) -> Result<OeModel, IdentError> {
    let start = steiglitz_mcbride(u, y, order, nk)?;
    oe_from_starts(u, y, order, nk, vec![start])
}

fn check_sizes(n: usize, order: usize, nk: usize) -> Result<ArxOrders, IdentError> {
    if order == 0 {
        return Err(IdentError::BadOrder { what: "order", value: 0, expected: "≥ 1".into() });
    }
    let orders = ArxOrders { na: order, nb: order, nk };
    if n < orders.min_samples() {
        return Err(IdentError::TooFewSamples {
            samples: n,
            needed: orders.min_samples(),
            what: format!("an output-error model of order {order}"),
        });
    }
    Ok(orders)
}

fn steiglitz_mcbride(u: &[f64], y: &[f64], order: usize, nk: usize) -> Result<Start, IdentError> {
    let n = u.len().min(y.len());
    let orders = check_sizes(n, order, nk)?;
    let (u, y) = (&u[..n], &y[..n]);
    let mut f = vec![1.0];
    let mut best: Option<(Start, f64)> = None;
    for _ in 0..SM_ITER {
        let uk = filter_qinv(&[1.0], &f, u);
        let yk = filter_qinv(&[1.0], &f, y);
        let m = arx_fit(&uk, &yk, orders)?;
        let (f_new, reflected) = stabilize(&m.a)?;
        let v = oe_loss(&m.b, &f_new, u, y);
        let change = f_new.iter().zip(&f).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        if best.as_ref().is_none_or(|(_, vb)| v < *vb) {
            let s = Start {
                b: m.b.clone(),
                f: f_new.clone(),
                stabilized: reflected,
                source: "Steiglitz–McBride",
            };
            best = Some((s, v));
        }
        f = f_new;
        if change < 1e-10 {
            break;
        }
    }
    Ok(best.expect("at least one Steiglitz–McBride step ran").0)
}

fn oe_from_starts(
    u: &[f64],
    y: &[f64],
    order: usize,
    nk: usize,
    starts: Vec<Start>,
) -> Result<OeModel, IdentError> {
    let n = u.len().min(y.len());
    check_sizes(n, order, nk)?;
    let (u, y) = (&u[..n], &y[..n]);
    let mut best: Option<OeModel> = None;
    for s in starts {
        let channel = [Channel { u, y, weight: 1.0 }];
        let m = levenberg_marquardt(&channel, order, nk, s.common())?.into_single();
        if best
            .as_ref()
            .is_none_or(|b| m.report.final_loss < b.report.final_loss * (1.0 - SAME_MINIMUM))
        {
            best = Some(m);
        }
    }
    Ok(best.expect("at least one start"))
}

/// A later start replaces an earlier one only with a loss lower by more than this share: the
/// iterations stop when a step lowers the loss by less than 1e-12 of it, so two starts that
/// end in the same minimum can differ by ~1e-10 and by rounding, and the choice between them
/// must not flip on the last bits (which start wins changes the low-order model only within
/// that minimum's flat directions, but every later stage sees it).
pub(crate) const SAME_MINIMUM: f64 = 1e-8;

/// Relative gradient below which a stop on a negligible decrease is a minimum: at a
/// minimum the gradient vanishes, and the stops on a relative decrease of 1e-12 of the
/// pipeline's models come at 1e-11 … 2e-9 (the default plant's 25); a decrease that small
/// with the gradient still above 1e-6 is a stall (the steps shrank), not a minimum.
pub const STALL_GRADIENT: f64 = 1e-6;

/// The stability margin of the output-error fit for `n` samples: the poles of F are kept in
/// `|z| ≤ 1 − 1/(100 n)`. A pole with `1 − |z| < 1/(100 n)` decays by less than 1 % over the
/// whole record, so the data cannot tell it from one on the unit circle (or outside it); a
/// fit that wants one has reached the stability boundary, and says so instead of creeping
/// towards it (a low-order pole at 1 − |z| = 2e-14 reported as converged on main at
/// 183b145).
pub fn stability_margin(n: usize) -> f64 {
    1.0 / (100.0 * n.max(1) as f64)
}

/// True when all roots of F lie in `|z| ≤ r` (Schur–Cohn on `F(r z)`).
fn within_radius(f: &[f64], r: f64) -> bool {
    let scaled: Vec<f64> = f.iter().enumerate().map(|(i, v)| v / r.powi(i as i32)).collect();
    is_schur_stable(&scaled)
}

/// The Levenberg–Marquardt iteration of the module documentation, on the weighted sum of
/// the channels' losses: θ = (f₁ … f_n, B of channel 1, …, B of channel p); JᵀJ is the sum
/// of the channels' weighted normal equations, whose F block they share and whose B blocks
/// are each one channel's. With one channel of weight 1 it is the single-output fit,
/// operation for operation.
pub(crate) fn levenberg_marquardt(
    channels: &[Channel],
    order: usize,
    nk: usize,
    start: CommonStart,
) -> Result<CommonPoleModel, IdentError> {
    let n = channels[0].u.len();
    let ms_y = channels
        .iter()
        .fold(0.0, |acc, c| acc + c.weight * (c.y.iter().map(|v| v * v).sum::<f64>() / n as f64));
    let CommonStart { mut b, mut f, stabilized: stabilized_initial, source } = start;
    let loss = |b: &[Vec<f64>], f: &[f64]| {
        channels.iter().zip(b).fold(0.0, |acc, (c, b)| acc + c.weight * oe_loss(b, f, c.u, c.y))
    };
    let margin = stability_margin(n);
    let r_max = 1.0 - margin;
    if !within_radius(&f, r_max) {
        f = stabilize_to(&f, r_max)?.0;
    }
    let initial_loss = loss(&b, &f);
    let p = channels.len();
    let d = order * (1 + p);
    let mut v = initial_loss;
    let mut mu = 1e-3;
    let mut iterations = 0;
    let mut rel_grad = f64::INFINITY;
    let mut converged = false;
    let mut at_margin = false;
    let mut stop_reason = format!("iteration limit {MAX_ITER} reached");
    let mut yhat: Vec<Vec<f64>> =
        channels.iter().zip(&b).map(|(c, b)| filter_qinv(b, &f, c.u)).collect();
    // Why a stop that is not at a minimum came where it did.
    let stalled = |rel_grad: f64, at_margin: bool, what: &str| -> String {
        if at_margin {
            format!(
                "{what} at the stability margin |z| = 1 − {:.1e} with the relative gradient still {rel_grad:.2e}: the loss decreases towards the unit circle (the data want a pole of F on or outside it), so this is the best stable model of this order only up to that margin, not a minimum",
                1.0 - r_max
            )
        } else {
            format!("{what} with the relative gradient still {rel_grad:.2e} (above {STALL_GRADIENT:.0e}): the steps stalled before a minimum")
        }
    };
    while iterations < MAX_ITER {
        let mut jtj = Mat::zeros(d, d);
        let mut jte = nalgebra::DVector::zeros(d);
        let mut e_square = 0.0;
        for (k, (c, yh)) in channels.iter().zip(&yhat).enumerate() {
            let w = filter_qinv(&[1.0], &f, c.u);
            let z = filter_qinv(&[1.0], &f, yh);
            let eps: Vec<f64> = c.y.iter().zip(yh).map(|(a, p)| a - p).collect();
            let (jk, ek) = normal_equations(&z, &w, &eps, order, nk);
            // Channel k's B sits at order·(1 + k); its F block is shared.
            let at = |i: usize| if i < order { i } else { order * (1 + k) + i - order };
            for i in 0..2 * order {
                jte[at(i)] += c.weight * ek[i];
                for j in 0..2 * order {
                    jtj[(at(i), at(j))] += c.weight * jk[(i, j)];
                }
            }
            e_square += c.weight * eps.iter().map(|e| e * e).sum::<f64>();
        }
        let e_norm = e_square.sqrt();
        // ‖J‖_F = sqrt(trace JᵀJ).
        let j_norm = (0..d).map(|i| jtj[(i, i)]).sum::<f64>().sqrt();
        rel_grad = jte.norm() / (j_norm * e_norm).max(f64::MIN_POSITIVE);
        if rel_grad < 1e-10 {
            converged = true;
            stop_reason = format!("relative gradient {rel_grad:.2e} below 1e-10");
            break;
        }
        iterations += 1;
        let mut stepped = false;
        let mut decrease = f64::INFINITY;
        // Whether this iteration's steps ran into the margin.
        let mut hit_margin = false;
        while mu <= 1e12 {
            let mut lhs = jtj.clone();
            for i in 0..d {
                lhs[(i, i)] += mu * jtj[(i, i)].max(f64::MIN_POSITIVE);
            }
            let Some(chol) = lhs.cholesky() else {
                mu *= 10.0;
                continue;
            };
            let delta = chol.solve(&jte);
            let trial = |tau: f64| {
                let mut f_try = f.clone();
                let mut b_try = b.clone();
                for i in 0..order {
                    f_try[i + 1] += tau * delta[i];
                    for (k, bk) in b_try.iter_mut().enumerate() {
                        bk[nk + i] += tau * delta[order * (1 + k) + i];
                    }
                }
                (b_try, f_try)
            };
            // A step that leaves |z| ≤ r_max is rejected (μ ← 10μ, a shorter step closer to
            // the gradient); that it ran into the margin is recorded, so that a stop there is
            // reported as the margin and not as convergence.
            let (b_try, f_try) = trial(1.0);
            if !within_radius(&f_try, r_max) {
                hit_margin = true;
                mu *= 10.0;
                continue;
            }
            let yhat_try: Vec<Vec<f64>> =
                channels.iter().zip(&b_try).map(|(c, b)| filter_qinv(b, &f_try, c.u)).collect();
            let v_try = channels
                .iter()
                .zip(&yhat_try)
                .fold(0.0, |acc, (c, yh)| acc + c.weight * mean_square_error(c.y, yh));
            if v_try < v {
                decrease = (v - v_try) / v.max(f64::MIN_POSITIVE);
                b = b_try;
                f = f_try;
                v = v_try;
                yhat = yhat_try;
                mu = (mu / 10.0).max(1e-12);
                stepped = true;
                break;
            }
            mu *= 10.0;
        }
        // At the margin: this iteration's steps were cut by it, or F is within twice the
        // margin of the unit circle.
        at_margin = hit_margin || !within_radius(&f, 1.0 - 2.0 * margin);
        // A loss at the rounding level of the fitted output (an exact fit) is a minimum
        // whatever its relative gradient, which then measures rounding.
        let exact = v <= (100.0 * f64::EPSILON).powi(2) * ms_y;
        if stepped && decrease < 1e-12 {
            if (rel_grad <= STALL_GRADIENT || exact) && !at_margin {
                converged = true;
                stop_reason = format!(
                    "relative decrease of the loss {decrease:.2e} below 1e-12 at relative gradient {rel_grad:.2e}"
                );
            } else {
                stop_reason = stalled(
                    rel_grad,
                    at_margin,
                    &format!("relative decrease of the loss {decrease:.2e} below 1e-12"),
                );
            }
            break;
        }
        if !stepped {
            if (rel_grad <= STALL_GRADIENT || exact) && !at_margin {
                converged = true;
                stop_reason = format!(
                    "no step lowers the loss (damping beyond 1e12) at relative gradient {rel_grad:.2e}: a minimum to working precision"
                );
            } else {
                stop_reason =
                    stalled(rel_grad, at_margin, "no step lowers the loss (damping beyond 1e12)");
            }
            break;
        }
    }
    if !converged && iterations == MAX_ITER && at_margin {
        stop_reason = stalled(rel_grad, true, &format!("iteration limit {MAX_ITER} reached"));
    }
    let report = OeReport {
        iterations,
        initial_loss,
        final_loss: v,
        relative_loss: v / ms_y.max(f64::MIN_POSITIVE),
        relative_gradient: rel_grad,
        converged,
        stop_reason,
        stabilized_initial,
        start: source.to_string(),
        at_stability_margin: at_margin && !converged,
        max_pole_modulus: max_root_modulus(&f)?,
    };
    Ok(CommonPoleModel { b, f, report })
}

/// The largest |root| of `z^n + p₁ z^{n−1} + … + p_n` (0 for a constant).
///
/// # Errors
/// [`EigenError`] if the roots cannot be computed.
pub fn max_root_modulus(p: &[f64]) -> Result<f64, EigenError> {
    Ok(poly_roots(p)?.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// Mean square output error of `B/F` on the data.
pub(crate) fn oe_loss(b: &[f64], f: &[f64], u: &[f64], y: &[f64]) -> f64 {
    mean_square_error(y, &filter_qinv(b, f, u))
}

/// Mean of `(y − ŷ)²`.
fn mean_square_error(y: &[f64], yhat: &[f64]) -> f64 {
    y.iter().zip(yhat).map(|(a, p)| (a - p) * (a - p)).sum::<f64>() / y.len() as f64
}

/// `JᵀJ` and `Jᵀε` of the output-error Jacobian `J = ∂ŷ/∂θ`, θ = (f₁ … f_n, b_nk …), from
/// its columns' structure instead of the N × 2·order matrix: the column of `f_k` is `−z`
/// delayed by k (`z = ŷ/F`), that of the j-th B coefficient is `w = u/F` delayed by nk + j,
/// both zero before the delay. Entry (i, j) of JᵀJ is a lagged product of two of the
/// signals over the samples where both columns are defined; the entries on one diagonal of a
/// block share all but their last few samples, summed once.
pub(crate) fn normal_equations(
    z: &[f64],
    w: &[f64],
    eps: &[f64],
    order: usize,
    nk: usize,
) -> (Mat, nalgebra::DVector<f64>) {
    let n = eps.len();
    let d = 2 * order;
    // Column c: (sign, signal index 0 = z / 1 = w, delay).
    let column = |c: usize| -> (f64, usize, usize) {
        if c < order {
            (-1.0, 0, c + 1)
        } else {
            (1.0, 1, nk + c - order)
        }
    };
    let signal = |k: usize| if k == 0 { z } else { w };
    // Every entry is a lagged product Σ_{τ=0}^{e−1} a[τ+l]·b[τ] ending at e = N − k_b, and
    // every e is at least N − k_max. The part up to N − k_max is the same for all the entries
    // of one signal pair and lag: one dot product, computed once. Each entry adds its own few
    // end samples to it. Only additions, so the accuracy is a dot product's, relative to the
    // entry's own terms.
    let k_max = order.max(nk + order - 1);
    let common = n.saturating_sub(k_max);
    let max_lag = 2 * order + nk;
    let mut shared: Vec<Option<f64>> = vec![None; 4 * (max_lag + 1)];
    let mut lagged = |a: usize, b: usize, l: usize, e: usize| -> f64 {
        let (xa, xb) = (signal(a), signal(b));
        let slot = &mut shared[(2 * a + b) * (max_lag + 1) + l];
        let head = *slot.get_or_insert_with(|| dot(&xa[l..l + common], &xb[..common]));
        head + (common..e).map(|t| xa[t + l] * xb[t]).sum::<f64>()
    };
    let mut jtj = Mat::zeros(d, d);
    let mut jte = nalgebra::DVector::zeros(d);
    for i in 0..d {
        let (si, ai, ki) = column(i);
        if ki >= n {
            continue;
        }
        jte[i] = si * dot(&signal(ai)[..n - ki], &eps[ki..]);
        for j in i..d {
            let (sj, aj, kj) = column(j);
            if ki.max(kj) >= n {
                continue;
            }
            // Order the pair so that `a` has the smaller delay: Σ_{τ=0}^{N−1−k_b} a[τ+l]·b[τ]
            // with l = k_b − k_a.
            let ((a, ka), (b, kb)) =
                if ki <= kj { ((ai, ki), (aj, kj)) } else { ((aj, kj), (ai, ki)) };
            let v = si * sj * lagged(a, b, kb - ka, n - kb);
            jtj[(i, j)] = v;
            jtj[(j, i)] = v;
        }
    }
    (jtj, jte)
}

/// True when all roots of `z^n + p₁ z^{n−1} + … + p_n` (`p = [1, p₁ … p_n]`) lie strictly
/// inside the unit circle (Schur–Cohn step-down recursion on the reflection coefficients).
pub fn is_schur_stable(p: &[f64]) -> bool {
    let mut a: Vec<f64> = p.iter().map(|v| v / p[0]).collect();
    while a.len() > 1 {
        let m = a.len() - 1;
        let k = a[m];
        if k.is_nan() || k.abs() >= 1.0 {
            return false;
        }
        let s = 1.0 - k * k;
        a = (0..m).map(|i| (a[i] - k * a[m - i]) / s).collect();
    }
    true
}

/// Reflects roots of F outside the unit disk to `1/z̄` (radius capped at 0.999); returns the
/// polynomial and whether anything changed.
fn stabilize(f: &[f64]) -> Result<(Vec<f64>, bool), EigenError> {
    if is_schur_stable(f) {
        return Ok((f.to_vec(), false));
    }
    stabilize_to(f, 0.999)
}

/// Reflects roots of F outside the unit disk to `1/z̄` and caps their radius at `r_cap`.
fn stabilize_to(f: &[f64], r_cap: f64) -> Result<(Vec<f64>, bool), EigenError> {
    let roots: Vec<Complex<f64>> = poly_roots(f)?
        .into_iter()
        .map(|z| {
            let r = z.norm();
            let z = if r >= 1.0 { 1.0 / z.conj() } else { z };
            if z.norm() > r_cap {
                z * (r_cap / z.norm())
            } else {
                z
            }
        })
        .collect();
    Ok((poly_from_roots(&roots), true))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_input(n: usize) -> Vec<f64> {
        // A deterministic, broadband input (a linear congruential sequence, centred).
        crate::test_support::lcg(12345, n)
    }

    #[test]
    fn structured_normal_equations_equal_the_dense_jacobians() {
        // JᵀJ and Jᵀε from the lagged products against the explicit N × 2·order Jacobian
        // (columns −z delayed by k and w delayed by nk + j), for delays 0, 1 and 3, a record
        // shorter than the largest delay plus one, and a signal that ends in a spike. Both sum the same products in a
        // different order: the difference is rounding, ≤ 8·N·ε relative to Σ|products|
        // (the Cauchy–Schwarz bound sqrt(JᵀJ_ii·JᵀJ_jj)).
        // The last case ends in a spike of 1e8 that only some entries reach (a sum that
        // included it and took it out again would lose every digit of the others).
        let u = test_input(700);
        let z: Vec<f64> = filter_qinv(&[1.0], &[1.0, -0.9, 0.3], &u);
        let w: Vec<f64> = filter_qinv(&[1.0], &[1.0, -0.5], &u);
        let eps: Vec<f64> = u.iter().rev().map(|v| 0.3 * v).collect();
        let mut z_spike = z.clone();
        z_spike[699] = 1e8;
        for (order, nk, n, spike) in [
            (4, 1, 700, false),
            (6, 0, 700, false),
            (3, 3, 700, false),
            (5, 1, 4, false),
            (2, 1, 700, true),
        ] {
            let z = if spike { &z_spike[..n] } else { &z[..n] };
            let (w, eps) = (&w[..n], &eps[..n]);
            let d = 2 * order;
            let jac = Mat::from_fn(n, d, |t, c| {
                let (sign, x, k) =
                    if c < order { (-1.0, z, c + 1) } else { (1.0, w, nk + c - order) };
                if t >= k {
                    sign * x[t - k]
                } else {
                    0.0
                }
            });
            let want = jac.transpose() * &jac;
            let want_e = jac.transpose() * nalgebra::DVector::from_column_slice(eps);
            let (got, got_e) = normal_equations(z, w, eps, order, nk);
            let tol = 8.0 * n as f64 * f64::EPSILON;
            for i in 0..d {
                for j in 0..d {
                    let scale = (want[(i, i)] * want[(j, j)]).sqrt().max(f64::MIN_POSITIVE);
                    assert!(
                        (got[(i, j)] - want[(i, j)]).abs() <= tol * scale,
                        "order {order} nk {nk} N {n}: JᵀJ[{i},{j}] {} vs {}",
                        got[(i, j)],
                        want[(i, j)]
                    );
                }
                let e_norm = eps.iter().map(|e| e * e).sum::<f64>().sqrt();
                let scale = (want[(i, i)].sqrt() * e_norm).max(f64::MIN_POSITIVE);
                assert!((got_e[i] - want_e[i]).abs() <= tol * scale, "Jᵀε[{i}]");
            }
        }
    }

    #[test]
    fn recovers_an_exact_oe_system() {
        // y = (q⁻¹ + 0.5q⁻²)/(1 − 1.5q⁻¹ + 0.7q⁻²) u exactly: the minimum has V = 0.
        let u = test_input(1000);
        let y = filter_qinv(&[0.0, 1.0, 0.5], &[1.0, -1.5, 0.7], &u);
        let m = oe_fit(&u, &y, 2, 1).unwrap();
        for (x, e) in m.f.iter().zip([1.0, -1.5, 0.7]) {
            assert!((x - e).abs() < 1e-8, "f {x} vs {e}");
        }
        for (x, e) in m.b.iter().zip([0.0, 1.0, 0.5]) {
            assert!((x - e).abs() < 1e-8, "b {x} vs {e}");
        }
        assert!(m.report.converged, "{:?}", m.report);
    }

    #[test]
    fn oe_beats_equation_error_under_coloured_output_noise() {
        // Output error with white measurement noise: ARX is biased, OE is not (Ljung §8.3).
        let u = test_input(3000);
        let y0 = filter_qinv(&[0.0, 0.5, 0.3], &[1.0, -1.6, 0.8], &u);
        let noise = test_input(3100);
        let y: Vec<f64> = y0.iter().zip(&noise[100..]).map(|(a, e)| a + 0.5 * e).collect();
        let m = oe_fit(&u, &y, 2, 1).unwrap();
        assert!((m.f[1] + 1.6).abs() < 0.02 && (m.f[2] - 0.8).abs() < 0.02, "{:?}", m.f);
        assert!(m.report.final_loss <= m.report.initial_loss);
        assert!(is_schur_stable(&m.f));
    }

    #[test]
    fn schur_cohn_and_reflection() {
        assert!(is_schur_stable(&[1.0, -1.5, 0.7]));
        assert!(!is_schur_stable(&[1.0, -2.5, 1.0])); // roots 2 and 0.5
        assert!(!is_schur_stable(&[1.0, 0.0, 1.0])); // on the circle
        let (f, changed) = stabilize(&[1.0, -2.5, 1.0]).unwrap();
        assert!(changed && is_schur_stable(&f));
        // Roots 2, 0.5 → 0.5, 0.5: (z − 0.5)².
        assert!((f[1] + 1.0).abs() < 1e-12 && (f[2] - 0.25).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn canonical_realization_has_the_transfer_function() {
        let num = [0.2, 1.0, 0.5];
        let den = [1.0, -1.5, 0.7];
        let sys = observable_canonical_qinv(&num, &den, 0.02);
        for w in [0.1, 1.0, 2.5] {
            let z = Complex::from_polar(1.0, w);
            let zi = Mat::identity(2, 2).map(|v| Complex::new(v, 0.0)) * z
                - sys.a.map(|v| Complex::new(v, 0.0));
            let inv = zi.try_inverse().unwrap();
            let g = (sys.c.map(|v| Complex::new(v, 0.0))
                * inv
                * sys.b.map(|v| Complex::new(v, 0.0)))[(0, 0)]
                + sys.d[(0, 0)];
            let expect =
                crate::ident::arx::poly_qinv(&num, w) / crate::ident::arx::poly_qinv(&den, w);
            assert!((g - expect).norm() < 1e-12 * expect.norm(), "{g} vs {expect}");
        }
    }
}
