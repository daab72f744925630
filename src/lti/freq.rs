//! Frequency response `G(λ) = C (λI − A)⁻¹ B + D` of a state-space system over a grid of
//! frequencies, by one Hessenberg reduction and an O(n²) Hessenberg solve per frequency
//! (cf. SLICOT TB05AD).

use crate::linalg::Mat;
use crate::lti::{StateSpace, TimeBase};
use nalgebra::{Complex, DMatrix};

/// Dense complex matrix (p × m frequency-response samples).
pub type CMat = DMatrix<Complex<f64>>;

/// Frequency response of `sys` on the grid `omega_rad_s`.
///
/// # Purpose
/// For each ω in `omega_rad_s` (rad/s) computes the p × m complex matrix
///
/// `G(λ) = C (λ I − A)⁻¹ B + D`, with `λ = jω` (continuous) or `λ = e^{jωT}` (discrete,
/// sample time T),
///
/// where A is n × n, B n × m, C p × n, D p × m.
///
/// # Method
/// (cf. SLICOT TB05AD with `BALEIG = 'N'`, `INITA = 'G'`.) A is reduced once to upper
/// Hessenberg form `H = Qᵀ A Q` by Householder reflections (orthogonal similarity), and
/// `B̃ = Qᵀ B`, `C̃ = C Q` are formed. At each frequency, `(λ I − H) X = B̃` is solved by
/// Gaussian elimination with partial pivoting restricted to the Hessenberg structure (only
/// rows k and k + 1 compete for the pivot in column k), then `G = C̃ X + D`.
///
/// # References
/// A. J. Laub, "Efficient multivariable frequency response computations", IEEE Trans. Autom.
/// Control AC-26(2), 1981, pp. 407–408. SLICOT Library routine TB05AD (release 5.0).
///
/// # Numerical aspects
/// Hessenberg reduction: 10/3 n³ flops once. Per frequency: about 4n² complex flops for the
/// elimination, 2n²m for the triangular solves and 2pnm for the product, i.e. O(n²) for
/// SISO systems instead of the O(n³) of a dense solve. The elimination with partial pivoting
/// is backward stable; the relative error of each sample is of order ε·κ(λI − A).
///
/// # Errors
/// None: at a frequency that is exactly an eigenvalue of A (a pole on the grid, e.g. ω = 0 for
/// an integrator) the response is infinite and every entry of that sample is `∞ + j∞`.
pub fn freqresp(sys: &StateSpace, omega_rad_s: &[f64]) -> Vec<CMat> {
    let hess = HessenbergForm::new(sys);
    omega_rad_s.iter().map(|&w| hess.eval(frequency_point(sys.time, w))).collect()
}

/// Frequency response of input 0 to output 0 of `sys` (the SISO case of [`freqresp`]).
///
/// Systems with no inputs or outputs give zeros.
pub fn freqresp_siso(sys: &StateSpace, omega_rad_s: &[f64]) -> Vec<Complex<f64>> {
    if sys.ninputs() == 0 || sys.noutputs() == 0 {
        return vec![Complex::new(0.0, 0.0); omega_rad_s.len()];
    }
    freqresp(sys, omega_rad_s).into_iter().map(|g| g[(0, 0)]).collect()
}

/// The point λ of the complex plane at which ω is evaluated: jω, or e^{jωT}.
pub fn frequency_point(time: TimeBase, omega_rad_s: f64) -> Complex<f64> {
    match time {
        TimeBase::Continuous => Complex::new(0.0, omega_rad_s),
        TimeBase::Discrete { dt } => Complex::from_polar(1.0, omega_rad_s * dt),
    }
}

/// A system in Hessenberg coordinates `(H, B̃, C̃, D)` = `(QᵀAQ, QᵀB, CQ, D)`, ready for
/// evaluation at many points λ.
#[derive(Debug, Clone)]
pub struct HessenbergForm {
    h: Mat,
    bt: Mat,
    ct: Mat,
    d: Mat,
}

