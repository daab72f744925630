//! The ARX model `A(q) y(t) = B(q) u(t) + e(t)` estimated by linear least squares (cf. MATLAB
//! `arx`, SITB).
//!
//! # Purpose
//! With `A(q) = 1 + a₁q⁻¹ + … + a_na q⁻ⁿᵃ` and `B(q) = b₀q⁻ⁿᵏ + … + b_{nb−1} q⁻⁽ⁿᵏ⁺ⁿᵇ⁻¹⁾`,
//! the one-step predictor is linear in `θ = [a₁ … a_na, b₀ … b_{nb−1}]`:
//!
//! ```text
//! ŷ(t|θ) = φ(t)ᵀθ,  φ(t) = [−y(t−1) … −y(t−na), u(t−nk) … u(t−nk−nb+1)]
//! ```
//! and `θ̂ = argmin Σ (y(t) − φ(t)ᵀθ)²` over `t = t₀ … N−1`, `t₀ = max(na, nk+nb−1)` (no
//! pre-sample padding), thesis eq. (3.12). Coefficients are stored in MATLAB's convention
//! (pipeline.md): `a = [1, a₁ … a_na]`, `b = [0 × nk, b₀ … b_{nb−1}]`, powers of q⁻¹.
//!
//! With a second, measured input `d` (the actuator's excess force, see
//! [`crate::ident::IoData::actuator_excess`]) the model is `A y = B u + C d + e`,
//! `C(q) = c₀q⁻ⁿᵏ + … + c_{nb−1} q⁻⁽ⁿᵏ⁺ⁿᵇ⁻¹⁾` of the same structure as B, φ(t) gains
//! `d(t−nk) … d(t−nk−nb+1)` and θ gains `c₀ … c_{nb−1}` after the b's ([`arx_fit_with`]).
//!
//! With segment intercepts ([`arx_fit_segments`]) the rows kept fall into segments (maximal
//! runs of consecutive rows between rows left out) and each segment `s` gets a constant
//! `o_s` of its own: `A y = B u + o_s + e` in segment s. This is the model of a linear
//! system driven by a disturbance that is constant inside each segment and changes between
//! them — Coulomb friction while the slides keep one direction (`W sign(v)`, whose response
//! `C_H(q) W sign(v)` is the constant `C_H(1) W sign(v)` in every row whose window sees one
//! direction only): the rows across a reversal are left out, and the intercepts absorb the
//! friction level of each leg without a model of it.
//!
//! # Method
//! The regression rows may be a subset of `t₀ … N−1` ([`arx_fit_rows`]: those free of
//! actuator saturation); N_eff is then their number. The regression matrix
//! N_eff × (na + nb), formed entry by entry through the row map and never stored, is solved by
//! [`crate::linalg::lstsq::lstsq_qr_fn`] (Householder QR). The noise variance is the unbiased
//! `λ̂ = RSS/(N_eff − d)`, the covariance `λ̂ (ΦᵀΦ)⁻¹`; Akaike's criteria use the loss
//! `V = RSS/N_eff`: `FPE = V (1 + d/N_eff)/(1 − d/N_eff)` and `AIC = N_eff ln V + 2d`
//! (Ljung 1999, eqs. 16.33 and 16.36, without the constant N(ln 2π + 1)).
//!
//! # References
//! - L. Ljung, *System Identification: Theory for the User*, 2nd ed., Prentice Hall 1999,
//!   sections 4.2 (ARX), 7.3 (linear regression), 16.4 (FPE, AIC).
//!
//! # Numerical aspects
//! Cost ≈ 2 N d² flops (d = na + nb). The condition number of the regressor is kept
//! ([`ArxModel::cond`]); a regressor whose condition exceeds [`MAX_REGRESSOR_COND`] means the
//! input does not excite the model's order and is refused ([`IdentError::NotExciting`]).
//!
//! # Errors
//! [`IdentError::BadOrder`], [`IdentError::TooFewSamples`], [`IdentError::NotExciting`].

use crate::ident::IdentError;
use crate::linalg::lstsq::{lstsq_qr_fn, LstsqError};
use crate::linalg::Mat;
use nalgebra::Complex;

/// Condition number of the regressor above which the data are taken to be not informative
/// enough for the order: beyond 1e8 the least-squares θ̂ keeps fewer than ~8 significant
/// digits and its covariance is dominated by directions the input does not excite.
pub const MAX_REGRESSOR_COND: f64 = 1e8;

