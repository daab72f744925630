//! Lyapunov equations: continuous `A X + X Aᵀ + Q = 0` and discrete (Stein)
//! `A X Aᵀ − X + Q = 0` by Bartels–Stewart (cf. SLICOT SB03MD), and their Cholesky-factor
//! forms by Hammarling's method (cf. SLICOT SB03OD).
//!
//! # Purpose
//! - [`lyap_continuous`]: X (n × n, symmetric) with `A X + X Aᵀ + Q = 0`, Q symmetric.
//! - [`lyap_discrete`]: X with `A X Aᵀ − X + Q = 0`, Q symmetric.
//! - [`lyap_chol_continuous`] / [`lyap_chol_discrete`]: for `Q = B Bᵀ` (B n × m) and A stable
//!   (continuous: Re λ < 0; discrete: |λ| < 1), the upper-triangular U (n × n, diagonal ≥ 0)
//!   with `X = Uᵀ U`, computed without forming X.
//!
//! # Method
//! Bartels–Stewart: real Schur form `A = Q_s T Q_sᵀ`, `F = Q_sᵀ Q Q_s`, then the
//! quasi-triangular equation `T Y + Y Tᵀ = −F` (or `T Y Tᵀ − Y = −F`) is solved by blocks
//! from the bottom-right corner, only for the blocks on and above the diagonal (the others
//! follow by symmetry), each a Kronecker system of order ≤ 4; `X = Q_s Y Q_sᵀ`. The discrete
//! sweep keeps the partial products `T_kk Y_kj + Σ_{i>k} T_ki Y_ij` of the current block row,
//! so it too costs O(n³) (cf. SB03MX / SB03MY).
//!
//! Hammarling: with `Ã = Aᵀ`, `C = Bᵀ` the equation is `Ãᵀ X + X Ã + Cᵀ C = 0` (resp.
//! `Ãᵀ X Ã − X + Cᵀ C = 0`). The complex Schur form `Ã = Z T Zᴴ` (real Schur form, then
//! the 2 × 2 blocks triangularised by complex rotations as MATLAB's `rsf2csf`) and a QR
//! factorisation `C Z = Q R` give `Tᴴ Y + Y T + Rᴴ R = 0`, `Y = Uᴴ U`. Partitioning off the
//! leading row, `υ = |ρ| / √(−2 Re τ)` (discrete: `|ρ| / √(1 − |τ|²)`), the row u follows from
//! a triangular solve and the trailing equation has the factor `[R₂; z]` with one new row
//! z, folded back into triangular form by Givens rotations. Finally `X = Mᴴ M` with
//! `M = U Zᴴ`, and the real upper-triangular factor is the R of the QR factorisation of
//! `[Re M; Im M]` (since X is real, `Mᴴ M = Re Mᵀ Re M + Im Mᵀ Im M`).
//!
//! # References
//! - R. H. Bartels, G. W. Stewart, "Algorithm 432", Comm. ACM 15(9), 1972, pp. 820–826.
//! - S. J. Hammarling, "Numerical solution of the stable, non-negative definite Lyapunov
//!   equation", IMA J. Numer. Anal. 2, 1982, pp. 303–323 (sections 5 and 6 for the discrete
//!   case).
//! - G. Kitagawa, "An algorithm for solving the matrix equation X = F X Fᵀ + S", Int. J.
//!   Control 25(5), 1977, pp. 745–753.
//!
//! # Numerical aspects
//! About 25 n³ flops for the Schur form and ~3 n³ for the triangular sweep. Backward stable
//! up to the conditioning of the Kronecker systems; the conditioning figure is the smallest
//! pivot of the block systems (an estimate of sep(A, −Aᵀ), resp. of the distance of
//! `λᵢ λⱼ` from 1), reported when it is too small. The Cholesky factor form computes
//! X with a relative accuracy governed by the factor, not by κ(X) — the reason it is used
//! for Gramians and Hankel singular values.
//!
//! # Errors
//! [`LyapunovError::Singular`] when `λᵢ + λⱼ ≈ 0` (continuous) or `λᵢ λⱼ ≈ 1` (discrete);
//! [`LyapunovError::NotStable`] for the Cholesky forms when A is not stable;
//! [`LyapunovError::Dimension`] for operands that do not fit; Q must be symmetric
//! ([`LyapunovError::NotSymmetric`]).

