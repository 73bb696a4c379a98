//! `Explorer`: a scripted, human-like ObjectNav searcher that stands in for
//! people in automated runs.
//!
//! It behaves as the paper's human demonstrators do, qualitatively: it looks
//! around when it enters a room (a panoramic turn), explores frontiers of
//! what it has seen, preferring rooms where the goal category usually is
//! (semantic priors), and once the goal shows up in its semantic camera it
//! beelines to it and stops. It knows the navmesh (people know how to walk)
//! and the semantic sensor (people recognise a chair), but not where the
//! goals are until it sees one.

use std::collections::BTreeSet;

use homeseek_geometry::math::Point3;
use homeseek_geometry::{ObjectCategory, RoomCategory};
use homeseek_nav::{FollowerAction, GeodesicField, GreedyGeodesicFollower};
use homeseek_render::{Camera, Rasterizer};

use crate::action::Action;
use crate::behavior::SightCoverage;
use crate::env::Env;
use crate::error::TaskError;
use crate::measures::{Measure, StepInfo};
use crate::objectnav::{Demonstration, ObjectNavEnv, ObjectNavEpisode};
use crate::schema::{AgentStateRecord, ReplayStep};

/// The rooms where a category is usually found, most likely first.
pub fn room_prior(category: ObjectCategory) -> &'static [RoomCategory] {
    use ObjectCategory as C;
    use RoomCategory as R;
    match category {
        C::Bed | C::ChestOfDrawers | C::Clothes => &[R::Bedroom],
        C::Toilet | C::Shower | C::Bathtub | C::Towel => &[R::Bathroom],
        C::Sink => &[R::Bathroom, R::Kitchen],
        C::Counter | C::Stool => &[R::Kitchen],
        C::Sofa | C::Cushion | C::TvMonitor | C::Fireplace | C::Seating => &[R::LivingRoom],
        C::Plant | C::Picture => &[R::LivingRoom, R::Hallway],
        C::Table | C::Chair => &[R::DiningRoom, R::Kitchen, R::Office],
        C::GymEquipment => &[R::Office, R::LivingRoom],
        C::Cabinet => &[R::Kitchen, R::Bathroom, R::Office],
        _ => &[],
    }
}

/// The explorer's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Explorer {
    /// Semantic camera used to spot the goal (64 × 48, the task's HFOV).
    pub spot_size: [u32; 2],
    /// Goal pixels needed to count it as seen (6).
    pub spot_pixels: usize,
    /// Farthest a goal is recognised (4 m).
    pub spot_range: f32,
    /// Weight of a preferred room against walking distance (3 m of detour).
    pub prior_weight: f32,
    /// Steps toward one frontier before choosing again (24).
    pub replan_every: u32,
}

impl Default for Explorer {
    fn default() -> Self {
        Explorer {
            spot_size: [64, 48],
            spot_pixels: 6,
            spot_range: 4.0,
            prior_weight: 3.0,
            replan_every: 24,
        }
    }
}

struct Walk<'w, 'a> {
    env: &'w mut ObjectNavEnv<'a>,
    replay: Vec<ReplayStep>,
    last: Option<crate::objectnav::StepResult>,
}

impl Walk<'_, '_> {
    fn act(&mut self, a: Action) -> Result<bool, TaskError> {
        let r = self.env.step(a)?;
        let pose = self.env.pose().expect("running");
        self.replay.push(ReplayStep {
            action: a.name().into(),
            agent_state: Some(AgentStateRecord::new(&pose.position, &pose.rotation())),
            object_states: None,
            collision: Some(r.collided),
            extra: Default::default(),
        });
        let done = r.done;
        self.last = Some(r);
        Ok(done)
    }
}

/// How a scripted searcher recognises a goal: its semantic camera's size,
/// the goal pixels needed and the farthest it recognises one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Sighting {
    pub(crate) size: [u32; 2],
    pub(crate) pixels: usize,
    pub(crate) range: f32,
}

