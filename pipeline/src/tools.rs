//! `homeseek replay` (a demonstration dataset stepped through the Env, with
//! where it diverges and its behaviour beside the paper's people) and
//! `homeseek bench` (quick throughput figures as JSON).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_learn::{
    Policy, PolicyConfig, PolicyInput, Tensor, Trainer, TrainerConfig, Trajectory,
};
use homeseek_physics::{ObjectSpec, PhysicsSettings, PhysicsWorld};
use homeseek_render::gpu::GpuRasterizer;
use homeseek_render::{Camera, Outputs, Rasterizer};
use homeseek_tasks::{
    Action, Env, ObjectNavEnv, ObjectNavGenParams, PickPlaceDataset, PickPlaceEnv,
    PickPlaceGenParams, SceneContext, TaskConfig, objectnav_dataset, pickplace_dataset,
};
use rand_pcg::Pcg64Mcg;

use crate::episodes::{episode_scene, read_split};

#[derive(Args)]
pub struct ReplayArgs {
    /// A demonstration dataset root (`{split}/{split}.json.gz` + `content/`).
    #[arg(
        long,
        required_unless_present = "recording",
        conflicts_with = "recording"
    )]
    episodes: Option<PathBuf>,
    /// Browser recordings (`homeseek.recording` JSON, from `homeseek view
    /// --record` or the collection server) to replay and require bit for
    /// bit: every agent, sensor and object pose, collision, grab and drop.
    #[arg(long)]
    recording: Vec<PathBuf>,
    /// Its split.
    #[arg(long, default_value = "train")]
    split: String,
    /// Folder of the scenes.
    #[arg(long, default_value = "data/scene_datasets/homeseek")]
    scenes: PathBuf,
    /// Pick-and-Place episodes (physics replayed too).
    #[arg(long)]
    pickplace: bool,
    /// Position tolerance in metres (and heading in radians).
    #[arg(long, default_value_t = 1e-3)]
    tolerance: f32,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn replay(a: ReplayArgs) -> Result<()> {
    let Some(episodes) = a.episodes.clone() else {
        return replay_recordings(&a);
    };
    let mut reports = Vec::new();
    let mut diverged = 0usize;
    let (mut objectnav, mut pickplace) = (Vec::new(), Vec::new());
    if a.pickplace {
        let files = crate::layout::DatasetLayout::new(&episodes).content_files(&a.split)?;
        let mut cfg = TaskConfig::pickplace();
        cfg.sensor.rgb = false;
        cfg.sensor.depth = false;
        for f in files {
            let bytes = crate::layout::read_dataset_file(&f)?;
            let d = PickPlaceDataset::from_json_gz(&bytes, &f.display().to_string())?;
            let Some(first) = d.episodes.first() else {
                continue;
            };
            let scene = episode_scene(&a.scenes, &first.episode_id, &first.scene_id)?;
            let ctx = SceneContext::new(scene, &cfg)?;
            let mut env = PickPlaceEnv::new(&ctx, cfg.clone())?;
            for e in &d.episodes {
                let r = homeseek_tasks::replay(&mut env, e, a.tolerance)
                    .with_context(|| format!("{}: episode {}", f.display(), e.episode_id))?;
                diverged += usize::from(r.first_divergence.is_some());
                reports.push(serde_json::json!({
                    "scene": e.scene_id, "episode": e.episode_id, "steps": r.steps,
                    "first_divergence": r.first_divergence.map(|d| serde_json::json!({
                        "step": d.step, "position_error": d.position_error,
                        "heading_error": d.heading_error, "object_error": d.object_error })),
                    "max_object_error": r.max_object_error, "unplayed": r.unplayed,
                    "success": r.metrics.success,
                }));
                // The actions replayed, counted by id as evaluation counts
                // them (step 0 is the synthetic start).
                let mut counts = [0u64; 9];
                for step in e.reference_replay.iter().flatten().skip(1).take(r.steps) {
                    let id = cfg.kind.id(cfg.kind.action_by_name(&step.action)?)?;
                    if let Some(c) = counts.get_mut(id as usize) {
                        *c += 1;
                    }
                }
                pickplace.push((r.metrics, counts));
            }
        }
    } else {
        let (_, parts) = read_split(&episodes, &a.split)?;
        let mut cfg = TaskConfig::objectnav();
        cfg.sensor.rgb = false;
        cfg.sensor.depth = false;
        for (f, mut d) in parts {
            d.resolve_goals()?;
            let Some(first) = d.episodes.first() else {
                continue;
            };
            let scene = episode_scene(&a.scenes, &first.episode_id, &first.scene_id)?;
            let ctx = SceneContext::new(scene, &cfg)?;
            let mut env = ObjectNavEnv::new(&ctx, cfg.clone())?;
            for e in &d.episodes {
                let r = homeseek_tasks::replay(&mut env, e, a.tolerance)
                    .with_context(|| format!("{}: episode {}", f.display(), e.episode_id))?;
                diverged += usize::from(r.first_divergence.is_some());
                reports.push(serde_json::json!({
                    "scene": e.scene_id, "episode": e.episode_id, "steps": r.steps,
                    "first_divergence": r.first_divergence.map(|d| serde_json::json!({
                        "step": d.step, "position_error": d.position_error, "heading_error": d.heading_error })),
                    "max_position_error": r.max_position_error, "unplayed": r.unplayed,
                    "success": r.metrics.success, "spl": r.metrics.spl,
                }));
                objectnav.push(r.metrics);
            }
        }
    }
    if reports.is_empty() {
        bail!("{}: no episodes in split {:?}", episodes.display(), a.split);
    }
    let behaviour = if a.pickplace {
        pickplace_behaviour(&pickplace)
    } else {
        objectnav_behaviour(&objectnav)
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "episodes": reports.len(), "diverged": diverged, "replays": reports,
                "behaviour": behaviour.json,
            }))?
        );
    } else {
        for r in reports.iter().filter(|r| !r["first_divergence"].is_null()) {
            println!(
                "{} {}: diverges at step {}",
                r["scene"], r["episode"], r["first_divergence"]["step"]
            );
        }
        println!(
            "{} episodes replayed, {diverged} diverged (tolerance {})",
            reports.len(),
            a.tolerance
        );
        for line in behaviour.lines {
            println!("{line}");
        }
    }
    Ok(())
}