use crate::linalg::schur::{real_schur, SchurError};
use crate::linalg::sylvester::{schur_blocks, solve_small};
use crate::linalg::{Mat, EPS};
use nalgebra::{Complex, DMatrix};

type C64 = Complex<f64>;
type CMat = DMatrix<C64>;

/// Errors of the Lyapunov solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LyapunovError {
    /// The operands do not fit together.
    #[error("Lyapunov equation: {what}: expected {expected}, found {found}")]
    Dimension {
        /// Which operand.
        what: &'static str,
        /// The expected shape.
        expected: String,
        /// The shape found.
        found: String,
    },
    /// Q is not symmetric.
    #[error("Lyapunov equation: Q must be symmetric, ‖Q − Qᵀ‖_F / ‖Q‖_F = {asymmetry:.3e}")]
    NotSymmetric {
        /// Relative asymmetry found.
        asymmetry: f64,
    },
    /// The equation is singular: two eigenvalues of A satisfy λᵢ + λⱼ = 0 (continuous) or
    /// λᵢ λⱼ = 1 (discrete) to working precision.
    #[error(
        "Lyapunov equation: singular, eigenvalues of A with λᵢ + λⱼ ≈ 0 (continuous) or \
         λᵢ·λⱼ ≈ 1 (discrete): separation estimate {separation:.3e} ≤ threshold {threshold:.3e}"
    )]
    Singular {
        /// Smallest pivot of the block systems (estimate of the separation).
        separation: f64,
        /// The threshold it fell below.
        threshold: f64,
    },
    /// The Cholesky-factor form needs a stable A.
    #[error(
        "Lyapunov equation (Cholesky factor): A must be stable ({boundary}), but it has the \
         eigenvalue {re} {sign} {im_abs}i",
        sign = if *im < 0.0 { "−" } else { "+" },
        im_abs = im.abs()
    )]
    NotStable {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part of the offending eigenvalue.
        im: f64,
        /// The stability region required.
        boundary: &'static str,
    },
    /// The Schur form of A could not be computed.
    #[error("Lyapunov equation: {0}")]
    Schur(#[from] SchurError),
}

/// Solves the continuous Lyapunov equation `A X + X Aᵀ + Q = 0` (Q symmetric n × n) by
/// Bartels–Stewart; cf. SB03MD (DICO = 'C'). See the module documentation.
pub fn lyap_continuous(a: &Mat, q: &Mat) -> Result<Mat, LyapunovError> {
    lyap_bartels_stewart(a, q, false)
}

/// Solves the discrete Lyapunov (Stein) equation `A X Aᵀ − X + Q = 0` (Q symmetric n × n)
/// by Bartels–Stewart; cf. SB03MD (DICO = 'D'). See the module documentation.
pub fn lyap_discrete(a: &Mat, q: &Mat) -> Result<Mat, LyapunovError> {
    lyap_bartels_stewart(a, q, true)
}

fn lyap_bartels_stewart(a: &Mat, q: &Mat, discrete: bool) -> Result<Mat, LyapunovError> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("Q", q, n, n)?;
    let asym = (q - q.transpose()).norm();
    if asym > 100.0 * n as f64 * EPS * q.norm() {
        return Err(LyapunovError::NotSymmetric { asymmetry: asym / q.norm() });
    }
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let s = real_schur(a)?;
    let mut f = -(s.q.transpose() * q * &s.q);
    symmetrize(&mut f);
    let y =
        if discrete { stein_quasi_triangular(&s.t, &f)? } else { lyap_quasi_triangular(&s.t, &f)? };
    let mut x = &s.q * y * s.q.transpose();
    symmetrize(&mut x);
    Ok(x)
}

