//! `homeseek run`: the paper's experiment in one command, through the
//! `homeseek-experiment` library. This file parses the arguments, draws
//! the library's progress as bars, and writes the run folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use homeseek_experiment::{
    Event, ExperimentConfig, HumanDemonstrations, Observer, PerSource, PickPlaceResults, Preset,
    RunResults, Source, Stage, Task, TrajectoryMap, pickplace_report, pickplace_table_text,
    run_report, table_text_for,
};
use homeseek_geometry::formats::save_scene;
use homeseek_tasks::ObjectNavEpisode;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::episodes::{episode_scene, read_split};
use crate::figures::{colour, top_down_map};
use crate::layout::{DatasetLayout, write};

/// The presets shipped with the experiment library.
#[derive(Clone, Copy, ValueEnum)]
pub enum PresetArg {
    /// A smoke test of every stage in seconds (its numbers mean nothing).
    Tiny,
    /// A small study that finishes in about two minutes on two cores.
    Quick,
    /// The quick model on more data, with a dataset-size sweep (under a
    /// quarter of an hour on two cores).
    Medium,
    /// More homes and demonstrations, 64×64 inputs, a 512-unit GRU and a
    /// sweep (about half an hour on two cores, 8 GB of memory).
    Full,
    /// The paper's protocol at pilot size: homes of 10-12 rooms, episodes
    /// that need search, three seeds, greedy and sampled evaluation, the
    /// paired statistics (under half an hour on two cores).
    Pilot,
    /// The pilot's protocol and model on 3.3 times its demonstrations and
    /// 3 times its unseen episodes (about an hour on two cores).
    Paper,
    /// The quick study on homes furnished with real Sweet Home 3D models
    /// (needs `apt-get install sweethome3d-furniture`).
    Furnished,
}

impl From<PresetArg> for Preset {
    fn from(p: PresetArg) -> Preset {
        match p {
            PresetArg::Tiny => Preset::Tiny,
            PresetArg::Quick => Preset::Quick,
            PresetArg::Medium => Preset::Medium,
            PresetArg::Full => Preset::Full,
            PresetArg::Pilot => Preset::Pilot,
            PresetArg::Paper => Preset::Paper,
            PresetArg::Furnished => Preset::Furnished,
        }
    }
}

/// The tasks an experiment can study.
#[derive(Clone, Copy, ValueEnum)]
pub enum TaskArg {
    /// ObjectNav ("find a chair").
    Objectnav,
    /// Pick-and-Place ("place the mug on the counter"): presets tiny, quick, full.
    Pickplace,
}

#[derive(Args)]
pub struct RunArgs {
    /// Which embedded experiment.
    #[arg(long, value_enum, default_value = "quick")]
    preset: PresetArg,
    /// The task of the embedded experiment (a `--config` names its own).
    #[arg(long, value_enum, default_value = "objectnav")]
    task: TaskArg,
    /// An experiment config (TOML) instead of a preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Where runs go (`<runs>/<name>/`).
    #[arg(long, default_value = "runs")]
    runs: PathBuf,
    /// People's demonstrations to imitate in place of the explorer's: a
    /// dataset root as `homeseek collect export` writes it (ObjectNav, with
    /// `reference_replay`); the training homes are theirs.
    #[arg(long)]
    human_demos: Option<PathBuf>,
    /// The split of `--human-demos`.
    #[arg(long, default_value = "train")]
    human_split: String,
    /// The folder of the scenes `--human-demos` names.
    #[arg(long, default_value = "data/scene_datasets/homeseek")]
    human_scenes: PathBuf,
    /// Print the comparison table as JSON.
    #[arg(long)]
    json: bool,
}

/// Reads an exported study: every demonstration with its home.
fn human_demonstrations(a: &RunArgs, root: &Path) -> Result<HumanDemonstrations> {
    let (_, parts) = read_split(root, &a.human_split)?;
    let mut by_scene: BTreeMap<String, (homeseek_geometry::Scene, Vec<ObjectNavEpisode>)> =
        BTreeMap::new();
    for (file, mut d) in parts {
        d.resolve_goals()
            .with_context(|| format!("{}", file.display()))?;
        for e in d.episodes {
            if e.reference_replay.as_ref().is_none_or(|r| r.len() < 2) {
                bail!(
                    "{}: episode {} has no reference_replay: not a demonstration",
                    file.display(),
                    e.episode_id
                );
            }
            let key = e.scene_basename().to_string();
            if !by_scene.contains_key(&key) {
                let scene = episode_scene(&a.human_scenes, &e.episode_id, &e.scene_id)?;
                by_scene.insert(key.clone(), (scene, Vec::new()));
            }
            by_scene.get_mut(&key).expect("inserted").1.push(e);
        }
    }
    if by_scene.is_empty() {
        bail!(
            "{}: no demonstrations in split {:?}",
            root.display(),
            a.human_split
        );
    }
    Ok(HumanDemonstrations {
        homes: by_scene.into_values().collect(),
    })
}