/// A dataset's measures as the paper's tables give them, beside the
/// paper's people: lines for the terminal and an object for `--json`.
struct Behaviour {
    lines: Vec<String>,
    json: serde_json::Value,
}

/// ObjectNav demonstrations as the paper's dataset table and Habitat-Web's
/// `compute_behavior_metrics` count them (the people's figures in
/// brackets), with the robot time Habitat-Web's `calculate_iw` prices.
fn objectnav_behaviour(ms: &[homeseek_tasks::EpisodeMetrics]) -> Behaviour {
    let a = homeseek_experiment::Aggregate::of(ms);
    let pct = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{:.1}%", 100.0 * x));
    let hours = ms.iter().map(|m| f64::from(m.locobot_seconds)).sum::<f64>() / 3600.0;
    let lines = vec![
        format!(
            "behaviour of the {} demonstrations, as the paper counts the people's (theirs in brackets):",
            a.episodes
        ),
        format!(
            "  success {} (88.9%), SPL {:.3} (0.399), {:.1} steps, {hours:.2} LoCoBot hours",
            pct(Some(a.success)),
            a.spl,
            a.steps
        ),
        format!(
            "  as Habitat-Web reads them off Habitat's map: occupancy coverage {} (17.9%), sight coverage {} (70.3%), exhaustive search {} (52.1%)",
            pct(a.habitat_occupancy_coverage),
            pct(a.habitat_sight_coverage),
            pct(a.habitat_exhaustive_search)
        ),
        format!(
            "  exact shares of the floor: sight coverage {}, exhaustive search {}",
            pct(Some(a.sight_coverage)),
            pct(Some(a.exhaustive_search))
        ),
        format!(
            "  peeks {} (13.8%), panoramic turns {} (5.1%), beelines {} (23.6%)",
            pct(Some(a.peeks)),
            pct(Some(a.panoramic_turns)),
            pct(Some(a.beeline))
        ),
    ];
    let mut json = serde_json::to_value(&a).unwrap_or_default();
    json["locobot_hours"] = serde_json::json!(hours);
    Behaviour { lines, json }
}

