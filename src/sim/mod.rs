//! The nonlinear XY-table simulator (in progress).
