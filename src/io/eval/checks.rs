//! The `eval` artifact's checks on the wire: the linearised check at each spring and fixed y,
//! the controllers closed with identified models, each axis' certificate, and the pole
//! figures, damping and loop margins they report. Mirrors of `eval::checks`, `eval::linear`
//! and `eval::margins`, written field for field in the domain types' order; a figure that is
//! not finite (an infinite frequency, an unset minimum) is written as `null`, as is an absent
//! one.

use crate::eval::checks::{Certificate, LinearCheck, RobustCheck};
use crate::eval::linear::PoleFigure;
use crate::eval::margins::{Damping, LoopMargins};
use serde::Serialize;

/// The linearised check at one spring and fixed y, on the wire (`eval::checks::LinearCheck`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearCheckWire {
    /// `x` or `y`.
    pub axis: String,
    /// Torsion stiffness (N/m); 0 for y, which does not depend on it.
    pub k_n_per_m: f64,
    /// Fixed y (m).
    pub y_m: f64,
    /// The first loop alone.
    pub first_loop: PoleFigureWire,
    /// With the axis' controller, if one was given.
    pub two_loop: Option<PoleFigureWire>,
    /// The first loop's least damped pole.
    pub first_loop_damping: DampingWire,
    /// The two-loop system's least damped pole.
    pub two_loop_damping: Option<DampingWire>,
    /// The second loop's margins (loop broken at the measurement, L = Cfb G).
    pub margins: Option<LoopMarginsWire>,
    /// `min_ω 1/(|T_u| |G − G_nom|)`: how far this plant's difference from the bound's nominal
    /// model is inside what the controller tolerates (above 1: stable with that factor to
    /// spare), when the axis' bound was given.
    pub robust_margin: Option<f64>,
}

impl From<&LinearCheck> for LinearCheckWire {
    fn from(l: &LinearCheck) -> Self {
        LinearCheckWire {
            axis: l.axis.clone(),
            k_n_per_m: l.k_n_per_m,
            y_m: l.y_m,
            first_loop: (&l.first_loop).into(),
            two_loop: l.two_loop.as_ref().map(Into::into),
            first_loop_damping: (&l.first_loop_damping).into(),
            two_loop_damping: l.two_loop_damping.as_ref().map(Into::into),
            margins: l.margins.as_ref().map(Into::into),
            robust_margin: l.robust_margin,
        }
    }
}

/// The certificate of one axis' controller, on the wire (`eval::checks::Certificate`): its
/// margins against the requirements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CertificateWire {
    /// `x` or `y`.
    pub axis: String,
    /// The least damping ratio of the two-loop poles over the linearised points.
    pub min_damping: f64,
    /// Where: the point and frequency.
    pub min_damping_at: String,
    /// The damping required at a point: `min(required_damping, first loop's own)`.
    pub required_damping: f64,
    /// The smallest delay margin over the points (samples).
    pub min_delay_margin_samples: Option<f64>,
    /// Where.
    pub min_delay_margin_at: String,
    /// The delay margin required (samples).
    pub required_delay_margin_samples: f64,
    /// `min_ω 1/(|T_u| ΔG)` with the bound's nominal model and cover (null: no bound given).
    pub robust_margin: Option<f64>,
    /// Where (rad/s).
    pub robust_margin_rad_s: Option<f64>,
    /// The points that fail a requirement, with the reason.
    pub failures: Vec<String>,
}

impl From<&Certificate> for CertificateWire {
    fn from(c: &Certificate) -> Self {
        CertificateWire {
            axis: c.axis.clone(),
            min_damping: c.min_damping,
            min_damping_at: c.min_damping_at.clone(),
            required_damping: c.required_damping,
            min_delay_margin_samples: c.min_delay_margin_samples,
            min_delay_margin_at: c.min_delay_margin_at.clone(),
            required_delay_margin_samples: c.required_delay_margin_samples,
            robust_margin: c.robust_margin,
            robust_margin_rad_s: c.robust_margin_rad_s,
            failures: c.failures.clone(),
        }
    }
}

