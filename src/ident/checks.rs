//! The checks on one experiment before identification: enough samples for the orders, an
//! input that excites them, and the actuator's saturation (which rows of the regression are
//! free of it).

use crate::ident::spectra::log_grid;
use crate::ident::{decimate, IdentError, IdentOptions, IoData};

/// Checks one data set against the options: enough samples for the orders after decimation,
/// a non-constant input and output.
pub fn check_data(data: &IoData, opts: &IdentOptions) -> Result<(), IdentError> {
    check_options(opts)?;
    // The grid up to the Nyquist frequency after decimation (also refuses a sample time so
    // long that --omega-min is above it, before the anti-alias filter is designed for it).
    log_grid(opts.omega_min, data.dt * opts.decimate as f64, opts.points_per_decade)?;
    let n_dec = data.u.len().div_ceil(opts.decimate);
    if n_dec < opts.orders.min_samples() {
        return Err(IdentError::TooFewSamples {
            samples: n_dec,
            needed: opts.orders.min_samples(),
            what: format!(
                "an ARX model with na = {}, nb = {}, nk = {} (decimation by {})",
                opts.orders.na, opts.orders.nb, opts.orders.nk, opts.decimate
            ),
        });
    }
    for (name, x) in [(&data.input_name, &data.u), (&data.output_name, &data.y)] {
        let max = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let min = x.iter().copied().fold(f64::INFINITY, f64::min);
        let maxv = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if maxv - min <= 1e-12 * max || maxv == min {
            return Err(IdentError::ConstantSignal { column: name.clone(), value: x[0] });
        }
    }
    Ok(())
}

fn check_options(opts: &IdentOptions) -> Result<(), IdentError> {
    let o = opts.orders;
    if o.na == 0 {
        return Err(IdentError::BadOrder { what: "na", value: 0, expected: "≥ 1".into() });
    }
    if o.nb == 0 {
        return Err(IdentError::BadOrder { what: "nb", value: 0, expected: "≥ 1".into() });
    }
    if opts.decimate == 0 {
        return Err(IdentError::BadOrder { what: "decimate", value: 0, expected: "≥ 1".into() });
    }
    if opts.order == 0 || opts.order > o.na {
        return Err(IdentError::BadOrder {
            what: "order",
            value: opts.order,
            expected: format!("1 … na = {} (the low order must not exceed the ARX order)", o.na),
        });
    }
    if opts.points_per_decade == 0 || opts.points_per_decade > 10_000 {
        return Err(IdentError::BadOrder {
            what: "points_per_decade",
            value: opts.points_per_decade,
            expected: "1 … 10000".into(),
        });
    }
    Ok(())
}

/// Smallest ratio λ_min/λ_max of the input's nb × nb lag covariance accepted as persistently
/// exciting of order nb. A direction of the lag space with 1e-12 of the strongest one's power
/// has 1e-6 of its amplitude: below what any real converter resolves (20 bits ≈ 1e-6 of the
/// range), so it is not input that was applied but rounding. A sum of fewer than nb/2 sines
/// gives ratios at the eigenvalues' rounding level (a few ε, once the filter's edges are left
/// out); the
/// identification signals of the campaigns (integrated random blocks and a sweep, steeply
/// low-pass) give 1.1e-8 (x) and 3.9e-10 (y) at nb = 25 after decimation by 2, the same for
/// every experiment and for the reversed runs (`simulate --campaign
/// examples/campaigns/ident-{x,y}.json`).
pub const MIN_EXCITATION_RATIO: f64 = 1e-12;

