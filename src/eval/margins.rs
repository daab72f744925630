//! Margins of a two-loop design: the damping of the closed loop's poles, the second loop's
//! gain, phase and delay margins, and its robust-stability margin against an additive cover.
//!
//! Purpose
//! -------
//! For a controller `K = [K_r, K_a]` (`u = K_r r + K_a a_m`, `K_a = −Cfb`) around a first-loop
//! system G (u → a_m), both discrete at T or both continuous:
//! - the **damping ratio** of each closed-loop pole, `ζ = −Re s / |s|` with `s = ln(z)/T` for
//!   a discrete pole (the continuous pole that z samples), and the least damped one;
//! - the **loop margins** of the feedback loop broken at the measurement, loop gain
//!   `L = −K_a G` (negative feedback): the gain margin `1/|L|` at the phase crossovers
//!   (`arg L = −180°`), the phase margin `180° + arg L` at the gain crossovers (`|L| = 1`),
//!   and the delay margin `min lag_i / ω_i` over the gain crossovers,
//!   `lag_i = (π + arg L(ω_i)) mod 2π` — a delay only takes phase away, so a crossover whose
//!   phase margin reads negative (a loop gain above −180° by going round, e.g. with positive
//!   feedback at low frequency) still tolerates the lag down to −180°: the smallest extra
//!   delay that makes the loop unstable, in seconds and in samples of T;
//! - the **robust-stability margin** against an additive error of magnitude ΔG(ω) about the
//!   nominal model G₀: the loop stays stable for every G = G₀ + Δ with |Δ| ≤ m ΔG iff
//!   `m < 1 / max_ω |T_u(jω)| ΔG(ω)`, `T_u = K_a / (1 − K_a G₀)` (the transfer from an additive
//!   error's output to its input), by the small-gain theorem (Zhou, Doyle & Glover 1996,
//!   theorem 9.1 for additive uncertainty). The margin is `min_ω 1/(|T_u| ΔG)`; above 1 the
//!   cover is certified with that factor to spare.
//!
//! A **multi-measurement** controller `u = K_r r + Σ_k K_k y_k` (the camera and the shaft-end
//! encoders, `K = [K_r, K_1 … K_p]`) around a first-loop system with outputs `y_k = G_k u`:
//! - the loop broken at `u`: `L = −Σ_k K_k G_k`, and its margins as above
//!   ([`loop_margins_multi`]; one measurement gives the camera-only `L = −K_a G`);
//! - the robust-stability margin against the **column of channel errors**
//!   `G_k = G₀,k + Δ_k` with `|Δ_k(jω)| ≤ ΔG_k(ω)`, each channel's error independent of the
//!   others ([`robust_margin_multi`]). With `T_k = K_k / (1 − Σ_j K_j G₀,j)` (the transfer from
//!   an error entering measurement k to u), the loop stays stable for every such Δ scaled by
//!   m iff `m < 1 / max_ω Σ_k |T_k(jω)| ΔG_k(ω)`:
//!
//!   *Proof.* Closing `u = Σ_k K_k (G₀,k + Δ_k) u + K_r r`, the return difference is
//!   `1 − Σ_k K_k G₀,k − Σ_k K_k Δ_k = (1 − Σ_k K_k G₀,k)(1 − T Δ)`, `T = [T_1 … T_p]`,
//!   `Δ = [Δ_1 … Δ_p]ᵀ`. The nominal loop is stable, and `|T Δ| ≤ Σ_k |T_k| |Δ_k| ≤
//!   m Σ_k |T_k| ΔG_k < 1` on the whole axis, so `1 − T Δ` does not encircle the origin for any
//!   stable Δ in the set (the same argument scaled by t ∈ [0, 1] keeps it from crossing),
//!   and the perturbed loop is stable (small-gain). Conversely, where
//!   `m Σ_k |T_k| ΔG_k ≥ 1` the complex errors `Δ_k = m ΔG_k e^{−j arg T_k} · c` with
//!   `c = 1/(m Σ_k |T_k| ΔG_k) ≤ 1` give `T Δ = 1`: a closed-loop pole on the axis. The
//!   condition is exact for independent complex channel errors, not conservative; for one
//!   channel it is the camera-only margin. ∎
//!
//!   An H∞ design that bounds the row `[T_1 ΔG_1/α_1 … T_p ΔG_p/α_p]` by 1 in the Euclidean
//!   norm (`Σ_k α_k² ≤ 1`, `synth::channels`) certifies it: `Σ_k |T_k| ΔG_k ≤
//!   ‖[T_k ΔG_k/α_k]‖₂ (Σ_k α_k²)^½` (Cauchy–Schwarz), equal shares `α_k = 1/√p` giving
//!   the factor √p. The margin itself, whatever the design's shares, is what `evaluate`
//!   checks on the grid.
//!
//! Method
//! ------
//! Poles by [`crate::lti::poles::poles`]. The crossings are bracketed on a log grid of
//! [`GRID_POINTS`] frequencies from [`OMEGA_MIN`] to the Nyquist frequency π/T (continuous:
//! to [`OMEGA_MAX_CONTINUOUS`]) and refined by bisection to 1e-10 relative; the frequency
//! responses by [`crate::lti::freq::frequency_point`] and the Hessenberg evaluation.
//!
//! References
//! ----------
//! K. J. Åström, R. M. Murray, *Feedback Systems*, 2nd ed., 2021, section 10.3 (stability
//! margins, the delay margin); Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996,
//! chapter 9; cf. MATLAB `allmargin`, python-control `stability_margins`.

