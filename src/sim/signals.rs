//! Reference signals: identification (chapter 5.1.1), its validation version, the y "var"
//! motion of Table 5.1 and the two test signals of Fig. 4.3.
//!
//! - Identification: a random block (binary) signal `b(t) = ±A` (the sign drawn anew at each
//!   tick of a clock) through the band-pass `s/(s+ω_c)²`, for the block part; after it `b = 0`
//!   (the filter's output decays smoothly) and a sine sweeps linearly from ω1 to ω2 with
//!   amplitude `min(A_s, a_max/ω(t)²)` (so |r̈| ≲ a_max), faded in and out with raised cosines
//!   so that the reversed signal also starts at rest. The filter is discretised exactly
//!   (the block signal is piecewise constant on the sample grid): with `e = exp(−ω_c T)`,
//!   the states `z1 = b/(s+ω_c)`, `z2 = b/(s+ω_c)²` obey `z⁺ = e [[1, 0], [T, 1]] z +
//!   [(1−e)/ω_c, (1 − e(1+ω_c T))/ω_c²] b`, and `r = z1 − ω_c z2`.
//! - Validation: `r_val(t) = −r(T_end − t)` (time- and sign-reversed), sample by sample.
//! - y "var": `y_r = A sign(sin ωt) sqrt(|sin ωt|)`.
//! - Tests: sine `A sin(ωt)` and sweep ω1 → ω2 (linear in time, amplitude
//!   `min(A, a_max/ω²)`), both multiplied by `½(1 − cos(π t / t_ramp))` over the first
//!   `t_ramp` seconds.
//!
//! References: thesis sections 4.3 (Fig. 4.3) and 5.1.1 (Fig. 5.1, Table 5.1);
//! plant-model.md ("Signals").

use crate::sim::plant::{IdentSignal, LegsSignal, TestSignals, YVar};
use crate::sim::prng::Rng;
use std::f64::consts::PI;

/// Number of samples of a signal of `duration_s` at `dt`: `round(duration / dt)`.
pub fn sample_count(duration_s: f64, dt: f64) -> usize {
    (duration_s / dt).round().max(1.0) as usize
}

/// `½(1 − cos(π t / t_ramp))` for `t < t_ramp`, else 1.
pub fn raised_cosine(t: f64, t_ramp: f64) -> f64 {
    if t >= t_ramp || t_ramp <= 0.0 {
        1.0
    } else if t <= 0.0 {
        0.0
    } else {
        0.5 * (1.0 - (PI * t / t_ramp).cos())
    }
}

/// The linear sweep's phase and instantaneous frequency at `t` of a sweep of length `span`.
fn sweep_phase(t: f64, span: f64, w1: f64, w2: f64) -> (f64, f64) {
    let phase = w1 * t + (w2 - w1) * t * t / (2.0 * span);
    let omega = w1 + (w2 - w1) * t / span;
    (phase, omega)
}

/// The identification reference (estimation data), `n` samples at `dt`, block signs from
/// `seed`.
pub fn ident(s: &IdentSignal, dt: f64, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let w = s.omega_c_rad_s;
    let e = (-w * dt).exp();
    let g1 = (1.0 - e) / w;
    let g2 = (1.0 - e * (1.0 + w * dt)) / (w * w);
    let clock = ((s.block_clock_s / dt).round() as usize).max(1);
    let block_samples = (s.block_part_s / dt).round() as usize;
    let sweep_start = block_samples as f64 * dt;
    let sweep_span = n as f64 * dt - sweep_start;
    let (mut z1, mut z2) = (0.0, 0.0);
    let mut b = 0.0;
    // The optional low-pass ω_f/(s+ω_f) on the block signal, exact for the held blocks.
    let lowpass = s.block_lowpass_rad_s.map(|wf| (-wf * dt).exp());
    let mut b_f = 0.0;
    let mut r = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        let mut value = z1 - w * z2;
        if k >= block_samples && sweep_span > 0.0 {
            let tau = t - sweep_start;
            let (phase, omega) = sweep_phase(tau, sweep_span, s.sweep_from_rad_s, s.sweep_to_rad_s);
            let amp = s.sweep_amplitude_m.min(s.sweep_accel_max_m_s2 / (omega * omega));
            let fade = raised_cosine(tau, s.fade_s) * raised_cosine(sweep_span - tau, s.fade_s);
            value += amp * fade * phase.sin();
        }
        r.push(value);
        if k < block_samples {
            if k % clock == 0 {
                b = s.block_amplitude_m_per_s * rng.sign();
            }
        } else {
            b = 0.0;
        }
        // The band-pass is driven by the (filtered) block value held over the sample; the
        // low-pass's own output is sampled, a first-order-hold error of O(ω_f T) that the
        // 30 ms clock makes irrelevant.
        let drive = match lowpass {
            Some(ef) => {
                b_f = ef * b_f + (1.0 - ef) * b;
                b_f
            }
            None => b,
        };
        let z1_new = e * z1 + g1 * drive;
        z2 = e * (dt * z1 + z2) + g2 * drive;
        z1 = z1_new;
    }
    r
}

