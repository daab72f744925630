//! Interim stand-ins for kernels that other parts of the crate provide under the names in
//! the helpers' contract, until those land: the stabilizing solution of a Hamiltonian
//! (`linalg::riccati::hamiltonian_stabilizing_solution`), the Tustin pair
//! (`lti::discretize::{c2d_tustin, d2c_tustin}`), the lower linear fractional transformation
//! (`lti::connect::lft_lower`) and the H∞ norm (`lti::norms::hinf_norm`). Each has the
//! contract's signature, so switching is a change of `use` lines; this file is then deleted.

use crate::linalg::{Mat, EPS};
use crate::lti::{StateSpace, TimeBase};
use nalgebra::{Complex, DMatrix};

/// The stabilizing solution of a Hamiltonian's Riccati equation (contract of
/// `linalg::riccati::HamiltonianSolution`).
#[derive(Debug, Clone)]
pub struct HamiltonianSolution {
    /// X = U2 U1⁻¹ from the stable invariant subspace span [U1; U2], symmetrised.
    pub x: Mat,
    /// min |Re λ| over the eigenvalues of the Hamiltonian.
    pub min_abs_real_eig: f64,
    /// Reciprocal condition of U1 (here: of the basis of the stable subspace's graph).
    pub rcond_u1: f64,
    /// ‖AᵀX + XA − XGX + Q‖ / (‖Q‖ + 2‖A‖‖X‖ + ‖G‖‖X‖²), Frobenius norms.
    pub residual_rel: f64,
}

/// Why a Hamiltonian has no stabilizing solution (contract of `linalg::riccati::RiccatiError`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// Eigenvalues on (or numerically at) the imaginary axis.
    #[error("Hamiltonian has eigenvalues on the imaginary axis (min |Re λ| = {distance:.3e})")]
    EigenvaluesOnBoundary {
        /// min |Re λ|.
        distance: f64,
    },
    /// The stable subspace has no graph form [I; X].
    #[error("stable invariant subspace is not a graph: U1 singular (rcond {rcond:.3e})")]
    SingularU1 {
        /// Reciprocal condition figure of U1.
        rcond: f64,
    },
    /// An entry is not finite, or the eigenvalue iteration did not converge.
    #[error("Hamiltonian: {0}")]
    Breakdown(String),
}

/// Eigenvalues of a square matrix by nalgebra's capped real Schur iteration.
pub fn eigenvalues(m: &Mat) -> Option<Vec<Complex<f64>>> {
    if m.nrows() == 0 {
        return Some(Vec::new());
    }
    let s = m.clone().try_schur(EPS, 200 * m.nrows().max(1))?;
    let ev = s.complex_eigenvalues();
    Some(ev.iter().copied().collect())
}

