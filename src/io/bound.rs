//! The `bound` artifact (in progress).
