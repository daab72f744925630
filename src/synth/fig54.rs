//! The generalized plant of the thesis' Fig. 5.4 assembled signal by signal, with one
//! measurement channel (the camera: `synth::xy::fig54_plant`) or several (issue 18: the camera
//! and the shaft-end encoders, [`fig54_channels`]).
//!
//! Method: every signal is a row over [states | inputs], each state equation and output a sum
//! of such rows; the SISO weight blocks are realised in controllable canonical form
//! (`synth::weights::rational_statespace`), the nominal model as given; the result is balanced
//! (`lti::norms::balance_states`).

use crate::linalg::Mat;
use crate::lti::norms::balance_states;
use crate::lti::tf::Tf;
use crate::lti::GeneralizedPlant;
use crate::lti::{StateSpace, TimeBase};
use crate::synth::weights::rational_statespace;

/// Why the plant cannot be assembled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Fig54Error {
    /// The nominal model does not fit the channels.
    #[error("the nominal model must have 1 input and an output per measurement channel ({channels}), found {inputs} inputs and {outputs} outputs")]
    Channels {
        /// Inputs.
        inputs: usize,
        /// Outputs.
        outputs: usize,
        /// Channels.
        channels: usize,
    },
    /// An interconnection failed (dimensions: a bug if reached).
    #[error("interconnection: {0}")]
    Connect(String),
}

/// One SISO block as (A, B, C, D) with D a scalar.
struct Block<'a> {
    sys: &'a StateSpace,
    offset: usize,
}

/// A signal: a row over [states | inputs].
type Row = Vec<f64>;

fn zero_row(len: usize) -> Row {
    vec![0.0; len]
}

fn axpy(acc: &mut Row, k: f64, x: &Row) {
    for (a, b) in acc.iter_mut().zip(x) {
        *a += k * b;
    }
}

impl Block<'_> {
    /// The block's output row for an input signal `input`: C x + D input.
    fn output(&self, input: &Row) -> Row {
        self.output_k(0, input)
    }
    /// The block's `k`-th output row for an input signal `input`: C_k x + D_k input.
    fn output_k(&self, k: usize, input: &Row) -> Row {
        let mut r = zero_row(input.len());
        for j in 0..self.sys.nstates() {
            r[self.offset + j] = self.sys.c[(k, j)];
        }
        axpy(&mut r, self.sys.d[(k, 0)], input);
        r
    }
    /// The block's state-derivative rows: A x + B input.
    fn derivatives(&self, input: &Row) -> Vec<Row> {
        (0..self.sys.nstates())
            .map(|i| {
                let mut r = zero_row(input.len());
                for j in 0..self.sys.nstates() {
                    r[self.offset + j] = self.sys.a[(i, j)];
                }
                axpy(&mut r, self.sys.b[(i, 0)], input);
                r
            })
            .collect()
    }
}

/// The weights of one measurement channel of [`fig54_channels`].
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Its model-error / disturbance weight: `y_k = G_k u + Vd_k w_d,k`.
    pub vd: Tf,
    /// Its noise weight: the measurement is `y_k + Vn_k w_n,k`.
    pub vn: Tf,
}

