//! The stability verdict of a nonlinear run.
//!
//! Definition. The test signal is followed by a hold: the reference stays at its final value
//! for `hold_s` seconds. A run is **stable** when
//! 1. the simulation did not diverge and the tracking error `|r − a_e|` never exceeded
//!    `bound_m` (bounded response: the table's travel), and
//! 2. during the last `window_s` seconds of the hold, the end-effector moved by at most
//!    `oscillation_m` peak to peak (no sustained or growing oscillation).
//!
//! Why this works on this machine: Coulomb friction makes a stable loop come to rest (it
//! sticks) within a few time constants of the slowest closed-loop pole — the first loop's
//! 3 rad/s pair with β = 0.7 settles in ≈ 2 s — while a loop with an unstable linearisation
//! or a limit cycle keeps moving. The quantiser and the noise move the *measured* position,
//! not the true one, so the true position `a_e` is used. Default tolerances: a hold of 6 s,
//! the last 2 s judged, 1 mm peak to peak (7 camera quanta), the bound 1 m.

use serde::Serialize;

/// The verdict on one axis of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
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
}

impl Verdict {
    /// True for [`Verdict::Stable`].
    pub fn is_stable(&self) -> bool {
        matches!(self, Verdict::Stable { .. })
    }
}

/// Parameters of the verdict (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerdictOptions {
    /// Length of the hold appended to the test signal (s).
    pub hold_s: f64,
    /// The judged window at the end of the hold (s).
    pub window_s: f64,
    /// Peak-to-peak motion allowed in the window (m).
    pub oscillation_m: f64,
    /// Largest tracking error of a bounded response (m).
    pub bound_m: f64,
}

impl Default for VerdictOptions {
    fn default() -> Self {
        VerdictOptions { hold_s: 6.0, window_s: 2.0, oscillation_m: 1e-3, bound_m: 1.0 }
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
}
