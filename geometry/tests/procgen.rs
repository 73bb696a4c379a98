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
    assert_eq!(scene.rooms.len(), rooms * scene.levels.len());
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
    // Stairs join the room they stand in to the room above whose floor
    // their stairwell is cut from.
    for st in scene.objects_of(C::Stairs) {
        let below = st.room.expect("stairs stand in a room") as usize;
        let above: Vec<usize> = (0..scene.rooms.len())
            .filter(|&r| {
                let room = &scene.rooms[r];
                room.level == st.level + 1
                    && room.aabb.min.x <= st.aabb.min.x + 1e-3
                    && room.aabb.max.x >= st.aabb.max.x - 1e-3
                    && room.aabb.min.z <= st.aabb.min.z + 1e-3
                    && room.aabb.max.z >= st.aabb.max.z - 1e-3
            })
            .collect();
        assert_eq!(
            above.len(),
            1,
            "stairs {} open into {above:?}",
            st.instance_id
        );
        let (a, b) = (find(&mut parent, below), find(&mut parent, above[0]));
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
    for level in &scene.levels {
        let mut grid = WalkGrid::from_scene_level(scene, level.index, 0.1, 0.18, 1.5);
        let report = grid.report();
        assert!(
            report.component_sizes.iter().skip(1).all(|&c| c < 100),
            "large unreachable floor on level {}: {:?}",
            level.index,
            report.component_sizes
        );
        grid.keep_largest_component();
        for r in scene.rooms.iter().filter(|r| r.level == level.index) {
            assert!(
                grid.free_near(&foot(&r.aabb), 0.0),
                "room {} ({}) has no walkable floor",
                r.id,
                r.category
            );
        }
        for o in furniture.iter().filter(|o| o.level == level.index) {
            assert!(
                grid.free_near(&foot(&o.aabb), 1.0),
                "no walkable floor within 1 m of {} {}",
                o.category,
                o.instance_id
            );
        }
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]
    #[test]
    fn homes_of_several_storeys_hold_their_invariants(seed in any::<u64>(), rooms in 3usize..=12, storeys in 2usize..=3, clutter in 0.0f32..=1.0) {
        // Three storeys take at most 10 rooms each.
        let rooms = if storeys == 3 { rooms.min(10) } else { rooms };
        let params = HomeParams { rooms, clutter, storeys, ..HomeParams::default() };
        let scene = generate_home(&params, seed).unwrap();
        check_invariants(&scene, rooms);
        check_storeys(&scene, &params);
    }
}

