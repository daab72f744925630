//! The second loop: a discrete controller `u = Cpf r − Cfb a_m` around the first loop, held
//! between its samples, with Hanus' conditioning against windup when the first loop clips.
//!
//! Purpose: run `x_c⁺ = A x_c + B [r; a_m]`, `u = C x_c + D [r; a_m]` (n_c states, 2 inputs,
//! 1 output) at sample time `n·T` (n a positive integer, T the first loop's sample time),
//! holding u between its samples.
//!
//! Method (conditioning): when the first loop clips its force at a controller sample, the
//! force applied is the one the first loop would have produced from a realisable reference
//! `u_r`. The controller's state is then advanced with the realisable two-loop reference
//! `r_r = D_r⁻¹ (u_r − C x_c − D_a a_m)`, the one that would have produced `u_r`, instead of
//! r: `x_c⁺ = A x_c + B [r_r; a_m]`. This needs `D_r ≠ 0` (a controller with direct
//! feed-through from r); without it the controller runs unconditioned (and the caller
//! records a warning).
//!
//! References: R. Hanus, M. Kinnaert, J.-L. Henrotte, "Conditioning technique, a general
//! anti-windup and bumpless transfer method", Automatica 23(6), 1987; pipeline.md
//! ("controller").
//!
//! Numerical aspects: O(n_c²) per controller sample. The conditioning divides by D_r; it is
//! refused (run unconditioned) when `|D_r| ≤ 1e-12 · (‖C‖ + |D_a| + 1)`.
//!
//! Errors: [`SecondLoopError`] for a system that is not discrete, not 2-input 1-output, or
//! whose sample time is not a positive integer multiple of T.

use crate::linalg::{Mat, Vector};
use crate::lti::{StateSpace, TimeBase};

/// Why a controller cannot be run around the first loop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SecondLoopError {
    /// Not a discrete-time system.
    #[error(
        "expected a discrete-time controller (a sample time in seconds), found a continuous one"
    )]
    Continuous,
    /// Wrong number of inputs or outputs.
    #[error(
        "expected 2 inputs [r, a_m] and 1 output u, found {inputs} inputs and {outputs} outputs"
    )]
    Shape {
        /// Inputs found.
        inputs: usize,
        /// Outputs found.
        outputs: usize,
    },
    /// Sample time not an integer multiple of the first loop's.
    #[error("expected an integer multiple of the first loop's sample time {first_loop_dt} s, found {dt} s")]
    SampleTime {
        /// The controller's sample time (s).
        dt: f64,
        /// The first loop's (s).
        first_loop_dt: f64,
    },
}

impl SecondLoopError {
    /// The artifact field the error is about (`.dt`, `.D`).
    pub fn field(&self) -> &'static str {
        match self {
            SecondLoopError::Continuous | SecondLoopError::SampleTime { .. } => ".dt",
            SecondLoopError::Shape { .. } => ".D",
        }
    }
}

impl From<SecondLoopError> for crate::Error {
    fn from(e: SecondLoopError) -> Self {
        crate::Error::Input(crate::InputError::new(e.to_string()).field(e.field()))
    }
}

/// A controller running around one axis' first loop.
#[derive(Debug, Clone)]
pub struct SecondLoop {
    a: Mat,
    b_r: Vector,
    b_a: Vector,
    c: Vector,
    d_r: f64,
    d_a: f64,
    x: Vector,
    ratio: usize,
    conditioned: bool,
    u_held: f64,
}

