//! Replaying a recorded `reference_replay` through the [`Env`] and reporting
//! where the replayed poses leave the recorded ones.

use homeseek_geometry::math::{Point3, quat_from_xyzw, yaw_of};

use crate::env::{Env, EpisodeMetrics};
use crate::episode::ObjectNavEpisode;
use crate::error::TaskError;

/// Where a replay first left the recording, and by how much.
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// Index of the replay step (0 is the synthetic start step).
    pub step: usize,
    /// Horizontal and vertical distance between replayed and recorded positions (m).
    pub position_error: f32,
    /// Heading difference (radians, absolute).
    pub heading_error: f32,
    /// The largest distance between a replayed and a recorded object
    /// position (Pick-and-Place; 0 for ObjectNav).
    pub object_error: f32,
}

/// The outcome of a replay.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayReport {
    /// Actions replayed.
    pub steps: usize,
    /// The first step whose pose differs by more than the tolerance, if any.
    pub first_divergence: Option<Divergence>,
    /// The largest position error over all steps (m).
    pub max_position_error: f32,
    /// Recorded steps left over when the env ended the episode first.
    pub unplayed: usize,
    /// The measures at the end.
    pub metrics: EpisodeMetrics,
}

/// Replays `episode.reference_replay` (Habitat-Web's layout: step 0 a
/// synthetic STOP holding the start state, then one step per action with the
/// state after it) and compares poses step by step within `tolerance`
/// metres (and `tolerance` radians of heading). An action name the task does
/// not have is an error naming it and its step.
pub fn replay_objectnav(
    env: &mut Env<'_>,
    episode: &ObjectNavEpisode,
    tolerance: f32,
) -> Result<ReplayReport, TaskError> {
    let replay = episode
        .reference_replay
        .as_ref()
        .filter(|r| !r.is_empty())
        .ok_or_else(|| TaskError::InvalidEpisode {
            episode: episode.episode_id.clone(),
            problem: "no reference_replay to replay".into(),
        })?;
    env.reset(episode)?;
    let kind = env.config().kind;
    let mut first = None;
    let mut max_err = 0.0f32;
    let mut compare = |env: &Env<'_>, i: usize, first: &mut Option<Divergence>| {
        let Some(state) = &replay[i].agent_state else {
            return;
        };
        let (err, heading) = pose_error(&env.pose().expect("running"), state);
        max_err = max_err.max(err);
        if first.is_none() && (err > tolerance || heading > tolerance) {
            *first = Some(Divergence {
                step: i,
                position_error: err,
                heading_error: heading,
                object_error: 0.0,
            });
        }
    };
    compare(env, 0, &mut first);
    let (steps, unplayed) = play(env, replay, &episode.episode_id, kind, |env, i| {
        compare(env, i, &mut first)
    })?;
    Ok(ReplayReport {
        steps,
        first_divergence: first,
        max_position_error: max_err,
        unplayed,
        metrics: env.metrics().expect("running"),
    })
}

/// The outcome of a Pick-and-Place replay.
#[derive(Clone, Debug, PartialEq)]
pub struct PickPlaceReplayReport {
    /// Actions replayed.
    pub steps: usize,
    /// The first step whose agent pose or object positions differ by more
    /// than the tolerance.
    pub first_divergence: Option<Divergence>,
    /// The largest object position error over all steps (m).
    pub max_object_error: f32,
    /// Recorded steps left over when the env ended the episode first.
    pub unplayed: usize,
    /// The measures at the end.
    pub metrics: crate::pickplace_env::PickPlaceMetrics,
}

