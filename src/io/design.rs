//! The `design` artifact (what `synthesize` writes, pipeline.md): the final γ bracket, the
//! γ-iteration log, the closed-loop check, the regularisation used and the controller.
//!
//! ```json
//! {"kind": "design", "schema_version": 1,
//!  "gamma": 0.9234, "gamma_lower": 0.9233, "gamma_tol_rel": 1e-4,
//!  "suboptimal_margin": 0.05, "gamma_delivered": 0.9696, "d11_bound": 0.6667,
//!  "closed_loop": {"norm": 0.95, "peak_rad_s": 0.0, "max_pole": -0.001, "tol_rel": 1e-3},
//!  "rcond_d12": 1.0, "rcond_d21": 1.0, "design_domain": "continuous",
//!  "regularisation": null,
//!  "iterations": [{"gamma": 1.0, "feasible": true, "rho_over_gamma_sq": 0.3,
//!                  "condition": "feasible"}, ...],
//!  "controller": {"kind": "statespace", ...},
//!  "provenance": {...}, "warnings": []}
//! ```
//! `gamma` is the feasible (upper) end of the final bisection bracket, `gamma_lower` its
//! infeasible end (`null` if none was found); the controller is the central controller at
//! `gamma_delivered = (1 + suboptimal_margin) · gamma`. The last log entry is that γ.

use crate::error::{Error, Result};
use crate::io::artifact::{read_artifact, Provenance};
use crate::io::statespace::StateSpaceWire;
use crate::lti::StateSpace;
use crate::synth::hinf::{GammaOutcome, HinfDesign, HinfOptions};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema versions of `design` this build reads.
pub const DESIGN_VERSIONS: &[u32] = &[1];

/// The closed-loop check of the delivered controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosedLoopWire {
    /// ‖Fl(P, K)‖∞ with the original plant.
    pub norm: f64,
    /// Frequency of the peak, rad/s; null when the supremum is approached as ω → ∞.
    pub peak_rad_s: Option<f64>,
    /// max Re λ (continuous) or max |λ| (discrete) of the closed-loop poles.
    pub max_pole: f64,
    /// The check was ‖Fl(P, K)‖∞ ≤ gamma_delivered · (1 + tol_rel).
    pub tol_rel: f64,
}

/// How a singular problem was made regular (the XY flow's fictitious reference-measurement
/// noise, pipeline.md / reference README).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegularisationWire {
    /// What was added, in words (e.g. "fictitious noise on the reference measurement").
    pub method: String,
    /// Its weight, where it is one number.
    #[serde(default)]
    pub weight: Option<f64>,
}

/// The two parts of a combined controller (iterations ≥ 2, pipeline.md):
/// `controller = previous ∘ [new; [0 1]]`, i.e. `u = K_prev [u_new; a_m]` with
/// `u_new = K_new [r; a_m]` (`Cpf = Cpf_prev Cpf_new`, `Cfb = Cfb_prev + Cpf_prev Cfb_new`).
/// `reduce --auto` reduces `new` against the design's generalized plant (whose control
/// input is `u_new`) and combines the result with `previous`, kept exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CombinationWire {
    /// The previous iteration's controller (inputs [r, a_m], output u), as read.
    pub previous: StateSpaceWire,
    /// The new controller alone (inputs [r, a_m], output u_new, the two-loop reference).
    pub new: StateSpaceWire,
}

impl CombinationWire {
    /// The previous and the new controller as systems, checked.
    pub fn to_statespaces(&self) -> Result<(StateSpace, StateSpace)> {
        let p = self
            .previous
            .to_statespace()
            .map_err(|e| Error::from(e.field(".combination.previous")))?;
        let n = self.new.to_statespace().map_err(|e| Error::from(e.field(".combination.new")))?;
        Ok((p, n))
    }
}

/// One γ tried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GammaStepWire {
    /// The γ.
    pub gamma: f64,
    /// Whether a controller exists for it.
    pub feasible: bool,
    /// ρ(X∞Y∞)/γ² when feasible.
    #[serde(default)]
    pub rho_over_gamma_sq: Option<f64>,
    /// "feasible", or the condition that failed, in words.
    pub condition: String,
}

