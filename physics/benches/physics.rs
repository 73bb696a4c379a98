//! Cost of one 50 ms tick.
//!
//! - `plane_50_boxes/*`: the pybullet peer's scene A (a ground plane and 50
//!   boxes of 0.2 m and 1 kg dropped in 5 layers of 10 with jitter), 1000
//!   ticks from the drop, as `reference/peers/physics/bullet_bench.py` runs it
//!   (pybullet: 1.26 ms per 0.05 s step on this machine).
//! - `home_50_objects/*`: a generated home with its own pickables plus
//!   clutter up to 50 dynamic objects, dropped from 0.5-2 m; the first 2 s
//!   after the drop (`settling`) and after everything rests (`at_rest`).
//!
//! Determinism (`enhanced-determinism`) is on in every run, as it is in the crate.

use homeseek_geometry::InstanceId;
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use homeseek_geometry::math::{Point3, Pose, Vector3, yaw_rotation};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{Aabb, Level, ObjectCategory, Scene, SceneObject, Support, TriMesh};
use homeseek_geometry::{Obb, Room, RoomCategory};
use homeseek_physics::{ObjectSpec, PhysicsError, PhysicsSettings, PhysicsWorld};
use rand_core::Rng;
use rand_pcg::Pcg64Mcg;

fn unit(rng: &mut Pcg64Mcg) -> f32 {
    (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32
}

#[path = "../tests/common/mod.rs"]
mod common;

/// A 40 m × 40 m ground slab, top at y = 0.
fn plane() -> Scene {
    let mut mesh = TriMesh::new();
    let aabb = Aabb::new(
        Point3::new(-20.0, -0.5, -20.0),
        Point3::new(20.0, 0.0, 20.0),
    );
    let triangles = common::push_box(&mut mesh, &aabb, InstanceId(1));
    Scene {
        name: "plane".into(),
        mesh,
        levels: vec![Level {
            index: 0,
            floor_y: 0.0,
            ceiling_y: 10.0,
        }],
        rooms: vec![Room {
            id: 1,
            category: RoomCategory::Other,
            level: 0,
            aabb,
        }],
        objects: vec![SceneObject {
            instance_id: InstanceId(1),
            category: ObjectCategory::Floor,
            aabb,
            obb: Obb::from_aabb(&aabb),
            room: Some(1),
            level: 0,
            pickable: false,
            receptacle: false,
            support: Support::Unknown,
            surfaces: Vec::new(),
            triangles,
        }],
        credits: Vec::new(),
    }
}

fn boxes_world(settings: PhysicsSettings) -> PhysicsWorld {
    let mut world = PhysicsWorld::from_scene(&plane(), settings).unwrap();
    let mut rng = Pcg64Mcg::new(7);
    let mut id = 100;
    for layer in 0..5 {
        for i in 0..10 {
            // pybullet lets the jittered boxes start interpenetrating; our
            // spawn refuses that, so a refused box draws its jitter again.
            loop {
                let x = (i % 5) as f32 * 0.3 - 0.6 + (unit(&mut rng) - 0.5) * 0.1;
                let z = (i / 5) as f32 * 0.3 - 0.15 + (unit(&mut rng) - 0.5) * 0.1;
                let y = 0.1 + 0.25 * layer as f32 + 0.02;
                let pose = Pose::from_parts(
                    Point3::new(x, y, z).coords.into(),
                    yaw_rotation(unit(&mut rng) * std::f32::consts::PI),
                );
                let half = Vector3::new(0.1, 0.1, 0.1);
                let mut spec = ObjectSpec::cuboid(InstanceId(id), ObjectCategory::Box, half, pose);
                spec.mass = Some(1.0);
                match world.spawn(spec) {
                    Ok(()) => break,
                    Err(PhysicsError::SpawnBlocked { .. }) => continue,
                    Err(e) => panic!("{e}"),
                }
            }
            id += 1;
        }
    }
    world
}

fn home_world() -> PhysicsWorld {
    let scene = generate_home(&HomeParams::default(), 7).unwrap();
    let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default()).unwrap();
    let mut rng = Pcg64Mcg::new(99);
    let mut id = 10_000;
    while world.objects().len() < 50 {
        let room =
            &scene.rooms[(unit(&mut rng) * scene.rooms.len() as f32) as usize % scene.rooms.len()];
        let a = room.aabb.expanded(-0.4);
        let p = Point3::new(
            a.min.x + unit(&mut rng) * (a.max.x - a.min.x),
            0.5 + unit(&mut rng) * 1.5,
            a.min.z + unit(&mut rng) * (a.max.z - a.min.z),
        );
        let half = Vector3::new(0.04, 0.06, 0.04) + Vector3::repeat(unit(&mut rng) * 0.05);
        let pose = Pose::from_parts(p.coords.into(), yaw_rotation(unit(&mut rng) * 6.0));
        match world.spawn(ObjectSpec::cuboid(
            InstanceId(id),
            ObjectCategory::Box,
            half,
            pose,
        )) {
            Ok(()) | Err(PhysicsError::SpawnBlocked { .. }) => id += 1,
            Err(e) => panic!("{e}"),
        }
    }
    world
}

/// Times `iters` ticks, rebuilding (untimed) the world every `span` ticks
/// after `warm` untimed ticks, so each tick is measured in the same phase.
fn ticks(iters: u64, span: u64, warm: u64, build: &dyn Fn() -> PhysicsWorld) -> Duration {
    let mut total = Duration::ZERO;
    let mut done = 0;
    while done < iters {
        let mut world = build();
        for _ in 0..warm {
            world.step();
        }
        let n = span.min(iters - done);
        let t0 = Instant::now();
        for _ in 0..n {
            world.step();
        }
        total += t0.elapsed();
        black_box(world.state_hash());
        done += n;
    }
    total
}

/// Prints what the peer prints after 1000 ticks: mean height and how many sleep.
fn report_state() {
    for substeps in [1u32, 4] {
        let mut world = boxes_world(PhysicsSettings {
            substeps,
            ..Default::default()
        });
        for _ in 0..1000 {
            world.step();
        }
        let objects = world.objects();
        let mean_y = objects
            .iter()
            .map(|o| o.pose.translation.vector.y)
            .sum::<f32>()
            / objects.len() as f32;
        let asleep = objects.iter().filter(|o| o.sleeping).count();
        eprintln!(
            "plane_50_boxes substeps {substeps}: after 1000 ticks mean height {mean_y:.3} m, {asleep}/50 asleep"
        );
    }
}

fn bench(c: &mut Criterion) {
    report_state();
    let mut g = c.benchmark_group("tick");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for substeps in [1u32, 4] {
        let settings = PhysicsSettings {
            substeps,
            ..Default::default()
        };
        g.bench_function(format!("plane_50_boxes/substeps_{substeps}"), |b| {
            b.iter_custom(|iters| ticks(iters, 1000, 0, &|| boxes_world(settings)))
        });
    }
    g.bench_function("plane_50_boxes/first_2s", |b| {
        b.iter_custom(|iters| ticks(iters, 40, 0, &|| boxes_world(PhysicsSettings::default())))
    });
    g.bench_function("home_50_objects/settling", |b| {
        b.iter_custom(|iters| ticks(iters, 40, 0, &home_world))
    });
    g.bench_function("home_50_objects/at_rest", |b| {
        b.iter_custom(|iters| ticks(iters, 200, 200, &home_world))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
