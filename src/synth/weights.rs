//! The weight filters of the thesis' Fig. 5.4 (section 5.1.2): `Vr`, `Vd`, `Vn`, `We`, `Wu`,
//! their admissibility checks, their state-space realisation, and the weights stage
//! (`Vd` and `Wu` given or fitted to the bounds of `bound.json`).
//!
//! Purpose
//! -------
//! Given per axis the text of `Vr`, `Vn`, `We` (and the scale `c` of `We`), and for `Vd` and
//! `Wu` either text or a fit directive, produce continuous-time, stable, minimum-phase,
//! proper rational weights that satisfy on the bound's frequency grid ω (rad/s) and between
//! its points (a 4× denser grid, bounds interpolated linearly in log–log):
//! ```text
//!   |Vd(jω)|        ≥ sqrt(Φd(ω))                (disturbance spectrum)
//!   |Wu(jω)|        ≥ |TF_u(jω)| / F_rms          (actuator: RMS force F_rms, e.g. 100 N)
//!   |Wu(jω) Vd(jω)| ≥ ΔG,max(ω)                   (additive model-error cover)
//! ```
//! Method
//! ------
//! Sequential, as in the thesis: `Wu` first, against `L_u = |TF_u|/F_rms` held constant below
//! `floor_below_rad_s` (the thesis does not let `Wu` decrease below ≈ 1 rad/s, so that
//! `|Wu Vd| ≥ ΔG,max` does not force a huge low-frequency `Vd`); then `Vd` against
//! `L_d = max(sqrt Φd, ΔG,max / |Wu|)` with the chosen `Wu`. Each fit is
//! [`crate::synth::fit::fit_upper_envelope`] (lowest order meeting a tightness tolerance).
//! Finally all three bounds are checked on the dense grid; the minimum ratios are the
//! margins, and a margin below 1 is a violation (a warning, recorded in the artifact).
//!
//! Latency inside the first loop
//! -----------------------------
//! The camera closes the first loop as well as the second, so a camera with a frame more
//! latency than the identification rig had (a plant of the family, a slower frame grabber)
//! changes the identified system itself, not only the second loop's measurement. The
//! thesis' PD acts on the error, `F = P (u − p_m) + D (u̇ − v_m)` with `u̇` and `v_m` the same
//! backward difference, i.e. `F = C(z)(u − p_m)`; with the mechanics `P_m(z)` (force to
//! position) and the camera `z^{−L}`, the identified `G = H / (1 + H)` with the loop gain
//! `H = z^{−L} P_m C`. A further delay τ turns H into `e^{−jωτ} H` and, since
//! `H = G / (1 − G)`,
//! ```text
//!   G_τ = e^{−jωτ} G / (1 − (1 − e^{−jωτ}) G)
//! ```
//! — the perturbed system from the identified one alone, with no model of the mechanics or
//! of the PD. `latency_uncertainty_samples` D makes the cover bound
//! `sup_{0<τ≤DT} |G_τ − Ĝ_nom|` as well ([`latency_in_loop_error`]), so that the additive
//! robust-stability condition `|T_u| |Wu Vd| < 1` covers that latency. This is the
//! perturbation a fixed controller meets on a plant with a second camera frame: the output
//! delay of `delay_uncertainty_samples` (`|Ĝ_nom| 2 sin(ωDT/2)`) overstates it where the first
//! loop tracks (G ≈ 1: the first loop takes the latency up) and understates it near the first
//! loop's own resonance, where `1 − (1 − e^{−jωτ}) G` is small. The friction compensation
//! `W_c sign(v_m)` is not in the linear model: within a leg it is a constant force.
//!
//! References
//! ----------
//! Thesis section 5.1.2 (Fig. 5.4, 5.5); Skogestad & Postlethwaite, *Multivariable Feedback
//! Control*, 2nd ed. (2005), section 3.4 (weights) and 8.5 (additive uncertainty).
//!
//! Errors
//! ------
//! [`WeightError`]: a text that does not parse (with its column), an improper, unstable,
//! non-minimum-phase or zero weight, a bad frequency grid or bound.

use crate::lti::poles::EigenError;
use crate::lti::poly::poly_roots;
use crate::lti::tf::{controllable_canonical_reversed, Tf};
use crate::lti::{StateSpace, TimeBase};
use crate::synth::fit::{self, FitError, FitOptions};
use crate::synth::tfparse::{parse_tf, TfParseError};
use nalgebra::Complex;

/// The five weights of Fig. 5.4.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightName {
    /// Reference shaping: `r = Vr r̃`.
    Vr,
    /// Output disturbance and model error: `d = Vd d̃`.
    Vd,
    /// Measurement noise: `n = Vn ñ`.
    Vn,
    /// Tracking-error weight: `ẽ = We e` (`We = c · shape`).
    We,
    /// Control (first-loop reference) weight: `ũ = Wu u`.
    Wu,
}

impl WeightName {
    /// The name as in the thesis and the spec file.
    pub fn as_str(self) -> &'static str {
        match self {
            WeightName::Vr => "Vr",
            WeightName::Vd => "Vd",
            WeightName::Vn => "Vn",
            WeightName::We => "We",
            WeightName::Wu => "Wu",
        }
    }
}

