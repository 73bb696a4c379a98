//! Pick-and-Place end to end: episodes, the env's rules, the demonstrator.

use homeseek_geometry::InstanceId;
use homeseek_geometry::math::{Point3, Pose, Vector3};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_tasks::*;
use rand_pcg::Pcg64Mcg;

fn blind() -> TaskConfig {
    let mut c = TaskConfig::pickplace();
    c.sensor.rgb = false;
    c.sensor.depth = false;
    c
}

fn setup(seed: u64, count: usize) -> (SceneContext, PickPlaceDataset) {
    let scene = generate_home(&HomeParams::default(), seed).unwrap();
    let ctx = SceneContext::new(scene, &blind()).unwrap();
    let mut rng = Pcg64Mcg::new(seed as u128);
    let d = pickplace_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/h.glb",
        count,
        &PickPlaceGenParams::default(),
        &mut rng,
    )
    .unwrap();
    (ctx, d)
}

#[test]
fn generated_episodes_follow_the_rules() {
    let (ctx, d) = setup(4, 20);
    assert_eq!(d.episodes.len(), 20);
    for e in &d.episodes {
        let o = ctx.scene.object(e.object().unwrap().object_id).unwrap();
        let r = ctx.scene.object(e.receptacle().unwrap().object_id).unwrap();
        assert!(o.pickable && r.receptacle && !r.surfaces.is_empty());
        assert_ne!(o.support, homeseek_geometry::Support::Object(r.instance_id));
        let snap = |p: Point3| ctx.nav.snap_point(&p).unwrap().unwrap();
        let between = ctx
            .nav
            .find_path(&snap(o.aabb.center()), &snap(r.aabb.center()))
            .unwrap()
            .unwrap();
        assert!((2.0..=30.0).contains(&between.length), "{}", between.length);
        let start = Point3::from(e.start_position);
        assert!(ctx.nav.island_radius_at(&start).unwrap() >= 1.5);
        let text = &e.instruction.instruction_text;
        assert_eq!(text, &instruction_text(o.category, r.category));
        assert!(text.starts_with("place the "));
        assert_eq!(e.instruction.instruction_tokens, instruction_tokens(text));
        assert_eq!(e.instruction.instruction_tokens.len(), INSTRUCTION_TOKENS);
    }
    // The json.gz round trip.
    let back = PickPlaceDataset::from_json_gz(&d.to_json_gz(), "pp").unwrap();
    assert_eq!(back, d);
    assert!(PickPlaceDataset::from_json_gz(b"[1, 2]", "bad.json").is_err());
}

#[test]
fn shortest_path_demos_pick_and_place() {
    let (mut n, mut ok) = (0, 0);
    for seed in [1u64, 2, 3] {
        let (ctx, d) = setup(seed, 8);
        let mut env = PickPlaceEnv::new(&ctx, blind()).unwrap();
        for e in &d.episodes {
            n += 1;
            let Ok(demo) = pickplace_shortest_path_demo(&mut env, e) else {
                continue;
            };
            if demo.metrics.success < 0.5 {
                continue;
            }
            ok += 1;
            let m = &demo.metrics;
            assert!(m.grabbed && !m.holding && m.object_to_receptacle <= 0.7);
            let replay = demo.episode.reference_replay.unwrap();
            assert_eq!(replay.first().unwrap().action, "STOP");
            assert_eq!(replay.last().unwrap().action, "STOP");
            let grabs = replay.iter().filter(|s| s.action == "GRAB_RELEASE").count();
            assert_eq!(grabs, 2, "one grab, one release");
            assert!(replay.iter().all(|s| s.object_states.is_some()));
            // Where physics left it: on the receptacle's surface.
            let r = ctx.scene.object(e.receptacle().unwrap().object_id).unwrap();
            let top = r.surfaces.iter().map(|s| s.height()).fold(0.0, f32::max);
            let o = env
                .world()
                .unwrap()
                .object(e.object().unwrap().object_id)
                .unwrap();
            assert!(o.pose.translation.vector.y > top, "{o:?}");
        }
    }
    println!("pick-and-place shortest paths: {ok}/{n} succeeded");
    assert!(ok * 10 >= n * 9, "{ok}/{n}");
}

