//! The imitable explorer: a human-like ObjectNav searcher that knows only
//! what it has observed, so that a policy seeing what it sees could in
//! principle do what it does.
//!
//! [`Explorer`](crate::Explorer) plans with the whole navmesh (geodesics
//! through rooms it has never seen); this one keeps its own map. Each step
//! its view (the camera's field of view, out to the depth sensor's range)
//! reveals the floor cells in sight, stopping at the first cell that is not
//! floor, as a depth image would show them; a bump marks the cell ahead as
//! blocked. It plans only over the floor it has seen: frontiers are seen
//! floor cells next to unseen ones, scored by the room priors of the room
//! it can see the frontier in, against walking distance through seen
//! floor. It spots the goal as the explorer does (its semantic camera, a
//! few pixels, a few metres), then walks through seen floor to where the
//! goal can be seen up close (the episode's view points that it has seen)
//! and says STOP when it stands there.

use std::cmp::Ordering;
use std::collections::{BTreeSet, BinaryHeap};

use homeseek_geometry::RoomCategory;
use homeseek_geometry::math::Point3;
use homeseek_render::Rasterizer;

use crate::action::Action;
use crate::behavior::TopDownMap;
use crate::env::{AgentPose, Env};
use crate::error::TaskError;
use crate::objectnav::demo::step_recorded;
use crate::objectnav::explorer::{Sighting, spot_goal};
use crate::objectnav::{Demonstration, ObjectNavEnv, ObjectNavEpisode, room_prior};
use crate::schema::ReplayStep;

/// The imitable explorer's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct ImitableExplorer {
    /// Semantic camera used to spot the goal (64 × 48, the task's HFOV).
    pub spot_size: [u32; 2],
    /// Goal pixels needed to count it as seen (6).
    pub spot_pixels: usize,
    /// Farthest a goal is recognised (4 m).
    pub spot_range: f32,
    /// How far its map sees floor (5 m, the depth sensor's range).
    pub view_range: f32,
    /// Weight of a preferred room against walking distance (3 m of detour).
    pub prior_weight: f32,
    /// Steps toward one frontier before choosing again (24).
    pub replan_every: u32,
    /// How close to a seen view point counts as standing at it (0.1 m, the
    /// task's success distance).
    pub stop_radius: f32,
    /// How it looks around on entering a room it has not looked around in
    /// (a glance: the paper's people made panoramic turns in 5% of
    /// episodes, a spin in every room makes one in all of them).
    pub look_around: LookAround,
    /// Steps toward a goal it has seen without coming 5 cm nearer before it
    /// gives that goal up as out of reach through what it has seen and
    /// searches on for another instance (12).
    pub give_up_after: u32,
    /// How far off the heading to its next waypoint it may be, as a share
    /// of one turn, before it turns rather than steps (0.75: a share under
    /// one half makes it zigzag left and right along a straight path).
    pub heading_tolerance: f32,
}

/// How the imitable explorer looks around in a room new to it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LookAround {
    /// A full turn on the spot (a panoramic turn every room).
    Spin,
    /// One glance: it turns, the short way round, to the heading whose view
    /// would take in the most cells it has not seen (judged from its own
    /// map: unseen cells may be anything, seen walls block the view), as
    /// people glance into a room rather than spin; no glance when nothing
    /// unseen lies outside its view.
    #[default]
    Glance,
}

impl Default for ImitableExplorer {
    fn default() -> Self {
        ImitableExplorer {
            spot_size: [64, 48],
            spot_pixels: 6,
            spot_range: 4.0,
            view_range: 5.0,
            prior_weight: 3.0,
            replan_every: 24,
            stop_radius: 0.1,
            look_around: LookAround::Glance,
            give_up_after: 12,
            heading_tolerance: 0.75,
        }
    }
}

/// What the explorer knows of a map cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Known {
    /// Never seen.
    Unknown,
    /// Seen floor.
    Floor,
    /// Seen or bumped into: not floor.
    Blocked,
}

/// The explorer's own map over the home's top-down grid: only cells it has
/// seen are known. The grid's navigability is read only when a cell comes
/// into view.
#[derive(Clone, Debug)]
pub struct KnownMap<'a> {
    map: &'a TopDownMap,
    cells: Vec<Known>,
}

