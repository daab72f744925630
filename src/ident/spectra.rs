//! Spectra on a frequency grid: the input spectrum Φu (Welch), the disturbance spectrum
//! `Φv = λ/|Ân|²`, the asymptotic 3σ bound `Δn = 3 √(n/N · Φv/Φu)` (thesis eqs. 3.25–3.26)
//! and the 3σ bound from the estimated parameter covariance, `Δn = 3 √(E|δĜn|²)` with
//! `E|δĜn|² = ∇θĜnᴴ P ∇θĜn` ([`covariance_bound`], the one `identify` uses).
//!
//! # Purpose
//! All spectra use the discrete-time normalisation `Φ(ω) = Σ_τ R(τ) e^{−jωTτ}` (a white
//! sequence of variance σ² has Φ ≡ σ²), so that the ratio Φv/Φu in Ljung's asymptotic variance
//! `var Ĝn(e^{jωT}) ≈ (n/N) Φv(ω)/Φu(ω)` (eq. 3.23; Ljung 1999, eq. 9.62) is dimensionally
//! right: Δn is in the units of G.
//!
//! # Method
//! - Φu: Welch's averaged periodogram, evaluated by direct DFT sums at the grid frequencies:
//!   segments of L = max(64, N/4) samples (resolution ≈ 4π/(L T) rad/s with the window),
//!   a Hann window, 50 % overlap, `Φ̂(ω) = (1/K) Σ_k |Σ_t w_t x_k(t) e^{−jωTt}|² / Σ_t w_t²`.
//!   A non-parametric estimate is used on purpose: the bound should reflect the input that was
//!   actually applied, including its gaps, not a model of it.
//! - Φv = λ̂ / |Ân(e^{jωT})|² from the high-order ARX model (eq. 3.25).
//! - Δn(ω) = 3 √(n/N · Φv/Φu) with n = max(na, nb) and N the number of regression rows.
//!   Where Φu < ε · max Φu (the input carries nothing there, e.g. beyond the anti-alias
//!   cut-off) Φu is floored at that value: Δn stays finite but huge, i.e. uninformative.
//!   This is Ljung's asymptotic expression (n → ∞, n/N → 0) for a single input; it is kept
//!   for reference (with a second, measured input it ignores the inputs' cross-spectrum).
//! - The bound used: the first-order propagation of the ARX covariance `P = λ̂ (ΦᵀΦ)⁻¹` to
//!   `Ĝn = B̂/Â` (Ljung 1999, eq. 9.56, of which 9.62 is the limit): with
//!   `∂Ĝn/∂a_k = −Ĝn e^{−jωTk}/Â` and `∂Ĝn/∂b_k = e^{−jωT(nk+k)}/Â`, the gradient
//!   `g = gᵣ + j gᵢ` gives `E|δĜn|² = gᵣᵀ P gᵣ + gᵢᵀ P gᵢ` and `Δn = 3 √(E|δĜn|²)`. It uses the
//!   regressor that was actually formed (no spectral estimate, no window that smears a steep
//!   input spectrum, no n → ∞ limit; with a second input, the marginal covariance of
//!   (a, b) accounts for it), and a disc of radius 3 √(E|δĜn|²) holds a normally
//!   distributed δĜn with probability ≥ 99.7 % whatever the shape of its covariance ellipse.
//!
//! # References
//! - P. D. Welch, IEEE Trans. Audio Electroacoustics 15(2), 1967.
//! - L. Ljung, *System Identification*, 2nd ed., 1999, sections 6.4 (spectral estimation) and
//!   9.4 (asymptotic variance of black-box transfer functions).
//! - Y. C. Zhu, "Black-box identification of MIMO transfer functions: asymptotic properties of
//!   prediction error models", Int. J. Adaptive Control Signal Processing 3, 1989.
//!
//! # Numerical aspects
//! Cost O(N · grid) for Φu (about 1.75 N multiply-adds per frequency); 2d² per frequency
//! for the covariance bound (d = na + nb).

use crate::ident::arx::ArxModel;
use crate::ident::IdentError;
use crate::linalg::EPS;

