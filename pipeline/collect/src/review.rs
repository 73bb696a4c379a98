//! What a researcher sees and decides: submissions listed with filters,
//! approved or rejected with a reason (an invalid or unvalidated one is never
//! approved), validated ones approved in bulk, per-participant statistics,
//! and a study's dashboard.

use std::collections::BTreeMap;

use homeseek_client::Recording;
use serde::{Deserialize, Serialize};
use sqlx::Row;

use crate::error::CollectError;
use crate::store::{Store, now_ms};

/// Which submissions to list. Every field narrows; none lists all.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Filter {
    /// This one submission.
    pub recording: Option<String>,
    /// Of this study.
    pub study: Option<String>,
    /// By this participant (`mturk:A1...`).
    pub participant: Option<String>,
    /// With this validation: `pending`, `valid`, `flagged` or `invalid`.
    pub validation: Option<String>,
    /// With this review: `unreviewed`, `approved` or `rejected`.
    pub review: Option<String>,
    /// At least this many steps.
    pub min_steps: Option<i64>,
    /// At most this many steps.
    pub max_steps: Option<i64>,
    /// At most this many rows (default 100, at most 1,000).
    pub limit: Option<i64>,
    /// Skipping this many.
    pub offset: Option<i64>,
}

/// One submission as the review page lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SubmissionRow {
    /// The recording (its assignment's id).
    pub recording_id: String,
    /// Its study (none for a recording outside a study).
    pub study: Option<String>,
    /// Its participant.
    pub participant: Option<String>,
    /// The task.
    pub task: String,
    /// The episode.
    pub episode_id: String,
    /// Steps recorded.
    pub steps: i64,
    /// `pending`, `valid`, `flagged` or `invalid`.
    pub validation: String,
    /// Why flagged or invalid.
    pub reason: Option<String>,
    /// Whether the collection rule held (once validated).
    pub success: Option<bool>,
    /// Habitat's SPL (once validated).
    pub spl: Option<f64>,
    /// `unreviewed`, `approved` or `rejected`.
    pub review: String,
    /// Why rejected.
    pub review_reason: Option<String>,
    /// When the last chunk arrived (ms since the Unix epoch).
    pub submitted_ms: Option<i64>,
}

/// A researcher's decision.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "decision", content = "reason", rename_all = "snake_case")]
pub enum Decision {
    /// Kept for export.
    Approve,
    /// Not kept, with the reason.
    Reject(String),
}

/// A participant's record in a study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParticipantStats {
    /// The participant.
    pub participant: String,
    /// On the block list.
    pub blocked: bool,
    /// Why blocked.
    pub blocked_reason: Option<String>,
    /// Submissions.
    pub submitted: i64,
    /// Of them valid (flagged ones included).
    pub valid: i64,
    /// Of them flagged.
    pub flagged: i64,
    /// Of them invalid.
    pub invalid: i64,
    /// Of them approved.
    pub approved: i64,
    /// Of them rejected.
    pub rejected: i64,
    /// The median number of steps.
    pub median_steps: f64,
}

/// A study as the admin page lists it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct StudyRow {
    /// Its id.
    pub study: String,
    /// `objectnav` or `pickplace`.
    pub task: String,
    /// Demonstrations wanted per episode.
    pub quota: i64,
    /// Episodes per visit.
    pub per_session: i64,
    /// Its episodes.
    pub episodes: i64,
}

/// One episode's progress towards its quota.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Quota {
    /// The episode.
    pub episode_id: String,
    /// Demonstrations wanted.
    pub quota: i64,
    /// Submitted.
    pub submitted: i64,
    /// Reserved now.
    pub reserved: i64,
}

/// A study at a glance.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Dashboard {
    /// The study.
    pub study: String,
    /// Submissions in each of the last 24 hours, oldest first.
    pub per_hour: Vec<i64>,
    /// Submissions in all.
    pub submitted: i64,
    /// By validation state.
    pub by_validation: BTreeMap<String, i64>,
    /// By review state.
    pub by_review: BTreeMap<String, i64>,
    /// The share of validated submissions where the collection rule held.
    pub success_rate: Option<f64>,
    /// The median number of steps.
    pub median_steps: Option<f64>,
    /// Participants who arrived.
    pub participants: i64,
    /// Each episode's quota.
    pub quotas: Vec<Quota>,
}

