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
pub mod oe;
pub mod reversal;
pub mod spectra;
pub mod validation;

use crate::error::{Error, InputError};
use crate::linalg::lstsq::LstsqError;
use crate::lti::StateSpace;
use arx::{arx_fit_rows, ArxModel, ArxOrders};
use decimate::Detrend;
use nalgebra::Complex;
use oe::OeModel;
use validation::{CorrelationTest, SimError};

/// Why identification cannot proceed on these data or options.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentError {
    /// Fewer samples than the model needs.
    #[error("{samples} samples (after decimation) are too few for {what}: at least {needed} are needed (twice the parameter count after the first regression row); record longer or lower the orders")]
    TooFewSamples {
        /// Samples available.
        samples: usize,
        /// Samples needed.
        needed: usize,
        /// Which model.
        what: String,
    },
    /// An order or option out of range.
    #[error("{what} = {value}: expected {expected}")]
    BadOrder {
        /// Which option.
        what: &'static str,
        /// The value given.
        value: usize,
        /// What is accepted.
        expected: String,
    },
    /// A signal is constant and excites nothing.
    #[error("the signal is constant ({value}): it does not excite the system, so no model can be identified from it")]
    ConstantSignal {
        /// The column.
        column: String,
        /// Its value.
        value: f64,
    },
    /// The regressor is (nearly) singular: the input is not persistently exciting.
    #[error("the data are not informative enough for the model: the input is not persistently exciting of order {order} (condition number {cond:.3e} of its covariance or of the regressor); use a richer input (more frequencies) or lower --na/--nb")]
    NotExciting {
        /// The input column.
        column: String,
        /// The order the input must excite (nb).
        order: usize,
        /// Condition number of the regressor.
        cond: f64,
    },
    /// The input excites fewer directions than the model has B coefficients.
    #[error("the input is not exciting enough for nb = {order}: it is not persistently exciting of order {order}. The smallest eigenvalue of its {order} × {order} lag covariance (after detrending and decimation, {edge} samples at each end left out for the anti-alias filter's edge transients) is {ratio:.2e} of the largest, below {min:.0e}: the input carries power in fewer than {order} directions (e.g. fewer than {order}/2 sinusoids, or a band-limited input whose power lies in a band well below the Nyquist frequency). Use a richer input (more frequencies), lower --nb and --na, or, for a band-limited input, decimate more (--decimate) so that its band fills more of the Nyquist range")]
    InputNotExciting {
        /// The input column.
        column: String,
        /// The order the input must excite (nb).
        order: usize,
        /// λ_min/λ_max of the lag covariance.
        ratio: f64,
        /// Samples left out at each end.
        edge: usize,
        /// The smallest ratio accepted.
        min: f64,
    },
    /// Too few regression rows are free of actuator saturation.
    #[error("the actuator saturated at ±{limit} in {saturated} samples, and only {kept} of {rows} regression rows of the ARX model (na = {na}, nb = {nb}) have a window free of saturation (the window widened by {margin} samples on each side for the anti-alias filter): at least {needed} (4 per parameter) are needed. Lower the excitation to stay within the force limit, record longer, or lower --na/--nb (--saturation-column none fits all rows regardless)")]
    TooFewLinearRows {
        /// Saturated samples (raw).
        saturated: usize,
        /// The force at the limit.
        limit: f64,
        /// Rows kept.
        kept: usize,
        /// Rows before exclusion.
        rows: usize,
        /// Rows needed.
        needed: usize,
        /// ARX na.
        na: usize,
        /// ARX nb.
        nb: usize,
        /// Raw samples of widening on each side.
        margin: usize,
    },
    /// Too few regression rows are left between the velocity reversals.
    #[error("the output reverses its velocity {reversals} times (or moves slower than {v_min} per second), and only {kept} of {rows} ARX regression rows lie in legs of one direction: at least {needed} (4 per parameter, one intercept per leg) are needed. Use an identification signal with longer legs of one direction (a velocity offset larger than the excitation's), record longer, or lower --exclude-reversals")]
    TooFewLegRows {
        /// Sign changes of the velocity.
        reversals: usize,
        /// The threshold.
        v_min: f64,
        /// Rows kept.
        kept: usize,
        /// Rows in all.
        rows: usize,
        /// Rows needed.
        needed: usize,
    },
    /// Validation data at another sample time.
    #[error("sample time {found} s differs from the estimation data's {expected} s")]
    SampleTime {
        /// The estimation data's sample time.
        expected: f64,
        /// This data's sample time.
        found: f64,
    },
    /// The frequency grid is empty.
    #[error("the lowest grid frequency {omega_min} rad/s must be positive and below the Nyquist frequency {nyquist} rad/s")]
    BadGrid {
        /// Lowest frequency asked for.
        omega_min: f64,
        /// π/T after decimation.
        nyquist: f64,
    },
    /// A least-squares failure that is not a data problem.
    #[error(transparent)]
    Lstsq(#[from] LstsqError),
}

impl IdentError {
    /// Names the column a signal error is about.
    pub fn with_column(self, name: &str) -> Self {
        match self {
            IdentError::ConstantSignal { value, .. } => {
                IdentError::ConstantSignal { column: name.to_string(), value }
            }
            IdentError::NotExciting { order, cond, .. } => {
                IdentError::NotExciting { column: name.to_string(), order, cond }
            }
            IdentError::InputNotExciting { order, ratio, edge, min, .. } => {
                IdentError::InputNotExciting { column: name.to_string(), order, ratio, edge, min }
            }
            other => other,
        }
    }
}

impl From<IdentError> for Error {
    fn from(e: IdentError) -> Self {
        match &e {
            IdentError::Lstsq(_) => Error::Numerical(e.to_string()),
            IdentError::ConstantSignal { column, .. }
            | IdentError::NotExciting { column, .. }
            | IdentError::InputNotExciting { column, .. } => {
                let mut ie = InputError::new(e.to_string());
                if !column.is_empty() {
                    ie = ie.field(format!("column {column}"));
                }
                Error::Input(ie)
            }
            IdentError::BadOrder { what, .. } => {
                Error::Input(InputError::new(e.to_string()).field(format!("--{what}")))
            }
            IdentError::SampleTime { .. } => {
                Error::Input(InputError::new(e.to_string()).field("column t"))
            }
            IdentError::BadGrid { nyquist, .. } => Error::Input(
                InputError::new(e.to_string()).field("--omega-min").hint(format!(
                    "the sample time after decimation is {:.4e} s: if column t is not in seconds (milliseconds would make it 1000 times too long), convert it; else lower --omega-min or --decimate",
                    std::f64::consts::PI / nyquist
                )),
            ),
            _ => Error::Input(InputError::new(e.to_string())),
        }
    }
}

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
    pub warnings: Vec<String>,
}

/// Checks one data set against the options: enough samples for the orders after decimation,
/// a non-constant input and output.
pub fn check_data(data: &IoData, opts: &IdentOptions) -> Result<(), IdentError> {
    check_options(opts)?;
    // The grid up to the Nyquist frequency after decimation (also refuses a sample time so
    // long that --omega-min is above it, before the anti-alias filter is designed for it).
    log_grid(opts.omega_min, data.dt * opts.decimate as f64, opts.points_per_decade)?;
    let n_dec = data.u.len().div_ceil(opts.decimate);
    if n_dec < opts.orders.min_samples() {
        return Err(IdentError::TooFewSamples {
            samples: n_dec,
            needed: opts.orders.min_samples(),
            what: format!(
                "an ARX model with na = {}, nb = {}, nk = {} (decimation by {})",
                opts.orders.na, opts.orders.nb, opts.orders.nk, opts.decimate
            ),
        });
    }
    for (name, x) in [(&data.input_name, &data.u), (&data.output_name, &data.y)] {
        let max = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let min = x.iter().copied().fold(f64::INFINITY, f64::min);
        let maxv = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if maxv - min <= 1e-12 * max || maxv == min {
            return Err(IdentError::ConstantSignal { column: name.clone(), value: x[0] });
        }
    }
    Ok(())
}

