//! System norms: the H∞ norm with its peak frequency (two-step level-set algorithm of
//! Bruinsma and Steinbuch) and the H2 norm (from a Gramian).
//!
//! Frequencies are in rad/s for both time bases: a discrete system's peak `ω` is the
//! angle `θ = ωT` of the unit-circle point `e^{jθ}` divided by the sample time `T`.
//!
//! Scaling. The level-set test decides "is `jω` an eigenvalue of `H(γ)`" from computed
//! eigenvalues, so it is only as good as their absolute accuracy near the axis, about
//! `ε‖H‖ · κ(λ)` for our (unstructured) QR. A closed loop joining differently scaled
//! coordinates (plant, controller in Schur coordinates) gave `‖H‖₁ ≈ 3e10` and moved the
//! crossings at 4.35 and 13.2 rad/s some 0.1–0.2 off the axis: the test found none and
//! returned the DC value 1.046883 instead of the peak 1.048240 at 8.94 rad/s. Hence two
//! exact (power-of-2) diagonal similarities before any eigenvalue is computed: the state
//! coordinates are balanced (TB01ID), which is a symplectic similarity `diag(D⁻¹, D)` of
//! every `H(γ)` and changes neither the transfer function nor any σ_max; then `H(γ)` itself
//! is balanced as a general matrix (DGEBAL, as LAPACK's DGEEV does by default), which also
//! balances the γ-dependent blocks `BR⁻¹Bᵀ`, `CᵀS⁻¹C` against each other. The same data then
//! gives `‖H‖₁ ≈ 2.4e3` and the crossings within 1e-8 of the axis. The "on the axis"
//! tolerance is relative to `|λ|` and to the balanced `‖H‖₁`, never absolute.

use crate::linalg::schur::{eigenvalues, SchurError};
use crate::linalg::{Mat, EPS};
use crate::lti::balance::balance_matrix;
pub use crate::lti::balance::balance_states;
use crate::lti::freq::{CMat, HessenbergForm};
use crate::lti::gram::{controllability_gramian_chol, GramError};
use crate::lti::{StateSpace, TimeBase};
use nalgebra::Complex;

mod grid;
pub use grid::{grid_peak, hinf_norm_grid_checked};

type C64 = Complex<f64>;

/// Relative tolerance of the level-set iteration: on return the norm lies in
/// `[value, value·(1 + 2·HINF_TOL)]`.
pub const HINF_TOL: f64 = 1e-10;

/// Largest number of level-set steps; the iteration converges quadratically
/// (Bruinsma–Steinbuch), so a handful is the rule.
const MAX_LEVEL_SET_STEPS: usize = 30;

/// Relative distance from the imaginary axis within which an eigenvalue of the Hamiltonian
/// counts as imaginary (see [`hinf_norm`], numerical aspects).
const AXIS_TOL_REL: f64 = 1e-6;

/// The H∞ norm of a stable system and the frequency where it is attained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// `‖G‖∞ = sup_ω σ_max(G(jω))` (continuous) or `sup_θ σ_max(G(e^{jθ}))` (discrete).
    pub value: f64,
    /// The frequency in rad/s where `σ_max(G)` equals `value`; `+∞` when the supremum is
    /// only approached as ω → ∞ (a continuous system whose norm is `σ_max(D)`). A discrete
    /// system's peak lies in `[0, π/T]`.
    pub peak_rad_s: f64,
}

