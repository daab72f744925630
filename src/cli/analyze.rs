//! `xytable analyze` (in progress).
