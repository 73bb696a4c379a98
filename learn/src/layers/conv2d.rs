//! 2-D convolution through im2col and faer's matrix product.

use rand_core::Rng;

use crate::error::LearnError;
use crate::init::uniform;
use crate::param::{Module, Param};
use crate::real::Real;
use crate::tensor::Tensor;

/// Sizes of one sample: input channels and size, output size.
#[derive(Clone, Copy)]
struct Dims {
    c: usize,
    h: usize,
    w: usize,
    oh: usize,
    ow: usize,
}

/// A 2-D convolution on `[batch, channels, height, width]` inputs, with a
/// square kernel, stride and zero padding; `W` is `[out, in, k, k]` as in
/// PyTorch.
#[derive(Clone, Debug)]
pub struct Conv2d<T: Real = f32> {
    /// `[out, in, k, k]`.
    pub weight: Param<T>,
    /// `[out]`.
    pub bias: Param<T>,
    /// Kernel side.
    pub kernel: usize,
    /// Stride.
    pub stride: usize,
    /// Zero padding on every side.
    pub padding: usize,
}

impl<T: Real> Conv2d<T> {
    /// PyTorch's default initialisation: uniform in `±1/√(in·k·k)`.
    #[allow(clippy::too_many_arguments)] // PyTorch's constructor arguments
    pub fn new<R: Rng + ?Sized>(
        name: &str,
        inputs: usize,
        outputs: usize,
        kernel: usize,
        stride: usize,
        padding: usize,
        rng: &mut R,
    ) -> Result<Self, LearnError> {
        if kernel == 0 || stride == 0 {
            return Err(LearnError::Config(format!(
                "{name}: kernel {kernel} and stride {stride} must be positive"
            )));
        }
        let bound = 1.0 / ((inputs * kernel * kernel).max(1) as f64).sqrt();
        Ok(Conv2d {
            weight: Param::new(
                format!("{name}.weight"),
                uniform(rng, vec![outputs, inputs, kernel, kernel], bound),
            ),
            bias: Param::new(format!("{name}.bias"), uniform(rng, vec![outputs], bound)),
            kernel,
            stride,
            padding,
        })
    }

    /// Output height and width for an input of `h × w`.
    pub fn output_size(&self, h: usize, w: usize) -> Result<(usize, usize), LearnError> {
        let (k, s, p) = (self.kernel, self.stride, self.padding);
        if h + 2 * p < k || w + 2 * p < k {
            return Err(LearnError::Shape(format!(
                "{}: input {h}x{w} is smaller than the kernel {k}",
                self.weight.name
            )));
        }
        Ok(((h + 2 * p - k) / s + 1, (w + 2 * p - k) / s + 1))
    }

    fn check(
        &self,
        x: &Tensor<T>,
    ) -> Result<(usize, usize, usize, usize, usize, usize), LearnError> {
        x.expect_rank(4, "conv2d input")?;
        let (n, c, h, w) = (x.shape()[0], x.shape()[1], x.shape()[2], x.shape()[3]);
        if c != self.weight.value.shape()[1] {
            return Err(LearnError::Shape(format!(
                "{}: input has {c} channels, expected {}",
                self.weight.name,
                self.weight.value.shape()[1]
            )));
        }
        let (oh, ow) = self.output_size(h, w)?;
        Ok((n, c, h, w, oh, ow))
    }

    /// For kernel column `kx`, the output columns `ox` whose input column
    /// `ox·s + kx - p` lies inside the image: `lo..hi`.
    fn valid_columns(&self, kx: usize, w: usize, ow: usize) -> (usize, usize) {
        let (s, p) = (self.stride, self.padding);
        // ox·s + kx >= p  and  ox·s + kx - p <= w - 1
        let lo = p.saturating_sub(kx).div_ceil(s);
        let hi = if w + p > kx {
            ((w + p - kx - 1) / s + 1).min(ow)
        } else {
            0
        };
        (lo.min(hi), hi)
    }

