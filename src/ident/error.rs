//! Why identification cannot proceed: [`IdentError`], with the numbers that decided.

use crate::linalg::lstsq::LstsqError;
use crate::lti::poles::EigenError;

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
        /// Which option: the [`crate::ident::IdentOptions`] or [`crate::ident::arx::ArxOrders`]
        /// field (`na`, `nb`, `decimate`, `order`, `points_per_decade`), or `segment` (the
        /// regression rows' segments of `arx_fit_segments`).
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
    #[error("the data are not informative enough for the model: the input is not persistently exciting of order {order} (condition number {cond:.3e} of its covariance or of the regressor); use a richer input (more frequencies) or lower the ARX orders na and nb")]
    NotExciting {
        /// The input column.
        column: String,
        /// The order the input must excite (nb).
        order: usize,
        /// Condition number of the regressor.
        cond: f64,
    },
    /// The input excites fewer directions than the model has B coefficients.
    #[error("the input is not exciting enough for nb = {order}: it is not persistently exciting of order {order}. The smallest eigenvalue of its {order} × {order} lag covariance (after detrending and decimation, {edge} samples at each end left out for the anti-alias filter's edge transients) is {ratio:.2e} of the largest, below {min:.0e}: the input carries power in fewer than {order} directions (e.g. fewer than {order}/2 sinusoids, or a band-limited input whose power lies in a band well below the Nyquist frequency). Use a richer input (more frequencies), lower the ARX orders nb and na, or, for a band-limited input, decimate more (a larger decimation factor) so that its band fills more of the Nyquist range")]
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
    #[error("the actuator saturated at ±{limit} in {saturated} samples, and only {kept} of {rows} regression rows of the ARX model (na = {na}, nb = {nb}) have a window free of saturation (the window widened by {margin} samples on each side for the anti-alias filter): at least {needed} (4 per parameter) are needed. Lower the excitation to stay within the force limit, record longer, or lower the ARX orders na and nb (without a saturation column all rows are fitted regardless)")]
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
    #[error("the output reverses its velocity {reversals} times (or moves slower than {v_min} per second), and only {kept} of {rows} ARX regression rows lie in legs of one direction: at least {needed} (4 per parameter, one intercept per leg) are needed. Use an identification signal with longer legs of one direction (a velocity offset larger than the excitation's), record longer, or lower the velocity threshold of the reversal exclusion")]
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
    /// The outputs of a multi-output identification are not of one record: another input
    /// or sample time.
    #[error("outputs {first} and {other} are not measurements of one experiment: their input or sample time differ")]
    OutputsDiffer {
        /// The first output's column.
        first: String,
        /// The output that differs.
        other: String,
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
    /// The roots of a model polynomial (its poles) could not be computed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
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
