//! Textured triangles in the CPU rasterizer: orientation, the identity of a
//! white texture, minification through the mip chain, and determinism.

use std::sync::Arc;

use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::texture::{Material, MaterialId, Texture, Wrap};
use homeseek_geometry::{InstanceId, Point3, Pose, TriMesh};
use homeseek_render::{Camera, LevelOfDetail, Outputs, RasterOptions, Rasterizer};

/// A quad at `z = -1` spanning `[-1, 1]²`, facing the camera at the origin;
/// `uv (0, 0)` at its top-left corner, as glTF's images are laid out.
fn quad(material: Option<Material>, tile: f32) -> TriMesh {
    let mut m = TriMesh::new();
    let id = material.map(|mat| m.push_material(mat));
    let corners = [
        ([-1.0, 1.0], [0.0, 0.0]),
        ([1.0, 1.0], [tile, 0.0]),
        ([1.0, -1.0], [tile, tile]),
        ([-1.0, -1.0], [0.0, tile]),
    ];
    for (p, uv) in corners {
        let v = m.push_vertex(Point3::new(p[0], p[1], -1.0), [255; 4]);
        if let Some(uvs) = &mut m.uvs {
            uvs[v as usize] = uv;
        }
    }
    let material = id.unwrap_or(MaterialId::NONE);
    // Counter-clockwise seen from +z.
    m.push_textured_triangle([3, 2, 1], InstanceId(1), material);
    m.push_textured_triangle([3, 1, 0], InstanceId(1), material);
    m.validate().unwrap();
    m
}

