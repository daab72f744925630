//! Evaluation of controllers on the nonlinear simulator (thesis sections 4.3 and 5.1.5).
//!
//! - [`metrics`]: RMS and peak tracking error, the error after the start-up, clip counts;
//! - [`verdict`]: the stability verdict of a nonlinear run (bounded response, no growing or
//!   sustained oscillation), from a hold segment appended to the test signal;
//! - [`linear`]: the linearised two-loop system (the simulator's friction-free
//!   linearisation with the controller) and the robust-stability check of a controller
//!   against identified models;
//! - [`margins`]: the least damped closed-loop pole, the second loop's gain, phase and delay
//!   margins, and its robust-stability margin against the cover;
//! - [`case`]: one test case with the first loop alone and with the second loop;
//! - [`checks`]: the linearised and robust checks, each axis' certificate of margins, and
//!   the campaign's verdict over all of them.
//!
//! Like `sim`, this module judges designs; it takes nothing from the design code but the
//! controller itself.

pub mod case;
pub mod checks;
pub mod linear;
pub mod margins;
pub mod metrics;
pub mod verdict;

pub use case::{evaluate_case, CaseEvaluation, EvalOptions, LoopEvaluation};
pub use metrics::AxisMetrics;
pub use verdict::Verdict;
