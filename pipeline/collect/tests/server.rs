//! The collection server over HTTP on loopback, on SQLite and PostgreSQL:
//! a participant's whole visit (arrival, consent, instructions, practice,
//! an episode uploaded in chunks, feedback, the completion code), the
//! ownership and token checks, hostile requests, and the researcher's
//! review, dashboard and export.

mod common;

use std::sync::Arc;
use std::time::Duration;

use common::http::request;
use common::{ADMIN, Home, Server, databases, home, objectnav_episodes, ok, play_chunks};
use homeseek_client::EpisodeSpec;
use homeseek_collect::{RateLimit, Store, StudySpec};
use homeseek_tasks::Action;
use serde_json::{Value, json};

/// A study of episodes 1.. with episode 0 as practice, and the actions
/// that solve each.
async fn study(
    store: &Store,
    h: &Home,
    id: &str,
    per_session: i64,
) -> Vec<(EpisodeSpec, Vec<Action>)> {
    let mut eps = objectnav_episodes(h, 4);
    let (practice, _) = eps.remove(0);
    let spec = StudySpec {
        per_session,
        training: Some(practice),
        ..StudySpec::new(id)
    };
    let specs: Vec<EpisodeSpec> = eps.iter().map(|e| e.0.clone()).collect();
    store.create_study(&spec, &specs).await.unwrap();
    eps
}

fn chunk_json(c: &homeseek_client::Chunk) -> Value {
    serde_json::to_value(c).unwrap()
}

