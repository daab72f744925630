//! Algebraic Riccati equations by the Schur method: continuous (CARE) and discrete (DARE) with
//! a cross term, and the stabilizing solution of a general Hamiltonian (indefinite weights, as
//! in H∞ synthesis). Cf. SLICOT SB02MD (and SB02OD for the cross term).
//!
//! # Purpose
//! With `A` n × n, `B` n × m, `Q = Qᵀ` n × n, `R = Rᵀ` m × m nonsingular and `S` n × m
//! (zero if absent), find the symmetric stabilizing `X` (n × n) of
//!
//! * CARE  `AᵀX + XA − (XB + S) R⁻¹ (BᵀX + Sᵀ) + Q = 0`, gain `K = R⁻¹(BᵀX + Sᵀ)`, closed
//!   loop `A − BK` Hurwitz;
//! * DARE  `AᵀXA − X − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q = 0`, gain
//!   `K = (R + BᵀXB)⁻¹(BᵀXA + Sᵀ)`, closed loop `A − BK` Schur-stable;
//! * for a Hamiltonian `H = [A −G; −Q −Aᵀ]` (2n × 2n, `G`, `Q` symmetric, possibly
//!   indefinite) the `X` with `AᵀX + XA − XGX + Q = 0` and `A − GX` Hurwitz.
//!
//! # Method
//! The cross term is removed first: `Â = A − B R⁻¹ Sᵀ`, `Q̂ = Q − S R⁻¹ Sᵀ`,
//! `G = B R⁻¹ Bᵀ` give the same `X` (Laub 1979, §5). Then, as in SB02MD:
//! 1. form the Hamiltonian `H = [Â −G; −Q̂ −Âᵀ]` (CARE); for the DARE, whose stable
//!    deflating subspace `[I; X]` belongs to the symplectic pencil
//!    `(M, L) = ([Â 0; −Q̂ I], [I G; 0 Âᵀ])`, one of two matrices with exactly that invariant
//!    subspace, whichever needs the better conditioned inverse (larger rcond):
//!    SB02MD's symplectic matrix `Z = L⁻¹M = [Â + G Â⁻ᵀ Q̂  −G Â⁻ᵀ; −Â⁻ᵀ Q̂  Â⁻ᵀ]` (needs `Â`
//!    nonsingular; stable set: inside the unit disk), or the Cayley transform
//!    `C = (M + L)⁻¹(M − L)` (needs `M + L` nonsingular, i.e. no pencil eigenvalue at −1;
//!    it maps `λ` to `(λ − 1)/(λ + 1)`, the unit disk onto the open left half plane, and
//!    handles singular `Â`, e.g. input delays, whose eigenvalue 0 maps to −1);
//! 2. balance and scale: a diagonal change of state coordinates `x = D x'` (powers of 2,
//!    chosen as in DGEBAL on the Hamiltonian's row/column sums while keeping its structure,
//!    after Benner 2001; `X = D⁻¹ X' D⁻¹` exactly), then `G ← σG`, `Q̂ ← Q̂/σ` with
//!    `σ = sqrt(‖Q̂‖_F / ‖G‖_F)` (SB02MD's SCAL = 'G'; a similarity
//!    `diag(I, I/σ)·H·diag(I, σI)`, so the spectrum is unchanged and `X = σ·Y`); both
//!    transformations are similarities, so the eigenvalues are those of the original data;
//! 3. ordered real Schur form `H = U T Uᵀ` with the n eigenvalues in the open left half plane
//!    (or inside the unit disk) first ([`crate::linalg::schur::ordered_schur`]); an
//!    eigenvalue within `BOUNDARY_TOL` of the boundary means no stabilizing solution, and
//!    for a general Hamiltonian (H∞) so does one within its own first-order error bound
//!    `min(2n·ε·κ(λ), 10√ε)·‖H‖` of the axis ([`hamiltonian_stabilizing_solution`]);
//! 4. with `[U1; U2]` the first n columns, `X = U2 U1⁻¹` (solved by LU with partial pivoting)
//!    and symmetrised `X ← (X + Xᵀ)/2`;
//! 5. if the relative residual exceeds `100·ε`, at most two Newton steps `X ← X + Δ` with
//!    `A_cᵀΔ + ΔA_c + Res(X) = 0` (Kleinman; continuous) or `A_cᵀΔA_c − Δ + Res(X) = 0`
//!    (Hewer; discrete), `A_c = A − BK`, solved by Bartels–Stewart
//!    ([`crate::linalg::lyapunov`]); a step is kept only if it lowers the residual (cf. SLICOT
//!    SG02CD's Newton refinement). This recovers full accuracy on ill-conditioned problems
//!    (small `rcond`) at the cost of one or two n × n Lyapunov solves.
//!
//! # References
//! A. J. Laub, "A Schur method for solving algebraic Riccati equations", *IEEE Trans. Autom.
//! Control* AC-24(6), 1979, 913–921; V. Sima, *Algorithms for Linear-Quadratic Optimization*,
//! Marcel Dekker 1996, ch. 3; SLICOT Library documentation of SB02MD (release 5.0, 2004);
//! K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, Prentice Hall 1996, §13.1
//! (Hamiltonian, `Ric(H)`); P. Benner, "Symplectic balancing of Hamiltonian matrices", *SIAM
//! J. Sci. Comput.* 22(5), 2001, 1885–1904; D. L. Kleinman, "On an iterative technique for
//! Riccati equation computations", *IEEE Trans. Autom. Control* 13, 1968, 114–115;
//! G. A. Hewer, "An iterative technique for the computation of the steady state gains for the
//! discrete optimal regulator", *IEEE Trans. Autom. Control* 16, 1971, 382–384.
//!
//! # Numerical aspects
//! Cost about `25·(2n)³` flops for the Schur form plus `O(n³)` for the rest. The Schur step is
//! backward stable; the accuracy of `X` is governed by the conditioning of `U1` (of the
//! balanced, scaled problem), returned as `rcond = 1/(‖U1‖₁‖U1⁻¹‖₁)` (SB02MD's RCOND), and by
//! the separation of the spectrum from the boundary. Balancing matters for badly scaled
//! states: on the reference DARE in coordinates scaled by `diag(1e3, 1, 1e-2, 1e2)` it raises
//! rcond from 7e-8 to 4e-2 and lowers the residual from 5e-7 to 5e-16. The returned relative residual is
//! `‖Res‖_F / (‖Q‖_F + ‖AᵀX‖_F + ‖XA‖_F + ‖(XB + S)K‖_F)` for the CARE and
//! `‖Res‖_F / (‖Q‖_F + ‖AᵀXA‖_F + ‖X‖_F + ‖(AᵀXB + S)K‖_F)` for the DARE: the residual
//! relative to the sizes of the terms that make it up, so it is ~ε for a backward-stable
//! solution whatever the scaling of the data. The DARE routes lose accuracy with the
//! condition of the matrix they invert (`Â` or `M + L`), which the choice by rcond and the
//! Newton refinement mitigate. The boundary test of a general Hamiltonian costs one complex
//! 2n × 2n SVD per eigenvalue within `10√ε‖H‖` of the axis (none when the spectrum is off
//! it).

