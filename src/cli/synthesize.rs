//! `xytable synthesize` (in progress).
