//! The training demonstrations: the explorer on a few episodes per home,
//! shortest paths on more until their total steps match.

use std::collections::BTreeMap;

use homeseek_tasks::{
    Demonstration, Explorer, ImitableExplorer, ObjectNavDataset, ObjectNavEnv, ObjectNavEpisode,
    TaskError, shortest_path_demo,
};

use crate::config::ExplorerKind;

/// The run's human-like demonstrator, as the config names it.
pub(crate) enum Searcher {
    /// Plans over the whole navmesh.
    Map(Explorer),
    /// Knows only what it has observed.
    Imitable(ImitableExplorer),
}

impl Searcher {
    /// The config's.
    pub(crate) fn of(kind: ExplorerKind) -> Searcher {
        match kind {
            ExplorerKind::Map => Searcher::Map(Explorer::default()),
            ExplorerKind::Imitable => Searcher::Imitable(ImitableExplorer::default()),
        }
    }

    /// One demonstration of `episode`.
    pub(crate) fn demonstrate(
        &self,
        env: &mut ObjectNavEnv<'_>,
        episode: &ObjectNavEpisode,
    ) -> core::result::Result<Demonstration, TaskError> {
        match self {
            Searcher::Map(x) => x.demonstrate(env, episode),
            Searcher::Imitable(x) => x.demonstrate(env, episode),
        }
    }
}

use crate::config::ExperimentConfig;
use crate::error::Result;
use crate::homes::{Home, episodes};
use crate::parallel::map_indices;
use crate::progress::{Event, Observer, Stage};

/// A demonstration and the index of the training home it was made in.
pub(crate) type HomeDemo = (usize, Demonstration);

/// Both demonstration sets and each home's episode dataset.
pub(crate) struct Demonstrations {
    pub(crate) explorer: Vec<HomeDemo>,
    pub(crate) shortest_path: Vec<HomeDemo>,
    pub(crate) datasets: Vec<ObjectNavDataset>,
}

/// Total actions of a set.
pub(crate) fn steps_of(demos: &[HomeDemo]) -> usize {
    demos.iter().map(|(_, d)| d.metrics.steps as usize).sum()
}

/// The explorer on `demos_per_home` episodes of each home; then shortest
/// paths on the other episodes, round-robin over the homes, until their
/// steps reach the explorer's.
pub(crate) fn demonstrate(
    c: &ExperimentConfig,
    train: &[Home],
    explorer: &Searcher,
    observer: &dyn Observer,
) -> Result<Demonstrations> {
    let stage = Stage::Demonstrations;
    observer.observe(Event::Begin {
        stage,
        total: train.len() as u64,
    });
    // Each home's episodes and demonstrations depend on the home alone:
    // made on every core, gathered in home order.
    let per_home = map_indices(train.len(), |h| {
        let home = &train[h];
        let d = episodes(c, home, c.demos_per_home * 5, c.train_seed + h as u64)?;
        let mut env = ObjectNavEnv::new(&home.ctx, c.blind_task_config())?;
        // The explorer plays the home's episodes in order until it has
        // its demonstrations (only successes count when the config says);
        // the rest are the shortest paths' pool.
        let (mut kept, mut used) = (Vec::new(), 0);
        for e in &d.episodes {
            if kept.len() == c.demos_per_home {
                break;
            }
            used += 1;
            let demo = explorer.demonstrate(&mut env, e)?;
            if c.successful_demos_only && demo.metrics.success < 1.0 {
                continue;
            }
            kept.push((h, demo));
        }
        observer.observe(Event::Advance { stage });
        Ok((kept, d.episodes[used..].to_vec(), d))
    })?;
    observer.observe(Event::End { stage });
    let mut ex_demos = Vec::new();
    let mut pool = Vec::new();
    let mut datasets = Vec::new();
    for (kept, rest, d) in per_home {
        ex_demos.extend(kept);
        pool.push(rest);
        datasets.push(d);
    }
    let ex_steps = steps_of(&ex_demos);
    let shortest_path = fill_shortest_paths(c, train, &pool, ex_steps)?;
    Ok(Demonstrations {
        explorer: ex_demos,
        shortest_path,
        datasets,
    })
}

