//! Linear checks of a two-loop design: the simulator's friction-free linearisation closed
//! with the controller, and the robust-stability check against identified models.
//!
//! The controller `K = [Cpf, −Cfb]` has inputs `[r, a_m]` and output `u`; the first-loop
//! system `G` (model or linearisation) maps `u` to `a_m`. The closed loop is formed as the
//! lower LFT of `P = [r; u] ↦ [r − a_m; r; a_m]` with K (cf. `lti::connect::lft_lower`), so
//! the two-loop tracking error `e = r − a_m` is its output and its poles are the
//! closed-loop poles.
//!
//! A multi-measurement controller (inputs named by the run's CSV columns, e.g. `[r_x, x_m,
//! enc_r_x]`) is closed by name around a first-loop system whose outputs are named
//! ([`two_loop_closed_loop_named`], with `sim::linearize::first_loop_x_measured`): P's
//! measurement rows are then the controller's inputs in its order.
//!
//! Sample times: when G and K share one, the check is done in discrete time (pole radius);
//! otherwise both are mapped to continuous time by the inverse Tustin map (which maps the
//! open unit disk onto the open left half plane, so stability is decided the same way) and
//! the largest real part of the poles is reported.

use crate::error::{Error, Result};
use crate::linalg::Mat;
use crate::lti::connect::lft_lower;
use crate::lti::discretize::d2c_tustin;
use crate::lti::poles::{poles, EigenError};
use crate::lti::{StateSpace, TimeBase};
use nalgebra::Complex;

/// The two-loop closed loop from r to `e = r − a_m` of the first-loop system `g` (u → a_m)
/// and the controller `k` ([r, a_m] → u), both on the same time base.
pub fn two_loop_closed_loop(g: &StateSpace, k: &StateSpace) -> Result<StateSpace> {
    if g.ninputs() != 1 || g.noutputs() != 1 {
        return Err(Error::input(format!(
            "the first-loop system must be SISO (u → a_m), found {} inputs and {} outputs",
            g.ninputs(),
            g.noutputs()
        )));
    }
    let n = g.nstates();
    let mut b = Mat::zeros(n, 2);
    b.column_mut(1).copy_from(&g.b.column(0));
    let mut c = Mat::zeros(3, n);
    for j in 0..n {
        c[(0, j)] = -g.c[(0, j)];
        c[(2, j)] = g.c[(0, j)];
    }
    let dg = g.d[(0, 0)];
    let d = Mat::from_row_slice(3, 2, &[1.0, -dg, 1.0, 0.0, 0.0, dg]);
    let p = StateSpace::new(g.a.clone(), b, c, d, g.time)?;
    lft_lower(&p, k, 2, 1).map_err(|e| Error::numerical(e).context("two-loop closed loop"))
}

/// The two-loop closed loop from r to `e = r − a_m` of a first-loop system `g` (input u,
/// outputs named `g_outputs`, among them `columns[1]`, the measured position) and a
/// controller `k` whose inputs are the columns `k_inputs` (the reference `columns[0]` and
/// outputs of `g`), both on the same time base: the lower LFT of
/// `P = [r; u] ↦ [r − a_m; k's inputs]`.
///
/// # Errors
/// Bad input when `g` has not one input or its names do not fit, when the position is not
/// one of its outputs, or a controller input is neither the reference nor an output of `g`
/// (naming it and what `g` gives); numerical when the LFT breaks down.
pub fn two_loop_closed_loop_named(
    g: &StateSpace,
    g_outputs: &[String],
    k: &StateSpace,
    k_inputs: &[String],
    columns: &[String; 2],
) -> Result<StateSpace> {
    let [r_name, m_name] = columns;
    if g.ninputs() != 1 || g.noutputs() != g_outputs.len() {
        return Err(Error::input(format!(
            "the first-loop system must have 1 input and its {} outputs named, found {} inputs and {} outputs",
            g_outputs.len(),
            g.ninputs(),
            g.noutputs()
        )));
    }
    if k.noutputs() != 1 || k.ninputs() != k_inputs.len() {
        return Err(Error::input(format!(
            "the controller must have 1 output and its {} inputs named, found {} inputs and {} outputs",
            k_inputs.len(),
            k.ninputs(),
            k.noutputs()
        )));
    }
    let row = |name: &str| g_outputs.iter().position(|o| o == name);
    let missing = |name: &str| {
        Error::input(format!(
            "the controller reads {name}, which the first-loop system does not give (it gives {r_name} and {})",
            g_outputs.join(", ")
        ))
    };
    let m_row = row(m_name).ok_or_else(|| missing(m_name))?;
    let (n, nk) = (g.nstates(), k_inputs.len());
    let mut b = Mat::zeros(n, 2);
    b.column_mut(1).copy_from(&g.b.column(0));
    let mut c = Mat::zeros(1 + nk, n);
    let mut d = Mat::zeros(1 + nk, 2);
    // e = r − a_m.
    for j in 0..n {
        c[(0, j)] = -g.c[(m_row, j)];
    }
    d[(0, 0)] = 1.0;
    d[(0, 1)] = -g.d[(m_row, 0)];
    for (i, name) in k_inputs.iter().enumerate() {
        if name == r_name {
            d[(1 + i, 0)] = 1.0;
            continue;
        }
        let o = row(name).ok_or_else(|| missing(name))?;
        for j in 0..n {
            c[(1 + i, j)] = g.c[(o, j)];
        }
        d[(1 + i, 1)] = g.d[(o, 0)];
    }
    let p = StateSpace::new(g.a.clone(), b, c, d, g.time)?;
    lft_lower(&p, k, nk, 1).map_err(|e| Error::numerical(e).context("two-loop closed loop"))
}

