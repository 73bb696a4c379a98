//! `homeseek run`: the paper's experiment in one command. Train and unseen
//! validation homes, ObjectNav episodes, explorer and shortest-path
//! demonstrations matched in total steps, one policy imitating each, both
//! evaluated on the unseen homes next to the demonstrators themselves.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use homeseek_geometry::MP3D_OBJECTNAV;
use homeseek_geometry::formats::save_scene;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_learn::{
    Policy, PolicyConfig, PolicyInput, Tensor, Trainer, TrainerConfig, Trajectory,
};
use homeseek_tasks::{
    Demonstration, Env, EpisodeMetrics, Explorer, ObjectNavDataset, ObjectNavEnv, ObjectNavEpisode,
    ObjectNavGenParams, Observations, SceneContext, TaskConfig, TaskKind, TopDownMap,
    inflection_coefficient, objectnav_dataset, replay_labels, shortest_path_demo,
    training_sequence,
};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::figures::{METHODS, top_down_figure};
use crate::layout::{DatasetLayout, write};

/// An experiment: what `run` generates, trains and evaluates.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ExperimentConfig {
    /// Run name (the folder under `runs/`).
    pub name: String,
    /// Training homes and their first seed.
    pub train_homes: u64,
    /// Seed of the first training home.
    pub train_seed: u64,
    /// Unseen validation homes.
    pub val_homes: u64,
    /// Seed of the first validation home (far from the training seeds).
    pub val_seed: u64,
    /// Rooms per home, `lo-hi`.
    pub rooms: String,
    /// Explorer demonstrations per training home.
    pub demos_per_home: usize,
    /// Validation episodes per home.
    pub val_episodes_per_home: usize,
    /// Camera resolution (square) the policies see.
    pub image_size: usize,
    /// Training epochs per policy.
    pub epochs: usize,
    /// The policy.
    pub policy: PolicyConfig,
    /// The trainer.
    pub trainer: TrainerConfig,
    /// Sample actions (true) or act greedily (false) in evaluation.
    pub sample_actions: bool,
    /// Checkpoint selection: every `select_every` epochs each policy is
    /// evaluated on the episodes of `select_homes` further unseen homes
    /// (neither trained on nor used in the final evaluation), and the best
    /// checkpoint (success, then SPL) is the one evaluated and saved. 0
    /// keeps the last epoch's.
    #[serde(default)]
    pub select_every: usize,
    /// Homes of the selection subset.
    #[serde(default)]
    pub select_homes: u64,
    /// Selection episodes per home.
    #[serde(default = "default_select_episodes")]
    pub select_episodes_per_home: usize,
    /// Seed of the first selection home.
    #[serde(default = "default_select_seed")]
    pub select_seed: u64,
    /// Dataset-size sweep: fractions in (0, 1) of the explorer
    /// demonstrations (the first of each home) to train on as well, each
    /// against shortest paths matched in steps; both imitators of every
    /// size are evaluated on the unseen homes. Empty: no sweep.
    #[serde(default)]
    pub sweep: Vec<f64>,
}

fn default_select_episodes() -> usize {
    4
}

fn default_select_seed() -> u64 {
    50_000
}

/// Presets shipped in `pipeline/configs/`.
#[derive(Clone, Copy, ValueEnum)]
pub enum Preset {
    /// A small study that finishes in about a minute on two cores.
    Quick,
    /// The quick model on more data, with a dataset-size sweep (under a
    /// quarter of an hour on two cores).
    Medium,
    /// More homes and demonstrations, 64×64 inputs, a 512-unit GRU and a
    /// sweep (about half an hour on two cores, 8 GB of memory).
    Full,
}

#[derive(Args)]
pub struct RunArgs {
    /// Which embedded experiment.
    #[arg(long, value_enum, default_value = "quick")]
    preset: Preset,
    /// An experiment config (TOML) instead of a preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Where runs go (`<runs>/<name>/`).
    #[arg(long, default_value = "runs")]
    runs: PathBuf,
    /// Print the comparison table as JSON.
    #[arg(long)]
    json: bool,
}

/// Parses an experiment config, naming the file on error.
pub fn parse_config(text: &str, what: &str) -> Result<ExperimentConfig> {
    let c: ExperimentConfig =
        toml::from_str(text).with_context(|| format!("{what}: not a valid experiment config"))?;
    c.policy
        .validate()
        .with_context(|| format!("{what}: policy"))?;
    if c.train_homes == 0 || c.val_homes == 0 || c.demos_per_home == 0 || c.epochs == 0 {
        bail!("{what}: train_homes, val_homes, demos_per_home and epochs must be positive");
    }
    if c.image_size < 8 || c.image_size > 256 {
        bail!("{what}: image_size must be 8 to 256, got {}", c.image_size);
    }
    if let Some(f) = c.sweep.iter().find(|f| !(**f > 0.0 && **f < 1.0)) {
        bail!("{what}: sweep fractions must lie in (0, 1), got {f}");
    }
    Ok(c)
}

fn preset_text(p: Preset) -> &'static str {
    match p {
        Preset::Quick => include_str!("../configs/quick.toml"),
        Preset::Medium => include_str!("../configs/medium.toml"),
        Preset::Full => include_str!("../configs/full.toml"),
    }
}

fn rooms(spec: &str) -> Result<(usize, usize)> {
    let (a, b) = spec.split_once('-').unwrap_or((spec, spec));
    let (a, b): (usize, usize) = (a.trim().parse()?, b.trim().parse()?);
    if a > b || a < 3 || b > 12 {
        bail!("rooms {spec:?} must lie in 3-12");
    }
    Ok((a, b))
}

/// The task config the experiment's agents see: ObjectNav at the policy's
/// resolution with RGB, depth and semantics.
fn task_config(c: &ExperimentConfig) -> TaskConfig {
    let mut t = TaskConfig::objectnav().with_resolution(c.image_size as u32, c.image_size as u32);
    t.sensor.semantic = true;
    t
}

fn blind(c: &ExperimentConfig) -> TaskConfig {
    let mut t = task_config(c);
    t.sensor.rgb = false;
    t.sensor.depth = false;
    t.sensor.semantic = false;
    t
}

