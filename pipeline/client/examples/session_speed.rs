//! Native speed of what one browser tick does, on a 12-room home: an
//! ObjectNav turn through the session, its 640×480 frame, the HUD. The
//! browser bench (`cargo bench -p homeseek-pipeline --bench browser`)
//! measures the same in Chromium's wasm; this is its native baseline.

use std::time::Instant;

use homeseek_client::{EpisodeSpec, Key, RecordingHeader, SceneAssets, Session};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::NavMesh;
use homeseek_tasks::{ObjectNavGenParams, TaskConfig, objectnav_dataset};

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
    let header = RecordingHeader::new("bench", &episode, &assets.hashes(), 0.0);
    let mut s = Session::start(&ctx, &episode, header).unwrap();
    let (mut step, mut frame, mut hud) = (0.0, 0.0, 0.0);
    let n = 60;
    for k in 0..n {
        let key = if k % 12 < 6 {
            Key::TurnLeft
        } else {
            Key::TurnRight
        };
        s.press(key);
        s.release(key);
        let t0 = Instant::now();
        s.tick(k as f64).unwrap();
        let t1 = Instant::now();
        let f = s.frame_rgba(640, 480).unwrap();
        let t2 = Instant::now();
        let _ = serde_json::to_string(&s.hud()).unwrap();
        let t3 = Instant::now();
        assert_eq!(f.len(), 640 * 480 * 4);
        step += (t1 - t0).as_secs_f64();
        frame += (t2 - t1).as_secs_f64();
        hud += (t3 - t2).as_secs_f64();
    }
    let ms = |x: f64| x * 1000.0 / n as f64;
    println!(
        "{{\"step_ms\": {:.3}, \"frame_640x480_ms\": {:.3}, \"hud_ms\": {:.3}}}",
        ms(step),
        ms(frame),
        ms(hud)
    );
}
