//! The paper's behaviour metrics (occupancy and sight coverage, exhaustive
//! search, goal-room time, peeks, panoramic turns, beelines) and the LoCoBot
//! time estimate, following `reference/habitat_web.md` §4.

use std::collections::BTreeSet;

use homeseek_geometry::Aabb;
use homeseek_geometry::math::Point3;
use homeseek_nav::NavMesh;

use crate::action::Action;
use crate::error::TaskError;
use crate::measures::{Measure, StepInfo};

/// Occupancy coverage: the number of distinct `cell`-sized voxels (2.5 m in
/// the paper's ObjectNav config, `GRID_DELTA`) the agent has stood in.
#[derive(Clone, Debug)]
pub struct OccupancyCoverage {
    /// Voxel side (metres).
    pub cell: f32,
    visited: BTreeSet<(i32, i32, i32)>,
}

impl OccupancyCoverage {
    /// With voxels of `cell` metres.
    pub fn new(cell: f32) -> Self {
        OccupancyCoverage {
            cell,
            visited: BTreeSet::new(),
        }
    }
    fn visit(&mut self, p: &Point3) {
        let k = |v: f32| libm::floorf(v / self.cell) as i32;
        self.visited.insert((k(p.x), k(p.y), k(p.z)));
    }
}

impl Default for OccupancyCoverage {
    fn default() -> Self {
        OccupancyCoverage::new(2.5)
    }
}

impl Measure for OccupancyCoverage {
    fn name(&self) -> &'static str {
        "occupancy_coverage"
    }
    fn reset(&mut self, at: &StepInfo) {
        self.visited.clear();
        self.visit(&at.position);
    }
    fn update(&mut self, at: &StepInfo) {
        self.visit(&at.position);
    }
    fn value(&self) -> f32 {
        self.visited.len() as f32
    }
}

/// A top-down grid of the navmesh at one floor height: which cells are
/// navigable (Habitat's `get_topdown_view`), for sight coverage and maps.
#[derive(Clone, Debug, PartialEq)]
pub struct TopDownMap {
    /// Cell side (metres).
    pub cell: f32,
    /// World x, z of the corner of cell (0, 0).
    pub origin: [f32; 2],
    /// Columns (along x) and rows (along z).
    pub size: [usize; 2],
    /// Row-major navigability.
    pub navigable: Vec<bool>,
    /// How many cells are navigable.
    pub navigable_cells: usize,
}

impl TopDownMap {
    /// Samples `nav` at cell centres at height `floor_y` (within 0.5 m, as
    /// Habitat's map) with cells of `cell` metres.
    pub fn new(nav: &NavMesh, floor_y: f32, cell: f32) -> Result<Self, TaskError> {
        if !(cell.is_finite() && cell >= 0.01) {
            return Err(TaskError::Config(format!(
                "map cell must be >= 0.01 m, got {cell}"
            )));
        }
        let b = nav.bounds();
        let origin = [b.min.x - cell, b.min.z - cell];
        let cols = (((b.max.x - b.min.x) / cell).ceil() as usize + 2).max(1);
        let rows = (((b.max.z - b.min.z) / cell).ceil() as usize + 2).max(1);
        if cols * rows > 16_000_000 {
            return Err(TaskError::Config(format!(
                "a {cols}x{rows} top-down map is too large; use larger cells"
            )));
        }
        let mut navigable = vec![false; cols * rows];
        let mut count = 0;
        for r in 0..rows {
            for c in 0..cols {
                let p = Point3::new(
                    origin[0] + (c as f32 + 0.5) * cell,
                    floor_y,
                    origin[1] + (r as f32 + 0.5) * cell,
                );
                if nav.is_navigable(&p, 0.5)? {
                    navigable[r * cols + c] = true;
                    count += 1;
                }
            }
        }
        Ok(TopDownMap {
            cell,
            origin,
            size: [cols, rows],
            navigable,
            navigable_cells: count,
        })
    }

    /// The cell holding world (x, z), if inside the map.
    pub fn cell_of(&self, x: f32, z: f32) -> Option<(usize, usize)> {
        let c = libm::floorf((x - self.origin[0]) / self.cell);
        let r = libm::floorf((z - self.origin[1]) / self.cell);
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.size[0] && (r as usize) < self.size[1])
            .then_some((c as usize, r as usize))
    }

    /// Whether the cell at (column, row) is navigable.
    pub fn is_navigable(&self, c: usize, r: usize) -> bool {
        self.navigable[r * self.size[0] + c]
    }
}

/// Sight coverage: the fraction of the navigable map the agent has seen,
/// revealing a 90° cone of 5 m (Habitat's fog of war) each step, where
/// non-navigable cells block the view; capped at 1.
#[derive(Clone, Debug)]
pub struct SightCoverage<'a> {
    map: &'a TopDownMap,
    /// Field of view (radians, 90°).
    pub fov: f32,
    /// Range (metres, 5).
    pub range: f32,
    seen: Vec<bool>,
    count: usize,
    last_gain: f32,
}

