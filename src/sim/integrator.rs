//! The fixed-step integrator: the trapezoidal rule (implicit midpoint on the linear part)
//! with Coulomb friction as a set-valued force, sub-stepped inside each 10 ms sample.
//!
//! Purpose: advance `M q̈ + C q̇ + K q = b F + J f`, `f_i ∈ −W_i Sign(ẋ_{c_i})`, over one
//! sub-step h with the force F held (zero-order hold), for n ≤ 4 coordinates and at most two
//! friction contacts.
//!
//! Method: with `q⁺ = q + h/2 (v + v⁺)` and the trapezoidal momentum balance
//! `M (v⁺ − v) = h [−C (v + v⁺)/2 − K (q + q⁺)/2 + b F + J f]`,
//! ```text
//!     S v⁺ = (M − h/2 C − h²/4 K) v − h K q + h b F + h J f,   S = M + h/2 C + h²/4 K,
//! ```
//! so `v⁺ = P v + Q q + r F + H f` with `P = S⁻¹(M − h/2 C − h²/4 K)`, `Q = −h S⁻¹K`,
//! `r = h S⁻¹ b`, `H = h S⁻¹ J`, and the contact velocities are `v⁺_c = v_free,c + G f` with
//! `G = Jᵀ H` (symmetric positive definite). The friction impulse is implicit in the
//! end-of-step velocity and solved exactly (`sim::friction`, Moreau's time stepping): sticking
//! is exact, there is no regularisation.
//!
//! The linear part is A-stable and conserves the energy of undamped modes (the trapezoidal
//! rule is symplectic for linear systems), so the step is limited by accuracy only: the
//! frequency of a mode ω is reproduced as `(2/h) atan(ωh/2)`, a relative error of
//! `(ωh)²/12`. The step is chosen per run as `h = T / N` with
//! `N = max(min_substeps, ⌈T ω_max / max_omega_h⌉)`, `ω_max` the highest undamped mode over the
//! y range: with the default `max_omega_h = 0.3`, the stiffest torsion spring (ω ≈ 1250 rad/s)
//! gets N = 42 (0.75 % frequency error on a mode the first loop barely excites) and the soft
//! springs N = 10. Halving h changes the RMS tracking errors by far less than 1 % (tested).
//! The x mass matrix depends on the end-effector's y; it is frozen over each sample at the
//! y of the sample's start (the terms in Ṁ are neglected, as in eq. 4.1), so the matrices
//! above are refreshed once per sample.
//!
//! References: J. J. Moreau (1988), see `sim::friction`; E. Hairer, C. Lubich, G. Wanner,
//! Geometric Numerical Integration, 2nd ed., Springer 2006, §VI (symplecticity of the
//! implicit midpoint rule).
//!
//! Numerical aspects: per sub-step three n × n matrix–vector products and a ≤ 2 × 2
//! contact solve (~120 flops for n = 4); per refresh one n × n inverse of the SPD matrix S.
//!
//! Errors: [`IntegratorError::SingularIterationMatrix`] if S cannot be inverted (a mass
//! matrix that is not positive definite).

use crate::sim::dynamics::Mechanism;
use crate::sim::friction::{solve_contacts, Contact};
use nalgebra::{SMatrix, SVector};

/// Failures of the integrator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegratorError {
    /// `S = M + h/2 C + h²/4 K` could not be inverted.
    #[error("the iteration matrix M + h/2 C + h²/4 K is singular (h = {h} s): the mass matrix is not positive definite")]
    SingularIterationMatrix {
        /// The sub-step (s).
        h: f64,
    },
}

/// One axis' precomputed trapezoidal step with `N` coordinates.
#[derive(Debug, Clone)]
pub struct Stepper<const N: usize> {
    h: f64,
    p: SMatrix<f64, N, N>,
    q: SMatrix<f64, N, N>,
    r: SVector<f64, N>,
    h_cols: [SVector<f64, N>; 2],
    g: [[f64; 2]; 2],
    contacts: [usize; 2],
    nc: usize,
}

