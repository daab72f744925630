//! The weights of the measurement channels of a multi-measurement design (issue 18: the
//! camera and the shaft-end encoders read by one second loop).
//!
//! Purpose
//! -------
//! The generalized plant with several measurements ([`crate::synth::fig54::fig54_channels`]) gives
//! each channel k its own model-error weight `Vd_k` and noise weight `Vn_k`. The bound gives
//! each channel its cover ΔG_k (`bound --` of multi-output models, the `channels`). A
//! controller is robustly stable against independent channel errors `|Δ_k| ≤ ΔG_k` iff
//! `Σ_k |T_k| ΔG_k < 1` (`eval::margins`). A design with ‖T_zw‖∞ ≤ γ bounds the row
//! `[Wu T_k Vd_k]` (from the channels' model-error inputs to the control weight's output) by γ
//! in the Euclidean norm. With shares `s_k(ω) = α_k(ω)² > 0`, `Σ_k s_k ≤ 1`, and
//! ```text
//!   |Wu(jω) Vd_k(jω)| · α_k(ω) ≥ m_k(ω) · ΔG_k(ω)      for every channel k,
//! ```
//! Cauchy–Schwarz gives `Σ_k |T_k| m_k ΔG_k ≤ Σ_k |Wu T_k Vd_k| α_k ≤ γ (Σ_k α_k²)^½ ≤ γ`: a
//! design with γ ≤ 1 certifies the column condition with the margin `min_k m_k ≥ m`, the
//! robust margin of the weights spec (grown with each channel's relative cover,
//! `m_k = m · min(R, max(1, ΔG_k/|Ĝ_k|))`, as the single-measurement weights grow it). Equal
//! shares `1/p` give the factor √p of the plain bound; the inequality is tight where
//! `α_k² ∝ |T_k| ΔG_k`, so shares that follow the channels' contributions of a design
//! ([`allocate_channels`]) certify the same condition with smaller weights, and a smaller
//! `Vd_0` is a smaller disturbance on the tracked measurement: a larger `We`. The camera's
//! channel also bounds the output disturbance, `|Vd_0| ≥ sqrt Φd` (the single-measurement
//! weights' bound).
//!
//! Method
//! ------
//! Each `Vd_k` is fitted to `L_k = max(floor_k, m_k ΔG_k / (α_k |Wu|))` with the axis' `Vd` fit
//! directive ([`crate::synth::fit::fit_upper_envelope`]: lowest order meeting the tightness
//! tolerance, on the bound's grid and a 4× denser one, the bound interpolated in log–log), and
//! checked on the dense grid; `Vn_k` is given as text (an encoder's noise is its quantisation,
//! `δ/√12` for a step δ, far below the camera's).
//!
//! The shares ([`allocate_channels`]) start equal; each further round designs with the last
//! round's weights (`We` tuned), takes the channels' contributions `c_k = |T_k| ΔG_k` of that
//! design on the grid, smoothed over a fifth of a decade, and sets `s_k = max(c_k / Σ_j c_j,
//! MIN_SHARE)` renormalised; the rounds end after three or where the shares settle, and the
//! round whose tuned `We` scale is largest is kept (a larger scale is a tighter tracking
//! demand met with γ ≤ 1). Measured on the default plant's iteration 1 (three channels, R =
//! 1): equal shares tune `We` to 2.86, the contributions' shares (the camera's near 0.98) to
//! 6.45 (README, "Several measurements").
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
use crate::lti::freq::freqresp;
use crate::lti::{GeneralizedPlant, StateSpace};
use crate::synth::fig54::{fig54_channels, Channel};
use crate::synth::fit::{self, fit_upper_envelope};
use crate::synth::hinf::{hinfsyn, HinfDesign};
use crate::synth::weights::AxisWeights;
use crate::synth::weights::{
    min_ratio, options, FitDirective, FitInfo, Margin, Weight, WeightError, WeightName,
};
use crate::synth::xy::{
    dc_gains, tune_we_with, with_unit_static_gain_channels, WeTuning, XyError, XyOptions,
    CONTROLLER_DT,
};
use nalgebra::Complex;

