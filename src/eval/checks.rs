//! The checks of an evaluation beyond the nonlinear runs, and the campaign's verdict over all
//! of them: the linearised two-loop system at every spring and fixed y, the controllers
//! closed with identified models, each axis' certificate of margins against the
//! requirements, and which of them fail.

use crate::eval::case::CaseEvaluation;
use crate::eval::linear::PoleFigure;
use crate::eval::margins::{robust_margin, robust_margin_multi, Damping, LoopMargins};
use crate::lti::StateSpace;
use crate::sim::Axis;
use nalgebra::Complex;

/// The linearised check at one spring and fixed y.
#[derive(Debug, Clone)]
pub struct LinearCheck {
    /// `x` or `y`.
    pub axis: String,
    /// Torsion stiffness (N/m); 0 for y, which does not depend on it.
    pub k_n_per_m: f64,
    /// Fixed y (m).
    pub y_m: f64,
    /// The first loop alone.
    pub first_loop: PoleFigure,
    /// With the axis' controller, if one was given.
    pub two_loop: Option<PoleFigure>,
    /// The first loop's least damped pole.
    pub first_loop_damping: Damping,
    /// The two-loop system's least damped pole.
    pub two_loop_damping: Option<Damping>,
    /// The second loop's margins (loop broken at the measurement, L = Cfb G).
    pub margins: Option<LoopMargins>,
    /// `min_ω 1/(|T_u| |G − G_nom|)`: how far this plant's difference from the bound's nominal
    /// model is inside what the controller tolerates (above 1: stable with that factor to
    /// spare), when the axis' bound was given.
    pub robust_margin: Option<f64>,
}

/// The certificate of one axis' controller: its margins against the requirements.
#[derive(Debug, Clone)]
pub struct Certificate {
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
    /// `min_ω 1/(|T_u| ΔG)` with the bound's nominal model and cover (None: no bound given).
    pub robust_margin: Option<f64>,
    /// Where (rad/s).
    pub robust_margin_rad_s: Option<f64>,
    /// The points that fail a requirement, with the reason.
    pub failures: Vec<String>,
}

/// The controller closed with one identified model.
#[derive(Debug, Clone)]
pub struct RobustCheck {
    /// The model file.
    pub model: String,
    /// Its axis.
    pub axis: String,
    /// The closed loop's pole figure.
    pub closed_loop: PoleFigure,
    /// The model's own least damped pole (the identified first loop).
    pub model_damping: Damping,
    /// The closed loop's least damped pole.
    pub closed_loop_damping: Damping,
    /// The second loop's margins with this model (same sample time only).
    pub margins: Option<LoopMargins>,
}

/// One axis' bound as the checks use it: the nominal model's response and the cover
/// ΔG,max on the bound's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisBound {
    /// The axis.
    pub axis: Axis,
    /// The grid (rad/s).
    pub omega: Vec<f64>,
    /// The nominal model's response on the grid.
    pub g0: Vec<Complex<f64>>,
    /// ΔG,max on the grid.
    pub cover: Vec<f64>,
    /// With models of several outputs: per measurement channel its column, the nominal
    /// response and ΔG_k (channel 0 is the camera, `g0` and `cover` again); empty otherwise.
    pub channels: Vec<AxisChannel>,
}

/// One measurement channel of a bound.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisChannel {
    /// The CSV column it measures (`x_m`, `enc_r_x`, …).
    pub column: String,
    /// The nominal model's channel response on the bound's grid.
    pub g0: Vec<Complex<f64>>,
    /// ΔG_k on the grid.
    pub cover: Vec<f64>,
}

/// A controller as the certificate sees it.
#[derive(Debug, Clone, Copy)]
pub struct CertifiedController<'a> {
    /// Its axis.
    pub axis: Axis,
    /// Its system (inputs `inputs`, output u).
    pub sys: &'a StateSpace,
    /// The CSV columns it reads; `[r_<axis>, <axis>_m]` for the camera-only law.
    pub inputs: &'a [String],
}

