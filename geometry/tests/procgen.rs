//! Procedural-home invariants, category coverage and semantic priors.

use std::collections::{BTreeMap, BTreeSet};

use homeseek_geometry::procgen::floorplan::Rect;
use homeseek_geometry::procgen::walkable::WalkGrid;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{MP3D_OBJECTNAV, ObjectCategory as C, RoomCategory as R, Scene, Support};
use proptest::prelude::*;

fn foot(b: &homeseek_geometry::Aabb) -> Rect {
    Rect {
        x0: b.min.x,
        z0: b.min.z,
        x1: b.max.x,
        z1: b.max.z,
    }
}

/// Every invariant the generator promises, checked from the finished scene.
fn check_invariants(scene: &Scene, rooms: usize) {
    scene.validate().unwrap();
    assert_eq!(scene.rooms.len(), rooms);
    let furniture: Vec<_> = scene
        .objects
        .iter()
        .filter(|o| !o.category.is_architecture() && o.category != C::Ceiling)
        .collect();
    let walls: Vec<_> = scene
        .objects
        .iter()
        .filter(|o| matches!(o.category, C::Wall | C::Door))
        .collect();
    for o in &furniture {
        // Inside its room.
        let room = scene.room(o.room.expect("furniture has a room")).unwrap();
        assert!(
            room.aabb.expanded(1e-3).contains_aabb(&o.aabb),
            "{} {} leaves room {}",
            o.category,
            o.instance_id,
            room.id
        );
        // The recorded box is the mesh's box, and the OBB holds every vertex.
        assert_eq!(o.aabb, scene.mesh.triangles_aabb(o.triangles.clone()));
        for t in o.triangles.clone() {
            for p in scene.mesh.triangle(t) {
                assert!(
                    o.obb.distance_to_point(&p) < 1e-3,
                    "{} vertex outside its OBB",
                    o.category
                );
            }
        }
        // Does not intersect walls.
        for w in &walls {
            assert!(
                o.aabb.penetration(&w.aabb) <= 1e-3,
                "{} {} intersects {} {}",
                o.category,
                o.instance_id,
                w.category,
                w.instance_id
            );
        }
        // Resting objects lie on a surface of their support.
        if let Support::Object(s) = o.support {
            let host = scene.object(s).unwrap();
            assert!(host.receptacle);
            let on = host.surfaces.iter().any(|sf| {
                (o.aabb.min.y - sf.height()).abs() < 1e-4
                    && o.aabb.min.x >= sf.aabb.min.x - 1e-3
                    && o.aabb.max.x <= sf.aabb.max.x + 1e-3
                    && o.aabb.min.z >= sf.aabb.min.z - 1e-3
                    && o.aabb.max.z <= sf.aabb.max.z + 1e-3
            });
            assert!(
                on,
                "{} {} is not on a surface of {}",
                o.category, o.instance_id, host.category
            );
        }
    }
    // Does not intersect other furniture, except what it rests on.
    for (i, a) in furniture.iter().enumerate() {
        for b in &furniture[i + 1..] {
            let related = a.support == Support::Object(b.instance_id)
                || b.support == Support::Object(a.instance_id);
            if !related {
                assert!(
                    a.aabb.penetration(&b.aabb) <= 1e-3,
                    "{} {} intersects {} {}",
                    a.category,
                    a.instance_id,
                    b.category,
                    b.instance_id
                );
            }
        }
    }
    // Doors connect the room graph.
    let mut parent: Vec<usize> = (0..scene.rooms.len()).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        if p[i] == i {
            i
        } else {
            let r = find(p, p[i]);
            p[i] = r;
            r
        }
    }
    for d in scene.objects_of(C::Door) {
        let touching: Vec<usize> = (0..scene.rooms.len())
            .filter(|&r| scene.rooms[r].aabb.intersects(&d.aabb.expanded(0.01)))
            .collect();
        assert_eq!(
            touching.len(),
            2,
            "door {} joins {} rooms",
            d.instance_id,
            touching.len()
        );
        let (a, b) = (
            find(&mut parent, touching[0]),
            find(&mut parent, touching[1]),
        );
        parent[a] = b;
    }
    let roots: BTreeSet<usize> = (0..scene.rooms.len())
        .map(|r| find(&mut parent, r))
        .collect();
    assert_eq!(
        roots.len(),
        1,
        "rooms form {} disconnected groups",
        roots.len()
    );
    // Walkable floor for an ObjectNav agent (radius 0.18; obstacles up to
    // Habitat's default 1.5 m height, stricter than 0.88): one main piece that
    // reaches every room and comes within 1 m of every object. Anything else
    // is a small pocket behind furniture (under 1 m²).
    let mut grid = WalkGrid::from_scene(scene, 0.1, 0.18, 1.5);
    let report = grid.report();
    assert!(
        report.component_sizes.iter().skip(1).all(|&c| c < 100),
        "large unreachable floor: {:?}",
        report.component_sizes
    );
    grid.keep_largest_component();
    for r in &scene.rooms {
        assert!(
            grid.free_near(&foot(&r.aabb), 0.0),
            "room {} ({}) has no walkable floor",
            r.id,
            r.category
        );
    }
    for o in &furniture {
        assert!(
            grid.free_near(&foot(&o.aabb), 1.0),
            "no walkable floor within 1 m of {} {}",
            o.category,
            o.instance_id
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]
    #[test]
    fn homes_hold_their_invariants(seed in any::<u64>(), rooms in 3usize..=12, clutter in 0.0f32..=1.0, size in 0.8f32..1.4) {
        let params = HomeParams { rooms, clutter, size_scale: size, ..HomeParams::default() };
        let scene = generate_home(&params, seed).unwrap();
        check_invariants(&scene, rooms);
    }
}

