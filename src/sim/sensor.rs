//! The camera: rounding to the resolution, frame latency, optional seeded white noise; and
//! the encoders: rounding only.
//!
//! Purpose: `a_m[k] = Q(a_e[k − L] + n[k − L])`, with `Q(p) = δ · round(p / δ)` (error
//! ≤ δ/2 = 0.07 mm for δ = 0.14 mm), L the latency in samples (1), `n` white Gaussian noise of
//! standard deviation σ (when enabled). Before the first frame arrives the camera reports the
//! initial position (the table was at rest there). An encoder reads its coordinate q_i (belt
//! travel, m) at the same instant with no latency and no noise: `enc[k] = Q_e(q_i[k])`, with
//! the encoders' own step δ_e (default 1e-5 m).
//!
//! References: thesis section 4.1 (camera resolution 0.14 mm, error at most half of it; the
//! shaft ends are measured too); plant-model.md ("Measurement and actuation").

use crate::sim::plant::{Encoders, Sensor};
use crate::sim::prng::Rng;
use std::collections::VecDeque;

/// One axis of the camera, with its latency line and noise stream.
#[derive(Debug, Clone)]
pub struct Camera {
    step_m: Option<f64>,
    noise_std_m: f64,
    rng: Rng,
    line: VecDeque<f64>,
}

impl Camera {
    /// A camera for one axis that has seen the table at rest at `initial_m`; `noise_seed`
    /// seeds its noise stream.
    pub fn new(sensor: &Sensor, initial_m: f64, noise_seed: u64) -> Self {
        let step_m = sensor.quantise.then_some(sensor.quantisation_m);
        let noise_std_m = if sensor.noise { sensor.noise_std_m } else { 0.0 };
        let mut cam = Camera {
            step_m,
            noise_std_m,
            rng: Rng::new(noise_seed),
            line: VecDeque::with_capacity(sensor.latency_samples + 1),
        };
        let first = cam.quantise(initial_m);
        for _ in 0..sensor.latency_samples {
            cam.line.push_back(first);
        }
        cam
    }

    /// Rounds to the resolution (identity when quantisation is off).
    pub fn quantise(&self, p: f64) -> f64 {
        match self.step_m {
            Some(d) => d * (p / d).round(),
            None => p,
        }
    }

    /// Takes the frame of the true position `a_e` now and returns the measurement delivered
    /// now (the frame of `latency` samples ago).
    pub fn measure(&mut self, a_e: f64) -> f64 {
        let noisy =
            if self.noise_std_m > 0.0 { a_e + self.noise_std_m * self.rng.normal() } else { a_e };
        self.line.push_back(self.quantise(noisy));
        self.line.pop_front().expect("the latency line holds latency + 1 frames")
    }
}

/// The encoders' quantiser (one for all three: they share the resolution).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    step_m: Option<f64>,
}

impl Encoder {
    /// The quantiser of the plant's encoders.
    pub fn new(encoders: &Encoders) -> Self {
        Encoder { step_m: encoders.quantise.then_some(encoders.quantisation_m) }
    }

    /// The reading of a coordinate at `q_m` (m of belt travel) now: rounded to the
    /// resolution (identity when quantisation is off), no latency.
    pub fn measure(&self, q_m: f64) -> f64 {
        match self.step_m {
            Some(d) => d * (q_m / d).round(),
            None => q_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensor(quantise: bool, noise: bool, latency: usize) -> Sensor {
        Sensor {
            quantisation_m: 0.14e-3,
            quantise,
            latency_samples: latency,
            noise_std_m: 1e-4,
            noise,
        }
    }

    #[test]
    fn rounds_to_the_resolution_and_delivers_one_sample_late() {
        let mut cam = Camera::new(&sensor(true, false, 1), 0.0, 1);
        assert_eq!(cam.measure(1.0e-3), 0.0); // the initial frame
        let m = cam.measure(2.0e-3);
        assert!((m - 0.98e-3).abs() < 1e-15, "{m}"); // 1.0 mm → 7 × 0.14 mm
        for k in 0..1000 {
            let p = k as f64 * 1.234e-5 - 0.006;
            let q = cam.quantise(p);
            assert!((q - p).abs() <= 0.07e-3 * (1.0 + 1e-12), "{p} → {q}");
        }
        let mut direct = Camera::new(&sensor(false, false, 0), 0.0, 1);
        assert_eq!(direct.measure(1.234e-3), 1.234e-3);
    }

    #[test]
    fn an_encoder_rounds_to_its_resolution_with_no_delay() {
        let on = Encoders { enabled: true, quantisation_m: 1e-5, quantise: true };
        let enc = Encoder::new(&on);
        assert!((enc.measure(1.234_56e-3) - 1.23e-3).abs() < 1e-15);
        for k in 0..1000 {
            let p = k as f64 * 1.234e-6 - 0.0006;
            let q = enc.measure(p);
            assert!((q - p).abs() <= 0.5e-5 * (1.0 + 1e-9), "{p} → {q}");
            assert!(((q / 1e-5) - (q / 1e-5).round()).abs() < 1e-6, "{q}");
        }
        let off = Encoder::new(&Encoders { quantise: false, ..on });
        assert_eq!(off.measure(1.234_56e-3), 1.234_56e-3);
    }

    #[test]
    fn noise_is_seeded() {
        let run = |seed| {
            let mut cam = Camera::new(&sensor(false, true, 1), 0.0, seed);
            (0..50).map(|_| cam.measure(0.0)).collect::<Vec<f64>>()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}
