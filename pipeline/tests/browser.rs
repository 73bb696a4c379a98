//! The browser client in a real browser: Debian's headless Chromium driven
//! through chromedriver plays an ObjectNav episode by key presses to a
//! successful Submit and a Pick-and-Place episode through a grab and a
//! release, against `homeseek view`; both recordings are then replayed
//! natively (`homeseek replay --recording`) bit for bit, replay mode shows
//! the map, and bad input shows a message on the page.
//!
//! Needs `chromium`, `chromium-driver` and the client's wasm (`cargo build
//! --release -p homeseek-client --target wasm32-unknown-unknown`); without
//! them it says loudly that it skipped, and under `CI=true` it fails.
//! With `HOMESEEK_SCREENSHOTS=DIR` it saves the docs' screenshots there.

mod common;
#[path = "common/webdriver.rs"]
mod webdriver;

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::{homeseek, temp_dir};
use homeseek_client::EpisodeSpec;
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_tasks::{
    Action, ObjectNavEnv, PickPlaceEnv, SceneContext, TaskConfig, TaskKind,
    pickplace_shortest_path_demo, shortest_path_demo,
};
use serde_json::{Value, json};
use webdriver::{Browser, http_get, key};

/// `homeseek view`, killed on drop.
struct Server {
    child: Child,
    port: u16,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn view(scene: &Path, record: &Path, wasm: &Path) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_homeseek"))
        .arg("view")
        .arg(scene)
        .args(["--listen", "127.0.0.1:0", "--count", "8", "--record"])
        .arg(record)
        .arg("--wasm")
        .arg(wasm)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let out = child.stdout.take().unwrap();
    let mut lines = std::io::BufReader::new(out).lines();
    let port = loop {
        let line = lines
            .next()
            .expect("homeseek view printed its address")
            .unwrap();
        if let Some(rest) = line.strip_prefix("open http://127.0.0.1:") {
            break rest.trim_end_matches('/').parse().unwrap();
        }
    };
    Server { child, port }
}

fn get_json(port: u16, path: &str) -> Value {
    let (status, body) = http_get(port, path);
    assert_eq!(status, 200, "{path}: {}", String::from_utf8_lossy(&body));
    serde_json::from_slice(&body).unwrap()
}

/// Presses the keys of `actions` one by one, each after the page has
/// taken the one before.
fn press_all(b: &Browser, actions: &[Action], mut on_step: impl FnMut(usize, Action)) {
    let start = b
        .eval("return window.homeseek.actions ?? 0", json!([]))
        .as_u64()
        .unwrap();
    for (k, &a) in actions.iter().enumerate() {
        b.tap(key(a));
        let want = start + k as u64 + 1;
        b.wait_for(
            &format!("action {k} ({a:?}) to be taken"),
            &format!("return (window.homeseek.actions ?? 0) >= {want}"),
            Duration::from_secs(20),
        );
        on_step(k, a);
    }
}

fn submit(b: &Browser) -> String {
    b.click("#submit");
    b.wait_for(
        "the confirmation",
        "return !document.getElementById('confirm').hidden",
        Duration::from_secs(5),
    );
    b.click("#confirm-yes");
    b.wait_for(
        "the recording to be saved",
        "return window.homeseek.saved",
        Duration::from_secs(60),
    )
    .as_str()
    .unwrap()
    .to_string()
}

fn open(b: &Browser, url: &str) {
    b.goto(url);
    b.wait_for(
        "the page to be ready",
        "return window.homeseek && window.homeseek.state === 'ready'",
        Duration::from_secs(60),
    );
    b.eval("document.getElementById('help').hidden = true", json!([]));
}

/// Distinct colours in a canvas, sampled (a blank one has one; a flat-shaded
/// procedural home's view has a dozen or more).
fn colours(b: &Browser, canvas: &str) -> u64 {
    b.eval(
        "const c = document.getElementById(arguments[0]); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; \
         const s = new Set(); for (let i = 0; i < d.length; i += 4 * 7) s.add((d[i] << 16) | (d[i+1] << 8) | d[i+2]); return s.size;",
        json!([canvas]),
    )
    .as_u64()
    .unwrap()
}

