//! The `Env`: an ObjectNav episode on a scene, its navmesh and the renderer,
//! stepped as Habitat's `Env` (`reference/habitat.md` §1.2 and §5).

use homeseek_geometry::math::{Point3, Rotation, Vector3, yaw_of, yaw_rotation};
use homeseek_geometry::{Aabb, CategoryMap, MP3D_OBJECTNAV, Scene};
use homeseek_nav::motion::collided;
use homeseek_nav::{GeodesicField, NavMesh, NavMeshSettings};
use homeseek_render::{Camera, Rasterizer, normalize_depth};

use crate::action::{Action, TaskKind};
use crate::behavior::{
    Beeline, GoalRoomTime, OccupancyCoverage, PanoramicTurns, Peeks, SightCoverage, TopDownMap,
    exhaustive_search, locobot_seconds,
};
use crate::episode::{ObjectNavDataset, ObjectNavEpisode};
use crate::error::TaskError;
use crate::measures::{Collisions, DistanceToGoal, Measure, SoftSpl, Spl, StepInfo, Success};
use crate::sensors::{compass, gps};

/// A camera sensor's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig {
    /// Width in pixels (640).
    pub width: u32,
    /// Height in pixels (480).
    pub height: u32,
    /// Horizontal field of view in degrees (79).
    pub hfov_deg: f32,
    /// Height above the agent's feet (0.88 m ObjectNav, 1.5 m Pick-and-Place).
    pub sensor_height: f32,
    /// Horizontal offset from the body in the agent's frame, `[right, back]`
    /// metres (Habitat's sensor `position` x and z; `[0, 0]` by default).
    pub offset: [f32; 2],
    /// Produce RGB.
    pub rgb: bool,
    /// Produce depth.
    pub depth: bool,
    /// Produce semantic instance ids.
    pub semantic: bool,
    /// Depth clip range (0.5 to 5 m) and whether it is mapped to [0, 1].
    pub depth_range: [f32; 2],
    /// Map depth to [0, 1] (Habitat's `NORMALIZE_DEPTH`, on).
    pub normalize_depth: bool,
}

impl SensorConfig {
    /// Where the camera's foot is for an agent at `pose`: its position plus
    /// the offset turned with the body.
    ///
    /// ```
    /// use homeseek_tasks::{AgentPose, TaskConfig};
    /// use homeseek_geometry::math::Point3;
    /// let mut s = TaskConfig::objectnav().sensor;
    /// s.offset = [0.0, -0.5]; // half a metre ahead (the agent faces -Z)
    /// let pose = AgentPose { position: Point3::origin(), yaw: 0.0, tilt: 0.0 };
    /// assert!((s.camera_base(&pose).z + 0.5).abs() < 1e-6);
    /// ```
    pub fn camera_base(&self, pose: &AgentPose) -> Point3 {
        pose.position + pose.rotation() * Vector3::new(self.offset[0], 0.0, self.offset[1])
    }
}

/// A task's rules: motion, limits, success and sensors.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskConfig {
    /// Which task (its action space).
    pub kind: TaskKind,
    /// Forward (and backward) step, metres.
    pub forward_step: f32,
    /// Turn per action, degrees.
    pub turn_deg: f32,
    /// Tilt per look action, degrees (no limit, as Habitat's ObjectNav).
    pub tilt_deg: f32,
    /// The episode ends after this many actions.
    pub max_steps: u32,
    /// Success needs STOP within this geodesic of a view point (0.1 m).
    pub success_distance: f32,
    /// Whether moves slide along walls (ObjectNav: no).
    pub allow_sliding: bool,
    /// The camera.
    pub sensor: SensorConfig,
    /// The goal category table.
    pub categories: CategoryMap,
    /// The navmesh the agent walks (its radius and height).
    pub navmesh: NavMeshSettings,
    /// Occupancy-coverage voxel side (2.5 m).
    pub coverage_cell: f32,
    /// Top-down map cell for sight coverage (0.05 m).
    pub map_cell: f32,
}

