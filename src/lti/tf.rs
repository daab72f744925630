//! Transfer functions `G(λ) = num(λ)/den(λ)` (coefficients in descending powers of s or z),
//! and the conversions between transfer functions and state space.

use crate::linalg::{Mat, EPS};
use crate::lti::poles::EigenError;
use crate::lti::poly::{poly_eval, poly_mul, strip_leading_zeros};
use crate::lti::{LtiError, StateSpace, TimeBase};
use nalgebra::Complex;

/// Why a transfer function is invalid or a conversion failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TfError {
    /// The denominator is empty or all zero.
    #[error("transfer function: the denominator is zero")]
    ZeroDenominator,
    /// A coefficient is NaN or infinite.
    #[error("transfer function: {what}[{index}]: expected a finite number, found {value}")]
    NotFinite {
        /// `num` or `den`.
        what: &'static str,
        /// Index (descending powers).
        index: usize,
        /// The value found.
        value: f64,
    },
    /// The numerator degree exceeds the denominator degree (not realisable).
    #[error("transfer function: improper, numerator degree {num_degree} > denominator degree {den_degree}")]
    Improper {
        /// Degree of the numerator.
        num_degree: usize,
        /// Degree of the denominator.
        den_degree: usize,
    },
    /// An input or output index outside the system.
    #[error("transfer function of output {output}, input {input}: the system has {outputs} outputs and {inputs} inputs")]
    IndexOutOfRange {
        /// Output asked for.
        output: usize,
        /// Input asked for.
        input: usize,
        /// Outputs of the system.
        outputs: usize,
        /// Inputs of the system.
        inputs: usize,
    },
    /// A transfer matrix that is empty, ragged, or mixes time bases.
    #[error("transfer matrix: {0}")]
    BadMatrix(String),
    /// The state-space data are invalid.
    #[error(transparent)]
    Lti(#[from] LtiError),
    /// The poles (which set the interpolation radius) could not be computed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
}

/// A SISO transfer function `num(λ)/den(λ)`, coefficients in descending powers of λ = s
/// (continuous) or z (discrete).
#[derive(Debug, Clone, PartialEq)]
pub struct Tf {
    /// Numerator coefficients, highest power first.
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power first (leading coefficient nonzero).
    pub den: Vec<f64>,
    /// Continuous or discrete time.
    pub time: TimeBase,
}

