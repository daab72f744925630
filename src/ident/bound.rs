//! The nominal model and the cover over many experiments (thesis section 5.1.1, appendix A).
//!
//! # Purpose
//! Given models `Ĝ_i` (the low-order models of experiments i = 1 … m, on a common grid) with
//! their bounds — `Δ_i = Δn_i + |Ĝn_i − Ĝl_i|` (eq. 3.27, with bias) or `Δn_i` alone
//! (variance only, as the thesis' footnote 2 of section 5.1.1) — and a nominal model `Ĝ_nom`,
//! the cover is
//!
//! ```text
//! ΔG,max(ω) = max_i ( |Ĝ_i(e^{jωT}) − Ĝ_nom(e^{jωT})| + Δ_i(ω) ),
//! ```
//! so that every experiment's uncertainty disk lies inside the nominal's: `|G − Ĝ_nom| ≤
//! ΔG,max` for every G any experiment allows. Also: the per-frequency maxima of the
//! disturbance spectra Φv,i and of the actuator gains |TF_u,i|, and which experiment sets each.
//!
//! # Method
//! `--nominal auto` takes the experiment j whose cover (with bias) has the smallest mean of
//! `ln ΔG,max^{(j)}(ω)` over the log-spaced grid, i.e. the smallest
//! `∫ ln ΔG,max d(ln ω)` — a scale-free average that does not let the (huge, equal for all)
//! values near the Nyquist frequency decide. Ties go to the first file. Cost O(m² · grid).
//!
//! # References
//! - Y. C. Zhu, "Estimation of transfer functions: asymptotic theory and a bound of model
//!   uncertainty", Int. J. Control 49(6), 1989.
//! - The thesis, section 5.1.1 (nominal model), appendix A (covers with and without bias).
//!
//! # Errors
//! [`BoundError`]: no models, or models at different sample times, axes or grids.

use crate::lti::StateSpace;
use nalgebra::Complex;

/// One experiment's model as `bound` needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundModel {
    /// Its name (the model file as given).
    pub name: String,
    /// The axis, if known.
    pub axis: Option<String>,
    /// Sample time, s.
    pub dt: f64,
    /// The grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// The low-order model's response Ĝl.
    pub g: Vec<Complex<f64>>,
    /// Zhu's 3σ bound Δn.
    pub delta_n: Vec<f64>,
    /// The bias |Ĝn − Ĝl|.
    pub bias: Vec<f64>,
    /// Disturbance spectrum Φv.
    pub phi_v: Vec<f64>,
    /// |TF_u|, if the model has an actuator model.
    pub actuator_gain: Option<Vec<f64>>,
    /// The low-order model.
    pub low_order: StateSpace,
}

/// How to choose the nominal model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NominalChoice {
    /// The model whose cover has the least log-average (see the module documentation).
    Auto,
    /// The model at this index.
    Index(usize),
}

/// The criterion used by [`NominalChoice::Auto`], as recorded in artifacts.
pub const AUTO_CRITERION: &str =
    "least mean over the log-spaced grid of ln ΔG,max (cover with bias): min ∫ ln ΔG,max d(ln ω)";

/// The nominal model, the cover and the per-frequency maxima.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// The axis of the models, if known.
    pub axis: Option<String>,
    /// Sample time, s.
    pub dt: f64,
    /// The grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// The nominal low-order model.
    pub nominal: StateSpace,
    /// Its index in `models`.
    pub nominal_index: usize,
    /// Its name.
    pub nominal_file: String,
    /// Its response on the grid.
    pub nominal_response: Vec<Complex<f64>>,
    /// ΔG,max with the bias parts.
    pub cover: Vec<f64>,
    /// ΔG,max with Δn only.
    pub cover_variance_only: Vec<f64>,
    /// Which model sets `cover` at each frequency.
    pub cover_set_by: Vec<usize>,
    /// Which model sets `cover_variance_only` at each frequency.
    pub cover_variance_only_set_by: Vec<usize>,
    /// max_i Φv,i.
    pub disturbance_spectrum_max: Vec<f64>,
    /// Which model sets it.
    pub disturbance_set_by: Vec<usize>,
    /// max_i |TF_u,i| over the models that have one (empty if none has).
    pub actuator_gain_max: Vec<f64>,
    /// Which model sets it.
    pub actuator_set_by: Vec<usize>,
    /// The model names.
    pub models: Vec<String>,
    /// The auto criterion's value for each candidate (mean ln cover).
    pub nominal_scores: Vec<f64>,
    /// Warnings.
    pub warnings: Vec<String>,
}

