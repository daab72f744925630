//! The `plant` artifact: every number of the simulated XY-table (plant-model.md), strictly
//! read and validated into [`crate::sim::plant::Plant`].
//!
//! Every value is checked (masses, stiffnesses and limits positive, ratios in range), and an
//! error names the file and the field path, e.g. `xytable.json: .x.m_motor_kg: expected a
//! positive mass in kg, found 0`.

use crate::error::{Error, InputError, Result};
use crate::io::artifact::{read_artifact, Provenance};
use crate::sim::plant::{
    Encoders, FirstLoop, FrictionCompensation, IdentSignal, IntegratorSettings, LegsSignal, PdAxis,
    Plant, Sensor, SignalSettings, TestSignals, XAxis, YAxis, YVar, DEFAULT_ENCODER_QUANTISATION_M,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Longest camera latency accepted (s): a frame delayed by a second is beyond any camera
/// that closes a position loop (the thesis' camera delivers one sample late, 10 ms), and
/// the first loop, with a bandwidth of a few rad/s, would be unstable long before.
pub const MAX_LATENCY_S: f64 = 1.0;

/// Largest camera step and noise (m): the designs are judged on tracking errors of a few
/// millimetres (thesis: 0.14 mm steps), which a camera coarser than a centimetre cannot see.
pub const MAX_SENSOR_ERROR_M: f64 = 0.01;

const SENSOR_WHY: &str = "a camera coarser than a centimetre cannot measure the tracking \
                          errors of a few mm the designs are judged on";

/// Largest encoder step (m): the encoders are there to see the shaft's torsion and the
/// belts' stretch, 0.1–5 mm at the forces of the first loop (a few hundred N against
/// 4.6–25 kN/m); an encoder coarser than a millimetre sees none of it.
pub const MAX_ENCODER_STEP_M: f64 = 1e-3;

/// Schema versions of `plant` this build reads.
pub const PLANT_VERSIONS: &[u32] = &[1];

/// x axis on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct XAxisWire {
    pub m_motor_kg: f64,
    pub m_shaft_left_kg: f64,
    pub m_slide1_kg: f64,
    pub m_slide2_kg: f64,
    pub m_beam_kg: f64,
    pub m_end_effector_kg: f64,
    pub beam_length_m: f64,
    pub damping_ratio: f64,
    pub damping_mass_torsion_kg: f64,
    pub damping_mass_belt_left_kg: f64,
    pub damping_mass_belt_right_kg: f64,
    /// `null` = stiff belts (three-body model).
    pub k_belt_n_per_m: Option<f64>,
    pub friction_mean_n: [f64; 2],
    pub friction_ripple: f64,
    pub friction_ripple_period_m: f64,
    pub force_limit_n: f64,
}

/// y axis on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct YAxisWire {
    pub m_pulley_kg: f64,
    pub m_end_effector_kg: f64,
    pub k_belt_n_per_m: f64,
    pub damping_ratio: f64,
    pub friction_mean_n: f64,
    pub friction_ripple: f64,
    pub friction_ripple_period_m: f64,
    pub force_limit_n: f64,
    pub range_m: f64,
}

/// Sensor on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct SensorWire {
    pub quantisation_m: f64,
    pub quantise: bool,
    pub latency_samples: usize,
    pub noise_std_m: f64,
    pub noise: bool,
}

/// The encoders on the wire (plant-model.md, "Measurement and actuation"); every field may
/// be left out, and so may the whole object: on, rounding to 1e-5 m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncodersWire {
    /// Whether the encoders are read (the columns `enc_r_x`, `enc_l_x`, `enc_y`); default true.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Their resolution (m of belt travel); default 1e-5.
    #[serde(default = "default_encoder_step")]
    pub quantisation_m: f64,
    /// Whether the readings are rounded to it; default true.
    #[serde(default = "yes")]
    pub quantise: bool,
}

fn yes() -> bool {
    true
}

fn default_encoder_step() -> f64 {
    DEFAULT_ENCODER_QUANTISATION_M
}

