//! The experiment from config to results: homes, demonstrations, two
//! imitators, checkpoint selection, evaluation and the sweep.

use std::collections::BTreeSet;
use std::sync::Mutex;
use std::time::Instant;

use homeseek_geometry::Scene;
use homeseek_learn::Checkpoint;
use homeseek_tasks::{ObjectNavDataset, RandomWalker, SceneContext, TopDownMap};

use crate::aggregate::Aggregate;
use crate::artefacts::{
    ARTEFACT_SCHEMA, Baselines, DemoSummary, PerSource, RunMetrics, SecondaryResult, SeedResult,
    SubsetSize, SweepPoint, TrajectoryRecord,
};
use crate::config::ExperimentConfig;
use crate::demos::{HomeDemo, Searcher, demonstrate, demonstrate_humans, steps_of, sweep_subsets};
use crate::error::Result;
use crate::evaluate::{BaselinePlayers, eval_homes, eval_policies};
use crate::homes::{Home, HomeMaker, episodes};
use crate::method::{Method, PerMethod};
use crate::progress::{Event, Observer, Split, Stage};
use crate::rollout::Rollout;
use crate::statistics::{BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, PairedComparison, SeedOutcomes};
use crate::train::{train_one, train_pair};

/// Everything a run produced, in memory: the caller decides what to keep
/// and where (the `homeseek` binary writes a run folder of it).
pub struct RunResults {
    /// The config run.
    pub config: ExperimentConfig,
    /// The table and everything behind it (`metrics.json`).
    pub metrics: RunMetrics,
    /// Every home generated, by split.
    pub homes: Vec<(Split, Scene)>,
    /// Every split's episodes, one dataset per home, by split (Habitat's
    /// content files; [`RunResults::split_header`] is the header).
    pub datasets: Vec<SceneEpisodes>,
    /// The chosen checkpoint of each imitator (of the first training seed).
    pub checkpoints: PerSource<Checkpoint>,
    /// The blind imitator's chosen checkpoint (a difficulty baseline).
    pub blind_checkpoint: Checkpoint,
    /// The chosen checkpoints of every further training seed, by seed.
    pub seed_checkpoints: Vec<(u64, PerSource<Checkpoint>)>,
    /// One episode per unseen home with every method's path, to draw.
    pub maps: Vec<TrajectoryMap>,
    /// The run's log, a line per note.
    pub log: Vec<String>,
}

impl RunResults {
    /// The comparison table.
    pub fn table(&self) -> &PerMethod<Aggregate> {
        &self.metrics.table
    }

    /// The header of every split: ObjectNav's category maps.
    pub fn split_header(&self) -> ObjectNavDataset {
        ObjectNavDataset::with_categories(&self.config.task_config().categories)
    }

    /// The splits the run made, in order.
    pub fn splits(&self) -> Vec<Split> {
        let mut s = vec![Split::Train, Split::Val];
        if self.config.selects() {
            s.push(Split::Select);
        }
        s
    }
}

/// One home's episodes in a split.
pub struct SceneEpisodes {
    /// The split.
    pub split: Split,
    /// The scene's name (the content file's stem).
    pub scene: String,
    /// Its episodes.
    pub dataset: ObjectNavDataset,
}

/// An unseen episode's top-down map and each method's path on it.
pub struct TrajectoryMap {
    /// The figure's path in the run folder (as `metrics.json` names it).
    pub figure: String,
    /// The scene's name.
    pub scene: String,
    /// The episode's id.
    pub episode: String,
    /// The storeys to draw: the start's first, then every other storey a
    /// goal or a path reaches (one in a home of one storey).
    pub storeys: Vec<StoreyView>,
    /// The start.
    pub start: [f32; 3],
    /// The goal objects' positions.
    pub goals: Vec<[f32; 3]>,
    /// Each method's feet positions.
    pub paths: PerMethod<Vec<[f32; 3]>>,
}

