//! The collection server over HTTP (axum on tokio): the participant's
//! pages and API (arrival, consent, instructions, training, episodes
//! uploaded chunk by chunk, feedback, completion), the researcher's review
//! page and API behind the admin token, the scenes' files and the client's
//! wasm, and the validation workers that replay each submission.
//!
//! Every request is size-limited (a chunk's 4 MiB at most), timed out and
//! rate-limited per client; every participant write carries a session
//! token signed by the server and is checked against the one episode that
//! session holds.

mod admin;
mod flow;
mod limit;
mod pages;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use tokio::sync::Notify;
use tower_http::compression::CompressionLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::timeout::TimeoutLayer;

use crate::error::CollectError;
use crate::participant::{Claims, Signer};
use crate::sessions::Visit;
use crate::store::{Store, now_ms};
use crate::study::random_hex;
use crate::worker::{Scenes, validate_pending};

pub use limit::RateLimit;

/// How the server runs.
#[derive(Clone, Debug)]
pub struct ServerConfig {
    /// The researcher's token for the review page and its API; `None`
    /// keeps the one the database holds (made on first start).
    pub admin_token: Option<String>,
    /// The client's wasm (`homeseek_client.wasm`).
    pub wasm: Vec<u8>,
    /// Validation workers (blocking threads replaying submissions).
    pub workers: usize,
    /// How long a participant's token lasts (ms).
    pub token_ms: i64,
    /// Requests per client.
    pub rate: RateLimit,
    /// How long one request may take.
    pub timeout: Duration,
}

impl ServerConfig {
    /// Defaults around `wasm`: two workers, six-hour tokens, 20 requests a
    /// second (bursts of 60) per client, 30 s per request.
    pub fn new(wasm: Vec<u8>) -> ServerConfig {
        ServerConfig {
            admin_token: None,
            wasm,
            workers: 2,
            token_ms: 6 * 3600 * 1000,
            rate: RateLimit::default(),
            timeout: Duration::from_secs(30),
        }
    }
}

/// A running collection: the store, the scenes it serves and replays on,
/// the token signer and the workers' wake-up call.
pub struct Collector {
    pub(crate) store: Store,
    pub(crate) scenes: Scenes,
    pub(crate) signer: Signer,
    pub(crate) admin_token: String,
    pub(crate) config: ServerConfig,
    pub(crate) wasm_gz: Vec<u8>,
    pub(crate) limiter: limit::Limiter,
    wake: Notify,
}

impl Collector {
    /// A collection over `store` serving `scenes`: the token secret is the
    /// database's (made on first start, so tokens outlive a restart), and
    /// so is the admin token unless `config` names one.
    pub async fn new(
        store: Store,
        scenes: Scenes,
        config: ServerConfig,
    ) -> Result<Arc<Collector>, CollectError> {
        let secret = store.setting_or("token_secret", || random_hex(32)).await?;
        let admin_token = match &config.admin_token {
            Some(t) => {
                if t.len() < 16 {
                    return Err(CollectError::Refused(
                        "the admin token needs at least 16 characters".into(),
                    ));
                }
                t.clone()
            }
            None => store.setting_or("admin_token", || random_hex(16)).await?,
        };
        let wasm_gz = gzip(&config.wasm);
        Ok(Arc::new(Collector {
            signer: Signer::new(secret.as_bytes())?,
            limiter: limit::Limiter::new(config.rate),
            store,
            scenes,
            admin_token,
            wasm_gz,
            config,
            wake: Notify::new(),
        }))
    }

    /// The store.
    pub fn store(&self) -> &Store {
        &self.store
    }

    /// The admin token (the review page asks for it).
    pub fn admin_token(&self) -> &str {
        &self.admin_token
    }

    /// The routes, with the size limit, timeout, compression and rate
    /// limit around them.
    pub fn router(self: &Arc<Self>) -> Router {
        Router::new()
            .merge(pages::routes())
            .merge(flow::routes())
            .merge(admin::routes())
            .layer(axum::middleware::from_fn_with_state(
                self.clone(),
                limit::middleware,
            ))
            .layer(RequestBodyLimitLayer::new(
                homeseek_client::MAX_CHUNK_BYTES + 64 * 1024,
            ))
            .layer(CompressionLayer::new())
            .layer(TimeoutLayer::with_status_code(
                StatusCode::REQUEST_TIMEOUT,
                self.config.timeout,
            ))
            .with_state(self.clone())
    }

    /// Validates what is pending until `shutdown` resolves: woken by each
    /// submission, and every few seconds regardless (a submission committed
    /// by another server process, or before a crash).
    pub async fn validation_loop(self: Arc<Self>, shutdown: impl Future<Output = ()>) {
        tokio::pin!(shutdown);
        loop {
            let idle =
                match validate_pending(&self.store, &self.scenes, 32, self.config.workers).await {
                    Ok(reports) => reports.is_empty(),
                    Err(e) => {
                        eprintln!("homeseek collect: validation: {e}");
                        true
                    }
                };
            if idle {
                tokio::select! {
                    _ = self.wake.notified() => {}
                    _ = tokio::time::sleep(Duration::from_secs(5)) => {}
                    _ = &mut shutdown => return,
                }
            }
        }
    }

