//! `xytable report runs/iteration1/eval.json runs/iteration2/eval.json … -o runs/report.html`:
//! one self-contained HTML page comparing the iterations (see `io::report`). The figures of
//! an iteration are the SVG files beside its eval file: `weights_{x,y}.svg` and
//! `design_{x,y}.svg`, then `plots/*.svg` (evaluate's `--plots`), each captioned with what it
//! shows; one that should be there and is not is shown as missing (`make report-check`).

use crate::cli::Context;
use crate::error::{InputError, Result};
use crate::io::artifact::{read_bytes, sha256_hex};
use crate::io::outputs::Outputs;
use crate::io::report::read_eval_view;
use crate::plot::report::{report_html, ReportIteration};
use std::path::{Path, PathBuf};

/// Arguments of `xytable report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The eval artifacts (kind `eval`), one per iteration, in iteration order.
    #[arg(required = true, value_name = "EVAL.json")]
    pub evals: Vec<PathBuf>,
    /// Output HTML file.
    #[arg(short = 'o', long = "output", value_name = "report.html")]
    pub output: PathBuf,
}

/// The SVG figures beside an eval file, in name order: `weights_{x,y}.svg` and
/// `design_{x,y}.svg` (expected where their JSON is there), and `plots/*.svg` (every figure
/// `evaluate --plots` writes expected when the folder is there). An expected figure that is
/// not there is `None`.
fn figures_beside(eval: &Path) -> Result<Vec<(String, Option<String>)>> {
    let dir = eval.parent().unwrap_or(Path::new("."));
    let mut files: Vec<(PathBuf, bool)> = Vec::new();
    for stage in ["weights", "design"] {
        for axis in ["x", "y"] {
            let p = dir.join(format!("{stage}_{axis}.svg"));
            let expected = dir.join(format!("{stage}_{axis}.json")).is_file();
            if p.is_file() || expected {
                files.push((p, expected));
            }
        }
    }
    let plots = dir.join("plots");
    if plots.is_dir() {
        let mut found: Vec<PathBuf> = std::fs::read_dir(&plots)
            .map_err(|e| crate::Error::Io { path: plots.clone(), source: e })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "svg"))
            .collect();
        for name in crate::plot::eval::FIGURE_NAMES {
            let p = plots.join(name);
            if !found.contains(&p) {
                found.push(p);
            }
        }
        found.sort();
        files.extend(found.into_iter().map(|p| (p, true)));
    }
    files
        .into_iter()
        .map(|(p, _)| {
            if !p.is_file() {
                return Ok((p.display().to_string(), None));
            }
            let bytes = read_bytes(&p)?;
            let text = String::from_utf8(bytes).map_err(|e| {
                crate::Error::from(InputError::new(format!("not UTF-8 text: {e}")).in_file(&p))
            })?;
            Ok((p.display().to_string(), Some(text)))
        })
        .collect()
}

/// Two evaluations of the same iteration (e.g. `make friction-compare`: iteration 1 with
/// the thesis' and with the identified friction compensation) are told apart by the run
/// folder above their iteration folder, "Iteration 1 (runs/friction-thesis)", or by their
/// path when there is none; evaluations of one run folder (`make report-mm`: iteration 1 and
/// iteration 1 with several measurements) by their own folder, "Iteration 1
/// (runs/iteration1-mm)".
fn disambiguate_labels(iterations: &mut [ReportIteration], paths: &[PathBuf]) {
    let labels: Vec<String> = iterations.iter().map(|it| it.label.clone()).collect();
    for (it, label) in iterations.iter_mut().zip(disambiguated(&labels, paths)) {
        it.label = label;
    }
}

/// The labels of [`disambiguate_labels`].
fn disambiguated(labels: &[String], paths: &[PathBuf]) -> Vec<String> {
    let folder = |path: &Path, up: usize| -> String {
        let mut p = path;
        for _ in 0..up {
            match p.parent().filter(|q| !q.as_os_str().is_empty()) {
                Some(q) => p = q,
                None => return path.display().to_string(),
            }
        }
        p.display().to_string()
    };
    let runs: Vec<String> = paths.iter().map(|p| folder(p, 2)).collect();
    (0..labels.len())
        .map(|i| {
            let same: Vec<usize> = (0..labels.len()).filter(|&j| labels[j] == labels[i]).collect();
            if same.len() < 2 {
                return labels[i].clone();
            }
            let unique = same.iter().all(|&j| j == i || runs[j] != runs[i]);
            let at = if unique { runs[i].clone() } else { folder(&paths[i], 1) };
            format!("{} ({at})", labels[i])
        })
        .collect()
}

/// Runs `xytable report`.
pub fn run(args: ReportArgs, _ctx: &Context) -> Result<()> {
    let mut out = Outputs::new().input("EVAL", &args.evals).output("-o", &args.output).check()?;
    let mut iterations = Vec::with_capacity(args.evals.len());
    for (k, path) in args.evals.iter().enumerate() {
        let (eval, bytes) = read_eval_view(path)?;
        let n = eval.controllers.iter().map(|c| c.iteration).max().unwrap_or(k as u32 + 1);
        iterations.push(ReportIteration {
            label: format!("Iteration {n}"),
            source: path.display().to_string(),
            sha256: sha256_hex(&bytes),
            eval,
            figures: figures_beside(path)?,
        });
    }
    disambiguate_labels(&mut iterations, &args.evals);
    for it in &iterations {
        let figures: Vec<PathBuf> =
            it.figures.iter().filter(|(_, t)| t.is_some()).map(|(p, _)| PathBuf::from(p)).collect();
        out.add_input("a figure beside EVAL", &figures);
    }
    out.text(&args.output, report_html(&iterations));
    out.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluations_of_one_iteration_are_told_apart_by_the_folder_that_differs() {
        let l = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let p = |v: &[&str]| v.iter().map(PathBuf::from).collect::<Vec<_>>();
        let one = l(&["Iteration 1", "Iteration 1"]);
        // Two run folders (make friction-compare).
        let runs = p(&["runs/friction-thesis/iteration1/eval.json", "runs/iteration1/eval.json"]);
        assert_eq!(
            disambiguated(&one, &runs),
            l(&["Iteration 1 (runs/friction-thesis)", "Iteration 1 (runs)"])
        );
        // One run folder, two iteration folders (make report-mm).
        let mm = p(&["runs/iteration1/eval.json", "runs/iteration1-mm/eval.json"]);
        assert_eq!(
            disambiguated(&one, &mm),
            l(&["Iteration 1 (runs/iteration1)", "Iteration 1 (runs/iteration1-mm)"])
        );
        // Files side by side: their names; distinct iterations keep their labels.
        assert_eq!(
            disambiguated(&one, &p(&["e.json", "bad-e.json"])),
            l(&["Iteration 1 (e.json)", "Iteration 1 (bad-e.json)"])
        );
        let two = l(&["Iteration 1", "Iteration 2"]);
        assert_eq!(disambiguated(&two, &mm), two);
    }
}
