//! ObjectNav end to end: generated episodes obey the generation rules, and
//! the shortest-path demonstrator succeeds on every one.

use homeseek_geometry::math::Point3;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_tasks::*;
use rand_pcg::Pcg64Mcg;

fn blind() -> TaskConfig {
    let mut c = TaskConfig::objectnav();
    c.sensor.rgb = false;
    c.sensor.depth = false;
    c
}

fn context(seed: u64, rooms: usize) -> SceneContext {
    let scene = generate_home(
        &HomeParams {
            rooms,
            ..HomeParams::default()
        },
        seed,
    )
    .unwrap();
    SceneContext::new(scene, &blind()).unwrap()
}

#[test]
fn generated_episodes_follow_the_rules_and_shortest_paths_succeed() {
    let params = ObjectNavGenParams::default();
    let mut spl_sum = 0.0;
    let mut n = 0;
    for (seed, rooms) in [(1u64, 6usize), (2, 8), (3, 5), (4, 7)] {
        let ctx = context(seed, rooms);
        let scene_id = format!("homeseek/{}.glb", ctx.scene.name);
        let mut rng = Pcg64Mcg::new(seed as u128 + 100);
        let mut dataset =
            objectnav_dataset(&ctx.scene, &ctx.nav, &scene_id, 50, &params, &mut rng).unwrap();
        assert_eq!(dataset.episodes.len(), 50);
        dataset.resolve_goals().unwrap();
        let mut env = ObjectNavEnv::new(&ctx, blind()).unwrap();
        for e in &dataset.episodes {
            // Generation rules.
            let (start, _) = e.start().unwrap();
            assert!(ctx.nav.island_radius_at(&start).unwrap() >= 1.5);
            let info = e.info.as_ref().unwrap();
            let d = info.geodesic_distance.unwrap();
            assert!((1.0..=30.0).contains(&d), "geodesic {d}");
            for g in &e.goals {
                let vps: Vec<Point3> = g
                    .view_points
                    .iter()
                    .map(|v| Point3::from(v.agent_state.position))
                    .collect();
                assert!(!vps.is_empty());
                let f = ctx.nav.geodesic_field(&vps).unwrap();
                assert!(
                    f.distance(&start).unwrap().is_finite(),
                    "every instance reachable"
                );
            }
            // The demonstrator.
            let demo = shortest_path_demo(&mut env, e).unwrap();
            assert_eq!(
                demo.metrics.success, 1.0,
                "episode {} of {scene_id}",
                e.episode_id
            );
            spl_sum += demo.metrics.spl;
            n += 1;
            let replay = demo.episode.reference_replay.unwrap();
            assert_eq!(replay.first().unwrap().action, "STOP");
            assert_eq!(replay.last().unwrap().action, "STOP");
        }
    }
    let mean = spl_sum / n as f32;
    println!("shortest-path SPL over {n} episodes: {mean:.4}");
    assert_eq!(n, 200);
    assert!(mean >= 0.95, "mean SPL {mean}");
}

/// A two-storey home: episodes start on both storeys, some goals are only
/// on the other one, and the shortest-path demonstrator climbs (or comes
/// down) the stairs to succeed on every episode.
#[test]
fn episodes_cross_storeys_and_shortest_paths_climb_the_stairs() {
    let scene = generate_home(
        &HomeParams {
            rooms: 5,
            storeys: 2,
            ..HomeParams::default()
        },
        4,
    )
    .unwrap();
    let upper = scene.levels[1].floor_y;
    let ctx = SceneContext::new(scene, &blind()).unwrap();
    let mut rng = Pcg64Mcg::new(7);
    let mut dataset = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/two_storeys.glb",
        40,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    dataset.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&ctx, blind()).unwrap();
    let storey = |y: f32| usize::from(y > upper - 0.5);
    let (mut starts, mut crossings) = ([0; 2], 0);
    for e in &dataset.episodes {
        let (start, _) = e.start().unwrap();
        starts[storey(start.y)] += 1;
        let goals: Vec<usize> = e
            .goals
            .iter()
            .flat_map(|g| g.view_points.iter())
            .map(|v| storey(v.agent_state.position[1]))
            .collect();
        let demo = shortest_path_demo(&mut env, e).unwrap();
        assert_eq!(demo.metrics.success, 1.0, "episode {}", e.episode_id);
        if goals.iter().all(|&g| g != storey(start.y)) {
            crossings += 1;
            // The agent ended on the other storey: it took the stairs.
            let end = demo
                .episode
                .reference_replay
                .as_ref()
                .unwrap()
                .last()
                .unwrap();
            let y = end.agent_state.as_ref().unwrap().position[1];
            assert_ne!(storey(y), storey(start.y), "episode {}", e.episode_id);
        }
    }
    assert!(
        starts[0] > 5 && starts[1] > 5,
        "starts per storey {starts:?}"
    );
    assert!(crossings > 0, "no episode needs the stairs");
}

