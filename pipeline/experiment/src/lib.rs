//! The Habitat-Web experiment as a library.
//!
//! [`run`] takes an [`ExperimentConfig`] and returns [`RunResults`]:
//! procedural training, validation and selection homes; ObjectNav
//! episodes; explorer and shortest-path demonstrations matched in total
//! steps; one CNN+GRU policy imitating each by behaviour cloning with
//! inflection weighting, its checkpoint chosen on further unseen homes;
//! both imitators and both demonstrators evaluated on the unseen homes
//! with Habitat's measures and the paper's behaviour metrics; a
//! dataset-size sweep. Progress reaches an [`Observer`]; nothing is
//! written to disk, printed or drawn: the results hold every artefact
//! (scenes, datasets, checkpoints, [`RunMetrics`]) for the caller to keep.
//!
//! The pieces are public for other front ends: [`observation_input`] and
//! [`demo_trajectory`] turn observations into policy inputs,
//! [`BehaviourCloning`] trains, [`evaluate_episode`] rolls a policy out,
//! [`Aggregate`] is Habitat's aggregation, and the artefact types
//! ([`RunMetrics`], [`TrainMetrics`], [`EvalMetrics`]) are what the
//! `homeseek` binary writes and reads, under one schema version
//! ([`ARTEFACT_SCHEMA`]).
//!
//! ```no_run
//! use homeseek_experiment::{Event, ExperimentConfig, Method, Preset, run};
//!
//! let mut config = ExperimentConfig::preset(Preset::Quick);
//! config.epochs = 3;
//! let results = run(&config, &|e: Event<'_>| {
//!     if let Event::Epoch { stage, epoch, loss, .. } = e {
//!         eprintln!("{stage}: epoch {epoch}, loss {loss:.3}");
//!     }
//! })?;
//! for (method, a) in results.table().iter() {
//!     println!("{}: {:.1}% success, SPL {:.3}", method.label(), 100.0 * a.success, a.spl);
//! }
//! # Ok::<(), homeseek_experiment::ExperimentError>(())
//! ```

mod adapter;
mod aggregate;
mod artefacts;
mod config;
mod demos;
mod error;
mod evaluate;
mod homes;
mod imitation;
mod method;
mod parallel;
mod pickplace;
mod progress;
mod report;
mod rollout;
mod run;
mod statistics;
mod train;

pub use adapter::{demo_trajectory, observation_input};
pub use aggregate::Aggregate;
pub use artefacts::{
    ARTEFACT_SCHEMA, BaselineRecord, Baselines, DemoSummary, EpisodeRecord, EpochRecord,
    EvalEpisode, EvalMetrics, PerSource, RunMetrics, SecondaryResult, SeedResult, SelectionCurve,
    SelectionPoint, SubsetSize, SweepPoint, TrainMetrics, TrajectoryRecord,
};
pub use config::{
    EpisodeFilter, ExperimentConfig, ExplorerKind, Furniture, Preset, TEXTURED_SHARE, Task,
};
pub use error::{ExperimentError, Result};
pub use homes::{Furnishings, furniture_library};
pub use imitation::BehaviourCloning;
pub use method::{Method, PerMethod, Source};
pub use pickplace::{
    PickPlaceAggregate, PickPlaceComparison, PickPlaceDemoSummary, PickPlaceEpisodeRecord,
    PickPlaceEpisodes, PickPlaceEvalEpisode, PickPlaceEvalMetrics, PickPlaceResults,
    PickPlaceRollout, PickPlaceRunMetrics, PickPlaceSecondary, PickPlaceSeedRow, PickPlaceSplit,
    PickPlaceSplitResult, evaluate_pickplace_episode, evaluate_pickplace_policy,
    pickplace_demo_trajectory, pickplace_observation_input, pickplace_report, pickplace_table_text,
    run_pickplace,
};
pub use progress::{Event, Observer, Silent, Split, Stage};
pub use report::{
    action_row, baselines_text, baselines_verdict, demonstrations_table, difficulty_section,
    explorer_beside_humans, finding_text, run_report, selection_rows, statistics_section,
    table_text, table_text_for,
};
pub use rollout::{
    ACTION_NAMES, Rollout, RolloutRecord, evaluate_episode, evaluate_policy, sampling_stream,
};
pub use run::{
    HumanDemonstrations, RoomOutline, RunResults, SceneEpisodes, StoreyView, TrajectoryMap, run,
    run_with_humans, storey_of,
};
pub use statistics::{
    BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, MIN_HOMES, PairedComparison, SeedOutcomes, SeedTest,
    Verdict, mcnemar_exact, wilson_interval,
};
