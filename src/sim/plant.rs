//! The plant parameters: every number of `plant-model.md`, as read from the plant file
//! (`examples/xytable.json`, kind `plant`). Nothing here is a constant of the code: the file
//! is validated by `io::plant` and converted into these types.

/// The x axis: motor, two shaft halves coupled by the torsion spring, two lower slides, the
/// beam and the end-effector (plant-model.md, "x axis: four bodies").
#[derive(Debug, Clone, PartialEq)]
pub struct XAxis {
    /// Motor 1 and the right shaft half, reflected to belt travel (kg).
    pub m_motor_kg: f64,
    /// Left shaft half, reflected (kg).
    pub m_shaft_left_kg: f64,
    /// Lower slide 1 (left) (kg).
    pub m_slide1_kg: f64,
    /// Lower slide 2 (right) (kg).
    pub m_slide2_kg: f64,
    /// The beam (upper slideway) (kg), shared by the slides as a uniform bar.
    pub m_beam_kg: f64,
    /// The end-effector (kg), shared by the slides by the lever fraction λ(y).
    pub m_end_effector_kg: f64,
    /// Distance between the lower slides (m).
    pub beam_length_m: f64,
    /// Damping ratio ζ of every spring's parallel damper, `c = 2 ζ sqrt(k m_c)`.
    pub damping_ratio: f64,
    /// Damping mass m_c of the torsion spring (kg).
    pub damping_mass_torsion_kg: f64,
    /// Damping mass m_c of the left belt (θ_L – x1) (kg).
    pub damping_mass_belt_left_kg: f64,
    /// Damping mass m_c of the right belt (θ_R – x2) (kg).
    pub damping_mass_belt_right_kg: f64,
    /// Belt stiffness (N/m); `None` = stiff belts (the three-body model of eq. 4.1).
    pub k_belt_n_per_m: Option<f64>,
    /// Mean Coulomb friction W̄ of slides 1 and 2 (N).
    pub friction_mean_n: [f64; 2],
    /// Relative amplitude of the friction ripple (0.2 = ±20 %).
    pub friction_ripple: f64,
    /// Spatial period of the ripple along the slideway (m).
    pub friction_ripple_period_m: f64,
    /// Force limit |F_x| (N).
    pub force_limit_n: f64,
}

/// The y axis: motor 2 with its pulley, belt spring, end-effector (plant-model.md).
#[derive(Debug, Clone, PartialEq)]
pub struct YAxis {
    /// Motor 2 and pulley, reflected (kg).
    pub m_pulley_kg: f64,
    /// End-effector with its slide (kg).
    pub m_end_effector_kg: f64,
    /// Belt spring (N/m).
    pub k_belt_n_per_m: f64,
    /// Damping ratio ζ of the belt damper (damping mass = the reduced mass of the two bodies).
    pub damping_ratio: f64,
    /// Mean Coulomb friction W̄_y on the end-effector (N).
    pub friction_mean_n: f64,
    /// Relative ripple amplitude (0.25 = ±25 %).
    pub friction_ripple: f64,
    /// Spatial period of the ripple (m).
    pub friction_ripple_period_m: f64,
    /// Force limit |F_y| (N).
    pub force_limit_n: f64,
    /// Allowed end-effector range: y ∈ [−range, range] (m).
    pub range_m: f64,
}

/// The camera (plant-model.md, "Measurement and actuation").
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Quantisation step (m); the measurement is rounded to a multiple of it.
    pub quantisation_m: f64,
    /// Whether quantisation is applied (off: the linear theory's identity quantiser).
    pub quantise: bool,
    /// Latency in samples (1: the frame latency).
    pub latency_samples: usize,
    /// Standard deviation of the white measurement noise (m).
    pub noise_std_m: f64,
    /// Whether the noise is added.
    pub noise: bool,
}