/// Shortest paths on `pool`'s episodes, round-robin over the homes, until
/// their steps reach `target`.
fn fill_shortest_paths(
    c: &ExperimentConfig,
    train: &[Home],
    pool: &[Vec<homeseek_tasks::ObjectNavEpisode>],
    target: usize,
) -> Result<Vec<HomeDemo>> {
    fill_round_robin(pool, target, |h, e| {
        let mut env = ObjectNavEnv::new(&train[h].ctx, c.blind_task_config())?;
        let demo = shortest_path_demo(&mut env, e)?;
        Ok((demo.metrics.steps as usize, demo))
    })
}

/// Demonstrations of `pool`'s episodes (one list per home) taken round-robin
/// over the homes (each home's first, then each home's second, ...) until
/// their steps reach `target` or the pool runs out: `demo` makes one and
/// says its steps. Each comes with its home's index.
pub(crate) fn fill_round_robin<E, D>(
    pool: &[Vec<E>],
    target: usize,
    mut demo: impl FnMut(usize, &E) -> Result<(usize, D)>,
) -> Result<Vec<(usize, D)>> {
    let mut out = Vec::new();
    let mut steps = 0usize;
    for round in 0.. {
        let mut any = false;
        for (h, episodes) in pool.iter().enumerate() {
            let Some(e) = episodes.get(round) else {
                continue;
            };
            any = true;
            let (n, d) = demo(h, e)?;
            steps += n;
            out.push((h, d));
            if steps >= target {
                return Ok(out);
            }
        }
        if !any {
            break;
        }
    }
    Ok(out)
}

/// People's demonstrations (a `homeseek collect export`) in place of the
/// explorer's: each is stepped through the Env with its recorded actions
/// (its measures are the Env's, the replay stays the recording), then
/// shortest paths on freshly drawn episodes of the same homes are matched
/// to them in steps.
pub(crate) fn demonstrate_humans(
    c: &ExperimentConfig,
    train: &[Home],
    human: &[Vec<homeseek_tasks::ObjectNavEpisode>],
    observer: &dyn Observer,
) -> Result<Demonstrations> {
    use homeseek_tasks::{Env, TaskKind};
    let stage = Stage::Demonstrations;
    observer.observe(Event::Begin {
        stage,
        total: train.len() as u64,
    });
    let mut demos = Vec::new();
    let mut steps = 0usize;
    let mut pool = Vec::new();
    let mut datasets = Vec::new();
    for (h, (home, recorded)) in train.iter().zip(human).enumerate() {
        let mut env = ObjectNavEnv::new(&home.ctx, c.blind_task_config())?;
        for e in recorded {
            let replay = e.reference_replay.as_deref().unwrap_or_default();
            let bad = |problem: String| crate::error::ExperimentError::Config {
                what: format!("human demonstration {} in {}", e.episode_id, e.scene_id),
                problem,
            };
            if replay.len() < 2 {
                return Err(bad("its reference_replay has no actions".into()));
            }
            env.reset(e)?;
            let mut metrics = None;
            for s in &replay[1..] {
                let a = TaskKind::ObjectNav
                    .action_by_name(&s.action)
                    .map_err(|err| bad(err.to_string()))?;
                let r = env.step(a)?;
                if r.done {
                    metrics = Some(r.metrics);
                    break;
                }
            }
            let metrics = metrics.ok_or_else(|| bad("it never ends (no STOP)".into()))?;
            steps += metrics.steps as usize;
            demos.push((
                h,
                homeseek_tasks::Demonstration {
                    episode: e.clone(),
                    metrics,
                },
            ));
        }
        let d = episodes(c, home, c.demos_per_home * 5, c.train_seed + h as u64)?;
        pool.push(d.episodes.clone());
        datasets.push(d);
        observer.observe(Event::Advance { stage });
    }
    observer.observe(Event::End { stage });
    let shortest_path = fill_shortest_paths(c, train, &pool, steps)?;
    Ok(Demonstrations {
        explorer: demos,
        shortest_path,
        datasets,
    })
}

/// The first `fraction` of each home's explorer demonstrations, and
/// shortest paths (in their round-robin order) matched to them in steps.
pub(crate) fn sweep_subsets(
    fraction: f64,
    ex: &[HomeDemo],
    sp: &[HomeDemo],
) -> (Vec<HomeDemo>, Vec<HomeDemo>) {
    let mut per_home = BTreeMap::<usize, usize>::new();
    for (h, _) in ex {
        *per_home.entry(*h).or_default() += 1;
    }
    let mut taken = BTreeMap::<usize, usize>::new();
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
    let steps = steps_of(&ex_sub);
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