/// The structure of an ARX model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArxOrders {
    /// Number of A coefficients after the leading 1.
    pub na: usize,
    /// Number of B coefficients.
    pub nb: usize,
    /// Input delay in samples.
    pub nk: usize,
}

impl ArxOrders {
    /// The first regression row, `t₀ = max(na, nk + nb − 1)`.
    pub fn first_row(&self) -> usize {
        self.na.max(self.nk + self.nb - 1)
    }
    /// The number of parameters `d = na + nb`.
    pub fn nparams(&self) -> usize {
        self.na + self.nb
    }
    /// The fewest samples accepted: `t₀ + 2d` (twice as many equations as unknowns).
    pub fn min_samples(&self) -> usize {
        self.first_row() + 2 * self.nparams()
    }
}

/// An estimated ARX model with its statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct ArxModel {
    /// The orders.
    pub orders: ArxOrders,
    /// `[1, a₁ … a_na]`.
    pub a: Vec<f64>,
    /// `[0 × nk, b₀ … b_{nb−1}]`.
    pub b: Vec<f64>,
    /// `[0 × nk, c₀ … c_{nb−1}]` of the second input, empty without one.
    pub c: Vec<f64>,
    /// The per-segment intercepts `o_s` ([`arx_fit_segments`]), empty without segments.
    pub offsets: Vec<f64>,
    /// `θ̂ = [a₁ … a_na, b₀ … b_{nb−1}]`, then `c₀ … c_{nb−1}` with a second input, then
    /// the segment intercepts.
    pub theta: Vec<f64>,
    /// Covariance of θ̂ (d × d).
    pub covariance: Mat,
    /// Unbiased noise variance λ̂ = RSS/(N_eff − d).
    pub noise_variance: f64,
    /// Loss V = RSS/N_eff.
    pub loss: f64,
    /// Akaike's final prediction error.
    pub fpe: f64,
    /// Akaike's information criterion `N_eff ln V + 2d`.
    pub aic: f64,
    /// Number of regression rows used, N_eff (N − t₀ less [`ArxModel::rows_excluded`]).
    pub n_eff: usize,
    /// Regression rows of `t₀ … N−1` left out ([`arx_fit_rows`]; 0 when all are used).
    pub rows_excluded: usize,
    /// 2-norm condition number of the regressor.
    pub cond: f64,
    /// Equation-error residuals ε(t), t = t₀ … N−1 (zero at rows left out).
    pub residual: Vec<f64>,
}

/// Estimates an ARX model from input `u` and output `y` (same length) by QR least squares.
/// See the module documentation.
pub fn arx_fit(u: &[f64], y: &[f64], orders: ArxOrders) -> Result<ArxModel, IdentError> {
    arx_fit_with(u, None, y, orders)
}

/// [`arx_fit`] with an optional second, measured input `d` (same length as u), whose
/// polynomial C has the structure (nb, nk) of B: `A y = B u + C d + e`.
pub fn arx_fit_with(
    u: &[f64],
    d_in: Option<&[f64]>,
    y: &[f64],
    orders: ArxOrders,
) -> Result<ArxModel, IdentError> {
    arx_fit_rows(u, d_in, y, orders, None)
}

/// [`arx_fit_with`] over the regression rows `rows` only (times `t`, increasing, each in
/// `t₀ … N−1`; None: all of them), e.g. the rows whose window is free of actuator saturation
/// ([`crate::ident::linear_rows`]). The regressor is indexed through `rows`, never copied;
/// N_eff, λ̂, the covariance and the criteria count the rows kept; [`ArxModel::residual`]
/// stays on the whole range `t₀ … N−1`, zero at the rows left out, so that its lags keep
/// their meaning in the correlation tests.
pub fn arx_fit_rows(
    u: &[f64],
    d_in: Option<&[f64]>,
    y: &[f64],
    orders: ArxOrders,
    rows: Option<&[usize]>,
) -> Result<ArxModel, IdentError> {
    arx_fit_impl(u, d_in, y, orders, rows, None)
}

/// [`arx_fit_rows`] over `rows` with an intercept per segment: `segment[r]` is the segment
/// (0, 1, …, increasing with r) of row `rows[r]` (see the module documentation). The
/// intercepts follow the other parameters in θ and the covariance, and are returned in
/// [`ArxModel::offsets`].
pub fn arx_fit_segments(
    u: &[f64],
    d_in: Option<&[f64]>,
    y: &[f64],
    orders: ArxOrders,
    rows: &[usize],
    segment: &[usize],
) -> Result<ArxModel, IdentError> {
    if segment.len() != rows.len() {
        return Err(IdentError::BadOrder {
            what: "segment",
            value: segment.len(),
            expected: format!("one segment per regression row ({})", rows.len()),
        });
    }
    arx_fit_impl(u, d_in, y, orders, Some(rows), Some(segment))
}

