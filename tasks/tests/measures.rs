//! Measures against hand-computed trajectories, GPS and compass against
//! worked examples, behaviour metrics on constructed trajectories.

use homeseek_geometry::math::{Point3, yaw_rotation};
use homeseek_geometry::{Aabb, math::Vector3};
use homeseek_tasks::*;

fn at(step: u32, action: Option<Action>, p: [f32; 3], d: f32, stop: bool) -> StepInfo {
    StepInfo {
        step,
        action,
        position: Point3::new(p[0], p[1], p[2]),
        yaw: 0.0,
        collided: false,
        stop_called: stop,
        distance_to_goal: d,
    }
}

#[test]
fn spl_success_and_soft_spl_on_a_hand_computed_trajectory() {
    // Start 2 m (geodesic) from the goal; walk 1 m forward, 1 m sideways
    // (a detour) and 1 m forward: L = 2, P = 3; STOP at d = 0.05.
    let mut success = Success::new(0.1);
    let mut spl = Spl::new(0.1);
    let mut soft = SoftSpl::default();
    let steps = [
        at(0, None, [0.0, 0.0, 0.0], 2.0, false),
        at(1, Some(Action::MoveForward), [0.0, 0.0, -1.0], 1.2, false),
        at(2, Some(Action::MoveForward), [1.0, 0.0, -1.0], 1.0, false),
        at(3, Some(Action::MoveForward), [1.0, 0.0, -2.0], 0.05, false),
        at(4, Some(Action::Stop), [1.0, 0.0, -2.0], 0.05, true),
    ];
    success.reset(&steps[0]);
    spl.reset(&steps[0]);
    soft.reset(&steps[0]);
    for s in &steps[1..4] {
        success.update(s);
        spl.update(s);
        soft.update(s);
        assert_eq!(success.value(), 0.0, "no STOP yet");
        assert_eq!(spl.value(), 0.0);
    }
    // SoftSPL needs no STOP: (1 − 0.05/2) · 2/max(2, 3).
    assert!((soft.value() - 0.975 * 2.0 / 3.0).abs() < 1e-6);
    success.update(&steps[4]);
    spl.update(&steps[4]);
    soft.update(&steps[4]);
    assert_eq!(success.value(), 1.0);
    assert!((spl.value() - 2.0 / 3.0).abs() < 1e-6, "{}", spl.value());
    assert!((spl.walked() - 3.0).abs() < 1e-6);
}

#[test]
fn success_is_strictly_below_the_threshold_and_needs_stop() {
    let mut s = Success::new(0.1);
    s.reset(&at(0, None, [0.0; 3], 0.1, false));
    s.update(&at(1, Some(Action::Stop), [0.0; 3], 0.1, true));
    assert_eq!(s.value(), 0.0, "0.1 is not < 0.1");
    s.update(&at(1, Some(Action::Stop), [0.0; 3], 0.0999, true));
    assert_eq!(s.value(), 1.0);
    s.update(&at(1, Some(Action::MoveForward), [0.0; 3], 0.0, false));
    assert_eq!(s.value(), 0.0, "at the goal without STOP");
}

#[test]
fn edge_cases_are_defined_not_nan() {
    // Zero start distance, no motion, STOP: Habitat divides 0 by 0; ours is 1.
    let mut spl = Spl::new(0.1);
    let mut soft = SoftSpl::default();
    let s0 = at(0, None, [0.0; 3], 0.0, false);
    spl.reset(&s0);
    soft.reset(&s0);
    let stop = at(1, Some(Action::Stop), [0.0; 3], 0.0, true);
    spl.update(&stop);
    soft.update(&stop);
    assert_eq!(spl.value(), 1.0);
    assert_eq!(soft.value(), 1.0);
    // Zero start distance but the agent wandered off and came back: 0 / max(0, P) = 0.
    let mut spl = Spl::new(0.1);
    spl.reset(&s0);
    spl.update(&at(
        1,
        Some(Action::MoveForward),
        [0.0, 0.0, -1.0],
        1.0,
        false,
    ));
    spl.update(&at(
        2,
        Some(Action::MoveForward),
        [0.0, 0.0, 0.0],
        0.0,
        false,
    ));
    spl.update(&at(3, Some(Action::Stop), [0.0, 0.0, 0.0], 0.0, true));
    assert_eq!(spl.value(), 0.0);
    // An unreachable goal: L = ∞ gives 0, not NaN.
    let mut spl = Spl::new(0.1);
    let mut soft = SoftSpl::default();
    let inf = at(0, None, [0.0; 3], f32::INFINITY, false);
    spl.reset(&inf);
    soft.reset(&inf);
    let stop = at(1, Some(Action::Stop), [0.0; 3], f32::INFINITY, true);
    spl.update(&stop);
    soft.update(&stop);
    assert_eq!(spl.value(), 0.0);
    assert_eq!(soft.value(), 0.0);
    let mut s = Success::new(0.1);
    s.update(&stop);
    assert_eq!(s.value(), 0.0);
}

