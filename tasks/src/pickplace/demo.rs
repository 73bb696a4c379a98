//! The Pick-and-Place shortest-path demonstrator.

use homeseek_geometry::math::{Point3, Vector3};
use homeseek_geometry::{InstanceId, RayCaster};
use homeseek_nav::{FollowerAction, GreedyGeodesicFollower};
use homeseek_physics::{PointerOutcome, PointerView};

use crate::action::Action;
use crate::env::Env;
use crate::error::TaskError;
use crate::objectnav::{ObjectNavGenParams, view_points};
use crate::pickplace::{PickPlaceEnv, PickPlaceEpisode, PickPlaceMetrics, PickPlaceStep};
use crate::schema::ReplayStep;

/// A finished Pick-and-Place demonstration.
#[derive(Clone, Debug)]
pub struct PickPlaceDemonstration {
    /// The episode with its `reference_replay`.
    pub episode: PickPlaceEpisode,
    /// The final measures.
    pub metrics: PickPlaceMetrics,
}

/// The Pick-and-Place shortest-path demonstrator the paper's users asked
/// for: navigate to the object, turn and tilt until the crosshair is on it,
/// grab, navigate to the receptacle, turn and tilt until the crosshair is on
/// its top, release, wait for physics to settle it (10 NO_OPs), STOP.
///
/// Navigation is the greedy geodesic follower with the task's 0.15 m and 5°
/// steps; aiming searches the turn and tilt combinations near the target
/// for the fewest actions that put the pointer on it. An episode it cannot
/// finish in the step limit is an error naming it.
pub fn pickplace_shortest_path_demo(
    env: &mut PickPlaceEnv<'_>,
    episode: &PickPlaceEpisode,
) -> Result<PickPlaceDemonstration, TaskError> {
    env.reset(episode)?;
    let fail = |problem: String| TaskError::Generation {
        scene: episode.scene_id.clone(),
        problem: format!("episode {}: {problem}", episode.episode_id),
    };
    let mut replay = vec![env.record(Action::Stop).expect("running")];
    let object = episode.object()?.object_id;
    let receptacle = episode.receptacle()?.object_id;
    let mut act = |env: &mut PickPlaceEnv<'_>, a: Action, replay: &mut Vec<ReplayStep>| {
        let r = env.step(a)?;
        let mut s = env.record(a).expect("running");
        s.collision = Some(r.collided);
        replay.push(s);
        Ok::<PickPlaceStep, TaskError>(r)
    };
    // 1. To the object, grab it.
    let grabbed = grab(env, object, &mut replay, &mut act)?;
    if !matches!(grabbed, Some(PointerOutcome::Grabbed { .. })) {
        return Err(fail(format!("could not grab object {object}: {grabbed:?}")));
    }
    // 2. To the receptacle, release onto its top.
    let released = release_on(env, receptacle, &mut replay, &mut act)?;
    if !matches!(released, Some(PointerOutcome::Released { .. })) {
        return Err(fail(format!(
            "could not release on receptacle {receptacle}: {released:?}"
        )));
    }
    for _ in 0..10 {
        act(env, Action::NoOp, &mut replay)?;
    }
    let last = act(env, Action::Stop, &mut replay)?;
    let mut episode = episode.clone();
    episode.reference_replay = Some(replay);
    Ok(PickPlaceDemonstration {
        episode,
        metrics: last.metrics,
    })
}

