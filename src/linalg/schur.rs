//! Real Schur form `A = Q T Qᵀ` with Schur vectors, its eigenvalues, and reordering so that a
//! selected set of eigenvalues comes first (cf. LAPACK DHSEQR/DLAHQR, DTREXC/DLAEXC, DTRSEN).
//!
//! # Purpose
//! For a real n × n matrix `A`, compute an orthogonal `Q` (n × n) and a quasi-upper-triangular
//! `T` (n × n) in standard form — 1 × 1 diagonal blocks for real eigenvalues, 2 × 2 blocks
//! `[a b; c a]` with `b·c < 0` for complex-conjugate pairs `a ± i·sqrt(−b·c)` — with
//! `A = Q T Qᵀ`; then reorder `T` by orthogonal similarity so that the eigenvalues chosen by a
//! predicate (or a [`Region`]) occupy the leading diagonal blocks, the leading columns of `Q`
//! spanning the corresponding invariant subspace.
//!
//! # Method
//! 1. Householder reduction to Hessenberg form and the Francis double-shift QR iteration of
//!    DLAHQR (file `schur/francis.rs`); converged 2 × 2 blocks are standardised (DLANV2).
//! 2. Reordering as in DTRSEN: the diagonal blocks are scanned top-down, and each selected block
//!    is moved up past the unselected ones by swaps of adjacent blocks (DTREXC). A swap of
//!    blocks `T11` (n1 × n1) and `T22` (n2 × n2), n1, n2 ∈ {1, 2}, is DLAEXC's: for 1 × 1/1 × 1 a
//!    Givens rotation; otherwise solve the small Sylvester equation `T11 X − X T22 = T12`
//!    (cf. DLASY2, Gaussian elimination with complete pivoting on the Kronecker form), take the
//!    orthogonal `W` from the Householder QR of `[−X; I]`, form `Wᵀ D W`, and accept the swap
//!    only if the block that must vanish is below `max(10·ε·‖D‖_max, safmin/ε)` (DLAEXC's
//!    weak test) and the back-transformation error `‖W D' Wᵀ − D‖_F` below
//!    `max(20·ε·‖D‖_F, safmin/ε)` (a strong test as in DTGEX2); the new 2 × 2 blocks are
//!    re-standardised.
//!
//! # References
//! G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed., 2013, §7.5 and §7.6.2;
//! Z. Bai, J. W. Demmel, "On swapping diagonal blocks in real Schur form", *Linear Algebra
//! Appl.* 186 (1993) 73–95; E. Anderson et al., *LAPACK Users' Guide*, 3rd ed., SIAM 1999.
//!
//! # Numerical aspects
//! The QR iteration costs about `25 n³` flops with Q; each swap `O(n)`, a full reordering at
//! most `O(n³)`. Both steps are backward stable: `‖Q T Qᵀ − A‖_F ≈ c·n·ε·‖A‖_F`,
//! `‖QᵀQ − I‖_F ≈ c·n·ε`. A swap of blocks with (nearly) equal eigenvalues is ill-conditioned
//! and may be rejected ([`SchurError::SwapRejected`]); the eigenvalues of the moved blocks
//! change by `O(ε‖A‖/sep(T11, T22))`.

#[path = "schur/francis.rs"]
mod francis;
mod reorder;

use reorder::check_quasi_triangular;
pub use reorder::{ordered_schur, reorder_schur};

use crate::linalg::Mat;
use nalgebra::Complex;

/// A real Schur decomposition `A = Q T Qᵀ`.
#[derive(Debug, Clone)]
pub struct RealSchur {
    /// Quasi-upper-triangular factor in standard form: 1 × 1 and 2 × 2 diagonal blocks.
    pub t: Mat,
    /// Orthogonal Schur vectors.
    pub q: Mat,
}

impl RealSchur {
    /// The eigenvalues read off the diagonal blocks of `t`, in their order on the diagonal
    /// (a complex pair as `re + i·im`, `re − i·im`, `im > 0`).
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        quasi_triangular_eigenvalues(&self.t)
    }
}

/// Where the eigenvalues to be put first lie.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// `Re λ < 0` (continuous-time stable).
    OpenLeftHalfPlane,
    /// `|λ| < 1` (discrete-time stable).
    InsideUnitDisk,
}

impl Region {
    /// Whether `lambda` lies in the region.
    pub fn contains(self, lambda: Complex<f64>) -> bool {
        match self {
            Region::OpenLeftHalfPlane => lambda.re < 0.0,
            Region::InsideUnitDisk => lambda.norm() < 1.0,
        }
    }
}

/// Errors of the Schur kernels.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SchurError {
    /// The matrix is not square.
    #[error("real Schur form: the matrix must be square, found {0} × {1}")]
    NotSquare(usize, usize),
    /// The QR iteration did not converge.
    #[error("real Schur form: QR iteration did not converge in {0} iterations")]
    NoConvergence(usize),
    /// The matrix has a NaN or infinite entry.
    #[error("real Schur form: entry ({row}, {col}) is not finite ({value})")]
    NonFinite {
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of the first non-finite entry.
        col: usize,
        /// The value found.
        value: f64,
    },
    /// A swap of adjacent diagonal blocks was rejected because it would have perturbed `T`
    /// too much (the blocks have nearly equal eigenvalues): the ordering is incomplete.
    #[error(
        "Schur reordering: swap of the {n1} × {n1} and {n2} × {n2} blocks at row {row} rejected \
         (error {error:.3e} > threshold {threshold:.3e}; the eigenvalues are too close to separate)"
    )]
    SwapRejected {
        /// First row of the upper block.
        row: usize,
        /// Size of the upper block.
        n1: usize,
        /// Size of the lower block.
        n2: usize,
        /// The value of the failed test (weak: largest entry of the block that must vanish;
        /// strong: `‖W D' Wᵀ − D‖_F`).
        error: f64,
        /// Its threshold (`max(10·ε·‖D‖_max, safmin/ε)` or `max(20·ε·‖D‖_F, safmin/ε)`).
        threshold: f64,
    },
    /// The argument is not in real Schur form (a subdiagonal entry outside the 2 × 2 blocks, or
    /// a 2 × 2 block that is not standardised).
    #[error("Schur reordering: T is not in standard real Schur form at row {0}")]
    NotQuasiTriangular(usize),
}

