//! A multi-layer GRU over time-major sequences, with episode-start masks and
//! backpropagation through time.

use core::ops::Range;

use rand_core::Rng;

use crate::error::LearnError;
use crate::init::orthogonal;
use crate::param::{Module, Param};
use crate::real::{Real, sigmoid, tanh};
use crate::tensor::Tensor;

/// One layer's weights, in PyTorch's layout and gate order (r, z, n).
#[derive(Clone, Debug)]
pub struct GruLayer<T: Real = f32> {
    /// `weight_ih_l{k}`: `[3H, in]`.
    pub weight_ih: Param<T>,
    /// `weight_hh_l{k}`: `[3H, H]`.
    pub weight_hh: Param<T>,
    /// `bias_ih_l{k}`: `[3H]`.
    pub bias_ih: Param<T>,
    /// `bias_hh_l{k}`: `[3H]`.
    pub bias_hh: Param<T>,
}

/// A stack of GRU layers (PyTorch's `nn.GRU`, time-major):
///
/// ```text
/// r = σ(W_ir x + b_ir + W_hr h + b_hr)      z = σ(W_iz x + b_iz + W_hz h + b_hz)
/// n = tanh(W_in x + b_in + r ⊙ (W_hn h + b_hn))      h' = (1 − z) ⊙ n + z ⊙ h
/// ```
///
/// Before each step the previous hidden state is multiplied by the step's
/// mask (0 at an episode start, 1 elsewhere), as Habitat's state encoder
/// does, so episodes packed into one sequence do not leak into each other.
///
/// ```
/// use homeseek_learn::{layers::Gru, Tensor};
/// use rand_core::SeedableRng;
/// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
/// let gru = Gru::<f32>::new("rnn", 3, 8, 2, &mut rng);
/// let x = Tensor::zeros(vec![5, 4, 3]); // [T, N, in]
/// let out = gru.forward(&x, &Tensor::zeros(vec![2, 4, 8]), &[1.0; 20]).unwrap();
/// assert_eq!(out.output.shape(), &[5, 4, 8]);
/// assert_eq!(out.hidden.shape(), &[2, 4, 8]);
/// ```
#[derive(Clone, Debug)]
pub struct Gru<T: Real = f32> {
    /// The layers, bottom first.
    pub layers: Vec<GruLayer<T>>,
    hidden: usize,
    inputs: usize,
}

/// What [`Gru::forward`] returns: outputs, final hidden state, and the cache
/// [`Gru::backward`] needs.
#[derive(Clone, Debug)]
pub struct GruOutput<T: Real = f32> {
    /// The top layer's hidden state at every step, `[T, N, H]`.
    pub output: Tensor<T>,
    /// The hidden state after the last step, `[layers, N, H]`.
    pub hidden: Tensor<T>,
    cache: Vec<LayerCache<T>>,
}

/// One layer's activations over the whole sequence, row `t·N + b`.
#[derive(Clone, Debug)]
struct LayerCache<T: Real> {
    /// The layer's input, `[T·N, in]`.
    x: Vec<T>,
    /// The masked previous hidden state each step, `[T·N, H]`.
    h: Vec<T>,
    r: Vec<T>,
    z: Vec<T>,
    n: Vec<T>,
    hn: Vec<T>,
}

impl<T: Real> Gru<T> {
    /// A GRU with orthogonal weights and zero biases (Habitat's initialisation).
    pub fn new<R: Rng + ?Sized>(
        name: &str,
        inputs: usize,
        hidden: usize,
        layers: usize,
        rng: &mut R,
    ) -> Self {
        let layers = (0..layers)
            .map(|l| {
                let i = if l == 0 { inputs } else { hidden };
                GruLayer {
                    weight_ih: Param::new(
                        format!("{name}.weight_ih_l{l}"),
                        orthogonal(rng, 3 * hidden, i, 1.0),
                    ),
                    weight_hh: Param::new(
                        format!("{name}.weight_hh_l{l}"),
                        orthogonal(rng, 3 * hidden, hidden, 1.0),
                    ),
                    bias_ih: Param::new(
                        format!("{name}.bias_ih_l{l}"),
                        Tensor::zeros(vec![3 * hidden]),
                    ),
                    bias_hh: Param::new(
                        format!("{name}.bias_hh_l{l}"),
                        Tensor::zeros(vec![3 * hidden]),
                    ),
                }
            })
            .collect();
        Gru {
            layers,
            hidden,
            inputs,
        }
    }

    /// Hidden size.
    pub fn hidden_size(&self) -> usize {
        self.hidden
    }

