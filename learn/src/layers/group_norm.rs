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

    /// Mean and inverse standard deviation of one group's values (biased
    /// variance, two passes).
    #[inline(always)] // runs under `vectorized`
    fn group_stats(&self, v: &[T]) -> (f64, f64) {
        let per = v.len() as f64;
        let mean = sum_lanes(v, |a| a).to_f64() / per;
        let m = T::from_f64(mean);
        let var = sum_lanes(v, |a| (a - m) * (a - m)).to_f64() / per;
        (mean, 1.0 / (var + self.eps).sqrt())
    }

    /// Samples per thread: the batch is split over the threads asked for
    /// (each sample is computed the same way either way).
    fn samples_per_part(n: usize) -> usize {
        n.div_ceil(crate::real::threads()).max(1)
    }

    /// The normalised output, same shape as `x`.
    pub fn forward(&self, x: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        let (n, c, hw) = self.dims(x)?;
        let cpg = c / self.groups;
        let mut y = Tensor::zeros(x.shape().to_vec());
        let (gamma, beta) = (self.weight.value.data(), self.bias.value.data());
        // Per group and channel, `y = a·x + b` with `a = γ/σ`, `b = β - μ·γ/σ`.
        let run = |xs: &[T], ys: &mut [T]| {
            crate::real::vectorized(
                #[inline(always)]
                || {
                    for (sx, sy) in xs.chunks_exact(c * hw).zip(ys.chunks_exact_mut(c * hw)) {
                        for (gi, (xg, yg)) in sx
                            .chunks_exact(cpg * hw)
                            .zip(sy.chunks_exact_mut(cpg * hw))
                            .enumerate()
                        {
                            let (mean, inv) = self.group_stats(xg);
                            for (k, (xc, yc)) in
                                xg.chunks_exact(hw).zip(yg.chunks_exact_mut(hw)).enumerate()
                            {
                                let ch = gi * cpg + k;
                                let a = inv * gamma[ch].to_f64();
                                let (a, b) =
                                    (T::from_f64(a), T::from_f64(beta[ch].to_f64() - mean * a));
                                for (o, &v) in yc.iter_mut().zip(xc) {
                                    *o = v * a + b;
                                }
                            }
                        }
                    }
                },
            )
        };
        let per = Self::samples_per_part(n);
        if per < n {
            use rayon::prelude::*;
            x.data()
                .par_chunks(per * c * hw)
                .zip(y.data_mut().par_chunks_mut(per * c * hw))
                .for_each(|(xs, ys)| run(xs, ys));
        } else {
            run(x.data(), y.data_mut());
        }
        Ok(y)
    }

    /// The scale and shift gradients (f64, per channel) of the samples in
    /// `xs`, writing their input gradients into `dxs`.
    fn backward_part(
        &self,
        xs: &[T],
        dys: &[T],
        dxs: &mut [T],
        c: usize,
        hw: usize,
    ) -> (Vec<f64>, Vec<f64>) {
        let cpg = c / self.groups;
        let per = (cpg * hw) as f64;
        let gamma = self.weight.value.data();
        let (mut dgamma, mut dbeta) = (vec![0.0f64; c], vec![0.0f64; c]);
        crate::real::vectorized(
            #[inline(always)]
            || {
                for ((sx, sd), sdx) in xs
                    .chunks_exact(c * hw)
                    .zip(dys.chunks_exact(c * hw))
                    .zip(dxs.chunks_exact_mut(c * hw))
                {
                    for (gi, ((xg, dg), dxg)) in sx
                        .chunks_exact(cpg * hw)
                        .zip(sd.chunks_exact(cpg * hw))
                        .zip(sdx.chunks_exact_mut(cpg * hw))
                        .enumerate()
                    {
                        let (mean, inv) = self.group_stats(xg);
                        // Per channel: Σ dy and Σ dy·x̂ = σ⁻¹(Σ dy·x − μ Σ dy).
                        let (mut sum_d, mut sum_dx) = (0.0f64, 0.0f64);
                        for (k, (xc, dc)) in
                            xg.chunks_exact(hw).zip(dg.chunks_exact(hw)).enumerate()
                        {
                            let ch = gi * cpg + k;
                            let s1 = sum_lanes(dc, |d| d).to_f64();
                            let s2 = sum_lanes2(dc, xc, |d, v| d * v).to_f64();
                            let sxh = inv * (s2 - mean * s1);
                            dgamma[ch] += sxh;
                            dbeta[ch] += s1;
                            let gm = gamma[ch].to_f64();
                            sum_d += gm * s1;
                            sum_dx += gm * sxh;
                        }
                        // dx = σ⁻¹(γ dy − Σγdy/m − x̂ Σγdy·x̂/m) = A·dy + B·x + C.
                        let b = -inv * inv * sum_dx / per;
                        let cc = -inv * sum_d / per - b * mean;
                        let (bt, ct) = (T::from_f64(b), T::from_f64(cc));
                        for (k, ((xc, dc), dxc)) in xg
                            .chunks_exact(hw)
                            .zip(dg.chunks_exact(hw))
                            .zip(dxg.chunks_exact_mut(hw))
                            .enumerate()
                        {
                            let a = T::from_f64(inv * gamma[gi * cpg + k].to_f64());
                            for ((o, &d), &v) in dxc.iter_mut().zip(dc).zip(xc) {
                                *o = a * d + bt * v + ct;
                            }
                        }
                    }
                }
            },
        );
        (dgamma, dbeta)
    }

    /// Accumulates the scale and shift gradients and returns `dx`.
    pub fn backward(&mut self, x: &Tensor<T>, dy: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        let (n, c, hw) = self.dims(x)?;
        dy.expect_shape(x.shape(), "group-norm output gradient")?;
        let mut dx = Tensor::zeros(x.shape().to_vec());
        let per = Self::samples_per_part(n);
        let this = &*self;
        let parts: Vec<(Vec<f64>, Vec<f64>)> = if per < n {
            use rayon::prelude::*;
            x.data()
                .par_chunks(per * c * hw)
                .zip(dy.data().par_chunks(per * c * hw))
                .zip(dx.data_mut().par_chunks_mut(per * c * hw))
                .map(|((xs, dys), dxs)| this.backward_part(xs, dys, dxs, c, hw))
                .collect()
        } else {
            vec![this.backward_part(x.data(), dy.data(), dx.data_mut(), c, hw)]
        };
        // Parts in order: a thread count always gives the same bits.
        let (mut dg, mut db) = (vec![0.0f64; c], vec![0.0f64; c]);
        for (pg, pb) in parts {
            for ch in 0..c {
                dg[ch] += pg[ch];
                db[ch] += pb[ch];
            }
        }
        for ch in 0..c {
            let g = &mut self.weight.grad.data_mut()[ch];
            *g += T::from_f64(dg[ch]);
            let b = &mut self.bias.grad.data_mut()[ch];
            *b += T::from_f64(db[ch]);
        }
        Ok(dx)
    }
}

