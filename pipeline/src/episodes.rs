//! `homeseek episodes gen` and `homeseek demos gen`: ObjectNav datasets in
//! Habitat's layout, `{out}/{split}/{split}.json.gz` (the category maps) plus
//! `{out}/{split}/content/{scene}.json.gz` (each scene's episodes and goals).

use crate::layout::{DatasetLayout, read_dataset_file, write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_tasks::{
    ObjectNavDataset, ObjectNavEnv, ObjectNavGenParams, PickPlaceDataset, PickPlaceEnv,
    PickPlaceGenParams, SceneContext, TaskConfig, objectnav_dataset, pickplace_dataset,
    pickplace_shortest_path_demo, shortest_path_demo,
};
use indicatif::{ProgressBar, ProgressStyle};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

#[derive(Subcommand)]
pub enum EpisodesCommand {
    /// Generate episodes for every scene in a folder.
    Gen(GenArgs),
}

#[derive(Subcommand)]
pub enum DemosCommand {
    /// Run a demonstrator on a dataset's episodes and write its replays.
    Gen(DemoArgs),
}

/// Tasks that `episodes gen` can make.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Task {
    /// ObjectNav: find an instance of a category (MP3D's 21).
    Objectnav,
    /// Pick-and-Place: "place the OBJECT on the RECEPTACLE".
    Pickplace,
}

impl Task {
    fn name(self) -> &'static str {
        match self {
            Task::Objectnav => "objectnav",
            Task::Pickplace => "pickplace",
        }
    }

    fn default_root(self, demos: bool) -> PathBuf {
        let set = if demos { "homeseek_demos" } else { "homeseek" };
        PathBuf::from(format!("data/datasets/{}/{set}/v1", self.name()))
    }
}

/// Demonstrators.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Demonstrator {
    /// ObjectNav: the greedy geodesic follower to the nearest view point
    /// (always succeeds). Pick-and-Place: navigate, aim, grab, navigate,
    /// aim, release, settle, stop.
    ShortestPath,
    /// The scripted human-like searcher. ObjectNav: looks around in new
    /// rooms, explores frontiers with room priors, beelines once it sees the
    /// goal. Pick-and-Place: searches for the object with what it has seen,
    /// picks it up, steps back, searches for the receptacle, places it (its
    /// failures are reported, not written).
    Explorer,
}

#[derive(Args)]
pub struct GenArgs {
    /// Which task.
    #[arg(long, value_enum, default_value = "objectnav")]
    task: Task,
    /// Folder of scenes (`.glb` with `.semantic.json`).
    #[arg(long, default_value = "data/scene_datasets/homeseek")]
    scenes: PathBuf,
    /// Split name (`train`, `val`, ...).
    #[arg(long, default_value = "train")]
    split: String,
    /// Episodes per scene.
    #[arg(long, default_value_t = 50)]
    count: usize,
    /// Seed; scene k uses seed + k.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder, the dataset root (default `data/datasets/<task>/homeseek/v1`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Pick-and-Place: which instructions (`template`: "place the ... on
    /// the ...", every pair; `seen`: the training phrasings and pairs;
    /// `unseen`: the held-out ones, the new-instructions split).
    #[arg(long, value_enum, default_value = "template")]
    instructions: Instructions,
    /// Pick-and-Place: start each object at a random free spot on another
    /// receptacle instead of where the home has it.
    #[arg(long)]
    randomize_objects: bool,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

/// `episodes gen --instructions`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Instructions {
    /// Habitat-Web's one phrasing, every pair.
    Template,
    /// The training phrasings and pairs.
    Seen,
    /// The held-out phrasings and pairs.
    Unseen,
}

