//! `homeseek collect`: a crowdsourcing study end to end through the
//! `homeseek-collect` library: create a study from an episode dataset,
//! serve it (participants, uploads, validation by replay, review), export
//! the approved demonstrations as a dataset `homeseek train` reads.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use homeseek_client::{EpisodeSpec, SceneAssets};
use homeseek_collect::{Collector, RateLimit, Scenes, ServerConfig, Store, StudySpec};
use homeseek_nav::NavMesh;
use homeseek_tasks::TaskConfig;

use crate::episodes::episode_scene;
use crate::layout::DatasetLayout;
use crate::view::{default_wasm, read_episodes};

#[derive(Subcommand)]
pub enum CollectCommand {
    /// Create a study from an episode dataset (ObjectNav or Pick-and-Place).
    Study(StudyArgs),
    /// Serve the studies: participants' pages and uploads, validation by
    /// replay, the review page.
    Serve(ServeArgs),
    /// Write a study's approved demonstrations as a dataset (the layout
    /// `demos gen` writes), participants anonymised.
    Export(ExportArgs),
    /// Print a study's review decisions as CSV, to approve and reject on
    /// the platform (MTurk's batch columns: AssignmentId, WorkerId,
    /// Approve, Reject).
    Decisions(DecisionsArgs),
}

#[derive(Args)]
pub struct DecisionsArgs {
    /// The database: a SQLite file, or `postgres://...`.
    #[arg(long, default_value = "collect.db")]
    db: String,
    /// The study.
    #[arg(long)]
    study: String,
}

#[derive(Args)]
pub struct StudyArgs {
    /// The database: a SQLite file, or `postgres://...`.
    #[arg(long, default_value = "collect.db")]
    db: String,
    /// The study's id (1-64 of A-Z a-z 0-9 - _), as its address names it.
    #[arg(long)]
    id: String,
    /// The episodes: a dataset root (`{split}/{split}.json.gz` + `content/`)
    /// or one content `.json.gz`.
    #[arg(long)]
    episodes: PathBuf,
    /// The split of a dataset root.
    #[arg(long, default_value = "train")]
    split: String,
    /// The episode every participant practises on first (never kept; not
    /// offered as a study episode); by default the dataset's first.
    #[arg(long)]
    training: Option<String>,
    /// No practice episode.
    #[arg(long, conflicts_with = "training")]
    no_training: bool,
    /// Use at most this many episodes (after the training one).
    #[arg(long)]
    count: Option<usize>,
    /// Demonstrations wanted per episode.
    #[arg(long, default_value_t = 1)]
    quota: i64,
    /// Most episodes one participant may take in 24 hours.
    #[arg(long, default_value_t = 100)]
    per_day: i64,
    /// Most episodes one participant may take in all.
    #[arg(long, default_value_t = 1000)]
    total: i64,
    /// Task episodes per visit (an MTurk assignment, a Prolific session).
    #[arg(long, default_value_t = 1)]
    per_session: i64,
    /// Minutes a reserved episode waits for its participant.
    #[arg(long, default_value_t = 60)]
    reservation_minutes: i64,
    /// The completion code to hand out (Prolific's study code); by default
    /// one per visit.
    #[arg(long)]
    completion_code: Option<String>,
    /// A plain-text file with the consent text.
    #[arg(long)]
    consent: Option<PathBuf>,
    /// A plain-text file with the instructions.
    #[arg(long)]
    instructions: Option<PathBuf>,
}