/// What the weights of one channel are fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelDemand {
    /// The CSV column of the measurement.
    pub column: String,
    /// ΔG_k on the grid.
    pub cover: Vec<f64>,
    /// A lower bound `Vd_k` must meet besides the cover (the camera's sqrt Φd), if any.
    pub floor: Option<Vec<f64>>,
    /// The robust margin `m_k(ω)` on the grid (module documentation).
    pub margin: Vec<f64>,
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
    /// `|Wu Vd_k| α_k / ΔG_k` on the dense grid: at least m where the design certifies the
    /// column condition with the margin m.
    pub margin_cover: Margin,
    /// The share `s_k = α_k²` on the grid (empty: read from an artifact without it).
    pub share: Vec<f64>,
}

impl ChannelWeights {
    /// The channel of the generalized plant.
    pub fn channel(&self) -> Channel {
        Channel { vd: self.vd.tf.clone(), vn: self.vn.tf.clone() }
    }
}

/// The smallest share a channel is given (`α_k ≥ 0.1`): a channel the last design barely
/// used keeps a weight it can be used with in the next.
pub const MIN_SHARE: f64 = 0.01;

/// Rounds of [`allocate_channels`] after the equal shares (at most: the rounds end where
/// the shares move by no more than [`SHARES_SETTLED`] anywhere).
pub const ALLOCATION_ROUNDS: usize = 3;

/// The largest change of a share at which the shares count as settled.
pub const SHARES_SETTLED: f64 = 1e-3;

/// Equal shares `1/p` of `p` channels on a grid of `n` points.
pub fn equal_shares(p: usize, n: usize) -> Vec<Vec<f64>> {
    vec![vec![1.0 / p as f64; n]; p]
}

/// Fits `Vd_k` of every channel to `max(floor_k, m_k ΔG_k / (α_k |Wu|))` on the grid `omega`
/// (module documentation) with the fit directive `vd_fit` and the shares `shares[k][i] =
/// α_k(ω_i)²` (positive, summing to at most 1 at every point).
pub fn channel_weights(
    omega: &[f64],
    demands: &[ChannelDemand],
    wu: &Weight,
    vd_fit: &FitDirective,
    shares: &[Vec<f64>],
) -> Result<Vec<ChannelWeights>, WeightError> {
    fit::check_grid(omega)?;
    check_shares(shares, demands.len(), omega.len())?;
    let opts = options(vd_fit)?;
    let dense = fit::dense_grid(omega);
    let (wu_mag, wu_dense) = (wu.magnitude(omega), wu.magnitude(&dense));
    demands
        .iter()
        .zip(shares)
        .map(|(d, share)| {
            fit::check_values("cover", &d.cover, omega.len())?;
            fit::check_values("margin", &d.margin, omega.len())?;
            if let Some(&bad) = d.margin.iter().find(|&&m| !(m.is_finite() && m > 0.0)) {
                return Err(WeightError::BadScale { what: "robust_margin", value: bad });
            }
            let target: Vec<f64> = (0..omega.len())
                .map(|i| d.margin[i] * d.cover[i] / (share[i].sqrt() * wu_mag[i]))
                .collect();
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
            let alpha_dense: Vec<f64> =
                fit::interp_loglog(omega, share, &dense).iter().map(|s| s.sqrt()).collect();
            let vd_dense = vd.magnitude(&dense);
            let product: Vec<f64> =
                (0..dense.len()).map(|i| vd_dense[i] * wu_dense[i] * alpha_dense[i]).collect();
            let cover_dense = fit::interp_loglog(omega, &d.cover, &dense);
            Ok(ChannelWeights {
                column: d.column.clone(),
                vd,
                vn,
                fit: FitInfo { order: f.order, tried: f.tried, tolerance_met: f.tolerance_met },
                margin_cover: min_ratio(&dense, &product, &cover_dense),
                share: share.clone(),
            })
        })
        .collect()
}

/// Checks shares: `p` rows of `n` positive values summing to at most 1 (to rounding) at
/// every point.
fn check_shares(shares: &[Vec<f64>], p: usize, n: usize) -> Result<(), WeightError> {
    if shares.len() != p || shares.iter().any(|s| s.len() != n) {
        return Err(WeightError::BadScale { what: "channel shares (count)", value: p as f64 });
    }
    for i in 0..n {
        let mut sum = 0.0;
        for s in shares {
            if !(s[i].is_finite() && s[i] > 0.0) {
                return Err(WeightError::BadScale { what: "channel share", value: s[i] });
            }
            sum += s[i];
        }
        if sum > 1.0 + 1e-12 {
            return Err(WeightError::BadScale { what: "sum of the channel shares", value: sum });
        }
    }
    Ok(())
}

