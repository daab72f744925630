//! Tests of [`crate::sim::experiment`]: determinism, the recorded signals and bad input.

use super::*;
use crate::linalg::Mat;
use crate::lti::StateSpace;
use crate::sim::dynamics::tests::default_plant;
use crate::sim::linearize;
use crate::sim::signals;
use nalgebra::Complex;

fn run(plant: &Plant, spring: usize, y: YSetting, signal: Signal, factor: usize) -> RunResult {
    let e = Experiment::with_spring(plant, spring, Axis::X, y, signal, 1).unwrap();
    simulate(plant, &e, &[], &SimOptions { substep_factor: factor, ..SimOptions::default() })
        .unwrap()
}

#[test]
fn first_loop_test_1_rms_errors_are_in_the_bands_of_plant_model_md() {
    // plant-model.md table: x test 1 RMS 50–100 mm (reference simulation ≈ 80 mm, peak
    // force 115 N); y test 1 RMS 2–5 mm (reference ≈ 3.5 mm). Error = r − a_m (Fig. 4.3).
    let p = default_plant();
    for spring in [7, 1] {
        let r = run(&p, spring, YSetting::Follow, Signal::Sine, 1);
        let (ex, ey) = (r.x.rms_tracking_error(), r.y.rms_tracking_error());
        assert!((0.050..0.100).contains(&ex), "spring {spring}: x {ex}");
        assert!((0.002..0.005).contains(&ey), "spring {spring}: y {ey}");
        assert_eq!(r.clips, [0, 0]);
    }
}

#[test]
fn conditioning_against_windup_pays_on_a_saturated_start() {
    // A sine of 0.3 m at 2.75 rad/s that starts at full velocity (0.83 m/s, no raised
    // cosine) saturates F_x at the start; a PI second loop u = r + 3(r − a_m) + 6∫(r − a_m)
    // winds up there without Hanus' conditioning. Measured: RMS 33.5 mm conditioned,
    // 37.6 mm unconditioned (the H∞ controller of iteration 1: 12.0 against 14.1 mm at
    // 0.2 m). The test asks for at least 5 % and that both runs clip.
    let p = default_plant();
    let t = 0.01;
    let pi = StateSpace::new(
        Mat::from_element(1, 1, 1.0),
        Mat::from_row_slice(1, 2, &[6.0 * t, -6.0 * t]),
        Mat::from_element(1, 1, 1.0),
        Mat::from_row_slice(1, 2, &[4.0, -3.0]),
        crate::lti::TimeBase::Discrete { dt: t },
    )
    .unwrap();
    let k = SecondLoop::new(&pi, p.sample_time_s).unwrap();
    assert!(k.is_conditioned());
    let n = 1200;
    let r_x: Vec<f64> = (0..n).map(|i| 0.3 * (2.75 * i as f64 * t).sin()).collect();
    let exp = Experiment {
        axis: Axis::X,
        k_n_per_m: 4600.0,
        spring: None,
        y: YSetting::Fixed(0.0),
        signal: Signal::Series { name: "step-start".into(), r_x: Some(r_x), r_y: None },
        seed: 1,
        duration_s: None,
    };
    let with = |anti_windup: bool| {
        let opts = SimOptions { anti_windup, ..SimOptions::default() };
        simulate(&p, &exp, &[(Axis::X, k.clone())], &opts).unwrap()
    };
    let (on, off) = (with(true), with(false));
    assert!(on.clips[0] > 0 && off.clips[0] > 0, "{:?} {:?}", on.clips, off.clips);
    let (e_on, e_off) = (on.x.rms_tracking_error(), off.x.rms_tracking_error());
    assert!(e_on < 0.95 * e_off, "conditioned {e_on} vs unconditioned {e_off}");
}

