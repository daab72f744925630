//! Linear least squares by Householder QR, with the parameter covariance (cf. LAPACK DGELS,
//! and the covariance `(RᵀR)⁻¹ λ` of Ljung's linear regression).
//!
//! # Purpose
//! For a regressor matrix `Φ` (N × d, N > d) and data `y` (N), computes
//!
//! ```text
//! θ̂ = argmin_θ ‖y − Φ θ‖₂,   ε = y − Φ θ̂,   RSS = εᵀε,
//! λ̂ = RSS / (N − d),          P = λ̂ (ΦᵀΦ)⁻¹ = λ̂ (RᵀR)⁻¹,
//! ```
//! where `Φ = Q R` (Q N × d with orthonormal columns, R d × d upper triangular). `P` is the
//! covariance of `θ̂` when `y = Φ θ₀ + e` with white `e` of variance λ (Ljung 1999, eq. 7.34 and
//! section 9.1); `λ̂` is its unbiased estimate.
//!
//! # Method
//! 1. Householder QR of `Φ` (faer's blocked Householder QR, no pivoting — 5–10× faster than
//!    an unblocked column loop at N = 2500, d = 50, which is what `identify`'s budget needs),
//!    and `Qᵀ y` applied by the same reflectors; R is taken back to nalgebra. Above 8192
//!    rows the triangular factor of `[Φ | y]` is accumulated over blocks of 4096 rows
//!    (sequential tall-skinny QR), which keeps the cost per row constant as N grows.
//! 2. `R θ = (Qᵀ y)[0..d]` by back substitution.
//! 3. The residual is formed explicitly, `ε = y − Φ θ̂`, so RSS is exact to rounding even when
//!    the fit is nearly perfect.
//! 4. `R⁻¹` by back substitution on the identity, and `(RᵀR)⁻¹ = R⁻¹ R⁻ᵀ` (symmetric by
//!    construction).
//! 5. The 2-norm condition number of `Φ` (= that of `R`) from the singular values of `R`.
//!
//! # References
//! - E. Anderson et al., *LAPACK Users' Guide*, 3rd ed., SIAM 1999: DGELS, DGEQRF.
//! - G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed., 2013, section 5.3.
//! - L. Ljung, *System Identification: Theory for the User*, 2nd ed., 1999, sections 7.3, 9.1.
//!
//! # Numerical aspects
//! Cost ≈ 2Nd² − 2d³/3 flops for the QR, O(d³) for R⁻¹ and the SVD of R. The solution is
//! backward stable; its relative error is about `ε κ₂(Φ) + ε κ₂(Φ)² ‖ε‖/(‖Φ‖‖θ̂‖)`. `κ₂(Φ)` is
//! returned as [`Lstsq::cond`]. A regressor with `σ_min ≤ d · ε · σ_max` is numerically rank
//! deficient and is refused ([`LstsqError::RankDeficient`]), since then θ̂ is not determined by
//! the data.
//!
//! # Errors
//! [`LstsqError::Shape`] when `Φ` and `y` disagree or `N ≤ d`; [`LstsqError::NotFinite`] for NaN
//! or infinite data; [`LstsqError::RankDeficient`] with the condition number.

use crate::linalg::{Mat, EPS};

/// The least-squares solution with its statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct Lstsq {
    /// The estimate θ̂ (d).
    pub theta: Vec<f64>,
    /// The residual ε = y − Φθ̂ (N).
    pub residual: Vec<f64>,
    /// The residual sum of squares εᵀε.
    pub rss: f64,
    /// The unbiased residual variance λ̂ = RSS / (N − d).
    pub variance: f64,
    /// The parameter covariance λ̂ (RᵀR)⁻¹ (d × d).
    pub covariance: Mat,
    /// The 2-norm condition number of Φ.
    pub cond: f64,
}

