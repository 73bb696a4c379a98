//! Exact geodesics on an island with two storeys: a mezzanine over half of
//! a ground floor, reached by a ramp. Checked against a brute-force oracle
//! that follows segments through the polygons by sampling, sharing no code
//! with the library beyond the navmesh itself.

use homeseek_geometry::InstanceId;
use homeseek_geometry::{Point3, TriMesh, Vector2};
use homeseek_nav::{GreedyGeodesicFollower, NavError, NavMesh, NavMeshSettings};
use proptest::prelude::*;
use rand_core::SeedableRng;

mod common;

const GREY: [u8; 4] = [200, 200, 200, 255];

fn quad(m: &mut TriMesh, c: [Point3; 4]) {
    let v = c.map(|p| m.push_vertex(p, GREY));
    m.push_triangle([v[0], v[2], v[1]], InstanceId(1));
    m.push_triangle([v[0], v[3], v[2]], InstanceId(1));
}

use common::cuboid;

/// Height of the mezzanine's floor.
const UPPER: f32 = 2.2;

/// A 10 × 6 m ground floor; a mezzanine slab over x < 5 (2 m clearance
/// beneath it); a 2 m wide ramp from its edge down to the ground at x = 9;
/// boxes on both storeys.
fn building(ground_boxes: &[[f32; 4]], upper_boxes: &[[f32; 4]]) -> TriMesh {
    let mut m = TriMesh::new();
    let p = Point3::new;
    quad(
        &mut m,
        [p(0., 0., 0.), p(10., 0., 0.), p(10., 0., 6.), p(0., 0., 6.)],
    );
    cuboid(&mut m, [0.0, 2.0, 0.0], [5.0, UPPER, 6.0]);
    quad(
        &mut m,
        [
            p(5., UPPER, 0.),
            p(9., 0., 0.),
            p(9., 0., 2.),
            p(5., UPPER, 2.),
        ],
    );
    for b in ground_boxes {
        cuboid(&mut m, [b[0], 0.0, b[1]], [b[2], 1.0, b[3]]);
    }
    for b in upper_boxes {
        cuboid(&mut m, [b[0], UPPER, b[1]], [b[2], UPPER + 1.0, b[3]]);
    }
    m
}

fn xz(p: &Point3) -> Vector2 {
    Vector2::new(p.x, p.z)
}

fn cross(a: Vector2, b: Vector2) -> f32 {
    a.x * b.y - a.y * b.x
}

/// A path's length on the floor plane (the metric the geodesic minimises).
fn plane_length(points: &[Point3]) -> f32 {
    points
        .windows(2)
        .map(|w| (xz(&w[1]) - xz(&w[0])).norm())
        .sum()
}

/// The oracle's view of the island: its polygons' floor-plane corners and
/// their neighbours.
struct Surface<'a> {
    nav: &'a NavMesh,
    island: u32,
}

