//! The rasterizer against the geometry crate's ray caster, camera
//! intrinsics, and bad input.

use homeseek_geometry::InstanceId;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{Point3, Pose, RayCaster};
use homeseek_nav::{NavMesh, NavMeshSettings};
use homeseek_render::{Camera, Outputs, RasterOptions, Rasterizer, RenderError, normalize_depth};
use rand_core::{Rng, SeedableRng};

#[test]
fn depth_and_semantics_match_ray_casts() {
    let (mut pixels, mut depth_ok, mut sem_ok, mut hits) = (0usize, 0usize, 0usize, 0usize);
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
        let caster = RayCaster::new(&scene.mesh);
        let raster = Rasterizer::new(&scene.mesh);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        for _ in 0..5 {
            let at = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let yaw = rng.next_u32() as f32 / u32::MAX as f32 * std::f32::consts::TAU;
            let tilt = (rng.next_u32() as f32 / u32::MAX as f32 - 0.5) * 1.2;
            let cam = Camera::from_agent(96, 72, 79.0, at, yaw, tilt, 0.88).unwrap();
            let frame = raster.render(&cam);
            for y in 0..cam.height {
                for x in 0..cam.width {
                    let i = (y * cam.width + x) as usize;
                    let (o, d, planar) = cam.pixel_ray(x, y);
                    let hit = caster.cast(&o, &d, 1000.0).unwrap();
                    let (want_depth, want_id) =
                        hit.map_or((0.0, 0), |h| (h.distance * planar, h.instance_id.get()));
                    pixels += 1;
                    hits += (want_depth > 0.0) as usize;
                    depth_ok += ((frame.depth[i] - want_depth).abs() <= 1e-3) as usize;
                    sem_ok += (frame.semantic[i] == want_id) as usize;
                }
            }
        }
    }
    let (d, s) = (
        depth_ok as f64 / pixels as f64,
        sem_ok as f64 / pixels as f64,
    );
    println!(
        "{pixels} pixels ({hits} with geometry): depth within 1 mm {d:.5}, semantic equal {s:.5}"
    );
    assert!(hits > pixels / 2, "cameras mostly see geometry");
    assert!(d >= 0.995, "depth agreement {d}");
    assert!(s >= 0.99, "semantic agreement {s}");
}

#[test]
fn habitat_intrinsics_and_conventions() {
    let cam = Camera::new(640, 480, 79.0, Pose::identity()).unwrap();
    assert!((cam.fx - 388.19).abs() < 0.01);
    assert!((cam.vfov_deg() - 63.45).abs() < 0.01);
    // Yaw 0 looks along -Z; positive yaw turns left; positive tilt looks up.
    let c = Camera::from_agent(3, 3, 90.0, Point3::origin(), 0.0, 0.0, 0.88).unwrap();
    let (o, d, _) = c.pixel_ray(1, 1);
    assert!((o.y - 0.88).abs() < 1e-6 && (d.z + 1.0).abs() < 1e-6);
    let left = Camera::from_agent(
        3,
        3,
        90.0,
        Point3::origin(),
        std::f32::consts::FRAC_PI_2,
        0.0,
        0.88,
    )
    .unwrap();
    assert!((left.pixel_ray(1, 1).1.x + 1.0).abs() < 1e-6);
    let up = Camera::from_agent(3, 3, 90.0, Point3::origin(), 0.0, 0.5, 0.88).unwrap();
    assert!(up.pixel_ray(1, 1).1.y > 0.4);
    // Depth normalisation as Habitat: clip, scale, and no-geometry stays 0.
    assert_eq!(
        normalize_depth(&[0.0, 0.2, 2.75, 9.0], 0.5, 5.0),
        vec![0.0, 0.0, 0.5, 1.0]
    );
}

