//! The linearisation of the first-loop system (friction and its compensation left out,
//! the quantiser taken as identity) as a discrete state space at the first loop's sample
//! time, from the first loop's reference u to the measured position a_m.
//!
//! Purpose: for the x axis at a fixed end-effector position y and torsion stiffness k (and
//! for the y axis), build
//! ```text
//!     ξ[k+1] = A ξ[k] + B u[k],   [a_m; F_PD; a_e][k] = C ξ[k] + D u[k]
//! ```
//! with `ξ = [q; q̇ (2n); a_e[k−1] … a_e[k−L−1] (L+1); u[k−1]]` (n coordinates of the
//! axis, L the camera latency in samples): the plant `M q̈ + C q̇ + K q = b F` discretised
//! exactly with a zero-order hold on F, the camera `a_m[k] = a_e[k−L]`, and the PD of
//! eq. 4.5 `F = P (u − a_m) + (D/T)(u − u[k−1] − a_m + a_m[k−1])`. A first loop that blends
//! the axis' motor encoder θ into its measurement at weight α (`first_loop.<axis>.
//! encoder_weight`) acts on `p_m = (1 − α) a_m + α θ` instead, θ read at the sample, and the
//! state gains θ[k−1] after u[k−1]. The continuous plant (F → a_e) is available too
//! ([`plant_x`], [`plant_y`]).
//!
//! With the plant's encoders on, [`first_loop_x_measured`] and [`first_loop_y_measured`]
//! add their outputs, named by the run's CSV columns: `enc_r_x = θ_R[k]`, `enc_l_x = θ_L[k]`
//! (x) and `enc_y = pulley[k]` (y), rows of the plant's position states with no delay and no
//! feed-through (the encoders read the coordinates at the sample, the quantiser taken as
//! identity), so that a controller reading them can be closed by name
//! (`eval::linear::two_loop_closed_loop_named`).
//!
//! Method: ZOH by the matrix exponential of the augmented matrix,
//! `exp([[A_c, B_c], [0, 0]] T) = [[A_d, B_d], [0, I]]` (nalgebra's Padé scaling and
//! squaring); the delay line and the PD are exact difference equations.
//!
//! References: plant-model.md ("Friction, integration": "the simulator can also return its
//! linearisation (friction left out) at a fixed y"); K. J. Åström, B. Wittenmark,
//! Computer-Controlled Systems, 3rd ed., 1997, §2.3 (sampling with a ZOH). Cf. MATLAB
//! `c2d(sys, T, 'zoh')` followed by `feedback`.
//!
//! Numerical aspects: one exponential of a (2n+1) × (2n+1) matrix (‖A_c T‖ ≈ 13 for the
//! stiffest spring: a few squarings); O(n³).
//!
//! Errors: [`LinearizeError`] for y outside the travel, a stiffness that is not positive, or
//! a mass matrix that is not positive definite.

use crate::control::Axis;
use crate::linalg::Mat;
use crate::lti::{StateSpace, TimeBase};
use crate::sim::dynamics::{x_mechanism, y_mechanism, EncoderAt, Mechanism};
use crate::sim::plant::{PdAxis, Plant};

/// Why a linearisation cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearizeError {
    /// y outside the travel.
    #[error("y = {y} m is outside the travel ±{range} m")]
    YOutOfRange {
        /// The value.
        y: f64,
        /// The travel.
        range: f64,
    },
    /// Stiffness not positive.
    #[error("expected a positive torsion stiffness in N/m, found {0}")]
    BadStiffness(f64),
    /// The mass matrix is not positive definite.
    #[error("the mass matrix is not positive definite")]
    MassNotPositiveDefinite,
}

fn x_mech(plant: &Plant, k_n_per_m: f64, y_m: f64) -> Result<Mechanism, LinearizeError> {
    if !(k_n_per_m.is_finite() && k_n_per_m > 0.0) {
        return Err(LinearizeError::BadStiffness(k_n_per_m));
    }
    if !(y_m.is_finite() && y_m.abs() <= plant.y.range_m) {
        return Err(LinearizeError::YOutOfRange { y: y_m, range: plant.y.range_m });
    }
    Ok(x_mechanism(plant, k_n_per_m, plant.lambda(y_m)))
}