/// Why a norm could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NormError {
    /// A continuous system with a pole in the closed right half plane: the norm is infinite.
    #[error(
        "the system is unstable (a pole has real part {max_real_pole:e}, not below \
         −{margin:e}, the distance n·ε·‖A‖_F within which a pole counts as on the imaginary \
         axis): its H∞ and H2 norms are infinite"
    )]
    Unstable {
        /// Largest real part of a pole.
        max_real_pole: f64,
        /// The distance from the axis within which a pole counts as on it, n·ε·‖A‖_F.
        margin: f64,
    },
    /// A discrete system with a pole on or outside the unit circle: the norm is infinite.
    #[error(
        "the discrete system is unstable (a pole has modulus {max_abs_pole}, not below \
         1 − {margin:e}, the distance n·ε·‖A‖_F within which a pole counts as on the unit \
         circle): its H∞ and H2 norms are infinite"
    )]
    UnstableDiscrete {
        /// Largest modulus of a pole.
        max_abs_pole: f64,
        /// The distance from the circle within which a pole counts as on it, n·ε·‖A‖_F.
        margin: f64,
    },
    /// The eigenvalues of A or of the Hamiltonian could not be computed.
    #[error("H∞ norm: {0}")]
    Schur(#[from] SchurError),
    /// `sI − A` was numerically singular at a frequency where σ_max(G) was needed.
    #[error("frequency response is singular at {omega_rad_s} rad/s (a pole on the axis)")]
    SingularResponse {
        /// The frequency in rad/s.
        omega_rad_s: f64,
    },
    /// The Gramian of the H2 norm could not be computed.
    #[error("H2 norm: {0}")]
    Gramian(#[from] GramError),
    /// The poles of the system could not be computed (the grid of [`grid_peak`]).
    #[error("{0}")]
    Poles(#[from] crate::lti::poles::EigenError),
    /// The level-set iteration did not settle in the allowed number of steps.
    #[error(
        "H∞ norm: level-set iteration did not converge in {steps} steps \
         (lower bound {lower}, last level {level})"
    )]
    NoConvergence {
        /// Steps taken.
        steps: usize,
        /// The last lower bound (a value attained by σ_max(G)).
        lower: f64,
        /// The last level tested.
        level: f64,
    },
}

impl NormError {
    /// True for the two instability variants (the norm is infinite, not incomputable).
    pub fn is_unstable(&self) -> bool {
        matches!(self, NormError::Unstable { .. } | NormError::UnstableDiscrete { .. })
    }
}

