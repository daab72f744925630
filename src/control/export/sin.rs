//! A sine with `core` only, for the exported `no_std` Rust module (`core` has no `sin`):
//! the friction compensation's ripple `W_c (1 + ripple sin(2π p/period + phase))` needs it.
//!
//! Purpose: `sin(x)` for |x| < 2²⁰·π/2 (≈ 1.6·10⁶; the ripple's argument is a few hundred
//! radians at most on a table of ±0.5 m travel), with an absolute error below ε = 2⁻⁵²
//! (what the ripple `1 + ripple·sin` sees).
//!
//! Method: fdlibm's (musl's `__sin`, `__cos`, `__rem_pio2` medium case): x = n·π/2 + y with
//! n the nearest integer to x·2/π and y = y₀ + y₁ from π/2 split into three parts (the
//! first two have 33 significant bits, so n·part is exact for |n| < 2²⁰); then the minimax
//! polynomial of sin or cos on [−π/4, π/4] by n mod 4.
//!
//! References: Sun Microsystems fdlibm 5.3, `k_sin.c`, `k_cos.c`, `e_rem_pio2.c` (the
//! coefficients below are theirs, as the bit patterns given there); musl libc `src/math/__sin.c`, `__cos.c`, `__rem_pio2.c`.
//!
//! Numerical aspects: about 30 flops. Outside |x| < 2²⁰·π/2 the reduction loses accuracy
//! (the result is still in [−1, 1]).

/// sin(x) with `core` arithmetic only (see the file's documentation).
pub fn sin(x: f64) -> f64 {
    const INVPIO2: f64 = f64::from_bits(0x3FE4_5F30_6DC9_C883);
    const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
    const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
    const PIO2_2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073);
    const TOINT: f64 = 1.5 / f64::EPSILON;
    if !x.is_finite() {
        return f64::NAN;
    }
    let small = if x < 0.0 { -x } else { x };
    if small <= core::f64::consts::FRAC_PI_4 {
        return kernel_sin(x, 0.0, false);
    }
    // x = n π/2 + (y0 + y1).
    let f_n = x * INVPIO2 + TOINT - TOINT;
    let n = f_n as i64;
    let r = x - f_n * PIO2_1;
    let t = r;
    let w2 = f_n * PIO2_2;
    let r2 = t - w2;
    let w3 = f_n * PIO2_2T - ((t - r2) - w2);
    let y0 = r2 - w3;
    let y1 = (r2 - y0) - w3;
    match n & 3 {
        0 => kernel_sin(y0, y1, true),
        1 => kernel_cos(y0, y1),
        2 => -kernel_sin(y0, y1, true),
        _ => -kernel_cos(y0, y1),
    }
}

/// sin(x + y) for |x + y| ≤ π/4, y the tail of x (fdlibm `__kernel_sin`).
fn kernel_sin(x: f64, y: f64, with_tail: bool) -> f64 {
    const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
    const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
    const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
    const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
    const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
    const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    if !with_tail {
        x + v * (S1 + z * r)
    } else {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    }
}

/// cos(x + y) for |x + y| ≤ π/4, y the tail of x (fdlibm `__kernel_cos`, musl's form).
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
    const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
    const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
    const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
    const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
    const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    #[test]
    fn agrees_with_the_platform_sine_to_machine_precision() {
        // The platform's libm (glibc's sin, below 1 ulp) as reference, over the arguments
        // the ripple meets (±740 rad).
        for i in -200_000..=200_000 {
            let x = i as f64 * 3.7e-3 + 1e-7 * (i % 7) as f64;
            let (ours, std) = (super::sin(x), x.sin());
            assert!((ours - std).abs() <= f64::EPSILON, "x = {x}: {ours} vs {std}");
        }
        assert_eq!(super::sin(0.0), 0.0);
        assert!(super::sin(f64::NAN).is_nan());
    }
}