/// The band-passed block signal `b/(s+ω_c)² · s` of [`ident`], `n` samples, with an optional
/// first-order low-pass `ω_f/(s+ω_f)` on the blocks (exact for held blocks).
fn band_passed_blocks(
    amplitude: f64,
    clock_s: f64,
    omega_c: f64,
    lowpass: Option<f64>,
    dt: f64,
    n: usize,
    seed: u64,
) -> Vec<f64> {
    let p = IdentSignal {
        duration_s: n as f64 * dt,
        block_part_s: n as f64 * dt,
        block_amplitude_m_per_s: amplitude,
        block_clock_s: clock_s,
        omega_c_rad_s: omega_c,
        sweep_from_rad_s: 1.0,
        sweep_to_rad_s: 1.0,
        sweep_amplitude_m: 0.0,
        sweep_accel_max_m_s2: 1.0,
        fade_s: 0.0,
        block_lowpass_rad_s: lowpass,
    };
    ident(&p, dt, n, seed)
}

/// The identification reference in legs of one direction ([`LegsSignal`]), `n` samples at
/// `dt`; `two_loop` applies the signal's low-pass for a second loop to the blocks. The
/// triangle starts at 0 moving up (so the fade-in does not reverse it); its velocity turns
/// as `±v cos(π s)`, s the fraction of the turn, from the sample the position passes
/// ±amplitude (it overshoots by `v·reversal_s/π`).
pub fn legs(s: &LegsSignal, dt: f64, n: usize, seed: u64, two_loop: bool) -> Vec<f64> {
    let lowpass = if two_loop { s.block_lowpass_two_loop_rad_s } else { None };
    let e = band_passed_blocks(
        s.block_amplitude_m_per_s,
        s.block_clock_s,
        s.omega_c_rad_s,
        lowpass,
        dt,
        n,
        seed,
    );
    let (a, t_rev) = (s.amplitude_m, s.reversal_s);
    let speeds = &s.velocities_m_per_s;
    let mut leg = 0;
    let mut x = 0.0;
    let mut dir = 1.0;
    let mut t_turn = f64::INFINITY; // time since the turn began (∞: on a leg)
    let end = n as f64 * dt;
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let fade = raised_cosine(t, s.fade_s) * raised_cosine(end - dt - t, s.fade_s);
            let r = fade * (x + e[k]);
            let v0 = speeds[leg % speeds.len()];
            let v1 = speeds[(leg + 1) % speeds.len()];
            // Through a turn the velocity goes from +v0 to −v1 (directions dir, −dir).
            let v = if t_turn < t_rev {
                let c = (PI * t_turn / t_rev).cos();
                dir * (0.5 * (v0 + v1) * c + 0.5 * (v0 - v1))
            } else {
                dir * v0
            };
            x += v * dt;
            if t_turn < t_rev {
                t_turn += dt;
                if t_turn >= t_rev {
                    dir = -dir;
                    leg += 1;
                    t_turn = f64::INFINITY;
                }
            } else if (dir > 0.0 && x >= a) || (dir < 0.0 && x <= -a) {
                t_turn = 0.0;
            }
            r
        })
        .collect()
}

/// The time- and sign-reversed signal `r_val[k] = −r[n−1−k]`.
pub fn reversed(r: &[f64]) -> Vec<f64> {
    r.iter().rev().map(|v| -v).collect()
}

/// The y "var" motion, `n` samples.
pub fn y_var(v: &YVar, dt: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let s = (v.omega_rad_s * k as f64 * dt).sin();
            v.amplitude_m * s.signum() * s.abs().sqrt()
        })
        .collect()
}

/// Test signal 1: the sine with the raised-cosine start, `n` samples.
pub fn test_sine(s: &TestSignals, dt: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            s.sine_amplitude_m * raised_cosine(t, s.ramp_s) * (s.sine_omega_rad_s * t).sin()
        })
        .collect()
}

/// Test signal 2: the acceleration-limited sweep with the raised-cosine start, `n` samples.
pub fn test_sweep(s: &TestSignals, dt: f64, n: usize) -> Vec<f64> {
    let span = n as f64 * dt;
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let (phase, omega) = sweep_phase(t, span, s.sweep_from_rad_s, s.sweep_to_rad_s);
            let amp = s.sweep_amplitude_m.min(s.sweep_accel_max_m_s2 / (omega * omega));
            amp * raised_cosine(t, s.ramp_s) * phase.sin()
        })
        .collect()
}

