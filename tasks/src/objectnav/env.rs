//! The ObjectNav environment: an episode on a scene, its navmesh and the
//! renderer, stepped as Habitat's `Env` (`reference/habitat.md` §1.2 and §5).

use homeseek_geometry::math::Point3;
use homeseek_nav::GeodesicField;
use homeseek_render::Rasterizer;

use crate::action::{Action, TaskKind};
use crate::agent_run::AgentRun;
use crate::behavior::{
    Beeline, GoalRoomTime, OccupancyCoverage, PanoramicTurns, Peeks, SightCoverage,
    exhaustive_search,
};
use crate::env::{
    AgentPose, Env, Observations, SceneContext, SensorConfig, TaskConfig, body_motion,
};
use crate::error::TaskError;
use crate::habitat_map::{
    HabitatDrawing, HabitatGoal, HabitatMap, HabitatMaps, HabitatSightCoverage,
};
use crate::measures::{Collisions, DistanceToGoal, Measure, SoftSpl, Spl, StepInfo, Success};
use crate::objectnav::{ObjectNavDataset, ObjectNavEpisode};
use crate::schema::ReplayStep;

/// Every measure of the episode so far.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeMetrics {
    /// Actions taken.
    pub steps: u32,
    /// Geodesic to the nearest view point (infinite when unreachable).
    pub distance_to_goal: f32,
    /// 1 after a successful STOP.
    pub success: f32,
    /// SPL.
    pub spl: f32,
    /// SoftSPL.
    pub soft_spl: f32,
    /// Collided moves.
    pub collisions: u32,
    /// Distinct 2.5 m voxels visited.
    pub occupancy_coverage: f32,
    /// Fraction of the navigable map seen.
    pub sight_coverage: f32,
    /// Sight coverage above 0.75.
    pub exhaustive_search: bool,
    /// Sight coverage as Habitat-Web's behaviour table reads it off
    /// Habitat's drawn map ([`HabitatSightCoverage`]), for comparing with
    /// the paper's people.
    pub habitat_sight_coverage: f32,
    /// That coverage above 0.75: exhaustive search as Habitat-Web counts it.
    pub habitat_exhaustive_search: bool,
    /// Occupancy coverage as Habitat-Web's behaviour table counts it: the
    /// share of the same drawn map's floor the trail crossed
    /// ([`HabitatSightCoverage::occupancy`]).
    pub habitat_occupancy_coverage: f32,
    /// Steps spent in rooms holding a goal view point.
    pub goal_room_time: f32,
    /// Peeks (visits of at most 10 steps to a room and back).
    pub peeks: u32,
    /// Strict peeks (8 to 14 steps).
    pub strict_peeks: u32,
    /// Panoramic turns ([`PanoramicTurns`]: turns left and right on the
    /// spot that add to the sight coverage).
    pub panoramic_turns: u32,
    /// 1 when the episode ends in a beeline (counted for successes only).
    pub beeline: f32,
    /// The LoCoBot time of the actions so far (seconds).
    pub locobot_seconds: f32,
    /// The 3-D path length walked (metres).
    pub path_length: f32,
}

/// The result of one step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    /// What the agent senses now.
    pub observations: Observations,
    /// Whether the episode is over (STOP, or the step limit).
    pub done: bool,
    /// Whether the move was blocked.
    pub collided: bool,
    /// The measures after it.
    pub metrics: EpisodeMetrics,
}

struct Running<'a> {
    agent: AgentRun,
    field: GeodesicField<'a>,
    objectgoal: u32,
    distance: DistanceToGoal,
    success: Success,
    spl: Spl,
    soft_spl: SoftSpl,
    collisions: Collisions,
    occupancy: OccupancyCoverage,
    sight: SightCoverage<'a>,
    habitat_sight: HabitatSightCoverage,
    goal_room: GoalRoomTime,
    peeks: Peeks,
    panoramic: PanoramicTurns,
    beeline: Beeline,
}

/// An ObjectNav environment over one [`SceneContext`].
///
/// ```no_run
/// # use homeseek_tasks::*;
/// # fn demo(ctx: &SceneContext, episode: &ObjectNavEpisode) -> Result<(), TaskError> {
/// let mut env = ObjectNavEnv::new(ctx, TaskConfig::objectnav().with_resolution(128, 128))?;
/// let obs = env.reset(episode)?;
/// let result = env.step(Action::MoveForward)?;
/// println!("{} m to go", result.metrics.distance_to_goal);
/// # Ok(()) }
/// ```
pub struct ObjectNavEnv<'a> {
    ctx: &'a SceneContext,
    config: TaskConfig,
    raster: Rasterizer<'a>,
    run: Option<Running<'a>>,
    /// Habitat's top-down maps at the start heights met last.
    habitat_maps: HabitatMaps,
}

