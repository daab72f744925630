//! Running many experiments in parallel on the available cores.
//!
//! Purpose: apply a job (simulate one experiment and, in the command line, write its files)
//! to every index 0 … n−1 on `threads` worker threads, returning the results in index order;
//! the output does not depend on the number of threads or on scheduling (each run is
//! deterministic and seeded by its own experiment).
//!
//! Method: `std::thread::scope` workers take the next index from an atomic counter (dynamic
//! load balancing: stiff-spring runs take ~4× longer than soft ones); a callback reports
//! each finished job (for a progress bar).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The number of worker threads to use: the available parallelism, at most `jobs`.
pub fn default_threads(jobs: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    cores.min(jobs).max(1)
}

/// Runs `job(i)` for every `i < n` on `threads` threads; `done()` is called after each job.
/// Results are returned in index order.
pub fn run_parallel<T, F, D>(n: usize, threads: usize, job: F, done: D) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
    D: Fn() + Sync,
{
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1).min(n.max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let r = job(i);
                slots.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                done();
            });
        }
    });
    slots
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every index was run"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::dynamics::tests::default_plant;
    use crate::sim::experiment::{simulate, Experiment, Signal, SimOptions, YSetting};
    use crate::sim::Axis;

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let p = default_plant();
        let exps: Vec<Experiment> = [7usize, 4, 1]
            .iter()
            .map(|&s| {
                let mut e =
                    Experiment::with_spring(&p, s, Axis::X, YSetting::Follow, Signal::Sine, 3)
                        .unwrap();
                e.duration_s = Some(1.0);
                e
            })
            .collect();
        let count = AtomicUsize::new(0);
        let run = |threads| {
            run_parallel(
                exps.len(),
                threads,
                |i| simulate(&p, &exps[i], &[], &SimOptions::default()).unwrap(),
                || {
                    count.fetch_add(1, Ordering::Relaxed);
                },
            )
        };
        let one = run(1);
        let two = run(2);
        assert_eq!(one, two);
        assert_eq!(count.load(Ordering::Relaxed), 6);
    }
}

#[cfg(test)]
mod speed {
    use super::*;
    use crate::sim::dynamics::tests::default_plant;
    use crate::sim::experiment::{simulate, SimOptions};
    use std::time::Instant;

    /// Issue 3, "Speed": one 50 s experiment ≤ 50 ms on one core (the stiffest spring, the
    /// most sub-steps), the whole x identification campaign ≤ 3 s per 44 runs on 2 cores (the
    /// budget was set for the thesis' 44; the campaign has 60 since the ends of the beam are
    /// identified at every spring) (simulation only; file writing is measured with the release
    /// binary). Run with
    /// `cargo test --release --lib sim::campaign::speed -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn speed_budget() {
        let p = default_plant();
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/campaigns/ident-x.json");
        let c = crate::io::campaign::read_campaign(std::path::Path::new(path), &p).unwrap();
        let stiff = c.experiments.iter().find(|e| e.spring == Some(1)).unwrap();
        // The fastest of 10 repetitions: on a shared machine the others include waiting.
        let single = (0..10)
            .map(|_| {
                let t0 = Instant::now();
                simulate(&p, stiff, &[], &SimOptions::default()).unwrap();
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min);
        let t0 = Instant::now();
        let runs = run_parallel(
            c.experiments.len(),
            2,
            |i| simulate(&p, &c.experiments[i], &[], &SimOptions::default()).unwrap(),
            || {},
        );
        let campaign = t0.elapsed().as_secs_f64();
        println!(
            "single 50 s run (spring 1): {:.1} ms; {} runs on 2 threads: {:.2} s",
            single * 1e3,
            runs.len(),
            campaign
        );
        assert_eq!(runs.len(), 60);
        assert!(single <= 0.050, "{single} s");
        assert!(campaign <= 3.0 * 60.0 / 44.0, "{campaign} s");
    }
}
