//! A study in a real browser, as an MTurk worker meets it: headless
//! Chromium opens `homeseek collect serve`'s study page with MTurk's
//! parameters, consents, reads the instructions, plays the practice
//! episode (not kept), plays the study's episode by key presses to a
//! successful Submit, answers the feedback form, and is shown MTurk's
//! external-submit form with its assignment and completion code; the server
//! has meanwhile validated the recording by replay.
//!
//! Needs `chromium`, `chromium-driver` and the client's wasm, as the other
//! browser test; skips loudly without them, fails under `CI=true`.

mod common;
#[path = "common/webdriver.rs"]
#[allow(dead_code)]
mod webdriver;

use std::io::BufRead;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::{homeseek, temp_dir, tiny_train_config};
use homeseek_client::EpisodeSpec;
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_tasks::{
    Action, ObjectNavEnv, SceneContext, TaskConfig, TaskKind, shortest_path_demo,
};
use serde_json::{Value, json};
use webdriver::{Browser, key, read_response};

const ADMIN: &str = "browser-study-admin-token";

struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn admin_get(port: u16, path: &str) -> Value {
    use std::io::Write;
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {ADMIN}\r\nConnection: close\r\n\r\n").unwrap();
    let (status, body) = read_response(s);
    assert_eq!(status, 200, "{path}");
    serde_json::from_slice(&body).unwrap()
}

fn stage(b: &Browser, want: &str) {
    b.wait_for(
        &format!("the {want} stage"),
        &format!("return window.homeseekFlow && window.homeseekFlow.stage === '{want}'"),
        Duration::from_secs(60),
    );
}

fn ready(b: &Browser) {
    b.wait_for(
        "the episode to be ready",
        "return window.homeseek && window.homeseek.state === 'ready'",
        Duration::from_secs(60),
    );
    b.eval("document.getElementById('help').hidden = true", json!([]));
}

fn submit(b: &Browser) {
    b.click("#submit");
    b.wait_for(
        "the confirmation",
        "return !document.getElementById('confirm').hidden",
        Duration::from_secs(5),
    );
    b.click("#confirm-yes");
}

