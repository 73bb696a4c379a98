//! Habitat's json.gz layout both ways, and bad input.

use homeseek_geometry::MP3D_OBJECTNAV;
use homeseek_tasks::*;

/// A file written to Habitat's documented schema (reference/habitat.md §3.2),
/// as the MP3D challenge's val_mini holds it: one episode, goals by category,
/// category maps, fields homeseek does not interpret.
const HABITAT_FILE: &str = r#"{
  "episodes": [{
    "episode_id": "2706", "scene_id": "mp3d/x8F5xyUWy9e/x8F5xyUWy9e.glb",
    "start_position": [-6.59814, 1.04611, -2.87544],
    "start_rotation": [0, 0.9828, 0, 0.18469],
    "info": { "geodesic_distance": 7.12287, "euclidean_distance": 6.65629,
              "closest_goal_object_id": 237,
              "navigation_bounds": [[-14.77,-0.15,-10.0],[6.49,8.07,9.26]],
              "best_viewpoint_position": [-6.59814, 1.04611, -2.87544] },
    "goals": [], "start_room": null, "object_category": "towel",
    "shortest_paths": [[{"position": null, "rotation": null, "action": 2}, {"position": null, "rotation": null, "action": null}]],
    "scene_dataset_config": "mp3d.scene_dataset_config.json"
  }],
  "goals_by_category": {
    "x8F5xyUWy9e.glb_towel": [{
      "position": [-0.91688, 0.17111, 1.49826], "radius": null, "object_id": 230,
      "object_name": "0_9_230", "object_category": "towel", "room_id": null, "room_name": null,
      "view_points": [{"agent_state": {"position": [0.19105, 0.04611, 1.79758],
                                       "rotation": [0.0, 0.60794, 0.0, 0.79398]}, "iou": 0.08376}]
    }]
  },
  "category_to_task_category_id": {"chair": 0, "towel": 12},
  "category_to_mp3d_category_id": {"chair": 3, "towel": 20}
}"#;

fn gz(text: &str) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(text.as_bytes()).unwrap();
    e.finish().unwrap()
}

#[test]
fn a_habitat_file_loads_and_resolves_its_goals() {
    let mut d = ObjectNavDataset::from_json_gz(&gz(HABITAT_FILE), "val_mini.json.gz").unwrap();
    assert_eq!(d.homeseek_schema, None);
    assert_eq!(d.episodes.len(), 1);
    d.resolve_goals().unwrap();
    let e = &d.episodes[0];
    assert_eq!(e.goals_key(), "x8F5xyUWy9e.glb_towel");
    assert_eq!(e.goals.len(), 1);
    assert_eq!(e.goals[0].view_points.len(), 1);
    assert_eq!(e.view_points()[0].x, 0.19105);
    let (c, id) = d.category_of(e, &MP3D_OBJECTNAV).unwrap();
    assert_eq!((c.name(), id), ("towel", 12));
    let info = e.info.as_ref().unwrap();
    assert_eq!(info.geodesic_distance, Some(7.12287));
    assert!(info.extra.contains_key("navigation_bounds"));
    assert!(e.extra.contains_key("scene_dataset_config"));
    let (p, _) = e.start().unwrap();
    assert_eq!(p.y, 1.04611);
}

#[test]
fn json_gz_round_trips_with_unknown_fields_kept() {
    let d = ObjectNavDataset::from_json_gz(&gz(HABITAT_FILE), "a").unwrap();
    let bytes = d.to_json_gz();
    assert_eq!(&bytes[..2], &[0x1f, 0x8b], "gzip");
    let back = ObjectNavDataset::from_json_gz(&bytes, "b").unwrap();
    assert_eq!(back, d);
    // Our own files carry the schema version and both maps.
    let ours = ObjectNavDataset::with_categories(&MP3D_OBJECTNAV);
    assert_eq!(ours.homeseek_schema, Some(SCHEMA_VERSION));
    assert_eq!(ours.category_to_task_category_id.len(), 21);
    assert_eq!(
        ours.category_to_mp3d_category_id.as_ref().unwrap()["towel"],
        20
    );
    let back = ObjectNavDataset::from_json_gz(&ours.to_json_gz(), "c").unwrap();
    assert_eq!(back, ours);
}

#[test]
fn malformed_files_and_names_give_errors_that_say_what() {
    let err = ObjectNavDataset::from_json_gz(&[0x1f, 0x8b, 1, 2, 3], "x.json.gz").unwrap_err();
    assert!(
        err.to_string().contains("x.json.gz") && err.to_string().contains("gzip"),
        "{err}"
    );
    let err = ObjectNavDataset::from_json_gz(b"{\"episodes\": 3}", "y.json").unwrap_err();
    assert!(err.to_string().contains("y.json"), "{err}");
    let future = r#"{"homeseek_schema": 99, "episodes": []}"#;
    let err = ObjectNavDataset::from_json_gz(future.as_bytes(), "z").unwrap_err();
    assert!(err.to_string().contains("newer"), "{err}");
    // A missing goals key names the episode and the key.
    let mut d = ObjectNavDataset::from_json_gz(&gz(HABITAT_FILE), "a").unwrap();
    d.goals_by_category.clear();
    let err = d.resolve_goals().unwrap_err();
    assert!(err.to_string().contains("2706") && err.to_string().contains("x8F5xyUWy9e.glb_towel"));
    // An unknown category.
    let mut d = ObjectNavDataset::from_json_gz(&gz(HABITAT_FILE), "a").unwrap();
    d.episodes[0].object_category = "unicorn".into();
    let err = d.category_of(&d.episodes[0], &MP3D_OBJECTNAV).unwrap_err();
    assert!(err.to_string().contains("unicorn"), "{err}");
    // A NaN start.
    let mut e = d.episodes[0].clone();
    e.start_position[1] = f32::NAN;
    assert!(e.start().unwrap_err().to_string().contains("not finite"));
    e.start_position[1] = 0.0;
    e.start_rotation = [0.0; 4];
    assert!(
        e.start()
            .unwrap_err()
            .to_string()
            .contains("not a rotation")
    );
}

#[test]
fn unknown_actions_are_errors_naming_the_valid_ones() {
    let err = TaskKind::ObjectNav.action(7).unwrap_err();
    assert!(
        err.to_string().contains("id 7") && err.to_string().contains("5 LOOK_DOWN"),
        "{err}"
    );
    assert!(TaskKind::ObjectNav.action_by_name("FLY").is_err());
    assert!(TaskKind::ObjectNav.id(Action::GrabRelease).is_err());
    assert_eq!(
        TaskKind::PickPlace.action_by_name("NO_OP").unwrap(),
        Action::NoOp
    );
    for kind in [TaskKind::ObjectNav, TaskKind::PickPlace] {
        for (i, a) in kind.actions().iter().enumerate() {
            assert_eq!(kind.id(*a).unwrap(), i as u32);
            assert_eq!(kind.action(i as u32).unwrap(), *a);
        }
    }
}
