//! The files a run writes, as types: one definition used by the writer
//! and every reader, and one schema version for all of them.
//!
//! A renamed or missing key is an error naming the file, never a NaN in a
//! report; a file written by a newer homeseek is refused.

use std::path::PathBuf;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::aggregate::Aggregate;
use crate::error::{ExperimentError, Result};
use crate::method::{Method, PerMethod, Source};
use crate::rollout::RolloutRecord;
use crate::statistics::PairedComparison;

/// The version of every artefact this build writes (`homeseek_schema`).
/// Readers accept it and every older one; files from before the key
/// existed are version 1.
pub const ARTEFACT_SCHEMA: u32 = 1;

fn first_version() -> u32 {
    1
}

/// Parses an artefact: refuses a newer `homeseek_schema`, then reads the
/// whole type; errors name `what`.
pub(crate) fn parse<T: DeserializeOwned>(text: &str, what: &str) -> Result<T> {
    #[derive(Deserialize)]
    struct Probe {
        #[serde(default = "first_version")]
        homeseek_schema: u32,
    }
    let artefact = |error| ExperimentError::Artefact {
        what: what.to_string(),
        error,
    };
    let probe: Probe = serde_json::from_str(text).map_err(artefact)?;
    if probe.homeseek_schema > ARTEFACT_SCHEMA {
        return Err(ExperimentError::NewerSchema {
            what: what.to_string(),
            found: probe.homeseek_schema,
            supported: ARTEFACT_SCHEMA,
        });
    }
    serde_json::from_str(text).map_err(artefact)
}

fn render<T: Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).expect("artefacts are plain data")
}

/// One value per demonstration [`Source`], under the sources' keys.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PerSource<T> {
    /// Shortest-path demonstrations.
    pub shortest_path: T,
    /// Explorer demonstrations.
    pub explorer: T,
}

impl<T> core::ops::Index<Source> for PerSource<T> {
    type Output = T;
    fn index(&self, s: Source) -> &T {
        match s {
            Source::ShortestPath => &self.shortest_path,
            Source::Explorer => &self.explorer,
        }
    }
}

/// A run's `metrics.json`: the comparison table and everything behind it.
///
/// ```
/// use homeseek_experiment::{ARTEFACT_SCHEMA, RunMetrics};
///
/// let newer = format!("{{\"homeseek_schema\": {}}}", ARTEFACT_SCHEMA + 1);
/// let e = RunMetrics::from_json(&newer, "runs/x/metrics.json").unwrap_err();
/// assert!(e.to_string().contains("newer homeseek"));
/// let e = RunMetrics::from_json("{\"tabel\": {}}", "m.json").unwrap_err();
/// assert!(e.to_string().starts_with("m.json: missing field"));
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// The schema version ([`ARTEFACT_SCHEMA`] when written by this build).
    #[serde(default = "first_version")]
    pub homeseek_schema: u32,
    /// When the explorer's source was people's demonstrations (a
    /// `homeseek collect export`): how many. Absent for the explorer's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub human_demonstrations: Option<usize>,
    /// The four methods on the unseen homes.
    pub table: PerMethod<Aggregate>,
    /// The training demonstrations (the paper's dataset table).
    pub demonstrations: PerSource<DemoSummary>,
    /// Each method's actions on the unseen homes, as fractions of its steps.
    pub actions: PerMethod<[f64; 6]>,
    /// Checkpoint selection of each imitator.
    pub selection: PerSource<SelectionCurve>,
    /// The dataset-size sweep, the whole set last (empty without a sweep).
    pub sweep: Vec<SweepPoint>,
    /// One episode per unseen home as the four methods played it.
    pub trajectories: Vec<TrajectoryRecord>,
    /// Every unseen episode, every method.
    pub episodes: Vec<EpisodeRecord>,
    /// Each training seed's imitators on the unseen episodes, the first
    /// seed first (absent from files written before seeds were).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seeds: Vec<SeedResult>,
    /// The imitators paired on the same episodes over the seeds: the
    /// difference, its bootstrap interval and the per-seed tests.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comparison: Option<PairedComparison>,
    /// The difficulty baselines on the unseen episodes (absent from files
    /// written before them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baselines: Option<Baselines>,
    /// The imitators acting the other way (`secondary_mode`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub secondary: Option<SecondaryResult>,
}

/// The difficulty baselines: what needs no search. The paper's blind agent
/// scores 0.0% and its random agent 0.4%; if either does well here, the
/// homes are too easy for the comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Baselines {
    /// A policy imitating the explorer's demonstrations without RGB, depth
    /// or goal mask (GPS, compass, goal category and previous action only).
    pub blind_imitator: Aggregate,
    /// The epoch of its checkpoint.
    pub blind_chosen_epoch: usize,
    /// The scripted random walker that steers to the goal once the goal
    /// mask shows it ([`homeseek_tasks::RandomWalker`]).
    pub random_walker: Aggregate,
}

/// One unseen episode as the baselines played it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaselineRecord {
    /// The blind imitator.
    pub blind_imitator: RolloutRecord,
    /// The random walker.
    pub random_walker: RolloutRecord,
}

/// One training seed's imitators on the unseen episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedResult {
    /// The seed.
    pub seed: u64,
    /// Each imitator's measures.
    pub aggregate: PerSource<Aggregate>,
    /// The epoch of each imitator's checkpoint.
    pub chosen_epoch: PerSource<usize>,
    /// Each imitator's success per episode, in `episodes`' order.
    pub success: PerSource<Vec<f64>>,
}

