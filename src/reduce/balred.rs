//! Schur balanced truncation (Safonov–Chiang) and the balanced singular perturbation
//! approximation (Liu–Anderson) by the balancing-free square-root method, with the unstable
//! part kept exactly (cf. SLICOT AB09AD / AB09BD with JOB = 'N', and AB09MD / AB09ND for
//! unstable systems).
//!
//! # Purpose
//! Given G = (A, B, C, D) with n states, n₊ of them unstable, and an order r with
//! n₊ ≤ r ≤ n, computes G_r with r states: the n₊ unstable states of G unchanged and the
//! stable part G₋ (n₋ = n − n₊ states) reduced to r₋ = r − n₊ states, so that
//! `‖G − G_r‖∞ = ‖G₋ − G₋,r‖∞ ≤ 2 Σ_{i>r₋} σᵢ(G₋)`, σ the Hankel singular values of G₋.
//! Continuous and discrete time.
//!
//! # Method
//! 1. Additive decomposition `G = G₋ + G₊` ([`stable_unstable`]: ordered Schur form and a
//!    block-diagonalising Sylvester equation).
//! 2. Gramian factors of G₋, `P = Sᵀ S`, `Q = Rᵀ R` (Hammarling), and the SVD
//!    `R Sᵀ = U Σ Vᵀ` ([`hankel_svd`]).
//! 3. Balancing-free projection ([`project`]): orthonormal bases `Qx` of `Sᵀ V₁` and `Qy` of `Rᵀ U₁`
//!    (V₁, U₁ the first r₋ singular vectors), `T_l = (Qyᵀ Qx)⁻¹ Qyᵀ`, `T_r = Qx`, and
//!    `G₋,r = (T_l A₋ T_r, T_l B₋, C₋ T_r, D)`: the same transfer function as the
//!    truncated balanced realisation, computed without the ill-conditioned balancing
//!    transformation (Safonov–Chiang's Schur method in Varga's square-root form).
//!    For [`Method::SingularPerturbation`] this step is [`residualise`] instead: the
//!    discarded balanced states are residualised (set to their steady state), not
//!    truncated, which matches the steady-state gain and has the same error bound.
//! 4. `G_r = G₋,r + G₊` (block-diagonal state matrix).
//!
//! If σ_{r₋} ≤ n₋ ε σ₁ (G₋ is not minimal to working precision) the order is lowered to the
//! number of σ above that level and a warning says so, as AB09AD does.
//!
//! # References
//! - M. G. Safonov, R. Y. Chiang, "A Schur method for balanced-truncation model reduction",
//!   IEEE Trans. Autom. Control 34(7), 1989, pp. 729–733.
//! - A. Varga, "Balancing-free square-root algorithm for computing singular perturbation
//!   approximations", Proc. 30th IEEE CDC, Brighton, 1991, pp. 1062–1065.
//! - K. Glover, "All optimal Hankel-norm approximations of linear multivariable systems and
//!   their L∞-error bounds", Int. J. Control 39(6), 1984, pp. 1115–1193 (the bound, Thm 9.7).
//!
//! # Numerical aspects
//! About 100 n³ flops. The conditioning figures are the ratio σ₁ / σ_{r₋} (of the
//! projection) and ‖X‖_F of the decomposition.
//!
//! # Errors
//! [`ReduceError::OrderZero`], [`ReduceError::OrderTooLarge`],
//! [`ReduceError::OrderBelowUnstable`] for an order that does not fit (bad input);
//! numerical breakdowns of the decomposition, the Gramians or the projection otherwise.

use crate::linalg::EPS;
use crate::lti::connect::parallel;
use crate::lti::gram::{hankel_svd, HankelSvd};
use crate::lti::StateSpace;
pub use crate::reduce::error::ReduceError;
use crate::reduce::separate::{stable_unstable, Decomposition};
use crate::reduce::spa::residualise;
use crate::reduce::truncate::project;

