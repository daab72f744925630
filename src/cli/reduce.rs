//! `xytable reduce` (in progress).