#[derive(Args)]
pub struct DemoArgs {
    /// Which task the episodes are.
    #[arg(long, value_enum, default_value = "objectnav")]
    task: Task,
    /// Which demonstrator.
    #[arg(long, value_enum, default_value = "shortest-path")]
    demonstrator: Demonstrator,
    /// The dataset root holding `{split}/{split}.json.gz` (default `data/datasets/<task>/homeseek/v1`).
    #[arg(long)]
    episodes: Option<PathBuf>,
    /// Split name.
    #[arg(long, default_value = "train")]
    split: String,
    /// Folder the episodes' scenes are in (looked up by file name).
    #[arg(long, default_value = "data/scene_datasets/homeseek")]
    scenes: PathBuf,
    /// Output dataset root (default `data/datasets/<task>/homeseek_demos/v1`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

fn scene_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading the scene folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("obj"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        bail!("no .glb or .obj scenes in {}", dir.display());
    }
    Ok(files)
}

pub(crate) fn bar(len: u64, what: &str, hidden: bool) -> ProgressBar {
    if hidden {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what}  {{elapsed}} (eta {{eta}})"
        ))
        .expect("valid progress template"),
    );
    b
}

#[derive(Serialize)]
struct SceneSummary {
    scene: String,
    episodes: usize,
    categories: usize,
    file: PathBuf,
}

fn blind() -> TaskConfig {
    let mut c = TaskConfig::objectnav();
    c.sensor.rgb = false;
    c.sensor.depth = false;
    c
}

fn generate(a: GenArgs) -> Result<()> {
    let out_root = a.out.clone().unwrap_or_else(|| a.task.default_root(false));
    let files = scene_files(&a.scenes)?;
    let params = ObjectNavGenParams::default();
    let pp_params = PickPlaceGenParams {
        instructions: match a.instructions {
            Instructions::Template => homeseek_tasks::InstructionSet::Template,
            Instructions::Seen => homeseek_tasks::InstructionSet::Seen,
            Instructions::Unseen => homeseek_tasks::InstructionSet::Unseen,
        },
        randomize_object: a.randomize_objects,
        ..PickPlaceGenParams::default()
    };
    let layout = DatasetLayout::new(&out_root);
    let split_file = layout.split_file(&a.split);
    let mut sentences: Vec<String> = Vec::new();
    let progress = bar(files.len() as u64, "scenes", a.json);
    let mut summaries = Vec::new();
    let collection = a
        .scenes
        .file_name()
        .map_or("scenes".into(), |n| n.to_string_lossy().to_string());
    for (k, file) in files.iter().enumerate() {
        let scene = load_scene(file, None, &LoadLimits::default())
            .with_context(|| format!("loading {}", file.display()))?;
        let name = file
            .file_name()
            .expect("a file")
            .to_string_lossy()
            .to_string();
        let ctx = SceneContext::new(scene, &blind())
            .with_context(|| format!("{}: navmesh and map", file.display()))?;
        let seed = a.seed.wrapping_add(k as u64);
        let mut rng = Pcg64Mcg::new(seed as u128 ^ 0x5eed_0b1e_c7a7_0000);
        let scene_id = format!("{collection}/{name}");
        let stem = file
            .file_stem()
            .expect("a file")
            .to_string_lossy()
            .to_string();
        let out = layout.content_file(&a.split, &stem);
        let (episodes, categories) = match a.task {
            Task::Objectnav => {
                let dataset =
                    objectnav_dataset(&ctx.scene, &ctx.nav, &scene_id, a.count, &params, &mut rng)
                        .with_context(|| format!("{}: episodes", file.display()))?;
                write(&out, &dataset.to_json_gz())?;
                (dataset.episodes.len(), dataset.goals_by_category.len())
            }
            Task::Pickplace => {
                let dataset = pickplace_dataset(
                    &ctx.scene, &ctx.nav, &scene_id, a.count, &pp_params, &mut rng,
                )
                .with_context(|| format!("{}: episodes", file.display()))?;
                write(&out, &dataset.to_json_gz())?;
                let mut kinds: Vec<&str> = dataset
                    .episodes
                    .iter()
                    .map(|e| e.instruction.instruction_text.as_str())
                    .collect();
                sentences.extend(kinds.iter().map(|s| s.to_string()));
                kinds.sort();
                kinds.dedup();
                (dataset.episodes.len(), kinds.len())
            }
        };
        let s = SceneSummary {
            scene: scene_id,
            episodes,
            categories,
            file: out,
        };
        if !a.json {
            progress.suspend(|| {
                println!(
                    "{}: {} episodes over {} {} -> {}",
                    s.scene,
                    s.episodes,
                    s.categories,
                    if a.task == Task::Objectnav {
                        "goal categories"
                    } else {
                        "instructions"
                    },
                    s.file.display()
                )
            });
        }
        summaries.push(s);
        progress.inc(1);
    }
    progress.finish_and_clear();
    match a.task {
        Task::Objectnav => {
            let header = ObjectNavDataset::with_categories(&params.categories);
            layout.write_header(&a.split, &header.to_json_gz())?;
        }
        Task::Pickplace => {
            sentences.sort();
            sentences.dedup();
            let header = PickPlaceDataset {
                homeseek_schema: Some(homeseek_tasks::SCHEMA_VERSION),
                instruction_vocab: serde_json::json!({
                    "sentences": sentences,
                    "words": homeseek_tasks::instruction_vocabulary(),
                }),
                ..Default::default()
            };
            layout.write_header(&a.split, &header.to_json_gz())?;
        }
    }
    let total: usize = summaries.iter().map(|s| s.episodes).sum();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "task": a.task.name(),
                "split": a.split,
                "split_file": split_file,
                "episodes": total,
                "scenes": summaries,
            }))?
        );
    } else {
        println!(
            "{total} episodes in {} scenes; split file {}",
            summaries.len(),
            split_file.display()
        );
    }
    Ok(())
}

