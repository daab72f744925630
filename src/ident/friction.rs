//! Coulomb friction of one axis from first-loop records: the level, the position ripple and
//! its period, viscous friction and the moving mass, by least squares on the rigid-body
//! force balance (cf. the friction identification of Armstrong-Hélouvry, and the
//! modulating-function method for differential equations from sampled data).
//!
//! Purpose
//! -------
//! From records of the applied force `F` (N) and the measured position `p` (m) at sample
//! time T, with the camera's latency L (`x(k) = p(k + L)`), estimate
//! ```text
//!     F̄(k) = M a(k) + c v(k) + W(x(k)) sign(v(k)) + f₀,
//!     W(x) = W̄ (1 + ρ sin(2π x / P + φ)),
//! ```
//! the total Coulomb level W̄ of the axis (N), the ripple's relative amplitude ρ, period P (m)
//! and phase φ, the viscous coefficient c (N s/m), the moving mass M (kg) and a constant
//! force f₀ (a cable's pull, an offset of the force signal), each with its standard
//! deviation, and the fit's residual. `F̄(k) = (F(k−1) + F(k))/2` and
//! `a(k) = (x(k+1) − 2x(k) + x(k−1))/T²`: for a rigid mass driven by a zero-order-held
//! force the central second difference is exactly `T²/(2M)(F(k−1) + F(k))`, so F̄ and a are
//! aligned to the sample; `v(k) = (x(k+1) − x(k−1))/(2T)`.
//!
//! Method
//! ------
//! 1. The moving samples: the velocity reversals and slow samples of x
//!    ([`crate::ident::reversal::reversal_mask`], threshold `v_min`) and the saturated
//!    samples of F ([`crate::ident::saturation_mask`]) are left out; a body at rest or
//!    reversing carries a friction force anywhere in `[−W, W]`, not `±W`.
//! 2. The balance holds for the rigid body, but the position is the end-effector's, which
//!    the flexible modes (torsion spring, belts) move against the centre of mass. Every
//!    signal is therefore smoothed by a Hann kernel h of length `window_s` (Σh = 1; the
//!    modulating function of the method: the balance is linear, so it holds between the
//!    smoothed signals exactly) whose spectrum falls by ω⁻³ beyond its main lobe
//!    `4π/window_s`: a mode above it enters attenuated, the friction's low-frequency
//!    content and the ripple at `2π v/P` pass. A row is a kernel centre whose whole support
//!    lies in moving samples of one direction, so no row mixes a reversal in.
//! 3. For a period P the model is linear in `θ = [M, c, W̄, A_s, A_c, f₀]`
//!    (`A_s = W̄ρ cos φ`, `A_c = W̄ρ sin φ`): QR least squares over all records' rows.
//!    The latency L, unless given, is the one of 0 … [`MAX_LATENCY`] with the smallest
//!    residual of the ripple-free fit; P is the minimiser of the residual over a log scan
//!    of [`PERIOD_SCAN_POINTS`] periods from `period_min_m` to half the position span
//!    covered, refined by golden section.
//! 4. Standard deviations: the rows overlap (the kernel), so their residuals are correlated
//!    over a kernel length; the covariance is the Newey–West heteroscedasticity- and
//!    autocorrelation-consistent sandwich `(XᵀX)⁻¹ S (XᵀX)⁻¹`, S with Bartlett weights over
//!    lags up to the kernel length within each run of consecutive rows, with P's column
//!    (the derivative of the ripple term in P) added to X at the optimum (the Gauss–Newton
//!    linearisation of the nonlinear fit). ρ, φ from (A_s, A_c, W̄) to first order.
//!
//! References
//! ----------
//! B. Armstrong-Hélouvry, P. Dupont, C. Canudas de Wit, "A survey of models, analysis tools
//! and compensation methods for the control of machines with friction", Automatica 30(7),
//! 1994; H. Unbehauen, G. P. Rao, "Continuous-time approaches to system identification — a
//! survey", Automatica 26(1), 1990 (modulating functions); W. K. Newey, K. D. West, "A
//! simple, positive semi-definite, heteroskedasticity and autocorrelation consistent
//! covariance matrix", Econometrica 55(3), 1987.
//!
//! Numerical aspects
//! -----------------
//! One QR of R × 6 per scanned period (R rows, ≈ 4000 per 50 s record): ≈ 150 R flops per
//! period, 400 periods ≈ 2.4e8 flops. The kernel sums are formed once per signal by
//! convolution (O(N·window)); the ripple regressors are recomputed per period.
//!
//! Errors
//! ------
//! [`FrictionError`]: a record that is too short for the kernel, one that never moves
//! (no moving rows), one whose force saturates throughout, too few rows for the parameters.

