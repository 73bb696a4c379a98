//! `PickPlaceExplorer`: a scripted, human-like Pick-and-Place demonstrator
//! that stands in for people in automated runs, the counterpart of the
//! ObjectNav [`Explorer`](crate::Explorer).
//!
//! It does what the paper's people did, qualitatively: it searches for the
//! object using only what it has seen (a look around on entering a room
//! barely seen, then the frontier of its own fog of war nearest in steps,
//! or a flight of stairs it has seen to a storey it has not stood on; a
//! full turn where nothing open is in view; once the whole house is
//! searched without a sighting, the search again with a shorter range),
//! walks to it once it shows up in its semantic camera and picks it up,
//! often steps back with
//! MOVE_BACKWARD (people backtracked instead of turning round), searches
//! for the receptacle the same way (remembering it if it was seen on the
//! way), places the object on it, waits for it to settle and stops; now and
//! then it stands idle for a few NO_OP ticks, as people did while deciding
//! where to go. It knows the navmesh (people know how to walk) and the
//! semantic sensor (people recognise a mug), not where the object or the
//! receptacle are until it has seen them. The paper's objects are not at
//! semantically meaningful places, so no room prior guides the search.

use homeseek_geometry::InstanceId;
use homeseek_geometry::math::Point3;
use homeseek_nav::{FollowerAction, GreedyGeodesicFollower};
use homeseek_physics::PointerOutcome;

use crate::action::Action;
use crate::behavior::SightCoverage;
use crate::env::{Env, SceneContext, SensorConfig};
use crate::error::TaskError;
use crate::frontier::{Storeys, best_frontier};
use crate::measures::{Measure, StepInfo};
use crate::pickplace::demo::{Act, grab, release_on};
use crate::pickplace::{PickPlaceDemonstration, PickPlaceEnv, PickPlaceEpisode, PickPlaceStep};
use crate::schema::ReplayStep;

/// The Pick-and-Place explorer's settings.
///
/// ```
/// use homeseek_geometry::procgen::{HomeParams, generate_home};
/// use homeseek_tasks::*;
///
/// let mut blind = TaskConfig::pickplace();
/// blind.sensor.rgb = false;
/// blind.sensor.depth = false;
/// let ctx = SceneContext::new(generate_home(&HomeParams::default(), 4)?, &blind)?;
/// let params = PickPlaceGenParams { randomize_object: true, ..PickPlaceGenParams::default() };
/// let mut rng = rand_pcg::Pcg64Mcg::new(1);
/// let d = pickplace_dataset(&ctx.scene, &ctx.nav, "homeseek/h.glb", 1, &params, &mut rng)?;
/// let mut env = PickPlaceEnv::new(&ctx, blind)?;
/// let demo = PickPlaceExplorer::default().demonstrate(&mut env, &d.episodes[0])?;
/// let replay = demo.episode.reference_replay.as_ref().unwrap();
/// assert_eq!(replay.len() as u32, demo.metrics.steps + 1); // the start, then one step per action
/// assert_eq!(replay.last().unwrap().action, "STOP");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PickPlaceExplorer {
    /// Semantic camera used to spot the object and the receptacle (96 × 72,
    /// the task's HFOV).
    pub spot_size: [u32; 2],
    /// Pixels of an instance needed to count it as seen (2: the objects are
    /// small).
    pub spot_pixels: usize,
    /// Farthest an instance is recognised (4 m).
    pub spot_range: f32,
    /// How far its own fog of war counts a cell as searched (3 m: a mug
    /// farther away is a pixel or two, so a floor seen from there has not
    /// been searched).
    pub searched_range: f32,
    /// A room is looked around in on entering only when less than this
    /// share of its floor has been searched (0.15: a room glimpsed on the
    /// way in has been looked at; a full turn of 5° steps costs 72).
    pub look_around_below: f32,
    /// A look around ends once this share of the room's floor has been
    /// searched (0.8), or after a full turn.
    pub looked_around: f32,
    /// When no frontier is left and the target has not been seen, the
    /// search starts over once with its fog of war reset and this shorter
    /// range (1.5 m), as people walk the house again looking closer.
    pub rescan_range: f32,
    /// Steps toward one frontier before choosing again (60).
    pub replan_every: u32,
    /// How near a frontier once reached (and left unseen past) another
    /// must be to be given up with it (1 m).
    pub cleared_radius: f32,
    /// Chance of stepping back after a grab (0.6).
    pub backtrack_chance: f32,
    /// MOVE_BACKWARD steps of a backtrack, `lo..=hi` (2 to 6).
    pub backtrack_steps: [u32; 2],
    /// Chance of pausing (NO_OPs) before a new frontier (0.25).
    pub pause_chance: f32,
    /// NO_OP ticks of a pause, `lo..=hi` (2 to 8).
    pub pause_ticks: [u32; 2],
    /// Seed of its choices (mixed with the episode's id, so each episode has
    /// its own and the demonstrations do not depend on their order).
    pub seed: u64,
}

