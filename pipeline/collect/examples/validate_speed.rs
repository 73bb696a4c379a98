//! How fast a server validates ObjectNav recordings of 500 steps (the step
//! limit) on one core: replay through the client's session, the bit-for-bit
//! comparison of every step, the collection rule and the flags. The issue's
//! target is 20 such episodes per second per core.

use std::time::Instant;

use homeseek_client::{EpisodeSpec, Recording, RecordingHeader, SceneAssets, Session};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::NavMesh;
use homeseek_tasks::{Action, ObjectNavGenParams, TaskConfig, objectnav_dataset};

fn main() {
    let scene = generate_home(
        &HomeParams {
            rooms: 12,
            ..HomeParams::default()
        },
        7,
    )
    .unwrap();
    let nav = NavMesh::build(&scene.mesh, &TaskConfig::objectnav().navmesh).unwrap();
    let assets = SceneAssets::from_scene(&scene, &nav);
    let ctx = assets.context(&TaskConfig::objectnav()).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::new(1);
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/home.glb",
        1,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    d.resolve_goals().unwrap();
    let episode = EpisodeSpec::ObjectNav(d.episodes.remove(0));
    let hashes = assets.hashes();
    let mut s = Session::start(
        &ctx,
        &episode,
        RecordingHeader::new("speed", &episode, &hashes, 0.0),
    )
    .unwrap();
    // A wandering walk to the step limit: forward, and a turn every fifth step.
    let mut k = 0;
    while !s.done() {
        let a = if k % 5 == 4 {
            Action::TurnLeft
        } else {
            Action::MoveForward
        };
        s.apply(a, k as f64 * 143.0).unwrap();
        k += 1;
    }
    let rec = Recording {
        format: homeseek_client::RECORDING_FORMAT.into(),
        header: s.header().clone(),
        episode: episode.with_replay(s.steps().to_vec()),
    };
    let n = 20;
    let t0 = Instant::now();
    for _ in 0..n {
        let r = homeseek_collect::validate(&ctx, &hashes, &rec);
        assert_eq!(r.steps, rec.steps().len());
    }
    let per = t0.elapsed().as_secs_f64() / n as f64;
    // Baseline in the same run: the tasks crate's replay of the same steps
    // through an ObjectNavEnv keeping every measure (the behaviour metrics
    // too), as `homeseek replay --episodes` does.
    let mut config = TaskConfig::objectnav();
    config.sensor.rgb = false;
    config.sensor.depth = false;
    let mut env = homeseek_tasks::ObjectNavEnv::new(&ctx, config).unwrap();
    let EpisodeSpec::ObjectNav(with_replay) = &rec.episode else {
        unreachable!()
    };
    let t0 = Instant::now();
    for _ in 0..n {
        let r = homeseek_tasks::replay(&mut env, with_replay, 1e-3).unwrap();
        assert!(r.first_divergence.is_none());
    }
    let base = t0.elapsed().as_secs_f64() / n as f64;
    println!(
        "{{\"steps\": {}, \"ms_per_episode\": {:.1}, \"episodes_per_s_per_core\": {:.2}, \"baseline_replay_with_every_measure_ms\": {:.1}}}",
        rec.steps().len(),
        per * 1000.0,
        1.0 / per,
        base * 1000.0
    );
}