use crate::ident::reversal::reversal_mask;
use crate::ident::saturation_mask;
use crate::linalg::lstsq::{lstsq_qr_fn, LstsqError};
use crate::linalg::Mat;
use std::f64::consts::PI;

/// The largest camera latency tried when it is estimated (samples).
pub const MAX_LATENCY: usize = 4;

/// Periods in the log scan.
pub const PERIOD_SCAN_POINTS: usize = 150;

/// One first-loop record of an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionRecord {
    /// Sample time (s).
    pub dt: f64,
    /// Applied force F (N), held over each sample.
    pub force: Vec<f64>,
    /// Measured position (m).
    pub position: Vec<f64>,
    /// Name, for messages.
    pub name: String,
}

/// The kernels [`estimate_friction_fitting_window`] falls back to, in this order, when the
/// records' legs of one direction are too short for the default 0.8 s one: a first loop
/// that rings (a light slide with a late camera) slows its legs below `v_min` every few
/// tenths of a second. The shortest keeps the main lobe `4π/window` at 31 rad/s, below the
/// y belt mode (≈ 68 rad/s); a soft torsion mode of x (≈ 20–25 rad/s) then enters the
/// balance, which the warning of the stage says.
pub const SHORTER_WINDOWS_S: [f64; 2] = [0.6, 0.4];

/// The choices of the estimation.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionOptions {
    /// The camera latency in samples; None: estimated.
    pub latency: Option<usize>,
    /// Length of the smoothing kernel (s).
    pub window_s: f64,
    /// Velocity below which a sample is not moving (m/s).
    pub v_min: f64,
    /// Shortest ripple period scanned (m).
    pub period_min_m: f64,
    /// Model the quasi-static flexibility of the axis (the end-effector's deflection
    /// against the centre of mass driven by the ripple force).
    pub flexibility: bool,
}

impl Default for FrictionOptions {
    fn default() -> Self {
        FrictionOptions {
            latency: None,
            window_s: 0.8,
            v_min: 0.03,
            period_min_m: 0.02,
            flexibility: true,
        }
    }
}

/// An estimate with its standard deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The value.
    pub value: f64,
    /// Its standard deviation (1σ).
    pub sigma: f64,
}

/// What the estimation found.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionEstimate {
    /// Total Coulomb level W̄ (N).
    pub coulomb_n: Estimate,
    /// Relative ripple amplitude ρ.
    pub ripple: Estimate,
    /// Ripple period P (m).
    pub ripple_period_m: Estimate,
    /// Ripple phase φ at x = 0 (rad).
    pub ripple_phase_rad: Estimate,
    /// Viscous coefficient c (N s/m).
    pub viscous_n_s_per_m: Estimate,
    /// Moving mass M (kg).
    pub mass_kg: Estimate,
    /// Constant force f₀ (N).
    pub offset_n: Estimate,
    /// The latency used (samples) and whether it was estimated.
    pub latency_samples: usize,
    /// Whether the latency was estimated.
    pub latency_estimated: bool,
    /// RMS of the residual of the smoothed balance (N).
    pub residual_rms_n: f64,
    /// RMS of the smoothed force over the rows (N), the scale of the residual.
    pub force_rms_n: f64,
    /// Rows used, over all records.
    pub rows: usize,
    /// Samples of all records.
    pub samples: usize,
    /// The position span covered by the rows (m).
    pub span_m: f64,
    /// The residual RMS over the period scan: `(P, rms)`.
    pub period_scan: Vec<(f64, f64)>,
}

