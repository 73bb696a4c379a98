//! Navmesh benchmarks, on the same triangles and cell sizes as the Recast /
//! Detour peer (`shared/reference/peers.md` §1) and on procedural homes.
//!
//! `cargo bench -p homeseek-nav`; figures are in BENCHMARKS.md.

use criterion::{Criterion, criterion_group, criterion_main};
use homeseek_geometry::Point3;
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::{NavMesh, NavMeshSettings};
use rand_core::SeedableRng;
use std::hint::black_box;

fn pairs(file: &str) -> Vec<(Point3, Point3)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    std::fs::read_to_string(dir.join(file))
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f32> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            (Point3::new(v[0], 0.0, v[2]), Point3::new(v[3], 0.0, v[5]))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let peer = load_scene(&dir.join("scene.obj"), None, &LoadLimits::default()).unwrap();
    let mut g = c.benchmark_group("peer_scene");
    for cs in [0.05f32, 0.1, 0.2] {
        let s = NavMeshSettings {
            cell_size: cs,
            ..NavMeshSettings::default()
        };
        g.bench_function(format!("build_cs{cs}"), |b| {
            b.iter(|| black_box(NavMesh::build(&peer.mesh, &s).unwrap()))
        });
    }
    for (cs, file) in [(0.05f32, "pairs_cs0.05.txt"), (0.2, "pairs_cs0.2.txt")] {
        let nav = NavMesh::build(
            &peer.mesh,
            &NavMeshSettings {
                cell_size: cs,
                ..NavMeshSettings::default()
            },
        )
        .unwrap();
        let q = pairs(file);
        let mut i = 0;
        g.bench_function(format!("find_path_cs{cs}"), |b| {
            b.iter(|| {
                i = (i + 1) % q.len();
                black_box(nav.find_path(&q[i].0, &q[i].1).unwrap())
            })
        });
        // The peer reports the median over single queries (5 passes over
        // the pairs): the same statistic, timed one query at a time.
        let mut each = Vec::with_capacity(5 * q.len());
        for _ in 0..5 {
            for (a, b) in &q {
                let t = std::time::Instant::now();
                black_box(nav.find_path(a, b).unwrap());
                each.push(t.elapsed().as_secs_f64());
            }
        }
        each.sort_by(f64::total_cmp);
        println!(
            "peer_scene/find_path_cs{cs}: median {:.2} us, p90 {:.2} us per query (5 x {} pairs)",
            each[each.len() / 2] * 1e6,
            each[each.len() * 9 / 10] * 1e6,
            q.len()
        );
    }
    g.finish();

    let home = generate_home(
        &HomeParams {
            rooms: 12,
            ..HomeParams::default()
        },
        7,
    )
    .unwrap();
    let mut g = c.benchmark_group("home_12_rooms");
    for cs in [0.05f32, 0.1] {
        let s = NavMeshSettings {
            cell_size: cs,
            ..NavMeshSettings::objectnav()
        };
        g.bench_function(format!("build_cs{cs}"), |b| {
            b.iter(|| black_box(NavMesh::build(&home.mesh, &s).unwrap()))
        });
    }
    let nav = NavMesh::build(&home.mesh, &NavMeshSettings::objectnav()).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let starts: Vec<Point3> = (0..256)
        .map(|_| nav.random_navigable_point(&mut rng, Some(0)).unwrap().point)
        .collect();
    let goals: Vec<Point3> = (0..200)
        .map(|_| nav.random_navigable_point(&mut rng, Some(0)).unwrap().point)
        .collect();
    let mut i = 0;
    g.bench_function("find_path", |b| {
        b.iter(|| {
            i = (i + 1) % starts.len();
            black_box(nav.find_path(&starts[i], &goals[i % goals.len()]).unwrap())
        })
    });
    g.bench_function("find_path_to_any_200_goals", |b| {
        b.iter(|| {
            i = (i + 1) % starts.len();
            black_box(nav.find_path_to_any(&starts[i], &goals).unwrap())
        })
    });
    // ObjectNav's hot path: distance to the nearest of 500 view points.
    let field = nav
        .geodesic_field(&goals.iter().cycle().take(500).copied().collect::<Vec<_>>())
        .unwrap();
    g.bench_function("field_distance_500_goals", |b| {
        b.iter(|| {
            i = (i + 1) % starts.len();
            black_box(field.distance(&starts[i]).unwrap())
        })
    });
    g.bench_function("field_build_500_goals", |b| {
        b.iter(|| {
            black_box(
                nav.geodesic_field(&goals.iter().cycle().take(500).copied().collect::<Vec<_>>())
                    .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