impl EncodersWire {
    fn to_domain(&self) -> Result<Encoders, InputError> {
        Ok(Encoders {
            enabled: self.enabled,
            quantisation_m: check(
                ".encoders.quantisation_m",
                self.quantisation_m,
                self.quantisation_m > 0.0 && self.quantisation_m <= MAX_ENCODER_STEP_M,
                &format!(
                    "a positive step in m of at most {MAX_ENCODER_STEP_M} m (the encoders \
                     measure the shaft's torsion and the belts' stretch, 0.1–5 mm)"
                ),
            )?,
            quantise: self.quantise,
        })
    }
}

/// One first-loop axis on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct PdAxisWire {
    pub mass_kg: f64,
    pub omega0_rad_s: f64,
    pub beta: f64,
    pub friction_compensation_n: f64,
    /// The motor encoder's weight α in the measured position (absent: 0, the camera alone).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub encoder_weight: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// First loop on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct FirstLoopWire {
    pub x: PdAxisWire,
    pub y: PdAxisWire,
}

/// Integrator settings on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct IntegratorWire {
    pub max_omega_h: f64,
    pub min_substeps: usize,
}

/// Identification signal on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct IdentSignalWire {
    pub duration_s: f64,
    pub block_part_s: f64,
    pub block_amplitude_m_per_s: f64,
    pub block_clock_s: f64,
    pub omega_c_rad_s: f64,
    pub sweep_from_rad_s: f64,
    pub sweep_to_rad_s: f64,
    pub sweep_amplitude_m: f64,
    pub sweep_accel_max_m_s2: f64,
    pub fade_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block_lowpass_rad_s: Option<f64>,
}

/// Legs identification signal on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct LegsSignalWire {
    pub duration_s: f64,
    pub velocities_m_per_s: Vec<f64>,
    pub amplitude_m: f64,
    pub reversal_s: f64,
    pub block_amplitude_m_per_s: f64,
    pub block_clock_s: f64,
    pub omega_c_rad_s: f64,
    pub fade_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block_lowpass_two_loop_rad_s: Option<f64>,
}

impl LegsSignalWire {
    fn to_domain(&self, name: &str) -> Result<LegsSignal, InputError> {
        let f = |field: &str| format!(".signals.{name}.{field}");
        let pos = |field: &str, v: f64, what: &str| positive(&f(field), v, what);
        if self.velocities_m_per_s.is_empty() || self.velocities_m_per_s.len() > 100 {
            return Err(InputError::new(format!(
                "expected 1 … 100 leg velocities, found {}",
                self.velocities_m_per_s.len()
            ))
            .field(f("velocities_m_per_s")));
        }
        let mut velocities = Vec::with_capacity(self.velocities_m_per_s.len());
        for (i, &v) in self.velocities_m_per_s.iter().enumerate() {
            velocities.push(pos(&format!("velocities_m_per_s[{i}]"), v, "velocity in m/s")?);
        }
        let slowest = velocities.iter().copied().fold(f64::INFINITY, f64::min);
        let s = LegsSignal {
            duration_s: pos("duration_s", self.duration_s, "duration in s")?,
            velocities_m_per_s: velocities,
            amplitude_m: pos("amplitude_m", self.amplitude_m, "length in m")?,
            reversal_s: pos("reversal_s", self.reversal_s, "duration in s")?,
            block_amplitude_m_per_s: nonneg(
                &f("block_amplitude_m_per_s"),
                self.block_amplitude_m_per_s,
                "velocity in m/s",
            )?,
            block_clock_s: pos("block_clock_s", self.block_clock_s, "duration in s")?,
            omega_c_rad_s: pos("omega_c_rad_s", self.omega_c_rad_s, "frequency in rad/s")?,
            fade_s: nonneg(&f("fade_s"), self.fade_s, "duration in s")?,
            block_lowpass_two_loop_rad_s: match self.block_lowpass_two_loop_rad_s {
                Some(w) => Some(pos("block_lowpass_two_loop_rad_s", w, "frequency in rad/s")?),
                None => None,
            },
        };
        check(
            &f("block_amplitude_m_per_s"),
            s.block_amplitude_m_per_s,
            s.block_amplitude_m_per_s < slowest,
            &format!(
                "below the slowest leg velocity {slowest} m/s (the excitation must not reverse the legs)"
            ),
        )?;
        Ok(s)
    }
}

