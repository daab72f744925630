//! What a second loop does to the damping of the first loop's resonances, predicted from the
//! identified models alone, and the search of the weights' robust margin that keeps it.
//!
//! Purpose
//! -------
//! The linearised check of `evaluate` judges a design by the least damped pole of the
//! friction-free two-loop system, which a rig does not have. The identified models do not
//! show that damping either: friction damps their resonances (and lowers their peaks). What
//! they do show well is the *change* a second loop makes. Near a lightly damped pole p of the
//! first loop G (residue R), the second loop `u = Cpf r − Cfb a_m` moves the pole to
//! ```text
//!     p' ≈ p − Cfb(p) R,      so    ζ' ≈ ζ (1 + Re L(jω_p)),   L = Cfb G,
//! ```
//! ω_p the resonance peak: with `G(jω_p) ≈ R / (jω_p − p) = R / (ζ ω_n)` the shift's real
//! part is `−ζ ω_n Re L(jω_p)`. The factor `ρ = 1 + Re L(jω_p)` is the damping the second
//! loop keeps: above 1 it damps the mode (L in the right half-plane at the peak), below 1 it
//! takes damping away (ρ = 0.61 on a plant of the family whose linearised ratio was 0.61).
//! Measured on the plant family (examples/plants, 438 linearised points against the
//! model of the same spring and y), the predicted ρ at the torsion modes is within 0.1 of
//! the friction-free ratio ζ_two-loop / ζ_first-loop.
//!
//! [`predict_modes`] applies this to every identified model: for each pole of the model with
//! ζ ≤ [`MAX_MODE_ZETA`] below half the Nyquist frequency (above it the low-order models'
//! poles are fit artefacts), the peak of |G| within ±15 % of ω_n, ρ there, and the predicted
//! damping against the requirement `min(ζ_req, ζ_machine)` — the rule of `evaluate`'s
//! certificate, with the model standing in for the machine.
//!
//! The machine's damping
//! ---------------------
//! The shift of the damping, `Δζ = ζ_model (ρ − 1) = Re(Cfb(jω_p) R) / ω_n` to first order,
//! does not depend on the mode's own damping: the residue R is the same for the machine and
//! a model that is only damped more. The friction of the identification experiment does damp
//! the models more than the friction-free machine the linearised check judges: on the plant
//! family (examples/plants, the torsion mode at k = 4.6 kN/m, y = +0.25 m, the least damped
//! point) the models' ζ exceeds the machine's by 15–24 % on 11 of the 18 plants (0.0272
//! against 0.0215 on the default plant; less on the others, and on three whose model there
//! is a near-undamped fit the model is damped less), at the stiffer springs by 0–5 %, at the
//! well-damped modes at y = −0.125 m by 20–25 %. The prediction is therefore
//! ```text
//!     ζ' = ζ_model (1 − φ) + ζ_model (ρ − 1)    against    min(ζ_req, ζ_model (1 − φ)),
//! ```
//! φ the spec's `model_damping_excess` (`examples/weights-x.json`: 0.25, the largest share
//! measured, rounded up). With φ = 0 it is `ζ_model ρ` against `min(ζ_req, ζ_model)`. Where
//! a model is damped more than ζ_req it matters most: a second loop that takes 30 % of a
//! 0.031 model mode's damping is predicted 0.022 ≥ 0.02 with φ = 0, while the machine's 0.0247
//! falls to 0.0160 (belts ×1.2 of the family: 0.0157 measured); with φ = 0.25 the prediction is
//! 0.0145.
//!
//! [`search_robust_margin`] fits the weights for each candidate cap R of the relative robust margin
//! (`WeightsSpec::robust_margin_relative`), designs as `synthesize --tune-we` does and keeps, among
//! the candidates whose predicted damping meets the requirement with the spec's margin on every
//! model and whose predicted tracking on the nominal model is better than the first loop's alone
//! (`‖(e/r)·Vr‖₂` against `u = r`, [`crate::synth::xy::PredictedTracking`]), the one predicted to
//! track best. Every candidate of a round is tried: neither the damping kept nor the tracking is
//! monotonic in R (on belts ×1.2 of the family R = 1.25 passes with a predicted 5.1× and R = 1.5
//! with 11.6×). With a `latency_uncertainty_samples` demand the candidates are tried with it first
//! (until one tracks worse than the first loop: a larger R only makes the design more cautious)
//! and, if none passes, again without it: the first loop with a frame more may ring so much (a
//! light y slide) that every design covering it tracks worse than the first loop alone (masses
//! ×0.75 of the family: 0.26–0.28× predicted, 0.1× on the simulator), and robustness to a latency
//! the machine does not have is not worth that. When no step passes, the last round's designs whose
//! predicted damping meets the requirement without the margin and that track better than the first
//! loop are next, the best tracking of them (on masses ×1.25 of the family, measured before the x
//! bound's realisation spread, no candidate meets the margin: the best damping, R = 1.1, predicted
//! 7.1× and gave 7.9× on the sweep; R = 1.75, 1.005 of the requirement, predicted 8.4× and gives
//! 9.7×, with ζ 0.0207 against the first loop's 0.0197); else the damping alone chooses among them,
//! as it did before the tracking demand: the first that keeps it with the margin, else the best
//! ([`choose_step`]).
//!
//! Several measurements
//! --------------------
//! With a bound of several measurement channels ([`ChannelSearch`]) every candidate is
//! designed as `synthesize` will design it: the channels' weights follow the candidate's `Wu`,
//! `Vd` and R (each channel's margin grown with its own relative cover), their shares are
//! allocated (`synth::channels::allocate_channels`), and the damping is predicted with the
//! loop gain of every channel the controller reads, `L = Σ_c Cfb_c G_c` at the peak of the
//! tracked output (the first-order shift of a common pole: its residue is the column of the
//! channels' residues).
//!
//! The spec may then prefer the least growth ([`Preference::LeastGrowth`]): the first passing
//! candidate whose predicted tracking is at least [`LEAST_GROWTH_TRACKING`] of the best
//! passing one's. Within that resolution the nominal prediction does not rank the simulated
//! tracking: on the default plant's three channels the simulated tracking falls steadily with
//! R (x sine 21.6× at R = 1, 19.8× at 1.25, 17.4× at 2, 17.0× at 3; the sweep 18.7×, 17.4×,
//! 15.8×, 13.4×) while the prediction is flat (9.16×, 9.40×, 9.21×, 8.23×) and ranks 1.25
//! first. `Vr` weighs 6–20 rad/s, where the candidates differ little, far more than the test
//! signals' 1–6 rad/s, where |e/r| on the model at k = 4.6 kN/m, y = +0.25 m is 0.0037 at
//! R = 1 and 0.0128 at R = 3 (at 2.75 rad/s). The growth protects modes the camera's model
//! cannot see; the encoders see them, and the damping prediction of every candidate still
//! has to pass. Where a larger R beats the least growth on both the tuned `We` scale and the
//! prediction, the least growth is the weaker design: on the plant family the first passing
//! R alone gave springs 4 at 2200 N/m 8.2× / 6.4× (R = 1, `We` 2.80) where R = 1.25 (`We`
//! 4.08, predicted 9.09× against 5.95×) gives 15.4× / 14.6×, and damping 0.07 10.2× / 6.0×
//! against 15.1× / 14.1×. The prediction alone is not the tie-breaker either: on the late and
//! noisy plant it put R = 1.25 (8.34×, `We` 1.36) over R = 1 (7.85×, `We` 2.82), which
//! simulates 5.5× / 6.5× against 13.7× / 12.4×.
//!
//! References
//! ----------
//! Eigenvalue perturbation of a closed loop: K. Zhou, J. C. Doyle, K. Glover, *Robust and
//! Optimal Control* (1996), section 9.5 (first-order pole sensitivity); the residue form:
//! Skogestad & Postlethwaite, *Multivariable Feedback Control*, 2nd ed. (2005), section 4.10.
//!
//! Errors
//! ------
//! [`DampingError`]: a model or controller whose poles cannot be computed, a failed weights
//! fit or design at a candidate.

