//! The paper's behaviour metrics (occupancy and sight coverage, exhaustive
//! search, goal-room time, peeks, panoramic turns, beelines) and the LoCoBot
//! time estimate, following `reference/habitat_web.md` §4.

use std::collections::BTreeSet;

use homeseek_geometry::Aabb;
use homeseek_geometry::math::{Point3, floor};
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

/// A top-down grid of the navmesh: which cells are navigable (Habitat's
/// `get_topdown_view`), for sight coverage and maps. A home of several
/// storeys has one layer of cells per storey: layer `l` holds the surfaces
/// from half a metre under its floor to half a metre under the next
/// storey's, so a flight of stairs is in the lower layer up to near its top
/// and in the upper layer from there; [`TopDownMap::neighbour`] steps
/// between layers where the surfaces meet.
#[derive(Clone, Debug, PartialEq)]
pub struct TopDownMap {
    /// Cell side (metres).
    pub cell: f32,
    /// World x, z of the corner of cell (0, 0).
    pub origin: [f32; 2],
    /// Columns (along x) and rows (along z) of one layer.
    pub size: [usize; 2],
    /// Navigability, layer after layer, each row-major.
    pub navigable: Vec<bool>,
    /// How many cells are navigable (all layers).
    pub navigable_cells: usize,
    /// Each layer's floor height.
    pub floors: Vec<f32>,
    /// The surface height of each navigable cell (NaN elsewhere); empty
    /// for a map of one layer, whose cells are all at its floor.
    pub heights: Vec<f32>,
}

/// How far apart (metres) two neighbouring cells' surfaces may be for a
/// walk or a view to pass from one to the other across layers.
const LAYER_JOIN: f32 = 0.5;

impl TopDownMap {
    /// Samples `nav` at cell centres at height `floor_y` (within 0.5 m, as
    /// Habitat's map) with cells of `cell` metres: one layer.
    pub fn new(nav: &NavMesh, floor_y: f32, cell: f32) -> Result<Self, TaskError> {
        Self::storeys(nav, &[floor_y], cell)
    }