impl TrajectoryMap {
    /// Episode `episode` of `ctx`'s scene from `start`, its goals and each
    /// method's path, with a [`StoreyView`] of every storey they reach and
    /// the figure's path (`figures/topdown_<scene>_<episode>.png`).
    pub fn new(
        ctx: &SceneContext,
        episode: &str,
        start: [f32; 3],
        goals: Vec<[f32; 3]>,
        paths: PerMethod<Vec<[f32; 3]>>,
    ) -> Result<TrajectoryMap> {
        let heights = goals
            .iter()
            .chain(paths.iter().flat_map(|(_, p)| p.iter()))
            .map(|p| p[1]);
        let storeys = StoreyView::of_episode(ctx, start[1], heights)?;
        let figure = format!(
            "figures/topdown_{}_{}.png",
            ctx.scene.name,
            episode.replace(|ch: char| !ch.is_ascii_alphanumeric(), "_")
        );
        Ok(TrajectoryMap {
            figure,
            scene: ctx.scene.name.clone(),
            episode: episode.to_string(),
            storeys,
            start,
            goals,
            paths,
        })
    }
}

/// One storey of an episode's top-down map.
pub struct StoreyView {
    /// The storey's index (0 for the ground floor).
    pub level: usize,
    /// The navigable map at its floor (5 cm cells).
    pub map: TopDownMap,
    /// Its rooms, to outline and name.
    pub rooms: Vec<RoomOutline>,
}

impl StoreyView {
    /// The storeys an episode's figure shows: the one the start is on,
    /// then, from the ground up, every other storey that one of `heights`
    /// (the goals' and the paths' points) is on.
    ///
    /// ```
    /// use homeseek_experiment::StoreyView;
    /// use homeseek_geometry::procgen::{HomeParams, generate_home};
    /// use homeseek_tasks::{SceneContext, TaskConfig};
    /// let home = generate_home(&HomeParams { rooms: 4, storeys: 2, ..HomeParams::default() }, 8)?;
    /// let ctx = SceneContext::new(home, &TaskConfig::objectnav())?;
    /// let up = ctx.scene.levels[1].floor_y;
    /// // Starting upstairs, with a path that goes down.
    /// let views = StoreyView::of_episode(&ctx, up, [up, 1.0, 0.0].into_iter())?;
    /// assert_eq!(views.iter().map(|v| v.level).collect::<Vec<_>>(), [1, 0]);
    /// assert!(views[0].rooms.len() >= 4);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn of_episode(
        ctx: &SceneContext,
        start_y: f32,
        heights: impl Iterator<Item = f32>,
    ) -> Result<Vec<StoreyView>> {
        let mut floors: Vec<f32> = ctx.scene.levels.iter().map(|l| l.floor_y).collect();
        if floors.is_empty() {
            floors.push(start_y);
        }
        let start = storey_of(&floors, start_y);
        let mut levels = BTreeSet::new();
        levels.extend(heights.map(|y| storey_of(&floors, y)));
        levels.remove(&start);
        let mut views = Vec::new();
        for level in std::iter::once(start).chain(levels) {
            // The start's own height on its storey, as Habitat's map takes it.
            let y = if level == start {
                start_y
            } else {
                floors[level]
            };
            views.push(StoreyView {
                level,
                map: TopDownMap::new(&ctx.nav, y, 0.05)?,
                rooms: RoomOutline::at_height(&ctx.scene, y),
            });
        }
        Ok(views)
    }
}

/// Which storey of `floors` (ascending floor heights) a point at height `y`
/// is on: the highest whose floor is at most half a metre above it (the
/// top-down map's rule, so the upper part of a flight is upstairs).
///
/// ```
/// use homeseek_experiment::storey_of;
/// assert_eq!(storey_of(&[0.0, 3.0], 0.0), 0);
/// assert_eq!(storey_of(&[0.0, 3.0], 2.6), 1);
/// assert_eq!(storey_of(&[0.0, 3.0], -1.0), 0);
/// ```
pub fn storey_of(floors: &[f32], y: f32) -> usize {
    floors.iter().rposition(|&f| f - 0.5 <= y).unwrap_or(0)
}

