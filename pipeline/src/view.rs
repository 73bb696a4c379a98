//! `homeseek view`: the browser client served locally, without a database:
//! walk a scene's episodes (ObjectNav and Pick-and-Place) from the keyboard,
//! and replay recordings and demonstrations beside a top-down map. The
//! recordings a browser makes here are checked by replay as they complete
//! and offered for replay at once (and written to `--record DIR`).

use std::collections::BTreeMap;
use std::io::Write;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result, bail};
use clap::Args;
use homeseek_client::{
    AssetHashes, Chunk, EpisodeSpec, Recording, RecordingHeader, SceneAssets, Task, web,
};
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_nav::NavMesh;
use homeseek_tasks::{
    ObjectNavDataset, ObjectNavGenParams, PickPlaceDataset, PickPlaceGenParams, SceneContext,
    TaskConfig, objectnav_dataset, pickplace_dataset,
};
use rand_pcg::Pcg64Mcg;

use crate::http::{Request, Response, serve};
use crate::layout::{DatasetLayout, read_dataset_file};

#[derive(Args)]
pub struct ViewArgs {
    /// The scene: a `.glb` with its `<name>.semantic.json` beside it.
    scene: PathBuf,
    /// Episodes of this scene: a dataset root (`{split}/{split}.json.gz` +
    /// `content/`) or one content `.json.gz`, ObjectNav or Pick-and-Place.
    /// Episodes with a `reference_replay` are offered for replay too.
    /// Without any, a few of each task are generated.
    #[arg(long)]
    episodes: Vec<PathBuf>,
    /// The split of dataset roots.
    #[arg(long, default_value = "train")]
    split: String,
    /// Recordings (`homeseek.recording` JSON) to replay.
    #[arg(long)]
    replay: Vec<PathBuf>,
    /// Write the recordings made in the browser here, as `<id>.json`.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Episodes of each task to generate when none are given.
    #[arg(long, default_value_t = 4)]
    count: usize,
    /// Seed of the generated episodes.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Address to listen on (loopback by default: nothing here is meant for a network).
    #[arg(long, default_value = "127.0.0.1:8000")]
    listen: String,
    /// The client's wasm (`cargo build --release -p homeseek-client --target
    /// wasm32-unknown-unknown`); found beside the binary's target folder by default.
    #[arg(long)]
    wasm: Option<PathBuf>,
}

/// An entry of the page's menu.
struct Entry {
    id: String,
    label: String,
}

/// What the viewer serves, built once at start.
struct Site {
    scene: String,
    assets: SceneAssets,
    hashes: AssetHashes,
    ctx: SceneContext,
    wasm: Vec<u8>,
    wasm_gz: Vec<u8>,
    episodes: BTreeMap<Task, Vec<(Entry, EpisodeSpec)>>,
    /// Replays: the entry, the recording JSON, and whether it must match exactly.
    replays: Mutex<Vec<(Entry, Vec<u8>, bool)>>,
    /// Chunks of recordings in progress, by recording id and sequence number.
    uploads: Mutex<BTreeMap<String, BTreeMap<u32, Chunk>>>,
    record: Option<PathBuf>,
}

/// The wasm's default place: `target/wasm32-unknown-unknown/release/`
/// beside the `target/release/` the binary runs from, else under the
/// current folder's `target/`.
pub(crate) fn default_wasm() -> PathBuf {
    let rel = Path::new("wasm32-unknown-unknown/release").join(web::WASM_NAME);
    std::env::current_exe()
        .ok()
        .and_then(|exe| Some(exe.parent()?.parent()?.join(&rel)))
        .filter(|p| p.exists())
        .unwrap_or_else(|| Path::new("target").join(&rel))
}

pub fn view(a: ViewArgs) -> Result<()> {
    check_scene_path(&a.scene)?;
    let wasm_path = a.wasm.clone().unwrap_or_else(default_wasm);
    let wasm = std::fs::read(&wasm_path).with_context(|| {
        format!(
            "reading the client's wasm {} (build it with `cargo build --release -p homeseek-client --target wasm32-unknown-unknown`, \
             after `rustup target add wasm32-unknown-unknown`)",
            wasm_path.display()
        )
    })?;
    let site = Arc::new(build_site(&a, wasm)?);
    let listener =
        TcpListener::bind(&a.listen).with_context(|| format!("listening on {}", a.listen))?;
    let addr = listener.local_addr()?;
    println!(
        "homeseek view: {} ({} ObjectNav, {} Pick-and-Place episodes, {} replays)",
        site.scene,
        site.episodes[&Task::ObjectNav].len(),
        site.episodes[&Task::PickPlace].len(),
        site.replays.lock().expect("not poisoned").len()
    );
    println!("open http://{addr}/");
    std::io::stdout().flush().ok();
    let handler = {
        let site = site.clone();
        Arc::new(move |req: Request| handle(&site, req))
    };
    serve(listener, homeseek_client::MAX_CHUNK_BYTES, handler)?;
    Ok(())
}