    /// One layer per floor height in `floors` (ascending; the storeys'
    /// floors): layer `l` holds what lies from 0.5 m under `floors[l]` to
    /// 0.5 m under `floors[l + 1]`. With one floor this is
    /// [`TopDownMap::new`].
    ///
    /// ```
    /// use homeseek_geometry::math::Point3;
    /// use homeseek_geometry::procgen::{generate_home, HomeParams};
    /// use homeseek_nav::{NavMesh, NavMeshSettings};
    /// use homeseek_tasks::TopDownMap;
    /// let params = HomeParams { rooms: 4, storeys: 2, ..HomeParams::default() };
    /// let home = generate_home(&params, 8).unwrap();
    /// let nav = NavMesh::build(&home.mesh, &NavMeshSettings::objectnav()).unwrap();
    /// let floors: Vec<f32> = home.levels.iter().map(|l| l.floor_y).collect();
    /// let map = TopDownMap::storeys(&nav, &floors, 0.1).unwrap();
    /// assert_eq!(map.navigable.len(), 2 * map.size[0] * map.size[1]);
    /// // The middle of a room upstairs is a cell of the upper layer.
    /// let room = home.rooms.iter().find(|r| r.level == 1).unwrap();
    /// let c = room.aabb.center();
    /// let k = map.cell_at(&Point3::new(c.x, floors[1], c.z)).unwrap();
    /// assert_eq!(map.layer_column_row(k).0, 1);
    /// ```
    pub fn storeys(nav: &NavMesh, floors: &[f32], cell: f32) -> Result<Self, TaskError> {
        if !(cell.is_finite() && cell >= 0.01) {
            return Err(TaskError::Config(format!(
                "map cell must be >= 0.01 m, got {cell}"
            )));
        }
        if floors.is_empty()
            || floors.iter().any(|f| !f.is_finite())
            || floors.windows(2).any(|w| w[1] - w[0] < 2.0 * LAYER_JOIN)
        {
            return Err(TaskError::Config(format!(
                "a top-down map needs finite floor heights at least 1 m apart, \
                 ascending; got {floors:?}"
            )));
        }
        let b = nav.bounds();
        let origin = [b.min.x - cell, b.min.z - cell];
        let cols = (((b.max.x - b.min.x) / cell).ceil() as usize + 2).max(1);
        let rows = (((b.max.z - b.min.z) / cell).ceil() as usize + 2).max(1);
        if cols * rows * floors.len() > 16_000_000 {
            return Err(TaskError::Config(format!(
                "a {cols}x{rows} top-down map of {} layers is too large; use larger cells",
                floors.len()
            )));
        }
        let layered = floors.len() > 1;
        let mut navigable = vec![false; cols * rows * floors.len()];
        let mut heights = if layered {
            vec![f32::NAN; navigable.len()]
        } else {
            Vec::new()
        };
        let mut count = 0;
        for (l, &floor_y) in floors.iter().enumerate() {
            // The heights a layer's surfaces may have, and where to look
            // for them: from its floor up in 0.4 m steps (each look finds a
            // surface within 0.5 m of it).
            let top = floors.get(l + 1).map_or(f32::INFINITY, |f| f - LAYER_JOIN);
            let band = floor_y - LAYER_JOIN..top;
            for r in 0..rows {
                for c in 0..cols {
                    let (x, z) = (
                        origin[0] + (c as f32 + 0.5) * cell,
                        origin[1] + (r as f32 + 0.5) * cell,
                    );
                    let k = (l * rows + r) * cols + c;
                    if !layered {
                        if nav.is_navigable(&Point3::new(x, floor_y, z), 0.5)? {
                            navigable[k] = true;
                            count += 1;
                        }
                        continue;
                    }
                    // The top layer looks at its floor only, as a one-layer map.
                    let last = if top.is_finite() { top } else { floor_y };
                    let mut y = floor_y;
                    while y <= last {
                        let p = Point3::new(x, y, z);
                        if let Some(q) = nav.project(&p)?
                            && (q.point.y - y).abs() <= 0.5
                            && band.contains(&q.point.y)
                            && (q.point.x - x).hypot(q.point.z - z) <= 0.01
                        {
                            navigable[k] = true;
                            heights[k] = q.point.y;
                            count += 1;
                            break;
                        }
                        y += 0.4;
                    }
                }
            }
        }
        Ok(TopDownMap {
            cell,
            origin,
            size: [cols, rows],
            navigable,
            navigable_cells: count,
            floors: floors.to_vec(),
            heights,
        })
    }

