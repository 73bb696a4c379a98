//! 2-D convolution on faer's matrix product, two ways.
//!
//! * **im2col**: every input patch is unfolded into a column of a
//!   `(c·k·k) × (oh·ow)` matrix, and one product with the `o × (c·k·k)`
//!   weights gives the output. The unfolding copies the input `k²/s²` times
//!   over in short runs, which costs more than the product at the probe's
//!   sizes.
//! * **taps**: the input is split once into its `s²` *stride phases* (every
//!   `s`-th row and column from each offset, with a zero border), and each
//!   kernel tap `(ky, kx)` is one product of the `o × c` weights at that
//!   tap with a shifted window of one phase image: no copies beyond the
//!   split. Outputs are computed `wp` wide (`ow` plus the shift range), the
//!   extra columns are dropped. The backward pass runs the same products
//!   transposed and adds the phase gradients back onto the input.
//!
//! [`ConvAlgorithm::Auto`] uses taps where the input has enough channels for
//! the per-tap products (`c` is their inner dimension) to run well.

use rand_core::Rng;

use crate::error::LearnError;
use crate::init::uniform;
use crate::param::{Module, Param};
use crate::real::Real;
use crate::tensor::Tensor;

/// How a [`Conv2d`] computes (both give the same result up to the order of
/// floating-point sums; each is deterministic for a thread count).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ConvAlgorithm {
    /// Taps where the input has at least [`TAPS_MIN_CHANNELS`] channels,
    /// im2col below.
    #[default]
    Auto,
    /// Unfold patches into columns, one product.
    Im2col,
    /// One product per kernel tap over the input's stride phases.
    Taps,
}

/// Input channels from which [`ConvAlgorithm::Auto`] uses taps.
pub const TAPS_MIN_CHANNELS: usize = 8;

/// Where the stride phases and tap windows lie for one sample.
#[derive(Clone, Copy)]
struct Phases {
    /// Stride.
    s: usize,
    /// The least tap shift, in phase rows (`⌊-p / s⌋`, at most 0).
    dmin: isize,
    /// Phase image rows and columns (the output size plus the shift range).
    hp: usize,
    wp: usize,
    /// Elements per channel of a phase image (`hp·wp` and slack for the
    /// last window's over-wide columns).
    len: usize,
    /// Columns of the wide output: `oh·wp`.
    n: usize,
}

impl Phases {
    fn new(k: usize, s: usize, p: usize, oh: usize, ow: usize) -> Self {
        let (si, pi) = (s as isize, p as isize);
        let dmin = (-pi).div_euclid(si);
        let dmax = (k as isize - 1 - pi).div_euclid(si);
        let spread = (dmax - dmin) as usize;
        let (hp, wp) = (oh + spread, ow + spread);
        Phases {
            s,
            dmin,
            hp,
            wp,
            len: hp * wp + spread,
            n: oh * wp,
        }
    }

    /// Tap `(ky, kx)`'s phase and the offset of its window in that phase's
    /// channel images.
    fn tap(&self, ky: usize, kx: usize, p: usize) -> (usize, usize) {
        let (s, dmin) = (self.s as isize, self.dmin);
        let (ry, rx) = (ky as isize - p as isize, kx as isize - p as isize);
        let phase = (ry.rem_euclid(s) * s + rx.rem_euclid(s)) as usize;
        let off = (ry.div_euclid(s) - dmin) as usize * self.wp + (rx.div_euclid(s) - dmin) as usize;
        (phase, off)
    }

