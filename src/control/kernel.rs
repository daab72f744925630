//! The kernel of one axis' digital controller: every floating-point operation the simulator
//! runs per sample, in the order it runs them, over plain slices and `core` only.
//!
//! This file is the one definition of the law. The simulator runs it through
//! [`crate::control::AxisLaw`]; `xytable export --lang rust` copies this file's text
//! verbatim into the generated `no_std` module (where it is compiled with the parameters as
//! constants), and `xytable export --lang c` prints the same operations in C. It therefore
//! uses nothing but `core`: no allocation, no `std` float functions. The only
//! transcendental function, the sine of the friction compensation's ripple, is passed in
//! by the caller (`f64::sin` in the simulator; a `core`-only sine in the exported module).
//!
//! Purpose, at each sample k (period T) with the inputs `in` (the reference `r`, the
//! measured position and, with a second loop, its further measurements; with a blend, the
//! motor encoder):
//! ```text
//!     p_m   = in[m]                 (the camera), or (1 − α) in[m] + α in[e] with the motor
//!             encoder blended in at weight α (the thesis' recommendation after [Gerwen 1990])
//!     u     = C x + D in            at a second-loop sample (every `ratio` samples from the reset), else the held u
//!             (u = r without a second loop)
//!     v_m   = (p_m[k] − p_m[k−1]) / T,   ṙ = (u[k] − u[k−1]) / T
//!     F_PD  = P (u − p_m) + D_pd (ṙ − v_m)
//!     F     = clip(C_f(a, v_a) + F_PD, ±F_max)   C_f of the camera's reading a = in[m]
//!             and velocity v_a (= p_m and v_m without a blend)
//!     x⁺    = A x + B in − L (u − u_r)   at a second-loop sample; u_r the realisable
//!             reference when F was clipped (Hanus conditioning), else u_r = u
//! ```
//! (eq. 4.5 of the thesis for the first loop; `control::second_loop` for the second loop
//! and its conditioning gain L). Matrices are row-major slices. The sums are evaluated in
//! the order nalgebra evaluates them (a matrix-vector product column by column, a dot
//! product with eight partial sums), so that the results are those of the design code's
//! linear algebra to the last bit.

/// The first loop's Coulomb friction compensation as a function of the measured position
/// and velocity: `W_c(p) = level (1 + ripple sin(2π p / period + phase))`, applied as
/// `W_c(p_m) sat(v_m / v_r)` (sat: clipped to ±1), v_r = `ramp_m_per_s`; with v_r = 0 it is
/// `W_c(p_m) sign(v_m)`. The thesis' law is the constant `level` with the sign (ripple 0,
/// no ramp); `xytable friction` estimates the level, ripple, period and phase from data.
///
/// The ramp keeps the compensation from switching in at the first quantum of motion: at
/// rest the measured velocity is 0 or a camera quantum per sample, and with a soft shaft
/// the motor half can swing against stuck slides until they slip; a full `W_c` at each
/// slip then feeds a hunting limit cycle (seen on the default XY-table at k = 4.6 kN/m,
/// y = −0.25 m, with the thesis' 30 N). Below v_r the compensation is a fraction of the
/// friction it meets, so a slow slip is braked, not pushed.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionCompensation {
    /// Mean level (N).
    pub level_n: f64,
    /// Relative amplitude of the position ripple (0 = none).
    pub ripple: f64,
    /// Spatial period of the ripple (m); unused when `ripple` is 0.
    pub period_m: f64,
    /// Phase of the ripple at p = 0 (rad).
    pub phase_rad: f64,
    /// Velocity below which the compensation ramps down linearly to 0 (m/s); 0: the sign.
    pub ramp_m_per_s: f64,
}