#[test]
fn bad_cameras_are_errors() {
    let p = Pose::identity();
    assert!(matches!(
        Camera::new(0, 10, 79.0, p),
        Err(RenderError::Resolution { .. })
    ));
    assert!(matches!(
        Camera::new(100_000, 10, 79.0, p),
        Err(RenderError::Resolution { .. })
    ));
    assert!(matches!(
        Camera::new(10, 10, 0.0, p),
        Err(RenderError::FieldOfView(_))
    ));
    assert!(matches!(
        Camera::new(10, 10, 180.0, p),
        Err(RenderError::FieldOfView(_))
    ));
    assert!(matches!(
        Camera::new(10, 10, f32::NAN, p),
        Err(RenderError::FieldOfView(_))
    ));
    assert!(matches!(
        Camera::from_agent(
            10,
            10,
            79.0,
            Point3::new(f32::NAN, 0.0, 0.0),
            0.0,
            0.0,
            0.88
        ),
        Err(RenderError::NotFinite(_))
    ));
    assert!(matches!(
        Camera::from_agent(10, 10, 79.0, Point3::origin(), f32::INFINITY, 0.0, 0.88),
        Err(RenderError::NotFinite(_))
    ));
    let cam = Camera::new(10, 10, 79.0, p).unwrap();
    assert!(matches!(
        cam.with_clip(1.0, 0.5),
        Err(RenderError::ClipPlanes { .. })
    ));
}

/// Cameras at random navigable points of a home, looking anywhere.
fn home_cameras(seed: u64, n: usize, w: u32, h: u32) -> (homeseek_geometry::Scene, Vec<Camera>) {
    let scene = generate_home(&HomeParams::default(), seed).unwrap();
    let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let cams = (0..n)
        .map(|_| {
            let at = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let yaw = rng.next_u32() as f32 / u32::MAX as f32 * std::f32::consts::TAU;
            let tilt = (rng.next_u32() as f32 / u32::MAX as f32 - 0.5) * 1.5;
            Camera::from_agent(w, h, 79.0, at, yaw, tilt, 0.88).unwrap()
        })
        .collect();
    (scene, cams)
}

#[test]
fn threads_tiles_and_batches_give_identical_frames() {
    // An odd size, so that edge tiles are partial.
    let (scene, cams) = home_cameras(11, 6, 203, 131);
    let serial = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let pair = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for tile_size in [16, 64] {
        let raster = Rasterizer::with_options(
            &scene.mesh,
            RasterOptions {
                tile_size,
                ..RasterOptions::default()
            },
        );
        let one: Vec<_> = serial.install(|| cams.iter().map(|c| raster.render(c)).collect());
        let tiled: Vec<_> = pair.install(|| cams.iter().map(|c| raster.render(c)).collect());
        let batch = pair.install(|| raster.render_batch(&cams, Outputs::ALL));
        let batch_serial = serial.install(|| raster.render_batch(&cams, Outputs::ALL));
        for k in 0..cams.len() {
            assert!(
                one[k] == tiled[k],
                "tile {tile_size}, camera {k}: tiled differs"
            );
            assert!(one[k] == batch[k], "camera {k}: threaded batch differs");
            assert!(one[k] == batch_serial[k], "camera {k}: batch differs");
        }
    }
}

#[test]
fn outputs_select_images() {
    let (scene, cams) = home_cameras(4, 2, 64, 48);
    let raster = Rasterizer::new(&scene.mesh);
    let all = raster.render(&cams[0]);
    let depth = raster.render_with(&cams[0], Outputs::DEPTH);
    assert!(depth.rgb.is_empty() && depth.semantic.is_empty());
    assert_eq!(depth.depth, all.depth);
    let rgbd = raster.render_with(&cams[0], Outputs::RGBD);
    assert_eq!(
        (rgbd.rgb.clone(), rgbd.depth.clone()),
        (all.rgb.clone(), all.depth.clone())
    );
    assert!(rgbd.semantic.is_empty());
    assert_eq!(all.rgb.len(), 64 * 48);
    // The room reads as a room: several distinct colours, none pure black
    // where there is geometry.
    let hit: Vec<_> = (0..all.depth.len())
        .filter(|&i| all.depth[i] > 0.0)
        .collect();
    assert!(hit.iter().all(|&i| all.rgb[i] != [0, 0, 0]));
    let mut colours: Vec<[u8; 3]> = hit.iter().map(|&i| all.rgb[i]).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 10, "{} colours", colours.len());
}