/// Checks that `u` (detrended and decimated) is persistently exciting of order `nb` (Ljung
/// 1999, definition 13.1 and theorem 13.1: what the B polynomial of an ARX model needs in open
/// loop): the nb × nb lag covariance `R = (1/M) Σ_t φ(t) φ(t)ᵀ`, `φ(t) = [u(t) … u(t−nb+1)]`,
/// must be positive definite, to the relative tolerance [`MIN_EXCITATION_RATIO`] on its
/// eigenvalues. Returns λ_min/λ_max.
///
/// Method: the sum runs over the interior `t = edge + nb − 1 … N − 1 − edge`, `edge` =
/// [`decimate::edge_samples`] (the anti-alias filter's edge transients; reduced if the record
/// is short so that at least 2 nb rows remain). Unlike the biased Toeplitz estimate
/// `[r̂(i−j)]`, whose triangular lag window spreads a line over neighbouring frequencies and so
/// makes a single sine look exciting of any order (ratio O(1/N²)), every lag vector of a sum
/// of m sines lies in a 2m-dimensional space, so R has rank 2m exactly, up to rounding.
/// Cost N nb²/2 multiply-adds for R, O(nb³) for its eigenvalues.
pub fn check_excitation(u: &[f64], nb: usize, edge: usize) -> Result<f64, IdentError> {
    let n = u.len();
    let rows_max = (n + 1).saturating_sub(nb);
    let edge = edge.min(rows_max.saturating_sub(2 * nb) / 2);
    let (first, last) = (edge + nb - 1, n.saturating_sub(edge));
    let mut r = crate::linalg::Mat::zeros(nb, nb);
    if last > first {
        // R_ij = Σ_t u(t−i) u(t−j): the lag-k sums over the row range, by rows i ≤ j.
        for i in 0..nb {
            for j in i..nb {
                let v: f64 = (first..last).map(|t| u[t - i] * u[t - j]).sum();
                r[(i, j)] = v;
                r[(j, i)] = v;
            }
        }
    }
    let ev = r.symmetric_eigenvalues();
    let max = ev.max();
    let ratio = if max > 0.0 { ev.min().max(0.0) / max } else { 0.0 };
    if ratio.is_nan() || ratio < MIN_EXCITATION_RATIO {
        return Err(IdentError::InputNotExciting {
            column: String::new(),
            order: nb,
            ratio,
            edge,
            min: MIN_EXCITATION_RATIO,
        });
    }
    Ok(ratio)
}

/// How many samples of `f` sit at its extreme value ±max|f| (to 1e-12 relative), and that
/// value. A force clipped at an actuator limit stays exactly at the limit for as many samples
/// as it is clipped; an unclipped continuous signal attains its largest modulus once (twice by
/// coincidence, at +max and −max), so three or more samples there mean saturation
/// ([`MIN_SATURATED_SAMPLES`]). Saturation is a nonlinearity the linear model and its bound
/// do not describe: identify leaves the regression rows that see it out ([`linear_rows`]).
pub fn saturated_samples(f: &[f64]) -> (usize, f64) {
    let max = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 || !max.is_finite() {
        return (0, max);
    }
    (f.iter().filter(|v| v.abs() >= max * (1.0 - 1e-12)).count(), max)
}

/// Samples at the extreme from which [`saturated_samples`] is taken to show saturation.
pub const MIN_SATURATED_SAMPLES: usize = 3;

/// The samples of the applied force `f` at which the actuator saturated, as a mask, with the
/// force at the limit; None when fewer than [`MIN_SATURATED_SAMPLES`] samples sit at the
/// extreme ±max|f| (to 1e-12 relative, [`saturated_samples`]): an unsaturated run is left
/// untouched. The test needs no knowledge of the limit: a clipped force is *exactly* at the
/// limit (the controller's `clamp`), an unclipped one reaches its extreme once.
pub fn saturation_mask(f: &[f64]) -> Option<(Vec<bool>, f64)> {
    let (k, max) = saturated_samples(f);
    (k >= MIN_SATURATED_SAMPLES)
        .then(|| (f.iter().map(|v| v.abs() >= max * (1.0 - 1e-12)).collect(), max))
}