    /// Unfolds one sample `[c, h, w]` into `[c·k·k, oh·ow]`. Rows of the
    /// output copy strided runs of the input; only the padding is zeroed.
    fn im2col(&self, x: &[T], d: Dims, cols: &mut [T]) {
        crate::real::vectorized(
            #[inline(always)]
            || self.im2col_inner(x, d, cols),
        )
    }

    #[inline(always)]
    fn im2col_inner(&self, x: &[T], d: Dims, cols: &mut [T]) {
        let Dims { c, h, w, oh, ow } = d;
        let (k, s, p) = (self.kernel, self.stride, self.padding);
        let plane = oh * ow;
        for ci in 0..c {
            let img = &x[ci * h * w..][..h * w];
            for ky in 0..k {
                for kx in 0..k {
                    let row = &mut cols[((ci * k + ky) * k + kx) * plane..][..plane];
                    let (lo, hi) = self.valid_columns(kx, w, ow);
                    for oy in 0..oh {
                        let out = &mut row[oy * ow..][..ow];
                        let iy = oy * s + ky;
                        if iy < p || iy - p >= h {
                            out.fill(T::ZERO);
                            continue;
                        }
                        let src = &img[(iy - p) * w..][..w];
                        out[..lo].fill(T::ZERO);
                        out[hi..].fill(T::ZERO);
                        if lo == hi {
                            continue;
                        }
                        let first = lo * s + kx - p;
                        if s == 1 {
                            out[lo..hi].copy_from_slice(&src[first..first + (hi - lo)]);
                        } else if s == 2 {
                            // Every other input: pairs vectorise as shuffles.
                            gather_even(&mut out[lo..hi], &src[first..]);
                        } else {
                            for (o, v) in out[lo..hi].iter_mut().zip(src[first..].iter().step_by(s))
                            {
                                *o = *v;
                            }
                        }
                    }
                }
            }
        }
    }

    /// The output `[batch, out, oh, ow]`.
    pub fn forward(&self, x: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        let (n, c, h, w, oh, ow) = self.check(x)?;
        let (o, ckk, plane) = (
            self.weight.value.shape()[0],
            c * self.kernel * self.kernel,
            oh * ow,
        );
        let mut y = Tensor::zeros(vec![n, o, oh, ow]);
        let d = Dims { c, h, w, oh, ow };
        let sample = c * h * w;
        // Samples are independent: split the batch over the threads asked
        // for (each output element is computed the same way either way).
        let per = n.div_ceil(crate::real::threads()).max(1);
        let run = |xs: &[T], ys: &mut [T]| {
            let mut cols = vec![T::ZERO; ckk * plane];
            // The product lands in a cache-sized scratch and reaches the
            // output in one pass with the bias: the output (64 MiB for the
            // probe's first layer) is written once, never read.
            let mut acc = vec![T::ZERO; o * plane];
            for (xb, out) in xs.chunks_exact(sample).zip(ys.chunks_exact_mut(o * plane)) {
                self.im2col(xb, d, &mut cols);
                T::gemm(
                    &mut acc,
                    self.weight.value.data(),
                    &cols,
                    o,
                    ckk,
                    plane,
                    false,
                    false,
                    false,
                );
                add_bias(out, &acc, self.bias.value.data(), plane);
            }
        };
        if per < n {
            use rayon::prelude::*;
            x.data()
                .par_chunks(per * sample)
                .zip(y.data_mut().par_chunks_mut(per * o * plane))
                .for_each(|(xs, ys)| run(xs, ys));
        } else {
            run(x.data(), y.data_mut());
        }
        Ok(y)
    }

    /// Accumulates `dW`, `db` and returns `dx`, given the input `x` and `dy`.
    pub fn backward(&mut self, x: &Tensor<T>, dy: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        Ok(self.grads(x, dy, true)?.expect("dx was asked for"))
    }

    /// Accumulates `dW` and `db` only: for a first layer, whose input (the
    /// image) needs no gradient, this skips the largest product of the pass.
    pub fn backward_params_only(
        &mut self,
        x: &Tensor<T>,
        dy: &Tensor<T>,
    ) -> Result<(), LearnError> {
        self.grads(x, dy, false).map(|_| ())
    }

