//! Studies and assignment on SQLite and (when `HOMESEEK_TEST_POSTGRES` is
//! set; in CI it must be) PostgreSQL.

mod common;

use homeseek_client::EpisodeSpec;
use homeseek_collect::{CollectError, NoAssignment, Store, StudySpec};
use homeseek_tasks::ObjectNavEpisode;

fn episode(id: &str) -> EpisodeSpec {
    let e: ObjectNavEpisode = serde_json::from_value(serde_json::json!({
        "episode_id": id, "scene_id": "homeseek/home.glb",
        "start_position": [0.0, 0.0, 0.0], "start_rotation": [0.0, 0.0, 0.0, 1.0],
        "object_category": "chair",
    }))
    .unwrap();
    EpisodeSpec::ObjectNav(e)
}

fn spec(id: &str, quota: i64, per_day: i64, total: i64) -> StudySpec {
    StudySpec {
        quota,
        per_day,
        total,
        reservation_ms: 60_000,
        ..StudySpec::new(id)
    }
}

#[tokio::test]
async fn quotas_reservations_and_never_the_same_episode_twice() {
    let dbs = common::databases("quota").await;
    for url in &dbs.urls {
        let store = Store::open(url).await.unwrap();
        let eps: Vec<_> = ["e0", "e1", "e2"].into_iter().map(episode).collect();
        store
            .create_study(&spec("s", 1, 10, 10), &eps)
            .await
            .unwrap();
        let t = 1_000_000;
        let mut got = Vec::new();
        for p in ["mturk:A", "mturk:B", "mturk:C"] {
            got.push(store.assign("s", p, t).await.unwrap().unwrap());
        }
        let mut ids: Vec<_> = got
            .iter()
            .map(|a| a.episode.episode_id().to_string())
            .collect();
        ids.sort();
        assert_eq!(ids, ["e0", "e1", "e2"], "one each, quota 1");
        assert_eq!(
            store.assign("s", "mturk:D", t).await.unwrap(),
            Err(NoAssignment::NoneLeft)
        );
        // A reload gives A the same reservation.
        assert_eq!(
            store.assign("s", "mturk:A", t + 10).await.unwrap().unwrap(),
            got[0]
        );
        // A finishes e0: it counts for good.
        assert_eq!(got[0].episode.episode_id(), "e0");
        store
            .complete_assignment(&got[0].assignment_id)
            .await
            .unwrap();
        assert!(
            store
                .complete_assignment(&got[0].assignment_id)
                .await
                .is_err(),
            "once"
        );
        // B and C walk away: once their reservations lapse, D gets the
        // first open episode.
        let d = store
            .assign("s", "mturk:D", t + 60_001)
            .await
            .unwrap()
            .unwrap();
        assert_eq!(d.episode.episode_id(), "e1");
        // A is never given e0 again; e1 is D's; e2 is open.
        let again = store
            .assign("s", "mturk:A", t + 70_000)
            .await
            .unwrap()
            .unwrap();
        assert_eq!(again.episode.episode_id(), "e2");
        assert_eq!(
            store.assign("s", "mturk:E", t + 70_000).await.unwrap(),
            Err(NoAssignment::NoneLeft)
        );
        store.close().await;
    }
}

#[tokio::test]
async fn limits_blocks_and_bad_studies() {
    let dbs = common::databases("limits").await;
    for url in &dbs.urls {
        let store = Store::open(url).await.unwrap();
        let eps: Vec<_> = (0..6).map(|k| episode(&format!("e{k}"))).collect();
        store
            .create_study(&spec("lim", 5, 2, 3), &eps)
            .await
            .unwrap();
        let day = 24 * 3600 * 1000;
        let mut t = 10 * day;
        for _ in 0..2 {
            let a = store.assign("lim", "prolific:P", t).await.unwrap().unwrap();
            store.complete_assignment(&a.assignment_id).await.unwrap();
            t += 1000;
        }
        assert_eq!(
            store.assign("lim", "prolific:P", t).await.unwrap(),
            Err(NoAssignment::DailyLimit)
        );
        t += day;
        let a = store.assign("lim", "prolific:P", t).await.unwrap().unwrap();
        store.complete_assignment(&a.assignment_id).await.unwrap();
        assert_eq!(
            store.assign("lim", "prolific:P", t + 1).await.unwrap(),
            Err(NoAssignment::TotalLimit)
        );
        store
            .set_blocked("mturk:SPAM", Some("HIT spam"), t)
            .await
            .unwrap();
        assert_eq!(
            store.assign("lim", "mturk:SPAM", t).await.unwrap(),
            Err(NoAssignment::Blocked("HIT spam".into()))
        );
        store.set_blocked("mturk:SPAM", None, t).await.unwrap();
        assert!(store.assign("lim", "mturk:SPAM", t).await.unwrap().is_ok());
        // Bad studies are refused before anything is stored.
        let bad = |e: Result<(), CollectError>| e.unwrap_err().to_string();
        assert!(bad(store.create_study(&spec("lim", 1, 1, 1), &eps).await).contains("exists"));
        assert!(
            bad(store
                .create_study(&spec("x'; DROP TABLE studies; --", 1, 1, 1), &eps)
                .await)
            .contains("study id")
        );
        assert!(bad(store.create_study(&spec("y", 0, 1, 1), &eps).await).contains("at least 1"));
        assert!(
            bad(store
                .create_study(&spec("z", 1, 1, 1), &[episode("a"), episode("a")])
                .await)
            .contains("twice")
        );
        assert!(
            bad(store
                .create_study(&spec("w", 1, 1, 1), &[episode("../x")])
                .await)
            .contains("episode id")
        );
        assert!(store.assign("nope", "mturk:A", t).await.is_err());
        store.close().await;
    }
}