#[test]
fn env_observations_lifecycle_and_bad_actions() {
    let ctx = context(1, 6);
    let params = ObjectNavGenParams::default();
    let mut rng = Pcg64Mcg::new(9);
    let mut d =
        objectnav_dataset(&ctx.scene, &ctx.nav, "homeseek/h.glb", 2, &params, &mut rng).unwrap();
    d.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&ctx, TaskConfig::objectnav().with_resolution(64, 48)).unwrap();
    assert!(matches!(
        env.step(Action::MoveForward),
        Err(TaskError::Lifecycle(_))
    ));
    let obs = env.reset(&d.episodes[0]).unwrap();
    assert_eq!(obs.size, [64, 48]);
    assert_eq!(obs.rgb.as_ref().unwrap().len(), 64 * 48);
    let depth = obs.depth.as_ref().unwrap();
    assert!(depth.iter().all(|v| (0.0..=1.0).contains(v)));
    assert!(obs.semantic.is_none());
    assert_eq!(obs.gps, [0.0, 0.0]);
    assert_eq!(obs.compass, 0.0);
    assert_eq!(obs.previous_action, None);
    let (cat, id) = d
        .category_of(&d.episodes[0], &homeseek_geometry::MP3D_OBJECTNAV)
        .unwrap();
    assert_eq!(obs.objectgoal, id, "{}", cat.name());
    // GRAB_RELEASE (id 6) is not an ObjectNav action.
    let err = env.step_id(6).unwrap_err();
    assert!(err.to_string().contains("id 6"), "{err}");
    // A left turn reads +30° on the compass; the GPS does not move.
    let r = env.step_id(2).unwrap();
    assert!((r.observations.compass - 30f32.to_radians()).abs() < 1e-5);
    assert_eq!(r.observations.previous_action, Some(2));
    // Looks change only the camera.
    let before = env.pose().unwrap();
    env.step(Action::LookDown).unwrap();
    let after = env.pose().unwrap();
    assert_eq!(before.position, after.position);
    assert!((after.tilt + 30f32.to_radians()).abs() < 1e-6);
    // A sensor mounted 0.3 m ahead sees a different picture from the same pose.
    let mut ahead = TaskConfig::objectnav().with_resolution(64, 48);
    ahead.sensor.offset = [0.0, -0.3];
    let mut env2 = ObjectNavEnv::new(&ctx, ahead).unwrap();
    let centred = env2.reset(&d.episodes[0]).unwrap();
    assert_ne!(centred.depth, obs.depth, "the offset moves the camera");
    assert_eq!(centred.gps, obs.gps, "but not the agent");
    // STOP ends it; another step is an error.
    let r = env.step(Action::Stop).unwrap();
    assert!(r.done);
    assert!(matches!(
        env.step(Action::TurnLeft),
        Err(TaskError::Lifecycle(_))
    ));
    // The step limit ends an episode without STOP: success 0.
    let mut cfg = TaskConfig::objectnav();
    cfg.sensor.rgb = false;
    cfg.sensor.depth = false;
    cfg.max_steps = 3;
    let mut env = ObjectNavEnv::new(&ctx, cfg).unwrap();
    env.reset(&d.episodes[1]).unwrap();
    env.step(Action::TurnLeft).unwrap();
    env.step(Action::TurnLeft).unwrap();
    let r = env.step(Action::TurnLeft).unwrap();
    assert!(r.done && r.metrics.success == 0.0);
    assert!(r.metrics.locobot_seconds > 17.0);
}

#[test]
fn replaying_a_demonstration_matches_and_a_tampered_one_diverges() {
    let ctx = context(2, 6);
    let mut rng = Pcg64Mcg::new(4);
    let params = ObjectNavGenParams::default();
    let mut d =
        objectnav_dataset(&ctx.scene, &ctx.nav, "homeseek/h.glb", 3, &params, &mut rng).unwrap();
    d.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&ctx, blind()).unwrap();
    let demo = shortest_path_demo(&mut env, &d.episodes[0]).unwrap();
    let report = replay(&mut env, &demo.episode, 1e-4).unwrap();
    assert_eq!(report.first_divergence, None);
    assert_eq!(report.metrics.success, 1.0);
    assert_eq!(report.unplayed, 0);
    // Swap the first forward move for a turn: the poses part at that step.
    let mut tampered = demo.episode.clone();
    let steps = tampered.reference_replay.as_mut().unwrap();
    let k = steps
        .iter()
        .position(|s| s.action == "MOVE_FORWARD")
        .unwrap();
    steps[k].action = "TURN_LEFT".into();
    let report = replay(&mut env, &tampered, 1e-4).unwrap();
    assert_eq!(report.first_divergence.unwrap().step, k);
    // An unknown action names itself and its step.
    replay_mut(&mut tampered, k, "JUMP");
    let err = replay(&mut env, &tampered, 1e-4).unwrap_err();
    assert!(
        err.to_string().contains("JUMP") && err.to_string().contains(&format!("step {k}")),
        "{err}"
    );
}