/// A room's floor-plan box on a top-down map.
#[derive(Clone, Debug, PartialEq)]
pub struct RoomOutline {
    /// Its kind, as a name ("bedroom").
    pub name: String,
    /// The box's `[x, z]` minimum.
    pub min: [f32; 2],
    /// The box's `[x, z]` maximum.
    pub max: [f32; 2],
}

impl RoomOutline {
    /// The rooms of `scene` whose box spans height `y` (the start's floor).
    pub fn at_height(scene: &Scene, y: f32) -> Vec<RoomOutline> {
        scene
            .rooms
            .iter()
            .filter(|r| r.aabb.min.y - 0.5 <= y && y <= r.aabb.max.y)
            .map(|r| RoomOutline {
                name: r.category.name().replace('_', " "),
                min: [r.aabb.min.x, r.aabb.min.z],
                max: [r.aabb.max.x, r.aabb.max.z],
            })
            .collect()
    }
}

/// Runs the experiment, telling `observer` of its progress. Nothing is
/// written anywhere: the results hold every artefact.
///
/// ```no_run
/// use homeseek_experiment::{ExperimentConfig, Method, Preset, Silent, run};
///
/// let results = run(&ExperimentConfig::preset(Preset::Quick), &Silent)?;
/// let il = &results.table()[Method::IlExplorer];
/// println!("IL on the explorer: {:.1}% success", 100.0 * il.success);
/// # Ok::<(), homeseek_experiment::ExperimentError>(())
/// ```
pub fn run(c: &ExperimentConfig, observer: &dyn Observer) -> Result<RunResults> {
    run_inner(c, None, observer)
}

/// People's demonstrations, to imitate in place of the explorer's: the
/// homes they were collected in, each with its demonstrations (ObjectNav
/// episodes whose `reference_replay` a person made), as `homeseek collect
/// export` writes them.
#[derive(Clone, Debug)]
pub struct HumanDemonstrations {
    /// `(home, its demonstrations)`.
    pub homes: Vec<(Scene, Vec<homeseek_tasks::ObjectNavEpisode>)>,
}

/// The experiment with people's demonstrations in place of the explorer's:
/// the imitator of the explorer's source learns from `human`, in the homes
/// they were collected in (the config's training homes are not generated),
/// against shortest paths in those homes matched in steps; the evaluation
/// on the config's unseen homes is unchanged, and the explorer still plays
/// there as a reference.
///
/// ```
/// use homeseek_experiment::{ExperimentConfig, HumanDemonstrations, Preset, Silent, run_with_humans};
/// use homeseek_geometry::procgen::{HomeParams, generate_home};
/// use homeseek_tasks::{ObjectNavEnv, ObjectNavGenParams, SceneContext, TaskConfig};
///
/// let scene = generate_home(&HomeParams { rooms: 4, ..HomeParams::default() }, 11)?;
/// let mut blind = TaskConfig::objectnav();
/// blind.sensor.rgb = false;
/// blind.sensor.depth = false;
/// let ctx = SceneContext::new(scene.clone(), &blind)?;
/// let mut rng = rand_pcg::Pcg64Mcg::new(1);
/// let id = format!("homeseek/{}.glb", scene.name);
/// let mut d = homeseek_tasks::objectnav_dataset(&ctx.scene, &ctx.nav, &id, 2, &ObjectNavGenParams::default(), &mut rng)?;
/// d.resolve_goals()?;
/// // Shortest paths stand in for people here; a `homeseek collect export`
/// // holds the real ones.
/// let mut env = ObjectNavEnv::new(&ctx, blind)?;
/// let mut recorded = Vec::new();
/// for e in &d.episodes {
///     recorded.push(homeseek_tasks::shortest_path_demo(&mut env, e)?.episode);
/// }
/// let human = HumanDemonstrations { homes: vec![(scene, recorded)] };
/// let results = run_with_humans(&ExperimentConfig::preset(Preset::Tiny), &human, &Silent)?;
/// assert_eq!(results.metrics.human_demonstrations, Some(2));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run_with_humans(
    c: &ExperimentConfig,
    human: &HumanDemonstrations,
    observer: &dyn Observer,
) -> Result<RunResults> {
    run_inner(c, Some(human), observer)
}

