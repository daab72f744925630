//! What the command line prints besides results: the choice between every warning and the
//! pipeline's brief form (`XYTABLE_WARNINGS`), warnings grouped over the runs of a campaign,
//! and the notes on the old spellings of renamed flags (which keep working).
//!
//! Warnings are data: whatever is printed, every artifact records its own warnings in full.
//! The brief form only changes stderr: warnings that are expected where they arise (the
//! residual tests of a friction-laden record, a fit kept looser than the spec's tolerance)
//! are printed once per stage in a summary line instead of once per file, and warnings that
//! need action are printed as they are.

/// `XYTABLE_WARNINGS=brief` (the Makefile sets it): the expected warnings of a stage are
/// summarised once; `all` (the default) prints every warning where it arises.
pub const WARNINGS_ENV: &str = "XYTABLE_WARNINGS";

/// True when [`WARNINGS_ENV`] asks for the brief form.
pub fn brief_from_env() -> bool {
    std::env::var(WARNINGS_ENV).is_ok_and(|v| v.trim().eq_ignore_ascii_case("brief"))
}

/// One piece of a message: text, or a number as written.
#[derive(Debug, Clone, PartialEq)]
enum Piece {
    Text(String),
    Number(String),
}

/// Splits a message into text and numbers (digits with an optional fraction and exponent).
fn pieces(message: &str) -> Vec<Piece> {
    let chars: Vec<char> = message.chars().collect();
    let mut out = Vec::new();
    let mut text = String::new();
    let mut i = 0;
    while i < chars.len() {
        if chars[i].is_ascii_digit() {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            if i + 1 < chars.len() && chars[i] == '.' && chars[i + 1].is_ascii_digit() {
                i += 1;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if !text.is_empty() {
                out.push(Piece::Text(std::mem::take(&mut text)));
            }
            out.push(Piece::Number(chars[start..i].iter().collect()));
        } else {
            text.push(chars[i]);
            i += 1;
        }
    }
    if !text.is_empty() {
        out.push(Piece::Text(text));
    }
    out
}

/// The message's shape: its text with every number replaced by `#`.
fn template(p: &[Piece]) -> String {
    p.iter()
        .map(|x| match x {
            Piece::Text(t) => t.as_str(),
            Piece::Number(_) => "#",
        })
        .collect()
}

/// Warnings of many items (the runs of a campaign, the test cases of an evaluation), each
/// `(item, message)`, as lines: messages of the same shape are one line, whose numbers are
/// the common value or the range `min–max` over the items, followed by how many items and
/// the first of them. Items appear in the order given; lines in the order of their first item.
pub fn grouped(items: &[(String, String)], noun: &str, recorded_in: &str) -> Vec<String> {
    // (shape, the messages of that shape, the items that have one)
    type Group<'a> = (String, Vec<Vec<Piece>>, Vec<&'a str>);
    let mut groups: Vec<Group> = Vec::new();
    for (item, message) in items {
        let p = pieces(message);
        let key = template(&p);
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => {
                g.1.push(p);
                if !g.2.contains(&item.as_str()) {
                    g.2.push(item);
                }
            }
            None => groups.push((key, vec![p], vec![item])),
        }
    }
    groups
        .into_iter()
        .map(|(_, members, names)| {
            if names.len() == 1 {
                return members
                    .iter()
                    .map(|m| format!("{}: {}", names[0], text_of(m)))
                    .collect::<Vec<_>>()
                    .join("\n");
            }
            let first = &members[0];
            let merged: String = first
                .iter()
                .enumerate()
                .map(|(k, piece)| match piece {
                    Piece::Text(t) => t.clone(),
                    Piece::Number(n) => {
                        let values: Vec<f64> = members
                            .iter()
                            .filter_map(|m| match &m[k] {
                                Piece::Number(v) => v.parse().ok(),
                                Piece::Text(_) => None,
                            })
                            .collect();
                        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
                        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        if lo == hi {
                            n.clone()
                        } else {
                            format!("{}–{}", short(lo), short(hi))
                        }
                    }
                })
                .collect();
            let shown = names.iter().take(3).copied().collect::<Vec<_>>().join(", ");
            let more = if names.len() > 3 {
                format!(" and {} more", names.len() - 3)
            } else {
                String::new()
            };
            format!(
                "{merged}, in {} {noun} ({shown}{more}; each recorded in {recorded_in})",
                names.len()
            )
        })
        .flat_map(|line| line.split('\n').map(str::to_string).collect::<Vec<_>>())
        .collect()
}

fn text_of(p: &[Piece]) -> String {
    p.iter()
        .map(|x| match x {
            Piece::Text(t) | Piece::Number(t) => t.as_str(),
        })
        .collect()
}

/// A number as short as it prints exactly (`3`, `0.5`).
fn short(v: f64) -> String {
    format!("{v}")
}

