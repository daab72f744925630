//! The first-loop controller of eq. 4.5: PD on the measured position with Coulomb friction
//! compensation, clipped to the motor's limit.
//!
//! Purpose: at each sample k (period T),
//! ```text
//!     v_m = (p_m[k] − p_m[k−1]) / T,   ṙ = (u[k] − u[k−1]) / T,
//!     F_PD = P (u − p_m) + D (ṙ − v_m),   F = clip(C(p_m, v_m) + F_PD, ±F_max)
//! ```
//! with `P = m ω0²`, `D = 2 β m ω0`; F is held over the sample (ZOH). The compensation
//! `C(p, v) = W_c(p) sat(v / v_r)`, `W_c(p) = level (1 + ripple sin(2π p/period + phase))`
//! ([`FrictionCompensation`]), is the thesis' `W_c sign(v_m)` (`sign(0) = 0`) when the
//! ripple and the ramp v_r are 0. The arithmetic is [`crate::control::kernel::step`]'s; this
//! file holds the plant file's description of the loop and turns it into the kernel's
//! numbers.
//!
//! References: thesis section 4.2, eq. 4.2–4.5; plant-model.md ("The first-loop controller").

pub use crate::control::kernel::{FirstLoopParams, FrictionCompensation};

/// One axis of the first-loop controller (eq. 4.5).
#[derive(Debug, Clone, PartialEq)]
pub struct PdAxis {
    /// Effective mass m of the design model (kg).
    pub mass_kg: f64,
    /// Natural frequency ω0 (rad/s).
    pub omega0_rad_s: f64,
    /// Damping factor β.
    pub beta: f64,
    /// The friction compensation `W_c(p_m) sign(v_m)` (the thesis: a constant W_c).
    pub compensation: FrictionCompensation,
    /// The weight α of the axis' motor encoder in the measured position,
    /// `p_m = (1 − α) camera + α encoder` (0: the camera alone, the thesis' first loop; the
    /// thesis' recommendation after [Gerwen 1990], 0.4).
    pub encoder_weight: f64,
}

impl PdAxis {
    /// Proportional gain `P = m ω0²` (N/m).
    pub fn p(&self) -> f64 {
        self.mass_kg * self.omega0_rad_s * self.omega0_rad_s
    }
    /// Derivative gain `D = 2 β m ω0` (N s/m).
    pub fn d(&self) -> f64 {
        2.0 * self.beta * self.mass_kg * self.omega0_rad_s
    }

    /// The kernel's first loop with force limit `f_max` (N) and sample time `dt` (s);
    /// `with_compensation = false` leaves out the friction compensation (the friction-free
    /// plant).
    pub fn law(&self, f_max: f64, dt: f64, with_compensation: bool) -> FirstLoopParams {
        FirstLoopParams {
            p: self.p(),
            d: self.d(),
            compensation: with_compensation.then(|| self.compensation.clone()),
            f_max,
            dt,
            encoder_weight: self.encoder_weight,
        }
    }
}

impl FrictionCompensation {
    /// The thesis' constant compensation `level_n`.
    pub fn constant(level_n: f64) -> Self {
        FrictionCompensation {
            level_n,
            ripple: 0.0,
            period_m: 1.0,
            phase_rad: 0.0,
            ramp_m_per_s: 0.0,
        }
    }

    /// The compensation force at measured position `p_m` and velocity `v_m` (N).
    pub fn force(&self, p_m: f64, v_m: f64) -> f64 {
        self.force_with(p_m, v_m, f64::sin)
    }