/// The continuous x plant from F_x (N) to the end-effector's x_e (m) at fixed y, friction
/// left out (2n states).
pub fn plant_x(plant: &Plant, k_n_per_m: f64, y_m: f64) -> Result<StateSpace, LinearizeError> {
    x_mech(plant, k_n_per_m, y_m)?.to_statespace().ok_or(LinearizeError::MassNotPositiveDefinite)
}

/// The continuous y plant from F_y (N) to the end-effector's y_e (m), friction left out.
pub fn plant_y(plant: &Plant) -> Result<StateSpace, LinearizeError> {
    y_mechanism(plant).to_statespace().ok_or(LinearizeError::MassNotPositiveDefinite)
}

/// ZOH discretisation of a continuous single-input system: `(A_d, B_d)`.
pub fn zoh(sys: &StateSpace, dt: f64) -> (Mat, Mat) {
    let (n, m) = (sys.nstates(), sys.ninputs());
    let mut aug = Mat::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(&sys.a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(&sys.b * dt));
    let e = aug.exp();
    (e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, m)).into_owned())
}

/// The first loop closed around a continuous plant (F → a_e), outputs `[a_m, F_PD, a_e]`.
/// `encoder` is the plant state (a coordinate of q) of the axis' motor encoder, read when
/// the first loop blends it into its measurement (`pd.encoder_weight` = α ≠ 0): the PD then
/// acts on `p_m[k] = (1 − α) a_m[k] + α θ[k]` (the encoder at the sample, no delay), and the
/// state gains θ[k−1] after u[k−1].
pub fn close_first_loop(
    plant_c: &StateSpace,
    pd: &PdAxis,
    dt: f64,
    latency: usize,
    encoder: usize,
) -> StateSpace {
    let (ad, bd) = zoh(plant_c, dt);
    let np = plant_c.nstates();
    let nd = latency + 1;
    let alpha = pd.encoder_weight;
    let blended = alpha != 0.0;
    let ns = np + nd + 1 + usize::from(blended);
    let iu = np + nd; // u[k−1]
    let ith = iu + 1; // θ[k−1], with a blend
    let ce = plant_c.c.row(0).into_owned();
    // a_m[k] and a_m[k−1] as rows over the state.
    let mut am = Mat::zeros(1, ns);
    if latency == 0 {
        am.view_mut((0, 0), (1, np)).copy_from(&ce);
    } else {
        am[(0, np + latency - 1)] = 1.0;
    }
    let mut am_prev = Mat::zeros(1, ns);
    am_prev[(0, np + latency)] = 1.0;
    // The PD's measurement p_m[k] and p_m[k−1]: the camera, or the blend.
    let (pm, pm_prev) = if blended {
        let mut th = Mat::zeros(1, ns);
        th[(0, encoder)] = 1.0;
        let mut th_prev = Mat::zeros(1, ns);
        th_prev[(0, ith)] = 1.0;
        (&am * (1.0 - alpha) + &th * alpha, &am_prev * (1.0 - alpha) + &th_prev * alpha)
    } else {
        (am.clone(), am_prev)
    };
    let (p, d) = (pd.p(), pd.d() / dt);
    // F = (P + D/T) u − (P + D/T) p_m + (D/T) p_m[k−1] − (D/T) u[k−1]
    let mut f_row = &pm * (-(p + d)) + &pm_prev * d;
    f_row[(0, iu)] -= d;
    let f_u = p + d;
    let mut a = Mat::zeros(ns, ns);
    let mut b = Mat::zeros(ns, 1);
    // Plant.
    a.view_mut((0, 0), (np, np)).copy_from(&ad);
    let bf = &bd * &f_row;
    let mut top = a.view_mut((0, 0), (np, ns));
    top += &bf;
    b.view_mut((0, 0), (np, 1)).copy_from(&(&bd * f_u));
    // Delay line: d1⁺ = a_e, d_j⁺ = d_{j−1}.
    a.view_mut((np, 0), (1, np)).copy_from(&ce);
    for j in 1..nd {
        a[(np + j, np + j - 1)] = 1.0;
    }
    // u[k−1]⁺ = u; θ[k−1]⁺ = θ.
    b[(iu, 0)] = 1.0;
    if blended {
        a[(ith, encoder)] = 1.0;
    }
    let mut c = Mat::zeros(3, ns);
    c.view_mut((0, 0), (1, ns)).copy_from(&am);
    c.view_mut((1, 0), (1, ns)).copy_from(&f_row);
    c.view_mut((2, 0), (1, np)).copy_from(&ce);
    let mut dm = Mat::zeros(3, 1);
    dm[(1, 0)] = f_u;
    StateSpace::new(a, b, c, dm, TimeBase::Discrete { dt }).expect("dimensions are consistent")
}

