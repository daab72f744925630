//! Hessenberg reduction and the Francis double-shift QR iteration (cf. LAPACK DGEHD2/DORGHR,
//! DLAHQR, DLANV2, DLARFG, DLARTG).
//!
//! Purpose: compute `A = Z T Zᵀ` with `T` quasi-upper-triangular in standard form (1 × 1
//! blocks and 2 × 2 blocks `[a b; c a]` with `b·c < 0`, one per complex-conjugate pair) and
//! `Z` orthogonal.
//!
//! Method: Householder reduction to upper Hessenberg form with accumulation of the
//! reflectors (nalgebra's), then the small-bulge double-shift QR iteration of DLAHQR (LAPACK 3.12): the
//! conservative deflation criterion of Ahues & Tisseur, exceptional shifts every 10
//! iterations without deflation, at most `30·max(10, n)` iterations, and every converged 2 × 2
//! block standardised by DLANV2 (real-eigenvalue blocks split into two 1 × 1 blocks).
//!
//! References: G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed., 2013, §7.4–7.5
//! (Algorithm 7.5.2); E. Anderson et al., *LAPACK Users' Guide*, 3rd ed., SIAM 1999; M. Ahues,
//! F. Tisseur, "A new deflation criterion for the QR algorithm", LAWN 122, 1997.
//!
//! Numerical aspects: backward stable, `Z T Zᵀ = A + E` with `‖E‖ ≈ ε‖A‖`; about `25 n³`
//! flops with the Schur vectors.

use crate::linalg::{Mat, EPS};
use nalgebra::Complex;

/// Smallest positive normalised f64 (LAPACK's `DLAMCH('S')`).
pub(crate) const SAFMIN: f64 = f64::MIN_POSITIVE;

/// Generates an elementary reflector `H = I − τ v vᵀ`, `v = [1; x]`, with
/// `H [α; x] = [β; 0]` (cf. DLARFG). Overwrites `x` with the tail of `v`; returns `(β, τ)`.
pub(crate) fn householder(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let ssq: f64 = x.iter().map(|v| v * v).sum();
    let full = alpha * alpha + ssq;
    if ssq.is_finite() && ssq >= SSQ_MIN && full.is_finite() {
        // The common case: no overflow, no underflow, |β| ≥ sqrt(safmin/ε) ≫ safmin/ε,
        // so DLARFG's rescaling loop cannot trigger; one square root.
        let beta = -full.sqrt().copysign(alpha);
        let tau = (beta - alpha) / beta;
        let scal = 1.0 / (alpha - beta);
        x.iter_mut().for_each(|v| *v *= scal);
        return (beta, tau);
    }
    let mut xnorm = nrm2(x);
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let mut alpha = alpha;
    let mut beta = -nrm2(&[alpha, xnorm]).copysign(alpha);
    let rsafmn = EPS / SAFMIN;
    let safmn = SAFMIN / EPS;
    let mut knt = 0;
    if beta.abs() < safmn {
        // xnorm and beta may be inaccurate: scale x and recompute them.
        while beta.abs() < safmn && knt < 20 {
            knt += 1;
            x.iter_mut().for_each(|v| *v *= rsafmn);
            beta *= rsafmn;
            alpha *= rsafmn;
        }
        xnorm = nrm2(x);
        beta = -nrm2(&[alpha, xnorm]).copysign(alpha);
    }
    let tau = (beta - alpha) / beta;
    let scal = 1.0 / (alpha - beta);
    x.iter_mut().for_each(|v| *v *= scal);
    for _ in 0..knt {
        beta *= safmn;
    }
    (beta, tau)
}

/// Squares below this may have lost accuracy to underflow (`safmin/ε`, as DNRM2's
/// small-value threshold).
const SSQ_MIN: f64 = SAFMIN / EPS;

/// The Euclidean norm `sqrt(Σ xᵢ²)` (cf. DNRM2): the plain sum of squares when it neither
/// overflows nor comes near underflow (the hot path of the 3-element reflectors of the QR
/// sweeps, where libm's `hypot` cost a quarter of the time), otherwise the scaled
/// `hypot` accumulation.
fn nrm2(x: &[f64]) -> f64 {
    let ssq: f64 = x.iter().map(|v| v * v).sum();
    if ssq.is_finite() && ssq >= SSQ_MIN {
        ssq.sqrt()
    } else if x.iter().all(|&v| v == 0.0) {
        0.0
    } else {
        x.iter().fold(0.0_f64, |acc, &v| acc.hypot(v))
    }
}

