//! Fitting a stable, minimum-phase rational filter of the lowest order whose magnitude lies
//! above a lower bound `L(ω)` given on a frequency grid (the `Vd` and `Wu` fits of
//! thesis section 5.1.2, Fig. 5.5).
//!
//! Purpose
//! -------
//! Find `W(s) = k ∏ sections(s)` of order n ∈ {0, 1, …, max_order} with
//! `|W(jω)| ≥ margin · L(ω)` on the grid and on a 4× denser grid between its points (where `L`
//! is interpolated linearly in log–log), overbounding `L` as little as possible, and return
//! the lowest order whose mean overbound (log-frequency average of `20 log10(|W|/L)`) is at
//! most `tolerance_db`.
//!
//! Method
//! ------
//! A log-magnitude upper envelope. The filter is biproper, built of ⌊n/2⌋ second-order
//! sections `(s² + 2ζz ωz s + ωz²)/(s² + 2ζp ωp s + ωp²)` (ζ in [0.05, 20]: complex or real
//! pairs) and, for odd n, one first-order section `(s + z)/(s + p)` — all zeros and poles in
//! the open left half plane by construction, so the filter is stable and minimum phase.
//! For fixed positions `g(ω) = log|W₀(jω)| − log L(ω)`, the smallest gain meeting the bound
//! is `log k = −min g`, and the overbound is `J = mean g − min g` (trapezoid weights in
//! log ω). `J` is minimised over the logarithms of the positions by Nelder–Mead (Lagarias
//! et al.'s standard coefficients) from deterministic starts: positions spread on a
//! logarithmic grid over the data's frequency range, and the best filter of the previous
//! order with one section added. Finally `k` is set so that the minimum ratio on the dense
//! grid is exactly `margin`.
//!
//! References
//! ----------
//! Nelder & Mead, *Comput. J.* 7 (1965) 308–313; Lagarias, Reeds, Wright & Wright, *SIAM J.
//! Optim.* 9 (1998) 112–147 (coefficients 1, 2, ½, ½). Envelope weights after Skogestad &
//! Postlethwaite, *Multivariable Feedback Control*, 2nd ed. (2005), section 7.4.3 (weights
//! fitted over an uncertainty region).
//!
//! Numerical aspects
//! -----------------
//! Cost O(max_order · starts · iterations · N · n) for N grid points; for N ≈ 500 and order
//! ≤ 4 a few tens of milliseconds. The result is deterministic (fixed starts). The bound
//! holds on the dense grid by construction (the final scaling); between dense points it
//! holds up to the curvature of `log|W|`, which for sections with ζ ≥ 0.05 over a 4× refined
//! grid is what the margin (default 1 %) covers.
//!
//! Errors
//! ------
//! [`FitError`]: a grid that is not strictly increasing and positive, bound values that are
//! negative or not finite, or a bound that is zero everywhere.

use crate::lti::poly::poly_mul;
use crate::lti::tf::Tf;
use crate::lti::TimeBase;

/// Options of [`fit_upper_envelope`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Highest order tried.
    pub max_order: usize,
    /// Accept the lowest order whose mean overbound is at most this (dB).
    pub tolerance_db: f64,
    /// Minimum ratio |W|/L on the dense grid (≥ 1).
    pub margin: f64,
}

/// Highest order [`fit_upper_envelope`] accepts.
pub const MAX_FIT_ORDER: usize = 8;

/// A fitted filter.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The filter (monic denominator).
    pub tf: Tf,
    /// The filter as text, factor by factor.
    pub text: String,
    /// Its order.
    pub order: usize,
    /// (order, mean overbound in dB) for each order tried.
    pub tried: Vec<(usize, f64)>,
    /// True when `order` met the tolerance (else it is the best order tried).
    pub tolerance_met: bool,
}