#[test]
fn env_rules_and_bad_input() {
    let (ctx, d) = setup(2, 2);
    let mut env = PickPlaceEnv::new(&ctx, TaskConfig::pickplace().with_resolution(32, 24)).unwrap();
    assert!(matches!(
        env.step(Action::NoOp),
        Err(TaskError::Lifecycle(_))
    ));
    let e = &d.episodes[0];
    let obs = env.reset(e).unwrap();
    assert_eq!(obs.instruction_tokens, e.instruction.instruction_tokens);
    assert_eq!(obs.rgb.as_ref().unwrap().len(), 32 * 24);
    assert!(env.step_id(9).unwrap_err().to_string().contains("id 9"));
    // MOVE_BACKWARD exists here; a 5° turn reads 5° on the compass.
    let r = env.step(Action::TurnLeft).unwrap();
    assert!((r.observations.compass - 5f32.to_radians()).abs() < 1e-5);
    assert_eq!(r.observations.previous_action, Some(2));
    // Physics ticks on every action: a box dropped in front of the agent falls.
    let pose = env.pose().unwrap();
    let ahead = pose.position + pose.rotation() * Vector3::new(0.0, 0.0, -0.3);
    let spec = homeseek_physics::ObjectSpec::cuboid(
        InstanceId(9000),
        homeseek_geometry::ObjectCategory::Box,
        Vector3::new(0.15, 0.3, 0.15),
        Pose::from_parts(
            (ahead.coords + Vector3::new(0.0, 0.35, 0.0)).into(),
            Default::default(),
        ),
    );
    env.world_mut().unwrap().spawn(spec).unwrap();
    let y0 = env
        .world()
        .unwrap()
        .object(InstanceId(9000))
        .unwrap()
        .pose
        .translation
        .vector
        .y;
    env.step(Action::NoOp).unwrap();
    env.step(Action::NoOp).unwrap();
    let y1 = env
        .world()
        .unwrap()
        .object(InstanceId(9000))
        .unwrap()
        .pose
        .translation
        .vector
        .y;
    assert!(y1 < y0, "{y0} -> {y1}");
    for _ in 0..20 {
        env.step(Action::NoOp).unwrap();
    }
    // The box blocks the move: skipped and reported as a collision.
    let before = env.pose().unwrap().position;
    let r = env.step(Action::MoveForward).unwrap();
    let r2 = env.step(Action::MoveForward).unwrap();
    assert!(
        r.collided || r2.collided,
        "the box 30 cm ahead blocks the 0.18 m cylinder"
    );
    let moved = (env.pose().unwrap().position - before).norm();
    assert!(moved <= 0.151, "moved {moved}");
    // STOP without the task done: no success.
    let r = env.step(Action::Stop).unwrap();
    assert!(r.done && r.metrics.success == 0.0 && !r.metrics.grabbed);
    assert!(env.step(Action::NoOp).is_err());
    // An episode naming an object the scene lacks.
    let mut bad = e.clone();
    bad.objects[0].object_id = InstanceId(123_456);
    let err = env.reset(&bad).unwrap_err();
    assert!(err.to_string().contains("123456"), "{err}");
    let mut bad = e.clone();
    bad.start_position[0] = f32::NAN;
    assert!(env.reset(&bad).is_err());
}

/// The Habitat-Web coverage a Pick-and-Place episode reports is Habitat's
/// map of the start's storey, with no goals drawn, revealed from every pose
/// the agent took: an oracle driven beside the env from its poses alone.
#[test]
fn habitat_web_coverage_follows_every_pose_on_the_starts_map() {
    let (ctx, d) = setup(3, 2);
    let mut env = PickPlaceEnv::new(&ctx, blind()).unwrap();
    let mut lean = blind();
    lean.behaviour_metrics = false;
    let mut lean_env = PickPlaceEnv::new(&ctx, lean).unwrap();
    let actions = [
        Action::MoveForward,
        Action::MoveForward,
        Action::TurnLeft,
        Action::MoveForward,
        Action::MoveBackward,
        Action::TurnRight,
        Action::NoOp,
    ];
    for e in &d.episodes {
        env.reset(e).unwrap();
        lean_env.reset(e).unwrap();
        let at = |env: &PickPlaceEnv<'_>| {
            let pose = env.pose().unwrap();
            StepInfo::at_rest(pose.position, pose.yaw)
        };
        let start = at(&env);
        let map = HabitatMap::new(&ctx.nav, start.position.y).unwrap();
        let mut oracle = HabitatSightCoverage::new(map, HabitatDrawing::default());
        oracle.reset(&start);
        let mut last = 0.0;
        for (k, a) in actions.iter().cycle().take(120).enumerate() {
            let m = env.step(*a).unwrap().metrics;
            oracle.update(&at(&env));
            assert_eq!(m.habitat_sight_coverage, oracle.value(), "step {k}");
            assert_eq!(m.habitat_occupancy_coverage, oracle.occupancy(), "step {k}");
            assert!((0.0..=1.0).contains(&m.habitat_sight_coverage));
            assert!(m.habitat_sight_coverage >= last, "sight never shrinks");
            last = m.habitat_sight_coverage;
            // Off, they read 0 and change nothing else.
            let off = lean_env.step(*a).unwrap().metrics;
            assert_eq!(
                (off.habitat_sight_coverage, off.habitat_occupancy_coverage),
                (0.0, 0.0)
            );
            assert_eq!(
                (off.sight_coverage, off.steps, off.path_length),
                (m.sight_coverage, m.steps, m.path_length)
            );
        }
        let m = env.metrics().unwrap();
        assert!(
            m.habitat_sight_coverage > 0.0 && m.habitat_occupancy_coverage > 0.0,
            "{m:?}"
        );
    }
}

