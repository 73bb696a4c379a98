//! A participant's visit and where it is in the study's flow: consent,
//! instructions, one training episode (never kept), the task episodes, a
//! short feedback form, the completion code. Each step forward is one
//! conditional update, so a double click or two tabs cannot skip or repeat
//! one.

use serde::{Deserialize, Serialize};
use sqlx::Row;

use crate::error::CollectError;
use crate::participant::{Arrival, check_id};
use crate::store::Store;
use crate::study::{Assignment, NoAssignment, upsert_participant};

/// Where a visit is in the flow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Reading the consent text.
    Consent,
    /// Reading the instructions.
    Instructions,
    /// Playing the training episode (not kept).
    Training,
    /// Playing the study's episodes.
    Task,
    /// Answering the feedback form.
    Feedback,
    /// Finished: the completion code is shown.
    Done,
    /// Did not consent: nothing is recorded.
    Declined,
}

impl Stage {
    /// Its name in the database and on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Consent => "consent",
            Stage::Instructions => "instructions",
            Stage::Training => "training",
            Stage::Task => "task",
            Stage::Feedback => "feedback",
            Stage::Done => "done",
            Stage::Declined => "declined",
        }
    }

    fn parse(s: &str) -> Result<Stage, CollectError> {
        Ok(match s {
            "consent" => Stage::Consent,
            "instructions" => Stage::Instructions,
            "training" => Stage::Training,
            "task" => Stage::Task,
            "feedback" => Stage::Feedback,
            "done" => Stage::Done,
            "declined" => Stage::Declined,
            other => {
                return Err(CollectError::Refused(format!(
                    "stored stage {other:?} is unknown"
                )));
            }
        })
    }
}

/// A visit as the database holds it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Visit {
    /// The session's id (from the platform's session: MTurk's assignment,
    /// Prolific's session, or the invite code in this study).
    pub session_id: String,
    /// The study.
    pub study_id: String,
    /// The participant (`Arrival::participant_key`).
    pub participant: String,
    /// How they arrived.
    pub arrival: Arrival,
    /// The newest token's number: older tokens no longer write.
    pub nonce: u64,
    /// Where the flow is.
    pub stage: Stage,
    /// Task episodes submitted in this visit.
    pub done: i64,
    /// The completion code, once finished.
    pub completion_code: Option<String>,
}

/// The feedback form's answers.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Feedback {
    /// How hard the task was, 1 (easy) to 5 (very hard).
    pub difficulty: u8,
    /// Whether the controls worked as expected.
    pub controls_ok: bool,
    /// Anything else (at most 2,000 characters).
    #[serde(default)]
    pub comments: String,
}

impl Feedback {
    /// Refuses answers out of range.
    pub fn check(&self) -> Result<(), CollectError> {
        if !(1..=5).contains(&self.difficulty) {
            return Err(CollectError::Refused("difficulty is 1 to 5".into()));
        }
        if self.comments.chars().count() > 2000 {
            return Err(CollectError::Refused(
                "comments are at most 2000 characters".into(),
            ));
        }
        Ok(())
    }
}

/// The session id a platform's arrival maps to in `study_id`.
fn session_id(study_id: &str, arrival: &Arrival) -> String {
    match arrival {
        Arrival::MTurk { assignment_id, .. } => {
            format!("mturk:{}", assignment_id.as_deref().unwrap_or_default())
        }
        Arrival::Prolific { session_id, .. } => format!("prolific:{session_id}"),
        Arrival::Invite { code } => format!("invite:{study_id}:{code}"),
    }
}

impl Store {
    /// A participant arrives at `study_id`: their visit (the platform's
    /// session) is opened or taken up again, and a new token number issued
    /// (so the tab that arrived last is the one that writes). A preview
    /// opens nothing.
    pub async fn arrive(
        &self,
        study_id: &str,
        arrival: &Arrival,
        now_ms: i64,
    ) -> Result<Visit, CollectError> {
        check_id("study id", study_id)?;
        if arrival.is_preview() {
            return Err(CollectError::Refused(
                "a preview starts no session: accept the HIT first".into(),
            ));
        }
        let session = session_id(study_id, arrival);
        let participant = arrival.participant_key();
        let _w = self.write.lock().await;
        let mut tx = self.write_tx().await?;
        let study = sqlx::query("SELECT 1 FROM studies WHERE study_id = $1")
            .bind(study_id)
            .fetch_optional(&mut *tx)
            .await?;
        if study.is_none() {
            return Err(CollectError::Refused(format!("no study {study_id:?}")));
        }
        upsert_participant(&mut tx, &participant, now_ms).await?;
        let held = sqlx::query("SELECT study_id, participant FROM sessions WHERE session_id = $1")
            .bind(session.as_str())
            .fetch_optional(&mut *tx)
            .await?;
        match held {
            None => {
                sqlx::query(
                    "INSERT INTO sessions (session_id, study_id, participant, arrival, nonce, stage, done, created_ms) VALUES ($1, $2, $3, $4, 1, 'consent', 0, $5)",
                )
                .bind(session.as_str())
                .bind(study_id)
                .bind(participant.as_str())
                .bind(serde_json::to_string(arrival).expect("an arrival serialises"))
                .bind(now_ms)
                .execute(&mut *tx)
                .await?;
            }
            Some(r) => {
                let (s, p): (String, String) = (r.try_get(0)?, r.try_get(1)?);
                // A platform session belongs to one participant in one study.
                if s != study_id || p != participant {
                    return Err(CollectError::Refused(
                        "this session belongs to another participant or study".into(),
                    ));
                }
                sqlx::query("UPDATE sessions SET nonce = nonce + 1 WHERE session_id = $1")
                    .bind(session.as_str())
                    .execute(&mut *tx)
                    .await?;
            }
        }
        tx.commit().await?;
        drop(_w);
        self.visit(&session)
            .await?
            .ok_or_else(|| CollectError::Refused(format!("session {session} vanished")))
    }

