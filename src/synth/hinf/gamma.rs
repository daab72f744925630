//! Steps 2 and 4 of [`crate::synth::hinf`]: the γ-test (the two Riccati equations of ZDG
//! §17.1 with general D11, their semidefiniteness and the coupling condition) and the
//! γ-iteration that brackets γ_opt.

use crate::linalg::riccati::{hamiltonian, hamiltonian_stabilizing_solution, RiccatiError};
use crate::linalg::{Mat, EPS};
use crate::synth::hinf::error::{
    breakdown, failure_in_plant_units, GammaFailure, Riccati, SynthError,
};
use crate::synth::hinf::normalised::NormalisedPlant;
use crate::synth::hinf::options::HinfOptions;
use crate::synth::hinf::prepare::Prepared;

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

/// The stabilizing solutions and gains at one feasible γ.
pub(super) struct GammaSolution {
    /// X∞.
    pub(super) x: Mat,
    /// Y∞.
    pub(super) y: Mat,
    /// F = −R⁻¹(D1•ᵀC1 + BᵀX∞).
    pub(super) f: Mat,
    /// L = −(B1D•1ᵀ + Y∞Cᵀ)R̃⁻¹.
    pub(super) l: Mat,
    /// ρ(X∞Y∞).
    pub(super) rho: f64,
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
pub(super) fn gamma_test(
    np: &NormalisedPlant,
    bound: f64,
    gamma: f64,
) -> Result<Result<GammaSolution, GammaFailure>, SynthError> {
    if gamma <= bound {
        return Ok(Err(GammaFailure::BelowD11Bound { gamma, bound }));
    }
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
pub(super) fn gamma_iteration(
    prep: &Prepared,
    opts: &HinfOptions,
) -> Result<(f64, Option<f64>, Vec<GammaStep>), SynthError> {
    let (np, bound) = (&prep.np, prep.bound);
    let gmax = opts.gamma_max.unwrap_or(GAMMA_CEILING);
    let mut log = Vec::new();
    let test = |gamma: f64, log: &mut Vec<GammaStep>| -> Result<Option<GammaFailure>, SynthError> {
        let r = gamma_test(np, bound, gamma)?;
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
            // Halving may continue while `lo` is unknown or lies below g/2.
            while lo.is_none_or(|l| l < g / 2.0) && g / 2.0 > floor {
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
