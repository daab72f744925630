//! The stability verdict of a nonlinear run.
//!
//! Definition. The test signal is followed by a hold: the reference comes to rest and stays
//! there for the rest of `hold_s` seconds. A signal that ends while moving (the sweep) is
//! brought to rest smoothly, its velocity falling as a raised cosine at most
//! [`STOP_DECELERATION`] (the test signals' own acceleration limit), so that the hold does not
//! begin with a velocity step that would saturate the motor. A run is **stable** when
//! 1. the simulation did not diverge and the tracking error `|r − a_e|` never exceeded
//!    `bound_m` (bounded response: the table's travel), and
//! 2. during the last `window_s` seconds of the hold, the end-effector moved by at most
//!    `oscillation_m` peak to peak (no sustained or growing oscillation).
//!
//! 3. while it moves, the force did not bang between its limits and the error's fast part
//!    did not build up ([`judge_motion`]: [`Verdict::Saturating`], [`Verdict::Growing`]).
//!
//! Why this works on this machine: Coulomb friction makes a stable loop come to rest (it
//! sticks) within a few time constants of the slowest closed-loop pole — the first loop's
//! 3 rad/s pair with β = 0.7 settles in ≈ 2 s — while a loop with an unstable linearisation
//! or a limit cycle keeps moving. The quantiser and the noise move the *measured* position,
//! not the true one, so the true position `a_e` is used. Default tolerances: a hold of 6 s,
//! the last 2 s judged, 1 mm peak to peak (7 camera quanta), the bound 1 m.

/// The share of the last second's fast error that its unexplained part must reach to be a
/// growing oscillation of the loop's own ([`judge_motion`]). Measured on the sweep at
/// k = 4.6 kN/m, y = −0.25 m: the forced response's residue was at most 5 % of the fast error
/// with both loops (masses ×1.25, the default controllers) and 20 % for the default plant's
/// first loop alone with the record cut at the end of the test (the edge the hold now
/// removes); an oscillation of the loop's own is judged once it is a quarter.
pub const OWN_SHARE: f64 = 0.25;

/// Peak deceleration (m/s²) of the smooth stop that starts the hold: the 3 m/s² acceleration
/// bound of the test sweep (plant-model.md, tests).
pub const STOP_DECELERATION: f64 = 3.0;

/// Extends a reference by `n` samples of period `dt` that bring it to rest: its final
/// velocity `v₀` (backward difference) falls as `v₀ ½(1 + cos(π t/τ))` over
/// `τ = max(0.2 s, π|v₀| / (2 a))` (peak deceleration `a` = [`STOP_DECELERATION`]), travelling
/// `v₀ τ/2` further, and then the reference stays where it stopped.
pub fn extend_with_stop(r: &mut Vec<f64>, n: usize, dt: f64) {
    let Some(&last) = r.last() else { return };
    let v0 = if r.len() >= 2 { (last - r[r.len() - 2]) / dt } else { 0.0 };
    let tau = (std::f64::consts::PI * v0.abs() / (2.0 * STOP_DECELERATION)).max(0.2);
    r.extend((1..=n).map(|k| {
        let t = (k as f64 * dt).min(tau);
        last + 0.5 * v0 * (t + tau / std::f64::consts::PI * (std::f64::consts::PI * t / tau).sin())
    }));
}

/// The verdict on one axis of one run.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Bounded and at rest at the end of the hold.
    Stable {
        /// Peak-to-peak motion in the judged window (m).
        final_motion_m: f64,
    },
    /// The simulator's state left any physical range.
    Diverged {
        /// When (s).
        t_s: f64,
    },
    /// The tracking error exceeded the bound.
    Unbounded {
        /// The largest error (m).
        max_error_m: f64,
        /// When it first exceeded the bound (s).
        t_s: f64,
    },
    /// Still moving at the end of the hold: a growing or sustained oscillation.
    Oscillating {
        /// Peak-to-peak motion in the judged window (m).
        final_motion_m: f64,
    },
    /// While moving, the force banged between its limits: a limit cycle through the
    /// actuator's saturation (the linear loop may be stable and the hold at rest).
    Saturating {
        /// Share of the test signal's samples at a force limit.
        clipped_share: f64,
        /// Changes between the two limits (+F_max ↔ −F_max) over the test signal.
        limit_reversals: usize,
    },
    /// While moving, the tracking error's fast part grew: an oscillation building up.
    Growing {
        /// RMS of the error's fast part in the last second over its median per-second RMS.
        ratio: f64,
        /// Its RMS in the last second of the test signal (m).
        last_rms_m: f64,
    },
}

