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
#[derive(Clone, Debug, PartialEq)]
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
    /// Task episodes in one visit (an MTurk assignment, a Prolific
    /// session): Habitat-Web bound a HIT to one episode.
    pub per_session: i64,
    /// The code a finished participant is given: Prolific's study
    /// completion code; empty, a code per session (HMAC of its id under the
    /// server's secret, so a researcher can check one).
    pub completion_code: String,
    /// The consent text (plain text, paragraphs split by blank lines);
    /// empty, [`DEFAULT_CONSENT`].
    pub consent: String,
    /// The instructions (plain text); empty, the task's default.
    pub instructions: String,
    /// The training episode every participant plays first, never kept as
    /// data (not one of the study's episodes); `None` skips training.
    pub training: Option<EpisodeSpec>,
}

/// The consent a study shows when it names none.
pub const DEFAULT_CONSENT: &str = "This is a research study about how people search homes. \
You will steer a virtual robot through a simulated home with the keyboard.\n\n\
What you do in the virtual home (your key presses and where the robot goes) is recorded and kept. \
Nothing else is: no camera, no microphone, no name. Your platform id is stored to pay you and to \
keep you from being given the same home twice, and it is replaced by an anonymous code in any data \
that is shared.\n\n\
Taking part is voluntary; you can stop at any time by closing the page.";

/// The instructions for `task` when a study names none.
pub fn default_instructions(task: homeseek_client::Task) -> &'static str {
    match task {
        homeseek_client::Task::ObjectNav => {
            "Find the object named at the top and stand close to it (within about a metre), looking at it, \
then press Submit.\n\nW moves forward, A and D (or the arrow keys) turn, the up and down arrows look up \
and down. Hold a key to keep going. Explore: open doors lead to other rooms. H shows the keys again.\n\n\
You first play one practice episode, which is not kept."
        }
        homeseek_client::Task::PickPlace => {
            "Find the object named at the top, pick it up, carry it to the receptacle and put it on it, then \
press Submit.\n\nW and S move forward and back, A and D turn, the arrows look around, Space picks up what \
the crosshair outlines (when it is near enough) and puts down what you hold. H shows the keys again.\n\n\
You first play one practice episode, which is not kept."
        }
    }
}

impl StudySpec {
    /// A study `study_id` with the defaults: one demonstration per episode,
    /// Habitat-Web's 100 episodes per participant a day, 1,000 in all, an
    /// hour's reservation, one episode per visit, a training episode none.
    ///
    /// ```
    /// let s = homeseek_collect::StudySpec::new("hm3d-pilot");
    /// assert_eq!((s.quota, s.per_day, s.reservation_ms), (1, 100, 3_600_000));
    /// ```
    pub fn new(study_id: impl Into<String>) -> StudySpec {
        StudySpec {
            study_id: study_id.into(),
            quota: 1,
            per_day: 100,
            total: 1000,
            reservation_ms: 3_600_000,
            per_session: 1,
            completion_code: String::new(),
            consent: String::new(),
            instructions: String::new(),
            training: None,
        }
    }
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
        if spec.quota < 1
            || spec.per_day < 1
            || spec.total < 1
            || spec.per_session < 1
            || spec.reservation_ms < 1000
        {
            return Err(CollectError::Refused(
                "quota, per_day, total and per_session must be at least 1 and the reservation at least 1 s"
                    .into(),
            ));
        }
        if !spec.completion_code.is_empty() {
            check_id("completion code", &spec.completion_code)?;
        }
        for (what, text) in [
            ("consent", &spec.consent),
            ("instructions", &spec.instructions),
        ] {
            if text.len() > 20_000 {
                return Err(CollectError::Refused(format!(
                    "the {what} text has {} bytes; at most 20000",
                    text.len()
                )));
            }
        }
        let task = episodes
            .first()
            .ok_or_else(|| CollectError::Refused("a study needs episodes".into()))?
            .task();
        let mut ids = std::collections::BTreeSet::new();
        if let Some(t) = &spec.training {
            if t.task() != task {
                return Err(CollectError::Refused(
                    "the training episode is of another task than the study's".into(),
                ));
            }
            if episodes.iter().any(|e| e.episode_id() == t.episode_id()) {
                return Err(CollectError::Refused(format!(
                    "the training episode {:?} is one of the study's episodes; it is never kept, so pick another",
                    t.episode_id()
                )));
            }
        }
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
        let mut tx = self.write_tx().await?;
        sqlx::query(
            "INSERT INTO studies (study_id, task, quota, per_day, total, reservation_ms, created_ms, per_session, completion_code, training, consent, instructions, salt) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13)",
        )
        .bind(spec.study_id.as_str())
        .bind(task.name())
        .bind(spec.quota)
        .bind(spec.per_day)
        .bind(spec.total)
        .bind(spec.reservation_ms)
        .bind(now_ms())
        .bind(spec.per_session)
        .bind(spec.completion_code.as_str())
        .bind(
            spec.training
                .as_ref()
                .map(|t| serde_json::to_string(&t.without_replay()).expect("an episode serialises")),
        )
        .bind(spec.consent.as_str())
        .bind(spec.instructions.as_str())
        .bind(random_hex(16)?)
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

