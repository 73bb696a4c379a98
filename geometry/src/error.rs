//! The geometry crate's error type.

use alloc::string::String;

/// What can go wrong in the geometry crate (outside file I/O, see
/// `formats::FormatError`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A mesh breaks its invariants (the message says which).
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A texture's size or texels are wrong (the message says how).
    #[error("invalid texture: {0}")]
    InvalidTexture(String),
    /// A scene breaks its invariants (the message says which).
    #[error("invalid scene: {0}")]
    InvalidScene(String),
    /// A category name that homeseek does not know.
    #[error("unknown {kind} category {name:?}")]
    UnknownCategory {
        /// `"object"` or `"room"`.
        kind: &'static str,
        /// The name as given.
        name: String,
    },
    /// Procedural-home parameters out of range (the message says which).
    #[error("invalid home parameters: {0}")]
    InvalidParams(String),
    /// The generator could not satisfy its invariants for this seed.
    #[error("could not generate a home for seed {seed}: {reason}")]
    GenerationFailed {
        /// The seed that failed.
        seed: u64,
        /// Why.
        reason: String,
    },
    /// A furniture model could not be used (the message says why).
    #[error("furniture model {model:?}: {problem}")]
    FurnitureModel {
        /// The model's catalogue id.
        model: String,
        /// What is wrong.
        problem: String,
    },
    /// A query was given a non-finite input.
    #[error("{what} is not finite")]
    NotFinite {
        /// What the input was (for example `"ray origin"`).
        what: &'static str,
    },
}