impl std::fmt::Display for WeightName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a weight or the weights stage is not acceptable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    /// The text does not parse.
    #[error("{name}: {source}")]
    Parse {
        /// Which weight.
        name: WeightName,
        /// The parser's error (with the column).
        source: TfParseError,
    },
    /// More zeros than poles: the generalized plant would not be proper.
    #[error("{name}: improper (numerator degree {num_degree} > denominator degree {den_degree}); a weight must be proper")]
    Improper {
        /// Which weight.
        name: WeightName,
        /// Numerator degree.
        num_degree: usize,
        /// Denominator degree.
        den_degree: usize,
    },
    /// A pole with Re ≥ 0: the generalized plant would not be stabilizable.
    #[error(
        "{name}: unstable, pole {re} {im:+}j has a non-negative real part; a weight must be stable"
    )]
    Unstable {
        /// Which weight.
        name: WeightName,
        /// Real part of the pole.
        re: f64,
        /// Imaginary part of the pole.
        im: f64,
    },
    /// A zero with Re ≥ 0: magnitude-only weights are taken minimum phase (a zero on the
    /// imaginary axis would also put a zero of P12 or P21 on the boundary).
    #[error("{name}: non-minimum-phase, zero {re} {im:+}j has a non-negative real part; a weight must be minimum phase")]
    NonMinimumPhase {
        /// Which weight.
        name: WeightName,
        /// Real part of the zero.
        re: f64,
        /// Imaginary part of the zero.
        im: f64,
    },
    /// The weight is identically zero.
    #[error("{name}: identically zero; a weight must be nonzero")]
    Zero {
        /// Which weight.
        name: WeightName,
    },
    /// A scale (`We`'s c, the reference noise, F_rms, …) that is not a positive finite number.
    #[error("{what}: expected a positive finite number, found {value}")]
    BadScale {
        /// Which quantity.
        what: &'static str,
        /// The value found.
        value: f64,
    },
    /// The roots of a polynomial could not be computed (QR iteration did not converge).
    #[error("{name}: the roots of the {which} could not be computed: {source}")]
    Roots {
        /// Which weight.
        name: WeightName,
        /// "numerator" or "denominator".
        which: &'static str,
        /// The eigenvalue failure.
        source: EigenError,
    },
    /// `Wu` is to be fitted but the bound has no actuator gain |TF_u|.
    #[error("Wu: a fit needs |TF_u| (actuator_gain_max), which the bound does not have (no model has an actuator model); give Wu as text")]
    NoActuatorData,
    /// `delay_uncertainty_samples` or `latency_uncertainty_samples` (named) needs the
    /// nominal model's response, which the bound does not have.
    #[error("{what}: the bound has no nominal_response to scale the delay's error by")]
    NoNominalResponse {
        /// The spec field that needs it.
        what: &'static str,
    },
    /// With `latency_uncertainty_samples` the nominal model's first loop reaches its
    /// stability boundary (1 − (1 − e^{−jωτ}) Ĝ_nom = 0) within the latency: no cover
    /// can bound that change.
    #[error("latency_uncertainty_samples = {samples}: with that much more latency the nominal model's first loop is on its stability boundary at {at_rad_s:.3} rad/s (its error is unbounded there); the second loop cannot be made robust to it")]
    LatencyUnbounded {
        /// The spec's value.
        samples: f64,
        /// Where (design axis, rad/s).
        at_rad_s: f64,
    },
    /// A fit failed or the bound data are unusable.
    #[error("{0}")]
    Fit(#[from] FitError),
}

/// One weight: its text (as given, or written by the fit) and its rational function.
#[derive(Debug, Clone, PartialEq)]
pub struct Weight {
    /// Which weight.
    pub name: WeightName,
    /// The transfer function as text (`"2.1/(s+4.6)^2"`).
    pub text: String,
    /// The rational function in `s`.
    pub tf: Tf,
}

impl Weight {
    /// Parses and checks a weight given as text.
    pub fn parse(name: WeightName, text: &str) -> Result<Self, WeightError> {
        let tf = parse_tf(text).map_err(|source| WeightError::Parse { name, source })?;
        let w = Weight { name, text: text.to_string(), tf };
        w.check()?;
        Ok(w)
    }

    /// A weight from coefficients (descending powers of s), checked.
    pub fn from_coefficients(
        name: WeightName,
        text: String,
        num: Vec<f64>,
        den: Vec<f64>,
    ) -> Result<Self, WeightError> {
        if den.is_empty() || den[0] == 0.0 || num.is_empty() {
            return Err(WeightError::Zero { name });
        }
        let lead = den[0];
        let tf = Tf {
            num: num.iter().map(|x| x / lead).collect(),
            den: den.iter().map(|x| x / lead).collect(),
            time: TimeBase::Continuous,
        };
        let w = Weight { name, text, tf };
        w.check()?;
        Ok(w)
    }

