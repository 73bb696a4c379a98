//! The scalar types tensors hold: `f32` for training, `f64` for gradient checks.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use std::cell::Cell;

use faer::{Accum, MatMut, MatRef, Par};

std::thread_local! {
    static THREADS: Cell<usize> = const { Cell::new(1) };
}

/// Runs `f` with the layers it calls using up to `threads` threads of
/// rayon's pool: large matrix products through faer, convolutions and
/// group norms split over the batch, GRU steps split by hidden units. 1 (the
/// default) is fully sequential, on this thread; with more, `f` runs on one
/// of rayon's workers (hence `Send`) and this thread waits for it.
/// Results are deterministic for a given thread count; a different count
/// may change the float rounding of weight gradients (the batch splits into
/// different partial sums).
///
/// ```
/// use homeseek_learn::{threads, with_threads};
/// assert_eq!(threads(), 1);
/// assert_eq!(with_threads(2, threads), 2);
/// assert_eq!(threads(), 1);
/// ```
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            THREADS.with(|t| t.set(self.0));
        }
    }
    let threads = threads.max(1);
    let run = || {
        let _restore = Restore(THREADS.with(|t| t.replace(threads)));
        f()
    };
    if threads == 1 || rayon::current_thread_index().is_some() {
        run()
    } else {
        // On one of rayon's workers: every parallel part inside then forks
        // and joins within the pool (the idle worker is spinning, and takes
        // the other half at once), instead of this thread handing each one
        // to the pool and sleeping until it is done. A GRU step's halves
        // last about 100 us; the hand-over cost about as much.
        rayon::scope(|_| run())
    }
}

/// The thread count [`with_threads`] set for this thread (1 outside it,
/// and inside rayon's workers, so work never nests).
pub fn threads() -> usize {
    THREADS.with(|t| t.get())
}

/// A real scalar: `f32` or `f64`.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// From an `f64` (rounding for `f32`).
    fn from_f64(v: f64) -> Self;
    /// To an `f64`.
    fn to_f64(self) -> f64;
    /// e^x.
    fn exp(self) -> Self;
    /// e^x for activations: libm's for `f64`; for `f32` a Cephes-style
    /// range reduction and degree-6 polynomial (relative error under 2.5e-7,
    /// about 2 ulp, on `[-87, 88]`; clamped outside it; NaN stays NaN) made
    /// of arithmetic only, so that loops of it vectorise.
    fn exp_fast(self) -> Self {
        self.exp()
    }
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// The larger of two.
    fn max(self, other: Self) -> Self;
    /// [`Real::gemm`] on row-major matrices whose rows are `rs` elements
    /// apart (`c_rs`, `a_rs`, `b_rs` for each; at least the row length):
    /// `a` is `m × k` (stored `k × m` when `ta`), `b` is `k × n` (stored
    /// `n × k` when `tb`), `c` is `m × n`. Each slice starts at its matrix's
    /// first element and must reach its last.
    #[allow(clippy::too_many_arguments)] // a BLAS-style signature
    fn gemm_strided(
        c: &mut [Self],
        c_rs: usize,
        a: &[Self],
        a_rs: usize,
        b: &[Self],
        b_rs: usize,
        m: usize,
        k: usize,
        n: usize,
        ta: bool,
        tb: bool,
        accumulate: bool,
    );
    /// `c = a · b` (or `c += a · b`), row-major: `a` is `m × k` (`k × m` when
    /// `ta`), `b` is `k × n` (`n × k` when `tb`), `c` is `m × n`.
    #[allow(clippy::too_many_arguments)] // a BLAS-style signature
    fn gemm(
        c: &mut [Self],
        a: &[Self],
        b: &[Self],
        m: usize,
        k: usize,
        n: usize,
        ta: bool,
        tb: bool,
        accumulate: bool,
    );
}

/// `e^x` in `f32` from arithmetic only (see [`Real::exp_fast`]).
#[inline(always)]
fn exp_f32(x: f32) -> f32 {
    // x = n·ln 2 + r, |r| <= ln 2 / 2; e^x = 2^n · e^r.
    let x = x.clamp(-87.3, 88.3);
    // Round to nearest through the 1.5·2^23 trick (no libm call).
    const SHIFT: f32 = 12_582_912.0;
    let n = (x * core::f32::consts::LOG2_E + SHIFT) - SHIFT;
    let r = x - n * 0.693_359_4 - n * -2.121_944_4e-4;
    let p = 1.987_569_1e-4f32;
    let p = p * r + 1.398_199_9e-3;
    let p = p * r + 8.333_452e-3;
    let p = p * r + 4.166_579_6e-2;
    let p = p * r + 1.666_666_5e-1;
    let p = p * r + 0.5;
    let y = p * r * r + r + 1.0;
    // 2^n through the exponent bits; n is in [-126, 127] after the clamp
    // (a NaN `x` gives n = 0 here, and NaN through `y`).
    let scale = f32::from_bits((((n as i32) + 127) as u32) << 23);
    y * scale
}