use crate::lti::discretize::d2c_tustin;
use crate::lti::freq::freqresp;
use crate::lti::poles::{poles, EigenError};
use crate::lti::StateSpace;
use crate::synth::channels::{
    allocate_channels, predicted_tracking, Allocation, AllocationError, ChannelDemand,
};
use crate::synth::weights::{design_weights, BoundData, WeightError, WeightsDesign, WeightsSpec};
use crate::synth::weights::{margin_growth, FitDirective};
use crate::synth::xy::{design_xy, XyError, XyOptions};
use nalgebra::Complex;

/// Poles damped more than this are not resonances the second loop can take damping from.
pub const MAX_MODE_ZETA: f64 = 0.3;

/// Points of the scan for a resonance's peak, over ±15 % of its natural frequency.
const PEAK_SCAN_POINTS: usize = 61;

/// One resonance of one model and what the second loop is predicted to do to it.
#[derive(Debug, Clone, PartialEq)]
pub struct ModePrediction {
    /// The model (its file name).
    pub model: String,
    /// The resonance's peak frequency (rad/s).
    pub frequency_rad_s: f64,
    /// The model's own damping ratio of the pole.
    pub model_zeta: f64,
    /// The damping kept, `ρ = 1 + Re L(jω_p)`.
    pub retention: f64,
    /// The machine's own damping of the mode assumed: `ζ_model (1 − φ)`, φ the
    /// [`DampingSearch::model_damping_excess`].
    pub assumed_zeta: f64,
    /// `ζ_model (1 − φ) + ζ_model (ρ − 1)`: the assumed damping shifted by the second loop.
    pub predicted_zeta: f64,
    /// `min(ζ_req, ζ_model (1 − φ))`.
    pub required_zeta: f64,
}

impl ModePrediction {
    /// `predicted / required` (≥ 1: the requirement holds).
    pub fn ratio(&self) -> f64 {
        self.predicted_zeta / self.required_zeta
    }
}

/// Why a prediction or the search failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DampingError {
    /// A model's poles could not be computed.
    #[error("model {model}: {source}")]
    Poles {
        /// The model.
        model: String,
        /// The eigenvalue failure.
        source: EigenError,
    },
    /// A model with fewer outputs than the controller reads measurements (or not one input).
    #[error("model {model}: {outputs} outputs, and the controller reads {channels} measurements (one input and an output per measurement, the tracked one first, expected)")]
    Shape {
        /// The model.
        model: String,
        /// Its outputs.
        outputs: usize,
        /// The controller's measurements.
        channels: usize,
    },
    /// A model or controller that is not discrete.
    #[error("{what} is continuous: the prediction takes discrete models and controllers")]
    Continuous {
        /// Which system.
        what: String,
    },
    /// The weights could not be fitted at a candidate.
    #[error("robust_margin_relative {candidate}: {source}")]
    Weights {
        /// The candidate.
        candidate: f64,
        /// The weights stage's error.
        source: WeightError,
    },
    /// The design failed at a candidate.
    #[error("robust_margin_relative {candidate}: {source}")]
    Design {
        /// The candidate.
        candidate: f64,
        /// The design's error.
        source: XyError,
    },
}