#[test]
fn collisions_count_blocked_moves() {
    let mut c = Collisions::default();
    let mut s = at(0, None, [0.0; 3], 1.0, false);
    c.reset(&s);
    s.collided = true;
    c.update(&s);
    c.update(&s);
    s.collided = false;
    c.update(&s);
    assert_eq!(c.count, 2);
    assert!(!c.is_collision);
}

#[test]
fn gps_and_compass_match_worked_examples() {
    // Start at (1, 0, 2) with yaw 90° (turned left from −Z, so facing −X).
    // Its forward is world −X and its right is world −Z. The agent at
    // (−1, 0, 3) is (−2, 0, +1) away: 2 m forward and 1 m to the left, so
    // gps = [forward, right] = [2, −1].
    let start = Point3::new(1.0, 0.0, 2.0);
    let r0 = yaw_rotation(90f32.to_radians());
    let g = gps(&start, &r0, &Point3::new(-1.0, 0.0, 3.0));
    assert!(
        (g[0] - 2.0).abs() < 1e-5 && (g[1] + 1.0).abs() < 1e-5,
        "{g:?}"
    );
    // Height does not enter the 2-D GPS.
    let g = gps(&start, &r0, &Point3::new(-1.0, 5.0, 3.0));
    assert!((g[0] - 2.0).abs() < 1e-5 && (g[1] + 1.0).abs() < 1e-5);
    // Compass: turning 30° left of the start reads +30°; right reads −30°.
    let c = compass(&r0, &yaw_rotation(120f32.to_radians()));
    assert!((c - 30f32.to_radians()).abs() < 1e-5);
    let c = compass(&r0, &yaw_rotation(60f32.to_radians()));
    assert!((c + 30f32.to_radians()).abs() < 1e-5);
    // It wraps into [−π, π]: start 170°, agent −170° is +20°.
    let c = compass(
        &yaw_rotation(170f32.to_radians()),
        &yaw_rotation(-170f32.to_radians()),
    );
    assert!((c - 20f32.to_radians()).abs() < 1e-5, "{c}");
}

fn turns(n: usize, action: Action) -> Vec<Option<Action>> {
    vec![Some(action); n]
}

/// Panoramic turns counted over `actions`, each step adding `gain` of the
/// map to the sight coverage.
fn run_panoramic(actions: &[Option<Action>], gain: f32) -> u32 {
    let mut p = PanoramicTurns::default();
    p.reset();
    for a in actions {
        p.step(*a, gain);
    }
    p.count()
}

#[test]
fn a_panoramic_turn_looks_left_and_right_and_sees_more() {
    // Habitat-Web's strict count: a run of turns with at least 3 left, 3
    // right and 8 in all; each turn from then on that adds over 1% counts.
    let mut a = turns(4, Action::TurnLeft);
    a.extend(turns(4, Action::TurnRight));
    assert_eq!(run_panoramic(&a, 0.02), 1, "4 left and 4 right");
    a.extend(turns(3, Action::TurnRight));
    assert_eq!(run_panoramic(&a, 0.02), 4, "every further turn counts");
    // A spin one way round is not a panoramic turn, however long.
    assert_eq!(run_panoramic(&turns(24, Action::TurnLeft), 0.02), 0);
    // Nor is a look-around that shows nothing new.
    let mut a = turns(4, Action::TurnLeft);
    a.extend(turns(4, Action::TurnRight));
    assert_eq!(
        run_panoramic(&a, 0.01),
        0,
        "a gain of exactly 1% is not over it"
    );
    // 2 left and 6 right: too few to one side.
    let mut a = turns(2, Action::TurnLeft);
    a.extend(turns(6, Action::TurnRight));
    assert_eq!(run_panoramic(&a, 0.02), 0);
    // 3 left and 3 right: too few in all.
    let mut a = turns(3, Action::TurnLeft);
    a.extend(turns(3, Action::TurnRight));
    assert_eq!(run_panoramic(&a, 0.02), 0);
    // Any other action ends the run: 4 left, a step, 4 right is two runs.
    let mut a = turns(4, Action::TurnLeft);
    a.push(Some(Action::MoveForward));
    a.extend(turns(4, Action::TurnRight));
    assert_eq!(run_panoramic(&a, 0.02), 0);
    // Left and right may alternate within a run.
    let a: Vec<_> = (0..8)
        .map(|i| {
            Some(if i % 2 == 0 {
                Action::TurnLeft
            } else {
                Action::TurnRight
            })
        })
        .collect();
    assert_eq!(run_panoramic(&a, 0.02), 1);
}

