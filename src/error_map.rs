//! The one map from the stages' typed errors to the crate's [`Error`], and so to the exit
//! codes (pipeline.md): bad input 2 ([`Error::Input`]), numerical breakdown 3
//! ([`Error::Numerical`]), negative verdict 1 ([`Error::Verdict`]).
//!
//! A kernel returns its own typed error, carrying the numbers that matter, and never decides
//! an exit code: which kind of failure each variant is, is decided here, in one place. The
//! map stands above every stage (it names their errors) and below none: no stage imports
//! it, `?` finds the conversions by their types.

use crate::control::SecondLoopError;
use crate::error::{Error, InputError};
use crate::ident::bound::BoundError;
use crate::ident::error::IdentError;
use crate::ident::friction::FrictionError;
use crate::linalg::lstsq::LstsqError;
use crate::linalg::lyapunov::LyapunovError;
use crate::linalg::riccati::solution::RiccatiError;
use crate::linalg::schur::SchurError;
use crate::linalg::sylvester::SylvesterError;
use crate::lti::connect::ConnectError;
use crate::lti::discretize::DiscretizeError;
use crate::lti::gram::GramError;
use crate::lti::minreal::MinrealError;
use crate::lti::norms::NormError;
use crate::lti::poles::EigenError;
use crate::lti::poles::ZerosError;
use crate::lti::statespace::LtiError;
use crate::lti::tf::TfError;
use crate::reduce::auto::ClosedLoopError;
use crate::reduce::error::ReduceError;
use crate::reduce::weighted::WeightedError;
use crate::sim::integrator::IntegratorError;
use crate::sim::linearize::LinearizeError;
use crate::sim::spec::ExperimentError;
use crate::sim::spec::SimError;
use crate::synth::hinf::error::SynthError;
use crate::synth::tfparse::TfParseError;
use crate::synth::weights::WeightError;
use crate::synth::xy::XyError;

// crate::control: a controller that does not fit the first loop is bad input, named by the
// controller artifact's field (`io::controller` knows the wire's field names).
impl From<SecondLoopError> for Error {
    fn from(e: SecondLoopError) -> Self {
        Error::Input(InputError::new(e.to_string()).field(e.field()))
    }
}

// crate::ident::bound
impl From<BoundError> for Error {
    fn from(e: BoundError) -> Self {
        let (file, field) = match &e {
            BoundError::SampleTime { model, .. } => (Some(model.clone()), ".dt"),
            BoundError::Axis { model, .. } => (Some(model.clone()), ".axis"),
            BoundError::Grid { model, .. } => (Some(model.clone()), ".grid.omega_rad_s"),
            // A single-output model has no `outputs`: its column is `.output`.
            BoundError::Outputs { model, found, .. } => {
                (Some(model.clone()), if found.len() == 1 { ".output" } else { ".outputs.columns" })
            }
            BoundError::Channel { model, .. } => (Some(model.clone()), ".outputs.further"),
            _ => (None, ""),
        };
        let mut ie = InputError::new(e.to_string());
        if let Some(f) = file {
            ie = ie.in_file(f).field(field);
        }
        Error::Input(ie)
    }
}

// crate::ident::error
impl From<IdentError> for Error {
    fn from(e: IdentError) -> Self {
        match &e {
            IdentError::Lstsq(_) | IdentError::Eigen(_) => Error::numerical(e),
            IdentError::ConstantSignal { column, .. }
            | IdentError::NotExciting { column, .. }
            | IdentError::InputNotExciting { column, .. } => {
                let mut ie = InputError::new(e.to_string());
                if !column.is_empty() {
                    ie = ie.field(format!("column {column}"));
                }
                Error::Input(ie)
            }
            IdentError::BadOrder { what, .. } => {
                Error::Input(InputError::new(e.to_string()).field(what.to_string()))
            }
            IdentError::SampleTime { .. } => {
                Error::Input(InputError::new(e.to_string()).field("column t"))
            }
            IdentError::BadGrid { nyquist, .. } => Error::Input(
                InputError::new(e.to_string()).field("omega_min").hint(format!(
                    "the sample time after decimation is {:.4e} s: if column t is not in seconds (milliseconds would make it 1000 times too long), convert it; else lower the lowest grid frequency or the decimation",
                    std::f64::consts::PI / nyquist
                )),
            ),
            _ => Error::Input(InputError::new(e.to_string())),
        }
    }
}

// crate::ident::friction
impl From<FrictionError> for Error {
    fn from(e: FrictionError) -> Self {
        crate::Error::Input(crate::InputError::new(e.to_string()))
    }
}

// crate::linalg::lstsq
impl From<LstsqError> for Error {
    fn from(e: LstsqError) -> Self {
        Error::numerical(e)
    }
}

// crate::linalg::lyapunov
impl From<LyapunovError> for Error {
    fn from(e: LyapunovError) -> Self {
        Error::numerical(e)
    }
}