impl Verdict {
    /// True for [`Verdict::Stable`].
    pub fn is_stable(&self) -> bool {
        matches!(self, Verdict::Stable { .. })
    }
}

/// The verdict of a run while it moves (before the hold), from the applied force `f` at the
/// limit `limit` and the tracking error `e = r − a_e` over the test signal's `n` samples:
/// `r` and `e` may run on past the test (the hold): the first `n` samples are judged.
/// [`Verdict::Saturating`] when the force sits at a limit in more than
/// `opts.max_clipped_share` of the samples or changes between the two limits
/// `opts.max_limit_reversals` times or more (bang-bang, a limit cycle through the
/// saturation); [`Verdict::Growing`] when the RMS of the error's own oscillation in the last
/// second exceeds `opts.growth_ratio` times its median over the seconds of the test and
/// `opts.growth_min_m`; None otherwise.
///
/// The error's own oscillation is what the reference does not explain: the fast part of the
/// error (the error less its moving average over `opts.fast_window_s`) less, in each second,
/// its least-squares projection on `[1, r_f, ṙ_f]` (`r_f` the reference's fast part). Over a
/// second the test signals are close to one sinusoid, and any linear response to a sinusoid
/// is a combination of it and its derivative: a sweep's tracking error, which grows with its
/// frequency as the sensitivity does, is the forced response and is taken out, while a loop
/// oscillating at a frequency of its own (a mode losing its damping) is left in. The growth
/// counts only when the unexplained part is at least [`OWN_SHARE`] of the last second's fast
/// error (a non-linear forced response leaves a residue in proportion to itself).
pub fn judge_motion(
    f: &[f64],
    limit: f64,
    r: &[f64],
    e: &[f64],
    n: usize,
    dt: f64,
    opts: &VerdictOptions,
) -> Option<Verdict> {
    // The moving averages run over the whole record (the hold included), so that the last
    // second of the test is filtered like the others and not at the record's edge.
    let len = e.len().min(r.len());
    let n = n.min(f.len()).min(len);
    if n == 0 {
        return None;
    }
    let at = |v: f64| {
        if v >= limit * (1.0 - 1e-12) {
            1
        } else if v <= -limit * (1.0 - 1e-12) {
            -1
        } else {
            0
        }
    };
    let mut clipped = 0usize;
    let mut reversals = 0usize;
    let mut last = 0;
    for &v in &f[..n] {
        let a = at(v);
        if a != 0 {
            clipped += 1;
            if last != 0 && a != last {
                reversals += 1;
            }
            last = a;
        }
    }
    let share = clipped as f64 / n as f64;
    if share > opts.max_clipped_share || reversals >= opts.max_limit_reversals {
        return Some(Verdict::Saturating { clipped_share: share, limit_reversals: reversals });
    }
    // The fast part of the error and its RMS per second.
    let w = ((opts.fast_window_s / dt).round() as usize).max(1);
    let sec = ((1.0 / dt).round() as usize).max(1);
    if n < 3 * sec {
        return None;
    }
    let fast = |x: &[f64]| -> Vec<f64> {
        let mut prefix = vec![0.0; len + 1];
        for k in 0..len {
            prefix[k + 1] = prefix[k] + x[k];
        }
        (0..n)
            .map(|k| {
                let (lo, hi) = (k.saturating_sub(w / 2), (k + w / 2 + 1).min(len));
                x[k] - (prefix[hi] - prefix[lo]) / (hi - lo) as f64
            })
            .collect()
    };
    let (e_fast, r_fast) = (fast(e), fast(r));
    let rms_of = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
    let mut rms: Vec<f64> = (0..n / sec)
        .map(|c| {
            let span = c * sec..(c + 1) * sec;
            rms_of(&unexplained(&e_fast[span.clone()], &r_fast[span], dt))
        })
        .collect();
    let last_rms = *rms.last()?;
    // A forced response that is not quite linear (friction at the reversals, a sweep's
    // frequency moving within the second) leaves a residue in proportion to it; an
    // oscillation of the loop's own is judged once it is a fair share of the fast error.
    let last_fast = rms_of(&e_fast[(n / sec - 1) * sec..(n / sec) * sec]);
    if last_rms < OWN_SHARE * last_fast {
        return None;
    }
    rms.sort_by(f64::total_cmp);
    let median = rms[rms.len() / 2];
    if last_rms > opts.growth_min_m && last_rms > opts.growth_ratio * median {
        return Some(Verdict::Growing {
            ratio: last_rms / median.max(f64::MIN_POSITIVE),
            last_rms_m: last_rms,
        });
    }
    None
}

