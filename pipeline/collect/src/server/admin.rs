//! The researcher's API, behind the admin token: studies and their
//! dashboards, submissions with filters, a submission's recording for the
//! replay page, approve and reject (one, several, or every valid one),
//! participants' statistics and the block list.

use std::sync::Arc;

use axum::Router;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::routing::{get, post};
use serde::Deserialize;
use serde_json::{Value, json};

use super::{ApiError, Collector, parse};
use crate::participant::check_id;
use crate::review::{Decision, Filter};
use crate::store::now_ms;

pub(super) fn routes() -> Router<Arc<Collector>> {
    Router::new()
        .route("/api/admin/studies", get(studies))
        .route("/api/admin/dashboard/{study}", get(dashboard))
        .route("/api/admin/submissions", get(submissions))
        .route("/api/admin/recordings/{id}", get(recording))
        .route("/api/admin/review", post(review))
        .route("/api/admin/approve-valid/{study}", post(approve_valid))
        .route("/api/admin/participants/{study}", get(participants))
        .route("/api/admin/block", post(block))
}

type Answer = Result<axum::Json<Value>, ApiError>;

async fn studies(State(c): State<Arc<Collector>>, headers: HeaderMap) -> Answer {
    c.check_admin(&headers)?;
    Ok(axum::Json(json!({ "studies": c.store.studies().await? })))
}

async fn dashboard(
    State(c): State<Arc<Collector>>,
    headers: HeaderMap,
    Path(study): Path<String>,
) -> Answer {
    c.check_admin(&headers)?;
    let d = c.store.dashboard(&study, now_ms()).await?;
    Ok(axum::Json(serde_json::to_value(d).expect("serialises")))
}

async fn submissions(
    State(c): State<Arc<Collector>>,
    headers: HeaderMap,
    Query(filter): Query<Filter>,
) -> Answer {
    c.check_admin(&headers)?;
    let rows = c.store.submissions(&filter).await?;
    Ok(axum::Json(json!({ "submissions": rows })))
}

/// A submission's recording and where its scene's files are, for the
/// review page's replay.
async fn recording(
    State(c): State<Arc<Collector>>,
    headers: HeaderMap,
    Path(id): Path<String>,
) -> Answer {
    c.check_admin(&headers)?;
    let (rec, validation) = c
        .store
        .submission(&id)
        .await?
        .ok_or_else(|| ApiError::new(StatusCode::NOT_FOUND, format!("no submission {id:?}")))?;
    let scene = c
        .scenes
        .assets_for(&rec.header.scene_id)
        .map(|s| s.name.clone());
    let scene = scene.map(|name| {
        json!({
            "name": name,
            "glb": format!("data/scenes/{name}/scene.glb"),
            "semantic": format!("data/scenes/{name}/scene.semantic.json"),
            "navmesh": format!("data/scenes/{name}/scene.hsnav"),
        })
    });
    let row = c
        .store
        .submissions(&Filter {
            recording: Some(id.clone()),
            ..Filter::default()
        })
        .await?
        .into_iter()
        .find(|r| r.recording_id == id);
    Ok(axum::Json(json!({
        "recording": serde_json::from_str::<Value>(&rec.to_json()).expect("a recording is JSON"),
        "validation": format!("{validation:?}"),
        "row": row,
        "scene": scene,
        "tick_ms": homeseek_client::tick_ms(rec.header.task.kind()),
    })))
}

#[derive(Deserialize)]
struct ReviewBody {
    ids: Vec<String>,
    #[serde(flatten)]
    decision: Decision,
}

async fn review(State(c): State<Arc<Collector>>, headers: HeaderMap, body: Bytes) -> Answer {
    c.check_admin(&headers)?;
    let b: ReviewBody = parse("review", &body)?;
    c.store.review(&b.ids, &b.decision).await?;
    Ok(axum::Json(json!({ "ok": true, "reviewed": b.ids.len() })))
}

async fn approve_valid(
    State(c): State<Arc<Collector>>,
    headers: HeaderMap,
    Path(study): Path<String>,
    _: Bytes,
) -> Answer {
    c.check_admin(&headers)?;
    let n = c.store.approve_valid(&study).await?;
    Ok(axum::Json(json!({ "ok": true, "approved": n })))
}

async fn participants(
    State(c): State<Arc<Collector>>,
    headers: HeaderMap,
    Path(study): Path<String>,
) -> Answer {
    c.check_admin(&headers)?;
    let p = c.store.participant_stats(&study).await?;
    Ok(axum::Json(json!({ "participants": p })))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BlockBody {
    participant: String,
    /// The reason; `null` takes them off the list.
    reason: Option<String>,
}

async fn block(State(c): State<Arc<Collector>>, headers: HeaderMap, body: Bytes) -> Answer {
    c.check_admin(&headers)?;
    let b: BlockBody = parse("block", &body)?;
    let (platform, id) = b
        .participant
        .split_once(':')
        .ok_or_else(|| ApiError::bad("a participant is platform:id, as listed"))?;
    if !matches!(platform, "mturk" | "prolific" | "invite") {
        return Err(ApiError::bad(
            "a participant's platform is mturk, prolific or invite",
        ));
    }
    check_id("participant id", id)?;
    if let Some(r) = &b.reason
        && (r.trim().is_empty() || r.chars().count() > 500)
    {
        return Err(ApiError::bad("a block needs a reason of 1-500 characters"));
    }
    c.store
        .set_blocked(&b.participant, b.reason.as_deref(), now_ms())
        .await?;
    Ok(axum::Json(
        json!({ "ok": true, "blocked": b.reason.is_some() }),
    ))
}