/// The controller closed with one identified model, on the wire
/// (`eval::checks::RobustCheck`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustCheckWire {
    /// The model file.
    pub model: String,
    /// Its axis.
    pub axis: String,
    /// The closed loop's pole figure.
    pub closed_loop: PoleFigureWire,
    /// The model's own least damped pole (the identified first loop).
    pub model_damping: DampingWire,
    /// The closed loop's least damped pole.
    pub closed_loop_damping: DampingWire,
    /// The second loop's margins with this model (same sample time only).
    pub margins: Option<LoopMarginsWire>,
}

impl From<&RobustCheck> for RobustCheckWire {
    fn from(r: &RobustCheck) -> Self {
        RobustCheckWire {
            model: r.model.clone(),
            axis: r.axis.clone(),
            closed_loop: (&r.closed_loop).into(),
            model_damping: (&r.model_damping).into(),
            closed_loop_damping: (&r.closed_loop_damping).into(),
            margins: r.margins.as_ref().map(Into::into),
        }
    }
}

/// The stability figure of a system on the wire (`eval::linear::PoleFigure`): max |pole|
/// (discrete) or max Re(pole) (continuous).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoleFigureWire {
    /// `"discrete"` (figure is the pole radius, stable below 1) or `"continuous"` (figure is
    /// the largest real part, stable below 0).
    pub time: String,
    /// The figure.
    pub figure: f64,
    /// Whether the system is stable.
    pub stable: bool,
    /// The frequency of the pole that sets the figure (rad/s): `|arg z| / T` (discrete) or
    /// `|Im s|` (continuous); 0 for a real pole. Where an unstable loop oscillates.
    pub frequency_rad_s: f64,
}

impl From<&PoleFigure> for PoleFigureWire {
    fn from(p: &PoleFigure) -> Self {
        PoleFigureWire {
            time: p.time.to_string(),
            figure: p.figure,
            stable: p.stable,
            frequency_rad_s: p.frequency_rad_s,
        }
    }
}

/// The least damped pole of a system on the wire (`eval::margins::Damping`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DampingWire {
    /// Its damping ratio ζ (1 for a real stable pole, ≤ 0 for an unstable one).
    pub zeta: f64,
    /// Its frequency |s| (rad/s).
    pub frequency_rad_s: f64,
}

impl From<&Damping> for DampingWire {
    fn from(d: &Damping) -> Self {
        DampingWire { zeta: d.zeta, frequency_rad_s: d.frequency_rad_s }
    }
}

/// The margins of the loop gain L on the wire (`eval::margins::LoopMargins`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopMarginsWire {
    /// The smallest gain margin `1/|L|` over the phase crossovers where it exceeds 1 (null:
    /// no phase crossover with |L| < 1).
    pub gain_margin: Option<f64>,
    /// Where (rad/s).
    pub gain_margin_rad_s: Option<f64>,
    /// The lower gain margin: the largest `1/|L|` below 1 over the phase crossovers (a
    /// conditionally stable loop, which a gain *reduction* by that factor — a saturating
    /// actuator's describing function — takes to −1; null: no phase crossover with
    /// |L| > 1).
    pub gain_margin_lower: Option<f64>,
    /// Where (rad/s).
    pub gain_margin_lower_rad_s: Option<f64>,
    /// The smallest phase margin over the gain crossovers (degrees; null: |L| never 1).
    pub phase_margin_deg: Option<f64>,
    /// Where (rad/s).
    pub phase_margin_rad_s: Option<f64>,
    /// The delay margin `min lag_i/ω_i` over the gain crossovers, `lag_i = (π + arg L) mod 2π`
    /// the phase an extra delay may take away there before L passes −1 (s; null without
    /// gain crossover).
    pub delay_margin_s: Option<f64>,
    /// The delay margin in samples of the loop's sample time (null: continuous or no
    /// crossover).
    pub delay_margin_samples: Option<f64>,
    /// The gain crossover frequencies (rad/s).
    pub crossovers_rad_s: Vec<f64>,
}

