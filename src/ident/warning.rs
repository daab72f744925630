//! What identification warns of: [`IdentWarning`], with the numbers that decided and advice
//! that names the options by [`OptionNames`] (the library's words, or a caller's spelling).

/// How the options a warning's advice names are spelled: the library names the quantity
/// ([`OptionNames::LIBRARY`]); a command line passes its flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OptionNames {
    /// The ARX orders na and nb.
    pub arx_orders: &'static str,
    /// The low-order model's order.
    pub order: &'static str,
    /// The automatic choice of that order.
    pub auto_order: &'static str,
    /// No decimation (a factor of 1).
    pub no_decimation: &'static str,
}

impl OptionNames {
    /// The options by the quantities they set.
    pub const LIBRARY: OptionNames = OptionNames {
        arx_orders: "the ARX orders na/nb",
        order: "order",
        auto_order: "the automatic order selection",
        no_decimation: "a decimation factor of 1",
    };
}

/// A warning on an identified model: printed, and recorded in the artifact's `warnings`.
#[derive(Debug, Clone, PartialEq)]
pub enum IdentWarning {
    /// The low-order model fits a record far worse than the high-order ARX model
    /// ([`crate::ident::POOR_FIT_POINTS`]).
    PoorLowOrderFit {
        /// The low-order model's order.
        order: usize,
        /// Which record (`estimation`, `validation`).
        data: &'static str,
        /// Its NRMSE fit, %.
        low_fit_percent: f64,
        /// The ARX model's NRMSE fit, %.
        high_fit_percent: f64,
    },
    /// The high-order ARX model has a pole outside the unit circle.
    UnstableArx {
        /// |z| of the pole.
        modulus: f64,
        /// Its frequency, rad/s.
        omega: f64,
        /// The pole lies above the anti-alias filter's cut-off of decimated data.
        above_cutoff: bool,
    },
    /// No order up to `max_order` meets the automatic selection's criteria (the share of the
    /// grid within the bound and the fit's distance to the best, `ident::AUTO_COVERAGE` and
    /// `ident::AUTO_FIT_POINTS`): `chosen` is kept, the closest.
    AutoOrderUnmet {
        /// The highest order tried.
        max_order: usize,
        /// The order kept.
        chosen: usize,
        /// The share of the grid the low-order model had to keep within the bound.
        coverage: f64,
        /// How far (NRMSE points) its fit could be from the best.
        fit_points: f64,
    },
    /// The output-error reduction reached the stability margin.
    StabilityMargin {
        /// The low-order model's order.
        order: usize,
        /// Why the iteration stopped.
        reason: String,
        /// The largest |z| of its poles.
        max_pole_modulus: f64,
    },
    /// Any other warning, in words.
    Note(String),
}

impl From<String> for IdentWarning {
    fn from(text: String) -> Self {
        IdentWarning::Note(text)
    }
}

impl IdentWarning {
    /// The warning with its advice naming the options as `names` spells them.
    pub fn text(&self, names: &OptionNames) -> String {
        let OptionNames { arx_orders, order: order_name, auto_order, no_decimation } = *names;
        match self {
            IdentWarning::PoorLowOrderFit { order, data, low_fit_percent, high_fit_percent } => {
                format!(
                    "the low-order model (order {order}) fits the {data} data far worse than the high-order ARX model: {low_fit_percent:.1} % against {high_fit_percent:.1} % (NRMSE fit): the order leaves out dynamics the data show (lightly damped modes?); try a higher {order_name} or {auto_order}"
                )
            }
            IdentWarning::UnstableArx { modulus, omega, above_cutoff } => format!(
                "the high-order ARX model is unstable: a pole at |z| = {modulus:.4} (ω = {omega:.3} rad/s{}) is outside the unit circle, so its simulation diverges and its fit figures (estimation_high, validation_high: from the initial state that fits the record best) do not validate it; {}",
                if *above_cutoff { ", above the anti-alias filter's cut-off, where the decimated data carry no excitation" } else { "" },
                if *above_cutoff {
                    format!("lower {arx_orders} or use {no_decimation}")
                } else {
                    format!("a record that ends in a resonance it does not resolve, or feedback (closed-loop data of an unstable plant): record longer, or lower {arx_orders}")
                }
            ),
            IdentWarning::AutoOrderUnmet { max_order, chosen, coverage, fit_points } => format!(
                "{auto_order}: no order up to {max_order} keeps the low-order model within the 3σ bound of the ARX model at {:.0} % of the grid with a fit within {fit_points} points of the best; order {chosen} is kept, the one closest to it (the candidates are in the artifact's order_selection)",
                100.0 * coverage
            ),
            IdentWarning::StabilityMargin { order, reason, max_pole_modulus } => format!(
                "the output-error reduction to order {order} reached the stability margin: {reason}; the low-order model keeps a pole at |z| = {max_pole_modulus:.8} (try another {order_name}, {auto_order}, or a longer record)"
            ),
            IdentWarning::Note(text) => text.clone(),
        }
    }
}

impl std::fmt::Display for IdentWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text(&OptionNames::LIBRARY))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A command line's spelling replaces the library's names and nothing else.
    #[test]
    fn advice_names_the_options_as_the_caller_spells_them() {
        let flags = OptionNames {
            arx_orders: "--na/--nb",
            order: "--order",
            auto_order: "--order auto",
            no_decimation: "--decimate 1",
        };
        let w = IdentWarning::UnstableArx { modulus: 1.2, omega: 3.0, above_cutoff: true };
        assert!(w.text(&flags).ends_with("lower --na/--nb or use --decimate 1"));
        assert!(w
            .to_string()
            .ends_with("lower the ARX orders na/nb or use a decimation factor of 1"));
        let w = IdentWarning::AutoOrderUnmet {
            max_order: 8,
            chosen: 4,
            coverage: crate::ident::AUTO_COVERAGE,
            fit_points: crate::ident::AUTO_FIT_POINTS,
        };
        assert!(w.text(&flags).starts_with("--order auto: no order up to 8"));
        assert!(!w.to_string().contains("--"));
        assert_eq!(IdentWarning::from("a note".to_string()).text(&flags), "a note");
    }
}