#[test]
fn halving_the_step_changes_the_rms_errors_by_less_than_one_percent() {
    // Issue 3, "Convergence": stiffest and softest spring, both test signals' worst case
    // (sine; y follows); halving h (twice the sub-steps).
    let p = default_plant();
    for spring in [1, 7] {
        let a = run(&p, spring, YSetting::Follow, Signal::Sine, 1);
        let b = run(&p, spring, YSetting::Follow, Signal::Sine, 2);
        assert_eq!(b.substeps, a.substeps.map(|n| 2 * n));
        for (ea, eb) in [
            (a.x.rms_tracking_error(), b.x.rms_tracking_error()),
            (a.y.rms_tracking_error(), b.y.rms_tracking_error()),
            (a.x.rms_true_error(), b.x.rms_true_error()),
        ] {
            assert!((ea - eb).abs() < 0.01 * eb, "spring {spring}: {ea} vs {eb}");
        }
    }
}

/// A reference that moves 0 → `to` with a raised cosine over 2 s and then holds.
fn move_and_hold(p: &Plant, to: f64, seconds: f64) -> Signal {
    let n = signals::sample_count(seconds, p.sample_time_s);
    let r = (0..n).map(|k| to * signals::raised_cosine(k as f64 * 0.01, 2.0)).collect();
    Signal::Series { name: "move".into(), r_x: Some(r), r_y: None }
}

#[test]
fn the_end_effector_stops_short_when_the_pd_force_cannot_beat_friction() {
    // Thesis 5.1.1 (Fig. 5.2): at rest the compensation W_c sign(v_m) is off, the PD must
    // overcome the full friction (35 N ± 20 %); with P = 360 N/m a static error up to
    // ≈ 0.1 m remains. Friction off: the error vanishes (to the camera's resolution).
    let p = default_plant();
    let e = |plant: &Plant| {
        let exp = Experiment {
            axis: Axis::X,
            k_n_per_m: 4600.0,
            spring: None,
            y: YSetting::Fixed(0.0),
            signal: move_and_hold(plant, 0.2, 12.0),
            seed: 1,
            duration_s: None,
        };
        simulate(plant, &exp, &[], &SimOptions::default()).unwrap()
    };
    let r = e(&p);
    let n = r.t.len();
    // At rest over the last 3 s: the true position does not change at all.
    let last = &r.x.e[n - 300..];
    assert!(last.iter().all(|&v| v == last[0]), "still moving: {} … {}", last[0], last[299]);
    // The static error is well above the camera's 0.07 mm and within what friction can
    // hold against the PD: P |e| ≤ max W_x1 + W_x2 = 35 N × 1.2.
    let err = (0.2 - last[0]).abs();
    let w_max = 35.0 * 1.2;
    assert!(err > 1e-3 && err * p.first_loop.x.p() <= w_max, "static error {err}");
    let mut free = p.clone();
    free.friction = false;
    let r = e(&free);
    let err_free = (0.2 - r.x.e[n - 1]).abs();
    assert!(err_free < 1e-3, "{err_free}");
}

#[test]
fn same_seed_same_run_different_seed_different_noise() {
    let mut p = default_plant();
    p.sensor.noise = true;
    let mut e = Experiment::with_spring(&p, 4, Axis::X, YSetting::Var, Signal::Ident, 5).unwrap();
    e.duration_s = Some(3.0);
    let a = simulate(&p, &e, &[], &SimOptions::default()).unwrap();
    let b = simulate(&p, &e, &[], &SimOptions::default()).unwrap();
    assert_eq!(a, b);
    e.seed = 6;
    let c = simulate(&p, &e, &[], &SimOptions::default()).unwrap();
    assert_ne!(a.x.m, c.x.m);
    assert_ne!(a.x.r, c.x.r);
}

