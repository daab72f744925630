//! The order search of `reduce --auto`: the smallest order of a controller whose closed loop
//! with the design's generalized plant stays stable with `‖T_zw‖∞` within a given ratio of
//! the full-order controller's.
//!
//! Purpose: for a controller `K` (discrete, at its sample time, or continuous) and the
//! generalized plant `P` it was designed for (continuous), find the least `r` and a
//! reduction `K_r` with `r` states such that `F_l(P, K_r)` is stable and
//! `‖F_l(P, K_r)‖∞ ≤ ρ ‖F_l(P, K)‖∞` (ρ = 1.05 in the pipeline).
//!
//! Method: at each order `r = 1, 2, …` the candidates of [`AutoOptions::candidates`] are
//! tried in turn (by default balanced truncation and singular perturbation with the
//! controller's own Gramians, then singular perturbation and truncation with Enns'
//! closed-loop weighted ones); a discrete candidate is mapped to continuous time by the
//! inverse Tustin map and closed with `P` ([`closed_loop_norm`]). The caller may correct
//! each candidate before it is judged (the XY flow sets its static gain on the nominal
//! model to 1); where the corrected candidate misses the criterion and the plain one meets
//! it, the plain one is taken, with a warning. The first candidate that meets the
//! criterion is returned. A candidate whose projection or residualisation is singular (a
//! multiple σ at the split) is passed over, and the search goes on; so is a discrete
//! candidate that meets the criterion with a pole damped less than half the least damped
//! pole of the full-order controller ([`least_damping`], ζ = −ln|z| / |ln z|): the inverse Tustin map sends a pole
//! near z = −1 far into the left half plane, so the closed-loop γ does not see it, but at
//! the controller's sample time it rings at the Nyquist frequency, and `evaluate`'s damping
//! check fails on it (measured: a multi-measurement x controller reduced from 26 to 7
//! states moved the full order's pole at z = −0.916, ζ 0.028, to −0.9885, ζ 0.0037).
//!
//! References: B. F. Enns, "Model reduction with balanced realizations: an error bound and
//! a frequency weighted generalization", CDC 1984; the thesis' section 5.1.3 (controller
//! reduction judged by the closed loop).
//!
//! Numerical aspects: each candidate costs one reduction (O(n³)) and one closed-loop norm
//! (the level-set H∞ norm with the grid check of `lti::norms::hinf_norm_grid_checked`,
//! after a balancing of the closed loop's states); a norm already above the limit skips
//! the grid.
//!
//! Errors: [`AutoError`]: the full-order controller does not stabilise the plant, no order
//! meets the criterion, or a reduction or a closed loop breaks down.

use crate::lti::connect::{lft_lower, ConnectError};
use crate::lti::discretize::{d2c_tustin, DiscretizeError};
use crate::lti::norms::{balance_states, hinf_norm_grid_checked, NormError};
use crate::lti::{GeneralizedPlant, StateSpace, TimeBase};
use crate::reduce::Weighting;
use crate::reduce::{balred, weighted_balred, Method, ReduceError, Reduction, WeightedError};
use std::fmt;

/// What the order search tries and accepts.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoOptions {
    /// The (weighting, method) pairs tried at each order, in this order.
    pub candidates: Vec<(Weighting, Method)>,
    /// The accepted closed-loop γ as a multiple of the full-order controller's.
    pub gamma_ratio: f64,
}

impl Default for AutoOptions {
    fn default() -> Self {
        AutoOptions { candidates: AutoOptions::all_candidates().to_vec(), gamma_ratio: 1.05 }
    }
}

