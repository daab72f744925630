//! Deterministic SVG figures: one or more stacked panels with linear or log10 axes, nice
//! ticks and a grid, named polylines or markers (colour, dash), a legend, titles and axis
//! labels.
//!
//! The horizontal axis ends with the data (no padding to a round number or a whole decade
//! beyond it); the legend sits to the right of the plot area, outside the data; the palette
//! has 12 distinct colours (the test grid's 12 cases), after which the colours repeat dashed.
//!
//! Used for Bode magnitude plots with their bounds, time traces, and scatters such as RMS
//! error against stiffness. Text is SVG `<text>` in a generic font family, so no font files
//! are needed; the output is plain text that depends only on the data (coordinates printed
//! with two decimals), so the same figure gives byte-identical files.
//!
//! ```
//! use xytable::plot::svg::{Figure, Panel};
//! let w: Vec<f64> = (0..50).map(|k| 10f64.powf(-1.0 + 3.0 * k as f64 / 49.0)).collect();
//! let mag: Vec<f64> = w.iter().map(|w| 1.0 / (1.0 + w * w).sqrt()).collect();
//! let svg = Figure::new("Bode magnitude")
//!     .panel(Panel::new().x_log("ω (rad/s)").y_log("|G|").line("G", &w, &mag))
//!     .to_svg();
//! assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
//! ```

use std::fmt::Write as _;

/// The default colours of successive series: Matplotlib's "tab10" and two dark ones of
/// "tab20b", 12 distinct colours.
const PALETTE: [&str; 12] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf", "#393b79", "#637939",
];

/// Dash patterns of the palette's later rounds (series 13 … 24, 25 … 36).
const ROUND_DASH: [&str; 2] = ["6 3", "2 2"];

/// Gap between the plot area and the legend, and the legend's right margin.
const LEGEND_GAP: f64 = 12.0;

const MARGIN_LEFT: f64 = 72.0;
const MARGIN_RIGHT: f64 = 24.0;
const PANEL_TOP: f64 = 28.0;
const PANEL_BOTTOM: f64 = 46.0;

/// Linear or base-10 logarithmic axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (non-positive values are not drawn).
    Log10,
}

/// One axis: label, scale and an optional fixed range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The label, with its unit.
    pub label: String,
    /// Linear or log10.
    pub scale: Scale,
    /// A fixed `(min, max)`; `None` fits the data (log axes to whole decades, linear axes
    /// to nice ticks).
    pub range: Option<(f64, f64)>,
}

impl Default for Axis {
    fn default() -> Self {
        Axis { label: String::new(), scale: Scale::Linear, range: None }
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A polyline through the points (broken where a point cannot be drawn).
    Line,
    /// A small circle at each point.
    Points,
    /// A polyline with a small circle at each point (few points, such as one per spring).
    LinePoints,
}

/// A named data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// A CSS colour; `None` takes the next palette colour.
    pub color: Option<String>,
    /// An SVG `stroke-dasharray` such as `"6 3"`; `None` is solid.
    pub dash: Option<String>,
    /// Line or points.
    pub mark: Mark,
}

/// One plot area with its axes and series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// An optional panel title.
    pub title: Option<String>,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