/// Solves `T Y + Y Tᵀ = F` for T in real Schur form and F symmetric (cf. SB03MY): blocks
/// on and above the diagonal from the bottom-right corner, the rest by symmetry.
pub fn lyap_quasi_triangular(t: &Mat, f: &Mat) -> Result<Mat, LyapunovError> {
    let n = t.nrows();
    let threshold = 20.0 * n as f64 * EPS * t.norm().max(f64::MIN_POSITIVE);
    let blocks = schur_blocks(t);
    let mut y = Mat::zeros(n, n);
    for (bk, &(k0, p)) in blocks.iter().enumerate().rev() {
        let k1 = k0 + p;
        for &(l0, q) in blocks[bk..].iter().rev() {
            let l1 = l0 + q;
            let mut rhs = f.view((k0, l0), (p, q)).clone_owned();
            if k1 < n {
                rhs -= t.view((k0, k1), (p, n - k1)) * y.view((k1, l0), (n - k1, q));
            }
            if l1 < n {
                rhs -= y.view((k0, l1), (p, n - l1)) * t.view((l0, l1), (q, n - l1)).transpose();
            }
            // vec(Tkk Y + Y Tllᵀ) = (I_q ⊗ Tkk + Tll ⊗ I_p) vec(Y).
            let sol =
                solve_block(t, (k0, p), (l0, q), &rhs, threshold, |tkk, tll, ii, jj, ic, jc| {
                    let mut v = 0.0;
                    if jc == jj {
                        v += tkk[(ii, ic)];
                    }
                    if ic == ii {
                        v += tll[(jj, jc)];
                    }
                    v
                })?;
            store_symmetric(&mut y, (k0, p), (l0, q), &sol);
        }
    }
    Ok(y)
}

/// Solves `T Y Tᵀ − Y = F` for T in real Schur form and F symmetric (cf. SB03MX), with the
/// partial products of the current block row kept so the sweep is O(n³).
pub fn stein_quasi_triangular(t: &Mat, f: &Mat) -> Result<Mat, LyapunovError> {
    let n = t.nrows();
    let threshold = 20.0 * n as f64 * EPS * t.norm().powi(2).max(1.0);
    let blocks = schur_blocks(t);
    let mut y = Mat::zeros(n, n);
    for (bk, &(k0, p)) in blocks.iter().enumerate().rev() {
        let k1 = k0 + p;
        // g[:, j] = Σ_{i>k} T_ki Y_ij for the columns j ≥ k1 (all known now); the columns of
        // the diagonal block follow once row k right of it is solved.
        let mut g = Mat::zeros(p, n);
        if k1 < n {
            let gk = t.view((k0, k1), (p, n - k1)) * y.view((k1, k1), (n - k1, n - k1));
            g.view_mut((0, k1), (p, n - k1)).copy_from(&gk);
        }
        // w[:, j] = T_kk Y_kj + g[:, j] for the solved blocks j of row k.
        let mut w = Mat::zeros(p, n);
        let tkk_own = t.view((k0, k0), (p, p)).clone_owned();
        for &(l0, q) in blocks[bk..].iter().rev() {
            let l1 = l0 + q;
            if l0 == k0 && k1 < n {
                let gkk = t.view((k0, k1), (p, n - k1)) * y.view((k1, k0), (n - k1, p));
                g.view_mut((0, k0), (p, p)).copy_from(&gkk);
            }
            let mut rhs = f.view((k0, l0), (p, q)).clone_owned();
            if l1 < n {
                rhs -= w.view((0, l1), (p, n - l1)) * t.view((l0, l1), (q, n - l1)).transpose();
            }
            rhs -= g.view((0, l0), (p, q)) * t.view((l0, l0), (q, q)).transpose();
            // vec(Tkk Y Tllᵀ − Y) = (Tll ⊗ Tkk − I) vec(Y).
            let sol =
                solve_block(t, (k0, p), (l0, q), &rhs, threshold, |tkk, tll, ii, jj, ic, jc| {
                    let mut v = tll[(jj, jc)] * tkk[(ii, ic)];
                    if ic == ii && jc == jj {
                        v -= 1.0;
                    }
                    v
                })?;
            store_symmetric(&mut y, (k0, p), (l0, q), &sol);
            let wl = &tkk_own * &sol + g.view((0, l0), (p, q));
            w.view_mut((0, l0), (p, q)).copy_from(&wl);
        }
    }
    Ok(y)
}

