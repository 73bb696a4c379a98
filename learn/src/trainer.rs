//! Behaviour cloning: batches of fixed-length chunks from many trajectories,
//! the hidden state carried (detached) from chunk to chunk, masks at episode
//! starts, inflection-weighted cross-entropy, Adam with gradient clipping,
//! and checkpoints that resume bit for bit.

use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec;
use alloc::vec::Vec;

use rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::checkpoint::{load_safetensors, to_safetensors};
use crate::error::LearnError;
use crate::loss::weighted_cross_entropy;
use crate::optim::{Adam, clip_grad_norm};
use crate::param::{Module, Param};
use crate::policy::{Policy, PolicyConfig, PolicyInput};
use crate::schedule::LinearDecay;
use crate::tensor::Tensor;

/// One demonstration: its inputs (`steps = len`, `envs = 1`), the action
/// trained on at each step, and each step's weight.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// The inputs; `masks[0]` is 0 (the episode starts).
    pub input: PolicyInput<f32>,
    /// The action label per step.
    pub labels: Vec<usize>,
    /// The loss weight per step (inflection weights, or 1).
    pub weights: Vec<f32>,
}

/// How training runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainerConfig {
    /// Steps per chunk (truncated BPTT length).
    pub chunk: usize,
    /// Sequences per batch.
    pub envs: usize,
    /// Adam's learning rate (the paper's 1e-3 is for its batch; 2.5e-4 default).
    pub lr: f64,
    /// Gradient-norm clip (0.2).
    pub max_grad_norm: f64,
    /// Seed of the data order.
    pub seed: u64,
    /// Threads for one training step (see [`crate::with_threads`]): 1 is
    /// sequential. Deterministic for a given count.
    #[serde(default = "one_thread")]
    pub threads: usize,
    /// Decay the learning rate linearly from `lr` to 0 over the whole
    /// training, one step per optimiser step (the ObjectNav IL trainer's
    /// `LambdaLR`). The trainer needs the total first: [`Trainer::plan`].
    #[serde(default, skip_serializing_if = "is_false")]
    pub lr_decay: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn one_thread() -> usize {
    1
}

impl Default for TrainerConfig {
    fn default() -> Self {
        TrainerConfig {
            chunk: 32,
            envs: 8,
            lr: 2.5e-4,
            max_grad_norm: 0.2,
            seed: 0,
            threads: 1,
            lr_decay: false,
        }
    }
}

/// What one epoch did.
#[derive(Clone, Debug, PartialEq)]
pub struct EpochStats {
    /// Mean loss over the epoch's chunks.
    pub loss: f64,
    /// Optimiser steps taken.
    pub chunks: usize,
    /// Fraction of real (non-padding) steps whose greedy action equals the label.
    pub accuracy: f64,
}

/// The behaviour-cloning trainer.
#[derive(Clone, Debug)]
pub struct Trainer {
    config: TrainerConfig,
    adam: Adam<f32>,
    epoch: u64,
    /// The optimiser steps the learning rate decays over ([`Trainer::plan`]).
    decay_steps: Option<u64>,
}

/// The checkpoint format this build writes; `resume` reads it and refuses
/// any other (a newer homeseek's, or a file that is no checkpoint).
pub const CHECKPOINT_FORMAT: &str = "homeseek-learn checkpoint v1";

#[derive(Serialize, Deserialize)]
struct CheckpointMeta {
    format: String,
    policy: PolicyConfig,
    trainer: TrainerConfig,
    epoch: u64,
    adam_steps: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    decay_steps: Option<u64>,
}

/// A saved policy and trainer: safetensors (the policy's parameters under
/// PyTorch-style names, and Adam's moments under `optimizer.m.*` /
/// `optimizer.v.*`) plus JSON (the policy config, trainer config, epoch and
/// Adam's step count).
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The safetensors bytes.
    pub tensors: Vec<u8>,
    /// The JSON metadata.
    pub meta: String,
}