/// The library's events as progress bars (with ETA) and log lines on
/// stderr; all hidden with `--json`.
struct Bars {
    multi: MultiProgress,
    bars: Mutex<Vec<(Stage, ProgressBar)>>,
    quiet: bool,
}

impl Bars {
    fn new(quiet: bool) -> Bars {
        let multi = if quiet {
            MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
        } else {
            MultiProgress::new()
        };
        Bars {
            multi,
            bars: Mutex::new(Vec::new()),
            quiet,
        }
    }

    fn with_bar(&self, stage: Stage, f: impl FnOnce(&ProgressBar)) {
        let bars = self.bars.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, b)) = bars.iter().find(|(s, _)| *s == stage) {
            f(b);
        }
    }
}

impl Observer for Bars {
    fn observe(&self, event: Event<'_>) {
        match event {
            Event::Begin { stage, total } => {
                let b = self.multi.add(ProgressBar::new(total));
                b.set_style(
                    ProgressStyle::with_template(
                        "{prefix:>34} {bar:30} {pos}/{len} {msg}  {elapsed} (eta {eta})",
                    )
                    .expect("valid template"),
                );
                b.set_prefix(stage.to_string());
                let mut bars = self.bars.lock().unwrap_or_else(|p| p.into_inner());
                bars.retain(|(s, _)| *s != stage);
                bars.push((stage, b));
            }
            Event::Advance { stage } => self.with_bar(stage, |b| b.inc(1)),
            Event::Epoch {
                stage,
                epoch,
                loss,
                accuracy,
            } => self.with_bar(stage, |b| {
                b.set_message(format!(
                    "epoch {epoch}: loss {loss:.3}, accuracy {accuracy:.3}"
                ))
            }),
            Event::End { stage } => {
                let mut bars = self.bars.lock().unwrap_or_else(|p| p.into_inner());
                if let Some(k) = bars.iter().position(|(s, _)| *s == stage) {
                    let (_, b) = bars.remove(k);
                    // Training bars stay, with their last loss and accuracy.
                    if matches!(stage, Stage::Training { .. }) {
                        b.finish();
                    } else {
                        b.finish_and_clear();
                    }
                }
            }
            Event::Note(_) if self.quiet => {}
            Event::Note(line) => {
                if self.multi.is_hidden() {
                    // No terminal (a log file, CI): the bars are not drawn,
                    // and the notes are the progress.
                    eprintln!("{line}");
                } else {
                    // Printed above the bars.
                    let _ = self.multi.println(line);
                }
            }
        }
    }
}

/// Writes a run folder: `config.toml`, `scenes/{split}/`, complete
/// datasets in Habitat's layout under `datasets/objectnav/`, the chosen
/// `checkpoints/{source}/` (further training seeds' under
/// `checkpoints/seed_{seed}/{source}/`, the blind imitator's under
/// `checkpoints/blind_explorer/`), `figures/`, `metrics.json`,
/// `report.md` and `log.txt`.
pub fn write_run_folder(r: &RunResults, dir: &Path) -> Result<()> {
    write(&dir.join("config.toml"), r.config.to_toml()?.as_bytes())?;
    for (split, scene) in &r.homes {
        save_scene(scene, &dir.join("scenes").join(split.name()))
            .with_context(|| format!("saving scene {}", scene.name))?;
    }
    // Every split is complete (header and content), so `eval`, `replay`
    // and `train` read it as it is.
    let datasets = DatasetLayout::new(dir.join("datasets/objectnav"));
    let header = r.split_header().to_json_gz();
    for split in r.splits() {
        datasets.write_header(split.name(), &header)?;
    }
    for d in &r.datasets {
        datasets.write_content(d.split.name(), &d.scene, &d.dataset.to_json_gz())?;
    }
    write_checkpoints_and_maps(dir, &r.checkpoints, &r.maps, "goal instance")?;
    let blind = dir.join("checkpoints/blind_explorer");
    write(
        &blind.join("policy.safetensors"),
        &r.blind_checkpoint.tensors,
    )?;
    write(
        &blind.join("checkpoint.json"),
        r.blind_checkpoint.meta.as_bytes(),
    )?;
    for (seed, checkpoints) in &r.seed_checkpoints {
        write_checkpoints(
            &dir.join("checkpoints").join(format!("seed_{seed}")),
            checkpoints,
        )?;
    }
    write(&dir.join("metrics.json"), r.metrics.to_json().as_bytes())?;
    write(
        &dir.join("report.md"),
        run_report(&r.config, &r.metrics).as_bytes(),
    )?;
    let mut log = r.log.join("\n");
    log.push('\n');
    write(&dir.join("log.txt"), log.as_bytes())
}

/// `checkpoints/{source}/` and the runs' `figures/topdown_*.png`.
fn write_checkpoints_and_maps(
    dir: &Path,
    checkpoints: &PerSource<homeseek_learn::Checkpoint>,
    maps: &[TrajectoryMap],
    goals: &str,
) -> Result<()> {
    write_checkpoints(&dir.join("checkpoints"), checkpoints)?;
    for map in maps {
        trajectory_figure(dir, map, goals)?;
    }
    Ok(())
}