impl<'a> ObjectNavEnv<'a> {
    /// An env for `config` on the scene. Only ObjectNav runs in the env yet.
    pub fn new(ctx: &'a SceneContext, config: TaskConfig) -> Result<Self, TaskError> {
        config.validate()?;
        if config.kind != TaskKind::ObjectNav {
            return Err(TaskError::Config(
                "ObjectNavEnv needs TaskConfig::objectnav(); Pick-and-Place runs in PickPlaceEnv"
                    .into(),
            ));
        }
        let options = config.sensor.raster_options();
        Ok(ObjectNavEnv {
            ctx,
            config,
            raster: Rasterizer::with_options(&ctx.scene.mesh, options),
            run: None,
            habitat_maps: HabitatMaps::default(),
        })
    }

    /// The scene context, for as long as the context lives (the trait's
    /// [`Env::context`] lends it for as long as the env is borrowed).
    pub fn context(&self) -> &'a SceneContext {
        self.ctx
    }

    /// The goal field of the running episode (distances to its view points).
    pub fn goal_field(&self) -> Option<&GeodesicField<'a>> {
        self.run.as_ref().map(|r| &r.field)
    }

    /// What Habitat draws on its map for `episode` started at `start`
    /// (nothing when the behaviour metrics are off).
    fn habitat_drawing(
        &self,
        episode: &ObjectNavEpisode,
        start: &Point3,
    ) -> Result<HabitatDrawing, TaskError> {
        if !self.config.behaviour_metrics {
            return Ok(HabitatDrawing::default());
        }
        let scene = &self.ctx.scene;
        let shortest_path = match episode.goals.first() {
            Some(g) => self
                .ctx
                .nav
                .find_path(start, &Point3::from(g.position))?
                .map(|p| p.points)
                .unwrap_or_default(),
            None => Vec::new(),
        };
        Ok(HabitatDrawing {
            goals: episode
                .goals
                .iter()
                .map(|g| HabitatGoal {
                    position: Point3::from(g.position),
                    view_points: g
                        .view_points
                        .iter()
                        .map(|v| Point3::from(v.agent_state.position))
                        .collect(),
                    aabb: scene
                        .objects
                        .iter()
                        .find(|o| o.instance_id == g.object_id)
                        .map(|o| o.aabb),
                })
                .collect(),
            shortest_path,
        })
    }

    /// Habitat's top-down map at `height` (an empty one when the behaviour
    /// metrics are off).
    fn habitat_map(&mut self, height: f32) -> Result<HabitatMap, TaskError> {
        if !self.config.behaviour_metrics {
            return Ok(HabitatMap::default());
        }
        self.habitat_maps.at(&self.ctx.nav, height)
    }
}