/// The `design` artifact as it is in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignWire {
    /// Always `"design"`.
    pub kind: String,
    /// Schema version, 1.
    pub schema_version: u32,
    /// γ_opt: the feasible end of the final bracket.
    pub gamma: f64,
    /// The infeasible end of the final bracket, null if none was found.
    pub gamma_lower: Option<f64>,
    /// The bracket's relative tolerance.
    pub gamma_tol_rel: f64,
    /// The delivered controller's margin above γ_opt.
    pub suboptimal_margin: f64,
    /// (1 + suboptimal_margin)·gamma: where the controller was computed.
    pub gamma_delivered: f64,
    /// The lower bound on γ set by D11 alone.
    pub d11_bound: f64,
    /// The independent closed-loop check.
    pub closed_loop: ClosedLoopWire,
    /// σmin/σmax of D12.
    pub rcond_d12: f64,
    /// σmin/σmax of D21.
    pub rcond_d21: f64,
    /// `"continuous"`, or `"bilinear"` (a discrete plant designed through the inverse
    /// Tustin map, controller mapped back).
    pub design_domain: String,
    /// The regularisation used, null when none was needed.
    pub regularisation: Option<RegularisationWire>,
    /// The γ-iteration, in order; the last entry is `gamma_delivered`.
    pub iterations: Vec<GammaStepWire>,
    /// The controller `u = K y` (measurements in, controls out).
    pub controller: StateSpaceWire,
    /// The XY flow's design data (weights, We tuning, closed-loop transfers); absent for the
    /// generic `--generalized-plant` path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xy: Option<crate::io::weights::XyDesignWire>,
    /// The generalized plant the controller was designed for (continuous time, or the plant
    /// as given): `reduce --auto` closes reduced controllers with it. For a combined design
    /// (iteration ≥ 2) it is the plant of that iteration, whose control input is the
    /// two-loop reference: `combination.new` is the controller in its convention.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generalized_plant: Option<crate::io::statespace::GeneralizedPlantWire>,
    /// For a combined design (XY flow, `--previous`): the two parts of `controller`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub combination: Option<CombinationWire>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings of the stage.
    #[serde(default)]
    pub warnings: Vec<String>,
}

impl DesignWire {
    /// The wire form of a design.
    pub fn from_design(
        d: &HinfDesign,
        opts: &HinfOptions,
        regularisation: Option<RegularisationWire>,
        provenance: Option<Provenance>,
    ) -> Self {
        let iterations = d
            .iterations
            .iter()
            .map(|s| match &s.outcome {
                GammaOutcome::Feasible { rho_over_gamma_sq } => GammaStepWire {
                    gamma: s.gamma,
                    feasible: true,
                    rho_over_gamma_sq: Some(*rho_over_gamma_sq),
                    condition: "feasible".to_string(),
                },
                GammaOutcome::Infeasible(f) => GammaStepWire {
                    gamma: s.gamma,
                    feasible: false,
                    rho_over_gamma_sq: None,
                    condition: f.to_string(),
                },
            })
            .collect();
        DesignWire {
            kind: "design".to_string(),
            schema_version: 1,
            gamma: d.gamma,
            gamma_lower: d.gamma_lower,
            gamma_tol_rel: opts.gamma_tol_rel,
            suboptimal_margin: opts.suboptimal_margin,
            gamma_delivered: d.gamma_delivered,
            d11_bound: d.d11_bound,
            closed_loop: ClosedLoopWire {
                norm: d.closed_loop_norm,
                peak_rad_s: Some(d.closed_loop_peak_rad_s).filter(|w| w.is_finite()),
                max_pole: d.closed_loop_max_pole,
                tol_rel: opts.verify_tol_rel,
            },
            rcond_d12: d.rcond_d12_d21.0,
            rcond_d21: d.rcond_d12_d21.1,
            design_domain: if d.bilinear { "bilinear" } else { "continuous" }.to_string(),
            regularisation,
            iterations,
            controller: StateSpaceWire::from_statespace(&d.controller, None, Vec::new()),
            xy: None,
            generalized_plant: None,
            combination: None,
            provenance,
            warnings: d.warnings.clone(),
        }
    }

    /// The controller as a system, checked.
    pub fn controller_statespace(&self) -> Result<StateSpace> {
        self.controller.to_statespace().map_err(|e| Error::from(e.field(".controller")))
    }
}

/// Reads a `design` artifact; returns the wire value, its controller and the file's bytes.
pub fn read_design(path: &Path) -> Result<(DesignWire, StateSpace, Vec<u8>)> {
    let (wire, bytes): (DesignWire, _) = read_artifact(path, "design", DESIGN_VERSIONS)?;
    if wire.controller.kind != "statespace" {
        return Err(Error::from(
            crate::error::InputError::new(format!(
                "expected \"statespace\", found \"{}\"",
                wire.controller.kind
            ))
            .field(".controller.kind")
            .in_file(path),
        ));
    }
    let k = wire.controller_statespace().map_err(|e| e.in_file(path))?;
    Ok((wire, k, bytes))
}