impl TaskConfig {
    /// The ObjectNav challenge config: 0.25 m, 30°, 500 steps, success 0.1 m,
    /// no sliding, RGB-D 640×480 HFOV 79° at 0.88 m, MP3D's 21 categories,
    /// the 0.18 m × 0.88 m agent.
    pub fn objectnav() -> Self {
        TaskConfig {
            kind: TaskKind::ObjectNav,
            forward_step: 0.25,
            turn_deg: 30.0,
            tilt_deg: 30.0,
            max_steps: 500,
            success_distance: 0.1,
            allow_sliding: false,
            sensor: SensorConfig {
                width: 640,
                height: 480,
                hfov_deg: 79.0,
                sensor_height: 0.88,
                offset: [0.0, 0.0],
                rgb: true,
                depth: true,
                semantic: false,
                depth_range: [0.5, 5.0],
                normalize_depth: true,
            },
            categories: MP3D_OBJECTNAV,
            navmesh: NavMeshSettings::objectnav(),
            coverage_cell: 2.5,
            map_cell: 0.05,
        }
    }

    /// The same at another resolution (training often uses 128×128 or smaller).
    pub fn with_resolution(mut self, width: u32, height: u32) -> Self {
        self.sensor.width = width;
        self.sensor.height = height;
        self
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<(), TaskError> {
        let ok = |v: f32| v.is_finite() && v >= 0.0;
        if !(ok(self.forward_step) && ok(self.turn_deg) && ok(self.tilt_deg)) {
            return Err(TaskError::Config(format!(
                "forward {} m, turn {}°, tilt {}° must be finite and >= 0",
                self.forward_step, self.turn_deg, self.tilt_deg
            )));
        }
        if self.max_steps == 0 {
            return Err(TaskError::Config("max_steps must be at least 1".into()));
        }
        if !ok(self.success_distance) {
            return Err(TaskError::Config(format!(
                "success_distance {} must be finite and >= 0",
                self.success_distance
            )));
        }
        Ok(())
    }
}

/// A scene prepared for episodes: its navmesh and top-down map. Build it once
/// per scene and run any number of [`Env`]s on it.
#[derive(Debug)]
pub struct SceneContext {
    /// The scene.
    pub scene: Scene,
    /// Its navmesh.
    pub nav: NavMesh,
    /// The navigable top-down map at the ground floor (sight coverage).
    pub map: TopDownMap,
    /// Room boxes (peeks, goal-room time).
    pub rooms: Vec<Aabb>,
}

impl SceneContext {
    /// Builds the navmesh with `config.navmesh` and the map.
    pub fn new(scene: Scene, config: &TaskConfig) -> Result<Self, TaskError> {
        let nav = NavMesh::build(&scene.mesh, &config.navmesh)?;
        SceneContext::with_navmesh(scene, nav, config)
    }

