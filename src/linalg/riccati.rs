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
//! 1. form the Hamiltonian `H = [Â −G; −Q̂ −Âᵀ]` (CARE), or the symplectic matrix
//!    `Z = [Â + G Â⁻ᵀ Q̂  −G Â⁻ᵀ; −Â⁻ᵀ Q̂  Â⁻ᵀ]` (DARE; requires `Â` nonsingular: this is
//!    SB02MD's DICO = 'D' route, exactly equivalent to the symplectic pencil
//!    `([Â 0; −Q̂ I], [I G; 0 Âᵀ])` when `Â` is invertible);
//! 2. scale `G ← σG`, `Q̂ ← Q̂/σ` with `σ = sqrt(‖Q̂‖_F / ‖G‖_F)` (SB02MD's SCAL = 'G'; a
//!    similarity `diag(I, I/σ)·H·diag(I, σI)`, so the spectrum is unchanged and `X = σ·Y`);
//! 3. ordered real Schur form `H = U T Uᵀ` with the n eigenvalues in the open left half plane
//!    (or inside the unit disk) first ([`crate::linalg::schur::ordered_schur`]);
//! 4. with `[U1; U2]` the first n columns, `X = U2 U1⁻¹` (solved by LU with partial pivoting)
//!    and symmetrised `X ← (X + Xᵀ)/2`.
//!
//! # References
//! A. J. Laub, "A Schur method for solving algebraic Riccati equations", *IEEE Trans. Autom.
//! Control* AC-24(6), 1979, 913–921; V. Sima, *Algorithms for Linear-Quadratic Optimization*,
//! Marcel Dekker 1996, ch. 3; SLICOT Library documentation of SB02MD (release 5.0, 2004);
//! K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, Prentice Hall 1996, §13.1
//! (Hamiltonian, `Ric(H)`).
//!
//! # Numerical aspects
//! Cost about `25·(2n)³` flops for the Schur form plus `O(n³)` for the rest. The Schur step is
//! backward stable; the accuracy of `X` is governed by the conditioning of `U1`, returned as
//! `rcond = 1/(‖U1‖₁‖U1⁻¹‖₁)` (SB02MD's RCOND), and by the separation of the spectrum from
//! the boundary. The returned relative residual is
//! `‖Res‖_F / (‖Q‖_F + ‖AᵀX‖_F + ‖XA‖_F + ‖(XB + S)K‖_F)` for the CARE and
//! `‖Res‖_F / (‖Q‖_F + ‖AᵀXA‖_F + ‖X‖_F + ‖(AᵀXB + S)K‖_F)` for the DARE: the residual
//! relative to the sizes of the terms that make it up, so it is ~ε for a backward-stable
//! solution whatever the scaling of the data. The DARE route through `Â⁻¹` loses accuracy
//! when `Â` is ill-conditioned (its rcond is checked against `ε`).

use crate::linalg::schur::{ordered_schur, schur_eigenvalues, Region, SchurError};
use crate::linalg::{Mat, EPS};
use nalgebra::Complex;