fn check_options(opts: &IdentOptions) -> Result<(), IdentError> {
    let o = opts.orders;
    if o.na == 0 {
        return Err(IdentError::BadOrder { what: "na", value: 0, expected: "≥ 1".into() });
    }
    if o.nb == 0 {
        return Err(IdentError::BadOrder { what: "nb", value: 0, expected: "≥ 1".into() });
    }
    if opts.decimate == 0 {
        return Err(IdentError::BadOrder { what: "decimate", value: 0, expected: "≥ 1".into() });
    }
    if opts.order == 0 || opts.order > o.na {
        return Err(IdentError::BadOrder {
            what: "order",
            value: opts.order,
            expected: format!("1 … na = {} (the low order must not exceed the ARX order)", o.na),
        });
    }
    if opts.points_per_decade == 0 || opts.points_per_decade > 10_000 {
        return Err(IdentError::BadOrder {
            what: "points-per-decade",
            value: opts.points_per_decade,
            expected: "1 … 10000".into(),
        });
    }
    Ok(())
}

/// Smallest ratio λ_min/λ_max of the input's nb × nb lag covariance accepted as persistently
/// exciting of order nb. A direction of the lag space with 1e-12 of the strongest one's power
/// has 1e-6 of its amplitude: below what any real converter resolves (20 bits ≈ 1e-6 of the
/// range), so it is not input that was applied but rounding. A sum of fewer than nb/2 sines
/// gives ratios at the eigenvalues' rounding level (a few ε, once the filter's edges are left
/// out); the
/// identification signals of the campaigns (integrated random blocks and a sweep, steeply
/// low-pass) give 1.1e-8 (x) and 3.9e-10 (y) at nb = 25 after decimation by 2, the same for
/// every experiment and for the reversed runs (`simulate --campaign
/// examples/campaigns/ident-{x,y}.json`).
pub const MIN_EXCITATION_RATIO: f64 = 1e-12;

/// Checks that `u` (detrended and decimated) is persistently exciting of order `nb` (Ljung
/// 1999, definition 13.1 and theorem 13.1: what the B polynomial of an ARX model needs in open
/// loop): the nb × nb lag covariance `R = (1/M) Σ_t φ(t) φ(t)ᵀ`, `φ(t) = [u(t) … u(t−nb+1)]`,
/// must be positive definite, to the relative tolerance [`MIN_EXCITATION_RATIO`] on its
/// eigenvalues. Returns λ_min/λ_max.
///
/// Method: the sum runs over the interior `t = edge + nb − 1 … N − 1 − edge`, `edge` =
/// [`decimate::edge_samples`] (the anti-alias filter's edge transients; reduced if the record
/// is short so that at least 2 nb rows remain). Unlike the biased Toeplitz estimate
/// `[r̂(i−j)]`, whose triangular lag window spreads a line over neighbouring frequencies and so
/// makes a single sine look exciting of any order (ratio O(1/N²)), every lag vector of a sum
/// of m sines lies in a 2m-dimensional space, so R has rank 2m exactly, up to rounding.
/// Cost N nb²/2 multiply-adds for R, O(nb³) for its eigenvalues.
pub fn check_excitation(u: &[f64], nb: usize, edge: usize) -> Result<f64, IdentError> {
    let n = u.len();
    let rows_max = (n + 1).saturating_sub(nb);
    let edge = edge.min(rows_max.saturating_sub(2 * nb) / 2);
    let (first, last) = (edge + nb - 1, n.saturating_sub(edge));
    let mut r = crate::linalg::Mat::zeros(nb, nb);
    if last > first {
        // R_ij = Σ_t u(t−i) u(t−j): the lag-k sums over the row range, by rows i ≤ j.
        for i in 0..nb {
            for j in i..nb {
                let v: f64 = (first..last).map(|t| u[t - i] * u[t - j]).sum();
                r[(i, j)] = v;
                r[(j, i)] = v;
            }
        }
    }
    let ev = r.symmetric_eigenvalues();
    let max = ev.max();
    let ratio = if max > 0.0 { ev.min().max(0.0) / max } else { 0.0 };
    if ratio.is_nan() || ratio < MIN_EXCITATION_RATIO {
        return Err(IdentError::InputNotExciting {
            column: String::new(),
            order: nb,
            ratio,
            edge,
            min: MIN_EXCITATION_RATIO,
        });
    }
    Ok(ratio)
}

/// How many samples of `f` sit at its extreme value ±max|f| (to 1e-12 relative), and that
/// value. A force clipped at an actuator limit stays exactly at the limit for as many samples
/// as it is clipped; an unclipped continuous signal attains its largest modulus once (twice by
/// coincidence, at +max and −max), so three or more samples there mean saturation
/// ([`MIN_SATURATED_SAMPLES`]). Saturation is a nonlinearity the linear model and its bound
/// do not describe: identify leaves the regression rows that see it out ([`linear_rows`]).
pub fn saturated_samples(f: &[f64]) -> (usize, f64) {
    let max = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 || !max.is_finite() {
        return (0, max);
    }
    (f.iter().filter(|v| v.abs() >= max * (1.0 - 1e-12)).count(), max)
}

/// Samples at the extreme from which [`saturated_samples`] is taken to show saturation.
pub const MIN_SATURATED_SAMPLES: usize = 3;

/// The samples of the applied force `f` at which the actuator saturated, as a mask, with the
/// force at the limit; None when fewer than [`MIN_SATURATED_SAMPLES`] samples sit at the
/// extreme ±max|f| (to 1e-12 relative, [`saturated_samples`]): an unsaturated run is left
/// untouched. The test needs no knowledge of the limit: a clipped force is *exactly* at the
/// limit (the controller's `clamp`), an unclipped one reaches its extreme once.
pub fn saturation_mask(f: &[f64]) -> Option<(Vec<bool>, f64)> {
    let (k, max) = saturated_samples(f);
    (k >= MIN_SATURATED_SAMPLES)
        .then(|| (f.iter().map(|v| v.abs() >= max * (1.0 - 1e-12)).collect(), max))
}

/// Relative size below which a clip's leak through the anti-alias filter into a regression
/// row is neglected: 1e-6, below the resolution of the data (a 20-bit converter resolves
/// ≈ 1e-6 of its range, the argument of [`MIN_EXCITATION_RATIO`]).
pub const SATURATION_LEAK_TOL: f64 = 1e-6;

/// Raw samples by which a regression window is widened on each side to cover the anti-alias
/// filter's reach ([`decimate::impulse_reach`] at [`SATURATION_LEAK_TOL`]; 0 without
/// decimation). The filter is run forward and backward, so a raw sample influences filtered
/// samples on both sides; beyond this distance by less than 1e-6 of its size. (The
/// filter's edge length [`decimate::edge_samples`], its decay to 1e-12, would be twice as
/// wide and leave out ~1.5 times as many rows per clip burst for a leak far below any
/// data's resolution.)
pub fn saturation_margin(factor: usize, dt: f64) -> usize {
    decimate::impulse_reach(factor, dt, SATURATION_LEAK_TOL)
}

/// The regression rows `t` (decimated times, `t₀ … n_dec−1`) of an ARX model with first row
/// `t0` whose window is free of saturation: no raw sample `k` with `saturated[k]` in
/// `[(t − t₀)R − margin, tR + margin]`, where decimated sample `j` is raw sample `jR`
/// ([`decimate::decimate`] keeps samples 0, R, 2R, …) and `margin` is
/// [`saturation_margin`].
///
/// Why this removes the saturation without biasing the fit: with the force clipped at some
/// instants, `y = G u + H d`, `d = F − F_pd` the excess force, nonzero only at the clip
/// instants (with friction compensation, also its ±W_c, which the loop's linearisation
/// takes as cancelling friction). G and H are the closed loop's, with the same
/// denominator, so `A y = B u + C d` and, in a row whose window holds no clip instant,
/// `C d = 0`: the deviation from the linear response there is a free response of the same
/// dynamics, which `A y = B u` satisfies exactly. Dropping the rows whose window contains a
/// clip leaves equations of the linear loop only; the rows kept are chosen by the force,
/// not by the noise, so the least-squares estimate keeps its properties with N = the rows
/// kept. Cost O(raw samples + rows) by a prefix count.
pub fn linear_rows(
    saturated: &[bool],
    factor: usize,
    margin: usize,
    t0: usize,
    n_dec: usize,
) -> Vec<usize> {
    let r = factor.max(1);
    let mut prefix = vec![0usize; saturated.len() + 1];
    for (k, &s) in saturated.iter().enumerate() {
        prefix[k + 1] = prefix[k] + usize::from(s);
    }
    let last = saturated.len();
    (t0..n_dec)
        .filter(|&t| {
            let lo = ((t - t0) * r).saturating_sub(margin).min(last);
            let hi = (t * r + margin + 1).min(last);
            prefix[hi] == prefix[lo]
        })
        .collect()
}