#[test]
fn panoramic_turns_in_an_episode_follow_the_sight_coverage() {
    // In a real episode the count comes from the env's own sight coverage:
    // a look left and right on the spot where the view is open counts, a
    // spin does not.
    let mut config = TaskConfig::objectnav();
    config.sensor.rgb = false;
    config.sensor.depth = false;
    let scene = homeseek_geometry::procgen::generate_home(
        &homeseek_geometry::procgen::HomeParams {
            rooms: 6,
            ..Default::default()
        },
        3,
    )
    .unwrap();
    let ctx = SceneContext::new(scene, &config).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::new(3);
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/h.glb",
        1,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    d.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&ctx, config).unwrap();
    // Each step's metrics, from the reset on.
    let play = |env: &mut ObjectNavEnv<'_>, actions: &[Action]| {
        env.reset(&d.episodes[0]).unwrap();
        let mut out = vec![env.metrics().unwrap()];
        for &a in actions {
            out.push(env.step(a).unwrap().metrics);
        }
        out
    };
    let spin = play(&mut env, &[Action::TurnLeft; 12]);
    assert!(spin[12].sight_coverage > spin[1].sight_coverage + 0.05);
    assert_eq!(spin[12].panoramic_turns, 0, "a spin one way round");
    // Right to look round, then left, back past the start and on: the 7th
    // turn on has 3 each way and 8 in all, and counts where it sees more.
    let mut sweep = vec![Action::TurnRight; 4];
    sweep.extend([Action::TurnLeft; 8]);
    let m = play(&mut env, &sweep);
    let counted = (8..=12)
        .filter(|&i| m[i].sight_coverage - m[i - 1].sight_coverage > 0.01)
        .count() as u32;
    assert!(counted > 0, "this start's left side is open: {m:?}");
    assert_eq!(m[12].panoramic_turns, counted);
}

#[test]
fn a_to_b_to_a_within_ten_steps_is_a_peek() {
    let a = Aabb::new(Point3::new(0.0, 0.0, 0.0), Point3::new(4.0, 3.0, 4.0));
    let b = Aabb::new(Point3::new(4.0, 0.0, 0.0), Point3::new(8.0, 3.0, 4.0));
    let c = Aabb::new(Point3::new(8.0, 0.0, 0.0), Point3::new(12.0, 3.0, 4.0));
    let rooms = [a, b, c];
    let walk = |xs: &[f32]| {
        let mut p = Peeks::new(&rooms);
        p.reset(&at(0, None, [xs[0], 0.0, 2.0], 1.0, false));
        for (i, x) in xs[1..].iter().enumerate() {
            p.update(&at(
                i as u32 + 1,
                Some(Action::MoveForward),
                [*x, 0.0, 2.0],
                1.0,
                false,
            ));
        }
        (p.loose, p.strict)
    };
    // A (x=3) → B for 3 steps → A: a peek (loose), too short for strict.
    assert_eq!(walk(&[3.0, 5.0, 5.5, 5.0, 3.0]), (1, 0));
    // A → B for 9 steps → A: loose and strict.
    let mut xs = vec![3.0];
    xs.extend([5.0; 9]);
    xs.push(3.0);
    assert_eq!(walk(&xs), (1, 1));
    // A → B for 12 steps → A: strict only (loose needs <= 10).
    let mut xs = vec![3.0];
    xs.extend([5.0; 12]);
    xs.push(3.0);
    assert_eq!(walk(&xs), (0, 1));
    // A → B → C is no peek.
    assert_eq!(walk(&[3.0, 5.0, 9.0]), (0, 0));
}