fn arx_fit_impl(
    u: &[f64],
    d_in: Option<&[f64]>,
    y: &[f64],
    orders: ArxOrders,
    rows: Option<&[usize]>,
    segment: Option<&[usize]>,
) -> Result<ArxModel, IdentError> {
    let ArxOrders { na, nb, nk } = orders;
    if nb == 0 {
        return Err(IdentError::BadOrder { what: "nb", value: nb, expected: "≥ 1".to_string() });
    }
    let n = u.len().min(y.len()).min(d_in.map_or(usize::MAX, <[f64]>::len));
    let t0 = orders.first_row();
    let n_lin = orders.nparams() + if d_in.is_some() { nb } else { 0 };
    let n_seg = segment.and_then(|s| s.last()).map_or(0, |&s| s + 1);
    let d = n_lin + n_seg;
    if n < orders.min_samples() {
        return Err(IdentError::TooFewSamples {
            samples: n,
            needed: orders.min_samples(),
            what: format!("an ARX model with na = {na}, nb = {nb}, nk = {nk}"),
        });
    }
    let all: Vec<usize>;
    let rows = match rows {
        Some(r) => r,
        None => {
            all = (t0..n).collect();
            &all
        }
    };
    if let Some(&t) = rows.iter().find(|&&t| t < t0 || t >= n) {
        return Err(IdentError::BadOrder {
            what: "regression row",
            value: t,
            expected: format!("{t0} … {} (t₀ … N−1)", n - 1),
        });
    }
    let n_eff = rows.len();
    if n_eff <= d {
        return Err(IdentError::TooFewSamples {
            samples: n_eff,
            needed: d + 1,
            what: format!(
                "the regression rows of an ARX model with na = {na}, nb = {nb}, nk = {nk}"
            ),
        });
    }
    let y_rows: Vec<f64> = rows.iter().map(|&t| y[t]).collect();
    // The regressor by its entries (formed where the QR uses it, never stored whole).
    let phi = |r: usize, c: usize| {
        let t = rows[r];
        if c < na {
            -y[t - 1 - c]
        } else if c < na + nb {
            u[t - nk - (c - na)]
        } else if c < n_lin {
            d_in.map_or(0.0, |x| x[t - nk - (c - na - nb)])
        } else {
            f64::from(segment.is_some_and(|s| s[r] == c - n_lin))
        }
    };
    let sol = lstsq_qr_fn(n_eff, d, phi, &y_rows).map_err(|e| match e {
        LstsqError::RankDeficient { cond, .. } => {
            IdentError::NotExciting { column: String::new(), cond, order: nb }
        }
        other => IdentError::Lstsq(other),
    })?;
    if sol.cond > MAX_REGRESSOR_COND {
        return Err(IdentError::NotExciting { column: String::new(), cond: sol.cond, order: nb });
    }
    let mut a = vec![1.0];
    a.extend_from_slice(&sol.theta[..na]);
    let mut b = vec![0.0; nk];
    b.extend_from_slice(&sol.theta[na..na + nb]);
    let c = if d_in.is_some() {
        let mut c = vec![0.0; nk];
        c.extend_from_slice(&sol.theta[na + nb..n_lin]);
        c
    } else {
        Vec::new()
    };
    let offsets = sol.theta[n_lin..].to_vec();
    let residual = if n_eff == n - t0 {
        sol.residual
    } else {
        let mut e = vec![0.0; n - t0];
        for (&t, &v) in rows.iter().zip(&sol.residual) {
            e[t - t0] = v;
        }
        e
    };
    let loss = sol.rss / n_eff as f64;
    let ratio = d as f64 / n_eff as f64;
    Ok(ArxModel {
        orders,
        a,
        b,
        c,
        offsets,
        theta: sol.theta,
        covariance: sol.covariance,
        noise_variance: sol.variance,
        loss,
        fpe: loss * (1.0 + ratio) / (1.0 - ratio),
        aic: n_eff as f64 * loss.ln() + 2.0 * d as f64,
        n_eff,
        cond: sol.cond,
        residual,
        rows_excluded: n - t0 - n_eff,
    })
}

