//! The magic pointer's rules, on a hand-made room with known geometry.

mod common;

use common::*;
use homeseek_geometry::InstanceId;
use homeseek_geometry::math::Point3;
use homeseek_physics::{
    AgentBody, AnyLanding, DropBlocked, MagicPointer, PhysicsSettings, PhysicsWorld,
    PointerOutcome, PointerView,
};

fn world() -> PhysicsWorld {
    PhysicsWorld::from_scene(&test_room(), PhysicsSettings::default()).unwrap()
}

fn settle(world: &mut PhysicsWorld) {
    for _ in 0..200 {
        world.step();
        if world.at_rest() {
            return;
        }
    }
}

/// Grabs the mug from above (the camera 0.8 m over it, looking down).
fn grab_mug(world: &mut PhysicsWorld, pointer: &mut MagicPointer) {
    let view = PointerView {
        camera: look_at(Point3::new(-1.0, 0.9, 0.0), Point3::new(-1.0, 0.0, 0.0)),
        agent: agent_at(Point3::new(-1.0, 0.0, 0.6)),
    };
    let outcome = pointer.grab(world, &view).unwrap();
    assert!(
        matches!(
            outcome,
            PointerOutcome::Grabbed {
                instance_id: MUG,
                ..
            }
        ),
        "{outcome:?}"
    );
    assert_eq!(pointer.held(), Some(MUG));
    assert!(world.object(MUG).unwrap().held);
}

#[test]
fn mug_released_over_table_comes_to_rest_on_it() {
    let mut world = world();
    let mut pointer = MagicPointer::default();
    grab_mug(&mut world, &mut pointer);
    // Aim at a point near the table's far edge: the footprint is pulled in.
    let view = PointerView {
        camera: look_at(
            Point3::new(1.0, 1.5, 0.0),
            Point3::new(2.19, TABLE_TOP, 0.1),
        ),
        agent: agent_at(Point3::new(1.0, 0.0, 0.6)),
    };
    let outcome = pointer.release(&mut world, &view, &AnyLanding).unwrap();
    let PointerOutcome::Released { support, pose, .. } = outcome else {
        panic!("{outcome:?}");
    };
    assert_eq!(support, Some(TABLE));
    // Nearest fit: the mug's 5 cm half width plus the 1 cm margin from the edge.
    assert!((pose.translation.vector.x - 2.14).abs() < 2e-3, "{pose:?}");
    settle(&mut world);
    let mug = world.object(MUG).unwrap();
    let p = mug.pose.translation.vector;
    assert!(mug.sleeping && !mug.held);
    assert!((p.y - (TABLE_TOP + 0.05)).abs() < 0.01, "mug at {p:?}");
    assert!(
        p.x > 1.0 && p.x < 2.2 && p.z > -0.4 && p.z < 0.4,
        "mug at {p:?}"
    );
}

#[test]
fn released_in_open_air_it_falls_one_metre_ahead_and_stops_on_the_floor() {
    let mut world = world();
    let mut pointer = MagicPointer::default();
    grab_mug(&mut world, &mut pointer);
    // Looking up at the open sky of the room (no ceiling in the test room).
    let view = PointerView {
        camera: look_at(Point3::new(-2.0, 1.5, 0.0), Point3::new(-2.0, 5.0, -1.0)),
        agent: agent_at(Point3::new(-2.0, 0.0, 0.0)),
    };
    let outcome = pointer.release(&mut world, &view, &AnyLanding).unwrap();
    let PointerOutcome::Released { pose, support, .. } = outcome else {
        panic!("{outcome:?}");
    };
    assert_eq!(support, Some(FLOOR));
    assert!(
        (pose.translation.vector.y - 1.5).abs() < 1e-5,
        "dropped from 1.5 m"
    );
    // It falls: after a few ticks it is lower, and it ends on the floor.
    world.step();
    world.step();
    assert!(world.object(MUG).unwrap().pose.translation.vector.y < 1.45);
    settle(&mut world);
    let mug = world.object(MUG).unwrap();
    let p = mug.pose.translation.vector;
    assert!(mug.sleeping, "still moving at {p:?}");
    assert!(p.y > 0.03 && p.y < 0.08, "on the floor: {p:?}");
    // One metre in front of the agent (it faces −Z), give or take a bounce.
    assert!(
        (p.x + 2.0).abs() < 0.15 && (p.z + 1.0).abs() < 0.15,
        "{p:?}"
    );
}

