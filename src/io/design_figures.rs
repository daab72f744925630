//! The figures of `xytable weights` and `xytable synthesize` (thesis Fig. 5.5 and 5.6), as
//! deterministic SVG text.
//!
//! - [`weights_figure`] (Fig. 5.5): on the bound's grid, `|Vd|` against `sqrt(Φd,max)`,
//!   `|Wu|` against `|TF_u|/F_rms` and `|Wu·Vd|` against `ΔG,max` — each weight must lie on
//!   or above its bound.
//! - [`transfers_figure`] (Fig. 5.6): the six closed-loop transfers of `M` (u/r, u/d, u/n,
//!   e/r, e/d, e/n) against their bounds `1/(|W_out| |V_in|)` — with ‖T_zw‖∞ ≤ γ each
//!   transfer lies below γ times its bound.

use crate::io::svg::{Figure, Panel};
use crate::synth::weights::{AxisWeights, BoundData};
use crate::synth::xy::Transfer;

const WEIGHT: &str = "#1f77b4";
const BOUND: &str = "#d62728";

/// Fig. 5.5 for the weights `w` fitted to (or checked against) `bound`, with the actuator
/// RMS force `f_rms_n`. A bound that is empty (no actuator model) is left out of its panel.
pub fn weights_figure(w: &AxisWeights, bound: &BoundData, f_rms_n: f64, title: &str) -> String {
    let omega = &bound.omega_rad_s;
    let mag = |r: &crate::synth::tfparse::Rational| -> Vec<f64> {
        omega.iter().map(|&x| r.mag(x)).collect()
    };
    let (vd, wu) = (mag(&w.vd.tf), mag(&w.wu.tf));
    let product: Vec<f64> = vd.iter().zip(&wu).map(|(a, b)| a * b).collect();
    let sqrt_phi: Vec<f64> = bound.disturbance_spectrum_max.iter().map(|p| p.sqrt()).collect();
    let actuator: Vec<f64> = bound.actuator_gain_max.iter().map(|g| g / f_rms_n).collect();
    let panel = |name: &str, weight: &str, wv: &[f64], bname: &str, bv: &[f64]| {
        let mut p = Panel::new()
            .title(name)
            .x_log("ω (rad/s)")
            .y_log("magnitude")
            .line_styled(weight, omega, wv, WEIGHT, None);
        if bv.len() == omega.len() {
            p = p.line_styled(bname, omega, bv, BOUND, Some("6 3"));
        }
        p
    };
    Figure::new(title)
        .size(800.0, 280.0)
        .panel(panel("disturbance weight", "|Vd|", &vd, "sqrt(Φd,max)", &sqrt_phi))
        .panel(panel("control weight", "|Wu|", &wu, "|TF_u| / F_rms", &actuator))
        .panel(panel("model error", "|Wu·Vd|", &product, "ΔG,max", &bound.cover))
        .to_svg()
}

/// Fig. 5.6: one panel per closed-loop transfer of `M` on `omega`, with its bound.
pub fn transfers_figure(transfers: &[Transfer], omega: &[f64], title: &str) -> String {
    let mut fig = Figure::new(title).size(800.0, 220.0);
    for t in transfers {
        fig = fig.panel(
            Panel::new()
                .title(&format!("{} (max |M|/bound = {:.3})", t.name, t.max_ratio))
                .x_log("ω (rad/s)")
                .y_log("magnitude")
                .line_styled(&format!("|{}|", t.name), omega, &t.magnitude, WEIGHT, None)
                .line_styled("1/(|W| |V|)", omega, &t.bound, BOUND, Some("6 3")),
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
        let a = transfers_figure(&ts, &omega, "M");
        assert_eq!(a, transfers_figure(&ts, &omega, "M"));
        assert!(a.starts_with("<svg") && a.trim_end().ends_with("</svg>"));
        assert!(a.contains("u/r (max |M|/bound = 0.500)") && a.contains("e/d"));
    }
}