/// How the discarded states of the balanced realisation are removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Balanced truncation (x₂ = 0): exact at infinite frequency (continuous), cf. AB09AD.
    Truncation,
    /// Balanced singular perturbation approximation (residualisation, ẋ₂ = 0 or
    /// x₂(k+1) = x₂(k)): exact at steady state, `G_r(0) = G(0)` / `G_r(1) = G(1)`;
    /// cf. AB09BD ([`crate::reduce::spa`]).
    SingularPerturbation,
}

impl Method {
    /// The name used on the command line and in artifacts: `truncation` or `spa`.
    pub fn label(self) -> &'static str {
        match self {
            Method::Truncation => "truncation",
            Method::SingularPerturbation => "spa",
        }
    }

    /// The method named `label` (`truncation` or `spa`), if any.
    pub fn from_label(label: &str) -> Option<Method> {
        match label {
            "truncation" => Some(Method::Truncation),
            "spa" => Some(Method::SingularPerturbation),
            _ => None,
        }
    }
}

/// Which Gramians are balanced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weighting {
    /// The system's own Gramians: the error bound `2 Σ` of the discarded Hankel singular
    /// values holds.
    None,
    /// Enns' closed-loop weighted Gramians of a controller ([`crate::reduce::weighted`]):
    /// no a-priori bound; the closed loop is checked instead.
    ClosedLoop,
}

impl Weighting {
    /// The name used on the command line and in artifacts: `none` or `closed-loop`.
    pub fn label(self) -> &'static str {
        match self {
            Weighting::None => "none",
            Weighting::ClosedLoop => "closed-loop",
        }
    }
}

/// A warning of a reduction: printed, and recorded in the artifact's `warnings`.
#[derive(Debug, Clone, PartialEq)]
pub enum ReduceWarning {
    /// The order asked for exceeds the stable part's numerically nonzero Hankel singular
    /// values (`minimal` of them above `n·ε·σ₁ = tol`): the order was lowered to `to`.
    OrderLowered {
        /// The order asked for.
        from: usize,
        /// The order delivered.
        to: usize,
        /// The Hankel singular values above `tol`.
        minimal: usize,
        /// `n·ε·σ₁`.
        tol: f64,
        /// Whose Hankel singular values.
        weighting: Weighting,
    },
    /// The closed-loop weighted Hankel singular values are recorded, and their `error_bound`
    /// is not a bound on `‖K − K_r‖∞`.
    WeightedHankelValues,
    /// A note of the caller about the reduction it delivers (a combined design's parts, an
    /// order search's choices).
    Note(String),
}

impl std::fmt::Display for ReduceWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReduceWarning::OrderLowered { from, to, minimal, tol, weighting: Weighting::None } => {
                write!(
                    f,
                    "order lowered from {from} to {to}: the stable part has only {minimal} \
                     Hankel singular values above n·ε·σ₁ = {tol:.3e} (it is not minimal)"
                )
            }
            ReduceWarning::OrderLowered {
                from,
                to,
                minimal,
                tol,
                weighting: Weighting::ClosedLoop,
            } => write!(
                f,
                "order lowered from {from} to {to}: only {minimal} weighted Hankel singular \
                 values above n·ε·σ₁ = {tol:.3e}"
            ),
            ReduceWarning::WeightedHankelValues => write!(
                f,
                "closed-loop weighted reduction: the Hankel singular values are the weighted \
                 ones and `error_bound` (2 Σ of the discarded ones) is not a bound on ‖K − K_r‖∞"
            ),
            ReduceWarning::Note(text) => f.write_str(text),
        }
    }
}

