//! The store on every backend this machine has: SQLite always, PostgreSQL
//! when `HOMESEEK_TEST_POSTGRES` names a server (`.ci/run` starts one; in CI
//! a missing one is a failure, elsewhere a loud skip). Each test gets its
//! own database.

mod common;

use homeseek_client::{Chunk, EpisodeSpec, RecordingHeader, Session};
use homeseek_collect::{CollectError, Store, Stored, Validation};
use homeseek_tasks::{
    ObjectNavEnv, ObjectNavGenParams, TaskConfig, TaskKind, objectnav_dataset, shortest_path_demo,
};
use sqlx::Row;

/// A real recording: an ObjectNav episode of at least 50 steps played by
/// the shortest-path demonstrator through the client's session, cut into
/// chunks as the page cuts them.
struct Fixture {
    episode: EpisodeSpec,
    chunks: Vec<Chunk>,
}

fn fixture(id: &str) -> Fixture {
    let common::Home { assets, ctx } = common::home();
    let mut rng = rand_pcg::Pcg64Mcg::new(11);
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/home.glb",
        16,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    d.resolve_goals().unwrap();
    let mut blind = TaskConfig::objectnav();
    blind.sensor.rgb = false;
    blind.sensor.depth = false;
    let mut env = ObjectNavEnv::new(&ctx, blind).unwrap();
    for e in d.episodes {
        let demo = shortest_path_demo(&mut env, &e).unwrap();
        let steps = demo.episode.reference_replay.unwrap();
        if steps.len() < 50 {
            continue;
        }
        let episode = EpisodeSpec::ObjectNav(e);
        let mut s = Session::start(
            &ctx,
            &episode,
            RecordingHeader::new(id, &episode, &assets.hashes(), 0.0),
        )
        .unwrap();
        let mut chunks = Vec::new();
        for (k, step) in steps[1..].iter().enumerate() {
            s.apply(
                TaskKind::ObjectNav.action_by_name(&step.action).unwrap(),
                k as f64,
            )
            .unwrap();
            chunks.extend(std::iter::from_fn(|| s.take_chunk()));
        }
        assert!(chunks.len() >= 2 && chunks.last().unwrap().last);
        return Fixture { episode, chunks };
    }
    panic!("no long episode");
}

#[tokio::test]
async fn chunks_in_any_order_commit_once_and_resent_ones_are_acknowledged() {
    let f = fixture("rec-a");
    let dbs = common::databases("order").await;
    for url in &dbs.urls {
        let store = Store::open(url).await.unwrap();
        assert_eq!(store.schema_version().await.unwrap(), 3);
        let n = f.chunks.len();
        for (i, c) in f.chunks.iter().rev().enumerate() {
            let want = if i + 1 == n {
                Stored::Submitted
            } else {
                Stored::Partial
            };
            assert_eq!(store.put_chunk(&f.episode, c).await.unwrap(), want, "{url}");
        }
        for c in &f.chunks {
            assert_eq!(
                store.put_chunk(&f.episode, c).await.unwrap(),
                Stored::Duplicate
            );
        }
        assert_eq!(store.counts().await.unwrap(), (n as i64, 1));
        let (rec, v) = store.submission("rec-a").await.unwrap().unwrap();
        assert_eq!(v, Validation::Pending);
        assert_eq!(
            rec,
            homeseek_client::Recording::assemble(&f.episode, &f.chunks).unwrap()
        );
        assert_eq!(store.pending(10).await.unwrap().len(), 1);
        store
            .set_validation("rec-a", &Validation::Valid)
            .await
            .unwrap();
        assert_eq!(
            store.submission("rec-a").await.unwrap().unwrap().1,
            Validation::Valid
        );
        assert!(store.pending(10).await.unwrap().is_empty());
        store
            .set_validation("rec-a", &Validation::Invalid("loops".into()))
            .await
            .unwrap();
        assert_eq!(
            store.submission("rec-a").await.unwrap().unwrap().1,
            Validation::Invalid("loops".into())
        );
        assert!(
            store
                .set_validation("nothing", &Validation::Valid)
                .await
                .is_err()
        );
        store.close().await;
    }
}

