//! The experiment's error type.

use homeseek_geometry::GeometryError;
use homeseek_learn::LearnError;
use homeseek_tasks::TaskError;

/// Why an experiment, or reading one of its artefacts, failed.
///
/// Errors of the crates underneath pass through unchanged (`transparent`):
/// each prints its own cause once.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A config that cannot be run: the thing named and the problem.
    #[error("{what}: {problem}")]
    Config {
        /// The config (a file name, or "the embedded preset").
        what: String,
        /// What is wrong with it.
        problem: String,
    },
    /// An observation or demonstration that does not fit the policy.
    #[error("{0}")]
    Mismatch(String),
    /// An artefact written by a newer homeseek.
    #[error(
        "{what}: written by a newer homeseek (homeseek_schema {found}; this build reads up to {supported})"
    )]
    NewerSchema {
        /// The artefact.
        what: String,
        /// Its schema version.
        found: u32,
        /// The newest version this build reads.
        supported: u32,
    },
    /// An artefact that is not what its type says. The parser's complaint
    /// is part of the message, not a separate cause, so a printed chain
    /// says it once.
    #[error("{what}: {error}")]
    Artefact {
        /// The artefact.
        what: String,
        /// The parser's complaint.
        error: serde_json::Error,
    },
    /// Training one of the two imitators failed.
    #[error("training on the {demonstrations} demonstrations")]
    Training {
        /// Which demonstrations.
        demonstrations: &'static str,
        /// The failure.
        #[source]
        source: Box<ExperimentError>,
    },
    /// A scene or home.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// A task, episode, dataset or env.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// A policy, trainer or checkpoint.
    #[error(transparent)]
    Learn(#[from] LearnError),
}

/// The experiment's result type.
pub type Result<T, E = ExperimentError> = core::result::Result<T, E>;