/// Why a least-squares problem has no (unique) solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LstsqError {
    /// The dimensions do not fit, or there are no more equations than unknowns.
    #[error("least squares: {rows} equations for {unknowns} unknowns and {rhs} data values: need as many data values as equations and more equations than unknowns")]
    Shape {
        /// Rows of Φ.
        rows: usize,
        /// Columns of Φ.
        unknowns: usize,
        /// Length of y.
        rhs: usize,
    },
    /// A regressor or data value is NaN or infinite.
    #[error("least squares: a regressor or data value is not finite ({value})")]
    NotFinite {
        /// The value found.
        value: f64,
    },
    /// The regressor matrix is numerically rank deficient.
    #[error("least squares: the regressor matrix is rank deficient (condition number {cond:.3e}, smallest singular value {sigma_min:.3e})")]
    RankDeficient {
        /// σ_max/σ_min (may be infinite).
        cond: f64,
        /// The smallest singular value of Φ.
        sigma_min: f64,
    },
}

/// Solves `min ‖y − Φθ‖₂` by Householder QR and returns θ̂, the residual, λ̂ and the covariance
/// `λ̂ (ΦᵀΦ)⁻¹` (cf. DGELS). See the module documentation.
pub fn lstsq_qr(phi: &Mat, y: &[f64]) -> Result<Lstsq, LstsqError> {
    let (n_rows, d) = phi.shape();
    lstsq_qr_fn(n_rows, d, |i, j| phi[(i, j)], y)
}

/// [`lstsq_qr`] for a regressor given by its entries `phi(i, j)` (`n_rows × d`), which is
/// never stored whole: a structured regressor (ARX: shifted copies of u and y) is formed
/// block by block where it is used, so a 100 000-row problem does not write and re-read a
/// 16 MB matrix from memory (the passes that made its cost per row grow with N).
pub fn lstsq_qr_fn(
    n_rows: usize,
    d: usize,
    phi: impl Fn(usize, usize) -> f64,
    y: &[f64],
) -> Result<Lstsq, LstsqError> {
    if y.len() != n_rows || n_rows <= d || d == 0 {
        return Err(LstsqError::Shape { rows: n_rows, unknowns: d, rhs: y.len() });
    }
    if let Some(value) = (0..n_rows)
        .flat_map(|i| (0..d).map(move |j| (i, j)))
        .map(|(i, j)| phi(i, j))
        .chain(y.iter().copied())
        .find(|v| !v.is_finite())
    {
        return Err(LstsqError::NotFinite { value });
    }
    // Thesis-sized problems (N ≤ 8192): one QR of Φ, Qᵀy by its reflectors; larger N
    // row block by row block, which keeps the QR in cache.
    let (r, theta) = if n_rows <= 2 * BLOCK_ROWS {
        use faer::linalg::solvers::SolveLstsq;
        let fphi = faer::Mat::<f64>::from_fn(n_rows, d, &phi);
        let qr = fphi.qr();
        let fr = qr.thin_R();
        let r = Mat::from_fn(d, d, |i, j| if j >= i { fr[(i, j)] } else { 0.0 });
        let rhs = faer::Mat::<f64>::from_fn(n_rows, 1, |i, _| y[i]);
        let sol = qr.solve_lstsq(&rhs);
        (r, (0..d).map(|i| sol[(i, 0)]).collect::<Vec<f64>>())
    } else {
        let (r, z) = blocked_r_factor(n_rows, d, &phi, y);
        let theta = back_substitute(&r, &z);
        (r, theta)
    };
    let sv = r.singular_values();
    let sigma_max = sv.max();
    let sigma_min = sv.min();
    let cond = if sigma_min > 0.0 { sigma_max / sigma_min } else { f64::INFINITY };
    if sigma_min <= d as f64 * EPS * sigma_max {
        return Err(LstsqError::RankDeficient { cond, sigma_min });
    }
    let residual: Vec<f64> =
        (0..n_rows).map(|i| y[i] - (0..d).map(|j| phi(i, j) * theta[j]).sum::<f64>()).collect();
    let rss: f64 = residual.iter().map(|e| e * e).sum();
    let variance = rss / (n_rows - d) as f64;
    let r_inv = upper_triangular_inverse(&r);
    let mut covariance = &r_inv * r_inv.transpose();
    covariance *= variance;
    // Symmetrise exactly (the product is symmetric up to rounding only).
    for i in 0..d {
        for j in 0..i {
            let m = 0.5 * (covariance[(i, j)] + covariance[(j, i)]);
            covariance[(i, j)] = m;
            covariance[(j, i)] = m;
        }
    }
    Ok(Lstsq { theta, residual, rss, variance, covariance, cond })
}

