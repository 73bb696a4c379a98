//! `homeseek train` and `homeseek eval`: behaviour cloning on a
//! demonstration dataset, and a checkpoint evaluated on an episode dataset.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use homeseek_experiment::{
    ARTEFACT_SCHEMA, Aggregate, BehaviourCloning, EpochRecord, EvalEpisode, EvalMetrics,
    PickPlaceEvalMetrics, Task, TrainMetrics, demo_trajectory, evaluate_pickplace_policy,
    evaluate_policy, pickplace_demo_trajectory,
};
use homeseek_learn::{Checkpoint, Policy, PolicyConfig, Trainer, TrainerConfig, Trajectory};
use homeseek_tasks::{
    Action, Env, ObjectNavEnv, PickPlaceDataset, PickPlaceEnv, ReplayStep, SceneContext,
    TaskConfig, TaskKind,
};
use serde::{Deserialize, Serialize};

use crate::episodes::{SplitDataset, bar, episode_scene, read_split, read_split_of, scene_stem};
use crate::layout::write;

/// A training job (TOML).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The task the demonstrations are of: `"objectnav"` (the default) or
    /// `"pickplace"`.
    #[serde(default, skip_serializing_if = "Task::is_objectnav")]
    pub task: Task,
    /// Demonstration dataset root (`{split}/{split}.json.gz` + `content/`).
    pub demos: PathBuf,
    /// Its split.
    pub split: String,
    /// Folder of the scenes the episodes name.
    pub scenes: PathBuf,
    /// Output folder: `checkpoints/policy.*`, `train_metrics.json`.
    pub out: PathBuf,
    /// Epochs.
    pub epochs: usize,
    /// The policy (its `image_size` is the camera's resolution).
    pub policy: PolicyConfig,
    /// The trainer.
    pub trainer: TrainerConfig,
}