impl Tf {
    /// A transfer function, with leading zero coefficients removed; checks finiteness, a
    /// nonzero denominator and properness (deg num ≤ deg den).
    pub fn new(num: Vec<f64>, den: Vec<f64>, time: TimeBase) -> Result<Tf, TfError> {
        for (what, p) in [("num", &num), ("den", &den)] {
            if let Some((index, &value)) = p.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(TfError::NotFinite { what, index, value });
            }
        }
        let den = strip_leading_zeros(&den);
        if den == [0.0] {
            return Err(TfError::ZeroDenominator);
        }
        let num = strip_leading_zeros(&num);
        if num.len() > den.len() && num != [0.0] {
            return Err(TfError::Improper { num_degree: num.len() - 1, den_degree: den.len() - 1 });
        }
        if let TimeBase::Discrete { dt } = time {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(LtiError::BadSampleTime(dt).into());
            }
        }
        Ok(Tf { num, den, time })
    }

    /// The value `num(λ)/den(λ)` at a point λ of the complex plane.
    pub fn eval(&self, lambda: Complex<f64>) -> Complex<f64> {
        poly_eval(&self.num, lambda) / poly_eval(&self.den, lambda)
    }

    /// A constant gain `k`.
    pub fn constant(k: f64, time: TimeBase) -> Tf {
        Tf { num: vec![k], den: vec![1.0], time }
    }

    /// Degree of the numerator (0 for a constant).
    pub fn num_degree(&self) -> usize {
        self.num.len().saturating_sub(1)
    }

    /// Degree of the denominator: the order of the filter.
    pub fn den_degree(&self) -> usize {
        self.den.len().saturating_sub(1)
    }

    /// True when the numerator degree does not exceed the denominator degree.
    pub fn is_proper(&self) -> bool {
        self.num_degree() <= self.den_degree()
    }

    /// The product of two transfer functions of one time base (no cancellation).
    pub fn mul(&self, o: &Tf) -> Tf {
        debug_assert_eq!(self.time, o.time, "a product of transfer functions of one time base");
        Tf { num: poly_mul(&self.num, &o.num), den: poly_mul(&self.den, &o.den), time: self.time }
    }

    /// The transfer function scaled by `k`.
    pub fn scaled(&self, k: f64) -> Tf {
        Tf { num: self.num.iter().map(|x| x * k).collect(), den: self.den.clone(), time: self.time }
    }

    /// The gain |G| at `omega_rad_s` (λ = jω or e^{jωT}).
    pub fn mag(&self, omega_rad_s: f64) -> f64 {
        self.eval(crate::lti::freq::frequency_point(self.time, omega_rad_s)).norm()
    }

    /// The frequency response on a grid of ω (rad/s): λ = jω or e^{jωT}.
    pub fn freqresp(&self, omega_rad_s: &[f64]) -> Vec<Complex<f64>> {
        omega_rad_s
            .iter()
            .map(|&w| self.eval(crate::lti::freq::frequency_point(self.time, w)))
            .collect()
    }

    /// The same transfer function with a monic denominator.
    pub fn normalized(&self) -> Tf {
        let lead = self.den[0];
        Tf {
            num: self.num.iter().map(|c| c / lead).collect(),
            den: self.den.iter().map(|c| c / lead).collect(),
            time: self.time,
        }
    }

    /// A state-space realisation in controllable canonical form (cf. MATLAB `tf2ss`;
    /// SLICOT TD04AD gives a minimal one, of the same order when num and den are coprime).
    ///
    /// # Purpose
    /// With the denominator made monic, `den = λⁿ + a1 λⁿ⁻¹ + … + an` and the numerator padded
    /// to `b0 λⁿ + … + bn`, returns the n-state system
    ///
    /// `A = [−a1 −a2 … −an; I_{n−1} 0]`, `B = e1`, `C = [b1 − b0 a1, …, bn − b0 an]`, `D = b0`.
    ///
    /// Biproper functions (deg num = deg den) get the feed-through b0; a constant gives a
    /// system without states.
    ///
    /// # Numerical aspects
    /// Exact (no rounding beyond the normalisation). Companion matrices can be badly
    /// conditioned for high orders: balance or use a structured realisation downstream.
    pub fn to_statespace(&self) -> Result<StateSpace, TfError> {
        let s =
            Tf::new(self.num.clone(), self.den.clone(), self.time)?.normalized().companion_form();
        Ok(StateSpace::new(s.a, s.b, s.c, s.d, s.time)?)
    }

    /// The realisation of [`Tf::to_statespace`] without its checks: the denominator must be
    /// monic and nonzero; a numerator longer than the denominator loses its leading
    /// coefficients.
    fn companion_form(&self) -> StateSpace {
        let n = self.den.len() - 1;
        let num = &self.num[self.num.len().saturating_sub(n + 1)..];
        let mut b = vec![0.0; n + 1 - num.len()];
        b.extend_from_slice(num);
        let b0 = b[0];
        let mut a = Mat::zeros(n, n);
        for j in 0..n {
            a[(0, j)] = -self.den[j + 1];
        }
        for i in 1..n {
            a[(i, i - 1)] = 1.0;
        }
        let mut bm = Mat::zeros(n, 1);
        if n > 0 {
            bm[(0, 0)] = 1.0;
        }
        let c = Mat::from_fn(1, n, |_, j| b[j + 1] - b0 * self.den[j + 1]);
        StateSpace { a, b: bm, c, d: Mat::from_element(1, 1, b0), time: self.time }
    }

    /// The dual of [`Tf::to_statespace`], the observable canonical form (a transposition, no
    /// arithmetic): `A = [−a1 1 0 …; −a2 0 1 …; …; −an 0 … 0]`,
    /// `B = [b1 − b0 a1; …; bn − b0 an]`, `C = e1ᵀ`, `D = b0`.
    ///
    /// # Errors
    /// Those of [`Tf::to_statespace`].
    pub fn to_statespace_observable(&self) -> Result<StateSpace, TfError> {
        let s = self.to_statespace()?;
        Ok(StateSpace {
            a: s.a.transpose(),
            b: s.c.transpose(),
            c: s.b.transpose(),
            d: s.d,
            time: s.time,
        })
    }
}

