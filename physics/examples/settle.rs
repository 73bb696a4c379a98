//! Builds the physics world of a procedural home, lets it settle, and reports
//! its pickable objects: `cargo run --release -p homeseek-physics --example settle`.

use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_physics::{PhysicsSettings, PhysicsWorld};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = generate_home(&HomeParams::default(), 7)?;
    let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default())?;
    // Forty 50 ms ticks: two seconds of simulated time.
    for _ in 0..40 {
        world.step();
    }
    for o in world.objects() {
        let t = o.pose.translation.vector;
        println!(
            "object {} at ({:.2}, {:.2}, {:.2}){}",
            o.instance_id,
            t.x,
            t.y,
            t.z,
            if o.held { ", held" } else { "" }
        );
    }
    Ok(())
}
