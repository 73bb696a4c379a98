//! The rectifier, `max(0, x)`.

use crate::error::LearnError;
use crate::real::Real;
use crate::tensor::Tensor;

/// `max(0, x)`, element-wise, any shape.
#[derive(Clone, Copy, Debug, Default)]
pub struct Relu;

impl Relu {
    /// The output.
    pub fn forward<T: Real>(&self, x: &Tensor<T>) -> Tensor<T> {
        let data = x.data().iter().map(|&v| v.max(T::ZERO)).collect();
        Tensor::from_vec(x.shape().to_vec(), data).expect("same shape")
    }

    /// `dx = dy` where `x > 0`, else 0 (the subgradient at 0 is 0, as PyTorch's).
    pub fn backward<T: Real>(
        &self,
        x: &Tensor<T>,
        dy: &Tensor<T>,
    ) -> Result<Tensor<T>, LearnError> {
        dy.expect_shape(x.shape(), "relu output gradient")?;
        let data = x
            .data()
            .iter()
            .zip(dy.data())
            .map(|(&v, &g)| if v > T::ZERO { g } else { T::ZERO })
            .collect();
        Ok(Tensor::from_vec(x.shape().to_vec(), data).expect("same shape"))
    }
}