fn build_site(a: &ViewArgs, wasm: Vec<u8>) -> Result<Site> {
    let scene = load_scene(&a.scene, None, &LoadLimits::default())
        .with_context(|| format!("loading {}", a.scene.display()))?;
    let name = scene.name.clone();
    let config = TaskConfig::objectnav();
    let nav = NavMesh::build(&scene.mesh, &config.navmesh)
        .with_context(|| format!("{}: building the navmesh", a.scene.display()))?;
    let assets = SceneAssets::from_scene(&scene, &nav);
    let ctx = assets.context(&config)?;
    let hashes = assets.hashes();
    let scene_file = format!("{name}.glb");
    let mut episodes: BTreeMap<Task, Vec<(Entry, EpisodeSpec)>> = BTreeMap::new();
    episodes.insert(Task::ObjectNav, Vec::new());
    episodes.insert(Task::PickPlace, Vec::new());
    let mut replays = Vec::new();
    for root in &a.episodes {
        let all = read_episodes(root, &a.split)?;
        let total = all.len();
        let mut kept = 0;
        for spec in all {
            if spec.scene_id().rsplit('/').next() != Some(scene_file.as_str()) {
                continue;
            }
            kept += 1;
            let id = spec.episode_id().to_string();
            if let Some(steps) = spec.reference_replay().filter(|s| !s.is_empty()) {
                let rec = Recording {
                    format: homeseek_client::RECORDING_FORMAT.into(),
                    header: synthetic_header(&spec, &hashes),
                    episode: spec.with_replay(steps.to_vec()),
                };
                replays.push((
                    Entry {
                        id: id.clone(),
                        label: format!(
                            "{} demonstration {id} ({} steps)",
                            spec.task().name(),
                            steps.len() - 1
                        ),
                    },
                    rec.to_json().into_bytes(),
                    false,
                ));
            }
            let label = label(&spec);
            episodes
                .get_mut(&spec.task())
                .expect("both tasks")
                .push((Entry { id, label }, spec.without_replay()));
        }
        if kept == 0 {
            eprintln!(
                "homeseek view: none of the {total} episodes of {} is in {scene_file}",
                root.display()
            );
        }
    }
    if a.episodes.is_empty() {
        let mut rng = Pcg64Mcg::new(u128::from(a.seed) | 1);
        let scene_id = format!("homeseek/{scene_file}");
        let mut on = objectnav_dataset(
            &ctx.scene,
            &ctx.nav,
            &scene_id,
            a.count,
            &ObjectNavGenParams::default(),
            &mut rng,
        )?;
        on.resolve_goals()?;
        for e in on.episodes {
            let spec = EpisodeSpec::ObjectNav(e);
            episodes.get_mut(&Task::ObjectNav).expect("both").push((
                Entry {
                    id: spec.episode_id().into(),
                    label: label(&spec),
                },
                spec,
            ));
        }
        // Scenes without pickable objects and receptacles have no
        // Pick-and-Place episodes; ObjectNav still runs.
        if let Ok(pp) = pickplace_dataset(
            &ctx.scene,
            &ctx.nav,
            &scene_id,
            a.count,
            &PickPlaceGenParams::default(),
            &mut rng,
        ) {
            for e in pp.episodes {
                let spec = EpisodeSpec::PickPlace(e);
                episodes.get_mut(&Task::PickPlace).expect("both").push((
                    Entry {
                        id: spec.episode_id().into(),
                        label: label(&spec),
                    },
                    spec,
                ));
            }
        }
    }
    for f in &a.replay {
        let bytes = read_dataset_file(f)?;
        let rec = Recording::from_json(&bytes).with_context(|| format!("{}", f.display()))?;
        replays.push((
            Entry {
                id: rec.header.recording_id.clone(),
                label: format!(
                    "{} recording {} of episode {}",
                    rec.header.task.name(),
                    rec.header.recording_id,
                    rec.header.episode_id
                ),
            },
            bytes,
            true,
        ));
    }
    if let Some(dir) = &a.record {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let wasm_gz = gzip(&wasm);
    Ok(Site {
        scene: name,
        assets,
        hashes,
        ctx,
        wasm,
        wasm_gz,
        episodes,
        replays: Mutex::new(replays),
        uploads: Mutex::new(BTreeMap::new()),
        record: a.record.clone(),
    })
}

fn label(spec: &EpisodeSpec) -> String {
    match spec {
        EpisodeSpec::ObjectNav(e) => format!("{}: find a {}", e.episode_id, e.object_category),
        EpisodeSpec::PickPlace(e) => {
            format!("{}: {}", e.episode_id, e.instruction.instruction_text)
        }
    }
}

/// The header a dataset's demonstration is replayed under: this scene's
/// hashes (the dataset names its scene by id only), no client time.
fn synthetic_header(spec: &EpisodeSpec, hashes: &AssetHashes) -> RecordingHeader {
    RecordingHeader::new(sanitize(spec.episode_id()), spec, hashes, 0.0)
}

fn sanitize(id: &str) -> String {
    let s: String = id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.:".contains(c) {
                c
            } else {
                '_'
            }
        })
        .take(128)
        .collect();
    if s.is_empty() { "episode".into() } else { s }
}