/// The generalized plant of Fig. 5.4 with several measurements (issue 18: the camera and the
/// shaft-end encoders): `g` has one input u and an output per channel, the first the tracked
/// position (the camera, `e = A r − y_0`), and channel k its own model error `Vd_k w_d,k` and
/// noise `Vn_k w_n,k`:
/// ```text
///   r = Vr w_r,   y_k = G_k u + Vd_k w_d,k,   e = A r − y_0,   z = [Wu u; We e],
///   measurements [r + ε w_nr; y_0 + Vn_0 w_n,0; …; y_{p−1} + Vn_{p−1} w_n,p−1].
/// ```
/// States [G, Vr, Vd_0 … Vd_{p−1}, Vn_0 … Vn_{p−1}, We, Wu, A]; inputs [w_r, w_d,0 …,
/// w_n,0 …, w_nr, u]; outputs [z_u, z_e, r_m, y_m,0 …]; nmeas = 1 + p, ncon = 1. With one
/// channel it is [`fig54_with_reference_model`]'s plant, operation for operation.
///
/// The transfer from `w_d,k` to `z_u` is `Wu T_k Vd_k`, `T_k = K_k/(1 − Σ_j K_j G_j)`: a
/// closed loop with ‖T_zw‖∞ < γ has `Σ_k |Wu T_k Vd_k|² < γ²`, so `Σ_k |T_k| |Wu Vd_k| α_k < γ`
/// for any `α_k ≥ 0` with `Σ_k α_k² ≤ 1` (Cauchy–Schwarz): the column condition of
/// `eval::margins` holds for covers `ΔG_k ≤ α_k |Wu Vd_k| / γ` (`α_k = 1/√p`: the equal
/// shares; `synth::channels` chooses them).
pub fn fig54_channels(
    g: &StateSpace,
    vr: &Tf,
    channels: &[Channel],
    we: &Tf,
    wu: &Tf,
    reference_noise: f64,
    reference_model: &Tf,
) -> Result<GeneralizedPlant, Fig54Error> {
    let p = channels.len();
    if g.ninputs() != 1 || g.noutputs() != p || p == 0 {
        return Err(Fig54Error::Channels {
            inputs: g.ninputs(),
            outputs: g.noutputs(),
            channels: p,
        });
    }
    let mut systems = vec![g.clone(), rational_statespace(vr)];
    systems.extend(channels.iter().map(|c| rational_statespace(&c.vd)));
    systems.extend(channels.iter().map(|c| rational_statespace(&c.vn)));
    systems.extend([rational_statespace(we), rational_statespace(wu)]);
    systems.push(rational_statespace(reference_model));
    let mut offset = 0;
    let mut blocks = Vec::new();
    for s in &systems {
        blocks.push(Block { sys: s, offset });
        offset += s.nstates();
    }
    let n = offset;
    let n_in = 2 * p + 3;
    let len = n + n_in;
    let input = |k: usize| {
        let mut r = zero_row(len);
        r[n + k] = 1.0;
        r
    };
    let wr = input(0);
    let wd: Vec<Row> = (0..p).map(|k| input(1 + k)).collect();
    let wn: Vec<Row> = (0..p).map(|k| input(1 + p + k)).collect();
    let (wnr, u) = (input(1 + 2 * p), input(2 + 2 * p));
    let bg = &blocks[0];
    let br = &blocks[1];
    let bd = &blocks[2..2 + p];
    let bn = &blocks[2 + p..2 + 2 * p];
    let [be, bu, ba] = [2 + 2 * p, 3 + 2 * p, 4 + 2 * p].map(|i| &blocks[i]);
    let r = br.output(&wr);
    let y: Vec<Row> = (0..p)
        .map(|k| {
            let mut y = bg.output_k(k, &u);
            axpy(&mut y, 1.0, &bd[k].output(&wd[k]));
            y
        })
        .collect();
    let mut e = ba.output(&r);
    axpy(&mut e, -1.0, &y[0]);
    let ym: Vec<Row> = (0..p)
        .map(|k| {
            let mut ym = y[k].clone();
            axpy(&mut ym, 1.0, &bn[k].output(&wn[k]));
            ym
        })
        .collect();
    let mut rm = r.clone();
    axpy(&mut rm, reference_noise, &wnr);
    let ze = be.output(&e);
    let zu = bu.output(&u);
    let mut state_rows = Vec::with_capacity(n);
    state_rows.extend(bg.derivatives(&u));
    state_rows.extend(br.derivatives(&wr));
    for k in 0..p {
        state_rows.extend(bd[k].derivatives(&wd[k]));
    }
    for k in 0..p {
        state_rows.extend(bn[k].derivatives(&wn[k]));
    }
    state_rows.extend(be.derivatives(&e));
    state_rows.extend(bu.derivatives(&u));
    state_rows.extend(ba.derivatives(&r));
    let mut out_rows = vec![zu, ze, rm];
    out_rows.extend(ym);
    let n_out = out_rows.len();
    let a = Mat::from_fn(n, n, |i, j| state_rows[i][j]);
    let b = Mat::from_fn(n, n_in, |i, j| state_rows[i][n + j]);
    let c = Mat::from_fn(n_out, n, |i, j| out_rows[i][j]);
    let d = Mat::from_fn(n_out, n_in, |i, j| out_rows[i][n + j]);
    let sys = StateSpace::new(a, b, c, d, TimeBase::Continuous)
        .map_err(|e| Fig54Error::Connect(e.to_string()))?;
    Ok(GeneralizedPlant { sys: balance_states(&sys), nmeas: 1 + p, ncon: 1 })
}