fn camera(size: u32) -> Camera {
    // 90° wide at distance 1: the quad fills the image exactly.
    Camera::new(size, size, 90.0, Pose::identity()).unwrap()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn checker(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Arc<Texture> {
    let texels = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| f(x, y))
        .collect();
    Arc::new(Texture::from_rgba8(w, h, texels).unwrap())
}

#[test]
fn the_image_lies_on_the_quad_as_gltf_lays_it_out() {
    const RED: [u8; 4] = [255, 0, 0, 255];
    const GREEN: [u8; 4] = [0, 255, 0, 255];
    const BLUE: [u8; 4] = [0, 0, 255, 255];
    let tex = checker(2, 2, |x, y| match (x, y) {
        (0, 0) => RED,
        (1, 0) => GREEN,
        (0, 1) => BLUE,
        _ => [255; 4],
    });
    // At 2×2 pixels each pixel's ray hits the quad at a texel's centre (and
    // one pixel spans one texel: level of detail 0).
    let cam = camera(2);
    let textured = Rasterizer::new(&quad(Some(Material::new(tex)), 1.0)).render(&cam);
    let plain = Rasterizer::new(&quad(None, 1.0)).render(&cam);
    // The untextured white quad gives the shaded white W; each pixel shows
    // its texel times W.
    let w = plain.rgb[0][0];
    assert!(w > 100 && plain.rgb.iter().all(|p| *p == [w; 3]));
    assert_eq!(
        textured.rgb[0],
        [w, 0, 0],
        "top-left is the image's first texel"
    );
    assert_eq!(textured.rgb[1], [0, w, 0], "top-right");
    assert_eq!(textured.rgb[2], [0, 0, w], "bottom-left");
    assert_eq!(textured.rgb[3], [w, w, w], "bottom-right");
    // Depth and semantics do not depend on the texture.
    assert_eq!(textured.depth, plain.depth);
    assert_eq!(textured.semantic, plain.semantic);
}

#[test]
fn a_white_texture_changes_no_pixel_of_a_home() {
    let scene = generate_home(&HomeParams::default(), 3).unwrap();
    let mut white = scene.mesh.clone();
    let id = white.push_material(Material::new(checker(4, 4, |_, _| [255; 4])));
    white.triangle_materials = vec![id; white.num_triangles()];
    white.validate().unwrap();
    let c = scene.rooms[0].aabb.center();
    for k in 0..4 {
        let cam = Camera::from_agent(
            48,
            40,
            79.0,
            Point3::new(c.x, 0.0, c.z),
            k as f32 * 1.57,
            -0.2,
            0.88,
        )
        .unwrap();
        let a = Rasterizer::new(&scene.mesh).render_with(&cam, Outputs::ALL);
        let b = Rasterizer::new(&white).render_with(&cam, Outputs::ALL);
        assert_eq!(a, b, "camera {k}");
    }
}

#[test]
fn minified_texture_reads_its_mean_not_aliasing() {
    // A 128² one-texel black and white checker repeated 4 times across
    // the quad, seen by 64² pixels: 8 texels per pixel, level of detail 3.
    let tex = checker(128, 128, |x, y| {
        if (x + y) % 2 == 0 {
            [0, 0, 0, 255]
        } else {
            [255; 4]
        }
    });
    let mut mip = Material::new(tex.clone());
    mip.wrap = [Wrap::Repeat; 2];
    let frame = Rasterizer::new(&quad(Some(mip), 4.0)).render(&camera(64));
    let plain = Rasterizer::new(&quad(None, 1.0)).render(&camera(64));
    let w = f32::from(plain.rgb[0][0]);
    // Every pixel is within a few levels of the mean grey (w / 2): a
    // texture sampled without its mips would give black or white.
    let worst = frame
        .rgb
        .iter()
        .map(|p| (f32::from(p[0]) - w * 0.5).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst <= 4.0,
        "worst deviation from the mean {worst} (white {w})"
    );
    // Magnified (one repeat over 64 pixels of a 2×2 checker), the squares
    // stay sharp: the texture is not blurred where it need not be.
    let big = checker(2, 2, |x, y| {
        if (x + y) % 2 == 0 {
            [0, 0, 0, 255]
        } else {
            [255; 4]
        }
    });
    let frame = Rasterizer::new(&quad(Some(Material::new(big)), 1.0)).render(&camera(64));
    let (dark, light) = (
        f32::from(frame.rgb[(16 * 64 + 16) as usize][0]),
        f32::from(frame.rgb[(16 * 64 + 48) as usize][0]),
    );
    assert!(
        dark <= 0.03 * w && light >= 0.97 * w,
        "{dark} {light} of {w}"
    );
}

#[test]
fn textured_frames_are_the_same_every_time_and_on_every_thread_count() {
    let tex = checker(16, 8, |x, y| {
        [(x * 16) as u8, (y * 32) as u8, ((x * y) % 256) as u8, 255]
    });
    let mut m = quad(Some(Material::new(tex)), 3.0);
    // Tilt the quad so every pixel has its own level of detail.
    let tilt = Pose::from_parts(
        Default::default(),
        homeseek_geometry::Rotation::from_euler_angles(-1.0, 0.3, 0.0),
    );
    m.transform(&tilt);
    let cam = Camera::new(96, 64, 90.0, Pose::identity()).unwrap();
    let raster = Rasterizer::new(&m);
    let (one, two) = (pool(1), pool(2));
    let a = one.install(|| raster.render(&cam));
    let b = two.install(|| raster.render(&cam));
    assert_eq!(a, b);
    assert_eq!(a, raster.render(&cam));
    assert!(a.rgb.iter().any(|p| p[0] > 0), "the quad is in view");
}

/// Renders four views from the middle of every room of `scene` on `mesh`
/// with `options` and occlusion culling on (one thread and tiled on two)
/// and off, and asserts the frames are the same bits; returns the
/// labelled pixels seen.
fn culling_is_exact(
    scene: &homeseek_geometry::Scene,
    mesh: &TriMesh,
    size: (u32, u32),
    options: RasterOptions,
) -> usize {
    assert!(mesh.num_triangles() > 64 * homeseek_render::OCCLUSION_MIN_CLUSTERS);
    let on = Rasterizer::with_options(mesh, options);
    let off = Rasterizer::with_options(
        mesh,
        RasterOptions {
            occlusion_culling: false,
            ..options
        },
    );
    let (one, two) = (pool(1), pool(2));
    let mut drawn = 0;
    for room in &scene.rooms {
        let c = room.aabb.center();
        for k in 0..4 {
            let at = Point3::new(c.x, 0.0, c.z);
            let cam =
                Camera::from_agent(size.0, size.1, 79.0, at, k as f32 * 1.571 + 0.3, -0.1, 1.1)
                    .unwrap();
            let want = one.install(|| off.render(&cam));
            let (id, view) = (room.id, k);
            assert_eq!(
                one.install(|| on.render(&cam)),
                want,
                "room {id} view {view}"
            );
            assert_eq!(
                two.install(|| on.render(&cam)),
                want,
                "tiled, room {id} view {view}"
            );
            drawn += want.semantic.iter().filter(|&&i| i != 0).count();
        }
    }
    drawn
}

#[test]
fn occlusion_culling_changes_no_bit_of_a_dense_home() {
    // The home subdivided until it has enough clusters to be culled.
    let scene = generate_home(&HomeParams::default(), 5).unwrap();
    let mut mesh = scene.mesh.clone();
    while mesh.num_triangles() < 64 * homeseek_render::OCCLUSION_MIN_CLUSTERS + 1 {
        mesh = mesh.subdivided();
    }
    assert!(
        culling_is_exact(&scene, &mesh, (64, 48), RasterOptions::default()) > 1000,
        "the cameras see the home"
    );
    let simplified = RasterOptions {
        level_of_detail: Some(LevelOfDetail { max_error_px: 2.0 }),
        ..RasterOptions::default()
    };
    assert!(culling_is_exact(&scene, &mesh, (64, 48), simplified) > 1000);
}

/// The same on a home furnished with Debian's Sweet Home 3D models, where
/// detailed furniture hides other furniture (CI installs the catalogues;
/// elsewhere this skips loudly).
#[test]
fn occlusion_culling_changes_no_bit_of_a_furnished_home() {
    use homeseek_geometry::formats::sweethome3d::{DEFAULT_DIR, SweetHome3d};
    if !std::path::Path::new(DEFAULT_DIR).is_dir() {
        assert!(
            std::env::var("CI").is_err(),
            "CI must install sweethome3d-furniture"
        );
        eprintln!(
            "SKIPPED occlusion_culling_changes_no_bit_of_a_furnished_home: {DEFAULT_DIR} is missing (apt-get install sweethome3d-furniture)"
        );
        return;
    }
    let library = SweetHome3d::open_dir(DEFAULT_DIR.as_ref()).unwrap();
    let params = HomeParams {
        rooms: 8,
        ..HomeParams::default()
    };
    let scene = homeseek_geometry::procgen::generate_furnished_home(&params, 3, &library).unwrap();
    assert!(
        culling_is_exact(&scene, &scene.mesh, (96, 72), RasterOptions::default()) > 1000,
        "the cameras see the home"
    );
    // With levels of detail, too: which copy a cluster uses depends on the
    // camera alone, not on what was drawn before it.
    let simplified = RasterOptions {
        level_of_detail: Some(LevelOfDetail { max_error_px: 2.0 }),
        ..RasterOptions::default()
    };
    assert!(culling_is_exact(&scene, &scene.mesh, (96, 72), simplified) > 1000);
    // And the simplified frames stay close to the exact ones: the depth
    // within 2 cm and the same object at nearly every pixel.
    let exact = Rasterizer::new(&scene.mesh);
    let lod = Rasterizer::with_options(&scene.mesh, simplified);
    let (mut pixels, mut depth_close, mut same_object) = (0, 0, 0);
    for room in &scene.rooms {
        let c = room.aabb.center();
        for k in 0..4 {
            let at = Point3::new(c.x, 0.0, c.z);
            let cam =
                Camera::from_agent(128, 128, 79.0, at, k as f32 * 1.571 + 0.3, -0.1, 1.1).unwrap();
            let (a, b) = (exact.render(&cam), lod.render(&cam));
            pixels += a.depth.len();
            depth_close += a
                .depth
                .iter()
                .zip(&b.depth)
                .filter(|(x, y)| (**x - **y).abs() <= 0.02)
                .count();
            same_object += a
                .semantic
                .iter()
                .zip(&b.semantic)
                .filter(|(x, y)| x == y)
                .count();
        }
    }
    assert!(
        depth_close * 1000 >= 995 * pixels,
        "{depth_close} of {pixels} within 2 cm"
    );
    assert!(
        same_object * 1000 >= 990 * pixels,
        "{same_object} of {pixels} the same object"
    );
}

#[test]
fn levels_of_detail_at_no_tolerance_change_no_bit() {
    let scene = generate_home(&HomeParams::default(), 5).unwrap();
    let mesh = scene.mesh.subdivided().subdivided().subdivided();
    let exact = Rasterizer::new(&mesh);
    for px in [0.0, -1.0, f32::NAN] {
        let lod = Rasterizer::with_options(
            &mesh,
            RasterOptions {
                level_of_detail: Some(LevelOfDetail { max_error_px: px }),
                ..RasterOptions::default()
            },
        );
        for room in &scene.rooms {
            let c = room.aabb.center();
            let cam = Camera::from_agent(64, 48, 79.0, Point3::new(c.x, 0.0, c.z), 0.3, -0.1, 1.1)
                .unwrap();
            assert_eq!(
                exact.render(&cam),
                lod.render(&cam),
                "{px} px, room {}",
                room.id
            );
        }
    }
}
