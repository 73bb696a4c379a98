//! The scalar types tensors hold: `f32` for training, `f64` for gradient checks.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use std::cell::Cell;

use faer::{Accum, MatMut, MatRef, Par};

std::thread_local! {
    static THREADS: Cell<usize> = const { Cell::new(1) };
}

/// Runs `f` with the layers it calls on this thread using up to `threads`
/// threads of rayon's pool: large matrix products through faer, and
/// convolutions split over the batch. 1 (the default) is fully sequential.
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
pub fn with_threads<R>(threads: usize, f: impl FnOnce() -> R) -> R {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            THREADS.with(|t| t.set(self.0));
        }
    }
    let _restore = Restore(THREADS.with(|t| t.replace(threads.max(1))));
    f()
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

macro_rules! real {
    ($t:ty) => {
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
                // `from_row_major_slice_with_stride_mut` swaps the strides
                // (it builds a column-major matrix) and writes out of bounds.
                let c =
                    MatMut::from_column_major_slice_with_stride_mut(c, n, m, c_rs).transpose_mut();
                let beta = if accumulate {
                    Accum::Add
                } else {
                    Accum::Replace
                };
                faer::linalg::matmul::matmul(c, beta, a, b, 1.0, Par::Seq);
                clear_upper_state();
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
                let a = if ta {
                    MatRef::from_row_major_slice(a, k, m).transpose()
                } else {
                    MatRef::from_row_major_slice(a, m, k)
                };
                let b = if tb {
                    MatRef::from_row_major_slice(b, n, k).transpose()
                } else {
                    MatRef::from_row_major_slice(b, k, n)
                };
                let c = MatMut::from_row_major_slice_mut(c, m, n);
                let beta = if accumulate {
                    Accum::Add
                } else {
                    Accum::Replace
                };
                // Small products are not worth waking the pool for.
                let par = match threads() {
                    // Skinny products (a GRU step's few rows) lose more to
                    // the fork-join than they gain.
                    t if t > 1 && m >= 64 && n >= 64 && m * n * k >= 1 << 20 => Par::rayon(t),
                    _ => Par::Seq,
                };
                faer::linalg::matmul::matmul(c, beta, a, b, 1.0, par);
                clear_upper_state();
            }
        }
    };
}
real!(f32);
real!(f64);

/// The logistic function.
pub fn sigmoid<T: Real>(v: T) -> T {
    T::ONE / (T::ONE + (-v).exp())
}

/// The hyperbolic tangent (saturating to ±1 where e^(2v) overflows).
pub fn tanh<T: Real>(v: T) -> T {
    let e = (v + v).exp();
    if e.to_f64().is_infinite() {
        T::ONE
    } else {
        (e - T::ONE) / (e + T::ONE)
    }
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
