//! HM3D scenes with semantics (`.glb` + `.semantic.glb` + `.semantic.txt`),
//! written here from habitat-sim's description of the files.

use std::sync::Arc;

use homeseek_geometry::formats::{LoadLimits, glb, hm3d, load_scene};
use homeseek_geometry::texture::{Material, Texture};
use homeseek_geometry::{
    HM3D_OBJECTNAV, InstanceId, ObjectCategory, Point3, RoomCategory, Scene, TriMesh,
};

mod common;

fn temp_dir(tag: &str) -> common::Scratch {
    common::temp_dir("hm3d", tag)
}

fn err_of<T: std::fmt::Debug>(r: Result<T, homeseek_geometry::formats::FormatError>) -> String {
    r.expect_err("should be an error").to_string()
}

const TXT: &str = "HM3D Semantic Annotations
1,0A0B0C,\"floor\",0
2,9F6C5A,\"couch\",0
3,2244AA,\"tv\",1
4,77FF00,\"chair, folding\",1
";

/// The semantic mesh in HM3D's Z-up frame: a floor, a couch and a TV, each
/// painted its object's colour; and one triangle of an unknown colour.
fn semantic_mesh() -> TriMesh {
    let mut m = TriMesh::new();
    let floor = [
        [0.0, 0.0, 0.0],
        [6.0, 0.0, 0.0],
        [6.0, 4.0, 0.0],
        [0.0, 4.0, 0.0],
    ];
    for p in floor {
        m.push_vertex(Point3::new(p[0], p[1], p[2]), [0x0a, 0x0b, 0x0c, 255]);
    }
    m.push_triangle([0, 1, 2], InstanceId::NONE);
    m.push_triangle([0, 2, 3], InstanceId::NONE);
    m.push_cuboid(
        [1.0, 1.0, 0.01],
        [2.8, 1.9, 0.8],
        [0x9f, 0x6c, 0x5a, 255],
        InstanceId::NONE,
    );
    m.push_cuboid(
        [4.5, 3.8, 0.9],
        [5.5, 3.9, 1.5],
        [0x22, 0x44, 0xaa, 255],
        InstanceId::NONE,
    );
    let k = m.num_vertices() as u32;
    for p in [[5.0, 0.5, 2.0], [5.5, 0.5, 2.0], [5.0, 1.0, 2.0]] {
        m.push_vertex(Point3::new(p[0], p[1], p[2]), [1, 2, 3, 255]);
    }
    m.push_triangle([k, k + 1, k + 2], InstanceId::NONE);
    m
}

fn write_scene(dir: &std::path::Path, textured: bool) {
    std::fs::write(dir.join("abc.semantic.txt"), TXT).unwrap();
    let sem = semantic_mesh();
    let scene = |mesh: TriMesh| Scene {
        name: "abc".into(),
        mesh,
        ..Scene::default()
    };
    std::fs::write(
        dir.join("abc.semantic.glb"),
        glb::export_glb(&scene(sem.clone())),
    )
    .unwrap();
    if textured {
        // The same surfaces split differently, textured, white vertices.
        let mut m = TriMesh::new();
        let tex = Arc::new(
            Texture::from_rgba8(1, 2, vec![[200, 150, 100, 255], [90, 90, 90, 255]]).unwrap(),
        );
        let mat = m.push_material(Material::new(tex));
        for t in 0..sem.num_triangles() {
            let [a, b, c] = sem.triangle(t);
            let mid = Point3::from((b.coords + c.coords) * 0.5);
            let k = m.num_vertices() as u32;
            for p in [a, b, mid, c] {
                m.push_vertex(p, [255; 4]);
            }
            m.push_textured_triangle([k, k + 1, k + 2], InstanceId::NONE, mat);
            m.push_textured_triangle([k, k + 2, k + 3], InstanceId::NONE, mat);
        }
        std::fs::write(dir.join("abc.glb"), glb::export_glb(&scene(m))).unwrap();
    }
}

