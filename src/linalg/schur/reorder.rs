//! Reordering of a real Schur form (cf. LAPACK DTRSEN / DTREXC / DLAEXC, DLASY2): adjacent
//! 1×1 and 2×2 blocks are swapped by an orthogonal transformation from the solution of a small
//! Sylvester equation, accepted only when the swapped form stays within its residual test,
//! so that the eigenvalues of a region come first (step 2 of [`crate::linalg::schur`]).

use crate::linalg::schur::{
    block_eigen_2x2, block_size, francis, real_schur, RealSchur, Region, SchurError,
};
use crate::linalg::{Mat, EPS};
use nalgebra::Complex;

/// Solves `T11 X − X T22 = C` for `X` (n1 × n2, n1, n2 ∈ {1, 2}) by Gaussian elimination with
/// complete pivoting on the Kronecker form, perturbing pivots below
/// `max(ε·max|T|, safmin/ε)` as DLASY2 does.
fn small_sylvester(t11: &Mat, t22: &Mat, c: &Mat) -> Mat {
    let (n1, n2) = (t11.nrows(), t22.nrows());
    let m = n1 * n2;
    // vec(X) column-major: (I ⊗ T11 − T22ᵀ ⊗ I) vec X = vec C.
    let mut k = [[0.0_f64; 4]; 4];
    let mut rhs = [0.0_f64; 4];
    for jx in 0..n2 {
        for ix in 0..n1 {
            let row = ix + jx * n1;
            rhs[row] = c[(ix, jx)];
            for jy in 0..n2 {
                for iy in 0..n1 {
                    let col = iy + jy * n1;
                    let mut v = 0.0;
                    if jy == jx {
                        v += t11[(ix, iy)];
                    }
                    if iy == ix {
                        v -= t22[(jy, jx)];
                    }
                    k[row][col] = v;
                }
            }
        }
    }
    let tmax = t11.amax().max(t22.amax());
    let smin = (EPS * tmax).max(francis::SAFMIN / EPS);
    let mut perm = [0usize, 1, 2, 3];
    for p in 0..m {
        // Complete pivoting.
        let (mut pr, mut pc, mut best) = (p, p, -1.0);
        for (r, kr) in k.iter().enumerate().take(m).skip(p) {
            for (cc, &v) in kr.iter().enumerate().take(m).skip(p) {
                if v.abs() > best {
                    best = v.abs();
                    pr = r;
                    pc = cc;
                }
            }
        }
        k.swap(p, pr);
        rhs.swap(p, pr);
        if pc != p {
            for kr in k.iter_mut() {
                kr.swap(p, pc);
            }
            perm.swap(p, pc);
        }
        if k[p][p].abs() < smin {
            k[p][p] = smin;
        }
        let kp = k[p];
        for r in p + 1..m {
            let f = k[r][p] / kp[p];
            if f != 0.0 {
                for (krc, &kpc) in k[r].iter_mut().zip(kp.iter()).take(m).skip(p) {
                    *krc -= f * kpc;
                }
                rhs[r] -= f * rhs[p];
            }
        }
    }
    let mut y = [0.0_f64; 4];
    for p in (0..m).rev() {
        let s: f64 = (p + 1..m).map(|cc| k[p][cc] * y[cc]).sum();
        y[p] = (rhs[p] - s) / k[p][p];
    }
    let mut x = Mat::zeros(n1, n2);
    for p in 0..m {
        let idx = perm[p];
        x[(idx % n1, idx / n1)] = y[p];
    }
    x
}

/// `M[j1..j1+k, cols] ← Wᵀ M[j1..j1+k, cols]` for the small orthogonal `W` (k × k), in place
/// (the k entries of a column are contiguous in column-major storage).
fn apply_left_transposed(m: &mut Mat, w: &Mat, j1: usize, cols: std::ops::Range<usize>) {
    match w.nrows() {
        2 => apply_left_transposed_k::<2>(m, w, j1, cols),
        3 => apply_left_transposed_k::<3>(m, w, j1, cols),
        4 => apply_left_transposed_k::<4>(m, w, j1, cols),
        k => unreachable!("swap_blocks only forms 2 × 2 … 4 × 4 transformations, not {k}"),
    }
}

