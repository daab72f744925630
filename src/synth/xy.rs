//! The XY design flow (thesis section 5.1.2): the generalized plant of Fig. 5.4 from the
//! nominal model and the weights, the tuning of `We`, the delivered two-degree-of-freedom
//! controller `K = [Cpf, −Cfb]` at 0.01 s, the closed-loop transfers of `M` against their
//! bounds, and the combination with the previous iteration's controller.
//!
//! Purpose
//! -------
//! Fig. 5.4 (and `tests/fixtures/reference/b_2dof_wuconst`): with normalised inputs
//! `w = [w_r, w_d, w_n, w_nr]` and the control `u`,
//! ```text
//!   r = Vr w_r,   y = G u + Vd w_d,   e = r − y,
//!   z = [z_u; z_e] = [Wu u; We e],
//!   measurements [r_m; x_m] = [r + ε w_nr; y + Vn w_n],     u = K [r_m; x_m],
//! ```
//! where ε (default 1e-4) is the fictitious reference-measurement noise that gives D21 full
//! row rank (the reference is measured exactly and `Vr` is strictly proper, so without it
//! the problem is singular). `Vd w_d` enters at the output: it stands both for output
//! disturbances (|Vd| ≥ sqrt Φd) and for the additive model error ΔG, connected as
//! `w_d = Δ z_u` (|Wu Vd| ≥ ΔG,max). With `K = [K_r, K_y]` the controller in the first
//! loop's terms is `Cpf = K_r`, `Cfb = −K_y` (`u = Cpf r − Cfb x_m`).
//!
//! The design domain is continuous time: the 50 Hz nominal model is mapped to s by the
//! inverse Tustin map (the weights are given in s, as in the thesis), and the central
//! controller at (1 + margin)·γ_opt is mapped to the first loop's 0.01 s by Tustin
//! (pipeline.md: a 50 Hz controller feeding the 100 Hz PD makes the force chatter). The
//! bilinear map preserves ‖·‖∞, so γ is that of the discrete 50 Hz design as well.
//!
//! Method
//! ------
//! The plant is assembled signal by signal: every signal is a row over [states | inputs],
//! each state equation and output a sum of such rows (the SISO blocks are realised in
//! controllable canonical form, G as given). `--tune-we` bisects ln c on the feasibility of
//! γ = 1 ([`crate::synth::hinf::hinf_feasible`]); γ_opt(c) increases with c, since
//! ‖Fl‖∞ is monotone in a scaling of one error channel.
//!
//! References
//! ----------
//! Thesis section 5.1.2, Fig. 5.4 – 5.6, section 5.2 (iterations); Zhou, Doyle & Glover,
//! *Robust and Optimal Control* (1996), chapter 17; Skogestad & Postlethwaite,
//! *Multivariable Feedback Control*, 2nd ed. (2005), section 9.3 (two degrees of freedom).
//!
//! Errors
//! ------
//! [`XyError`]: a nominal model that is not SISO or not discrete, a breakdown of the
//! bilinear maps, a synthesis failure (with its condition), no scale of `We` reaching γ ≤ 1
//! in the search range, a previous controller with another sample time or shape.

use crate::linalg::Mat;
use crate::lti::connect::series;
use crate::lti::discretize::{c2d_tustin, d2c_tustin, DiscretizeError};
use crate::lti::freq::freqresp;
use crate::lti::tf::Tf;
use crate::lti::GeneralizedPlant;
use crate::lti::{StateSpace, TimeBase};
pub use crate::synth::fig54::{fig54_channels, Channel, Fig54Error};
use crate::synth::hinf::{hinf_feasible, hinfsyn, HinfDesign, HinfOptions, SynthError};
use crate::synth::weights::AxisWeights;
use nalgebra::Complex;

/// The first loop's sample time, at which the controller is delivered (s).
pub const CONTROLLER_DT: f64 = 0.01;

/// Names of the generalized plant's inputs (w then u).
pub const PLANT_INPUTS: [&str; 5] = ["w_r", "w_d", "w_n", "w_nr", "u"];
/// Names of the generalized plant's outputs (z then measurements).
pub const PLANT_OUTPUTS: [&str; 4] = ["z_u", "z_e", "r_m", "x_m"];