impl Panel {
    /// An empty panel with linear axes.
    pub fn new() -> Self {
        Panel::default()
    }
    /// Sets the panel title.
    pub fn title(mut self, title: &str) -> Self {
        self.title = Some(title.to_string());
        self
    }
    /// A linear horizontal axis with this label.
    pub fn x_linear(mut self, label: &str) -> Self {
        self.x = Axis { label: label.to_string(), scale: Scale::Linear, range: self.x.range };
        self
    }
    /// A log10 horizontal axis with this label.
    pub fn x_log(mut self, label: &str) -> Self {
        self.x = Axis { label: label.to_string(), scale: Scale::Log10, range: self.x.range };
        self
    }
    /// A linear vertical axis with this label.
    pub fn y_linear(mut self, label: &str) -> Self {
        self.y = Axis { label: label.to_string(), scale: Scale::Linear, range: self.y.range };
        self
    }
    /// A log10 vertical axis with this label.
    pub fn y_log(mut self, label: &str) -> Self {
        self.y = Axis { label: label.to_string(), scale: Scale::Log10, range: self.y.range };
        self
    }
    /// Fixes the horizontal range.
    pub fn x_range(mut self, min: f64, max: f64) -> Self {
        self.x.range = Some((min, max));
        self
    }
    /// Fixes the vertical range.
    pub fn y_range(mut self, min: f64, max: f64) -> Self {
        self.y.range = Some((min, max));
        self
    }
    /// Adds a solid line in the next palette colour.
    pub fn line(self, name: &str, x: &[f64], y: &[f64]) -> Self {
        self.series(Series {
            name: name.to_string(),
            x: x.to_vec(),
            y: y.to_vec(),
            color: None,
            dash: None,
            mark: Mark::Line,
        })
    }
    /// Adds a line with a given colour and optional dash pattern.
    pub fn line_styled(
        self,
        name: &str,
        x: &[f64],
        y: &[f64],
        color: &str,
        dash: Option<&str>,
    ) -> Self {
        self.series(Series {
            name: name.to_string(),
            x: x.to_vec(),
            y: y.to_vec(),
            color: Some(color.to_string()),
            dash: dash.map(str::to_string),
            mark: Mark::Line,
        })
    }
    /// Adds a line with a marker at each point, in a given colour.
    pub fn line_points(self, name: &str, x: &[f64], y: &[f64], color: &str) -> Self {
        self.series(Series {
            name: name.to_string(),
            x: x.to_vec(),
            y: y.to_vec(),
            color: Some(color.to_string()),
            dash: None,
            mark: Mark::LinePoints,
        })
    }
    /// Adds a scatter of points in the next palette colour.
    pub fn scatter(self, name: &str, x: &[f64], y: &[f64]) -> Self {
        self.series(Series {
            name: name.to_string(),
            x: x.to_vec(),
            y: y.to_vec(),
            color: None,
            dash: None,
            mark: Mark::Points,
        })
    }
    /// Adds any series.
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
}

/// A figure: a title and panels stacked vertically.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The figure title.
    pub title: String,
    /// Width in pixels.
    pub width: f64,
    /// Height of each panel in pixels.
    pub panel_height: f64,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

