//! The wgpu backend against the CPU rasterizer (the crate's tests build
//! with `gpu` on), on whatever adapter the environment picks and on the
//! Vulkan and GL backends one by one. Where a backend has no adapter these
//! tests print that they skip. `HOMESEEK_REQUIRE_GPU` makes a missing
//! adapter a failure: `1` for the environment's adapter, or a list such as
//! `vulkan,gl` for those backends too (CI installs Mesa's lavapipe and its
//! GL driver and sets the list).

use homeseek_geometry::TriMesh;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::{NavMesh, NavMeshSettings};
use homeseek_render::gpu::{Backends, GpuRasterizer};
use homeseek_render::{Camera, Outputs, Rasterizer, RenderError};
use rand_core::{Rng, SeedableRng};

/// Which adapter a test asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Backend {
    /// Whatever `WGPU_BACKEND` and the machine give.
    FromEnv,
    Vulkan,
    Gl,
}

fn required(backend: Backend) -> bool {
    let Some(v) = std::env::var_os("HOMESEEK_REQUIRE_GPU") else {
        return false;
    };
    let v = v.to_string_lossy().to_ascii_lowercase();
    match backend {
        Backend::FromEnv => true,
        Backend::Vulkan => v.split(',').any(|b| b.trim() == "vulkan"),
        Backend::Gl => v.split(',').any(|b| b.trim() == "gl"),
    }
}

fn gpu_on(mesh: &TriMesh, backend: Backend) -> Option<GpuRasterizer> {
    let made = match backend {
        Backend::FromEnv => GpuRasterizer::new(mesh),
        Backend::Vulkan => GpuRasterizer::with_backends(mesh, Backends::VULKAN),
        Backend::Gl => GpuRasterizer::with_backends(mesh, Backends::GL),
    };
    match made {
        Ok(g) => {
            println!("{backend:?} adapter: {}", g.adapter_name());
            Some(g)
        }
        // Without an adapter, or with one that lacks a capability, the
        // answer is a typed error, never a panic.
        Err(e @ (RenderError::Gpu(_) | RenderError::GpuUnsupported { .. }))
            if !required(backend) =>
        {
            println!("skipped, {backend:?}: {e}");
            None
        }
        Err(e) => panic!("HOMESEEK_REQUIRE_GPU asks for {backend:?} but: {e}"),
    }
}

fn gpu_for(mesh: &TriMesh) -> Option<GpuRasterizer> {
    gpu_on(mesh, Backend::FromEnv)
}

#[test]
fn gpu_agrees_with_cpu() {
    agrees_with_cpu(Backend::FromEnv, 4);
}

#[test]
fn vulkan_agrees_with_cpu() {
    agrees_with_cpu(Backend::Vulkan, 1);
}

#[test]
fn gl_agrees_with_cpu() {
    agrees_with_cpu(Backend::Gl, 1);
}

#[test]
fn no_adapter_is_a_typed_error() {
    let scene = generate_home(&HomeParams::default(), 3).unwrap();
    match GpuRasterizer::with_backends(&scene.mesh, Backends::empty()) {
        Err(RenderError::Gpu(m)) => assert!(m.contains("no GPU adapter"), "{m}"),
        Err(e) => panic!("expected no adapter, got {e}"),
        Ok(g) => panic!("no backends, yet an adapter: {}", g.adapter_name()),
    }
}