fn run_inner(
    c: &ExperimentConfig,
    human: Option<&HumanDemonstrations>,
    observer: &dyn Observer,
) -> Result<RunResults> {
    c.validate(&c.name)?;
    if c.task != crate::config::Task::ObjectNav {
        return Err(crate::error::ExperimentError::Config {
            what: c.name.clone(),
            problem: "a Pick-and-Place config runs through run_pickplace".into(),
        });
    }
    let t0 = Instant::now();
    let log = Mutex::new(Vec::new());
    let note = |s: String| {
        observer.observe(Event::Note(&s));
        log.lock().unwrap_or_else(|p| p.into_inner()).push(s);
    };
    let maker = HomeMaker::new(c)?;
    let train = match human {
        None => {
            note(format!(
                "generating {} training and {} unseen validation homes",
                c.train_homes, c.val_homes
            ));
            maker.make(Split::Train, c.train_seed, c.train_homes, observer)?
        }
        Some(hd) => {
            note(format!(
                "{} human demonstrations in {} homes; generating {} unseen validation homes",
                hd.homes.iter().map(|h| h.1.len()).sum::<usize>(),
                hd.homes.len(),
                c.val_homes
            ));
            let mut homes = Vec::new();
            for (scene, _) in &hd.homes {
                let id = format!("homeseek/{}.glb", scene.name);
                let ctx = homeseek_tasks::SceneContext::new(scene.clone(), &c.task_config())?;
                homes.push(Home { ctx, id });
            }
            homes
        }
    };
    let val = maker.make(Split::Val, c.val_seed, c.val_homes, observer)?;
    let mut datasets = Vec::new();
    // The checkpoint-selection subset: further unseen homes.
    let mut select: Vec<(Home, ObjectNavDataset)> = Vec::new();
    if c.selects() {
        let homes = maker.make(Split::Select, c.select_seed, c.select_homes, observer)?;
        for (h, home) in homes.into_iter().enumerate() {
            let d = episodes(
                c,
                &home,
                c.select_episodes_per_home,
                c.select_seed + 2000 + h as u64,
            )?;
            select.push((home, d));
        }
        note(format!(
            "checkpoint selection every {} epochs on {} episodes of {} further unseen homes",
            c.select_every,
            select.iter().map(|s| s.1.episodes.len()).sum::<usize>(),
            select.len()
        ));
    }

    let explorer = Searcher::of(c.explorer);
    let demos = match human {
        None => demonstrate(c, &train, &explorer, observer)?,
        Some(hd) => {
            let recorded: Vec<_> = hd.homes.iter().map(|h| h.1.clone()).collect();
            demonstrate_humans(c, &train, &recorded, observer)?
        }
    };
    let (ex_steps, sp_steps) = (steps_of(&demos.explorer), steps_of(&demos.shortest_path));
    note(format!(
        "demonstrations: {} {} episodes / {ex_steps} steps, shortest path {} episodes / {sp_steps} steps",
        if human.is_some() { "human" } else { "explorer" },
        demos.explorer.len(),
        demos.shortest_path.len()
    ));

    let seeds = c.training_seeds();
    let c0 = c.with_seed(seeds[0]);
    let [sp, ex] = train_pair(
        &c0,
        &train,
        [&demos.shortest_path, &demos.explorer],
        &select,
        (None, None),
        observer,
    )?;
    note(format!("trained on shortest_path: {}", sp.line));
    note(format!("trained on explorer: {}", ex.line));

    // The blind imitator: a difficulty baseline.
    let blind = train_one(
        &c0.blind_imitator_config(),
        &train,
        &demos.explorer,
        &select,
        Stage::BlindTraining,
        observer,
    )
    .map_err(|e| crate::error::ExperimentError::Training {
        demonstrations: "explorer (blind)",
        source: Box::new(e),
    })?;
    note(format!(
        "trained the blind imitator on explorer: {}",
        blind.line
    ));
    let walker = RandomWalker::default();
    let players = BaselinePlayers {
        blind: &blind.policy,
        walker: &walker,
    };
    note(format!("evaluating on {} unseen homes", val.len()));
    let evals = eval_homes(
        &c0,
        &val,
        [&sp.policy, &ex.policy],
        &explorer,
        players,
        observer,
    )?;
    let mut rows: PerMethod<Vec<homeseek_tasks::EpisodeMetrics>> = PerMethod::default();
    let mut actions: PerMethod<[u64; 6]> = PerMethod::default();
    let mut trajectories = Vec::new();
    let mut maps = Vec::new();
    let mut baseline_rows: [Vec<homeseek_tasks::EpisodeMetrics>; 2] = Default::default();
    let mut records = Vec::new();
    for (home, r) in val.iter().zip(evals) {
        for m in Method::ALL {
            for (a, b) in actions[m].iter_mut().zip(r.actions[m]) {
                *a += b;
            }
            rows[m].extend(r.metrics[m].iter().cloned());
        }
        if let Some((e, rollouts)) = &r.first {
            let map = trajectory_map(home, e, rollouts)?;
            trajectories.push(TrajectoryRecord {
                scene: home.id.clone(),
                episode: e.episode_id.clone(),
                figure: map.figure.clone(),
                paths: map.paths.clone(),
            });
            maps.push(map);
        }
        for (all, these) in baseline_rows.iter_mut().zip(r.baselines) {
            all.extend(these);
        }
        records.extend(r.records);
        datasets.push(SceneEpisodes {
            split: Split::Val,
            scene: home.ctx.scene.name.clone(),
            dataset: r.dataset,
        });
    }
    // Further training seeds: both imitators again, on the same episodes.
    let mut seed_results = vec![seed_result(
        seeds[0],
        [&rows.il_shortest_path, &rows.il_explorer],
        [&sp, &ex],
    )];
    let mut further = Vec::new();
    for &s in &seeds[1..] {
        let cs = c.with_seed(s);
        let [sp_s, ex_s] = train_pair(
            &cs,
            &train,
            [&demos.shortest_path, &demos.explorer],
            &select,
            (None, Some(s)),
            observer,
        )?;
        note(format!("seed {s}: trained on shortest_path: {}", sp_s.line));
        note(format!("seed {s}: trained on explorer: {}", ex_s.line));
        let stage = Stage::ImitatorEvaluation {
            seed: s,
            sampled: cs.sample_actions,
        };
        let ms = eval_policies(&cs, &val, &[&sp_s.policy, &ex_s.policy], stage, observer)?;
        rows.il_shortest_path.extend(ms[0].iter().cloned());
        rows.il_explorer.extend(ms[1].iter().cloned());
        seed_results.push(seed_result(s, [&ms[0], &ms[1]], [&sp_s, &ex_s]));
        further.push((s, sp_s, ex_s));
    }
    // The imitators' rows average over the seeds (every seed plays the
    // same episodes, so pooling is averaging).
    let table = PerMethod::from_fn(|m| Aggregate::of(&rows[m]));
    let homes_of: Vec<&str> = records.iter().map(|r| r.scene.as_str()).collect();
    let comparison = compare(&homes_of, &seed_results)?;
    note(comparison.text());
    let secondary = if c.secondary_mode {
        let other = c.other_mode();
        let mut results = Vec::new();
        let mut pooled: PerSource<Vec<homeseek_tasks::EpisodeMetrics>> = PerSource::default();
        let firsts = [(seeds[0], &sp, &ex)];
        let all = firsts
            .into_iter()
            .chain(further.iter().map(|(s, a, b)| (*s, a, b)));
        for (s, sp_s, ex_s) in all {
            let cs = other.with_seed(s);
            let stage = Stage::ImitatorEvaluation {
                seed: s,
                sampled: cs.sample_actions,
            };
            let ms = eval_policies(&cs, &val, &[&sp_s.policy, &ex_s.policy], stage, observer)?;
            results.push(seed_result(s, [&ms[0], &ms[1]], [sp_s, ex_s]));
            pooled.shortest_path.extend(ms[0].iter().cloned());
            pooled.explorer.extend(ms[1].iter().cloned());
        }
        let comparison = compare(&homes_of, &results)?;
        note(format!(
            "{} (secondary): {}",
            if other.sample_actions {
                "sampled"
            } else {
                "greedy"
            },
            comparison.text()
        ));
        Some(SecondaryResult {
            sampled: other.sample_actions,
            aggregate: PerSource {
                shortest_path: Aggregate::of(&pooled.shortest_path),
                explorer: Aggregate::of(&pooled.explorer),
            },
            seeds: results,
            comparison,
        })
    } else {
        None
    };

    // The dataset-size sweep: smaller sets, both imitators each.
    let mut sweep = Vec::new();
    for &f in &c.sweep {
        let (ex_sub, sp_sub) = sweep_subsets(f, &demos.explorer, &demos.shortest_path);
        let [sp_t, ex_t] = train_pair(
            &c0,
            &train,
            [&sp_sub, &ex_sub],
            &select,
            (Some(f), None),
            observer,
        )?;
        let ms = eval_policies(
            &c0,
            &val,
            &[&sp_t.policy, &ex_t.policy],
            Stage::SweepEvaluation { fraction: f },
            observer,
        )?;
        let (a, b) = (Aggregate::of(&ms[0]), Aggregate::of(&ms[1]));
        note(format!(
            "sweep {f}: explorer {} demonstrations, IL success {:.1}% (shortest paths {} demonstrations: {:.1}%)",
            ex_sub.len(),
            100.0 * b.success,
            sp_sub.len(),
            100.0 * a.success
        ));
        let size = |d: &[HomeDemo], epoch| SubsetSize {
            episodes: d.len(),
            steps: steps_of(d),
            chosen_epoch: Some(epoch),
        };
        sweep.push(SweepPoint {
            fraction: f,
            explorer: size(&ex_sub, ex_t.selection.chosen_epoch),
            shortest_path: size(&sp_sub, sp_t.selection.chosen_epoch),
            il_shortest_path: a,
            il_explorer: b,
        });
    }
    if !sweep.is_empty() {
        let size = |d: &[HomeDemo]| SubsetSize {
            episodes: d.len(),
            steps: steps_of(d),
            chosen_epoch: None,
        };
        sweep.push(SweepPoint {
            fraction: 1.0,
            explorer: size(&demos.explorer),
            shortest_path: size(&demos.shortest_path),
            il_shortest_path: table.il_shortest_path.clone(),
            il_explorer: table.il_explorer.clone(),
        });
    }
    note(format!("finished in {:.0} s", t0.elapsed().as_secs_f64()));

    let metrics = RunMetrics {
        homeseek_schema: ARTEFACT_SCHEMA,
        human_demonstrations: human.map(|_| demos.explorer.len()),
        demonstrations: PerSource {
            shortest_path: demo_summary(&demos.shortest_path)?,
            explorer: demo_summary(&demos.explorer)?,
        },
        actions: PerMethod::from_fn(|m| fractions(&actions[m])),
        selection: PerSource {
            shortest_path: sp.selection,
            explorer: ex.selection,
        },
        table,
        sweep,
        trajectories,
        episodes: records,
        seeds: seed_results,
        comparison: Some(comparison),
        baselines: Some(Baselines {
            blind_imitator: Aggregate::of(&baseline_rows[0]),
            blind_chosen_epoch: blind.selection.chosen_epoch,
            random_walker: Aggregate::of(&baseline_rows[1]),
        }),
        secondary,
    };
    for (home, d) in train.iter().zip(demos.datasets) {
        datasets.push(SceneEpisodes {
            split: Split::Train,
            scene: home.ctx.scene.name.clone(),
            dataset: d,
        });
    }
    let mut homes: Vec<(Split, Scene)> = Vec::new();
    for (split, hs) in [(Split::Train, train), (Split::Val, val)] {
        homes.extend(hs.into_iter().map(|h| (split, h.ctx.scene)));
    }
    for (home, d) in select {
        datasets.push(SceneEpisodes {
            split: Split::Select,
            scene: home.ctx.scene.name.clone(),
            dataset: d,
        });
        homes.push((Split::Select, home.ctx.scene));
    }
    Ok(RunResults {
        config: c.clone(),
        metrics,
        homes,
        datasets,
        checkpoints: PerSource {
            shortest_path: sp.checkpoint,
            explorer: ex.checkpoint,
        },
        blind_checkpoint: blind.checkpoint,
        seed_checkpoints: further
            .into_iter()
            .map(|(s, a, b)| {
                (
                    s,
                    PerSource {
                        shortest_path: a.checkpoint,
                        explorer: b.checkpoint,
                    },
                )
            })
            .collect(),
        maps,
        log: log.into_inner().unwrap_or_else(|p| p.into_inner()),
    })
}