/// Why the XY design failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum XyError {
    /// The nominal model is not single-input single-output.
    #[error("the nominal model must be SISO, found {inputs} inputs and {outputs} outputs")]
    NotSiso {
        /// Inputs.
        inputs: usize,
        /// Outputs.
        outputs: usize,
    },
    /// The nominal model is continuous where a discrete one is expected.
    #[error("the nominal model must be discrete (the identified 50 Hz model), found dt: null")]
    NominalNotDiscrete,
    /// A bilinear map failed.
    #[error("{what}: {source}")]
    Bilinear {
        /// Which map.
        what: &'static str,
        /// The reason.
        source: DiscretizeError,
    },
    /// H∞ synthesis failed.
    #[error("{0}")]
    Synth(#[from] SynthError),
    /// No scale of `We` in the search range reaches γ ≤ 1.
    #[error("no scale c of We in [{c_min:e}, {c_max:e}] gives γ ≤ 1 ({reason})")]
    TuneNoFeasible {
        /// Smallest c tried.
        c_min: f64,
        /// Largest c tried.
        c_max: f64,
        /// What failed at c_min.
        reason: String,
    },
    /// The previous controller has another sample time.
    #[error("the previous controller's sample time {found} differs from the delivered controller's {expected} s")]
    PreviousSampleTime {
        /// Its dt (None: continuous).
        found: String,
        /// The expected dt.
        expected: f64,
    },
    /// The previous controller does not have inputs [r, a_m] and output u.
    #[error("the previous controller must have 2 inputs [r, a_m] and 1 output u, found {inputs} and {outputs}")]
    PreviousShape {
        /// Inputs.
        inputs: usize,
        /// Outputs.
        outputs: usize,
    },
    /// The generalized plant could not be assembled (a nominal model that does not fit the
    /// channels).
    #[error("{0}")]
    Plant(#[from] Fig54Error),
    /// An interconnection failed (dimensions: a bug if reached).
    #[error("interconnection: {0}")]
    Connect(String),
}

/// The generalized plant of Fig. 5.4 (module documentation) for a continuous SISO nominal
/// model `g` and the weights `w` (`We = We_scale · shape`, the reference model
/// [`AxisWeights::reference_model`] in `e = A r − y`). States: [G, Vr, Vd, Vn, We, Wu, A];
/// inputs [w_r, w_d, w_n, w_nr, u]; outputs [z_u, z_e, r_m, x_m]; nmeas = 2, ncon = 1.
pub fn fig54_plant(g: &StateSpace, w: &AxisWeights) -> Result<GeneralizedPlant, XyError> {
    if g.ninputs() != 1 || g.noutputs() != 1 {
        return Err(XyError::NotSiso { inputs: g.ninputs(), outputs: g.noutputs() });
    }
    let we = w.we();
    fig54_with_reference_model(
        g,
        &w.vr.tf,
        &w.vd.tf,
        &w.vn.tf,
        &we,
        &w.wu.tf,
        w.reference_noise,
        &w.reference_model(),
    )
}

/// [`fig54_plant`] from the individual rational weights (no reference model: `e = r − y`).
pub fn fig54_from_blocks(
    g: &StateSpace,
    vr: &Tf,
    vd: &Tf,
    vn: &Tf,
    we: &Tf,
    wu: &Tf,
    reference_noise: f64,
) -> Result<GeneralizedPlant, XyError> {
    fig54_with_reference_model(
        g,
        vr,
        vd,
        vn,
        we,
        wu,
        reference_noise,
        &Tf::constant(1.0, TimeBase::Continuous),
    )
}

/// [`fig54_from_blocks`] with the tracking error taken against the reference through the
/// reference model `A` (`e = A r − y`, e.g. the measurement's latency,
/// [`AxisWeights::reference_model`]).
#[allow(clippy::too_many_arguments)]
pub fn fig54_with_reference_model(
    g: &StateSpace,
    vr: &Tf,
    vd: &Tf,
    vn: &Tf,
    we: &Tf,
    wu: &Tf,
    reference_noise: f64,
    reference_model: &Tf,
) -> Result<GeneralizedPlant, XyError> {
    let channels = [Channel { vd: vd.clone(), vn: vn.clone() }];
    Ok(fig54_channels(g, vr, &channels, we, wu, reference_noise, reference_model)?)
}

/// The continuous nominal model: the inverse Tustin map of the discrete one.
pub fn nominal_continuous(nominal: &StateSpace) -> Result<StateSpace, XyError> {
    if nominal.ninputs() != 1 || nominal.noutputs() != 1 {
        return Err(XyError::NotSiso { inputs: nominal.ninputs(), outputs: nominal.noutputs() });
    }
    if !nominal.time.is_discrete() {
        return Err(XyError::NominalNotDiscrete);
    }
    d2c_tustin(nominal, None).map_err(|source| XyError::Bilinear {
        what: "inverse Tustin map of the nominal model",
        source,
    })
}

/// One step of the `We` tuning.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneStep {
    /// The scale c tried.
    pub we_scale: f64,
    /// Whether γ = 1 is achievable with it.
    pub feasible: bool,
}

/// The result of the `We` tuning.
#[derive(Debug, Clone, PartialEq)]
pub struct WeTuning {
    /// The largest feasible scale found (the feasible end of the final bracket).
    pub we_scale: f64,
    /// The infeasible end of the final bracket.
    pub we_scale_upper: f64,
    /// The steps, in order.
    pub steps: Vec<TuneStep>,
}

/// Options of the XY flow.
#[derive(Debug, Clone, PartialEq)]
pub struct XyOptions {
    /// Options of the γ-iteration.
    pub hinf: HinfOptions,
    /// Tune `We`'s scale to the largest c with γ ≤ 1.
    pub tune_we: bool,
    /// Relative width of the final bracket on c (default 1e-3).
    pub we_tol_rel: f64,
}

impl Default for XyOptions {
    fn default() -> Self {
        XyOptions { hinf: HinfOptions::default(), tune_we: false, we_tol_rel: 1e-3 }
    }
}