/// Why the friction cannot be estimated from these records.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrictionError {
    /// A record shorter than the kernel.
    #[error("{name}: {samples} samples are too few for the smoothing kernel of {window} samples (window {window_s} s): at least {needed} are needed")]
    TooShort {
        /// Record.
        name: String,
        /// Its samples.
        samples: usize,
        /// Kernel length.
        window: usize,
        /// Kernel length in s.
        window_s: f64,
        /// Samples needed.
        needed: usize,
    },
    /// Force and position of different lengths or bad sample time.
    #[error("{name}: {what}")]
    BadRecord {
        /// Record.
        name: String,
        /// What is wrong.
        what: String,
    },
    /// The force is at its limit throughout.
    #[error("{name}: the force is at its limit ±{limit} N in {saturated} of {samples} samples: no sample shows the friction")]
    Saturated {
        /// Record.
        name: String,
        /// The limit.
        limit: f64,
        /// Saturated samples.
        saturated: usize,
        /// Samples.
        samples: usize,
    },
    /// No record moves long enough in one direction.
    #[error("the records never move faster than {v_min} m/s for a whole kernel window of {window_s} s in one direction ({rows} rows found, {needed} needed): the friction needs motion; use records in which the axis travels (e.g. the identification signals) or lower the speed threshold v_min or the kernel window")]
    NotMoving {
        /// Threshold.
        v_min: f64,
        /// Window.
        window_s: f64,
        /// Rows found.
        rows: usize,
        /// Rows needed.
        needed: usize,
    },
    /// The moving rows do not separate the parameters (e.g. one direction only).
    #[error("the moving samples do not determine the friction (regressor condition {cond:.2e}): the records must move in both directions and at varying velocity")]
    NotInformative {
        /// Condition number.
        cond: f64,
    },
}

/// `Σ_j h[j] x[c − half + j]` for every centre c with its support inside `x` (0 elsewhere),
/// h the normalised Hann kernel of odd length L ([`hann`]), in O(N): with ω = 2π/(L+1),
/// `h_j ∝ ½(1 − cos ω(j+1))`, so the sum is `½(S₀ − Re S₁)` of the sliding sums
/// `S₀ = Σ_j x`, `S₁ = Σ_j e^{iω(j+1)} x` over the window, each advanced by one sample per
/// centre (and recomputed every 256 centres, which bounds the rounding drift of the
/// rotation to a few hundred ε).
fn smooth(x: &[f64], len: usize) -> Vec<f64> {
    let n = x.len();
    let half = len / 2;
    let mut out = vec![0.0; n];
    if n < len {
        return out;
    }
    let w = 2.0 * PI / (len + 1) as f64;
    let norm = 0.5 * (len + 1) as f64; // Σ_j ½(1 − cos ω(j+1)) = (L+1)/2
    let rot = nalgebra::Complex::from_polar(1.0, -w);
    let fresh = |c: usize| {
        let (mut s0, mut s1) = (0.0, nalgebra::Complex::new(0.0, 0.0));
        for j in 0..len {
            let v = x[c - half + j];
            s0 += v;
            s1 += nalgebra::Complex::from_polar(v, w * (j + 1) as f64);
        }
        (s0, s1)
    };
    let (mut s0, mut s1) = fresh(half);
    for c in half..n - half {
        if (c - half) % 256 == 0 {
            (s0, s1) = fresh(c);
        }
        out[c] = 0.5 * (s0 - s1.re) / norm;
        if c + half + 1 < n {
            // Drop x[c − half] (weight e^{iω}), add x[c + half + 1] (weight e^{iω(L+1)} = 1),
            // then shift every weight by e^{−iω}.
            let (old, new) = (x[c - half], x[c + half + 1]);
            s0 += new - old;
            s1 = (s1 - nalgebra::Complex::from_polar(old, w) + new) * rot;
        }
    }
    out
}

