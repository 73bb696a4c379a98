//! The Pick-and-Place run's measures: Habitat's mean over episodes with the
//! task's phases, and the run's `metrics.json`.

use homeseek_tasks::{PickPlaceEpisode, PickPlaceMetrics};
use serde::{Deserialize, Serialize};

use crate::artefacts::{ARTEFACT_SCHEMA, PerSource, SelectionCurve, TrajectoryRecord};
use crate::error::Result;
use crate::method::PerMethod;
use crate::pickplace::episodes::PickPlaceSplit;
use crate::pickplace::policy::PickPlaceRollout;
use crate::statistics::PairedComparison;

/// Pick-and-Place measures over episodes: success, SPL and steps as
/// Habitat aggregates them, each phase's share of episodes, coverage, and
/// how often MOVE_BACKWARD and NO_OP were used.
///
/// ```
/// use homeseek_experiment::PickPlaceAggregate;
/// use homeseek_tasks::PickPlaceMetrics;
///
/// let won = PickPlaceMetrics { steps: 300, success: 1.0, spl: 0.5, object_to_receptacle: 0.2, holding: false,
///     grabbed: true, collisions: 0, path_length: 9.0, locobot_seconds: 0.0, found: true,
///     reached_receptacle: true, placed: true, occupancy_coverage: 6.0, sight_coverage: 0.5,
///     habitat_sight_coverage: 0.6, habitat_occupancy_coverage: 0.2 };
/// let lost = PickPlaceMetrics { success: 0.0, spl: 0.0, steps: 1500, placed: false, reached_receptacle: false, ..won.clone() };
/// let a = PickPlaceAggregate::of(&[won, lost], &[[0; 9], [0; 9]]);
/// assert_eq!((a.episodes, a.success, a.spl, a.picked, a.placed), (2, 0.5, 0.25, 1.0, 0.5));
/// assert!((a.habitat_sight_coverage - 0.6).abs() < 1e-6);
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceAggregate {
    /// Episodes.
    pub episodes: usize,
    /// Mean success.
    pub success: f64,
    /// Mean SPL.
    pub spl: f64,
    /// Mean steps.
    pub steps: f64,
    /// Share of episodes where the object was found.
    pub found: f64,
    /// ... picked up.
    pub picked: f64,
    /// ... carried to the receptacle.
    pub reached_receptacle: f64,
    /// ... placed on it.
    pub placed: f64,
    /// Mean occupancy coverage (2.5 m voxels).
    pub occupancy_coverage: f64,
    /// Mean sight coverage.
    pub sight_coverage: f64,
    /// Mean sight coverage as Habitat-Web counts it off Habitat's map (the
    /// paper's people: 70.3%; 0 in runs from before it was counted).
    #[serde(default)]
    pub habitat_sight_coverage: f64,
    /// Mean occupancy coverage as Habitat-Web counts it (26.5%).
    #[serde(default)]
    pub habitat_occupancy_coverage: f64,
    /// Share of episodes that use MOVE_BACKWARD.
    pub backward: f64,
    /// MOVE_BACKWARD as a fraction of all actions.
    pub backward_share: f64,
    /// NO_OP as a fraction of all actions.
    pub no_op_share: f64,
}

impl PickPlaceAggregate {
    /// The aggregate of episodes' final measures and their action counts
    /// (ids 0-8, in the same order).
    pub fn of(ms: &[PickPlaceMetrics], actions: &[[u64; 9]]) -> PickPlaceAggregate {
        let n = ms.len().max(1) as f64;
        let mean = |f: &dyn Fn(&PickPlaceMetrics) -> f64| ms.iter().map(f).sum::<f64>() / n;
        let share = |f: &dyn Fn(&PickPlaceMetrics) -> bool| mean(&|m| f64::from(u8::from(f(m))));
        let total: u64 = actions.iter().flatten().sum();
        let of_all =
            |id: usize| actions.iter().map(|a| a[id]).sum::<u64>() as f64 / total.max(1) as f64;
        PickPlaceAggregate {
            episodes: ms.len(),
            success: mean(&|m| f64::from(m.success)),
            spl: mean(&|m| f64::from(m.spl)),
            steps: mean(&|m| f64::from(m.steps)),
            found: share(&|m| m.found),
            picked: share(&|m| m.grabbed),
            reached_receptacle: share(&|m| m.reached_receptacle),
            placed: share(&|m| m.placed),
            occupancy_coverage: mean(&|m| f64::from(m.occupancy_coverage)),
            sight_coverage: mean(&|m| f64::from(m.sight_coverage)),
            habitat_sight_coverage: mean(&|m| f64::from(m.habitat_sight_coverage)),
            habitat_occupancy_coverage: mean(&|m| f64::from(m.habitat_occupancy_coverage)),
            backward: actions.iter().filter(|a| a[7] > 0).count() as f64 / n,
            backward_share: of_all(7),
            no_op_share: of_all(8),
        }
    }
}