/// The robust margin of a multi-measurement controller against the bound's channels
/// ([`crate::eval::margins::robust_margin_multi`]), or the first column it reads that the bound
/// has no channel for.
pub fn channel_robust_margin(
    c: &CertifiedController,
    b: &AxisBound,
    covers: &[Vec<f64>],
) -> Result<(f64, f64), String> {
    let [r, _] = c.axis.law_columns();
    let reads = c
        .inputs
        .iter()
        .map(|name| match b.channels.iter().position(|ch| ch.column == *name) {
            _ if *name == r => Ok(None),
            Some(i) => Ok(Some(i)),
            None => Err(name.clone()),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let g0: Vec<Vec<Complex<f64>>> = b.channels.iter().map(|ch| ch.g0.clone()).collect();
    Ok(robust_margin_multi(c.sys, &reads, &b.omega, &g0, covers))
}

/// The certificate of each controller's axis (see [`Certificate`]): over the linearised
/// points of its axis, the least two-loop damping against `min_damping` (or the first
/// loop's own at a point where that is less: the second loop must not take damping away),
/// the smallest delay margin against `min_delay` samples, and the robust margin with the
/// axis' bound when one is given, against 1 (the small-gain condition).
pub fn certify(
    controllers: &[CertifiedController],
    linear: &[LinearCheck],
    bounds: &[AxisBound],
    min_damping: f64,
    min_delay: f64,
) -> Vec<Certificate> {
    let mut out = Vec::new();
    for c in controllers {
        let (axis, sys) = (c.axis, c.sys);
        let label = axis.label();
        let mut cert = Certificate {
            axis: label.into(),
            min_damping: f64::INFINITY,
            min_damping_at: String::new(),
            required_damping: min_damping,
            min_delay_margin_samples: None,
            min_delay_margin_at: String::new(),
            required_delay_margin_samples: min_delay,
            robust_margin: None,
            robust_margin_rad_s: None,
            failures: Vec::new(),
        };
        for l in linear.iter().filter(|l| l.axis == label) {
            let at = if label == "x" {
                format!("k = {} kN/m, y = {} m", l.k_n_per_m / 1e3, l.y_m)
            } else {
                "y".to_string()
            };
            if let Some(d) = &l.two_loop_damping {
                if d.zeta < cert.min_damping {
                    cert.min_damping = d.zeta;
                    cert.min_damping_at = format!("{at} ({:.1} rad/s)", d.frequency_rad_s);
                }
                let need = min_damping.min(l.first_loop_damping.zeta);
                if d.zeta < need {
                    cert.failures.push(format!(
                        "{at}: a pole at {:.1} rad/s is damped {:.4}, below {need:.4} (the required {min_damping} or the first loop's own {:.4})",
                        d.frequency_rad_s, d.zeta, l.first_loop_damping.zeta
                    ));
                }
            }
            if let Some(dm) = l.margins.as_ref().and_then(|m| m.delay_margin_samples) {
                if cert.min_delay_margin_samples.is_none_or(|m| dm < m) {
                    cert.min_delay_margin_samples = Some(dm);
                    cert.min_delay_margin_at = at.clone();
                }
                if dm < min_delay {
                    cert.failures
                        .push(format!("{at}: delay margin {dm:.2} samples, below {min_delay}"));
                }
            }
        }
        if let Some(b) = bounds.iter().find(|b| b.axis == axis) {
            let margin = if c.inputs[..] == axis.law_columns()[..] {
                Ok(robust_margin(sys, &b.omega, &b.g0, &b.cover))
            } else {
                let covers: Vec<Vec<f64>> = b.channels.iter().map(|ch| ch.cover.clone()).collect();
                channel_robust_margin(c, b, &covers)
            };
            match margin {
                Ok((m, w)) => {
                    cert.robust_margin = Some(m);
                    cert.robust_margin_rad_s = Some(w);
                    // The small-gain condition |T_u| ΔG < 1 is what makes the bound's models,
                    // and a machine inside the bound, stable with this controller.
                    if m < 1.0 {
                        cert.failures.push(format!(
                            "robust margin {m:.3} at {w:.1} rad/s, below 1: |T_u|·ΔG exceeds 1 \
                             there, so a plant inside the bound is not certain to be stable"
                        ));
                    }
                }
                Err(column) => cert.failures.push(format!(
                    "the controller reads {column}, for which the bound has no cover (bound the \
                     models of every measurement it reads)"
                )),
            }
        }
        out.push(cert);
    }
    out
}

/// Which checks of an evaluation fail, each as the list of what fails it (empty: passed).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CampaignVerdict {
    /// Runs (test and stability campaigns) whose two-loop verdict is not stable.
    pub unstable_cases: Vec<String>,
    /// Runs whose first loop alone is not stable.
    pub first_loop_unstable_cases: Vec<String>,
    /// Identified models the controllers are not stable with.
    pub robust_failures: Vec<String>,
    /// Linearised points where the two-loop system is unstable.
    pub linear_failures: Vec<String>,
    /// Linearised points where the first loop alone is unstable (with its least damped pole).
    pub first_loop_linear_failures: Vec<String>,
    /// The certificates' failures, each prefixed with its axis.
    pub certificate_failures: Vec<String>,
}

impl CampaignVerdict {
    /// The verdict over the runs (`cases` and `stability_cases`), the linearised points, the
    /// robust checks and the certificates.
    pub fn of(
        cases: &[CaseEvaluation],
        stability_cases: &[CaseEvaluation],
        linear: &[LinearCheck],
        robust: &[RobustCheck],
        certificates: &[Certificate],
    ) -> Self {
        let runs = || cases.iter().chain(stability_cases);
        CampaignVerdict {
            unstable_cases: runs()
                .filter(|c| c.two_loop.as_ref().is_some_and(|l| !l.is_stable()))
                .map(|c| c.name.clone())
                .collect(),
            first_loop_unstable_cases: runs()
                .filter(|c| !c.first_loop.is_stable())
                .map(|c| c.name.clone())
                .collect(),
            robust_failures: robust
                .iter()
                .filter(|r| !r.closed_loop.stable)
                .map(|r| r.model.clone())
                .collect(),
            linear_failures: linear
                .iter()
                .filter(|l| l.two_loop.as_ref().is_some_and(|f| !f.stable))
                .map(|l| format!("{} k = {} N/m, y = {} m", l.axis, l.k_n_per_m, l.y_m))
                .collect(),
            first_loop_linear_failures: linear
                .iter()
                .filter(|l| !l.first_loop.stable)
                .map(|l| {
                    format!(
                        "{} k = {} N/m, y = {} m (a pole at {:.1} rad/s damped {:.4})",
                        l.axis,
                        l.k_n_per_m,
                        l.y_m,
                        l.first_loop_damping.frequency_rad_s,
                        l.first_loop_damping.zeta
                    )
                })
                .collect(),
            certificate_failures: certificates
                .iter()
                .flat_map(|c| c.failures.iter().map(move |f| format!("{}: {f}", c.axis)))
                .collect(),
        }
    }

    /// Every two-loop run, linearised point and robust check is stable.
    pub fn all_stable(&self) -> bool {
        self.unstable_cases.is_empty()
            && self.robust_failures.is_empty()
            && self.linear_failures.is_empty()
    }

    /// [`CampaignVerdict::all_stable`], and every certificate holds.
    pub fn all_checks_passed(&self) -> bool {
        self.all_stable() && self.certificate_failures.is_empty()
    }

    /// What fails, one clause per failed check (the first loop's own instability first: it is
    /// outside the method's premise), or `None` when every check passed.
    pub fn failures(&self) -> Option<String> {
        if self.all_checks_passed() {
            return None;
        }
        let mut what = Vec::new();
        if !self.first_loop_linear_failures.is_empty() {
            what.push(format!(
                "the first loop alone is linearly unstable at {} — outside the method's premise (a second loop added to a stable first loop, designed from models of it): no certificate can hold there; retune the first loop (the plant file's first_loop gains) before designing a second loop",
                self.first_loop_linear_failures.join("; ")
            ));
        }
        if !self.certificate_failures.is_empty() {
            what.push(format!(
                "margins below the requirements: {}",
                self.certificate_failures.join("; ")
            ));
        }
        if !self.unstable_cases.is_empty() {
            what.push(format!("unstable on the simulator: {}", self.unstable_cases.join(", ")));
        }
        if !self.linear_failures.is_empty() {
            what.push(format!(
                "linearised two-loop system unstable at {}",
                self.linear_failures.join("; ")
            ));
        }
        if !self.robust_failures.is_empty() {
            what.push(format!(
                "not stable with the identified models {}",
                self.robust_failures.join(", ")
            ));
        }
        Some(what.join("; "))
    }

    /// The negative verdict as an error (carried to the top: the lists stay typed), or
    /// `None` when every check passed.
    pub fn failed(self) -> Option<ChecksFailed> {
        (!self.all_checks_passed()).then_some(ChecksFailed(self))
    }
}

/// The evaluation's negative verdict: the campaign's checks that failed. Displayed as the
/// clauses of [`CampaignVerdict::failures`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChecksFailed(pub CampaignVerdict);

impl std::fmt::Display for ChecksFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = self.0.failures().unwrap_or_default();
        write!(f, "the controllers fail the stability checks: {what}")
    }
}

