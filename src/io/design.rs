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
use crate::io::statespace::{GeneralizedPlantWire, StateSpaceWire};
use crate::lti::StateSpace;
use crate::synth::hinf::{GammaOutcome, HinfDesign, HinfOptions};
use crate::synth::xy::{XyDesign, CONTROLLER_DT};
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
    pub xy: Option<XyDesignWire>,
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

/// One closed-loop transfer of `M` on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferWire {
    /// `"u/r"`, `"u/d"`, `"u/n"`, `"e/r"`, `"e/d"`, `"e/n"`.
    pub name: String,
    /// |M_ij(jω)| on the bound's grid.
    pub magnitude: Vec<f64>,
    /// Its bound 1/(|W_i| |V_j|).
    pub bound: Vec<f64>,
    /// max |M_ij| / bound over the grid.
    pub max_ratio: f64,
}

/// One step of the `We` tuning on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneStepWire {
    /// The scale tried.
    pub we_scale: f64,
    /// Whether γ = 1 was achievable.
    pub feasible: bool,
}

/// The `We` tuning on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeTuningWire {
    /// The largest feasible scale (used).
    pub we_scale: f64,
    /// The infeasible end of the final bracket (null: any scale was feasible).
    pub we_scale_upper: Option<f64>,
    /// The steps, in order.
    pub steps: Vec<TuneStepWire>,
}

/// The XY flow's part of a `design` artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct XyDesignWire {
    /// `"x"` or `"y"`, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<String>,
    /// Iteration of the thesis' loop (1, or the previous controller's + 1).
    pub iteration: u32,
    /// The scale c of `We` used.
    #[serde(rename = "We_scale")]
    pub we_scale: f64,
    /// The `--tune-we` search, when asked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub we_tuning: Option<WeTuningWire>,
    /// Order of the generalized plant of Fig. 5.4 (= of the full-order controller).
    pub plant_order: usize,
    /// Order of the delivered controller (after any combination).
    pub controller_order: usize,
    /// The delivered controller's sample time (s).
    pub controller_dt: f64,
    /// The previous controller's file when combined (`Cpf = Cpf_k·Cpf_new`,
    /// `Cfb = Cfb_k + Cpf_k·Cfb_new`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub previous: Option<String>,
    /// The iteration the previous controller was designed in (its own iteration, or the
    /// one it was kept from): where a kept controller comes from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub previous_designed_in: Option<u32>,
    /// The continuous nominal model designed for (inverse Tustin map of the bound's model).
    pub nominal_continuous: StateSpaceWire,
    /// Frequency grid of the transfers (the bound's, rad/s).
    pub omega_rad_s: Vec<f64>,
    /// The six closed-loop transfers of M against their bounds (new controller, nominal
    /// model, continuous time).
    pub transfers: Vec<TransferWire>,
}

/// What an XY design's wire form records beside the design itself: where it stands in the
/// thesis' loop and what it was designed for.
#[derive(Debug, Clone, Copy)]
pub struct XyDesignContext<'a> {
    /// `"x"` or `"y"`, when known.
    pub axis: Option<&'a str>,
    /// The iteration (1, or the previous controller's + 1).
    pub iteration: u32,
    /// The previous controller's file and system, when one was given.
    pub previous: Option<(&'a Path, &'a StateSpace)>,
    /// The iteration the previous controller was designed in.
    pub previous_designed_in: Option<u32>,
    /// The continuous nominal model designed for.
    pub nominal_continuous: &'a StateSpace,
    /// The grid of the transfers (the bound's, rad/s).
    pub omega_rad_s: &'a [f64],
}

