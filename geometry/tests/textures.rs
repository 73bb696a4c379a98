//! Textures and materials: the mip chain and its filtering, texture
//! transforms, and textured glTF and OBJ files (round trips, sharing, and
//! hostile or unsupported images).

use std::sync::Arc;

use homeseek_geometry::formats::image::{decode_texture, encode_png};
use homeseek_geometry::formats::{LoadLimits, glb, load_scene, obj};
use homeseek_geometry::texture::{Material, MaterialId, Texture, UvTransform, Wrap};
use homeseek_geometry::{InstanceId, Point3, Scene, TriMesh};
use proptest::prelude::*;
use serde_json::json;

mod common;

fn temp_dir(tag: &str) -> common::Scratch {
    common::temp_dir("tex", tag)
}

fn texture(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Texture {
    let texels = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| f(x, y))
        .collect();
    Texture::from_rgba8(w, h, texels).unwrap()
}

fn png_of(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Vec<u8> {
    encode_png(&texture(w, h, f))
}

fn err_of<T: std::fmt::Debug>(r: Result<T, homeseek_geometry::formats::FormatError>) -> String {
    r.expect_err("should be an error").to_string()
}

// ---------------------------------------------------------------- textures

#[test]
fn the_mip_chain_halves_rounding_down_and_keeps_the_mean() {
    let t = texture(5, 3, |x, y| [(x * 40) as u8, (y * 90) as u8, 7, 255]);
    let sizes: Vec<(u32, u32)> = t.levels().iter().map(|l| (l.width, l.height)).collect();
    assert_eq!(sizes, vec![(5, 3), (2, 1), (1, 1)]);
    // A power-of-two image's levels all keep its mean (to rounding).
    let t = texture(8, 4, |x, y| {
        [(x * 30) as u8, (y * 60) as u8, ((x * y) * 8) as u8, 255]
    });
    let mean = |k: usize, l: usize| {
        let lv = &t.levels()[l];
        lv.texels.iter().map(|p| f64::from(p[k])).sum::<f64>() / lv.texels.len() as f64
    };
    for l in 1..t.levels().len() {
        for k in 0..3 {
            assert!(
                (mean(k, l) - mean(k, 0)).abs() <= 1.0,
                "level {l} channel {k}"
            );
        }
    }
    assert_eq!(t.levels().last().unwrap().texels.len(), 1);
    assert_eq!(t.memory_bytes(), 4 * (32 + 8 + 2 + 1));
}

#[test]
fn bad_texture_sizes_are_errors() {
    assert!(Texture::from_rgba8(0, 4, vec![]).is_err());
    assert!(Texture::from_rgba8(2, 2, vec![[0; 4]; 3]).is_err());
    assert!(Texture::from_rgba8(9000, 1, vec![[0; 4]; 9000]).is_err());
}

#[test]
fn texel_centres_read_their_texel_and_between_them_is_linear() {
    let t = texture(4, 2, |x, y| [(x * 60) as u8, (y * 200) as u8, 0, 255]);
    for y in 0..2 {
        for x in 0..4 {
            let uv = [(x as f32 + 0.5) / 4.0, (y as f32 + 0.5) / 2.0];
            let s = t.sample(uv, 0.0, [Wrap::ClampToEdge; 2]);
            assert_eq!(s[0], (x * 60) as f32 / 255.0);
            assert_eq!(s[1], (y * 200) as f32 / 255.0);
        }
    }
    // Half way between texel 1 and 2 of row 0.
    let s = t.sample([0.5, 0.25], 0.0, [Wrap::ClampToEdge; 2]);
    assert!((s[0] - 90.0 / 255.0).abs() < 1e-6);
}

#[test]
fn wrap_modes_read_outside_the_image_as_glsl_samplers_do() {
    let t = texture(4, 4, |x, y| {
        [(x * 50 + 10) as u8, (y * 50 + 10) as u8, 0, 255]
    });
    let at = |uv: [f32; 2], w: Wrap| t.sample(uv, 0.0, [w; 2]);
    // Clamp: beyond the edge is the edge texel.
    assert_eq!(
        at([3.0, -2.0], Wrap::ClampToEdge),
        at([0.99, 0.01], Wrap::ClampToEdge)
    );
    // Mirrored: u and -u read the same.
    let (a, b) = (
        at([0.3, 0.6], Wrap::MirroredRepeat),
        at([-0.3, 0.6], Wrap::MirroredRepeat),
    );
    for k in 0..4 {
        assert!((a[k] - b[k]).abs() < 1e-5);
    }
    // At u = 1 repeat blends the last texel with the first; clamp does not.
    let r = at([1.0, 0.125], Wrap::Repeat)[0] * 255.0;
    let c = at([1.0, 0.125], Wrap::ClampToEdge)[0] * 255.0;
    assert!((r - 85.0).abs() < 1e-3, "{r}"); // (160 + 10) / 2
    assert!((c - 160.0).abs() < 1e-3, "{c}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
    #[test]
    fn repeat_is_periodic_and_samples_stay_in_range(
        u in -3.0f32..3.0, v in -3.0f32..3.0, k in -3i32..3, lod in -2.0f32..6.0,
        seed in any::<u32>(),
    ) {
        let t = texture(8, 8, |x, y| {
            let h = (x * 31 + y * 17 + seed) .wrapping_mul(2654435761);
            [(h >> 8) as u8, (h >> 16) as u8, (h >> 24) as u8, 255]
        });
        let a = t.sample([u, v], lod, [Wrap::Repeat; 2]);
        let b = t.sample([u + k as f32, v - k as f32], lod, [Wrap::Repeat; 2]);
        for c in 0..4 {
            prop_assert!((0.0..=1.0).contains(&a[c]));
            // Moving by whole images only changes the rounding of uv.
            prop_assert!((a[c] - b[c]).abs() < 0.02, "{a:?} {b:?}");
        }
    }

    #[test]
    fn trilinear_lies_between_its_two_levels(u in 0.0f32..1.0, v in 0.0f32..1.0, lod in 0.0f32..3.0) {
        let t = texture(8, 8, |x, y| [((x ^ y) * 30) as u8, (x * 30) as u8, (y * 30) as u8, 255]);
        let s = t.sample([u, v], lod, [Wrap::Repeat; 2]);
        let lo = t.sample([u, v], lod.floor(), [Wrap::Repeat; 2]);
        let hi = t.sample([u, v], lod.floor() + 1.0, [Wrap::Repeat; 2]);
        for c in 0..4 {
            let (a, b) = (lo[c].min(hi[c]), lo[c].max(hi[c]));
            prop_assert!(s[c] >= a - 1e-6 && s[c] <= b + 1e-6);
        }
    }

    #[test]
    fn the_uv_transform_is_the_khr_matrix_product(
        ox in -2.0f32..2.0, oy in -2.0f32..2.0, r in -4.0f32..4.0,
        sx in -3.0f32..3.0, sy in -3.0f32..3.0, u in -2.0f32..2.0, v in -2.0f32..2.0,
    ) {
        // KHR_texture_transform's reference: T * R * S with the GLSL
        // column-major matrices of its README.
        let t = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [ox, oy, 1.0]];
        let rot = [[r.cos(), -r.sin(), 0.0], [r.sin(), r.cos(), 0.0], [0.0, 0.0, 1.0]];
        let s = [[sx, 0.0, 0.0], [0.0, sy, 0.0], [0.0, 0.0, 1.0]];
        // Column-major: m[col][row].
        let mul = |a: [[f32; 3]; 3], b: [[f32; 3]; 3]| {
            let mut c = [[0.0f32; 3]; 3];
            for col in 0..3 {
                for row in 0..3 {
                    c[col][row] = (0..3).map(|k| a[k][row] * b[col][k]).sum();
                }
            }
            c
        };
        let m = mul(mul(t, rot), s);
        let want = [
            m[0][0] * u + m[1][0] * v + m[2][0],
            m[0][1] * u + m[1][1] * v + m[2][1],
        ];
        let got = UvTransform { offset: [ox, oy], rotation: r, scale: [sx, sy] }.apply([u, v]);
        prop_assert!((got[0] - want[0]).abs() < 1e-4 && (got[1] - want[1]).abs() < 1e-4);
    }
}

// ------------------------------------------------------------------ images

#[test]
fn png_and_jpeg_decode_and_other_images_are_refused_with_advice() {
    let lim = LoadLimits::default();
    let png = png_of(3, 2, |x, y| [(x * 100) as u8, (y * 100) as u8, 50, 200]);
    let t = decode_texture(&png, "p.png", &lim).unwrap();
    assert_eq!((t.width(), t.height()), (3, 2));
    assert_eq!(t.levels()[0].texels[4], [100, 100, 50, 200]);
    // Grey and RGB PNGs come out opaque RGBA.
    let mut grey = Vec::new();
    {
        let mut e = png::Encoder::new(&mut grey, 2, 1);
        e.set_color(png::ColorType::Grayscale);
        e.set_depth(png::BitDepth::Eight);
        e.write_header()
            .unwrap()
            .write_image_data(&[10, 240])
            .unwrap();
    }
    let t = decode_texture(&grey, "g.png", &lim).unwrap();
    assert_eq!(
        t.levels()[0].texels,
        vec![[10, 10, 10, 255], [240, 240, 240, 255]]
    );
    // JPEG is lossy: a flat colour comes back within a few levels.
    let mut jpg = Vec::new();
    let rgb: Vec<u8> = (0..16 * 16).flat_map(|_| [200u8, 120, 40]).collect();
    jpeg_encoder::Encoder::new(&mut jpg, 95)
        .encode(&rgb, 16, 16, jpeg_encoder::ColorType::Rgb)
        .unwrap();
    let t = decode_texture(&jpg, "j.jpg", &lim).unwrap();
    assert_eq!((t.width(), t.height()), (16, 16));
    for p in &t.levels()[0].texels {
        assert!(p[0].abs_diff(200) <= 3 && p[1].abs_diff(120) <= 3 && p[2].abs_diff(40) <= 3);
        assert_eq!(p[3], 255);
    }
    let e = err_of(decode_texture(
        b"\xABKTX 20\xBB\r\n\x1a\n....",
        "t.ktx2",
        &lim,
    ));
    assert!(
        e.contains("t.ktx2") && e.contains("Basis Universal") && e.contains(".glb"),
        "{e}"
    );
    let e = err_of(decode_texture(b"RIFF\0\0\0\0WEBPVP8 ", "w.webp", &lim));
    assert!(e.contains("WebP") && e.contains("PNG"), "{e}");
    let e = err_of(decode_texture(b"GIF89a", "x.gif", &lim));
    assert!(e.contains("not a PNG or JPEG"), "{e}");
    // The header's size is checked against the limit before decoding.
    let small = LoadLimits {
        max_texture_texels: 5,
        ..LoadLimits::default()
    };
    let e = err_of(decode_texture(&png, "p.png", &small));
    assert!(e.contains("over the limit of 5 texels"), "{e}");
    let e = err_of(decode_texture(&jpg, "j.jpg", &small));
    assert!(e.contains("over the limit of 5 texels"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]
    #[test]
    fn damaged_images_give_errors_never_panics(
        cut in 0usize..400, flips in prop::collection::vec((0usize..400, any::<u8>()), 0..8),
        jpeg in any::<bool>(),
    ) {
        let mut bytes = if jpeg {
            let mut jpg = Vec::new();
            let rgb: Vec<u8> = (0..8 * 8).flat_map(|i| [i as u8 * 3, 90, 200]).collect();
            jpeg_encoder::Encoder::new(&mut jpg, 80)
                .encode(&rgb, 8, 8, jpeg_encoder::ColorType::Rgb)
                .unwrap();
            jpg
        } else {
            png_of(8, 8, |x, y| [(x * 30) as u8, (y * 30) as u8, 9, 255])
        };
        for (at, b) in flips {
            if let Some(x) = bytes.get_mut(at) {
                *x ^= b;
            }
        }
        bytes.truncate(cut.max(4));
        let _ = decode_texture(&bytes, "damaged", &LoadLimits::default());
    }
}

// -------------------------------------------------------------------- glTF

/// A GLB from a JSON document and its BIN chunk.
fn glb_of(doc: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A unit quad in the XY plane (positions, TEXCOORD_0, indices) in `bin`,
/// its accessors 0-2, and two primitives using materials 0 and 1.
fn textured_quad(
    images: serde_json::Value,
    textures: serde_json::Value,
    extra: &[u8],
) -> (serde_json::Value, Vec<u8>) {
    let mut bin = Vec::new();
    for p in [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ] {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for uv in [[0.0f32, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]] {
        for c in uv {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let image_at = bin.len();
    bin.extend_from_slice(extra);
    let doc = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0},
            {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 1},
        ]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 32},
            {"buffer": 0, "byteOffset": 80, "byteLength": 12},
            {"buffer": 0, "byteOffset": image_at, "byteLength": extra.len()},
        ],
        "buffers": [{"byteLength": bin.len()}],
        "samplers": [{"wrapS": 33071, "wrapT": 33648}],
        "images": images,
        "textures": textures,
        "materials": [
            {"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.5, 1.0, 1.0],
                "baseColorTexture": {"index": 0}}},
            {"pbrMetallicRoughness": {"baseColorTexture": {"index": 1, "extensions":
                {"KHR_texture_transform": {"offset": [0.5, 0.0], "rotation": 0.25, "scale": [2.0, 3.0]}}}}},
        ],
        "extensionsUsed": ["KHR_texture_transform"],
    });
    (doc, bin)
}

