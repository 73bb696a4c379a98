//! The world: stability, tunnelling, determinism and bad input.

mod common;

use common::*;
use homeseek_geometry::InstanceId;
use homeseek_geometry::math::{Point3, Pose, Vector3};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{ObjectCategory, Scene};
use homeseek_physics::{
    AnyLanding, MagicPointer, ObjectSpec, PhysicsError, PhysicsSettings, PhysicsWorld,
    PointerOutcome, PointerView,
};
use rand_core::Rng;
use rand_pcg::Pcg64Mcg;

fn home(seed: u64) -> Scene {
    generate_home(&HomeParams::default(), seed).unwrap()
}

/// Spawns `n` boxes and mugs at random spots in the home's rooms, 0.5 to 2 m
/// up, and returns their ids.
fn spawn_clutter(world: &mut PhysicsWorld, scene: &Scene, n: usize, seed: u64) -> Vec<InstanceId> {
    let mut rng = Pcg64Mcg::new(seed as u128 | 1);
    let mut unit = move || (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32;
    let mut ids = Vec::new();
    let mut next_id = 10_000;
    while ids.len() < n {
        let room = &scene.rooms[(unit() * scene.rooms.len() as f32) as usize % scene.rooms.len()];
        let a = room.aabb.expanded(-0.4);
        let p = Point3::new(
            a.min.x + unit() * (a.max.x - a.min.x),
            0.5 + unit() * 1.5,
            a.min.z + unit() * (a.max.z - a.min.z),
        );
        let half = Vector3::new(
            0.04 + unit() * 0.08,
            0.04 + unit() * 0.08,
            0.04 + unit() * 0.08,
        );
        let pose = Pose::from_parts(
            p.coords.into(),
            homeseek_geometry::math::yaw_rotation(unit() * 6.0),
        );
        let spec = ObjectSpec::cuboid(InstanceId(next_id), ObjectCategory::Box, half, pose);
        next_id += 1;
        // Spots inside furniture are refused with SpawnBlocked: try another.
        match world.spawn(spec) {
            Ok(()) => ids.push(InstanceId(next_id - 1)),
            Err(PhysicsError::SpawnBlocked { .. }) => continue,
            Err(e) => panic!("{e}"),
        }
    }
    ids
}

#[test]
fn generated_homes_load_and_their_objects_stay_put() {
    for seed in 0..6 {
        let scene = home(seed);
        let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default()).unwrap();
        let pickable = scene.objects.iter().filter(|o| o.pickable).count();
        assert_eq!(world.objects().len(), pickable);
        let before = world.objects();
        for _ in 0..100 {
            world.step();
        }
        for (a, b) in before.iter().zip(world.objects()) {
            let moved = (a.pose.translation.vector - b.pose.translation.vector).norm();
            assert!(
                moved < 0.02,
                "home {seed}: object {} moved {moved} m",
                a.instance_id
            );
        }
        assert!(
            world.at_rest(),
            "home {seed}: objects still moving after 5 s"
        );
    }
}

#[test]
fn thirty_objects_for_a_thousand_ticks_never_tunnel() {
    let scene = home(7);
    let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default()).unwrap();
    let ids = spawn_clutter(&mut world, &scene, 30, 99);
    // Throw every other one at 6 m/s horizontally, at the walls.
    for (k, &id) in ids.iter().enumerate() {
        if k % 2 == 0 {
            let a = (k as f32) * 0.7;
            world
                .set_object_velocity(id, &Vector3::new(6.0 * a.cos(), 1.0, 6.0 * a.sin()))
                .unwrap();
        }
    }
    let start: Vec<_> = world
        .objects()
        .iter()
        .map(|o| o.pose.translation.vector)
        .collect();
    let bounds = scene.mesh.aabb();
    let walls: Vec<_> = scene
        .objects
        .iter()
        .filter(|o| o.category == ObjectCategory::Wall)
        .map(|o| o.aabb.expanded(-0.01))
        .collect();
    for tick in 0..1000 {
        world.step();
        if tick % 50 == 49 || tick == 999 {
            for o in world.objects() {
                let p = Point3::from(o.pose.translation.vector);
                assert!(
                    p.y > -0.01 && bounds.contains_point(&p),
                    "tick {tick}: object {} left the home at {p:?}",
                    o.instance_id
                );
                assert!(
                    scene.rooms.iter().any(|r| r.aabb.contains_point(&p)),
                    "tick {tick}: object {} is in no room at {p:?}",
                    o.instance_id
                );
                assert!(
                    !walls.iter().any(|w| w.contains_point(&p)),
                    "tick {tick}: object {} is inside a wall at {p:?}",
                    o.instance_id
                );
            }
        }
    }
    assert!(world.at_rest(), "still moving after 50 s");
    // The throws really moved things (the test is not vacuous).
    let thrown_far = world
        .objects()
        .iter()
        .zip(&start)
        .filter(|(o, s)| {
            ids.contains(&o.instance_id) && {
                let d = o.pose.translation.vector - **s;
                (d.x * d.x + d.z * d.z).sqrt() > 0.5
            }
        })
        .count();
    assert!(
        thrown_far >= 10,
        "only {thrown_far} objects travelled 0.5 m"
    );
}