#[test]
fn same_seed_same_home_other_seed_other_home() {
    let p = HomeParams::default();
    assert_eq!(generate_home(&p, 5).unwrap(), generate_home(&p, 5).unwrap());
    assert_ne!(
        generate_home(&p, 5).unwrap().mesh,
        generate_home(&p, 6).unwrap().mesh
    );
}

#[test]
fn bad_parameters_are_errors() {
    for p in [
        HomeParams {
            rooms: 2,
            ..HomeParams::default()
        },
        HomeParams {
            rooms: 13,
            ..HomeParams::default()
        },
        HomeParams {
            clutter: f32::NAN,
            ..HomeParams::default()
        },
        HomeParams {
            size_scale: 9.0,
            ..HomeParams::default()
        },
        HomeParams {
            door_height: 3.0,
            ..HomeParams::default()
        },
    ] {
        let e = generate_home(&p, 1).unwrap_err().to_string();
        assert!(e.contains("invalid home parameters"), "{e}");
    }
}

/// A batch of 50 houses of 3 to 12 rooms.
fn batch() -> Vec<Scene> {
    (0..50u64)
        .map(|seed| {
            let rooms = 3 + (seed as usize % 10);
            let s = generate_home(
                &HomeParams {
                    rooms,
                    ..HomeParams::default()
                },
                seed,
            )
            .unwrap();
            check_invariants(&s, rooms);
            s
        })
        .collect()
}

#[test]
fn every_objectnav_category_appears_and_priors_hold() {
    let homes = batch();
    let mut seen = BTreeMap::new();
    for s in &homes {
        for o in &s.objects {
            *seen.entry(o.category).or_insert(0usize) += 1;
        }
        let room_of =
            |o: &homeseek_geometry::SceneObject| s.room(o.room.unwrap()).unwrap().category;
        // Categories that belong to one kind of room.
        for o in &s.objects {
            let only: &[R] = match o.category {
                C::Bed => &[R::Bedroom],
                C::Toilet | C::Shower | C::Bathtub | C::Towel => &[R::Bathroom],
                C::Counter | C::Stool => &[R::Kitchen],
                C::Sofa | C::Fireplace => &[R::LivingRoom],
                C::Clothes => &[R::Bedroom],
                C::GymEquipment => &[R::Office, R::Bedroom],
                C::Sink => &[R::Kitchen, R::Bathroom],
                _ => continue,
            };
            assert!(
                only.contains(&room_of(o)),
                "{} found in a {}",
                o.category,
                room_of(o)
            );
        }
        // What each kind of room must hold.
        for r in &s.rooms {
            let has = |c: C| {
                s.objects
                    .iter()
                    .any(|o| o.category == c && o.room == Some(r.id))
            };
            let needs: &[C] = match r.category {
                R::Bedroom => &[C::Bed, C::ChestOfDrawers],
                R::Bathroom => &[C::Toilet, C::Sink, C::Towel],
                R::Kitchen => &[C::Counter, C::Sink],
                R::LivingRoom => &[C::Sofa],
                R::DiningRoom => &[C::Table, C::Chair],
                R::Office => &[C::Table],
                _ => &[],
            };
            for &c in needs {
                assert!(has(c), "{} {} in {} lacks a {c}", r.category, r.id, s.name);
            }
            if r.category == R::Bathroom {
                assert!(
                    has(C::Shower) || has(C::Bathtub),
                    "bathroom without shower or bathtub"
                );
            }
        }
        // Pick-and-Place needs small pickable objects on receptacles.
        assert!(
            s.objects
                .iter()
                .any(|o| o.pickable && matches!(o.support, Support::Object(_))),
            "{} has nothing to pick",
            s.name
        );
    }
    for c in MP3D_OBJECTNAV.categories() {
        assert!(seen.get(&c).copied().unwrap_or(0) > 0, "no {c} in 50 homes");
    }
}
