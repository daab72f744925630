//! Detrending, the anti-alias low-pass filter and decimation (cf. MATLAB `detrend`,
//! `decimate`; scipy `filtfilt`).
//!
//! # Purpose
//! Before identification the thesis (section 5.1.1) low-pass filters the 100 Hz data with an
//! eighth-order filter at 0.8 × the new Nyquist frequency and keeps every second sample, which
//! lowers the measurement-noise power and the sample rate. For a decimation factor `R` and
//! sample time `T` the cut-off is `ω_c = 0.8 π/(R T)` rad/s.
//!
//! # Method
//! - Detrend: subtract nothing, the mean, or the least-squares line `α + β t`.
//! - Filter: an 8th-order Butterworth low pass designed in s (poles `ω_c e^{jπ(2k+n−1)/(2n)}`),
//!   mapped to z by the Tustin transform prewarped at ω_c (`s = K(1 − z⁻¹)/(1 + z⁻¹)`,
//!   `K = ω_c / tan(ω_c T/2)`, so the digital cut-off is exactly ω_c), as four second-order
//!   sections of unit DC gain.
//! - Applied forward and backward (zero phase, magnitude |H|², −6 dB at ω_c, as MATLAB's
//!   `decimate` does): the data keep their timing, and input and output are filtered alike so
//!   the transfer function u → y is unchanged. The ends are extended by odd reflection (as
//!   many samples as the slowest pole, of radius r, needs to decay by 1e-12: ln 1e-12 / ln r,
//!   148 at R = 2) and each section starts in the steady state of the first value, as scipy's
//!   `filtfilt`, so no start-up transient enters.
//! - Decimate: keep samples 0, R, 2R, … . `R = 1` means no filter and no decimation.
//!
//! # References
//! - A. V. Oppenheim, R. W. Schafer, *Discrete-Time Signal Processing*, 3rd ed., 2010,
//!   sections 4.6 (decimation), 7.1 (bilinear transform with prewarping).
//! - F. Gustafsson, "Determining the initial states in forward-backward filtering", IEEE
//!   Trans. Signal Processing 44(4), 1996.
//!
//! # Numerical aspects
//! Second-order sections in transposed direct form II: O(N) per section and pass, no
//! coefficient sensitivity problem of an 8th-order direct form.

/// How to remove trends before identification.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detrend {
    /// Keep the data as they are.
    None,
    /// Subtract the mean.
    Mean,
    /// Subtract the least-squares straight line.
    Linear,
}

impl Detrend {
    /// The name used on the command line and in artifacts.
    pub fn name(&self) -> &'static str {
        match self {
            Detrend::None => "none",
            Detrend::Mean => "mean",
            Detrend::Linear => "linear",
        }
    }
}

/// Removes the trend from `x` in place.
pub fn detrend(x: &mut [f64], how: Detrend) {
    let n = x.len();
    if n == 0 {
        return;
    }
    match how {
        Detrend::None => {}
        Detrend::Mean => {
            let m = x.iter().sum::<f64>() / n as f64;
            x.iter_mut().for_each(|v| *v -= m);
        }
        Detrend::Linear => {
            // Centred abscissa: the normal equations decouple.
            let tm = (n as f64 - 1.0) / 2.0;
            let m = x.iter().sum::<f64>() / n as f64;
            let (mut sxt, mut stt) = (0.0, 0.0);
            for (i, v) in x.iter().enumerate() {
                let t = i as f64 - tm;
                sxt += t * (v - m);
                stt += t * t;
            }
            let slope = if stt > 0.0 { sxt / stt } else { 0.0 };
            for (i, v) in x.iter_mut().enumerate() {
                *v -= m + slope * (i as f64 - tm);
            }
        }
    }
}

/// One second-order section `(b0 + b1 q⁻¹ + b2 q⁻²)/(1 + a1 q⁻¹ + a2 q⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator coefficients.
    pub b: [f64; 3],
    /// Denominator coefficients after the leading 1.
    pub a: [f64; 2],
}

/// Order of the anti-alias filter (thesis section 5.1.1).
pub const ANTI_ALIAS_ORDER: usize = 8;

/// The cut-off of the anti-alias filter relative to the new Nyquist frequency.
pub const ANTI_ALIAS_CUTOFF: f64 = 0.8;

