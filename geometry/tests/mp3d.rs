//! PLY meshes and Matterport3D scenes (`.house` + `_semantic.ply` +
//! `.glb`), written here from their published layouts.

use std::path::PathBuf;
use std::sync::Arc;

use homeseek_geometry::formats::{LoadLimits, glb, load_scene, mp3d, ply};
use homeseek_geometry::texture::{Material, MaterialId, Texture};
use homeseek_geometry::{
    InstanceId, MP3D_OBJECTNAV, ObjectCategory, Point3, RoomCategory, Scene, TriMesh,
};
use proptest::prelude::*;

mod common;

fn temp_dir(tag: &str) -> common::Scratch {
    common::temp_dir("mp3d", tag)
}

fn err_of<T: std::fmt::Debug>(r: Result<T, homeseek_geometry::formats::FormatError>) -> String {
    r.expect_err("should be an error").to_string()
}

/// A Z-up house in Matterport's frame: a 4 × 4 m floor (no object), a
/// chair box at (1, 1) and a table box at (3, 3), as (positions, triangles,
/// object id per triangle).
fn z_up_house() -> (Vec<[f32; 3]>, Vec<[u32; 3]>, Vec<i32>) {
    let mut m = TriMesh::new();
    let floor = [
        [0.0, 0.0, 0.0],
        [4.0, 0.0, 0.0],
        [4.0, 4.0, 0.0],
        [0.0, 4.0, 0.0],
    ];
    for p in floor {
        m.push_vertex(Point3::new(p[0], p[1], p[2]), [200; 4]);
    }
    m.push_triangle([0, 1, 2], InstanceId(0));
    m.push_triangle([0, 2, 3], InstanceId(0));
    // Boxes in Z-up: x, y on the floor, z up.
    m.push_cuboid(
        [0.8, 0.8, 0.01],
        [1.2, 1.2, 0.9],
        [150, 90, 40, 255],
        InstanceId(1),
    );
    m.push_cuboid(
        [2.5, 2.6, 0.01],
        [3.5, 3.4, 0.75],
        [120, 80, 60, 255],
        InstanceId(2),
    );
    let ids = m
        .triangle_instances
        .iter()
        .map(|i| i.get() as i32 - 1)
        .collect();
    (
        m.positions.iter().map(|p| [p.x, p.y, p.z]).collect(),
        m.triangles.clone(),
        ids,
    )
}

/// Habitat's `_semantic.ply` layout: binary little-endian, `x y z` floats,
/// `red green blue` uchars, faces `list uchar int vertex_indices` and
/// `int object_id`.
fn semantic_ply(v: &[[f32; 3]], t: &[[u32; 3]], ids: &[i32]) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
         element face {}\nproperty list uchar int vertex_indices\nproperty int object_id\nend_header\n",
        v.len(),
        t.len()
    )
    .into_bytes();
    for p in v {
        for c in p {
            out.extend_from_slice(&c.to_le_bytes());
        }
        out.extend_from_slice(&[10, 20, 30]);
    }
    for (tri, id) in t.iter().zip(ids) {
        out.push(3);
        for i in tri {
            out.extend_from_slice(&(*i as i32).to_le_bytes());
        }
        out.extend_from_slice(&id.to_le_bytes());
    }
    out
}

/// The same mesh in other PLY dialects: ASCII or big-endian, with extra
/// properties and an extra element that must be skipped, quads where two
/// triangles share a plane, doubles for positions.
fn other_ply(v: &[[f32; 3]], t: &[[u32; 3]], ids: &[i32], ascii: bool) -> Vec<u8> {
    let format = if ascii { "ascii" } else { "binary_big_endian" };
    let mut out = format!(
        "ply\r\nformat {format} 1.0\r\ncomment written by hand\r\nelement vertex {}\r\nproperty double x\r\n\
         property double y\r\nproperty double z\r\nproperty float nx\r\nproperty list uchar float junk\r\n\
         element face {}\r\nproperty list uchar uint vertex_indices\r\nproperty short object_id\r\n\
         property int segment_id\r\nelement edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\nend_header\r\n",
        v.len(),
        t.len()
    )
    .into_bytes();
    for p in v {
        if ascii {
            out.extend_from_slice(format!("{} {} {} 0.5 2 1 2\n", p[0], p[1], p[2]).as_bytes());
        } else {
            for c in p {
                out.extend_from_slice(&f64::from(*c).to_be_bytes());
            }
            out.extend_from_slice(&0.5f32.to_be_bytes());
            out.push(2);
            out.extend_from_slice(&1.0f32.to_be_bytes());
            out.extend_from_slice(&2.0f32.to_be_bytes());
        }
    }
    for (tri, id) in t.iter().zip(ids) {
        if ascii {
            out.extend_from_slice(
                format!("3 {} {} {} {id} 77\n", tri[0], tri[1], tri[2]).as_bytes(),
            );
        } else {
            out.push(3);
            for i in tri {
                out.extend_from_slice(&i.to_be_bytes());
            }
            out.extend_from_slice(&(*id as i16).to_be_bytes());
            out.extend_from_slice(&77i32.to_be_bytes());
        }
    }
    if ascii {
        out.extend_from_slice(b"0 1\n");
    } else {
        out.extend_from_slice(&0i32.to_be_bytes());
        out.extend_from_slice(&1i32.to_be_bytes());
    }
    out
}

