//! The linear part of the equations of motion: `M q̈ + C q̇ + K q = b F + Σ_i e_{c_i} f_i`,
//! with the Coulomb friction forces `f_i` acting on the contact coordinates `c_i`.
//!
//! Purpose: build M, C, K (n × n), the force input b (n) and the output row (the
//! end-effector position, 1 × n) of
//! - the x axis with belt springs: `q = [θ_R, θ_L, x1, x2]` (n = 4); torsion spring k between
//!   θ_R and θ_L, belt springs k_b between θ_L and x1 and between θ_R and x2, `F_x` on θ_R,
//!   friction on x1 and x2, output `x_e = (1−λ) x1 + λ x2`;
//! - the x axis with stiff belts (θ_L = x1, θ_R = x2, the three-body model of eq. 4.1):
//!   `q = [x1, x2]` (n = 2);
//! - the y axis: `q = [pulley, end-effector]` (n = 2), belt spring between them, `F_y` on the
//!   pulley, friction and output on the end-effector.
//!
//! and the coordinates the encoders read ([`EncoderAt`]): `enc_r_x` = θ_R and `enc_l_x` = θ_L
//! (x2 and x1 with stiff belts), `enc_y` = the pulley, motor 2's own coordinate (the y axis
//! has one: the belt spring sits between it and the end-effector, so `enc_y − y_e` is the
//! belt's stretch).
//!
//! The slide block of M is the beam as a uniform bar on two supports plus the end-effector as
//! a point mass at lever fraction λ: `M[x1,x1] = m_s1 + m_b/3 + m_e (1−λ)²`,
//! `M[x2,x2] = m_s2 + m_b/3 + m_e λ²`, `M[x1,x2] = m_b/6 + m_e λ(1−λ)`. Every spring has a
//! parallel damper `c = 2 ζ sqrt(k m_c)`.
//!
//! References: plant-model.md (the project's reconstruction of eq. 4.1 of the thesis,
//! de Vries-style XY-table, chapter 4).

use crate::linalg::Mat;
use crate::lti::{StateSpace, TimeBase};
use crate::sim::plant::Plant;

/// The linear mechanics of one axis and where friction and the force act.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanism {
    /// Mass matrix M (kg), symmetric positive definite.
    pub m: Mat,
    /// Damping matrix C (N s/m).
    pub c: Mat,
    /// Stiffness matrix K (N/m).
    pub k: Mat,
    /// Where the actuator force enters (n entries).
    pub b: Vec<f64>,
    /// Coordinates carrying Coulomb friction (at most two).
    pub contacts: Vec<usize>,
    /// The end-effector position as a combination of the coordinates (n entries).
    pub output: Vec<f64>,
    /// The coordinates the axis' encoders read, in column order.
    pub encoders: Vec<EncoderAt>,
}

/// An encoder: the CSV column it fills and the coordinate it reads (belt travel, m).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncoderAt {
    /// The column, `enc_r_x`, `enc_l_x` or `enc_y`.
    pub column: &'static str,
    /// The index of the coordinate in q.
    pub coordinate: usize,
}

/// The encoder columns of a run, in file order: the x shaft's motor end θ_R, its left end
/// θ_L, motor 2's pulley.
pub const ENCODER_COLUMNS: [&str; 3] = ["enc_r_x", "enc_l_x", "enc_y"];

const fn encoder(column: usize, coordinate: usize) -> EncoderAt {
    EncoderAt { column: ENCODER_COLUMNS[column], coordinate }
}

/// Adds a spring of stiffness `k` (and its damper `c`) between coordinates `i` and `j`.
fn add_spring(kmat: &mut Mat, cmat: &mut Mat, i: usize, j: usize, k: f64, c: f64) {
    for (mat, v) in [(kmat, k), (cmat, c)] {
        mat[(i, i)] += v;
        mat[(j, j)] += v;
        mat[(i, j)] -= v;
        mat[(j, i)] -= v;
    }
}

