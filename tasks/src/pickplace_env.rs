//! The Pick-and-Place environment and its shortest-path demonstrator.
//!
//! Motion follows Habitat-Web's client: 0.15 m moves (forward and
//! backward) through the navmesh with sliding, then the agent's cylinder is
//! contact-tested at the target and a blocked move is skipped and reported as
//! a collision; 5° turns and looks; `GRAB_RELEASE` is the magic pointer of
//! `homeseek-physics`; every action advances physics by one 50 ms tick.

use std::collections::BTreeMap;

use homeseek_geometry::math::{Point3, Pose, Rotation, Vector3, yaw_of, yaw_rotation};
use homeseek_geometry::{RayCaster, TriMesh};
use homeseek_nav::motion::collided;
use homeseek_nav::{FollowerAction, GreedyGeodesicFollower};
use homeseek_physics::{
    AgentBody, MagicPointer, PhysicsSettings, PhysicsWorld, PointerOutcome, PointerView,
};
use homeseek_render::Rasterizer;

use crate::action::{Action, TaskKind};
use crate::env::{AgentPose, Observations, SceneContext, SensorConfig, TaskConfig};
use crate::episode::{AgentStateRecord, ObjectStateRecord, ReplayStep};
use crate::error::TaskError;
use crate::generate::{ObjectNavGenParams, view_points};
use crate::pickplace::PickPlaceEpisode;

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

struct PpRun {
    world: PhysicsWorld,
    pointer: MagicPointer,
    start: Point3,
    start_rotation: Rotation,
    pose: AgentPose,
    steps: u32,
    stop_called: bool,
    previous_action: Option<u32>,
    object: u32,
    receptacle_center: Point3,
    receptacle_top: f32,
    optimal: f32,
    walked: f32,
    grabbed: bool,
    collisions: u32,
    locobot: f32,
    tokens: Vec<u32>,
}