impl FrictionCompensation {
    /// `W_c(p)` (N), with `sin` the sine function.
    pub fn level_at(&self, p_m: f64, sin: fn(f64) -> f64) -> f64 {
        if self.ripple == 0.0 {
            self.level_n
        } else {
            let arg = 2.0 * core::f64::consts::PI * p_m / self.period_m + self.phase_rad;
            self.level_n * (1.0 + self.ripple * sin(arg))
        }
    }

    /// The compensation force at measured position `p_m` and velocity `v_m` (N).
    pub fn force_with(&self, p_m: f64, v_m: f64, sin: fn(f64) -> f64) -> f64 {
        let dir = if self.ramp_m_per_s > 0.0 {
            (v_m / self.ramp_m_per_s).clamp(-1.0, 1.0)
        } else if v_m > 0.0 {
            1.0
        } else if v_m < 0.0 {
            -1.0
        } else {
            0.0
        };
        if dir == 0.0 {
            0.0
        } else {
            dir * self.level_at(p_m, sin)
        }
    }
}

/// The first loop of one axis (eq. 4.5): gains, compensation, force limit, sample time.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstLoopParams {
    /// Proportional gain P (N/m).
    pub p: f64,
    /// Derivative gain D (N s/m).
    pub d: f64,
    /// The friction compensation, `None` without one.
    pub compensation: Option<FrictionCompensation>,
    /// Force limit F_max (N).
    pub f_max: f64,
    /// Sample time T (s).
    pub dt: f64,
    /// The motor encoder's weight α in the measured position, `(1 − α) camera + α encoder`
    /// (0: the camera alone, the thesis' first loop).
    pub encoder_weight: f64,
}

/// The start at rest of a second loop: the steady states `xs_j = (I − A)⁻¹ B_j` of the
/// inputs (row-major, n × m) and their DC gains `g_j = C xs_j + D_j` (see
/// `control::second_loop`, `start_at_rest`).
#[derive(Debug, Clone, PartialEq)]
pub struct RestParams<'a> {
    /// `xs`, n × m, row-major.
    pub xs: &'a [f64],
    /// `g`, m.
    pub g: &'a [f64],
    /// Whether the measured position's DC gain is large enough to solve for the equilibrium
    /// measurement `a*` (else the position now is used).
    pub solve_position: bool,
}

/// A second loop: the discrete controller `x⁺ = A x + B in`, `u = C x + D in` (n states,
/// m inputs), run every `ratio` first-loop samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondParams<'a> {
    /// States n.
    pub n: usize,
    /// Inputs m.
    pub m: usize,
    /// First-loop samples per second-loop sample.
    pub ratio: usize,
    /// A, n × n, row-major.
    pub a: &'a [f64],
    /// B, n × m, row-major.
    pub b: &'a [f64],
    /// C, n.
    pub c: &'a [f64],
    /// D, m.
    pub d: &'a [f64],
    /// The conditioning gain L, n (zeros when unconditioned).
    pub l: &'a [f64],
    /// Whether the state is conditioned when the first loop clips.
    pub conditioned: bool,
    /// The start at rest, `None` where `I − A` is singular (start at state zero).
    pub rest: Option<RestParams<'a>>,
}

/// One axis' digital controller: which inputs are the reference and the measured position,
/// the first loop and an optional second loop.
#[derive(Debug, Clone, PartialEq)]
pub struct LawParams<'a> {
    /// Index of the reference r in the inputs.
    pub r_index: usize,
    /// Index of the measured position (the camera, the first loop's measurement) in the
    /// inputs.
    pub m_index: usize,
    /// Index of the motor encoder in the inputs, read when the first loop blends it in
    /// (`first.encoder_weight` ≠ 0; else unused).
    pub e_index: usize,
    /// The first loop.
    pub first: FirstLoopParams,
    /// The second loop, `None` for the first loop alone.
    pub second: Option<SecondParams<'a>>,
    /// Whether the second loop is conditioned when the first loop clips (on in every
    /// deployed law; off only to show the windup it prevents).
    pub anti_windup: bool,
}

