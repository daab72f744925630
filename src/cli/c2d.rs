//! `xytable c2d` (in progress).