/// Builds and solves the Kronecker system of one block; `entry(tkk, tll, ii, jj, ic, jc)`
/// is the coefficient of Y[ic, jc] in equation (ii, jj).
fn solve_block(
    t: &Mat,
    (k0, p): (usize, usize),
    (l0, q): (usize, usize),
    rhs: &Mat,
    threshold: f64,
    entry: impl Fn(&Mat, &Mat, usize, usize, usize, usize) -> f64,
) -> Result<Mat, LyapunovError> {
    let tkk = t.view((k0, k0), (p, p)).clone_owned();
    let tll = t.view((l0, l0), (q, q)).clone_owned();
    let mut kron = [[0.0; 4]; 4];
    let mut r = [0.0; 4];
    for jj in 0..q {
        for ii in 0..p {
            r[ii + p * jj] = rhs[(ii, jj)];
            for jc in 0..q {
                for ic in 0..p {
                    kron[ii + p * jj][ic + p * jc] = entry(&tkk, &tll, ii, jj, ic, jc);
                }
            }
        }
    }
    let singular = |separation| LyapunovError::Singular { separation, threshold };
    if k0 == l0 && p == 2 {
        // A 2 × 2 diagonal block is symmetric: solve for (y11, y21 = y12, y22) only. The
        // operator maps an antisymmetric W to det(T_kk) W (discrete) or tr(T_kk) W
        // (continuous), which is nearly singular for eigenvalues near the boundary, so
        // the full 4 × 4 system would amplify rounding into a spurious antisymmetric part.
        let mut sym = [[0.0; 4]; 4];
        let mut rs = [0.0; 4];
        for (row, &eq) in [0usize, 1, 3].iter().enumerate() {
            sym[row][0] = kron[eq][0];
            sym[row][1] = kron[eq][1] + kron[eq][2];
            sym[row][2] = kron[eq][3];
            rs[row] = if eq == 1 { 0.5 * (r[1] + r[2]) } else { r[eq] };
        }
        let y = solve_small(&mut sym, &mut rs, 3, threshold).map_err(singular)?;
        return Ok(Mat::from_row_slice(2, 2, &[y[0], y[1], y[1], y[2]]));
    }
    let sol = solve_small(&mut kron, &mut r, p * q, threshold).map_err(singular)?;
    Ok(Mat::from_fn(p, q, |i, j| sol[i + p * j]))
}

fn store_symmetric(y: &mut Mat, (k0, p): (usize, usize), (l0, q): (usize, usize), s: &Mat) {
    for j in 0..q {
        for i in 0..p {
            y[(k0 + i, l0 + j)] = s[(i, j)];
            y[(l0 + j, k0 + i)] = s[(i, j)];
        }
    }
}

/// Solves `A X + X Aᵀ + B Bᵀ = 0` for a stable A (n × n, Re λ < 0), B n × m, returning the
/// upper-triangular U (diagonal ≥ 0) with `X = Uᵀ U`, by Hammarling's method; cf. SB03OD
/// (DICO = 'C'). For the observability form `Aᵀ X + X A + Cᵀ C = 0` pass `(Aᵀ, Cᵀ)`.
pub fn lyap_chol_continuous(a: &Mat, b: &Mat) -> Result<Mat, LyapunovError> {
    lyap_chol(a, b, false)
}

/// Solves `A X Aᵀ − X + B Bᵀ = 0` for a stable A (n × n, |λ| < 1), B n × m, returning the
/// upper-triangular U (diagonal ≥ 0) with `X = Uᵀ U`, by Hammarling's method; cf. SB03OD
/// (DICO = 'D'). For `Aᵀ X A − X + Cᵀ C = 0` pass `(Aᵀ, Cᵀ)`.
pub fn lyap_chol_discrete(a: &Mat, b: &Mat) -> Result<Mat, LyapunovError> {
    lyap_chol(a, b, true)
}

