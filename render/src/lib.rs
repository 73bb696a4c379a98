//! # homeseek-render
//!
//! Cameras and sensors for homeseek scenes. The core is `no_std` + `alloc`:
//! a CPU rasterizer that renders RGB (`u8`), depth (planar z in metres, 0
//! where there is no geometry, as Habitat) and semantic instance ids from a
//! pinhole camera, one camera or a batch at a time. It is the reference the
//! other backend is tested against and what the browser build uses.
//!
//! Features:
//! * `std`: implies nothing more than linking std.
//! * `rayon` (implies `std`): frames are split into screen tiles and
//!   batches spread over rayon's thread pool; results are bit-identical.
//! * `gpu` (implies `std`): [`gpu::GpuRasterizer`], a headless wgpu backend
//!   that renders a batch of cameras in one submission and reads the same
//!   three images back.
//!
//! ```
//! use homeseek_geometry::procgen::{generate_home, HomeParams};
//! use homeseek_render::{Camera, Rasterizer};
//! let scene = generate_home(&HomeParams::default(), 1).unwrap();
//! let room = scene.rooms[0].aabb.center();
//! let cam = Camera::from_agent(64, 64, 79.0, homeseek_geometry::Point3::new(room.x, 0.0, room.z), 0.3, 0.0, 0.88).unwrap();
//! let frame = Rasterizer::new(&scene.mesh).render(&cam);
//! assert_eq!(frame.depth.len(), 64 * 64);
//! assert!(frame.depth.iter().any(|&d| d > 0.0));
//! ```
#![no_std]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod camera;
pub mod error;
pub mod frame;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod raster;

pub use camera::Camera;
pub use error::RenderError;
pub use frame::{Frame, Outputs, normalize_depth};
pub use raster::{LevelOfDetail, OCCLUSION_MIN_CLUSTERS, RasterOptions, Rasterizer, Renderer};