impl Figure {
    /// An empty figure, 800 px wide, 320 px per panel.
    pub fn new(title: &str) -> Self {
        Figure { title: title.to_string(), width: 800.0, panel_height: 320.0, panels: Vec::new() }
    }
    /// Sets the size: width and height per panel, in pixels.
    pub fn size(mut self, width: f64, panel_height: f64) -> Self {
        self.width = width;
        self.panel_height = panel_height;
        self
    }
    /// Adds a panel below the others.
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }

    /// The SVG document (UTF-8 text, final newline).
    pub fn to_svg(&self) -> String {
        let title_h = if self.title.is_empty() { 8.0 } else { 32.0 };
        let height = title_h + self.panel_height * self.panels.len().max(1) as f64;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#,
            w = num(self.width),
            h = num(height)
        );
        let _ = writeln!(
            s,
            r#"<rect x="0" y="0" width="{}" height="{}" fill="white"/>"#,
            num(self.width),
            num(height)
        );
        if !self.title.is_empty() {
            let _ = writeln!(
                s,
                r#"<text x="{}" y="22" text-anchor="middle" font-size="16">{}</text>"#,
                num(self.width / 2.0),
                escape(&self.title)
            );
        }
        // One legend column for all panels, so that their plot areas line up.
        let legend_w = self.panels.iter().map(legend_width).fold(0.0, f64::max);
        for (k, panel) in self.panels.iter().enumerate() {
            let top = title_h + self.panel_height * k as f64;
            self.draw_panel(&mut s, panel, top, legend_w);
        }
        s.push_str("</svg>\n");
        s
    }

    fn draw_panel(&self, s: &mut String, panel: &Panel, top: f64, legend_w: f64) {
        let reserved = if legend_w > 0.0 { legend_w + LEGEND_GAP } else { 0.0 };
        let (x0, x1) = (MARGIN_LEFT, self.width - MARGIN_RIGHT - reserved);
        let (y0, y1) = (top + PANEL_TOP, top + self.panel_height - PANEL_BOTTOM);
        let xs: Vec<f64> = panel.series.iter().flat_map(|s| s.x.iter().copied()).collect();
        let ys: Vec<f64> = panel.series.iter().flat_map(|s| s.y.iter().copied()).collect();
        let (xr, xt) = axis_layout(&panel.x, &xs, true);
        let (yr, yt) = axis_layout(&panel.y, &ys, false);
        let map_x = |v: f64| x0 + (x1 - x0) * frac(panel.x.scale, xr, v);
        let map_y = |v: f64| y1 - (y1 - y0) * frac(panel.y.scale, yr, v);
        s.push_str("<g>\n");
        if let Some(t) = &panel.title {
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle" font-size="13">{}</text>"#,
                num((x0 + x1) / 2.0),
                num(y0 - 8.0),
                escape(t)
            );
        }
        // Grid: minor lines light, major lines (the labelled ticks) darker.
        for &v in &xt.minor {
            grid_line(s, (map_x(v), y0), (map_x(v), y1), "#eeeeee");
        }
        for &v in &yt.minor {
            grid_line(s, (x0, map_y(v)), (x1, map_y(v)), "#eeeeee");
        }
        for &v in &xt.major {
            let x = map_x(v);
            grid_line(s, (x, y0), (x, y1), "#cccccc");
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
                num(x),
                num(y1 + 16.0),
                escape(&tick_label(v))
            );
        }
        for &v in &yt.major {
            let y = map_y(v);
            grid_line(s, (x0, y), (x1, y), "#cccccc");
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="end">{}</text>"#,
                num(x0 - 6.0),
                num(y + 4.0),
                escape(&tick_label(v))
            );
        }
        let _ = writeln!(
            s,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="black"/>"#,
            num(x0),
            num(y0),
            num(x1 - x0),
            num(y1 - y0)
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            num((x0 + x1) / 2.0),
            num(y1 + 36.0),
            escape(&panel.x.label)
        );
        let (lx, ly) = (18.0, (y0 + y1) / 2.0);
        let _ = writeln!(
            s,
            r#"<text x="{x}" y="{y}" text-anchor="middle" transform="rotate(-90 {x} {y})">{}</text>"#,
            escape(&panel.y.label),
            x = num(lx),
            y = num(ly)
        );
        // Series, clipped to the plot area.
        let clip = format!("clip{}", num(top).replace('.', "_"));
        let _ = writeln!(
            s,
            r#"<clipPath id="{clip}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
            num(x0),
            num(y0),
            num(x1 - x0),
            num(y1 - y0)
        );
        let _ = writeln!(s, r#"<g clip-path="url(#{clip})">"#);
        let mut colors = Vec::new();
        let mut dashes = Vec::new();
        let mut next = 0;
        for series in &panel.series {
            let (color, round_dash) = match &series.color {
                Some(c) => (c.clone(), None),
                None => {
                    next += 1;
                    let round = (next - 1) / PALETTE.len();
                    let dash = round.checked_sub(1).map(|r| ROUND_DASH[r % ROUND_DASH.len()]);
                    (PALETTE[(next - 1) % PALETTE.len()].to_string(), dash)
                }
            };
            colors.push(color.clone());
            let dash_of = series.dash.clone().or(round_dash.map(str::to_string));
            dashes.push(dash_of.clone());
            let drawable = |x: f64, y: f64| {
                x.is_finite()
                    && y.is_finite()
                    && (panel.x.scale == Scale::Linear || x > 0.0)
                    && (panel.y.scale == Scale::Linear || y > 0.0)
            };
            if matches!(series.mark, Mark::Line | Mark::LinePoints) {
                let dash = dash_of
                    .as_ref()
                    .map(|d| format!(r#" stroke-dasharray="{}""#, escape(d)))
                    .unwrap_or_default();
                let mut run: Vec<String> = Vec::new();
                let flush = |run: &mut Vec<String>, s: &mut String| {
                    if run.len() >= 2 {
                        let _ = writeln!(
                            s,
                            r#"<polyline fill="none" stroke="{}" stroke-width="1.5"{dash} points="{}"/>"#,
                            escape(&color),
                            run.join(" ")
                        );
                    }
                    run.clear();
                };
                for (&x, &y) in series.x.iter().zip(&series.y) {
                    if drawable(x, y) {
                        run.push(format!("{},{}", num(map_x(x)), num(map_y(y))));
                    } else {
                        flush(&mut run, s);
                    }
                }
                flush(&mut run, s);
            }
            if matches!(series.mark, Mark::Points | Mark::LinePoints) {
                for (&x, &y) in series.x.iter().zip(&series.y).filter(|(&x, &y)| drawable(x, y)) {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{}" cy="{}" r="3" fill="{}"/>"#,
                        num(map_x(x)),
                        num(map_y(y)),
                        escape(&color)
                    );
                }
            }
        }
        s.push_str("</g>\n");
        // Legend, to the right of the plot area (outside the data).
        let named: Vec<usize> =
            (0..panel.series.len()).filter(|&i| !panel.series[i].name.is_empty()).collect();
        if !named.is_empty() {
            let w = legend_width(panel);
            let h = 8.0 + 16.0 * named.len() as f64;
            let (bx, by) = (x1 + LEGEND_GAP, y0);
            let _ = writeln!(
                s,
                r##"<rect x="{}" y="{}" width="{}" height="{}" fill="white" fill-opacity="0.85" stroke="#999999"/>"##,
                num(bx),
                num(by),
                num(w),
                num(h)
            );
            for (row, &i) in named.iter().enumerate() {
                let series = &panel.series[i];
                let yy = by + 14.0 + 16.0 * row as f64;
                if matches!(series.mark, Mark::Line | Mark::LinePoints) {
                    let dash = dashes[i]
                        .as_ref()
                        .map(|d| format!(r#" stroke-dasharray="{}""#, escape(d)))
                        .unwrap_or_default();
                    let _ = writeln!(
                        s,
                        r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="{}" stroke-width="1.5"{dash}/>"#,
                        num(bx + 6.0),
                        num(bx + 30.0),
                        escape(&colors[i]),
                        y = num(yy - 4.0)
                    );
                }
                if matches!(series.mark, Mark::Points | Mark::LinePoints) {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{}" cy="{}" r="3" fill="{}"/>"#,
                        num(bx + 18.0),
                        num(yy - 4.0),
                        escape(&colors[i])
                    );
                }
                let _ = writeln!(
                    s,
                    r#"<text x="{}" y="{}">{}</text>"#,
                    num(bx + 36.0),
                    num(yy),
                    escape(&series.name)
                );
            }
        }
        s.push_str("</g>\n");
    }
}

/// Width of a panel's legend in pixels (0 without named series).
fn legend_width(panel: &Panel) -> f64 {
    let longest =
        panel.series.iter().filter(|s| !s.name.is_empty()).map(|s| s.name.chars().count()).max();
    longest.map_or(0.0, |n| 40.0 + 7.0 * n as f64)
}

/// Tick positions of an axis: labelled major ticks and unlabelled minor grid lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Labelled ticks, ascending.
    pub major: Vec<f64>,
    /// Grid lines between them, ascending.
    pub minor: Vec<f64>,
}

