//! The participant's API: arrive from a platform's link, consent, read the
//! instructions, play the training episode (not kept), play the study's
//! episodes (uploaded chunk by chunk, each chunk checked to be for the one
//! episode this session holds), answer the feedback form, get the
//! completion code. `GET /api/flow` always says where the visit is and what
//! to show, so a reload or a new tab carries on.

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::Router;
use axum::body::Bytes;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use axum::routing::{get, post};
use homeseek_client::{Chunk, EpisodeSpec};
use serde::Deserialize;
use serde_json::{Value, json};

use super::{ApiError, Collector, parse};
use crate::participant::{Arrival, Claims};
use crate::sessions::{Feedback, Stage, Visit};
use crate::store::{Stored, now_ms};
use crate::study::{DEFAULT_CONSENT, NoAssignment, default_instructions};

pub(super) fn routes() -> Router<Arc<Collector>> {
    Router::new()
        .route("/api/arrive", post(arrive))
        .route("/api/flow", get(flow))
        .route("/api/consent", post(consent))
        .route("/api/instructions", post(instructions))
        .route("/api/training", post(training))
        .route("/api/chunks", post(chunk))
        .route("/api/feedback", post(feedback))
}

type Answer = Result<axum::Json<Value>, ApiError>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ArriveBody {
    study: String,
    query: BTreeMap<String, String>,
}

async fn arrive(State(c): State<Arc<Collector>>, body: Bytes) -> Answer {
    let b: ArriveBody = parse("arrival", &body)?;
    if b.query.len() > 32 || b.query.iter().any(|(k, v)| k.len() > 64 || v.len() > 256) {
        return Err(ApiError::bad(
            "the link's parameters are too many or too long",
        ));
    }
    let params: Vec<(&str, &str)> = b
        .query
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    let arrival = Arrival::from_query(&params)?;
    let texts = c
        .store
        .study_texts(&b.study)
        .await?
        .ok_or_else(|| ApiError::new(StatusCode::NOT_FOUND, "no such study"))?;
    if arrival.is_preview() {
        // MTurk shows the task before it is accepted: describe it, start nothing.
        return Ok(axum::Json(json!({
            "preview": true,
            "task": texts.task.name(),
            "instructions": instructions_of(&texts),
        })));
    }
    let now = now_ms();
    let visit = c.store.arrive(&b.study, &arrival, now).await?;
    let token = c.signer.sign(&Claims {
        participant: visit.participant.clone(),
        session: visit.session_id.clone(),
        nonce: visit.nonce,
        expires_ms: now + c.config.token_ms,
    });
    let mut answer = flow_of(&c, visit).await?;
    answer["token"] = json!(token);
    Ok(axum::Json(answer))
}

fn instructions_of(t: &crate::sessions::StudyTexts) -> String {
    if t.instructions.is_empty() {
        default_instructions(t.task).to_string()
    } else {
        t.instructions.clone()
    }
}

async fn flow(State(c): State<Arc<Collector>>, headers: HeaderMap) -> Answer {
    let (_, visit) = c.visit_of(&headers).await?;
    Ok(axum::Json(flow_of(&c, visit).await?))
}

/// Where `visit` is and what the page shows there, moving on past steps
/// that have nothing to show (no training episode, the visit's episodes
/// all done, no episode left after at least one).
async fn flow_of(c: &Collector, mut visit: Visit) -> Result<Value, ApiError> {
    let texts = c
        .store
        .study_texts(&visit.study_id)
        .await?
        .ok_or_else(|| ApiError::new(StatusCode::NOT_FOUND, "no such study"))?;
    loop {
        let mut v = json!({
            "study": visit.study_id,
            "stage": visit.stage.name(),
            "task": texts.task.name(),
            "per_session": texts.per_session,
            "done": visit.done,
        });
        let next = match visit.stage {
            Stage::Consent => {
                v["consent"] = json!(if texts.consent.is_empty() {
                    DEFAULT_CONSENT
                } else {
                    texts.consent.as_str()
                });
                None
            }
            Stage::Instructions => {
                v["instructions"] = json!(instructions_of(&texts));
                None
            }
            Stage::Training => match &texts.training {
                Some(t) => {
                    v["episode"] = episode_json(c, "training", t, None, Vec::new())?;
                    None
                }
                None => Some((Stage::Training, Stage::Task)),
            },
            Stage::Task if visit.done >= texts.per_session => Some((Stage::Task, Stage::Feedback)),
            Stage::Task => match c.store.assign_visit(&visit, now_ms()).await? {
                Ok(a) => {
                    let held = c.store.chunks(&a.assignment_id).await?;
                    v["episode"] = episode_json(c, "task", &a.episode, Some(&a), held)?;
                    None
                }
                Err(_) if visit.done > 0 => Some((Stage::Task, Stage::Feedback)),
                Err(why) => {
                    v["stage"] = json!("unavailable");
                    v["message"] = json!(match why {
                        NoAssignment::Blocked(_) => "You cannot take part in this study.",
                        NoAssignment::DailyLimit =>
                            "You have played as many episodes today as this study allows; please come back tomorrow.",
                        NoAssignment::TotalLimit =>
                            "You have played as many episodes as this study allows one person. Thank you!",
                        NoAssignment::NoneLeft =>
                            "There is no episode left for you in this study right now. Please return the task.",
                    });
                    None
                }
            },
            Stage::Feedback => None,
            Stage::Done => {
                let code = visit.completion_code.clone().unwrap_or_default();
                v["completion"] =
                    serde_json::to_value(visit.arrival.completion(&code)).expect("serialises");
                None
            }
            Stage::Declined => {
                v["message"] = json!(
                    "You did not consent, so nothing was recorded. You may close this page (and return the task)."
                );
                None
            }
        };
        let Some((from, to)) = next else {
            return Ok(v);
        };
        c.store.advance(&visit.session_id, from, to).await?;
        visit = c
            .store
            .visit(&visit.session_id)
            .await?
            .ok_or_else(|| ApiError::new(StatusCode::UNAUTHORIZED, "unknown session"))?;
    }
}