/// Rows per block of [`blocked_r_factor`] (4096 × 51 doubles: 1.7 MB at d = 50, the
/// per-core cache of the bench machine; 0.7 MB at d = 20).
const BLOCK_ROWS: usize = 4096;

/// `(R, z)` from the `(d + 1) × (d + 1)` triangular factor of `[Φ | y]`: `R` its leading
/// `d × d` block, `z = (Qᵀ y)[0..d]` its last column.
fn triangular_part(fr: faer::MatRef<'_, f64>, d: usize) -> (Mat, Vec<f64>) {
    let r = Mat::from_fn(d, d, |i, j| if j >= i { fr[(i, j)] } else { 0.0 });
    let z = (0..d).map(|i| fr[(i, d)]).collect();
    (r, z)
}

/// The triangular factor of `[Φ | y]` row block by row block (a sequential tall-skinny
/// QR, cf. Demmel, Grigori, Hoemmen, Langou, "Communication-optimal parallel and sequential
/// QR and LU factorizations", SIAM J. Sci. Comput. 34 (2012) A206–A239): the running
/// `(d + 1) × (d + 1)` factor is stacked on the next [`BLOCK_ROWS`] rows and refactored.
/// The same flops as one QR (plus `O(N d³ / BLOCK_ROWS)`), but every pass stays in cache:
/// one QR of a 100 000 × 21 matrix (16 MB) ran memory-bound, 1.2–1.4× the per-row cost of
/// a 25 000-row one. Backward stable as one Householder QR.
fn blocked_r_factor(
    n_rows: usize,
    d: usize,
    phi: impl Fn(usize, usize) -> f64,
    y: &[f64],
) -> (Mat, Vec<f64>) {
    let mut running = faer::Mat::<f64>::zeros(0, d + 1);
    let mut start = 0;
    while start < n_rows {
        let end = (start + BLOCK_ROWS).min(n_rows);
        let k = running.nrows();
        let block = faer::Mat::<f64>::from_fn(k + end - start, d + 1, |i, j| {
            if i < k {
                running[(i, j)]
            } else if j < d {
                phi(start + i - k, j)
            } else {
                y[start + i - k]
            }
        });
        let qr = block.qr();
        let fr = qr.thin_R();
        running =
            faer::Mat::<f64>::from_fn(
                fr.nrows(),
                d + 1,
                |i, j| {
                    if j >= i {
                        fr[(i, j)]
                    } else {
                        0.0
                    }
                },
            );
        start = end;
    }
    triangular_part(running.as_ref(), d)
}

/// Solves `R θ = z` for upper-triangular nonsingular `R` (cf. DTRSV).
fn back_substitute(r: &Mat, z: &[f64]) -> Vec<f64> {
    let d = r.nrows();
    let mut theta = z.to_vec();
    for i in (0..d).rev() {
        let s: f64 = (i + 1..d).map(|k| r[(i, k)] * theta[k]).sum();
        theta[i] = (theta[i] - s) / r[(i, i)];
    }
    theta
}