/// The encoders (plant-model.md, "Measurement and actuation"): the two ends of the x shaft,
/// θ_R (motor 1's end) and θ_L (the left end), and motor 2's pulley, each as belt travel in
/// m, sampled with the camera's sample time but with no frame latency, rounded to
/// `quantisation_m`. They add the columns `enc_r_x`, `enc_l_x`, `enc_y` to a run and are
/// what a multi-measurement second loop reads besides the camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoders {
    /// Whether the encoders are read (off: no encoder columns, and a controller that reads
    /// one is refused).
    pub enabled: bool,
    /// Resolution (m of belt travel); the reading is rounded to a multiple of it.
    pub quantisation_m: f64,
    /// Whether the rounding is applied (off: the linear theory's identity quantiser).
    pub quantise: bool,
}

/// The encoders' resolution when the plant file does not give one (m): 10 µm of belt
/// travel (plant-model.md).
pub const DEFAULT_ENCODER_QUANTISATION_M: f64 = 1e-5;

impl Default for Encoders {
    /// On, rounding to [`DEFAULT_ENCODER_QUANTISATION_M`]: a plant file without an
    /// `encoders` object measures them.
    fn default() -> Self {
        Encoders { enabled: true, quantisation_m: DEFAULT_ENCODER_QUANTISATION_M, quantise: true }
    }
}

pub use crate::control::first_loop::{FrictionCompensation, PdAxis};

/// The first-loop controller of both axes.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstLoop {
    /// x axis.
    pub x: PdAxis,
    /// y axis.
    pub y: PdAxis,
}

/// Choice of the integration step (see `sim::integrator`).
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorSettings {
    /// Largest ω_max·h allowed, ω_max the highest undamped mode of the axis (rad).
    pub max_omega_h: f64,
    /// Fewest sub-steps per sample.
    pub min_substeps: usize,
}

/// The identification reference (chapter 5.1.1): a random block signal through
/// `s/(s+ω_c)²`, then an acceleration-limited sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentSignal {
    /// Total duration (s).
    pub duration_s: f64,
    /// Length of the block part (s); the sweep fills the rest.
    pub block_part_s: f64,
    /// Amplitude of the block signal (m/s).
    pub block_amplitude_m_per_s: f64,
    /// Clock period of the block signal: at each tick its sign is drawn anew (s).
    pub block_clock_s: f64,
    /// ω_c of the band-pass `s/(s+ω_c)²` (rad/s).
    pub omega_c_rad_s: f64,
    /// Sweep start frequency (rad/s).
    pub sweep_from_rad_s: f64,
    /// Sweep end frequency (rad/s).
    pub sweep_to_rad_s: f64,
    /// Largest sweep amplitude (m).
    pub sweep_amplitude_m: f64,
    /// Acceleration limit of the sweep (m/s²): amplitude ≤ a_max / ω².
    pub sweep_accel_max_m_s2: f64,
    /// Raised-cosine fade in and out of the sweep (s).
    pub fade_s: f64,
    /// Corner of an extra first-order low-pass on the block signal before the band-pass
    /// (rad/s); `None`: none. With it the reference's velocity is continuous.
    pub block_lowpass_rad_s: Option<f64>,
}

/// An identification reference in legs of one direction: a triangle that crosses the travel
/// at a constant velocity, with the thesis' band-passed random block signal on top, so that
/// the slides reverse only at the triangle's turns (`ident::reversal` leaves those out).
///
/// `r(t) = fade(t) (p_tri(t) + e(t))`: `p_tri` runs between ±`amplitude_m`, leg after leg
/// at the velocities of `velocities_m_per_s` in turn (legs at several speeds separate
/// viscous from Coulomb friction), its velocity turning over `reversal_s` by a raised
/// cosine; `e` is the block signal (amplitude `block_amplitude_m_per_s`, clock
/// `block_clock_s`) through `s/(s+ω_c)²`, whose velocity swings by about
/// ±`block_amplitude_m_per_s` about the leg's: below the slowest leg's, so the direction
/// holds; `fade` is a raised cosine in and out over `fade_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct LegsSignal {
    /// Total duration (s).
    pub duration_s: f64,
    /// Velocities of the legs, in turn (m/s).
    pub velocities_m_per_s: Vec<f64>,
    /// The turns are at ±amplitude (m).
    pub amplitude_m: f64,
    /// Duration of a turn (s).
    pub reversal_s: f64,
    /// Amplitude of the excitation's block signal (m/s).
    pub block_amplitude_m_per_s: f64,
    /// Clock of the block signal (s).
    pub block_clock_s: f64,
    /// ω_c of the band-pass `s/(s+ω_c)²` (rad/s).
    pub omega_c_rad_s: f64,
    /// Raised-cosine fade in and out (s).
    pub fade_s: f64,
    /// Low-pass corner on the block signal with a second loop closed (rad/s); None: none.
    pub block_lowpass_two_loop_rad_s: Option<f64>,
}