#[derive(Args)]
pub struct ServeArgs {
    /// The database: a SQLite file, or `postgres://...`.
    #[arg(long, default_value = "collect.db")]
    db: String,
    /// The folder of the scenes the studies' episodes name.
    #[arg(long, default_value = "data/scene_datasets/homeseek")]
    scenes: PathBuf,
    /// Address to listen on (put a TLS proxy in front for MTurk or Prolific).
    #[arg(long, default_value = "127.0.0.1:8000")]
    listen: String,
    /// The client's wasm; found beside the binary's target folder by default.
    #[arg(long)]
    wasm: Option<PathBuf>,
    /// The admin token (at least 16 characters; also `HOMESEEK_ADMIN_TOKEN`);
    /// by default the one the database holds, made on first start.
    #[arg(long)]
    admin_token: Option<String>,
    /// Validation workers.
    #[arg(long, default_value_t = 2)]
    workers: usize,
    /// Requests per second per client (bursts of three times as many).
    #[arg(long, default_value_t = 20.0)]
    rate: f64,
}

#[derive(Args)]
pub struct ExportArgs {
    /// The database: a SQLite file, or `postgres://...`.
    #[arg(long, default_value = "collect.db")]
    db: String,
    /// The study.
    #[arg(long)]
    study: String,
    /// The dataset root to write (must not exist, or be empty).
    #[arg(long)]
    out: PathBuf,
    /// The split to write.
    #[arg(long, default_value = "train")]
    split: String,
}

pub fn run(c: CollectCommand) -> Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    match c {
        CollectCommand::Study(a) => rt.block_on(study(a)),
        CollectCommand::Serve(a) => rt.block_on(serve(a)),
        CollectCommand::Export(a) => rt.block_on(export(a)),
        CollectCommand::Decisions(a) => rt.block_on(async {
            let store = open(&a.db).await?;
            let csv = store.decisions_csv(&a.study).await?;
            store.close().await;
            print!("{csv}");
            Ok(())
        }),
    }
}

async fn open(db: &str) -> Result<Store> {
    Store::open(db)
        .await
        .with_context(|| format!("opening the database {db}"))
}

async fn study(a: StudyArgs) -> Result<()> {
    let mut episodes = read_episodes(&a.episodes, &a.split)?;
    if episodes.is_empty() {
        bail!("{}: no episodes", a.episodes.display());
    }
    let training = if a.no_training {
        None
    } else {
        let at = match &a.training {
            Some(id) => episodes
                .iter()
                .position(|e| e.episode_id() == id)
                .with_context(|| format!("{}: no episode {id:?}", a.episodes.display()))?,
            None => 0,
        };
        Some(episodes.remove(at).without_replay())
    };
    let episodes: Vec<EpisodeSpec> = episodes
        .into_iter()
        .take(a.count.unwrap_or(usize::MAX))
        .map(|e| e.without_replay())
        .collect();
    let read = |p: &Option<PathBuf>| -> Result<String> {
        p.as_ref().map_or(Ok(String::new()), |p| {
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))
        })
    };
    let spec = StudySpec {
        quota: a.quota,
        per_day: a.per_day,
        total: a.total,
        reservation_ms: a.reservation_minutes.saturating_mul(60_000),
        per_session: a.per_session,
        completion_code: a.completion_code.clone().unwrap_or_default(),
        consent: read(&a.consent)?,
        instructions: read(&a.instructions)?,
        training,
        ..StudySpec::new(a.id.clone())
    };
    let store = open(&a.db).await?;
    store
        .create_study(&spec, &episodes)
        .await
        .with_context(|| format!("creating study {}", a.id))?;
    store.close().await;
    println!(
        "study {}: {} {} episodes, {} demonstration(s) each{}",
        a.id,
        episodes.len(),
        episodes[0].task().name(),
        a.quota,
        spec.training
            .as_ref()
            .map(|t| format!(", practice on episode {}", t.episode_id()))
            .unwrap_or_default()
    );
    println!(
        "participants arrive at /study/{}?invite=CODE, or from MTurk or Prolific with their parameters",
        a.id
    );
    Ok(())
}