/// Where to stand to act on `o` (as physics has it now): the navigable
/// points within 0.9 m from which a camera at the task's height sees it
/// (the ObjectNav view-point rule, so a walk never ends on the wrong side
/// of a wall), of those the ones nearest its centre (within 25 cm of the
/// nearest, so a long sofa is approached at its middle); its centre when
/// there are none.
pub(crate) fn stands(
    env: &PickPlaceEnv<'_>,
    o: &homeseek_geometry::SceneObject,
) -> Result<Vec<Point3>, TaskError> {
    let scene = &env.context().scene;
    let caster = RayCaster::new(&scene.mesh);
    let vp_params = ObjectNavGenParams {
        sensor_height: env.config().sensor.sensor_height,
        view_max_distance: 0.9,
        ..ObjectNavGenParams::default()
    };
    let vps = view_points(scene, &env.context().nav, &caster, o, &vp_params)?;
    let c = o.aabb.center();
    let flat = |p: &Point3| ((p.x - c.x).powi(2) + (p.z - c.z).powi(2)).sqrt();
    let pts: Vec<Point3> = vps
        .iter()
        .map(|v| Point3::from(v.agent_state.position))
        .collect();
    let nearest = pts.iter().map(flat).fold(f32::INFINITY, f32::min);
    let near: Vec<Point3> = pts
        .into_iter()
        .filter(|p| flat(p) <= nearest + 0.25)
        .collect();
    Ok(if near.is_empty() { vec![c] } else { near })
}

/// Walks to the object (where physics has it now), aims and grabs it: the
/// pointer's outcome (see [`approach_and_act`]).
pub(crate) fn grab(
    env: &mut PickPlaceEnv<'_>,
    object: InstanceId,
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
) -> Result<Option<PointerOutcome>, TaskError> {
    let o = env
        .object_now(object)
        .ok_or(TaskError::Lifecycle("the object is not in the scene"))?;
    let targets = stands(env, &o)?;
    approach_and_act(env, &targets, replay, act, |env, view| {
        let (Some(world), Some(pointer)) = (env.world(), env.pointer()) else {
            return false;
        };
        matches!(pointer.aim(world, view), Ok(PointerOutcome::Grabbed { instance_id, .. }) if instance_id == object)
    })
}

/// Walks to the receptacle, aims at the middle of its largest surface and
/// releases the held object there: the pointer's outcome.
pub(crate) fn release_on(
    env: &mut PickPlaceEnv<'_>,
    receptacle: InstanceId,
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
) -> Result<Option<PointerOutcome>, TaskError> {
    let rec = env
        .object_now(receptacle)
        .ok_or(TaskError::Lifecycle("the receptacle is not in the scene"))?;
    let targets = stands(env, &rec)?;
    let Some(surface) = rec.surfaces.iter().max_by(|a, b| {
        let e = |s: &homeseek_geometry::Surface| s.aabb.extents().x * s.aabb.extents().z;
        e(a).total_cmp(&e(b))
    }) else {
        return Ok(None);
    };
    let (lo, hi) = (surface.aabb.min, surface.aabb.max);
    let y = surface.height();
    let center = rec.aabb.center();
    approach_and_act(env, &targets, replay, act, |env, view| {
        let (Some(world), Some(pointer)) = (env.world(), env.pointer()) else {
            return false;
        };
        let origin = Point3::from(view.camera.translation.vector);
        let dir = view.camera.rotation * -Vector3::z();
        world
            .cast_ray(&origin, &dir, pointer.distance)
            .is_some_and(|h| {
                h.instance_id == receptacle
                    && h.normal.y >= pointer.min_support_normal
                    && (h.point.y - y).abs() < 0.02
                    && h.point.x > lo.x + 0.08
                    && h.point.x < hi.x - 0.08
                    && h.point.z > lo.z + 0.08
                    && h.point.z < hi.z - 0.08
                    && ((h.point.x - center.x).powi(2) + (h.point.z - center.z).powi(2)).sqrt()
                        < 0.45
            })
    })
}

/// One recorded action of a demonstrator.
pub(crate) type Act<'x> = dyn FnMut(&mut PickPlaceEnv<'_>, Action, &mut Vec<ReplayStep>) -> Result<PickPlaceStep, TaskError>
    + 'x;