fn median(mut v: Vec<i64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_unstable();
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2] as f64
    } else {
        (v[n / 2 - 1] + v[n / 2]) as f64 / 2.0
    })
}

const FROM: &str = "FROM submissions s JOIN recordings r ON r.recording_id = s.recording_id LEFT JOIN assignments a ON a.assignment_id = s.recording_id";

impl Store {
    /// Every study, oldest first.
    pub async fn studies(&self) -> Result<Vec<StudyRow>, CollectError> {
        let rows = sqlx::query(
            "SELECT study_id, task, quota, per_session, (SELECT COUNT(*) FROM study_episodes e WHERE e.study_id = s.study_id) FROM studies s ORDER BY created_ms, study_id",
        )
        .fetch_all(&self.pool)
        .await?;
        rows.iter()
            .map(|r| {
                Ok(StudyRow {
                    study: r.try_get(0)?,
                    task: r.try_get(1)?,
                    quota: r.try_get(2)?,
                    per_session: r.try_get(3)?,
                    episodes: r.try_get(4)?,
                })
            })
            .collect()
    }

    /// The submissions `filter` selects, newest first.
    pub async fn submissions(&self, filter: &Filter) -> Result<Vec<SubmissionRow>, CollectError> {
        let one_of = |what: &str, v: &Option<String>, allowed: &[&str]| match v {
            Some(x) if !allowed.contains(&x.as_str()) => Err(CollectError::Refused(format!(
                "{what} is one of {}",
                allowed.join(", ")
            ))),
            _ => Ok(()),
        };
        one_of(
            "validation",
            &filter.validation,
            &["pending", "valid", "flagged", "invalid"],
        )?;
        one_of(
            "review",
            &filter.review,
            &["unreviewed", "approved", "rejected"],
        )?;
        // Fixed fragments with numbered parameters: no value is ever text
        // in the statement.
        let mut sql = format!(
            "SELECT s.recording_id, a.study_id, a.participant, r.task, r.episode_id, s.steps, s.validation, s.reason, s.success, s.spl, s.review, s.review_reason, r.submitted_ms {FROM} WHERE 1 = 1"
        );
        let mut texts: Vec<&str> = Vec::new();
        let mut numbers: Vec<i64> = Vec::new();
        let mut n = 0;
        let mut next = || {
            n += 1;
            n
        };
        for (column, v) in [
            ("s.recording_id", &filter.recording),
            ("a.study_id", &filter.study),
            ("a.participant", &filter.participant),
            ("s.validation", &filter.validation),
            ("s.review", &filter.review),
        ] {
            if let Some(v) = v {
                sql += &format!(" AND {column} = ${}", next());
                texts.push(v);
            }
        }
        for (cmp, v) in [(">=", filter.min_steps), ("<=", filter.max_steps)] {
            if let Some(v) = v {
                sql += &format!(" AND s.steps {cmp} ${}", texts.len() + numbers.len() + 1);
                numbers.push(v);
            }
        }
        let limit = filter.limit.unwrap_or(100).clamp(1, 1000);
        let offset = filter.offset.unwrap_or(0).max(0);
        let k = texts.len() + numbers.len();
        sql += &format!(
            " ORDER BY r.submitted_ms DESC, s.recording_id LIMIT ${} OFFSET ${}",
            k + 1,
            k + 2
        );
        let mut q = sqlx::query(sqlx::AssertSqlSafe(sql));
        for t in texts {
            q = q.bind(t);
        }
        for v in numbers {
            q = q.bind(v);
        }
        let rows = q.bind(limit).bind(offset).fetch_all(&self.pool).await?;
        rows.iter()
            .map(|r| {
                let success: Option<i64> = r.try_get(8)?;
                Ok(SubmissionRow {
                    recording_id: r.try_get(0)?,
                    study: r.try_get(1)?,
                    participant: r.try_get(2)?,
                    task: r.try_get(3)?,
                    episode_id: r.try_get(4)?,
                    steps: r.try_get(5)?,
                    validation: r.try_get(6)?,
                    reason: r.try_get(7)?,
                    success: success.map(|s| s != 0),
                    spl: r.try_get(9)?,
                    review: r.try_get(10)?,
                    review_reason: r.try_get(11)?,
                    submitted_ms: r.try_get(12)?,
                })
            })
            .collect()
    }