/// An episode as the page plays it: the spec, where its scene's files are,
/// the id to record under and the chunks the server already holds.
fn episode_json(
    c: &Collector,
    kind: &str,
    spec: &EpisodeSpec,
    assignment: Option<&crate::study::Assignment>,
    held: Vec<Chunk>,
) -> Result<Value, ApiError> {
    let scene = c.scenes.assets_for(spec.scene_id()).ok_or_else(|| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!(
                "the study's scene {} is not served here (start the server with the folder that holds it)",
                spec.scene_id()
            ),
        )
    })?;
    let name = &scene.name;
    Ok(json!({
        "kind": kind,
        "recording_id": assignment.map(|a| a.assignment_id.clone()),
        "expires_ms": assignment.map(|a| a.expires_ms),
        "spec": spec,
        "scene": {
            "name": name,
            "glb": format!("data/scenes/{name}/scene.glb"),
            "semantic": format!("data/scenes/{name}/scene.semantic.json"),
            "navmesh": format!("data/scenes/{name}/scene.hsnav"),
        },
        "chunks": held,
    }))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConsentBody {
    agree: bool,
}

async fn consent(State(c): State<Arc<Collector>>, headers: HeaderMap, body: Bytes) -> Answer {
    let (_, visit) = c.visit_of(&headers).await?;
    let b: ConsentBody = parse("consent", &body)?;
    let to = if b.agree {
        Stage::Instructions
    } else {
        Stage::Declined
    };
    step(&c, visit, Stage::Consent, to).await
}

// The POSTs without fields still read their (empty) bodies: an answer
// sent over an unread body is a reset connection for the client.
async fn instructions(State(c): State<Arc<Collector>>, headers: HeaderMap, _: Bytes) -> Answer {
    let (_, visit) = c.visit_of(&headers).await?;
    step(&c, visit, Stage::Instructions, Stage::Training).await
}

async fn training(State(c): State<Arc<Collector>>, headers: HeaderMap, _: Bytes) -> Answer {
    let (_, visit) = c.visit_of(&headers).await?;
    step(&c, visit, Stage::Training, Stage::Task).await
}

/// Moves `visit` from `from` to `to` and answers the flow; a repeat (a
/// double click, a second tab) that finds it already past `from` answers
/// the flow as it is.
async fn step(c: &Collector, visit: Visit, from: Stage, to: Stage) -> Answer {
    if visit.stage != from && visit.stage != to {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            format!(
                "this visit is at {}, not {}",
                visit.stage.name(),
                from.name()
            ),
        ));
    }
    c.store.advance(&visit.session_id, from, to).await?;
    let visit = c
        .store
        .visit(&visit.session_id)
        .await?
        .ok_or_else(|| ApiError::new(StatusCode::UNAUTHORIZED, "unknown session"))?;
    Ok(axum::Json(flow_of(c, visit).await?))
}

async fn chunk(State(c): State<Arc<Collector>>, headers: HeaderMap, body: Bytes) -> Answer {
    let (_, visit) = c.visit_of(&headers).await?;
    let chunk = Chunk::from_json(&body).map_err(|e| ApiError::bad(e.to_string()))?;
    let id = chunk.header.recording_id.clone();
    let not_yours = || {
        ApiError::new(
            StatusCode::FORBIDDEN,
            format!("recording {id} is not an episode this session holds"),
        )
    };
    let (owner, session, episode) = c.store.assignment_owner(&id).await?.ok_or_else(not_yours)?;
    if owner != visit.participant || session.as_deref() != Some(visit.session_id.as_str()) {
        return Err(not_yours());
    }
    let stored = c.store.put_chunk(&episode, &chunk).await?;
    if stored == Stored::Submitted {
        c.submitted();
    }
    Ok(axum::Json(json!({
        "ok": true,
        "recording_id": id,
        "seq": chunk.seq,
        "duplicate": stored == Stored::Duplicate,
        "submitted": stored == Stored::Submitted,
    })))
}

async fn feedback(State(c): State<Arc<Collector>>, headers: HeaderMap, body: Bytes) -> Answer {
    let (_, visit) = c.visit_of(&headers).await?;
    let answers: Feedback = parse("feedback", &body)?;
    answers.check()?;
    // The page may answer straight after its last upload: settle the flow
    // (a visit with all its episodes done is at the feedback) first.
    let visit = if visit.stage == Stage::Task {
        flow_of(&c, visit.clone()).await?;
        c.store
            .visit(&visit.session_id)
            .await?
            .ok_or_else(|| ApiError::new(StatusCode::UNAUTHORIZED, "unknown session"))?
    } else {
        visit
    };
    if visit.stage == Stage::Feedback {
        let texts = c
            .store
            .study_texts(&visit.study_id)
            .await?
            .ok_or_else(|| ApiError::new(StatusCode::NOT_FOUND, "no such study"))?;
        let code = if texts.completion_code.is_empty() {
            c.signer.code(&visit.session_id)
        } else {
            texts.completion_code
        };
        c.store
            .finish(&visit.session_id, &answers, &code, now_ms())
            .await?;
    } else if visit.stage != Stage::Done {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            format!("this visit is at {}, not feedback", visit.stage.name()),
        ));
    }
    let visit = c
        .store
        .visit(&visit.session_id)
        .await?
        .ok_or_else(|| ApiError::new(StatusCode::UNAUTHORIZED, "unknown session"))?;
    Ok(axum::Json(flow_of(&c, visit).await?))
}