/// The coordinate of the axis' motor encoder ([`Axis::motor_encoder_column`]) in a
/// mechanism's q (every mechanism lists its axis' encoders).
fn motor_encoder(mech: &Mechanism, axis: Axis) -> usize {
    let column = axis.motor_encoder_column();
    mech.encoders
        .iter()
        .find(|e| e.column == column)
        .map(|e| e.coordinate)
        .expect("every mechanism lists its axis' motor encoder")
}

/// The x first loop at torsion stiffness `k_n_per_m` and fixed `y_m`, outputs
/// `[x_m, F_PD_x, x_e]`, input `u_x`.
pub fn first_loop_x_outputs(
    plant: &Plant,
    k_n_per_m: f64,
    y_m: f64,
) -> Result<StateSpace, LinearizeError> {
    let mech = x_mech(plant, k_n_per_m, y_m)?;
    let pc = mech.to_statespace().ok_or(LinearizeError::MassNotPositiveDefinite)?;
    Ok(close_first_loop(
        &pc,
        &plant.first_loop.x,
        plant.sample_time_s,
        plant.sensor.latency_samples,
        motor_encoder(&mech, Axis::X),
    ))
}

/// The y first loop, outputs `[y_m, F_PD_y, y_e]`, input `u_y`.
pub fn first_loop_y_outputs(plant: &Plant) -> Result<StateSpace, LinearizeError> {
    let mech = y_mechanism(plant);
    let pc = mech.to_statespace().ok_or(LinearizeError::MassNotPositiveDefinite)?;
    Ok(close_first_loop(
        &pc,
        &plant.first_loop.y,
        plant.sample_time_s,
        plant.sensor.latency_samples,
        motor_encoder(&mech, Axis::Y),
    ))
}

/// A linearised first loop with its outputs named by the run's CSV columns.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredFirstLoop {
    /// Input u; outputs `[a_m, F_pd, a_e]` then the axis' encoders.
    pub sys: StateSpace,
    /// The outputs' columns, e.g. `["x_m", "F_pd_x", "x_e", "enc_r_x", "enc_l_x"]`.
    pub outputs: Vec<String>,
}

/// `close_first_loop`'s system with rows for the encoders appended: each reads its
/// coordinate, the `coordinate`-th of the plant's states `[q; q̇]` (first in the state).
fn with_encoders(sys: StateSpace, encoders: &[EncoderAt], axis: &str) -> MeasuredFirstLoop {
    let (p, ns) = (sys.noutputs(), sys.nstates());
    let mut c = Mat::zeros(p + encoders.len(), ns);
    c.view_mut((0, 0), (p, ns)).copy_from(&sys.c);
    for (i, e) in encoders.iter().enumerate() {
        c[(p + i, e.coordinate)] = 1.0;
    }
    let mut d = Mat::zeros(p + encoders.len(), 1);
    d.view_mut((0, 0), (p, 1)).copy_from(&sys.d);
    let mut outputs: Vec<String> =
        [format!("{axis}_m"), format!("F_pd_{axis}"), format!("{axis}_e")].into();
    outputs.extend(encoders.iter().map(|e| e.column.to_string()));
    let sys = StateSpace::new(sys.a, sys.b, c, d, sys.time).expect("rows of a valid system");
    MeasuredFirstLoop { sys, outputs }
}

/// The x first loop at torsion stiffness `k_n_per_m` and fixed `y_m` with its outputs
/// named: `[x_m, F_pd_x, x_e]`, then `enc_r_x, enc_l_x` when the plant's encoders are on.
pub fn first_loop_x_measured(
    plant: &Plant,
    k_n_per_m: f64,
    y_m: f64,
) -> Result<MeasuredFirstLoop, LinearizeError> {
    let mech = x_mech(plant, k_n_per_m, y_m)?;
    let sys = first_loop_x_outputs(plant, k_n_per_m, y_m)?;
    let encoders = if plant.encoders.enabled { &mech.encoders[..] } else { &[] };
    Ok(with_encoders(sys, encoders, "x"))
}