/// `{root}/{source}/policy.safetensors` and `checkpoint.json`.
fn write_checkpoints(
    root: &Path,
    checkpoints: &PerSource<homeseek_learn::Checkpoint>,
) -> Result<()> {
    for source in Source::ALL {
        let ck = &checkpoints[source];
        let cdir = root.join(source.key());
        write(&cdir.join("policy.safetensors"), &ck.tensors)?;
        write(&cdir.join("checkpoint.json"), ck.meta.as_bytes())?;
    }
    Ok(())
}

/// The top-down map of one episode with every method's path: the
/// shortest path first, the widest line, under the others.
fn trajectory_figure(dir: &Path, m: &TrajectoryMap, goals: &str) -> Result<()> {
    use homeseek_experiment::Method::*;
    let paths: Vec<_> = [
        ShortestPathDemonstrator,
        ExplorerDemonstrator,
        IlShortestPath,
        IlExplorer,
    ]
    .into_iter()
    .map(|k| (k, colour(k)))
    .collect();
    top_down_map(&dir.join(&m.figure), m, &paths, goals)
}

pub fn run(a: RunArgs) -> Result<()> {
    let c = match &a.config {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            ExperimentConfig::from_toml(&text, &p.display().to_string())?
        }
        None => {
            let task = match a.task {
                TaskArg::Objectnav => Task::ObjectNav,
                TaskArg::Pickplace => Task::PickPlace,
            };
            ExperimentConfig::preset_for(task, a.preset.into()).with_context(|| {
                "Pick-and-Place has the presets tiny, quick and full (no medium, pilot or paper)"
                    .to_string()
            })?
        }
    };
    if c.task == Task::PickPlace {
        if a.human_demos.is_some() {
            bail!(
                "--human-demos takes ObjectNav demonstrations; a Pick-and-Place run imitates the explorer"
            );
        }
        return run_pickplace_cli(&a, &c);
    }
    let dir = a.runs.join(&c.name);
    let bars = Bars::new(a.json);
    let results = match &a.human_demos {
        None => homeseek_experiment::run(&c, &bars)?,
        Some(root) => {
            let human = human_demonstrations(&a, root)?;
            homeseek_experiment::run_with_humans(&c, &human, &bars)?
        }
    };
    write_run_folder(&results, &dir)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(results.table())?);
    } else {
        println!(
            "{}",
            table_text_for(
                results.table(),
                results.metrics.human_demonstrations.is_some()
            )
        );
        println!(
            "run folder: {} (config.toml, metrics.json, report.md, checkpoints/)",
            dir.display()
        );
    }
    Ok(())
}

/// `homeseek run --task pickplace`: runs the experiment and writes its folder.
fn run_pickplace_cli(a: &RunArgs, c: &ExperimentConfig) -> Result<()> {
    let dir = a.runs.join(&c.name);
    let bars = Bars::new(a.json);
    let results = homeseek_experiment::run_pickplace(c, &bars)?;
    write_pickplace_folder(&results, &dir)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&results.metrics.splits)?);
    } else {
        println!("{}", pickplace_table_text(&results.metrics));
        println!(
            "run folder: {} (config.toml, metrics.json, report.md, checkpoints/)",
            dir.display()
        );
    }
    Ok(())
}

/// Writes a Pick-and-Place run folder: `config.toml`, `scenes/{train,val}/`
/// (`val` holds the new homes), the datasets in Habitat-Web's layout under
/// `datasets/pickplace/` (`train` with the demonstrations, `select`,
/// `new_inits`, `new_instructions`, `new_homes`), the chosen
/// `checkpoints/{source}/`, `figures/`, `metrics.json`, `report.md` and
/// `log.txt`.
pub fn write_pickplace_folder(r: &PickPlaceResults, dir: &Path) -> Result<()> {
    write(&dir.join("config.toml"), r.config.to_toml()?.as_bytes())?;
    for (split, scene) in &r.homes {
        save_scene(scene, &dir.join("scenes").join(split.name()))
            .with_context(|| format!("saving scene {}", scene.name))?;
    }
    let datasets = DatasetLayout::new(dir.join("datasets/pickplace"));
    let header = homeseek_tasks::PickPlaceDataset {
        homeseek_schema: Some(homeseek_tasks::SCHEMA_VERSION),
        ..Default::default()
    }
    .to_json_gz();
    let splits: std::collections::BTreeSet<&str> = r.datasets.iter().map(|d| d.split).collect();
    for split in splits {
        datasets.write_header(split, &header)?;
    }
    for d in &r.datasets {
        datasets.write_content(d.split, &d.scene, &d.dataset.to_json_gz())?;
    }
    write_checkpoints_and_maps(dir, &r.checkpoints, &r.maps, "object start, receptacle")?;
    write(&dir.join("metrics.json"), r.metrics.to_json().as_bytes())?;
    write(
        &dir.join("report.md"),
        pickplace_report(&r.config, &r.metrics).as_bytes(),
    )?;
    let mut log = r.log.join("\n");
    log.push('\n');
    write(&dir.join("log.txt"), log.as_bytes())
}
