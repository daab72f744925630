//! Additive stable/unstable decomposition `G = G₋ + G₊` (cf. SLICOT TB01KD, the first step
//! of AB09MD / AB09ED).
//!
//! # Purpose
//! For (A, B, C, D) with n states, finds a state transformation V with
//! `V⁻¹ A V = diag(A₋, A₊)`, `V⁻¹ B = [B₋; B₊]`, `C V = [C₋, C₊]`, where A₋ (n₋ × n₋) holds
//! the stable eigenvalues (continuous: `Re λ < −δ`; discrete: `|λ| < 1 − δ`, with the
//! margin `δ = √ε · max(1, ‖A‖_F)`) and A₊ the others. Then
//! `G = (A₋, B₋, C₋, D) + (A₊, B₊, C₊, 0)`.
//!
//! # Method
//! 1. Real Schur form `A = Z T Zᵀ`, reordered so the stable blocks come first (adjacent
//!    1 × 1 / 2 × 2 blocks swapped by the direct method of Bai and Demmel: a small Sylvester
//!    equation, then an orthogonal QR transformation, cf. LAPACK DLAEXC / DTRSEN).
//! 2. `T = [T₁₁ T₁₂; 0 T₂₂]`; the Sylvester equation `T₁₁ X − X T₂₂ + T₁₂ = 0`
//!    ([`sylvester_quasi_triangular`]) gives `W = [I X; 0 I]` with
//!    `W⁻¹ T W = diag(T₁₁, T₂₂)`; V = Z W.
//!
//! # References
//! - Z. Bai, J. W. Demmel, "On swapping diagonal blocks in real Schur form", Linear Algebra
//!   Appl. 186, 1993, pp. 73–95.
//! - M. G. Safonov, E. A. Jonckheere, M. Verma, D. J. N. Limebeer, "Synthesis of positive
//!   real multivariable feedback systems", Int. J. Control 45(3), 1987, pp. 817–842
//!   (the additive decomposition used for unstable systems).
//!
//! # Numerical aspects
//! O(n³). The unstable block A₊ is an orthogonal similarity of a diagonal block of the
//! Schur form, so its eigenvalues are those of A to working precision. The conditioning
//! figure is ‖X‖_F (large when stable and unstable eigenvalues are close), returned as
//! [`Decomposition::x_norm`].

use crate::linalg::schur::{real_schur, SchurError};
use crate::linalg::sylvester::{schur_blocks, sylvester_quasi_triangular, SylvesterError};
use crate::linalg::{Mat, EPS};
use crate::lti::{StateSpace, TimeBase};
use nalgebra::Complex;

/// The two parts of an additive decomposition `G = stable + unstable`.
#[derive(Debug, Clone)]
pub struct Decomposition {
    /// The stable part (A₋, B₋, C₋, D), with the feed-through.
    pub stable: StateSpace,
    /// The unstable part (A₊, B₊, C₊, 0), eigenvalues on the boundary included.
    pub unstable: StateSpace,
    /// ‖X‖_F of the block-diagonalising Sylvester solution (the conditioning figure).
    pub x_norm: f64,
}

/// Errors of the decomposition.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeparateError {
    /// The Schur form could not be computed.
    #[error("stable/unstable separation: {0}")]
    Schur(#[from] SchurError),
    /// Stable and unstable eigenvalues too close to separate.
    #[error("stable/unstable separation: {0}")]
    Sylvester(#[from] SylvesterError),
    /// A block swap of the reordering was rejected (its perturbation was too large).
    #[error(
        "stable/unstable separation: reordering the Schur form failed at position {position} \
         (swap residual {residual:.3e}): eigenvalues too close"
    )]
    SwapRejected {
        /// Row of the swapped pair.
        position: usize,
        /// Size of the part that had to be zeroed, relative to ‖T‖.
        residual: f64,
    },
}

/// True when `lam` is strictly inside the stability region by the margin `delta`.
pub fn is_stable_eigenvalue(lam: Complex<f64>, time: TimeBase, delta: f64) -> bool {
    match time {
        TimeBase::Continuous => lam.re < -delta,
        TimeBase::Discrete { .. } => lam.norm() < 1.0 - delta,
    }
}