fn replay_mut(e: &mut ObjectNavEpisode, k: usize, action: &str) {
    e.reference_replay.as_mut().unwrap()[k].action = action.into();
}

#[test]
fn demonstrations_give_aligned_labels_and_inflection_weights() {
    let ctx = context(3, 5);
    let mut rng = Pcg64Mcg::new(8);
    let params = ObjectNavGenParams::default();
    let mut d =
        objectnav_dataset(&ctx.scene, &ctx.nav, "homeseek/h.glb", 4, &params, &mut rng).unwrap();
    d.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&ctx, blind()).unwrap();
    let mut all = Vec::new();
    for e in &d.episodes {
        let demo = shortest_path_demo(&mut env, e).unwrap();
        let replay = demo.episode.reference_replay.unwrap();
        let labels = replay_labels(TaskKind::ObjectNav, &replay).unwrap();
        assert_eq!(labels.len(), replay.len() - 1);
        assert_eq!(*labels.last().unwrap(), 0, "the last label is STOP");
        all.push(labels);
    }
    let coef = inflection_coefficient(&all).unwrap();
    let actions: usize = all.iter().map(Vec::len).sum();
    let inflections: usize = all
        .iter()
        .map(|t| 1 + t.windows(2).filter(|w| w[0] != w[1]).count())
        .sum();
    assert_eq!(coef, actions as f64 / inflections as f64, "kept as a float");
    for labels in all {
        let s = training_sequence(labels.clone(), coef);
        for t in 0..labels.len() {
            let change = t > 0 && labels[t] != labels[t - 1];
            assert_eq!(
                s.weights[t],
                if change { coef as f32 } else { 1.0 },
                "step {t}"
            );
        }
    }
    assert_eq!(inflection_coefficient(&[]), None);
}

#[test]
fn without_behaviour_metrics_the_motion_and_habitats_measures_are_the_same() {
    let ctx = context(3, 6);
    let mut rng = Pcg64Mcg::new(7);
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/h.glb",
        6,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    d.resolve_goals().unwrap();
    let mut lean = blind();
    lean.behaviour_metrics = false;
    let mut full_env = ObjectNavEnv::new(&ctx, blind()).unwrap();
    let mut lean_env = ObjectNavEnv::new(&ctx, lean).unwrap();
    let explorer = Explorer::default();
    for e in &d.episodes {
        let demo = explorer.demonstrate(&mut full_env, e).unwrap();
        let labels = replay_labels(
            TaskKind::ObjectNav,
            demo.episode.reference_replay.as_ref().unwrap(),
        )
        .unwrap();
        full_env.reset(e).unwrap();
        lean_env.reset(e).unwrap();
        for &a in &labels {
            let (f, l) = (full_env.step_id(a).unwrap(), lean_env.step_id(a).unwrap());
            assert_eq!(full_env.pose(), lean_env.pose());
            assert_eq!(f.collided, l.collided);
            let (fm, lm) = (&f.metrics, &l.metrics);
            assert_eq!(
                (
                    fm.distance_to_goal,
                    fm.success,
                    fm.spl,
                    fm.soft_spl,
                    fm.collisions,
                    fm.steps
                ),
                (
                    lm.distance_to_goal,
                    lm.success,
                    lm.spl,
                    lm.soft_spl,
                    lm.collisions,
                    lm.steps
                )
            );
            if f.done {
                break;
            }
        }
        let lm = lean_env.metrics().unwrap();
        assert_eq!(
            (lm.sight_coverage, lm.peeks, lm.panoramic_turns),
            (0.0, 0, 0),
            "off means not kept"
        );
        assert!(full_env.metrics().unwrap().sight_coverage > 0.0);
    }
}

