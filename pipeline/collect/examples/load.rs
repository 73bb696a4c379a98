//! The collection server under a crowd, over loopback, on SQLite and, when
//! `HOMESEEK_TEST_POSTGRES` names a server, PostgreSQL: N participants each
//! go through whole visits (arrival, consent, instructions, practice, their
//! episodes uploaded chunk by chunk, feedback). Prints each endpoint's
//! latency percentiles, checks that every chunk was stored exactly once, and
//! how long validation by replay took to catch up.
//!
//! `cargo run --release -p homeseek-collect --example load -- [participants]
//! [ms between two chunks] [seconds over which the crowd arrives] [turns on
//! the spot before each path] [episodes each]`. The default is the issue's
//! target: 200 participants playing at once (arriving over the first 10 s),
//! each uploading a chunk a second for about a minute (4 episodes of about
//! 450 steps). `200 1000 1` crowds the arrivals into one second; `200 4000
//! 20 36 1` is a crowd as people make one (arrivals over 20 s, a chunk every
//! 4 s); `200 0 0 36 1` is everyone at once with no pause.

#[path = "../tests/common/mod.rs"]
mod common;

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use homeseek_client::EpisodeSpec;
use homeseek_collect::{Filter, RateLimit, Store, StudySpec};

fn pct(v: &mut [Duration], p: f64) -> f64 {
    v.sort_unstable();
    let i = ((v.len() as f64 - 1.0) * p).round() as usize;
    v[i].as_secs_f64() * 1000.0
}

#[tokio::main(flavor = "multi_thread")]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let pace = Duration::from_millis(args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1000));
    let ramp = Duration::from_secs_f64(args.get(3).and_then(|a| a.parse().ok()).unwrap_or(10.0));
    let looks: usize = args.get(4).and_then(|a| a.parse().ok()).unwrap_or(360);
    let each: i64 = args.get(5).and_then(|a| a.parse().ok()).unwrap_or(4);
    let h = Arc::new(common::home());
    let eps = common::objectnav_episodes(&h, 51);
    let plays = Arc::new(common::crowd::plays(&h, &eps, looks));
    let dbs = common::databases("load").await;
    for url in &dbs.urls {
        let backend = if url.starts_with("sqlite") {
            "SQLite"
        } else {
            "PostgreSQL"
        };
        let store = Store::open(url).await.unwrap();
        let specs: Vec<EpisodeSpec> = eps[1..].iter().map(|e| e.0.clone()).collect();
        store
            .create_study(
                &StudySpec {
                    quota: (n as i64 * each + specs.len() as i64 - 1) / specs.len() as i64,
                    per_session: each,
                    training: Some(eps[0].0.clone()),
                    ..StudySpec::new("load")
                },
                &specs,
            )
            .await
            .unwrap();
        // Every simulated participant shares the loopback address: the
        // per-address limit would throttle the arrivals of the whole crowd.
        let srv = common::Server::start(
            store,
            &h,
            RateLimit {
                per_second: 1e6,
                burst: 1e6,
            },
        )
        .await;
        let (addr, c) = (srv.addr, srv.collector.clone());
        let t0 = Instant::now();
        let mut crowd = tokio::task::JoinSet::new();
        for k in 0..n {
            let start = ramp.mul_f64(k as f64 / n as f64);
            let plays = plays.clone();
            crowd.spawn(async move {
                tokio::time::sleep(start).await;
                common::crowd::participant(addr, "load".into(), format!("p{k}"), plays, pace).await
            });
        }
        let mut by: BTreeMap<&str, Vec<Duration>> = BTreeMap::new();
        let mut played = 0;
        while let Some(r) = crowd.join_next().await {
            let (times, e) = r.unwrap().unwrap();
            played += e;
            for (what, d) in times {
                by.entry(what).or_default().push(d);
            }
        }
        let uploaded = t0.elapsed();
        loop {
            let pending = c
                .store()
                .submissions(&Filter {
                    validation: Some("pending".into()),
                    limit: Some(1),
                    ..Filter::default()
                })
                .await
                .unwrap();
            if pending.is_empty() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        let validated = t0.elapsed();
        // Every chunk acknowledged is stored once: as many rows as chunk
        // requests answered 200 (the simulated pages send each once).
        let (stored, submissions) = c.store().counts().await.unwrap();
        let acked = by.get("chunk").map_or(0, Vec::len) as i64;
        assert_eq!(stored, acked, "chunks stored vs acknowledged");
        assert_eq!(submissions, played as i64);
        let invalid = c
            .store()
            .submissions(&Filter {
                validation: Some("invalid".into()),
                limit: Some(1000),
                ..Filter::default()
            })
            .await
            .unwrap()
            .len();
        let mut all: Vec<Duration> = by.values().flatten().copied().collect();
        println!(
            "{backend}: {n} participants arriving over {:.0} s, a chunk every {:.1} s: {played} episodes ({invalid} invalid), {stored} chunks stored once each, {} requests in {:.1} s; all validated after {:.1} s",
            ramp.as_secs_f64(),
            pace.as_secs_f64(),
            all.len(),
            uploaded.as_secs_f64(),
            validated.as_secs_f64()
        );
        println!(
            "  {:<13} {:>6} {:>8} {:>8} {:>8}",
            "endpoint", "count", "p50 ms", "p95 ms", "p99 ms"
        );
        for (what, v) in by.iter_mut() {
            println!(
                "  {what:<13} {:>6} {:>8.1} {:>8.1} {:>8.1}",
                v.len(),
                pct(v, 0.5),
                pct(v, 0.95),
                pct(v, 0.99)
            );
        }
        println!(
            "  {:<13} {:>6} {:>8.1} {:>8.1} {:>8.1}",
            "all",
            all.len(),
            pct(&mut all, 0.5),
            pct(&mut all, 0.95),
            pct(&mut all, 0.99)
        );
        // The floor, same run: a page with no database behind it.
        let mut floor = Vec::new();
        for _ in 0..500 {
            let t = Instant::now();
            common::http::request(addr, "GET", "/", None, None)
                .await
                .unwrap();
            floor.push(t.elapsed());
        }
        println!(
            "  {:<13} {:>6} {:>8.1} {:>8.1} {:>8.1}",
            "GET / (floor)",
            floor.len(),
            pct(&mut floor, 0.5),
            pct(&mut floor, 0.95),
            pct(&mut floor, 0.99)
        );
        drop(c);
        srv.stop().await.store().close().await;
    }
}
