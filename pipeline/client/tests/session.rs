//! The client's session natively: what the browser runs, checked against
//! the tasks' demonstrators, with recordings cut into chunks, resumed,
//! assembled, tampered with and replayed bit for bit.

use homeseek_client::{
    App, Chunk, ClientError, Controls, EpisodeSpec, Inputs, Key, Recording, RecordingHeader,
    SceneAssets, Session, Task, verify,
};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::NavMesh;
use homeseek_tasks::{
    Action, ObjectNavEnv, ObjectNavGenParams, PickPlaceEnv, PickPlaceGenParams, SCHEMA_VERSION,
    SceneContext, TaskConfig, TaskKind, objectnav_dataset, pickplace_dataset,
    pickplace_shortest_path_demo, replay_labels, shortest_path_demo,
};
use rand_pcg::Pcg64Mcg;

fn home(seed: u64) -> (SceneAssets, SceneContext) {
    let scene = generate_home(
        &HomeParams {
            rooms: 5,
            ..HomeParams::default()
        },
        seed,
    )
    .unwrap();
    let nav = NavMesh::build(&scene.mesh, &TaskConfig::objectnav().navmesh).unwrap();
    let assets = SceneAssets::from_scene(&scene, &nav);
    let ctx = assets.context(&TaskConfig::objectnav()).unwrap();
    (assets, ctx)
}

fn header(assets: &SceneAssets, episode: &EpisodeSpec, id: &str) -> RecordingHeader {
    RecordingHeader::new(id, episode, &assets.hashes(), 1_000.0)
}

/// An ObjectNav episode of the home long enough for two chunks before a
/// reload, with the shortest-path demonstrator's actions (STOP last).
fn objectnav(ctx: &SceneContext) -> (EpisodeSpec, Vec<Action>) {
    let mut rng = Pcg64Mcg::new(11);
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
    let mut config = TaskConfig::objectnav();
    config.sensor.rgb = false;
    config.sensor.depth = false;
    let mut env = ObjectNavEnv::new(ctx, config).unwrap();
    for e in d.episodes {
        let demo = shortest_path_demo(&mut env, &e).unwrap();
        if demo.metrics.success == 1.0 && demo.metrics.steps >= 50 {
            let labels = replay_labels(
                TaskKind::ObjectNav,
                demo.episode.reference_replay.as_ref().unwrap(),
            )
            .unwrap();
            let actions = labels
                .iter()
                .map(|&a| TaskKind::ObjectNav.action(a).unwrap())
                .collect();
            return (EpisodeSpec::ObjectNav(e), actions);
        }
    }
    panic!("no successful ObjectNav demonstration in this home");
}

/// A Pick-and-Place episode and its demonstrator's actions.
fn pickplace(ctx: &SceneContext) -> (EpisodeSpec, Vec<Action>) {
    let mut rng = Pcg64Mcg::new(5);
    let d = pickplace_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/home.glb",
        6,
        &PickPlaceGenParams::default(),
        &mut rng,
    )
    .unwrap();
    let mut config = TaskConfig::pickplace();
    config.sensor.rgb = false;
    config.sensor.depth = false;
    let mut env = PickPlaceEnv::new(ctx, config).unwrap();
    for e in d.episodes {
        let Ok(demo) = pickplace_shortest_path_demo(&mut env, &e) else {
            continue;
        };
        if demo.metrics.success == 1.0 {
            let steps = demo.episode.reference_replay.as_ref().unwrap();
            let actions = steps[1..]
                .iter()
                .map(|s| TaskKind::PickPlace.action_by_name(&s.action).unwrap())
                .collect();
            return (EpisodeSpec::PickPlace(e), actions);
        }
    }
    panic!("no successful Pick-and-Place demonstration in this home");
}