/// The smoothed signals of one record at one latency, with its rows.
struct Prepared {
    /// Smoothed F̄, a, v, sign(v), and per sample x and sign (for the ripple).
    f: Vec<f64>,
    a: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
    x: Vec<f64>,
    sign: Vec<f64>,
    /// Unsmoothed v and a.
    v_raw: Vec<f64>,
    a_raw: Vec<f64>,
    /// Kernel centres used.
    rows: Vec<usize>,
}

fn prepare(rec: &FrictionRecord, latency: usize, len: usize, v_min: f64) -> Prepared {
    let dt = rec.dt;
    let n = rec.position.len().saturating_sub(latency);
    let x: Vec<f64> = rec.position[latency..latency + n].to_vec();
    let force = &rec.force[..n];
    let mut fbar = vec![0.0; n];
    let mut a = vec![0.0; n];
    let mut v = vec![0.0; n];
    for k in 1..n.saturating_sub(1) {
        fbar[k] = 0.5 * (force[k - 1] + force[k]);
        a[k] = (x[k + 1] - 2.0 * x[k] + x[k - 1]) / (dt * dt);
        v[k] = (x[k + 1] - x[k - 1]) / (2.0 * dt);
    }
    let rev = reversal_mask(&x, dt, v_min, 1);
    let sat = saturation_mask(force);
    let sign: Vec<f64> = (0..n)
        .map(|k| {
            let (lo, hi) = (k.saturating_sub(2), (k + 2).min(n - 1));
            (x[hi] - x[lo]).signum()
        })
        .collect();
    let bad: Vec<bool> = (0..n)
        .map(|k| {
            k == 0
                || k + 1 >= n
                || rev.mask[k]
                || sat.as_ref().is_some_and(|(m, _)| m[k] || (k > 0 && m[k - 1]))
        })
        .collect();
    // Rows: centres whose support holds no bad sample and one direction.
    let half = len / 2;
    let mut prefix = vec![0usize; n + 1];
    for k in 0..n {
        prefix[k + 1] = prefix[k] + usize::from(bad[k]);
    }
    let rows: Vec<usize> = (half..n.saturating_sub(half))
        .filter(|&c| {
            prefix[c + half + 1] == prefix[c - half]
                && sign[c - half] == sign[c + half]
                && sign[c - half] != 0.0
        })
        .collect();
    Prepared {
        f: smooth(&fbar, len),
        a: smooth(&a, len),
        v: smooth(&v, len),
        s: smooth(&sign, len),
        x,
        sign,
        v_raw: v,
        a_raw: a,
        rows,
    }
}

/// The smoothed ripple regressors `Σ h s sin(2πx/P)`, `Σ h s cos(2πx/P)` at the rows, then
/// (with `flex`) the four quasi-static flexibility columns, and last (with `deriv`) the
/// derivative of `A_s sin + A_c cos` in P.
fn ripple_columns(
    p: &Prepared,
    len: usize,
    period: f64,
    flex: bool,
    deriv: Option<(f64, f64)>,
) -> Vec<Vec<f64>> {
    let n = p.x.len();
    let w = 2.0 * PI / period;
    let ncol = 2 + if flex { 4 } else { 0 } + usize::from(deriv.is_some());
    let mut raw = vec![vec![0.0; n]; ncol];
    #[allow(clippy::needless_range_loop)] // k indexes the columns and the record alike
    for k in 0..n {
        let (sn, cn) = (w * p.x[k]).sin_cos();
        let s = p.sign[k];
        raw[0][k] = s * sn;
        raw[1][k] = s * cn;
        let mut i = 2;
        if flex {
            let (v, a) = (p.v_raw[k], p.a_raw[k]);
            raw[2][k] = s * w * w * v * v * sn;
            raw[3][k] = s * w * w * v * v * cn;
            raw[4][k] = s * w * a * cn;
            raw[5][k] = s * w * a * sn;
            i = 6;
        }
        if let Some((a_s, a_c)) = deriv {
            // d/dP [A_s sin(2πx/P) + A_c cos(2πx/P)] = −(2πx/P²)(A_s cos − A_c sin).
            raw[i][k] = s * (-(w * p.x[k] / period)) * (a_s * cn - a_c * sn);
        }
    }
    raw.iter()
        .map(|col| {
            let sm = smooth(col, len);
            p.rows.iter().map(|&c| sm[c]).collect()
        })
        .collect()
}

