//! Behaviour-cloning labels and inflection weights from a `reference_replay`.
//!
//! The observation after replay step `t` is trained on the action of step
//! `t + 1` (step 0 is the synthetic start). A step is an *inflection* when its
//! label differs from the previous step's label; it then weighs
//! `N_actions / N_inflections` (kept as a float), other steps 1. This is the
//! alignment the paper means: Habitat-Web's sensor compared the two previous
//! actions, so its weights lagged the labels by one step.

use crate::action::TaskKind;
use crate::error::TaskError;
use crate::schema::ReplayStep;

/// One trajectory's training labels (action ids) and per-step weights.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingSequence {
    /// The action taken from each recorded state (ids in the task's space).
    pub labels: Vec<u32>,
    /// The inflection weight of each step.
    pub weights: Vec<f32>,
}

/// The labels of a replay: the action ids of steps 1.. (the synthetic start
/// step has no action of its own). Unknown names are errors naming the step.
pub fn replay_labels(kind: TaskKind, replay: &[ReplayStep]) -> Result<Vec<u32>, TaskError> {
    replay
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, s)| {
            let a = kind
                .action_by_name(&s.action)
                .map_err(|e| TaskError::InvalidEpisode {
                    episode: format!("replay step {i}"),
                    problem: e.to_string(),
                })?;
            kind.id(a)
        })
        .collect()
}

/// Whether each step starts a new run of labels (the first step does).
fn starts(labels: &[u32]) -> impl Iterator<Item = bool> + '_ {
    let before = core::iter::once(None).chain(labels.iter().map(Some));
    labels.iter().zip(before).map(|(l, prev)| prev != Some(l))
}

/// `N_actions / N_inflections` over trajectories, each trajectory's first step
/// counting as an inflection; `None` when there are no actions.
pub fn inflection_coefficient(trajectories: &[Vec<u32>]) -> Option<f64> {
    let actions: usize = trajectories.iter().map(Vec::len).sum();
    let inflections: usize = trajectories
        .iter()
        .map(|t| starts(t).filter(|&s| s).count())
        .sum();
    (inflections > 0).then(|| actions as f64 / inflections as f64)
}

/// The weights of one trajectory for coefficient `coef`: `coef` where the
/// label changes from the previous step's, 1 elsewhere (and at the first step).
///
/// ```
/// use homeseek_tasks::{TrainingSequence, training_sequence};
/// let s = training_sequence(vec![1, 1, 2, 2, 2, 0], 3.0);
/// assert_eq!(s.weights, vec![1.0, 1.0, 3.0, 1.0, 1.0, 3.0]);
/// ```
pub fn training_sequence(labels: Vec<u32>, coef: f64) -> TrainingSequence {
    let weights = starts(&labels)
        .enumerate()
        .map(|(t, s)| if s && t > 0 { coef as f32 } else { 1.0 })
        .collect();
    TrainingSequence { labels, weights }
}
