//! Frames per second of the render backends.
//!
//! - `home_12_rooms/*`: RGB + depth + semantic of a 12-room procedural home
//!   (seed 7) from 8 agent cameras at random navigable points (0.88 m, HFOV
//!   79°), at 128², 256² and 640×480; one batch of 8 frames per iteration,
//!   on 1 and 2 threads (rayon pools), and with the `gpu` feature the wgpu
//!   backend (whatever adapter wgpu picks: lavapipe here) in batches of 8
//!   and 64.
//! - `textured_home/*`: the same home and cameras, RGB + depth + semantic
//!   on one thread, with every triangle textured (a 256² image mapped by
//!   world position, repeating) against the vertex-coloured home in the
//!   same run: what texture sampling costs.
//! - `dense_home/*`: a scan-sized stand-in: the textured home with every
//!   triangle split into 256 (midpoint subdivision, four times: the same
//!   surfaces in 1.77 M triangles, as many as an MP3D house), RGB + depth +
//!   semantic at 128² on one thread, against the textured home itself in
//!   the same run.
//! - `furnished_home/*`: the 12-room home furnished with Debian's Sweet
//!   Home 3D models (`apt-get install sweethome3d-furniture`; skipped
//!   without), and the scan-like home furnished from their mostly textured
//!   models alone (at least 500k textured triangles), RGB + depth +
//!   semantic at 128² on one thread from 8 cameras at each home's own
//!   navigable points, against the plain home in the same run.
//! - `peer_room/*`: the render issue's Open3D comparison. Depth only at
//!   256², HFOV 79°, from (4, 1.25, 4) in 8 level views 45° apart, on the
//!   102,162-triangle furnished room that
//!   `shared/reference/peers/render/build_room.py` builds (set
//!   `HOMESEEK_PEER_ROOM=/path/to/room_100k.obj`; skipped otherwise). The
//!   peer's `depth_bench.py` run on the same file gives Open3D's figure; if
//!   `HOMESEEK_PEER_DEPTH` names its `room_100k.obj.depth_view0.npy`, the
//!   bench prints how our view 0 agrees with Open3D's. `HOMESEEK_PEER_EYE=x,y,z`
//!   moves the eye, as the peer script's second argument does. A `.glb`
//!   keeps its textures, and `cpu_rgbd_128` renders RGB + depth at 128²
//!   on one thread from the same eye (the peer script at 128² gives the
//!   figure to compare).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use homeseek_geometry::formats::LoadLimits;
use homeseek_geometry::formats::obj::import_obj;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{Point3, TriMesh};
use homeseek_nav::{NavMesh, NavMeshSettings};
use homeseek_render::{Camera, Outputs, Rasterizer};
use rand_core::SeedableRng;

fn home() -> (TriMesh, Vec<Point3>) {
    let scene = generate_home(
        &HomeParams {
            rooms: 12,
            ..HomeParams::default()
        },
        7,
    )
    .unwrap();
    let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
    let spots = (0..8)
        .map(|_| nav.random_navigable_point(&mut rng, Some(0)).unwrap().point)
        .collect();
    (scene.mesh, spots)
}