#[test]
fn ply_dialects_give_the_same_mesh_and_object_ids_become_instances() {
    let (v, t, ids) = z_up_house();
    let lim = LoadLimits::default();
    let a = ply::import_ply(&semantic_ply(&v, &t, &ids), &lim)
        .unwrap()
        .mesh;
    a.validate().unwrap();
    assert_eq!((a.num_vertices(), a.num_triangles()), (v.len(), t.len()));
    assert_eq!(a.colors[0], [10, 20, 30, 255]);
    // Object k is instance k + 1; -1 (no object) is none.
    assert_eq!(a.triangle_instances[0], InstanceId::NONE);
    assert_eq!(a.triangle_instances[2], InstanceId(1));
    assert_eq!(a.triangle_instances[t.len() - 1], InstanceId(2));
    for ascii in [true, false] {
        let b = ply::import_ply(&other_ply(&v, &t, &ids, ascii), &lim)
            .unwrap()
            .mesh;
        assert_eq!(b.positions, a.positions, "ascii {ascii}");
        assert_eq!(b.triangles, a.triangles);
        assert_eq!(b.triangle_instances, a.triangle_instances);
    }
}

#[test]
fn broken_ply_files_are_errors_that_say_why() {
    let (v, t, ids) = z_up_house();
    let lim = LoadLimits::default();
    let good = semantic_ply(&v, &t, &ids);
    let e = err_of(ply::import_ply(b"solid cube\nendsolid\n", &lim));
    assert!(e.contains("end_header"), "{e}");
    let e = err_of(ply::import_ply(&good[..good.len() - 5], &lim));
    assert!(e.contains("ends before its last element"), "{e}");
    let huge = String::from_utf8_lossy(&good).replacen(
        "element vertex 20",
        "element vertex 2000000000",
        1,
    );
    let e = err_of(ply::import_ply(huge.as_bytes(), &lim));
    assert!(e.contains("more than its"), "{e}");
    let text = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n";
    let e = err_of(ply::import_ply(text, &lim));
    assert!(e.contains("face 0 uses vertex 9"), "{e}");
    let e = err_of(ply::import_ply(
        b"ply\nformat binary_middle_endian 1.0\nend_header\n",
        &lim,
    ));
    assert!(e.contains("unknown format"), "{e}");
    let e = err_of(ply::import_ply(
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
        &lim,
    ));
    assert!(e.contains("no x, y and z"), "{e}");
    let small = LoadLimits {
        max_triangles: 3,
        ..LoadLimits::default()
    };
    let e = err_of(ply::import_ply(&good, &small));
    assert!(e.contains("more than 3 triangles"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]
    #[test]
    fn damaged_ply_files_never_panic(
        ascii in any::<bool>(), cut in 0usize..2000,
        flips in prop::collection::vec((0usize..2000, any::<u8>()), 0..6),
    ) {
        let (v, t, ids) = z_up_house();
        let mut bytes = if ascii { other_ply(&v, &t, &ids, true) } else { semantic_ply(&v, &t, &ids) };
        for (at, b) in flips {
            if let Some(x) = bytes.get_mut(at) {
                *x ^= b;
            }
        }
        bytes.truncate(cut);
        let _ = ply::import_ply(&bytes, &LoadLimits::default());
    }
}

/// A `.house` for the mesh above: one level, a kitchen and a bedroom, the
/// chair (mpcat40 3) in the kitchen, the table (mpcat40 5) in the bedroom,
/// and a picture with no faces.
const HOUSE: &str = "ASCII 1.1
H tiny - 0 0 20 16 4 3 3 2 0 1  0 0 0 0 0  0 0 0 4 4 3  0 0 0 0 0
L 0 2 -  2 2 0  0 0 -0.05 4 4 2.9  0 0 0 0 0
R 0 0 0 0 k  1 1 0  0 0 -0.05 2 4 2.9  2.9  0 0 0 0
R 1 0 0 0 b  3 3 0  2 0 -0.05 4 4 2.9  2.9  0 0 0 0
C 0 3 dining#chair 3 chair 0 0 0 0 0
C 1 4 table 5 table 0 0 0 0 0
C 2 9 picture 6 picture 0 0 0 0 0
O 0 0 0  1 1 0.45  1 0 0  0 1 0  0.2 0.2 0.45 0 0 0 0 0 0 0 0
O 1 1 1  3 3 0.375  0.7071068 0.7071068 0  -0.7071068 0.7071068 0  0.5 0.4 0.375 0 0 0 0 0 0 0 0
O 2 1 2  3.9 3 1.5  0 1 0  0 0 1  0.5 0.3 0.02 0 0 0 0 0 0 0 0
E 0 0 1000000 0.5  1 1 0.45  0.8 0.8 0 1.2 1.2 0.9  0 0 0 0 0
";

fn write_house(dir: &std::path::Path, with_glb: bool) -> PathBuf {
    let (v, t, ids) = z_up_house();
    std::fs::write(dir.join("tiny.house"), HOUSE).unwrap();
    std::fs::write(dir.join("tiny_semantic.ply"), semantic_ply(&v, &t, &ids)).unwrap();
    if with_glb {
        // The textured mesh: the same surfaces, each triangle split in
        // two (so no triangle is shared), with a texture, no instance ids.
        let mut m = TriMesh::new();
        let tex = Arc::new(
            Texture::from_rgba8(
                2,
                2,
                vec![
                    [250, 10, 10, 255],
                    [10, 250, 10, 255],
                    [10, 10, 250, 255],
                    [250; 4],
                ],
            )
            .unwrap(),
        );
        let mat = m.push_material(Material::new(tex));
        for tri in &t {
            let [a, b, c] = tri.map(|i| Point3::from(v[i as usize]));
            let mid = Point3::from((a.coords + b.coords) * 0.5);
            let k = m.num_vertices() as u32;
            for p in [a, mid, c, b] {
                m.push_vertex(p, [255; 4]);
            }
            m.push_textured_triangle([k, k + 1, k + 2], InstanceId::NONE, mat);
            m.push_textured_triangle([k + 1, k + 3, k + 2], InstanceId::NONE, mat);
        }
        let scene = Scene {
            name: "tiny".into(),
            mesh: m,
            ..Scene::default()
        };
        std::fs::write(dir.join("tiny.glb"), glb::export_glb(&scene)).unwrap();
    }
    dir.join("tiny.house")
}

#[test]
fn a_matterport_house_loads_with_rooms_objects_and_categories_y_up() {
    let dir = temp_dir("house");
    let house = write_house(&dir, false);
    let s = load_scene(&house, None, &LoadLimits::default()).unwrap();
    s.validate().unwrap();
    assert_eq!(s.name, "tiny");
    assert_eq!(s.levels.len(), 1);
    assert!(
        (s.levels[0].floor_y + 0.05).abs() < 1e-6 && (s.levels[0].ceiling_y - 2.9).abs() < 1e-6
    );
    let cats: Vec<RoomCategory> = s.rooms.iter().map(|r| r.category).collect();
    assert_eq!(cats, vec![RoomCategory::Kitchen, RoomCategory::Bedroom]);
    // (The boxes stand 1 cm above the floor, so no face is shared.)
    // Objects k are instances k + 1, with their mpcat40 categories.
    let o: Vec<(u32, ObjectCategory, Option<u32>)> = s
        .objects
        .iter()
        .map(|o| (o.instance_id.get(), o.category, o.room))
        .collect();
    assert_eq!(
        o,
        vec![
            (1, ObjectCategory::Chair, Some(0)),
            (2, ObjectCategory::Table, Some(1)),
            (3, ObjectCategory::Picture, Some(1)),
        ]
    );
    assert_eq!(
        MP3D_OBJECTNAV.dataset_name(s.objects[0].category),
        Some("chair")
    );
    // Z-up (x, y, z) is Y-up (x, z, -y): the chair's box on the floor at
    // x = 1, z = -1, 0.9 m tall, exactly its 12 triangles.
    let chair = &s.objects[0];
    assert_eq!(chair.triangles.len(), 12);
    assert!(
        (chair.aabb.min - Point3::new(0.8, 0.01, -1.2)).norm() < 1e-5,
        "{:?}",
        chair.aabb
    );
    assert!(
        (chair.aabb.max - Point3::new(1.2, 0.9, -0.8)).norm() < 1e-5,
        "{:?}",
        chair.aabb
    );
    assert!((chair.obb.center - Point3::new(1.0, 0.45, -1.0)).norm() < 1e-5);
    // The table's box is turned 45° about the vertical.
    let table = &s.objects[1];
    let (axis, angle) = table.obb.rotation.axis_angle().unwrap();
    assert!(
        axis.y.abs() > 0.999 && (angle - std::f32::consts::FRAC_PI_4).abs() < 1e-4,
        "{axis:?} {angle}"
    );
    assert!(
        (table.obb.half_extents - homeseek_geometry::Vector3::new(0.5, 0.375, 0.4)).norm() < 1e-5
    );
    // The picture has no faces; its box comes from the .house (vertical
    // axes: the axis-aligned box around it).
    assert!(s.objects[2].triangles.is_empty());
    assert!((s.objects[2].aabb.max.y - 1.8).abs() < 1e-5);
    // Every triangle of an object's range carries its id; the floor none.
    for ob in &s.objects {
        assert!(
            s.mesh.triangle_instances[ob.triangles.clone()]
                .iter()
                .all(|i| *i == ob.instance_id)
        );
    }
    assert_eq!(
        s.mesh
            .triangle_instances
            .iter()
            .filter(|i| **i == InstanceId::NONE)
            .count(),
        2
    );
    // The room lookup works on the Y-up boxes.
    assert_eq!(
        s.room_at(&Point3::new(1.0, 0.5, -1.0)).map(|r| r.category),
        Some(RoomCategory::Kitchen)
    );
}

#[test]
fn the_textured_glb_is_labelled_from_the_semantic_mesh() {
    let dir = temp_dir("glb");
    write_house(&dir, true);
    // The .glb alone finds its .house and semantic mesh.
    let s = load_scene(&dir.join("tiny.glb"), None, &LoadLimits::default()).unwrap();
    s.validate().unwrap();
    assert_eq!(s.mesh.num_triangles(), 2 * 26);
    assert_eq!(s.mesh.materials.len(), 1);
    assert!(
        s.mesh
            .triangle_materials
            .iter()
            .all(|m| *m == MaterialId(0))
    );
    // Each half of a semantic triangle took that triangle's object.
    assert_eq!(s.objects[0].triangles.len(), 24);
    assert_eq!(s.objects[1].triangles.len(), 24);
    let chair = &s.objects[0];
    assert!((chair.aabb.max - Point3::new(1.2, 0.9, -0.8)).norm() < 1e-5);
    // Loading the .house directly gives the same scene.
    let t = load_scene(&dir.join("tiny.house"), None, &LoadLimits::default()).unwrap();
    assert_eq!(t, s);
}

#[test]
fn broken_house_files_are_errors_naming_the_file_and_line() {
    let dir = temp_dir("broken");
    let house = write_house(&dir, false);
    std::fs::write(&house, HOUSE.replace("O 1 1 1  3 3", "O 1 1 1  x 3")).unwrap();
    let e = err_of(load_scene(&house, None, &LoadLimits::default()));
    assert!(
        e.contains("tiny.house") && e.contains("line 10") && e.contains("\"x\""),
        "{e}"
    );
    std::fs::write(&house, "not a house\n").unwrap();
    let e = err_of(load_scene(&house, None, &LoadLimits::default()));
    assert!(e.contains("ASCII 1.1"), "{e}");
    std::fs::write(&house, HOUSE.replace("R 1 0 0 0 b", "R 0 0 0 0 b")).unwrap();
    let e = err_of(load_scene(&house, None, &LoadLimits::default()));
    assert!(e.contains("region 0") && e.contains("twice"), "{e}");
    std::fs::write(&house, HOUSE).unwrap();
    std::fs::remove_file(dir.join("tiny_semantic.ply")).unwrap();
    let e = err_of(load_scene(&house, None, &LoadLimits::default()));
    assert!(
        e.contains("tiny_semantic.ply") && e.contains("cannot read"),
        "{e}"
    );
    assert!(mp3d::parse_house("ASCII 1.1\nO 1 2\n").is_err());
}

#[test]
fn an_imported_house_saves_as_homeseek_files_and_loads_back_equal() {
    let dir = temp_dir("save");
    write_house(&dir, true);
    let s = load_scene(&dir.join("tiny.house"), None, &LoadLimits::default()).unwrap();
    let out = dir.join("out");
    let (glb_path, _) = homeseek_geometry::formats::save_scene(&s, &out).unwrap();
    let back = load_scene(&glb_path, None, &LoadLimits::default()).unwrap();
    assert_eq!(back, s);
}