    /// For phase offset `q` (row or column) and an input extent `size`:
    /// the phase positions `[lo, hi)` that hold input and the input index of
    /// `lo`.
    fn valid(&self, q: usize, size: usize, positions: usize) -> (usize, usize, usize) {
        let (s, dmin) = (self.s as isize, self.dmin);
        // Input index of position i: s·(i + dmin) + q, within [0, size).
        let first = |i: isize| s * (i + dmin) + q as isize;
        let lo = (0..positions as isize).find(|&i| first(i) >= 0);
        let Some(lo) = lo else {
            return (0, 0, 0);
        };
        let hi = (lo..positions as isize)
            .take_while(|&i| first(i) < size as isize)
            .last()
            .map_or(lo, |i| i + 1);
        (lo as usize, hi as usize, first(lo).max(0) as usize)
    }
}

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
    /// How it computes.
    pub algorithm: ConvAlgorithm,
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
            algorithm: ConvAlgorithm::Auto,
        })
    }

    /// The same layer computing with `algorithm`.
    pub fn with_algorithm(mut self, algorithm: ConvAlgorithm) -> Self {
        self.algorithm = algorithm;
        self
    }

    /// Whether this layer uses taps on inputs of `c` channels.
    fn uses_taps(&self, c: usize) -> bool {
        match self.algorithm {
            ConvAlgorithm::Auto => c >= TAPS_MIN_CHANNELS,
            ConvAlgorithm::Im2col => false,
            ConvAlgorithm::Taps => c > 0,
        }
    }

    /// The weights of each tap as `o × c` matrices, tap `ky·k + kx`.
    fn tap_weights(&self, c: usize) -> Vec<T> {
        let (o, k) = (self.weight.value.shape()[0], self.kernel);
        let w = self.weight.value.data();
        let mut out = vec![T::ZERO; k * k * o * c];
        for oc in 0..o {
            for ci in 0..c {
                for t in 0..k * k {
                    out[(t * o + oc) * c + ci] = w[(oc * c + ci) * k * k + t];
                }
            }
        }
        out
    }

    /// Calls `f(input, phase, run)` for every run of one row that a phase
    /// image shares with the input: `input` indexes the sample at the run's
    /// first input (its next ones are `s` apart), `phase` the phase buffer
    /// (contiguous positions), `run` is the run's length.
    #[inline(always)] // runs under `vectorized`
    fn phase_rows(d: Dims, ph: &Phases, mut f: impl FnMut(usize, usize, usize)) {
        let Dims { c, h, w, .. } = d;
        let s = ph.s;
        for py in 0..s {
            let (ilo, ihi, iy0) = ph.valid(py, h, ph.hp);
            for px in 0..s {
                let (jlo, jhi, ix0) = ph.valid(px, w, ph.wp);
                if jlo == jhi {
                    continue;
                }
                for ci in 0..c {
                    let base = ((py * s + px) * c + ci) * ph.len;
                    for (i, iy) in (ilo..ihi).zip((iy0..).step_by(s)) {
                        f((ci * h + iy) * w + ix0, base + i * ph.wp + jlo, jhi - jlo);
                    }
                }
            }
        }
    }

    /// Splits one sample into its stride phases: `r[(phase·c + ci)·len +
    /// i·wp + j]` is input `(ci, s·(i + dmin) + py, s·(j + dmin) + px)`, zero
    /// outside the input (`r` must be zero there already).
    #[inline(always)] // runs under `vectorized`
    fn phase_split(&self, x: &[T], d: Dims, ph: &Phases, r: &mut [T]) {
        let s = ph.s;
        Self::phase_rows(d, ph, |xi, ri, len| {
            let (src, out) = (&x[xi..], &mut r[ri..ri + len]);
            match s {
                1 => out.copy_from_slice(&src[..len]),
                2 => gather_even(out, src),
                _ => {
                    for (o, v) in out.iter_mut().zip(src.iter().step_by(s)) {
                        *o = *v;
                    }
                }
            }
        });
    }

    /// The inverse of [`Self::phase_split`], adding: `dx += ` the phase
    /// gradients at the positions that hold input.
    #[inline(always)] // runs under `vectorized`
    fn phase_merge_add(&self, dr: &[T], d: Dims, ph: &Phases, dx: &mut [T]) {
        let (s, w) = (ph.s, d.w);
        Self::phase_rows(d, ph, |xi, ri, len| {
            // The rest of this input row, so the strided writes stay in it.
            let row_end = (xi / w + 1) * w;
            let (dst, run) = (&mut dx[xi..row_end], &dr[ri..ri + len]);
            match s {
                2 => scatter_even_add(dst, run),
                _ => {
                    for (d, v) in dst.iter_mut().step_by(s).zip(run) {
                        *d += *v;
                    }
                }
            }
        });
    }

    /// The forward pass of a run of samples by taps.
    fn forward_taps(&self, xs: &[T], ys: &mut [T], d: Dims, taps: &[T], relu: bool) {
        let Dims { c, h, w, oh, ow } = d;
        let (o, k, p) = (self.weight.value.shape()[0], self.kernel, self.padding);
        let ph = Phases::new(k, self.stride, p, oh, ow);
        let plane = oh * ow;
        let mut r = vec![T::ZERO; ph.s * ph.s * c * ph.len];
        let mut acc = vec![T::ZERO; o * ph.n];
        for (xb, out) in xs
            .chunks_exact(c * h * w)
            .zip(ys.chunks_exact_mut(o * plane))
        {
            crate::real::vectorized(
                #[inline(always)]
                || self.phase_split(xb, d, &ph, &mut r),
            );
            for ky in 0..k {
                for kx in 0..k {
                    let (phase, off) = ph.tap(ky, kx, p);
                    let t = ky * k + kx;
                    T::gemm_strided(
                        &mut acc,
                        ph.n,
                        &taps[t * o * c..][..o * c],
                        c,
                        &r[phase * c * ph.len + off..][..(c - 1) * ph.len + ph.n],
                        ph.len,
                        o,
                        c,
                        ph.n,
                        false,
                        false,
                        t > 0,
                    );
                }
            }
            // Drop the over-wide columns, add the bias.
            let bias = self.bias.value.data();
            crate::real::vectorized(
                #[inline(always)]
                || {
                    for (oc, (row, &b)) in out.chunks_exact_mut(plane).zip(bias).enumerate() {
                        let src = &acc[oc * ph.n..][..ph.n];
                        for (dst, line) in row.chunks_exact_mut(ow).zip(src.chunks(ph.wp)) {
                            for (y, v) in dst.iter_mut().zip(line) {
                                *y = activate(*v + b, relu);
                            }
                        }
                    }
                },
            );
        }
    }

    /// The gradients of a run of samples by taps: `dW` (in the weight's
    /// layout), `db`, and `dx` when asked.
    fn grads_taps(
        &self,
        xs: &[T],
        dys: &[T],
        d: Dims,
        mut dx: Option<&mut [T]>,
        through_relu: bool,
    ) -> (Vec<T>, Vec<T>) {
        let Dims { c, h, w, oh, ow } = d;
        let (o, k, p) = (self.weight.value.shape()[0], self.kernel, self.padding);
        let ph = Phases::new(k, self.stride, p, oh, ow);
        let plane = oh * ow;
        let taps = self.tap_weights(c);
        let phases = ph.s * ph.s * c * ph.len;
        let mut r = vec![T::ZERO; phases];
        let mut dr = vec![T::ZERO; phases];
        // The output gradient, as wide as the products' outputs; its extra
        // columns stay zero, so they add nothing anywhere.
        let mut dyw = vec![T::ZERO; o * ph.n];
        let mut dwt = vec![T::ZERO; k * k * o * c];
        let mut db = vec![T::ZERO; o];
        let window = (c - 1) * ph.len + ph.n;
        for (b, xb) in xs.chunks_exact(c * h * w).enumerate() {
            let g = &dys[b * o * plane..][..o * plane];
            crate::real::vectorized(
                #[inline(always)]
                || {
                    self.phase_split(xb, d, &ph, &mut r);
                    for (oc, row) in g.chunks_exact(plane).enumerate() {
                        let wide = &mut dyw[oc * ph.n..][..ph.n];
                        for (dst, line) in wide.chunks_mut(ph.wp).zip(row.chunks_exact(ow)) {
                            dst[..ow].copy_from_slice(line);
                        }
                        db[oc] += sum_lanes(row);
                    }
                },
            );
            let want_dx = dx.is_some();
            if want_dx {
                dr.fill(T::ZERO);
            }
            for ky in 0..k {
                for kx in 0..k {
                    let (phase, off) = ph.tap(ky, kx, p);
                    let t = ky * k + kx;
                    let start = phase * c * ph.len + off;
                    // dW_t += dy · R_tᵀ
                    T::gemm_strided(
                        &mut dwt[t * o * c..][..o * c],
                        c,
                        &dyw,
                        ph.n,
                        &r[start..][..window],
                        ph.len,
                        o,
                        ph.n,
                        c,
                        false,
                        true,
                        true,
                    );
                    if want_dx {
                        // dR_t += W_tᵀ · dy
                        T::gemm_strided(
                            &mut dr[start..][..window],
                            ph.len,
                            &taps[t * o * c..][..o * c],
                            c,
                            &dyw,
                            ph.n,
                            c,
                            o,
                            ph.n,
                            true,
                            false,
                            true,
                        );
                    }
                }
            }
            if let Some(dx) = dx.as_deref_mut() {
                crate::real::vectorized(
                    #[inline(always)]
                    || {
                        let dxs = &mut dx[b * c * h * w..][..c * h * w];
                        self.phase_merge_add(&dr, d, &ph, dxs);
                        if through_relu {
                            mask_by_rectifier(dxs, xb);
                        }
                    },
                );
            }
        }
        // Back to the weight's [o, c, k, k] layout.
        let mut dw = vec![T::ZERO; o * c * k * k];
        for oc in 0..o {
            for ci in 0..c {
                for t in 0..k * k {
                    dw[(oc * c + ci) * k * k + t] = dwt[(t * o + oc) * c + ci];
                }
            }
        }
        (dw, db)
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
        self.forward_impl(x, false)
    }

    /// `max(0, conv(x))`: the output and a [`crate::layers::Relu`] after it
    /// in one pass over the output (the same values as the two in turn).
    /// Pair it with [`Self::backward_through_relu`] on the next layer, or
    /// take its gradient with `Relu::backward_in_place` on this output.
    pub fn forward_relu(&self, x: &Tensor<T>) -> Result<Tensor<T>, LearnError> {
        self.forward_impl(x, true)
    }

    fn forward_impl(&self, x: &Tensor<T>, relu: bool) -> Result<Tensor<T>, LearnError> {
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
        let taps = self.uses_taps(c).then(|| self.tap_weights(c));
        let run = |xs: &[T], ys: &mut [T]| {
            if let Some(taps) = &taps {
                return self.forward_taps(xs, ys, d, taps, relu);
            }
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
                add_bias(out, &acc, self.bias.value.data(), plane, relu);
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
        Ok(self.grads(x, dy, Some(false))?.expect("dx was asked for"))
    }

    /// [`Self::backward`] for an input `x` that is a rectifier's output:
    /// returns the gradient with respect to that rectifier's input (`dx`
    /// where `x > 0`, else 0), in the same pass, as
    /// `Relu::backward_in_place(x, dx)` after `backward` would.
    pub fn backward_through_relu(
        &mut self,
        x: &Tensor<T>,
        dy: &Tensor<T>,
    ) -> Result<Tensor<T>, LearnError> {
        Ok(self.grads(x, dy, Some(true))?.expect("dx was asked for"))
    }

    /// Accumulates `dW` and `db` only: for a first layer, whose input (the
    /// image) needs no gradient, this skips the largest product of the pass.
    pub fn backward_params_only(
        &mut self,
        x: &Tensor<T>,
        dy: &Tensor<T>,
    ) -> Result<(), LearnError> {
        self.grads(x, dy, None).map(|_| ())
    }

    /// `dx`: `None` for none, `Some(through_relu)` for one.
    fn grads(
        &mut self,
        x: &Tensor<T>,
        dy: &Tensor<T>,
        dx_mode: Option<bool>,
    ) -> Result<Option<Tensor<T>>, LearnError> {
        let want_dx = dx_mode.is_some();
        let through_relu = dx_mode == Some(true);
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
                    .map(|((xs, dys), dxs)| this.grads_part(xs, dys, d, Some(dxs), through_relu))
                    .collect(),
                None => xs
                    .zip(dys)
                    .map(|(xs, dys)| this.grads_part(xs, dys, d, None, false))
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
            let (dw, db) = self.grads_part(
                x.data(),
                dy.data(),
                d,
                dx.as_mut().map(|t| t.data_mut()),
                through_relu,
            );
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
    fn grads_part(
        &self,
        xs: &[T],
        dys: &[T],
        d: Dims,
        dx: Option<&mut [T]>,
        through_relu: bool,
    ) -> (Vec<T>, Vec<T>) {
        if self.uses_taps(d.c) {
            return self.grads_taps(xs, dys, d, dx, through_relu);
        }
        crate::real::vectorized(
            #[inline(always)]
            || self.grads_part_inner(xs, dys, d, dx, through_relu),
        )
    }

    #[inline(always)]
    fn grads_part_inner(
        &self,
        xs: &[T],
        dys: &[T],
        d: Dims,
        mut dx: Option<&mut [T]>,
        through_relu: bool,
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
            if through_relu {
                mask_by_rectifier(dxs, &xs[b * c * h * w..][..c * h * w]);
            }
        }
        (dw, db)
    }
}

/// A rectifier applied or not: `max(0, v)` as [`crate::layers::Relu`]
/// computes it.
#[inline(always)]
fn activate<T: Real>(v: T, relu: bool) -> T {
    if relu { v.max(T::ZERO) } else { v }
}

/// `out[c][i] = acc[c][i] + bias[c]` over channels of `plane` values,
/// rectified when `relu`.
fn add_bias<T: Real>(out: &mut [T], acc: &[T], bias: &[T], plane: usize, relu: bool) {
    crate::real::vectorized(
        #[inline(always)]
        || {
            for ((row, src), &b) in out
                .chunks_exact_mut(plane)
                .zip(acc.chunks_exact(plane))
                .zip(bias)
            {
                for (y, v) in row.iter_mut().zip(src) {
                    *y = activate(*v + b, relu);
                }
            }
        },
    )
}

/// `g ← g` where `x > 0`, else 0 (the gradient through the rectifier
/// whose output is `x`), on one sample while it is in cache: branch-free, so
/// it vectorises.
#[inline(always)]
fn mask_by_rectifier<T: Real>(g: &mut [T], x: &[T]) {
    for (g, &v) in g.iter_mut().zip(x) {
        *g = if v > T::ZERO { *g } else { T::ZERO };
    }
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
