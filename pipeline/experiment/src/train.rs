//! Training the two imitators, each with checkpoint selection on further
//! unseen homes when the config asks.

use homeseek_learn::{Checkpoint, Policy};
use homeseek_tasks::{ObjectNavDataset, ObjectNavEnv};

use crate::adapter::demo_trajectory;
use crate::aggregate::Aggregate;
use crate::artefacts::{SelectionCurve, SelectionPoint};
use crate::config::ExperimentConfig;
use crate::demos::HomeDemo;
use crate::error::{ExperimentError, Result};
use crate::homes::Home;
use crate::imitation::BehaviourCloning;
use crate::method::Source;
use crate::progress::{Event, Observer, Stage};
use crate::rollout::evaluate_policy;

/// A policy as trained: the chosen checkpoint and its selection curve.
pub(crate) struct Trained {
    pub(crate) policy: Policy<f32>,
    pub(crate) checkpoint: Checkpoint,
    pub(crate) line: String,
    pub(crate) selection: SelectionCurve,
}

/// The selection homes and their episodes.
pub(crate) type SelectionSet = [(Home, ObjectNavDataset)];

/// Mean success and SPL of `policy` on the selection episodes.
fn selection_score(
    c: &ExperimentConfig,
    policy: &Policy<f32>,
    select: &SelectionSet,
) -> Result<(f64, f64)> {
    let mut ms = Vec::new();
    for (home, d) in select {
        let mut env = ObjectNavEnv::new(&home.ctx, c.lean_task_config())?;
        for r in evaluate_policy(&mut env, policy, &d.episodes, c.sample_actions)? {
            ms.push(r.metrics);
        }
    }
    let a = Aggregate::of(&ms);
    Ok((a.success, a.spl))
}

/// Renders a demonstration set's observations and trains one policy on it,
/// choosing the checkpoint on the selection subset when the config asks.
pub(crate) fn train_one(
    c: &ExperimentConfig,
    homes: &[Home],
    demos: &[HomeDemo],
    select: &SelectionSet,
    stage: Stage,
    observer: &dyn Observer,
) -> Result<Trained> {
    let policy_cfg = c.policy_config();
    let mut rendered = Vec::new();
    for (h, demo) in demos {
        let mut env = ObjectNavEnv::new(&homes[*h].ctx, c.lean_task_config())?;
        rendered.push(demo_trajectory(&mut env, &demo.episode, &policy_cfg)?);
    }
    let score = |p: &Policy<f32>| selection_score(c, p, select).map(|(a, b)| (a, b, 0.0));
    let selecting = c.select_every > 0 && !select.is_empty();
    train_rendered(c, rendered, stage, observer, selecting.then_some(&score))
}

/// A selection score, compared lexicographically (higher is better).
pub(crate) type Score = (f64, f64, f64);

/// What scores a policy on the selection episodes.
pub(crate) type Scorer<'a> = &'a dyn Fn(&Policy<f32>) -> Result<Score>;

/// The best selection score so far, its epoch, policy and checkpoint.
type Best = (Score, usize, Policy<f32>, Checkpoint);

/// Trains one policy on rendered demonstrations (trajectories with their
/// labels as task action ids) for the config's epochs; with `score`, every
/// `select_every` epochs and at the last it scores the policy and keeps the
/// best checkpoint (ties go to the later epoch), else the last.
pub(crate) fn train_rendered(
    c: &ExperimentConfig,
    rendered: Vec<(homeseek_learn::Trajectory, Vec<u32>)>,
    stage: Stage,
    observer: &dyn Observer,
    score: Option<Scorer<'_>>,
) -> Result<Trained> {
    let policy_cfg = c.policy_config();
    let mut bc = BehaviourCloning::new(rendered, &policy_cfg, &c.trainer)?;
    bc.plan(c.epochs);
    observer.observe(Event::Begin {
        stage,
        total: c.epochs as u64,
    });
    let mut last = None;
    let mut curve = Vec::new();
    let mut best: Option<Best> = None;
    for epoch in 1..=c.epochs {
        let stats = bc.epoch()?;
        observer.observe(Event::Epoch {
            stage,
            epoch,
            loss: stats.loss,
            accuracy: stats.accuracy,
        });
        observer.observe(Event::Advance { stage });
        last = Some(stats);
        if let Some(score) = score
            && (epoch % c.select_every.max(1) == 0 || epoch == c.epochs)
        {
            let s = score(bc.policy())?;
            curve.push(SelectionPoint {
                epoch,
                success: s.0,
                spl: s.1,
            });
            // Ties go to the later epoch (more training, same score).
            if best.as_ref().is_none_or(|b| s >= b.0) {
                best = Some((s, epoch, bc.policy().clone(), bc.checkpoint()?));
            }
        }
    }
    observer.observe(Event::End { stage });
    let s = last.ok_or_else(|| ExperimentError::Mismatch("the config asks for 0 epochs".into()))?;
    let line_head = format!(
        "{} trajectories, inflection coefficient {:.2}, final loss {:.3}, accuracy {:.3}",
        bc.trajectories(),
        bc.coefficient(),
        s.loss,
        s.accuracy
    );
    let (policy, checkpoint, chosen_epoch) = match best {
        Some((_, e, p, ck)) => (p, ck, e),
        None => {
            let ck = bc.checkpoint()?;
            (bc.into_policy(), ck, c.epochs)
        }
    };
    Ok(Trained {
        policy,
        checkpoint,
        line: format!("{line_head}, checkpoint of epoch {chosen_epoch}"),
        selection: SelectionCurve {
            curve,
            chosen_epoch,
        },
    })
}

/// Trains an imitator of each source at once, a thread (one core) each;
/// each run is deterministic on its own. `fraction` names a sweep point,
/// `seed` a further training seed (the config's trainer seed is the one
/// trained with).
pub(crate) fn train_pair(
    c: &ExperimentConfig,
    homes: &[Home],
    [sp, ex]: [&[HomeDemo]; 2],
    select: &SelectionSet,
    (fraction, seed): (Option<f64>, Option<u64>),
    observer: &dyn Observer,
) -> Result<[Trained; 2]> {
    train_both(|source| {
        let demos = match source {
            Source::ShortestPath => sp,
            Source::Explorer => ex,
        };
        train_one(
            c,
            homes,
            demos,
            select,
            Stage::Training {
                source,
                fraction,
                seed,
            },
            observer,
        )
    })
}

/// Runs `train` for both sources at once, a thread each: the shortest
/// paths' imitator first; an error names the source.
pub(crate) fn train_both(train: impl Fn(Source) -> Result<Trained> + Sync) -> Result<[Trained; 2]> {
    let (a, b) = std::thread::scope(|scope| {
        let a = scope.spawn(|| train(Source::ShortestPath));
        let b = scope.spawn(|| train(Source::Explorer));
        (a.join(), b.join())
    });
    let wrap = |r: std::thread::Result<Result<Trained>>, source: Source| match r {
        Ok(r) => r.map_err(|e| ExperimentError::Training {
            demonstrations: source.key(),
            source: Box::new(e),
        }),
        Err(panic) => std::panic::resume_unwind(panic),
    };
    Ok([wrap(a, Source::ShortestPath)?, wrap(b, Source::Explorer)?])
}