/// The largest scale c of `We` for which a controller with γ ≤ 1 exists (thesis 5.1.2:
/// "we can increase We until ‖M_aug‖∞ = 1"), by bracketing (×4 / ÷4 from the spec's c)
/// and bisection of ln c to `tol_rel`.
pub fn tune_we(
    g: &StateSpace,
    w: &AxisWeights,
    opts: &HinfOptions,
    tol_rel: f64,
) -> Result<WeTuning, XyError> {
    let plant_at = |c: f64| fig54_plant(g, &AxisWeights { we_scale: c, ..w.clone() });
    tune_we_with(w.we_scale, &plant_at, opts, tol_rel)
}

/// [`tune_we`] for any generalized plant `plant_at(c)` built with `We = c · shape` (the
/// camera-only plant, or the plant with several measurements), from the scale `c0`.
pub fn tune_we_with(
    c0: f64,
    plant_at: &dyn Fn(f64) -> Result<GeneralizedPlant, XyError>,
    opts: &HinfOptions,
    tol_rel: f64,
) -> Result<WeTuning, XyError> {
    let mut steps = Vec::new();
    let test = |c: f64, steps: &mut Vec<TuneStep>| -> Result<bool, XyError> {
        let f = hinf_feasible(&plant_at(c)?, 1.0, opts)?.is_ok();
        steps.push(TuneStep { we_scale: c, feasible: f });
        Ok(f)
    };
    let (c_min, c_max) = (c0 * 1e-6, c0 * 1e6);
    let (mut lo, mut hi);
    if test(c0, &mut steps)? {
        lo = c0;
        hi = c0 * 4.0;
        while test(hi, &mut steps)? {
            lo = hi;
            hi *= 4.0;
            if hi > c_max {
                // γ ≤ 1 for any scale: the error weight does not limit the design.
                return Ok(WeTuning { we_scale: lo, we_scale_upper: f64::INFINITY, steps });
            }
        }
    } else {
        hi = c0;
        lo = c0 / 4.0;
        while !test(lo, &mut steps)? {
            hi = lo;
            lo /= 4.0;
            if lo < c_min {
                let reason = match plant_at(lo).map(|p| hinf_feasible(&p, 1.0, opts)) {
                    Ok(Ok(Err(failure))) => failure.to_string(),
                    Ok(Err(e)) => e.to_string(),
                    _ => "infeasible".to_string(),
                };
                return Err(XyError::TuneNoFeasible { c_min: lo, c_max: c0, reason });
            }
        }
    }
    while hi - lo > tol_rel * hi {
        let mid = (lo * hi).sqrt();
        if test(mid, &mut steps)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(WeTuning { we_scale: lo, we_scale_upper: hi, steps })
}

/// One closed-loop transfer of `M` on the grid with its bound `1/(|W_out| |V_in|)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Transfer {
    /// `"u/r"`, `"u/d"`, `"u/n"`, `"e/r"`, `"e/d"`, `"e/n"`.
    pub name: &'static str,
    /// |M_ij(jω)|.
    pub magnitude: Vec<f64>,
    /// 1/(|W_i(jω)| |V_j(jω)|).
    pub bound: Vec<f64>,
    /// max over the grid of |M_ij|/bound (≤ γ for an H∞ design).
    pub max_ratio: f64,
}

/// The six transfers of `M` (thesis Fig. 5.6) for the continuous nominal model `g` and the
/// continuous controller `k = [K_r, K_y]` (`u = K_r r + K_y x_m`): with
/// `S = 1/(1 − K_y G)`, `u/r = S K_r`, `u/d = u/n = S K_y`, `e/r = A − G S K_r` (A the
/// reference model, 1 without one),
/// `e/d = −S`, `e/n = −G S K_y`.
pub fn closed_loop_transfers(
    g: &StateSpace,
    k: &StateSpace,
    w: &AxisWeights,
    omega: &[f64],
) -> Vec<Transfer> {
    let gj = freqresp(g, omega);
    let kj = freqresp(k, omega);
    let mag = |wt: &Tf| -> Vec<f64> { omega.iter().map(|&x| wt.mag(x)).collect() };
    let (vr, vd, vn, we, wu) =
        (mag(&w.vr.tf), mag(&w.vd.tf), mag(&w.vn.tf), mag(&w.we()), mag(&w.wu.tf));
    let a = w.reference_model();
    let one = Complex::new(1.0, 0.0);
    let mut m: Vec<[Complex<f64>; 6]> = Vec::with_capacity(omega.len());
    for i in 0..omega.len() {
        let (gi, kr, ky) = (gj[i][(0, 0)], kj[i][(0, 0)], kj[i][(0, 1)]);
        let s = one / (one - ky * gi);
        let ai = a.eval(Complex::new(0.0, omega[i]));
        m.push([s * kr, s * ky, s * ky, ai - gi * s * kr, -s, -gi * s * ky]);
    }
    let names = ["u/r", "u/d", "u/n", "e/r", "e/d", "e/n"];
    let outs = [&wu, &wu, &wu, &we, &we, &we];
    let ins = [&vr, &vd, &vn, &vr, &vd, &vn];
    (0..6)
        .map(|t| {
            let magnitude: Vec<f64> = m.iter().map(|row| row[t].norm()).collect();
            let bound: Vec<f64> =
                (0..omega.len()).map(|i| 1.0 / (outs[t][i] * ins[t][i])).collect();
            let max_ratio =
                magnitude.iter().zip(&bound).map(|(a, b)| a / b).fold(0.0_f64, f64::max);
            Transfer { name: names[t], magnitude, bound, max_ratio }
        })
        .collect()
}