#[tokio::test]
async fn conflicts_forgeries_and_gaps_store_nothing() {
    let f = fixture("rec-b");
    let dbs = common::databases("conflict").await;
    for url in &dbs.urls {
        let store = Store::open(url).await.unwrap();
        store.put_chunk(&f.episode, &f.chunks[0]).await.unwrap();
        // The same number with other content.
        let mut other = f.chunks[0].clone();
        other.steps[1].action = "TURN_LEFT".into();
        assert!(matches!(
            store.put_chunk(&f.episode, &other).await,
            Err(CollectError::Conflict { .. })
        ));
        // Another header under the same recording id.
        let mut forged = f.chunks[1].clone();
        forged.header.started_ms = 5.0;
        let e = store
            .put_chunk(&f.episode, &forged)
            .await
            .unwrap_err()
            .to_string();
        assert!(e.contains("another header"), "{e}");
        // A chunk for another episode.
        let mut elsewhere = f.chunks[1].clone();
        elsewhere.header.episode_id = "somewhere-else".into();
        assert!(matches!(
            store.put_chunk(&f.episode, &elsewhere).await,
            Err(CollectError::Refused(_))
        ));
        // Chunks that do not continue each other: the completing chunk is
        // refused and the recording stays unsubmitted.
        let mut gap: Vec<Chunk> = f.chunks.clone();
        for c in &mut gap {
            c.header.recording_id = "rec-gap".into();
        }
        gap[1].first_step += 1;
        for c in &gap[..gap.len() - 1] {
            assert_eq!(
                store.put_chunk(&f.episode, c).await.unwrap(),
                Stored::Partial
            );
        }
        let before = store.counts().await.unwrap();
        let e = store
            .put_chunk(&f.episode, gap.last().unwrap())
            .await
            .unwrap_err()
            .to_string();
        assert!(e.contains("starts at step"), "{e}");
        assert_eq!(
            store.counts().await.unwrap(),
            before,
            "nothing of the refused chunk is kept"
        );
        assert!(store.submission("rec-gap").await.unwrap().is_none());
        // Once the last chunk is in, nothing may follow it and no other
        // chunk may claim to be last.
        let mut ends: Vec<Chunk> = f.chunks.clone();
        for c in &mut ends {
            c.header.recording_id = "rec-ends".into();
        }
        let n = ends.len();
        assert!(n >= 2, "the fixture has several chunks");
        store.put_chunk(&f.episode, &ends[n - 1]).await.unwrap();
        let mut beyond = ends[n - 1].clone();
        beyond.seq += 1;
        beyond.last = false;
        let e = store
            .put_chunk(&f.episode, &beyond)
            .await
            .unwrap_err()
            .to_string();
        assert!(e.contains("after the last chunk"), "{e}");
        let mut second_last = ends[0].clone();
        second_last.last = true;
        let e = store
            .put_chunk(&f.episode, &second_last)
            .await
            .unwrap_err()
            .to_string();
        assert!(e.contains("already was"), "{e}");
        // After submission nothing new joins the recording.
        for c in &f.chunks[1..] {
            store.put_chunk(&f.episode, c).await.unwrap();
        }
        let mut late = f.chunks.last().unwrap().clone();
        late.seq += 1;
        late.first_step += late.steps.len() as u32;
        late.last = false;
        assert!(matches!(
            store.put_chunk(&f.episode, &late).await,
            Err(CollectError::Conflict { .. })
        ));
        store.close().await;
    }
}

#[tokio::test]
async fn a_reopened_store_keeps_every_acknowledged_chunk_and_refuses_a_newer_schema() {
    let f = fixture("rec-c");
    let dbs = common::databases("reopen").await;
    for url in &dbs.urls {
        let half = f.chunks.len() / 2;
        {
            let store = Store::open(url).await.unwrap();
            for c in &f.chunks[..half] {
                store.put_chunk(&f.episode, c).await.unwrap();
            }
            store.close().await;
        }
        let store = Store::open(url).await.unwrap();
        assert_eq!(
            store.chunks("rec-c").await.unwrap(),
            f.chunks[..half].to_vec()
        );
        for c in &f.chunks[half..] {
            store.put_chunk(&f.episode, c).await.unwrap();
        }
        assert!(store.submission("rec-c").await.unwrap().is_some());
        store.close().await;
        // A database a newer homeseek migrated.
        sqlx::any::install_default_drivers();
        let raw = if url.starts_with("sqlite:") {
            format!("{url}?mode=rwc")
        } else {
            url.clone()
        };
        let pool = sqlx::AnyPool::connect(&raw).await.unwrap();
        sqlx::query("INSERT INTO homeseek_migrations (version, applied_ms) VALUES (99, 0)")
            .execute(&pool)
            .await
            .unwrap();
        let v: i64 = sqlx::query("SELECT MAX(version) FROM homeseek_migrations")
            .fetch_one(&pool)
            .await
            .unwrap()
            .try_get(0)
            .unwrap();
        assert_eq!(v, 99);
        pool.close().await;
        match Store::open(url).await {
            Err(CollectError::NewerSchema {
                found: 99,
                known: 3,
            }) => {}
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("a newer schema was accepted"),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn many_recordings_at_once_are_each_stored_exactly_once() {
    let f = fixture("rec-d");
    let dbs = common::databases("many").await;
    for url in &dbs.urls {
        let store = std::sync::Arc::new(Store::open(url).await.unwrap());
        let mut tasks = Vec::new();
        for r in 0..16 {
            let (store, episode) = (store.clone(), f.episode.clone());
            let mut chunks = f.chunks.clone();
            for c in &mut chunks {
                c.header.recording_id = format!("many-{r}");
            }
            tasks.push(tokio::spawn(async move {
                // Every chunk twice, as a client whose acknowledgements were lost.
                for c in chunks.iter().chain(chunks.iter()) {
                    store.put_chunk(&episode, c).await.unwrap();
                }
            }));
        }
        for t in tasks {
            t.await.unwrap();
        }
        assert_eq!(
            store.counts().await.unwrap(),
            (16 * f.chunks.len() as i64, 16)
        );
        store.close().await;
    }
}
