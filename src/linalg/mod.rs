//! Dense kernels the matrix crates lack: ordered real Schur form, eigenvalue condition
//! numbers, Sylvester and Lyapunov equations, algebraic Riccati equations, least squares
//! with covariance.
//!
//! One algorithm per file. The common matrix type is nalgebra's [`DMatrix<f64>`] (alias
//! [`Mat`]); faer is used inside kernels where it provides a decomposition nalgebra lacks.

pub use nalgebra::{DMatrix, DVector};

/// The dense real matrix type used across `linalg` and `lti`.
pub type Mat = DMatrix<f64>;
/// The dense real vector type used across `linalg` and `lti`.
pub type Vector = DVector<f64>;

/// Unit roundoff of f64 (2⁻⁵³ ≈ 1.1e-16); tolerances are multiples of it.
pub const EPS: f64 = f64::EPSILON;

pub mod eigcond;
pub mod lstsq;
pub mod lyapunov;
pub mod riccati;
pub mod schur;
pub mod sylvester;
