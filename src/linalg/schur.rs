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

use crate::linalg::{Mat, EPS};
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

impl From<SchurError> for crate::Error {
    fn from(e: SchurError) -> Self {
        match e {
            SchurError::NotSquare(..) | SchurError::NonFinite { .. } => {
                crate::Error::input(e.to_string())
            }
            _ => crate::Error::Numerical(e.to_string()),
        }
    }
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
fn block_size(t: &Mat, k: usize) -> usize {
    if k + 1 < t.nrows() && t[(k + 1, k)] != 0.0 {
        2
    } else {
        1
    }
}

/// Eigenvalues of the 2 × 2 block of `t` at row `k` as `(re, im)` with `im ≥ 0` (one member
/// of the pair; `im = 0` if the block, unexpectedly, has real eigenvalues — then the larger).
fn block_eigen_2x2(t: &Mat, k: usize) -> (Complex<f64>, Complex<f64>) {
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
/// goes through [`real_schur`] first. This convenience form cannot fail: for a non-square
/// matrix, non-finite entries or a QR iteration that does not converge it returns NaN
/// values (as many as the smaller dimension) — use [`eigenvalues`] for a typed error.
pub fn schur_eigenvalues(t: &Mat) -> Vec<Complex<f64>> {
    let n = t.nrows().min(t.ncols());
    if t.nrows() == t.ncols() && check_quasi_triangular(t).is_ok() {
        return quasi_triangular_eigenvalues(t);
    }
    eigenvalues(t).unwrap_or_else(|_| vec![Complex::new(f64::NAN, f64::NAN); n])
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

fn check_quasi_triangular(t: &Mat) -> Result<(), SchurError> {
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// SplitMix64 (Steele, Lea, Flood 2014): a small deterministic generator for test data.
    pub(crate) struct SplitMix64(pub u64);

    impl SplitMix64 {
        pub(crate) fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        /// Uniform in [−1, 1).
        pub(crate) fn uniform(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
        pub(crate) fn matrix(&mut self, r: usize, c: usize) -> Mat {
            Mat::from_fn(r, c, |_, _| self.uniform())
        }
        /// A random orthogonal matrix (Q factor of a random matrix).
        pub(crate) fn orthogonal(&mut self, n: usize) -> Mat {
            self.matrix(n, n).qr().q()
        }
    }

    thread_local! {
        /// (case, n, reconstruction, orthogonality) of every checked decomposition, for the
        /// `measure` report.
        static LOG: std::cell::RefCell<Vec<(String, usize, f64, f64)>> =
            const { std::cell::RefCell::new(Vec::new()) };
    }

    /// Run by hand: `cargo test --lib linalg::schur::tests::measure -- --ignored --nocapture`
    /// prints the worst backward errors (in units of n·ε) of every test case.
    #[test]
    #[ignore]
    fn measure() {
        random_matrices_reconstruct_and_reorder();
        large_random_n100_n200();
        clustered_repeated_and_defective();
        eigenvalues_near_the_boundaries();
        graded_and_badly_scaled();
        special_structures();
        let log = LOG.with(|l| l.borrow().clone());
        let mut worst: Vec<(String, usize, f64, f64)> = Vec::new();
        for (what, n, rec, orth) in log {
            let key = what.split(" (").next().unwrap().to_string();
            match worst.iter_mut().find(|w| w.0 == key) {
                Some(w) => {
                    w.1 = w.1.max(n);
                    w.2 = w.2.max(rec);
                    w.3 = w.3.max(orth);
                }
                None => worst.push((key, n, rec, orth)),
            }
        }
        for (what, n, rec, orth) in worst {
            println!("{what:<28} n≤{n:<4} ‖QTQᵀ−A‖/‖A‖ ≤ {rec:5.2} n·ε   ‖QᵀQ−I‖ ≤ {orth:5.2} n·ε");
        }
        for n in [40, 200] {
            let a = SplitMix64(77).matrix(n, n);
            let t0 = std::time::Instant::now();
            let mut h = a.clone();
            let mut z = francis::hessenberg(&mut h);
            let t1 = t0.elapsed().as_secs_f64() * 1e3;
            francis::hessenberg_qr(&mut h, &mut z).unwrap();
            let t2 = t0.elapsed().as_secs_f64() * 1e3;
            let mut s = RealSchur { t: h, q: z };
            let m = reorder_schur(&mut s, |l| l.re < 0.0).unwrap();
            let t3 = t0.elapsed().as_secs_f64() * 1e3;
            println!(
                "n={n}: Hessenberg {t1:.2} ms, QR {:.2} ms, reorder {:.2} ms ({m} selected)",
                t2 - t1,
                t3 - t2
            );
        }
    }

    /// (‖Q T Qᵀ − A‖_F / ‖A‖_F, ‖QᵀQ − I‖_F), in units of n·ε.
    fn errors(a: &Mat, s: &RealSchur) -> (f64, f64) {
        let n = a.nrows();
        let ne = n as f64 * EPS;
        // Frobenius norms computed after scaling by the largest entry (no underflow of the
        // squares for tiny matrices).
        let fro = |m: &Mat| {
            let s = m.amax();
            if s == 0.0 {
                0.0
            } else {
                s * (m / s).norm()
            }
        };
        let rec = fro(&(&s.q * &s.t * s.q.transpose() - a)) / fro(a).max(f64::MIN_POSITIVE);
        let orth = fro(&(s.q.transpose() * &s.q - Mat::identity(n, n)));
        (rec / ne, orth / ne)
    }

    /// Checks standard real Schur form: zeros below the subdiagonal, no two consecutive
    /// nonzero subdiagonal entries, every 2 × 2 block `[a b; c a]` with `b·c < 0`.
    fn assert_standard(t: &Mat) {
        let n = t.nrows();
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(t[(i, j)], 0.0, "entry ({i},{j}) below the subdiagonal");
            }
        }
        let mut k = 0;
        while k < n {
            if k + 1 < n && t[(k + 1, k)] != 0.0 {
                assert!(k + 2 >= n || t[(k + 2, k + 1)] == 0.0, "consecutive subdiagonals at {k}");
                assert_eq!(t[(k, k)], t[(k + 1, k + 1)], "2x2 block at {k} not standardised");
                assert!(t[(k, k + 1)] * t[(k + 1, k)] < 0.0, "2x2 block at {k} has real eigs");
                k += 2;
            } else {
                k += 1;
            }
        }
    }

    /// Asserts the backward-error bounds of the acceptance criteria (10·n·ε).
    fn assert_schur(a: &Mat, s: &RealSchur, what: &str) {
        let (rec, orth) = errors(a, s);
        LOG.with(|l| l.borrow_mut().push((what.to_string(), a.nrows(), rec, orth)));
        assert!(rec <= 10.0, "{what}: reconstruction {rec:.2} n·ε‖A‖ > 10");
        assert!(orth <= 10.0, "{what}: orthogonality {orth:.2} n·ε > 10");
        assert_standard(&s.t);
    }

    /// Reorders with `select`, checks the invariants and that exactly the selected
    /// eigenvalues (judged on the unordered form) lead.
    fn assert_reorder(a: &Mat, select: impl Fn(Complex<f64>) -> bool + Copy, what: &str) -> usize {
        let mut s = real_schur(a).unwrap();
        assert_schur(a, &s, what);
        let before = s.eigenvalues();
        let expected = before.iter().filter(|l| select(Complex::new(l.re, l.im.abs()))).count();
        let m = reorder_schur(&mut s, select).unwrap();
        assert_eq!(m, expected, "{what}: count of selected eigenvalues");
        assert_schur(a, &s, &format!("{what} (reordered)"));
        let after = s.eigenvalues();
        for (i, l) in after.iter().enumerate() {
            let sel = select(Complex::new(l.re, l.im.abs()));
            assert_eq!(sel, i < m, "{what}: eigenvalue {i} = {l} on the wrong side (m = {m})");
        }
        // The leading block is not coupled to the rest: T[m.., ..m] = 0.
        if m > 0 && m < a.nrows() {
            assert_eq!(s.t[(m, m - 1)], 0.0, "{what}: leading block not closed");
        }
        m
    }

    /// Checks that every value of [`eigenvalues`] is an eigenvalue of a nearby matrix:
    /// `σ_min(A − λI) ≤ 10·n·ε·‖A‖_F` (the backward error of the acceptance criteria), that
    /// complex values come in conjugate pairs and that their sum is the trace.
    fn assert_eigenvalues_backward_stable(a: &Mat, what: &str) {
        let n = a.nrows();
        let ev = eigenvalues(a).unwrap();
        assert_eq!(ev.len(), n, "{what}");
        let anorm = a.norm().max(f64::MIN_POSITIVE);
        let ac = a.map(|x| Complex::new(x, 0.0));
        for (k, &l) in ev.iter().enumerate() {
            let shifted = &ac - nalgebra::DMatrix::<Complex<f64>>::identity(n, n) * l;
            let smin = shifted.singular_values().min();
            assert!(
                smin <= 10.0 * n as f64 * EPS * anorm,
                "{what}: eigenvalue {k} = {l}: σ_min(A − λI) = {smin:e} (‖A‖_F = {anorm:e})"
            );
            if l.im > 0.0 {
                assert_eq!(ev[k + 1], l.conj(), "{what}: pair at {k}");
            }
        }
        let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
        let sum: f64 = ev.iter().map(|l| l.re).sum();
        assert!((trace - sum).abs() <= 10.0 * (n * n) as f64 * EPS * anorm, "{what}: trace");
    }

    #[test]
    fn eigenvalues_only_path_is_backward_stable() {
        let mut rng = SplitMix64(11);
        for &n in &[1usize, 2, 3, 4, 7, 16, 40, 100] {
            assert_eigenvalues_backward_stable(&rng.matrix(n, n), &format!("random n={n}"));
        }
        // A Hamiltonian (the H∞-norm use case) with eigenvalues near the imaginary axis.
        let h = 30;
        let a = rng.matrix(h, h) - Mat::identity(h, h) * 2.0;
        let b = rng.matrix(h, 2);
        let c = rng.matrix(2, h);
        let mut m = Mat::zeros(2 * h, 2 * h);
        m.view_mut((0, 0), (h, h)).copy_from(&a);
        m.view_mut((0, h), (h, h)).copy_from(&(-(&b * b.transpose()) * 100.0));
        m.view_mut((h, 0), (h, h)).copy_from(&(c.transpose() * &c));
        m.view_mut((h, h), (h, h)).copy_from(&(-a.transpose()));
        assert_eigenvalues_backward_stable(&m, "Hamiltonian 2n=60");
        // A Jordan block (defective) and a graded matrix.
        let mut j = Mat::identity(6, 6) * -1.0;
        for k in 0..5 {
            j[(k, k + 1)] = 1.0;
        }
        assert_eigenvalues_backward_stable(&j, "Jordan block");
        let g = Mat::from_fn(12, 12, |r, c| rng.uniform() * 10f64.powi(r as i32 - c as i32));
        assert_eigenvalues_backward_stable(&g, "graded");
    }

    #[test]
    fn random_matrices_reconstruct_and_reorder() {
        let mut rng = SplitMix64(1);
        for &n in &[1usize, 2, 3, 4, 5, 8, 13, 30, 64] {
            for _ in 0..3 {
                let a = rng.matrix(n, n);
                assert_reorder(&a, |l| l.re < 0.0, &format!("random n={n} lhp"));
                assert_reorder(&a, |l| l.norm() < 0.5, &format!("random n={n} disk"));
                assert_reorder(&a, |l| l.im == 0.0, &format!("random n={n} real first"));
            }
        }
    }

    #[test]
    fn large_random_n100_n200() {
        let mut rng = SplitMix64(7);
        for &n in &[100usize, 200] {
            let a = rng.matrix(n, n);
            assert_reorder(&a, |l| l.re < 0.0, &format!("random n={n}"));
        }
        // A 200 × 200 Hamiltonian [A −G; −Q −Aᵀ]: eigenvalues in ±λ pairs, the stable half
        // interleaved with the unstable one (the Riccati use case, maximal number of swaps).
        let h = 100;
        let a = rng.matrix(h, h);
        let b = rng.matrix(h, 10);
        let c = rng.matrix(10, h);
        let mut m = Mat::zeros(2 * h, 2 * h);
        m.view_mut((0, 0), (h, h)).copy_from(&a);
        m.view_mut((0, h), (h, h)).copy_from(&(-(&b * b.transpose())));
        m.view_mut((h, 0), (h, h)).copy_from(&(-(c.transpose() * &c)));
        m.view_mut((h, h), (h, h)).copy_from(&(-a.transpose()));
        assert_eq!(assert_reorder(&m, |l| l.re < 0.0, "Hamiltonian n=200"), h);
    }

    #[test]
    fn clustered_repeated_and_defective() {
        let mut rng = SplitMix64(3);
        let n = 40;
        let u = rng.orthogonal(n);
        // Clustered: eigenvalues 1 + k·1e-10 and −1 + k·1e-10, plus coupling above.
        let mut t = Mat::zeros(n, n);
        for k in 0..n {
            let base = if k % 2 == 0 { 1.0 } else { -1.0 };
            t[(k, k)] = base + k as f64 * 1e-10;
            for j in k + 1..n {
                t[(k, j)] = rng.uniform();
            }
        }
        let a = &u * &t * u.transpose();
        assert_reorder(&a, |l| l.re < 0.0, "clustered");
        // Repeated: eigenvalue 2 twenty times, −3 twenty times (diagonalisable).
        let mut d = Mat::zeros(n, n);
        for k in 0..n {
            d[(k, k)] = if k < 20 { 2.0 } else { -3.0 };
        }
        let a = &u * &d * u.transpose();
        assert_eq!(assert_reorder(&a, |l| l.re < 0.0, "repeated"), 20);
        // Defective: Jordan blocks J_10(0.5) and J_10(−0.5), and J_20(0) perturbed.
        let mut j = Mat::zeros(n, n);
        for k in 0..n {
            j[(k, k)] = if k < 10 {
                0.5
            } else if k < 20 {
                -0.5
            } else {
                0.0
            };
            if k + 1 < n && k != 9 && k != 19 {
                j[(k, k + 1)] = 1.0;
            }
        }
        let a = &u * &j * u.transpose();
        let s = real_schur(&a).unwrap();
        assert_schur(&a, &s, "defective");
        // Eigenvalues of J_10(±0.5) spread by ~ε^(1/10) ≈ 0.03: the halves stay separated.
        assert_eq!(assert_reorder(&a, |l| l.re < -0.25, "defective"), 10);
    }

    #[test]
    fn eigenvalues_near_the_boundaries() {
        // Distinct eigenvalues within 1e-8 of the imaginary axis and of the unit circle, with
        // random coupling above the diagonal, hidden by a random orthogonal similarity. Their
        // condition numbers are O(1), so the computed ones are within ~1e-14 of the exact
        // ones and each must land on the correct side.
        let mut rng = SplitMix64(11);
        let d = 1e-8;
        let mut blocks: Vec<(f64, f64)> =
            vec![(1.0 + d, 0.0), (-(1.0 - d), 0.0), (-d, 0.0), (0.5, 0.0)];
        for k in 0..6 {
            let sign = if k % 2 == 0 { -1.0 } else { 1.0 };
            blocks.push((sign * d, 2.0 + 3.0 * k as f64)); // near the axis
            let r = 1.0 + sign * d;
            let th = 0.3 + 0.4 * k as f64;
            blocks.push((r * th.cos(), r * th.sin())); // near the circle
        }
        let n: usize = blocks.iter().map(|b| if b.1 == 0.0 { 1 } else { 2 }).sum();
        let mut t = Mat::zeros(n, n);
        let (mut lhp, mut disk, mut k) = (0, 0, 0);
        for &(re, im) in &blocks {
            let mult = if im == 0.0 { 1 } else { 2 };
            if re < 0.0 {
                lhp += mult;
            }
            if re.hypot(im) < 1.0 {
                disk += mult;
            }
            t[(k, k)] = re;
            if im != 0.0 {
                t[(k + 1, k + 1)] = re;
                t[(k, k + 1)] = im;
                t[(k + 1, k)] = -im;
            }
            k += mult;
        }
        for i in 0..n {
            for j in i + 2..n {
                t[(i, j)] = 0.1 * rng.uniform();
            }
        }
        let u = rng.orthogonal(n);
        let a = &u * &t * u.transpose();
        let (s, m) = ordered_schur(&a, Region::OpenLeftHalfPlane).unwrap();
        assert_schur(&a, &s, "near axis");
        assert_eq!(m, lhp, "near the imaginary axis");
        assert!(s.eigenvalues()[..m].iter().all(|l| l.re < 0.0));
        let (s, m) = ordered_schur(&a, Region::InsideUnitDisk).unwrap();
        assert_schur(&a, &s, "near circle");
        assert_eq!(m, disk, "near the unit circle");
        assert!(s.eigenvalues()[..m].iter().all(|l| l.norm() < 1.0));
        assert_reorder(&a, |l| l.re < 0.0, "near axis (generic check)");
        assert_reorder(&a, |l| l.norm() < 1.0, "near circle (generic check)");
    }

    #[test]
    fn graded_and_badly_scaled() {
        let mut rng = SplitMix64(5);
        let n = 30;
        let r = rng.matrix(n, n);
        // Graded: a_ij = r_ij · 10^(i−j)/2 … spans 30 orders of magnitude.
        let g = Mat::from_fn(n, n, |i, j| r[(i, j)] * 10f64.powf((j as f64 - i as f64) / 2.0));
        assert_reorder(&g, |l| l.re < 0.0, "graded");
        let scaled = &r * 1e150;
        assert_reorder(&scaled, |l| l.re < 0.0, "scaled 1e150");
        let tiny = &r * 1e-150;
        assert_reorder(&tiny, |l| l.re < 0.0, "scaled 1e-150");
    }

    #[test]
    fn special_structures() {
        let n = 12;
        // Zero, identity, already triangular, a 2 × 2 with real eigenvalues, companion.
        let zero = Mat::zeros(n, n);
        let s = real_schur(&zero).unwrap();
        assert_eq!(s.t, zero);
        let id = Mat::identity(n, n);
        assert_reorder(&id, |l| l.re > 0.0, "identity");
        let a2 = Mat::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]);
        let s = real_schur(&a2).unwrap();
        assert_schur(&a2, &s, "2x2 real");
        assert_eq!(s.t[(1, 0)], 0.0);
        // Companion of (x − 1)(x − 2)…(x − 10): ill-conditioned eigenvalues, real.
        let mut poly = vec![1.0];
        for r in 1..=10 {
            let mut next = vec![0.0; poly.len() + 1];
            for (i, &c) in poly.iter().enumerate() {
                next[i] += c;
                next[i + 1] -= r as f64 * c;
            }
            poly = next;
        }
        let m = 10;
        let mut c = Mat::zeros(m, m);
        for j in 0..m {
            c[(0, j)] = -poly[j + 1];
        }
        for i in 1..m {
            c[(i, i - 1)] = 1.0;
        }
        assert_eq!(assert_reorder(&c, |l| l.re < 5.5, "companion"), 5);
        // Rotation generator: purely imaginary pairs.
        let mut rot = Mat::zeros(4, 4);
        rot[(0, 1)] = 1.0;
        rot[(1, 0)] = -1.0;
        rot[(2, 3)] = 3.0;
        rot[(3, 2)] = -3.0;
        let s = real_schur(&rot).unwrap();
        let ev = s.eigenvalues();
        assert!(ev.iter().all(|l| l.re.abs() < 1e-15));
        assert_eq!(assert_reorder(&rot, |l| l.im > 2.0, "rotations"), 2);
    }