    fn grads(
        &mut self,
        x: &Tensor<T>,
        dy: &Tensor<T>,
        want_dx: bool,
    ) -> Result<Option<Tensor<T>>, LearnError> {
        let (n, c, h, w, oh, ow) = self.check(x)?;
        let (o, plane) = (self.weight.value.shape()[0], oh * ow);
        dy.expect_shape(&[n, o, oh, ow], "conv2d output gradient")?;
        let mut dx = want_dx.then(|| Tensor::zeros(x.shape().to_vec()));
        let d = Dims { c, h, w, oh, ow };
        let (sample, out) = (c * h * w, o * plane);
        let per = n.div_ceil(crate::real::threads()).max(1);
        if per < n {
            // Each part of the batch sums its own dW and db; the parts are
            // added in order, so a thread count always gives the same bits.
            use rayon::prelude::*;
            let this = &*self;
            let xs = x.data().par_chunks(per * sample);
            let dys = dy.data().par_chunks(per * out);
            let parts: Vec<(Vec<T>, Vec<T>)> = match dx.as_mut() {
                Some(dx) => xs
                    .zip(dys)
                    .zip(dx.data_mut().par_chunks_mut(per * sample))
                    .map(|((xs, dys), dxs)| this.grads_part(xs, dys, d, Some(dxs)))
                    .collect(),
                None => xs
                    .zip(dys)
                    .map(|(xs, dys)| this.grads_part(xs, dys, d, None))
                    .collect(),
            };
            for (dw, db) in parts {
                for (g, v) in self.weight.grad.data_mut().iter_mut().zip(&dw) {
                    *g += *v;
                }
                for (g, v) in self.bias.grad.data_mut().iter_mut().zip(&db) {
                    *g += *v;
                }
            }
        } else {
            let (dw, db) =
                self.grads_part(x.data(), dy.data(), d, dx.as_mut().map(|t| t.data_mut()));
            for (g, v) in self.weight.grad.data_mut().iter_mut().zip(&dw) {
                *g += *v;
            }
            for (g, v) in self.bias.grad.data_mut().iter_mut().zip(&db) {
                *g += *v;
            }
        }
        Ok(dx)
    }

    /// The weight and bias gradients of the samples in `xs` / `dys`, and
    /// (when `dx` is given) their input gradients.
    fn grads_part(&self, xs: &[T], dys: &[T], d: Dims, dx: Option<&mut [T]>) -> (Vec<T>, Vec<T>) {
        crate::real::vectorized(
            #[inline(always)]
            || self.grads_part_inner(xs, dys, d, dx),
        )
    }

