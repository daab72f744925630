//! `xytable summary`: one line per evaluation (`eval.json`) — whether every check passed,
//! the improvement ranges per axis and signal, the least damping, the smallest delay
//! margin, the positioning at rest — as a Markdown table on stdout and, with `-o`, in a
//! file. `make robustness` tabulates the plant family with it; every pipeline target ends
//! with it.

use crate::cli::Context;
use crate::error::{Error, InputError, Result};
use crate::io::artifact::read_bytes;
use crate::io::outputs::{write_stdout, Outputs};
use clap::Args;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Arguments of `xytable summary`.
#[derive(Debug, Args)]
pub struct SummaryArgs {
    /// Evaluations (kind `eval`), e.g. `runs/family/*/iteration1/eval.json`.
    #[arg(required = true, value_name = "EVAL.json")]
    pub evals: Vec<PathBuf>,
    /// Label of each row: the name of the folder `up` levels above the file (1: the
    /// iteration's folder, 2: the plant's in `runs/family/<plant>/iteration1/eval.json`).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub up: usize,
    /// List an evaluation that does not exist as a failed row (the pipeline stopped before
    /// `evaluate`) instead of refusing it.
    #[arg(long)]
    pub allow_missing: bool,
    /// Also write the table to this Markdown file.
    #[arg(short = 'o', long = "output", value_name = "FILE.md")]
    pub output: Option<PathBuf>,
    /// The closing summary of a pipeline target instead of the one-line table: per
    /// evaluation the RMS table per axis and signal, the improvement ranges, the stability
    /// and margin verdicts and the controllers (what `make iteration1` ends with).
    #[arg(long)]
    pub detail: bool,
}

fn label(p: &Path, up: usize) -> String {
    let mut q = p.parent();
    for _ in 1..up {
        q = q.and_then(Path::parent);
    }
    q.and_then(Path::file_name)
        .map_or_else(|| p.display().to_string(), |s| s.to_string_lossy().into_owned())
}

fn range(v: &Value, axis: &str, signal: &str) -> String {
    let s = v["summary"].as_array().and_then(|a| {
        a.iter().find(|x| x["axis"] == axis).and_then(|x| {
            x["signals"].as_array().and_then(|ss| ss.iter().find(|s| s["signal"] == signal))
        })
    });
    match s {
        Some(s) => match (s["min_improvement"].as_f64(), s["max_improvement"].as_f64()) {
            (Some(a), Some(b)) if a.is_finite() => format!("{a:.1}–{b:.1}×"),
            _ => "–".into(),
        },
        None => "–".into(),
    }
}

fn cert(v: &Value, axis: &str, field: &str, digits: usize) -> String {
    v["certificates"]
        .as_array()
        .and_then(|a| a.iter().find(|c| c["axis"] == axis))
        .and_then(|c| c[field].as_f64())
        .map_or("–".into(), |x| format!("{x:.digits$}"))
}

fn rest_excess_mm(v: &Value, axis: &str) -> String {
    let m = v["summary"]
        .as_array()
        .and_then(|a| a.iter().find(|x| x["axis"] == axis))
        .and_then(|x| x["signals"].as_array())
        .map(|ss| {
            ss.iter()
                .filter(|s| s["held_cases"].as_u64().unwrap_or(0) > 0)
                .filter_map(|s| s["max_rest_error_excess_m"].as_f64())
                .fold(f64::NEG_INFINITY, f64::max)
        });
    match m {
        Some(x) if x.is_finite() => format!("{:+.2}", 1e3 * x),
        _ => "–".into(),
    }
}

/// The Markdown table of the evaluations.
pub fn table(rows: &[(String, Value)]) -> String {
    let mut t = String::from(
        "| | checks | x sine | x sweep | y sine | y sweep | ζ min x | ζ min y | delay margin x / y (samples) | y held at rest, excess (mm) | failures |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (name, v) in rows {
        if v.is_null() {
            t.push_str(&format!(
                "| {name} | FAIL | | | | | | | | | no eval.json: the pipeline stopped before evaluate |\n"
            ));
            continue;
        }
        let pass = v["all_checks_passed"].as_bool().unwrap_or(false);
        let mut failures: Vec<String> = Vec::new();
        for (what, key) in [
            ("unstable runs", "unstable_cases"),
            ("linear failures", "linear_failures"),
            ("robust failures", "robust_failures"),
            (
                "first loop alone linearly unstable (outside the method's premise)",
                "first_loop_linear_failures",
            ),
        ] {
            let n = v[key].as_array().map_or(0, Vec::len);
            if n > 0 {
                failures.push(format!("{n} {what}"));
            }
        }
        let certs: usize = v["certificates"]
            .as_array()
            .map_or(0, |a| a.iter().map(|c| c["failures"].as_array().map_or(0, Vec::len)).sum());
        if certs > 0 {
            failures.push(format!("{certs} margins"));
        }
        let fll = v["first_loop_linear_failures"].as_array().map_or(0, Vec::len);
        if fll > 0 {
            failures.insert(0, format!("first loop alone linearly unstable at {fll} points"));
        }
        let fl = v["first_loop_unstable_cases"].as_array().map_or(0, Vec::len);
        if fl > 0 {
            failures.push(format!("(first loop alone: {fl} unstable runs)"));
        }
        t.push_str(&format!(
            "| {name} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {} |\n",
            if pass { "pass" } else { "FAIL" },
            range(v, "x", "sine"),
            range(v, "x", "sweep"),
            range(v, "y", "sine"),
            range(v, "y", "sweep"),
            cert(v, "x", "min_damping", 4),
            cert(v, "y", "min_damping", 4),
            cert(v, "x", "min_delay_margin_samples", 1),
            cert(v, "y", "min_delay_margin_samples", 1),
            rest_excess_mm(v, "y"),
            if failures.is_empty() { "–".to_string() } else { failures.join(", ") },
        ));
    }
    t
}