/// Replays a Pick-and-Place `reference_replay` through the [`PickPlaceEnv`]
/// (physics included) and compares the agent's pose and every recorded
/// object state step by step. The server replays browser-recorded episodes
/// this way; with the same crate versions the bits agree.
///
/// [`PickPlaceEnv`]: crate::PickPlaceEnv
pub fn replay_pickplace(
    env: &mut crate::pickplace_env::PickPlaceEnv<'_>,
    episode: &crate::pickplace::PickPlaceEpisode,
    tolerance: f32,
) -> Result<PickPlaceReplayReport, TaskError> {
    let replay = episode
        .reference_replay
        .as_ref()
        .filter(|r| !r.is_empty())
        .ok_or_else(|| TaskError::InvalidEpisode {
            episode: episode.episode_id.clone(),
            problem: "no reference_replay to replay".into(),
        })?;
    env.reset(episode)?;
    let mut first = None;
    let mut max_obj = 0.0f32;
    let mut compare =
        |env: &crate::pickplace_env::PickPlaceEnv<'_>, i: usize, first: &mut Option<Divergence>| {
            let step = &replay[i];
            let (err, heading) = step.agent_state.as_ref().map_or((0.0, 0.0), |state| {
                pose_error(&env.pose().expect("running"), state)
            });
            let mut obj = 0.0f32;
            if let (Some(states), Some(world)) = (&step.object_states, env.world()) {
                for s in states {
                    if let Some(o) = world.object(s.object_id) {
                        let t = o.pose.translation.vector;
                        let d = (t - nalgebra_vec(s.translation)).norm();
                        obj = obj.max(d);
                    }
                }
            }
            max_obj = max_obj.max(obj);
            if first.is_none() && (err > tolerance || heading > tolerance || obj > tolerance) {
                *first = Some(Divergence {
                    step: i,
                    position_error: err,
                    heading_error: heading,
                    object_error: obj,
                });
            }
        };
    compare(env, 0, &mut first);
    let (steps, unplayed) = play(
        env,
        replay,
        &episode.episode_id,
        crate::action::TaskKind::PickPlace,
        |env, i| compare(env, i, &mut first),
    )?;
    Ok(PickPlaceReplayReport {
        steps,
        first_divergence: first,
        max_object_error: max_obj,
        unplayed,
        metrics: env.metrics().expect("running"),
    })
}

fn nalgebra_vec(v: [f32; 3]) -> homeseek_geometry::math::Vector3 {
    homeseek_geometry::math::Vector3::new(v[0], v[1], v[2])
}

/// Distance (m) and absolute heading difference (radians) between a pose and
/// a recorded agent state.
fn pose_error(
    pose: &crate::env::AgentPose,
    state: &crate::episode::AgentStateRecord,
) -> (f32, f32) {
    let p = state.position;
    let err = (pose.position - Point3::new(p[0], p[1], p[2])).norm();
    let heading = quat_from_xyzw(state.rotation).map_or(0.0, |q| {
        let d = (yaw_of(&q) - pose.yaw).rem_euclid(core::f32::consts::TAU);
        d.min(core::f32::consts::TAU - d)
    });
    (err, heading)
}

/// What [`play`] needs of an environment.
trait Replayable {
    fn done(&self) -> bool;
    fn take(&mut self, action: crate::action::Action) -> Result<(), TaskError>;
}

impl Replayable for Env<'_> {
    fn done(&self) -> bool {
        Env::done(self)
    }
    fn take(&mut self, action: crate::action::Action) -> Result<(), TaskError> {
        self.step(action).map(|_| ())
    }
}

impl Replayable for crate::pickplace_env::PickPlaceEnv<'_> {
    fn done(&self) -> bool {
        crate::pickplace_env::PickPlaceEnv::done(self)
    }
    fn take(&mut self, action: crate::action::Action) -> Result<(), TaskError> {
        self.step(action).map(|_| ())
    }
}

/// Takes the actions of replay steps 1.. (step 0 is the synthetic start),
/// calling `after(env, i)` after each; returns the steps taken and how many
/// recorded steps were left when the env ended the episode first.
fn play<E: Replayable>(
    env: &mut E,
    replay: &[crate::episode::ReplayStep],
    episode_id: &str,
    kind: crate::action::TaskKind,
    mut after: impl FnMut(&E, usize),
) -> Result<(usize, usize), TaskError> {
    let mut steps = 0;
    for (i, step) in replay.iter().enumerate().skip(1) {
        if env.done() {
            return Ok((steps, replay.len() - i));
        }
        let action = kind
            .action_by_name(&step.action)
            .map_err(|e| TaskError::InvalidEpisode {
                episode: episode_id.to_string(),
                problem: format!("reference_replay step {i}: {e}"),
            })?;
        env.take(action)?;
        steps += 1;
        after(env, i);
    }
    Ok((steps, 0))
}