    /// The cell holding world (x, z) in the first layer, if inside the map.
    pub fn cell_of(&self, x: f32, z: f32) -> Option<(usize, usize)> {
        let c = floor((x - self.origin[0]) / self.cell);
        let r = floor((z - self.origin[1]) / self.cell);
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.size[0] && (r as usize) < self.size[1])
            .then_some((c as usize, r as usize))
    }

    /// Whether the cell at (column, row) of the first layer is navigable.
    pub fn is_navigable(&self, c: usize, r: usize) -> bool {
        self.navigable[r * self.size[0] + c]
    }

    /// Cells in one layer.
    fn layer_cells(&self) -> usize {
        self.size[0] * self.size[1]
    }

    /// The layer whose heights hold `y` (the storey a point at that height
    /// is on), from the floors alone.
    pub fn layer_at_height(&self, y: f32) -> usize {
        self.floors
            .iter()
            .rposition(|&f| y >= f - LAYER_JOIN)
            .unwrap_or(0)
    }

    /// The index of cell (column, row) of `layer`.
    pub fn index(&self, layer: usize, c: usize, r: usize) -> usize {
        (layer * self.size[1] + r) * self.size[0] + c
    }

    /// Whether surfaces at heights `a` and `b` in neighbouring cells meet
    /// (a walk or a view passes between them across layers).
    pub fn surfaces_meet(a: f32, b: f32) -> bool {
        (a - b).abs() <= LAYER_JOIN
    }

    /// The layer, column and row of cell index `k`.
    pub fn layer_column_row(&self, k: usize) -> (usize, usize, usize) {
        let (l, i) = (k / self.layer_cells(), k % self.layer_cells());
        (l, i % self.size[0], i / self.size[0])
    }

    /// World (x, z) of cell `k`'s centre.
    pub fn centre_xz(&self, k: usize) -> (f32, f32) {
        let (_, c, r) = self.layer_column_row(k);
        (
            self.origin[0] + (c as f32 + 0.5) * self.cell,
            self.origin[1] + (r as f32 + 0.5) * self.cell,
        )
    }

    /// The surface height of cell `k`: its sampled height on a layered
    /// map, else `fallback` (a one-layer map's cells are at its floor).
    pub fn height(&self, k: usize, fallback: f32) -> f32 {
        match self.heights.get(k) {
            Some(h) if h.is_finite() => *h,
            _ => fallback,
        }
    }

    /// The cell under `p`: on a layered map the navigable cell at its
    /// (x, z) whose surface is nearest its height (within 0.5 m), else the
    /// cell of the layer whose heights hold it.
    pub fn cell_at(&self, p: &Point3) -> Option<usize> {
        let (c, r) = self.cell_of(p.x, p.z)?;
        let i = r * self.size[0] + c;
        if self.floors.len() < 2 {
            return Some(i);
        }
        let n = self.layer_cells();
        let nearest = (0..self.floors.len())
            .map(|l| l * n + i)
            .filter(|&k| self.navigable[k] && (self.heights[k] - p.y).abs() <= LAYER_JOIN)
            .min_by(|&a, &b| {
                (self.heights[a] - p.y)
                    .abs()
                    .total_cmp(&(self.heights[b] - p.y).abs())
            });
        Some(nearest.unwrap_or_else(|| self.layer_at_height(p.y) * n + i))
    }

    /// The cell `dc` columns and `dr` rows from cell `k`: in `k`'s layer,
    /// unless the surface there does not meet `k`'s and the layer above or
    /// below has one that does (a flight of stairs crossing from one layer
    /// to the next). `None` off the map. Whether it can be walked or seen
    /// into from `k` is [`TopDownMap::passable`].
    pub fn neighbour(&self, k: usize, dc: i64, dr: i64) -> Option<usize> {
        let (_, c, r) = self.layer_column_row(k);
        let (nc, nr) = (c as i64 + dc, r as i64 + dr);
        if nc < 0 || nr < 0 || nc >= self.size[0] as i64 || nr >= self.size[1] as i64 {
            return None;
        }
        Some(self.across(k, nc as usize, nr as usize))
    }

    /// The cell at world (x, z) seen from cell `k`, as
    /// [`TopDownMap::neighbour`] chooses it.
    pub fn step_to(&self, k: usize, x: f32, z: f32) -> Option<usize> {
        let (c, r) = self.cell_of(x, z)?;
        Some(self.across(k, c, r))
    }

    /// Cell (column, row) reached from `k`, as [`TopDownMap::neighbour`].
    pub(crate) fn across(&self, k: usize, c: usize, r: usize) -> usize {
        let (l, _, _) = self.layer_column_row(k);
        let same = self.index(l, c, r);
        if self.floors.len() < 2 || !self.navigable[k] || self.passable(k, same) {
            return same;
        }
        self.beside(l, c, r)
            .find(|&j| self.passable(k, j))
            .unwrap_or(same)
    }

    /// Cell (column, row) in the layers just below and above `layer`.
    pub(crate) fn beside(&self, layer: usize, c: usize, r: usize) -> impl Iterator<Item = usize> {
        [layer.wrapping_sub(1), layer + 1]
            .into_iter()
            .filter(|&l| l < self.floors.len())
            .map(move |l| self.index(l, c, r))
    }

    /// Whether a walk or a view passes from cell `from` into its neighbour
    /// `to`: `to` is navigable and, on a map of several storeys, its
    /// surface meets `from`'s (not the side of a flight of stairs).
    pub fn passable(&self, from: usize, to: usize) -> bool {
        self.navigable[to]
            && (self.floors.len() < 2
                || !self.navigable[from]
                || Self::surfaces_meet(self.heights[from], self.heights[to]))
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

    /// The cells seen (indexed as the map's).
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
        // A ray follows the surface from the cell the agent stands in, so
        // on a stairway it climbs from one layer into the next.
        if let Some(here) = map.cell_at(p) {
            for i in 0..=rays {
                let a = yaw - self.fov * 0.5 + self.fov * i as f32 / rays as f32;
                let (dx, dz) = (-libm::sinf(a), -libm::cosf(a));
                let mut k = here;
                for s in 0..=steps {
                    let t = s as f32 * map.cell * 0.5;
                    let Some(next) = map.step_to(k, p.x + dx * t, p.z + dz * t) else {
                        break;
                    };
                    let from = k;
                    k = next;
                    if !map.passable(from, k) {
                        break;
                    }
                    if !self.seen[k] {
                        self.seen[k] = true;
                        self.count += 1;
                    }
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

/// Panoramic turns, as Habitat-Web's `ExplorationMetrics` counts them in
/// the strict variant its behaviour table reports (`panoramic_turns_strict`):
/// the agent stands and turns left and right. Within one run of
/// consecutive turns, every turn taken once the run holds at least
/// `min_each` left turns, `min_each` right turns and `min_total` turns in
/// all counts one if it added more than `min_gain` of the map to the sight
/// coverage. Any other action ends the run. A spin one way round is not a
/// panoramic turn, however far it goes.
///
/// ```
/// use homeseek_tasks::{Action, PanoramicTurns};
/// let mut p = PanoramicTurns::default();
/// // Four left, then four right, each showing 2% more of the home.
/// for a in [Action::TurnLeft; 4].into_iter().chain([Action::TurnRight; 4]) {
///     p.step(Some(a), 0.02);
/// }
/// assert_eq!(p.count(), 1); // the 8th turn: 3 each way and 8 in all
/// p.step(Some(Action::MoveForward), 0.0); // a step ends the run
/// p.step(Some(Action::TurnLeft), 0.02);
/// assert_eq!(p.count(), 1);
/// ```
#[derive(Clone, Debug)]
pub struct PanoramicTurns {
    /// Left and right turns a run needs, each (3).
    pub min_each: u32,
    /// Turns a run needs in all (8).
    pub min_total: u32,
    /// Sight-coverage gain a counted turn must exceed (0.01).
    pub min_gain: f32,
    left: u32,
    right: u32,
    count: u32,
}

impl Default for PanoramicTurns {
    fn default() -> Self {
        PanoramicTurns {
            min_each: 3,
            min_total: 8,
            min_gain: 0.01,
            left: 0,
            right: 0,
            count: 0,
        }
    }
}

impl PanoramicTurns {
    /// Starts an episode.
    pub fn reset(&mut self) {
        self.left = 0;
        self.right = 0;
        self.count = 0;
    }

    /// Takes one step: `action` (`None` at reset), after which the sight
    /// coverage rose by `sight_gain` ([`SightCoverage::last_gain`]).
    pub fn step(&mut self, action: Option<Action>, sight_gain: f32) {
        match action {
            Some(Action::TurnLeft) => self.left += 1,
            Some(Action::TurnRight) => self.right += 1,
            _ => {
                self.left = 0;
                self.right = 0;
                return;
            }
        }
        if self.left >= self.min_each
            && self.right >= self.min_each
            && self.left + self.right >= self.min_total
            && sight_gain > self.min_gain
        {
            self.count += 1;
        }
    }

    /// Turns counted so far (an episode has a panoramic turn when above 0).
    pub fn count(&self) -> u32 {
        self.count
    }
}

/// Beeline: the longest run of MOVE_FORWARD within the last 20 actions (the
/// final STOP among them, as Habitat-Web's `is_beeline` keeps them) is at
/// least half of them (1 or 0; the paper counts it for successful episodes
/// only).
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
        if let Some(a) = at.action {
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
