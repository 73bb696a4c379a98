//! A scan-sized scene from a procedural home: the 12-room home of seed 7
//! with every triangle split into 4^k (`Scene::subdivided`, k = 4 by
//! default: 1.77 M triangles, as many as a Matterport3D house), saved with
//! its semantics as `<out>/dense_home.glb` + `.semantic.json`. The same
//! surfaces and objects, so load time, memory, navmesh build and rendering
//! can be timed at a real scene's size against the home itself.
//!
//! `cargo run --release -p homeseek-geometry --example dense_home -- /tmp/dense 4`

use homeseek_geometry::formats::save_scene;
use homeseek_geometry::procgen::{HomeParams, generate_home};

fn main() {
    let mut args = std::env::args().skip(1);
    let out = std::path::PathBuf::from(args.next().unwrap_or_else(|| "dense_home".into()));
    let times: u32 = args.next().and_then(|k| k.parse().ok()).unwrap_or(4);
    let mut scene = generate_home(
        &HomeParams {
            rooms: 12,
            ..HomeParams::default()
        },
        7,
    )
    .unwrap();
    for _ in 0..times {
        scene = scene.subdivided();
    }
    scene.name = "dense_home".into();
    scene.validate().unwrap();
    let (glb, side) = save_scene(&scene, &out).unwrap();
    println!(
        "{} triangles: {} and {}",
        scene.mesh.num_triangles(),
        glb.display(),
        side.display()
    );
}
