//! Honesty of the pipeline's identified x models (issue 12): for each model file of a fixed-y
//! experiment (`runs/iteration1/models-x/x-k<k>-y<y>.json`), the share of its grid below
//! 60 rad/s where `|Ĝl − G_true| ≤ Δn + bias`, G_true the friction-free linearised first
//! loop of the plant (`sim::linearize::first_loop_x`) at that spring and y.
//!
//! Usage: `cargo run --release --example honesty_check -- PLANT.json MODEL.json…`

mod common;
use common::freqresp;
use nalgebra::Complex;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (plant, _) = xytable::io::plant::read_plant(std::path::Path::new(&args[0])).unwrap();
    let mut worst: f64 = 100.0;
    println!("| experiment | honest < 60 rad/s | points |\n|---|---|---|");
    for f in &args[1..] {
        let name = std::path::Path::new(f).file_stem().unwrap().to_string_lossy().into_owned();
        // x-k4.6-y0.25
        let parts: Vec<&str> = name.split('-').collect();
        let k: f64 =
            match parts.get(1).and_then(|s| s.strip_prefix('k')).and_then(|s| s.parse().ok()) {
                Some(k) => k,
                None => continue,
            };
        let ystr = name.split("-y").nth(1).unwrap_or("");
        let Ok(y) = ystr.parse::<f64>() else { continue };
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        let g = &v["grid"];
        let get = |k: &str| -> Vec<f64> {
            g[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
        };
        let omega = get("omega_rad_s");
        let (re, im) = (
            g["g_low"]["re"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect::<Vec<_>>(),
            g["g_low"]["im"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect::<Vec<_>>(),
        );
        let (dn, bias) = (get("delta_n"), get("bias"));
        let g0 = xytable::sim::linearize::first_loop_x(&plant, k * 1e3, y).unwrap();
        let gt = freqresp(&g0, &omega);
        let idx: Vec<usize> = (0..omega.len()).filter(|&i| omega[i] < 60.0).collect();
        let ok = idx
            .iter()
            .filter(|&&i| (Complex::new(re[i], im[i]) - gt[i]).norm() <= dn[i] + bias[i])
            .count();
        let pct = 100.0 * ok as f64 / idx.len() as f64;
        if std::env::var("SHOW_FAIL").is_ok() {
            for &i in &idx {
                let d = (Complex::new(re[i], im[i]) - gt[i]).norm();
                if d > dn[i] + bias[i] {
                    eprintln!(
                        "  {name}: {:.2} rad/s |Ĝl − G| {d:.4} > Δ+bias {:.4} (|G| {:.3})",
                        omega[i],
                        dn[i] + bias[i],
                        gt[i].norm()
                    );
                }
            }
        }
        worst = worst.min(pct);
        println!("| {name} | {pct:.1} % | {} |", idx.len());
    }
    println!("\nworst: {worst:.1} %");
}
