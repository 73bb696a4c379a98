//! The Pick-and-Place experiment: the paper's §4.2 comparison.
//!
//! [`run_pickplace`] takes an [`ExperimentConfig`] whose task is
//! Pick-and-Place and returns [`PickPlaceResults`]: procedural training
//! homes and new homes; episodes with the object at random places and
//! instructions in several phrasings; the human-like
//! [`PickPlaceExplorer`](homeseek_tasks::PickPlaceExplorer)'s demonstrations
//! (successful ones kept) and shortest-path demonstrations matched to them
//! in total steps; one CNN+GRU policy with the instruction LSTM imitating
//! each by behaviour cloning with inflection weighting, its checkpoint
//! chosen on held-out episodes; both imitators and both demonstrators on
//! the paper's three splits (new initialisations, new instructions, new
//! homes), with success, SPL and each phase of the task.

mod episodes;
mod metrics;
mod policy;
mod report;

use std::sync::Mutex;
use std::time::Instant;

use homeseek_geometry::Scene;
use homeseek_learn::{Checkpoint, Policy};
use homeseek_tasks::{
    InstructionSet, PickPlaceDataset, PickPlaceDemonstration, PickPlaceEnv, PickPlaceEpisode,
    PickPlaceExplorer,
};

pub use episodes::PickPlaceSplit;
pub use metrics::{
    PickPlaceAggregate, PickPlaceComparison, PickPlaceDemoSummary, PickPlaceEpisodeRecord,
    PickPlaceEvalEpisode, PickPlaceEvalMetrics, PickPlaceRunMetrics, PickPlaceSecondary,
    PickPlaceSeedRow, PickPlaceSplitResult,
};
pub use policy::{
    PickPlaceRollout, evaluate_pickplace_episode, evaluate_pickplace_policy,
    pickplace_demo_trajectory, pickplace_observation_input,
};
pub use report::{pickplace_report, pickplace_table_text};

use crate::artefacts::{PerSource, TrajectoryRecord};
use crate::config::{ExperimentConfig, Task};
use crate::demos::fill_round_robin;
use crate::error::{ExperimentError, Result};
use crate::homes::{Home, HomeMaker};
use crate::method::{Method, PerMethod, Source};
use crate::parallel::map_indices;
use crate::progress::{Event, Observer, Split, Stage};
use crate::rollout::sampling_stream;
use crate::run::TrajectoryMap;
use crate::statistics::{BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, PairedComparison, SeedOutcomes};
use crate::train::{Score, Trained, train_both, train_rendered};
use episodes::solvable_episodes;

/// Everything a Pick-and-Place run produced, in memory.
pub struct PickPlaceResults {
    /// The config run.
    pub config: ExperimentConfig,
    /// The tables and everything behind them (`metrics.json`).
    pub metrics: PickPlaceRunMetrics,
    /// Every home: the training homes (`Split::Train`) and the new homes
    /// (`Split::Val`).
    pub homes: Vec<(Split, Scene)>,
    /// Every split's episodes, one dataset per home.
    pub datasets: Vec<PickPlaceEpisodes>,
    /// The chosen checkpoint of each imitator.
    pub checkpoints: PerSource<Checkpoint>,
    /// One new-homes episode per home with every method's path, to draw.
    pub maps: Vec<TrajectoryMap>,
    /// The run's log, a line per note.
    pub log: Vec<String>,
}

/// One home's episodes in a split of the run.
pub struct PickPlaceEpisodes {
    /// `"train"` (the demonstrations), `"select"`, or a [`PickPlaceSplit`]'s key.
    pub split: &'static str,
    /// The scene's name.
    pub scene: String,
    /// Its episodes (the training ones with their demonstrations).
    pub dataset: PickPlaceDataset,
}

/// A demonstration and the index of the training home it was made in.
type HomeDemo = (usize, PickPlaceDemonstration);

fn steps_of(d: &[HomeDemo]) -> usize {
    d.iter().map(|(_, d)| d.metrics.steps as usize).sum()
}

