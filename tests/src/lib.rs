//! # homeseek-tests
//!
//! Cross-crate integration tests live in `tests/tests/`. The library holds
//! only the determinism probe: built as a `wasm32-unknown-unknown` cdylib and
//! run under Node by `.ci/run`, it must give the same scene fingerprints as
//! the native build (`tests/tests/determinism.rs` holds the golden values),
//! the same physics (object poses after a scripted sequence of throws, a
//! grab and a release), and the same ObjectNav episodes (navmesh, episode
//! generation, exact geodesics, the demonstrators, every measure and every
//! rendered RGB, depth and semantic pixel): what the browser client runs.

use homeseek_geometry::ObjectCategory;
use homeseek_geometry::math::{Point3, Pose, Vector3, yaw_rotation};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_physics::{
    AnyLanding, MagicPointer, ObjectSpec, PhysicsSettings, PhysicsWorld, PointerOutcome,
    PointerView,
};

/// The fingerprint of the default-parameter home with `rooms` rooms for
/// `seed`, or 0 when generation fails. Exported unmangled for the wasm probe.
#[allow(unsafe_code)] // `no_mangle` is the only way to export a plain wasm function
#[unsafe(no_mangle)]
pub extern "C" fn homeseek_home_fingerprint(seed: u64, rooms: u32) -> u64 {
    let params = HomeParams {
        rooms: rooms as usize,
        ..HomeParams::default()
    };
    generate_home(&params, seed).map_or(0, |s| s.fingerprint())
}

/// The physics fingerprint ([`PhysicsWorld::state_hash`]) of the 6-room home
/// for `seed` after a scripted sequence: 12 boxes dropped and thrown, `ticks`
/// ticks, the first scene object grabbed from above and placed on the
/// surface a camera 1 m above it sees 1.2 rad down, 60 more ticks. 0 when any step fails. Exported unmangled for the wasm probe.
#[allow(unsafe_code)] // `no_mangle` is the only way to export a plain wasm function
#[unsafe(no_mangle)]
pub extern "C" fn homeseek_physics_fingerprint(seed: u64, ticks: u32) -> u64 {
    physics_sequence(seed, ticks).unwrap_or(0)
}

fn physics_sequence(seed: u64, ticks: u32) -> Option<u64> {
    let scene = generate_home(&HomeParams::default(), seed).ok()?;
    let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default()).ok()?;
    // A fixed, portable sequence of spots: no RNG, only exact arithmetic.
    let mut spawned = 0u32;
    let mut k = 0u32;
    while spawned < 12 && k < 400 {
        let room = &scene.rooms[(k as usize) % scene.rooms.len()];
        let a = room.aabb.expanded(-0.4);
        let fx = ((k * 37) % 100) as f32 / 100.0;
        let fz = ((k * 61) % 100) as f32 / 100.0;
        let p = Point3::new(
            a.min.x + fx * (a.max.x - a.min.x),
            0.6 + (k % 5) as f32 * 0.3,
            a.min.z + fz * (a.max.z - a.min.z),
        );
        let pose = Pose::from_parts(p.coords.into(), yaw_rotation(k as f32 * 0.5));
        let half = Vector3::new(0.05, 0.07, 0.04);
        let id = homeseek_geometry::InstanceId(10_000 + k);
        k += 1;
        if world
            .spawn(ObjectSpec::cuboid(id, ObjectCategory::Box, half, pose))
            .is_ok()
        {
            let v = Vector3::new(3.0 - (k % 7) as f32, 1.0, (k % 5) as f32 - 2.0);
            world.set_object_velocity(id, &v).ok()?;
            spawned += 1;
        }
    }
    for _ in 0..ticks {
        world.step();
    }
    let first = world
        .objects()
        .into_iter()
        .find(|o| o.instance_id.get() < 10_000)?;
    let t = first.pose.translation.vector;
    let down = Pose::from_parts(
        Vector3::new(t.x, t.y + 0.6, t.z).into(),
        homeseek_geometry::Rotation::from_euler_angles(-core::f32::consts::FRAC_PI_2, 0.0, 0.0),
    );
    let agent = Pose::from_parts(Vector3::new(t.x, 0.0, t.z).into(), yaw_rotation(0.0));
    let mut pointer = MagicPointer::default();
    let view = PointerView {
        camera: down,
        agent,
    };
    if !matches!(
        pointer.grab(&mut world, &view).ok()?,
        PointerOutcome::Grabbed { .. }
    ) {
        return None;
    }
    // Release aimed at whatever surface is 1.2 m down and ahead: a placement
    // on an upward surface, so the footprint program (Clarabel) runs too.
    let aim = Pose::from_parts(
        Vector3::new(t.x, t.y + 1.0, t.z).into(),
        homeseek_geometry::Rotation::from_euler_angles(-1.2, 0.0, 0.0),
    );
    let view = PointerView { camera: aim, agent };
    let released = pointer.release(&mut world, &view, &AnyLanding).ok()?;
    if !matches!(
        released,
        PointerOutcome::Released {
            support: Some(_),
            ..
        }
    ) {
        return None;
    }
    for _ in 0..60 {
        world.step();
    }
    Some(world.state_hash())
}

