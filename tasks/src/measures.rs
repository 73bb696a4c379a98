//! Habitat's episode measures, number for number (`habitat/tasks/nav/nav.py`),
//! with the edge cases Habitat leaves to NaN or a crash defined instead.

use homeseek_geometry::math::Point3;
use homeseek_nav::GeodesicField;

use crate::action::Action;
use crate::error::TaskError;

/// What a measure sees of one step (or of the reset, with `action: None`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// Actions taken so far, this one included (0 at reset).
    pub step: u32,
    /// The action just taken; `None` at reset.
    pub action: Option<Action>,
    /// The agent's position after it.
    pub position: Point3,
    /// The agent's yaw after it (radians, 0 facing −Z, positive left).
    pub yaw: f32,
    /// Whether the move was blocked.
    pub collided: bool,
    /// Whether STOP has been called.
    pub stop_called: bool,
    /// The current [`DistanceToGoal`] (metres; infinite when unreachable).
    pub distance_to_goal: f32,
}

impl StepInfo {
    /// An agent standing at `position` facing `yaw` before any action: step
    /// 0, nothing collided or stopped, no distance to a goal (what a
    /// coverage measure needs to start, or to take a look from there).
    ///
    /// ```
    /// use homeseek_geometry::math::Point3;
    /// use homeseek_tasks::StepInfo;
    /// let at = StepInfo::at_rest(Point3::new(1.0, 0.0, 2.0), 0.5);
    /// assert_eq!((at.step, at.action, at.yaw), (0, None, 0.5));
    /// ```
    pub fn at_rest(position: Point3, yaw: f32) -> StepInfo {
        StepInfo {
            step: 0,
            action: None,
            position,
            yaw,
            collided: false,
            stop_called: false,
            distance_to_goal: 0.0,
        }
    }
}

/// One measure with Habitat's `reset_metric` / `update_metric` life cycle.
pub trait Measure {
    /// Its key in results (`"spl"`, `"soft_spl"`, ...).
    fn name(&self) -> &'static str;
    /// Starts an episode.
    fn reset(&mut self, at: &StepInfo);
    /// Takes one step.
    fn update(&mut self, at: &StepInfo);
    /// The current value.
    fn value(&self) -> f32;
}

/// `DistanceToGoal` with `DISTANCE_TO: VIEW_POINTS`: the geodesic to the
/// nearest view point of any goal instance, recomputed only when the agent
/// moved more than 1e-4 m (Habitat's `allclose` cache).
#[derive(Clone, Debug, Default)]
pub struct DistanceToGoal {
    prev: Option<Point3>,
    value: f32,
}

impl DistanceToGoal {
    /// Starts an episode at `position`.
    pub fn reset(
        &mut self,
        field: &GeodesicField<'_>,
        position: &Point3,
    ) -> Result<f32, TaskError> {
        self.prev = None;
        self.update(field, position)
    }

    /// The distance from `position`; infinite when it does not project or
    /// no goal is reachable (Habitat's convention).
    pub fn update(
        &mut self,
        field: &GeodesicField<'_>,
        position: &Point3,
    ) -> Result<f32, TaskError> {
        let moved = self.prev.is_none_or(|p| {
            (p.x - position.x).abs() > 1e-4
                || (p.y - position.y).abs() > 1e-4
                || (p.z - position.z).abs() > 1e-4
        });
        if moved {
            self.value = field.distance(position)?;
            self.prev = Some(*position);
        }
        Ok(self.value)
    }

    /// The last value.
    pub fn value(&self) -> f32 {
        self.value
    }
}

/// `Success`: 1 when STOP was called with the distance to goal strictly
/// below `success_distance` (0.1 m for ObjectNav).
#[derive(Clone, Debug)]
pub struct Success {
    /// The threshold (metres).
    pub success_distance: f32,
    value: f32,
}

impl Success {
    /// With this threshold.
    pub fn new(success_distance: f32) -> Self {
        Success {
            success_distance,
            value: 0.0,
        }
    }
}

impl Measure for Success {
    fn name(&self) -> &'static str {
        "success"
    }
    fn reset(&mut self, at: &StepInfo) {
        self.value = 0.0;
        self.update(at);
    }
    fn update(&mut self, at: &StepInfo) {
        self.value = if at.stop_called && at.distance_to_goal < self.success_distance {
            1.0
        } else {
            0.0
        };
    }
    fn value(&self) -> f32 {
        self.value
    }
}

/// The path-length part shared by SPL and SoftSPL: the optimal length `L`
/// (distance to goal at reset, recomputed live) and the 3-D length `P`
/// walked so far.
#[derive(Clone, Debug, Default)]
pub(crate) struct PathRatio {
    optimal: f32,
    walked: f32,
    prev: Option<Point3>,
}

