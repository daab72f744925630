//! The figure of `xytable robustness --svg`: the histogram of each sample's smallest x sine
//! improvement, as deterministic SVG text.

use crate::io::robustness::SampleWire;
use crate::plot::svg::{Figure, Panel};

/// The histogram (20 bins over the samples' range) of the smallest x sine improvement of
/// each sample, drawn as steps.
pub fn histogram_svg(samples: &[SampleWire]) -> String {
    let v: Vec<f64> = samples
        .iter()
        .filter_map(|s| s.min_improvement.get("x sine").and_then(|v| v.as_f64()))
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) =
        v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let bins = 20usize;
    let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (0.0, 1.0) };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0.0; bins];
    for x in &v {
        let k = (((x - lo) / width) as usize).min(bins - 1);
        counts[k] += 1.0;
    }
    // Steps of the histogram as a line.
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for (k, c) in counts.iter().enumerate() {
        xs.push(lo + k as f64 * width);
        ys.push(*c);
        xs.push(lo + (k + 1) as f64 * width);
        ys.push(*c);
    }
    let panel = Panel::new()
        .title("smallest x sine improvement of each sample")
        .x_linear("first-loop RMS / two-loop RMS of r − x_e (worst test case)")
        .y_linear("samples")
        .x_range(lo, hi)
        .line("samples per bin", &xs, &ys);
    Figure::new(&format!("robustness: {} samples", samples.len())).panel(panel).to_svg()
}
