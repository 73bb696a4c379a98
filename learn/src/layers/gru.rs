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
    cache: Vec<StepCache<T>>,
}

#[derive(Clone, Debug)]
struct StepCache<T: Real> {
    x: Vec<T>,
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
        let mut h: Vec<Vec<T>> = (0..nl)
            .map(|l| h0.data()[l * n * hs..][..n * hs].to_vec())
            .collect();
        let mut output = Tensor::zeros(vec![steps, n, hs]);
        let mut cache = Vec::with_capacity(steps * nl);
        let mut gi = vec![T::ZERO; n * 3 * hs];
        let mut gh = vec![T::ZERO; n * 3 * hs];
        for t in 0..steps {
            let mut input: Vec<T> = x.data()[t * n * self.inputs..][..n * self.inputs].to_vec();
            for (l, layer) in self.layers.iter().enumerate() {
                let i = if l == 0 { self.inputs } else { hs };
                let prev: Vec<T> = h[l]
                    .iter()
                    .enumerate()
                    .map(|(k, &v)| v * masks[t * n + k / hs])
                    .collect();
                for row in gi.chunks_exact_mut(3 * hs) {
                    row.copy_from_slice(layer.bias_ih.value.data());
                }
                for row in gh.chunks_exact_mut(3 * hs) {
                    row.copy_from_slice(layer.bias_hh.value.data());
                }
                T::gemm(
                    &mut gi,
                    &input,
                    layer.weight_ih.value.data(),
                    n,
                    i,
                    3 * hs,
                    false,
                    true,
                    true,
                );
                T::gemm(
                    &mut gh,
                    &prev,
                    layer.weight_hh.value.data(),
                    n,
                    hs,
                    3 * hs,
                    false,
                    true,
                    true,
                );
                let (mut r, mut z, mut nn, mut hn) = (
                    vec![T::ZERO; n * hs],
                    vec![T::ZERO; n * hs],
                    vec![T::ZERO; n * hs],
                    vec![T::ZERO; n * hs],
                );
                let mut next = vec![T::ZERO; n * hs];
                for b in 0..n {
                    for j in 0..hs {
                        let (g, q) = (&gi[b * 3 * hs..], &gh[b * 3 * hs..]);
                        let k = b * hs + j;
                        r[k] = sigmoid(g[j] + q[j]);
                        z[k] = sigmoid(g[hs + j] + q[hs + j]);
                        hn[k] = q[2 * hs + j];
                        nn[k] = tanh(g[2 * hs + j] + r[k] * hn[k]);
                        next[k] = (T::ONE - z[k]) * nn[k] + z[k] * prev[k];
                    }
                }
                cache.push(StepCache {
                    x: input,
                    h: prev,
                    r,
                    z,
                    n: nn,
                    hn,
                });
                h[l] = next.clone();
                input = next;
            }
            output.data_mut()[t * n * hs..][..n * hs].copy_from_slice(&input);
        }
        let hidden = Tensor::from_vec(vec![nl, n, hs], h.concat()).expect("layers × N × H");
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
        let mut dh: Vec<Vec<T>> = (0..nl)
            .map(|l| d_hidden.data()[l * n * hs..][..n * hs].to_vec())
            .collect();
        let mut dx = Tensor::zeros(vec![steps, n, self.inputs]);
        let mut dgi = vec![T::ZERO; n * 3 * hs];
        let mut dgh = vec![T::ZERO; n * 3 * hs];
        for t in (0..steps).rev() {
            // Gradient flowing down from the layer above (or the output).
            let mut from_above: Vec<T> = d_output.data()[t * n * hs..][..n * hs].to_vec();
            for l in (0..nl).rev() {
                let c = &out.cache[t * nl + l];
                let layer = &mut self.layers[l];
                let i = if l == 0 { self.inputs } else { hs };
                let mut dprev = vec![T::ZERO; n * hs];
                for k in 0..n * hs {
                    let (b, j) = (k / hs, k % hs);
                    let d = dh[l][k] + from_above[k];
                    let (r, z, nn, hn) = (c.r[k], c.z[k], c.n[k], c.hn[k]);
                    let dn = d * (T::ONE - z) * (T::ONE - nn * nn);
                    let dz = d * (c.h[k] - nn) * z * (T::ONE - z);
                    let dr = dn * hn * r * (T::ONE - r);
                    dprev[k] = d * z;
                    let (gi, gh) = (&mut dgi[b * 3 * hs..], &mut dgh[b * 3 * hs..]);
                    gi[j] = dr;
                    gh[j] = dr;
                    gi[hs + j] = dz;
                    gh[hs + j] = dz;
                    gi[2 * hs + j] = dn;
                    gh[2 * hs + j] = dn * r;
                }
                T::gemm(
                    layer.weight_ih.grad.data_mut(),
                    &dgi,
                    &c.x,
                    3 * hs,
                    n,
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
                    n,
                    hs,
                    true,
                    false,
                    true,
                );
                for b in 0..n {
                    for g in 0..3 * hs {
                        layer.bias_ih.grad.data_mut()[g] += dgi[b * 3 * hs + g];
                        layer.bias_hh.grad.data_mut()[g] += dgh[b * 3 * hs + g];
                    }
                }
                let mut dinput = vec![T::ZERO; n * i];
                T::gemm(
                    &mut dinput,
                    &dgi,
                    layer.weight_ih.value.data(),
                    n,
                    3 * hs,
                    i,
                    false,
                    false,
                    false,
                );
                T::gemm(
                    &mut dprev,
                    &dgh,
                    layer.weight_hh.value.data(),
                    n,
                    3 * hs,
                    hs,
                    false,
                    false,
                    true,
                );
                // Through the mask to the previous step's state.
                for (k, v) in dprev.iter_mut().enumerate() {
                    *v *= masks[t * n + k / hs];
                }
                dh[l] = dprev;
                if l == 0 {
                    dx.data_mut()[t * n * self.inputs..][..n * self.inputs]
                        .copy_from_slice(&dinput);
                } else {
                    from_above = dinput;
                }
            }
        }
        let dh0 = Tensor::from_vec(vec![nl, n, hs], dh.concat()).expect("layers × N × H");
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