fn check_input(a: &Mat) -> Result<(), SchurError> {
    if a.nrows() != a.ncols() {
        return Err(SchurError::NotSquare(a.nrows(), a.ncols()));
    }
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(SchurError::NonFinite { row: i, col: j, value: a[(i, j)] });
            }
        }
    }
    Ok(())
}

/// Computes the real Schur form `A = Q T Qᵀ` of a square matrix (cf. DGEES without sorting,
/// DHSEQR/DLAHQR).
///
/// **Purpose**: `A` n × n real; `T` n × n quasi-upper-triangular in standard form, `Q` n × n
/// orthogonal. **Method**: Householder–Hessenberg reduction and Francis double-shift QR with
/// Ahues–Tisseur deflation and DLANV2 standardisation (see the module documentation).
/// **Numerical aspects**: ~25 n³ flops; backward stable.
///
/// # Errors
/// [`SchurError::NotSquare`], [`SchurError::NonFinite`] for bad input;
/// [`SchurError::NoConvergence`] if the QR iteration exceeds `30·max(10, n)` iterations per
/// eigenvalue group (not observed in practice).
pub fn real_schur(a: &Mat) -> Result<RealSchur, SchurError> {
    check_input(a)?;
    let mut t = a.clone();
    let mut q = francis::hessenberg(&mut t);
    francis::hessenberg_qr(&mut t, &mut q).map_err(SchurError::NoConvergence)?;
    Ok(RealSchur { t, q })
}

/// Size of the diagonal block of quasi-triangular `t` starting at row `k`.
pub(super) fn block_size(t: &Mat, k: usize) -> usize {
    if k + 1 < t.nrows() && t[(k + 1, k)] != 0.0 {
        2
    } else {
        1
    }
}

/// Eigenvalues of the 2 × 2 block of `t` at row `k` as `(re, im)` with `im ≥ 0` (one member
/// of the pair; `im = 0` if the block, unexpectedly, has real eigenvalues — then the larger).
pub(super) fn block_eigen_2x2(t: &Mat, k: usize) -> (Complex<f64>, Complex<f64>) {
    let ([a, b, c, d], _, _) =
        francis::standardize_2x2(t[(k, k)], t[(k, k + 1)], t[(k + 1, k)], t[(k + 1, k + 1)]);
    if c == 0.0 {
        (Complex::new(a, 0.0), Complex::new(d, 0.0))
    } else {
        let im = b.abs().sqrt() * c.abs().sqrt();
        (Complex::new(a, im), Complex::new(a, -im))
    }
}

/// The eigenvalues of a square matrix, in the order of the diagonal of its real Schur form; a
/// complex pair appears as `re + i·im`, `re − i·im` with `im > 0`.
///
/// A matrix that is already quasi-upper-triangular (e.g. [`RealSchur::t`]: zeros below the
/// subdiagonal, no two consecutive nonzero subdiagonal entries) has its eigenvalues read off
/// the 1 × 1 and 2 × 2 diagonal blocks (2 × 2 blocks via DLANV2) in O(n); any other matrix
/// goes through [`eigenvalues`].
///
/// # Errors
/// As [`eigenvalues`], for a matrix that is not quasi-upper-triangular: not square, not
/// finite, or a QR iteration that does not converge.
pub fn schur_eigenvalues(t: &Mat) -> Result<Vec<Complex<f64>>, SchurError> {
    check_input(t)?;
    if check_quasi_triangular(t).is_ok() {
        return Ok(quasi_triangular_eigenvalues(t));
    }
    eigenvalues(t)
}

/// Eigenvalues read off the diagonal blocks of a quasi-upper-triangular `t`.
fn quasi_triangular_eigenvalues(t: &Mat) -> Vec<Complex<f64>> {
    let n = t.nrows();
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)] != 0.0 {
            let (l1, l2) = block_eigen_2x2(t, k);
            out.push(l1);
            out.push(l2);
            k += 2;
        } else {
            out.push(Complex::new(t[(k, k)], 0.0));
            k += 1;
        }
    }
    out
}

/// The eigenvalues of a general square matrix (cf. DHSEQR with JOB = 'E', COMPZ = 'N'), in
/// the order of the diagonal of its real Schur form; a complex pair appears as `re + i·im`,
/// `re − i·im` with `im > 0`.
///
/// The same Hessenberg reduction and Francis iteration as [`real_schur`], but neither the
/// Schur vectors nor the parts of `T` outside the active block are formed: about `10 n³`
/// flops instead of `25 n³`, with the same backward error.
///
/// # Errors
/// As [`real_schur`].
pub fn eigenvalues(a: &Mat) -> Result<Vec<Complex<f64>>, SchurError> {
    check_input(a)?;
    let mut h = francis::hessenberg_only(a);
    francis::hessenberg_eigenvalues(&mut h).map_err(SchurError::NoConvergence)
}

#[cfg(test)]
pub(crate) mod tests;