impl<'a> SightCoverage<'a> {
    /// Over `map`, with Habitat's 90° and 5 m.
    pub fn new(map: &'a TopDownMap) -> Self {
        SightCoverage {
            map,
            fov: core::f32::consts::FRAC_PI_2,
            range: 5.0,
            seen: vec![false; map.navigable.len()],
            count: 0,
            last_gain: 0.0,
        }
    }

    /// The cells seen (row-major, as the map).
    pub fn seen(&self) -> &[bool] {
        &self.seen
    }

    /// How much the last step added (fraction of the map).
    pub fn last_gain(&self) -> f32 {
        self.last_gain
    }

    fn reveal(&mut self, p: &Point3, yaw: f32) {
        let before = self.count;
        let map = self.map;
        let steps = (self.range / (map.cell * 0.5)).ceil() as usize;
        let rays = ((self.fov * self.range / (map.cell * 0.5)).ceil() as usize).max(2);
        for i in 0..=rays {
            let a = yaw - self.fov * 0.5 + self.fov * i as f32 / rays as f32;
            let (dx, dz) = (-libm::sinf(a), -libm::cosf(a));
            for s in 0..=steps {
                let t = s as f32 * map.cell * 0.5;
                let Some((c, r)) = map.cell_of(p.x + dx * t, p.z + dz * t) else {
                    break;
                };
                if !map.is_navigable(c, r) {
                    break;
                }
                let k = r * map.size[0] + c;
                if !self.seen[k] {
                    self.seen[k] = true;
                    self.count += 1;
                }
            }
        }
        self.last_gain = (self.count - before) as f32 / map.navigable_cells.max(1) as f32;
    }
}

impl Measure for SightCoverage<'_> {
    fn name(&self) -> &'static str {
        "sight_coverage"
    }
    fn reset(&mut self, at: &StepInfo) {
        self.seen.iter_mut().for_each(|s| *s = false);
        self.count = 0;
        self.reveal(&at.position, at.yaw);
        self.last_gain = 0.0;
    }
    fn update(&mut self, at: &StepInfo) {
        self.reveal(&at.position, at.yaw);
    }
    fn value(&self) -> f32 {
        (self.count as f32 / self.map.navigable_cells.max(1) as f32).min(1.0)
    }
}

/// Exhaustive search: sight coverage above 0.75 at the episode's end.
pub fn exhaustive_search(sight_coverage: f32) -> bool {
    sight_coverage > 0.75
}

/// Which room (by index into the list) a point is in: the first box holding it.
fn room_index(rooms: &[Aabb], p: &Point3) -> Option<usize> {
    // Rooms are floor-to-ceiling boxes; test a point a little above the feet.
    let q = Point3::new(p.x, p.y + 0.1, p.z);
    rooms.iter().position(|r| r.contains_point(&q))
}

/// Goal-room time spent: steps taken inside a room that holds a goal view point.
#[derive(Clone, Debug)]
pub struct GoalRoomTime {
    goal_rooms: Vec<Aabb>,
    steps: u32,
}

impl GoalRoomTime {
    /// Rooms are the scene's room boxes; those containing any of
    /// `view_points` are goal rooms.
    pub fn new(rooms: &[Aabb], view_points: &[Point3]) -> Self {
        let goal_rooms = rooms
            .iter()
            .filter(|r| view_points.iter().any(|v| room_index(&[**r], v).is_some()))
            .copied()
            .collect();
        GoalRoomTime {
            goal_rooms,
            steps: 0,
        }
    }
}

impl Measure for GoalRoomTime {
    fn name(&self) -> &'static str {
        "goal_room_time"
    }
    fn reset(&mut self, _: &StepInfo) {
        self.steps = 0;
    }
    fn update(&mut self, at: &StepInfo) {
        if room_index(&self.goal_rooms, &at.position).is_some() {
            self.steps += 1;
        }
    }
    fn value(&self) -> f32 {
        self.steps as f32
    }
}

/// Peeks: the agent goes from room A into room B and back to A. The loose
/// count takes visits to B of at most 10 steps; the strict one 8 to 14 steps
/// (Habitat-Web's `room_revisitation_map` and its strict variant). Points in
/// no room (a doorway between boxes) keep the current room.
#[derive(Clone, Debug)]
pub struct Peeks {
    rooms: Vec<Aabb>,
    current: Option<usize>,
    previous: Option<usize>,
    since_change: u32,
    /// Loose peeks so far.
    pub loose: u32,
    /// Strict peeks so far.
    pub strict: u32,
}

impl Peeks {
    /// Over the scene's room boxes.
    pub fn new(rooms: &[Aabb]) -> Self {
        Peeks {
            rooms: rooms.to_vec(),
            current: None,
            previous: None,
            since_change: 0,
            loose: 0,
            strict: 0,
        }
    }
}