/// The resonances of `models` (name, discrete first-loop model u → a_m) and what the
/// discrete controller `k = [Cpf, −Cfb]` is predicted to do to them, worst first (smallest
/// `predicted / required`). Frequencies are physical (rad/s): model and controller may have
/// different sample times (a model identified from decimated data).
///
/// # Errors
/// [`DampingError::Poles`], [`DampingError::Continuous`].
pub fn predict_modes(
    models: &[(String, StateSpace)],
    k: &StateSpace,
    required_zeta: f64,
    model_damping_excess: f64,
) -> Result<Vec<ModePrediction>, DampingError> {
    if k.time.dt().is_none() {
        return Err(DampingError::Continuous { what: "the controller".into() });
    }
    let channels = k.ninputs().saturating_sub(1);
    let mut out = Vec::new();
    for (name, g) in models {
        let Some(dt) = g.time.dt() else {
            return Err(DampingError::Continuous { what: format!("model {name}") });
        };
        if g.noutputs() < channels || g.ninputs() != 1 {
            return Err(DampingError::Shape {
                model: name.clone(),
                outputs: g.noutputs(),
                channels,
            });
        }
        let ps = poles(g).map_err(|source| DampingError::Poles { model: name.clone(), source })?;
        let nyquist = std::f64::consts::PI / dt;
        for p in ps.into_iter().filter(|p| p.im > 0.0 && p.norm() > 0.0) {
            let s = p.ln() / dt;
            let (wn, zeta) = (s.norm(), -s.re / s.norm());
            if !(zeta > 0.0 && zeta <= MAX_MODE_ZETA && wn < 0.5 * nyquist) {
                continue;
            }
            let scan: Vec<f64> = (0..PEAK_SCAN_POINTS)
                .map(|i| wn * (0.85 + 0.3 * i as f64 / (PEAK_SCAN_POINTS - 1) as f64))
                .collect();
            let gj = freqresp(g, &scan);
            let i = (0..scan.len()).fold(0, |b, i| {
                if gj[i][(0, 0)].norm() > gj[b][(0, 0)].norm() {
                    i
                } else {
                    b
                }
            });
            // L = Σ_c Cfb_c G_c over the channels the controller reads (one: the camera's).
            let kj = &freqresp(k, &scan[i..=i])[0];
            let loop_gain: Complex<f64> =
                (0..channels).map(|c| -kj[(0, 1 + c)] * gj[i][(c, 0)]).sum();
            let retention = 1.0 + loop_gain.re;
            let assumed = zeta * (1.0 - model_damping_excess);
            out.push(ModePrediction {
                model: name.clone(),
                frequency_rad_s: scan[i],
                model_zeta: zeta,
                retention,
                assumed_zeta: assumed,
                predicted_zeta: assumed + zeta * (retention - 1.0),
                required_zeta: required_zeta.min(assumed),
            });
        }
    }
    out.sort_by(|a, b| a.ratio().total_cmp(&b.ratio()));
    Ok(out)
}

/// The search's demand (the `damping_search` object of a weights spec).
#[derive(Debug, Clone, PartialEq)]
pub struct DampingSearch {
    /// The candidate caps R of `robust_margin_relative`, tried in this order.
    pub robust_margin_relative: Vec<f64>,
    /// ζ_req: the damping each resonance must keep (or its own, if less).
    pub required_damping: f64,
    /// The predicted damping must exceed the requirement by this factor (≥ 1): the
    /// prediction's error on the family (first order, friction-damped models).
    pub margin: f64,
    /// φ in [0, 1): the share of an identified resonance's damping the machine may not have
    /// (module docs, "The machine's damping").
    pub model_damping_excess: f64,
    /// Which passing candidate is kept.
    pub prefer: Preference,
}

/// Which of the candidates that pass the search keeps ([`choose_step`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preference {
    /// The one predicted to track best on the nominal model.
    #[default]
    Tracking,
    /// The first in the list (the smallest growth R, the list ascending) that no other
    /// passing candidate beats on both the tuned `We` scale and the predicted tracking: the
    /// design least cautious beyond what the damping needs (module docs, "Several
    /// measurements").
    LeastGrowth,
}

/// One candidate of the search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchStep {
    /// The candidate R.
    pub robust_margin_relative: f64,
    /// The tuned `We` scale of its design.
    pub we_scale: f64,
    /// Its γ (closed loop of the full-order design at its (1 + margin)·γ_opt).
    pub gamma: f64,
    /// The latency inside the first loop its cover tolerates
    /// (`WeightsSpec::latency_uncertainty_samples`: the spec's, or 0 in the search's second
    /// round).
    pub latency_uncertainty_samples: f64,
    /// Its worst resonance (None: the models have none).
    pub worst: Option<ModePrediction>,
    /// Its predicted tracking improvement on the nominal model over the first loop alone
    /// ([`crate::synth::xy::PredictedTracking::improvement`]).
    pub tracking_improvement: f64,
    /// Whether every resonance meets the requirement with the margin and the design tracks
    /// better than the first loop alone (on the nominal model).
    pub passed: bool,
}

/// The measurement channels of a design with several measurements, as the search designs
/// each candidate with them (`synth::channels`): the weights of every channel follow the
/// candidate's `Wu`, `Vd` and R.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSearch {
    /// The discrete nominal model, an output per channel (the tracked one first).
    pub nominal: StateSpace,
    /// The grid on the design's frequency axis (the bound's, moved by the bilinear map).
    pub omega: Vec<f64>,
    /// Each channel: its column, its cover ΔG_k and its nominal gain |Ĝ_k| on `omega`, its
    /// noise weight `Vn_k` as text (the camera's: None, the axis' own).
    pub channels: Vec<SearchChannel>,
    /// The fit directive of every `Vd_k` (the spec's `Vd`).
    pub vd_fit: FitDirective,
}

/// One channel of a [`ChannelSearch`].
#[derive(Debug, Clone, PartialEq)]
pub struct SearchChannel {
    /// The CSV column.
    pub column: String,
    /// ΔG_k on the design's axis.
    pub cover: Vec<f64>,
    /// |Ĝ_k| on the design's axis.
    pub nominal_gain: Vec<f64>,
    /// `Vn_k` as text (None: the axis' `Vn`, the camera's).
    pub vn: Option<String>,
}