/// Runs the Pick-and-Place experiment, telling `observer` of its progress.
/// Nothing is written anywhere.
///
/// ```
/// use homeseek_experiment::{ExperimentConfig, Method, PickPlaceSplit, Preset, Silent, Task, run_pickplace};
///
/// let c = ExperimentConfig::preset_for(Task::PickPlace, Preset::Tiny).unwrap();
/// let r = run_pickplace(&c, &Silent)?;
/// let new_homes = r.metrics.split(PickPlaceSplit::NewHomes).unwrap();
/// assert!(new_homes[Method::ShortestPathDemonstrator].success > 0.99);
/// # Ok::<(), homeseek_experiment::ExperimentError>(())
/// ```
pub fn run_pickplace(c: &ExperimentConfig, observer: &dyn Observer) -> Result<PickPlaceResults> {
    c.validate(&c.name)?;
    if c.task != Task::PickPlace {
        return Err(ExperimentError::Config {
            what: c.name.clone(),
            problem: "run_pickplace needs task = \"pickplace\" (ObjectNav runs through run)".into(),
        });
    }
    let t0 = Instant::now();
    let log = Mutex::new(Vec::new());
    let note = |s: String| {
        observer.observe(Event::Note(&s));
        log.lock().unwrap_or_else(|p| p.into_inner()).push(s);
    };
    note(format!(
        "generating {} training homes and {} new homes",
        c.train_homes, c.val_homes
    ));
    let maker = HomeMaker::new(c)?;
    let train = maker.make(Split::Train, c.train_seed, c.train_homes, observer)?;
    let new_homes = maker.make(Split::Val, c.val_seed, c.val_homes, observer)?;
    let mut datasets = Vec::new();

    // Demonstrations: the explorer on the first episodes of each home, its
    // successes kept; shortest paths on the others until the steps match.
    let explorer = PickPlaceExplorer::default();
    let stage = Stage::Demonstrations;
    observer.observe(Event::Begin {
        stage,
        total: train.len() as u64,
    });
    let (mut ex, mut ex_attempts, mut pool) = (Vec::new(), Vec::new(), Vec::new());
    for (h, home) in train.iter().enumerate() {
        let (mut d, mut shortest) = solvable_episodes(
            c,
            home,
            c.demos_per_home * 4,
            InstructionSet::Seen,
            c.train_seed + h as u64,
        )?;
        let mut env = PickPlaceEnv::new(&home.ctx, c.blind_task_config())?;
        let split_at = c.demos_per_home.min(d.episodes.len());
        for e in &d.episodes[..split_at] {
            let demo = explorer.demonstrate(&mut env, e)?;
            ex_attempts.push(demo.clone());
            if demo.metrics.success > 0.5 {
                ex.push((h, demo));
            }
        }
        pool.push(shortest.split_off(split_at));
        d.episodes.truncate(split_at);
        datasets.push((h, d));
        observer.observe(Event::Advance { stage });
    }
    observer.observe(Event::End { stage });
    let target = steps_of(&ex);
    // The shortest paths were made when the episodes were found solvable.
    let sp = fill_round_robin(&pool, target, |_, demo: &PickPlaceDemonstration| {
        Ok((demo.metrics.steps as usize, demo.clone()))
    })?;
    if ex.is_empty() || sp.is_empty() {
        return Err(ExperimentError::Mismatch(format!(
            "no demonstrations to train on (explorer {} of {}, shortest paths {})",
            ex.len(),
            ex_attempts.len(),
            sp.len()
        )));
    }
    note(format!(
        "demonstrations: explorer {} successful of {} / {} steps, shortest path {} / {} steps",
        ex.len(),
        ex_attempts.len(),
        steps_of(&ex),
        sp.len(),
        steps_of(&sp)
    ));
    // The training datasets hold every demonstration made in each home.
    for (h, d) in &mut datasets {
        d.episodes = ex
            .iter()
            .chain(&sp)
            .filter(|(k, _)| k == h)
            .map(|(_, demo)| demo.episode.clone())
            .collect();
        for (i, e) in d.episodes.iter_mut().enumerate() {
            e.episode_id = i.to_string();
        }
    }

    // Checkpoint selection: further episodes of the first training homes.
    let mut select: Vec<(usize, PickPlaceDataset)> = Vec::new();
    if c.selects() {
        for (h, home) in train.iter().enumerate().take(c.select_homes as usize) {
            let (d, _) = solvable_episodes(
                c,
                home,
                c.select_episodes_per_home,
                InstructionSet::Seen,
                c.select_seed + h as u64,
            )?;
            select.push((h, d));
        }
        note(format!(
            "checkpoint selection every {} epochs on {} held-out episodes of {} training homes",
            c.select_every,
            select.iter().map(|s| s.1.episodes.len()).sum::<usize>(),
            select.len()
        ));
    }

    // Both imitators of one training seed (`None`: the first).
    let train_pair = |cs: &ExperimentConfig, seed: Option<u64>| {
        train_both(|source| {
            let demos = match source {
                Source::ShortestPath => &sp,
                Source::Explorer => &ex,
            };
            train_one(cs, &train, demos, &select, source, seed, observer)
        })
    };
    let seeds = c.training_seeds();
    let c0 = c.with_seed(seeds[0]);
    let [il_sp, il_ex] = train_pair(&c0, None)?;
    note(format!("trained on shortest_path: {}", il_sp.line));
    note(format!("trained on explorer: {}", il_ex.line));

    // The three splits: (split, home index, the home).
    let mut jobs: Vec<(PickPlaceSplit, usize, &Home)> = Vec::new();
    for split in PickPlaceSplit::ALL {
        let homes = if split == PickPlaceSplit::NewHomes {
            &new_homes
        } else {
            &train
        };
        jobs.extend(homes.iter().enumerate().map(|(h, home)| (split, h, home)));
    }
    let stage = Stage::Evaluation;
    observer.observe(Event::Begin {
        stage,
        total: (jobs.len() * c.val_episodes_per_home) as u64,
    });
    let policies = [&il_sp.policy, &il_ex.policy];
    let explorer = &explorer;
    // Every home of every split on every core, gathered in job order.
    let results = map_indices(jobs.len(), |k| {
        let (split, h, home) = jobs[k];
        eval_home(&c0, split, h, home, policies, explorer, observer)
    })?;
    observer.observe(Event::End { stage });

    let mut per_split: Vec<(PickPlaceSplit, PerMethod<Vec<PickPlaceRollout>>)> =
        PickPlaceSplit::ALL
            .iter()
            .map(|&s| (s, PerMethod::default()))
            .collect();
    // Every evaluation episode's split and home, and the first seed's
    // imitators on it, in job order.
    let mut keys: Vec<(PickPlaceSplit, String)> = Vec::new();
    let mut first: Vec<[PickPlaceRollout; 2]> = Vec::new();
    let mut records = Vec::new();
    let mut eval_datasets = Vec::new();
    let mut maps = Vec::new();
    let mut trajectories = Vec::new();
    for (&(split, _, home), r) in jobs.iter().zip(results) {
        let slot = per_split
            .iter_mut()
            .find(|(s, _)| *s == split)
            .expect("every split listed");
        for (e, all) in r.dataset.episodes.iter().zip(&r.rollouts) {
            records.push(PickPlaceEpisodeRecord {
                split,
                scene: home.id.clone(),
                episode: e.episode_id.clone(),
                instruction: e.instruction.instruction_text.clone(),
                success: PerMethod::from_fn(|m| all[m].metrics.success),
                spl: PerMethod::from_fn(|m| all[m].metrics.spl),
                steps: PerMethod::from_fn(|m| all[m].metrics.steps),
            });
            for m in Method::ALL {
                slot.1[m].push(all[m].clone());
            }
            keys.push((split, home.id.clone()));
            first.push([all.il_shortest_path.clone(), all.il_explorer.clone()]);
        }
        if split == PickPlaceSplit::NewHomes
            && let (Some(e), Some(all)) = (r.dataset.episodes.first(), r.rollouts.first())
        {
            let map = trajectory_map(home, e, all)?;
            trajectories.push(TrajectoryRecord {
                scene: home.id.clone(),
                episode: e.episode_id.clone(),
                figure: map.figure.clone(),
                paths: map.paths.clone(),
            });
            maps.push(map);
        }
        eval_datasets.push(PickPlaceEpisodes {
            split: split.key(),
            scene: home.ctx.scene.name.clone(),
            dataset: r.dataset,
        });
    }
    // Further training seeds: both imitators again, on the same episodes.
    let episodes: Vec<(&Home, &PickPlaceDataset)> = jobs
        .iter()
        .zip(&eval_datasets)
        .map(|(&(_, _, home), d)| (home, &d.dataset))
        .collect();
    let mut plays: Vec<SeedPlay> = vec![(seeds[0], first)];
    let mut further = Vec::new();
    for &s in &seeds[1..] {
        let cs = c.with_seed(s);
        let [a, b] = train_pair(&cs, Some(s))?;
        note(format!("seed {s}: trained on shortest_path: {}", a.line));
        note(format!("seed {s}: trained on explorer: {}", b.line));
        plays.push((
            s,
            play_imitators(&cs, &episodes, [&a.policy, &b.policy], observer)?,
        ));
        further.push((s, a, b));
    }
    // The imitators of every seed acting the other way, on the same episodes.
    let secondary = if c.secondary_mode {
        let mut sec = Vec::new();
        let all = [(seeds[0], &il_sp, &il_ex)]
            .into_iter()
            .chain(further.iter().map(|(s, a, b)| (*s, a, b)));
        for (s, a, b) in all {
            let cs = c.other_mode().with_seed(s);
            sec.push((
                s,
                play_imitators(&cs, &episodes, [&a.policy, &b.policy], observer)?,
            ));
        }
        Some(sec)
    } else {
        None
    };
    let splits = per_split
        .into_iter()
        .map(|(split, rs)| {
            let mut table = PerMethod::from_fn(|m| aggregate(&rs[m]));
            [table.il_shortest_path, table.il_explorer] = pooled(&keys, split, &plays);
            Ok(PickPlaceSplitResult {
                split,
                table,
                seeds: seed_rows(&keys, split, &plays),
                comparison: compare(&keys, split, &plays)?,
                secondary: match &secondary {
                    Some(sec) => {
                        let [shortest_path, explorer] = pooled(&keys, split, sec);
                        Some(PickPlaceSecondary {
                            sampled: !c.sample_actions,
                            aggregate: PerSource {
                                shortest_path,
                                explorer,
                            },
                            seeds: seed_rows(&keys, split, sec),
                            comparison: compare(&keys, split, sec)?,
                        })
                    }
                    None => None,
                },
            })
        })
        .collect::<Result<Vec<_>>>()?;
    for s in &splits {
        note(format!(
            "{}: IL on shortest paths {:.1}%, IL on the explorer {:.1}% of {} episodes",
            s.split.label(),
            100.0 * s.table.il_shortest_path.success,
            100.0 * s.table.il_explorer.success,
            s.table.il_explorer.episodes
        ));
        for line in s.comparison.iter().flat_map(PickPlaceComparison::lines) {
            note(format!("{}: {line}", s.split.label()));
        }
    }
    note(format!("finished in {:.0} s", t0.elapsed().as_secs_f64()));

    let summary = |kept: &[HomeDemo], attempts: &[PickPlaceDemonstration]| -> Result<_> {
        let rollouts = attempts
            .iter()
            .map(PickPlaceRollout::of_demo)
            .collect::<Result<Vec<_>>>()?;
        Ok(PickPlaceDemoSummary {
            episodes: kept.len(),
            steps: steps_of(kept),
            attempted: attempts.len(),
            aggregate: aggregate(&rollouts),
        })
    };
    let sp_attempts: Vec<_> = sp.iter().map(|(_, d)| d.clone()).collect();
    let metrics = PickPlaceRunMetrics {
        homeseek_schema: metrics::SCHEMA,
        task: "pickplace".into(),
        splits,
        demonstrations: PerSource {
            shortest_path: summary(&sp, &sp_attempts)?,
            explorer: summary(&ex, &ex_attempts)?,
        },
        selection: PerSource {
            shortest_path: il_sp.selection,
            explorer: il_ex.selection,
        },
        trajectories,
        episodes: records,
    };
    let mut out_datasets = Vec::new();
    for (h, d) in datasets.drain(..) {
        out_datasets.push(PickPlaceEpisodes {
            split: "train",
            scene: train[h].ctx.scene.name.clone(),
            dataset: d,
        });
    }
    for (h, d) in select {
        out_datasets.push(PickPlaceEpisodes {
            split: "select",
            scene: train[h].ctx.scene.name.clone(),
            dataset: d,
        });
    }
    out_datasets.extend(eval_datasets);
    let mut homes: Vec<(Split, Scene)> = Vec::new();
    for (split, hs) in [(Split::Train, train), (Split::Val, new_homes)] {
        homes.extend(hs.into_iter().map(|h| (split, h.ctx.scene)));
    }
    Ok(PickPlaceResults {
        config: c.clone(),
        metrics,
        homes,
        datasets: out_datasets,
        checkpoints: PerSource {
            shortest_path: il_sp.checkpoint,
            explorer: il_ex.checkpoint,
        },
        maps,
        log: log.into_inner().unwrap_or_else(|p| p.into_inner()),
    })
}

