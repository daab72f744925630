//! `xytable weights` (in progress).