/// Damper constant `c = 2 ζ sqrt(k m_c)`.
fn damper(zeta: f64, k: f64, m_c: f64) -> f64 {
    2.0 * zeta * (k * m_c).sqrt()
}

/// The 2 × 2 slide block of the x mass matrix at lever fraction λ, `[[M11, M12], [M12, M22]]`.
pub fn slide_masses(plant: &Plant, lambda: f64) -> [[f64; 2]; 2] {
    let x = &plant.x;
    let (mb, me) = (x.m_beam_kg, x.m_end_effector_kg);
    let m11 = x.m_slide1_kg + mb / 3.0 + me * (1.0 - lambda) * (1.0 - lambda);
    let m22 = x.m_slide2_kg + mb / 3.0 + me * lambda * lambda;
    let m12 = mb / 6.0 + me * lambda * (1.0 - lambda);
    [[m11, m12], [m12, m22]]
}

/// Number of coordinates of the x axis (4 with belt springs, 2 with stiff belts).
pub fn x_dof(plant: &Plant) -> usize {
    if plant.x.k_belt_n_per_m.is_some() {
        4
    } else {
        2
    }
}

/// The x axis at torsion stiffness `k_n_per_m` and lever fraction λ.
pub fn x_mechanism(plant: &Plant, k_n_per_m: f64, lambda: f64) -> Mechanism {
    let x = &plant.x;
    let s = slide_masses(plant, lambda);
    let zeta = x.damping_ratio;
    let c_t = damper(zeta, k_n_per_m, x.damping_mass_torsion_kg);
    match x.k_belt_n_per_m {
        Some(kb) => {
            // q = [θ_R, θ_L, x1, x2]
            let mut m = Mat::zeros(4, 4);
            m[(0, 0)] = x.m_motor_kg;
            m[(1, 1)] = x.m_shaft_left_kg;
            m[(2, 2)] = s[0][0];
            m[(3, 3)] = s[1][1];
            m[(2, 3)] = s[0][1];
            m[(3, 2)] = s[1][0];
            let mut k = Mat::zeros(4, 4);
            let mut c = Mat::zeros(4, 4);
            add_spring(&mut k, &mut c, 0, 1, k_n_per_m, c_t);
            add_spring(&mut k, &mut c, 1, 2, kb, damper(zeta, kb, x.damping_mass_belt_left_kg));
            add_spring(&mut k, &mut c, 0, 3, kb, damper(zeta, kb, x.damping_mass_belt_right_kg));
            Mechanism {
                m,
                c,
                k,
                b: vec![1.0, 0.0, 0.0, 0.0],
                contacts: vec![2, 3],
                output: vec![0.0, 0.0, 1.0 - lambda, lambda],
                encoders: vec![encoder(0, 0), encoder(1, 1)],
            }
        }
        None => {
            // q = [x1 (= θ_L), x2 (= θ_R)]
            let mut m = Mat::zeros(2, 2);
            m[(0, 0)] = s[0][0] + x.m_shaft_left_kg;
            m[(1, 1)] = s[1][1] + x.m_motor_kg;
            m[(0, 1)] = s[0][1];
            m[(1, 0)] = s[1][0];
            let mut k = Mat::zeros(2, 2);
            let mut c = Mat::zeros(2, 2);
            add_spring(&mut k, &mut c, 0, 1, k_n_per_m, c_t);
            Mechanism {
                m,
                c,
                k,
                b: vec![0.0, 1.0],
                contacts: vec![0, 1],
                output: vec![1.0 - lambda, lambda],
                // θ_R = x2, θ_L = x1.
                encoders: vec![encoder(0, 1), encoder(1, 0)],
            }
        }
    }
}

