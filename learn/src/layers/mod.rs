//! Layers with forward and hand-written backward passes.
//!
//! Each layer's `forward` returns its output and whatever the backward pass
//! needs; `backward` takes that and the gradient of the loss with respect to
//! the output, accumulates parameter gradients into the layer's `Param`s and
//! returns the gradient with respect to the input.

pub mod conv2d;
pub mod embedding;
pub mod group_norm;
pub mod gru;
pub mod linear;
pub mod lstm;
pub mod pool;
pub mod relu;

pub use conv2d::{Conv2d, ConvAlgorithm};
pub use embedding::Embedding;
pub use group_norm::GroupNorm;
pub use gru::{Gru, GruOutput};
pub use linear::{Linear, categorical_head};
pub use lstm::{Lstm, LstmOutput};
pub use pool::{Pool2d, PoolKind};
pub use relu::Relu;
