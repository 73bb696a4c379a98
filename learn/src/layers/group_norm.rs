//! Group normalisation over `[N, C, H, W]` (the paper's ResNets use it).

use crate::error::LearnError;
use crate::param::{Module, Param};
use crate::real::Real;
use crate::tensor::Tensor;

/// `nn.GroupNorm(groups, channels)`: each sample's channels split into
/// groups normalised to zero mean and unit variance (biased, eps 1e-5), then
/// scaled and shifted per channel (`weight` ones, `bias` zeros at start).
#[derive(Clone, Debug)]
pub struct GroupNorm<T: Real = f32> {
    /// Per-channel scale, `[C]`.
    pub weight: Param<T>,
    /// Per-channel shift, `[C]`.
    pub bias: Param<T>,
    /// Number of groups (divides the channels).
    pub groups: usize,
    /// Variance epsilon.
    pub eps: f64,
}

impl<T: Real> GroupNorm<T> {
    /// `groups` groups over `channels` channels.
    pub fn new(name: &str, groups: usize, channels: usize) -> Result<Self, LearnError> {
        if groups == 0 || !channels.is_multiple_of(groups) {
            return Err(LearnError::Config(format!(
                "{name}: {groups} groups do not divide {channels} channels"
            )));
        }
        let ones = Tensor::from_vec(vec![channels], vec![T::ONE; channels]).expect("[C]");
        Ok(GroupNorm {
            weight: Param::new(format!("{name}.weight"), ones),
            bias: Param::new(format!("{name}.bias"), Tensor::zeros(vec![channels])),
            groups,
            eps: 1e-5,
        })
    }

    fn dims(&self, x: &Tensor<T>) -> Result<(usize, usize, usize), LearnError> {
        x.expect_rank(4, "group-norm input")?;
        let c = self.weight.value.len();
        if x.shape()[1] != c {
            return Err(LearnError::Shape(format!(
                "{}: input has {} channels, expected {c}",
                self.weight.name,
                x.shape()[1]
            )));
        }
        Ok((x.shape()[0], c, x.shape()[2] * x.shape()[3]))
    }

    /// Per (sample, group): mean and inverse standard deviation.
    fn stats(&self, x: &Tensor<T>, n: usize, c: usize, hw: usize) -> Vec<(f64, f64)> {
        let per = c / self.groups * hw;
        (0..n * self.groups)
            .map(|g| {
                let v = &x.data()[g * per..][..per];
                let mean = v.iter().map(|a| a.to_f64()).sum::<f64>() / per as f64;
                let var = v.iter().map(|a| (a.to_f64() - mean).powi(2)).sum::<f64>() / per as f64;
                (mean, 1.0 / (var + self.eps).sqrt())
            })
            .collect()
    }

    /// The normalised output, same shape as `x`.
    pub fn forward(&self, x: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        let (n, c, hw) = self.dims(x)?;
        let stats = self.stats(x, n, c, hw);
        let cpg = c / self.groups;
        let mut y = Tensor::zeros(x.shape().to_vec());
        for (i, (v, out)) in x.data().iter().zip(y.data_mut().iter_mut()).enumerate() {
            let ch = (i / hw) % c;
            let (mean, inv) = stats[(i / hw / c) * self.groups + ch / cpg];
            *out = T::from_f64((v.to_f64() - mean) * inv) * self.weight.value.data()[ch]
                + self.bias.value.data()[ch];
        }
        Ok(y)
    }

    /// Accumulates the scale and shift gradients and returns `dx`.
    pub fn backward(&mut self, x: &Tensor<T>, dy: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        let (n, c, hw) = self.dims(x)?;
        dy.expect_shape(x.shape(), "group-norm output gradient")?;
        let stats = self.stats(x, n, c, hw);
        let (cpg, per) = (c / self.groups, c / self.groups * hw);
        let mut dx = Tensor::zeros(x.shape().to_vec());
        for (g, &(mean, inv)) in stats.iter().enumerate() {
            let base = g * per;
            // x̂ and dx̂ = dy · γ over the group.
            let (mut sum_d, mut sum_dx) = (0.0f64, 0.0f64);
            for k in 0..per {
                let ch = (g % self.groups) * cpg + k / hw;
                let xhat = (x.data()[base + k].to_f64() - mean) * inv;
                let d = dy.data()[base + k].to_f64();
                self.weight.grad.data_mut()[ch] += T::from_f64(d * xhat);
                self.bias.grad.data_mut()[ch] += T::from_f64(d);
                let dxhat = d * self.weight.value.data()[ch].to_f64();
                sum_d += dxhat;
                sum_dx += dxhat * xhat;
            }
            for k in 0..per {
                let ch = (g % self.groups) * cpg + k / hw;
                let xhat = (x.data()[base + k].to_f64() - mean) * inv;
                let dxhat = dy.data()[base + k].to_f64() * self.weight.value.data()[ch].to_f64();
                dx.data_mut()[base + k] =
                    T::from_f64(inv * (dxhat - sum_d / per as f64 - xhat * sum_dx / per as f64));
            }
        }
        Ok(dx)
    }
}

impl<T: Real> Module<T> for GroupNorm<T> {
    fn params(&self) -> Vec<&Param<T>> {
        vec![&self.weight, &self.bias]
    }
    fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        vec![&mut self.weight, &mut self.bias]
    }
}
