//! Discretisation of continuous-time systems (Tustin with optional prewarping, zero-order
//! hold) and the inverse bilinear map back to continuous time.

use crate::linalg::Mat;
use crate::lti::connect::inverse_rcond;
use crate::lti::{StateSpace, TimeBase};

/// Why a system cannot be discretised or made continuous.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiscretizeError {
    /// The sample time is not a positive finite number of seconds.
    #[error("sample time: expected a positive finite number of seconds, found {0}")]
    BadSampleTime(f64),
    /// The prewarp frequency must lie in (0, π/T) (below the Nyquist frequency).
    #[error("prewarp frequency: expected 0 < ω < π/T = {nyquist_rad_s} rad/s (the Nyquist frequency), found {prewarp_rad_s} rad/s")]
    BadPrewarp {
        /// The prewarp frequency given (rad/s).
        prewarp_rad_s: f64,
        /// π/T (rad/s).
        nyquist_rad_s: f64,
    },
    /// A continuous-time system was expected (c2d of a discrete system).
    #[error("expected a continuous-time system (dt: null), found a discrete one with dt = {0} s")]
    NotContinuous(f64),
    /// A discrete-time system was expected (d2c of a continuous system).
    #[error("expected a discrete-time system (dt > 0), found a continuous one (dt: null)")]
    NotDiscrete,
    /// The bilinear map is singular: A has an eigenvalue at s = 2/h (c2d: `I − A h/2`
    /// singular) or Ad at z = −1 (d2c: `I + Ad` singular).
    #[error("bilinear transformation: {what} is singular (rcond = {rcond:e}): {reason}")]
    Singular {
        /// The matrix to invert.
        what: &'static str,
        /// Its reciprocal 1-norm condition number.
        rcond: f64,
        /// Where the offending eigenvalue is.
        reason: &'static str,
    },
    /// The map of finite data left the finite numbers (entries or a sample time so large
    /// that the products overflow).
    #[error("{method}: the discretised system is not finite ({what}[{row}][{col}] = {value}): the entries or the sample time are too large; rescale the system")]
    Overflow {
        /// The map (`Tustin`, `zero-order hold`, `inverse Tustin`).
        method: &'static str,
        /// The matrix that overflowed.
        what: &'static str,
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of the first non-finite entry.
        col: usize,
        /// The entry.
        value: f64,
    },
}

/// The system (a, b, c, d) of `time`, or [`DiscretizeError::Overflow`] naming the first
/// non-finite entry (the only way [`StateSpace::new`] can refuse matrices of consistent size).
fn finite_result(
    method: &'static str,
    (a, b, c, d): (Mat, Mat, Mat, Mat),
    time: TimeBase,
) -> Result<StateSpace, DiscretizeError> {
    for (what, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
        if let Some(k) = m.iter().position(|v| !v.is_finite()) {
            let (row, col) = (k % m.nrows(), k / m.nrows());
            return Err(DiscretizeError::Overflow { method, what, row, col, value: m[k] });
        }
    }
    Ok(StateSpace::new(a, b, c, d, time)
        .expect("finite matrices of consistent size make a valid system"))
}

fn check_dt(dt: f64) -> Result<(), DiscretizeError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(DiscretizeError::BadSampleTime(dt))
    }
}

/// The effective step h of the bilinear map `s = (2/h)(z − 1)/(z + 1)`: T without
/// prewarping, `2/ω_p · tan(ω_p T/2)` with prewarping at ω_p (so that the map is exact at
/// s = jω_p).
pub fn bilinear_step(dt: f64, prewarp_rad_s: Option<f64>) -> Result<f64, DiscretizeError> {
    check_dt(dt)?;
    match prewarp_rad_s {
        None => Ok(dt),
        Some(w) => {
            let nyquist = std::f64::consts::PI / dt;
            if !(w.is_finite() && w > 0.0 && w < nyquist) {
                return Err(DiscretizeError::BadPrewarp {
                    prewarp_rad_s: w,
                    nyquist_rad_s: nyquist,
                });
            }
            Ok(2.0 / w * (w * dt / 2.0).tan())
        }
    }
}