fn row_copy<T: Copy>(dst: &mut [T], src: &[T], width: usize, to: usize, from: usize) {
    dst[to * width..][..width].copy_from_slice(&src[from * width..][..width]);
}

/// Builds a `[steps, envs]` batch: row `t · envs + n` is `picks[..]` =
/// `(trajectory, step)`, or padding (`None`: zeros, an episode start, weight 0).
fn gather(
    cfg: &PolicyConfig,
    data: &[Trajectory],
    picks: &[Option<(usize, usize)>],
    steps: usize,
    envs: usize,
) -> (PolicyInput<f32>, Vec<usize>, Vec<f32>) {
    let rows = steps * envs;
    let [h, w] = cfg.image_size;
    let image = |get: fn(&PolicyInput<f32>) -> Option<&Tensor<f32>>, on: bool, ch: usize| {
        on.then(|| {
            let mut t = Tensor::zeros(vec![rows, ch, h, w]);
            for (r, p) in picks.iter().enumerate() {
                if let Some((i, s)) = *p
                    && let Some(src) = get(&data[i].input)
                {
                    row_copy(t.data_mut(), src.data(), ch * h * w, r, s);
                }
            }
            t
        })
    };
    let rgb = image(|x| x.rgb.as_ref(), cfg.rgb, 3);
    let depth = image(|x| x.depth.as_ref(), cfg.depth, 1);
    let semantic_mask = image(|x| x.semantic_mask.as_ref(), cfg.semantic_mask, 1);
    let gps = cfg.gps.then(|| {
        let mut t = Tensor::zeros(vec![rows, 2]);
        for (r, p) in picks.iter().enumerate() {
            if let Some((i, s)) = *p
                && let Some(g) = &data[i].input.gps
            {
                row_copy(t.data_mut(), g.data(), 2, r, s);
            }
        }
        t
    });
    let pick = |r: usize| picks[r];
    let scalar = |f: &dyn Fn(&Trajectory, usize) -> f32, pad: f32| -> Vec<f32> {
        (0..rows)
            .map(|r| pick(r).map_or(pad, |(i, s)| f(&data[i], s)))
            .collect()
    };
    let compass = cfg
        .compass
        .then(|| scalar(&|t, s| t.input.compass.as_ref().map_or(0.0, |c| c[s]), 0.0));
    let goal = (cfg.goal_categories > 0).then(|| {
        (0..rows)
            .map(|r| pick(r).map_or(0, |(i, s)| data[i].input.goal.as_ref().map_or(0, |g| g[s])))
            .collect()
    });
    let prev_action = (0..rows)
        .map(|r| pick(r).map_or(cfg.actions, |(i, s)| data[i].input.prev_action[s]))
        .collect();
    let masks = scalar(&|t, s| t.input.masks[s], 0.0);
    let labels = (0..rows)
        .map(|r| pick(r).map_or(0, |(i, s)| data[i].labels[s]))
        .collect();
    let weights = scalar(&|t, s| t.weights[s], 0.0);
    let instruction = (cfg.instruction_vocab > 0).then(|| {
        // One instruction per sequence: the trajectory of its first real row.
        let mut tokens = Vec::new();
        let mut lengths = Vec::new();
        let width = data
            .iter()
            .filter_map(|t| t.input.instruction.as_ref().map(|i| i.0.len()))
            .max()
            .unwrap_or(1)
            .max(1);
        for n in 0..envs {
            let owner = (0..steps).find_map(|t| picks[t * envs + n]).map(|p| p.0);
            let (tk, len) = owner
                .and_then(|i| data[i].input.instruction.as_ref())
                .map_or((vec![0; width], 1), |(tk, l)| {
                    let mut v = tk.clone();
                    v.resize(width, 0);
                    (v, l[0].max(1))
                });
            tokens.extend(tk);
            lengths.push(len.min(width));
        }
        (tokens, lengths)
    });
    (
        PolicyInput {
            steps,
            envs,
            rgb,
            depth,
            semantic_mask,
            gps,
            compass,
            goal,
            prev_action,
            instruction,
            masks,
        },
        labels,
        weights,
    )
}

