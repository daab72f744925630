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
//! ripple and the ramp v_r are 0.
//!
//! References: thesis section 4.2, eq. 4.2–4.5; plant-model.md ("The first-loop controller").

use crate::sim::plant::{FrictionCompensation, PdAxis};

/// One axis of the first loop with its memory of the previous sample.
#[derive(Debug, Clone)]
pub struct FirstLoopAxis {
    p: f64,
    d: f64,
    w_c: Option<FrictionCompensation>,
    f_max: f64,
    dt: f64,
    prev_u: f64,
    prev_pm: f64,
}

/// One sample's output of the first loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstLoopOutput {
    /// The PD part `P (u − p_m) + D (ṙ − v_m)` (N).
    pub f_pd: f64,
    /// The force applied, after compensation and clipping (N).
    pub force: f64,
    /// Whether the force was clipped.
    pub clipped: bool,
    /// The friction compensation `W_c sign(v_m)` used (N).
    pub compensation: f64,
}

impl FirstLoopAxis {
    /// A first loop at rest at reference `initial_u`, having measured `initial_m` (the
    /// camera's frame of the rest position, so that the first sample sees no velocity).
    /// `with_compensation = false` leaves out `W_c sign(v_m)` (the friction-free plant).
    pub fn new(
        pd: &PdAxis,
        f_max: f64,
        dt: f64,
        initial_u: f64,
        initial_m: f64,
        with_compensation: bool,
    ) -> Self {
        FirstLoopAxis {
            p: pd.p(),
            d: pd.d(),
            w_c: with_compensation.then(|| pd.compensation.clone()),
            f_max,
            dt,
            prev_u: initial_u,
            prev_pm: initial_m,
        }
    }

    /// The force for reference `u` and measurement `p_m` at this sample; advances the memory.
    pub fn update(&mut self, u: f64, p_m: f64) -> FirstLoopOutput {
        let v_m = (p_m - self.prev_pm) / self.dt;
        let r_dot = (u - self.prev_u) / self.dt;
        let f_pd = self.p * (u - p_m) + self.d * (r_dot - v_m);
        let compensation = self.w_c.as_ref().map_or(0.0, |w| w.force(p_m, v_m));
        let raw = compensation + f_pd;
        let force = raw.clamp(-self.f_max, self.f_max);
        self.prev_u = u;
        self.prev_pm = p_m;
        FirstLoopOutput { f_pd, force, clipped: force != raw, compensation }
    }

    /// The reference that would have produced exactly `out.force` at the last update
    /// (the realisable reference of Hanus' conditioning); replaces the memory of the
    /// previous reference with it, so the first loop continues as if it had received it.
    pub fn realisable_reference(&mut self, out: &FirstLoopOutput) -> f64 {
        // F_PD is affine in u with slope P + D/T (the measurement terms are fixed), so the
        // reference giving compensation + F_PD = force differs from the one sent by
        // (force − compensation − F_PD) / (P + D/T).
        let gain = self.p + self.d / self.dt;
        let u_real = self.prev_u + (out.force - out.compensation - out.f_pd) / gain;
        self.prev_u = u_real;
        u_real
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pd() -> PdAxis {
        PdAxis {
            mass_kg: 40.0,
            omega0_rad_s: 3.0,
            beta: 0.7,
            compensation: FrictionCompensation::constant(30.0),
        }
    }

    #[test]
    fn pd_law_of_eq_4_5() {
        let mut fl = FirstLoopAxis::new(&pd(), 246.0, 0.01, 0.0, 0.0, true);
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

    #[test]
    fn the_realisable_reference_reproduces_the_clipped_force() {
        let mut fl = FirstLoopAxis::new(&pd(), 246.0, 0.01, 0.0, 0.0, true);
        fl.update(0.0, 0.0);
        let o = fl.update(0.5, 0.001);
        assert!(o.clipped);
        let mut again = FirstLoopAxis::new(&pd(), 246.0, 0.01, 0.0, 0.0, true);
        again.update(0.0, 0.0);
        let u_real = fl.realisable_reference(&o);
        let o2 = again.update(u_real, 0.001);
        assert!(!o2.clipped || (o2.force - o.force).abs() < 1e-9);
        assert!((o2.compensation + o2.f_pd - o.force).abs() < 1e-9, "{o2:?} vs {o:?}");
    }
}
