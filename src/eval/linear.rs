//! Linear checks of a two-loop design: the simulator's friction-free linearisation closed
//! with the controller, and the robust-stability check against identified models.
//!
//! The controller `K = [Cpf, −Cfb]` has inputs `[r, a_m]` and output `u`; the first-loop
//! system `G` (model or linearisation) maps `u` to `a_m`. The closed loop is formed as the
//! lower LFT of `P = [r; u] ↦ [r − a_m; r; a_m]` with K (cf. `lti::connect::lft_lower`), so
//! the two-loop tracking error `e = r − a_m` is its output and its poles are the
//! closed-loop poles.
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