/// Plays `actions` through the keyboard rules (a tap per action, one tick
/// each), STOP through Submit; returns every chunk the session cut.
fn play_by_keys(session: &mut Session<'_>, actions: &[Action]) -> Vec<Chunk> {
    let key = |a: Action| match a {
        Action::MoveForward => Key::Forward,
        Action::MoveBackward => Key::Backward,
        Action::TurnLeft => Key::TurnLeft,
        Action::TurnRight => Key::TurnRight,
        Action::LookUp => Key::LookUp,
        Action::LookDown => Key::LookDown,
        Action::GrabRelease => Key::GrabRelease,
        other => panic!("{other:?} has no key"),
    };
    let mut chunks = Vec::new();
    let mut t = 2_000.0;
    for &a in actions {
        t += 143.0;
        match a {
            Action::Stop => session.submit(t).unwrap(),
            Action::NoOp => session.apply(Action::NoOp, t).unwrap(),
            _ => {
                assert!(session.press(key(a)));
                session.release(key(a));
                assert_eq!(
                    session
                        .tick(t)
                        .unwrap()
                        .map(|x| x == a || x == Action::NoOp),
                    Some(true)
                );
            }
        }
        chunks.extend(std::iter::from_fn(|| session.take_chunk()));
    }
    chunks
}

#[test]
fn an_objectnav_episode_played_by_keys_replays_bit_for_bit_and_succeeds() {
    let (assets, ctx) = home(3);
    let (episode, actions) = objectnav(&ctx);
    let mut s = Session::start(&ctx, &episode, header(&assets, &episode, "r1")).unwrap();
    assert_eq!(s.hud().instruction.split(' ').next(), Some("Find"));
    let chunks = play_by_keys(&mut s, &actions);
    assert!(s.done());
    let hud = s.hud();
    assert_eq!(hud.result.unwrap().success, 1.0);
    assert!(chunks.last().unwrap().last);
    assert!(chunks.len() >= 2 || actions.len() < homeseek_client::STEPS_PER_CHUNK);
    let rec = Recording::assemble(&episode, &chunks).unwrap();
    assert_eq!(rec.steps().len(), actions.len() + 1);
    // Every step carries the sensor's pose and the client's time.
    for step in rec.steps() {
        let agent = step.agent_state.as_ref().unwrap();
        assert!(agent.extra.contains_key("sensor_data"));
        assert!(step.extra.contains_key("timestamp"));
    }
    let back = Recording::from_json(rec.to_json().as_bytes()).unwrap();
    let v = verify(&ctx, &assets.hashes(), &back).unwrap();
    assert_eq!(v.steps, actions.len() + 1);
    assert!(v.finished);
    assert_eq!(v.result.success, 1.0);
}

fn tampered(rec: &Recording, f: impl FnOnce(&mut Vec<homeseek_tasks::ReplayStep>)) -> Recording {
    let mut steps = rec.steps().to_vec();
    f(&mut steps);
    Recording {
        episode: rec.episode.with_replay(steps),
        ..rec.clone()
    }
}