impl<'a> KnownMap<'a> {
    /// Nothing known over `map`'s grid.
    pub fn new(map: &'a TopDownMap) -> Self {
        KnownMap {
            map,
            cells: vec![Known::Unknown; map.navigable.len()],
        }
    }

    /// What is known of each cell (row-major, as the map).
    pub fn cells(&self) -> &[Known] {
        &self.cells
    }

    /// Reveals what a view from `p` facing `yaw` shows: rays across `fov`
    /// out to `range`, each marking floor cells until the first cell that
    /// is not floor, which it marks blocked.
    pub fn reveal(&mut self, p: &Point3, yaw: f32, fov: f32, range: f32) {
        let map = self.map;
        let cells = &mut self.cells;
        cast_view(map, p, yaw, fov, range, |c, r, k| {
            if map.is_navigable(c, r) {
                if cells[k] == Known::Unknown {
                    cells[k] = Known::Floor;
                }
                true
            } else {
                cells[k] = Known::Blocked;
                false
            }
        });
    }

    /// How many cells not yet seen a view from `p` facing `yaw` could show:
    /// rays across `fov` out to `range` that pass unseen and seen-floor
    /// cells and stop at the first cell known to be blocked. It reads only
    /// what is known, never the home's map.
    pub fn unseen_in_view(&self, p: &Point3, yaw: f32, fov: f32, range: f32) -> usize {
        let mut counted = BTreeSet::new();
        cast_view(self.map, p, yaw, fov, range, |_, _, k| {
            match self.cells[k] {
                Known::Blocked => false,
                Known::Unknown => {
                    counted.insert(k);
                    true
                }
                Known::Floor => true,
            }
        });
        counted.len()
    }

    /// Marks the cells the agent stands on as floor (it stands there).
    pub fn stand(&mut self, p: &Point3) {
        if let Some((c, r)) = self.map.cell_of(p.x, p.z) {
            let k = r * self.map.size[0] + c;
            self.cells[k] = Known::Floor;
        }
    }

    /// Marks the cells `ahead` metres in front of `p` facing `yaw` as
    /// blocked (a bump).
    pub fn bump(&mut self, p: &Point3, yaw: f32, ahead: f32) {
        let (dx, dz) = (-libm::sinf(yaw), -libm::cosf(yaw));
        let (x, z) = (p.x + dx * ahead, p.z + dz * ahead);
        if let Some((c, r)) = self.map.cell_of(x, z) {
            let here = self.map.cell_of(p.x, p.z);
            if here != Some((c, r)) {
                self.cells[r * self.map.size[0] + c] = Known::Blocked;
            }
        }
    }

    /// Marks the cells within `radius` of `p` as blocked, but for the one
    /// `at` stands in (a step that went nowhere: what it walked into is
    /// about there).
    pub fn block_around(&mut self, p: &Point3, radius: f32, at: &Point3) {
        let Some((c, r)) = self.map.cell_of(p.x, p.z) else {
            return;
        };
        let here = self.map.cell_of(at.x, at.z);
        let n = (radius / self.map.cell).ceil() as i64;
        let [cols, rows] = self.map.size;
        for dr in -n..=n {
            for dc in -n..=n {
                let (nc, nr) = (c as i64 + dc, r as i64 + dr);
                if nc < 0
                    || nr < 0
                    || nc >= cols as i64
                    || nr >= rows as i64
                    || dc * dc + dr * dr > n * n
                {
                    continue;
                }
                if here != Some((nc as usize, nr as usize)) {
                    self.cells[nr as usize * cols + nc as usize] = Known::Blocked;
                }
            }
        }
    }

    /// Whether the straight line from `a` to `b` runs over seen floor only.
    fn clear_line(&self, a: &Point3, b: &Point3) -> bool {
        let (dx, dz) = (b.x - a.x, b.z - a.z);
        let n = ((dx * dx + dz * dz).sqrt() / (self.map.cell * 0.5)).ceil() as usize;
        (0..=n).all(|i| {
            let t = i as f32 / n.max(1) as f32;
            let p = Point3::new(a.x + dx * t, a.y, a.z + dz * t);
            self.cell_of(&p)
                .is_some_and(|k| self.cells[k] == Known::Floor)
        })
    }