impl Default for PickPlaceExplorer {
    fn default() -> Self {
        PickPlaceExplorer {
            spot_size: [96, 72],
            spot_pixels: 2,
            spot_range: 4.0,
            searched_range: 3.0,
            look_around_below: 0.15,
            looked_around: 0.8,
            rescan_range: 1.5,
            replan_every: 60,
            cleared_radius: 0.5,
            backtrack_chance: 0.6,
            backtrack_steps: [2, 6],
            pause_chance: 0.25,
            pause_ticks: [2, 8],
            seed: 0,
        }
    }
}

/// A small deterministic stream of choices (SplitMix64).
struct Choices(u64);

impl Choices {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn chance(&mut self, p: f32) -> bool {
        ((self.next() >> 40) as f32 / (1u64 << 24) as f32) < p
    }
    fn between(&mut self, [lo, hi]: [u32; 2]) -> u32 {
        lo + (self.next() % u64::from(hi.saturating_sub(lo) + 1)) as u32
    }
}

/// What the explorer knows: the cells it has seen, the storeys it has
/// stood on and the two instances' last sightings.
struct Knowledge<'a> {
    sight: SightCoverage<'a>,
    storeys: Storeys,
    /// Frontiers walked to whose far side stays out of view from there
    /// (behind a corner the fog of war cannot see round): given up, so the
    /// search does not swing back and forth between two of them.
    cleared: Vec<Point3>,
    object: InstanceId,
    receptacle: InstanceId,
    seen_object: bool,
    seen_receptacle: bool,
    spot: SensorConfig,
    spot_pixels: usize,
    spot_range: f32,
}

impl Knowledge<'_> {
    /// Updates the fog of war and looks for both instances from where the
    /// agent is now.
    fn look(&mut self, env: &PickPlaceEnv<'_>) -> Result<(), TaskError> {
        let Some(pose) = env.pose() else {
            return Ok(());
        };
        self.sight
            .update(&StepInfo::at_rest(pose.position, pose.yaw));
        self.storeys.stand(&env.context().map, &pose.position);
        let obs = env.observations_with(&self.spot)?;
        let (Some(ids), Some(depth)) = (obs.semantic.as_ref(), obs.depth.as_ref()) else {
            return Ok(());
        };
        let (mut o, mut r) = (0, 0);
        for (id, d) in ids.iter().zip(depth) {
            if *d <= 0.0 || *d > self.spot_range {
                continue;
            }
            if *id == self.object.get() {
                o += 1;
            } else if *id == self.receptacle.get() {
                r += 1;
            }
        }
        self.seen_object |= o >= self.spot_pixels;
        self.seen_receptacle |= r >= self.spot_pixels;
        Ok(())
    }

    fn seen(&self, target: InstanceId) -> bool {
        if target == self.object {
            self.seen_object
        } else {
            self.seen_receptacle
        }
    }
}

/// How a phase ended.
enum Phase {
    /// The target is in sight (or the action succeeded).
    Done,
    /// Nothing left to explore, or the action failed: give up.
    GaveUp,
    /// The step limit ran out.
    OutOfSteps,
}

