//! The Pick-and-Place environment.
//!
//! Motion follows Habitat-Web's client: 0.15 m moves (forward and
//! backward) through the navmesh with sliding, then the agent's cylinder is
//! contact-tested at the target and a blocked move is skipped and reported as
//! a collision; 5° turns and looks (the shared [`body_motion`]);
//! `GRAB_RELEASE` is the magic pointer of `homeseek-physics`; every action
//! but STOP advances physics by one 50 ms tick.

use homeseek_geometry::InstanceId;
use std::cell::RefCell;
use std::collections::BTreeMap;

use homeseek_geometry::TriMesh;
use homeseek_geometry::math::{Point3, Pose, Vector3, yaw_rotation};
use homeseek_physics::{
    AgentBody, MagicPointer, PhysicsSettings, PhysicsWorld, PointerOutcome, PointerView,
};
use homeseek_render::Rasterizer;

use crate::action::{Action, TaskKind};
use crate::agent_run::AgentRun;
use crate::behavior::{OccupancyCoverage, SightCoverage};
use crate::env::{
    AgentPose, Env, Observations, SceneContext, SensorConfig, TaskConfig, body_motion,
};
use crate::error::TaskError;
use crate::habitat_map::{HabitatDrawing, HabitatMaps, HabitatSightCoverage};
use crate::measures::{Measure, PathRatio, StepInfo};
use crate::pickplace::PickPlaceEpisode;
use crate::schema::{ObjectStateRecord, ReplayStep};

impl TaskConfig {
    /// The Pick-and-Place config of the paper: 0.15 m moves forward and
    /// backward, 5° turns and looks, 1500 steps, success within 0.7 m of the
    /// receptacle and above its top, sliding on, RGB-D 640×480 HFOV 79° at
    /// 1.5 m.
    pub fn pickplace() -> Self {
        let mut c = TaskConfig::objectnav();
        c.kind = TaskKind::PickPlace;
        c.forward_step = 0.15;
        c.turn_deg = 5.0;
        c.tilt_deg = 5.0;
        c.max_steps = 1500;
        c.success_distance = 0.7;
        c.allow_sliding = true;
        c.sensor = SensorConfig {
            sensor_height: 1.5,
            ..c.sensor
        };
        c
    }
}

/// A landing spot must snap to the navmesh on an island of at least this
/// radius (Habitat-Web's browser rule, on the snapped point; its Python
/// trainer tested the raw point by mistake).
pub const DROP_ISLAND_RADIUS: f32 = 1.8;

/// Pick-and-Place measures.
#[derive(Clone, Debug, PartialEq)]
pub struct PickPlaceMetrics {
    /// Actions taken.
    pub steps: u32,
    /// 1 after STOP with nothing held, the object within 0.7 m (floor plane)
    /// of the receptacle's centre and its centre above the receptacle's
    /// placement surface (its highest declared surface, else its box top).
    pub success: f32,
    /// `success · L / max(L, P)` with `L` = geodesic start → object + object → receptacle.
    pub spl: f32,
    /// Floor-plane distance from the object's centre to the receptacle's (m).
    pub object_to_receptacle: f32,
    /// Whether the object is held now.
    pub holding: bool,
    /// Whether it was ever grabbed.
    pub grabbed: bool,
    /// Blocked moves.
    pub collisions: u32,
    /// 3-D path length walked (m).
    pub path_length: f32,
    /// LoCoBot time of the actions (s).
    pub locobot_seconds: f32,
    /// Phase 1: the object was found (in the camera's field of view,
    /// unoccluded, within the magic pointer's reach) at some step.
    pub found: bool,
    /// Phase 3: while holding the object, the receptacle was reached (in
    /// view, unoccluded, within reach) at some step.
    pub reached_receptacle: bool,
    /// Phase 4: the object was released and was where success counts it
    /// (within 0.7 m of the receptacle, above its top) at some step.
    pub placed: bool,
    /// Distinct 2.5 m voxels visited (the paper's occupancy coverage).
    pub occupancy_coverage: f32,
    /// Fraction of the navigable map seen (the paper's sight coverage).
    pub sight_coverage: f32,
    /// Sight coverage as Habitat-Web's behaviour table reads it off
    /// Habitat's map of the start's storey ([`HabitatSightCoverage`]; the
    /// paper's people: 70.3%); 0 when the behaviour metrics are off.
    pub habitat_sight_coverage: f32,
    /// Occupancy coverage the same way: the map's pixels the trail crossed
    /// (the paper's people: 26.5%); 0 when the behaviour metrics are off.
    pub habitat_occupancy_coverage: f32,
}