/// Computes the H∞ norm `‖G‖∞` of a stable system and its peak frequency
/// (cf. SLICOT AB13DD).
///
/// # Purpose
/// For `G(s) = C (sI − A)⁻¹ B + D` (A n × n, B n × m, C p × n, D p × m) computes
/// `‖G‖∞ = sup_{ω ≥ 0} σ_max(G(jω))`; for a discrete system `sup_{θ∈[0,π]} σ_max(G(e^{jθ}))`,
/// and the frequency (rad/s) where it is attained.
///
/// # Method
/// Two-step level-set algorithm (Bruinsma & Steinbuch 1990, after Boyd, Balakrishnan &
/// Kabamba 1989), on the system in balanced state coordinates (step 0):
/// 0. `x = D x̃` with `D` diagonal of powers of 2 balancing column i of `[A; C]` against
///    row i of `[A B]` (cf. TB01ID; exact, the transfer function is unchanged). Poles,
///    frequency response and Hamiltonians all use this realisation (see the module doc).
/// 1. Lower bound `γ_lb` = max of σ_max(G) at ω = 0, ω = ∞ and, for every pole `λ` with
///    Im λ ≥ 0, at the resonance frequency `|λ| · sqrt(max(1/4, 1 − 2 (Re λ / |λ|)²))`
///    (the candidate set of AB13DD).
/// 2. With `γ = γ_lb (1 + 2 tol)`, `R = DᵀD − γ²I`, `S = DDᵀ − γ²I`, form the Hamiltonian
///    `H(γ) = [A − BR⁻¹DᵀC, −γBR⁻¹Bᵀ; γCᵀS⁻¹C, −(A − BR⁻¹DᵀC)ᵀ]` (2n × 2n), balanced by
///    a diagonal similarity (DGEBAL, JOB = 'S', radix 2; eigenvalues unchanged). `γ` is a
///    singular value of `G(jω)` exactly when `jω` is an eigenvalue of `H(γ)`. If `H(γ)`
///    has no imaginary eigenvalues, `γ_lb ≤ ‖G‖∞ < γ`: stop. Otherwise sort the imaginary
///    eigenvalues' frequencies `ω_1 < … < ω_k` (with 0 prepended when k is odd: that
///    interval is symmetric about 0), evaluate σ_max(G) at the midpoints of consecutive
///    frequencies and take the largest as the new `γ_lb`; repeat. Convergence is quadratic.
/// 3. Refinement of the lower bound by local optimisation (Benner & Mitchell 2018): the
///    best candidate of step 1 (within a few widths `ζ = |Re λ|/|λ|` of its resonance, in
///    ln ω) and every level-set interval whose midpoint lies above the level are searched
///    for a local maximum of σ_max by Brent's method. `γ_lb` then lies within ~1e-14 of a
///    local peak, so one Hamiltonian usually certifies it: one or two eigenvalue
///    computations per norm instead of three or four. Every `γ_lb` is still a value
///    attained by σ_max(G), so the refinement cannot overestimate.
///
/// Discrete systems are mapped to continuous time by the bilinear transform
/// `z = (1 + s)/(1 − s)`, which preserves the H∞ norm exactly:
/// `Ac = (A + I)⁻¹(A − I)`, `Bc = √2 (A + I)⁻¹B`, `Cc = √2 C (A + I)⁻¹`,
/// `Dc = D − C (A + I)⁻¹ B`; the frequency maps back as `θ = 2 atan(ω_c)`, `ω = θ/T`. The
/// level sets are computed on `(Ac, …, Dc)` (balanced again after the map), but every
/// σ_max is evaluated on the (balanced) discrete system at `z = e^{jθ}`, so the reported
/// value is a value of the given data.
///
/// # References
/// N. A. Bruinsma, M. Steinbuch, "A fast algorithm to compute the H∞-norm of a transfer
/// function matrix", Systems & Control Letters 14 (1990) 287–293 (the Hamiltonian is their
/// eq. (4), the midpoint rule their algorithm, step 2).
/// S. Boyd, V. Balakrishnan, P. Kabamba, "A bisection method for computing the H∞ norm of
/// a transfer matrix and related problems", Math. Control Signals Systems 2 (1989) 207–219.
/// P. Benner, T. Mitchell, "Faster and more accurate computation of the H∞ norm via
/// optimization", SIAM J. Sci. Comput. 40 (2018) A3609–A3635 (local maximisation of
/// σ_max between level-set steps). R. P. Brent, *Algorithms for Minimization without
/// Derivatives*, Prentice-Hall 1973, ch. 5.
///
/// # Numerical aspects
/// Each level-set step costs the eigenvalues of the 2n × 2n Hamiltonian (our Francis QR
/// without Schur vectors and with active-block sweeps only, ≈ 10 (2n)³ flops; the
/// structure is not exploited, unlike AB13DD's symplectic URV); with the refinement of
/// step 3 typically 1–2 steps, plus the poles (≈ 10 n³). The two balancings cost O(n²) per
/// sweep (a few sweeps; n = 20: no measurable change, 0.23 ms per norm). The frequency response is
/// evaluated after one Hessenberg reduction of A ([`HessenbergForm`], cf. TB05AD) at
/// O(n² m) per frequency, some 20–60 evaluations per norm. A level step continues only
/// if some midpoint exceeds the level γ itself (a genuine crossing puts σ_max above γ
/// there). An eigenvalue `λ` of `H` counts as imaginary when
/// `|Re λ| ≤ 1e-6 |λ| + 100 · 2n · ε · ‖H‖₁` (‖H‖₁ of the balanced Hamiltonian: without
/// the balancing both the roundoff and this bound grow with the scaling, and the former
/// faster, see the module doc): the unstructured eigensolver moves imaginary
/// eigenvalues off the axis by roundoff, and a spurious candidate only costs an extra
/// evaluation (γ_lb is always a value attained by σ_max(G), so it never overestimates).
/// On return `value ≤ ‖G‖∞ < value · (1 + 2·1e-10)`. Poles within `n ε ‖A‖_F` of the
/// stability boundary are treated as on it (unstable). `R` and `S` become ill-conditioned
/// as `γ → σ_max(D)` (AB13DD then switches to a pencil; not done here). For a discrete
/// system the map needs `A + I`, ill-conditioned for a pole near z = −1.
///
/// # Errors
/// [`NormError::Unstable`] / [`NormError::UnstableDiscrete`] when a pole is on or beyond the
/// stability boundary (the norm is infinite); [`NormError::Schur`] when an eigenvalue
/// computation fails; [`NormError::SingularResponse`], [`NormError::NoConvergence`].
pub fn hinf_norm(sys: &StateSpace) -> Result<HinfNorm, NormError> {
    let n = sys.nstates();
    let d_norm = sigma_max(&sys.d.map(|x| C64::new(x, 0.0)));
    if n == 0 {
        return Ok(HinfNorm { value: d_norm, peak_rad_s: 0.0 });
    }
    // Balanced state coordinates (exact: powers of 2), for the poles, the frequency
    // response and the Hamiltonians alike; the transfer function is the same.
    let sys = &balance_states(sys);
    let poles = stable_poles(sys)?;
    let to_rad_s: Box<dyn Fn(f64) -> f64>;
    // The continuous-time data the level sets are computed on, and its poles.
    let (cont, cont_poles) = match sys.time {
        TimeBase::Continuous => {
            to_rad_s = Box::new(|w| w);
            (sys.clone(), poles)
        }
        TimeBase::Discrete { dt } => {
            to_rad_s = Box::new(move |wc: f64| 2.0 * wc.atan() / dt);
            let one = C64::new(1.0, 0.0);
            let cp = poles.iter().map(|&l| (l - one) / (l + one)).collect();
            (balance_states(&bilinear_to_continuous(sys)), cp)
        }
    };
    let response = HessenbergForm::new(sys);
    let sigma_of = |lambda: C64, omega_rad_s: f64| -> Result<f64, NormError> {
        let s = sigma_max(&response.eval(lambda));
        if s.is_finite() {
            Ok(s)
        } else {
            Err(NormError::SingularResponse { omega_rad_s })
        }
    };
    // σ_max(G) at a continuous-equivalent frequency ω_c (∞ allowed).
    let sigma_at = |wc: f64| -> Result<f64, NormError> {
        match sys.time {
            TimeBase::Continuous if wc.is_infinite() => Ok(d_norm),
            TimeBase::Continuous => sigma_of(C64::new(0.0, wc), wc),
            TimeBase::Discrete { dt } => {
                let theta = 2.0 * wc.atan();
                sigma_of(C64::new(theta.cos(), theta.sin()), theta / dt)
            }
        }
    };

    // Step 1: the lower bound from the candidate frequencies, each with the relative
    // damping of its pole (the width of its resonance).
    let mut candidates = vec![(0.0, 1.0), (f64::INFINITY, 1.0)];
    for l in cont_poles.iter().filter(|l| l.im >= 0.0) {
        let m = l.norm();
        if m > 0.0 {
            let rat = l.re.abs() / m;
            candidates.push((m * (1.0 - 2.0 * rat * rat).max(0.25).sqrt(), rat));
        }
    }
    let (mut gamma_lb, mut peak_c, mut peak_damping) = (0.0, 0.0, 1.0);
    for &(w, zeta) in &candidates {
        let s = sigma_at(w)?;
        if s > gamma_lb {
            (gamma_lb, peak_c, peak_damping) = (s, w, zeta);
        }
    }
    if peak_c > 0.0 && peak_c.is_finite() {
        // The best candidate lies on a resonance of relative width ~ζ: maximise over
        // ln ω within a few widths of it.
        let half = (2.0 * peak_damping).clamp(1e-3, std::f64::consts::LN_2);
        let c = peak_c.ln();
        let (t, s) = maximize(|t| sigma_at(t.exp()), c - half, c + half, c, gamma_lb)?;
        if s > gamma_lb {
            (gamma_lb, peak_c) = (s, t.exp());
        }
    }
    if gamma_lb == 0.0 {
        // |G(jω)|² is rational in ω² with numerator degree ≤ n: vanishing at n + 1 more
        // distinct frequencies proves G ≡ 0.
        let scale = cont_poles.iter().map(|l| l.norm()).fold(0.0, f64::max).max(1.0);
        for k in 0..=n {
            let w = scale * (k + 1) as f64 / (n + 1) as f64;
            let s = sigma_at(w)?;
            if s > gamma_lb {
                (gamma_lb, peak_c) = (s, w);
            }
        }
        if gamma_lb == 0.0 {
            return Ok(HinfNorm { value: 0.0, peak_rad_s: 0.0 });
        }
    }

    // Step 2: level sets.
    for _ in 0..MAX_LEVEL_SET_STEPS {
        let gamma = gamma_lb * (1.0 + 2.0 * HINF_TOL);
        let mut freqs = imaginary_eigenvalue_frequencies(&cont, gamma)?;
        if freqs.is_empty() {
            return Ok(HinfNorm { value: gamma_lb, peak_rad_s: to_rad_s(peak_c) });
        }
        freqs.sort_by(f64::total_cmp);
        if freqs.len() % 2 == 1 {
            freqs.insert(0, 0.0);
        }
        // σ_max at the midpoints (Bruinsma–Steinbuch), then maximised over each interval
        // whose midpoint lies above the level: the next level is then (nearly) the peak,
        // and the next step usually certifies it.
        let mut above = Vec::new();
        for pair in freqs.windows(2) {
            let w = 0.5 * (pair[0] + pair[1]);
            let s = sigma_at(w)?;
            if s > gamma {
                above.push((pair[0], pair[1], w, s));
            }
            if s > gamma_lb {
                (gamma_lb, peak_c) = (s, w);
            }
        }
        if above.is_empty() {
            // Only spurious (roundoff) imaginary eigenvalues were found at this level: a
            // genuine crossing puts σ_max above γ at the midpoint of its interval.
            return Ok(HinfNorm { value: gamma_lb, peak_rad_s: to_rad_s(peak_c) });
        }
        for (lo, hi, w, s) in above {
            let (w, s) = maximize(sigma_at, lo, hi, w, s)?;
            if s > gamma_lb {
                (gamma_lb, peak_c) = (s, w);
            }
        }
    }
    Err(NormError::NoConvergence {
        steps: MAX_LEVEL_SET_STEPS,
        lower: gamma_lb,
        level: gamma_lb * (1.0 + 2.0 * HINF_TOL),
    })
}

