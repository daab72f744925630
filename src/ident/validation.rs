//! Model validation figures: simulation error, residual whiteness and input–residual
//! independence against 99 % bands (cf. MATLAB `compare`, `resid`).
//!
//! # Purpose
//! - Simulation error of a model on a data set: `RMS = √(mean (y − ŷ)²)` and
//!   `fit = 100 (1 − ‖y − ŷ‖/‖y − ȳ‖)` % (NRMSE fit, MATLAB's `compare`).
//! - Whiteness: the normalised autocorrelation `r_ε(τ)/r_ε(0)`, τ = 1 … M, of the one-step
//!   prediction errors of the ARX model; a white sequence keeps every lag within
//!   `±2.576/√N` with 99 % probability each (Ljung 1999, section 16.6).
//! - Independence: the normalised cross-correlation `r_εu(τ)/√(r_ε(0) r_u(0))`, τ = −M … M,
//!   against the same band (for an open-loop experiment ε and u are uncorrelated if the
//!   model has captured G).
//!
//! - The simulated output `ŷ = B/F u` starts from the initial state that fits the data best
//!   ([`simulate_from_fitted_state`], MATLAB `compare`'s default `InitialCondition = 'e'`):
//!   the data seldom start from rest in the model's coordinates — a detrended record that
//!   started from rest at the raw mean is, after subtracting the mean, a record that starts
//!   in the steady state of −ū — and a zero initial state would charge the model with that
//!   free response (a lightly damped pole pair rings for hundreds of samples). The output
//!   level is fitted too: detrending removes the means of u and y separately, and for a
//!   record that does not end at rest the two are not related by the static gain, so the
//!   detrended output sits at a constant offset from any model's response to the detrended
//!   input (the reversed-signal runs of the campaigns: 0.36 mm on a 0.04 mm fit).
//!
//! # Method
//! Biased sample correlations `r(τ) = (1/N) Σ x(t+τ) z(t)`, M = 25 lags (MATLAB's default).
//! Initial state: every output of `F(q) ŷ = B(q) u` from another initial state differs from
//! the zero-state one by a sequence z with `(F z)(t) = 0` for `t ≥ m`, `m = max(deg F, deg B)`,
//! i.e. by a combination of the m shifted impulse responses `h(t − i)` of `1/F`, i = 0 … m−1.
//! Their coefficients and a constant level are the least-squares fit to `y − ŷ₀` (normal
//! equations, their Gram matrix by the shift structure in O(N m); eigenvalues below
//! `(m+1) ε λ_max`, the rounding level of a Gram matrix, are left out — which can only make
//! the fit, and so the figure, worse).
//!
//! # References
//! L. Ljung, *System Identification*, 2nd ed., 1999, section 16.6 (residual analysis).
//!
//! # Numerical aspects
//! O(N M) per test.

/// The 99 % two-sided quantile of the standard normal distribution.
pub const Z_99: f64 = 2.5758293035489;

/// Number of lags in the correlation tests.
pub const MAX_LAG: usize = 25;

/// Simulation error of a model on one data set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimError {
    /// RMS of y − ŷ in the units of y.
    pub rms: f64,
    /// NRMSE fit in percent (100 = perfect, can be negative).
    pub fit_percent: f64,
}

/// A correlation test against the 99 % band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrelationTest {
    /// Largest |normalised correlation| over the lags tested.
    pub max_abs: f64,
    /// The lag where it occurs.
    pub max_lag: i64,
    /// The 99 % band `2.576/√N`.
    pub band_99: f64,
    /// How many lags fall outside the band.
    pub lags_outside: usize,
    /// How many lags were tested.
    pub lags_tested: usize,
}

impl CorrelationTest {
    /// True when every lag lies inside the band.
    pub fn passes(&self) -> bool {
        self.lags_outside == 0
    }
}