/// One evaluation split's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceSplitResult {
    /// The split.
    pub split: PickPlaceSplit,
    /// The four methods on its episodes; the imitators' rows average over
    /// the training seeds (every seed plays the same episodes).
    pub table: PerMethod<PickPlaceAggregate>,
    /// Each training seed's imitators on the split.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seeds: Vec<PickPlaceSeedRow>,
    /// The imitators paired on the same episodes (absent when the split
    /// has none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comparison: Option<PickPlaceComparison>,
    /// The imitators acting the other way (sampled when the primary
    /// result is greedy), when the config asks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub secondary: Option<PickPlaceSecondary>,
}

/// The two imitators paired on one split's episodes: success, and the
/// two stages an imitator reaches long before it succeeds (finding the
/// object, picking it up), so a split where neither succeeds still says
/// which gets further.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceComparison {
    /// Success.
    pub success: PairedComparison,
    /// The object found (in view within the task's range).
    pub found: PairedComparison,
    /// The object picked up.
    pub picked: PairedComparison,
}

impl PickPlaceComparison {
    /// The three comparisons in sentences, one per line.
    pub fn lines(&self) -> [String; 3] {
        [
            self.success.text(),
            self.found.text_of(
                "The share of episodes where the object was found",
                "finds the object",
            ),
            self.picked.text_of(
                "The share of episodes where the object was picked up",
                "picks the object up",
            ),
        ]
    }
}

/// One training seed's imitators on one split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceSeedRow {
    /// The training seed.
    pub seed: u64,
    /// Both imitators' measures.
    pub aggregate: PerSource<PickPlaceAggregate>,
}

/// The imitators of every seed acting the other way on one split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceSecondary {
    /// Whether they sampled their actions (else greedy).
    pub sampled: bool,
    /// Both imitators over every seed.
    pub aggregate: PerSource<PickPlaceAggregate>,
    /// Each seed's.
    pub seeds: Vec<PickPlaceSeedRow>,
    /// Paired as the primary result is.
    pub comparison: Option<PickPlaceComparison>,
}

/// One demonstration set (the paper's dataset table).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceDemoSummary {
    /// Demonstrations kept (successful ones).
    pub episodes: usize,
    /// Their actions in total.
    pub steps: usize,
    /// Demonstrations attempted (the explorer's failures are not kept).
    pub attempted: usize,
    /// The measures of every attempt.
    pub aggregate: PickPlaceAggregate,
}

/// One evaluation episode as every method played it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceEpisodeRecord {
    /// The split.
    pub split: PickPlaceSplit,
    /// The scene id.
    pub scene: String,
    /// The episode id.
    pub episode: String,
    /// The instruction.
    pub instruction: String,
    /// Success per method.
    pub success: PerMethod<f32>,
    /// SPL per method.
    pub spl: PerMethod<f32>,
    /// Steps per method.
    pub steps: PerMethod<u32>,
}

/// `homeseek eval --out` for a Pick-and-Place checkpoint: the aggregate
/// and every episode.
///
/// ```
/// use homeseek_experiment::PickPlaceEvalMetrics;
/// let e = PickPlaceEvalMetrics::from_json("{\"task\": \"pickplace\"}", "eval.json").unwrap_err();
/// assert!(e.to_string().starts_with("eval.json: missing field"));
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceEvalMetrics {
    /// The schema version.
    pub homeseek_schema: u32,
    /// `"pickplace"`.
    pub task: String,
    /// The measures over every episode.
    pub aggregate: PickPlaceAggregate,
    /// Every episode.
    pub episodes: Vec<PickPlaceEvalEpisode>,
}