/// How many of `total` samples a message such as "… in 3 of 5000 samples …" names, as
/// `(count, total)`.
pub fn samples_share(message: &str) -> Option<(f64, f64)> {
    let p = pieces(message);
    for k in 0..p.len().saturating_sub(3) {
        if let (Piece::Number(a), Piece::Text(of), Piece::Number(b), Piece::Text(rest)) =
            (&p[k], &p[k + 1], &p[k + 2], &p[k + 3])
        {
            if of == " of " && rest.starts_with(" samples") {
                return Some((a.parse().ok()?, b.parse().ok()?));
            }
        }
    }
    None
}

/// The warnings of `identify` that are expected on a record of a real (or simulated) rig and
/// need no action: the pipeline's brief form summarises them once per campaign (`bound`
/// reads them back from the models) instead of printing them once per model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExpectedModelWarning {
    /// The residual tests fail beyond chance: friction and the other nonlinearities of the
    /// rig leave residuals that are not white; Δn does not rest on them.
    ResidualTests,
    /// The output-error iterations stopped at their limit (the fit figures say how good
    /// the low-order model is).
    IterationLimit,
    /// The actuator saturated in under 1 % of the samples (estimation rows left out of the
    /// fit; in the validation run, a few samples of its simulation error).
    BriefSaturation,
}

impl ExpectedModelWarning {
    /// Every kind, in the order of the summary.
    pub const ALL: [ExpectedModelWarning; 3] = [
        ExpectedModelWarning::ResidualTests,
        ExpectedModelWarning::IterationLimit,
        ExpectedModelWarning::BriefSaturation,
    ];

    /// What a model with this warning has, for "N models …".
    pub fn phrase(self) -> &'static str {
        match self {
            ExpectedModelWarning::ResidualTests => "residual tests beyond chance",
            ExpectedModelWarning::IterationLimit => "the output-error iterations at their limit",
            ExpectedModelWarning::BriefSaturation => {
                "the actuator saturated in under 1 % of the samples"
            }
        }
    }
}

/// The expected kind of an `identify` warning, or `None` for one that needs attention.
pub fn expected_model_warning(w: &str) -> Option<ExpectedModelWarning> {
    if w.starts_with("the residual test ") {
        return Some(ExpectedModelWarning::ResidualTests);
    }
    if w.starts_with("the output-error reduction stopped without convergence") {
        return Some(ExpectedModelWarning::IterationLimit);
    }
    let saturated = w.contains("the actuator saturated: the applied force sits at its limit")
        || w.contains("the actuator saturated in the validation run");
    match samples_share(w) {
        Some((n, total)) if saturated && total > 0.0 && n < 0.01 * total => {
            Some(ExpectedModelWarning::BriefSaturation)
        }
        _ => None,
    }
}

/// The one-line summary of the expected warnings of many models (what `bound` prints for
/// the campaign), or `None` when they have none. `warnings[i]` are model i's.
pub fn models_summary(warnings: &[&[String]]) -> Option<String> {
    let n = warnings.len();
    let count = |k: ExpectedModelWarning| {
        warnings.iter().filter(|ws| ws.iter().any(|w| expected_model_warning(w) == Some(k))).count()
    };
    let parts: Vec<String> = ExpectedModelWarning::ALL
        .iter()
        .map(|&k| (k, count(k)))
        .filter(|&(_, c)| c > 0)
        .map(|(k, c)| format!("{c} with {}", k.phrase()))
        .collect();
    if parts.is_empty() {
        return None;
    }
    Some(format!(
        "{n} models: {} — expected with friction and an actuator limit (the bound does not \
         rest on these tests; each model records its warnings, XYTABLE_WARNINGS=all prints \
         them)",
        parts.join(", ")
    ))
}

