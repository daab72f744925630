//! `xytable identify` and `xytable bound`: reference ARX numbers through the binary, the
//! artifacts' contents, and every bad input the issue lists (exit 2, message naming file and
//! field, no output).

use crate::support::{assert_fails, code, read_json, reference, run_in, stderr};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::support::lcg;

/// A synthetic first-loop run at 100 Hz: x_m = G u + noise with
/// G = g (0.02q⁻¹ + 0.018q⁻²)/(1 − 1.9q⁻¹ + 0.938q⁻²) (a damped 2nd-order lag of static gain
/// g) from rest, and the PD force F_pd = 400 (u − x_m).
fn write_run(dir: &Path, name: &str, n: usize, seed: u64, g: f64) -> PathBuf {
    let u = lcg(seed, n);
    let e = lcg(seed + 77, n);
    // From rest: x(1) = 0.02 g u(0) already (the recursion once started at t = 2, which left
    // u(0) out and set the system off by a free response that rings at the pole radius
    // 0.968 for ~150 samples: 0.3–2 mm of the simulation error, seed by seed).
    let mut x = vec![0.0; n];
    for t in 1..n {
        let (x2, u2) = if t >= 2 { (x[t - 2], u[t - 2]) } else { (0.0, 0.0) };
        x[t] = 1.9 * x[t - 1] - 0.938 * x2 + g * (0.02 * u[t - 1] + 0.018 * u2);
    }
    let mut text = String::from("t,u_x,x_m,F_pd_x\n");
    for t in 0..n {
        let xm = x[t] + 1e-3 * e[t];
        let _ = writeln!(text, "{},{},{},{}", t as f64 * 0.01, u[t], xm, 400.0 * (u[t] - xm));
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn d_arx_reference_through_the_binary() {
    // Reference: numpy/scipy least squares, tests/fixtures/reference/d_arx (PROVENANCE.md there). θ within
    // 1e-9 relative to max|θ|, covariance within 1e-6 relative to its largest entry, λ 1e-9.
    let dir = tempfile::tempdir().unwrap();
    for (na, file) in [(2, "out_arx221_na2_nb2_nk1.json"), (25, "out_arx221_na25_nb25_nk1.json")] {
        let out = dir.path().join(format!("m{na}.json"));
        let csv = reference("d_arx/arx221.csv");
        let o = run_in(
            dir.path(),
            &[
                "identify",
                s(&csv),
                "--input",
                "u",
                "--output",
                "y",
                "--na",
                &na.to_string(),
                "--nb",
                &na.to_string(),
                "--order",
                "2",
                "--decimate",
                "1",
                "--detrend",
                "none",
                "-o",
                s(&out),
            ],
        );
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let m = read_json(&out);
        let r = read_json(&reference(&format!("d_arx/{file}")));
        let a: Vec<f64> = serde_json::from_value(m["arx"]["a"].clone()).unwrap();
        let b: Vec<f64> = serde_json::from_value(m["arx"]["b"].clone()).unwrap();
        let theta: Vec<f64> = a[1..].iter().chain(&b[1..]).copied().collect();
        let rt: Vec<f64> = serde_json::from_value(r["theta"].clone()).unwrap();
        let scale = rt.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (x, y) in theta.iter().zip(&rt) {
            assert!((x - y).abs() <= 1e-9 * scale, "{x} vs {y}");
        }
        let cov: Vec<Vec<f64>> = serde_json::from_value(m["arx"]["covariance"].clone()).unwrap();
        let rc: Vec<Vec<f64>> = serde_json::from_value(r["covariance"].clone()).unwrap();
        let cs = rc.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for (x, y) in cov.iter().flatten().zip(rc.iter().flatten()) {
            assert!((x - y).abs() <= 1e-6 * cs, "{x} vs {y}");
        }
        let lam = m["arx"]["noise_variance"].as_f64().unwrap();
        let rl = r["residual_variance"].as_f64().unwrap();
        assert!((lam - rl).abs() <= 1e-9 * rl);
        assert_eq!(m["kind"], "model");
        assert_eq!(m["low_order"]["kind"], "statespace");
        // The true system is ARX(2,2,1) (README): the order-2 reduction recovers its poles
        // 1 − 1.5q⁻¹ + 0.7q⁻² within a few standard deviations of the ARX(2,2) estimate
        // (σ ≈ 1.3e-3, out_arx221_na2_nb2_nk1.json: theta_std).
        let den: Vec<f64> = serde_json::from_value(m["low_order_tf"]["den"].clone()).unwrap();
        assert!((den[1] + 1.5).abs() < 6e-3 && (den[2] - 0.7).abs() < 6e-3, "{den:?}");
        assert_eq!(m["reduction"]["converged"], true);
    }
}

#[test]
fn identify_writes_a_complete_model_and_bound_combines_models() {
    let dir = tempfile::tempdir().unwrap();
    let mut models = Vec::new();
    for (i, g) in [1.0, 1.1, 0.9].iter().enumerate() {
        let run = write_run(dir.path(), &format!("run{i}.csv"), 3000, 10 + i as u64, *g);
        let val = write_run(dir.path(), &format!("val{i}.csv"), 3000, 50 + i as u64, *g);
        let out = dir.path().join(format!("model{i}.json"));
        let o = run_in(
            dir.path(),
            &[
                "identify",
                s(&run),
                "--validate",
                s(&val),
                "--na",
                "10",
                "--nb",
                "10",
                "--order",
                "2",
                "--decimate",
                "1",
                "-o",
                s(&out),
            ],
        );
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let m = read_json(&out);
        assert_eq!(m["axis"], "x");
        assert_eq!(m["dt"].as_f64().unwrap(), 0.01);
        // The true system is order 2 at the data's rate (no decimation): the order-2 model is
        // unbiased, so both simulation errors (each from its fitted initial state, which
        // absorbs the start-up transient of the mean detrending) are the noise level,
        // 1e-3/√12 = 0.29 mm, and differ by chance only.
        let ve = m["validation"]["validation"]["rms"].as_f64().unwrap();
        let ee = m["validation"]["estimation"]["rms"].as_f64().unwrap();
        assert!(ve <= 1.5 * ee, "validation {ve} vs estimation {ee}");
        assert!(m["actuator"]["arx"]["nk"] == 0);
        let npts = m["grid"]["omega_rad_s"].as_array().unwrap().len();
        assert_eq!(m["grid"]["delta_n"].as_array().unwrap().len(), npts);
        models.push(out);
    }
    let out = dir.path().join("bound.json");
    let mut args = vec!["bound"];
    args.extend(models.iter().map(|p| s(p)));
    let svg = dir.path().join("fig55c.svg");
    args.extend(["--svg", s(&svg), "-o", s(&out)]);
    let o = run_in(dir.path(), &args);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let b = read_json(&out);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("ΔG,max"), "{}", &text[..80]);
    assert_eq!(b["kind"], "bound");
    // The middle gain (1.0) is the natural nominal: it is closest to both others.
    assert_eq!(b["nominal_file"], s(&models[0]));
    let cover: Vec<f64> = serde_json::from_value(b["cover"].clone()).unwrap();
    let cv: Vec<f64> = serde_json::from_value(b["cover_variance_only"].clone()).unwrap();
    let nre: Vec<f64> = serde_json::from_value(b["nominal_response"]["re"].clone()).unwrap();
    let nim: Vec<f64> = serde_json::from_value(b["nominal_response"]["im"].clone()).unwrap();
    // The cover contains every model plus its Δ at every grid point (issue 4).
    for p in &models {
        let m = read_json(p);
        let re: Vec<f64> = serde_json::from_value(m["grid"]["g_low"]["re"].clone()).unwrap();
        let im: Vec<f64> = serde_json::from_value(m["grid"]["g_low"]["im"].clone()).unwrap();
        let dl: Vec<f64> = serde_json::from_value(m["grid"]["delta_low"].clone()).unwrap();
        for k in 0..cover.len() {
            let d = ((re[k] - nre[k]).powi(2) + (im[k] - nim[k]).powi(2)).sqrt();
            assert!(d + dl[k] <= cover[k] * (1.0 + 1e-12), "{k}");
            assert!(cv[k] <= cover[k]);
        }
    }
    assert_eq!(b["actuator_gain_max"].as_array().unwrap().len(), cover.len());
    // Mixed sample times → exit 2 naming the file and field, no output.
    let run = write_run(dir.path(), "fast.csv", 3000, 99, 1.0);
    let fast = dir.path().join("fast.json");
    let o = run_in(
        dir.path(),
        &[
            "identify",
            s(&run),
            "--na",
            "10",
            "--nb",
            "10",
            "--order",
            "2",
            "--decimate",
            "3",
            "-o",
            s(&fast),
        ],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out2 = dir.path().join("bound2.json");
    let o = run_in(dir.path(), &["bound", s(&models[0]), s(&fast), "-o", s(&out2)]);
    assert_fails(&o, 2, &["fast.json", ".dt", "0.03"], &out2);
    // Mixed axes.
    let mut m: serde_json::Value = read_json(&models[1]);
    m["axis"] = "y".into();
    let yfile = dir.path().join("y.json");
    std::fs::write(&yfile, serde_json::to_string(&m).unwrap()).unwrap();
    let o = run_in(dir.path(), &["bound", s(&models[0]), s(&yfile), "-o", s(&out2)]);
    assert_fails(&o, 2, &["y.json", ".axis"], &out2);
    // A named nominal that is not among the models.
    let o = run_in(dir.path(), &["bound", s(&models[0]), "--nominal", "nope.json", "-o", s(&out2)]);
    assert_fails(&o, 2, &["--nominal", "nope.json"], &out2);
}

/// A run whose applied force F_x = 100 u_x sits at the limit 246 N in samples 1000 … 1009
/// only (x_m = 0.5 u + noise).
fn write_burst_run(dir: &Path, name: &str, clip: impl Fn(usize, f64) -> f64) -> PathBuf {
    let n = 3000;
    let (u, e) = (lcg(3, n), lcg(4, n));
    let mut text = String::from("t,u_x,x_m,F_x\n");
    for t in 0..n {
        let (ut, xm) = (u[t], 0.5 * u[t] + 1e-3 * e[t]);
        let _ = writeln!(text, "{},{ut},{xm},{}", t as f64 * 0.01, clip(t, 100.0 * ut));
    }
    let csv = dir.join(name);
    std::fs::write(&csv, text).unwrap();
    csv
}

#[test]
fn a_saturated_actuator_is_reported_and_its_rows_left_out() {
    // Saturation in one burst of 10 samples: identify (default --saturation-column F_x)
    // succeeds, warns naming the file, the column, the samples and the rows left out, and
    // records them; the rows left out are those whose window [(t − t₀)R − m, tR + m] holds a
    // sample of 1000 … 1009 (m the recorded margin).
    let dir = tempfile::tempdir().unwrap();
    let burst = |t: usize, f: f64| if (1000..1010).contains(&t) { 246.0 } else { f };
    let csv = write_burst_run(dir.path(), "clipped.csv", burst);
    let out = dir.path().join("m.json");
    let args = ["--na", "4", "--nb", "4", "--order", "2"];
    let mut a = vec!["identify", s(&csv), "-o", s(&out)];
    a.extend(args);
    let o = run_in(dir.path(), &a);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let m = read_json(&out);
    let sat = &m["saturation"];
    assert_eq!(sat["column"], "F_x");
    assert_eq!(sat["samples"], 10);
    assert_eq!(sat["limit"], 246.0);
    let margin = sat["margin_samples"].as_u64().unwrap() as usize;
    let (t0, n_dec) = (4usize, 1500usize);
    let expect = (t0..n_dec)
        .filter(|&t| {
            let lo = ((t - t0) * 2).saturating_sub(margin);
            (lo..=t * 2 + margin).any(|k| (1000..1010).contains(&k))
        })
        .count();
    assert_eq!(sat["rows_excluded"].as_u64().unwrap() as usize, expect);
    assert_eq!(sat["rows_kept"].as_u64().unwrap() as usize, n_dec - t0 - expect);
    assert_eq!(m["arx"]["n_eff"], sat["rows_kept"]);
    let err = stderr(&o);
    let needle = format!("{expect} of {} ARX regression rows", n_dec - t0);
    for s in ["clipped.csv", "F_x", "saturated", "10 of 3000 samples", needle.as_str()] {
        assert!(err.contains(s), "{s}: {err}");
    }
    assert!(m["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains(&needle)));
    // --saturation-column none: every row, no saturation entry.
    let out2 = dir.path().join("m2.json");
    let mut a = vec!["identify", s(&csv), "--saturation-column", "none", "-o", s(&out2)];
    a.extend(args);
    let o = run_in(dir.path(), &a);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let m2 = read_json(&out2);
    assert!(m2.get("saturation").is_none());
    assert_eq!(m2["arx"]["n_eff"].as_u64().unwrap() as usize, n_dec - t0);
    // An unsaturated force: untouched.
    let csv3 = write_burst_run(dir.path(), "free.csv", |_, f| f);
    let out3 = dir.path().join("m3.json");
    let mut a = vec!["identify", s(&csv3), "-o", s(&out3)];
    a.extend(args);
    assert_eq!(code(&run_in(dir.path(), &a)), 0);
    let m3 = read_json(&out3);
    assert!(m3.get("saturation").is_none());
    assert_eq!(m3["arx"]["n_eff"].as_u64().unwrap() as usize, n_dec - t0);
}

#[test]
fn saturation_bad_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["--na", "4", "--nb", "4", "--order", "2"];
    // A named column that does not exist: exit 2 naming it and listing the columns.
    let csv = write_burst_run(dir.path(), "run.csv", |_, f| f);
    let out = dir.path().join("m.json");
    let mut a = vec!["identify", s(&csv), "--saturation-column", "nosuch", "-o", s(&out)];
    a.extend(args);
    assert_fails(&run_in(dir.path(), &a), 2, &["run.csv", "nosuch", "t, u_x, x_m, F_x"], &out);
    // Saturated throughout (|F| clipped at 30 N of up to 50 N): too few rows free of it,
    // exit 2 naming the file and the counts.
    let csv = write_burst_run(dir.path(), "sat.csv", |_, f| f.clamp(-30.0, 30.0));
    let mut a = vec!["identify", s(&csv), "-o", s(&out)];
    a.extend(args);
    assert_fails(&run_in(dir.path(), &a), 2, &["sat.csv", "saturated", "regression rows"], &out);
}

#[test]
fn the_actuator_excess_force_is_a_second_input() {
    // x_m = G u + H d + noise with d = F_x − F_pd_x a known force (a clipped one, say):
    // G = (0.02q⁻¹ + 0.018q⁻²)/A, H = (0.01q⁻¹ − 0.005q⁻²)/A, A = 1 − 1.9q⁻¹ + 0.938q⁻²
    // (an ARX(2,2,1) pair). With --actuator-excess F_x the model records the second input
    // and C; its Ĝn is G's: within Δn (3σ) at ≥ 95 % of the grid, as the theory promises.
    let dir = tempfile::tempdir().unwrap();
    let n = 4000;
    let (u, d, e) = (lcg(21, n), lcg(22, n), lcg(23, n));
    let mut x = vec![0.0; n];
    for t in 1..n {
        let (x2, u2, d2) = if t >= 2 { (x[t - 2], u[t - 2], d[t - 2]) } else { (0.0, 0.0, 0.0) };
        x[t] = 1.9 * x[t - 1] - 0.938 * x2
            + (0.02 * u[t - 1] + 0.018 * u2)
            + (0.01 * d[t - 1] - 0.005 * d2)
            + 1e-4 * e[t];
    }
    let mut text = String::from("t,u_x,x_m,F_pd_x,F_x\n");
    for t in 0..n {
        let fpd = 400.0 * (u[t] - x[t]);
        let _ = writeln!(text, "{},{},{},{fpd},{}", t as f64 * 0.01, u[t], x[t], fpd + d[t]);
    }
    let csv = dir.path().join("excess.csv");
    std::fs::write(&csv, text).unwrap();
    let out = dir.path().join("m.json");
    let args = ["--na", "2", "--nb", "2", "--order", "2", "--decimate", "1", "--detrend", "none"];
    let mut a = vec!["identify", s(&csv), "--actuator-excess", "F_x", "-o", s(&out)];
    a.extend(args);
    let o = run_in(dir.path(), &a);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let m = read_json(&out);
    assert_eq!(m["second_input"], "F_x - F_pd_x");
    let c: Vec<f64> = serde_json::from_value(m["arx"]["c"].clone()).unwrap();
    assert_eq!(c.len(), 3);
    // σ(c) ≈ √(λ/(N var d)) ≈ 1e-4/√12 / √(4000/12) ≈ 2e-6: within 1e-4 of the truth.
    assert!((c[1] - 0.01).abs() < 1e-4 && (c[2] + 0.005).abs() < 1e-4, "{c:?}");
    assert_eq!(m["arx"]["covariance"].as_array().unwrap().len(), 6);
    let w: Vec<f64> = serde_json::from_value(m["grid"]["omega_rad_s"].clone()).unwrap();
    let re: Vec<f64> = serde_json::from_value(m["grid"]["g_high"]["re"].clone()).unwrap();
    let im: Vec<f64> = serde_json::from_value(m["grid"]["g_high"]["im"].clone()).unwrap();
    let dn: Vec<f64> = serde_json::from_value(m["grid"]["delta_n"].clone()).unwrap();
    let inside = (0..w.len())
        .filter(|&k| {
            let z = num_complex_polar(-w[k] * 0.01);
            let num = (
                z.0 * 0.02 + (z.0 * z.0 - z.1 * z.1) * 0.018,
                z.1 * 0.02 + 2.0 * z.0 * z.1 * 0.018,
            );
            let den = (
                1.0 - 1.9 * z.0 + 0.938 * (z.0 * z.0 - z.1 * z.1),
                -1.9 * z.1 + 0.938 * 2.0 * z.0 * z.1,
            );
            let dd = den.0 * den.0 + den.1 * den.1;
            let g = ((num.0 * den.0 + num.1 * den.1) / dd, (num.1 * den.0 - num.0 * den.1) / dd);
            ((re[k] - g.0).powi(2) + (im[k] - g.1).powi(2)).sqrt() <= dn[k]
        })
        .count();
    assert!(inside as f64 >= 0.95 * w.len() as f64, "{inside} of {}", w.len());
    // Without the PD force column the option cannot form d: exit 2, no output.
    let text = std::fs::read_to_string(&csv).unwrap().replacen("F_pd_x", "P", 1);
    let csv2 = dir.path().join("nopd.csv");
    std::fs::write(&csv2, text).unwrap();
    let out2 = dir.path().join("m2.json");
    let mut a = vec!["identify", s(&csv2), "--actuator-excess", "F_x", "-o", s(&out2)];
    a.extend(args);
    assert_fails(&run_in(dir.path(), &a), 2, &["nopd.csv", "F_pd_x"], &out2);
}

/// `e^{jθ}` as (cos θ, sin θ).
fn num_complex_polar(theta: f64) -> (f64, f64) {
    (theta.cos(), theta.sin())
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn good_rows(n: usize, f: impl Fn(usize) -> (f64, f64, f64)) -> String {
    let mut t = String::from("t,u_x,x_m\n");
    for i in 0..n {
        let (ti, u, y) = f(i);
        let _ = writeln!(t, "{ti},{u},{y}");
    }
    t
}

#[test]
fn bad_input_exits_2_with_a_clear_message_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("model.json");
    let fast = ["--na", "4", "--nb", "4", "--order", "2", "-o"];
    let run = |csv: &Path| {
        let mut a = vec!["identify", s(csv)];
        a.extend(fast);
        a.push(s(&out));
        run_in(d, &a)
    };
    let u = lcg(5, 400);
    // Non-uniform t.
    let csv = write(
        d,
        "nonuniform.csv",
        &good_rows(400, |i| {
            let t = if i > 200 { i as f64 * 0.01 + 0.003 } else { i as f64 * 0.01 };
            (t, u[i], u[i] * 0.5)
        }),
    );
    assert_fails(&run(&csv), 2, &["nonuniform.csv", "column t", "uniform"], &out);
    // Decreasing t.
    let csv = write(d, "decreasing.csv", &good_rows(400, |i| (4.0 - i as f64 * 0.01, u[i], u[i])));
    assert_fails(&run(&csv), 2, &["decreasing.csv", "column t", "increase"], &out);
    // NaN in a numeric column.
    let text = good_rows(400, |i| (i as f64 * 0.01, if i == 5 { f64::NAN } else { u[i] }, u[i]));
    let csv = write(d, "nan.csv", &text);
    assert_fails(&run(&csv), 2, &["nan.csv", "column u_x", "finite"], &out);
    // Text in a numeric column.
    let text = good_rows(400, |i| (i as f64 * 0.01, u[i], u[i])).replacen(
        &format!(",{}\n", u[7]),
        ",abc\n",
        1,
    );
    let csv = write(d, "text.csv", &text);
    assert_fails(&run(&csv), 2, &["text.csv", "column x_m", "abc"], &out);
    // A missing column: the message lists those that exist.
    let csv = write(
        d,
        "cols.csv",
        &good_rows(400, |i| (i as f64 * 0.01, u[i], u[i])).replacen("x_m", "pos", 1),
    );
    assert_fails(&run(&csv), 2, &["cols.csv", "x_m", "t, u_x, pos"], &out);
    // Too few samples for the order (default 25/25 after decimation by 2).
    let csv = write(d, "short.csv", &good_rows(150, |i| (i as f64 * 0.01, u[i], u[i])));
    let o = run_in(d, &["identify", s(&csv), "-o", s(&out)]);
    assert_fails(&o, 2, &["short.csv", "too few", "na = 25"], &out);
    // A constant input.
    let csv = write(d, "const.csv", &good_rows(400, |i| (i as f64 * 0.01, 0.3, u[i])));
    assert_fails(&run(&csv), 2, &["const.csv", "column u_x", "constant", "does not excite"], &out);
    // A non-exciting input: one sine excites order 2, not order 4.
    let x: Vec<f64> = (0..400).map(|i| (0.2 * i as f64).sin()).collect();
    let csv = write(
        d,
        "sine.csv",
        &good_rows(400, |i| {
            (i as f64 * 0.01, x[i], if i > 0 { 0.5 * x[i - 1] } else { 0.0 } + 1e-3 * u[i])
        }),
    );
    assert_fails(
        &run(&csv),
        2,
        &["sine.csv", "column u_x", "not exciting enough", "not persistently exciting of order 4"],
        &out,
    );
    // A bad order.
    let csv = write(d, "ok.csv", &good_rows(400, |i| (i as f64 * 0.01, u[i], u[i])));
    let o =
        run_in(d, &["identify", s(&csv), "--na", "4", "--nb", "4", "--order", "9", "-o", s(&out)]);
    assert_fails(&o, 2, &["--order", "9"], &out);
    // A model file that is not a model.
    let bad = write(d, "notmodel.json", r#"{"kind":"statespace","schema_version":1}"#);
    let bout = d.join("bound.json");
    let o = run_in(d, &["bound", s(&bad), "-o", s(&bout)]);
    assert_fails(&o, 2, &["notmodel.json", ".kind"], &bout);
}

/// Issue 17, real records: a text column that is not used, float32 time stamps in
/// milliseconds' stead… in seconds, and `--order auto`: exit 0, the chosen order and its
/// candidates recorded, the artifact valid against its schema, and `bound` reads it back.
#[test]
fn a_real_record_with_a_text_column_and_float32_stamps_is_read_and_order_auto_chooses() {
    let dir = tempfile::tempdir().unwrap();
    let n = 3000;
    let u = lcg(5, n);
    let e = lcg(6, n);
    let mut x = vec![0.0; n];
    for t in 1..n {
        let (x2, u2) = if t >= 2 { (x[t - 2], u[t - 2]) } else { (0.0, 0.0) };
        x[t] = 1.9 * x[t - 1] - 0.938 * x2 + 0.02 * u[t - 1] + 0.018 * u2;
    }
    let mut text = String::from("t,u,y,status\n");
    for t in 0..n {
        let stamp = (t as f32) * 0.01f32;
        let _ = writeln!(text, "{stamp},{},{},ok", u[t], x[t] + 1e-3 * e[t]);
    }
    let run = write(dir.path(), "rec.csv", &text);
    let out = dir.path().join("m.json");
    let r = run_in(
        dir.path(),
        &[
            "identify",
            s(&run),
            "--input",
            "u",
            "--output",
            "y",
            "--na",
            "6",
            "--nb",
            "6",
            "--decimate",
            "1",
            "--order",
            "auto",
            "-o",
            s(&out),
        ],
    );
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let m = read_json(&out);
    let sel = &m["order_selection"];
    assert_eq!(sel["chosen"], 2, "{sel}");
    assert_eq!(sel["candidates"].as_array().unwrap().len(), 6);
    assert_eq!(m["low_order_tf"]["den"].as_array().unwrap().len(), 3);
    assert!(m["arx"]["max_pole_modulus"].as_f64().unwrap() < 1.0);
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/model.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).expect("model schema compiles");
    let errors: Vec<String> = validator.iter_errors(&m).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "model.json against its schema: {errors:?}");
    let b = dir.path().join("b.json");
    let r = run_in(dir.path(), &["bound", s(&out), "-o", s(&b)]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    // The text column is refused when it is the one asked for.
    let r = run_in(
        dir.path(),
        &["identify", s(&run), "--input", "u", "--output", "status", "-o", s(&out)],
    );
    assert_eq!(code(&r), 2, "{}", stderr(&r));
    assert!(stderr(&r).contains("column status"), "{}", stderr(&r));
}

/// Issue 17: a time column in milliseconds gives a grid error with a hint about units.
#[test]
fn a_time_column_in_milliseconds_is_hinted_at() {
    let dir = tempfile::tempdir().unwrap();
    let u = lcg(7, 800);
    let mut text = String::from("t,u,y\n");
    for (t, v) in u.iter().enumerate() {
        let _ = writeln!(text, "{},{v},{}", t as f64 * 20.0, 0.5 * v);
    }
    let run = write(dir.path(), "ms.csv", &text);
    let out = dir.path().join("m.json");
    let r = run_in(
        dir.path(),
        &[
            "identify",
            s(&run),
            "--input",
            "u",
            "--output",
            "y",
            "--na",
            "2",
            "--nb",
            "2",
            "--order",
            "2",
            "-o",
            s(&out),
        ],
    );
    assert_eq!(code(&r), 2, "{}", stderr(&r));
    assert!(stderr(&r).contains("not in seconds"), "{}", stderr(&r));
}

#[test]
fn output_flags_old_and_new_spellings_give_the_same_model() {
    // Issue 15: -o/--output names the model file as in every command; the columns are
    // --input-column/--output-column. The old spellings (pipeline.md's `--input u_x --output
    // x_m -o model.json`, `--out`) still work, each with a note on stderr.
    let dir = tempfile::tempdir().unwrap();
    let run = write_run(dir.path(), "run.csv", 1500, 3, 1.0);
    let common = ["--order", "2", "--decimate", "1"];
    let with = |extra: &[&str]| {
        let mut args = vec!["identify", s(&run)];
        args.extend_from_slice(&common);
        args.extend_from_slice(extra);
        run_in(dir.path(), &args)
    };
    let new = with(&["--input-column", "u_x", "--output-column", "x_m", "--output", "new.json"]);
    assert_eq!(code(&new), 0, "{}", stderr(&new));
    assert!(!stderr(&new).contains("old spelling"), "{}", stderr(&new));
    let old = with(&["--input", "u_x", "--output", "x_m", "-o", "old.json"]);
    assert_eq!(code(&old), 0, "{}", stderr(&old));
    assert!(stderr(&old).contains("`--output COLUMN` next to `-o FILE` is the old spelling"));
    assert!(stderr(&old).contains("`--input` is the old spelling of `--input-column`"));
    let out = with(&["--out", "out.json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stderr(&out).contains("`--out` is the old spelling of `-o/--output`"));
    let strip = |name: &str| {
        let mut m = read_json(&dir.path().join(name));
        m.as_object_mut().unwrap().remove("provenance");
        m
    };
    assert_eq!(strip("new.json"), strip("old.json"));
    assert_eq!(strip("new.json"), strip("out.json"));
    // `--output x_m` alone: x_m is a column of the run, so the old meaning was likely meant;
    // refused before anything is written, with the fix.
    let o = with(&["--output", "x_m"]);
    assert_fails(
        &o,
        2,
        &["`x_m` is a column of", "--output-column x_m", "-o model.json"],
        &dir.path().join("x_m"),
    );
}

#[test]
fn the_default_order_is_the_pipeline_s_six() {
    let dir = tempfile::tempdir().unwrap();
    let run = write_run(dir.path(), "run.csv", 2000, 5, 1.0);
    let o = run_in(dir.path(), &["identify", s(&run), "--decimate", "1", "-o", "m.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let m = read_json(&dir.path().join("m.json"));
    assert_eq!(m["low_order"]["A"].as_array().unwrap().len(), 6);
}

#[test]
fn the_brief_form_leaves_the_expected_warnings_to_the_summary_and_records_them_all() {
    // XYTABLE_WARNINGS=brief (the Makefile's): identify prints no expected warning (bound
    // sums them up over the campaign), and the model records it all the same.
    let dir = tempfile::tempdir().unwrap();
    // Saturation in 10 of 3000 samples (under 1 %: expected, its rows left out).
    let burst = |t: usize, f: f64| if (1000..1010).contains(&t) { 246.0 } else { f };
    let run = write_burst_run(dir.path(), "clipped.csv", burst);
    let args = ["identify", s(&run), "--na", "4", "--nb", "4", "--order", "2"];
    let all = crate::support::bin()
        .current_dir(dir.path())
        .args(args)
        .args(["-o", "all.json"])
        .output()
        .unwrap();
    let brief = crate::support::bin()
        .current_dir(dir.path())
        .env("XYTABLE_WARNINGS", "brief")
        .args(args)
        .args(["-o", "brief.json"])
        .output()
        .unwrap();
    assert_eq!((code(&all), code(&brief)), (0, 0), "{}", stderr(&brief));
    let recorded = |name: &str| read_json(&dir.path().join(name))["warnings"].clone();
    assert_eq!(recorded("all.json"), recorded("brief.json"));
    let n_all = stderr(&all).matches("warning:").count();
    let n_brief = stderr(&brief).matches("warning:").count();
    assert!(n_brief < n_all, "brief {n_brief}, all {n_all}: {}", stderr(&brief));
}

/// Issue 18: one record with the camera and two shaft-end encoders, identified together
/// (`--output-column x_m,enc_r_x,enc_l_x`): one artifact, its own fields the camera's, the
/// common-pole model with a row per output, each further output with its own ARX model and
/// bound; valid against the schema, read back by `bound`; bad lists refused with exit 2.
#[test]
fn several_outputs_of_one_record_give_one_model_with_common_poles() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // One denominator 1 − 1.9q⁻¹ + 0.938q⁻², a numerator per output.
    let run = crate::support::write_three_output_record(d, "rec.csv", 11, 20, [1.0; 3]);
    let out = d.join("m.json");
    let identify = |columns: &str| {
        let args = ["identify", s(&run), "--input", "u_x", "--output-column", columns];
        let fixed = ["--na", "6", "--nb", "6", "--order", "2", "--decimate", "1", "-o", s(&out)];
        run_in(d, &[&args[..], &fixed[..]].concat())
    };
    let r = identify("x_m,enc_r_x,enc_l_x");
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let m = read_json(&out);
    assert_eq!(m["output"], "x_m");
    let outs = &m["outputs"];
    assert_eq!(outs["columns"], serde_json::json!(["x_m", "enc_r_x", "enc_l_x"]));
    let low = &outs["low_order"];
    assert_eq!(low["outputs"], outs["columns"]);
    assert_eq!(low["A"].as_array().unwrap().len(), 2);
    assert_eq!(low["C"].as_array().unwrap().len(), 3);
    let further = outs["further"].as_array().unwrap();
    assert_eq!(further.len(), 2);
    let den = |v: &serde_json::Value| -> Vec<f64> {
        serde_json::from_value(v["low_order_tf"]["den"].clone()).unwrap()
    };
    for (f, column) in further.iter().zip(["enc_r_x", "enc_l_x"]) {
        assert_eq!(f["output"], column);
        // One set of poles: every output's low-order denominator is the first's.
        assert_eq!(den(f), den(&m));
        assert!(f["grid"]["delta_n"].as_array().unwrap().len() > 10);
        assert!(f["provenance"].is_null());
    }
    // The poles are the record's to the noise level.
    let f = den(&m);
    assert!((f[1] + 1.9).abs() < 1e-2 && (f[2] - 0.938).abs() < 1e-2, "{f:?}");
    let schema =
        read_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/model.schema.json"));
    let validator = jsonschema::draft202012::new(&schema).expect("model schema compiles");
    let errors: Vec<String> = validator.iter_errors(&m).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "model.json against its schema: {errors:?}");
    let b = d.join("b.json");
    let r = run_in(d, &["bound", s(&out), "-o", s(&b)]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    // Same inputs, same bytes.
    let first = std::fs::read(&out).unwrap();
    assert_eq!(code(&identify("x_m,enc_r_x,enc_l_x")), 0);
    assert_eq!(std::fs::read(&out).unwrap(), first);
    // Bad lists: exit 2, naming the option or the column, and no output.
    std::fs::remove_file(&out).unwrap();
    for (columns, needles) in [
        ("x_m,x_m", &["--output-column", "x_m is named twice"][..]),
        ("x_m,,enc_l_x", &["--output-column", "empty"][..]),
        ("x_m,enc_nope", &["rec.csv", "enc_nope"][..]),
    ] {
        assert_fails(&identify(columns), 2, needles, &out);
    }
}

/// `--realisation-spread`: the distance of the two records' high-order models is recorded,
/// is in `delta_low`, and `bound` adds it to the cover with bias; of a record with itself it
/// is zero; on a linear system it is of the order of the noise (below the one-record 3σ Δn at
/// most grid points); without `--validate` the flag is refused (exit 2, naming it).
#[test]
fn the_realisation_spread_is_recorded_and_added_to_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    let run = write_run(dir.path(), "run.csv", 3000, 10, 1.0);
    let val = write_run(dir.path(), "val.csv", 3000, 50, 1.0);
    let identify = |val: &Path, spread: bool, out: &str| {
        let mut args = vec!["identify", s(&run), "--validate", s(val), "--na", "10", "--nb", "10"];
        args.extend(["--order", "2", "-o", out]);
        if spread {
            args.push("--realisation-spread");
        }
        let o = run_in(dir.path(), &args);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        read_json(&dir.path().join(out))
    };
    let get = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let plain = identify(&val, false, "plain.json");
    assert!(plain["grid"].get("realisation_spread").is_none());
    let m = identify(&val, true, "spread.json");
    crate::schemas::assert_valid("model", &m);
    let g = &m["grid"];
    let (dn, bias, spread, dl) =
        (get(&g["delta_n"]), get(&g["bias"]), get(&g["realisation_spread"]), get(&g["delta_low"]));
    assert_eq!(spread.len(), dn.len());
    // The estimation's model and bound are those without the flag.
    assert_eq!(plain["grid"]["delta_n"], g["delta_n"]);
    assert_eq!(plain["grid"]["bias"], g["bias"]);
    // delta_low is the three terms' sum, rounded: a few ε of it whatever the order.
    for k in 0..dn.len() {
        assert!(spread[k] >= 0.0);
        assert!((dl[k] - (dn[k] + bias[k] + spread[k])).abs() <= 4.0 * f64::EPSILON * dl[k]);
    }
    // Two realisations of a linear system: their models differ by the noise's error, of the
    // size of one record's 3σ bound or less (measured: the median ratio is 0.45, the largest 2.5).
    let mut ratio: Vec<f64> = (0..dn.len()).map(|k| spread[k] / dn[k]).collect();
    ratio.sort_by(f64::total_cmp);
    assert!(ratio[ratio.len() / 2] < 1.0, "median spread / Δn {}", ratio[ratio.len() / 2]);
    // Fig. 5.3b names what its upper bound holds.
    let svg = dir.path().join("m.svg");
    let o = run_in(
        dir.path(),
        &["identify", s(&run), "--validate", s(&val), "--realisation-spread", "-o", "m2.json"]
            .into_iter()
            .chain(["--svg", s(&svg)])
            .collect::<Vec<_>>(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("realisation spread"));
    // A record against itself: the same model twice.
    let same = identify(&run, true, "same.json");
    assert!(get(&same["grid"]["realisation_spread"]).iter().all(|&x| x == 0.0));
    // bound: one model is its own nominal, so its cover with bias is Δn + bias (+ spread).
    let cover = |model: &str, out: &str| {
        let o = run_in(dir.path(), &["bound", model, "-o", out]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        get(&read_json(&dir.path().join(out))["cover"])
    };
    // Four additions in a different order on the two sides: 8 ε of the cover.
    let (c0, c1) = (cover("plain.json", "b0.json"), cover("spread.json", "b1.json"));
    for k in 0..c0.len() {
        let expected = c0[k] + spread[k];
        assert!(
            (c1[k] - expected).abs() <= 8.0 * f64::EPSILON * expected,
            "{k}: {} {expected}",
            c1[k]
        );
    }
    // Without a second realisation the flag is refused.
    let out = dir.path().join("none.json");
    let o = run_in(dir.path(), &["identify", s(&run), "--realisation-spread", "-o", s(&out)]);
    assert_fails(&o, 2, &["--realisation-spread", "--validate"], &out);
}