/// The Fourier coefficient of `v` at ω over the samples `from..` (whole periods).
fn fourier(v: &[f64], omega: f64, from: usize, dt: f64) -> Complex<f64> {
    let period = (2.0 * std::f64::consts::PI / omega / dt).round() as usize;
    let len = (v.len() - from) / period * period;
    let mut s = Complex::new(0.0, 0.0);
    for (i, &x) in v[from..from + len].iter().enumerate() {
        let t = (from + i) as f64 * dt;
        s += Complex::new(0.0, -omega * t).exp() * x;
    }
    s / len as f64
}

#[test]
fn simulated_frequency_response_shows_the_torsion_and_belt_peaks() {
    // plant-model.md table: end-effector / rigid body at k = 4.6 kN/m: torsion peak
    // +13.5 dB at 24.9 rad/s at y = +0.25, ≥ 6 dB smaller at −0.25; belt peak +13.6 dB at
    // 69 rad/s at y = −0.25. Here from simulated data (friction and quantiser off, a sine u
    // through the first loop, X_e(ω)/F(ω) after the transient) against the linearisation.
    let mut p = default_plant();
    p.friction = false;
    p.sensor.quantise = false;
    let ratio_db = |y: f64, omega: f64| {
        let n = 800;
        let u: Vec<f64> = (0..n)
            .map(|k| {
                0.002
                    * signals::raised_cosine(k as f64 * 0.01, 0.5)
                    * (omega * k as f64 * 0.01).sin()
            })
            .collect();
        let exp = Experiment {
            axis: Axis::X,
            k_n_per_m: 4600.0,
            spring: None,
            y: YSetting::Fixed(y),
            signal: Signal::Series { name: "sine".into(), r_x: Some(u), r_y: None },
            seed: 1,
            duration_s: None,
        };
        let r = simulate(&p, &exp, &[], &SimOptions::default()).unwrap();
        // Start after 4 s: the slowest closed-loop pole (|z| = 0.978) has decayed 1e-4.
        let g = fourier(&r.x.e, omega, 400, 0.01) / fourier(&r.x.f, omega, 400, 0.01);
        // ZOH: the staircase force's fundamental is sinc(ωT/2) e^{−jωT/2} of its samples'.
        let h = omega * 0.005;
        let zoh = h.sin() / h;
        20.0 * (g.norm() / zoh * 39.4 * omega * omega).log10()
    };
    let lin_db = |y: f64, omega: f64| {
        let s = linearize::plant_x(&p, 4600.0, y).unwrap();
        let n = s.nstates();
        let m = nalgebra::DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            Complex::new(0.0, if i == j { omega } else { 0.0 }) - Complex::new(s.a[(i, j)], 0.0)
        });
        let x = m.lu().solve(&s.b.map(|v| Complex::new(v, 0.0))).unwrap();
        let g: Complex<f64> = (0..n).map(|j| x[(j, 0)] * s.c[(0, j)]).sum();
        20.0 * (g.norm() * 39.4 * omega * omega).log10()
    };
    let torsion_plus = ratio_db(0.25, 24.9);
    let torsion_minus = ratio_db(-0.25, 24.9);
    let belt_minus = ratio_db(-0.25, 69.0);
    assert!(torsion_plus > 10.0, "{torsion_plus}");
    assert!(torsion_plus - torsion_minus >= 6.0, "{torsion_plus} vs {torsion_minus}");
    assert!(belt_minus > 10.0, "{belt_minus}");
    // Simulator and linearisation agree: the integrator's (ωh)²/12 frequency warp at
    // h = 1 ms is 0.005 % at 25 rad/s; 0.2 dB covers the sampled Fourier estimate.
    for (sim, lin) in [
        (torsion_plus, lin_db(0.25, 24.9)),
        (torsion_minus, lin_db(-0.25, 24.9)),
        (belt_minus, lin_db(-0.25, 69.0)),
    ] {
        assert!((sim - lin).abs() < 0.2, "{sim} vs {lin}");
    }
}

