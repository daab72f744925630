//! H∞ synthesis: weights, generalized plant, γ-iteration (in progress).