/// Tustin (bilinear) discretisation with optional prewarping.
///
/// # Purpose
/// For a continuous system (A, B, C, D) (n states, m inputs, p outputs) and sample time T,
/// returns the discrete system with `Gd(z) = G(s)` at `s = (2/h)(z − 1)/(z + 1)`, where
/// h = T, or `h = 2/ω_p · tan(ω_p T/2)` with prewarping at ω_p (then Gd(e^{jω_p T}) = G(jω_p)):
///
/// `Ad = (I − Ah/2)⁻¹(I + Ah/2)`, `Bd = (I − Ah/2)⁻¹ B √h`, `Cd = √h C (I − Ah/2)⁻¹`,
/// `Dd = D + C (I − Ah/2)⁻¹ B h/2`.
///
/// # Method
/// The balanced (√h) form of the bilinear map (cf. SLICOT AB04MD with α = 1, β = 2/h, and
/// MATLAB `c2d(…, 'tustin')`): D passes exactly into Dd, and B and C are scaled alike. One LU
/// factorisation of `I − Ah/2`.
///
/// # References
/// SLICOT Library routine AB04MD (release 5.0); K. J. Åström and B. Wittenmark,
/// *Computer-Controlled Systems*, 3rd ed., Prentice Hall 1997, ch. 8 (Tustin's approximation
/// with prewarping).
///
/// # Numerical aspects
/// About 4n³ + 2n²(m + p) flops. The accuracy is governed by the conditioning of
/// `I − Ah/2`, whose reciprocal condition number is checked.
///
/// # Errors
/// [`DiscretizeError::NotContinuous`] for a discrete input, [`DiscretizeError::BadSampleTime`],
/// [`DiscretizeError::BadPrewarp`] (ω_p ∉ (0, π/T)), [`DiscretizeError::Singular`] when A has an
/// eigenvalue at 2/h (rcond of `I − Ah/2` below ε), [`DiscretizeError::Overflow`] when the
/// result is not finite.
pub fn c2d_tustin(
    sys: &StateSpace,
    dt: f64,
    prewarp_rad_s: Option<f64>,
) -> Result<StateSpace, DiscretizeError> {
    if let TimeBase::Discrete { dt } = sys.time {
        return Err(DiscretizeError::NotContinuous(dt));
    }
    let h = bilinear_step(dt, prewarp_rad_s)?;
    let n = sys.nstates();
    let i = Mat::identity(n, n);
    let (minv, _) =
        inverse_rcond(&(&i - &sys.a * (h / 2.0))).map_err(|rcond| DiscretizeError::Singular {
            what: "I − A·h/2",
            rcond,
            reason: "A has an eigenvalue at s = 2/h",
        })?;
    let sh = h.sqrt();
    let ad = &minv * (&i + &sys.a * (h / 2.0));
    let mb = &minv * &sys.b;
    let bd = &mb * sh;
    let cd = &sys.c * &minv * sh;
    let dd = &sys.d + &sys.c * &mb * (h / 2.0);
    finite_result("Tustin", (ad, bd, cd, dd), TimeBase::Discrete { dt })
}

/// Zero-order-hold discretisation.
///
/// # Purpose
/// For a continuous system (A, B, C, D) and sample time T, returns
/// `Ad = e^{AT}`, `Bd = ∫₀ᵀ e^{Aτ} dτ B`, `Cd = C`, `Dd = D` (exact for inputs that are
/// constant between samples).
///
/// # Method
/// `exp([A B; 0 0]·T) = [Ad Bd; 0 I]`, one (n + m)-order matrix exponential by Padé
/// approximation with scaling and squaring (nalgebra's `exp`; cf. Higham, SIAM J. Matrix
/// Anal. Appl. 26(4), 2005; MATLAB `c2d(…, 'zoh')`).
///
/// # Numerical aspects
/// O((n + m)³·(log₂‖AT‖ + 6)) flops; accurate to a few ε for ‖AT‖ of moderate size.
///
/// # Errors
/// [`DiscretizeError::NotContinuous`], [`DiscretizeError::BadSampleTime`],
/// [`DiscretizeError::Overflow`] when e^{AT} is not finite (‖A‖·T too large).
pub fn c2d_zoh(sys: &StateSpace, dt: f64) -> Result<StateSpace, DiscretizeError> {
    if let TimeBase::Discrete { dt } = sys.time {
        return Err(DiscretizeError::NotContinuous(dt));
    }
    check_dt(dt)?;
    let (n, m) = (sys.nstates(), sys.ninputs());
    let mut big = Mat::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(&sys.a * dt));
    big.view_mut((0, n), (n, m)).copy_from(&(&sys.b * dt));
    let e = if n + m == 0 { big } else { big.exp() };
    let ad = e.view((0, 0), (n, n)).into_owned();
    let bd = e.view((0, n), (n, m)).into_owned();
    finite_result(
        "zero-order hold",
        (ad, bd, sys.c.clone(), sys.d.clone()),
        TimeBase::Discrete { dt },
    )
}