    /// Approves or rejects submissions; all or none: an unknown id, or an
    /// approval of one not validated as valid (or flagged), changes nothing.
    pub async fn review(&self, ids: &[String], decision: &Decision) -> Result<(), CollectError> {
        if ids.is_empty() || ids.len() > 1000 {
            return Err(CollectError::Refused(
                "review 1 to 1000 submissions at a time".into(),
            ));
        }
        let (state, reason) = match decision {
            Decision::Approve => ("approved", None),
            Decision::Reject(why) => {
                if why.trim().is_empty() || why.chars().count() > 500 {
                    return Err(CollectError::Refused(
                        "a rejection needs a reason of 1-500 characters".into(),
                    ));
                }
                ("rejected", Some(why.as_str()))
            }
        };
        let _w = self.write.lock().await;
        let mut tx = self.write_tx().await?;
        for id in ids {
            let Some(r) = sqlx::query("SELECT validation FROM submissions WHERE recording_id = $1")
                .bind(id.as_str())
                .fetch_optional(&mut *tx)
                .await?
            else {
                return Err(CollectError::Refused(format!("no submission {id:?}")));
            };
            let v: String = r.try_get(0)?;
            if state == "approved" && !matches!(v.as_str(), "valid" | "flagged") {
                return Err(CollectError::Refused(format!(
                    "submission {id} is {v}: only a replayed, valid one can be approved"
                )));
            }
            sqlx::query(
                "UPDATE submissions SET review = $1, review_reason = $2, reviewed_ms = $3 WHERE recording_id = $4",
            )
            .bind(state)
            .bind(reason)
            .bind(now_ms())
            .bind(id.as_str())
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Approves every unreviewed submission of `study` that validated as
    /// valid (not the flagged ones: those want a look); returns how many.
    pub async fn approve_valid(&self, study: &str) -> Result<u64, CollectError> {
        let _w = self.write.lock().await;
        let done = sqlx::query(
            "UPDATE submissions SET review = 'approved', reviewed_ms = $1 WHERE validation = 'valid' AND review = 'unreviewed' AND recording_id IN (SELECT assignment_id FROM assignments WHERE study_id = $2)",
        )
        .bind(now_ms())
        .bind(study)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected())
    }

    /// Every participant of `study` with their submissions' tallies.
    pub async fn participant_stats(
        &self,
        study: &str,
    ) -> Result<Vec<ParticipantStats>, CollectError> {
        let rows = sqlx::query(
            "SELECT p.participant, p.blocked, p.reason, s.validation, s.review, s.steps
             FROM participants p
             LEFT JOIN assignments a ON a.participant = p.participant AND a.study_id = $1 AND a.state = 'submitted'
             LEFT JOIN submissions s ON s.recording_id = a.assignment_id
             WHERE p.participant IN (SELECT participant FROM sessions WHERE study_id = $1)
             ORDER BY p.participant, s.recording_id",
        )
        .bind(study)
        .fetch_all(&self.pool)
        .await?;
        let mut out: Vec<(ParticipantStats, Vec<i64>)> = Vec::new();
        for r in rows {
            let participant: String = r.try_get(0)?;
            if out.last().is_none_or(|(p, _)| p.participant != participant) {
                let blocked: i64 = r.try_get(1)?;
                out.push((
                    ParticipantStats {
                        participant,
                        blocked: blocked != 0,
                        blocked_reason: r.try_get(2)?,
                        submitted: 0,
                        valid: 0,
                        flagged: 0,
                        invalid: 0,
                        approved: 0,
                        rejected: 0,
                        median_steps: 0.0,
                    },
                    Vec::new(),
                ));
            }
            let (p, steps) = out.last_mut().expect("pushed");
            let v: Option<String> = r.try_get(3)?;
            let Some(v) = v else { continue };
            let review: String = r.try_get(4)?;
            p.submitted += 1;
            match v.as_str() {
                "valid" => p.valid += 1,
                "flagged" => {
                    p.valid += 1;
                    p.flagged += 1
                }
                "invalid" => p.invalid += 1,
                _ => {}
            }
            match review.as_str() {
                "approved" => p.approved += 1,
                "rejected" => p.rejected += 1,
                _ => {}
            }
            steps.push(r.try_get(5)?);
        }
        Ok(out
            .into_iter()
            .map(|(mut p, steps)| {
                p.median_steps = median(steps).unwrap_or(0.0);
                p
            })
            .collect())
    }

    /// `study` at a glance at `now_ms`.
    pub async fn dashboard(&self, study: &str, now_ms: i64) -> Result<Dashboard, CollectError> {
        let Some(q) = sqlx::query("SELECT quota FROM studies WHERE study_id = $1")
            .bind(study)
            .fetch_optional(&self.pool)
            .await?
        else {
            return Err(CollectError::Refused(format!("no study {study:?}")));
        };
        let quota: i64 = q.try_get(0)?;
        let rows = sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT r.submitted_ms, s.validation, s.review, s.success, s.steps {FROM} WHERE a.study_id = $1"
        )))
        .bind(study)
        .fetch_all(&self.pool)
        .await?;
        let mut d = Dashboard {
            study: study.to_string(),
            per_hour: vec![0; 24],
            submitted: rows.len() as i64,
            by_validation: BTreeMap::new(),
            by_review: BTreeMap::new(),
            success_rate: None,
            median_steps: None,
            participants: 0,
            quotas: Vec::new(),
        };
        let (mut validated, mut succeeded, mut steps) = (0i64, 0i64, Vec::new());
        const HOUR: i64 = 3_600_000;
        for r in &rows {
            let at: Option<i64> = r.try_get(0)?;
            if let Some(at) = at {
                let ago = (now_ms - at).max(0) / HOUR;
                if ago < 24 {
                    d.per_hour[23 - ago as usize] += 1;
                }
            }
            let v: String = r.try_get(1)?;
            let review: String = r.try_get(2)?;
            let success: Option<i64> = r.try_get(3)?;
            if v != "pending" {
                validated += 1;
                succeeded += i64::from(success == Some(1));
            }
            *d.by_validation.entry(v).or_default() += 1;
            *d.by_review.entry(review).or_default() += 1;
            steps.push(r.try_get(4)?);
        }
        d.success_rate = (validated > 0).then(|| succeeded as f64 / validated as f64);
        d.median_steps = median(steps);
        d.participants =
            sqlx::query("SELECT COUNT(DISTINCT participant) FROM sessions WHERE study_id = $1")
                .bind(study)
                .fetch_one(&self.pool)
                .await?
                .try_get(0)?;
        let rows = sqlx::query(
            "SELECT e.episode_id,
                    (SELECT COUNT(*) FROM assignments a WHERE a.study_id = e.study_id AND a.episode_id = e.episode_id AND a.state = 'submitted'),
                    (SELECT COUNT(*) FROM assignments a WHERE a.study_id = e.study_id AND a.episode_id = e.episode_id AND a.state = 'reserved' AND a.expires_ms > $2)
             FROM study_episodes e WHERE e.study_id = $1 ORDER BY e.position",
        )
        .bind(study)
        .bind(now_ms)
        .fetch_all(&self.pool)
        .await?;
        for r in rows {
            d.quotas.push(Quota {
                episode_id: r.try_get(0)?,
                quota,
                submitted: r.try_get(1)?,
                reserved: r.try_get(2)?,
            });
        }
        Ok(d)
    }

    /// The approved recordings of `study` with their participants, in the
    /// order they were submitted.
    pub async fn approved(&self, study: &str) -> Result<Vec<(Recording, String)>, CollectError> {
        let rows = sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT s.recording_id, s.recording, a.participant {FROM} WHERE a.study_id = $1 AND s.review = 'approved' ORDER BY r.submitted_ms, s.recording_id"
        )))
        .bind(study)
        .fetch_all(&self.pool)
        .await?;
        let mut out = Vec::with_capacity(rows.len());
        for r in rows {
            let (id, text): (String, String) = (r.try_get(0)?, r.try_get(1)?);
            out.push((self.recording(&id, &text).await?, r.try_get(2)?));
        }
        Ok(out)
    }

    /// Every reviewed submission of `study` as a line of CSV for the
    /// platform, with a header: the platform, the participant's id there,
    /// the platform's session (MTurk's assignment, Prolific's session), the
    /// recording, `approve` or `reject`, and the reason. The columns
    /// `AssignmentId`, `WorkerId`, `Approve` and `Reject` are named as
    /// MTurk's batch results name them (an `x` under `Approve`, the reason
    /// under `Reject`).
    pub async fn decisions_csv(&self, study: &str) -> Result<String, CollectError> {
        let rows = sqlx::query(
            "SELECT v.arrival, s.recording_id, s.review, s.review_reason FROM submissions s JOIN assignments a ON a.assignment_id = s.recording_id JOIN sessions v ON v.session_id = a.session_id WHERE a.study_id = $1 AND s.review <> 'unreviewed' ORDER BY s.recording_id",
        )
        .bind(study)
        .fetch_all(&self.pool)
        .await?;
        let field = |v: &str| {
            if v.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", v.replace('"', "\"\""))
            } else {
                v.to_string()
            }
        };
        let mut out = String::from("Platform,WorkerId,AssignmentId,Recording,Approve,Reject\n");
        for r in rows {
            let arrival: String = r.try_get(0)?;
            let arrival: crate::participant::Arrival = serde_json::from_str(&arrival)
                .map_err(|e| CollectError::Refused(format!("stored arrival: {e}")))?;
            let (platform, who, session) = match &arrival {
                crate::participant::Arrival::MTurk {
                    worker_id,
                    assignment_id,
                    ..
                } => (
                    "mturk",
                    worker_id.clone(),
                    assignment_id.clone().unwrap_or_default(),
                ),
                crate::participant::Arrival::Prolific {
                    participant_id,
                    session_id,
                    ..
                } => ("prolific", participant_id.clone(), session_id.clone()),
                crate::participant::Arrival::Invite { code } => {
                    ("invite", code.clone(), String::new())
                }
            };
            let recording: String = r.try_get(1)?;
            let review: String = r.try_get(2)?;
            let reason: Option<String> = r.try_get(3)?;
            let (approve, reject) = if review == "approved" {
                ("x".to_string(), String::new())
            } else {
                (String::new(), reason.unwrap_or_else(|| "rejected".into()))
            };
            out += &[
                platform.to_string(),
                who,
                session,
                recording,
                approve,
                reject,
            ]
            .iter()
            .map(|v| field(v))
            .collect::<Vec<_>>()
            .join(",");
            out.push('\n');
        }
        Ok(out)
    }

    /// The export salt of `study`.
    pub(crate) async fn study_salt(&self, study: &str) -> Result<String, CollectError> {
        sqlx::query("SELECT salt FROM studies WHERE study_id = $1")
            .bind(study)
            .fetch_optional(&self.pool)
            .await?
            .ok_or_else(|| CollectError::Refused(format!("no study {study:?}")))?
            .try_get(0)
            .map_err(Into::into)
    }
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn medians() {
        assert_eq!(median(vec![]), None);
        assert_eq!(median(vec![5]), Some(5.0));
        assert_eq!(median(vec![9, 1, 4]), Some(4.0));
        assert_eq!(median(vec![4, 1, 9, 2]), Some(3.0));
    }
}
