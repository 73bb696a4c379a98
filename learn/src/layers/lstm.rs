//! A single-layer LSTM over padded token sequences, returning each
//! sequence's final state: the Pick-and-Place instruction encoder.

use rand_core::Rng;

use crate::error::LearnError;
use crate::init::uniform;
use crate::param::{Module, Param};
use crate::real::{Real, sigmoid, tanh};
use crate::tensor::Tensor;

/// PyTorch's `nn.LSTM` (one layer, gate order i, f, g, o, weights
/// `weight_ih_l0` `[4H, in]` ...), run over `[T, N, in]` inputs where column
/// `n` holds a sequence of `lengths[n]` steps followed by padding; the result
/// is each sequence's hidden state after its last real step (what the
/// reference encoder gets from a packed sequence).
#[derive(Clone, Debug)]
pub struct Lstm<T: Real = f32> {
    /// `[4H, in]`.
    pub weight_ih: Param<T>,
    /// `[4H, H]`.
    pub weight_hh: Param<T>,
    /// `[4H]`.
    pub bias_ih: Param<T>,
    /// `[4H]`.
    pub bias_hh: Param<T>,
    hidden: usize,
}

/// The final states and what [`Lstm::backward`] needs.
#[derive(Clone, Debug)]
pub struct LstmOutput<T: Real = f32> {
    /// Each sequence's final hidden state, `[N, H]`.
    pub hidden: Tensor<T>,
    steps: Vec<LstmStep<T>>,
    lengths: Vec<usize>,
}

#[derive(Clone, Debug)]
struct LstmStep<T: Real> {
    x: Vec<T>,
    h: Vec<T>,
    c: Vec<T>,
    gates: Vec<T>,
    tanh_c: Vec<T>,
}

impl<T: Real> Lstm<T> {
    /// PyTorch's initialisation: everything uniform in `±1/√H`.
    pub fn new<R: Rng + ?Sized>(name: &str, inputs: usize, hidden: usize, rng: &mut R) -> Self {
        let b = 1.0 / (hidden.max(1) as f64).sqrt();
        Lstm {
            weight_ih: Param::new(
                format!("{name}.weight_ih_l0"),
                uniform(rng, vec![4 * hidden, inputs], b),
            ),
            weight_hh: Param::new(
                format!("{name}.weight_hh_l0"),
                uniform(rng, vec![4 * hidden, hidden], b),
            ),
            bias_ih: Param::new(
                format!("{name}.bias_ih_l0"),
                uniform(rng, vec![4 * hidden], b),
            ),
            bias_hh: Param::new(
                format!("{name}.bias_hh_l0"),
                uniform(rng, vec![4 * hidden], b),
            ),
            hidden,
        }
    }

    /// Runs the sequences from zero state.
    pub fn forward(&self, x: &Tensor<T>, lengths: &[usize]) -> Result<LstmOutput<T>, LearnError> {
        x.expect_rank(3, "LSTM input")?;
        let (steps, n, inputs) = (x.shape()[0], x.shape()[1], x.shape()[2]);
        let hs = self.hidden;
        if inputs != self.weight_ih.value.shape()[1] {
            return Err(LearnError::Shape(format!(
                "LSTM input has {inputs} features, expected {}",
                self.weight_ih.value.shape()[1]
            )));
        }
        if lengths.len() != n || lengths.iter().any(|&l| l > steps) {
            return Err(LearnError::Shape(format!(
                "lengths {lengths:?} do not fit {n} sequences of at most {steps} steps"
            )));
        }
        let (mut h, mut c) = (vec![T::ZERO; n * hs], vec![T::ZERO; n * hs]);
        let mut cache = Vec::with_capacity(steps);
        for t in 0..steps {
            let xt = x.data()[t * n * inputs..][..n * inputs].to_vec();
            let mut gates = vec![T::ZERO; n * 4 * hs];
            for row in gates.chunks_exact_mut(4 * hs) {
                for (g, (a, b)) in row.iter_mut().zip(
                    self.bias_ih
                        .value
                        .data()
                        .iter()
                        .zip(self.bias_hh.value.data()),
                ) {
                    *g = *a + *b;
                }
            }
            T::gemm(
                &mut gates,
                &xt,
                self.weight_ih.value.data(),
                n,
                inputs,
                4 * hs,
                false,
                true,
                true,
            );
            T::gemm(
                &mut gates,
                &h,
                self.weight_hh.value.data(),
                n,
                hs,
                4 * hs,
                false,
                true,
                true,
            );
            let (mut nh, mut nc, mut tc) = (h.clone(), c.clone(), vec![T::ZERO; n * hs]);
            for b in 0..n {
                let g = &mut gates[b * 4 * hs..][..4 * hs];
                for j in 0..hs {
                    g[j] = sigmoid(g[j]);
                    g[hs + j] = sigmoid(g[hs + j]);
                    g[2 * hs + j] = tanh(g[2 * hs + j]);
                    g[3 * hs + j] = sigmoid(g[3 * hs + j]);
                    if t < lengths[b] {
                        let k = b * hs + j;
                        nc[k] = g[hs + j] * c[k] + g[j] * g[2 * hs + j];
                        tc[k] = tanh(nc[k]);
                        nh[k] = g[3 * hs + j] * tc[k];
                    }
                }
            }
            cache.push(LstmStep {
                x: xt,
                h: core::mem::replace(&mut h, nh),
                c: core::mem::replace(&mut c, nc),
                gates,
                tanh_c: tc,
            });
        }
        Ok(LstmOutput {
            hidden: Tensor::from_vec(vec![n, hs], h).expect("[N, H]"),
            steps: cache,
            lengths: lengths.to_vec(),
        })
    }