#[test]
fn gltf_textures_load_with_their_sampler_transform_and_factor_and_are_shared() {
    let png = png_of(2, 2, |x, y| [(x * 200) as u8, (y * 200) as u8, 77, 255]);
    // Two textures, one image: the texels are decoded once and shared.
    let (doc, bin) = textured_quad(
        json!([{"bufferView": 3, "mimeType": "image/png"}]),
        json!([{"source": 0, "sampler": 0}, {"source": 0}]),
        &png,
    );
    let m = glb::import_glb(&glb_of(&doc, &bin), &LoadLimits::default())
        .unwrap()
        .mesh;
    m.validate().unwrap();
    assert_eq!(m.materials.len(), 2);
    assert!(Arc::ptr_eq(
        &m.materials[0].texture,
        &m.materials[1].texture
    ));
    assert_eq!(
        m.materials[0].wrap,
        [Wrap::ClampToEdge, Wrap::MirroredRepeat]
    );
    assert_eq!(m.materials[1].wrap, [Wrap::Repeat; 2]);
    assert!(m.materials[0].transform.is_identity());
    assert_eq!(
        m.materials[1].transform,
        UvTransform {
            offset: [0.5, 0.0],
            rotation: 0.25,
            scale: [2.0, 3.0]
        }
    );
    assert_eq!(
        m.materials[0].texture.levels()[0].texels[3],
        [200, 200, 77, 255]
    );
    assert_eq!(
        m.triangle_materials,
        vec![MaterialId(0), MaterialId(0), MaterialId(1), MaterialId(1)]
    );
    // The base colour factor is in the vertex colours of the first
    // primitive's (unshared) vertices.
    assert_eq!(m.colors[m.triangles[0][0] as usize], [255, 128, 255, 255]);
    assert_eq!(m.colors[m.triangles[2][0] as usize], [255, 255, 255, 255]);
    assert_eq!(
        m.uvs.as_ref().unwrap()[m.triangles[0][0] as usize],
        [0.0, 1.0]
    );
}

