//! Habitat's aggregation of per-episode measures.

use homeseek_tasks::EpisodeMetrics;
use serde::{Deserialize, Serialize};

/// Aggregated measures: Habitat's unweighted mean over episodes, and the
/// paper's behaviour metrics.
///
/// ```
/// use homeseek_experiment::Aggregate;
/// use homeseek_tasks::EpisodeMetrics;
///
/// let won = EpisodeMetrics { success: 1.0, spl: 0.5, beeline: 1.0, ..Default::default() };
/// let lost = EpisodeMetrics { beeline: 1.0, peeks: 1, ..Default::default() };
/// let a = Aggregate::of(&[won, lost]);
/// assert_eq!((a.episodes, a.success, a.spl), (2, 0.5, 0.25));
/// // A beeline counts in a successful episode only, over all episodes.
/// assert_eq!(a.beeline, 0.5);
/// // Peeks are the strict ones.
/// assert_eq!(a.peeks, 0.0);
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Aggregate {
    /// Episodes.
    pub episodes: usize,
    /// Mean success.
    pub success: f64,
    /// Mean SPL.
    pub spl: f64,
    /// Mean SoftSPL.
    pub soft_spl: f64,
    /// Mean steps.
    pub steps: f64,
    /// Mean occupancy coverage (2.5 m voxels).
    pub occupancy_coverage: f64,
    /// Mean sight coverage.
    pub sight_coverage: f64,
    /// Fraction with sight coverage > 0.75.
    pub exhaustive_search: f64,
    /// Mean sight coverage as Habitat-Web counts it
    /// ([`homeseek_tasks::HabitatSightCoverage`]; none in files written
    /// before it was measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub habitat_sight_coverage: Option<f64>,
    /// Fraction with that coverage > 0.75: exhaustive search as Habitat-Web
    /// counts it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub habitat_exhaustive_search: Option<f64>,
    /// Mean occupancy coverage as Habitat-Web counts it (the trail's share
    /// of Habitat's drawn map).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub habitat_occupancy_coverage: Option<f64>,
    /// Mean goal-room time (steps).
    pub goal_room_time: f64,
    /// Fraction of episodes with a strict peek (8 to 14 steps in the other
    /// room: the count Habitat-Web's behaviour table reports).
    pub peeks: f64,
    /// Fraction of episodes with a panoramic turn.
    pub panoramic_turns: f64,
    /// Fraction of episodes that succeed and end in a beeline (Habitat-Web's
    /// `compute_behavior_metrics`: beelines of successes over all episodes).
    pub beeline: f64,
}

impl Aggregate {
    /// Habitat's aggregation of per-episode measures.
    pub fn of(ms: &[EpisodeMetrics]) -> Aggregate {
        let n = ms.len().max(1) as f64;
        let mean = |f: &dyn Fn(&EpisodeMetrics) -> f64| ms.iter().map(f).sum::<f64>() / n;
        Aggregate {
            episodes: ms.len(),
            success: mean(&|m| m.success as f64),
            spl: mean(&|m| m.spl as f64),
            soft_spl: mean(&|m| m.soft_spl as f64),
            steps: mean(&|m| m.steps as f64),
            occupancy_coverage: mean(&|m| m.occupancy_coverage as f64),
            sight_coverage: mean(&|m| m.sight_coverage as f64),
            exhaustive_search: mean(&|m| f64::from(u8::from(m.exhaustive_search))),
            habitat_sight_coverage: Some(mean(&|m| f64::from(m.habitat_sight_coverage))),
            habitat_exhaustive_search: Some(mean(&|m| {
                f64::from(u8::from(m.habitat_exhaustive_search))
            })),
            habitat_occupancy_coverage: Some(mean(&|m| f64::from(m.habitat_occupancy_coverage))),
            goal_room_time: mean(&|m| m.goal_room_time as f64),
            peeks: mean(&|m| f64::from(u8::from(m.strict_peeks > 0))),
            panoramic_turns: mean(&|m| f64::from(u8::from(m.panoramic_turns > 0))),
            beeline: mean(&|m| f64::from(u8::from(m.success > 0.5 && m.beeline > 0.5))),
        }
    }
}