#[test]
fn replaying_a_pickplace_demo_reproduces_every_object_pose() {
    let (ctx, d) = setup(2, 3);
    let mut env = PickPlaceEnv::new(&ctx, blind()).unwrap();
    let demo = d
        .episodes
        .iter()
        .find_map(|e| pickplace_shortest_path_demo(&mut env, e).ok())
        .expect("a demonstration");
    // Headings go through an [x, y, z, w] quaternion in the file (1e-6 rad of
    // round-off); object positions must come back exactly.
    let report = replay(&mut env, &demo.episode, 1e-5).unwrap();
    assert_eq!(report.first_divergence, None);
    assert_eq!(
        report.max_object_error, 0.0,
        "bit-identical object positions"
    );
    assert_eq!(report.metrics, demo.metrics);
    // Drop the release: the object never reaches the receptacle.
    let mut tampered = demo.episode.clone();
    let steps = tampered.reference_replay.as_mut().unwrap();
    let k = steps
        .iter()
        .rposition(|s| s.action == "GRAB_RELEASE")
        .unwrap();
    steps[k].action = "NO_OP".into();
    let report = replay(&mut env, &tampered, 1e-3).unwrap();
    let div = report.first_divergence.unwrap();
    assert_eq!(div.step, k, "{div:?}");
    assert!(div.object_error > 0.05);
    assert_eq!(report.metrics.success, 0.0);
}

/// Frames come from a rasterizer kept between steps and rebuilt only when
/// an object moved: every frame of a demonstration (grab, carry, release,
/// settle) must equal a fresh render of the scene as physics has it then.
#[test]
fn frames_show_the_objects_where_physics_has_them() {
    let (ctx, d) = setup(4, 8);
    let mut blind_env = PickPlaceEnv::new(&ctx, blind()).unwrap();
    let demo = d
        .episodes
        .iter()
        .find_map(|e| {
            pickplace_shortest_path_demo(&mut blind_env, e)
                .ok()
                .filter(|d| d.metrics.success > 0.5)
        })
        .expect("a successful demonstration");
    let labels = replay_labels(
        TaskKind::PickPlace,
        demo.episode.reference_replay.as_ref().unwrap(),
    )
    .unwrap();
    let mut config = TaskConfig::pickplace().with_resolution(48, 36);
    config.sensor.semantic = true;
    let mut env = PickPlaceEnv::new(&ctx, config.clone()).unwrap();
    let scene = &ctx.scene;
    // The oracle: static triangles, then each pickable object's triangles
    // moved by its displacement unless held, rendered from scratch.
    let fresh = |env: &PickPlaceEnv<'_>| {
        let world = env.world().unwrap();
        let pickable: Vec<_> = scene.objects.iter().filter(|o| o.pickable).collect();
        let owned = |t: usize| pickable.iter().any(|o| o.triangles.contains(&t));
        let mut mesh = scene
            .mesh
            .subset((0..scene.mesh.num_triangles()).filter(|&t| !owned(t)));
        for o in world.objects().iter().filter(|o| !o.held) {
            let Some(obj) = pickable.iter().find(|p| p.instance_id == o.instance_id) else {
                continue;
            };
            let mut m = scene.mesh.subset(obj.triangles.clone());
            m.transform(&o.displacement());
            mesh.append(&m);
        }
        let pose = env.pose().unwrap();
        let s = &config.sensor;
        let camera = homeseek_render::Camera::from_agent(
            s.width,
            s.height,
            s.hfov_deg,
            s.camera_base(&pose),
            pose.yaw,
            pose.tilt,
            s.sensor_height,
        )
        .unwrap();
        homeseek_render::Rasterizer::new(&mesh).render(&camera)
    };
    let mut obs = env.reset(&demo.episode).unwrap();
    let mut moved_frames = 0;
    for (k, &a) in labels.iter().enumerate() {
        let want = fresh(&env);
        let differ = |a: &[u32], b: &[u32]| a.iter().zip(b).filter(|(x, y)| x != y).count();
        let semantic = obs.semantic.as_deref().unwrap();
        assert_eq!(semantic.len(), want.semantic.len());
        let n = differ(semantic, &want.semantic);
        assert_eq!(n, 0, "step {k}: {n} semantic pixels differ");
        assert!(obs.rgb.as_ref() == Some(&want.rgb), "step {k}: RGB differs");
        if env
            .world()
            .unwrap()
            .objects()
            .iter()
            .any(|o| !o.sleeping || o.held)
        {
            moved_frames += 1;
        }
        if k + 1 < labels.len() {
            obs = env.step_id(a).unwrap().observations;
        }
    }
    assert!(moved_frames > 0, "the object never moved");
}