/// The one call into faer's product, for [`Real::gemm`] and
/// [`Real::gemm_strided`]: row-major matrices with row strides, `[m, k, n]`.
macro_rules! product {
    ($name:ident, $t:ty) => {
        #[allow(clippy::too_many_arguments)] // a BLAS-style signature
        fn $name(
            c: &mut [$t],
            c_rs: usize,
            a: &[$t],
            a_rs: usize,
            b: &[$t],
            b_rs: usize,
            [m, k, n]: [usize; 3],
            ta: bool,
            tb: bool,
            accumulate: bool,
            par: Par,
        ) {
            let a = if ta {
                MatRef::from_row_major_slice_with_stride(a, k, m, a_rs).transpose()
            } else {
                MatRef::from_row_major_slice_with_stride(a, m, k, a_rs)
            };
            let b = if tb {
                MatRef::from_row_major_slice_with_stride(b, n, k, b_rs).transpose()
            } else {
                MatRef::from_row_major_slice_with_stride(b, k, n, b_rs)
            };
            // The transpose of a column-major view: faer 0.24's
            // `from_row_major_slice_with_stride_mut` swaps the strides (it
            // builds a column-major matrix) and writes out of bounds.
            let c = MatMut::from_column_major_slice_with_stride_mut(c, n, m, c_rs).transpose_mut();
            let beta = if accumulate {
                Accum::Add
            } else {
                Accum::Replace
            };
            faer::linalg::matmul::matmul(c, beta, a, b, 1.0, par);
            clear_upper_state();
        }
    };
}

macro_rules! real {
    ($t:ty, $fast:path, $product:ident) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            fn to_f64(self) -> f64 {
                self as f64
            }
            fn exp(self) -> Self {
                <$t>::exp(self)
            }
            #[inline(always)] // into the caller's vectorised loop
            fn exp_fast(self) -> Self {
                $fast(self)
            }
            fn ln(self) -> Self {
                <$t>::ln(self)
            }
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            fn max(self, other: Self) -> Self {
                <$t>::max(self, other)
            }
            fn gemm_strided(
                c: &mut [Self],
                c_rs: usize,
                a: &[Self],
                a_rs: usize,
                b: &[Self],
                b_rs: usize,
                m: usize,
                k: usize,
                n: usize,
                ta: bool,
                tb: bool,
                accumulate: bool,
            ) {
                $product(
                    c,
                    c_rs,
                    a,
                    a_rs,
                    b,
                    b_rs,
                    [m, k, n],
                    ta,
                    tb,
                    accumulate,
                    Par::Seq,
                );
            }
            fn gemm(
                c: &mut [Self],
                a: &[Self],
                b: &[Self],
                m: usize,
                k: usize,
                n: usize,
                ta: bool,
                tb: bool,
                accumulate: bool,
            ) {
                assert!(
                    a.len() == m * k && b.len() == k * n && c.len() == m * n,
                    "gemm shapes"
                );
                // Small products are not worth waking the pool for.
                let par = match threads() {
                    // Skinny products (a GRU step's few rows) lose more to
                    // the fork-join than they gain.
                    t if t > 1 && m >= 64 && n >= 64 && m * n * k >= 1 << 20 => Par::rayon(t),
                    _ => Par::Seq,
                };
                let (a_rs, b_rs) = (if ta { m } else { k }, if tb { k } else { n });
                $product(c, n, a, a_rs, b, b_rs, [m, k, n], ta, tb, accumulate, par);
            }
        }
    };
}
product!(product_f32, f32);
product!(product_f64, f64);
real!(f32, exp_f32, product_f32);
real!(f64, f64::exp, product_f64);

/// The logistic function.
#[inline(always)]
pub fn sigmoid<T: Real>(v: T) -> T {
    T::ONE / (T::ONE + (-v).exp_fast())
}

/// The hyperbolic tangent, `1 - 2 / (e^(2v) + 1)`: branch-free, and ±1
/// where e^(2v) overflows or vanishes.
#[inline(always)]
pub fn tanh<T: Real>(v: T) -> T {
    let two = T::ONE + T::ONE;
    T::ONE - two / ((v + v).exp_fast() + T::ONE)
}