/// `r` delayed by `delay_s` (rounded to samples), zero before it starts.
pub fn delayed(r: &[f64], delay_s: f64, dt: f64) -> Vec<f64> {
    let d = (delay_s / dt).round() as usize;
    (0..r.len()).map(|k| if k >= d { r[k - d] } else { 0.0 }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::dynamics::tests::default_plant;

    #[test]
    fn the_block_filter_is_exact() {
        // One block of amplitude A from t = 0: r(t) = A t e^{−ω_c t} exactly (the step
        // response of s/(s+ω_c)² to A/s is A t e^{−ω_c t}).
        let p = default_plant();
        let mut s = p.signals.ident_x.clone();
        s.block_clock_s = 100.0;
        s.block_part_s = 10.0;
        s.duration_s = 10.0;
        let r = ident(&s, 0.01, 1000, 7);
        let a = r[500] / (5.0 * (-5.0f64).exp());
        assert!((a.abs() - s.block_amplitude_m_per_s).abs() < 1e-12, "{a}");
        for (k, &v) in r.iter().enumerate() {
            let t = k as f64 * 0.01;
            // 1000 steps of the recursion, each rounding ≈ ε relative: ≤ 1000 ε · A.
            assert!((v - a * t * (-t).exp()).abs() < 1000.0 * f64::EPSILON * a.abs(), "t = {t}");
        }
    }

    #[test]
    fn the_two_loop_block_signal_has_a_continuous_velocity() {
        // The one-loop block signal steps its velocity by up to 2 A at a clock tick; the
        // low-pass ω_f/(s+ω_f) makes the velocity continuous: its change per sample is at
        // most 2 A (1 − e^{−ω_f T}) ≈ 2 A ω_f T.
        let p = default_plant();
        let one = &p.signals.ident_x;
        let two = p.signals.ident_x_two_loop.as_ref().expect("the default plant has one");
        let wf = two.block_lowpass_rad_s.expect("with a low-pass");
        let (dt, n) = (0.01, 2500);
        let accel = |r: &[f64]| {
            (2..n).map(|k| (r[k] - 2.0 * r[k - 1] + r[k - 2]).abs() / dt).fold(0.0, f64::max)
        };
        let dv_one = accel(&ident(one, dt, n, 3));
        let dv_two = accel(&ident(two, dt, n, 3));
        // One loop: velocity steps of about 2 · 0.75 m/s (less what ω_c takes in one sample).
        assert!(dv_one > 1.0, "{dv_one}");
        let limit = 2.0 * two.block_amplitude_m_per_s * (1.0 - (-wf * dt).exp()) * 1.1;
        assert!(dv_two <= limit, "{dv_two} > {limit}");
        assert_eq!(two.duration_s, one.duration_s);
    }

    #[test]
    fn ident_reference_stays_in_range_and_reverses() {
        let p = default_plant();
        let s = &p.signals.ident_x;
        let n = sample_count(s.duration_s, 0.01);
        assert_eq!(n, 5000);
        let r = ident(s, 0.01, n, 1);
        let peak = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        // plant-model.md: |x_r| ≤ 0.3 m (block part) and sweep amplitude ≤ 0.3 m.
        assert!(peak <= 0.35, "{peak}");
        assert_eq!(r[0], 0.0);
        let v = reversed(&r);
        assert_eq!(v[0], -r[n - 1]);
        // The sweep is faded out: the last sample is one 10 ms step from zero amplitude.
        assert!(v[0].abs() < 1e-5, "{}", v[0]);
        assert_ne!(ident(s, 0.01, n, 2), r);
    }

    #[test]
    fn test_signals_start_smoothly() {
        let p = default_plant();
        let s = &p.signals.test;
        let r = test_sine(s, 0.01, 1200);
        // First difference at the start ≪ the 5.5 mm/sample of an unramped start.
        assert!((r[1] - r[0]).abs() < 1e-5, "{}", r[1]);
        assert!((r[600] - 0.2 * (2.75f64 * 6.0).sin()).abs() < 1e-15);
        let w = test_sweep(s, 0.01, 1200);
        assert!(w.iter().all(|v| v.abs() <= 0.2));
        let d = delayed(&r, 1.0, 0.01);
        assert_eq!(d[99], 0.0);
        assert_eq!(d[150], r[50]);
        let y = y_var(&p.signals.y_var, 0.01, 1000);
        assert!((y[157] - 0.25 * (1.57f64).sin().sqrt()).abs() < 1e-15);
        assert!(y.iter().all(|v| v.abs() <= 0.25));
    }
}