/// A recorded sequence: spawn clutter, grab the first scene object found
/// from above, walk, release, settle.
fn replay(scene: &Scene) -> (u64, Vec<[u32; 7]>) {
    let mut world = PhysicsWorld::from_scene(scene, PhysicsSettings::default()).unwrap();
    spawn_clutter(&mut world, scene, 20, 5);
    let mut pointer = MagicPointer::default();
    for _ in 0..10 {
        world.step();
    }
    let target = world.objects()[0];
    let t = target.pose.translation.vector;
    let view = PointerView {
        camera: look_at(Point3::new(t.x, t.y + 0.6, t.z), Point3::new(t.x, t.y, t.z)),
        agent: agent_at(Point3::new(t.x, 0.0, t.z + 0.5)),
    };
    let grabbed = pointer.grab(&mut world, &view).unwrap();
    assert!(
        matches!(grabbed, PointerOutcome::Grabbed { .. }),
        "{grabbed:?}"
    );
    for _ in 0..30 {
        world.step();
    }
    let released = pointer.release(&mut world, &view, &AnyLanding).unwrap();
    assert!(
        matches!(released, PointerOutcome::Released { .. }),
        "{released:?}"
    );
    for _ in 0..120 {
        world.step();
    }
    let bits = world
        .objects()
        .iter()
        .map(|o| {
            let v = o.pose.translation.vector;
            let q = o.pose.rotation.quaternion();
            [v.x, v.y, v.z, q.i, q.j, q.k, q.w].map(f32::to_bits)
        })
        .collect();
    (world.state_hash(), bits)
}

#[test]
fn replaying_a_sequence_twice_gives_identical_bits() {
    let scene = home(11);
    let (h1, b1) = replay(&scene);
    let (h2, b2) = replay(&scene);
    assert_eq!(b1, b2);
    assert_eq!(h1, h2);
}

#[test]
fn bad_input_is_an_error_or_a_documented_fix_up() {
    let mut world = PhysicsWorld::from_scene(&test_room(), PhysicsSettings::default()).unwrap();
    let cube = |id: u32, pose: Pose| {
        ObjectSpec::cuboid(
            InstanceId(id),
            ObjectCategory::Box,
            Vector3::new(0.1, 0.1, 0.1),
            pose,
        )
    };
    // NaN and infinite poses.
    let mut nan = agent_at(Point3::new(0.0, 1.0, 0.0));
    nan.translation.vector.x = f32::NAN;
    assert!(matches!(
        world.spawn(cube(20, nan)),
        Err(PhysicsError::NotFinite { .. })
    ));
    let mut inf = agent_at(Point3::new(0.0, 1.0, 0.0));
    inf.translation.vector.y = f32::INFINITY;
    assert!(matches!(
        world.spawn(cube(20, inf)),
        Err(PhysicsError::NotFinite { .. })
    ));
    // Zero and negative mass.
    for mass in [0.0, -1.0, f32::NAN] {
        let mut spec = cube(21, agent_at(Point3::new(0.0, 1.0, 0.0)));
        spec.mass = Some(mass);
        let err = world.spawn(spec).unwrap_err();
        assert!(
            matches!(
                err,
                PhysicsError::InvalidMass {
                    instance_id: InstanceId(21),
                    ..
                }
            ),
            "{err}"
        );
    }
    // No points at all.
    let mut empty = cube(22, agent_at(Point3::new(0.0, 1.0, 0.0)));
    empty.points.clear();
    assert!(matches!(
        world.spawn(empty),
        Err(PhysicsError::DegenerateShape { .. })
    ));
    // A flat sheet of points: fixed up into a 1 cm-thick box that falls and rests.
    let mut sheet = cube(23, agent_at(Point3::new(-3.0, 1.0, -3.0)));
    for p in &mut sheet.points {
        p.y = 0.0;
    }
    world.spawn(sheet).unwrap();
    // Inside the thick wall: refused, naming the wall.
    let err = world
        .spawn(cube(24, agent_at(Point3::new(5.15, 1.0, 0.0))))
        .unwrap_err();
    assert!(
        matches!(
            err,
            PhysicsError::SpawnBlocked {
                instance_id: InstanceId(24),
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("object 2 (wall)"), "{err}");
    // Sunk 5 mm into the floor: lifted (the fix-up) and accepted.
    world
        .spawn(cube(25, agent_at(Point3::new(-3.0, 0.095, 3.0))))
        .unwrap();
    // Duplicate ids.
    assert_eq!(
        world.spawn(cube(25, agent_at(Point3::new(3.0, 1.0, 3.0)))),
        Err(PhysicsError::DuplicateInstance(InstanceId(25)))
    );
    // Bad settings.
    let bad = PhysicsSettings {
        tick: f32::NAN,
        ..Default::default()
    };
    assert!(PhysicsWorld::new(bad).is_err());
    // Nothing explodes: everything comes to rest above the floor.
    for _ in 0..200 {
        world.step();
    }
    for o in world.objects() {
        let p = o.pose.translation.vector;
        assert!(p.y > 0.0 && p.y < 0.2, "object {} at {p:?}", o.instance_id);
    }
    let sheet = world.object(InstanceId(23)).unwrap();
    assert!(sheet.sleeping);
    // A NaN camera is an error.
    let mut pointer = MagicPointer::default();
    let mut camera = look_at(Point3::new(0.0, 1.0, 0.0), Point3::new(0.0, 0.0, -1.0));
    camera.translation.vector.z = f32::NAN;
    let view = PointerView {
        camera,
        agent: agent_at(Point3::origin()),
    };
    assert!(pointer.grab(&mut world, &view).is_err());
    assert!(
        world
            .set_object_velocity(InstanceId(99), &Vector3::x())
            .is_err()
    );
}
