//! Behaviour cloning with inflection weighting: the paper's IL recipe.

use homeseek_learn::{
    Checkpoint, EpochStats, Policy, PolicyConfig, Trainer, TrainerConfig, Trajectory,
};
use homeseek_tasks::{inflection_coefficient, training_sequence};
use rand_pcg::Pcg64Mcg;

use crate::error::{ExperimentError, Result};

/// A policy learning from demonstrations: the trajectories with their
/// inflection weights, the policy, and the trainer (optimiser state).
///
/// The weights follow the paper: a step where the action changes weighs
/// `coefficient` (the dataset's steps over its inflection points), every
/// other step 1. The policy's initial weights come from the trainer's seed.
pub struct BehaviourCloning {
    trajectories: Vec<Trajectory>,
    coefficient: f64,
    steps: usize,
    policy: Policy<f32>,
    trainer: Trainer,
}

impl BehaviourCloning {
    /// Weights the trajectories (each with its labels as task action ids,
    /// as [`crate::demo_trajectory`] returns them) and builds the policy.
    pub fn new(
        demos: Vec<(Trajectory, Vec<u32>)>,
        policy: &PolicyConfig,
        trainer: &TrainerConfig,
    ) -> Result<BehaviourCloning> {
        if demos.is_empty() {
            return Err(ExperimentError::Mismatch(
                "no demonstrations to train on".into(),
            ));
        }
        let (mut trajectories, labels): (Vec<_>, Vec<_>) = demos.into_iter().unzip();
        let coefficient = inflection_coefficient(&labels).ok_or_else(|| {
            ExperimentError::Mismatch("the demonstrations hold no actions".into())
        })?;
        for (t, l) in trajectories.iter_mut().zip(&labels) {
            t.weights = training_sequence(l.clone(), coefficient).weights;
        }
        let mut rng = Pcg64Mcg::new(trainer.seed as u128 + 17);
        let policy = Policy::<f32>::new(policy, &mut rng)?;
        let trainer = Trainer::new(trainer.clone())?;
        Ok(BehaviourCloning {
            steps: labels.iter().map(Vec::len).sum(),
            trajectories,
            coefficient,
            policy,
            trainer,
        })
    }

    /// Tells the trainer how many epochs will follow: with the trainer's
    /// `lr_decay` the rate then falls linearly to 0 over exactly their
    /// optimiser steps (call it before the first [`BehaviourCloning::epoch`]).
    /// Returns those steps.
    pub fn plan(&mut self, epochs: usize) -> u64 {
        self.trainer
            .plan(self.policy.config(), &self.trajectories, epochs as u64)
    }

    /// One pass over every trajectory.
    pub fn epoch(&mut self) -> Result<EpochStats> {
        Ok(self
            .trainer
            .train_epoch(&mut self.policy, &self.trajectories)?)
    }

    /// The policy as trained so far.
    pub fn policy(&self) -> &Policy<f32> {
        &self.policy
    }

    /// A checkpoint of the policy and optimiser now.
    pub fn checkpoint(&self) -> Result<Checkpoint> {
        Ok(self.trainer.checkpoint(&self.policy)?)
    }

    /// The inflection weighting coefficient.
    pub fn coefficient(&self) -> f64 {
        self.coefficient
    }

    /// Trajectories trained on.
    pub fn trajectories(&self) -> usize {
        self.trajectories.len()
    }

    /// Their steps in total.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The policy, ending training.
    pub fn into_policy(self) -> Policy<f32> {
        self.policy
    }
}