/// The stabilizing solution X of AᵀX + XA − XGX + Q = 0 from h = [A, −G; −Q, −Aᵀ] by the
/// matrix sign function (Newton iteration with determinant scaling; Roberts 1980): the
/// stable subspace is the null space of sign(H) + I, and X solves
/// [S12; S22 + I] X = −[S11 + I; S21] in the least-squares sense.
pub fn hamiltonian_stabilizing_solution(h: &Mat) -> Result<HamiltonianSolution, RiccatiError> {
    let n2 = h.nrows();
    let n = n2 / 2;
    if h.iter().any(|v| !v.is_finite()) {
        return Err(RiccatiError::Breakdown("an entry is not finite".into()));
    }
    if n == 0 {
        return Ok(HamiltonianSolution {
            x: Mat::zeros(0, 0),
            min_abs_real_eig: f64::INFINITY,
            rcond_u1: 1.0,
            residual_rel: 0.0,
        });
    }
    let ev = eigenvalues(h)
        .ok_or_else(|| RiccatiError::Breakdown("Schur iteration did not converge".to_string()))?;
    let hnorm = h.norm().max(f64::MIN_POSITIVE);
    let distance = ev.iter().map(|l| l.re.abs()).fold(f64::INFINITY, f64::min);
    // Numerically on the axis: |Re λ| within the eigenvalue perturbation bound ~ n ε ‖H‖.
    if distance <= 1e2 * n2 as f64 * EPS * hnorm {
        return Err(RiccatiError::EigenvaluesOnBoundary { distance });
    }
    let mut s = h.clone();
    let mut converged = false;
    for _ in 0..100 {
        let lu = s.clone().lu();
        let logdet: f64 = (0..n2).map(|i| lu.u()[(i, i)].abs().ln()).sum();
        let sinv =
            lu.try_inverse().ok_or_else(|| RiccatiError::EigenvaluesOnBoundary { distance })?;
        let c = (-logdet / n2 as f64).exp();
        let next = (&s * c + sinv / c) * 0.5;
        let delta = (&next - &s).norm() / next.norm();
        s = next;
        if !delta.is_finite() {
            return Err(RiccatiError::Breakdown("sign iteration overflowed".into()));
        }
        if delta < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(RiccatiError::EigenvaluesOnBoundary { distance });
    }
    let mut lhs = Mat::zeros(n2, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&s.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(s.view((n, n), (n, n)) + Mat::identity(n, n)));
    let mut rhs = Mat::zeros(n2, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(s.view((0, 0), (n, n)) + Mat::identity(n, n))));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-s.view((n, 0), (n, n))));
    let svd = lhs.svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    let rcond = if smax > 0.0 { smin / smax } else { 0.0 };
    if rcond < 1e2 * n2 as f64 * EPS {
        return Err(RiccatiError::SingularU1 { rcond });
    }
    let x = svd
        .solve(&rhs, 0.0)
        .map_err(|e| RiccatiError::Breakdown(format!("least squares for X: {e}")))?;
    let x = (&x + x.transpose()) * 0.5;
    let a = h.view((0, 0), (n, n)).into_owned();
    let g = -h.view((0, n), (n, n)).into_owned();
    let q = -h.view((n, 0), (n, n)).into_owned();
    let res = a.transpose() * &x + &x * &a - &x * &g * &x + &q;
    let scale = q.norm() + 2.0 * a.norm() * x.norm() + g.norm() * x.norm_squared();
    let residual_rel = if scale > 0.0 { res.norm() / scale } else { res.norm() };
    Ok(HamiltonianSolution { x, min_abs_real_eig: distance, rcond_u1: rcond, residual_rel })
}

/// Tustin map of a continuous system at sample time `dt` (s = (2/dt)(z − 1)/(z + 1)), in the
/// symmetric √(2α) form, α = 2/dt.
pub fn c2d_tustin(sys: &StateSpace, dt: f64) -> Option<StateSpace> {
    let n = sys.nstates();
    let alpha = 2.0 / dt;
    let m = (Mat::identity(n, n) * alpha - &sys.a).try_inverse()?;
    let r = (2.0 * alpha).sqrt();
    let ad = &m * (Mat::identity(n, n) * alpha + &sys.a);
    let bd = &m * &sys.b * r;
    let cd = &sys.c * &m * r;
    let dd = &sys.d + &sys.c * &m * &sys.b;
    StateSpace::new(ad, bd, cd, dd, TimeBase::Discrete { dt }).ok()
}

/// Inverse Tustin map of a discrete system (the inverse of [`c2d_tustin`]).
pub fn d2c_tustin(sys: &StateSpace) -> Option<StateSpace> {
    let dt = sys.time.dt()?;
    let n = sys.nstates();
    let alpha = 2.0 / dt;
    let m = (&sys.a + Mat::identity(n, n)).try_inverse()?;
    let r = (2.0 * alpha).sqrt();
    let a = &m * (&sys.a - Mat::identity(n, n)) * alpha;
    let b = &m * &sys.b * r;
    let c = &sys.c * &m * r;
    let d = &sys.d - &sys.c * &m * &sys.b;
    StateSpace::new(a, b, c, d, TimeBase::Continuous).ok()
}