fn setup_with(
    seed: u64,
    count: usize,
    params: &PickPlaceGenParams,
) -> (SceneContext, PickPlaceDataset) {
    let scene = generate_home(&HomeParams::default(), seed).unwrap();
    let ctx = SceneContext::new(scene, &blind()).unwrap();
    let mut rng = Pcg64Mcg::new(seed as u128 + 99);
    let d = pickplace_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/h.glb",
        count,
        params,
        &mut rng,
    )
    .unwrap();
    (ctx, d)
}

/// The human-like explorer on 24 episodes with randomised objects: it
/// succeeds on at least 85% (the paper's people 86.3%), takes longer and
/// sees more than the shortest paths, and uses every one of the nine
/// actions, MOVE_BACKWARD and NO_OP included.
#[test]
fn the_explorer_succeeds_like_people() {
    let params = PickPlaceGenParams {
        instructions: InstructionSet::Seen,
        randomize_object: true,
        ..PickPlaceGenParams::default()
    };
    let explorer = PickPlaceExplorer::default();
    let (mut n, mut ok) = (0, 0);
    let (mut ex_steps, mut sp_steps, mut ex_sc, mut sp_sc) = (0u32, 0u32, 0.0, 0.0);
    let (mut ex_oc, mut sp_oc) = (0.0, 0.0);
    let mut used = std::collections::BTreeSet::new();
    for seed in [1u64, 2, 3, 4] {
        let (ctx, d) = setup_with(seed, 6, &params);
        let mut env = PickPlaceEnv::new(&ctx, blind()).unwrap();
        for e in &d.episodes {
            let sp = pickplace_shortest_path_demo(&mut env, e);
            let ex = explorer.demonstrate(&mut env, e).unwrap();
            n += 1;
            let m = &ex.metrics;
            if m.success > 0.5 {
                ok += 1;
                // Success implies every phase.
                assert!(
                    m.found && m.grabbed && m.reached_receptacle && m.placed,
                    "{m:?}"
                );
            }
            for s in ex.episode.reference_replay.as_ref().unwrap() {
                used.insert(s.action.clone());
            }
            if let Ok(sp) = sp {
                ex_steps += m.steps;
                sp_steps += sp.metrics.steps;
                ex_sc += m.sight_coverage;
                sp_sc += sp.metrics.sight_coverage;
                ex_oc += m.occupancy_coverage;
                sp_oc += sp.metrics.occupancy_coverage;
            }
        }
    }
    println!(
        "explorer {ok}/{n} succeeded; steps {ex_steps} vs the shortest paths' {sp_steps}; \
         sight coverage {ex_sc:.2} vs {sp_sc:.2}; occupancy coverage {ex_oc:.2} vs {sp_oc:.2}; \
         actions used {used:?}"
    );
    assert!(ok * 100 >= n * 85, "{ok}/{n}");
    assert!(ex_steps > 2 * sp_steps && ex_sc > sp_sc);
    assert_eq!(used.len(), 9, "{used:?}");
}

