//! `try_step`, the geodesic field and the greedy follower.

use homeseek_geometry::InstanceId;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{Point3, TriMesh};
use homeseek_nav::motion::collided;
use homeseek_nav::{GreedyGeodesicFollower, NavMesh, NavMeshSettings};
use rand_core::{Rng, SeedableRng};

mod common;

fn floor(w: f32, d: f32) -> TriMesh {
    let mut m = TriMesh::new();
    let c = [200, 200, 200, 255];
    let v = [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)]
        .map(|(x, z)| m.push_vertex(Point3::new(x, 0.0, z), c));
    m.push_triangle([v[0], v[2], v[1]], InstanceId(1));
    m.push_triangle([v[0], v[3], v[2]], InstanceId(1));
    m
}

#[test]
fn try_step_stops_or_slides_at_walls() {
    // The walkable square is [0.2, 3.8]² after erosion.
    let nav = NavMesh::build(&floor(4.0, 4.0), &NavMeshSettings::objectnav()).unwrap();
    let s = Point3::new(2.0, 0.0, 2.0);
    // Free move: exactly the requested end.
    let e = Point3::new(2.0, 0.0, 1.75);
    for sliding in [false, true] {
        let r = nav.try_step(&s, &e, sliding).unwrap();
        assert!((r - e).norm() < 1e-5);
        assert!(!collided(&s, &e, &r));
    }
    // Into the wall near z = 0.2, at 45°: no sliding stops on the wall along
    // the segment; sliding ends at the wall point nearest the target.
    let s = Point3::new(2.0, 0.0, 0.35);
    let e = Point3::new(1.75, 0.0, 0.10);
    let wall = nav.bounds().min.z; // where erosion put the wall
    let stop = nav.try_step(&s, &e, false).unwrap();
    assert!(
        (stop.z - wall).abs() < 1e-4 && (stop.x - (2.0 - (0.35 - wall))).abs() < 1e-4,
        "{stop:?}"
    );
    let slide = nav.try_step(&s, &e, true).unwrap();
    assert!(
        (slide.z - wall).abs() < 1e-4 && (slide.x - 1.75).abs() < 1e-4,
        "{slide:?}"
    );
    assert!(collided(&s, &e, &stop) && collided(&s, &e, &slide));
    assert!(
        (slide - s).norm() > (stop - s).norm(),
        "sliding gets further"
    );
    // Off the mesh: stay put.
    let far = Point3::new(50.0, 0.0, 50.0);
    assert_eq!(nav.try_step(&far, &s, false).unwrap(), far);
    assert!(
        nav.try_step(&Point3::new(f32::NAN, 0.0, 0.0), &s, false)
            .is_err()
    );
}

#[test]
fn the_field_equals_multi_goal_paths() {
    for seed in 0..4u64 {
        let scene = generate_home(
            &HomeParams {
                rooms: 5 + seed as usize,
                ..HomeParams::default()
            },
            seed,
        )
        .unwrap();
        let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let goals: Vec<Point3> = (0..40)
            .map(|_| nav.random_navigable_point(&mut rng, Some(0)).unwrap().point)
            .collect();
        let field = nav.geodesic_field(&goals).unwrap();
        for _ in 0..60 {
            let p = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let want = nav
                .find_path_to_any(&p, &goals)
                .unwrap()
                .unwrap()
                .path
                .length;
            let got = field.distance(&p).unwrap();
            assert!(
                (got - want).abs() < 1e-3 * want.max(1.0),
                "field {got} vs path {want}"
            );
        }
        assert_eq!(
            field.distance(&Point3::new(500.0, 0.0, 500.0)).unwrap(),
            f32::INFINITY
        );
    }
}

/// Habitat's follower test: random start/goal pairs with geodesic > 2 m,
/// 30° turns, no sliding; SPL = success · L / max(L, P).
#[test]
fn the_follower_reaches_goals_with_high_spl() {
    let (mut spl_sum, mut episodes, mut successes) = (0.0f64, 0usize, 0usize);
    for seed in 0..20u64 {
        let rooms = 3 + (seed as usize % 10);
        let scene = generate_home(
            &HomeParams {
                rooms,
                ..HomeParams::default()
            },
            100 + seed,
        )
        .unwrap();
        let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let mut done = 0;
        while done < 100 {
            let start = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let goal = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let field = nav.geodesic_field(&[goal]).unwrap();
            let l = field.distance(&start).unwrap();
            if l <= 2.0 {
                continue;
            }
            done += 1;
            let mut follower = GreedyGeodesicFollower::default();
            let yaw = (rng.next_u32() as f32 / u32::MAX as f32) * std::f32::consts::TAU;
            let walk = common::follow(&nav, &field, &mut follower, start, yaw, 500);
            let travelled = walk.travelled;
            let success = walk.stopped && field.distance(&walk.end).unwrap() < follower.goal_radius;
            episodes += 1;
            if success {
                successes += 1;
                spl_sum += (l / l.max(travelled)) as f64;
            }
        }
    }
    let spl = spl_sum / episodes as f64;
    println!("follower: {successes}/{episodes} reached, mean SPL {spl:.4}");
    assert_eq!(episodes, 2000);
    assert!(spl >= 0.97, "mean SPL {spl}");
}

/// The guarantee Habitat's follower lacks: with view points as goals (a
/// 0.09 m grid of navigable points within 1 m of a target, as ObjectNav's
/// datasets have), the ObjectNav follower reaches them, and every STOP it
/// says is an ObjectNav success (geodesic < 0.1 m).
#[test]
fn the_objectnav_follower_only_stops_on_success() {
    let (mut episodes, mut stops) = (0, 0);
    for seed in 0..4u64 {
        let scene = generate_home(
            &HomeParams {
                rooms: 6,
                ..HomeParams::default()
            },
            200 + seed,
        )
        .unwrap();
        let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        while episodes < 25 * (seed as usize + 1) {
            let target = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let mut goals = Vec::new();
            for i in -11..=11 {
                for k in -11..=11 {
                    let p = Point3::new(
                        target.x + i as f32 * 0.09,
                        target.y,
                        target.z + k as f32 * 0.09,
                    );
                    if (p - target).norm() <= 1.0
                        && nav.is_navigable(&p, 0.05).unwrap()
                        && nav.island_of(&p).unwrap() == Some(0)
                    {
                        goals.push(p);
                    }
                }
            }
            let field = nav.geodesic_field(&goals).unwrap();
            let start = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            if field.distance(&start).unwrap() < 2.0 {
                continue;
            }
            episodes += 1;
            let mut f = GreedyGeodesicFollower::objectnav();
            let yaw = rng.next_u32() as f32 / u32::MAX as f32 * std::f32::consts::TAU;
            let walk = common::follow(&nav, &field, &mut f, start, yaw, 500);
            if walk.stopped {
                assert!(
                    field.distance(&walk.end).unwrap() < 0.1,
                    "STOP without success"
                );
                stops += 1;
            }
        }
    }
    assert_eq!(stops, episodes, "every episode ends in a successful STOP");
}