use crate::lti::freq::{frequency_point, HessenbergForm};
use crate::lti::poles::{poles, EigenError};
use crate::lti::{StateSpace, TimeBase};
use nalgebra::Complex;

/// Lowest frequency of the crossing search (rad/s).
pub const OMEGA_MIN: f64 = 1e-3;
/// Highest frequency of the search for continuous systems (rad/s).
pub const OMEGA_MAX_CONTINUOUS: f64 = 1e4;
/// Points of the bracketing grid.
pub const GRID_POINTS: usize = 4000;

/// The least damped pole of a system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping {
    /// Its damping ratio ζ (1 for a real stable pole, ≤ 0 for an unstable one).
    pub zeta: f64,
    /// Its frequency |s| (rad/s).
    pub frequency_rad_s: f64,
}

/// The damping ratio and frequency of a pole `p` on the time base `time`.
pub fn pole_damping(p: Complex<f64>, time: TimeBase) -> Damping {
    let s = match time {
        TimeBase::Discrete { dt } => {
            if p.norm() == 0.0 {
                return Damping { zeta: 1.0, frequency_rad_s: f64::INFINITY };
            }
            p.ln() / dt
        }
        TimeBase::Continuous => p,
    };
    let w = s.norm();
    if w == 0.0 {
        return Damping { zeta: 0.0, frequency_rad_s: 0.0 };
    }
    Damping { zeta: -s.re / w, frequency_rad_s: w }
}

/// The least damped pole of `sys` (ζ = 1 at 0 rad/s for a system without poles).
///
/// # Errors
/// [`EigenError`] if the poles cannot be computed.
pub fn least_damped(sys: &StateSpace) -> Result<Damping, EigenError> {
    Ok(poles(sys)?.into_iter().map(|p| pole_damping(p, sys.time)).fold(
        Damping { zeta: 1.0, frequency_rad_s: 0.0 },
        |best, d| if d.zeta < best.zeta { d } else { best },
    ))
}

/// The margins of the loop gain L (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopMargins {
    /// The smallest gain margin `1/|L|` over the phase crossovers where it exceeds 1 (None:
    /// no phase crossover with |L| < 1).
    pub gain_margin: Option<f64>,
    /// Where (rad/s).
    pub gain_margin_rad_s: Option<f64>,
    /// The lower gain margin: the largest `1/|L|` below 1 over the phase crossovers (a
    /// conditionally stable loop, which a gain *reduction* by that factor — a saturating
    /// actuator's describing function — takes to −1; None: no phase crossover with
    /// |L| > 1).
    pub gain_margin_lower: Option<f64>,
    /// Where (rad/s).
    pub gain_margin_lower_rad_s: Option<f64>,
    /// The smallest phase margin over the gain crossovers (degrees; None: |L| never 1).
    pub phase_margin_deg: Option<f64>,
    /// Where (rad/s).
    pub phase_margin_rad_s: Option<f64>,
    /// The delay margin `min lag_i/ω_i` over the gain crossovers, `lag_i = (π + arg L) mod 2π`
    /// the phase an extra delay may take away there before L passes −1 (s; None without
    /// gain crossover).
    pub delay_margin_s: Option<f64>,
    /// The delay margin in samples of the loop's sample time (None: continuous or no
    /// crossover).
    pub delay_margin_samples: Option<f64>,
    /// The gain crossover frequencies (rad/s).
    pub crossovers_rad_s: Vec<f64>,
}

