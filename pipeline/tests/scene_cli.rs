//! The `homeseek scene` commands, run as a user would.

mod common;
use common::*;

#[test]
fn gen_then_info_agree() {
    let dir = temp_dir("gen");
    let d = dir.to_str().unwrap();
    let (ok, out, err) = homeseek(&[
        "scene", "gen", "--seed", "3", "--count", "2", "--rooms", "4-9", "--out", d, "--json",
    ]);
    assert!(ok, "{err}");
    let homes: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(homes.as_array().unwrap().len(), 2);
    let first = &homes[0];
    assert_eq!(first["name"], "home_000003");
    let glb = dir.join("home_000003.glb");
    assert!(
        glb.exists()
            && dir.join("home_000003.semantic.json").exists()
            && dir.join("home_000004.glb").exists()
    );
    // Rooms follow the range deterministically: 4 + seed % 6.
    let rooms: u64 = first["rooms"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(rooms, 7, "seed 3 in 4-9 gives 4 + 3 % 6 rooms");
    let (ok, out, err) = homeseek(&["scene", "info", glb.to_str().unwrap(), "--json"]);
    assert!(ok, "{err}");
    let info: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "triangles",
        "vertices",
        "rooms",
        "objects",
        "pickable",
        "receptacles",
    ] {
        assert_eq!(info[k], first[k], "{k}");
    }
    assert!(info["objects"]["wall"].as_u64().unwrap() > 4);
    // Text output names the counts too.
    let (ok, out, _) = homeseek(&["scene", "info", glb.to_str().unwrap()]);
    assert!(ok && out.contains("triangles") && out.contains("rooms") && out.contains("wall"));
}

#[test]
fn import_converts_obj_with_its_sidecar() {
    let dir = temp_dir("import");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("box.obj"),
        "o crate\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("box.semantic.json"),
        r#"{"format": "homeseek.semantic", "version": 1, "name": "box", "levels": [{"index": 0, "floor_y": 0, "ceiling_y": 2}],
            "objects": [{"instance_id": 5, "category": "box", "aabb": {"min": [0,0,0], "max": [1,1,0]},
            "obb": {"center": [0.5,0.5,0], "half_extents": [0.5,0.5,0], "rotation": [0,0,0,1]}, "pickable": true, "node": "crate"}]}"#,
    )
    .unwrap();
    let out_dir = dir.join("out");
    let (ok, out, err) = homeseek(&[
        "scene",
        "import",
        dir.join("box.obj").to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["objects"]["box"], 1);
    assert_eq!(v["pickable"], 1);
    let (ok, out, _) = homeseek(&[
        "scene",
        "info",
        out_dir.join("box.glb").to_str().unwrap(),
        "--json",
    ]);
    assert!(ok);
    assert_eq!(
        serde_json::from_str::<serde_json::Value>(&out).unwrap()["objects"]["box"],
        1
    );
}

