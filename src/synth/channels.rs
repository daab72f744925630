//! The weights of the measurement channels of a multi-measurement design (issue 18: the
//! camera and the shaft-end encoders read by one second loop).
//!
//! Purpose
//! -------
//! The generalized plant with several measurements ([`crate::synth::xy::fig54_channels`]) gives
//! each channel k its own model-error weight `Vd_k` and noise weight `Vn_k`. The bound gives
//! each channel its cover ΔG_k (`bound --` of multi-output models, the `channels`). A
//! controller is robustly stable against independent channel errors `|Δ_k| ≤ ΔG_k` iff
//! `Σ_k |T_k| ΔG_k < 1` (`eval::margins`), and a design with ‖T_zw‖∞ ≤ γ has
//! `Σ_k |T_k| |Wu Vd_k| ≤ √p γ` (Cauchy–Schwarz over the row `[Wu T_k Vd_k]`). So
//! ```text
//!   |Wu(jω) Vd_k(jω)| ≥ √p · m · ΔG_k(ω)      for every channel k,
//! ```
//! with the robust margin m of the weights spec, makes a design with γ ≤ 1 certify the column
//! condition with the margin m. The camera's channel also bounds the output disturbance,
//! `|Vd_0| ≥ sqrt Φd` (the single-measurement weights' bound).
//!
//! Method
//! ------
//! Each `Vd_k` is fitted to `L_k = max(floor_k, √p m ΔG_k / |Wu|)` with the axis' `Vd` fit
//! directive ([`crate::synth::fit::fit_upper_envelope`]: lowest order meeting the tightness
//! tolerance, on the bound's grid and a 4× denser one, the bound interpolated in log–log), and
//! checked on the dense grid; `Vn_k` is given as text (an encoder's noise is its quantisation,
//! `δ/√12` for a step δ, far below the camera's).
//!
//! Errors
//! ------
//! [`WeightError`]: a text that does not parse, bad grids or covers, a fit that fails.

use crate::synth::fit::{self, fit_upper_envelope};
use crate::synth::weights::{
    min_ratio, options, positive, FitDirective, FitInfo, Margin, Weight, WeightError, WeightName,
};
use crate::synth::xy::Channel;

/// What the weights of one channel are fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelDemand {
    /// The CSV column of the measurement.
    pub column: String,
    /// ΔG_k on the grid.
    pub cover: Vec<f64>,
    /// A lower bound `Vd_k` must meet besides the cover (the camera's sqrt Φd), if any.
    pub floor: Option<Vec<f64>>,
    /// The noise weight `Vn_k` as text.
    pub vn: String,
}

/// The weights of one channel with their fit report.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelWeights {
    /// The CSV column of the measurement.
    pub column: String,
    /// `Vd_k`.
    pub vd: Weight,
    /// `Vn_k`.
    pub vn: Weight,
    /// The fit of `Vd_k`.
    pub fit: FitInfo,
    /// `|Wu Vd_k| / (√p ΔG_k)` on the dense grid: at least m where the design certifies the
    /// column condition with the margin m.
    pub margin_cover: Margin,
}

impl ChannelWeights {
    /// The channel of the generalized plant.
    pub fn channel(&self) -> Channel {
        Channel { vd: self.vd.tf.clone(), vn: self.vn.tf.clone() }
    }
}

