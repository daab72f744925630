//! `xytable identify` (in progress).
