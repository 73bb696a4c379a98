//! The wgpu backend against the CPU rasterizer (the crate's tests build
//! with `gpu` on). Without an adapter these tests print that they skip;
//! CI runs them on Mesa's lavapipe with `HOMESEEK_REQUIRE_GPU=1`, so that a
//! missing adapter fails there.

use homeseek_geometry::TriMesh;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::{NavMesh, NavMeshSettings};
use homeseek_render::gpu::GpuRasterizer;
use homeseek_render::{Camera, Outputs, Rasterizer, RenderError};
use rand_core::{Rng, SeedableRng};

fn gpu_for(mesh: &TriMesh) -> Option<GpuRasterizer> {
    match GpuRasterizer::new(mesh) {
        Ok(g) => {
            println!("adapter: {}", g.adapter_name());
            Some(g)
        }
        Err(e) if std::env::var_os("HOMESEEK_REQUIRE_GPU").is_none() => {
            println!("skipped, no adapter: {e}");
            None
        }
        Err(e) => panic!("HOMESEEK_REQUIRE_GPU is set but: {e}"),
    }
}

#[test]
fn gpu_agrees_with_cpu() {
    let (mut pixels, mut depth_ok, mut sem_ok, mut hits) = (0usize, 0usize, 0usize, 0usize);
    for seed in 0..4u64 {
        let scene = generate_home(
            &HomeParams {
                rooms: 5 + 2 * seed as usize,
                ..HomeParams::default()
            },
            seed,
        )
        .unwrap();
        let Some(gpu) = gpu_for(&scene.mesh) else {
            return;
        };
        let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
        let cpu = Rasterizer::new(&scene.mesh);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let cams: Vec<Camera> = (0..12)
            .map(|_| {
                let at = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
                let yaw = rng.next_u32() as f32 / u32::MAX as f32 * std::f32::consts::TAU;
                let tilt = (rng.next_u32() as f32 / u32::MAX as f32 - 0.5) * 1.2;
                Camera::from_agent(96, 72, 79.0, at, yaw, tilt, 0.88).unwrap()
            })
            .collect();
        let want = cpu.render_batch(&cams, Outputs::ALL);
        let got = gpu.render_batch(&cams, Outputs::ALL).unwrap();
        assert_eq!(got.len(), cams.len());
        for (g, c) in got.iter().zip(&want) {
            assert_eq!((g.width, g.height), (96, 72));
            for i in 0..c.depth.len() {
                pixels += 1;
                hits += (c.depth[i] > 0.0) as usize;
                let tol = 1e-3 * c.depth[i].max(1e-6);
                depth_ok += ((g.depth[i] - c.depth[i]).abs() <= tol) as usize;
                sem_ok += (g.semantic[i] == c.semantic[i]) as usize;
            }
            // Colour reads the same (rounding and edge pixels aside).
            let close = g
                .rgb
                .iter()
                .zip(&c.rgb)
                .filter(|(a, b)| (0..3).all(|k| (a[k] as i32 - b[k] as i32).abs() <= 2))
                .count();
            assert!(
                close as f64 >= 0.97 * c.rgb.len() as f64,
                "rgb {close}/{}",
                c.rgb.len()
            );
        }
    }
    let (d, s) = (
        depth_ok as f64 / pixels as f64,
        sem_ok as f64 / pixels as f64,
    );
    println!(
        "{pixels} pixels ({hits} with geometry): depth within 1e-3 relative {d:.5}, semantic equal {s:.5}"
    );
    assert!(hits > pixels / 2);
    assert!(d >= 0.995, "depth agreement {d}");
    assert!(s >= 0.99, "semantic agreement {s}");
}

#[test]
fn batches_split_and_select_outputs() {
    let scene = generate_home(&HomeParams::default(), 3).unwrap();
    let Some(gpu) = gpu_for(&scene.mesh) else {
        return;
    };
    let c = scene.rooms[0].aabb.center();
    let at = homeseek_geometry::Point3::new(c.x, 0.0, c.z);
    // More cameras than one submission holds at this size.
    let per = (homeseek_render::gpu::MAX_BATCH_PIXELS / (320 * 240)) as usize;
    let cams: Vec<Camera> = (0..per + 3)
        .map(|k| Camera::from_agent(320, 240, 79.0, at, k as f32 * 0.37, 0.0, 0.88).unwrap())
        .collect();
    let all = gpu.render_batch(&cams, Outputs::DEPTH).unwrap();
    assert_eq!(all.len(), cams.len());
    assert!(
        all.iter()
            .all(|f| f.rgb.is_empty() && f.semantic.is_empty())
    );
    // The same camera alone gives the same frame as inside a batch (up to
    // the float rounding of its place in the atlas).
    for k in [0, per - 1, per, per + 2] {
        let alone = gpu.render_batch(&cams[k..k + 1], Outputs::DEPTH).unwrap();
        let same = alone[0]
            .depth
            .iter()
            .zip(&all[k].depth)
            .filter(|(a, b)| (**a - **b).abs() <= 1e-5 * b.max(1e-6))
            .count();
        assert!(
            same as f64 >= 0.999 * all[k].depth.len() as f64,
            "camera {k}: {same} of {} pixels agree",
            all[k].depth.len()
        );
    }
    assert!(gpu.render_batch(&[], Outputs::ALL).unwrap().is_empty());
}

#[test]
fn gpu_bad_input_is_an_error() {
    let scene = generate_home(&HomeParams::default(), 3).unwrap();
    let Some(gpu) = gpu_for(&scene.mesh) else {
        return;
    };
    let pose = homeseek_geometry::Pose::identity();
    let cams = [
        Camera::new(64, 64, 79.0, pose).unwrap(),
        Camera::new(32, 64, 79.0, pose).unwrap(),
    ];
    assert!(matches!(
        gpu.render_batch(&cams, Outputs::ALL),
        Err(RenderError::MixedResolutions { .. })
    ));
    assert!(matches!(
        GpuRasterizer::new(&TriMesh::new()),
        Err(RenderError::Gpu(_))
    ));
}