#[test]
fn difficulty_measures_agree_with_their_oracles() {
    let ctx = context(6, 7);
    let scene_id = format!("homeseek/{}.glb", ctx.scene.name);
    let mut rng = Pcg64Mcg::new(61);
    let params = ObjectNavGenParams::default();
    let mut dataset =
        objectnav_dataset(&ctx.scene, &ctx.nav, &scene_id, 20, &params, &mut rng).unwrap();
    dataset.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&ctx, blind()).unwrap();
    let sighting = Explorer::default();
    let mut seen_at_start = 0;
    for e in &dataset.episodes {
        let d = Difficulty::measure(&mut env, e, &sighting).unwrap();
        // The generator's geodesic, and every instance of the category.
        let g = e.info.as_ref().unwrap().geodesic_distance.unwrap();
        assert!(
            (d.geodesic_distance - g).abs() < 1e-3,
            "{} vs {g}",
            d.geodesic_distance
        );
        let (category, _) = ObjectNavDataset::default()
            .category_of(e, &homeseek_geometry::MP3D_OBJECTNAV)
            .unwrap();
        let instances = ctx
            .scene
            .objects
            .iter()
            .filter(|o| o.category == category)
            .count();
        assert_eq!(d.goal_instances, instances, "{}", e.episode_id);
        assert!(d.success_zone_share > 0.0 && d.success_zone_share < 0.5);
        seen_at_start += usize::from(d.visible_from_start);

        // Started at an instance's best view point, facing it, the goal is in
        // sight, no distance away, and in the start's room when the view
        // point lies in the instance's room.
        let goal = &e.goals[0];
        let vp = &goal.view_points[0];
        let mut near = e.clone();
        near.start_position = vp.agent_state.position;
        near.start_rotation = vp.agent_state.rotation;
        let d = Difficulty::measure(&mut env, &near, &sighting).unwrap();
        assert!(d.geodesic_distance < 0.1, "{}", d.geodesic_distance);
        if vp.iou >= 0.5 {
            assert!(
                d.visible_from_start,
                "{}: view point of iou {}",
                e.episode_id, vp.iou
            );
        }
        let p = Point3::from(vp.agent_state.position);
        let room = ctx
            .scene
            .room_at(&Point3::new(p.x, p.y + 0.1, p.z))
            .map(|r| r.id);
        let object = ctx
            .scene
            .objects
            .iter()
            .find(|o| o.instance_id.get() == goal.object_id.get())
            .unwrap();
        if room.is_some() && room == object.room {
            assert!(d.goal_in_start_room, "{}", e.episode_id);
        }
    }
    println!("{seen_at_start} of 20 starts see a goal on a full turn");
    // Goals without view points resolved are an error naming the episode.
    let mut bare = dataset.episodes[0].clone();
    bare.goals.clear();
    let err = Difficulty::measure(&mut env, &bare, &sighting).unwrap_err();
    assert!(err.to_string().contains(&bare.episode_id), "{err}");
}

#[test]
fn the_random_walker_steers_to_a_goal_in_view_and_is_deterministic() {
    let mut seeing = TaskConfig::objectnav().with_resolution(32, 32);
    seeing.sensor.semantic = true;
    let scene = generate_home(
        &HomeParams {
            rooms: 5,
            ..HomeParams::default()
        },
        8,
    )
    .unwrap();
    let ctx = SceneContext::new(scene, &seeing).unwrap();
    let scene_id = format!("homeseek/{}.glb", ctx.scene.name);
    let mut rng = Pcg64Mcg::new(81);
    let params = ObjectNavGenParams::default();
    let mut dataset =
        objectnav_dataset(&ctx.scene, &ctx.nav, &scene_id, 12, &params, &mut rng).unwrap();
    dataset.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&ctx, seeing.clone()).unwrap();
    let walker = RandomWalker::default();
    let (mut near_successes, mut tried) = (0, 0);
    for e in &dataset.episodes {
        // The same episode plays the same way twice.
        let a = walker.play(&mut env, e).unwrap();
        let b = walker.play(&mut env, e).unwrap();
        assert_eq!(a.episode.reference_replay, b.episode.reference_replay);
        assert!(a.metrics.steps >= 1 && a.metrics.steps <= 500);
        // Started at a well-seen view point, facing the goal, it sees the
        // goal and stops there or after a few steps toward it.
        let vp = &e.goals[0].view_points[0];
        if vp.iou < 0.5 {
            continue;
        }
        let mut near = e.clone();
        near.start_position = vp.agent_state.position;
        near.start_rotation = vp.agent_state.rotation;
        tried += 1;
        near_successes += usize::from(walker.play(&mut env, &near).unwrap().metrics.success == 1.0);
    }
    assert!(tried >= 4, "{tried} well-seen view points");
    assert!(
        near_successes * 4 >= tried * 3,
        "{near_successes} of {tried} starts facing a goal succeed"
    );
    // Without the semantic sensor it cannot see the mask: an error saying so.
    let mut env = ObjectNavEnv::new(&ctx, blind()).unwrap();
    let err = walker.play(&mut env, &dataset.episodes[0]).unwrap_err();
    assert!(err.to_string().contains("semantic"), "{err}");
}
