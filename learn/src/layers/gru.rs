//! A multi-layer GRU over time-major sequences, with episode-start masks and
//! backpropagation through time.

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
        let mut gh = vec![T::ZERO; n * 3 * hs];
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
            for t in 0..steps {
                let at = t * n * hs;
                let prev = &mut c.h[at..at + n * hs];
                for (k, (p, s)) in prev.iter_mut().zip(&state).enumerate() {
                    *p = *s * masks[t * n + k / hs];
                }
                for row in gh.chunks_exact_mut(3 * hs) {
                    row.copy_from_slice(layer.bias_hh.value.data());
                }
                T::gemm(
                    &mut gh,
                    prev,
                    layer.weight_hh.value.data(),
                    n,
                    hs,
                    3 * hs,
                    false,
                    true,
                    true,
                );
                for b in 0..n {
                    let (g, q) = (&gi[(t * n + b) * 3 * hs..], &gh[b * 3 * hs..]);
                    for j in 0..hs {
                        let k = at + b * hs + j;
                        let r = sigmoid(g[j] + q[j]);
                        let z = sigmoid(g[hs + j] + q[hs + j]);
                        let hn = q[2 * hs + j];
                        let nn = tanh(g[2 * hs + j] + r * hn);
                        out[k] = (T::ONE - z) * nn + z * c.h[k];
                        (c.r[k], c.z[k], c.n[k], c.hn[k]) = (r, z, nn, hn);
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
            let mut dprev = vec![T::ZERO; n * hs];
            for t in (0..steps).rev() {
                let at = t * n * hs;
                for k in 0..n * hs {
                    let (b, j) = (k / hs, k % hs);
                    let q = at + k;
                    let d = dcur[k] + from_above[q];
                    let (r, z, nn, hn) = (c.r[q], c.z[q], c.n[q], c.hn[q]);
                    let dn = d * (T::ONE - z) * (T::ONE - nn * nn);
                    let dz = d * (c.h[q] - nn) * z * (T::ONE - z);
                    let dr = dn * hn * r * (T::ONE - r);
                    dprev[k] = d * z;
                    let row = (t * n + b) * 3 * hs;
                    let (gi, gh) = (&mut dgi[row..], &mut dgh[row..]);
                    gi[j] = dr;
                    gh[j] = dr;
                    gi[hs + j] = dz;
                    gh[hs + j] = dz;
                    gi[2 * hs + j] = dn;
                    gh[2 * hs + j] = dn * r;
                }
                T::gemm(
                    &mut dprev,
                    &dgh[t * n * 3 * hs..][..n * 3 * hs],
                    layer.weight_hh.value.data(),
                    n,
                    3 * hs,
                    hs,
                    false,
                    false,
                    true,
                );
                // Through the mask to the previous step's state.
                for (k, (dc, v)) in dcur.iter_mut().zip(&dprev).enumerate() {
                    *dc = *v * masks[t * n + k / hs];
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