/// `y` less its least-squares projection on `[1, x, ẋ]` (ẋ by central differences, one-sided
/// at the ends), by modified Gram–Schmidt; a regressor that the previous ones already span
/// (a reference at rest) is skipped.
fn unexplained(y: &[f64], x: &[f64], dt: f64) -> Vec<f64> {
    let m = y.len();
    let dx: Vec<f64> = (0..m)
        .map(|k| {
            let (lo, hi) = (k.saturating_sub(1), (k + 1).min(m - 1));
            if hi > lo {
                (x[hi] - x[lo]) / ((hi - lo) as f64 * dt)
            } else {
                0.0
            }
        })
        .collect();
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for mut v in [vec![1.0; m], x.to_vec(), dx] {
        let norm0 = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        for q in &basis {
            let c: f64 = q.iter().zip(&v).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(q).for_each(|(a, b)| *a -= c * b);
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        // Below this the column is the previous ones' up to rounding (m ε of its own norm).
        if norm > 1e3 * m as f64 * f64::EPSILON * norm0 && norm > 0.0 {
            v.iter_mut().for_each(|a| *a /= norm);
            basis.push(v);
        }
    }
    let mut out = y.to_vec();
    for q in &basis {
        let c: f64 = q.iter().zip(&out).map(|(a, b)| a * b).sum();
        out.iter_mut().zip(q).for_each(|(a, b)| *a -= c * b);
    }
    out
}

/// Parameters of the verdict (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct VerdictOptions {
    /// Length of the hold appended to the test signal (s).
    pub hold_s: f64,
    /// The judged window at the end of the hold (s).
    pub window_s: f64,
    /// Peak-to-peak motion allowed in the window (m).
    pub oscillation_m: f64,
    /// Largest tracking error of a bounded response (m).
    pub bound_m: f64,
    /// Largest share of the test samples at a force limit ([`judge_motion`]).
    pub max_clipped_share: f64,
    /// Changes between the two force limits that make a limit cycle.
    pub max_limit_reversals: usize,
    /// Window of the moving average the error's fast part is taken against (s).
    pub fast_window_s: f64,
    /// Growth of the fast part's RMS (last second over the median second) that is an
    /// oscillation building up.
    pub growth_ratio: f64,
    /// The least RMS of the fast part in the last second for a growth to count (m).
    pub growth_min_m: f64,
}

impl Default for VerdictOptions {
    fn default() -> Self {
        VerdictOptions {
            hold_s: 6.0,
            window_s: 2.0,
            oscillation_m: 1e-3,
            bound_m: 1.0,
            max_clipped_share: 0.1,
            max_limit_reversals: 6,
            fast_window_s: 0.5,
            growth_ratio: 4.0,
            growth_min_m: 2e-3,
        }
    }
}

