//! The Makefile pipeline: a stage that fails on bad input stops `make` with the stage's
//! message and leaves nothing stale behind it (its own output from an earlier run and
//! everything built from it are removed), and the next run after the fix rebuilds from there.

use std::path::Path;
use std::process::{Command, Output};

/// `make -C <repository> RUNS=… SPECS=… BIN=<binary under test> targets…`, with the binary
/// marked old (`-o`) so that make never tries to rebuild it, and without the flags of an
/// outer make (`make test` runs this suite).
fn make(runs: &Path, specs: &Path, targets: &[&str]) -> Output {
    let bin = env!("CARGO_BIN_EXE_xytable");
    Command::new("make")
        .arg("-C")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .arg("--no-print-directory")
        .arg(format!("RUNS={}", runs.display()))
        .arg(format!("SPECS={}", specs.display()))
        .arg(format!("BIN={bin}"))
        .args(["-o", bin])
        .args(targets)
        .env_remove("MAKEFLAGS")
        .env_remove("MFLAGS")
        .env_remove("MAKELEVEL")
        .output()
        .expect("make runs")
}

#[test]
fn a_failed_stage_stops_make_and_leaves_nothing_stale() {
    let dir = tempfile::tempdir().unwrap();
    let (runs, specs) = (dir.path().join("runs"), dir.path().join("specs"));
    std::fs::create_dir_all(&specs).unwrap();
    let spec = specs.join("weights-x.json");
    let good = std::fs::read_to_string(crate::support::examples("weights-x.json")).unwrap();
    std::fs::write(&spec, &good).unwrap();
    let it1 = runs.join("iteration1");
    let controller = it1.join("controller_x.json");
    let target = controller.to_str().unwrap().to_owned();

    // The x chain of iteration 1 up to the reduced controller.
    let out = make(&runs, &specs, &[&target]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(controller.is_file());
    // What later steps built from it: the evaluation, its plots, iteration 2, the report.
    let built_from = [
        it1.join("eval.json"),
        it1.join("plots/a.svg"),
        runs.join("iteration2/controller_x.json"),
        runs.join("report.html"),
    ];
    for p in &built_from {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, "built from the earlier run").unwrap();
    }

    // A spec with an unstable We: weights fails with its message and exit code 2.
    std::fs::write(&spec, good.replace("(s+60)/(s+1.5)", "(s+60)/(s-1.5)")).unwrap();
    let out = make(&runs, &specs, &[&target]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("weights-x.json: .We") && err.contains("unstable"), "{err}");
    // Upstream of the failed stage is kept; the stage's old output and everything after it
    // are gone.
    assert!(it1.join("bound_x.json").is_file());
    assert!(it1.join("models-x").is_dir());
    for stale in ["weights_x.json", "weights_x.svg", "design_x.json", "design_x.svg"] {
        assert!(!it1.join(stale).exists(), "{stale} left behind");
    }
    assert!(!controller.exists());
    assert!(!it1.join("plots").exists() && !runs.join("iteration2").exists());
    for p in &built_from {
        assert!(!p.exists(), "{} left behind", p.display());
    }

    // Fixed, the next run rebuilds from the weights on, without identifying again.
    std::fs::write(&spec, &good).unwrap();
    let out = make(&runs, &specs, &[&target]);
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(controller.is_file());
    assert!(log.contains(" weights ") && !log.contains(" identify "), "{log}");
}