    /// Marks the cells within `radius` of cell `k` in `exhausted`.
    fn exhaust(&self, exhausted: &mut [bool], k: usize, radius: f32) {
        let cols = self.map.size[0] as i64;
        let rows = self.map.size[1] as i64;
        let (c, r) = (k as i64 % cols, k as i64 / cols);
        let n = (radius / self.map.cell).ceil() as i64;
        for dr in -n..=n {
            for dc in -n..=n {
                let (nc, nr) = (c + dc, r + dr);
                if nc >= 0 && nr >= 0 && nc < cols && nr < rows && dc * dc + dr * dr <= n * n {
                    exhausted[(nr * cols + nc) as usize] = true;
                }
            }
        }
    }

    fn cell_of(&self, p: &Point3) -> Option<usize> {
        self.map
            .cell_of(p.x, p.z)
            .map(|(c, r)| r * self.map.size[0] + c)
    }

    fn centre(&self, k: usize, y: f32) -> Point3 {
        let cols = self.map.size[0];
        let (c, r) = (k % cols, k / cols);
        Point3::new(
            self.map.origin[0] + (c as f32 + 0.5) * self.map.cell,
            y,
            self.map.origin[1] + (r as f32 + 0.5) * self.map.cell,
        )
    }

    /// Walking distances (metres) over seen floor from `from`'s cell, and
    /// each cell's predecessor on a shortest walk (8-connected, no corner
    /// cutting past cells not known to be floor).
    fn walks(&self, from: &Point3) -> (Vec<f32>, Vec<usize>) {
        let n = self.cells.len();
        let mut dist = vec![f32::INFINITY; n];
        let mut prev = vec![usize::MAX; n];
        let Some(start) = self.cell_of(from) else {
            return (dist, prev);
        };
        let [cols, rows] = self.map.size;
        let floor = |k: usize| self.cells[k] == Known::Floor;
        // Cells within 10 cm of anything but seen floor cost three times as
        // much: walks keep off walls and furniture, as people do, so that a
        // step's heading error does not run into them.
        let margin = ((0.1 / self.map.cell).ceil() as i64).max(1);
        let near_edge = |k: usize| {
            let (c, r) = ((k % cols) as i64, (k / cols) as i64);
            (-margin..=margin).any(|dr| {
                (-margin..=margin).any(|dc| {
                    let (nc, nr) = (c + dc, r + dr);
                    nc < 0
                        || nr < 0
                        || nc >= cols as i64
                        || nr >= rows as i64
                        || !floor(nr as usize * cols + nc as usize)
                })
            })
        };
        dist[start] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(Node(0.0, start));
        let diag = core::f32::consts::SQRT_2 * self.map.cell;
        while let Some(Node(d, k)) = heap.pop() {
            if d > dist[k] {
                continue;
            }
            let (c, r) = ((k % cols) as i64, (k / cols) as i64);
            for (dc, dr) in [
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, -1),
                (-1, 1),
                (1, 1),
            ] {
                let (nc, nr) = (c + dc, r + dr);
                if nc < 0 || nr < 0 || nc >= cols as i64 || nr >= rows as i64 {
                    continue;
                }
                let m = nr as usize * cols + nc as usize;
                if !floor(m) {
                    continue;
                }
                let step = if dc != 0 && dr != 0 {
                    // Both side cells must be floor: no squeezing past corners.
                    let (a, b) = (
                        r as usize * cols + nc as usize,
                        nr as usize * cols + c as usize,
                    );
                    if !floor(a) || !floor(b) {
                        continue;
                    }
                    diag
                } else {
                    self.map.cell
                };
                let nd = d + if near_edge(m) { 3.0 * step } else { step };
                if nd < dist[m] {
                    dist[m] = nd;
                    prev[m] = k;
                    heap.push(Node(nd, m));
                }
            }
        }
        (dist, prev)
    }
}

/// A Dijkstra queue entry, smallest distance first.
#[derive(PartialEq)]
struct Node(f32, usize);

impl Eq for Node {}

impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Node {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// An imitable explorer's run: the demonstration and what it had seen by
/// the end.
pub struct ImitableRun {
    /// The episode with its `reference_replay`, and its measures.
    pub demonstration: Demonstration,
    /// Each map cell as it knew it at the end (row-major, the scene's map).
    pub known: Vec<Known>,
}

impl ImitableExplorer {
    /// Runs one episode and returns it with its `reference_replay` and
    /// measures.
    ///
    /// ```
    /// use homeseek_geometry::procgen::{HomeParams, generate_home};
    /// use homeseek_tasks::{ImitableExplorer, ObjectNavEnv, ObjectNavGenParams, SceneContext, TaskConfig};
    ///
    /// let scene = generate_home(&HomeParams { rooms: 4, ..HomeParams::default() }, 2)?;
    /// let mut config = TaskConfig::objectnav();
    /// config.sensor.rgb = false;
    /// config.sensor.depth = false;
    /// let ctx = SceneContext::new(scene, &config)?;
    /// let mut rng = rand_pcg::Pcg64Mcg::new(5);
    /// let mut d = homeseek_tasks::objectnav_dataset(&ctx.scene, &ctx.nav, "homeseek/h.glb", 1, &ObjectNavGenParams::default(), &mut rng)?;
    /// d.resolve_goals()?;
    /// let mut env = ObjectNavEnv::new(&ctx, config)?;
    /// let demo = ImitableExplorer::default().demonstrate(&mut env, &d.episodes[0])?;
    /// assert!(demo.metrics.steps >= 1);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn demonstrate(
        &self,
        env: &mut ObjectNavEnv<'_>,
        episode: &ObjectNavEpisode,
    ) -> Result<Demonstration, TaskError> {
        Ok(self.run(env, episode)?.demonstration)
    }

    /// [`ImitableExplorer::demonstrate`], with what it knew at the end.
    pub fn run(
        &self,
        env: &mut ObjectNavEnv<'_>,
        episode: &ObjectNavEpisode,
    ) -> Result<ImitableRun, TaskError> {
        env.reset(episode)?;
        let ctx = env.context();
        let config = env.config().clone();
        let (category, _) = crate::objectnav::ObjectNavDataset::default()
            .category_of(episode, &config.categories)?;
        let goal_ids: BTreeSet<u32> = episode.goals.iter().map(|g| g.object_id.get()).collect();
        let preferred = room_prior(category);
        let raster = Rasterizer::new(&ctx.scene.mesh);
        let fov = config.sensor.hfov_deg.to_radians();
        let turn = config.turn_deg.to_radians();
        let spins = ((core::f32::consts::TAU / turn).round() as usize).max(1);
        let tol = self.heading_tolerance;
        let mut known = KnownMap::new(&ctx.map);
        let mut walk = Walk {
            env,
            replay: Vec::new(),
            done: false,
            collided: false,
        };
        let start = walk.pose();
        walk.replay
            .push(walk.env.record(Action::Stop).expect("running"));
        let look = |known: &mut KnownMap<'_>, pose: &AgentPose| {
            known.stand(&pose.position);
            known.reveal(&pose.position, pose.yaw, fov, self.view_range);
        };
        look(&mut known, &start);
        let sighting = Sighting {
            size: self.spot_size,
            pixels: self.spot_pixels,
            range: self.spot_range,
        };
        let spot = |pose: &AgentPose, wanted: &BTreeSet<u32>| {
            spot_goal(&raster, &config, pose, &sighting, wanted)
        };
        // One action, then look; Some(goal) once a goal is in sight.
        let act = |walk: &mut Walk<'_, '_>,
                   known: &mut KnownMap<'_>,
                   a: Action,
                   wanted: &BTreeSet<u32>|
         -> Result<Option<u32>, TaskError> {
            let before = walk.pose();
            walk.act(a)?;
            if walk.done {
                return Ok(None);
            }
            if walk.collided && a == Action::MoveForward {
                let after = walk.pose().position;
                let moved = ((after.x - before.position.x).powi(2)
                    + (after.z - before.position.z).powi(2))
                .sqrt();
                // Held back (blocked, or sliding along a wall): where it
                // meant to go is not floor.
                if moved < 0.6 * config.forward_step {
                    known.bump(&before.position, before.yaw, 0.5 * config.forward_step);
                    known.bump(&before.position, before.yaw, config.forward_step);
                    // Whatever stopped it stands about where the step
                    // would have ended: block a disc there, or it walks
                    // into the same corner from a slightly other heading.
                    let (dx, dz) = (-libm::sinf(before.yaw), -libm::cosf(before.yaw));
                    let s = config.forward_step;
                    let end = Point3::new(
                        before.position.x + dx * s,
                        before.position.y,
                        before.position.z + dz * s,
                    );
                    known.block_around(&end, 0.1, &after);
                }
            }
            let pose = walk.pose();
            look(known, &pose);
            spot(&pose, wanted)
        };
        let room_of = |p: &Point3| {
            ctx.scene
                .room_at(&Point3::new(p.x, p.y + 0.1, p.z))
                .map(|r| (r.id, r.category))
        };
        let mut wanted = goal_ids.clone();
        let mut seen_goal = spot(&start, &wanted)?;
        // Frontiers reached without clearing them: not chosen again.
        let mut exhausted = vec![false; known.cells.len()];
        let mut looked: BTreeSet<Option<u32>> = BTreeSet::new();
        // Where it last looked all round for want of a frontier.
        let mut spun_at: Option<Option<usize>> = None;
        'episode: loop {
            'search: while seen_goal.is_none() && !walk.done {
                let pose = walk.pose();
                if looked.insert(room_of(&pose.position).map(|r| r.0)) {
                    let turns = match self.look_around {
                        LookAround::Spin => vec![Action::TurnLeft; spins - 1],
                        LookAround::Glance => {
                            glance(&known, &pose, fov, self.view_range, turn, spins)
                        }
                    };
                    for a in turns {
                        seen_goal = act(&mut walk, &mut known, a, &wanted)?;
                        if seen_goal.is_some() || walk.done {
                            break 'search;
                        }
                    }
                }
                let (dist, prev) = known.walks(&pose.position);
                let Some(target) = self.frontier(
                    &known,
                    &dist,
                    &exhausted,
                    preferred,
                    &room_of,
                    pose.position.y,
                ) else {
                    // Nothing left to explore that it knows of. A glance
                    // may have left the way on unseen: before it gives
                    // up, it looks all round once where it stands.
                    let here = known.cell_of(&pose.position);
                    if spun_at.is_some_and(|c| c == here) {
                        break;
                    }
                    spun_at = Some(here);
                    for _ in 1..spins {
                        seen_goal = act(&mut walk, &mut known, Action::TurnLeft, &wanted)?;
                        if seen_goal.is_some() || walk.done {
                            break 'search;
                        }
                    }
                    continue 'search;
                };
                let path = trace(&prev, target);
                for _ in 0..self.replan_every {
                    let here = walk.pose();
                    let Some(a) = steer(&known, &path, &here, turn, tol) else {
                        // Reached: if it is still a frontier, its unseen side
                        // cannot be seen from here; look elsewhere.
                        known.exhaust(&mut exhausted, target, 0.5);
                        break;
                    };
                    seen_goal = act(&mut walk, &mut known, a, &wanted)?;
                    if seen_goal.is_some() || walk.done {
                        break 'search;
                    }
                    if walk.collided {
                        break; // replan around what it bumped into
                    }
                    let now = walk.pose();
                    if !looked.contains(&room_of(&now.position).map(|r| r.0)) {
                        continue 'search;
                    }
                }
            }
            // Walk through seen floor to where the goal is seen up close.
            if let Some(id) = seen_goal {
                let view_points: Vec<Point3> = episode
                    .goals
                    .iter()
                    .filter(|g| g.object_id.get() == id)
                    .flat_map(|g| g.view_points.iter())
                    .map(|v| Point3::from(v.agent_state.position))
                    .collect();
                let mut stuck = 0;
                let (mut nearest, mut idle) = (f32::INFINITY, 0);
                while !walk.done {
                    let pose = walk.pose();
                    let d = view_points
                        .iter()
                        .map(|v| {
                            ((v.x - pose.position.x).powi(2) + (v.z - pose.position.z).powi(2))
                                .sqrt()
                        })
                        .fold(f32::INFINITY, f32::min);
                    if d < nearest - 0.05 {
                        (nearest, idle) = (d, 0);
                    } else {
                        idle += 1;
                    }
                    if idle > self.give_up_after {
                        // No nearer for a while: this one cannot be reached
                        // through what it has seen; search on for another.
                        wanted.remove(&id);
                        seen_goal = None;
                        if wanted.is_empty() {
                            break 'episode;
                        }
                        continue 'episode;
                    }
                    let at_goal = view_points.iter().any(|v| {
                        let (dx, dz) = (v.x - pose.position.x, v.z - pose.position.z);
                        (dx * dx + dz * dz).sqrt() <= self.stop_radius
                    });
                    if at_goal {
                        walk.act(Action::Stop)?;
                        break 'episode;
                    }
                    let (dist, prev) = known.walks(&pose.position);
                    // The nearest seen view point by walking, else the seen floor
                    // nearest the object's view points (closer looks reveal more).
                    let target = view_points
                        .iter()
                        .filter_map(|v| known.cell_of(v).filter(|&k| dist[k].is_finite()))
                        .min_by(|&a, &b| dist[a].total_cmp(&dist[b]));
                    let target = match target {
                        Some(t) => t,
                        None => {
                            let Some(anchor) = view_points.first() else {
                                break;
                            };
                            match (0..dist.len()).filter(|&k| dist[k].is_finite()).min_by(
                                |&a, &b| {
                                    let d = |k: usize| {
                                        let c = known.centre(k, anchor.y);
                                        (c.x - anchor.x).powi(2) + (c.z - anchor.z).powi(2)
                                    };
                                    d(a).total_cmp(&d(b))
                                },
                            ) {
                                Some(t) => t,
                                None => break,
                            }
                        }
                    };
                    let path = trace(&prev, target);
                    let a = match steer(&known, &path, &pose, turn, tol) {
                        Some(a) => a,
                        // Within a step of the target but not yet where the goal
                        // is seen up close: step toward it.
                        None => toward(&pose, &known.centre(target, pose.position.y), turn, tol),
                    };
                    act(&mut walk, &mut known, a, &wanted)?;
                    stuck = if walk.collided { stuck + 1 } else { 0 };
                    if stuck > 8 {
                        break 'episode;
                    }
                }
            }
            break;
        }
        if !walk.done {
            walk.act(Action::Stop)?; // gave up
        }
        let metrics = walk.env.metrics().expect("running");
        let mut episode = episode.clone();
        episode.reference_replay = Some(walk.replay);
        Ok(ImitableRun {
            demonstration: Demonstration { episode, metrics },
            known: known.cells,
        })
    }

    /// The frontier to explore next: a seen floor cell with an unseen
    /// neighbour (every other cell), reachable over seen floor at least
    /// 0.75 m away, scored by `prior_weight` when the room it lies in is
    /// one the goal is usually in, minus its walking distance.
    fn frontier(
        &self,
        known: &KnownMap<'_>,
        dist: &[f32],
        exhausted: &[bool],
        preferred: &[RoomCategory],
        room_of: &dyn Fn(&Point3) -> Option<(u32, RoomCategory)>,
        y: f32,
    ) -> Option<usize> {
        let [cols, rows] = known.map.size;
        let cells = &known.cells;
        let mut best: Option<(f32, usize)> = None;
        for r in (1..rows.saturating_sub(1)).step_by(2) {
            for c in (1..cols.saturating_sub(1)).step_by(2) {
                let k = r * cols + c;
                if cells[k] != Known::Floor
                    || exhausted[k]
                    || !dist[k].is_finite()
                    || dist[k] < 0.75
                {
                    continue;
                }
                let open = [k - 1, k + 1, k - cols, k + cols]
                    .iter()
                    .any(|&n| cells[n] == Known::Unknown);
                if !open {
                    continue;
                }
                let bonus =
                    room_of(&known.centre(k, y)).map_or(0.0, |(_, category)| {
                        match preferred.iter().position(|&p| p == category) {
                            Some(0) => self.prior_weight,
                            Some(_) => self.prior_weight * 0.5,
                            None => 0.0,
                        }
                    });
                let s = bonus - dist[k];
                if best.is_none_or(|b| s > b.0) {
                    best = Some((s, k));
                }
            }
        }
        best.map(|b| b.1)
    }
}

