//! The weights of the measurement channels of a multi-measurement design (issue 18: the
//! camera and the shaft-end encoders read by one second loop).
//!
//! Purpose
//! -------
//! The generalized plant with several measurements ([`crate::synth::fig54::fig54_channels`]) gives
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
//! The design with several measurements ([`design_channels`]) is the XY flow of
//! `synth::xy::design_xy` on the plant of [`crate::synth::fig54::fig54_channels`]: the nominal
//! model of every channel mapped to s by the inverse Tustin map, `We`'s scale tuned to the
//! largest with γ ≤ 1 when asked, the central controller at (1 + margin) γ_opt mapped to the
//! first loop's 0.01 s by Tustin, its prefilter scaled for a unit static gain from r to the
//! tracked measurement on the nominal model.
//!
//! Errors
//! ------
//! [`WeightError`]: a text that does not parse, bad grids or covers, a fit that fails.
//! [`XyError`]: the design's (a nominal model that does not fit the channels, the bilinear
//! maps, the synthesis, the tuning).

use crate::lti::discretize::{c2d_tustin, d2c_tustin};
use crate::lti::{GeneralizedPlant, StateSpace};
use crate::synth::fig54::{fig54_channels, Channel};
use crate::synth::fit::{self, fit_upper_envelope};
use crate::synth::hinf::{hinfsyn, HinfDesign};
use crate::synth::weights::AxisWeights;
use crate::synth::weights::{
    min_ratio, options, positive, FitDirective, FitInfo, Margin, Weight, WeightError, WeightName,
};
use crate::synth::xy::{
    dc_gains, tune_we_with, with_unit_static_gain_channels, WeTuning, XyError, XyOptions,
    CONTROLLER_DT,
};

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

/// The result of a design with several measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelDesign {
    /// The continuous-time H∞ design.
    pub hinf: HinfDesign,
    /// The delivered controller `[Cpf, −Cfb_1 … −Cfb_p]`, discrete at 0.01 s.
    pub controller: StateSpace,
    /// The scale of `We` used.
    pub we_scale: f64,
    /// The tuning of `We`, when asked.
    pub tuning: Option<WeTuning>,
    /// The generalized plant (continuous).
    pub plant: GeneralizedPlant,
    /// The prefilter's scale for the unit static gain (None: it could not be set).
    pub prefilter_scale: Option<f64>,
}