/// A content file's scene stem: `content/home_000001.json.gz` → `home_000001`.
pub(crate) fn scene_stem(file: &Path) -> String {
    let name = file
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    name.strip_suffix(".json.gz").unwrap_or(&name).to_string()
}

/// A task's episode dataset as a split holds it.
pub(crate) trait SplitDataset: Clone + Sized {
    /// Parses one file; errors name `what`.
    fn parse(bytes: &[u8], what: &str) -> Result<Self>;
    /// Its episodes.
    fn len(&self) -> usize;
    /// Whether it holds no episodes.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl SplitDataset for ObjectNavDataset {
    fn parse(bytes: &[u8], what: &str) -> Result<Self> {
        Ok(ObjectNavDataset::from_json_gz(bytes, what)?)
    }
    fn len(&self) -> usize {
        self.episodes.len()
    }
}

impl SplitDataset for PickPlaceDataset {
    fn parse(bytes: &[u8], what: &str) -> Result<Self> {
        Ok(PickPlaceDataset::from_json_gz(bytes, what)?)
    }
    fn len(&self) -> usize {
        self.episodes.len()
    }
}

/// Reads an ObjectNav split (see [`read_split_of`]).
pub(crate) fn read_split(
    root: &Path,
    split: &str,
) -> Result<(ObjectNavDataset, Vec<(PathBuf, ObjectNavDataset)>)> {
    read_split_of(root, split)
}

/// Reads a split: the split file, and each content file (sorted), or the
/// split file's own episodes when it has no content folder.
pub(crate) fn read_split_of<D: SplitDataset>(
    root: &Path,
    split: &str,
) -> Result<(D, Vec<(PathBuf, D)>)> {
    let layout = DatasetLayout::new(root);
    let split_file = layout.split_file(split);
    let bytes = read_dataset_file(&split_file).context("reading the split file")?;
    let header = D::parse(&bytes, &split_file.display().to_string())?;
    let mut parts = Vec::new();
    if layout.content_dir(split).is_dir() {
        for f in layout.content_files(split)? {
            let bytes = read_dataset_file(&f)?;
            let d = D::parse(&bytes, &f.display().to_string())?;
            parts.push((f, d));
        }
    } else if !header.is_empty() {
        parts.push((split_file.clone(), header.clone()));
    }
    Ok((header, parts))
}

#[derive(Serialize, Default)]
struct DemoSummary {
    episodes: usize,
    successes: usize,
    success_rate: f32,
    mean_spl: f32,
    mean_steps: f32,
    mean_path_length: f32,
}

