//! What the Riccati solvers return: the solutions of a CARE or DARE and of a general
//! Hamiltonian, and the errors, each carrying the numbers that decided.

use crate::linalg::schur::SchurError;
use crate::linalg::Mat;
use nalgebra::Complex;

/// Relative tolerance of the boundary test: an eigenvalue `λ` of the (scaled) Hamiltonian or
/// symplectic matrix `M` counts as on the boundary when `|Re λ|` (or `||λ| − 1|`) is at most
/// `BOUNDARY_TOL · max(1, ‖M‖_F)`. Simple eigenvalues are computed to about `ε‖M‖`; a double
/// eigenvalue on the axis (an unobservable or uncontrollable boundary mode) splits by about
/// `sqrt(ε)‖M‖` and is then caught by the count, the `U1` test or the residual check.
pub const BOUNDARY_TOL: f64 = 1e-10;

/// The part of [`RiccatiError::EigenvaluesOnBoundary`]'s message that names the error bound.
fn condition_note(condition: Option<f64>) -> String {
    match condition {
        Some(k) => format!(
            ": its own error bound min(2n·ε·κ(λ), 10√ε)·‖H‖ for an eigenvalue of condition \
             κ(λ) = {k:.2e}"
        ),
        None => String::new(),
    }
}

/// The stabilizing solution of a CARE or DARE.
#[derive(Debug, Clone)]
pub struct RiccatiSolution {
    /// The symmetric stabilizing solution `X` (n × n).
    pub x: Mat,
    /// The state-feedback gain `K` (m × n), `u = −K x`.
    pub gain: Mat,
    /// Eigenvalues of `A − BK`.
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// Relative residual (normalisation in the module documentation).
    pub residual_rel: f64,
    /// Reciprocal 1-norm condition number of `U1` (SB02MD's RCOND).
    pub rcond: f64,
}

/// The stabilizing solution `X = Ric(H)` of a Hamiltonian.
#[derive(Debug, Clone)]
pub struct HamiltonianSolution {
    /// The symmetric solution `X` (n × n) of `AᵀX + XA − XGX + Q = 0`.
    pub x: Mat,
    /// `min |Re λ|` over the eigenvalues of `H`: the distance of the spectrum from the axis.
    pub min_abs_real_eig: f64,
    /// Reciprocal 1-norm condition number of `U1`.
    pub rcond_u1: f64,
    /// `‖AᵀX + XA − XGX + Q‖_F / (‖Q‖_F + ‖AᵀX‖_F + ‖XA‖_F + ‖XGX‖_F)`.
    pub residual_rel: f64,
}

/// Errors of the Riccati solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// A matrix has the wrong dimensions.
    #[error(
        "Riccati equation: {name} must be {expected_rows} × {expected_cols}, found {rows} × {cols}"
    )]
    DimensionMismatch {
        /// Which matrix (`"A"`, `"B"`, `"Q"`, `"R"`, `"S"`, `"H"`).
        name: &'static str,
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
    },
    /// A matrix has a NaN or infinite entry.
    #[error("Riccati equation: {name}[{row}][{col}] is not finite ({value})")]
    NonFinite {
        /// Which matrix.
        name: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// The value.
        value: f64,
    },
    /// A weight that must be symmetric is not.
    #[error("Riccati equation: {name} is not symmetric (‖{name} − {name}ᵀ‖_F/‖{name}‖_F = {departure:.3e})")]
    NotSymmetric {
        /// Which matrix.
        name: &'static str,
        /// Relative departure from symmetry.
        departure: f64,
    },
    /// The matrix passed as a Hamiltonian is not one.
    #[error(
        "Hamiltonian: H is not of the form [A −G; −Q −Aᵀ] with G, Q symmetric \
         (relative departure {departure:.3e})"
    )]
    NotHamiltonian {
        /// Relative departure from Hamiltonian structure.
        departure: f64,
    },
    /// `R` (CARE) is singular to working precision.
    #[error("Riccati equation: R is singular to working precision (rcond = {rcond:.3e})")]
    SingularR {
        /// Reciprocal 1-norm condition number of `R`.
        rcond: f64,
    },
    /// DARE: both `Â = A − B R⁻¹ Sᵀ` and `M + L` (the symplectic pencil at −1) are singular,
    /// so neither the symplectic matrix nor the Cayley transform can be formed.
    #[error(
        "discrete Riccati equation: A − B R⁻¹ Sᵀ is singular and the symplectic pencil has an \
         eigenvalue at −1 (best rcond = {rcond:.3e}); the Schur method cannot be applied"
    )]
    SingularA {
        /// The larger of the reciprocal condition numbers of `Â` and `M + L`.
        rcond: f64,
    },
    /// An eigenvalue lies on (or numerically on) the imaginary axis / unit circle: no
    /// stabilizing solution (an uncontrollable or unobservable mode on the boundary).
    #[error(
        "no stabilizing solution: an eigenvalue of the {matrix} lies {distance:.3e} from the \
         {boundary} (threshold {threshold:.3e}{}); a mode on the boundary is uncontrollable or \
         unobservable, or, for an H∞ Hamiltonian, γ is too small",
        condition_note(*condition)
    )]
    EigenvaluesOnBoundary {
        /// `min |Re λ|` or `min ||λ| − 1|`; with `condition`, that eigenvalue's distance.
        distance: f64,
        /// The threshold it was compared with: `BOUNDARY_TOL·max(1, ‖M‖_F)`, or, with
        /// `condition`, the eigenvalue's own error bound (see
        /// [`hamiltonian_stabilizing_solution`]).
        threshold: f64,
        /// κ(λ) of the eigenvalue when its own error bound decided (Hamiltonians only).
        condition: Option<f64>,
        /// `"Hamiltonian matrix"` or `"symplectic matrix"`.
        matrix: &'static str,
        /// `"imaginary axis"` or `"unit circle"`.
        boundary: &'static str,
    },
    /// The stable invariant subspace does not have dimension n. The spectrum of a
    /// Hamiltonian (symplectic) matrix is symmetric about the axis (circle), so this means an
    /// eigenvalue pair sits numerically on the boundary although `distance` exceeded the
    /// threshold: treat it like [`RiccatiError::EigenvaluesOnBoundary`].
    #[error(
        "no stabilizing solution: {found} stable eigenvalues found, {expected} needed \
         (closest eigenvalue {distance:.3e} from the boundary)"
    )]
    StableSubspaceDimension {
        /// Number of stable eigenvalues found.
        found: usize,
        /// n.
        expected: usize,
        /// `min |Re λ|` or `min ||λ| − 1|`.
        distance: f64,
    },
    /// `U1` is singular: the stable subspace is not a graph `[I; X]` (no stabilizing
    /// solution, e.g. an unstabilizable or undetectable mode).
    #[error("no stabilizing solution: U1 is singular to working precision (rcond = {rcond:.3e})")]
    SingularU1 {
        /// Reciprocal 1-norm condition number of `U1`.
        rcond: f64,
    },
    /// The solution does not make the closed loop stable (found a pole at the given real part
    /// or modulus), which happens when a boundary mode slipped past the eigenvalue test.
    #[error(
        "no stabilizing solution: the computed closed loop has a pole with {what} = {value:.3e}"
    )]
    NotStabilizing {
        /// `"max Re λ"` or `"max |λ|"`.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The Schur step failed.
    #[error(transparent)]
    Schur(#[from] SchurError),
}
