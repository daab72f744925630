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

use crate::error::Error;
use crate::linalg::schur::{eigenvalues, SchurError};
use crate::linalg::{Mat, EPS};
use crate::lti::freq::{CMat, HessenbergForm};
use crate::lti::gram::{controllability_gramian_chol, GramError};
use crate::lti::{StateSpace, TimeBase};
use nalgebra::Complex;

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

impl From<NormError> for Error {
    fn from(e: NormError) -> Self {
        Error::Numerical(e.to_string())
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

/// The same transfer function in balanced state coordinates `x = D x̃` (cf. SLICOT TB01ID
/// with MAXRED = 0 and no permutations): `D⁻¹AD`, `D⁻¹B`, `CD` with `D` diagonal of powers of
/// 2 chosen by the Parlett–Reinsch sweeps of LAPACK DGEBAL, balancing the off-diagonal
/// 1-norm of column i of `[A; C]` against that of row i of `[A B]` (stop when a sweep
/// reduces no sum by 5 %). Exact in floating point, so the result is the given data in
/// other coordinates. The design flow also balances its generalized plants with it, which
/// keeps the canonical-form blocks' large coefficients from inflating the Hamiltonians of
/// the γ-test.
pub fn balance_states(sys: &StateSpace) -> StateSpace {
    let n = sys.nstates();
    let (mut a, mut b, mut c) = (sys.a.clone(), sys.b.clone(), sys.c.clone());
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let col: f64 = (0..n).filter(|&k| k != i).map(|k| a[(k, i)].abs()).sum::<f64>()
                + c.column(i).abs().sum();
            let row: f64 = (0..n).filter(|&k| k != i).map(|k| a[(i, k)].abs()).sum::<f64>()
                + b.row(i).abs().sum();
            let Some(f) = radix_factor(col, row) else { continue };
            changed = true;
            a.column_mut(i).scale_mut(f);
            c.column_mut(i).scale_mut(f);
            a.row_mut(i).scale_mut(1.0 / f);
            b.row_mut(i).scale_mut(1.0 / f);
        }
        if !changed {
            break;
        }
    }
    StateSpace { a, b, c, d: sys.d.clone(), time: sys.time }
}

/// Diagonal similarity balancing `H ← D⁻¹ H D` of a square matrix in place (LAPACK DGEBAL
/// with JOB = 'S', radix 2, no permutations): the eigenvalues are unchanged exactly.
fn balance_matrix(h: &mut Mat) {
    let n = h.nrows();
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let col: f64 = (0..n).filter(|&k| k != i).map(|k| h[(k, i)].abs()).sum();
            let row: f64 = (0..n).filter(|&k| k != i).map(|k| h[(i, k)].abs()).sum();
            let Some(f) = radix_factor(col, row) else { continue };
            changed = true;
            h.column_mut(i).scale_mut(f);
            h.row_mut(i).scale_mut(1.0 / f);
        }
        if !changed {
            break;
        }
    }
}