fn f(v: &Value, key: &str) -> Option<f64> {
    v[key].as_f64()
}

fn len(v: &Value, key: &str) -> usize {
    v[key].as_array().map_or(0, Vec::len)
}

/// The closing summary of one evaluation (Markdown): what a pipeline target ends with.
pub fn closing(name: &str, path: &Path, v: &Value) -> String {
    let mut t = String::new();
    let pass = v["all_checks_passed"].as_bool().unwrap_or(false);
    t.push_str(&format!(
        "## {name}: {} ({})\n\n",
        if pass { "every check passed" } else { "CHECKS FAILED" },
        path.display()
    ));
    t.push_str(
        "| axis | signal | first loop, max RMS (mm) | two loops, max RMS (mm) | improvement per case | worst case |\n|---|---|---|---|---|---|\n",
    );
    for axis in v["summary"].as_array().into_iter().flatten() {
        let a = axis["axis"].as_str().unwrap_or("?");
        for s in axis["signals"].as_array().into_iter().flatten() {
            let held = s["held_cases"].as_u64().unwrap_or(0);
            let range = match (f(s, "min_improvement"), f(s, "max_improvement")) {
                (Some(lo), Some(hi)) if lo.is_finite() => format!("{lo:.1}–{hi:.1}×"),
                _ => "–".into(),
            };
            let range = if held > 0 {
                format!(
                    "{range} ({held} held cases: at rest ≤ {:.2} mm)",
                    1e3 * f(s, "max_rest_error_two_loop_m").unwrap_or(f64::NAN)
                )
            } else {
                range
            };
            t.push_str(&format!(
                "| {a} | {} | {:.2} | {:.2} | {range} | {} |\n",
                s["signal"].as_str().unwrap_or("?"),
                1e3 * f(s, "max_first_loop_rms_m").unwrap_or(f64::NAN),
                1e3 * f(s, "max_two_loop_rms_m").unwrap_or(f64::NAN),
                s["worst_case"].as_str().unwrap_or(""),
            ));
        }
    }
    let runs = len(v, "cases") + len(v, "stability_cases");
    let unstable = len(v, "unstable_cases");
    let linear = len(v, "linear");
    let models = len(v, "robust");
    t.push_str(&format!(
        "\n- stability: {} of {runs} simulated runs stable ({} tests, {} stability runs); {} of {linear} linearised friction-free points stable; {}\n",
        runs.saturating_sub(unstable),
        len(v, "cases"),
        len(v, "stability_cases"),
        linear.saturating_sub(len(v, "linear_failures")),
        if models == 0 {
            "no robust check (no --model)".to_string()
        } else {
            format!(
                "stable with {} of the {models} identified models",
                models.saturating_sub(len(v, "robust_failures"))
            )
        }
    ));
    for c in v["certificates"].as_array().into_iter().flatten() {
        let fails = c["failures"].as_array().map_or(0, Vec::len);
        t.push_str(&format!(
            "- margins {}: {} — least damping ζ {:.4} (≥ {}) at {}; {}; robust margin {:.2}\n",
            c["axis"].as_str().unwrap_or("?"),
            if fails == 0 { "pass".to_string() } else { format!("{fails} FAIL") },
            f(c, "min_damping").unwrap_or(f64::NAN),
            f(c, "required_damping").unwrap_or(f64::NAN),
            c["min_damping_at"].as_str().unwrap_or("?"),
            match f(c, "min_delay_margin_samples") {
                Some(dm) => format!(
                    "delay margin {dm:.1} samples (≥ {}) at {}",
                    f(c, "required_delay_margin_samples").unwrap_or(f64::NAN),
                    c["min_delay_margin_at"].as_str().unwrap_or("?")
                ),
                // No gain crossover at any point: |L| < 1, a delay cannot destabilise it.
                None => "no gain crossover (|L| < 1 at every point: no delay limit)".to_string(),
            },
            f(c, "robust_margin").unwrap_or(f64::NAN),
        ));
    }
    let ctrl: Vec<String> = v["controllers"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|c| {
            let kept = c["kept_from_iteration"]
                .as_u64()
                .map_or(String::new(), |k| format!(", kept from iteration {k}"));
            format!(
                "{} {} states, closed-loop γ {:.4}{kept}",
                c["axis"].as_str().unwrap_or("?"),
                c["order"].as_u64().unwrap_or(0),
                f(c, "gamma").unwrap_or(f64::NAN)
            )
        })
        .collect();
    if !ctrl.is_empty() {
        t.push_str(&format!("- controllers: {}\n", ctrl.join("; ")));
    }
    if !pass {
        let mut what = Vec::new();
        for (label, key) in [
            ("unstable runs", "unstable_cases"),
            ("linearised failures", "linear_failures"),
            ("robust failures", "robust_failures"),
            (
                "first loop alone linearly unstable (outside the method's premise)",
                "first_loop_linear_failures",
            ),
        ] {
            let list: Vec<&str> =
                v[key].as_array().into_iter().flatten().filter_map(Value::as_str).collect();
            if !list.is_empty() {
                what.push(format!("{label}: {}", list.join(", ")));
            }
        }
        if !what.is_empty() {
            t.push_str(&format!("- failed: {}\n", what.join("; ")));
        }
    }
    t
}