/// How one epoch deals trajectories to the batch's streams: shuffled by
/// (seed, epoch), dealt round robin, each stream playing its trajectories
/// back to back, chunk by chunk. Training and [`Trainer::plan`] deal alike.
struct Dealer {
    chunk: usize,
    envs: usize,
    /// A policy with an instruction starts each trajectory in a fresh chunk.
    one_per_chunk: bool,
    queues: Vec<Vec<usize>>,
    /// Per stream: (position in its queue, step within the trajectory).
    cursor: Vec<(usize, usize)>,
}

impl Dealer {
    fn new(config: &TrainerConfig, epoch: u64, data: &[Trajectory], policy: &PolicyConfig) -> Self {
        let (chunk, envs) = (config.chunk, config.envs);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(
            config.seed ^ epoch.wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        let mut order: Vec<usize> = (0..data.len()).collect();
        for i in (1..order.len()).rev() {
            let j = (rng.next_u64() % (i as u64 + 1)) as usize;
            order.swap(i, j);
        }
        let mut queues: Vec<Vec<usize>> = vec![Vec::new(); envs];
        for (k, &i) in order.iter().enumerate() {
            queues[k % envs].push(i);
        }
        Dealer {
            chunk,
            envs,
            one_per_chunk: policy.instruction_vocab > 0,
            queues,
            cursor: vec![(0, 0); envs],
        }
    }

    /// The next chunk's `(trajectory, step)` per `(t, stream)` slot (row
    /// `t * envs + stream`), `None` for padding; `None` once all are dealt.
    fn next_chunk(&mut self, data: &[Trajectory]) -> Option<Vec<Option<(usize, usize)>>> {
        let (chunk, envs) = (self.chunk, self.envs);
        let mut picks = vec![None; chunk * envs];
        let mut any = false;
        for n in 0..envs {
            let mut started_here = false;
            for t in 0..chunk {
                let (q, s) = self.cursor[n];
                let Some(&traj) = self.queues[n].get(q) else {
                    break;
                };
                if s == 0 && t > 0 && self.one_per_chunk && started_here {
                    break;
                }
                if s == 0 {
                    started_here = true;
                }
                picks[t * envs + n] = Some((traj, s));
                any = true;
                let last = s + 1 == data[traj].labels.len();
                self.cursor[n] = if last { (q + 1, 0) } else { (q, s + 1) };
                if self.one_per_chunk && last {
                    break;
                }
            }
        }
        any.then_some(picks)
    }
}

impl Trainer {
    /// A trainer with a fresh optimiser.
    pub fn new(config: TrainerConfig) -> Result<Self, LearnError> {
        if config.chunk == 0 || config.envs == 0 {
            return Err(LearnError::Config(format!(
                "chunk {} and envs {} must be positive",
                config.chunk, config.envs
            )));
        }
        if !(config.lr.is_finite() && config.lr > 0.0) {
            return Err(LearnError::Config(format!(
                "lr {} must be positive",
                config.lr
            )));
        }
        let adam = Adam::new(config.lr);
        Ok(Trainer {
            config,
            adam,
            epoch: 0,
            decay_steps: None,
        })
    }

    /// The config.
    pub fn config(&self) -> &TrainerConfig {
        &self.config
    }

    /// Epochs completed.
    pub fn epoch(&self) -> u64 {
        self.epoch
    }

