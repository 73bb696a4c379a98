//! Episodes as agents play them: a policy's rollout, a demonstration read
//! back, and the action-sampling stream.

use std::collections::BTreeSet;

use homeseek_geometry::InstanceId;
use homeseek_learn::Policy;
use homeseek_tasks::{
    Demonstration, Env, EpisodeMetrics, ObjectNavEnv, ObjectNavEpisode, Observations, TaskKind,
};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::adapter::observation_input;
use crate::error::Result;

/// ObjectNav's actions in id order (the columns of action tables).
pub const ACTION_NAMES: [&str; 6] = [
    "STOP",
    "MOVE_FORWARD",
    "TURN_LEFT",
    "TURN_RIGHT",
    "LOOK_UP",
    "LOOK_DOWN",
];

/// A recorded replay's actions (task ids; the first step is the start
/// state, not an action) and feet positions.
pub(crate) fn replay_actions_and_path(
    kind: TaskKind,
    steps: &[homeseek_tasks::ReplayStep],
) -> Result<(Vec<u32>, Vec<[f32; 3]>)> {
    let mut actions = Vec::with_capacity(steps.len());
    let mut path = Vec::with_capacity(steps.len());
    for (k, s) in steps.iter().enumerate() {
        if k > 0 {
            let a = kind.action_by_name(&s.action)?;
            actions.push(kind.id(a)?);
        }
        if let Some(st) = &s.agent_state {
            path.push(st.position);
        }
    }
    Ok((actions, path))
}

/// One episode as an agent played it: its measures, its actions (task ids)
/// and the agent's positions from the start to the end.
#[derive(Clone, Debug)]
pub struct Rollout {
    /// The final measures.
    pub metrics: EpisodeMetrics,
    /// The actions taken.
    pub actions: Vec<u32>,
    /// Feet positions, the start first.
    pub path: Vec<[f32; 3]>,
}

impl Rollout {
    /// A demonstration's rollout, read back from its recorded replay
    /// (Habitat-Web's layout: a first STOP step holds the start state, then
    /// one step per action with the state after it).
    pub fn of_demo(d: &Demonstration) -> Result<Rollout> {
        let steps = d.episode.reference_replay.as_deref().unwrap_or_default();
        let (actions, path) = replay_actions_and_path(TaskKind::ObjectNav, steps)?;
        Ok(Rollout {
            metrics: d.metrics.clone(),
            actions,
            path,
        })
    }

    /// How often each of ObjectNav's six actions was taken.
    pub fn action_counts(&self) -> [u64; 6] {
        let mut n = [0u64; 6];
        for &a in &self.actions {
            if let Some(c) = n.get_mut(a as usize) {
                *c += 1;
            }
        }
        n
    }

    /// The rollout's entry in `metrics.json`.
    pub fn record(&self) -> RolloutRecord {
        let m = &self.metrics;
        RolloutRecord {
            success: m.success,
            spl: m.spl,
            soft_spl: m.soft_spl,
            steps: m.steps,
            distance_to_goal: m.distance_to_goal.is_finite().then_some(m.distance_to_goal),
            occupancy_coverage: m.occupancy_coverage,
            sight_coverage: m.sight_coverage,
            habitat_sight_coverage: Some(m.habitat_sight_coverage),
            habitat_occupancy_coverage: Some(m.habitat_occupancy_coverage),
            peeks: m.peeks,
            panoramic_turns: m.panoramic_turns,
            beeline: m.beeline,
            actions: self.action_counts(),
        }
    }
}

