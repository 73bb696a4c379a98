//! Where recordings live while they arrive and after: SQLite by default
//! (one file, nothing to install), PostgreSQL for a `postgres://` URL,
//! through sqlx's `Any` driver, so both run the same statements.
//!
//! The upload rules are the store's, in one place:
//! * a chunk is idempotent: the same number with the same content is
//!   acknowledged again and stored once; with other content it is refused;
//! * every chunk of a recording repeats the first chunk's header;
//! * a recording is committed in the transaction that stores its last
//!   missing chunk: assembled (every number from 0 to the last, each
//!   continuing the one before), checked, and written as a submission
//!   awaiting validation; if it does not assemble, that chunk is refused and
//!   nothing changes. There is never a partial submission.

use homeseek_client::{Chunk, EpisodeSpec, Recording, RecordingHeader};
use sqlx::any::{AnyPoolOptions, install_default_drivers};
use sqlx::{AnyPool, Row};
use tokio::sync::Mutex;

use crate::error::CollectError;
use crate::migrations::{MIGRATIONS, latest};
use crate::validate::Report;

/// What storing a chunk did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Stored {
    /// Stored; the recording still misses chunks.
    Partial,
    /// Stored, and it completed the recording: now a submission awaiting
    /// validation.
    Submitted,
    /// Already held with this content: acknowledged again, stored once.
    Duplicate,
}

/// A submission's validation state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Validation {
    /// Awaiting its replay.
    Pending,
    /// Replayed bit for bit, and the task's rule holds.
    Valid,
    /// Valid, but a researcher should look first (why).
    Flagged(String),
    /// Refused, with the reason.
    Invalid(String),
}

impl Validation {
    fn column(&self) -> (&'static str, Option<&str>) {
        match self {
            Validation::Pending => ("pending", None),
            Validation::Valid => ("valid", None),
            Validation::Flagged(why) => ("flagged", Some(why)),
            Validation::Invalid(why) => ("invalid", Some(why)),
        }
    }
}

/// The collection's database.
pub struct Store {
    pub(crate) pool: AnyPool,
    /// Writes go one at a time: SQLite allows one writer anyway, and it
    /// keeps the read-then-write of a chunk free of races on both backends
    /// (the primary keys stay the last word).
    pub(crate) write: Mutex<()>,
}