/// The result of a reduction.
#[derive(Debug, Clone)]
pub struct Reduction {
    /// The reduced system (same inputs, outputs and time base; D is kept by truncation and
    /// changed by the singular perturbation approximation).
    pub sys: StateSpace,
    /// The method used.
    pub method: Method,
    /// The Gramians balanced.
    pub weighting: Weighting,
    /// Hankel singular values of the stable part, descending (the weighted ones for
    /// [`Weighting::ClosedLoop`]).
    pub hankel_singular_values: Vec<f64>,
    /// `2 Σ` of the discarded Hankel singular values: a bound on `‖G − G_r‖∞` for
    /// [`Weighting::None`] (for the weighted values it is not a bound).
    pub error_bound: f64,
    /// States of the original system.
    pub order_from: usize,
    /// States of the reduced system (unstable ones included).
    pub order: usize,
    /// Unstable states, kept exactly.
    pub unstable_states: usize,
    /// ‖X‖_F of the stable/unstable decomposition (0 without unstable states).
    pub separation_x_norm: f64,
    /// Warnings (e.g. an order lowered because the system is not minimal).
    pub warnings: Vec<ReduceWarning>,
}

/// Reduces `sys` to `order` states by Schur balanced truncation, keeping its unstable part;
/// cf. AB09AD (JOB = 'N') / AB09MD. See the module documentation.
pub fn balred_schur(sys: &StateSpace, order: usize) -> Result<Reduction, ReduceError> {
    balred(sys, order, Method::Truncation)
}

/// Reduces `sys` to `order` states by the balanced singular perturbation approximation,
/// keeping its unstable part; cf. AB09BD (JOB = 'N') / AB09ND. Steps 1, 2 and 4 as for
/// [`balred_schur`]; step 3 is [`crate::reduce::spa::residualise`].
pub fn balred_spa(sys: &StateSpace, order: usize) -> Result<Reduction, ReduceError> {
    balred(sys, order, Method::SingularPerturbation)
}

/// Reduces `sys` to `order` states by `method`, keeping its unstable part (see the module
/// documentation; [`balred_schur`] and [`balred_spa`] are the two methods).
pub fn balred(sys: &StateSpace, order: usize, method: Method) -> Result<Reduction, ReduceError> {
    let dec = separate_for_order(sys, order)?;
    let h = if dec.stable.nstates() == 0 { None } else { Some(hankel_svd(&dec.stable)?) };
    reduce_separated(&dec, order, method, Weighting::None, h, Vec::new())
}

/// Steps 1–2 for a reduction of `sys` to `order` states: the order checks and the
/// stable/unstable separation (shared with [`crate::reduce::weighted::weighted_balred`]).
pub(crate) fn separate_for_order(
    sys: &StateSpace,
    order: usize,
) -> Result<Decomposition, ReduceError> {
    let n = sys.nstates();
    if order == 0 {
        return Err(ReduceError::OrderZero);
    }
    if order > n {
        return Err(ReduceError::OrderTooLarge { order, states: n });
    }
    let dec = stable_unstable(sys)?;
    let nu = dec.unstable.nstates();
    if order < nu {
        return Err(ReduceError::OrderBelowUnstable { order, unstable: nu });
    }
    Ok(dec)
}

