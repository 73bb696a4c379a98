//! `homeseek collect` as a researcher runs it: a study from a generated
//! dataset, the server killed (SIGKILL) in the middle of an upload and
//! started again (the participant's token still holds, the acknowledged
//! chunks are there, nothing half-submitted exists), validation by replay,
//! approval, export, and `homeseek train` on the export.

mod common;
#[path = "common/webdriver.rs"]
#[allow(dead_code)]
mod webdriver;

use std::io::{BufRead, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::{homeseek, temp_dir, tiny_train_config};
use homeseek_client::{EpisodeSpec, RecordingHeader, SceneAssets, Session};
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_nav::NavMesh;
use homeseek_tasks::{
    Action, ObjectNavEnv, SceneContext, TaskConfig, TaskKind, shortest_path_demo,
};
use serde_json::{Value, json};
use webdriver::read_response;

const ADMIN: &str = "collect-cli-admin-token";

struct Server(Child, u16);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn serve(db: &Path, scenes: &Path, wasm: &Path) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_homeseek"))
        .args([
            "collect",
            "serve",
            "--db",
            p(db),
            "--scenes",
            p(scenes),
            "--wasm",
            p(wasm),
        ])
        .args(["--admin-token", ADMIN, "--listen", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let port = loop {
        let l = lines.next().expect("the address").unwrap();
        if let Some(r) = l.strip_prefix("review: http://127.0.0.1:") {
            break r.split('/').next().unwrap().parse().unwrap();
        }
    };
    Server(child, port)
}

fn call(
    port: u16,
    method: &str,
    path: &str,
    token: Option<&str>,
    body: Option<&Value>,
) -> (u16, Value) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let body = body
        .map(|b| serde_json::to_vec(b).unwrap())
        .unwrap_or_default();
    let auth = token
        .map(|t| format!("Authorization: Bearer {t}\r\n"))
        .unwrap_or_default();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n{auth}Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    )
    .unwrap();
    s.write_all(&body).unwrap();
    let (status, bytes) = read_response(s);
    (
        status,
        serde_json::from_slice(&bytes).unwrap_or(Value::Null),
    )
}

fn ok(r: (u16, Value)) -> Value {
    assert!((200..300).contains(&r.0), "{}: {}", r.0, r.1);
    r.1
}

/// Plays `spec` natively as a participant would (`looks` turns on the spot,
/// a multiple of 12, then the shortest path) under `recording_id`, and
/// returns the chunks the page would upload.
fn play_natively(
    ctx: &SceneContext,
    assets: &SceneAssets,
    spec: &EpisodeSpec,
    recording_id: &str,
    looks: usize,
) -> Vec<homeseek_client::Chunk> {
    let EpisodeSpec::ObjectNav(e) = spec else {
        panic!("an ObjectNav study")
    };
    let mut blind = TaskConfig::objectnav();
    blind.sensor.rgb = false;
    blind.sensor.depth = false;
    let mut env = ObjectNavEnv::new(ctx, blind).unwrap();
    let plan: Vec<Action> = shortest_path_demo(&mut env, e)
        .unwrap()
        .episode
        .reference_replay
        .unwrap()[1..]
        .iter()
        .map(|s| TaskKind::ObjectNav.action_by_name(&s.action).unwrap())
        .collect();
    let header = RecordingHeader::new(recording_id, spec, &assets.hashes(), 0.0);
    let mut s = Session::start(ctx, spec, header).unwrap();
    let mut chunks = Vec::new();
    for (k, &a) in vec![Action::TurnLeft; looks]
        .iter()
        .chain(&plan)
        .enumerate()
    {
        if s.done() {
            break;
        }
        s.apply(a, (k + 1) as f64 * 150.0).unwrap();
        chunks.extend(s.take_chunk());
    }
    chunks.extend(s.take_chunk());
    chunks
}