#[test]
fn an_hm3d_scene_loads_with_its_objects_regions_and_categories() {
    let dir = temp_dir("plain");
    write_scene(&dir, false);
    let s = load_scene(&dir.join("abc.semantic.txt"), None, &LoadLimits::default()).unwrap();
    s.validate().unwrap();
    // The ids are the file's; the chair has no surface and is left out.
    let o: Vec<(u32, ObjectCategory, Option<u32>)> = s
        .objects
        .iter()
        .map(|o| (o.instance_id.get(), o.category, o.room))
        .collect();
    assert_eq!(
        o,
        vec![
            (1, ObjectCategory::Floor, Some(0)),
            (2, ObjectCategory::Sofa, Some(0)),
            (3, ObjectCategory::TvMonitor, Some(1)),
        ]
    );
    assert_eq!(
        HM3D_OBJECTNAV.dataset_name(ObjectCategory::Sofa),
        Some("sofa")
    );
    assert_eq!(s.objects[1].triangles.len(), 12);
    // Z-up to Y-up: the couch from x 1..2.8, depth y 1..1.9, up 0.01..0.8.
    let couch = &s.objects[1];
    assert!(
        (couch.aabb.min - Point3::new(1.0, 0.01, -1.9)).norm() < 1e-5,
        "{:?}",
        couch.aabb
    );
    assert!(
        (couch.aabb.max - Point3::new(2.8, 0.8, -1.0)).norm() < 1e-5,
        "{:?}",
        couch.aabb
    );
    // Regions are rooms holding their objects.
    assert_eq!(s.rooms.len(), 2);
    assert!(s.rooms.iter().all(|r| r.category == RoomCategory::Other));
    assert!((s.rooms[1].aabb.max.y - 1.5).abs() < 1e-5);
    // The triangle of an unknown colour is no object.
    assert_eq!(
        s.mesh
            .triangle_instances
            .iter()
            .filter(|i| **i == InstanceId::NONE)
            .count(),
        1
    );
    // The semantic .glb names the same scene.
    let t = load_scene(&dir.join("abc.semantic.glb"), None, &LoadLimits::default()).unwrap();
    assert_eq!(t, s);
}

#[test]
fn the_textured_glb_takes_the_semantic_labels() {
    let dir = temp_dir("textured");
    write_scene(&dir, true);
    let s = load_scene(&dir.join("abc.glb"), None, &LoadLimits::default()).unwrap();
    s.validate().unwrap();
    assert_eq!(s.mesh.num_triangles(), 2 * semantic_mesh().num_triangles());
    assert_eq!(s.mesh.materials.len(), 1);
    assert_eq!(s.objects[1].triangles.len(), 24);
    assert_eq!(s.objects[2].category, ObjectCategory::TvMonitor);
    assert_eq!(
        s,
        load_scene(&dir.join("abc.semantic.txt"), None, &LoadLimits::default()).unwrap()
    );
}

#[test]
fn basis_only_scenes_and_broken_annotations_are_errors_that_say_why() {
    let dir = temp_dir("broken");
    write_scene(&dir, false);
    std::fs::write(dir.join("abc.basis.glb"), b"glTF").unwrap();
    let e = err_of(load_scene(
        &dir.join("abc.semantic.txt"),
        None,
        &LoadLimits::default(),
    ));
    assert!(
        e.contains("abc.basis.glb") && e.contains("Basis Universal") && e.contains("glb"),
        "{e}"
    );
    std::fs::remove_file(dir.join("abc.basis.glb")).unwrap();
    for (text, want) in [
        ("nothing\n", "HM3D Semantic Annotations"),
        (
            "HM3D Semantic Annotations\n1,FFFFFF,chair,0\n",
            "line 2: no quoted category",
        ),
        (
            "HM3D Semantic Annotations\nx,FFFFFF,\"chair\",0\n",
            "not an object id",
        ),
        (
            "HM3D Semantic Annotations\n0,FFFFFF,\"chair\",0\n",
            "no object",
        ),
        (
            "HM3D Semantic Annotations\n1,FFFFFF,\"a\",0\n1,000000,\"b\",0\n",
            "listed twice",
        ),
        (
            "HM3D Semantic Annotations\n1,FFFG00,\"chair\",0\n",
            "not an RRGGBB",
        ),
        (
            "HM3D Semantic Annotations\n1,FFFF00,\"chair\",room\n",
            "not a region",
        ),
    ] {
        std::fs::write(dir.join("abc.semantic.txt"), text).unwrap();
        let e = err_of(load_scene(
            &dir.join("abc.semantic.txt"),
            None,
            &LoadLimits::default(),
        ));
        assert!(
            e.contains("abc.semantic.txt") && e.contains(want),
            "{want}: {e}"
        );
    }
    // A category name may hold commas.
    let objects = hm3d::parse_semantic_txt(TXT).unwrap();
    assert_eq!(objects[3].raw_category, "chair, folding");
    assert_eq!(objects[3].region, 1);
    std::fs::write(dir.join("abc.semantic.txt"), TXT).unwrap();
    std::fs::remove_file(dir.join("abc.semantic.glb")).unwrap();
    let e = err_of(load_scene(
        &dir.join("abc.semantic.txt"),
        None,
        &LoadLimits::default(),
    ));
    assert!(
        e.contains("abc.semantic.glb") && e.contains("cannot read"),
        "{e}"
    );
}