    #[inline(always)]
    fn grads_part_inner(
        &self,
        xs: &[T],
        dys: &[T],
        d: Dims,
        mut dx: Option<&mut [T]>,
    ) -> (Vec<T>, Vec<T>) {
        let Dims { c, h, w, oh, ow } = d;
        let (o, k, plane) = (self.weight.value.shape()[0], self.kernel, oh * ow);
        let ckk = c * k * k;
        let (s, p) = (self.stride, self.padding);
        let mut dw = vec![T::ZERO; o * ckk];
        let mut db = vec![T::ZERO; o];
        let mut cols = vec![T::ZERO; ckk * plane];
        let mut dcols = vec![T::ZERO; ckk * plane];
        let count = xs.len() / (c * h * w);
        for b in 0..count {
            self.im2col(&xs[b * c * h * w..][..c * h * w], d, &mut cols);
            let g = &dys[b * o * plane..][..o * plane];
            // dW += dy · colsᵀ ; db += row sums ; dcols = Wᵀ · dy.
            T::gemm(&mut dw, g, &cols, o, plane, ckk, false, true, true);
            for (oc, row) in g.chunks_exact(plane).enumerate() {
                db[oc] += sum_lanes(row);
            }
            let Some(dx) = dx.as_deref_mut() else {
                continue;
            };
            T::gemm(
                &mut dcols,
                self.weight.value.data(),
                g,
                ckk,
                o,
                plane,
                true,
                false,
                false,
            );
            // col2im: scatter-add back onto the input, over the same
            // strided runs as im2col.
            let dxs = &mut dx[b * c * h * w..][..c * h * w];
            for ci in 0..c {
                let img = &mut dxs[ci * h * w..][..h * w];
                for ky in 0..k {
                    for kx in 0..k {
                        let row = &dcols[((ci * k + ky) * k + kx) * plane..][..plane];
                        let (lo, hi) = self.valid_columns(kx, w, ow);
                        for oy in 0..oh {
                            let iy = oy * s + ky;
                            if iy < p || iy - p >= h || lo >= hi {
                                continue;
                            }
                            let dst = &mut img[(iy - p) * w..][..w];
                            let first = lo * s + kx - p;
                            let run = &row[oy * ow + lo..oy * ow + hi];
                            if s == 2 {
                                scatter_even_add(&mut dst[first..], run);
                            } else {
                                for (d, v) in dst[first..].iter_mut().step_by(s).zip(run) {
                                    *d += *v;
                                }
                            }
                        }
                    }
                }
            }
        }
        (dw, db)
    }
}

/// `out[c][i] = acc[c][i] + bias[c]` over channels of `plane` values.
fn add_bias<T: Real>(out: &mut [T], acc: &[T], bias: &[T], plane: usize) {
    crate::real::vectorized(
        #[inline(always)]
        || {
            for ((row, src), &b) in out
                .chunks_exact_mut(plane)
                .zip(acc.chunks_exact(plane))
                .zip(bias)
            {
                for (y, v) in row.iter_mut().zip(src) {
                    *y = *v + b;
                }
            }
        },
    )
}

/// `out[i] = src[2i]`, eight at a time so that the compiler turns it into
/// shuffles (the last block may have 15 inputs: it goes through a copy).
#[inline(always)]
fn gather_even<T: Copy>(out: &mut [T], src: &[T]) {
    let mut i = 0;
    while i + 8 <= out.len() {
        let base = 2 * i;
        let block: [T; 16] = match src.get(base..base + 16) {
            Some(s) => s.try_into().expect("16 inputs"),
            None => {
                let mut b = [src[base]; 16];
                b[..src.len() - base].copy_from_slice(&src[base..]);
                b
            }
        };
        for q in 0..8 {
            out[i + q] = block[2 * q];
        }
        i += 8;
    }
    for (q, o) in out[i..].iter_mut().enumerate() {
        *o = src[2 * (i + q)];
    }
}

/// `dst[2i] += src[i]`, eight at a time (the inverse of [`gather_even`]).
#[inline(always)]
fn scatter_even_add<T: Real>(dst: &mut [T], src: &[T]) {
    let mut i = 0;
    while i + 8 <= src.len() && 2 * i + 16 <= dst.len() {
        let d = &mut dst[2 * i..2 * i + 16];
        for q in 0..8 {
            d[2 * q] += src[i + q];
        }
        i += 8;
    }
    for (q, v) in src[i..].iter().enumerate() {
        dst[2 * (i + q)] += *v;
    }
}

/// The sum of `v` in eight interleaved partial sums (vectorisable, and
/// always added in the same order).
#[inline(always)]
fn sum_lanes<T: Real>(v: &[T]) -> T {
    let mut acc = [T::ZERO; 8];
    let mut chunks = v.chunks_exact(8);
    for c in &mut chunks {
        for q in 0..8 {
            acc[q] += c[q];
        }
    }
    for (q, x) in chunks.remainder().iter().enumerate() {
        acc[q] += *x;
    }
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

impl<T: Real> Module<T> for Conv2d<T> {
    fn params(&self) -> Vec<&Param<T>> {
        vec![&self.weight, &self.bias]
    }
    fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        vec![&mut self.weight, &mut self.bias]
    }
}