impl Surface<'_> {
    fn corners(&self, poly: usize) -> Vec<Vector2> {
        self.nav.polygons()[poly]
            .vertices
            .iter()
            .map(|&v| xz(&self.nav.vertices()[v as usize]))
            .collect()
    }

    /// Point in convex polygon with a small outward tolerance.
    fn contains(&self, poly: usize, p: Vector2) -> bool {
        let c = self.corners(poly);
        let n = c.len();
        let s: Vec<f32> = (0..n)
            .map(|i| cross(c[(i + 1) % n] - c[i], p - c[i]) / (c[(i + 1) % n] - c[i]).norm())
            .collect();
        s.iter().all(|&x| x >= -2e-5) || s.iter().all(|&x| x <= 2e-5)
    }

    /// True when segment `s0 → s1` comes within the tolerance of polygon
    /// `poly`: an end inside, or an edge crossed or touched.
    fn meets(&self, poly: usize, s0: Vector2, s1: Vector2) -> bool {
        if self.contains(poly, s0) || self.contains(poly, s1) {
            return true;
        }
        let point_seg = |p: Vector2, a: Vector2, b: Vector2| {
            let d = b - a;
            let t = ((p - a).dot(&d) / d.norm_squared().max(1e-12)).clamp(0.0, 1.0);
            (a + d * t - p).norm()
        };
        let c = self.corners(poly);
        (0..c.len()).any(|i| {
            let (a, b) = (c[i], c[(i + 1) % c.len()]);
            let crosses = cross(s1 - s0, a - s0) * cross(s1 - s0, b - s0) < 0.0
                && cross(b - a, s0 - a) * cross(b - a, s1 - a) < 0.0;
            crosses
                || [
                    point_seg(a, s0, s1),
                    point_seg(b, s0, s1),
                    point_seg(s0, a, b),
                    point_seg(s1, a, b),
                ]
                .iter()
                .any(|&d| d <= 2e-5)
        })
    }

    /// The polygons of the island holding surface point `p` (its storey
    /// told by height).
    fn at(&self, p: &Point3) -> Vec<usize> {
        (0..self.nav.polygons().len())
            .filter(|&i| {
                self.nav.polygons()[i].island == self.island
                    && self.contains(i, xz(p))
                    && (self.nav.height_at(i as u32, p.x, p.z) - p.y).abs() < 0.4
            })
            .collect()
    }

    /// Follows `p → q` in 5 mm steps: at each sample, the polygons holding
    /// it that are, or join across edges through polygons the last step
    /// meets, one that held the previous sample. Visible when one holding
    /// `q` on its storey is still held at the end.
    fn sees(&self, p: &Point3, q: &Point3) -> bool {
        let polys = self.nav.polygons();
        let mut held = self.at(p);
        let (a, b) = (xz(p), xz(q));
        let steps = ((b - a).norm() / 0.005).ceil().max(1.0) as usize;
        let mut prev = a;
        for k in 1..=steps {
            let x = a + (b - a) * (k as f32 / steps as f32);
            // Across edges from the previous sample's polygons through the
            // polygons the step passes (a vertex's fan included).
            let mut met = held.clone();
            let mut frontier = held.clone();
            while let Some(i) = frontier.pop() {
                for &nb in polys[i].neighbours.iter().flatten() {
                    let nb = nb as usize;
                    if !met.contains(&nb) && self.meets(nb, prev, x) {
                        met.push(nb);
                        frontier.push(nb);
                    }
                }
            }
            let next: Vec<usize> = met.into_iter().filter(|&i| self.contains(i, x)).collect();
            if next.is_empty() {
                return false;
            }
            held = next;
            prev = x;
        }
        held.iter()
            .any(|&i| (self.nav.height_at(i as u32, q.x, q.z) - q.y).abs() < 0.4)
    }
}

/// Whether the walkable area pinches to a point at vertex `v`: the
/// polygons around it fall into several fans that share no edge at `v`. A
/// path cannot pass there (the library's invariant, and Detour's: no
/// polygon adjacency crosses it), so such a vertex is no waypoint.
fn is_pinch(nav: &NavMesh, v: u32) -> bool {
    let polys = nav.polygons();
    let around: Vec<usize> = (0..polys.len())
        .filter(|&i| polys[i].vertices.contains(&v))
        .collect();
    let mut reached = vec![around[0]];
    let mut frontier = vec![around[0]];
    while let Some(i) = frontier.pop() {
        let k = polys[i].vertices.len();
        for e in 0..k {
            // Edges of polygon i that end at v, and the neighbour across.
            let (s, t) = (polys[i].vertices[e], polys[i].vertices[(e + 1) % k]);
            if s != v && t != v {
                continue;
            }
            if let Some(n) = polys[i].neighbours[e].map(|n| n as usize)
                && !reached.contains(&n)
            {
                reached.push(n);
                frontier.push(n);
            }
        }
    }
    reached.len() < around.len()
}

/// Dijkstra over every wall vertex of the island (nodes with their storey's
/// height) on the floor-plane metric, visibility by [`Surface::sees`].
fn oracle(nav: &NavMesh, a: Point3, b: Point3, island: u32) -> f32 {
    let s = Surface { nav, island };
    let mut nodes = vec![a, b];
    for p in nav.polygons().iter().filter(|p| p.island == island) {
        for i in 0..p.vertices.len() {
            if p.neighbours[i].is_none() && !is_pinch(nav, p.vertices[i]) {
                let v = nav.vertices()[p.vertices[i] as usize];
                if !nodes.contains(&v) {
                    nodes.push(v);
                }
            }
        }
    }
    common::dijkstra_to_second(
        nodes.len(),
        |u, v| s.sees(&nodes[u], &nodes[v]),
        |u, v| (xz(&nodes[v]) - xz(&nodes[u])).norm(),
    )
}

