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

/// One record with the camera and two shaft-end encoders at 100 Hz (columns
/// `t,u_x,x_m,enc_r_x,enc_l_x`): the input `lcg(u_seed)`, a common denominator
/// 1 − 1.9q⁻¹ + 0.938q⁻², a numerator per output scaled by `gains`, white noise
/// `lcg(noise_seed + k)` of 1e-3 on the camera and 1e-5 on the encoders.
pub fn write_three_output_record(
    dir: &Path,
    name: &str,
    u_seed: u64,
    noise_seed: u64,
    gains: [f64; 3],
) -> PathBuf {
    use std::fmt::Write as _;
    let n = 4000;
    let u = lcg(u_seed, n);
    let nums = [[0.02, 0.018], [0.03, 0.005], [0.01, 0.025]];
    let mut ys = vec![vec![0.0; n]; 3];
    for ((y, b), g) in ys.iter_mut().zip(&nums).zip(gains) {
        for t in 1..n {
            let (y2, u2) = if t >= 2 { (y[t - 2], u[t - 2]) } else { (0.0, 0.0) };
            y[t] = 1.9 * y[t - 1] - 0.938 * y2 + g * (b[0] * u[t - 1] + b[1] * u2);
        }
    }
    let noise: Vec<Vec<f64>> = (0..3).map(|k| lcg(noise_seed + k, n)).collect();
    let mut text = String::from("t,u_x,x_m,enc_r_x,enc_l_x\n");
    for t in 0..n {
        let _ = write!(text, "{},{}", t as f64 * 0.01, u[t]);
        for (k, sigma) in [1e-3, 1e-5, 1e-5].iter().enumerate() {
            let _ = write!(text, ",{}", ys[k][t] + sigma * noise[k][t]);
        }
        text.push('\n');
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}
