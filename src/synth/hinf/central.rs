//! Step 3 of [`crate::synth::hinf`]: the central controller at a feasible γ (ZDG §17.1,
//! general D11) for the normalised plant.

use crate::linalg::Mat;
use crate::lti::{StateSpace, TimeBase};
use crate::synth::hinf::error::{breakdown, SynthError};
use crate::synth::hinf::gamma::GammaSolution;
use crate::synth::hinf::normalised::NormalisedPlant;
use crate::synth::hinf::prepare::D11Blocks;

/// The central controller of step 3 (module docs) for the normalised plant.
pub(super) fn central_controller(
    np: &NormalisedPlant,
    blocks: &D11Blocks,
    gamma: f64,
    sol: &GammaSolution,
) -> Result<StateSpace, SynthError> {
    let (m1, m2, p1, p2) = np.dims();
    let n = np.a.nrows();
    let g2 = gamma * gamma;
    let f12 = sol.f.rows(m1 - p2, p2).into_owned();
    let f2 = sol.f.rows(m1, m2).into_owned();
    let l12 = sol.l.columns(p1 - m2, m2).into_owned();
    let l2 = sol.l.columns(p1, p2).into_owned();
    let d11_hat = if blocks.d1111.is_empty() {
        -&blocks.d1122
    } else {
        let r = blocks.d1111.nrows();
        let m = Mat::identity(r, r) * g2 - &blocks.d1111 * blocks.d1111.transpose();
        let mi = m.try_inverse().ok_or_else(|| breakdown("γ²I − D1111 D1111ᵀ", "singular"))?;
        -(&blocks.d1121 * blocks.d1111.transpose() * mi * &blocks.d1112) - &blocks.d1122
    };
    let zi = Mat::identity(n, n) - &sol.y * &sol.x / g2;
    let z = zi.try_inverse().ok_or_else(|| breakdown("Z = (I − γ⁻²Y∞X∞)⁻¹", "singular"))?;
    let mut b = Mat::zeros(n, m1 + m2);
    b.columns_mut(0, m1).copy_from(&np.b1);
    b.columns_mut(m1, m2).copy_from(&np.b2);
    let c2f = &np.c2 + &f12;
    let bk = &z * (-&l2 + (&np.b2 + &l12) * &d11_hat);
    let ck = &f2 - &d11_hat * &c2f;
    let ak = &np.a + &b * &sol.f - &bk * &c2f;
    StateSpace::new(ak, bk, ck, d11_hat, TimeBase::Continuous)
        .map_err(|e| breakdown(&format!("central controller at γ = {gamma:.6}"), e))
}
