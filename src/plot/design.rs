//! The figures of `xytable weights` and `xytable synthesize` (thesis Fig. 5.5 and 5.6), as
//! deterministic SVG text.
//!
//! The design is continuous, through the bilinear map of the models' sample time T: a point
//! of the models' (true) frequency axis ω sits at ω_c = (2/T) tan(ωT/2) on the design's s
//! axis. Both figures are drawn against the true frequency ω (up to the models' Nyquist
//! frequency π/T), so that a peak is where the data and the other figures have it; the
//! weights and transfers are evaluated at the warped ω_c that ω maps to.
//!
//! - [`weights_figure`] (Fig. 5.5): on the bound's grid, `|Vd|` against `sqrt(Φd,max)`,
//!   `|Wu|` against `|TF_u|/F_rms` and `|Wu·Vd|` against `ΔG,max` — each weight must lie on
//!   or above its bound.
//! - [`transfers_figure`] (Fig. 5.6): the six closed-loop transfers of `M` (u/r, u/d, u/n,
//!   e/r, e/d, e/n) against their bounds `1/(|W_out| |V_in|)` — with ‖T_zw‖∞ ≤ γ each
//!   transfer lies below γ times its bound.

use crate::plot::svg::{Figure, Panel};
use crate::synth::weights::{true_frequency, AxisWeights, BoundData};
use crate::synth::xy::Transfer;

const WEIGHT: &str = "#1f77b4";
const BOUND: &str = "#d62728";

/// The x-axis label of both figures: the true frequency of the models.
pub const TRUE_OMEGA_LABEL: &str = "ω (rad/s), true frequency of the models";

/// Fig. 5.5 for the weights `w` fitted to (or checked against) `bound`, the bound data on
/// the design's warped axis (`BoundData::on_bilinear_axis` of models of sample time `dt`),
/// with the actuator RMS force `f_rms_n`, drawn against the true frequency. A bound that is
/// empty (no actuator model) is left out of its panel.
pub fn weights_figure(
    w: &AxisWeights,
    bound: &BoundData,
    dt: f64,
    f_rms_n: f64,
    title: &str,
) -> String {
    let omega_c = &bound.omega_rad_s;
    let omega: &Vec<f64> = &omega_c.iter().map(|&x| true_frequency(x, dt)).collect();
    let mag = |r: &crate::lti::tf::Tf| -> Vec<f64> { omega_c.iter().map(|&x| r.mag(x)).collect() };
    let (vd, wu) = (mag(&w.vd.tf), mag(&w.wu.tf));
    let product: Vec<f64> = vd.iter().zip(&wu).map(|(a, b)| a * b).collect();
    let sqrt_phi: Vec<f64> = bound.disturbance_spectrum_max.iter().map(|p| p.sqrt()).collect();
    let actuator: Vec<f64> = bound.actuator_gain_max.iter().map(|g| g / f_rms_n).collect();
    let panel = |name: &str, weight: &str, wv: &[f64], bname: &str, bv: &[f64]| {
        let mut p = Panel::new()
            .title(name)
            .x_log(TRUE_OMEGA_LABEL)
            .y_log("magnitude")
            .line_styled(weight, omega, wv, WEIGHT, None);
        if bv.len() == omega.len() {
            p = p.line_styled(bname, omega, bv, BOUND, Some("6 3"));
        }
        p
    };
    Figure::new(title)
        .size(800.0, 300.0)
        .panel(panel("disturbance weight", "|Vd|", &vd, "sqrt(Φd,max)", &sqrt_phi))
        .panel(panel("control weight", "|Wu|", &wu, "|TF_u| / F_rms", &actuator))
        .panel(panel("model error", "|Wu·Vd|", &product, "ΔG,max", &bound.cover))
        .to_svg()
}

/// Fig. 5.6: one panel per closed-loop transfer of `M`, computed on the design's s axis at
/// `omega_c` (rad/s), with its bound, drawn against the true frequency of models of sample
/// time `dt`. Each panel's title gives the transfer's peak ratio |M|/bound, which is at most
/// the closed loop's ‖T_zw‖∞ (each transfer is one entry of T_zw).
pub fn transfers_figure(transfers: &[Transfer], omega_c: &[f64], dt: f64, title: &str) -> String {
    let omega: Vec<f64> = omega_c.iter().map(|&x| true_frequency(x, dt)).collect();
    let mut fig = Figure::new(title).size(800.0, 230.0);
    for t in transfers {
        fig = fig.panel(
            Panel::new()
                .title(&format!("{}: peak |M|/bound {:.3}", t.name, t.max_ratio))
                .x_log(TRUE_OMEGA_LABEL)
                .y_log("magnitude")
                .line_styled(&format!("|{}|", t.name), &omega, &t.magnitude, WEIGHT, None)
                .line_styled("1/(|W| |V|)", &omega, &t.bound, BOUND, Some("6 3")),
        );
    }
    fig.to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transfer_figure_has_one_panel_per_transfer_and_is_deterministic() {
        let omega = [0.1, 1.0, 10.0];
        let t = |name| Transfer {
            name,
            magnitude: vec![0.5, 1.0, 0.2],
            bound: vec![1.0, 2.0, 0.4],
            max_ratio: 0.5,
        };
        let ts = [t("u/r"), t("e/d")];
        let a = transfers_figure(&ts, &omega, 0.01, "M");
        assert_eq!(a, transfers_figure(&ts, &omega, 0.01, "M"));
        assert!(a.starts_with("<svg") && a.trim_end().ends_with("</svg>"));
        assert!(a.contains("u/r: peak |M|/bound 0.500") && a.contains("e/d"));
        assert!(a.contains(TRUE_OMEGA_LABEL));
    }

    #[test]
    fn the_true_frequency_undoes_the_bilinear_warping() {
        // y's cover peak: 207.6 rad/s of the 100 Hz model sits at 339 rad/s on the warped axis.
        let dt = 0.01;
        let warped = 2.0 / dt * (207.6 * dt / 2.0_f64).tan();
        assert!((warped - 339.0).abs() < 1.0, "{warped}");
        assert!((true_frequency(warped, dt) - 207.6).abs() < 1e-9);
        // The warped axis runs to infinity at the Nyquist frequency; the true one ends there.
        assert!(true_frequency(1e12, dt) < std::f64::consts::PI / dt);
    }
}