/// Plane rotation `(c, s)` with `[c s; −s c] [f; g] = [r; 0]` (cf. DLARTG).
pub(crate) fn givens(f: f64, g: f64) -> (f64, f64) {
    if g == 0.0 {
        (1.0, 0.0)
    } else if f == 0.0 {
        (0.0, 1.0_f64.copysign(g))
    } else {
        let r = f.hypot(g).copysign(f);
        (f / r, g / r)
    }
}

/// Applies `[x; y] ← [c s; −s c] [x; y]` to rows `i`, `k` of `m`, columns `cols` (cf. DROT).
pub(crate) fn rot_rows(
    m: &mut Mat,
    i: usize,
    k: usize,
    cols: std::ops::Range<usize>,
    c: f64,
    s: f64,
) {
    for j in cols {
        let x = m[(i, j)];
        let y = m[(k, j)];
        m[(i, j)] = c * x + s * y;
        m[(k, j)] = c * y - s * x;
    }
}

/// Applies `[x y] ← [x y] [c −s; s c]` to columns `i`, `k` of `m`, rows `rows` (cf. DROT).
pub(crate) fn rot_cols(
    m: &mut Mat,
    i: usize,
    k: usize,
    rows: std::ops::Range<usize>,
    c: f64,
    s: f64,
) {
    for r in rows {
        let x = m[(r, i)];
        let y = m[(r, k)];
        m[(r, i)] = c * x + s * y;
        m[(r, k)] = c * y - s * x;
    }
}