/// Judges one axis from its reference `r` and true position `a_e` (samples at `dt`),
/// the whole run including the hold.
pub fn judge(r: &[f64], a_e: &[f64], dt: f64, opts: &VerdictOptions) -> Verdict {
    let n = r.len().min(a_e.len());
    for k in 0..n {
        let e = (r[k] - a_e[k]).abs();
        if !e.is_finite() {
            return Verdict::Diverged { t_s: k as f64 * dt };
        }
        if e > opts.bound_m {
            let max_error_m = (k..n).map(|j| (r[j] - a_e[j]).abs()).fold(e, f64::max);
            return Verdict::Unbounded { max_error_m, t_s: k as f64 * dt };
        }
    }
    let w = ((opts.window_s / dt).round() as usize).clamp(1, n.max(1));
    let tail = &a_e[n.saturating_sub(w)..n];
    let (lo, hi) =
        tail.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let final_motion_m = if tail.is_empty() { 0.0 } else { hi - lo };
    if final_motion_m > opts.oscillation_m {
        Verdict::Oscillating { final_motion_m }
    } else {
        Verdict::Stable { final_motion_m }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hold_stops_a_moving_reference_smoothly() {
        // A ramp at 0.5 m/s (the sweep's end velocity): no velocity step into the hold, peak
        // deceleration ≤ 3 m/s² (plus O(dt) from the differences), at rest after
        // τ = π·0.5/6 ≈ 0.262 s, 0.5·τ/2 ≈ 0.0654 m further on.
        let dt = 0.01;
        let mut r: Vec<f64> = (0..100).map(|k| 0.5 * k as f64 * dt).collect();
        let end = *r.last().unwrap();
        extend_with_stop(&mut r, 600, dt);
        assert_eq!(r.len(), 700);
        let v: Vec<f64> = r.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
        assert!((v[99] - 0.5).abs() < 0.01, "velocity step into the hold: {}", v[99]);
        let a_max = v.windows(2).map(|w| ((w[1] - w[0]) / dt).abs()).fold(0.0, f64::max);
        assert!(a_max <= STOP_DECELERATION * 1.05, "{a_max}");
        let tau = std::f64::consts::PI * 0.5 / (2.0 * STOP_DECELERATION);
        let rest = end + 0.5 * 0.5 * tau;
        assert!(r[130..].iter().all(|&x| (x - rest).abs() < 1e-12), "{} vs {rest}", r[699]);
        // A reference at rest stays where it is.
        let mut still = vec![0.1; 10];
        extend_with_stop(&mut still, 5, dt);
        assert!(still.iter().all(|&x| x == 0.1));
    }

    #[test]
    fn decaying_growing_and_sustained_oscillations() {
        let dt = 0.01;
        let n = 800;
        let r = vec![0.0; n];
        let t = |k: usize| k as f64 * dt;
        let decaying: Vec<f64> =
            (0..n).map(|k| 0.1 * (-2.0 * t(k)).exp() * (5.0 * t(k)).sin()).collect();
        let sustained: Vec<f64> = (0..n).map(|k| 0.01 * (20.0 * t(k)).sin()).collect();
        let growing: Vec<f64> =
            (0..n).map(|k| 1e-3 * (0.5 * t(k)).exp() * (20.0 * t(k)).sin()).collect();
        let o = VerdictOptions::default();
        assert!(judge(&r, &decaying, dt, &o).is_stable());
        assert!(matches!(judge(&r, &sustained, dt, &o), Verdict::Oscillating { .. }));
        assert!(matches!(judge(&r, &growing, dt, &o), Verdict::Oscillating { .. }));
        let mut runaway = vec![0.0; n];
        runaway[500] = 2.0;
        assert!(
            matches!(judge(&r, &runaway, dt, &o), Verdict::Unbounded { t_s, .. } if (t_s - 5.0).abs() < 1e-12)
        );
        runaway[400] = f64::NAN;
        assert!(matches!(judge(&r, &runaway, dt, &o), Verdict::Diverged { .. }));
    }

    #[test]
    fn a_sweep_whose_tracking_error_grows_with_frequency_is_not_a_growing_oscillation() {
        // A 1 → 6 rad/s chirp and an error that is its forced response through a first-order
        // lag whose gain grows with the frequency (|e/r| = ω/10): the error grows eightfold,
        // its fast part is all explained by r and ṙ.
        let dt = 0.01;
        let n = 1200;
        let phase = |t: f64| t + 2.5 * t * t / 12.0; // ω(t) = 1 + 5 t / 12
        let r: Vec<f64> = (0..n).map(|k| 0.2 * phase(k as f64 * dt).sin()).collect();
        let e: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let w = 1.0 + 5.0 * t / 12.0;
                0.2 * w / 10.0 * (phase(t) + 0.3).sin()
            })
            .collect();
        let f = vec![0.0; n];
        let o = VerdictOptions::default();
        assert_eq!(judge_motion(&f, 100.0, &r, &e, n, dt, &o), None);
        // The same error with a 24 rad/s oscillation building up in the last seconds is one.
        let own: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                e[k] + 2e-4 * (0.6 * t).exp() * (24.0 * t).sin()
            })
            .collect();
        assert!(
            matches!(judge_motion(&f, 100.0, &r, &own, n, dt, &o), Some(Verdict::Growing { .. })),
            "{:?}",
            judge_motion(&f, 100.0, &r, &own, n, dt, &o)
        );
    }
}