#[test]
fn a_controller_reads_its_inputs_by_column_name() {
    // The PI of the conditioning test with its inputs in the order [x_m, r_x]: the same
    // forces (to the rounding of the reordered sums) as in the order [r_x, x_m].
    let p = default_plant();
    let t = 0.01;
    let pi = |b: [f64; 2], d: [f64; 2], m: usize| {
        let mut bb = b.to_vec();
        let mut dd = d.to_vec();
        bb.resize(m, 0.0);
        dd.resize(m, 0.0);
        StateSpace::new(
            Mat::from_element(1, 1, 1.0),
            Mat::from_row_slice(1, m, &bb),
            Mat::from_element(1, 1, 1.0),
            Mat::from_row_slice(1, m, &dd),
            crate::lti::TimeBase::Discrete { dt: t },
        )
        .unwrap()
    };
    let k = SecondLoop::new(&pi([6.0 * t, -6.0 * t], [4.0, -3.0], 2), t).unwrap();
    let names = |c: &[&str]| c.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let swapped = SecondLoop::with_inputs(
        &pi([-6.0 * t, 6.0 * t], [-3.0, 4.0], 2),
        t,
        &names(&["x_m", "r_x"]),
        Axis::X,
    )
    .unwrap();
    let mut e = Experiment::with_spring(&p, 7, Axis::X, YSetting::Follow, Signal::Sine, 1).unwrap();
    e.duration_s = Some(2.0);
    let opts = SimOptions::default();
    let a = simulate(&p, &e, &[(Axis::X, k)], &opts).unwrap();
    let b = simulate(&p, &e, &[(Axis::X, swapped)], &opts).unwrap();
    let worst = a.x.f.iter().zip(&b.x.f).map(|(u, v)| (u - v).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
    // A column the simulator does not measure is refused, naming it and what it measures.
    for (column, other) in [("x_e", "the true position"), ("y_m", "the other axis' camera")] {
        let three = SecondLoop::with_inputs(
            &pi([6.0 * t, -6.0 * t], [4.0, -3.0], 3),
            t,
            &names(&["r_x", "x_m", column]),
            Axis::X,
        )
        .unwrap();
        match simulate(&p, &e, &[(Axis::X, three)], &opts) {
            Err(err @ SimError::UnmeasuredInput { axis: "x", encoders_off: false, .. }) => {
                let msg = err.to_string();
                assert!(msg.contains(column), "{other}: {msg}");
                assert!(msg.contains("r_x, x_m, enc_r_x, enc_l_x, enc_y"), "{other}: {msg}");
            }
            other => panic!("expected the unmeasured column, got {other:?}"),
        }
    }
}

/// A run of spring `spring` on the sine test with x driven and y fixed at `y` (or
/// following), of `seconds`.
fn sine_run(p: &Plant, k_n_per_m: f64, y: YSetting, seconds: f64) -> RunResult {
    let mut e = Experiment::with_spring(p, 7, Axis::X, y, Signal::Sine, 1).unwrap();
    e.k_n_per_m = k_n_per_m;
    e.spring = None;
    e.duration_s = Some(seconds);
    simulate(p, &e, &[], &SimOptions::default()).unwrap()
}

fn column<'a>(r: &'a RunResult, name: &str) -> &'a [f64] {
    &r.encoders.iter().find(|e| e.column == name).unwrap_or_else(|| panic!("{name}")).values
}