/// The y axis.
pub fn y_mechanism(plant: &Plant) -> Mechanism {
    let y = &plant.y;
    let (mp, me) = (y.m_pulley_kg, y.m_end_effector_kg);
    let mut m = Mat::zeros(2, 2);
    m[(0, 0)] = mp;
    m[(1, 1)] = me;
    let mut k = Mat::zeros(2, 2);
    let mut c = Mat::zeros(2, 2);
    let m_c = mp * me / (mp + me);
    add_spring(
        &mut k,
        &mut c,
        0,
        1,
        y.k_belt_n_per_m,
        damper(y.damping_ratio, y.k_belt_n_per_m, m_c),
    );
    Mechanism {
        m,
        c,
        k,
        b: vec![1.0, 0.0],
        contacts: vec![1],
        output: vec![0.0, 1.0],
        encoders: vec![encoder(2, 0)],
    }
}

impl Mechanism {
    /// Number of coordinates n.
    pub fn dof(&self) -> usize {
        self.m.nrows()
    }

    /// The highest undamped natural frequency `sqrt(λ_max(M⁻¹K))` (rad/s), from the
    /// symmetric eigenproblem `L⁻¹ K L⁻ᵀ` with `M = L Lᵀ`; `None` if M is not positive definite.
    pub fn max_natural_frequency(&self) -> Option<f64> {
        let chol = self.m.clone().cholesky()?;
        let linv = chol.l().try_inverse()?;
        let kk = &linv * &self.k * linv.transpose();
        let kk = (&kk + kk.transpose()) * 0.5;
        let ev = kk.symmetric_eigenvalues();
        Some(ev.iter().fold(0.0_f64, |a, &b| a.max(b)).max(0.0).sqrt())
    }

    /// The continuous state space `[q; q̇]' = A [q; q̇] + B F`, output the end-effector
    /// position (2n states, 1 input, 1 output), friction left out.
    pub fn to_statespace(&self) -> Option<StateSpace> {
        let n = self.dof();
        let minv = self.m.clone().cholesky()?.inverse();
        let mut a = Mat::zeros(2 * n, 2 * n);
        let mk = -&minv * &self.k;
        let mc = -&minv * &self.c;
        let bvec = Mat::from_column_slice(n, 1, &self.b);
        let mb = &minv * bvec;
        let mut b = Mat::zeros(2 * n, 1);
        let mut c = Mat::zeros(1, 2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = mk[(i, j)];
                a[(n + i, n + j)] = mc[(i, j)];
            }
            b[(n + i, 0)] = mb[(i, 0)];
            c[(0, i)] = self.output[i];
        }
        StateSpace::new(a, b, c, Mat::zeros(1, 1), TimeBase::Continuous).ok()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn default_plant() -> Plant {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/xytable.json");
        crate::io::plant::read_plant(std::path::Path::new(path)).expect("default plant reads").0
    }

    #[test]
    fn total_mass_is_the_thesis_effective_mass() {
        // plant-model.md: total moving mass ≈ 39.4 kg against the thesis' m_x = 40 kg; the
        // slide block sums to m_s1 + m_s2 + m_b + m_e for every λ (a rigid translation).
        let p = default_plant();
        for lambda in [0.0, 0.143, 0.5, 0.857, 1.0] {
            let mech = x_mechanism(&p, 4600.0, lambda);
            let total: f64 = mech.m.iter().sum();
            assert!((total - 39.4).abs() < 1e-12, "λ = {lambda}: {total}");
            // Rigid translation costs no spring force.
            let ones = Mat::from_element(4, 1, 1.0);
            assert!((&mech.k * &ones).norm() < 1e-9);
            assert!((&mech.c * &ones).norm() < 1e-9);
        }
    }

    #[test]
    fn stiffest_torsion_mode_is_near_1300_rad_s() {
        // plant-model.md: "The torsion spring up to 2.1e6 N/m gives modes near 1300 rad/s".
        let p = default_plant();
        let w = x_mechanism(&p, 2_135_500.0, 0.5).max_natural_frequency().unwrap();
        assert!((1100.0..1500.0).contains(&w), "{w}");
    }
}