// crate::linalg::riccati::solution
impl From<RiccatiError> for Error {
    fn from(e: RiccatiError) -> Self {
        match e {
            RiccatiError::DimensionMismatch { .. }
            | RiccatiError::NonFinite { .. }
            | RiccatiError::NotSymmetric { .. }
            | RiccatiError::NotHamiltonian { .. }
            | RiccatiError::SingularR { .. } => crate::Error::input(e.to_string()),
            _ => Error::numerical(e),
        }
    }
}

// crate::linalg::schur
impl From<SchurError> for Error {
    fn from(e: SchurError) -> Self {
        match e {
            SchurError::NotSquare(..) | SchurError::NonFinite { .. } => {
                crate::Error::input(e.to_string())
            }
            _ => Error::numerical(e),
        }
    }
}

// crate::linalg::sylvester
impl From<SylvesterError> for Error {
    fn from(e: SylvesterError) -> Self {
        Error::numerical(e)
    }
}

// crate::lti::connect
impl From<ConnectError> for Error {
    fn from(e: ConnectError) -> Self {
        match e {
            ConnectError::Lti(e) => e.into(),
            ConnectError::BadSign(_) => Error::input(e.to_string()),
            ConnectError::IllPosedLoop { .. } => Error::numerical(e),
        }
    }
}

// crate::lti::discretize
impl From<DiscretizeError> for Error {
    fn from(e: DiscretizeError) -> Self {
        match &e {
            DiscretizeError::Singular { .. } | DiscretizeError::Overflow { .. } => {
                Error::numerical(e)
            }
            DiscretizeError::NotContinuous(_) | DiscretizeError::NotDiscrete => {
                Error::Input(InputError::new(e.to_string()).field(".dt"))
            }
            _ => Error::input(e.to_string()),
        }
    }
}

// crate::lti::gram
impl From<GramError> for Error {
    fn from(e: GramError) -> Self {
        Error::numerical(e)
    }
}

// crate::lti::minreal
impl From<MinrealError> for Error {
    fn from(e: MinrealError) -> Self {
        match e {
            MinrealError::BadTolerance(_) => Error::input(e.to_string()),
            MinrealError::SvdNoConvergence { .. } => Error::numerical(e),
        }
    }
}

// crate::lti::norms
impl From<NormError> for Error {
    fn from(e: NormError) -> Self {
        Error::numerical(e)
    }
}

// crate::lti::poles
impl From<EigenError> for Error {
    fn from(e: EigenError) -> Self {
        Error::numerical(e)
    }
}

// crate::lti::poles
impl From<ZerosError> for Error {
    fn from(e: ZerosError) -> Self {
        match e {
            ZerosError::NotSquare { .. } => Error::input(e.to_string()),
            _ => Error::numerical(e),
        }
    }
}

// crate::lti::statespace
impl From<LtiError> for Error {
    fn from(e: LtiError) -> Self {
        let field = match &e {
            LtiError::NotFinite { what, row, col, .. } => Some(format!(".{what}[{row}][{col}]")),
            LtiError::BadSampleTime(_) => Some(".dt".to_string()),
            _ => None,
        };
        let mut ie = InputError::new(e.to_string());
        ie.field = field;
        Error::Input(ie)
    }
}

// crate::lti::tf
impl From<TfError> for Error {
    fn from(e: TfError) -> Self {
        match e {
            TfError::Lti(e) => e.into(),
            TfError::Eigen(e) => e.into(),
            other => Error::input(other.to_string()),
        }
    }
}

// crate::reduce::error
impl From<ReduceError> for Error {
    fn from(e: ReduceError) -> Self {
        match e {
            ReduceError::OrderZero
            | ReduceError::OrderTooLarge { .. }
            | ReduceError::OrderBelowUnstable { .. } => {
                Error::Input(InputError::new(e.to_string()).field("order"))
            }
            other => Error::numerical(other),
        }
    }
}

// crate::reduce::weighted
impl From<WeightedError> for Error {
    fn from(e: WeightedError) -> Self {
        match e {
            WeightedError::Reduce(r) => r.into(),
            other => Error::numerical(other),
        }
    }
}

// crate::sim::integrator
impl From<IntegratorError> for Error {
    fn from(e: IntegratorError) -> Self {
        Error::numerical(e)
    }
}

// crate::sim::linearize
impl From<LinearizeError> for Error {
    fn from(e: LinearizeError) -> Self {
        crate::Error::Input(crate::InputError::new(e.to_string()))
    }
}

// crate::sim::spec
impl From<ExperimentError> for Error {
    fn from(e: ExperimentError) -> Self {
        crate::Error::Input(crate::InputError::new(e.to_string()).field(e.field()))
    }
}