    /// Uses a navmesh built (or loaded) elsewhere.
    pub fn with_navmesh(
        scene: Scene,
        nav: NavMesh,
        config: &TaskConfig,
    ) -> Result<Self, TaskError> {
        let floor = scene.levels.first().map_or(0.0, |l| l.floor_y);
        let map = TopDownMap::new(&nav, floor, config.map_cell)?;
        let rooms = scene.rooms.iter().map(|r| r.aabb).collect();
        Ok(SceneContext {
            scene,
            nav,
            map,
            rooms,
        })
    }
}

/// What the agent senses after a reset or step.
#[derive(Clone, Debug, PartialEq)]
pub struct Observations {
    /// Image width and height.
    pub size: [u32; 2],
    /// RGB, row-major, top row first.
    pub rgb: Option<Vec<[u8; 3]>>,
    /// Depth: planar metres, or Habitat's normalised [0, 1] (0 where nothing is in view).
    pub depth: Option<Vec<f32>>,
    /// Semantic instance ids (0 = none).
    pub semantic: Option<Vec<u32>>,
    /// Habitat's `gps`: `[forward, right]` from the start, in the start frame.
    pub gps: [f32; 2],
    /// Habitat's `compass`: heading relative to the start (radians, left positive).
    pub compass: f32,
    /// The `objectgoal` sensor: the goal category's task id.
    pub objectgoal: u32,
    /// Instruction tokens (Pick-and-Place; empty for ObjectNav).
    pub instruction_tokens: Vec<u32>,
    /// The previous action's id (`None` after reset).
    pub previous_action: Option<u32>,
}

/// Every measure of the episode so far.
#[derive(Clone, Debug, PartialEq)]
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
    /// Steps spent in rooms holding a goal view point.
    pub goal_room_time: f32,
    /// Peeks (visits of at most 10 steps to a room and back).
    pub peeks: u32,
    /// Strict peeks (8 to 14 steps).
    pub strict_peeks: u32,
    /// Panoramic turns.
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

/// The agent's pose in an episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentPose {
    /// Feet position, on the navmesh.
    pub position: Point3,
    /// Yaw (radians, 0 facing −Z, positive left).
    pub yaw: f32,
    /// Camera tilt (radians, positive up).
    pub tilt: f32,
}

impl AgentPose {
    /// The body rotation.
    pub fn rotation(&self) -> Rotation {
        yaw_rotation(self.yaw)
    }
}

struct Running<'a> {
    start: Point3,
    start_rotation: Rotation,
    pose: AgentPose,
    field: GeodesicField<'a>,
    objectgoal: u32,
    steps: u32,
    stop_called: bool,
    previous_action: Option<u32>,
    distance: DistanceToGoal,
    success: Success,
    spl: Spl,
    soft_spl: SoftSpl,
    collisions: Collisions,
    occupancy: OccupancyCoverage,
    sight: SightCoverage<'a>,
    goal_room: GoalRoomTime,
    peeks: Peeks,
    panoramic: PanoramicTurns,
    beeline: Beeline,
    locobot: f32,
}

/// An ObjectNav environment over one [`SceneContext`].
///
/// ```no_run
/// # use homeseek_tasks::*;
/// # fn demo(ctx: &SceneContext, episode: &ObjectNavEpisode) -> Result<(), TaskError> {
/// let mut env = Env::new(ctx, TaskConfig::objectnav().with_resolution(128, 128))?;
/// let obs = env.reset(episode)?;
/// let result = env.step(Action::MoveForward)?;
/// println!("{} m to go", result.metrics.distance_to_goal);
/// # Ok(()) }
/// ```
pub struct Env<'a> {
    ctx: &'a SceneContext,
    config: TaskConfig,
    raster: Rasterizer<'a>,
    run: Option<Running<'a>>,
}

impl<'a> Env<'a> {
    /// An env for `config` on the scene. Only ObjectNav runs in the env yet.
    pub fn new(ctx: &'a SceneContext, config: TaskConfig) -> Result<Self, TaskError> {
        config.validate()?;
        if config.kind != TaskKind::ObjectNav {
            return Err(TaskError::Config(
                "the Env runs ObjectNav; Pick-and-Place episodes use homeseek-physics directly for now"
                    .into(),
            ));
        }
        Ok(Env {
            ctx,
            config,
            raster: Rasterizer::new(&ctx.scene.mesh),
            run: None,
        })
    }

    /// The config.
    pub fn config(&self) -> &TaskConfig {
        &self.config
    }

