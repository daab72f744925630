//! Identification for robust control (thesis chapter 3 and section 5.1.1, after Zhu 1990):
//! a high-order ARX model, its minimum-variance output-error reduction, the disturbance and
//! input spectra, Zhu's 3σ bound and the bias, the actuator model, validation figures, and
//! (in [`bound`]) the nominal model and the cover over many experiments.
//!
//! [`identify`] runs the whole `identify` stage on one experiment:
//! 1. detrend (none / mean / linear) u, y and the actuator output;
//! 2. anti-alias filter (8th-order Butterworth at 0.8 × the new Nyquist frequency, zero phase)
//!    and decimate ([`decimate`]);
//! 3. ARX(na, nb, nk) by QR least squares with λ̂, covariance, FPE, AIC ([`arx`]), with the
//!    actuator's excess force as a second, measured input when given
//!    ([`IoData::actuator_excess`]); when the applied force is given
//!    ([`IoData::saturation_force`]) and saturated ([`saturation_mask`]), over the
//!    regression rows whose window is free of saturation only ([`linear_rows`]: the
//!    standard treatment of a saturated experiment), N = the rows kept; the same rows for
//!    the actuator model of step 6. Fewer than 4 rows per parameter left: an error; rows
//!    left that do not excite the model: all rows, with a warning;
//! 4. the low-order model by output-error fit of `B̂n u` to `Ân u` ([`oe`]);
//! 5. on a log grid from `omega_min` to the Nyquist frequency: Ĝn, Ĝl, Φv = λ̂/|Ân|², Φu
//!    (Welch), the 3σ bound Δn = 3 √(∇Ĝnᴴ P ∇Ĝn) from the ARX covariance P (and, for
//!    reference, Zhu's asymptotic 3√(n/N Φv/Φu)), the bias |Ĝn − Ĝl| ([`spectra`]);
//! 6. the actuator model TF_u (ARX from u to the PD force, nk = 0 by default: the PD acts on
//!    the current reference sample);
//! 7. validation ([`validation`]) on the estimation data and, if given, the validation data
//!    (prepared by the same steps 1–2), each simulation from the initial state that fits
//!    its record best.
//!
//! The output-error reduction (step 4) and the validation simulations (step 7) use the whole
//! record even after a saturation: they simulate the models (B̂n/Ân driven by u, the
//! low-order model against y), so they need the input's whole history, not equations that
//! hold row by row; a saturated estimation run's simulation error then includes the
//! nonlinearity the linear model rightly does not describe (and the ARX residuals of the
//! correlation tests are zero at the rows left out).

pub mod arx;
pub mod bound;
pub mod decimate;
pub mod friction;
pub mod multi;
pub mod oe;
pub mod oe_common;
pub mod reversal;
pub mod spectra;
pub mod validation;

pub mod checks;
pub mod error;
pub mod pipeline;
pub mod warning;

pub use checks::*;
pub use error::IdentError;
pub use pipeline::{identify, select_order, OrderCandidate, OrderSelection};
pub use pipeline::{AUTO_COVERAGE, AUTO_FIT_POINTS, POOR_FIT_POINTS, RESIDUAL_FAIL_FRACTION};
pub use spectra::log_grid;
pub use warning::{IdentWarning, OptionNames};

use crate::lti::StateSpace;
use arx::{ArxModel, ArxOrders};
use decimate::Detrend;
use nalgebra::Complex;
use oe::OeModel;
use validation::{CorrelationTest, SimError};

/// One experiment's signals at the original sample rate.
#[derive(Debug, Clone, PartialEq)]
pub struct IoData {
    /// Sample time in seconds.
    pub dt: f64,
    /// Input samples (the first loop's reference).
    pub u: Vec<f64>,
    /// Output samples (the measured position).
    pub y: Vec<f64>,
    /// The PD force, for the actuator model TF_u, if recorded.
    pub actuator: Option<Vec<f64>>,
    /// The force the actuator applied beyond the PD force, `d = F − F_pd` (saturation at the
    /// force limit, friction compensation), when it is to be a second, measured input of the
    /// ARX model (`A y = B u + C d`, [`arx::arx_fit_with`]): Ĝn = B̂/Â is then the transfer
    /// u → y of the linear loop even where the actuator saturated, instead of a linear fit
    /// to data that a saturation made nonlinear. None: the single-input ARX u → y.
    pub actuator_excess: Option<Vec<f64>>,
    /// The force the actuator applied (e.g. column `F_x`), to find the samples where it
    /// saturated ([`saturation_mask`]) and leave the regression rows whose window contains
    /// one out of the ARX fits ([`linear_rows`]). None: every row is used.
    pub saturation_force: Option<Vec<f64>>,
    /// Input column name (for messages).
    pub input_name: String,
    /// Output column name (for messages).
    pub output_name: String,
}