/// What saturation did to the ARX regression.
#[derive(Debug, Clone, PartialEq)]
pub struct SaturationReport {
    /// Raw samples at the force limit.
    pub samples: usize,
    /// The force at the limit (max |F|).
    pub limit: f64,
    /// Raw samples each window was widened by on each side ([`saturation_margin`]).
    pub margin: usize,
    /// Regression rows of the high-order ARX model left out.
    pub rows_excluded: usize,
    /// Regression rows kept.
    pub rows_kept: usize,
}

/// What leaving out the reversals did to the ARX regression.
#[derive(Debug, Clone, PartialEq)]
pub struct ReversalReport {
    /// The velocity threshold (output units per second).
    pub v_min: f64,
    /// Sign changes of the estimated velocity.
    pub reversals: usize,
    /// Raw samples in the widened mask.
    pub samples: usize,
    /// Segments of consecutive rows kept (one intercept each).
    pub segments: usize,
    /// Regression rows kept (all masks together).
    pub rows_kept: usize,
    /// Regression rows of the record.
    pub rows_total: usize,
}

struct Prepared {
    u: Vec<f64>,
    y: Vec<f64>,
    f: Option<Vec<f64>>,
    /// The actuator's excess force (second ARX input), if used.
    x: Option<Vec<f64>>,
}

fn prepare(data: &IoData, opts: &IdentOptions) -> Prepared {
    let run = |x: &[f64]| {
        let mut x = x.to_vec();
        decimate::detrend(&mut x, opts.detrend);
        decimate::decimate(&x, opts.decimate, data.dt)
    };
    Prepared {
        u: run(&data.u),
        y: run(&data.y),
        f: data.actuator.as_deref().map(run),
        x: data.actuator_excess.as_deref().map(run),
    }
}

/// The high-order ARX model: with the actuator's excess force as a second input when it is
/// given and informative; otherwise (it is zero — no saturation, no compensation — or too
/// sparse for the C polynomial: a regressor beyond [`arx::MAX_REGRESSOR_COND`]) the
/// single-input model, with a warning that says why.
fn fit_arx(
    p: &Prepared,
    orders: ArxOrders,
    rows: Option<&[usize]>,
    segment: Option<&[usize]>,
    warnings: &mut Vec<String>,
) -> Result<ArxModel, IdentError> {
    let fit = |x: Option<&[f64]>| match (rows, segment) {
        (Some(r), Some(s)) => arx::arx_fit_segments(&p.u, x, &p.y, orders, r, s),
        _ => arx_fit_rows(&p.u, x, &p.y, orders, rows),
    };
    let single = || fit(None);
    let Some(x) = p.x.as_deref() else { return single() };
    if x.iter().all(|v| *v == 0.0) {
        warnings.push(
            "the actuator's excess force is zero throughout (no saturation, no compensation): the single-input ARX model is used".to_string(),
        );
        return single();
    }
    match fit(Some(x)) {
        Err(IdentError::NotExciting { cond, .. }) => {
            warnings.push(format!(
                "the actuator's excess force carries too little information for a second input (regressor condition {cond:.2e}): the single-input ARX model is used"
            ));
            single()
        }
        other => other,
    }
}

/// The rows of an ARX model with orders `o` free of saturation, None when `mask` is None.
fn rows_for(
    mask: Option<&(Vec<bool>, f64)>,
    o: ArxOrders,
    factor: usize,
    margin: usize,
    n_dec: usize,
) -> Option<Vec<usize>> {
    mask.map(|(m, _)| linear_rows(m, factor, margin, o.first_row(), n_dec))
}

/// The ARX model's pole of largest modulus, (|z|, ω = |arg z|/dt), when it lies on or
/// outside the unit circle.
fn unstable_arx_pole(arx: &ArxModel, dt: f64) -> Option<(f64, f64)> {
    let z = oe::poly_roots(&arx.a).into_iter().max_by(|a, b| a.norm().total_cmp(&b.norm()))?;
    (z.norm() >= 1.0).then(|| (z.norm(), z.arg().abs() / dt))
}

/// A correlation test fails beyond chance when more than this fraction of its lags lie
/// outside the 99 % band. For a white sequence each lag lies outside with probability
/// 1 %, so 9 or more of 25 has probability below 1e-12; the pipeline's models have at most
/// 4 of 25 (whiteness) and 13 of 51 (independence) outside on the estimation data and 6 of 25
/// on the validation data, which the figures in the artifact show without a warning.
pub const RESIDUAL_FAIL_FRACTION: f64 = 1.0 / 3.0;

/// The low-order fit is poor when its NRMSE fit is this many percentage points below the
/// high-order model's on the same data (and its error more than twice as large): the
/// thesis' order 4 on a lightly damped record (a robot arm: 56.7 % against 97.6 %) or order
/// 2 on a two-mode one; the pipeline's order-6 models are within 0.3 points.
pub const POOR_FIT_POINTS: f64 = 20.0;

/// The warnings on the identified model as a whole (issue 17): residual tests failed beyond
/// chance, a low-order fit far below the high-order one, and data in which the output does
/// not depend on the input (Δn ≥ |Ĝn| at every grid frequency: no frequency at which the
/// model is known better than ±100 %).
fn diagnose(
    v: &Validation,
    g_high: &[Complex<f64>],
    delta_n: &[f64],
    order: usize,
    warnings: &mut Vec<String>,
) {
    let mut failed = |name: &str, t: &CorrelationTest| {
        if t.lags_outside as f64 > RESIDUAL_FAIL_FRACTION * t.lags_tested as f64 {
            warnings.push(format!(
                "the residual test {name} fails: {} of {} lags lie outside the 99 % band ±{:.3} (largest {:.3} at lag {}): the ARX model has not captured the data (noise that is not white, feedback, a nonlinearity, or orders too low)",
                t.lags_outside, t.lags_tested, t.band_99, t.max_abs, t.max_lag
            ));
        }
    };
    failed("whiteness (ARX residuals, estimation data)", &v.whiteness);
    failed("independence (input vs ARX residuals, estimation data)", &v.independence);
    if let Some(t) = &v.validation_whiteness {
        failed("whiteness (ARX prediction errors, validation data)", t);
    }
    if let Some(t) = &v.validation_independence {
        failed("independence (input vs ARX prediction errors, validation data)", t);
    }
    let pairs = [
        ("estimation", Some(v.estimation), v.estimation_high),
        ("validation", v.validation, v.validation_high),
    ];
    for (data, low, high) in pairs {
        let (Some(low), Some(high)) = (low, high) else { continue };
        if low.fit_percent < high.fit_percent - POOR_FIT_POINTS && low.rms > 2.0 * high.rms {
            warnings.push(format!(
                "the low-order model (order {order}) fits the {data} data far worse than the high-order ARX model: {:.1} % against {:.1} % (NRMSE fit): the order leaves out dynamics the data show (lightly damped modes?); try a higher --order or --order auto",
                low.fit_percent, high.fit_percent
            ));
            break;
        }
    }
    let ratio = g_high
        .iter()
        .zip(delta_n)
        .map(|(g, d)| d / g.norm().max(f64::MIN_POSITIVE))
        .fold(f64::INFINITY, f64::min);
    if !delta_n.is_empty() && ratio >= 1.0 {
        warnings.push(format!(
            "the data are not informative: the 3σ bound Δn is at least |Ĝn| at every grid frequency (smallest Δn/|Ĝn| = {ratio:.2}), so the model cannot be told from zero anywhere: is the output driven by this input (columns, units, an input too small against the noise)? A design on this bound is not meaningful"
        ));
    }
}