    /// Runs `x: [T, N, in]` from `h0: [layers, N, H]` with `masks: [T·N]`.
    pub fn forward(
        &self,
        x: &Tensor<T>,
        h0: &Tensor<T>,
        masks: &[T],
    ) -> Result<GruOutput<T>, LearnError> {
        x.expect_rank(3, "GRU input")?;
        let (steps, n) = (x.shape()[0], x.shape()[1]);
        let (hs, nl) = (self.hidden, self.layers.len());
        if x.shape()[2] != self.inputs {
            return Err(LearnError::Shape(format!(
                "GRU input has {} features, expected {}",
                x.shape()[2],
                self.inputs
            )));
        }
        h0.expect_shape(&[nl, n, hs], "GRU initial hidden state")?;
        if masks.len() != steps * n {
            return Err(LearnError::Shape(format!(
                "{} masks for {steps} x {n} steps",
                masks.len()
            )));
        }
        // Layer by layer: the input products of all steps are one matrix
        // product; only the recurrent product runs step by step.
        let rows = steps * n;
        let mut layer_in: Vec<T> = x.data().to_vec();
        let mut finals = Vec::with_capacity(nl);
        let mut cache = Vec::with_capacity(nl);
        for (l, layer) in self.layers.iter().enumerate() {
            let i = if l == 0 { self.inputs } else { hs };
            let mut gi = vec![T::ZERO; rows * 3 * hs];
            for row in gi.chunks_exact_mut(3 * hs) {
                row.copy_from_slice(layer.bias_ih.value.data());
            }
            T::gemm(
                &mut gi,
                &layer_in,
                layer.weight_ih.value.data(),
                rows,
                i,
                3 * hs,
                false,
                true,
                true,
            );
            let mut c = LayerCache {
                x: Vec::new(),
                h: vec![T::ZERO; rows * hs],
                r: vec![T::ZERO; rows * hs],
                z: vec![T::ZERO; rows * hs],
                n: vec![T::ZERO; rows * hs],
                hn: vec![T::ZERO; rows * hs],
            };
            let mut out = vec![T::ZERO; rows * hs];
            let mut state: Vec<T> = h0.data()[l * n * hs..][..n * hs].to_vec();
            let parts = unit_parts(hs);
            // Each part transposes its own weights (on the thread that will
            // use them, when there are several).
            // Transposing costs about as much as a few steps' products save:
            // short sequences (a rollout's single step) use the weights as
            // they are.
            let transpose = steps >= 8;
            let mut bufs: Vec<StepUnits<T>> = if parts.len() > 1 {
                use rayon::prelude::*;
                parts
                    .par_iter()
                    .map(|u| StepUnits::new(layer, n, u.clone(), transpose))
                    .collect()
            } else {
                vec![StepUnits::new(layer, n, parts[0].clone(), transpose)]
            };
            for t in 0..steps {
                let at = t * n * hs;
                let prev = &mut c.h[at..at + n * hs];
                for (k, (p, s)) in prev.iter_mut().zip(&state).enumerate() {
                    *p = *s * masks[t * n + k / hs];
                }
                let prev = &c.h[at..at + n * hs];
                let gi_t = &gi[t * n * 3 * hs..(t + 1) * n * 3 * hs];
                for_each_part(&parts, &mut bufs, |units, buf| {
                    layer.forward_units(prev, gi_t, units, buf)
                });
                for (units, buf) in parts.iter().zip(&bufs) {
                    let len = units.len();
                    for b in 0..n {
                        let dst = at + b * hs + units.start;
                        let src = b * len..(b + 1) * len;
                        out[dst..dst + len].copy_from_slice(&buf.out[src.clone()]);
                        c.r[dst..dst + len].copy_from_slice(&buf.r[src.clone()]);
                        c.z[dst..dst + len].copy_from_slice(&buf.z[src.clone()]);
                        c.n[dst..dst + len].copy_from_slice(&buf.n[src.clone()]);
                        c.hn[dst..dst + len].copy_from_slice(&buf.hn[src]);
                    }
                }
                state.copy_from_slice(&out[at..at + n * hs]);
            }
            finals.push(state);
            c.x = std::mem::replace(&mut layer_in, out);
            cache.push(c);
        }
        let output = Tensor::from_vec(vec![steps, n, hs], layer_in).expect("T × N × H");
        let hidden = Tensor::from_vec(vec![nl, n, hs], finals.concat()).expect("layers × N × H");
        Ok(GruOutput {
            output,
            hidden,
            cache,
        })
    }