/// `Σ f(v)` in eight interleaved partial sums (vectorisable; always added
/// in the same order).
#[inline(always)]
fn sum_lanes<T: Real>(v: &[T], f: impl Fn(T) -> T) -> T {
    let mut acc = [T::ZERO; 8];
    let mut chunks = v.chunks_exact(8);
    for c in &mut chunks {
        for q in 0..8 {
            acc[q] += f(c[q]);
        }
    }
    for (q, x) in chunks.remainder().iter().enumerate() {
        acc[q] += f(*x);
    }
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

/// `Σ f(a, b)` over pairs, as [`sum_lanes`].
#[inline(always)]
fn sum_lanes2<T: Real>(a: &[T], b: &[T], f: impl Fn(T, T) -> T) -> T {
    let mut acc = [T::ZERO; 8];
    let (mut ca, mut cb) = (a.chunks_exact(8), b.chunks_exact(8));
    for (x, y) in (&mut ca).zip(&mut cb) {
        for q in 0..8 {
            acc[q] += f(x[q], y[q]);
        }
    }
    for (q, (x, y)) in ca.remainder().iter().zip(cb.remainder()).enumerate() {
        acc[q] += f(*x, *y);
    }
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

impl<T: Real> Module<T> for GroupNorm<T> {
    fn params(&self) -> Vec<&Param<T>> {
        vec![&self.weight, &self.bias]
    }
    fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        vec![&mut self.weight, &mut self.bias]
    }
}
