//! What the identification examples share.

use nalgebra::{Complex, DMatrix};
use xytable::lti::StateSpace;

/// `G(e^{jωT})` of a discrete SISO system at `omega` (rad/s), by a dense complex LU of
/// `zI − A` at each point: an evaluation independent of the library's Hessenberg one, for
/// checking identified models against the linearised plant.
pub fn freqresp(sys: &StateSpace, omega: &[f64]) -> Vec<Complex<f64>> {
    let dt = sys.time.dt().expect("discrete");
    let n = sys.nstates();
    let a = sys.a.map(|v| Complex::new(v, 0.0));
    let b = sys.b.map(|v| Complex::new(v, 0.0));
    let c = sys.c.map(|v| Complex::new(v, 0.0));
    omega
        .iter()
        .map(|w| {
            let z = Complex::from_polar(1.0, w * dt);
            let m = DMatrix::<Complex<f64>>::identity(n, n) * z - &a;
            let x = m.lu().solve(&b).expect("z not a pole");
            (&c * x)[(0, 0)] + sys.d[(0, 0)]
        })
        .collect()
}
