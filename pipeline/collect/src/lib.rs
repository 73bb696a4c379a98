//! # homeseek-collect
//!
//! The collection server: participants from MTurk, Prolific or an invite
//! link go through a study (consent, instructions, a practice episode that
//! is never kept, the study's episodes, feedback, the way back to their
//! platform) in the browser client, uploading their recordings chunk by
//! chunk; every submission is validated by replaying it natively, bit for
//! bit, against the paper's collection rule; a researcher reviews it beside
//! the top-down map; approved ones are exported as a Habitat dataset.
//!
//! The layers, each a module: the [`Store`] (SQLite or PostgreSQL, numbered
//! migrations, idempotent chunks, a submission committed in one
//! transaction), studies and assignment ([`StudySpec`], quotas, limits,
//! reservations), participants ([`Arrival`], [`Signer`]) and their visits
//! ([`Visit`], [`Stage`]), validation by replay ([`validate`], run by
//! [`validate_pending`]), review ([`Filter`], [`Decision`], [`Dashboard`])
//! and export ([`Export`]), and the HTTP [`server`] (axum) over them.
//!
//! ```
//! # tokio::runtime::Runtime::new().unwrap().block_on(async {
//! use homeseek_collect::{Collector, Scenes, ServerConfig, Store, StudySpec};
//! let path = std::env::temp_dir().join(format!("homeseek-collect-doc-{}.db", std::process::id()));
//! let store = Store::open(path.to_str().unwrap()).await.unwrap();
//! assert_eq!(store.schema_version().await.unwrap(), 3);
//! assert_eq!(store.counts().await.unwrap(), (0, 0));
//! let collector = Collector::new(store, Scenes::new(), ServerConfig::new(b"\0asm".to_vec())).await.unwrap();
//! let _app = collector.router(); // serve it, or `collector.serve(listener, shutdown)`
//! # collector.store().close().await;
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
pub use review::{Dashboard, Decision, Filter, ParticipantStats, Quota, StudyRow, SubmissionRow};
pub use server::{Collector, RateLimit, ServerConfig};
pub use sessions::{Feedback, Stage, Visit};
pub use store::{Store, Stored, Validation};
pub use study::{Assignment, DEFAULT_CONSENT, NoAssignment, StudySpec, default_instructions};
pub use validate::{IDLE_MS, LOOP_VISITS, OBJECTNAV_REACH, Report, STALL_COLLISIONS, validate};
pub use worker::{Scenes, validate_pending};