impl SecondLoop {
    /// Checks `sys` against the first loop's sample time `first_loop_dt` and builds the
    /// runner at state zero.
    pub fn new(sys: &StateSpace, first_loop_dt: f64) -> Result<Self, SecondLoopError> {
        let dt = match sys.time {
            TimeBase::Continuous => return Err(SecondLoopError::Continuous),
            TimeBase::Discrete { dt } => dt,
        };
        if sys.ninputs() != 2 || sys.noutputs() != 1 {
            return Err(SecondLoopError::Shape { inputs: sys.ninputs(), outputs: sys.noutputs() });
        }
        let ratio_f = dt / first_loop_dt;
        let ratio = ratio_f.round();
        if ratio < 1.0 || (ratio_f - ratio).abs() > 1e-9 * ratio_f {
            return Err(SecondLoopError::SampleTime { dt, first_loop_dt });
        }
        let n = sys.nstates();
        let c = Vector::from_fn(n, |j, _| sys.c[(0, j)]);
        let (d_r, d_a) = (sys.d[(0, 0)], sys.d[(0, 1)]);
        let conditioned = d_r.abs() > 1e-12 * (c.norm() + d_a.abs() + 1.0);
        Ok(SecondLoop {
            a: sys.a.clone(),
            b_r: sys.b.column(0).into_owned(),
            b_a: sys.b.column(1).into_owned(),
            c,
            d_r,
            d_a,
            x: Vector::zeros(n),
            ratio: ratio as usize,
            conditioned,
            u_held: 0.0,
        })
    }

    /// Whether the controller can be conditioned (D_r ≠ 0).
    pub fn is_conditioned(&self) -> bool {
        self.conditioned
    }

    /// First-loop samples per controller sample.
    pub fn ratio(&self) -> usize {
        self.ratio
    }

    /// Bumpless start at rest: sets the state so that the controller's first output is `r0`
    /// (the reference the first loop is holding at rest) and the controller is at a steady
    /// state. With the DC gains `g_r`, `g_a` of `u = Cpf r − Cfb a_m`, the state is the
    /// steady state for the constant inputs `(r0, a*)` with `a* = (r0 − g_r r0)/g_a`: the
    /// measurement the controller would see at the two-loop equilibrium. Taking `a* = a0` (the
    /// position now) instead would start with `u = (g_r + g_a) r0`, a step of
    /// `(1 − g_r − g_a) r0` in the first loop's reference — for a controller with a large DC
    /// feedback gain (near-integral action) and a start away from 0 that step saturates the
    /// motor (e.g. 7 mm at y = 0.25 m for `g_r + g_a = 0.97`). Where `g_a` vanishes or
    /// `I − A` is singular the steady state for `(r0, a0)` is used, or state zero.
    pub fn start_at_rest(&mut self, r0: f64, a0: f64) {
        let n = self.x.len();
        if n > 0 {
            let lu = (Mat::identity(n, n) - &self.a).lu();
            if let (Some(xr), Some(xa)) = (lu.solve(&self.b_r), lu.solve(&self.b_a)) {
                let g_r = self.c.dot(&xr.column(0)) + self.d_r;
                let g_a = self.c.dot(&xa.column(0)) + self.d_a;
                let a_star =
                    if g_a.abs() > 1e-9 * (g_r.abs() + 1.0) { (r0 - g_r * r0) / g_a } else { a0 };
                let x = xr.column(0) * r0 + xa.column(0) * a_star;
                if x.iter().all(|v| v.is_finite()) {
                    self.x = x;
                }
            }
        }
        self.u_held = self.c.dot(&self.x) + self.d_r * r0 + self.d_a * a0;
    }

    /// The output at a controller sample (inputs r and a_m).
    pub fn output(&self, r: f64, a_m: f64) -> f64 {
        self.c.dot(&self.x) + self.d_r * r + self.d_a * a_m
    }

    /// The output held since the last controller sample.
    pub fn held(&self) -> f64 {
        self.u_held
    }

