//! A frequency-grid check of the H∞ norm: the largest σ_max on a logarithmic grid, refined by
//! golden section around the largest point, and the level-set norm checked against it.
//!
//! The level-set test of [`super::hinf_norm`] decides crossings from computed eigenvalues;
//! even with the balancing of the module doc it can stop below a flat peak (the default x
//! design's closed loop with its order-13 singular-perturbation controller: 1.048389
//! against 1.048967 at 7.49 rad/s). Every value either method returns is attained by σ_max,
//! so the larger of the two is the better lower bound of `‖G‖∞`.

use super::{hinf_norm, NormError};
use crate::lti::freq::{frequency_point, HessenbergForm};
use crate::lti::poles::poles;
use crate::lti::{StateSpace, TimeBase};

/// Points of the logarithmic grid of [`grid_peak`].
const GRID_POINTS: usize = 400;

/// Width in ln ω at which the golden-section refinement of [`grid_peak`] stops (1e-9
/// relative in ω).
const GOLDEN_TOL: f64 = 1e-9;

/// `max σ_max(G(jω))` of a stable continuous system over ω = 0 and 400 log-spaced points
/// from 1e-3 × its slowest to 1e3 × its fastest pole (by modulus), refined by golden
/// section in ln ω between the neighbours of the largest grid point: a lower bound of
/// `‖G‖∞`, attained by σ_max. A system without nonzero poles is evaluated at ω = 0 only.
///
/// Method: one Hessenberg reduction of A (cf. TB05AD), then O(n² m) per frequency; a
/// non-finite σ_max (a frequency on a pole) counts as 0.
///
/// Cost: the poles (O(n³)), the reduction (O(n³)) and about 450 evaluations.
///
/// # Errors
/// [`NormError::Poles`] when the poles cannot be computed.
pub fn grid_peak(g: &StateSpace) -> Result<f64, NormError> {
    let hess = HessenbergForm::new(g);
    let sigma = |w: f64| -> f64 {
        let m = hess.eval(frequency_point(g.time, w));
        let s = m.singular_values().max();
        if s.is_finite() {
            s
        } else {
            0.0
        }
    };
    let mags: Vec<f64> = poles(g)?.iter().map(|l| l.norm()).filter(|m| *m > 0.0).collect();
    let (lo, hi) = mags.iter().fold((f64::INFINITY, 0.0f64), |(a, b), m| (a.min(*m), b.max(*m)));
    if !(lo.is_finite() && hi > 0.0) {
        return Ok(sigma(0.0));
    }
    let (l0, l1) = ((lo * 1e-3).ln(), (hi * 1e3).ln());
    let npts = GRID_POINTS;
    let t: Vec<f64> = (0..npts).map(|i| l0 + (l1 - l0) * i as f64 / (npts - 1) as f64).collect();
    let f: Vec<f64> = t.iter().map(|x| sigma(x.exp())).collect();
    let (imax, &fmax) =
        f.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("GRID_POINTS > 0");
    let mut best = fmax.max(sigma(0.0));
    let (mut a, mut b) = (t[imax.saturating_sub(1)], t[(imax + 1).min(npts - 1)]);
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    while b - a > GOLDEN_TOL {
        let (c, d) = (b - gr * (b - a), a + gr * (b - a));
        let (fc, fd) = (sigma(c.exp()), sigma(d.exp()));
        best = best.max(fc).max(fd);
        if fc > fd {
            b = d;
        } else {
            a = c;
        }
    }
    Ok(best)
}

/// `‖G‖∞` of a stable system as the larger of the level-set value of [`hinf_norm`] and, for
/// a continuous system, the refined grid peak of [`grid_peak`] (see the module doc). A
/// level-set value above `skip_above` is returned without the grid, which can only raise
/// it: a search needs the exact value only of the candidates that may meet its criterion
/// (`f64::INFINITY` always refines). A discrete system gets the level-set value.
///
/// Cost: [`hinf_norm`] plus [`grid_peak`].
///
/// # Errors
/// Those of [`hinf_norm`] (the instability variants when the norm is infinite:
/// [`NormError::is_unstable`]) and of [`grid_peak`].
pub fn hinf_norm_grid_checked(g: &StateSpace, skip_above: f64) -> Result<f64, NormError> {
    let n = hinf_norm(g)?;
    if n.value > skip_above || g.time != TimeBase::Continuous {
        return Ok(n.value);
    }
    Ok(n.value.max(grid_peak(g)?))
}
