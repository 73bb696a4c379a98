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
    /// (a glance, as people look into a room: a spin in every room costs 11
    /// turns a room where a glance costs a few).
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
    /// A full turn on the spot in every room.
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
    /// Seen to be floor at a height its view came from does not meet
    /// (the side of a flight of stairs): not walkable from there, and floor
    /// once seen from a surface it meets.
    Ledge,
}

/// The explorer's own map over the home's top-down grid: only cells it has
/// seen are known. The grid's navigability is read only when a cell comes
/// into view.
#[derive(Clone, Debug)]
pub struct KnownMap<'a> {
    map: &'a TopDownMap,
    cells: Vec<Known>,
    /// The cells bumps have blocked since they were last forgotten, each
    /// with what was known of it before.
    bumped: Vec<(usize, Known)>,
}

impl<'a> KnownMap<'a> {
    /// Nothing known over `map`'s grid.
    pub fn new(map: &'a TopDownMap) -> Self {
        KnownMap {
            map,
            cells: vec![Known::Unknown; map.navigable.len()],
            bumped: Vec::new(),
        }
    }

    /// What is known of each cell (indexed as the map's).
    pub fn cells(&self) -> &[Known] {
        &self.cells
    }

    /// Reveals what a view from `p` facing `yaw` shows: rays across `fov`
    /// out to `range`, each marking floor cells until the first cell that
    /// is not floor, which it marks blocked. Where the floor goes on in the
    /// storey above or below (a stairway between the map's layers), a ray
    /// follows it, and has seen that its own layer has no floor there.
    pub fn reveal(&mut self, p: &Point3, yaw: f32, fov: f32, range: f32) {
        let Some(here) = self.cell_of(p) else {
            return;
        };
        let map = self.map;
        for ray in view_rays(map, yaw, fov, range) {
            let mut k = here;
            for (dx, dz) in ray {
                let Some((c, r)) = map.cell_of(p.x + dx, p.z + dz) else {
                    break;
                };
                let (layer, _, _) = map.layer_column_row(k);
                let same = map.index(layer, c, r);
                let next = map.across(k, c, r);
                if next != same && self.cells[same] == Known::Unknown {
                    // Seen past: this layer has no floor here that meets.
                    self.cells[same] = if map.navigable[same] {
                        Known::Ledge
                    } else {
                        Known::Blocked
                    };
                }
                let from = k;
                k = next;
                if map.passable(from, k) {
                    if matches!(self.cells[k], Known::Unknown | Known::Ledge) {
                        self.cells[k] = Known::Floor;
                    }
                } else if map.navigable[k] {
                    if self.cells[k] == Known::Unknown {
                        self.cells[k] = Known::Ledge;
                    }
                    break;
                } else {
                    self.cells[k] = Known::Blocked;
                    break;
                }
            }
        }
    }

    /// How many cells not yet seen a view from `p` facing `yaw` could show:
    /// rays across `fov` out to `range` that pass unseen and seen-floor
    /// cells and stop at the first cell known to be blocked. It reads only
    /// what is known, never the home's map.
    pub fn unseen_in_view(&self, p: &Point3, yaw: f32, fov: f32, range: f32) -> usize {
        let Some(here) = self.cell_of(p) else {
            return 0;
        };
        let mut counted = BTreeSet::new();
        for ray in view_rays(self.map, yaw, fov, range) {
            let mut k = here;
            for (dx, dz) in ray {
                let Some(next) = self
                    .map
                    .cell_of(p.x + dx, p.z + dz)
                    .and_then(|(c, r)| self.known_step(k, c, r))
                else {
                    break;
                };
                k = next;
                match self.cells[k] {
                    Known::Blocked | Known::Ledge => break,
                    Known::Unknown => {
                        counted.insert(k);
                    }
                    Known::Floor => {}
                }
            }
        }
        counted.len()
    }

    /// Marks the cells the agent stands on as floor (it stands there).
    pub fn stand(&mut self, p: &Point3) {
        if let Some(k) = self.cell_of(p) {
            self.cells[k] = Known::Floor;
        }
    }

    /// Marks the cells `ahead` metres in front of `p` facing `yaw` as
    /// blocked (a bump).
    pub fn bump(&mut self, p: &Point3, yaw: f32, ahead: f32) {
        let (dx, dz) = (-libm::sinf(yaw), -libm::cosf(yaw));
        let (x, z) = (p.x + dx * ahead, p.z + dz * ahead);
        if let (Some(here), Some((c, r))) = (self.cell_of(p), self.map.cell_of(x, z)) {
            let (layer, _, _) = self.map.layer_column_row(here);
            let k = self.map.index(layer, c, r);
            if k != here {
                self.block(k);
            }
        }
    }