/// The poles of `sys`, or the instability error: a pole within `n ε ‖A‖_F` of the stability
/// boundary (imaginary axis, unit circle) counts as on it.
fn stable_poles(sys: &StateSpace) -> Result<Vec<C64>, NormError> {
    let n = sys.nstates();
    if n == 0 {
        return Ok(Vec::new());
    }
    let poles = eigenvalues(&sys.a)?;
    let margin = n as f64 * EPS * sys.a.norm();
    match sys.time {
        TimeBase::Continuous => {
            let max_real_pole = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
            if max_real_pole >= -margin {
                return Err(NormError::Unstable { max_real_pole, margin });
            }
        }
        TimeBase::Discrete { .. } => {
            let max_abs_pole = poles.iter().map(|l| l.norm()).fold(0.0, f64::max);
            if max_abs_pole >= 1.0 - margin {
                return Err(NormError::UnstableDiscrete { max_abs_pole, margin });
            }
        }
    }
    Ok(poles)
}

/// Computes the H2 norm of a stable system from its controllability Gramian (cf. SLICOT
/// AB13BD).
///
/// # Purpose
/// For G with n states, m inputs, p outputs: continuous time
/// `‖G‖₂² = (1/2π) ∫ trace(G(jω)ᴴ G(jω)) dω = trace(C P Cᵀ)` with `A P + P Aᵀ + B Bᵀ = 0`
/// (finite only when D = 0); discrete time `‖G‖₂² = Σₖ ‖h[k]‖_F² = trace(C P Cᵀ + D Dᵀ)`
/// with `A P Aᵀ − P + B Bᵀ = 0`.
///
/// # Method
/// The Gramian is obtained as `P = Sᵀ S` (S upper triangular, Hammarling's method via
/// [`controllability_gramian_chol`]), and `trace(C P Cᵀ) = ‖S Cᵀ‖_F²`, a sum of squares
/// that cannot come out negative.
///
/// # References
/// K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, Prentice Hall 1996,
/// Lemma 4.6 (continuous) ; S. J. Hammarling, "Numerical solution of the stable,
/// non-negative definite Lyapunov equation", IMA J. Numer. Anal. 2 (1982) 303–323.
///
/// # Numerical aspects
/// About 25 n³ flops (one real Schur form and the Hammarling sweep). The result is as
/// accurate as the Gramian factor, whose relative error grows with the Lyapunov
/// operator's conditioning (poles close to the stability boundary).
///
/// # Errors
/// `Ok(None)` for a continuous system with D ≠ 0 (the norm is infinite);
/// [`NormError::Unstable`] / [`NormError::UnstableDiscrete`] for an unstable system;
/// [`NormError::Gramian`] when the Lyapunov solver fails.
pub fn h2_norm(sys: &StateSpace) -> Result<Option<f64>, NormError> {
    stable_poles(sys)?;
    let d_fro2 = sys.d.norm_squared();
    if sys.time == TimeBase::Continuous && d_fro2 > 0.0 {
        return Ok(None);
    }
    let cp = if sys.nstates() == 0 {
        0.0
    } else {
        let s = controllability_gramian_chol(sys)?;
        (s * sys.c.transpose()).norm_squared()
    };
    Ok(Some((cp + d_fro2).sqrt()))
}