#[test]
fn beeline_needs_half_of_the_last_twenty_actions_in_one_forward_run() {
    let mut b = Beeline::default();
    b.reset(&at(0, None, [0.0; 3], 1.0, false));
    for i in 0..30 {
        b.update(&at(i, Some(Action::TurnLeft), [0.0; 3], 1.0, false));
    }
    assert_eq!(b.value(), 0.0);
    for i in 0..10 {
        b.update(&at(i, Some(Action::MoveForward), [0.0; 3], 1.0, false));
    }
    b.update(&at(41, Some(Action::Stop), [0.0; 3], 1.0, true));
    assert_eq!(b.value(), 1.0, "10 of the last 20 (the STOP among them)");
    // 10 forward, 10 turns, STOP: the STOP pushes the first forward step
    // out of the last 20.
    let mut b = Beeline::default();
    b.reset(&at(0, None, [0.0; 3], 1.0, false));
    for i in 0..10 {
        b.update(&at(i, Some(Action::MoveForward), [0.0; 3], 1.0, false));
    }
    for i in 10..20 {
        b.update(&at(i, Some(Action::TurnLeft), [0.0; 3], 1.0, false));
    }
    b.update(&at(20, Some(Action::Stop), [0.0; 3], 1.0, true));
    assert_eq!(b.value(), 0.0, "9 of the last 20");
    let mut b = Beeline::default();
    b.reset(&at(0, None, [0.0; 3], 1.0, false));
    for i in 0..20 {
        let a = if i % 2 == 0 {
            Action::MoveForward
        } else {
            Action::TurnLeft
        };
        b.update(&at(i, Some(a), [0.0; 3], 1.0, false));
    }
    assert_eq!(b.value(), 0.0, "alternating is no beeline");
}

#[test]
fn occupancy_counts_distinct_voxels() {
    let mut o = OccupancyCoverage::default();
    o.reset(&at(0, None, [0.1, 0.0, 0.1], 1.0, false));
    for x in [0.5, 1.0, 2.4, 2.6, 5.1, 0.2] {
        o.update(&at(1, Some(Action::MoveForward), [x, 0.0, 0.1], 1.0, false));
    }
    assert_eq!(o.value(), 3.0); // [0, 2.5), [2.5, 5), [5, 7.5)
}

#[test]
fn sight_coverage_grows_with_a_spin_and_exhaustive_search_needs_075() {
    use homeseek_geometry::procgen::{HomeParams, generate_home};
    let scene = generate_home(&HomeParams::default(), 5).unwrap();
    let mut cfg = TaskConfig::objectnav();
    cfg.sensor.rgb = false;
    cfg.sensor.depth = false;
    let ctx = SceneContext::new(scene, &cfg).unwrap();
    let start = ctx
        .nav
        .random_navigable_point(&mut rand_pcg::Pcg64Mcg::new(3), None)
        .unwrap()
        .point;
    let mut sight = SightCoverage::new(&ctx.map);
    let mut s = at(0, None, [start.x, start.y, start.z], 1.0, false);
    sight.reset(&s);
    let first = sight.value();
    assert!(first > 0.0 && first < 1.0);
    let mut prev = first;
    for k in 1..12 {
        s.yaw = k as f32 * 30f32.to_radians();
        s.action = Some(Action::TurnLeft);
        sight.update(&s);
        assert!(sight.value() >= prev);
        prev = sight.value();
    }
    assert!(
        prev > first * 2.0,
        "a spin sees more than one view: {first} -> {prev}"
    );
    assert!(!exhaustive_search(0.75) && exhaustive_search(0.751));
    let _ = Vector3::x();
}

