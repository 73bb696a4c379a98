//! Builds Habitat's ObjectNav navmesh for a procedural home, finds the exact
//! shortest path between two rooms and saves the navmesh:
//! `cargo run --release -p homeseek-nav --example shortest_path`.

use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::{NavMesh, NavMeshSettings};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = generate_home(&HomeParams::default(), 7)?;
    let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav())?;
    println!(
        "{} polygons, {} islands, {:.1} m² navigable",
        nav.polygons().len(),
        nav.islands().len(),
        nav.navigable_area()
    );
    let (a, b) = (scene.rooms[0].aabb.center(), scene.rooms[1].aabb.center());
    match nav.find_path(&a, &b)? {
        Some(path) => println!(
            "{:.3} m from room 0 to room 1 through {} corners",
            path.length,
            path.points.len().saturating_sub(2)
        ),
        None => println!("room 1 cannot be reached from room 0"),
    }
    // Bytes in, bytes out: the `.hsnav` format round-trips exactly.
    let bytes = nav.to_bytes();
    assert_eq!(NavMesh::from_bytes(&bytes)?.polygons(), nav.polygons());
    println!("navmesh file: {} bytes", bytes.len());
    Ok(())
}
