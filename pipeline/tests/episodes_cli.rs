//! `homeseek episodes gen` and `homeseek demos gen`, run as a user would.

mod common;
use common::*;

#[test]
fn episodes_then_shortest_path_demos() {
    let dir = temp_dir("episodes");
    let scenes = dir.join("scenes");
    let (s, ds, demos) = (
        scenes.to_str().unwrap().to_string(),
        dir.join("ds").to_str().unwrap().to_string(),
        dir.join("demos").to_str().unwrap().to_string(),
    );
    let (ok, _, err) = homeseek(&["scene", "gen", "--seed", "5", "--count", "2", "--out", &s]);
    assert!(ok, "{err}");
    let (ok, out, err) = homeseek(&[
        "episodes",
        "gen",
        "--task",
        "objectnav",
        "--scenes",
        &s,
        "--split",
        "val",
        "--count",
        "6",
        "--out",
        &ds,
        "--json",
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(summary["episodes"], 12);
    let split = dir.join("ds/val/val.json.gz");
    assert!(split.exists());
    for home in ["home_000005", "home_000006"] {
        assert!(dir.join(format!("ds/val/content/{home}.json.gz")).exists());
    }
    let (ok, out, err) = homeseek(&[
        "demos",
        "gen",
        "--demonstrator",
        "shortest-path",
        "--episodes",
        &ds,
        "--split",
        "val",
        "--scenes",
        &s,
        "--out",
        &demos,
        "--json",
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(summary["episodes"], 12);
    assert_eq!(summary["success_rate"], 1.0);
    assert!(summary["mean_spl"].as_f64().unwrap() > 0.9);
    // The demos file is Habitat's layout with a reference_replay per episode.
    let bytes = std::fs::read(dir.join("demos/val/content/home_000005.json.gz")).unwrap();
    let d = homeseek_tasks::ObjectNavDataset::from_json_gz(&bytes, "demo").unwrap();
    assert_eq!(d.episodes.len(), 6);
    assert!(d.episodes.iter().all(|e| {
        e.reference_replay
            .as_ref()
            .is_some_and(|r| r.len() >= 2 && r.last().unwrap().action == "STOP")
    }));
    assert!(!d.goals_by_category.is_empty());

    // The explorer on the same episodes: longer, less efficient, mostly successful.
    let explored = dir.join("explored").to_str().unwrap().to_string();
    let (ok, out, err) = homeseek(&[
        "demos",
        "gen",
        "--demonstrator",
        "explorer",
        "--episodes",
        &ds,
        "--split",
        "val",
        "--scenes",
        &s,
        "--out",
        &explored,
        "--json",
    ]);
    assert!(ok, "{err}");
    let ex: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(ex["success_rate"].as_f64().unwrap() >= 0.5, "{ex}");
    assert!(ex["mean_steps"].as_f64().unwrap() > summary["mean_steps"].as_f64().unwrap());

    // Replaying them gives the dataset's behaviour as the paper counts the
    // people's: the same success, SPL and length as the demonstrator's own.
    let r = replay_without_divergence(&["--episodes", &explored, "--scenes", &s]);
    let b = &r["behaviour"];
    assert_eq!(b["episodes"], ex["episodes"], "{b}");
    for (ours, theirs) in [
        ("success", "success_rate"),
        ("spl", "mean_spl"),
        ("steps", "mean_steps"),
    ] {
        let (x, y) = (b[ours].as_f64().unwrap(), ex[theirs].as_f64().unwrap());
        assert!((x - y).abs() < 1e-4, "{ours} {x} against {theirs} {y}");
    }
    let occupancy = b["habitat_occupancy_coverage"].as_f64().unwrap();
    let sight = b["habitat_sight_coverage"].as_f64().unwrap();
    assert!(0.0 < occupancy && occupancy < sight && sight <= 1.0, "{b}");
    assert!(b["locobot_hours"].as_f64().unwrap() > 0.0, "{b}");
    let (ok, out, err) = homeseek(&[
        "replay",
        "--episodes",
        &explored,
        "--split",
        "val",
        "--scenes",
        &s,
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains(&format!("{} episodes replayed, 0 diverged", ex["episodes"]))
            && out.contains("occupancy coverage")
            && out.contains("(17.9%)"),
        "{out}"
    );

    // Bad input: a missing scene, a corrupt content file.
    let (ok, _, err) = homeseek(&[
        "demos",
        "gen",
        "--episodes",
        &ds,
        "--split",
        "val",
        "--scenes",
        dir.join("nowhere").to_str().unwrap(),
        "--out",
        &demos,
    ]);
    assert!(
        !ok && err.contains("home_000005.glb") && err.contains("missing"),
        "{err}"
    );
    std::fs::write(
        dir.join("ds/val/content/home_000006.json.gz"),
        [0x1f, 0x8b, 9, 9],
    )
    .unwrap();
    let (ok, _, err) = homeseek(&[
        "demos",
        "gen",
        "--episodes",
        &ds,
        "--split",
        "val",
        "--scenes",
        &s,
        "--out",
        &demos,
    ]);
    assert!(
        !ok && err.contains("home_000006.json.gz") && err.contains("gzip"),
        "{err}"
    );
    let (ok, _, err) = homeseek(&[
        "episodes",
        "gen",
        "--scenes",
        dir.join("nowhere").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("nowhere"), "{err}");
}

#[test]
fn pickplace_episodes_then_demos() {
    let dir = temp_dir("pickplace");
    let s = dir.join("scenes").to_str().unwrap().to_string();
    let ds = dir.join("pp").to_str().unwrap().to_string();
    let demos = dir.join("ppd").to_str().unwrap().to_string();
    let (ok, _, err) = homeseek(&["scene", "gen", "--seed", "3", "--out", &s]);
    assert!(ok, "{err}");
    let (ok, out, err) = homeseek(&[
        "episodes",
        "gen",
        "--task",
        "pickplace",
        "--scenes",
        &s,
        "--split",
        "val",
        "--count",
        "4",
        "--out",
        &ds,
        "--json",
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(summary["task"], "pickplace");
    assert_eq!(summary["episodes"], 4);
    let (ok, out, err) = homeseek(&[
        "demos",
        "gen",
        "--task",
        "pickplace",
        "--episodes",
        &ds,
        "--split",
        "val",
        "--scenes",
        &s,
        "--out",
        &demos,
        "--json",
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(summary["episodes"], 4);
    assert!(
        summary["success_rate"].as_f64().unwrap() >= 0.75,
        "{summary}"
    );
    let bytes = std::fs::read(dir.join("ppd/val/content/home_000003.json.gz")).unwrap();
    let d = homeseek_tasks::PickPlaceDataset::from_json_gz(&bytes, "demos").unwrap();
    assert!(d.episodes.iter().all(|e| e.reference_replay.is_some()));
    // Replaying the demonstrations (physics included) reproduces them.
    let r = replay_without_divergence(&["--pickplace", "--episodes", &demos, "--scenes", &s]);
    // Only successful demonstrations are written, and replayed each one
    // succeeds again, through every phase.
    let b = &r["behaviour"];
    assert_eq!(b["episodes"], r["episodes"], "{b}");
    for measure in ["success", "found", "picked", "reached_receptacle", "placed"] {
        assert_eq!(b[measure].as_f64(), Some(1.0), "{measure}: {b}");
    }
    assert!(b["spl"].as_f64().unwrap() > 0.5, "{b}");
    // Coverage as Habitat-Web counts it comes with them: seen floor, and a
    // trail walked to the object and on to the receptacle.
    for measure in ["habitat_sight_coverage", "habitat_occupancy_coverage"] {
        let v = b[measure].as_f64().unwrap();
        assert!(v > 0.0 && v <= 1.0, "{measure}: {b}");
    }
    let header = std::fs::read(dir.join("pp/val/val.json.gz")).unwrap();
    let h = homeseek_tasks::PickPlaceDataset::from_json_gz(&header, "split").unwrap();
    assert!(
        !h.instruction_vocab["sentences"]
            .as_array()
            .unwrap()
            .is_empty()
    );

    // The new-instructions split's episodes, objects at random places,
    // then the human-like explorer on them.
    let unseen = dir.join("unseen").to_str().unwrap().to_string();
    let (ok, _, err) = homeseek(&[
        "episodes",
        "gen",
        "--task",
        "pickplace",
        "--scenes",
        &s,
        "--split",
        "val",
        "--count",
        "4",
        "--instructions",
        "unseen",
        "--randomize-objects",
        "--out",
        &unseen,
    ]);
    assert!(ok, "{err}");
    let bytes = std::fs::read(dir.join("unseen/val/content/home_000003.json.gz")).unwrap();
    let d = homeseek_tasks::PickPlaceDataset::from_json_gz(&bytes, "unseen").unwrap();
    assert_eq!(d.episodes.len(), 4);
    for e in &d.episodes {
        let k = e.extra["info"]["phrasing"].as_u64().unwrap() as usize;
        assert!(
            homeseek_tasks::held_out_phrasing(k),
            "{}",
            e.instruction.instruction_text
        );
    }
    let explored = dir.join("explored").to_str().unwrap().to_string();
    let (ok, out, err) = homeseek(&[
        "demos",
        "gen",
        "--task",
        "pickplace",
        "--demonstrator",
        "explorer",
        "--episodes",
        &unseen,
        "--split",
        "val",
        "--scenes",
        &s,
        "--out",
        &explored,
        "--json",
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(summary["episodes"], 4, "{summary}");
    replay_without_divergence(&["--pickplace", "--episodes", &explored, "--scenes", &s]);
}

/// `homeseek replay --split val --json` with `args`, which must succeed
/// with no demonstration diverging; its report.
fn replay_without_divergence(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["replay", "--split", "val", "--json"];
    all.extend_from_slice(args);
    let (ok, out, err) = homeseek(&all);
    assert!(ok, "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(r["diverged"], 0, "{r}");
    r
}
