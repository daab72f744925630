//! The `friction` artifact (what `xytable friction` writes): the estimated Coulomb friction
//! of one axis with its standard deviations, and the first-loop compensation law chosen
//! from it; and applying that law to a plant's first loop (`simulate`/`evaluate
//! --compensation`).
//!
//! ```json
//! {"kind": "friction", "schema_version": 1, "axis": "x",
//!  "coulomb_n": 34.9, "coulomb_n_sigma": 0.02, "ripple": 0.199, "ripple_sigma": 0.002,
//!  "ripple_period_m": 0.1499, "ripple_period_m_sigma": 1e-4, "ripple_phase_rad": 0.0, …,
//!  "viscous_n_s_per_m": 0.4, "viscous_n_s_per_m_sigma": 0.06, "mass_kg": 39.3, …,
//!  "compensation": {"fraction": 0.9, "level_n": 31.4, "ripple": 0.199, "period_m": 0.1499,
//!                   "phase_rad": 0.0}, …}
//! ```

use crate::error::{Error, InputError, Result};
use crate::ident::friction::FrictionEstimate;
use crate::io::artifact::{read_artifact, Provenance};
use crate::sim::plant::{FrictionCompensation, Plant};
use crate::sim::Axis;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Schema versions this build reads.
pub const FRICTION_VERSIONS: &[u32] = &[1];

/// The first-loop compensation law `fraction · W̄ (1 + ρ sin(2π p/P + φ)) sat(v_m/v_r)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompensationWire {
    /// The share of the estimated level compensated.
    pub fraction: f64,
    /// `fraction · W̄` (N).
    pub level_n: f64,
    /// The ripple compensated (0 when the estimate did not determine it).
    pub ripple: f64,
    /// Its period (m).
    pub period_m: f64,
    /// Its phase at p = 0 (rad).
    pub phase_rad: f64,
    /// Velocity below which the compensation ramps linearly to 0 (m/s); 0: `sign(v_m)`.
    pub ramp_m_per_s: f64,
}

/// How the estimate was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionMethodWire {
    /// What was fitted.
    pub description: String,
    /// Length of the smoothing kernel (s).
    pub window_s: f64,
    /// Moving threshold (m/s).
    pub v_min_m_per_s: f64,
    /// Shortest period scanned (m).
    pub period_min_m: f64,
    /// Whether the quasi-static flexibility columns were fitted.
    pub flexibility: bool,
}

/// One record the estimate used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionRecordWire {
    /// The CSV file.
    pub file: String,
    /// Its samples.
    pub samples: usize,
}

/// The `friction` artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct FrictionWire {
    pub kind: String,
    pub schema_version: u32,
    /// `x` or `y`.
    pub axis: String,
    /// Total Coulomb level of the axis W̄ (N).
    pub coulomb_n: f64,
    pub coulomb_n_sigma: f64,
    /// Relative amplitude of the position ripple ρ.
    pub ripple: f64,
    pub ripple_sigma: f64,
    /// Period of the ripple along the travel (m).
    pub ripple_period_m: f64,
    pub ripple_period_m_sigma: f64,
    /// Phase of the ripple at position 0 (rad).
    pub ripple_phase_rad: f64,
    pub ripple_phase_rad_sigma: f64,
    /// Viscous friction (N s/m).
    pub viscous_n_s_per_m: f64,
    pub viscous_n_s_per_m_sigma: f64,
    /// The moving mass of the rigid-body balance (kg).
    pub mass_kg: f64,
    pub mass_kg_sigma: f64,
    /// A constant force (N).
    pub offset_n: f64,
    pub offset_n_sigma: f64,
    /// The camera latency used (samples).
    pub latency_samples: usize,
    /// Whether it was estimated (else given).
    pub latency_estimated: bool,
    /// RMS of the residual of the smoothed balance (N).
    pub residual_rms_n: f64,
    /// RMS of the smoothed force over the rows (N).
    pub force_rms_n: f64,
    /// Kernel centres used.
    pub rows: usize,
    /// Samples of all records.
    pub samples: usize,
    /// Position span covered (m).
    pub span_m: f64,
    /// The estimate's method.
    pub method: FrictionMethodWire,
    /// The first-loop compensation chosen from it.
    pub compensation: CompensationWire,
    /// The records.
    pub records: Vec<FrictionRecordWire>,
    /// Where it came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