/// One seed's imitators: their measures (`[shortest paths', explorer's]`)
/// and chosen epochs.
fn seed_result(
    seed: u64,
    [sp, ex]: [&[homeseek_tasks::EpisodeMetrics]; 2],
    [sp_t, ex_t]: [&crate::train::Trained; 2],
) -> SeedResult {
    let success =
        |ms: &[homeseek_tasks::EpisodeMetrics]| ms.iter().map(|m| f64::from(m.success)).collect();
    SeedResult {
        seed,
        aggregate: PerSource {
            shortest_path: Aggregate::of(sp),
            explorer: Aggregate::of(ex),
        },
        chosen_epoch: PerSource {
            shortest_path: sp_t.selection.chosen_epoch,
            explorer: ex_t.selection.chosen_epoch,
        },
        success: PerSource {
            shortest_path: success(sp),
            explorer: success(ex),
        },
    }
}

/// The paired comparison of every seed's imitators on the episodes of
/// `homes_of` (episode `i` in home `homes_of[i]`).
fn compare(homes_of: &[&str], seeds: &[SeedResult]) -> Result<PairedComparison> {
    let outcomes: Vec<SeedOutcomes> = seeds
        .iter()
        .map(|r| {
            (
                r.seed,
                r.success.explorer.clone(),
                r.success.shortest_path.clone(),
            )
        })
        .collect();
    PairedComparison::of(
        homes_of,
        &outcomes,
        0.95,
        BOOTSTRAP_RESAMPLES,
        BOOTSTRAP_SEED,
    )
}