fn demos(a: DemoArgs) -> Result<()> {
    let episodes_root = a
        .episodes
        .clone()
        .unwrap_or_else(|| a.task.default_root(false));
    let out_root = a.out.clone().unwrap_or_else(|| a.task.default_root(true));
    if a.task == Task::Pickplace {
        return pickplace_demos(&a, &episodes_root, &out_root);
    }
    let explorer = homeseek_tasks::Explorer::default();
    let (header, parts) = read_split(&episodes_root, &a.split)?;
    let total: usize = parts.iter().map(|p| p.1.episodes.len()).sum();
    if total == 0 {
        bail!(
            "{}: the split {:?} has no episodes",
            episodes_root.display(),
            a.split
        );
    }
    let out_layout = DatasetLayout::new(&out_root);
    let progress = bar(total as u64, "episodes", a.json);
    let mut sum = DemoSummary::default();
    let (mut spl, mut steps, mut length) = (0.0f64, 0.0f64, 0.0f64);
    for (file, mut dataset) in parts {
        dataset.resolve_goals()?;
        let Some(first) = dataset.episodes.first() else {
            continue;
        };
        let scene = episode_scene(&a.scenes, &first.episode_id, &first.scene_id)?;
        let ctx = SceneContext::new(scene, &blind())?;
        let mut env = ObjectNavEnv::new(&ctx, blind())?;
        let mut out = dataset.clone();
        out.homeseek_schema = Some(homeseek_tasks::SCHEMA_VERSION);
        for (i, e) in dataset.episodes.iter().enumerate() {
            if e.scene_basename() != first.scene_basename() {
                bail!(
                    "{}: episode {} is in scene {}, the file's first is in {}",
                    file.display(),
                    e.episode_id,
                    e.scene_id,
                    first.scene_id
                );
            }
            let demo = match a.demonstrator {
                Demonstrator::ShortestPath => shortest_path_demo(&mut env, e),
                Demonstrator::Explorer => explorer.demonstrate(&mut env, e),
            }
            .with_context(|| format!("episode {} of {}", e.episode_id, e.scene_id))?;
            sum.episodes += 1;
            sum.successes += (demo.metrics.success > 0.5) as usize;
            spl += demo.metrics.spl as f64;
            steps += demo.metrics.steps as f64;
            length += demo.metrics.path_length as f64;
            let mut kept = demo.episode;
            kept.goals.clear(); // they stay in goals_by_category
            out.episodes[i] = kept;
            progress.inc(1);
        }
        let stem = scene_stem(&file);
        out_layout.write_content(&a.split, &stem, &out.to_json_gz())?;
    }
    progress.finish_and_clear();
    out_layout.write_header(&a.split, &header.to_json_gz())?;
    let n = sum.episodes.max(1) as f64;
    sum.success_rate = sum.successes as f32 / n as f32;
    sum.mean_spl = (spl / n) as f32;
    sum.mean_steps = (steps / n) as f32;
    sum.mean_path_length = (length / n) as f32;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&sum)?);
    } else {
        println!(
            "{} demonstrations: success {:.1}%, SPL {:.3}, {:.1} steps, {:.2} m on average -> {}",
            sum.episodes,
            100.0 * sum.success_rate,
            sum.mean_spl,
            sum.mean_steps,
            sum.mean_path_length,
            out_root.join(&a.split).display()
        );
    }
    Ok(())
}

/// Loads the scene an episode names, looked up by file name in `dir`.
pub(crate) fn episode_scene(
    dir: &Path,
    episode: &str,
    scene_id: &str,
) -> Result<homeseek_geometry::Scene> {
    let basename = scene_id.rsplit('/').next().unwrap_or(scene_id);
    let file = dir.join(basename);
    if !file.exists() {
        return Err(homeseek_tasks::TaskError::MissingScene {
            episode: episode.to_string(),
            scene: scene_id.to_string(),
            detail: format!("no {}", file.display()),
        }
        .into());
    }
    load_scene(&file, None, &LoadLimits::default())
        .with_context(|| format!("loading {}", file.display()))
}