    /// Backpropagation through time. Given `d_output: [T, N, H]` and the
    /// gradient of the final hidden state `d_hidden: [layers, N, H]` (zeros
    /// when the state is carried on detached, as in truncated BPTT),
    /// accumulates parameter gradients and returns the gradients of the input
    /// `[T, N, in]` and of the initial hidden state `[layers, N, H]`.
    pub fn backward(
        &mut self,
        out: &GruOutput<T>,
        masks: &[T],
        d_output: &Tensor<T>,
        d_hidden: &Tensor<T>,
    ) -> Result<(Tensor<T>, Tensor<T>), LearnError> {
        let (steps, n, hs) = (out.output.shape()[0], out.output.shape()[1], self.hidden);
        let nl = self.layers.len();
        d_output.expect_shape(out.output.shape(), "GRU output gradient")?;
        d_hidden.expect_shape(&[nl, n, hs], "GRU final hidden gradient")?;
        let rows = steps * n;
        let mut dh0 = vec![T::ZERO; nl * n * hs];
        // The gradient reaching each layer's output from above, `[T·N, H]`.
        let mut from_above: Vec<T> = d_output.data().to_vec();
        let mut dx = Tensor::zeros(vec![steps, n, self.inputs]);
        for l in (0..nl).rev() {
            let c = &out.cache[l];
            let layer = &mut self.layers[l];
            let i = if l == 0 { self.inputs } else { hs };
            let mut dgi = vec![T::ZERO; rows * 3 * hs];
            let mut dgh = vec![T::ZERO; rows * 3 * hs];
            let mut dcur: Vec<T> = d_hidden.data()[l * n * hs..][..n * hs].to_vec();
            let parts = unit_parts(hs);
            let mut bufs: Vec<StepGrads<T>> = parts
                .iter()
                .map(|u| StepGrads::new(n, hs, u.len()))
                .collect();
            let layer_ref = &*layer;
            for t in (0..steps).rev() {
                let at = t * n * hs;
                let step = StepCache {
                    h: &c.h[at..at + n * hs],
                    r: &c.r[at..at + n * hs],
                    z: &c.z[at..at + n * hs],
                    n: &c.n[at..at + n * hs],
                    hn: &c.hn[at..at + n * hs],
                };
                let above = &from_above[at..at + n * hs];
                let dcur_ref = &dcur;
                for_each_part(&parts, &mut bufs, |units, buf| {
                    layer_ref.backward_units(&step, dcur_ref, above, units, buf)
                });
                // dprev = d ⊙ z (by unit) + the parts' recurrent products,
                // added in part order; then through the mask.
                for (units, buf) in parts.iter().zip(&bufs) {
                    let len = units.len();
                    for b in 0..n {
                        let row = (t * n + b) * 3 * hs;
                        for g in 0..3 {
                            let src = (g * n + b) * len..(g * n + b + 1) * len;
                            let dst = row + g * hs + units.start;
                            dgi[dst..dst + len].copy_from_slice(&buf.dgi[src.clone()]);
                            dgh[dst..dst + len].copy_from_slice(&buf.dgh[src]);
                        }
                        let dst = b * hs + units.start;
                        dcur[dst..dst + len].copy_from_slice(&buf.dz[b * len..(b + 1) * len]);
                    }
                }
                for buf in &bufs {
                    for (d, v) in dcur.iter_mut().zip(&buf.partial) {
                        *d += *v;
                    }
                }
                for (k, d) in dcur.iter_mut().enumerate() {
                    *d *= masks[t * n + k / hs];
                }
            }
            dh0[l * n * hs..][..n * hs].copy_from_slice(&dcur);
            // Whole-sequence products: weight gradients and the input's.
            T::gemm(
                layer.weight_ih.grad.data_mut(),
                &dgi,
                &c.x,
                3 * hs,
                rows,
                i,
                true,
                false,
                true,
            );
            T::gemm(
                layer.weight_hh.grad.data_mut(),
                &dgh,
                &c.h,
                3 * hs,
                rows,
                hs,
                true,
                false,
                true,
            );
            for (gi_row, gh_row) in dgi.chunks_exact(3 * hs).zip(dgh.chunks_exact(3 * hs)) {
                for (g, v) in layer.bias_ih.grad.data_mut().iter_mut().zip(gi_row) {
                    *g += *v;
                }
                for (g, v) in layer.bias_hh.grad.data_mut().iter_mut().zip(gh_row) {
                    *g += *v;
                }
            }
            let mut dinput = vec![T::ZERO; rows * i];
            T::gemm(
                &mut dinput,
                &dgi,
                layer.weight_ih.value.data(),
                rows,
                3 * hs,
                i,
                false,
                false,
                false,
            );
            if l == 0 {
                dx.data_mut().copy_from_slice(&dinput);
            } else {
                from_above = dinput;
            }
        }
        let dh0 = Tensor::from_vec(vec![nl, n, hs], dh0).expect("layers × N × H");
        Ok((dx, dh0))
    }
}

