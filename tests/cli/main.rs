//! The integration-test binary: drives the real `xytable` binary on small inputs in a
//! temporary directory and reads back what it writes (one module per subcommand).

mod analyze;
mod bound_channels;
mod c2d;
mod catalogue;
mod catalogue_trust;
mod determinism;
mod evaluate;
mod export;
mod friction;
mod identify;
mod multi_measurement;
mod pipeline;
mod plant;
mod reduce;
mod robustness;
mod schemas;
mod simulate;
mod support;
mod synthesize;
mod synthesize_xy;
mod synthetic_bound;
mod weights;