/// The ObjectNav fingerprint of the 4-room home for `seed`: its navmesh,
/// `episodes` generated episodes, each played by the shortest-path
/// demonstrator and the explorer with 24×24 RGB-D and semantic sensors; an
/// FNV-1a hash over every step's pose and observation bits and every
/// episode's measures. 0 when any step fails. Exported unmangled for the
/// wasm probe.
#[allow(unsafe_code)] // `no_mangle` is the only way to export a plain wasm function
#[unsafe(no_mangle)]
pub extern "C" fn homeseek_objectnav_fingerprint(seed: u64, episodes: u32) -> u64 {
    objectnav_sequence(seed, episodes as usize).unwrap_or(0)
}

/// FNV-1a, 64 bits.
struct Fnv(u64);

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ u64::from(x)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f32s(&mut self, v: &[f32]) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
    fn u32s(&mut self, v: &[u32]) {
        for x in v {
            self.bytes(&x.to_le_bytes());
        }
    }
}

fn objectnav_sequence(seed: u64, count: usize) -> Option<u64> {
    use homeseek_tasks::{
        Env, Explorer, ObjectNavEnv, ObjectNavGenParams, Observations, SceneContext, TaskConfig,
        TaskKind, objectnav_dataset, replay_labels, shortest_path_demo,
    };
    let scene = generate_home(
        &HomeParams {
            rooms: 4,
            ..HomeParams::default()
        },
        seed,
    )
    .ok()?;
    let mut config = TaskConfig::objectnav().with_resolution(24, 24);
    config.sensor.semantic = true;
    let ctx = SceneContext::new(scene, &config).ok()?;
    let mut rng = rand_pcg::Pcg64Mcg::new(u128::from(seed) | 1);
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/probe.glb",
        count,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .ok()?;
    d.resolve_goals().ok()?;
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    h.bytes(&ctx.nav.to_bytes());
    let mut blind = ObjectNavEnv::new(&ctx, {
        let mut b = config.clone();
        b.sensor.rgb = false;
        b.sensor.depth = false;
        b.sensor.semantic = false;
        b
    })
    .ok()?;
    let mut seeing = ObjectNavEnv::new(&ctx, config).ok()?;
    let explorer = Explorer::default();
    let frame = |h: &mut Fnv, o: &Observations| {
        for p in o.rgb.iter().flatten() {
            h.bytes(p);
        }
        h.f32s(o.depth.as_deref().unwrap_or_default());
        h.u32s(o.semantic.as_deref().unwrap_or_default());
        h.f32s(&o.gps);
        h.f32s(&[o.compass]);
    };
    for e in &d.episodes {
        for demo in [
            shortest_path_demo(&mut blind, e).ok()?,
            explorer.demonstrate(&mut blind, e).ok()?,
        ] {
            let m = &demo.metrics;
            h.u32s(&[m.steps, m.peeks, m.panoramic_turns, m.collisions]);
            h.f32s(&[
                m.distance_to_goal,
                m.success,
                m.spl,
                m.soft_spl,
                m.occupancy_coverage,
                m.sight_coverage,
                m.goal_room_time,
                m.beeline,
                m.path_length,
            ]);
            // The recorded actions again, now rendering every view.
            let labels =
                replay_labels(TaskKind::ObjectNav, demo.episode.reference_replay.as_ref()?).ok()?;
            let first = seeing.reset(e).ok()?;
            frame(&mut h, &first);
            for a in labels {
                let r = seeing.step_id(a).ok()?;
                frame(&mut h, &r.observations);
                let p = seeing.pose()?;
                h.f32s(&[p.position.x, p.position.y, p.position.z, p.yaw, p.tilt]);
                if r.done {
                    break;
                }
            }
        }
    }
    Some(h.0)
}