impl std::error::Error for ChecksFailed {}

#[cfg(test)]
mod tests {
    use super::*;

    fn certificate(axis: &str, failures: &[&str]) -> Certificate {
        Certificate {
            axis: axis.into(),
            min_damping: 0.05,
            min_damping_at: String::new(),
            required_damping: 0.02,
            min_delay_margin_samples: Some(3.0),
            min_delay_margin_at: String::new(),
            required_delay_margin_samples: 1.0,
            robust_margin: None,
            robust_margin_rad_s: None,
            failures: failures.iter().map(|f| f.to_string()).collect(),
        }
    }

    /// The robust margin `min_ω 1/(|T_u| ΔG)` is a requirement: below 1 the certificate
    /// fails. `u = 0·r − a_m` on `G₀ = 1`: `T_u = −1/(1 + 1)`, so a cover 4 gives 0.5 and a
    /// cover 1 gives 2.
    #[test]
    fn a_robust_margin_below_one_fails_the_certificate() {
        let time = crate::lti::TimeBase::Discrete { dt: 0.01 };
        let k =
            StateSpace::gain(crate::linalg::Mat::from_row_slice(1, 2, &[0.0, -1.0]), time).unwrap();
        let inputs = Axis::X.law_columns().to_vec();
        let c = CertifiedController { axis: Axis::X, sys: &k, inputs: &inputs };
        for (cover, margin, fails) in [(4.0, 0.5, true), (1.0, 2.0, false)] {
            let bound = AxisBound {
                axis: Axis::X,
                omega: vec![1.0, 10.0],
                g0: vec![Complex::new(1.0, 0.0); 2],
                cover: vec![cover; 2],
                channels: Vec::new(),
            };
            let cert = &certify(&[c], &[], &[bound], 0.02, 1.0)[0];
            let m = cert.robust_margin.unwrap();
            assert!((m - margin).abs() <= 4.0 * crate::linalg::EPS, "{m}");
            assert_eq!(
                cert.failures.iter().any(|f| f.contains("robust margin")),
                fails,
                "{cert:?}"
            );
        }
    }