#[test]
fn the_encoders_are_recorded_quantised_to_their_resolution() {
    let p = default_plant();
    assert!(p.encoders.enabled && p.encoders.quantise);
    assert_eq!(p.encoders.quantisation_m, 1e-5);
    let r = sine_run(&p, 4600.0, YSetting::Follow, 4.0);
    let cols: Vec<&str> = r.encoders.iter().map(|e| e.column).collect();
    assert_eq!(cols, ["enc_r_x", "enc_l_x", "enc_y"]);
    // The encoders do not act on the plant: the same run with them unquantised is the same
    // motion, and each reading is the unquantised one rounded to 10 µm.
    let mut raw_plant = p.clone();
    raw_plant.encoders.quantise = false;
    let raw = sine_run(&raw_plant, 4600.0, YSetting::Follow, 4.0);
    assert_eq!((&r.x, &r.y), (&raw.x, &raw.y));
    let d = p.encoders.quantisation_m;
    let mut moved = 0;
    for (q, v) in r.encoders.iter().zip(&raw.encoders) {
        assert_eq!(q.values.len(), r.t.len());
        for (&a, &b) in q.values.iter().zip(&v.values) {
            assert_eq!(a, d * (b / d).round(), "{}", q.column);
            assert!((a - b).abs() <= 0.5 * d * (1.0 + 1e-9), "{}: {a} vs {b}", q.column);
            moved += usize::from(a != b);
        }
    }
    assert!(moved > 1000, "the unquantised readings are off the grid: {moved}");
    // A coarser resolution rounds coarser.
    let mut coarse = p.clone();
    coarse.encoders.quantisation_m = 1e-3;
    let c = sine_run(&coarse, 4600.0, YSetting::Follow, 4.0);
    for (q, v) in c.encoders.iter().zip(&raw.encoders) {
        for (&a, &b) in q.values.iter().zip(&v.values) {
            assert!(
                (a - b).abs() <= 0.5e-3 * (1.0 + 1e-9)
                    && (a / 1e-3 - (a / 1e-3).round()).abs() < 1e-9
            );
        }
    }
}

#[test]
fn the_encoders_read_the_shaft_ends_and_the_pulley_with_no_latency() {
    // Stiff belts: θ_L = x1 and θ_R = x2 (eq. 4.1's three bodies), so the end-effector is
    // exactly x_e = (1 − λ) enc_l_x + λ enc_r_x at the same sample (unquantised): any
    // latency of the encoders would break the identity while the table moves.
    let mut p = default_plant();
    p.encoders.quantise = false;
    let mut stiff = p.clone();
    stiff.x.k_belt_n_per_m = None;
    for y in [-0.25, 0.1] {
        let r = sine_run(&stiff, 4600.0, YSetting::Fixed(y), 3.0);
        let lambda = stiff.lambda(y);
        let (er, el) = (column(&r, "enc_r_x"), column(&r, "enc_l_x"));
        let mut worst_late: f64 = 0.0;
        for k in 0..r.t.len() {
            let x_e = (1.0 - lambda) * el[k] + lambda * er[k];
            assert!((x_e - r.x.e[k]).abs() <= 1e-12, "y = {y}, k = {k}: {x_e} vs {}", r.x.e[k]);
            if k > 0 {
                let late = (1.0 - lambda) * el[k - 1] + lambda * er[k - 1];
                worst_late = worst_late.max((late - r.x.e[k]).abs());
            }
        }
        // One sample late would be off by the motion of a sample (≈ 5 mm/s × 10 ms).
        assert!(worst_late > 1e-4, "{worst_late}");
        // The torsion spring between the two ends: the motor end leads the left end.
        let twist = er.iter().zip(el).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(twist > 1e-4, "{twist}");
    }
    // With belts and the stiffest spring of Table 5.1 the two ends turn together (the
    // torsion stretch F/k ≤ 150 N / 2.1e6 N/m ≈ 70 µm), and both follow the end-effector
    // within the belt stretch (F/k_b ≤ 150 N / 25 kN/m = 6 mm).
    let r = sine_run(&p, p.springs_n_per_m[0], YSetting::Follow, 6.0);
    let f_max = r.x.f.iter().map(|f| f.abs()).fold(0.0, f64::max);
    let (er, el) = (column(&r, "enc_r_x"), column(&r, "enc_l_x"));
    let twist = er.iter().zip(el).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(twist <= 2.0 * f_max / p.springs_n_per_m[0], "twist {twist}, F {f_max}");
    let kb = p.x.k_belt_n_per_m.unwrap();
    let stretch = er.iter().zip(&r.x.e).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(stretch > 1e-4 && stretch <= 2.0 * f_max / kb, "stretch {stretch}, F {f_max}");
    // The y encoder is the pulley, ahead of the end-effector by the belt's stretch.
    let ey = column(&r, "enc_y");
    let fy_max = r.y.f.iter().map(|f| f.abs()).fold(0.0, f64::max);
    let stretch_y = ey.iter().zip(&r.y.e).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(
        stretch_y > 1e-6 && stretch_y <= 2.0 * fy_max / p.y.k_belt_n_per_m,
        "stretch {stretch_y}, F {fy_max}"
    );
    // At rest at the start every coordinate is at the reference's initial position.
    assert_eq!([er[0], el[0], ey[0]], [r.x.e[0], r.x.e[0], r.y.e[0]]);
}