async fn until_validated(store: &Store, id: &str) -> homeseek_collect::Validation {
    for _ in 0..600 {
        if let Some((_, v)) = store.submission(id).await.unwrap()
            && v != homeseek_collect::Validation::Pending
        {
            return v;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("{id} was not validated within 30 s");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_participant_from_an_invite_goes_through_the_whole_flow() {
    let h = home();
    let dbs = databases("server-flow").await;
    for url in &dbs.urls {
        let store = Store::open(url).await.unwrap();
        let eps = study(&store, &h, "pilot", 1).await;
        let srv = Server::start(store, &h, RateLimit::default()).await;

        // Arrival: a token and the consent text.
        let a = ok(&srv
            .post(
                "/api/arrive",
                None,
                &json!({ "study": "pilot", "query": { "invite": "alice" } }),
            )
            .await);
        assert_eq!(a["stage"], "consent", "{url}");
        assert!(a["consent"].as_str().unwrap().contains("voluntary"));
        let token = a["token"].as_str().unwrap().to_string();
        let t = Some(token.as_str());

        // No skipping ahead: the practice is not reachable before consent.
        assert_eq!(srv.post("/api/training", t, &json!({})).await.status, 409);
        let f = ok(&srv.post("/api/consent", t, &json!({ "agree": true })).await);
        assert_eq!(f["stage"], "instructions");
        assert!(f["instructions"].as_str().unwrap().contains("Submit"));
        // A double click is harmless.
        let f = ok(&srv.post("/api/instructions", t, &json!({})).await);
        assert_eq!(f["stage"], "training");
        assert_eq!(f["episode"]["kind"], "training");
        assert!(
            f["episode"]["recording_id"].is_null(),
            "practice is not kept"
        );
        let scene = f["episode"]["scene"]["glb"].as_str().unwrap().to_string();
        let glb = srv.get(&format!("/{scene}"), None).await;
        assert_eq!(glb.status, 200);
        assert_eq!(
            glb.body, h.assets.glb,
            "the page gets the very bytes validation replays on"
        );

        let f = ok(&srv.post("/api/training", t, &json!({})).await);
        assert_eq!(f["stage"], "task");
        let rec_id = f["episode"]["recording_id"].as_str().unwrap().to_string();
        let episode: EpisodeSpec = serde_json::from_value(f["episode"]["spec"].clone()).unwrap();
        let (_, actions) = eps
            .iter()
            .find(|(e, _)| e.episode_id() == episode.episode_id())
            .unwrap();
        let chunks = play_chunks(&h, &episode, actions, &rec_id);
        assert!(chunks.len() >= 2, "a multi-chunk upload");
        assert!(chunks.last().unwrap().last);

        // A reload (a new flow request) hands back the same reservation,
        // with what the server already holds.
        let first = ok(&srv.post("/api/chunks", t, &chunk_json(&chunks[0])).await);
        assert_eq!(first["duplicate"], false);
        let again = ok(&srv.post("/api/chunks", t, &chunk_json(&chunks[0])).await);
        assert_eq!(
            again["duplicate"], true,
            "a resent chunk is acknowledged, not stored twice"
        );
        let f = ok(&srv.get("/api/flow", t).await);
        assert_eq!(f["episode"]["recording_id"], rec_id.as_str());
        assert_eq!(f["episode"]["chunks"].as_array().unwrap().len(), 1);

        // The same chunk number with other content is a conflict.
        let mut other = chunks[0].clone();
        other.steps[1].agent_state.as_mut().unwrap().position[0] += 0.5;
        assert_eq!(
            srv.post("/api/chunks", t, &chunk_json(&other)).await.status,
            409
        );

        for c in &chunks[1..] {
            let r = ok(&srv.post("/api/chunks", t, &chunk_json(c)).await);
            assert_eq!(r["submitted"], c.last);
        }
        let store = srv.collector.store();
        assert_eq!(
            until_validated(store, &rec_id).await,
            homeseek_collect::Validation::Valid,
            "{url}"
        );

        // One episode a visit: on to the feedback, then the code.
        let f = ok(&srv.get("/api/flow", t).await);
        assert_eq!(f["stage"], "feedback");
        assert_eq!(
            srv.post(
                "/api/feedback",
                t,
                &json!({ "difficulty": 9, "controls_ok": true })
            )
            .await
            .status,
            422
        );
        let f = ok(&srv
            .post(
                "/api/feedback",
                t,
                &json!({ "difficulty": 2, "controls_ok": true, "comments": "fine" }),
            )
            .await);
        assert_eq!(f["stage"], "done");
        assert_eq!(f["completion"]["kind"], "code");
        let code = f["completion"]["code"].as_str().unwrap();
        assert_eq!(code.len(), 12);
        // Finishing again shows the same code.
        let g = ok(&srv
            .post(
                "/api/feedback",
                t,
                &json!({ "difficulty": 2, "controls_ok": true }),
            )
            .await);
        assert_eq!(g["completion"]["code"], code);

        // The researcher's side.
        assert_eq!(srv.get("/api/admin/submissions", None).await.status, 401);
        assert_eq!(
            srv.get("/api/admin/submissions", Some("admin-token-for-the-testZ"))
                .await
                .status,
            401
        );
        let a = Some(ADMIN);
        let list = ok(&srv
            .get("/api/admin/submissions?study=pilot&validation=valid", a)
            .await);
        let rows = list["submissions"].as_array().unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0]["participant"], "invite:alice");
        assert_eq!(rows[0]["success"], true);
        assert_eq!(
            ok(&srv
                .get("/api/admin/submissions?study=pilot&min_steps=100000", a)
                .await)["submissions"]
                .as_array()
                .unwrap()
                .len(),
            0
        );
        assert_eq!(
            srv.get("/api/admin/submissions?validation=nonsense", a)
                .await
                .status,
            422
        );
        let d = ok(&srv.get("/api/admin/dashboard/pilot", a).await);
        assert_eq!(d["submitted"], 1);
        assert_eq!(d["per_hour"][23], 1);
        assert_eq!(d["success_rate"], 1.0);
        assert_eq!(d["quotas"].as_array().unwrap().len(), 3);
        let r = ok(&srv.get(&format!("/api/admin/recordings/{rec_id}"), a).await);
        assert_eq!(r["recording"]["header"]["recording_id"], rec_id.as_str());
        assert!(r["scene"]["glb"].is_string());
        // A rejection needs a reason; an approval of what is not valid is refused.
        assert_eq!(
            srv.post(
                "/api/admin/review",
                a,
                &json!({ "ids": [rec_id], "decision": "reject", "reason": " " })
            )
            .await
            .status,
            422
        );
        assert_eq!(
            ok(&srv
                .post("/api/admin/approve-valid/pilot", a, &json!({}))
                .await)["approved"],
            1
        );
        let people = ok(&srv.get("/api/admin/participants/pilot", a).await);
        assert_eq!(people["participants"][0]["approved"], 1);
        assert_eq!(
            people["participants"][0]["median_steps"],
            rows[0]["steps"].as_f64().unwrap()
        );

        let collector = srv.stop().await;
        let export = collector.store().export("pilot").await.unwrap();
        assert_eq!((export.episodes, export.participants), (1, 1));
        let d =
            homeseek_tasks::ObjectNavDataset::from_json_gz(&export.content[0].1, "export").unwrap();
        let e = &d.episodes[0];
        assert_eq!(
            e.reference_replay.as_ref().unwrap().len(),
            chunks.iter().map(|c| c.steps.len()).sum::<usize>()
        );
        let who = e.extra["homeseek_participant"].as_str().unwrap();
        assert_eq!(who.len(), 16);
        let mut text = String::new();
        flate2::read::GzDecoder::new(&export.content[0].1[..])
            .read_to_string(&mut text)
            .unwrap();
        assert!(
            !text.contains("alice"),
            "the platform id never leaves the database"
        );
        collector.store().close().await;
    }
}

use std::io::Read;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn writes_are_only_ever_to_ones_own_current_episode() {
    let h = home();
    let dbs = databases("server-owner").await;
    for url in &dbs.urls {
        let store = Store::open(url).await.unwrap();
        let eps = study(&store, &h, "own", 1).await;
        let srv = Server::start(store, &h, RateLimit::default()).await;
        let arrive = |who: &'static str| {
            let srv = &srv;
            async move {
                let (t, f) = srv
                    .enter("own", json!({ "PROLIFIC_PID": who, "STUDY_ID": "st", "SESSION_ID": format!("s-{who}") }))
                    .await;
                let id = f["episode"]["recording_id"].as_str().unwrap().to_string();
                (t, id, f)
            }
        };
        let (ta, ra, fa) = arrive("alice").await;
        let (tb, rb, _) = arrive("bob").await;
        assert_ne!(ra, rb, "two participants, two episodes");
        let episode: EpisodeSpec = serde_json::from_value(fa["episode"]["spec"].clone()).unwrap();
        let actions = &eps
            .iter()
            .find(|(e, _)| e.episode_id() == episode.episode_id())
            .unwrap()
            .1;
        let alices = play_chunks(&h, &episode, actions, &ra);
        // Bob cannot write Alice's episode, nor a made-up one.
        assert_eq!(
            srv.post("/api/chunks", Some(&tb), &chunk_json(&alices[0]))
                .await
                .status,
            403
        );
        let forged = play_chunks(&h, &episode, actions, "made-up-id");
        assert_eq!(
            srv.post("/api/chunks", Some(&ta), &chunk_json(&forged[0]))
                .await
                .status,
            403
        );
        // No token, a forged one, an altered one.
        assert_eq!(
            srv.post("/api/chunks", None, &chunk_json(&alices[0]))
                .await
                .status,
            401
        );
        assert_eq!(
            srv.post("/api/chunks", Some("x.y"), &chunk_json(&alices[0]))
                .await
                .status,
            401
        );
        let mut bent = ta.clone().into_bytes();
        bent[3] ^= 1;
        let bent = String::from_utf8(bent).unwrap();
        assert_eq!(
            srv.post("/api/chunks", Some(&bent), &chunk_json(&alices[0]))
                .await
                .status,
            401
        );
        // Arriving again (a new tab) retires the old tab's token.
        let again = ok(&srv
            .post("/api/arrive", None, &json!({ "study": "own", "query": { "PROLIFIC_PID": "alice", "STUDY_ID": "st", "SESSION_ID": "s-alice" } }))
            .await);
        let r = srv
            .post("/api/chunks", Some(&ta), &chunk_json(&alices[0]))
            .await;
        assert_eq!(r.status, 401);
        assert!(r.json()["error"].as_str().unwrap().contains("another tab"));
        let ta2 = again["token"].as_str().unwrap();
        assert_eq!(
            again["episode"]["recording_id"],
            ra.as_str(),
            "the new tab resumes the episode"
        );
        for c in &alices {
            ok(&srv.post("/api/chunks", Some(ta2), &chunk_json(c)).await);
        }
        // After submission nothing more goes in.
        let late = play_chunks(&h, &episode, &actions[..2], &ra);
        let mut late0 = late[0].clone();
        late0.seq = alices.len() as u32 + 3;
        assert!(
            srv.post("/api/chunks", Some(ta2), &chunk_json(&late0))
                .await
                .status
                >= 400
        );
        // A Prolific participant finishes with the completion redirect.
        let f = ok(&srv.get("/api/flow", Some(ta2)).await);
        assert_eq!(f["stage"], "feedback");
        let f = ok(&srv
            .post(
                "/api/feedback",
                Some(ta2),
                &json!({ "difficulty": 3, "controls_ok": false }),
            )
            .await);
        assert_eq!(f["completion"]["kind"], "redirect");
        assert!(
            f["completion"]["url"]
                .as_str()
                .unwrap()
                .starts_with("https://app.prolific.com/submissions/complete?cc=")
        );
        srv.stop().await.store().close().await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hostile_requests_are_refused_with_a_reason() {
    let h = home();
    let dbs = databases("server-hostile").await;
    let url = &dbs.urls[0];
    let store = Store::open(url).await.unwrap();
    study(&store, &h, "hostile", 1).await;
    let srv = Server::start(
        store,
        &h,
        RateLimit {
            per_second: 5.0,
            burst: 30.0,
        },
    )
    .await;
    // An MTurk preview starts nothing.
    let p = ok(&srv
        .post("/api/arrive", None, &json!({ "study": "hostile", "query": {
            "assignmentId": "ASSIGNMENT_ID_NOT_AVAILABLE", "hitId": "3H", "turkSubmitTo": "https://www.mturk.com" } }))
        .await);
    assert_eq!(p["preview"], true);
    assert!(p.get("token").is_none());
    for (body, status) in [
        (json!({ "study": "nope", "query": { "invite": "a" } }), 404),
        (
            json!({ "study": "hostile", "query": { "invite": "a'; DROP TABLE sessions; --" } }),
            422,
        ),
        (
            json!({ "study": "hostile", "query": { "workerId": "A1", "assignmentId": "3A", "hitId": "3H", "turkSubmitTo": "https://evil.example" } }),
            422,
        ),
        (json!({ "study": "hostile", "query": {} }), 422),
        (json!({ "study": "hostile" }), 400),
        (json!([1, 2, 3]), 400),
    ] {
        let r = srv.post("/api/arrive", None, &body).await;
        assert_eq!(
            r.status,
            status,
            "{body}: {}",
            String::from_utf8_lossy(&r.body)
        );
        assert!(r.json()["error"].is_string());
    }
    let junk = request(srv.addr, "POST", "/api/arrive", None, Some(b"{not json"))
        .await
        .unwrap();
    assert_eq!(junk.status, 400);
    // Bodies over the chunk limit are cut off before they are read.
    let huge = vec![b' '; homeseek_client::MAX_CHUNK_BYTES + 100 * 1024];
    let r = request(srv.addr, "POST", "/api/chunks", Some("t"), Some(&huge))
        .await
        .unwrap();
    assert_eq!(r.status, 413);
    // A gzip bomb is refused before anything inflates it.
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    std::io::Write::write_all(&mut gz, &vec![b' '; 64 << 20]).unwrap();
    let bomb = gz.finish().unwrap();
    let r = common::http::request_with(
        srv.addr,
        "POST",
        "/api/chunks",
        Some("t"),
        Some(&bomb),
        "Content-Encoding: gzip\r\n",
    )
    .await
    .unwrap();
    assert_eq!(r.status, 415, "{}", String::from_utf8_lossy(&r.body));
    // Scene files by name only.
    for path in [
        "/data/scenes/..%2F..%2Fetc/passwd",
        "/data/scenes/nope/scene.glb",
        &format!("/data/scenes/{}/..%2Fcollect.db", h.assets.name),
    ] {
        assert_eq!(srv.get(path, None).await.status, 404, "{path}");
    }
    // The pages and the wasm.
    let page = srv.get("/study/hostile?invite=a", None).await;
    assert_eq!(page.status, 200);
    let html = String::from_utf8_lossy(&page.body);
    assert!(html.contains("data-page=\"study\"") && html.contains("study.js"));
    let wasm = srv.get("/homeseek_client.wasm", None).await;
    assert_eq!(&wasm.body[..4], b"\0asm");
    // A flood from one address is slowed down, with Retry-After.
    let mut limited = 0;
    for _ in 0..60 {
        let r = srv.get("/api/flow", None).await;
        if r.status == 429 {
            assert!(r.headers.to_ascii_lowercase().contains("retry-after"));
            limited += 1;
        }
    }
    assert!(limited > 0, "60 requests at once against a burst of 30");
    srv.stop().await.store().close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_crowd_at_once_gets_each_episode_at_most_its_quota_times() {
    let h = Arc::new(home());
    let dbs = databases("server-crowd").await;
    for url in &dbs.urls {
        let store = Store::open(url).await.unwrap();
        let eps = objectnav_episodes(&h, 6);
        let spec = StudySpec {
            quota: 2,
            per_session: 2,
            ..StudySpec::new("crowd")
        };
        let specs: Vec<EpisodeSpec> = eps.iter().map(|e| e.0.clone()).collect();
        store.create_study(&spec, &specs).await.unwrap();
        let plays = Arc::new(common::crowd::plays(&h, &eps, 36));
        let srv = Server::start(store, &h, RateLimit::default()).await;
        // 8 people want 2 episodes each: 16 wanted, 12 to give.
        let mut crowd = tokio::task::JoinSet::new();
        for k in 0..8 {
            crowd.spawn(common::crowd::participant(
                srv.addr,
                "crowd".into(),
                format!("p{k}"),
                plays.clone(),
                Duration::ZERO,
            ));
        }
        let mut played = 0;
        while let Some(r) = crowd.join_next().await {
            played += r.unwrap().unwrap().1;
        }
        assert_eq!(played, 12, "{url}: every demonstration wanted, and no more");
        let store = srv.collector.store();
        let d = store
            .dashboard(
                "crowd",
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .unwrap()
                    .as_millis() as i64,
            )
            .await
            .unwrap();
        assert!(d.quotas.iter().all(|q| q.submitted == 2), "{:?}", d.quotas);
        let people = store.participant_stats("crowd").await.unwrap();
        assert_eq!(people.len(), 8);
        for i in 0..200 {
            let pending = store
                .submissions(&homeseek_collect::Filter {
                    validation: Some("pending".into()),
                    ..Default::default()
                })
                .await
                .unwrap();
            if pending.is_empty() {
                break;
            }
            assert!(i < 199, "validation did not finish");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        let valid = store
            .submissions(&homeseek_collect::Filter {
                study: Some("crowd".into()),
                validation: Some("valid".into()),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(valid.len(), 12, "every one replays bit for bit");
        srv.stop().await.store().close().await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn damaged_uploads_are_refused_and_store_nothing() {
    use rand_core::Rng;
    let h = home();
    let dbs = databases("server-fuzz").await;
    let url = &dbs.urls[0];
    let store = Store::open(url).await.unwrap();
    let eps = study(&store, &h, "fuzz", 1).await;
    let srv = Server::start(
        store,
        &h,
        RateLimit {
            per_second: 1e6,
            burst: 1e6,
        },
    )
    .await;
    let (t, f) = srv.enter("fuzz", json!({ "invite": "f" })).await;
    let id = f["episode"]["recording_id"].as_str().unwrap().to_string();
    let spec: EpisodeSpec = serde_json::from_value(f["episode"]["spec"].clone()).unwrap();
    let actions = &eps
        .iter()
        .find(|(e, _)| e.episode_id() == spec.episode_id())
        .unwrap()
        .1;
    let chunks = play_chunks(&h, &spec, actions, &id);
    let good = serde_json::to_vec(&chunks[0]).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::new(0x5eed);
    let mut accepted = 0;
    for k in 0..300 {
        let mut b = good.clone();
        match k % 4 {
            // Flip a few bytes.
            0 | 1 => {
                for _ in 0..1 + rng.next_u32() % 4 {
                    let i = rng.next_u32() as usize % b.len();
                    b[i] = rng.next_u32() as u8;
                }
            }
            // Cut it short.
            2 => b.truncate(rng.next_u32() as usize % b.len()),
            // Splice a number where one was.
            _ => {
                let text = String::from_utf8_lossy(&b).replacen(
                    "0.",
                    "1e308",
                    1 + (rng.next_u32() % 3) as usize,
                );
                b = text.into_bytes();
            }
        }
        let r = request(srv.addr, "POST", "/api/chunks", Some(&t), Some(&b))
            .await
            .unwrap();
        assert!(
            r.status < 500,
            "damaged chunk {k} got {}: {}",
            r.status,
            String::from_utf8_lossy(&r.body)
        );
        if r.status == 200 {
            accepted += 1;
        } else {
            assert!(r.json()["error"].is_string());
        }
    }
    // Whatever went in is a chunk the store checked; a damaged first chunk
    // that still parsed may hold seq 0, and then the good one conflicts or
    // duplicates, but never does a submission appear half-made.
    let held = srv.collector.store().chunks(&id).await.unwrap();
    assert!(
        held.len() <= 1 + accepted,
        "{} held, {accepted} accepted",
        held.len()
    );
    assert!(
        srv.collector
            .store()
            .submission(&id)
            .await
            .unwrap()
            .is_none()
    );
    srv.stop().await.store().close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_pick_and_place_study_collects_validates_and_exports() {
    let h = home();
    let dbs = databases("server-pp").await;
    let url = &dbs.urls[0];
    let store = Store::open(url).await.unwrap();
    let (episode, actions) =
        common::pickplace_episode(&h, &format!("homeseek/{}.glb", h.assets.name));
    // No practice episode: the instructions lead straight to the task.
    store
        .create_study(&StudySpec::new("pp"), std::slice::from_ref(&episode))
        .await
        .unwrap();
    let srv = Server::start(store, &h, RateLimit::default()).await;
    let (t, f) = srv.enter("pp", json!({ "invite": "pp1" })).await;
    assert_eq!(f["stage"], "task");
    assert_eq!(f["task"], "pickplace");
    let id = f["episode"]["recording_id"].as_str().unwrap().to_string();
    let mut s = homeseek_client::Session::start(
        &h.ctx,
        &episode,
        homeseek_client::RecordingHeader::new(id.as_str(), &episode, &h.assets.hashes(), 0.0),
    )
    .unwrap();
    let mut chunks = Vec::new();
    for (k, &a) in actions.iter().enumerate() {
        if s.done() {
            break;
        }
        s.apply(a, (k + 1) as f64 * 50.0).unwrap();
        chunks.extend(s.take_chunk());
    }
    chunks.extend(s.take_chunk());
    assert!(chunks.len() >= 2 && chunks.last().unwrap().last);
    for c in &chunks {
        ok(&srv
            .post("/api/chunks", Some(&t), &serde_json::to_value(c).unwrap())
            .await);
    }
    assert_eq!(
        until_validated(srv.collector.store(), &id).await,
        homeseek_collect::Validation::Valid
    );
    ok(&srv
        .post(
            "/api/admin/review",
            Some(ADMIN),
            &json!({ "ids": [id], "decision": "approve" }),
        )
        .await);
    let collector = srv.stop().await;
    let export = collector.store().export("pp").await.unwrap();
    assert_eq!(export.task, homeseek_client::Task::PickPlace);
    let d = homeseek_tasks::PickPlaceDataset::from_json_gz(&export.content[0].1, "export").unwrap();
    let steps = d.episodes[0].reference_replay.as_ref().unwrap();
    assert!(
        steps
            .iter()
            .any(|s| s.extra.get("is_grab_action") == Some(&json!(true))),
        "the grab is in the export"
    );
    collector.store().close().await;
}