impl AutoOptions {
    /// The (weighting, method) pairs in the order they are tried: truncation, then singular
    /// perturbation, with the controller's own Gramians; then singular perturbation, then
    /// truncation, with the closed-loop weighted Gramians.
    ///
    /// The weighted pair reaches much lower orders (6 states instead of 13 for the default
    /// x design, 8 instead of 12 for y), where keeping the controller's steady-state gain
    /// (its near-integral action, where the tracking is decided) matters most: at 6 states
    /// both weighted methods meet the γ criterion on x, but only the residualised
    /// controller keeps the linearised two-loop checks of `evaluate` stable (worst |z|
    /// 0.99968, against 1.00012 for the truncated one and 0.99988 at full order); hence
    /// singular perturbation first. With the weighted 6- and 8-state controllers `make
    /// iteration1` passes every check of `evaluate`, with the tracking of the 13- and
    /// 12-state ones.
    pub fn all_candidates() -> [(Weighting, Method); 4] {
        [
            (Weighting::None, Method::Truncation),
            (Weighting::None, Method::SingularPerturbation),
            (Weighting::ClosedLoop, Method::SingularPerturbation),
            (Weighting::ClosedLoop, Method::Truncation),
        ]
    }
}

/// A candidate the search could not compute and passed over.
#[derive(Debug, Clone, PartialEq)]
pub struct PassedOver {
    /// The order tried.
    pub order: usize,
    /// The Gramians.
    pub weighting: Weighting,
    /// The method.
    pub method: Method,
    /// Why it could not be computed (a singular projection or residualisation).
    pub error: ReduceError,
}

impl fmt::Display for PassedOver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "order {}, {} ({} weighting): {}",
            self.order,
            self.method.label(),
            self.weighting.label(),
            self.error
        )
    }
}

/// A discrete candidate that met the γ criterion and was passed over for a pole damped less
/// than half the least damped pole of the full-order controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Underdamped {
    /// The order tried.
    pub order: usize,
    /// The Gramians.
    pub weighting: Weighting,
    /// The method.
    pub method: Method,
    /// Its least damped pole's ζ.
    pub zeta: f64,
    /// The full-order controller's least ζ.
    pub full_zeta: f64,
}

impl fmt::Display for Underdamped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "order {}, {} ({} weighting): a pole damped {:.4}, below half the full order's \
             least {:.4}",
            self.order,
            self.method.label(),
            self.weighting.label(),
            self.zeta,
            self.full_zeta
        )
    }
}

/// The least damping ζ = −ln|z| / |ln z| of a discrete system's poles (1 for a pole at
/// z = 0 or on the positive real axis inside the unit circle, below 0 outside it); `None`
/// for a continuous system or when the eigenvalues cannot be computed.
pub fn least_damping(k: &StateSpace) -> Option<f64> {
    if !k.time.is_discrete() {
        return None;
    }
    let poles = crate::lti::poles::poles(k).ok()?;
    Some(
        poles
            .iter()
            .map(|z| {
                if z.norm() == 0.0 {
                    1.0
                } else {
                    let s = z.ln();
                    -s.re / s.norm()
                }
            })
            .fold(1.0, f64::min),
    )
}

/// A warning of the search about the reduction it returns.
#[derive(Debug, Clone, PartialEq)]
pub enum AutoWarning {
    /// The caller's correction (the static gain set to 1, prefilter × `alpha`) would have
    /// taken γ beyond the ratio: the candidate is delivered uncorrected.
    CorrectionDropped {
        /// The correction's factor.
        alpha: f64,
        /// The accepted ratio.
        gamma_ratio: f64,
    },
}

impl fmt::Display for AutoWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AutoWarning::CorrectionDropped { alpha, gamma_ratio } => write!(
                f,
                "the static gain correction (prefilter × {alpha:.4}) would take the closed-loop \
                 γ beyond {gamma_ratio} × the full order's: delivered without it, T(0) = {:.4} \
                 on the nominal model",
                1.0 / alpha
            ),
        }
    }
}

/// What the search found.
#[derive(Debug, Clone)]
pub struct AutoReduction {
    /// The reduction (its `warnings` are the kernel's own).
    pub reduction: Reduction,
    /// The closed-loop γ of the reduced controller.
    pub gamma: f64,
    /// The closed-loop γ of the full-order controller.
    pub full_gamma: f64,
    /// The warnings of the search, in the order they arose.
    pub warnings: Vec<AutoWarning>,
    /// The candidates passed over on the way (empty when none was).
    pub passed_over: Vec<PassedOver>,
    /// The discrete candidates that met the γ criterion and were passed over for a pole
    /// less damped than half the full order's least damped one.
    pub underdamped: Vec<Underdamped>,
}

