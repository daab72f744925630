//! Helpers shared by the unit tests: seeded generators for test data and the reader of the
//! reference data in `tests/fixtures/reference` (provenance in its PROVENANCE.md). The
//! integration tests have their own, `tests/cli/support.rs`, since they see only the
//! public interface; the synthetic bound of the weights tests is one file both compile.

use crate::linalg::Mat;
use crate::lti::{StateSpace, TimeBase};

/// The synthetic bound the weights tests fit to, shared with the integration tests (the
/// one file both suites compile).
#[path = "../tests/cli/synthetic_bound.rs"]
pub(crate) mod synthetic_bound;

/// SplitMix64 (Steele, Lea, Flood 2014): a small deterministic generator for test data.
pub(crate) struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [−1, 1).
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    /// An r × c matrix of [`Self::uniform`] entries, column by column.
    pub(crate) fn matrix(&mut self, r: usize, c: usize) -> Mat {
        Mat::from_fn(r, c, |_, _| self.uniform())
    }
    /// A random orthogonal matrix (Q factor of a random matrix).
    pub(crate) fn orthogonal(&mut self, n: usize) -> Mat {
        self.matrix(n, n).qr().q()
    }
}

/// Knuth's MMIX linear congruential generator, centred: a deterministic broadband signal
/// uniform in [−0.5, 0.5).
pub(crate) struct Lcg(pub u64);

impl Lcg {
    /// The next sample in [−0.5, 0.5).
    pub(crate) fn next_centred(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 33) as f64 / (1u64 << 31) as f64) - 0.5
    }
}

/// `n` samples of [`Lcg`] from `seed`.
pub(crate) fn lcg(seed: u64, n: usize) -> Vec<f64> {
    let mut g = Lcg(seed);
    (0..n).map(|_| g.next_centred()).collect()
}

/// The text of `tests/fixtures/reference/<rel>`, or a panic naming its path.
pub(crate) fn reference_text(rel: &str) -> String {
    let path = format!("{}/tests/fixtures/reference/{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The JSON of `tests/fixtures/reference/<rel>`, or a panic naming its path.
pub(crate) fn reference_json(rel: &str) -> serde_json::Value {
    serde_json::from_str(&reference_text(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// A matrix stored by rows in the reference layout (`[[a11, a12, …], …]`; `[]` is 0 × 0).
pub(crate) fn reference_matrix(v: &serde_json::Value) -> Mat {
    let rows = v.as_array().unwrap_or_else(|| panic!("expected a matrix by rows, found {v}"));
    let cols = rows.first().map_or(0, |r| r.as_array().unwrap().len());
    Mat::from_fn(rows.len(), cols, |i, j| rows[i][j].as_f64().unwrap())
}

/// The system `{"A", "B", "C", "D", "dt"}` of a reference file's JSON (`dt` null or absent:
/// continuous time).
pub(crate) fn reference_system_of(v: &serde_json::Value) -> StateSpace {
    let time = match v["dt"].as_f64() {
        None => TimeBase::Continuous,
        Some(dt) => TimeBase::Discrete { dt },
    };
    let m = |k: &str| reference_matrix(&v[k]);
    StateSpace::new(m("A"), m("B"), m("C"), m("D"), time).unwrap()
}

/// The system stored in `tests/fixtures/reference/<rel>` (see [`reference_system_of`]).
pub(crate) fn reference_system(rel: &str) -> StateSpace {
    reference_system_of(&reference_json(rel))
}