/// One training seed's imitators (`[shortest paths', explorer's]`) on
/// every evaluation episode, in job order.
type SeedPlay = (u64, Vec<[PickPlaceRollout; 2]>);

/// Both imitators on every evaluation episode (`episodes`: each job's
/// home and episodes), a home per core, as `c` says they act.
fn play_imitators(
    c: &ExperimentConfig,
    episodes: &[(&Home, &PickPlaceDataset)],
    policies: [&Policy<f32>; 2],
    observer: &dyn Observer,
) -> Result<Vec<[PickPlaceRollout; 2]>> {
    let stage = Stage::ImitatorEvaluation {
        seed: c.trainer.seed,
        sampled: c.sample_actions,
    };
    observer.observe(Event::Begin {
        stage,
        total: episodes.len() as u64,
    });
    let per_home = map_indices(episodes.len(), |k| -> Result<Vec<[PickPlaceRollout; 2]>> {
        let (home, d) = episodes[k];
        let mut env = PickPlaceEnv::new(&home.ctx, c.task_config())?;
        let mut out = Vec::new();
        for e in &d.episodes {
            let mut play = |p: &Policy<f32>| {
                let mut rng = sampling_stream();
                evaluate_pickplace_episode(&mut env, p, e, c.sample_actions.then_some(&mut rng))
            };
            out.push([play(policies[0])?, play(policies[1])?]);
        }
        observer.observe(Event::Advance { stage });
        Ok(out)
    })?;
    observer.observe(Event::End { stage });
    Ok(per_home.into_iter().flatten().collect())
}

