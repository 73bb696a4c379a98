//! Navmesh build and point queries on procedural homes and small layouts.

use homeseek_geometry::InstanceId;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{ObjectCategory, Point3, RayCaster, TriMesh, Vector3};
use homeseek_nav::{NavError, NavMesh, NavMeshSettings};
use rand_core::SeedableRng;

/// A flat `w × d` floor at y = 0 from the origin, no walls.
fn floor(w: f32, d: f32) -> TriMesh {
    let mut m = TriMesh::new();
    let c = [200, 200, 200, 255];
    let a = m.push_vertex(Point3::new(0.0, 0.0, 0.0), c);
    let b = m.push_vertex(Point3::new(w, 0.0, 0.0), c);
    let cc = m.push_vertex(Point3::new(w, 0.0, d), c);
    let dd = m.push_vertex(Point3::new(0.0, 0.0, d), c);
    // Counter-clockwise seen from above (+Y): normal up.
    m.push_triangle([a, cc, b], InstanceId(1));
    m.push_triangle([a, dd, cc], InstanceId(1));
    m
}

#[test]
fn habitat_voxel_units() {
    // reference/habitat.md §4.1: ObjectNav agent → 5 height cells, 4 radius cells, 1 climb cell.
    let s = NavMeshSettings::objectnav();
    assert_eq!(
        (
            s.walkable_height_cells(),
            s.walkable_radius_cells(),
            s.walkable_climb_cells()
        ),
        (5, 4, 1)
    );
    let d = NavMeshSettings::default();
    assert_eq!(
        (
            d.cell_size,
            d.cell_height,
            d.agent_height,
            d.agent_radius,
            d.agent_max_climb,
            d.agent_max_slope
        ),
        (0.05, 0.2, 1.5, 0.1, 0.2, 45.0)
    );
    assert_eq!(
        (
            d.region_min_size,
            d.edge_max_len,
            d.edge_max_error,
            d.verts_per_poly
        ),
        (20.0, 12.0, 1.3, 6)
    );
}

#[test]
fn a_plain_floor_is_one_eroded_island() {
    let nav = NavMesh::build(&floor(4.0, 4.0), &NavMeshSettings::objectnav()).unwrap();
    assert_eq!(nav.islands().len(), 1);
    let b = nav.bounds();
    // Eroded by 4 cells (0.20 m) from the ledges, within a cell.
    for (v, want) in [
        (b.min.x, 0.2),
        (b.min.z, 0.2),
        (b.max.x, 3.8),
        (b.max.z, 3.8),
    ] {
        assert!((v - want).abs() <= 0.051, "bounds {b:?}");
    }
    assert!(
        b.min.y.abs() < 1e-5 && b.max.y.abs() < 1e-5,
        "heights lie on the floor: {b:?}"
    );
    let centre = Point3::new(2.0, 0.0, 2.0);
    assert!(nav.is_navigable(&centre, 0.5).unwrap());
    assert!(
        !nav.is_navigable(&Point3::new(0.05, 0.0, 2.0), 0.5).unwrap(),
        "inside the erosion band"
    );
    let d = nav.distance_to_closest_obstacle(&centre, 5.0).unwrap();
    assert!((d - 1.8).abs() < 0.06, "{d}");
    assert_eq!(
        nav.distance_to_closest_obstacle(&centre, 1.0).unwrap(),
        1.0,
        "capped at the search radius"
    );
    // At most the eroded square; Recast's contour simplification chamfers corners.
    let area = nav.navigable_area();
    assert!(area <= 3.61 * 3.61 && area > 0.9 * 3.6 * 3.6, "{area}");
    // Snapping from above lands on the floor.
    let s = nav
        .snap_point(&Point3::new(1.0, 1.5, 1.0))
        .unwrap()
        .unwrap();
    assert!((s - Point3::new(1.0, 0.0, 1.0)).norm() < 1e-5);
}