/// The contributions `c_k(ω) = |T_k(jω)| ΔG_k(ω)` of the channels to the column condition
/// (`eval::margins`), `T_k = K_k / (1 − Σ_j K_j G_j)`, for the continuous controller `k`
/// (`[K_r, K_1 … K_p]`) around the continuous nominal model `g` (a row per channel), at the
/// frequencies `omega` of the covers `covers[k]`.
pub fn contributions(
    k: &StateSpace,
    g: &StateSpace,
    omega: &[f64],
    covers: &[&[f64]],
) -> Vec<Vec<f64>> {
    let (kj, gj) = (freqresp(k, omega), freqresp(g, omega));
    let p = covers.len();
    let mut out = vec![vec![0.0; omega.len()]; p];
    for i in 0..omega.len() {
        let loop_gain: Complex<f64> = (0..p).map(|c| kj[i][(0, 1 + c)] * gj[i][(c, 0)]).sum();
        let s = Complex::new(1.0, 0.0) - loop_gain;
        for c in 0..p {
            out[c][i] = (kj[i][(0, 1 + c)] / s).norm() * covers[c][i];
        }
    }
    out
}

/// The shares that follow contributions (module documentation): each channel's
/// contribution smoothed in log frequency over `±SMOOTH_DECADES`, its share of the sum,
/// at least [`MIN_SHARE`], renormalised to sum 1. Where no channel contributes the shares are
/// equal.
pub fn shares_from(contributions: &[Vec<f64>], omega: &[f64]) -> Vec<Vec<f64>> {
    let p = contributions.len();
    let n = omega.len();
    let smoothed: Vec<Vec<f64>> = contributions
        .iter()
        .map(|c| {
            (0..n)
                .map(|i| {
                    let (lo, hi) = (
                        omega[i] * 10f64.powf(-SMOOTH_DECADES),
                        omega[i] * 10f64.powf(SMOOTH_DECADES),
                    );
                    let window: Vec<f64> = (0..n)
                        .filter(|&j| omega[j] >= lo && omega[j] <= hi)
                        .map(|j| c[j])
                        .collect();
                    window.iter().sum::<f64>() / window.len() as f64
                })
                .collect()
        })
        .collect();
    let mut shares = vec![vec![0.0; n]; p];
    for i in 0..n {
        let total: f64 = smoothed.iter().map(|c| c[i]).sum();
        let raw: Vec<f64> = (0..p)
            .map(|c| {
                if total > 0.0 && total.is_finite() {
                    smoothed[c][i] / total
                } else {
                    1.0 / p as f64
                }
            })
            .map(|v| v.max(MIN_SHARE))
            .collect();
        let sum: f64 = raw.iter().sum();
        for c in 0..p {
            shares[c][i] = raw[c] / sum;
        }
    }
    shares
}

/// Half-width of the smoothing window of [`shares_from`], in decades.
pub const SMOOTH_DECADES: f64 = 0.1;

/// One round of [`allocate_channels`].
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationRound {
    /// The tuned `We` scale of the round's design (None: its weights fit or its design
    /// failed, with the error).
    pub we_scale: Option<f64>,
    /// The failure, if any.
    pub error: Option<String>,
}

/// The shares, the channels' weights and the design of [`allocate_channels`].
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    /// The kept round's channel weights.
    pub channels: Vec<ChannelWeights>,
    /// Its design.
    pub design: ChannelDesign,
    /// Every round, equal shares first.
    pub rounds: Vec<AllocationRound>,
    /// The kept round.
    pub chosen: usize,
}

