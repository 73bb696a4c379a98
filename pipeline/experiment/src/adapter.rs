//! Observations as policy inputs: the one place where a task's sensors
//! meet the network's tensors.

use std::collections::BTreeSet;

use homeseek_geometry::InstanceId;
use homeseek_learn::{PolicyConfig, PolicyInput, Tensor, Trajectory};
use homeseek_tasks::{Env, ObjectNavEnv, ObjectNavEpisode, Observations, TaskKind, replay_labels};

use crate::error::{ExperimentError, Result};

/// One observation as a policy input row (`steps = envs = 1`): RGB scaled
/// to [0, 1] channel-first, depth in metres, the semantic sensor as a mask
/// of the episode's goal instances, GPS, compass, goal category, the
/// previous action (`cfg.actions` at the start) and the episode mask
/// (0 at the start, 1 after).
///
/// ```
/// use std::collections::BTreeSet;
/// use homeseek_experiment::observation_input;
/// use homeseek_geometry::InstanceId;
/// use homeseek_learn::PolicyConfig;
/// use homeseek_tasks::Observations;
///
/// let mut cfg = PolicyConfig::objectnav();
/// cfg.image_size = [2, 2];
/// let obs = Observations {
///     size: [2, 2],
///     rgb: Some(vec![[255, 0, 0]; 4]),
///     depth: Some(vec![1.5; 4]),
///     semantic: Some(vec![7, 0, 7, 0]),
///     gps: [0.0, 0.0],
///     compass: 0.0,
///     objectgoal: 3,
///     instruction_tokens: Vec::new(),
///     previous_action: None,
/// };
/// let row = observation_input(&obs, &BTreeSet::from([InstanceId(7)]), cfg.actions, 0.0, &cfg)?;
/// assert_eq!(row.semantic_mask.unwrap().data(), &[1.0, 0.0, 1.0, 0.0]);
/// assert_eq!(&row.rgb.unwrap().data()[..4], &[1.0; 4]);
/// # Ok::<(), homeseek_experiment::ExperimentError>(())
/// ```
pub fn observation_input(
    obs: &Observations,
    goal_ids: &BTreeSet<InstanceId>,
    prev_action: usize,
    mask: f32,
    cfg: &PolicyConfig,
) -> Result<PolicyInput<f32>> {
    let [h, w] = cfg.image_size;
    if obs.size != [w as u32, h as u32] {
        return Err(ExperimentError::Mismatch(format!(
            "observation is {}x{}, the policy takes {w}x{h}",
            obs.size[0], obs.size[1]
        )));
    }
    let missing = |what: &str| ExperimentError::Mismatch(format!("the policy needs {what}"));
    let px = h * w;
    let rgb = match (&obs.rgb, cfg.rgb) {
        (Some(rgb), true) => {
            let mut d = vec![0.0f32; 3 * px];
            for (i, p) in rgb.iter().enumerate() {
                for c in 0..3 {
                    d[c * px + i] = p[c] as f32 / 255.0;
                }
            }
            Some(Tensor::from_vec(vec![1, 3, h, w], d)?)
        }
        (_, false) => None,
        (None, true) => return Err(missing("RGB")),
    };
    let depth = match (&obs.depth, cfg.depth) {
        (Some(d), true) => Some(Tensor::from_vec(vec![1, 1, h, w], d.clone())?),
        (_, false) => None,
        (None, true) => return Err(missing("depth")),
    };
    let semantic_mask = match (&obs.semantic, cfg.semantic_mask) {
        (Some(s), true) => Some(Tensor::from_vec(
            vec![1, 1, h, w],
            s.iter()
                .map(|&id| {
                    if goal_ids.contains(&InstanceId(id)) {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect(),
        )?),
        (_, false) => None,
        (None, true) => return Err(missing("the semantic sensor")),
    };
    Ok(PolicyInput {
        steps: 1,
        envs: 1,
        rgb,
        depth,
        semantic_mask,
        gps: cfg
            .gps
            .then(|| Tensor::from_vec(vec![1, 2], obs.gps.to_vec()))
            .transpose()?,
        compass: cfg.compass.then(|| vec![obs.compass]),
        goal: (cfg.goal_categories > 0).then(|| vec![obs.objectgoal as usize]),
        prev_action: vec![prev_action],
        instruction: None,
        masks: vec![mask],
    })
}

/// Stacks single-row inputs (all made by [`observation_input`] for one
/// policy, so every row has the same tensors) into one `[T, 1]` input.
fn stack(rows: &[PolicyInput<f32>]) -> Result<PolicyInput<f32>> {
    let t = rows.len();
    let cat =
        |get: &dyn Fn(&PolicyInput<f32>) -> Option<&Tensor<f32>>| -> Result<Option<Tensor<f32>>> {
            let Some(first) = rows.first().and_then(get) else {
                return Ok(None);
            };
            let mut shape = first.shape().to_vec();
            shape[0] = t;
            let mut data = Vec::with_capacity(first.len() * t);
            for r in rows {
                let row = get(r).ok_or_else(|| {
                    ExperimentError::Mismatch(
                        "rows of one trajectory differ in their inputs".into(),
                    )
                })?;
                data.extend_from_slice(row.data());
            }
            Ok(Some(Tensor::from_vec(shape, data)?))
        };
    Ok(PolicyInput {
        steps: t,
        envs: 1,
        rgb: cat(&|r| r.rgb.as_ref())?,
        depth: cat(&|r| r.depth.as_ref())?,
        semantic_mask: cat(&|r| r.semantic_mask.as_ref())?,
        gps: cat(&|r| r.gps.as_ref())?,
        compass: rows.first().and_then(|r| r.compass.as_ref()).map(|_| {
            rows.iter()
                .flat_map(|r| r.compass.clone().unwrap_or_default())
                .collect()
        }),
        goal: rows.first().and_then(|r| r.goal.as_ref()).map(|_| {
            rows.iter()
                .flat_map(|r| r.goal.clone().unwrap_or_default())
                .collect()
        }),
        prev_action: rows.iter().flat_map(|r| r.prev_action.clone()).collect(),
        instruction: None,
        masks: rows.iter().flat_map(|r| r.masks.clone()).collect(),
    })
}

/// Replays a demonstration through the env with its sensors on, rendering
/// the observation of every recorded state: the training trajectory (inputs
/// and labels; weights are 1 until [`crate::BehaviourCloning`] sets them)
/// and the labels as task action ids.
pub fn demo_trajectory(
    env: &mut ObjectNavEnv<'_>,
    episode: &ObjectNavEpisode,
    cfg: &PolicyConfig,
) -> Result<(Trajectory, Vec<u32>)> {
    let labels = demo_labels(
        TaskKind::ObjectNav,
        &episode.episode_id,
        episode.reference_replay.as_deref(),
    )?;
    let goal_ids: BTreeSet<InstanceId> = episode.goals.iter().map(|g| g.object_id).collect();
    let obs = env.reset(episode)?;
    replay_trajectory(
        labels,
        obs,
        cfg,
        |label| Ok(env.step_id(label)?.observations),
        |obs, prev, mask| observation_input(obs, &goal_ids, prev, mask, cfg),
    )
}

/// A demonstration's action labels (task ids); no replay or an empty one
/// is an error naming the episode.
pub(crate) fn demo_labels(
    kind: TaskKind,
    episode: &str,
    replay: Option<&[homeseek_tasks::ReplayStep]>,
) -> Result<Vec<u32>> {
    let replay = replay.ok_or_else(|| {
        ExperimentError::Mismatch(format!(
            "episode {episode}: no reference_replay (is this a demonstration dataset?)"
        ))
    })?;
    let labels = replay_labels(kind, replay)?;
    if labels.is_empty() {
        return Err(ExperimentError::Mismatch(format!(
            "episode {episode}: an empty demonstration"
        )));
    }
    Ok(labels)
}

/// The training trajectory of recorded `labels` from the observation `obs`
/// at the start: `row` makes each step's input from the observation, the
/// previous action (`cfg.actions` at the start) and the mask (0 at the
/// start, 1 after); `step` takes a label's action and gives the next
/// observation. Weights are 1 until [`crate::BehaviourCloning`] sets them.
pub(crate) fn replay_trajectory(
    labels: Vec<u32>,
    mut obs: Observations,
    cfg: &PolicyConfig,
    mut step: impl FnMut(u32) -> Result<Observations>,
    row: impl Fn(&Observations, usize, f32) -> Result<PolicyInput<f32>>,
) -> Result<(Trajectory, Vec<u32>)> {
    let mut rows = Vec::with_capacity(labels.len());
    for (t, &label) in labels.iter().enumerate() {
        let prev = if t == 0 {
            cfg.actions
        } else {
            labels[t - 1] as usize
        };
        rows.push(row(&obs, prev, if t == 0 { 0.0 } else { 1.0 })?);
        if t + 1 < labels.len() {
            obs = step(label)?;
        }
    }
    let input = stack(&rows)?;
    let n = labels.len();
    Ok((
        Trajectory {
            input,
            labels: labels.iter().map(|&l| l as usize).collect(),
            weights: vec![1.0; n],
        },
        labels,
    ))
}
