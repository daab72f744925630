//! The second loop: a discrete controller `u = Cpf r − Cfb a_m` around the first loop, held
//! between its samples, with Hanus' conditioning against windup when the first loop clips.
//!
//! Purpose: run `x_c⁺ = A x_c + B in`, `u = C x_c + D in` (n_c states, m inputs, 1 output) at
//! sample time `n·T` (n a positive integer, T the first loop's sample time), holding u
//! between its samples. The inputs are CSV columns of `xytable simulate`: the reference
//! `r_<axis>` and the measured position `<axis>_m` (today's controllers, `[r, a_m]`), and for
//! a multi-measurement controller further measurements (`enc_r_x`, `enc_l_x`); `D_r` and
//! `B_r` below are the reference's column, `D_a` the others. This type holds the law's
//! numbers, checked and prepared once (the conditioning gain, the steady states of the
//! start at rest); [`crate::control::kernel`] runs them.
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
//! Errors: [`SecondLoopError`] for a system that is not discrete, not of one output and the
//! inputs named, or whose sample time is not a positive integer multiple of T.

use crate::control::kernel::{dot, RestParams, SecondParams};
use crate::control::Axis;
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
    /// The input names do not match the system or lack the reference or the position.
    #[error("expected {expected}, found the inputs {found:?}")]
    Inputs {
        /// What was expected.
        expected: String,
        /// The names given.
        found: Vec<String>,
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

/// The part of a controller an error is about (`io` names the artifact field).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerPart {
    /// Its time base or sample time.
    SampleTime,
    /// Its matrices' dimensions.
    Shape,
    /// Its input names.
    Inputs,
}

impl SecondLoopError {
    /// The part of the controller the error is about.
    pub fn part(&self) -> ControllerPart {
        match self {
            SecondLoopError::Continuous | SecondLoopError::SampleTime { .. } => {
                ControllerPart::SampleTime
            }
            SecondLoopError::Shape { .. } => ControllerPart::Shape,
            SecondLoopError::Inputs { .. } => ControllerPart::Inputs,
        }
    }
}

/// The start at rest: steady states of the inputs and their DC gains.
#[derive(Debug, Clone, PartialEq)]
struct Rest {
    xs: Vec<f64>,
    g: Vec<f64>,
    solve_position: bool,
}

/// A controller prepared to run around one axis' first loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondLoop {
    n: usize,
    m: usize,
    /// A, B (row-major), C, D.
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    /// The correction gain while clipped (see the module documentation).
    l: Vec<f64>,
    ratio: usize,
    conditioning: Conditioning,
    r_index: usize,
    m_index: usize,
    /// The CSV columns of the inputs, when named (else `[r_<axis>, <axis>_m]`).
    columns: Option<Vec<String>>,
    rest: Option<Rest>,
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