struct Fit {
    theta: Vec<f64>,
    rss: f64,
    residual: Vec<f64>,
    cond: f64,
}

/// Least squares over all prepared records; `ripple` the ripple columns per record (None:
/// the ripple-free model, θ = [M, c, W̄, f₀]); θ = [M, c, W̄, f₀, ripple columns…].
fn fit(preps: &[Prepared], ripple: Option<&[Vec<Vec<f64>>]>) -> Result<Fit, LstsqError> {
    let index: Vec<(usize, usize)> = preps
        .iter()
        .enumerate()
        .flat_map(|(i, p)| (0..p.rows.len()).map(move |r| (i, r)))
        .collect();
    let d = 4 + ripple.map_or(0, |rp| rp.first().map_or(0, Vec::len));
    let y: Vec<f64> = index.iter().map(|&(i, r)| preps[i].f[preps[i].rows[r]]).collect();
    let phi = |row: usize, col: usize| {
        let (i, r) = index[row];
        let p = &preps[i];
        let c = p.rows[r];
        match col {
            0 => p.a[c],
            1 => p.v[c],
            2 => p.s[c],
            3 => 1.0,
            _ => ripple.map_or(0.0, |rp| rp[i][col - 4][r]),
        }
    };
    let sol = lstsq_qr_fn(index.len(), d, phi, &y)?;
    Ok(Fit { theta: sol.theta, rss: sol.rss, residual: sol.residual, cond: sol.cond })
}