#[test]
fn gltf_images_load_from_data_uris_and_files_beside_the_scene() {
    use base64::Engine as _;
    let png = png_of(1, 1, |_, _| [9, 8, 7, 255]);
    let uri = format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&png)
    );
    let (doc, bin) = textured_quad(
        json!([{"uri": uri}, {"uri": "wall.png"}]),
        json!([{"source": 0}, {"source": 1}]),
        &[],
    );
    let dir = temp_dir("files");
    std::fs::write(dir.join("wall.png"), png_of(1, 1, |_, _| [1, 2, 3, 255])).unwrap();
    let path = dir.join("room.glb");
    std::fs::write(&path, glb_of(&doc, &bin)).unwrap();
    let s = load_scene(&path, None, &LoadLimits::default()).unwrap();
    assert_eq!(
        s.mesh.materials[0].texture.levels()[0].texels,
        vec![[9, 8, 7, 255]]
    );
    assert_eq!(
        s.mesh.materials[1].texture.levels()[0].texels,
        vec![[1, 2, 3, 255]]
    );
    // A missing file names the image.
    std::fs::remove_file(dir.join("wall.png")).unwrap();
    let e = err_of(load_scene(&path, None, &LoadLimits::default()));
    assert!(e.contains("image 1") && e.contains("wall.png"), "{e}");
}

