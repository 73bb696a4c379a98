//! The render crate's error type.

use alloc::string::String;

/// What can go wrong making a camera or a frame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// Width or height zero or above the limit.
    #[error("resolution {width}x{height} is not supported (1 to {max} pixels a side)")]
    Resolution {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// The largest side allowed.
        max: u32,
    },
    /// A horizontal field of view outside (0°, 180°).
    #[error("horizontal field of view {0}° is outside (0°, 180°)")]
    FieldOfView(f32),
    /// A pose or parameter that is not finite (the message names it).
    #[error("{0} is not finite")]
    NotFinite(&'static str),
    /// Near and far planes out of order.
    #[error("clip planes near {near} / far {far} must satisfy 0 < near < far")]
    ClipPlanes {
        /// Near plane.
        near: f32,
        /// Far plane.
        far: f32,
    },
    /// A batch mixes resolutions (the GPU backend draws one size a batch).
    #[error("a batch mixes resolutions: {}x{} and {}x{}", first.0, first.1, other.0, other.1)]
    MixedResolutions {
        /// The first camera's size.
        first: (u32, u32),
        /// A camera of another size.
        other: (u32, u32),
    },
    /// The GPU backend failed (no adapter, out of memory, a device error).
    #[error("GPU backend: {0}")]
    Gpu(String),
    /// The adapter lacks a capability the GPU backend needs.
    #[error("GPU backend: the adapter {adapter} lacks {missing}")]
    GpuUnsupported {
        /// The adapter's name and backend.
        adapter: String,
        /// What it lacks (a format, a limit, a feature).
        missing: String,
    },
}
