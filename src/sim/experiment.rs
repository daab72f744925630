//! One experiment on the nonlinear XY-table: the references, the plant (both axes), the
//! camera, the first loop, optionally a second loop per axis, at 100 Hz.
//!
//! Purpose: simulate `n` samples of period T. At sample k (time kT): the camera delivers
//! `a_m[k]` (the frame of sample k−1, quantised), the encoders (when the plant has them on)
//! read θ_R, θ_L and motor 2's pulley at kT (quantised, no latency); each axis' digital controller
//! ([`crate::control::AxisLaw`]: the second loop, if any, computes the first loop's
//! reference `u`; the first loop computes the force of eq. 4.5 and clips it) runs one
//! sample, and the force is held; the plant is integrated over [kT, (k+1)T) in N sub-steps (`sim::integrator`). The
//! row recorded for sample k holds `t, r, u, a_m, F, F_PD, a_e` per axis, `a_e` the true
//! end-effector position at kT, then `enc_r_x, enc_l_x, enc_y`. A second loop reads its
//! inputs by column name among its axis' `r`, `a_m` and the encoders of sample k.
//!
//! Every run starts at rest with every coordinate of an axis at its reference's initial
//! position. The x axis' mass matrix follows the end-effector's y (λ(y) refreshed each
//! sample).
//!
//! References: plant-model.md; thesis chapters 4–5.

use crate::control::{AxisLaw, ControlLaw, SecondLoop};
use crate::sim::dynamics::{
    slide_masses, x_dof, x_mechanism, y_mechanism, EncoderAt, Mechanism, ENCODER_COLUMNS,
};
use crate::sim::integrator::{substeps, AxisState, IntegratorError, Stepper};
use crate::sim::plant::Plant;
use crate::sim::prng::derive_seed;
use crate::sim::sensor::{Camera, Encoder};
pub use crate::sim::spec::{
    Experiment, ExperimentError, Signal, SimError, YSetting, MAX_SAMPLES, MAX_STIFFNESS_N_PER_M,
    MAX_SUBSTEPS,
};
use crate::sim::Axis;
use nalgebra::{SMatrix, SVector};
use std::f64::consts::PI;

/// The recorded signals of one axis, one value per sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AxisTrace {
    /// Two-loop reference r (m).
    pub r: Vec<f64>,
    /// First-loop reference u (m) (= r without a second loop).
    pub u: Vec<f64>,
    /// Measured position a_m (m): quantised, delayed.
    pub m: Vec<f64>,
    /// Applied force F after clipping (N).
    pub f: Vec<f64>,
    /// The PD part of the first-loop force (N).
    pub f_pd: Vec<f64>,
    /// True end-effector position a_e (m).
    pub e: Vec<f64>,
}

impl AxisTrace {
    fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        AxisTrace { r: v(), u: v(), m: v(), f: v(), f_pd: v(), e: v() }
    }

    /// RMS of the tracking error `r − a_m` over all samples (m), the thesis' Fig. 4.3 figure.
    pub fn rms_tracking_error(&self) -> f64 {
        rms(self.r.iter().zip(&self.m).map(|(r, m)| r - m))
    }

    /// RMS of `r − a_e` (true position, no camera latency) (m).
    pub fn rms_true_error(&self) -> f64 {
        rms(self.r.iter().zip(&self.e).map(|(r, e)| r - e))
    }
}