fn pickplace_demos(a: &DemoArgs, root: &Path, out_root: &Path) -> Result<()> {
    let (header, parts) = read_split_of::<PickPlaceDataset>(root, &a.split)?;
    let total: usize = parts.iter().map(|p| p.1.episodes.len()).sum();
    if total == 0 {
        bail!(
            "{}: the split {:?} has no episodes",
            root.display(),
            a.split
        );
    }
    let out_layout = DatasetLayout::new(out_root);
    let progress = bar(total as u64, "episodes", a.json);
    let mut sum = DemoSummary::default();
    let (mut spl, mut steps, mut length) = (0.0f64, 0.0f64, 0.0f64);
    let mut failed = Vec::new();
    let mut config = TaskConfig::pickplace();
    config.sensor.rgb = false;
    config.sensor.depth = false;
    let explorer = homeseek_tasks::PickPlaceExplorer::default();
    for (file, dataset) in parts {
        let Some(first) = dataset.episodes.first() else {
            continue;
        };
        let scene = episode_scene(&a.scenes, &first.episode_id, &first.scene_id)?;
        let ctx = SceneContext::new(scene, &config)?;
        let mut env = PickPlaceEnv::new(&ctx, config.clone())?;
        let mut out = dataset.clone();
        out.homeseek_schema = Some(homeseek_tasks::SCHEMA_VERSION);
        out.episodes.clear();
        for e in &dataset.episodes {
            sum.episodes += 1;
            let demo = match a.demonstrator {
                Demonstrator::ShortestPath => pickplace_shortest_path_demo(&mut env, e),
                Demonstrator::Explorer => explorer.demonstrate(&mut env, e),
            };
            match demo {
                // The explorer may fail, as people do: only its successes
                // are written, as a study keeps only successful ones.
                Ok(demo) if demo.metrics.success < 0.5 => failed.push(format!(
                    "{} {}: the explorer did not succeed ({} steps)",
                    e.scene_id, e.episode_id, demo.metrics.steps
                )),
                Ok(demo) => {
                    sum.successes += (demo.metrics.success > 0.5) as usize;
                    spl += demo.metrics.spl as f64;
                    steps += demo.metrics.steps as f64;
                    length += demo.metrics.path_length as f64;
                    out.episodes.push(demo.episode);
                }
                // A demonstration the scripted planner cannot finish is left
                // out of the output and reported, not written half-done.
                Err(err) => failed.push(format!("{} {}: {err}", e.scene_id, e.episode_id)),
            }
            progress.inc(1);
        }
        let stem = scene_stem(&file);
        out_layout.write_content(&a.split, &stem, &out.to_json_gz())?;
    }
    progress.finish_and_clear();
    out_layout.write_header(&a.split, &header.to_json_gz())?;
    let n = sum.episodes.max(1) as f64;
    let written = (n - failed.len() as f64).max(1.0);
    sum.success_rate = sum.successes as f32 / n as f32;
    sum.mean_spl = (spl / n) as f32;
    sum.mean_steps = (steps / written) as f32;
    sum.mean_path_length = (length / written) as f32;
    if a.json {
        let mut v = serde_json::to_value(&sum)?;
        v["failed"] = serde_json::json!(failed);
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for f in &failed {
            eprintln!("no demonstration: {f}");
        }
        println!(
            "{} pick-and-place demonstrations: success {:.1}%, {:.1} steps, {:.2} m on average -> {}",
            sum.episodes,
            100.0 * sum.success_rate,
            sum.mean_steps,
            sum.mean_path_length,
            out_root.join(&a.split).display()
        );
    }
    Ok(())
}

pub fn run_episodes(c: EpisodesCommand) -> Result<()> {
    match c {
        EpisodesCommand::Gen(a) => generate(a),
    }
}

pub fn run_demos(c: DemosCommand) -> Result<()> {
    match c {
        DemosCommand::Gen(a) => demos(a),
    }
}
