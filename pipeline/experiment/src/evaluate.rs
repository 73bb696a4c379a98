//! Evaluation on the unseen homes: the imitators and the demonstrators on
//! the same episodes, a thread per home.

use homeseek_learn::Policy;
use homeseek_tasks::{
    Difficulty, EpisodeMetrics, Explorer, ObjectNavDataset, ObjectNavEnv, ObjectNavEpisode,
    RandomWalker, shortest_path_demo,
};

use crate::artefacts::{BaselineRecord, EpisodeRecord};
use crate::config::ExperimentConfig;
use crate::demos::Searcher;
use crate::error::Result;
use crate::homes::{Home, episodes, val_episode_seed};
use crate::method::{Method, PerMethod};
use crate::parallel::map_indices;
use crate::progress::{Event, Observer, Stage};
use crate::rollout::{Rollout, evaluate_episode, sampling_stream};

/// One unseen home's evaluation.
pub(crate) struct HomeEval {
    pub(crate) dataset: ObjectNavDataset,
    pub(crate) records: Vec<EpisodeRecord>,
    pub(crate) metrics: PerMethod<Vec<EpisodeMetrics>>,
    /// Action counts per method.
    pub(crate) actions: PerMethod<[u64; 6]>,
    /// The home's first episode as the four methods played it.
    pub(crate) first: Option<(ObjectNavEpisode, PerMethod<Rollout>)>,
    /// The baselines' measures: the blind imitator's and the walker's.
    pub(crate) baselines: [Vec<EpisodeMetrics>; 2],
}

/// The difficulty baselines a home is evaluated with.
#[derive(Clone, Copy)]
pub(crate) struct BaselinePlayers<'a> {
    pub(crate) blind: &'a Policy<f32>,
    pub(crate) walker: &'a RandomWalker,
}

/// One unseen home: its episodes, both imitators, both demonstrators and
/// the baselines on each.
fn eval_home(
    c: &ExperimentConfig,
    h: usize,
    home: &Home,
    [il_sp, il_ex]: [&Policy<f32>; 2],
    explorer: &Searcher,
    baselines: BaselinePlayers<'_>,
    observer: &dyn Observer,
) -> Result<HomeEval> {
    let d = episodes(c, home, c.val_episodes_per_home, val_episode_seed(c, h))?;
    let mut seeing = ObjectNavEnv::new(&home.ctx, c.task_config())?;
    let mut blind = ObjectNavEnv::new(&home.ctx, c.blind_task_config())?;
    let mut out = HomeEval {
        dataset: ObjectNavDataset::default(),
        records: Vec::new(),
        metrics: PerMethod::default(),
        actions: PerMethod::default(),
        first: None,
        baselines: [Vec::new(), Vec::new()],
    };
    let sample = c.sample_actions;
    for e in &d.episodes {
        let difficulty = Difficulty::measure(&mut blind, e, &Explorer::default())?;
        let (mut ra, mut rb) = (sampling_stream(), sampling_stream());
        let all = PerMethod {
            il_shortest_path: evaluate_episode(&mut seeing, il_sp, e, sample.then_some(&mut ra))?,
            il_explorer: evaluate_episode(&mut seeing, il_ex, e, sample.then_some(&mut rb))?,
            shortest_path_demonstrator: Rollout::of_demo(&shortest_path_demo(&mut blind, e)?)?,
            explorer_demonstrator: Rollout::of_demo(&explorer.demonstrate(&mut blind, e)?)?,
        };
        let mut rc = sampling_stream();
        let blind_play =
            evaluate_episode(&mut seeing, baselines.blind, e, sample.then_some(&mut rc))?;
        let walk = Rollout::of_demo(&baselines.walker.play(&mut seeing, e)?)?;
        out.baselines[0].push(blind_play.metrics.clone());
        out.baselines[1].push(walk.metrics.clone());
        out.records.push(EpisodeRecord {
            scene: home.id.clone(),
            episode: e.episode_id.clone(),
            category: e.object_category.clone(),
            difficulty: Some(difficulty),
            baselines: Some(BaselineRecord {
                blind_imitator: blind_play.record(),
                random_walker: walk.record(),
            }),
            methods: PerMethod::from_fn(|m| all[m].record()),
        });
        for m in Method::ALL {
            out.metrics[m].push(all[m].metrics.clone());
            for (n, k) in out.actions[m].iter_mut().zip(all[m].action_counts()) {
                *n += k;
            }
        }
        if out.first.is_none() {
            out.first = Some((e.clone(), all));
        }
        observer.observe(Event::Advance {
            stage: Stage::Evaluation,
        });
    }
    out.dataset = d;
    Ok(out)
}

/// Every unseen home, on every core, in home order.
pub(crate) fn eval_homes(
    c: &ExperimentConfig,
    val: &[Home],
    policies: [&Policy<f32>; 2],
    explorer: &Searcher,
    baselines: BaselinePlayers<'_>,
    observer: &dyn Observer,
) -> Result<Vec<HomeEval>> {
    let stage = Stage::Evaluation;
    observer.observe(Event::Begin {
        stage,
        total: (val.len() * c.val_episodes_per_home) as u64,
    });
    let results = map_indices(val.len(), |h| {
        eval_home(c, h, &val[h], policies, explorer, baselines, observer)
    });
    observer.observe(Event::End { stage });
    results
}

/// The unseen homes' episodes played by imitators only, on every core:
/// each policy's measures.
pub(crate) fn eval_policies(
    c: &ExperimentConfig,
    val: &[Home],
    policies: &[&Policy<f32>],
    stage: Stage,
    observer: &dyn Observer,
) -> Result<Vec<Vec<EpisodeMetrics>>> {
    observer.observe(Event::Begin {
        stage,
        total: val.len() as u64,
    });
    let per_home = map_indices(val.len(), |h| -> Result<Vec<Vec<EpisodeMetrics>>> {
        let home = &val[h];
        let d = episodes(c, home, c.val_episodes_per_home, val_episode_seed(c, h))?;
        let mut env = ObjectNavEnv::new(&home.ctx, c.task_config())?;
        let mut out = vec![Vec::new(); policies.len()];
        for e in &d.episodes {
            for (p, row) in policies.iter().zip(&mut out) {
                let mut rng = sampling_stream();
                let sample = c.sample_actions.then_some(&mut rng);
                row.push(evaluate_episode(&mut env, p, e, sample)?.metrics);
            }
        }
        observer.observe(Event::Advance { stage });
        Ok(out)
    });
    observer.observe(Event::End { stage });
    let mut out = vec![Vec::new(); policies.len()];
    for r in per_home? {
        for (row, ms) in out.iter_mut().zip(r) {
            row.extend(ms);
        }
    }
    Ok(out)
}
