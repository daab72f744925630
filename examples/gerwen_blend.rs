//! The first loop with the motor encoder blended into its measured position (the thesis'
//! chapter 6 recommendation, after [Gerwen 1990]: 40 % motor and 60 % end-effector feedback):
//! `p_m[k] = α θ_R[k] + (1 − α) a_e[k − L]` in eq. 4.5, linearised (friction off) at every
//! spring of the plant file and y ∈ {−0.25, −0.125, 0, 0.125, 0.25}; prints per α the least
//! damping ζ = −ln|z| / |ln z| of the closed first loop's poles, where it is, and the largest
//! pole modulus.
//!
//! Usage: `cargo run --release --example gerwen_blend -- PLANT.json [α …]`

use xytable::linalg::Mat;
use xytable::lti::poles::poles;
use xytable::lti::{StateSpace, TimeBase};
use xytable::sim::linearize::{plant_x, zoh};
use xytable::sim::plant::PdAxis;

/// The first loop closed around the continuous x plant (F → a_e, its first coordinate θ_R)
/// with the blended measurement; input u, output a_e.
fn close_blended(pc: &StateSpace, pd: &PdAxis, dt: f64, latency: usize, alpha: f64) -> StateSpace {
    let (ad, bd) = zoh(pc, dt);
    let np = pc.nstates();
    let nd = latency + 1;
    // [plant; a_e[k−1] … a_e[k−L−1]; θ_R[k−1]; u[k−1]]
    let (ith, iu) = (np + nd, np + nd + 1);
    let ns = np + nd + 2;
    let ce = pc.c.row(0).into_owned();
    let mut cam = Mat::zeros(1, ns);
    if latency == 0 {
        cam.view_mut((0, 0), (1, np)).copy_from(&ce);
    } else {
        cam[(0, np + latency - 1)] = 1.0;
    }
    let mut cam_prev = Mat::zeros(1, ns);
    cam_prev[(0, np + latency)] = 1.0;
    let mut th = Mat::zeros(1, ns);
    th[(0, 0)] = 1.0;
    let mut th_prev = Mat::zeros(1, ns);
    th_prev[(0, ith)] = 1.0;
    let pm = &cam * (1.0 - alpha) + &th * alpha;
    let pm_prev = &cam_prev * (1.0 - alpha) + &th_prev * alpha;
    let (p, d) = (pd.p(), pd.d() / dt);
    let mut f_row = &pm * (-(p + d)) + &pm_prev * d;
    f_row[(0, iu)] -= d;
    let f_u = p + d;
    let mut a = Mat::zeros(ns, ns);
    let mut b = Mat::zeros(ns, 1);
    a.view_mut((0, 0), (np, np)).copy_from(&ad);
    let bf = &bd * &f_row;
    let mut top = a.view_mut((0, 0), (np, ns));
    top += &bf;
    b.view_mut((0, 0), (np, 1)).copy_from(&(&bd * f_u));
    a.view_mut((np, 0), (1, np)).copy_from(&ce);
    for j in 1..nd {
        a[(np + j, np + j - 1)] = 1.0;
    }
    a[(ith, 0)] = 1.0;
    b[(iu, 0)] = 1.0;
    let mut c = Mat::zeros(1, ns);
    c.view_mut((0, 0), (1, np)).copy_from(&ce);
    StateSpace::new(a, b, c, Mat::zeros(1, 1), TimeBase::Discrete { dt }).unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (plant, _) = xytable::io::plant::read_plant(std::path::Path::new(&args[0])).unwrap();
    let alphas: Vec<f64> = if args.len() > 1 {
        args[1..].iter().map(|a| a.parse().unwrap()).collect()
    } else {
        vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    };
    let dt = plant.sample_time_s;
    for alpha in alphas {
        let mut worst = (f64::INFINITY, 0.0, 0.0, 0.0);
        let mut rmax: f64 = 0.0;
        for &k in &plant.springs_n_per_m {
            for y in [-0.25, -0.125, 0.0, 0.125, 0.25] {
                let pc = plant_x(&plant, k, y).unwrap();
                let cl = close_blended(
                    &pc,
                    &plant.first_loop.x,
                    dt,
                    plant.sensor.latency_samples,
                    alpha,
                );
                for z in poles(&cl).unwrap() {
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
            worst.0, worst.1, worst.2 / 1e3, worst.3, rmax
        );
    }
}