/// The pass-through controller `[1, 0]` (`u = r`): with a previous controller, keeping it.
fn pass_through(time: TimeBase) -> Result<StateSpace, XyError> {
    StateSpace::gain(Mat::from_row_slice(1, 2, &[1.0, 0.0]), time)
        .map_err(|e| XyError::Connect(e.to_string()))
}

/// The predicted RMS tracking error for a reference with the spectrum of `Vr`:
/// `‖(e/r)·Vr‖₂ = sqrt(∫ |e/r(jω)|² |Vr(jω)|² dω / π)` by the trapezoid rule on `omega`
/// (one-sided, the grid's range).
pub fn weighted_tracking_error(transfers: &[Transfer], w: &AxisWeights, omega: &[f64]) -> f64 {
    let Some(er) = transfers.iter().find(|t| t.name == "e/r") else { return f64::INFINITY };
    let f: Vec<f64> =
        omega.iter().zip(&er.magnitude).map(|(&x, m)| (m * w.vr.tf.mag(x)).powi(2)).collect();
    let integral: f64 =
        (1..omega.len()).map(|i| 0.5 * (f[i] + f[i - 1]) * (omega[i] - omega[i - 1])).sum();
    (integral / std::f64::consts::PI).sqrt()
}

/// Combines the previous iteration's controller `K_k = [Cpf_k, −Cfb_k]` with the new one
/// `K_new = [Cpf_new, −Cfb_new]` designed for the two-loop system (pipeline.md, thesis 5.2):
/// `Cpf = Cpf_k · Cpf_new`, `Cfb = Cfb_k + Cpf_k · Cfb_new`, i.e. `u = K_k [u_new; x_m]`
/// with `u_new = K_new [r; x_m]` — the series of `[K_new; [0 1]]` and `K_k`.
pub fn combine_with_previous(
    previous: &StateSpace,
    new: &StateSpace,
) -> Result<StateSpace, XyError> {
    if previous.ninputs() != 2 || previous.noutputs() != 1 {
        return Err(XyError::PreviousShape {
            inputs: previous.ninputs(),
            outputs: previous.noutputs(),
        });
    }
    match previous.time {
        TimeBase::Discrete { dt } if (dt - CONTROLLER_DT).abs() <= 1e-9 * CONTROLLER_DT => {}
        other => {
            return Err(XyError::PreviousSampleTime {
                found: other.dt().map_or("null (continuous)".to_string(), |t| format!("{t} s")),
                expected: CONTROLLER_DT,
            })
        }
    }
    let n = new.nstates();
    let mut c1 = Mat::zeros(2, n);
    c1.row_mut(0).copy_from(&new.c.row(0));
    let mut d1 = Mat::zeros(2, 2);
    d1.row_mut(0).copy_from(&new.d.row(0));
    d1[(1, 1)] = 1.0;
    let g1 = StateSpace::new(new.a.clone(), new.b.clone(), c1, d1, new.time)
        .map_err(|e| XyError::Connect(e.to_string()))?;
    series(&g1, previous).map_err(|e| XyError::Connect(e.to_string()))
}

/// The DC gain `H(0)` of a SISO-column system: `C (I − A)⁻¹ B + D` (discrete) or
/// `−C A⁻¹ B + D` (continuous) for input `col`, output 0; None when A has a pole at DC.
pub fn dc_gain(sys: &StateSpace, col: usize) -> Option<f64> {
    dc_gains(sys, col).map(|g| g[0])
}

/// The DC gains `H_i(0)` of every output i from input `col` ([`dc_gain`] for each row: one
/// solve); None when A has a pole at DC or a gain is not finite.
pub fn dc_gains(sys: &StateSpace, col: usize) -> Option<Vec<f64>> {
    let n = sys.nstates();
    let d = |row: usize| sys.d[(row, col)];
    if n == 0 {
        return Some((0..sys.noutputs()).map(d).collect());
    }
    let b = sys.b.column(col).into_owned();
    let m = match sys.time {
        TimeBase::Discrete { .. } => Mat::identity(n, n) - &sys.a,
        TimeBase::Continuous => -sys.a.clone(),
    };
    let x = m.lu().solve(&b)?;
    let g: Vec<f64> =
        (0..sys.noutputs()).map(|row| (sys.c.row(row) * &x)[(0, 0)] + d(row)).collect();
    g.iter().all(|v| v.is_finite()).then_some(g)
}

/// The controller `[K_r, K_a]` with its reference column scaled so that the two-loop
/// closed loop with a first-loop system of DC gain `g0` has unit static gain from r to the
/// measurement: `T(0) = g0 K_r(0) / (1 − K_a(0) g0) = 1`, i.e. K_r scaled by
/// `α = (1 − K_a(0) g0)/(g0 K_r(0))`. The H∞ central controller has no exact integral
/// action, so its T(0) is near but not at 1 (0.98 on the default XY-table); a position
/// held at rest then sits off the reference. Returns the controller and α, or None when
/// K_r(0) or the loop's DC gain is not finite and nonzero, or α is outside [0.5, 2] (a
/// correction that large would be a different design, not a calibration).
pub fn with_unit_static_gain(k: &StateSpace, g0: f64) -> Option<(StateSpace, f64)> {
    with_unit_static_gain_channels(k, &[g0])
}