/// `p(e^{−jω})` for a polynomial in q⁻¹ with coefficients `p[k]` of q⁻ᵏ, ω in rad/sample.
pub fn poly_qinv(p: &[f64], omega: f64) -> Complex<f64> {
    let zinv = Complex::from_polar(1.0, -omega);
    p.iter().rev().fold(Complex::new(0.0, 0.0), |acc, &c| acc * zinv + c)
}

/// Filters `x` through `num(q)/den(q)` (polynomials in q⁻¹, `den[0] ≠ 0`) from zero initial
/// conditions (cf. MATLAB `filter`).
pub fn filter_qinv(num: &[f64], den: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    // The moving-average part first, one coefficient at a time over the whole signal (a loop
    // the compiler vectorises), then the recursion.
    let mut y = vec![0.0; n];
    for (k, &bk) in num.iter().enumerate().take(n) {
        for (yt, &xt) in y[k..].iter_mut().zip(&x[..n - k]) {
            *yt += bk * xt;
        }
    }
    let d0 = den[0];
    let Some((&a1, far)) = den[1..].split_first() else {
        if d0 != 1.0 {
            y.iter_mut().for_each(|v| *v /= d0);
        }
        return y;
    };
    for t in 0..n {
        let (past, rest) = y.split_at_mut(t);
        // The terms of y[t−2], y[t−3], … first and a₁·y[t−1] last: only one multiply and
        // one subtraction wait for the previous sample, the rest overlaps with it.
        let mut s = rest[0];
        for (&ak, &yk) in far.iter().zip(past.iter().rev().skip(1)) {
            s -= ak * yk;
        }
        if let Some(&y1) = past.last() {
            s -= a1 * y1;
        }
        rest[0] = if d0 == 1.0 { s } else { s / d0 };
    }
    y
}

/// `Σ a[i]·b[i]` over the common length, in four interleaved partial sums (which the compiler
/// vectorises).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

impl ArxModel {
    /// `Ĝ(e^{jωT}) = B/A` at the frequencies `omega_rad_s` for sample time `dt`.
    pub fn freqresp(&self, omega_rad_s: &[f64], dt: f64) -> Vec<Complex<f64>> {
        omega_rad_s
            .iter()
            .map(|&w| poly_qinv(&self.b, w * dt) / poly_qinv(&self.a, w * dt))
            .collect()
    }

    /// `Â(e^{jωT})` at the frequencies `omega_rad_s`.
    pub fn a_response(&self, omega_rad_s: &[f64], dt: f64) -> Vec<Complex<f64>> {
        omega_rad_s.iter().map(|&w| poly_qinv(&self.a, w * dt)).collect()
    }

    /// The simulated output `B/A u` from zero initial conditions.
    pub fn simulate(&self, u: &[f64]) -> Vec<f64> {
        filter_qinv(&self.b, &self.a, u)
    }

    /// The one-step prediction errors `A y − B u` (`− C d` with a second input `d`) at
    /// t = t₀ … N−1 on other data.
    pub fn prediction_errors(&self, u: &[f64], d: Option<&[f64]>, y: &[f64]) -> Vec<f64> {
        let t0 = self.orders.first_row();
        let n = u.len().min(y.len()).min(d.map_or(usize::MAX, <[f64]>::len));
        (t0..n)
            .map(|t| {
                let ay: f64 = self.a.iter().enumerate().map(|(k, &ak)| ak * y[t - k]).sum();
                let bu: f64 = self.b.iter().enumerate().map(|(k, &bk)| bk * u[t - k]).sum();
                let cd: f64 = d
                    .map_or(0.0, |d| self.c.iter().enumerate().map(|(k, &ck)| ck * d[t - k]).sum());
                ay - bu - cd
            })
            .collect()
    }