/// Models that cannot be combined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BoundError {
    /// No models given.
    #[error("no model files given")]
    NoModels,
    /// A model at another sample time.
    #[error("sample time {found} s differs from {expected} s of {first}: models must share the sample time")]
    SampleTime {
        /// The model.
        model: String,
        /// The first model's name.
        first: String,
        /// The first model's dt.
        expected: f64,
        /// This model's dt.
        found: f64,
    },
    /// A model of another axis.
    #[error(
        "axis {found} differs from axis {expected} of {first}: models must be of the same axis"
    )]
    Axis {
        /// The model.
        model: String,
        /// The first model's name.
        first: String,
        /// The first model's axis.
        expected: String,
        /// This model's axis.
        found: String,
    },
    /// A model on another frequency grid.
    #[error("frequency grid differs from {first}'s ({reason}): identify all experiments with the same grid options")]
    Grid {
        /// The model.
        model: String,
        /// The first model's name.
        first: String,
        /// What differs.
        reason: String,
    },
    /// A nominal index out of range.
    #[error("nominal model index {index} out of range for {count} models")]
    NominalIndex {
        /// The index.
        index: usize,
        /// The number of models.
        count: usize,
    },
}

fn check_compatible(models: &[BoundModel]) -> Result<(), BoundError> {
    let first = models.first().ok_or(BoundError::NoModels)?;
    let axis_name = |a: &Option<String>| a.clone().unwrap_or_else(|| "unspecified".into());
    for m in &models[1..] {
        if (m.dt - first.dt).abs() > 1e-9 * first.dt {
            return Err(BoundError::SampleTime {
                model: m.name.clone(),
                first: first.name.clone(),
                expected: first.dt,
                found: m.dt,
            });
        }
        if m.axis != first.axis {
            return Err(BoundError::Axis {
                model: m.name.clone(),
                first: first.name.clone(),
                expected: axis_name(&first.axis),
                found: axis_name(&m.axis),
            });
        }
        if m.omega_rad_s.len() != first.omega_rad_s.len() {
            return Err(BoundError::Grid {
                model: m.name.clone(),
                first: first.name.clone(),
                reason: format!(
                    "{} points against {}",
                    m.omega_rad_s.len(),
                    first.omega_rad_s.len()
                ),
            });
        }
        if let Some((i, (a, b))) = m
            .omega_rad_s
            .iter()
            .zip(&first.omega_rad_s)
            .enumerate()
            .find(|(_, (a, b))| (*a - *b).abs() > 1e-9 * b.abs())
        {
            return Err(BoundError::Grid {
                model: m.name.clone(),
                first: first.name.clone(),
                reason: format!("point {i} is {a} rad/s against {b} rad/s"),
            });
        }
    }
    Ok(())
}

/// The cover around model `j` and the arg max at each frequency.
fn cover_around(models: &[BoundModel], j: usize, with_bias: bool) -> (Vec<f64>, Vec<usize>) {
    let npts = models[j].omega_rad_s.len();
    let mut cover = vec![f64::NEG_INFINITY; npts];
    let mut who = vec![0; npts];
    for (i, m) in models.iter().enumerate() {
        for k in 0..npts {
            let d = if with_bias { m.delta_n[k] + m.bias[k] } else { m.delta_n[k] };
            let v = (m.g[k] - models[j].g[k]).norm() + d;
            if v > cover[k] {
                cover[k] = v;
                who[k] = i;
            }
        }
    }
    (cover, who)
}

fn max_with_index<'a>(
    series: impl Iterator<Item = (usize, &'a [f64])>,
    npts: usize,
) -> (Vec<f64>, Vec<usize>) {
    let mut best = vec![f64::NEG_INFINITY; npts];
    let mut who = vec![0; npts];
    let mut any = false;
    for (i, s) in series {
        any = true;
        for k in 0..npts {
            if s[k] > best[k] {
                best[k] = s[k];
                who[k] = i;
            }
        }
    }
    if any {
        (best, who)
    } else {
        (Vec::new(), Vec::new())
    }
}