    #[test]
    fn schur_eigenvalues_of_general_and_triangular_matrices() {
        let a = Mat::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -6.0, -11.0, -6.0]);
        // Companion of (s + 1)(s + 2)(s + 3).
        let mut ev: Vec<f64> = schur_eigenvalues(&a).iter().map(|l| l.re).collect();
        ev.sort_by(f64::total_cmp);
        for (l, e) in ev.iter().zip([-3.0, -2.0, -1.0]) {
            assert!((l - e).abs() < 1e-13, "{l} vs {e}");
        }
        let s = real_schur(&a).unwrap();
        assert_eq!(schur_eigenvalues(&s.t), s.eigenvalues());
        assert!(schur_eigenvalues(&Mat::from_element(2, 2, f64::NAN))
            .iter()
            .all(|l| l.re.is_nan()));
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let a = Mat::zeros(2, 3);
        assert_eq!(real_schur(&a).unwrap_err(), SchurError::NotSquare(2, 3));
        let mut b = Mat::identity(3, 3);
        b[(1, 2)] = f64::NAN;
        assert!(matches!(real_schur(&b), Err(SchurError::NonFinite { row: 1, col: 2, .. })));
        let mut s = RealSchur { t: Mat::from_element(3, 3, 1.0), q: Mat::identity(3, 3) };
        assert!(matches!(reorder_schur(&mut s, |_| true), Err(SchurError::NotQuasiTriangular(_))));
    }
}
