//! `homeseek view` over HTTP, without a browser: what it serves, how it
//! answers hostile uploads, and that a dataset's demonstrations it offers
//! replay through the client's session on the very bytes it serves.

mod common;
#[path = "common/webdriver.rs"]
#[allow(dead_code)]
mod webdriver;

use std::io::{BufRead, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};

use common::{homeseek, temp_dir};
use homeseek_client::{Playback, Recording, SceneAssets};
use homeseek_tasks::TaskConfig;
use serde_json::{Value, json};
use webdriver::{http_get, read_response};

struct Server(Child, u16);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn start(args: &[&str]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_homeseek"))
        .arg("view")
        .args(args)
        .args(["--listen", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let port = loop {
        let l = lines.next().expect("the address").unwrap();
        if let Some(r) = l.strip_prefix("open http://127.0.0.1:") {
            break r.trim_end_matches('/').parse().unwrap();
        }
    };
    Server(child, port)
}

fn post(port: u16, path: &str, body: &[u8]) -> (u16, Value) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    )
    .unwrap();
    // The server may refuse before reading a large body; ignore a reset.
    let _ = s.write_all(body);
    let (status, bytes) = read_response(s);
    (
        status,
        serde_json::from_slice(&bytes).unwrap_or(Value::Null),
    )
}