#[test]
fn homes_have_one_floor_island_reaching_every_room() {
    for seed in 0..20u64 {
        let rooms = 3 + (seed as usize % 10);
        let scene = generate_home(
            &HomeParams {
                rooms,
                ..HomeParams::default()
            },
            seed,
        )
        .unwrap();
        let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
        let main = &nav.islands()[0];
        assert!(
            main.radius > 1.5,
            "seed {seed}: main island radius {}",
            main.radius
        );
        // The largest island is the floor (y = 0) and holds most of the area.
        assert!(
            main.centroid.y.abs() < 0.01,
            "seed {seed}: largest island at y = {}",
            main.centroid.y
        );
        assert!(main.area > 0.8 * nav.navigable_area(), "seed {seed}");
        for r in &scene.rooms {
            // A grid of floor samples inside the room: some lie on the main island.
            let mut on_main = 0;
            for i in 0..15 {
                for k in 0..15 {
                    let p = Point3::new(
                        r.aabb.min.x + (r.aabb.max.x - r.aabb.min.x) * (i as f32 + 0.5) / 15.0,
                        0.0,
                        r.aabb.min.z + (r.aabb.max.z - r.aabb.min.z) * (k as f32 + 0.5) / 15.0,
                    );
                    if nav.is_navigable(&p, 0.05).unwrap() && nav.island_of(&p).unwrap() == Some(0)
                    {
                        on_main += 1;
                    }
                }
            }
            assert!(
                on_main > 0,
                "seed {seed}: the {} (room {}) is not on the main island",
                r.category,
                r.id
            );
        }
        // Every corner lies on a surface of the scene (Recast's lift removed).
        let caster = RayCaster::new(&scene.mesh);
        for v in nav.vertices() {
            let hit = caster
                .cast(
                    &Point3::new(v.x, v.y + 0.01, v.z),
                    &Vector3::new(0.0, -1.0, 0.0),
                    0.05,
                )
                .unwrap();
            assert!(
                hit.is_some_and(|h| h.distance < 0.011),
                "seed {seed}: corner {v:?} floats above the surface"
            );
        }
        // Islands come largest first; raised ones (bed tops) are small.
        assert!(nav.islands().windows(2).all(|w| w[0].area >= w[1].area));
        for i in nav.islands().iter().filter(|i| i.centroid.y > 0.3) {
            assert!(
                i.area < 5.0,
                "seed {seed}: a raised island of {} m²",
                i.area
            );
        }
        let _ = ObjectCategory::Bed;
    }
}

#[test]
fn random_points_are_navigable_uniform_and_deterministic() {
    let scene = generate_home(
        &HomeParams {
            rooms: 6,
            ..HomeParams::default()
        },
        3,
    )
    .unwrap();
    let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
    let mut per_island = vec![0usize; nav.islands().len()];
    let n = 4000;
    for _ in 0..n {
        let p = nav.random_navigable_point(&mut rng, None).unwrap();
        assert!(nav.is_navigable(&p.point, 0.05).unwrap(), "{p:?}");
        per_island[nav.polygons()[p.polygon as usize].island as usize] += 1;
    }
    // Uniform by area: the main island's share matches its area share.
    let share = per_island[0] as f32 / n as f32;
    let want = nav.islands()[0].area / nav.navigable_area();
    assert!(
        (share - want).abs() < 0.03,
        "share {share} vs area share {want}"
    );
    // Restricted to an island, and reproducible from the seed.
    let last = nav.islands().len() as u32 - 1;
    let mut a = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let mut b = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    for _ in 0..50 {
        let p = nav.random_navigable_point(&mut a, Some(last)).unwrap();
        assert_eq!(nav.polygons()[p.polygon as usize].island, last);
        assert_eq!(p, nav.random_navigable_point(&mut b, Some(last)).unwrap());
    }
    let c = nav.random_navigable_point(&mut a, Some(0)).unwrap().point;
    let near = nav
        .random_point_near(&mut a, &c, 1.0, 200, None)
        .unwrap()
        .unwrap();
    assert!(((near.point.x - c.x).powi(2) + (near.point.z - c.z).powi(2)).sqrt() < 1.0);
    assert!(matches!(
        nav.random_navigable_point(&mut a, Some(999)),
        Err(NavError::NoSuchIsland { island: 999, .. })
    ));
}

#[test]
fn bad_input_gives_errors_not_panics() {
    let s = NavMeshSettings::objectnav();
    assert_eq!(
        NavMesh::build(&TriMesh::new(), &s),
        Err(NavError::EmptyScene)
    );
    // Only a wall: nothing to stand on.
    let mut wall = TriMesh::new();
    let c = [0, 0, 0, 255];
    let a = wall.push_vertex(Point3::new(0.0, 0.0, 0.0), c);
    let b = wall.push_vertex(Point3::new(2.0, 0.0, 0.0), c);
    let d = wall.push_vertex(Point3::new(0.0, 2.0, 0.0), c);
    wall.push_triangle([a, b, d], InstanceId(1));
    assert!(matches!(
        NavMesh::build(&wall, &s),
        Err(NavError::NoWalkableSurface { .. })
    ));
    // A floor too small to survive erosion and the region filter.
    assert!(matches!(
        NavMesh::build(&floor(0.3, 0.3), &s),
        Err(NavError::NoWalkableSurface { .. })
    ));
    let mut nan = floor(2.0, 2.0);
    nan.positions[1].x = f32::NAN;
    assert!(matches!(
        NavMesh::build(&nan, &s),
        Err(NavError::InvalidMesh(_))
    ));
    let bad = NavMeshSettings {
        cell_size: 0.0,
        ..s
    };
    assert!(
        matches!(NavMesh::build(&floor(2.0, 2.0), &bad), Err(NavError::InvalidSettings(m)) if m.contains("cell_size"))
    );
    let nav = NavMesh::build(&floor(3.0, 3.0), &s).unwrap();
    let p = Point3::new(f32::NAN, 0.0, 0.0);
    assert_eq!(nav.project(&p), Err(NavError::NotFinite { what: "point" }));
    assert!(nav.is_navigable(&p, 0.5).is_err());
    // Far from the mesh: no projection, Habitat's fallbacks.
    let far = Point3::new(100.0, 0.0, 100.0);
    assert_eq!(nav.snap_point(&far).unwrap(), None);
    assert!(!nav.is_navigable(&far, 0.5).unwrap());
    assert_eq!(nav.island_radius_at(&far).unwrap(), 0.0);
    assert_eq!(
        nav.distance_to_closest_obstacle(&far, 2.0).unwrap(),
        f32::INFINITY
    );
}