    /// Counts the optimiser steps of the next `epochs` epochs over `data`
    /// (the dealing is known in advance) and, when the config asks for
    /// `lr_decay`, decays the rate to 0 over the steps taken so far plus
    /// those.
    ///
    /// ```
    /// use homeseek_learn::{Trainer, TrainerConfig, PolicyConfig};
    /// let config = TrainerConfig { lr_decay: true, ..TrainerConfig::default() };
    /// let mut trainer = Trainer::new(config)?;
    /// // No data: no steps, and the plan says so.
    /// assert_eq!(trainer.plan(&PolicyConfig::objectnav(), &[], 3), 0);
    /// # Ok::<(), homeseek_learn::LearnError>(())
    /// ```
    pub fn plan(&mut self, policy: &PolicyConfig, data: &[Trajectory], epochs: u64) -> u64 {
        let mut steps = 0u64;
        for e in self.epoch..self.epoch + epochs {
            let mut dealer = Dealer::new(&self.config, e, data, policy);
            while dealer.next_chunk(data).is_some() {
                steps += 1;
            }
        }
        if self.config.lr_decay {
            self.decay_steps = Some(self.adam.steps() + steps);
        }
        steps
    }

    /// Checks trajectories against the policy's inputs.
    fn check(policy: &Policy<f32>, data: &[Trajectory]) -> Result<(), LearnError> {
        for (i, t) in data.iter().enumerate() {
            let n = t.labels.len();
            if n == 0 || t.input.steps != n || t.input.envs != 1 || t.weights.len() != n {
                return Err(LearnError::Shape(format!(
                    "trajectory {i}: {} labels, {} weights, input {}×{}",
                    n,
                    t.weights.len(),
                    t.input.steps,
                    t.input.envs
                )));
            }
            if let Some(bad) = t.labels.iter().find(|&&a| a >= policy.config().actions) {
                return Err(LearnError::Shape(format!(
                    "trajectory {i}: label {bad} out of range"
                )));
            }
        }
        Ok(())
    }

    /// One pass over `data`: trajectories shuffled by (seed, epoch) and dealt
    /// to `envs` streams; each stream plays its trajectories back to back
    /// (an episode start resets the hidden state through its mask; a policy
    /// with an instruction starts each trajectory in a fresh chunk), chunk by
    /// chunk, with one optimiser step per chunk.
    pub fn train_epoch(
        &mut self,
        policy: &mut Policy<f32>,
        data: &[Trajectory],
    ) -> Result<EpochStats, LearnError> {
        let threads = self.config.threads;
        crate::real::with_threads(threads, || self.train_epoch_here(policy, data))
    }

    fn train_epoch_here(
        &mut self,
        policy: &mut Policy<f32>,
        data: &[Trajectory],
    ) -> Result<EpochStats, LearnError> {
        Trainer::check(policy, data)?;
        let (chunk, envs) = (self.config.chunk, self.config.envs);
        let decay = match (self.config.lr_decay, self.decay_steps) {
            (false, _) => None,
            (true, Some(total)) => Some(LinearDecay {
                lr: self.config.lr,
                total,
            }),
            (true, None) => {
                return Err(LearnError::Config(
                    "lr_decay needs the total steps first: call Trainer::plan".into(),
                ));
            }
        };
        let mut dealer = Dealer::new(&self.config, self.epoch, data, policy.config());
        let mut hidden = policy.initial_hidden(envs);
        let (mut loss_sum, mut chunks, mut correct, mut real) = (0.0, 0usize, 0usize, 0usize);
        while let Some(picks) = dealer.next_chunk(data) {
            if let Some(d) = decay {
                self.adam.lr = d.at(self.adam.steps());
            }
            let (input, labels, weights) = gather(policy.config(), data, &picks, chunk, envs);
            policy.zero_grad();
            let (logits, h, cache) = policy.forward(&input, &hidden)?;
            let (loss, dlogits) = weighted_cross_entropy(&logits, &labels, &weights)?;
            policy.backward(&input, &cache, &dlogits)?;
            clip_grad_norm(&mut policy.params_mut(), self.config.max_grad_norm);
            self.adam.step(&mut policy.params_mut())?;
            hidden = h; // carried on, detached: no gradient flows back into it
            let a = policy.config().actions;
            for (r, p) in picks.iter().enumerate() {
                if p.is_some() {
                    real += 1;
                    let l = &logits.data()[r * a..][..a];
                    let best = (0..a)
                        .max_by(|&i, &j| l[i].total_cmp(&l[j]).then(j.cmp(&i)))
                        .unwrap_or(0);
                    correct += usize::from(best == labels[r]);
                }
            }
            loss_sum += loss;
            chunks += 1;
        }
        self.epoch += 1;
        Ok(EpochStats {
            loss: loss_sum / chunks.max(1) as f64,
            chunks,
            accuracy: correct as f64 / real.max(1) as f64,
        })
    }