impl Measure for Peeks {
    fn name(&self) -> &'static str {
        "peeks"
    }
    fn reset(&mut self, at: &StepInfo) {
        self.current = room_index(&self.rooms, &at.position);
        self.previous = None;
        self.since_change = 0;
        self.loose = 0;
        self.strict = 0;
    }
    fn update(&mut self, at: &StepInfo) {
        let room = room_index(&self.rooms, &at.position);
        match room {
            Some(r) if Some(r) != self.current => {
                if self.current.is_some() && self.previous == Some(r) {
                    if self.since_change <= 10 {
                        self.loose += 1;
                    }
                    if (8..=14).contains(&self.since_change) {
                        self.strict += 1;
                    }
                }
                self.previous = self.current;
                self.current = Some(r);
                self.since_change = 1;
            }
            _ => self.since_change += 1,
        }
    }
    fn value(&self) -> f32 {
        self.loose as f32
    }
}

/// Panoramic turns: runs of consecutive turn actions that sweep at least
/// `min_sweep` radians in total (240°, the reference's 8 turns of 30°; 48
/// of Pick-and-Place's 5° turns). Any other action ends a run. A pure spin
/// counts; so does a look-around to one side and back (the reference's
/// "≥ 3 left and ≥ 3 right" runs, which sweep as much).
#[derive(Clone, Debug)]
pub struct PanoramicTurns {
    /// One turn action's angle (radians).
    pub turn: f32,
    /// Total sweep of a run that counts (radians).
    pub min_sweep: f32,
    run: u32,
    counted: bool,
    count: u32,
}

impl PanoramicTurns {
    /// For turns of `turn` radians.
    pub fn new(turn: f32) -> Self {
        PanoramicTurns {
            turn,
            min_sweep: 240f32.to_radians(),
            run: 0,
            counted: false,
            count: 0,
        }
    }
}

impl Measure for PanoramicTurns {
    fn name(&self) -> &'static str {
        "panoramic_turns"
    }
    fn reset(&mut self, _: &StepInfo) {
        self.run = 0;
        self.counted = false;
        self.count = 0;
    }
    fn update(&mut self, at: &StepInfo) {
        if at.action.is_some_and(Action::is_turn) {
            self.run += 1;
            if !self.counted && self.run as f32 * self.turn >= self.min_sweep - 1e-4 {
                self.count += 1;
                self.counted = true;
            }
        } else {
            self.run = 0;
            self.counted = false;
        }
    }
    fn value(&self) -> f32 {
        self.count as f32
    }
}

/// Beeline: the longest run of MOVE_FORWARD within the last 20 actions is at
/// least half of them (1 or 0; the paper counts it for successful episodes
/// only). The final STOP is not one of the 20.
#[derive(Clone, Debug, Default)]
pub struct Beeline {
    recent: Vec<Action>,
}

impl Measure for Beeline {
    fn name(&self) -> &'static str {
        "beeline"
    }
    fn reset(&mut self, _: &StepInfo) {
        self.recent.clear();
    }
    fn update(&mut self, at: &StepInfo) {
        if let Some(a) = at.action
            && a != Action::Stop
        {
            self.recent.push(a);
            if self.recent.len() > 20 {
                self.recent.remove(0);
            }
        }
    }
    fn value(&self) -> f32 {
        if self.recent.is_empty() {
            return 0.0;
        }
        let (mut best, mut run) = (0usize, 0usize);
        for a in &self.recent {
            run = if *a == Action::MoveForward {
                run + 1
            } else {
                0
            };
            best = best.max(run);
        }
        if 2 * best >= self.recent.len() {
            1.0
        } else {
            0.0
        }
    }
}

/// The LoCoBot time of one action (seconds), Habitat-Web's
/// `get_action_time`: a turn or look of θ° takes `0.000358θ² + 0.108θ + 2.23`,
/// a move of d m `4.2d + 0.362`, a grab or release as a move, STOP and NO_OP 0.
///
/// ```
/// use homeseek_tasks::{Action, locobot_seconds};
/// assert!((locobot_seconds(Action::TurnLeft, 30.0, 0.25) - 5.7922).abs() < 1e-3);
/// assert!((locobot_seconds(Action::MoveForward, 30.0, 0.25) - 1.412).abs() < 1e-4);
/// ```
pub fn locobot_seconds(action: Action, turn_deg: f32, forward_m: f32) -> f32 {
    let turn = 0.000358 * turn_deg * turn_deg + 0.108 * turn_deg + 2.23;
    let mv = 4.2 * forward_m + 0.362;
    match action {
        Action::TurnLeft | Action::TurnRight | Action::LookUp | Action::LookDown => turn,
        Action::MoveForward | Action::MoveBackward | Action::GrabRelease => mv,
        Action::Stop | Action::NoOp => 0.0,
    }
}
