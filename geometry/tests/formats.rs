//! Scene files: glTF round trips, OBJ import with a sidecar, hostile input.

use homeseek_geometry::InstanceId;

use homeseek_geometry::formats::{LoadLimits, glb, load_scene, obj, save_scene, semantic};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{ObjectCategory, Point3, Scene, TriMesh};
use proptest::prelude::*;

mod common;

fn temp_dir(tag: &str) -> common::Scratch {
    common::temp_dir("formats", tag)
}

fn mesh_strategy() -> impl Strategy<Value = TriMesh> {
    (1usize..40, any::<bool>())
        .prop_flat_map(|(nv, with_uv)| {
            (
                prop::collection::vec(
                    (
                        -100.0f32..100.0,
                        -100.0f32..100.0,
                        -100.0f32..100.0,
                        any::<[u8; 4]>(),
                        any::<[f32; 2]>(),
                    ),
                    nv,
                ),
                prop::collection::vec((prop::array::uniform3(0..nv as u32), 0u32..6), 1..50),
                Just(with_uv),
            )
        })
        .prop_map(|(verts, tris, with_uv)| {
            let mut m = TriMesh::new();
            for (x, y, z, c, _) in &verts {
                m.push_vertex(Point3::new(*x, *y, *z), *c);
            }
            if with_uv {
                m.uvs = Some(
                    verts
                        .iter()
                        .map(|v| v.4.map(|f| if f.is_finite() { f } else { 0.0 }))
                        .collect(),
                );
            }
            for (t, id) in tris {
                m.push_triangle(t, InstanceId(id));
            }
            m
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
    #[test]
    fn glb_round_trip_is_exact(mesh in mesh_strategy()) {
        let scene = Scene { name: "p".into(), mesh, ..Scene::default() };
        let bytes = glb::export_glb(&scene);
        let back = glb::import_glb(&bytes, &LoadLimits::default()).unwrap();
        prop_assert_eq!(back.mesh, scene.mesh);
    }

    /// Arbitrary bytes, and arbitrary corruptions of a valid file, never panic.
    #[test]
    fn garbage_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..512), flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8)) {
        let _ = glb::import_glb(&bytes, &LoadLimits::default());
        let _ = obj::import_obj(&bytes, &|_| None, &LoadLimits::default());
        let _ = semantic::apply(&bytes, Default::default());
        let mut good = glb::export_glb(&generate_home(&HomeParams { rooms: 3, ..HomeParams::default() }, 1).unwrap());
        for (i, b) in flips {
            let i = i.index(good.len());
            good[i] = b;
        }
        let _ = glb::import_glb(&good, &LoadLimits::default());
    }
}

#[test]
fn a_home_saved_and_loaded_is_the_same_scene() {
    let dir = temp_dir("home");
    let scene = generate_home(
        &HomeParams {
            rooms: 7,
            ..HomeParams::default()
        },
        9,
    )
    .unwrap();
    let (glb_path, json_path) = save_scene(&scene, &dir).unwrap();
    assert_eq!(glb_path.file_name().unwrap(), "home_000009.glb");
    assert_eq!(json_path.file_name().unwrap(), "home_000009.semantic.json");
    let back = load_scene(&glb_path, None, &LoadLimits::default()).unwrap();
    assert_eq!(back, scene);
    // The GLB alone keeps geometry and instance ids.
    std::fs::remove_file(&json_path).unwrap();
    let bare = load_scene(&glb_path, None, &LoadLimits::default()).unwrap();
    assert_eq!(bare.mesh, scene.mesh);
    assert!(bare.objects.is_empty());
}

const OBJ: &str = "mtllib room.mtl
o floor
v 0 0 0
v 4 0 0
v 4 0 -4
v 0 0 -4
usemtl wood
f 1 2 3 4
o chair_01
v 1 0 -1
v 1.5 0 -1
v 1.5 0.9 -1
usemtl red
f 5 6 7
";
const MTL: &str = "newmtl wood\nKd 0.5 0.25 0.0\nnewmtl red\nKd 1 0 0\n";

#[test]
fn obj_with_materials_and_a_sidecar() {
    let dir = temp_dir("obj");
    std::fs::write(dir.join("room.obj"), OBJ).unwrap();
    std::fs::write(dir.join("room.mtl"), MTL).unwrap();
    let sidecar = r#"{"format": "homeseek.semantic", "version": 1, "name": "room",
      "levels": [{"index": 0, "floor_y": 0.0, "ceiling_y": 2.5}],
      "rooms": [{"id": 0, "category": "living room", "level": 0, "aabb": {"min": [0, 0, -4], "max": [4, 2.5, 0]}}],
      "objects": [
        {"instance_id": 1, "category": "floor", "room": 0, "aabb": {"min": [0, 0, -4], "max": [4, 0, 0]},
         "obb": {"center": [2, 0, -2], "half_extents": [2, 0, 2], "rotation": [0, 0, 0, 1]}, "node": "floor"},
        {"instance_id": 2, "category": "chair", "mpcat40": 3, "room": 0, "aabb": {"min": [1, 0, -1], "max": [1.5, 0.9, -1]},
         "obb": {"center": [1.25, 0.45, -1], "half_extents": [0.25, 0.45, 0], "rotation": [0, 0, 0, 1]}, "node": "chair_01"}
      ]}"#;
    std::fs::write(dir.join("room.semantic.json"), sidecar).unwrap();
    let scene = load_scene(&dir.join("room.obj"), None, &LoadLimits::default()).unwrap();
    assert_eq!(scene.mesh.num_triangles(), 3);
    assert_eq!(scene.mesh.colors[0], [128, 64, 0, 255]);
    assert_eq!(scene.mesh.colors[4], [255, 0, 0, 255]);
    assert_eq!(
        scene.mesh.triangle_instances,
        vec![InstanceId(1), InstanceId(1), InstanceId(2)]
    );
    assert_eq!(
        scene.category_of(InstanceId(2)),
        Some(ObjectCategory::Chair)
    );
    assert_eq!(scene.object(InstanceId(2)).unwrap().triangles, 2..3);
    assert_eq!(scene.room_at(&Point3::new(2.0, 1.0, -2.0)).unwrap().id, 0);
}

