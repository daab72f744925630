//! Tracking metrics of one axis of a run.
//!
//! The tracking error is `e = r − a_e`, the two-loop reference minus the true end-effector
//! position: RMS over the whole test signal, its peak, and the RMS after the start-up (the
//! first `startup_s` seconds, where the raised-cosine fade-in and any saturation of the motor
//! dominate).
//!
//! The thesis plots `r − a_m` against the camera's position (Fig. 4.3 and 5.15). The camera
//! delivers each frame one sample late, so `r(t) − a_m(t) = r(t) − a_e(t − T)` carries the
//! reference's change over one frame: at the sine test (0.2 m at 2.75 rad/s) that alone is
//! 3.9 mm RMS, two thirds of the second loop's whole true error on the default plant and
//! four times what is left with friction off, and a controller could only shrink it by
//! running the machine one frame *ahead* of its reference. The figure a
//! user of the machine cares about is where the end-effector is against where it should be;
//! on a real rig it is measured by comparing each frame with the reference at the instant the
//! frame was taken, `r(t − T) − a_m(t)`, equal to `r − a_e` up to the 0.07 mm quantisation.
//! The camera figure `r − a_m` is kept beside it (`measured_*`) for comparison with the
//! thesis.

/// Tracking figures of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisMetrics {
    /// RMS of `r − a_e` over the test signal (m).
    pub rms_m: f64,
    /// Largest `|r − a_e|` over the test signal (m).
    pub peak_m: f64,
    /// RMS of `r − a_e` after the start-up (m).
    pub rms_after_startup_m: f64,
    /// RMS of the camera figure `r − a_m` over the test signal (m), as the thesis plots it.
    pub measured_rms_m: f64,
    /// Largest `|r − a_m|` over the test signal (m).
    pub measured_peak_m: f64,
    /// RMS of the reference itself about its mean (m): the scale the error is judged on.
    pub reference_rms_m: f64,
    /// Samples at which the first loop clipped its force.
    pub clips: usize,
    /// Largest applied force magnitude (N).
    pub peak_force_n: f64,
    /// The positioning error at rest: `|r − a_e|` at the end of the run, after the hold
    /// (m); the test signal alone when the run has no hold.
    pub rest_error_m: f64,
}

/// The traces one axis is judged on: the two-loop reference `r`, the camera's position
/// `a_m`, the true end-effector position `a_e` and the applied force `F`.
#[derive(Debug, Clone, Copy)]
pub struct AxisSignals<'a> {
    /// Two-loop reference r (m).
    pub r: &'a [f64],
    /// Camera position, quantised and one frame late (m).
    pub a_m: &'a [f64],
    /// True end-effector position (m).
    pub a_e: &'a [f64],
    /// Applied force after clipping (N).
    pub force: &'a [f64],
}

/// RMS of `r − a` over samples `from..n` (0 for an empty range).
fn rms_error(r: &[f64], a: &[f64], from: usize, n: usize) -> f64 {
    if from >= n {
        return 0.0;
    }
    let s: f64 = (from..n).map(|k| (r[k] - a[k]) * (r[k] - a[k])).sum();
    (s / (n - from) as f64).sqrt()
}

/// Largest `|r − a|` over samples `0..n`.
fn peak_error(r: &[f64], a: &[f64], n: usize) -> f64 {
    (0..n).map(|k| (r[k] - a[k]).abs()).fold(0.0, f64::max)
}

/// Computes the metrics over samples `0..n` of the traces with the start-up of
/// `startup_samples` samples, and `clips` counted by the simulator; the rest error at the
/// traces' last sample.
pub fn axis_metrics(
    sig: AxisSignals<'_>,
    n: usize,
    startup_samples: usize,
    clips: usize,
) -> AxisMetrics {
    let AxisSignals { r, a_m, a_e, force } = sig;
    let n = n.min(r.len()).min(a_m.len()).min(a_e.len());
    let mean = r[..n].iter().sum::<f64>() / n.max(1) as f64;
    let reference_rms_m = if n == 0 {
        0.0
    } else {
        (r[..n].iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64).sqrt()
    };
    let peak_force_n = force[..n.min(force.len())].iter().map(|f| f.abs()).fold(0.0, f64::max);
    let last = r.len().min(a_e.len());
    let rest_error_m = if last == 0 { 0.0 } else { (r[last - 1] - a_e[last - 1]).abs() };
    AxisMetrics {
        rms_m: rms_error(r, a_e, 0, n),
        peak_m: peak_error(r, a_e, n),
        rms_after_startup_m: rms_error(r, a_e, startup_samples, n),
        measured_rms_m: rms_error(r, a_m, 0, n),
        measured_peak_m: peak_error(r, a_m, n),
        reference_rms_m,
        clips,
        peak_force_n,
        rest_error_m,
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
        let e = [0.0; 4];
        // The camera sees the true position one sample late: 0, then e shifted.
        let m = [0.0, 0.0, 0.0, 0.0];
        let f = [0.0, -3.0, 1.0, 0.0];
        let sig = AxisSignals { r: &r, a_m: &m, a_e: &e, force: &f };
        let a = axis_metrics(sig, 4, 2, 1);
        assert!((a.rms_m - (10.0f64 / 4.0).sqrt()).abs() < 1e-15);
        assert_eq!(a.rms_after_startup_m, 1.0);
        assert_eq!(a.peak_m, 2.0);
        assert_eq!(a.peak_force_n, 3.0);
        assert_eq!(a.clips, 1);
        assert!((a.reference_rms_m - 0.5).abs() < 1e-15);
    }

    #[test]
    fn true_error_and_camera_error_are_told_apart() {
        // The end-effector follows a ramp exactly; the camera sees it one sample late, so
        // the camera figure is the ramp's step (0.5) and the true error 0.
        let r = [0.0, 0.5, 1.0, 1.5, 2.0];
        let e = r;
        let m = [0.0, 0.0, 0.5, 1.0, 1.5];
        let f = [0.0; 5];
        let sig = AxisSignals { r: &r, a_m: &m, a_e: &e, force: &f };
        let a = axis_metrics(sig, 5, 1, 0);
        assert_eq!(a.rms_m, 0.0);
        assert_eq!(a.peak_m, 0.0);
        assert_eq!(a.rms_after_startup_m, 0.0);
        assert_eq!(a.measured_peak_m, 0.5);
        assert!((a.measured_rms_m - (4.0 * 0.25f64 / 5.0).sqrt()).abs() < 1e-15);
    }
}