/// Pick-and-Place demonstrations (their final measures and action counts)
/// beside the paper's people (its dataset table: success 86.3%, SPL 21.2%,
/// occupancy coverage 26.5%, sight coverage 70.3% on MP3D), with the task's
/// phases.
fn pickplace_behaviour(ms: &[(homeseek_tasks::PickPlaceMetrics, [u64; 9])]) -> Behaviour {
    let (metrics, actions): (Vec<_>, Vec<_>) = ms.iter().cloned().unzip();
    let a = homeseek_experiment::PickPlaceAggregate::of(&metrics, &actions);
    let hours = metrics
        .iter()
        .map(|m| f64::from(m.locobot_seconds))
        .sum::<f64>()
        / 3600.0;
    let lines = vec![
        format!(
            "behaviour of the {} demonstrations, as the paper counts the people's (theirs in brackets):",
            a.episodes
        ),
        format!(
            "  success {:.1}% (86.3%), SPL {:.3} (0.212), {:.1} steps, {hours:.2} LoCoBot hours",
            100.0 * a.success,
            a.spl,
            a.steps
        ),
        format!(
            "  as Habitat-Web reads them off Habitat's map: occupancy coverage {:.1}% (26.5%), sight coverage {:.1}% (70.3%)",
            100.0 * a.habitat_occupancy_coverage,
            100.0 * a.habitat_sight_coverage
        ),
        format!(
            "  exact share of the floor: sight coverage {:.1}%",
            100.0 * a.sight_coverage
        ),
        format!(
            "  phases: found {:.1}%, picked {:.1}%, receptacle reached {:.1}%, placed {:.1}%",
            100.0 * a.found,
            100.0 * a.picked,
            100.0 * a.reached_receptacle,
            100.0 * a.placed
        ),
    ];
    let mut json = serde_json::to_value(&a).unwrap_or_default();
    json["locobot_hours"] = serde_json::json!(hours);
    Behaviour { lines, json }
}

/// Replays browser recordings natively through the client's own session
/// and requires every step bit for bit; fails naming the first recording,
/// step and field that does not reproduce.
fn replay_recordings(a: &ReplayArgs) -> Result<()> {
    let mut reports = Vec::new();
    for f in &a.recording {
        let bytes = crate::layout::read_dataset_file(f)?;
        let rec = homeseek_client::Recording::from_json(&bytes)
            .with_context(|| f.display().to_string())?;
        let file = episode_scene(&a.scenes, &rec.header.episode_id, &rec.header.scene_id)?;
        let config = TaskConfig::objectnav();
        let nav = homeseek_nav::NavMesh::build(&file.mesh, &config.navmesh)?;
        let assets = homeseek_client::SceneAssets::from_scene(&file, &nav);
        let ctx = assets.context(&config)?;
        let v = homeseek_client::verify(&ctx, &assets.hashes(), &rec)
            .with_context(|| f.display().to_string())?;
        reports.push(serde_json::json!({
            "file": f.display().to_string(), "recording": v.recording_id,
            "task": rec.header.task, "episode": rec.header.episode_id,
            "steps": v.steps, "bit_exact": true, "finished": v.finished,
            "success": v.result.success, "spl": v.result.spl,
        }));
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "recordings": reports }))?
        );
    } else {
        for r in &reports {
            println!(
                "{}: {} episode {}: {} steps reproduced bit for bit, success {}, SPL {:.3}",
                r["file"].as_str().unwrap_or_default(),
                r["task"].as_str().unwrap_or_default(),
                r["episode"],
                r["steps"],
                r["success"],
                r["spl"].as_f64().unwrap_or(0.0)
            );
        }
    }
    Ok(())
}

