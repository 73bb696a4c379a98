//! A lookup table of learned vectors.

use rand_core::Rng;

use crate::error::LearnError;
use crate::init::normal;
use crate::param::{Module, Param};
use crate::real::Real;
use crate::tensor::Tensor;

/// `nn.Embedding`: index `i` → row `i` of `[count, dim]`, initialised
/// standard normal as in PyTorch.
#[derive(Clone, Debug)]
pub struct Embedding<T: Real = f32> {
    /// `[count, dim]`.
    pub weight: Param<T>,
}

impl<T: Real> Embedding<T> {
    /// `count` vectors of `dim` values.
    pub fn new<R: Rng + ?Sized>(name: &str, count: usize, dim: usize, rng: &mut R) -> Self {
        let data = (0..count * dim).map(|_| T::from_f64(normal(rng))).collect();
        Embedding {
            weight: Param::new(
                format!("{name}.weight"),
                Tensor::from_vec(vec![count, dim], data).expect("count × dim"),
            ),
        }
    }

    /// The rows for `indices`, `[indices.len(), dim]`; an index out of range is an error.
    pub fn forward(&self, indices: &[usize]) -> Result<Tensor<T>, LearnError> {
        let (count, dim) = (self.weight.value.shape()[0], self.weight.value.shape()[1]);
        let mut out = Tensor::zeros(vec![indices.len(), dim]);
        for (k, &i) in indices.iter().enumerate() {
            if i >= count {
                return Err(LearnError::Label {
                    label: i,
                    step: k,
                    classes: count,
                });
            }
            out.data_mut()[k * dim..][..dim]
                .copy_from_slice(&self.weight.value.data()[i * dim..][..dim]);
        }
        Ok(out)
    }

    /// Accumulates the rows' gradients.
    pub fn backward(&mut self, indices: &[usize], dy: &Tensor<T>) -> Result<(), LearnError> {
        let dim = self.weight.value.shape()[1];
        dy.expect_shape(&[indices.len(), dim], "embedding output gradient")?;
        for (k, &i) in indices.iter().enumerate() {
            for (g, v) in self.weight.grad.data_mut()[i * dim..][..dim]
                .iter_mut()
                .zip(&dy.data()[k * dim..][..dim])
            {
                *g += *v;
            }
        }
        Ok(())
    }
}

impl<T: Real> Module<T> for Embedding<T> {
    fn params(&self) -> Vec<&Param<T>> {
        vec![&self.weight]
    }
    fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        vec![&mut self.weight]
    }
}
