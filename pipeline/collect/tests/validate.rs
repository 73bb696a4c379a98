//! Validation by replay against the paper's collection rules, with the
//! flags that send a recording to a researcher.

mod common;

use homeseek_client::{EpisodeSpec, Recording, RecordingHeader, Session};
use homeseek_collect::{Validation, validate};
use homeseek_tasks::{
    Action, ObjectNavEnv, ObjectNavGenParams, TaskConfig, TaskKind, objectnav_dataset,
    shortest_path_demo,
};

use common::{Home, home};

fn blind(mut c: TaskConfig) -> TaskConfig {
    c.sensor.rgb = false;
    c.sensor.depth = false;
    c
}

/// Plays `actions` at `times` (ms) through the client's session.
fn record(
    h: &Home,
    episode: &EpisodeSpec,
    actions: &[Action],
    times: impl Fn(usize) -> f64,
) -> Recording {
    let mut s = Session::start(
        &h.ctx,
        episode,
        RecordingHeader::new("v", episode, &h.assets.hashes(), 0.0),
    )
    .unwrap();
    for (k, &a) in actions.iter().enumerate() {
        if s.done() {
            break;
        }
        s.apply(a, times(k + 1)).unwrap();
    }
    Recording {
        format: homeseek_client::RECORDING_FORMAT.into(),
        header: s.header().clone(),
        episode: episode.with_replay(s.steps().to_vec()),
    }
}

fn objectnav(h: &Home) -> (EpisodeSpec, Vec<Action>) {
    objectnav_nth(h, 0)
}

fn objectnav_nth(h: &Home, i: usize) -> (EpisodeSpec, Vec<Action>) {
    let mut rng = rand_pcg::Pcg64Mcg::new(11);
    let mut d = objectnav_dataset(
        &h.ctx.scene,
        &h.ctx.nav,
        "homeseek/home.glb",
        8,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    d.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&h.ctx, blind(TaskConfig::objectnav())).unwrap();
    let e = d.episodes.remove(i);
    let demo = shortest_path_demo(&mut env, &e).unwrap();
    let actions = demo.episode.reference_replay.unwrap()[1..]
        .iter()
        .map(|s| TaskKind::ObjectNav.action_by_name(&s.action).unwrap())
        .collect();
    (EpisodeSpec::ObjectNav(e), actions)
}

#[test]
fn a_shortest_path_passes_and_cheats_and_quitters_do_not() {
    let h = home();
    let hashes = h.assets.hashes();
    let (episode, actions) = objectnav(&h);
    let good = record(&h, &episode, &actions, |k| k as f64 * 150.0);
    let r = validate(&h.ctx, &hashes, &good);
    assert_eq!(r.validation, Validation::Valid, "{r:?}");
    assert!(r.collection_success);
    assert_eq!(r.habitat_success, 1.0);
    assert_eq!(r.steps, actions.len() + 1);

    // Submitted at the start, far from the goal.
    let early = record(&h, &episode, &[Action::TurnLeft, Action::Stop], |k| {
        k as f64
    });
    let r = validate(&h.ctx, &hashes, &early);
    assert!(
        matches!(&r.validation, Validation::Invalid(why) if why.contains("farther")),
        "{r:?}"
    );

    // Never submitted.
    let open = record(&h, &episode, &actions[..actions.len() - 1], |k| k as f64);
    let r = validate(&h.ctx, &hashes, &open);
    assert!(
        matches!(&r.validation, Validation::Invalid(why) if why.contains("Submit")),
        "{r:?}"
    );

    // A claimed arrival whose poses the actions do not produce.
    let mut forged = good.clone();
    let mut steps = forged.steps().to_vec();
    let end = steps.last().unwrap().clone();
    steps.truncate(2);
    steps[1] = end;
    forged.episode = forged.episode.with_replay(steps);
    let r = validate(&h.ctx, &hashes, &forged);
    assert!(
        matches!(&r.validation, Validation::Invalid(why) if why.contains("does not replay")),
        "{r:?}"
    );

    // Idling: a 40 s pause, otherwise the same walk.
    let idle = record(&h, &episode, &actions, |k| {
        if k > 3 { 40_000.0 + k as f64 } else { k as f64 }
    });
    let r = validate(&h.ctx, &hashes, &idle);
    assert!(
        matches!(&r.validation, Validation::Flagged(why) if why.contains("idle for 40 s before step 4")),
        "{r:?}"
    );
}

