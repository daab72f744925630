//! Interconnections of state-space systems: series, parallel, feedback, append (block
//! diagonal) and the lower linear fractional transformation `Fl(P, K)`.
//!
//! All operands must share the time base. Each result is a realisation whose state is the
//! concatenation of the operands' states (first operand first); no states are removed
//! (use [`crate::lti::minreal::minreal`] for that).

use crate::linalg::{Mat, EPS};
use crate::lti::{LtiError, StateSpace};

/// Why an interconnection cannot be formed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConnectError {
    /// The operands do not fit together (dimensions or time bases).
    #[error(transparent)]
    Lti(#[from] LtiError),
    /// The algebraic loop through the feed-through matrices is singular: `what` (e.g.
    /// `I − D22·Dk`) has reciprocal condition number `rcond` (1-norm) below ε.
    #[error("the algebraic loop is ill-posed: {what} is singular (rcond = {rcond:e})")]
    IllPosedLoop {
        /// The matrix that must be inverted.
        what: &'static str,
        /// Its reciprocal 1-norm condition number (0 if exactly singular).
        rcond: f64,
    },
    /// The feedback sign is not +1 or −1.
    #[error("feedback sign: expected +1 or −1, found {0}")]
    BadSign(f64),
}

fn same_time(g1: &StateSpace, g2: &StateSpace) -> Result<(), ConnectError> {
    if g1.time != g2.time {
        return Err(LtiError::TimeBase(g1.time, g2.time).into());
    }
    Ok(())
}

fn dim_error(what: &str, expected: String, found: String) -> ConnectError {
    LtiError::Dimension { what: what.to_string(), expected, found }.into()
}

/// Block matrix `[m11 m12; m21 m22]` (blocks of matching sizes).
pub(crate) fn block2(m11: &Mat, m12: &Mat, m21: &Mat, m22: &Mat) -> Mat {
    let (r1, c1) = m11.shape();
    let (r2, c2) = m22.shape();
    let mut m = Mat::zeros(r1 + r2, c1 + c2);
    m.view_mut((0, 0), (r1, c1)).copy_from(m11);
    m.view_mut((0, c1), (r1, c2)).copy_from(m12);
    m.view_mut((r1, 0), (r2, c1)).copy_from(m21);
    m.view_mut((r1, c1), (r2, c2)).copy_from(m22);
    m
}

/// Stacks `[top; bottom]`.
pub(crate) fn vstack(top: &Mat, bottom: &Mat) -> Mat {
    let mut m = Mat::zeros(top.nrows() + bottom.nrows(), top.ncols());
    m.view_mut((0, 0), top.shape()).copy_from(top);
    m.view_mut((top.nrows(), 0), bottom.shape()).copy_from(bottom);
    m
}

/// Joins `[left, right]`.
pub(crate) fn hstack(left: &Mat, right: &Mat) -> Mat {
    let mut m = Mat::zeros(left.nrows(), left.ncols() + right.ncols());
    m.view_mut((0, 0), left.shape()).copy_from(left);
    m.view_mut((0, left.ncols()), right.shape()).copy_from(right);
    m
}

/// The inverse of a square matrix with its reciprocal 1-norm condition number
/// `rcond = 1/(‖M‖₁‖M⁻¹‖₁)`, by LU with partial pivoting (cf. LAPACK DGETRF/DGETRI; the
/// condition number is computed exactly from the inverse rather than estimated as DGECON
/// does). `Err(rcond)` when `rcond < ε` (numerically singular).
pub(crate) fn inverse_rcond(m: &Mat) -> Result<(Mat, f64), f64> {
    let n = m.nrows();
    if n == 0 {
        return Ok((Mat::zeros(0, 0), 1.0));
    }
    let norm1 = |x: &Mat| {
        x.column_iter().map(|c| c.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max)
    };
    let inv = m.clone().lu().try_inverse().ok_or(0.0)?;
    let rcond = 1.0 / (norm1(m) * norm1(&inv));
    if rcond.is_nan() || rcond < EPS {
        return Err(if rcond.is_finite() { rcond } else { 0.0 });
    }
    Ok((inv, rcond))
}

