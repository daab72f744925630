//! The samples around velocity reversals, where Coulomb friction makes a measured record
//! nonlinear, and the segments of regression rows between them.
//!
//! Purpose
//! -------
//! While a slide keeps one direction its Coulomb friction `W(x) sign(v)` is a force of fixed
//! sign: the loop is the friction-free linear system driven by a disturbance that is constant
//! (up to the position ripple) over the leg, and an ARX row whose window stays inside one leg
//! satisfies the linear equation with an offset of its own ([`crate::ident::arx`], segment
//! intercepts). Near a reversal the friction force switches, and at low speed the slide may
//! stick: there the record describes a describing function of the friction, which damps the
//! lightly damped modes (measured on the default XY-table: the torsion peak of the softest
//! spring at y = +0.25 m came out at |Ĝ| = 0.58 against 2.50 of the friction-free
//! linearisation with the thesis' signal, 2.43 with the reversals left out). This module
//! finds the samples to leave out, from the measured position alone.
//!
//! Method
//! ------
//! The velocity is estimated from the position `p` by the central difference over ±h
//! samples, `v̂[k] = (p[k+h] − p[k−h]) / (2hT)` (h = [`VELOCITY_HALF_WIDTH`]: a camera's
//! quantisation step δ over 2hT, 0.14 mm / 40 ms = 3.5 mm/s for the XY-table). A sample is a
//! reversal sample when `|v̂| < v_min` or `v̂` changes sign there; the mask is widened by
//! `widen` samples on each side (the camera's latency and the velocity estimate's reach), so
//! every sample whose friction force may differ from the leg's is covered. `v_min` is the
//! user's choice (`identify --exclude-reversals V`): it must exceed the velocity estimate's
//! error and the flexible modes' deflection rates, so that a leg that is kept never comes
//! near zero velocity.
//!
//! The regression rows kept by [`crate::ident::linear_rows`] then fall into runs of
//! consecutive rows; [`segments`] numbers them, dropping runs shorter than
//! [`MIN_SEGMENT_ROWS`] (their intercept would take most of their information).
//!
//! References: K. J. Åström, C. Canudas de Wit, "Revisiting the LuGre friction model", IEEE
//! Control Systems Magazine 28(6), 2008 (friction as a sign-dependent force); L. Ljung,
//! *System Identification*, 2nd ed., 1999, section 14.3 (experiments merged from segments,
//! each with its own offset).

/// Half-width h of the central-difference velocity estimate (samples).
pub const VELOCITY_HALF_WIDTH: usize = 2;

/// Shortest run of consecutive regression rows kept as a segment.
pub const MIN_SEGMENT_ROWS: usize = 5;

/// What the reversal detection found in a record.
#[derive(Debug, Clone, PartialEq)]
pub struct ReversalMask {
    /// Per raw sample: near a reversal (or slower than `v_min`).
    pub mask: Vec<bool>,
    /// Number of sign changes of the estimated velocity.
    pub reversals: usize,
    /// The velocity threshold used (m/s, or the output's unit per second).
    pub v_min: f64,
}

/// The reversal samples of the position record `p` at sample time `dt` (see the module
/// documentation), widened by `widen` samples on each side.
pub fn reversal_mask(p: &[f64], dt: f64, v_min: f64, widen: usize) -> ReversalMask {
    let n = p.len();
    let h = VELOCITY_HALF_WIDTH;
    let v: Vec<f64> = (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(h), (k + h).min(n.saturating_sub(1)));
            if b > a {
                (p[b] - p[a]) / ((b - a) as f64 * dt)
            } else {
                0.0
            }
        })
        .collect();
    let mut core = vec![false; n];
    let mut reversals = 0;
    let mut last_sign = 0.0;
    for k in 0..n {
        let sign = if v[k] > 0.0 {
            1.0
        } else if v[k] < 0.0 {
            -1.0
        } else {
            0.0
        };
        // A sign change against the last nonzero estimate (a turn may pass through 0).
        let flip = sign != 0.0 && last_sign != 0.0 && sign != last_sign;
        if flip {
            reversals += 1;
        }
        if sign != 0.0 {
            last_sign = sign;
        }
        core[k] = v[k].abs() < v_min || flip;
    }
    let mut mask = vec![false; n];
    for k in (0..n).filter(|&k| core[k]) {
        for m in mask.iter_mut().take((k + widen + 1).min(n)).skip(k.saturating_sub(widen)) {
            *m = true;
        }
    }
    ReversalMask { mask, reversals, v_min }
}

/// The rows of `rows` (increasing) that belong to runs of at least [`MIN_SEGMENT_ROWS`]
/// consecutive rows, with the number of the segment of each (0, 1, …).
pub fn segments(rows: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut kept = Vec::with_capacity(rows.len());
    let mut ids = Vec::with_capacity(rows.len());
    let mut start = 0;
    let mut next_id = 0;
    for i in 1..=rows.len() {
        if i == rows.len() || rows[i] != rows[i - 1] + 1 {
            if i - start >= MIN_SEGMENT_ROWS {
                kept.extend_from_slice(&rows[start..i]);
                ids.extend(std::iter::repeat_n(next_id, i - start));
                next_id += 1;
            }
            start = i;
        }
    }
    (kept, ids)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_reversals_of_a_triangle_and_numbers_the_legs() {
        // A triangle ±0.2 m at 0.2 m/s (period 4 s) sampled at 100 Hz: reversals at 1 s,
        // 3 s, 5 s; with v_min well below 0.2 m/s only the h samples around each turn are
        // slow (the central difference straddles it), plus the widening.
        let dt = 0.01;
        let p: Vec<f64> = (0..600)
            .map(|k| {
                let t = k as f64 * dt;
                let ph = (t + 1.0) % 4.0;
                if ph < 2.0 {
                    -0.2 + 0.2 * ph
                } else {
                    0.2 - 0.2 * (ph - 2.0)
                }
            })
            .collect();
        let m = reversal_mask(&p, dt, 0.05, 3);
        assert_eq!(m.reversals, 3, "turns at 1 s, 3 s and 5 s");
        for turn in [100usize, 300, 500] {
            assert!(m.mask[turn], "turn at sample {turn}");
            assert!(!m.mask[turn + 10] && !m.mask[turn - 10]);
        }
        let rows: Vec<usize> = (0..600).filter(|&k| !m.mask[k]).collect();
        let (kept, ids) = segments(&rows);
        assert_eq!(kept.len(), rows.len());
        assert_eq!(*ids.last().unwrap(), 3, "four legs");
        // A run shorter than MIN_SEGMENT_ROWS is dropped.
        let (kept, ids) = segments(&[1, 2, 3, 10, 11, 12, 13, 14, 15]);
        assert_eq!((kept, ids), (vec![10, 11, 12, 13, 14, 15], vec![0; 6]));
    }
}