/// Bisection of a sign change of `f` on `[a, b]` (f(a), f(b) of opposite signs).
fn bisect(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut fa = f(a);
    for _ in 0..200 {
        let m = (a * b).sqrt();
        let fm = f(m);
        if (fm > 0.0) == (fa > 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
        if b - a <= 1e-10 * b {
            break;
        }
    }
    (a * b).sqrt()
}

/// The margins of the loop gain `l(ω)` on `[OMEGA_MIN, omega_max]`, `dt` the sample time
/// (for the delay margin in samples).
pub fn margins_of(l: &dyn Fn(f64) -> Complex<f64>, omega_max: f64, dt: Option<f64>) -> LoopMargins {
    let n = GRID_POINTS;
    let ratio = (omega_max / OMEGA_MIN).ln();
    let grid: Vec<f64> =
        (0..n).map(|i| OMEGA_MIN * (ratio * i as f64 / (n - 1) as f64).exp()).collect();
    let vals: Vec<Complex<f64>> = grid.iter().map(|&w| l(w)).collect();
    let gain = |w: f64| l(w).norm().ln();
    let imag = |w: f64| l(w).im;
    let mut crossovers = Vec::new();
    let mut pm: Option<(f64, f64)> = None;
    let mut dm: Option<f64> = None;
    let mut gm: Option<(f64, f64)> = None;
    let mut gm_lower: Option<(f64, f64)> = None;
    for i in 1..n {
        let (a, b) = (vals[i - 1], vals[i]);
        if (a.norm() - 1.0) * (b.norm() - 1.0) < 0.0 {
            let w = bisect(&gain, grid[i - 1], grid[i]);
            let li = l(w);
            let phase = li.im.atan2(li.re); // (−π, π]
                                            // The lag an extra delay may add before L reaches −1: (π + arg L) mod 2π.
            let lag = (std::f64::consts::PI + phase).rem_euclid(std::f64::consts::TAU);
            // The phase margin in (−π, π], as allmargin reports it.
            let margin = if lag > std::f64::consts::PI { lag - std::f64::consts::TAU } else { lag };
            crossovers.push(w);
            if pm.is_none_or(|(m, _)| margin < m) {
                pm = Some((margin, w));
            }
            let d = lag / w;
            if dm.is_none_or(|m| d < m) {
                dm = Some(d);
            }
        }
        // A crossing of the negative real axis.
        if a.im * b.im < 0.0 && (a.re + b.re) < 0.0 {
            let w = bisect(&imag, grid[i - 1], grid[i]);
            let li = l(w);
            if li.re < 0.0 {
                let g = 1.0 / li.norm();
                if g > 1.0 && gm.is_none_or(|(m, _)| g < m) {
                    gm = Some((g, w));
                }
                if g < 1.0 && gm_lower.is_none_or(|(m, _)| g > m) {
                    gm_lower = Some((g, w));
                }
            }
        }
    }
    LoopMargins {
        gain_margin: gm.map(|g| g.0),
        gain_margin_rad_s: gm.map(|g| g.1),
        gain_margin_lower: gm_lower.map(|g| g.0),
        gain_margin_lower_rad_s: gm_lower.map(|g| g.1),
        phase_margin_deg: pm.map(|p| p.0.to_degrees()),
        phase_margin_rad_s: pm.map(|p| p.1),
        delay_margin_s: dm,
        delay_margin_samples: match (dm, dt) {
            (Some(d), Some(t)) => Some(d / t),
            _ => None,
        },
        crossovers_rad_s: crossovers,
    }
}

/// The frequency response of the SISO system `sys` at `omega` (rad/s).
pub fn response(h: &HessenbergForm, sys: &StateSpace, omega: f64) -> Complex<f64> {
    h.eval(frequency_point(sys.time, omega))[(0, 0)]
}

/// The feedback part `K_a` of a controller `[K_r, K_a]` as a SISO system.
pub fn feedback_part(k: &StateSpace) -> StateSpace {
    let b = k.b.columns(1, 1).into_owned();
    let d = k.d.columns(1, 1).into_owned();
    StateSpace::new(k.a.clone(), b, k.c.clone(), d, k.time).expect("a column of a valid system")
}

/// The margins of the loop `L = −K_a G` of controller `k` around the first-loop system `g`
/// (same time base).
pub fn loop_margins(g: &StateSpace, k: &StateSpace) -> LoopMargins {
    let ka = feedback_part(k);
    let (hg, hk) = (HessenbergForm::new(g), HessenbergForm::new(&ka));
    let l = |w: f64| -response(&hk, &ka, w) * response(&hg, g, w);
    let omega_max = match g.time {
        TimeBase::Discrete { dt } => std::f64::consts::PI / dt * (1.0 - 1e-9),
        TimeBase::Continuous => OMEGA_MAX_CONTINUOUS,
    };
    margins_of(&l, omega_max, g.time.dt())
}

/// The margins of the loop broken at u of a multi-measurement controller `k` (1 × m, inputs
/// `[r, y_…]` in any order) around the first-loop system `g` (one input u, outputs y_…; same
/// time base): `L = −Σ_i K_i G_{reads[i]}` over the controller's inputs `i` with
/// `reads[i] = Some(output of g)`; `None` marks the reference input.
pub fn loop_margins_multi(g: &StateSpace, k: &StateSpace, reads: &[Option<usize>]) -> LoopMargins {
    debug_assert_eq!(reads.len(), k.ninputs());
    let (hg, hk) = (HessenbergForm::new(g), HessenbergForm::new(k));
    let l = |w: f64| {
        let (gv, kv) = (hg.eval(frequency_point(g.time, w)), hk.eval(frequency_point(k.time, w)));
        -reads
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.map(|o| kv[(0, i)] * gv[(o, 0)]))
            .sum::<Complex<f64>>()
    };
    let omega_max = match g.time {
        TimeBase::Discrete { dt } => std::f64::consts::PI / dt * (1.0 - 1e-9),
        TimeBase::Continuous => OMEGA_MAX_CONTINUOUS,
    };
    margins_of(&l, omega_max, g.time.dt())
}