    /// Checks the weight is nonzero, proper, stable and minimum phase.
    pub fn check(&self) -> Result<(), WeightError> {
        let name = self.name;
        let tf = &self.tf;
        if tf.num.iter().all(|&x| x == 0.0) {
            return Err(WeightError::Zero { name });
        }
        if !tf.is_proper() {
            return Err(WeightError::Improper {
                name,
                num_degree: tf.num_degree(),
                den_degree: tf.den_degree(),
            });
        }
        let poles = poly_roots(&tf.den).map_err(|source| WeightError::Roots {
            name,
            which: "denominator",
            source,
        })?;
        if let Some(p) = poles.iter().find(|p| p.re >= 0.0) {
            return Err(WeightError::Unstable { name, re: p.re, im: p.im });
        }
        let zeros = poly_roots(&tf.num).map_err(|source| WeightError::Roots {
            name,
            which: "numerator",
            source,
        })?;
        if let Some(z) = zeros.iter().find(|z| z.re >= 0.0) {
            return Err(WeightError::NonMinimumPhase { name, re: z.re, im: z.im });
        }
        Ok(())
    }

    /// |W(jω)| on a grid of ω in rad/s.
    pub fn magnitude(&self, omega: &[f64]) -> Vec<f64> {
        omega.iter().map(|&w| self.tf.mag(w)).collect()
    }

    /// The order (denominator degree).
    pub fn order(&self) -> usize {
        self.tf.den_degree()
    }

    /// A continuous-time state-space realisation (controllable canonical form, cf. SLICOT
    /// TD04AD for the SISO case): `A` the companion matrix of the monic denominator,
    /// `B = e_n`, `C` the strictly proper numerator's coefficients, `D` the direct
    /// feed-through (the numerator's `s^n` coefficient).
    pub fn statespace(&self) -> StateSpace {
        rational_statespace(&self.tf)
    }
}

/// A SISO continuous-time realisation of a proper rational function with monic
/// denominator ([`crate::lti::tf::controllable_canonical_reversed`]: companion row last,
/// `B = e_n`).
pub fn rational_statespace(tf: &Tf) -> StateSpace {
    controllable_canonical_reversed(&tf.num, &tf.den, TimeBase::Continuous)
}

/// How `Vd` or `Wu` is obtained.
#[derive(Debug, Clone, PartialEq)]
pub enum WeightSource {
    /// Given as text.
    Given(String),
    /// Fitted to the bounds.
    Fit(FitDirective),
}

/// A fit directive of the spec.
#[derive(Debug, Clone, PartialEq)]
pub struct FitDirective {
    /// Highest order tried (0, 1, 2, … up to this).
    pub max_order: usize,
    /// Accept the lowest order whose mean overbound (log-frequency average of
    /// 20 log10(|W|/L)) is at most this many dB.
    pub tolerance_db: f64,
    /// Minimum ratio |W|/L enforced on the dense grid (≥ 1), e.g. 1.01.
    pub margin: f64,
    /// For `Wu`: the actuator RMS force F_rms in N (|Wu| ≥ |TF_u| / F_rms).
    pub f_rms_n: Option<f64>,
    /// For `Wu`: below this frequency (rad/s) the lower bound is held at its value there.
    pub floor_below_rad_s: Option<f64>,
    /// For `Wu`: below `floor_below_rad_s` the lower bound is at least this gain (the
    /// reference design's Wu(0) = 5 = 0.5/|Vr(0)|: a large low-frequency Wu lets Vd, hence
    /// the disturbance the error weight sees, stay small, while |Wu Vr| ≤ 1/2 still allows
    /// u ≈ r).
    pub floor_gain: Option<f64>,
}

/// The weights spec of one axis (domain form of the `weights_spec` kind).
#[derive(Debug, Clone, PartialEq)]
pub struct WeightsSpec {
    /// Reference weight text.
    pub vr: String,
    /// Noise weight text.
    pub vn: String,
    /// Shape of the tracking-error weight (text); `We = c · shape`.
    pub we: String,
    /// The scale c of `We` (the starting value when `--tune-we` tunes it).
    pub we_scale: f64,
    /// `Vd`: text or fit.
    pub vd: WeightSource,
    /// `Wu`: text or fit.
    pub wu: WeightSource,
    /// The actuator RMS force F_rms in N used for the `Wu` bound when `Wu` is given as text
    /// (a fit directive carries its own).
    pub f_rms_n: f64,
    /// Weight of the fictitious noise on the reference measurement (regularisation of the
    /// singular D21, README of `tests/fixtures/reference`: 1e-4 by default).
    pub reference_noise: f64,
    /// The robust-stability margin m: `Vd` is fitted so that `|Wu Vd| ≥ m ΔG,max`, so a
    /// design with γ ≤ 1 tolerates m times the cover (1: the thesis' bound itself).
    pub robust_margin: f64,
    /// The most the margin grows with the relative cover where it exceeds 1:
    /// `m(ω) = m · min(R, max(1, ΔG,max/|Ĝ_nom|))`, R this cap (1: no growth). Where the cover is larger than the nominal model
    /// the model says nothing about the phase, and a controller with gain there can take
    /// damping from the modes the cover hides (a pole of damping ζ at ω moves by up to
    /// |T_u| times its residue); the margin makes |T_u| fall as the model's relative error
    /// grows, so the modes the second loop cannot see keep the damping the first loop gives.
    pub robust_margin_relative: f64,
    /// The measurement's latency L in samples of the model: the tracking error of the
    /// design is `z^{−L} r − y`, so that the measured position tracks the reference delayed
    /// by the frames it lags and the true position tracks the reference itself (0: `r − y`,
    /// the thesis').
    pub reference_delay_samples: usize,
    /// The measurement delay the design must tolerate beyond the one in the models, D
    /// samples of the models' sample time T: the cover `|Wu Vd|` must bound, besides
    /// `m ΔG,max`, the additive error `|Ĝ_nom(jω)| · sup_{0≤τ≤DT} |1 − e^{−jωτ}| =
    /// |Ĝ_nom| · 2 sin(min(ωDT, π)/2)` of that delay, so a design with γ ≤ 1 keeps a delay
    /// margin of about D samples (0: none, the thesis' bound).
    pub delay_uncertainty_samples: f64,
    /// The camera latency the design must tolerate beyond the one in the models, D samples,
    /// where the camera also closes the first loop: a frame more delays the first loop's
    /// measurement as well as the second loop's, so it changes the identified system
    /// itself. With a first loop that acts on the error `u − p_m` (the thesis' PD: P and
    /// D act on `r − p_m` and `ṙ − v_m` alike), G = H/(1 + H) with the loop gain H, and a
    /// further delay τ makes it `G_τ = e^{−jωτ} G / (1 − (1 − e^{−jωτ}) G)` — a function
    /// of G alone (module docs, "Latency inside the first loop"). The cover `|Wu Vd|` must
    /// bound `sup_{0<τ≤DT} |G_τ − Ĝ_nom|` on the nominal model too (0: none).
    pub latency_uncertainty_samples: f64,
}