/// The stability figure of a system: max |pole| (discrete) or max Re(pole) (continuous).
#[derive(Debug, Clone, PartialEq)]
pub struct PoleFigure {
    /// `"discrete"` (figure is the pole radius, stable below 1) or `"continuous"` (figure is
    /// the largest real part, stable below 0).
    pub time: &'static str,
    /// The figure.
    pub figure: f64,
    /// Whether the system is stable.
    pub stable: bool,
    /// The frequency of the pole that sets the figure (rad/s): `|arg z| / T` (discrete) or
    /// `|Im s|` (continuous); 0 for a real pole. Where an unstable loop oscillates.
    pub frequency_rad_s: f64,
}

/// The stability figure of `sys`'s poles.
///
/// # Errors
/// [`EigenError`] if the poles cannot be computed.
pub fn pole_figure(sys: &StateSpace) -> std::result::Result<PoleFigure, EigenError> {
    let p = poles(sys)?;
    // The pole that sets the figure: the first with the largest key.
    let worst = |key: &dyn Fn(&Complex<f64>) -> f64| {
        p.iter().copied().fold(None, |best: Option<Complex<f64>>, z| match best {
            Some(b) if key(&b) >= key(&z) => Some(b),
            _ => Some(z),
        })
    };
    match sys.time {
        TimeBase::Discrete { dt } => {
            let z = worst(&|z| z.norm());
            let figure = z.map_or(0.0, |z| z.norm());
            let frequency_rad_s = z.map_or(0.0, |z| z.im.atan2(z.re).abs() / dt);
            Ok(PoleFigure { time: "discrete", figure, stable: figure < 1.0, frequency_rad_s })
        }
        TimeBase::Continuous => {
            let s = worst(&|s| s.re);
            let figure = s.map_or(f64::NEG_INFINITY, |s| s.re);
            let frequency_rad_s = s.map_or(0.0, |s| s.im.abs());
            Ok(PoleFigure { time: "continuous", figure, stable: figure < 0.0, frequency_rad_s })
        }
    }
}

