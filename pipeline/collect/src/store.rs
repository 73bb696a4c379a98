//! Where recordings live while they arrive and after: SQLite by default
//! (one file, nothing to install), PostgreSQL for a `postgres://` URL,
//! through sqlx's `Any` driver, so both run the same statements.
//!
//! The upload rules are the store's, in one place:
//! * a chunk is idempotent: the same number with the same content is
//!   acknowledged again and stored once; with other content it is refused;
//! * every chunk of a recording repeats the first chunk's header;
//! * a recording is committed in the transaction that stores its last
//!   missing chunk: checked to assemble (every number from 0 to the one
//!   marked last, each starting where the one before ended, from the
//!   chunks' columns) and written as a submission awaiting validation; if
//!   it does not assemble, that chunk is refused and nothing changes. There
//!   is never a partial submission. A submission is its chunks: read back,
//!   they are assembled under the episode they were stored for, so no
//!   recording is stored twice and no body is parsed under the write lock;
//! * once the chunk marked last is in, no chunk may follow it or claim to
//!   be last too.

use homeseek_client::{Chunk, EpisodeSpec, Recording};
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
    sqlite: bool,
}

impl Store {
    /// A transaction for writing, begun under [`Store::write`]. On SQLite
    /// it takes the write lock at `BEGIN IMMEDIATE`, where the busy timeout
    /// waits for it: a deferred transaction takes it at its first write,
    /// and there SQLite can refuse at once ("database is locked") instead
    /// of waiting.
    pub(crate) async fn write_tx(
        &self,
    ) -> Result<sqlx::Transaction<'static, sqlx::Any>, CollectError> {
        Ok(if self.sqlite {
            self.pool.begin_with("BEGIN IMMEDIATE").await?
        } else {
            self.pool.begin().await?
        })
    }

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
                        // A writer waits (rather than fails) for another's
                        // commit. (WAL is set once, below: the file keeps it.)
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
        if sqlite {
            // Readers do not wait for the writer. The mode is kept in the
            // file, so every later connection opens in it; it is set here,
            // before anything else uses the pool.
            sqlx::query("PRAGMA journal_mode = WAL")
                .execute(&pool)
                .await?;
        }
        let store = Store {
            pool,
            write: Mutex::new(()),
            sqlite,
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
            let mut tx = self.write_tx().await?;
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
        let mut tx = self.write_tx().await?;
        let row =
            sqlx::query("SELECT header, state, last_seq FROM recordings WHERE recording_id = $1")
                .bind(id)
                .fetch_optional(&mut *tx)
                .await?;
        let (submitted, mut last_seq) = match row {
            None => {
                sqlx::query(
                    "INSERT INTO recordings (recording_id, task, episode_id, header, state, created_ms, episode) VALUES ($1, $2, $3, $4, 'uploading', $5, $6)",
                )
                .bind(id)
                .bind(h.task.name())
                .bind(h.episode_id.as_str())
                .bind(header.as_str())
                .bind(now_ms())
                .bind(serde_json::to_string(&episode.without_replay()).expect("an episode serialises"))
                .execute(&mut *tx)
                .await?;
                (false, None)
            }
            Some(r) => {
                // Stored as this build serialises a header: the same
                // header is the same text.
                let have: String = r.try_get(0)?;
                if have != header {
                    return Err(conflict(format!(
                        "chunk {} has another header than the recording's first chunk",
                        chunk.seq
                    )));
                }
                let state: String = r.try_get(1)?;
                let last: Option<i64> = r.try_get(2)?;
                (state == "submitted", last)
            }
        };
        let seq = i64::from(chunk.seq);
        let held = || {
            sqlx::query("SELECT body FROM chunks WHERE recording_id = $1 AND seq = $2")
                .bind(id)
                .bind(seq)
        };
        let again = |have: String| {
            if have == body {
                Ok(Stored::Duplicate)
            } else {
                Err(conflict(format!(
                    "chunk {} was already received with other content",
                    chunk.seq
                )))
            }
        };
        if submitted {
            return match held().fetch_optional(&mut *tx).await? {
                Some(r) => again(r.try_get(0)?),
                None => Err(conflict(format!(
                    "chunk {} arrived after the recording was submitted",
                    chunk.seq
                ))),
            };
        }
        match last_seq {
            Some(last) if chunk.last && last != seq => {
                return Err(conflict(format!(
                    "chunk {seq} is marked last, but chunk {last} already was"
                )));
            }
            Some(last) if seq > last => {
                return Err(conflict(format!(
                    "chunk {seq} comes after the last chunk, {last}"
                )));
            }
            _ => {}
        }
        let inserted = sqlx::query(
            "INSERT INTO chunks (recording_id, seq, first_step, steps, last, body) VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (recording_id, seq) DO NOTHING",
        )
        .bind(id)
        .bind(seq)
        .bind(i64::from(chunk.first_step))
        .bind(chunk.steps.len() as i64)
        .bind(i64::from(chunk.last))
        .bind(body.as_str())
        .execute(&mut *tx)
        .await?;
        if inserted.rows_affected() == 0 {
            let have: String = held()
                .fetch_optional(&mut *tx)
                .await?
                .ok_or_else(|| conflict(format!("chunk {seq} vanished")))?
                .try_get(0)?;
            return again(have);
        }
        if chunk.last {
            sqlx::query("UPDATE recordings SET last_seq = $1 WHERE recording_id = $2")
                .bind(seq)
                .bind(id)
                .execute(&mut *tx)
                .await?;
            last_seq = Some(seq);
        }
        // Complete when the chunks are 0..=n with n the one marked last;
        // until the last one is known nothing can be.
        let Some(last) = last_seq else {
            tx.commit().await?;
            return Ok(Stored::Partial);
        };
        let r = sqlx::query("SELECT COUNT(*), MAX(seq) FROM chunks WHERE recording_id = $1")
            .bind(id)
            .fetch_one(&mut *tx)
            .await?;
        let (count, max): (i64, i64) = (r.try_get(0)?, r.try_get(1)?);
        if max != last || count != last + 1 {
            tx.commit().await?;
            return Ok(Stored::Partial);
        }
        // A recording that does not assemble refuses its completing chunk:
        // the transaction rolls back, nothing partial is kept. Assembling
        // asks only what the columns hold (every chunk repeats the first
        // one's header, checked as it came): numbered 0 to n, each starting
        // where the one before ended, only the last marked so. The bodies
        // stay as they are; a submission is read back by assembling them
        // (`Store::recording`), outside this lock.
        let rows = sqlx::query(
            "SELECT seq, first_step, steps, last FROM chunks WHERE recording_id = $1 ORDER BY seq",
        )
        .bind(id)
        .fetch_all(&mut *tx)
        .await?;
        let mut total = 0i64;
        for (i, r) in rows.iter().enumerate() {
            let (seq, first, steps, is_last): (i64, i64, i64, i64) =
                (r.try_get(0)?, r.try_get(1)?, r.try_get(2)?, r.try_get(3)?);
            let problem = if first != total {
                Some(format!(
                    "chunk {seq} starts at step {first}, but the chunks before end at step {total}"
                ))
            } else if (is_last != 0) != (i + 1 == rows.len()) {
                Some(format!("chunk {seq} is marked last but more follow"))
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(CollectError::Refused(format!("recording {id}: {problem}")));
            }
            total += steps;
        }
        sqlx::query(
            "INSERT INTO submissions (recording_id, recording, steps, validation) VALUES ($1, '', $2, 'pending')",
        )
        .bind(id)
        .bind(total)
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
        let rec = self.recording(recording_id, &text).await?;
        let state: String = r.try_get(1)?;
        let reason: Option<String> = r.try_get(2)?;
        let v = match state.as_str() {
            "valid" => Validation::Valid,
            "flagged" => Validation::Flagged(reason.unwrap_or_default()),
            "invalid" => Validation::Invalid(reason.unwrap_or_default()),
            _ => Validation::Pending,
        };
        Ok(Some((rec, v)))
    }

    /// A submission's recording: its chunks assembled under the episode
    /// they were stored for (or, `stored` non-empty, the whole recording a
    /// database of schema 2 or older kept).
    pub(crate) async fn recording(
        &self,
        recording_id: &str,
        stored: &str,
    ) -> Result<Recording, CollectError> {
        if !stored.is_empty() {
            return Ok(Recording::from_json(stored.as_bytes())?);
        }
        let episode: Option<String> =
            sqlx::query("SELECT episode FROM recordings WHERE recording_id = $1")
                .bind(recording_id)
                .fetch_one(&self.pool)
                .await?
                .try_get(0)?;
        let episode = episode.ok_or_else(|| {
            CollectError::Refused(format!("recording {recording_id} has no stored episode"))
        })?;
        let episode = EpisodeSpec::from_json(episode.as_bytes())?;
        Ok(Recording::assemble(
            &episode,
            &self.chunks(recording_id).await?,
        )?)
    }

    /// Up to `limit` submissions awaiting validation, oldest first.
    pub async fn pending(&self, limit: i64) -> Result<Vec<Recording>, CollectError> {
        let rows = sqlx::query(
            "SELECT s.recording_id, s.recording FROM submissions s JOIN recordings r ON r.recording_id = s.recording_id WHERE s.validation = 'pending' ORDER BY r.submitted_ms, s.recording_id LIMIT $1",
        )
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        let mut out = Vec::with_capacity(rows.len());
        for r in rows {
            let (id, text): (String, String) = (r.try_get(0)?, r.try_get(1)?);
            out.push(self.recording(&id, &text).await?);
        }
        Ok(out)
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
