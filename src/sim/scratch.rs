#[cfg(test)]
mod t {
    use crate::sim::*;
    use crate::sim::dynamics::tests::default_plant;
    use crate::sim::linearize::*;
    #[test]
    #[ignore]
    fn explore() {
        let p = default_plant();
        for y in [0.25, -0.25] {
            let s = first_loop_x(&p, 4600.0, y).unwrap();
            let ev = s.a.complex_eigenvalues();
            let mut v: Vec<_> = ev.iter().map(|z| (z.norm(), z.im.atan2(z.re).abs()/0.01)).collect();
            v.sort_by(|a,b| b.0.partial_cmp(&a.0).unwrap());
            println!("y={y}: {:?}", &v[..6]);
            // FRF ratio end-effector/rigid
            let pc = plant_x(&p, 4600.0, y).unwrap();
            let mut best = (0.0, 0.0); let mut best2=(0.0,0.0);
            for i in 0..2000 {
                let w = 5.0 * (200.0f64/5.0).powf(i as f64/1999.0);
                let n = pc.nstates();
                let mut m = nalgebra::DMatrix::<nalgebra::Complex<f64>>::zeros(n,n);
                for a in 0..n { for b in 0..n { m[(a,b)] = nalgebra::Complex::new(-pc.a[(a,b)],0.0);} m[(a,a)] += nalgebra::Complex::new(0.0,w);}
                let bb = pc.b.map(|x| nalgebra::Complex::new(x,0.0));
                let x = m.lu().solve(&bb).unwrap();
                let g: nalgebra::Complex<f64> = (0..n).map(|j| x[(j,0)]*pc.c[(0,j)]).sum();
                let rigid = 1.0/(39.4*w*w);
                let db = 20.0*(g.norm()/rigid).log10();
                if w < 40.0 && db > best.0 { best = (db, w); }
                if w > 40.0 && db > best2.0 { best2 = (db, w); }
            }
            println!("  frf peak <40: {:?}  >40: {:?}", best, best2);
        }
        let sy = first_loop_y(&p).unwrap();
        println!("y max |z| {}", sy.a.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max));
        let opts = SimOptions::default();
        for (spring, ys) in [(7, YSetting::Follow), (1, YSetting::Follow), (7, YSetting::Fixed(0.25))] {
            for sig in [Signal::Sine, Signal::Sweep] {
                let e = Experiment::with_spring(&p, spring, Axis::X, ys.clone(), sig.clone(), 1).unwrap();
                let t0 = std::time::Instant::now();
                let r = simulate(&p, &e, &[], &opts).unwrap();
                let el = t0.elapsed();
                let r2 = simulate(&p, &e, &[], &SimOptions { substep_factor: 2 }).unwrap();
                let fmax = r.x.f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                println!("{} : x rms {:.2} mm (true {:.2}) y rms {:.2} mm (true {:.2}) clips {:?} Fmax {fmax:.1} sub {:?} [{:?}] halved x {:.3} y {:.3}", e.name(), r.x.rms_tracking_error()*1e3, r.x.rms_true_error()*1e3, r.y.rms_tracking_error()*1e3, r.y.rms_true_error()*1e3, r.clips, r.substeps, el, r2.x.rms_tracking_error()*1e3, r2.y.rms_tracking_error()*1e3);
            }
        }
        for (amp, clock) in [(0.75, 0.03), (0.9, 0.03)] {
            let mut q = p.clone();
            q.signals.ident_x.block_amplitude_m_per_s = amp; q.signals.ident_x.block_clock_s = clock; q.signals.ident_y.block_clock_s = clock;
            for spring in [1, 4, 7] {
              for seed in [1, 2, 3] {
                let e = Experiment::with_spring(&q, spring, Axis::X, YSetting::Var, Signal::Ident, seed).unwrap();
                let t0 = std::time::Instant::now();
                let r = simulate(&q, &e, &[], &opts).unwrap();
                let peak = r.x.r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let first: Vec<usize> = (0..r.t.len()).filter(|&k| r.x.f[k].abs() >= 246.0).take(10).collect();
                
                println!("ident amp {amp} clock {clock} spring {spring} seed {seed}: clips {:?} peak r {peak:.3} {:?} sub {:?}", r.clips, t0.elapsed(), r.substeps);
              }
            }
        }
        for (clock, ay) in [(0.03, 0.08), (0.03, 0.1), (0.03, 0.12), (0.01, 0.1), (0.02, 0.1)] { for seed in [1,2,3] {
        let mut p = p.clone(); p.signals.ident_y.block_clock_s = clock; p.signals.ident_y.block_amplitude_m_per_s = ay;
        let e = Experiment::with_spring(&p, 7, Axis::Y, YSetting::Var, Signal::Ident, seed).unwrap();
        let r = simulate(&p, &e, &[], &opts).unwrap();
        let fmax = r.y.f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let first: Vec<usize> = (0..r.t.len()).filter(|&k| r.y.f[k].abs() >= 41.0).take(10).collect();
        println!("ident y clock {clock} A {ay}: clips {:?} Fmax {fmax} rms y {:.2} mm at {:?} peak r {}", r.clips, r.y.rms_tracking_error()*1e3, first, r.y.r.iter().fold(0.0f64, |a, v| a.max(v.abs())));
        }}
    }
}