#[test]
fn a_study_survives_a_killed_server_and_its_export_trains_a_policy() {
    let dir = temp_dir("collect");
    let scenes = dir.join("scenes");
    let eps = dir.join("episodes");
    let db = dir.join("collect.db");
    let wasm = dir.join("client.wasm");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&wasm, b"\0asm\x01\0\0\0").unwrap();
    let (ok_, _, err) = homeseek(&[
        "scene",
        "gen",
        "--seed",
        "4",
        "--rooms",
        "5",
        "--out",
        p(&scenes),
    ]);
    assert!(ok_, "{err}");
    let (ok_, _, err) = homeseek(&[
        "episodes",
        "gen",
        "--scenes",
        p(&scenes),
        "--count",
        "4",
        "--out",
        p(&eps),
    ]);
    assert!(ok_, "{err}");
    let (ok_, out, err) = homeseek(&[
        "collect",
        "study",
        "--db",
        p(&db),
        "--id",
        "s1",
        "--episodes",
        p(&eps),
    ]);
    assert!(ok_, "{err}");
    assert!(
        out.contains("3 objectnav episodes") && out.contains("practice on episode"),
        "{out}"
    );
    // The same id twice is refused by name.
    let (ok_, _, err) = homeseek(&[
        "collect",
        "study",
        "--db",
        p(&db),
        "--id",
        "s1",
        "--episodes",
        p(&eps),
    ]);
    assert!(!ok_ && err.contains("exists"), "{err}");

    let srv = serve(&db, &scenes, &wasm);
    let a = ok(call(
        srv.1,
        "POST",
        "/api/arrive",
        None,
        Some(&json!({ "study": "s1", "query": {
        "workerId": "A1TESTWORKER", "assignmentId": "3ASSIGN", "hitId": "3HIT", "turkSubmitTo": "https://workersandbox.mturk.com" } })),
    ));
    let token = a["token"].as_str().unwrap().to_string();
    let t = Some(token.as_str());
    ok(call(
        srv.1,
        "POST",
        "/api/consent",
        t,
        Some(&json!({ "agree": true })),
    ));
    ok(call(
        srv.1,
        "POST",
        "/api/instructions",
        t,
        Some(&json!({})),
    ));
    let f = ok(call(srv.1, "POST", "/api/training", t, Some(&json!({}))));
    let rec_id = f["episode"]["recording_id"].as_str().unwrap().to_string();
    let spec: EpisodeSpec = serde_json::from_value(f["episode"]["spec"].clone()).unwrap();

    // Play it natively on the same scene bytes the server serves.
    let file = scenes.join(spec.scene_id().rsplit('/').next().unwrap());
    let scene = load_scene(&file, None, &LoadLimits::default()).unwrap();
    let nav = NavMesh::build(&scene.mesh, &TaskConfig::objectnav().navmesh).unwrap();
    let assets = SceneAssets::from_scene(&scene, &nav);
    let ctx = assets.context(&TaskConfig::objectnav()).unwrap();
    let chunks = play_natively(&ctx, &assets, &spec, &rec_id, 36);
    assert!(chunks.len() >= 2 && chunks.last().unwrap().last);
    let chunk = |c: &homeseek_client::Chunk| serde_json::to_value(c).unwrap();

    // The first chunk is acknowledged; then the server dies without a word.
    ok(call(
        srv.1,
        "POST",
        "/api/chunks",
        t,
        Some(&chunk(&chunks[0])),
    ));
    drop(srv);
    let srv = serve(&db, &scenes, &wasm);
    // The same token, the same episode, what was acknowledged is held.
    let f = ok(call(srv.1, "GET", "/api/flow", t, None));
    assert_eq!(f["episode"]["recording_id"], rec_id.as_str());
    assert_eq!(f["episode"]["chunks"].as_array().unwrap().len(), 1);
    let a = Some(ADMIN);
    let listed = ok(call(
        srv.1,
        "GET",
        "/api/admin/submissions?study=s1",
        a,
        None,
    ));
    assert!(
        listed["submissions"].as_array().unwrap().is_empty(),
        "no partial submission"
    );
    // The page resends what it did not see acknowledged.
    for c in &chunks {
        ok(call(srv.1, "POST", "/api/chunks", t, Some(&chunk(c))));
    }
    let mut row = Value::Null;
    for _ in 0..300 {
        let l = ok(call(
            srv.1,
            "GET",
            "/api/admin/submissions?study=s1",
            a,
            None,
        ));
        row = l["submissions"][0].clone();
        if row["validation"] != "pending" {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_eq!(row["validation"], "valid", "{row}");
    assert_eq!(row["participant"], "mturk:A1TESTWORKER");
    let f = ok(call(
        srv.1,
        "POST",
        "/api/feedback",
        t,
        Some(&json!({ "difficulty": 1, "controls_ok": true })),
    ));
    assert_eq!(f["completion"]["kind"], "mturk_form");
    assert_eq!(
        f["completion"]["action"],
        "https://workersandbox.mturk.com/mturk/externalSubmit"
    );
    assert_eq!(f["completion"]["assignment_id"], "3ASSIGN");
    assert_eq!(
        ok(call(
            srv.1,
            "POST",
            "/api/admin/approve-valid/s1",
            a,
            Some(&json!({}))
        ))["approved"],
        1
    );
    drop(srv);

    // The decisions, for the platform.
    let (ok_, csv, err) = homeseek(&["collect", "decisions", "--db", p(&db), "--study", "s1"]);
    assert!(ok_, "{err}");
    assert_eq!(
        csv.lines().collect::<Vec<_>>(),
        [
            "Platform,WorkerId,AssignmentId,Recording,Approve,Reject",
            &format!("mturk,A1TESTWORKER,3ASSIGN,{rec_id},x,"),
        ]
    );

    // Export, then train on it.
    let out = dir.join("human_demos");
    let (ok_, text, err) = homeseek(&[
        "collect",
        "export",
        "--db",
        p(&db),
        "--study",
        "s1",
        "--out",
        p(&out),
    ]);
    assert!(ok_, "{err}");
    assert!(
        text.contains("1 approved objectnav demonstrations by 1 participants"),
        "{text}"
    );
    let (ok_, _, err) = homeseek(&[
        "collect",
        "export",
        "--db",
        p(&db),
        "--study",
        "s1",
        "--out",
        p(&out),
    ]);
    assert!(
        !ok_ && err.contains("not empty"),
        "an export never overwrites: {err}"
    );
    let raw = std::fs::read(
        out.join("train/content")
            .read_dir()
            .unwrap()
            .next()
            .unwrap()
            .unwrap()
            .path(),
    )
    .unwrap();
    let mut text = String::new();
    std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(&raw[..]), &mut text).unwrap();
    assert!(
        !text.contains("A1TESTWORKER"),
        "the worker id stays in the database"
    );
    let cfg = dir.join("train.toml");
    std::fs::write(&cfg, tiny_train_config(&out, &scenes, &dir.join("job"), 1)).unwrap();
    let (ok_, text, err) = homeseek(&["train", "--config", p(&cfg), "--json"]);
    assert!(ok_, "{err}");
    let summary: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        summary["trajectories"], 1,
        "the human demonstration trained the policy"
    );

    // And the experiment, with the people's demonstrations in the
    // explorer's place.
    let runs = dir.join("runs");
    let (ok_, text, err) = homeseek(&[
        "run",
        "--preset",
        "tiny",
        "--runs",
        p(&runs),
        "--json",
        "--human-demos",
        p(&out),
        "--human-scenes",
        p(&scenes),
    ]);
    assert!(ok_, "{err}");
    let table: Value = serde_json::from_str(&text).unwrap();
    assert!(table["il_explorer"]["episodes"].as_u64().unwrap() > 0);
    let run = runs.read_dir().unwrap().next().unwrap().unwrap().path();
    let metrics: Value =
        serde_json::from_slice(&std::fs::read(run.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["human_demonstrations"], 1);
    assert_eq!(metrics["demonstrations"]["explorer"]["episodes"], 1);
    let report = std::fs::read_to_string(run.join("report.md")).unwrap();
    assert!(report.contains("IL on human demonstrations"), "{report}");
    let (ok_, _, err) = homeseek(&[
        "run",
        "--preset",
        "tiny",
        "--runs",
        p(&runs),
        "--human-demos",
        p(&eps),
        "--human-scenes",
        p(&scenes),
    ]);
    assert!(
        !ok_ && err.contains("no reference_replay"),
        "episodes without demonstrations are refused: {err}"
    );
}

