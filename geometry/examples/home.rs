//! Generates a procedural home, saves it as `.glb` + `.semantic.json`, loads
//! it back and casts a ray: `cargo run --release -p homeseek-geometry --example home`.

use homeseek_geometry::formats::{LoadLimits, load_scene, save_scene};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{ObjectCategory, Point3, RayCaster, Vector3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = generate_home(
        &HomeParams {
            rooms: 6,
            ..HomeParams::default()
        },
        42,
    )?;
    println!(
        "{}: {} rooms, {} objects, {} triangles",
        scene.name,
        scene.rooms.len(),
        scene.objects.len(),
        scene.mesh.num_triangles()
    );
    let dir = std::env::temp_dir().join("homeseek-example-home");
    let (glb, sidecar) = save_scene(&scene, &dir)?;
    let back = load_scene(&glb, None, &LoadLimits::default())?;
    assert_eq!(back, scene);
    println!(
        "saved and reloaded {} and {}",
        glb.display(),
        sidecar.display()
    );
    let chairs = scene.objects_of(ObjectCategory::Chair).count();
    let c = scene.rooms[0].aabb.center();
    let eye = Point3::new(c.x, 0.88, c.z);
    let hit = RayCaster::new(&scene.mesh).cast(&eye, &Vector3::new(0.0, 0.0, -1.0), 20.0)?;
    match hit {
        Some(h) => println!(
            "{chairs} chairs; looking along -Z from the first room: {:.2} m to instance {}",
            h.distance, h.instance_id
        ),
        None => println!("{chairs} chairs; nothing along -Z"),
    }
    Ok(())
}