/// The bound data the weights are fitted to (from `bound.json`).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundData {
    /// Frequency grid, rad/s, strictly increasing.
    pub omega_rad_s: Vec<f64>,
    /// ΔG,max on the grid.
    pub cover: Vec<f64>,
    /// Φd (max over experiments) on the grid, in the continuous-time normalisation of the
    /// weights (the spectrum of `Vd` driven by unit-intensity white noise is |Vd(jω)|²): the
    /// discrete Φv of `bound.json` times the model's sample time.
    pub disturbance_spectrum_max: Vec<f64>,
    /// max |TF_u| on the grid (N per m of first-loop reference).
    pub actuator_gain_max: Vec<f64>,
    /// The models' sample time (s).
    pub dt: f64,
    /// Ĝ_nom on the grid (empty: not known; the relative margin is then not applied).
    pub nominal_response: Vec<Complex<f64>>,
}

/// The weights of one axis, ready for the generalized plant.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisWeights {
    /// Reference weight.
    pub vr: Weight,
    /// Disturbance / model-error weight.
    pub vd: Weight,
    /// Noise weight.
    pub vn: Weight,
    /// The shape of the tracking-error weight (`We = we_scale · we_shape`).
    pub we_shape: Weight,
    /// The scale c of `We`.
    pub we_scale: f64,
    /// Control weight.
    pub wu: Weight,
    /// Weight of the fictitious reference-measurement noise.
    pub reference_noise: f64,
    /// The reference delay of the tracking error, L samples of `reference_delay_dt_s`
    /// (0: none; see [`WeightsSpec::reference_delay_samples`]).
    pub reference_delay_samples: usize,
    /// The sample time of the delay (the models', s).
    pub reference_delay_dt_s: f64,
}

impl AxisWeights {
    /// `We = c · shape` as a rational function.
    pub fn we(&self) -> Tf {
        self.we_shape.tf.scaled(self.we_scale)
    }

    /// The reference model of the tracking error in s: the inverse Tustin image of
    /// `z^{−L}` at the models' sample time T, `((2/T − s)/(2/T + s))^L` (exact in the design
    /// domain, which is the inverse Tustin image of the discrete model); 1 for L = 0.
    pub fn reference_model(&self) -> Tf {
        let a = 2.0 / self.reference_delay_dt_s;
        let one = Tf { num: vec![-1.0, a], den: vec![1.0, a], time: TimeBase::Continuous };
        (0..self.reference_delay_samples)
            .fold(Tf::constant(1.0, TimeBase::Continuous), |acc, _| acc.mul(&one))
    }
}

/// What a fit of one weight reported.
#[derive(Debug, Clone, PartialEq)]
pub struct FitInfo {
    /// The order chosen.
    pub order: usize,
    /// Mean overbound in dB at each order tried (order, dB).
    pub tried: Vec<(usize, f64)>,
    /// True when no order up to the maximum met the tolerance.
    pub tolerance_met: bool,
}

/// Minimum ratios weight / bound on the dense grid, and where they occur.
#[derive(Debug, Clone, PartialEq)]
pub struct Margin {
    /// min over the dense grid of |W|/L.
    pub min_ratio: f64,
    /// The frequency (rad/s) of the minimum.
    pub at_rad_s: f64,
}