/// The stability margin δ = √ε · max(1, ‖A‖_F) used to classify eigenvalues.
pub fn stability_margin(a: &Mat) -> f64 {
    EPS.sqrt() * a.norm().max(1.0)
}

/// Splits `sys` into stable and unstable parts (see the module documentation).
pub fn stable_unstable(sys: &StateSpace) -> Result<Decomposition, SeparateError> {
    let n = sys.nstates();
    let delta = stability_margin(&sys.a);
    let s = real_schur(&sys.a)?;
    let (mut t, mut z) = (s.t, s.q);
    let ns = reorder(&mut t, &mut z, |lam| is_stable_eigenvalue(lam, sys.time, delta))?;
    let nu = n - ns;
    let t11 = t.view((0, 0), (ns, ns)).clone_owned();
    let t22 = t.view((ns, ns), (nu, nu)).clone_owned();
    let t12 = t.view((0, ns), (ns, nu)).clone_owned();
    let x = sylvester_quasi_triangular(&t11, &(-&t22), &(-&t12))?;
    let zb = z.transpose() * &sys.b;
    let cz = &sys.c * &z;
    let b1 = zb.rows(0, ns) - &x * zb.rows(ns, nu);
    let b2 = zb.rows(ns, nu).clone_owned();
    let c1 = cz.columns(0, ns).clone_owned();
    let c2 = cz.columns(0, ns) * &x + cz.columns(ns, nu);
    let (p, m) = sys.d.shape();
    let build = |a: Mat, b: Mat, c: Mat, d: Mat| {
        StateSpace::new(a, b, c, d, sys.time).expect("dimensions and finiteness follow from sys")
    };
    Ok(Decomposition {
        stable: build(t11, b1, c1, sys.d.clone()),
        unstable: build(t22, b2, c2, Mat::zeros(p, m)),
        x_norm: x.norm(),
    })
}

/// Eigenvalue of a 1 × 1 or 2 × 2 diagonal block with im ≥ 0 (a pair is judged by it).
fn block_eigenvalue(t: &Mat, j: usize, size: usize) -> Complex<f64> {
    if size == 1 {
        return Complex::new(t[(j, j)], 0.0);
    }
    let (a, b, c, d) = (t[(j, j)], t[(j, j + 1)], t[(j + 1, j)], t[(j + 1, j + 1)]);
    let half_tr = 0.5 * (a + d);
    let disc = 0.25 * (a - d) * (a - d) + b * c;
    if disc >= 0.0 {
        // Real pair in a 2 × 2 block: judge by the one of larger real part (conservative).
        Complex::new(half_tr + disc.sqrt(), 0.0)
    } else {
        Complex::new(half_tr, (-disc).sqrt())
    }
}

/// Reorders the real Schur form `T` (with Schur vectors `Z`, updated) so that the blocks
/// whose eigenvalue satisfies `select` come first; returns how many rows they fill.
fn reorder(
    t: &mut Mat,
    z: &mut Mat,
    select: impl Fn(Complex<f64>) -> bool,
) -> Result<usize, SeparateError> {
    // Blocks as (size, selected), in order.
    let mut blocks: Vec<(usize, bool)> = schur_blocks(t)
        .into_iter()
        .map(|(j, size)| {
            let lam = block_eigenvalue(t, j, size);
            (size, select(lam))
        })
        .collect();
    let mut dest = 0; // index of the first unselected block
    for idx in 0..blocks.len() {
        if !blocks[idx].1 {
            continue;
        }
        // Bubble block idx forward to position dest.
        let mut k = idx;
        while k > dest {
            let start: usize = blocks[..k - 1].iter().map(|b| b.0).sum();
            swap_blocks(t, z, start, blocks[k - 1].0, blocks[k].0)?;
            blocks.swap(k - 1, k);
            k -= 1;
        }
        dest += 1;
    }
    Ok(blocks.iter().take_while(|b| b.1).map(|b| b.0).sum())
}