/// A Butterworth low pass of even order `order`, cut-off `omega_c` rad/s, sample time `dt`,
/// by prewarped Tustin, as second-order sections of unit DC gain.
pub fn butterworth_lowpass(order: usize, omega_c: f64, dt: f64) -> Vec<Biquad> {
    let k = omega_c / (omega_c * dt / 2.0).tan();
    let n = order as f64;
    (1..=order / 2)
        .map(|i| {
            // Pole pair s = ω_c e^{±jθ}, θ = π(2i + n − 1)/(2n): s² + 2ζω_c s + ω_c².
            let theta = std::f64::consts::PI * (2.0 * i as f64 + n - 1.0) / (2.0 * n);
            let a1s = -2.0 * omega_c * theta.cos();
            let w2 = omega_c * omega_c;
            let d0 = k * k + a1s * k + w2;
            let d1 = 2.0 * (w2 - k * k);
            let d2 = k * k - a1s * k + w2;
            Biquad { b: [w2 / d0, 2.0 * w2 / d0, w2 / d0], a: [d1 / d0, d2 / d0] }
        })
        .collect()
}

/// Runs `x` through the sections (transposed direct form II), each starting in the steady
/// state of a constant input equal to `x[0]`.
fn sos_filter(sections: &[Biquad], x: &mut [f64]) {
    for s in sections {
        let Some(&x0) = x.first() else { return };
        let gain = (s.b[0] + s.b[1] + s.b[2]) / (1.0 + s.a[0] + s.a[1]);
        let y0 = gain * x0;
        let mut z2 = s.b[2] * x0 - s.a[1] * y0;
        let mut z1 = s.b[1] * x0 - s.a[0] * y0 + z2;
        for v in x.iter_mut() {
            let xin = *v;
            let y = s.b[0] * xin + z1;
            z1 = s.b[1] * xin - s.a[0] * y + z2;
            z2 = s.b[2] * xin - s.a[1] * y;
            *v = y;
        }
    }
}

/// Samples for the slowest pole of the sections to decay by 1e-12.
fn decay_length(sections: &[Biquad]) -> usize {
    // Complex pole pair of 1 + a1 q⁻¹ + a2 q⁻²: radius √a2 (Butterworth sections are
    // complex pairs; a real pair is bounded by the same radius when a1² ≥ 4a2 fails).
    let r = sections.iter().map(|s| s.a[1].abs().sqrt()).fold(0.0, f64::max);
    if r <= 0.0 || r >= 1.0 {
        return 0;
    }
    (1e-12f64.ln() / r.ln()).ceil() as usize
}

/// Zero-phase filtering (forward, then backward) with odd-reflection end extension.
pub fn filtfilt(sections: &[Biquad], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return x.to_vec();
    }
    let pad = decay_length(sections).min(n - 1);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    sos_filter(sections, &mut ext);
    ext.reverse();
    sos_filter(sections, &mut ext);
    ext.reverse();
    ext[pad..pad + n].to_vec()
}

/// How many samples at each end of a decimated record carry the anti-alias filter's edge
/// transient (the odd-reflection extension is not the signal's own past or future): the
/// decay length of the slowest section (to 1e-12) in samples after decimation, 0 for
/// `factor ≤ 1` (no filter).
pub fn edge_samples(factor: usize, dt: f64) -> usize {
    if factor <= 1 {
        return 0;
    }
    let omega_c = ANTI_ALIAS_CUTOFF * std::f64::consts::PI / (factor as f64 * dt);
    decay_length(&butterworth_lowpass(ANTI_ALIAS_ORDER, omega_c, dt)).div_ceil(factor)
}

/// The reach of the zero-phase anti-alias filter in raw samples: the smallest `L` with
/// `|h(k)| ≤ tol · max|h|` for every `|k| > L`, `h` the forward-backward impulse response
/// (computed, not bounded: the filter run on a unit impulse far from both ends); 0 for
/// `factor ≤ 1` (no filter). A raw sample affects the filtered signal beyond `L` samples on
/// either side by less than `tol` of its size.
pub fn impulse_reach(factor: usize, dt: f64, tol: f64) -> usize {
    if factor <= 1 {
        return 0;
    }
    let omega_c = ANTI_ALIAS_CUTOFF * std::f64::consts::PI / (factor as f64 * dt);
    let sections = butterworth_lowpass(ANTI_ALIAS_ORDER, omega_c, dt);
    // The response decays to 1e-12 within the decay length on each side (the slowest pole
    // pair, times the polynomial growth of the cascade): 4 decay lengths on each side hold it.
    let half = 4 * decay_length(&sections).max(1);
    let mut x = vec![0.0; 2 * half + 1];
    x[half] = 1.0;
    let h = filtfilt(&sections, &x);
    let max = h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (0..=half)
        .rev()
        .find(|&k| h[half + k].abs() > tol * max || h[half - k].abs() > tol * max)
        .unwrap_or(0)
}