/// The y first loop with its outputs named: `[y_m, F_pd_y, y_e]`, then `enc_y` when the
/// plant's encoders are on.
pub fn first_loop_y_measured(plant: &Plant) -> Result<MeasuredFirstLoop, LinearizeError> {
    let mech = y_mechanism(plant);
    let sys = first_loop_y_outputs(plant)?;
    let encoders = if plant.encoders.enabled { &mech.encoders[..] } else { &[] };
    Ok(with_encoders(sys, encoders, "y"))
}

fn first_output(sys: StateSpace) -> StateSpace {
    let c = sys.c.rows(0, 1).into_owned();
    let d = sys.d.rows(0, 1).into_owned();
    StateSpace::new(sys.a, sys.b, c, d, sys.time).expect("a row of a valid system")
}

/// The x first loop from u_x to x_m (SISO, discrete at the plant's sample time), at fixed
/// y and torsion stiffness, friction off, quantiser as identity, camera delay included.
pub fn first_loop_x(plant: &Plant, k_n_per_m: f64, y_m: f64) -> Result<StateSpace, LinearizeError> {
    first_loop_x_outputs(plant, k_n_per_m, y_m).map(first_output)
}

/// The y first loop from u_y to y_m (SISO).
pub fn first_loop_y(plant: &Plant) -> Result<StateSpace, LinearizeError> {
    first_loop_y_outputs(plant).map(first_output)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::dynamics::tests::default_plant;
    use nalgebra::Complex;

    /// The pole of largest modulus: (|z|, angle / T in rad/s).
    pub(crate) fn dominant_pole(sys: &StateSpace) -> (f64, f64) {
        let dt = sys.time.dt().unwrap();
        let ev = sys.a.complex_eigenvalues();
        let z: &Complex<f64> =
            ev.iter().max_by(|a, b| a.norm().partial_cmp(&b.norm()).unwrap()).unwrap();
        (z.norm(), z.im.atan2(z.re).abs() / dt)
    }

    fn max_pole(sys: &StateSpace) -> f64 {
        sys.a.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max)
    }

    #[test]
    fn static_gain_is_one() {
        // PD with P > 0 and no friction: a constant u is tracked exactly, a_m = u.
        let p = default_plant();
        for (sys, name) in
            [(first_loop_x(&p, 4600.0, 0.25).unwrap(), "x"), (first_loop_y(&p).unwrap(), "y")]
        {
            let n = sys.nstates();
            let x = (Mat::identity(n, n) - &sys.a).lu().solve(&sys.b).unwrap();
            let g = (&sys.c * x + &sys.d)[(0, 0)];
            assert!((g - 1.0).abs() < 1e-9, "{name}: {g}");
        }
    }

    #[test]
    fn the_encoder_outputs_follow_u_at_rest_with_no_feed_through() {
        // At DC every coordinate sits at u (no friction): each encoder's gain is 1; an
        // encoder reads the coordinates, so u reaches it through the plant only (D = 0).
        let p = default_plant();
        for (m, name) in [
            (first_loop_x_measured(&p, 4600.0, -0.1).unwrap(), "x"),
            (first_loop_y_measured(&p).unwrap(), "y"),
        ] {
            let sys = &m.sys;
            let n = sys.nstates();
            let x = (Mat::identity(n, n) - &sys.a).lu().solve(&sys.b).unwrap();
            let g = &sys.c * x + &sys.d;
            for (i, o) in m.outputs.iter().enumerate().skip(3) {
                assert!(o.starts_with("enc_"), "{name}: {o}");
                assert!((g[(i, 0)] - 1.0).abs() < 1e-9, "{name}: {o}: {}", g[(i, 0)]);
                assert_eq!(sys.d[(i, 0)], 0.0);
            }
            // The named system's first rows are the unnamed one's.
            let plain = if name == "x" {
                first_loop_x_outputs(&p, 4600.0, -0.1).unwrap()
            } else {
                first_loop_y_outputs(&p).unwrap()
            };
            assert_eq!(sys.c.rows(0, 3), plain.c);
            assert_eq!(sys.a, plain.a);
        }
    }

    #[test]
    fn worst_case_x_resonance_of_plant_model_md() {
        // plant-model.md table: k = 4.6 kN/m, y = +0.25: stable, pole at ≈ 24.2 rad/s with
        // |z| ≈ 0.995; the band is "stable, resonance 18–30 rad/s".
        let p = default_plant();
        let sys = first_loop_x(&p, 4600.0, 0.25).unwrap();
        let (r, w) = dominant_pole(&sys);
        assert!(r < 1.0, "|z| = {r}");
        assert!((18.0..30.0).contains(&w), "{w} rad/s, |z| = {r}");
        // Stable for every spring and fixed y (the thesis' ω0x = 3 choice).
        for &k in &p.springs_n_per_m {
            for y in [-0.25, -0.125, 0.0, 0.125, 0.25] {
                let m = max_pole(&first_loop_x(&p, k, y).unwrap());
                assert!(m < 1.0, "k = {k}, y = {y}: {m}");
            }
        }
    }

    #[test]
    fn raising_omega0x_destabilises_the_worst_case() {
        // plant-model.md: "unstable for some ω0x ≤ 5" (reference simulation: at 4).
        let mut p = default_plant();
        let unstable = (30..=50).map(|i| i as f64 / 10.0).find(|&w0| {
            p.first_loop.x.omega0_rad_s = w0;
            max_pole(&first_loop_x(&p, 4600.0, 0.25).unwrap()) >= 1.0
        });
        assert!(matches!(unstable, Some(w) if w > 3.0 && w <= 5.0), "{unstable:?}");
    }

    #[test]
    fn y_loop_stable_at_20_unstable_below_35() {
        // plant-model.md: "stable at 20 (|z| ≈ 0.90), unstable ≤ 35".
        let mut p = default_plant();
        let m20 = max_pole(&first_loop_y(&p).unwrap());
        assert!(m20 < 1.0, "{m20}");
        let unstable = (200..=350).map(|i| i as f64 / 10.0).find(|&w0| {
            p.first_loop.y.omega0_rad_s = w0;
            max_pole(&first_loop_y(&p).unwrap()) >= 1.0
        });
        assert!(unstable.is_some(), "stable up to 35 rad/s");
    }
}