fn lyap_chol(a: &Mat, b: &Mat, discrete: bool) -> Result<Mat, LyapunovError> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    if b.nrows() != n {
        return Err(LyapunovError::Dimension {
            what: "B",
            expected: format!("{n} rows"),
            found: format!("{} × {}", b.nrows(), b.ncols()),
        });
    }
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    // Ãᵀ X + X Ã + Cᵀ C = 0 with Ã = Aᵀ, C = Bᵀ.
    let (t, z) = complex_schur(&a.transpose())?;
    for i in 0..n {
        let lam = t[(i, i)];
        let stable = if discrete { lam.norm() < 1.0 } else { lam.re < 0.0 };
        if !stable {
            return Err(LyapunovError::NotStable {
                re: lam.re,
                im: lam.im,
                boundary: if discrete { "|λ| < 1" } else { "Re λ < 0" },
            });
        }
    }
    let cz = b.transpose().map(C64::from) * &z;
    let r0 = triangular_factor(&cz, n);
    let u = hammarling(&t, r0, discrete);
    // X = Z Y Zᴴ = Mᴴ M with M = U Zᴴ.
    let m = mul_adjoint(&u, &z);
    // The triangular factor of [Re M; Im M] (2n × n) by faer's blocked Householder QR
    // (nalgebra's unblocked one and its complex product were a third of balanced
    // truncation at n = 500).
    let stacked =
        faer::Mat::<f64>::from_fn(
            2 * n,
            n,
            |i, j| {
                if i < n {
                    m[(i, j)].re
                } else {
                    m[(i - n, j)].im
                }
            },
        );
    let qr = stacked.qr();
    let fr = qr.thin_R();
    let mut r = Mat::from_fn(n, n, |i, j| if j >= i { fr[(i, j)] } else { 0.0 });
    for i in 0..n {
        if r[(i, i)] < 0.0 {
            for j in i..n {
                r[(i, j)] = -r[(i, j)];
            }
        }
    }
    Ok(r)
}

/// `U Zᴴ` by faer's blocked complex matrix product.
fn mul_adjoint(u: &CMat, z: &CMat) -> CMat {
    let to_faer = |m: &CMat| {
        faer::Mat::<faer::c64>::from_fn(m.nrows(), m.ncols(), |i, j| {
            faer::c64::new(m[(i, j)].re, m[(i, j)].im)
        })
    };
    let p = to_faer(u) * to_faer(z).adjoint();
    CMat::from_fn(p.nrows(), p.ncols(), |i, j| C64::new(p[(i, j)].re, p[(i, j)].im))
}

/// Hammarling's recursion on `Tᴴ Y + Y T + Rᴴ R = 0` (or `Tᴴ Y T − Y + Rᴴ R = 0`): T
/// complex upper triangular and stable, R n × n upper triangular; returns U with Y = Uᴴ U.
#[allow(clippy::needless_range_loop)] // index form mirrors Hammarling's formulas
fn hammarling(t: &CMat, mut r: CMat, discrete: bool) -> CMat {
    let n = t.nrows();
    let mut u = CMat::zeros(n, n);
    let zero = C64::new(0.0, 0.0);
    for j in 0..n {
        let tau = t[(j, j)];
        let rho = r[(j, j)];
        let len = n - j - 1;
        let denom = if discrete { (1.0 - tau.norm_sqr()).sqrt() } else { (-2.0 * tau.re).sqrt() };
        let upsilon = rho.norm() / denom;
        u[(j, j)] = C64::new(upsilon, 0.0);
        if len == 0 {
            break;
        }
        let s: Vec<C64> = (j + 1..n).map(|c| t[(j, c)]).collect();
        let rr: Vec<C64> = (j + 1..n).map(|c| r[(j, c)]).collect();
        let mut z = rr.clone();
        if upsilon > 0.0 {
            let c = rho / upsilon;
            let tb = tau.conj();
            // Row u of the factor from the (1, 2) block of the equation.
            let mut uu = vec![zero; len];
            for i in 0..len {
                let ci = j + 1 + i;
                let rhs = if discrete {
                    -(tb * upsilon) * s[i] - c.conj() * rr[i]
                } else {
                    -s[i] * upsilon - c.conj() * rr[i]
                };
                let mut acc = zero;
                for (h, uh) in uu.iter().enumerate().take(i) {
                    acc += uh * t[(j + 1 + h, ci)];
                }
                uu[i] = if discrete {
                    (rhs - tb * acc) / (tb * t[(ci, ci)] - 1.0)
                } else {
                    (rhs - acc) / (t[(ci, ci)] + tb)
                };
            }
            if discrete {
                // w = υ s + u T₂; z = c̄ w − τ (c̄ / c) r.
                let phase = c.conj() / c;
                for i in 0..len {
                    let ci = j + 1 + i;
                    let mut wi = s[i] * upsilon;
                    for (h, uh) in uu.iter().enumerate().take(i + 1) {
                        wi += uh * t[(j + 1 + h, ci)];
                    }
                    z[i] = c.conj() * wi - tau * phase * rr[i];
                }
            } else {
                for i in 0..len {
                    z[i] = rr[i] - c * uu[i];
                }
            }
            for (i, v) in uu.into_iter().enumerate() {
                u[(j, j + 1 + i)] = v;
            }
        }
        // Fold the row z into the trailing triangle R[j+1.., j+1..] by Givens rotations.
        for i in 0..len {
            let ri = j + 1 + i;
            let aa = r[(ri, ri)];
            let bb = z[i];
            let h = (aa.norm_sqr() + bb.norm_sqr()).sqrt();
            if bb == zero || h == 0.0 {
                continue;
            }
            for cidx in i..len {
                let col = j + 1 + cidx;
                let x = r[(ri, col)];
                let y = z[cidx];
                r[(ri, col)] = (aa.conj() * x + bb.conj() * y) / h;
                z[cidx] = (-bb * x + aa * y) / h;
            }
            z[i] = zero;
        }
    }
    u
}