#[derive(Args)]
pub struct BenchArgs {
    /// Seconds per measurement (at least 0.2).
    #[arg(long, default_value_t = 2.0)]
    seconds: f64,
}

/// Runs `f` repeatedly for about `seconds`; returns calls per second.
fn rate(seconds: f64, mut f: impl FnMut()) -> f64 {
    let t0 = Instant::now();
    let mut n = 0u64;
    while n == 0 || t0.elapsed().as_secs_f64() < seconds {
        f();
        n += 1;
    }
    n as f64 / t0.elapsed().as_secs_f64()
}

/// Quick single-thread throughput figures of each layer, as one JSON
/// object (criterion benches in each crate give the careful numbers).
pub fn bench(a: BenchArgs) -> Result<()> {
    // One thread, as the figures say: the renderer would otherwise tile
    // frames over rayon's pool.
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()?
        .install(|| bench_one_thread(a))
}

fn bench_one_thread(a: BenchArgs) -> Result<()> {
    let s = a.seconds.max(0.2);
    let scene = generate_home(
        &HomeParams {
            rooms: 8,
            ..HomeParams::default()
        },
        7,
    )?;
    let homes = rate(s, || {
        std::hint::black_box(generate_home(&HomeParams::default(), 3).expect("home"));
    });
    let raster = Rasterizer::new(&scene.mesh);
    let c = scene.rooms[0].aabb.center();
    let frames = |w: u32, h: u32| -> Result<f64> {
        let cam = Camera::from_agent(
            w,
            h,
            79.0,
            homeseek_geometry::Point3::new(c.x, 0.0, c.z),
            0.3,
            0.0,
            0.88,
        )?;
        Ok(rate(s, || {
            std::hint::black_box(raster.render(&cam));
        }))
    };
    let (f128, f256, f640) = (frames(128, 128)?, frames(256, 256)?, frames(640, 480)?);
    // The wgpu backend in batches of 64, where an adapter exists.
    let gpu = match GpuRasterizer::new(&scene.mesh) {
        Ok(gpu) => {
            let batch = |w: u32, h: u32| -> Result<f64> {
                let cams = (0..64)
                    .map(|k| {
                        Camera::from_agent(
                            w,
                            h,
                            79.0,
                            homeseek_geometry::Point3::new(c.x, 0.0, c.z),
                            k as f32 * 0.1,
                            0.0,
                            0.88,
                        )
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                let mut err = None;
                let per_s = rate(s, || {
                    if let Err(e) = gpu.render_batch(&cams, Outputs::ALL) {
                        err = Some(e);
                    }
                });
                match err {
                    Some(e) => Err(e.into()),
                    None => Ok(per_s * 64.0),
                }
            };
            serde_json::json!({
                "adapter": gpu.adapter_name(),
                "batch": 64,
                "fps": { "128x128": batch(128, 128)?, "256x256": batch(256, 256)? },
            })
        }
        Err(e) => serde_json::json!({ "unavailable": e.to_string() }),
    };
    let cfg = TaskConfig::objectnav().with_resolution(128, 128);
    let ctx = SceneContext::new(scene.clone(), &cfg)?;
    let mut rng = Pcg64Mcg::new(1);
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/b.glb",
        5,
        &ObjectNavGenParams::default(),
        &mut rng,
    )?;
    d.resolve_goals()?;
    let mut env = ObjectNavEnv::new(&ctx, cfg.clone())?;
    env.reset(&d.episodes[0])?;
    let mut k = 0u32;
    let env_rate = rate(s, || {
        if env.done() {
            env.reset(&d.episodes[0]).expect("reset");
        }
        k = k.wrapping_add(1);
        std::hint::black_box(env.step_id(1 + k % 3).expect("step"));
    });
    // Pick-and-Place with physics and RGB-D 128x128 in the same home.
    let pp = TaskConfig::pickplace().with_resolution(128, 128);
    let pctx = SceneContext::new(scene.clone(), &pp)?;
    let pd = pickplace_dataset(
        &pctx.scene,
        &pctx.nav,
        "homeseek/b.glb",
        3,
        &PickPlaceGenParams::default(),
        &mut Pcg64Mcg::new(4),
    )?;
    let first = pd
        .episodes
        .first()
        .context("the benchmark home has no Pick-and-Place episode")?;
    let mut pp_env = PickPlaceEnv::new(&pctx, pp)?;
    pp_env.reset(first)?;
    let moves = [
        Action::MoveForward,
        Action::MoveBackward,
        Action::TurnLeft,
        Action::TurnRight,
    ];
    let mut k = 0usize;
    let pp_rate = rate(s, || {
        if pp_env.done() {
            pp_env.reset(first).expect("reset");
        }
        k = k.wrapping_add(1);
        std::hint::black_box(pp_env.step(moves[k % 4]).expect("step"));
    });
    let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default())?;
    let mut id = 10_000;
    for room in &scene.rooms {
        for j in 0..6 {
            let p = room.aabb.center();
            let pose = homeseek_geometry::Pose::from_parts(
                homeseek_geometry::Vector3::new(
                    p.x + 0.3 * j as f32 - 0.8,
                    1.0 + 0.2 * j as f32,
                    p.z,
                )
                .into(),
                Default::default(),
            );
            if world
                .spawn(ObjectSpec::cuboid(
                    homeseek_geometry::InstanceId(id),
                    homeseek_geometry::ObjectCategory::Box,
                    homeseek_geometry::Vector3::new(0.08, 0.08, 0.08),
                    pose,
                ))
                .is_ok()
            {
                id += 1;
            }
        }
    }
    let objects = world.objects().len();
    let ticks = rate(s, || world.step());
    let mut pc = PolicyConfig::objectnav();
    pc.image_size = [64, 64];
    let policy = Policy::<f32>::new(&pc, &mut Pcg64Mcg::new(2))?;
    let (t, n) = (32usize, 8usize);
    let rows = t * n;
    let mut rr = Pcg64Mcg::new(3);
    let img = |ch: usize, rr: &mut Pcg64Mcg| {
        homeseek_learn::init::uniform(rr, vec![rows, ch, 64, 64], 0.5)
    };
    let traj = Trajectory {
        input: PolicyInput {
            steps: rows,
            envs: 1,
            rgb: Some(img(3, &mut rr)),
            depth: Some(img(1, &mut rr)),
            semantic_mask: Some(img(1, &mut rr)),
            gps: Some(Tensor::zeros(vec![rows, 2])),
            compass: Some(vec![0.0; rows]),
            goal: Some(vec![0; rows]),
            prev_action: vec![6; rows],
            instruction: None,
            masks: (0..rows).map(|i| if i == 0 { 0.0 } else { 1.0 }).collect(),
        },
        labels: (0..rows).map(|i| i % 6).collect(),
        weights: vec![1.0; rows],
    };
    let mut trainer = Trainer::new(TrainerConfig {
        chunk: t,
        envs: 1,
        ..TrainerConfig::default()
    })?;
    let mut p2 = policy.clone();
    let t0 = Instant::now();
    let stats = trainer.train_epoch(&mut p2, std::slice::from_ref(&traj))?;
    let train_rate = rows as f64 / t0.elapsed().as_secs_f64();
    let _ = stats;
    println!(
        "{}",
        serde_json::to_string_pretty(&serde_json::json!({
            "threads": 1,
            "procgen_homes_per_s": homes,
            "render_fps": { "128x128": f128, "256x256": f256, "640x480": f640 },
            "render_gpu": gpu,
            "objectnav_env_steps_per_s_rgbd_128": env_rate,
            "pickplace_env_steps_per_s_rgbd_128": pp_rate,
            "physics_ticks_per_s": { "objects": objects, "ticks_per_s": ticks },
            "bc_train_timesteps_per_s_objectnav_policy_64": train_rate,
        }))?
    );
    Ok(())
}