    /// Saves the policy with this trainer's state (resume with [`Trainer::resume`]).
    pub fn checkpoint(&self, policy: &Policy<f32>) -> Result<Checkpoint, LearnError> {
        let mut params: Vec<&Param<f32>> = policy.params();
        let moments = self.adam.moments();
        let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
        let extra: Vec<Param<f32>> = if moments.is_empty() {
            Vec::new()
        } else {
            names
                .iter()
                .zip(moments)
                .flat_map(|(name, (m, v))| {
                    [
                        Param::new(format!("optimizer.m.{name}"), m.clone()),
                        Param::new(format!("optimizer.v.{name}"), v.clone()),
                    ]
                })
                .collect()
        };
        params.extend(extra.iter());
        let meta = CheckpointMeta {
            format: CHECKPOINT_FORMAT.into(),
            policy: policy.config().clone(),
            trainer: self.config.clone(),
            epoch: self.epoch,
            adam_steps: self.adam.steps(),
            decay_steps: self.decay_steps,
        };
        Ok(Checkpoint {
            tensors: to_safetensors(&params)?,
            meta: serde_json::to_string_pretty(&meta)
                .map_err(|e| LearnError::Checkpoint(e.to_string()))?,
        })
    }

    /// Rebuilds the policy and the trainer from a checkpoint: training goes
    /// on exactly as if it had never stopped.
    pub fn resume(ckpt: &Checkpoint) -> Result<(Policy<f32>, Trainer), LearnError> {
        let meta: CheckpointMeta = serde_json::from_str(&ckpt.meta)
            .map_err(|e| LearnError::Checkpoint(format!("bad checkpoint metadata: {e}")))?;
        if meta.format != CHECKPOINT_FORMAT {
            return Err(LearnError::Checkpoint(format!(
                "checkpoint format {:?}: this build reads {CHECKPOINT_FORMAT:?} (a newer homeseek's checkpoint?)",
                meta.format
            )));
        }
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
        let mut policy = Policy::<f32>::new(&meta.policy, &mut rng)?;
        let mut trainer = Trainer::new(meta.trainer)?;
        trainer.epoch = meta.epoch;
        trainer.decay_steps = meta.decay_steps;
        let shapes: Vec<(String, Vec<usize>)> = policy
            .params()
            .iter()
            .map(|p| (p.name.clone(), p.value.shape().to_vec()))
            .collect();
        let mut moments: Vec<Param<f32>> = if meta.adam_steps > 0 {
            shapes
                .iter()
                .flat_map(|(name, shape)| {
                    [
                        Param::new(format!("optimizer.m.{name}"), Tensor::zeros(shape.clone())),
                        Param::new(format!("optimizer.v.{name}"), Tensor::zeros(shape.clone())),
                    ]
                })
                .collect()
        } else {
            Vec::new()
        };
        {
            let mut all: Vec<&mut Param<f32>> = policy.params_mut();
            all.extend(moments.iter_mut());
            load_safetensors(&ckpt.tensors, &mut all)?;
        }
        if meta.adam_steps > 0 {
            let pairs = moments
                .chunks_exact(2)
                .map(|mv| (mv[0].value.clone(), mv[1].value.clone()))
                .collect();
            trainer.adam.restore(meta.adam_steps, pairs)?;
        }
        Ok((policy, trainer))
    }

    /// Loads only the policy of a checkpoint (for evaluation).
    pub fn load_policy(ckpt: &Checkpoint) -> Result<Policy<f32>, LearnError> {
        Trainer::resume(ckpt).map(|(p, _)| p)
    }
}