/// Estimates the friction of one axis from `records` (see the module documentation).
pub fn estimate_friction(
    records: &[FrictionRecord],
    opts: &FrictionOptions,
) -> Result<FrictionEstimate, FrictionError> {
    let dt = records.first().map_or(0.01, |r| r.dt);
    let mut len = ((opts.window_s / dt).round() as usize).max(3);
    if len % 2 == 0 {
        len += 1;
    }
    for r in records {
        if r.force.len() != r.position.len() {
            return Err(FrictionError::BadRecord {
                name: r.name.clone(),
                what: format!(
                    "{} force samples against {} position samples",
                    r.force.len(),
                    r.position.len()
                ),
            });
        }
        if !(r.dt.is_finite() && r.dt > 0.0) || (r.dt - dt).abs() > 1e-9 * dt {
            return Err(FrictionError::BadRecord {
                name: r.name.clone(),
                what: format!("sample time {} s differs from the first record's {dt} s", r.dt),
            });
        }
        let needed = len + 2 + MAX_LATENCY;
        if r.force.len() < needed {
            return Err(FrictionError::TooShort {
                name: r.name.clone(),
                samples: r.force.len(),
                window: len,
                window_s: opts.window_s,
                needed,
            });
        }
        if let Some((m, limit)) = saturation_mask(&r.force) {
            let saturated = m.iter().filter(|s| **s).count();
            if saturated * 10 >= m.len() * 9 {
                return Err(FrictionError::Saturated {
                    name: r.name.clone(),
                    limit,
                    saturated,
                    samples: m.len(),
                });
            }
        }
    }
    let needed = 50;
    let informative = |f: Result<Fit, LstsqError>| -> Result<Fit, FrictionError> {
        f.map_err(|e| match e {
            LstsqError::RankDeficient { cond, .. } => FrictionError::NotInformative { cond },
            _ => FrictionError::NotInformative { cond: f64::INFINITY },
        })
    };
    let prepare_all = |l: usize| -> Vec<Prepared> {
        records.iter().map(|r| prepare(r, l, len, opts.v_min)).collect()
    };
    let count = |p: &[Prepared]| p.iter().map(|p| p.rows.len()).sum::<usize>();
    // The latency: given, or the best ripple-free fit.
    let (latency, preps) = match opts.latency {
        Some(l) => (l, prepare_all(l)),
        None => {
            let mut best: Option<(f64, usize, Vec<Prepared>)> = None;
            for l in 0..=MAX_LATENCY {
                let p = prepare_all(l);
                let rows = count(&p);
                if rows < needed {
                    continue;
                }
                let Ok(f) = fit(&p, None) else { continue };
                let rms = (f.rss / rows as f64).sqrt();
                if best.as_ref().is_none_or(|b| rms < b.0) {
                    best = Some((rms, l, p));
                }
            }
            match best {
                Some((_, l, p)) => (l, p),
                None => (1, prepare_all(1)),
            }
        }
    };
    let rows = count(&preps);
    if rows < needed {
        return Err(FrictionError::NotMoving {
            v_min: opts.v_min,
            window_s: opts.window_s,
            rows,
            needed,
        });
    }
    let base = informative(fit(&preps, None))?;
    if base.cond > 1e10 {
        return Err(FrictionError::NotInformative { cond: base.cond });
    }
    // The span of positions at the rows, and the period scan.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &preps {
        for &c in &p.rows {
            lo = lo.min(p.x[c]);
            hi = hi.max(p.x[c]);
        }
    }
    let span = hi - lo;
    let p_max = (span / 2.0).max(opts.period_min_m * 1.5);
    let flex = opts.flexibility;
    let rss_at = |period: f64| -> f64 {
        let cols: Vec<_> =
            preps.iter().map(|p| ripple_columns(p, len, period, flex, None)).collect();
        fit(&preps, Some(&cols)).map_or(f64::INFINITY, |f| f.rss)
    };
    let ratio = (p_max / opts.period_min_m).ln();
    let mut scan = Vec::with_capacity(PERIOD_SCAN_POINTS);
    for i in 0..PERIOD_SCAN_POINTS {
        let per = opts.period_min_m * (ratio * i as f64 / (PERIOD_SCAN_POINTS - 1) as f64).exp();
        scan.push((per, rss_at(per)));
    }
    let ibest = (0..scan.len())
        .min_by(|&a, &b| scan[a].1.partial_cmp(&scan[b].1).unwrap_or(std::cmp::Ordering::Equal))
        .unwrap_or(0);
    // Golden section on ln P between the neighbours of the best scanned period.
    let (mut a, mut b) =
        (scan[ibest.saturating_sub(1)].0.ln(), scan[(ibest + 1).min(scan.len() - 1)].0.ln());
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (rss_at(c.exp()), rss_at(d.exp()));
    for _ in 0..40 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = rss_at(c.exp());
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = rss_at(d.exp());
        }
    }
    let period = (0.5 * (a + b)).exp();
    let cols: Vec<_> = preps.iter().map(|p| ripple_columns(p, len, period, flex, None)).collect();
    let full = informative(fit(&preps, Some(&cols)))?;
    let th = &full.theta;
    let (m, c_v, w, f0, a_s, a_c) = (th[0], th[1], th[2], th[3], th[4], th[5]);
    // The Gauss–Newton covariance with P's column, Newey–West over each record's runs.
    let dcols: Vec<_> =
        preps.iter().map(|p| ripple_columns(p, len, period, flex, Some((a_s, a_c)))).collect();
    let mut x_rows: Vec<Vec<f64>> = Vec::with_capacity(rows);
    let mut run_id: Vec<(usize, usize)> = Vec::with_capacity(rows);
    for (i, p) in preps.iter().enumerate() {
        for (r, &cidx) in p.rows.iter().enumerate() {
            let mut row = vec![p.a[cidx], p.v[cidx], p.s[cidx], 1.0];
            row.extend(dcols[i].iter().map(|col| col[r]));
            x_rows.push(row);
            run_id.push((i, cidx));
        }
    }
    let cov = newey_west(&x_rows, &run_id, &full.residual, len);
    let ip = x_rows.first().map_or(0, Vec::len).saturating_sub(1);
    let sd = |i: usize| cov.as_ref().map_or(f64::NAN, |c| c[(i, i)].max(0.0).sqrt());
    let amp = a_s.hypot(a_c);
    let ripple = if w != 0.0 { amp / w } else { 0.0 };
    // ρ = √(A_s²+A_c²)/W̄ and φ = atan2(A_c, A_s) to first order.
    let (ripple_sigma, phase_sigma) = match &cov {
        Some(cv) if amp > 0.0 && w != 0.0 => {
            let gr = [-amp / (w * w), a_s / (amp * w), a_c / (amp * w)]; // d/d(W̄, A_s, A_c)
            let gp = [0.0, -a_c / (amp * amp), a_s / (amp * amp)];
            let idx = [2usize, 4, 5];
            let q = |g: &[f64; 3]| {
                let mut s = 0.0;
                for (i, &gi) in g.iter().enumerate() {
                    for (j, &gj) in g.iter().enumerate() {
                        s += gi * gj * cv[(idx[i], idx[j])];
                    }
                }
                s.max(0.0).sqrt()
            };
            (q(&gr), q(&gp))
        }
        _ => (f64::NAN, f64::NAN),
    };
    let y_rms = {
        let s: f64 = preps.iter().flat_map(|p| p.rows.iter().map(|&c| p.f[c] * p.f[c])).sum();
        (s / rows as f64).sqrt()
    };
    Ok(FrictionEstimate {
        coulomb_n: Estimate { value: w, sigma: sd(2) },
        ripple: Estimate { value: ripple, sigma: ripple_sigma },
        ripple_period_m: Estimate { value: period, sigma: sd(ip) },
        ripple_phase_rad: Estimate { value: a_c.atan2(a_s), sigma: phase_sigma },
        viscous_n_s_per_m: Estimate { value: c_v, sigma: sd(1) },
        mass_kg: Estimate { value: m, sigma: sd(0) },
        offset_n: Estimate { value: f0, sigma: sd(3) },
        latency_samples: latency,
        latency_estimated: opts.latency.is_none(),
        residual_rms_n: (full.rss / rows as f64).sqrt(),
        force_rms_n: y_rms,
        rows,
        samples: records.iter().map(|r| r.force.len()).sum(),
        span_m: span,
        period_scan: scan.into_iter().map(|(p, rss)| (p, (rss / rows as f64).sqrt())).collect(),
    })
}

