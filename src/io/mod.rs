//! Files: artifacts (JSON with an envelope), time series (CSV), provenance and atomic writes.
//!
//! This is the only module that knows serde, file formats and paths. Wire types (what is in
//! the file) are separate from domain types (what the algorithms use) and convert with
//! validation, so that a bad file is reported with its file name, field path and value.

pub mod analysis;
pub mod artifact;
pub mod bound;
pub mod consistency;
pub mod design;
pub mod lti_artifact;
pub mod model;
pub mod outputs;
pub mod perturbations;
pub mod report;
pub mod robustness;
pub mod statespace;
pub mod timeseries;
pub mod weights;

pub use artifact::{read_artifact, write_json_atomic, write_text_atomic, Provenance};
pub mod campaign;
pub mod controller;
pub mod eval;
pub mod friction;
pub mod plant;
pub mod run;
