//! The steps of the Schur method that the CARE, the DARE and the general Hamiltonian share
//! (module documentation of [`crate::linalg::riccati`]): the data checks and the removal of
//! the cross term, the structure-preserving balancing and SB02MD's scaling (step 2), and the
//! ordered Schur form with the boundary test and `X = U2 U1⁻¹` (steps 3–4).

use crate::linalg::eigcond::eigenvalue_condition;
use crate::linalg::riccati::solution::RiccatiError;
use crate::linalg::schur::{ordered_schur, schur_eigenvalues, Region};
use crate::linalg::{Mat, EPS};
use nalgebra::Complex;

/// The error bound of a computed Hamiltonian eigenvalue is capped at `CAP_SQRT_EPS·√ε·‖H‖`
/// (see [`hamiltonian_stabilizing_solution`]): the first-order bound `2n·ε·κ(λ)·‖H‖` holds
/// only while it is below the distance to the next eigenvalue, and a (nearly) defective
/// pair, κ → ∞, is computed to about `√ε‖H‖`.
pub(super) const CAP_SQRT_EPS: f64 = 10.0;

/// √ε = 2⁻²⁶.
pub(super) const SQRT_EPS: f64 = 1.0 / 67_108_864.0;

pub(super) fn check_dims(
    name: &'static str,
    m: &Mat,
    rows: usize,
    cols: usize,
) -> Result<(), RiccatiError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(RiccatiError::DimensionMismatch {
            name,
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(RiccatiError::NonFinite { name, row: i, col: j, value: m[(i, j)] });
            }
        }
    }
    Ok(())
}

/// Relative departure from symmetry; weights within `1e-10` are accepted (and symmetrised).
pub(super) fn check_symmetric(name: &'static str, m: &Mat) -> Result<Mat, RiccatiError> {
    let departure = (m - m.transpose()).norm() / m.norm().max(f64::MIN_POSITIVE);
    if departure > 1e-10 {
        return Err(RiccatiError::NotSymmetric { name, departure });
    }
    Ok(symmetrise(m))
}

pub(super) fn symmetrise(m: &Mat) -> Mat {
    (m + m.transpose()) * 0.5
}

/// LU factors and reciprocal 1-norm condition number `1/(‖M‖₁‖M⁻¹‖₁)` (0 if singular).
pub(super) fn lu_rcond(m: &Mat) -> (nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>, f64) {
    let lu = m.clone().lu();
    let norm1 = |a: &Mat| {
        a.column_iter().map(|c| c.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max)
    };
    let rcond = match lu.try_inverse() {
        Some(inv) => {
            let r = 1.0 / (norm1(m) * norm1(&inv));
            if r.is_finite() {
                r
            } else {
                0.0
            }
        }
        None => 0.0,
    };
    (lu, rcond)
}

/// The data of `AᵀX + XA − XGX + Q̂ = 0` (or its discrete analogue) after removing the cross
/// term: `(Â, G, Q̂, R⁻¹ Sᵀ)`.
pub(super) struct Reduced {
    pub(super) a_hat: Mat,
    pub(super) g: Mat,
    pub(super) q_hat: Mat,
}

/// Validates the data and removes the cross term.
pub(super) fn reduce(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
) -> Result<(Reduced, Mat, Mat, Option<Mat>), RiccatiError> {
    let n = a.nrows();
    check_dims("A", a, n, n)?;
    let m = b.ncols();
    check_dims("B", b, n, m)?;
    check_dims("Q", q, n, n)?;
    check_dims("R", r, m, m)?;
    if let Some(s) = s {
        check_dims("S", s, n, m)?;
    }
    let q = check_symmetric("Q", q)?;
    let r = check_symmetric("R", r)?;
    let (lu, rcond) = lu_rcond(&r);
    if rcond < EPS {
        return Err(RiccatiError::SingularR { rcond });
    }
    // R⁻¹ Bᵀ and R⁻¹ Sᵀ.
    let rinv_bt = lu.solve(&b.transpose()).ok_or(RiccatiError::SingularR { rcond })?;
    let g = symmetrise(&(b * &rinv_bt));
    let (a_hat, q_hat) = match s {
        Some(s) => {
            let rinv_st = lu.solve(&s.transpose()).ok_or(RiccatiError::SingularR { rcond })?;
            (a - b * &rinv_st, symmetrise(&(&q - s * &rinv_st)))
        }
        None => (a.clone(), q.clone()),
    };
    Ok((Reduced { a_hat, g, q_hat }, q, r, s.cloned()))
}

