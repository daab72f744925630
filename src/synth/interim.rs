//! Interim stand-in for the Tustin pair `lti::discretize::{c2d_tustin, d2c_tustin}` until it
//! lands on the main line (same maps; switching is a change of `use` lines, and this file is
//! then deleted).

use crate::linalg::Mat;
use crate::lti::{StateSpace, TimeBase};

/// Tustin map of a continuous system at sample time `dt` (s = (2/dt)(z − 1)/(z + 1)), in the
/// symmetric √(2α) form, α = 2/dt.
pub fn c2d_tustin(sys: &StateSpace, dt: f64) -> Option<StateSpace> {
    let n = sys.nstates();
    let alpha = 2.0 / dt;
    let m = (Mat::identity(n, n) * alpha - &sys.a).try_inverse()?;
    let r = (2.0 * alpha).sqrt();
    let ad = &m * (Mat::identity(n, n) * alpha + &sys.a);
    let bd = &m * &sys.b * r;
    let cd = &sys.c * &m * r;
    let dd = &sys.d + &sys.c * &m * &sys.b;
    StateSpace::new(ad, bd, cd, dd, TimeBase::Discrete { dt }).ok()
}

/// Inverse Tustin map of a discrete system (the inverse of [`c2d_tustin`]).
pub fn d2c_tustin(sys: &StateSpace) -> Option<StateSpace> {
    let dt = sys.time.dt()?;
    let n = sys.nstates();
    let alpha = 2.0 / dt;
    let m = (&sys.a + Mat::identity(n, n)).try_inverse()?;
    let r = (2.0 * alpha).sqrt();
    let a = &m * (&sys.a - Mat::identity(n, n)) * alpha;
    let b = &m * &sys.b * r;
    let c = &sys.c * &m * r;
    let d = &sys.d - &sys.c * &m * &sys.b;
    StateSpace::new(a, b, c, d, TimeBase::Continuous).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tustin_pair_round_trips_and_norm_is_invariant() {
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -625.0, -2.5]);
        let b = Mat::from_row_slice(2, 1, &[0.0, 625.0]);
        let c = Mat::from_row_slice(1, 2, &[1.0, 0.0]);
        let g = StateSpace::new(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous).unwrap();
        let gd = c2d_tustin(&g, 0.01).unwrap();
        let back = d2c_tustin(&gd).unwrap();
        assert!((&back.a - &g.a).norm() < 1e-9 * g.a.norm());
        let n1 = crate::lti::norms::hinf_norm(&g).unwrap().value;
        let n2 = crate::lti::norms::hinf_norm(&gd).unwrap().value;
        // 625/(s²+2.5s+625): peak 1/(2ζ√(1−ζ²)) with ζ = 0.05: 10.0125…
        let zeta: f64 = 0.05;
        let exact = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
        assert!((n1 - exact).abs() < 1e-8 * exact, "{n1} vs {exact}");
        assert!((n2 - exact).abs() < 1e-8 * exact, "{n2} vs {exact}");
    }
}
