//! `xytable simulate` (in progress).