/// Why a closed-loop norm could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClosedLoopError {
    /// The inverse Tustin map of the controller.
    #[error("inverse Tustin map of the controller: {0}")]
    Tustin(DiscretizeError),
    /// The linear fractional transformation.
    #[error("closed loop: {0}")]
    Connect(ConnectError),
    /// The H∞ norm.
    #[error("{0}")]
    Norm(NormError),
}

/// Why the search found no reduction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AutoError {
    /// The full-order controller does not stabilise the plant: there is no γ to keep.
    #[error("the full-order controller does not stabilise the design's plant")]
    FullOrderUnstable,
    /// No order of any candidate meets the criterion.
    #[error(
        "no order keeps the closed loop stable within {:.0} % of γ = {full_gamma} (tried: {})",
        (gamma_ratio - 1.0) * 100.0,
        tried.iter().map(|(w, m)| format!("{} with {} weighting", m.label(), w.label())).collect::<Vec<_>>().join(", ")
    )]
    NoOrder {
        /// The full-order controller's γ.
        full_gamma: f64,
        /// The accepted ratio.
        gamma_ratio: f64,
        /// The candidates tried.
        tried: Vec<(Weighting, Method)>,
    },
    /// A reduction broke down.
    #[error("{0}")]
    Reduce(WeightedError),
    /// A closed-loop norm could not be computed.
    #[error("{0}")]
    ClosedLoop(ClosedLoopError),
}

impl From<ClosedLoopError> for AutoError {
    fn from(e: ClosedLoopError) -> Self {
        AutoError::ClosedLoop(e)
    }
}

/// The closed-loop norm `‖F_l(P, K)‖∞` of the generalized plant with a controller (a
/// discrete one mapped to continuous time by the inverse Tustin map), or `None` when the
/// loop is unstable.
///
/// # Errors
/// [`ClosedLoopError`] when the map, the loop or the norm breaks down.
pub fn closed_loop_norm(
    plant: &GeneralizedPlant,
    k: &StateSpace,
) -> Result<Option<f64>, ClosedLoopError> {
    closed_loop_norm_against(plant, k, f64::INFINITY)
}

/// As [`closed_loop_norm`], but a norm already above `limit` is returned without the grid
/// refinement (which can only raise it): the order search needs the exact value only of
/// the candidates that may meet the criterion.
fn closed_loop_norm_against(
    plant: &GeneralizedPlant,
    k: &StateSpace,
    limit: f64,
) -> Result<Option<f64>, ClosedLoopError> {
    let kc = match k.time {
        TimeBase::Discrete { .. } => d2c_tustin(k, None).map_err(ClosedLoopError::Tustin)?,
        TimeBase::Continuous => k.clone(),
    };
    let cl =
        lft_lower(&plant.sys, &kc, plant.nmeas, plant.ncon).map_err(ClosedLoopError::Connect)?;
    // Balanced state scaling first: the closed loop joins the plant's and the mapped
    // controller's coordinates, and without it the Hamiltonians of the norm's level-set
    // test are badly scaled (‖H‖₁ ≈ 3e10 for the default x design), which lost the
    // crossings of a flat peak (a similarity-transformed controller then reported the DC
    // value 1.04688 instead of the peak 1.04824 at 8.9 rad/s).
    let cl = balance_states(&cl);
    // Even so, the level-set test can stop below a flat peak: the grid check catches it.
    match hinf_norm_grid_checked(&cl, limit) {
        Ok(n) => Ok(Some(n)),
        Err(e) if e.is_unstable() => Ok(None),
        Err(e) => Err(ClosedLoopError::Norm(e)),
    }
}

/// One reduction of the controller `k` to `order` states.
fn reduce_candidate(
    plant: &GeneralizedPlant,
    k: &StateSpace,
    order: usize,
    weighting: Weighting,
    method: Method,
) -> Result<Reduction, WeightedError> {
    match weighting {
        Weighting::None => Ok(balred(k, order, method)?),
        Weighting::ClosedLoop => {
            weighted_balred(&plant.sys, plant.nmeas, plant.ncon, k, order, method)
        }
    }
}