    /// Marks the cells within `radius` of `p` as blocked, but for the one
    /// `at` stands in (a step that went nowhere: what it walked into is
    /// about there).
    pub fn block_around(&mut self, p: &Point3, radius: f32, at: &Point3) {
        let Some(centre) = self.cell_of(p) else {
            return;
        };
        let here = self.cell_of(at);
        let n = (radius / self.map.cell).ceil() as i64;
        for dr in -n..=n {
            for dc in -n..=n {
                if dc * dc + dr * dr > n * n {
                    continue;
                }
                if let Some(k) = self.in_layer(centre, dc, dr)
                    && here != Some(k)
                {
                    self.block(k);
                }
            }
        }
    }

    /// Blocks cell `k` for a bump, noting what was known of it.
    fn block(&mut self, k: usize) {
        if self.cells[k] != Known::Blocked {
            self.bumped.push((k, self.cells[k]));
            self.cells[k] = Known::Blocked;
        }
    }

    /// Forgets what bumps have blocked since it last forgot (a wall seen
    /// stays a wall): the cells are known as they were before. Whether
    /// there was any.
    pub fn forget_bumps(&mut self) -> bool {
        let any = !self.bumped.is_empty();
        for (k, was) in self.bumped.drain(..).rev() {
            self.cells[k] = was;
        }
        any
    }

    /// Whether the straight line from `a` to `b` runs over seen floor only
    /// (followed from `a`'s cell, so up or down a seen stairway).
    fn clear_line(&self, a: &Point3, b: &Point3) -> bool {
        let (dx, dz) = (b.x - a.x, b.z - a.z);
        let n = ((dx * dx + dz * dz).sqrt() / (self.map.cell * 0.5)).ceil() as usize;
        let Some(mut k) = self.cell_of(a) else {
            return false;
        };
        (0..=n).all(|i| {
            let t = i as f32 / n.max(1) as f32;
            match self
                .map
                .cell_of(a.x + dx * t, a.z + dz * t)
                .and_then(|(c, r)| self.known_step(k, c, r))
            {
                Some(next) => {
                    k = next;
                    self.cells[k] == Known::Floor
                }
                None => false,
            }
        })
    }

    /// Marks the cells within `radius` of cell `k` (in its layer) in
    /// `exhausted`.
    fn exhaust(&self, exhausted: &mut [bool], k: usize, radius: f32) {
        let n = (radius / self.map.cell).ceil() as i64;
        for dr in -n..=n {
            for dc in -n..=n {
                if dc * dc + dr * dr <= n * n
                    && let Some(m) = self.in_layer(k, dc, dr)
                {
                    exhausted[m] = true;
                }
            }
        }
    }

    /// The cell under `p`: at its (x, z), the seen floor whose surface is
    /// nearest its height (within half a metre), else the cell of the
    /// layer its height is in.
    fn cell_of(&self, p: &Point3) -> Option<usize> {
        let (c, r) = self.map.cell_of(p.x, p.z)?;
        let band = self.map.index(self.map.layer_at_height(p.y), c, r);
        if self.map.floors.len() < 2 {
            return Some(band);
        }
        let (layer, _, _) = self.map.layer_column_row(band);
        let seen = core::iter::once(band)
            .chain(self.map.beside(layer, c, r))
            .filter(|&k| {
                self.cells[k] == Known::Floor && TopDownMap::surfaces_meet(self.map.heights[k], p.y)
            })
            .min_by(|&a, &b| {
                (self.map.heights[a] - p.y)
                    .abs()
                    .total_cmp(&(self.map.heights[b] - p.y).abs())
            });
        Some(seen.unwrap_or(band))
    }

    /// The cell `dc` columns and `dr` rows from `k` in its layer.
    fn in_layer(&self, k: usize, dc: i64, dr: i64) -> Option<usize> {
        let (layer, c, r) = self.map.layer_column_row(k);
        let (nc, nr) = (c as i64 + dc, r as i64 + dr);
        let [cols, rows] = self.map.size;
        (nc >= 0 && nr >= 0 && nc < cols as i64 && nr < rows as i64)
            .then(|| self.map.index(layer, nc as usize, nr as usize))
    }