#[test]
fn stalls_and_loops_are_flagged() {
    let h = home();
    let hashes = h.assets.hashes();
    let (episode, _) = objectnav(&h);
    let mut walls = vec![Action::MoveForward; 80];
    walls.push(Action::Stop);
    let r = validate(&h.ctx, &hashes, &record(&h, &episode, &walls, |k| k as f64));
    assert!(
        r.flags.iter().any(|f| f.contains("blocked moves in a row")),
        "{:?}",
        r.flags
    );
    // Looking around in place is not a loop; walking a small square four
    // times is.
    let mut spin = vec![Action::TurnLeft; 96];
    spin.push(Action::Stop);
    let r = validate(&h.ctx, &hashes, &record(&h, &episode, &spin, |k| k as f64));
    assert!(r.flags.is_empty(), "{:?}", r.flags);
    let lap = [
        Action::MoveForward,
        Action::TurnLeft,
        Action::TurnLeft,
        Action::TurnLeft,
    ];
    let mut square: Vec<Action> = lap.iter().copied().cycle().take(lap.len() * 16).collect();
    square.push(Action::Stop);
    // From the first start with room for the square.
    let rec = (0..8)
        .map(|i| record(&h, &objectnav_nth(&h, i).0, &square, |k| k as f64))
        .find(|rec| rec.steps().iter().all(|s| s.collision != Some(true)))
        .expect("a start with room for a small square");
    let r = validate(&h.ctx, &hashes, &rec);
    assert!(
        r.flags
            .iter()
            .any(|f| f.contains("walked into one spot facing one way 4 times")),
        "{:?}",
        r.flags
    );
}

#[test]
fn a_pick_and_place_demonstration_meets_the_collection_rule() {
    let h = home();
    let hashes = h.assets.hashes();
    let (episode, actions) = common::pickplace_episode(&h, "homeseek/home.glb");
    let r = validate(
        &h.ctx,
        &hashes,
        &record(&h, &episode, &actions, |k| k as f64 * 50.0),
    );
    assert_eq!(r.validation, Validation::Valid, "{r:?}");
    // Stopping before the release: the object is held, not on the receptacle.
    let release = actions
        .iter()
        .rposition(|&a| a == Action::GrabRelease)
        .unwrap();
    let mut early = actions[..release].to_vec();
    early.push(Action::Stop);
    let r = validate(
        &h.ctx,
        &hashes,
        &record(&h, &episode, &early, |k| k as f64 * 50.0),
    );
    assert!(
        matches!(&r.validation, Validation::Invalid(why) if why.contains("receptacle")),
        "{r:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_workers_validate_every_pending_submission_and_store_the_verdicts() {
    use homeseek_collect::{Scenes, Store, validate_pending};
    let h = home();
    let (episode, actions) = objectnav(&h);
    let hashes = h.assets.hashes();
    let chunks = |id: &str, scene: &str, tamper: bool| {
        let mut header = RecordingHeader::new(id, &episode, &hashes, 0.0);
        header.scene_id = scene.into();
        let mut s = Session::start(&h.ctx, &episode, header).unwrap();
        let mut out = Vec::new();
        for (k, &a) in actions.iter().enumerate() {
            s.apply(a, k as f64).unwrap();
            out.extend(std::iter::from_fn(|| s.take_chunk()));
        }
        if tamper {
            let last = out.last_mut().unwrap();
            let n = last.steps.len() - 1;
            last.steps[n].agent_state.as_mut().unwrap().position[0] += 0.5;
        }
        out
    };
    let dir = std::env::temp_dir().join(format!("homeseek-collect-workers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let store = Store::open(dir.join("c.db").to_str().unwrap())
        .await
        .unwrap();
    for (id, scene, tamper) in [
        ("good", "homeseek/home.glb", false),
        ("forged", "homeseek/home.glb", true),
        ("lost", "homeseek/elsewhere.glb", false),
    ] {
        for c in chunks(id, scene, tamper) {
            store.put_chunk(&episode, &c).await.unwrap();
        }
    }
    let mut scenes = Scenes::new();
    let Home { assets, ctx } = h;
    scenes.insert("home.glb", ctx, assets.hashes());
    let reports = validate_pending(&store, &scenes, 10, 2).await.unwrap();
    assert_eq!(reports.len(), 3);
    let verdict = |id: &'static str| {
        let store = &store;
        async move { store.submission(id).await.unwrap().unwrap().1 }
    };
    assert_eq!(verdict("good").await, Validation::Valid);
    assert!(
        matches!(verdict("forged").await, Validation::Invalid(why) if why.contains("does not replay"))
    );
    assert!(
        matches!(verdict("lost").await, Validation::Invalid(why) if why.contains("not one of this study's"))
    );
    assert!(
        validate_pending(&store, &scenes, 10, 2)
            .await
            .unwrap()
            .is_empty(),
        "nothing left pending"
    );
    store.close().await;
    // Passed: nothing to look into.
    std::fs::remove_dir_all(&dir).unwrap();
}