/// The turns of a glance: toward the heading (a whole number of turns
/// away, at most half a turn round either way) whose view takes in the
/// most unseen cells beyond what the current view does; none when no
/// heading shows more.
fn glance(
    known: &KnownMap<'_>,
    pose: &AgentPose,
    fov: f32,
    range: f32,
    turn: f32,
    spins: usize,
) -> Vec<Action> {
    let here = known.unseen_in_view(&pose.position, pose.yaw, fov, range);
    let mut best = (here, 0i64);
    let half = (spins / 2) as i64;
    for j in 1..=half {
        for k in [j, -j] {
            let n = known.unseen_in_view(&pose.position, pose.yaw + k as f32 * turn, fov, range);
            if n > best.0 {
                best = (n, k);
            }
        }
    }
    let (action, count) = if best.1 > 0 {
        (Action::TurnLeft, best.1)
    } else {
        (Action::TurnRight, -best.1)
    };
    vec![action; count as usize]
}

/// Casts a view's rays from `p` facing `yaw` across `fov` out to `range`
/// over `map`'s grid, half a cell at a time, calling `visit(column, row,
/// index)` for each cell a ray passes; a ray ends where `visit` says false
/// or it leaves the grid.
fn cast_view(
    map: &TopDownMap,
    p: &Point3,
    yaw: f32,
    fov: f32,
    range: f32,
    mut visit: impl FnMut(usize, usize, usize) -> bool,
) {
    let step = map.cell * 0.5;
    let steps = (range / step).ceil() as usize;
    let rays = ((fov * range / step).ceil() as usize).max(2);
    for i in 0..=rays {
        let a = yaw - fov * 0.5 + fov * i as f32 / rays as f32;
        let (dx, dz) = (-libm::sinf(a), -libm::cosf(a));
        for s in 0..=steps {
            let t = s as f32 * step;
            let Some((c, r)) = map.cell_of(p.x + dx * t, p.z + dz * t) else {
                break;
            };
            if !visit(c, r, r * map.size[0] + c) {
                break;
            }
        }
    }
}