/// Follows the geodesic to the navmesh points nearest `targets` until within
/// `radius` of one.
fn walk_to(
    env: &mut PickPlaceEnv<'_>,
    targets: &[Point3],
    radius: f32,
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
) -> Result<(), TaskError> {
    let nav = &env.context().nav;
    let mut goals = Vec::new();
    for t in targets {
        if let Some(p) = nav.snap_point(t)? {
            goals.push(p);
        }
    }
    let field = nav.geodesic_field(&goals)?;
    let mut follower = GreedyGeodesicFollower::with_goal_radius(radius);
    follower.forward = env.config().forward_step;
    follower.turn = env.config().turn_deg.to_radians();
    follower.sliding = env.config().allow_sliding;
    let mut blocked = 0;
    loop {
        if env.done() {
            return Err(TaskError::Lifecycle("the step limit ran out while walking"));
        }
        let pose = env.pose().expect("running");
        let next = follower.next_action(nav, &field, &pose.position, pose.yaw)?;
        let a = match next {
            FollowerAction::Stop => return Ok(()),
            FollowerAction::MoveForward => Action::MoveForward,
            FollowerAction::TurnLeft => Action::TurnLeft,
            FollowerAction::TurnRight => Action::TurnRight,
        };
        let r = act(env, a, replay)?;
        if r.collided {
            blocked += 1;
            if blocked > 40 {
                return Ok(()); // something dynamic is in the way: aim from here
            }
        }
    }
}

/// Walks toward `targets` (stopping 0.35 m, then 0.2 m, then 0.1 m from the
/// nearest), and from each stop aims and acts; returns the pointer's outcome
/// of the first `GRAB_RELEASE` that grabbed or released, else the last one.
fn approach_and_act(
    env: &mut PickPlaceEnv<'_>,
    targets: &[Point3],
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
    hits: impl Fn(&PickPlaceEnv<'_>, &PointerView) -> bool,
) -> Result<Option<PointerOutcome>, TaskError> {
    let mut last = None;
    for radius in [0.35, 0.2, 0.1] {
        walk_to(env, targets, radius, replay, act)?;
        if let Some(outcome) = aim_and_act(env, replay, act, &hits)? {
            if matches!(
                outcome,
                PointerOutcome::Grabbed { .. } | PointerOutcome::Released { .. }
            ) {
                return Ok(Some(outcome));
            }
            last = Some(outcome);
        }
    }
    Ok(last)
}

/// Finds the fewest turns and looks from the current pose after which `hits`
/// holds, takes them and then `GRAB_RELEASE`; `None` when nothing from here works.
fn aim_and_act(
    env: &mut PickPlaceEnv<'_>,
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
    hits: &impl Fn(&PickPlaceEnv<'_>, &PointerView) -> bool,
) -> Result<Option<PointerOutcome>, TaskError> {
    let turn = env.config().turn_deg.to_radians();
    let tilt = env.config().tilt_deg.to_radians();
    let pose = env.pose().expect("running");
    let mut best: Option<(i32, i32, i32)> = None; // (cost, turns, looks)
    let max_turn = (core::f32::consts::PI / turn).ceil() as i32;
    let now = (pose.tilt / tilt).round() as i32;
    for k in -max_turn..=max_turn {
        for j in -14..=8 {
            let looks = j - now;
            let cost = k.abs() + looks.abs();
            if best.is_some_and(|b| b.0 <= cost) {
                continue;
            }
            let view = env
                .view_with(pose.yaw + k as f32 * turn, j as f32 * tilt)
                .expect("running");
            if hits(env, &view) {
                best = Some((cost, k, looks));
            }
        }
    }
    let Some((_, k, looks)) = best else {
        return Ok(None);
    };
    let t = if k > 0 {
        Action::TurnLeft
    } else {
        Action::TurnRight
    };
    for _ in 0..k.abs() {
        act(env, t, replay)?;
    }
    let l = if looks > 0 {
        Action::LookUp
    } else {
        Action::LookDown
    };
    for _ in 0..looks.abs() {
        act(env, l, replay)?;
    }
    Ok(act(env, Action::GrabRelease, replay)?.pointer)
}