/// A demonstration set as the paper's dataset table shows it.
fn demo_summary(demos: &[HomeDemo]) -> Result<DemoSummary> {
    let mut n = [0u64; 6];
    let mut ms = Vec::new();
    for (_, d) in demos {
        for (a, k) in n.iter_mut().zip(Rollout::of_demo(d)?.action_counts()) {
            *a += k;
        }
        ms.push(d.metrics.clone());
    }
    Ok(DemoSummary {
        episodes: demos.len(),
        steps: steps_of(demos),
        aggregate: Aggregate::of(&ms),
        actions: fractions(&n),
    })
}

/// Counts as fractions of all actions.
fn fractions(n: &[u64; 6]) -> [f64; 6] {
    let total = n.iter().sum::<u64>().max(1) as f64;
    n.map(|c| c as f64 / total)
}

/// The top-down map of one episode with every method's path.
fn trajectory_map(
    home: &Home,
    episode: &homeseek_tasks::ObjectNavEpisode,
    rollouts: &PerMethod<Rollout>,
) -> Result<TrajectoryMap> {
    TrajectoryMap::new(
        &home.ctx,
        &episode.episode_id,
        episode.start_position,
        episode.goals.iter().map(|g| g.position).collect(),
        PerMethod::from_fn(|m| rollouts[m].path.clone()),
    )
}