/// The frequencies `ω ≥ 0` of the (numerically) imaginary eigenvalues `jω` of the
/// Hamiltonian `H(γ)` of [`hinf_norm`], for γ > σ_max(D).
fn imaginary_eigenvalue_frequencies(sys: &StateSpace, gamma: f64) -> Result<Vec<f64>, NormError> {
    let (a, b, c, d) = (&sys.a, &sys.b, &sys.c, &sys.d);
    let n = a.nrows();
    let (p, m) = d.shape();
    let g2 = gamma * gamma;
    // −R = γ²I − DᵀD and −S = γ²I − DDᵀ are positive definite for γ > σ_max(D).
    let neg_r = Mat::identity(m, m) * g2 - d.transpose() * d;
    let neg_s = Mat::identity(p, p) * g2 - d * d.transpose();
    let inv = |m: Mat| -> Mat {
        let k = m.nrows();
        match m.clone().cholesky() {
            Some(ch) => ch.solve(&Mat::identity(k, k)),
            None => m.lu().solve(&Mat::identity(k, k)).unwrap_or_else(|| Mat::zeros(k, k)),
        }
    };
    let r_inv = -inv(neg_r);
    let s_inv = -inv(neg_s);
    let f = a - b * &r_inv * d.transpose() * c;
    let h12 = -(b * &r_inv * b.transpose()) * gamma;
    let h21 = (c.transpose() * &s_inv * c) * gamma;
    let mut h = Mat::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&f);
    h.view_mut((0, n), (n, n)).copy_from(&h12);
    h.view_mut((n, 0), (n, n)).copy_from(&h21);
    h.view_mut((n, n), (n, n)).copy_from(&(-f.transpose()));
    balance_matrix(&mut h);
    let h_norm1 = (0..2 * n).map(|j| h.column(j).abs().sum()).fold(0.0, f64::max);
    let abs_tol = 100.0 * (2 * n) as f64 * EPS * h_norm1;
    Ok(hamiltonian_eigenvalues(&h)?
        .into_iter()
        .filter(|l| l.im >= 0.0 && l.re.abs() <= AXIS_TOL_REL * l.norm() + abs_tol)
        .map(|l| l.im)
        .collect())
}

