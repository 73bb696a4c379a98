//! What every task's environment shares: the [`Env`] trait that training,
//! evaluation, replay, the browser client and the collection server drive,
//! the task config, the scene context, observations, the agent's pose and
//! its motion, and the sensors.
//!
//! Motion is one function for every task ([`body_motion`]): Habitat's step
//! filter for moves, turns wrapped to (−π, π] with the height re-snapped, and
//! looks; a task may veto a move's end (Pick-and-Place's cylinder test
//! against objects).

use homeseek_geometry::math::{Point3, Rotation, Vector3, yaw_rotation};
use homeseek_geometry::{Aabb, CategoryMap, MP3D_OBJECTNAV, Scene};
use homeseek_nav::motion::collided;
use homeseek_nav::{NavMesh, NavMeshSettings};
use homeseek_render::{Camera, Outputs, normalize_depth};

use crate::action::{Action, TaskKind};
use crate::behavior::TopDownMap;
use crate::error::TaskError;
use crate::schema::ReplayStep;

/// An episode a task's [`Env`] runs: its id and its recorded steps.
pub trait TaskEpisode {
    /// The episode's id.
    fn episode_id(&self) -> &str;
    /// Its `reference_replay` (Habitat-Web's layout: step 0 the start
    /// state, then the state after each action), if recorded.
    fn reference_replay(&self) -> Option<&[ReplayStep]>;
}

/// One task's environment over a [`SceneContext`], with Habitat's life
/// cycle: `reset` to an episode, then `step` until `done`.
///
/// Training, evaluation, replay and the collection tools drive a task only
/// through this trait, so a new task is one implementation.
/// [`ObjectNavEnv`](crate::ObjectNavEnv) and
/// [`PickPlaceEnv`](crate::PickPlaceEnv) implement it.
///
/// ```
/// use homeseek_tasks::{Action, Env, TaskError};
/// /// Steps forward until the episode ends; returns the steps taken.
/// fn walk<E: Env>(env: &mut E, episode: &E::Episode) -> Result<u32, TaskError> {
///     env.reset(episode)?;
///     let mut n = 0;
///     while !env.done() {
///         env.step(Action::MoveForward)?;
///         n += 1;
///     }
///     Ok(n)
/// }
/// ```
pub trait Env {
    /// The task's episode type.
    type Episode: TaskEpisode;
    /// What one step returns (observations, done, measures, ...).
    type Step;
    /// The task's measures.
    type Metrics: Clone + core::fmt::Debug;

    /// The config.
    fn config(&self) -> &TaskConfig;
    /// The scene context.
    fn context(&self) -> &SceneContext;
    /// Starts `episode`: the agent at its start, every measure reset.
    fn reset(&mut self, episode: &Self::Episode) -> Result<Observations, TaskError>;
    /// Takes one action of the task's action space.
    fn step(&mut self, action: Action) -> Result<Self::Step, TaskError>;
    /// Takes the action with this id in the task's action space.
    fn step_id(&mut self, id: u32) -> Result<Self::Step, TaskError> {
        let action = self.config().kind.action(id)?;
        self.step(action)
    }
    /// What the agent senses now.
    fn observations(&self) -> Result<Observations, TaskError> {
        self.observations_with(&self.config().sensor)
    }
    /// What a camera with other settings would sense now: the browser
    /// client steps a blind env and renders its 640×480 view only when it
    /// shows a frame.
    fn observations_with(&self, sensor: &SensorConfig) -> Result<Observations, TaskError>;
    /// The measures of the running episode.
    fn metrics(&self) -> Option<Self::Metrics>;
    /// The agent's pose, if an episode is running.
    fn pose(&self) -> Option<AgentPose>;
    /// Whether the running episode is over (STOP, or the step limit); true
    /// before the first reset.
    fn done(&self) -> bool;
    /// The current state as the replay step that `action` led to (the
    /// agent's state, and every object's for tasks with objects).
    fn record(&self, action: Action) -> Option<ReplayStep>;
}

