//! The identify stage on one experiment with several measured outputs of one input (the
//! camera and the shaft-end encoders): per output the high-order ARX model with its
//! covariance and 3σ bound, and one low-order model with common poles
//! ([`crate::ident::oe_common`]) whose row per output is validated and bounded as a
//! single-output model is.

use crate::ident::oe::CommonPoleModel;
use crate::ident::oe::{self, OeModel};
use crate::ident::oe_common::{common_pole_statespace, reduce_common_poles};
use crate::ident::pipeline::{finish, fit_high_order, select_order, OrderSelection};
use crate::ident::{IdentError, IdentOptions, Identified, IoData};
use crate::lti::statespace::StateSpace;

/// Everything `identify` computes for one experiment with several outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiIdentified {
    /// Per output (in the order given): its high-order model, bound and validation, with
    /// its row of the common-pole model as the low-order model.
    pub outputs: Vec<Identified>,
    /// The common-pole model.
    pub common: CommonPoleModel,
    /// Its state-space realisation: n states, one input, an output per measurement.
    pub common_sys: StateSpace,
}

/// Runs the identify stage on the outputs `est` of one experiment (one [`IoData`] per
/// output, the same input and sample time in each) and validates on `val` (the same outputs
/// of a validation record). The low order is `opts.order`, or with `opts.auto_order` the
/// order [`select_order`] chooses for the first output (the one the loop is judged on).
///
/// # Errors
/// [`IdentError::BadOrder`] when `est` is empty or `val` has another number of outputs;
/// [`IdentError::SampleTime`] / [`IdentError::OutputsDiffer`] when the outputs are not of one
/// record; every error of the single-output stage.
pub fn identify_outputs(
    est: &[IoData],
    val: Option<&[IoData]>,
    opts: &IdentOptions,
) -> Result<MultiIdentified, IdentError> {
    let Some(first) = est.first() else {
        return Err(IdentError::BadOrder {
            what: "outputs",
            value: 0,
            expected: "≥ 1 output column".into(),
        });
    };
    if let Some(v) = val {
        if v.len() != est.len() {
            return Err(IdentError::BadOrder {
                what: "validation outputs",
                value: v.len(),
                expected: format!("{} (as many as the estimation record's)", est.len()),
            });
        }
    }
    for e in &est[1..] {
        if e.dt != first.dt || e.u != first.u {
            return Err(IdentError::OutputsDiffer {
                first: first.output_name.clone(),
                other: e.output_name.clone(),
            });
        }
    }
    let val_of = |k: usize| val.map(|v| &v[k]);
    let highs = est
        .iter()
        .enumerate()
        .map(|(k, e)| fit_high_order(e, val_of(k), opts))
        .collect::<Result<Vec<_>, _>>()?;
    let h0 = &highs[0];
    let (order, selection): (usize, Option<OrderSelection>) = if opts.auto_order {
        let fit_data = (h0.u(), h0.y_u.as_slice(), "estimation");
        let (_, sel) = select_order(
            &h0.arx,
            h0.u(),
            opts.order,
            &h0.omega,
            h0.dt,
            &h0.g_high,
            &h0.delta_n,
            fit_data,
        )?;
        (sel.chosen, Some(sel))
    } else {
        (opts.order, None)
    };
    // Each output's own reduction gives a start for the poles.
    let starts = highs
        .iter()
        .map(|h| oe::reduce_min_variance(&h.arx, h.u(), order).map(|m| m.f))
        .collect::<Result<Vec<_>, _>>()?;
    let arx: Vec<_> = highs.iter().map(|h| &h.arx).collect();
    let common = reduce_common_poles(&arx, h0.u(), order, &starts)?;
    let common_sys = common_pole_statespace(&common, h0.dt);
    let outputs = highs
        .into_iter()
        .enumerate()
        .map(|(k, h)| {
            let low = OeModel {
                b: common.b[k].clone(),
                f: common.f.clone(),
                report: common.report.clone(),
            };
            let sel = if k == 0 { selection.clone() } else { None };
            finish(h, low, sel, val_of(k), opts)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(MultiIdentified { outputs, common, common_sys })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::arx::{filter_qinv, poly_qinv, ArxOrders};
    use crate::ident::decimate::Detrend;
    use crate::ident::identify;
    use crate::test_support::lcg;

    /// Poles of a flexible mechanism at 100 Hz: a lightly damped pair (0.99∠0.25) and a
    /// well damped one (0.9∠0.05); three outputs with their own zeros (a camera-like
    /// output, and two "encoders").
    fn system() -> (Vec<f64>, Vec<Vec<f64>>) {
        let pair = |r: f64, th: f64| [1.0, -2.0 * r * f64::cos(th), r * r];
        let (p1, p2) = (pair(0.99, 0.25), pair(0.9, 0.05));
        let mut f = vec![0.0; 5];
        for i in 0..3 {
            for j in 0..3 {
                f[i + j] += p1[i] * p2[j];
            }
        }
        let b = vec![
            vec![0.0, 0.002, 0.001, -0.0005, 0.0002],
            vec![0.0, 0.01, -0.004, 0.002, 0.0],
            vec![0.0, 0.004, 0.003, 0.0, -0.001],
        ];
        (f, b)
    }

    fn record(seed: u64, n: usize, noise: &[f64]) -> Vec<IoData> {
        let (f, bs) = system();
        let u = lcg(seed, n);
        bs.iter()
            .zip(noise)
            .enumerate()
            .map(|(k, (b, &sigma))| {
                let y0 = filter_qinv(b, &f, &u);
                let e = lcg(seed + 100 * (k as u64 + 1), n);
                IoData {
                    dt: 0.01,
                    u: u.clone(),
                    y: y0.iter().zip(&e).map(|(a, b)| a + sigma * b).collect(),
                    actuator: None,
                    actuator_excess: None,
                    saturation_force: None,
                    input_name: "u".into(),
                    output_name: format!("y{k}"),
                }
            })
            .collect()
    }

    fn opts() -> IdentOptions {
        IdentOptions {
            orders: ArxOrders { na: 10, nb: 10, nk: 1 },
            order: 4,
            decimate: 1,
            detrend: Detrend::None,
            ..IdentOptions::default()
        }
    }

    /// Each output's ARX model is the least-squares solution of its own regression: against
    /// a dense reference (the explicit regressor matrix, solved by nalgebra's SVD, an
    /// algorithm independent of the QR the fit uses), to 1e-9 relative. The conditioning of
    /// these regressions is ~1e2–1e3, so both solutions agree to ~κ·ε ≈ 1e-13; 1e-9 is the
    /// issue's acceptance bound.
    #[test]
    fn each_outputs_arx_model_is_its_least_squares_solution() {
        let est = record(1, 4000, &[1e-4, 1e-5, 1e-5]);
        let r = identify_outputs(&est, None, &opts()).unwrap();
        assert_eq!(r.outputs.len(), 3);
        for (d, o) in est.iter().zip(&r.outputs) {
            let ord = o.arx.orders;
            let t0 = ord.first_row();
            let rows = d.u.len() - t0;
            let cols = ord.na + ord.nb;
            let phi = crate::linalg::Mat::from_fn(rows, cols, |i, j| {
                let t = t0 + i;
                if j < ord.na {
                    -d.y[t - 1 - j]
                } else {
                    d.u[t - ord.nk - (j - ord.na)]
                }
            });
            let y = nalgebra::DVector::from_iterator(rows, d.y[t0..].iter().copied());
            let theta = phi.svd(true, true).solve(&y, 1e-14).unwrap();
            let scale = theta.amax();
            for (j, th) in theta.iter().enumerate() {
                let fitted = if j < ord.na { o.arx.a[j + 1] } else { o.arx.b[ord.nk + j - ord.na] };
                assert!(
                    (fitted - th).abs() <= 1e-9 * scale,
                    "{}: θ[{j}] {fitted} vs {th}",
                    d.output_name
                );
            }
        }
    }

    /// The common-pole model recovers the poles every output shares; each output's row of
    /// the state-space model is its B/F; every output's low-order model is that row.
    #[test]
    fn the_common_poles_are_the_systems_and_the_realisation_has_a_row_per_output() {
        let est = record(2, 6000, &[1e-4, 1e-5, 1e-5]);
        let r = identify_outputs(&est, None, &opts()).unwrap();
        let (f, bs) = system();
        assert!(r.common.report.converged, "{:?}", r.common.report);
        for (k, fk) in f.iter().enumerate() {
            assert!((r.common.f[k] - fk).abs() < 2e-3, "f[{k}] {} vs {fk}", r.common.f[k]);
        }
        let sys = &r.common_sys;
        assert_eq!((sys.nstates(), sys.ninputs(), sys.noutputs()), (4, 1, 3));
        for w in [0.01, 0.25, 1.0, 2.5] {
            let g = &crate::lti::freq::freqresp(sys, &[w / 0.01])[0];
            // C (zI − A)⁻¹ B is a backward-stable solve, so it meets the polynomial ratio to
            // a few n·ε·κ(zI − A) relative: near the lightly damped pole (w = 0.25, |z − p| ≈
            // 0.01) κ reaches ~1e4 in the companion form, elsewhere ~1e1.
            let z = nalgebra::Complex::from_polar(1.0, w);
            let zi_a = nalgebra::DMatrix::<nalgebra::Complex<f64>>::identity(4, 4) * z
                - sys.a.map(|x| nalgebra::Complex::new(x, 0.0));
            let sv = zi_a.singular_values();
            let kappa = sv[0] / sv[sv.len() - 1];
            let tol = 16.0 * 4.0 * f64::EPSILON * kappa;
            for (k, (o, b)) in r.outputs.iter().zip(&bs).enumerate() {
                let row = poly_qinv(&r.common.b[k], w) / poly_qinv(&r.common.f, w);
                assert!(
                    (g[(k, 0)] - row).norm() <= tol * row.norm().max(1.0),
                    "{k} at {w}: {} vs {row} (κ {kappa:.3e})",
                    g[(k, 0)]
                );
                assert_eq!(o.low.f, r.common.f);
                assert_eq!(o.low.b, r.common.b[k]);
                // The model is the system's to the noise level.
                let truth = poly_qinv(b, w) / poly_qinv(&f, w);
                assert!(
                    (row - truth).norm() <= 0.02 * truth.norm(),
                    "{k} at {w}: {row} vs {truth}"
                );
            }
        }
    }

    /// One output: the common-pole fit, started from the single-output reduction's poles,
    /// ends in the single-output minimum.
    #[test]
    fn with_one_output_it_is_the_single_output_identification() {
        let est = record(3, 4000, &[1e-4, 0.0, 0.0]);
        let one = identify_outputs(&est[..1], None, &opts()).unwrap();
        let siso = identify(&est[0], None, &opts()).unwrap();
        assert_eq!(one.outputs[0].arx, siso.arx);
        // The loss is weighted by 1/λ: its share of the output's mean square is the same.
        let (multi, single) = (one.common.report.relative_loss, siso.low.report.relative_loss);
        assert!((multi - single).abs() <= 1e-6 * single, "{multi} vs {single}");
        for (a, b) in one.common.f.iter().zip(&siso.low.f) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
    }

    /// Outputs of different records are refused; so is a validation record with another
    /// number of outputs.
    #[test]
    fn outputs_of_different_records_are_refused() {
        let mut est = record(4, 2000, &[1e-4, 1e-5, 1e-5]);
        let val = record(5, 2000, &[1e-4, 1e-5, 1e-5]);
        assert!(matches!(
            identify_outputs(&est, Some(&val[..2]), &opts()),
            Err(IdentError::BadOrder { what: "validation outputs", value: 2, .. })
        ));
        est[2].u[7] += 1.0;
        match identify_outputs(&est, None, &opts()) {
            Err(IdentError::OutputsDiffer { first, other }) => {
                assert_eq!((first.as_str(), other.as_str()), ("y0", "y2"))
            }
            other => panic!("{other:?}"),
        }
    }
}
