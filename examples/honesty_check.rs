//! Honesty of the pipeline's identified models (issue 12): for each model file of a fixed-y
//! x experiment (`runs/iteration1/models-x/x-k<k>-y<y>.json`) or of a y experiment
//! (`models-y/y-k<k>.json`), the share of its grid below
//! 60 rad/s where `|Ĝl − G_true| ≤ Δn + bias`, G_true the friction-free linearised first
//! loop of the plant (`sim::linearize::first_loop_x_measured` at that spring and y, or
//! `first_loop_y_measured`), its
//! row of the model's output column. A model of several outputs (`identify
//! --output-column x_m,enc_r_x,enc_l_x`) is judged per output, each against its own row.
//!
//! Usage: `cargo run --release --example honesty_check -- PLANT.json MODEL.json…`

mod common;
use common::freqresp;
use nalgebra::Complex;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (plant, _) = xytable::io::plant::read_plant(std::path::Path::new(&args[0])).unwrap();
    let mut worst: f64 = 100.0;
    println!("| experiment | output | honest < 60 rad/s |\n|---|---|---|");
    for f in &args[1..] {
        let name = std::path::Path::new(f).file_stem().unwrap().to_string_lossy().into_owned();
        // x-k4.6-y0.25
        let parts: Vec<&str> = name.split('-').collect();
        let k: f64 =
            match parts.get(1).and_then(|s| s.strip_prefix('k')).and_then(|s| s.parse().ok()) {
                Some(k) => k,
                None => continue,
            };
        let g0 = if name.starts_with("y-") {
            // The y axis does not depend on the spring (y-k<k>).
            xytable::sim::linearize::first_loop_y_measured(&plant).unwrap()
        } else {
            let ystr = name.split("-y").nth(1).unwrap_or("");
            let Ok(y) = ystr.parse::<f64>() else { continue };
            xytable::sim::linearize::first_loop_x_measured(&plant, k * 1e3, y).unwrap()
        };
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        // The artifact's own fields are its first output's; further outputs follow.
        let mut channels = vec![&v];
        if let Some(more) = v["outputs"]["further"].as_array() {
            channels.extend(more.iter());
        }
        for ch in channels {
            let column = ch["output"].as_str().unwrap().to_string();
            let row =
                g0.outputs.iter().position(|o| *o == column).unwrap_or_else(|| {
                    panic!("{f}: output {column} is not one of {:?}", g0.outputs)
                });
            let truth = row_system(&g0.sys, row);
            let pct = honest_share(ch, &truth, &name, &column);
            worst = worst.min(pct);
            println!("| {name} | {column} | {pct:.1} % |");
        }
    }
    println!("\nworst: {worst:.1} %");
}

/// Output `row` of a system as a SISO system.
fn row_system(sys: &xytable::lti::StateSpace, row: usize) -> xytable::lti::StateSpace {
    xytable::lti::StateSpace::new(
        sys.a.clone(),
        sys.b.clone(),
        sys.c.rows(row, 1).into_owned(),
        sys.d.rows(row, 1).into_owned(),
        sys.time,
    )
    .unwrap()
}

/// The share (%) of the grid below 60 rad/s where one channel's low-order model is within
/// its Δn + bias of the truth (`SHOW_FAIL` set: the points where it is not, on stderr).
fn honest_share(
    ch: &serde_json::Value,
    truth: &xytable::lti::StateSpace,
    name: &str,
    column: &str,
) -> f64 {
    let g = &ch["grid"];
    let get = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let omega = get(&g["omega_rad_s"]);
    let (re, im) = (get(&g["g_low"]["re"]), get(&g["g_low"]["im"]));
    let (dn, mut bias) = (get(&g["delta_n"]), get(&g["bias"]));
    // identify --realisation-spread: the spread is part of the bound's bias (bound adds it).
    if g["realisation_spread"].is_array() {
        for (b, s) in bias.iter_mut().zip(get(&g["realisation_spread"])) {
            *b += s;
        }
    }
    let gt = freqresp(truth, &omega);
    let idx: Vec<usize> = (0..omega.len()).filter(|&i| omega[i] < 60.0).collect();
    let miss = |i: usize| (Complex::new(re[i], im[i]) - gt[i]).norm();
    let ok = idx.iter().filter(|&&i| miss(i) <= dn[i] + bias[i]).count();
    if std::env::var("SHOW_FAIL").is_ok() {
        for &i in idx.iter().filter(|&&i| miss(i) > dn[i] + bias[i]) {
            eprintln!(
                "  {name} {column}: {:.2} rad/s |Ĝl − G| {:.4} > Δ+bias {:.4} (|G| {:.3})",
                omega[i],
                miss(i),
                dn[i] + bias[i],
                gt[i].norm()
            );
        }
    }
    100.0 * ok as f64 / idx.len() as f64
}