/// The test signals (Fig. 4.3).
#[derive(Debug, Clone, PartialEq)]
pub struct TestSignals {
    /// Default duration (s).
    pub duration_s: f64,
    /// Raised-cosine start (s).
    pub ramp_s: f64,
    /// Sine amplitude (m).
    pub sine_amplitude_m: f64,
    /// Sine frequency (rad/s).
    pub sine_omega_rad_s: f64,
    /// Sweep start frequency (rad/s).
    pub sweep_from_rad_s: f64,
    /// Sweep end frequency (rad/s).
    pub sweep_to_rad_s: f64,
    /// Largest sweep amplitude (m).
    pub sweep_amplitude_m: f64,
    /// Acceleration limit of the sweep (m/s²).
    pub sweep_accel_max_m_s2: f64,
    /// Delay of the y reference behind the x reference in `follow` mode (s).
    pub y_delay_s: f64,
}

/// The y "var" motion of Table 5.1: `y_r = A sign(sin ωt) sqrt(|sin ωt|)`.
#[derive(Debug, Clone, PartialEq)]
pub struct YVar {
    /// Amplitude A (m).
    pub amplitude_m: f64,
    /// Frequency ω (rad/s).
    pub omega_rad_s: f64,
}

/// All reference-signal parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSettings {
    /// Identification of x.
    pub ident_x: IdentSignal,
    /// Identification of y.
    pub ident_y: IdentSignal,
    /// Identification of x with a second loop closed (iterations ≥ 2); `None`: `ident_x`.
    pub ident_x_two_loop: Option<IdentSignal>,
    /// Identification of y with a second loop closed; `None`: `ident_y`.
    pub ident_y_two_loop: Option<IdentSignal>,
    /// Identification of x in legs of one direction (signal `legs`), if defined.
    pub ident_x_legs: Option<LegsSignal>,
    /// Identification of y in legs of one direction, if defined.
    pub ident_y_legs: Option<LegsSignal>,
    /// Tests.
    pub test: TestSignals,
    /// The y "var" motion.
    pub y_var: YVar,
}

/// The whole plant file, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    /// Sample period T of the first loop and the camera (s).
    pub sample_time_s: f64,
    /// The torsion springs of Table 5.1 (N/m), numbered 1, 2, … in this order.
    pub springs_n_per_m: Vec<f64>,
    /// Coulomb friction on (true) or off.
    pub friction: bool,
    /// x axis.
    pub x: XAxis,
    /// y axis.
    pub y: YAxis,
    /// Camera.
    pub sensor: Sensor,
    /// Encoders.
    pub encoders: Encoders,
    /// First-loop controller.
    pub first_loop: FirstLoop,
    /// Integration step choice.
    pub integrator: IntegratorSettings,
    /// Reference signals.
    pub signals: SignalSettings,
}

impl Plant {
    /// The stiffness of spring `number` (1-based, Table 5.1), if it exists.
    pub fn spring(&self, number: usize) -> Option<f64> {
        number.checked_sub(1).and_then(|i| self.springs_n_per_m.get(i)).copied()
    }

    /// Lever fraction `λ(y) = 0.5 − y / L_b` (0 at slide 1, 1 at slide 2).
    pub fn lambda(&self, y_m: f64) -> f64 {
        0.5 - y_m / self.x.beam_length_m
    }
}