    /// The response `C/A d` to the second input from zero initial conditions (zeros
    /// without one).
    pub fn simulate_second_input(&self, d: Option<&[f64]>, n: usize) -> Vec<f64> {
        match d {
            Some(d) if !self.c.is_empty() => filter_qinv(&self.c, &self.a, &d[..n.min(d.len())]),
            _ => vec![0.0; n],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::timeseries::TimeSeries;

    /// A file of `tests/fixtures/reference/d_arx` as text, or a panic naming its path.
    fn reference(rel: &str) -> String {
        let path = format!("{}/tests/fixtures/reference/d_arx/{rel}", env!("CARGO_MANIFEST_DIR"));
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    fn arx221() -> (Vec<f64>, Vec<f64>) {
        let text = reference("arx221.csv");
        let ts = TimeSeries::parse(&text).unwrap();
        (ts.column("u").unwrap().to_vec(), ts.column("y").unwrap().to_vec())
    }

    fn rel_diff(a: f64, b: f64, scale: f64) -> f64 {
        (a - b).abs() / scale
    }

    /// Reference: numpy 2.4.6 / scipy 1.17.1 least squares (`out_arx221_*.json`, README of
    /// `tests/fixtures/reference`). θ within 1e-9, covariance within 1e-6 (relative to the largest
    /// entry), residual variance within 1e-9 (issue 4's acceptance).
    fn check_reference(na: usize, nb: usize) {
        let (u, y) = arx221();
        let m = arx_fit(&u, &y, ArxOrders { na, nb, nk: 1 }).unwrap();
        let text = reference(&format!("out_arx221_na{na}_nb{nb}_nk1.json"));
        let r: serde_json::Value = serde_json::from_str(&text).unwrap();
        let theta: Vec<f64> = serde_json::from_value(r["theta"].clone()).unwrap();
        let tscale = theta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (k, (a, b)) in m.theta.iter().zip(&theta).enumerate() {
            assert!(rel_diff(*a, *b, tscale) < 1e-9, "θ[{k}]: {a} vs {b}");
        }
        let cov: Vec<Vec<f64>> = serde_json::from_value(r["covariance"].clone()).unwrap();
        let cscale = cov.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, row) in cov.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert!(
                    rel_diff(m.covariance[(i, j)], *v, cscale) < 1e-6,
                    "P[{i}][{j}]: {} vs {v}",
                    m.covariance[(i, j)]
                );
            }
        }
        let lambda = r["residual_variance"].as_f64().unwrap();
        assert!(rel_diff(m.noise_variance, lambda, lambda) < 1e-9);
        let fpe = r["fpe"].as_f64().unwrap();
        assert!(rel_diff(m.fpe, fpe, fpe) < 1e-9);
        assert_eq!(m.n_eff, r["n_eff"].as_u64().unwrap() as usize);
        let cond = r["regressor_cond"].as_f64().unwrap();
        assert!(rel_diff(m.cond, cond, cond) < 1e-6, "cond {} vs {cond}", m.cond);
        assert_eq!(m.a.len(), na + 1);
        assert_eq!(m.b.len(), nb + 1);
        assert_eq!(m.b[0], 0.0);
    }

    #[test]
    fn matches_reference_arx_2_2_1() {
        check_reference(2, 2);
    }

    #[test]
    fn matches_reference_arx_25_25_1() {
        check_reference(25, 25);
    }

    #[test]
    fn exact_data_are_recovered_and_simulation_agrees() {
        // Noise-free ARX(2,2,1): the residual is rounding only.
        let a = [1.0, -1.5, 0.7];
        let b = [0.0, 1.0, 0.5];
        let u: Vec<f64> = (0..200).map(|t| ((t * 7919) % 13) as f64 - 6.0).collect();
        let y = filter_qinv(&b, &a, &u);
        let m = arx_fit(&u, &y, ArxOrders { na: 2, nb: 2, nk: 1 }).unwrap();
        for (x, e) in m.theta.iter().zip([-1.5, 0.7, 1.0, 0.5]) {
            assert!((x - e).abs() < 1e-12, "{x} vs {e}");
        }
        let ys = m.simulate(&u);
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(y.iter().zip(&ys).all(|(p, q)| (p - q).abs() < 1e-10 * scale));
        // Frequency response at ω = 0 is B(1)/A(1) = 1.5/0.2.
        let g = m.freqresp(&[0.0], 1.0)[0];
        assert!((g.re - 7.5).abs() < 1e-9 && g.im.abs() < 1e-12);
    }