/// Loads every scene the studies name, from `dir`, as the page will fetch it.
fn load_scenes(dir: &Path, scene_ids: &[String]) -> Result<Scenes> {
    let config = TaskConfig::objectnav();
    let mut scenes = Scenes::new();
    for id in scene_ids {
        let scene = episode_scene(dir, "(study)", id)?;
        let nav = NavMesh::build(&scene.mesh, &config.navmesh)
            .with_context(|| format!("{id}: building the navmesh"))?;
        scenes
            .insert_assets(SceneAssets::from_scene(&scene, &nav), &config)
            .with_context(|| format!("{id}: preparing it for the browser"))?;
    }
    Ok(scenes)
}

async fn serve(a: ServeArgs) -> Result<()> {
    let wasm_path = a.wasm.clone().unwrap_or_else(default_wasm);
    let wasm = std::fs::read(&wasm_path).with_context(|| {
        format!(
            "reading the client's wasm {} (build it with `cargo build --release -p homeseek-client --target wasm32-unknown-unknown`)",
            wasm_path.display()
        )
    })?;
    let store = open(&a.db).await?;
    let ids = store.study_scenes().await?;
    let scenes = {
        let dir = a.scenes.clone();
        let ids = ids.clone();
        tokio::task::spawn_blocking(move || load_scenes(&dir, &ids)).await??
    };
    let mut config = ServerConfig::new(wasm);
    config.admin_token = a
        .admin_token
        .clone()
        .or_else(|| std::env::var("HOMESEEK_ADMIN_TOKEN").ok());
    config.workers = a.workers.max(1);
    if a.rate.is_nan() || a.rate <= 0.0 {
        bail!("--rate must be positive");
    }
    config.rate = RateLimit {
        per_second: a.rate,
        burst: 3.0 * a.rate,
    };
    let collector: Arc<Collector> = Collector::new(store, scenes, config).await?;
    let listener = tokio::net::TcpListener::bind(&a.listen)
        .await
        .with_context(|| format!("listening on {}", a.listen))?;
    let addr = listener.local_addr()?;
    println!(
        "homeseek collect: {} scene(s) for the studies in {}",
        ids.len(),
        a.db
    );
    println!(
        "participants: http://{addr}/study/<study>?invite=<code> (or MTurk's and Prolific's parameters)"
    );
    println!(
        "review: http://{addr}/admin (admin token {})",
        collector.admin_token()
    );
    use std::io::Write;
    std::io::stdout().flush().ok();
    collector
        .clone()
        .serve(listener, async {
            shutdown_signal().await;
            eprintln!("homeseek collect: stopping (finishing the requests in flight)");
        })
        .await?;
    collector.store().close().await;
    Ok(())
}

async fn shutdown_signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
        tokio::select! {
            _ = ctrl_c => {}
            _ = async { match term.as_mut() { Some(t) => { t.recv().await; } None => std::future::pending().await } } => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = ctrl_c.await;
    }
}

async fn export(a: ExportArgs) -> Result<()> {
    if a.out.exists()
        && std::fs::read_dir(&a.out)
            .with_context(|| format!("reading {}", a.out.display()))?
            .next()
            .is_some()
    {
        bail!("{} exists and is not empty", a.out.display());
    }
    let store = open(&a.db).await?;
    let e = store
        .export(&a.study)
        .await
        .with_context(|| format!("exporting study {}", a.study))?;
    store.close().await;
    // Written beside, then renamed: a reader never sees half a dataset.
    let tmp = a
        .out
        .with_extension(format!("partial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let layout = DatasetLayout::new(&tmp);
    layout.write_header(&a.split, &e.header)?;
    for (scene, bytes) in &e.content {
        layout.write_content(&a.split, scene, bytes)?;
    }
    if a.out.exists() {
        std::fs::remove_dir(&a.out).with_context(|| format!("replacing {}", a.out.display()))?;
    }
    std::fs::rename(&tmp, &a.out)
        .with_context(|| format!("moving the export into {}", a.out.display()))?;
    println!(
        "{} approved {} demonstrations by {} participants in {} home(s) -> {}",
        e.episodes,
        e.task.name(),
        e.participants,
        e.content.len(),
        a.out.display()
    );
    Ok(())
}