/// The imitators acting the other way from the table's, over every seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SecondaryResult {
    /// Whether they sampled their actions (else acted greedily).
    pub sampled: bool,
    /// Each imitator's measures, averaged over the seeds.
    pub aggregate: PerSource<Aggregate>,
    /// Each seed's, the first seed first.
    pub seeds: Vec<SeedResult>,
    /// The paired comparison in this mode.
    pub comparison: PairedComparison,
}

impl RunMetrics {
    /// Reads `metrics.json`; errors name `what`.
    pub fn from_json(text: &str, what: &str) -> Result<RunMetrics> {
        parse(text, what)
    }

    /// The file's text.
    pub fn to_json(&self) -> String {
        render(self)
    }
}

/// One demonstration set.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DemoSummary {
    /// Demonstrations.
    pub episodes: usize,
    /// Their actions in total.
    pub steps: usize,
    /// Their measures.
    pub aggregate: Aggregate,
    /// Their actions as fractions (ids 0-5).
    pub actions: [f64; 6],
}

/// A policy's scores on the selection subset after an epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelectionPoint {
    /// Epochs trained (1-based).
    pub epoch: usize,
    /// Mean success on the subset.
    pub success: f64,
    /// Mean SPL on the subset.
    pub spl: f64,
}

/// One imitator's selection curve and the epoch whose checkpoint it kept
/// (the last epoch when no selection ran: the curve is then empty).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SelectionCurve {
    /// Scores every `select_every` epochs and at the last.
    pub curve: Vec<SelectionPoint>,
    /// The epoch of the checkpoint kept.
    pub chosen_epoch: usize,
}

/// A demonstration subset of the sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubsetSize {
    /// Demonstrations.
    pub episodes: usize,
    /// Their actions in total.
    pub steps: usize,
    /// The epoch of the imitator's checkpoint (absent for the whole set,
    /// whose epoch is in `selection`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chosen_epoch: Option<usize>,
}

/// One point of the dataset-size sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// The fraction of each home's explorer demonstrations.
    pub fraction: f64,
    /// The explorer subset.
    pub explorer: SubsetSize,
    /// The shortest paths matched to it in steps.
    pub shortest_path: SubsetSize,
    /// The imitator of the shortest paths on the unseen homes.
    pub il_shortest_path: Aggregate,
    /// The imitator of the explorer on the unseen homes.
    pub il_explorer: Aggregate,
}

impl SweepPoint {
    /// The imitator's scores of `m` (the demonstrators are not swept).
    pub fn imitator(&self, m: Method) -> Option<&Aggregate> {
        match m {
            Method::IlShortestPath => Some(&self.il_shortest_path),
            Method::IlExplorer => Some(&self.il_explorer),
            _ => None,
        }
    }
}

/// One unseen episode's paths, drawn as a figure of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryRecord {
    /// The scene id.
    pub scene: String,
    /// The episode id.
    pub episode: String,
    /// The figure, relative to the run folder.
    pub figure: String,
    /// Each method's feet positions, the start first.
    pub paths: PerMethod<Vec<[f32; 3]>>,
}

/// One unseen episode as each method played it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// The scene id.
    pub scene: String,
    /// The episode id.
    pub episode: String,
    /// The goal category.
    pub category: String,
    /// How hard the episode is (absent from files written before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub difficulty: Option<homeseek_tasks::Difficulty>,
    /// The difficulty baselines' plays (absent from files written before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baselines: Option<BaselineRecord>,
    /// Each method's measures.
    #[serde(flatten)]
    pub methods: PerMethod<RolloutRecord>,
}

/// `homeseek train`'s `train_metrics.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainMetrics {
    /// The schema version.
    #[serde(default = "first_version")]
    pub homeseek_schema: u32,
    /// Demonstrations trained on.
    pub trajectories: usize,
    /// Their steps.
    pub steps: usize,
    /// The inflection weighting coefficient.
    pub inflection_coefficient: f64,
    /// Every epoch's statistics.
    pub epochs: Vec<EpochRecord>,
    /// The checkpoint folder written.
    pub checkpoint: PathBuf,
}

impl TrainMetrics {
    /// Reads `train_metrics.json`; errors name `what`.
    pub fn from_json(text: &str, what: &str) -> Result<TrainMetrics> {
        parse(text, what)
    }

    /// The file's text.
    pub fn to_json(&self) -> String {
        render(self)
    }
}

/// One training epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// Mean loss.
    pub loss: f64,
    /// Accuracy over real steps.
    pub accuracy: f64,
    /// Optimiser steps.
    pub chunks: usize,
}

/// `homeseek eval --out`: per-episode and aggregate measures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalMetrics {
    /// The schema version.
    #[serde(default = "first_version")]
    pub homeseek_schema: u32,
    /// Habitat's aggregate.
    pub aggregate: Aggregate,
    /// Every episode.
    pub episodes: Vec<EvalEpisode>,
}

impl EvalMetrics {
    /// Reads an evaluation file; errors name `what`.
    pub fn from_json(text: &str, what: &str) -> Result<EvalMetrics> {
        parse(text, what)
    }

    /// The file's text.
    pub fn to_json(&self) -> String {
        render(self)
    }
}

/// One evaluated episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalEpisode {
    /// The scene id.
    pub scene: String,
    /// The episode id.
    pub episode: String,
    /// The episode's measures and action counts.
    #[serde(flatten)]
    pub rollout: RolloutRecord,
}
