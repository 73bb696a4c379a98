//! Exact geodesics: equal to a brute-force visibility-graph oracle on random
//! layouts, and metric properties on procedural homes.

use homeseek_geometry::InstanceId;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{Point3, TriMesh, Vector2};
use homeseek_nav::{NavError, NavMesh, NavMeshSettings};
use proptest::prelude::*;
use rand_core::SeedableRng;

mod common;

fn quad_floor(m: &mut TriMesh, w: f32, d: f32) {
    let c = [200, 200, 200, 255];
    let v = [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)]
        .map(|(x, z)| m.push_vertex(Point3::new(x, 0.0, z), c));
    m.push_triangle([v[0], v[2], v[1]], InstanceId(1));
    m.push_triangle([v[0], v[3], v[2]], InstanceId(1));
}

use common::cuboid;

fn xz(p: &Point3) -> Vector2 {
    Vector2::new(p.x, p.z)
}

/// Vertices where the island's polygons touch only at the vertex: the
/// polygons around it are not all joined by edges through it.
fn pinches(nav: &NavMesh, island: u32) -> Vec<Vector2> {
    let mut out = Vec::new();
    for v in 0..nav.vertices().len() as u32 {
        let around: Vec<usize> = (0..nav.polygons().len())
            .filter(|&p| {
                nav.polygons()[p].island == island && nav.polygons()[p].vertices.contains(&v)
            })
            .collect();
        if around.len() < 2 {
            continue;
        }
        let mut group = vec![around[0]];
        let mut grew = true;
        while grew {
            grew = false;
            for &p in &around {
                if group.contains(&p) {
                    continue;
                }
                let joined = group.iter().any(|&q| {
                    let pq = &nav.polygons()[q];
                    (0..pq.vertices.len()).any(|i| {
                        let (x, y) = (pq.vertices[i], pq.vertices[(i + 1) % pq.vertices.len()]);
                        (x == v || y == v) && pq.neighbours[i] == Some(p as u32)
                    })
                });
                if joined {
                    group.push(p);
                    grew = true;
                }
            }
        }
        if group.len() < around.len() {
            out.push(xz(&nav.vertices()[v as usize]));
        }
    }
    out
}

/// The oracle: Dijkstra over every wall vertex of the island, with
/// visibility decided by brute force (no proper crossing with any wall, no
/// passing through a pinch point, and points every 5 mm inside some
/// polygon), sharing no code with the library beyond the navmesh itself.
fn oracle(nav: &NavMesh, a: Point3, b: Point3, island: u32) -> f32 {
    let pinch = pinches(nav, island);
    let polys: Vec<Vec<Vector2>> = nav
        .polygons()
        .iter()
        .filter(|p| p.island == island)
        .map(|p| {
            p.vertices
                .iter()
                .map(|&v| xz(&nav.vertices()[v as usize]))
                .collect()
        })
        .collect();
    let mut walls = Vec::new();
    let mut nodes = vec![xz(&a), xz(&b)];
    for p in nav.polygons().iter().filter(|p| p.island == island) {
        for i in 0..p.vertices.len() {
            if p.neighbours[i].is_none() {
                let (u, v) = (p.vertices[i], p.vertices[(i + 1) % p.vertices.len()]);
                walls.push((
                    xz(&nav.vertices()[u as usize]),
                    xz(&nav.vertices()[v as usize]),
                ));
                let q = xz(&nav.vertices()[u as usize]);
                if !pinch.iter().any(|x| (x - q).norm() < 1e-6) {
                    nodes.push(q);
                }
            }
        }
    }
    let cross = |a: Vector2, b: Vector2| a.x * b.y - a.y * b.x;
    let inside = |p: Vector2| {
        polys.iter().any(|poly| {
            let n = poly.len();
            let s: Vec<f32> = (0..n)
                .map(|i| {
                    cross(poly[(i + 1) % n] - poly[i], p - poly[i])
                        / (poly[(i + 1) % n] - poly[i]).norm()
                })
                .collect();
            s.iter().all(|&x| x >= -2e-5) || s.iter().all(|&x| x <= 2e-5)
        })
    };
    let sees = |p: Vector2, q: Vector2| {
        for &(c, d) in &walls {
            let (d1, d2) = (cross(q - p, c - p), cross(q - p, d - p));
            let (d3, d4) = (cross(d - c, p - c), cross(d - c, q - c));
            let tol = 1e-5 * (q - p).norm().max(1e-6);
            let tol2 = 1e-5 * (d - c).norm().max(1e-6);
            if ((d1 > tol && d2 < -tol) || (d1 < -tol && d2 > tol))
                && ((d3 > tol2 && d4 < -tol2) || (d3 < -tol2 && d4 > tol2))
            {
                return false;
            }
        }
        let len = (q - p).norm();
        for &x in &pinch {
            let t = (x - p).dot(&(q - p)) / (len * len).max(1e-12);
            let off = ((x - p) - (q - p) * t).norm();
            if t * len > 1e-4 && (1.0 - t) * len > 1e-4 && off < 1e-5 {
                return false;
            }
        }
        let steps = (len / 0.005).ceil().max(1.0) as usize;
        (0..=steps).all(|k| inside(p + (q - p) * (k as f32 / steps as f32)))
    };
    common::dijkstra_to_second(
        nodes.len(),
        |u, v| sees(nodes[u], nodes[v]),
        |u, v| (nodes[v] - nodes[u]).norm(),
    )
}

