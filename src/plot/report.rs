//! The pipeline report (`xytable report`, `make report`): one self-contained HTML page with,
//! per iteration, the RMS tracking errors per axis and test signal next to the first loop's
//! and the thesis' figures, whether the iteration improved on the previous one and by how
//! much, the stability checks, and the figures (SVG inlined).
//!
//! It draws the *view* of each `eval` artifact that `io::report` reads. The page is
//! deterministic (no dates): the same inputs give the same bytes.

use crate::io::eval::SignalSummary;
use crate::io::report::EvalView;
use std::fmt::Write as _;

/// One iteration of the report.
#[derive(Debug, Clone)]
pub struct ReportIteration {
    /// Heading, e.g. `Iteration 1`.
    pub label: String,
    /// The eval file as given.
    pub source: String,
    /// Its SHA-256 (lower-case hex).
    pub sha256: String,
    /// The evaluation.
    pub eval: EvalView,
    /// Figures: (file, SVG text), or `None` for a figure that should be there and is not
    /// (shown as a missing figure, which `make report-check` fails on).
    pub figures: Vec<(String, Option<String>)>,
}

/// What a figure shows and how to read it, from its file name (the figures `weights`,
/// `synthesize` and `evaluate --plots` write).
pub fn caption(file: &str) -> String {
    let name = file.rsplit('/').next().unwrap_or(file);
    let stem = name.strip_suffix(".svg").unwrap_or(name);
    let axis_of = |s: &str| s.rsplit('_').next().unwrap_or("?").to_string();
    if stem.starts_with("weights_") {
        return format!(
            "Weights of the {} axis against their bounds (thesis Fig. 5.5). Each solid weight \
             must lie on or above its dashed bound at every frequency: |Vd| ≥ √Φd,max \
             (disturbance), |Wu| ≥ |TF_u|/F_rms (actuator), |Wu·Vd| ≥ ΔG,max (the model-error \
             cover). Against the models' true frequency, up to their Nyquist frequency.",
            axis_of(stem)
        );
    }
    if stem.starts_with("design_") {
        return format!(
            "Closed-loop transfers of the {} design (thesis Fig. 5.6): the six entries of M \
             (solid) against their bounds 1/(|W_out| |V_in|) (dashed). A closed loop with \
             ‖T_zw‖∞ = γ keeps each transfer within γ times its bound: the panel titles give \
             each one's peak ratio, the figure title γ_opt, γ delivered and the full-order \
             closed loop. Against the models' true frequency.",
            axis_of(stem)
        );
    }
    if let Some(rest) = stem.strip_prefix("tracking-") {
        let mut parts = rest.splitn(2, '-');
        let (axis, signal) = (parts.next().unwrap_or("?"), parts.next().unwrap_or("?"));
        return format!(
            "Tracking error r − a_e of the {axis} axis on the {signal} test, every test case \
             in its own colour (the legend names the spring's stiffness in kN/m and the y \
             setting): above the first loop alone, below with the second loop. Smaller is \
             better; the axis ends with the test."
        );
    }
    match stem {
        "rms-vs-stiffness" => "RMS tracking error of x against the torsion stiffness with y \
             following x, one marker per spring (thesis Fig. 5.15 e, f): grey the first loop \
             alone, blue with the second loop. On the log axis the gap between them is the \
             improvement factor."
            .to_string(),
        "orbit" => "The end-effector's path in the plane on the sine test with the softest \
             spring (thesis Fig. 5.16): dashed the reference, grey the first loop alone, blue \
             the two loops."
            .to_string(),
        _ => name.to_string(),
    }
}