/// Every episode of a dataset root's split, or of one content file; the
/// task is told by the first episode's fields (an `instruction` is
/// Pick-and-Place's).
pub(crate) fn read_episodes(path: &Path, split: &str) -> Result<Vec<EpisodeSpec>> {
    let files = if path.is_dir() {
        let layout = DatasetLayout::new(path);
        let mut f = vec![layout.split_file(split)];
        if layout.content_dir(split).is_dir() {
            f.extend(layout.content_files(split)?);
        }
        f
    } else {
        vec![path.to_path_buf()]
    };
    let mut out = Vec::new();
    for f in files {
        let bytes = read_dataset_file(&f)?;
        let what = f.display().to_string();
        let text = homeseek_tasks::ObjectNavDataset::from_json_gz(&bytes, &what);
        let is_pp = match &text {
            Ok(d) => d.episodes.first().is_some_and(|e| {
                e.extra.contains_key("objects") || e.extra.contains_key("instruction")
            }),
            Err(_) => true,
        };
        if is_pp {
            let d = PickPlaceDataset::from_json_gz(&bytes, &what)?;
            out.extend(d.episodes.into_iter().map(EpisodeSpec::PickPlace));
        } else {
            let mut d: ObjectNavDataset = text?;
            d.resolve_goals()?;
            out.extend(d.episodes.into_iter().map(EpisodeSpec::ObjectNav));
        }
    }
    Ok(out)
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(bytes).expect("writing to memory");
    e.finish().expect("writing to memory")
}

fn json(v: serde_json::Value) -> Response {
    Response::ok("application/json", v.to_string())
}

fn handle(site: &Site, req: Request) -> Response {
    let path = req.path.trim_start_matches('/');
    match (req.method.as_str(), path) {
        ("GET", "" | "index.html") => Response::ok("text/html; charset=utf-8", web::INDEX_HTML),
        ("GET", "client.js") => Response::ok("text/javascript; charset=utf-8", web::CLIENT_JS),
        ("GET", "style.css") => Response::ok("text/css; charset=utf-8", web::STYLE_CSS),
        ("GET", p) if p == web::WASM_NAME => {
            let mut r = Response::ok(
                "application/wasm",
                if req.gzip {
                    site.wasm_gz.clone()
                } else {
                    site.wasm.clone()
                },
            );
            r.gzipped = req.gzip;
            r
        }
        ("GET", "data/scene.glb") => Response::ok("model/gltf-binary", site.assets.glb.clone()),
        ("GET", "data/scene.semantic.json") => {
            Response::ok("application/json", site.assets.semantic.clone())
        }
        ("GET", "data/scene.hsnav") => {
            Response::ok("application/octet-stream", site.assets.navmesh.clone())
        }
        ("GET", "api/manifest") => manifest(site),
        ("GET", p) if p.starts_with("api/episodes/") => {
            let mut parts = p["api/episodes/".len()..].split('/');
            let task = match parts.next() {
                Some("objectnav") => Task::ObjectNav,
                Some("pickplace") => Task::PickPlace,
                _ => return Response::error(404, "no such task"),
            };
            let index: Option<usize> = parts.next().and_then(|i| i.parse().ok());
            match index.and_then(|i| site.episodes[&task].get(i)) {
                Some((_, spec)) => json(serde_json::to_value(spec).expect("serialises")),
                None => Response::error(404, format!("no {} episode {:?}", task.name(), index)),
            }
        }
        ("GET", p) if p.starts_with("api/replays/") => {
            let index: Option<usize> = p["api/replays/".len()..].parse().ok();
            let replays = site.replays.lock().expect("not poisoned");
            match index.and_then(|i| replays.get(i)) {
                Some((_, bytes, _)) => Response::ok("application/json", bytes.clone()),
                None => Response::error(404, format!("no replay {index:?}")),
            }
        }
        ("POST", "api/chunks") => take_chunk(site, &req.body),
        (_, p) if p.starts_with("api/") || p.starts_with("data/") => {
            Response::error(405, format!("{} {} is not served", req.method, req.path))
        }
        _ => Response::error(404, format!("{} not found", req.path)),
    }
}

