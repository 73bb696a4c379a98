//! # homeseek-geometry
//!
//! Math types, triangle meshes and semantic scenes for homeseek, plus the
//! procedural homes that serve as its embedded dataset and (behind the
//! default `std` feature) the scene file formats: glTF 2.0 / GLB, OBJ and the
//! JSON semantic sidecar.
//!
//! The core is `no_std` + `alloc` and does no I/O: file formats take and
//! return bytes (the path-taking helpers live behind `std`). Everything is
//! deterministic given a seed; trigonometry uses `libm` so that native and
//! wasm32 builds produce the same bits.
//!
//! Conventions are Habitat's: Y up, the agent faces -Z, metres, `f32`,
//! quaternions `[x, y, z, w]` in files.
//!
//! ```
//! use homeseek_geometry::{procgen::{generate_home, HomeParams}, ObjectCategory};
//! let scene = generate_home(&HomeParams { rooms: 5, ..HomeParams::default() }, 42).unwrap();
//! assert_eq!(scene.rooms.len(), 5);
//! scene.validate().unwrap();
//! let chairs = scene.objects_of(ObjectCategory::Chair).count();
//! println!("{} triangles, {chairs} chairs", scene.mesh.num_triangles());
//! ```
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

pub mod aabb;
pub mod category;
pub mod convert;
pub mod error;
#[cfg(feature = "std")]
pub mod formats;
pub mod instance;
pub mod math;
pub mod mesh;
pub mod obb;
pub mod procgen;
pub mod query;
pub mod scene;
pub mod texture;

pub use aabb::Aabb;
pub use category::{
    CategoryMap, GIBSON_OBJECTNAV, HM3D_OBJECTNAV, MP3D_OBJECTNAV, ObjectCategory, RoomCategory,
};
pub use error::GeometryError;
pub use instance::InstanceId;
pub use math::{Point3, Pose, Rotation, Vector2, Vector3};
pub use mesh::{Rgba, TriMesh};
pub use obb::Obb;
pub use query::{RayCaster, RayHit};
pub use scene::{Level, ModelCredit, Room, Scene, SceneObject, SceneSummary, Support, Surface};
pub use texture::{Material, MaterialId, Texture};