/// Local maximum of `f` on `[a, b]` by Brent's method (golden section with parabolic
/// interpolation; R. P. Brent, *Algorithms for Minimization without Derivatives*,
/// Prentice-Hall 1973, ch. 5, procedure `localmin` applied to `−f`), started at the interior
/// point `x0` with `f(x0) = f0`. Returns the best point seen and its value (never below
/// `f0`). The argument tolerance `1e-8·|x| + 1e-12·(b − a)` makes the value's error
/// quadratically small (≈ 1e-16 relative at a smooth maximum); at most 60 evaluations.
fn maximize(
    mut f: impl FnMut(f64) -> Result<f64, NormError>,
    a: f64,
    b: f64,
    x0: f64,
    f0: f64,
) -> Result<(f64, f64), NormError> {
    const GOLDEN: f64 = 0.381_966_011_250_105_1; // (3 − √5)/2
    let (mut a, mut b) = (a.min(b), a.max(b));
    let (mut x, mut w, mut v) = (x0, x0, x0);
    // Minimise g = −f.
    let (mut gx, mut gw, mut gv) = (-f0, -f0, -f0);
    let (mut d, mut e) = (0.0_f64, 0.0_f64);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        let tol = 1e-8 * x.abs() + 1e-12 * (b - a).abs() + f64::MIN_POSITIVE;
        let t2 = 2.0 * tol;
        if (x - m).abs() <= t2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol {
            // Fit a parabola through x, w, v.
            let r = (x - w) * (gx - gv);
            let mut q = (x - v) * (gx - gw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let r = e;
            e = d;
            if p.abs() < (0.5 * q * r).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < t2 || b - u < t2 {
                    d = if x < m { tol } else { -tol };
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLDEN * e;
        }
        let u = if d.abs() >= tol { x + d } else { x + tol.copysign(d) };
        let gu = -f(u)?;
        if gu <= gx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, gv) = (w, gw);
            (w, gw) = (x, gx);
            (x, gx) = (u, gu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if gu <= gw || w == x {
                (v, gv) = (w, gw);
                (w, gw) = (u, gu);
            } else if gu <= gv || v == x || v == w {
                (v, gv) = (u, gu);
            }
        }
    }
    Ok((x, -gx))
}