/// [`Tf::to_statespace`]'s realisation of `num(λ)/den(λ)` with the states in reverse order
/// (a permutation, no arithmetic): `A = [0 1 … 0; …; 0 … 0 1; −an … −a2 −a1]`, `B = e_n`,
/// `C = [bn − b0 an, …, b1 − b0 a1]`, `D = b0`; state j is the j-th derivative of the
/// partial state. The form the weights of the generalized plant are realised in.
///
/// Unchecked, like the weights' arithmetic it serves: `den` must be monic; non-finite
/// coefficients are carried into the matrices (the generalized plant's checks report them);
/// a numerator longer than the denominator loses its leading coefficients.
pub fn controllable_canonical_reversed(num: &[f64], den: &[f64], time: TimeBase) -> StateSpace {
    let s = Tf { num: num.to_vec(), den: den.to_vec(), time }.companion_form();
    let n = s.nstates();
    let r = |i: usize| n - 1 - i;
    StateSpace {
        a: Mat::from_fn(n, n, |i, j| s.a[(r(i), r(j))]),
        b: Mat::from_fn(n, 1, |i, _| s.b[(r(i), 0)]),
        c: Mat::from_fn(1, n, |_, j| s.c[(0, r(j))]),
        d: s.d,
        time,
    }
}

/// A discrete realisation in observable canonical form ([`Tf::to_statespace_observable`])
/// of `num(q⁻¹)/den(q⁻¹)`, coefficients in ascending powers of the delay q⁻¹, `den[0] ≠ 0`,
/// sample time `dt`; order n = max(len) − 1. Both polynomials are padded with zeros to
/// length n + 1, which makes them the coefficients of `zⁿ num`, `zⁿ den` in descending
/// powers of z.
///
/// # Panics
/// If a coefficient is not finite, `den[0] = 0` or `dt` is not a valid sample time.
pub fn observable_canonical_qinv(num: &[f64], den: &[f64], dt: f64) -> StateSpace {
    let len = num.len().max(den.len());
    let pad = |p: &[f64]| {
        let mut v = p.to_vec();
        v.resize(len, 0.0);
        v
    };
    Tf::new(pad(num), pad(den), TimeBase::Discrete { dt })
        .and_then(|tf| tf.to_statespace_observable())
        .expect("a q⁻¹ model of finite coefficients with den[0] ≠ 0 is realisable")
}