impl PickPlaceEvalMetrics {
    /// The file of these rollouts, in the same order as their episodes.
    pub fn of(episodes: &[(&PickPlaceEpisode, &PickPlaceRollout)]) -> PickPlaceEvalMetrics {
        let metrics: Vec<PickPlaceMetrics> =
            episodes.iter().map(|(_, r)| r.metrics.clone()).collect();
        let actions: Vec<[u64; 9]> = episodes.iter().map(|(_, r)| r.action_counts()).collect();
        PickPlaceEvalMetrics {
            homeseek_schema: SCHEMA,
            task: "pickplace".into(),
            aggregate: PickPlaceAggregate::of(&metrics, &actions),
            episodes: episodes
                .iter()
                .map(|(e, r)| PickPlaceEvalEpisode {
                    scene: e.scene_id.clone(),
                    episode: e.episode_id.clone(),
                    instruction: e.instruction.instruction_text.clone(),
                    success: r.metrics.success,
                    spl: r.metrics.spl,
                    steps: r.metrics.steps,
                    found: r.metrics.found,
                    picked: r.metrics.grabbed,
                    reached_receptacle: r.metrics.reached_receptacle,
                    placed: r.metrics.placed,
                    actions: r.action_counts(),
                })
                .collect(),
        }
    }

    /// Reads an evaluation file; errors name `what`.
    pub fn from_json(text: &str, what: &str) -> Result<PickPlaceEvalMetrics> {
        crate::artefacts::parse(text, what)
    }

    /// The file's text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("artefacts are plain data")
    }
}

/// One evaluated Pick-and-Place episode: its outcome, phases and actions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceEvalEpisode {
    /// The scene id.
    pub scene: String,
    /// The episode id.
    pub episode: String,
    /// The instruction.
    pub instruction: String,
    /// Success (0 or 1).
    pub success: f32,
    /// SPL.
    pub spl: f32,
    /// Steps taken.
    pub steps: u32,
    /// The object was found.
    pub found: bool,
    /// ... picked up.
    pub picked: bool,
    /// ... carried to the receptacle.
    pub reached_receptacle: bool,
    /// ... placed on it.
    pub placed: bool,
    /// How often each of the nine actions was taken (ids 0-8).
    pub actions: [u64; 9],
}

/// A Pick-and-Place run's `metrics.json`.
///
/// ```
/// use homeseek_experiment::PickPlaceRunMetrics;
/// let e = PickPlaceRunMetrics::from_json("{\"splits\": []}", "m.json").unwrap_err();
/// assert!(e.to_string().starts_with("m.json: missing field"));
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceRunMetrics {
    /// The schema version.
    pub homeseek_schema: u32,
    /// `"pickplace"`.
    pub task: String,
    /// Each split's table.
    pub splits: Vec<PickPlaceSplitResult>,
    /// The training demonstrations.
    pub demonstrations: PerSource<PickPlaceDemoSummary>,
    /// Checkpoint selection of each imitator.
    pub selection: PerSource<SelectionCurve>,
    /// One new-homes episode per home as the four methods played it.
    pub trajectories: Vec<TrajectoryRecord>,
    /// Every evaluation episode.
    pub episodes: Vec<PickPlaceEpisodeRecord>,
}

impl PickPlaceRunMetrics {
    /// Reads `metrics.json`; errors name `what`.
    pub fn from_json(text: &str, what: &str) -> Result<PickPlaceRunMetrics> {
        crate::artefacts::parse(text, what)
    }

    /// The file's text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("artefacts are plain data")
    }

    /// A split's table.
    pub fn split(&self, split: PickPlaceSplit) -> Option<&PerMethod<PickPlaceAggregate>> {
        self.splits
            .iter()
            .find(|s| s.split == split)
            .map(|s| &s.table)
    }
}

/// The schema this build writes.
pub(crate) const SCHEMA: u32 = ARTEFACT_SCHEMA;