#[cfg(test)]
mod frequency_tests {
    use super::*;
    use crate::sim::dynamics::tests::default_plant;
    use nalgebra::{Complex, DMatrix};

    /// |G(jω)| of a SISO continuous system.
    fn gain(s: &StateSpace, omega: f64) -> f64 {
        let n = s.nstates();
        let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            let d = if i == j { Complex::new(0.0, omega) } else { Complex::new(0.0, 0.0) };
            d - Complex::new(s.a[(i, j)], 0.0)
        });
        let x = m.lu().solve(&s.b.map(|v| Complex::new(v, 0.0))).unwrap();
        (0..n).map(|j| x[(j, 0)] * s.c[(0, j)]).sum::<Complex<f64>>().norm()
    }

    /// The largest ratio (dB) of end-effector to rigid body `1/(m ω²)` on a log grid in
    /// [lo, hi] rad/s, and where.
    fn peak(p: &Plant, y: f64, lo: f64, hi: f64) -> (f64, f64) {
        let s = plant_x(p, 4600.0, y).unwrap();
        let m: f64 = 39.4;
        (0..2000)
            .map(|i| {
                let w = lo * (hi / lo).powf(i as f64 / 1999.0);
                (20.0 * (gain(&s, w) * m * w * w).log10(), w)
            })
            .fold((f64::NEG_INFINITY, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    }

    #[test]
    fn torsion_and_belt_peaks_of_plant_model_md() {
        // plant-model.md table: k = 4.6 kN/m, +13.5 dB at 24.9 rad/s at y = +0.25 (band: peak
        // 20–30 rad/s, ≥ 6 dB smaller at −0.25); belt peak +13.6 dB at 69 rad/s at y = −0.25
        // (band 50–100 rad/s).
        let p = default_plant();
        let (db_plus, w_plus) = peak(&p, 0.25, 5.0, 40.0);
        assert!((20.0..30.0).contains(&w_plus) && db_plus > 6.0, "{db_plus} dB at {w_plus}");
        let (db_minus, _) = peak(&p, -0.25, 20.0, 30.0);
        assert!(db_plus - db_minus >= 6.0, "{db_plus} vs {db_minus}");
        let (db_belt, w_belt) = peak(&p, -0.25, 40.0, 200.0);
        assert!((50.0..100.0).contains(&w_belt) && db_belt > 6.0, "{db_belt} dB at {w_belt}");
    }
}
