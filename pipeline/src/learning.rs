//! `homeseek train` and `homeseek eval`: behaviour cloning on a
//! demonstration dataset, and a checkpoint evaluated on an episode dataset.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use homeseek_experiment::{
    ARTEFACT_SCHEMA, Aggregate, BehaviourCloning, EpochRecord, EvalEpisode, EvalMetrics,
    TrainMetrics, demo_trajectory, evaluate_policy,
};
use homeseek_learn::{Checkpoint, PolicyConfig, Trainer, TrainerConfig};
use homeseek_tasks::{ObjectNavEnv, SceneContext, TaskConfig};
use serde::{Deserialize, Serialize};

use crate::episodes::{bar, episode_scene, read_split};
use crate::layout::write;

/// A training job (TOML).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainConfig {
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

fn task_config(policy: &PolicyConfig) -> TaskConfig {
    let [h, w] = policy.image_size;
    let mut t = TaskConfig::objectnav().with_resolution(w as u32, h as u32);
    t.sensor.rgb = policy.rgb;
    t.sensor.depth = policy.depth;
    t.sensor.semantic = policy.semantic_mask;
    t
}

/// The `reference_replay` of a rollout: its actions stepped again through a
/// blind env (the same steps bit for bit, the measures aside), the start
/// state first, as a demonstration records it.
fn trajectory(
    env: &mut ObjectNavEnv<'_>,
    episode: &homeseek_tasks::ObjectNavEpisode,
    actions: &[u32],
) -> Result<Vec<homeseek_tasks::ReplayStep>> {
    use homeseek_tasks::{Action, Env};
    env.reset(episode)?;
    let mut steps = vec![env.record(Action::Stop).context("a running episode")?];
    for &id in actions {
        let r = env.step_id(id)?;
        let action = homeseek_tasks::TaskKind::ObjectNav.action(id)?;
        steps.push(env.record(action).context("a running episode")?);
        if r.done {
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

pub fn train(a: TrainArgs) -> Result<()> {
    let what = a.config.display().to_string();
    let text = std::fs::read_to_string(&a.config).with_context(|| format!("reading {what}"))?;
    let c: TrainConfig =
        toml::from_str(&text).with_context(|| format!("{what}: not a valid training config"))?;
    c.policy
        .validate()
        .with_context(|| format!("{what}: policy"))?;
    if c.policy.actions != 6 {
        bail!(
            "{what}: ObjectNav policies have 6 actions, the config says {}",
            c.policy.actions
        );
    }
    let (_, parts) = read_split(&c.demos, &c.split)?;
    let tc = task_config(&c.policy);
    let mut demos = Vec::new();
    let total: usize = parts.iter().map(|p| p.1.episodes.len()).sum();
    let progress = bar(total as u64, "demonstrations rendered", a.json);
    for (file, mut d) in parts {
        d.resolve_goals()?;
        let Some(first) = d.episodes.first() else {
            continue;
        };
        let scene = episode_scene(&c.scenes, &first.episode_id, &first.scene_id)?;
        let ctx = SceneContext::new(scene, &tc)?;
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
    if policy.config().instruction_vocab > 0 {
        bail!(
            "{}: a Pick-and-Place policy; eval runs ObjectNav",
            a.checkpoint.display()
        );
    }
    let tc = task_config(policy.config());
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
        let ctx = SceneContext::new(scene, &tc)?;
        let mut env = ObjectNavEnv::new(&ctx, tc.clone())?;
        // Each episode samples from its own stream, as in `homeseek run`,
        // so a run's checkpoint scores here what it scored there.
        let rollouts = evaluate_policy(&mut env, &policy, &d.episodes, a.sample)?;
        if let Some(out) = &traj {
            let mut blind = tc.clone();
            blind.sensor.rgb = false;
            blind.sensor.depth = false;
            blind.sensor.semantic = false;
            let mut replayer = ObjectNavEnv::new(&ctx, blind)?;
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