    /// A visit by its session id.
    pub async fn visit(&self, session_id: &str) -> Result<Option<Visit>, CollectError> {
        let Some(r) = sqlx::query(
            "SELECT study_id, participant, arrival, nonce, stage, done, completion_code FROM sessions WHERE session_id = $1",
        )
        .bind(session_id)
        .fetch_optional(&self.pool)
        .await?
        else {
            return Ok(None);
        };
        let arrival: String = r.try_get(2)?;
        let stage: String = r.try_get(4)?;
        let nonce: i64 = r.try_get(3)?;
        Ok(Some(Visit {
            session_id: session_id.to_string(),
            study_id: r.try_get(0)?,
            participant: r.try_get(1)?,
            arrival: serde_json::from_str(&arrival)
                .map_err(|e| CollectError::Refused(format!("stored arrival: {e}")))?,
            nonce: nonce.max(0) as u64,
            stage: Stage::parse(&stage)?,
            done: r.try_get(5)?,
            completion_code: r.try_get(6)?,
        }))
    }

    /// Moves a visit from `from` to `to`; false (and nothing changes) when
    /// it is not at `from` any more.
    pub async fn advance(
        &self,
        session_id: &str,
        from: Stage,
        to: Stage,
    ) -> Result<bool, CollectError> {
        let _w = self.write.lock().await;
        let done =
            sqlx::query("UPDATE sessions SET stage = $1 WHERE session_id = $2 AND stage = $3")
                .bind(to.name())
                .bind(session_id)
                .bind(from.name())
                .execute(&self.pool)
                .await?;
        Ok(done.rows_affected() == 1)
    }

    /// The visit's episode: its open reservation, or a new one, or why
    /// there is none.
    pub async fn assign_visit(
        &self,
        visit: &Visit,
        now_ms: i64,
    ) -> Result<Result<Assignment, NoAssignment>, CollectError> {
        self.assign_for(
            &visit.study_id,
            &visit.participant,
            Some(&visit.session_id),
            now_ms,
        )
        .await
    }

    /// Finishes a visit at the feedback stage: the answers and the
    /// completion code are kept; false when it is not at that stage.
    pub async fn finish(
        &self,
        session_id: &str,
        feedback: &Feedback,
        code: &str,
        now_ms: i64,
    ) -> Result<bool, CollectError> {
        feedback.check()?;
        check_id("completion code", code)?;
        let _w = self.write.lock().await;
        let done = sqlx::query(
            "UPDATE sessions SET stage = 'done', feedback = $1, completion_code = $2, finished_ms = $3 WHERE session_id = $4 AND stage = 'feedback'",
        )
        .bind(serde_json::to_string(feedback).expect("feedback serialises"))
        .bind(code)
        .bind(now_ms)
        .bind(session_id)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    /// What a study shows around its episodes: `(task, per_session,
    /// completion_code, consent, instructions, training episode JSON)`.
    pub(crate) async fn study_texts(
        &self,
        study_id: &str,
    ) -> Result<Option<StudyTexts>, CollectError> {
        let Some(r) = sqlx::query(
            "SELECT task, per_session, completion_code, consent, instructions, training FROM studies WHERE study_id = $1",
        )
        .bind(study_id)
        .fetch_optional(&self.pool)
        .await?
        else {
            return Ok(None);
        };
        let task: String = r.try_get(0)?;
        let training: Option<String> = r.try_get(5)?;
        Ok(Some(StudyTexts {
            task: homeseek_client::Task::parse(&task)
                .ok_or_else(|| CollectError::Refused(format!("stored task {task:?} is unknown")))?,
            per_session: r.try_get(1)?,
            completion_code: r.try_get(2)?,
            consent: r.try_get(3)?,
            instructions: r.try_get(4)?,
            training: training
                .map(|t| homeseek_client::EpisodeSpec::from_json(t.as_bytes()))
                .transpose()?,
        }))
    }

    /// The owner and episode of the assignment a recording is for:
    /// `(participant, session, episode)`.
    pub(crate) async fn assignment_owner(
        &self,
        assignment_id: &str,
    ) -> Result<Option<(String, Option<String>, homeseek_client::EpisodeSpec)>, CollectError> {
        let Some(r) = sqlx::query(
            "SELECT a.participant, a.session_id, e.episode FROM assignments a JOIN study_episodes e ON e.study_id = a.study_id AND e.episode_id = a.episode_id WHERE a.assignment_id = $1",
        )
        .bind(assignment_id)
        .fetch_optional(&self.pool)
        .await?
        else {
            return Ok(None);
        };
        let text: String = r.try_get(2)?;
        Ok(Some((
            r.try_get(0)?,
            r.try_get(1)?,
            homeseek_client::EpisodeSpec::from_json(text.as_bytes())?,
        )))
    }
}

/// A study's texts and flow settings.
#[derive(Clone, Debug)]
pub(crate) struct StudyTexts {
    pub task: homeseek_client::Task,
    pub per_session: i64,
    pub completion_code: String,
    pub consent: String,
    pub instructions: String,
    pub training: Option<homeseek_client::EpisodeSpec>,
}
