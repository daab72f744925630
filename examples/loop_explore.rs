//! Exploration: the second loop's loop gain L = -K_a G on a grid.
use xytable::eval::margins::{feedback_part, response};
use xytable::lti::freq::HessenbergForm;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (plant, _) =
        xytable::io::plant::read_plant(std::path::Path::new("examples/xytable.json")).unwrap();
    let (k, _, _) =
        xytable::io::controller::read_controller(std::path::Path::new(&args[0])).unwrap();
    let g = if k.axis == xytable::sim::Axis::Y {
        xytable::sim::linearize::first_loop_y(&plant).unwrap()
    } else {
        xytable::sim::linearize::first_loop_x(
            &plant,
            args[1].parse::<f64>().unwrap() * 1e3,
            args[2].parse().unwrap(),
        )
        .unwrap()
    };
    let ka = feedback_part(&k.sys);
    let kr = {
        let b = k.sys.b.columns(0, 1).into_owned();
        let d = k.sys.d.columns(0, 1).into_owned();
        xytable::lti::StateSpace::new(k.sys.a.clone(), b, k.sys.c.clone(), d, k.sys.time).unwrap()
    };
    let (hg, hk, hr) =
        (HessenbergForm::new(&g), HessenbergForm::new(&ka), HessenbergForm::new(&kr));
    for &w in &[
        0.01, 0.1, 0.3, 0.5, 1.0, 1.5, 2.0, 2.75, 4.0, 6.0, 8.0, 10.0, 13.0, 16.0, 20.0, 24.0,
        30.0, 40.0, 60.0, 100.0, 200.0, 300.0,
    ] {
        let gv = response(&hg, &g, w);
        let kv = response(&hk, &ka, w);
        let rv = response(&hr, &kr, w);
        let l = -kv * gv;
        let s = 1.0 / (1.0 + l);
        let t = gv * rv * s;
        println!("{w:7.2}  |G| {:.3} ∠{:7.1}  |Cfb| {:.3} ∠{:7.1}  |L| {:.3} ∠{:7.1}  |S| {:.3}  |1-Tr| {:.4}  |Cpf| {:.3}", gv.norm(), gv.arg().to_degrees(), kv.norm(), (-kv).arg().to_degrees(), l.norm(), l.arg().to_degrees(), s.norm(), (1.0 - t).norm(), rv.norm());
    }
}