/// DGEBAL's step for one index: the power of 2 `f` that brings `col·f` and `row/f` within a
/// factor 2 of each other, if it reduces `col + row` by at least 5 % (and keeps within the
/// exponent range); `None` when nothing is to be done.
fn radix_factor(col: f64, row: f64) -> Option<f64> {
    if col == 0.0 || row == 0.0 || !col.is_finite() || !row.is_finite() {
        return None;
    }
    let (mut cc, mut rr, mut f) = (col, row, 1.0_f64);
    while cc < rr / 2.0 && f < 2f64.powi(300) {
        cc *= 2.0;
        rr /= 2.0;
        f *= 2.0;
    }
    while cc >= rr * 2.0 && f > 2f64.powi(-300) {
        cc /= 2.0;
        rr *= 2.0;
        f /= 2.0;
    }
    (cc + rr < 0.95 * (col + row)).then_some(f)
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
mod tests {
    use super::*;

    fn ss(a: Mat, b: Mat, c: Mat, d: Mat, time: TimeBase) -> StateSpace {
        StateSpace::new(a, b, c, d, time).unwrap()
    }

    fn rows(v: &serde_json::Value) -> Mat {
        let r = v.as_array().unwrap();
        let nc = r.first().map_or(0, |x| x.as_array().unwrap().len());
        Mat::from_fn(r.len(), nc, |i, j| r[i][j].as_f64().unwrap())
    }

    /// A system from the reference layout `{"A","B","C","D","dt"}`.
    pub(crate) fn reference_system(rel: &str) -> StateSpace {
        let path = format!("{}/tests/fixtures/reference/{rel}", env!("CARGO_MANIFEST_DIR"));
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}")),
        )
        .unwrap();
        let time = match v["dt"].as_f64() {
            None => TimeBase::Continuous,
            Some(dt) => TimeBase::Discrete { dt },
        };
        ss(rows(&v["A"]), rows(&v["B"]), rows(&v["C"]), rows(&v["D"]), time)
    }

    fn reference_value(rel: &str, key: &str) -> f64 {
        let path = format!("{}/tests/fixtures/reference/{rel}", env!("CARGO_MANIFEST_DIR"));
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}")),
        )
        .unwrap();
        v[key].as_f64().unwrap()
    }

    /// Checks the defining invariant: `value` is attained at the peak and no grid point
    /// exceeds it by more than the level-set tolerance.
    fn check_against_grid(sys: &StateSpace, h: &HinfNorm, w_lo: f64, w_hi: f64) {
        let r = HessenbergForm::new(sys);
        let at = |w: f64| sigma_max(&r.eval(crate::lti::freq::frequency_point(sys.time, w)));
        if h.peak_rad_s.is_finite() {
            let s = at(h.peak_rad_s);
            assert!((s - h.value).abs() <= 1e-12 * h.value, "σ(peak) = {s}, value {}", h.value);
        }
        for k in 0..=4000 {
            let w = w_lo * (w_hi / w_lo).powf(k as f64 / 4000.0);
            let s = at(w);
            assert!(s <= h.value * (1.0 + 2.0 * HINF_TOL + 1e-13), "σ({w}) = {s} > {}", h.value);
        }
    }

    #[test]
    fn second_order_resonance_matches_the_formula() {
        // G = ωn²/(s² + 2ζωn s + ωn²): peak 1/(2ζ√(1−ζ²)) at ωn√(1−2ζ²) (ζ < 1/√2).
        let (wn, zeta) = (25.0_f64, 0.05_f64);
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
        let b = Mat::from_row_slice(2, 1, &[0.0, wn * wn]);
        let c = Mat::from_row_slice(1, 2, &[1.0, 0.0]);
        let sys = ss(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous);
        let h = hinf_norm(&sys).unwrap();
        let peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
        let w_peak = wn * (1.0 - 2.0 * zeta * zeta).sqrt();
        assert!((h.value - peak).abs() <= 1e-12 * peak, "{h:?} vs {peak}");
        // The peak is flat: a relative error δ in the value allows ~sqrt(δ) in frequency.
        assert!((h.peak_rad_s - w_peak).abs() <= 1e-4 * w_peak, "{h:?} vs {w_peak}");
        check_against_grid(&sys, &h, 1e-2, 1e3);
    }

    #[test]
    fn sharp_resonances_are_found_to_the_tolerance() {
        // ζ = 0.001 (a 0.08 rad/s wide peak at 40 rad/s): the exact peak 1/(2ζ√(1−ζ²)).
        let (wn, zeta) = (40.0_f64, 0.001_f64);
        let mode = |wn: f64, zeta: f64, gain: f64| {
            (
                Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
                Mat::from_row_slice(2, 1, &[0.0, gain * wn * wn]),
            )
        };
        let (a, b) = mode(wn, zeta, 1.0);
        let c = Mat::from_row_slice(1, 2, &[1.0, 0.0]);
        let sys = ss(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous);
        let h = hinf_norm(&sys).unwrap();
        let peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
        assert!((h.value - peak).abs() <= 2.0 * HINF_TOL * peak, "{h:?} vs {peak}");
        // A broad mode (peak ≈ 1.75 at 2.7 rad/s) and a sharp one (peak ≈ 2.5 at 40 rad/s,
        // 0.16 rad/s wide): the value is attained and no grid point exceeds it.
        let (a1, b1) = mode(3.0, 0.3, 1.0);
        let (a2, b2) = mode(40.0, 0.002, 0.01);
        let mut a = Mat::zeros(4, 4);
        a.view_mut((0, 0), (2, 2)).copy_from(&a1);
        a.view_mut((2, 2), (2, 2)).copy_from(&a2);
        let mut b = Mat::zeros(4, 1);
        b.view_mut((0, 0), (2, 1)).copy_from(&b1);
        b.view_mut((2, 0), (2, 1)).copy_from(&b2);
        let c = Mat::from_row_slice(1, 4, &[1.0, 0.0, 1.0, 0.0]);
        let sys = ss(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous);
        let h = hinf_norm(&sys).unwrap();
        // At 40 rad/s the sharp mode gives 0.01/(2·0.002) = 2.5 at −90°, the broad one
        // ≈ 0.006 at ≈ −180°: |G| ≈ 2.500007.
        assert!((h.value - 2.5).abs() < 1e-3 && (h.peak_rad_s - 40.0).abs() < 0.1, "{h:?}");
        check_against_grid(&sys, &h, 1e-2, 1e3);
    }

    #[test]
    fn first_order_peaks_at_dc_and_biproper_at_infinity() {
        let sys = ss(
            Mat::from_element(1, 1, -2.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 3.0),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        );
        let h = hinf_norm(&sys).unwrap();
        assert!((h.value - 1.5).abs() <= 1e-15 * 1.5 && h.peak_rad_s == 0.0, "{h:?}");
        // (10s + 1)/(s + 1) = 10 − 9/(s + 1): supremum 10 as ω → ∞.
        let sys = ss(
            Mat::from_element(1, 1, -1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, -9.0),
            Mat::from_element(1, 1, 10.0),
            TimeBase::Continuous,
        );
        let h = hinf_norm(&sys).unwrap();
        assert!((h.value - 10.0).abs() <= 1e-15 * 10.0 && h.peak_rad_s.is_infinite(), "{h:?}");
    }

    #[test]
    fn mimo_norm_bounds_every_grid_point() {
        // A 4-state, 2 × 3 system with two resonances and a feed-through.
        let a = Mat::from_row_slice(
            4,
            4,
            &[
                -0.2, 5.0, 0.3, 0.0, -5.0, -0.2, 0.0, 0.1, 0.0, 0.0, -1.0, 40.0, 0.0, 0.0, -40.0,
                -1.0,
            ],
        );
        let b = Mat::from_row_slice(
            4,
            3,
            &[1.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.3, 0.2, 1.0, 0.0, 1.0, 0.0],
        );
        let c = Mat::from_row_slice(2, 4, &[1.0, 0.0, 0.7, 0.0, 0.0, 1.0, 0.0, 2.0]);
        let d = Mat::from_row_slice(2, 3, &[0.1, 0.0, 0.2, 0.0, 0.3, 0.0]);
        let sys = ss(a, b, c, d, TimeBase::Continuous);
        let h = hinf_norm(&sys).unwrap();
        check_against_grid(&sys, &h, 1e-2, 1e3);
    }

    #[test]
    fn discrete_first_order_peaks_at_dc_or_nyquist() {
        let dt = 0.1;
        for (pole, peak_w, value) in
            [(0.5, 0.0, 1.0 / 0.5), (-0.5, std::f64::consts::PI / dt, 1.0 / 0.5)]
        {
            let sys = ss(
                Mat::from_element(1, 1, pole),
                Mat::from_element(1, 1, 1.0),
                Mat::from_element(1, 1, 1.0),
                Mat::zeros(1, 1),
                TimeBase::Discrete { dt },
            );
            let h = hinf_norm(&sys).unwrap();
            // |1/(z − a)| at z = ±1 is 1/(1 − |a|).
            assert!((h.value - value).abs() <= 1e-14 * value, "{h:?}");
            assert!((h.peak_rad_s - peak_w).abs() <= 1e-12 * (1.0 + peak_w), "{h:?}");
        }
    }

    #[test]
    fn unstable_and_static_systems() {
        let sys = ss(
            Mat::from_row_slice(2, 2, &[0.1, 1.0, 0.0, -1.0]),
            Mat::from_element(2, 1, 1.0),
            Mat::from_element(1, 2, 1.0),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        );
        assert!(
            matches!(hinf_norm(&sys), Err(NormError::Unstable { max_real_pole, .. }) if (max_real_pole - 0.1).abs() < 1e-14)
        );
        let sys = ss(
            Mat::from_element(1, 1, -1.5),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            TimeBase::Discrete { dt: 1.0 },
        );
        assert!(
            matches!(hinf_norm(&sys), Err(NormError::UnstableDiscrete { max_abs_pole, .. }) if max_abs_pole == 1.5)
        );
        // A static gain: σ_max of [[3, 0], [0, 4]] is 4.
        let g = StateSpace::gain(
            Mat::from_row_slice(2, 2, &[3.0, 0.0, 0.0, 4.0]),
            TimeBase::Continuous,
        )
        .unwrap();
        assert_eq!(hinf_norm(&g).unwrap().value, 4.0);
        // G ≡ 0 (C = 0): the norm is 0.
        let z = ss(
            Mat::from_element(1, 1, -1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        );
        assert_eq!(hinf_norm(&z).unwrap().value, 0.0);
    }

    #[test]
    fn matches_slicot_ab13dd_on_the_references() {
        // tests/fixtures/reference: AB13DD (slycot 0.7.1, tol 1e-10) values in out_hinfnorm*.json.
        for (sys_file, out_file, tol_value) in [
            ("c_rand20/sys.json", "c_rand20/out_hinfnorm.json", 1e-9),
            ("e_c2d/sys.json", "e_c2d/out_hinfnorm.json", 1e-9),
            ("e_c2d/sys_tustin_0.01.json", "e_c2d/out_hinfnorm_tustin_0.01.json", 1e-9),
        ] {
            let sys = reference_system(sys_file);
            let h = hinf_norm(&sys).unwrap();
            let value = reference_value(out_file, "hinf_norm");
            let peak = reference_value(out_file, "peak_frequency");
            assert!((h.value - value).abs() <= tol_value * value, "{sys_file}: {h:?} vs {value}");
            // AB13DD's own peak is only accurate to ~sqrt(tol) relative (flat maximum).
            assert!((h.peak_rad_s - peak).abs() <= 1e-4 * peak, "{sys_file}: {h:?} vs {peak}");
        }
    }

    #[test]
    fn h2_norm_of_first_and_second_order_systems_matches_the_formulas() {
        // 1/(s + a): ‖G‖₂² = 1/(2a).
        let sys = ss(
            Mat::from_element(1, 1, -2.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        );
        let h2 = h2_norm(&sys).unwrap().unwrap();
        assert!((h2 - 0.5).abs() <= 1e-15, "{h2}");
        // ωn²/(s² + 2ζωn s + ωn²): ‖G‖₂² = ωn/(4ζ).
        let (wn, zeta) = (25.0_f64, 0.05_f64);
        let sys = ss(
            Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
            Mat::from_row_slice(2, 1, &[0.0, wn * wn]),
            Mat::from_row_slice(1, 2, &[1.0, 0.0]),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        );
        let h2 = h2_norm(&sys).unwrap().unwrap();
        let exact = (wn / (4.0 * zeta)).sqrt();
        assert!((h2 - exact).abs() <= 1e-13 * exact, "{h2} vs {exact}");
        // D ≠ 0 in continuous time: infinite, None.
        let mut with_d = sys.clone();
        with_d.d[(0, 0)] = 0.1;
        assert_eq!(h2_norm(&with_d).unwrap(), None);
        // b/(z − a) + d: impulse response d, b, ba, ba², … : ‖G‖₂² = d² + b²/(1 − a²).
        let (a, b, d) = (0.8_f64, 2.0_f64, 0.5_f64);
        let sys = ss(
            Mat::from_element(1, 1, a),
            Mat::from_element(1, 1, b),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, d),
            TimeBase::Discrete { dt: 0.01 },
        );
        let h2 = h2_norm(&sys).unwrap().unwrap();
        let exact = (d * d + b * b / (1.0 - a * a)).sqrt();
        assert!((h2 - exact).abs() <= 1e-14 * exact, "{h2} vs {exact}");
        let unstable = ss(
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        );
        assert!(h2_norm(&unstable).unwrap_err().is_unstable());
    }

    #[test]
    fn h2_norm_of_e_c2d_matches_the_frequency_integral() {
        // ‖G‖₂² = (1/π) ∫₀^∞ |G(jω)|² dω, with ω = tan t and composite Simpson on [0, π/2]
        // (40 000 panels resolve the ζ = 0.05 resonance at 25 rad/s: its width maps to
        // Δt ≈ 4e-3); quadrature error far below the 1e-9 asserted.
        let sys = reference_system("e_c2d/sys.json");
        let r = HessenbergForm::new(&sys);
        let f = |t: f64| {
            if t >= std::f64::consts::FRAC_PI_2 {
                return 0.0;
            }
            let w = t.tan();
            r.eval(C64::new(0.0, w))[(0, 0)].norm_sqr() * (1.0 + w * w)
        };
        let k = 40_000;
        let h = std::f64::consts::FRAC_PI_2 / k as f64;
        let mut sum = f(0.0) + f(std::f64::consts::FRAC_PI_2);
        for i in 1..k {
            sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
        }
        let integral = (sum * h / 3.0 / std::f64::consts::PI).sqrt();
        let h2 = h2_norm(&sys).unwrap().unwrap();
        assert!((h2 - integral).abs() <= 1e-9 * integral, "{h2} vs {integral}");
    }

    /// An independent estimate of ‖G‖∞ for a continuous system: σ_max on `npts` log-spaced
    /// frequencies in `[w_lo, w_hi]` (and ω = 0), then golden section in ln ω on the two
    /// grid intervals beside the largest, to 1e-12 in ln ω. Returns (value, ω). `G(jω)` by
    /// a dense complex LU with partial pivoting of `jωI − A` on the data as given: neither
    /// the balancing nor the Hessenberg form of [`hinf_norm`] (the Hessenberg evaluation
    /// of the unbalanced closed loop below is off by 1e-9 relative; this LU agrees with
    /// the balanced one to ~1e-12).
    fn dense_grid_peak(sys: &StateSpace, w_lo: f64, w_hi: f64, npts: usize) -> (f64, f64) {
        let n = sys.nstates();
        let cplx = |m: &Mat| m.map(|x| C64::new(x, 0.0));
        let (a, b, c, d) = (cplx(&sys.a), cplx(&sys.b), cplx(&sys.c), cplx(&sys.d));
        let at = |w: f64| {
            let jw_a = CMat::from_diagonal_element(n, n, C64::new(0.0, w)) - &a;
            sigma_max(&(&c * jw_a.lu().solve(&b).expect("a stable system") + &d))
        };
        let (l0, l1) = (w_lo.ln(), w_hi.ln());
        let t: Vec<f64> =
            (0..npts).map(|i| l0 + (l1 - l0) * i as f64 / (npts - 1) as f64).collect();
        let f: Vec<f64> = t.iter().map(|x| at(x.exp())).collect();
        let imax = (0..npts).max_by(|&i, &j| f[i].total_cmp(&f[j])).unwrap();
        let (mut a, mut b) = (t[imax.saturating_sub(1)], t[(imax + 1).min(npts - 1)]);
        let (mut best, mut w_best) = (f[imax], t[imax].exp());
        let gr = 0.5 * (5f64.sqrt() - 1.0);
        while b - a > 1e-12 {
            let (c, d) = (b - gr * (b - a), a + gr * (b - a));
            let (fc, fd) = (at(c.exp()), at(d.exp()));
            for (x, fx) in [(c, fc), (d, fd)] {
                if fx > best {
                    (best, w_best) = (fx, x.exp());
                }
            }
            if fc > fd {
                b = d;
            } else {
                a = c;
            }
        }
        let s0 = at(0.0);
        if s0 > best {
            (best, w_best) = (s0, 0.0);
        }
        (best, w_best)
    }

    /// The default x design (tests/fixtures/design_x_iteration1.json) closed with its
    /// controller after `balred` at `order` (`Truncation` at full order: the same
    /// controller in its Schur coordinates), as `reduce` forms it but without any state
    /// scaling: a badly scaled continuous closed loop (‖H‖₁ ≈ 3e10 unbalanced).
    fn x_design_closed_loop(order: Option<usize>, method: crate::reduce::Method) -> StateSpace {
        let path = std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/design_x_iteration1.json"
        ));
        let (wire, k, _) = crate::io::design::read_design(path).unwrap();
        let plant = wire.generalized_plant.as_ref().unwrap().to_plant().unwrap();
        let kr = crate::reduce::balred(&k, order.unwrap_or(k.nstates()), method).unwrap().sys;
        let kc = crate::lti::discretize::d2c_tustin(&kr, None).unwrap();
        crate::lti::connect::lft_lower(&plant.sys, &kc, plant.nmeas, plant.ncon).unwrap()
    }

    /// The reported defect: in the Schur coordinates of the controller the unbalanced
    /// Hamiltonian's eigenvalues came out ~0.1–0.2 off the axis (‖H‖₁ ≈ 3e10, so the
    /// unbalanced QR's backward error ε‖H‖ ≈ 6e-6 is amplified by their conditioning), no
    /// crossing was found and the DC value 1.046883 was returned. Expected: the peak
    /// 1.048240 near 8.94 rad/s (numpy, 20000-point grid: 1.0482404197 at 8.9402 rad/s),
    /// here cross-checked by the independent dense grid. Tolerance 1e-9 relative: the grid
    /// maximum is refined to 1e-12 in ln ω, so its value is within ~1e-16 of a smooth local
    /// peak, the level-set value is within 2·HINF_TOL = 2e-10 below the norm, and the two
    /// evaluations of σ_max differ by ~1e-12 (measured), so 1e-9 leaves a factor 4. The
    /// second case is the order-13 singular perturbation of the same controller, reported
    /// at 1.048389 against 1.048967 (7.49 rad/s) even after reduce's state scaling.
    #[test]
    fn badly_scaled_closed_loops_find_their_flat_peaks() {
        use crate::reduce::Method;
        for (order, method, w_peak) in
            [(None, Method::Truncation, 8.94), (Some(13), Method::SingularPerturbation, f64::NAN)]
        {
            let cl = x_design_closed_loop(order, method);
            let h = hinf_norm(&cl).unwrap();
            let (grid, w_grid) = dense_grid_peak(&cl, 1e-3, 1e4, 20_000);
            assert!(
                (h.value - grid).abs() <= 1e-9 * grid,
                "{order:?} {method:?}: {h:?} vs grid {grid} at {w_grid}"
            );
            // Not below the grid either (both are values of σ_max; 1e-11: evaluation noise).
            assert!(h.value >= grid * (1.0 - 2e-10 - 1e-11), "{h:?} below the grid {grid}");
            if w_peak.is_finite() {
                assert!((h.value - 1.048240).abs() <= 1e-6 * 1.048240, "{h:?}");
                assert!((h.peak_rad_s - w_peak).abs() < 0.01, "{h:?}");
            }
        }
    }

    /// A diagonal similarity `T⁻¹AT`, `T⁻¹B`, `CT` with `T = diag(1e±6 …)` (not powers of 2,
    /// so the balancing does not undo it exactly) leaves the transfer function and the norm
    /// unchanged: the same value within 1e-9 relative (the two level-set answers are each
    /// within 2e-10 of the norm; the rest is the roundoff of the scaled data, ~ε·κ of the
    /// balanced form).
    #[test]
    fn diagonal_similarity_leaves_the_norm_unchanged() {
        for rel in ["c_rand20/sys.json", "e_c2d/sys.json", "e_c2d/sys_tustin_0.01.json"] {
            let sys = reference_system(rel);
            let n = sys.nstates();
            // t_i from 1e-6 to 1e6, alternating ends: 1e-6, 1e6·…, so neighbours differ most.
            let t: Vec<f64> = (0..n)
                .map(|i| {
                    let e = 6.0 * (2.0 * i as f64 / (n - 1).max(1) as f64 - 1.0);
                    10f64.powf(if i % 2 == 0 { e } else { -e })
                })
                .collect();
            let a = Mat::from_fn(n, n, |i, j| sys.a[(i, j)] * t[j] / t[i]);
            let b = Mat::from_fn(n, sys.ninputs(), |i, j| sys.b[(i, j)] / t[i]);
            let c = Mat::from_fn(sys.noutputs(), n, |i, j| sys.c[(i, j)] * t[j]);
            let scaled = ss(a, b, c, sys.d.clone(), sys.time);
            let (h0, h1) = (hinf_norm(&sys).unwrap(), hinf_norm(&scaled).unwrap());
            assert!((h0.value - h1.value).abs() <= 1e-9 * h0.value, "{rel}: {h0:?} vs {h1:?}");
        }
    }
}