#[test]
fn held_out_pairs_are_compositional_and_splits_disjoint() {
    use homeseek_geometry::ObjectCategory;
    use std::collections::BTreeSet;
    // The categories the generator makes: pickables and receptacles with surfaces.
    let (mut objects, mut receptacles) = (BTreeSet::new(), BTreeSet::new());
    for seed in 0..12u64 {
        let scene = generate_home(&HomeParams::default(), seed).unwrap();
        for o in &scene.objects {
            if o.pickable {
                objects.insert(o.category);
            } else if o.receptacle && !o.surfaces.is_empty() {
                receptacles.insert(o.category);
            }
        }
    }
    assert!(
        objects.len() >= 6 && receptacles.len() >= 4,
        "{objects:?} {receptacles:?}"
    );
    let held: Vec<(ObjectCategory, ObjectCategory)> = objects
        .iter()
        .flat_map(|&o| receptacles.iter().map(move |&r| (o, r)))
        .filter(|&(o, r)| held_out_pair(o, r))
        .collect();
    assert!(!held.is_empty());
    // Each category of a held-out pair appears on its own in training pairs.
    for &(o, r) in &held {
        assert!(receptacles.iter().any(|&x| !held_out_pair(o, x)), "{o:?}");
        assert!(objects.iter().any(|&x| !held_out_pair(x, r)), "{r:?}");
    }
    // Held-out phrasings are the last ones; the template is not among them.
    assert!(!held_out_phrasing(0) && held_out_phrasing(PHRASINGS.len() - 1));
    assert_eq!(
        (0..PHRASINGS.len())
            .filter(|&k| held_out_phrasing(k))
            .count(),
        HELD_OUT_PHRASINGS
    );
    // Every word of every phrasing has a token (none is <unk>).
    for k in 0..PHRASINGS.len() {
        let text = instruction_text_with(ObjectCategory::Mug, ObjectCategory::Counter, k);
        assert!(!instruction_tokens(&text).contains(&1), "{text}");
    }
    // Generated datasets keep to their set.
    for (set, unseen) in [
        (InstructionSet::Seen, false),
        (InstructionSet::Unseen, true),
    ] {
        let params = PickPlaceGenParams {
            instructions: set,
            randomize_object: true,
            ..PickPlaceGenParams::default()
        };
        let (ctx, d) = setup_with(5, 12, &params);
        for e in &d.episodes {
            let o = ctx
                .scene
                .object(e.object().unwrap().object_id)
                .unwrap()
                .category;
            let r = ctx
                .scene
                .object(e.receptacle().unwrap().object_id)
                .unwrap()
                .category;
            let k = e.extra["info"]["phrasing"].as_u64().unwrap() as usize;
            assert_eq!(held_out_pair(o, r), unseen);
            assert_eq!(held_out_phrasing(k), unseen);
            assert_eq!(
                e.instruction.instruction_text,
                instruction_text_with(o, r, k)
            );
        }
    }
}

#[test]
fn randomised_objects_start_where_the_episode_says() {
    let params = PickPlaceGenParams {
        instructions: InstructionSet::Seen,
        randomize_object: true,
        ..PickPlaceGenParams::default()
    };
    let (ctx, d) = setup_with(6, 10, &params);
    let mut env = PickPlaceEnv::new(&ctx, blind()).unwrap();
    let mut moved = 0;
    for e in &d.episodes {
        let o = e.object().unwrap();
        let home = ctx.scene.object(o.object_id).unwrap();
        env.reset(e).unwrap();
        let now = env.world().unwrap().object(o.object_id).unwrap();
        let t = now.pose.translation.vector;
        assert!((Vector3::from(o.position) - t).norm() < 1e-5, "{e:?}");
        if (t - home.obb.center.coords).norm() > 0.05 {
            moved += 1;
        }
        // It rests on a receptacle other than the episode's: on some
        // surface, not in the air and not sunk.
        let moved_box = env.object_now(o.object_id).unwrap().aabb;
        let on = ctx.scene.objects.iter().any(|h| {
            h.instance_id != e.receptacle().unwrap().object_id
                && h.surfaces.iter().any(|s| {
                    (moved_box.min.y - s.height()).abs() < 0.01
                        && moved_box.center().x > s.aabb.min.x
                        && moved_box.center().x < s.aabb.max.x
                        && moved_box.center().z > s.aabb.min.z
                        && moved_box.center().z < s.aabb.max.z
                })
        });
        assert!(on, "episode {}: {moved_box:?}", e.episode_id);
    }
    assert!(moved >= 8, "{moved} of 10 moved");
    // A start inside a wall or a NaN is refused, naming the episode.
    let mut bad = d.episodes[0].clone();
    bad.objects[0].position = [f32::NAN, 0.0, 0.0];
    let err = env.reset(&bad).unwrap_err().to_string();
    assert!(
        err.contains("episode 0") && err.contains("not finite"),
        "{err}"
    );
    let mut sunk = d.episodes[0].clone();
    sunk.objects[0].position[1] = -0.5;
    let err = env.reset(&sunk).unwrap_err().to_string();
    assert!(err.contains("nothing is under it"), "{err}");
    // Inside the receptacle's furniture.
    let mut inside = d.episodes[0].clone();
    let r = ctx
        .scene
        .object(inside.receptacle().unwrap().object_id)
        .unwrap();
    inside.objects[0].position = r.obb.center.into();
    let err = env.reset(&inside).unwrap_err().to_string();
    assert!(
        err.contains("cannot start there") && err.contains("inside"),
        "{err}"
    );
}