/// Applies a body action's motion to `pose`, as Habitat does for every
/// task: a move goes through the navmesh's step filter (sliding as
/// configured) and `accept` may veto its filtered end (a vetoed move leaves
/// the pose where it was); a turn changes the yaw, wrapped to (−π, π], and
/// re-snaps the height (Habitat runs the step filter with start == end for
/// body actions); a look changes the tilt. Other actions do not move the
/// body. Returns whether the action collided.
pub(crate) fn body_motion(
    pose: &mut AgentPose,
    action: Action,
    config: &TaskConfig,
    nav: &NavMesh,
    accept: impl FnOnce(&Point3) -> Result<bool, TaskError>,
) -> Result<bool, TaskError> {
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
            if !accept(&result)? {
                return Ok(true);
            }
            let hit = collided(&pose.position, &end, &result);
            pose.position = result;
            Ok(hit)
        }
        Action::TurnLeft | Action::TurnRight => {
            let sign = if action == Action::TurnLeft {
                1.0
            } else {
                -1.0
            };
            pose.yaw = wrap(pose.yaw + sign * config.turn_deg.to_radians());
            pose.position = nav.try_step(&pose.position, &pose.position, config.allow_sliding)?;
            Ok(false)
        }
        Action::LookUp => {
            pose.tilt += config.tilt_deg.to_radians();
            Ok(false)
        }
        Action::LookDown => {
            pose.tilt -= config.tilt_deg.to_radians();
            Ok(false)
        }
        Action::Stop | Action::GrabRelease | Action::NoOp => Ok(false),
    }
}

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
    /// Draw detail too small to see simplified, each vertex moving at most
    /// this many pixels ([`homeseek_render::LevelOfDetail`]); `None` (the
    /// default): every triangle as it is, as habitat-sim draws them.
    pub level_of_detail_px: Option<f32>,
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

    /// The CPU rasterizer's options for this sensor.
    ///
    /// ```
    /// use homeseek_tasks::TaskConfig;
    /// let mut s = TaskConfig::objectnav().sensor;
    /// assert!(s.raster_options().level_of_detail.is_none());
    /// s.level_of_detail_px = Some(1.0);
    /// assert_eq!(s.raster_options().level_of_detail.unwrap().max_error_px, 1.0);
    /// ```
    pub fn raster_options(&self) -> homeseek_render::RasterOptions {
        homeseek_render::RasterOptions {
            level_of_detail: self
                .level_of_detail_px
                .map(|max_error_px| homeseek_render::LevelOfDetail { max_error_px }),
            ..homeseek_render::RasterOptions::default()
        }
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
    /// Whether ObjectNav keeps the paper's behaviour metrics (occupancy and
    /// sight coverage, goal-room time, peeks, panoramic turns, beeline) up
    /// to date each step, and Pick-and-Place its coverage as Habitat-Web
    /// counts it; Habitat's measures (distance, Success, SPL, SoftSPL,
    /// collisions) are always kept. Sight coverage is most of a blind
    /// step's time, so a replay that only checks poses (the collection
    /// server's validation) turns them off; they then read 0.
    pub behaviour_metrics: bool,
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
                level_of_detail_px: None,
            },
            categories: MP3D_OBJECTNAV,
            navmesh: NavMeshSettings::objectnav(),
            coverage_cell: 2.5,
            map_cell: 0.05,
            behaviour_metrics: true,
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
/// per scene and run any number of environments ([`Env`]) on it.
#[derive(Debug)]
pub struct SceneContext {
    /// The scene.
    pub scene: Scene,
    /// Its navmesh.
    pub nav: NavMesh,
    /// The navigable top-down map, a layer per storey (sight coverage, the
    /// explorers' maps).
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
        // One map layer per storey; levels closer than a metre (a scan's
        // split landings) share the lower one's layer.
        let mut floors: Vec<f32> = scene
            .levels
            .iter()
            .map(|l| l.floor_y)
            .filter(|y| y.is_finite())
            .collect();
        floors.sort_by(f32::total_cmp);
        floors.dedup_by(|above, below| *above - *below < 1.0);
        if floors.is_empty() {
            floors.push(0.0);
        }
        let map = TopDownMap::storeys(&nav, &floors, config.map_cell)?;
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

/// RGB, depth (normalised if configured) and semantic images of the
/// sensors that are on, rendered from `pose` by `render`, which is asked for
/// only those outputs.
pub(crate) type SensorImages = (Option<Vec<[u8; 3]>>, Option<Vec<f32>>, Option<Vec<u32>>);

pub(crate) fn render_sensors(
    s: &SensorConfig,
    pose: &AgentPose,
    render: impl FnOnce(&Camera, Outputs) -> homeseek_render::Frame,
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
    let outputs = Outputs {
        rgb: s.rgb,
        depth: s.depth,
        semantic: s.semantic,
    };
    let mut frame = render(&camera, outputs);
    let depth = s.depth.then(|| {
        if s.normalize_depth {
            normalize_depth(&frame.depth, s.depth_range[0], s.depth_range[1])
        } else {
            frame.depth.clone()
        }
    });
    Ok((
        s.rgb.then(|| core::mem::take(&mut frame.rgb)),
        depth,
        s.semantic.then_some(frame.semantic),
    ))
}

/// Wraps an angle to (−π, π].
pub(crate) fn wrap(a: f32) -> f32 {
    let tau = core::f32::consts::TAU;
    let mut a = a % tau;
    if a > core::f32::consts::PI {
        a -= tau;
    } else if a <= -core::f32::consts::PI {
        a += tau;
    }
    a
}
