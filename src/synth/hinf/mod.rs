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
//!    ([`scaling`]); before that the plant is put in normalised units,
//!    P(α s) with α the power of 2 nearest its balanced ‖A‖, in balanced states
//!    ([`scaling::normalise_units`]: exact, and γ is invariant under
//!    both), so that no verdict below depends on the plant's time unit or state
//!    coordinates, and the controller is mapped back, K(s) = K_α(s/α). The assumptions are
//!    checked there ([`assumptions`]): the zeros of P12 and P21 on the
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
//! ([`crate::linalg::riccati::hamiltonian_stabilizing_solution`]): below γ_opt the eigenvalues on the axis can be
//! ill-conditioned (κ ≈ 5e8 on `tests/fixtures/gp_belts08.json`, a lightly damped plant
//! whose Parrott bound sets γ_opt) and are computed off it by more than the fixed tolerance,
//! one pair on each side, which the fixed test alone took for a stabilizing solution
//! (γ_opt 0.894 instead of 1.1826). Semidefiniteness is tested with the relative tolerance
//! 1e-8 plus the invariant-subspace error ε‖H‖/min|Re λ| (see `riccati_solution`); the checks after
//! normalisation use the scaled data, whose size grows as 1/σmin(D12), 1/σmin(D21). The log records ρ(X∞Y∞)/γ² (how close to the coupling
//! limit), and the design records the reciprocal conditions of D12 and D21.
//!
//! # Layout
//! [`prepare`](mod@prepare) (step 1, with [`scaling`], [`normalised`] and
//! [`assumptions`]), [`gamma`] (steps 2 and 4), [`central`] (step 3), [`verify`] (step 6),
//! [`options`] and [`error`]; this file drives them.
//!
//! # Errors
//! [`SynthError`]: a violated assumption (bad input), no γ up to the given maximum (a
//! verdict, with the condition that failed at the largest γ tried), or a numerical
//! breakdown (a solver failure, a failed verification).

mod central;
pub mod error;
mod gamma;
pub mod normalised;
pub mod options;
mod prepare;

pub mod assumptions;
pub mod scaling;
pub mod verify;

pub use error::{GammaFailure, Riccati, SynthError};
pub use gamma::{GammaOutcome, GammaStep, GAMMA_FLOOR_REL};
pub use options::{HinfOptions, MAX_MARGIN_DOUBLINGS};

use crate::lti::discretize::c2d_tustin;
use crate::lti::GeneralizedPlant;
use crate::lti::{StateSpace, TimeBase};
use central::central_controller;
use error::{breakdown, failure_in_plant_units};
use gamma::{gamma_iteration, gamma_test};
use prepare::{prepare, Prepared};
use scaling::{controller_in_plant_units, loop_shift_controller};
use verify::{verify_closed_loop, ClosedLoopCheck};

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

/// The central controller at `gamma` in the plant's time base, verified.
fn deliver(
    plant: &GeneralizedPlant,
    prep: &Prepared,
    gamma: f64,
    opts: &HinfOptions,
) -> Result<(StateSpace, f64, ClosedLoopCheck), SynthError> {
    let sol = match gamma_test(&prep.np, prep.bound, gamma)? {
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
    Ok(gamma_test(&prep.np, prep.bound, gamma)?
        .map(|s| s.rho / (gamma * gamma))
        .map_err(|f| failure_in_plant_units(f, prep.time_scale)))
}

#[cfg(test)]
mod tests;
