//! The figures of `xytable identify` (thesis Fig. 5.3b: a model with its error bound) and
//! `xytable bound` (Fig. 5.5c: the nominal model and the cover), drawn from the artifacts'
//! wire form as deterministic SVG text.

use crate::error::InputError;
use crate::io::bound::BoundWire;
use crate::io::model::{ComplexWire, ModelWire};
use crate::plot::svg::{Figure, Panel};

/// Fig. 5.3b of the thesis for one model: |Ĝn|, |Ĝl|, the bound Δn and Δl = Δn + bias (+ the
/// realisation spread, `identify --realisation-spread`), on a log–log Bode magnitude panel (SVG
/// text, deterministic).
pub fn model_figure(m: &ModelWire, title: &str) -> Result<String, InputError> {
    let g = &m.grid;
    let w = &g.omega_rad_s;
    let mag = |c: &ComplexWire, f: &str| -> Result<Vec<f64>, InputError> {
        Ok(c.to_values(f)?.iter().map(|v| v.norm()).collect())
    };
    let panel = Panel::new()
        .title("high- and low-order model and error bound")
        .x_log("ω (rad/s)")
        .y_log("magnitude")
        .line_styled("|Ĝn| (ARX)", w, &mag(&g.g_high, ".grid.g_high")?, "#7f7f7f", None)
        .line_styled("|Ĝl| (low order)", w, &mag(&g.g_low, ".grid.g_low")?, "#1f77b4", None)
        .line_styled("Δn (3σ)", w, &g.delta_n, "#d62728", Some("6 3"))
        .line_styled(
            if g.realisation_spread.is_some() {
                "Δn + |Ĝn − Ĝl| + realisation spread"
            } else {
                "Δn + |Ĝn − Ĝl|"
            },
            w,
            &g.delta_low,
            "#ff7f0e",
            Some("2 2"),
        );
    Ok(Figure::new(title).panel(panel).to_svg())
}

/// Fig. 5.5c of the thesis: the nominal model's magnitude and the cover ΔG,max (with and
/// without the bias parts), log–log (SVG text, deterministic).
pub fn bound_figure(b: &BoundWire, title: &str) -> Result<String, InputError> {
    let w = &b.omega_rad_s;
    let g: Vec<f64> =
        b.nominal_response.to_values(".nominal_response")?.iter().map(|c| c.norm()).collect();
    let panel = Panel::new()
        .title(&format!("nominal model {} and cover", b.nominal_file))
        .x_log("ω (rad/s)")
        .y_log("magnitude")
        .line_styled("|Ĝnom|", w, &g, "#1f77b4", None)
        .line_styled("ΔG,max", w, &b.cover, "#d62728", None)
        .line_styled("ΔG,max (variance only)", w, &b.cover_variance_only, "#ff7f0e", Some("6 3"));
    Ok(Figure::new(title).panel(panel).to_svg())
}