fn get(port: u16, path: &str) -> Vec<u8> {
    let (status, body) = http_get(port, path);
    assert_eq!(status, 200, "{path}");
    body
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn view_serves_the_client_takes_chunks_carefully_and_its_demonstrations_replay() {
    let dir = temp_dir("view");
    let scenes = dir.join("scenes");
    let (ok, _, err) = homeseek(&[
        "scene",
        "gen",
        "--seed",
        "4",
        "--rooms",
        "4",
        "--out",
        p(&scenes),
    ]);
    assert!(ok, "{err}");
    let episodes = dir.join("episodes");
    let demos = dir.join("demos");
    let (ok, _, err) = homeseek(&[
        "episodes",
        "gen",
        "--scenes",
        p(&scenes),
        "--count",
        "3",
        "--out",
        p(&episodes),
    ]);
    assert!(ok, "{err}");
    let (ok, _, err) = homeseek(&[
        "demos",
        "gen",
        "--episodes",
        p(&episodes),
        "--scenes",
        p(&scenes),
        "--out",
        p(&demos),
    ]);
    assert!(ok, "{err}");
    let pp_episodes = dir.join("pp-episodes");
    let pp_demos = dir.join("pp-demos");
    let (ok, _, err) = homeseek(&[
        "episodes",
        "gen",
        "--task",
        "pickplace",
        "--scenes",
        p(&scenes),
        "--count",
        "2",
        "--out",
        p(&pp_episodes),
    ]);
    assert!(ok, "{err}");
    let (ok, _, err) = homeseek(&[
        "demos",
        "gen",
        "--task",
        "pickplace",
        "--episodes",
        p(&pp_episodes),
        "--scenes",
        p(&scenes),
        "--out",
        p(&pp_demos),
    ]);
    assert!(ok, "{err}");
    // The viewer does not look inside the wasm; a stand-in will do here.
    let wasm = dir.join("stand-in.wasm");
    std::fs::write(&wasm, b"\0asm\x01\0\0\0").unwrap();
    let scene = scenes.join("home_000004.glb");
    let server = start(&[
        p(&scene),
        "--episodes",
        p(&demos),
        "--episodes",
        p(&pp_demos),
        "--wasm",
        p(&wasm),
        "--record",
        p(&dir.join("rec")),
    ]);
    let port = server.1;

    // The page, its script and the wasm.
    assert!(
        String::from_utf8(get(port, "/"))
            .unwrap()
            .contains("<canvas id=\"frame\"")
    );
    assert!(
        String::from_utf8(get(port, "/client.js"))
            .unwrap()
            .contains("hs_call")
    );
    assert_eq!(
        get(port, "/homeseek_client.wasm"),
        std::fs::read(&wasm).unwrap()
    );
    let (status, _) = http_get(port, "/../../etc/passwd");
    assert_eq!(status, 404);

    let manifest: Value = serde_json::from_slice(&get(port, "/api/manifest")).unwrap();
    assert_eq!(
        manifest["episodes"]["objectnav"].as_array().unwrap().len(),
        3
    );
    let replays = manifest["replays"].as_array().unwrap();
    assert_eq!(
        manifest["episodes"]["pickplace"].as_array().unwrap().len(),
        2
    );
    assert_eq!(replays.len(), 5, "each demonstration is offered for replay");
    assert_eq!(replays[0]["exact"], false);
    let (status, body) = http_get(port, "/api/episodes/objectnav/9");
    assert_eq!(status, 404, "{}", String::from_utf8_lossy(&body));

    // The demonstrations (ObjectNav's, then Pick-and-Place's with every
    // object's pose) replay through the client's session on the bytes the
    // page is served, every recorded pose as recorded.
    let assets = SceneAssets {
        name: manifest["scene"]["name"].as_str().unwrap().into(),
        glb: get(port, "/data/scene.glb"),
        semantic: get(port, "/data/scene.semantic.json"),
        navmesh: get(port, "/data/scene.hsnav"),
    };
    assert_eq!(
        serde_json::to_value(assets.hashes()).unwrap(),
        manifest["scene"]["hashes"]
    );
    let ctx = assets.context(&TaskConfig::objectnav()).unwrap();
    for i in 0..replays.len() {
        let rec = Recording::from_json(&get(port, &format!("/api/replays/{i}"))).unwrap();
        let n = rec.steps().len();
        let mut play = Playback::new(&ctx, rec, false).unwrap();
        while play.advance().unwrap() {}
        assert_eq!(play.position(), n - 1);
        assert_eq!(
            play.hud().result.unwrap().success,
            1.0,
            "a shortest-path demonstration succeeds"
        );
        let map = play.map();
        assert_eq!(map.rgba.len(), (map.width * map.height * 4) as usize);
    }

    // Uploads: malformed, oversized, forged, out of order, duplicated.
    let (status, v) = post(port, "/api/chunks", b"{not json");
    assert_eq!(status, 400, "{v}");
    assert!(v["error"].as_str().unwrap().contains("not JSON"));
    let big = vec![b' '; homeseek_client::MAX_CHUNK_BYTES + 1];
    let (status, _) = post(port, "/api/chunks", &big);
    assert_eq!(status, 413);
    let h = assets.hashes();
    let episode_id = manifest["episodes"]["objectnav"][0]["id"].as_str().unwrap();
    let chunk = |seq: u32, first: u32, last: bool, x: f32| {
        json!({
            "format": "homeseek.recording.chunk",
            "header": {
                "homeseek_schema": 1, "recording_id": "r-1", "task": "objectnav",
                "episode_id": episode_id, "scene_id": "homeseek/home_000004.glb",
                "scene_sha256": h.scene_sha256, "navmesh_sha256": h.navmesh_sha256,
                "homeseek_version": "0.1.0", "started_ms": 0.0,
            },
            "seq": seq, "first_step": first, "last": last,
            "steps": [{ "action": if first == 0 { "STOP" } else { "MOVE_FORWARD" },
                        "agent_state": { "position": [x, 0.0, 0.0], "rotation": [0.0, 0.0, 0.0, 1.0] } }],
        })
        .to_string()
        .into_bytes()
    };
    let (status, v) = post(port, "/api/chunks", &chunk(0, 0, false, 1.0));
    assert_eq!(status, 200, "{v}");
    let (status, v) = post(port, "/api/chunks", &chunk(0, 0, false, 1.0));
    assert_eq!(
        (status, v["duplicate"].clone()),
        (200, json!(true)),
        "a resent chunk is acknowledged, not stored twice"
    );
    let (status, v) = post(port, "/api/chunks", &chunk(0, 0, false, 2.0));
    assert_eq!(status, 409, "the same number with other content: {v}");
    let mut other = serde_json::from_slice::<Value>(&chunk(1, 1, false, 1.0)).unwrap();
    other["header"]["started_ms"] = json!(5.0);
    let (status, _) = post(port, "/api/chunks", other.to_string().as_bytes());
    assert_eq!(status, 409, "another header under the same recording id");
    let mut forged = serde_json::from_slice::<Value>(&chunk(0, 0, false, 1.0)).unwrap();
    forged["header"]["recording_id"] = json!("../../x");
    let (status, v) = post(port, "/api/chunks", forged.to_string().as_bytes());
    assert_eq!(status, 400, "{v}");
    let mut newer = serde_json::from_slice::<Value>(&chunk(0, 0, false, 1.0)).unwrap();
    newer["header"]["homeseek_schema"] = json!(2);
    let (status, v) = post(port, "/api/chunks", newer.to_string().as_bytes());
    assert!(
        status == 400 && v["error"].as_str().unwrap().contains("newer"),
        "{v}"
    );
    // The last chunk of a forged recording: the poses do not replay, so it is
    // refused by name and nothing is written.
    let (status, v) = post(port, "/api/chunks", &chunk(1, 1, true, 1.0));
    assert_eq!(status, 200, "{v}");
    assert!(v["rejected"].as_str().unwrap().contains("step 0"), "{v}");
    assert!(!dir.join("rec/r-1.json").exists());
    drop(server);

    // A scene that is not a scene file, and a missing wasm: errors naming them.
    let (ok, _, err) = homeseek(&["view", p(&dir.join("scenes")), "--wasm", p(&wasm)]);
    assert!(!ok && err.contains(".glb"), "{err}");
    let (ok, _, err) = homeseek(&["view", p(&scene), "--wasm", p(&dir.join("none.wasm"))]);
    assert!(
        !ok && err.contains("none.wasm") && err.contains("wasm32-unknown-unknown"),
        "{err}"
    );
}