/// Inverse Tustin map (discrete → continuous), with optional prewarping.
///
/// # Purpose
/// For a discrete system (Ad, Bd, Cd, Dd) with sample time T, returns the continuous system
/// with `G(s) = Gd(z)` at `z = (1 + sh/2)/(1 − sh/2)`, the inverse of [`c2d_tustin`] with the
/// same h (T, or `2/ω_p · tan(ω_p T/2)`):
///
/// `A = (2/h)(Ad − I)(I + Ad)⁻¹`, `B = (2/√h)(I + Ad)⁻¹ Bd`, `C = (2/√h) Cd (I + Ad)⁻¹`,
/// `D = Dd − Cd (I + Ad)⁻¹ Bd`.
///
/// # Method
/// One LU factorisation of `I + Ad` (cf. SLICOT AB04MD, discrete-to-continuous with
/// α = 2/h, β = 1, in the balanced √h form).
///
/// # Numerical aspects
/// About 4n³ flops; `I + Ad` must be well conditioned (no pole near z = −1, where the
/// continuous pole would be near infinity).
///
/// # Errors
/// [`DiscretizeError::NotDiscrete`] for a continuous input, [`DiscretizeError::BadPrewarp`],
/// [`DiscretizeError::Singular`] when Ad has an eigenvalue at −1 (rcond of `I + Ad` < ε),
/// [`DiscretizeError::Overflow`] when the result is not finite.
pub fn d2c_tustin(
    sys: &StateSpace,
    prewarp_rad_s: Option<f64>,
) -> Result<StateSpace, DiscretizeError> {
    let TimeBase::Discrete { dt } = sys.time else {
        return Err(DiscretizeError::NotDiscrete);
    };
    let h = bilinear_step(dt, prewarp_rad_s)?;
    let n = sys.nstates();
    let i = Mat::identity(n, n);
    let (x, _) = inverse_rcond(&(&i + &sys.a)).map_err(|rcond| DiscretizeError::Singular {
        what: "I + Ad",
        rcond,
        reason: "Ad has an eigenvalue at z = −1",
    })?;
    let a = (&i - &x * 2.0) * (2.0 / h);
    let xb = &x * &sys.b;
    let b = &xb * (2.0 / h.sqrt());
    let c = &sys.c * &x * (2.0 / h.sqrt());
    let d = &sys.d - &sys.c * &xb;
    finite_result("inverse Tustin", (a, b, c, d), TimeBase::Continuous)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::freq::freqresp;
    use crate::lti::freq::tests::Rng;
    use crate::lti::tf::tf_from_statespace;
    use crate::test_support::reference_system_of as system;
    use nalgebra::Complex;
    use serde_json::Value;

    fn reference(name: &str) -> Value {
        crate::test_support::reference_json(&format!("e_c2d/{name}"))
    }

    fn floats(v: &Value) -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    }

    /// max |a − b| / max |b|, the coefficient vectors aligned at the constant term.
    fn coeff_rel(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len().max(b.len());
        let pad = |v: &[f64]| {
            let mut p = vec![0.0; n - v.len()];
            p.extend_from_slice(v);
            p
        };
        let (a, b) = (pad(a), pad(b));
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
    }

    /// Worst differences to a reference file, each relative (coefficients to the largest
    /// coefficient, a response sample to its modulus): (den vs `tf_den`, num vs `tf_num`,
    /// response vs `freq_response`, num and den vs those of the file's own realisation
    /// converted by our [`tf_from_statespace`]).
    fn compare(dsys: &StateSpace, out: &Value) -> [f64; 4] {
        let tf = tf_from_statespace(dsys, 0, 0).unwrap().normalized();
        let den = coeff_rel(&tf.den, &floats(&out["tf_den"]));
        let num = coeff_rel(&tf.num, &floats(&out["tf_num"]));
        let mut fr: f64 = 0.0;
        for s in out["freq_response"].as_array().unwrap() {
            let w = s["w"].as_f64().unwrap();
            let g = freqresp(dsys, &[w])[0][(0, 0)];
            let e = Complex::new(
                s["Gd_re"][0][0].as_f64().unwrap(),
                s["Gd_im"][0][0].as_f64().unwrap(),
            );
            fr = fr.max((g - e).norm() / e.norm());
        }
        let theirs = tf_from_statespace(&system(&out["discrete"]), 0, 0).unwrap().normalized();
        let same = coeff_rel(&tf.num, &theirs.num).max(coeff_rel(&tf.den, &theirs.den));
        [den, num, fr, same]
    }

    // Tolerances. Denominator and frequency response: 1e-10 (issue 2's acceptance). The
    // reference numerators come from scipy.signal.ss2tf (scipy 1.17.1, the files' "versions")
    // and carry an error of 1.5e-10 relative to their largest coefficient: the exact Tustin
    // numerator is Dd·(z + 1)⁴, from which out_tustin_0.01.json's `tf_num` deviates by
    // 1.5e-10 (with its own Dd). They are therefore compared at 2e-10 only, and our
    // numerators are checked exactly instead: against Dd·(z + 1)⁴ (Tustin) and against the
    // transfer function of the reference's own discrete realisation (all three methods),
    // both at 1e-12.
    const TOL: f64 = 1e-10;
    const TOL_SCIPY_NUM: f64 = 2e-10;
    const TOL_EXACT: f64 = 1e-12;

    fn check(d: &StateSpace, out: &Value) {
        let [den, num, fr, same] = compare(d, out);
        assert!(
            den < TOL && num < TOL_SCIPY_NUM && fr < TOL && same < TOL_EXACT,
            "den {den:e} num {num:e} response {fr:e} vs their realisation {same:e}"
        );
    }

    fn tustin_numerator_is_exact(d: &StateSpace) {
        let tf = tf_from_statespace(d, 0, 0).unwrap().normalized();
        let k = d.d[(0, 0)];
        let exact = [k, 4.0 * k, 6.0 * k, 4.0 * k, k];
        let e = coeff_rel(&tf.num, &exact);
        assert!(e < TOL_EXACT, "numerator vs Dd·(z + 1)⁴: {e:e}");
    }

    #[test]
    fn tustin_matches_reference() {
        let sys = system(&reference("sys.json"));
        let d = c2d_tustin(&sys, 0.01, None).unwrap();
        check(&d, &reference("out_tustin_0.01.json"));
        tustin_numerator_is_exact(&d);
    }

    #[test]
    fn prewarped_tustin_matches_reference() {
        let sys = system(&reference("sys.json"));
        let d = c2d_tustin(&sys, 0.05, Some(25.0)).unwrap();
        check(&d, &reference("out_tustin_prewarp25_0.05.json"));
        tustin_numerator_is_exact(&d);
        // The prewarp frequency is mapped exactly: Gd(e^{j25T}) = G(j25).
        let gc = freqresp(&sys, &[25.0])[0][(0, 0)];
        let gd = freqresp(&d, &[25.0])[0][(0, 0)];
        assert!((gc - gd).norm() < 1e-12 * gc.norm());
    }

    #[test]
    fn zoh_matches_reference() {
        let sys = system(&reference("sys.json"));
        let d = c2d_zoh(&sys, 0.01).unwrap();
        check(&d, &reference("out_zoh_0.01.json"));
    }

    #[test]
    fn d2c_recovers_the_plant() {
        // sys_tustin_0.01.json is scipy's Tustin model of sys.json (reference README); the
        // inverse map must give back 5625/(s⁴ + 6.7s³ + 644.5s² + 2647.5s + 5625).
        let plant = reference("sys.json");
        let d = system(&reference("sys_tustin_0.01.json"));
        let c = d2c_tustin(&d, None).unwrap();
        assert_eq!(c.time, TimeBase::Continuous);
        let tf = tf_from_statespace(&c, 0, 0).unwrap().normalized();
        let den = coeff_rel(&tf.den, &floats(&plant["tf"]["den"]));
        let num = coeff_rel(&tf.num, &floats(&plant["tf"]["num"]));
        assert!(den < TOL && num < TOL, "den {den:e} num {num:e}");
    }

    #[test]
    fn zoh_of_a_first_order_lag_by_hand() {
        // 1/(s + a) sampled with a zero-order hold: Ad = e^{−aT}, Bd = (1 − e^{−aT})/a
        // (Åström–Wittenmark, ch. 2), exact to a few ε.
        let (a, t) = (3.0, 0.2);
        let sys = StateSpace::new(
            Mat::from_element(1, 1, -a),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        )
        .unwrap();
        let d = c2d_zoh(&sys, t).unwrap();
        let e = (-a * t).exp();
        assert!((d.a[(0, 0)] - e).abs() < 4.0 * f64::EPSILON);
        assert!((d.b[(0, 0)] - (1.0 - e) / a).abs() < 4.0 * f64::EPSILON);
    }

    #[test]
    fn round_trips_and_errors() {
        let mut rng = Rng(5);
        let sys = rng.system(7, 2, 3, TimeBase::Continuous);
        let w = [0.1, 2.0, 30.0];
        for prewarp in [None, Some(40.0)] {
            let d = c2d_tustin(&sys, 0.02, prewarp).unwrap();
            let back = d2c_tustin(&d, prewarp).unwrap();
            let (g, gb) = (freqresp(&sys, &w), freqresp(&back, &w));
            for k in 0..w.len() {
                assert!((&g[k] - &gb[k]).norm() < 1e-12 * g[k].norm());
            }
            // D passes exactly into Dd in the balanced form only through C M⁻¹ B h/2.
            assert_eq!(d.time, TimeBase::Discrete { dt: 0.02 });
        }
        assert!(matches!(c2d_tustin(&sys, 0.0, None), Err(DiscretizeError::BadSampleTime(_))));
        assert!(matches!(c2d_zoh(&sys, f64::NAN), Err(DiscretizeError::BadSampleTime(_))));
        assert!(matches!(
            c2d_tustin(&sys, 0.1, Some(std::f64::consts::PI / 0.1)),
            Err(DiscretizeError::BadPrewarp { .. })
        ));
        let d = c2d_zoh(&sys, 0.1).unwrap();
        assert!(matches!(c2d_tustin(&d, 0.1, None), Err(DiscretizeError::NotContinuous(_))));
        assert!(matches!(d2c_tustin(&sys, None), Err(DiscretizeError::NotDiscrete)));
        // A pole at s = 2/T = 200 makes I − AT/2 singular; a pole at z = −1 makes I + Ad so.
        let one = |a: f64, time| {
            StateSpace::new(
                Mat::from_element(1, 1, a),
                Mat::from_element(1, 1, 1.0),
                Mat::from_element(1, 1, 1.0),
                Mat::zeros(1, 1),
                time,
            )
            .unwrap()
        };
        let e = c2d_tustin(&one(200.0, TimeBase::Continuous), 0.01, None).unwrap_err();
        assert!(matches!(e, DiscretizeError::Singular { what: "I − A·h/2", .. }), "{e}");
        let e = d2c_tustin(&one(-1.0, TimeBase::Discrete { dt: 0.01 }), None).unwrap_err();
        assert!(matches!(e, DiscretizeError::Singular { what: "I + Ad", .. }), "{e}");
    }
}