/// A Pick-and-Place environment over one [`SceneContext`].
pub struct PickPlaceEnv<'a> {
    ctx: &'a SceneContext,
    config: TaskConfig,
    body: AgentBody,
    static_mesh: TriMesh,
    object_meshes: BTreeMap<u32, TriMesh>,
    run: Option<PpRun>,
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
        let mut static_mesh = TriMesh::new();
        let mut object_meshes = BTreeMap::new();
        let mut is_object = vec![false; scene.mesh.num_triangles()];
        for o in scene.objects.iter().filter(|o| o.pickable) {
            let mut m = TriMesh::new();
            for t in o.triangles.clone() {
                is_object[t] = true;
                push_triangle(&mut m, &scene.mesh, t);
            }
            object_meshes.insert(o.instance_id, m);
        }
        for (t, owned) in is_object.iter().enumerate() {
            if !owned {
                push_triangle(&mut static_mesh, &scene.mesh, t);
            }
        }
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

    /// The physics world of the running episode.
    pub fn world(&self) -> Option<&PhysicsWorld> {
        self.run.as_ref().map(|r| &r.world)
    }

    /// The physics world of the running episode, to add or move objects.
    pub fn world_mut(&mut self) -> Option<&mut PhysicsWorld> {
        self.run.as_mut().map(|r| &mut r.world)
    }

    /// The agent's pose.
    pub fn pose(&self) -> Option<AgentPose> {
        self.run.as_ref().map(|r| r.pose)
    }

    /// The magic pointer's view from the current pose with another yaw and tilt.
    pub fn view_with(&self, yaw: f32, tilt: f32) -> Option<PointerView> {
        let r = self.run.as_ref()?;
        Some(self.view_at(r.pose.position, yaw, tilt))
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

    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        self.run
            .as_ref()
            .is_none_or(|r| r.stop_called || r.steps >= self.config.max_steps)
    }

    /// Starts an episode: physics built from the scene, the agent at the start.
    pub fn reset(&mut self, episode: &PickPlaceEpisode) -> Result<Observations, TaskError> {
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
        let world = PhysicsWorld::from_scene(scene, PhysicsSettings::default())?;
        let snap = |q: &Point3| -> Result<Point3, TaskError> {
            nav.snap_point(q)?
                .ok_or_else(|| bad(format!("{q:?} is off the navmesh")))
        };
        let (os, rs) = (snap(&obj.aabb.center())?, snap(&rec.aabb.center())?);
        let optimal = match (nav.find_path(&position, &os)?, nav.find_path(&os, &rs)?) {
            (Some(a), Some(b)) => a.length + b.length,
            _ => f32::INFINITY,
        };
        self.run = Some(PpRun {
            world,
            pointer: MagicPointer::default(),
            start: position,
            start_rotation,
            pose: AgentPose {
                position,
                yaw: yaw_of(&start_rotation),
                tilt: 0.0,
            },
            steps: 0,
            stop_called: false,
            previous_action: None,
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
            optimal,
            walked: 0.0,
            grabbed: false,
            collisions: 0,
            locobot: 0.0,
            tokens: episode.instruction.instruction_tokens.clone(),
        });
        self.observe()
    }

    /// Takes the action with this id (Pick-and-Place's action space).
    pub fn step_id(&mut self, id: u32) -> Result<PickPlaceStep, TaskError> {
        let action = TaskKind::PickPlace.action(id)?;
        self.step(action)
    }

    /// Takes one action, then one physics tick.
    pub fn step(&mut self, action: Action) -> Result<PickPlaceStep, TaskError> {
        let id = TaskKind::PickPlace.id(action)?;
        if self.run.is_none() {
            return Err(TaskError::Lifecycle("step called before reset"));
        }
        if self.done() {
            return Err(TaskError::Lifecycle(
                "step called after the episode ended; call reset",
            ));
        }
        let nav = &self.ctx.nav;
        let config = self.config.clone();
        let body = self.body;
        let view = {
            let r = self.run.as_ref().expect("running");
            self.view_at(r.pose.position, r.pose.yaw, r.pose.tilt)
        };
        let run = self.run.as_mut().expect("running");
        let mut did_collide = false;
        let mut pointer = None;
        let before = run.pose.position;
        match action {
            Action::MoveForward | Action::MoveBackward => {
                let sign = if action == Action::MoveForward {
                    -1.0
                } else {
                    1.0
                };
                let end = run.pose.position
                    + run.pose.rotation() * Vector3::new(0.0, 0.0, sign * config.forward_step);
                let filtered = nav.try_step(&run.pose.position, &end, config.allow_sliding)?;
                if run.world.agent_collision(&body, &filtered)?.is_some() {
                    did_collide = true;
                } else {
                    did_collide = collided(&run.pose.position, &end, &filtered);
                    run.pose.position = filtered;
                }
            }
            Action::TurnLeft | Action::TurnRight => {
                let sign = if action == Action::TurnLeft {
                    1.0
                } else {
                    -1.0
                };
                let tau = core::f32::consts::TAU;
                run.pose.yaw = (run.pose.yaw + sign * config.turn_deg.to_radians()).rem_euclid(tau);
            }
            Action::LookUp => run.pose.tilt += config.tilt_deg.to_radians(),
            Action::LookDown => run.pose.tilt -= config.tilt_deg.to_radians(),
            Action::GrabRelease => {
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
            Action::NoOp => {}
            Action::Stop => run.stop_called = true,
        }
        if action != Action::Stop {
            run.world.step();
        }
        run.walked += (run.pose.position - before).norm();
        if did_collide {
            run.collisions += 1;
        }
        run.steps += 1;
        run.previous_action = Some(id);
        run.locobot +=
            crate::behavior::locobot_seconds(action, config.turn_deg, config.forward_step);
        let done = run.stop_called || run.steps >= config.max_steps;
        Ok(PickPlaceStep {
            observations: self.observe()?,
            done,
            collided: did_collide,
            pointer,
            metrics: self.metrics().expect("running"),
        })
    }

    /// The measures of the running episode.
    pub fn metrics(&self) -> Option<PickPlaceMetrics> {
        let r = self.run.as_ref()?;
        let o = r.world.object(r.object)?;
        let c = o.pose.translation.vector;
        let d =
            ((c.x - r.receptacle_center.x).powi(2) + (c.z - r.receptacle_center.z).powi(2)).sqrt();
        let holding = r.pointer.held().is_some();
        let success = r.stop_called
            && !holding
            && d <= self.config.success_distance
            && c.y > r.receptacle_top;
        let success = if success { 1.0 } else { 0.0 };
        let ratio = if !r.optimal.is_finite() {
            0.0
        } else if r.optimal <= 0.0 && r.walked <= 0.0 {
            1.0
        } else {
            r.optimal / r.optimal.max(r.walked)
        };
        Some(PickPlaceMetrics {
            steps: r.steps,
            success,
            spl: success * ratio,
            object_to_receptacle: d,
            holding,
            grabbed: r.grabbed,
            collisions: r.collisions,
            path_length: r.walked,
            locobot_seconds: r.locobot,
        })
    }

    /// The current state as a replay step (agent and object states).
    pub fn record(&self, action: Action) -> Option<ReplayStep> {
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
            serde_json::json!(r.pointer.held().map_or(-1, |h| h as i64)),
        );
        Some(ReplayStep {
            action: action.name().into(),
            agent_state: Some(AgentStateRecord::new(&r.pose.position, &r.pose.rotation())),
            object_states: Some(objects),
            collision: None,
            extra,
        })
    }

    fn observe(&self) -> Result<Observations, TaskError> {
        let r = self
            .run
            .as_ref()
            .ok_or(TaskError::Lifecycle("no episode"))?;
        let s = &self.config.sensor;
        let (rgb, depth, semantic) = crate::env::render_sensors(s, &r.pose, |camera| {
            // The scene as physics has it now: static triangles plus each
            // object's triangles moved by its displacement (held ones hidden).
            let mut mesh = self.static_mesh.clone();
            for o in r.world.objects() {
                if o.held {
                    continue;
                }
                if let Some(m) = self.object_meshes.get(&o.instance_id) {
                    let mut moved = m.clone();
                    moved.transform(&o.displacement());
                    mesh.append(&moved);
                }
            }
            Rasterizer::new(&mesh).render(camera)
        })?;
        Ok(Observations {
            size: [s.width, s.height],
            rgb,
            depth,
            semantic,
            gps: crate::sensors::gps(&r.start, &r.start_rotation, &r.pose.position),
            compass: crate::sensors::compass(&r.start_rotation, &r.pose.rotation()),
            objectgoal: 0,
            instruction_tokens: r.tokens.clone(),
            previous_action: r.previous_action,
        })
    }
}

