//! Pick-and-Place observations as policy inputs, demonstrations as
//! training trajectories, and a policy's rollout.

use std::collections::BTreeSet;

use homeseek_learn::{Policy, PolicyConfig, PolicyInput, Trajectory};
use homeseek_tasks::{
    Env, Observations, PickPlaceEnv, PickPlaceEpisode, PickPlaceMetrics, TaskKind,
};
use rand_pcg::Pcg64Mcg;

use crate::adapter::{demo_labels, observation_input, replay_trajectory};
use crate::error::{ExperimentError, Result};
use crate::rollout::{play, replay_actions_and_path};

/// One Pick-and-Place observation as a policy input row: RGB, depth, GPS,
/// compass and the previous action as [`observation_input`] makes them,
/// plus the instruction's tokens (their length is the tokens up to the
/// padding, at least one).
///
/// ```
/// use homeseek_experiment::{ExperimentConfig, Preset, Task, pickplace_observation_input};
/// use homeseek_tasks::{Observations, instruction_tokens};
///
/// let mut cfg = ExperimentConfig::preset_for(Task::PickPlace, Preset::Tiny).unwrap().policy_config();
/// cfg.image_size = [2, 2];
/// let obs = Observations {
///     size: [2, 2],
///     rgb: Some(vec![[255, 0, 0]; 4]),
///     depth: Some(vec![0.5; 4]),
///     semantic: None,
///     gps: [0.0, 0.0],
///     compass: 0.0,
///     objectgoal: 0,
///     instruction_tokens: instruction_tokens("place the mug on the table"),
///     previous_action: None,
/// };
/// let row = pickplace_observation_input(&obs, cfg.actions, 0.0, &cfg)?;
/// let (tokens, lengths) = row.instruction.unwrap();
/// assert_eq!((tokens.len(), lengths), (11, vec![6]));
/// # Ok::<(), homeseek_experiment::ExperimentError>(())
/// ```
pub fn pickplace_observation_input(
    obs: &Observations,
    prev_action: usize,
    mask: f32,
    cfg: &PolicyConfig,
) -> Result<PolicyInput<f32>> {
    let mut row = observation_input(obs, &BTreeSet::new(), prev_action, mask, cfg)?;
    row.instruction = instruction_of(&obs.instruction_tokens, cfg)?;
    Ok(row)
}

/// The instruction input of one sequence.
fn instruction_of(tokens: &[u32], cfg: &PolicyConfig) -> Result<Option<(Vec<usize>, Vec<usize>)>> {
    if cfg.instruction_vocab == 0 {
        return Ok(None);
    }
    if tokens.is_empty() {
        return Err(ExperimentError::Mismatch(
            "the policy needs an instruction and the observation has none".into(),
        ));
    }
    let length = tokens.iter().rposition(|&t| t != 0).map_or(1, |i| i + 1);
    Ok(Some((
        tokens.iter().map(|&t| t as usize).collect(),
        vec![length],
    )))
}

/// Replays a Pick-and-Place demonstration through the env with its sensors
/// on (physics replayed too), rendering the observation of every recorded
/// state: the training trajectory and its labels as task action ids.
pub fn pickplace_demo_trajectory(
    env: &mut PickPlaceEnv<'_>,
    episode: &PickPlaceEpisode,
    cfg: &PolicyConfig,
) -> Result<(Trajectory, Vec<u32>)> {
    let labels = demo_labels(
        TaskKind::PickPlace,
        &episode.episode_id,
        episode.reference_replay.as_deref(),
    )?;
    let obs = env.reset(episode)?;
    let (mut trajectory, labels) = replay_trajectory(
        labels,
        obs,
        cfg,
        |label| Ok(env.step_id(label)?.observations),
        |obs, prev, mask| observation_input(obs, &BTreeSet::new(), prev, mask, cfg),
    )?;
    trajectory.input.instruction = instruction_of(&episode.instruction.instruction_tokens, cfg)?;
    Ok((trajectory, labels))
}

/// A Pick-and-Place episode as an agent played it.
#[derive(Clone, Debug)]
pub struct PickPlaceRollout {
    /// The final measures.
    pub metrics: PickPlaceMetrics,
    /// The actions taken (task ids 0-8).
    pub actions: Vec<u32>,
    /// Feet positions, the start first.
    pub path: Vec<[f32; 3]>,
}

impl PickPlaceRollout {
    /// A demonstration's rollout, read back from its replay.
    pub fn of_demo(d: &homeseek_tasks::PickPlaceDemonstration) -> Result<PickPlaceRollout> {
        let steps = d.episode.reference_replay.as_deref().unwrap_or_default();
        let (actions, path) = replay_actions_and_path(TaskKind::PickPlace, steps)?;
        Ok(PickPlaceRollout {
            metrics: d.metrics.clone(),
            actions,
            path,
        })
    }

    /// How often each of Pick-and-Place's nine actions was taken.
    pub fn action_counts(&self) -> [u64; 9] {
        let mut n = [0u64; 9];
        for &a in &self.actions {
            if let Some(c) = n.get_mut(a as usize) {
                *c += 1;
            }
        }
        n
    }
}

/// Runs a policy on a Pick-and-Place episode, acting greedily or sampling
/// from `rng`.
pub fn evaluate_pickplace_episode(
    env: &mut PickPlaceEnv<'_>,
    policy: &Policy<f32>,
    episode: &PickPlaceEpisode,
    rng: Option<&mut Pcg64Mcg>,
) -> Result<PickPlaceRollout> {
    let cfg = policy.config();
    let (metrics, actions, path) = play(
        env,
        policy,
        episode,
        rng,
        |obs, prev, mask| pickplace_observation_input(obs, prev, mask, cfg),
        |r| (r.observations, r.done, r.metrics),
    )?;
    Ok(PickPlaceRollout {
        metrics,
        actions,
        path,
    })
}

/// Evaluates a policy on Pick-and-Place episodes of one home, each episode
/// with its own [`crate::sampling_stream`] when `sample` (as `homeseek run`
/// evaluates, so a run's checkpoint scores the same again).
pub fn evaluate_pickplace_policy(
    env: &mut PickPlaceEnv<'_>,
    policy: &Policy<f32>,
    episodes: &[PickPlaceEpisode],
    sample: bool,
) -> Result<Vec<PickPlaceRollout>> {
    episodes
        .iter()
        .map(|e| {
            let mut rng = crate::rollout::sampling_stream();
            evaluate_pickplace_episode(env, policy, e, sample.then_some(&mut rng))
        })
        .collect()
}