/// The scalar memory of the law between samples (the second loop's state is a slice).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Memory {
    /// The first loop's previous reference u[k−1] (m).
    pub prev_u: f64,
    /// The first loop's previous measurement p_m[k−1] (m).
    pub prev_pm: f64,
    /// The camera's previous reading (m): the friction compensation follows the camera (the
    /// slides' motion), not a blend (without one it equals `prev_pm`).
    pub prev_camera: f64,
    /// The second loop's output held since its last sample (m).
    pub u_held: f64,
    /// Samples since the last second-loop sample (0 at a second-loop sample).
    pub phase: usize,
}

/// What one sample computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The first loop's reference u (m).
    pub u: f64,
    /// The PD part of the force (N).
    pub f_pd: f64,
    /// The force command after compensation and clipping (N).
    pub force: f64,
    /// Whether the force was clipped.
    pub clipped: bool,
    /// The friction compensation used (N).
    pub compensation: f64,
}

/// `a · b`, summed as nalgebra's `dot` sums (eight partial sums over blocks of eight, then
/// the remainder in order).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    let mut res = 0.0;
    let mut acc = [0.0; 8];
    let mut i = 0;
    while n - i >= 8 {
        let mut j = 0;
        while j < 8 {
            acc[j] += a[i + j] * b[i + j];
            j += 1;
        }
        i += 8;
    }
    res += acc[0] + acc[4];
    res += acc[1] + acc[5];
    res += acc[2] + acc[6];
    res += acc[3] + acc[7];
    while i < n {
        res += a[i] * b[i];
        i += 1;
    }
    res
}

/// The second loop's output `u = C x + D in` (summed in input order after `C x`).
pub fn second_output(k: &SecondParams<'_>, x: &[f64], inputs: &[f64]) -> f64 {
    let mut u = dot(k.c, x);
    let mut j = 0;
    while j < k.m {
        u += k.d[j] * inputs[j];
        j += 1;
    }
    u
}

/// The first loop's measured position p_m: the camera `in[m]`, or with the motor encoder
/// blended in at weight α, `(1 − α) in[m] + α in[e]`.
pub fn measured_position(law: &LawParams<'_>, inputs: &[f64]) -> f64 {
    let w = law.first.encoder_weight;
    if w == 0.0 {
        inputs[law.m_index]
    } else {
        (1.0 - w) * inputs[law.m_index] + w * inputs[law.e_index]
    }
}

/// Starts the law at rest at `inputs` (the inputs of the rest position): the first loop as
/// if it had held the reference r and measured p_m; the second loop at the steady state
/// that sends u = r (see `control::second_loop`). `x` is the second loop's state (length n,
/// or empty without a second loop).
pub fn reset(law: &LawParams<'_>, mem: &mut Memory, x: &mut [f64], inputs: &[f64]) {
    let r0 = inputs[law.r_index];
    let a0 = inputs[law.m_index];
    mem.prev_u = r0;
    mem.prev_pm = measured_position(law, inputs);
    mem.prev_camera = a0;
    mem.phase = 0;
    mem.u_held = 0.0;
    let Some(k) = &law.second else { return };
    let mut i = 0;
    while i < k.n {
        x[i] = 0.0;
        i += 1;
    }
    if let Some(rest) = &k.rest {
        // The value each input takes at the steady state: r0 for the reference, the
        // equilibrium measurement a* for the position (when solvable), the inputs now for
        // the others.
        let mut a_star = a0;
        if rest.solve_position {
            let mut num = r0 - rest.g[law.r_index] * r0;
            let mut j = 0;
            while j < k.m {
                if j != law.r_index && j != law.m_index {
                    num -= rest.g[j] * inputs[j];
                }
                j += 1;
            }
            a_star = num / rest.g[law.m_index];
        }
        let value = |j: usize| {
            if j == law.r_index {
                r0
            } else if j == law.m_index {
                a_star
            } else {
                inputs[j]
            }
        };
        let mut finite = true;
        let mut i = 0;
        while i < k.n {
            let mut s = rest.xs[i * k.m] * value(0);
            let mut j = 1;
            while j < k.m {
                s += rest.xs[i * k.m + j] * value(j);
                j += 1;
            }
            x[i] = s;
            finite &= s.is_finite();
            i += 1;
        }
        if !finite {
            let mut i = 0;
            while i < k.n {
                x[i] = 0.0;
                i += 1;
            }
        }
    }
    mem.u_held = second_output(k, x, inputs);
}