/// [`with_unit_static_gain`] for a controller `[K_r, K_1 … K_p]` of several measurements
/// with DC gains `g0 = [G_1(0) … G_p(0)]`, the first the tracked one:
/// `T(0) = G_1 K_r / (1 − Σ_k K_k G_k) = 1` at DC.
pub fn with_unit_static_gain_channels(k: &StateSpace, g0: &[f64]) -> Option<(StateSpace, f64)> {
    let kr = dc_gain(k, 0)?;
    let mut loop_gain = 0.0;
    for (j, &g) in g0.iter().enumerate() {
        loop_gain += dc_gain(k, 1 + j)? * g;
    }
    let loop_dc = 1.0 - loop_gain;
    let g0 = g0[0];
    if !(kr.is_finite() && kr != 0.0 && g0.is_finite() && g0 != 0.0 && loop_dc.is_finite()) {
        return None;
    }
    let alpha = loop_dc / (g0 * kr);
    if !(0.5..=2.0).contains(&alpha) {
        return None;
    }
    let mut out = k.clone();
    for i in 0..out.nstates() {
        out.b[(i, 0)] *= alpha;
    }
    out.d[(0, 0)] *= alpha;
    Some((out, alpha))
}

/// The result of the XY design.
#[derive(Debug, Clone, PartialEq)]
pub struct XyDesign {
    /// The continuous-time H∞ design (controller at (1 + margin)·γ_opt, continuous).
    pub hinf: HinfDesign,
    /// The delivered controller `[Cpf, −Cfb]`, discrete at 0.01 s, inputs [r, a_m] (combined
    /// with the previous controller when one was given).
    pub controller: StateSpace,
    /// The weights used (with the tuned `We` scale).
    pub weights: AxisWeights,
    /// The tuning of `We`, when asked.
    pub tuning: Option<WeTuning>,
    /// The six closed-loop transfers on the grid (new controller with the nominal model).
    pub transfers: Vec<Transfer>,
    /// Order of the generalized plant (= of the central controller).
    pub plant_order: usize,
    /// Whether the controller was combined with a previous one.
    pub combined: bool,
    /// The new controller alone, `[Cpf_new, −Cfb_new]` at 0.01 s, in the convention of
    /// `plant` (its output is the control input of `plant`: for iterations ≥ 2 the two-loop
    /// system's reference, which feeds the previous controller). Equal to `controller`
    /// when no previous controller was given.
    pub new_controller: StateSpace,
    /// The generalized plant of Fig. 5.4 the new controller was designed for (continuous),
    /// built on the nominal model of this iteration (for iterations ≥ 2: the first loop
    /// with the previous controller in it).
    pub plant: GeneralizedPlant,
    /// The predicted RMS tracking error `‖(e/r)·Vr‖₂` ([`weighted_tracking_error`]) on the
    /// nominal model with the new controller, and with `u = r` (the first loop alone, or the
    /// previous controller kept).
    pub predicted_tracking: PredictedTracking,
}

/// The design's predicted tracking on the nominal model against not closing it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedTracking {
    /// `‖(e/r)·Vr‖₂` with the new controller.
    pub with_design: f64,
    /// `‖(e/r)·Vr‖₂` with `u = r`.
    pub without: f64,
}

impl PredictedTracking {
    /// The predicted improvement `without / with_design` (> 1: the design tracks better).
    pub fn improvement(&self) -> f64 {
        self.without / self.with_design
    }
}