/// The n × n upper-triangular factor R of `C = Q R` (C m × n complex), zero-padded when
/// m < n.
fn triangular_factor(c: &CMat, n: usize) -> CMat {
    let m = c.nrows();
    let mut r = CMat::zeros(n, n);
    if m == 0 {
        return r;
    }
    let rq = c.clone().qr().r();
    for i in 0..rq.nrows().min(n) {
        for j in i..n {
            r[(i, j)] = rq[(i, j)];
        }
    }
    r
}

/// Complex Schur form `A = Z T Zᴴ` (T upper triangular) from the real Schur form, each
/// 2 × 2 block triangularised by a complex rotation (MATLAB's `rsf2csf`).
pub(crate) fn complex_schur(a: &Mat) -> Result<(CMat, CMat), LyapunovError> {
    let s = real_schur(a)?;
    let n = a.nrows();
    let mut t = s.t.map(C64::from);
    let mut z = s.q.map(C64::from);
    for m in (1..n).rev() {
        let sub = t[(m, m - 1)];
        if sub == C64::new(0.0, 0.0) {
            continue;
        }
        let (a11, a12, a22) = (t[(m - 1, m - 1)], t[(m - 1, m)], t[(m, m)]);
        let half = (a11 - a22) * 0.5;
        let disc = (half * half + a12 * sub).sqrt();
        // μ = λ₁ − t_mm with λ₁ the eigenvalue of the block with the larger |μ|.
        let mu =
            if (half + disc).norm() >= (half - disc).norm() { half + disc } else { half - disc };
        let r = (mu.norm_sqr() + sub.norm_sqr()).sqrt();
        let (c, sn) = (mu / r, sub / r);
        // G = [c̄ s̄; −s c], applied as T(k, m−1:) ← G T(k, m−1:), T(:m, k) ← T(:m, k) Gᴴ.
        for col in (m - 1)..n {
            let (x, y) = (t[(m - 1, col)], t[(m, col)]);
            t[(m - 1, col)] = c.conj() * x + sn.conj() * y;
            t[(m, col)] = -sn * x + c * y;
        }
        for row in 0..=m {
            let (x, y) = (t[(row, m - 1)], t[(row, m)]);
            t[(row, m - 1)] = x * c + y * sn;
            t[(row, m)] = -x * sn.conj() + y * c.conj();
        }
        for row in 0..n {
            let (x, y) = (z[(row, m - 1)], z[(row, m)]);
            z[(row, m - 1)] = x * c + y * sn;
            z[(row, m)] = -x * sn.conj() + y * c.conj();
        }
        t[(m, m - 1)] = C64::new(0.0, 0.0);
    }
    Ok((t, z))
}

fn symmetrize(x: &mut Mat) {
    let n = x.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (x[(i, j)] + x[(j, i)]);
            x[(i, j)] = v;
            x[(j, i)] = v;
        }
    }
}