fn manifest(site: &Site) -> Response {
    let list = |t: Task| -> Vec<serde_json::Value> {
        site.episodes[&t]
            .iter()
            .map(|(e, _)| serde_json::json!({ "id": e.id, "label": e.label }))
            .collect()
    };
    let replays: Vec<serde_json::Value> = site
        .replays
        .lock()
        .expect("not poisoned")
        .iter()
        .map(|(e, _, exact)| serde_json::json!({ "id": e.id, "label": e.label, "exact": exact }))
        .collect();
    json(serde_json::json!({
        "scene": {
            "name": site.scene,
            "glb": "data/scene.glb",
            "semantic": "data/scene.semantic.json",
            "navmesh": "data/scene.hsnav",
            "hashes": site.hashes,
        },
        "episodes": { "objectnav": list(Task::ObjectNav), "pickplace": list(Task::PickPlace) },
        "replays": replays,
    }))
}

/// Takes one chunk: a resent chunk is acknowledged again (not stored
/// twice); one that differs from what that number holds is refused. When
/// the last chunk is in, the recording is assembled, checked by replay and
/// offered for replay (and written to `--record`).
fn take_chunk(site: &Site, body: &[u8]) -> Response {
    let chunk = match Chunk::from_json(body) {
        Ok(c) => c,
        Err(e) => return Response::error(400, e),
    };
    let id = chunk.header.recording_id.clone();
    let episode = site.episodes[&chunk.header.task]
        .iter()
        .find(|(e, _)| e.id == chunk.header.episode_id)
        .map(|(_, s)| s.clone());
    let Some(episode) = episode else {
        return Response::error(
            422,
            format!(
                "recording {id}: no {} episode {:?} here",
                chunk.header.task.name(),
                chunk.header.episode_id
            ),
        );
    };
    let complete = {
        let mut uploads = site.uploads.lock().expect("not poisoned");
        let chunks = uploads.entry(id.clone()).or_default();
        if let Some(first) = chunks.values().next()
            && first.header != chunk.header
        {
            return Response::error(
                409,
                format!(
                    "recording {id}: chunk {} has another header than the chunks before",
                    chunk.seq
                ),
            );
        }
        match chunks.get(&chunk.seq) {
            Some(have) if *have == chunk => {
                return json(
                    serde_json::json!({ "ok": true, "recording_id": id, "seq": chunk.seq, "duplicate": true }),
                );
            }
            Some(_) => {
                return Response::error(
                    409,
                    format!(
                        "recording {id}: chunk {} was already received with other content",
                        chunk.seq
                    ),
                );
            }
            None => {}
        }
        chunks.insert(chunk.seq, chunk.clone());
        let all: Vec<Chunk> = chunks.values().cloned().collect();
        if all.iter().any(|c| c.last)
            && all.len() == all.iter().map(|c| c.seq).max().unwrap_or(0) as usize + 1
        {
            uploads.remove(&id);
            Some(all)
        } else {
            None
        }
    };
    let mut answer = serde_json::json!({ "ok": true, "recording_id": id, "seq": chunk.seq });
    if let Some(all) = complete {
        let checked = Recording::assemble(&episode, &all).and_then(|rec| {
            let v = homeseek_client::verify(&site.ctx, &site.hashes, &rec)?;
            Ok((rec, v))
        });
        match checked {
            Ok((rec, v)) => {
                let bytes = rec.to_json().into_bytes();
                if let Some(dir) = &site.record
                    && let Err(e) = write_atomic(&dir.join(format!("{id}.json")), &bytes)
                {
                    return Response::error(500, format!("recording {id}: {e:#}"));
                }
                site.replays.lock().expect("not poisoned").push((
                    Entry {
                        id: id.clone(),
                        label: format!(
                            "{} recording {id} of episode {} (success {})",
                            rec.header.task.name(),
                            rec.header.episode_id,
                            v.result.success
                        ),
                    },
                    bytes,
                    true,
                ));
                answer["verified"] = serde_json::to_value(&v).expect("serialises");
            }
            Err(e) => {
                eprintln!("homeseek view: recording {id} rejected: {e}");
                answer["verified"] = serde_json::Value::Null;
                answer["rejected"] = serde_json::json!(e.to_string());
            }
        }
    }
    json(answer)
}

/// Writes `bytes` to a temporary file beside `path`, then renames it: a
/// reader never sees half a recording.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming onto {}", path.display()))?;
    Ok(())
}

/// Refuses a scene path that is not a `.glb`/`.gltf`/`.obj` up front.
fn check_scene_path(p: &Path) -> Result<()> {
    match p.extension().and_then(|e| e.to_str()) {
        Some("glb" | "gltf" | "obj") => Ok(()),
        _ => bail!("{}: a scene is a .glb, .gltf or .obj file", p.display()),
    }
}