/// Eigenvalues of the 2n × 2n Hamiltonian by our Francis QR without Schur vectors
/// ([`eigenvalues`]: Hessenberg reduction without accumulation, active-block sweeps).
fn hamiltonian_eigenvalues(h: &Mat) -> Result<Vec<C64>, NormError> {
    Ok(eigenvalues(h)?)
}

/// The continuous-time system with the same H∞ norm as the discrete `sys`, by the
/// bilinear map `z = (1 + s)/(1 − s)` (see [`hinf_norm`]). Needs `A + I` nonsingular
/// (true for a stable system).
fn bilinear_to_continuous(sys: &StateSpace) -> StateSpace {
    let n = sys.nstates();
    let i = Mat::identity(n, n);
    let api = &sys.a + &i;
    let lu = api.clone().lu();
    let lut = api.transpose().lu();
    let sq2 = std::f64::consts::SQRT_2;
    let ac = lu.solve(&(&sys.a - &i)).expect("A + I is nonsingular for a stable system");
    let x_b = lu.solve(&sys.b).expect("A + I is nonsingular for a stable system");
    let c_x = lut
        .solve(&sys.c.transpose())
        .expect("A + I is nonsingular for a stable system")
        .transpose();
    let dc = &sys.d - &sys.c * &x_b;
    StateSpace { a: ac, b: x_b * sq2, c: c_x * sq2, d: dc, time: TimeBase::Continuous }
}

/// Largest singular value of a complex matrix (vector 2-norm for a row or column).
fn sigma_max(g: &CMat) -> f64 {
    if g.is_empty() {
        0.0
    } else if g.nrows() == 1 || g.ncols() == 1 {
        g.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt()
    } else {
        g.clone().singular_values().max()
    }
}

#[cfg(test)]
mod tests;
