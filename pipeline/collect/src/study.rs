//! Studies and assignment: a study is one task's episodes, each wanted a
//! number of times (its quota); a participant who arrives is given the
//! least-collected episode they have not played, within their limits, as a
//! reservation that expires if they leave (neither MTurk nor Prolific tells
//! the server about a returned task). Every decision is one transaction.

use homeseek_client::EpisodeSpec;
use sqlx::Row;

use crate::error::CollectError;
use crate::participant::check_id;
use crate::store::{Store, now_ms};

/// A study's settings.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StudySpec {
    /// Its id (1-64 of `A-Z a-z 0-9 - _`).
    pub study_id: String,
    /// Demonstrations wanted per episode.
    pub quota: i64,
    /// Most episodes one participant may take in 24 hours.
    pub per_day: i64,
    /// Most episodes one participant may take in all.
    pub total: i64,
    /// How long a reservation holds (ms).
    pub reservation_ms: i64,
}

/// An episode reserved for a participant.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    /// Its id.
    pub assignment_id: String,
    /// The episode.
    pub episode: EpisodeSpec,
    /// When the reservation lapses (ms since the Unix epoch).
    pub expires_ms: i64,
}

/// Why a participant gets no episode.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum NoAssignment {
    /// On the block list (with the reason).
    Blocked(String),
    /// At the study's limit for 24 hours.
    DailyLimit,
    /// At the study's limit in all.
    TotalLimit,
    /// Every episode they have not played is at its quota or reserved.
    NoneLeft,
}

const DAY_MS: i64 = 24 * 3600 * 1000;

