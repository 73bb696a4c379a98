//! # homeseek-nav
//!
//! Navigation on homeseek scenes, `no_std` + `alloc`: a navmesh built with
//! Habitat's Recast settings (through the pure-Rust `rerecast` port, checked
//! by its authors against the C++ output), its islands, and the point
//! queries Habitat's `PathFinder` offers (`snap_point`, `is_navigable`,
//! random points, island radius, distance to obstacles).
//!
//! ```
//! use homeseek_geometry::procgen::{generate_home, HomeParams};
//! use homeseek_nav::{NavMesh, NavMeshSettings};
//! let scene = generate_home(&HomeParams::default(), 2).unwrap();
//! let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
//! let room = scene.rooms[0].aabb.center();
//! let on_floor = nav.snap_point(&room).unwrap();
//! println!("{} islands, {:.1} m² walkable", nav.islands().len(), nav.navigable_area());
//! # let _ = on_floor;
//! ```
#![no_std]

extern crate alloc;

pub mod detour;
pub mod error;
pub mod field;
pub mod file;
pub mod follower;
pub mod geodesic;
pub mod motion;
pub mod navmesh;
mod plane;
pub mod polymesh;
pub mod query;
pub mod settings;
mod visibility;
mod voxelize;
mod walk;

pub use error::NavError;
pub use field::GeodesicField;
pub use follower::{FollowerAction, GreedyGeodesicFollower};
pub use geodesic::{GeodesicPath, MultiGoalPath};
pub use navmesh::NavMesh;
pub use polymesh::{Island, PolyMesh, Polygon};
pub use query::{NavPoint, PROJECTION_EXTENTS};
pub use settings::NavMeshSettings;