/// The result of the weights stage for one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightsDesign {
    /// The weights.
    pub weights: AxisWeights,
    /// Fit report of `Vd` (None when given).
    pub vd_fit: Option<FitInfo>,
    /// Fit report of `Wu` (None when given).
    pub wu_fit: Option<FitInfo>,
    /// |Vd| / sqrt(Φd).
    pub margin_vd: Margin,
    /// |Wu| / (|TF_u| / F_rms).
    pub margin_wu: Margin,
    /// |Wu Vd| / ΔG,max.
    pub margin_cover: Margin,
    /// |Wu Vd| over all it must bound: `m(ω) ΔG,max` plus the delay's error
    /// ([`WeightsSpec::delay_uncertainty_samples`]).
    pub margin_cover_target: Margin,
    /// The measurement delay the cover tolerates beyond the models' (samples).
    pub delay_uncertainty_samples: f64,
    /// The camera latency inside the first loop the cover tolerates beyond the models'
    /// (samples; [`WeightsSpec::latency_uncertainty_samples`]).
    pub latency_uncertainty_samples: f64,
    /// Violated bounds (margin < 1), in words.
    pub violations: Vec<String>,
    /// Warnings (violations included).
    pub warnings: Vec<WeightWarning>,
}

/// A warning of the weights stage: printed, and recorded in the artifact's `warnings`.
#[derive(Debug, Clone, PartialEq)]
pub enum WeightWarning {
    /// No order up to the fit directive's `max_order` brings the mean overbound within its
    /// tolerance: the order `order` is kept (it still overbounds, conservatively).
    FitTolerance {
        /// The fitted weight (`Wu`, `Vd`).
        weight: WeightName,
        /// The directive's highest order.
        max_order: usize,
        /// The directive's tolerance, dB.
        tolerance_db: f64,
        /// Each order tried with its mean overbound, dB.
        tried: Vec<(usize, f64)>,
        /// The order kept.
        order: usize,
    },
    /// A bound the weights must meet is violated on the dense grid (margin below its need).
    BoundViolated {
        /// The bound, in words (`|Vd| ≥ sqrt(Φd)`).
        bound: String,
        /// The smallest ratio of the weight to what it must bound.
        min_ratio: f64,
        /// Where it is smallest, rad/s.
        at_rad_s: f64,
    },
    /// A note of the caller about the weights it delivers (a damping search's outcome).
    Note(String),
}

impl std::fmt::Display for WeightWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WeightWarning::FitTolerance { weight, max_order, tolerance_db, tried, order } => {
                let list =
                    tried.iter().map(|(o, db)| format!("{o}: {db:.1} dB")).collect::<Vec<_>>();
                write!(
                    f,
                    "{weight}: no order up to {max_order} overbounds within {tolerance_db} dB \
                     (mean overbound {}); order {order} kept",
                    list.join(", ")
                )
            }
            WeightWarning::BoundViolated { bound, min_ratio, at_rad_s } => {
                write!(f, "{bound} violated: minimum ratio {min_ratio:.4} at {at_rad_s:.3} rad/s")
            }
            WeightWarning::Note(text) => f.write_str(text),
        }
    }
}

pub(crate) fn positive(what: &'static str, value: f64) -> Result<f64, WeightError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(WeightError::BadScale { what, value })
    }
}

impl BoundData {
    /// The bound data from the bound stage's figures: `phi_v` is its disturbance spectrum in
    /// the discrete normalisation of the models' sample time `dt` (a white sequence of
    /// variance σ² has Φ ≡ σ²). The weights are continuous filters driven by unit-intensity
    /// white noise, whose output spectrum is |Vd(jω)|²; below Nyquist the two normalisations
    /// differ by the sample time, `Φc(ω) = T·Φv(ω)`, which is what is kept.
    pub fn from_discrete_spectrum(
        omega_rad_s: Vec<f64>,
        cover: Vec<f64>,
        phi_v: &[f64],
        actuator_gain_max: Vec<f64>,
        dt: f64,
        nominal_response: Vec<Complex<f64>>,
    ) -> BoundData {
        BoundData {
            omega_rad_s,
            cover,
            disturbance_spectrum_max: phi_v.iter().map(|p| p * dt).collect(),
            actuator_gain_max,
            dt,
            nominal_response,
        }
    }

    /// |Ĝ_nom| on the grid (empty: not known).
    pub fn nominal_gain(&self) -> Vec<f64> {
        self.nominal_response.iter().map(|g| g.norm()).collect()
    }

    /// The bound moved onto the frequency axis of a continuous design made through the
    /// bilinear map of the model's sample time `dt`.
    ///
    /// The nominal model is identified in discrete time and designed for in continuous time
    /// through `s = (2/T)(z − 1)/(z + 1)` (`synth::xy::nominal_continuous`), which carries the
    /// discrete frequency ω onto `ωc = (2/T) tan(ωT/2)`. A bound measured at ω therefore
    /// constrains the continuous weights at ωc, not at ω: the difference is 2 % at 25 rad/s
    /// for T = 0.02 s, but the last grid points crowd towards Nyquist, where the model's
    /// |TF_u| and ΔG,max (hold and decimation effects) would otherwise be demanded of `Wu` and
    /// `Vd` at ω ≤ π/T instead of at ωc → ∞. Points within 3 % of Nyquist (ωc > 21/T, far above
    /// any loop bandwidth of the design) are dropped.
    pub fn on_bilinear_axis(&self, dt: f64) -> BoundData {
        let nyquist = std::f64::consts::PI / dt;
        let keep: Vec<usize> = (0..self.omega_rad_s.len())
            .filter(|&i| self.omega_rad_s[i] <= 0.97 * nyquist)
            .collect();
        let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        BoundData {
            omega_rad_s: keep
                .iter()
                .map(|&i| 2.0 / dt * (self.omega_rad_s[i] * dt / 2.0).tan())
                .collect(),
            cover: pick(&self.cover),
            disturbance_spectrum_max: pick(&self.disturbance_spectrum_max),
            actuator_gain_max: pick(&self.actuator_gain_max),
            dt: self.dt,
            nominal_response: keep
                .iter()
                .filter_map(|&i| self.nominal_response.get(i).copied())
                .collect(),
        }
    }
}