/// One sample of the law at `inputs`; `x` is the second loop's state and `scratch` a slice
/// of the same length; `sin` the sine of the compensation's ripple.
pub fn step(
    law: &LawParams<'_>,
    mem: &mut Memory,
    x: &mut [f64],
    scratch: &mut [f64],
    inputs: &[f64],
    sin: fn(f64) -> f64,
) -> Sample {
    let r = inputs[law.r_index];
    let p_m = measured_position(law, inputs);
    let (u, second_sample) = match &law.second {
        Some(k) if mem.phase == 0 => (second_output(k, x, inputs), true),
        Some(_) => (mem.u_held, false),
        None => (r, false),
    };
    // The first loop (eq. 4.5).
    let fl = &law.first;
    let v_m = (p_m - mem.prev_pm) / fl.dt;
    let r_dot = (u - mem.prev_u) / fl.dt;
    let f_pd = fl.p * (u - p_m) + fl.d * (r_dot - v_m);
    // The compensation acts on the slides' friction, so it follows the camera (the
    // end-effector's motion), also with a blend: the motor end swinging on a stuck slide
    // does not switch it (with the blend's velocity it fed a hunting limit cycle at the
    // stiff springs). Without a blend the camera is p_m, to the bit.
    let camera = inputs[law.m_index];
    let compensation = match &fl.compensation {
        Some(w) => w.force_with(camera, (camera - mem.prev_camera) / fl.dt, sin),
        None => 0.0,
    };
    mem.prev_camera = camera;
    let raw = compensation + f_pd;
    let force = raw.clamp(-fl.f_max, fl.f_max);
    let clipped = force != raw;
    mem.prev_u = u;
    mem.prev_pm = p_m;
    if let (Some(k), true) = (&law.second, second_sample) {
        // x⁺ = A x + B in (nalgebra's order: A x column by column, then B's columns).
        let n = k.n;
        let mut i = 0;
        while i < n {
            let mut s = k.a[i * n] * x[0];
            let mut j = 1;
            while j < n {
                s += k.a[i * n + j] * x[j];
                j += 1;
            }
            let mut j = 0;
            while j < k.m {
                s += k.b[i * k.m + j] * inputs[j];
                j += 1;
            }
            scratch[i] = s;
            i += 1;
        }
        if clipped && k.conditioned && law.anti_windup {
            // The realisable reference: F_PD is affine in u with slope P + D/T (the
            // measurement terms are fixed), so the reference giving compensation + F_PD = F
            // differs from the one sent by (F − compensation − F_PD) / (P + D/T); the first
            // loop continues as if it had received it, and the state is corrected by
            // L (u − u_r).
            let gain = fl.p + fl.d / fl.dt;
            let u_r = mem.prev_u + (force - compensation - f_pd) / gain;
            mem.prev_u = u_r;
            let excess = u - u_r;
            let mut i = 0;
            while i < n {
                scratch[i] -= k.l[i] * excess;
                i += 1;
            }
        }
        let mut i = 0;
        while i < n {
            x[i] = scratch[i];
            i += 1;
        }
        mem.u_held = u;
    }
    if let Some(k) = &law.second {
        mem.phase += 1;
        if mem.phase == k.ratio {
            mem.phase = 0;
        }
    }
    Sample { u, f_pd, force, clipped, compensation }
}