fn push_triangle(dst: &mut TriMesh, src: &TriMesh, t: usize) {
    let tri = src.triangles[t];
    let base = dst.positions.len() as u32;
    for &v in &tri {
        dst.positions.push(src.positions[v as usize]);
        dst.colors.push(src.colors[v as usize]);
    }
    dst.triangles.push([base, base + 1, base + 2]);
    dst.triangle_instances.push(src.triangle_instances[t]);
}

/// A finished Pick-and-Place demonstration.
#[derive(Clone, Debug)]
pub struct PickPlaceDemonstration {
    /// The episode with its `reference_replay`.
    pub episode: PickPlaceEpisode,
    /// The final measures.
    pub metrics: PickPlaceMetrics,
}

/// The Pick-and-Place shortest-path demonstrator the paper's users asked
/// for: navigate to the object, turn and tilt until the crosshair is on it,
/// grab, navigate to the receptacle, turn and tilt until the crosshair is on
/// its top, release, wait for physics to settle it (10 NO_OPs), STOP.
///
/// Navigation is the greedy geodesic follower with the task's 0.15 m and 5°
/// steps; aiming searches the turn and tilt combinations near the target
/// for the fewest actions that put the pointer on it. An episode it cannot
/// finish in the step limit is an error naming it.
pub fn pickplace_shortest_path_demo(
    env: &mut PickPlaceEnv<'_>,
    episode: &PickPlaceEpisode,
) -> Result<PickPlaceDemonstration, TaskError> {
    env.reset(episode)?;
    let fail = |problem: String| TaskError::Generation {
        scene: episode.scene_id.clone(),
        problem: format!("episode {}: {problem}", episode.episode_id),
    };
    let mut replay = vec![env.record(Action::Stop).expect("running")];
    let object = episode.object()?.object_id;
    let receptacle = episode.receptacle()?.object_id;
    let scene = &env.context().scene;
    let obj = scene.object(object).expect("checked by reset");
    let rec = scene.object(receptacle).expect("checked by reset");

    let mut act = |env: &mut PickPlaceEnv<'_>, a: Action, replay: &mut Vec<ReplayStep>| {
        let r = env.step(a)?;
        let mut s = env.record(a).expect("running");
        s.collision = Some(r.collided);
        replay.push(s);
        Ok::<PickPlaceStep, TaskError>(r)
    };

    // Where to stand: the navigable points within 0.9 m from which a camera
    // at the task's height sees the object (the ObjectNav view-point rule),
    // so the walk never ends on the wrong side of a wall.
    let caster = RayCaster::new(&scene.mesh);
    let vp_params = ObjectNavGenParams {
        sensor_height: env.config().sensor.sensor_height,
        view_max_distance: 0.9,
        ..ObjectNavGenParams::default()
    };
    // Of those, the ones nearest the object's centre (within 25 cm of the
    // nearest), so a long sofa is approached at its middle.
    let stands = |o: &homeseek_geometry::SceneObject| -> Result<Vec<Point3>, TaskError> {
        let vps = view_points(scene, &env.context().nav, &caster, o, &vp_params)?;
        let c = o.aabb.center();
        let flat = |p: &Point3| ((p.x - c.x).powi(2) + (p.z - c.z).powi(2)).sqrt();
        let pts: Vec<Point3> = vps
            .iter()
            .map(|v| Point3::from(v.agent_state.position))
            .collect();
        let nearest = pts.iter().map(flat).fold(f32::INFINITY, f32::min);
        let near: Vec<Point3> = pts
            .into_iter()
            .filter(|p| flat(p) <= nearest + 0.25)
            .collect();
        Ok(if near.is_empty() { vec![c] } else { near })
    };
    let object_stands = stands(obj)?;
    let receptacle_stands = stands(rec)?;

    // 1. To the object, grab it.
    let grabbed = approach_and_act(env, &object_stands, &mut replay, &mut act, |env, view| {
        let r = env.run.as_ref().expect("running");
        matches!(r.pointer.aim(&r.world, view), Ok(PointerOutcome::Grabbed { instance_id, .. }) if instance_id == object)
    })?;
    if !matches!(grabbed, Some(PointerOutcome::Grabbed { .. })) {
        return Err(fail(format!("could not grab object {object}: {grabbed:?}")));
    }

    // 2. To the receptacle, release onto its top.
    let surface = rec
        .surfaces
        .iter()
        .max_by(|a, b| {
            let e = |s: &homeseek_geometry::Surface| s.aabb.extents().x * s.aabb.extents().z;
            e(a).total_cmp(&e(b))
        })
        .ok_or_else(|| fail(format!("receptacle {receptacle} has no surface")))?;
    let (lo, hi) = (surface.aabb.min, surface.aabb.max);
    let y = surface.height();
    let center = rec.aabb.center();
    let released = approach_and_act(
        env,
        &receptacle_stands,
        &mut replay,
        &mut act,
        |env, view| {
            let r = env.run.as_ref().expect("running");
            let origin = Point3::from(view.camera.translation.vector);
            let dir = view.camera.rotation * -Vector3::z();
            r.world
                .cast_ray(&origin, &dir, r.pointer.distance)
                .is_some_and(|h| {
                    h.instance_id == receptacle
                        && h.normal.y >= r.pointer.min_support_normal
                        && (h.point.y - y).abs() < 0.02
                        && h.point.x > lo.x + 0.08
                        && h.point.x < hi.x - 0.08
                        && h.point.z > lo.z + 0.08
                        && h.point.z < hi.z - 0.08
                        && ((h.point.x - center.x).powi(2) + (h.point.z - center.z).powi(2)).sqrt()
                            < 0.45
                })
        },
    )?;
    if !matches!(released, Some(PointerOutcome::Released { .. })) {
        return Err(fail(format!(
            "could not release on receptacle {receptacle}: {released:?}"
        )));
    }
    for _ in 0..10 {
        act(env, Action::NoOp, &mut replay)?;
    }
    let last = act(env, Action::Stop, &mut replay)?;
    let mut episode = episode.clone();
    episode.reference_replay = Some(replay);
    Ok(PickPlaceDemonstration {
        episode,
        metrics: last.metrics,
    })
}

