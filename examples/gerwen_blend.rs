//! The first loop with the motor encoder blended into its measurement (the thesis' chapter 6
//! recommendation, after [Gerwen 1990]: 40 % motor and 60 % end-effector feedback):
//! `p_m[k] = α θ_R[k] + (1 − α) a_m[k]` in eq. 4.5 (`first_loop.x.encoder_weight`),
//! linearised (friction off) at every spring of the plant file and y ∈ {−0.25, −0.125, 0,
//! 0.125, 0.25}; prints per α the least damping ζ = −ln|z| / |ln z| of the closed first loop's
//! poles, where it is, and the largest pole modulus.
//!
//! Usage: `cargo run --release --example gerwen_blend -- PLANT.json [α …]`

use xytable::lti::poles::poles;
use xytable::sim::linearize::first_loop_x;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: gerwen_blend PLANT.json [α …]");
        std::process::exit(2);
    };
    let (mut plant, _) = match xytable::io::plant::read_plant(std::path::Path::new(path)) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("gerwen_blend: {e}");
            std::process::exit(2);
        }
    };
    let alphas: Vec<f64> = if args.len() > 1 {
        args[1..].iter().map(|a| a.parse().expect("α is a number")).collect()
    } else {
        vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    };
    let dt = plant.sample_time_s;
    for alpha in alphas {
        plant.first_loop.x.encoder_weight = alpha;
        let mut worst = (f64::INFINITY, 0.0, 0.0, 0.0);
        let mut rmax: f64 = 0.0;
        for &k in &plant.springs_n_per_m {
            for y in [-0.25, -0.125, 0.0, 0.125, 0.25] {
                let cl = first_loop_x(&plant, k, y).expect("a linearisation");
                for z in poles(&cl).expect("the poles") {
                    rmax = rmax.max(z.norm());
                    if z.norm() < 1e-9 {
                        continue;
                    }
                    let s = z.ln() / dt;
                    let zeta = -s.re / s.norm();
                    if zeta < worst.0 {
                        worst = (zeta, s.norm(), k, y);
                    }
                }
            }
        }
        println!(
            "α = {alpha:.2}: least ζ {:.4} at {:.1} rad/s (k = {:.1} kN/m, y = {:+.3} m), max |z| {:.5}",
            worst.0,
            worst.1,
            worst.2 / 1e3,
            worst.3,
            rmax
        );
    }
}