fn shoot(b: &Browser, name: &str) {
    if let Ok(dir) = std::env::var("HOMESEEK_SCREENSHOTS") {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(PathBuf::from(dir).join(name), b.screenshot()).unwrap();
    }
}

fn replay_natively(recording: &Path, scenes: &Path) -> Value {
    let (ok, out, err) = homeseek(&[
        "replay",
        "--recording",
        recording.to_str().unwrap(),
        "--scenes",
        scenes.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "homeseek replay: {err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    v["recordings"][0].clone()
}

#[test]
fn the_browser_client_plays_both_tasks_and_every_recording_replays_natively_bit_for_bit() {
    let (chromium, driver, wasm) = match webdriver::prerequisites(env!("CARGO_BIN_EXE_homeseek")) {
        Ok(p) => p,
        Err(why) => return webdriver::skip("the browser client test", &why),
    };
    let dir = temp_dir("browser");
    let scenes = dir.join("scenes");
    let (ok, _, err) = homeseek(&[
        "scene",
        "gen",
        "--seed",
        "3",
        "--rooms",
        "5",
        "--out",
        scenes.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let scene_file = scenes.join("home_000003.glb");
    let record = dir.join("recordings");
    let server = view(&scene_file, &record, &wasm);
    let port = server.port;

    // The plans: the demonstrators' actions on the episodes the server
    // offers, computed natively.
    let scene = load_scene(&scene_file, None, &LoadLimits::default()).unwrap();
    let mut blind = TaskConfig::objectnav();
    blind.sensor.rgb = false;
    blind.sensor.depth = false;
    let ctx = SceneContext::new(scene, &blind).unwrap();
    let manifest = get_json(port, "/api/manifest");
    let episodes = |task: &str| -> Vec<EpisodeSpec> {
        (0..manifest["episodes"][task].as_array().unwrap().len())
            .map(|i| {
                serde_json::from_value(get_json(port, &format!("/api/episodes/{task}/{i}")))
                    .unwrap()
            })
            .collect()
    };
    let mut on_env = ObjectNavEnv::new(&ctx, blind.clone()).unwrap();
    let (on_index, on_plan) = episodes("objectnav")
        .iter()
        .enumerate()
        .find_map(|(i, e)| {
            let EpisodeSpec::ObjectNav(e) = e else {
                return None;
            };
            let d = shortest_path_demo(&mut on_env, e).ok()?;
            let steps = d.episode.reference_replay?;
            (d.metrics.success == 1.0 && (8..80).contains(&steps.len())).then(|| {
                let plan: Vec<Action> = steps[1..]
                    .iter()
                    .map(|s| TaskKind::ObjectNav.action_by_name(&s.action).unwrap())
                    .collect();
                (i, plan)
            })
        })
        .expect("a short successful ObjectNav demonstration");
    let mut pp_config = TaskConfig::pickplace();
    pp_config.sensor.rgb = false;
    pp_config.sensor.depth = false;
    let mut pp_env = PickPlaceEnv::new(&ctx, pp_config).unwrap();
    let (pp_index, pp_plan) = episodes("pickplace")
        .iter()
        .enumerate()
        .filter_map(|(i, e)| {
            let EpisodeSpec::PickPlace(e) = e else {
                return None;
            };
            let d = pickplace_shortest_path_demo(&mut pp_env, e).ok()?;
            let steps = d.episode.reference_replay?;
            (d.metrics.success == 1.0).then(|| {
                let plan: Vec<Action> = steps[1..]
                    .iter()
                    .map(|s| TaskKind::PickPlace.action_by_name(&s.action).unwrap())
                    .collect();
                (i, plan)
            })
        })
        .min_by_key(|(_, p)| p.len())
        .expect("a successful Pick-and-Place demonstration");

    let b = Browser::launch(&chromium, &driver, 1000, 760);
    let base = format!("http://127.0.0.1:{port}/");

    // ObjectNav by key presses to a successful Submit.
    open(&b, &format!("{base}?task=objectnav&episode={on_index}"));
    let n = colours(&b, "frame");
    if n < 5 {
        let shot = dir.join("blank.png");
        std::fs::write(&shot, b.screenshot()).unwrap();
        let state = b.eval("return JSON.stringify(window.homeseek)", json!([]));
        panic!(
            "the first frame is blank ({n} colours; {state}; see {})",
            shot.display()
        );
    }
    let keys: Vec<Action> = on_plan
        .iter()
        .copied()
        .filter(|&a| a != Action::Stop)
        .collect();
    let half = keys.len() / 2;
    press_all(&b, &keys, |k, _| {
        if k == half {
            shoot(&b, "objectnav.png");
        }
    });
    let on_id = submit(&b);
    let hud = b.eval("return window.homeseek.hud", json!([]));
    assert_eq!(hud["result"]["success"], 1.0, "{hud}");
    let on_file = record.join(format!("{on_id}.json"));
    let r = replay_natively(&on_file, &scenes);
    assert_eq!(r["bit_exact"], true);
    assert_eq!(r["success"], 1.0);
    assert_eq!(
        r["steps"].as_u64().unwrap() as usize,
        keys.len() + 2,
        "start, every key, STOP"
    );

    // Pick-and-Place through a grab and a release; NO_OPs are the page's own
    // (physics settling), STOP is Submit.
    open(&b, &format!("{base}?task=pickplace&episode={pp_index}"));
    let keys: Vec<Action> = pp_plan
        .iter()
        .copied()
        .filter(|&a| a != Action::Stop && a != Action::NoOp)
        .collect();
    let grab = keys.iter().position(|&a| a == Action::GrabRelease).unwrap();
    press_all(&b, &keys, |k, _| {
        if k == grab + 12 {
            let held = b.eval("return window.homeseek.hud.held", json!([]));
            assert!(held.is_string(), "something is held after the grab: {held}");
            shoot(&b, "pickplace.png");
        }
    });
    b.wait_for(
        "physics to settle",
        "return window.homeseek.hud && !window.homeseek.hud.held",
        Duration::from_secs(5),
    );
    std::thread::sleep(Duration::from_millis(1500));
    let pp_id = submit(&b);
    let pp_file = record.join(format!("{pp_id}.json"));
    let rec: Value = serde_json::from_slice(&std::fs::read(&pp_file).unwrap()).unwrap();
    let steps = rec["episode"]["reference_replay"].as_array().unwrap();
    assert!(steps.iter().any(|s| s["is_grab_action"] == true));
    assert!(steps.iter().any(|s| s["is_release_action"] == true));
    let r = replay_natively(&pp_file, &scenes);
    assert_eq!(r["bit_exact"], true);
    assert_eq!(r["success"], 1.0, "{r}");

    // A reload mid-episode resumes from the chunks the page kept: 31 turns
    // cut one chunk (the start and 29 actions); the reload replays it, and
    // the episode goes on to one recording that replays bit for bit.
    let resume_index = (on_index + 1) % manifest["episodes"]["objectnav"].as_array().unwrap().len();
    let url = format!("{base}?task=objectnav&episode={resume_index}");
    open(&b, &url);
    press_all(&b, &[Action::TurnLeft; 31], |_, _| {});
    b.wait_for(
        "the first chunk to be acknowledged",
        "return window.homeseek.uploaded >= 1",
        Duration::from_secs(20),
    );
    open(&b, &url);
    let resumed = b.eval(
        "return [window.homeseek.hud.steps, document.getElementById('message').textContent]",
        json!([]),
    );
    assert_eq!(resumed[0], 29, "{resumed}");
    assert!(
        resumed[1].as_str().unwrap().starts_with("Resumed"),
        "{resumed}"
    );
    press_all(&b, &[Action::TurnRight; 3], |_, _| {});
    // A held key repeats at the task's tick (ObjectNav's 143 ms): a second
    // held gives the press and several repeats, and nothing after release.
    let before = b
        .eval("return window.homeseek.actions", json!([]))
        .as_u64()
        .unwrap();
    b.hold("a", 1000);
    std::thread::sleep(Duration::from_millis(400));
    let held = b
        .eval("return window.homeseek.actions", json!([]))
        .as_u64()
        .unwrap()
        - before;
    assert!(
        (3..=10).contains(&held),
        "a one-second hold took {held} actions"
    );
    std::thread::sleep(Duration::from_millis(400));
    let after = b
        .eval("return window.homeseek.actions", json!([]))
        .as_u64()
        .unwrap()
        - before;
    assert_eq!(after, held, "nothing repeats after the release");
    let resumed_id = submit(&b);
    let r = replay_natively(&record.join(format!("{resumed_id}.json")), &scenes);
    assert_eq!(r["bit_exact"], true);
    assert_eq!(
        r["steps"].as_u64().unwrap(),
        34 + held,
        "the start, 29 kept turns, 3 more, the held ones, STOP"
    );

    // Replay mode with the map, on the ObjectNav recording.
    let manifest = get_json(port, "/api/manifest");
    let index = manifest["replays"]
        .as_array()
        .unwrap()
        .iter()
        .position(|r| r["id"] == on_id.as_str())
        .unwrap();
    open(&b, &format!("{base}?replay={index}"));
    let last = on_plan.len();
    b.eval(
        "const s = document.getElementById('scrub'); s.value = arguments[0]; s.dispatchEvent(new Event('input'));",
        json!([last * 2 / 3]),
    );
    b.wait_for(
        "the seek",
        &format!("return window.homeseek.replayStep === {}", last * 2 / 3),
        Duration::from_secs(20),
    );
    assert!(colours(&b, "map") > 3, "the map is drawn");
    assert!(colours(&b, "frame") >= 5);
    shoot(&b, "replay.png");
    b.click("#play");
    b.wait_for(
        "the replay to reach its end",
        &format!("return window.homeseek.replayStep === {last}"),
        Duration::from_secs(30),
    );
    assert!(b.eval("return document.getElementById('error').hidden", json!([])) == true);

    // Bad input shows a message, never a blank or frozen page.
    b.goto(&format!("{base}?replay=99"));
    let e = b.wait_for(
        "an error",
        "return window.homeseek.state === 'error' && window.homeseek.error",
        Duration::from_secs(30),
    );
    assert!(e.as_str().unwrap().contains("no replay 99"), "{e}");
    open(&b, &format!("{base}?replay={index}"));
    let e = b.eval(
        "try { call({ op: 'playback' }, { 4: new TextEncoder().encode(JSON.stringify({ format: 'homeseek.recording', header: { homeseek_schema: 99 } })) }); return null; } \
         catch (e) { fail(e); return document.getElementById('error').textContent; }",
        json!([]),
    );
    assert!(e.as_str().unwrap().contains("newer"), "{e}");
    // A kept recording that is garbage: the episode starts afresh.
    b.eval(
        "kv.set(`homeseek:${arguments[0]}:objectnav:${arguments[1]}`, '{not a recording').then(() => { window.keptGarbage = true; });",
        json!([
            manifest["scene"]["name"],
            manifest["episodes"]["objectnav"][on_index]["id"]
        ]),
    );
    b.wait_for(
        "the garbage to be kept",
        "return window.keptGarbage",
        Duration::from_secs(10),
    );
    open(&b, &format!("{base}?task=objectnav&episode={on_index}"));
    assert_eq!(b.eval("return window.homeseek.hud.steps", json!([])), 0);
    drop(server);
}