/// The Newey–West covariance `(XᵀX)⁻¹ S (XᵀX)⁻¹` of a least-squares fit with residuals `e`,
/// S over lags `l < lags` between rows of the same record whose centres are `l` apart
/// (Bartlett weights `1 − l/lags`). None when XᵀX is singular.
fn newey_west(x: &[Vec<f64>], id: &[(usize, usize)], e: &[f64], lags: usize) -> Option<Mat> {
    let p = x.first().map_or(0, Vec::len);
    let mut xtx = Mat::zeros(p, p);
    let mut s = Mat::zeros(p, p);
    for (r, row) in x.iter().enumerate() {
        for i in 0..p {
            for j in 0..p {
                xtx[(i, j)] += row[i] * row[j];
                s[(i, j)] += e[r] * e[r] * row[i] * row[j];
            }
        }
        // Later rows of the same record within the lag window.
        for q in r + 1..x.len() {
            if id[q].0 != id[r].0 {
                break;
            }
            let l = id[q].1 - id[r].1;
            if l >= lags {
                break;
            }
            let wgt = 1.0 - l as f64 / lags as f64;
            for i in 0..p {
                for j in 0..p {
                    let v = wgt * e[r] * e[q] * (row[i] * x[q][j] + x[q][i] * row[j]);
                    s[(i, j)] += v;
                }
            }
        }
    }
    let inv = xtx.try_inverse()?;
    Some(&inv * s * &inv)
}

