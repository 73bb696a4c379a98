//! `homeseek render`, run as a user would.

mod common;
use common::*;

/// A generated home (seed 3) in a scratch folder: (folder, its .glb).
fn home(tag: &str, rooms: &str) -> (Scratch, std::path::PathBuf) {
    let dir = temp_dir(tag);
    let (ok, _, err) = homeseek(&[
        "scene",
        "gen",
        "--seed",
        "3",
        "--rooms",
        rooms,
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let glb = dir.join("home_000003.glb");
    (dir, glb)
}

#[test]
fn render_writes_every_image_and_bad_input_is_an_error() {
    let (dir, glb) = home("render", "6");
    let out = dir.join("view");
    let (ok, stdout, err) = homeseek(&[
        "render",
        glb.to_str().unwrap(),
        "--pos",
        "0,0,0",
        "--yaw",
        "-30",
        "--width",
        "64",
        "--height",
        "48",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["width"], 64);
    assert!((v["fx"].as_f64().unwrap() - 32.0 / (39.5f64).to_radians().tan()).abs() < 1e-3);
    for f in ["rgb.png", "depth.png", "semantic.png"] {
        assert_eq!(&std::fs::read(out.join(f)).unwrap()[1..4], b"PNG", "{f}");
    }
    // NPY: magic, a header naming dtype and shape, then rows × cols values.
    for (f, descr) in [("depth.npy", "<f4"), ("semantic.npy", "<u4")] {
        let bytes = std::fs::read(out.join(f)).unwrap();
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
        assert!(
            header.contains(&format!("'descr': '{descr}'")) && header.contains("'shape': (48, 64)"),
            "{header}"
        );
        assert_eq!((10 + hlen) % 64, 0);
        assert_eq!(bytes.len() - 10 - hlen, 48 * 64 * 4);
    }
    let depth = std::fs::read(out.join("depth.npy")).unwrap();
    let hlen = u16::from_le_bytes([depth[8], depth[9]]) as usize;
    let values: Vec<f32> = depth[10 + hlen..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert!(values.iter().any(|&d| d > 0.0) && values.iter().all(|d| d.is_finite() && *d >= 0.0));
    // Bad input.
    let (ok, _, err) = homeseek(&[
        "render",
        glb.to_str().unwrap(),
        "--pos",
        "1,2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("--pos"), "{err}");
    let (ok, _, err) = homeseek(&[
        "render",
        glb.to_str().unwrap(),
        "--pos",
        "0,0,0",
        "--hfov",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("field of view"), "{err}");
    let (ok, _, err) = homeseek(&[
        "render",
        glb.to_str().unwrap(),
        "--pos",
        "0,0,0",
        "--width",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("resolution"), "{err}");
}

#[test]
fn gpu_backend_without_an_adapter_falls_back_to_the_cpu() {
    let (dir, glb) = home("render-nogpu", "3");
    let out = dir.join("view");
    // Metal does not exist on this platform: wgpu finds no adapter at all.
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_homeseek"))
        .args([
            "render",
            glb.to_str().unwrap(),
            "--pos",
            "0,0,0",
            "--width",
            "32",
            "--height",
            "24",
        ])
        .args(["--backend", "gpu", "--json", "--out", out.to_str().unwrap()])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr),
    );
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("GPU backend is unavailable") && !stderr.contains("panicked"),
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["backend"], "cpu");
    assert!(
        v["gpu_unavailable"]
            .as_str()
            .unwrap()
            .contains("no GPU adapter"),
        "{v}"
    );
    assert!(out.join("rgb.png").is_file());
}
