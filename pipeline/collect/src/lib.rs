//! # homeseek-collect
//!
//! The collection server's library. Today: the store, where the browser
//! client's recordings arrive chunk by chunk (idempotent, ordered, one
//! header per recording), are committed whole in one transaction when the
//! last chunk arrives, and carry their validation state; on SQLite by
//! default and PostgreSQL by URL, through one code path and numbered
//! migrations.
//!
//! ```
//! # tokio::runtime::Runtime::new().unwrap().block_on(async {
//! let path = std::env::temp_dir().join(format!("homeseek-collect-doc-{}.db", std::process::id()));
//! let store = homeseek_collect::Store::open(path.to_str().unwrap()).await.unwrap();
//! assert_eq!(store.schema_version().await.unwrap(), 1);
//! assert_eq!(store.counts().await.unwrap(), (0, 0));
//! # store.close().await;
//! # let _ = std::fs::remove_file(&path);
//! # });
//! ```

mod error;
mod migrations;
mod store;

pub use error::CollectError;
pub use store::{Store, Stored, Validation};