use crate::linalg::eigcond::eigenvalue_condition;
use crate::linalg::schur::{ordered_schur, schur_eigenvalues, Region, SchurError};
use crate::linalg::{Mat, EPS};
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

/// The error bound of a computed Hamiltonian eigenvalue is capped at `CAP_SQRT_EPS·√ε·‖H‖`
/// (see [`hamiltonian_stabilizing_solution`]): the first-order bound `2n·ε·κ(λ)·‖H‖` holds
/// only while it is below the distance to the next eigenvalue, and a (nearly) defective
/// pair, κ → ∞, is computed to about `√ε‖H‖`.
const CAP_SQRT_EPS: f64 = 10.0;

/// √ε = 2⁻²⁶.
const SQRT_EPS: f64 = 1.0 / 67_108_864.0;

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

impl From<RiccatiError> for crate::Error {
    fn from(e: RiccatiError) -> Self {
        match e {
            RiccatiError::DimensionMismatch { .. }
            | RiccatiError::NonFinite { .. }
            | RiccatiError::NotSymmetric { .. }
            | RiccatiError::NotHamiltonian { .. }
            | RiccatiError::SingularR { .. } => crate::Error::input(e.to_string()),
            _ => crate::Error::Numerical(e.to_string()),
        }
    }
}

fn check_dims(name: &'static str, m: &Mat, rows: usize, cols: usize) -> Result<(), RiccatiError> {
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
fn check_symmetric(name: &'static str, m: &Mat) -> Result<Mat, RiccatiError> {
    let departure = (m - m.transpose()).norm() / m.norm().max(f64::MIN_POSITIVE);
    if departure > 1e-10 {
        return Err(RiccatiError::NotSymmetric { name, departure });
    }
    Ok(symmetrise(m))
}

fn symmetrise(m: &Mat) -> Mat {
    (m + m.transpose()) * 0.5
}

/// LU factors and reciprocal 1-norm condition number `1/(‖M‖₁‖M⁻¹‖₁)` (0 if singular).
fn lu_rcond(m: &Mat) -> (nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>, f64) {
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
struct Reduced {
    a_hat: Mat,
    g: Mat,
    q_hat: Mat,
}

/// Validates the data and removes the cross term.
fn reduce(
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
    fn balanced(&self, d: &[f64]) -> Reduced {
        Reduced {
            a_hat: Mat::from_fn(d.len(), d.len(), |i, j| self.a_hat[(i, j)] * d[j] / d[i]),
            g: Mat::from_fn(d.len(), d.len(), |i, j| self.g[(i, j)] / (d[i] * d[j])),
            q_hat: Mat::from_fn(d.len(), d.len(), |i, j| self.q_hat[(i, j)] * d[i] * d[j]),
        }
    }
}

/// `X = D⁻¹ X' D⁻¹` for the solution `X'` in balanced coordinates.
fn unbalance(x: Mat, d: &[f64]) -> Mat {
    Mat::from_fn(d.len(), d.len(), |i, j| x[(i, j)] / (d[i] * d[j]))
}

/// Structure-preserving diagonal balancing of the Hamiltonian `[Â G; Q̂ −Âᵀ]`: the similarity
/// `diag(D, D⁻¹)` is a change of state coordinates `x = D x'`, so it keeps the Hamiltonian
/// (and, for the DARE, the symplectic) structure and `X = D⁻¹ X' D⁻¹` exactly. `D` is chosen
/// as in LAPACK DGEBAL (radix 2, no permutations, stop when a sweep improves the row/column
/// 1-norm sums by less than 5 %), balancing column i of `[Â; Q̂]` against row i of `[Â G]`
/// (cf. P. Benner, "Symplectic balancing of Hamiltonian matrices", SIAM J. Sci. Comput. 22(5),
/// 2001, 1885–1904).
fn balancing(a: &Mat, g: &Mat, q: &Mat) -> Vec<f64> {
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

/// SB02MD's scaling factor `σ = sqrt(‖Q̂‖_F/‖G‖_F)` (1 if either vanishes).
fn scaling(q_hat: &Mat, g: &Mat) -> f64 {
    let (nq, ng) = (q_hat.norm(), g.norm());
    if nq > 0.0 && ng > 0.0 {
        (nq / ng).sqrt()
    } else {
        1.0
    }
}

/// What step 3–4 of the method found: `Y = U2 U1⁻¹` (of the scaled problem), `rcond(U1)`, the
/// distance of the spectrum from the boundary and the selected eigenvalues.
struct Subspace {
    y: Mat,
    rcond_u1: f64,
    distance: f64,
}

/// Ordered Schur form of the 2n × 2n matrix `m`, boundary test, and `Y = U2 U1⁻¹`. With
/// `conditioned`, an eigenvalue also counts as on the boundary when it lies within its own
/// error bound of it ([`within_own_error_bound`]).
fn stable_graph(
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
    let eigs = schur_eigenvalues(&schur.t);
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
fn within_own_error_bound(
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
fn check_stabilizing(poles: &[Complex<f64>], region: Region) -> Result<(), RiccatiError> {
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

/// Solves the continuous-time algebraic Riccati equation by the Schur method (cf. SB02MD
/// with DICO = 'C', SCAL = 'G', SORT = 'S'; the cross term as in SB02OD).
///
/// **Purpose**: `AᵀX + XA − (XB + S) R⁻¹ (BᵀX + Sᵀ) + Q = 0` with `A` n × n, `B` n × m,
/// `Q = Qᵀ` n × n, `R = Rᵀ` m × m nonsingular, `S` n × m (`None` for zero); returns the
/// stabilizing `X = Xᵀ`, `K = R⁻¹(BᵀX + Sᵀ)`, the poles of `A − BK`, the relative residual and
/// `rcond(U1)`.
///
/// **Method**, **References**, **Numerical aspects**: see the module documentation
/// (Hamiltonian `[Â −G; −Q̂ −Âᵀ]`, scaling, ordered Schur, `X = U2 U1⁻¹`).
///
/// # Errors
/// [`RiccatiError::DimensionMismatch`], [`RiccatiError::NonFinite`],
/// [`RiccatiError::NotSymmetric`] (Q or R), [`RiccatiError::SingularR`] for bad data;
/// [`RiccatiError::EigenvaluesOnBoundary`] (with the distance found),
/// [`RiccatiError::StableSubspaceDimension`], [`RiccatiError::SingularU1`] (with rcond),
/// [`RiccatiError::NotStabilizing`] when no stabilizing solution exists.
pub fn care_schur(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
) -> Result<RiccatiSolution, RiccatiError> {
    care_schur_steps(a, b, q, r, s, NEWTON_STEPS)
}

/// [`care_schur`] with at most `newton_steps` refinement steps (0: the plain Schur method).
fn care_schur_steps(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
    newton_steps: usize,
) -> Result<RiccatiSolution, RiccatiError> {
    let (red, q, r, s) = reduce(a, b, q, r, s)?;
    let n = a.nrows();
    let d = balancing(&red.a_hat, &red.g, &red.q_hat);
    let red = red.balanced(&d);
    let sigma = scaling(&red.q_hat, &red.g);
    let mut h = Mat::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&red.a_hat);
    h.view_mut((0, n), (n, n)).copy_from(&(&red.g * -sigma));
    h.view_mut((n, 0), (n, n)).copy_from(&(&red.q_hat * (-1.0 / sigma)));
    h.view_mut((n, n), (n, n)).copy_from(&(-red.a_hat.transpose()));
    let sub = stable_graph(&h, Region::OpenLeftHalfPlane, BOUNDARY_TOL, false)?;
    let lu_r = r.clone().lu();
    let eval = |x: Mat| -> Option<Evaluated> {
        // K = R⁻¹ (BᵀX + Sᵀ); residual AᵀX + XA − (XB + S)K + Q.
        let mut btx_st = b.transpose() * &x;
        if let Some(s) = &s {
            btx_st += s.transpose();
        }
        let gain = lu_r.solve(&btx_st)?;
        let atx = a.transpose() * &x;
        let xa = &x * a;
        let quad = btx_st.transpose() * &gain;
        let res = symmetrise(&(&atx + &xa - &quad + &q));
        let denom = q.norm() + atx.norm() + xa.norm() + quad.norm();
        let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
        let acl = a - b * &gain;
        Some(Evaluated { x, gain, acl, res, residual_rel })
    };
    let first =
        eval(unbalance(&sub.y * sigma, &d)).ok_or(RiccatiError::SingularR { rcond: 0.0 })?;
    // Newton (Kleinman) step: A_cᵀ Δ + Δ A_c + Res(X) = 0.
    let best = newton_refine(first, &eval, newton_steps, |acl, res| {
        crate::linalg::lyapunov::lyap_continuous(&acl.transpose(), res).ok()
    });
    finish(best, sub.rcond_u1, Region::OpenLeftHalfPlane)
}

/// `X` with its gain, closed-loop matrix and residual.
struct Evaluated {
    x: Mat,
    gain: Mat,
    acl: Mat,
    res: Mat,
    residual_rel: f64,
}

/// Maximum number of Newton refinement steps.
const NEWTON_STEPS: usize = 2;

/// Residuals at or below this need no refinement (100·ε).
const REFINE_BELOW: f64 = 100.0 * EPS;

/// At most `max_steps` Newton steps `X ← X + Δ` (cf. SLICOT SG02CD; Kleinman 1968, Hewer 1971),
/// `Δ` from the Lyapunov/Stein equation `step(A_c, Res)`; a step is kept only if it lowers
/// the relative residual.
fn newton_refine(
    mut best: Evaluated,
    eval: &dyn Fn(Mat) -> Option<Evaluated>,
    max_steps: usize,
    step: impl Fn(&Mat, &Mat) -> Option<Mat>,
) -> Evaluated {
    for _ in 0..max_steps {
        if best.residual_rel <= REFINE_BELOW {
            break;
        }
        let Some(delta) = step(&best.acl, &best.res) else { break };
        let Some(next) = eval(symmetrise(&(&best.x + delta))) else { break };
        if next.residual_rel.is_finite() && next.residual_rel < best.residual_rel {
            best = next;
        } else {
            break;
        }
    }
    best
}

/// Closed-loop poles, stabilizing check and the result.
fn finish(e: Evaluated, rcond: f64, region: Region) -> Result<RiccatiSolution, RiccatiError> {
    let closed_loop_poles = crate::linalg::schur::eigenvalues(&e.acl)?;
    check_stabilizing(&closed_loop_poles, region)?;
    Ok(RiccatiSolution {
        x: e.x,
        gain: e.gain,
        closed_loop_poles,
        residual_rel: e.residual_rel,
        rcond,
    })
}

/// Solves the discrete-time algebraic Riccati equation by the Schur method on the symplectic
/// matrix (cf. SB02MD with DICO = 'D', SCAL = 'G', SORT = 'S'; the cross term as in SB02OD).
///
/// **Purpose**: `AᵀXA − X − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q = 0` with dimensions as in
/// [`care_schur`] (`R` nonsingular, `R + BᵀXB` nonsingular); returns the stabilizing
/// `X = Xᵀ`, `K = (R + BᵀXB)⁻¹(BᵀXA + Sᵀ)`, the poles of `A − BK`, the relative residual and
/// `rcond(U1)`.
///
/// **Method**: the symplectic matrix `Z = [Â + G Â⁻ᵀ Q̂  −G Â⁻ᵀ; −Â⁻ᵀ Q̂  Â⁻ᵀ]` (SB02MD's
/// form, needs `Â` invertible) or the Cayley transform `(M + L)⁻¹(M − L)` of the symplectic
/// pencil (needs no pencil eigenvalue at −1), whichever inverse is better conditioned;
/// scaled; ordered real Schur form with the n stable eigenvalues first, `X = U2 U1⁻¹`;
/// Newton (Hewer) refinement.
///
/// **Numerical aspects**: as [`care_schur`]; in addition the accuracy degrades with the
/// condition of the inverted matrix (`Â` or `M + L`).
///
/// # Errors
/// As [`care_schur`] (with the unit circle as the boundary), plus
/// [`RiccatiError::SingularA`] when both `Â` and `M + L` are singular to working precision.
pub fn dare_schur(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
) -> Result<RiccatiSolution, RiccatiError> {
    dare_schur_steps(a, b, q, r, s, NEWTON_STEPS, DareRoute::Auto)
}

/// Which matrix carries the stable subspace in the DARE (see [`dare_schur`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DareRoute {
    /// The better conditioned of the two.
    Auto,
    /// SB02MD's symplectic matrix (needs `Â` invertible).
    #[cfg(test)]
    Symplectic,
    /// The Cayley transform of the symplectic pencil (needs `M + L` invertible).
    #[cfg(test)]
    Cayley,
}

/// [`dare_schur`] with at most `newton_steps` refinement steps (0: the plain Schur method)
/// and a choice of route.
fn dare_schur_steps(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
    newton_steps: usize,
    route: DareRoute,
) -> Result<RiccatiSolution, RiccatiError> {
    let (red, q, r, s) = reduce(a, b, q, r, s)?;
    let n = a.nrows();
    let d = balancing(&red.a_hat, &red.g, &red.q_hat);
    let red = red.balanced(&d);
    let sigma = scaling(&red.q_hat, &red.g);
    let g = &red.g * sigma;
    let q_hat = &red.q_hat * (1.0 / sigma);
    let (lu_at, rcond_a) = lu_rcond(&red.a_hat.transpose());
    // The symplectic pencil (M, L) = ([Â 0; −Q̂ I], [I G; 0 Âᵀ]) and its Cayley transform
    // C = (M + L)⁻¹(M − L), usable when M + L is invertible (no pencil eigenvalue at −1).
    let mut m_pl = Mat::zeros(2 * n, 2 * n);
    let mut m_mi = Mat::zeros(2 * n, 2 * n);
    let id = Mat::identity(n, n);
    m_pl.view_mut((0, 0), (n, n)).copy_from(&(&red.a_hat + &id));
    m_pl.view_mut((0, n), (n, n)).copy_from(&g);
    m_pl.view_mut((n, 0), (n, n)).copy_from(&(-&q_hat));
    m_pl.view_mut((n, n), (n, n)).copy_from(&(&id + red.a_hat.transpose()));
    m_mi.view_mut((0, 0), (n, n)).copy_from(&(&red.a_hat - &id));
    m_mi.view_mut((0, n), (n, n)).copy_from(&(-&g));
    m_mi.view_mut((n, 0), (n, n)).copy_from(&(-&q_hat));
    m_mi.view_mut((n, n), (n, n)).copy_from(&(&id - red.a_hat.transpose()));
    let (lu_pl, rcond_pl) = lu_rcond(&m_pl);
    let symplectic = match route {
        DareRoute::Auto => rcond_a >= rcond_pl,
        #[cfg(test)]
        DareRoute::Symplectic => true,
        #[cfg(test)]
        DareRoute::Cayley => false,
    };
    let sub = if n == 0 || symplectic {
        if n > 0 && rcond_a < EPS {
            return Err(RiccatiError::SingularA { rcond: rcond_a.max(rcond_pl) });
        }
        // SB02MD's symplectic matrix Z = [Â + G Â⁻ᵀ Q̂  −G Â⁻ᵀ; −Â⁻ᵀ Q̂  Â⁻ᵀ].
        let a_it = lu_at.try_inverse().ok_or(RiccatiError::SingularA { rcond: rcond_a })?;
        let a_it_q = &a_it * &q_hat;
        let mut z = Mat::zeros(2 * n, 2 * n);
        z.view_mut((0, 0), (n, n)).copy_from(&(&red.a_hat + &g * &a_it_q));
        z.view_mut((0, n), (n, n)).copy_from(&(-(&g * &a_it)));
        z.view_mut((n, 0), (n, n)).copy_from(&(-&a_it_q));
        z.view_mut((n, n), (n, n)).copy_from(&a_it);
        stable_graph(&z, Region::InsideUnitDisk, BOUNDARY_TOL, false)?
    } else {
        if rcond_pl < EPS {
            return Err(RiccatiError::SingularA { rcond: rcond_a.max(rcond_pl) });
        }
        // |λ| < 1 ⇔ Re((λ − 1)/(λ + 1)) < 0: the same invariant subspace [I; X].
        let c = lu_pl.solve(&m_mi).ok_or(RiccatiError::SingularA { rcond: rcond_pl })?;
        stable_graph(&c, Region::OpenLeftHalfPlane, BOUNDARY_TOL, false).map_err(|e| match e {
            RiccatiError::EigenvaluesOnBoundary { distance, threshold, condition, .. } => {
                RiccatiError::EigenvaluesOnBoundary {
                    distance,
                    threshold,
                    condition,
                    matrix: "Cayley-transformed symplectic pencil",
                    boundary: "imaginary axis (the unit circle before the transform)",
                }
            }
            other => other,
        })?
    };
    let eval = |x: Mat| -> Option<Evaluated> {
        // K = (R + BᵀXB)⁻¹ (BᵀXA + Sᵀ); residual AᵀXA − X − (AᵀXB + S)K + Q.
        let btx = b.transpose() * &x;
        let mut btxa_st = &btx * a;
        if let Some(s) = &s {
            btxa_st += s.transpose();
        }
        let r_btxb = symmetrise(&(&r + &btx * b));
        let (lu_rb, rcond_rb) = lu_rcond(&r_btxb);
        if rcond_rb < EPS {
            return None;
        }
        let gain = lu_rb.solve(&btxa_st)?;
        let atxa = a.transpose() * &x * a;
        let quad = btxa_st.transpose() * &gain;
        let res = symmetrise(&(&atxa - &x - &quad + &q));
        let denom = q.norm() + atxa.norm() + x.norm() + quad.norm();
        let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
        let acl = a - b * &gain;
        Some(Evaluated { x, gain, acl, res, residual_rel })
    };
    let first =
        eval(unbalance(&sub.y * sigma, &d)).ok_or(RiccatiError::SingularR { rcond: 0.0 })?;
    // Newton (Hewer) step: A_cᵀ Δ A_c − Δ + Res(X) = 0.
    let best = newton_refine(first, &eval, newton_steps, |acl, res| {
        crate::linalg::lyapunov::lyap_discrete(&acl.transpose(), res).ok()
    });
    finish(best, sub.rcond_u1, Region::InsideUnitDisk)
}

/// The stabilizing solution `X = Ric(H)` of a general Hamiltonian matrix (cf. SB02MD's
/// Schur step; Zhou–Doyle–Glover §13.1), for indefinite weights as in H∞ synthesis.
///
/// **Purpose**: `H = [A −G; −Q −Aᵀ]` (2n × 2n, `G`, `Q` symmetric, possibly indefinite, e.g.
/// `G = B R⁻¹ Bᵀ` with `R = diag(−γ²I, I)`); find `X = Xᵀ` with `AᵀX + XA − XGX + Q = 0` and
/// `A − GX` Hurwitz, i.e. `H ∈ dom(Ric)`.
///
/// **Method**: the structure-preserving balancing and SB02MD's scaling
/// `σ = sqrt(‖Q‖_F/‖G‖_F)` of the module documentation, ordered real Schur form with the
/// open-left-half-plane eigenvalues first, `X = σ·U2 U1⁻¹` symmetrised, then the Newton
/// refinement of the module documentation with `A_c = A − GX`.
///
/// **Numerical aspects**: ~25·(2n)³ flops. The boundary test is relative, and it takes
/// each eigenvalue's own accuracy into account: an eigenvalue λ of `H_σ` (the balanced and
/// scaled Hamiltonian, similar to `H`) is reported as on the axis when
/// `|Re λ| ≤ BOUNDARY_TOL·max(1, ‖H_σ‖_F)` (`BOUNDARY_TOL = 1e-10`) or when
/// `|Re λ| ≤ min(2n·ε·κ(λ), 10·√ε)·‖H_σ‖_F`, κ(λ) its condition number
/// ([`crate::linalg::eigcond`]): the first-order error bound of a backward-stable
/// eigenvalue (Stewart & Sun 1990, IV.2; LAPACK's EERRBD with p(2n) = 2n), capped at the
/// error of a nearly defective pair. An eigenvalue on the axis is computed off it by up to
/// that bound, and a Hamiltonian's imaginary eigenvalues can be ill-conditioned: on an H∞
/// Hamiltonian of a lightly damped 19-state plant (`tests/fixtures/gp_belts08.json`) the
/// pair ±j·0.0542 on the axis has κ ≈ 5e8 and was computed at |Re λ| ≈ 6e-9·‖H_σ‖, 60
/// times `BOUNDARY_TOL`, and taken for a stable pair. Only eigenvalues within the cap are
/// examined (one complex 2n × 2n SVD each), so a spectrum off the axis costs nothing more.
/// `min_abs_real_eig` returns the distance found and `rcond_u1` the conditioning of `U1`, so
/// a γ-iteration can apply its own margins.
///
/// # Errors
/// [`RiccatiError::DimensionMismatch`] (H not square of even order), [`RiccatiError::NonFinite`],
/// [`RiccatiError::NotHamiltonian`] (structure violated by more than `1e-10` relative);
/// [`RiccatiError::EigenvaluesOnBoundary`] (with κ(λ) when the eigenvalue's own error bound
/// decided), [`RiccatiError::StableSubspaceDimension`], [`RiccatiError::SingularU1`] when
/// `H ∉ dom(Ric)`.
pub fn hamiltonian_stabilizing_solution(h: &Mat) -> Result<HamiltonianSolution, RiccatiError> {
    hamiltonian_stabilizing_solution_tol(h, BOUNDARY_TOL)
}

/// [`hamiltonian_stabilizing_solution`] with the relative boundary tolerance `tol` in place of
/// [`BOUNDARY_TOL`]: an eigenvalue with `|Re λ| ≤ tol·max(1, ‖H_σ‖_F)` is reported as on the
/// axis (and so is one within its own error bound, as there). A γ-iteration near γ_opt may
/// want `tol ≈ sqrt(ε) ≈ 1e-8`, since eigenvalues that coalesce on the axis (a Jordan block)
/// are computed off it by about `sqrt(ε)‖H‖`.
///
/// # Errors
/// As [`hamiltonian_stabilizing_solution`].
pub fn hamiltonian_stabilizing_solution_tol(
    h: &Mat,
    tol: f64,
) -> Result<HamiltonianSolution, RiccatiError> {
    let n2 = h.nrows();
    let n = n2 / 2;
    if n2 % 2 != 0 || h.ncols() != n2 {
        return Err(RiccatiError::DimensionMismatch {
            name: "H",
            expected_rows: 2 * n.max(1),
            expected_cols: 2 * n.max(1),
            rows: h.nrows(),
            cols: h.ncols(),
        });
    }
    check_dims("H", h, n2, n2)?;
    let a = h.view((0, 0), (n, n)).clone_owned();
    let h12 = h.view((0, n), (n, n)).clone_owned();
    let h21 = h.view((n, 0), (n, n)).clone_owned();
    let h22 = h.view((n, n), (n, n)).clone_owned();
    let departure = ((&h22 + a.transpose()).norm()
        + (&h12 - h12.transpose()).norm()
        + (&h21 - h21.transpose()).norm())
        / h.norm().max(f64::MIN_POSITIVE);
    if departure > 1e-10 {
        return Err(RiccatiError::NotHamiltonian { departure });
    }
    let g = symmetrise(&(-&h12));
    let q = symmetrise(&(-&h21));
    let d = balancing(&a, &g, &q);
    let bal = Reduced { a_hat: a.clone(), g: g.clone(), q_hat: q.clone() }.balanced(&d);
    let sigma = scaling(&bal.q_hat, &bal.g);
    let mut hs = Mat::zeros(n2, n2);
    hs.view_mut((0, 0), (n, n)).copy_from(&bal.a_hat);
    hs.view_mut((0, n), (n, n)).copy_from(&(&bal.g * -sigma));
    hs.view_mut((n, 0), (n, n)).copy_from(&(&bal.q_hat * (-1.0 / sigma)));
    hs.view_mut((n, n), (n, n)).copy_from(&(-bal.a_hat.transpose()));
    let sub = stable_graph(&hs, Region::OpenLeftHalfPlane, tol, true)?;
    let eval = |x: Mat| -> Option<Evaluated> {
        // Residual AᵀX + XA − XGX + Q; closed loop A − GX.
        let atx = a.transpose() * &x;
        let xa = &x * &a;
        let gx = &g * &x;
        let xgx = &x * &gx;
        let res = symmetrise(&(&atx + &xa - &xgx + &q));
        let denom = q.norm() + atx.norm() + xa.norm() + xgx.norm();
        let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
        let acl = &a - gx;
        Some(Evaluated { x, gain: Mat::zeros(0, 0), acl, res, residual_rel })
    };
    let first = eval(unbalance(&sub.y * sigma, &d))
        .ok_or(RiccatiError::SingularU1 { rcond: sub.rcond_u1 })?;
    let best = newton_refine(first, &eval, NEWTON_STEPS, |acl, res| {
        crate::linalg::lyapunov::lyap_continuous(&acl.transpose(), res).ok()
    });
    Ok(HamiltonianSolution {
        x: best.x,
        min_abs_real_eig: sub.distance,
        rcond_u1: sub.rcond_u1,
        residual_rel: best.residual_rel,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::schur::tests::SplitMix64;

    fn reference(name: &str) -> serde_json::Value {
        let path =
            format!("{}/tests/fixtures/reference/f_riccati/{name}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        serde_json::from_str(&text).unwrap()
    }

    fn mat(v: &serde_json::Value) -> Mat {
        let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
        Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    }

    fn rel(a: &Mat, b: &Mat) -> f64 {
        (a - b).norm() / b.norm()
    }

    /// Largest distance from each computed pole to the nearest reference pole, relative to
    /// the largest modulus.
    fn pole_distance(poles: &[Complex<f64>], re: &[f64], im: &[f64]) -> f64 {
        assert_eq!(poles.len(), re.len());
        let scale = poles.iter().map(|l| l.norm()).fold(0.0, f64::max);
        poles
            .iter()
            .map(|l| {
                re.iter()
                    .zip(im)
                    .map(|(&r, &i)| (l - Complex::new(r, i)).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
            / scale
    }

    /// Checks against scipy 1.17.1 `solve_continuous_are` / `solve_discrete_are` (reference
    /// README; SLICOT SB02MD/SG02AD agree to 5e-15 … 1e-11 relative).
    fn check_reference(input: &str, output: &str, discrete: bool) {
        let inp = reference(input);
        let out = reference(output);
        let (a, b, q, r) = (mat(&inp["A"]), mat(&inp["B"]), mat(&inp["Q"]), mat(&inp["R"]));
        let s = inp.get("S").map(mat);
        let sol = if discrete {
            dare_schur(&a, &b, &q, &r, s.as_ref())
        } else {
            care_schur(&a, &b, &q, &r, s.as_ref())
        }
        .unwrap();
        let ex = rel(&sol.x, &mat(&out["X"]));
        let ek = rel(&sol.gain, &mat(&out["K"]));
        let re: Vec<f64> = serde_json::from_value(out["closed_loop_eigs"]["re"].clone()).unwrap();
        let im: Vec<f64> = serde_json::from_value(out["closed_loop_eigs"]["im"].clone()).unwrap();
        let ep = pole_distance(&sol.closed_loop_poles, &re, &im);
        assert!(ex <= 1e-10, "{input}: X relative error {ex:.3e}");
        assert!(ek <= 1e-10, "{input}: K relative error {ek:.3e}");
        assert!(ep <= 1e-10, "{input}: closed-loop poles relative error {ep:.3e}");
        assert!(sol.residual_rel <= 1e-12, "{input}: residual {:.3e}", sol.residual_rel);
        assert_eq!(sol.x, sol.x.transpose());
    }

    #[test]
    fn care_matches_reference() {
        check_reference("care.json", "out_care.json", false);
    }

    #[test]
    fn care_cross_term_matches_reference() {
        check_reference("care_cross.json", "out_care_cross.json", false);
    }

    #[test]
    fn dare_matches_reference() {
        check_reference("dare.json", "out_dare.json", true);
    }

    /// A random stabilizable/detectable problem: `A = M/sqrt(n/3) − shift·I` with `M` uniform
    /// in [−1, 1] (circular law: spectrum ≈ the disk of radius 1 about −shift, about a third
    /// of the modes unstable for shift = 0.3), B (n × m) and C (n/2 × n) generic, so
    /// controllable and observable with probability 1; Q = CᵀC, R = DᵀD + I, S = CᵀD or 0
    /// (then [Q S; Sᵀ R] ≥ 0).
    fn random_problem(
        rng: &mut SplitMix64,
        n: usize,
        m: usize,
        shift: f64,
        cross: bool,
    ) -> [Mat; 5] {
        let a = rng.matrix(n, n) / (n as f64 / 3.0).sqrt() - Mat::identity(n, n) * shift;
        let b = rng.matrix(n, m);
        let c = rng.matrix(n.div_ceil(2), n);
        let d = rng.matrix(n.div_ceil(2), m);
        let q = c.transpose() * &c;
        let r = d.transpose() * &d + Mat::identity(m, m);
        let s = if cross { c.transpose() * &d } else { Mat::zeros(n, m) };
        [a, b, q, r, s]
    }

    /// Sizes (n, m, cross term) of the random cases: m ≈ n/4 inputs, and two with few inputs
    /// (ill-conditioned: small rcond(U1), large ‖X‖), where the Newton step matters.
    const RANDOM_CASES: [(usize, usize, bool); 8] = [
        (1, 1, false),
        (3, 1, true),
        (10, 3, true),
        (30, 8, false),
        (60, 15, true),
        (100, 25, true),
        (60, 3, false),
        (100, 5, true),
    ];

    #[test]
    fn random_care_residuals() {
        let mut rng = SplitMix64(21);
        for &(n, m, cross) in &RANDOM_CASES {
            let [a, b, q, r, s] = random_problem(&mut rng, n, m, 0.3, cross);
            let sol = care_schur(&a, &b, &q, &r, Some(&s)).unwrap();
            assert!(sol.residual_rel <= 1e-11, "CARE n={n}: residual {:.3e}", sol.residual_rel);
            assert!(sol.closed_loop_poles.iter().all(|l| l.re < 0.0));
            assert!(sol.rcond > 0.0 && sol.rcond <= 1.0);
            assert_eq!(sol.x, sol.x.transpose());
        }
    }

    #[test]
    fn random_dare_residuals() {
        let mut rng = SplitMix64(22);
        for &(n, m, cross) in &RANDOM_CASES {
            // Spectrum ≈ disk of radius 1.2 about 0: some modes outside the unit circle.
            let [a, b, q, r, s] = random_problem(&mut rng, n, m, 0.0, cross);
            let a = a * 1.2;
            let sol = dare_schur(&a, &b, &q, &r, Some(&s)).unwrap();
            assert!(sol.residual_rel <= 1e-11, "DARE n={n}: residual {:.3e}", sol.residual_rel);
            assert!(sol.closed_loop_poles.iter().all(|l| l.norm() < 1.0));
            assert_eq!(sol.x, sol.x.transpose());
        }
    }

    /// Both DARE routes (symplectic matrix and Cayley-transformed pencil) reproduce the
    /// scipy reference of `dare.json` to 1e-10, with and without Newton refinement.
    #[test]
    fn dare_routes_agree_on_reference() {
        let inp = reference("dare.json");
        let xref = mat(&reference("out_dare.json")["X"]);
        let (a, b, q, r) = (mat(&inp["A"]), mat(&inp["B"]), mat(&inp["Q"]), mat(&inp["R"]));
        for route in [DareRoute::Symplectic, DareRoute::Cayley] {
            for steps in [0, NEWTON_STEPS] {
                let sol = dare_schur_steps(&a, &b, &q, &r, None, steps, route).unwrap();
                let e = rel(&sol.x, &xref);
                assert!(e <= 1e-10, "{route:?}, {steps} steps: X error {e:.3e}");
                assert!(sol.residual_rel <= 1e-12, "{route:?}: residual {:.3e}", sol.residual_rel);
            }
        }
    }

    /// A discrete plant with input delays (A singular: SB02MD's symplectic matrix cannot be
    /// formed) is solved through the Cayley-transformed pencil.
    #[test]
    fn dare_with_singular_a() {
        let mut rng = SplitMix64(23);
        for &(n, m) in &[(4usize, 1usize), (20, 3), (50, 10)] {
            let [mut a, b, q, r, s] = random_problem(&mut rng, n, m, 0.0, false);
            // Two zero columns: a double eigenvalue at 0 (delay states).
            a.column_mut(0).fill(0.0);
            a.column_mut(n / 2).fill(0.0);
            let a = a * 1.2;
            let sol = dare_schur(&a, &b, &q, &r, Some(&s)).unwrap();
            assert!(sol.residual_rel <= 1e-11, "n={n}: residual {:.3e}", sol.residual_rel);
            assert!(sol.closed_loop_poles.iter().all(|l| l.norm() < 1.0));
            let e = dare_schur_steps(&a, &b, &q, &r, Some(&s), 2, DareRoute::Symplectic);
            assert!(matches!(e, Err(RiccatiError::SingularA { .. })), "{e:?}");
        }
    }

    /// Badly scaled data: the reference CARE and DARE in state coordinates `x' = T x`,
    /// `T = diag(1e3, 1, 1e-2, 1e2)`, with `Q` and `R` scaled by 1e4 (the same
    /// problem up to a factor 1e4 on X): `X' = 1e4·T⁻ᵀ X T⁻¹` must follow.
    #[test]
    fn badly_scaled_reference_problems() {
        let t = Mat::from_diagonal(&nalgebra::DVector::from_vec(vec![1e3, 1.0, 1e-2, 1e2]));
        let ti = t.clone().try_inverse().unwrap();
        for (input, output, discrete) in
            [("care.json", "out_care.json", false), ("dare.json", "out_dare.json", true)]
        {
            let inp = reference(input);
            let xref = mat(&reference(output)["X"]);
            let (a, b, q, r) = (mat(&inp["A"]), mat(&inp["B"]), mat(&inp["Q"]), mat(&inp["R"]));
            let a2 = &t * &a * &ti;
            let b2 = &t * &b;
            let q2 = ti.transpose() * &q * &ti * 1e4;
            let r2 = &r * 1e4;
            let sol = if discrete {
                dare_schur(&a2, &b2, &q2, &r2, None)
            } else {
                care_schur(&a2, &b2, &q2, &r2, None)
            }
            .unwrap();
            let back = t.transpose() * &sol.x * &t / 1e4;
            let e = rel(&back, &xref);
            println!("{input} scaled: X error {e:.2e}, residual {:.2e}", sol.residual_rel);
            assert!(sol.residual_rel <= 1e-12, "{input}: residual {:.3e}", sol.residual_rel);
            assert!(e <= 1e-10, "{input}: X error {e:.3e}");
        }
    }

    fn is_no_stabilizing_solution(e: &RiccatiError) -> bool {
        matches!(
            e,
            RiccatiError::EigenvaluesOnBoundary { .. }
                | RiccatiError::SingularU1 { .. }
                | RiccatiError::StableSubspaceDimension { .. }
                | RiccatiError::NotStabilizing { .. }
        )
    }

    #[test]
    fn undetectable_mode_on_the_axis_has_no_stabilizing_solution() {
        // Oscillator ẍ = −x + u with Q = 0: the modes ±i are unobservable, so the Hamiltonian
        // has eigenvalues on the imaginary axis.
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = Mat::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = Mat::zeros(2, 2);
        let r = Mat::identity(1, 1);
        let e = care_schur(&a, &b, &q, &r, None).unwrap_err();
        assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
        // An integrator with an undetectable mode at 0 and a stable mode.
        let a = Mat::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
        let b = Mat::from_row_slice(2, 1, &[1.0, 1.0]);
        let q = Mat::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let e = care_schur(&a, &b, &q, &r, None).unwrap_err();
        assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
        // Discrete: a rotation (|λ| = 1) that is not observed.
        let (c, s) = (0.6_f64, 0.8_f64);
        let a = Mat::from_row_slice(2, 2, &[c, -s, s, c]);
        let e = dare_schur(&a, &b, &Mat::zeros(2, 2), &r, None).unwrap_err();
        assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
        // The error maps to a numerical breakdown (exit 3).
        assert_eq!(crate::Error::from(e).exit_code(), 3);
    }

    #[test]
    fn unstabilizable_mode_has_no_stabilizing_solution() {
        // Mode at +1 not reachable from u.
        let a = Mat::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = Mat::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = Mat::identity(2, 2);
        let r = Mat::identity(1, 1);
        let e = care_schur(&a, &b, &q, &r, None).unwrap_err();
        assert!(is_no_stabilizing_solution(&e), "{e}");
        let a = Mat::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.5]);
        let e = dare_schur(&a, &b, &q, &r, None).unwrap_err();
        assert!(is_no_stabilizing_solution(&e), "{e}");
    }

    #[test]
    fn bad_data_is_a_typed_input_error() {
        let a = Mat::identity(2, 2);
        let b = Mat::from_row_slice(2, 1, &[1.0, 1.0]);
        let q = Mat::identity(2, 2);
        let r = Mat::identity(1, 1);
        let e = care_schur(&a, &Mat::zeros(3, 1), &q, &r, None).unwrap_err();
        assert!(matches!(e, RiccatiError::DimensionMismatch { name: "B", .. }), "{e}");
        let e = care_schur(&a, &b, &q, &Mat::identity(2, 2), None).unwrap_err();
        assert!(matches!(e, RiccatiError::DimensionMismatch { name: "R", .. }), "{e}");
        let mut qn = q.clone();
        qn[(0, 1)] = f64::NAN;
        let e = care_schur(&a, &b, &qn, &r, None).unwrap_err();
        assert!(matches!(e, RiccatiError::NonFinite { name: "Q", row: 0, col: 1, .. }), "{e}");
        let e = care_schur(&a, &b, &q, &Mat::zeros(1, 1), None).unwrap_err();
        assert!(matches!(e, RiccatiError::SingularR { .. }), "{e}");
        let qa = Mat::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]);
        let e = dare_schur(&a, &b, &qa, &r, None).unwrap_err();
        assert!(matches!(e, RiccatiError::NotSymmetric { name: "Q", .. }), "{e}");
        assert_eq!(crate::Error::from(e).exit_code(), 2);
        // Â = diag(0, −1) singular and, with G = 0 and Q = 0, M + L = diag(1, 0, 1, 0) too.
        let a_sing = Mat::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
        let e = dare_schur(&a_sing, &Mat::zeros(2, 1), &Mat::zeros(2, 2), &r, None).unwrap_err();
        assert!(matches!(e, RiccatiError::SingularA { .. }), "{e}");
        let e = hamiltonian_stabilizing_solution(&Mat::identity(3, 3)).unwrap_err();
        assert!(matches!(e, RiccatiError::DimensionMismatch { name: "H", .. }), "{e}");
        let e = hamiltonian_stabilizing_solution(&Mat::identity(4, 4)).unwrap_err();
        assert!(matches!(e, RiccatiError::NotHamiltonian { .. }), "{e}");
    }

    /// H∞-type Hamiltonian `[A, γ⁻²B1B1ᵀ − B2B2ᵀ; −C1ᵀC1, −Aᵀ]` (Zhou–Doyle–Glover §16.8):
    /// for large γ X∞ exists; for small γ the γ-iteration must see a typed error.
    fn hinf_hamiltonian(rng: &mut SplitMix64, n: usize, gamma: f64) -> Mat {
        let a = rng.matrix(n, n) * (2.0 / (n as f64).sqrt()) - Mat::identity(n, n);
        let b1 = rng.matrix(n, 2);
        let b2 = rng.matrix(n, 2);
        let c1 = rng.matrix(3, n);
        let g = &b2 * b2.transpose() - &b1 * b1.transpose() / (gamma * gamma);
        let q = c1.transpose() * &c1;
        let mut h = Mat::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&a);
        h.view_mut((0, n), (n, n)).copy_from(&(-g));
        h.view_mut((n, 0), (n, n)).copy_from(&(-q));
        h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
        h
    }

    #[test]
    fn hamiltonian_with_indefinite_weight() {
        for (seed, n) in [(31u64, 6usize), (32, 40)] {
            let h = hinf_hamiltonian(&mut SplitMix64(seed), n, 100.0);
            let sol = hamiltonian_stabilizing_solution(&h).unwrap();
            assert!(sol.residual_rel <= 1e-11, "n={n}: residual {:.3e}", sol.residual_rel);
            assert!(sol.min_abs_real_eig > 0.0 && sol.rcond_u1 > 0.0);
            // A − GX is Hurwitz.
            let a = h.view((0, 0), (n, n)).clone_owned();
            let g = -h.view((0, n), (n, n)).clone_owned();
            let poles = crate::linalg::schur::eigenvalues(&(a - g * &sol.x)).unwrap();
            assert!(poles.iter().all(|l| l.re < 0.0));
        }
        // γ far below the optimum: no stabilizing solution, a typed error.
        let h = hinf_hamiltonian(&mut SplitMix64(31), 6, 1e-3);
        let e = hamiltonian_stabilizing_solution(&h).unwrap_err();
        assert!(is_no_stabilizing_solution(&e), "{e}");
    }

    /// `H = [−1, 1 − δ²; −1, 1]` (A = −1, G = −(1 − δ²) indefinite, Q = 1) has eigenvalues
    /// ±δ and `X = 1/(1 + δ)` (the root of `−2X + (1 − δ²)X² + 1 = 0` with `A − GX = −δ`).
    /// An eigenvalue off the axis by less than its own error bound counts as on it: with
    /// `A = [−a 1; 0 −a−s]`, `G = Q = 0`, `H = diag(A, −Aᵀ)` has the eigenvalues −a, −a − s
    /// and their mirror images, each of condition κ = √(1 + 1/s²) ≈ 1/s (the eigenvectors of
    /// the triangular pair are e1 and (1, −s)/√(1 + s²); Stewart & Sun IV.2). With s = 1e-7,
    /// κ ≈ 1e7 and the first-order bound 2n·ε·κ·‖H‖_F ≈ 1.3e-8 (n = 2, ‖H‖_F ≈ √2): a = 5e-9,
    /// fifty times `BOUNDARY_TOL·‖H‖`, is within it (a backward error of ε‖H‖ can put that
    /// eigenvalue on the axis), a = 1e-6 is not, and X = 0 is the stabilizing solution.
    #[test]
    fn ill_conditioned_eigenvalue_within_its_error_bound_is_on_the_axis() {
        let h = |a: f64, s: f64| {
            let mut h = Mat::zeros(4, 4);
            h[(0, 0)] = -a;
            h[(0, 1)] = 1.0;
            h[(1, 1)] = -a - s;
            h[(2, 2)] = a;
            h[(3, 2)] = -1.0;
            h[(3, 3)] = a + s;
            h
        };
        let s: f64 = 1e-7;
        let kappa = (1.0 + 1.0 / (s * s)).sqrt();
        match hamiltonian_stabilizing_solution(&h(5e-9, s)).unwrap_err() {
            RiccatiError::EigenvaluesOnBoundary { distance, threshold, condition, .. } => {
                let k = condition.expect("decided by the eigenvalue's own error bound");
                assert!((k - kappa).abs() <= 1e-6 * kappa, "κ = {k:.6e}, want {kappa:.6e}");
                assert!((distance - 5e-9).abs() <= 1e-15, "{distance}");
                let want = 4.0 * EPS * kappa * h(5e-9, s).norm();
                assert!((threshold - want).abs() <= 1e-6 * want, "{threshold} vs {want}");
                assert!(
                    distance > 10.0 * BOUNDARY_TOL * 2f64.sqrt(),
                    "the fixed test alone passes it"
                );
            }
            other => panic!("{other}"),
        }
        let sol = hamiltonian_stabilizing_solution(&h(1e-6, s)).unwrap();
        assert!(sol.x.norm() <= 1e-12, "{}", sol.x);
        assert!((sol.min_abs_real_eig - 1e-6).abs() <= 1e-15);
        // A well-conditioned eigenvalue as close (s = 1: κ ≈ √2) is off the axis.
        let sol = hamiltonian_stabilizing_solution(&h(5e-9, 1.0)).unwrap();
        assert!(sol.x.norm() <= 1e-12, "{}", sol.x);
    }

    #[test]
    fn hamiltonian_near_and_on_the_axis() {
        let h = |delta: f64| Mat::from_row_slice(2, 2, &[-1.0, 1.0 - delta * delta, -1.0, 1.0]);
        let delta = 1e-4;
        let sol = hamiltonian_stabilizing_solution(&h(delta)).unwrap();
        // Eigenvalues ±δ of a nearly defective matrix: computed to ~ε/δ relative.
        assert!((sol.min_abs_real_eig - delta).abs() <= 1e-10, "{}", sol.min_abs_real_eig);
        let e = (sol.x[(0, 0)] - 1.0 / (1.0 + delta)).abs();
        assert!(e <= 1e-10, "X error {e:.3e}");
        // δ = 0: a Jordan block on the axis.
        let e = hamiltonian_stabilizing_solution(&h(0.0)).unwrap_err();
        assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
        // δ = 1e-6 with a tolerance of 1e-5: reported as on the boundary, with the distance.
        match hamiltonian_stabilizing_solution_tol(&h(1e-6), 1e-5).unwrap_err() {
            RiccatiError::EigenvaluesOnBoundary { distance, threshold, .. } => {
                assert!((distance - 1e-6).abs() <= 1e-8 && threshold >= 1e-5, "{distance}");
            }
            other => panic!("{other}"),
        }
    }

    /// Run by hand (numbers for the report):
    /// `cargo test --lib linalg::riccati::tests::measure -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn measure() {
        for (input, output, discrete) in [
            ("care.json", "out_care.json", false),
            ("care_cross.json", "out_care_cross.json", false),
            ("dare.json", "out_dare.json", true),
        ] {
            let inp = reference(input);
            let out = reference(output);
            let (a, b, q, r) = (mat(&inp["A"]), mat(&inp["B"]), mat(&inp["Q"]), mat(&inp["R"]));
            let s = inp.get("S").map(mat);
            let re: Vec<f64> =
                serde_json::from_value(out["closed_loop_eigs"]["re"].clone()).unwrap();
            let im: Vec<f64> =
                serde_json::from_value(out["closed_loop_eigs"]["im"].clone()).unwrap();
            for steps in [0, NEWTON_STEPS] {
                let sol = if discrete {
                    dare_schur_steps(&a, &b, &q, &r, s.as_ref(), steps, DareRoute::Auto)
                } else {
                    care_schur_steps(&a, &b, &q, &r, s.as_ref(), steps)
                }
                .unwrap();
                println!(
                    "{input} steps<={steps}: X rel {:.2e}, K rel {:.2e}, poles rel {:.2e}, residual {:.2e}, rcond {:.2e}",
                    rel(&sol.x, &mat(&out["X"])),
                    rel(&sol.gain, &mat(&out["K"])),
                    pole_distance(&sol.closed_loop_poles, &re, &im),
                    sol.residual_rel,
                    sol.rcond
                );
            }
        }
        let mut rng_c = SplitMix64(21);
        let mut rng_d = SplitMix64(22);
        for &(n, m, cross) in &RANDOM_CASES {
            let [a, b, q, r, s] = random_problem(&mut rng_c, n, m, 0.3, cross);
            let c0 = care_schur_steps(&a, &b, &q, &r, Some(&s), 0).unwrap();
            let c2 = care_schur(&a, &b, &q, &r, Some(&s)).unwrap();
            let [a, b, q, r, s] = random_problem(&mut rng_d, n, m, 0.0, cross);
            let a = a * 1.2;
            let d0 = dare_schur_steps(&a, &b, &q, &r, Some(&s), 0, DareRoute::Auto).unwrap();
            let d2 = dare_schur(&a, &b, &q, &r, Some(&s)).unwrap();
            println!(
                "n={n} m={m}: CARE residual {:.2e} -> {:.2e} (rcond {:.1e}, |X| {:.1e}); DARE {:.2e} -> {:.2e} (rcond {:.1e})",
                c0.residual_rel, c2.residual_rel, c2.rcond, c2.x.norm(), d0.residual_rel, d2.residual_rel, d2.rcond
            );
        }
    }

    /// Run by hand: `cargo test --lib linalg::riccati::tests::timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timing() {
        // On-CPU time of this thread (Linux schedstat, ns): meaningful on a loaded machine,
        // where wall-clock time includes waiting for a core.
        fn cpu_ns() -> Option<f64> {
            let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
            s.split_whitespace().next()?.parse().ok()
        }
        for &n in &[20usize, 100] {
            let [a, b, q, r, _] = random_problem(&mut SplitMix64(99), n, n / 4, 0.3, false);
            let reps = if n <= 20 { 200 } else { 10 };
            for discrete in [false, true] {
                let t0 = std::time::Instant::now();
                let c0 = cpu_ns();
                let mut res = 0.0;
                for _ in 0..reps {
                    res = if discrete {
                        dare_schur(&a, &b, &q, &r, None)
                    } else {
                        care_schur(&a, &b, &q, &r, None)
                    }
                    .unwrap()
                    .residual_rel;
                }
                let wall = t0.elapsed().as_secs_f64() / reps as f64 * 1e3;
                let cpu = match (c0, cpu_ns()) {
                    (Some(a), Some(b)) => (b - a) / reps as f64 * 1e-6,
                    _ => f64::NAN,
                };
                let name = if discrete { "DARE" } else { "CARE" };
                println!(
                    "{name} n = {n}: {cpu:.3} ms CPU, {wall:.3} ms wall per call (residual {res:.2e})"
                );
            }
        }
    }
}
