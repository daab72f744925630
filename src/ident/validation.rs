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
//! # Method
//! Biased sample correlations `r(τ) = (1/N) Σ x(t+τ) z(t)`, M = 25 lags (MATLAB's default).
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

/// RMS error and NRMSE fit of `ysim` against `y`.
pub fn simulation_error(y: &[f64], ysim: &[f64]) -> SimError {
    let n = y.len().min(ysim.len()).max(1);
    let mean = y[..n.min(y.len())].iter().sum::<f64>() / n as f64;
    let (mut se, mut sd) = (0.0, 0.0);
    for (a, b) in y.iter().zip(ysim) {
        se += (a - b) * (a - b);
        sd += (a - mean) * (a - mean);
    }
    let fit = if sd > 0.0 { 100.0 * (1.0 - (se / sd).sqrt()) } else { f64::NEG_INFINITY };
    SimError { rms: (se / n as f64).sqrt(), fit_percent: fit.max(-1e6) }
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

    #[test]
    fn fit_and_rms() {
        let y = [1.0, -1.0, 1.0, -1.0];
        let s = simulation_error(&y, &y);
        assert_eq!((s.rms, s.fit_percent), (0.0, 100.0));
        let s = simulation_error(&y, &[0.0; 4]);
        assert!((s.rms - 1.0).abs() < 1e-15 && s.fit_percent.abs() < 1e-12);
    }

    #[test]
    fn correlated_sequences_fail_and_lags_are_located() {
        let mut s: u64 = 7;
        let e: Vec<f64> = (0..5000)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 33) as f64 / (1u64 << 31) as f64) - 0.5
            })
            .collect();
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