/// The state of one axis: coordinates, velocities and the contact pattern.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisState<const N: usize> {
    /// Positions q (m).
    pub q: SVector<f64, N>,
    /// Velocities q̇ (m/s).
    pub v: SVector<f64, N>,
    /// The contact states of the last step.
    pub pattern: [Contact; 2],
}

impl<const N: usize> AxisState<N> {
    /// At rest with every coordinate at `position` (springs relaxed), contacts sticking.
    pub fn at_rest(position: f64) -> Self {
        AxisState {
            q: SVector::from_element(position),
            v: SVector::zeros(),
            pattern: [Contact::Stick; 2],
        }
    }
}

impl<const N: usize> Stepper<N> {
    /// Precomputes the step of size `h` for `mech` (which must have N coordinates);
    /// `with_friction = false` leaves the contacts out.
    pub fn new(mech: &Mechanism, h: f64, with_friction: bool) -> Result<Self, IntegratorError> {
        debug_assert_eq!(mech.dof(), N);
        let m = SMatrix::<f64, N, N>::from_fn(|i, j| mech.m[(i, j)]);
        let c = SMatrix::<f64, N, N>::from_fn(|i, j| mech.c[(i, j)]);
        let k = SMatrix::<f64, N, N>::from_fn(|i, j| mech.k[(i, j)]);
        let b = SVector::<f64, N>::from_fn(|i, _| mech.b[i]);
        let contacts = if with_friction { &mech.contacts[..] } else { &[] };
        Self::from_matrices(&m, &c, &k, &b, contacts, h)
    }

    /// As [`Stepper::new`] from fixed-size matrices; `contacts` lists the friction
    /// coordinates (at most two are used).
    pub fn from_matrices(
        m: &SMatrix<f64, N, N>,
        c: &SMatrix<f64, N, N>,
        k: &SMatrix<f64, N, N>,
        b: &SVector<f64, N>,
        contact_list: &[usize],
        h: f64,
    ) -> Result<Self, IntegratorError> {
        let (m, c, k, b) = (*m, *c, *k, *b);
        let s = m + c * (h / 2.0) + k * (h * h / 4.0);
        let sinv = s.try_inverse().ok_or(IntegratorError::SingularIterationMatrix { h })?;
        let p = sinv * (m - c * (h / 2.0) - k * (h * h / 4.0));
        let q = sinv * k * (-h);
        let r = sinv * b * h;
        let nc = contact_list.len().min(2);
        let mut contacts = [0usize; 2];
        let mut h_cols = [SVector::<f64, N>::zeros(); 2];
        for (slot, &ci) in contact_list.iter().take(nc).enumerate() {
            contacts[slot] = ci;
            h_cols[slot] = sinv.column(ci) * h;
        }
        let mut g = [[0.0; 2]; 2];
        for i in 0..nc {
            for j in 0..nc {
                g[i][j] = h_cols[j][contacts[i]];
            }
        }
        Ok(Stepper { h, p, q, r, h_cols, g, contacts, nc })
    }

    /// The sub-step h (s).
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The contact coordinates in use (empty with friction off).
    pub fn contacts(&self) -> &[usize] {
        &self.contacts[..self.nc]
    }

    /// Advances `state` by one sub-step with force `force` (N) and friction levels
    /// `w` (N, one per contact).
    #[inline]
    pub fn step(&self, state: &mut AxisState<N>, force: f64, w: [f64; 2]) {
        let mut v_new = self.p * state.v + self.q * state.q + self.r * force;
        if self.nc > 0 {
            let mut vf = [0.0; 2];
            for i in 0..self.nc {
                vf[i] = v_new[self.contacts[i]];
            }
            let f = solve_contacts(self.nc, vf, self.g, w, &mut state.pattern);
            for (col, fi) in self.h_cols.iter().zip(f).take(self.nc) {
                v_new += col * fi;
            }
            // Sticking contacts are exactly at rest (the solve leaves rounding of order
            // ε·|v_free|; zeroing it keeps a stuck body's position bit-exact).
            for i in 0..self.nc {
                if state.pattern[i] == Contact::Stick {
                    v_new[self.contacts[i]] = 0.0;
                }
            }
        }
        state.q += (state.v + v_new) * (self.h / 2.0);
        state.v = v_new;
    }
}

