//! The client's error type: every problem names the thing (a scene file, an
//! episode, a recording and its step) and what is wrong with it, so the page
//! can show it as it is.

use homeseek_tasks::TaskError;

/// What went wrong in the client.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// Scene, navmesh, episode or recording bytes that cannot be used.
    #[error("{what}: {problem}")]
    Input {
        /// Which input (`"scene.glb"`, `"episode"`, `"recording chunk 3"`, ...).
        what: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A recording whose replay does not reproduce what it recorded.
    #[error("recording {recording}: step {step}: {problem}")]
    Diverged {
        /// The recording id.
        recording: String,
        /// The step (0 is the start state).
        step: usize,
        /// Which field differs, with both values.
        problem: String,
    },
    /// A call in the wrong order (a step before an episode started, ...).
    #[error("{0}")]
    Lifecycle(&'static str),
    /// The task refused (an unknown action, an invalid episode, ...).
    #[error(transparent)]
    Task(#[from] TaskError),
}

impl ClientError {
    pub(crate) fn input(what: impl Into<String>, problem: impl Into<String>) -> Self {
        ClientError::Input {
            what: what.into(),
            problem: problem.into(),
        }
    }
}