impl Store {
    /// Creates a study of `episodes` (one task, distinct ids).
    pub async fn create_study(
        &self,
        spec: &StudySpec,
        episodes: &[EpisodeSpec],
    ) -> Result<(), CollectError> {
        check_id("study id", &spec.study_id)?;
        if spec.quota < 1 || spec.per_day < 1 || spec.total < 1 || spec.reservation_ms < 1000 {
            return Err(CollectError::Refused(
                "quota, per_day and total must be at least 1 and the reservation at least 1 s"
                    .into(),
            ));
        }
        let task = episodes
            .first()
            .ok_or_else(|| CollectError::Refused("a study needs episodes".into()))?
            .task();
        let mut ids = std::collections::BTreeSet::new();
        for e in episodes {
            check_id("episode id", e.episode_id())?;
            if e.task() != task {
                return Err(CollectError::Refused(
                    "a study's episodes are all of one task".into(),
                ));
            }
            if !ids.insert(e.episode_id()) {
                return Err(CollectError::Refused(format!(
                    "episode {:?} is listed twice",
                    e.episode_id()
                )));
            }
        }
        let _w = self.write.lock().await;
        let mut tx = self.pool.begin().await?;
        sqlx::query(
            "INSERT INTO studies (study_id, task, quota, per_day, total, reservation_ms, created_ms) VALUES ($1, $2, $3, $4, $5, $6, $7)",
        )
        .bind(spec.study_id.as_str())
        .bind(task.name())
        .bind(spec.quota)
        .bind(spec.per_day)
        .bind(spec.total)
        .bind(spec.reservation_ms)
        .bind(now_ms())
        .execute(&mut *tx)
        .await
        .map_err(|e| match e {
            sqlx::Error::Database(d) if d.is_unique_violation() => {
                CollectError::Refused(format!("study {:?} exists", spec.study_id))
            }
            e => e.into(),
        })?;
        for (k, e) in episodes.iter().enumerate() {
            sqlx::query("INSERT INTO study_episodes (study_id, episode_id, position, episode) VALUES ($1, $2, $3, $4)")
                .bind(spec.study_id.as_str())
                .bind(e.episode_id())
                .bind(k as i64)
                .bind(serde_json::to_string(&e.without_replay()).expect("an episode serialises"))
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Puts `participant` on the block list (or takes them off).
    pub async fn set_blocked(
        &self,
        participant: &str,
        blocked: Option<&str>,
        now_ms: i64,
    ) -> Result<(), CollectError> {
        let _w = self.write.lock().await;
        let mut tx = self.pool.begin().await?;
        upsert_participant(&mut tx, participant, now_ms).await?;
        sqlx::query("UPDATE participants SET blocked = $1, reason = $2 WHERE participant = $3")
            .bind(i64::from(blocked.is_some()))
            .bind(blocked)
            .bind(participant)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    /// An episode of `study_id` for `participant` at `now_ms`: their
    /// unexpired reservation if they hold one (a reload, a new tab), else
    /// the least-collected episode they have not played or reserved whose
    /// quota is not yet met, reserved for the study's time.
    pub async fn assign(
        &self,
        study_id: &str,
        participant: &str,
        now_ms: i64,
    ) -> Result<Result<Assignment, NoAssignment>, CollectError> {
        let _w = self.write.lock().await;
        let mut tx = self.pool.begin().await?;
        let Some(study) = sqlx::query(
            "SELECT quota, per_day, total, reservation_ms FROM studies WHERE study_id = $1",
        )
        .bind(study_id)
        .fetch_optional(&mut *tx)
        .await?
        else {
            return Err(CollectError::Refused(format!("no study {study_id:?}")));
        };
        let (quota, per_day, total, hold): (i64, i64, i64, i64) = (
            study.try_get(0)?,
            study.try_get(1)?,
            study.try_get(2)?,
            study.try_get(3)?,
        );
        upsert_participant(&mut tx, participant, now_ms).await?;
        let p = sqlx::query("SELECT blocked, reason FROM participants WHERE participant = $1")
            .bind(participant)
            .fetch_one(&mut *tx)
            .await?;
        let blocked: i64 = p.try_get(0)?;
        if blocked != 0 {
            let reason: Option<String> = p.try_get(1)?;
            tx.commit().await?;
            return Ok(Err(NoAssignment::Blocked(reason.unwrap_or_default())));
        }
        sqlx::query("UPDATE assignments SET state = 'expired' WHERE state = 'reserved' AND expires_ms <= $1")
            .bind(now_ms)
            .execute(&mut *tx)
            .await?;
        if let Some(r) = sqlx::query(
            "SELECT a.assignment_id, e.episode, a.expires_ms FROM assignments a JOIN study_episodes e ON e.study_id = a.study_id AND e.episode_id = a.episode_id WHERE a.study_id = $1 AND a.participant = $2 AND a.state = 'reserved'",
        )
        .bind(study_id)
        .bind(participant)
        .fetch_optional(&mut *tx)
        .await?
        {
            let a = assignment(&r)?;
            tx.commit().await?;
            return Ok(Ok(a));
        }
        let taken = |since: i64| {
            sqlx::query(
                "SELECT COUNT(*) FROM assignments WHERE study_id = $1 AND participant = $2 AND state <> 'expired' AND reserved_ms >= $3",
            )
            .bind(study_id)
            .bind(participant)
            .bind(since)
        };
        let all: i64 = taken(i64::MIN).fetch_one(&mut *tx).await?.try_get(0)?;
        if all >= total {
            tx.commit().await?;
            return Ok(Err(NoAssignment::TotalLimit));
        }
        let today: i64 = taken(now_ms - DAY_MS)
            .fetch_one(&mut *tx)
            .await?
            .try_get(0)?;
        if today >= per_day {
            tx.commit().await?;
            return Ok(Err(NoAssignment::DailyLimit));
        }
        // The least-collected open episode this participant has not held.
        let pick = sqlx::query(
            "SELECT e.episode_id, e.episode,
                    (SELECT COUNT(*) FROM assignments a WHERE a.study_id = e.study_id AND a.episode_id = e.episode_id AND a.state <> 'expired') AS active
             FROM study_episodes e
             WHERE e.study_id = $1
               AND NOT EXISTS (SELECT 1 FROM assignments m WHERE m.study_id = e.study_id AND m.episode_id = e.episode_id AND m.participant = $2 AND m.state <> 'expired')
               AND (SELECT COUNT(*) FROM assignments a WHERE a.study_id = e.study_id AND a.episode_id = e.episode_id AND a.state <> 'expired') < $3
             ORDER BY active, e.position
             LIMIT 1",
        )
        .bind(study_id)
        .bind(participant)
        .bind(quota)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(pick) = pick else {
            tx.commit().await?;
            return Ok(Err(NoAssignment::NoneLeft));
        };
        let episode_id: String = pick.try_get(0)?;
        let n: i64 = sqlx::query("SELECT COUNT(*) FROM assignments WHERE study_id = $1")
            .bind(study_id)
            .fetch_one(&mut *tx)
            .await?
            .try_get(0)?;
        let assignment_id = format!("{study_id}-{episode_id}-{}", n + 1);
        let expires = now_ms + hold;
        sqlx::query(
            "INSERT INTO assignments (assignment_id, study_id, episode_id, participant, state, reserved_ms, expires_ms) VALUES ($1, $2, $3, $4, 'reserved', $5, $6)",
        )
        .bind(assignment_id.as_str())
        .bind(study_id)
        .bind(episode_id.as_str())
        .bind(participant)
        .bind(now_ms)
        .bind(expires)
        .execute(&mut *tx)
        .await?;
        let text: String = pick.try_get(1)?;
        tx.commit().await?;
        Ok(Ok(Assignment {
            assignment_id,
            episode: EpisodeSpec::from_json(text.as_bytes())?,
            expires_ms: expires,
        }))
    }

    /// Marks an assignment done (its recording was submitted): it counts
    /// towards the quota for good and the participant never gets that
    /// episode again.
    pub async fn complete_assignment(&self, assignment_id: &str) -> Result<(), CollectError> {
        let _w = self.write.lock().await;
        let done = sqlx::query("UPDATE assignments SET state = 'submitted' WHERE assignment_id = $1 AND state = 'reserved'")
            .bind(assignment_id)
            .execute(&self.pool)
            .await?;
        if done.rows_affected() == 0 {
            return Err(CollectError::Refused(format!(
                "assignment {assignment_id:?} is not an open reservation (expired, done, or unknown)"
            )));
        }
        Ok(())
    }
}

fn assignment(r: &sqlx::any::AnyRow) -> Result<Assignment, CollectError> {
    let id: String = r.try_get(0)?;
    let text: String = r.try_get(1)?;
    Ok(Assignment {
        assignment_id: id,
        episode: EpisodeSpec::from_json(text.as_bytes())?,
        expires_ms: r.try_get(2)?,
    })
}

async fn upsert_participant(
    tx: &mut sqlx::Transaction<'_, sqlx::Any>,
    participant: &str,
    now_ms: i64,
) -> Result<(), CollectError> {
    let seen = sqlx::query("SELECT 1 FROM participants WHERE participant = $1")
        .bind(participant)
        .fetch_optional(&mut **tx)
        .await?;
    if seen.is_none() {
        sqlx::query(
            "INSERT INTO participants (participant, blocked, first_seen_ms) VALUES ($1, 0, $2)",
        )
        .bind(participant)
        .bind(now_ms)
        .execute(&mut **tx)
        .await?;
    }
    Ok(())
}