/// The hidden units each thread takes in a step: one range on one thread;
/// with [`crate::with_threads`] asking for more, contiguous ranges of at
/// least 64 units. A thread's share of `weight_hh` (three row blocks) then
/// stays in its core's cache across the steps, where the whole matrix
/// (3 MB at 512 units) would stream from memory every step.
fn unit_parts(hs: usize) -> Vec<Range<usize>> {
    let parts = crate::real::threads().min(hs / 64).max(1);
    (0..parts)
        .map(|q| q * hs / parts..(q + 1) * hs / parts)
        .collect()
}

/// Runs `f` on every part, in parallel when there are several.
fn for_each_part<B: Send>(
    parts: &[Range<usize>],
    bufs: &mut [B],
    f: impl Fn(Range<usize>, &mut B) + Sync,
) {
    if parts.len() == 1 {
        f(parts[0].clone(), &mut bufs[0]);
    } else {
        use rayon::prelude::*;
        parts
            .par_iter()
            .zip(bufs.par_iter_mut())
            .for_each(|(u, b)| f(u.clone(), b));
    }
}

/// One step's forward results for a range of units, `[N, units]` each,
/// and the part of `weight_hh` they need, transposed per gate into
/// `[H, units]` (laid out so that the product streams it row by row: faer
/// multiplies the transposed layout about twice as slowly at a step's few
/// rows).
struct StepUnits<T> {
    /// Empty when the step multiplies by `weight_hh` as it is.
    weights: Vec<T>,
    gh: Vec<T>,
    out: Vec<T>,
    r: Vec<T>,
    z: Vec<T>,
    n: Vec<T>,
    hn: Vec<T>,
}

impl<T: Real> StepUnits<T> {
    fn new(layer: &GruLayer<T>, n: usize, units: Range<usize>, transpose: bool) -> Self {
        let len = units.len();
        let hs = layer.weight_hh.value.shape()[1];
        let w = layer.weight_hh.value.data();
        // `[H, 3·units]`: the r, z and n rows of these units side by side,
        // so that a step is one product.
        let mut weights = vec![T::ZERO; if transpose { hs * 3 * len } else { 0 }];
        for g in (0..3).filter(|_| transpose) {
            for (jj, j) in units.clone().enumerate() {
                let row = &w[(g * hs + j) * hs..(g * hs + j + 1) * hs];
                for (k, v) in row.iter().enumerate() {
                    weights[k * 3 * len + g * len + jj] = *v;
                }
            }
        }
        let v = || vec![T::ZERO; n * len];
        StepUnits {
            weights,
            gh: vec![T::ZERO; 3 * n * len],
            out: v(),
            r: v(),
            z: v(),
            n: v(),
            hn: v(),
        }
    }
}

/// One step's cached activations, `[N, H]` each.
struct StepCache<'a, T> {
    h: &'a [T],
    r: &'a [T],
    z: &'a [T],
    n: &'a [T],
    hn: &'a [T],
}

/// One step's backward results for a range of units: the gate gradients
/// (`[3, N, units]`), `d ⊙ z` (`[N, units]`) and this range's share of the
/// recurrent product, `Σ_g dgh_g · W_hh[g]` over its rows (`[N, H]`).
struct StepGrads<T> {
    dgi: Vec<T>,
    dgh: Vec<T>,
    dz: Vec<T>,
    partial: Vec<T>,
}

impl<T: Real> StepGrads<T> {
    fn new(n: usize, hs: usize, len: usize) -> Self {
        StepGrads {
            dgi: vec![T::ZERO; 3 * n * len],
            dgh: vec![T::ZERO; 3 * n * len],
            dz: vec![T::ZERO; n * len],
            partial: vec![T::ZERO; n * hs],
        }
    }
}

