//! Geometry benchmarks: procedural generation, BVH ray casts (against a
//! brute-force baseline in the same run) and GLB export/import.
//!
//! `cargo bench -p homeseek-geometry`; figures are in BENCHMARKS.md.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use homeseek_geometry::formats::{LoadLimits, glb};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{Point3, RayCaster, Scene, Vector3};
use std::hint::black_box;

fn rays(scene: &Scene, n: usize) -> Vec<(Point3, Vector3)> {
    // Deterministic rays from room centres at eye height, all directions.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|i| {
            let r = &scene.rooms[i % scene.rooms.len()];
            let o = Point3::new(r.aabb.center().x, 0.88, r.aabb.center().z);
            let (a, b) = (next() * std::f32::consts::TAU, next() * 2.0 - 1.0);
            let s = (1.0 - b * b).sqrt();
            (o, Vector3::new(s * a.cos(), b, s * a.sin()))
        })
        .collect()
}

fn brute_force(scene: &Scene, o: &Point3, d: &Vector3) -> Option<f32> {
    let m = &scene.mesh;
    let mut best: Option<f32> = None;
    for t in 0..m.num_triangles() {
        let [a, b, c] = m.triangle(t);
        let (e1, e2) = (b - a, c - a);
        let p = d.cross(&e2);
        let det = e1.dot(&p);
        if det.abs() < 1e-12 {
            continue;
        }
        let s = o - a;
        let u = s.dot(&p) / det;
        let q = s.cross(&e1);
        let v = d.dot(&q) / det;
        let dist = e2.dot(&q) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && dist >= 0.0 && best.is_none_or(|b| dist < b) {
            best = Some(dist);
        }
    }
    best
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("procgen");
    for (rooms, storeys) in [(6, 1), (12, 1), (6, 2)] {
        let params = HomeParams {
            rooms,
            storeys,
            ..HomeParams::default()
        };
        let name = match storeys {
            1 => format!("generate_home_{rooms}_rooms"),
            n => format!("generate_home_{n}_storeys_of_{rooms}_rooms"),
        };
        let mut seed = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                black_box(generate_home(&params, seed).unwrap())
            })
        });
    }
    g.finish();

    let scene = generate_home(
        &HomeParams {
            rooms: 12,
            ..HomeParams::default()
        },
        7,
    )
    .unwrap();
    let caster = RayCaster::new(&scene.mesh);
    let many = rays(&scene, 10_000);
    let mut g = c.benchmark_group("raycast_12_rooms");
    g.throughput(Throughput::Elements(many.len() as u64));
    g.bench_function("bvh", |b| {
        b.iter(|| {
            many.iter()
                .filter(|(o, d)| caster.cast(o, d, 50.0).unwrap().is_some())
                .count()
        })
    });
    let few = &many[..200];
    g.throughput(Throughput::Elements(few.len() as u64));
    g.bench_function("brute_force_baseline", |b| {
        b.iter(|| {
            few.iter()
                .filter(|(o, d)| brute_force(&scene, o, d).is_some())
                .count()
        })
    });
    g.finish();
    let mut g = c.benchmark_group("bvh_12_rooms");
    g.bench_function("build", |b| {
        b.iter(|| black_box(RayCaster::new(&scene.mesh)))
    });
    g.finish();

    let bytes = glb::export_glb(&scene);
    let mut g = c.benchmark_group("formats_12_rooms");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("export_glb", |b| {
        b.iter(|| black_box(glb::export_glb(&scene)))
    });
    g.bench_function("import_glb", |b| {
        b.iter(|| black_box(glb::import_glb(&bytes, &LoadLimits::default()).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
