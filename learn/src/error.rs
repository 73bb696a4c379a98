//! The learn crate's error type.

/// What can go wrong in the learn crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    /// Tensor shapes that do not fit (the message says where).
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// A label outside the action space.
    #[error("label {label} at step {step} is outside the {classes} actions")]
    Label {
        /// The label.
        label: usize,
        /// Its flat index.
        step: usize,
        /// Number of actions.
        classes: usize,
    },
    /// A checkpoint that does not fit the model (the message says why).
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// Bad hyperparameters (the message says which).
    #[error("invalid configuration: {0}")]
    Config(String),
}
