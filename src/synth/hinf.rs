//! H∞ (sub)optimal output-feedback synthesis by γ-iteration (cf. SLICOT SB10AD, SB10FD,
//! SB10QD, SB10RD; discrete plants through the bilinear map instead of SB10DD).
//!
//! # Purpose
//! For a generalized plant `P = [A | B1 B2; C1 | D11 D12; C2 | D21 D22]` (n states, m1
//! disturbances w, m2 = ncon controls u, p1 errors z, p2 = nmeas measurements y), find the
//! smallest γ (to a relative tolerance) for which a controller `u = K y` exists that
//! stabilizes the loop with ‖T_zw‖∞ = ‖Fl(P, K)‖∞ < γ, and deliver the central controller
//! (n states) at `(1 + margin) γ_opt`.
//!
//! # Method
//! 1. Loop shifting removes D22 and scaling normalises D12 = [0; I], D21 = [0 I]
//!    ([`crate::synth::hinf_scaling`]); before that the plant is put in normalised units,
//!    P(α s) with α the power of 2 nearest its balanced ‖A‖, in balanced states
//!    ([`crate::synth::hinf_scaling::normalise_units`]: exact, and γ is invariant under
//!    both), so that no verdict below depends on the plant's time unit or state
//!    coordinates, and the controller is mapped back, K(s) = K_α(s/α). The assumptions are
//!    checked there ([`crate::synth::hinf_assumptions`]): the zeros of P12 and P21 on the
//!    axis first, then stabilizability and detectability.
//! 2. For a given γ (ZDG §17.1, general D11): with D1• = [D11 D12],
//!    D•1 = [D11; D21], `R = D1•ᵀD1• − diag(γ²I, 0)`, `R̃ = D•1D•1ᵀ − diag(γ²I, 0)`,
//!    ```text
//!    H∞ = [A 0; −C1ᵀC1 −Aᵀ] − [B; −C1ᵀD1•] R⁻¹ [D1•ᵀC1  Bᵀ]
//!    J∞ = [Aᵀ 0; −B1B1ᵀ −A] − [Cᵀ; −B1D•1ᵀ] R̃⁻¹ [D•1B1ᵀ  C]
//!    ```
//!    a controller exists iff γ > max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ]), X∞ = Ric(H∞) ≥ 0,
//!    Y∞ = Ric(J∞) ≥ 0 (both stabilizing) and ρ(X∞Y∞) < γ².
//! 3. The central controller, with F = −R⁻¹(D1•ᵀC1 + BᵀX∞) = [F11; F12; F2],
//!    L = −(B1D•1ᵀ + Y∞Cᵀ)R̃⁻¹ = [L11 L12 L2], Z = (I − γ⁻²Y∞X∞)⁻¹ and
//!    D̂11 = −D1121 D1111ᵀ (γ²I − D1111D1111ᵀ)⁻¹ D1112 − D1122:
//!    ```text
//!    Dk = D̂11,  Bk = Z (−L2 + (B2 + L12) D̂11),  Ck = F2 − D̂11 (C2 + F12),
//!    Ak = A + B F − Bk (C2 + F12).
//!    ```
//! 4. γ-iteration: the D11 bound is infeasible by (2). From γ0 = max(1, 2·bound) (capped
//!    at `gamma_max`) the bracket is found by doubling while infeasible (up to `gamma_max`,
//!    else a verdict naming the condition at the largest γ) or by halving while feasible
//!    (down to the D11 bound); then bisection at the geometric mean until
//!    (γ_hi − γ_lo) ≤ tol·γ_hi. γ_opt is the feasible end γ_hi, `gamma_lower` the
//!    infeasible end (`None` when no infeasible γ exists above [`GAMMA_FLOOR_REL`]·γ0 = √ε·γ0:
//!    γ_opt is then zero to working precision, with a warning, as for python-control's
//!    one-state test plant whose closed loop can be made exactly zero).
//! 5. Discrete plants are mapped to continuous time by the inverse Tustin map (‖·‖∞ is
//!    invariant under it), designed for, and the controller is mapped back.
//! 6. Verification, independent of the Riccati algebra: Fl(P, K) of the original plant is
//!    stable and ‖Fl(P, K)‖∞ ≤ γ (1 + tol) by a level-set norm computation.
//!
//! # References
//! - K. Glover, J. C. Doyle, Systems & Control Letters 11, 1988, pp. 167–172.
//! - K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, Prentice Hall, 1996,
//!   chapter 16 (the simplified problem) and §17.1 (general H∞ solutions: the γ
//!   conditions with D11 and the central controller used here), §17.2 (loop shifting).
//! - M. G. Safonov, D. J. N. Limebeer, R. Y. Chiang, Int. J. Control 50(6), 1989 (loop
//!   shifting).
//! - P. Gahinet, A. J. Laub, "Numerically reliable computation of optimal performance in
//!   singular H∞ control", SIAM J. Control Optim. 35(5), 1997 (why γ_opt's controller is
//!   nearly singular; the margin).
//!
//! # Numerical aspects
//! Each γ costs two 2n × 2n Hamiltonian solves (ordered real Schur, ~25 (2n)³ flops each);
//! the iteration needs about log2(1/tol) + a few steps (16 on `b_2dof_wuconst`, n = 8,
//! ≈ 2 ms). A Hamiltonian eigenvalue counts as on the imaginary axis when it is within
//! 1e-10‖H‖ of it or within its own first-order error bound min(2n·ε·κ(λ), 10√ε)·‖H‖
//! ([`hamiltonian_stabilizing_solution`]): below γ_opt the eigenvalues on the axis can be
//! ill-conditioned (κ ≈ 5e8 on `tests/fixtures/gp_belts08.json`, a lightly damped plant
//! whose Parrott bound sets γ_opt) and are computed off it by more than the fixed tolerance,
//! one pair on each side, which the fixed test alone took for a stabilizing solution
//! (γ_opt 0.894 instead of 1.1826). Semidefiniteness is tested with the relative tolerance
//! 1e-8 plus the invariant-subspace error ε‖H‖/min|Re λ| (see `riccati_solution`); the checks after
//! normalisation use the scaled data, whose size grows as 1/σmin(D12), 1/σmin(D21). The log records ρ(X∞Y∞)/γ² (how close to the coupling
//! limit), and the design records the reciprocal conditions of D12 and D21.
//!
//! # Errors
//! [`SynthError`]: a violated assumption (bad input), no γ up to the given maximum (a
//! verdict, with the condition that failed at the largest γ tried), or a numerical
//! breakdown (a solver failure, a failed verification).

use crate::error::{Error, InputError};
use crate::io::statespace::GeneralizedPlant;
use crate::linalg::riccati::{hamiltonian_stabilizing_solution, RiccatiError};
use crate::linalg::{Mat, EPS};
use crate::lti::discretize::{c2d_tustin, d2c_tustin};
use crate::lti::{StateSpace, TimeBase};
use crate::synth::hinf_assumptions::{
    detectable, p12_no_zeros_on_axis, p21_no_zeros_on_axis, stabilizable,
};
use crate::synth::hinf_scaling::{
    controller_in_plant_units, loop_shift_controller, normalise, normalise_units, NormalisedPlant,
    UnitScaledPlant,
};
use crate::synth::hinf_verify::{verify_closed_loop, ClosedLoopCheck};
use std::fmt;

/// How often [`hinfsyn`] doubles the suboptimal margin when the central controller does
/// not verify (0.05 → 0.1, 0.2, 0.4).
pub const MAX_MARGIN_DOUBLINGS: usize = 3;

/// Options of [`hinfsyn`].
#[derive(Debug, Clone, PartialEq)]
pub struct HinfOptions {
    /// Relative width of the final bracket, (γ_hi − γ_lo)/γ_hi. Default 1e-4.
    pub gamma_tol_rel: f64,
    /// The largest γ to try; `None`: no limit below 2⁶⁰.
    pub gamma_max: Option<f64>,
    /// The delivered controller is computed at (1 + margin)·γ_opt. Default 0.05.
    pub suboptimal_margin: f64,
    /// The closed loop must satisfy ‖T_zw‖∞ ≤ γ (1 + tol). Default 1e-3.
    pub verify_tol_rel: f64,
    /// Rank tolerance on σmin/σmax of D12 and D21 (SB10PD's TOL). Default √ε.
    pub rank_tol: f64,
}

impl Default for HinfOptions {
    fn default() -> Self {
        HinfOptions {
            gamma_tol_rel: 1e-4,
            gamma_max: None,
            suboptimal_margin: 0.05,
            verify_tol_rel: 1e-3,
            rank_tol: EPS.sqrt(),
        }
    }
}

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

