//! The integration-test binary: drives the real `xytable` binary on small inputs in a
//! temporary directory and reads back what it writes (one module per subcommand).

mod reduce;
mod analyze;
mod schemas;
mod c2d;
mod simulate;
mod identify;
mod support;
mod weights;
