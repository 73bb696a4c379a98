//! Trainable parameters and their gradients.

use crate::real::Real;
use crate::tensor::Tensor;

/// A named parameter with its accumulated gradient.
#[derive(Clone, Debug, PartialEq)]
pub struct Param<T: Real = f32> {
    /// PyTorch-style name, for checkpoints (`"encoder.conv1.weight"`).
    pub name: String,
    /// The value.
    pub value: Tensor<T>,
    /// The gradient accumulated by backward passes since the last step.
    pub grad: Tensor<T>,
}

impl<T: Real> Param<T> {
    /// A parameter with a zero gradient.
    pub fn new(name: impl Into<String>, value: Tensor<T>) -> Self {
        let grad = Tensor::zeros(value.shape().to_vec());
        Param {
            name: name.into(),
            value,
            grad,
        }
    }
}

/// Anything with parameters.
pub trait Module<T: Real> {
    /// The parameters, in a fixed order.
    fn params(&self) -> Vec<&Param<T>>;
    /// The parameters, mutably, in the same order.
    fn params_mut(&mut self) -> Vec<&mut Param<T>>;
    /// Clears every gradient.
    fn zero_grad(&mut self) {
        for p in self.params_mut() {
            p.grad.fill_zero();
        }
    }
}