fn err_of(r: Result<impl std::fmt::Debug, homeseek_geometry::formats::FormatError>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn hostile_files_give_errors_that_name_the_problem() {
    let lim = LoadLimits::default();
    let good = glb::export_glb(
        &generate_home(
            &HomeParams {
                rooms: 3,
                ..HomeParams::default()
            },
            2,
        )
        .unwrap(),
    );
    // Truncated anywhere.
    for cut in [0, 4, 11, 12, 19, 20, 100, good.len() / 2, good.len() - 1] {
        let e = err_of(glb::import_glb(&good[..cut], &lim));
        assert!(e.contains("glb"), "{e}");
    }
    // An accessor that claims far more elements than its buffer holds.
    let json_len = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    let json = std::str::from_utf8(&good[20..20 + json_len]).unwrap();
    let rebuild = |json: &str| {
        let mut j = json.as_bytes().to_vec();
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        let bin = &good[20 + json_len..];
        let mut out = b"glTF".to_vec();
        out.extend(2u32.to_le_bytes());
        out.extend(((12 + 8 + j.len() + bin.len()) as u32).to_le_bytes());
        out.extend((j.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(&j);
        out.extend(bin);
        out
    };
    let count = format!(
        "\"count\":{}",
        generate_home(
            &HomeParams {
                rooms: 3,
                ..HomeParams::default()
            },
            2
        )
        .unwrap()
        .mesh
        .num_vertices()
    );
    assert!(json.contains(&count));
    let e = err_of(glb::import_glb(
        &rebuild(&json.replacen(&count, "\"count\":2000000000", 1)),
        &lim,
    ));
    assert!(e.contains("accessor") && e.contains("claims"), "{e}");
    // Wrong indices.
    let home = generate_home(
        &HomeParams {
            rooms: 3,
            ..HomeParams::default()
        },
        2,
    )
    .unwrap();
    let mut bad = home.clone();
    bad.mesh.triangles[5][1] = 9_999_999;
    let e = err_of(glb::import_glb(&glb::export_glb(&bad), &lim));
    assert!(e.contains("uses vertex 9999999"), "{e}");
    // NaN vertices.
    let mut bad = home.clone();
    bad.mesh.positions[3].y = f32::NAN;
    let e = err_of(glb::import_glb(&glb::export_glb(&bad), &lim));
    assert!(e.contains("vertex 3 is not finite"), "{e}");
    // Absurd sizes against the limits.
    let small = LoadLimits {
        max_vertices: 10,
        ..LoadLimits::default()
    };
    let e = err_of(glb::import_glb(&good, &small));
    assert!(e.contains("more than 10 vertices"), "{e}");
    let dir = temp_dir("limits");
    let p = dir.join("big.glb");
    std::fs::write(&p, &good).unwrap();
    let e = err_of(load_scene(
        &p,
        None,
        &LoadLimits {
            max_file_bytes: 100,
            ..LoadLimits::default()
        },
    ));
    assert!(
        e.contains("big.glb") && e.contains("over the 100-byte limit"),
        "{e}"
    );
    // Unknown extension, missing file: errors naming the file.
    let e = err_of(load_scene(&dir.join("x.ply"), None, &lim));
    assert!(e.contains("x.ply"), "{e}");
}

#[test]
fn hostile_obj_and_sidecars() {
    let lim = LoadLimits::default();
    let e = err_of(obj::import_obj(
        b"v 0 0 0\nv 1 0 0\nf 1 2 99\n",
        &|_| None,
        &lim,
    ));
    assert!(e.contains("obj"), "{e}");
    let e = err_of(obj::import_obj(
        b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        &|_| None,
        &lim,
    ));
    assert!(e.contains("not finite"), "{e}");
    let e = err_of(obj::import_obj(&[0xff, 0xfe, 0x00], &|_| None, &lim));
    assert!(e.contains("not UTF-8"), "{e}");
    let scene = generate_home(
        &HomeParams {
            rooms: 3,
            ..HomeParams::default()
        },
        4,
    )
    .unwrap();
    let imported = || glb::import_glb(&glb::export_glb(&scene), &lim).unwrap();
    let json = semantic::to_json(&scene);
    let e = err_of(semantic::apply(
        json.replacen("\"floor\"", "\"spaceship\"", 1).as_bytes(),
        imported(),
    ));
    assert!(e.contains("unknown object category \"spaceship\""), "{e}");
    let e = err_of(semantic::apply(
        json.replacen("\"version\": 1", "\"version\": 7", 1)
            .as_bytes(),
        imported(),
    ));
    assert!(e.contains("schema version 7"), "{e}");
    let e = err_of(semantic::apply(b"{\"format\": 3", imported()));
    assert!(e.contains("not a valid sidecar"), "{e}");
    let e = err_of(semantic::apply(
        json.replacen("\"count\": ", "\"count\": 99999", 1)
            .as_bytes(),
        imported(),
    ));
    assert!(e.contains("exceed the mesh"), "{e}");
}
