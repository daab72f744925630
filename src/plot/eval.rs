//! The figures of `xytable evaluate`: tracking-error traces (thesis Fig. 4.3 and 5.15 c, d,
//! g, h), RMS error against spring stiffness for the x cases (Fig. 5.15 e, f) and the
//! end-effector's orbit (Fig. 5.16), as deterministic SVG text.

use crate::eval::case::CaseTraces;
use crate::io::eval::EvalWire;
use crate::plot::svg::{Figure, Panel};

const FIRST: &str = "#7f7f7f";
const TWO: &str = "#1f77b4";

/// Every name [`figures`] can give a figure (the files of `evaluate --plots DIR`).
pub const FIGURE_NAMES: [&str; 6] = [
    "tracking-x-sine.svg",
    "tracking-y-sine.svg",
    "tracking-x-sweep.svg",
    "tracking-y-sweep.svg",
    "rms-vs-stiffness.svg",
    "orbit.svg",
];

/// The figures as `(file name, SVG text)`.
pub fn figures(wire: &EvalWire, traces: &[CaseTraces], dt: f64) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for signal in ["sine", "sweep"] {
        for axis in ["x", "y"] {
            if let Some(svg) = tracking_figure(wire, traces, dt, signal, axis) {
                out.push((format!("tracking-{axis}-{signal}.svg"), svg));
            }
        }
    }
    if let Some(svg) = rms_vs_stiffness(wire) {
        out.push(("rms-vs-stiffness.svg".to_string(), svg));
    }
    if let Some(svg) = orbit(wire, traces) {
        out.push(("orbit.svg".to_string(), svg));
    }
    out
}

fn error_mm(r: &[f64], m: &[f64], n: usize) -> Vec<f64> {
    r.iter().zip(m).take(n).map(|(r, m)| 1e3 * (r - m)).collect()
}

fn tracking_figure(
    wire: &EvalWire,
    traces: &[CaseTraces],
    dt: f64,
    signal: &str,
    axis: &str,
) -> Option<String> {
    let mut first =
        Panel::new().title("first loop alone").x_linear("t (s)").y_linear("r − a_e (mm)");
    let mut two =
        Panel::new().title("with the second loop").x_linear("t (s)").y_linear("r − a_e (mm)");
    let mut any = false;
    let mut any_two = false;
    for (case, tr) in wire.cases.iter().zip(traces) {
        if case.signal != signal || case.axis != "x" && axis == "x" {
            continue;
        }
        let n = tr.n_test;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let pick = |run: &crate::sim::RunResult| {
            if axis == "x" {
                error_mm(&run.x.r, &run.x.e, n)
            } else {
                error_mm(&run.y.r, &run.y.e, n)
            }
        };
        if tr.first_loop.t.is_empty() {
            continue;
        }
        // The signal is the figure's: the legend names the spring and the y setting.
        let label = case.name.strip_suffix(&format!("-{signal}")).unwrap_or(&case.name);
        first = first.line(label, &t, &pick(&tr.first_loop));
        any = true;
        if let Some(run) = &tr.two_loop {
            two = two.line(label, &t, &pick(run));
            any_two = true;
        }
    }
    if !any {
        return None;
    }
    // One colour per case (12 distinct), the same in both panels; the legend is outside.
    let mut fig = Figure::new(&format!("{axis} tracking error, test signal: {signal}"))
        .size(1000.0, 340.0)
        .panel(first);
    if any_two {
        fig = fig.panel(two);
    }
    Some(fig.to_svg())
}

fn rms_vs_stiffness(wire: &EvalWire) -> Option<String> {
    let mut fig = Figure::new("x RMS tracking error against torsion stiffness (y following x)");
    let mut any = false;
    for signal in ["sine", "sweep"] {
        let mut pts: Vec<(f64, f64, Option<f64>)> = wire
            .cases
            .iter()
            .filter(|c| c.axis == "x" && c.signal == signal && c.y == "follow")
            .map(|c| {
                (
                    c.k_n_per_m / 1e3,
                    1e3 * c.first_loop.x.rms_m,
                    c.two_loop.as_ref().map(|l| 1e3 * l.x.rms_m),
                )
            })
            .collect();
        if pts.is_empty() {
            continue;
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let k: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let f: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let mut panel = Panel::new()
            .title(signal)
            .x_log("k (kN/m)")
            .y_log("RMS r − x_e (mm)")
            .line_points("first loop", &k, &f, FIRST);
        if pts.iter().all(|p| p.2.is_some()) {
            let t: Vec<f64> = pts.iter().map(|p| p.2.unwrap_or(f64::NAN)).collect();
            panel = panel.line_points("two loops", &k, &t, TWO);
        }
        fig = fig.panel(panel);
        any = true;
    }
    any.then(|| fig.to_svg())
}

fn orbit(wire: &EvalWire, traces: &[CaseTraces]) -> Option<String> {
    // The softest spring with y following x on the sine: the thesis' Fig. 5.16.
    let (i, case) = wire
        .cases
        .iter()
        .enumerate()
        .filter(|(_, c)| c.axis == "x" && c.signal == "sine" && c.y == "follow")
        .min_by(|a, b| a.1.k_n_per_m.total_cmp(&b.1.k_n_per_m))?;
    let tr = &traces[i];
    if tr.first_loop.t.is_empty() {
        return None;
    }
    let n = tr.n_test;
    let mm = |v: &[f64]| v.iter().take(n).map(|x| 1e3 * x).collect::<Vec<_>>();
    let mut panel = Panel::new()
        .title(&case.name)
        .x_linear("x (mm)")
        .y_linear("y (mm)")
        .line_styled(
            "reference",
            &mm(&tr.first_loop.x.r),
            &mm(&tr.first_loop.y.r),
            "#2ca02c",
            Some("6 3"),
        )
        .line_styled("first loop", &mm(&tr.first_loop.x.e), &mm(&tr.first_loop.y.e), FIRST, None);
    if let Some(run) = &tr.two_loop {
        panel = panel.line_styled("two loops", &mm(&run.x.e), &mm(&run.y.e), TWO, None);
    }
    Some(Figure::new("end-effector orbit").size(640.0, 560.0).panel(panel).to_svg())
}