/// The drawn range and ticks of an axis for the given data: `tight`, the range is the data's
/// (the horizontal axes: they end with the data); otherwise it is widened to nice ticks
/// (linear) or whole decades (log).
fn axis_layout(axis: &Axis, data: &[f64], tight: bool) -> ((f64, f64), Ticks) {
    let usable: Vec<f64> = data
        .iter()
        .copied()
        .filter(|v| v.is_finite() && (axis.scale == Scale::Linear || *v > 0.0))
        .collect();
    let (lo, hi) = match axis.range {
        Some(r) => r,
        None if usable.is_empty() => match axis.scale {
            Scale::Linear => (0.0, 1.0),
            Scale::Log10 => (1.0, 10.0),
        },
        None => {
            let lo = usable.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = usable.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            match axis.scale {
                _ if tight && hi > lo => (lo, hi),
                Scale::Log10 => {
                    let a = lo.log10().floor();
                    let mut b = hi.log10().ceil();
                    if b <= a {
                        b = a + 1.0;
                    }
                    (10f64.powf(a), 10f64.powf(b))
                }
                Scale::Linear => {
                    let (lo, hi) = if hi > lo {
                        (lo, hi)
                    } else {
                        let pad = if lo == 0.0 { 1.0 } else { 0.5 * lo.abs() };
                        (lo - pad, hi + pad)
                    };
                    let step = nice_step((hi - lo) / 5.0);
                    ((lo / step).floor() * step, (hi / step).ceil() * step)
                }
            }
        }
    };
    let ticks = match axis.scale {
        Scale::Linear => linear_ticks(lo, hi),
        Scale::Log10 => log_ticks(lo, hi),
    };
    ((lo, hi), ticks)
}