fn home_cameras(spots: &[Point3], w: u32, h: u32) -> Vec<Camera> {
    spots
        .iter()
        .enumerate()
        .map(|(k, p)| Camera::from_agent(w, h, 79.0, *p, k as f32 * 0.785, 0.0, 0.88).unwrap())
        .collect()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

const RESOLUTIONS: [(u32, u32); 3] = [(128, 128), (256, 256), (640, 480)];

fn bench_home(c: &mut Criterion) {
    let (mesh, spots) = home();
    let raster = Rasterizer::new(&mesh);
    let mut g = c.benchmark_group("home_12_rooms");
    g.sample_size(20);
    g.throughput(Throughput::Elements(8));
    for (w, h) in RESOLUTIONS {
        let cams = home_cameras(&spots, w, h);
        for threads in [1, 2] {
            let p = pool(threads);
            g.bench_function(
                BenchmarkId::new(format!("cpu_{w}x{h}"), format!("threads_{threads}")),
                |b| p.install(|| b.iter(|| black_box(raster.render_batch(&cams, Outputs::ALL)))),
            );
        }
    }
    #[cfg(feature = "gpu")]
    {
        use homeseek_render::gpu::GpuRasterizer;
        match GpuRasterizer::new(&mesh) {
            Ok(gpu) => {
                eprintln!("gpu adapter: {}", gpu.adapter_name());
                for (w, h) in RESOLUTIONS {
                    for batch in [8usize, 64] {
                        let cams: Vec<Camera> = home_cameras(&spots, w, h)
                            .into_iter()
                            .cycle()
                            .take(batch)
                            .collect();
                        g.throughput(Throughput::Elements(batch as u64));
                        g.bench_function(
                            BenchmarkId::new(format!("gpu_{w}x{h}"), format!("batch_{batch}")),
                            |b| {
                                b.iter(|| black_box(gpu.render_batch(&cams, Outputs::ALL).unwrap()))
                            },
                        );
                    }
                }
            }
            Err(e) => eprintln!("gpu benches skipped: {e}"),
        }
    }
    g.finish();
}

/// The home with every triangle textured: a 256² image of tiles with a
/// one-texel grain, mapped by world position (floors by x and z, walls by
/// x + z and height), so near surfaces magnify it and far ones minify it.
fn textured(mesh: &TriMesh) -> TriMesh {
    use homeseek_geometry::texture::{Material, Texture};
    let mut m = mesh.clone();
    let texels = (0..256u32)
        .flat_map(|y| (0..256u32).map(move |x| (x, y)))
        .map(|(x, y)| {
            let tile = ((x / 32) * 7 + (y / 32) * 13) % 5;
            let grain = ((x ^ y) & 1) as u8 * 20;
            [
                120 + 25 * tile as u8 + grain,
                100 + grain,
                90 + 10 * tile as u8,
                255,
            ]
        })
        .collect();
    let id = m.push_material(Material::new(std::sync::Arc::new(
        Texture::from_rgba8(256, 256, texels).unwrap(),
    )));
    let up: Vec<bool> = (0..m.num_triangles())
        .map(|t| m.face_normal(t).is_some_and(|n| n.y.abs() > 0.7))
        .collect();
    let uvs = m.uvs.as_mut().unwrap();
    for (t, tri) in m.triangles.iter().enumerate() {
        for &v in tri {
            let p = m.positions[v as usize];
            uvs[v as usize] = if up[t] {
                [p.x * 0.5, p.z * 0.5]
            } else {
                [(p.x + p.z) * 0.5, -p.y * 0.5]
            };
        }
    }
    m.triangle_materials = vec![id; m.num_triangles()];
    m
}

fn bench_textured_home(c: &mut Criterion) {
    let (mesh, spots) = home();
    let tex = textured(&mesh);
    let (plain, textured) = (Rasterizer::new(&mesh), Rasterizer::new(&tex));
    let mut g = c.benchmark_group("textured_home");
    g.sample_size(20);
    g.throughput(Throughput::Elements(8));
    let p = pool(1);
    for (w, h) in [(128, 128), (256, 256)] {
        let cams = home_cameras(&spots, w, h);
        for (name, raster) in [("plain", &plain), ("textured", &textured)] {
            g.bench_function(BenchmarkId::new(format!("cpu_{w}x{h}"), name), |b| {
                p.install(|| b.iter(|| black_box(raster.render_batch(&cams, Outputs::ALL))))
            });
        }
    }
    g.finish();
}

fn bench_dense_home(c: &mut Criterion) {
    let (mesh, spots) = home();
    let small = textured(&mesh);
    let dense = small.subdivided().subdivided().subdivided().subdivided();
    eprintln!(
        "dense home: {} triangles (from {})",
        dense.num_triangles(),
        small.num_triangles()
    );
    let (a, b) = (Rasterizer::new(&small), Rasterizer::new(&dense));
    let mut g = c.benchmark_group("dense_home");
    g.sample_size(10);
    g.throughput(Throughput::Elements(8));
    let p = pool(1);
    let cams = home_cameras(&spots, 128, 128);
    for (name, raster) in [("home", &a), ("home_subdivided_256x", &b)] {
        g.bench_function(BenchmarkId::new("cpu_128x128", name), |bch| {
            p.install(|| bch.iter(|| black_box(raster.render_batch(&cams, Outputs::ALL))))
        });
    }
    g.finish();
}

/// A home furnished with Debian's Sweet Home 3D models, and 8 cameras at
/// its navigable points; `None` without the catalogues. `Plain`: the
/// 12-room home of seed 7 from every model; `Textured`: the scan-like one,
/// the 12-room home of seed 10 at full clutter from the mostly textured
/// models alone (526,380 of its 605,466 triangles textured).
fn furnished_home(kind: Furnished) -> Option<(TriMesh, Vec<Point3>)> {
    use homeseek_geometry::formats::sweethome3d::{DEFAULT_DIR, SweetHome3d};
    use homeseek_geometry::procgen::generate_furnished_home;
    use homeseek_geometry::procgen::library::{MOSTLY_TEXTURED, TexturedModels};
    let library = SweetHome3d::open_dir(DEFAULT_DIR.as_ref()).ok()?;
    let mut params = HomeParams {
        rooms: 12,
        ..HomeParams::default()
    };
    let scene = match kind {
        Furnished::Plain => generate_furnished_home(&params, 7, &library),
        Furnished::Textured => {
            params.clutter = 1.0;
            let textured = TexturedModels::new(library, MOSTLY_TEXTURED).unwrap();
            generate_furnished_home(&params, 10, &textured)
        }
    }
    .unwrap();
    let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
    let spots = (0..8)
        .map(|_| nav.random_navigable_point(&mut rng, Some(0)).unwrap().point)
        .collect();
    Some((scene.mesh, spots))
}

#[derive(Clone, Copy)]
enum Furnished {
    Plain,
    Textured,
}

/// Options with levels of detail at `px` pixels.
fn lod(px: f32) -> homeseek_render::RasterOptions {
    homeseek_render::RasterOptions {
        level_of_detail: Some(homeseek_render::LevelOfDetail { max_error_px: px }),
        ..Default::default()
    }
}

fn textured_triangles(mesh: &TriMesh) -> usize {
    (0..mesh.num_triangles())
        .filter(|&t| mesh.material_of(t).is_some())
        .count()
}

fn bench_furnished_home(c: &mut Criterion) {
    let (Some((furnished, fspots)), Some((textured, tspots))) = (
        furnished_home(Furnished::Plain),
        furnished_home(Furnished::Textured),
    ) else {
        eprintln!("furnished_home SKIPPED: apt-get install sweethome3d-furniture");
        return;
    };
    let (mesh, spots) = home();
    for (name, m) in [("furnished", &furnished), ("textured furnished", &textured)] {
        eprintln!(
            "{name} home: {} triangles, {} textured (the home: {})",
            m.num_triangles(),
            textured_triangles(m),
            mesh.num_triangles()
        );
    }
    let t0 = std::time::Instant::now();
    let simplified = Rasterizer::with_options(&textured, lod(1.0));
    eprintln!(
        "levels of detail of the textured home built in {:?}",
        t0.elapsed()
    );
    let rasters = [
        Rasterizer::new(&mesh),
        Rasterizer::new(&furnished),
        Rasterizer::new(&textured),
        simplified,
    ];
    let mut g = c.benchmark_group("furnished_home");
    g.sample_size(10);
    g.throughput(Throughput::Elements(8));
    let p = pool(1);
    let cams = [
        home_cameras(&spots, 128, 128),
        home_cameras(&fspots, 128, 128),
        home_cameras(&tspots, 128, 128),
        home_cameras(&tspots, 128, 128),
    ];
    let names = [
        "home",
        "home_furnished_sweethome3d",
        "home_furnished_sweethome3d_textured",
        "home_furnished_sweethome3d_textured_lod_1px",
    ];
    for k in 0..4 {
        g.bench_function(BenchmarkId::new("cpu_128x128", names[k]), |bch| {
            p.install(|| bch.iter(|| black_box(rasters[k].render_batch(&cams[k], Outputs::ALL))))
        });
    }
    g.finish();
}

fn peer_cameras(side: u32) -> Vec<Camera> {
    // The peer's eye: (4, 1.25, 4) unless HOMESEEK_PEER_EYE gives `x,y,z`
    // (the peer script's second argument).
    let eye: Vec<f32> = std::env::var("HOMESEEK_PEER_EYE")
        .ok()
        .map(|e| e.split(',').filter_map(|v| v.trim().parse().ok()).collect())
        .filter(|v: &Vec<f32>| v.len() == 3)
        .unwrap_or_else(|| vec![4.0, 1.25, 4.0]);
    // The peer's view k looks along (sin φ, 0, cos φ), φ = k·45°; our yaw
    // 0 looks along -Z, so yaw = π + φ gives the same view.
    (0..8)
        .map(|k| {
            let yaw = std::f32::consts::PI + k as f32 * std::f32::consts::FRAC_PI_4;
            let floor = Point3::new(eye[0], 0.0, eye[2]);
            Camera::from_agent(side, side, 79.0, floor, yaw, 0.0, eye[1]).unwrap()
        })
        .collect()
}

fn read_npy_f32(bytes: &[u8]) -> Vec<f32> {
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    bytes[10 + header_len..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

fn bench_peer_room(c: &mut Criterion) {
    let Ok(path) = std::env::var("HOMESEEK_PEER_ROOM") else {
        eprintln!("peer_room skipped: set HOMESEEK_PEER_ROOM to room_100k.obj");
        return;
    };
    // A .glb keeps its textures (for the RGB-D figure); the peer reads the
    // same triangles from an OBJ written from it.
    let bytes = std::fs::read(&path).unwrap();
    let mesh = if path.ends_with(".glb") {
        homeseek_geometry::formats::glb::import_glb(&bytes, &LoadLimits::default())
    } else {
        import_obj(&bytes, &|_| None, &LoadLimits::default())
    }
    .unwrap()
    .mesh;
    eprintln!(
        "peer room: {} triangles ({} textured), {} vertices",
        mesh.num_triangles(),
        textured_triangles(&mesh),
        mesh.num_vertices()
    );
    let raster = Rasterizer::new(&mesh);
    let cams = peer_cameras(256);
    if let Ok(npy) = std::env::var("HOMESEEK_PEER_DEPTH") {
        let theirs = read_npy_f32(&std::fs::read(npy).unwrap());
        let ours = raster.render_with(&cams[0], Outputs::DEPTH).depth;
        let close = ours
            .iter()
            .zip(&theirs)
            .filter(|(a, b)| (**a - **b).abs() <= 1e-3)
            .count();
        let max = ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        eprintln!(
            "view 0 against Open3D: {close}/{} pixels within 1 mm, max difference {max:.4} m",
            ours.len()
        );
    }
    let mut g = c.benchmark_group("peer_room");
    g.sample_size(30);
    g.throughput(Throughput::Elements(8));
    for threads in [1, 2] {
        let p = pool(threads);
        g.bench_function(
            BenchmarkId::new("cpu_depth_256", format!("threads_{threads}")),
            |b| p.install(|| b.iter(|| black_box(raster.render_batch(&cams, Outputs::DEPTH)))),
        );
    }
    // The real-scene issue's bar: RGB + depth (textured where the mesh
    // is) at 128² on one core, against the peer's depth at 128².
    let small = peer_cameras(128);
    let p = pool(1);
    g.bench_function(BenchmarkId::new("cpu_rgbd_128", "threads_1"), |b| {
        p.install(|| b.iter(|| black_box(raster.render_batch(&small, Outputs::RGBD))))
    });
    // The same with levels of detail at 1 and 2 pixels.
    for px in [1.0f32, 2.0] {
        let simplified = Rasterizer::with_options(&mesh, lod(px));
        let exact = raster.render_with(&small[0], Outputs::DEPTH).depth;
        let ours = simplified.render_with(&small[0], Outputs::DEPTH).depth;
        let close = exact
            .iter()
            .zip(&ours)
            .filter(|(a, b)| (**a - **b).abs() <= 0.01)
            .count();
        eprintln!(
            "levels of detail at {px} px: view 0 within 1 cm of the exact depth at {close}/{} pixels",
            exact.len()
        );
        g.bench_function(
            BenchmarkId::new(format!("cpu_rgbd_128_lod_{px}px"), "threads_1"),
            |b| p.install(|| b.iter(|| black_box(simplified.render_batch(&small, Outputs::RGBD)))),
        );
    }
    // One frame at a time on 2 threads: the tiled path.
    let p = pool(2);
    g.throughput(Throughput::Elements(1));
    g.bench_function(
        BenchmarkId::new("cpu_depth_256_one_frame", "threads_2"),
        |b| p.install(|| b.iter(|| black_box(raster.render_with(&cams[1], Outputs::DEPTH)))),
    );
    g.finish();
}

criterion_group!(
    benches,
    bench_home,
    bench_textured_home,
    bench_dense_home,
    bench_furnished_home,
    bench_peer_room
);
criterion_main!(benches);