    /// The scene ids every study's episodes (and training episodes) name,
    /// sorted: what a server must load.
    pub async fn study_scenes(&self) -> Result<Vec<String>, CollectError> {
        let mut out = std::collections::BTreeSet::new();
        for sql in [
            "SELECT episode FROM study_episodes",
            "SELECT training FROM studies WHERE training IS NOT NULL",
        ] {
            for r in sqlx::query(sql).fetch_all(&self.pool).await? {
                let text: String = r.try_get(0)?;
                out.insert(
                    EpisodeSpec::from_json(text.as_bytes())?
                        .scene_id()
                        .to_string(),
                );
            }
        }
        Ok(out.into_iter().collect())
    }

    /// Puts `participant` on the block list (or takes them off).
    pub async fn set_blocked(
        &self,
        participant: &str,
        blocked: Option<&str>,
        now_ms: i64,
    ) -> Result<(), CollectError> {
        let _w = self.write.lock().await;
        let mut tx = self.write_tx().await?;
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
        self.assign_for(study_id, participant, None, now_ms).await
    }

    /// [`Store::assign`] on behalf of a session: a reservation it hands
    /// out or hands back belongs to that session from then on (a new tab
    /// takes the episode over).
    pub(crate) async fn assign_for(
        &self,
        study_id: &str,
        participant: &str,
        session: Option<&str>,
        now_ms: i64,
    ) -> Result<Result<Assignment, NoAssignment>, CollectError> {
        let _w = self.write.lock().await;
        let mut tx = self.write_tx().await?;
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
            if let Some(session) = session {
                sqlx::query("UPDATE assignments SET session_id = $1 WHERE assignment_id = $2")
                    .bind(session)
                    .bind(a.assignment_id.as_str())
                    .execute(&mut *tx)
                    .await?;
            }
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
            "INSERT INTO assignments (assignment_id, study_id, episode_id, participant, state, reserved_ms, expires_ms, session_id) VALUES ($1, $2, $3, $4, 'reserved', $5, $6, $7)",
        )
        .bind(assignment_id.as_str())
        .bind(study_id)
        .bind(episode_id.as_str())
        .bind(participant)
        .bind(now_ms)
        .bind(expires)
        .bind(session)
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

/// `bytes` random bytes from the operating system, in hex.
pub(crate) fn random_hex(bytes: usize) -> Result<String, CollectError> {
    let mut b = vec![0u8; bytes];
    getrandom::fill(&mut b)
        .map_err(|e| CollectError::Refused(format!("the system's random source failed: {e}")))?;
    Ok(b.iter().map(|x| format!("{x:02x}")).collect())
}

pub(crate) async fn upsert_participant(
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
