//! The rectifier, `max(0, x)`.

use crate::error::LearnError;
use crate::real::Real;
use crate::tensor::Tensor;

/// `max(0, x)`, element-wise, any shape.
///
/// The in-place forms serve large activations: the output marks the active
/// units as well as the input does (`max(0, x) > 0` exactly where `x > 0`),
/// so a layer can rectify its pre-activation where it lies and take the
/// gradient back through the same buffer.
///
/// ```
/// use homeseek_learn::{layers::Relu, Tensor};
/// let mut x = Tensor::from_vec(vec![3], vec![-1.0f32, 0.0, 2.0]).unwrap();
/// Relu.forward_in_place(&mut x);
/// assert_eq!(x.data(), &[0.0, 0.0, 2.0]);
/// let mut dy = Tensor::from_vec(vec![3], vec![5.0f32, 5.0, 5.0]).unwrap();
/// Relu.backward_in_place(&x, &mut dy).unwrap();
/// assert_eq!(dy.data(), &[0.0, 0.0, 5.0]);
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct Relu;

impl Relu {
    /// The output.
    pub fn forward<T: Real>(&self, x: &Tensor<T>) -> Tensor<T> {
        let mut y = x.clone();
        self.forward_in_place(&mut y);
        y
    }

    /// `x ← max(0, x)`.
    pub fn forward_in_place<T: Real>(&self, x: &mut Tensor<T>) {
        crate::real::update_each(x.data_mut(), |v| v.max(T::ZERO));
    }

    /// `dx = dy` where `x > 0`, else 0 (the subgradient at 0 is 0, as PyTorch's).
    pub fn backward<T: Real>(
        &self,
        x: &Tensor<T>,
        dy: &Tensor<T>,
    ) -> Result<Tensor<T>, LearnError> {
        let mut dx = dy.clone();
        self.backward_in_place(x, &mut dx)?;
        Ok(dx)
    }

    /// `dy ← dy` where `x > 0`, else 0; `x` may be the input or the output.
    pub fn backward_in_place<T: Real>(
        &self,
        x: &Tensor<T>,
        dy: &mut Tensor<T>,
    ) -> Result<(), LearnError> {
        dy.expect_shape(x.shape(), "relu output gradient")?;
        crate::real::update_with(dy.data_mut(), x.data(), |g, v| {
            if v > T::ZERO { g } else { T::ZERO }
        });
        Ok(())
    }
}
