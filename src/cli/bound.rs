//! `xytable bound` (in progress).
