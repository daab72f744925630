//! Coulomb friction as a set-valued force, solved exactly inside an implicit time step.
//!
//! Purpose: given the end-of-step contact velocities without friction `v_free` (n_c ≤ 2) and
//! the symmetric positive definite step compliance `G` (n_c × n_c, velocity change per unit
//! friction force), find the friction forces `f` with
//!
//! ```text
//!     v⁺ = v_free + G f,     f_i ∈ −W_i Sign(v⁺_i)
//! ```
//! where `Sign(0) = [−1, 1]`: a contact either sticks (`v⁺_i = 0`, `|f_i| ≤ W_i`) or slips
//! (`f_i = −W_i sign(v⁺_i)`). This is Moreau's time-stepping treatment of dry friction: a
//! body at rest under a net force below its friction level stays exactly at rest, with no
//! regularisation parameter (unlike `tanh(v/ε)`), so Karnopp's stick band is not needed.
//!
//! Method: the problem is the optimality condition of the strictly convex
//! `min ½ vᵀG⁻¹v − vᵀG⁻¹v_free + Σ W_i |v_i|`, so it has exactly one solution; with at most
//! two contacts the 3^n_c stick/slip-sign patterns are enumerated (the previous step's
//! pattern first), each solved by a 1 × 1 or 2 × 2 linear system and checked for
//! consistency. Rounding at a pattern boundary is resolved by taking the least violating
//! pattern.
//!
//! References: J. J. Moreau, "Unilateral contact and dry friction in finite freedom
//! dynamics", CISM Courses 302, Springer 1988; D. Karnopp, "Computer simulation of stick-slip
//! friction in mechanical dynamic systems", J. Dyn. Sys. Meas. Control 107, 1985.
//!
//! Numerical aspects: at most 9 patterns of ≤ 2 × 2 solves, ~100 flops; G is well
//! conditioned (a compliance of masses over a step).

/// The state of one contact in a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// Sticking: zero velocity, friction force inside its cone.
    Stick,
    /// Slipping in the positive direction: `f = −W`.
    SlipPositive,
    /// Slipping in the negative direction: `f = +W`.
    SlipNegative,
}

const PATTERNS: [Contact; 3] = [Contact::Stick, Contact::SlipPositive, Contact::SlipNegative];

/// Solves one pattern; returns the forces and the constraint violation (0 when consistent).
fn solve_pattern(
    pattern: [Contact; 2],
    nc: usize,
    v_free: [f64; 2],
    g: [[f64; 2]; 2],
    w: [f64; 2],
) -> ([f64; 2], f64) {
    let mut f = [0.0; 2];
    let mut stick = [false; 2];
    for i in 0..nc {
        match pattern[i] {
            Contact::Stick => stick[i] = true,
            Contact::SlipPositive => f[i] = -w[i],
            Contact::SlipNegative => f[i] = w[i],
        }
    }
    // Sticking contacts: solve G_SS f_S = −(v_free_S + G_S,slip f_slip). With one
    // contact f[1] = 0, so the coupling terms vanish.
    match (stick[0], stick[1]) {
        (true, false) => f[0] = -(v_free[0] + g[0][1] * f[1]) / g[0][0],
        (false, true) => f[1] = -(v_free[1] + g[1][0] * f[0]) / g[1][1],
        (true, true) => {
            let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
            f[0] = (-v_free[0] * g[1][1] + v_free[1] * g[0][1]) / det;
            f[1] = (-v_free[1] * g[0][0] + v_free[0] * g[1][0]) / det;
        }
        (false, false) => {}
    }
    let mut violation: f64 = 0.0;
    for i in 0..nc {
        let v = v_free[i] + g[i][0] * f[0] + g[i][1] * f[1];
        let scale = w[i].max(f64::MIN_POSITIVE);
        violation += match pattern[i] {
            Contact::Stick => (f[i].abs() - w[i]).max(0.0) / scale,
            Contact::SlipPositive => (-v).max(0.0) / g[i][i] / scale,
            Contact::SlipNegative => v.max(0.0) / g[i][i] / scale,
        };
    }
    (f, violation)
}

/// Finds the friction forces of one step (see the module doc); `pattern` holds the previous
/// step's contact states on entry and this step's on return.
pub fn solve_contacts(
    nc: usize,
    v_free: [f64; 2],
    g: [[f64; 2]; 2],
    w: [f64; 2],
    pattern: &mut [Contact; 2],
) -> [f64; 2] {
    if nc == 0 {
        return [0.0; 2];
    }
    // Relative tolerance of the consistency check: rounding of the 2 × 2 solves.
    const TOL: f64 = 1e-12;
    let (f, viol) = solve_pattern(*pattern, nc, v_free, g, w);
    if viol <= TOL {
        return f;
    }
    let mut best = (f, viol, *pattern);
    let second: &[Contact] = if nc == 2 { &PATTERNS } else { &PATTERNS[..1] };
    for &p0 in &PATTERNS {
        for &p1 in second {
            let cand = [p0, p1];
            if cand == *pattern {
                continue;
            }
            let (f, viol) = solve_pattern(cand, nc, v_free, g, w);
            if viol < best.1 {
                best = (f, viol, cand);
                if viol <= TOL {
                    *pattern = cand;
                    return f;
                }
            }
        }
    }
    *pattern = best.2;
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_single_contact_sticks_below_and_slips_above_its_level() {
        // One mass m over a step h: G = h/m. A free velocity v_free needs f = −v_free m/h to
        // stop; it sticks when that is within ±W.
        let (m, h, w) = (2.0, 1e-3, 8.0);
        let g = [[h / m, 0.0], [0.0, 0.0]];
        let mut p = [Contact::SlipPositive, Contact::Stick];
        let f = solve_contacts(1, [0.003, 0.0], g, [w, 0.0], &mut p);
        assert_eq!(p[0], Contact::Stick);
        assert!((f[0] + 6.0).abs() < 1e-12, "{f:?}");
        let f = solve_contacts(1, [0.005, 0.0], g, [w, 0.0], &mut p);
        assert_eq!(p[0], Contact::SlipPositive);
        assert_eq!(f[0], -w);
        let f = solve_contacts(1, [-0.005, 0.0], g, [w, 0.0], &mut p);
        assert_eq!((p[0], f[0]), (Contact::SlipNegative, w));
    }

    #[test]
    fn coupled_contacts_find_the_consistent_pattern() {
        // Two coupled contacts: every returned pattern must satisfy the complementarity
        // conditions; checked on a grid of free velocities.
        let g = [[4e-4, 1e-4], [1e-4, 3e-4]];
        let w = [17.5, 17.5];
        let mut p = [Contact::Stick; 2];
        for a in -10..=10 {
            for b in -10..=10 {
                let vf = [a as f64 * 1e-3, b as f64 * 1e-3];
                let f = solve_contacts(2, vf, g, w, &mut p);
                for i in 0..2 {
                    let v = vf[i] + g[i][0] * f[0] + g[i][1] * f[1];
                    match p[i] {
                        Contact::Stick => {
                            assert!(v.abs() < 1e-15 && f[i].abs() <= w[i] * (1.0 + 1e-12))
                        }
                        Contact::SlipPositive => assert!(v >= -1e-15 && f[i] == -w[i]),
                        Contact::SlipNegative => assert!(v <= 1e-15 && f[i] == w[i]),
                    }
                }
            }
        }
    }
}
