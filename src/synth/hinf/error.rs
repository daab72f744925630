//! What can go wrong in [`crate::synth::hinf`]: [`SynthError`] (no controller, and why) and
//! [`GammaFailure`] (why one γ is infeasible), with the conversions of their frequencies to
//! the plant's time unit.

use std::fmt;

/// Which of the two Riccati equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Riccati {
    /// The control (state-feedback) Riccati equation, Hamiltonian H∞, solution X∞.
    X,
    /// The filter (output-injection) Riccati equation, Hamiltonian J∞, solution Y∞.
    Y,
}

impl fmt::Display for Riccati {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Riccati::X => write!(f, "X∞ (control Riccati equation, Hamiltonian H∞)"),
            Riccati::Y => write!(f, "Y∞ (filter Riccati equation, Hamiltonian J∞)"),
        }
    }
}

/// Why no controller exists for a given γ.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GammaFailure {
    /// γ does not exceed the bound that D11 alone sets.
    #[error("γ = {gamma:.6} ≤ {bound:.6} = max(σ̄[D1111 D1112], σ̄[D1111; D1121]): the direct feed-through from disturbances to errors alone exceeds γ")]
    BelowD11Bound {
        /// The γ tried.
        gamma: f64,
        /// The D11 bound.
        bound: f64,
    },
    /// The Hamiltonian has eigenvalues on the imaginary axis.
    #[error("γ = {gamma:.6}: the Hamiltonian of {which} has eigenvalues on the imaginary axis (|Re λ| = {distance:.3e}, within the solver's {threshold:.3e}, {}), so no stabilizing solution exists", axis_bound_note(*condition))]
    HamiltonianOnAxis {
        /// Which equation.
        which: Riccati,
        /// The γ tried.
        gamma: f64,
        /// |Re λ| of the eigenvalue found on the axis (in the plant's time unit).
        distance: f64,
        /// The distance below which it counts as on the axis (same unit).
        threshold: f64,
        /// Its condition number κ(λ) when its own error bound decided (`None`: the fixed
        /// relative tolerance did).
        condition: Option<f64>,
    },
    /// The stable invariant subspace is not a graph: no stabilizing solution.
    #[error("γ = {gamma:.6}: {which} has no stabilizing solution ({reason})")]
    NotStabilizing {
        /// Which equation.
        which: Riccati,
        /// The γ tried.
        gamma: f64,
        /// What the Riccati solver found (U1 singular with its rcond, the stable subspace's
        /// dimension, or a closed-loop pole).
        reason: String,
    },
    /// The stabilizing solution is not positive semidefinite.
    #[error("γ = {gamma:.6}: {which} is not positive semidefinite (smallest eigenvalue {min_eig:.3e}, largest {max_eig:.3e})")]
    NotPositiveSemidefinite {
        /// Which equation.
        which: Riccati,
        /// The γ tried.
        gamma: f64,
        /// Smallest eigenvalue.
        min_eig: f64,
        /// Largest eigenvalue.
        max_eig: f64,
    },
    /// The coupling condition fails.
    #[error("γ = {gamma:.6}: coupling condition fails: ρ(X∞Y∞) = {rho:.6e} ≥ γ² = {gamma_sq:.6e}")]
    SpectralRadius {
        /// The γ tried.
        gamma: f64,
        /// ρ(X∞Y∞).
        rho: f64,
        /// γ².
        gamma_sq: f64,
    },
}

/// What [`GammaFailure::HamiltonianOnAxis`]'s threshold is.
fn axis_bound_note(condition: Option<f64>) -> String {
    match condition {
        Some(k) => format!(
            "the eigenvalue's own error bound min(2n·ε·κ(λ), 10√ε) of the balanced Hamiltonian's norm, κ(λ) = {k:.2e}"
        ),
        None => "1e-10 of the balanced Hamiltonian's norm".to_string(),
    }
}