#[test]
fn grabbing_beyond_reach_or_a_receptacle_fails_with_the_reason() {
    let mut world = world();
    let mut pointer = MagicPointer::default();
    // The mug 2 m away, in plain sight.
    let far = PointerView {
        camera: look_at(Point3::new(-1.0, 0.05, 2.0), Point3::new(-1.0, 0.05, 0.0)),
        agent: agent_at(Point3::new(-1.0, 0.0, 2.0)),
    };
    match pointer.grab(&mut world, &far).unwrap() {
        PointerOutcome::OutOfReach {
            instance_id,
            distance,
        } => {
            assert_eq!(instance_id, MUG);
            assert!((distance - 1.95).abs() < 1e-3, "{distance}");
        }
        other => panic!("{other:?}"),
    }
    // With the code's 2.0 m reach (Habitat-Web's), the same grab works.
    let mut long = MagicPointer::default();
    long.distance = 2.0;
    assert!(matches!(
        long.grab(&mut world, &far).unwrap(),
        PointerOutcome::Grabbed {
            instance_id: MUG,
            ..
        }
    ));
    // The table is a receptacle: never picked up.
    let at_table = PointerView {
        camera: look_at(Point3::new(1.5, 1.5, 0.0), Point3::new(1.5, 0.0, 0.0)),
        agent: agent_at(Point3::new(0.5, 0.0, 0.0)),
    };
    let mut pointer = MagicPointer::default();
    assert_eq!(
        pointer.grab(&mut world, &at_table).unwrap(),
        PointerOutcome::NotPickable {
            instance_id: TABLE,
            category: Some(homeseek_geometry::ObjectCategory::Table),
        }
    );
    assert_eq!(pointer.held(), None);
}

#[test]
fn the_pointer_does_not_reach_through_walls() {
    // The camera stands behind the wall (x = 5..5.3) with the mug in line
    // beyond it and a reach long enough for both: the wall is hit first.
    let mut world = world();
    let mut pointer = MagicPointer::default();
    pointer.distance = 10.0;
    let view = PointerView {
        camera: look_at(Point3::new(6.0, 0.05, 0.0), Point3::new(-1.0, 0.05, 0.0)),
        agent: agent_at(Point3::new(6.0, 0.0, 0.0)),
    };
    let outcome = pointer.grab(&mut world, &view).unwrap();
    assert_eq!(
        outcome,
        PointerOutcome::NotPickable {
            instance_id: WALL,
            category: Some(homeseek_geometry::ObjectCategory::Wall),
        }
    );
}

#[test]
fn blocked_drops_say_why_and_keep_the_object() {
    let mut world = world();
    let mut pointer = MagicPointer::default();
    grab_mug(&mut world, &mut pointer);
    let over_table = PointerView {
        camera: look_at(Point3::new(0.4, 1.5, 0.0), Point3::new(1.6, TABLE_TOP, 0.0)),
        agent: agent_at(Point3::new(0.4, 0.0, 0.0)),
    };
    // The caller's filter (the navmesh island test in tasks) refuses it.
    let refuse = |_: &Point3| -> Result<(), String> { Err("island radius 0.9 m < 1.8 m".into()) };
    let outcome = pointer.release(&mut world, &over_table, &refuse).unwrap();
    assert_eq!(
        outcome,
        PointerOutcome::DropBlocked(DropBlocked::Rejected("island radius 0.9 m < 1.8 m".into()))
    );
    assert_eq!(pointer.held(), Some(MUG));
    // Another floor: the agent's feet 2 m below the table top.
    let low_agent = PointerView {
        agent: agent_at(Point3::new(0.4, -1.5, 0.0)),
        ..over_table
    };
    assert!(matches!(
        pointer
            .release(&mut world, &low_agent, &AnyLanding)
            .unwrap(),
        PointerOutcome::DropBlocked(DropBlocked::WrongFloor { .. })
    ));
    assert_eq!(pointer.held(), Some(MUG));
    // Too big to fit: a 2 m box on the 1.2 m table.
    let mut world2 = world_with_big_box();
    let mut pointer2 = MagicPointer::default();
    let view = PointerView {
        camera: look_at(Point3::new(-3.0, 1.6, 0.0), Point3::new(-3.0, 0.0, 0.0)),
        agent: agent_at(Point3::new(-3.0, 0.0, 1.0)),
    };
    assert!(matches!(
        pointer2.grab(&mut world2, &view).unwrap(),
        PointerOutcome::Grabbed {
            instance_id: InstanceId(50),
            ..
        }
    ));
    let outcome = pointer2
        .release(&mut world2, &over_table, &AnyLanding)
        .unwrap();
    assert_eq!(
        outcome,
        PointerOutcome::DropBlocked(DropBlocked::DoesNotFit { support: TABLE })
    );
    assert!(outcome_message(&outcome).contains("does not fit"));
}