/// The nominal model, the covers and the maxima. See the module documentation.
pub fn compute_bound(models: &[BoundModel], nominal: NominalChoice) -> Result<Bound, BoundError> {
    check_compatible(models)?;
    let npts = models[0].omega_rad_s.len();
    let scores: Vec<f64> = (0..models.len())
        .map(|j| {
            let (c, _) = cover_around(models, j, true);
            c.iter().map(|v| v.max(f64::MIN_POSITIVE).ln()).sum::<f64>() / npts.max(1) as f64
        })
        .collect();
    let j = match nominal {
        NominalChoice::Index(i) if i < models.len() => i,
        NominalChoice::Index(index) => {
            return Err(BoundError::NominalIndex { index, count: models.len() })
        }
        NominalChoice::Auto => {
            let mut best = 0;
            for (i, s) in scores.iter().enumerate() {
                if *s < scores[best] {
                    best = i;
                }
            }
            best
        }
    };
    let (cover, cover_set_by) = cover_around(models, j, true);
    let (cover_v, cover_v_set_by) = cover_around(models, j, false);
    let (dist, dist_by) =
        max_with_index(models.iter().enumerate().map(|(i, m)| (i, m.phi_v.as_slice())), npts);
    let (act, act_by) = max_with_index(
        models.iter().enumerate().filter_map(|(i, m)| m.actuator_gain.as_deref().map(|a| (i, a))),
        npts,
    );
    let mut warnings = Vec::new();
    let without: Vec<&str> =
        models.iter().filter(|m| m.actuator_gain.is_none()).map(|m| m.name.as_str()).collect();
    if act.is_empty() {
        // Not an XY-table run (no PD force column): say so once, plainly.
        warnings.push(
            "no model has an actuator model TF_u (identified only when the run has a force column, identify's actuator output): actuator_gain_max is empty, so `weights` cannot fit Wu from this bound".to_string(),
        );
    } else if !without.is_empty() {
        warnings.push(format!(
            "no actuator model (TF_u) in {}: actuator_gain_max is over the others",
            without.join(", ")
        ));
    }
    Ok(Bound {
        axis: models[0].axis.clone(),
        dt: models[0].dt,
        omega_rad_s: models[0].omega_rad_s.clone(),
        nominal: models[j].low_order.clone(),
        nominal_index: j,
        nominal_file: models[j].name.clone(),
        nominal_response: models[j].g.clone(),
        cover,
        cover_variance_only: cover_v,
        cover_set_by,
        cover_variance_only_set_by: cover_v_set_by,
        disturbance_spectrum_max: dist,
        disturbance_set_by: dist_by,
        actuator_gain_max: act,
        actuator_set_by: act_by,
        models: models.iter().map(|m| m.name.clone()).collect(),
        nominal_scores: scores,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;
    use crate::lti::TimeBase;

    fn model(name: &str, g: f64, delta: f64, bias: f64) -> BoundModel {
        let sys =
            StateSpace::gain(Mat::from_element(1, 1, g), TimeBase::Discrete { dt: 0.02 }).unwrap();
        BoundModel {
            name: name.into(),
            axis: Some("x".into()),
            dt: 0.02,
            omega_rad_s: vec![1.0, 10.0],
            g: vec![Complex::new(g, 0.0), Complex::new(g, 0.5)],
            delta_n: vec![delta; 2],
            bias: vec![bias; 2],
            phi_v: vec![g, 1.0],
            actuator_gain: Some(vec![2.0 * g, 1.0]),
            low_order: sys,
        }
    }

    #[test]
    fn auto_picks_the_middle_model_and_the_cover_contains_all() {
        let ms =
            [model("a", 1.0, 0.1, 0.01), model("b", 1.2, 0.1, 0.01), model("c", 1.5, 0.1, 0.01)];
        let b = compute_bound(&ms, NominalChoice::Auto).unwrap();
        // Covers around a, b, c: 0.61, 0.41, 0.61 (+ the Δ of the farthest model): b wins.
        assert_eq!(b.nominal_index, 1);
        assert!((b.cover[0] - (0.3 + 0.11)).abs() < 1e-15, "{:?}", b.cover);
        assert_eq!(b.cover_set_by[0], 2);
        assert!((b.cover_variance_only[0] - 0.4).abs() < 1e-15);
        for m in &ms {
            for k in 0..2 {
                let need = (m.g[k] - b.nominal_response[k]).norm() + m.delta_n[k] + m.bias[k];
                assert!(need <= b.cover[k]);
            }
        }
        assert_eq!(b.disturbance_spectrum_max, vec![1.5, 1.0]);
        assert_eq!(b.actuator_gain_max[0], 3.0);
    }

    #[test]
    fn refuses_mixed_sample_times_and_axes() {
        let mut m2 = model("b", 1.2, 0.1, 0.0);
        m2.dt = 0.01;
        let e = compute_bound(&[model("a", 1.0, 0.1, 0.0), m2], NominalChoice::Auto).unwrap_err();
        assert!(matches!(e, BoundError::SampleTime { .. }), "{e}");
        let mut m2 = model("b", 1.2, 0.1, 0.0);
        m2.axis = Some("y".into());
        let e = compute_bound(&[model("a", 1.0, 0.1, 0.0), m2], NominalChoice::Auto).unwrap_err();
        assert!(matches!(e, BoundError::Axis { .. }), "{e}");
        assert!(matches!(compute_bound(&[], NominalChoice::Auto), Err(BoundError::NoModels)));
    }
}
