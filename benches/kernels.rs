//! `make bench`: median wall-clock times of the numerical kernels and stages on thesis-sized
//! and scaling problems, printed as a Markdown table (and written to `bench/results.md`
//! when `XYTABLE_BENCH_OUT` names a file).
//!
//! A small harness of our own (criterion's statistics are not needed for medians and would
//! double the build): each case runs for at least `MIN_TIME` and `MIN_RUNS` times after one
//! warm-up call; the median is reported. Times are never asserted: the table is for
//! comparing ratios (e.g. the O(n³) growth of the dense kernels) on one machine.

use std::hint::black_box;
use std::time::{Duration, Instant};
use xytable::linalg::lyapunov::lyap_continuous;
use xytable::linalg::riccati::care_schur;
use xytable::linalg::Mat;
use xytable::lti::gram::hankel_singular_values;
use xytable::lti::norms::hinf_norm;
use xytable::lti::{StateSpace, TimeBase};
use xytable::reduce::balred_schur;

const MIN_RUNS: usize = 5;
const MIN_TIME: Duration = Duration::from_millis(300);

/// SplitMix64: a deterministic generator for the test matrices.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn mat(&mut self, r: usize, c: usize) -> Mat {
        Mat::from_fn(r, c, |_, _| self.next())
    }
}

/// A random stable system: A = S − (‖S‖₂ + 0.1) I shifts every eigenvalue into Re < 0.
fn stable_system(n: usize, m: usize, p: usize, seed: u64) -> StateSpace {
    let mut rng = Rng(seed);
    let s = rng.mat(n, n);
    let shift = s.norm() / (n as f64).sqrt() + 0.1;
    let a = &s - Mat::identity(n, n) * (shift * 1.5);
    StateSpace::new(a, rng.mat(n, m), rng.mat(p, n), Mat::zeros(p, m), TimeBase::Continuous)
        .expect("valid system")
}

fn median_time(mut f: impl FnMut()) -> (Duration, usize) {
    f();
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < MIN_RUNS || start.elapsed() < MIN_TIME {
        let t = Instant::now();
        f();
        times.push(t.elapsed());
        if times.len() >= 10_000 {
            break;
        }
    }
    times.sort();
    (times[times.len() / 2], times.len())
}

fn fmt(d: Duration) -> String {
    let us = d.as_secs_f64() * 1e6;
    if us < 1000.0 {
        format!("{us:.1} µs")
    } else {
        format!("{:.2} ms", us / 1000.0)
    }
}

fn main() {
    let mut rows: Vec<(String, Duration, usize)> = Vec::new();
    let mut add = |name: String, f: &mut dyn FnMut()| {
        let (t, runs) = median_time(f);
        eprintln!("{name}: {}", fmt(t));
        rows.push((name, t, runs));
    };
    for n in [10, 20, 50, 100] {
        let sys = stable_system(n, 2, 2, n as u64);
        let q = &sys.c.transpose() * &sys.c;
        let r = Mat::identity(2, 2);
        add(format!("CARE (care_schur) n = {n}"), &mut || {
            black_box(care_schur(&sys.a, &sys.b, &q, &r, None).expect("CARE solves"));
        });
        let bbt = &sys.b * sys.b.transpose();
        add(format!("Lyapunov (lyap_continuous) n = {n}"), &mut || {
            black_box(lyap_continuous(&sys.a, &bbt).expect("Lyapunov solves"));
        });
        add(format!("H∞ norm (hinf_norm) n = {n}"), &mut || {
            black_box(hinf_norm(&sys).expect("stable"));
        });
        add(format!("Hankel singular values n = {n}"), &mut || {
            black_box(hankel_singular_values(&sys).expect("stable"));
        });
        add(format!("balanced truncation (balred_schur) n = {n} → {}", n / 4), &mut || {
            black_box(balred_schur(&sys, n / 4).expect("reduces"));
        });
    }
    for n in [200, 500] {
        let sys = stable_system(n, 1, 1, n as u64);
        add(format!("balanced truncation (balred_schur) n = {n} → 20"), &mut || {
            black_box(balred_schur(&sys, 20).expect("reduces"));
        });
    }
    let mut table = String::from("| case | median | runs |\n|---|---|---|\n");
    for (name, t, runs) in &rows {
        table.push_str(&format!("| {name} | {} | {runs} |\n", fmt(*t)));
    }
    println!("{table}");
    if let Ok(path) = std::env::var("XYTABLE_BENCH_OUT") {
        let machine = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown CPU".to_string());
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let text = format!(
            "# xytable benchmarks\n\nMachine: {machine}, {cores} cores. Medians of at least {MIN_RUNS} runs and {} ms per case (`make bench`).\n\n{table}",
            MIN_TIME.as_millis()
        );
        std::fs::write(&path, text).expect("bench results written");
    }
}
