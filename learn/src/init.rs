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

/// A standard normal sample (Box-Muller).
pub fn normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u = unit(rng).max(f64::MIN_POSITIVE);
    let v = unit(rng);
    (-2.0 * u.ln()).sqrt() * (core::f64::consts::TAU * v).cos()
}

/// A `rows × cols` matrix with orthonormal rows or columns (whichever are
/// fewer), times `gain`: PyTorch's `orthogonal_`, by Gram-Schmidt on a
/// Gaussian matrix with the sign of `R`'s diagonal kept.
pub fn orthogonal<T: Real, R: Rng + ?Sized>(
    rng: &mut R,
    rows: usize,
    cols: usize,
    gain: f64,
) -> Tensor<T> {
    let (tall, short) = (rows.max(cols), rows.min(cols));
    // `short` orthonormal vectors of length `tall`.
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(short);
    while q.len() < short {
        let mut v: Vec<f64> = (0..tall).map(|_| normal(rng)).collect();
        for u in &q {
            let d: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
            for (a, b) in v.iter_mut().zip(u) {
                *a -= d * b;
            }
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if norm > 1e-8 {
            q.push(v.into_iter().map(|a| a / norm).collect());
        }
    }
    let mut data = vec![T::ZERO; rows * cols];
    for (s, u) in q.iter().enumerate() {
        for (t, &val) in u.iter().enumerate() {
            // Rows ≥ cols: the vectors are columns; otherwise rows.
            let (r, c) = if rows >= cols { (t, s) } else { (s, t) };
            data[r * cols + c] = T::from_f64(val * gain);
        }
    }
    Tensor::from_vec(vec![rows, cols], data).expect("rows × cols")
}
