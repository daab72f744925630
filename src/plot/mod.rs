//! Figures: deterministic SVG drawings of the stages' results and the HTML report page.
//!
//! A figure is drawn from what its stage computed (domain values or the artifact's wire
//! form) and returned as text; the command line writes it through `io::outputs`. Nothing
//! here reads or writes a file, and no stage depends on a figure.

pub mod design;
pub mod eval;
pub mod ident;
pub mod report;
pub mod robustness;
pub mod svg;