/// Test signals on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct TestSignalsWire {
    pub duration_s: f64,
    pub ramp_s: f64,
    pub sine_amplitude_m: f64,
    pub sine_omega_rad_s: f64,
    pub sweep_from_rad_s: f64,
    pub sweep_to_rad_s: f64,
    pub sweep_amplitude_m: f64,
    pub sweep_accel_max_m_s2: f64,
    pub y_delay_s: f64,
}

/// The y "var" motion on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct YVarWire {
    pub amplitude_m: f64,
    pub omega_rad_s: f64,
}

/// Signals on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct SignalsWire {
    pub ident_x: IdentSignalWire,
    pub ident_y: IdentSignalWire,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ident_x_two_loop: Option<IdentSignalWire>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ident_y_two_loop: Option<IdentSignalWire>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ident_x_legs: Option<LegsSignalWire>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ident_y_legs: Option<LegsSignalWire>,
    pub test: TestSignalsWire,
    pub y_var: YVarWire,
}

/// The `plant` artifact as it is in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantWire {
    /// Always `"plant"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Sample period T (s).
    pub sample_time_s: f64,
    /// The springs of Table 5.1 in kN/m, numbered 1, 2, … in this order.
    pub springs_kn_per_m: Vec<f64>,
    /// Coulomb friction on or off.
    pub friction: bool,
    /// x axis.
    pub x: XAxisWire,
    /// y axis.
    pub y: YAxisWire,
    /// Camera.
    pub sensor: SensorWire,
    /// Encoders; absent: on, at the default resolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoders: Option<EncodersWire>,
    /// First-loop controller.
    pub first_loop: FirstLoopWire,
    /// Integration step choice.
    pub integrator: IntegratorWire,
    /// Reference signals.
    pub signals: SignalsWire,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// Checks `v` against a predicate, naming the field and the expectation.
fn check(field: &str, v: f64, ok: bool, expected: &str) -> Result<f64, InputError> {
    if v.is_finite() && ok {
        Ok(v)
    } else {
        Err(InputError::new(format!("expected {expected}, found {v}")).field(field.to_string()))
    }
}

/// The camera's latency, at most [`MAX_LATENCY_S`].
fn latency(samples: usize, dt: f64) -> Result<usize, InputError> {
    let s = samples as f64 * dt;
    if s <= MAX_LATENCY_S {
        return Ok(samples);
    }
    Err(InputError::new(format!(
        "expected a frame latency of at most {MAX_LATENCY_S} s ({} samples at the plant's \
         sample time {dt} s): a camera that late cannot close a position loop; found \
         {samples} samples ({s} s)",
        (MAX_LATENCY_S / dt).floor()
    ))
    .field(".sensor.latency_samples"))
}

fn positive(field: &str, v: f64, what: &str) -> Result<f64, InputError> {
    check(field, v, v > 0.0, &format!("a positive {what}"))
}

fn nonneg(field: &str, v: f64, what: &str) -> Result<f64, InputError> {
    check(field, v, v >= 0.0, &format!("a non-negative {what}"))
}

fn fraction(field: &str, v: f64) -> Result<f64, InputError> {
    check(field, v, (0.0..1.0).contains(&v), "a fraction in [0, 1)")
}

impl XAxisWire {
    fn to_domain(&self) -> Result<XAxis, InputError> {
        let f = |name: &str| format!(".x.{name}");
        let mass = |name: &str, v: f64| positive(&f(name), v, "mass in kg");
        Ok(XAxis {
            m_motor_kg: mass("m_motor_kg", self.m_motor_kg)?,
            m_shaft_left_kg: mass("m_shaft_left_kg", self.m_shaft_left_kg)?,
            m_slide1_kg: mass("m_slide1_kg", self.m_slide1_kg)?,
            m_slide2_kg: mass("m_slide2_kg", self.m_slide2_kg)?,
            m_beam_kg: mass("m_beam_kg", self.m_beam_kg)?,
            m_end_effector_kg: mass("m_end_effector_kg", self.m_end_effector_kg)?,
            beam_length_m: positive(&f("beam_length_m"), self.beam_length_m, "length in m")?,
            damping_ratio: nonneg(&f("damping_ratio"), self.damping_ratio, "damping ratio")?,
            damping_mass_torsion_kg: mass("damping_mass_torsion_kg", self.damping_mass_torsion_kg)?,
            damping_mass_belt_left_kg: mass(
                "damping_mass_belt_left_kg",
                self.damping_mass_belt_left_kg,
            )?,
            damping_mass_belt_right_kg: mass(
                "damping_mass_belt_right_kg",
                self.damping_mass_belt_right_kg,
            )?,
            k_belt_n_per_m: match self.k_belt_n_per_m {
                Some(k) => Some(positive(&f("k_belt_n_per_m"), k, "stiffness in N/m or null")?),
                None => None,
            },
            friction_mean_n: [
                nonneg(".x.friction_mean_n[0]", self.friction_mean_n[0], "force in N")?,
                nonneg(".x.friction_mean_n[1]", self.friction_mean_n[1], "force in N")?,
            ],
            friction_ripple: fraction(&f("friction_ripple"), self.friction_ripple)?,
            friction_ripple_period_m: positive(
                &f("friction_ripple_period_m"),
                self.friction_ripple_period_m,
                "length in m",
            )?,
            force_limit_n: positive(&f("force_limit_n"), self.force_limit_n, "force in N")?,
        })
    }
}