/// Why [`hinfsyn`] gives no controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SynthError {
    /// An option is out of range.
    #[error("H∞ options: {what}")]
    InvalidOptions {
        /// What is wrong.
        what: String,
    },
    /// The partition does not fit the plant.
    #[error("the partition does not fit the plant: nmeas = {nmeas}, ncon = {ncon} for {outputs} outputs and {inputs} inputs (need 1 ≤ nmeas < outputs, 1 ≤ ncon < inputs)")]
    PartitionDoesNotFit {
        /// Measurements.
        nmeas: usize,
        /// Controls.
        ncon: usize,
        /// Outputs of the plant.
        outputs: usize,
        /// Inputs of the plant.
        inputs: usize,
    },
    /// D12 loses column rank.
    #[error("D12 (controls → errors) does not have full column rank: rank {rank} < {ncon} controls (σmin = {sigma_min:.3e}, σmax = {sigma_max:.3e}); some control is not penalised directly, so the problem is singular")]
    D12NotFullColumnRank {
        /// Numerical rank.
        rank: usize,
        /// Number of controls.
        ncon: usize,
        /// Smallest singular value.
        sigma_min: f64,
        /// Largest singular value.
        sigma_max: f64,
    },
    /// D21 loses row rank.
    #[error("D21 (disturbances → measurements) does not have full row rank: rank {rank} < {nmeas} measurements (σmin = {sigma_min:.3e}, σmax = {sigma_max:.3e}); some measurement is noise-free, so the problem is singular")]
    D21NotFullRowRank {
        /// Numerical rank.
        rank: usize,
        /// Number of measurements.
        nmeas: usize,
        /// Smallest singular value.
        sigma_min: f64,
        /// Largest singular value.
        sigma_max: f64,
    },
    /// (A, B2) is not stabilizable.
    #[error("(A, B2) is not stabilizable: the mode λ = {re:.6} {im:+.6}j is unstable or marginal and the controls cannot move it (σmin[A − λI, B2]/‖[A B2]‖ = {sigma_rel:.2e})")]
    NotStabilizable {
        /// Real part of the mode.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// The PBH figure.
        sigma_rel: f64,
    },
    /// (C2, A) is not detectable.
    #[error("(C2, A) is not detectable: the mode λ = {re:.6} {im:+.6}j is unstable or marginal and the measurements do not see it (σmin[A − λI; C2]/‖[A; C2]‖ = {sigma_rel:.2e})")]
    NotDetectable {
        /// Real part of the mode.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// The PBH figure.
        sigma_rel: f64,
    },
    /// P12 has a zero on the imaginary axis.
    #[error("P12 (controls → errors) has a transmission zero on the imaginary axis at ω = {omega_rad_s:.6} rad/s{}: [A − jωI, B2; C1, D12] loses column rank, so the Hamiltonian H∞ has eigenvalues on the axis for every γ", if *uncontrolled_mode { " (a mode of A there that the controls cannot move)" } else { "" })]
    P12ZeroOnAxis {
        /// Frequency of the zero, rad/s.
        omega_rad_s: f64,
        /// The zero is a mode of A on the axis that B2 does not reach (a disturbance-side
        /// weight's pole), not a zero of the path from the controls to the errors.
        uncontrolled_mode: bool,
    },
    /// P21 has a zero on the imaginary axis.
    #[error("P21 (disturbances → measurements) has a transmission zero on the imaginary axis at ω = {omega_rad_s:.6} rad/s{}: [A − jωI, B1; C2, D21] loses row rank (SB10AD's INFO = 2), so the Hamiltonian J∞ has eigenvalues on the axis for every γ", if *unmeasured_mode { " (a mode of A there that the measurements do not see)" } else { "" })]
    P21ZeroOnAxis {
        /// Frequency of the zero, rad/s.
        omega_rad_s: f64,
        /// The zero is a mode of A on the axis that C2 does not see (an error weight's pole,
        /// e.g. an integrator in a performance weight), not a zero of the path from the
        /// disturbances to the measurements.
        unmeasured_mode: bool,
    },
    /// No controller up to the largest γ tried.
    #[error("no H∞ controller with γ ≤ {gamma_max:.6}: at the largest γ tried, {failure}")]
    Infeasible {
        /// The largest γ tried.
        gamma_max: f64,
        /// What failed there.
        failure: GammaFailure,
    },
    /// I + Dk D22 is singular.
    #[error("loop shifting: I + Dk·D22 is singular (rcond {rcond:.3e}): the controller would make the loop ill-posed")]
    IllPosedLoopShift {
        /// Reciprocal condition.
        rcond: f64,
    },
    /// A step broke down numerically.
    #[error("{step}: {reason}")]
    Breakdown {
        /// The step.
        step: String,
        /// What happened.
        reason: String,
    },
    /// The independent check of the delivered controller failed.
    #[error("verification failed at γ = {gamma:.6}: {reason}")]
    VerificationFailed {
        /// The delivered γ.
        gamma: f64,
        /// What failed (stability or the norm bound, with the numbers).
        reason: String,
    },
}

pub(super) fn breakdown(step: &str, reason: impl fmt::Display) -> SynthError {
    SynthError::Breakdown { step: step.to_string(), reason: reason.to_string() }
}

/// An assumption's error with its frequencies and modes in the plant's time unit (the tests
/// run on the plant in normalised units, `P(α s)`, whose frequencies are those of P over α).
pub(super) fn error_in_plant_units(e: SynthError, alpha: f64) -> SynthError {
    match e {
        SynthError::NotStabilizable { re, im, sigma_rel } => {
            SynthError::NotStabilizable { re: re * alpha, im: im * alpha, sigma_rel }
        }
        SynthError::NotDetectable { re, im, sigma_rel } => {
            SynthError::NotDetectable { re: re * alpha, im: im * alpha, sigma_rel }
        }
        SynthError::P12ZeroOnAxis { omega_rad_s, uncontrolled_mode } => {
            SynthError::P12ZeroOnAxis { omega_rad_s: omega_rad_s * alpha, uncontrolled_mode }
        }
        SynthError::P21ZeroOnAxis { omega_rad_s, unmeasured_mode } => {
            SynthError::P21ZeroOnAxis { omega_rad_s: omega_rad_s * alpha, unmeasured_mode }
        }
        other => other,
    }
}

/// A γ-test's failure with the Hamiltonian's eigenvalue distance in the plant's time unit.
pub(super) fn failure_in_plant_units(f: GammaFailure, alpha: f64) -> GammaFailure {
    match f {
        GammaFailure::HamiltonianOnAxis { which, gamma, distance, threshold, condition } => {
            GammaFailure::HamiltonianOnAxis {
                which,
                gamma,
                distance: distance * alpha,
                threshold: threshold * alpha,
                condition,
            }
        }
        other => other,
    }
}