    /// The cell `dc` columns and `dr` rows from `k`, as far as is known
    /// (see [`KnownMap::known_step`]); `None` off the map.
    fn neighbour(&self, k: usize, dc: i64, dr: i64) -> Option<usize> {
        let (_, c, r) = self.map.layer_column_row(k);
        let (nc, nr) = (c as i64 + dc, r as i64 + dr);
        let [cols, rows] = self.map.size;
        if nc < 0 || nr < 0 || nc >= cols as i64 || nr >= rows as i64 {
            return None;
        }
        self.known_step(k, nc as usize, nr as usize)
    }

    /// Cell (column, row) reached from `k` as far as is known: in `k`'s
    /// layer, unless only the layer above or below is known to have floor
    /// there that meets `k`'s (a seen stairway). `None` where the floor
    /// known there does not meet `k`'s (the side of a flight).
    fn known_step(&self, k: usize, c: usize, r: usize) -> Option<usize> {
        let map = self.map;
        let (layer, _, _) = map.layer_column_row(k);
        let same = map.index(layer, c, r);
        if map.floors.len() < 2 || self.cells[k] != Known::Floor {
            return Some(same);
        }
        // Heights are read of seen floor only; a cell it stood on off the
        // sampled grid has none, and meets anything.
        let meets = |a: usize, b: usize| {
            let (ha, hb) = (map.heights[a], map.heights[b]);
            !(ha.is_finite() && hb.is_finite()) || TopDownMap::surfaces_meet(ha, hb)
        };
        if self.cells[same] == Known::Floor && meets(k, same) {
            return Some(same);
        }
        let other = map
            .beside(layer, c, r)
            .find(|&j| self.cells[j] == Known::Floor && meets(k, j));
        match other {
            Some(j) => Some(j),
            None if self.cells[same] == Known::Floor => None,
            None => Some(same),
        }
    }

    /// Cell `k`'s centre, at its surface when it is seen floor on a map of
    /// several storeys (else at `y`).
    fn centre(&self, k: usize, y: f32) -> Point3 {
        let (x, z) = self.map.centre_xz(k);
        let y = if self.cells[k] == Known::Floor {
            self.map.height(k, y)
        } else {
            y
        };
        Point3::new(x, y, z)
    }