    /// The scene context.
    pub fn context(&self) -> &'a SceneContext {
        self.ctx
    }

    /// The agent's pose, if an episode is running.
    pub fn pose(&self) -> Option<AgentPose> {
        self.run.as_ref().map(|r| r.pose)
    }

    /// The goal field of the running episode (distances to its view points).
    pub fn goal_field(&self) -> Option<&GeodesicField<'a>> {
        self.run.as_ref().map(|r| &r.field)
    }

    /// Starts `episode` (its goals resolved: see
    /// [`ObjectNavDataset::resolve_goals`]): the agent at the start, the
    /// camera level, every measure reset.
    pub fn reset(&mut self, episode: &ObjectNavEpisode) -> Result<Observations, TaskError> {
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
        let field = nav.geodesic_field(&view_points)?;
        let pose = AgentPose {
            position,
            yaw: yaw_of(&start_rotation),
            tilt: 0.0,
        };
        let turn = self.config.turn_deg.to_radians();
        let mut run = Running {
            start: position,
            start_rotation,
            pose,
            field,
            objectgoal,
            steps: 0,
            stop_called: false,
            previous_action: None,
            distance: DistanceToGoal::default(),
            success: Success::new(self.config.success_distance),
            spl: Spl::new(self.config.success_distance),
            soft_spl: SoftSpl::default(),
            collisions: Collisions::default(),
            occupancy: OccupancyCoverage::new(self.config.coverage_cell),
            sight: SightCoverage::new(&self.ctx.map),
            goal_room: GoalRoomTime::new(&self.ctx.rooms, &view_points),
            peeks: Peeks::new(&self.ctx.rooms),
            panoramic: PanoramicTurns::new(turn),
            beeline: Beeline::default(),
            locobot: 0.0,
        };
        let d = run.distance.reset(&run.field, &position)?;
        let info = StepInfo {
            step: 0,
            action: None,
            position,
            yaw: pose.yaw,
            collided: false,
            stop_called: false,
            distance_to_goal: d,
        };
        for m in measures_mut(&mut run) {
            m.reset(&info);
        }
        self.run = Some(run);
        self.observe()
    }

    /// Takes the action with this id in the task's action space.
    pub fn step_id(&mut self, id: u32) -> Result<StepResult, TaskError> {
        let action = self.config.kind.action(id)?;
        self.step(action)
    }

    /// Takes one action.
    pub fn step(&mut self, action: Action) -> Result<StepResult, TaskError> {
        let id = self.config.kind.id(action)?;
        let config = &self.config;
        let nav = &self.ctx.nav;
        let run = self
            .run
            .as_mut()
            .ok_or(TaskError::Lifecycle("step called before reset"))?;
        if run.stop_called || run.steps >= config.max_steps {
            return Err(TaskError::Lifecycle(
                "step called after the episode ended; call reset",
            ));
        }
        let mut did_collide = false;
        let pose = &mut run.pose;
        match action {
            Action::MoveForward | Action::MoveBackward => {
                let sign = if action == Action::MoveForward {
                    -1.0
                } else {
                    1.0
                };
                let end = pose.position
                    + pose.rotation() * Vector3::new(0.0, 0.0, sign * config.forward_step);
                let result = nav.try_step(&pose.position, &end, config.allow_sliding)?;
                did_collide = collided(&pose.position, &end, &result);
                pose.position = result;
            }
            Action::TurnLeft | Action::TurnRight => {
                let sign = if action == Action::TurnLeft {
                    1.0
                } else {
                    -1.0
                };
                pose.yaw = wrap(pose.yaw + sign * config.turn_deg.to_radians());
                // A body action: Habitat runs the step filter with start == end,
                // which re-snaps the height.
                pose.position =
                    nav.try_step(&pose.position, &pose.position, config.allow_sliding)?;
            }
            Action::LookUp => pose.tilt += config.tilt_deg.to_radians(),
            Action::LookDown => pose.tilt -= config.tilt_deg.to_radians(),
            Action::Stop => run.stop_called = true,
            Action::GrabRelease | Action::NoOp => {}
        }
        run.steps += 1;
        run.previous_action = Some(id);
        run.locobot += locobot_seconds(action, config.turn_deg, config.forward_step);
        let position = run.pose.position;
        let d = run.distance.update(&run.field, &position)?;
        let info = StepInfo {
            step: run.steps,
            action: Some(action),
            position,
            yaw: run.pose.yaw,
            collided: did_collide,
            stop_called: run.stop_called,
            distance_to_goal: d,
        };
        for m in measures_mut(run) {
            m.update(&info);
        }
        let done = run.stop_called || run.steps >= config.max_steps;
        let metrics = self.metrics().expect("running");
        Ok(StepResult {
            observations: self.observe()?,
            done,
            collided: did_collide,
            metrics,
        })
    }

    /// The measures of the running episode.
    pub fn metrics(&self) -> Option<EpisodeMetrics> {
        let r = self.run.as_ref()?;
        Some(EpisodeMetrics {
            steps: r.steps,
            distance_to_goal: r.distance.value(),
            success: r.success.value(),
            spl: r.spl.value(),
            soft_spl: r.soft_spl.value(),
            collisions: r.collisions.count,
            occupancy_coverage: r.occupancy.value(),
            sight_coverage: r.sight.value(),
            exhaustive_search: exhaustive_search(r.sight.value()),
            goal_room_time: r.goal_room.value(),
            peeks: r.peeks.loose,
            strict_peeks: r.peeks.strict,
            panoramic_turns: r.panoramic.value() as u32,
            beeline: r.beeline.value(),
            locobot_seconds: r.locobot,
            path_length: r.spl.walked(),
        })
    }

    /// Whether the running episode is over.
    pub fn done(&self) -> bool {
        self.run
            .as_ref()
            .is_none_or(|r| r.stop_called || r.steps >= self.config.max_steps)
    }

    fn observe(&self) -> Result<Observations, TaskError> {
        let r = self
            .run
            .as_ref()
            .ok_or(TaskError::Lifecycle("no episode"))?;
        let s = &self.config.sensor;
        let (rgb, depth, semantic) =
            render_sensors(s, &r.pose, |camera| self.raster.render(camera))?;
        Ok(Observations {
            size: [s.width, s.height],
            rgb,
            depth,
            semantic,
            gps: gps(&r.start, &r.start_rotation, &r.pose.position),
            compass: compass(&r.start_rotation, &r.pose.rotation()),
            objectgoal: r.objectgoal,
            instruction_tokens: Vec::new(),
            previous_action: r.previous_action,
        })
    }
}

