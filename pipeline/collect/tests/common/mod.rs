//! What the store, study and validation tests share: a fresh database per
//! backend, and the 5-room home they play in.

#![allow(dead_code)] // not every test file uses every helper

use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};

use homeseek_client::SceneAssets;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::NavMesh;
use homeseek_tasks::{SceneContext, TaskConfig};

pub static NEXT: AtomicU32 = AtomicU32::new(0);

/// A test's fresh databases, one per backend: SQLite in a scratch folder,
/// and PostgreSQL when `HOMESEEK_TEST_POSTGRES` names a server. Both are
/// removed when the test passes and kept for a look when it fails.
pub struct Databases {
    /// Their URLs, SQLite's first.
    pub urls: Vec<String>,
    dir: PathBuf,
    /// The server's admin URL and the database made on it.
    postgres: Option<(String, String)>,
}

impl Drop for Databases {
    fn drop(&mut self) {
        if std::thread::panicking() {
            return;
        }
        let _ = std::fs::remove_dir_all(&self.dir);
        let Some((admin, name)) = self.postgres.take() else {
            return;
        };
        // Drop runs inside the test's runtime, which cannot block on a
        // future: the database is dropped from a thread of its own. FORCE
        // closes connections the test's pools have not closed yet.
        let dropped = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .map_err(|e| e.to_string())?;
            rt.block_on(async {
                let mut c = <sqlx::AnyConnection as sqlx::Connection>::connect(&admin).await?;
                sqlx::query(sqlx::AssertSqlSafe(format!(
                    "DROP DATABASE IF EXISTS {name} WITH (FORCE)"
                )))
                .execute(&mut c)
                .await
                .map(|_| ())
            })
            .map_err(|e| format!("{name}: {e}"))
        })
        .join();
        match dropped {
            Ok(Ok(())) => {}
            Ok(Err(e)) => eprintln!("\n!!! could not drop the test database {e}\n"),
            Err(_) => eprintln!("\n!!! dropping the test database panicked\n"),
        }
    }
}

