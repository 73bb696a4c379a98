//! Habitat's scene dataset configs: finding stages by their patterns and
//! loading them in homeseek's frame.

use std::path::PathBuf;

use homeseek_geometry::formats::scene_dataset::{SceneDataset, scene_id};
use homeseek_geometry::formats::{LoadLimits, glb};
use homeseek_geometry::{InstanceId, Point3, Scene, TriMesh};

mod common;

fn temp_dir(tag: &str) -> common::Scratch {
    common::temp_dir("dataset", tag)
}

/// A one-triangle stage whose top corner is 1 m up in a Z-up frame.
fn stage() -> Vec<u8> {
    let mut m = TriMesh::new();
    for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]] {
        m.push_vertex(Point3::new(p[0], p[1], p[2]), [200; 4]);
    }
    m.push_triangle([0, 1, 2], InstanceId::NONE);
    glb::export_glb(&Scene {
        name: String::new(),
        mesh: m,
        ..Scene::default()
    })
}

fn dataset(dir: &std::path::Path, config: &str) -> PathBuf {
    for (d, f) in [
        ("00800-TEEsavR23oF", "TEEsavR23oF.basis.glb"),
        ("00801-HaxA7YrQdEC", "HaxA7YrQdEC.basis.glb"),
    ] {
        std::fs::create_dir_all(dir.join("val").join(d)).unwrap();
        std::fs::write(dir.join("val").join(d).join(f), stage()).unwrap();
    }
    // Files the patterns must not pick up.
    std::fs::write(
        dir.join("val/00800-TEEsavR23oF/TEEsavR23oF.basis.navmesh"),
        b"x",
    )
    .unwrap();
    std::fs::write(dir.join("val/notes.glb"), stage()).unwrap();
    let p = dir.join("hm3d.scene_dataset_config.json");
    std::fs::write(&p, config).unwrap();
    p
}

const CONFIG: &str = r#"{
  "stages": {
    "default_attributes": {"up": [0, 0, 1], "front": [0, 1, 0], "origin": [0, 0, 0]},
    "paths": {".json": ["val/*"], ".glb": ["val/*/*.basis.glb", "./val/0080?-TEEsavR23oF/*.basis.glb"]}
  },
  "objects": {}
}"#;

#[test]
fn stages_are_found_by_their_patterns_and_loaded_y_up() {
    let dir = temp_dir("find");
    let d = SceneDataset::load(&dataset(&dir, CONFIG), &LoadLimits::default()).unwrap();
    assert!(d.z_up());
    assert_eq!(d.front, [0.0, 1.0, 0.0]);
    let ids: Vec<String> = d.stages.iter().map(|p| scene_id(p)).collect();
    // Sorted by path; both patterns name the first scene, listed once.
    assert_eq!(ids, ["TEEsavR23oF", "HaxA7YrQdEC"]);
    assert!(
        d.stage("HaxA7YrQdEC")
            .unwrap()
            .ends_with("00801-HaxA7YrQdEC/HaxA7YrQdEC.basis.glb")
    );
    // The stage is Z-up: its corner at z = 1 is 1 m up in homeseek's frame.
    let s = d.load_scene("TEEsavR23oF", &LoadLimits::default()).unwrap();
    assert_eq!(s.name, "TEEsavR23oF");
    let top = s
        .mesh
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f32::MIN, f32::max);
    assert_eq!(top, 1.0);
    let e = d
        .load_scene("nope", &LoadLimits::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("names no scene \"nope\" (2 scenes)"), "{e}");
    // Without an `up`, Habitat's default (Y-up) leaves the stage as it is.
    let yup = temp_dir("yup");
    let y = SceneDataset::load(
        &dataset(&yup, r#"{"stages": {"paths": {".glb": ["val/*/*.glb"]}}}"#),
        &LoadLimits::default(),
    )
    .unwrap();
    assert!(!y.z_up());
    let s = y.load_scene("HaxA7YrQdEC", &LoadLimits::default()).unwrap();
    assert_eq!(
        s.mesh
            .positions
            .iter()
            .map(|p| p.y)
            .fold(f32::MIN, f32::max),
        0.0
    );
}

#[test]
fn bad_configs_are_errors_that_say_why() {
    let dir = temp_dir("bad");
    for (config, want) in [
        ("{not json", "not a JSON scene dataset config"),
        (
            r#"{"stages": {"default_attributes": {"up": [0, 1]}}}"#,
            "up is not three numbers",
        ),
        (
            r#"{"stages": {"paths": {".glb": "val/*.glb"}}}"#,
            "is not a list",
        ),
        (
            r#"{"stages": {"paths": {".glb": ["../../etc/*"]}}}"#,
            "only paths inside",
        ),
        (
            r#"{"stages": {"paths": {".glb": ["/etc/*"]}}}"#,
            "only paths inside",
        ),
    ] {
        let e = SceneDataset::load(&dataset(&dir, config), &LoadLimits::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("hm3d.scene_dataset_config.json") && e.contains(want),
            "{want}: {e}"
        );
    }
}
