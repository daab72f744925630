//! The synthetic bound both test suites fit weights to: shaped like reference-design.md's
//! x axis (ΔG,max ≈ 0.04 below 3 rad/s, a torsion peak 0.73 at 25 rad/s, a belt bump ≈ 0.2
//! at 65 rad/s; sqrt(Φd) 10–100× below; |TF_u| of a PD first loop, |160 s (s+6)/(s+3)| N/m),
//! on 200 log-spaced points from 0.1 to 157 rad/s (the 50 Hz Nyquist frequency).
//!
//! Pure numbers, no crate types: the integration tests (`tests/cli/weights.rs`) write it as
//! a `bound` artifact, and the unit tests (`synth::weights`, through `test_support`) build
//! the stage's `BoundData` from it.

/// The curves of the synthetic bound.
pub struct SyntheticBound {
    /// The grid (rad/s).
    pub omega: Vec<f64>,
    /// ΔG,max on the grid.
    pub cover: Vec<f64>,
    /// Φd on the grid.
    pub phi: Vec<f64>,
    /// |TF_u| on the grid (N/m).
    pub gain: Vec<f64>,
}

/// The synthetic bound's curves.
pub fn synthetic_bound_curves() -> SyntheticBound {
    let n = 200;
    let omega: Vec<f64> =
        (0..n).map(|i| 10f64.powf(-1.0 + 3.196 * i as f64 / (n - 1) as f64)).collect();
    let bump = |w: f64, c: f64, width: f64| (-((w / c).ln() / width).powi(2)).exp();
    let cover: Vec<f64> = omega
        .iter()
        .map(|&w| {
            0.04 + 0.69 * bump(w, 25.0, 0.15)
                + 0.16 * bump(w, 65.0, 0.2)
                + 0.05 * (w / 100.0).powi(2)
        })
        .collect();
    let phi: Vec<f64> = omega.iter().map(|&w| (0.002 / (1.0 + w / 30.0)).powi(2)).collect();
    let gain: Vec<f64> =
        omega.iter().map(|&w| 160.0 * w * (w * w + 36.0).sqrt() / (w * w + 9.0).sqrt()).collect();
    SyntheticBound { omega, cover, phi, gain }
}