impl PickPlaceExplorer {
    /// Runs one episode and returns it with its `reference_replay` and
    /// measures. Unlike the shortest-path demonstrator it may fail (it gives
    /// up when nothing is left to explore, or runs out of steps): the
    /// demonstration then says so in its measures, as a person's would.
    pub fn demonstrate(
        &self,
        env: &mut PickPlaceEnv<'_>,
        episode: &PickPlaceEpisode,
    ) -> Result<PickPlaceDemonstration, TaskError> {
        env.reset(episode)?;
        let ctx: &SceneContext = env.context();
        let mut choices = Choices(
            self.seed
                ^ fnv(episode.scene_id.as_bytes()).rotate_left(17)
                ^ fnv(episode.episode_id.as_bytes()),
        );
        let mut spot = env.config().sensor;
        (spot.width, spot.height) = (self.spot_size[0], self.spot_size[1]);
        (spot.rgb, spot.depth, spot.semantic) = (false, true, true);
        spot.normalize_depth = false;
        let object = episode.object()?.object_id;
        let receptacle = episode.receptacle()?.object_id;
        let mut sight = SightCoverage::new(&ctx.map);
        sight.range = self.searched_range;
        let mut know = Knowledge {
            sight,
            storeys: Storeys::new(ctx)?,
            cleared: Vec::new(),
            object,
            receptacle,
            seen_object: false,
            seen_receptacle: false,
            spot,
            spot_pixels: self.spot_pixels,
            spot_range: self.spot_range,
        };
        let start = env.pose().expect("running");
        know.sight
            .reset(&StepInfo::at_rest(start.position, start.yaw));
        know.storeys.stand(&ctx.map, &start.position);
        know.look(env)?;
        let mut replay = vec![env.record(Action::Stop).expect("running")];
        let know = core::cell::RefCell::new(know);
        let mut act = |env: &mut PickPlaceEnv<'_>, a: Action, replay: &mut Vec<ReplayStep>| {
            let r = env.step(a)?;
            let mut s = env.record(a).expect("running");
            s.collision = Some(r.collided);
            replay.push(s);
            if !r.done {
                know.borrow_mut().look(env)?;
            }
            Ok::<PickPlaceStep, TaskError>(r)
        };