/// `W` as a fixed-size array (row-major `wk[r][c] = W[(r, c)]`), for the unrolled loops.
fn small<const K: usize>(w: &Mat) -> [[f64; K]; K] {
    let mut wk = [[0.0; K]; K];
    for (r, row) in wk.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = w[(r, c)];
        }
    }
    wk
}

fn apply_left_transposed_k<const K: usize>(
    m: &mut Mat,
    w: &Mat,
    j1: usize,
    cols: std::ops::Range<usize>,
) {
    let wk = small::<K>(w);
    let ld = m.nrows();
    let s = m.as_mut_slice();
    for j in cols {
        let c: &mut [f64; K] = (&mut s[j * ld + j1..j * ld + j1 + K]).try_into().expect("K rows");
        let old = *c;
        for (i, ci) in c.iter_mut().enumerate() {
            let mut acc = 0.0;
            for r in 0..K {
                acc += wk[r][i] * old[r];
            }
            *ci = acc;
        }
    }
}

/// `M[0..rows, j1..j1+k] ← M[0..rows, j1..j1+k] W` for the small orthogonal `W`, in place.
fn apply_right(m: &mut Mat, w: &Mat, j1: usize, rows: usize) {
    match w.nrows() {
        2 => apply_right_k::<2>(m, w, j1, rows),
        3 => apply_right_k::<3>(m, w, j1, rows),
        4 => apply_right_k::<4>(m, w, j1, rows),
        k => unreachable!("swap_blocks only forms 2 × 2 … 4 × 4 transformations, not {k}"),
    }
}

fn apply_right_k<const K: usize>(m: &mut Mat, w: &Mat, j1: usize, rows: usize) {
    let wk = small::<K>(w);
    let ld = m.nrows();
    let mut it = m.as_mut_slice()[j1 * ld..(j1 + K) * ld].chunks_exact_mut(ld);
    let mut cols: [&mut [f64]; K] =
        std::array::from_fn(|_| it.next().expect("K columns").split_at_mut(rows).0);
    for r in 0..rows {
        let old: [f64; K] = std::array::from_fn(|c| cols[c][r]);
        for (c, col) in cols.iter_mut().enumerate() {
            let mut acc = 0.0;
            for i in 0..K {
                acc += old[i] * wk[i][c];
            }
            col[r] = acc;
        }
    }
}