/// Welch's estimate of the spectrum of `x` at `omega_t` (rad/sample), Hann window, segments
/// of `max(64, N/4)` samples (the whole record if shorter), 50 % overlap.
pub fn welch(x: &[f64], omega_t: &[f64]) -> Vec<f64> {
    let n = x.len();
    let l = (n / 4).max(64).min(n);
    let step = (l / 2).max(1);
    let win: Vec<f64> = (0..l)
        .map(|t| {
            if l == 1 {
                1.0
            } else {
                0.5 - 0.5 * (2.0 * std::f64::consts::PI * t as f64 / (l - 1) as f64).cos()
            }
        })
        .collect();
    let w2: f64 = win.iter().map(|w| w * w).sum();
    let starts: Vec<usize> = (0..).map(|k| k * step).take_while(|s| s + l <= n).collect();
    let k = starts.len() as f64;
    omega_t
        .iter()
        .map(|&w| {
            // Rotating phasor by recurrence, renormalised per segment.
            let (sw, cw) = w.sin_cos();
            let mut total = 0.0;
            for &s0 in &starts {
                let (mut re, mut im) = (0.0, 0.0);
                let (mut c, mut s) = (1.0, 0.0);
                for t in 0..l {
                    let v = win[t] * x[s0 + t];
                    re += v * c;
                    im -= v * s;
                    let c2 = c * cw - s * sw;
                    s = s * cw + c * sw;
                    c = c2;
                }
                total += re * re + im * im;
            }
            total / (k * w2)
        })
        .collect()
}

/// `Φv(ω) = λ̂/|Ân(e^{jωT})|²` on the grid (rad/s) for sample time `dt`.
pub fn disturbance_spectrum(arx: &ArxModel, omega_rad_s: &[f64], dt: f64) -> Vec<f64> {
    arx.a_response(omega_rad_s, dt).iter().map(|a| arx.noise_variance / a.norm_sqr()).collect()
}

/// The input spectrum floored at ε · max Φu, and how many grid points needed the floor.
pub fn floor_spectrum(phi_u: &[f64]) -> (Vec<f64>, usize) {
    let max = phi_u.iter().copied().fold(0.0, f64::max);
    let floor = EPS * max;
    let count = phi_u.iter().filter(|&&p| p < floor).count();
    (phi_u.iter().map(|&p| p.max(floor).max(f64::MIN_POSITIVE)).collect(), count)
}

/// The 3σ bound of the high-order model from its parameter covariance,
/// `Δn(ω) = 3 √(∇θĜnᴴ P ∇θĜn)` at the grid `omega_rad_s` for sample time `dt` (see the
/// module documentation; cf. MATLAB `bode`/`spafdr` confidence regions of an `idpoly`).
pub fn covariance_bound(arx: &ArxModel, omega_rad_s: &[f64], dt: f64) -> Vec<f64> {
    use crate::ident::arx::poly_qinv;
    let (na, nb, nk) = (arx.orders.na, arx.orders.nb, arx.orders.nk);
    let d = na + nb;
    // The marginal covariance of (a, b): with a second input, θ goes on with its c's.
    let p = arx.covariance.view((0, 0), (d, d));
    let mut gr = nalgebra::DVector::<f64>::zeros(d);
    let mut gi = nalgebra::DVector::<f64>::zeros(d);
    omega_rad_s
        .iter()
        .map(|&w| {
            let wt = w * dt;
            let a = poly_qinv(&arx.a, wt);
            let g = poly_qinv(&arx.b, wt) / a;
            let ga = -g / a;
            let inv_a = a.inv();
            for k in 0..na {
                let v = ga * nalgebra::Complex::from_polar(1.0, -wt * (k + 1) as f64);
                gr[k] = v.re;
                gi[k] = v.im;
            }
            for k in 0..nb {
                let v = inv_a * nalgebra::Complex::from_polar(1.0, -wt * (nk + k) as f64);
                gr[na + k] = v.re;
                gi[na + k] = v.im;
            }
            let var = gr.dot(&(p * &gr)) + gi.dot(&(p * &gi));
            3.0 * var.max(0.0).sqrt()
        })
        .collect()
}

/// Zhu's asymptotic 3σ bound `Δn(ω) = 3 √(n/N · Φv/Φu)`.
pub fn variance_bound(n: usize, n_samples: usize, phi_v: &[f64], phi_u: &[f64]) -> Vec<f64> {
    let ratio = n as f64 / n_samples as f64;
    phi_v.iter().zip(phi_u).map(|(v, u)| 3.0 * (ratio * v / u).sqrt()).collect()
}