impl ChannelSearch {
    /// The channels' demands for the axis weights `w` of a candidate with the robust margin
    /// `m` grown with each channel's relative cover up to `cap` (`synth::channels`), the
    /// camera's `Vd_k` at least the axis' `Vd`.
    pub fn demands(&self, w: &WeightsDesign, m: f64, cap: f64) -> Vec<ChannelDemand> {
        self.channels
            .iter()
            .enumerate()
            .map(|(k, c)| ChannelDemand {
                column: c.column.clone(),
                cover: c.cover.clone(),
                floor: (k == 0).then(|| w.weights.vd.magnitude(&self.omega)),
                margin: c
                    .cover
                    .iter()
                    .zip(&c.nominal_gain)
                    .map(|(&d, &g)| m * margin_growth(d, g, cap))
                    .collect(),
                vn: c.vn.clone().unwrap_or_else(|| w.weights.vn.text.clone()),
            })
            .collect()
    }

    /// The candidate's design with the channels ([`allocate_channels`]).
    ///
    /// # Errors
    /// The allocation's.
    pub fn design(
        &self,
        w: &WeightsDesign,
        m: f64,
        cap: f64,
        xy: &XyOptions,
    ) -> Result<Allocation, AllocationError> {
        allocate_channels(
            &self.nominal,
            &w.weights,
            &self.omega,
            &self.demands(w, m, cap),
            &self.vd_fit,
            xy,
        )
    }
}

/// The search's result: the weights of the chosen candidate and every step.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchReport {
    /// The weights of the chosen candidate.
    pub weights: WeightsDesign,
    /// Its channels' weights and design, when the search designed with channels.
    pub channels: Option<Allocation>,
    /// The candidates tried, in order.
    pub steps: Vec<SearchStep>,
    /// Index of the chosen step ([`choose_step`]): the best tracking of those that passed,
    /// else of those meeting the requirement without the margin, else by the damping.
    pub chosen: usize,
    /// A latency round left off because its weights or design failed (the latency, the
    /// candidate and the error): the next round, without the latency, was run instead.
    pub latency_failure: Option<(f64, f64, String)>,
    /// Candidates of the round without a latency demand whose weights fit or design failed
    /// (the candidate and the error), left out of `steps`.
    pub failed: Vec<(f64, String)>,
}

/// Fits the weights and designs for each candidate of `search` (see the module
/// documentation) and keeps the one [`choose_step`] picks.
///
/// # Errors
/// [`DampingError`] from the fit, the design or the prediction of a candidate.
#[allow(clippy::too_many_arguments)]
pub fn search_robust_margin(
    spec: &WeightsSpec,
    data: &BoundData,
    nominal: &StateSpace,
    omega: &[f64],
    models: &[(String, StateSpace)],
    search: &DampingSearch,
    xy: &XyOptions,
    channels: Option<&ChannelSearch>,
) -> Result<SearchReport, DampingError> {
    let mut steps = Vec::new();
    let mut designs = Vec::new();
    let mut allocations = Vec::new();
    // The latency demand first; where no candidate meets the damping and tracks better
    // than the first loop with it, the candidates again without it (the module docs).
    let mut latencies = vec![spec.latency_uncertainty_samples];
    if spec.latency_uncertainty_samples > 0.0 {
        latencies.push(0.0);
    }
    let mut latency_failure = None;
    let mut failed: Vec<(f64, DampingError)> = Vec::new();
    'rounds: for &latency in &latencies {
        // The candidates of a round are independent: they are designed side by side, and
        // taken in order below as if one after the other (a latency round stops early; the
        // designs it would not have reached are dropped).
        let outcomes = in_parallel(&search.robust_margin_relative, |&candidate| {
            let s = WeightsSpec {
                robust_margin_relative: candidate,
                latency_uncertainty_samples: latency,
                ..spec.clone()
            };
            design_weights(&s, data)
                .map_err(|source| DampingError::Weights { candidate, source })
                .and_then(|w| candidate_design(w, &s, nominal, omega, xy, channels, candidate))
                .map(|(w, d)| {
                    let modes = predict_modes(
                        models,
                        &d.controller,
                        search.required_damping,
                        search.model_damping_excess,
                    );
                    (w, d, modes)
                })
        });
        for (&candidate, designed) in search.robust_margin_relative.iter().zip(outcomes) {
            // With the latency demand a fit or a design may fail where the cover grows
            // large: that round is left for the one without it, not the stage.
            let (w, d, modes) = match designed {
                Ok(wd) => wd,
                Err(e) if latency > 0.0 => {
                    latency_failure = Some((latency, candidate, e.to_string()));
                    continue 'rounds;
                }
                // Without it, the candidate is left out (and said so): another may design.
                Err(e) => {
                    failed.push((candidate, e));
                    continue;
                }
            };
            let worst = modes?.into_iter().next();
            let tracking_improvement = d.tracking_improvement;
            let passed = worst.as_ref().is_none_or(|m| m.ratio() >= search.margin)
                && tracking_improvement >= 1.0;
            steps.push(SearchStep {
                robust_margin_relative: candidate,
                we_scale: d.we_scale,
                gamma: d.gamma,
                latency_uncertainty_samples: latency,
                worst,
                tracking_improvement,
                passed,
            });
            designs.push(w);
            allocations.push(d.allocation);
            // A larger R only makes the design more cautious: where the tracking already
            // falls short with the latency demand, the round without it is next.
            if latency > 0.0 && tracking_improvement < 1.0 {
                break;
            }
        }
        // Every candidate of the round is tried: neither the damping kept nor the tracking
        // is monotonic in R (the module docs), so the first that passes is not the best.
        if steps.iter().any(|s| s.passed) {
            break;
        }
    }
    if steps.is_empty() {
        // Every candidate failed: the first failure is the stage's.
        return Err(failed.swap_remove(0).1);
    }
    let chosen = choose_step(&steps, search.margin, search.prefer);
    let failed = failed.into_iter().map(|(c, e)| (c, e.to_string())).collect();
    Ok(SearchReport {
        weights: designs.swap_remove(chosen),
        channels: allocations.swap_remove(chosen),
        steps,
        chosen,
        latency_failure,
        failed,
    })
}

