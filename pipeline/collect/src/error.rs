//! The collection server's error type: what a participant's upload got
//! wrong (named, with the reason they are shown) apart from what went wrong
//! with the database.

use homeseek_client::ClientError;

/// What went wrong while collecting.
#[derive(Debug, thiserror::Error)]
pub enum CollectError {
    /// An upload the server refuses: malformed, out of order, or in
    /// conflict with what it already holds. Nothing was stored.
    #[error("{0}")]
    Refused(String),
    /// A chunk under a number the server already holds with other content,
    /// or a header that differs from the recording's first chunk.
    #[error("recording {recording}: {problem}")]
    Conflict {
        /// The recording id.
        recording: String,
        /// What conflicts.
        problem: String,
    },
    /// A recording or chunk the client crate refused.
    #[error(transparent)]
    Client(#[from] ClientError),
    /// The database is at a newer schema than this build knows.
    #[error(
        "the database is at schema version {found}, newer than this build's {known}; update homeseek"
    )]
    NewerSchema {
        /// The database's version.
        found: i64,
        /// This build's.
        known: i64,
    },
    /// The database failed.
    #[error("database: {0}")]
    Database(#[from] sqlx::Error),
}