/// What the thesis reports for a row (axis, signal, iteration), in words: the thesis gives
/// most results as plots, so this is the figure its text states.
fn thesis_figure(axis: &str, signal: &str, iteration: u32) -> &'static str {
    match (axis, signal, iteration) {
        ("x", _, 0) => "≈ 70 mm (half the reference RMS), Fig. 4.3",
        ("y", "sine", 0) => "2.5 mm, Fig. 4.3",
        ("y", "sweep", 0) => "4.0 mm, Fig. 4.3",
        ("x", "sine", 1) => "÷ 20, Fig. 5.15",
        ("x", "sweep", 1) => "error grows from 3 rad/s, Fig. 5.15",
        ("y", "sine", 1) => "larger than the first loop, Fig. 5.15",
        ("y", "sweep", 1) => "smaller than the first loop, Fig. 5.15",
        (_, _, 2) | (_, _, 3) => "no improvement: bounds did not shrink (Fig. 5.17–5.19)",
        _ => "",
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The SVG body without an XML declaration, for inlining.
/// A figure's SVG for inlining as the page's figure `k`: without its XML declaration, and
/// with its element ids (the plot areas' clip paths, `clip<top>`, the same in every figure of
/// one layout) prefixed by `f<k>-`, so that each figure clips to its own plot areas: ids are
/// global to the page, and a repeated one made later figures clip to an earlier figure's
/// narrower area (their data cut off at 9 of 12 s).
fn inline_svg(svg: &str, k: usize) -> String {
    let body = match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    };
    body.replace("id=\"", &format!("id=\"f{k}-")).replace("url(#", &format!("url(#f{k}-"))
}

fn signal<'a>(e: &'a EvalView, axis: &str, sig: &str) -> Option<&'a SignalSummary> {
    e.summary
        .iter()
        .find(|a| a.axis == axis)
        .and_then(|a| a.signals.iter().find(|s| s.signal == sig))
}

fn clips(e: &EvalView) -> (usize, usize) {
    e.cases
        .iter()
        .filter_map(|c| c.two_loop.as_ref())
        .fold((0, 0), |(x, y), l| (x + l.x.clips, y + l.y.clips))
}

fn iteration_of(e: &EvalView) -> u32 {
    e.controllers.iter().map(|c| c.iteration).max().unwrap_or(0)
}