/// Swaps the adjacent diagonal blocks `T11` (n1 × n1, at row `j1`) and `T22` (n2 × n2) of `t`
/// by an orthogonal similarity, updating `q` (cf. DLAEXC).
fn swap_blocks(
    t: &mut Mat,
    q: &mut Mat,
    j1: usize,
    n1: usize,
    n2: usize,
) -> Result<(), SchurError> {
    let n = t.nrows();
    let j2 = j1 + 1;
    if n1 == 1 && n2 == 1 {
        let t11 = t[(j1, j1)];
        let t22 = t[(j2, j2)];
        let (cs, sn) = francis::givens(t[(j1, j2)], t22 - t11);
        if j2 + 1 < n {
            francis::rot_rows(t, j1, j2, j2 + 1..n, cs, sn);
        }
        francis::rot_cols(t, j1, j2, 0..j1, cs, sn);
        t[(j1, j1)] = t22;
        t[(j2, j2)] = t11;
        let nq = q.nrows();
        francis::rot_cols(q, j1, j2, 0..nq, cs, sn);
        return Ok(());
    }
    let nd = n1 + n2;
    let d = t.view((j1, j1), (nd, nd)).clone_owned();
    let dnorm = d.amax();
    let thresh = (10.0 * EPS * dnorm).max(francis::SAFMIN / EPS);
    let t11 = d.view((0, 0), (n1, n1)).clone_owned();
    let t22 = d.view((n1, n1), (n2, n2)).clone_owned();
    let t12 = d.view((0, n1), (n1, n2)).clone_owned();
    let x = small_sylvester(&t11, &t22, &t12);
    // Columns of [−X; I] span the invariant subspace of D belonging to T22's eigenvalues.
    let mut m = Mat::zeros(nd, n2);
    for jj in 0..n2 {
        for ii in 0..n1 {
            m[(ii, jj)] = -x[(ii, jj)];
        }
        m[(n1 + jj, jj)] = 1.0;
    }
    // W = H1 H2 … from the Householder QR of M.
    let mut w = Mat::identity(nd, nd);
    for col in 0..n2 {
        let mut tail: Vec<f64> = (col + 1..nd).map(|r| m[(r, col)]).collect();
        let (beta, tau) = francis::householder(m[(col, col)], &mut tail);
        if tau == 0.0 {
            continue;
        }
        let mut v = vec![0.0; nd];
        v[col] = 1.0;
        v[col + 1..].copy_from_slice(&tail);
        m[(col, col)] = beta;
        for r in col + 1..nd {
            m[(r, col)] = 0.0;
        }
        for cc in col + 1..n2 {
            let s: f64 = (col..nd).map(|r| v[r] * m[(r, cc)]).sum::<f64>() * tau;
            for r in col..nd {
                m[(r, cc)] -= s * v[r];
            }
        }
        // w ← w H
        for r in 0..nd {
            let s: f64 = (col..nd).map(|cc| w[(r, cc)] * v[cc]).sum::<f64>() * tau;
            for cc in col..nd {
                w[(r, cc)] -= s * v[cc];
            }
        }
    }
    let mut dnew = w.transpose() * &d * &w;
    // Weak stability test: the (2,1) block (n1 × n2, rows n2.., cols ..n2) must vanish.
    let mut weak = 0.0_f64;
    for jj in 0..n2 {
        for ii in n2..nd {
            weak = weak.max(dnew[(ii, jj)].abs());
            dnew[(ii, jj)] = 0.0;
        }
    }
    if weak > thresh || !weak.is_finite() {
        return Err(SchurError::SwapRejected { row: j1, n1, n2, error: weak, threshold: thresh });
    }
    // Strong stability test (as DTGEX2's): the back-transformed matrix must reproduce D,
    // ‖W D' Wᵀ − D‖_F ≤ 20·ε·‖D‖_F.
    let strong = (&w * &dnew * w.transpose() - &d).norm();
    let thresh_strong = (20.0 * EPS * d.norm()).max(francis::SAFMIN / EPS);
    if strong > thresh_strong || !strong.is_finite() {
        return Err(SchurError::SwapRejected {
            row: j1,
            n1,
            n2,
            error: strong,
            threshold: thresh_strong,
        });
    }
    // Accept: apply W to the whole T and to Q.
    apply_left_transposed(t, &w, j1, j1..n);
    apply_right(t, &w, j1, j1 + nd);
    for jj in 0..n2 {
        for ii in n2..nd {
            t[(j1 + ii, j1 + jj)] = 0.0;
        }
    }
    // Exact zeros inside the new blocks where they are 1 × 1.
    if n2 == 1 {
        for ii in 1..nd {
            t[(j1 + ii, j1)] = 0.0;
        }
    }
    if n1 == 1 {
        t[(j1 + nd - 1, j1 + nd - 2)] = 0.0;
    }
    let nq = q.nrows();
    apply_right(q, &w, j1, nq);
    // Re-standardise the new 2 × 2 blocks.
    if n2 == 2 {
        francis::standardize_block(t, q, j1);
    }
    if n1 == 2 {
        francis::standardize_block(t, q, j1 + n2);
    }
    Ok(())
}