/// A two-storey home's map: a layer per storey, each cell navigable exactly
/// where the navmesh has a surface at a height in its layer's band (an
/// oracle sampling the navmesh densely); a view from the landing down the
/// flight sees cells of both layers, one from the ground floor none of the
/// upper storey's floor; bad floor lists are errors.
#[test]
fn a_home_of_two_storeys_has_a_map_layer_per_storey() {
    use homeseek_geometry::ObjectCategory;
    use homeseek_geometry::procgen::{HomeParams, generate_home};
    let scene = generate_home(
        &HomeParams {
            rooms: 4,
            storeys: 2,
            ..HomeParams::default()
        },
        8,
    )
    .unwrap();
    let upper = scene.levels[1].floor_y;
    let mut cfg = TaskConfig::objectnav();
    cfg.map_cell = 0.1;
    cfg.sensor.rgb = false;
    cfg.sensor.depth = false;
    let ctx = SceneContext::new(scene, &cfg).unwrap();
    let map = &ctx.map;
    assert_eq!(map.floors, vec![0.0, upper]);
    let layer = map.size[0] * map.size[1];
    assert_eq!(map.navigable.len(), 2 * layer);
    let bands = [-0.5..upper - 0.5, upper - 0.5..f32::INFINITY];
    let mut per_layer = [0usize; 2];
    for k in 0..map.navigable.len() {
        let (l, _, _) = map.layer_column_row(k);
        let (x, z) = map.centre_xz(k);
        // The oracle: any surface under (x, z) in the band, looked for
        // every 5 cm of height.
        let sampled = (0..200).any(|i| {
            let y = bands[l].start + i as f32 * 0.05;
            y < bands[l].end.min(upper + 0.5)
                && ctx
                    .nav
                    .project(&Point3::new(x, y, z))
                    .unwrap()
                    .is_some_and(|q| {
                        (q.point.x - x).hypot(q.point.z - z) <= 0.01
                            && (q.point.y - y).abs() <= 0.05
                            && bands[l].contains(&q.point.y)
                            && (l == 0 || (q.point.y - upper).abs() <= 0.5)
                    })
        });
        assert_eq!(
            map.navigable[k], sampled,
            "cell {k} (layer {l}) at {x}, {z}"
        );
        if map.navigable[k] {
            per_layer[l] += 1;
            assert!(bands[l].contains(&map.heights[k]));
        }
    }
    assert!(per_layer[0] > 1000 && per_layer[1] > 1000, "{per_layer:?}");
    assert_eq!(map.navigable_cells, per_layer[0] + per_layer[1]);
    // From the landing, looking down the flight.
    let stairs = ctx
        .scene
        .objects_of(ObjectCategory::Stairs)
        .next()
        .unwrap()
        .aabb;
    let railing = ctx
        .scene
        .objects_of(ObjectCategory::Railing)
        .next()
        .unwrap()
        .aabb;
    // The railing's box reaches past the stairs at the flight's bottom end.
    let along_x = stairs.max.x - stairs.min.x > stairs.max.z - stairs.min.z;
    let (top, yaw) = if along_x {
        if railing.min.x < stairs.min.x - 0.01 {
            (
                Point3::new(stairs.max.x + 0.4, upper, stairs.center().z),
                90f32,
            )
        } else {
            (
                Point3::new(stairs.min.x - 0.4, upper, stairs.center().z),
                270.0,
            )
        }
    } else if railing.min.z < stairs.min.z - 0.01 {
        (
            Point3::new(stairs.center().x, upper, stairs.max.z + 0.4),
            0.0,
        )
    } else {
        (
            Point3::new(stairs.center().x, upper, stairs.min.z - 0.4),
            180.0,
        )
    };
    let top = ctx.nav.snap_point(&top).unwrap().unwrap();
    assert!((top.y - upper).abs() < 0.05, "the landing at {top:?}");
    let mut sight = SightCoverage::new(map);
    let mut s = at(0, None, [top.x, top.y, top.z], 1.0, false);
    s.yaw = yaw.to_radians();
    sight.reset(&s);
    let seen = |l: usize| {
        (l * layer..(l + 1) * layer)
            .filter(|&k| sight.seen()[k])
            .count()
    };
    assert!(
        seen(0) > 20 && seen(1) > 20,
        "down the flight: {} and {}",
        seen(0),
        seen(1)
    );
    // From the middle of a ground-floor room, nothing upstairs.
    let room = ctx.scene.rooms.iter().find(|r| r.level == 0).unwrap();
    let c = room.aabb.center();
    let below = ctx
        .nav
        .snap_point(&Point3::new(c.x, 0.0, c.z))
        .unwrap()
        .unwrap();
    let mut ground = SightCoverage::new(map);
    for k in 0..12 {
        let mut s = at(k, None, [below.x, below.y, below.z], 1.0, false);
        s.yaw = k as f32 * 30f32.to_radians();
        if k == 0 {
            ground.reset(&s);
        } else {
            ground.update(&s);
        }
    }
    assert!(ground.seen()[layer..].iter().all(|&v| !v));
    assert!(ground.value() > 0.0);
    // Floors must be finite, ascending and a metre apart.
    for floors in [vec![], vec![0.0, 0.5], vec![2.9, 0.0], vec![f32::NAN]] {
        let e = TopDownMap::storeys(&ctx.nav, &floors, 0.1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("floor heights"), "{e}");
    }
}

#[test]
fn locobot_time_matches_the_reference_constants() {
    // ObjectNav: turn 5.7922 s (the notes round it to 5.79), move 1.412 s.
    assert!(
        (locobot_seconds(Action::TurnRight, 30.0, 0.25) - (0.000358 * 900.0 + 3.24 + 2.23)).abs()
            < 1e-4
    );
    assert!((locobot_seconds(Action::MoveForward, 30.0, 0.25) - 1.412).abs() < 1e-4);
    // Pick-and-Place: turn 2.779 s, move 0.992 s, grab as a move, STOP free.
    assert!((locobot_seconds(Action::TurnLeft, 5.0, 0.15) - 2.77895).abs() < 1e-4);
    assert!((locobot_seconds(Action::GrabRelease, 5.0, 0.15) - 0.992).abs() < 1e-4);
    assert_eq!(locobot_seconds(Action::Stop, 5.0, 0.15), 0.0);
}