/// One request that may meet a dead server: `None` when the connection
/// fails or is cut.
fn try_call(
    port: u16,
    method: &str,
    path: &str,
    token: &str,
    body: &Value,
) -> Option<(u16, Value)> {
    use std::io::Read;
    let mut s = TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(20))).ok()?;
    let body = serde_json::to_vec(body).unwrap();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {token}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    )
    .ok()?;
    s.write_all(&body).ok()?;
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).ok()?;
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n")?;
    let head = String::from_utf8_lossy(&raw[..split]).into_owned();
    let status: u16 = head.split_whitespace().nth(1)?.parse().ok()?;
    let mut payload = raw[split + 4..].to_vec();
    if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        // One chunk is enough for these small answers.
        let eol = payload.windows(2).position(|w| w == b"\r\n")?;
        let n =
            usize::from_str_radix(std::str::from_utf8(&payload[..eol]).ok()?.trim(), 16).ok()?;
        payload = payload.get(eol + 2..eol + 2 + n)?.to_vec();
    }
    Some((
        status,
        serde_json::from_slice(&payload).unwrap_or(Value::Null),
    ))
}

#[test]
fn a_crowd_loses_nothing_when_the_server_is_killed_under_it() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicU16, AtomicUsize, Ordering};

    let dir = temp_dir("collect-crowd");
    let scenes = dir.join("scenes");
    let eps = dir.join("episodes");
    let db = dir.join("collect.db");
    let wasm = dir.join("client.wasm");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&wasm, b"\0asm\x01\0\0\0").unwrap();
    for args in [
        vec![
            "scene",
            "gen",
            "--seed",
            "4",
            "--rooms",
            "5",
            "--out",
            p(&scenes),
        ],
        vec![
            "episodes",
            "gen",
            "--scenes",
            p(&scenes),
            "--count",
            "9",
            "--out",
            p(&eps),
        ],
        vec![
            "collect",
            "study",
            "--db",
            p(&db),
            "--id",
            "crowd",
            "--episodes",
            p(&eps),
            "--quota",
            "2",
        ],
    ] {
        let (ok_, _, err) = homeseek(&args);
        assert!(ok_, "{args:?}: {err}");
    }
    let file = scenes.join("home_000004.glb");
    let scene = load_scene(&file, None, &LoadLimits::default()).unwrap();
    let nav = NavMesh::build(&scene.mesh, &TaskConfig::objectnav().navmesh).unwrap();
    let assets = Arc::new(SceneAssets::from_scene(&scene, &nav));
    let ctx = Arc::new(assets.context(&TaskConfig::objectnav()).unwrap());

    let mut srv = serve(&db, &scenes, &wasm);
    let port = Arc::new(AtomicU16::new(srv.1));
    let acked = Arc::new(AtomicUsize::new(0));
    // 16 people for 8 episodes wanted twice each.
    let people: Vec<_> = (0..16)
        .map(|k| {
            let (port, acked, ctx, assets) =
                (port.clone(), acked.clone(), ctx.clone(), assets.clone());
            std::thread::spawn(move || {
                let who = format!("P{k}");
                let retry = |method: &str, path: &str, token: &str, body: &Value| -> Value {
                    for _ in 0..600 {
                        if let Some((status, v)) =
                            try_call(port.load(Ordering::SeqCst), method, path, token, body)
                        {
                            // 429 and 5xx ask for a retry; any other refusal is a failure.
                            assert!(
                                status < 400 || status == 429 || status >= 500,
                                "{path}: {status} {v}"
                            );
                            if status < 300 {
                                return v;
                            }
                        }
                        std::thread::sleep(Duration::from_millis(50));
                    }
                    panic!("{path}: the server never came back");
                };
                let a = retry(
                    "POST",
                    "/api/arrive",
                    "",
                    &json!({ "study": "crowd", "query": {
                    "PROLIFIC_PID": who, "STUDY_ID": "crowd", "SESSION_ID": format!("{who}-s") } }),
                );
                let t = a["token"].as_str().unwrap().to_string();
                retry("POST", "/api/consent", &t, &json!({ "agree": true }));
                retry("POST", "/api/instructions", &t, &json!({}));
                let f = retry("POST", "/api/training", &t, &json!({}));
                let id = f["episode"]["recording_id"].as_str().unwrap().to_string();
                let spec: EpisodeSpec =
                    serde_json::from_value(f["episode"]["spec"].clone()).unwrap();
                let chunks = play_natively(&ctx, &assets, &spec, &id, 72);
                // As the page does: each chunk until acknowledged, again
                // after a failure (the server may have stored it).
                for c in &chunks {
                    retry("POST", "/api/chunks", &t, &serde_json::to_value(c).unwrap());
                    acked.fetch_add(1, Ordering::SeqCst);
                    std::thread::sleep(Duration::from_millis(40));
                }
                (id, chunks.len())
            })
        })
        .collect();
    // Killed without a word once about a third is in, started again.
    while acked.load(Ordering::SeqCst) < 16 {
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = srv.0.kill();
    let _ = srv.0.wait();
    let at_kill = acked.load(Ordering::SeqCst);
    std::thread::sleep(Duration::from_millis(300));
    srv = serve(&db, &scenes, &wasm);
    port.store(srv.1, Ordering::SeqCst);
    let done: Vec<(String, usize)> = people.into_iter().map(|h| h.join().unwrap()).collect();
    let a = Some(ADMIN);
    let mut rows = Vec::new();
    for _ in 0..300 {
        rows = ok(call(
            srv.1,
            "GET",
            "/api/admin/submissions?study=crowd",
            a,
            None,
        ))["submissions"]
            .as_array()
            .unwrap()
            .clone();
        if rows.len() == 16 && rows.iter().all(|r| r["validation"] != "pending") {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_eq!(rows.len(), 16, "every recording submitted");
    assert!(rows.iter().all(|r| r["validation"] == "valid"), "{rows:?}");
    let d = ok(call(srv.1, "GET", "/api/admin/dashboard/crowd", a, None));
    assert!(
        d["quotas"]
            .as_array()
            .unwrap()
            .iter()
            .all(|q| q["submitted"] == 2),
        "{d}"
    );
    drop(srv);
    // Each chunk stored exactly once.
    let rt = tokio::runtime::Runtime::new().unwrap();
    let (stored, submissions) = rt.block_on(async {
        let store = homeseek_collect::Store::open(p(&db)).await.unwrap();
        let c = store.counts().await.unwrap();
        store.close().await;
        c
    });
    let total = done.iter().map(|d| d.1).sum::<usize>();
    assert!(
        at_kill < total,
        "the kill came mid-upload ({at_kill} of {total} acknowledged)"
    );
    assert_eq!(stored as usize, total);
    assert_eq!(submissions, 16);
}
