//! Controller reduction: Schur balanced truncation (in progress).