/// Position of `v` in `range` as a fraction (0 at the minimum, 1 at the maximum).
fn frac(scale: Scale, (lo, hi): (f64, f64), v: f64) -> f64 {
    let f = match scale {
        Scale::Linear => (v - lo) / (hi - lo),
        Scale::Log10 => (v.log10() - lo.log10()) / (hi.log10() - lo.log10()),
    };
    if f.is_finite() {
        f
    } else {
        0.0
    }
}

/// 1, 2 or 5 × 10^k, the smallest at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let k = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    k * p
}

/// Nice linear ticks covering `[lo, hi]`: about five steps of 1, 2 or 5 × 10^k, with one
/// minor line between majors.
pub fn linear_ticks(lo: f64, hi: f64) -> Ticks {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Ticks { major: vec![], minor: vec![] };
    }
    let step = nice_step((hi - lo) / 5.0);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    // Integer multiples of the step, rounded so 0.1 + 0.2 does not print as 0.30000000000000004.
    let round = |v: f64| {
        let digits = (-step.log10().floor()).max(0.0) as i32 + 1;
        let f = 10f64.powi(digits);
        (v * f).round() / f
    };
    let major: Vec<f64> = (first..=last).map(|k| round(k as f64 * step)).collect();
    let minor: Vec<f64> = (first - 1..=last)
        .map(|k| round((k as f64 + 0.5) * step))
        .filter(|v| *v > lo && *v < hi)
        .collect();
    Ticks { major, minor }
}

/// Log10 ticks covering `[lo, hi]` (0 < lo < hi): majors at the decades 10^k inside the
/// range, minors at 2…9 × 10^k; when the range holds fewer than two decades, 2 and 5 ×
/// 10^k are labelled too.
pub fn log_ticks(lo: f64, hi: f64) -> Ticks {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Ticks { major: vec![], minor: vec![] };
    }
    let inside = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let decade = |k: i32| format!("1e{k}").parse::<f64>().unwrap_or(10f64.powi(k));
    let mut major: Vec<f64> = (a..=b).map(decade).filter(|&v| inside(v)).collect();
    let few = major.len() < 2;
    let mut minor = Vec::new();
    for k in a..=b {
        for m in 2..=9 {
            // Exact decimal values (2e-1 rather than 2 × 0.1).
            let v: f64 = format!("{m}e{k}").parse().unwrap_or(m as f64 * decade(k));
            if inside(v) {
                if few && (m == 2 || m == 5) {
                    major.push(v);
                } else {
                    minor.push(v);
                }
            }
        }
    }
    major.sort_by(f64::total_cmp);
    Ticks { major, minor }
}

