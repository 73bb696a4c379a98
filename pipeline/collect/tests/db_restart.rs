//! The database goes away in the middle of a study and comes back: while
//! PostgreSQL is down an upload is answered 503 (the page keeps its chunks
//! and retries) and nothing is half-written; once it is back the same
//! chunks go in and the recording is committed and validated.
//!
//! It stops and starts the test server, so it lives alone in this file
//! (test files run one after another) and needs `HOMESEEK_TEST_PG_CTL`: a
//! command taking `stop` or `start` (`.ci/run` writes one).

mod common;

use std::sync::Arc;
use std::time::Duration;

use common::http::request;
use common::{Server, databases, home, objectnav_episodes};
use homeseek_client::EpisodeSpec;
use homeseek_collect::{RateLimit, Store, StudySpec, Validation};
use serde_json::{Value, json};

fn pg_ctl(what: &str) {
    let ctl = std::env::var("HOMESEEK_TEST_PG_CTL").unwrap();
    let ok = std::process::Command::new(&ctl)
        .arg(what)
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap()
        .success();
    assert!(ok, "{ctl} {what} failed");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn uploads_wait_out_a_database_restart() {
    if std::env::var("HOMESEEK_TEST_PG_CTL").is_err() {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("CI must run the database restart test: set HOMESEEK_TEST_PG_CTL");
        }
        eprintln!(
            "\n!!! SKIPPED the database restart test: set HOMESEEK_TEST_PG_CTL to a command taking stop|start\n"
        );
        return;
    }
    let h = Arc::new(home());
    let dbs = databases("restart").await;
    let url = dbs
        .urls
        .iter()
        .find(|u| u.starts_with("postgres"))
        .expect("HOMESEEK_TEST_POSTGRES names the server HOMESEEK_TEST_PG_CTL controls");
    let store = Store::open(url).await.unwrap();
    let eps = objectnav_episodes(&h, 2);
    let specs: Vec<EpisodeSpec> = eps.iter().map(|e| e.0.clone()).collect();
    store
        .create_study(&StudySpec::new("restart"), &specs)
        .await
        .unwrap();
    let srv = Server::start(store, &h, RateLimit::default()).await;
    let addr = srv.addr;
    let post = |path: &'static str, token: Option<String>, body: Value| async move {
        let b = serde_json::to_vec(&body).unwrap();
        request(addr, "POST", path, token.as_deref(), Some(&b))
            .await
            .unwrap()
    };
    let a = post(
        "/api/arrive",
        None,
        json!({ "study": "restart", "query": { "invite": "r1" } }),
    )
    .await
    .json();
    let t = a["token"].as_str().unwrap().to_string();
    post("/api/consent", Some(t.clone()), json!({ "agree": true })).await;
    let f = post("/api/instructions", Some(t.clone()), json!({}))
        .await
        .json();
    assert_eq!(f["stage"], "task", "{f}");
    let id = f["episode"]["recording_id"].as_str().unwrap().to_string();
    let spec: EpisodeSpec = serde_json::from_value(f["episode"]["spec"].clone()).unwrap();
    let actions = &eps
        .iter()
        .find(|e| e.0.episode_id() == spec.episode_id())
        .unwrap()
        .1;
    let chunks = common::play_chunks(&h, &spec, actions, &id);
    let chunk = |k: usize| serde_json::to_value(&chunks[k]).unwrap();
    assert_eq!(
        post("/api/chunks", Some(t.clone()), chunk(0)).await.status,
        200
    );

    pg_ctl("stop");
    let down = post("/api/chunks", Some(t.clone()), chunk(1)).await;
    pg_ctl("start");
    assert_eq!(down.status, 503, "{}", String::from_utf8_lossy(&down.body));
    // Back: the pool reconnects; the page's retries go in.
    let mut back = None;
    for _ in 0..50 {
        let r = post("/api/chunks", Some(t.clone()), chunk(1)).await;
        if r.status == 200 {
            back = Some(r);
            break;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    assert!(back.is_some(), "the server did not recover");
    for k in 2..chunks.len() {
        assert_eq!(
            post("/api/chunks", Some(t.clone()), chunk(k)).await.status,
            200
        );
    }
    let mut v = Validation::Pending;
    for _ in 0..300 {
        if let Some((_, got)) = srv.collector.store().submission(&id).await.unwrap() {
            v = got;
            if v != Validation::Pending {
                break;
            }
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(v, Validation::Valid);
    assert_eq!(
        srv.collector.store().chunks(&id).await.unwrap().len(),
        chunks.len(),
        "each chunk once"
    );
    srv.stop().await.store().close().await;
}