/// The actuator gain seen by a controller designed around a two-loop system (iterations ≥ 2):
/// the previous controller `K = [Cpf, −Cfb]` turns the new control signal `u_new` into the
/// first loop's reference `u₁ = Cpf/(1 + Cfb G₁) · u_new` (`G₁` the first-loop model), so the
/// force per unit `u_new` is `|TF_u₁| · |Cpf/(1 + Cfb G₁)|`. `tf_u1` is iteration 1's
/// max |TF_u| on the grid, `g1`, `cpf`, `cfb` the responses on the same grid.
pub fn actuator_gain_through_previous(
    tf_u1: &[f64],
    g1: &[Complex<f64>],
    cpf: &[Complex<f64>],
    cfb: &[Complex<f64>],
) -> Vec<f64> {
    (0..tf_u1.len())
        .map(|i| tf_u1[i] * (cpf[i] / (Complex::new(1.0, 0.0) + cfb[i] * g1[i])).norm())
        .collect()
}

/// The growth of the robust margin at one frequency (`WeightsSpec::robust_margin_relative`):
/// `min(cap, max(1, ΔG/|Ĝ|))`, 1 where the nominal gain is not positive.
pub fn margin_growth(cover: f64, nominal_gain: f64, cap: f64) -> f64 {
    if nominal_gain > 0.0 {
        (cover / nominal_gain).clamp(1.0, cap)
    } else {
        1.0
    }
}