/// The cells from the start to `target` by `prev`.
fn trace(prev: &[usize], target: usize) -> Vec<usize> {
    let mut path = vec![target];
    let mut k = target;
    while prev[k] != usize::MAX {
        k = prev[k];
        path.push(k);
    }
    path.reverse();
    path
}

/// The action that follows `path`: toward the path cell about 0.5 m ahead
/// of the nearest one, turning first when it is more than half a turn off;
/// `None` at the path's end.
fn steer(
    known: &KnownMap<'_>,
    path: &[usize],
    pose: &AgentPose,
    turn: f32,
    tol: f32,
) -> Option<Action> {
    // Where on the path it is: the nearest path cell (it may have slid off).
    let p = pose.position;
    let d2 = |k: usize| {
        let c = known.centre(k, p.y);
        (c.x - p.x).powi(2) + (c.z - p.z).powi(2)
    };
    let at = (0..path.len()).min_by(|&a, &b| d2(path[a]).total_cmp(&d2(path[b])))?;
    // The end is within reach of a step: reached.
    if at + 1 >= path.len() || d2(path[path.len() - 1]) < 0.15 * 0.15 {
        return None;
    }
    // The farthest path cell up to 0.5 m on that it sees in a straight
    // line over seen floor (never a corner's far side).
    let ahead = ((0.5 / known.map.cell).round() as usize).max(1);
    let last = (at + ahead).min(path.len() - 1);
    let k = (at + 1..=last)
        .rev()
        .find(|&k| known.clear_line(&pose.position, &known.centre(path[k], pose.position.y)))
        .map_or(path[at + 1], |k| path[k]);
    Some(toward(pose, &known.centre(k, pose.position.y), turn, tol))
}

/// Forward when `goal` lies within half a turn of the heading, else the
/// turn toward it.
fn toward(pose: &AgentPose, goal: &Point3, turn: f32, tol: f32) -> Action {
    let want = libm::atan2f(-(goal.x - pose.position.x), -(goal.z - pose.position.z));
    let mut off = want - pose.yaw;
    while off > core::f32::consts::PI {
        off -= core::f32::consts::TAU;
    }
    while off < -core::f32::consts::PI {
        off += core::f32::consts::TAU;
    }
    if off > turn * tol {
        Action::TurnLeft
    } else if off < -turn * tol {
        Action::TurnRight
    } else {
        Action::MoveForward
    }
}

/// The episode being played and its replay.
struct Walk<'w, 'a> {
    env: &'w mut ObjectNavEnv<'a>,
    replay: Vec<ReplayStep>,
    done: bool,
    collided: bool,
}

impl Walk<'_, '_> {
    fn pose(&self) -> AgentPose {
        self.env.pose().expect("running")
    }

    fn act(&mut self, a: Action) -> Result<(), TaskError> {
        let r = step_recorded(self.env, a, &mut self.replay)?;
        self.done = r.done;
        self.collided = r.collided;
        Ok(())
    }
}