/// The lower LFT Fl(P, K) with u = K y (last `nmeas` outputs, last `ncon` inputs of P);
/// `None` if I − Dk D22 is singular (the loop is ill-posed).
pub fn lft_lower(p: &StateSpace, k: &StateSpace, nmeas: usize, ncon: usize) -> Option<StateSpace> {
    let (n, nk) = (p.nstates(), k.nstates());
    let (pp, mm) = (p.noutputs(), p.ninputs());
    let (p1, m1) = (pp - nmeas, mm - ncon);
    let b1 = p.b.columns(0, m1);
    let b2 = p.b.columns(m1, ncon);
    let c1 = p.c.rows(0, p1);
    let c2 = p.c.rows(p1, nmeas);
    let d11 = p.d.view((0, 0), (p1, m1));
    let d12 = p.d.view((0, m1), (p1, ncon));
    let d21 = p.d.view((p1, 0), (nmeas, m1));
    let d22 = p.d.view((p1, m1), (nmeas, ncon));
    let e = (Mat::identity(ncon, ncon) - &k.d * d22).try_inverse()?;
    let ux = &e * &k.d * c2;
    let uk = &e * &k.c;
    let uw = &e * &k.d * d21;
    let mut a = Mat::zeros(n + nk, n + nk);
    a.view_mut((0, 0), (n, n)).copy_from(&(&p.a + b2 * &ux));
    a.view_mut((0, n), (n, nk)).copy_from(&(b2 * &uk));
    a.view_mut((n, 0), (nk, n)).copy_from(&(&k.b * (c2 + d22 * &ux)));
    a.view_mut((n, n), (nk, nk)).copy_from(&(&k.a + &k.b * d22 * &uk));
    let mut b = Mat::zeros(n + nk, m1);
    b.view_mut((0, 0), (n, m1)).copy_from(&(b1 + b2 * &uw));
    b.view_mut((n, 0), (nk, m1)).copy_from(&(&k.b * (d21 + d22 * &uw)));
    let mut c = Mat::zeros(p1, n + nk);
    c.view_mut((0, 0), (p1, n)).copy_from(&(c1 + d12 * &ux));
    c.view_mut((0, n), (p1, nk)).copy_from(&(d12 * &uk));
    let d = d11 + d12 * &uw;
    StateSpace::new(a, b, c, d, p.time).ok()
}

/// σ̄(D + C (sI − A)⁻¹ B) at s = jω.
fn sigma_max_at(sys: &StateSpace, omega: f64) -> Option<f64> {
    let n = sys.nstates();
    let to_c = |m: &Mat| m.map(|v| Complex::new(v, 0.0));
    let mut m: DMatrix<Complex<f64>> = -to_c(&sys.a);
    for i in 0..n {
        m[(i, i)] += Complex::new(0.0, omega);
    }
    let x = m.lu().solve(&to_c(&sys.b))?;
    let g = to_c(&sys.d) + to_c(&sys.c) * x;
    Some(g.singular_values().max())
}

/// Why [`hinf_norm`] gives no number (contract of `lti::norms::NormError`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NormError {
    /// The system has a pole in the closed right half plane (outside the unit disk).
    #[error("unstable system (max real part of a pole {max_real:.3e})")]
    Unstable {
        /// Largest real part of a (continuous-time) pole.
        max_real: f64,
    },
    /// A step did not converge.
    #[error("H∞ norm: {0}")]
    Breakdown(String),
}

/// The H∞ norm and its peak frequency (contract of `lti::norms::HinfNorm`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// ‖G‖∞.
    pub value: f64,
    /// Frequency of the peak, rad/s.
    pub peak_rad_s: f64,
}