/// The indices of `split`'s episodes.
fn of_split(keys: &[(PickPlaceSplit, String)], split: PickPlaceSplit) -> Vec<usize> {
    (0..keys.len()).filter(|&i| keys[i].0 == split).collect()
}

/// Both imitators' measures over every seed on `split` (every seed plays
/// the same episodes, so pooling is averaging).
fn pooled(
    keys: &[(PickPlaceSplit, String)],
    split: PickPlaceSplit,
    plays: &[SeedPlay],
) -> [PickPlaceAggregate; 2] {
    let idx = of_split(keys, split);
    [0, 1].map(|k| {
        let rs: Vec<PickPlaceRollout> = plays
            .iter()
            .flat_map(|(_, rs)| idx.iter().map(move |&i| rs[i][k].clone()))
            .collect();
        aggregate(&rs)
    })
}

/// Each seed's imitators on `split`.
fn seed_rows(
    keys: &[(PickPlaceSplit, String)],
    split: PickPlaceSplit,
    plays: &[SeedPlay],
) -> Vec<PickPlaceSeedRow> {
    plays
        .iter()
        .map(|play| {
            let [shortest_path, explorer] = pooled(keys, split, core::slice::from_ref(play));
            PickPlaceSeedRow {
                seed: play.0,
                aggregate: PerSource {
                    shortest_path,
                    explorer,
                },
            }
        })
        .collect()
}