// crate::sim::spec
impl From<SimError> for Error {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Experiment(e) => e.into(),
            SimError::Integrator(e) => e.into(),
            SimError::Diverged { .. } => Error::numerical(e),
            SimError::TooManySubsteps { .. } | SimError::UnmeasuredInput { .. } => {
                crate::Error::input(e.to_string())
            }
        }
    }
}

// crate::synth::hinf::error
impl From<SynthError> for Error {
    fn from(e: SynthError) -> Self {
        let msg = e.to_string();
        match &e {
            SynthError::InvalidOptions { .. } | SynthError::PartitionDoesNotFit { .. } => {
                Error::Input(InputError::new(msg))
            }
            SynthError::D12NotFullColumnRank { .. } => Error::Input(InputError::new(msg).hint(
                "penalise every control in the errors (a weight Wu with a nonzero feed-through)",
            )),
            SynthError::D21NotFullRowRank { .. } => Error::Input(InputError::new(msg).hint(
                "add a small measurement-noise weight on every measurement (a regularisation)",
            )),
            SynthError::NotStabilizable { .. } | SynthError::NotDetectable { .. } => {
                Error::Input(InputError::new(msg).hint(
                    "weights with poles on the imaginary axis or in the right half plane must be \
                     moved slightly into the left half plane (e.g. an integrator 1/s → 1/(s + ε))",
                ))
            }
            SynthError::P12ZeroOnAxis { uncontrolled_mode: true, .. } => {
                Error::Input(InputError::new(msg).hint(
                    "a pole on the imaginary axis that the controls cannot move, typically in a weight on a disturbance or reference (e.g. Vd = 1/s): move it slightly into the left half plane (1/s → 1/(s + ε))",
                ))
            }
            SynthError::P12ZeroOnAxis { .. } => Error::Input(InputError::new(msg).hint(
                "a zero on the imaginary axis from the controls to the errors, typically of the control weight Wu or of the plant: move it slightly into the left half plane",
            )),
            SynthError::P21ZeroOnAxis { unmeasured_mode: true, .. } => {
                Error::Input(InputError::new(msg).hint(
                    "a pole on the imaginary axis that the measurements do not see, typically in a performance (error) weight (e.g. We = 1/s): move it slightly into the left half plane (1/s → 1/(s + ε))",
                ))
            }
            SynthError::P21ZeroOnAxis { .. } => Error::Input(InputError::new(msg).hint(
                "a zero on the imaginary axis from the disturbances to the measurements, typically of a noise or disturbance weight or of the plant: move it slightly into the left half plane",
            )),
            SynthError::Infeasible { .. } => Error::verdict(e.clone()),
            SynthError::IllPosedLoopShift { .. }
            | SynthError::Breakdown { .. }
            | SynthError::VerificationFailed { .. } => Error::numerical(e.clone()),
        }
    }
}

// crate::synth::tfparse
impl From<TfParseError> for Error {
    fn from(e: TfParseError) -> Self {
        Error::Input(InputError::new(e.to_string()))
    }
}

// crate::synth::weights
impl From<WeightError> for Error {
    fn from(e: WeightError) -> Self {
        let field = match &e {
            WeightError::Parse { name, .. }
            | WeightError::Improper { name, .. }
            | WeightError::Unstable { name, .. }
            | WeightError::NonMinimumPhase { name, .. }
            | WeightError::Zero { name }
            | WeightError::Roots { name, .. } => Some(format!(".{name}")),
            WeightError::NoNominalResponse { what } => Some(format!(".{what}")),
            WeightError::LatencyUnbounded { .. } => Some(".latency_uncertainty_samples".into()),
            _ => None,
        };
        let mut ie = InputError::new(e.to_string());
        ie.field = field;
        Error::Input(ie)
    }
}

// crate::synth::xy
impl From<XyError> for Error {
    fn from(e: XyError) -> Self {
        match e {
            XyError::Synth(s) => Error::from(s),
            XyError::Bilinear { .. } | XyError::Connect(_) => Error::numerical(e),
            XyError::TuneNoFeasible { .. } => Error::verdict(e),
            XyError::PreviousSampleTime { .. } => {
                Error::Input(InputError::new(e.to_string()).field(".dt"))
            }
            XyError::NotSiso { .. } | XyError::NominalNotDiscrete => {
                Error::Input(InputError::new(e.to_string()).field(".nominal"))
            }
            XyError::Plant(crate::synth::fig54::Fig54Error::Channels { .. }) => {
                Error::Input(InputError::new(e.to_string()).field(".nominal_channels"))
            }
            XyError::Plant(crate::synth::fig54::Fig54Error::Connect(_)) => Error::numerical(e),
            XyError::PreviousShape { .. } => Error::Input(InputError::new(e.to_string())),
        }
    }
}

// crate::reduce::auto
impl From<ClosedLoopError> for Error {
    fn from(e: ClosedLoopError) -> Self {
        Error::numerical(e)
    }
}