/// `f` of every item, in the items' order, on up to as many threads as the machine has
/// cores (each item on one thread: the results do not depend on the number of threads).
fn in_parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(items.len());
    if threads <= 1 {
        return items.iter().map(f).collect();
    }
    let mut out: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let f = &f;
        let workers: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    (t..items.len()).step_by(threads).map(|i| (i, f(&items[i]))).collect::<Vec<_>>()
                })
            })
            .collect();
        for w in workers {
            let done = w.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            for (i, r) in done {
                out[i] = Some(r);
            }
        }
    });
    out.into_iter().map(|r| r.expect("every item has run")).collect()
}

/// What the search needs of one candidate's design.
struct Candidate {
    /// The delivered (discrete) controller.
    controller: StateSpace,
    /// Its tuned `We` scale.
    we_scale: f64,
    /// Its γ.
    gamma: f64,
    /// Its predicted tracking improvement over the first loop alone.
    tracking_improvement: f64,
    /// The channels' weights and design, when designed with channels.
    allocation: Option<Allocation>,
}

/// The design of one candidate: camera-only (`design_xy`), or with the channels
/// ([`ChannelSearch::design`]).
fn candidate_design(
    w: WeightsDesign,
    s: &WeightsSpec,
    nominal: &StateSpace,
    omega: &[f64],
    xy: &XyOptions,
    channels: Option<&ChannelSearch>,
    candidate: f64,
) -> Result<(WeightsDesign, Candidate), DampingError> {
    let design_error = |source| DampingError::Design { candidate, source };
    let c = match channels {
        None => {
            let d = design_xy(nominal, &w.weights, omega, None, xy).map_err(design_error)?;
            Candidate {
                controller: d.controller,
                we_scale: d.weights.we_scale,
                gamma: d.hinf.gamma,
                tracking_improvement: d.predicted_tracking.improvement(),
                allocation: None,
            }
        }
        Some(ch) => {
            let a =
                ch.design(&w, s.robust_margin, s.robust_margin_relative, xy).map_err(
                    |e| match e {
                        AllocationError::Weights(source) => {
                            DampingError::Weights { candidate, source }
                        }
                        AllocationError::Design(source) => design_error(source),
                    },
                )?;
            let g = d2c_tustin(&ch.nominal, None).map_err(|source| {
                design_error(XyError::Bilinear {
                    what: "inverse Tustin map of the nominal model",
                    source,
                })
            })?;
            let mut weights = w.weights.clone();
            weights.we_scale = a.design.we_scale;
            let tracking = predicted_tracking(&g, &a.design.hinf.controller, &weights, &ch.omega);
            Candidate {
                controller: a.design.controller.clone(),
                we_scale: a.design.we_scale,
                gamma: a.design.hinf.gamma,
                tracking_improvement: tracking.improvement(),
                allocation: Some(a),
            }
        }
    };
    Ok((w, c))
}