impl Store {
    /// Opens (creating if need be) the database at `url`: `sqlite:PATH`
    /// (or a bare path) or `postgres://...`, and brings its schema up to
    /// date. A database at a newer schema is refused.
    pub async fn open(url: &str) -> Result<Store, CollectError> {
        install_default_drivers();
        let url = if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            url.to_string()
        } else {
            let path = url
                .strip_prefix("sqlite://")
                .or_else(|| url.strip_prefix("sqlite:"))
                .unwrap_or(url);
            format!("sqlite://{path}?mode=rwc")
        };
        let sqlite = url.starts_with("sqlite:");
        let pool = AnyPoolOptions::new()
            .max_connections(if sqlite { 4 } else { 8 })
            // A database that is down answers within seconds (503: the
            // page keeps its chunks and retries), not at the request timeout.
            .acquire_timeout(std::time::Duration::from_secs(5))
            .after_connect(move |conn, _| {
                Box::pin(async move {
                    if sqlite {
                        // Readers do not wait for the writer, and a writer
                        // waits (rather than fails) for another's commit.
                        sqlx::query("PRAGMA journal_mode = WAL")
                            .execute(&mut *conn)
                            .await?;
                        sqlx::query("PRAGMA busy_timeout = 10000")
                            .execute(&mut *conn)
                            .await?;
                        sqlx::query("PRAGMA foreign_keys = ON")
                            .execute(&mut *conn)
                            .await?;
                    }
                    Ok(())
                })
            })
            .connect(&url)
            .await?;
        let store = Store {
            pool,
            write: Mutex::new(()),
        };
        store.migrate().await?;
        Ok(store)
    }

    async fn migrate(&self) -> Result<(), CollectError> {
        let _w = self.write.lock().await;
        sqlx::query(
            "CREATE TABLE IF NOT EXISTS homeseek_migrations (version BIGINT PRIMARY KEY, applied_ms BIGINT NOT NULL)",
        )
        .execute(&self.pool)
        .await?;
        let found: i64 = sqlx::query("SELECT COALESCE(MAX(version), 0) FROM homeseek_migrations")
            .fetch_one(&self.pool)
            .await?
            .try_get(0)?;
        if found > latest() {
            return Err(CollectError::NewerSchema {
                found,
                known: latest(),
            });
        }
        for (version, statements) in MIGRATIONS.iter().filter(|m| m.0 > found) {
            let mut tx = self.pool.begin().await?;
            for s in *statements {
                sqlx::query(*s).execute(&mut *tx).await?;
            }
            sqlx::query("INSERT INTO homeseek_migrations (version, applied_ms) VALUES ($1, $2)")
                .bind(*version)
                .bind(now_ms())
                .execute(&mut *tx)
                .await?;
            tx.commit().await?;
        }
        Ok(())
    }

    /// The schema version the database is at.
    pub async fn schema_version(&self) -> Result<i64, CollectError> {
        Ok(
            sqlx::query("SELECT COALESCE(MAX(version), 0) FROM homeseek_migrations")
                .fetch_one(&self.pool)
                .await?
                .try_get(0)?,
        )
    }

    /// Stores `chunk` of a recording of `episode` (the episode its header
    /// names, as the study holds it). See the module's rules.
    pub async fn put_chunk(
        &self,
        episode: &EpisodeSpec,
        chunk: &Chunk,
    ) -> Result<Stored, CollectError> {
        let h = &chunk.header;
        let id = h.recording_id.as_str();
        let conflict = |problem: String| CollectError::Conflict {
            recording: id.to_string(),
            problem,
        };
        if h.episode_id != episode.episode_id() || h.task != episode.task() {
            return Err(CollectError::Refused(format!(
                "recording {id}: names {} episode {:?}, not this study's {:?}",
                h.task.name(),
                h.episode_id,
                episode.episode_id()
            )));
        }
        let header = serde_json::to_string(h).expect("a header serialises");
        let body = serde_json::to_string(chunk).expect("a chunk serialises");
        let _w = self.write.lock().await;
        let mut tx = self.pool.begin().await?;
        let row = sqlx::query("SELECT header, state FROM recordings WHERE recording_id = $1")
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?;
        let submitted = match row {
            None => {
                sqlx::query(
                    "INSERT INTO recordings (recording_id, task, episode_id, header, state, created_ms) VALUES ($1, $2, $3, $4, 'uploading', $5)",
                )
                .bind(id)
                .bind(h.task.name())
                .bind(h.episode_id.as_str())
                .bind(header.as_str())
                .bind(now_ms())
                .execute(&mut *tx)
                .await?;
                false
            }
            Some(r) => {
                let have: String = r.try_get(0)?;
                let state: String = r.try_get(1)?;
                let first: RecordingHeader = serde_json::from_str(&have)
                    .map_err(|e| CollectError::Refused(format!("stored header: {e}")))?;
                if first != *h {
                    return Err(conflict(format!(
                        "chunk {} has another header than the recording's first chunk",
                        chunk.seq
                    )));
                }
                state == "submitted"
            }
        };
        let held = sqlx::query("SELECT body FROM chunks WHERE recording_id = $1 AND seq = $2")
            .bind(id)
            .bind(i64::from(chunk.seq))
            .fetch_optional(&mut *tx)
            .await?;
        if let Some(r) = held {
            let have: String = r.try_get(0)?;
            return if have == body {
                Ok(Stored::Duplicate)
            } else {
                Err(conflict(format!(
                    "chunk {} was already received with other content",
                    chunk.seq
                )))
            };
        }
        if submitted {
            return Err(conflict(format!(
                "chunk {} arrived after the recording was submitted",
                chunk.seq
            )));
        }
        sqlx::query(
            "INSERT INTO chunks (recording_id, seq, first_step, steps, last, body) VALUES ($1, $2, $3, $4, $5, $6)",
        )
        .bind(id)
        .bind(i64::from(chunk.seq))
        .bind(i64::from(chunk.first_step))
        .bind(chunk.steps.len() as i64)
        .bind(i64::from(chunk.last))
        .bind(body.as_str())
        .execute(&mut *tx)
        .await?;
        // Complete when the chunks are 0..=n with n the one marked last.
        let r = sqlx::query(
            "SELECT COUNT(*), COALESCE(MAX(seq), -1), COALESCE(MAX(CASE WHEN last = 1 THEN seq ELSE -1 END), -1) FROM chunks WHERE recording_id = $1",
        )
        .bind(id)
        .fetch_one(&mut *tx)
        .await?;
        let (count, max, last): (i64, i64, i64) = (r.try_get(0)?, r.try_get(1)?, r.try_get(2)?);
        if last < 0 || max != last || count != last + 1 {
            tx.commit().await?;
            return Ok(Stored::Partial);
        }
        let rows = sqlx::query("SELECT body FROM chunks WHERE recording_id = $1 ORDER BY seq")
            .bind(id)
            .fetch_all(&mut *tx)
            .await?;
        let mut chunks = Vec::with_capacity(rows.len());
        for r in rows {
            let text: String = r.try_get(0)?;
            chunks.push(Chunk::from_json(text.as_bytes())?);
        }
        // A recording that does not assemble refuses its completing chunk:
        // the transaction rolls back, nothing partial is kept.
        let recording = Recording::assemble(episode, &chunks)?;
        sqlx::query(
            "INSERT INTO submissions (recording_id, recording, steps, validation) VALUES ($1, $2, $3, 'pending')",
        )
        .bind(id)
        .bind(recording.to_json())
        .bind(recording.steps().len() as i64)
        .execute(&mut *tx)
        .await?;
        sqlx::query(
            "UPDATE recordings SET state = 'submitted', submitted_ms = $1 WHERE recording_id = $2",
        )
        .bind(now_ms())
        .bind(id)
        .execute(&mut *tx)
        .await?;
        // A study's recording is its assignment's (same id): in the same
        // transaction the assignment counts for good (even if its
        // reservation lapsed meanwhile: the work was done) and its session
        // has one more episode done.
        let done = sqlx::query(
            "UPDATE assignments SET state = 'submitted' WHERE assignment_id = $1 AND state <> 'submitted'",
        )
        .bind(id)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() > 0 {
            sqlx::query(
                "UPDATE sessions SET done = done + 1 WHERE session_id = (SELECT session_id FROM assignments WHERE assignment_id = $1)",
            )
            .bind(id)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(Stored::Submitted)
    }

    /// The chunks held for a recording, in order (what a new tab resumes from).
    pub async fn chunks(&self, recording_id: &str) -> Result<Vec<Chunk>, CollectError> {
        let rows = sqlx::query("SELECT body FROM chunks WHERE recording_id = $1 ORDER BY seq")
            .bind(recording_id)
            .fetch_all(&self.pool)
            .await?;
        rows.iter()
            .map(|r| {
                let text: String = r.try_get(0)?;
                Ok(Chunk::from_json(text.as_bytes())?)
            })
            .collect()
    }

    /// A submission and its validation state.
    pub async fn submission(
        &self,
        recording_id: &str,
    ) -> Result<Option<(Recording, Validation)>, CollectError> {
        let Some(r) = sqlx::query(
            "SELECT recording, validation, reason FROM submissions WHERE recording_id = $1",
        )
        .bind(recording_id)
        .fetch_optional(&self.pool)
        .await?
        else {
            return Ok(None);
        };
        let text: String = r.try_get(0)?;
        let state: String = r.try_get(1)?;
        let reason: Option<String> = r.try_get(2)?;
        let v = match state.as_str() {
            "valid" => Validation::Valid,
            "flagged" => Validation::Flagged(reason.unwrap_or_default()),
            "invalid" => Validation::Invalid(reason.unwrap_or_default()),
            _ => Validation::Pending,
        };
        Ok(Some((Recording::from_json(text.as_bytes())?, v)))
    }

    /// Up to `limit` submissions awaiting validation, oldest first.
    pub async fn pending(&self, limit: i64) -> Result<Vec<Recording>, CollectError> {
        let rows = sqlx::query(
            "SELECT s.recording FROM submissions s JOIN recordings r ON r.recording_id = s.recording_id WHERE s.validation = 'pending' ORDER BY r.submitted_ms, s.recording_id LIMIT $1",
        )
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        rows.iter()
            .map(|r| {
                let text: String = r.try_get(0)?;
                Ok(Recording::from_json(text.as_bytes())?)
            })
            .collect()
    }

    /// Records a submission's validation.
    pub async fn set_validation(
        &self,
        recording_id: &str,
        v: &Validation,
    ) -> Result<(), CollectError> {
        let (state, reason) = v.column();
        let _w = self.write.lock().await;
        let done = sqlx::query(
            "UPDATE submissions SET validation = $1, reason = $2, validated_ms = $3 WHERE recording_id = $4",
        )
        .bind(state)
        .bind(reason)
        .bind(now_ms())
        .bind(recording_id)
        .execute(&self.pool)
        .await?;
        if done.rows_affected() == 0 {
            return Err(CollectError::Refused(format!(
                "no submission {recording_id}"
            )));
        }
        Ok(())
    }

    /// Records a validation report: the verdict, the collection rule's
    /// outcome, Habitat's SPL and the flags.
    pub async fn record_report(&self, report: &Report) -> Result<(), CollectError> {
        let (state, reason) = report.validation.column();
        let _w = self.write.lock().await;
        let done = sqlx::query(
            "UPDATE submissions SET validation = $1, reason = $2, validated_ms = $3, success = $4, spl = $5, flags = $6 WHERE recording_id = $7",
        )
        .bind(state)
        .bind(reason)
        .bind(now_ms())
        .bind(i64::from(report.collection_success))
        .bind(f64::from(report.spl))
        .bind(report.flags.join("; "))
        .bind(report.recording_id.as_str())
        .execute(&self.pool)
        .await?;
        if done.rows_affected() == 0 {
            return Err(CollectError::Refused(format!(
                "no submission {}",
                report.recording_id
            )));
        }
        Ok(())
    }

    /// The server-wide setting `name`, set to `make()` first if it has
    /// none: the token secret and the admin token stay the same across
    /// restarts (a participant's token outlives a crash).
    pub async fn setting_or(
        &self,
        name: &str,
        make: impl FnOnce() -> Result<String, CollectError>,
    ) -> Result<String, CollectError> {
        let get = || {
            sqlx::query("SELECT value FROM settings WHERE name = $1")
                .bind(name)
                .fetch_optional(&self.pool)
        };
        if let Some(r) = get().await? {
            return Ok(r.try_get(0)?);
        }
        let _w = self.write.lock().await;
        if let Some(r) = get().await? {
            return Ok(r.try_get(0)?);
        }
        let value = make()?;
        sqlx::query("INSERT INTO settings (name, value) VALUES ($1, $2)")
            .bind(name)
            .bind(value.as_str())
            .execute(&self.pool)
            .await?;
        Ok(value)
    }

    /// How many chunks and submissions the database holds.
    pub async fn counts(&self) -> Result<(i64, i64), CollectError> {
        let c: i64 = sqlx::query("SELECT COUNT(*) FROM chunks")
            .fetch_one(&self.pool)
            .await?
            .try_get(0)?;
        let s: i64 = sqlx::query("SELECT COUNT(*) FROM submissions")
            .fetch_one(&self.pool)
            .await?
            .try_get(0)?;
        Ok((c, s))
    }

    /// Closes the connections (a server shutting down).
    pub async fn close(&self) {
        self.pool.close().await;
    }
}

/// The server's clock, ms since the Unix epoch.
pub(crate) fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}