#[derive(Args)]
pub struct TrainArgs {
    /// The training config (TOML).
    #[arg(long)]
    config: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
pub struct EvalArgs {
    /// A checkpoint folder (with `policy.safetensors` and `checkpoint.json`).
    #[arg(long)]
    checkpoint: PathBuf,
    /// Episode dataset root.
    #[arg(long)]
    episodes: PathBuf,
    /// Its split.
    #[arg(long, default_value = "val")]
    split: String,
    /// Folder of the scenes.
    #[arg(long, default_value = "data/scene_datasets/homeseek")]
    scenes: PathBuf,
    /// Sample actions instead of acting greedily.
    #[arg(long)]
    sample: bool,
    /// Where to write per-episode and aggregate measures (JSON).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Where to write the policy's trajectories as a dataset (the episodes
    /// with a `reference_replay` each, the layout `demos gen` writes), for
    /// `homeseek view --episodes` to replay beside the map.
    #[arg(long)]
    trajectories: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The task a policy of `actions` outputs plays: ObjectNav has 6 actions,
/// Pick-and-Place 9.
fn task_of(actions: usize, what: &str) -> Result<Task> {
    if actions == TaskKind::ObjectNav.actions().len() {
        Ok(Task::ObjectNav)
    } else if actions == TaskKind::PickPlace.actions().len() {
        Ok(Task::PickPlace)
    } else {
        bail!(
            "{what}: a policy of {actions} actions; ObjectNav has {} and Pick-and-Place {}",
            TaskKind::ObjectNav.actions().len(),
            TaskKind::PickPlace.actions().len()
        )
    }
}

/// The task's sensors at the policy's resolution, as the policy sees them.
fn task_config(task: Task, policy: &PolicyConfig) -> TaskConfig {
    let [h, w] = policy.image_size;
    let base = match task {
        Task::ObjectNav => TaskConfig::objectnav(),
        Task::PickPlace => TaskConfig::pickplace(),
    };
    let mut t = base.with_resolution(w as u32, h as u32);
    t.sensor.rgb = policy.rgb;
    t.sensor.depth = policy.depth;
    t.sensor.semantic = policy.semantic_mask;
    t
}

/// The same task without sensors: enough to step and record a rollout.
fn blind(tc: &TaskConfig) -> TaskConfig {
    let mut blind = tc.clone();
    blind.sensor.rgb = false;
    blind.sensor.depth = false;
    blind.sensor.semantic = false;
    blind
}

/// The `reference_replay` of a rollout: its actions stepped again through a
/// blind env (the same steps bit for bit, physics included, the measures
/// aside), the start state first, as a demonstration records it.
fn trajectory<E: Env>(
    env: &mut E,
    episode: &E::Episode,
    actions: &[u32],
) -> Result<Vec<ReplayStep>> {
    env.reset(episode)?;
    let kind = env.config().kind;
    let mut steps = vec![env.record(Action::Stop).context("a running episode")?];
    for &id in actions {
        env.step_id(id)?;
        steps.push(env.record(kind.action(id)?).context("a running episode")?);
        if env.done() {
            break;
        }
    }
    Ok(steps)
}

/// Loads a checkpoint folder.
pub fn load_checkpoint(dir: &Path) -> Result<Checkpoint> {
    let tensors = dir.join("policy.safetensors");
    let meta = dir.join("checkpoint.json");
    Ok(Checkpoint {
        tensors: std::fs::read(&tensors)
            .with_context(|| format!("reading {}", tensors.display()))?,
        meta: std::fs::read_to_string(&meta)
            .with_context(|| format!("reading {}", meta.display()))?,
    })
}

/// Reads a demonstration split and renders every demonstration's
/// observations by replaying it: ObjectNav.
fn objectnav_demos(
    c: &TrainConfig,
    tc: &TaskConfig,
    json: bool,
) -> Result<Vec<(Trajectory, Vec<u32>)>> {
    let (_, parts) = read_split(&c.demos, &c.split)?;
    let progress = bar(episode_count(&parts), "demonstrations rendered", json);
    let mut demos = Vec::new();
    for (file, mut d) in parts {
        d.resolve_goals()?;
        let Some(first) = d.episodes.first() else {
            continue;
        };
        let scene = episode_scene(&c.scenes, &first.episode_id, &first.scene_id)?;
        let ctx = SceneContext::new(scene, tc)?;
        let mut env = ObjectNavEnv::new(&ctx, tc.clone())?;
        for e in &d.episodes {
            demos.push(
                demo_trajectory(&mut env, e, &c.policy)
                    .with_context(|| format!("{}: episode {}", file.display(), e.episode_id))?,
            );
            progress.inc(1);
        }
    }
    progress.finish_and_clear();
    Ok(demos)
}

/// [`objectnav_demos`] for Pick-and-Place: physics replayed with every
/// demonstration, the instruction beside each step.
fn pickplace_demos(
    c: &TrainConfig,
    tc: &TaskConfig,
    json: bool,
) -> Result<Vec<(Trajectory, Vec<u32>)>> {
    let (_, parts) = read_split_of::<PickPlaceDataset>(&c.demos, &c.split)?;
    let progress = bar(episode_count(&parts), "demonstrations rendered", json);
    let mut demos = Vec::new();
    for (file, d) in parts {
        let Some(first) = d.episodes.first() else {
            continue;
        };
        let scene = episode_scene(&c.scenes, &first.episode_id, &first.scene_id)?;
        let ctx = SceneContext::new(scene, tc)?;
        let mut env = PickPlaceEnv::new(&ctx, tc.clone())?;
        for e in &d.episodes {
            demos.push(
                pickplace_demo_trajectory(&mut env, e, &c.policy)
                    .with_context(|| format!("{}: episode {}", file.display(), e.episode_id))?,
            );
            progress.inc(1);
        }
    }
    progress.finish_and_clear();
    Ok(demos)
}

/// Episodes over a split's files.
fn episode_count<D: SplitDataset>(parts: &[(PathBuf, D)]) -> u64 {
    parts.iter().map(|p| p.1.len() as u64).sum()
}

pub fn train(a: TrainArgs) -> Result<()> {
    let what = a.config.display().to_string();
    let text = std::fs::read_to_string(&a.config).with_context(|| format!("reading {what}"))?;
    let mut c: TrainConfig =
        toml::from_str(&text).with_context(|| format!("{what}: not a valid training config"))?;
    if c.task == Task::PickPlace {
        // The instruction's words index the task's fixed vocabulary.
        let words = homeseek_tasks::instruction_vocabulary().len();
        match c.policy.instruction_vocab {
            0 => c.policy.instruction_vocab = words,
            n if n == words => {}
            n => bail!(
                "{what}: policy.instruction_vocab is {n}; Pick-and-Place instructions have {words} words (0 fills it in)"
            ),
        }
    }
    c.policy
        .validate()
        .with_context(|| format!("{what}: policy"))?;
    if task_of(c.policy.actions, &format!("{what}: policy"))? != c.task {
        bail!(
            "{what}: the demonstrations are {} and the policy has {} actions (ObjectNav {}, Pick-and-Place {}); set `task` or `policy.actions` to match",
            c.task.label(),
            c.policy.actions,
            TaskKind::ObjectNav.actions().len(),
            TaskKind::PickPlace.actions().len()
        );
    }
    let tc = task_config(c.task, &c.policy);
    let demos = match c.task {
        Task::ObjectNav => objectnav_demos(&c, &tc, a.json)?,
        Task::PickPlace => pickplace_demos(&c, &tc, a.json)?,
    };
    if demos.is_empty() {
        bail!(
            "{}: no demonstrations in split {:?}",
            c.demos.display(),
            c.split
        );
    }
    let mut bc = BehaviourCloning::new(demos, &c.policy, &c.trainer)?;
    bc.plan(c.epochs);
    let progress = bar(c.epochs as u64, "epochs", a.json);
    let mut epochs = Vec::new();
    for _ in 0..c.epochs {
        let s = bc.epoch()?;
        progress.set_message(format!("loss {:.3}, accuracy {:.3}", s.loss, s.accuracy));
        epochs.push(EpochRecord {
            loss: s.loss,
            accuracy: s.accuracy,
            chunks: s.chunks,
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    let ckpt = bc.checkpoint()?;
    let dir = c.out.join("checkpoints/policy");
    write(&dir.join("policy.safetensors"), &ckpt.tensors)?;
    write(&dir.join("checkpoint.json"), ckpt.meta.as_bytes())?;
    write(&c.out.join("train_config.toml"), text.as_bytes())?;
    let summary = TrainMetrics {
        homeseek_schema: ARTEFACT_SCHEMA,
        trajectories: bc.trajectories(),
        steps: bc.steps(),
        inflection_coefficient: bc.coefficient(),
        epochs,
        checkpoint: dir.clone(),
    };
    write(
        &c.out.join("train_metrics.json"),
        summary.to_json().as_bytes(),
    )?;
    if a.json {
        println!("{}", summary.to_json());
    } else {
        let last = summary.epochs.last();
        println!(
            "trained on {} demonstrations: final loss {:.3}, accuracy {:.3} -> {}",
            summary.trajectories,
            last.map_or(f64::NAN, |e| e.loss),
            last.map_or(f64::NAN, |e| e.accuracy),
            dir.display()
        );
    }
    Ok(())
}

pub fn eval(a: EvalArgs) -> Result<()> {
    let ckpt = load_checkpoint(&a.checkpoint)?;
    let policy = Trainer::load_policy(&ckpt)
        .with_context(|| format!("loading the checkpoint in {}", a.checkpoint.display()))?;
    let task = task_of(policy.config().actions, &a.checkpoint.display().to_string())?;
    let tc = task_config(task, policy.config());
    match task {
        Task::ObjectNav => eval_objectnav(&a, &policy, &tc),
        Task::PickPlace => eval_pickplace(&a, &policy, &tc),
    }
}

/// `homeseek eval` of an ObjectNav checkpoint.
fn eval_objectnav(a: &EvalArgs, policy: &Policy<f32>, tc: &TaskConfig) -> Result<()> {
    let (header, parts) = read_split(&a.episodes, &a.split)?;
    let total: usize = parts.iter().map(|p| p.1.episodes.len()).sum();
    if total == 0 {
        bail!(
            "{}: no episodes in split {:?}",
            a.episodes.display(),
            a.split
        );
    }
    let progress = bar(total as u64, "episodes", a.json);
    let mut all = Vec::new();
    let mut episodes = Vec::new();
    let traj = a
        .trajectories
        .as_ref()
        .map(crate::layout::DatasetLayout::new);
    for (file, mut d) in parts {
        let raw = d.clone();
        d.resolve_goals()?;
        let Some(first) = d.episodes.first() else {
            continue;
        };
        let scene = episode_scene(&a.scenes, &first.episode_id, &first.scene_id)?;
        let ctx = SceneContext::new(scene, tc)?;
        let mut env = ObjectNavEnv::new(&ctx, tc.clone())?;
        // Each episode samples from its own stream, as in `homeseek run`,
        // so a run's checkpoint scores here what it scored there.
        let rollouts = evaluate_policy(&mut env, policy, &d.episodes, a.sample)?;
        if let Some(out) = &traj {
            let mut replayer = ObjectNavEnv::new(&ctx, blind(tc))?;
            let mut written = raw;
            for (e, (resolved, r)) in written
                .episodes
                .iter_mut()
                .zip(d.episodes.iter().zip(&rollouts))
            {
                e.reference_replay = Some(trajectory(&mut replayer, resolved, &r.actions)?);
            }
            out.write_content(
                &a.split,
                &crate::episodes::scene_stem(&file),
                &written.to_json_gz(),
            )?;
        }
        for (e, r) in d.episodes.iter().zip(rollouts) {
            episodes.push(EvalEpisode {
                scene: e.scene_id.clone(),
                episode: e.episode_id.clone(),
                rollout: r.record(),
            });
            all.push(r.metrics);
            progress.inc(1);
        }
    }
    progress.finish_and_clear();
    if let Some(out) = &traj {
        let mut h = header;
        h.episodes.clear();
        out.write_header(&a.split, &h.to_json_gz())?;
    }
    let agg = Aggregate::of(&all);
    let out = EvalMetrics {
        homeseek_schema: ARTEFACT_SCHEMA,
        aggregate: agg.clone(),
        episodes,
    };
    if let Some(p) = &a.out {
        write(p, out.to_json().as_bytes())?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&agg)?);
    } else {
        println!(
            "{} episodes: success {:.1}%, SPL {:.3}, SoftSPL {:.3}, {:.1} steps",
            agg.episodes,
            100.0 * agg.success,
            agg.spl,
            agg.soft_spl,
            agg.steps
        );
    }
    Ok(())
}

/// `homeseek eval` of a Pick-and-Place checkpoint: success, SPL and the
/// task's phases.
fn eval_pickplace(a: &EvalArgs, policy: &Policy<f32>, tc: &TaskConfig) -> Result<()> {
    let (header, parts) = read_split_of::<PickPlaceDataset>(&a.episodes, &a.split)?;
    let total = episode_count(&parts);
    if total == 0 {
        bail!(
            "{}: no episodes in split {:?}",
            a.episodes.display(),
            a.split
        );
    }
    let progress = bar(total, "episodes", a.json);
    let traj = a
        .trajectories
        .as_ref()
        .map(crate::layout::DatasetLayout::new);
    let mut played = Vec::new();
    for (file, d) in parts {
        let Some(first) = d.episodes.first() else {
            continue;
        };
        let scene = episode_scene(&a.scenes, &first.episode_id, &first.scene_id)?;
        let ctx = SceneContext::new(scene, tc)?;
        let mut env = PickPlaceEnv::new(&ctx, tc.clone())?;
        let rollouts = evaluate_pickplace_policy(&mut env, policy, &d.episodes, a.sample)
            .with_context(|| format!("evaluating {}", file.display()))?;
        if let Some(out) = &traj {
            let mut replayer = PickPlaceEnv::new(&ctx, blind(tc))?;
            let mut written = d.clone();
            for (e, r) in written.episodes.iter_mut().zip(&rollouts) {
                let replay = trajectory(&mut replayer, e, &r.actions)?;
                e.reference_replay = Some(replay);
            }
            out.write_content(&a.split, &scene_stem(&file), &written.to_json_gz())?;
        }
        progress.inc(d.episodes.len() as u64);
        played.extend(d.episodes.into_iter().zip(rollouts));
    }
    progress.finish_and_clear();
    if let Some(out) = &traj {
        let mut h = header;
        h.episodes.clear();
        out.write_header(&a.split, &h.to_json_gz())?;
    }
    let pairs: Vec<_> = played.iter().map(|(e, r)| (e, r)).collect();
    let out = PickPlaceEvalMetrics::of(&pairs);
    if let Some(p) = &a.out {
        write(p, out.to_json().as_bytes())?;
    }
    let agg = &out.aggregate;
    if a.json {
        println!("{}", serde_json::to_string_pretty(agg)?);
    } else {
        println!(
            "{} pick-and-place episodes: success {:.1}%, SPL {:.3}, {:.1} steps; found {:.1}%, picked {:.1}%, at the receptacle {:.1}%, placed {:.1}%",
            agg.episodes,
            100.0 * agg.success,
            agg.spl,
            agg.steps,
            100.0 * agg.found,
            100.0 * agg.picked,
            100.0 * agg.reached_receptacle,
            100.0 * agg.placed
        );
    }
    Ok(())
}