/// `min_ω 1 / Σ_k |T_k(ω)| ΔG_k(ω)` over `omega` (module documentation: the robust margin
/// against independent errors of the measurement channels), with
/// `T_k = K_k / (1 − Σ_j K_j G₀,j)`; also where. `k` is the controller (1 × m, any time
/// base: evaluated at the physical frequency), `reads[i]` the channel controller input `i`
/// reads (`None`: the reference), `g0[c]` and `cover[c]` channel c's nominal response and
/// ΔG on the grid. A channel whose cover is not positive at a frequency adds nothing there.
pub fn robust_margin_multi(
    k: &StateSpace,
    reads: &[Option<usize>],
    omega: &[f64],
    g0: &[Vec<Complex<f64>>],
    cover: &[Vec<f64>],
) -> (f64, f64) {
    let hk = HessenbergForm::new(k);
    let nyquist = k.time.dt().map_or(f64::INFINITY, |t| std::f64::consts::PI / t);
    let mut best = (f64::INFINITY, 0.0);
    for (j, &w) in omega.iter().enumerate() {
        if w >= nyquist {
            continue;
        }
        let kv = hk.eval(frequency_point(k.time, w));
        let channels = || reads.iter().enumerate().filter_map(|(i, r)| r.map(|c| (i, c)));
        let loop_gain: Complex<f64> = channels().map(|(i, c)| kv[(0, i)] * g0[c][j]).sum();
        let s = Complex::new(1.0, 0.0) - loop_gain;
        let sum: f64 = channels()
            .filter(|&(_, c)| cover[c][j] > 0.0)
            .map(|(i, c)| (kv[(0, i)] / s).norm() * cover[c][j])
            .sum();
        if sum.is_nan() || sum <= 0.0 {
            continue;
        }
        if 1.0 / sum < best.0 {
            best = (1.0 / sum, w);
        }
    }
    best
}