/// The weights stage (see the module documentation): parses the given weights, fits `Wu`
/// then `Vd` where asked, and checks the three bounds on the 4× denser grid.
pub fn design_weights(spec: &WeightsSpec, bound: &BoundData) -> Result<WeightsDesign, WeightError> {
    let vr = Weight::parse(WeightName::Vr, &spec.vr)?;
    let vn = Weight::parse(WeightName::Vn, &spec.vn)?;
    let we_shape = Weight::parse(WeightName::We, &spec.we)?;
    let we_scale = positive("We_scale", spec.we_scale)?;
    let reference_noise = positive("reference_noise", spec.reference_noise)?;
    let m_rs = positive("robust_margin", spec.robust_margin)?;
    if spec.reference_delay_samples > 0 {
        positive("dt", bound.dt)?;
    }
    fit::check_grid(&bound.omega_rad_s)?;
    let n = bound.omega_rad_s.len();
    for (what, v) in [
        ("cover", &bound.cover),
        ("disturbance_spectrum_max", &bound.disturbance_spectrum_max),
        ("actuator_gain_max", &bound.actuator_gain_max),
    ] {
        fit::check_values(what, v, n)?;
    }
    let omega = &bound.omega_rad_s;
    let dense = fit::dense_grid(omega);
    let mut warnings = Vec::new();

    // Wu against |TF_u| / F_rms.
    let f_rms = match &spec.wu {
        WeightSource::Fit(d) => positive("Wu.fit.f_rms_n", d.f_rms_n.unwrap_or(spec.f_rms_n))?,
        WeightSource::Given(_) => positive("f_rms_n", spec.f_rms_n)?,
    };
    // The growth of the robust-stability margin with the relative cover (see
    // `WeightsSpec::robust_margin_relative`): it raises both the Wu bound and the cover Wu Vd
    // must bound, so that Vd — which also weighs the output disturbance in e/d — keeps its
    // size and only |T_u| must fall where the model's relative error is large.
    let cap = spec.robust_margin_relative;
    if !(cap.is_finite() && cap >= 1.0) {
        return Err(WeightError::BadScale { what: "robust_margin_relative", value: cap });
    }
    let nominal_gain = bound.nominal_gain();
    let relative = cap > 1.0 && nominal_gain.len() == n;
    let growth: Vec<f64> = (0..n)
        .map(|i| if relative { margin_growth(bound.cover[i], nominal_gain[i], cap) } else { 1.0 })
        .collect();
    // The cover times the robust-stability margin, plus the error of an unmodelled delay
    // (`WeightsSpec::delay_uncertainty_samples`): what |Wu Vd| must bound.
    let (delay, latency) = (spec.delay_uncertainty_samples, spec.latency_uncertainty_samples);
    for (what, d) in
        [("delay_uncertainty_samples", delay), ("latency_uncertainty_samples", latency)]
    {
        if !(d.is_finite() && d >= 0.0) {
            return Err(WeightError::BadScale { what, value: d });
        }
        if d > 0.0 {
            positive("dt", bound.dt)?;
            if bound.nominal_response.len() != n {
                return Err(WeightError::NoNominalResponse { what });
            }
        }
    }
    let delay_error = |i: usize| {
        if delay > 0.0 {
            let theta = (omega[i] * delay * bound.dt).min(std::f64::consts::PI);
            nominal_gain[i] * 2.0 * (theta / 2.0).sin()
        } else {
            0.0
        }
    };
    let latency_error = (0..n)
        .map(|i| {
            if latency > 0.0 {
                let tau = latency * bound.dt;
                latency_in_loop_error(bound.nominal_response[i], omega[i], tau, bound.dt)
                    .ok_or(WeightError::LatencyUnbounded { samples: latency, at_rad_s: omega[i] })
            } else {
                Ok(0.0)
            }
        })
        .collect::<Result<Vec<f64>, _>>()?;
    let l_u: Vec<f64> =
        bound.actuator_gain_max.iter().zip(&growth).map(|(g, k)| g * k / f_rms).collect();
    let (wu, wu_fit) = match &spec.wu {
        WeightSource::Given(text) => (Weight::parse(WeightName::Wu, text)?, None),
        WeightSource::Fit(d) => {
            if l_u.iter().all(|&v| v == 0.0) {
                return Err(WeightError::NoActuatorData);
            }
            let held = match d.floor_below_rad_s {
                Some(wf) => {
                    let gain = match d.floor_gain {
                        Some(g) => positive("Wu.fit.floor_gain", g)?,
                        None => 0.0,
                    };
                    hold_below(omega, &l_u, positive("Wu.fit.floor_below_rad_s", wf)?, gain)
                }
                None => l_u.clone(),
            };
            let held_dense = fit::interp_loglog(omega, &held, &dense);
            let f = fit::fit_upper_envelope(omega, &held, &dense, &held_dense, &options(d)?)?;
            let w = Weight::from_coefficients(WeightName::Wu, f.text.clone(), f.tf.num, f.tf.den)?;
            if !f.tolerance_met {
                warnings.push(tolerance_warning(WeightName::Wu, d, &f.tried, f.order));
            }
            (w, Some(FitInfo { order: f.order, tried: f.tried, tolerance_met: f.tolerance_met }))
        }
    };

    // Vd against max(sqrt Φd, ΔG,max / |Wu|).
    let sqrt_phi: Vec<f64> = bound.disturbance_spectrum_max.iter().map(|p| p.sqrt()).collect();
    let wu_mag = wu.magnitude(omega);
    let wu_mag_dense = wu.magnitude(&dense);
    let sqrt_phi_dense = fit::interp_loglog(omega, &sqrt_phi, &dense);
    let cover_m: Vec<f64> = (0..n)
        .map(|i| m_rs * bound.cover[i] * growth[i] + delay_error(i) + latency_error[i])
        .collect();
    let cover_dense = fit::interp_loglog(omega, &cover_m, &dense);
    let (vd, vd_fit) = match &spec.vd {
        WeightSource::Given(text) => (Weight::parse(WeightName::Vd, text)?, None),
        WeightSource::Fit(d) => {
            let l_d: Vec<f64> = (0..n).map(|i| sqrt_phi[i].max(cover_m[i] / wu_mag[i])).collect();
            let l_d_dense: Vec<f64> = (0..dense.len())
                .map(|i| sqrt_phi_dense[i].max(cover_dense[i] / wu_mag_dense[i]))
                .collect();
            let f = fit::fit_upper_envelope(omega, &l_d, &dense, &l_d_dense, &options(d)?)?;
            let w = Weight::from_coefficients(WeightName::Vd, f.text.clone(), f.tf.num, f.tf.den)?;
            if !f.tolerance_met {
                warnings.push(tolerance_warning(WeightName::Vd, d, &f.tried, f.order));
            }
            (w, Some(FitInfo { order: f.order, tried: f.tried, tolerance_met: f.tolerance_met }))
        }
    };

    // The three bounds on the dense grid.
    let vd_mag_dense = vd.magnitude(&dense);
    let l_u_dense = fit::interp_loglog(omega, &l_u, &dense);
    let margin_vd = min_ratio(&dense, &vd_mag_dense, &sqrt_phi_dense);
    let margin_wu = min_ratio(&dense, &wu_mag_dense, &l_u_dense);
    let product: Vec<f64> = (0..dense.len()).map(|i| wu_mag_dense[i] * vd_mag_dense[i]).collect();
    // Against the cover itself, so that the margin m shows as a ratio ≥ m.
    let cover_plain_dense = fit::interp_loglog(omega, &bound.cover, &dense);
    let margin_cover = min_ratio(&dense, &product, &cover_plain_dense);
    let margin_cover_target = min_ratio(&dense, &product, &cover_dense);
    let mut violations = Vec::new();
    let need_cover = format!("|Wu·Vd| ≥ {m_rs}·ΔG,max");
    for (what, m, need) in [
        ("|Vd| ≥ sqrt(Φd)", &margin_vd, 1.0),
        ("|Wu| ≥ |TF_u|/F_rms", &margin_wu, 1.0),
        (need_cover.as_str(), &margin_cover, m_rs),
    ]
    .into_iter()
    // With a delay or latency demand, also the whole of what the cover was fitted to.
    .chain((delay > 0.0 || latency > 0.0).then_some((
        "|Wu·Vd| ≥ m·ΔG,max + the delay's and the latency's errors (delay_uncertainty_samples, latency_uncertainty_samples)",
        &margin_cover_target,
        1.0,
    ))) {
        if m.min_ratio < need {
            violations.push(WeightWarning::BoundViolated {
                bound: what.to_string(),
                min_ratio: m.min_ratio,
                at_rad_s: m.at_rad_s,
            });
        }
    }
    warnings.extend(violations.iter().cloned());
    let violations = violations.iter().map(ToString::to_string).collect();
    Ok(WeightsDesign {
        weights: AxisWeights {
            vr,
            vd,
            vn,
            we_shape,
            we_scale,
            wu,
            reference_noise,
            reference_delay_samples: spec.reference_delay_samples,
            reference_delay_dt_s: if spec.reference_delay_samples > 0 { bound.dt } else { 1.0 },
        },
        vd_fit,
        wu_fit,
        margin_vd,
        margin_wu,
        margin_cover,
        margin_cover_target,
        delay_uncertainty_samples: delay,
        latency_uncertainty_samples: latency,
        violations,
        warnings,
    })
}