/// The imitators paired on `split`'s episodes over every seed: success,
/// the object found and picked up; `None` when the split has no episodes.
fn compare(
    keys: &[(PickPlaceSplit, String)],
    split: PickPlaceSplit,
    plays: &[SeedPlay],
) -> Result<Option<PickPlaceComparison>> {
    let idx = of_split(keys, split);
    if idx.is_empty() {
        return Ok(None);
    }
    let homes: Vec<&str> = idx.iter().map(|&i| keys[i].1.as_str()).collect();
    let paired = |reached: fn(&homeseek_tasks::PickPlaceMetrics) -> bool| {
        let outcome = |rs: &[[PickPlaceRollout; 2]], k: usize| -> Vec<f64> {
            idx.iter()
                .map(|&i| f64::from(u8::from(reached(&rs[i][k].metrics))))
                .collect()
        };
        let outcomes: Vec<SeedOutcomes> = plays
            .iter()
            .map(|(s, rs)| (*s, outcome(rs, 1), outcome(rs, 0)))
            .collect();
        PairedComparison::of(&homes, &outcomes, 0.95, BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED)
    };
    Ok(Some(PickPlaceComparison {
        success: paired(|m| m.success > 0.5)?,
        found: paired(|m| m.found)?,
        picked: paired(|m| m.grabbed)?,
    }))
}

/// One home's episodes of one split, played by all four methods.
struct HomeEval {
    dataset: PickPlaceDataset,
    rollouts: Vec<PerMethod<PickPlaceRollout>>,
}

/// The seed of a split's episodes in home `h`.
fn split_seed(c: &ExperimentConfig, split: PickPlaceSplit, h: usize) -> u64 {
    let base = match split {
        PickPlaceSplit::NewInits => 1000,
        PickPlaceSplit::NewInstructions => 2000,
        PickPlaceSplit::NewHomes => 3000,
    };
    c.val_seed + base + h as u64
}