impl<T: Real> GruLayer<T> {
    /// The gates and new state of `units` for one step, from the masked
    /// previous state `prev: [N, H]` and the input products `gi_t: [N, 3H]`.
    fn forward_units(&self, prev: &[T], gi_t: &[T], units: Range<usize>, buf: &mut StepUnits<T>) {
        let hs = self.weight_hh.value.shape()[1];
        let n = prev.len() / hs;
        let len = units.len();
        let bias = self.bias_hh.value.data();
        // gh = b_hh + prev · W_hh[rows of these units]ᵀ, `[N, 3·units]`.
        for row in buf.gh.chunks_exact_mut(3 * len) {
            for g in 0..3 {
                row[g * len..(g + 1) * len]
                    .copy_from_slice(&bias[g * hs + units.start..g * hs + units.end]);
            }
        }
        if buf.weights.is_empty() {
            // Gate by gate from `weight_hh`'s own rows, into the gate's
            // columns of `gh`.
            let w = self.weight_hh.value.data();
            for g in 0..3 {
                let rows = g * hs + units.start..g * hs + units.end;
                T::gemm_strided(
                    &mut buf.gh[g * len..],
                    3 * len,
                    prev,
                    hs,
                    &w[rows.start * hs..rows.end * hs],
                    hs,
                    n,
                    hs,
                    len,
                    false,
                    true,
                    true,
                );
            }
        } else {
            T::gemm(
                &mut buf.gh,
                prev,
                &buf.weights,
                n,
                hs,
                3 * len,
                false,
                false,
                true,
            );
        }
        // The gates, eight units at a time (the activations are arithmetic
        // only, see `Real::exp_fast`).
        crate::real::vectorized(
            #[inline(always)]
            || {
                for b in 0..n {
                    let g = &gi_t[b * 3 * hs..(b + 1) * 3 * hs];
                    let gh = &buf.gh[b * 3 * len..(b + 1) * 3 * len];
                    let (gr, gz, gn) = (
                        &g[units.start..units.end],
                        &g[hs + units.start..hs + units.end],
                        &g[2 * hs + units.start..2 * hs + units.end],
                    );
                    let (hr, hz, hn) = (&gh[..len], &gh[len..2 * len], &gh[2 * len..]);
                    let p = &prev[b * hs + units.start..b * hs + units.end];
                    let q = b * len..(b + 1) * len;
                    let (out, rr, zz, nn, hh) = (
                        &mut buf.out[q.clone()],
                        &mut buf.r[q.clone()],
                        &mut buf.z[q.clone()],
                        &mut buf.n[q.clone()],
                        &mut buf.hn[q],
                    );
                    for jj in 0..len {
                        let r = sigmoid(gr[jj] + hr[jj]);
                        let z = sigmoid(gz[jj] + hz[jj]);
                        let n_ = tanh(gn[jj] + r * hn[jj]);
                        out[jj] = (T::ONE - z) * n_ + z * p[jj];
                        (rr[jj], zz[jj], nn[jj], hh[jj]) = (r, z, n_, hn[jj]);
                    }
                }
            },
        );
    }

    /// One backward step for `units`: `dcur` is the gradient reaching this
    /// step's output through the recurrence, `above` the one from the layer
    /// above (both `[N, H]`).
    fn backward_units(
        &self,
        c: &StepCache<'_, T>,
        dcur: &[T],
        above: &[T],
        units: Range<usize>,
        buf: &mut StepGrads<T>,
    ) {
        let hs = self.weight_hh.value.shape()[1];
        let n = dcur.len() / hs;
        let len = units.len();
        for b in 0..n {
            for (jj, j) in units.clone().enumerate() {
                let k = b * hs + j;
                let d = dcur[k] + above[k];
                let (r, z, nn, hn) = (c.r[k], c.z[k], c.n[k], c.hn[k]);
                let dn = d * (T::ONE - z) * (T::ONE - nn * nn);
                let dz = d * (c.h[k] - nn) * z * (T::ONE - z);
                let dr = dn * hn * r * (T::ONE - r);
                let q = b * len + jj;
                buf.dz[q] = d * z;
                buf.dgi[q] = dr;
                buf.dgh[q] = dr;
                buf.dgi[n * len + q] = dz;
                buf.dgh[n * len + q] = dz;
                buf.dgi[2 * n * len + q] = dn;
                buf.dgh[2 * n * len + q] = dn * r;
            }
        }
        let w = self.weight_hh.value.data();
        for g in 0..3 {
            let rows = g * hs + units.start..g * hs + units.end;
            T::gemm(
                &mut buf.partial,
                &buf.dgh[g * n * len..(g + 1) * n * len],
                &w[rows.start * hs..rows.end * hs],
                n,
                len,
                hs,
                false,
                false,
                g > 0,
            );
        }
    }
}

impl<T: Real> Module<T> for Gru<T> {
    fn params(&self) -> Vec<&Param<T>> {
        self.layers
            .iter()
            .flat_map(|l| [&l.weight_ih, &l.weight_hh, &l.bias_ih, &l.bias_hh])
            .collect()
    }
    fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        self.layers
            .iter_mut()
            .flat_map(|l| {
                [
                    &mut l.weight_ih,
                    &mut l.weight_hh,
                    &mut l.bias_ih,
                    &mut l.bias_hh,
                ]
            })
            .collect()
    }
}