impl YAxisWire {
    fn to_domain(&self) -> Result<YAxis, InputError> {
        let f = |name: &str| format!(".y.{name}");
        let mass = |name: &str, v: f64| positive(&f(name), v, "mass in kg");
        Ok(YAxis {
            m_pulley_kg: mass("m_pulley_kg", self.m_pulley_kg)?,
            m_end_effector_kg: mass("m_end_effector_kg", self.m_end_effector_kg)?,
            k_belt_n_per_m: positive(&f("k_belt_n_per_m"), self.k_belt_n_per_m, "stiffness")?,
            damping_ratio: nonneg(&f("damping_ratio"), self.damping_ratio, "damping ratio")?,
            friction_mean_n: nonneg(&f("friction_mean_n"), self.friction_mean_n, "force in N")?,
            friction_ripple: fraction(&f("friction_ripple"), self.friction_ripple)?,
            friction_ripple_period_m: positive(
                &f("friction_ripple_period_m"),
                self.friction_ripple_period_m,
                "length in m",
            )?,
            force_limit_n: positive(&f("force_limit_n"), self.force_limit_n, "force in N")?,
            range_m: positive(&f("range_m"), self.range_m, "length in m")?,
        })
    }
}

impl PdAxisWire {
    fn to_domain(&self, axis: &str) -> Result<PdAxis, InputError> {
        let f = |name: &str| format!(".first_loop.{axis}.{name}");
        Ok(PdAxis {
            mass_kg: positive(&f("mass_kg"), self.mass_kg, "mass in kg")?,
            omega0_rad_s: positive(&f("omega0_rad_s"), self.omega0_rad_s, "frequency in rad/s")?,
            beta: positive(&f("beta"), self.beta, "damping factor")?,
            compensation: FrictionCompensation::constant(nonneg(
                &f("friction_compensation_n"),
                self.friction_compensation_n,
                "force in N",
            )?),
            encoder_weight: check(
                &f("encoder_weight"),
                self.encoder_weight,
                (0.0..=1.0).contains(&self.encoder_weight),
                "a weight in [0, 1]",
            )?,
        })
    }
}

impl IdentSignalWire {
    fn to_domain(&self, name: &str) -> Result<IdentSignal, InputError> {
        let f = |field: &str| format!(".signals.{name}.{field}");
        let pos = |field: &str, v: f64, what: &str| positive(&f(field), v, what);
        let s = IdentSignal {
            duration_s: pos("duration_s", self.duration_s, "duration in s")?,
            block_part_s: nonneg(&f("block_part_s"), self.block_part_s, "duration in s")?,
            block_amplitude_m_per_s: nonneg(
                &f("block_amplitude_m_per_s"),
                self.block_amplitude_m_per_s,
                "velocity in m/s",
            )?,
            block_clock_s: pos("block_clock_s", self.block_clock_s, "duration in s")?,
            omega_c_rad_s: pos("omega_c_rad_s", self.omega_c_rad_s, "frequency in rad/s")?,
            sweep_from_rad_s: pos("sweep_from_rad_s", self.sweep_from_rad_s, "frequency")?,
            sweep_to_rad_s: pos("sweep_to_rad_s", self.sweep_to_rad_s, "frequency")?,
            sweep_amplitude_m: nonneg(&f("sweep_amplitude_m"), self.sweep_amplitude_m, "length")?,
            sweep_accel_max_m_s2: pos(
                "sweep_accel_max_m_s2",
                self.sweep_accel_max_m_s2,
                "acceleration",
            )?,
            fade_s: nonneg(&f("fade_s"), self.fade_s, "duration in s")?,
            block_lowpass_rad_s: match self.block_lowpass_rad_s {
                Some(w) => Some(pos("block_lowpass_rad_s", w, "frequency in rad/s")?),
                None => None,
            },
        };
        check(
            &f("block_part_s"),
            s.block_part_s,
            s.block_part_s <= s.duration_s,
            &format!("at most duration_s = {}", s.duration_s),
        )?;
        Ok(s)
    }
}

