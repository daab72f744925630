//! The second loop: a discrete controller `u = Cpf r − Cfb a_m` around the first loop, held
//! between its samples, with Hanus' conditioning against windup when the first loop clips.
//!
//! Purpose: run `x_c⁺ = A x_c + B [r; a_m]`, `u = C x_c + D [r; a_m]` (n_c states, 2 inputs,
//! 1 output) at sample time `n·T` (n a positive integer, T the first loop's sample time),
//! holding u between its samples.
//!
//! Method (conditioning): when the first loop clips its force at a controller sample, the
//! force applied is the one the first loop would have produced from a realisable reference
//! `u_r`. The controller's state is then corrected towards the output it could realise,
//! `x_c⁺ = A x_c + B [r; a_m] + L (u_r − u)` (the observer form of anti-windup, Åström &
//! Rundqwist 1989), which leaves the controller unchanged while nothing clips. Hanus'
//! conditioning is the gain `L = B_r / D_r`: the state is advanced with the realisable
//! two-loop reference `r_r = D_r⁻¹ (u_r − C x_c − D_a a_m)` instead of r. While clipped the
//! controller then runs as `A − B_r C / D_r`, whose eigenvalues are the zeros of `Cpf`: a
//! prefilter with a zero outside the unit circle (reduced H∞ designs have them) makes the
//! conditioned controller unstable and the state runs away for as long as the force stays
//! at its limit (seen: u = 3e16 on a saturated identification run). Hanus' gain is used when
//! `A − B_r C / D_r` is stable; otherwise `L` is the gain of the cheap-measurement Kalman
//! filter of `(A, C)` with its process noise entering along Hanus' direction,
//! `L = A P Cᵀ (C P Cᵀ + ρ)⁻¹` from the DARE with `Q = l_H l_Hᵀ + δ I`, `ρ = 10⁻⁴ D_r²`:
//! `A − L C` is then stable, with the stable zeros of `Cpf` kept and the unstable ones
//! reflected into the unit circle (the cheap limit), i.e. as close to Hanus as stability
//! allows. A controller without feed-through from r (`D_r = 0`) runs unconditioned (the
//! caller records a warning).
//!
//! References: R. Hanus, M. Kinnaert, J.-L. Henrotte, "Conditioning technique, a general
//! anti-windup and bumpless transfer method", Automatica 23(6), 1987; K. J. Åström,
//! L. Rundqwist, "Integrator windup and how to avoid it", ACC 1989; pipeline.md
//! ("controller").
//!
//! Numerical aspects: O(n_c²) per controller sample; one n_c × n_c eigenvalue problem (and
//! possibly one DARE) at construction. The conditioning is refused (run unconditioned) when
//! `|D_r| ≤ 1e-12 · (‖C‖ + |D_a| + 1)`, or when the DARE has no stabilising solution.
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
    /// The correction gain while clipped (see the module documentation).
    l: Vector,
    c: Vector,
    d_r: f64,
    d_a: f64,
    x: Vector,
    ratio: usize,
    conditioning: Conditioning,
    u_held: f64,
}

/// How the controller's state is corrected while the first loop clips.
#[derive(Debug, Clone, PartialEq)]
pub enum Conditioning {
    /// No correction (no feed-through from r).
    None,
    /// Hanus' gain `L = B_r / D_r` (the conditioned controller `A − B_r C / D_r` is stable).
    Hanus,
    /// The Kalman gain of the module documentation (Hanus' conditioned controller would be
    /// unstable, with this spectral radius).
    Observer {
        /// Spectral radius of `A − B_r C / D_r`.
        hanus_radius: f64,
    },
}