/// The step the search keeps (module docs): the passing step predicted to track best; none
/// passed: of the last round's steps (the latency dropped, if it was asked for), the best
/// tracking of those whose predicted damping meets the requirement without the margin and that
/// track better than the first loop alone; none: the damping alone decides, as it did before
/// the tracking demand: the first that keeps it with the margin, else the best. `steps` must
/// not be empty.
fn choose_step(steps: &[SearchStep], margin: f64, prefer: Preference) -> usize {
    let ratio = |s: &SearchStep| s.worst.as_ref().map_or(f64::INFINITY, ModePrediction::ratio);
    let last = steps.last().map_or(0.0, |s| s.latency_uncertainty_samples);
    let in_round = |s: &SearchStep| s.latency_uncertainty_samples == last;
    let best_tracking = |keep: &dyn Fn(&SearchStep) -> bool| {
        (0..steps.len()).filter(|&i| keep(&steps[i])).fold(None, |b: Option<usize>, i| match b {
            Some(b) if steps[b].tracking_improvement >= steps[i].tracking_improvement => Some(b),
            _ => Some(i),
        })
    };
    let unmargined =
        |s: &SearchStep| in_round(s) && ratio(s) >= 1.0 && s.tracking_improvement >= 1.0;
    // The least growth among the passing steps that no other passing step beats on both the
    // tuned We scale and the predicted tracking (module docs, "Several measurements").
    let beaten = |s: &SearchStep| {
        steps.iter().any(|o| {
            o.passed && o.we_scale > s.we_scale && o.tracking_improvement > s.tracking_improvement
        })
    };
    let first_passing = match prefer {
        Preference::LeastGrowth => steps.iter().position(|s| s.passed && !beaten(s)),
        Preference::Tracking => None,
    };
    first_passing
        .or_else(|| best_tracking(&|s| s.passed))
        .or_else(|| best_tracking(&unmargined))
        .unwrap_or_else(|| {
            let round: Vec<usize> = (0..steps.len()).filter(|&i| in_round(&steps[i])).collect();
            round.iter().copied().find(|&i| ratio(&steps[i]) >= margin).unwrap_or_else(|| {
                round.iter().copied().fold(round[0], |b, i| {
                    if ratio(&steps[i]) > ratio(&steps[b]) {
                        i
                    } else {
                        b
                    }
                })
            })
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;
    use crate::lti::discretize::c2d_zoh;
    use crate::lti::TimeBase;

    const DT: f64 = 0.01;

    /// A first loop with one resonance: `G(s) = ω² / (s² + 2ζω s + ω²)` at `DT` (ZOH).
    fn resonance(omega: f64, zeta: f64) -> StateSpace {
        c2d_zoh(&continuous_resonance(omega, zeta), DT).unwrap()
    }

    /// `ω² / (s² + 2ζω s + ω²)`, continuous.
    fn continuous_resonance(omega: f64, zeta: f64) -> StateSpace {
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -omega * omega, -2.0 * zeta * omega]);
        let b = Mat::from_row_slice(2, 1, &[0.0, omega * omega]);
        let c = Mat::from_row_slice(1, 2, &[1.0, 0.0]);
        let d = Mat::zeros(1, 1);
        StateSpace::new(a, b, c, d, TimeBase::Continuous).unwrap()
    }

    /// `[Cpf, −Cfb]` with `Cfb = c z^{−delay}` (delay 0 or 1 sample) and Cpf = 0.
    fn controller(c: f64, delay: bool) -> StateSpace {
        let time = TimeBase::Discrete { dt: DT };
        if delay {
            // x⁺ = a_m, u = −c x.
            let a = Mat::zeros(1, 1);
            let b = Mat::from_row_slice(1, 2, &[0.0, 1.0]);
            let cm = Mat::from_row_slice(1, 1, &[-c]);
            StateSpace::new(a, b, cm, Mat::zeros(1, 2), time).unwrap()
        } else {
            let d = Mat::from_row_slice(1, 2, &[0.0, -c]);
            StateSpace::new(Mat::zeros(0, 0), Mat::zeros(0, 2), Mat::zeros(1, 0), d, time).unwrap()
        }
    }

    /// The damping of the closed loop's pole nearest the mode, exactly (G in feedback with
    /// `Cfb`).
    fn exact_zeta(g: &StateSpace, c: f64, delay: bool, omega: f64) -> f64 {
        let n = g.nstates();
        let m = n + usize::from(delay);
        let mut a = Mat::zeros(m, m);
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = g.a[(i, j)];
            }
        }
        if delay {
            // u = −c w, w⁺ = y = C x.
            for i in 0..n {
                a[(i, n)] = -c * g.b[(i, 0)];
                a[(n, i)] = g.c[(0, i)];
            }
        } else {
            for i in 0..n {
                for j in 0..n {
                    a[(i, j)] -= c * g.b[(i, 0)] * g.c[(0, j)];
                }
            }
        }
        let cl = StateSpace::new(
            a,
            Mat::zeros(m, 1),
            Mat::zeros(1, m),
            Mat::zeros(1, 1),
            TimeBase::Discrete { dt: DT },
        )
        .unwrap();
        let p = poles(&cl)
            .unwrap()
            .into_iter()
            .filter(|p| p.im > 0.0)
            .map(|p| p.ln() / DT)
            .min_by(|x, y| (x.norm() - omega).abs().total_cmp(&(y.norm() - omega).abs()))
            .unwrap();
        -p.re / p.norm()
    }

    #[test]
    fn the_first_order_damping_change_matches_the_exact_closed_loop_pole() {
        // ζ = 0.02 at 24 rad/s, the XY-table's torsion mode; loop gains |L| = c·|G_peak|
        // up to 0.25 at the peak (|G_peak| = 1/(2ζ) = 25).
        let (omega, zeta) = (24.0, 0.02);
        let g = resonance(omega, zeta);
        for delay in [false, true] {
            for c in [0.002, 0.005, 0.01] {
                let k = controller(c, delay);
                let m = predict_modes(&[("g".into(), g.clone())], &k, 0.02, 0.0).unwrap();
                assert_eq!(m.len(), 1, "one resonance: {m:?}");
                let exact = exact_zeta(&g, c, delay, omega);
                // First order in the loop gain at the peak, |L| = 25 c: the error is of order
                // ζ |L|² (0.02·0.0625 = 1.3e-3 at c = 0.01), far below the change ζ |L|.
                let l = 25.0 * c;
                assert!(
                    (m[0].predicted_zeta - exact).abs() <= zeta * l * l,
                    "delay {delay}, c {c}: predicted {} against exact {exact}",
                    m[0].predicted_zeta
                );
                // The prediction has the sign of the change: a proportional feedback of
                // position barely moves the damping (L real at the peak's phase −90°), a
                // delayed one takes damping away.
                if delay {
                    assert!(exact < zeta && m[0].retention < 1.0, "{exact} {:?}", m[0]);
                }
            }
        }
    }

    #[test]
    fn with_an_overdamped_model_the_shift_is_added_to_the_machines_own_damping() {
        // The machine: ζ = 0.024 at 24 rad/s; its identified model: ζ = 0.03 (φ = 0.2, the
        // share the family's models add at the torsion mode), the same residue to O(ζ²).
        // The second loop's shift of the damping does not depend on ζ (first order), so
        // ζ_model (1 − φ) + ζ_model (ρ − 1) predicts the machine's closed-loop damping, while
        // ζ_model ρ overstates it by the excess.
        let (omega, machine_zeta, model_zeta) = (24.0, 0.024, 0.03);
        let (machine, model) = (resonance(omega, machine_zeta), resonance(omega, model_zeta));
        let phi = 1.0 - machine_zeta / model_zeta;
        for c in [0.002, 0.005, 0.01] {
            let k = controller(c, true);
            let m = predict_modes(&[("model".into(), model.clone())], &k, 0.02, phi).unwrap();
            let exact = exact_zeta(&machine, c, true, omega);
            // |L| at the machine's peak, c / (2 ζ): the first order's error ζ |L|².
            let l = c / (2.0 * machine_zeta);
            assert!(
                (m[0].predicted_zeta - exact).abs() <= machine_zeta * l * l,
                "c {c}: predicted {} against exact {exact}",
                m[0].predicted_zeta
            );
            // ζ comes back from ln z of the ZOH pole, |z − 1| ≈ ωT = 0.24: its relative
            // rounding is amplified by about 1/(ζ ω T) ≈ 140 (measured 5.1e-14, 230 ε).
            let rel = (m[0].assumed_zeta - machine_zeta).abs() / machine_zeta;
            assert!(rel <= 1000.0 * f64::EPSILON, "{rel:e}");
            // min(ζ_req, 0.024 (1 + O(ε))) is ζ_req itself.
            assert_eq!(m[0].required_zeta, 0.02);
            // Without the excess the model's damping is kept as the machine's: too high by the
            // excess, less the first order's error ζ |L|² at most (measured: 0.0060–0.0061 of
            // an excess of 0.006).
            let plain = predict_modes(&[("model".into(), model.clone())], &k, 0.02, 0.0).unwrap();
            let over = plain[0].predicted_zeta - exact;
            assert!(over >= model_zeta - machine_zeta - machine_zeta * l * l, "{over}");
        }
    }

    /// A step of candidate `r` with the worst ratio `ratio` (required 0.02), the tracking
    /// improvement `t`, in the round of latency `lat`, passed as the search decides.
    fn step(r: f64, ratio: f64, t: f64, lat: f64) -> SearchStep {
        SearchStep {
            robust_margin_relative: r,
            we_scale: 1.0,
            gamma: 1.0,
            latency_uncertainty_samples: lat,
            worst: Some(ModePrediction {
                model: "m".into(),
                frequency_rad_s: 24.0,
                model_zeta: 0.02,
                retention: ratio,
                assumed_zeta: 0.02,
                predicted_zeta: 0.02 * ratio,
                required_zeta: 0.02,
            }),
            tracking_improvement: t,
            passed: ratio >= 1.1 && t >= 1.0,
        }
    }

    #[test]
    fn the_search_keeps_the_best_tracking_step_of_the_best_tier() {
        // Passing steps: the best tracking of them, wherever it is in the list.
        let s = [step(1.0, 0.9, 12.0, 0.0), step(1.25, 1.2, 5.0, 0.0), step(1.5, 1.15, 11.0, 0.0)];
        assert_eq!(choose_step(&s, 1.1, Preference::Tracking), 2);
        // None passes: the best tracking of those meeting the requirement without the margin
        // (1.0 ≤ ratio < 1.1) that beat the first loop; not the best damping (index 1).
        let s =
            [step(1.0, 0.97, 10.0, 0.0), step(1.1, 1.05, 7.0, 0.0), step(1.75, 1.005, 8.4, 0.0)];
        assert_eq!(choose_step(&s, 1.1, Preference::Tracking), 2);
        // ... only in the last round: the latency round's 1.05 is not taken.
        let s = [step(1.0, 1.05, 9.0, 1.0), step(1.0, 0.9, 9.0, 0.0), step(2.0, 0.95, 3.0, 0.0)];
        assert_eq!(choose_step(&s, 1.1, Preference::Tracking), 2);
        // Damping with the margin but tracking worse than the first loop: the first of those.
        let s = [step(1.0, 0.9, 2.0, 0.0), step(2.0, 1.2, 0.8, 0.0), step(3.0, 1.3, 0.7, 0.0)];
        assert_eq!(choose_step(&s, 1.1, Preference::Tracking), 1);
        // Nothing meets the requirement: the best damping.
        let s = [step(1.0, 0.6, 11.0, 0.0), step(2.0, 0.98, 4.0, 0.0), step(3.0, 0.9, 5.0, 0.0)];
        assert_eq!(choose_step(&s, 1.1, Preference::Tracking), 1);
        // The least growth: the first passing step that no passing step beats on both the We
        // scale and the tracking (the steps of three plants of the family, rounded); where
        // none passes, the tiers as with the tracking preference.
        let we = |mut s: SearchStep, we: f64| {
            s.we_scale = we;
            s
        };
        let default = [
            we(step(1.0, 1.2, 9.16, 0.0), 6.45),
            we(step(1.25, 1.2, 9.4, 0.0), 5.75),
            we(step(2.0, 1.3, 9.21, 0.0), 5.83),
            we(step(3.0, 1.3, 8.23, 0.0), 6.40),
        ];
        assert_eq!(choose_step(&default, 1.1, Preference::LeastGrowth), 0);
        assert_eq!(choose_step(&default, 1.1, Preference::Tracking), 1);
        let springs = [
            we(step(1.0, 1.2, 5.95, 0.0), 2.80),
            we(step(1.25, 1.2, 9.09, 0.0), 4.08),
            we(step(1.5, 1.2, 8.68, 0.0), 4.59),
            we(step(3.0, 1.2, 7.18, 0.0), 5.10),
        ];
        assert_eq!(choose_step(&springs, 1.1, Preference::LeastGrowth), 1);
        let late = [
            we(step(1.0, 1.2, 7.85, 0.0), 2.82),
            we(step(1.25, 1.2, 8.34, 0.0), 1.36),
            we(step(1.5, 1.2, 9.14, 0.0), 2.49),
            we(step(3.0, 1.2, 6.69, 0.0), 2.90),
        ];
        assert_eq!(choose_step(&late, 1.1, Preference::LeastGrowth), 0);
        assert_eq!(choose_step(&late, 1.1, Preference::Tracking), 2);
        // A step that does not pass neither is kept nor beats the others.
        let s = [
            we(step(1.0, 0.9, 12.0, 0.0), 9.0),
            we(step(1.25, 1.2, 5.0, 0.0), 2.0),
            we(step(1.5, 1.15, 11.0, 0.0), 3.0),
        ];
        assert_eq!(choose_step(&s, 1.1, Preference::LeastGrowth), 2);
        let s =
            [step(1.0, 0.97, 10.0, 0.0), step(1.1, 1.05, 7.0, 0.0), step(1.75, 1.005, 8.4, 0.0)];
        assert_eq!(choose_step(&s, 1.1, Preference::LeastGrowth), 2);
    }

    #[test]
    fn the_parallel_map_keeps_the_items_order() {
        let items: Vec<u64> = (0..37).collect();
        let f = |&i: &u64| (0..=i).map(|k| k * k).sum::<u64>();
        assert_eq!(in_parallel(&items, f), items.iter().map(f).collect::<Vec<_>>());
        assert!(in_parallel(&[] as &[u64], f).is_empty());
    }

    #[test]
    fn with_several_measurements_the_loop_gain_sums_over_the_channels() {
        // One resonance seen by two outputs, y₂ = 2 y₁; a controller whose state reads
        // (y₁ + 2 y₂)/3 = 5/3 y₁ shifts the damping 5/3 times as much as the one reading y₁.
        let (omega, zeta) = (24.0, 0.02);
        let g1 = resonance(omega, zeta);
        let mut c = crate::linalg::Mat::zeros(2, g1.nstates());
        c.row_mut(0).copy_from(&g1.c.row(0));
        c.row_mut(1).copy_from(&(g1.c.row(0) * 2.0));
        let g2 = StateSpace::new(g1.a.clone(), g1.b.clone(), c, Mat::zeros(2, 1), g1.time).unwrap();
        let time = TimeBase::Discrete { dt: DT };
        for cval in [0.002, 0.01] {
            let single = controller(cval, true);
            let b = Mat::from_row_slice(1, 3, &[0.0, 1.0 / 3.0, 2.0 / 3.0]);
            let both =
                StateSpace::new(Mat::zeros(1, 1), b, single.c.clone(), Mat::zeros(1, 3), time)
                    .unwrap();
            let m1 = predict_modes(&[("g".into(), g1.clone())], &single, 0.02, 0.0).unwrap();
            let m2 = predict_modes(&[("g".into(), g2.clone())], &both, 0.02, 0.0).unwrap();
            let shift = |m: &[ModePrediction]| m[0].retention - 1.0;
            assert!(
                (shift(&m2) - 5.0 / 3.0 * shift(&m1)).abs() <= 1e-12 * shift(&m1).abs().max(1.0),
                "{} vs {}",
                shift(&m2),
                shift(&m1)
            );
        }
        // A controller reading more measurements than the model has outputs is refused.
        let b = Mat::from_row_slice(1, 3, &[0.0, 1.0, 1.0]);
        let k = StateSpace::new(
            Mat::zeros(1, 1),
            b,
            Mat::from_row_slice(1, 1, &[-0.01]),
            Mat::zeros(1, 3),
            time,
        )
        .unwrap();
        let e = predict_modes(&[("g".into(), g1)], &k, 0.02, 0.0).unwrap_err();
        assert!(matches!(e, DampingError::Shape { outputs: 1, channels: 2, .. }), "{e}");
    }

    #[test]
    fn a_candidate_that_fails_is_left_out_and_the_others_are_designed() {
        // The synthetic x bound of the weights tests (a 25 rad/s torsion peak) and a nominal
        // first loop with that mode, at the bound's 0.02 s. The cap 0.5 is refused by the
        // weights fit (the spec's validation would refuse it before; here it stands for a
        // candidate whose fit or design fails): it is left out and said so, 1 is designed.
        let bound = crate::synth::weights::tests::synthetic_bound();
        let spec = crate::synth::weights::tests::synthetic_spec();
        let nominal = c2d_zoh(&continuous_resonance(25.0, 0.05), 0.02).unwrap();
        let data = bound.on_bilinear_axis(0.02);
        let search = DampingSearch {
            robust_margin_relative: vec![0.5, 1.0],
            required_damping: 0.02,
            margin: 1.1,
            model_damping_excess: 0.0,
            prefer: Preference::Tracking,
        };
        let xy = XyOptions { tune_we: true, ..Default::default() };
        let models = [("m".to_string(), nominal.clone())];
        let r = search_robust_margin(
            &spec,
            &data,
            &nominal,
            &data.omega_rad_s,
            &models,
            &search,
            &xy,
            None,
        )
        .unwrap();
        assert_eq!(r.steps.len(), 1, "{:?}", r.failed);
        assert_eq!(r.steps[0].robust_margin_relative, 1.0);
        assert_eq!(r.chosen, 0);
        assert_eq!(r.failed.len(), 1);
        assert_eq!(r.failed[0].0, 0.5);
        assert!(r.failed[0].1.contains("robust_margin_relative"), "{}", r.failed[0].1);
        // Every candidate failing: the first failure is the stage's.
        let none = DampingSearch { robust_margin_relative: vec![0.5, 0.25], ..search };
        let e = search_robust_margin(
            &spec,
            &data,
            &nominal,
            &data.omega_rad_s,
            &models,
            &none,
            &xy,
            None,
        )
        .unwrap_err();
        assert!(matches!(e, DampingError::Weights { candidate, .. } if candidate == 0.5), "{e}");
    }

    #[test]
    fn modes_are_sorted_worst_first_and_well_damped_poles_are_left_out() {
        let lightly = resonance(24.0, 0.02);
        let damped = resonance(24.0, 0.5);
        let k = controller(0.01, true);
        let m = predict_modes(
            &[("damped".into(), damped), ("lightly".into(), lightly.clone())],
            &k,
            0.02,
            0.0,
        )
        .unwrap();
        assert_eq!(m.len(), 1, "ζ = 0.5 is above MAX_MODE_ZETA: {m:?}");
        assert_eq!(m[0].model, "lightly");
        // min(ζ_req, ζ_model): the model's own 0.02 up to the ZOH map's rounding.
        assert!((m[0].required_zeta - 0.02).abs() < 1e-12, "{:?}", m[0]);
        // A continuous model is refused.
        let other = StateSpace { time: TimeBase::Continuous, ..lightly };
        assert!(matches!(
            predict_modes(&[("other".into(), other)], &k, 0.02, 0.0),
            Err(DampingError::Continuous { .. })
        ));
    }
}