/// Fits `Vd_k` of every channel to `max(floor_k, √p m ΔG_k / |Wu|)` on the grid `omega`
/// (module documentation) with the fit directive `vd_fit` and the robust margin `m`.
pub fn channel_weights(
    omega: &[f64],
    demands: &[ChannelDemand],
    wu: &Weight,
    vd_fit: &FitDirective,
    robust_margin: f64,
) -> Result<Vec<ChannelWeights>, WeightError> {
    let m = positive("robust_margin", robust_margin)?;
    fit::check_grid(omega)?;
    let opts = options(vd_fit)?;
    let scale = (demands.len() as f64).sqrt() * m;
    let dense = fit::dense_grid(omega);
    let (wu_mag, wu_dense) = (wu.magnitude(omega), wu.magnitude(&dense));
    demands
        .iter()
        .map(|d| {
            fit::check_values("cover", &d.cover, omega.len())?;
            let target: Vec<f64> =
                d.cover.iter().zip(&wu_mag).map(|(c, w)| scale * c / w).collect();
            let mut lower = target.clone();
            if let Some(floor) = &d.floor {
                fit::check_values("floor", floor, omega.len())?;
                for (l, f) in lower.iter_mut().zip(floor) {
                    *l = l.max(*f);
                }
            }
            let lower_dense = fit::interp_loglog(omega, &lower, &dense);
            let f = fit_upper_envelope(omega, &lower, &dense, &lower_dense, &opts)?;
            let vd = Weight::from_coefficients(WeightName::Vd, f.text.clone(), f.tf.num, f.tf.den)?;
            let vn = Weight::parse(WeightName::Vn, &d.vn)?;
            let product: Vec<f64> =
                vd.magnitude(&dense).iter().zip(&wu_dense).map(|(v, w)| v * w).collect();
            let sqrt_p = (demands.len() as f64).sqrt();
            let cover_dense: Vec<f64> =
                fit::interp_loglog(omega, &d.cover, &dense).iter().map(|c| sqrt_p * c).collect();
            Ok(ChannelWeights {
                column: d.column.clone(),
                vd,
                vn,
                fit: FitInfo { order: f.order, tried: f.tried, tolerance_met: f.tolerance_met },
                margin_cover: min_ratio(&dense, &product, &cover_dense),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_channel_covers_root_p_times_m_times_its_cover() {
        let omega: Vec<f64> = (0..120).map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / 119.0)).collect();
        // A resonant cover for the camera, a flat small one for an encoder.
        let camera: Vec<f64> =
            omega.iter().map(|w| 2e-3 + 0.05 / (1.0 + ((w - 24.0) / 3.0).powi(2))).collect();
        let encoder: Vec<f64> = omega.iter().map(|w| 1e-3 * (1.0 + w / 50.0)).collect();
        let wu = Weight::parse(WeightName::Wu, "5*(s+2)/(s+40)").unwrap();
        let directive = FitDirective {
            max_order: 4,
            tolerance_db: 1.0,
            margin: 1.01,
            f_rms_n: None,
            floor_below_rad_s: None,
            floor_gain: None,
        };
        let demands = [
            ChannelDemand {
                column: "x_m".into(),
                cover: camera.clone(),
                floor: None,
                vn: "5e-5".into(),
            },
            ChannelDemand {
                column: "enc_r_x".into(),
                cover: encoder.clone(),
                floor: None,
                vn: "3e-6".into(),
            },
        ];
        let m = 1.5;
        let w = channel_weights(&omega, &demands, &wu, &directive, m).unwrap();
        assert_eq!(w.len(), 2);
        for (cw, cover) in w.iter().zip([&camera, &encoder]) {
            // The fit meets its lower bound on the dense grid (with the fit's margin 1.01 on
            // the grid and a small interpolation loss between its points).
            assert!(cw.margin_cover.min_ratio >= m * 0.99, "{}: {:?}", cw.column, cw.margin_cover);
            for (i, &om) in omega.iter().enumerate() {
                let product = cw.vd.magnitude(&[om])[0] * wu.magnitude(&[om])[0];
                assert!(
                    product >= 2f64.sqrt() * m * cover[i] * (1.0 - 1e-9),
                    "{} at {om}",
                    cw.column
                );
            }
        }
        assert_eq!(w[1].vn.tf.num, vec![3e-6]);
        // A floor is met too.
        let floor: Vec<f64> = vec![0.5; omega.len()];
        let mut with_floor = demands.clone();
        with_floor[0].floor = Some(floor);
        let w = channel_weights(&omega, &with_floor, &wu, &directive, m).unwrap();
        assert!(w[0].vd.magnitude(&omega).iter().all(|&v| v >= 0.5 * (1.0 - 1e-9)));
        // Bad input is refused.
        assert!(channel_weights(&omega, &demands, &wu, &directive, 0.0).is_err());
        let mut short = demands.clone();
        short[1].cover.pop();
        assert!(channel_weights(&omega, &short, &wu, &directive, m).is_err());
        let mut bad = demands.clone();
        bad[1].vn = "s+".into();
        assert!(channel_weights(&omega, &bad, &wu, &directive, m).is_err());
    }
}