/// What one Pick-and-Place step gave.
#[derive(Clone, Debug, PartialEq)]
pub struct PickPlaceStep {
    /// What the agent senses.
    pub observations: Observations,
    /// STOP or the step limit.
    pub done: bool,
    /// Whether a move was blocked (by the navmesh or the cylinder test).
    pub collided: bool,
    /// The pointer's outcome, for a `GRAB_RELEASE`.
    pub pointer: Option<PointerOutcome>,
    /// The measures.
    pub metrics: PickPlaceMetrics,
}

struct PpRun<'a> {
    agent: AgentRun,
    occupancy: OccupancyCoverage,
    sight: SightCoverage<'a>,
    /// `None` when the behaviour metrics are off.
    habitat_sight: Option<HabitatSightCoverage>,
    receptacle: InstanceId,
    found: bool,
    reached: bool,
    placed: bool,
    world: PhysicsWorld,
    pointer: MagicPointer,
    object: InstanceId,
    receptacle_center: Point3,
    receptacle_top: f32,
    /// SPL's `L / max(L, P)`, `L` = start → object + object → receptacle.
    path: PathRatio,
    grabbed: bool,
    collisions: u32,
    tokens: Vec<u32>,
}

/// An object as a frame shows it: where physics had it (its displacement
/// from the scene's pose) and whether it was held (and so hidden).
type ObjectView = (InstanceId, Pose, bool);

/// The scene as the last frame drew it: each pickable object's view, the
/// object's triangles moved there, and the rasterizer over the static
/// triangles plus those. A frame whose objects have not moved reuses the
/// rasterizer; one where some moved re-moves only those.
struct RenderCache {
    objects: Vec<ObjectView>,
    moved: BTreeMap<InstanceId, (Pose, TriMesh)>,
    raster: Rasterizer<'static>,
}

/// A Pick-and-Place environment over one [`SceneContext`].
pub struct PickPlaceEnv<'a> {
    ctx: &'a SceneContext,
    config: TaskConfig,
    body: AgentBody,
    static_mesh: TriMesh,
    object_meshes: BTreeMap<InstanceId, TriMesh>,
    render: RefCell<Option<RenderCache>>,
    run: Option<PpRun<'a>>,
    /// Habitat's top-down maps at the start heights met last.
    habitat_maps: HabitatMaps,
}

impl<'a> PickPlaceEnv<'a> {
    /// An env for a Pick-and-Place `config` on the scene.
    ///
    /// The agent's cylinder (the navmesh's radius and height) is tested
    /// against dynamic objects only: the navmesh, built from the same static
    /// geometry, already keeps the body clear of it (testing both would let
    /// the navmesh's voxel rounding block moves along walls).
    pub fn new(ctx: &'a SceneContext, config: TaskConfig) -> Result<Self, TaskError> {
        config.validate()?;
        if config.kind != TaskKind::PickPlace {
            return Err(TaskError::Config(
                "PickPlaceEnv needs TaskConfig::pickplace()".into(),
            ));
        }
        let scene = &ctx.scene;
        let mut object_meshes = BTreeMap::new();
        let mut is_object = vec![false; scene.mesh.num_triangles()];
        for o in scene.objects.iter().filter(|o| o.pickable) {
            for t in o.triangles.clone() {
                is_object[t] = true;
            }
            object_meshes.insert(o.instance_id, scene.mesh.subset(o.triangles.clone()));
        }
        let static_mesh = scene
            .mesh
            .subset((0..scene.mesh.num_triangles()).filter(|&t| !is_object[t]));
        let body = AgentBody {
            radius: config.navmesh.agent_radius,
            height: config.navmesh.agent_height,
            static_geometry: false,
            ..AgentBody::default()
        };
        Ok(PickPlaceEnv {
            ctx,
            config,
            body,
            static_mesh,
            object_meshes,
            render: RefCell::new(None),
            run: None,
            habitat_maps: HabitatMaps::default(),
        })
    }