#[test]
fn navmesh_files_round_trip_and_reject_damage() {
    let scene = generate_home(
        &HomeParams {
            rooms: 5,
            ..HomeParams::default()
        },
        8,
    )
    .unwrap();
    let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    let bytes = nav.to_bytes();
    let back = NavMesh::from_bytes(&bytes).unwrap();
    assert_eq!(
        back, nav,
        "a saved navmesh loads back identical, derived data included"
    );
    let obj = nav.to_obj();
    assert_eq!(
        obj.lines().filter(|l| l.starts_with("v ")).count(),
        nav.vertices().len()
    );
    assert_eq!(
        obj.lines().filter(|l| l.starts_with("f ")).count(),
        nav.polygons().len()
    );
    // Truncated anywhere, padded, or with a bad header: a clear error.
    for cut in [0, 7, 8, 11, 40, 75, 80, bytes.len() / 3, bytes.len() - 1] {
        let e = NavMesh::from_bytes(&bytes[..cut]).unwrap_err().to_string();
        assert!(e.contains("corrupt navmesh file"), "{e}");
    }
    let mut padded = bytes.clone();
    padded.push(0);
    assert!(
        NavMesh::from_bytes(&padded)
            .unwrap_err()
            .to_string()
            .contains("unexpected bytes")
    );
    let mut magic = bytes.clone();
    magic[0] = b'X';
    assert!(
        NavMesh::from_bytes(&magic)
            .unwrap_err()
            .to_string()
            .contains("magic")
    );
    let mut version = bytes.clone();
    version[8] = 9;
    assert!(
        NavMesh::from_bytes(&version)
            .unwrap_err()
            .to_string()
            .contains("version 9")
    );
    // Absurd counts are refused before allocating.
    let mut counts = bytes.clone();
    counts[64..68].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(
        NavMesh::from_bytes(&counts)
            .unwrap_err()
            .to_string()
            .contains("exceed")
    );
    // A polygon naming a vertex that does not exist.
    let mut index = bytes.clone();
    let first_poly = 76 + 12 * nav.vertices().len();
    index[first_poly + 4..first_poly + 8].copy_from_slice(&9_999_999u32.to_le_bytes());
    assert!(
        NavMesh::from_bytes(&index)
            .unwrap_err()
            .to_string()
            .contains("uses vertex 9999999")
    );
    // A NaN coordinate.
    let mut nan = bytes.clone();
    nan[76..80].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(
        NavMesh::from_bytes(&nan)
            .unwrap_err()
            .to_string()
            .contains("not finite")
    );
}

proptest::proptest! {
    #[test]
    fn garbage_navmesh_bytes_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..400)) {
        let _ = NavMesh::from_bytes(&bytes);
        let mut framed = b"HSNAVMSH\x01\0\0\0".to_vec();
        framed.extend_from_slice(&bytes);
        let _ = NavMesh::from_bytes(&framed);
    }
}

/// A box 0.54 m from the floor's edge leaves a channel a few cells wide
/// that rerecast 0.5 cannot merge into the floor's outline at any voxel
/// phase (the build failed before). The last try erodes one cell more: the
/// channel closes, the rest of the floor is there and connected.
#[test]
fn a_channel_rerecast_cannot_triangulate_closes_under_one_more_cell_of_erosion() {
    let mut m = floor(7.0, 7.0);
    m.push_cuboid(
        [0.539_542_56, 0.0, 2.664_841_4],
        [1.310_693_6, 1.0, 4.319_531_4],
        [90, 90, 90, 255],
        InstanceId(2),
    );
    let nav = NavMesh::build(&m, &NavMeshSettings::objectnav()).unwrap();
    // The floor less a 0.25 m border and the box's footprint with its
    // margin, about 39.5 m², less the closed channel beside the box.
    let main = &nav.islands()[0];
    assert!(main.area > 37.0 && main.area < 40.0, "area {}", main.area);
    let (a, b) = (Point3::new(3.5, 0.0, 0.5), Point3::new(3.5, 0.0, 6.5));
    let path = nav
        .find_path(&a, &b)
        .unwrap()
        .expect("both ends on the main island");
    assert!(
        (path.length - 6.0).abs() < 1e-3,
        "a straight line: {}",
        path.length
    );
    let around = nav
        .find_path(&Point3::new(0.9, 0.0, 2.0), &Point3::new(0.9, 0.0, 5.0))
        .unwrap()
        .expect("around the box");
    assert!(
        around.length > 3.0,
        "it goes around the box: {}",
        around.length
    );
}