/// The goal instance a semantic camera at `pose` shows best (the most
/// pixels within range, at least `pixels` of them; ties to the lower id),
/// or `None`.
pub(crate) fn spot_goal(
    raster: &Rasterizer<'_>,
    config: &crate::env::TaskConfig,
    pose: &crate::env::AgentPose,
    sighting: &Sighting,
    goal_ids: &BTreeSet<u32>,
) -> Result<Option<u32>, TaskError> {
    let s = &config.sensor;
    let cam = Camera::from_agent(
        sighting.size[0],
        sighting.size[1],
        s.hfov_deg,
        s.camera_base(pose),
        pose.yaw,
        pose.tilt,
        s.sensor_height,
    )?;
    let frame = raster.render(&cam);
    let mut counts: std::collections::BTreeMap<u32, usize> = Default::default();
    for (id, d) in frame.semantic.iter().zip(&frame.depth) {
        if goal_ids.contains(id) && *d > 0.0 && *d <= sighting.range {
            *counts.entry(*id).or_default() += 1;
        }
    }
    Ok(counts
        .into_iter()
        .filter(|(_, n)| *n >= sighting.pixels)
        .max_by_key(|(id, n)| (*n, u32::MAX - id))
        .map(|(id, _)| id))
}

impl Explorer {
    /// How it recognises a goal.
    pub(crate) fn sighting(&self) -> Sighting {
        Sighting {
            size: self.spot_size,
            pixels: self.spot_pixels,
            range: self.spot_range,
        }
    }