fn rms(it: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in it {
        s += v * v;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// The record of one encoder.
#[derive(Debug, Clone, PartialEq)]
pub struct EncoderTrace {
    /// Its CSV column (`enc_r_x`, `enc_l_x`, `enc_y`).
    pub column: &'static str,
    /// The reading at each sample (m of belt travel): quantised, no latency.
    pub values: Vec<f64>,
}

/// The signals a second loop of `axis` may read, with their index among a sample's
/// measurements `[r_x, x_m, r_y, y_m, enc_r_x, enc_l_x, enc_y]`: its axis' reference and
/// camera, and every encoder when the plant's encoders are on.
fn readable_signals(plant: &Plant, axis: Axis) -> Vec<(String, usize)> {
    let mut readable: Vec<(String, usize)> =
        axis.law_columns().into_iter().zip([2 * axis.index(), 2 * axis.index() + 1]).collect();
    let n_enc = if plant.encoders.enabled { ENCODER_COLUMNS.len() } else { 0 };
    readable
        .extend(ENCODER_COLUMNS[..n_enc].iter().enumerate().map(|(j, c)| (c.to_string(), 4 + j)));
    readable
}

/// The CSV columns a controller of `axis` may read with this plant (`r_x, x_m`, and the
/// encoders `enc_r_x, enc_l_x, enc_y` when they are on), or the first of `inputs` it may not,
/// with the reason, as [`SimError::UnmeasuredInput`].
pub fn check_readable(plant: &Plant, axis: Axis, inputs: &[String]) -> Result<(), SimError> {
    let readable = readable_signals(plant, axis);
    match inputs.iter().find(|c| !readable.iter().any(|(name, _)| name == *c)) {
        None => Ok(()),
        Some(column) => Err(SimError::UnmeasuredInput {
            axis: axis.label(),
            column: column.clone(),
            readable: readable.into_iter().map(|(name, _)| name).collect(),
            encoders_off: !plant.encoders.enabled && ENCODER_COLUMNS.contains(&column.as_str()),
        }),
    }
}

/// What a simulation returns.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// x axis.
    pub x: AxisTrace,
    /// y axis.
    pub y: AxisTrace,
    /// The encoders `enc_r_x`, `enc_l_x`, `enc_y` in this order (empty when the plant's
    /// encoders are off).
    pub encoders: Vec<EncoderTrace>,
    /// Samples at which the force was clipped, `[x, y]`.
    pub clips: [usize; 2],
    /// Sub-steps per sample `[x, y]`.
    pub substeps: [usize; 2],
    /// The integration steps h `[x, y]` (s).
    pub h_s: [f64; 2],
    /// Warnings (clipping, conditioning, range).
    pub warnings: Vec<String>,
}

/// Options of a simulation that are not part of the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Multiplies the number of sub-steps (2 halves the step; for convergence checks).
    pub substep_factor: usize,
    /// Hanus conditioning of the second loop when the first loop clips (default on; off
    /// shows the windup it prevents).
    pub anti_windup: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions { substep_factor: 1, anti_windup: true }
    }
}

/// The fixed parts of one axis for `N` coordinates (the x mass matrix's slide block varies).
struct AxisSim<const N: usize> {
    m0: SMatrix<f64, N, N>,
    c: SMatrix<f64, N, N>,
    k: SMatrix<f64, N, N>,
    b: SVector<f64, N>,
    contacts: Vec<usize>,
    /// Friction of each contact: mean W̄, ripple, period.
    friction: Vec<(f64, f64, f64)>,
    /// Indices of the slides (x axis): the slide block of M depends on λ.
    slides: Option<[usize; 2]>,
    output: SVector<f64, N>,
    encoders: Vec<EncoderAt>,
    stepper: Stepper<N>,
    state: AxisState<N>,
    lambda: f64,
    h: f64,
}

impl<const N: usize> AxisSim<N> {
    fn new(
        mech: &Mechanism,
        slides: Option<[usize; 2]>,
        friction: Vec<(f64, f64, f64)>,
        h: f64,
        initial: f64,
        lambda: f64,
    ) -> Result<Self, IntegratorError> {
        let m = SMatrix::<f64, N, N>::from_fn(|i, j| mech.m[(i, j)]);
        let mut m0 = m;
        if let Some([i, j]) = slides {
            for (a, b) in [(i, i), (i, j), (j, i), (j, j)] {
                m0[(a, b)] = 0.0;
            }
        }
        let c = SMatrix::<f64, N, N>::from_fn(|i, j| mech.c[(i, j)]);
        let k = SMatrix::<f64, N, N>::from_fn(|i, j| mech.k[(i, j)]);
        let b = SVector::<f64, N>::from_fn(|i, _| mech.b[i]);
        let contacts = if friction.is_empty() { Vec::new() } else { mech.contacts.clone() };
        let stepper = Stepper::from_matrices(&m, &c, &k, &b, &contacts, h)?;
        let output = SVector::<f64, N>::from_fn(|i, _| mech.output[i]);
        Ok(AxisSim {
            m0,
            c,
            k,
            b,
            contacts,
            friction,
            slides,
            output,
            encoders: mech.encoders.clone(),
            stepper,
            state: AxisState::at_rest(initial),
            lambda,
            h,
        })
    }