/// The smallest order of `k` whose closed loop with `plant` is stable with
/// `‖T_zw‖∞ ≤ opts.gamma_ratio` × that of the full-order `k` (see the module doc).
/// `correct` may replace a candidate before it is judged, returning the corrected
/// controller and its factor (`None`: no correction).
///
/// # Errors
/// [`AutoError::FullOrderUnstable`], [`AutoError::NoOrder`], [`AutoError::Reduce`] (a
/// breakdown other than a singular split), [`AutoError::ClosedLoop`].
pub fn auto_order(
    plant: &GeneralizedPlant,
    k: &StateSpace,
    opts: &AutoOptions,
    correct: impl Fn(&StateSpace) -> Option<(StateSpace, f64)>,
) -> Result<AutoReduction, AutoError> {
    let full = closed_loop_norm(plant, k)?.ok_or(AutoError::FullOrderUnstable)?;
    let limit = opts.gamma_ratio * full;
    let full_zeta = least_damping(k);
    let mut passed_over = Vec::new();
    let mut underdamped = Vec::new();
    for order in 1..=k.nstates() {
        for &(weighting, method) in &opts.candidates {
            let mut red = match reduce_candidate(plant, k, order, weighting, method) {
                Ok(r) => r,
                Err(WeightedError::Reduce(ReduceError::OrderBelowUnstable { .. })) => break,
                Err(WeightedError::Reduce(
                    error @ (ReduceError::SingularResidualisation { .. }
                    | ReduceError::SingularProjection { .. }),
                )) => {
                    passed_over.push(PassedOver { order, weighting, method, error });
                    continue;
                }
                Err(e) => return Err(AutoError::Reduce(e)),
            };
            let mut warnings = Vec::new();
            let g = match correct(&red.sys) {
                Some((k1, alpha)) => match closed_loop_norm_against(plant, &k1, limit)? {
                    Some(g) if g <= limit => {
                        red.sys = k1;
                        Some(g)
                    }
                    _ => {
                        let g = closed_loop_norm_against(plant, &red.sys, limit)?;
                        if g.is_some_and(|g| g <= limit) {
                            warnings.push(AutoWarning::CorrectionDropped {
                                alpha,
                                gamma_ratio: opts.gamma_ratio,
                            });
                        }
                        g
                    }
                },
                None => closed_loop_norm_against(plant, &red.sys, limit)?,
            };
            if let Some(gamma) = g.filter(|&g| g <= limit) {
                if let (Some(full_zeta), Some(zeta)) = (full_zeta, least_damping(&red.sys)) {
                    if zeta < 0.5 * full_zeta {
                        underdamped.push(Underdamped { order, weighting, method, zeta, full_zeta });
                        continue;
                    }
                }
                return Ok(AutoReduction {
                    reduction: red,
                    gamma,
                    full_gamma: full,
                    warnings,
                    passed_over,
                    underdamped,
                });
            }
        }
    }
    Err(AutoError::NoOrder {
        full_gamma: full,
        gamma_ratio: opts.gamma_ratio,
        tried: opts.candidates.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn x_design() -> (GeneralizedPlant, StateSpace, f64) {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/design_x_iteration1.json"
        ));
        let (wire, k, _) = crate::io::design::read_design(path).unwrap();
        let plant = wire.generalized_plant.as_ref().unwrap().to_plant().unwrap();
        (plant, k, wire.closed_loop.norm)
    }

    /// ζ = −ln|z| / |ln z| of a discrete system's least damped pole: the reduced
    /// controller's ringing pole at z = −0.9885 of the module docs (ζ = 0.011567 over
    /// √(0.011567² + π²), 0.003682 to 1e-6 of the rounded pole), a pole at 0 and a real
    /// positive one count as 1, one outside the unit circle below 0; none for a continuous
    /// system.
    #[test]
    fn least_damping_is_that_of_the_least_damped_pole() {
        let diag = |p: &[f64], time: TimeBase| {
            let n = p.len();
            let a = crate::linalg::Mat::from_fn(n, n, |i, j| if i == j { p[i] } else { 0.0 });
            let b = crate::linalg::Mat::from_element(n, 1, 1.0);
            let c = crate::linalg::Mat::from_element(1, n, 1.0);
            StateSpace::new(a, b, c, crate::linalg::Mat::zeros(1, 1), time).unwrap()
        };
        let dt = TimeBase::Discrete { dt: 0.01 };
        let z = least_damping(&diag(&[0.5, 0.0, -0.9885], dt)).unwrap();
        let want = 0.9885f64.ln().abs() / 0.9885f64.ln().hypot(std::f64::consts::PI);
        assert!((z - want).abs() <= 1e-12 && (z - 0.003682).abs() < 1e-6, "{z} vs {want}");
        assert_eq!(least_damping(&diag(&[0.5, 0.0], dt)), Some(1.0));
        assert!(least_damping(&diag(&[0.5, 1.01], dt)).unwrap() < 0.0);
        assert_eq!(least_damping(&diag(&[-1.0], TimeBase::Continuous)), None);
    }

    /// The closed-loop norm is a property of the transfer function: the same controller in
    /// its Schur coordinates (what `balred` returns at full order) must give the same value.
    /// Without the balanced state scaling of the closed loop, the norm's level-set test lost
    /// the crossings of the default x design's flat peak in those coordinates and returned
    /// the DC value 1.046883 instead of the peak 1.048240 at 8.94 rad/s.
    #[test]
    fn closed_loop_norm_does_not_depend_on_the_controller_coordinates() {
        let (plant, k, design) = x_design();
        let full = closed_loop_norm(&plant, &k).unwrap().unwrap();
        // The design's own closed-loop check (synthesize, continuous controller before its
        // Tustin map; the map is exact, so the same to the norm's 2e-10 and the rounding
        // of the map): 1.048240419401924.
        assert!((full - design).abs() <= 1e-8 * design, "{full} vs {design}");
        let rotated = balred(&k, k.nstates(), Method::Truncation).unwrap().sys;
        assert!((rotated.a.clone() - &k.a).norm() > 1e-3, "the coordinates differ");
        let g = closed_loop_norm(&plant, &rotated).unwrap().unwrap();
        assert!((g - full).abs() <= 1e-8 * full, "{g} vs {full}");
    }

    /// The search's answer meets its own criterion, and no lower order of the same
    /// candidate list does: the order returned is the least (checked by trying every
    /// candidate below it with the same closed-loop norm). A ratio below 1 admits nothing.
    #[test]
    fn the_order_found_is_the_least_that_meets_the_criterion() {
        let (plant, k, _) = x_design();
        let opts = AutoOptions {
            candidates: vec![(Weighting::ClosedLoop, Method::SingularPerturbation)],
            gamma_ratio: 1.05,
        };
        let found = auto_order(&plant, &k, &opts, |_| None).unwrap();
        let r = found.reduction.order;
        assert!(r < k.nstates(), "order {r} of {}", k.nstates());
        assert!(found.gamma <= 1.05 * found.full_gamma, "{found:?}");
        let again = closed_loop_norm(&plant, &found.reduction.sys).unwrap().unwrap();
        assert_eq!(again, found.gamma);
        for lower in 1..r {
            let red = reduce_candidate(
                &plant,
                &k,
                lower,
                Weighting::ClosedLoop,
                Method::SingularPerturbation,
            );
            if let Ok(red) = red {
                let g = closed_loop_norm(&plant, &red.sys).unwrap();
                assert!(!g.is_some_and(|g| g <= 1.05 * found.full_gamma), "order {lower}: {g:?}");
            }
        }
        let none = AutoOptions { gamma_ratio: 0.5, ..opts };
        let e = auto_order(&plant, &k, &none, |_| None).unwrap_err();
        assert!(matches!(e, AutoError::NoOrder { .. }), "{e}");
        assert!(
            e.to_string().starts_with("no order keeps the closed loop stable within -50 %"),
            "{e}"
        );
    }
}