/// The whole page.
pub fn report_html(iterations: &[ReportIteration]) -> String {
    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>xytable report</title>\n<style>\
         body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}\
         table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;\
         text-align:right}th{background:#eee}td.l,th.l{text-align:left}.bad{color:#b00}\
         .ok{color:#070}figure{display:block;margin:1.5em 0}\
         figure svg{max-width:100%;height:auto}figcaption{max-width:60em;margin-top:0.3em}\
         figcaption code{color:#666}.missing{border:2px dashed #b00;padding:1em}\
         </style></head>\n",
    );
    let expected = iterations.iter().map(|it| it.figures.len()).sum::<usize>();
    let _ = writeln!(h, "<body data-figures=\"{expected}\">");
    h.push_str("<h1>xytable: identification for robust control of the XY-table</h1>\n");
    h.push_str(
        "<p><b>γ in this report.</b> A design has three: <i>γ_opt</i>, the smallest norm \
         ‖T_zw‖∞ of the weighted closed loop that any controller reaches (design.json \
         <code>gamma</code>); <i>γ delivered</i>, the level the full-order controller is \
         computed at, (1 + 5 %)·γ_opt (<code>gamma_delivered</code>; the design figure's title \
         gives both and the full-order closed loop); and the <i>closed-loop γ</i> of the \
         delivered, reduced controller, ‖T_zw‖∞ with it (controller.json <code>gamma</code>), \
         which is the γ the tables below give. An iteration that keeps the previous \
         controllers says so; their closed-loop γ is then taken with that iteration's model \
         and weights, so it differs from the iteration they come from.</p>\n",
    );
    h.push_str(
        "<p>RMS tracking error r − a_e (reference minus true end-effector position) over the 12 \
         test cases of section 4.3 per axis and test signal: the largest first-loop and \
         two-loop RMS, the range of the improvement (first-loop RMS / \
         two-loop RMS, per case) and the change against the previous iteration (its largest \
         two-loop RMS / this one's: above 1 is better). The thesis column gives what the thesis \
         reports for the real machine, which plots r − a_m against the camera; that figure \
         carries the camera's one-frame latency (3.9 mm RMS on the sine test) and is in \
         eval.json as measured_rms_m.</p>\n",
    );
    // The summary table.
    h.push_str(
        "<table><tr><th class=\"l\">iteration</th><th class=\"l\">axis</th>\
         <th class=\"l\">signal</th><th>first loop, max RMS (mm)</th>\
         <th>two loops, max RMS (mm)</th><th>improvement (min … max)</th>\
         <th class=\"l\">worst case</th><th>vs previous</th><th class=\"l\">thesis</th></tr>\n",
    );
    for (k, it) in iterations.iter().enumerate() {
        let iter_no = iteration_of(&it.eval);
        for axis in ["x", "y"] {
            for sig in ["sine", "sweep"] {
                let Some(s) = signal(&it.eval, axis, sig) else { continue };
                let prev = k
                    .checked_sub(1)
                    .and_then(|p| signal(&iterations[p].eval, axis, sig))
                    .map(|p| p.max_two_loop_rms_m / s.max_two_loop_rms_m);
                // Within 0.5 % (the two-decimal resolution of the ratio): the same result, as
                // when an iteration keeps the previous controller.
                let vs = match prev {
                    Some(r) if (r - 1.0).abs() < 0.005 => "unchanged ×1.00".to_string(),
                    Some(r) if r >= 1.0 => format!("<span class=\"ok\">better ×{r:.2}</span>"),
                    Some(r) => format!("<span class=\"bad\">worse ×{:.2}</span>", 1.0 / r),
                    None => "—".to_string(),
                };
                let _ = writeln!(
                    h,
                    "<tr><td class=\"l\">{}</td><td class=\"l\">{axis}</td><td class=\"l\">{sig}\
                     </td><td>{:.2}</td><td>{:.2}</td><td>{}</td>\
                     <td class=\"l\">{}</td><td>{vs}</td><td class=\"l\">{} / {}</td></tr>",
                    esc(&it.label),
                    s.max_first_loop_rms_m * 1e3,
                    s.max_two_loop_rms_m * 1e3,
                    if s.min_improvement.is_finite() {
                        format!("{:.1} … {:.1}", s.min_improvement, s.max_improvement)
                    } else {
                        format!("held: at rest {:.2} mm", s.max_rest_error_two_loop_m * 1e3)
                    },
                    esc(&s.worst_case),
                    esc(thesis_figure(axis, sig, 0)),
                    esc(thesis_figure(axis, sig, iter_no)),
                );
            }
        }
    }
    h.push_str("</table>\n");
    // Stability per iteration.
    h.push_str(
        "<table><tr><th class=\"l\">iteration</th><th class=\"l\">verdict</th>\
         <th>runs not stable</th><th>linearised failures</th><th>robust failures</th>\
         <th>force clips x / y</th><th class=\"l\">controllers (states, closed-loop γ)</th></tr>\n",
    );
    for it in iterations {
        let e = &it.eval;
        let (cx, cy) = clips(e);
        let verdict = if e.all_stable {
            "<span class=\"ok\">all stable</span>"
        } else {
            "<span class=\"bad\">not all stable</span>"
        };
        let ctrl = e
            .controllers
            .iter()
            .map(|c| {
                let kept = c
                    .kept_from_iteration
                    .map_or(String::new(), |k| format!(", kept from iteration {k}"));
                format!("{}: {} states, closed-loop γ {:.4}{kept}", c.axis, c.order, c.gamma)
            })
            .collect::<Vec<_>>()
            .join("; ");
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{verdict}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{cx} / {cy}</td><td class=\"l\">{}</td></tr>",
            esc(&it.label),
            e.unstable_cases.len(),
            e.linear_failures.len(),
            e.robust_failures.len(),
            esc(&ctrl),
        );
    }
    h.push_str("</table>\n");
    let mut n_figure = 0usize;
    for it in iterations {
        let e = &it.eval;
        let _ = writeln!(h, "<h2>{}</h2>", esc(&it.label));
        let _ = writeln!(
            h,
            "<p>From <code>{}</code> (SHA-256 <code>{}</code>).</p>",
            esc(&it.source),
            esc(&it.sha256)
        );
        for (what, list) in [
            ("Runs not stable", &e.unstable_cases),
            ("Linearised (friction-free) checks not stable", &e.linear_failures),
            ("Identified models the controllers are not stable with", &e.robust_failures),
        ] {
            if !list.is_empty() {
                let _ = writeln!(
                    h,
                    "<p class=\"bad\">{what} ({}): {}</p>",
                    list.len(),
                    esc(&list.join(", "))
                );
            }
        }
        let kept: Vec<String> = e
            .controllers
            .iter()
            .filter_map(|c| {
                c.kept_from_iteration.map(|k| format!("{} (from iteration {k})", c.axis))
            })
            .collect();
        if !kept.is_empty() {
            let _ = writeln!(
                h,
                "<p>This iteration keeps the previous controllers of {}: its new designs were \
                 predicted to track worse (design.json's warnings). Their closed-loop γ is \
                 taken with this iteration's generalized plant, hence not the one of the \
                 iteration they come from.</p>",
                esc(&kept.join(", "))
            );
        }
        for (file, svg) in &it.figures {
            n_figure += 1;
            match svg {
                Some(svg) => {
                    let _ = writeln!(
                        h,
                        "<figure>{}<figcaption>{}<br><code>{}</code></figcaption></figure>",
                        inline_svg(svg, n_figure),
                        esc(&caption(file)),
                        esc(file)
                    );
                }
                None => {
                    let _ = writeln!(
                        h,
                        "<figure class=\"missing\" data-missing=\"{0}\"><figcaption>Missing \
                         figure: <code>{0}</code> is not there (its stage did not write it). {1}\
                         </figcaption></figure>",
                        esc(file),
                        esc(&caption(file))
                    );
                }
            }
        }
    }
    h.push_str(SELF_CHECK);
    h.push_str("</body></html>\n");
    h
}