/// Fresh databases for the test `tag`.
pub async fn databases(tag: &str) -> Databases {
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir =
        std::env::temp_dir().join(format!("homeseek-collect-{}-{tag}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut urls = vec![format!("sqlite:{}", dir.join("collect.db").display())];
    let mut postgres = None;
    match std::env::var("HOMESEEK_TEST_POSTGRES") {
        Ok(admin) => {
            sqlx::any::install_default_drivers();
            let mut c = <sqlx::AnyConnection as sqlx::Connection>::connect(&admin)
                .await
                .unwrap();
            let name = format!(
                "homeseek_{}_{}_{n}",
                std::process::id(),
                tag.replace('-', "_")
            );
            sqlx::query(sqlx::AssertSqlSafe(format!(
                "DROP DATABASE IF EXISTS {name}"
            )))
            .execute(&mut c)
            .await
            .unwrap();
            sqlx::query(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
                .execute(&mut c)
                .await
                .unwrap();
            let base = admin.rsplit_once('/').map_or(admin.as_str(), |(b, _)| b);
            urls.push(format!("{base}/{name}"));
            postgres = Some((admin, name));
        }
        Err(_) if std::env::var("CI").as_deref() == Ok("true") => {
            panic!("CI must run these tests on PostgreSQL: set HOMESEEK_TEST_POSTGRES");
        }
        Err(_) => eprintln!(
            "\n!!! SKIPPED the PostgreSQL half of these tests: set HOMESEEK_TEST_POSTGRES=postgres://USER@HOST:PORT/DB\n"
        ),
    }
    Databases {
        urls,
        dir,
        postgres,
    }
}

/// The 5-room home of seed 3, its served bytes and its context.
pub struct Home {
    pub assets: SceneAssets,
    pub ctx: SceneContext,
}

pub fn home() -> Home {
    let scene = generate_home(
        &HomeParams {
            rooms: 5,
            ..HomeParams::default()
        },
        3,
    )
    .unwrap();
    let nav = NavMesh::build(&scene.mesh, &TaskConfig::objectnav().navmesh).unwrap();
    let assets = SceneAssets::from_scene(&scene, &nav);
    let ctx = assets.context(&TaskConfig::objectnav()).unwrap();
    Home { assets, ctx }
}

/// `n` ObjectNav episodes of the home (scene id `homeseek/<name>.glb`) with
/// the shortest path's actions to each goal.
pub fn objectnav_episodes(
    h: &Home,
    n: usize,
) -> Vec<(homeseek_client::EpisodeSpec, Vec<homeseek_tasks::Action>)> {
    use homeseek_tasks::{ObjectNavEnv, ObjectNavGenParams, TaskKind, objectnav_dataset};
    let mut rng = rand_pcg::Pcg64Mcg::new(11);
    let mut d = objectnav_dataset(
        &h.ctx.scene,
        &h.ctx.nav,
        &format!("homeseek/{}.glb", h.assets.name),
        n,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    d.resolve_goals().unwrap();
    let mut blind = TaskConfig::objectnav();
    blind.sensor.rgb = false;
    blind.sensor.depth = false;
    let mut env = ObjectNavEnv::new(&h.ctx, blind).unwrap();
    d.episodes
        .into_iter()
        .map(|e| {
            let demo = homeseek_tasks::shortest_path_demo(&mut env, &e).unwrap();
            let actions = demo.episode.reference_replay.unwrap()[1..]
                .iter()
                .map(|s| TaskKind::ObjectNav.action_by_name(&s.action).unwrap())
                .collect();
            (homeseek_client::EpisodeSpec::ObjectNav(e), actions)
        })
        .collect()
}

/// The first Pick-and-Place episode (seed 5) of the home, named as
/// `scene_id`, that the shortest-path demonstrator solves, with its actions.
pub fn pickplace_episode(
    h: &Home,
    scene_id: &str,
) -> (homeseek_client::EpisodeSpec, Vec<homeseek_tasks::Action>) {
    use homeseek_tasks::{
        PickPlaceEnv, PickPlaceGenParams, TaskKind, pickplace_dataset, pickplace_shortest_path_demo,
    };
    let mut rng = rand_pcg::Pcg64Mcg::new(5);
    let d = pickplace_dataset(
        &h.ctx.scene,
        &h.ctx.nav,
        scene_id,
        6,
        &PickPlaceGenParams::default(),
        &mut rng,
    )
    .unwrap();
    let mut blind = TaskConfig::pickplace();
    blind.sensor.rgb = false;
    blind.sensor.depth = false;
    let mut env = PickPlaceEnv::new(&h.ctx, blind).unwrap();
    d.episodes
        .into_iter()
        .find_map(|e| {
            let demo = pickplace_shortest_path_demo(&mut env, &e).ok()?;
            (demo.metrics.success == 1.0).then(|| {
                let a = demo.episode.reference_replay.unwrap()[1..]
                    .iter()
                    .map(|s| TaskKind::PickPlace.action_by_name(&s.action).unwrap())
                    .collect();
                (homeseek_client::EpisodeSpec::PickPlace(e), a)
            })
        })
        .expect("a solvable Pick-and-Place episode")
}

/// Plays `actions` (three turns on the spot first, 36 turns of 30°: the
/// same path, long enough for several chunks) through the client's session
/// as `recording_id`, 150 ms apart, and returns the chunks the page would
/// upload (the last marked so when the actions end the episode).
pub fn play_chunks(
    h: &Home,
    episode: &homeseek_client::EpisodeSpec,
    actions: &[homeseek_tasks::Action],
    recording_id: &str,
) -> Vec<homeseek_client::Chunk> {
    play_looking(h, episode, actions, recording_id, 36)
}

/// [`play_chunks`] with `looks` turns on the spot first (a multiple of 12
/// keeps ObjectNav's path).
pub fn play_looking(
    h: &Home,
    episode: &homeseek_client::EpisodeSpec,
    actions: &[homeseek_tasks::Action],
    recording_id: &str,
    looks: usize,
) -> Vec<homeseek_client::Chunk> {
    let mut s = homeseek_client::Session::start(
        &h.ctx,
        episode,
        homeseek_client::RecordingHeader::new(recording_id, episode, &h.assets.hashes(), 0.0),
    )
    .unwrap();
    let mut chunks = Vec::new();
    let looks = vec![homeseek_tasks::Action::TurnLeft; looks];
    for (k, &a) in looks.iter().chain(actions).enumerate() {
        if s.done() {
            break;
        }
        s.apply(a, (k + 1) as f64 * 150.0).unwrap();
        chunks.extend(s.take_chunk());
    }
    chunks.extend(s.take_chunk());
    chunks
}

/// A tiny HTTP/1.1 client for the server tests: one request per
/// connection, the status and the body.
pub mod http {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};

    /// What came back.
    #[derive(Debug)]
    pub struct Reply {
        pub status: u16,
        pub headers: String,
        pub body: Vec<u8>,
    }

    impl Reply {
        pub fn json(&self) -> serde_json::Value {
            serde_json::from_slice(&self.body).unwrap_or_else(|e| {
                panic!(
                    "status {}: not JSON ({e}): {}",
                    self.status,
                    String::from_utf8_lossy(&self.body)
                )
            })
        }
    }

    /// `method path` on `addr` with an optional bearer token and body.
    pub async fn request(
        addr: std::net::SocketAddr,
        method: &str,
        path: &str,
        token: Option<&str>,
        body: Option<&[u8]>,
    ) -> std::io::Result<Reply> {
        request_with(addr, method, path, token, body, "").await
    }

    /// [`request`] with more header lines (each ending in `\r\n`).
    pub async fn request_with(
        addr: std::net::SocketAddr,
        method: &str,
        path: &str,
        token: Option<&str>,
        body: Option<&[u8]>,
        extra: &str,
    ) -> std::io::Result<Reply> {
        let mut s = tokio::net::TcpStream::connect(addr).await?;
        let mut head =
            format!("{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n{extra}");
        if let Some(t) = token {
            head += &format!("Authorization: Bearer {t}\r\n");
        }
        if let Some(b) = body {
            head += &format!(
                "Content-Type: application/json\r\nContent-Length: {}\r\n",
                b.len()
            );
        }
        head += "\r\n";
        s.write_all(head.as_bytes()).await?;
        if let Some(b) = body {
            // A server may answer (413) and close before the body is all
            // sent: read its answer regardless.
            let _ = s.write_all(b).await;
        }
        let mut raw = Vec::new();
        s.read_to_end(&mut raw).await?;
        let split = raw
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .ok_or_else(|| std::io::Error::other("no header end"))?;
        let headers = String::from_utf8_lossy(&raw[..split]).into_owned();
        let status: u16 = headers
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| std::io::Error::other("no status"))?;
        let mut body = raw[split + 4..].to_vec();
        if headers
            .to_ascii_lowercase()
            .contains("transfer-encoding: chunked")
        {
            body = dechunk(&body);
        }
        Ok(Reply {
            status,
            headers,
            body,
        })
    }

    fn dechunk(mut b: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        loop {
            let Some(eol) = b.windows(2).position(|w| w == b"\r\n") else {
                return out;
            };
            let n = usize::from_str_radix(std::str::from_utf8(&b[..eol]).unwrap().trim(), 16)
                .unwrap_or(0);
            if n == 0 {
                return out;
            }
            out.extend_from_slice(&b[eol + 2..eol + 2 + n]);
            b = &b[eol + 2 + n + 2..];
        }
    }
}

/// A simulated participant: arrives from Prolific, consents, reads,
/// practises, plays each episode the server gives (the shortest path after
/// a look around, played natively through the client's session) uploading
/// every chunk as the page does, answers the feedback, and returns every
/// request's endpoint and latency.
pub mod crowd {
    use std::collections::BTreeMap;
    use std::net::SocketAddr;
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    use homeseek_client::EpisodeSpec;
    use homeseek_tasks::Action;
    use serde_json::{Value, json};

    use super::Home;
    use super::http::request;

    /// Each episode's chunks as a participant uploads them, by episode id.
    pub type Plays = BTreeMap<String, Vec<homeseek_client::Chunk>>;

    /// Every episode of `episodes` played once natively (`looks` turns on
    /// the spot, then its solving actions), before any clock starts: the
    /// simulated participants only send.
    pub fn plays(home: &Home, episodes: &[(EpisodeSpec, Vec<Action>)], looks: usize) -> Plays {
        episodes
            .iter()
            .map(|(e, a)| {
                (
                    e.episode_id().to_string(),
                    super::play_looking(home, e, a, "template", looks),
                )
            })
            .collect()
    }

    /// `(endpoint, latency)` of every request.
    pub type Timings = Vec<(&'static str, Duration)>;

    async fn call(
        addr: SocketAddr,
        times: &mut Timings,
        what: &'static str,
        method: &str,
        path: &str,
        token: Option<&str>,
        body: Option<Value>,
    ) -> Result<Value, String> {
        let bytes = body.map(|b| serde_json::to_vec(&b).unwrap());
        // A 429 is the server asking for patience: wait and resend.
        for _ in 0..50 {
            let t0 = Instant::now();
            let r = request(addr, method, path, token, bytes.as_deref())
                .await
                .map_err(|e| format!("{what}: {e}"))?;
            times.push((what, t0.elapsed()));
            if r.status == 429 {
                tokio::time::sleep(Duration::from_millis(200)).await;
                continue;
            }
            if !(200..300).contains(&r.status) {
                return Err(format!(
                    "{what}: {} {}",
                    r.status,
                    String::from_utf8_lossy(&r.body)
                ));
            }
            return Ok(r.json());
        }
        Err(format!("{what}: rate-limited 50 times"))
    }

    /// Runs participant `who` through study `study`, uploading each
    /// episode's chunks from `plays`; `pace` is the pause between two chunks
    /// (a person plays 30 steps in about 4 s).
    pub async fn participant(
        addr: SocketAddr,
        study: String,
        who: String,
        plays: Arc<Plays>,
        pace: Duration,
    ) -> Result<(Timings, usize), String> {
        let mut t = Vec::new();
        let a = call(
            addr,
            &mut t,
            "arrive",
            "POST",
            "/api/arrive",
            None,
            Some(json!({ "study": study, "query": {
                "PROLIFIC_PID": who, "STUDY_ID": study, "SESSION_ID": format!("{who}-1") } })),
        )
        .await?;
        let token = a["token"].as_str().ok_or("no token")?.to_string();
        let tk = Some(token.as_str());
        let mut f = call(
            addr,
            &mut t,
            "consent",
            "POST",
            "/api/consent",
            tk,
            Some(json!({ "agree": true })),
        )
        .await?;
        if f["stage"] == "instructions" {
            f = call(
                addr,
                &mut t,
                "instructions",
                "POST",
                "/api/instructions",
                tk,
                Some(json!({})),
            )
            .await?;
        }
        if f["stage"] == "training" {
            f = call(
                addr,
                &mut t,
                "training",
                "POST",
                "/api/training",
                tk,
                Some(json!({})),
            )
            .await?;
        }
        let mut episodes = 0;
        while f["stage"] == "task" {
            let e = &f["episode"];
            let id = e["recording_id"]
                .as_str()
                .ok_or("no recording id")?
                .to_string();
            let spec: EpisodeSpec =
                serde_json::from_value(e["spec"].clone()).map_err(|e| e.to_string())?;
            // The episode as played before the clock started, under this
            // assignment's id (the id is all that differs between players).
            let mut chunks = plays
                .get(spec.episode_id())
                .ok_or("an unknown episode")?
                .clone();
            for c in &mut chunks {
                c.header.recording_id = id.clone();
            }
            for c in &chunks {
                tokio::time::sleep(pace).await;
                call(
                    addr,
                    &mut t,
                    "chunk",
                    "POST",
                    "/api/chunks",
                    tk,
                    Some(serde_json::to_value(c).unwrap()),
                )
                .await?;
            }
            episodes += 1;
            f = call(addr, &mut t, "flow", "GET", "/api/flow", tk, None).await?;
        }
        if f["stage"] == "feedback" {
            f = call(
                addr,
                &mut t,
                "feedback",
                "POST",
                "/api/feedback",
                tk,
                Some(json!({ "difficulty": 2, "controls_ok": true })),
            )
            .await?;
        }
        if f["stage"] != "done" && f["stage"] != "unavailable" {
            return Err(format!("{who} ended at {}", f["stage"]));
        }
        Ok((t, episodes))
    }
}

#[allow(unused_imports)] // not every test file uses the server
pub use server::{ADMIN, Server, ok};

/// The server under test, as the HTTP tests, the restart test and the load
/// example run it.
pub mod server {
    use std::net::SocketAddr;
    use std::sync::Arc;

    use homeseek_collect::{Collector, RateLimit, Scenes, ServerConfig, Store};
    use homeseek_tasks::TaskConfig;
    use serde_json::{Value, json};

    use super::Home;
    use super::http::{Reply, request};

    /// The tests' admin token.
    pub const ADMIN: &str = "admin-token-for-the-tests";

    /// A collection server on loopback for a test, stopped by [`Server::stop`].
    pub struct Server {
        pub addr: SocketAddr,
        pub collector: Arc<Collector>,
        stop: Option<tokio::sync::oneshot::Sender<()>>,
        task: tokio::task::JoinHandle<std::io::Result<()>>,
    }

    impl Server {
        /// Serves `store` with the home's scene on a loopback port, the admin
        /// token [`ADMIN`], the rate limit `rate`.
        pub async fn start(store: Store, h: &Home, rate: RateLimit) -> Server {
            let mut scenes = Scenes::new();
            scenes
                .insert_assets(h.assets.clone(), &TaskConfig::objectnav())
                .unwrap();
            let mut config = ServerConfig::new(b"\0asm\x01\0\0\0".to_vec());
            config.admin_token = Some(ADMIN.into());
            config.rate = rate;
            let collector = Collector::new(store, scenes, config).await.unwrap();
            let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
            let addr = listener.local_addr().unwrap();
            let (tx, rx) = tokio::sync::oneshot::channel();
            let task = tokio::spawn(collector.clone().serve(listener, async {
                let _ = rx.await;
            }));
            Server {
                addr,
                collector,
                stop: Some(tx),
                task,
            }
        }

        pub async fn get(&self, path: &str, token: Option<&str>) -> Reply {
            request(self.addr, "GET", path, token, None).await.unwrap()
        }

        pub async fn post(&self, path: &str, token: Option<&str>, body: &Value) -> Reply {
            let b = serde_json::to_vec(body).unwrap();
            request(self.addr, "POST", path, token, Some(&b))
                .await
                .unwrap()
        }

        /// Arrives at `study` from a link with `query`, consents, reads and
        /// practises: the token and the flow at the first task episode.
        pub async fn enter(&self, study: &str, query: Value) -> (String, Value) {
            let a = ok(&self
                .post(
                    "/api/arrive",
                    None,
                    &json!({ "study": study, "query": query }),
                )
                .await);
            let t = a["token"].as_str().unwrap().to_string();
            ok(&self
                .post("/api/consent", Some(&t), &json!({ "agree": true }))
                .await);
            ok(&self.post("/api/instructions", Some(&t), &json!({})).await);
            let f = ok(&self.post("/api/training", Some(&t), &json!({})).await);
            (t, f)
        }

        pub async fn stop(mut self) -> Arc<Collector> {
            let _ = self.stop.take().unwrap().send(());
            self.task.await.unwrap().unwrap();
            self.collector
        }
    }

    /// The JSON of a 2xx answer; anything else fails the test with the body.
    pub fn ok(r: &Reply) -> Value {
        assert!(
            (200..300).contains(&r.status),
            "status {}: {}",
            r.status,
            String::from_utf8_lossy(&r.body)
        );
        r.json()
    }
}
