//! A small dense tensor: row-major data with a checked shape.

use crate::error::LearnError;
use crate::real::Real;

/// A dense, row-major tensor.
///
/// ```
/// use homeseek_learn::Tensor;
/// let t = Tensor::from_vec(vec![2, 3], vec![1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
/// assert_eq!(t.shape(), &[2, 3]);
/// assert_eq!(t.data()[4], 5.0);
/// assert!(Tensor::from_vec(vec![2, 2], vec![1.0f32]).is_err());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Tensor<T: Real = f32> {
    shape: Vec<usize>,
    data: Vec<T>,
}

impl<T: Real> Tensor<T> {
    /// A tensor of zeros.
    pub fn zeros(shape: Vec<usize>) -> Self {
        let n = shape.iter().product();
        Tensor {
            shape,
            data: vec![T::ZERO; n],
        }
    }

    /// A tensor from its data, which must have `shape`'s element count.
    pub fn from_vec(shape: Vec<usize>, data: Vec<T>) -> Result<Self, LearnError> {
        let n: usize = shape.iter().product();
        if n != data.len() {
            return Err(LearnError::Shape(format!(
                "shape {shape:?} holds {n} values, got {}",
                data.len()
            )));
        }
        Ok(Tensor { shape, data })
    }

    /// The shape.
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// The values, row-major.
    pub fn data(&self) -> &[T] {
        &self.data
    }

    /// The values, mutably.
    pub fn data_mut(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// True when the tensor holds no value.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Checks the shape, naming `what` in the error.
    pub fn expect_shape(&self, want: &[usize], what: &str) -> Result<(), LearnError> {
        if self.shape != want {
            return Err(LearnError::Shape(format!(
                "{what}: expected shape {want:?}, got {:?}",
                self.shape
            )));
        }
        Ok(())
    }

    /// Checks the rank, naming `what` in the error.
    pub fn expect_rank(&self, rank: usize, what: &str) -> Result<(), LearnError> {
        if self.shape.len() != rank {
            return Err(LearnError::Shape(format!(
                "{what}: expected {rank} dimensions, got shape {:?}",
                self.shape
            )));
        }
        Ok(())
    }

    /// The same values under another shape of the same size (no copy).
    ///
    /// ```
    /// use homeseek_learn::Tensor;
    /// let t = Tensor::<f32>::zeros(vec![2, 3, 4]).reshape(vec![6, 4]).unwrap();
    /// assert_eq!(t.shape(), &[6, 4]);
    /// assert!(Tensor::<f32>::zeros(vec![2, 3]).reshape(vec![4]).is_err());
    /// ```
    pub fn reshape(self, shape: Vec<usize>) -> Result<Self, LearnError> {
        Tensor::from_vec(shape, self.data)
    }

    /// The values, row-major.
    pub fn into_data(self) -> Vec<T> {
        self.data
    }

    /// Sets every value to zero.
    pub fn fill_zero(&mut self) {
        self.data.fill(T::ZERO);
    }

    /// Converts to another scalar type.
    pub fn cast<U: Real>(&self) -> Tensor<U> {
        Tensor {
            shape: self.shape.clone(),
            data: self.data.iter().map(|v| U::from_f64(v.to_f64())).collect(),
        }
    }
}