/// What `make report-check` reads back from the rendered page: every figure has an SVG that
/// drew something at a visible size, the count is the one the page was written with, and
/// the page's height (for the screenshot). Problems go to the console as errors.
const SELF_CHECK: &str = "<script>\n(function () {\n\
  var figs = document.querySelectorAll('figure'), bad = [];\n\
  var expected = Number(document.body.getAttribute('data-figures'));\n\
  figs.forEach(function (f, i) {\n\
    var cap = (f.querySelector('figcaption') || {}).textContent || '';\n\
    var svg = f.querySelector('svg');\n\
    if (!svg) { bad.push('figure ' + (i + 1) + ' is missing: ' + cap.slice(0, 120)); return; }\n\
    var r = svg.getBoundingClientRect();\n\
    var marks = svg.querySelectorAll('polyline, circle').length;\n\
    if (r.width < 100 || r.height < 50 || marks === 0) {\n\
      bad.push('figure ' + (i + 1) + ' is empty (' + Math.round(r.width) + ' x ' +\n\
        Math.round(r.height) + ' px, ' + marks + ' marks): ' + cap.slice(0, 120));\n\
    }\n\
  });\n\
  var seen = {};\n\
  document.querySelectorAll('[id]').forEach(function (e) {\n\
    if (seen[e.id]) { bad.push('the id ' + e.id +  ' is given twice (a figure would clip to the plot area of another)'); }\n\
    seen[e.id] = true;\n\
  });\n\
  if (figs.length !== expected) { bad.push(figs.length + ' figures, ' + expected + ' expected'); }\n\
  bad.forEach(function (m) { console.error('report-check: ' + m); });\n\
  document.body.setAttribute('data-check', bad.length ? 'FAIL ' + bad.length : 'ok ' + figs.length + ' figures');\n\
  document.body.setAttribute('data-height', String(document.documentElement.scrollHeight));\n\
})();\n</script>\n";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::eval::{AxisSummary, ControllerSummary};
    use crate::io::report::{CaseView, ClipView, LoopView};

    fn view(two_loop_mm: f64, stable: bool) -> EvalView {
        let s = |sig: &str| SignalSummary {
            signal: sig.to_string(),
            cases: 12,
            min_improvement: 84.0 / two_loop_mm,
            max_improvement: 85.0 / two_loop_mm,
            min_measured_improvement: 84.0 / (two_loop_mm + 3.0),
            worst_case: "x-k4.6-y0.25-sine".to_string(),
            max_two_loop_rms_m: two_loop_mm * 1e-3,
            max_first_loop_rms_m: 0.085,
            held_cases: 0,
            max_rest_error_two_loop_m: 0.0,
            max_rest_error_first_loop_m: 0.0,
            max_rest_error_excess_m: 0.0,
            worst_rest_case: String::new(),
        };
        EvalView {
            controllers: vec![ControllerSummary {
                file: "k.json".into(),
                axis: "x".into(),
                gamma: 1.05,
                iteration: 1,
                kept_from_iteration: None,
                order: 11,
                dt: 0.01,
                conditioned: true,
            }],
            all_stable: stable,
            unstable_cases: if stable { vec![] } else { vec!["x-k4.6-y0.25-sweep".into()] },
            robust_failures: vec![],
            linear_failures: vec![],
            summary: vec![AxisSummary { axis: "x".into(), signals: vec![s("sine"), s("sweep")] }],
            cases: vec![CaseView {
                name: "x-k4.6-y0.25-sine".into(),
                two_loop: Some(LoopView { x: ClipView { clips: 3 }, y: ClipView { clips: 0 } }),
            }],
        }
    }

    #[test]
    fn the_page_compares_iterations_and_inlines_figures() {
        let it = |label: &str, mm: f64, stable: bool| {
            ReportIteration {
            label: label.to_string(),
            source: format!("runs/{label}/eval.json"),
            sha256: "ab".repeat(32),
            eval: view(mm, stable),
            figures: vec![
                (
                    "runs/it/plots/tracking-x-sine.svg".to_string(),
                    Some(
                        "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"><text>a&lt;b</text></svg>"
                            .to_string(),
                    ),
                ),
                ("runs/it/design_x.svg".to_string(), None),
            ],
        }
        };
        let page = report_html(&[it("it1", 10.0, true), it("it2", 8.0, false)]);
        // 10 mm → 8 mm is better by 1.25; 85/8 = 10.6 the top of the range.
        assert!(page.contains("better ×1.25"), "{page}");
        assert!(!page.contains("unchanged"), "{page}");
        assert!(page.contains("10.6"), "{page}");
        assert!(page.contains("not all stable"));
        assert!(page.contains("x-k4.6-y0.25-sweep"));
        assert!(page.contains("3 / 0"));
        // Inlined without the XML declaration, captioned with what they show.
        assert!(!page.contains("<?xml"));
        assert!(page.contains("Tracking error r − a_e of the x axis on the sine test"));
        assert!(page.contains("<code>runs/it/plots/tracking-x-sine.svg</code>"));
        // A missing figure is a placeholder the report check fails on; the count is there.
        assert!(page.contains("data-missing=\"runs/it/design_x.svg\""));
        assert!(page.contains("<body data-figures=\"4\">"));
        assert!(page.contains("console.error"));
        // Each inlined figure has ids of its own (a clip path repeated across figures made
        // the later ones clip to the first one's plot area).
        let two =
            inline_svg(r#"<svg><clipPath id="clip28"/><g clip-path="url(#clip28)"/></svg>"#, 2);
        assert_eq!(two, r#"<svg><clipPath id="f2-clip28"/><g clip-path="url(#f2-clip28)"/></svg>"#);
        assert_eq!(page, report_html(&[it("it1", 10.0, true), it("it2", 8.0, false)]));
        // An iteration that kept the previous controller is reported as unchanged.
        let same = report_html(&[it("it1", 10.0, true), it("it2", 10.0, true)]);
        assert!(same.contains("unchanged ×1.00"), "{same}");
        assert!(!same.contains("better ×1.00"), "{same}");
    }
}
