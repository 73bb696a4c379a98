//! A fully connected layer, `y = x Wᵀ + b`.

use rand_core::Rng;

use crate::error::LearnError;
use crate::init::uniform;
use crate::param::{Module, Param};
use crate::real::Real;
use crate::tensor::Tensor;

/// `y = x Wᵀ + b` on `[batch, in]` inputs; `W` is `[out, in]` as in PyTorch.
///
/// ```
/// use homeseek_learn::{layers::Linear, Tensor};
/// use rand_core::SeedableRng;
/// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
/// let layer = Linear::<f32>::new("fc", 3, 2, &mut rng);
/// let y = layer.forward(&Tensor::zeros(vec![4, 3])).unwrap();
/// assert_eq!(y.shape(), &[4, 2]);
/// ```
#[derive(Clone, Debug)]
pub struct Linear<T: Real = f32> {
    /// `[out, in]`.
    pub weight: Param<T>,
    /// `[out]`.
    pub bias: Param<T>,
}

impl<T: Real> Linear<T> {
    /// PyTorch's default initialisation: both uniform in `±1/√in`.
    pub fn new<R: Rng + ?Sized>(name: &str, inputs: usize, outputs: usize, rng: &mut R) -> Self {
        let bound = 1.0 / (inputs.max(1) as f64).sqrt();
        Linear {
            weight: Param::new(
                format!("{name}.weight"),
                uniform(rng, vec![outputs, inputs], bound),
            ),
            bias: Param::new(format!("{name}.bias"), uniform(rng, vec![outputs], bound)),
        }
    }

    fn dims(&self) -> (usize, usize) {
        (self.weight.value.shape()[1], self.weight.value.shape()[0])
    }

    /// The output for `x: [batch, in]`.
    pub fn forward(&self, x: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        let (i, o) = self.dims();
        x.expect_rank(2, "linear input")?;
        if x.shape()[1] != i {
            return Err(LearnError::Shape(format!(
                "{}: input has {} features, expected {i}",
                self.weight.name,
                x.shape()[1]
            )));
        }
        let n = x.shape()[0];
        let mut y = Tensor::zeros(vec![n, o]);
        for row in y.data_mut().chunks_exact_mut(o) {
            row.copy_from_slice(self.bias.value.data());
        }
        T::gemm(
            y.data_mut(),
            x.data(),
            self.weight.value.data(),
            n,
            i,
            o,
            false,
            true,
            true,
        );
        Ok(y)
    }

    /// Accumulates `dW`, `db` and returns `dx`, given the input `x` and `dy`.
    pub fn backward(&mut self, x: &Tensor<T>, dy: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        let (i, o) = self.dims();
        let n = x.shape()[0];
        dy.expect_shape(&[n, o], "linear output gradient")?;
        T::gemm(
            self.weight.grad.data_mut(),
            dy.data(),
            x.data(),
            o,
            n,
            i,
            true,
            false,
            true,
        );
        let db = self.bias.grad.data_mut();
        for row in dy.data().chunks_exact(o) {
            for (g, v) in db.iter_mut().zip(row) {
                *g += *v;
            }
        }
        let mut dx = Tensor::zeros(vec![n, i]);
        T::gemm(
            dx.data_mut(),
            dy.data(),
            self.weight.value.data(),
            n,
            o,
            i,
            false,
            false,
            false,
        );
        Ok(dx)
    }
}

impl<T: Real> Module<T> for Linear<T> {
    fn params(&self) -> Vec<&Param<T>> {
        vec![&self.weight, &self.bias]
    }
    fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        vec![&mut self.weight, &mut self.bias]
    }
}

/// The action head of the reference policies (`CategoricalNet`): a linear
/// layer with orthogonal weights of gain 0.01 and zero bias, so initial
/// action probabilities are nearly uniform.
pub fn categorical_head<T: Real, R: Rng + ?Sized>(
    name: &str,
    inputs: usize,
    actions: usize,
    rng: &mut R,
) -> Linear<T> {
    Linear {
        weight: Param::new(
            format!("{name}.weight"),
            crate::init::orthogonal(rng, actions, inputs, 0.01),
        ),
        bias: Param::new(format!("{name}.bias"), Tensor::zeros(vec![actions])),
    }
}