    /// Given the gradient of the final states `[N, H]`, accumulates parameter
    /// gradients and returns the input gradient `[T, N, in]` (zero on padding).
    pub fn backward(
        &mut self,
        out: &LstmOutput<T>,
        d_hidden: &Tensor<T>,
    ) -> Result<Tensor<T>, LearnError> {
        let hs = self.hidden;
        let n = out.lengths.len();
        d_hidden.expect_shape(&[n, hs], "LSTM final-state gradient")?;
        let inputs = self.weight_ih.value.shape()[1];
        let steps = out.steps.len();
        let mut dx = Tensor::zeros(vec![steps, n, inputs]);
        let (mut dh, mut dc) = (d_hidden.data().to_vec(), vec![T::ZERO; n * hs]);
        let mut dg = vec![T::ZERO; n * 4 * hs];
        for t in (0..steps).rev() {
            let s = &out.steps[t];
            dg.fill(T::ZERO);
            for b in 0..n {
                if t >= out.lengths[b] {
                    continue; // padding: the state passed through unchanged
                }
                let g = &s.gates[b * 4 * hs..][..4 * hs];
                for j in 0..hs {
                    let k = b * hs + j;
                    let (i, f, gg, o) = (g[j], g[hs + j], g[2 * hs + j], g[3 * hs + j]);
                    let tc = s.tanh_c[k];
                    let dcell = dc[k] + dh[k] * o * (T::ONE - tc * tc);
                    let d = &mut dg[b * 4 * hs..][..4 * hs];
                    d[j] = dcell * gg * i * (T::ONE - i);
                    d[hs + j] = dcell * s.c[k] * f * (T::ONE - f);
                    d[2 * hs + j] = dcell * i * (T::ONE - gg * gg);
                    d[3 * hs + j] = dh[k] * tc * o * (T::ONE - o);
                    dc[k] = dcell * f;
                }
            }
            T::gemm(
                self.weight_ih.grad.data_mut(),
                &dg,
                &s.x,
                4 * hs,
                n,
                inputs,
                true,
                false,
                true,
            );
            T::gemm(
                self.weight_hh.grad.data_mut(),
                &dg,
                &s.h,
                4 * hs,
                n,
                hs,
                true,
                false,
                true,
            );
            for row in dg.chunks_exact(4 * hs) {
                for (gi, (bi, bh)) in row.iter().zip(
                    self.bias_ih
                        .grad
                        .data_mut()
                        .iter_mut()
                        .zip(self.bias_hh.grad.data_mut().iter_mut()),
                ) {
                    *bi += *gi;
                    *bh += *gi;
                }
            }
            T::gemm(
                &mut dx.data_mut()[t * n * inputs..][..n * inputs],
                &dg,
                self.weight_ih.value.data(),
                n,
                4 * hs,
                inputs,
                false,
                false,
                false,
            );
            let mut dprev = vec![T::ZERO; n * hs];
            T::gemm(
                &mut dprev,
                &dg,
                self.weight_hh.value.data(),
                n,
                4 * hs,
                hs,
                false,
                false,
                false,
            );
            for b in 0..n {
                for j in 0..hs {
                    let k = b * hs + j;
                    // Real steps send dh through the gates only; padding passes it on.
                    if t < out.lengths[b] {
                        dh[k] = dprev[k];
                    }
                }
            }
        }
        Ok(dx)
    }
}

impl<T: Real> Module<T> for Lstm<T> {
    fn params(&self) -> Vec<&Param<T>> {
        vec![
            &self.weight_ih,
            &self.weight_hh,
            &self.bias_ih,
            &self.bias_hh,
        ]
    }
    fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        vec![
            &mut self.weight_ih,
            &mut self.weight_hh,
            &mut self.bias_ih,
            &mut self.bias_hh,
        ]
    }
}