#[test]
fn every_kind_of_tampering_is_caught_and_named() {
    let (assets, ctx) = home(3);
    let (episode, actions) = objectnav(&ctx);
    let mut s = Session::start(&ctx, &episode, header(&assets, &episode, "r2")).unwrap();
    let rec = Recording::assemble(&episode, &play_by_keys(&mut s, &actions)).unwrap();
    let hashes = assets.hashes();
    let k = actions.len() / 2;
    let expect = |r: &Recording, step: usize, field: &str| match verify(&ctx, &hashes, r) {
        Err(ClientError::Diverged {
            step: s, problem, ..
        }) => {
            assert_eq!(s, step, "{problem}");
            assert!(problem.contains(field), "{problem}");
        }
        other => panic!("expected a divergence at step {step}, got {other:?}"),
    };
    // A pose moved by one ulp.
    let r = tampered(&rec, |s| {
        let p = &mut s[k].agent_state.as_mut().unwrap().position[0];
        *p = f32::from_bits(p.to_bits() + 1);
    });
    expect(&r, k, "agent_state.position");
    // A look the poses do not show (the sensor's pose gives it away).
    let r = tampered(&rec, |s| {
        let st = s[k].agent_state.as_mut().unwrap();
        st.extra.insert("sensor_data".into(), serde_json::json!({"rgb": {"position": [0.0, 0.0, 0.0], "rotation": [0.0, 0.0, 0.0, 1.0]}}));
    });
    expect(&r, k, "sensor_data");
    // An action log that does not produce its poses.
    let r = tampered(&rec, |s| {
        s[k].action = if s[k].action == "TURN_LEFT" {
            "TURN_RIGHT"
        } else {
            "TURN_LEFT"
        }
        .into();
    });
    expect(&r, k, "agent_state");
    // A claimed collision that did not happen.
    let r = tampered(&rec, |s| s[k].collision = Some(!s[k].collision.unwrap()));
    expect(&r, k, "collision");
    // A claimed success: the poses of a stop near the goal, without the walk.
    let r = tampered(&rec, |s| {
        let last = s.last().unwrap().clone();
        s.truncate(2);
        s[1] = last;
    });
    expect(&r, 1, "agent_state");
    // Steps after the end.
    let r = tampered(&rec, |s| s.push(s.last().unwrap().clone()));
    expect(&r, actions.len() + 1, "over");
    // An unknown action.
    let r = tampered(&rec, |s| s[k].action = "FLY".into());
    expect(&r, k, "FLY");
    // Another scene.
    let mut other = rec.clone();
    other.header.scene_sha256 = "0".repeat(64);
    let e = verify(&ctx, &hashes, &other).unwrap_err().to_string();
    assert!(e.contains("not on this scene"), "{e}");
    // The timestamps are the client's own: changing them is not tampering.
    let r = tampered(&rec, |s| {
        s[k].extra
            .insert("timestamp".into(), serde_json::json!(1.0));
    });
    verify(&ctx, &hashes, &r).unwrap();
}

#[test]
fn a_reload_resumes_from_the_kept_chunks_and_ends_as_one_uninterrupted_recording() {
    let (assets, ctx) = home(3);
    let (episode, actions) = objectnav(&ctx);
    let h = header(&assets, &episode, "r3");
    let mut straight = Session::start(&ctx, &episode, h.clone()).unwrap();
    let all = play_by_keys(&mut straight, &actions);
    let whole = Recording::assemble(&episode, &all).unwrap();

    let mut first = Session::start(&ctx, &episode, h).unwrap();
    let cut = actions.len() * 2 / 3;
    let mut kept = play_by_keys(&mut first, &actions[..cut]);
    assert!(!kept.is_empty(), "a chunk is due before the reload");
    // The page reloads: steps after the last chunk are lost, the rest resume.
    let resumed_at = kept.iter().map(|c| c.steps.len()).sum::<usize>();
    let mut second = Session::resume(&ctx, &episode, &kept).unwrap();
    assert_eq!(second.steps().len(), resumed_at);
    kept.extend(play_by_keys(&mut second, &actions[resumed_at - 1..]));
    let rec = Recording::assemble(&episode, &kept).unwrap();
    assert_eq!(rec.steps().len(), whole.steps().len());
    for (a, b) in rec.steps().iter().zip(whole.steps()) {
        assert_eq!(a.agent_state, b.agent_state);
        assert_eq!(a.action, b.action);
    }
    verify(&ctx, &assets.hashes(), &rec).unwrap();
}

#[test]
fn chunks_are_assembled_in_any_order_and_gaps_repeats_and_mixups_are_refused() {
    let (assets, ctx) = home(3);
    let (episode, actions) = objectnav(&ctx);
    let mut s = Session::start(&ctx, &episode, header(&assets, &episode, "r4")).unwrap();
    let chunks = play_by_keys(&mut s, &actions);
    assert!(chunks.len() >= 2, "this episode needs at least two chunks");
    let mut shuffled = chunks.clone();
    shuffled.reverse();
    assert_eq!(
        Recording::assemble(&episode, &shuffled).unwrap(),
        Recording::assemble(&episode, &chunks).unwrap()
    );
    let err = |c: &[Chunk]| Recording::assemble(&episode, c).unwrap_err().to_string();
    assert!(err(&chunks[1..]).contains("chunk 0 is missing"));
    assert!(err(&chunks[..chunks.len() - 1]).contains("has not arrived"));
    let mut twice = chunks.clone();
    twice.insert(1, chunks[0].clone());
    assert!(err(&twice).contains("missing"), "{}", err(&twice));
    let mut other = chunks.clone();
    other[1].header.recording_id = "someone-else".into();
    assert!(err(&other).contains("another header"));
    let mut early = chunks.clone();
    early[0].last = true;
    assert!(err(&early).contains("marked last"));
}