/// The correction gain `L` and its kind for the controller (`a`, `b_r`, `c`, `d_r`, and
/// `d_others` = Σ |D_j| over the other inputs).
fn conditioning_gain(
    a: &Mat,
    b_r: &Vector,
    c: &Vector,
    d_r: f64,
    d_others: f64,
) -> (Vector, Conditioning) {
    let n = a.nrows();
    if d_r.abs() <= 1e-12 * (c.norm() + d_others + 1.0) {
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

/// The steady states `xs_j = (I − A)⁻¹ B_j` and DC gains `g_j = C xs_j + D_j` of the start
/// at rest, `None` where `I − A` is singular or there is no state.
fn rest_at(sys: &StateSpace, c: &Vector, r_index: usize, m_index: usize) -> Option<Rest> {
    let (n, m) = (sys.nstates(), sys.ninputs());
    if n == 0 {
        return None;
    }
    let lu = (Mat::identity(n, n) - &sys.a).lu();
    let mut xs = vec![0.0; n * m];
    let mut g = vec![0.0; m];
    for j in 0..m {
        let col: Vector = sys.b.column(j).into_owned();
        let x = lu.solve(&col)?;
        for i in 0..n {
            xs[i * m + j] = x[i];
        }
        g[j] = dot(c.as_slice(), x.as_slice()) + sys.d[(0, j)];
    }
    let (g_r, g_a) = (g[r_index], g[m_index]);
    Some(Rest { xs, g, solve_position: g_a.abs() > 1e-9 * (g_r.abs() + 1.0) })
}

impl SecondLoop {
    /// Checks `sys` (inputs `[r, a_m]`, output u) against the first loop's sample time
    /// `first_loop_dt` and prepares it.
    pub fn new(sys: &StateSpace, first_loop_dt: f64) -> Result<Self, SecondLoopError> {
        if sys.ninputs() != 2 || sys.noutputs() != 1 {
            return Err(SecondLoopError::Shape { inputs: sys.ninputs(), outputs: sys.noutputs() });
        }
        Self::prepare(sys, first_loop_dt, 0, 1, None)
    }

    /// Checks a controller of any number of inputs named by the CSV columns `columns`
    /// (e.g. `["r_x", "x_m", "enc_r_x", "enc_l_x"]`), which must hold the axis' reference
    /// `r_<axis>` and measured position `<axis>_m`, and prepares it.
    pub fn with_inputs(
        sys: &StateSpace,
        first_loop_dt: f64,
        columns: &[String],
        axis: Axis,
    ) -> Result<Self, SecondLoopError> {
        let [r, p] = axis.law_columns();
        let find = |name: &str| columns.iter().position(|c| c == name);
        match (find(&r), find(&p)) {
            (Some(r_index), Some(m_index))
                if sys.noutputs() == 1 && columns.len() == sys.ninputs() =>
            {
                Self::prepare(sys, first_loop_dt, r_index, m_index, Some(columns.to_vec()))
            }
            _ => Err(SecondLoopError::Inputs {
                expected: format!(
                    "{} input names including {r} and {p}, and 1 output",
                    sys.ninputs()
                ),
                found: columns.to_vec(),
            }),
        }
    }

    fn prepare(
        sys: &StateSpace,
        first_loop_dt: f64,
        r_index: usize,
        m_index: usize,
        columns: Option<Vec<String>>,
    ) -> Result<Self, SecondLoopError> {
        let dt = match sys.time {
            TimeBase::Continuous => return Err(SecondLoopError::Continuous),
            TimeBase::Discrete { dt } => dt,
        };
        let ratio_f = dt / first_loop_dt;
        let ratio = ratio_f.round();
        if ratio < 1.0 || (ratio_f - ratio).abs() > 1e-9 * ratio_f {
            return Err(SecondLoopError::SampleTime { dt, first_loop_dt });
        }
        let (n, m) = (sys.nstates(), sys.ninputs());
        let c = Vector::from_fn(n, |j, _| sys.c[(0, j)]);
        let d_r = sys.d[(0, r_index)];
        let d_others = (0..m).filter(|&j| j != r_index).fold(0.0, |s, j| s + sys.d[(0, j)].abs());
        let b_r: Vector = sys.b.column(r_index).into_owned();
        let (l, conditioning) = conditioning_gain(&sys.a, &b_r, &c, d_r, d_others);
        let rows = |x: &Mat| {
            (0..x.nrows()).flat_map(|i| x.row(i).iter().copied().collect::<Vec<_>>()).collect()
        };
        Ok(SecondLoop {
            n,
            m,
            a: rows(&sys.a),
            b: rows(&sys.b),
            rest: rest_at(sys, &c, r_index, m_index),
            c: c.as_slice().to_vec(),
            d: rows(&sys.d),
            l: l.as_slice().to_vec(),
            ratio: ratio as usize,
            conditioning,
            r_index,
            m_index,
            columns,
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

    /// States n_c.
    pub fn nstates(&self) -> usize {
        self.n
    }

    /// Inputs m.
    pub fn ninputs(&self) -> usize {
        self.m
    }

    /// The indices of the reference and of the measured position among the inputs.
    pub fn indices(&self) -> (usize, usize) {
        (self.r_index, self.m_index)
    }

    /// The CSV columns of the inputs for the axis.
    pub fn columns(&self, axis: Axis) -> Vec<String> {
        match &self.columns {
            Some(c) => c.clone(),
            None => axis.law_columns().to_vec(),
        }
    }

    /// The law's numbers for the kernel.
    pub fn params(&self) -> SecondParams<'_> {
        SecondParams {
            n: self.n,
            m: self.m,
            ratio: self.ratio,
            a: &self.a,
            b: &self.b,
            c: &self.c,
            d: &self.d,
            l: &self.l,
            conditioned: self.is_conditioned(),
            rest: self.rest.as_ref().map(|r| RestParams {
                xs: &r.xs,
                g: &r.g,
                solve_position: r.solve_position,
            }),
        }
    }

    /// The same controller in the state coordinates `x = T z` (A ← T⁻¹ A T, B ← T⁻¹ B,
    /// C ← C T, L ← T⁻¹ L, the steady states ← T⁻¹ xs), given T and T⁻¹: the same law, the
    /// numbers of another realisation (one better conditioned for single precision).
    pub fn transformed(&self, t: &Mat, t_inv: &Mat) -> SecondLoop {
        let n = self.n;
        let mat = |v: &[f64], r: usize, c: usize| Mat::from_row_slice(r, c, v);
        let rows = |x: &Mat| {
            (0..x.nrows())
                .flat_map(|i| x.row(i).iter().copied().collect::<Vec<_>>())
                .collect::<Vec<f64>>()
        };
        let a = t_inv * mat(&self.a, n, n) * t;
        let b = t_inv * mat(&self.b, n, self.m);
        let c = mat(&self.c, 1, n) * t;
        let l = t_inv * mat(&self.l, n, 1);
        let rest = self.rest.as_ref().map(|r| Rest {
            xs: rows(&(t_inv * mat(&r.xs, n, self.m))),
            g: r.g.clone(),
            solve_position: r.solve_position,
        });
        SecondLoop { a: rows(&a), b: rows(&b), c: rows(&c), l: rows(&l), rest, ..self.clone() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::kernel::{self, FirstLoopParams, LawParams, Memory};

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

    /// The law of `k` around a first loop `F = clip(u − p_m, ±f_max)` (P = 1, D = 0, no
    /// compensation): the force is the reference's excess over the measurement, so a clip
    /// makes the realisable reference `p_m ± f_max`.
    fn around(k: &SecondLoop, f_max: f64) -> LawParams<'_> {
        LawParams {
            r_index: 0,
            m_index: 1,
            e_index: 1,
            first: FirstLoopParams {
                p: 1.0,
                d: 0.0,
                compensation: None,
                f_max,
                dt: 0.01,
                encoder_weight: 0.0,
            },
            second: Some(k.params()),
            anti_windup: true,
        }
    }

    fn step(law: &LawParams<'_>, mem: &mut Memory, x: &mut [f64], inputs: [f64; 2]) -> f64 {
        let mut scratch = vec![0.0; x.len()];
        kernel::step(law, mem, x, &mut scratch, &inputs, f64::sin).u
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
        assert_eq!(SecondLoopError::Shape { inputs: 3, outputs: 1 }.part(), ControllerPart::Shape);
    }

    #[test]
    fn conditioning_makes_the_output_equal_the_realisable_reference() {
        // With r_r in place of r the controller would have produced exactly u_r.
        let k = SecondLoop::new(&sys(0.01, 2.0), 0.01).unwrap();
        assert!(k.is_conditioned());
        let law = around(&k, 0.1);
        let (r, a) = (1.0, 0.2);
        let mut mem = Memory { prev_u: 0.0, prev_pm: a, prev_camera: a, u_held: 0.0, phase: 0 };
        let mut x = [0.3];
        // u = 0.3 + 2 − 0.02 = 2.28; F = 2.28 − 0.2 clipped to 0.1: u_r = 0.3.
        let u = step(&law, &mut mem, &mut x, [r, a]);
        assert!((u - 2.28).abs() < 1e-15, "{u}");
        let u_r = a + 0.1;
        assert!((mem.prev_u - u_r).abs() < 1e-15, "{}", mem.prev_u);
        let r_r = (u_r - 0.3 + 0.1 * a) / 2.0;
        assert!((x[0] - (0.5 * 0.3 + r_r - a)).abs() < 1e-15, "{}", x[0]);
        assert!(!SecondLoop::new(&sys(0.01, 0.0), 0.01).unwrap().is_conditioned());
    }

    #[test]
    fn starts_bumplessly_at_rest_away_from_zero() {
        // sys(·, 2): x⁺ = 0.5x + r − a, u = x + 2r − 0.1a: DC gains g_r = 2 + 2 = 4,
        // g_a = −0.1 − 2 = −2.1, g_r + g_a = 1.9 ≠ 1. At rest at 0.25 the naive steady state
        // for (0.25, 0.25) would send u = 0.475, a step of 0.225; the bumpless start sends
        // u = r0 (up to d_a (a0 − a*)) from a steady state, with a* = (0.25 − 1)/(−2.1).
        let k = SecondLoop::new(&sys(0.01, 2.0), 0.01).unwrap();
        let law = around(&k, 1e9);
        let (r0, a0) = (0.25, 0.25);
        let mut mem = Memory::default();
        let mut x = [0.0];
        kernel::reset(&law, &mut mem, &mut x, &[r0, a0]);
        let a_star = (r0 - 4.0 * r0) / -2.1;
        let params = k.params();
        let u_star = kernel::second_output(&params, &x, &[r0, a_star]);
        assert!((u_star - r0).abs() < 1e-15, "{u_star}");
        assert!((mem.u_held - (r0 - 0.1 * (a0 - a_star))).abs() < 1e-15);
        assert!((0.5 * x[0] + r0 - a_star - x[0]).abs() < 1e-15, "not a steady state: {x:?}");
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
        let clipped = 0.5 - k.params().l[0];
        assert!(clipped.abs() < 1.0, "a − l c = {clipped}");
        // Held at a limit (F = u − 0 clipped to 0.1: u_r = 0.1), the state stays bounded.
        let law = around(&k, 0.1);
        let mut mem = Memory::default();
        let mut x = [0.0];
        for _ in 0..10_000 {
            mem.prev_pm = 0.0;
            step(&law, &mut mem, &mut x, [1.0, 0.0]);
        }
        assert!(x[0].is_finite() && x[0].abs() < 10.0, "{}", x[0]);
        // Unclipped, the update is the controller's own.
        let law = around(&k, 1e9);
        let mut mem = Memory::default();
        let mut x = [0.0];
        step(&law, &mut mem, &mut x, [0.3, 0.1]);
        assert!((x[0] - (0.3 - 0.1)).abs() < 1e-15);
    }

    #[test]
    fn hanus_is_kept_where_its_conditioned_controller_is_stable() {
        // sys(): 0.5 − 1·1/d_r with d_r = 4: 0.25.
        let k = SecondLoop::new(&sys(0.01, 4.0), 0.01).unwrap();
        assert_eq!(k.conditioning(), &Conditioning::Hanus);
        assert!((k.params().l[0] - 0.25).abs() < 1e-15);
    }

    #[test]
    fn a_multi_measurement_controller_names_its_columns() {
        // u = x + r − a − 0.5 e (e a third measurement): the reference and the position are
        // found by name wherever they are.
        let three = StateSpace::new(
            Mat::from_element(1, 1, 0.5),
            Mat::from_row_slice(1, 3, &[-1.0, 1.0, 0.2]),
            Mat::from_element(1, 1, 1.0),
            Mat::from_row_slice(1, 3, &[-1.0, 1.0, -0.5]),
            TimeBase::Discrete { dt: 0.01 },
        )
        .unwrap();
        let cols: Vec<String> = ["x_m", "r_x", "enc_r_x"].map(String::from).to_vec();
        let k = SecondLoop::with_inputs(&three, 0.01, &cols, Axis::X).unwrap();
        assert_eq!(k.indices(), (1, 0));
        assert_eq!(k.columns(Axis::X), cols);
        assert!(k.is_conditioned());
        let e = SecondLoop::with_inputs(&three, 0.01, &cols, Axis::Y).unwrap_err();
        assert_eq!(e.part(), ControllerPart::Inputs, "{e}");
        // At rest the output is the reference (u = r0 at the steady state for a*), with the
        // third measurement held at its value now.
        let mut law = around(&k, 1e9);
        (law.r_index, law.m_index) = k.indices();
        let mut mem = Memory::default();
        let mut x = [0.0];
        kernel::reset(&law, &mut mem, &mut x, &[0.1, 0.1, 0.05]);
        // g_j = C (1 − 0.5)⁻¹ B_j + D_j.
        let g = [-2.0 - 1.0, 2.0 + 1.0, 2.0 * 0.2 - 0.5];
        let a_star = (0.1 - g[1] * 0.1 - g[2] * 0.05) / g[0];
        let u = kernel::second_output(&k.params(), &x, &[a_star, 0.1, 0.05]);
        assert!((u - 0.1).abs() < 1e-15, "{u}");
    }
}