/// The XY design flow: nominal model (discrete) → continuous → Fig. 5.4 plant → (tune We) →
/// γ-iteration → controller at (1 + margin)·γ_opt → Tustin at 0.01 s → (combine with the
/// previous controller) → closed-loop transfers on `omega`.
pub fn design_xy(
    nominal: &StateSpace,
    weights: &AxisWeights,
    omega: &[f64],
    previous: Option<&StateSpace>,
    opts: &XyOptions,
) -> Result<XyDesign, XyError> {
    let g = nominal_continuous(nominal)?;
    let mut w = weights.clone();
    let tuning = if opts.tune_we {
        let t = tune_we(&g, &w, &opts.hinf, opts.we_tol_rel)?;
        w.we_scale = t.we_scale;
        Some(t)
    } else {
        None
    };
    let plant = fig54_plant(&g, &w)?;
    let mut hinf = hinfsyn(&plant, &opts.hinf)?;
    let transfers = closed_loop_transfers(&g, &hinf.controller, &w, omega);
    let mut k_new = c2d_tustin(&hinf.controller, CONTROLLER_DT, None)
        .map_err(|source| XyError::Bilinear { what: "Tustin map of the controller", source })?;
    // Unit static gain on the nominal model (the reference model A has A(0) = 1).
    match dc_gain(&g, 0).and_then(|g0| with_unit_static_gain(&k_new, g0)) {
        Some((k, alpha)) => {
            if (alpha - 1.0).abs() > 0.05 {
                hinf.warnings.push(format!(
                    "the prefilter was scaled by {alpha:.4} for a unit static gain on the nominal model"
                ));
            }
            k_new = k;
        }
        None => hinf.warnings.push(
            "the static gain from r to the measurement could not be set to 1 (the nominal model or the controller has no finite DC gain)".into(),
        ),
    }
    // Iterations ≥ 2: keep the previous controller (K_new = [1, 0], u_new = r) unless the new
    // one is predicted to track better on this iteration's nominal two-loop model.
    let keep = pass_through(TimeBase::Continuous)?;
    let predicted_tracking = PredictedTracking {
        with_design: weighted_tracking_error(&transfers, &w, omega),
        without: weighted_tracking_error(&closed_loop_transfers(&g, &keep, &w, omega), &w, omega),
    };
    if previous.is_some() {
        let (j_new, j_keep) = (predicted_tracking.with_design, predicted_tracking.without);
        if j_new >= j_keep {
            hinf.warnings.push(format!(
                "the new controller does not improve the predicted tracking on this \
                 iteration's nominal model (‖(e/r)·Vr‖₂ = {j_new:.4e} against {j_keep:.4e} \
                 keeping the previous controller): the previous controller is delivered \
                 unchanged (K_new = [1, 0])"
            ));
            k_new = pass_through(TimeBase::Discrete { dt: CONTROLLER_DT })?;
        }
    }
    let (controller, combined) = match previous {
        Some(p) => (combine_with_previous(p, &k_new)?, true),
        None => (k_new.clone(), false),
    };
    Ok(XyDesign {
        hinf,
        controller,
        weights: w,
        tuning,
        transfers,
        plant_order: plant.sys.nstates(),
        combined,
        new_controller: k_new,
        plant,
        predicted_tracking,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::weights::{rational_statespace, Weight, WeightName};

    fn reference_blocks() -> serde_json::Value {
        crate::test_support::reference_json("b_2dof_wuconst/blocks.json")
    }

    fn rational(v: &serde_json::Value) -> Tf {
        if let Some(k) = v.as_f64() {
            return Tf::constant(k, TimeBase::Continuous);
        }
        let p = |k: &str| -> Vec<f64> {
            v[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
        };
        let (num, den) = (p("num"), p("den"));
        let lead = den[0];
        Tf {
            num: num.iter().map(|x| x / lead).collect(),
            den: den.iter().map(|x| x / lead).collect(),
            time: TimeBase::Continuous,
        }
    }

    /// b_2dof_wuconst's blocks as weights, G continuous.
    fn reference_design() -> (StateSpace, AxisWeights) {
        let b = reference_blocks();
        let g = rational_statespace(&rational(&b["G"]));
        let weight = |name, key: &str| {
            let r = rational(&b[key]);
            Weight::from_coefficients(name, key.to_string(), r.num, r.den).unwrap()
        };
        let w = AxisWeights {
            vr: weight(WeightName::Vr, "Vr"),
            vd: weight(WeightName::Vd, "Vd"),
            vn: weight(WeightName::Vn, "Vn"),
            we_shape: weight(WeightName::We, "We"),
            we_scale: 1.0,
            wu: weight(WeightName::Wu, "Wu"),
            reference_noise: b["eps_r"].as_f64().unwrap(),
            reference_delay_samples: 0,
            reference_delay_dt_s: 1.0,
        };
        (g, w)
    }

    fn reference_plant() -> StateSpace {
        crate::test_support::reference_system("b_2dof_wuconst/plant.json")
    }

    /// The reference design's G with a second output, `G_1 = (2 + s/10)/(1 + s/20) · G` (an
    /// "encoder" with its own dynamics), and the channels' weights: the camera's own, and
    /// for the encoder a Vd of a tenth and a Vn of a hundredth of the camera's.
    fn two_channel_design() -> (StateSpace, Vec<Channel>, AxisWeights) {
        let (g, w) = reference_design();
        let lead = Tf { num: vec![0.1, 2.0], den: vec![0.05, 1.0], time: TimeBase::Continuous };
        let g1 = series(&g, &rational_statespace(&lead.normalized())).unwrap();
        let n = g.nstates() + g1.nstates();
        let mut a = Mat::zeros(n, n);
        a.view_mut((0, 0), (g.nstates(), g.nstates())).copy_from(&g.a);
        a.view_mut((g.nstates(), g.nstates()), (g1.nstates(), g1.nstates())).copy_from(&g1.a);
        let mut b = Mat::zeros(n, 1);
        b.view_mut((0, 0), (g.nstates(), 1)).copy_from(&g.b);
        b.view_mut((g.nstates(), 0), (g1.nstates(), 1)).copy_from(&g1.b);
        let mut c = Mat::zeros(2, n);
        c.view_mut((0, 0), (1, g.nstates())).copy_from(&g.c);
        c.view_mut((1, g.nstates()), (1, g1.nstates())).copy_from(&g1.c);
        let d = Mat::from_row_slice(2, 1, &[g.d[(0, 0)], g1.d[(0, 0)]]);
        let g2 = StateSpace::new(a, b, c, d, TimeBase::Continuous).unwrap();
        let camera = Channel { vd: w.vd.tf.clone(), vn: w.vn.tf.clone() };
        let encoder = Channel { vd: w.vd.tf.scaled(0.1), vn: w.vn.tf.scaled(0.01) };
        (g2, vec![camera, encoder], w)
    }

    /// The plant of `fig54_channels` for `g` with the channels and the axis' other weights.
    fn channel_plant(g: &StateSpace, chans: &[Channel], w: &AxisWeights) -> GeneralizedPlant {
        fig54_channels(
            g,
            &w.vr.tf,
            chans,
            &w.we(),
            &w.wu.tf,
            w.reference_noise,
            &w.reference_model(),
        )
        .unwrap()
    }

    #[test]
    fn each_channel_error_reaches_u_through_t_k() {
        // (One channel is the camera-only plant by construction — fig54_plant calls
        // fig54_channels — and that plant is checked against the reference in
        // fig54_builder_matches_the_reference_plant_frequency_response.)
        // Two channels, closed with a 1 × 3 controller: the transfer from w_d,k to z_u is
        // Wu T_k Vd_k with T_k = K_k / (1 − K_1 G_1 − K_2 G_2) (the function's documentation),
        // evaluated independently from the blocks' rational functions.
        let (g2, chans, w) = two_channel_design();
        let p = channel_plant(&g2, &chans, &w);
        assert_eq!((p.nmeas, p.ncon, p.sys.ninputs(), p.sys.noutputs()), (3, 1, 7, 5));
        let k = StateSpace::new(
            Mat::from_element(1, 1, -2.0),
            Mat::from_row_slice(1, 3, &[1.0, -1.0, -0.5]),
            Mat::from_element(1, 1, 0.8),
            Mat::from_row_slice(1, 3, &[0.5, -0.3, -0.1]),
            TimeBase::Continuous,
        )
        .unwrap();
        let cl = crate::lti::connect::lft_lower(&p.sys, &k, 3, 1).unwrap();
        let omega = [0.05, 0.7, 3.0, 12.0, 60.0];
        let (hc, hg, hk) = (freqresp(&cl, &omega), freqresp(&g2, &omega), freqresp(&k, &omega));
        for (i, &om) in omega.iter().enumerate() {
            let s = Complex::new(0.0, om);
            let loop_gain = hk[i][(0, 1)] * hg[i][(0, 0)] + hk[i][(0, 2)] * hg[i][(1, 0)];
            for (ch, input) in [(0usize, 1usize), (1, 2)] {
                let t = hk[i][(0, 1 + ch)] / (Complex::new(1.0, 0.0) - loop_gain);
                let expected = w.wu.tf.eval(s) * t * chans[ch].vd.eval(s);
                // Backward-stable evaluations of a ~20-state closed loop against the blocks'
                // polynomials: 1e-8 relative (κ(jωI − A) ≲ 1e6 here).
                let got = hc[i][(0, input)];
                assert!(
                    (got - expected).norm() <= 1e-8 * expected.norm().max(1e-12),
                    "ω {om} channel {ch}: {got} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn a_further_measurement_does_not_raise_the_optimal_gamma() {
        // With the extra channel's gain zero the camera-only controller is admissible for the
        // two-channel plant (its error and noise then reach no output), so γ_opt can only fall.
        let (g, w) = reference_design();
        let single = hinfsyn(&fig54_plant(&g, &w).unwrap(), &HinfOptions::default()).unwrap();
        let (g2, chans, w) = two_channel_design();
        let p = channel_plant(&g2, &chans, &w);
        let multi = hinfsyn(&p, &HinfOptions::default()).unwrap();
        // Both brackets are 1e-4 relative wide.
        assert!(multi.gamma <= single.gamma * (1.0 + 2e-4), "{} vs {}", multi.gamma, single.gamma);
        assert_eq!((multi.controller.ninputs(), multi.controller.noutputs()), (3, 1));
        assert!(multi.closed_loop_norm <= multi.gamma_delivered * (1.0 + 1e-6));
    }

    #[test]
    fn fig54_builder_matches_the_reference_plant_frequency_response() {
        // The prototype's realisation differs by a similarity; the 4 × 5 transfer matrices
        // must agree. Entries are O(1e-4 … 1e3); both sides are evaluated by backward-stable
        // solves of 8-state systems with κ(jωI − A) ≲ 1e4, so 1e-9 of the largest entry
        // at each frequency is a safe bound.
        let (g, w) = reference_design();
        let p = fig54_plant(&g, &w).unwrap();
        assert_eq!((p.sys.nstates(), p.nmeas, p.ncon), (8, 2, 1));
        let r = reference_plant();
        let omega = [0.01, 0.3, 1.0, 3.0, 10.0, 25.0, 100.0, 1e4];
        let (h1, h2) = (freqresp(&p.sys, &omega), freqresp(&r, &omega));
        for k in 0..omega.len() {
            let scale = h2[k].iter().map(|z| z.norm()).fold(0.0, f64::max);
            for i in 0..4 {
                for j in 0..5 {
                    let d = (h1[k][(i, j)] - h2[k][(i, j)]).norm();
                    assert!(
                        d <= 1e-9 * scale,
                        "ω = {}: entry ({i},{j}) {} vs {}",
                        omega[k],
                        h1[k][(i, j)],
                        h2[k][(i, j)]
                    );
                }
            }
        }
    }

    #[test]
    fn fig54_builder_reproduces_the_reference_gamma() {
        // tests/fixtures/reference/PROVENANCE.md: γ_opt = 0.89210834 (SLICOT SB10AD via slycot 0.7.1),
        // match to 2e-4 relative.
        let (g, w) = reference_design();
        let p = fig54_plant(&g, &w).unwrap();
        let d = hinfsyn(&p, &HinfOptions::default()).unwrap();
        let rel = (d.gamma - 0.89210834).abs() / 0.89210834;
        eprintln!("b_2dof_wuconst from blocks.json: γ_opt = {} (rel. error {rel:.2e})", d.gamma);
        assert!(rel <= 2e-4, "γ = {} (rel {rel:e})", d.gamma);
    }

    #[test]
    fn transfers_respect_their_bounds_and_tuning_reaches_gamma_one() {
        let (g, w) = reference_design();
        let t = tune_we(&g, &w, &HinfOptions::default(), 1e-3).unwrap();
        // γ_opt(c = 1) = 0.892 < 1, so the tuned scale is larger than 1.
        assert!(t.we_scale > 1.0 && t.we_scale_upper <= t.we_scale * (1.0 + 1e-3) + 1e-12, "{t:?}");
        let mut wt = w.clone();
        wt.we_scale = t.we_scale;
        let d = hinfsyn(&fig54_plant(&g, &wt).unwrap(), &HinfOptions::default()).unwrap();
        assert!(d.gamma <= 1.0 && d.gamma >= 0.99, "γ = {}", d.gamma);
        let omega: Vec<f64> = (0..60).map(|i| 10f64.powf(-2.0 + 5.0 * i as f64 / 59.0)).collect();
        let tr = closed_loop_transfers(&g, &d.controller, &wt, &omega);
        // Each weighted transfer is one entry of Fl(P, K): its peak cannot exceed the
        // verified closed-loop norm (≤ γ_delivered (1 + 1e-3)).
        for x in &tr {
            assert!(
                x.max_ratio <= d.closed_loop_norm * (1.0 + 1e-9),
                "{}: {}",
                x.name,
                x.max_ratio
            );
        }
    }

    #[test]
    fn combination_with_a_previous_controller() {
        // Static controllers: K_k = [2, −3], K_new = [5, −7]: Cpf = 2·5 = 10,
        // Cfb = 3 + 2·7 = 17, so the combined K = [10, −17] exactly.
        let t = TimeBase::Discrete { dt: CONTROLLER_DT };
        let kk = StateSpace::gain(Mat::from_row_slice(1, 2, &[2.0, -3.0]), t).unwrap();
        let kn = StateSpace::gain(Mat::from_row_slice(1, 2, &[5.0, -7.0]), t).unwrap();
        let k = combine_with_previous(&kk, &kn).unwrap();
        assert_eq!((k.d[(0, 0)], k.d[(0, 1)]), (10.0, -17.0));
        let bad = StateSpace::gain(
            Mat::from_row_slice(1, 2, &[2.0, -3.0]),
            TimeBase::Discrete { dt: 0.02 },
        )
        .unwrap();
        assert!(matches!(
            combine_with_previous(&bad, &kn),
            Err(XyError::PreviousSampleTime { .. })
        ));
    }

    #[test]
    fn keeping_the_previous_controller_and_the_tracking_figure() {
        // K_new = [1, 0] combined with K_k is K_k exactly (states and all).
        let (g, w) = reference_design();
        let kk = c2d_tustin(
            &hinfsyn(&fig54_plant(&g, &w).unwrap(), &HinfOptions::default()).unwrap().controller,
            CONTROLLER_DT,
            None,
        )
        .unwrap();
        let k = combine_with_previous(&kk, &pass_through(kk.time).unwrap()).unwrap();
        assert_eq!((k.a.clone(), k.b.clone(), k.c.clone(), k.d.clone()), (kk.a, kk.b, kk.c, kk.d));
        // ‖(e/r)·Vr‖₂ with e/r ≡ 1 and Vr = 2.1/(s+4.6)²: ∫₀^∞ 2.1²/(ω²+4.6²)² dω = π·2.1²/
        // (4·4.6³) (Gradshteyn 3.241), less the part below the grid's 1e-3 rad/s (1e-3·2.1²/
        // 4.6⁴ to O(1e-9)); the part above 1e4 rad/s is O(1e-13). Trapezoid on 4000 log points:
        // relative error O(1e-6) (step Δln ω = 0.004).
        let omega: Vec<f64> =
            (0..4000).map(|i| 10f64.powf(-3.0 + 7.0 * i as f64 / 3999.0)).collect();
        let ones = Transfer {
            name: "e/r",
            magnitude: vec![1.0; omega.len()],
            bound: vec![1.0; omega.len()],
            max_ratio: 1.0,
        };
        let j = weighted_tracking_error(&[ones], &w, &omega);
        let full = std::f64::consts::PI * 2.1f64.powi(2) / (4.0 * 4.6f64.powi(3));
        let exact = ((full - 1e-3 * 2.1f64.powi(2) / 4.6f64.powi(4)) / std::f64::consts::PI).sqrt();
        assert!((j / exact - 1.0).abs() < 1e-5, "{j} vs {exact}");
    }
}