/// The simulated output of `num(q)/den(q)` (powers of q⁻¹, `den[0] ≠ 0`) driven by `u`, from
/// the initial state and with the output level that fit `y` best in least squares (see the
/// module documentation).
pub fn simulate_from_fitted_state(num: &[f64], den: &[f64], u: &[f64], y: &[f64]) -> Vec<f64> {
    let n = u.len().min(y.len());
    let mut ysim = crate::ident::arx::filter_qinv(num, den, &u[..n]);
    let m = (den.len().max(num.len()).saturating_sub(1)).min(n.saturating_sub(1));
    if n == 0 {
        return ysim;
    }
    let mut delta = vec![0.0; n];
    delta[0] = 1.0;
    let h = crate::ident::arx::filter_qinv(&[1.0], den, &delta);
    if !h.iter().chain(&ysim).all(|v| v.is_finite()) {
        // An unstable model whose response overflows: nothing to fit (the caller reports
        // that its simulation diverges).
        return ysim;
    }
    let r: Vec<f64> = (0..n).map(|t| y[t] - ysim[t]).collect();
    // Unknowns: the m coefficients of h(t − i), i < m, and the level (index m).
    // Gram matrix G_ij = Σ_{t ≥ max(i,j)} h(t−i) h(t−j) = Σ_{s=0}^{n−1−max(i,j)} h(s) h(s+k),
    // k = |i − j|: the full lag-k sum minus its last min(i, j) terms; G_im = Σ_{s<n−i} h(s).
    let full: Vec<f64> = (0..m).map(|k| (0..n - k).map(|s| h[s] * h[s + k]).sum()).collect();
    let mut prefix = vec![0.0; n + 1];
    for s in 0..n {
        prefix[s + 1] = prefix[s] + h[s];
    }
    let gram = crate::linalg::Mat::from_fn(m + 1, m + 1, |i, j| match (i == m, j == m) {
        (true, true) => n as f64,
        (true, false) => prefix[n - j],
        (false, true) => prefix[n - i],
        (false, false) => {
            let (lo, k) = (i.min(j), i.abs_diff(j));
            let tail: f64 = (n - k - lo..n - k).map(|s| h[s] * h[s + k]).sum();
            full[k] - tail
        }
    });
    let mut c: Vec<f64> = (0..m).map(|i| (i..n).map(|t| h[t - i] * r[t]).sum()).collect();
    c.push(r.iter().sum());
    let eig = gram.symmetric_eigen();
    let lmax = eig.eigenvalues.max();
    if lmax.is_nan() || lmax <= 0.0 {
        return ysim;
    }
    let tol = (m + 1) as f64 * crate::linalg::EPS * lmax;
    let mut w = vec![0.0; m + 1];
    for (q, &l) in eig.eigenvalues.iter().enumerate() {
        if l > tol {
            let v = eig.eigenvectors.column(q);
            let coef = v.iter().zip(&c).map(|(a, b)| a * b).sum::<f64>() / l;
            for (wi, vi) in w.iter_mut().zip(v.iter()) {
                *wi += coef * vi;
            }
        }
    }
    for (i, &wi) in w[..m].iter().enumerate() {
        for t in i..n {
            ysim[t] += wi * h[t - i];
        }
    }
    ysim.iter_mut().for_each(|v| *v += w[m]);
    ysim
}

/// RMS error and NRMSE fit of `ysim` against `y`. The sums of squares are taken of the
/// errors divided by their largest modulus (as LAPACK's DNRM2 scales), so that an unstable
/// model's simulation that stays finite but whose squares overflow (|e| > 1e154) still
/// gets its finite RMS instead of an infinite one (written as null, which `bound` refused
/// on main at 183b145).
pub fn simulation_error(y: &[f64], ysim: &[f64]) -> SimError {
    let n = y.len().min(ysim.len()).max(1);
    let mean = y[..n.min(y.len())].iter().sum::<f64>() / n as f64;
    let emax = y.iter().zip(ysim).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let dmax = y.iter().fold(0.0f64, |m, a| m.max((a - mean).abs()));
    let (es, ds) = (if emax > 0.0 { emax } else { 1.0 }, if dmax > 0.0 { dmax } else { 1.0 });
    let (mut se, mut sd) = (0.0, 0.0);
    for (a, b) in y.iter().zip(ysim) {
        se += ((a - b) / es) * ((a - b) / es);
        sd += ((a - mean) / ds) * ((a - mean) / ds);
    }
    let rms = es * (se / n as f64).sqrt();
    let fit =
        if sd > 0.0 { 100.0 * (1.0 - (es / ds) * (se / sd).sqrt()) } else { f64::NEG_INFINITY };
    SimError { rms, fit_percent: if fit.is_nan() { -1e6 } else { fit.max(-1e6) } }
}

fn corr(x: &[f64], z: &[f64], tau: i64) -> f64 {
    let n = x.len().min(z.len());
    let mut s = 0.0;
    if tau >= 0 {
        let t0 = tau as usize;
        for t in 0..n.saturating_sub(t0) {
            s += x[t + t0] * z[t];
        }
    } else {
        let t0 = (-tau) as usize;
        for t in 0..n.saturating_sub(t0) {
            s += x[t] * z[t + t0];
        }
    }
    s / n as f64
}

fn test_from(values: impl Iterator<Item = (i64, f64)>, n: usize) -> CorrelationTest {
    let band = Z_99 / (n as f64).sqrt();
    let mut t = CorrelationTest {
        max_abs: 0.0,
        max_lag: 0,
        band_99: band,
        lags_outside: 0,
        lags_tested: 0,
    };
    for (lag, v) in values {
        t.lags_tested += 1;
        if v.abs() > band {
            t.lags_outside += 1;
        }
        if v.abs() > t.max_abs {
            t.max_abs = v.abs();
            t.max_lag = lag;
        }
    }
    t
}

