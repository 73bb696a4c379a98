//! Renders Habitat's ObjectNav camera (640×480, HFOV 79°, 0.88 m) in a
//! procedural home on the CPU and prints what it sees:
//! `cargo run --release -p homeseek-render --example view`.

use homeseek_geometry::Point3;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_render::{Camera, Rasterizer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = generate_home(&HomeParams::default(), 1)?;
    let raster = Rasterizer::new(&scene.mesh);
    let c = scene.rooms[0].aabb.center();
    let camera = Camera::from_agent(640, 480, 79.0, Point3::new(c.x, 0.0, c.z), 0.5, 0.0, 0.88)?;
    let frame = raster.render(&camera);
    let seen = frame.depth.iter().filter(|&&d| d > 0.0).count();
    let mean = frame.depth.iter().sum::<f32>() / seen.max(1) as f32;
    let mut ids: Vec<u32> = frame.semantic.clone();
    ids.sort_unstable();
    ids.dedup();
    println!(
        "{}x{}, fx {:.2}: {seen} pixels hit geometry at {mean:.2} m on average; {} instances in view",
        frame.width,
        frame.height,
        camera.fx,
        ids.iter().filter(|&&i| i != 0).count()
    );
    Ok(())
}