impl FrictionWire {
    /// The artifact of an estimate.
    #[allow(clippy::too_many_arguments)]
    pub fn from_estimate(
        axis: Axis,
        e: &FrictionEstimate,
        method: FrictionMethodWire,
        compensation: CompensationWire,
        records: Vec<FrictionRecordWire>,
        provenance: Option<Provenance>,
        warnings: Vec<String>,
    ) -> Self {
        FrictionWire {
            kind: "friction".into(),
            schema_version: 1,
            axis: axis.label().into(),
            coulomb_n: e.coulomb_n.value,
            coulomb_n_sigma: e.coulomb_n.sigma,
            ripple: e.ripple.value,
            ripple_sigma: e.ripple.sigma,
            ripple_period_m: e.ripple_period_m.value,
            ripple_period_m_sigma: e.ripple_period_m.sigma,
            ripple_phase_rad: e.ripple_phase_rad.value,
            ripple_phase_rad_sigma: e.ripple_phase_rad.sigma,
            viscous_n_s_per_m: e.viscous_n_s_per_m.value,
            viscous_n_s_per_m_sigma: e.viscous_n_s_per_m.sigma,
            mass_kg: e.mass_kg.value,
            mass_kg_sigma: e.mass_kg.sigma,
            offset_n: e.offset_n.value,
            offset_n_sigma: e.offset_n.sigma,
            latency_samples: e.latency_samples,
            latency_estimated: e.latency_estimated,
            residual_rms_n: e.residual_rms_n,
            force_rms_n: e.force_rms_n,
            rows: e.rows,
            samples: e.samples,
            span_m: e.span_m,
            method,
            compensation,
            records,
            provenance,
            warnings,
        }
    }

    /// The axis and the compensation law, checked.
    pub fn compensation_law(
        &self,
    ) -> std::result::Result<(Axis, FrictionCompensation), InputError> {
        let axis = Axis::from_label(&self.axis).ok_or_else(|| {
            InputError::new(format!("expected \"x\" or \"y\", found \"{}\"", self.axis))
                .field(".axis")
        })?;
        let c = &self.compensation;
        let finite_nonneg = |v: f64, field: &str| -> std::result::Result<f64, InputError> {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(InputError::new(format!("expected a finite value ≥ 0, found {v}"))
                    .field(format!(".compensation.{field}")))
            }
        };
        let level_n = finite_nonneg(c.level_n, "level_n")?;
        let ripple = finite_nonneg(c.ripple, "ripple")?;
        if ripple >= 1.0 {
            return Err(InputError::new(format!(
                "expected a ripple below 1 (a friction that stays positive), found {ripple}"
            ))
            .field(".compensation.ripple"));
        }
        if !(c.period_m.is_finite() && c.period_m > 0.0) {
            return Err(InputError::new(format!(
                "expected a positive period in m, found {}",
                c.period_m
            ))
            .field(".compensation.period_m"));
        }
        let ramp_m_per_s = finite_nonneg(c.ramp_m_per_s, "ramp_m_per_s")?;
        if !c.phase_rad.is_finite() {
            return Err(InputError::new(format!("expected a finite phase, found {}", c.phase_rad))
                .field(".compensation.phase_rad"));
        }
        Ok((
            axis,
            FrictionCompensation {
                level_n,
                ripple,
                period_m: c.period_m,
                phase_rad: c.phase_rad,
                ramp_m_per_s,
            },
        ))
    }
}

/// Reads a `friction` artifact; returns it and the file's bytes.
pub fn read_friction(path: &Path) -> Result<(FrictionWire, Vec<u8>)> {
    read_artifact(path, "friction", FRICTION_VERSIONS)
}

/// Replaces the first loop's compensation of each axis named by the `friction` artifacts
/// `files` with their law (at most one per axis), recording them in `provenance`.
pub fn apply_compensation(
    plant: &mut Plant,
    files: &[PathBuf],
    provenance: &mut Provenance,
) -> Result<()> {
    let mut seen: Vec<(Axis, &PathBuf)> = Vec::new();
    for p in files {
        let (wire, bytes) = read_friction(p)?;
        let (axis, law) = wire.compensation_law().map_err(|e| Error::from(e.in_file(p)))?;
        if let Some((_, first)) = seen.iter().find(|(a, _)| *a == axis) {
            return Err(InputError::new(format!(
                "a second compensation for axis {}: {} already gives it",
                axis.label(),
                first.display()
            ))
            .in_file(p)
            .field(".axis")
            .into());
        }
        seen.push((axis, p));
        provenance.add_input(p, &bytes);
        match axis {
            Axis::X => plant.first_loop.x.compensation = law,
            Axis::Y => plant.first_loop.y.compensation = law,
        }
    }
    Ok(())
}