/// RGB, depth (normalised if configured) and semantic images of the
/// sensors that are on, rendered from `pose` by `render`.
pub(crate) type SensorImages = (Option<Vec<[u8; 3]>>, Option<Vec<f32>>, Option<Vec<u32>>);

pub(crate) fn render_sensors(
    s: &SensorConfig,
    pose: &AgentPose,
    render: impl FnOnce(&Camera) -> homeseek_render::Frame,
) -> Result<SensorImages, TaskError> {
    if !(s.rgb || s.depth || s.semantic) {
        return Ok((None, None, None));
    }
    let camera = Camera::from_agent(
        s.width,
        s.height,
        s.hfov_deg,
        s.camera_base(pose),
        pose.yaw,
        pose.tilt,
        s.sensor_height,
    )?;
    let frame = render(&camera);
    let depth = s.depth.then(|| {
        if s.normalize_depth {
            normalize_depth(&frame.depth, s.depth_range[0], s.depth_range[1])
        } else {
            frame.depth.clone()
        }
    });
    Ok((
        s.rgb.then(|| frame.rgb.clone()),
        depth,
        s.semantic.then_some(frame.semantic),
    ))
}

fn measures_mut<'r, 'a>(run: &'r mut Running<'a>) -> [&'r mut dyn Measure; 10] {
    [
        &mut run.success,
        &mut run.spl,
        &mut run.soft_spl,
        &mut run.collisions,
        &mut run.occupancy,
        &mut run.sight,
        &mut run.goal_room,
        &mut run.peeks,
        &mut run.panoramic,
        &mut run.beeline,
    ]
}

/// Wraps an angle to (−π, π].
fn wrap(a: f32) -> f32 {
    let tau = core::f32::consts::TAU;
    let mut a = a % tau;
    if a > core::f32::consts::PI {
        a -= tau;
    } else if a <= -core::f32::consts::PI {
        a += tau;
    }
    a
}