impl DesignWire {
    /// The wire form of an XY design (`synthesize --bound --weights`): the H∞ design with
    /// its regularisation, the delivered controller `[Cpf, −Cfb]` (inputs `[r, a_m]`,
    /// output `u`), the generalized plant, the combination with the previous controller
    /// when there is one, and the `xy` part.
    pub fn from_xy_design(
        design: &XyDesign,
        opts: &HinfOptions,
        at: XyDesignContext<'_>,
        provenance: Option<Provenance>,
    ) -> Self {
        let regularisation = RegularisationWire {
            method: "fictitious noise on the reference measurement (D21 full row rank)".to_string(),
            weight: Some(design.weights.reference_noise),
        };
        let mut out = DesignWire::from_design(&design.hinf, opts, Some(regularisation), provenance);
        let named = |sys, output: &str| {
            let mut w = StateSpaceWire::from_statespace(sys, None, Vec::new());
            w.inputs = Some(vec!["r".to_string(), "a_m".to_string()]);
            w.outputs = Some(vec![output.to_string()]);
            w
        };
        out.controller = named(&design.controller, "u");
        out.generalized_plant =
            Some(GeneralizedPlantWire::from_plant(&design.plant, None, Vec::new()));
        if let (true, Some((_, k_prev))) = (design.combined, at.previous) {
            out.combination = Some(CombinationWire {
                previous: named(k_prev, "u"),
                new: named(&design.new_controller, "u_new"),
            });
        }
        let tuning = design.tuning.as_ref().map(WeTuningWire::from_tuning);
        out.xy = Some(XyDesignWire {
            axis: at.axis.map(str::to_string),
            iteration: at.iteration,
            we_scale: design.weights.we_scale,
            we_tuning: tuning,
            plant_order: design.plant_order,
            controller_order: design.controller.nstates(),
            controller_dt: CONTROLLER_DT,
            previous: at.previous.map(|(p, _)| p.display().to_string()),
            previous_designed_in: at.previous_designed_in,
            nominal_continuous: StateSpaceWire::from_statespace(
                at.nominal_continuous,
                None,
                Vec::new(),
            ),
            omega_rad_s: at.omega_rad_s.to_vec(),
            transfers: design
                .transfers
                .iter()
                .map(|t| TransferWire {
                    name: t.name.to_string(),
                    magnitude: t.magnitude.clone(),
                    bound: t.bound.clone(),
                    max_ratio: t.max_ratio,
                })
                .collect(),
        });
        out
    }
}

impl DesignWire {
    /// The wire form of a design with several measurements (`synth::channels::design_channels`):
    /// the H∞ design, the delivered controller `[Cpf, −Cfb_1 … −Cfb_p]` with its inputs named by
    /// the CSV columns it reads (`inputs`: `r_<axis>` and the channels' columns), the generalized
    /// plant, and the `xy` part with the continuous nominal model of every channel (no Fig. 5.6
    /// transfers: those are the camera-only loop's).
    pub fn from_channel_design(
        design: &crate::synth::channels::ChannelDesign,
        opts: &HinfOptions,
        axis: Option<&str>,
        inputs: Vec<String>,
        nominal_continuous: &StateSpace,
        omega_rad_s: &[f64],
        provenance: Option<Provenance>,
    ) -> Self {
        let regularisation = RegularisationWire {
            method: "fictitious noise on the reference measurement (D21 full row rank)".to_string(),
            weight: None,
        };
        let mut out = DesignWire::from_design(&design.hinf, opts, Some(regularisation), provenance);
        let mut k = StateSpaceWire::from_statespace(&design.controller, None, Vec::new());
        k.inputs = Some(inputs);
        k.outputs = Some(vec!["u".to_string()]);
        out.controller = k;
        out.generalized_plant =
            Some(GeneralizedPlantWire::from_plant(&design.plant, None, Vec::new()));
        let tuning = design.tuning.as_ref().map(WeTuningWire::from_tuning);
        out.xy = Some(XyDesignWire {
            axis: axis.map(str::to_string),
            iteration: 1,
            we_scale: design.we_scale,
            we_tuning: tuning,
            plant_order: design.plant.sys.nstates(),
            controller_order: design.controller.nstates(),
            controller_dt: CONTROLLER_DT,
            previous: None,
            previous_designed_in: None,
            nominal_continuous: StateSpaceWire::from_statespace(
                nominal_continuous,
                None,
                Vec::new(),
            ),
            omega_rad_s: omega_rad_s.to_vec(),
            transfers: Vec::new(),
        });
        out
    }
}

impl WeTuningWire {
    /// The wire form of a `We` tuning.
    fn from_tuning(t: &crate::synth::xy::WeTuning) -> Self {
        WeTuningWire {
            we_scale: t.we_scale,
            we_scale_upper: t.we_scale_upper.is_finite().then_some(t.we_scale_upper),
            steps: t
                .steps
                .iter()
                .map(|s| TuneStepWire { we_scale: s.we_scale, feasible: s.feasible })
                .collect(),
        }
    }
}