#[test]
fn both_storeys_are_one_island_and_paths_between_them_take_the_ramp() {
    let nav = NavMesh::build(&building(&[], &[]), &NavMeshSettings::objectnav()).unwrap();
    let below = Point3::new(2.0, 0.0, 4.0);
    let above = Point3::new(2.0, UPPER, 4.0);
    let (b, a) = (
        nav.project(&below).unwrap().unwrap(),
        nav.project(&above).unwrap().unwrap(),
    );
    assert!(b.point.y.abs() < 0.05 && (a.point.y - UPPER).abs() < 0.05);
    let island = nav.polygons()[b.polygon as usize].island;
    assert_eq!(
        island,
        nav.polygons()[a.polygon as usize].island,
        "one island"
    );
    let path = nav.find_path(&below, &above).unwrap().unwrap();
    // Out from under the mezzanine to the ramp's foot (x = 9), up the ramp
    // (to x = 5) and back over the mezzanine: about 7.3 + 4 + 3.7 m on the
    // floor plane.
    let flat = plane_length(&path.points);
    assert!((13.5..16.0).contains(&flat), "{flat} m: {:?}", path.points);
    assert!(path.points.iter().any(|p| p.x > 8.5), "{:?}", path.points);
    assert!(path.length > flat, "the climb adds to the 3-D length");
    // Straight across one storey, under or over the other.
    let across = nav
        .find_path(&Point3::new(1.0, 0.0, 3.0), &Point3::new(4.0, 0.0, 3.0))
        .unwrap()
        .unwrap();
    assert!((across.length - 3.0).abs() < 1e-4, "{}", across.length);
    let over = nav
        .find_path(&Point3::new(1.0, UPPER, 3.0), &Point3::new(4.0, UPPER, 5.0))
        .unwrap()
        .unwrap();
    assert!((over.length - 13f32.sqrt()).abs() < 1e-3, "{}", over.length);
    // The field and the multi-goal search agree with single paths.
    let goals = [above, Point3::new(8.0, 0.0, 5.0)];
    let field = nav.geodesic_field(&goals).unwrap();
    let multi = nav.find_path_to_any(&below, &goals).unwrap().unwrap();
    let single = nav.find_path(&below, &goals[multi.goal]).unwrap().unwrap();
    assert!((multi.path.length - single.length).abs() < 1e-4);
    assert!((field.distance(&below).unwrap() - plane_length(&multi.path.points)).abs() < 1e-3);
    assert_eq!(
        nav.find_path(&Point3::new(f32::NAN, 0.0, 0.0), &above)
            .err(),
        Some(NavError::NotFinite { what: "point" })
    );
}

#[test]
fn walls_of_the_other_storey_are_not_obstacles() {
    let nav = NavMesh::build(&building(&[], &[]), &NavMeshSettings::objectnav()).unwrap();
    // Over the mezzanine's edge (x = 5 less the 0.18 m erosion): 0.82 m.
    let up = nav
        .distance_to_closest_obstacle(&Point3::new(4.0, UPPER, 3.0), 1.5)
        .unwrap();
    assert!((up - 0.82).abs() < 0.03, "{up}");
    // Below it the ground runs on: no wall within 1.5 m.
    let down = nav
        .distance_to_closest_obstacle(&Point3::new(4.4, 0.0, 3.0), 1.5)
        .unwrap();
    assert_eq!(down, 1.5);
}