#[test]
fn unsupported_or_broken_gltf_textures_are_errors_that_say_what_to_do() {
    let lim = LoadLimits::default();
    let png = png_of(1, 1, |_, _| [9, 8, 7, 255]);
    let load = |images: serde_json::Value, textures: serde_json::Value| {
        let (doc, bin) = textured_quad(images, textures, &png);
        glb::import_glb(&glb_of(&doc, &bin), &lim)
    };
    let one = json!([{"bufferView": 3}]);
    // Basis Universal only, as HM3D's .basis.glb files are.
    let e = err_of(load(
        one.clone(),
        json!([{"extensions": {"KHR_texture_basisu": {"source": 0}}}, {"source": 0}]),
    ));
    assert!(e.contains("Basis Universal") && e.contains("hm3d"), "{e}");
    // With a PNG fallback beside the Basis image, the fallback is used.
    let ok = load(
        one.clone(),
        json!([{"source": 0, "extensions": {"KHR_texture_basisu": {"source": 0}}}, {"source": 0}]),
    );
    assert!(ok.is_ok());
    let e = err_of(load(
        one.clone(),
        json!([{"extensions": {"EXT_texture_webp": {"source": 0}}}, {"source": 0}]),
    ));
    assert!(e.contains("WebP"), "{e}");
    let e = err_of(load(one.clone(), json!([{"source": 5}, {"source": 0}])));
    assert!(e.contains("image 5, which does not exist"), "{e}");
    let e = err_of(load(
        one.clone(),
        json!([{"source": 0, "sampler": 9}, {"source": 0}]),
    ));
    assert!(e.contains("sampler 9"), "{e}");
    let e = err_of(load(one.clone(), json!([{"source": 0}])));
    assert!(e.contains("texture 1, which does not exist"), "{e}");
    let e = err_of(load(
        json!([{"bufferView": 0}]),
        json!([{"source": 0}, {"source": 0}]),
    ));
    assert!(
        e.contains("image 0") && e.contains("not a PNG or JPEG"),
        "{e}"
    );
    let e = err_of(load(
        json!([{"uri": "data:image/png;base64,@@@"}]),
        json!([{"source": 0}, {"source": 0}]),
    ));
    assert!(e.contains("not valid base64"), "{e}");
    // A textured primitive without the coordinates its texture reads.
    let (mut doc, bin) = textured_quad(one.clone(), json!([{"source": 0}, {"source": 0}]), &png);
    doc["materials"][1]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(1);
    let e = err_of(glb::import_glb(&glb_of(&doc, &bin), &lim));
    assert!(e.contains("no TEXCOORD_1"), "{e}");
}