/// The number of sub-steps per sample: `max(min_substeps, ⌈T ω_max / max_omega_h⌉)`.
pub fn substeps(
    sample_time_s: f64,
    omega_max: f64,
    max_omega_h: f64,
    min_substeps: usize,
) -> usize {
    let n = (sample_time_s * omega_max / max_omega_h).ceil();
    (n as usize).max(min_substeps).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;

    fn oscillator(m: f64, k: f64, c: f64) -> Mechanism {
        Mechanism {
            m: Mat::from_element(1, 1, m),
            c: Mat::from_element(1, 1, c),
            k: Mat::from_element(1, 1, k),
            b: vec![1.0],
            contacts: vec![0],
            output: vec![1.0],
            encoders: Vec::new(),
        }
    }

    #[test]
    fn undamped_oscillator_keeps_its_energy_and_the_predicted_frequency() {
        // ω = 1300 rad/s, ωh = 0.65: the trapezoidal rule keeps ½kq² + ½mv² exactly
        // (to rounding) and turns by 2 atan(ωh/2) per step.
        let (m, k) = (1.0, 1300.0f64 * 1300.0);
        let h = 0.5e-3;
        let st = Stepper::<1>::new(&oscillator(m, k, 0.0), h, false).unwrap();
        let mut s = AxisState::<1>::at_rest(1e-3);
        let e0 = 0.5 * k * 1e-6;
        let steps = 10_000;
        for _ in 0..steps {
            st.step(&mut s, 0.0, [0.0; 2]);
        }
        let e = 0.5 * k * s.q[0] * s.q[0] + 0.5 * m * s.v[0] * s.v[0];
        assert!((e - e0).abs() < 1e-10 * e0, "{e} vs {e0}");
        let phase = steps as f64 * 2.0 * (1300.0 * h / 2.0).atan();
        assert!((s.q[0] - 1e-3 * phase.cos()).abs() < 1e-9, "{}", s.q[0]);
    }

    #[test]
    fn a_body_under_a_force_below_its_friction_stays_exactly_at_rest() {
        // plant-model.md: "a body at rest stays at rest while the net applied force is below
        // the friction level". 7.9 N against 8 N, for 10 s of sub-steps.
        let st = Stepper::<1>::new(&oscillator(2.3, 0.0, 0.0), 1e-3, true).unwrap();
        let mut s = AxisState::<1>::at_rest(0.1);
        for _ in 0..10_000 {
            st.step(&mut s, 7.9, [8.0, 0.0]);
        }
        assert_eq!((s.q[0], s.v[0]), (0.1, 0.0));
        // Above the level it accelerates at (F − W)/m.
        let mut s = AxisState::<1>::at_rest(0.0);
        for _ in 0..1000 {
            st.step(&mut s, 10.0, [8.0, 0.0]);
        }
        assert!((s.v[0] - 2.0 / 2.3).abs() < 1e-12, "{}", s.v[0]);
    }

    #[test]
    fn a_sliding_body_stops_in_the_coulomb_distance() {
        // v0 = 0.5 m/s, deceleration W/m: stops after v0²m/(2W) and stays stopped.
        let (m, w, v0) = (4.0, 10.0, 0.5);
        let st = Stepper::<1>::new(&oscillator(m, 0.0, 0.0), 1e-4, true).unwrap();
        let mut s = AxisState::<1>::at_rest(0.0);
        s.v[0] = v0;
        s.pattern = [Contact::SlipPositive; 2];
        for _ in 0..10_000 {
            st.step(&mut s, 0.0, [w, 0.0]);
        }
        let expected = v0 * v0 * m / (2.0 * w);
        assert_eq!(s.v[0], 0.0);
        // One step of resolution: |error| ≤ v0·h.
        assert!((s.q[0] - expected).abs() < v0 * 1e-4, "{} vs {expected}", s.q[0]);
    }
}