/// The choices of the identify stage (defaults: the thesis').
#[derive(Debug, Clone, PartialEq)]
pub struct IdentOptions {
    /// ARX orders of the high-order model (25, 25, 1).
    pub orders: ArxOrders,
    /// Order of the low-order model (4); with `auto_order`, the largest order tried.
    pub order: usize,
    /// Choose the low order from the data ([`select_order`]) among 1 … `order`.
    pub auto_order: bool,
    /// Decimation factor (2); 1 = no filter, no decimation.
    pub decimate: usize,
    /// Detrending (mean).
    pub detrend: Detrend,
    /// Input delay of the actuator model u → F_pd (0).
    pub actuator_nk: usize,
    /// Lowest grid frequency in rad/s (0.1).
    pub omega_min: f64,
    /// Grid points per decade (50).
    pub points_per_decade: usize,
    /// Leave out the regression rows near velocity reversals of the output (a measured
    /// position), with the velocity threshold v_min (output units per second), and fit an
    /// intercept per segment between them ([`reversal`]); None: every row (the thesis).
    pub exclude_reversals: Option<f64>,
    /// With a validation record: fit the high-order ARX model to it as well and add the two
    /// estimates' distance `|Ĝn − Ĝn,val|` to the bias parts of the bound
    /// ([`FrequencyData::realisation_spread`]).
    pub realisation_spread: bool,
}

/// Raw samples by which the reversal mask is widened on each side: the camera's frame
/// latency (1) and the velocity estimate's half-width ([`reversal::VELOCITY_HALF_WIDTH`]).
pub const REVERSAL_WIDEN: usize = 1 + reversal::VELOCITY_HALF_WIDTH;

impl Default for IdentOptions {
    fn default() -> Self {
        IdentOptions {
            orders: ArxOrders { na: 25, nb: 25, nk: 1 },
            order: 4,
            auto_order: false,
            decimate: 2,
            detrend: Detrend::Mean,
            actuator_nk: 0,
            omega_min: 0.1,
            points_per_decade: 50,
            exclude_reversals: None,
            realisation_spread: false,
        }
    }
}

/// Responses, spectra and bounds on the frequency grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyData {
    /// Grid in rad/s (log spaced, last point the Nyquist frequency).
    pub omega_rad_s: Vec<f64>,
    /// High-order model Ĝn.
    pub g_high: Vec<Complex<f64>>,
    /// Low-order model Ĝl.
    pub g_low: Vec<Complex<f64>>,
    /// Actuator model TF_u, if identified.
    pub tf_u: Option<Vec<Complex<f64>>>,
    /// Disturbance spectrum Φv = λ̂/|Ân|².
    pub phi_v: Vec<f64>,
    /// Input spectrum Φu (Welch, floored at ε max Φu).
    pub phi_u: Vec<f64>,
    /// The 3σ bound Δn of the high-order model, from its parameter covariance
    /// ([`spectra::covariance_bound`]); the one the bias is added to and `bound` uses.
    pub delta_n: Vec<f64>,
    /// Zhu's asymptotic expression 3 √(n/N Φv/Φu) of the same bound, for reference.
    pub delta_n_asymptotic: Vec<f64>,
    /// The bias |Ĝn − Ĝl|.
    pub bias: Vec<f64>,
    /// With [`IdentOptions::realisation_spread`]: `|Ĝn − Ĝn,val|`, the high-order model of
    /// the estimation record against that of the validation record, a second realisation of
    /// the experiment (the best-linear-approximation view of Pintelon and Schoukens: what two
    /// realisations disagree on is noise and nonlinear distortion, friction's included, that
    /// the 3σ bound of one record does not see). `bound` adds it to the bias.
    pub realisation_spread: Option<Vec<f64>>,
}

/// The validation figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// Low-order model, simulation on the estimation data.
    pub estimation: SimError,
    /// High-order model, simulation on the estimation data (None when its simulation
    /// overflows: an ARX model with poles outside the unit circle).
    pub estimation_high: Option<SimError>,
    /// Low-order model, simulation on the validation data.
    pub validation: Option<SimError>,
    /// High-order model, simulation on the validation data.
    pub validation_high: Option<SimError>,
    /// Whiteness of the ARX residuals (estimation data).
    pub whiteness: CorrelationTest,
    /// Input vs ARX residuals (estimation data).
    pub independence: CorrelationTest,
    /// Input vs the low-order model's simulation error (estimation data).
    pub independence_low: CorrelationTest,
    /// Whiteness of the ARX prediction errors on the validation data.
    pub validation_whiteness: Option<CorrelationTest>,
    /// Input vs ARX prediction errors on the validation data.
    pub validation_independence: Option<CorrelationTest>,
}

/// Everything `identify` computes for one experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Identified {
    /// Sample time after decimation, s.
    pub dt: f64,
    /// Samples after decimation.
    pub n_samples: usize,
    /// Saturation found in the applied force and the ARX rows left out for it (None: no
    /// force given, or it did not saturate).
    pub saturation: Option<SaturationReport>,
    /// The reversals left out of the ARX fit (None: not asked for).
    pub reversals: Option<ReversalReport>,
    /// How the low order was chosen (`--order auto`), None for a fixed order.
    pub order_selection: Option<OrderSelection>,
    /// The high-order ARX model.
    pub arx: ArxModel,
    /// Its largest |pole| (≥ 1: unstable, with a warning).
    pub arx_max_pole_modulus: f64,
    /// The low-order output-error model.
    pub low: OeModel,
    /// Its state-space realization (observable canonical form, discrete).
    pub low_sys: StateSpace,
    /// The actuator model TF_u (u → F_pd), if the force was recorded.
    pub actuator: Option<ArxModel>,
    /// Responses, spectra, bounds.
    pub freq: FrequencyData,
    /// Validation figures.
    pub validation: Validation,
    /// Warnings for the artifact.
    pub warnings: Vec<IdentWarning>,
}

#[cfg(test)]
mod tests;