/// The log grid from `omega_min` to the Nyquist frequency π/dt (included).
pub fn log_grid(omega_min: f64, dt: f64, per_decade: usize) -> Result<Vec<f64>, IdentError> {
    let nyquist = std::f64::consts::PI / dt;
    if !(omega_min > 0.0 && omega_min < nyquist) {
        return Err(IdentError::BadGrid { omega_min, nyquist });
    }
    let decades = (nyquist / omega_min).log10();
    let n = ((decades * per_decade as f64).ceil() as usize).max(1);
    Ok((0..=n)
        .map(
            |i| {
                if i == n {
                    nyquist
                } else {
                    omega_min * 10f64.powf(decades * i as f64 / n as f64)
                }
            },
        )
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welch_of_a_sine_and_of_white_noise() {
        // White noise of variance σ²: E Φ̂ = σ² at every frequency (normalisation check);
        // a deterministic ±1 sequence of period 2 is a pure line at ω = π.
        let x = crate::test_support::lcg(99, 8000);
        let var = 1.0 / 12.0;
        let p = welch(&x, &[0.3, 1.0, 2.0]);
        // 15 segments of 2000 with 50 % overlap: relative standard error ≈ 1/√(15·0.95) ≈ 0.26
        // of a χ² average; 3 standard errors.
        for v in p {
            assert!((v / var - 1.0).abs() < 0.8, "{v} vs {var}");
        }
        let alt: Vec<f64> = (0..400).map(|t| if t % 2 == 0 { 1.0 } else { -1.0 }).collect();
        let p = welch(&alt, &[std::f64::consts::PI, 1.0]);
        assert!(p[0] > 1e6 * p[1], "{p:?}");
    }

    #[test]
    fn covariance_bound_is_the_propagated_covariance() {
        use crate::ident::arx::{arx_fit, filter_qinv, poly_qinv, ArxOrders};
        // ARX(2,2,1) data; the gradient of Ĝ = B/A by central differences (step h = 1e-6,
        // truncation O(h²|G'''|) ≈ 1e-12 relative) must give the same 3√(gᴴPg).
        let mut g = crate::test_support::Lcg(7);
        let mut rnd = || g.next_centred();
        let u: Vec<f64> = (0..2000).map(|_| rnd()).collect();
        let y0 = filter_qinv(&[0.0, 1.0, 0.5], &[1.0, -1.5, 0.7], &u);
        let y: Vec<f64> = y0.iter().map(|v| v + 0.05 * rnd()).collect();
        let m = arx_fit(&u, &y, ArxOrders { na: 2, nb: 2, nk: 1 }).unwrap();
        let dt = 0.01;
        let omega = [0.5, 20.0, 150.0];
        let got = covariance_bound(&m, &omega, dt);
        let h = 1e-6;
        for (k, &w) in omega.iter().enumerate() {
            let resp = |th: &[f64]| {
                poly_qinv(&[0.0, th[2], th[3]], w * dt) / poly_qinv(&[1.0, th[0], th[1]], w * dt)
            };
            let grad: Vec<nalgebra::Complex<f64>> = (0..4)
                .map(|i| {
                    let (mut p, mut q) = (m.theta.clone(), m.theta.clone());
                    p[i] += h;
                    q[i] -= h;
                    (resp(&p) - resp(&q)) / (2.0 * h)
                })
                .collect();
            let mut var = 0.0;
            for i in 0..4 {
                for j in 0..4 {
                    var += (grad[i].conj() * grad[j]).re * m.covariance[(i, j)];
                }
            }
            let expect = 3.0 * var.sqrt();
            assert!((got[k] - expect).abs() <= 1e-6 * expect, "{} vs {expect}", got[k]);
        }
    }

    #[test]
    fn bound_formula() {
        let d = variance_bound(25, 2500, &[4.0], &[1.0]);
        // 3 √(25/2500 · 4) = 0.6.
        assert!((d[0] - 0.6).abs() < 1e-15);
        let (f, c) = floor_spectrum(&[1.0, 0.0, 1e-20]);
        assert_eq!(c, 2);
        assert!(f.iter().all(|v| *v > 0.0));
    }
}