/// A tick label: short decimal for 1e-3 ≤ |v| < 1e5, otherwise `1e6` style.
fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".to_string()
        } else {
            s.to_string()
        }
    } else {
        let s = format!("{v:e}");
        s.replace("e-0", "e-").to_string()
    }
}

/// A coordinate with two decimals (deterministic text).
/// A grid line from `a` to `b` in the colour `stroke`.
fn grid_line(s: &mut String, a: (f64, f64), b: (f64, f64), stroke: &str) {
    let _ = writeln!(
        s,
        r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{stroke}"/>"#,
        num(a.0),
        num(a.1),
        num(b.0),
        num(b.1)
    );
}

fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// XML text escaping.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks that every `<tag …>` is closed in order (self-closing tags count as closed),
    /// and returns the number of elements.
    fn balanced(svg: &str) -> usize {
        let mut stack: Vec<String> = Vec::new();
        let mut count = 0;
        let mut rest = svg;
        while let Some(start) = rest.find('<') {
            let end = rest[start..].find('>').expect("every < has its >") + start;
            let tag = &rest[start + 1..end];
            assert!(!tag.contains('<'), "nested < in {tag}");
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(stack.pop().as_deref(), Some(name.trim()), "closing {name}");
            } else if !tag.ends_with('/') {
                stack.push(tag.split_whitespace().next().unwrap().to_string());
                count += 1;
            } else {
                count += 1;
            }
            rest = &rest[end + 1..];
        }
        assert!(stack.is_empty(), "unclosed: {stack:?}");
        count
    }

    fn bode_figure() -> Figure {
        let w: Vec<f64> = (0..200).map(|k| 10f64.powf(-1.0 + 3.0 * k as f64 / 199.0)).collect();
        let g: Vec<f64> = w
            .iter()
            .map(|w| 1.0 / ((1.0 - w * w / 100.0).powi(2) + (0.1 * w / 10.0).powi(2)).sqrt())
            .collect();
        let bound: Vec<f64> = g.iter().map(|g| 2.0 * g).collect();
        Figure::new("Bode <G> & bound")
            .panel(
                Panel::new()
                    .title("magnitude")
                    .x_log("ω (rad/s)")
                    .y_log("|G|")
                    .line("G", &w, &g)
                    .line_styled("bound", &w, &bound, "#000000", Some("6 3")),
            )
            .panel(Panel::new().x_linear("k (N/m)").y_linear("RMS (m)").scatter(
                "with 2nd loop",
                &[1e4, 2e4, 5e4],
                &[1e-5, 2e-5, f64::NAN],
            ))
    }

    #[test]
    fn output_is_balanced_escaped_and_deterministic() {
        let f = bode_figure();
        let a = f.to_svg();
        let b = bode_figure().to_svg();
        assert_eq!(a, b);
        assert!(balanced(&a) > 50);
        assert!(a.contains("Bode &lt;G&gt; &amp; bound"));
        assert!(a.contains(r#"stroke-dasharray="6 3""#));
        // The NaN point of the scatter is left out, the two others are drawn (+1 legend dot).
        assert_eq!(a.matches("<circle").count(), 3);
        assert!(!a.contains("NaN") && !a.contains("inf"));
    }

    #[test]
    fn log_ticks_from_a_tenth_to_a_hundred() {
        let t = log_ticks(0.1, 100.0);
        assert_eq!(t.major, vec![0.1, 1.0, 10.0, 100.0]);
        assert_eq!(t.minor.len(), 3 * 8);
        assert_eq!(t.minor[0], 0.2);
        assert_eq!(t.minor[8], 2.0);
        assert_eq!(*t.minor.last().unwrap(), 90.0);
        let labels: Vec<String> = t.major.iter().map(|&v| tick_label(v)).collect();
        assert_eq!(labels, ["0.1", "1", "10", "100"]);
        // Less than two decades: 2 and 5 are labelled too.
        assert_eq!(log_ticks(1.5, 8.0).major, vec![2.0, 5.0]);
        // Auto range of data in [0.13, 57] is whole decades 0.1 … 100.
        let axis = Axis { label: String::new(), scale: Scale::Log10, range: None };
        assert_eq!(axis_layout(&axis, &[0.13, 57.0, -1.0, f64::NAN], false).0, (0.1, 100.0));
        // A horizontal axis ends with the data.
        assert_eq!(axis_layout(&axis, &[0.13, 57.0, -1.0, f64::NAN], true).0, (0.13, 57.0));
        let time = Axis { label: String::new(), scale: Scale::Linear, range: None };
        let (range, ticks) = axis_layout(&time, &[0.0, 11.99], true);
        assert_eq!(range, (0.0, 11.99));
        assert_eq!(ticks.major, vec![0.0, 5.0, 10.0]);
    }

    #[test]
    fn the_legend_is_outside_the_plot_area_and_twelve_series_have_twelve_colours() {
        let x = [0.0, 1.0, 2.0];
        let mut p = Panel::new();
        for k in 0..13 {
            p = p.line(&format!("case {k}"), &x, &[k as f64; 3]);
        }
        let svg = Figure::new("").panel(p).to_svg();
        let strokes: Vec<&str> = svg
            .split("<polyline ")
            .skip(1)
            .map(|l| l.split("stroke=\"").nth(1).unwrap().split('"').next().unwrap())
            .collect();
        let distinct: std::collections::BTreeSet<&str> = strokes[..12].iter().copied().collect();
        assert_eq!(distinct.len(), 12, "{strokes:?}");
        // The 13th repeats the first colour, dashed.
        assert_eq!(strokes[12], strokes[0]);
        assert!(svg.split("<polyline ").nth(13).unwrap().contains("stroke-dasharray"));
        // The plot area's frame ends left of the legend box.
        let frame = svg.split("fill=\"none\" stroke=\"black\"").next().unwrap();
        let frame_x: f64 =
            frame.rsplit("<rect x=\"").next().unwrap().split('"').next().unwrap().parse().unwrap();
        let frame_w: f64 =
            frame.rsplit("width=\"").next().unwrap().split('"').next().unwrap().parse().unwrap();
        let legend = svg.split("fill-opacity").next().unwrap();
        let legend_x: f64 =
            legend.rsplit("<rect x=\"").next().unwrap().split('"').next().unwrap().parse().unwrap();
        assert!(frame_x + frame_w < legend_x, "{frame_x} + {frame_w} vs {legend_x}");
    }

    #[test]
    fn line_points_draw_a_marker_at_each_point() {
        let svg = Figure::new("")
            .panel(Panel::new().line_points("rms", &[1.0, 2.0, 3.0], &[1.0, 4.0, 9.0], "#000000"))
            .to_svg();
        assert_eq!(svg.matches("<polyline").count(), 1);
        // Three points and the legend's.
        assert_eq!(svg.matches("<circle").count(), 4);
    }

    #[test]
    fn linear_ticks_are_nice() {
        assert_eq!(linear_ticks(0.0, 1.0).major, vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(linear_ticks(-3.0, 7.0).major, vec![-2.0, 0.0, 2.0, 4.0, 6.0]);
        assert_eq!(linear_ticks(0.0, 0.3).major, vec![0.0, 0.1, 0.2, 0.3]);
        assert_eq!(tick_label(1e6), "1e6");
        assert_eq!(tick_label(2.5e-5), "2.5e-5");
        assert_eq!(tick_label(0.25), "0.25");
    }
}
