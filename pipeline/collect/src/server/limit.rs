//! What every request passes first: no compressed bodies, then rate
//! limiting: a token bucket per client, where a client is its session
//! token when it sends one (a crowd behind one address, a lab's NAT, each
//! get their own bucket) and its address otherwise. The table is bounded:
//! idle buckets are dropped when it fills.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use axum::extract::{ConnectInfo, Request, State};
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::{ApiError, Collector};

/// Requests a client may make: `per_second` on average, `burst` at once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLimit {
    /// Sustained requests per second.
    pub per_second: f64,
    /// Requests at once.
    pub burst: f64,
}

impl Default for RateLimit {
    fn default() -> Self {
        RateLimit {
            per_second: 20.0,
            burst: 60.0,
        }
    }
}

const MAX_CLIENTS: usize = 50_000;

pub(crate) struct Limiter {
    rate: RateLimit,
    buckets: Mutex<HashMap<String, (f64, Instant)>>,
}

impl Limiter {
    pub(crate) fn new(rate: RateLimit) -> Limiter {
        Limiter {
            rate,
            buckets: Mutex::new(HashMap::new()),
        }
    }

    /// Takes one request from `key`'s bucket; false when it is empty.
    pub(crate) fn take(&self, key: &str, now: Instant) -> bool {
        let mut b = self.buckets.lock().unwrap_or_else(|p| p.into_inner());
        if b.len() >= MAX_CLIENTS && !b.contains_key(key) {
            let rate = self.rate;
            // Full buckets are idle clients: forget them.
            b.retain(|_, (tokens, at)| {
                *tokens + now.duration_since(*at).as_secs_f64() * rate.per_second < rate.burst
            });
            if b.len() >= MAX_CLIENTS {
                return false;
            }
        }
        let (tokens, at) = b.entry(key.to_string()).or_insert((self.rate.burst, now));
        *tokens = (*tokens + now.duration_since(*at).as_secs_f64() * self.rate.per_second)
            .min(self.rate.burst);
        *at = now;
        if *tokens >= 1.0 {
            *tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

pub(crate) async fn middleware(
    State(c): State<Arc<Collector>>,
    req: Request,
    next: Next,
) -> Response {
    let key = match req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
    {
        // A token is long; its tail (the MAC) tells clients apart.
        Some(t) => format!("t:{}", &t[t.len().saturating_sub(43)..]),
        None => match req.extensions().get::<ConnectInfo<SocketAddr>>() {
            Some(ConnectInfo(a)) => format!("a:{}", a.ip()),
            None => "a:local".to_string(),
        },
    };
    // Uploads are plain JSON: a compressed body could inflate to anything,
    // so none is taken (the size limit holds the bytes as sent).
    if req
        .headers()
        .get(header::CONTENT_ENCODING)
        .is_some_and(|v| v.as_bytes() != b"identity")
    {
        return ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "compressed request bodies are not accepted: send plain JSON",
        )
        .into_response();
    }
    if !c.limiter.take(&key, Instant::now()) {
        let mut r = ApiError::new(
            StatusCode::TOO_MANY_REQUESTS,
            "too many requests: slow down",
        )
        .into_response();
        r.headers_mut()
            .insert(header::RETRY_AFTER, header::HeaderValue::from_static("1"));
        return r;
    }
    next.run(req).await
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_bucket_refills_at_its_rate_and_clients_are_apart() {
        let l = Limiter::new(RateLimit {
            per_second: 10.0,
            burst: 3.0,
        });
        let t0 = Instant::now();
        assert!((0..3).all(|_| l.take("a", t0)));
        assert!(!l.take("a", t0));
        assert!(l.take("b", t0), "another client has its own bucket");
        assert!(l.take("a", t0 + Duration::from_millis(100)));
        assert!(!l.take("a", t0 + Duration::from_millis(100)));
        // A long pause refills to the burst, not beyond.
        let t1 = t0 + Duration::from_secs(60);
        assert!((0..3).all(|_| l.take("a", t1)));
        assert!(!l.take("a", t1));
    }
}