fn outcome_message(o: &PointerOutcome) -> String {
    match o {
        PointerOutcome::DropBlocked(b) => b.to_string(),
        other => format!("{other:?}"),
    }
}

fn world_with_big_box() -> PhysicsWorld {
    let mut world = world();
    let spec = homeseek_physics::ObjectSpec::cuboid(
        InstanceId(50),
        homeseek_geometry::ObjectCategory::Box,
        homeseek_geometry::Vector3::new(1.0, 0.1, 1.0),
        common::agent_at(Point3::new(-3.0, 0.1, 0.0)),
    );
    world.spawn(spec).unwrap();
    world
}

#[test]
fn a_drop_into_a_wall_is_lifted_or_refused() {
    let mut world = world();
    let mut pointer = MagicPointer::default();
    grab_mug(&mut world, &mut pointer);
    // Facing the wall from 1.2 m: the crosshair hits the wall (steep), so the
    // mug is dropped just in front of it and lands on the floor.
    let view = PointerView {
        camera: look_at(Point3::new(3.8, 1.0, 0.0), Point3::new(5.0, 0.5, 0.0)),
        agent: agent_at(Point3::new(3.8, 0.0, 0.0)),
    };
    let outcome = pointer.release(&mut world, &view, &AnyLanding).unwrap();
    let PointerOutcome::Released { support, .. } = outcome else {
        panic!("{outcome:?}");
    };
    assert_eq!(support, Some(FLOOR));
    settle(&mut world);
    let p = world.object(MUG).unwrap().pose.translation.vector;
    assert!(p.x < 5.0 - 0.05 && p.x > 4.5 && p.y < 0.08, "{p:?}");
}

#[test]
fn agent_cylinder_collides_with_furniture_and_objects_not_the_floor() {
    let world = world();
    let agent = AgentBody::default();
    // In the open: free.
    assert_eq!(
        world
            .agent_collision(&agent, &Point3::new(-3.0, 0.0, 3.0))
            .unwrap(),
        None
    );
    // 0.1 m from the table's side: the 0.18 m cylinder overlaps it.
    assert_eq!(
        world
            .agent_collision(&agent, &Point3::new(0.9, 0.0, 0.0))
            .unwrap(),
        Some(TABLE)
    );
    // 0.2 m away: free.
    assert_eq!(
        world
            .agent_collision(&agent, &Point3::new(0.79, 0.0, 0.0))
            .unwrap(),
        None
    );
    // The 10 cm mug blocks the default body (its bottom 10 cm up)...
    assert_eq!(
        world
            .agent_collision(&agent, &Point3::new(-1.0, 0.0, 0.1))
            .unwrap(),
        Some(MUG)
    );
    // ... but not one that steps over 15 cm.
    let high_step = AgentBody {
        step_clearance: 0.15,
        ..AgentBody::default()
    };
    assert_eq!(
        world
            .agent_collision(&high_step, &Point3::new(-1.0, 0.0, 0.1))
            .unwrap(),
        None
    );
    // A NaN position is an error, not a silent answer.
    assert!(
        world
            .agent_collision(&agent, &Point3::new(f32::NAN, 0.0, 0.0))
            .is_err()
    );
}

#[test]
fn grab_or_release_toggles() {
    let mut world = world();
    let mut pointer = MagicPointer::default();
    let view = PointerView {
        camera: look_at(Point3::new(-1.0, 0.9, 0.0), Point3::new(-1.0, 0.0, 0.0)),
        agent: agent_at(Point3::new(-1.0, 0.0, 0.6)),
    };
    let a = pointer
        .grab_or_release(&mut world, &view, &AnyLanding)
        .unwrap();
    assert!(matches!(a, PointerOutcome::Grabbed { .. }));
    let b = pointer
        .grab_or_release(&mut world, &view, &AnyLanding)
        .unwrap();
    assert!(
        matches!(
            b,
            PointerOutcome::Released {
                support: Some(FLOOR),
                ..
            }
        ),
        "{b:?}"
    );
    assert_eq!(pointer.held(), None);
}