    /// Serves on `listener` until `shutdown` resolves, with the validation
    /// workers running beside; requests in flight finish first.
    pub async fn serve(
        self: Arc<Self>,
        listener: tokio::net::TcpListener,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        let (tx, rx) = tokio::sync::watch::channel(false);
        let workers = tokio::spawn(self.clone().validation_loop({
            let mut rx = rx.clone();
            async move {
                let _ = rx.wait_for(|stop| *stop).await;
            }
        }));
        let app = self
            .router()
            .into_make_service_with_connect_info::<SocketAddr>();
        let result = axum::serve(listener, app)
            .with_graceful_shutdown(async move {
                shutdown.await;
                let _ = tx.send(true);
            })
            .await;
        drop(rx);
        let _ = workers.await;
        result
    }

    pub(crate) fn submitted(&self) {
        self.wake.notify_one();
    }

    /// The visit a request's `Authorization: Bearer` token names, if it is
    /// this server's, unexpired, and the session's newest.
    pub(crate) async fn visit_of(&self, headers: &HeaderMap) -> Result<(Claims, Visit), ApiError> {
        let token = bearer(headers).ok_or_else(|| {
            ApiError::new(
                StatusCode::UNAUTHORIZED,
                "no session token: reload the page",
            )
        })?;
        let claims = self
            .signer
            .verify(token, now_ms())
            .map_err(|e| ApiError::new(StatusCode::UNAUTHORIZED, e.to_string()))?;
        let visit = self
            .store
            .visit(&claims.session)
            .await?
            .ok_or_else(|| ApiError::new(StatusCode::UNAUTHORIZED, "unknown session"))?;
        if visit.participant != claims.participant {
            return Err(ApiError::new(
                StatusCode::UNAUTHORIZED,
                "the token is for another participant",
            ));
        }
        if visit.nonce != claims.nonce {
            return Err(ApiError::new(
                StatusCode::UNAUTHORIZED,
                "this study was opened again in another tab or window; continue there",
            ));
        }
        Ok((claims, visit))
    }

    /// Refuses a request without the admin token (compared in constant time).
    pub(crate) fn check_admin(&self, headers: &HeaderMap) -> Result<(), ApiError> {
        let given = bearer(headers).unwrap_or_default().as_bytes();
        let want = self.admin_token.as_bytes();
        let mut diff = given.len() ^ want.len();
        for (i, w) in want.iter().enumerate() {
            diff |= usize::from(given.get(i).copied().unwrap_or(0) ^ w);
        }
        if diff != 0 {
            return Err(ApiError::new(
                StatusCode::UNAUTHORIZED,
                "the admin token is missing or wrong",
            ));
        }
        Ok(())
    }
}

fn bearer(headers: &HeaderMap) -> Option<&str> {
    headers
        .get(header::AUTHORIZATION)?
        .to_str()
        .ok()?
        .strip_prefix("Bearer ")
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(bytes).expect("writing to memory");
    e.finish().expect("writing to memory")
}

/// An error answer: a status and a message, as `{"error": "..."}`.
#[derive(Debug)]
pub(crate) struct ApiError {
    status: StatusCode,
    message: String,
}

impl ApiError {
    pub(crate) fn new(status: StatusCode, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            message: message.into(),
        }
    }

    pub(crate) fn bad(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::BAD_REQUEST, message)
    }
}

impl From<CollectError> for ApiError {
    fn from(e: CollectError) -> ApiError {
        let status = match &e {
            CollectError::Refused(_) => StatusCode::UNPROCESSABLE_ENTITY,
            CollectError::Conflict { .. } => StatusCode::CONFLICT,
            CollectError::Client(_) => StatusCode::UNPROCESSABLE_ENTITY,
            CollectError::NewerSchema { .. } => StatusCode::INTERNAL_SERVER_ERROR,
            // The database is down or busy: the client keeps its chunks
            // and retries.
            CollectError::Database(_) => StatusCode::SERVICE_UNAVAILABLE,
        };
        if status.is_server_error() {
            eprintln!("homeseek collect: {e}");
        }
        ApiError::new(status, e.to_string())
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (
            self.status,
            axum::Json(serde_json::json!({ "error": self.message })),
        )
            .into_response()
    }
}

/// Parses a JSON body into `T`, refusing it with the parser's reason.
pub(crate) fn parse<T: serde::de::DeserializeOwned>(
    what: &str,
    body: &[u8],
) -> Result<T, ApiError> {
    serde_json::from_slice(body).map_err(|e| ApiError::bad(format!("{what}: {e}")))
}