impl HessenbergForm {
    /// Reduces `sys.a` to upper Hessenberg form once (Householder, cf. LAPACK DGEHRD).
    pub fn new(sys: &StateSpace) -> Self {
        let n = sys.nstates();
        if n <= 1 {
            return HessenbergForm {
                h: sys.a.clone(),
                bt: sys.b.clone(),
                ct: sys.c.clone(),
                d: sys.d.clone(),
            };
        }
        let (q, mut h) = sys.a.clone().hessenberg().unpack();
        // Entries below the subdiagonal are exact zeros in theory; make them so.
        for j in 0..n {
            for i in (j + 2)..n {
                h[(i, j)] = 0.0;
            }
        }
        HessenbergForm { h, bt: q.transpose() * &sys.b, ct: &sys.c * &q, d: sys.d.clone() }
    }

    /// `G(λ) = C̃ (λI − H)⁻¹ B̃ + D` at one point λ of the complex plane, in O(n²(m + 1) + pnm).
    pub fn eval(&self, lambda: Complex<f64>) -> CMat {
        let n = self.h.nrows();
        let m = self.bt.ncols();
        let p = self.ct.nrows();
        let zero = Complex::new(0.0, 0.0);
        // Work arrays, column-major: M = λI − H (upper Hessenberg), X = B̃.
        let mut a = vec![zero; n * n];
        for j in 0..n {
            for i in 0..(j + 2).min(n) {
                a[i + j * n] = Complex::new(-self.h[(i, j)], 0.0);
            }
            a[j + j * n] += lambda;
        }
        let mut x = vec![zero; n * m];
        for j in 0..m {
            for i in 0..n {
                x[i + j * n] = Complex::new(self.bt[(i, j)], 0.0);
            }
        }
        // Elimination of the subdiagonal with partial pivoting between rows k and k + 1.
        let mut singular = false;
        for k in 0..n.saturating_sub(1) {
            if a[k + 1 + k * n].norm_sqr() > a[k + k * n].norm_sqr() {
                for j in k..n {
                    a.swap(k + j * n, k + 1 + j * n);
                }
                for j in 0..m {
                    x.swap(k + j * n, k + 1 + j * n);
                }
            }
            let piv = a[k + k * n];
            if piv == zero {
                singular = true;
                break;
            }
            let l = a[k + 1 + k * n] / piv;
            a[k + 1 + k * n] = zero;
            if l != zero {
                for j in (k + 1)..n {
                    let akj = a[k + j * n];
                    a[k + 1 + j * n] -= l * akj;
                }
                for j in 0..m {
                    let xk = x[k + j * n];
                    x[k + 1 + j * n] -= l * xk;
                }
            }
        }
        if !singular && (0..n).any(|k| a[k + k * n] == zero) {
            singular = true;
        }
        if singular {
            let inf = Complex::new(f64::INFINITY, f64::INFINITY);
            return CMat::from_element(p, m, inf);
        }
        // Back substitution with the upper-triangular factor, column by column.
        for j in 0..m {
            let xj = &mut x[j * n..(j + 1) * n];
            for k in (0..n).rev() {
                let v = xj[k] / a[k + k * n];
                xj[k] = v;
                for i in 0..k {
                    xj[i] -= a[i + k * n] * v;
                }
            }
        }
        CMat::from_fn(p, m, |i, j| {
            let mut s = Complex::new(self.d[(i, j)], 0.0);
            for k in 0..n {
                s += x[k + j * n] * self.ct[(i, k)];
            }
            s
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small deterministic generator (xorshift64*) for seeded random test matrices.
    pub(crate) struct Rng(pub u64);
    impl Rng {
        pub(crate) fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
            (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        pub(crate) fn mat(&mut self, r: usize, c: usize) -> Mat {
            Mat::from_fn(r, c, |_, _| self.uniform())
        }
        /// A random system whose A is shifted to be stable (continuous) or scaled inside the
        /// unit disk (discrete).
        pub(crate) fn system(
            &mut self,
            n: usize,
            m: usize,
            p: usize,
            time: TimeBase,
        ) -> StateSpace {
            let mut a = self.mat(n, n);
            let eig = a.complex_eigenvalues();
            match time {
                TimeBase::Continuous => {
                    let abscissa = eig.iter().map(|l| l.re).fold(f64::MIN, f64::max);
                    for i in 0..n {
                        a[(i, i)] -= abscissa + 0.1;
                    }
                }
                TimeBase::Discrete { .. } => {
                    let radius = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
                    a /= radius * 1.1;
                }
            }
            StateSpace::new(a, self.mat(n, m), self.mat(p, n), self.mat(p, m), time).unwrap()
        }
    }

    /// G(λ) by a dense complex LU solve of (λI − A) X = B (the reference method).
    pub(crate) fn dense_response(sys: &StateSpace, lambda: Complex<f64>) -> CMat {
        let n = sys.nstates();
        let cz = |m: &Mat| m.map(|v| Complex::new(v, 0.0));
        let mut m = -cz(&sys.a);
        for i in 0..n {
            m[(i, i)] += lambda;
        }
        let x = m.lu().solve(&cz(&sys.b)).expect("λ is not a pole");
        cz(&sys.c) * x + cz(&sys.d)
    }

    fn rel_diff(a: &CMat, b: &CMat) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn agrees_with_dense_solve_on_random_systems() {
        // Both methods are backward stable; on these well-conditioned systems (poles at least
        // 0.1 inside the stability boundary, or |z| ≤ 1/1.1) κ(λI − A) ≲ 1e3, so 1e-12 relative leaves a margin.
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let mut worst: f64 = 0.0;
        for &(n, m, p) in &[(1, 1, 1), (2, 1, 1), (5, 2, 3), (17, 1, 1), (30, 3, 2), (50, 2, 2)] {
            for time in [TimeBase::Continuous, TimeBase::Discrete { dt: 0.01 }] {
                let sys = rng.system(n, m, p, time);
                let omega: Vec<f64> = (0..25).map(|k| 10f64.powf(-2.0 + 0.2 * k as f64)).collect();
                let g = freqresp(&sys, &omega);
                for (gk, &w) in g.iter().zip(&omega) {
                    let reference = dense_response(&sys, frequency_point(time, w));
                    worst = worst.max(rel_diff(gk, &reference));
                }
            }
        }
        assert!(worst < 1e-12, "worst relative difference {worst:e}");
    }

    #[test]
    fn first_order_lag_by_hand() {
        // G(s) = 2/(s + 3): G(j4) = 2/(3 + 4j) = (6 − 8j)/25.
        let sys = StateSpace::new(
            Mat::from_element(1, 1, -3.0),
            Mat::from_element(1, 1, 2.0),
            Mat::from_element(1, 1, 1.0),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        )
        .unwrap();
        let g = freqresp_siso(&sys, &[4.0])[0];
        assert!((g - Complex::new(6.0 / 25.0, -8.0 / 25.0)).norm() < 4.0 * crate::linalg::EPS);
        // Discrete integrator T/(z − 1) has its pole at ω = 0: the sample is infinite.
        let int = StateSpace::new(
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 1.0),
            Mat::from_element(1, 1, 0.1),
            Mat::zeros(1, 1),
            TimeBase::Discrete { dt: 0.1 },
        )
        .unwrap();
        let g = freqresp_siso(&int, &[0.0])[0];
        assert!(g.re.is_infinite() && g.im.is_infinite(), "{g}");
    }

    #[test]
    fn static_gain_has_flat_response() {
        let d = Mat::from_row_slice(2, 1, &[1.5, -2.0]);
        let sys = StateSpace::gain(d, TimeBase::Continuous).unwrap();
        let g = freqresp(&sys, &[0.0, 1.0, 1e3]);
        assert_eq!(g.len(), 3);
        for gk in &g {
            assert_eq!(gk[(0, 0)], Complex::new(1.5, 0.0));
            assert_eq!(gk[(1, 0)], Complex::new(-2.0, 0.0));
        }
    }
}