/// Anti-alias filters (for `factor > 1`) and keeps every `factor`-th sample.
pub fn decimate(x: &[f64], factor: usize, dt: f64) -> Vec<f64> {
    if factor <= 1 {
        return x.to_vec();
    }
    let omega_c = ANTI_ALIAS_CUTOFF * std::f64::consts::PI / (factor as f64 * dt);
    let sections = butterworth_lowpass(ANTI_ALIAS_ORDER, omega_c, dt);
    filtfilt(&sections, x).into_iter().step_by(factor).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    fn response(sections: &[Biquad], omega_t: f64) -> f64 {
        let zi = Complex::from_polar(1.0, -omega_t);
        sections
            .iter()
            .map(|s| {
                let num = s.b[0] + zi * (s.b[1] + zi * s.b[2]);
                let den = 1.0 + zi * (s.a[0] + zi * s.a[1]);
                (num / den).norm()
            })
            .product()
    }

    #[test]
    fn butterworth_is_maximally_flat_with_exact_cutoff() {
        let dt = 0.01;
        let wc = 0.8 * std::f64::consts::PI / (2.0 * dt);
        let s = butterworth_lowpass(8, wc, dt);
        // Prewarped Tustin: |H(e^{jω_c T})| = 1/√2 exactly, |H(1)| = 1, |H(−1)| = 0.
        assert!((response(&s, wc * dt) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert!((response(&s, 0.0) - 1.0).abs() < 1e-13);
        assert!(response(&s, std::f64::consts::PI) < 1e-12);
        // Butterworth magnitude 1/√(1 + (Ω/Ω_c)^16) in the warped frequency Ω = tan(ωT/2).
        let w = 0.3 * wc;
        let r = (w * dt / 2.0).tan() / (wc * dt / 2.0).tan();
        let expect = 1.0 / (1.0 + r.powi(16)).sqrt();
        assert!((response(&s, w * dt) - expect).abs() < 1e-12);
    }

    #[test]
    fn filtfilt_keeps_a_slow_sine_in_phase_and_removes_a_fast_one() {
        let dt = 0.01;
        let n = 2000;
        let slow: Vec<f64> = (0..n).map(|i| (2.0 * i as f64 * dt).sin()).collect();
        let fast: Vec<f64> = (0..n).map(|i| (250.0 * i as f64 * dt).sin()).collect();
        let x: Vec<f64> = slow.iter().zip(&fast).map(|(a, b)| a + b).collect();
        let wc = 0.8 * std::f64::consts::PI / (2.0 * dt);
        let y = filtfilt(&butterworth_lowpass(8, wc, dt), &x);
        // |H(2 rad/s)|² = 1 − O((2/125)^16): the slow part passes unchanged and in phase;
        // the fast part (250 rad/s, 2× ω_c; warped ratio 4.1) by (1 + 4.1^16)^-1 ≈ 1e-10.
        // Within the decay length of either end the odd extension of the fast part (whose
        // end value is not zero) leaves the usual forward-backward edge transient: skip it.
        let skip = decay_length(&butterworth_lowpass(8, wc, dt));
        let err = y[skip..n - skip]
            .iter()
            .zip(&slow[skip..n - skip])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "max error {err}");
        let d = decimate(&x, 2, dt);
        assert_eq!(d.len(), 1000);
        assert!((d[10] - slow[20]).abs() < 1e-3);
    }

    #[test]
    fn the_impulse_reach_brackets_the_filter_response() {
        // R = 2 at 100 Hz: the zero-phase response falls below 1e-6 of its peak within the
        // decay length of the slowest pole pair to 1e-12 (148 samples), and further out for
        // a smaller tolerance; no filter, no reach.
        let l6 = impulse_reach(2, 0.01, 1e-6);
        let l12 = impulse_reach(2, 0.01, 1e-12);
        assert!(l6 > 10 && l6 < l12 && l12 < 4 * 148, "{l6} {l12}");
        assert_eq!(impulse_reach(1, 0.01, 1e-6), 0);
        // Beyond the reach an impulse leaves less than 1e-6 of its size.
        let wc = 0.8 * std::f64::consts::PI / (2.0 * 0.01);
        let mut x = vec![0.0; 2001];
        x[1000] = 1.0;
        let h = filtfilt(&butterworth_lowpass(8, wc, 0.01), &x);
        let max = h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(h[1000 + l6 + 1..].iter().all(|v| v.abs() <= 1e-6 * max));
        assert!(h[1000 + l6].abs() > 1e-6 * max || h[1000 - l6].abs() > 1e-6 * max);
    }

    #[test]
    fn detrend_removes_a_line_exactly() {
        let mut x: Vec<f64> = (0..50).map(|i| 3.0 - 0.25 * i as f64).collect();
        detrend(&mut x, Detrend::Linear);
        assert!(x.iter().all(|v| v.abs() < 1e-13), "{x:?}");
        let mut x = vec![2.0, 4.0, 6.0];
        detrend(&mut x, Detrend::Mean);
        assert_eq!(x, vec![-2.0, 0.0, 2.0]);
    }
}