    /// Renders `camera`'s view of the scene as physics has it now: static
    /// triangles plus each pickable object's triangles moved by its
    /// displacement, held ones hidden. The composed mesh and its rasterizer
    /// are rebuilt only when an object moved since the last frame, and then
    /// only the moved objects' triangles are transformed again.
    fn render_world(
        &self,
        world: &PhysicsWorld,
        camera: &homeseek_render::Camera,
        outputs: homeseek_render::Outputs,
    ) -> homeseek_render::Frame {
        let objects: Vec<ObjectView> = world
            .objects()
            .iter()
            .filter(|o| self.object_meshes.contains_key(&o.instance_id))
            .map(|o| (o.instance_id, o.displacement(), o.held))
            .collect();
        let mut cache = self.render.borrow_mut();
        if cache.as_ref().is_none_or(|c| c.objects != objects) {
            let mut moved = cache.take().map(|c| c.moved).unwrap_or_default();
            let mut mesh = self.static_mesh.clone();
            for &(id, displacement, held) in &objects {
                if held {
                    continue;
                }
                let stale = moved.get(&id).is_none_or(|(at, _)| *at != displacement);
                if stale {
                    let mut m = self.object_meshes[&id].clone();
                    m.transform(&displacement);
                    moved.insert(id, (displacement, m));
                }
                mesh.append(&moved[&id].1);
            }
            *cache = Some(RenderCache {
                objects,
                moved,
                raster: Rasterizer::owning(mesh, self.config.sensor.raster_options()),
            });
        }
        cache
            .as_ref()
            .expect("just built")
            .raster
            .render_with(camera, outputs)
    }

    /// The scene context, for as long as the context lives (the trait's
    /// [`Env::context`] lends it for as long as the env is borrowed).
    pub fn context(&self) -> &'a SceneContext {
        self.ctx
    }

    /// The physics world of the running episode.
    pub fn world(&self) -> Option<&PhysicsWorld> {
        self.run.as_ref().map(|r| &r.world)
    }

    /// The physics world of the running episode, to add or move objects.
    pub fn world_mut(&mut self) -> Option<&mut PhysicsWorld> {
        self.run.as_mut().map(|r| &mut r.world)
    }

    /// The magic pointer's view from the current pose with another yaw and tilt.
    pub fn view_with(&self, yaw: f32, tilt: f32) -> Option<PointerView> {
        let r = self.run.as_ref()?;
        Some(self.view_at(r.agent.pose.position, yaw, tilt))
    }

    fn view_at(&self, position: Point3, yaw: f32, tilt: f32) -> PointerView {
        let h = self.config.sensor.sensor_height;
        let base = self.config.sensor.camera_base(&AgentPose {
            position,
            yaw,
            tilt,
        });
        let camera = Pose::from_parts(
            (base.coords + Vector3::new(0.0, h, 0.0)).into(),
            yaw_rotation(yaw) * homeseek_geometry::math::pitch_rotation(tilt),
        );
        PointerView {
            camera,
            agent: Pose::from_parts(position.coords.into(), yaw_rotation(yaw)),
        }
    }

    /// The magic pointer (what it holds).
    pub fn pointer(&self) -> Option<&MagicPointer> {
        self.run.as_ref().map(|r| &r.pointer)
    }

    /// A scene object as physics has it now: a dynamic one's boxes moved by
    /// its displacement from where the home has it (a held one where it was
    /// last in the world), a static one as the scene has it.
    pub fn object_now(&self, instance_id: InstanceId) -> Option<homeseek_geometry::SceneObject> {
        let mut o = self.ctx.scene.object(instance_id)?.clone();
        if let Some(d) = self.displacement_of(instance_id) {
            o.aabb = o.aabb.transformed(&d);
            o.obb.center = d.transform_point(&o.obb.center);
            o.obb.rotation = d.rotation * o.obb.rotation;
        }
        Some(o)
    }

    /// A dynamic object's displacement from where the home has it.
    fn displacement_of(&self, instance_id: InstanceId) -> Option<Pose> {
        self.world()
            .and_then(|w| w.object(instance_id))
            .map(|s| s.displacement())
    }

    /// [`PickPlaceEnv::object_now`]'s box alone, without copying the object
    /// (the per-step phase test needs only it).
    fn bounds_now(&self, instance_id: InstanceId) -> Option<homeseek_geometry::Aabb> {
        let aabb = self.ctx.scene.object(instance_id)?.aabb;
        Some(match self.displacement_of(instance_id) {
            Some(d) => aabb.transformed(&d),
            None => aabb,
        })
    }

    /// Whether instance `id` (its box `bounds`) is in view, unoccluded and
    /// within the magic pointer's reach: any of a fan of 15 rays over the
    /// camera's field of view (5 across, 3 down from the crosshair) meets it
    /// first, or meets something standing on or against it, within the
    /// pointer's distance.
    fn sees_within_reach(&self, bounds: &homeseek_geometry::Aabb, id: InstanceId) -> bool {
        let (Some(r), Some(pose)) = (self.run.as_ref(), self.pose()) else {
            return false;
        };
        let near = bounds.expanded(0.05);
        let half = (self.config.sensor.hfov_deg * 0.5).to_radians();
        for i in 0..5 {
            for j in 0..3 {
                let yaw = pose.yaw + half * (i as f32 - 2.0) / 2.0;
                let tilt = pose.tilt - half * j as f32 / 2.0;
                let view = self.view_at(pose.position, yaw, tilt);
                let eye = Point3::from(view.camera.translation.vector);
                let dir = view.camera.rotation * -Vector3::z();
                let seen = r
                    .world
                    .cast_ray(&eye, &dir, r.pointer.distance)
                    .is_some_and(|h| h.instance_id == id || near.contains_point(&h.point));
                if seen {
                    return true;
                }
            }
        }
        false
    }

    /// The sticky per-phase measures after a step.
    fn update_phases(&mut self) {
        let Some(r) = self.run.as_ref() else { return };
        let (object, receptacle) = (r.object, r.receptacle);
        let holding = r.pointer.held() == Some(object);
        let bounds = |id| self.bounds_now(id);
        let found = r.found
            || (!holding && bounds(object).is_some_and(|b| self.sees_within_reach(&b, object)));
        let reached = r.reached
            || (holding
                && bounds(receptacle).is_some_and(|b| self.sees_within_reach(&b, receptacle)));
        let placed = r.placed
            || (r.grabbed
                && !holding
                && r.world.object(object).is_some_and(|o| {
                    let c = o.pose.translation.vector;
                    let d = ((c.x - r.receptacle_center.x).powi(2)
                        + (c.z - r.receptacle_center.z).powi(2))
                    .sqrt();
                    d <= self.config.success_distance && c.y > r.receptacle_top
                }));
        let r = self.run.as_mut().expect("checked above");
        (r.found, r.reached, r.placed) = (found, reached, placed);
    }
}

