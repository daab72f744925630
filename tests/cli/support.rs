//! Helpers for driving the `xytable` binary in tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The built binary under test, with every warning printed where it arises: `make test`
/// runs under the Makefile's `XYTABLE_WARNINGS=brief`, which the tests must not inherit (it
/// moves the expected warnings into one summary per stage, and tests read them).
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xytable"));
    c.env_remove("XYTABLE_WARNINGS");
    c
}

/// Runs `xytable args…` in `dir` and returns its output.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).output().expect("the xytable binary runs")
}

/// The exit code (panics if killed by a signal, which is a bug).
pub fn code(out: &Output) -> i32 {
    out.status.code().expect("exited normally, not by a signal")
}

/// Stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A file of the reference data the tests carry (`tests/fixtures/reference`, with its
/// provenance in `PROVENANCE.md` there); panics naming the path when it is missing.
pub fn reference(rel: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/reference").join(rel);
    assert!(
        path.is_file(),
        "reference file {} is missing (see tests/fixtures/reference/PROVENANCE.md)",
        path.display()
    );
    path
}

/// The repository's examples folder.
pub fn examples(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(rel)
}

/// Reads a JSON file written by the binary.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Asserts a bad-input failure: exit code `expected`, stderr mentions every `needles`, and
/// `output` was not created.
pub fn assert_fails(out: &Output, expected: i32, needles: &[&str], output: &Path) {
    let err = stderr(out);
    assert_eq!(code(out), expected, "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr should mention {n:?}: {err}");
    }
    assert!(!output.exists(), "{} must not exist after a failure", output.display());
}

/// A deterministic broadband sequence in [−0.5, 0.5) (64-bit LCG, Knuth's constants).
pub fn lcg(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 33) as f64 / (1u64 << 31) as f64) - 0.5
        })
        .collect()
}
