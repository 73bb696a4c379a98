//! Seeded initialisation.

use rand_core::Rng;

use crate::real::Real;
use crate::tensor::Tensor;

/// Uniform in `[0, 1)` with 53 bits.
pub fn unit<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A tensor with values uniform in `[-bound, bound)`.
pub fn uniform<T: Real, R: Rng + ?Sized>(rng: &mut R, shape: Vec<usize>, bound: f64) -> Tensor<T> {
    let n = shape.iter().product();
    let data = (0..n)
        .map(|_| T::from_f64((unit(rng) * 2.0 - 1.0) * bound))
        .collect();
    Tensor::from_vec(shape, data).expect("the data fills the shape")
}