#[test]
fn encoders_off_record_nothing_and_leave_the_run_as_it_was() {
    let p = default_plant();
    let mut off = p.clone();
    off.encoders.enabled = false;
    let a = sine_run(&p, 4600.0, YSetting::Follow, 2.0);
    let b = sine_run(&off, 4600.0, YSetting::Follow, 2.0);
    assert!(b.encoders.is_empty());
    assert_eq!((&a.x, &a.y, a.clips), (&b.x, &b.y, b.clips));
}

#[test]
fn a_second_loop_reads_the_encoders_of_the_same_sample() {
    // u = r − 0.5 x_m + 0.5 enc_r_x (a state that does nothing): the recorded u is that sum
    // of the sample's own readings, so the law saw the encoder of sample k, not k − 1.
    let p = default_plant();
    let t = p.sample_time_s;
    let names = |c: &[&str]| c.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let law = |columns: &[&str], d: &[f64]| {
        let m = columns.len();
        let sys = StateSpace::new(
            Mat::from_element(1, 1, 0.5),
            Mat::zeros(1, m),
            Mat::zeros(1, 1),
            Mat::from_row_slice(1, m, d),
            crate::lti::TimeBase::Discrete { dt: t },
        )
        .unwrap();
        let axis = if columns.contains(&"r_y") { Axis::Y } else { Axis::X };
        SecondLoop::with_inputs(&sys, t, &names(columns), axis).unwrap()
    };
    let mut e = Experiment::with_spring(&p, 7, Axis::X, YSetting::Follow, Signal::Sine, 1).unwrap();
    e.duration_s = Some(3.0);
    let opts = SimOptions::default();
    let kx = law(&["r_x", "x_m", "enc_r_x"], &[1.0, -0.5, 0.5]);
    let ky = law(&["enc_y", "y_m", "r_y"], &[0.3, -0.3, 1.0]);
    let r = simulate(&p, &e, &[(Axis::X, kx.clone()), (Axis::Y, ky)], &opts).unwrap();
    assert_eq!(r.clips, [0, 0]);
    let (er, ey) = (column(&r, "enc_r_x"), column(&r, "enc_y"));
    let mut late = 0.0_f64;
    for k in 0..r.t.len() {
        let ux = r.x.r[k] - 0.5 * r.x.m[k] + 0.5 * er[k];
        assert!((r.x.u[k] - ux).abs() <= 1e-15, "k = {k}: {} vs {ux}", r.x.u[k]);
        let uy = 0.3 * ey[k] - 0.3 * r.y.m[k] + r.y.r[k];
        assert!((r.y.u[k] - uy).abs() <= 1e-15, "k = {k}: {} vs {uy}", r.y.u[k]);
        if k > 0 {
            late = late.max((r.x.u[k] - (r.x.r[k] - 0.5 * r.x.m[k] + 0.5 * er[k - 1])).abs());
        }
    }
    assert!(late > 1e-5, "{late}");
    // The encoder term changes the run (the controller really reads it).
    let plain = law(&["r_x", "x_m"], &[1.0, -0.5]);
    let q = simulate(&p, &e, &[(Axis::X, plain)], &opts).unwrap();
    assert_ne!(q.x.f, r.x.f);
    // With the encoders switched off the same controller is refused, saying why.
    let mut off = p.clone();
    off.encoders.enabled = false;
    match simulate(&off, &e, &[(Axis::X, kx)], &opts) {
        Err(err @ SimError::UnmeasuredInput { axis: "x", encoders_off: true, .. }) => {
            let msg = err.to_string();
            for needle in ["enc_r_x", "switched off", ".encoders.enabled", "reads r_x, x_m"] {
                assert!(msg.contains(needle), "{needle}: {msg}");
            }
            assert!(!msg.contains("enc_l_x"), "{msg}");
        }
        other => panic!("expected the unmeasured encoder, got {other:?}"),
    }
}