/// The measures' view of the agent now.
fn step_info(agent: &AgentRun) -> StepInfo {
    StepInfo {
        step: agent.steps,
        action: None,
        position: agent.pose.position,
        yaw: agent.pose.yaw,
        collided: false,
        stop_called: agent.stop_called,
        distance_to_goal: 0.0,
    }
}

impl Env for PickPlaceEnv<'_> {
    type Episode = PickPlaceEpisode;
    type Step = PickPlaceStep;
    type Metrics = PickPlaceMetrics;

    fn config(&self) -> &TaskConfig {
        &self.config
    }

    fn context(&self) -> &SceneContext {
        self.ctx
    }

    /// Starts an episode: physics built from the scene, the agent at the start.
    fn reset(&mut self, episode: &PickPlaceEpisode) -> Result<Observations, TaskError> {
        let bad = |problem: String| TaskError::InvalidEpisode {
            episode: episode.episode_id.clone(),
            problem,
        };
        let p = episode.start_position;
        if !p.iter().all(|v| v.is_finite()) {
            return Err(bad(format!("start_position {p:?} is not finite")));
        }
        let start_rotation = homeseek_geometry::math::quat_from_xyzw(episode.start_rotation)
            .ok_or_else(|| {
                bad(format!(
                    "start_rotation {:?} is not a rotation",
                    episode.start_rotation
                ))
            })?;
        let object = episode.object()?.object_id;
        let receptacle = episode.receptacle()?.object_id;
        let scene = &self.ctx.scene;
        let rec = scene
            .object(receptacle)
            .ok_or_else(|| bad(format!("receptacle {receptacle} is not in the scene")))?;
        let obj = scene
            .object(object)
            .ok_or_else(|| bad(format!("object {object} is not in the scene")))?;
        if !obj.pickable {
            return Err(bad(format!(
                "object {object} ({}) is not pickable",
                obj.category.name()
            )));
        }
        let nav = &self.ctx.nav;
        let start = Point3::new(p[0], p[1], p[2]);
        let position = nav.snap_point(&start)?.unwrap_or(start);
        let mut world = PhysicsWorld::from_scene(scene, PhysicsSettings::default())?;
        // An object the episode starts elsewhere than the home has it.
        let placed = episode.object()?;
        let home_pose = Pose::from_parts(obj.obb.center.coords.into(), obj.obb.rotation);
        let rotation =
            homeseek_geometry::math::quat_from_xyzw(placed.rotation).ok_or_else(|| {
                bad(format!(
                    "object rotation {:?} is not a rotation",
                    placed.rotation
                ))
            })?;
        let at = Vector3::from(placed.position);
        if !at.iter().all(|v| v.is_finite()) {
            return Err(bad(format!(
                "object position {:?} is not finite",
                placed.position
            )));
        }
        let moved = (at - home_pose.translation.vector).norm() > 1e-4
            || rotation.angle_to(&home_pose.rotation) > 1e-4;
        let mut object_center = obj.aabb.center();
        if moved {
            let pose = Pose::from_parts(at.into(), rotation);
            let shift = pose * home_pose.inverse();
            // Something must be under it (not the void below the floor or
            // beyond the walls), within 3 m.
            let bottom = shift.transform_point(&obj.aabb.center());
            let below = Point3::new(
                bottom.x,
                bottom.y - obj.aabb.extents().y * 0.5 - 0.001,
                bottom.z,
            );
            if world.cast_ray(&below, &-Vector3::y(), 3.0).is_none() {
                return Err(bad(format!(
                    "the object cannot start at {:?}: nothing is under it",
                    placed.position
                )));
            }
            world
                .place_object(object, &pose)
                .map_err(|e| bad(format!("the object cannot start there: {e}")))?;
            object_center = shift.transform_point(&object_center);
        }
        let snap = |q: &Point3| -> Result<Point3, TaskError> {
            nav.snap_point(q)?
                .ok_or_else(|| bad(format!("{q:?} is off the navmesh")))
        };
        let (os, rs) = (snap(&object_center)?, snap(&rec.aabb.center())?);
        let optimal = match (nav.find_path(&position, &os)?, nav.find_path(&os, &rs)?) {
            (Some(a), Some(b)) => a.length + b.length,
            _ => f32::INFINITY,
        };
        let agent = AgentRun::new(position, start_rotation);
        let mut occupancy = OccupancyCoverage::new(self.config.coverage_cell);
        let mut sight = SightCoverage::new(&self.ctx.map);
        let at_start = step_info(&agent);
        occupancy.reset(&at_start);
        sight.reset(&at_start);
        // Habitat draws an episode's goals and the shortest path to the
        // first onto its map; Habitat-Web's Pick-and-Place sources do not
        // record what its map drew, so this one draws no goals: the border,
        // the start and the trail, as Habitat draws them for any episode.
        let habitat_sight = if self.config.behaviour_metrics {
            let map = self.habitat_maps.at(nav, position.y)?;
            let mut h = HabitatSightCoverage::new(map, HabitatDrawing::default());
            h.reset(&at_start);
            Some(h)
        } else {
            None
        };
        self.run = Some(PpRun {
            agent,
            occupancy,
            sight,
            habitat_sight,
            receptacle,
            found: false,
            reached: false,
            placed: false,
            world,
            pointer: MagicPointer::default(),
            object,
            receptacle_center: rec.aabb.center(),
            // "Above its top": above its placement surface. Habitat-Web's
            // receptacles (plates, bins) have their surface at the top of
            // their box; a bed's headboard or a sofa's back does not.
            receptacle_top: rec
                .surfaces
                .iter()
                .map(|s| s.height())
                .fold(None, |m: Option<f32>, h| Some(m.map_or(h, |m| m.max(h))))
                .unwrap_or(rec.aabb.max.y),
            path: PathRatio::starting(optimal, position),
            grabbed: false,
            collisions: 0,
            tokens: episode.instruction.instruction_tokens.clone(),
        });
        self.observations()
    }

    /// Takes one action, then one physics tick.
    fn step(&mut self, action: Action) -> Result<PickPlaceStep, TaskError> {
        let id = TaskKind::PickPlace.id(action)?;
        if self.run.is_none() {
            return Err(TaskError::Lifecycle("step called before reset"));
        }
        self.run
            .as_ref()
            .expect("running")
            .agent
            .check_running(&self.config)?;
        let nav = &self.ctx.nav;
        let config = self.config.clone();
        let body = self.body;
        let view = {
            let r = self.run.as_ref().expect("running");
            self.view_at(r.agent.pose.position, r.agent.pose.yaw, r.agent.pose.tilt)
        };
        let run = self.run.as_mut().expect("running");
        let mut pointer = None;
        let world = &run.world;
        let did_collide = body_motion(&mut run.agent.pose, action, &config, nav, |end| {
            Ok(world.agent_collision(&body, end)?.is_none())
        })?;
        // Other actions are the body's motion, above; STOP is counted below.
        if action == Action::GrabRelease {
            let filter = |landing: &Point3| -> Result<(), String> {
                let snapped = nav
                    .snap_point(landing)
                    .map_err(|e| e.to_string())?
                    .ok_or_else(|| "the landing spot is off the navmesh".to_string())?;
                let r = nav.island_radius_at(&snapped).map_err(|e| e.to_string())?;
                if r < DROP_ISLAND_RADIUS {
                    return Err(format!(
                        "the landing spot's island radius {r:.2} m is under {DROP_ISLAND_RADIUS} m"
                    ));
                }
                Ok(())
            };
            let outcome = run
                .pointer
                .grab_or_release(&mut run.world, &view, &filter)?;
            if matches!(outcome, PointerOutcome::Grabbed { instance_id, .. } if instance_id == run.object)
            {
                run.grabbed = true;
            }
            pointer = Some(outcome);
        }
        if action != Action::Stop {
            run.world.step();
        }
        run.path.walk_to(run.agent.pose.position);
        if did_collide {
            run.collisions += 1;
        }
        run.agent.count(action, id, &config);
        let info = step_info(&run.agent);
        run.occupancy.update(&info);
        run.sight.update(&info);
        if let Some(h) = &mut run.habitat_sight {
            h.update(&info);
        }
        let done = run.agent.done(&config);
        self.update_phases();
        Ok(PickPlaceStep {
            observations: self.observations()?,
            done,
            collided: did_collide,
            pointer,
            metrics: self.metrics().expect("running"),
        })
    }

    fn observations_with(&self, sensor: &SensorConfig) -> Result<Observations, TaskError> {
        let r = self
            .run
            .as_ref()
            .ok_or(TaskError::Lifecycle("no episode"))?;
        r.agent.observations(
            sensor,
            |camera, outputs| self.render_world(&r.world, camera, outputs),
            0,
            r.tokens.clone(),
        )
    }

    /// The measures of the running episode.
    fn metrics(&self) -> Option<PickPlaceMetrics> {
        let r = self.run.as_ref()?;
        let o = r.world.object(r.object)?;
        let c = o.pose.translation.vector;
        let d =
            ((c.x - r.receptacle_center.x).powi(2) + (c.z - r.receptacle_center.z).powi(2)).sqrt();
        let holding = r.pointer.held().is_some();
        let success = r.agent.stop_called
            && !holding
            && d <= self.config.success_distance
            && c.y > r.receptacle_top;
        let success = if success { 1.0 } else { 0.0 };
        Some(PickPlaceMetrics {
            steps: r.agent.steps,
            success,
            spl: success * r.path.ratio(),
            object_to_receptacle: d,
            holding,
            grabbed: r.grabbed,
            collisions: r.collisions,
            path_length: r.path.walked(),
            locobot_seconds: r.agent.locobot,
            found: r.found,
            reached_receptacle: r.reached,
            placed: r.placed,
            occupancy_coverage: r.occupancy.value(),
            sight_coverage: r.sight.value(),
            habitat_sight_coverage: r.habitat_sight.as_ref().map_or(0.0, |h| h.value()),
            habitat_occupancy_coverage: r.habitat_sight.as_ref().map_or(0.0, |h| h.occupancy()),
        })
    }

    fn pose(&self) -> Option<AgentPose> {
        self.run.as_ref().map(|r| r.agent.pose)
    }

    fn done(&self) -> bool {
        self.run.as_ref().is_none_or(|r| r.agent.done(&self.config))
    }

    /// The current state as a replay step (agent and object states).
    fn record(&self, action: Action) -> Option<ReplayStep> {
        let r = self.run.as_ref()?;
        let objects = r
            .world
            .objects()
            .iter()
            .map(|o| ObjectStateRecord {
                object_id: o.instance_id,
                translation: {
                    let t = o.pose.translation.vector;
                    [t.x, t.y, t.z]
                },
                rotation: homeseek_geometry::math::quat_to_xyzw(&o.pose.rotation),
                motion_type: Some(if o.held { "HELD" } else { "DYNAMIC" }.into()),
            })
            .collect();
        let mut extra = BTreeMap::new();
        extra.insert(
            "gripped_object_id".to_string(),
            serde_json::json!(r.pointer.held().map_or(-1, |h| i64::from(h.get()))),
        );
        Some(ReplayStep {
            action: action.name().into(),
            agent_state: Some(r.agent.state_record()),
            object_states: Some(objects),
            collision: None,
            extra,
        })
    }
}
