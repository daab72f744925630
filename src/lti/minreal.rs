//! Minimal realisation: removal of uncontrollable and unobservable states by orthogonal
//! staircase reductions (cf. SLICOT TB01PD).

use crate::linalg::{Mat, EPS};
use crate::lti::StateSpace;

/// Why a minimal realisation could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MinrealError {
    /// An SVD in the staircase reduction did not converge.
    #[error("minimal realisation: the SVD of a {rows} × {cols} staircase block did not converge")]
    SvdNoConvergence {
        /// Rows of the block.
        rows: usize,
        /// Columns of the block.
        cols: usize,
    },
    /// The tolerance is not a finite number in [0, 1).
    #[error("minimal realisation: tolerance expected in [0, 1), found {0}")]
    BadTolerance(f64),
}

/// A minimal realisation of `sys` (same transfer matrix, controllable and observable).
///
/// # Purpose
/// Given (A, B, C, D) with n states, returns `(Z₁ᵀ A Z₁, Z₁ᵀ B, C Z₁, D)` of order r ≤ n,
/// where Z₁ (n × r, orthonormal columns) spans the controllable and observable part.
///
/// # Method
/// Two orthogonal staircase reductions (cf. SLICOT TB01PD with `JOB = 'M'`, whose steps are
/// TB01UD): first to the controllability staircase form of (A, B), keeping the controllable
/// part, then the same on the dual (Aᵀ, Cᵀ) of that part, keeping the observable part. Each
/// step takes the SVD `U Σ Vᵀ` of the current block (first B, then the subdiagonal block just
/// created), applies `diag(I, U)` as a similarity, and counts ρ singular values above the
/// threshold; the step with ρ = 0 ends the staircase.
///
/// Rank decision: a singular value σ counts when `σ > tol · max(‖A‖_F, ‖B‖_F)` (‖C‖_F for
/// the observability step); `tol = None` uses `n²·ε` (TB01UD's default `TOLDEF`).
///
/// # References
/// P. M. Van Dooren, "The generalized eigenstructure problem in linear system theory", IEEE
/// Trans. Autom. Control AC-26(1), 1981, pp. 111–129. A. Varga, "Computation of irreducible
/// generalized state-space realizations", Kybernetika 26(2), 1990. SLICOT TB01PD (release 5.0).
///
/// # Numerical aspects
/// O(n³) per staircase step, at most n steps each (typically a few). Only orthogonal
/// transformations are used, so the result is exact for a system within about
/// tol·max(‖A‖, ‖B‖, ‖C‖) of the given one; the rank decisions are as reliable as the gap in
/// the singular values at the threshold.
///
/// # Errors
/// [`MinrealError::BadTolerance`] for a tolerance outside [0, 1);
/// [`MinrealError::SvdNoConvergence`] if an SVD fails.
pub fn minreal(sys: &StateSpace, tol: Option<f64>) -> Result<StateSpace, MinrealError> {
    if let Some(t) = tol {
        if !(t.is_finite() && (0.0..1.0).contains(&t)) {
            return Err(MinrealError::BadTolerance(t));
        }
    }
    let n = sys.nstates();
    let tol = tol.unwrap_or((n * n) as f64 * EPS);
    // Controllable part of (A, B).
    let (z, nc) = controllability_staircase(&sys.a, &sys.b, tol)?;
    let zc = z.columns(0, nc).into_owned();
    let ac = zc.transpose() * &sys.a * &zc;
    let bc = zc.transpose() * &sys.b;
    let cc = &sys.c * &zc;
    // Observable part of (Ac, Cc), by the dual (Acᵀ, Ccᵀ).
    let (z, no) = controllability_staircase(&ac.transpose(), &cc.transpose(), tol)?;
    let zo = z.columns(0, no).into_owned();
    let ao = zo.transpose() * &ac * &zo;
    let bo = zo.transpose() * &bc;
    let co = &cc * &zo;
    Ok(StateSpace::new(ao, bo, co, sys.d.clone(), sys.time)
        .expect("an orthogonal projection of finite data is finite"))
}

/// Controllability staircase of (A, B): returns the orthogonal Z (n × n) and the order nc
/// of the controllable part, which is spanned by Z's first nc columns.
fn controllability_staircase(a: &Mat, b: &Mat, tol: f64) -> Result<(Mat, usize), MinrealError> {
    let n = a.nrows();
    let mut at = a.clone();
    let mut z = Mat::identity(n, n);
    let threshold = tol * a.norm().max(b.norm());
    let mut block = b.clone();
    let mut offset = 0;
    while offset < n && block.ncols() > 0 {
        let r = n - offset;
        let (u, sigma) = full_svd(&block)?;
        let rho = sigma.iter().filter(|&&s| s > threshold).count();
        // Similarity diag(I_offset, U): rows then columns of the trailing part.
        let rows = u.transpose() * at.rows(offset, r);
        at.rows_mut(offset, r).copy_from(&rows);
        let cols = at.columns(offset, r) * &u;
        at.columns_mut(offset, r).copy_from(&cols);
        let zc = z.columns(offset, r) * &u;
        z.columns_mut(offset, r).copy_from(&zc);
        if rho == 0 {
            break;
        }
        block = at.view((offset + rho, offset), (r - rho, rho)).into_owned();
        offset += rho;
    }
    Ok((z, offset))
}