/// The nearest wall by brute force over every wall of the island equals
/// the polygon search on one storey.
#[test]
fn the_wall_search_finds_the_nearest_wall_on_one_storey() {
    let scene = homeseek_geometry::procgen::generate_home(&Default::default(), 3).unwrap();
    let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    for _ in 0..200 {
        let p = nav.random_navigable_point(&mut rng, Some(0)).unwrap();
        let q = xz(&p.point);
        let mut want = 1.0f32;
        for poly in nav.polygons().iter().filter(|g| g.island == 0) {
            let k = poly.vertices.len();
            for i in 0..k {
                if poly.neighbours[i].is_none() {
                    let a = xz(&nav.vertices()[poly.vertices[i] as usize]);
                    let b = xz(&nav.vertices()[poly.vertices[(i + 1) % k] as usize]);
                    let t = ((q - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                    want = want.min((a + (b - a) * t - q).norm());
                }
            }
        }
        let got = nav.distance_to_closest_obstacle(&p.point, 1.0).unwrap();
        assert!(
            (got - want).abs() < 1e-5,
            "{got} vs {want} at {:?}",
            p.point
        );
    }
}

#[test]
fn the_greedy_follower_climbs_to_the_storey_above() {
    let nav = NavMesh::build(
        &building(&[[6.0, 3.0, 7.0, 4.0]], &[[2.0, 1.0, 3.0, 3.5]]),
        &NavMeshSettings::objectnav(),
    )
    .unwrap();
    let goal = Point3::new(1.0, UPPER, 2.0);
    let field = nav.geodesic_field(&[goal]).unwrap();
    for (start, yaw) in [
        (Point3::new(1.0, 0.0, 2.0), 0.0f32),
        (Point3::new(3.0, 0.0, 5.0), 2.0),
        (Point3::new(9.5, 0.0, 5.5), 4.0),
    ] {
        let mut f = GreedyGeodesicFollower::default();
        let start = nav.snap_point(&start).unwrap().unwrap();
        let geodesic = field.distance(&start).unwrap();
        assert!(geodesic > 8.0, "{geodesic}");
        let walk = common::follow(&nav, &field, &mut f, start, yaw, 1000);
        let (stopped, pos) = (walk.stopped, walk.end);
        assert!(stopped, "no STOP from {start:?}, at {pos:?}");
        assert!(
            field.distance(&pos).unwrap() < f.goal_radius && (pos.y - UPPER).abs() < 0.05,
            "stopped at {pos:?}"
        );
    }
}

/// Boxes away from the ramp: on the ground (x in 0.5..9.5, z in 2.5..5.5)
/// and on the mezzanine (x in 0.5..4.5).
fn boxes(x: (f32, f32), z: (f32, f32)) -> impl Strategy<Value = Vec<[f32; 4]>> {
    prop::collection::vec(
        (x.0..x.1, z.0..z.1, 0.3f32..1.5, 0.3f32..1.5)
            .prop_map(move |(bx, bz, w, d)| [bx, bz, (bx + w).min(x.1), (bz + d).min(z.1)]),
        0..3,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    #[test]
    fn two_storey_geodesics_equal_the_brute_force_oracle(
        ground in boxes((0.5, 9.5), (2.5, 5.5)),
        upper in boxes((0.5, 4.5), (0.5, 5.5)),
        seed in any::<u64>(),
    ) {
        let nav = NavMesh::build(&building(&ground, &upper), &NavMeshSettings::objectnav()).unwrap();
        let island = nav.island_of(&Point3::new(9.5, 0.0, 1.0)).unwrap().unwrap();
        prop_assert_eq!(Some(island), nav.island_of(&Point3::new(5.5, 1.9, 1.0)).unwrap(), "the ramp joins the ground");
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let surface = Surface { nav: &nav, island };
        for _ in 0..4 {
            let a = nav.random_navigable_point(&mut rng, Some(island)).unwrap().point;
            let b = nav.random_navigable_point(&mut rng, Some(island)).unwrap().point;
            let path = nav.find_path(&a, &b).unwrap().unwrap();
            let ours = plane_length(&path.points);
            let want = oracle(&nav, a, b, island);
            prop_assert!((ours - want).abs() <= 1e-4 * want.max(1.0), "ours {} oracle {} from {:?} to {:?}", ours, want, a, b);
            // Every leg stays on the surface, storey by storey.
            for w in path.points.windows(2) {
                prop_assert!(surface.sees(&w[0], &w[1]), "leg {:?} -> {:?} leaves the surface", w[0], w[1]);
            }
            let back = nav.find_path(&b, &a).unwrap().unwrap();
            prop_assert!((plane_length(&back.points) - ours).abs() <= 1e-4 * ours.max(1.0));
        }
    }
}

/// Generated homes of two and three storeys: Recast walks every flight, so
/// the storeys are one island reaching every room, and the greedy follower
/// climbs from the ground floor to the top storey's farthest room.
#[test]
fn generated_storeys_are_one_island_joined_by_their_stairs() {
    use homeseek_geometry::ObjectCategory;
    use homeseek_geometry::procgen::{HomeParams, generate_home};
    for (seed, storeys) in [(1u64, 2usize), (2, 2), (3, 3)] {
        let params = HomeParams {
            rooms: 5,
            storeys,
            ..HomeParams::default()
        };
        let scene = generate_home(&params, seed).unwrap();
        assert_eq!(scene.levels.len(), storeys);
        assert_eq!(
            scene.objects_of(ObjectCategory::Stairs).count(),
            storeys - 1
        );
        let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
        // Every room of every storey has floor on the main island.
        let on_main = |p: &Point3| {
            nav.project(p)
                .unwrap()
                .filter(|q| (q.point.y - p.y).abs() < 0.05)
                .is_some_and(|q| nav.polygons()[q.polygon as usize].island == 0)
        };
        for r in &scene.rooms {
            let y = scene.levels[r.level as usize].floor_y;
            let found = (0..15 * 15).any(|k| {
                let (i, j) = ((k / 15) as f32 + 0.5, (k % 15) as f32 + 0.5);
                on_main(&Point3::new(
                    r.aabb.min.x + (r.aabb.max.x - r.aabb.min.x) * i / 15.0,
                    y,
                    r.aabb.min.z + (r.aabb.max.z - r.aabb.min.z) * j / 15.0,
                ))
            });
            assert!(
                found,
                "seed {seed}: room {} (level {}) is not on the main island",
                r.id, r.level
            );
        }
        // From the ground floor's first room to the top storey's room
        // farthest from it: a path that climbs every flight.
        let top = (storeys - 1) as u32;
        let start = scene.rooms.iter().find(|r| r.level == 0).unwrap();
        let start = nav
            .snap_point(&Point3::new(
                start.aabb.center().x,
                0.0,
                start.aabb.center().z,
            ))
            .unwrap()
            .unwrap();
        let goal = scene
            .rooms
            .iter()
            .filter(|r| r.level == top)
            .filter_map(|r| {
                let c = r.aabb.center();
                nav.snap_point(&Point3::new(c.x, scene.levels[top as usize].floor_y, c.z))
                    .unwrap()
            })
            .filter(|p| on_main(p))
            .max_by(|a, b| {
                (xz(a) - xz(&start))
                    .norm()
                    .total_cmp(&(xz(b) - xz(&start)).norm())
            })
            .unwrap();
        let path = nav
            .find_path(&start, &goal)
            .unwrap()
            .expect("a path upstairs");
        let climb = goal.y - start.y;
        assert!(climb > 2.5 * top as f32, "seed {seed}: {climb}");
        assert!(path.length >= (goal - start).norm() - 1e-3);
        // The path's corners stay on the walkable surface: the flights'
        // treads or the floors, never a height in between off the stairs.
        let stairs: Vec<_> = scene.objects_of(ObjectCategory::Stairs).collect();
        for p in &path.points {
            let on_floor = scene.levels.iter().any(|l| (p.y - l.floor_y).abs() < 0.05);
            let on_stairs = stairs
                .iter()
                .any(|s| s.aabb.expanded(0.3).contains_point(p));
            assert!(on_floor || on_stairs, "seed {seed}: corner {p:?} floats");
        }
        let field = nav.geodesic_field(&[goal]).unwrap();
        let mut f = GreedyGeodesicFollower::default();
        let walk = common::follow(&nav, &field, &mut f, start, 0.0, 3000);
        assert!(walk.stopped, "seed {seed}: no STOP, at {:?}", walk.end);
        assert!(
            field.distance(&walk.end).unwrap() < f.goal_radius && (walk.end.y - goal.y).abs() < 0.1,
            "seed {seed}: stopped at {:?} for {goal:?}",
            walk.end
        );
    }
}