/// Runs `xytable summary`.
pub fn run(args: SummaryArgs, _ctx: &Context) -> Result<()> {
    let mut out = Outputs::new().input("EVAL", &args.evals).output("-o", &args.output).check()?;
    let mut rows = Vec::new();
    for p in &args.evals {
        if args.allow_missing && !p.exists() {
            rows.push((label(p, args.up), Value::Null));
            continue;
        }
        let bytes = read_bytes(p)?;
        let v: Value = serde_json::from_slice(&bytes)
            .map_err(|e| Error::from(InputError::new(format!("not JSON: {e}")).in_file(p)))?;
        if v["kind"] != "eval" {
            return Err(InputError::new(format!("expected kind \"eval\", found {}", v["kind"]))
                .field(".kind")
                .in_file(p)
                .into());
        }
        rows.push((label(p, args.up), v));
    }
    let t = if args.detail {
        rows.iter()
            .zip(&args.evals)
            .map(|((name, v), p)| {
                if v.is_null() {
                    format!(
                        "## {name}: no eval.json ({}): the pipeline stopped before evaluate\n",
                        p.display()
                    )
                } else {
                    closing(name, p, v)
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    } else {
        table(&rows)
    };
    if let Some(o) = &args.output {
        out.text(o, t.clone());
        out.commit()?;
    }
    write_stdout(t.as_bytes())?;
    if !args.detail {
        // The verdict over the table, on stderr (stdout is the file's table).
        let passed =
            rows.iter().filter(|(_, v)| v["all_checks_passed"].as_bool() == Some(true)).count();
        crate::cli::eprint_line(&format!("{passed} of {} pass every check", rows.len()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closing_summary_gives_the_rms_table_the_verdicts_and_a_kept_controller() {
        let v = serde_json::json!({
            "all_checks_passed": false,
            "summary": [{"axis": "x", "signals": [{
                "signal": "sine", "held_cases": 0, "min_improvement": 19.2,
                "max_improvement": 35.6, "max_first_loop_rms_m": 0.0825,
                "max_two_loop_rms_m": 0.00426, "worst_case": "x-k4.6-y0.25-sine"}]}],
            "cases": [{}, {}], "stability_cases": [{}], "unstable_cases": ["x-k4.6-y0.25-sine"],
            "linear": [{}, {}], "linear_failures": [], "robust": [{}], "robust_failures": [],
            "first_loop_linear_failures": ["x k = 4600 N/m, y = 0.25 m"],
            "certificates": [{"axis": "x", "failures": [], "min_damping": 0.0208,
                "required_damping": 0.02, "min_damping_at": "k = 4.6 kN/m",
                "min_delay_margin_samples": 12.1, "required_delay_margin_samples": 1,
                "min_delay_margin_at": "k = 4.6 kN/m", "robust_margin": 2.64}],
            "controllers": [{"axis": "x", "order": 9, "gamma": 1.079, "kept_from_iteration": 1}]
        });
        let t = closing("iteration2", Path::new("runs/iteration2/eval.json"), &v);
        assert!(t.starts_with("## iteration2: CHECKS FAILED (runs/iteration2/eval.json)"), "{t}");
        assert!(t.contains("| x | sine | 82.50 | 4.26 | 19.2–35.6× | x-k4.6-y0.25-sine |"), "{t}");
        assert!(t.contains("2 of 3 simulated runs stable"), "{t}");
        assert!(t.contains("2 of 2 linearised friction-free points stable"), "{t}");
        assert!(t.contains("stable with 1 of the 1 identified models"), "{t}");
        assert!(t.contains("margins x: pass — least damping ζ 0.0208 (≥ 0.02)"), "{t}");
        assert!(t.contains("x 9 states, closed-loop γ 1.0790, kept from iteration 1"), "{t}");
        assert!(t.contains("unstable runs: x-k4.6-y0.25-sine"), "{t}");
        assert!(t.contains("first loop alone linearly unstable"), "{t}");
    }
}