/// The fraction of the grid at which `--order auto` wants the low-order model within the
/// high-order model's 3σ bound, |Ĝn − Ĝl| ≤ Δn: the thesis' criterion for the order (the
/// low-order model is then as good as the high-order one within its own uncertainty, and
/// Δl = Δn + bias at most doubles Δn); 95 % leaves room for the grid's few points at a
/// sharp resonance peak.
pub const AUTO_COVERAGE: f64 = 0.95;

/// How far (percentage points of NRMSE fit) below the best candidate's fit the chosen order
/// may be.
pub const AUTO_FIT_POINTS: f64 = 2.0;

/// One candidate order of `--order auto`.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderCandidate {
    /// The order.
    pub order: usize,
    /// NRMSE fit (%) of its simulation on the fit data.
    pub fit_percent: f64,
    /// Fraction of the grid with |Ĝn − Ĝl| ≤ Δn.
    pub bound_coverage: f64,
    /// Its output-error loss.
    pub final_loss: f64,
    /// The reduction stopped at the stability margin.
    pub at_stability_margin: bool,
}

/// How `--order auto` chose the low order.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderSelection {
    /// The order chosen.
    pub chosen: usize,
    /// Which data the fits are on: `validation` when given, else `estimation`.
    pub fit_data: String,
    /// Whether the chosen order meets both criteria (else it is the closest).
    pub meets_criteria: bool,
    /// Every order tried, 1 … max.
    pub candidates: Vec<OrderCandidate>,
}

/// `--order auto`: the low-order models of orders 1 … `max_order` (each the output-error
/// reduction of [`oe::reduce_min_variance`]) and the smallest order whose model
/// (1) stays within the high-order model's 3σ bound, |Ĝn − Ĝl| ≤ Δn, on at least
/// [`AUTO_COVERAGE`] of the grid, (2) simulates the fit data (the validation record when
/// given) within [`AUTO_FIT_POINTS`] of the best candidate's NRMSE fit, and (3) did not stop
/// at the stability margin. When none does, the order of largest coverage (then best fit)
/// is returned with `meets_criteria` false. Cost: `max_order` reductions.
#[allow(clippy::too_many_arguments)]
pub fn select_order(
    arx: &ArxModel,
    u: &[f64],
    max_order: usize,
    omega: &[f64],
    dt: f64,
    g_high: &[Complex<f64>],
    delta_n: &[f64],
    (fu, fy, fit_data): (&[f64], &[f64], &str),
) -> Result<(oe::OeModel, OrderSelection), IdentError> {
    let mut models = Vec::new();
    let mut candidates = Vec::new();
    for order in 1..=max_order.max(1) {
        let low = oe::reduce_min_variance(arx, u, order)?;
        let covered = omega
            .iter()
            .zip(g_high)
            .zip(delta_n)
            .filter(|((w, gh), dn)| {
                let gl = arx::poly_qinv(&low.b, *w * dt) / arx::poly_qinv(&low.f, *w * dt);
                (*gh - gl).norm() <= **dn
            })
            .count();
        let ys = validation::simulate_from_fitted_state(&low.b, &low.f, fu, fy);
        candidates.push(OrderCandidate {
            order,
            fit_percent: validation::simulation_error(fy, &ys).fit_percent,
            bound_coverage: covered as f64 / omega.len().max(1) as f64,
            final_loss: low.report.final_loss,
            at_stability_margin: low.report.at_stability_margin,
        });
        models.push(low);
    }
    let best_fit = candidates.iter().map(|c| c.fit_percent).fold(f64::NEG_INFINITY, f64::max);
    let good = |c: &&OrderCandidate| {
        c.bound_coverage >= AUTO_COVERAGE
            && c.fit_percent >= best_fit - AUTO_FIT_POINTS
            && !c.at_stability_margin
    };
    let (chosen, meets) = match candidates.iter().find(good) {
        Some(c) => (c.order, true),
        None => {
            let closest = |inside_margin: bool| {
                candidates.iter().filter(|c| !(inside_margin && c.at_stability_margin)).max_by(
                    |a, b| {
                        a.bound_coverage
                            .total_cmp(&b.bound_coverage)
                            .then(a.fit_percent.total_cmp(&b.fit_percent))
                            .then(b.order.cmp(&a.order))
                    },
                )
            };
            let c = closest(true).or_else(|| closest(false)).expect("at least one candidate");
            (c.order, false)
        }
    };
    let low = models.swap_remove(chosen - 1);
    Ok((
        low,
        OrderSelection {
            chosen,
            fit_data: fit_data.to_string(),
            meets_criteria: meets,
            candidates,
        },
    ))
}

/// Prediction errors `e` (rows t₀ … of a record) kept at the rows `kept` only, each less the
/// mean of its segment `seg` (the leg's offset), zero at the rows left out.
fn leg_residuals(e: &[f64], t0: usize, kept: &[usize], seg: &[usize]) -> Vec<f64> {
    let nseg = seg.last().map_or(0, |s| s + 1);
    let (mut sum, mut count) = (vec![0.0; nseg], vec![0usize; nseg]);
    for (&t, &s) in kept.iter().zip(seg) {
        if let Some(v) = e.get(t - t0) {
            sum[s] += v;
            count[s] += 1;
        }
    }
    let mut out = vec![0.0; e.len()];
    for (&t, &s) in kept.iter().zip(seg) {
        if t - t0 < e.len() {
            out[t - t0] = e[t - t0] - sum[s] / count[s].max(1) as f64;
        }
    }
    out
}

/// The simulation error, or None when the simulation is not finite (an unstable model's
/// response overflowed and has no RMS to report).
fn finite_error(y: &[f64], ysim: &[f64]) -> Option<SimError> {
    ysim.iter().all(|v| v.is_finite()).then(|| validation::simulation_error(y, ysim))
}

/// The log grid from `omega_min` to the Nyquist frequency π/dt (included).
pub fn log_grid(omega_min: f64, dt: f64, per_decade: usize) -> Result<Vec<f64>, IdentError> {
    let nyquist = std::f64::consts::PI / dt;
    if !(omega_min > 0.0 && omega_min < nyquist) {
        return Err(IdentError::BadGrid { omega_min, nyquist });
    }
    let decades = (nyquist / omega_min).log10();
    let n = ((decades * per_decade as f64).ceil() as usize).max(1);
    Ok((0..=n)
        .map(
            |i| {
                if i == n {
                    nyquist
                } else {
                    omega_min * 10f64.powf(decades * i as f64 / n as f64)
                }
            },
        )
        .collect())
}