#[test]
fn an_mturk_worker_goes_from_consent_to_the_submit_form() {
    let (chromium, driver, wasm) = match webdriver::prerequisites(env!("CARGO_BIN_EXE_homeseek")) {
        Ok(p) => p,
        Err(why) => return webdriver::skip("the browser study test", &why),
    };
    let dir = temp_dir("browser-study");
    let scenes = dir.join("scenes");
    let eps = dir.join("episodes");
    let db = dir.join("collect.db");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (ok, _, err) = homeseek(&[
        "scene",
        "gen",
        "--seed",
        "3",
        "--rooms",
        "5",
        "--out",
        &s(&scenes),
    ]);
    assert!(ok, "{err}");
    let (ok, _, err) = homeseek(&[
        "episodes",
        "gen",
        "--scenes",
        &s(&scenes),
        "--count",
        "6",
        "--out",
        &s(&eps),
    ]);
    assert!(ok, "{err}");
    let (ok, _, err) = homeseek(&[
        "collect",
        "study",
        "--db",
        &s(&db),
        "--id",
        "hm-pilot",
        "--episodes",
        &s(&eps),
        "--per-session",
        "2",
    ]);
    assert!(ok, "{err}");
    let mut child = Command::new(env!("CARGO_BIN_EXE_homeseek"))
        .args([
            "collect",
            "serve",
            "--db",
            &s(&db),
            "--scenes",
            &s(&scenes),
            "--wasm",
            &s(&wasm),
        ])
        .args(["--admin-token", ADMIN, "--listen", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let port: u16 = loop {
        let l = lines.next().expect("the address").unwrap();
        if let Some(r) = l.strip_prefix("review: http://127.0.0.1:") {
            break r.split('/').next().unwrap().parse().unwrap();
        }
    };
    let server = Server(child);

    // Every episode's plan, computed natively: the server picks which.
    let scene = load_scene(
        &scenes.join("home_000003.glb"),
        None,
        &LoadLimits::default(),
    )
    .unwrap();
    let mut blind = TaskConfig::objectnav();
    blind.sensor.rgb = false;
    blind.sensor.depth = false;
    let ctx = SceneContext::new(scene, &blind).unwrap();
    let mut env = ObjectNavEnv::new(&ctx, blind).unwrap();
    let mut plan = |spec: &EpisodeSpec| -> Vec<Action> {
        let EpisodeSpec::ObjectNav(e) = spec else {
            panic!("ObjectNav")
        };
        let d = shortest_path_demo(&mut env, e).unwrap();
        d.episode.reference_replay.unwrap()[1..]
            .iter()
            .map(|s| TaskKind::ObjectNav.action_by_name(&s.action).unwrap())
            .filter(|&a| a != Action::Stop)
            .collect()
    };

    let b = Browser::launch(&chromium, &driver, 1000, 760);
    b.goto(&format!(
        "http://127.0.0.1:{port}/study/hm-pilot?workerId=A1BROWSER&assignmentId=3ASG&hitId=3HIT&turkSubmitTo=https%3A%2F%2Fworkersandbox.mturk.com"
    ));
    stage(&b, "consent");
    if let Ok(shots) = std::env::var("HOMESEEK_SCREENSHOTS") {
        std::fs::write(Path::new(&shots).join("study_consent.png"), b.screenshot()).unwrap();
    }
    b.click("#consent-yes");
    stage(&b, "instructions");
    b.click("#instructions-ok");
    stage(&b, "training");
    ready(&b);
    // The practice: a few steps, then Submit; nothing of it is kept.
    for _ in 0..3 {
        b.tap("a");
    }
    submit(&b);
    // Two episodes, each played by key presses to a successful Submit;
    // the page reloads after each is saved and the server gives the next.
    let mut played = Vec::new();
    for n in 0..2 {
        b.wait_for(
            &format!("task episode {n}"),
            &format!(
                "return window.homeseekFlow && window.homeseekFlow.stage === 'task' && window.homeseekFlow.flow.done === {n}"
            ),
            Duration::from_secs(60),
        );
        ready(&b);
        let spec: EpisodeSpec = serde_json::from_value(
            b.eval("return window.homeseekFlow.flow.episode.spec", json!([])),
        )
        .unwrap();
        let keys = plan(&spec);
        for (k, &a) in keys.iter().enumerate() {
            b.tap(key(a));
            b.wait_for(
                &format!("action {k}"),
                &format!("return (window.homeseek.actions ?? 0) >= {}", k + 1),
                Duration::from_secs(20),
            );
        }
        submit(&b);
        played.push(spec);
    }
    stage(&b, "feedback");
    b.click("input[name=difficulty][value='2']");
    b.click("input[name=controls][value=yes]");
    b.click("#feedback-send");
    stage(&b, "done");
    let form = b.eval(
        "const f = document.getElementById('mturk-form'); return [f.action, f.elements.assignmentId.value, f.elements.code.value, f.hidden]",
        json!([]),
    );
    assert_eq!(
        form[0], "https://workersandbox.mturk.com/mturk/externalSubmit",
        "{form}"
    );
    assert_eq!(form[1], "3ASG");
    assert_eq!(form[2].as_str().unwrap().len(), 12);
    assert_eq!(form[3], false, "the worker sees the submit button");
    if let Ok(shots) = std::env::var("HOMESEEK_SCREENSHOTS") {
        std::fs::write(Path::new(&shots).join("study_done.png"), b.screenshot()).unwrap();
    }

    // Two submissions, the study episodes', validated by replay; the
    // practice left nothing.
    let mut rows = Vec::new();
    for _ in 0..300 {
        let l = admin_get(port, "/api/admin/submissions?study=hm-pilot");
        rows = l["submissions"].as_array().unwrap().clone();
        assert_eq!(rows.len(), 2, "{l}");
        if rows.iter().all(|r| r["validation"] != "pending") {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    for r in &rows {
        assert_eq!(r["validation"], "valid", "{r}");
        assert_eq!(r["success"], true);
        assert_eq!(r["participant"], "mturk:A1BROWSER");
    }
    let mut ids: Vec<&str> = played.iter().map(|e| e.episode_id()).collect();
    let mut seen: Vec<&str> = rows
        .iter()
        .map(|r| r["episode_id"].as_str().unwrap())
        .collect();
    ids.sort_unstable();
    seen.sort_unstable();
    assert_eq!(ids, seen, "two different episodes");

    // The review page replays each beside the map: one approved, one
    // rejected with a reason.
    b.goto(&format!("http://127.0.0.1:{port}/admin"));
    b.eval(
        &format!("sessionStorage.setItem('homeseek:admin', '{ADMIN}')"),
        json!([]),
    );
    for (k, r) in rows.iter().enumerate() {
        b.goto(&format!(
            "http://127.0.0.1:{port}/review/{}",
            r["recording_id"].as_str().unwrap()
        ));
        ready(&b);
        let facts = b.eval(
            "return document.getElementById('review-facts').textContent",
            json!([]),
        );
        assert!(
            facts.as_str().unwrap().contains("mturk:A1BROWSER"),
            "{facts}"
        );
        if k == 0 {
            b.click("#approve");
        } else {
            b.eval(
                "document.getElementById('review-reason').value = 'wandered before finding it'",
                json!([]),
            );
            b.click("#reject");
        }
        b.wait_for(
            "the decision",
            "return document.getElementById('review-status').textContent === 'Saved.'",
            Duration::from_secs(10),
        );
        if k == 0
            && let Ok(shots) = std::env::var("HOMESEEK_SCREENSHOTS")
        {
            std::fs::write(Path::new(&shots).join("review.png"), b.screenshot()).unwrap();
        }
    }
    let l = admin_get(
        port,
        "/api/admin/submissions?study=hm-pilot&review=rejected",
    );
    assert_eq!(
        l["submissions"][0]["review_reason"],
        "wandered before finding it"
    );

    // The list and the dashboard (the token kept from before).
    b.goto(&format!("http://127.0.0.1:{port}/admin"));
    b.wait_for(
        "the admin page",
        "return window.homeseekAdmin && window.homeseekAdmin.ready",
        Duration::from_secs(20),
    );
    let seen = b.eval(
        "const a = window.homeseekAdmin; return [a.submissions.length, a.dashboard.submitted, a.participants[0].approved, document.querySelectorAll('#submissions tr').length]",
        json!([]),
    );
    assert_eq!(seen, json!([2, 2, 1, 3]), "two rows under the header");
    if let Ok(shots) = std::env::var("HOMESEEK_SCREENSHOTS") {
        std::fs::write(Path::new(&shots).join("admin.png"), b.screenshot()).unwrap();
    }
    drop(b);
    drop(server);

    // The approved one exported, and a tiny policy trained on it.
    let out = dir.join("human_demos");
    let (ok, text, err) = homeseek(&[
        "collect",
        "export",
        "--db",
        &s(&db),
        "--study",
        "hm-pilot",
        "--out",
        &s(&out),
    ]);
    assert!(ok, "{err}");
    assert!(
        text.starts_with("1 approved objectnav demonstrations"),
        "{text}"
    );
    let cfg = dir.join("train.toml");
    std::fs::write(&cfg, tiny_train_config(&out, &scenes, &dir.join("job"), 1)).unwrap();
    let (ok, text, err) = homeseek(&["train", "--config", &s(&cfg), "--json"]);
    assert!(ok, "{err}");
    let summary: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(summary["trajectories"], 1);
}