#[test]
fn hostile_chunks_and_recordings_are_refused_by_name() {
    let (assets, ctx) = home(3);
    let (episode, actions) = objectnav(&ctx);
    let mut s = Session::start(&ctx, &episode, header(&assets, &episode, "r5")).unwrap();
    let chunks = play_by_keys(&mut s, &actions);
    let text = serde_json::to_string(&chunks[0]).unwrap();
    assert_eq!(Chunk::from_json(text.as_bytes()).unwrap(), chunks[0]);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["header"]["homeseek_schema"] = serde_json::json!(SCHEMA_VERSION + 1);
    let e = Chunk::from_json(v.to_string().as_bytes())
        .unwrap_err()
        .to_string();
    assert!(e.contains("newer"), "{e}");
    for (bad, why) in [
        ("'; DROP TABLE chunks; --", "recording_id"),
        ("../../etc/passwd", "recording_id"),
        ("", "recording_id"),
    ] {
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["header"]["recording_id"] = serde_json::json!(bad);
        let e = Chunk::from_json(v.to_string().as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains(why), "{e}");
    }
    let e = Chunk::from_json(&vec![b' '; homeseek_client::MAX_CHUNK_BYTES + 1]).unwrap_err();
    assert!(e.to_string().contains("limit"));
    assert!(
        Chunk::from_json(b"{not json")
            .unwrap_err()
            .to_string()
            .contains("not JSON")
    );
    assert!(
        Recording::from_json(b"[]")
            .unwrap_err()
            .to_string()
            .contains("format")
    );
    let rec = Recording::assemble(&episode, &chunks).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&rec.to_json()).unwrap();
    v["header"]["homeseek_schema"] = serde_json::json!(99);
    let e = Recording::from_json(v.to_string().as_bytes())
        .unwrap_err()
        .to_string();
    assert!(e.contains("newer"), "{e}");
    // A NaN time is not a time.
    let mut s = Session::start(&ctx, &episode, header(&assets, &episode, "r6")).unwrap();
    assert!(s.tick(f64::NAN).is_ok(), "no action, nothing recorded");
    s.press(Key::Forward);
    assert!(s.tick(f64::NAN).is_err());
}