/// Full SVD of a block: the r × r orthogonal U and the singular values (descending), by
/// faer's SVD (nalgebra's returns only the thin U).
fn full_svd(m: &Mat) -> Result<(Mat, Vec<f64>), MinrealError> {
    let (r, c) = m.shape();
    let f = faer::Mat::<f64>::from_fn(r, c, |i, j| m[(i, j)]);
    let svd = f.svd().map_err(|_| MinrealError::SvdNoConvergence { rows: r, cols: c })?;
    let u = svd.U();
    let s = svd.S();
    let sigma: Vec<f64> = (0..r.min(c)).map(|k| s[k]).collect();
    Ok((Mat::from_fn(r, r, |i, j| u[(i, j)]), sigma))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::connect::{append, parallel, series};
    use crate::lti::freq::freqresp;
    use crate::lti::freq::tests::Rng;
    use crate::lti::TimeBase;

    const OMEGA: [f64; 4] = [0.02, 0.5, 3.0, 40.0];

    fn same_response(a: &StateSpace, b: &StateSpace, tol: f64) {
        let (ga, gb) = (freqresp(a, &OMEGA), freqresp(b, &OMEGA));
        for k in 0..OMEGA.len() {
            let e = (&ga[k] - &gb[k]).norm() / gb[k].norm();
            assert!(e < tol, "ω = {}: {e:e}", OMEGA[k]);
        }
    }

    #[test]
    fn removes_uncontrollable_and_unobservable_states() {
        let mut rng = Rng(21);
        for time in [TimeBase::Continuous, TimeBase::Discrete { dt: 0.1 }] {
            let g = rng.system(4, 2, 2, time);
            // Extra modes: 3 uncontrollable (B = 0), 2 unobservable (C = 0), mixed by a
            // random orthogonal similarity so that nothing is visible from the sparsity.
            let mut unc = rng.system(3, 2, 2, time);
            unc.b.fill(0.0);
            unc.d.fill(0.0);
            let mut uno = rng.system(2, 2, 2, time);
            uno.c.fill(0.0);
            uno.d.fill(0.0);
            let big = parallel(&parallel(&g, &unc).unwrap(), &uno).unwrap();
            let q = rng.mat(9, 9).qr().q();
            let mixed = StateSpace::new(
                q.transpose() * &big.a * &q,
                q.transpose() * &big.b,
                &big.c * &q,
                big.d.clone(),
                time,
            )
            .unwrap();
            let m = minreal(&mixed, None).unwrap();
            assert_eq!(m.nstates(), 4);
            // Orthogonal transformations only: agreement at the ε·κ level.
            same_response(&m, &g, 1e-11);
        }
    }

    #[test]
    fn parallel_copies_and_cancellations_collapse() {
        let mut rng = Rng(23);
        let g = rng.system(3, 1, 1, TimeBase::Continuous);
        // G + G has 6 states but is realised by 3.
        let two = parallel(&g, &g).unwrap();
        let m = minreal(&two, None).unwrap();
        assert_eq!(m.nstates(), 3);
        same_response(&m, &two, 1e-11);
        // A minimal system keeps its order, and a MIMO append of minimal parts too.
        assert_eq!(minreal(&g, None).unwrap().nstates(), 3);
        let h = rng.system(2, 2, 1, TimeBase::Continuous);
        assert_eq!(minreal(&append(&g, &h).unwrap(), None).unwrap().nstates(), 5);
        // (s + 1)/(s + 2) in series with 1/(s + 1): the pole at −1 cancels.
        let one = |a: f64, b: f64, c: f64, d: f64| {
            StateSpace::new(
                Mat::from_element(1, 1, a),
                Mat::from_element(1, 1, b),
                Mat::from_element(1, 1, c),
                Mat::from_element(1, 1, d),
                TimeBase::Continuous,
            )
            .unwrap()
        };
        let lead = one(-2.0, 1.0, -1.0, 1.0); // 1 − 1/(s + 2) = (s + 1)/(s + 2)
        let lag = one(-1.0, 1.0, 1.0, 0.0);
        let s = series(&lag, &lead).unwrap();
        let m = minreal(&s, None).unwrap();
        assert_eq!(m.nstates(), 1);
        assert!((crate::lti::poles::poles(&m).unwrap()[0].re + 2.0).abs() < 1e-14);
        assert!(matches!(minreal(&g, Some(f64::NAN)), Err(MinrealError::BadTolerance(_))));
    }
}