/// The result of testing one γ.
#[derive(Debug, Clone, PartialEq)]
pub enum GammaOutcome {
    /// A controller exists; ρ(X∞Y∞)/γ² < 1 says how close to the coupling limit.
    Feasible {
        /// ρ(X∞Y∞)/γ².
        rho_over_gamma_sq: f64,
    },
    /// No controller exists, and why.
    Infeasible(GammaFailure),
}

/// One step of the γ-iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct GammaStep {
    /// The γ tried.
    pub gamma: f64,
    /// What the test found.
    pub outcome: GammaOutcome,
}

/// The result of [`hinfsyn`].
#[derive(Debug, Clone, PartialEq)]
pub struct HinfDesign {
    /// The delivered central controller (`u = K y`), in the plant's time base.
    pub controller: StateSpace,
    /// γ_opt: the feasible (upper) end of the final bracket.
    pub gamma: f64,
    /// The infeasible (lower) end of the final bracket; `None` if no infeasible γ was found.
    pub gamma_lower: Option<f64>,
    /// The γ at which the delivered controller was computed, (1 + margin)·γ_opt.
    pub gamma_delivered: f64,
    /// The lower bound on γ from D11 alone.
    pub d11_bound: f64,
    /// ‖Fl(P, K)‖∞ of the delivered controller with the original plant.
    pub closed_loop_norm: f64,
    /// Frequency of that peak, rad/s.
    pub closed_loop_peak_rad_s: f64,
    /// The closed loop's stability figure: max Re λ (continuous) or max |λ| (discrete).
    pub closed_loop_max_pole: f64,
    /// σmin/σmax of D12 and of D21 (after loop shifting).
    pub rcond_d12_d21: (f64, f64),
    /// Whether the design went through the bilinear (Tustin) map.
    pub bilinear: bool,
    /// The γ-iteration, in order.
    pub iterations: Vec<GammaStep>,
    /// Things the user should know.
    pub warnings: Vec<String>,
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

impl From<SynthError> for Error {
    fn from(e: SynthError) -> Self {
        let msg = e.to_string();
        match &e {
            SynthError::InvalidOptions { .. } | SynthError::PartitionDoesNotFit { .. } => {
                Error::Input(InputError::new(msg))
            }
            SynthError::D12NotFullColumnRank { .. } => Error::Input(InputError::new(msg).hint(
                "penalise every control in the errors (a weight Wu with a nonzero feed-through)",
            )),
            SynthError::D21NotFullRowRank { .. } => Error::Input(InputError::new(msg).hint(
                "add a small measurement-noise weight on every measurement (a regularisation)",
            )),
            SynthError::NotStabilizable { .. } | SynthError::NotDetectable { .. } => {
                Error::Input(InputError::new(msg).hint(
                    "weights with poles on the imaginary axis or in the right half plane must be \
                     moved slightly into the left half plane (e.g. an integrator 1/s → 1/(s + ε))",
                ))
            }
            SynthError::P12ZeroOnAxis { uncontrolled_mode: true, .. } => {
                Error::Input(InputError::new(msg).hint(
                    "a pole on the imaginary axis that the controls cannot move, typically in a weight on a disturbance or reference (e.g. Vd = 1/s): move it slightly into the left half plane (1/s → 1/(s + ε))",
                ))
            }
            SynthError::P12ZeroOnAxis { .. } => Error::Input(InputError::new(msg).hint(
                "a zero on the imaginary axis from the controls to the errors, typically of the control weight Wu or of the plant: move it slightly into the left half plane",
            )),
            SynthError::P21ZeroOnAxis { unmeasured_mode: true, .. } => {
                Error::Input(InputError::new(msg).hint(
                    "a pole on the imaginary axis that the measurements do not see, typically in a performance (error) weight (e.g. We = 1/s): move it slightly into the left half plane (1/s → 1/(s + ε))",
                ))
            }
            SynthError::P21ZeroOnAxis { .. } => Error::Input(InputError::new(msg).hint(
                "a zero on the imaginary axis from the disturbances to the measurements, typically of a noise or disturbance weight or of the plant: move it slightly into the left half plane",
            )),
            SynthError::Infeasible { .. } => Error::Verdict(msg),
            SynthError::IllPosedLoopShift { .. }
            | SynthError::Breakdown { .. }
            | SynthError::VerificationFailed { .. } => Error::Numerical(msg),
        }
    }
}

/// The stabilizing solutions and gains at one feasible γ.
struct GammaSolution {
    x: Mat,
    y: Mat,
    f: Mat,
    l: Mat,
    rho: f64,
}

/// The D11 blocks of the normalised plant: rows (p1 − m2, m2), columns (m1 − p2, p2).
struct D11Blocks {
    d1111: Mat,
    d1112: Mat,
    d1121: Mat,
    d1122: Mat,
}

fn d11_blocks(np: &NormalisedPlant) -> D11Blocks {
    let (m1, m2, p1, p2) = np.dims();
    let (r, c) = (p1 - m2, m1 - p2);
    let d = &np.d11;
    D11Blocks {
        d1111: d.view((0, 0), (r, c)).into_owned(),
        d1112: d.view((0, c), (r, p2)).into_owned(),
        d1121: d.view((r, 0), (m2, c)).into_owned(),
        d1122: d.view((r, c), (m2, p2)).into_owned(),
    }
}

fn sigma_max(m: &Mat) -> f64 {
    if m.is_empty() {
        0.0
    } else {
        m.singular_values().max()
    }
}

/// The lower bound on γ that D11 sets: max(σ̄[D1111 D1112], σ̄[D1111; D1121]) (ZDG §17.1).
fn d11_bound(b: &D11Blocks) -> f64 {
    let top = {
        let mut m = Mat::zeros(b.d1111.nrows(), b.d1111.ncols() + b.d1112.ncols());
        m.columns_mut(0, b.d1111.ncols()).copy_from(&b.d1111);
        m.columns_mut(b.d1111.ncols(), b.d1112.ncols()).copy_from(&b.d1112);
        m
    };
    let left = {
        let mut m = Mat::zeros(b.d1111.nrows() + b.d1121.nrows(), b.d1111.ncols());
        m.rows_mut(0, b.d1111.nrows()).copy_from(&b.d1111);
        m.rows_mut(b.d1111.nrows(), b.d1121.nrows()).copy_from(&b.d1121);
        m
    };
    sigma_max(&top).max(sigma_max(&left))
}

fn hamiltonian(a: &Mat, g: &Mat, q: &Mat) -> Mat {
    let n = a.nrows();
    let mut h = Mat::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

fn breakdown(step: &str, reason: impl fmt::Display) -> SynthError {
    SynthError::Breakdown { step: step.to_string(), reason: reason.to_string() }
}

/// Solves one Riccati equation of the γ-test; a missing solution is an infeasible γ.
///
/// With `Q = 0` (D12 square and no error beyond the controls, as in python-control's
/// one-state test plant) the Hamiltonian is block triangular, its eigenvalues are those of
/// ±A, and SB02MD's scaling σ = √(‖Q‖/‖G‖) is undefined, so its G block, of size γ⁻²
/// for small γ, would set the scale of the solver's relative boundary test (‖H‖ = 2e10 at
/// γ = 7e-6, reporting eigenvalues ±2 as on the axis). The symplectic similarity
/// `diag(tI, I/t)` turns `(G, Q, X)` into `(G/t², t²Q, t²X)`; with Q = 0, t² = ‖G‖/‖A‖
/// brings G to the size of A and leaves the equation otherwise unchanged.
fn riccati_solution(
    which: Riccati,
    gamma: f64,
    a: &Mat,
    g: &Mat,
    q: &Mat,
) -> Result<Result<Mat, GammaFailure>, SynthError> {
    let (a_norm, g_norm) = (a.norm(), g.norm());
    let t2 = if q.norm() == 0.0 && a_norm > 0.0 && g_norm > a_norm && g_norm.is_finite() {
        g_norm / a_norm
    } else {
        1.0
    };
    let g = &(g / t2);
    let h = hamiltonian(a, g, q);
    if h.iter().any(|v| !v.is_finite()) {
        return Err(breakdown(
            &format!("Hamiltonian of {which} at γ = {gamma:.6}"),
            "an entry overflowed (not finite): the plant data is too badly scaled",
        ));
    }
    let sol = match hamiltonian_stabilizing_solution(&h) {
        Ok(s) => s,
        Err(RiccatiError::EigenvaluesOnBoundary { distance, threshold, condition, .. }) => {
            return Ok(Err(GammaFailure::HamiltonianOnAxis {
                which,
                gamma,
                distance,
                threshold,
                condition,
            }))
        }
        Err(
            e @ (RiccatiError::SingularU1 { .. }
            | RiccatiError::StableSubspaceDimension { .. }
            | RiccatiError::NotStabilizing { .. }),
        ) => return Ok(Err(GammaFailure::NotStabilizing { which, gamma, reason: e.to_string() })),
        Err(e) => return Err(breakdown(&format!("{which} at γ = {gamma:.6}"), e)),
    };
    let x = sol.x.clone();
    if x.iter().any(|v| !v.is_finite()) {
        return Err(breakdown(&format!("{which} at γ = {gamma:.6}"), "solution not finite"));
    }
    if x.nrows() > 0 {
        let ev = x.clone().symmetric_eigenvalues();
        let (min_eig, max_eig) = (ev.min(), ev.max());
        // Positive semidefinite up to the solver's accuracy: a computed X with residual
        // ~1e-13 and moderate conditioning has eigenvalue errors far below 1e-8 of its
        // scale, max(‖X‖, ‖Q‖/‖A‖) (the second term is the size of the linear solution),
        // plus the first-order error of the stable invariant subspace, ε‖H‖/min|Re λ|
        // (Stewart & Sun 1990, ch. V), which is what remains when X ≈ 0.
        let tiny = f64::MIN_POSITIVE;
        let scale = max_eig.abs().max(min_eig.abs()).max(q.norm() / a.norm().max(tiny));
        let subspace = 1e2 * h.nrows() as f64 * EPS * h.norm() / sol.min_abs_real_eig;
        if min_eig < -(PSD_TOL * scale + subspace) {
            return Ok(Err(GammaFailure::NotPositiveSemidefinite {
                which,
                gamma,
                min_eig: min_eig / t2,
                max_eig: max_eig / t2,
            }));
        }
    }
    Ok(Ok(x / t2))
}

/// Relative tolerance of the semidefiniteness test (see [`riccati_solution`]).
const PSD_TOL: f64 = 1e-8;

/// ρ(XY) for symmetric positive semidefinite X, Y: λmax(X^½ Y X^½).
fn spectral_radius_xy(x: &Mat, y: &Mat) -> f64 {
    if x.nrows() == 0 {
        return 0.0;
    }
    let e = x.clone().symmetric_eigen();
    let sq = e.eigenvalues.map(|v| v.max(0.0).sqrt());
    let xh = &e.eigenvectors * Mat::from_diagonal(&sq) * e.eigenvectors.transpose();
    let m = &xh * y * &xh;
    let m = (&m + m.transpose()) * 0.5;
    m.symmetric_eigenvalues().max().max(0.0)
}

/// The γ-test of step 2 (module docs) with the gains F, L of step 3.
fn gamma_test(
    np: &NormalisedPlant,
    blocks: &D11Blocks,
    bound: f64,
    gamma: f64,
) -> Result<Result<GammaSolution, GammaFailure>, SynthError> {
    if gamma <= bound {
        return Ok(Err(GammaFailure::BelowD11Bound { gamma, bound }));
    }
    let _ = blocks;
    let (m1, m2, p1, p2) = np.dims();
    let n = np.a.nrows();
    let g2 = gamma * gamma;
    // D1• = [D11 D12], D12 = [0; I]; D•1 = [D11; D21], D21 = [0 I].
    let mut d1_dot = Mat::zeros(p1, m1 + m2);
    d1_dot.columns_mut(0, m1).copy_from(&np.d11);
    d1_dot.view_mut((p1 - m2, m1), (m2, m2)).fill_with_identity();
    let mut d_dot1 = Mat::zeros(p1 + p2, m1);
    d_dot1.rows_mut(0, p1).copy_from(&np.d11);
    d_dot1.view_mut((p1, m1 - p2), (p2, p2)).fill_with_identity();
    let mut b = Mat::zeros(n, m1 + m2);
    b.columns_mut(0, m1).copy_from(&np.b1);
    b.columns_mut(m1, m2).copy_from(&np.b2);
    let mut c = Mat::zeros(p1 + p2, n);
    c.rows_mut(0, p1).copy_from(&np.c1);
    c.rows_mut(p1, p2).copy_from(&np.c2);

    let mut r = d1_dot.transpose() * &d1_dot;
    for i in 0..m1 {
        r[(i, i)] -= g2;
    }
    let mut rt = &d_dot1 * d_dot1.transpose();
    for i in 0..p1 {
        rt[(i, i)] -= g2;
    }
    let rinv =
        r.try_inverse().ok_or_else(|| breakdown("R = D1•ᵀD1• − diag(γ²I, 0)", "singular"))?;
    let rtinv =
        rt.try_inverse().ok_or_else(|| breakdown("R̃ = D•1D•1ᵀ − diag(γ²I, 0)", "singular"))?;

    // H∞ = [Ã, −G; −Q, −Ãᵀ] with Ã = A − B R⁻¹ D1•ᵀ C1, G = B R⁻¹ Bᵀ,
    // Q = C1ᵀ (I − D1• R⁻¹ D1•ᵀ) C1.
    let s1 = d1_dot.transpose() * &np.c1; // D1•ᵀ C1, m × n
    let ax = &np.a - &b * &rinv * &s1;
    let gx = &b * &rinv * b.transpose();
    let qx = np.c1.transpose() * &np.c1 - s1.transpose() * &rinv * &s1;
    let x = match riccati_solution(Riccati::X, gamma, &ax, &gx, &((&qx + qx.transpose()) * 0.5))? {
        Ok(x) => x,
        Err(f) => return Ok(Err(f)),
    };
    // J∞ likewise with Aᵀ, C, B1, D•1.
    let s2 = &np.b1 * d_dot1.transpose(); // B1 D•1ᵀ, n × (p1 + p2)
    let ay = np.a.transpose() - c.transpose() * &rtinv * s2.transpose();
    let gy = c.transpose() * &rtinv * &c;
    let qy = &np.b1 * np.b1.transpose() - &s2 * &rtinv * s2.transpose();
    let y = match riccati_solution(Riccati::Y, gamma, &ay, &gy, &((&qy + qy.transpose()) * 0.5))? {
        Ok(y) => y,
        Err(f) => return Ok(Err(f)),
    };
    let rho = spectral_radius_xy(&x, &y);
    if rho >= g2 {
        return Ok(Err(GammaFailure::SpectralRadius { gamma, rho, gamma_sq: g2 }));
    }
    let f = -&rinv * (&s1 + b.transpose() * &x);
    let l = -(&s2 + &y * c.transpose()) * &rtinv;
    Ok(Ok(GammaSolution { x, y, f, l, rho }))
}

/// The central controller of step 3 (module docs) for the normalised plant.
fn central_controller(
    np: &NormalisedPlant,
    blocks: &D11Blocks,
    gamma: f64,
    sol: &GammaSolution,
) -> Result<StateSpace, SynthError> {
    let (m1, m2, p1, p2) = np.dims();
    let n = np.a.nrows();
    let g2 = gamma * gamma;
    let f12 = sol.f.rows(m1 - p2, p2).into_owned();
    let f2 = sol.f.rows(m1, m2).into_owned();
    let l12 = sol.l.columns(p1 - m2, m2).into_owned();
    let l2 = sol.l.columns(p1, p2).into_owned();
    let d11_hat = if blocks.d1111.is_empty() {
        -&blocks.d1122
    } else {
        let r = blocks.d1111.nrows();
        let m = Mat::identity(r, r) * g2 - &blocks.d1111 * blocks.d1111.transpose();
        let mi = m.try_inverse().ok_or_else(|| breakdown("γ²I − D1111 D1111ᵀ", "singular"))?;
        -(&blocks.d1121 * blocks.d1111.transpose() * mi * &blocks.d1112) - &blocks.d1122
    };
    let zi = Mat::identity(n, n) - &sol.y * &sol.x / g2;
    let z = zi.try_inverse().ok_or_else(|| breakdown("Z = (I − γ⁻²Y∞X∞)⁻¹", "singular"))?;
    let mut b = Mat::zeros(n, m1 + m2);
    b.columns_mut(0, m1).copy_from(&np.b1);
    b.columns_mut(m1, m2).copy_from(&np.b2);
    let c2f = &np.c2 + &f12;
    let bk = &z * (-&l2 + (&np.b2 + &l12) * &d11_hat);
    let ck = &f2 - &d11_hat * &c2f;
    let ak = &np.a + &b * &sol.f - &bk * &c2f;
    StateSpace::new(ak, bk, ck, d11_hat, TimeBase::Continuous)
        .map_err(|e| breakdown(&format!("central controller at γ = {gamma:.6}"), e))
}

/// The smallest γ the halving tries, relative to the start γ0 ≥ 1: 2⁻²⁶ ≈ √ε. Below it the
/// γ-test mixes entries of size γ⁻² with the plant's O(1) ones (after normalisation, D12 and
/// D21 hold identities), beyond what double precision separates (γ² is then below ε of
/// `D1•ᵀD1•` in R), and the delivered controller's closed loop is at the rounding level
/// of its own evaluation, so its check against (1 + tol)·γ would measure rounding.
pub const GAMMA_FLOOR_REL: f64 = 1.0 / 67_108_864.0;

/// The largest γ tried when none is given: 2⁶⁰ (a plant that meets the assumptions is
/// feasible for large enough γ, so this only stops a runaway on broken data).
const GAMMA_CEILING: f64 = 1.152921504606847e18;

/// The γ-iteration (step 4) on a normalised continuous plant: (γ_opt, γ_lower, log).
fn gamma_iteration(
    prep: &Prepared,
    opts: &HinfOptions,
) -> Result<(f64, Option<f64>, Vec<GammaStep>), SynthError> {
    let (np, blocks, bound) = (&prep.np, &prep.blocks, prep.bound);
    let gmax = opts.gamma_max.unwrap_or(GAMMA_CEILING);
    let mut log = Vec::new();
    let test = |gamma: f64, log: &mut Vec<GammaStep>| -> Result<Option<GammaFailure>, SynthError> {
        let r = gamma_test(np, blocks, bound, gamma)?;
        let (outcome, failure) = match r {
            Ok(s) => (GammaOutcome::Feasible { rho_over_gamma_sq: s.rho / (gamma * gamma) }, None),
            Err(f) => {
                let f = failure_in_plant_units(f, prep.time_scale);
                (GammaOutcome::Infeasible(f.clone()), Some(f))
            }
        };
        log.push(GammaStep { gamma, outcome });
        Ok(failure)
    };
    let start = (2.0 * bound).max(1.0).min(gmax);
    let (mut lo, mut hi): (Option<f64>, Option<f64>) = (None, None);
    if bound > 0.0 {
        lo = Some(bound);
    }
    match test(start, &mut log)? {
        None => {
            hi = Some(start);
            // Halve until infeasible (or until the D11 bound, which is infeasible).
            let floor = start * GAMMA_FLOOR_REL;
            let mut g = start;
            while lo.is_none_or_below(g / 2.0) && g / 2.0 > floor {
                g /= 2.0;
                match test(g, &mut log)? {
                    None => hi = Some(g),
                    Some(_) => {
                        lo = Some(g);
                        break;
                    }
                }
            }
        }
        Some(mut failure) => {
            lo = Some(start);
            let mut g = start;
            while hi.is_none() {
                if g >= gmax {
                    return Err(SynthError::Infeasible { gamma_max: g, failure });
                }
                g = (2.0 * g).min(gmax);
                match test(g, &mut log)? {
                    None => hi = Some(g),
                    Some(f) => {
                        lo = Some(g);
                        failure = f;
                    }
                }
            }
        }
    }
    let mut hi = hi.expect("an upper bound was found");
    while let Some(l) = lo {
        if hi - l <= opts.gamma_tol_rel * hi {
            break;
        }
        let g = if l > 0.0 { (l * hi).sqrt() } else { 0.5 * hi };
        match test(g, &mut log)? {
            None => hi = g,
            Some(_) => lo = Some(g),
        }
    }
    Ok((hi, lo, log))
}

/// `lo` is unknown or lies below `g`: halving may continue.
trait BelowOrNone {
    fn is_none_or_below(&self, g: f64) -> bool;
}
impl BelowOrNone for Option<f64> {
    fn is_none_or_below(&self, g: f64) -> bool {
        match self {
            None => true,
            Some(l) => *l < g,
        }
    }
}

/// A plant made ready for γ-tests: continuous, D22 removed, normalised, assumptions checked.
struct Prepared {
    np: NormalisedPlant,
    blocks: D11Blocks,
    bound: f64,
    d22: Mat,
    bilinear: bool,
    /// α of [`normalise_units`]: the γ-tests run on P(α s).
    time_scale: f64,
}

fn prepare(plant: &GeneralizedPlant, opts: &HinfOptions) -> Result<Prepared, SynthError> {
    check_options(opts)?;
    let sys = &plant.sys;
    let (nmeas, ncon) = (plant.nmeas, plant.ncon);
    if nmeas == 0 || ncon == 0 || nmeas >= sys.noutputs() || ncon >= sys.ninputs() {
        return Err(SynthError::PartitionDoesNotFit {
            nmeas,
            ncon,
            outputs: sys.noutputs(),
            inputs: sys.ninputs(),
        });
    }
    let (cont, bilinear) = match sys.time {
        TimeBase::Continuous => (sys.clone(), false),
        TimeBase::Discrete { dt } => {
            let c = d2c_tustin(sys, None).map_err(|e| {
                breakdown(&format!("inverse Tustin map of the plant (dt = {dt} s)"), e)
            })?;
            (c, true)
        }
    };
    let (p1, m1) = (cont.noutputs() - nmeas, cont.ninputs() - ncon);
    let d22 = cont.d.view((p1, m1), (nmeas, ncon)).into_owned();
    // Every verdict on the plant in normalised units (time and states), so that none
    // depends on the time unit or the state coordinates the plant came in.
    let UnitScaledPlant { sys: scaled, time_scale } = normalise_units(&cont);
    let np = normalise(&scaled, nmeas, ncon, opts.rank_tol)?;
    let in_plant_units = |e: SynthError| error_in_plant_units(e, time_scale);
    // The zeros on the axis first: they assume nothing else, and an unseen integrator is
    // structurally a zero of P21 (or P12) on the axis before it is an undetectable mode.
    p12_no_zeros_on_axis(&np).map_err(in_plant_units)?;
    p21_no_zeros_on_axis(&np).map_err(in_plant_units)?;
    stabilizable(&scaled.a, &scaled.b.columns(m1, ncon).into_owned()).map_err(in_plant_units)?;
    detectable(&scaled.c.rows(p1, nmeas).into_owned(), &scaled.a).map_err(in_plant_units)?;
    let blocks = d11_blocks(&np);
    let bound = d11_bound(&blocks);
    Ok(Prepared { np, blocks, bound, d22, bilinear, time_scale })
}

/// An assumption's error with its frequencies and modes in the plant's time unit (the tests
/// run on the plant in normalised units, `P(α s)`, whose frequencies are those of P over α).
fn error_in_plant_units(e: SynthError, alpha: f64) -> SynthError {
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
fn failure_in_plant_units(f: GammaFailure, alpha: f64) -> GammaFailure {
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

/// The central controller at `gamma` in the plant's time base, verified.
fn deliver(
    plant: &GeneralizedPlant,
    prep: &Prepared,
    gamma: f64,
    opts: &HinfOptions,
) -> Result<(StateSpace, f64, ClosedLoopCheck), SynthError> {
    let sol = match gamma_test(&prep.np, &prep.blocks, prep.bound, gamma)? {
        Ok(s) => s,
        Err(failure) => {
            let failure = failure_in_plant_units(failure, prep.time_scale);
            return Err(SynthError::Infeasible { gamma_max: gamma, failure });
        }
    };
    let k_norm = central_controller(&prep.np, &prep.blocks, gamma, &sol)?;
    let k0 = prep.np.denormalise_controller(&k_norm)?;
    let k_cont =
        controller_in_plant_units(&loop_shift_controller(&k0, &prep.d22)?, prep.time_scale);
    let controller = match plant.sys.time {
        TimeBase::Continuous => k_cont,
        TimeBase::Discrete { dt } => c2d_tustin(&k_cont, dt, None)
            .map_err(|e| breakdown(&format!("Tustin map of the controller (dt = {dt} s)"), e))?,
    };
    let check = verify_closed_loop(plant, &controller, gamma, opts.verify_tol_rel)?;
    Ok((controller, sol.rho / (gamma * gamma), check))
}

/// Designs the H∞ (sub)optimal central controller of a generalized plant by γ-iteration
/// (module docs). Continuous plants directly; discrete plants through the inverse Tustin
/// map, with the controller mapped back to the plant's sample time.
pub fn hinfsyn(plant: &GeneralizedPlant, opts: &HinfOptions) -> Result<HinfDesign, SynthError> {
    let prep = prepare(plant, opts)?;
    let (gamma, gamma_lower, mut iterations) = gamma_iteration(&prep, opts)?;
    // The central controller at (1 + margin) γ_opt; where it does not verify (near γ_opt
    // the Riccati solutions of a plant with lightly damped modes can be too inaccurate for
    // the controller to reach γ), at doubled margins, up to [`MAX_MARGIN_DOUBLINGS`] times,
    // with a warning: the verification, independent of the Riccati algebra, decides.
    let mut margin = opts.suboptimal_margin;
    let mut retried = Vec::new();
    let (gamma_delivered, controller, rho_over_gamma_sq, check) = loop {
        let gamma_delivered = (1.0 + margin) * gamma;
        let attempt = deliver(plant, &prep, gamma_delivered, opts).map_err(|e| match e {
            SynthError::Infeasible { failure, .. } => breakdown(
                &format!("delivered controller at γ = {gamma_delivered:.6} (γ_opt = {gamma:.6})"),
                format!("the γ-test is not monotone here: {failure}"),
            ),
            other => other,
        });
        match attempt {
            Ok((k, rho, check)) => break (gamma_delivered, k, rho, check),
            Err(e) if retried.len() < MAX_MARGIN_DOUBLINGS && margin > 0.0 => {
                retried.push(format!("{gamma_delivered:.6}: {e}"));
                margin *= 2.0;
            }
            Err(e) => return Err(e),
        }
    };
    iterations.push(GammaStep {
        gamma: gamma_delivered,
        outcome: GammaOutcome::Feasible { rho_over_gamma_sq },
    });
    let mut warnings = Vec::new();
    if !retried.is_empty() {
        warnings.push(format!(
            "the central controller did not verify at {} (γ_opt = {gamma:.6}); delivered at γ = {gamma_delivered:.6}, {:.1} % above γ_opt",
            retried.join("; "),
            100.0 * (gamma_delivered / gamma - 1.0)
        ));
    }
    if gamma_lower.is_none() {
        warnings.push(format!(
            "every γ tried is feasible, down to {gamma:.3e} (√ε of the first γ tried): γ_opt is zero to working precision (the controller can make T_zw vanish), so no infeasible γ brackets it (gamma_lower is null)"
        ));
    }
    let (r12, r21) = (prep.np.rcond_d12, prep.np.rcond_d21);
    if r12 < 1e-6 || r21 < 1e-6 {
        warnings.push(format!(
            "D12 or D21 is badly conditioned (σmin/σmax = {r12:.2e}, {r21:.2e}): the scaled plant has large entries"
        ));
    }
    Ok(HinfDesign {
        controller,
        gamma,
        gamma_lower,
        gamma_delivered,
        d11_bound: prep.bound,
        closed_loop_norm: check.norm,
        closed_loop_peak_rad_s: check.peak_rad_s,
        closed_loop_max_pole: check.max_pole,
        rcond_d12_d21: (r12, r21),
        bilinear: prep.bilinear,
        iterations,
        warnings,
    })
}

/// The central controller for a given γ, without iteration (cf. SB10FD): fails with
/// [`SynthError::Infeasible`] naming the condition if no controller achieves γ. Returns the
/// controller (plant's time base) and the verified closed-loop figures.
pub fn hinf_controller_at(
    plant: &GeneralizedPlant,
    gamma: f64,
    opts: &HinfOptions,
) -> Result<(StateSpace, ClosedLoopCheck), SynthError> {
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(SynthError::InvalidOptions { what: format!("γ must be > 0, found {gamma}") });
    }
    let prep = prepare(plant, opts)?;
    let (k, _, check) = deliver(plant, &prep, gamma, opts)?;
    Ok((k, check))
}

/// Whether a controller with ‖T_zw‖∞ < γ exists (the γ-test of step 2 alone, without the
/// central controller and its verification): `Ok(Ok(ρ(X∞Y∞)/γ²))` when it does,
/// `Ok(Err(condition))` naming the condition that fails when it does not. The cheap test
/// for searches over a plant family (the `We` tuning); cf. the feasibility part of SB10FD.
pub fn hinf_feasible(
    plant: &GeneralizedPlant,
    gamma: f64,
    opts: &HinfOptions,
) -> Result<Result<f64, GammaFailure>, SynthError> {
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(SynthError::InvalidOptions { what: format!("γ must be > 0, found {gamma}") });
    }
    let prep = prepare(plant, opts)?;
    Ok(gamma_test(&prep.np, &prep.blocks, prep.bound, gamma)?
        .map(|s| s.rho / (gamma * gamma))
        .map_err(|f| failure_in_plant_units(f, prep.time_scale)))
}

fn check_options(o: &HinfOptions) -> Result<(), SynthError> {
    let bad = |what: String| Err(SynthError::InvalidOptions { what });
    if !(o.gamma_tol_rel > 0.0 && o.gamma_tol_rel < 1.0) {
        return bad(format!("gamma_tol_rel must be in (0, 1), found {}", o.gamma_tol_rel));
    }
    if let Some(g) = o.gamma_max {
        if !(g.is_finite() && g > 0.0) {
            return bad(format!("gamma_max must be a positive number, found {g}"));
        }
    }
    if !(o.suboptimal_margin > 0.0 && o.suboptimal_margin.is_finite()) {
        return bad(format!("suboptimal_margin must be > 0, found {}", o.suboptimal_margin));
    }
    if !(o.verify_tol_rel >= 0.0 && o.verify_tol_rel.is_finite()) {
        return bad(format!("verify_tol_rel must be ≥ 0, found {}", o.verify_tol_rel));
    }
    if !(o.rank_tol > 0.0 && o.rank_tol < 1.0) {
        return bad(format!("rank_tol must be in (0, 1), found {}", o.rank_tol));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plant from `tests/fixtures/reference/<name>/plant.json` (the reference layout: A, B, C,
    /// D, dt, nmeas, ncon).
    pub(crate) fn reference_plant(name: &str) -> GeneralizedPlant {
        let path =
            format!("{}/tests/fixtures/reference/{name}/plant.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let m = |k: &str| {
            let rows = v[k].as_array().unwrap();
            let cols = rows[0].as_array().unwrap().len();
            Mat::from_fn(rows.len(), cols, |i, j| rows[i][j].as_f64().unwrap())
        };
        let sys = StateSpace::new(m("A"), m("B"), m("C"), m("D"), TimeBase::Continuous).unwrap();
        GeneralizedPlant {
            sys,
            nmeas: v["nmeas"].as_u64().unwrap() as usize,
            ncon: v["ncon"].as_u64().unwrap() as usize,
        }
    }

    /// A figure from `tests/fixtures/reference/<name>/<file>` at the JSON pointer `ptr`.
    pub(crate) fn reference_number(name: &str, file: &str, ptr: &str) -> f64 {
        let path = format!("{}/tests/fixtures/reference/{name}/{file}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v.pointer(ptr).and_then(|x| x.as_f64()).unwrap_or_else(|| panic!("{path}: {ptr}"))
    }

    /// γ_opt within 2e-4 relative of SB10AD's (slycot 0.7.1, bisection to 1e-9:
    /// `out_hinf_tight.json: gamma_opt`), and the delivered controller verified.
    fn check_reference(name: &str) -> HinfDesign {
        let p = reference_plant(name);
        let d = hinfsyn(&p, &HinfOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let want = reference_number(name, "out_hinf_tight.json", "/gamma_opt");
        let rel = (d.gamma - want).abs() / want;
        assert!(rel <= 2e-4, "{name}: γ_opt {} vs SB10AD {want} (rel {rel:.2e})", d.gamma);
        let lo = d.gamma_lower.expect("a bracket");
        assert!(
            lo <= want * (1.0 + 1e-9) && d.gamma >= want * (1.0 - 1e-9),
            "{name}: [{lo}, {}] ∌ {want}",
            d.gamma
        );
        assert!(d.closed_loop_max_pole < 0.0);
        assert!(d.closed_loop_norm <= d.gamma_delivered * (1.0 + 1e-3));
        d
    }

    /// The central controller at the reference's 1.1·γ_opt (`out_hinf.json: suboptimal`,
    /// SB10AD at that γ, closed-loop norm by AB13DD): the same transfer function, so the
    /// closed-loop norms agree to the norm computation's accuracy (1e-9 relative, taken 1e-7).
    fn check_suboptimal(name: &str) {
        let p = reference_plant(name);
        let g = reference_number(name, "out_hinf.json", "/suboptimal/gamma");
        let want = reference_number(name, "out_hinf.json", "/suboptimal/closed_loop_hinf_norm");
        let (_, check) = hinf_controller_at(&p, g, &HinfOptions::default()).unwrap();
        let rel = (check.norm - want).abs() / want;
        assert!(rel < 1e-7, "{name}: ‖Fl(P, K)‖∞ {} vs {want} (rel {rel:.2e})", check.norm);
    }

    #[test]
    fn suboptimal_controllers_match_sb10ad_closed_loop_norms() {
        for name in ["a_mixsens", "a_mixsens_wu1", "b_2dof_wuconst"] {
            check_suboptimal(name);
        }
    }

    /// The failure that `hinf_controller_at` reports for `gamma`.
    fn failure_at(p: &GeneralizedPlant, gamma: f64) -> GammaFailure {
        match hinf_controller_at(p, gamma, &HinfOptions::default()) {
            Err(SynthError::Infeasible { failure, .. }) => failure,
            other => panic!("expected an infeasible γ = {gamma}, got {other:?}"),
        }
    }

    #[test]
    fn gamma_below_the_d11_bound_is_named() {
        // a_mixsens: D11 = [W1(∞); 0] = [2/3; 0] (W1 = (s/1.5 + 10)/(s + 1e-3)), so no γ ≤ 2/3.
        let p = reference_plant("a_mixsens");
        let f = failure_at(&p, 0.5);
        match &f {
            GammaFailure::BelowD11Bound { bound, .. } => assert!((bound - 2.0 / 3.0).abs() < 1e-12),
            other => panic!("{other}"),
        }
        assert!(f.to_string().contains("feed-through from disturbances to errors"), "{f}");
    }

    #[test]
    fn hamiltonian_eigenvalues_on_the_axis_are_named() {
        // b_2dof_wuconst at γ = 0.3 (γ_opt = 0.892): H∞ has imaginary eigenvalues.
        let f = failure_at(&reference_plant("b_2dof_wuconst"), 0.3);
        assert!(matches!(f, GammaFailure::HamiltonianOnAxis { which: Riccati::X, .. }), "{f}");
        assert!(f.to_string().contains("eigenvalues on the imaginary axis"), "{f}");
    }

    #[test]
    fn indefinite_riccati_solution_is_named() {
        // b_2dof_wuconst at γ = 0.5: H∞ has a stabilizing solution, but it is indefinite.
        let f = failure_at(&reference_plant("b_2dof_wuconst"), 0.5);
        assert!(
            matches!(f, GammaFailure::NotPositiveSemidefinite { which: Riccati::X, min_eig, .. } if min_eig < 0.0),
            "{f}"
        );
        assert!(f.to_string().contains("not positive semidefinite"), "{f}");
    }

    /// ẋ = x + b1·w1 + u, z = [c1·x; u], y = x + w2 (D12 = [0; 1], D21 = [0 1] already
    /// normalised, D11 = 0).
    fn scalar_plant(b1: f64, c1: f64) -> GeneralizedPlant {
        let sys = StateSpace::new(
            Mat::from_row_slice(1, 1, &[1.0]),
            Mat::from_row_slice(1, 3, &[b1, 0.0, 1.0]),
            Mat::from_row_slice(3, 1, &[c1, 0.0, 1.0]),
            Mat::from_row_slice(3, 3, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
            TimeBase::Continuous,
        )
        .unwrap();
        GeneralizedPlant { sys, nmeas: 1, ncon: 1 }
    }

    #[test]
    fn riccati_without_a_stabilizing_solution_is_named() {
        // Scalar X∞ equation 2X − g X² + c1² = 0 with g = 1 − γ⁻² b1² (B2B2ᵀ − γ⁻²B1B1ᵀ).
        // With b1 = 2 at γ = 2, g = 1 − 0.25·4 = 0 exactly in floating point, so
        // H∞ = [1 0; −1 −1]: eigenvalues ±1 (off the axis), the stable eigenvector is
        // [0; 1], U1 = 0: the only solution of 2X + 1 = 0 is X = −1/2, which leaves the
        // closed loop A − gX = 1 unstable, so no stabilizing X∞ exists. Dually c1 = 2
        // makes the filter's g = C2ᵀC2 − γ⁻²C1ᵀC1 = 0 and no stabilizing Y∞ exists.
        let f = failure_at(&scalar_plant(2.0, 1.0), 2.0);
        assert!(matches!(f, GammaFailure::NotStabilizing { which: Riccati::X, .. }), "{f}");
        assert!(f.to_string().contains("X∞") && f.to_string().contains("no stabilizing"), "{f}");
        let f = failure_at(&scalar_plant(1.0, 2.0), 2.0);
        assert!(matches!(f, GammaFailure::NotStabilizing { which: Riccati::Y, .. }), "{f}");
        assert!(f.to_string().contains("Y∞") && f.to_string().contains("no stabilizing"), "{f}");
    }

    #[test]
    fn filter_riccati_not_semidefinite_is_named() {
        // The dual of indefinite_riccati_solution_is_named on the scalar plant: with c1 = 2
        // and γ = 1.9, the filter's g = 1 − 4/3.61 < 0, Y∞ = (1 + √(1 + g))/g < 0 (the
        // stabilizing root of 2Y − g Y² + 1 = 0), while X∞ (b1 = 1, g = 1 − 1/3.61 > 0)
        // exists and is positive.
        let f = failure_at(&scalar_plant(1.0, 2.0), 1.9);
        let g = 1.0 - 4.0 / (1.9f64 * 1.9);
        let y = (1.0 + (1.0 + g).sqrt()) / g;
        match &f {
            GammaFailure::NotPositiveSemidefinite { which: Riccati::Y, min_eig, .. } => {
                assert!((min_eig - y).abs() <= 1e-10 * y.abs(), "Y∞ = {min_eig}, expected {y}")
            }
            other => panic!("{other}"),
        }
        assert!(f.to_string().contains("Y∞") && f.to_string().contains("not positive"), "{f}");
    }

    #[test]
    fn coupling_condition_is_named() {
        // ẋ = x + w1 + u, z = [x; u], y = x + w2: X∞ = Y∞ = (1 + √(2 − γ⁻²))/(1 − γ⁻²) (the
        // scalar Riccati equation 2X − (1 − γ⁻²)X² + 1 = 0), both ≥ 0, but at γ = 1.5
        // ρ(X∞Y∞) = X∞² ≈ 16.3 ≥ γ² = 2.25.
        let sys = StateSpace::new(
            Mat::from_row_slice(1, 1, &[1.0]),
            Mat::from_row_slice(1, 3, &[1.0, 0.0, 1.0]),
            Mat::from_row_slice(3, 1, &[1.0, 0.0, 1.0]),
            Mat::from_row_slice(3, 3, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
            TimeBase::Continuous,
        )
        .unwrap();
        let p = GeneralizedPlant { sys, nmeas: 1, ncon: 1 };
        let f = failure_at(&p, 1.5);
        let g2inv: f64 = 1.0 / 2.25;
        let x = (1.0 + (2.0 - g2inv).sqrt()) / (1.0 - g2inv);
        match &f {
            GammaFailure::SpectralRadius { rho, .. } => {
                assert!((rho - x * x).abs() < 1e-10 * x * x, "ρ = {rho}, expected {}", x * x)
            }
            other => panic!("{other}"),
        }
        assert!(
            f.to_string().contains("coupling condition") && f.to_string().contains("ρ(X∞Y∞)"),
            "{f}"
        );
        // And the γ-iteration still finds the optimum of this plant: with X∞ = Y∞ = X(γ),
        // γ_opt solves X(γ) = γ.
        let d = hinfsyn(&p, &HinfOptions::default()).unwrap();
        let xg = |g: f64| {
            let t = 1.0 - 1.0 / (g * g);
            (1.0 + (1.0 + t).sqrt()) / t
        };
        assert!(xg(d.gamma) < d.gamma * (1.0 + 1e-12), "X(γ_opt) ≤ γ_opt");
        let lo = d.gamma_lower.unwrap();
        assert!(xg(lo) >= lo * (1.0 - 1e-12), "X(γ_lower) ≥ γ_lower");
    }

    #[test]
    fn infeasible_up_to_gamma_max_is_a_verdict_with_the_condition() {
        let p = reference_plant("a_mixsens");
        let o = HinfOptions { gamma_max: Some(0.8), ..HinfOptions::default() };
        let e = hinfsyn(&p, &o).unwrap_err();
        assert!(matches!(e, SynthError::Infeasible { gamma_max, .. } if gamma_max == 0.8), "{e}");
        assert!(matches!(Error::from(e.clone()), Error::Verdict(_)));
        assert!(e.to_string().contains("no H∞ controller with γ ≤ 0.8"), "{e}");
    }

    #[test]
    fn d22_is_removed_by_loop_shifting_and_restored_in_the_controller() {
        // a_mixsens with D22 = 0.5: Fl(P, K) must still be stable with the same γ_opt, since
        // K = K0 (I + D22 K0)⁻¹ gives the same closed loop as K0 with D22 = 0.
        let mut p = reference_plant("a_mixsens");
        p.sys.d[(2, 1)] = 0.5;
        let d = hinfsyn(&p, &HinfOptions::default()).unwrap();
        let want = reference_number("a_mixsens", "out_hinf_tight.json", "/gamma_opt");
        assert!((d.gamma - want).abs() <= 2e-4 * want, "{}", d.gamma);
        assert!(d.closed_loop_norm <= d.gamma_delivered * (1.0 + 1e-3));
    }

    /// `P(α s)` in the state coordinates `x = T x̃`, `T = diag(t)`: `(T⁻¹AT/α, T⁻¹B/α, CT, D)`.
    fn rescaled(p: &GeneralizedPlant, alpha: f64, t: &[f64]) -> GeneralizedPlant {
        let n = p.sys.nstates();
        let tm = Mat::from_diagonal(&nalgebra::DVector::from_column_slice(t));
        let ti =
            Mat::from_diagonal(&nalgebra::DVector::from_iterator(n, t.iter().map(|v| 1.0 / v)));
        let sys = StateSpace::new(
            &ti * &p.sys.a * &tm / alpha,
            &ti * &p.sys.b / alpha,
            &p.sys.c * &tm,
            p.sys.d.clone(),
            TimeBase::Continuous,
        )
        .unwrap();
        GeneralizedPlant { sys, ..p.clone() }
    }

    /// Issue 17 E: γ_opt must not depend on the time unit or the state coordinates. On main
    /// at 183b145, a_mixsens with x₁ in units 1e-4 gave γ = 0.93273 (+1 %, silently), and
    /// with the states scaled by (1, 1e4, 1e8, 1e-4) it was refused as "(A, B2) not
    /// stabilizable: mode λ = 0" (the mode is −0.001). Every reference plant, under time
    /// scaling by 10^±3 and diagonal similarities up to 1e±8 (each state alone, and
    /// mixed), gives the unscaled γ within the bisection tolerance, and that γ within 2e-4 of
    /// SB10AD's (`out_hinf_tight.json`).
    #[test]
    fn gamma_is_the_same_in_every_time_unit_and_state_coordinates() {
        let o = HinfOptions::default();
        for name in ["a_mixsens", "a_mixsens_wu1", "b_2dof_wuconst"] {
            let p = reference_plant(name);
            let n = p.sys.nstates();
            let want = reference_number(name, "out_hinf_tight.json", "/gamma_opt");
            let base = hinfsyn(&p, &o).unwrap().gamma;
            assert!((base - want).abs() <= 2e-4 * want, "{name}: {base} vs SB10AD {want}");
            let mut cases: Vec<(f64, Vec<f64>)> =
                [1e-3, 1e-1, 10.0, 1e3].iter().map(|&a| (a, vec![1.0; n])).collect();
            for i in 0..n {
                for f in [1e-8, 1e-4, 1e4, 1e8] {
                    let mut t = vec![1.0; n];
                    t[i] = f;
                    cases.push((1.0, t));
                }
            }
            let mixed: Vec<f64> = (0..n).map(|i| [1.0, 1e4, 1e8, 1e-4][i % 4]).collect();
            cases.push((1.0, mixed.clone()));
            cases.push((1e3, mixed));
            for (alpha, t) in cases {
                let d = hinfsyn(&rescaled(&p, alpha, &t), &o)
                    .unwrap_or_else(|e| panic!("{name} α = {alpha}, T = {t:?}: {e}"));
                assert!(
                    (d.gamma - base).abs() <= o.gamma_tol_rel * base,
                    "{name} α = {alpha}, T = {t:?}: γ {} vs {base}",
                    d.gamma
                );
                assert!(d.closed_loop_max_pole < 0.0);
            }
        }
    }

    /// RobustAndOptimalControl.jl's DC-servo example (hinfsynthesize test): G = 11.2/((s +
    /// 0.12)(s + 1e-5)) (the integrator moved to −1e-5), WS = (s/1.5 + 20)/(s + 2e-7), WU = 1,
    /// the S/KS plant z = [WS e; u], y = e = w − G u. Zeros of P21 at −2e-7, −1e-5, −0.12.
    fn dc_servo() -> GeneralizedPlant {
        let (ws0, ws_pole) = (1.0 / 1.5, 20.0 * 1e-8);
        let sys = StateSpace::new(
            Mat::from_row_slice(3, 3, &[-0.12, 0.0, 0.0, 1.0, -1e-5, 0.0, 0.0, -11.2, -ws_pole]),
            Mat::from_row_slice(3, 2, &[0.0, 1.0, 0.0, 0.0, 1.0, 0.0]),
            Mat::from_row_slice(
                3,
                3,
                &[0.0, -11.2 * ws0, 20.0 - ws_pole * ws0, 0.0, 0.0, 0.0, 0.0, -11.2, 0.0],
            ),
            Mat::from_row_slice(3, 2, &[ws0, 0.0, 0.0, 1.0, 1.0, 0.0]),
            TimeBase::Continuous,
        )
        .unwrap();
        GeneralizedPlant { sys, nmeas: 1, ncon: 1 }
    }

    /// Issue 17 D: on main at 183b145 the DC servo was refused ("P21 has a transmission zero
    /// on the imaginary axis at ω = 0", the axis test absolute for small |λ|) and solved with
    /// time scaled by 10. SB10AD (slycot 0.7.1, `sb10ad(…, gtol=1e-9)` on this plant built
    /// with python-control 0.10.2) gives γ_opt = 4.463187665 at α = 1 and 4.46318768 ± 2e-8
    /// at α = 1e-3 … 1e3.
    #[test]
    fn dc_servo_with_its_integrator_off_the_axis_is_solved_in_every_time_unit() {
        let want = 4.463187665;
        let o = HinfOptions::default();
        let p = dc_servo();
        for alpha in [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3] {
            let d = hinfsyn(&rescaled(&p, alpha, &[1.0; 3]), &o)
                .unwrap_or_else(|e| panic!("α = {alpha}: {e}"));
            let lo = d.gamma_lower.unwrap();
            assert!(lo <= want && want <= d.gamma, "α = {alpha}: [{lo}, {}] ∌ {want}", d.gamma);
            assert!(d.gamma - lo <= o.gamma_tol_rel * d.gamma);
            assert!(d.closed_loop_norm <= d.gamma_delivered * (1.0 + 1e-3));
        }
    }

    /// Issue 17 F, python-control's hinfsyn test plant (robust_test.py): ẋ = −x + w + u,
    /// z = x + u, y = x + w. Its closed loop can be made zero (γ_opt = 0: SB10AD returns
    /// 5e-10, its bisection's end) by K = −1/(s + 3) (Octave's and SB10AD's controller, in
    /// that test). On main at 183b145 the halving stopped at 7.07e-6, recorded as infeasible
    /// because "the Hamiltonian has eigenvalues on the imaginary axis (min |Re λ| = 2.0)":
    /// the Hamiltonian [−2, γ⁻²; 0, 2] with Q = 0, whose G block set the scale of the
    /// solver's relative test.
    #[test]
    fn gamma_opt_zero_is_reported_as_zero_not_as_an_axis_eigenvalue() {
        let sys = StateSpace::new(
            Mat::from_row_slice(1, 1, &[-1.0]),
            Mat::from_row_slice(1, 2, &[1.0, 1.0]),
            Mat::from_row_slice(2, 1, &[1.0, 1.0]),
            Mat::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]),
            TimeBase::Continuous,
        )
        .unwrap();
        let p = GeneralizedPlant { sys, nmeas: 1, ncon: 1 };
        for (alpha, t) in [(1.0, 1.0), (1e3, 1.0), (1e-3, 1e8)] {
            let d = hinfsyn(&rescaled(&p, alpha, &[t]), &HinfOptions::default()).unwrap();
            assert_eq!(d.gamma_lower, None, "α = {alpha}: {:?}", d.iterations);
            assert!(d.gamma <= 1e-7, "{}", d.gamma);
            assert!(d.warnings.iter().any(|w| w.contains("zero to working precision")));
            assert!(d
                .iterations
                .iter()
                .all(|s| matches!(s.outcome, GammaOutcome::Feasible { .. })));
            // The plant is P0(α s), so K(s) = K0(α s) = −1/(α s + 3) (at s real, ≥ 0).
            let k = &d.controller;
            let ks = |s: f64| k.c[(0, 0)] * k.b[(0, 0)] / (s - k.a[(0, 0)]) + k.d[(0, 0)];
            for s in [0.0, 1.0, 5.0] {
                let want = -1.0 / (alpha * s + 3.0);
                assert!(
                    (ks(s) - want).abs() <= 1e-9 * want.abs(),
                    "α = {alpha}: K({s}) = {}",
                    ks(s)
                );
            }
            assert!(d.closed_loop_norm <= 1e-12, "{}", d.closed_loop_norm);
        }
    }

    /// Issue 17 F: a true integrator in P21 (a_mixsens with W1's pole moved from −1e-3 to
    /// 0: the state that the measurement e does not see) was refused on main at 183b145 as
    /// "(C2, A) is not detectable: λ = 0", whose hint is about unstable weights in general;
    /// its structural reason is P21 losing rank at ω = 0 (SB10AD's INFO = 2), a pole of the
    /// performance weight that the measurement does not see.
    #[test]
    fn an_integrator_the_measurements_do_not_see_is_a_p21_zero_at_dc() {
        let mut p = reference_plant("a_mixsens");
        assert_eq!(p.sys.a[(0, 0)], -0.001);
        p.sys.a[(0, 0)] = 0.0;
        for alpha in [1e-3, 1.0, 1e3] {
            let e = hinfsyn(&rescaled(&p, alpha, &[1.0, 1e4, 1.0, 1e-4]), &HinfOptions::default())
                .unwrap_err();
            match &e {
                SynthError::P21ZeroOnAxis { omega_rad_s, unmeasured_mode: true } => {
                    assert!(omega_rad_s.abs() < 1e-9, "{e}")
                }
                other => panic!("α = {alpha}: expected P21ZeroOnAxis, got {other}"),
            }
            let Error::Input(ie) = Error::from(e) else { panic!("bad input") };
            assert!(ie.hint.unwrap().contains("performance (error) weight"));
        }
    }

    /// σ̄(Π⊥(jω) P11(jω)), Π⊥ = I − P12 (P12ᴴP12)⁻¹ P12ᴴ the projection on the errors that
    /// the controls cannot reach at ω: for every controller T_zw(jω) = P11 + P12·Q·P21 for
    /// some Q, and Π⊥ T_zw = Π⊥ P11, so ‖T_zw‖∞ ≥ this at every ω (the Parrott row bound;
    /// it is also where the Hamiltonian H∞ has the eigenvalue jω: det Φγ(jω) = 0 with
    /// Φγ = [P11 P12]ᴴ[P11 P12] − diag(γ²I, 0) means γ = σᵢ(Π⊥P11(jω))). From the
    /// frequency response alone, independent of the Riccati algebra.
    fn row_parrott_bound(p: &GeneralizedPlant, omega_rad_s: f64) -> f64 {
        let (p1, m1) = (p.sys.noutputs() - p.nmeas, p.sys.ninputs() - p.ncon);
        let g = &crate::lti::freq::freqresp(&p.sys, &[omega_rad_s])[0];
        let p11 = g.view((0, 0), (p1, m1)).into_owned();
        let p12 = g.view((0, m1), (p1, p.ncon)).into_owned();
        let gram = (p12.adjoint() * &p12).try_inverse().expect("P12(jω) has full column rank");
        let proj = nalgebra::DMatrix::<nalgebra::Complex<f64>>::identity(p1, p1)
            - &p12 * gram * p12.adjoint();
        (proj * p11).singular_values().max()
    }

    /// The bug this test is named after: on `tests/fixtures/gp_belts08.json` (the Fig. 5.4
    /// plant of a lightly damped design, 19 states, handed over in debug/; see
    /// tests/fixtures/README.md) hinfsyn at 3823d03 reported γ_opt = 0.894096 (bracket
    /// [0.894020, 0.894096]), and the central controllers at 1.05, 1.1 and 1.2·γ_opt gave
    /// ‖Fl(P, K)‖∞ = 1.1858, 1.1837, 1.1827, so they were delivered only at 1.4·γ_opt
    /// with a warning. The Hamiltonian H∞ has a pair of eigenvalues on the axis for every
    /// γ below 1.18262 (at γ = 1: ±j26.675, ±j29.003 rad/s, Re λ ≈ 1e-34 in 40-digit mpmath,
    /// κ(λ) ≈ 4e7–5e8 in the balanced Hamiltonian), computed at |Re λ| up to about 90 times the
    /// fixed boundary tolerance 1e-10·‖H‖, with one pair on each side so that the count of
    /// stable eigenvalues came out right. γ_opt is the Parrott row bound
    /// max_ω σ̄(Π⊥P11(jω)) = 1.1826228 at 27.8733 rad/s (numpy 2.4.6, bounded scalar search;
    /// [`row_parrott_bound`] recomputes it here), below which no controller exists, and no
    /// more than 1.18262285: SB10AD's central controller at γ = 1.1826 (slycot 0.7.1, JOB =
    /// 4) gives a stable closed loop of norm 1.18262285 (AB13DD, tol 1e-12). So γ_opt must
    /// come out within the bisection tolerance of 1.182623, and the controller at
    /// 1.05·γ_opt must verify without the margin retry.
    #[test]
    fn gp_belts08_gamma_is_not_below_the_parrott_bound() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gp_belts08.json");
        let (p, _, _) = crate::io::statespace::read_generalized_plant(std::path::Path::new(path))
            .unwrap_or_else(|e| panic!("{path}: {e}"));
        let bound =
            (0..=150).map(|i| row_parrott_bound(&p, 27.80 + 1e-3 * i as f64)).fold(0.0, f64::max);
        assert!((bound - 1.1826228).abs() <= 1e-6, "Parrott bound {bound}");
        let upper = 1.18262285;
        let o = HinfOptions::default();
        let d = hinfsyn(&p, &o).unwrap();
        let lo = d.gamma_lower.expect("a bracket");
        assert!(d.gamma >= bound, "γ_opt {} below the lower bound {bound}", d.gamma);
        assert!(lo <= upper, "γ_lower {lo} above an achieved closed-loop norm {upper}");
        assert!(d.gamma - lo <= o.gamma_tol_rel * d.gamma, "[{lo}, {}]", d.gamma);
        assert!(d.warnings.is_empty(), "{:?}", d.warnings);
        assert!((d.gamma_delivered - 1.05 * d.gamma).abs() <= 1e-12 * d.gamma);
        assert!(d.closed_loop_max_pole < 0.0);
        assert!(d.closed_loop_norm <= d.gamma_delivered * (1.0 + o.verify_tol_rel));
        // No controller beats the bound: a check of the verification's norm as well.
        assert!(d.closed_loop_norm >= bound * (1.0 - 1e-9), "{}", d.closed_loop_norm);
        // The steps below γ_opt fail because H∞ has eigenvalues on the axis, and where the
        // fixed tolerance did not see them, their own error bound did.
        let below: Vec<_> = d.iterations.iter().filter(|s| s.gamma < bound).collect();
        assert!(!below.is_empty());
        for s in &below {
            match &s.outcome {
                GammaOutcome::Infeasible(GammaFailure::HamiltonianOnAxis {
                    which: Riccati::X,
                    ..
                }) => {}
                other => panic!("γ = {}: {other:?}", s.gamma),
            }
        }
        assert!(below.iter().any(|s| matches!(
            &s.outcome,
            GammaOutcome::Infeasible(GammaFailure::HamiltonianOnAxis { condition: Some(k), .. }) if *k > 1e6
        )));
        // The same verdicts in other time units and state coordinates.
        let n = p.sys.nstates();
        let mixed: Vec<f64> = (0..n).map(|i| [1.0, 1e4, 1e8, 1e-4][i % 4]).collect();
        for (alpha, t) in [(1e-3, vec![1.0; n]), (1e3, vec![1.0; n]), (1.0, mixed)] {
            let e = hinfsyn(&rescaled(&p, alpha, &t), &o)
                .unwrap_or_else(|e| panic!("α = {alpha}, T = {t:?}: {e}"));
            assert!(
                (e.gamma - d.gamma).abs() <= o.gamma_tol_rel * d.gamma,
                "α = {alpha}, T = {t:?}: γ {} vs {}",
                e.gamma,
                d.gamma
            );
            assert!(e.warnings.is_empty(), "α = {alpha}: {:?}", e.warnings);
        }
    }

    #[test]
    fn a_mixsens_gamma_opt_matches_sb10ad() {
        check_reference("a_mixsens");
    }

    #[test]
    fn a_mixsens_wu1_gamma_opt_matches_sb10ad() {
        check_reference("a_mixsens_wu1");
    }

    #[test]
    fn b_2dof_wuconst_gamma_opt_matches_sb10ad() {
        check_reference("b_2dof_wuconst");
    }
}
#[cfg(test)]
mod timing {
    use super::*;

    /// Median wall time of the γ-iteration to 1e-4 (and of the whole `hinfsyn`) on
    /// `b_2dof_wuconst` (the acceptance's speed figure, ≤ 10 ms). Run on demand:
    /// `cargo test --release --lib synth::hinf::timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn b_2dof_wuconst_gamma_iteration_median() {
        let p = tests::reference_plant("b_2dof_wuconst");
        let o = HinfOptions::default();
        let median = |f: &dyn Fn()| {
            let mut t: Vec<f64> = (0..51)
                .map(|_| {
                    let s = std::time::Instant::now();
                    f();
                    s.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        };
        let iter_ms = median(&|| {
            let prep = prepare(&p, &o).unwrap();
            gamma_iteration(&prep, &o).unwrap();
        });
        let full_ms = median(&|| {
            hinfsyn(&p, &o).unwrap();
        });
        eprintln!("b_2dof_wuconst: γ-iteration median {iter_ms:.3} ms, hinfsyn (with delivery and verification) {full_ms:.3} ms");
    }
}