impl TestSignalsWire {
    fn to_domain(&self) -> Result<TestSignals, InputError> {
        let f = |field: &str| format!(".signals.test.{field}");
        Ok(TestSignals {
            duration_s: positive(&f("duration_s"), self.duration_s, "duration in s")?,
            ramp_s: nonneg(&f("ramp_s"), self.ramp_s, "duration in s")?,
            sine_amplitude_m: nonneg(&f("sine_amplitude_m"), self.sine_amplitude_m, "length")?,
            sine_omega_rad_s: positive(&f("sine_omega_rad_s"), self.sine_omega_rad_s, "frequency")?,
            sweep_from_rad_s: positive(&f("sweep_from_rad_s"), self.sweep_from_rad_s, "frequency")?,
            sweep_to_rad_s: positive(&f("sweep_to_rad_s"), self.sweep_to_rad_s, "frequency")?,
            sweep_amplitude_m: nonneg(&f("sweep_amplitude_m"), self.sweep_amplitude_m, "length")?,
            sweep_accel_max_m_s2: positive(
                &f("sweep_accel_max_m_s2"),
                self.sweep_accel_max_m_s2,
                "acceleration",
            )?,
            y_delay_s: nonneg(&f("y_delay_s"), self.y_delay_s, "duration in s")?,
        })
    }
}