/// Why [`allocate_channels`] failed: the equal shares' weights or design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AllocationError {
    /// The weights fit.
    #[error("{0}")]
    Weights(#[from] WeightError),
    /// The design.
    #[error("{0}")]
    Design(#[from] XyError),
}

/// The channels' weights with shares that follow a design's contributions (module
/// documentation): equal shares first, then [`ALLOCATION_ROUNDS`] rounds, each from the last
/// design's contributions; the round with the largest tuned `We` scale is kept. `omega` and
/// the demands' covers are on the design's frequency axis; `opts.tune_we` is set.
///
/// # Errors
/// [`AllocationError`] where the equal shares' weights or design fail (a later round that
/// fails ends the rounds, and is recorded).
pub fn allocate_channels(
    nominal: &StateSpace,
    w: &AxisWeights,
    omega: &[f64],
    demands: &[ChannelDemand],
    vd_fit: &FitDirective,
    opts: &XyOptions,
) -> Result<Allocation, AllocationError> {
    let opts = XyOptions { tune_we: true, ..opts.clone() };
    let g = d2c_tustin(nominal, None).map_err(|source| XyError::Bilinear {
        what: "inverse Tustin map of the nominal model",
        source,
    })?;
    let covers: Vec<&[f64]> = demands.iter().map(|d| d.cover.as_slice()).collect();
    let mut shares = equal_shares(demands.len(), omega.len());
    let channels = channel_weights(omega, demands, &w.wu, vd_fit, &shares)?;
    let design = design_channels(nominal, w, &channels, &opts)?;
    let mut rounds = vec![AllocationRound { we_scale: Some(design.we_scale), error: None }];
    let mut best = (channels, design);
    let mut last = best.1.hinf.controller.clone();
    let mut chosen = 0;
    for round in 1..=ALLOCATION_ROUNDS {
        let next = shares_from(&contributions(&last, &g, omega, &covers), omega);
        // Shares that no longer move give the last round's weights again: the rounds end.
        let moved = next
            .iter()
            .zip(&shares)
            .flat_map(|(a, b)| a.iter().zip(b))
            .any(|(a, b)| (a - b).abs() > SHARES_SETTLED);
        if !moved {
            break;
        }
        shares = next;
        let attempt = channel_weights(omega, demands, &w.wu, vd_fit, &shares)
            .map_err(AllocationError::from)
            .and_then(|c| Ok((design_channels(nominal, w, &c, &opts)?, c)));
        match attempt {
            Ok((d, c)) => {
                rounds.push(AllocationRound { we_scale: Some(d.we_scale), error: None });
                last = d.hinf.controller.clone();
                if d.we_scale > best.1.we_scale {
                    best = (c, d);
                    chosen = round;
                }
            }
            Err(e) => {
                rounds.push(AllocationRound { we_scale: None, error: Some(e.to_string()) });
                break;
            }
        }
    }
    Ok(Allocation { channels: best.0, design: best.1, rounds, chosen })
}

/// The predicted tracking of a design with several measurements on its nominal model, as
/// [`crate::synth::xy::PredictedTracking`] for one: `‖(e/r)·Vr‖₂` with the continuous
/// controller `k` around the continuous `g` (the tracked measurement first), `e/r = A −
/// G_0 K_r / (1 − Σ_j K_j G_j)`, against `u = r` (`e/r = A − G_0`), on `omega`.
pub fn predicted_tracking(
    g: &StateSpace,
    k: &StateSpace,
    w: &AxisWeights,
    omega: &[f64],
) -> crate::synth::xy::PredictedTracking {
    let (kj, gj) = (freqresp(k, omega), freqresp(g, omega));
    let a = w.reference_model();
    let p = g.noutputs();
    let one = Complex::new(1.0, 0.0);
    let norm = |f: &dyn Fn(usize) -> Complex<f64>| {
        let v: Vec<f64> =
            (0..omega.len()).map(|i| (f(i) * w.vr.tf.mag(omega[i])).norm_sqr()).collect();
        let integral: f64 =
            (1..omega.len()).map(|i| 0.5 * (v[i] + v[i - 1]) * (omega[i] - omega[i - 1])).sum();
        (integral / std::f64::consts::PI).sqrt()
    };
    let ai = |i: usize| a.eval(Complex::new(0.0, omega[i]));
    let sens = |i: usize| {
        let loop_gain: Complex<f64> = (0..p).map(|c| kj[i][(0, 1 + c)] * gj[i][(c, 0)]).sum();
        one / (one - loop_gain)
    };
    let with_design = norm(&|i| ai(i) - gj[i][(0, 0)] * kj[i][(0, 0)] * sens(i));
    let without = norm(&|i| ai(i) - gj[i][(0, 0)]);
    crate::synth::xy::PredictedTracking { with_design, without }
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
            share: vec![],
        };
        let channels = vec![
            ch("x_m", "0.01*(s+1)/(s+10)", "5e-5"),
            ch("enc_r_x", "0.002*(s+1)/(s+10)", "3e-6"),
        ];
        (nominal, w, channels)
    }

    /// The `Vd` fit directive of the tests: up to order 4, within 1 dB.
    fn vd_directive() -> FitDirective {
        FitDirective {
            max_order: 4,
            tolerance_db: 1.0,
            margin: 1.01,
            f_rms_n: None,
            floor_below_rad_s: None,
            floor_gain: None,
        }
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
    fn every_channel_covers_m_times_its_cover_over_its_share_root() {
        let omega: Vec<f64> = (0..120).map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / 119.0)).collect();
        // A resonant cover for the camera, a flat small one for an encoder.
        let camera: Vec<f64> =
            omega.iter().map(|w| 2e-3 + 0.05 / (1.0 + ((w - 24.0) / 3.0).powi(2))).collect();
        let encoder: Vec<f64> = omega.iter().map(|w| 1e-3 * (1.0 + w / 50.0)).collect();
        let wu = Weight::parse(WeightName::Wu, "5*(s+2)/(s+40)").unwrap();
        let m = 1.5;
        let directive = vd_directive();
        let demands = [
            ChannelDemand {
                column: "x_m".into(),
                cover: camera.clone(),
                floor: None,
                margin: vec![m; omega.len()],
                vn: "5e-5".into(),
            },
            ChannelDemand {
                column: "enc_r_x".into(),
                cover: encoder.clone(),
                floor: None,
                margin: vec![m; omega.len()],
                vn: "3e-6".into(),
            },
        ];
        // Equal shares: every channel covers √p m ΔG_k; a camera share of 0.9: the camera
        // m ΔG_0/√0.9, the encoder m ΔG_1/√0.1.
        let n = omega.len();
        let uneven = vec![vec![0.9; n], vec![0.1; n]];
        for (shares, alpha) in
            [(equal_shares(2, n), [0.5f64.sqrt(); 2]), (uneven, [0.9f64.sqrt(), 0.1f64.sqrt()])]
        {
            let w = channel_weights(&omega, &demands, &wu, &directive, &shares).unwrap();
            assert_eq!(w.len(), 2);
            for ((cw, cover), a) in w.iter().zip([&camera, &encoder]).zip(alpha) {
                // The fit meets its lower bound on the dense grid (with the fit's margin 1.01
                // on the grid and a small interpolation loss between its points).
                assert!(
                    cw.margin_cover.min_ratio >= m * 0.99,
                    "{}: {:?}",
                    cw.column,
                    cw.margin_cover
                );
                assert_eq!(cw.share, shares[w.iter().position(|c| c.column == cw.column).unwrap()]);
                for (i, &om) in omega.iter().enumerate() {
                    let product = cw.vd.magnitude(&[om])[0] * wu.magnitude(&[om])[0];
                    assert!(product * a >= m * cover[i] * (1.0 - 1e-9), "{} at {om}", cw.column);
                }
            }
            assert_eq!(w[1].vn.tf.num, vec![3e-6]);
        }
        let shares = equal_shares(2, n);
        // A floor is met too.
        let floor: Vec<f64> = vec![0.5; omega.len()];
        let mut with_floor = demands.clone();
        with_floor[0].floor = Some(floor);
        let w = channel_weights(&omega, &with_floor, &wu, &directive, &shares).unwrap();
        assert!(w[0].vd.magnitude(&omega).iter().all(|&v| v >= 0.5 * (1.0 - 1e-9)));
        // Bad input is refused: a margin that is not positive, a short cover, a bad Vn,
        // shares that are not positive, sum above 1 or miss a channel.
        let mut zero = demands.clone();
        zero[1].margin[3] = 0.0;
        assert!(channel_weights(&omega, &zero, &wu, &directive, &shares).is_err());
        let mut short = demands.clone();
        short[1].cover.pop();
        assert!(channel_weights(&omega, &short, &wu, &directive, &shares).is_err());
        let mut bad = demands.clone();
        bad[1].vn = "s+".into();
        assert!(channel_weights(&omega, &bad, &wu, &directive, &shares).is_err());
        for bad in
            [vec![vec![0.5; n], vec![0.0; n]], vec![vec![0.6; n], vec![0.6; n]], vec![vec![1.0; n]]]
        {
            assert!(channel_weights(&omega, &demands, &wu, &directive, &bad).is_err());
        }
    }

    #[test]
    fn shares_follow_the_contributions_with_a_floor_and_sum_to_one() {
        let omega: Vec<f64> = (0..60).map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / 59.0)).collect();
        // The camera contributes below 10 rad/s, the encoder above; nothing at all at the
        // last six points (wider than the smoothing window, ±2 points here).
        let mut camera: Vec<f64> =
            omega.iter().map(|&w| if w < 10.0 { 0.3 } else { 1e-6 }).collect();
        let mut encoder: Vec<f64> =
            omega.iter().map(|&w| if w < 10.0 { 0.1 } else { 0.2 }).collect();
        camera[54..].fill(0.0);
        encoder[54..].fill(0.0);
        let s = shares_from(&[camera, encoder], &omega);
        let least = MIN_SHARE / (1.0 + MIN_SHARE);
        for (i, (a, b)) in s[0].iter().zip(&s[1]).enumerate() {
            assert!((a + b - 1.0).abs() < 1e-12, "{i}");
            assert!(*a >= least && *b >= least, "{i}: {a} {b}");
        }
        // Away from the step (more than the smoothing window): the contributions' ratio.
        let at = |w: f64| omega.iter().position(|&x| x >= w).unwrap();
        assert!((s[0][at(0.3)] - 0.75).abs() < 1e-12, "{}", s[0][at(0.3)]);
        // Where nothing contributes within the window: equal shares.
        assert_eq!((s[0][59], s[1][59]), (0.5, 0.5));
        assert!(s[1][at(30.0)] > 0.98, "{}", s[1][at(30.0)]);
    }

    #[test]
    fn the_allocated_shares_tune_we_at_least_as_high_and_the_column_condition_holds() {
        let (nominal, w, _) = two_output_case();
        let omega: Vec<f64> = (0..120).map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / 119.0)).collect();
        let g = d2c_tustin(&nominal, None).unwrap();
        let gj = freqresp(&g, &omega);
        // Covers: 20 % of the camera's response, 5 % of the encoder's, with a floor.
        let covers: Vec<Vec<f64>> = (0..2)
            .map(|c| gj.iter().map(|r| [0.2, 0.05][c] * r[(c, 0)].norm() + 1e-4).collect())
            .collect();
        let m = 2.0;
        let demands: Vec<ChannelDemand> = ["x_m", "enc_r_x"]
            .iter()
            .zip(&covers)
            .map(|(col, cover)| ChannelDemand {
                column: col.to_string(),
                cover: cover.clone(),
                floor: None,
                margin: vec![m; omega.len()],
                vn: if *col == "x_m" { "5e-5".into() } else { "3e-6".into() },
            })
            .collect();
        let directive = vd_directive();
        let opts = XyOptions::default();
        let a = allocate_channels(&nominal, &w, &omega, &demands, &directive, &opts).unwrap();
        assert!((2..=1 + ALLOCATION_ROUNDS).contains(&a.rounds.len()), "{:?}", a.rounds);
        let equal = a.rounds[0].we_scale.unwrap();
        assert!(a.design.we_scale >= equal, "{} < {equal}", a.design.we_scale);
        assert_eq!(Some(a.design.we_scale), a.rounds[a.chosen].we_scale);
        // The kept design certifies the column condition with the margin m/γ at least:
        // Σ_k |T_k| ΔG_k ≤ γ/m at every grid point (module documentation), γ the closed
        // loop's bound of the delivered controller (the fit's own margin 1.01 is slack).
        let c = contributions(&a.design.hinf.controller, &g, &omega, &[&covers[0], &covers[1]]);
        let gamma = a.design.hinf.gamma_delivered;
        for i in 0..omega.len() {
            let sum = c[0][i] + c[1][i];
            assert!(sum * m <= gamma, "at {}: {} > {gamma}", omega[i], sum * m);
        }
    }
}