/// The transfer function from input `inp` to output `out` of `sys`.
///
/// # Purpose
/// `g(λ) = num(λ)/den(λ) = C_out (λI − A)⁻¹ B_inp + D_out,inp`, with the monic
/// `den = det(λI − A)` of degree n and
/// `num(λ) = det [λI − A, −B_inp; C_out, D_out,inp]` (Schur complement), of degree ≤ n. No
/// cancellation is made: uncontrollable or unobservable modes appear in both (apply
/// [`crate::lti::minreal::minreal`] first to remove them).
///
/// # Method
/// Evaluation and interpolation: both determinants are evaluated by complex LU with partial
/// pivoting at the N = n + 1 points `λ_k = ρ e^{jθ_k}`, `θ_k = 2π(k + ½)/N`, and the
/// coefficients are recovered by the inverse discrete Fourier transform,
/// `c_i ρ^i = (1/N) Σ_k p(λ_k) e^{−j i θ_k}` (exact for degree < N). The radius is ρ = 1 for
/// discrete systems (the unit circle) and the geometric mean of the nonzero pole moduli
/// for continuous ones, so that the scaled coefficients are balanced. The leading
/// coefficients are set exactly (den: 1; num: D_out,inp), and coefficients whose scaled
/// size is below 10·N·ε times the largest are set to zero.
///
/// # References
/// A. Varga and V. Sima, "Numerically stable algorithm for transfer function matrix
/// evaluation", Int. J. Control 33(6), 1981 (the pole–zero alternative). The interpolation
/// is the inverse DFT of a polynomial sampled at N points of a circle (exact for degree
/// < N). Cf. SLICOT TB04AD, which reduces to a Hessenberg form instead.
///
/// # Numerical aspects
/// O(n⁴) flops (n + 1 LU factorisations of order n + 1). The determinants are computed with
/// a backward-stable factorisation at points that need not avoid poles, so each coefficient
/// is accurate to a small multiple of ε·max_k |p(λ_k)|/ρ^i: normwise to ~ε, but small
/// coefficients lose relative accuracy when the pole moduli are widely spread (poles at
/// 10⁻³ … 10³: the smallest denominator coefficients to ~1e-9 relative, measured).
///
/// # Errors
/// [`TfError::IndexOutOfRange`] for an input or output outside the system;
/// [`TfError::Eigen`] if the poles of a continuous system cannot be computed.
pub fn tf_from_statespace(sys: &StateSpace, out: usize, inp: usize) -> Result<Tf, TfError> {
    let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
    if out >= p || inp >= m {
        return Err(TfError::IndexOutOfRange { output: out, input: inp, outputs: p, inputs: m });
    }
    let d = sys.d[(out, inp)];
    if n == 0 {
        return Tf::new(vec![d], vec![1.0], sys.time);
    }
    let rho = match sys.time {
        TimeBase::Discrete { .. } => 1.0,
        TimeBase::Continuous => {
            let moduli: Vec<f64> = crate::lti::poles::poles(sys)?
                .iter()
                .map(|l| l.norm())
                .filter(|&r| r > 0.0 && r.is_finite())
                .collect();
            if moduli.is_empty() {
                1.0
            } else {
                (moduli.iter().map(|r| r.ln()).sum::<f64>() / moduli.len() as f64).exp()
            }
        }
    };
    let npts = n + 1;
    let mut num_vals = Vec::with_capacity(npts);
    let mut den_vals = Vec::with_capacity(npts);
    let mut pencil = nalgebra::DMatrix::<Complex<f64>>::zeros(n + 1, n + 1);
    for k in 0..npts {
        let theta = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / npts as f64;
        let lambda = Complex::from_polar(rho, theta);
        for j in 0..n {
            for i in 0..n {
                pencil[(i, j)] = Complex::new(-sys.a[(i, j)], 0.0);
            }
            pencil[(j, j)] += lambda;
            pencil[(j, n)] = Complex::new(-sys.b[(j, inp)], 0.0);
            pencil[(n, j)] = Complex::new(sys.c[(out, j)], 0.0);
        }
        pencil[(n, n)] = Complex::new(d, 0.0);
        den_vals.push(pencil.view((0, 0), (n, n)).into_owned().lu().determinant());
        num_vals.push(pencil.clone().lu().determinant());
    }
    let interpolate = |vals: &[Complex<f64>], lead: f64| -> Vec<f64> {
        // Ascending coefficients scaled by ρ^i.
        let scaled: Vec<f64> = (0..npts)
            .map(|i| {
                let mut s = Complex::new(0.0, 0.0);
                for (k, v) in vals.iter().enumerate() {
                    let theta = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / npts as f64;
                    s += v * Complex::from_polar(1.0, -(i as f64) * theta);
                }
                s.re / npts as f64
            })
            .collect();
        let mut scaled = scaled;
        scaled[n] = lead * rho.powi(n as i32);
        let big = scaled.iter().fold(0.0f64, |acc, c| acc.max(c.abs()));
        let tiny = 10.0 * npts as f64 * EPS * big;
        let mut desc: Vec<f64> = scaled
            .iter()
            .enumerate()
            .map(|(i, &c)| if c.abs() <= tiny { 0.0 } else { c / rho.powi(i as i32) })
            .collect();
        desc[n] = lead;
        desc.reverse();
        desc
    };
    let den = interpolate(&den_vals, 1.0);
    let num = interpolate(&num_vals, d);
    Tf::new(num, den, sys.time)
}