/// Relative tolerance of the boundary test: an eigenvalue `λ` of the (scaled) Hamiltonian or
/// symplectic matrix `M` counts as on the boundary when `|Re λ|` (or `||λ| − 1|`) is at most
/// `BOUNDARY_TOL · max(1, ‖M‖_F)`. Simple eigenvalues are computed to about `ε‖M‖`; a double
/// eigenvalue on the axis (an unobservable or uncontrollable boundary mode) splits by about
/// `sqrt(ε)‖M‖` and is then caught by the count, the `U1` test or the residual check.
pub const BOUNDARY_TOL: f64 = 1e-10;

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
    /// DARE: `Â = A − B R⁻¹ Sᵀ` is singular, so the symplectic matrix cannot be formed.
    #[error(
        "discrete Riccati equation: A − B R⁻¹ Sᵀ is singular to working precision \
         (rcond = {rcond:.3e}); the symplectic-matrix method needs it invertible"
    )]
    SingularA {
        /// Reciprocal 1-norm condition number of `Â`.
        rcond: f64,
    },
    /// An eigenvalue lies on (or numerically on) the imaginary axis / unit circle: no
    /// stabilizing solution (an uncontrollable or unobservable mode on the boundary).
    #[error(
        "no stabilizing solution: an eigenvalue of the {matrix} lies {distance:.3e} from the \
         {boundary} (threshold {threshold:.3e}); a mode on the boundary is uncontrollable or \
         unobservable"
    )]
    EigenvaluesOnBoundary {
        /// `min |Re λ|` or `min ||λ| − 1|`.
        distance: f64,
        /// The threshold `BOUNDARY_TOL·max(1, ‖M‖_F)` it was compared with.
        threshold: f64,
        /// `"Hamiltonian matrix"` or `"symplectic matrix"`.
        matrix: &'static str,
        /// `"imaginary axis"` or `"unit circle"`.
        boundary: &'static str,
    },
    /// The stable invariant subspace does not have dimension n.
    #[error("no stabilizing solution: {found} stable eigenvalues found, {expected} needed")]
    StableSubspaceDimension {
        /// Number of stable eigenvalues found.
        found: usize,
        /// n.
        expected: usize,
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

/// Ordered Schur form of the 2n × 2n matrix `m`, boundary test, and `Y = U2 U1⁻¹`.
fn stable_graph(m: &Mat, region: Region) -> Result<Subspace, RiccatiError> {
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
    let threshold = BOUNDARY_TOL * m.norm().max(1.0);
    if n > 0 && distance <= threshold {
        return Err(RiccatiError::EigenvaluesOnBoundary { distance, threshold, matrix, boundary });
    }
    if k != n {
        return Err(RiccatiError::StableSubspaceDimension { found: k, expected: n });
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
    let (red, q, r, s) = reduce(a, b, q, r, s)?;
    let n = a.nrows();
    let sigma = scaling(&red.q_hat, &red.g);
    let mut h = Mat::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&red.a_hat);
    h.view_mut((0, n), (n, n)).copy_from(&(&red.g * -sigma));
    h.view_mut((n, 0), (n, n)).copy_from(&(&red.q_hat * (-1.0 / sigma)));
    h.view_mut((n, n), (n, n)).copy_from(&(-red.a_hat.transpose()));
    let sub = stable_graph(&h, Region::OpenLeftHalfPlane)?;
    let x = &sub.y * sigma;
    // K = R⁻¹ (BᵀX + Sᵀ).
    let mut btx_st = b.transpose() * &x;
    if let Some(s) = &s {
        btx_st += s.transpose();
    }
    let gain = r.clone().lu().solve(&btx_st).ok_or(RiccatiError::SingularR { rcond: 0.0 })?;
    let acl = a - b * &gain;
    let closed_loop_poles = crate::linalg::schur::eigenvalues(&acl)?;
    check_stabilizing(&closed_loop_poles, Region::OpenLeftHalfPlane)?;
    // Residual AᵀX + XA − (XB + S)K + Q.
    let atx = a.transpose() * &x;
    let xa = &x * a;
    let quad = btx_st.transpose() * &gain;
    let res = &atx + &xa - &quad + &q;
    let denom = q.norm() + atx.norm() + xa.norm() + quad.norm();
    let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
    Ok(RiccatiSolution { x, gain, closed_loop_poles, residual_rel, rcond: sub.rcond_u1 })
}

/// Solves the discrete-time algebraic Riccati equation by the Schur method on the symplectic
/// matrix (cf. SB02MD with DICO = 'D', SCAL = 'G', SORT = 'S'; the cross term as in SB02OD).
///
/// **Purpose**: `AᵀXA − X − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q = 0` with dimensions as in
/// [`care_schur`] (`R` nonsingular, `Â = A − B R⁻¹ Sᵀ` nonsingular); returns the stabilizing
/// `X = Xᵀ`, `K = (R + BᵀXB)⁻¹(BᵀXA + Sᵀ)`, the poles of `A − BK`, the relative residual and
/// `rcond(U1)`.
///
/// **Method**: the symplectic matrix `Z = [Â + G Â⁻ᵀ Q̂  −G Â⁻ᵀ; −Â⁻ᵀ Q̂  Â⁻ᵀ]` (SB02MD's
/// form, equivalent to the symplectic pencil when `Â` is invertible), scaled, ordered real
/// Schur form with the n eigenvalues inside the unit disk first, `X = U2 U1⁻¹`.
///
/// **Numerical aspects**: as [`care_schur`]; in addition the accuracy degrades with
/// `cond(Â)`.
///
/// # Errors
/// As [`care_schur`] (with the unit circle as the boundary), plus
/// [`RiccatiError::SingularA`] when `Â` is singular to working precision.
pub fn dare_schur(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    s: Option<&Mat>,
) -> Result<RiccatiSolution, RiccatiError> {
    let (red, q, r, s) = reduce(a, b, q, r, s)?;
    let n = a.nrows();
    let sigma = scaling(&red.q_hat, &red.g);
    let g = &red.g * sigma;
    let q_hat = &red.q_hat * (1.0 / sigma);
    let (lu_at, rcond_a) = lu_rcond(&red.a_hat.transpose());
    if n > 0 && rcond_a < EPS {
        return Err(RiccatiError::SingularA { rcond: rcond_a });
    }
    // Â⁻ᵀ and Â⁻ᵀ Q̂.
    let a_it = lu_at.try_inverse().ok_or(RiccatiError::SingularA { rcond: rcond_a })?;
    let a_it_q = &a_it * &q_hat;
    let mut z = Mat::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(&(&red.a_hat + &g * &a_it_q));
    z.view_mut((0, n), (n, n)).copy_from(&(-(&g * &a_it)));
    z.view_mut((n, 0), (n, n)).copy_from(&(-&a_it_q));
    z.view_mut((n, n), (n, n)).copy_from(&a_it);
    let sub = stable_graph(&z, Region::InsideUnitDisk)?;
    let x = &sub.y * sigma;
    // K = (R + BᵀXB)⁻¹ (BᵀXA + Sᵀ).
    let btx = b.transpose() * &x;
    let mut btxa_st = &btx * a;
    if let Some(s) = &s {
        btxa_st += s.transpose();
    }
    let r_btxb = symmetrise(&(&r + &btx * b));
    let (lu_rb, rcond_rb) = lu_rcond(&r_btxb);
    if rcond_rb < EPS {
        return Err(RiccatiError::SingularR { rcond: rcond_rb });
    }
    let gain = lu_rb.solve(&btxa_st).ok_or(RiccatiError::SingularR { rcond: rcond_rb })?;
    let acl = a - b * &gain;
    let closed_loop_poles = crate::linalg::schur::eigenvalues(&acl)?;
    check_stabilizing(&closed_loop_poles, Region::InsideUnitDisk)?;
    // Residual AᵀXA − X − (AᵀXB + S)K + Q.
    let atxa = a.transpose() * &x * a;
    let quad = btxa_st.transpose() * &gain;
    let res = &atxa - &x - &quad + &q;
    let denom = q.norm() + atxa.norm() + x.norm() + quad.norm();
    let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
    Ok(RiccatiSolution { x, gain, closed_loop_poles, residual_rel, rcond: sub.rcond_u1 })
}

/// The stabilizing solution `X = Ric(H)` of a general Hamiltonian matrix (cf. SB02MD's
/// Schur step; Zhou–Doyle–Glover §13.1), for indefinite weights as in H∞ synthesis.
///
/// **Purpose**: `H = [A −G; −Q −Aᵀ]` (2n × 2n, `G`, `Q` symmetric, possibly indefinite, e.g.
/// `G = B R⁻¹ Bᵀ` with `R = diag(−γ²I, I)`); find `X = Xᵀ` with `AᵀX + XA − XGX + Q = 0` and
/// `A − GX` Hurwitz, i.e. `H ∈ dom(Ric)`.
///
/// **Method**: SB02MD's scaling `σ = sqrt(‖Q‖_F/‖G‖_F)`, ordered real Schur form with the
/// open-left-half-plane eigenvalues first, `X = σ·U2 U1⁻¹` symmetrised.
///
/// **Numerical aspects**: ~25·(2n)³ flops. The boundary test is relative:
/// `min |Re λ| ≤ BOUNDARY_TOL·max(1, ‖H_σ‖_F)` (`BOUNDARY_TOL = 1e-10`, `H_σ` the scaled
/// Hamiltonian) is reported as on the axis; `min_abs_real_eig` returns the distance found and
/// `rcond_u1` the conditioning of `U1`, so a γ-iteration can apply its own margins.
///
/// # Errors
/// [`RiccatiError::DimensionMismatch`] (H not square of even order), [`RiccatiError::NonFinite`],
/// [`RiccatiError::NotHamiltonian`] (structure violated by more than `1e-10` relative);
/// [`RiccatiError::EigenvaluesOnBoundary`], [`RiccatiError::StableSubspaceDimension`],
/// [`RiccatiError::SingularU1`] when `H ∉ dom(Ric)`.
pub fn hamiltonian_stabilizing_solution(h: &Mat) -> Result<HamiltonianSolution, RiccatiError> {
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
    let sigma = scaling(&q, &g);
    let mut hs = Mat::zeros(n2, n2);
    hs.view_mut((0, 0), (n, n)).copy_from(&a);
    hs.view_mut((0, n), (n, n)).copy_from(&(&g * -sigma));
    hs.view_mut((n, 0), (n, n)).copy_from(&(&q * (-1.0 / sigma)));
    hs.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let sub = stable_graph(&hs, Region::OpenLeftHalfPlane)?;
    let x = &sub.y * sigma;
    let atx = a.transpose() * &x;
    let xa = &x * &a;
    let xgx = &x * &g * &x;
    let res = &atx + &xa - &xgx + &q;
    let denom = q.norm() + atx.norm() + xa.norm() + xgx.norm();
    let residual_rel = res.norm() / denom.max(f64::MIN_POSITIVE);
    Ok(HamiltonianSolution {
        x,
        min_abs_real_eig: sub.distance,
        rcond_u1: sub.rcond_u1,
        residual_rel,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::schur::tests::SplitMix64;

    fn reference(name: &str) -> serde_json::Value {
        let path = format!("{}/../shared/reference/f_riccati/{name}", env!("CARGO_MANIFEST_DIR"));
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

    /// Sizes (n, m, cross term) of the random cases: m ≈ n/4 inputs.
    const RANDOM_CASES: [(usize, usize, bool); 6] = [
        (1, 1, false),
        (3, 1, true),
        (10, 3, true),
        (30, 8, false),
        (60, 15, true),
        (100, 25, true),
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
        let e = dare_schur(&Mat::zeros(2, 2), &b, &q, &r, None).unwrap_err();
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

    /// Run by hand: `cargo test --lib linalg::riccati::tests::timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timing() {
        for &n in &[20usize, 100] {
            let [a, b, q, r, _] = random_problem(&mut SplitMix64(99), n, n / 4, 0.3, false);
            let reps = if n <= 20 { 200 } else { 10 };
            let t0 = std::time::Instant::now();
            let mut res = 0.0;
            for _ in 0..reps {
                res = care_schur(&a, &b, &q, &r, None).unwrap().residual_rel;
            }
            let dt = t0.elapsed().as_secs_f64() / reps as f64;
            println!("CARE n = {n}: {:.3} ms per call (residual {res:.2e})", dt * 1e3);
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                res = dare_schur(&a, &b, &q, &r, None).unwrap().residual_rel;
            }
            let dt = t0.elapsed().as_secs_f64() / reps as f64;
            println!("DARE n = {n}: {:.3} ms per call (residual {res:.2e})", dt * 1e3);
        }
    }
}