/// `min_ω 1 / (|T_u(ω)| ΔG(ω))` over `omega` with `T_u = K_a/(1 − K_a G₀)`, G₀ given by its
/// response `g0` on the grid and ΔG by `cover`; also where. `k` is the controller
/// `[K_r, K_a]` (any time base: evaluated at the physical frequency).
pub fn robust_margin(
    k: &StateSpace,
    omega: &[f64],
    g0: &[Complex<f64>],
    cover: &[f64],
) -> (f64, f64) {
    let ka = feedback_part(k);
    let hk = HessenbergForm::new(&ka);
    let nyquist = k.time.dt().map_or(f64::INFINITY, |t| std::f64::consts::PI / t);
    let mut best = (f64::INFINITY, 0.0);
    for ((&w, g), &c) in omega.iter().zip(g0).zip(cover) {
        if w >= nyquist || c.is_nan() || c <= 0.0 {
            continue;
        }
        let kv = response(&hk, &ka, w);
        let tu = kv / (Complex::new(1.0, 0.0) - kv * g);
        let m = 1.0 / (tu.norm() * c);
        if m < best.0 {
            best = (m, w);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;

    #[test]
    fn damping_of_a_sampled_pole_is_that_of_the_continuous_one() {
        // s = −ζω ± jω√(1−ζ²) with ζ = 0.05, ω = 20 rad/s, sampled at 0.01 s.
        let (zeta, w, dt) = (0.05, 20.0, 0.01);
        let s = Complex::new(-zeta * w, w * (1.0f64 - zeta * zeta).sqrt());
        let d = pole_damping((s * dt).exp(), TimeBase::Discrete { dt });
        assert!((d.zeta - zeta).abs() < 1e-12 && (d.frequency_rad_s - w).abs() < 1e-9, "{d:?}");
        assert_eq!(pole_damping(Complex::new(0.5, 0.0), TimeBase::Discrete { dt }).zeta, 1.0);
        assert!(pole_damping(Complex::new(1.01, 0.0), TimeBase::Discrete { dt }).zeta < 0.0);
    }

    #[test]
    fn margins_of_an_integrator_with_delay() {
        // L(s) = (ω_c/s) e^{−sτ}: crossover at ω_c, phase margin 90° − ω_c τ, delay margin
        // π/2/ω_c − τ... measured from L: PM/ω_c = (π/2 − ω_c τ)/ω_c; phase crossover where
        // ω τ = π/2: gain margin π/(2 ω_c τ).
        let (wc, tau) = (2.0, 0.1);
        let l = |w: f64| Complex::new(0.0, -wc / w) * Complex::from_polar(1.0, -w * tau);
        let m = margins_of(&l, 1e3, None);
        let pm = 90.0 - (wc * tau).to_degrees();
        assert!((m.phase_margin_deg.unwrap() - pm).abs() < 1e-6, "{m:?}");
        let dm = (std::f64::consts::FRAC_PI_2 - wc * tau) / wc;
        assert!((m.delay_margin_s.unwrap() - dm).abs() < 1e-8, "{m:?}");
        let gm = std::f64::consts::PI / (2.0 * wc * tau);
        assert!((m.gain_margin.unwrap() - gm).abs() < 1e-6 * gm, "{m:?}");
        assert!(m.delay_margin_samples.is_none());
    }

    #[test]
    fn a_conditionally_stable_loop_has_a_lower_gain_margin() {
        // L(s) = k (s + 1)² / s³: arg L = 2 atan ω − 270° passes −180° once, at ω = 1, where
        // |L| = 2k. k = 2: |L| = 4 there, so a gain reduction to 1/4 reaches −1 (lower
        // margin 0.25) and no increase does (no upper margin).
        let l = |w: f64| {
            let s = Complex::new(0.0, w);
            (s + 1.0) * (s + 1.0) * 2.0 / (s * s * s)
        };
        let m = margins_of(&l, 1e3, None);
        assert!(m.gain_margin.is_none(), "{m:?}");
        let (g, w) = (m.gain_margin_lower.unwrap(), m.gain_margin_lower_rad_s.unwrap());
        assert!((g - 0.25).abs() < 1e-9 && (w - 1.0).abs() < 1e-9, "{m:?}");
        // k = 1/4: |L| = 1/2 at the crossing, an upper margin of 2 and no lower one.
        let l = |w: f64| l(w) / 8.0;
        let m = margins_of(&l, 1e3, None);
        assert!((m.gain_margin.unwrap() - 2.0).abs() < 1e-9 && m.gain_margin_lower.is_none());
    }

    /// A first-loop system of one state with two outputs and a 1 × 3 controller of gains.
    fn two_channel_loop(k: [f64; 3]) -> (StateSpace, StateSpace) {
        let t = TimeBase::Discrete { dt: 0.01 };
        let g = StateSpace::new(
            Mat::from_element(1, 1, 0.5),
            Mat::from_element(1, 1, 1.0),
            Mat::from_row_slice(2, 1, &[1.0, 0.4]),
            Mat::zeros(2, 1),
            t,
        )
        .unwrap();
        (g, StateSpace::gain(Mat::from_row_slice(1, 3, &k), t).unwrap())
    }

    #[test]
    fn multi_measurement_margins_reduce_to_the_camera_only_ones() {
        // Controller inputs [r, y_0, y_1] with zero gain on y_1: the camera-only loop.
        let (g, k3) = two_channel_loop([0.3, -0.3, 0.0]);
        let g0 = StateSpace::new(
            g.a.clone(),
            g.b.clone(),
            g.c.rows(0, 1).into_owned(),
            g.d.rows(0, 1).into_owned(),
            g.time,
        )
        .unwrap();
        let k2 = StateSpace::gain(Mat::from_row_slice(1, 2, &[0.3, -0.3]), g.time).unwrap();
        let reads = [None, Some(0), Some(1)];
        let (a, b) = (loop_margins_multi(&g, &k3, &reads), loop_margins(&g0, &k2));
        let close = |x: Option<f64>, y: Option<f64>| match (x, y) {
            (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * y.abs().max(1.0),
            (None, None) => true,
            _ => false,
        };
        assert!(close(a.gain_margin, b.gain_margin), "{a:?} vs {b:?}");
        assert!(close(a.phase_margin_deg, b.phase_margin_deg), "{a:?} vs {b:?}");
        // The robust margin with one channel covered is the camera-only one.
        let omega: Vec<f64> = (1..200).map(|i| i as f64 * 1.5).collect();
        let resp = |row: usize| -> Vec<Complex<f64>> {
            let h = HessenbergForm::new(&g);
            omega.iter().map(|&w| h.eval(frequency_point(g.time, w))[(row, 0)]).collect()
        };
        let (r0, r1) = (resp(0), resp(1));
        let cover0: Vec<f64> = omega.iter().map(|w| 0.1 + 0.001 * w).collect();
        let zero = vec![0.0; omega.len()];
        let multi =
            robust_margin_multi(&k3, &reads, &omega, &[r0.clone(), r1], &[cover0.clone(), zero]);
        let single = robust_margin(&k2, &omega, &r0, &cover0);
        assert!((multi.0 - single.0).abs() <= 1e-12 * single.0, "{multi:?} vs {single:?}");
        assert_eq!(multi.1, single.1);
    }

    #[test]
    fn the_column_condition_is_exact_for_aligned_channel_errors() {
        // Static loop: G₀ = [1; 0.4] (at DC of a gain system), K = [0, −0.5, −0.5]:
        // S = 1/(1 + 0.5 + 0.2) = 1/1.7, T = [−0.5, −0.5]/1.7. With covers [a, b] the margin
        // is 1/((0.5 a + 0.5 b)/1.7); errors Δ_k = −m ΔG_k (phases aligned with −T_k) at that
        // m put the closed-loop pole at 1: 1 − K(G₀ + Δ) = 0.
        let t = TimeBase::Discrete { dt: 0.01 };
        let k = StateSpace::gain(Mat::from_row_slice(1, 3, &[0.0, -0.5, -0.5]), t).unwrap();
        let (a, b) = (0.3, 0.8);
        let g0 = [vec![Complex::new(1.0, 0.0)], vec![Complex::new(0.4, 0.0)]];
        let (m, _) =
            robust_margin_multi(&k, &[None, Some(0), Some(1)], &[1e-3], &g0, &[vec![a], vec![b]]);
        let expected = 1.7 / (0.5 * a + 0.5 * b);
        assert!((m - expected).abs() <= 4.0 * f64::EPSILON * expected, "{m} vs {expected}");
        let ret = 1.0 + 0.5 * (1.0 - m * a) + 0.5 * (0.4 - m * b);
        assert!(ret.abs() <= 8.0 * f64::EPSILON * expected, "{ret}");
    }

    #[test]
    fn loop_margins_of_a_delayed_proportional_loop() {
        // G = one-sample delay, K = [k, −k]: L = k z⁻¹, |L| = k < 1: no gain crossover;
        // phase crossover at ω = π/T where L = −k: gain margin 1/k.
        let t = TimeBase::Discrete { dt: 0.01 };
        let g = StateSpace::new(
            Mat::from_element(1, 1, 0.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            t,
        )
        .unwrap();
        let k = StateSpace::gain(Mat::from_row_slice(1, 2, &[0.5, -0.5]), t).unwrap();
        let m = loop_margins(&g, &k);
        assert!(m.phase_margin_deg.is_none() && m.crossovers_rad_s.is_empty(), "{m:?}");
        // The phase reaches −180° only at the Nyquist frequency, the grid's end.
        let k2 = StateSpace::gain(Mat::from_row_slice(1, 2, &[2.0, -2.0]), t).unwrap();
        assert!(loop_margins(&g, &k2).phase_margin_deg.is_none());
    }
}
