//! Step 1 of [`crate::synth::hinf`]: a generalized plant made ready for γ-tests (continuous
//! time, normalised units, D22 removed, D12 and D21 normalised, the assumptions checked) and
//! the lower bound on γ that D11 sets.

use crate::linalg::Mat;
use crate::lti::discretize::d2c_tustin;
use crate::lti::GeneralizedPlant;
use crate::lti::TimeBase;
use crate::synth::hinf::assumptions::{
    detectable, p12_no_zeros_on_axis, p21_no_zeros_on_axis, stabilizable,
};
use crate::synth::hinf::error::{breakdown, error_in_plant_units, SynthError};
use crate::synth::hinf::normalised::NormalisedPlant;
use crate::synth::hinf::options::{check_options, HinfOptions};
use crate::synth::hinf::scaling::{normalise, normalise_units, UnitScaledPlant};

/// The D11 blocks of the normalised plant: rows (p1 − m2, m2), columns (m1 − p2, p2).
pub(super) struct D11Blocks {
    pub(super) d1111: Mat,
    pub(super) d1112: Mat,
    pub(super) d1121: Mat,
    pub(super) d1122: Mat,
}

pub(super) fn d11_blocks(np: &NormalisedPlant) -> D11Blocks {
    let (m1, m2, p1, p2) = np.dims();
    let (r, c) = (p1 - m2, m1 - p2);
    let d = &np.d11;
    D11Blocks {
        d1111: d.view((0, 0), (r, c)).into_owned(),
        d1112: d.view((0, c), (r, p2)).into_owned(),
        d1121: d.view((r, 0), (m2, c)).into_owned(),
        d1122: d.view((r, c), (m2, p2)).into_owned(),
    }
}

pub(super) fn sigma_max(m: &Mat) -> f64 {
    if m.is_empty() {
        0.0
    } else {
        m.singular_values().max()
    }
}

/// The lower bound on γ that D11 sets: max(σ̄[D1111 D1112], σ̄[D1111; D1121]) (ZDG §17.1).
pub(super) fn d11_bound(b: &D11Blocks) -> f64 {
    let top = {
        let mut m = Mat::zeros(b.d1111.nrows(), b.d1111.ncols() + b.d1112.ncols());
        m.columns_mut(0, b.d1111.ncols()).copy_from(&b.d1111);
        m.columns_mut(b.d1111.ncols(), b.d1112.ncols()).copy_from(&b.d1112);
        m
    };
    let left = {
        let mut m = Mat::zeros(b.d1111.nrows() + b.d1121.nrows(), b.d1111.ncols());
        m.rows_mut(0, b.d1111.nrows()).copy_from(&b.d1111);
        m.rows_mut(b.d1111.nrows(), b.d1121.nrows()).copy_from(&b.d1121);
        m
    };
    sigma_max(&top).max(sigma_max(&left))
}

/// A plant made ready for γ-tests: continuous, D22 removed, normalised, assumptions checked.
pub(super) struct Prepared {
    /// The normalised continuous plant of the γ-tests.
    pub(super) np: NormalisedPlant,
    /// Its D11 blocks.
    pub(super) blocks: D11Blocks,
    /// The D11 bound on γ ([`d11_bound`]).
    pub(super) bound: f64,
    /// The D22 removed by loop shifting (restored in the controller).
    pub(super) d22: Mat,
    /// Whether the plant went through the inverse Tustin map.
    pub(super) bilinear: bool,
    /// α of [`normalise_units`]: the γ-tests run on P(α s).
    pub(super) time_scale: f64,
}

/// Step 1 (module docs): the plant in continuous time and normalised units, D22 removed,
/// D12 and D21 normalised, the assumptions checked, and the D11 bound.
pub(super) fn prepare(
    plant: &GeneralizedPlant,
    opts: &HinfOptions,
) -> Result<Prepared, SynthError> {
    check_options(opts)?;
    let sys = &plant.sys;
    let (nmeas, ncon) = (plant.nmeas, plant.ncon);
    if nmeas == 0 || ncon == 0 || nmeas >= sys.noutputs() || ncon >= sys.ninputs() {
        return Err(SynthError::PartitionDoesNotFit {
            nmeas,
            ncon,
            outputs: sys.noutputs(),
            inputs: sys.ninputs(),
        });
    }
    let (cont, bilinear) = match sys.time {
        TimeBase::Continuous => (sys.clone(), false),
        TimeBase::Discrete { dt } => {
            let c = d2c_tustin(sys, None).map_err(|e| {
                breakdown(&format!("inverse Tustin map of the plant (dt = {dt} s)"), e)
            })?;
            (c, true)
        }
    };
    let (p1, m1) = (cont.noutputs() - nmeas, cont.ninputs() - ncon);
    let d22 = cont.d.view((p1, m1), (nmeas, ncon)).into_owned();
    // Every verdict on the plant in normalised units (time and states), so that none
    // depends on the time unit or the state coordinates the plant came in.
    let UnitScaledPlant { sys: scaled, time_scale } = normalise_units(&cont);
    let np = normalise(&scaled, nmeas, ncon, opts.rank_tol)?;
    let in_plant_units = |e: SynthError| error_in_plant_units(e, time_scale);
    // The zeros on the axis first: they assume nothing else, and an unseen integrator is
    // structurally a zero of P21 (or P12) on the axis before it is an undetectable mode.
    p12_no_zeros_on_axis(&np).map_err(in_plant_units)?;
    p21_no_zeros_on_axis(&np).map_err(in_plant_units)?;
    stabilizable(&scaled.a, &scaled.b.columns(m1, ncon).into_owned()).map_err(in_plant_units)?;
    detectable(&scaled.c.rows(p1, nmeas).into_owned(), &scaled.a).map_err(in_plant_units)?;
    let blocks = d11_blocks(&np);
    let bound = d11_bound(&blocks);
    Ok(Prepared { np, blocks, bound, d22, bilinear, time_scale })
}