/// ‖G‖∞ of a stable system by the Boyd–Balakrishnan–Bruinsma–Steinbuch level-set iteration
/// (relative accuracy 1e-9); discrete systems through the inverse Tustin map (norm-invariant).
pub fn hinf_norm(sys: &StateSpace) -> Result<HinfNorm, NormError> {
    let (cont, dt) = match sys.time {
        TimeBase::Continuous => (sys.clone(), None),
        TimeBase::Discrete { dt } => {
            (d2c_tustin(sys).ok_or(NormError::Unstable { max_real: 0.0 })?, Some(dt))
        }
    };
    let poles =
        eigenvalues(&cont.a).ok_or_else(|| NormError::Breakdown("poles: no convergence".into()))?;
    let max_real = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    if max_real >= 0.0 {
        return Err(NormError::Unstable { max_real });
    }
    let bad = || NormError::Breakdown("singular frequency response".to_string());
    let mut lb = sigma_max_at(&cont, 0.0).ok_or_else(bad)?;
    let mut peak = 0.0;
    let dnorm = cont.d.singular_values().max();
    if dnorm > lb {
        lb = dnorm;
        peak = f64::INFINITY;
    }
    for p in &poles {
        let w = p.norm();
        let s = sigma_max_at(&cont, w).ok_or_else(bad)?;
        if s > lb {
            lb = s;
            peak = w;
        }
    }
    let n = cont.nstates();
    let tol = 1e-9;
    for _ in 0..60 {
        let gamma = (1.0 + 2.0 * tol) * lb;
        let r = Mat::identity(cont.ninputs(), cont.ninputs()) * gamma * gamma
            - cont.d.transpose() * &cont.d;
        let rinv = match r.try_inverse() {
            Some(v) => v,
            None => break,
        };
        let a = &cont.a + &cont.b * &rinv * cont.d.transpose() * &cont.c;
        let g = &cont.b * &rinv * cont.b.transpose();
        let q = cont.c.transpose()
            * (Mat::identity(cont.noutputs(), cont.noutputs())
                + &cont.d * &rinv * cont.d.transpose())
            * &cont.c;
        let mut h = Mat::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&a);
        h.view_mut((0, n), (n, n)).copy_from(&g);
        h.view_mut((n, 0), (n, n)).copy_from(&(-q));
        h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
        let ev = eigenvalues(&h).ok_or_else(|| NormError::Breakdown("no convergence".into()))?;
        let hn = h.norm();
        let mut omegas: Vec<f64> = ev
            .iter()
            .filter(|l| l.re.abs() <= 1e-3 * l.norm() + 1e-6 * hn.sqrt() && l.im >= 0.0)
            .map(|l| l.im)
            .collect();
        if omegas.is_empty() {
            break;
        }
        // Near-axis eigenvalues of a badly scaled H are found only roughly: the candidates
        // are generous (evaluating extra points only raises the lower bound), and the
        // crossings themselves are evaluated too.
        omegas.push(0.0);
        omegas.sort_by(f64::total_cmp);
        let mids: Vec<f64> = omegas.windows(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        let mut improved = false;
        for &w in omegas.iter().chain(mids.iter()) {
            let s = sigma_max_at(&cont, w).ok_or_else(bad)?;
            if s > lb {
                lb = s;
                peak = w;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    // The peak frequency in the discrete system's own axis (ω_d = (2/dt) atan(ω_c dt / 2)).
    let peak_rad_s = match dt {
        Some(dt) if peak.is_finite() => 2.0 / dt * (peak * dt / 2.0).atan(),
        Some(dt) => std::f64::consts::PI / dt,
        None => peak,
    };
    Ok(HinfNorm { value: lb, peak_rad_s })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_function_solves_a_scalar_riccati() {
        // ẋ = −x + u, q = 1, g = 1: X = −1 + √2 (AᵀX + XA − X² + 1 = 0, stabilizing root).
        let h = Mat::from_row_slice(2, 2, &[-1.0, -1.0, -1.0, 1.0]);
        let s = hamiltonian_stabilizing_solution(&h).unwrap();
        assert!((s.x[(0, 0)] - (2f64.sqrt() - 1.0)).abs() < 1e-14, "{}", s.x);
    }

    #[test]
    fn tustin_pair_round_trips_and_norm_is_invariant() {
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -625.0, -2.5]);
        let b = Mat::from_row_slice(2, 1, &[0.0, 625.0]);
        let c = Mat::from_row_slice(1, 2, &[1.0, 0.0]);
        let g = StateSpace::new(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous).unwrap();
        let gd = c2d_tustin(&g, 0.01).unwrap();
        let back = d2c_tustin(&gd).unwrap();
        assert!((&back.a - &g.a).norm() < 1e-9 * g.a.norm());
        let n1 = hinf_norm(&g).unwrap().value;
        let n2 = hinf_norm(&gd).unwrap().value;
        // 625/(s²+2.5s+625): peak 1/(2ζ√(1−ζ²)) with ζ = 0.05: 10.0125…
        let zeta: f64 = 0.05;
        let exact = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
        assert!((n1 - exact).abs() < 1e-8 * exact, "{n1} vs {exact}");
        assert!((n2 - exact).abs() < 1e-8 * exact, "{n2} vs {exact}");
    }
}