/// Steps 3–4: reduces the stable part of `dec` by `method` with its (plain or weighted)
/// Hankel factorisation `h` (`None` when it has no states) to `order` minus the unstable
/// states, and puts the unstable part back. `warnings` are those of the caller so far.
pub(crate) fn reduce_separated(
    dec: &Decomposition,
    order: usize,
    method: Method,
    weighting: Weighting,
    h: Option<HankelSvd>,
    mut warnings: Vec<ReduceWarning>,
) -> Result<Reduction, ReduceError> {
    let nu = dec.unstable.nstates();
    let ns = dec.stable.nstates();
    let (stable_r, hsv, error_bound) = match h {
        None => (dec.stable.clone(), vec![], 0.0),
        Some(h) => {
            let tol = ns as f64 * EPS * h.sigma[0];
            let minimal = h.sigma.iter().filter(|s| **s > tol).count();
            let mut r = order - nu;
            if r > minimal {
                warnings.push(ReduceWarning::OrderLowered {
                    from: order,
                    to: minimal + nu,
                    minimal,
                    tol,
                    weighting,
                });
                r = minimal;
            }
            let bound = 2.0 * h.sigma[r..].iter().sum::<f64>();
            let reduced = if r == ns {
                dec.stable.clone()
            } else {
                match method {
                    Method::Truncation => project(&dec.stable, &h, r)?,
                    Method::SingularPerturbation => residualise(&dec.stable, &h, r, minimal)?,
                }
            };
            (reduced, h.sigma, bound)
        }
    };
    let reduced = if nu == 0 {
        stable_r
    } else {
        // Block-diagonal A; the unstable part has no feed-through, so D stays D.
        parallel(&stable_r, &dec.unstable).expect("parts of one system fit together")
    };
    Ok(Reduction {
        order: reduced.nstates(),
        sys: reduced,
        method,
        weighting,
        hankel_singular_values: hsv,
        error_bound,
        order_from: ns + nu,
        unstable_states: nu,
        separation_x_norm: dec.x_norm,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;
    use crate::linalg::lyapunov::complex_schur;
    use crate::linalg::Mat;
    use crate::lti::gram::hankel_svd;
    use crate::lti::TimeBase;
    use crate::test_support::SplitMix64 as Rng;
    use nalgebra::{Complex, DMatrix};

    type C64 = Complex<f64>;

    fn c_rand20() -> (StateSpace, serde_json::Value) {
        use crate::test_support::{reference_json, reference_system};
        (reference_system("c_rand20/sys.json"), reference_json("c_rand20/out_balred8.json"))
    }

    /// σ_max of G(s) − G_r(s) at s = jω (continuous) or z = e^{jωT} (discrete), by a complex
    /// LU solve per point.
    fn error_gain(g: &StateSpace, gr: &StateSpace, omega: f64) -> f64 {
        let resp = |s: &StateSpace| -> DMatrix<C64> {
            let n = s.nstates();
            let x = match s.time {
                TimeBase::Continuous => C64::new(0.0, omega),
                TimeBase::Discrete { dt } => C64::from_polar(1.0, omega * dt),
            };
            let m = DMatrix::<C64>::identity(n, n) * x - s.a.map(C64::from);
            let sol = m.lu().solve(&s.b.map(C64::from)).unwrap();
            s.c.map(C64::from) * sol + s.d.map(C64::from)
        };
        let e = resp(g) - resp(gr);
        e.singular_values()[0]
    }

    /// ‖G − G_r‖∞ by a dense logarithmic grid (4000 points over 12 decades, or up to the
    /// Nyquist frequency) and golden-section refinement around the five largest local maxima
    /// to 1e-12 relative in ω. A check for the tests, independent of the norms module.
    fn hinf_error_on_grid(g: &StateSpace, gr: &StateSpace) -> (f64, f64) {
        let (lo, hi) = match g.time {
            TimeBase::Continuous => (-6.0, 6.0),
            TimeBase::Discrete { dt } => (-6.0, (std::f64::consts::PI / dt).log10()),
        };
        let npts = 4000;
        let w: Vec<f64> =
            (0..npts).map(|i| 10f64.powf(lo + (hi - lo) * i as f64 / (npts - 1) as f64)).collect();
        let f: Vec<f64> = w.iter().map(|&x| error_gain(g, gr, x)).collect();
        let mut peaks: Vec<usize> =
            (1..npts - 1).filter(|&i| f[i] >= f[i - 1] && f[i] >= f[i + 1]).collect();
        peaks.sort_by(|&i, &j| f[j].total_cmp(&f[i]));
        let mut best = (f[0].max(f[npts - 1]), if f[0] > f[npts - 1] { w[0] } else { w[npts - 1] });
        for &i in peaks.iter().take(5) {
            let (mut a, mut b) = (w[i - 1].ln(), w[i + 1].ln());
            let gr_ = 0.5 * (5f64.sqrt() - 1.0);
            while b - a > 1e-12 {
                let (c, d) = (b - gr_ * (b - a), a + gr_ * (b - a));
                if error_gain(g, gr, c.exp()) > error_gain(g, gr, d.exp()) {
                    b = d;
                } else {
                    a = c;
                }
            }
            let x = (0.5 * (a + b)).exp();
            let v = error_gain(g, gr, x);
            if v > best.0 {
                best = (v, x);
            }
        }
        best
    }

    fn eigenvalues(a: &Mat) -> Vec<C64> {
        let (t, _) = complex_schur(a).unwrap();
        (0..a.nrows()).map(|i| t[(i, i)]).collect()
    }

    #[test]
    fn c_rand20_to_order_8_matches_slicot_ab09ad() {
        let (sys, reference) = c_rand20();
        let red = balred_schur(&sys, 8).unwrap();
        assert_eq!((red.order_from, red.order, red.unstable_states), (20, 8, 0));
        assert!(red.warnings.is_empty(), "{:?}", red.warnings);
        // Bound: 2 Σ discarded σ from AB09AD's hsv, `error_bound_2sum` = 0.1822401973093883.
        let bound_ref = reference["error_bound_2sum"].as_f64().unwrap();
        assert!((red.error_bound - bound_ref).abs() <= 1e-7 * bound_ref, "{}", red.error_bound);
        // Actual error: AB13DD on G − G8, `hinf_error` = 0.05181209561080809 at 0.165774 rad/s.
        let err_ref = reference["hinf_error"].as_f64().unwrap();
        let mut minus_g8 = red.sys.clone();
        minus_g8.c = -&minus_g8.c;
        minus_g8.d = -&minus_g8.d;
        let diff = crate::lti::connect::parallel(&sys, &minus_g8).unwrap();
        let norm = crate::lti::norms::hinf_norm(&diff).unwrap();
        assert!(
            (norm.value - err_ref).abs() <= 1e-5 * err_ref,
            "‖G − G8‖∞ = {} at {} rad/s",
            norm.value,
            norm.peak_rad_s
        );
        // Cross-check by the independent grid search.
        let (err, peak) = hinf_error_on_grid(&sys, &red.sys);
        assert!((err - err_ref).abs() <= 1e-5 * err_ref, "grid: {err} at {peak} rad/s");
        assert!(norm.value <= red.error_bound);
        for (h, e) in red.hankel_singular_values.iter().zip(reference["hsv"].as_array().unwrap()) {
            let e = e.as_f64().unwrap();
            if e >= 1e-4 {
                assert!((h - e).abs() <= 1e-9 * e, "{h} vs {e}");
            }
        }
    }

    /// 3 unstable poles (0.5, 0.2 ± 1.1i) and 10 stable ones, mixed by a random similarity.
    fn unstable_3_plus_10(time: TimeBase) -> StateSpace {
        let mut rng = Rng(99);
        let n = 13;
        let mut d = Mat::zeros(n, n);
        let (pr, pc) = match time {
            TimeBase::Continuous => ((0.5, 0.0), (0.2, 1.1)),
            TimeBase::Discrete { .. } => ((1.3, 0.0), (0.9, 0.7)),
        };
        d[(0, 0)] = pr.0;
        d[(1, 1)] = pc.0;
        d[(2, 2)] = pc.0;
        d[(1, 2)] = pc.1;
        d[(2, 1)] = -pc.1;
        for i in 3..n {
            d[(i, i)] = match time {
                TimeBase::Continuous => -0.3 * (i as f64 - 1.0).powf(1.5),
                TimeBase::Discrete { .. } => 0.9 - 0.08 * (i - 3) as f64,
            };
        }
        let v = rng.matrix(n, n) + Mat::identity(n, n) * 3.0;
        let a = &v * d * v.try_inverse().unwrap();
        StateSpace::new(a, rng.matrix(n, 2), rng.matrix(2, n), rng.matrix(2, 2), time).unwrap()
    }

    #[test]
    fn unstable_poles_are_kept_exactly() {
        for time in [TimeBase::Continuous, TimeBase::Discrete { dt: 0.1 }] {
            let sys = unstable_3_plus_10(time);
            let red = balred_schur(&sys, 6).unwrap();
            assert_eq!((red.order, red.unstable_states), (6, 3));
            let unstable = |l: &C64| match time {
                TimeBase::Continuous => l.re > 0.0,
                TimeBase::Discrete { .. } => l.norm() > 1.0,
            };
            let mut full: Vec<C64> = eigenvalues(&sys.a).into_iter().filter(unstable).collect();
            let mut kept: Vec<C64> = eigenvalues(&red.sys.a).into_iter().filter(unstable).collect();
            assert_eq!(kept.len(), 3, "{time:?}");
            let key = |l: &C64| (l.re, l.im);
            full.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
            kept.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
            for (f, k) in full.iter().zip(&kept) {
                // Orthogonal similarity of a Schur block: equal to a few ε relative.
                assert!((f - k).norm() <= 1e-12 * f.norm(), "{time:?}: {f} vs {k}");
            }
            // The stable part obeys its bound: ‖G − G_r‖∞ ≤ 2 Σ discarded σ.
            let (err, _) = hinf_error_on_grid(&sys, &red.sys);
            assert!(err <= red.error_bound * (1.0 + 1e-9), "{time:?}: {err} > {}", red.error_bound);
            assert!(err >= red.hankel_singular_values[3] * (1.0 - 1e-6), "lower bound σ_{{r+1}}");
        }
    }

    #[test]
    fn discrete_stable_reduction_obeys_the_bound() {
        let mut rng = Rng(5);
        let n = 16;
        let a0 = rng.matrix(n, n);
        let (t, _) = complex_schur(&a0).unwrap();
        let rho = (0..n).map(|i| t[(i, i)].norm()).fold(0.0, f64::max);
        let sys = StateSpace::new(
            a0 * (0.97 / rho),
            rng.matrix(n, 1),
            rng.matrix(1, n),
            Mat::zeros(1, 1),
            TimeBase::Discrete { dt: 0.01 },
        )
        .unwrap();
        let red = balred_schur(&sys, 5).unwrap();
        let (err, _) = hinf_error_on_grid(&sys, &red.sys);
        assert!(err <= red.error_bound * (1.0 + 1e-9), "{err} > {}", red.error_bound);
        assert!(err >= red.hankel_singular_values[5] * (1.0 - 1e-6));
        // Keeping every state is exact.
        let same = balred_schur(&sys, n).unwrap();
        assert_eq!(same.error_bound, 0.0);
        assert!(hinf_error_on_grid(&sys, &same.sys).0 <= 1e-10);
    }

    #[test]
    fn orders_that_do_not_fit_are_typed_errors() {
        let sys = unstable_3_plus_10(TimeBase::Continuous);
        assert_eq!(balred_schur(&sys, 0).unwrap_err(), ReduceError::OrderZero);
        assert_eq!(
            balred_schur(&sys, 14).unwrap_err(),
            ReduceError::OrderTooLarge { order: 14, states: 13 }
        );
        assert_eq!(
            balred_schur(&sys, 2).unwrap_err(),
            ReduceError::OrderBelowUnstable { order: 2, unstable: 3 }
        );
        let e = Error::from(balred_schur(&sys, 2).unwrap_err());
        assert_eq!(e.exit_code(), 2);
        assert!(matches!(&e, Error::Input(ie) if ie.field.as_deref() == Some("order")), "{e}");
    }

    /// The steady-state gain: G(0) = D − C A⁻¹ B (continuous), G(1) = D + C (I − A)⁻¹ B
    /// (discrete).
    fn steady_state_gain(g: &StateSpace) -> Mat {
        let n = g.nstates();
        if n == 0 {
            return g.d.clone();
        }
        let f = match g.time {
            TimeBase::Continuous => -g.a.clone(),
            TimeBase::Discrete { .. } => Mat::identity(n, n) - &g.a,
        };
        &g.d + &g.c * f.lu().solve(&g.b).unwrap()
    }

    /// ‖G − G_r‖∞ by the norms module (AB13DD's algorithm), G_r subtracted in parallel.
    fn hinf_error(g: &StateSpace, gr: &StateSpace) -> f64 {
        let mut minus = gr.clone();
        minus.c = -&minus.c;
        minus.d = -&minus.d;
        let diff = crate::lti::connect::parallel(g, &minus).unwrap();
        crate::lti::norms::hinf_norm(&diff).unwrap().value
    }

    /// A stable discrete 16-state SISO system with spectral radius 0.97.
    fn discrete_16() -> StateSpace {
        let mut rng = Rng(5);
        let n = 16;
        let a0 = rng.matrix(n, n);
        let (t, _) = complex_schur(&a0).unwrap();
        let rho = (0..n).map(|i| t[(i, i)].norm()).fold(0.0, f64::max);
        StateSpace::new(
            a0 * (0.97 / rho),
            rng.matrix(n, 1),
            rng.matrix(1, n),
            Mat::zeros(1, 1),
            TimeBase::Discrete { dt: 0.01 },
        )
        .unwrap()
    }

    #[test]
    fn spa_keeps_the_steady_state_gain_and_obeys_the_bound() {
        let (c20, _) = c_rand20();
        for (sys, order) in [(c20, 8), (discrete_16(), 5), (discrete_16(), 9)] {
            let red = balred_spa(&sys, order).unwrap();
            assert_eq!((red.order, red.method), (order, Method::SingularPerturbation));
            assert!(red.warnings.is_empty(), "{:?}", red.warnings);
            // Residualisation is exact at s = 0 / z = 1 in exact arithmetic; in floating
            // point the gains differ by the rounding of the projection and of the two LU
            // solves, ~ n ε κ with κ the conditioning of Q_yᵀQ_x and A₂₂ (or I − A₂₂),
            // both below 1e3 here: 1e-12 relative leaves a factor ~10 of headroom.
            let (g0, gr0) = (steady_state_gain(&sys), steady_state_gain(&red.sys));
            let rel = (&g0 - &gr0).norm() / g0.norm();
            assert!(rel <= 1e-12, "{:?}: steady-state gain off by {rel:e}", sys.time);
            // Truncation does not keep it (the reason for the method).
            let tr = balred_schur(&sys, order).unwrap();
            let rel_tr = (&g0 - steady_state_gain(&tr.sys)).norm() / g0.norm();
            assert!(rel_tr > 1e-6, "truncation happens to match the gain: {rel_tr:e}");
            // The bound of Liu–Anderson: ‖G − G_r‖∞ ≤ 2 Σ_{i>r} σᵢ (the σ are distinct),
            // and the error is at least σ_{r+1} (Glover's lower bound, any order-r G_r).
            let err = hinf_error(&sys, &red.sys);
            assert!(err <= red.error_bound * (1.0 + 1e-9), "{err} > {}", red.error_bound);
            assert!(err >= red.hankel_singular_values[order] * (1.0 - 1e-6));
            // Cross-check of the norm by the independent grid search.
            let (grid, _) = hinf_error_on_grid(&sys, &red.sys);
            assert!((grid - err).abs() <= 1e-6 * err, "grid {grid} vs norm {err}");
        }
    }

    #[test]
    fn spa_on_c_rand20_order_8_is_below_the_bound() {
        let (sys, reference) = c_rand20();
        let red = balred_spa(&sys, 8).unwrap();
        // The same Hankel singular values and bound as truncation (AB09AD's
        // `error_bound_2sum` = 0.1822401973093883 in tests/fixtures/reference/c_rand20).
        let bound_ref = reference["error_bound_2sum"].as_f64().unwrap();
        assert!((red.error_bound - bound_ref).abs() <= 1e-7 * bound_ref);
        let err = hinf_error(&sys, &red.sys);
        assert!(err < bound_ref, "‖G − G8‖∞ = {err} ≥ {bound_ref}");
        // Truncation's error at infinite frequency is 0 (same D); SPA's is at s = 0.
        let gain_inf = (&sys.d - &red.sys.d).norm();
        assert!(gain_inf > 0.0 && gain_inf <= err * (1.0 + 1e-9));
    }

    #[test]
    fn residualising_no_state_gives_back_the_system() {
        let sys = discrete_16();
        let n = sys.nstates();
        let h = hankel_svd(&sys).unwrap();
        // r = n_min = n: the balancing-free coordinates of the whole system, nothing
        // residualised; the transfer function is that of G to roundoff (grid maximum of
        // |G − G_r| relative to ‖G‖∞ ≈ σ₁-scale, κ(Q_yᵀQ_x) ε n ≲ 1e-12).
        let same = crate::reduce::spa::residualise(&sys, &h, n, n).unwrap();
        assert_eq!(same.nstates(), n);
        assert_eq!(same.d, sys.d);
        let gnorm = crate::lti::norms::hinf_norm(&sys).unwrap().value;
        let (err, _) = hinf_error_on_grid(&sys, &same);
        assert!(err <= 1e-11 * gnorm, "{err:e}");
        // And through the driver: keeping every state returns the system with bound 0.
        let full = balred_spa(&sys, n).unwrap();
        assert_eq!(full.error_bound, 0.0);
        assert!(hinf_error_on_grid(&sys, &full.sys).0 <= 1e-11 * gnorm);
    }

    #[test]
    fn spa_keeps_the_unstable_poles_exactly() {
        for time in [TimeBase::Continuous, TimeBase::Discrete { dt: 0.1 }] {
            let sys = unstable_3_plus_10(time);
            let red = balred_spa(&sys, 6).unwrap();
            assert_eq!((red.order, red.unstable_states), (6, 3));
            let unstable = |l: &C64| match time {
                TimeBase::Continuous => l.re > 0.0,
                TimeBase::Discrete { .. } => l.norm() > 1.0,
            };
            let key = |l: &C64| (l.re, l.im);
            let mut full: Vec<C64> = eigenvalues(&sys.a).into_iter().filter(unstable).collect();
            let mut kept: Vec<C64> = eigenvalues(&red.sys.a).into_iter().filter(unstable).collect();
            assert_eq!(kept.len(), 3, "{time:?}");
            full.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
            kept.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
            for (f, k) in full.iter().zip(&kept) {
                // Orthogonal similarity of a Schur block, as for truncation.
                assert!((f - k).norm() <= 1e-12 * f.norm(), "{time:?}: {f} vs {k}");
            }
            // The steady-state gain of the whole system (no unstable pole at 0 or 1), to
            // n ε κ(V) with κ(V) ≈ 1e2 for this mixing: 1e-11.
            let (g0, gr0) = (steady_state_gain(&sys), steady_state_gain(&red.sys));
            let rel = (&g0 - &gr0).norm() / g0.norm();
            assert!(rel <= 1e-11, "{time:?}: {rel:e}");
            let (err, _) = hinf_error_on_grid(&sys, &red.sys);
            assert!(err <= red.error_bound * (1.0 + 1e-9), "{time:?}: {err} > {}", red.error_bound);
        }
    }

    #[test]
    fn method_labels_round_trip() {
        for m in [Method::Truncation, Method::SingularPerturbation] {
            assert_eq!(Method::from_label(m.label()), Some(m));
        }
        assert_eq!(Method::from_label("foo"), None);
    }
}
