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
/// let lost = EpisodeMetrics::default();
/// let a = Aggregate::of(&[won, lost]);
/// assert_eq!((a.episodes, a.success, a.spl), (2, 0.5, 0.25));
/// // Beeline counts successful episodes only.
/// assert_eq!(a.beeline, 1.0);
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
    /// Mean goal-room time (steps).
    pub goal_room_time: f64,
    /// Fraction of episodes with a peek.
    pub peeks: f64,
    /// Fraction of episodes with a panoramic turn.
    pub panoramic_turns: f64,
    /// Fraction of successful episodes that end in a beeline.
    pub beeline: f64,
}

impl Aggregate {
    /// Habitat's aggregation of per-episode measures.
    pub fn of(ms: &[EpisodeMetrics]) -> Aggregate {
        let n = ms.len().max(1) as f64;
        let mean = |f: &dyn Fn(&EpisodeMetrics) -> f64| ms.iter().map(f).sum::<f64>() / n;
        let succ: Vec<_> = ms.iter().filter(|m| m.success > 0.5).collect();
        Aggregate {
            episodes: ms.len(),
            success: mean(&|m| m.success as f64),
            spl: mean(&|m| m.spl as f64),
            soft_spl: mean(&|m| m.soft_spl as f64),
            steps: mean(&|m| m.steps as f64),
            occupancy_coverage: mean(&|m| m.occupancy_coverage as f64),
            sight_coverage: mean(&|m| m.sight_coverage as f64),
            exhaustive_search: mean(&|m| f64::from(u8::from(m.exhaustive_search))),
            goal_room_time: mean(&|m| m.goal_room_time as f64),
            peeks: mean(&|m| f64::from(u8::from(m.peeks > 0))),
            panoramic_turns: mean(&|m| f64::from(u8::from(m.panoramic_turns > 0))),
            // `+ 0.0`: an empty float sum is -0.0.
            beeline: succ.iter().map(|m| m.beeline as f64).sum::<f64>() / succ.len().max(1) as f64
                + 0.0,
        }
    }
}