/// Runs the identify stage on `est` (and validates on `val`). See the module documentation.
pub fn identify(
    est: &IoData,
    val: Option<&IoData>,
    opts: &IdentOptions,
) -> Result<Identified, IdentError> {
    check_data(est, opts)?;
    if let Some(v) = val {
        check_data(v, opts)?;
        if (v.dt - est.dt).abs() > 1e-9 * est.dt {
            return Err(IdentError::SampleTime { expected: est.dt, found: v.dt });
        }
    }
    let mut warnings = Vec::new();
    let dt = est.dt * opts.decimate as f64;
    let p = prepare(est, opts);
    let n = p.u.len();
    let edge = decimate::edge_samples(opts.decimate, est.dt);
    check_excitation(&p.u, opts.orders.nb, edge).map_err(|e| e.with_column(&est.input_name))?;
    let mask = est.saturation_force.as_deref().and_then(saturation_mask);
    let margin = saturation_margin(opts.decimate, est.dt);
    let rows = rows_for(mask.as_ref(), opts.orders, opts.decimate, margin, n);
    let rev =
        opts.exclude_reversals.map(|v| reversal::reversal_mask(&est.y, est.dt, v, REVERSAL_WIDEN));
    // The rows the fit uses: free of saturation and of reversals, in segments with an
    // intercept each when reversals are left out.
    let combined: Option<(Vec<bool>, f64)> = match (&mask, &rev) {
        (_, None) => mask.clone(),
        (None, Some(r)) => Some((r.mask.clone(), 0.0)),
        (Some((m, limit)), Some(r)) => {
            Some((m.iter().zip(&r.mask).map(|(a, b)| *a || *b).collect(), *limit))
        }
    };
    let rows_of = |o: ArxOrders| -> (Option<Vec<usize>>, Option<Vec<usize>>) {
        let rows = rows_for(combined.as_ref(), o, opts.decimate, margin, n);
        match (rows, &rev) {
            (Some(r), Some(_)) => {
                let (kept, seg) = reversal::segments(&r);
                (Some(kept), Some(seg))
            }
            (r, _) => (r, None),
        }
    };
    let (fit_rows, fit_segments) = rows_of(opts.orders);
    let reversals = match (&rev, &fit_rows, &fit_segments) {
        (Some(r), Some(kept), Some(seg)) => {
            let total = n - opts.orders.first_row();
            let needed = 4 * (opts.orders.nparams() + seg.last().map_or(0, |s| s + 1));
            if kept.len() < needed {
                return Err(IdentError::TooFewLegRows {
                    reversals: r.reversals,
                    v_min: r.v_min,
                    kept: kept.len(),
                    rows: total,
                    needed,
                });
            }
            let report = ReversalReport {
                v_min: r.v_min,
                reversals: r.reversals,
                samples: r.mask.iter().filter(|s| **s).count(),
                segments: seg.last().map_or(0, |s| s + 1),
                rows_kept: kept.len(),
                rows_total: total,
            };
            Some(report)
        }
        _ => None,
    };
    let saturation = match (&mask, &rows) {
        (Some((m, limit)), Some(rows)) => {
            let total = n - opts.orders.first_row();
            let report = SaturationReport {
                samples: m.iter().filter(|s| **s).count(),
                limit: *limit,
                margin,
                rows_excluded: total - rows.len(),
                rows_kept: rows.len(),
            };
            let needed = 4 * opts.orders.nparams();
            if rows.len() < needed {
                return Err(IdentError::TooFewLinearRows {
                    saturated: report.samples,
                    limit: *limit,
                    kept: rows.len(),
                    rows: total,
                    needed,
                    na: opts.orders.na,
                    nb: opts.orders.nb,
                    margin,
                });
            }
            warnings.push(format!(
                "the actuator saturated: the applied force sits at its limit ±{limit} in {} of {} samples; the {} of {total} ARX regression rows whose window (widened by {margin} samples on each side for the anti-alias filter) contains a saturated sample are left out of the fit ({} kept, N in the covariance and Δn)",
                report.samples,
                m.len(),
                report.rows_excluded,
                report.rows_kept
            ));
            Some(report)
        }
        _ => None,
    };
    let (arx, rows, saturation) = match fit_arx(
        &p,
        opts.orders,
        fit_rows.as_deref(),
        fit_segments.as_deref(),
        &mut warnings,
    ) {
        // The rows free of saturation do not excite the order (the clips fell where the
        // input was richest): the whole record, saturation and all, with a warning.
        Err(IdentError::NotExciting { cond, .. }) if rows.is_some() && rev.is_none() => {
            warnings.push(format!(
                "the ARX regression rows free of saturation do not excite the model (regressor condition {cond:.2e} > {:.0e}): all rows are used, the saturation is in the fit and the bound may be optimistic",
                arx::MAX_REGRESSOR_COND
            ));
            let arx = fit_arx(&p, opts.orders, None, None, &mut warnings)
                .map_err(|e| e.with_column(&est.input_name))?;
            let report = saturation.map(|r| SaturationReport {
                rows_excluded: 0,
                rows_kept: arx.n_eff,
                ..r
            });
            (arx, None, report)
        }
        other => (other.map_err(|e| e.with_column(&est.input_name))?, fit_rows, saturation),
    };
    let arx_pole = unstable_arx_pole(&arx, dt);
    if let Some((modulus, omega)) = arx_pole {
        warnings.push(format!(
            "the high-order ARX model is unstable: a pole at |z| = {modulus:.4} (ω = {omega:.3} rad/s{}) is outside the unit circle, so its simulation diverges and its fit figures (estimation_high, validation_high: from the initial state that fits the record best) do not validate it; {}",
            if omega > decimate::ANTI_ALIAS_CUTOFF * std::f64::consts::PI / dt && opts.decimate > 1 { ", above the anti-alias filter's cut-off, where the decimated data carry no excitation" } else { "" },
            if omega > decimate::ANTI_ALIAS_CUTOFF * std::f64::consts::PI / dt && opts.decimate > 1 { "lower --na/--nb or use --decimate 1" } else { "a record that ends in a resonance it does not resolve, or feedback (closed-loop data of an unstable plant): record longer, or lower --na/--nb" }
        ));
    }
    let omega = log_grid(opts.omega_min, dt, opts.points_per_decade)?;
    let g_high = arx.freqresp(&omega, dt);
    let delta_n = spectra::covariance_bound(&arx, &omega, dt);
    // Simulations from the initial state that fits each record best (validation module), of
    // the output less the ARX model's response C/A d to the second input, if there is one.
    let less_second = |q: &Prepared| -> Vec<f64> {
        let yd = arx.simulate_second_input(q.x.as_deref(), q.y.len());
        q.y.iter().zip(&yd).map(|(a, b)| a - b).collect()
    };
    let y_u = less_second(&p);
    let val_prepared = val.map(|vd| {
        let q = prepare(vd, opts);
        let qy = less_second(&q);
        (q, qy)
    });
    let (low, order_selection) = if opts.auto_order {
        let fit_data = match &val_prepared {
            Some((q, qy)) => (q.u.as_slice(), qy.as_slice(), "validation"),
            None => (p.u.as_slice(), y_u.as_slice(), "estimation"),
        };
        let (low, sel) =
            select_order(&arx, &p.u, opts.order, &omega, dt, &g_high, &delta_n, fit_data)?;
        if !sel.meets_criteria {
            warnings.push(format!(
                "--order auto: no order up to {} keeps the low-order model within the 3σ bound of the ARX model at {:.0} % of the grid with a fit within {AUTO_FIT_POINTS} points of the best; order {} is kept, the one closest to it (the candidates are in the artifact's order_selection)",
                opts.order, 100.0 * AUTO_COVERAGE, sel.chosen
            ));
        }
        (low, Some(sel))
    } else {
        (oe::reduce_min_variance(&arx, &p.u, opts.order)?, None)
    };
    let order = low.f.len() - 1;
    if low.report.at_stability_margin {
        warnings.push(format!(
            "the output-error reduction to order {} reached the stability margin: {}; the low-order model keeps a pole at |z| = {:.8} (try another --order, --order auto, or a longer record)",
            order, low.report.stop_reason, low.report.max_pole_modulus
        ));
    } else if !low.report.converged {
        warnings.push(format!(
            "the output-error reduction stopped without convergence: {}",
            low.report.stop_reason
        ));
    }
    if low.report.stabilized_initial {
        warnings.push(
            "the initial low-order estimate was unstable; its poles were reflected into the unit disk"
                .to_string(),
        );
    }
    let low_sys = oe::qinv_tf_to_statespace(&low.b, &low.f, dt);
    let actuator = match &p.f {
        Some(f) => {
            let o = ArxOrders { na: opts.orders.na, nb: opts.orders.nb, nk: opts.actuator_nk };
            // F_pd = PD(u − y) carries the loop's saturation like y: the same rows are kept
            // (none left out when the high-order model had to use them all).
            let (rows, segment) = match rows.as_ref() {
                Some(_) => rows_of(o),
                None => (None, None),
            };
            let fit_once = |rows: Option<&[usize]>| match (rows, segment.as_deref()) {
                (Some(r), Some(s)) => arx::arx_fit_segments(&p.u, None, f, o, r, s),
                _ => arx_fit_rows(&p.u, None, f, o, rows),
            };
            let fit = match fit_once(rows.as_deref()) {
                Err(IdentError::NotExciting { cond, .. }) if rows.is_some() => {
                    warnings.push(format!(
                        "the actuator model's regression rows free of saturation do not excite it (regressor condition {cond:.2e}): all rows are used for TF_u"
                    ));
                    arx_fit_rows(&p.u, None, f, o, None)
                }
                other => other,
            };
            Some(fit.map_err(|e| e.with_column(&est.input_name))?)
        }
        None => None,
    };

    let omega_t: Vec<f64> = omega.iter().map(|w| w * dt).collect();
    let g_low: Vec<Complex<f64>> =
        omega_t.iter().map(|&w| arx::poly_qinv(&low.b, w) / arx::poly_qinv(&low.f, w)).collect();
    let phi_v = spectra::disturbance_spectrum(&arx, &omega, dt);
    let (phi_u, floored) = spectra::floor_spectrum(&spectra::welch(&p.u, &omega_t));
    if floored > 0 {
        warnings.push(format!(
            "the input spectrum is below ε·max at {floored} grid points: the bound is uninformative there"
        ));
    }
    let n_order = opts.orders.na.max(opts.orders.nb);
    let delta_n_asymptotic = spectra::variance_bound(n_order, arx.n_eff, &phi_v, &phi_u);
    let bias: Vec<f64> = g_high.iter().zip(&g_low).map(|(h, l)| (h - l).norm()).collect();
    let tf_u = actuator.as_ref().map(|m| m.freqresp(&omega, dt));

    // Validation.
    let t0 = opts.orders.first_row();
    let ysim = validation::simulate_from_fitted_state(&low.b, &low.f, &p.u, &y_u);
    let ysim_high = validation::simulate_from_fitted_state(&arx.b, &arx.a, &p.u, &y_u);
    let e_low: Vec<f64> = y_u.iter().zip(&ysim).map(|(a, b)| a - b).collect();
    let mut v = Validation {
        estimation: validation::simulation_error(&y_u, &ysim),
        estimation_high: finite_error(&y_u, &ysim_high),
        validation: None,
        validation_high: None,
        whiteness: validation::whiteness(&arx.residual),
        independence: validation::independence(&p.u[t0..], &arx.residual),
        independence_low: validation::independence(&p.u, &e_low),
        validation_whiteness: None,
        validation_independence: None,
    };
    if v.estimation_high.is_none() && arx_pole.is_none() {
        warnings.push(
            "the high-order ARX model's simulation overflows: no simulation error is reported for it; the low-order model's figures stand"
                .to_string(),
        );
    }
    if let Some((q, qy)) = &val_prepared {
        let (q, qy) = (q, qy.as_slice());
        let ys = validation::simulate_from_fitted_state(&low.b, &low.f, &q.u, qy);
        let ys_high = validation::simulate_from_fitted_state(&arx.b, &arx.a, &q.u, qy);
        v.validation = Some(validation::simulation_error(qy, &ys));
        v.validation_high = finite_error(qy, &ys_high);
        let mut e = arx.prediction_errors(&q.u, q.x.as_deref(), &q.y);
        // With the reversals left out, the validation run's prediction errors are taken as
        // the estimation's residuals are: over its legs of one direction only, each less its
        // leg's offset (zero elsewhere, so that the lags keep their meaning).
        if let (Some(vmin), Some(vd)) = (opts.exclude_reversals, val) {
            let rev = reversal::reversal_mask(&vd.y, vd.dt, vmin, REVERSAL_WIDEN);
            let mask = (rev.mask, 0.0);
            if let Some(rows) = rows_for(Some(&mask), opts.orders, opts.decimate, margin, q.y.len())
            {
                let (kept, seg) = reversal::segments(&rows);
                e = leg_residuals(&e, t0, &kept, &seg);
            }
        }
        v.validation_whiteness = Some(validation::whiteness(&e));
        v.validation_independence = Some(validation::independence(&q.u[t0..], &e));
    }
    diagnose(&v, &g_high, &delta_n, order, &mut warnings);
    Ok(Identified {
        order_selection,
        dt,
        n_samples: n,
        arx_max_pole_modulus: oe::max_root_modulus(&arx.a),
        saturation,
        reversals,
        arx,
        low,
        low_sys,
        actuator,
        freq: FrequencyData {
            omega_rad_s: omega,
            g_high,
            g_low,
            tf_u,
            phi_v,
            phi_u,
            delta_n,
            delta_n_asymptotic,
            bias,
        },
        validation: v,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use arx::filter_qinv;

    fn lcg(seed: u64, n: usize) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 33) as f64 / (1u64 << 31) as f64) - 0.5
            })
            .collect()
    }

    /// Synthetic OE data: G0 = (0.05q⁻¹ + 0.04q⁻²)/(1 − 1.6q⁻¹ + 0.7q⁻²) at 100 Hz with white
    /// output noise.
    fn synthetic(seed: u64, n: usize, noise: f64) -> IoData {
        let u = lcg(seed, n);
        let y0 = filter_qinv(&[0.0, 0.05, 0.04], &[1.0, -1.6, 0.7], &u);
        let e = lcg(seed + 1000, n);
        let y = y0.iter().zip(&e).map(|(a, b)| a + noise * b).collect();
        IoData {
            dt: 0.01,
            u,
            y,
            actuator: None,
            actuator_excess: None,
            saturation_force: None,
            input_name: "u".into(),
            output_name: "y".into(),
        }
    }

    #[test]
    fn identifies_a_known_system_within_its_bound() {
        let opts = IdentOptions {
            orders: ArxOrders { na: 10, nb: 10, nk: 1 },
            order: 2,
            decimate: 1,
            ..IdentOptions::default()
        };
        let est = synthetic(1, 5000, 0.01);
        let val = synthetic(2, 5000, 0.01);
        let r = identify(&est, Some(&val), &opts).unwrap();
        assert!(r.low.report.converged, "{:?}", r.low.report);
        // Truth on the grid; the 3σ bound of the high-order model plus the bias must cover
        // the low-order error at ≥ 95 % of the points (issue 4, honesty).
        let truth: Vec<Complex<f64>> = r
            .freq
            .omega_rad_s
            .iter()
            .map(|w| {
                arx::poly_qinv(&[0.0, 0.05, 0.04], w * r.dt)
                    / arx::poly_qinv(&[1.0, -1.6, 0.7], w * r.dt)
            })
            .collect();
        let covered = (0..truth.len())
            .filter(|&i| (r.freq.g_low[i] - truth[i]).norm() <= r.freq.delta_n[i] + r.freq.bias[i])
            .count();
        assert!(covered as f64 >= 0.95 * truth.len() as f64, "{covered}/{}", truth.len());
        let ve = r.validation.validation.unwrap();
        assert!(ve.rms <= 1.5 * r.validation.estimation.rms, "{ve:?}");
        assert!(r.validation.estimation.fit_percent > 90.0);
    }

    #[test]
    fn a_zero_excess_force_falls_back_to_the_single_input_model() {
        let opts = IdentOptions {
            orders: ArxOrders { na: 4, nb: 4, nk: 1 },
            order: 2,
            decimate: 1,
            ..IdentOptions::default()
        };
        let mut d = synthetic(4, 2000, 0.01);
        d.actuator_excess = Some(vec![0.0; 2000]);
        let r = identify(&d, None, &opts).unwrap();
        assert!(r.arx.c.is_empty() && r.arx.theta.len() == 8);
        assert!(r.warnings.iter().any(|w| w.contains("zero throughout")), "{:?}", r.warnings);
    }

    #[test]
    fn refuses_constant_input_and_too_short_data() {
        let mut d = synthetic(3, 200, 0.01);
        let e = identify(&d, None, &IdentOptions::default()).unwrap_err();
        assert!(matches!(e, IdentError::TooFewSamples { .. }), "{e}");
        d.u = vec![0.5; 200];
        let opts = IdentOptions {
            orders: ArxOrders { na: 2, nb: 2, nk: 1 },
            order: 2,
            decimate: 1,
            ..IdentOptions::default()
        };
        let e = identify(&d, None, &opts).unwrap_err();
        assert!(matches!(e, IdentError::ConstantSignal { .. }), "{e}");
    }

    /// `n` samples at 100 Hz of a sum of sines (rad/s), mean-detrended and decimated by 2 as
    /// identify does.
    fn decimated_sines(n: usize, omegas: &[f64]) -> Vec<f64> {
        let mut u: Vec<f64> =
            (0..n).map(|t| omegas.iter().map(|w| (w * 0.01 * t as f64 + w).sin()).sum()).collect();
        decimate::detrend(&mut u, Detrend::Mean);
        decimate::decimate(&u, 2, 0.01)
    }

    #[test]
    fn persistent_excitation_counts_sinusoids() {
        let edge = decimate::edge_samples(2, 0.01);
        // 148 samples at 100 Hz for the slowest section to decay by 1e-12: 74 after R = 2.
        assert_eq!(edge, 74);
        // One sine spans 2 directions of the lag space: exciting of order 2, not 4, whatever
        // the record length (400 samples is the CLI test's): its ratio is the rounding of the
        // eigenvalues, a few ε (absolute error ε‖R‖ of a symmetric eigensolver).
        for n in [400, 5000] {
            let one = decimated_sines(n, &[20.0]);
            assert!(check_excitation(&one, 2, edge).unwrap() > 1e-3);
            let e = check_excitation(&one, 4, edge).unwrap_err();
            assert!(
                matches!(e, IdentError::InputNotExciting { ratio, order: 4, .. } if ratio < 1e-14),
                "{e}"
            );
        }
        // Two sines: order 4, not 6.
        let two = decimated_sines(5000, &[5.0, 40.0]);
        assert!(check_excitation(&two, 4, edge).unwrap() > 1e-6);
        assert!(check_excitation(&two, 6, edge).is_err());
        // White noise excites every order.
        let w = lcg(9, 5000);
        assert!(check_excitation(&w, 25, 0).unwrap() > 0.1);
    }

    #[test]
    fn saturation_is_seen_as_samples_at_the_extreme() {
        let f: Vec<f64> = (0..1000).map(|t| 300.0 * (0.01 * t as f64).sin()).collect();
        assert!(saturated_samples(&f).0 < MIN_SATURATED_SAMPLES);
        let clipped: Vec<f64> = f.iter().map(|v| v.clamp(-246.0, 246.0)).collect();
        let (k, max) = saturated_samples(&clipped);
        // sin > 0.82 over 2 × 0.61 rad of each period: 1000 samples of 0.01 rad cover 1.6
        // periods, i.e. a few hundred samples at ±246.
        assert!(k > 100 && max == 246.0, "{k} {max}");
    }

    #[test]
    fn rows_whose_window_sees_a_clip_are_left_out() {
        // One saturated raw sample at k = 100, decimation by 2, margin 3, t₀ = 2: row t's raw
        // window [(t − 2)·2 − 3, 2t + 3] holds k = 100 for t = 49 … 53 only.
        let mut sat = vec![false; 400];
        sat[100] = true;
        let rows = linear_rows(&sat, 2, 3, 2, 200);
        let left_out: Vec<usize> = (2..200).filter(|t| !rows.contains(t)).collect();
        assert_eq!(left_out, vec![49, 50, 51, 52, 53]);
        // No saturation: every row; an unsaturated force: no mask at all.
        assert_eq!(linear_rows(&[false; 400], 2, 3, 2, 200).len(), 198);
        let f: Vec<f64> = (0..1000).map(|t| 300.0 * (0.01 * t as f64).sin()).collect();
        assert!(saturation_mask(&f).is_none());
    }

    #[test]
    fn an_arx_fit_through_a_saturation_recovers_theta_on_the_linear_rows() {
        // y = B/A sat(u), sat at ±0.4 of a uniform u in [−0.5, 0.5): about a fifth of the
        // samples clipped, in short runs. In a row whose lags (t − 2 … t) hold no clip,
        // A y = B u exactly, so the fit over those rows recovers θ to rounding: the
        // least-squares error is bounded by cond(Φ)·ε per unit of θ (the residual is zero),
        // tolerance 10·d·cond·ε. All rows: a biased θ, off by far more.
        let (a, b) = ([1.0, -1.5, 0.7], [0.0, 1.0, 0.5]);
        let u = lcg(11, 6000);
        let f: Vec<f64> = u.iter().map(|v| v.clamp(-0.4, 0.4)).collect();
        let y = filter_qinv(&b, &a, &f);
        let o = ArxOrders { na: 2, nb: 2, nk: 1 };
        let (mask, limit) = saturation_mask(&f).unwrap();
        assert_eq!(limit, 0.4);
        let rows = linear_rows(&mask, 1, 0, o.first_row(), u.len());
        assert!(rows.len() > 2000 && rows.len() < 5000, "{}", rows.len());
        let m = arx::arx_fit_rows(&u, None, &y, o, Some(&rows)).unwrap();
        assert_eq!(m.n_eff, rows.len());
        assert_eq!(m.rows_excluded, u.len() - 2 - rows.len());
        let truth = [-1.5, 0.7, 1.0, 0.5];
        let tol = 10.0 * 4.0 * m.cond * crate::linalg::EPS;
        let err = |th: &[f64]| th.iter().zip(truth).map(|(x, e)| (x - e).abs()).fold(0.0, f64::max);
        assert!(err(&m.theta) < tol, "{:?} (tol {tol:e})", m.theta);
        let all = arx::arx_fit(&u, &y, o).unwrap();
        assert!(err(&all.theta) > 1e6 * tol, "{:?}", all.theta);
        // The residuals stay on t₀ … N−1, zero at the rows left out.
        assert_eq!(m.residual.len(), u.len() - 2);
    }

    #[test]
    fn identify_leaves_saturated_rows_out_and_reports_them() {
        // The synthetic system with its input clipped at ±0.45 (the force, given as the
        // saturation column) and decimation by 2: rows are left out, N counts the kept ones,
        // and the high-order model's B/A at ω → 0 stays the true static gain 0.09/0.1.
        let mut d = synthetic(5, 6000, 1e-4);
        let f: Vec<f64> = d.u.iter().map(|v| v.clamp(-0.45, 0.45)).collect();
        let y0 = filter_qinv(&[0.0, 0.05, 0.04], &[1.0, -1.6, 0.7], &f);
        let e = lcg(77, 6000);
        d.y = y0.iter().zip(&e).map(|(a, b)| a + 1e-4 * b).collect();
        d.saturation_force = Some(f);
        let opts = IdentOptions {
            orders: ArxOrders { na: 6, nb: 6, nk: 1 },
            order: 2,
            decimate: 1,
            ..IdentOptions::default()
        };
        let r = identify(&d, None, &opts).unwrap();
        let s = r.saturation.clone().unwrap();
        assert!(s.samples > 100 && s.rows_excluded > 0, "{s:?}");
        assert_eq!(s.rows_kept, r.arx.n_eff);
        assert_eq!(s.rows_kept + s.rows_excluded, 6000 - opts.orders.first_row());
        assert!(r.warnings.iter().any(|w| w.contains(&format!("{} kept", s.rows_kept))));
        // Ĝn at the lowest grid frequency within its 3σ bound of the truth; without the
        // saturation column the clipped input's nonlinearity biases it far beyond that.
        let g0 = |w: f64| {
            arx::poly_qinv(&[0.0, 0.05, 0.04], w * 0.01)
                / arx::poly_qinv(&[1.0, -1.6, 0.7], w * 0.01)
        };
        let w0 = r.freq.omega_rad_s[0];
        assert!((r.freq.g_high[0] - g0(w0)).norm() <= r.freq.delta_n[0], "{:?}", r.freq.g_high[0]);
        let mut plain = d.clone();
        plain.saturation_force = None;
        let p = identify(&plain, None, &opts).unwrap();
        assert!(p.saturation.is_none());
        assert!((p.freq.g_high[0] - g0(w0)).norm() > 10.0 * r.freq.delta_n[0]);
        // Everything clipped: too few linear rows, an error.
        d.saturation_force = Some(d.u.iter().map(|v| v.clamp(-0.05, 0.05)).collect());
        let e = identify(&d, None, &opts).unwrap_err();
        assert!(matches!(e, IdentError::TooFewLinearRows { .. }), "{e}");
    }

    /// `n` samples of `y = B/F u + noise·e` at 100 Hz from white `u` (seeded).
    fn from_filter(b: &[f64], f: &[f64], n: usize, noise: f64, seed: u64) -> IoData {
        let u = lcg(seed, n);
        let y0 = filter_qinv(b, f, &u);
        let scale = y0.iter().map(|v| v * v).sum::<f64>().sqrt() / (n as f64).sqrt();
        let e = lcg(seed + 1000, n);
        let y = y0.iter().zip(&e).map(|(a, b)| a + noise * scale * b).collect();
        IoData {
            dt: 0.01,
            u,
            y,
            actuator: None,
            actuator_excess: None,
            saturation_force: None,
            input_name: "u".into(),
            output_name: "y".into(),
        }
    }

    /// Two lightly damped modes (poles at 0.995∠0.3 and 0.99∠0.9 rad/sample) and a zero.
    fn two_modes() -> (Vec<f64>, Vec<f64>) {
        let pair = |r: f64, th: f64| [1.0, -2.0 * r * th.cos(), r * r];
        let (p1, p2) = (pair(0.995, 0.3), pair(0.99, 0.9));
        let mut f = vec![0.0; 5];
        for i in 0..3 {
            for j in 0..3 {
                f[i + j] += p1[i] * p2[j];
            }
        }
        (vec![0.0, 0.01, 0.004, -0.003], f)
    }

    /// Issue 17 A and C: closed-loop data of an unstable plant (y = 1.2 y(t−1) + u(t−1),
    /// u = r − y): the ARX model is unstable (pole 1.2). On main at 183b145 it gave no
    /// warning unless its simulation overflowed, and here its simulation (≈ 1.2^2500 ≈
    /// 1e198, finite) had squares that overflow: rms = ∞, written as null, which `bound`
    /// refused.
    #[test]
    fn an_unstable_arx_model_warns_and_its_fit_figures_stay_finite() {
        let n = 2500;
        let r = lcg(21, n);
        let e = lcg(22, n);
        let (mut u, mut y) = (vec![0.0; n], vec![0.0; n]);
        for t in 0..n {
            if t > 0 {
                y[t] = 1.2 * y[t - 1] + u[t - 1] + 1e-3 * e[t];
            }
            u[t] = r[t] - y[t];
        }
        let d = IoData { u, y, ..synthetic(1, n, 0.0) };
        let opts = IdentOptions {
            orders: ArxOrders { na: 2, nb: 2, nk: 1 },
            order: 1,
            decimate: 1,
            ..IdentOptions::default()
        };
        let m = identify(&d, None, &opts).unwrap();
        assert!(m.arx_max_pole_modulus > 1.1, "{}", m.arx_max_pole_modulus);
        assert!(
            m.warnings
                .iter()
                .any(|w| w.contains("ARX model is unstable") && w.contains("|z| = 1.2")),
            "{:?}",
            m.warnings
        );
        if let Some(h) = m.validation.estimation_high {
            assert!(h.rms.is_finite() && h.fit_percent.is_finite(), "{h:?}");
        }
    }

    /// Issue 17 B: an output-error fit whose loss decreases towards the unit circle (data
    /// from a system with a pole pair just outside it, 1.002∠0.2, over 600 samples). On main
    /// at 183b145 the fit crept to 1 − |z| ≈ 1e-14 and reported `converged: true` ("relative
    /// decrease of the loss below 1e-12"); now it stays within the margin 1 − 1/(100 N) and
    /// says that it stopped there.
    #[test]
    fn the_output_error_fit_stops_inside_the_stability_margin_and_says_so() {
        let n = 600;
        let u = lcg(31, n);
        let (r, th) = (1.002f64, 0.2f64);
        let y = filter_qinv(&[0.0, 0.05, 0.03], &[1.0, -2.0 * r * th.cos(), r * r], &u);
        let m = oe::oe_fit(&u, &y, 2, 1).unwrap();
        let pole = oe::max_root_modulus(&m.f);
        assert!(1.0 - pole >= 0.99 * oe::stability_margin(n), "1 − |z| = {:e}", 1.0 - pole);
        assert!(!m.report.converged, "{:?}", m.report);
        assert!(m.report.at_stability_margin, "{:?}", m.report);
        assert!(m.report.stop_reason.contains("stability margin"), "{}", m.report.stop_reason);
    }

    /// Issue 17: a low order that leaves out a lightly damped mode (order 2 for two modes)
    /// is warned about; `--order auto` chooses 4 for these data, records the candidates, and
    /// fits as well as the ARX model.
    #[test]
    fn order_auto_finds_the_two_modes_and_a_poor_low_order_fit_warns() {
        let (b, f) = two_modes();
        let est = from_filter(&b, &f, 3000, 0.01, 41);
        let val = from_filter(&b, &f, 3000, 0.01, 42);
        let mut opts = IdentOptions {
            orders: ArxOrders { na: 10, nb: 10, nk: 1 },
            order: 2,
            decimate: 1,
            ..IdentOptions::default()
        };
        let r = identify(&est, Some(&val), &opts).unwrap();
        assert!(
            r.warnings.iter().any(|w| w.contains("fits the") && w.contains("far worse")),
            "{:?}",
            r.warnings
        );
        opts.order = 8;
        opts.auto_order = true;
        let r = identify(&est, Some(&val), &opts).unwrap();
        let sel = r.order_selection.clone().unwrap();
        assert_eq!(sel.chosen, 4, "{sel:?}");
        assert!(sel.meets_criteria && sel.fit_data == "validation");
        assert_eq!(sel.candidates.len(), 8);
        assert_eq!(r.low.f.len(), 5);
        assert!(r.validation.validation.unwrap().fit_percent > 95.0);
        assert!(!r.warnings.iter().any(|w| w.contains("far worse")), "{:?}", r.warnings);
    }

    /// Issue 17: u and y independent noise: Δn ≥ |Ĝn| everywhere, a warning.
    #[test]
    fn independent_input_and_output_are_uninformative() {
        let mut d = synthetic(51, 3000, 0.0);
        d.y = lcg(52, 3000);
        let opts = IdentOptions {
            orders: ArxOrders { na: 4, nb: 4, nk: 1 },
            order: 2,
            decimate: 1,
            ..IdentOptions::default()
        };
        let r = identify(&d, None, &opts).unwrap();
        assert!(r.warnings.iter().any(|w| w.contains("not informative")), "{:?}", r.warnings);
        // The known system of `synthetic` is informative.
        let r = identify(&synthetic(53, 3000, 0.01), None, &opts).unwrap();
        assert!(!r.warnings.iter().any(|w| w.contains("not informative")), "{:?}", r.warnings);
    }

    /// Issue 17: a nonlinear plant (a cubic output map) fails the residual tests far beyond
    /// chance: a warning naming the lags.
    #[test]
    fn failed_residual_tests_warn() {
        let (b, f) = two_modes();
        let mut d = from_filter(&b, &f, 3000, 0.0, 61);
        let s = d.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        d.y.iter_mut().for_each(|v| *v = *v + 2.0 * (*v / s).powi(3) * s);
        let opts = IdentOptions {
            orders: ArxOrders { na: 4, nb: 4, nk: 1 },
            order: 4,
            decimate: 1,
            ..IdentOptions::default()
        };
        let r = identify(&d, None, &opts).unwrap();
        assert!(
            r.warnings.iter().any(|w| w.contains("residual test whiteness")),
            "{:?}",
            r.warnings
        );
    }

    #[test]
    fn grid_ends_at_nyquist() {
        let g = log_grid(0.1, 0.02, 50).unwrap();
        assert_eq!(*g.last().unwrap(), std::f64::consts::PI / 0.02);
        assert_eq!(g[0], 0.1);
        assert!(g.windows(2).all(|w| w[1] > w[0]));
        assert!(log_grid(200.0, 0.02, 50).is_err());
    }
}