#[test]
fn a_textured_obj_imports_with_its_texture_and_renders() {
    use homeseek_geometry::texture::Texture;
    let dir = temp_dir("textured");
    std::fs::create_dir_all(dir.join("maps")).unwrap();
    // A floor quad with a red and blue image, and its material library.
    std::fs::write(
        dir.join("floor.obj"),
        "mtllib floor.mtl\no floor\nv -2 0 2\nv 2 0 2\nv 2 0 -2\nv -2 0 -2\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl tiles\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("floor.mtl"),
        "newmtl tiles\nKd 1 1 1\nmap_Kd maps/tiles.png\n",
    )
    .unwrap();
    let texels = (0..16u32)
        .map(|i| {
            if i % 2 == 0 {
                [220, 30, 30, 255]
            } else {
                [30, 30, 220, 255]
            }
        })
        .collect();
    let png =
        homeseek_geometry::formats::image::encode_png(&Texture::from_rgba8(4, 4, texels).unwrap());
    std::fs::write(dir.join("maps/tiles.png"), png).unwrap();
    let out_dir = dir.join("out");
    let (ok, _, err) = homeseek(&[
        "scene",
        "import",
        dir.join("floor.obj").to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    // The imported GLB carries the texture: info counts it.
    let glb = out_dir.join("floor.glb");
    let (ok, out, err) = homeseek(&["scene", "info", glb.to_str().unwrap(), "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["textures"]["images"], 1);
    assert_eq!(v["textures"]["materials"], 1);
    assert_eq!(v["textures"]["textured_triangles"], 2);
    assert_eq!(v["textures"]["bytes"], 4 * (16 + 4 + 1));
    let (ok, out, _) = homeseek(&["scene", "info", glb.to_str().unwrap()]);
    assert!(
        ok && out.contains("1 images for 1 materials on 2 triangles"),
        "{out}"
    );
    // Looking down at it, the render shows both colours of the texture.
    let shots = dir.join("shots");
    let (ok, _, err) = homeseek(&[
        "render",
        glb.to_str().unwrap(),
        "--pos",
        "0,0.2,0",
        "--tilt",
        "-89",
        "--width",
        "32",
        "--height",
        "32",
        "--out",
        shots.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let rgb = shots.join("rgb.png");
    let decoded = homeseek_geometry::formats::image::decode_texture(
        &std::fs::read(&rgb).unwrap(),
        "rgb",
        &homeseek_geometry::formats::LoadLimits::default(),
    )
    .unwrap();
    let px = &decoded.levels()[0].texels;
    assert!(px.iter().any(|p| p[0] > 2 * p[2].max(1)), "reddish pixels");
    assert!(px.iter().any(|p| p[2] > 2 * p[0].max(1)), "bluish pixels");
}

#[test]
fn a_habitat_scene_dataset_config_lists_and_loads_its_scenes() {
    let dir = temp_dir("dataset");
    std::fs::create_dir_all(dir.join("val/00800-TEEsavR23oF")).unwrap();
    let (ok, _, err) = homeseek(&[
        "scene",
        "gen",
        "--seed",
        "1",
        "--rooms",
        "3",
        "--out",
        dir.join("gen").to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    // A bare stage (no sidecar), as a dataset ships it.
    std::fs::copy(
        dir.join("gen/home_000001.glb"),
        dir.join("val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb"),
    )
    .unwrap();
    let config = dir.join("hm3d.scene_dataset_config.json");
    std::fs::write(
        &config,
        r#"{"stages": {"default_attributes": {"up": [0, 1, 0]}, "paths": {".glb": ["val/*/*.basis.glb"]}}}"#,
    )
    .unwrap();
    let c = config.to_str().unwrap();
    let (ok, out, err) = homeseek(&["scene", "info", c, "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["scenes"][0]["id"], "TEEsavR23oF");
    assert_eq!(v["scenes"].as_array().unwrap().len(), 1);
    let (ok, out, err) = homeseek(&["scene", "info", c, "--scene", "TEEsavR23oF", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["name"], "TEEsavR23oF");
    assert!(v["triangles"].as_u64().unwrap() > 100);
    let (ok, _, err) = homeseek(&[
        "scene",
        "import",
        c,
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("--scene"), "{err}");
}

#[test]
fn bad_input_is_a_clear_error() {
    let (ok, _, err) = homeseek(&["scene", "gen", "--rooms", "2", "--out", "/tmp/unused"]);
    assert!(!ok && err.contains("rooms must lie in 3-12"), "{err}");
    let (ok, _, err) = homeseek(&["scene", "gen", "--clutter", "7", "--out", "/tmp/unused"]);
    assert!(!ok && err.contains("clutter must be 0 to 1"), "{err}");
    let (ok, _, err) = homeseek(&["scene", "info", "/nonexistent/house.glb"]);
    assert!(
        !ok && err.contains("/nonexistent/house.glb") && err.contains("cannot read"),
        "{err}"
    );
    let dir = temp_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("broken.glb");
    std::fs::write(&f, b"glTF\x02\0\0\0garbage").unwrap();
    let (ok, _, err) = homeseek(&["scene", "info", f.to_str().unwrap()]);
    assert!(
        !ok && err.contains("broken.glb") && err.contains("not a valid glTF"),
        "{err}"
    );
}

#[test]
fn a_closed_pipe_ends_the_program_quietly() {
    // `homeseek scene gen ... --json | head -0`: the reader is gone before
    // the first line is written.
    let dir = temp_dir("pipe");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_homeseek"))
        .args(["scene", "gen", "--rooms", "3", "--out"])
        .arg(&dir)
        .arg("--json")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "status {:?}, stderr {err}",
        out.status
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// `scene gen --furniture sweethome3d` with Debian's catalogues (CI installs
/// them; elsewhere this skips loudly), and without them.
#[test]
fn gen_with_real_furniture_credits_every_model() {
    let dir = temp_dir("furnished");
    let d = dir.to_str().unwrap();
    let (ok, _, err) = homeseek(&[
        "scene",
        "gen",
        "--furniture",
        "sweethome3d",
        "--furniture-dir",
        "/no/such/dir",
        "--out",
        d,
    ]);
    assert!(
        !ok && err.contains("apt-get install sweethome3d-furniture"),
        "{err}"
    );
    if !sweethome3d_installed("the furnished half of gen_with_real_furniture_credits_every_model") {
        return;
    }
    let (ok, out, err) = homeseek(&[
        "scene",
        "gen",
        "--furniture",
        "sweethome3d",
        "--seed",
        "4",
        "--rooms",
        "6",
        "--out",
        d,
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains("Sweet Home 3D models from 5 catalogues"),
        "{out}"
    );
    assert!(out.contains("third-party models"), "{out}");
    let sidecar: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("home_000004_furnished.semantic.json")).unwrap(),
    )
    .unwrap();
    let credits = sidecar["credits"].as_array().unwrap();
    assert!(!credits.is_empty());
    for c in credits {
        for k in ["model", "name", "creator", "license", "source"] {
            assert!(!c[k].as_str().unwrap().is_empty(), "{k} of {c}");
        }
        assert!(!c["instances"].as_array().unwrap().is_empty());
    }
    // The saved home loads back with its credits and textures.
    let glb = dir.join("home_000004_furnished.glb");
    let (ok, out, err) = homeseek(&["scene", "info", glb.to_str().unwrap(), "--json"]);
    assert!(ok, "{err}");
    let info: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(info["credits"].as_array().unwrap().len(), credits.len());
    assert!(info["textures"]["materials"].as_u64().unwrap() > 0);

    // The mostly textured models alone: the same seed's home is textured
    // on a larger share of its triangles.
    let share = |info: &serde_json::Value| {
        info["textures"]["textured_triangles"].as_f64().unwrap()
            / info["triangles"].as_f64().unwrap()
    };
    let (ok, out, err) = homeseek(&[
        "scene",
        "gen",
        "--furniture",
        "sweethome3d-textured",
        "--seed",
        "4",
        "--rooms",
        "6",
        "--out",
        d,
        "--json",
    ]);
    assert!(ok, "{err}");
    let textured: serde_json::Value = serde_json::from_str(&out).unwrap();
    let textured = &textured[0];
    assert!(
        share(textured) > share(&info) && share(textured) > 0.5,
        "{} against {}",
        share(textured),
        share(&info)
    );
}
