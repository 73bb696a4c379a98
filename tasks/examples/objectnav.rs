//! Generates ObjectNav episodes in a procedural home, runs the shortest-path
//! demonstrator on one through the `Env` trait and replays its recording:
//! `cargo run --release -p homeseek-tasks --example objectnav`.

use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_tasks::{
    Env, ObjectNavEnv, ObjectNavGenParams, SceneContext, TaskConfig, objectnav_dataset, replay,
    shortest_path_demo,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = generate_home(&HomeParams::default(), 1)?;
    let mut config = TaskConfig::objectnav().with_resolution(128, 128);
    config.sensor.rgb = false; // navigation and measures only: fast
    config.sensor.depth = false;
    let ctx = SceneContext::new(scene, &config)?;
    let mut rng = rand_pcg::Pcg64Mcg::new(1);
    let mut dataset = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/home_000001.glb",
        5,
        &ObjectNavGenParams::default(),
        &mut rng,
    )?;
    dataset.resolve_goals()?;
    let mut env = ObjectNavEnv::new(&ctx, config)?;
    let episode = &dataset.episodes[0];
    let demo = shortest_path_demo(&mut env, episode)?;
    println!(
        "find a {}: success {}, SPL {:.3}, {} steps",
        episode.object_category, demo.metrics.success, demo.metrics.spl, demo.metrics.steps
    );
    let report = replay(&mut env, &demo.episode, 1e-4)?;
    assert!(report.first_divergence.is_none());
    println!(
        "replayed {} steps: poses agree; the Env says done = {}",
        report.steps,
        env.done()
    );
    Ok(())
}
