//! Code written once against the `Env` trait runs both tasks: a scripted
//! walk recorded through `Env::record` (what the browser client will do),
//! then replayed through the same env with `replay`, reproduces every
//! recorded position exactly (headings go through an `[x, y, z, w]`
//! quaternion in the record: a few 1e-8 rad of round-off).

use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_tasks::*;
use rand_pcg::Pcg64Mcg;

/// Plays `actions` (cycled) until the episode ends or `limit` steps, and
/// returns the recording in Habitat-Web's layout: step 0 the start state,
/// then the state after each action.
fn record_walk<E: Env>(
    env: &mut E,
    episode: &E::Episode,
    actions: &[Action],
    limit: usize,
) -> Vec<ReplayStep> {
    env.reset(episode).unwrap();
    let mut steps = vec![env.record(Action::Stop).unwrap()];
    for &a in actions.iter().cycle().take(limit) {
        if env.done() {
            break;
        }
        env.step(a).unwrap();
        steps.push(env.record(a).unwrap());
    }
    steps
}

fn blind(mut c: TaskConfig) -> TaskConfig {
    c.sensor.rgb = false;
    c.sensor.depth = false;
    c
}

#[test]
fn a_recording_made_through_the_trait_replays_exactly_in_both_tasks() {
    let scene = generate_home(&HomeParams::default(), 4).unwrap();
    let walk = [
        Action::MoveForward,
        Action::MoveForward,
        Action::TurnLeft,
        Action::MoveForward,
        Action::TurnRight,
        Action::LookUp,
        Action::LookDown,
    ];

    // ObjectNav.
    let on = blind(TaskConfig::objectnav());
    let ctx = SceneContext::new(scene.clone(), &on).unwrap();
    let mut rng = Pcg64Mcg::new(4);
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/h.glb",
        2,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    d.resolve_goals().unwrap();
    let mut env = ObjectNavEnv::new(&ctx, on).unwrap();
    let mut episode = d.episodes[0].clone();
    episode.reference_replay = Some(record_walk(&mut env, &d.episodes[0], &walk, 40));
    let report = replay(&mut env, &episode, 1e-5).unwrap();
    assert_eq!(report.first_divergence, None);
    assert_eq!(report.max_position_error, 0.0);
    assert_eq!(report.unplayed, 0);

    // Pick-and-Place, physics and a grab attempt included.
    let pp = blind(TaskConfig::pickplace());
    let ctx = SceneContext::new(scene, &pp).unwrap();
    let mut rng = Pcg64Mcg::new(4);
    let d = pickplace_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/h.glb",
        2,
        &PickPlaceGenParams::default(),
        &mut rng,
    )
    .unwrap();
    let mut env = PickPlaceEnv::new(&ctx, pp).unwrap();
    let mut pp_walk = walk.to_vec();
    pp_walk.extend([Action::GrabRelease, Action::MoveBackward, Action::NoOp]);
    let mut episode = d.episodes[0].clone();
    let recorded = record_walk(&mut env, &d.episodes[0], &pp_walk, 60);
    assert!(recorded.iter().all(|s| s.object_states.is_some()));
    episode.reference_replay = Some(recorded);
    let report = replay(&mut env, &episode, 1e-5).unwrap();
    assert_eq!(report.first_divergence, None);
    assert_eq!(report.max_object_error, 0.0);
    assert_eq!(report.unplayed, 0);
}
