//! Step 5 of the Schur method: Newton refinement of a computed solution (Kleinman for the
//! CARE, Hewer for the DARE; cf. SLICOT SG02CD), and the closed-loop check of the result.

use crate::linalg::riccati::solution::{RiccatiError, RiccatiSolution};
use crate::linalg::riccati::steps::{check_stabilizing, symmetrise};
use crate::linalg::schur::Region;
use crate::linalg::{Mat, EPS};

/// `X` with its gain, closed-loop matrix and residual.
pub(super) struct Evaluated {
    pub(super) x: Mat,
    pub(super) gain: Mat,
    pub(super) acl: Mat,
    pub(super) res: Mat,
    pub(super) residual_rel: f64,
}

/// Maximum number of Newton refinement steps.
pub(super) const NEWTON_STEPS: usize = 2;

/// Residuals at or below this need no refinement (100·ε).
pub(super) const REFINE_BELOW: f64 = 100.0 * EPS;

/// At most `max_steps` Newton steps `X ← X + Δ` (cf. SLICOT SG02CD; Kleinman 1968, Hewer 1971),
/// `Δ` from the Lyapunov/Stein equation `step(A_c, Res)`; a step is kept only if it lowers
/// the relative residual.
pub(super) fn newton_refine(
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
pub(super) fn finish(
    e: Evaluated,
    rcond: f64,
    region: Region,
) -> Result<RiccatiSolution, RiccatiError> {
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
