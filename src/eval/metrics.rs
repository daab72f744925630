//! Tracking metrics of one axis of a run.
//!
//! The tracking error is `e = r − a_m`, the two-loop reference minus the measured position,
//! the figure of the thesis' Fig. 4.3 and 5.15: RMS over the whole test signal, its peak,
//! and the RMS after the start-up (the first `startup_s` seconds, where the raised-cosine
//! fade-in and any saturation of the motor dominate).

use serde::Serialize;

/// Tracking figures of one axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisMetrics {
    /// RMS of `r − a_m` over the test signal (m).
    pub rms_m: f64,
    /// Largest `|r − a_m|` over the test signal (m).
    pub peak_m: f64,
    /// RMS of `r − a_m` after the start-up (m).
    pub rms_after_startup_m: f64,
    /// RMS of the reference itself about its mean (m): the scale the error is judged on.
    pub reference_rms_m: f64,
    /// Samples at which the first loop clipped its force.
    pub clips: usize,
    /// Largest applied force magnitude (N).
    pub peak_force_n: f64,
}

/// Computes the metrics over samples `0..n` of the traces (`r`, `a_m`, `F`) with the
/// start-up of `startup_samples` samples, and `clips` counted by the simulator.
pub fn axis_metrics(
    r: &[f64],
    a_m: &[f64],
    force: &[f64],
    n: usize,
    startup_samples: usize,
    clips: usize,
) -> AxisMetrics {
    let n = n.min(r.len()).min(a_m.len());
    let err = |k: usize| r[k] - a_m[k];
    let rms_over = |from: usize| {
        if from >= n {
            return 0.0;
        }
        let s: f64 = (from..n).map(|k| err(k) * err(k)).sum();
        (s / (n - from) as f64).sqrt()
    };
    let peak_m = (0..n).map(|k| err(k).abs()).fold(0.0, f64::max);
    let mean = r[..n].iter().sum::<f64>() / n.max(1) as f64;
    let reference_rms_m = if n == 0 {
        0.0
    } else {
        (r[..n].iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64).sqrt()
    };
    let peak_force_n = force[..n.min(force.len())].iter().map(|f| f.abs()).fold(0.0, f64::max);
    AxisMetrics {
        rms_m: rms_over(0),
        peak_m,
        rms_after_startup_m: rms_over(startup_samples),
        reference_rms_m,
        clips,
        peak_force_n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_peak_and_startup_split() {
        // Error 2 for the first 2 samples, 1 for the last 2: RMS sqrt((4+4+1+1)/4), after
        // start-up 1, peak 2.
        let r = [2.0, 2.0, 1.0, 1.0];
        let m = [0.0; 4];
        let f = [0.0, -3.0, 1.0, 0.0];
        let a = axis_metrics(&r, &m, &f, 4, 2, 1);
        assert!((a.rms_m - (10.0f64 / 4.0).sqrt()).abs() < 1e-15);
        assert_eq!(a.rms_after_startup_m, 1.0);
        assert_eq!(a.peak_m, 2.0);
        assert_eq!(a.peak_force_n, 3.0);
        assert_eq!(a.clips, 1);
        assert!((a.reference_rms_m - 0.5).abs() < 1e-15);
    }
}