/// Series connection `y = G2(G1(u))` (G2 after G1; transfer matrix `G2·G1`).
///
/// # Purpose
/// With `Gi = (Ai, Bi, Ci, Di)` and `p1 = m2`, returns the (n1 + n2)-state system
///
/// `A = [A1 0; B2C1 A2]`, `B = [B1; B2D1]`, `C = [D2C1 C2]`, `D = D2D1`.
///
/// # Errors
/// [`LtiError::Dimension`] if G1's outputs do not match G2's inputs; [`LtiError::TimeBase`]
/// if the time bases differ. Cost O((n1 + n2)²·max(m, p)). Cf. SLICOT AB05MD.
pub fn series(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace, ConnectError> {
    same_time(g1, g2)?;
    if g1.noutputs() != g2.ninputs() {
        return Err(dim_error(
            "series: inputs of the second system",
            format!("{} (outputs of the first)", g1.noutputs()),
            g2.ninputs().to_string(),
        ));
    }
    let (n1, n2) = (g1.nstates(), g2.nstates());
    let a = block2(&g1.a, &Mat::zeros(n1, n2), &(&g2.b * &g1.c), &g2.a);
    let b = vstack(&g1.b, &(&g2.b * &g1.d));
    let c = hstack(&(&g2.d * &g1.c), &g2.c);
    let d = &g2.d * &g1.d;
    Ok(StateSpace::new(a, b, c, d, g1.time)?)
}

/// Parallel connection `y = G1 u + G2 u` (transfer matrix `G1 + G2`).
///
/// `A = diag(A1, A2)`, `B = [B1; B2]`, `C = [C1 C2]`, `D = D1 + D2`. Cf. SLICOT AB05PD.
///
/// # Errors
/// [`LtiError::Dimension`] unless both have the same inputs and outputs;
/// [`LtiError::TimeBase`] if the time bases differ.
pub fn parallel(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace, ConnectError> {
    same_time(g1, g2)?;
    if g1.d.shape() != g2.d.shape() {
        return Err(dim_error(
            "parallel: outputs × inputs of the second system",
            format!("{} × {}", g1.noutputs(), g1.ninputs()),
            format!("{} × {}", g2.noutputs(), g2.ninputs()),
        ));
    }
    let (n1, n2) = (g1.nstates(), g2.nstates());
    let a = block2(&g1.a, &Mat::zeros(n1, n2), &Mat::zeros(n2, n1), &g2.a);
    let b = vstack(&g1.b, &g2.b);
    let c = hstack(&g1.c, &g2.c);
    let d = &g1.d + &g2.d;
    Ok(StateSpace::new(a, b, c, d, g1.time)?)
}

/// Block-diagonal append: inputs `[u1; u2]`, outputs `[y1; y2]`, transfer `diag(G1, G2)`.
///
/// `A = diag(A1, A2)`, `B = diag(B1, B2)`, `C = diag(C1, C2)`, `D = diag(D1, D2)`.
/// Cf. SLICOT AB05QD.
///
/// # Errors
/// [`LtiError::TimeBase`] if the time bases differ.
pub fn append(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace, ConnectError> {
    same_time(g1, g2)?;
    let (n1, n2) = (g1.nstates(), g2.nstates());
    let (p1, m1) = g1.d.shape();
    let (p2, m2) = g2.d.shape();
    let a = block2(&g1.a, &Mat::zeros(n1, n2), &Mat::zeros(n2, n1), &g2.a);
    let b = block2(&g1.b, &Mat::zeros(n1, m2), &Mat::zeros(n2, m1), &g2.b);
    let c = block2(&g1.c, &Mat::zeros(p1, n2), &Mat::zeros(p2, n1), &g2.c);
    let d = block2(&g1.d, &Mat::zeros(p1, m2), &Mat::zeros(p2, m1), &g2.d);
    Ok(StateSpace::new(a, b, c, d, g1.time)?)
}

/// Feedback connection: `y = G u`, `u = r + sign·K y`; returns the system from r to y.
///
/// # Purpose
/// For `sign = −1` (negative feedback) the transfer matrix is `(I + G K)⁻¹ G`; for SISO
/// `G/(1 + GK)`. G is p × m, K is m × p.
///
/// # Method
/// With `E = (I − sign·D_K D_G)⁻¹` (m × m), the loop gives `u = E r + F x`, where
/// `F = sign·E [D_K C_G, C_K]` and `x = [x_G; x_K]`. With the open-loop matrices
/// `A_o = [A_G 0; B_K C_G A_K]`, `B_o = [B_G; B_K D_G]`, `C_o = [C_G 0]`, the closed loop is
/// `A = A_o + B_o F`, `B = B_o E`, `C = C_o + D_G F`, `D = D_G E`. Cf. SLICOT AB05ND.
///
/// # Numerical aspects
/// One m × m inverse; its reciprocal condition number is checked.
///
/// # Errors
/// [`ConnectError::BadSign`] unless sign is ±1; [`LtiError::Dimension`] if K is not m × p;
/// [`LtiError::TimeBase`] if the time bases differ; [`ConnectError::IllPosedLoop`] if
/// `I − sign·D_K D_G` is singular (rcond < ε).
pub fn feedback(g: &StateSpace, k: &StateSpace, sign: f64) -> Result<StateSpace, ConnectError> {
    if sign != 1.0 && sign != -1.0 {
        return Err(ConnectError::BadSign(sign));
    }
    same_time(g, k)?;
    let (p, m) = g.d.shape();
    if k.d.shape() != (m, p) {
        return Err(dim_error(
            "feedback: outputs × inputs of the feedback system",
            format!("{m} × {p}"),
            format!("{} × {}", k.noutputs(), k.ninputs()),
        ));
    }
    let (ng, nk) = (g.nstates(), k.nstates());
    let loop_matrix = Mat::identity(m, m) - sign * (&k.d * &g.d);
    let (e, _) = inverse_rcond(&loop_matrix)
        .map_err(|rcond| ConnectError::IllPosedLoop { what: "I − sign·D_K·D_G", rcond })?;
    let f = sign * &e * hstack(&(&k.d * &g.c), &k.c);
    let a_o = block2(&g.a, &Mat::zeros(ng, nk), &(&k.b * &g.c), &k.a);
    let b_o = vstack(&g.b, &(&k.b * &g.d));
    let c_o = hstack(&g.c, &Mat::zeros(p, nk));
    let a = a_o + &b_o * &f;
    let b = &b_o * &e;
    let c = c_o + &g.d * &f;
    let d = &g.d * &e;
    Ok(StateSpace::new(a, b, c, d, g.time)?)
}

/// Lower linear fractional transformation `Fl(P, K)`: the plant P with its last `ncon`
/// inputs driven by `u = K y`, where y are its last `nmeas` outputs (pipeline.md).
///
/// # Purpose
/// Partition `P = [P11 P12; P21 P22]` with inputs `[w; u]` (`m − ncon`, `ncon`) and outputs
/// `[z; y]` (`p − nmeas`, `nmeas`); K has `nmeas` inputs and `ncon` outputs. Returns the
/// system from w to z,
///
/// `Fl(P, K) = P11 + P12 K (I − P22 K)⁻¹ P21`.
///
/// # Method
/// With `R = (I − D22 Dk)⁻¹` (nmeas × nmeas) and the state `X = [x; xk]`, the loop gives
/// `y = Yx X + Yw w` with `Yx = R [C2, D22 Ck]`, `Yw = R D21`, and `u = Ux X + Uw w` with
/// `Ux = [0, Ck] + Dk Yx`, `Uw = Dk Yw`. Then `A = diag(A, Ak) + [B2; 0] Ux + [0; Bk] Yx`,
/// `B = [B1; 0] + [B2; 0] Uw + [0; Bk] Yw`, `C = [C1 0] + D12 Ux`, `D = D11 + D12 Uw`.
/// Cf. SLICOT SB10LD (closed loop of an H∞ design) and MATLAB `lft`.
///
/// # Errors
/// [`LtiError::Dimension`] if `nmeas`/`ncon` exceed P's outputs/inputs or K is not
/// ncon × nmeas; [`LtiError::TimeBase`] if the time bases differ;
/// [`ConnectError::IllPosedLoop`] if `I − D22 Dk` is singular (rcond < ε).
pub fn lft_lower(
    p: &StateSpace,
    k: &StateSpace,
    nmeas: usize,
    ncon: usize,
) -> Result<StateSpace, ConnectError> {
    same_time(p, k)?;
    let (np, mp) = p.d.shape();
    if nmeas > np || ncon > mp {
        return Err(dim_error(
            "lft_lower: nmeas × ncon",
            format!("at most {np} × {mp} (the plant's outputs × inputs)"),
            format!("{nmeas} × {ncon}"),
        ));
    }
    if k.d.shape() != (ncon, nmeas) {
        return Err(dim_error(
            "lft_lower: controller outputs × inputs",
            format!("{ncon} × {nmeas} (ncon × nmeas)"),
            format!("{} × {}", k.noutputs(), k.ninputs()),
        ));
    }
    let n = p.nstates();
    let nk = k.nstates();
    let (nz, nw) = (np - nmeas, mp - ncon);
    let b1 = p.b.columns(0, nw).into_owned();
    let b2 = p.b.columns(nw, ncon).into_owned();
    let c1 = p.c.rows(0, nz).into_owned();
    let c2 = p.c.rows(nz, nmeas).into_owned();
    let d11 = p.d.view((0, 0), (nz, nw)).into_owned();
    let d12 = p.d.view((0, nw), (nz, ncon)).into_owned();
    let d21 = p.d.view((nz, 0), (nmeas, nw)).into_owned();
    let d22 = p.d.view((nz, nw), (nmeas, ncon)).into_owned();
    let loop_matrix = Mat::identity(nmeas, nmeas) - &d22 * &k.d;
    let (r, _) = inverse_rcond(&loop_matrix)
        .map_err(|rcond| ConnectError::IllPosedLoop { what: "I − D22·Dk", rcond })?;
    let yx = &r * hstack(&c2, &(&d22 * &k.c));
    let yw = &r * &d21;
    let ux = hstack(&Mat::zeros(ncon, n), &k.c) + &k.d * &yx;
    let uw = &k.d * &yw;
    let b2_big = vstack(&b2, &Mat::zeros(nk, ncon));
    let bk_big = vstack(&Mat::zeros(n, nmeas), &k.b);
    let a =
        block2(&p.a, &Mat::zeros(n, nk), &Mat::zeros(nk, n), &k.a) + &b2_big * &ux + &bk_big * &yx;
    let b = vstack(&b1, &Mat::zeros(nk, nw)) + &b2_big * &uw + &bk_big * &yw;
    let c = hstack(&c1, &Mat::zeros(nz, nk)) + &d12 * &ux;
    let d = d11 + &d12 * &uw;
    Ok(StateSpace::new(a, b, c, d, p.time)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::freq::tests::Rng;
    use crate::lti::freq::{freqresp, CMat};
    use crate::lti::TimeBase;
    use nalgebra::Complex;

    const OMEGA: [f64; 5] = [0.01, 0.3, 1.0, 4.0, 50.0];

    fn rel(a: &CMat, b: &CMat) -> f64 {
        (a - b).norm() / b.norm().max(1e-300)
    }

    fn eye(n: usize) -> CMat {
        CMat::identity(n, n)
    }

    fn inv(m: &CMat) -> CMat {
        m.clone().lu().try_inverse().unwrap()
    }

    // The identities are evaluated by freqresp on both sides; the interconnected systems
    // are well conditioned (random, stable parts), so agreement to 1e-12 relative is the
    // expected ε·κ level (κ ≲ 1e3 here).
    const TOL: f64 = 1e-12;

    #[test]
    fn series_parallel_append_are_product_sum_and_block_diagonal() {
        let mut rng = Rng(7);
        for time in [TimeBase::Continuous, TimeBase::Discrete { dt: 0.05 }] {
            let g1 = rng.system(4, 2, 3, time);
            let g2 = rng.system(3, 3, 2, time);
            let g3 = rng.system(2, 2, 3, time);
            let s = series(&g1, &g2).unwrap();
            let pl = parallel(&g1, &g3).unwrap();
            let ap = append(&g1, &g2).unwrap();
            let (r1, r2, r3) =
                (freqresp(&g1, &OMEGA), freqresp(&g2, &OMEGA), freqresp(&g3, &OMEGA));
            let (rs, rp, ra) = (freqresp(&s, &OMEGA), freqresp(&pl, &OMEGA), freqresp(&ap, &OMEGA));
            for k in 0..OMEGA.len() {
                assert!(rel(&rs[k], &(&r2[k] * &r1[k])) < TOL);
                assert!(rel(&rp[k], &(&r1[k] + &r3[k])) < TOL);
                let mut diag = CMat::zeros(5, 5);
                diag.view_mut((0, 0), (3, 2)).copy_from(&r1[k]);
                diag.view_mut((3, 2), (2, 3)).copy_from(&r2[k]);
                assert!(rel(&ra[k], &diag) < TOL);
            }
        }
    }

    #[test]
    fn feedback_is_g_over_one_plus_gk() {
        let mut rng = Rng(11);
        for time in [TimeBase::Continuous, TimeBase::Discrete { dt: 0.1 }] {
            // MIMO with feed-through in both (the algebraic loop is exercised).
            let g = rng.system(5, 2, 3, time);
            let mut k = rng.system(3, 3, 2, time);
            k.d *= 0.3;
            for sign in [-1.0, 1.0] {
                let cl = feedback(&g, &k, sign).unwrap();
                let (rg, rk, rc) =
                    (freqresp(&g, &OMEGA), freqresp(&k, &OMEGA), freqresp(&cl, &OMEGA));
                for i in 0..OMEGA.len() {
                    let s = Complex::new(sign, 0.0);
                    let expected = inv(&(eye(3) - &rg[i] * &rk[i] * s)) * &rg[i];
                    assert!(rel(&rc[i], &expected) < TOL, "sign {sign}");
                }
            }
        }
        // SISO: G/(1 + GK) for negative feedback.
        let g = rng.system(3, 1, 1, TimeBase::Continuous);
        let k = rng.system(2, 1, 1, TimeBase::Continuous);
        let cl = feedback(&g, &k, -1.0).unwrap();
        let (rg, rk, rc) = (freqresp(&g, &OMEGA), freqresp(&k, &OMEGA), freqresp(&cl, &OMEGA));
        for i in 0..OMEGA.len() {
            let expected = rg[i][(0, 0)] / (1.0 + rg[i][(0, 0)] * rk[i][(0, 0)]);
            assert!((rc[i][(0, 0)] - expected).norm() < TOL * expected.norm());
        }
    }

    #[test]
    fn lft_lower_matches_the_formula() {
        let mut rng = Rng(13);
        for time in [TimeBase::Continuous, TimeBase::Discrete { dt: 0.01 }] {
            // P: 3 exogenous + 2 control inputs, 2 performance + 2 measured outputs.
            let p = rng.system(6, 5, 4, time);
            let mut k = rng.system(3, 2, 2, time);
            k.d *= 0.5;
            let cl = lft_lower(&p, &k, 2, 2).unwrap();
            let (rp, rk, rc) = (freqresp(&p, &OMEGA), freqresp(&k, &OMEGA), freqresp(&cl, &OMEGA));
            for i in 0..OMEGA.len() {
                let pm = &rp[i];
                let p11 = pm.view((0, 0), (2, 3)).into_owned();
                let p12 = pm.view((0, 3), (2, 2)).into_owned();
                let p21 = pm.view((2, 0), (2, 3)).into_owned();
                let p22 = pm.view((2, 3), (2, 2)).into_owned();
                let kk = &rk[i];
                let expected = p11 + &p12 * kk * inv(&(eye(2) - &p22 * kk)) * p21;
                assert!(rel(&rc[i], &expected) < TOL);
            }
        }
    }

    #[test]
    fn errors_are_typed() {
        let mut rng = Rng(17);
        let g = rng.system(2, 1, 1, TimeBase::Continuous);
        let gd = rng.system(2, 1, 1, TimeBase::Discrete { dt: 0.1 });
        assert!(matches!(series(&g, &gd), Err(ConnectError::Lti(LtiError::TimeBase(..)))));
        let g2 = rng.system(2, 2, 1, TimeBase::Continuous);
        assert!(matches!(parallel(&g, &g2), Err(ConnectError::Lti(LtiError::Dimension { .. }))));
        assert!(matches!(feedback(&g, &g, 0.5), Err(ConnectError::BadSign(_))));
        // D_G = 1, D_K = 1, positive feedback: I − D_K D_G = 0.
        let one = StateSpace::gain(Mat::from_element(1, 1, 1.0), TimeBase::Continuous).unwrap();
        let e = feedback(&one, &one, 1.0).unwrap_err();
        assert!(matches!(e, ConnectError::IllPosedLoop { rcond, .. } if rcond == 0.0), "{e}");
        // P22 = 2, Dk = 0.5: I − D22 Dk = 0.
        let p = StateSpace::gain(Mat::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]), g.time).unwrap();
        let k = StateSpace::gain(Mat::from_element(1, 1, 0.5), g.time).unwrap();
        assert!(matches!(lft_lower(&p, &k, 1, 1), Err(ConnectError::IllPosedLoop { .. })));
        assert!(matches!(
            lft_lower(&p, &k, 3, 1),
            Err(ConnectError::Lti(LtiError::Dimension { .. }))
        ));
    }
}