/// Relative size below which a clip's leak through the anti-alias filter into a regression
/// row is neglected: 1e-6, below the resolution of the data (a 20-bit converter resolves
/// ≈ 1e-6 of its range, the argument of [`MIN_EXCITATION_RATIO`]).
pub const SATURATION_LEAK_TOL: f64 = 1e-6;

/// Raw samples by which a regression window is widened on each side to cover the anti-alias
/// filter's reach ([`decimate::impulse_reach`] at [`SATURATION_LEAK_TOL`]; 0 without
/// decimation). The filter is run forward and backward, so a raw sample influences filtered
/// samples on both sides; beyond this distance by less than 1e-6 of its size. (The
/// filter's edge length [`decimate::edge_samples`], its decay to 1e-12, would be twice as
/// wide and leave out ~1.5 times as many rows per clip burst for a leak far below any
/// data's resolution.)
pub fn saturation_margin(factor: usize, dt: f64) -> usize {
    decimate::impulse_reach(factor, dt, SATURATION_LEAK_TOL)
}

/// The regression rows `t` (decimated times, `t₀ … n_dec−1`) of an ARX model with first row
/// `t0` whose window is free of saturation: no raw sample `k` with `saturated[k]` in
/// `[(t − t₀)R − margin, tR + margin]`, where decimated sample `j` is raw sample `jR`
/// ([`decimate::decimate`] keeps samples 0, R, 2R, …) and `margin` is
/// [`saturation_margin`].
///
/// Why this removes the saturation without biasing the fit: with the force clipped at some
/// instants, `y = G u + H d`, `d = F − F_pd` the excess force, nonzero only at the clip
/// instants (with friction compensation, also its ±W_c, which the loop's linearisation
/// takes as cancelling friction). G and H are the closed loop's, with the same
/// denominator, so `A y = B u + C d` and, in a row whose window holds no clip instant,
/// `C d = 0`: the deviation from the linear response there is a free response of the same
/// dynamics, which `A y = B u` satisfies exactly. Dropping the rows whose window contains a
/// clip leaves equations of the linear loop only; the rows kept are chosen by the force,
/// not by the noise, so the least-squares estimate keeps its properties with N = the rows
/// kept. Cost O(raw samples + rows) by a prefix count.
pub fn linear_rows(
    saturated: &[bool],
    factor: usize,
    margin: usize,
    t0: usize,
    n_dec: usize,
) -> Vec<usize> {
    let r = factor.max(1);
    let mut prefix = vec![0usize; saturated.len() + 1];
    for (k, &s) in saturated.iter().enumerate() {
        prefix[k + 1] = prefix[k] + usize::from(s);
    }
    let last = saturated.len();
    (t0..n_dec)
        .filter(|&t| {
            let lo = ((t - t0) * r).saturating_sub(margin).min(last);
            let hi = (t * r + margin + 1).min(last);
            prefix[hi] == prefix[lo]
        })
        .collect()
}

/// What saturation did to the ARX regression.
#[derive(Debug, Clone, PartialEq)]
pub struct SaturationReport {
    /// Raw samples at the force limit.
    pub samples: usize,
    /// The force at the limit (max |F|).
    pub limit: f64,
    /// Raw samples each window was widened by on each side ([`saturation_margin`]).
    pub margin: usize,
    /// Regression rows of the high-order ARX model left out.
    pub rows_excluded: usize,
    /// Regression rows kept.
    pub rows_kept: usize,
}

/// What leaving out the reversals did to the ARX regression.
#[derive(Debug, Clone, PartialEq)]
pub struct ReversalReport {
    /// The velocity threshold (output units per second).
    pub v_min: f64,
    /// Sign changes of the estimated velocity.
    pub reversals: usize,
    /// Raw samples in the widened mask.
    pub samples: usize,
    /// Segments of consecutive rows kept (one intercept each).
    pub segments: usize,
    /// Regression rows kept (all masks together).
    pub rows_kept: usize,
    /// Regression rows of the record.
    pub rows_total: usize,
}
