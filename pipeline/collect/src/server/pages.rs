//! What a browser fetches: the study page (the client's page with the
//! flow's sections), the review and admin pages, the client's script, style
//! and wasm (gzipped once at start), and the scenes' files by name (a name
//! the server holds, never a path).

use std::sync::Arc;

use axum::Router;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use homeseek_client::web;

use super::{ApiError, Collector};

/// The flow's sections of the study page.
const STUDY_SECTIONS: &str = include_str!("../../web/study.html");
/// The study page's script.
const STUDY_JS: &str = include_str!("../../web/study.js");
/// The review panel beside a replay.
const REVIEW_SECTIONS: &str = include_str!("../../web/review.html");
/// The review page's script.
const REVIEW_JS: &str = include_str!("../../web/review.js");
/// The admin page (the list and the dashboard).
const ADMIN_HTML: &str = include_str!("../../web/admin.html");
/// Its script.
const ADMIN_JS: &str = include_str!("../../web/admin.js");

pub(super) fn routes() -> Router<Arc<Collector>> {
    Router::new()
        .route("/", get(home))
        .route("/study/{study}", get(study))
        .route("/review/{id}", get(review))
        .route("/admin", get(|| async { Html(ADMIN_HTML) }))
        .route("/client.js", get(|| async { js(web::CLIENT_JS) }))
        .route("/study.js", get(|| async { js(STUDY_JS) }))
        .route("/review.js", get(|| async { js(REVIEW_JS) }))
        .route("/admin.js", get(|| async { js(ADMIN_JS) }))
        .route(
            "/style.css",
            get(|| async {
                (
                    [(header::CONTENT_TYPE, "text/css; charset=utf-8")],
                    web::STYLE_CSS,
                )
            }),
        )
        .route(&format!("/{}", web::WASM_NAME), get(wasm))
        .route("/data/scenes/{name}/{file}", get(scene_file))
}

fn js(text: &'static str) -> Response {
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        text,
    )
        .into_response()
}

async fn home() -> Html<&'static str> {
    Html(
        "<!doctype html><meta charset=utf-8><title>homeseek collect</title>\
         <p>homeseek collect. A study's participants arrive at <code>/study/&lt;study&gt;</code> from MTurk, \
         Prolific or an invite link; researchers review at <a href=\"/admin\">/admin</a>.</p>",
    )
}

async fn study(Path(_study): Path<String>) -> Html<String> {
    // The page reads the study id from its address; below the root, its
    // relative fetches need the root as base.
    Html(web::page(
        "study",
        "<base href=\"/\">",
        STUDY_SECTIONS,
        &["study.js"],
    ))
}

async fn review(Path(_id): Path<String>) -> Html<String> {
    Html(web::page(
        "review",
        "<base href=\"/\">",
        REVIEW_SECTIONS,
        &["review.js"],
    ))
}

async fn wasm(State(c): State<Arc<Collector>>, headers: HeaderMap) -> Response {
    let gzip = headers
        .get(header::ACCEPT_ENCODING)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.contains("gzip"));
    let mut r = if gzip {
        c.wasm_gz.clone().into_response()
    } else {
        c.config.wasm.clone().into_response()
    };
    let h = r.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/wasm"),
    );
    h.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
    if gzip {
        h.insert(header::CONTENT_ENCODING, HeaderValue::from_static("gzip"));
    }
    r
}

async fn scene_file(
    State(c): State<Arc<Collector>>,
    Path((name, file)): Path<(String, String)>,
) -> Result<Response, ApiError> {
    let assets = c
        .scenes
        .assets(&name)
        .ok_or_else(|| ApiError::new(StatusCode::NOT_FOUND, "no such scene"))?;
    let (kind, bytes) = match file.as_str() {
        "scene.glb" => ("model/gltf-binary", assets.glb.clone()),
        "scene.semantic.json" => ("application/json", assets.semantic.clone()),
        "scene.hsnav" => ("application/octet-stream", assets.navmesh.clone()),
        _ => return Err(ApiError::new(StatusCode::NOT_FOUND, "no such file")),
    };
    Ok((
        [
            (header::CONTENT_TYPE, kind),
            (header::CACHE_CONTROL, "private, max-age=3600"),
        ],
        bytes,
    )
        .into_response())
}