/// What stacking promises: level `k` starts `k` pitches (ceiling height
/// plus the 0.2 m slab) up and holds its rooms and objects; one flight per
/// pair of storeys, climbing from one floor to the next in steps an agent
/// of Habitat's (`agent_max_climb` 0.2 m) can take, with a railing above.
fn check_storeys(scene: &Scene, params: &HomeParams) {
    let pitch = params.ceiling_height + 0.2;
    assert_eq!(scene.levels.len(), params.storeys);
    for (k, l) in scene.levels.iter().enumerate() {
        assert!((l.floor_y - k as f32 * pitch).abs() < 1e-4, "{l:?}");
        assert!((l.ceiling_y - l.floor_y - params.ceiling_height).abs() < 1e-4);
    }
    for r in &scene.rooms {
        assert!((r.aabb.min.y - scene.levels[r.level as usize].floor_y).abs() < 1e-4);
    }
    for o in &scene.objects {
        let l = &scene.levels[o.level as usize];
        assert!(
            o.aabb.min.y >= l.floor_y - 0.2 - 1e-4 && o.aabb.max.y <= l.ceiling_y + 0.2 + 1e-4,
            "{} {} on level {} spans {:?}",
            o.category,
            o.instance_id,
            o.level,
            o.aabb
        );
    }
    let stairs: Vec<_> = scene.objects_of(C::Stairs).collect();
    assert_eq!(stairs.len(), params.storeys - 1);
    for st in &stairs {
        // The treads: the upward faces inside the flight's footprint, below
        // the next floor (the lining's tops are at it).
        let from = scene.levels[st.level as usize].floor_y;
        let to = scene.levels[st.level as usize + 1].floor_y;
        let mut heights: Vec<f32> = st
            .triangles
            .clone()
            .filter(|&t| scene.mesh.face_normal(t).is_some_and(|n| n.y > 0.99))
            .map(|t| scene.mesh.triangle(t)[0].y)
            .filter(|&y| y < to - 1e-3)
            .collect();
        heights.push(from);
        heights.push(to);
        heights.sort_by(f32::total_cmp);
        heights.dedup_by(|a, b| (*a - *b).abs() < 1e-4);
        assert!(heights.len() > 10, "{heights:?}");
        for w in heights.windows(2) {
            assert!(
                w[1] - w[0] <= 0.2,
                "a step of {} m in {heights:?}",
                w[1] - w[0]
            );
        }
        let railings = scene
            .objects_of(C::Railing)
            .filter(|r| r.level == st.level + 1 && r.aabb.intersects(&st.aabb.expanded(0.1)))
            .count();
        assert_eq!(
            railings, 1,
            "stairs {} have {railings} railings",
            st.instance_id
        );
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
        HomeParams {
            storeys: 0,
            ..HomeParams::default()
        },
        HomeParams {
            storeys: 4,
            ..HomeParams::default()
        },
        HomeParams {
            storeys: 3,
            rooms: 11,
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

// ---- Furnished homes: real models in place of the primitive shapes ----

use homeseek_geometry::procgen::generate_furnished_home;
use homeseek_geometry::procgen::library::{FurnitureLibrary, FurnitureModel, ModelSet};
use homeseek_geometry::{
    GeometryError, InstanceId, Material, MaterialId, ModelCredit, Texture, TriMesh, Vector3,
};
use std::sync::Arc;

/// A two-part model (a body and a narrower top block) `w × h × d`, textured
/// with `texture` on every face.
fn two_part_model(size: [f32; 3], texture: &Arc<Texture>) -> TriMesh {
    let [w, h, d] = size;
    let mut m = TriMesh::new();
    m.push_cuboid([0.0, 0.0, 0.0], [w, h * 0.6, d], [255; 4], InstanceId::NONE);
    m.push_cuboid(
        [w * 0.25, h * 0.6, d * 0.25],
        [w * 0.75, h, d * 0.75],
        [255; 4],
        InstanceId::NONE,
    );
    m.materials.push(Material::new(Arc::clone(texture)));
    m.triangle_materials = vec![MaterialId(0); m.num_triangles()];
    m.uvs = Some(m.positions.iter().map(|p| [p.x / w, p.z / d]).collect());
    m.validate().unwrap();
    m
}

fn demo_texture() -> Arc<Texture> {
    let texels = (0..16)
        .map(|i| {
            if i % 2 == 0 {
                [180, 60, 40, 255]
            } else {
                [230, 220, 200, 255]
            }
        })
        .collect();
    Arc::new(Texture::from_rgba8(4, 4, texels).unwrap())
}

/// Models near the sizes the room priors draw, for most categories.
fn demo_library(texture: &Arc<Texture>) -> ModelSet {
    let rows: &[(C, [f32; 3], Option<f32>)] = &[
        (C::Bed, [1.5, 1.0, 2.05], Some(0.55)),
        (C::Bed, [0.95, 0.9, 2.0], Some(0.5)),
        (C::Sofa, [2.0, 0.85, 0.9], Some(0.44)),
        (C::Seating, [0.85, 0.85, 0.9], Some(0.44)),
        (C::Chair, [0.46, 0.9, 0.5], None),
        (C::Table, [1.2, 0.76, 0.8], None),
        (C::Table, [1.0, 0.46, 0.6], None),
        (C::Cabinet, [1.2, 2.0, 0.6], None),
        (C::Cabinet, [1.3, 0.5, 0.42], None),
        (C::ChestOfDrawers, [0.9, 0.8, 0.45], None),
        (C::Toilet, [0.4, 0.75, 0.65], None),
        (C::Plant, [0.45, 1.1, 0.45], None),
        (C::Mug, [0.09, 0.1, 0.09], None),
        (C::Bottle, [0.08, 0.28, 0.08], None),
    ];
    let models = rows
        .iter()
        .enumerate()
        .map(|(i, &(category, size, drop_height))| {
            let model = FurnitureModel {
                category,
                room: None,
                size: Vector3::new(size[0], size[1], size[2]),
                drop_height,
                credit: ModelCredit {
                    model: format!("demo#{i}"),
                    name: category.name().into(),
                    creator: "test".into(),
                    license: "CC0".into(),
                    source: "demo".into(),
                    instances: Vec::new(),
                },
            };
            (model, two_part_model(size, texture))
        })
        .collect();
    ModelSet::new(models).unwrap()
}

/// What a furnished home promises beyond a plain one's invariants: each
/// credit names existing objects of its model's category, no object twice,
/// every credited object is the model's triangles and materials, and resting
/// objects stand at the model's drop height.
fn check_credits(scene: &Scene, library: &dyn FurnitureLibrary) {
    let mut seen = BTreeSet::new();
    for c in &scene.credits {
        let index = library
            .models()
            .iter()
            .position(|m| m.credit.model == c.model)
            .expect("a credit names a library model");
        let model = &library.models()[index];
        let source = library.mesh(index).unwrap();
        let textured = |m: &TriMesh, t: usize| {
            m.triangle_materials
                .get(t)
                .is_some_and(|&id| id != MaterialId::NONE)
        };
        assert!(c.instances.windows(2).all(|w| w[0] < w[1]));
        for &id in &c.instances {
            assert!(seen.insert(id), "object {id} credited twice");
            let o = scene.object(id).unwrap();
            assert_eq!(o.category, model.category);
            // The object is the model's triangles, textured where it is.
            assert_eq!(o.triangles.len(), source.num_triangles());
            for (k, t) in o.triangles.clone().enumerate() {
                assert_eq!(textured(&scene.mesh, t), textured(&source, k));
            }
            if let Some(drop) = model.drop_height {
                let k = o.aabb.extents().y / model.size.y;
                for sf in &o.surfaces {
                    assert!((sf.height() - (o.aabb.min.y + drop * k)).abs() < 1e-4);
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn furnished_homes_hold_every_invariant(seed in any::<u64>(), rooms in 3usize..=12, clutter in 0.0f32..=1.0, storeys in 1usize..=2) {
        let texture = demo_texture();
        let library = demo_library(&texture);
        let params = HomeParams { rooms, clutter, storeys, ..HomeParams::default() };
        let scene = generate_furnished_home(&params, seed, &library).unwrap();
        check_invariants(&scene, rooms);
        check_credits(&scene, &library);
        prop_assert!(!scene.credits.is_empty());
        // Every textured material shares the library's one texture.
        for m in &scene.mesh.materials {
            prop_assert!(Arc::ptr_eq(&m.texture, &texture));
        }
    }
}

#[test]
fn furnished_homes_are_deterministic_and_an_empty_library_changes_nothing() {
    let texture = demo_texture();
    let library = demo_library(&texture);
    let p = HomeParams::default();
    let a = generate_furnished_home(&p, 9, &library).unwrap();
    assert_eq!(a, generate_furnished_home(&p, 9, &library).unwrap());
    assert_eq!(a.name, "home_000009_furnished");
    let empty = ModelSet::default();
    let plain = generate_home(&p, 9).unwrap();
    let same = generate_furnished_home(&p, 9, &empty).unwrap();
    assert_eq!((same.mesh, same.objects), (plain.mesh, plain.objects));
    assert!(same.credits.is_empty());
}

/// A library whose models cannot be loaded.
struct Broken(Vec<FurnitureModel>);

impl FurnitureLibrary for Broken {
    fn models(&self) -> &[FurnitureModel] {
        &self.0
    }
    fn mesh(&self, index: usize) -> Result<Arc<TriMesh>, GeometryError> {
        Err(GeometryError::FurnitureModel {
            model: self.0[index].credit.model.clone(),
            problem: "its OBJ is corrupt".into(),
        })
    }
}

#[test]
fn a_model_that_will_not_load_stops_generation_with_its_name() {
    let sofa = FurnitureModel {
        category: C::Sofa,
        room: None,
        size: Vector3::new(2.0, 0.85, 0.9),
        drop_height: Some(0.44),
        credit: ModelCredit {
            model: "broken#sofa".into(),
            ..ModelCredit::default()
        },
    };
    let e = generate_furnished_home(&HomeParams::default(), 2, &Broken(vec![sofa]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("broken#sofa") && e.contains("corrupt"), "{e}");
}

/// Debian's `sweethome3d-furniture` catalogues, when installed (CI installs
/// them): every model the library offers loads at its stated size, and
/// furnished homes hold every invariant.
#[test]
fn real_sweethome3d_furniture() {
    use homeseek_geometry::formats::sweethome3d::{DEFAULT_DIR, SweetHome3d};
    if !std::path::Path::new(DEFAULT_DIR).is_dir() {
        assert!(
            std::env::var("CI").is_err(),
            "CI must install sweethome3d-furniture ({DEFAULT_DIR} is missing)"
        );
        eprintln!(
            "SKIPPED real_sweethome3d_furniture: {DEFAULT_DIR} is missing (apt-get install sweethome3d-furniture)"
        );
        return;
    }
    let library = SweetHome3d::open_dir(DEFAULT_DIR.as_ref()).unwrap();
    let models = library.models();
    assert!(models.len() >= 150, "only {} models", models.len());
    for (i, m) in models.iter().enumerate() {
        let mesh = library
            .mesh(i)
            .unwrap_or_else(|e| panic!("{}: {e}", m.credit.model));
        let e = mesh.aabb().extents();
        assert!(
            (e - m.size).norm() < 1e-3 * m.size.norm(),
            "{} is {e:?}",
            m.credit.model
        );
        assert!(!m.credit.creator.is_empty() && !m.credit.license.is_empty());
    }
    let mut dressed = BTreeSet::new();
    for seed in 0..6u64 {
        let rooms = 3 + (seed as usize * 2) % 10;
        let p = HomeParams {
            rooms,
            ..HomeParams::default()
        };
        let scene = generate_furnished_home(&p, seed, &library).unwrap();
        check_invariants(&scene, rooms);
        check_credits(&scene, &library);
        for c in &scene.credits {
            dressed.insert(scene.object(c.instances[0]).unwrap().category);
        }
    }
    assert!(dressed.len() >= 10, "only {dressed:?} dressed");

    // The mostly textured models alone: the scan-like benchmark home
    // (BENCHMARKS.md) holds the real-scene issue's half a million textured
    // triangles, and every invariant.
    use homeseek_geometry::procgen::library::{MOSTLY_TEXTURED, TexturedModels, textured_share};
    // Counted without keeping the mesh, the share is the kept mesh's.
    let fresh = SweetHome3d::open_dir(DEFAULT_DIR.as_ref()).unwrap();
    for (i, m) in models.iter().enumerate() {
        let kept = textured_share(&library.mesh(i).unwrap());
        assert_eq!(fresh.textured_share(i).unwrap(), kept, "{}", m.credit.model);
    }
    let total = models.len();
    let textured = TexturedModels::new(library, MOSTLY_TEXTURED).unwrap();
    assert!(
        (50..total).contains(&textured.models().len()),
        "{} of {total} models kept",
        textured.models().len()
    );
    for i in 0..textured.models().len() {
        let m = textured.mesh(i).unwrap();
        let n = (0..m.num_triangles())
            .filter(|&t| m.material_of(t).is_some())
            .count();
        assert!(
            2 * n >= m.num_triangles(),
            "{}",
            textured.models()[i].credit.model
        );
    }
    let p = HomeParams {
        rooms: 12,
        clutter: 1.0,
        ..HomeParams::default()
    };
    let scene = generate_furnished_home(&p, 10, &textured).unwrap();
    check_invariants(&scene, 12);
    check_credits(&scene, &textured);
    let n = (0..scene.mesh.num_triangles())
        .filter(|&t| scene.mesh.material_of(t).is_some())
        .count();
    assert!(n >= 500_000, "{n} textured triangles");
}