impl PlantWire {
    /// The validated domain plant.
    pub fn to_plant(&self) -> Result<Plant, InputError> {
        let sample_time_s = positive(".sample_time_s", self.sample_time_s, "sample time in s")?;
        if self.springs_kn_per_m.is_empty() {
            return Err(InputError::new("expected at least one spring").field(".springs_kn_per_m"));
        }
        let mut springs = Vec::with_capacity(self.springs_kn_per_m.len());
        for (i, &k) in self.springs_kn_per_m.iter().enumerate() {
            let max_kn = crate::sim::experiment::MAX_STIFFNESS_N_PER_M / 1e3;
            let field = format!(".springs_kn_per_m[{i}]");
            springs.push(
                check(
                    &field,
                    k,
                    k > 0.0 && k <= max_kn,
                    "a positive stiffness of at most 1e7 kN/m",
                )? * 1e3,
            );
        }
        let s = &self.sensor;
        let sensor = Sensor {
            quantisation_m: check(
                ".sensor.quantisation_m",
                s.quantisation_m,
                s.quantisation_m > 0.0 && s.quantisation_m <= MAX_SENSOR_ERROR_M,
                &format!("a positive step in m of at most {MAX_SENSOR_ERROR_M} m ({SENSOR_WHY})"),
            )?,
            quantise: s.quantise,
            latency_samples: latency(s.latency_samples, sample_time_s)?,
            noise_std_m: check(
                ".sensor.noise_std_m",
                s.noise_std_m,
                (0.0..=MAX_SENSOR_ERROR_M).contains(&s.noise_std_m),
                &format!("a standard deviation in m in [0, {MAX_SENSOR_ERROR_M}] ({SENSOR_WHY})"),
            )?,
            noise: s.noise,
        };
        let integrator = IntegratorSettings {
            max_omega_h: check(
                ".integrator.max_omega_h",
                self.integrator.max_omega_h,
                self.integrator.max_omega_h > 0.0 && self.integrator.max_omega_h <= 2.0,
                "ω·h in (0, 2]",
            )?,
            min_substeps: self.integrator.min_substeps.max(1),
        };
        let v = &self.signals.y_var;
        let plant = Plant {
            sample_time_s,
            springs_n_per_m: springs,
            friction: self.friction,
            x: self.x.to_domain()?,
            y: self.y.to_domain()?,
            sensor,
            encoders: match &self.encoders {
                Some(w) => w.to_domain()?,
                None => Encoders::default(),
            },
            first_loop: FirstLoop {
                x: self.first_loop.x.to_domain("x")?,
                y: self.first_loop.y.to_domain("y")?,
            },
            integrator,
            signals: SignalSettings {
                ident_x: self.signals.ident_x.to_domain("ident_x")?,
                ident_y: self.signals.ident_y.to_domain("ident_y")?,
                ident_x_two_loop: match &self.signals.ident_x_two_loop {
                    Some(w) => Some(w.to_domain("ident_x_two_loop")?),
                    None => None,
                },
                ident_y_two_loop: match &self.signals.ident_y_two_loop {
                    Some(w) => Some(w.to_domain("ident_y_two_loop")?),
                    None => None,
                },
                ident_x_legs: match &self.signals.ident_x_legs {
                    Some(w) => Some(w.to_domain("ident_x_legs")?),
                    None => None,
                },
                ident_y_legs: match &self.signals.ident_y_legs {
                    Some(w) => Some(w.to_domain("ident_y_legs")?),
                    None => None,
                },
                test: self.signals.test.to_domain()?,
                y_var: YVar {
                    amplitude_m: nonneg(".signals.y_var.amplitude_m", v.amplitude_m, "length")?,
                    omega_rad_s: positive(
                        ".signals.y_var.omega_rad_s",
                        v.omega_rad_s,
                        "frequency",
                    )?,
                },
            },
        };
        for (axis, pd) in [("x", &plant.first_loop.x), ("y", &plant.first_loop.y)] {
            if pd.encoder_weight != 0.0 && !plant.encoders.enabled {
                return Err(InputError::new(format!(
                    "the first loop blends the motor encoder in at weight {}, but the plant's \
                     encoders are off (.encoders.enabled): switch them on, or set the weight to 0",
                    pd.encoder_weight
                ))
                .field(format!(".first_loop.{axis}.encoder_weight")));
            }
        }
        let longest = crate::sim::experiment::MAX_SAMPLES as f64 * sample_time_s;
        for (field, d) in [
            (".signals.ident_x.duration_s", plant.signals.ident_x.duration_s),
            (".signals.ident_y.duration_s", plant.signals.ident_y.duration_s),
            (".signals.test.duration_s", plant.signals.test.duration_s),
        ] {
            if d > longest {
                return Err(InputError::new(format!(
                    "expected at most 1e7 samples ({longest} s), found {d} s"
                ))
                .field(field));
            }
        }
        for (name, legs) in [
            ("ident_x_legs", &plant.signals.ident_x_legs),
            ("ident_y_legs", &plant.signals.ident_y_legs),
        ] {
            if let Some(l) = legs {
                if l.duration_s > longest {
                    return Err(InputError::new(format!(
                        "expected at most 1e7 samples ({longest} s), found {} s",
                        l.duration_s
                    ))
                    .field(format!(".signals.{name}.duration_s")));
                }
            }
        }
        if let Some(l) = &plant.signals.ident_y_legs {
            if l.amplitude_m >= plant.y.range_m {
                return Err(InputError::new(format!(
                    "expected less than the y range {} m (the excitation rides on the legs), found {}",
                    plant.y.range_m, l.amplitude_m
                ))
                .field(".signals.ident_y_legs.amplitude_m"));
            }
        }
        if plant.signals.y_var.amplitude_m > plant.y.range_m {
            return Err(InputError::new(format!(
                "expected at most the y range {} m, found {}",
                plant.y.range_m, plant.signals.y_var.amplitude_m
            ))
            .field(".signals.y_var.amplitude_m"));
        }
        for (name, two, one) in [
            ("ident_x_two_loop", &plant.signals.ident_x_two_loop, &plant.signals.ident_x),
            ("ident_y_two_loop", &plant.signals.ident_y_two_loop, &plant.signals.ident_y),
        ] {
            if let Some(two) = two {
                // A campaign's run length is the axis' identification duration.
                if two.duration_s != one.duration_s {
                    return Err(InputError::new(format!(
                        "expected the duration of the one-loop signal, {} s, found {} s",
                        one.duration_s, two.duration_s
                    ))
                    .field(format!(".signals.{name}.duration_s")));
                }
            }
        }
        if plant.y.range_m >= plant.x.beam_length_m / 2.0 {
            return Err(InputError::new(format!(
                "expected less than half the beam length ({} m), found {}",
                plant.x.beam_length_m / 2.0,
                plant.y.range_m
            ))
            .field(".y.range_m"));
        }
        Ok(plant)
    }
}