    /// A certificate that fails makes the checks fail but not the stability; every check
    /// that passes leaves no failure to report.
    #[test]
    fn a_failed_certificate_fails_the_checks_but_not_the_stability() {
        let ok = CampaignVerdict::of(&[], &[], &[], &[], &[certificate("x", &[])]);
        assert!(ok.all_stable() && ok.all_checks_passed());
        assert_eq!(ok.failures(), None);
        let bad = CampaignVerdict::of(
            &[],
            &[],
            &[],
            &[],
            &[certificate("x", &[]), certificate("y", &["y: delay margin 0.50 samples, below 1"])],
        );
        assert!(bad.all_stable() && !bad.all_checks_passed());
        assert_eq!(
            bad.failures().as_deref(),
            Some("margins below the requirements: y: y: delay margin 0.50 samples, below 1")
        );
        // As an error the verdict keeps its lists; the top level gets them back typed.
        assert_eq!(ok.failed(), None);
        let failed = bad.clone().failed().expect("a certificate failed");
        assert_eq!(failed.0, bad);
        let top = crate::Error::verdict(failed).context("eval.json");
        assert_eq!(top.exit_code(), 1);
        assert_eq!(
            top.cause_as::<ChecksFailed>().map(|f| &f.0.certificate_failures),
            Some(&bad.certificate_failures)
        );
        assert_eq!(
            top.to_string(),
            "eval.json: the controllers fail the stability checks: margins below the \
             requirements: y: y: delay margin 0.50 samples, below 1"
        );
    }
}