/// An episode's measures and action counts as `metrics.json` keeps them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RolloutRecord {
    /// 1 after a successful STOP.
    pub success: f32,
    /// SPL.
    pub spl: f32,
    /// SoftSPL.
    pub soft_spl: f32,
    /// Actions taken.
    pub steps: u32,
    /// Geodesic to the nearest view point at the end (none when unreachable).
    pub distance_to_goal: Option<f32>,
    /// Distinct 2.5 m voxels visited.
    pub occupancy_coverage: f32,
    /// Fraction of the navigable map seen.
    pub sight_coverage: f32,
    /// Sight coverage as Habitat-Web counts it
    /// ([`homeseek_tasks::HabitatSightCoverage`]; none in files written
    /// before it was measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub habitat_sight_coverage: Option<f32>,
    /// Occupancy coverage as Habitat-Web counts it (the trail's share of
    /// the same drawn map; none in files written before it was measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub habitat_occupancy_coverage: Option<f32>,
    /// Peeks.
    pub peeks: u32,
    /// Panoramic turns.
    pub panoramic_turns: u32,
    /// 1 when a successful episode ends in a beeline.
    pub beeline: f32,
    /// Count of each action (ids 0-5: [`ACTION_NAMES`]).
    pub actions: [u64; 6],
}

/// The action-sampling stream of one policy on one episode. Every (policy,
/// episode) pair starts its own stream from the same seed, so no result
/// depends on which policy or episode was evaluated first, and policies
/// are compared under common random numbers.
pub fn sampling_stream() -> Pcg64Mcg {
    Pcg64Mcg::new(7)
}

/// Runs a policy on an episode, acting greedily, or sampling from `rng`:
/// its measures, actions and path.
pub fn evaluate_episode(
    env: &mut ObjectNavEnv<'_>,
    policy: &Policy<f32>,
    episode: &ObjectNavEpisode,
    rng: Option<&mut Pcg64Mcg>,
) -> Result<Rollout> {
    let goal_ids: BTreeSet<InstanceId> = episode.goals.iter().map(|g| g.object_id).collect();
    let cfg = policy.config();
    let (metrics, actions, path) = play(
        env,
        policy,
        episode,
        rng,
        |obs, prev, mask| observation_input(obs, &goal_ids, prev, mask, cfg),
        |r| (r.observations, r.done, r.metrics),
    )?;
    Ok(Rollout {
        metrics,
        actions,
        path,
    })
}

/// A played episode: its final measures, actions and feet positions.
pub(crate) type Played<M> = (M, Vec<u32>, Vec<[f32; 3]>);

/// A policy's episode in any task's env: `input` makes the policy's input
/// from an observation, the previous action (`actions` at the start) and the
/// mask (0 at the start, 1 after); `outcome` reads a step's observation,
/// whether it ended the episode, and its measures. The final measures, the
/// actions (task ids) and the feet positions, the start first.
pub(crate) fn play<E: Env>(
    env: &mut E,
    policy: &Policy<f32>,
    episode: &E::Episode,
    mut rng: Option<&mut Pcg64Mcg>,
    input: impl Fn(&Observations, usize, f32) -> Result<homeseek_learn::PolicyInput<f32>>,
    outcome: impl Fn(E::Step) -> (Observations, bool, E::Metrics),
) -> Result<Played<E::Metrics>> {
    let mut obs = env.reset(episode)?;
    let mut hidden = policy.initial_hidden(1);
    let mut prev = policy.config().actions;
    let mut mask = 0.0;
    let mut actions = Vec::new();
    let mut path: Vec<[f32; 3]> = env.pose().map(|p| p.position.into()).into_iter().collect();
    loop {
        let x = input(&obs, prev, mask)?;
        let a = policy.act(&x, &mut hidden, rng.as_deref_mut())?[0];
        let (next, done, metrics) = outcome(env.step_id(a as u32)?);
        actions.push(a as u32);
        if let Some(p) = env.pose() {
            path.push(p.position.into());
        }
        if done {
            return Ok((metrics, actions, path));
        }
        obs = next;
        prev = a;
        mask = 1.0;
    }
}

/// Evaluates a policy on episodes of one scene, each episode with its own
/// [`sampling_stream`] when `sample` (so the result does not depend on the
/// episodes' order).
pub fn evaluate_policy(
    env: &mut ObjectNavEnv<'_>,
    policy: &Policy<f32>,
    episodes: &[ObjectNavEpisode],
    sample: bool,
) -> Result<Vec<Rollout>> {
    episodes
        .iter()
        .map(|e| {
            let mut rng = sampling_stream();
            evaluate_episode(env, policy, e, sample.then_some(&mut rng))
        })
        .collect()
}
