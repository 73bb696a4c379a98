//! Replaying a recorded `reference_replay` through any task's [`Env`] and
//! reporting where the replayed states leave the recorded ones: the agent's
//! pose at every step, and every recorded object's position for tasks with
//! objects. The collection server validates browser recordings this way;
//! with the same crate versions the bits agree.

use homeseek_geometry::math::{Point3, quat_from_xyzw, yaw_of};

use crate::action::Action;
use crate::env::{AgentPose, Env, TaskEpisode};
use crate::error::TaskError;
use crate::schema::{AgentStateRecord, ReplayStep};

/// Where a replay first left the recording, and by how much.
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// Index of the replay step (0 is the synthetic start step).
    pub step: usize,
    /// Distance between replayed and recorded positions (m).
    pub position_error: f32,
    /// Heading difference (radians, absolute).
    pub heading_error: f32,
    /// The largest distance between a replayed and a recorded object
    /// position (0 for tasks without objects).
    pub object_error: f32,
}

/// The outcome of a replay; `M` is the task's measures.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayReport<M> {
    /// Actions replayed.
    pub steps: usize,
    /// The first step whose state differs by more than the tolerance, if any.
    pub first_divergence: Option<Divergence>,
    /// The largest agent position error over all steps (m).
    pub max_position_error: f32,
    /// The largest object position error over all steps (m).
    pub max_object_error: f32,
    /// Recorded steps left over when the env ended the episode first.
    pub unplayed: usize,
    /// The measures at the end.
    pub metrics: M,
}

/// Replays `episode`'s `reference_replay` (Habitat-Web's layout: step 0 a
/// synthetic STOP holding the start state, then one step per action with the
/// state after it) and compares the states step by step within `tolerance`
/// metres (and `tolerance` radians of heading). An action name the task does
/// not have is an error naming it and its step.
pub fn replay<E: Env>(
    env: &mut E,
    episode: &E::Episode,
    tolerance: f32,
) -> Result<ReplayReport<E::Metrics>, TaskError> {
    let id = episode.episode_id().to_string();
    let recorded = episode
        .reference_replay()
        .filter(|r| !r.is_empty())
        .ok_or_else(|| TaskError::InvalidEpisode {
            episode: id.clone(),
            problem: "no reference_replay to replay".into(),
        })?;
    env.reset(episode)?;
    let kind = env.config().kind;
    let mut report = ReplayReport {
        steps: 0,
        first_divergence: None,
        max_position_error: 0.0,
        max_object_error: 0.0,
        unplayed: 0,
        metrics: (),
    };
    compare(env, &recorded[0], 0, tolerance, &mut report);
    for (i, step) in recorded.iter().enumerate().skip(1) {
        if env.done() {
            report.unplayed = recorded.len() - i;
            break;
        }
        let action = kind
            .action_by_name(&step.action)
            .map_err(|e| TaskError::InvalidEpisode {
                episode: id.clone(),
                problem: format!("reference_replay step {i}: {e}"),
            })?;
        env.step(action)?;
        report.steps += 1;
        compare(env, step, i, tolerance, &mut report);
    }
    let metrics = env.metrics().ok_or(TaskError::Lifecycle("no episode"))?;
    Ok(ReplayReport {
        steps: report.steps,
        first_divergence: report.first_divergence,
        max_position_error: report.max_position_error,
        max_object_error: report.max_object_error,
        unplayed: report.unplayed,
        metrics,
    })
}

/// Compares the env's state with recorded step `i`, updating the report.
fn compare<E: Env>(
    env: &E,
    recorded: &ReplayStep,
    i: usize,
    tolerance: f32,
    report: &mut ReplayReport<()>,
) {
    let (Some(pose), Some(now)) = (env.pose(), env.record(Action::NoOp)) else {
        return;
    };
    let (err, heading) = recorded
        .agent_state
        .as_ref()
        .map_or((0.0, 0.0), |s| pose_error(&pose, s));
    let mut obj = 0.0f32;
    if let (Some(want), Some(have)) = (&recorded.object_states, &now.object_states) {
        for s in want {
            if let Some(h) = have.iter().find(|h| h.object_id == s.object_id) {
                let d = (Point3::from(h.translation) - Point3::from(s.translation)).norm();
                obj = obj.max(d);
            }
        }
    }
    report.max_position_error = report.max_position_error.max(err);
    report.max_object_error = report.max_object_error.max(obj);
    if report.first_divergence.is_none()
        && (err > tolerance || heading > tolerance || obj > tolerance)
    {
        report.first_divergence = Some(Divergence {
            step: i,
            position_error: err,
            heading_error: heading,
            object_error: obj,
        });
    }
}

/// Distance (m) and absolute heading difference (radians) between a pose and
/// a recorded agent state.
fn pose_error(pose: &AgentPose, state: &AgentStateRecord) -> (f32, f32) {
    let err = (pose.position - Point3::from(state.position)).norm();
    let heading = quat_from_xyzw(state.rotation).map_or(0.0, |q| {
        let d = (yaw_of(&q) - pose.yaw).rem_euclid(core::f32::consts::TAU);
        d.min(core::f32::consts::TAU - d)
    });
    (err, heading)
}
