//! xytable: identification for robust control of a flexible XY-table.
//!
//! The crate follows the thesis' loop (simulate → identify → bound → weights → synthesize →
//! reduce → evaluate); each stage is a module and a subcommand. Dependencies point one way:
//! `cli → plot → io → {sim, ident, synth, reduce, eval} → control → lti → linalg → faer /
//! nalgebra` (see ARCHITECTURE.md).
#![warn(missing_docs)]

pub mod cli;
pub mod control;
pub mod error;
mod error_map;
pub mod eval;
pub mod ident;
pub mod io;
pub mod linalg;
pub mod lti;
pub mod plot;
pub mod reduce;
pub mod sim;
pub mod synth;
#[cfg(test)]
pub(crate) mod test_support;

pub use error::{Error, InputError};