/// Swaps the adjacent diagonal blocks T11 (p × p at row j) and T22 (q × q at row j + p)
/// by the direct method (cf. DLAEXC): solve `T11 X − X T22 = T12`, QR of `[−X; I]`.
fn swap_blocks(
    t: &mut Mat,
    z: &mut Mat,
    j: usize,
    p: usize,
    q: usize,
) -> Result<(), SeparateError> {
    let n = t.nrows();
    let w = p + q;
    let t11 = t.view((j, j), (p, p)).clone_owned();
    let t22 = t.view((j + p, j + p), (q, q)).clone_owned();
    let t12 = t.view((j, j + p), (p, q)).clone_owned();
    let x = sylvester_quasi_triangular(&t11, &(-t22), &t12)?;
    let mut basis = Mat::zeros(w, q);
    basis.view_mut((0, 0), (p, q)).copy_from(&(-x));
    basis.view_mut((p, 0), (q, q)).copy_from(&Mat::identity(q, q));
    let qr = basis.qr();
    // The full w × w orthogonal factor: its first q columns span the invariant subspace.
    let qfull = {
        let mut e = Mat::identity(w, w);
        qr.q_tr_mul(&mut e);
        e.transpose()
    };
    let rows = t.rows(j, w).clone_owned();
    t.rows_mut(j, w).copy_from(&(qfull.transpose() * rows));
    let cols = t.columns(j, w).clone_owned();
    t.columns_mut(j, w).copy_from(&(cols * &qfull));
    let zc = z.columns(j, w).clone_owned();
    z.columns_mut(j, w).copy_from(&(zc * &qfull));
    // The block below the new leading q × q block must vanish to working precision.
    let mut lower = 0.0f64;
    for c in j..j + q {
        for r in j + q..j + w {
            lower = lower.max(t[(r, c)].abs());
            t[(r, c)] = 0.0;
        }
    }
    let tnorm = t.norm().max(f64::MIN_POSITIVE);
    if lower > 100.0 * n as f64 * EPS * tnorm {
        return Err(SeparateError::SwapRejected { position: j, residual: lower / tnorm });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::sylvester::tests::Rng;

    #[test]
    fn decomposition_reproduces_the_system_and_separates_the_spectrum() {
        let mut rng = Rng(21);
        let n = 13;
        let a = rng.mat(n, n) * 2.0;
        let sys =
            StateSpace::new(a, rng.mat(n, 2), rng.mat(3, n), rng.mat(3, 2), TimeBase::Continuous)
                .unwrap();
        let dec = stable_unstable(&sys).unwrap();
        let ns = dec.stable.nstates();
        assert!(ns > 0 && ns < n, "a random 13 × 13 matrix has eigenvalues on both sides");
        let delta = stability_margin(&sys.a);
        let spec = |m: &Mat| {
            let s = real_schur(m).unwrap();
            schur_blocks(&s.t)
                .into_iter()
                .map(|(j, size)| block_eigenvalue(&s.t, j, size))
                .collect::<Vec<_>>()
        };
        assert!(spec(&dec.stable.a).iter().all(|l| is_stable_eigenvalue(*l, sys.time, delta)));
        assert!(spec(&dec.unstable.a).iter().all(|l| !is_stable_eigenvalue(*l, sys.time, delta)));
        // Markov parameters C Aᵏ B of the sum equal those of the system.
        let mut ak = Mat::identity(n, n);
        let mut a1 = Mat::identity(ns, ns);
        let mut a2 = Mat::identity(n - ns, n - ns);
        for k in 0..6 {
            let full = &sys.c * &ak * &sys.b;
            let parts =
                &dec.stable.c * &a1 * &dec.stable.b + &dec.unstable.c * &a2 * &dec.unstable.b;
            let rel = (&full - &parts).norm() / full.norm();
            assert!(rel <= 1e-11, "Markov parameter {k}: {rel:e}");
            ak = &sys.a * ak;
            a1 = &dec.stable.a * a1;
            a2 = &dec.unstable.a * a2;
        }
    }
}