/// Standardises the real 2 × 2 block `[a b; c d]` (cf. DLANV2): returns the rotation `(cs, sn)`
/// and the new block, with `[a b; c d]_old = R [a b; c d]_new Rᵀ`, `R = [cs −sn; sn cs]`.
/// On return either `c = 0` (real eigenvalues `a`, `d`) or `a = d` and `b·c < 0` (eigenvalues
/// `a ± i·sqrt(|b|)·sqrt(|c|)`).
pub(crate) fn standardize_2x2(a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], f64, f64) {
    const MULTPL: f64 = 4.0;
    let eps = EPS;
    // safmn2 = base^(int(log(safmin/eps)/log(base)/2)) = 2^-485 for f64.
    let safmn2 = 2.0_f64.powi(((SAFMIN / eps).log2() / 2.0) as i32);
    let safmx2 = 1.0 / safmn2;
    let (mut a, mut b, mut c, mut d) = (a, b, c, d);
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        // Swap rows and columns.
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= MULTPL * eps {
            // Real eigenvalues: compute a and d.
            z = p + (scale.sqrt() * z.sqrt()).copysign(p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            let tau = c.hypot(z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: make the diagonal elements equal.
            let mut count = 0;
            let mut sigma = b + c;
            let mut temp = temp;
            loop {
                count += 1;
                let scale = temp.abs().max(sigma.abs());
                if scale >= safmx2 {
                    sigma *= safmn2;
                    temp *= safmn2;
                    if count <= 20 {
                        continue;
                    }
                }
                if scale <= safmn2 {
                    sigma *= safmx2;
                    temp *= safmx2;
                    if count <= 20 {
                        continue;
                    }
                }
                break;
            }
            p = 0.5 * temp;
            let mut tau = sigma.hypot(temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * 1.0_f64.copysign(sigma);
            // [aa bb; cc dd] = [a b; c d] [cs −sn; sn cs]
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            // [a b; c d] = [cs sn; −sn cs] [aa bb; cc dd]
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // Real eigenvalues: reduce to upper triangular form.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = (sab * sac).copysign(c);
                        tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    ([a, b, c, d], cs, sn)
}

/// Standardises the 2 × 2 diagonal block of `t` at rows/columns `j`, `j + 1` and applies the
/// rotation to the rest of `t` and to the columns of `z`.
pub(crate) fn standardize_block(t: &mut Mat, z: &mut Mat, j: usize) {
    let n = t.nrows();
    let ([a, b, c, d], cs, sn) =
        standardize_2x2(t[(j, j)], t[(j, j + 1)], t[(j + 1, j)], t[(j + 1, j + 1)]);
    t[(j, j)] = a;
    t[(j, j + 1)] = b;
    t[(j + 1, j)] = c;
    t[(j + 1, j + 1)] = d;
    if j + 2 < n {
        rot_rows(t, j, j + 1, j + 2..n, cs, sn);
    }
    rot_cols(t, j, j + 1, 0..j, cs, sn);
    let nz = z.nrows();
    rot_cols(z, j, j + 1, 0..nz, cs, sn);
}

/// Householder reduction `A = Z H Zᵀ` to upper Hessenberg form (cf. DGEHRD + DORGHR), by
/// nalgebra's Householder Hessenberg decomposition (BLAS-2 kernels: 3–5× faster than an
/// element-wise loop). Overwrites `a` with `H` (exact zeros below the first subdiagonal) and
/// returns `Z`.
pub(crate) fn hessenberg(a: &mut Mat) -> Mat {
    let n = a.nrows();
    if n < 3 {
        return Mat::identity(n, n);
    }
    let (z, mut h) = if n >= BLOCKED_HESSENBERG_MIN {
        faer_hessenberg(a)
    } else {
        a.clone().hessenberg().unpack()
    };
    for j in 0..n {
        for i in j + 2..n {
            h[(i, j)] = 0.0;
        }
    }
    *a = h;
    z
}

/// From this order on, [`hessenberg`] uses faer's blocked reduction (BLAS-3 updates and a
/// blocked back-accumulation of `Z`): nalgebra's unblocked one ran memory-bound at n = 500
/// (a fifth of balanced truncation) and is the faster one only for small matrices.
const BLOCKED_HESSENBERG_MIN: usize = 128;

/// `(Z, H)` with `A = Z H Zᵀ` by faer's Householder Hessenberg reduction (cf. DGEHRD +
/// DORGHR, the way faer's own eigensolver forms `Z`). `H` has arbitrary entries below the
/// subdiagonal (the reflectors), cleared by the caller.
fn faer_hessenberg(a: &Mat) -> (Mat, Mat) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::{evd::hessenberg, householder};
    let n = a.nrows();
    let mut h = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n - 1, n - 1);
    let mut factor = faer::Mat::<f64>::zeros(bs, n - 1);
    let scratch =
        hessenberg::hessenberg_in_place_scratch::<f64>(n, bs, faer::Par::Seq, Default::default())
            .or(
                householder::apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(
                    n - 1,
                    bs,
                    n - 1,
                ),
            );
    let mut mem = MemBuffer::new(scratch);
    hessenberg::hessenberg_in_place(
        h.as_mut(),
        factor.as_mut(),
        faer::Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    );
    let mut z = faer::Mat::<f64>::identity(n, n);
    householder::apply_block_householder_sequence_on_the_right_in_place_with_conj(
        h.as_ref().submatrix(1, 0, n - 1, n - 1),
        factor.as_ref(),
        faer::Conj::No,
        z.as_mut().submatrix_mut(1, 1, n - 1, n - 1),
        faer::Par::Seq,
        MemStack::new(&mut mem),
    );
    (Mat::from_fn(n, n, |i, j| z[(i, j)]), Mat::from_fn(n, n, |i, j| h[(i, j)]))
}

/// Upper Hessenberg form `H` of `a` without the transformation (cf. DGEHRD): the
/// Householder reflectors are applied but not accumulated, for eigenvalue-only use.
pub(crate) fn hessenberg_only(a: &Mat) -> Mat {
    let n = a.nrows();
    if n < 3 {
        return a.clone();
    }
    let mut h = a.clone().hessenberg().unpack_h();
    for j in 0..n {
        for i in j + 2..n {
            h[(i, j)] = 0.0;
        }
    }
    h
}

/// Applies the 3-element reflector from the right to rows `rows` of columns `k..k+3` of the
/// column-major `m` with leading dimension `ld`: `M[:, k..k+3] ← M[:, k..k+3](I − τ v vᵀ)`,
/// `v = [1, v2, v3]`, `t = τ·v`.
fn reflect_columns3(
    m: &mut [f64],
    ld: usize,
    k: usize,
    rows: std::ops::Range<usize>,
    v: [f64; 2],
    t: [f64; 3],
) {
    let (head, rest) = m[k * ld..].split_at_mut(ld);
    let (mid, tail) = rest.split_at_mut(ld);
    let c0 = &mut head[rows.clone()];
    let c1 = &mut mid[rows.clone()];
    let c2 = &mut tail[rows];
    for ((x0, x1), x2) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
        let sum = *x0 + v[0] * *x1 + v[1] * *x2;
        *x0 -= sum * t[0];
        *x1 -= sum * t[1];
        *x2 -= sum * t[2];
    }
}

/// Francis double-shift QR iteration on an upper Hessenberg `h`, accumulating into `z`
/// (cf. DLAHQR with WANTT = WANTZ = true). On success `h` is in standard real Schur form
/// and `z ← z·Q`. On failure returns the iteration limit that was exhausted.
pub(crate) fn hessenberg_qr(h: &mut Mat, z: &mut Mat) -> Result<(), usize> {
    francis_qr(h, Some(z), true).map(|_| ())
}

/// The eigenvalues of an upper Hessenberg `h` by the Francis double-shift QR iteration
/// without Schur vectors or the full Schur form (cf. DLAHQR with WANTT = WANTZ = false):
/// each sweep only updates the active diagonal block, about a quarter of the work of
/// [`hessenberg_qr`]. The eigenvalues come in the order of the diagonal of the Schur form
/// (a complex pair as `re + i·im`, `re − i·im`, `im > 0`); `h` is overwritten. On failure
/// returns the iteration limit that was exhausted.
pub(crate) fn hessenberg_eigenvalues(h: &mut Mat) -> Result<Vec<Complex<f64>>, usize> {
    francis_qr(h, None, false)
}

/// Eigenvalues of a standardised 2 × 2 block `[a b; c d]` (DLANV2 output).
fn block_eigenvalues([a, b, c, d]: [f64; 4]) -> (Complex<f64>, Complex<f64>) {
    if c == 0.0 {
        (Complex::new(a, 0.0), Complex::new(d, 0.0))
    } else {
        let im = b.abs().sqrt() * c.abs().sqrt();
        (Complex::new(a, im), Complex::new(a, -im))
    }
}

/// DLAHQR: with `wantt` the whole of `h` is transformed (Schur form on return), otherwise
/// only the active block `l..=i` of each sweep; `z`, if given, accumulates the
/// transformations. Returns the eigenvalues in diagonal order.
fn francis_qr(
    h: &mut Mat,
    mut z: Option<&mut Mat>,
    wantt: bool,
) -> Result<Vec<Complex<f64>>, usize> {
    const DAT1: f64 = 0.75;
    const DAT2: f64 = -0.4375;
    const KEXSH: usize = 10;
    let n = h.nrows();
    let mut w = vec![Complex::new(0.0, 0.0); n];
    if n < 2 {
        if n == 1 {
            w[0] = Complex::new(h[(0, 0)], 0.0);
        }
        return Ok(w);
    }
    let nz = z.as_ref().map_or(0, |z| z.nrows());
    for j in 0..n.saturating_sub(3) {
        h[(j + 2, j)] = 0.0;
        h[(j + 3, j)] = 0.0;
    }
    if n >= 3 {
        h[(n - 1, n - 3)] = 0.0;
    }
    let ulp = EPS;
    let smlnum = SAFMIN * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    let mut kdefl = 0usize;
    let mut i = n - 1;
    loop {
        let mut l = 0usize;
        let mut converged = false;
        for _its in 0..=itmax {
            // Look for a single small subdiagonal element.
            let mut k = i;
            while k > l {
                let hkk1 = h[(k, k - 1)].abs();
                if hkk1 <= smlnum {
                    break;
                }
                let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
                if tst == 0.0 {
                    if k >= 2 {
                        tst += h[(k - 1, k - 2)].abs();
                    }
                    if k + 1 < n {
                        tst += h[(k + 1, k)].abs();
                    }
                }
                if hkk1 <= ulp * tst {
                    // Ahues & Tisseur's conservative deflation criterion.
                    let ab = hkk1.max(h[(k - 1, k)].abs());
                    let ba = hkk1.min(h[(k - 1, k)].abs());
                    let dkk = (h[(k - 1, k - 1)] - h[(k, k)]).abs();
                    let aa = h[(k, k)].abs().max(dkk);
                    let bb = h[(k, k)].abs().min(dkk);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[(l, l - 1)] = 0.0;
            }
            if l + 1 >= i {
                converged = true;
                break;
            }
            // The rows/columns a sweep must update: all of H for the Schur form, else
            // the active block.
            let (i1, i2) = if wantt { (0, n - 1) } else { (l, i) };
            kdefl += 1;
            // Shifts.
            let (h11, h12, h21, h22);
            if kdefl % (2 * KEXSH) == 0 {
                let s = h[(i, i - 1)].abs() + h[(i - 1, i - 2)].abs();
                h11 = DAT1 * s + h[(i, i)];
                h12 = DAT2 * s;
                h21 = s;
                h22 = h11;
            } else if kdefl % KEXSH == 0 {
                let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
                h11 = DAT1 * s + h[(l, l)];
                h12 = DAT2 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[(i - 1, i - 1)];
                h21 = h[(i, i - 1)];
                h12 = h[(i - 1, i)];
                h22 = h[(i, i)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                rt1r = 0.0;
                rt1i = 0.0;
                rt2r = 0.0;
                rt2i = 0.0;
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = (h11 + h22) / 2.0;
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    // Real shifts: use only the one closer to h22, twice.
                    let a1 = tr + rtdisc;
                    let a2 = tr - rtdisc;
                    let r = if (a1 - h22).abs() <= (a2 - h22).abs() { a1 * s } else { a2 * s };
                    rt1r = r;
                    rt2r = r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }
            // Look for two consecutive small subdiagonal elements.
            let mut m = i - 2;
            let mut v = [0.0_f64; 3];
            loop {
                let h21s = h[(m + 1, m)];
                let s = (h[(m, m)] - rt2r).abs() + rt2i.abs() + h21s.abs();
                let h21s = h[(m + 1, m)] / s;
                v[0] = h21s * h[(m, m + 1)] + (h[(m, m)] - rt1r) * ((h[(m, m)] - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v.iter_mut().for_each(|x| *x /= s);
                if m == l {
                    break;
                }
                let h00 = h[(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h01 = v[0].abs()
                    * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
                if h00 <= ulp * h01 {
                    break;
                }
                m -= 1;
            }
            // Double-shift QR sweep.
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    for (jj, vj) in v.iter_mut().enumerate().take(nr) {
                        *vj = h[(k + jj, k - 1)];
                    }
                }
                let (beta, t1) = householder(v[0], &mut v[1..nr]);
                v[0] = beta;
                if k > m {
                    h[(k, k - 1)] = beta;
                    h[(k + 1, k - 1)] = 0.0;
                    if k + 2 < i + 1 && nr == 3 {
                        h[(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    // Instead of h[k, k-1] = −h[k, k-1], to avoid a bug when v[1], v[2]
                    // underflow (LAPACK's comment).
                    h[(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    // Column-major storage: rows k..k+3 of column j are contiguous.
                    let hs = h.as_mut_slice();
                    for j in k..=i2 {
                        let c = &mut hs[j * n + k..j * n + k + 3];
                        let sum = c[0] + v2 * c[1] + v3 * c[2];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                        c[2] -= sum * t3;
                    }
                    reflect_columns3(hs, n, k, i1..(k + 3).min(i) + 1, [v2, v3], [t1, t2, t3]);
                    if let Some(z) = z.as_deref_mut() {
                        reflect_columns3(z.as_mut_slice(), nz, k, 0..nz, [v2, v3], [t1, t2, t3]);
                    }
                } else if nr == 2 {
                    for j in k..=i2 {
                        let sum = h[(k, j)] + v2 * h[(k + 1, j)];
                        h[(k, j)] -= sum * t1;
                        h[(k + 1, j)] -= sum * t2;
                    }
                    for j in i1..=i {
                        let sum = h[(j, k)] + v2 * h[(j, k + 1)];
                        h[(j, k)] -= sum * t1;
                        h[(j, k + 1)] -= sum * t2;
                    }
                    if let Some(z) = z.as_deref_mut() {
                        for j in 0..nz {
                            let sum = z[(j, k)] + v2 * z[(j, k + 1)];
                            z[(j, k)] -= sum * t1;
                            z[(j, k + 1)] -= sum * t2;
                        }
                    }
                }
            }
        }
        if !converged {
            return Err(itmax);
        }
        if l == i {
            w[i] = Complex::new(h[(i, i)], 0.0);
        } else {
            // A 2 × 2 block has split off: standardise it.
            let j = i - 1;
            let (block, cs, sn) =
                standardize_2x2(h[(j, j)], h[(j, j + 1)], h[(j + 1, j)], h[(j + 1, j + 1)]);
            (w[j], w[i]) = block_eigenvalues(block);
            h[(j, j)] = block[0];
            h[(j, j + 1)] = block[1];
            h[(j + 1, j)] = block[2];
            h[(j + 1, j + 1)] = block[3];
            if wantt {
                if j + 2 < n {
                    rot_rows(h, j, j + 1, j + 2..n, cs, sn);
                }
                rot_cols(h, j, j + 1, 0..j, cs, sn);
            }
            if let Some(z) = z.as_deref_mut() {
                rot_cols(z, j, j + 1, 0..nz, cs, sn);
            }
        }
        kdefl = 0;
        if l == 0 {
            break;
        }
        i = l - 1;
        if i == 0 {
            w[0] = Complex::new(h[(0, 0)], 0.0);
            break;
        }
    }
    Ok(w)
}