impl PathRatio {
    /// At `at`, with `optimal` the shortest length the task can be done in.
    pub(crate) fn starting(optimal: f32, at: Point3) -> PathRatio {
        PathRatio {
            optimal,
            walked: 0.0,
            prev: Some(at),
        }
    }
    fn reset(&mut self, at: &StepInfo) {
        *self = PathRatio::starting(at.distance_to_goal, at.position);
    }
    fn update(&mut self, at: &StepInfo) {
        self.walk_to(at.position);
    }
    /// Adds the straight 3-D step from the last position to `p`.
    pub(crate) fn walk_to(&mut self, p: Point3) {
        if let Some(q) = self.prev {
            self.walked += (p - q).norm();
        }
        self.prev = Some(p);
    }
    /// The 3-D length walked so far.
    pub(crate) fn walked(&self) -> f32 {
        self.walked
    }
    /// `L / max(L, P)`, defined for the edge cases: 1 when both are 0 (the
    /// agent started on the goal and did not move), 0 when `L` is infinite
    /// or NaN (an unreachable goal).
    pub(crate) fn ratio(&self) -> f32 {
        let (l, p) = (self.optimal, self.walked);
        if !l.is_finite() {
            return 0.0;
        }
        if l <= 0.0 && p <= 0.0 {
            return 1.0;
        }
        l / l.max(p)
    }
}

/// `SPL` (Anderson et al.): `success · L / max(L, P)` with `L` the geodesic
/// from the start to the nearest view point and `P` the 3-D length walked.
///
/// Edge cases, where Habitat divides 0 by 0 or gets NaN: `L = P = 0` gives
/// SPL = success; an unreachable goal (`L = ∞`) gives 0.
#[derive(Clone, Debug, Default)]
pub struct Spl {
    path: PathRatio,
    success: Success,
    value: f32,
}

impl Default for Success {
    fn default() -> Self {
        Success::new(0.1)
    }
}

impl Spl {
    /// With Success's threshold.
    pub fn new(success_distance: f32) -> Self {
        Spl {
            path: PathRatio::default(),
            success: Success::new(success_distance),
            value: 0.0,
        }
    }

    /// The length walked so far.
    pub fn walked(&self) -> f32 {
        self.path.walked()
    }
}

impl Measure for Spl {
    fn name(&self) -> &'static str {
        "spl"
    }
    fn reset(&mut self, at: &StepInfo) {
        self.path.reset(at);
        self.success.reset(at);
        self.value = self.success.value() * self.path.ratio();
    }
    fn update(&mut self, at: &StepInfo) {
        self.path.update(at);
        self.success.update(at);
        self.value = self.success.value() * self.path.ratio();
    }
    fn value(&self) -> f32 {
        self.value
    }
}

/// `SoftSPL`: `max(0, 1 − d_t / L) · L / max(L, P)`, every step, no STOP needed.
///
/// Edge cases: with `L = 0` the progress term is 1 at the goal (`d_t = 0`)
/// and 0 elsewhere; an infinite `L` or `d_t` gives 0.
#[derive(Clone, Debug, Default)]
pub struct SoftSpl {
    path: PathRatio,
    value: f32,
}

impl SoftSpl {
    fn compute(&self, d: f32) -> f32 {
        let l = self.path.optimal;
        if !(l.is_finite() && d.is_finite()) {
            return 0.0;
        }
        let progress = if l <= 0.0 {
            if d <= 0.0 { 1.0 } else { 0.0 }
        } else {
            (1.0 - d / l).max(0.0)
        };
        progress * self.path.ratio()
    }
}

impl Measure for SoftSpl {
    fn name(&self) -> &'static str {
        "soft_spl"
    }
    fn reset(&mut self, at: &StepInfo) {
        self.path.reset(at);
        self.value = self.compute(at.distance_to_goal);
    }
    fn update(&mut self, at: &StepInfo) {
        self.path.update(at);
        self.value = self.compute(at.distance_to_goal);
    }
    fn value(&self) -> f32 {
        self.value
    }
}

/// `Collisions`: how many steps collided (`is_collision` is the last one's).
#[derive(Clone, Debug, Default)]
pub struct Collisions {
    /// Collided steps so far.
    pub count: u32,
    /// Whether the last step collided.
    pub is_collision: bool,
}

impl Measure for Collisions {
    fn name(&self) -> &'static str {
        "collisions"
    }
    fn reset(&mut self, _: &StepInfo) {
        self.count = 0;
        self.is_collision = false;
    }
    fn update(&mut self, at: &StepInfo) {
        self.is_collision = at.collided;
        if at.collided {
            self.count += 1;
        }
    }
    fn value(&self) -> f32 {
        self.count as f32
    }
}