/// The correction gain `L` and its kind for the controller (`a`, `b_r`, `c`, `d_r`).
fn conditioning_gain(
    a: &Mat,
    b_r: &Vector,
    c: &Vector,
    d_r: f64,
    d_a: f64,
) -> (Vector, Conditioning) {
    let n = a.nrows();
    if d_r.abs() <= 1e-12 * (c.norm() + d_a.abs() + 1.0) {
        return (Vector::zeros(n), Conditioning::None);
    }
    let l_h = b_r / d_r;
    if n == 0 {
        return (l_h, Conditioning::Hanus);
    }
    let a_h = a - &l_h * c.transpose();
    let radius = match crate::linalg::schur::eigenvalues(&a_h) {
        Ok(ev) => ev.iter().map(|z| z.norm()).fold(0.0, f64::max),
        Err(_) => f64::INFINITY,
    };
    if radius < 1.0 {
        return (l_h, Conditioning::Hanus);
    }
    // The dual (filter) DARE on (Aᵀ, Cᵀ): K = (ρ + C X Cᵀ)⁻¹ C X Aᵀ, L = Kᵀ, A − L C stable.
    let scale = l_h.norm_squared().max(f64::MIN_POSITIVE);
    let q = &l_h * l_h.transpose() + Mat::identity(n, n) * (1e-9 * scale);
    let rho = Mat::from_element(1, 1, 1e-4 * d_r * d_r);
    let ct = Mat::from_fn(n, 1, |i, _| c[i]);
    match crate::linalg::riccati::dare_schur(&a.transpose(), &ct, &q, &rho, None) {
        Ok(sol) => {
            let l = Vector::from_fn(n, |i, _| sol.gain[(0, i)]);
            (l, Conditioning::Observer { hanus_radius: radius })
        }
        Err(_) => (Vector::zeros(n), Conditioning::None),
    }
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
        let b_r: Vector = sys.b.column(0).into_owned();
        let (l, conditioning) = conditioning_gain(&sys.a, &b_r, &c, d_r, d_a);
        Ok(SecondLoop {
            a: sys.a.clone(),
            b_r,
            b_a: sys.b.column(1).into_owned(),
            l,
            c,
            d_r,
            d_a,
            x: Vector::zeros(n),
            ratio: ratio as usize,
            conditioning,
            u_held: 0.0,
        })
    }

    /// Whether the controller is conditioned against windup (D_r ≠ 0).
    pub fn is_conditioned(&self) -> bool {
        self.conditioning != Conditioning::None
    }

    /// How it is conditioned.
    pub fn conditioning(&self) -> &Conditioning {
        &self.conditioning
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
        let mut x_new = &self.a * &self.x + &self.b_r * r + &self.b_a * a_m;
        if let Some(u_r) = u_realised {
            if self.is_conditioned() {
                // u − u_r with u the output from the current state (not the held value).
                let excess = self.output(r, a_m) - u_r;
                x_new -= &self.l * excess;
            }
        }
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

    #[test]
    fn conditioning_falls_back_to_a_stable_observer_gain_when_hanus_would_run_away() {
        // x⁺ = 0.5 x + r − a, u = x + 0.5 r: Hanus' conditioned controller is
        // 0.5 − 1·1/0.5 = −1.5 (|·| > 1, a zero of Cpf outside the unit circle).
        let k = SecondLoop::new(
            &StateSpace::new(
                Mat::from_element(1, 1, 0.5),
                Mat::from_row_slice(1, 2, &[1.0, -1.0]),
                Mat::from_element(1, 1, 1.0),
                Mat::from_row_slice(1, 2, &[0.5, 0.0]),
                TimeBase::Discrete { dt: 0.01 },
            )
            .unwrap(),
            0.01,
        )
        .unwrap();
        let Conditioning::Observer { hanus_radius } = k.conditioning().clone() else {
            panic!("expected the observer gain, got {:?}", k.conditioning());
        };
        assert!((hanus_radius - 1.5).abs() < 1e-12, "{hanus_radius}");
        // While clipped the controller runs as a − l c: stable (the cheap-measurement limit
        // reflects the zero −1.5 to about −1/1.5).
        let clipped = 0.5 - k.l[0];
        assert!(clipped.abs() < 1.0, "a − l c = {clipped}");
        // Held at a limit, the state stays bounded.
        let mut k2 = k.clone();
        for _ in 0..10_000 {
            let u = k2.output(1.0, 0.0);
            k2.update(1.0, 0.0, u, Some(0.1));
        }
        assert!(k2.x[0].is_finite() && k2.x[0].abs() < 10.0, "{}", k2.x[0]);
        // Unclipped, the update is the controller's own.
        let mut a = k.clone();
        let mut b = k.clone();
        let u = a.output(0.3, 0.1);
        a.update(0.3, 0.1, u, None);
        b.update(0.3, 0.1, u, Some(u));
        assert!((a.x[0] - b.x[0]).abs() < 1e-15);
        assert!((a.x[0] - (0.3 - 0.1)).abs() < 1e-15);
    }

    #[test]
    fn hanus_is_kept_where_its_conditioned_controller_is_stable() {
        // sys(): 0.5 − 1·1/d_r with d_r = 4: 0.25.
        let k = SecondLoop::new(&sys(0.01, 4.0), 0.01).unwrap();
        assert_eq!(k.conditioning(), &Conditioning::Hanus);
        assert!((k.l[0] - 0.25).abs() < 1e-15);
    }
}