    #[test]
    fn a_second_input_is_separated_from_the_first() {
        // y = B/A u + C/A d exactly: the two-input fit recovers A, B and C; the one-input fit
        // of the same data does not recover B/A.
        let a = [1.0, -1.5, 0.7];
        let (b, c) = ([0.0, 1.0, 0.5], [0.0, 0.3, -0.2]);
        let u: Vec<f64> = (0..300).map(|t| ((t * 7919) % 13) as f64 - 6.0).collect();
        let d: Vec<f64> = (0..300).map(|t| ((t * 104729) % 7) as f64 - 3.0).collect();
        let y: Vec<f64> = filter_qinv(&b, &a, &u)
            .iter()
            .zip(filter_qinv(&c, &a, &d))
            .map(|(p, q)| p + q)
            .collect();
        let o = ArxOrders { na: 2, nb: 2, nk: 1 };
        let m = arx_fit_with(&u, Some(&d), &y, o).unwrap();
        for (x, e) in m.theta.iter().zip([-1.5, 0.7, 1.0, 0.5, 0.3, -0.2]) {
            assert!((x - e).abs() < 1e-10, "{x} vs {e}");
        }
        assert_eq!(m.c.len(), 3);
        let e = m.prediction_errors(&u, Some(&d), &y);
        assert!(e.iter().all(|v| v.abs() < 1e-9));
        let single = arx_fit(&u, &y, o).unwrap();
        assert!((single.theta[2] - 1.0).abs() > 1e-3, "{:?}", single.theta);
    }

    #[test]
    fn segment_intercepts_absorb_a_constant_per_leg() {
        // A y = B u + o_s in each of three segments (a Coulomb force of fixed sign per leg
        // enters the loop as a constant): the segment fit recovers A, B and every o_s; the
        // fit without intercepts over the same rows does not recover B/A.
        let a = [1.0, -1.5, 0.7];
        let b = [0.0, 1.0, 0.5];
        let offsets = [0.4, -0.7, 0.25];
        let n = 600;
        let u: Vec<f64> = (0..n).map(|t| ((t * 7919) % 13) as f64 - 6.0).collect();
        // y[t] = 1.5 y[t-1] − 0.7 y[t-2] + u[t-1] + 0.5 u[t-2] + o(t), o piecewise constant.
        let seg_of = |t: usize| (t * 3 / n).min(2);
        let mut y = vec![0.0; n];
        for t in 2..n {
            y[t] = -a[1] * y[t - 1] - a[2] * y[t - 2]
                + b[1] * u[t - 1]
                + b[2] * u[t - 2]
                + offsets[seg_of(t)];
        }
        // Rows of each segment away from its boundary (the reversals left out).
        let rows: Vec<usize> = (2..n).filter(|&t| t % (n / 3) > 10).collect();
        let seg: Vec<usize> = rows.iter().map(|&t| seg_of(t)).collect();
        let o = ArxOrders { na: 2, nb: 2, nk: 1 };
        let m = arx_fit_segments(&u, None, &y, o, &rows, &seg).unwrap();
        for (x, e) in m.theta.iter().zip([-1.5, 0.7, 1.0, 0.5]) {
            assert!((x - e).abs() < 1e-9, "{x} vs {e}");
        }
        assert_eq!(m.offsets.len(), 3);
        for (x, e) in m.offsets.iter().zip(offsets) {
            assert!((x - e).abs() < 1e-9, "{x} vs {e}");
        }
        assert_eq!(m.covariance.nrows(), 4 + 3, "the intercepts are in the covariance");
        let plain = arx_fit_rows(&u, None, &y, o, Some(&rows)).unwrap();
        assert!((plain.theta[2] - 1.0).abs() > 1e-3, "{:?}", plain.theta);
        // One segment number per row is required.
        let e = arx_fit_segments(&u, None, &y, o, &rows, &seg[1..]).unwrap_err();
        assert!(matches!(e, IdentError::BadOrder { what: "segment", .. }), "{e}");
    }

    #[test]
    fn refuses_short_and_unexciting_data() {
        let u = vec![1.0; 30];
        let y: Vec<f64> = (0..30).map(|t| t as f64).collect();
        let e = arx_fit(&u, &y, ArxOrders { na: 10, nb: 10, nk: 1 }).unwrap_err();
        assert!(matches!(e, IdentError::TooFewSamples { .. }), "{e}");
        // A single sine excites order 2 only: ARX(4,4) sees a rank-deficient regressor.
        let u: Vec<f64> = (0..400).map(|t| (0.3 * t as f64).sin()).collect();
        let y = filter_qinv(&[0.0, 1.0, 0.5], &[1.0, -1.5, 0.7], &u);
        let y: Vec<f64> =
            y.iter().enumerate().map(|(t, v)| v + 1e-3 * ((t * 37) % 11) as f64).collect();
        let e = arx_fit(&u, &y, ArxOrders { na: 4, nb: 4, nk: 1 }).unwrap_err();
        assert!(matches!(e, IdentError::NotExciting { .. }), "{e}");
    }
}