/// Clears the upper halves of the vector registers (`vzeroupper`) after a
/// matrix product.
///
/// faer's x86 kernels leave the AVX-512 upper state dirty. Until it is
/// cleared, every SSE instruction of the code around them (everything this
/// crate compiles for the baseline x86-64 target) pays a state-merge penalty:
/// measured here, `exp` over 786k values took 112 ms after one product
/// instead of 3.2 ms. A function built for AVX2 that touches a 256-bit
/// register gets a `vzeroupper` before its return from LLVM, which resets
/// the state whoever dirtied it.
#[inline]
pub(crate) fn clear_upper_state() {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        struct Touch;
        impl pulp::WithSimd for Touch {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, simd: S) {
                let v = simd.splat_f32s(core::hint::black_box(1.0));
                core::hint::black_box(simd.add_f32s(v, v));
            }
        }
        pulp::Simd::vectorize(simd, Touch);
    }
}

/// Runs `f` compiled for AVX2 + FMA where the CPU has them (through pulp's
/// runtime dispatch), so that the loops inlined into it are vectorised 8
/// lanes wide instead of the baseline's 4; elsewhere it just calls `f`.
/// Mark the closure `#[inline(always)]`, or it is compiled on its own for
/// the baseline. Results are bit-identical either way: Rust never contracts `a * b + c`
/// into a fused multiply-add, so only the width changes.
#[inline(always)]
pub(crate) fn vectorized<R>(f: impl FnOnce() -> R) -> R {
    struct Op<F>(F);
    impl<R, F: FnOnce() -> R> pulp::WithSimd for Op<F> {
        type Output = R;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> R {
            (self.0)()
        }
    }
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return pulp::Simd::vectorize(simd, Op(f));
    }
    f()
}

/// Element-wise updates of large buffers are split across the pool when
/// [`with_threads`] asks for more than one thread (below this many elements
/// the fork-join costs more than it saves).
const PAR_MAP_MIN: usize = 1 << 16;

/// `x[i] ← f(x[i], y[i])` (equal lengths), vectorised, and over the pool
/// when asked. In place: a new buffer of a large activation costs more in
/// page faults than the arithmetic.
pub(crate) fn update_with<T: Real>(x: &mut [T], y: &[T], f: impl Fn(T, T) -> T + Sync) {
    assert_eq!(x.len(), y.len(), "update_with lengths");
    let run = |x: &mut [T], y: &[T]| {
        vectorized(
            #[inline(always)]
            || {
                for (a, b) in x.iter_mut().zip(y) {
                    *a = f(*a, *b);
                }
            },
        )
    };
    let threads = threads();
    if threads > 1 && x.len() >= PAR_MAP_MIN {
        use rayon::prelude::*;
        let chunk = x.len().div_ceil(threads * 4);
        x.par_chunks_mut(chunk)
            .zip(y.par_chunks(chunk))
            .for_each(|(a, b)| run(a, b));
    } else {
        run(x, y)
    }
}

/// `x[i] ← f(x[i])`, as [`update_with`].
pub(crate) fn update_each<T: Real>(x: &mut [T], f: impl Fn(T) -> T + Sync) {
    let run = |x: &mut [T]| {
        vectorized(
            #[inline(always)]
            || {
                for a in x.iter_mut() {
                    *a = f(*a);
                }
            },
        )
    };
    let threads = threads();
    if threads > 1 && x.len() >= PAR_MAP_MIN {
        use rayon::prelude::*;
        let chunk = x.len().div_ceil(threads * 4);
        x.par_chunks_mut(chunk).for_each(run);
    } else {
        run(x)
    }
}

#[cfg(test)]
mod exp_tests {
    use super::*;

    /// A relative error under 2.5e-7 (about 2 ulp) over the whole range,
    /// NaN kept, saturating outside it.
    #[test]
    fn the_fast_exp_is_accurate() {
        let (lo, hi) = (-87.0f64, 88.0f64);
        let steps = 2_000_000;
        let mut worst = 0.0f64;
        for k in 0..=steps {
            let x = (lo + (hi - lo) * k as f64 / steps as f64) as f32;
            let want = (x as f64).exp();
            let got = x.exp_fast() as f64;
            let rel = ((got - want) / want).abs();
            worst = worst.max(rel);
        }
        assert!(worst < 2.5e-7, "worst relative error {worst}");
        assert!(worst > 0.0, "compared against something");
        assert!(f32::NAN.exp_fast().is_nan());
        assert!((200.0f32).exp_fast().is_finite() && (200.0f32).exp_fast() > 1e38);
        assert!((-200.0f32).exp_fast() < 1e-37);
        assert_eq!(0.0f32.exp_fast(), 1.0);
    }
}