impl Reduced {
    /// The data in the state coordinates `x = D x'`, `D = diag(d)`: `D⁻¹ Â D`, `D⁻¹ G D⁻¹`,
    /// `D Q̂ D` (exact: the `d` are powers of 2).
    pub(super) fn balanced(&self, d: &[f64]) -> Reduced {
        Reduced {
            a_hat: Mat::from_fn(d.len(), d.len(), |i, j| self.a_hat[(i, j)] * d[j] / d[i]),
            g: Mat::from_fn(d.len(), d.len(), |i, j| self.g[(i, j)] / (d[i] * d[j])),
            q_hat: Mat::from_fn(d.len(), d.len(), |i, j| self.q_hat[(i, j)] * d[i] * d[j]),
        }
    }
}

/// `X = D⁻¹ X' D⁻¹` for the solution `X'` in balanced coordinates.
pub(super) fn unbalance(x: Mat, d: &[f64]) -> Mat {
    Mat::from_fn(d.len(), d.len(), |i, j| x[(i, j)] / (d[i] * d[j]))
}

/// Structure-preserving diagonal balancing of the Hamiltonian `[Â G; Q̂ −Âᵀ]`: the similarity
/// `diag(D, D⁻¹)` is a change of state coordinates `x = D x'`, so it keeps the Hamiltonian
/// (and, for the DARE, the symplectic) structure and `X = D⁻¹ X' D⁻¹` exactly. `D` is chosen
/// as in LAPACK DGEBAL (radix 2, no permutations, stop when a sweep improves the row/column
/// 1-norm sums by less than 5 %), balancing column i of `[Â; Q̂]` against row i of `[Â G]`
/// (cf. P. Benner, "Symplectic balancing of Hamiltonian matrices", SIAM J. Sci. Comput. 22(5),
/// 2001, 1885–1904).
pub(super) fn balancing(a: &Mat, g: &Mat, q: &Mat) -> Vec<f64> {
    const RADIX: f64 = 2.0;
    const FACTOR: f64 = 0.95;
    let n = a.nrows();
    let mut d = vec![1.0_f64; n];
    let (lo, hi) = (2f64.powi(-400), 2f64.powi(400));
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs() * d[i] / d[j];
                    r += a[(i, j)].abs() * d[j] / d[i];
                }
                c += q[(j, i)].abs() * d[j] * d[i];
                r += g[(i, j)].abs() / (d[i] * d[j]);
            }
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / RADIX && d[i] * f < hi {
                f *= RADIX;
                cc *= RADIX;
                rr /= RADIX;
            }
            while cc / RADIX >= rr && d[i] * f > lo {
                f /= RADIX;
                cc /= RADIX;
                rr *= RADIX;
            }
            if cc + rr < FACTOR * s {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    d
}

/// The preamble every Schur method shares once its data is reduced to `(Â, G, Q̂)`: the
/// balancing `D` of [`balancing`], the balanced data `(D⁻¹ÂD, D⁻¹GD⁻¹, DQ̂D)` and SB02MD's
/// scaling `σ` of [`scaling`] on them. The Hamiltonian (or symplectic) matrix is then built
/// from `Â`, `σ G` and `Q̂ / σ`, and its solution `Y` maps back by [`unbalance`]`(σ Y, D)`.
pub(super) fn balance_and_scale(red: &Reduced) -> (Vec<f64>, Reduced, f64) {
    let d = balancing(&red.a_hat, &red.g, &red.q_hat);
    let bal = red.balanced(&d);
    let sigma = scaling(&bal.q_hat, &bal.g);
    (d, bal, sigma)
}

/// SB02MD's scaling factor `σ = sqrt(‖Q̂‖_F/‖G‖_F)` (1 if either vanishes).
pub(super) fn scaling(q_hat: &Mat, g: &Mat) -> f64 {
    let (nq, ng) = (q_hat.norm(), g.norm());
    if nq > 0.0 && ng > 0.0 {
        (nq / ng).sqrt()
    } else {
        1.0
    }
}

/// What step 3–4 of the method found: `Y = U2 U1⁻¹` (of the scaled problem), `rcond(U1)`, the
/// distance of the spectrum from the boundary and the selected eigenvalues.
pub(super) struct Subspace {
    pub(super) y: Mat,
    pub(super) rcond_u1: f64,
    pub(super) distance: f64,
}