/// The notes on old spellings in `argv` (program name first, then the subcommand), and
/// the argument list to parse: `identify`'s `--output COLUMN` given together with `-o FILE`
/// is the old spelling of `--output-column` and is rewritten to it; alone, `--output` names
/// the model file, as everywhere else. The old spellings keep working (pipeline.md is a
/// contract: names are added, never taken away).
pub fn legacy_spellings(argv: &[String]) -> (Vec<String>, Vec<String>) {
    let mut args = argv.to_vec();
    let mut notes = Vec::new();
    let Some(sub) = argv.get(1).map(String::as_str) else { return (args, notes) };
    let end = argv.iter().position(|a| a == "--").unwrap_or(argv.len());
    let is = |a: &str, long: &str| a == long || a.starts_with(&format!("{long}="));
    let has_short_o =
        argv[2.min(end)..end].iter().any(|a| a.starts_with("-o") && !a.starts_with("--"));
    match sub {
        "identify" => {
            let has_out = has_short_o || argv[2.min(end)..end].iter().any(|a| is(a, "--out"));
            for a in args.iter_mut().take(end).skip(2) {
                if has_out && is(a, "--output") {
                    notes.push(
                        "identify: `--output COLUMN` next to `-o FILE` is the old spelling of \
                         `--output-column COLUMN` (it still works; alone, `--output` names \
                         the model file)"
                            .to_string(),
                    );
                    *a = a.replacen("--output", "--output-column", 1);
                } else if is(a, "--input") {
                    notes.push(
                        "identify: `--input` is the old spelling of `--input-column` (it \
                         still works)"
                            .to_string(),
                    );
                }
            }
            if argv[2.min(end)..end].iter().any(|a| is(a, "--out")) {
                notes.push(
                    "identify: `--out` is the old spelling of `-o/--output` (it still works)"
                        .to_string(),
                );
            }
        }
        "bound" if argv[2.min(end)..end].iter().any(|a| is(a, "--out")) => {
            notes.push(
                "bound: `--out` is the old spelling of `-o/--output` (it still works)".to_string(),
            );
        }
        _ => {}
    }
    notes.dedup();
    (args, notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn argv(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    #[test]
    fn campaign_warnings_of_one_shape_are_one_line() {
        let items = vec![
            (
                "x-k9.3-legs".to_string(),
                "y force clipped at ±41 N in 192 of 5000 samples".to_string(),
            ),
            (
                "x-k4.6-legs".to_string(),
                "y force clipped at ±41 N in 190 of 5000 samples".to_string(),
            ),
            (
                "x-k8-legs".to_string(),
                "y force clipped at ±41 N in 192 of 5000 samples".to_string(),
            ),
            (
                "x-k6.9-legs".to_string(),
                "y force clipped at ±41 N in 192 of 5000 samples".to_string(),
            ),
            ("x-k6.9-legs".to_string(), "the end-effector reached y = ±0.2600 m".to_string()),
        ];
        let lines = grouped(&items, "runs", "each run's sidecar");
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert_eq!(
            lines[0],
            "y force clipped at ±41 N in 190–192 of 5000 samples, in 4 runs (x-k9.3-legs, \
             x-k4.6-legs, x-k8-legs and 1 more; each recorded in each run's sidecar)"
        );
        assert_eq!(lines[1], "x-k6.9-legs: the end-effector reached y = ±0.2600 m");
    }

    #[test]
    fn expected_identify_warnings_are_told_from_those_that_need_action() {
        use ExpectedModelWarning::*;
        let residual = "the residual test whiteness (ARX residuals, estimation data) fails: 13 of 25 lags lie outside the 99 % band";
        assert_eq!(expected_model_warning(residual), Some(ResidualTests));
        assert_eq!(
            expected_model_warning("the output-error reduction stopped without convergence: iteration limit 100 reached"),
            Some(IterationLimit)
        );
        let few = "runs/y.csv: the applied force F_y sits at its limit ±41 in 3 of 5000 samples: the actuator saturated in the validation run, whose …";
        assert_eq!(expected_model_warning(few), Some(BriefSaturation));
        let many = few.replace("3 of 5000", "400 of 5000");
        assert_eq!(expected_model_warning(&many), None);
        assert_eq!(
            expected_model_warning("the high-order ARX model is unstable: a pole at |z| = 1.01"),
            None
        );
        let a = vec![residual.to_string()];
        let b = vec![residual.to_string(), few.to_string()];
        let c = vec!["the data are not informative".to_string()];
        let line = models_summary(&[&a, &b, &c]).unwrap();
        assert!(
            line.starts_with(
                "3 models: 2 with residual tests beyond chance, 1 with the actuator saturated"
            ),
            "{line}"
        );
        assert_eq!(models_summary(&[&c]), None);
    }

    #[test]
    fn the_share_of_samples_is_read_from_the_message() {
        assert_eq!(
            samples_share("F_y sits at its limit ±41 in 3 of 5000 samples: the actuator"),
            Some((3.0, 5000.0))
        );
        assert_eq!(samples_share("no samples here"), None);
    }

    #[test]
    fn old_spellings_are_noted_and_keep_working() {
        let (args, notes) =
            legacy_spellings(&argv("xytable identify run.csv --input u_x --output x_m -o m.json"));
        assert_eq!(
            args,
            argv("xytable identify run.csv --input u_x --output-column x_m -o m.json")
        );
        assert_eq!(notes.len(), 2, "{notes:?}");
        let (args, notes) = legacy_spellings(&argv("xytable identify run.csv --output=m.json"));
        assert_eq!(args, argv("xytable identify run.csv --output=m.json"));
        assert!(notes.is_empty());
        let (args, notes) =
            legacy_spellings(&argv("xytable identify run.csv --output=x_m --out m.json"));
        assert_eq!(args, argv("xytable identify run.csv --output-column=x_m --out m.json"));
        assert_eq!(notes.len(), 2, "{notes:?}");
        let (_, notes) = legacy_spellings(&argv("xytable bound a.json --out b.json"));
        assert_eq!(notes.len(), 1);
        let (args, notes) = legacy_spellings(&argv("xytable reduce d.json --output k.json"));
        assert_eq!(args, argv("xytable reduce d.json --output k.json"));
        assert!(notes.is_empty());
    }
}