fn agrees_with_cpu(backend: Backend, homes: u64) {
    let (mut pixels, mut depth_ok, mut sem_ok, mut hits) = (0usize, 0usize, 0usize, 0usize);
    for seed in 0..homes {
        let scene = generate_home(
            &HomeParams {
                rooms: 5 + 2 * seed as usize,
                ..HomeParams::default()
            },
            seed,
        )
        .unwrap();
        let Some(gpu) = gpu_on(&scene.mesh, backend) else {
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

/// A home whose every triangle is textured: a 64² image of coloured tiles
/// mapped by world position (walls by x + z and height, floors by x and
/// z), repeating, so cameras see it magnified nearby and minified far off.
fn textured_home(seed: u64) -> TriMesh {
    use homeseek_geometry::texture::{Material, Texture, UvTransform, Wrap};
    let scene = generate_home(&HomeParams::default(), seed).unwrap();
    let mut m = scene.mesh.clone();
    let texels = (0..64u32)
        .flat_map(|y| (0..64u32).map(move |x| (x, y)))
        .map(|(x, y)| {
            let h = ((x / 8) * 73 + (y / 8) * 151).wrapping_mul(2_654_435_761);
            let fine = if (x + y) % 2 == 0 { 0 } else { 60 };
            [
                (h >> 24) as u8 / 2 + fine,
                (h >> 16) as u8 / 2 + 40,
                (h >> 8) as u8 / 2 + fine,
                255,
            ]
        })
        .collect();
    let texture = std::sync::Arc::new(Texture::from_rgba8(64, 64, texels).unwrap());
    let id = m.push_material(Material {
        texture: texture.clone(),
        wrap: [Wrap::Repeat, Wrap::MirroredRepeat],
        transform: UvTransform {
            offset: [0.1, 0.2],
            rotation: 0.3,
            scale: [1.5, 1.0],
        },
    });
    let normals: Vec<_> = (0..m.num_triangles()).map(|t| m.face_normal(t)).collect();
    let uvs = m.uvs.as_mut().unwrap();
    for (t, tri) in m.triangles.iter().enumerate() {
        let up = normals[t].is_some_and(|n| n.y.abs() > 0.7);
        for &v in tri {
            let p = m.positions[v as usize];
            uvs[v as usize] = if up {
                [p.x * 0.5, p.z * 0.5]
            } else {
                [(p.x + p.z) * 0.5, -p.y * 0.5]
            };
        }
    }
    m.triangle_materials = vec![id; m.num_triangles()];
    m.validate().unwrap();
    m
}

fn textured_agrees_with_cpu(backend: Backend) {
    let mesh = textured_home(4);
    let Some(gpu) = gpu_on(&mesh, backend) else {
        return;
    };
    let nav = NavMesh::build(&mesh, &NavMeshSettings::objectnav()).unwrap();
    let cpu = Rasterizer::new(&mesh);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
    let cams: Vec<Camera> = (0..12)
        .map(|_| {
            let at = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let yaw = rng.next_u32() as f32 / u32::MAX as f32 * std::f32::consts::TAU;
            let tilt = (rng.next_u32() as f32 / u32::MAX as f32 - 0.5) * 1.2;
            Camera::from_agent(128, 128, 79.0, at, yaw, tilt, 0.88).unwrap()
        })
        .collect();
    let want = cpu.render_batch(&cams, Outputs::ALL);
    let got = gpu.render_batch(&cams, Outputs::ALL).unwrap();
    let (mut n, mut close, mut sum) = (0usize, 0usize, 0u64);
    for (g, c) in got.iter().zip(&want) {
        for (i, (a, b)) in g.rgb.iter().zip(&c.rgb).enumerate() {
            // Compare where both drew the same triangle's surface.
            if c.semantic[i] == 0 || g.semantic[i] != c.semantic[i] {
                continue;
            }
            let d = (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap_or(0);
            n += 1;
            close += (d <= TEXTURED_TOLERANCE) as usize;
            sum += u64::from(d);
        }
    }
    let (frac, mean) = (close as f64 / n as f64, sum as f64 / n as f64);
    println!(
        "textured: {n} pixels, {frac:.4} within {TEXTURED_TOLERANCE} levels, mean difference {mean:.2}"
    );
    assert!(n > 12 * 128 * 64, "the cameras see the home");
    assert!(
        frac >= 0.95,
        "{frac} of pixels within {TEXTURED_TOLERANCE} levels"
    );
    assert!(mean <= 2.0, "mean difference {mean}");
}

/// The colour levels a textured pixel may differ by between the backends:
/// both filter the same mip chain trilinearly, but a GPU takes its level of
/// detail from 2×2 pixel quads and its filter weights at fixed precision.
const TEXTURED_TOLERANCE: u8 = 4;

#[test]
fn textured_gpu_agrees_with_cpu() {
    textured_agrees_with_cpu(Backend::FromEnv);
}

#[test]
fn textured_vulkan_agrees_with_cpu() {
    textured_agrees_with_cpu(Backend::Vulkan);
}

#[test]
fn textured_gl_agrees_with_cpu() {
    textured_agrees_with_cpu(Backend::Gl);
}