    /// Runs one episode and returns it with its `reference_replay` and measures.
    pub fn demonstrate(
        &self,
        env: &mut ObjectNavEnv<'_>,
        episode: &ObjectNavEpisode,
    ) -> Result<Demonstration, TaskError> {
        env.reset(episode)?;
        let ctx = env.context();
        let nav = &ctx.nav;
        let (category, _) = crate::objectnav::ObjectNavDataset::default()
            .category_of(episode, &env.config().categories)?;
        let goal_ids: BTreeSet<u32> = episode.goals.iter().map(|g| g.object_id.get()).collect();
        let preferred = room_prior(category);
        let config = env.config().clone();
        let raster = Rasterizer::new(&ctx.scene.mesh);
        let mut sight = SightCoverage::new(&ctx.map);
        let start = env.pose().expect("running");
        let info = StepInfo::at_rest;
        sight.reset(&info(start.position, start.yaw));
        let first = AgentStateRecord::new(&start.position, &start.rotation());
        let mut walk = Walk {
            env,
            replay: vec![ReplayStep {
                action: "STOP".into(),
                agent_state: Some(first),
                object_states: None,
                collision: None,
                extra: Default::default(),
            }],
            last: None,
        };
        let mut looked: BTreeSet<Option<u32>> = BTreeSet::new();
        let sighting = self.sighting();
        let spot = |walk: &Walk<'_, '_>| -> Result<Option<u32>, TaskError> {
            let pose = walk.env.pose().expect("running");
            spot_goal(&raster, &config, &pose, &sighting, &goal_ids)
        };
        // One action, then update the fog of war and look for the goal; true
        // when the episode ended or the goal came into view.
        let step_and_look = |walk: &mut Walk<'_, '_>,
                             a: Action,
                             sight: &mut SightCoverage<'_>,
                             seen: &mut Option<u32>|
         -> Result<bool, TaskError> {
            if walk.act(a)? {
                return Ok(true);
            }
            let p = walk.env.pose().expect("running");
            sight.update(&info(p.position, p.yaw));
            *seen = spot(walk)?;
            Ok(seen.is_some())
        };
        let turn = config.turn_deg.to_radians();
        let spins = ((core::f32::consts::TAU / turn).round() as usize).max(1);
        let mut seen_goal = spot(&walk)?;
        let mut follower = GreedyGeodesicFollower::with_goal_radius(0.5);
        follower.forward = config.forward_step;
        follower.turn = turn;
        follower.sliding = config.allow_sliding;
        'search: while seen_goal.is_none() {
            // Entering a room: look around once.
            let pose = walk.env.pose().expect("running");
            let room = ctx
                .scene
                .room_at(&Point3::new(
                    pose.position.x,
                    pose.position.y + 0.1,
                    pose.position.z,
                ))
                .map(|r| r.id);
            if looked.insert(room) {
                for _ in 1..spins {
                    if step_and_look(&mut walk, Action::TurnLeft, &mut sight, &mut seen_goal)? {
                        break 'search;
                    }
                }
            }
            // Choose a frontier: seen navigable cells next to unseen ones.
            let Some(target) = self.frontier(ctx, &sight, &pose.position, preferred)? else {
                break; // nothing left to explore
            };
            let field = nav.geodesic_field(&[target])?;
            follower.reset();
            for _ in 0..self.replan_every {
                let p = walk.env.pose().expect("running");
                let a = match follower.next_action(nav, &field, &p.position, p.yaw) {
                    Ok(FollowerAction::Stop) | Err(_) => break,
                    Ok(FollowerAction::MoveForward) => Action::MoveForward,
                    Ok(FollowerAction::TurnLeft) => Action::TurnLeft,
                    Ok(FollowerAction::TurnRight) => Action::TurnRight,
                };
                if step_and_look(&mut walk, a, &mut sight, &mut seen_goal)? {
                    break 'search;
                }
                let p = walk.env.pose().expect("running");
                let here = ctx
                    .scene
                    .room_at(&Point3::new(p.position.x, p.position.y + 0.1, p.position.z))
                    .map(|r| r.id);
                if !looked.contains(&here) {
                    continue 'search;
                }
            }
        }
        // Beeline to the spotted instance's view points, then STOP.
        if let Some(id) = seen_goal
            && !walk.env.done()
        {
            let vps: Vec<Point3> = episode
                .goals
                .iter()
                .filter(|g| g.object_id.get() == id)
                .flat_map(|g| g.view_points.iter())
                .map(|v| Point3::from(v.agent_state.position))
                .collect();
            let field: GeodesicField<'_> = nav.geodesic_field(&vps)?;
            let mut to_goal = GreedyGeodesicFollower::objectnav();
            to_goal.forward = config.forward_step;
            to_goal.turn = turn;
            to_goal.sliding = config.allow_sliding;
            while !walk.env.done() {
                let p = walk.env.pose().expect("running");
                let a = match to_goal.next_action(nav, &field, &p.position, p.yaw) {
                    Ok(FollowerAction::Stop) => Action::Stop,
                    Ok(FollowerAction::MoveForward) => Action::MoveForward,
                    Ok(FollowerAction::TurnLeft) => Action::TurnLeft,
                    Ok(FollowerAction::TurnRight) => Action::TurnRight,
                    Err(_) => Action::Stop,
                };
                walk.act(a)?;
            }
        }
        if !walk.env.done() {
            walk.act(Action::Stop)?; // gave up: nothing left to explore
        }
        let metrics = walk.env.metrics().expect("running");
        let mut episode = episode.clone();
        episode.reference_replay = Some(walk.replay);
        Ok(Demonstration { episode, metrics })
    }

    /// The frontier cell to explore next: a seen navigable cell with an
    /// unseen navigable neighbour, scored by `prior_weight` for a preferred
    /// room minus its geodesic distance; `None` when no frontier is reachable.
    fn frontier(
        &self,
        ctx: &crate::env::SceneContext,
        sight: &SightCoverage<'_>,
        from: &Point3,
        preferred: &[RoomCategory],
    ) -> Result<Option<Point3>, TaskError> {
        let field = ctx.nav.geodesic_field(&[*from])?;
        crate::frontier::best_frontier(ctx, sight, from, &field, |p, d| {
            let room = ctx.scene.room_at(&Point3::new(p.x, p.y + 0.1, p.z));
            let bonus = room.map_or(0.0, |room| {
                match preferred.iter().position(|&c| c == room.category) {
                    Some(0) => self.prior_weight,
                    Some(_) => self.prior_weight * 0.5,
                    None => 0.0,
                }
            });
            bonus - d
        })
    }
}
