//! Average and max pooling over `[N, C, H, W]`, with square windows.

use crate::error::LearnError;
use crate::real::Real;
use crate::tensor::Tensor;

/// Which reduction a [`Pool2d`] applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoolKind {
    /// The window's mean.
    Average,
    /// The window's maximum (the first one on ties).
    Max,
}

/// Pooling with window `size` and stride `stride` (no padding).
#[derive(Clone, Copy, Debug)]
pub struct Pool2d {
    /// Average or max.
    pub kind: PoolKind,
    /// Window side.
    pub size: usize,
    /// Stride.
    pub stride: usize,
}

impl Pool2d {
    fn out(
        &self,
        x: &Tensor<impl Real>,
    ) -> Result<(usize, usize, usize, usize, usize, usize), LearnError> {
        x.expect_rank(4, "pooling input")?;
        let (n, c, h, w) = (x.shape()[0], x.shape()[1], x.shape()[2], x.shape()[3]);
        if self.size == 0 || self.stride == 0 || h < self.size || w < self.size {
            return Err(LearnError::Shape(format!(
                "pooling window {} (stride {}) does not fit a {h}x{w} input",
                self.size, self.stride
            )));
        }
        Ok((
            n,
            c,
            h,
            w,
            (h - self.size) / self.stride + 1,
            (w - self.size) / self.stride + 1,
        ))
    }

    /// The pooled `[N, C, oh, ow]`.
    pub fn forward<T: Real>(&self, x: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        let (n, c, h, w, oh, ow) = self.out(x)?;
        let mut y = Tensor::zeros(vec![n, c, oh, ow]);
        let area = T::from_f64((self.size * self.size) as f64);
        for p in 0..n * c {
            let src = &x.data()[p * h * w..][..h * w];
            for oy in 0..oh {
                for ox in 0..ow {
                    let mut acc = match self.kind {
                        PoolKind::Average => T::ZERO,
                        PoolKind::Max => src[oy * self.stride * w + ox * self.stride],
                    };
                    for ky in 0..self.size {
                        for kx in 0..self.size {
                            let v = src[(oy * self.stride + ky) * w + ox * self.stride + kx];
                            acc = match self.kind {
                                PoolKind::Average => acc + v,
                                PoolKind::Max => acc.max(v),
                            };
                        }
                    }
                    y.data_mut()[(p * oh + oy) * ow + ox] = if self.kind == PoolKind::Average {
                        acc / area
                    } else {
                        acc
                    };
                }
            }
        }
        Ok(y)
    }

    /// The input gradient: spread evenly (average) or to the maximum (max).
    pub fn backward<T: Real>(
        &self,
        x: &Tensor<T>,
        dy: &Tensor<T>,
    ) -> Result<Tensor<T>, LearnError> {
        let (n, c, h, w, oh, ow) = self.out(x)?;
        dy.expect_shape(&[n, c, oh, ow], "pooling output gradient")?;
        let mut dx = Tensor::zeros(x.shape().to_vec());
        let area = T::from_f64((self.size * self.size) as f64);
        for p in 0..n * c {
            let src = &x.data()[p * h * w..][..h * w];
            for oy in 0..oh {
                for ox in 0..ow {
                    let g = dy.data()[(p * oh + oy) * ow + ox];
                    let at =
                        |ky: usize, kx: usize| (oy * self.stride + ky) * w + ox * self.stride + kx;
                    match self.kind {
                        PoolKind::Average => {
                            for ky in 0..self.size {
                                for kx in 0..self.size {
                                    dx.data_mut()[p * h * w + at(ky, kx)] += g / area;
                                }
                            }
                        }
                        PoolKind::Max => {
                            let mut best = at(0, 0);
                            for ky in 0..self.size {
                                for kx in 0..self.size {
                                    if src[at(ky, kx)] > src[best] {
                                        best = at(ky, kx);
                                    }
                                }
                            }
                            dx.data_mut()[p * h * w + best] += g;
                        }
                    }
                }
            }
        }
        Ok(dx)
    }
}