/// Whiteness of `e`: lags 1 … M of the normalised autocorrelation.
pub fn whiteness(e: &[f64]) -> CorrelationTest {
    let r0 = corr(e, e, 0).max(f64::MIN_POSITIVE);
    test_from((1..=MAX_LAG as i64).map(|k| (k, corr(e, e, k) / r0)), e.len())
}

/// Independence of `e` from `u` (aligned samples): lags −M … M of `r_εu(τ) = E ε(t+τ) u(t)`.
pub fn independence(u: &[f64], e: &[f64]) -> CorrelationTest {
    let n = u.len().min(e.len());
    let (u, e) = (&u[..n], &e[..n]);
    let s = (corr(e, e, 0) * corr(u, u, 0)).sqrt().max(f64::MIN_POSITIVE);
    let m = MAX_LAG as i64;
    test_from((-m..=m).map(|k| (k, corr(e, u, k) / s)), n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 17 A: an unstable model's finite simulation (here 1e200) whose squared error
    /// overflows gets a finite RMS, not ∞ (null in the artifact).
    #[test]
    fn the_rms_of_a_huge_finite_error_is_finite() {
        let y = [1.0, -1.0, 1.0, -1.0];
        let s = simulation_error(&y, &[0.0, 0.0, 1e200, -2e200]);
        let want = 1e200 * (5.0f64 / 4.0).sqrt();
        assert!((s.rms - want).abs() <= 1e-15 * want, "{s:?}");
        assert_eq!(s.fit_percent, -1e6);
    }

    #[test]
    fn fit_and_rms() {
        let y = [1.0, -1.0, 1.0, -1.0];
        let s = simulation_error(&y, &y);
        assert_eq!((s.rms, s.fit_percent), (0.0, 100.0));
        let s = simulation_error(&y, &[0.0; 4]);
        assert!((s.rms - 1.0).abs() < 1e-15 && s.fit_percent.abs() < 1e-12);
    }

    #[test]
    fn the_fitted_initial_state_removes_a_free_response_exactly() {
        // y = G u from a non-zero initial state (the first input sample missing from the
        // recursion): the zero-state simulation is off by a free response, the fitted-state
        // one reproduces y to rounding (a few ε · max|y| after the Gram solve's κ ≈ 1e2).
        let (num, den) = ([0.0, 0.02, 0.018], [1.0, -1.9, 0.938]);
        let u: Vec<f64> = (0..500).map(|t| (((t * 7919) % 23) as f64 - 11.0) / 11.0).collect();
        let mut y = vec![0.0; u.len()];
        for t in 2..u.len() {
            y[t] = 1.9 * y[t - 1] - 0.938 * y[t - 2] + 0.02 * u[t - 1] + 0.018 * u[t - 2];
        }
        let zero = crate::ident::arx::filter_qinv(&num, &den, &u);
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(simulation_error(&y, &zero).rms > 1e-3 * scale);
        let fitted = simulate_from_fitted_state(&num, &den, &u, &y);
        let rms = simulation_error(&y, &fitted).rms;
        assert!(rms < 1e-12 * scale, "{rms} vs {scale}");
        // And with a constant output offset on top (what separate mean detrending leaves).
        let shifted: Vec<f64> = y.iter().map(|v| v + 0.1 * scale).collect();
        let fitted = simulate_from_fitted_state(&num, &den, &u, &shifted);
        let rms = simulation_error(&shifted, &fitted).rms;
        assert!(rms < 1e-12 * scale, "{rms} vs {scale}");
    }

    #[test]
    fn correlated_sequences_fail_and_lags_are_located() {
        let e = crate::test_support::lcg(7, 5000);
        let w = whiteness(&e);
        // A white sequence: at most a few of 25 lags outside a 99 % band (expected 0.25).
        assert!(w.lags_outside <= 3, "{w:?}");
        let ma: Vec<f64> = (1..e.len()).map(|t| e[t] + 0.9 * e[t - 1]).collect();
        let w = whiteness(&ma);
        assert!(!w.passes() && w.max_lag == 1, "{w:?}");
        // e(t) = u(t − 3): the cross-correlation peaks at τ = 3.
        let shifted: Vec<f64> = (0..e.len()).map(|t| if t >= 3 { e[t - 3] } else { 0.0 }).collect();
        let c = independence(&e, &shifted);
        assert_eq!(c.max_lag, 3);
        assert!((c.max_abs - 1.0).abs() < 0.01, "{c:?}");
    }
}