/// Moves the block at row `here` (size `bs`) up to row `target` by adjacent swaps
/// (cf. DTREXC with ILST < IFST), following a 2 × 2 block that splits into two 1 × 1 blocks.
fn move_up(
    t: &mut Mat,
    q: &mut Mat,
    mut here: usize,
    bs: usize,
    target: usize,
) -> Result<(), SchurError> {
    while here > target {
        let nbf =
            if here >= 2 && here - 2 >= target && t[(here - 1, here - 2)] != 0.0 { 2 } else { 1 };
        swap_blocks(t, q, here - nbf, nbf, bs)?;
        here -= nbf;
        if bs == 2 && t[(here + 1, here)] == 0.0 {
            // The complex pair became two real eigenvalues: move both.
            move_up(t, q, here, 1, target)?;
            return move_up(t, q, here + 1, 1, target + 1);
        }
    }
    Ok(())
}

pub(super) fn check_quasi_triangular(t: &Mat) -> Result<(), SchurError> {
    let n = t.nrows();
    if t.ncols() != n {
        return Err(SchurError::NotSquare(n, t.ncols()));
    }
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)] != 0.0 {
            if k + 2 < n && t[(k + 2, k + 1)] != 0.0 {
                return Err(SchurError::NotQuasiTriangular(k + 1));
            }
            k += 2;
        } else {
            k += 1;
        }
    }
    for j in 0..n {
        for i in j + 2..n {
            if t[(i, j)] != 0.0 {
                return Err(SchurError::NotQuasiTriangular(i));
            }
        }
    }
    Ok(())
}

/// Reorders a real Schur form so that the eigenvalues chosen by `select` come first
/// (cf. DTRSEN with JOB = 'N', COMPQ = 'V').
///
/// **Purpose**: given `A = Q T Qᵀ`, compute the orthogonal `Q̃ = Q W` and `T̃ = Wᵀ T W`
/// quasi-triangular with the selected eigenvalues in the leading `m × m` block; the first `m`
/// columns of `Q̃` are an orthonormal basis of the corresponding invariant subspace of `A`.
/// A complex pair is judged by its member with `im ≥ 0` and moves as a whole.
/// **Method**: DTRSEN's top-down scan with DTREXC/DLAEXC swaps (module documentation).
/// **Numerical aspects**: at most `O(n³)` flops, backward stable.
///
/// Returns `m`, the number of selected eigenvalues (a pair counts 2).
///
/// # Errors
/// [`SchurError::NotQuasiTriangular`] if `schur.t` is not in real Schur form;
/// [`SchurError::SwapRejected`] if a swap would be unstable (then `schur` holds a valid but
/// partially reordered decomposition).
pub fn reorder_schur(
    schur: &mut RealSchur,
    select: impl Fn(Complex<f64>) -> bool,
) -> Result<usize, SchurError> {
    check_quasi_triangular(&schur.t)?;
    let n = schur.t.nrows();
    let mut ks = 0;
    let mut k = 0;
    while k < n {
        let bs = block_size(&schur.t, k);
        let lambda = if bs == 2 {
            block_eigen_2x2(&schur.t, k).0
        } else {
            Complex::new(schur.t[(k, k)], 0.0)
        };
        if select(lambda) {
            if k > ks {
                move_up(&mut schur.t, &mut schur.q, k, bs, ks)?;
            }
            ks += bs;
        }
        k += bs;
    }
    Ok(ks)
}

/// Real Schur form with the eigenvalues in `region` first (cf. DGEES with SORT = 'S').
///
/// Returns the decomposition and the number of eigenvalues in the region (the leading
/// block's order).
///
/// # Errors
/// As [`real_schur`] and [`reorder_schur`].
pub fn ordered_schur(a: &Mat, region: Region) -> Result<(RealSchur, usize), SchurError> {
    let mut s = real_schur(a)?;
    let m = reorder_schur(&mut s, |l| region.contains(l))?;
    Ok((s, m))
}