/// The true frequency ω of the design's (bilinear-warped) frequency `omega_c`, for models of
/// sample time `dt`: ω = (2/T) atan(ω_c T/2), the inverse of [`BoundData::on_bilinear_axis`].
pub fn true_frequency(omega_c: f64, dt: f64) -> f64 {
    2.0 / dt * (omega_c * dt / 2.0).atan()
}

/// Points of the latency interval (0, τ_max] at which [`latency_in_loop_error`] takes its
/// supremum. Measured on the default XY-table's y nominal model (one frame): the supremum
/// over 16 points equals the one over 1024 at every grid point (the error grows with τ
/// there, so it sits at τ = DT); the points guard a longer latency, where it need not.
const LATENCY_POINTS: usize = 16;

/// `sup_{0<τ≤τ_max} |G_τ − G|` at the continuous design frequency `omega_c` (the bilinear
/// axis of [`BoundData::on_bilinear_axis`], mapped back to the discrete ω of `g`), with
/// `G_τ = e^{−jωτ} G / (1 − (1 − e^{−jωτ}) G)`: the first loop of the nominal model `g`
/// with its measurement delayed by τ more ([`WeightsSpec::latency_uncertainty_samples`]).
/// None where `1 − (1 − e^{−jωτ}) G` vanishes (to √ε): the first loop with that latency
/// is itself on its stability boundary there and the error is unbounded. The cover is a
/// robust-stability argument for a first loop that stays stable with the latency (the
/// method's premise, which `evaluate` checks on the plant: `first_loop_linear_failures`).
pub fn latency_in_loop_error(g: Complex<f64>, omega_c: f64, tau_max: f64, dt: f64) -> Option<f64> {
    let omega = true_frequency(omega_c, dt);
    let one = Complex::new(1.0, 0.0);
    (1..=LATENCY_POINTS).try_fold(0.0f64, |worst, k| {
        let tau = tau_max * k as f64 / LATENCY_POINTS as f64;
        let q = Complex::from_polar(1.0, -omega * tau);
        let den = one - (one - q) * g;
        (den.norm() > f64::EPSILON.sqrt()).then(|| worst.max((q * g / den - g).norm()))
    })
}

pub(crate) fn options(d: &FitDirective) -> Result<FitOptions, WeightError> {
    let tolerance_db = positive("fit.tolerance_db", d.tolerance_db)?;
    // Above 100 (40 dB) the margin is no longer a safety factor but a different bound, and
    // at 1e308 the fitted gains overflow.
    if !(d.margin >= 1.0 && d.margin <= 100.0) {
        return Err(WeightError::BadScale { what: "fit.margin (1 … 100)", value: d.margin });
    }
    Ok(FitOptions { max_order: d.max_order, tolerance_db, margin: d.margin })
}

fn tolerance_warning(
    weight: WeightName,
    d: &FitDirective,
    tried: &[(usize, f64)],
    order: usize,
) -> WeightWarning {
    WeightWarning::FitTolerance {
        weight,
        max_order: d.max_order,
        tolerance_db: d.tolerance_db,
        tried: tried.to_vec(),
        order,
    }
}

/// `L(ω)` held at its value at `omega_floor` (linear interpolation in log–log), or at
/// `gain` if larger, below `omega_floor`.
fn hold_below(omega: &[f64], l: &[f64], omega_floor: f64, gain: f64) -> Vec<f64> {
    let at = fit::interp_loglog(omega, l, &[omega_floor])[0].max(gain);
    omega.iter().zip(l).map(|(&w, &v)| if w < omega_floor { v.max(at) } else { v }).collect()
}

pub(crate) fn min_ratio(omega: &[f64], w: &[f64], l: &[f64]) -> Margin {
    let mut best = Margin { min_ratio: f64::INFINITY, at_rad_s: omega[0] };
    for i in 0..omega.len() {
        if l[i] > 0.0 {
            let r = w[i] / l[i];
            if r < best.min_ratio {
                best = Margin { min_ratio: r, at_rad_s: omega[i] };
            }
        }
    }
    best
}

#[cfg(test)]
pub(crate) mod tests;