impl From<&LoopMargins> for LoopMarginsWire {
    fn from(m: &LoopMargins) -> Self {
        LoopMarginsWire {
            gain_margin: m.gain_margin,
            gain_margin_rad_s: m.gain_margin_rad_s,
            gain_margin_lower: m.gain_margin_lower,
            gain_margin_lower_rad_s: m.gain_margin_lower_rad_s,
            phase_margin_deg: m.phase_margin_deg,
            phase_margin_rad_s: m.phase_margin_rad_s,
            delay_margin_s: m.delay_margin_s,
            delay_margin_samples: m.delay_margin_samples,
            crossovers_rad_s: m.crossovers_rad_s.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json<T: Serialize>(v: &T) -> String {
        serde_json::to_string(v).unwrap()
    }

    /// A linearised check without a controller: the absent figures are `null` (not left out),
    /// an infinite frequency is `null`, the fields in the domain type's order.
    #[test]
    fn a_linear_check_keeps_its_fields_order_and_nulls() {
        let l = LinearCheck {
            axis: "y".into(),
            k_n_per_m: 0.0,
            y_m: 0.0,
            first_loop: PoleFigure {
                time: "discrete",
                figure: 0.5,
                stable: true,
                frequency_rad_s: 0.0,
            },
            two_loop: None,
            first_loop_damping: Damping { zeta: 1.0, frequency_rad_s: f64::INFINITY },
            two_loop_damping: None,
            margins: None,
            robust_margin: None,
        };
        assert_eq!(
            json(&LinearCheckWire::from(&l)),
            r#"{"axis":"y","k_n_per_m":0.0,"y_m":0.0,"first_loop":{"time":"discrete","figure":0.5,"stable":true,"frequency_rad_s":0.0},"two_loop":null,"first_loop_damping":{"zeta":1.0,"frequency_rad_s":null},"two_loop_damping":null,"margins":null,"robust_margin":null}"#
        );
    }

    /// A certificate with no point yet (its minimum +∞, written `null`) and the loop margins
    /// in the domain types' order.
    #[test]
    fn a_certificate_and_margins_in_order() {
        let c = Certificate {
            axis: "x".into(),
            min_damping: f64::INFINITY,
            min_damping_at: String::new(),
            required_damping: 0.02,
            min_delay_margin_samples: None,
            min_delay_margin_at: String::new(),
            required_delay_margin_samples: 1.0,
            robust_margin: Some(3.0),
            robust_margin_rad_s: Some(45.0),
            failures: vec!["f".into()],
        };
        assert_eq!(
            json(&CertificateWire::from(&c)),
            r#"{"axis":"x","min_damping":null,"min_damping_at":"","required_damping":0.02,"min_delay_margin_samples":null,"min_delay_margin_at":"","required_delay_margin_samples":1.0,"robust_margin":3.0,"robust_margin_rad_s":45.0,"failures":["f"]}"#
        );
        let m = LoopMargins {
            gain_margin: Some(3.0),
            gain_margin_rad_s: Some(13.0),
            gain_margin_lower: None,
            gain_margin_lower_rad_s: None,
            phase_margin_deg: Some(51.0),
            phase_margin_rad_s: Some(6.0),
            delay_margin_s: Some(0.15),
            delay_margin_samples: Some(15.0),
            crossovers_rad_s: vec![6.0],
        };
        assert_eq!(
            json(&LoopMarginsWire::from(&m)),
            r#"{"gain_margin":3.0,"gain_margin_rad_s":13.0,"gain_margin_lower":null,"gain_margin_lower_rad_s":null,"phase_margin_deg":51.0,"phase_margin_rad_s":6.0,"delay_margin_s":0.15,"delay_margin_samples":15.0,"crossovers_rad_s":[6.0]}"#
        );
    }
}