/// The closed loop of `g` and `k`, brought to a common time base (see the module doc).
pub fn closed_loop_any_rate(g: &StateSpace, k: &StateSpace) -> Result<StateSpace> {
    let same = match (g.time, k.time) {
        (TimeBase::Discrete { dt: a }, TimeBase::Discrete { dt: b }) => (a - b).abs() <= 1e-9 * a,
        (TimeBase::Continuous, TimeBase::Continuous) => true,
        _ => false,
    };
    if same {
        return two_loop_closed_loop(g, k);
    }
    let to_c = |s: &StateSpace| -> Result<StateSpace> {
        match s.time {
            TimeBase::Continuous => Ok(s.clone()),
            TimeBase::Discrete { .. } => d2c_tustin(s, None)
                .map_err(|e| Error::numerical(e).context("inverse Tustin map for the check")),
        }
    };
    two_loop_closed_loop(&to_c(g)?, &to_c(k)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::dynamics::tests::default_plant;
    use crate::sim::linearize::{first_loop_x, first_loop_x_measured, first_loop_y_measured};

    fn names(c: &[&str]) -> Vec<String> {
        c.iter().map(|s| s.to_string()).collect()
    }

    fn sorted_poles(sys: &StateSpace) -> Vec<Complex<f64>> {
        let mut p = poles(sys).unwrap();
        p.sort_by(|a, b| (a.re, a.im).partial_cmp(&(b.re, b.im)).unwrap());
        p
    }

    /// x⁺ = 0.9 x + 0.01 (r − x_m), u = r + 0.5 x − 0.2 (x_m − r) + e·[gains] (enc columns).
    fn controller(enc_gains: &[f64], dt: f64) -> StateSpace {
        let m = 2 + enc_gains.len();
        let mut b = vec![0.01, -0.01];
        b.resize(m, 0.0);
        let mut d = vec![1.2, -0.2];
        d.extend_from_slice(enc_gains);
        StateSpace::new(
            Mat::from_element(1, 1, 0.9),
            Mat::from_row_slice(1, m, &b),
            Mat::from_element(1, 1, 0.5),
            Mat::from_row_slice(1, m, &d),
            TimeBase::Discrete { dt },
        )
        .unwrap()
    }

    #[test]
    fn closing_by_name_is_the_two_input_loop_and_reads_the_encoders() {
        let p = default_plant();
        let dt = p.sample_time_s;
        let columns = ["r_x".to_string(), "x_m".to_string()];
        let g = first_loop_x_measured(&p, 4600.0, 0.25).unwrap();
        assert_eq!(g.outputs, names(&["x_m", "F_pd_x", "x_e", "enc_r_x", "enc_l_x"]));
        // [r_x, x_m] by name: the same closed loop as the SISO construction.
        let k2 = controller(&[], dt);
        let siso = two_loop_closed_loop(&first_loop_x(&p, 4600.0, 0.25).unwrap(), &k2).unwrap();
        let named =
            two_loop_closed_loop_named(&g.sys, &g.outputs, &k2, &names(&["r_x", "x_m"]), &columns)
                .unwrap();
        assert_eq!(named, siso);
        // In another order, and with encoder inputs of zero gain: the same poles.
        let k4 = controller(&[0.0, 0.0], dt);
        let four = names(&["r_x", "x_m", "enc_r_x", "enc_l_x"]);
        let zero = two_loop_closed_loop_named(&g.sys, &g.outputs, &k4, &four, &columns).unwrap();
        for (a, b) in sorted_poles(&zero).iter().zip(sorted_poles(&siso)) {
            assert!((a - b).norm() < 1e-9, "{a} vs {b}");
        }
        // A gain on the shaft's twist θ_R − θ_L moves the poles (the loop reads them).
        let twist = controller(&[-2.0, 2.0], dt);
        let cl = two_loop_closed_loop_named(&g.sys, &g.outputs, &twist, &four, &columns).unwrap();
        let moved = sorted_poles(&cl)
            .iter()
            .zip(sorted_poles(&siso))
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(moved > 1e-3, "{moved}");
        // A column the linearisation does not give is refused, naming it.
        let e = two_loop_closed_loop_named(
            &g.sys,
            &g.outputs,
            &controller(&[1.0], dt),
            &names(&["r_x", "x_m", "enc_y"]),
            &columns,
        )
        .unwrap_err();
        assert!(e.to_string().contains("enc_y") && e.to_string().contains("enc_l_x"), "{e}");
        // With the encoders off the linearisation has none.
        let mut off = p.clone();
        off.encoders.enabled = false;
        let g_off = first_loop_x_measured(&off, 4600.0, 0.25).unwrap();
        assert_eq!(g_off.outputs, names(&["x_m", "F_pd_x", "x_e"]));
        assert!(
            two_loop_closed_loop_named(&g_off.sys, &g_off.outputs, &k4, &four, &columns).is_err()
        );
        let gy = first_loop_y_measured(&p).unwrap();
        assert_eq!(gy.outputs, names(&["y_m", "F_pd_y", "y_e", "enc_y"]));
    }

    /// The response of a discrete SISO system to `u` from rest.
    fn lsim(sys: &StateSpace, u: &[f64]) -> Vec<f64> {
        let mut x = Mat::zeros(sys.nstates(), 1);
        u.iter()
            .map(|&uk| {
                let y = (&sys.c * &x)[(0, 0)] + sys.d[(0, 0)] * uk;
                x = &sys.a * &x + &sys.b * uk;
                y
            })
            .collect()
    }

    #[test]
    fn a_loop_closed_on_the_encoders_by_name_is_the_simulators() {
        // Friction off, camera and encoders unquantised: the simulator with a second loop
        // reading r_x, x_m, enc_r_x, enc_l_x tracks the named linear closed loop r → r − x_m
        // to the integrator's accuracy (a sample of encoder latency on either side would
        // not: checked against a delayed copy).
        use crate::control::SecondLoop;
        use crate::sim::{simulate, Axis, Experiment, Signal, SimOptions, YSetting};
        let mut p = default_plant();
        p.friction = false;
        p.sensor.quantise = false;
        p.encoders.quantise = false;
        let dt = p.sample_time_s;
        let (k_n_per_m, y) = (4600.0, 0.25);
        let four = names(&["r_x", "x_m", "enc_r_x", "enc_l_x"]);
        let columns = ["r_x".to_string(), "x_m".to_string()];
        let n = 600;
        let r: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                0.002 * crate::sim::signals::raised_cosine(t, 1.0) * (7.0 * t).sin()
            })
            .collect();
        let exp = Experiment {
            axis: Axis::X,
            k_n_per_m,
            spring: None,
            y: YSetting::Fixed(y),
            signal: Signal::Series { name: "mm".into(), r_x: Some(r.clone()), r_y: None },
            seed: 1,
            duration_s: None,
        };
        let g = first_loop_x_measured(&p, k_n_per_m, y).unwrap();
        let mut worst = [0.0_f64; 2];
        for (i, gains) in [[-2.0, 2.0], [0.0, 0.0]].iter().enumerate() {
            let k = controller(gains, dt);
            let cl = two_loop_closed_loop_named(&g.sys, &g.outputs, &k, &four, &columns).unwrap();
            assert!(pole_figure(&cl).unwrap().stable);
            let law = SecondLoop::with_inputs(&k, dt, &four, Axis::X).unwrap();
            let run = simulate(&p, &exp, &[(Axis::X, law)], &SimOptions::default()).unwrap();
            let e_lin = lsim(&cl, &r);
            for ((r, m), e) in run.x.r.iter().zip(&run.x.m).zip(&e_lin) {
                worst[i] = worst[i].max((r - m - e).abs());
            }
        }
        // Relative to the reference's 2 mm.
        assert!(worst.iter().all(|&w| w < 2e-6), "{worst:?}");
        // The encoder gains matter here: the same loop with the encoders one sample late
        // (a delay on their rows) is far off.
        let mut late = g.clone();
        let (ns, no) = (late.sys.nstates(), late.sys.noutputs());
        let (mut a, mut b, mut c) = (
            Mat::zeros(ns + 2, ns + 2),
            Mat::zeros(ns + 2, 1),
            late.sys.c.clone().resize(no, ns + 2, 0.0),
        );
        a.view_mut((0, 0), (ns, ns)).copy_from(&late.sys.a);
        b.view_mut((0, 0), (ns, 1)).copy_from(&late.sys.b);
        for (j, row) in [3, 4].into_iter().enumerate() {
            let enc = g.sys.c.row(row).into_owned();
            a.view_mut((ns + j, 0), (1, ns)).copy_from(&enc);
            c.row_mut(row).fill(0.0);
            c[(row, ns + j)] = 1.0;
        }
        late.sys = StateSpace::new(a, b, c, late.sys.d.clone(), late.sys.time).unwrap();
        let k = controller(&[-2.0, 2.0], dt);
        let cl = two_loop_closed_loop_named(&late.sys, &late.outputs, &k, &four, &columns).unwrap();
        let law = SecondLoop::with_inputs(&k, dt, &four, Axis::X).unwrap();
        let run = simulate(&p, &exp, &[(Axis::X, law)], &SimOptions::default()).unwrap();
        let e_late = lsim(&cl, &r);
        let off = (0..n).map(|k| (run.x.r[k] - run.x.m[k] - e_late[k]).abs()).fold(0.0, f64::max);
        assert!(off > 50.0 * worst[0], "{off} vs {}", worst[0]);
    }

    /// G = 1-sample delay (a_m[k+1] = u[k]) with K = [kp, −kp]: a_m[k+1] = kp (r − a_m[k]),
    /// so the closed-loop pole is −kp (stable for kp < 1).
    #[test]
    fn delay_with_proportional_controller() {
        let dt = TimeBase::Discrete { dt: 0.01 };
        let g = StateSpace::new(
            Mat::from_element(1, 1, 0.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            dt,
        )
        .unwrap();
        for (kp, stable) in [(0.5, true), (0.9, true), (1.5, false)] {
            let k = StateSpace::gain(Mat::from_row_slice(1, 2, &[kp, -kp]), dt).unwrap();
            let cl = two_loop_closed_loop(&g, &k).unwrap();
            let f = pole_figure(&cl).unwrap();
            assert!((f.figure - kp).abs() < 1e-14, "{f:?}");
            assert_eq!(f.stable, stable);
        }
    }
}