    /// Walking distances (metres) over seen floor from `from`'s cell, and
    /// each cell's predecessor on a shortest walk (8-connected, no corner
    /// cutting past cells not known to be floor; up and down seen
    /// stairways).
    fn walks(&self, from: &Point3) -> (Vec<f32>, Vec<usize>) {
        let n = self.cells.len();
        let mut dist = vec![f32::INFINITY; n];
        let mut prev = vec![usize::MAX; n];
        let Some(start) = self.cell_of(from) else {
            return (dist, prev);
        };
        let floor = |k: usize| self.cells[k] == Known::Floor;
        // Cells within 10 cm of anything but seen floor cost three times as
        // much: walks keep off walls and furniture, as people do, so that a
        // step's heading error does not run into them.
        let margin = ((0.1 / self.map.cell).ceil() as i64).max(1);
        // Each cell's answer is found once, when first reached (a cell is
        // reached from up to eight neighbours): 0 not yet known, 1 no, 2 yes.
        let mut edge = vec![0u8; n];
        let mut near_edge = |k: usize| {
            if edge[k] == 0 {
                let near = (-margin..=margin).any(|dr| {
                    (-margin..=margin).any(|dc| self.neighbour(k, dc, dr).is_none_or(|m| !floor(m)))
                });
                edge[k] = 1 + u8::from(near);
            }
            edge[k] == 2
        };
        dist[start] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(Node(0.0, start));
        let diag = core::f32::consts::SQRT_2 * self.map.cell;
        while let Some(Node(d, k)) = heap.pop() {
            if d > dist[k] {
                continue;
            }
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
                let Some(m) = self.neighbour(k, dc, dr) else {
                    continue;
                };
                if !floor(m) {
                    continue;
                }
                let step = if dc != 0 && dr != 0 {
                    // Both side cells must be floor: no squeezing past corners.
                    let sides = [self.neighbour(k, dc, 0), self.neighbour(k, 0, dr)];
                    if sides.iter().any(|s| s.is_none_or(|s| !floor(s))) {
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
        // After action `a` from `before` along `path`: a forward step that
        // hit something and moved it less than a centimetre leaves it
        // within its heading tolerance of the path, so the next step or
        // replan would walk into the same spot; it turns toward the
        // path's side. Some(what `act` saw) when it turned.
        let unstick = |walk: &mut Walk<'_, '_>,
                       known: &mut KnownMap<'_>,
                       path: &[usize],
                       before: &AgentPose,
                       a: Action,
                       wanted: &BTreeSet<u32>|
         -> Result<Option<Option<u32>>, TaskError> {
            if !walk.collided
                || walk.done
                || a != Action::MoveForward
                || moved(before, &walk.pose())
            {
                return Ok(None);
            }
            let side = turn_toward(known, path, before);
            act(walk, known, side, wanted).map(Some)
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
        // How often it has forgotten its bumps for want of a frontier.
        let mut forgiven = 0;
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
                        // Looked all round already. Bumps on a flight's
                        // narrow width or in a doorway can have closed the
                        // way on: it forgets them and tries again, twice.
                        if forgiven < 2 && known.forget_bumps() {
                            forgiven += 1;
                            spun_at = None;
                            continue 'search;
                        }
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
                        if let Some(seen) =
                            unstick(&mut walk, &mut known, &path, &here, a, &wanted)?
                        {
                            seen_goal = seen;
                            if seen_goal.is_some() || walk.done {
                                break 'search;
                            }
                        }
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
                    // View points on its own storey: one straight above or
                    // below is not near.
                    let level = |v: &&Point3| (v.y - pose.position.y).abs() < 1.0;
                    let d = view_points
                        .iter()
                        .filter(level)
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
                    let at_goal = view_points.iter().filter(level).any(|v| {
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
                            // On the view point's own storey first: seen
                            // floor straight above it is not near it.
                            let d = |k: usize| {
                                let c = known.centre(k, anchor.y);
                                let off = (c.x - anchor.x).powi(2) + (c.z - anchor.z).powi(2);
                                ((c.y - anchor.y).abs() >= 1.0, off)
                            };
                            match (0..dist.len()).filter(|&k| dist[k].is_finite()).min_by(
                                |&a, &b| {
                                    let (da, db) = (d(a), d(b));
                                    da.0.cmp(&db.0).then(da.1.total_cmp(&db.1))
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
                    unstick(&mut walk, &mut known, &path, &pose, a, &wanted)?;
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
        for layer in 0..known.map.floors.len() {
            for r in (1..rows.saturating_sub(1)).step_by(2) {
                for c in (1..cols.saturating_sub(1)).step_by(2) {
                    let k = known.map.index(layer, c, r);
                    if cells[k] != Known::Floor
                        || exhausted[k]
                        || !dist[k].is_finite()
                        || dist[k] < 0.75
                    {
                        continue;
                    }
                    let open = [(-1, 0), (1, 0), (0, -1), (0, 1)]
                        .iter()
                        .filter_map(|&(dc, dr)| known.neighbour(k, dc, dr))
                        .any(|n| cells[n] == Known::Unknown);
                    if !open {
                        continue;
                    }
                    let bonus = room_of(&known.centre(k, y)).map_or(0.0, |(_, category)| {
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

/// A view's rays across `fov` facing `yaw`, each the (x, z) offsets from
/// the eye of its samples half a cell apart out to `range`.
fn view_rays(
    map: &TopDownMap,
    yaw: f32,
    fov: f32,
    range: f32,
) -> impl Iterator<Item = impl Iterator<Item = (f32, f32)>> {
    let step = map.cell * 0.5;
    let steps = (range / step).ceil() as usize;
    let rays = ((fov * range / step).ceil() as usize).max(2);
    (0..=rays).map(move |i| {
        let a = yaw - fov * 0.5 + fov * i as f32 / rays as f32;
        let (dx, dz) = (-libm::sinf(a), -libm::cosf(a));
        (0..=steps).map(move |s| {
            let t = s as f32 * step;
            (dx * t, dz * t)
        })
    })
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
    let d2 = |k: usize| off_path(known, k, pose);
    let at = nearest_on_path(known, path, pose)?;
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

/// Whether `after` stands at least a centimetre (across) from `before`.
fn moved(before: &AgentPose, after: &AgentPose) -> bool {
    let (a, b) = (before.position, after.position);
    (b.x - a.x).hypot(b.z - a.z) >= 0.01
}

/// The squared distance across from `pose` to path cell `k`'s centre;
/// infinite for a cell more than a metre above or below (the same spot on
/// another storey).
fn off_path(known: &KnownMap<'_>, k: usize, pose: &AgentPose) -> f32 {
    let p = pose.position;
    let c = known.centre(k, p.y);
    if (c.y - p.y).abs() > 1.0 {
        return f32::INFINITY;
    }
    (c.x - p.x).powi(2) + (c.z - p.z).powi(2)
}

/// Where on `path` it is: the index of the path cell nearest `pose` (it
/// may have slid off); `None` for an empty path.
fn nearest_on_path(known: &KnownMap<'_>, path: &[usize], pose: &AgentPose) -> Option<usize> {
    let d2 = |k: usize| off_path(known, k, pose);
    (0..path.len()).min_by(|&a, &b| d2(path[a]).total_cmp(&d2(path[b])))
}

/// The turn toward the side on which `path` goes on from its cell nearest
/// `pose` (left when straight ahead or at its end).
fn turn_toward(known: &KnownMap<'_>, path: &[usize], pose: &AgentPose) -> Action {
    let at = nearest_on_path(known, path, pose);
    let Some(&next) = at.and_then(|at| path.get(at + 1)) else {
        return Action::TurnLeft;
    };
    // Any heading error at all turns (a tolerance of zero).
    match toward(pose, &known.centre(next, pose.position.y), 1.0, 0.0) {
        Action::TurnRight => Action::TurnRight,
        _ => Action::TurnLeft,
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// An open 10 × 10 grid of 0.1 m cells at floor height 0.
    fn open_map() -> TopDownMap {
        TopDownMap {
            cell: 0.1,
            origin: [0.0, 0.0],
            size: [10, 10],
            navigable: vec![true; 100],
            navigable_cells: 100,
            floors: vec![0.0],
            heights: Vec::new(),
        }
    }

    #[test]
    fn a_step_that_went_nowhere_turns_toward_the_paths_side() {
        let map = open_map();
        let known = KnownMap::new(&map);
        let cell = |c: usize, r: usize| r * 10 + c;
        // Facing -Z (yaw 0) at the centre of cell (5, 5): -X is on its left.
        let pose = AgentPose {
            position: Point3::new(0.55, 0.0, 0.55),
            yaw: 0.0,
            tilt: 0.0,
        };
        let left = [cell(5, 5), cell(4, 4), cell(3, 3)];
        let right = [cell(5, 5), cell(6, 4), cell(7, 3)];
        assert_eq!(turn_toward(&known, &left, &pose), Action::TurnLeft);
        assert_eq!(turn_toward(&known, &right, &pose), Action::TurnRight);
        // At the path's end, or with no path, it still turns.
        assert_eq!(turn_toward(&known, &[cell(5, 5)], &pose), Action::TurnLeft);
        assert_eq!(turn_toward(&known, &[], &pose), Action::TurnLeft);
        // Behind it, to its right: the short way round.
        let behind_right = [cell(5, 5), cell(6, 6)];
        assert_eq!(turn_toward(&known, &behind_right, &pose), Action::TurnRight);
    }

    #[test]
    fn forgetting_bumps_restores_what_was_known_and_keeps_seen_walls() {
        let mut map = open_map();
        // A wall across row 2.
        for c in 0..10 {
            map.navigable[20 + c] = false;
        }
        let mut known = KnownMap::new(&map);
        let at = Point3::new(0.55, 0.0, 0.55);
        // Facing -Z: it sees floor up to the wall.
        known.reveal(&at, 0.0, 1.5, 1.0);
        let before = known.cells().to_vec();
        assert_eq!(before[20 + 5], Known::Blocked, "the wall is seen");
        assert_eq!(before[40 + 5], Known::Floor);
        known.bump(&at, 0.0, 0.1);
        known.block_around(&Point3::new(0.55, 0.0, 0.35), 0.1, &at);
        assert_eq!(known.cells()[40 + 5], Known::Blocked, "bumped");
        assert_ne!(known.cells(), &before[..]);
        assert!(known.forget_bumps());
        assert_eq!(known.cells(), &before[..]);
        assert!(!known.forget_bumps(), "nothing left to forget");
    }

    #[test]
    fn moved_counts_a_centimetre_across_not_up() {
        let at = |x: f32, y: f32| AgentPose {
            position: Point3::new(x, y, 0.0),
            yaw: 0.0,
            tilt: 0.0,
        };
        assert!(!moved(&at(0.0, 0.0), &at(0.009, 0.0)));
        assert!(!moved(&at(0.0, 0.0), &at(0.0, 0.3)));
        assert!(moved(&at(0.0, 0.0), &at(0.011, 0.0)));
    }
}