/// One observation as a policy input row (`steps = envs = 1`).
pub fn observation_input(
    obs: &Observations,
    goal_ids: &BTreeSet<u32>,
    prev_action: usize,
    mask: f32,
    cfg: &PolicyConfig,
) -> Result<PolicyInput<f32>> {
    let [h, w] = cfg.image_size;
    if obs.size != [w as u32, h as u32] {
        bail!(
            "observation is {}x{}, the policy takes {w}x{h}",
            obs.size[0],
            obs.size[1]
        );
    }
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
        (None, true) => bail!("the policy needs RGB"),
    };
    let depth = match (&obs.depth, cfg.depth) {
        (Some(d), true) => Some(Tensor::from_vec(vec![1, 1, h, w], d.clone())?),
        (_, false) => None,
        (None, true) => bail!("the policy needs depth"),
    };
    let semantic_mask = match (&obs.semantic, cfg.semantic_mask) {
        (Some(s), true) => Some(Tensor::from_vec(
            vec![1, 1, h, w],
            s.iter()
                .map(|id| if goal_ids.contains(id) { 1.0 } else { 0.0 })
                .collect(),
        )?),
        (_, false) => None,
        (None, true) => bail!("the policy needs the semantic sensor"),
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

/// Stacks single-row inputs into one `[T, 1]` input.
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
                data.extend_from_slice(get(r).expect("uniform rows").data());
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
/// and labels; weights are filled in later from the dataset's coefficient).
pub fn demo_trajectory(
    env: &mut ObjectNavEnv<'_>,
    episode: &ObjectNavEpisode,
    cfg: &PolicyConfig,
) -> Result<(Trajectory, Vec<u32>)> {
    let replay = episode
        .reference_replay
        .as_ref()
        .context("a demonstration without reference_replay")?;
    let labels = replay_labels(TaskKind::ObjectNav, replay)?;
    if labels.is_empty() {
        bail!("episode {}: an empty demonstration", episode.episode_id);
    }
    let goal_ids: BTreeSet<u32> = episode.goals.iter().map(|g| g.object_id).collect();
    let mut obs = env.reset(episode)?;
    let mut rows = Vec::with_capacity(labels.len());
    let start = cfg.actions;
    for (t, &label) in labels.iter().enumerate() {
        let prev = if t == 0 {
            start
        } else {
            labels[t - 1] as usize
        };
        rows.push(observation_input(
            &obs,
            &goal_ids,
            prev,
            if t == 0 { 0.0 } else { 1.0 },
            cfg,
        )?);
        if t + 1 < labels.len() {
            obs = env.step_id(label)?.observations;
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
        let mut actions = Vec::with_capacity(steps.len());
        let mut path = Vec::with_capacity(steps.len());
        for (k, s) in steps.iter().enumerate() {
            if k > 0 {
                let a = TaskKind::ObjectNav.action_by_name(&s.action)?;
                actions.push(TaskKind::ObjectNav.id(a)?);
            }
            if let Some(st) = &s.agent_state {
                path.push(st.position);
            }
        }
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
}

/// Runs a policy on an episode (greedy or sampled): its measures, actions
/// and path.
pub fn evaluate_episode(
    env: &mut ObjectNavEnv<'_>,
    policy: &Policy<f32>,
    episode: &ObjectNavEpisode,
    rng: Option<&mut Pcg64Mcg>,
) -> Result<Rollout> {
    let cfg = policy.config();
    let goal_ids: BTreeSet<u32> = episode.goals.iter().map(|g| g.object_id).collect();
    let mut obs = env.reset(episode)?;
    let mut hidden = policy.initial_hidden(1);
    let mut prev = cfg.actions;
    let mut mask = 0.0;
    let mut rng = rng;
    let mut actions = Vec::new();
    let mut path: Vec<[f32; 3]> = env.pose().map(|p| p.position.into()).into_iter().collect();
    loop {
        let x = observation_input(&obs, &goal_ids, prev, mask, cfg)?;
        let a = policy.act(&x, &mut hidden, rng.as_deref_mut())?[0];
        let r = env.step_id(a as u32)?;
        actions.push(a as u32);
        if let Some(p) = env.pose() {
            path.push(p.position.into());
        }
        if r.done {
            return Ok(Rollout {
                metrics: r.metrics,
                actions,
                path,
            });
        }
        obs = r.observations;
        prev = a;
        mask = 1.0;
    }
}

/// Aggregated measures: Habitat's unweighted mean over episodes.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Aggregate {
    /// Episodes.
    pub episodes: usize,
    /// Mean success.
    pub success: f64,
    /// Mean SPL.
    pub spl: f64,
    /// Mean SoftSPL.
    pub soft_spl: f64,
    /// Mean steps.
    pub steps: f64,
    /// Mean occupancy coverage (2.5 m voxels).
    pub occupancy_coverage: f64,
    /// Mean sight coverage.
    pub sight_coverage: f64,
    /// Fraction with sight coverage > 0.75.
    pub exhaustive_search: f64,
    /// Mean goal-room time (steps).
    pub goal_room_time: f64,
    /// Fraction of episodes with a peek.
    pub peeks: f64,
    /// Fraction of episodes with a panoramic turn.
    pub panoramic_turns: f64,
    /// Fraction of successful episodes that end in a beeline.
    pub beeline: f64,
}

impl Aggregate {
    /// Habitat's aggregation of per-episode measures.
    pub fn of(ms: &[EpisodeMetrics]) -> Aggregate {
        let n = ms.len().max(1) as f64;
        let mean = |f: &dyn Fn(&EpisodeMetrics) -> f64| ms.iter().map(f).sum::<f64>() / n;
        let succ: Vec<_> = ms.iter().filter(|m| m.success > 0.5).collect();
        Aggregate {
            episodes: ms.len(),
            success: mean(&|m| m.success as f64),
            spl: mean(&|m| m.spl as f64),
            soft_spl: mean(&|m| m.soft_spl as f64),
            steps: mean(&|m| m.steps as f64),
            occupancy_coverage: mean(&|m| m.occupancy_coverage as f64),
            sight_coverage: mean(&|m| m.sight_coverage as f64),
            exhaustive_search: mean(&|m| f64::from(u8::from(m.exhaustive_search))),
            goal_room_time: mean(&|m| m.goal_room_time as f64),
            peeks: mean(&|m| f64::from(u8::from(m.peeks > 0))),
            panoramic_turns: mean(&|m| f64::from(u8::from(m.panoramic_turns > 0))),
            // `+ 0.0`: an empty float sum is -0.0.
            beeline: succ.iter().map(|m| m.beeline as f64).sum::<f64>() / succ.len().max(1) as f64
                + 0.0,
        }
    }
}

struct Home {
    ctx: SceneContext,
    id: String,
}

/// A bar for one stage of the run, drawn under the others: `prefix`,
/// position of `len`, a message (loss, accuracy), time and ETA.
fn stage_bar(multi: &MultiProgress, len: u64, prefix: &str) -> ProgressBar {
    let b = multi.add(ProgressBar::new(len));
    b.set_style(
        ProgressStyle::with_template(
            "{prefix:>28} {bar:30} {pos}/{len} {msg}  {elapsed} (eta {eta})",
        )
        .expect("valid template"),
    );
    b.set_prefix(prefix.to_string());
    b
}

fn progress(len: u64, what: &str, hidden: bool) -> ProgressBar {
    if hidden {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(&format!("{{bar:30}} {{pos}}/{{len}} {what}  {{elapsed}}"))
            .expect("valid template"),
    );
    b
}

fn make_homes(
    c: &ExperimentConfig,
    first: u64,
    count: u64,
    dir: &Path,
    quiet: bool,
) -> Result<Vec<Home>> {
    let (lo, hi) = rooms(&c.rooms)?;
    let bar = progress(count, "homes", quiet);
    let mut out = Vec::new();
    for k in 0..count {
        let seed = first + k;
        let params = HomeParams {
            rooms: lo + (seed % (hi - lo + 1) as u64) as usize,
            ..HomeParams::default()
        };
        let scene = generate_home(&params, seed)?;
        save_scene(&scene, dir)?;
        let id = format!("homeseek/{}.glb", scene.name);
        let ctx = SceneContext::new(scene, &task_config(c))?;
        out.push(Home { ctx, id });
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(out)
}

fn episodes(home: &Home, count: usize, seed: u64) -> Result<ObjectNavDataset> {
    let mut rng = Pcg64Mcg::new(seed as u128 ^ 0xe915_0de5);
    let mut d = objectnav_dataset(
        &home.ctx.scene,
        &home.ctx.nav,
        &home.id,
        count,
        &ObjectNavGenParams::default(),
        &mut rng,
    )?;
    d.resolve_goals()?;
    Ok(d)
}

/// A policy's scores on the selection subset after an epoch.
#[derive(Clone, Debug, Serialize)]
pub struct SelectionPoint {
    /// Epochs trained (1-based).
    pub epoch: usize,
    /// Mean success on the subset.
    pub success: f64,
    /// Mean SPL on the subset.
    pub spl: f64,
}

/// The policy as trained: the chosen checkpoint, a log line and the
/// selection curve with the chosen epoch.
struct Trained {
    policy: Policy<f32>,
    checkpoint: homeseek_learn::Checkpoint,
    line: String,
    curve: Vec<SelectionPoint>,
    chosen_epoch: usize,
}

/// The action-sampling stream of one policy on one episode. Every (policy,
/// episode) pair starts its own stream from the same seed, so no result
/// depends on which policy or episode was evaluated first, and the two
/// imitators are compared under common random numbers.
fn sampling_stream() -> Pcg64Mcg {
    Pcg64Mcg::new(7)
}

/// Mean success and SPL of `policy` on the selection episodes.
fn selection_score(
    c: &ExperimentConfig,
    policy: &Policy<f32>,
    select: &[(Home, ObjectNavDataset)],
) -> Result<(f64, f64)> {
    let mut ms = Vec::new();
    for (home, d) in select {
        let mut env = ObjectNavEnv::new(&home.ctx, task_config(c))?;
        for e in &d.episodes {
            let mut rng = sampling_stream();
            let sample = c.sample_actions;
            ms.push(evaluate_episode(&mut env, policy, e, sample.then_some(&mut rng))?.metrics);
        }
    }
    let a = Aggregate::of(&ms);
    Ok((a.success, a.spl))
}

/// Renders a demonstration set's observations and trains one policy on it,
/// choosing the checkpoint on the selection subset when the config asks.
fn train_one(
    c: &ExperimentConfig,
    policy_cfg: &PolicyConfig,
    homes: &[Home],
    demos: &[(usize, Demonstration)],
    select: &[(Home, ObjectNavDataset)],
    bar: &ProgressBar,
) -> Result<Trained> {
    if demos.is_empty() {
        bail!("no demonstrations to train on");
    }
    let mut trajs = Vec::new();
    let mut label_seqs = Vec::new();
    for (h, demo) in demos {
        let mut env = ObjectNavEnv::new(&homes[*h].ctx, task_config(c))?;
        let (t, labels) = demo_trajectory(&mut env, &demo.episode, policy_cfg)?;
        trajs.push(t);
        label_seqs.push(labels);
    }
    let coef = inflection_coefficient(&label_seqs).context("no actions")?;
    for (t, labels) in trajs.iter_mut().zip(&label_seqs) {
        t.weights = training_sequence(labels.clone(), coef).weights;
    }
    let mut rng = Pcg64Mcg::new(c.trainer.seed as u128 + 17);
    let mut policy = Policy::<f32>::new(policy_cfg, &mut rng)?;
    let mut trainer = Trainer::new(c.trainer.clone())?;
    let mut last = None;
    let mut curve = Vec::new();
    let mut best: Option<(f64, f64, usize, Policy<f32>, homeseek_learn::Checkpoint)> = None;
    let selecting = c.select_every > 0 && !select.is_empty();
    bar.set_length(c.epochs as u64);
    for epoch in 1..=c.epochs {
        let stats = trainer.train_epoch(&mut policy, &trajs)?;
        bar.set_message(format!(
            "epoch {epoch}: loss {:.3}, accuracy {:.3}",
            stats.loss, stats.accuracy
        ));
        bar.inc(1);
        last = Some(stats);
        if selecting && (epoch % c.select_every == 0 || epoch == c.epochs) {
            let (success, spl) = selection_score(c, &policy, select)?;
            curve.push(SelectionPoint {
                epoch,
                success,
                spl,
            });
            // Ties go to the later epoch (more training, same score).
            if best.as_ref().is_none_or(|b| (success, spl) >= (b.0, b.1)) {
                best = Some((
                    success,
                    spl,
                    epoch,
                    policy.clone(),
                    trainer.checkpoint(&policy)?,
                ));
            }
        }
    }
    let s = last.context("the config asks for 0 epochs")?;
    let (policy, checkpoint, chosen_epoch) = match best {
        Some((_, _, e, p, ck)) => (p, ck, e),
        None => {
            let ck = trainer.checkpoint(&policy)?;
            (policy, ck, c.epochs)
        }
    };
    let line = format!(
        "{} trajectories, inflection coefficient {coef:.2}, final loss {:.3}, accuracy {:.3}, checkpoint of epoch {chosen_epoch}",
        trajs.len(),
        s.loss,
        s.accuracy
    );
    Ok(Trained {
        policy,
        checkpoint,
        line,
        curve,
        chosen_epoch,
    })
}

struct HomeEval {
    dataset: Vec<u8>,
    per_episode: Vec<serde_json::Value>,
    rows: [Vec<EpisodeMetrics>; 4],
    /// Action counts per method.
    actions: [[u64; 6]; 4],
    /// The home's first episode as the four methods played it.
    map: Option<(ObjectNavEpisode, Vec<Rollout>)>,
}

/// One unseen home: its episodes, both policies and both demonstrators on each.
fn eval_home(
    c: &ExperimentConfig,
    h: usize,
    home: &Home,
    checkpoints: &[Policy<f32>],
    explorer: &Explorer,
    bar: &ProgressBar,
) -> Result<HomeEval> {
    let d = episodes(home, c.val_episodes_per_home, c.val_seed + 1000 + h as u64)?;
    let mut seeing = ObjectNavEnv::new(&home.ctx, task_config(c))?;
    let mut env = ObjectNavEnv::new(&home.ctx, blind(c))?;
    let mut rows: [Vec<EpisodeMetrics>; 4] = Default::default();
    let mut per_episode = Vec::new();
    let mut map = None;
    let mut actions = [[0u64; 6]; 4];
    for e in &d.episodes {
        let (mut ra, mut rb) = (sampling_stream(), sampling_stream());
        let sample = c.sample_actions;
        let a = evaluate_episode(&mut seeing, &checkpoints[0], e, sample.then_some(&mut ra))?;
        let b = evaluate_episode(&mut seeing, &checkpoints[1], e, sample.then_some(&mut rb))?;
        let sp = Rollout::of_demo(&shortest_path_demo(&mut env, e)?)?;
        let ex = Rollout::of_demo(&explorer.demonstrate(&mut env, e)?)?;
        per_episode.push(serde_json::json!({
            "scene": home.id, "episode": e.episode_id, "category": e.object_category,
            "il_shortest_path": rollout_json(&a), "il_explorer": rollout_json(&b),
            "shortest_path_demonstrator": rollout_json(&sp), "explorer_demonstrator": rollout_json(&ex),
        }));
        let all = [a, b, sp, ex];
        for ((row, n), r) in rows.iter_mut().zip(&mut actions).zip(&all) {
            row.push(r.metrics.clone());
            count_actions(n, r);
        }
        if map.is_none() {
            map = Some((e.clone(), all.to_vec()));
        }
        bar.inc(1);
    }
    Ok(HomeEval {
        dataset: d.to_json_gz(),
        per_episode,
        rows,
        actions,
        map,
    })
}

/// The comparison table, one row per method.
#[derive(Clone, Debug, Serialize)]
pub struct RunTable {
    /// IL on shortest-path demonstrations, evaluated on unseen homes.
    pub il_shortest_path: Aggregate,
    /// IL on explorer demonstrations, evaluated on unseen homes.
    pub il_explorer: Aggregate,
    /// The shortest-path demonstrator on the same episodes.
    pub shortest_path_demonstrator: Aggregate,
    /// The explorer on the same episodes.
    pub explorer_demonstrator: Aggregate,
}

/// Trains a policy on each of two demonstration sets at once, a thread
/// (one core) each; each run is deterministic on its own.
fn train_pair(
    c: &ExperimentConfig,
    policy_cfg: &PolicyConfig,
    homes: &[Home],
    [first, second]: [&[HomeDemo]; 2],
    select: &[(Home, ObjectNavDataset)],
    multi: &MultiProgress,
    what: &str,
) -> (Result<Trained>, Result<Trained>) {
    let bars = [
        stage_bar(multi, 0, &format!("training IL-SP{what}")),
        stage_bar(multi, 0, &format!("training IL-EX{what}")),
    ];
    std::thread::scope(|scope| {
        let a = scope.spawn(|| train_one(c, policy_cfg, homes, first, select, &bars[0]));
        let b = scope.spawn(|| train_one(c, policy_cfg, homes, second, select, &bars[1]));
        (
            a.join().expect("training thread"),
            b.join().expect("training thread"),
        )
    })
}

/// The unseen homes' episodes played by IL policies only (no
/// demonstrators), a thread per home: per policy, its measures.
fn eval_policies(
    c: &ExperimentConfig,
    val: &[Home],
    policies: &[Policy<f32>],
) -> Result<Vec<Vec<EpisodeMetrics>>> {
    let per_home: Vec<Result<Vec<Vec<EpisodeMetrics>>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = val
            .iter()
            .enumerate()
            .map(|(h, home)| {
                scope.spawn(move || -> Result<Vec<Vec<EpisodeMetrics>>> {
                    let d = episodes(home, c.val_episodes_per_home, c.val_seed + 1000 + h as u64)?;
                    let mut env = ObjectNavEnv::new(&home.ctx, task_config(c))?;
                    let mut out = vec![Vec::new(); policies.len()];
                    for e in &d.episodes {
                        for (p, row) in policies.iter().zip(&mut out) {
                            let mut rng = sampling_stream();
                            let sample = c.sample_actions;
                            row.push(
                                evaluate_episode(&mut env, p, e, sample.then_some(&mut rng))?
                                    .metrics,
                            );
                        }
                    }
                    Ok(out)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|t| t.join().expect("evaluation thread"))
            .collect()
    });
    let mut out = vec![Vec::new(); policies.len()];
    for r in per_home {
        for (row, ms) in out.iter_mut().zip(r?) {
            row.extend(ms);
        }
    }
    Ok(out)
}

/// A demonstration and the index of the training home it was made in.
type HomeDemo = (usize, Demonstration);

/// The first `fraction` of each home's explorer demonstrations, and
/// shortest paths (in their round-robin order) matched to them in steps.
fn sweep_subsets(
    fraction: f64,
    ex: &[HomeDemo],
    sp: &[HomeDemo],
) -> (Vec<HomeDemo>, Vec<HomeDemo>) {
    let mut per_home = std::collections::BTreeMap::<usize, usize>::new();
    for (h, _) in ex {
        *per_home.entry(*h).or_default() += 1;
    }
    let mut taken = std::collections::BTreeMap::<usize, usize>::new();
    let ex_sub: Vec<_> = ex
        .iter()
        .filter(|(h, _)| {
            let want = ((per_home[h] as f64 * fraction).ceil() as usize).max(1);
            let n = taken.entry(*h).or_default();
            *n += 1;
            *n <= want
        })
        .cloned()
        .collect();
    let steps: usize = ex_sub.iter().map(|(_, d)| d.metrics.steps as usize).sum();
    let mut sp_sub = Vec::new();
    let mut sp_steps = 0;
    for d in sp {
        if sp_steps >= steps {
            break;
        }
        sp_steps += d.1.metrics.steps as usize;
        sp_sub.push(d.clone());
    }
    (ex_sub, sp_sub)
}

/// Everything `run` does, into `dir`; returns the table.
pub fn run_experiment(c: &ExperimentConfig, dir: &Path, quiet: bool) -> Result<RunTable> {
    let t0 = Instant::now();
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    // Every split the run writes is complete in Habitat's layout (header
    // and content), so `eval`, `replay` and `train` read it as it is.
    let datasets = DatasetLayout::new(dir.join("datasets/objectnav"));
    let header = ObjectNavDataset::with_categories(&task_config(c).categories).to_json_gz();
    let mut splits = vec!["train", "val"];
    if c.select_every > 0 && c.select_homes > 0 {
        splits.push("select");
    }
    for split in splits {
        datasets.write_header(split, &header)?;
    }
    write(
        &dir.join("config.toml"),
        toml::to_string_pretty(c)?.as_bytes(),
    )?;
    let mut log = String::new();
    let note = |s: String, log: &mut String| {
        if !quiet {
            eprintln!("{s}");
        }
        log.push_str(&s);
        log.push('\n');
    };
    let mut policy_cfg = c.policy.clone();
    policy_cfg.image_size = [c.image_size, c.image_size];
    policy_cfg.actions = 6;
    policy_cfg.goal_categories = MP3D_OBJECTNAV.entries.len();

    note(
        format!(
            "generating {} training and {} unseen validation homes",
            c.train_homes, c.val_homes
        ),
        &mut log,
    );
    let train = make_homes(
        c,
        c.train_seed,
        c.train_homes,
        &dir.join("scenes/train"),
        quiet,
    )?;
    let val = make_homes(c, c.val_seed, c.val_homes, &dir.join("scenes/val"), quiet)?;
    // The checkpoint-selection subset: further unseen homes.
    let mut select = Vec::new();
    if c.select_every > 0 && c.select_homes > 0 {
        let homes = make_homes(
            c,
            c.select_seed,
            c.select_homes,
            &dir.join("scenes/select"),
            quiet,
        )?;
        for (h, home) in homes.into_iter().enumerate() {
            let d = episodes(
                &home,
                c.select_episodes_per_home,
                c.select_seed + 2000 + h as u64,
            )?;
            datasets.write_content("select", &home.ctx.scene.name, &d.to_json_gz())?;
            select.push((home, d));
        }
        note(
            format!(
                "checkpoint selection every {} epochs on {} episodes of {} further unseen homes",
                c.select_every,
                select.iter().map(|s| s.1.episodes.len()).sum::<usize>(),
                select.len()
            ),
            &mut log,
        );
    }

    // Demonstrations: the explorer on `demos_per_home` episodes per home;
    // shortest paths on more episodes until their total steps match.
    let explorer = Explorer::default();
    let mut ex_demos: Vec<(usize, Demonstration)> = Vec::new();
    let mut sp_demos: Vec<(usize, Demonstration)> = Vec::new();
    let bar = progress(train.len() as u64, "homes demonstrated", quiet);
    let mut ex_steps = 0usize;
    let mut sp_pool: Vec<Vec<ObjectNavEpisode>> = Vec::new();
    for (h, home) in train.iter().enumerate() {
        let d = episodes(home, c.demos_per_home * 5, c.train_seed + h as u64)?;
        let (ex_eps, rest) = d.episodes.split_at(c.demos_per_home.min(d.episodes.len()));
        let mut env = ObjectNavEnv::new(&home.ctx, blind(c))?;
        for e in ex_eps {
            let demo = explorer.demonstrate(&mut env, e)?;
            ex_steps += demo.metrics.steps as usize;
            ex_demos.push((h, demo));
        }
        datasets.write_content("train", &home.ctx.scene.name, &d.to_json_gz())?;
        sp_pool.push(rest.to_vec());
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mut sp_steps = 0usize;
    'fill: for round in 0.. {
        let mut any = false;
        for (h, pool) in sp_pool.iter().enumerate() {
            let Some(e) = pool.get(round) else { continue };
            any = true;
            let mut env = ObjectNavEnv::new(&train[h].ctx, blind(c))?;
            let demo = shortest_path_demo(&mut env, e)?;
            sp_steps += demo.metrics.steps as usize;
            sp_demos.push((h, demo));
            if sp_steps >= ex_steps {
                break 'fill;
            }
        }
        if !any {
            break;
        }
    }
    note(
        format!(
            "demonstrations: explorer {} episodes / {ex_steps} steps, shortest path {} episodes / {sp_steps} steps",
            ex_demos.len(),
            sp_demos.len()
        ),
        &mut log,
    );

    // Train one policy on each set, both at once (one core each; each run
    // is single-threaded and deterministic on its own).
    let multi = if quiet {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    } else {
        MultiProgress::new()
    };
    let (sp, ex) = train_pair(
        c,
        &policy_cfg,
        &train,
        [&sp_demos, &ex_demos],
        &select,
        &multi,
        "",
    );
    let mut checkpoints = Vec::new();
    let mut selection = serde_json::Map::new();
    for (name, trained) in [("shortest_path", sp), ("explorer", ex)] {
        let t = trained.with_context(|| format!("training on the {name} demonstrations"))?;
        note(format!("trained on {name}: {}", t.line), &mut log);
        let cdir = dir.join(format!("checkpoints/{name}"));
        write(&cdir.join("policy.safetensors"), &t.checkpoint.tensors)?;
        write(&cdir.join("checkpoint.json"), t.checkpoint.meta.as_bytes())?;
        selection.insert(
            name.into(),
            serde_json::json!({ "curve": t.curve, "chosen_epoch": t.chosen_epoch }),
        );
        checkpoints.push(t.policy);
    }

    // Evaluate on the unseen homes, a thread per home.
    note(
        format!("evaluating on {} unseen homes", val.len()),
        &mut log,
    );
    let eval_bar = stage_bar(
        &multi,
        (val.len() * c.val_episodes_per_home) as u64,
        "evaluating (4 methods)",
    );
    let results: Vec<Result<HomeEval>> = std::thread::scope(|scope| {
        let handles: Vec<_> = val
            .iter()
            .enumerate()
            .map(|(h, home)| {
                let checkpoints = &checkpoints;
                let explorer = &explorer;
                let bar = &eval_bar;
                scope.spawn(move || eval_home(c, h, home, checkpoints, explorer, bar))
            })
            .collect();
        handles
            .into_iter()
            .map(|t| t.join().expect("evaluation thread"))
            .collect()
    });
    let mut rows: [Vec<EpisodeMetrics>; 4] = Default::default();
    let mut per_episode = Vec::new();
    let mut actions = [[0u64; 6]; 4];
    let mut trajectories = Vec::new();
    for (home, r) in val.iter().zip(results) {
        let r = r?;
        for (n, m) in actions.iter_mut().zip(&r.actions) {
            for (a, b) in n.iter_mut().zip(m) {
                *a += b;
            }
        }
        if let Some((e, rollouts)) = &r.map {
            let figure = trajectory_figure(dir, home, e, rollouts)?;
            trajectories.push(serde_json::json!({
                "scene": home.id, "episode": e.episode_id, "figure": format!("figures/{figure}"),
                "paths": METHODS.iter().zip(rollouts).map(|(m, r)| (m.0.to_string(), serde_json::json!(r.path))).collect::<serde_json::Map<_, _>>(),
            }));
        }
        datasets.write_content("val", &home.ctx.scene.name, &r.dataset)?;
        per_episode.extend(r.per_episode);
        for (row, ms) in rows.iter_mut().zip(r.rows) {
            row.extend(ms);
        }
    }
    let table = RunTable {
        il_shortest_path: Aggregate::of(&rows[0]),
        il_explorer: Aggregate::of(&rows[1]),
        shortest_path_demonstrator: Aggregate::of(&rows[2]),
        explorer_demonstrator: Aggregate::of(&rows[3]),
    };
    // The dataset-size sweep: smaller sets, both imitators each.
    let steps_of = |ds: &[(usize, Demonstration)]| -> usize {
        ds.iter().map(|(_, d)| d.metrics.steps as usize).sum()
    };
    let mut sweep = Vec::new();
    for &f in &c.sweep {
        let (ex_sub, sp_sub) = sweep_subsets(f, &ex_demos, &sp_demos);
        let what = format!(" ({:.0}% of the data)", 100.0 * f);
        let (sp_t, ex_t) = train_pair(
            c,
            &policy_cfg,
            &train,
            [&sp_sub, &ex_sub],
            &select,
            &multi,
            &what,
        );
        let (sp_t, ex_t) = (sp_t?, ex_t?);
        let ms = eval_policies(c, &val, &[sp_t.policy, ex_t.policy])?;
        let (a, b) = (Aggregate::of(&ms[0]), Aggregate::of(&ms[1]));
        note(
            format!(
                "sweep {f}: explorer {} demonstrations, IL success {:.1}% (shortest paths {} demonstrations: {:.1}%)",
                ex_sub.len(),
                100.0 * b.success,
                sp_sub.len(),
                100.0 * a.success
            ),
            &mut log,
        );
        sweep.push(serde_json::json!({
            "fraction": f,
            "explorer": { "episodes": ex_sub.len(), "steps": steps_of(&ex_sub), "chosen_epoch": ex_t.chosen_epoch },
            "shortest_path": { "episodes": sp_sub.len(), "steps": steps_of(&sp_sub), "chosen_epoch": sp_t.chosen_epoch },
            "il_shortest_path": a, "il_explorer": b,
        }));
    }
    if !sweep.is_empty() {
        sweep.push(serde_json::json!({
            "fraction": 1.0,
            "explorer": { "episodes": ex_demos.len(), "steps": ex_steps },
            "shortest_path": { "episodes": sp_demos.len(), "steps": sp_steps },
            "il_shortest_path": table.il_shortest_path, "il_explorer": table.il_explorer,
        }));
    }
    note(
        format!("finished in {:.0} s", t0.elapsed().as_secs_f64()),
        &mut log,
    );
    // The training demonstrations themselves (the paper's dataset table).
    let demo_summary = |demos: &[(usize, Demonstration)],
                        steps: usize|
     -> Result<serde_json::Value> {
        let mut n = [0u64; 6];
        let mut ms = Vec::new();
        for (_, d) in demos {
            count_actions(&mut n, &Rollout::of_demo(d)?);
            ms.push(d.metrics.clone());
        }
        Ok(serde_json::json!({
            "episodes": demos.len(), "steps": steps, "aggregate": Aggregate::of(&ms), "actions": fractions(&n),
        }))
    };
    let demonstrations = serde_json::json!({
        "explorer": demo_summary(&ex_demos, ex_steps)?,
        "shortest_path": demo_summary(&sp_demos, sp_steps)?,
    });
    let action_table = METHODS
        .iter()
        .zip(&actions)
        .map(|(m, n)| (m.0.to_string(), serde_json::json!(fractions(n))))
        .collect::<serde_json::Map<_, _>>();
    let metrics = serde_json::json!({
        "table": table,
        "demonstrations": demonstrations,
        "actions": action_table,
        "selection": selection,
        "sweep": sweep,
        "trajectories": trajectories,
        "episodes": per_episode,
    });
    write(
        &dir.join("metrics.json"),
        serde_json::to_string_pretty(&metrics)?.as_bytes(),
    )?;
    write(
        &dir.join("report.md"),
        report(c, &table, &metrics).as_bytes(),
    )?;
    write(&dir.join("log.txt"), log.as_bytes())?;
    Ok(table)
}

/// An episode's measures and action counts (ObjectNav ids 0-5: STOP,
/// MOVE_FORWARD, TURN_LEFT, TURN_RIGHT, LOOK_UP, LOOK_DOWN).
fn rollout_json(r: &Rollout) -> serde_json::Value {
    let m = &r.metrics;
    serde_json::json!({
        "success": m.success, "spl": m.spl, "soft_spl": m.soft_spl, "steps": m.steps,
        "distance_to_goal": if m.distance_to_goal.is_finite() { Some(m.distance_to_goal) } else { None },
        "occupancy_coverage": m.occupancy_coverage, "sight_coverage": m.sight_coverage,
        "peeks": m.peeks, "panoramic_turns": m.panoramic_turns, "beeline": m.beeline,
        "actions": r.action_counts(),
    })
}

/// Adds a rollout's action counts to `n`.
fn count_actions(n: &mut [u64; 6], r: &Rollout) {
    for (a, c) in n.iter_mut().zip(r.action_counts()) {
        *a += c;
    }
}

/// Counts as fractions of all actions.
fn fractions(n: &[u64; 6]) -> [f64; 6] {
    let total = n.iter().sum::<u64>().max(1) as f64;
    n.map(|c| c as f64 / total)
}

/// The top-down map of one episode with every method's path; returns the
/// figure's file name under `figures/`.
fn trajectory_figure(
    dir: &Path,
    home: &Home,
    episode: &ObjectNavEpisode,
    rollouts: &[Rollout],
) -> Result<String> {
    let map = TopDownMap::new(&home.ctx.nav, episode.start_position[1], 0.05)?;
    // The shortest path first: the widest line, under the others.
    let paths: Vec<(&[[f32; 3]], [u8; 3])> = [2, 3, 0, 1]
        .into_iter()
        .map(|k| (rollouts[k].path.as_slice(), METHODS[k].2))
        .collect();
    let goals: Vec<[f32; 3]> = episode.goals.iter().map(|g| g.position).collect();
    let fig = top_down_figure(&map, 2, &paths, episode.start_position, &goals);
    let name = format!(
        "topdown_{}_{}.png",
        home.ctx.scene.name,
        episode
            .episode_id
            .replace(|ch: char| !ch.is_ascii_alphanumeric(), "_")
    );
    let figures = dir.join("figures");
    std::fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    fig.save(&figures.join(&name))?;
    Ok(name)
}

fn table_text(t: &RunTable) -> String {
    let mut s = String::from(
        "| method | episodes | success | SPL | steps | sight coverage |\n|---|---|---|---|---|---|\n",
    );
    for (name, a) in [
        ("IL on shortest paths", &t.il_shortest_path),
        ("IL on explorer demonstrations", &t.il_explorer),
        ("shortest-path demonstrator", &t.shortest_path_demonstrator),
        ("explorer demonstrator", &t.explorer_demonstrator),
    ] {
        s.push_str(&format!(
            "| {name} | {} | {:.1}% | {:.3} | {:.1} | {:.3} |\n",
            a.episodes,
            100.0 * a.success,
            a.spl,
            a.steps,
            a.sight_coverage
        ));
    }
    s
}

/// Whether the paper's finding holds in `t`, with the success counts and a
/// two-proportion z statistic so that small samples read as such.
fn finding(t: &RunTable) -> String {
    finding_text(
        (t.il_explorer.success, t.il_explorer.episodes),
        (t.il_shortest_path.success, t.il_shortest_path.episodes),
    )
}

/// The finding from (success rate, episodes) of IL on explorer
/// demonstrations and of IL on shortest paths.
pub fn finding_text(explorer: (f64, usize), shortest: (f64, usize)) -> String {
    let (ka, kb) = (
        (explorer.0 * explorer.1 as f64).round(),
        (shortest.0 * shortest.1 as f64).round(),
    );
    let (na, nb) = (explorer.1.max(1) as f64, shortest.1.max(1) as f64);
    let pooled = (ka + kb) / (na + nb);
    let se = (pooled * (1.0 - pooled) * (1.0 / na + 1.0 / nb)).sqrt();
    let z = if se > 0.0 {
        (ka / na - kb / nb) / se
    } else {
        0.0
    };
    let verdict = if explorer.0 > shortest.0 {
        "IL on explorer demonstrations beats IL on shortest paths here, as in the paper (31.6% vs 4.4%)"
    } else if explorer.0 < shortest.0 {
        "IL on shortest paths beats IL on explorer demonstrations here: the paper's finding is NOT reproduced"
    } else {
        "Both imitation policies score the same here: the paper's finding is neither reproduced nor contradicted"
    };
    let strength = if z.abs() >= 1.96 {
        "the difference is significant at the 5% level"
    } else {
        "the difference is NOT significant at the 5% level, |z| < 1.96: too few episodes to call it"
    };
    format!(
        "{verdict}: {ka} of {na} vs {kb} of {nb} episodes succeed (two-proportion z = {z:.2}; {strength})."
    )
}

/// The paper's dataset table from `metrics.json`'s `demonstrations`: per
/// source its episodes, steps, success, SPL and coverage.
pub fn demonstrations_table(d: &serde_json::Value) -> String {
    let mut out = String::from(
        "| source | episodes | steps | success | SPL | OC | SC |\n|---|---|---|---|---|---|---|\n",
    );
    for (key, label) in [
        ("shortest_path", "shortest paths"),
        ("explorer", "explorer"),
    ] {
        let a = &d[key]["aggregate"];
        let f = |k: &str| a[k].as_f64().unwrap_or(f64::NAN);
        out.push_str(&format!(
            "| {label} | {} | {} | {:.1}% | {:.3} | {:.2} | {:.3} |\n",
            d[key]["episodes"],
            d[key]["steps"],
            100.0 * f("success"),
            f("spl"),
            f("occupancy_coverage"),
            f("sight_coverage")
        ));
    }
    out
}

/// Table rows of `metrics.json`'s `selection`: policy, epoch, success, SPL
/// and whether it was chosen; empty when no selection ran.
pub fn selection_rows(sel: &serde_json::Value) -> String {
    let mut rows = String::new();
    for (policy, v) in sel.as_object().into_iter().flatten() {
        for p in v["curve"].as_array().into_iter().flatten() {
            rows.push_str(&format!(
                "| {policy} | {} | {:.1}% | {:.3} | {} |\n",
                p["epoch"],
                100.0 * p["success"].as_f64().unwrap_or(f64::NAN),
                p["spl"].as_f64().unwrap_or(f64::NAN),
                if p["epoch"] == v["chosen_epoch"] {
                    "yes"
                } else {
                    ""
                }
            ));
        }
    }
    rows
}

/// ObjectNav's actions in id order, as the report's columns.
pub const ACTION_NAMES: [&str; 6] = [
    "STOP",
    "MOVE_FORWARD",
    "TURN_LEFT",
    "TURN_RIGHT",
    "LOOK_UP",
    "LOOK_DOWN",
];

fn report(c: &ExperimentConfig, t: &RunTable, m: &serde_json::Value) -> String {
    let finding = finding(t);
    let b = |a: &Aggregate| {
        format!(
            "| {:.2} | {:.3} | {:.3} | {:.1} | {:.2} | {:.2} | {:.2} |",
            a.occupancy_coverage,
            a.sight_coverage,
            a.exhaustive_search,
            a.goal_room_time,
            a.peeks,
            a.panoramic_turns,
            a.beeline
        )
    };
    let d = &m["demonstrations"];
    let mut out = format!(
        "# homeseek run: {}\n\nTrain homes: {} (seeds from {}), unseen validation homes: {} (seeds from {}), {} rooms.\n\
         Policy input {}×{} RGB-D + goal mask, {} epochs.\n\n",
        c.name,
        c.train_homes,
        c.train_seed,
        c.val_homes,
        c.val_seed,
        c.rooms,
        c.image_size,
        c.image_size,
        c.epochs,
    );
    out.push_str("## Training demonstrations (the paper's dataset table)\n\n");
    out.push_str(&demonstrations_table(d));
    out.push_str(&format!(
        "\n## Unseen homes\n\n{}\n{finding}\n\n",
        table_text(t)
    ));
    out.push_str(&format!(
        "## Behaviour metrics (unseen homes)\n\n| method | OC | SC | ES | GRTS | peeks | panoramic | beeline |\n|---|---|---|---|---|---|---|---|\n\
         | IL on shortest paths {}\n| IL on explorer {}\n| shortest-path demonstrator {}\n| explorer demonstrator {}\n\n",
        b(&t.il_shortest_path), b(&t.il_explorer), b(&t.shortest_path_demonstrator), b(&t.explorer_demonstrator),
    ));
    out.push_str(&format!(
        "## Actions (fraction of all steps)\n\n| method | {} |\n|---|---|---|---|---|---|---|\n",
        ACTION_NAMES.join(" | ")
    ));
    let row = |label: &str, v: &serde_json::Value| {
        let cells: Vec<String> = (0..6)
            .map(|k| format!("{:.3}", v[k].as_f64().unwrap_or(f64::NAN)))
            .collect();
        format!("| {label} | {} |\n", cells.join(" | "))
    };
    for (key, label, _) in METHODS {
        out.push_str(&row(label, &m["actions"][key]));
    }
    out.push_str(&row(
        "training demonstrations: shortest paths",
        &d["shortest_path"]["actions"],
    ));
    out.push_str(&row(
        "training demonstrations: explorer",
        &d["explorer"]["actions"],
    ));
    let sel = selection_rows(&m["selection"]);
    if !sel.is_empty() {
        out.push_str("\n## Checkpoint selection (further unseen homes)\n\n| policy | epoch | success | SPL | chosen |\n|---|---|---|---|---|\n");
        out.push_str(&sel);
    }
    if let Some(sw) = m["sweep"].as_array().filter(|s| !s.is_empty()) {
        out.push_str("\n## Success against dataset size (unseen homes)\n\n| fraction | explorer demonstrations | steps | IL on explorer | shortest-path demonstrations | IL on shortest paths |\n|---|---|---|---|---|---|\n");
        for p in sw {
            out.push_str(&format!(
                "| {} | {} | {} | {:.1}% | {} | {:.1}% |\n",
                p["fraction"],
                p["explorer"]["episodes"],
                p["explorer"]["steps"],
                100.0 * p["il_explorer"]["success"].as_f64().unwrap_or(f64::NAN),
                p["shortest_path"]["episodes"],
                100.0
                    * p["il_shortest_path"]["success"]
                        .as_f64()
                        .unwrap_or(f64::NAN),
            ));
        }
    }
    if let Some(ts) = m["trajectories"].as_array().filter(|t| !t.is_empty()) {
        out.push_str("\n## Trajectories (one episode per unseen home)\n\nRed: IL on shortest paths; blue: IL on explorer demonstrations; orange: the shortest-path demonstrator; green: the explorer. Black: start; gold: goal objects; grey: navigable.\n\n");
        for tr in ts {
            out.push_str(&format!(
                "![{} episode {}]({})\n",
                tr["scene"].as_str().unwrap_or(""),
                tr["episode"].as_str().unwrap_or(""),
                tr["figure"].as_str().unwrap_or("")
            ));
        }
    }
    out
}

pub fn run(a: RunArgs) -> Result<()> {
    let (text, what) = match &a.config {
        Some(p) => (
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
            p.display().to_string(),
        ),
        None => (
            preset_text(a.preset).to_string(),
            "the embedded preset".to_string(),
        ),
    };
    let c = parse_config(&text, &what)?;
    let dir = a.runs.join(&c.name);
    let table = run_experiment(&c, &dir, a.json)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&table)?);
    } else {
        println!("{}", table_text(&table));
        println!(
            "run folder: {} (config.toml, metrics.json, report.md, checkpoints/)",
            dir.display()
        );
    }
    Ok(())
}