type Act<'x> = dyn FnMut(&mut PickPlaceEnv<'_>, Action, &mut Vec<ReplayStep>) -> Result<PickPlaceStep, TaskError>
    + 'x;

/// Follows the geodesic to the navmesh points nearest `targets` until within
/// `radius` of one.
fn walk_to(
    env: &mut PickPlaceEnv<'_>,
    targets: &[Point3],
    radius: f32,
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
) -> Result<(), TaskError> {
    let nav = &env.context().nav;
    let mut goals = Vec::new();
    for t in targets {
        if let Some(p) = nav.snap_point(t)? {
            goals.push(p);
        }
    }
    let field = nav.geodesic_field(&goals)?;
    let mut follower = GreedyGeodesicFollower::with_goal_radius(radius);
    follower.forward = env.config().forward_step;
    follower.turn = env.config().turn_deg.to_radians();
    follower.sliding = env.config().allow_sliding;
    let mut blocked = 0;
    loop {
        if env.done() {
            return Err(TaskError::Lifecycle("the step limit ran out while walking"));
        }
        let pose = env.pose().expect("running");
        let next = follower.next_action(nav, &field, &pose.position, pose.yaw)?;
        let a = match next {
            FollowerAction::Stop => return Ok(()),
            FollowerAction::MoveForward => Action::MoveForward,
            FollowerAction::TurnLeft => Action::TurnLeft,
            FollowerAction::TurnRight => Action::TurnRight,
        };
        let r = act(env, a, replay)?;
        if r.collided {
            blocked += 1;
            if blocked > 40 {
                return Ok(()); // something dynamic is in the way: aim from here
            }
        }
    }
}