    /// Advances the state after a controller sample at which `u` was sent; `u_realised` is
    /// the realisable reference when the first loop clipped (conditioning), else `None`.
    pub fn update(&mut self, r: f64, a_m: f64, u: f64, u_realised: Option<f64>) {
        let r_used = match u_realised {
            Some(u_r) if self.conditioned => {
                (u_r - self.c.dot(&self.x) - self.d_a * a_m) / self.d_r
            }
            _ => r,
        };
        let x_new = &self.a * &self.x + &self.b_r * r_used + &self.b_a * a_m;
        self.x = x_new;
        self.u_held = u;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sys(dt: f64, d_r: f64) -> StateSpace {
        // x⁺ = 0.5 x + r − a; u = x + d_r r − 0.1 a
        StateSpace::new(
            Mat::from_element(1, 1, 0.5),
            Mat::from_row_slice(1, 2, &[1.0, -1.0]),
            Mat::from_element(1, 1, 1.0),
            Mat::from_row_slice(1, 2, &[d_r, -0.1]),
            TimeBase::Discrete { dt },
        )
        .unwrap()
    }

    #[test]
    fn refuses_wrong_shape_and_sample_time() {
        assert_eq!(
            SecondLoop::new(&sys(0.015, 1.0), 0.01).unwrap_err(),
            SecondLoopError::SampleTime { dt: 0.015, first_loop_dt: 0.01 }
        );
        assert!(matches!(
            SecondLoop::new(&sys(0.005, 1.0), 0.01),
            Err(SecondLoopError::SampleTime { .. })
        ));
        assert_eq!(SecondLoop::new(&sys(0.02, 1.0), 0.01).unwrap().ratio(), 2);
        let wide = StateSpace::new(
            Mat::zeros(0, 0),
            Mat::zeros(0, 3),
            Mat::zeros(1, 0),
            Mat::zeros(1, 3),
            TimeBase::Discrete { dt: 0.01 },
        )
        .unwrap();
        assert_eq!(
            SecondLoop::new(&wide, 0.01).unwrap_err(),
            SecondLoopError::Shape { inputs: 3, outputs: 1 }
        );
    }

    #[test]
    fn conditioning_makes_the_output_equal_the_realisable_reference() {
        // With r_r in place of r the controller would have produced exactly u_r.
        let mut k = SecondLoop::new(&sys(0.01, 2.0), 0.01).unwrap();
        assert!(k.is_conditioned());
        k.x[0] = 0.3;
        let (r, a) = (1.0, 0.2);
        let u = k.output(r, a);
        let u_r = 0.7 * u;
        let r_r = (u_r - k.c.dot(&k.x) - k.d_a * a) / k.d_r;
        assert!((k.output(r_r, a) - u_r).abs() < 1e-15);
        k.update(r, a, u, Some(u_r));
        assert!((k.x[0] - (0.5 * 0.3 + r_r - a)).abs() < 1e-15);
        assert!(!SecondLoop::new(&sys(0.01, 0.0), 0.01).unwrap().is_conditioned());
    }

    #[test]
    fn starts_bumplessly_at_rest_away_from_zero() {
        // sys(·, 2): x⁺ = 0.5x + r − a, u = x + 2r − 0.1a: DC gains g_r = 2 + 2 = 4,
        // g_a = −0.1 − 2 = −2.1, g_r + g_a = 1.9 ≠ 1. At rest at 0.25 the naive steady state
        // for (0.25, 0.25) would send u = 0.475, a step of 0.225; the bumpless start sends
        // u = r0 (up to d_a (a0 − a*)) from a steady state, with a* = (0.25 − 1)/(−2.1).
        let mut k = SecondLoop::new(&sys(0.01, 2.0), 0.01).unwrap();
        let (r0, a0) = (0.25, 0.25);
        k.start_at_rest(r0, a0);
        let a_star = (r0 - 4.0 * r0) / -2.1;
        assert!((k.output(r0, a_star) - r0).abs() < 1e-15, "{}", k.output(r0, a_star));
        assert!((k.held() - (r0 - 0.1 * (a0 - a_star))).abs() < 1e-15);
        let x = k.x[0];
        assert!((0.5 * x + r0 - a_star - x).abs() < 1e-15, "not a steady state: {x}");
    }
}
