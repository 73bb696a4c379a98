//! `homeseek navmesh` and `homeseek nav`, run as a user would.

mod common;
use common::*;

use std::path::PathBuf;

fn scene(tag: &str) -> (Scratch, PathBuf) {
    let d = temp_dir(&format!("nav-{tag}"));
    let (ok, _, err) = homeseek(&[
        "scene",
        "gen",
        "--seed",
        "2",
        "--rooms",
        "5",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let glb = d.join("home_000002.glb");
    (d, glb)
}

#[test]
fn build_save_query_and_export() {
    let (dir, glb) = scene("build");
    let nav = dir.join("home.hsnav");
    let (ok, out, err) = homeseek(&[
        "navmesh",
        "build",
        glb.to_str().unwrap(),
        "--preset",
        "objectnav",
        "--out",
        nav.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(report["polygons"].as_u64().unwrap() > 10);
    assert!(report["islands"][0]["area"].as_f64().unwrap() > 10.0);
    // A query on the saved navmesh and on the scene give the same path.
    let q = |src: &str| {
        let (ok, out, err) = homeseek(&[
            "nav", "path", src, "--from", "-1,0,-1", "--to", "1,0,1", "--json",
        ]);
        assert!(ok, "{err}");
        serde_json::from_str::<serde_json::Value>(&out).unwrap()
    };
    let (a, b) = (q(nav.to_str().unwrap()), q(glb.to_str().unwrap()));
    assert_eq!(a["length"], b["length"]);
    // Habitat's format: written with a .navmesh name, read back by the
    // same commands, the same path.
    let habitat = dir.join("home.navmesh");
    let (ok, _, err) = homeseek(&[
        "navmesh",
        "build",
        glb.to_str().unwrap(),
        "--out",
        habitat.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert_eq!(&std::fs::read(&habitat).unwrap()[..4], b"TESM"); // 'MSET' little-endian
    let c = q(habitat.to_str().unwrap());
    let (la, lc) = (a["length"].as_f64().unwrap(), c["length"].as_f64().unwrap());
    assert!((la - lc).abs() < 1e-4, "{la} vs {lc}");
    // Batch queries: one answer per query, null where there is no path.
    let queries = dir.join("q.json");
    std::fs::write(
        &queries,
        r#"[{"from": [-1, 0, -1], "to": [1, 0, 1]}, {"from": [0, 0, 0], "to": [500, 0, 500]}]"#,
    )
    .unwrap();
    let (ok, out, err) = homeseek(&[
        "nav",
        "path",
        nav.to_str().unwrap(),
        "--queries",
        queries.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 2);
    assert_eq!(v[1]["length"], serde_json::Value::Null);
    // OBJ export.
    let obj = dir.join("nav.obj");
    let (ok, _, err) = homeseek(&[
        "navmesh",
        "export-obj",
        nav.to_str().unwrap(),
        "--out",
        obj.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        std::fs::read_to_string(&obj)
            .unwrap()
            .lines()
            .any(|l| l.starts_with("f "))
    );
}

#[test]
fn a_broken_habitat_navmesh_is_a_clear_error() {
    let dir = temp_dir("broken-detour");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("scene.navmesh");
    std::fs::write(&f, b"TESM\x01\0\0\0\x01\0\0\0").unwrap();
    let (ok, _, err) = homeseek(&[
        "nav",
        "path",
        f.to_str().unwrap(),
        "--from",
        "0,0,0",
        "--to",
        "1,0,1",
    ]);
    assert!(
        !ok && err.contains("scene.navmesh") && err.contains("truncated"),
        "{err}"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let (dir, glb) = scene("bad");
    let (ok, _, err) = homeseek(&[
        "nav",
        "path",
        glb.to_str().unwrap(),
        "--from",
        "1,2",
        "--to",
        "0,0,0",
    ]);
    assert!(!ok && err.contains("--from \"1,2\""), "{err}");
    let (ok, _, err) = homeseek(&[
        "nav",
        "path",
        glb.to_str().unwrap(),
        "--from",
        "nan,0,0",
        "--to",
        "0,0,0",
    ]);
    assert!(!ok && err.contains("finite"), "{err}");
    let broken = dir.join("broken.hsnav");
    std::fs::write(&broken, b"HSNAVMSH\x01\0\0\0trunc").unwrap();
    let (ok, _, err) = homeseek(&[
        "nav",
        "path",
        broken.to_str().unwrap(),
        "--from",
        "0,0,0",
        "--to",
        "1,0,1",
    ]);
    assert!(
        !ok && err.contains("broken.hsnav") && err.contains("corrupt navmesh"),
        "{err}"
    );
    let (ok, _, err) = homeseek(&["navmesh", "build", "/nonexistent/x.glb"]);
    assert!(!ok && err.contains("/nonexistent/x.glb"), "{err}");
}