        let mut visited_rooms = Vec::new();
        let mut outcome = self.search(
            env,
            object,
            &know,
            &mut visited_rooms,
            &mut choices,
            &mut replay,
            &mut act,
        )?;
        if matches!(outcome, Phase::Done) {
            outcome = self.attempt(
                env,
                |env, replay, act| grab(env, object, replay, act),
                &mut replay,
                &mut act,
                true,
            )?;
        }
        if matches!(outcome, Phase::Done) && choices.chance(self.backtrack_chance) {
            for _ in 0..choices.between(self.backtrack_steps) {
                if env.done() {
                    break;
                }
                act(env, Action::MoveBackward, &mut replay)?;
            }
        }
        if matches!(outcome, Phase::Done) {
            outcome = self.search(
                env,
                receptacle,
                &know,
                &mut visited_rooms,
                &mut choices,
                &mut replay,
                &mut act,
            )?;
        }
        if matches!(outcome, Phase::Done) {
            outcome = self.attempt(
                env,
                |env, replay, act| release_on(env, receptacle, replay, act),
                &mut replay,
                &mut act,
                false,
            )?;
        }
        if matches!(outcome, Phase::Done) {
            for _ in 0..10 {
                if env.done() {
                    break;
                }
                act(env, Action::NoOp, &mut replay)?;
            }
        }
        if !env.done() {
            act(env, Action::Stop, &mut replay)?;
        }
        let metrics = env.metrics().expect("running");
        let mut episode = episode.clone();
        episode.reference_replay = Some(replay);
        Ok(PickPlaceDemonstration { episode, metrics })
    }

    /// Runs a grab or a release (the shortest-path demonstrator's approach
    /// and aim, now that the target is known); a step limit that runs out on
    /// the way ends the phase instead of failing the demonstration.
    fn attempt(
        &self,
        env: &mut PickPlaceEnv<'_>,
        f: impl FnOnce(
            &mut PickPlaceEnv<'_>,
            &mut Vec<ReplayStep>,
            &mut Act<'_>,
        ) -> Result<Option<PointerOutcome>, TaskError>,
        replay: &mut Vec<ReplayStep>,
        act: &mut Act<'_>,
        grabbing: bool,
    ) -> Result<Phase, TaskError> {
        match f(env, replay, act) {
            Ok(Some(PointerOutcome::Grabbed { .. })) if grabbing => Ok(Phase::Done),
            Ok(Some(PointerOutcome::Released { .. })) if !grabbing => Ok(Phase::Done),
            Ok(_) => Ok(Phase::GaveUp),
            Err(_) if env.done() => Ok(Phase::OutOfSteps),
            Err(e) => Err(e),
        }
    }

    /// Explores until `target` has been seen: a look around (5° turns) on
    /// entering a room barely searched yet, then the frontier of the fog
    /// of war nearest in steps (or the floor past a seen flight of stairs
    /// to a storey not yet stood on, when nearer), replanned every
    /// `replan_every` steps or on entering a new room; a pause now and
    /// then before a new frontier.
    #[allow(clippy::too_many_arguments)]
    fn search(
        &self,
        env: &mut PickPlaceEnv<'_>,
        target: InstanceId,
        know: &core::cell::RefCell<Knowledge<'_>>,
        visited_rooms: &mut Vec<Option<u32>>,
        choices: &mut Choices,
        replay: &mut Vec<ReplayStep>,
        act: &mut Act<'_>,
    ) -> Result<Phase, TaskError> {
        let ctx = env.context();
        let nav = &ctx.nav;
        let config = env.config().clone();
        let turn = config.turn_deg.to_radians();
        let spins = ((core::f32::consts::TAU / turn).round() as usize).max(1);
        let room_of = |env: &PickPlaceEnv<'_>| {
            let p = env.pose().expect("running").position;
            ctx.scene
                .room_at(&Point3::new(p.x, p.y + 0.1, p.z))
                .map(|r| r.id)
        };
        let mut follower = GreedyGeodesicFollower::with_goal_radius(0.5);
        follower.forward = config.forward_step;
        follower.turn = turn;
        follower.sliding = config.allow_sliding;
        // Where the last full turn in place was made: a dead end (a wall
        // ahead, nothing open in view) is first looked around from.
        let mut turned_at: Option<Point3> = None;
        'search: loop {
            if know.borrow().seen(target) {
                return Ok(Phase::Done);
            }
            if env.done() {
                return Ok(Phase::OutOfSteps);
            }
            let room = room_of(env);
            if !visited_rooms.contains(&room) {
                visited_rooms.push(room);
            }
            let searched = room.map_or(1.0, |id| searched_share(ctx, &know.borrow().sight, id));
            if searched < self.look_around_below {
                turned_at = Some(env.pose().expect("running").position);
                let seen_room = |i: usize| {
                    // Round until the room has been seen, not always a full turn.
                    i.is_multiple_of(6)
                        && room.is_some_and(|id| {
                            searched_share(ctx, &know.borrow().sight, id) >= self.looked_around
                        })
                };
                if let Some(end) = turn_round(env, know, target, spins, replay, act, seen_room)? {
                    return Ok(end);
                }
            }
            let pose = env.pose().expect("running");
            let here = nav.geodesic_field(&[pose.position])?;
            let frontier = {
                let k = know.borrow();
                // The nearest in steps: walking there and turning to it
                // (5° turns make what is behind dear).
                let (hx, hz) = (-libm::sinf(pose.yaw), -libm::cosf(pose.yaw));
                best_frontier(ctx, &k.sight, &pose.position, &here, |p, d| {
                    if k.cleared
                        .iter()
                        .any(|c| (c - p).norm() < self.cleared_radius)
                    {
                        return f32::NEG_INFINITY;
                    }
                    let (dx, dz) = (p.x - pose.position.x, p.z - pose.position.z);
                    let cos = (dx * hx + dz * hz) / dx.hypot(dz).max(1e-6);
                    -(d / config.forward_step + libm::acosf(cos.clamp(-1.0, 1.0)) / turn)
                })?
            };
            let stairs = {
                let k = know.borrow();
                k.storeys.unexplored_end(&k.sight, &pose.position)
            };
            // A seen flight to a storey not yet stood on is explored as a
            // frontier is: the nearer of the two first.
            let (goal, to_stairs) = match (frontier, stairs) {
                (Some(f), Some((s, _))) if here.distance(&s)? < here.distance(&f)? => (s, true),
                (Some(f), _) => (f, false),
                (None, Some((s, _))) => (s, true),
                (None, None) => {
                    let p = pose.position;
                    if turned_at.is_none_or(|t| (t - p).norm() > self.cleared_radius) {
                        // Nothing open in view from here: look round first.
                        turned_at = Some(p);
                        if let Some(end) =
                            turn_round(env, know, target, spins, replay, act, |_| false)?
                        {
                            return Ok(end);
                        }
                        continue 'search;
                    }
                    let mut k = know.borrow_mut();
                    if k.sight.range <= self.rescan_range {
                        return Ok(Phase::GaveUp);
                    }
                    // Searched everywhere at the first range: again, closer.
                    k.sight.range = self.rescan_range;
                    k.sight.reset(&StepInfo::at_rest(p, pose.yaw));
                    k.cleared.clear();
                    visited_rooms.clear();
                    turned_at = None;
                    continue 'search;
                }
            };
            // Off the last step and onto the floor beyond it.
            follower.goal_radius = if to_stairs { 0.2 } else { 0.5 };
            if choices.chance(self.pause_chance) {
                for _ in 0..choices.between(self.pause_ticks) {
                    if env.done() {
                        return Ok(Phase::OutOfSteps);
                    }
                    act(env, Action::NoOp, replay)?;
                }
            }
            let field = nav.geodesic_field(&[goal])?;
            follower.reset();
            for _ in 0..self.replan_every {
                if env.done() {
                    return Ok(Phase::OutOfSteps);
                }
                let p = env.pose().expect("running");
                let a = match follower.next_action(nav, &field, &p.position, p.yaw) {
                    Ok(FollowerAction::Stop) | Err(_) => {
                        let mut k = know.borrow_mut();
                        match stairs {
                            Some((_, storey)) if to_stairs => k.storeys.arrive(storey),
                            // Reached, and the view from here did not clear it.
                            _ => k.cleared.push(goal),
                        }
                        break;
                    }
                    Ok(FollowerAction::MoveForward) => Action::MoveForward,
                    Ok(FollowerAction::TurnLeft) => Action::TurnLeft,
                    Ok(FollowerAction::TurnRight) => Action::TurnRight,
                };
                act(env, a, replay)?;
                if know.borrow().seen(target) {
                    return Ok(Phase::Done);
                }
                if !visited_rooms.contains(&room_of(env)) {
                    continue 'search;
                }
            }
        }
    }
}

