//! Real Schur form `A = Q T Qᵀ` (T quasi-upper-triangular, Q orthogonal) and its eigenvalues.
//!
//! Interface placeholder over nalgebra's capped Schur iteration; the ordered form
//! (cf. LAPACK DHSEQR / DTREXC / DTRSEN) replaces it.

use crate::linalg::Mat;

/// A real Schur decomposition `A = Q T Qᵀ`.
#[derive(Debug, Clone)]
pub struct RealSchur {
    /// Quasi-upper-triangular factor: 1 × 1 and 2 × 2 diagonal blocks.
    pub t: Mat,
    /// Orthogonal Schur vectors.
    pub q: Mat,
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
}

/// Computes the real Schur form of a square matrix.
pub fn real_schur(a: &Mat) -> Result<RealSchur, SchurError> {
    if a.nrows() != a.ncols() {
        return Err(SchurError::NotSquare(a.nrows(), a.ncols()));
    }
    let max_iter = 100 * a.nrows().max(1);
    let s = a
        .clone()
        .try_schur(crate::linalg::EPS, max_iter)
        .ok_or(SchurError::NoConvergence(max_iter))?;
    let (q, t) = s.unpack();
    Ok(RealSchur { t, q })
}
