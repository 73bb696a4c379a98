//! [`PolicyInput`]: a batch of observations as tensors, time-major (row
//! `t · N + n` is step `t` of sequence `n`).

use alloc::vec::Vec;

use crate::real::Real;
use crate::tensor::Tensor;

/// A batch of `steps × envs` inputs, time-major.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyInput<T: Real = f32> {
    /// Time steps `T`.
    pub steps: usize,
    /// Sequences `N`.
    pub envs: usize,
    /// `[T·N, 3, H, W]` in [0, 1].
    pub rgb: Option<Tensor<T>>,
    /// `[T·N, 1, H, W]`, normalised depth.
    pub depth: Option<Tensor<T>>,
    /// `[T·N, 1, H, W]`, 1 where the goal category is.
    pub semantic_mask: Option<Tensor<T>>,
    /// `[T·N, 2]`.
    pub gps: Option<Tensor<T>>,
    /// `T·N` headings (radians).
    pub compass: Option<Vec<T>>,
    /// `T·N` goal category ids.
    pub goal: Option<Vec<usize>>,
    /// `T·N` previous action ids; `actions` (one past the last) at an episode's start.
    pub prev_action: Vec<usize>,
    /// Per sequence: the instruction tokens (`[N, L]` flattened) and lengths.
    pub instruction: Option<(Vec<usize>, Vec<usize>)>,
    /// `T·N` masks: 0 where an episode starts (the hidden state resets), else 1.
    pub masks: Vec<T>,
}