/// [`estimate_friction`] with `opts.window_s`, and where the records do not determine the
/// friction with it (too few rows inside legs of one direction, or rows of one direction
/// only: [`FrictionError::NotMoving`], [`FrictionError::NotInformative`]), with each of
/// the `shorter` windows below it in turn. Returns the estimate and the window used.
///
/// # Errors
/// The error of the last window tried, or any other error of [`estimate_friction`].
pub fn estimate_friction_fitting_window(
    records: &[FrictionRecord],
    opts: &FrictionOptions,
    shorter: &[f64],
) -> Result<(FrictionEstimate, f64), FrictionError> {
    let windows = std::iter::once(opts.window_s)
        .chain(shorter.iter().copied().filter(|&w| w < opts.window_s));
    let mut last = None;
    for w in windows {
        match estimate_friction(records, &FrictionOptions { window_s: w, ..opts.clone() }) {
            Ok(e) => return Ok((e, w)),
            Err(e @ (FrictionError::NotMoving { .. } | FrictionError::NotInformative { .. })) => {
                last = Some(e)
            }
            Err(e) => return Err(e),
        }
    }
    Err(last.expect("at least opts.window_s was tried"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rigid mass M with viscous c and Coulomb friction W̄(1 + ρ sin(2πx/P + φ)) sign(v),
    /// driven by a zero-order-held force that keeps it moving back and forth (a PD on a
    /// triangle reference), simulated exactly enough (100 sub-steps), camera latency 1.
    fn rigid_record(w: f64, rho: f64, period: f64, phi: f64, seed: f64) -> FrictionRecord {
        let (mass, visc, dt) = (40.0, 3.0, 0.01);
        let n = 5000;
        let (mut x, mut v) = (0.0f64, 0.0f64);
        let mut pos = Vec::with_capacity(n);
        let mut force = Vec::with_capacity(n);
        let mut prev_m = 0.0;
        for k in 0..n {
            let t = k as f64 * dt;
            let tri = 0.25 * (2.0 / PI) * (0.6 * t + seed).sin().asin();
            let r = tri + 0.01 * (7.3 * t + seed).sin();
            let m = prev_m;
            prev_m = x;
            let f = 360.0 * (r - m)
                + 168.0 * (0.0 - (m - pos.last().copied().unwrap_or(0.0)) / dt)
                + 30.0 * v.signum();
            let f = f.clamp(-246.0, 246.0);
            pos.push(m);
            force.push(f);
            let h = dt / 100.0;
            for _ in 0..100 {
                let wx = w * (1.0 + rho * (2.0 * PI * x / period + phi).sin());
                let acc = (f - visc * v - wx * v.signum()) / mass;
                v += acc * h;
                x += v * h;
            }
        }
        FrictionRecord { dt, force, position: pos, name: "rigid".into() }
    }

    #[test]
    fn recovers_level_ripple_and_period_of_a_rigid_mass() {
        // The latency is given: this smooth record does not pin it down (a one-sample shift
        // of a trajectory this smooth is taken up by c and M to within a residual difference
        // of a few %); the simulator's records, with their flexible modes and block
        // excitation, do (examples/friction_accuracy.rs).
        let recs =
            [rigid_record(35.0, 0.2, 0.15, 0.3, 0.0), rigid_record(35.0, 0.2, 0.15, 0.3, 1.0)];
        let opts = FrictionOptions { latency: Some(1), ..FrictionOptions::default() };
        let e = estimate_friction(&recs, &opts).unwrap();
        assert_eq!(e.latency_samples, 1, "{e:?}");
        assert!((e.coulomb_n.value - 35.0).abs() < 0.02 * 35.0, "{:?}", e.coulomb_n);
        assert!((e.ripple.value - 0.2).abs() < 0.1 * 0.2, "{:?}", e.ripple);
        assert!((e.ripple_period_m.value - 0.15).abs() < 0.01 * 0.15, "{:?}", e.ripple_period_m);
        assert!((e.mass_kg.value - 40.0).abs() < 0.02 * 40.0, "{:?}", e.mass_kg);
        assert!((e.viscous_n_s_per_m.value - 3.0).abs() < 2.0, "{:?}", e.viscous_n_s_per_m);
    }
}