/// The first loop with the motor encoder blended into its measurement (α = 0.4) is the
/// system its linearisation describes, as exactly as the thesis' camera-only loop is its
/// own: with friction, noise and both quantisers off, a small sine at the soft spring's
/// torsion frequency (24 rad/s, k = 4.6 kN/m, y = +0.25 m) gives the simulated camera
/// reading and PD force of the linearised first loop to within twice the camera-only loop's
/// own misfit (the integrator's; measured 6e-4 and 2e-4 of the peaks with the blend), and
/// the run against the camera-only linearisation misses by more than the peak (2.3).
#[test]
fn the_blended_first_loop_is_its_linearisation() {
    let mut base = default_plant();
    base.friction = false;
    base.sensor.quantise = false;
    base.sensor.noise = false;
    base.encoders.quantise = false;
    let n = 800;
    let u: Vec<f64> = (0..n)
        .map(|k| {
            0.002 * signals::raised_cosine(k as f64 * 0.01, 0.5) * (24.0 * k as f64 * 0.01).sin()
        })
        .collect();
    let run = |plant: &Plant| {
        let exp = Experiment {
            axis: Axis::X,
            k_n_per_m: 4600.0,
            spring: None,
            y: YSetting::Fixed(0.25),
            signal: Signal::Series { name: "sine".into(), r_x: Some(u.clone()), r_y: None },
            seed: 1,
            duration_s: None,
        };
        simulate(plant, &exp, &[], &SimOptions::default()).unwrap()
    };
    let response = |plant: &Plant| {
        let s = linearize::first_loop_x_outputs(plant, 4600.0, 0.25).unwrap();
        let mut x = nalgebra::DVector::zeros(s.nstates());
        let mut out = Vec::with_capacity(n);
        for &uk in &u {
            let y = &s.c * &x + &s.d * uk;
            out.push((y[0], y[1]));
            x = &s.a * &x + &s.b * uk;
        }
        out
    };
    // Max |sim − lin| of the camera reading and the PD force, relative to their peaks.
    let misfit = |r: &RunResult, lin: &[(f64, f64)]| {
        let peak = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let dm = r.x.m.iter().zip(lin).map(|(a, l)| (a - l.0).abs()).fold(0.0, f64::max);
        let df = r.x.f_pd.iter().zip(lin).map(|(a, l)| (a - l.1).abs()).fold(0.0, f64::max);
        (dm / peak(&r.x.m), df / peak(&r.x.f_pd))
    };
    let mut blended = base.clone();
    blended.first_loop.x.encoder_weight = 0.4;
    let (rb, r0) = (run(&blended), run(&base));
    let (m0, f0) = misfit(&r0, &response(&base));
    let (mb, fb) = misfit(&rb, &response(&blended));
    assert!(mb <= 2.0 * m0 && fb <= 2.0 * f0, "blend {mb}, {fb}; camera only {m0}, {f0}");
    let (mx, fx) = misfit(&rb, &response(&base));
    assert!(mx > 1.0 && fx > 1.0, "the blended run against the camera-only model: {mx}, {fx}");
}