impl Env for ObjectNavEnv<'_> {
    type Episode = ObjectNavEpisode;
    type Step = StepResult;
    type Metrics = EpisodeMetrics;

    fn config(&self) -> &TaskConfig {
        &self.config
    }

    fn context(&self) -> &SceneContext {
        self.ctx
    }

    /// Starts `episode` (its goals resolved: see
    /// [`ObjectNavDataset::resolve_goals`]): the agent at the start, the
    /// camera level, every measure reset.
    fn reset(&mut self, episode: &ObjectNavEpisode) -> Result<Observations, TaskError> {
        let (start, start_rotation) = episode.start()?;
        let view_points = episode.view_points();
        if view_points.is_empty() {
            return Err(TaskError::InvalidEpisode {
                episode: episode.episode_id.clone(),
                problem: format!(
                    "no goal view points for {:?} (goals not resolved, or none visible)",
                    episode.object_category
                ),
            });
        }
        let dataset = ObjectNavDataset::default();
        let (_, objectgoal) = dataset.category_of(episode, &self.config.categories)?;
        let nav = &self.ctx.nav;
        let position = nav.snap_point(&start)?.unwrap_or(start);
        let habitat_map = self.habitat_map(position.y)?;
        let field = nav.geodesic_field(&view_points)?;
        let agent = AgentRun::new(position, start_rotation);
        let yaw = agent.pose.yaw;
        let mut run = Running {
            agent,
            field,
            objectgoal,
            distance: DistanceToGoal::default(),
            success: Success::new(self.config.success_distance),
            spl: Spl::new(self.config.success_distance),
            soft_spl: SoftSpl::default(),
            collisions: Collisions::default(),
            occupancy: OccupancyCoverage::new(self.config.coverage_cell),
            sight: SightCoverage::new(&self.ctx.map),
            habitat_sight: HabitatSightCoverage::new(
                habitat_map,
                self.habitat_drawing(episode, &position)?,
            ),
            goal_room: GoalRoomTime::new(&self.ctx.rooms, &view_points),
            peeks: Peeks::new(&self.ctx.rooms),
            panoramic: PanoramicTurns::default(),
            beeline: Beeline::default(),
        };
        let d = run.distance.reset(&run.field, &position)?;
        let info = StepInfo {
            distance_to_goal: d,
            ..StepInfo::at_rest(position, yaw)
        };
        let n = measure_count(&self.config);
        for m in measures_mut(&mut run).into_iter().take(n) {
            m.reset(&info);
        }
        run.panoramic.reset();
        self.run = Some(run);
        self.observations()
    }

    /// Takes one action.
    fn step(&mut self, action: Action) -> Result<StepResult, TaskError> {
        let id = self.config.kind.id(action)?;
        let config = &self.config;
        let nav = &self.ctx.nav;
        let run = self
            .run
            .as_mut()
            .ok_or(TaskError::Lifecycle("step called before reset"))?;
        run.agent.check_running(config)?;
        let did_collide = body_motion(&mut run.agent.pose, action, config, nav, |_| Ok(true))?;
        run.agent.count(action, id, config);
        let position = run.agent.pose.position;
        let d = run.distance.update(&run.field, &position)?;
        let info = StepInfo {
            step: run.agent.steps,
            action: Some(action),
            position,
            yaw: run.agent.pose.yaw,
            collided: did_collide,
            stop_called: run.agent.stop_called,
            distance_to_goal: d,
        };
        let n = measure_count(config);
        for m in measures_mut(run).into_iter().take(n) {
            m.update(&info);
        }
        if config.behaviour_metrics {
            // Counted on the sight coverage this step added, as
            // Habitat-Web counts it (its `delta_sight_coverage`).
            run.panoramic
                .step(Some(action), run.habitat_sight.last_gain());
        }
        let done = run.agent.done(config);
        let metrics = self.metrics().expect("running");
        Ok(StepResult {
            observations: self.observations()?,
            done,
            collided: did_collide,
            metrics,
        })
    }

    fn observations_with(&self, sensor: &SensorConfig) -> Result<Observations, TaskError> {
        let r = self
            .run
            .as_ref()
            .ok_or(TaskError::Lifecycle("no episode"))?;
        r.agent.observations(
            sensor,
            |camera, outputs| self.raster.render_with(camera, outputs),
            r.objectgoal,
            Vec::new(),
        )
    }

    /// The measures of the running episode.
    fn metrics(&self) -> Option<EpisodeMetrics> {
        let r = self.run.as_ref()?;
        Some(EpisodeMetrics {
            steps: r.agent.steps,
            distance_to_goal: r.distance.value(),
            success: r.success.value(),
            spl: r.spl.value(),
            soft_spl: r.soft_spl.value(),
            collisions: r.collisions.count,
            occupancy_coverage: r.occupancy.value(),
            sight_coverage: r.sight.value(),
            exhaustive_search: exhaustive_search(r.sight.value()),
            habitat_sight_coverage: r.habitat_sight.value(),
            habitat_exhaustive_search: r.habitat_sight.exhaustive(),
            habitat_occupancy_coverage: r.habitat_sight.occupancy(),
            goal_room_time: r.goal_room.value(),
            peeks: r.peeks.loose,
            strict_peeks: r.peeks.strict,
            panoramic_turns: r.panoramic.count(),
            beeline: r.beeline.value(),
            locobot_seconds: r.agent.locobot,
            path_length: r.spl.walked(),
        })
    }

    fn pose(&self) -> Option<AgentPose> {
        self.run.as_ref().map(|r| r.agent.pose)
    }

    fn done(&self) -> bool {
        self.run.as_ref().is_none_or(|r| r.agent.done(&self.config))
    }

    fn record(&self, action: Action) -> Option<ReplayStep> {
        let agent = &self.run.as_ref()?.agent;
        Some(ReplayStep {
            action: action.name().into(),
            agent_state: Some(agent.state_record()),
            object_states: None,
            collision: None,
            extra: Default::default(),
        })
    }
}

/// How many of [`measures_mut`]'s measures are Habitat's (the rest are the
/// paper's behaviour metrics), and how many there are.
const HABITAT_MEASURES: usize = 4;
const MEASURES: usize = 10;

/// How many of [`measures_mut`]'s measures `config` keeps up to date.
fn measure_count(config: &TaskConfig) -> usize {
    if config.behaviour_metrics {
        MEASURES
    } else {
        HABITAT_MEASURES
    }
}

/// Every measure: Habitat's first, then the behaviour metrics.
fn measures_mut<'r, 'a>(run: &'r mut Running<'a>) -> [&'r mut dyn Measure; MEASURES] {
    [
        &mut run.success,
        &mut run.spl,
        &mut run.soft_spl,
        &mut run.collisions,
        &mut run.occupancy,
        &mut run.sight,
        &mut run.habitat_sight,
        &mut run.goal_room,
        &mut run.peeks,
        &mut run.beeline,
    ]
}