/// Turns left in place for up to a full turn (`spins` 5° steps), until
/// `target` is seen (`Done`), the steps run out (`OutOfSteps`) or `enough`
/// says so after turn `i` (`None`, as after a whole turn).
fn turn_round(
    env: &mut PickPlaceEnv<'_>,
    know: &core::cell::RefCell<Knowledge<'_>>,
    target: InstanceId,
    spins: usize,
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
    enough: impl Fn(usize) -> bool,
) -> Result<Option<Phase>, TaskError> {
    for i in 1..spins {
        if env.done() {
            return Ok(Some(Phase::OutOfSteps));
        }
        act(env, Action::TurnLeft, replay)?;
        if know.borrow().seen(target) {
            return Ok(Some(Phase::Done));
        }
        if enough(i) {
            break;
        }
    }
    Ok(None)
}

/// The share of a room's navigable cells the fog of war has uncovered.
fn searched_share(ctx: &SceneContext, sight: &SightCoverage<'_>, room: u32) -> f32 {
    let map = &ctx.map;
    let Some(r) = ctx.scene.rooms.iter().find(|r| r.id == room) else {
        return 1.0;
    };
    let seen = sight.seen();
    let (mut n, mut k) = (0usize, 0usize);
    for (i, (&nav, &s)) in map.navigable.iter().zip(seen).enumerate() {
        if !nav {
            continue;
        }
        let (x, z) = map.centre_xz(i);
        // The room's own storey: a cell's surface within its height.
        let y = map.height(i, r.aabb.min.y);
        if x >= r.aabb.min.x
            && x <= r.aabb.max.x
            && z >= r.aabb.min.z
            && z <= r.aabb.max.z
            && y >= r.aabb.min.y - 0.5
            && y <= r.aabb.max.y
        {
            n += 1;
            k += usize::from(s);
        }
    }
    if n == 0 { 1.0 } else { k as f32 / n as f32 }
}

/// FNV-1a of bytes.
fn fnv(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}
