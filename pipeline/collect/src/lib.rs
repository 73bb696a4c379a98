//! # homeseek-collect
//!
//! The collection server's library. Today: the store, where the browser
//! client's recordings arrive chunk by chunk (idempotent, ordered, one
//! header per recording), are committed whole in one transaction when the
//! last chunk arrives, and carry their validation state, on SQLite by
//! default and PostgreSQL by URL, through one code path and numbered
//! migrations; and validation by replay (`validate`: bit for bit through
//! the client's own session, then the paper's collection rule, and flags
//! for stalls, idling and loops), run by a pool of blocking workers
//! (`validate_pending`).
//!
//! ```
//! # tokio::runtime::Runtime::new().unwrap().block_on(async {
//! let path = std::env::temp_dir().join(format!("homeseek-collect-doc-{}.db", std::process::id()));
//! let store = homeseek_collect::Store::open(path.to_str().unwrap()).await.unwrap();
//! assert_eq!(store.schema_version().await.unwrap(), 3);
//! assert_eq!(store.counts().await.unwrap(), (0, 0));
//! # store.close().await;
//! # let _ = std::fs::remove_file(&path);
//! # });
//! ```

mod error;
mod export;
mod migrations;
mod participant;
mod review;
pub mod server;
mod sessions;
mod store;
mod study;
mod validate;
mod worker;

pub use error::CollectError;
pub use export::{Export, anonymise};
pub use participant::{Arrival, Claims, Completion, MTURK_PREVIEW, Signer};
pub use review::{Dashboard, Decision, Filter, ParticipantStats, Quota, SubmissionRow};
pub use server::{Collector, RateLimit, ServerConfig};
pub use sessions::{Feedback, Stage, Visit};
pub use store::{Store, Stored, Validation};
pub use study::{Assignment, DEFAULT_CONSENT, NoAssignment, StudySpec, default_instructions};
pub use validate::{IDLE_MS, LOOP_VISITS, OBJECTNAV_REACH, Report, STALL_COLLISIONS, validate};
pub use worker::{Scenes, validate_pending};