#[test]
fn a_pick_and_place_episode_grabs_holds_releases_and_replays_every_object_pose() {
    let (assets, ctx) = home(3);
    let (episode, actions) = pickplace(&ctx);
    let mut s = Session::start(&ctx, &episode, header(&assets, &episode, "p1")).unwrap();
    assert!(s.hud().instruction.starts_with("Place the"));
    let grab = actions
        .iter()
        .position(|&a| a == Action::GrabRelease)
        .unwrap();
    // Before the grab the crosshair is on the object, in reach, and the
    // frame outlines it.
    let _ = play_by_keys(&mut s, &actions[..grab]);
    let target = s.hud().target.expect("the crosshair is on the object");
    assert!(target.in_reach);
    let frame = s.frame_rgba(160, 120).unwrap();
    let outlined = frame.chunks(4).filter(|p| p[..3] == [255, 214, 0]).count();
    assert!(outlined > 0, "the object under the crosshair is outlined");
    let _ = play_by_keys(&mut s, &actions[grab..=grab]);
    let hud = s.hud();
    assert_eq!(hud.held.as_deref(), Some(target.name.as_str()));
    assert!(hud.message.unwrap().starts_with("Picked up"));
    let mut chunks: Vec<Chunk> = Vec::new();
    let _ = play_by_keys(&mut s, &actions[grab + 1..]);
    assert_eq!(s.hud().result.unwrap().success, 1.0);
    assert!(s.hud().held.is_none());
    while let Some(c) = s.take_chunk() {
        chunks.push(c);
    }
    // The chunks the tests above took are gone; rebuild the whole from the
    // session's steps instead.
    let rec = Recording {
        format: homeseek_client::RECORDING_FORMAT.into(),
        header: s.header().clone(),
        episode: episode.with_replay(s.steps().to_vec()),
    };
    let steps = rec.steps();
    assert!(steps.iter().any(|s| s.extra["is_grab_action"] == true));
    let release = steps
        .iter()
        .find(|s| s.extra["is_release_action"] == true)
        .unwrap();
    assert_eq!(
        release.extra["object_drop_point"].as_array().unwrap().len(),
        3
    );
    assert!(
        steps
            .iter()
            .all(|s| s.object_states.as_ref().is_some_and(|o| !o.is_empty()))
    );
    let v = verify(&ctx, &assets.hashes(), &rec).unwrap();
    assert_eq!(v.result.success, 1.0);
    // One object moved by a hair is caught.
    let r = tampered(&rec, |s| {
        let k = s.len() - 2;
        let t = &mut s[k].object_states.as_mut().unwrap()[0].translation[1];
        *t += 1e-4;
    });
    match verify(&ctx, &assets.hashes(), &r) {
        Err(ClientError::Diverged { problem, .. }) => {
            assert!(problem.contains("object_states"), "{problem}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_page_protocol_reports_errors_as_json_and_never_panics() {
    let (assets, _) = home(3);
    let mut app = App::default();
    let call = |app: &mut App, cmd: &str, inputs: &Inputs| -> serde_json::Value {
        serde_json::from_str(&app.call(cmd.as_bytes(), inputs)).unwrap()
    };
    let none = Inputs::default();
    let a = call(&mut app, r#"{"op":"tick","now":1}"#, &none);
    assert_eq!(a["ok"], false);
    assert!(a["error"].as_str().unwrap().contains("no episode"));
    assert_eq!(call(&mut app, r#"{"op":"fly"}"#, &none)["ok"], false);
    let corrupt = Inputs {
        glb: b"glTF-but-not".to_vec(),
        semantic: assets.semantic.clone(),
        navmesh: assets.navmesh.clone(),
        payload: vec![],
    };
    let a = call(&mut app, r#"{"op":"load","name":"home"}"#, &corrupt);
    assert!(a["error"].as_str().unwrap().starts_with("home.glb:"), "{a}");
    let mut truncated = assets.navmesh.clone();
    truncated.truncate(truncated.len() / 2);
    let a = call(
        &mut app,
        r#"{"op":"load","name":"home"}"#,
        &Inputs {
            glb: assets.glb.clone(),
            semantic: assets.semantic.clone(),
            navmesh: truncated,
            payload: vec![],
        },
    );
    assert!(a["error"].as_str().unwrap().contains("hsnav"), "{a}");
    let good = Inputs {
        glb: assets.glb.clone(),
        semantic: assets.semantic.clone(),
        navmesh: assets.navmesh.clone(),
        payload: vec![],
    };
    assert_eq!(
        call(&mut app, r#"{"op":"load","name":"home"}"#, &good)["ok"],
        true
    );
    let a = call(
        &mut app,
        r#"{"op":"start","recording_id":"x","now":0}"#,
        &Inputs {
            payload: b"{}".to_vec(),
            ..Inputs::default()
        },
    );
    assert!(a["error"].as_str().unwrap().starts_with("episode:"), "{a}");
    let a = call(
        &mut app,
        r#"{"op":"playback"}"#,
        &Inputs {
            payload: br#"{"format":"homeseek.recording","header":{"homeseek_schema":7}}"#.to_vec(),
            ..Inputs::default()
        },
    );
    assert!(a["error"].as_str().unwrap().contains("newer"), "{a}");
}

#[test]
fn controls_follow_the_task() {
    let mut c = Controls::new(Task::ObjectNav.kind());
    assert!(!c.press(Key::GrabRelease));
    let mut c = Controls::new(Task::PickPlace.kind());
    assert!(c.press(Key::Backward));
    assert_eq!(c.tick(), Some(Action::MoveBackward));
}