fn check_shape(what: &'static str, m: &Mat, rows: usize, cols: usize) -> Result<(), LyapunovError> {
    if m.shape() != (rows, cols) {
        return Err(LyapunovError::Dimension {
            what,
            expected: format!("{rows} × {cols}"),
            found: format!("{} × {}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::SplitMix64 as Rng;

    /// A random matrix with its spectrum shifted into Re λ ≤ −margin (continuous) or scaled
    /// into |λ| ≤ radius (discrete), via a bound on the spectral abscissa / radius.
    fn stable_c(rng: &mut Rng, n: usize, margin: f64) -> Mat {
        let a = rng.matrix(n, n);
        let abscissa = crate::linalg::schur::real_schur(&a)
            .unwrap()
            .t
            .diagonal()
            .iter()
            .fold(f64::NEG_INFINITY, |m, v| m.max(*v));
        a - Mat::identity(n, n) * (abscissa + margin)
    }

    fn stable_d(rng: &mut Rng, n: usize, radius: f64) -> Mat {
        let a = rng.matrix(n, n);
        let (t, _) = complex_schur(&a).unwrap();
        let rho = (0..n).map(|i| t[(i, i)].norm()).fold(0.0, f64::max);
        a * (radius / rho)
    }

    fn res_c(a: &Mat, q: &Mat, x: &Mat) -> f64 {
        (a * x + x * a.transpose() + q).norm() / (2.0 * a.norm() * x.norm() + q.norm())
    }

    fn res_d(a: &Mat, q: &Mat, x: &Mat) -> f64 {
        (a * x * a.transpose() - x + q).norm() / ((a.norm().powi(2) + 1.0) * x.norm() + q.norm())
    }

    fn sym(rng: &mut Rng, n: usize) -> Mat {
        let m = rng.matrix(n, n);
        &m + m.transpose()
    }

    #[test]
    fn continuous_random_residuals() {
        let mut rng = Rng(1);
        for &n in &[1, 2, 3, 7, 20, 50, 100] {
            // Not necessarily stable: only λᵢ + λⱼ ≠ 0 is needed.
            let a = rng.matrix(n, n) - Mat::identity(n, n) * 0.5;
            let q = sym(&mut rng, n);
            let x = lyap_continuous(&a, &q).unwrap();
            let r = res_c(&a, &q, &x);
            assert!(r <= 1e-11 && r <= 100.0 * n as f64 * EPS, "n = {n}: {r:e}");
        }
    }

    #[test]
    fn discrete_random_residuals() {
        let mut rng = Rng(2);
        for &n in &[1, 2, 3, 7, 20, 50, 100] {
            let a = stable_d(&mut rng, n, 0.95);
            let q = sym(&mut rng, n);
            let x = lyap_discrete(&a, &q).unwrap();
            let r = res_d(&a, &q, &x);
            assert!(r <= 1e-11 && r <= 100.0 * n as f64 * EPS, "n = {n}: {r:e}");
        }
    }

    #[test]
    fn hard_problems_badly_scaled_and_near_the_boundary() {
        let mut rng = Rng(3);
        let n = 40;
        let d = Mat::from_diagonal(&crate::linalg::Vector::from_fn(n, |i, _| {
            10f64.powf(-3.0 + 6.0 * i as f64 / (n - 1) as f64)
        }));
        let a = &d * stable_c(&mut rng, n, 0.1) * d.try_inverse().unwrap();
        let b = rng.matrix(n, 2);
        let q = &b * b.transpose();
        let x = lyap_continuous(&a, &q).unwrap();
        assert!(res_c(&a, &q, &x) <= 1e-11, "badly scaled: {:e}", res_c(&a, &q, &x));
        // Eigenvalues within 1e-8 of the imaginary axis / unit circle.
        let a = stable_c(&mut rng, n, 1e-8);
        let x = lyap_continuous(&a, &q).unwrap();
        assert!(res_c(&a, &q, &x) <= 1e-11, "near axis: {:e}", res_c(&a, &q, &x));
        let a = stable_d(&mut rng, n, 1.0 - 1e-8);
        let x = lyap_discrete(&a, &q).unwrap();
        assert!(res_d(&a, &q, &x) <= 1e-11, "near circle: {:e}", res_d(&a, &q, &x));
    }

    #[test]
    fn symmetric_2x2_blocks_near_the_boundary() {
        // Regression: solving a diagonal 2 × 2 block by the full 4 × 4 Kronecker system gave
        // a spurious antisymmetric part (its eigenvalue det(T_kk) − 1 ≈ −2e-8 here) and a
        // residual of 8e-11 for this seed (n = 40, |λ|max = 1 − 1e-8).
        let mut rng = Rng(77 + 40);
        let n = 40;
        let b = rng.matrix(n, 2);
        let q = &b * b.transpose();
        let a0 = rng.matrix(n, n);
        let rho = crate::linalg::schur::eigenvalues(&a0)
            .unwrap()
            .iter()
            .fold(0.0, |m: f64, l| m.max(l.norm()));
        let a = a0 * ((1.0 - 1e-8) / rho);
        let x = lyap_discrete(&a, &q).unwrap();
        assert!(res_d(&a, &q, &x) <= 100.0 * n as f64 * EPS, "{:e}", res_d(&a, &q, &x));
        // The continuous analogue: a complex pair −1e-8 ± i (tr T_kk = −2e-8) in an
        // orthogonally similar quasi-triangular matrix.
        let mut t = rng.matrix(n, n).upper_triangle();
        for i in 0..n {
            t[(i, i)] = -0.1 - 2.0 * (i as f64) / n as f64;
        }
        t[(0, 0)] = -1e-8;
        t[(1, 1)] = -1e-8;
        t[(0, 1)] = 1.0;
        t[(1, 0)] = -1.0;
        let qo = rng.matrix(n, n).qr().q();
        let ac = &qo * t * qo.transpose();
        let x = lyap_continuous(&ac, &q).unwrap();
        assert!(res_c(&ac, &q, &x) <= 100.0 * n as f64 * EPS, "{:e}", res_c(&ac, &q, &x));
    }

    #[test]
    fn hammarling_factor_matches_the_direct_solution() {
        let mut rng = Rng(4);
        for &(n, m) in &[(1, 1), (2, 1), (5, 2), (12, 3), (30, 1), (60, 4)] {
            let b = rng.matrix(n, m);
            let q = &b * b.transpose();
            let a = stable_c(&mut rng, n, 0.2);
            let u = lyap_chol_continuous(&a, &b).unwrap();
            let x = lyap_continuous(&a, &q).unwrap();
            assert!(u.lower_triangle() == Mat::from_diagonal(&u.diagonal()), "U upper");
            assert!(u.diagonal().iter().all(|v| *v >= 0.0));
            let xu = u.transpose() * &u;
            // Both solve the equation to ~nε; they agree to κ·nε (κ ≈ ‖X‖ ‖L⁻¹‖-ish, small
            // for these margins).
            let rel = (&xu - &x).norm() / x.norm();
            assert!(rel <= 1e-11, "continuous n = {n}: {rel:e}");
            assert!(res_c(&a, &q, &xu) <= 1e-11, "continuous residual {:e}", res_c(&a, &q, &xu));

            let a = stable_d(&mut rng, n, 0.9);
            let u = lyap_chol_discrete(&a, &b).unwrap();
            let x = lyap_discrete(&a, &q).unwrap();
            let xu = u.transpose() * &u;
            let rel = (&xu - &x).norm() / x.norm();
            assert!(rel <= 1e-11, "discrete n = {n}: {rel:e}");
            assert!(res_d(&a, &q, &xu) <= 1e-11, "discrete residual {:e}", res_d(&a, &q, &xu));
        }
    }

    #[test]
    fn errors_are_typed() {
        // λ = 1 and −1: λᵢ + λⱼ = 0.
        let a = Mat::from_row_slice(2, 2, &[1.0, 3.0, 0.0, -1.0]);
        let e = lyap_continuous(&a, &Mat::identity(2, 2)).unwrap_err();
        assert!(matches!(e, LyapunovError::Singular { .. }), "{e}");
        // λ = 2 and 0.5: λᵢ λⱼ = 1.
        let a = Mat::from_row_slice(2, 2, &[2.0, 1.0, 0.0, 0.5]);
        let e = lyap_discrete(&a, &Mat::identity(2, 2)).unwrap_err();
        assert!(matches!(e, LyapunovError::Singular { .. }), "{e}");
        let e = lyap_chol_continuous(&Mat::identity(2, 2), &Mat::identity(2, 1)).unwrap_err();
        assert!(matches!(e, LyapunovError::NotStable { re, .. } if re == 1.0), "{e}");
        let e = lyap_continuous(
            &Mat::identity(2, 2),
            &Mat::from_row_slice(2, 2, &[1.0, 2.0, 0.0, 1.0]),
        )
        .unwrap_err();
        assert!(matches!(e, LyapunovError::NotSymmetric { .. }), "{e}");
    }
}