    /// `W_c(p)` (N).
    pub fn at(&self, p_m: f64) -> f64 {
        self.level_at(p_m, f64::sin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::kernel::{self, LawParams, Memory, Sample};
    use crate::control::Axis;

    fn pd() -> PdAxis {
        PdAxis {
            mass_kg: 40.0,
            omega0_rad_s: 3.0,
            beta: 0.7,
            compensation: FrictionCompensation::constant(30.0),
            encoder_weight: 0.0,
        }
    }

    /// The first loop alone at rest at 0, inputs `[u, p_m]`.
    struct Alone(LawParams<'static>, Memory);
    impl Alone {
        fn new() -> Self {
            let law = LawParams {
                r_index: 0,
                m_index: 1,
                e_index: 1,
                first: pd().law(246.0, 0.01, true),
                second: None,
                anti_windup: true,
            };
            let mut mem = Memory::default();
            kernel::reset(&law, &mut mem, &mut [], &[0.0, 0.0]);
            Alone(law, mem)
        }
        fn update(&mut self, u: f64, p_m: f64) -> Sample {
            kernel::step(&self.0, &mut self.1, &mut [], &mut [], &[u, p_m], f64::sin)
        }
    }

    #[test]
    fn pd_law_of_eq_4_5() {
        let mut fl = Alone::new();
        // u = 1 mm, p_m = 0: F_PD = 360·1e-3 + 168·(0.1 − 0) = 17.16 N, v_m = 0 → no compensation.
        let o = fl.update(1e-3, 0.0);
        assert!((o.f_pd - 17.16).abs() < 1e-12, "{o:?}");
        assert_eq!((o.compensation, o.force, o.clipped), (0.0, o.f_pd, false));
        // The measurement moves: v_m = 0.014 m/s > 0 → +30 N.
        let o = fl.update(1e-3, 0.14e-3);
        assert_eq!(o.compensation, 30.0);
        // A big step clips.
        let o = fl.update(1.0, 0.14e-3);
        assert!(o.clipped && o.force == 246.0, "{o:?}");
    }

    /// With the motor encoder blended in at α = 0.4 the law reads `[r_x, x_m, enc_r_x]` and
    /// acts on `p_m = 0.6 x_m + 0.4 enc_r_x`: from rest at 0, u = 1 mm, x_m = 0,
    /// enc_r_x = 0.5 mm gives p_m = 0.2 mm, v_m = 0.02 m/s and
    /// F_PD = 360 (1e-3 − 2e-4) + 168 (0.1 − 0.02) = 13.728 N; the compensation follows the
    /// camera (still at rest: none), and switches on when the camera moves. A second loop
    /// that reads the encoder already is not given it twice.
    #[test]
    fn the_blended_law_reads_the_motor_encoder() {
        use crate::control::{AxisLaw, ControlLaw, SecondLoop};
        let blended = PdAxis { encoder_weight: 0.4, ..pd() };
        let mut law = AxisLaw::new(Axis::X, blended.law(246.0, 0.01, true), None);
        assert_eq!(law.inputs(), ["r_x", "x_m", "enc_r_x"]);
        law.reset(&[0.0, 0.0, 0.0]);
        let o = law.sample(&[1e-3, 0.0, 0.5e-3]);
        // 360·8e-4 + 168·0.08, each term's rounding ≤ ε of 13.7.
        assert!((o.f_pd - 13.728).abs() < 1e-13, "{o:?}");
        assert_eq!(o.compensation, 0.0);
        assert_eq!(law.sample(&[1e-3, 0.14e-3, 0.5e-3]).compensation, 30.0);
        let camera_only = AxisLaw::new(Axis::X, pd().law(246.0, 0.01, true), None);
        assert_eq!(camera_only.inputs(), ["r_x", "x_m"]);
        let sys = crate::lti::StateSpace::new(
            crate::linalg::Mat::from_element(1, 1, 0.5),
            crate::linalg::Mat::zeros(1, 3),
            crate::linalg::Mat::from_element(1, 1, 1.0),
            crate::linalg::Mat::from_row_slice(1, 3, &[1.0, -1.0, 0.0]),
            crate::lti::TimeBase::Discrete { dt: 0.01 },
        )
        .unwrap();
        let columns = ["r_x".to_string(), "x_m".to_string(), "enc_r_x".to_string()];
        let k = SecondLoop::with_inputs(&sys, 0.01, &columns, Axis::X).unwrap();
        let law = AxisLaw::new(Axis::X, blended.law(246.0, 0.01, true), Some(k));
        assert_eq!(law.inputs(), columns);
        assert_eq!(law.params().e_index, 2);
    }

    #[test]
    fn the_compensation_ramps_and_ripples() {
        let w = FrictionCompensation {
            level_n: 20.0,
            ripple: 0.1,
            period_m: 0.04,
            phase_rad: 0.5,
            ramp_m_per_s: 0.01,
        };
        // Half the ramp velocity: half of W_c(p) = 20 (1 + 0.1 sin(2π·0.01/0.04 + 0.5)).
        let expected = 0.5 * 20.0 * (1.0 + 0.1 * (std::f64::consts::FRAC_PI_2 + 0.5).sin());
        assert!((w.force(0.01, 0.005) - expected).abs() < 1e-12);
        assert_eq!(w.force(0.01, 0.0), 0.0);
        assert!((w.force(0.01, -1.0) + w.at(0.01)).abs() < 1e-15);
    }
}
