//! The transfer-function text parser of `weights` (`"2.1/(s+4.6)^2"`) and the weight checks
//! after it (properness, stability, minimum phase by the roots of both polynomials): any
//! text either gives a weight or an error, never a panic or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::Complex;
use xytable::synth::tfparse::parse_tf;
use xytable::synth::weights::{Weight, WeightName};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(r) = parse_tf(text) {
        let _ = (r.num_degree(), r.den_degree(), r.is_proper());
        let _ = r.eval(Complex::new(0.0, 1.0));
    }
    let _ = Weight::parse(WeightName::We, text);
});