/// Reads and validates a `plant` file; returns the plant and the file's bytes (for hashes).
pub fn read_plant(path: &Path) -> Result<(Plant, Vec<u8>)> {
    let (wire, bytes): (PlantWire, _) = read_artifact(path, "plant", PLANT_VERSIONS)?;
    let plant = wire.to_plant().map_err(|e| Error::from(e.in_file(path)))?;
    Ok((plant, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::artifact::{from_value_with_path, parse_artifact_value};

    const EXAMPLE: &str =
        include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/xytable.json"));

    fn parse(text: &str) -> Result<Plant, InputError> {
        let v = parse_artifact_value(text.as_bytes(), "plant", PLANT_VERSIONS)?;
        let w: PlantWire = from_value_with_path(v)?;
        w.to_plant()
    }

    fn edit(f: impl FnOnce(&mut serde_json::Value)) -> String {
        let mut v: serde_json::Value = serde_json::from_str(EXAMPLE).unwrap();
        f(&mut v);
        v.to_string()
    }

    /// A first loop's motor encoder weight: absent is 0 (the thesis' loop), a weight in
    /// [0, 1] is kept, one outside is refused naming the field, and a weight with the
    /// encoders off is refused naming it and the switch.
    #[test]
    fn the_first_loops_encoder_weight_is_checked() {
        assert_eq!(parse(EXAMPLE).unwrap().first_loop.x.encoder_weight, 0.0);
        let p = parse(&edit(|v| v["first_loop"]["x"]["encoder_weight"] = 0.4.into())).unwrap();
        assert_eq!((p.first_loop.x.encoder_weight, p.first_loop.y.encoder_weight), (0.4, 0.0));
        let e = parse(&edit(|v| v["first_loop"]["y"]["encoder_weight"] = 1.5.into())).unwrap_err();
        let text = e.to_string();
        assert!(text.contains(".first_loop.y.encoder_weight") && text.contains("1.5"), "{text}");
        let e = parse(&edit(|v| {
            v["first_loop"]["x"]["encoder_weight"] = 0.4.into();
            v["encoders"] = serde_json::json!({"enabled": false});
        }))
        .unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains(".first_loop.x.encoder_weight") && text.contains(".encoders.enabled"),
            "{text}"
        );
    }

    #[test]
    fn the_example_holds_the_numbers_of_plant_model_md() {
        let p = parse(EXAMPLE).unwrap();
        assert_eq!(p.springs_n_per_m.len(), 7);
        assert_eq!(p.spring(1), Some(2_135_500.0));
        assert_eq!(p.spring(7), Some(4_600.0));
        assert_eq!(p.spring(8), None);
        assert_eq!(p.x.force_limit_n, 246.0);
        assert_eq!(p.y.force_limit_n, 41.0);
        assert_eq!(p.x.friction_mean_n[0] + p.x.friction_mean_n[1], 35.0);
        assert_eq!(p.sensor.quantisation_m, 0.14e-3);
        assert_eq!(p.first_loop.x.p(), 40.0 * 9.0);
        assert!((p.first_loop.y.d() - 2.0 * 0.7 * 4.0 * 20.0).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_the_field() {
        let e = parse(&edit(|v| v["x"]["m_motor_kg"] = 0.0.into())).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".x.m_motor_kg"), "{e}");
        let e = parse(&edit(|v| v["y"]["m_end_effector_kg"] = (-2.3).into())).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".y.m_end_effector_kg"), "{e}");
        let e = parse(&edit(|v| v["springs_kn_per_m"][3] = (-1.0).into())).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".springs_kn_per_m[3]"), "{e}");
        let e = parse(&edit(|v| v["sensor"]["colour"] = 1.into())).unwrap_err();
        assert!(e.message.contains("colour"), "{e}");
    }
}