fn eval_home(
    c: &ExperimentConfig,
    split: PickPlaceSplit,
    h: usize,
    home: &Home,
    [il_sp, il_ex]: [&Policy<f32>; 2],
    explorer: &PickPlaceExplorer,
    observer: &dyn Observer,
) -> Result<HomeEval> {
    let (d, shortest) = solvable_episodes(
        c,
        home,
        c.val_episodes_per_home,
        split.instructions(),
        split_seed(c, split, h),
    )?;
    let mut seeing = PickPlaceEnv::new(&home.ctx, c.task_config())?;
    let mut blind = PickPlaceEnv::new(&home.ctx, c.blind_task_config())?;
    let sample = c.sample_actions;
    let mut rollouts = Vec::new();
    for (e, sp) in d.episodes.iter().zip(&shortest) {
        let (mut ra, mut rb) = (sampling_stream(), sampling_stream());
        rollouts.push(PerMethod {
            il_shortest_path: evaluate_pickplace_episode(
                &mut seeing,
                il_sp,
                e,
                sample.then_some(&mut ra),
            )?,
            il_explorer: evaluate_pickplace_episode(
                &mut seeing,
                il_ex,
                e,
                sample.then_some(&mut rb),
            )?,
            shortest_path_demonstrator: PickPlaceRollout::of_demo(sp)?,
            explorer_demonstrator: PickPlaceRollout::of_demo(
                &explorer.demonstrate(&mut blind, e)?,
            )?,
        });
        observer.observe(Event::Advance {
            stage: Stage::Evaluation,
        });
    }
    // A home that allowed fewer episodes still counts as done.
    for _ in d.episodes.len()..c.val_episodes_per_home {
        observer.observe(Event::Advance {
            stage: Stage::Evaluation,
        });
    }
    Ok(HomeEval {
        dataset: d,
        rollouts,
    })
}

fn aggregate(rs: &[PickPlaceRollout]) -> PickPlaceAggregate {
    let ms: Vec<_> = rs.iter().map(|r| r.metrics.clone()).collect();
    let actions: Vec<_> = rs.iter().map(PickPlaceRollout::action_counts).collect();
    PickPlaceAggregate::of(&ms, &actions)
}

/// The top-down map of one episode with every method's path; the "goals"
/// are where the object starts and the receptacle.
fn trajectory_map(
    home: &Home,
    episode: &PickPlaceEpisode,
    rollouts: &PerMethod<PickPlaceRollout>,
) -> Result<TrajectoryMap> {
    TrajectoryMap::new(
        &home.ctx,
        &episode.episode_id,
        episode.start_position,
        episode.objects.iter().map(|o| o.position).collect(),
        PerMethod::from_fn(|m| rollouts[m].path.clone()),
    )
}

/// Mean success, SPL and share of episodes where the object was picked up
/// (the tie-break while nothing succeeds yet) on the selection episodes.
fn selection_score(
    c: &ExperimentConfig,
    train: &[Home],
    policy: &Policy<f32>,
    select: &[(usize, PickPlaceDataset)],
) -> Result<Score> {
    let mut rs = Vec::new();
    for (h, d) in select {
        let mut env = PickPlaceEnv::new(&train[*h].ctx, c.task_config())?;
        rs.extend(evaluate_pickplace_policy(
            &mut env,
            policy,
            &d.episodes,
            c.sample_actions,
        )?);
    }
    let a = aggregate(&rs);
    Ok((a.success, a.spl, a.picked))
}

/// Renders one source's demonstrations and trains its imitator, choosing
/// the checkpoint on the selection episodes.
fn train_one(
    c: &ExperimentConfig,
    train: &[Home],
    demos: &[HomeDemo],
    select: &[(usize, PickPlaceDataset)],
    source: Source,
    seed: Option<u64>,
    observer: &dyn Observer,
) -> Result<Trained> {
    let cfg = c.policy_config();
    let mut rendered = Vec::with_capacity(demos.len());
    for (h, demo) in demos {
        let mut env = PickPlaceEnv::new(&train[*h].ctx, c.task_config())?;
        rendered.push(pickplace_demo_trajectory(&mut env, &demo.episode, &cfg)?);
    }
    let score = |p: &Policy<f32>| selection_score(c, train, p, select);
    let selecting = c.select_every > 0 && !select.is_empty();
    let stage = Stage::Training {
        source,
        fraction: None,
        seed,
    };
    train_rendered(c, rendered, stage, observer, selecting.then_some(&score))
}
