//! The normalised generalized plant of the γ-tests: D12 = [0; I], D21 = [0 I], D22 = 0,
//! continuous time ([`crate::synth::hinf::scaling::normalise`] makes it).

use crate::linalg::Mat;
use crate::lti::StateSpace;
use crate::synth::hinf::error::SynthError;

/// A generalized plant with D12 = [0; I], D21 = [0 I], D22 = 0 (implicit), continuous time.
#[derive(Debug, Clone)]
pub struct NormalisedPlant {
    /// State matrix, n × n.
    pub a: Mat,
    /// Disturbance input matrix B̃1, n × m1.
    pub b1: Mat,
    /// Control input matrix B̃2, n × m2.
    pub b2: Mat,
    /// Error output matrix C̃1, p1 × n.
    pub c1: Mat,
    /// Measurement matrix C̃2, p2 × n.
    pub c2: Mat,
    /// D̃11, p1 × m1.
    pub d11: Mat,
    /// Control scaling Tu (m2 × m2): u = Tu ũ.
    pub tu: Mat,
    /// Measurement scaling Ty (p2 × p2): ỹ = Ty y.
    pub ty: Mat,
    /// σmin/σmax of D12.
    pub rcond_d12: f64,
    /// σmin/σmax of D21.
    pub rcond_d21: f64,
}

impl NormalisedPlant {
    /// Numbers of disturbances m1, controls m2, errors p1, measurements p2.
    pub fn dims(&self) -> (usize, usize, usize, usize) {
        (self.b1.ncols(), self.b2.ncols(), self.c1.nrows(), self.c2.nrows())
    }

    /// The controller of the plant (with D22 = 0) from the controller K̃ of the normalised
    /// plant: K = Tu K̃ Ty.
    pub fn denormalise_controller(&self, k: &StateSpace) -> Result<StateSpace, SynthError> {
        StateSpace::new(
            k.a.clone(),
            &k.b * &self.ty,
            &self.tu * &k.c,
            &self.tu * &k.d * &self.ty,
            k.time,
        )
        .map_err(|e| SynthError::Breakdown {
            step: "controller scaling".into(),
            reason: e.to_string(),
        })
    }
}
