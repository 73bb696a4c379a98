//! Adam and gradient-norm clipping.

use crate::error::LearnError;
use crate::param::Param;
use crate::real::Real;
use crate::tensor::Tensor;

/// Scales all gradients so that their joint L2 norm is at most `max_norm`
/// (PyTorch's `clip_grad_norm_`); returns the norm before clipping.
pub fn clip_grad_norm<T: Real>(params: &mut [&mut Param<T>], max_norm: f64) -> f64 {
    let total = params
        .iter()
        .flat_map(|p| p.grad.data())
        .map(|g| g.to_f64() * g.to_f64())
        .sum::<f64>()
        .sqrt();
    if total > max_norm {
        let scale = T::from_f64(max_norm / (total + 1e-6));
        for p in params.iter_mut() {
            for g in p.grad.data_mut() {
                *g *= scale;
            }
        }
    }
    total
}

/// Adam (PyTorch's update rule), with the paper's epsilon 1e-5 by default.
#[derive(Clone, Debug)]
pub struct Adam<T: Real = f32> {
    /// Learning rate.
    pub lr: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Denominator epsilon.
    pub eps: f64,
    step: u64,
    moments: Vec<(Tensor<T>, Tensor<T>)>,
}

impl<T: Real> Adam<T> {
    /// Adam with `lr`, betas (0.9, 0.999) and eps 1e-5.
    pub fn new(lr: f64) -> Self {
        Adam {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-5,
            step: 0,
            moments: Vec::new(),
        }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// The first and second moments, in parameter order (empty before the first step).
    pub fn moments(&self) -> &[(Tensor<T>, Tensor<T>)] {
        &self.moments
    }

    /// Restores a saved state: the step count and the moments.
    pub fn restore(
        &mut self,
        steps: u64,
        moments: Vec<(Tensor<T>, Tensor<T>)>,
    ) -> Result<(), LearnError> {
        if moments.iter().any(|(m, v)| m.shape() != v.shape()) {
            return Err(LearnError::Checkpoint(
                "Adam moments of different shapes".into(),
            ));
        }
        self.step = steps;
        self.moments = moments;
        Ok(())
    }

    /// One update of `params` (always passed in the same order) from their gradients.
    pub fn step(&mut self, params: &mut [&mut Param<T>]) -> Result<(), LearnError> {
        if self.moments.is_empty() {
            self.moments = params
                .iter()
                .map(|p| {
                    (
                        Tensor::zeros(p.value.shape().to_vec()),
                        Tensor::zeros(p.value.shape().to_vec()),
                    )
                })
                .collect();
        }
        if self.moments.len() != params.len()
            || self
                .moments
                .iter()
                .zip(params.iter())
                .any(|(m, p)| m.0.shape() != p.value.shape())
        {
            return Err(LearnError::Shape(
                "Adam was given different parameters than before".into(),
            ));
        }
        self.step += 1;
        let (b1, b2) = (self.beta1, self.beta2);
        let c1 = 1.0 - b1.powi(self.step as i32);
        let c2 = 1.0 - b2.powi(self.step as i32);
        let hp = AdamStep {
            b1,
            b2,
            c1,
            c2,
            lr: self.lr,
            eps: self.eps,
        };
        for (p, (m, v)) in params.iter_mut().zip(self.moments.iter_mut()) {
            let (x, g) = (p.value.data_mut(), p.grad.data());
            let (m, v) = (m.data_mut(), v.data_mut());
            let threads = crate::real::threads();
            if threads > 1 && x.len() >= 1 << 16 {
                use rayon::prelude::*;
                let chunk = x.len().div_ceil(threads * 4);
                x.par_chunks_mut(chunk)
                    .zip(g.par_chunks(chunk))
                    .zip(m.par_chunks_mut(chunk).zip(v.par_chunks_mut(chunk)))
                    .for_each(|((x, g), (m, v))| hp.apply(x, g, m, v));
            } else {
                hp.apply(x, g, m, v);
            }
        }
        Ok(())
    }
}

/// One Adam update's constants: decays, bias corrections, rate, epsilon.
#[derive(Clone, Copy)]
struct AdamStep {
    b1: f64,
    b2: f64,
    c1: f64,
    c2: f64,
    lr: f64,
    eps: f64,
}

impl AdamStep {
    /// Updates a run of parameters and their moments, in f64 as PyTorch's
    /// formula is written; vectorised (the same bits as one at a time).
    fn apply<T: Real>(self, x: &mut [T], g: &[T], m: &mut [T], v: &mut [T]) {
        let AdamStep {
            b1,
            b2,
            c1,
            c2,
            lr,
            eps,
        } = self;
        crate::real::vectorized(
            #[inline(always)]
            || {
                for (((x, g), mi), vi) in x.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
                    let gf = g.to_f64();
                    let mf = b1 * mi.to_f64() + (1.0 - b1) * gf;
                    let vf = b2 * vi.to_f64() + (1.0 - b2) * gf * gf;
                    *mi = T::from_f64(mf);
                    *vi = T::from_f64(vf);
                    let update = lr * (mf / c1) / ((vf / c2).sqrt() + eps);
                    *x = T::from_f64(x.to_f64() - update);
                }
            },
        )
    }
}