/// Homes of two storeys: episodes are generated over both storeys, some
/// carry the object from one storey to the other, and the shortest-path
/// demonstrator climbs the stairs with it and places it. The explorer
/// goes up or down a flight it has seen when that is nearer than its
/// frontiers, until it has stood on the storey beyond (15 of 24 succeed, 7
/// of 13 across).
#[test]
fn pick_and_place_crosses_storeys() {
    let params = HomeParams {
        rooms: 5,
        storeys: 2,
        ..HomeParams::default()
    };
    let explorer = PickPlaceExplorer::default();
    let (mut n, mut across, mut sp_ok, mut sp_across, mut ex_ok, mut ex_across) =
        (0, 0, 0, 0, 0, 0);
    let mut starts = [0; 2];
    for seed in [3u64, 4, 5] {
        let scene = generate_home(&params, seed).unwrap();
        let ctx = SceneContext::new(scene, &blind()).unwrap();
        let up = ctx.scene.levels[1].floor_y;
        let storey = |y: f32| usize::from(y >= up - 0.5);
        let mut rng = Pcg64Mcg::new(seed as u128 + 5);
        let d = pickplace_dataset(
            &ctx.scene,
            &ctx.nav,
            "homeseek/h.glb",
            8,
            &PickPlaceGenParams::default(),
            &mut rng,
        )
        .unwrap();
        let mut env = PickPlaceEnv::new(&ctx, blind()).unwrap();
        for e in &d.episodes {
            n += 1;
            starts[storey(e.start_position[1])] += 1;
            let o = ctx.scene.object(e.object().unwrap().object_id).unwrap();
            let r = ctx.scene.object(e.receptacle().unwrap().object_id).unwrap();
            let crosses = storey(o.aabb.min.y) != storey(r.aabb.min.y);
            across += usize::from(crosses);
            if let Ok(sp) = pickplace_shortest_path_demo(&mut env, e)
                && sp.metrics.success > 0.5
            {
                sp_ok += 1;
                sp_across += usize::from(crosses);
                // It ends where the receptacle is: on the receptacle's storey.
                let end = env.pose().unwrap().position;
                assert_eq!(storey(end.y), storey(r.aabb.min.y), "{}", e.episode_id);
            }
            let ex = explorer.demonstrate(&mut env, e).unwrap();
            ex_ok += usize::from(ex.metrics.success > 0.5);
            ex_across += usize::from(ex.metrics.success > 0.5 && crosses);
        }
    }
    println!(
        "{n} episodes ({starts:?} starting on each storey), {across} carrying the object to the \
         other storey: shortest paths succeed on {sp_ok} ({sp_across} across), the explorer on {ex_ok} \
         ({ex_across} across)"
    );
    assert!(starts[0] > 0 && starts[1] > 0, "{starts:?}");
    assert!(across >= 6, "{across} of {n} cross storeys");
    assert!(sp_ok * 100 >= n * 85, "{sp_ok}/{n}");
    assert!(sp_across * 100 >= across * 85, "{sp_across}/{across}");
    // The explorer finds the other storey by the flights it sees: it
    // succeeds on at least half the episodes, and on some that cross.
    assert!(
        ex_ok * 2 >= n && ex_across * 4 >= across,
        "{ex_ok}/{n}, {ex_across}/{across}"
    );
}