/// The design with the measurement channels `channels` (module documentation) around the
/// discrete nominal model `nominal` (one input, an output per channel, the tracked one first)
/// with the axis' weights `w` (`Vr`, `We`, `Wu`, the reference model and noise; its `Vd` and
/// `Vn` are replaced by the channels').
pub fn design_channels(
    nominal: &StateSpace,
    w: &AxisWeights,
    channels: &[ChannelWeights],
    opts: &XyOptions,
) -> Result<ChannelDesign, XyError> {
    if !nominal.time.is_discrete() {
        return Err(XyError::NominalNotDiscrete);
    }
    let g = d2c_tustin(nominal, None).map_err(|source| XyError::Bilinear {
        what: "inverse Tustin map of the nominal model",
        source,
    })?;
    let chans: Vec<Channel> = channels.iter().map(ChannelWeights::channel).collect();
    let plant_at = |c: f64| -> Result<GeneralizedPlant, XyError> {
        let we = w.we_shape.tf.scaled(c);
        Ok(fig54_channels(
            &g,
            &w.vr.tf,
            &chans,
            &we,
            &w.wu.tf,
            w.reference_noise,
            &w.reference_model(),
        )?)
    };
    let tuning = if opts.tune_we {
        Some(tune_we_with(w.we_scale, &plant_at, &opts.hinf, opts.we_tol_rel)?)
    } else {
        None
    };
    let we_scale = tuning.as_ref().map_or(w.we_scale, |t| t.we_scale);
    let plant = plant_at(we_scale)?;
    let hinf = hinfsyn(&plant, &opts.hinf)?;
    let k = c2d_tustin(&hinf.controller, CONTROLLER_DT, None)
        .map_err(|source| XyError::Bilinear { what: "Tustin map of the controller", source })?;
    let (controller, prefilter_scale) =
        match dc_gains(&g, 0).and_then(|g0| with_unit_static_gain_channels(&k, &g0)) {
            Some((k, alpha)) => (k, Some(alpha)),
            None => (k, None),
        };
    Ok(ChannelDesign { hinf, controller, we_scale, tuning, plant, prefilter_scale })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::TimeBase;

    /// A two-output first loop `G_0 = 40/((s+4)(s+10))`, `G_1 = G_0 (s+20)/20` (an encoder
    /// that sees the motion earlier), the thesis-like weights, at the models' 0.01 s.
    fn two_output_case() -> (StateSpace, AxisWeights, Vec<ChannelWeights>) {
        let t = |s: &str| crate::synth::tfparse::parse_tf(s).unwrap();
        let g0 = crate::synth::weights::rational_statespace(&t("40/((s+4)*(s+10))"));
        let n = g0.nstates();
        let c1 = {
            // (s + 20)/20 · G_0: C_1 = (C A + 20 C)/20 (G_0 strictly proper, D = 0).
            let ca = &g0.c * &g0.a;
            (ca + &g0.c * 20.0) / 20.0
        };
        let mut c = crate::linalg::Mat::zeros(2, n);
        c.row_mut(0).copy_from(&g0.c.row(0));
        c.row_mut(1).copy_from(&c1.row(0));
        let g = StateSpace::new(
            g0.a.clone(),
            g0.b.clone(),
            c,
            crate::linalg::Mat::zeros(2, 1),
            TimeBase::Continuous,
        )
        .unwrap();
        let nominal = c2d_tustin(&g, 0.01, None).unwrap();
        let weight = |name, text: &str| Weight::parse(name, text).unwrap();
        let w = AxisWeights {
            vr: weight(WeightName::Vr, "75.6/((s+4.6)^2*(s+6)^2)"),
            vd: weight(WeightName::Vd, "0.01*(s+1)/(s+10)"),
            vn: weight(WeightName::Vn, "5e-5"),
            we_shape: weight(WeightName::We, "(s+60)/(s+1.5)"),
            we_scale: 1.0,
            wu: weight(WeightName::Wu, "0.5*(s+2)/(s+40)"),
            reference_noise: 1e-4,
            reference_delay_samples: 0,
            reference_delay_dt_s: 1.0,
        };
        let ch = |column: &str, vd: &str, vn: &str| ChannelWeights {
            column: column.into(),
            vd: weight(WeightName::Vd, vd),
            vn: weight(WeightName::Vn, vn),
            fit: FitInfo { order: 1, tried: vec![], tolerance_met: true },
            margin_cover: Margin { min_ratio: 1.0, at_rad_s: 1.0 },
        };
        let channels = vec![
            ch("x_m", "0.01*(s+1)/(s+10)", "5e-5"),
            ch("enc_r_x", "0.002*(s+1)/(s+10)", "3e-6"),
        ];
        (nominal, w, channels)
    }

    /// Output 0 of a system.
    fn row0(sys: &StateSpace) -> StateSpace {
        StateSpace::new(
            sys.a.clone(),
            sys.b.clone(),
            sys.c.rows(0, 1).into_owned(),
            sys.d.rows(0, 1).into_owned(),
            sys.time,
        )
        .unwrap()
    }

    #[test]
    fn the_design_with_two_measurements_reaches_gamma_one_and_unit_static_gain() {
        let (nominal, w, channels) = two_output_case();
        let opts = XyOptions { tune_we: true, ..XyOptions::default() };
        let d = design_channels(&nominal, &w, &channels, &opts).unwrap();
        assert_eq!((d.controller.ninputs(), d.controller.noutputs()), (3, 1));
        assert_eq!(d.controller.time, TimeBase::Discrete { dt: CONTROLLER_DT });
        assert_eq!((d.plant.nmeas, d.plant.ncon), (3, 1));
        // Tuned to the edge of γ = 1: γ_opt within the bracket of 1.
        let t = d.tuning.as_ref().unwrap();
        assert!(t.we_scale_upper.is_finite() && d.hinf.gamma <= 1.0 + 1e-3, "{}", d.hinf.gamma);
        // The closed loop with the discrete nominal model: unit static gain from r to y_0,
        // T(0) = G_0 K_r / (1 − K_1 G_0 − K_2 G_1) at z = 1, to the rounding of the DC solves.
        let g0 = dc_gains(&nominal, 0).unwrap();
        let k0 = |col: usize| -> f64 {
            let k = &d.controller;
            let x = (crate::linalg::Mat::identity(k.nstates(), k.nstates()) - &k.a)
                .lu()
                .solve(&k.b.column(col).into_owned())
                .unwrap();
            (k.c.row(0) * x)[(0, 0)] + k.d[(0, col)]
        };
        let t0 = g0[0] * k0(0) / (1.0 - k0(1) * g0[0] - k0(2) * g0[1]);
        assert!((t0 - 1.0).abs() < 1e-9, "{t0}");
        assert!(d.prefilter_scale.is_some());
        // One measurement more cannot make γ_opt worse (the camera alone is admissible).
        let again = XyOptions { tune_we: false, ..opts.clone() };
        let w1 = AxisWeights { we_scale: d.we_scale, ..w.clone() };
        let single = design_channels(&row0(&nominal), &w1, &channels[..1], &again).unwrap();
        assert!(
            d.hinf.gamma <= single.hinf.gamma * (1.0 + 2e-4),
            "{} vs {}",
            d.hinf.gamma,
            single.hinf.gamma
        );
    }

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