/// Why a fit is not possible.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The grid is not a strictly increasing list of positive frequencies.
    #[error("omega_rad_s[{index}]: expected positive, finite and strictly increasing frequencies, found {value}")]
    BadGrid {
        /// Index of the offending entry.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// Too few grid points.
    #[error("omega_rad_s: expected at least 2 frequencies, found {0}")]
    ShortGrid(usize),
    /// A bound of the wrong length or with a bad value.
    #[error("{what}[{index}]: expected a non-negative finite number, found {value}")]
    BadValue {
        /// Which bound.
        what: String,
        /// Index of the entry.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A bound whose length differs from the grid's.
    #[error("{what}: {found} values for {expected} frequencies")]
    Length {
        /// Which bound.
        what: String,
        /// Grid length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// The bound is zero everywhere: nothing to fit.
    #[error("the lower bound is zero at every frequency: nothing to fit")]
    ZeroBound,
    /// More than [`MAX_FIT_ORDER`].
    #[error("fit.max_order: expected at most {MAX_FIT_ORDER}, found {0}")]
    OrderTooHigh(usize),
}

/// Checks a frequency grid.
pub fn check_grid(omega: &[f64]) -> Result<(), FitError> {
    if omega.len() < 2 {
        return Err(FitError::ShortGrid(omega.len()));
    }
    for (i, &w) in omega.iter().enumerate() {
        let bad = !(w.is_finite() && w > 0.0) || (i > 0 && w <= omega[i - 1]);
        if bad {
            return Err(FitError::BadGrid { index: i, value: w });
        }
    }
    Ok(())
}

/// Checks bound values against the grid length.
pub fn check_values(what: &str, v: &[f64], n: usize) -> Result<(), FitError> {
    if v.len() != n {
        return Err(FitError::Length { what: what.to_string(), expected: n, found: v.len() });
    }
    for (i, &x) in v.iter().enumerate() {
        if !(x.is_finite() && x >= 0.0) {
            return Err(FitError::BadValue { what: what.to_string(), index: i, value: x });
        }
    }
    Ok(())
}

/// The grid refined 4×: three log-spaced points inserted between neighbours.
pub fn dense_grid(omega: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(4 * omega.len());
    for i in 0..omega.len() {
        out.push(omega[i]);
        if i + 1 < omega.len() {
            let (a, b) = (omega[i].ln(), omega[i + 1].ln());
            for k in 1..4 {
                out.push((a + (b - a) * k as f64 / 4.0).exp());
            }
        }
    }
    out
}

/// Interpolates `v(ω)` linearly in log–log at `at` (constant beyond the ends; zeros are
/// interpolated linearly in log ω).
pub fn interp_loglog(omega: &[f64], v: &[f64], at: &[f64]) -> Vec<f64> {
    at.iter()
        .map(|&w| {
            if w <= omega[0] {
                return v[0];
            }
            if w >= omega[omega.len() - 1] {
                return v[v.len() - 1];
            }
            let j = omega.partition_point(|&x| x <= w).max(1) - 1;
            let t = (w.ln() - omega[j].ln()) / (omega[j + 1].ln() - omega[j].ln());
            let (a, b) = (v[j], v[j + 1]);
            if a > 0.0 && b > 0.0 {
                (a.ln() + t * (b.ln() - a.ln())).exp()
            } else {
                a + t * (b - a)
            }
        })
        .collect()
}

/// Bounds of the section parameters (log ω relative to the data range, log ζ).
const ZETA_MIN: f64 = 0.05;
const ZETA_MAX: f64 = 20.0;

/// The parametrisation: `[ln ωz, ln ζz, ln ωp, ln ζp]` per second-order section, then
/// `[ln z, ln p]` for the first-order section of odd orders.
struct Shape {
    order: usize,
    ln_w_lo: f64,
    ln_w_hi: f64,
}

impl Shape {
    fn nparams(&self) -> usize {
        4 * (self.order / 2) + 2 * (self.order % 2)
    }
    fn clamp(&self, x: &mut [f64]) {
        let nq = self.order / 2;
        for (i, v) in x.iter_mut().enumerate() {
            let is_zeta = i < 4 * nq && i % 2 == 1;
            let (lo, hi) =
                if is_zeta { (ZETA_MIN.ln(), ZETA_MAX.ln()) } else { (self.ln_w_lo, self.ln_w_hi) };
            *v = v.clamp(lo, hi);
        }
    }
    /// ln|W₀(jω)| at each ω (gain 1 at high frequency).
    fn log_mag(&self, x: &[f64], omega: &[f64], out: &mut [f64]) {
        let nq = self.order / 2;
        // The section parameters once (not per frequency), and one logarithm per frequency:
        // ln ∏|num|² − ln ∏|den|² (each factor ≤ (ω_max² · 100²)², far from overflow for the
        // orders allowed).
        let quads: Vec<[f64; 4]> = (0..nq)
            .map(|q| {
                let (wz, zz, wp, zp) =
                    (x[4 * q].exp(), x[4 * q + 1].exp(), x[4 * q + 2].exp(), x[4 * q + 3].exp());
                [wz * wz, (2.0 * zz * wz).powi(2), wp * wp, (2.0 * zp * wp).powi(2)]
            })
            .collect();
        let first = (self.order % 2 == 1).then(|| {
            let (z, p) = (x[4 * nq].exp(), x[4 * nq + 1].exp());
            (z * z, p * p)
        });
        for (o, &w) in out.iter_mut().zip(omega) {
            let w2 = w * w;
            let (mut num, mut den) = (1.0f64, 1.0f64);
            for &[wz2, cz, wp2, cp] in &quads {
                num *= (wz2 - w2).powi(2) + cz * w2;
                den *= (wp2 - w2).powi(2) + cp * w2;
            }
            if let Some((z2, p2)) = first {
                num *= z2 + w2;
                den *= p2 + w2;
            }
            *o = 0.5 * (num / den).ln();
        }
    }
    fn rational(&self, x: &[f64], k: f64) -> (Tf, String) {
        let nq = self.order / 2;
        let mut num = vec![k];
        let mut den = vec![1.0];
        let mut text = fmt_num(k);
        for q in 0..nq {
            let (wz, zz, wp, zp) =
                (x[4 * q].exp(), x[4 * q + 1].exp(), x[4 * q + 2].exp(), x[4 * q + 3].exp());
            let nz = [1.0, 2.0 * zz * wz, wz * wz];
            let dp = [1.0, 2.0 * zp * wp, wp * wp];
            num = poly_mul(&num, &nz);
            den = poly_mul(&den, &dp);
            text.push_str(&format!(
                "*(s^2+{}*s+{})/(s^2+{}*s+{})",
                fmt_num(nz[1]),
                fmt_num(nz[2]),
                fmt_num(dp[1]),
                fmt_num(dp[2])
            ));
        }
        if self.order % 2 == 1 {
            let (z, p) = (x[4 * nq].exp(), x[4 * nq + 1].exp());
            num = poly_mul(&num, &[1.0, z]);
            den = poly_mul(&den, &[1.0, p]);
            text.push_str(&format!("*(s+{})/(s+{})", fmt_num(z), fmt_num(p)));
        }
        (Tf { num, den, time: TimeBase::Continuous }, text)
    }
}

/// A number as text that parses back to the same f64 (shortest round-trip form).
fn fmt_num(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Trapezoid weights in ln ω over the points where the bound is positive (normalised).
fn log_weights(omega: &[f64], active: &[bool]) -> Vec<f64> {
    let n = omega.len();
    let mut wts = vec![0.0; n];
    for i in 0..n.saturating_sub(1) {
        let h = 0.5 * (omega[i + 1].ln() - omega[i].ln());
        wts[i] += h;
        wts[i + 1] += h;
    }
    for i in 0..n {
        if !active[i] {
            wts[i] = 0.0;
        }
    }
    let s: f64 = wts.iter().sum();
    if s > 0.0 {
        wts.iter_mut().for_each(|w| *w /= s);
    }
    wts
}

struct Objective<'a> {
    shape: Shape,
    omega: &'a [f64],
    ln_l: Vec<f64>,
    active: Vec<bool>,
    wts: Vec<f64>,
    buf: std::cell::RefCell<Vec<f64>>,
}

impl Objective<'_> {
    /// (J = mean g − min g, −min g) for parameters x.
    fn eval(&self, x: &[f64]) -> (f64, f64) {
        let mut buf = self.buf.borrow_mut();
        self.shape.log_mag(x, self.omega, &mut buf);
        let mut mean = 0.0;
        let mut min = f64::INFINITY;
        for i in 0..self.omega.len() {
            if self.active[i] {
                let g = buf[i] - self.ln_l[i];
                mean += self.wts[i] * g;
                min = min.min(g);
            }
        }
        (mean - min, -min)
    }
}

/// Fits the lowest-order filter above `lower` (see the module documentation). `lower` is
/// given on `omega`; `lower_dense` is the bound on `omega_dense` (normally
/// [`dense_grid`] of `omega` with [`interp_loglog`] of `lower`, or a bound computed there
/// directly), used for the final scaling.
pub fn fit_upper_envelope(
    omega: &[f64],
    lower: &[f64],
    omega_dense: &[f64],
    lower_dense: &[f64],
    opts: &FitOptions,
) -> Result<Fit, FitError> {
    check_grid(omega)?;
    check_values("lower bound", lower, omega.len())?;
    check_values("dense lower bound", lower_dense, omega_dense.len())?;
    if opts.max_order > MAX_FIT_ORDER {
        return Err(FitError::OrderTooHigh(opts.max_order));
    }
    let active: Vec<bool> = lower.iter().map(|&l| l > 0.0).collect();
    if !active.iter().any(|&a| a) {
        return Err(FitError::ZeroBound);
    }
    let ln_l: Vec<f64> = lower.iter().map(|&l| if l > 0.0 { l.ln() } else { 0.0 }).collect();
    let wts = log_weights(omega, &active);
    let (w_lo, w_hi) = (omega[0], omega[omega.len() - 1]);
    let mut tried = Vec::new();
    let mut best: Option<(usize, Vec<f64>, f64)> = None; // (order, params, J)
    let mut prev: Option<Vec<f64>> = None;
    let mut chosen: Option<(usize, Vec<f64>, bool)> = None;
    for order in 0..=opts.max_order {
        let shape = Shape { order, ln_w_lo: (w_lo / 100.0).ln(), ln_w_hi: (w_hi * 100.0).ln() };
        let obj = Objective {
            shape,
            omega,
            ln_l: ln_l.clone(),
            active: active.clone(),
            wts: wts.clone(),
            buf: std::cell::RefCell::new(vec![0.0; omega.len()]),
        };
        let (x, j) = minimise(&obj, prev.as_deref(), w_lo, w_hi);
        let db = j * 20.0 / std::f64::consts::LN_10;
        tried.push((order, db));
        // A higher order must improve by at least 0.5 dB to count as better.
        if best.as_ref().is_none_or(|(_, _, jb)| db < jb - 0.5) {
            best = Some((order, x.clone(), db));
        }
        if db <= opts.tolerance_db {
            chosen = Some((order, x, true));
            break;
        }
        prev = Some(x);
    }
    let (order, x, tolerance_met) = match chosen {
        Some(c) => c,
        None => {
            let (o, x, _) = best.expect("order 0 is always tried");
            (o, x, false)
        }
    };
    let shape = Shape { order, ln_w_lo: 0.0, ln_w_hi: 0.0 };
    let mut mag = vec![0.0; omega_dense.len()];
    shape.log_mag(&x, omega_dense, &mut mag);
    let mut min = f64::INFINITY;
    for i in 0..omega_dense.len() {
        if lower_dense[i] > 0.0 {
            min = min.min(mag[i] - lower_dense[i].ln());
        }
    }
    let mut grid_min = f64::INFINITY;
    shape.log_mag(&x, omega, &mut mag[..omega.len()]);
    for i in 0..omega.len() {
        if active[i] {
            grid_min = grid_min.min(mag[i] - ln_l[i]);
        }
    }
    let min = if min.is_finite() { min.min(grid_min) } else { grid_min };
    let k = opts.margin * (-min).exp();
    let (tf, text) = shape.rational(&x, k);
    Ok(Fit { tf, text, order, tried, tolerance_met })
}

/// Nelder–Mead from several deterministic starts; returns the best (x, J).
fn minimise(obj: &Objective<'_>, prev: Option<&[f64]>, w_lo: f64, w_hi: f64) -> (Vec<f64>, f64) {
    let np = obj.shape.nparams();
    if np == 0 {
        return (Vec::new(), obj.eval(&[]).0);
    }
    let (a, b) = (w_lo.ln(), w_hi.ln());
    let mut starts: Vec<Vec<f64>> = Vec::new();
    let nq = obj.shape.order / 2;
    // Starts: sections centred at fractions of the range, zero below/above the pole.
    for &c in &[0.2, 0.5, 0.8] {
        for &sep in &[-1.5, 1.5] {
            let mut x = Vec::with_capacity(np);
            for q in 0..nq {
                let centre = a + (b - a) * (c + 0.15 * q as f64).min(0.95);
                x.extend_from_slice(&[centre, 0.5f64.ln(), centre + sep, 0.5f64.ln()]);
            }
            if obj.shape.order % 2 == 1 {
                let centre = a + (b - a) * c;
                x.extend_from_slice(&[centre, centre + sep]);
            }
            starts.push(x);
        }
    }
    // A resonant start: one lightly damped pole pair (ζ = 0.1 under zeros with ζ = 0.7, a
    // bump of ≈ 7) at the bound's most prominent peak above its log–log trend, the other
    // sections spread; resonances (the torsion mode in ΔG,max) are narrow and the spread
    // starts rarely find them.
    if nq >= 1 {
        let peak = prominent_peak(obj);
        for &c in &[0.2, 0.8] {
            let mut x = Vec::with_capacity(np);
            x.extend_from_slice(&[peak, 0.7f64.ln(), peak, 0.1f64.ln()]);
            for q in 1..nq {
                let centre = a + (b - a) * (c + 0.15 * q as f64).min(0.95);
                x.extend_from_slice(&[centre, 0.5f64.ln(), centre + 1.5, 0.5f64.ln()]);
            }
            if obj.shape.order % 2 == 1 {
                let centre = a + (b - a) * c;
                x.extend_from_slice(&[centre, centre - 1.0]);
            }
            starts.push(x);
        }
    }
    // The previous order's optimum with a (nearly) cancelling section appended.
    if let Some(p) = prev {
        let prev_order = obj.shape.order - 1;
        let prev_nq = prev_order / 2;
        for &c in &[0.3, 0.7] {
            let centre = a + (b - a) * c;
            let mut x: Vec<f64> = p[..4 * prev_nq].to_vec();
            if obj.shape.order % 2 == 1 {
                // Even → odd: keep the quadratics, add a first-order section.
                x.extend_from_slice(&[centre, centre + 0.1]);
            } else {
                // Odd → even: the first-order section (s+z)/(s+p) becomes a real-pair
                // quadratic with a second root at `far` in both numerator and denominator
                // (nearly cancelling), so the start reproduces the previous optimum.
                let (z, pp) = (p[4 * prev_nq].exp(), p[4 * prev_nq + 1].exp());
                let far = centre.exp() * 30.0;
                let quad = |r: f64| {
                    let w = (r * far).sqrt();
                    [w.ln(), ((r + far) / (2.0 * w)).ln()]
                };
                let (qz, qp) = (quad(z), quad(pp));
                x.extend_from_slice(&[qz[0], qz[1], qp[0], qp[1]]);
            }
            starts.push(x);
        }
    }
    let mut best = (starts[0].clone(), f64::INFINITY);
    for s in starts {
        let (x, j) = nelder_mead(obj, s, 400 * np);
        if j < best.1 {
            best = (x, j);
        }
    }
    // Restarts from the best point, first in place (Nelder–Mead can stall on a nonsmooth
    // J), then perturbed by ±0.5 in a deterministic pattern (a basin-hopping step), keeping
    // any improvement.
    let (x, j) = nelder_mead(obj, best.0.clone(), 400 * np);
    if j < best.1 {
        best = (x, j);
    }
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..6 {
        let mut y = best.0.clone();
        for v in y.iter_mut() {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            *v += if state >> 63 == 1 { 0.5 } else { -0.5 };
        }
        let (x, j) = nelder_mead(obj, y, 400 * np);
        if j < best.1 {
            best = (x, j);
        }
    }
    best
}

/// ln ω of the bound's most prominent peak: the largest excess of ln L over its least-squares
/// line in ln ω (over the active points).
fn prominent_peak(obj: &Objective<'_>) -> f64 {
    let pts: Vec<(f64, f64)> = (0..obj.omega.len())
        .filter(|&i| obj.active[i])
        .map(|i| (obj.omega[i].ln(), obj.ln_l[i]))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    pts.iter()
        .map(|p| (p.0, p.1 - my - slope * (p.0 - mx)))
        .max_by(|p, q| p.1.total_cmp(&q.1))
        .map_or(mx, |p| p.0)
}

fn nelder_mead(obj: &Objective<'_>, x0: Vec<f64>, max_eval: usize) -> (Vec<f64>, f64) {
    let n = x0.len();
    let f = |x: &mut Vec<f64>| {
        obj.shape.clamp(x);
        obj.eval(x).0
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let mut x = x0;
    let fx = f(&mut x);
    simplex.push((x.clone(), fx));
    for i in 0..n {
        let mut y = x.clone();
        y[i] += 0.5;
        let fy = f(&mut y);
        simplex.push((y, fy));
    }
    let mut evals = n + 1;
    while evals < max_eval {
        simplex.sort_by(|p, q| p.1.total_cmp(&q.1));
        if (simplex[n].1 - simplex[0].1).abs() <= 1e-10 * (1.0 + simplex[0].1.abs()) {
            break;
        }
        let centroid: Vec<f64> =
            (0..n).map(|j| simplex[..n].iter().map(|p| p.0[j]).sum::<f64>() / n as f64).collect();
        let along = |t: f64| -> Vec<f64> {
            (0..n).map(|j| centroid[j] + t * (simplex[n].0[j] - centroid[j])).collect()
        };
        let mut xr = along(-1.0);
        let fr = f(&mut xr);
        evals += 1;
        if fr < simplex[0].1 {
            let mut xe = along(-2.0);
            let fe = f(&mut xe);
            evals += 1;
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let t = if fr < simplex[n].1 { -0.5 } else { 0.5 };
            let mut xc = along(t);
            let fc = f(&mut xc);
            evals += 1;
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for p in simplex.iter_mut().skip(1) {
                    let mut y: Vec<f64> =
                        (0..n).map(|j| best[j] + 0.5 * (p.0[j] - best[j])).collect();
                    let fy = f(&mut y);
                    *p = (y, fy);
                }
                evals += n;
            }
        }
    }
    simplex.sort_by(|p, q| p.1.total_cmp(&q.1));
    let (x, fx) = simplex.swap_remove(0);
    (x, fx)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64)).collect()
    }

    #[test]
    fn a_constant_bound_is_met_at_order_zero() {
        let om = logspace(-1.0, 2.0, 50);
        let l = vec![0.3; 50];
        let d = dense_grid(&om);
        let ld = interp_loglog(&om, &l, &d);
        let f = fit_upper_envelope(
            &om,
            &l,
            &d,
            &ld,
            &FitOptions { max_order: 3, tolerance_db: 1.0, margin: 1.01 },
        )
        .unwrap();
        assert_eq!(f.order, 0);
        // k = 1.01 × 0.3 exactly (one multiplication and exp/ln round trip).
        assert!((f.tf.num[0] - 0.303).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn recovers_a_first_order_shape_with_its_margin() {
        // L = |2 (s+2.5)/(s/400+1)| sampled on the grid: an order-1 filter fits it exactly.
        let om = logspace(-1.0, 2.2, 120);
        let truth =
            Tf { num: vec![800.0, 2000.0], den: vec![1.0, 400.0], time: TimeBase::Continuous };
        let l: Vec<f64> = om.iter().map(|&w| truth.mag(w)).collect();
        let d = dense_grid(&om);
        let ld: Vec<f64> = d.iter().map(|&w| truth.mag(w)).collect();
        let f = fit_upper_envelope(
            &om,
            &l,
            &d,
            &ld,
            &FitOptions { max_order: 3, tolerance_db: 0.5, margin: 1.01 },
        )
        .unwrap();
        assert_eq!(f.order, 1, "{:?}", f.tried);
        let min = d.iter().zip(&ld).map(|(&w, &l)| f.tf.mag(w) / l).fold(f64::INFINITY, f64::min);
        // The final scaling makes the dense minimum ratio the margin, up to rounding.
        assert!((min - 1.01).abs() < 1e-9, "{min}");
    }

    #[test]
    fn finds_a_narrow_resonance_over_a_trend() {
        // L = |0.01 (s+3)/(s+1) · (s²+35s+625)/(s²+2.5s+625)|: a resonance of ×14 at 25 rad/s
        // (ζ = 0.05, the torsion-mode shape of ΔG,max) on a falling trend, order 3 exactly.
        // The spread starts alone land in a broad bump; the resonant start must find it.
        let om = logspace(-1.0, 3.0, 200);
        let first = Tf { num: vec![0.01, 0.03], den: vec![1.0, 1.0], time: TimeBase::Continuous };
        let quad = Tf {
            num: vec![1.0, 35.0, 625.0],
            den: vec![1.0, 2.5, 625.0],
            time: TimeBase::Continuous,
        };
        let mag = |w: f64| first.mag(w) * quad.mag(w);
        let l: Vec<f64> = om.iter().map(|&w| mag(w)).collect();
        let d = dense_grid(&om);
        let ld: Vec<f64> = d.iter().map(|&w| mag(w)).collect();
        let f = fit_upper_envelope(
            &om,
            &l,
            &d,
            &ld,
            &FitOptions { max_order: 3, tolerance_db: 0.5, margin: 1.01 },
        )
        .unwrap();
        assert_eq!(f.order, 3, "{:?}", f.tried);
        assert!(f.tolerance_met, "{:?}", f.tried);
    }

    #[test]
    fn dense_grid_and_interpolation() {
        let om = [1.0, 16.0];
        let d = dense_grid(&om);
        assert_eq!(d.len(), 5);
        assert!((d[2] - 4.0).abs() < 1e-12);
        let v = interp_loglog(&om, &[1.0, 256.0], &d);
        assert!((v[2] - 16.0).abs() < 1e-10, "{v:?}");
        assert!(matches!(check_grid(&[1.0, 1.0]), Err(FitError::BadGrid { index: 1, .. })));
        assert!(matches!(
            check_values("cover", &[1.0, -1.0], 2),
            Err(FitError::BadValue { index: 1, .. })
        ));
    }
}