/// The inverse of a nonsingular upper-triangular matrix by back substitution (cf. DTRTRI).
fn upper_triangular_inverse(r: &Mat) -> Mat {
    let d = r.nrows();
    let mut x = Mat::zeros(d, d);
    for col in 0..d {
        x[(col, col)] = 1.0 / r[(col, col)];
        for i in (0..col).rev() {
            let mut s = 0.0;
            for k in i + 1..=col {
                s += r[(i, k)] * x[(k, col)];
            }
            x[(i, col)] = -s / r[(i, i)];
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Vector;

    #[test]
    fn normal_equations_and_covariance_hold() {
        // A small overdetermined problem with a nonzero residual.
        let phi = Mat::from_row_slice(
            6,
            3,
            &[
                1.0, 0.5, -1.0, 2.0, 1.0, 0.0, 0.3, -0.7, 1.0, 1.0, 1.0, 1.0, -2.0, 0.1, 0.4, 0.0,
                3.0, 1.0,
            ],
        );
        let y = [1.0, -1.0, 0.5, 2.0, 0.25, -3.0];
        let s = lstsq_qr(&phi, &y).unwrap();
        // Normal equations Φᵀε = 0, relative to ‖Φ‖‖y‖ (backward stable: O(ε) with a small
        // factor for N = 6, d = 3).
        let e = Vector::from_column_slice(&s.residual);
        let g = phi.transpose() * &e;
        let scale = phi.norm() * Vector::from_column_slice(&y).norm();
        assert!(g.amax() <= 50.0 * EPS * scale, "Φᵀε = {g}");
        // P (ΦᵀΦ) = λ I.
        let pg = &s.covariance * (phi.transpose() * &phi);
        let expect = Mat::identity(3, 3) * s.variance;
        assert!((pg - expect).amax() <= 1e3 * EPS * s.variance * s.cond * s.cond);
        assert!((s.variance - s.rss / 3.0).abs() <= 4.0 * EPS * s.variance);
    }

    #[test]
    fn blocked_factor_agrees_with_one_qr() {
        // N = 3·BLOCK_ROWS + 17 rows (four blocks, the last short), d = 7: the blocked and
        // the one-shot factor give the same θ̂ and the normal equations hold to O(ε).
        let (n, d) = (3 * BLOCK_ROWS + 17, 7);
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let phi = Mat::from_fn(n, d, |_, _| next());
        let y: Vec<f64> = (0..n).map(|_| next()).collect();
        let s = lstsq_qr(&phi, &y).unwrap();
        assert!(n > 2 * BLOCK_ROWS, "the blocked path is taken");
        let aug =
            faer::Mat::<f64>::from_fn(n, d + 1, |i, j| if j < d { phi[(i, j)] } else { y[i] });
        let (r, z) = triangular_part(aug.qr().thin_R(), d);
        let theta = back_substitute(&r, &z);
        let tnorm = theta.iter().map(|t| t * t).sum::<f64>().sqrt();
        for (a, b) in s.theta.iter().zip(&theta) {
            // Both backward stable: they differ by ~ε κ(Φ) ‖θ̂‖ (κ ≈ 1.1 here), times √N
            // for the accumulation over the rows.
            assert!((a - b).abs() <= 10.0 * (n as f64).sqrt() * EPS * s.cond * tnorm, "{a} {b}");
        }
        let e = Vector::from_column_slice(&s.residual);
        let g = phi.transpose() * &e;
        let scale = phi.norm() * Vector::from_column_slice(&y).norm();
        assert!(g.amax() <= 10.0 * (n as f64).sqrt() * EPS * scale, "Φᵀε = {g}");
    }

    #[test]
    fn refuses_rank_deficient_and_bad_shapes() {
        let phi = Mat::from_row_slice(4, 2, &[1.0, 2.0, 2.0, 4.0, 3.0, 6.0, 4.0, 8.0]);
        let e = lstsq_qr(&phi, &[1.0, 2.0, 3.0, 4.0]).unwrap_err();
        assert!(matches!(e, LstsqError::RankDeficient { .. }), "{e}");
        let e = lstsq_qr(&phi, &[1.0, 2.0]).unwrap_err();
        assert!(matches!(e, LstsqError::Shape { .. }), "{e}");
        let phi = Mat::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]);
        assert!(matches!(lstsq_qr(&phi, &[1.0, 2.0]), Err(LstsqError::Shape { .. })));
        let phi = Mat::from_row_slice(3, 1, &[1.0, f64::NAN, 0.0]);
        assert!(matches!(lstsq_qr(&phi, &[1.0, 2.0, 3.0]), Err(LstsqError::NotFinite { .. })));
    }
}