/// A random mesh with 0-2 textured materials on random triangles.
fn textured_mesh_strategy() -> impl Strategy<Value = TriMesh> {
    (
        prop::collection::vec(
            (
                -50.0f32..50.0,
                -50.0f32..50.0,
                -50.0f32..50.0,
                any::<[u8; 4]>(),
                -4.0f32..4.0,
                -4.0f32..4.0,
            ),
            3..30,
        ),
        prop::collection::vec(
            (0u32..1000, 0u32..1000, 0u32..1000, 0u32..4, 0u32..3),
            1..40,
        ),
        prop::collection::vec((1u32..5, 1u32..5, any::<u32>(), 0u8..3, -1.0f32..1.0), 0..3),
        any::<bool>(),
    )
        .prop_map(|(verts, tris, mats, share)| {
            let mut m = TriMesh::new();
            for (x, y, z, c, ..) in &verts {
                m.push_vertex(Point3::new(*x, *y, *z), *c);
            }
            m.uvs = Some(verts.iter().map(|v| [v.4, v.5]).collect());
            let mut first: Option<Arc<Texture>> = None;
            for (w, h, seed, wrap, r) in &mats {
                let t = Arc::new(texture(*w, *h, |x, y| {
                    let k = (x * 7 + y * 13).wrapping_add(*seed);
                    [k as u8, (k >> 3) as u8, (k >> 5) as u8, 255]
                }));
                let texture = match (&first, share) {
                    (Some(f), true) => Arc::clone(f),
                    _ => t,
                };
                first.get_or_insert_with(|| Arc::clone(&texture));
                let wrap = [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat][*wrap as usize];
                m.push_material(Material {
                    texture,
                    wrap: [wrap, Wrap::Repeat],
                    transform: if *r > 0.0 {
                        UvTransform {
                            offset: [*r, 0.5],
                            rotation: *r,
                            scale: [2.0, *r],
                        }
                    } else {
                        UvTransform::IDENTITY
                    },
                });
            }
            let nv = verts.len() as u32;
            for (a, b, c, id, mat) in tris {
                let material = if (mat as usize) < m.materials.len() {
                    MaterialId(mat)
                } else {
                    MaterialId::NONE
                };
                m.push_textured_triangle([a % nv, b % nv, c % nv], InstanceId(id), material);
            }
            m
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
    #[test]
    fn textured_glb_round_trip_is_exact_and_keeps_sharing(mesh in textured_mesh_strategy()) {
        let scene = Scene { name: "t".into(), mesh, ..Scene::default() };
        scene.mesh.validate().unwrap();
        let back = glb::import_glb(&glb::export_glb(&scene), &LoadLimits::default()).unwrap().mesh;
        prop_assert_eq!(&back, &scene.mesh);
        // Materials that shared a texture still do.
        for i in 0..back.materials.len() {
            for j in 0..back.materials.len() {
                prop_assert_eq!(
                    Arc::ptr_eq(&back.materials[i].texture, &back.materials[j].texture),
                    Arc::ptr_eq(&scene.mesh.materials[i].texture, &scene.mesh.materials[j].texture)
                );
            }
        }
    }
}

// --------------------------------------------------------------------- OBJ

#[test]
fn obj_map_kd_textures_faces_with_coordinates() {
    let png = png_of(2, 1, |x, _| {
        if x == 0 {
            [255, 0, 0, 255]
        } else {
            [0, 0, 255, 255]
        }
    });
    let mtl = b"newmtl brick\nKd 1 0.5 1\nmap_Kd -s 2 2 1 -o 0.25 0 0 -clamp on tex\\brick red.png\nnewmtl plain\nKd 0 1 0\n".to_vec();
    let obj =
        b"mtllib house.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
        usemtl brick\nf 1/1 2/2 3/3 4/4\nf 1 2 3\nusemtl plain\nf 1/1 3/3 4/4\n";
    let load = |name: &str| -> Option<Vec<u8>> {
        match name {
            "house.mtl" => Some(mtl.clone()),
            "tex/brick red.png" => Some(png.clone()),
            _ => None,
        }
    };
    let m = obj::import_obj(obj, &load, &LoadLimits::default())
        .unwrap()
        .mesh;
    m.validate().unwrap();
    assert_eq!(m.materials.len(), 1);
    let mat = &m.materials[0];
    assert_eq!(mat.wrap, [Wrap::ClampToEdge; 2]);
    // OBJ reads at uv * s + o with v up: as stored (v down) that is scale
    // (2, 2) and offset (0.25, 1 - 2 - 0).
    assert_eq!(
        mat.transform,
        UvTransform {
            offset: [0.25, -1.0],
            rotation: 0.0,
            scale: [2.0, 2.0]
        }
    );
    assert_eq!(
        m.triangle_materials,
        vec![
            MaterialId(0),
            MaterialId(0),
            MaterialId::NONE,
            MaterialId::NONE
        ]
    );
    // v is flipped to run down the image; Kd multiplies the texture.
    let uv = m.uvs.as_ref().unwrap();
    assert_eq!(uv[m.triangles[0][0] as usize], [0.0, 1.0]);
    assert_eq!(uv[m.triangles[0][2] as usize], [1.0, 0.0]);
    assert_eq!(m.colors[m.triangles[0][0] as usize], [255, 128, 255, 255]);
    assert_eq!(m.colors[m.triangles[3][0] as usize], [0, 255, 0, 255]);
    // A texture that cannot be read is an error naming it.
    let e = err_of(obj::import_obj(
        obj,
        &|n: &str| (n == "house.mtl").then(|| mtl.clone()),
        &LoadLimits::default(),
    ));
    assert!(
        e.contains("brick red.png") && e.contains("cannot be read"),
        "{e}"
    );
    // A texture path may not climb out of the model's folder.
    let evil = b"newmtl m\nmap_Kd ../../etc/passwd\n".to_vec();
    let e = err_of(obj::import_obj(
        b"mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n",
        &|n: &str| (n == "a.mtl").then(|| evil.clone()),
        &LoadLimits::default(),
    ));
    assert!(e.contains("cannot be read"), "{e}");
    // Bad texture coordinates are errors naming their line.
    let e = err_of(obj::import_obj(
        b"v 0 0 0\nvt x\n",
        &|_| None,
        &LoadLimits::default(),
    ));
    assert!(e.contains("line 2"), "{e}");
    let e = err_of(obj::import_obj(
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/2 2/1 3/1\n",
        &|_| None,
        &LoadLimits::default(),
    ));
    assert!(e.contains("texture coordinate 2 but 1 are defined"), "{e}");
}