/// Ordered Schur form of the 2n × 2n matrix `m`, boundary test, and `Y = U2 U1⁻¹`. With
/// `conditioned`, an eigenvalue also counts as on the boundary when it lies within its own
/// error bound of it ([`within_own_error_bound`]).
pub(super) fn stable_graph(
    m: &Mat,
    region: Region,
    tol: f64,
    conditioned: bool,
) -> Result<Subspace, RiccatiError> {
    let n2 = m.nrows();
    let n = n2 / 2;
    let (matrix, boundary) = match region {
        Region::OpenLeftHalfPlane => ("Hamiltonian matrix", "imaginary axis"),
        Region::InsideUnitDisk => ("symplectic matrix", "unit circle"),
    };
    let (schur, k) = ordered_schur(m, region)?;
    let eigs = schur_eigenvalues(&schur.t)?;
    let distance = eigs
        .iter()
        .map(|l| match region {
            Region::OpenLeftHalfPlane => l.re.abs(),
            Region::InsideUnitDisk => (l.norm() - 1.0).abs(),
        })
        .fold(f64::INFINITY, f64::min);
    let threshold = tol * m.norm().max(1.0);
    if n > 0 && distance <= threshold {
        return Err(RiccatiError::EigenvaluesOnBoundary {
            distance,
            threshold,
            condition: None,
            matrix,
            boundary,
        });
    }
    if conditioned && n > 0 {
        if let Some((distance, threshold, kappa)) = within_own_error_bound(m, &eigs, region) {
            return Err(RiccatiError::EigenvaluesOnBoundary {
                distance,
                threshold,
                condition: Some(kappa),
                matrix,
                boundary,
            });
        }
    }
    if k != n {
        return Err(RiccatiError::StableSubspaceDimension { found: k, expected: n, distance });
    }
    let u1 = schur.q.view((0, 0), (n, n)).clone_owned();
    let u2 = schur.q.view((n, 0), (n, n)).clone_owned();
    if n == 0 {
        return Ok(Subspace { y: Mat::zeros(0, 0), rcond_u1: 1.0, distance });
    }
    // X U1 = U2  ⇔  U1ᵀ Xᵀ = U2ᵀ.
    let (_, rcond_u1) = lu_rcond(&u1);
    if rcond_u1 < EPS {
        return Err(RiccatiError::SingularU1 { rcond: rcond_u1 });
    }
    let lut = u1.transpose().lu();
    let yt = lut.solve(&u2.transpose()).ok_or(RiccatiError::SingularU1 { rcond: rcond_u1 })?;
    Ok(Subspace { y: symmetrise(&yt.transpose()), rcond_u1, distance })
}

/// The eigenvalue of `m` closest to the boundary among those that lie within their own error
/// bound of it, `min(2n·ε·κ(λ), CAP_SQRT_EPS·√ε)·‖m‖_F` (κ(λ) from
/// [`eigenvalue_condition`]), as (distance, bound, κ); `None` if there is none. Only
/// eigenvalues within the cap of the boundary are examined (one complex SVD each), so a
/// spectrum well off the boundary costs nothing.
pub(super) fn within_own_error_bound(
    m: &Mat,
    eigs: &[Complex<f64>],
    region: Region,
) -> Option<(f64, f64, f64)> {
    let size = m.norm();
    let cap = CAP_SQRT_EPS * SQRT_EPS * size;
    let dim = m.nrows() as f64;
    let mut found: Option<(f64, f64, f64)> = None;
    for l in eigs.iter().filter(|l| l.im >= 0.0) {
        let d = match region {
            Region::OpenLeftHalfPlane => l.re.abs(),
            Region::InsideUnitDisk => (l.norm() - 1.0).abs(),
        };
        if d > cap {
            continue;
        }
        let kappa = eigenvalue_condition(m, *l);
        let bound = (dim * EPS * kappa * size).min(cap);
        if d <= bound && found.is_none_or(|(fd, _, _)| d < fd) {
            found = Some((d, bound, kappa));
        }
    }
    found
}

/// Checks that the closed-loop poles are strictly inside the region.
pub(super) fn check_stabilizing(
    poles: &[Complex<f64>],
    region: Region,
) -> Result<(), RiccatiError> {
    match region {
        Region::OpenLeftHalfPlane => {
            let v = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
            if v >= 0.0 {
                return Err(RiccatiError::NotStabilizing { what: "max Re λ", value: v });
            }
        }
        Region::InsideUnitDisk => {
            let v = poles.iter().map(|l| l.norm()).fold(f64::NEG_INFINITY, f64::max);
            if v >= 1.0 {
                return Err(RiccatiError::NotStabilizing { what: "max |λ|", value: v });
            }
        }
    }
    Ok(())
}