/// Walks toward `targets` (stopping 0.35 m, then 0.2 m, then 0.1 m from the
/// nearest), and from each stop aims and acts; returns the pointer's outcome
/// of the first `GRAB_RELEASE` that grabbed or released, else the last one.
fn approach_and_act(
    env: &mut PickPlaceEnv<'_>,
    targets: &[Point3],
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
    hits: impl Fn(&PickPlaceEnv<'_>, &PointerView) -> bool,
) -> Result<Option<PointerOutcome>, TaskError> {
    let mut last = None;
    for radius in [0.35, 0.2, 0.1] {
        walk_to(env, targets, radius, replay, act)?;
        if let Some(outcome) = aim_and_act(env, replay, act, &hits)? {
            if matches!(
                outcome,
                PointerOutcome::Grabbed { .. } | PointerOutcome::Released { .. }
            ) {
                return Ok(Some(outcome));
            }
            last = Some(outcome);
        }
    }
    Ok(last)
}

/// Finds the fewest turns and looks from the current pose after which `hits`
/// holds, takes them and then `GRAB_RELEASE`; `None` when nothing from here works.
fn aim_and_act(
    env: &mut PickPlaceEnv<'_>,
    replay: &mut Vec<ReplayStep>,
    act: &mut Act<'_>,
    hits: &impl Fn(&PickPlaceEnv<'_>, &PointerView) -> bool,
) -> Result<Option<PointerOutcome>, TaskError> {
    let turn = env.config().turn_deg.to_radians();
    let tilt = env.config().tilt_deg.to_radians();
    let pose = env.pose().expect("running");
    let mut best: Option<(i32, i32, i32)> = None; // (cost, turns, looks)
    let max_turn = (core::f32::consts::PI / turn).ceil() as i32;
    let now = (pose.tilt / tilt).round() as i32;
    for k in -max_turn..=max_turn {
        for j in -14..=8 {
            let looks = j - now;
            let cost = k.abs() + looks.abs();
            if best.is_some_and(|b| b.0 <= cost) {
                continue;
            }
            let view = env
                .view_with(pose.yaw + k as f32 * turn, j as f32 * tilt)
                .expect("running");
            if hits(env, &view) {
                best = Some((cost, k, looks));
            }
        }
    }
    let Some((_, k, looks)) = best else {
        return Ok(None);
    };
    let t = if k > 0 {
        Action::TurnLeft
    } else {
        Action::TurnRight
    };
    for _ in 0..k.abs() {
        act(env, t, replay)?;
    }
    let l = if looks > 0 {
        Action::LookUp
    } else {
        Action::LookDown
    };
    for _ in 0..looks.abs() {
        act(env, l, replay)?;
    }
    Ok(act(env, Action::GrabRelease, replay)?.pointer)
}
