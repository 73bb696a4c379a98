//! The rasterizer against the geometry crate's ray caster, camera
//! intrinsics, and bad input.

use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{Point3, Pose, RayCaster};
use homeseek_nav::{NavMesh, NavMeshSettings};
use homeseek_render::{Camera, Rasterizer, RenderError, normalize_depth};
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
                        hit.map_or((0.0, 0), |h| (h.distance * planar, h.instance_id));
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