    /// Refreshes the λ-dependent mass matrix and output (x axis).
    fn set_lambda(&mut self, plant: &Plant, lambda: f64) -> Result<(), IntegratorError> {
        let Some([i, j]) = self.slides else { return Ok(()) };
        if lambda == self.lambda {
            return Ok(());
        }
        let s = slide_masses(plant, lambda);
        let mut m = self.m0;
        m[(i, i)] += s[0][0];
        m[(i, j)] += s[0][1];
        m[(j, i)] += s[1][0];
        m[(j, j)] += s[1][1];
        self.stepper =
            Stepper::from_matrices(&m, &self.c, &self.k, &self.b, &self.contacts, self.h)?;
        self.output[i] = 1.0 - lambda;
        self.output[j] = lambda;
        self.lambda = lambda;
        Ok(())
    }

    fn position(&self) -> f64 {
        self.output.dot(&self.state.q)
    }

    /// The true coordinates the encoders read, in column order, appended to `out`.
    fn encoder_positions(&self, out: &mut Vec<f64>) {
        out.extend(self.encoders.iter().map(|e| self.state.q[e.coordinate]));
    }

    fn advance(&mut self, force: f64, substeps: usize) {
        for _ in 0..substeps {
            let mut w = [0.0; 2];
            for (slot, (&ci, &(mean, ripple, period))) in
                self.contacts.iter().zip(&self.friction).enumerate()
            {
                w[slot] = mean * (1.0 + ripple * (2.0 * PI * self.state.q[ci] / period).sin());
            }
            self.stepper.step(&mut self.state, force, w);
        }
    }
}

enum XSim {
    Four(Box<AxisSim<4>>),
    Two(Box<AxisSim<2>>),
}

impl XSim {
    fn position(&self) -> f64 {
        match self {
            XSim::Four(a) => a.position(),
            XSim::Two(a) => a.position(),
        }
    }
    fn encoder_positions(&self, out: &mut Vec<f64>) {
        match self {
            XSim::Four(a) => a.encoder_positions(out),
            XSim::Two(a) => a.encoder_positions(out),
        }
    }
    fn set_lambda(&mut self, plant: &Plant, lambda: f64) -> Result<(), IntegratorError> {
        match self {
            XSim::Four(a) => a.set_lambda(plant, lambda),
            XSim::Two(a) => a.set_lambda(plant, lambda),
        }
    }
    fn advance(&mut self, force: f64, substeps: usize) {
        match self {
            XSim::Four(a) => a.advance(force, substeps),
            XSim::Two(a) => a.advance(force, substeps),
        }
    }
}

/// The numbers of sub-steps per sample `[x, y]` for torsion stiffness `k` (see
/// `sim::integrator`): from each axis' highest undamped mode (x: over the y range).
pub fn substeps_for(plant: &Plant, k_n_per_m: f64) -> [usize; 2] {
    let range = plant.y.range_m;
    let w_y = y_mechanism(plant).max_natural_frequency().unwrap_or(0.0);
    let mut w_x: f64 = 0.0;
    for i in 0..=4 {
        let y = -range + 2.0 * range * i as f64 / 4.0;
        let mech = x_mechanism(plant, k_n_per_m, plant.lambda(y));
        w_x = w_x.max(mech.max_natural_frequency().unwrap_or(0.0));
    }
    let s = &plant.integrator;
    [w_x, w_y].map(|w| substeps(plant.sample_time_s, w, s.max_omega_h, s.min_substeps))
}