/// Random box obstacles on a 7 × 7 m floor.
fn layout() -> impl Strategy<Value = Vec<[f32; 4]>> {
    prop::collection::vec(
        (0.5f32..6.0, 0.5f32..6.0, 0.3f32..2.0, 0.3f32..2.0)
            .prop_map(|(x, z, w, d)| [x, z, (x + w).min(6.5), (z + d).min(6.5)]),
        1..5,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn geodesics_equal_the_brute_force_oracle(boxes in layout(), seed in any::<u64>()) {
        let mut m = TriMesh::new();
        quad_floor(&mut m, 7.0, 7.0);
        for b in &boxes {
            cuboid(&mut m, [b[0], 0.0, b[1]], [b[2], 1.0, b[3]]);
        }
        // Every layout builds (a channel rerecast cannot triangulate closes
        // under one more cell of erosion).
        let nav = match NavMesh::build(&m, &NavMeshSettings::objectnav()) {
            Ok(n) => n,
            Err(NavError::NoWalkableSurface { .. }) => return Ok(()),
            Err(e) => panic!("{e}"),
        };
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        for _ in 0..6 {
            let a = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let b = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let path = nav.find_path(&a, &b).unwrap().unwrap();
            let want = oracle(&nav, a, b, 0);
            prop_assert!((path.length - want).abs() <= 1e-4 * want.max(1.0), "ours {} oracle {}", path.length, want);
            // The path stays on the navmesh.
            for w in path.points.windows(2) {
                for k in 0..=20 {
                    let p = w[0] + (w[1] - w[0]) * (k as f32 / 20.0);
                    prop_assert!(nav.project(&p).unwrap().is_some_and(|q| (xz(&q.point) - xz(&p)).norm() < 1e-3), "{p:?} off the mesh");
                }
            }
        }
    }
}

#[test]
fn around_a_wall_with_a_gap() {
    // A 10 × 10 m floor split by a wall with a 1.5 m gap at one end.
    let mut m = TriMesh::new();
    quad_floor(&mut m, 10.0, 10.0);
    cuboid(&mut m, [0.0, 0.0, 4.9], [8.5, 2.0, 5.1]);
    let nav = NavMesh::build(&m, &NavMeshSettings::objectnav()).unwrap();
    let (a, b) = (Point3::new(2.0, 0.0, 2.0), Point3::new(2.0, 0.0, 8.0));
    let path = nav.find_path(&a, &b).unwrap().unwrap();
    // Around the wall's end (8.5, 5.0) pushed out by the 0.2 m erosion, plus half the wall:
    // two straight legs via about (8.7, 4.7) and (8.7, 5.3).
    let corner = ((8.7f32 - 2.0).powi(2) + (4.7f32 - 2.0).powi(2)).sqrt();
    let analytic = 2.0 * corner + 0.6;
    assert!(
        path.length > 12.0 && (path.length - analytic).abs() < 0.1,
        "{} vs {analytic}",
        path.length
    );
    assert!(path.points.len() >= 3, "{:?}", path.points);
    // A straight line where nothing is in the way, and symmetry.
    let direct = nav
        .find_path(&a, &Point3::new(6.0, 0.0, 3.0))
        .unwrap()
        .unwrap();
    assert!((direct.length - (4.0f32.powi(2) + 1.0).sqrt()).abs() < 1e-4);
    assert_eq!(direct.points.len(), 2);
    let back = nav.find_path(&b, &a).unwrap().unwrap();
    assert!((back.length - path.length).abs() < 1e-4);
}

#[test]
fn homes_satisfy_metric_properties_and_multi_goal_is_the_minimum() {
    for seed in 0..6u64 {
        let scene = generate_home(
            &HomeParams {
                rooms: 4 + seed as usize,
                ..HomeParams::default()
            },
            seed,
        )
        .unwrap();
        let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let pts: Vec<Point3> = (0..8)
            .map(|_| nav.random_navigable_point(&mut rng, Some(0)).unwrap().point)
            .collect();
        let d = |a: &Point3, b: &Point3| nav.find_path(a, b).unwrap().unwrap().length;
        for a in &pts {
            for b in &pts {
                let ab = d(a, b);
                assert!(ab >= (a - b).norm() - 1e-4, "shorter than a straight line");
                assert!((ab - d(b, a)).abs() < 1e-3 * ab.max(1.0), "asymmetric");
                for c in &pts[..3] {
                    assert!(d(a, c) <= ab + d(b, c) + 1e-3, "triangle inequality");
                }
            }
            let multi = nav.find_path_to_any(a, &pts[4..]).unwrap().unwrap();
            let singles: Vec<f32> = pts[4..].iter().map(|g| d(a, g)).collect();
            let min = singles.iter().copied().fold(f32::INFINITY, f32::min);
            assert!(
                (multi.path.length - min).abs() < 1e-4 * min.max(1.0),
                "{} vs {min}",
                multi.path.length
            );
            assert!((singles[multi.goal] - min).abs() < 1e-4 * min.max(1.0));
        }
    }
}

#[test]
fn unreachable_and_bad_queries() {
    let mut m = TriMesh::new();
    quad_floor(&mut m, 4.0, 4.0);
    // A second floor far away: another island.
    let c = [200, 200, 200, 255];
    let v = [(20.0, 0.0), (24.0, 0.0), (24.0, 4.0), (20.0, 4.0)]
        .map(|(x, z)| m.push_vertex(Point3::new(x, 0.0, z), c));
    m.push_triangle([v[0], v[2], v[1]], InstanceId(1));
    m.push_triangle([v[0], v[3], v[2]], InstanceId(1));
    let nav = NavMesh::build(&m, &NavMeshSettings::objectnav()).unwrap();
    assert_eq!(nav.islands().len(), 2);
    let (a, b) = (Point3::new(2.0, 0.0, 2.0), Point3::new(22.0, 0.0, 2.0));
    assert_eq!(nav.find_path(&a, &b).unwrap(), None, "different islands");
    assert_eq!(
        nav.find_path(&a, &Point3::new(60.0, 0.0, 60.0)).unwrap(),
        None,
        "goal off the mesh"
    );
    assert!(nav.find_path(&Point3::new(f32::NAN, 0.0, 0.0), &b).is_err());
    // Unprojectable goals are skipped; the reachable one wins.
    let multi = nav
        .find_path_to_any(
            &a,
            &[Point3::new(60.0, 0.0, 60.0), b, Point3::new(3.0, 0.0, 3.0)],
        )
        .unwrap()
        .unwrap();
    assert_eq!(multi.goal, 2);
    let zero = nav.find_path(&a, &a).unwrap().unwrap();
    assert_eq!(zero.length, 0.0);
}
