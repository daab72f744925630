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
//! # Layout
//! [`care`], [`dare`] and [`hamiltonian`] hold the three solvers, [`steps`] the steps 1–4
//! they share, [`refine`] step 5, [`solution`] the results and errors.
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

pub mod care;
pub mod dare;
pub mod hamiltonian;
mod refine;
pub mod solution;
mod steps;

pub use care::care_schur;
pub use dare::dare_schur;
pub use hamiltonian::{
    hamiltonian, hamiltonian_stabilizing_solution, hamiltonian_stabilizing_solution_tol,
};
pub use solution::{HamiltonianSolution, RiccatiError, RiccatiSolution, BOUNDARY_TOL};

#[cfg(test)]
use care::care_schur_steps;
#[cfg(test)]
use dare::{dare_schur_steps, DareRoute};

#[cfg(test)]
mod tests;
