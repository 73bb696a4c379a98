//! Demonstrators: scripted agents that write `reference_replay`s.

use homeseek_nav::{FollowerAction, GreedyGeodesicFollower};

use crate::action::Action;
use crate::env::Env;
use crate::error::TaskError;
use crate::objectnav::{EpisodeMetrics, ObjectNavEnv, ObjectNavEpisode};
use crate::schema::ReplayStep;

/// A finished demonstration: the episode with its `reference_replay`, and
/// its measures.
#[derive(Clone, Debug)]
pub struct Demonstration {
    /// The episode, `reference_replay` filled in.
    pub episode: ObjectNavEpisode,
    /// The final measures.
    pub metrics: EpisodeMetrics,
}

fn record(env: &ObjectNavEnv<'_>, action: Action) -> ReplayStep {
    env.record(action).expect("running")
}

/// Takes `action` and appends its replay step (the state after it, with
/// the collision) to `replay`: how every ObjectNav demonstrator records.
pub(crate) fn step_recorded(
    env: &mut ObjectNavEnv<'_>,
    action: Action,
    replay: &mut Vec<ReplayStep>,
) -> Result<crate::objectnav::StepResult, TaskError> {
    let result = env.step(action)?;
    let mut step = record(env, action);
    step.collision = Some(result.collided);
    replay.push(step);
    Ok(result)
}

/// The ObjectNav shortest-path demonstrator: the greedy geodesic follower
/// toward the nearest view point with ObjectNav's 0.1 m goal radius, so it
/// says STOP only where STOP succeeds (Habitat's stored shortest paths stop
/// at 0.1875 m and sometimes fail).
///
/// The replay follows Habitat-Web's layout: a STOP step holding the start
/// state, then one step per action with the state after it, the last one the
/// STOP that ends the episode.
pub fn shortest_path_demo(
    env: &mut ObjectNavEnv<'_>,
    episode: &ObjectNavEpisode,
) -> Result<Demonstration, TaskError> {
    env.reset(episode)?;
    let mut follower = GreedyGeodesicFollower::objectnav();
    follower.forward = env.config().forward_step;
    follower.turn = env.config().turn_deg.to_radians();
    follower.sliding = env.config().allow_sliding;
    let mut replay = vec![record(env, Action::Stop)];
    let nav = &env.context().nav;
    loop {
        let pose = env.pose().expect("running");
        let field = env.goal_field().expect("running");
        let next = follower.next_action(nav, field, &pose.position, pose.yaw)?;
        let action = match next {
            FollowerAction::Stop => Action::Stop,
            FollowerAction::MoveForward => Action::MoveForward,
            FollowerAction::TurnLeft => Action::TurnLeft,
            FollowerAction::TurnRight => Action::TurnRight,
        };
        let result = step_recorded(env, action, &mut replay)?;
        if result.done {
            let mut episode = episode.clone();
            episode.reference_replay = Some(replay);
            return Ok(Demonstration {
                episode,
                metrics: result.metrics,
            });
        }
    }
}