/// Runs an experiment with optional second loops `(axis, controller)` (at most one per axis).
pub fn simulate(
    plant: &Plant,
    exp: &Experiment,
    second_loops: &[(Axis, SecondLoop)],
    options: &SimOptions,
) -> Result<RunResult, SimError> {
    exp.validate(plant)?;
    let dt = plant.sample_time_s;
    let (r_x, r_y) = exp.references_for(plant, !second_loops.is_empty());
    let n = r_x.len();
    let nsub = substeps_for(plant, exp.k_n_per_m).map(|n| n * options.substep_factor.max(1));
    for (axis, &substeps) in ["x", "y"].iter().zip(&nsub) {
        if substeps > MAX_SUBSTEPS {
            return Err(SimError::TooManySubsteps { axis, substeps });
        }
    }
    let [hx, hy] = nsub.map(|n| dt / n as f64);
    let mut warnings = Vec::new();

    let (x0, y0) = (r_x[0], r_y[0]);
    let lambda0 = plant.lambda(y0);
    let fx = &plant.x;
    let x_friction = if plant.friction {
        vec![
            (fx.friction_mean_n[0], fx.friction_ripple, fx.friction_ripple_period_m),
            (fx.friction_mean_n[1], fx.friction_ripple, fx.friction_ripple_period_m),
        ]
    } else {
        Vec::new()
    };
    let y_friction = if plant.friction {
        vec![(plant.y.friction_mean_n, plant.y.friction_ripple, plant.y.friction_ripple_period_m)]
    } else {
        Vec::new()
    };
    let xm = x_mechanism(plant, exp.k_n_per_m, lambda0);
    let mut xsim = if x_dof(plant) == 4 {
        XSim::Four(Box::new(AxisSim::new(&xm, Some([2, 3]), x_friction, hx, x0, lambda0)?))
    } else {
        XSim::Two(Box::new(AxisSim::new(&xm, Some([0, 1]), x_friction, hx, x0, lambda0)?))
    };
    let mut ysim = AxisSim::<2>::new(&y_mechanism(plant), None, y_friction, hy, y0, 0.0)?;

    let noise_x = derive_seed(exp.seed, &format!("{}/noise-x", exp.name()));
    let noise_y = derive_seed(exp.seed, &format!("{}/noise-y", exp.name()));
    let mut cams =
        [Camera::new(&plant.sensor, x0, noise_x), Camera::new(&plant.sensor, y0, noise_y)];
    let fl = &plant.first_loop;
    let first = [
        fl.x.law(plant.x.force_limit_n, dt, plant.friction),
        fl.y.law(plant.y.force_limit_n, dt, plant.friction),
    ];
    let mut outer: [Option<SecondLoop>; 2] = [None, None];
    for (axis, k) in second_loops {
        if !k.is_conditioned() {
            warnings.push(format!(
                "{} controller has no feed-through from r to u: run without anti-windup conditioning",
                axis.label()
            ));
        }
        outer[axis.index()] = Some(k.clone());
    }
    let [first_x, first_y] = first;
    let [outer_x, outer_y] = outer;
    let mut laws = [
        AxisLaw::new(Axis::X, first_x, outer_x).with_anti_windup(options.anti_windup),
        AxisLaw::new(Axis::Y, first_y, outer_y).with_anti_windup(options.anti_windup),
    ];
    // This sample's measured signals: [r_x, x_m, r_y, y_m, enc_r_x, enc_l_x, enc_y] (the
    // encoders when on). Each law's inputs by name among its axis' r and a_m and the
    // encoders.
    let encoder = plant.encoders.enabled.then(|| Encoder::new(&plant.encoders));
    let n_enc = if encoder.is_some() { ENCODER_COLUMNS.len() } else { 0 };
    let mut sources: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
    for (law, src) in laws.iter().zip(sources.iter_mut()) {
        let axis = law.axis();
        let readable = readable_signals(plant, axis);
        for column in law.inputs() {
            match readable.iter().find(|(name, _)| name == column) {
                Some(&(_, index)) => src.push(index),
                None => {
                    return Err(SimError::UnmeasuredInput {
                        axis: axis.label(),
                        column: column.clone(),
                        readable: readable.into_iter().map(|(name, _)| name).collect(),
                        encoders_off: encoder.is_none()
                            && ENCODER_COLUMNS.contains(&column.as_str()),
                    })
                }
            }
        }
    }
    let mut inputs = [vec![0.0; sources[0].len()], vec![0.0; sources[1].len()]];
    let mut signals = Vec::with_capacity(4 + n_enc);
    let mut encoders: Vec<EncoderTrace> = ENCODER_COLUMNS[..n_enc]
        .iter()
        .map(|&column| EncoderTrace { column, values: Vec::with_capacity(n) })
        .collect();

    let refs = [&r_x, &r_y];
    let mut traces = [AxisTrace::with_capacity(n), AxisTrace::with_capacity(n)];
    let mut t = Vec::with_capacity(n);
    let mut clips = [0usize; 2];
    let mut max_abs_y: f64 = 0.0;
    #[allow(clippy::needless_range_loop)] // k indexes both references and is the sample number
    for k in 0..n {
        let tk = k as f64 * dt;
        t.push(tk);
        let pos = [xsim.position(), ysim.position()];
        for (i, a_e) in pos.iter().enumerate() {
            if !a_e.is_finite() || a_e.abs() > 1e6 {
                return Err(SimError::Diverged { t: tk, axis: if i == 0 { "x" } else { "y" } });
            }
        }
        // Every measurement of sample k before any law runs (the camera's streams are one
        // per axis, so the order does not change them).
        signals.clear();
        for i in 0..2 {
            signals.push(refs[i][k]);
            signals.push(cams[i].measure(pos[i]));
        }
        if let Some(enc) = &encoder {
            xsim.encoder_positions(&mut signals);
            ysim.encoder_positions(&mut signals);
            for (j, trace) in encoders.iter_mut().enumerate() {
                let reading = enc.measure(signals[4 + j]);
                signals[4 + j] = reading;
                trace.values.push(reading);
            }
        }
        let mut forces = [0.0; 2];
        for i in 0..2 {
            let a_e = pos[i];
            let (r, a_m) = (signals[2 * i], signals[2 * i + 1]);
            for (v, &s) in inputs[i].iter_mut().zip(&sources[i]) {
                *v = signals[s];
            }
            if k == 0 {
                // Each law starts at rest at the first sample's inputs: the reference and the
                // camera's frame of the rest position (with a latency, the quantised start),
                // so that sample 0 sees no velocity (and no compensation). An exported law
                // is reset with the same row.
                laws[i].reset(&inputs[i]);
            }
            let out = laws[i].sample(&inputs[i]);
            if out.clipped {
                clips[i] += 1;
            }
            let tr = &mut traces[i];
            tr.r.push(r);
            tr.u.push(out.u);
            tr.m.push(a_m);
            tr.f.push(out.force);
            tr.f_pd.push(out.f_pd);
            tr.e.push(a_e);
            forces[i] = out.force;
        }
        max_abs_y = max_abs_y.max(pos[1].abs());
        xsim.set_lambda(plant, plant.lambda(pos[1]))?;
        xsim.advance(forces[0], nsub[0]);
        ysim.advance(forces[1], nsub[1]);
    }
    for (i, &c) in clips.iter().enumerate() {
        if c > 0 {
            let limit = if i == 0 { plant.x.force_limit_n } else { plant.y.force_limit_n };
            warnings.push(format!(
                "{} force clipped at ±{limit} N in {c} of {n} samples",
                if i == 0 { "x" } else { "y" }
            ));
        }
    }
    if max_abs_y > plant.y.range_m + 0.01 {
        warnings.push(format!(
            "the end-effector reached y = ±{max_abs_y:.4} m, beyond the travel ±{} m",
            plant.y.range_m
        ));
    }
    let [x, y] = traces;
    Ok(RunResult { t, x, y, encoders, clips, substeps: nsub, h_s: [hx, hy], warnings })
}

#[cfg(test)]
mod tests;