/// A closed box, wound counter-clockwise seen from outside.
fn closed_box(half: f32) -> homeseek_geometry::TriMesh {
    let mut m = homeseek_geometry::TriMesh::new();
    m.push_cuboid([-half; 3], [half; 3], [200, 100, 50, 255], InstanceId(1));
    m
}

#[test]
fn back_face_culling_is_exact_on_closed_meshes() {
    let mesh = closed_box(0.5);
    // Every face's normal points out.
    for t in 0..mesh.num_triangles() {
        let [a, ..] = mesh.triangle(t);
        assert!(mesh.face_normal(t).unwrap().dot(&a.coords) > 0.0);
    }
    let both = Rasterizer::new(&mesh);
    let culled = Rasterizer::with_options(
        &mesh,
        RasterOptions {
            cull_back_faces: true,
            ..RasterOptions::default()
        },
    );
    let outside =
        Camera::from_agent(64, 64, 79.0, Point3::new(0.3, -0.8, 2.5), 0.2, 0.1, 0.88).unwrap();
    let a = both.render(&outside);
    assert!(a.depth.iter().filter(|&&d| d > 0.0).count() > 300);
    assert_eq!(a, culled.render(&outside));
    // From inside only back faces are in view: culling leaves nothing.
    let inside =
        Camera::from_agent(32, 32, 79.0, Point3::new(0.0, -0.88, 0.0), 0.0, 0.0, 0.88).unwrap();
    assert!(both.render(&inside).depth.iter().all(|&d| d > 0.0));
    assert!(culled.render(&inside).depth.iter().all(|&d| d == 0.0));
}

#[test]
fn clipping_and_culling_edge_cases() {
    let mesh = closed_box(0.5);
    let raster = Rasterizer::new(&mesh);
    // Looking away from the box: every cluster culled, nothing drawn.
    let away = Camera::from_agent(
        32,
        32,
        79.0,
        Point3::new(0.0, -0.88, 3.0),
        std::f32::consts::PI,
        0.0,
        0.88,
    )
    .unwrap();
    assert!(raster.render(&away).depth.iter().all(|&d| d == 0.0));
    // Beyond the far plane: nothing; the near plane cuts a face the camera
    // touches, and what is left is still exact planar depth.
    let far = Camera::from_agent(32, 32, 79.0, Point3::new(0.0, -0.88, 3.0), 0.0, 0.0, 0.88)
        .unwrap()
        .with_clip(0.01, 2.0)
        .unwrap();
    assert!(raster.render(&far).depth.iter().all(|&d| d == 0.0));
    let touching = Camera::from_agent(
        32,
        32,
        120.0,
        Point3::new(0.0, -0.88, 0.505),
        0.0,
        0.0,
        0.88,
    )
    .unwrap()
    .with_clip(0.01, 100.0)
    .unwrap();
    // The +z face at 5 mm lies before the near plane (1 cm) and the side
    // faces cross it: the far (-z) face shows at 1.005 m in the centre.
    let f = raster.render(&touching);
    let centre = f.depth[16 * 32 + 16];
    assert!((centre - 1.005).abs() < 1e-4, "{centre}");
    // An empty mesh renders an empty frame.
    let empty = homeseek_geometry::TriMesh::new();
    assert!(
        Rasterizer::new(&empty)
            .render(&touching)
            .depth
            .iter()
            .all(|&d| d == 0.0)
    );
}