/// A state-space realisation of a transfer matrix given by rows (`g[i][j]` from input j to
/// output i).
///
/// # Method
/// Each entry is realised in controllable canonical form ([`Tf::to_statespace`]); the
/// entries of a column share their input (stacked outputs), and the columns are appended
/// side by side. The result has Σ deg den_ij states and is in general not minimal: apply
/// [`crate::lti::minreal::minreal`] to it (together: cf. SLICOT TD04AD).
///
/// # Errors
/// [`TfError::BadMatrix`] for an empty or ragged matrix or mixed time bases; the errors of
/// [`Tf::new`] for an invalid entry.
pub fn tf_matrix_to_statespace(g: &[Vec<Tf>]) -> Result<StateSpace, TfError> {
    let p = g.len();
    let m = g.first().map_or(0, |r| r.len());
    if p == 0 || m == 0 || g.iter().any(|r| r.len() != m) {
        return Err(TfError::BadMatrix("expected a non-empty rectangular matrix".to_string()));
    }
    let time = g[0][0].time;
    if g.iter().flatten().any(|t| t.time != time) {
        return Err(TfError::BadMatrix("entries have different time bases".to_string()));
    }
    let parts: Vec<Vec<StateSpace>> = g
        .iter()
        .map(|row| row.iter().map(Tf::to_statespace).collect())
        .collect::<Result<_, _>>()?;
    let n: usize = parts.iter().flatten().map(StateSpace::nstates).sum();
    let (mut a, mut b, mut c, mut d) =
        (Mat::zeros(n, n), Mat::zeros(n, m), Mat::zeros(p, n), Mat::zeros(p, m));
    let mut off = 0;
    for j in 0..m {
        for (i, row) in parts.iter().enumerate() {
            let s = &row[j];
            let k = s.nstates();
            a.view_mut((off, off), (k, k)).copy_from(&s.a);
            b.view_mut((off, j), (k, 1)).copy_from(&s.b);
            c.view_mut((i, off), (1, k)).copy_from(&s.c);
            d[(i, j)] = s.d[(0, 0)];
            off += k;
        }
    }
    Ok(StateSpace::new(a, b, c, d, time)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::freq::freqresp;
    use crate::lti::freq::tests::Rng;

    /// max_i |a_i − b_i| / max_i |b_i| (coefficient vectors of equal length).
    pub(crate) fn coeff_rel(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
    }

    #[test]
    fn tf_to_ss_and_back_on_the_reference_plant() {
        // e_c2d/sys.json "tf": 5625/(s⁴ + 6.7s³ + 644.5s² + 2647.5s + 5625).
        let den = vec![1.0, 6.699999999999999, 644.5, 2647.4999999999995, 5625.0];
        let g = Tf::new(vec![5625.0], den.clone(), TimeBase::Continuous).unwrap();
        let ss = g.to_statespace().unwrap();
        let back = tf_from_statespace(&ss, 0, 0).unwrap();
        assert!(coeff_rel(&back.den, &den) < 1e-13, "{:?}", back.den);
        assert!(coeff_rel(&back.num, &[5625.0]) < 1e-13, "{:?}", back.num);
        let w = [0.1, 1.0, 25.0, 300.0];
        let (a, b) = (g.freqresp(&w), freqresp(&ss, &w));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y[(0, 0)]).norm() < 1e-13 * x.norm());
        }
    }

    #[test]
    fn numerator_roots_are_the_transmission_zeros() {
        // For a minimal SISO system the roots of num are the zeros of the Rosenbrock pencil
        // (two independent routes: DFT interpolation + companion eigenvalues vs QZ).
        let mut rng = Rng(31);
        let times = [TimeBase::Continuous, TimeBase::Discrete { dt: 0.1 }];
        for time in times.into_iter().cycle().take(12) {
            let sys = rng.system(5, 1, 1, time);
            let tf = tf_from_statespace(&sys, 0, 0).unwrap();
            let a = crate::lti::poly::poly_roots(&tf.num).unwrap();
            let b = crate::lti::poles::zeros(&sys).unwrap();
            assert_eq!(a.len(), 5);
            assert_eq!(b.len(), 5);
            for x in &a {
                // Each root matches a zero (nearest one); simple zeros of a random system are
                // well conditioned, so 1e-9 relative leaves a wide margin over ε·κ.
                let d = b.iter().map(|y| (x - y).norm()).fold(f64::INFINITY, f64::min);
                assert!(d < 1e-9 * x.norm().max(1.0), "{x} vs {b:?}");
            }
        }
    }

    #[test]
    fn biproper_and_discrete_round_trip() {
        // (2z² − 0.5z + 0.1)/(z² − 1.2z + 0.5): D = 2.
        let g = Tf::new(vec![2.0, -0.5, 0.1], vec![1.0, -1.2, 0.5], TimeBase::Discrete { dt: 0.1 })
            .unwrap();
        let ss = g.to_statespace().unwrap();
        assert_eq!(ss.d[(0, 0)], 2.0);
        let back = tf_from_statespace(&ss, 0, 0).unwrap();
        assert!(coeff_rel(&back.num, &g.num) < 1e-14, "{:?}", back.num);
        assert!(coeff_rel(&back.den, &g.den) < 1e-14, "{:?}", back.den);
        // A constant is a static gain; an improper function is refused.
        assert_eq!(
            Tf::new(vec![3.0], vec![2.0], TimeBase::Continuous)
                .unwrap()
                .to_statespace()
                .unwrap()
                .nstates(),
            0
        );
        assert!(matches!(
            Tf::new(vec![1.0, 0.0], vec![1.0], TimeBase::Continuous),
            Err(TfError::Improper { num_degree: 1, den_degree: 0 })
        ));
        assert!(matches!(
            Tf::new(vec![1.0], vec![0.0, 0.0], TimeBase::Continuous),
            Err(TfError::ZeroDenominator)
        ));
    }

    #[test]
    fn random_mimo_entries_match_the_frequency_response() {
        // tf_from_statespace of each entry of a random MIMO system, and the transfer matrix
        // realised back, agree with freqresp: the conversion errors are O(ε·n·κ).
        let mut rng = Rng(99);
        for time in [TimeBase::Continuous, TimeBase::Discrete { dt: 0.02 }] {
            let sys = rng.system(6, 2, 2, time);
            let w = [0.05, 0.7, 3.0, 20.0];
            let g = freqresp(&sys, &w);
            let mut rows = Vec::new();
            for i in 0..2 {
                let mut row = Vec::new();
                for j in 0..2 {
                    let t = tf_from_statespace(&sys, i, j).unwrap();
                    for (k, &wk) in w.iter().enumerate() {
                        let v = t.freqresp(&[wk])[0];
                        assert!((v - g[k][(i, j)]).norm() < 1e-11 * g[k][(i, j)].norm().max(1.0));
                    }
                    row.push(t);
                }
                rows.push(row);
            }
            let big = tf_matrix_to_statespace(&rows).unwrap();
            assert_eq!(big.nstates(), 24);
            // The four entries share the 6 poles: the staircase (default threshold 24²·ε
            // relative) finds the order-6 realisation of the original system.
            let small = crate::lti::minreal::minreal(&big, None).unwrap();
            assert_eq!(small.nstates(), 6);
            let (gb, gs) = (freqresp(&big, &w), freqresp(&small, &w));
            for k in 0..w.len() {
                assert!((&gb[k] - &g[k]).norm() < 1e-10 * g[k].norm());
                assert!((&gs[k] - &g[k]).norm() < 1e-10 * g[k].norm());
            }
        }
        assert!(matches!(
            tf_from_statespace(&rng.system(2, 1, 1, TimeBase::Continuous), 1, 0),
            Err(TfError::IndexOutOfRange { .. })
        ));
    }
}
