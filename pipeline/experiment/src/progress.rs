//! What a running experiment tells its caller: stages begin, advance and
//! end; training reports every epoch; notes make the run's log.

use core::fmt;

use crate::method::Source;

/// Which split a home belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Split {
    /// Homes the demonstrations are made in.
    Train,
    /// Unseen homes of the final evaluation.
    Val,
    /// Further unseen homes for checkpoint selection.
    Select,
}

impl Split {
    /// The split's name in Habitat's layout.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Select => "select",
        }
    }
}

/// A stage of the experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// Generating the homes of a split (one unit per home).
    Homes(Split),
    /// The explorer's demonstrations (one unit per training home).
    Demonstrations,
    /// Behaviour cloning on one source (one unit per epoch); `fraction`
    /// is the share of the data in a dataset-size sweep, `None` for all.
    Training {
        /// The demonstrations imitated.
        source: Source,
        /// The sweep's fraction, or `None` for the whole set.
        fraction: Option<f64>,
        /// A further training seed, or `None` for the first.
        seed: Option<u64>,
    },
    /// Behaviour cloning of the blind imitator, a difficulty baseline (one
    /// unit per epoch).
    BlindTraining,
    /// The four methods on the unseen homes (one unit per episode).
    Evaluation,
    /// Both imitators of one training seed on the unseen homes (one unit
    /// per home): a further seed, or the secondary mode.
    ImitatorEvaluation {
        /// The training seed.
        seed: u64,
        /// Whether the imitators sample their actions (else greedy).
        sampled: bool,
    },
    /// A sweep point's two imitators on the unseen homes (one unit per home).
    SweepEvaluation {
        /// The sweep's fraction.
        fraction: f64,
    },
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let share = |f: &mut fmt::Formatter<'_>, fraction: Option<f64>| match fraction {
            Some(x) => write!(f, " ({:.0}% of the data)", 100.0 * x),
            None => Ok(()),
        };
        match self {
            Stage::Homes(s) => write!(f, "{} homes", s.name()),
            Stage::Demonstrations => f.write_str("homes demonstrated"),
            Stage::Training {
                source,
                fraction,
                seed,
            } => {
                write!(f, "training {}", source.short())?;
                if let Some(s) = seed {
                    write!(f, " (seed {s})")?;
                }
                share(f, *fraction)
            }
            Stage::ImitatorEvaluation { seed, sampled } => write!(
                f,
                "evaluating seed {seed} ({})",
                if *sampled { "sampled" } else { "greedy" }
            ),
            Stage::BlindTraining => f.write_str("training the blind imitator"),
            Stage::Evaluation => f.write_str("evaluating (4 methods)"),
            Stage::SweepEvaluation { fraction } => {
                f.write_str("evaluating the sweep")?;
                share(f, Some(*fraction))
            }
        }
    }
}

/// Something that happened in a running experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event<'a> {
    /// A stage begins, with `total` units of work.
    Begin {
        /// The stage.
        stage: Stage,
        /// Its units of work.
        total: u64,
    },
    /// One more unit of a stage is done.
    Advance {
        /// The stage.
        stage: Stage,
    },
    /// A training epoch ended.
    Epoch {
        /// The training stage.
        stage: Stage,
        /// Epochs done (1-based).
        epoch: usize,
        /// Mean loss over the epoch.
        loss: f64,
        /// Accuracy over the epoch's real steps.
        accuracy: f64,
    },
    /// A stage is over.
    End {
        /// The stage.
        stage: Stage,
    },
    /// A line for the run's log.
    Note(&'a str),
}

/// Receives an experiment's events. Stages run on several threads at
/// once, so an observer is `Sync`; any `Fn(Event) + Sync` closure is one.
///
/// ```
/// use std::sync::Mutex;
/// use homeseek_experiment::{Event, Observer};
///
/// let notes = Mutex::new(Vec::new());
/// let observer = |e: Event<'_>| {
///     if let Event::Note(line) = e {
///         notes.lock().unwrap().push(line.to_string());
///     }
/// };
/// observer.observe(Event::Note("generating homes"));
/// assert_eq!(notes.lock().unwrap().len(), 1);
/// ```
pub trait Observer: Sync {
    /// Called for every event, from whichever thread produced it.
    fn observe(&self, event: Event<'_>);
}

impl<F: Fn(Event<'_>) + Sync> Observer for F {
    fn observe(&self, event: Event<'_>) {
        self(event)
    }
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Observer for Silent {
    fn observe(&self, _: Event<'_>) {}
}
