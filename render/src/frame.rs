//! Rendered frames, the choice of images, and Habitat's depth normalisation.

use alloc::vec::Vec;

/// Which images a render call produces. Leaving one out skips its work:
/// depth alone needs no colour interpolation at all.
///
/// ```
/// use homeseek_render::Outputs;
/// assert!(Outputs::ALL.rgb && Outputs::ALL.depth && Outputs::ALL.semantic);
/// assert!(!Outputs::DEPTH.rgb && Outputs::DEPTH.depth);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Outputs {
    /// Colour (`u8` RGB).
    pub rgb: bool,
    /// Planar depth in metres.
    pub depth: bool,
    /// Semantic instance ids.
    pub semantic: bool,
}

impl Outputs {
    /// RGB, depth and semantic.
    pub const ALL: Outputs = Outputs {
        rgb: true,
        depth: true,
        semantic: true,
    };
    /// Depth only.
    pub const DEPTH: Outputs = Outputs {
        rgb: false,
        depth: true,
        semantic: false,
    };
    /// RGB and depth (the RGB-D sensors of ObjectNav).
    pub const RGBD: Outputs = Outputs {
        rgb: true,
        depth: true,
        semantic: false,
    };
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs::ALL
    }
}

/// One rendered view: row-major from the top-left, `width × height` each.
/// An image that was not asked for (see [`Outputs`]) is empty.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Colour, 8 bits per channel.
    pub rgb: Vec<[u8; 3]>,
    /// Planar depth (distance along the camera's -Z) in metres; 0 where no
    /// geometry is in view, as Habitat's depth sensor.
    pub depth: Vec<f32>,
    /// Semantic instance id of the visible triangle; 0 for none.
    pub semantic: Vec<u32>,
}

/// Habitat's depth normalisation: clip to `[min, max]` and map to `[0, 1]`;
/// pixels with no geometry stay 0.
///
/// ```
/// use homeseek_render::normalize_depth;
/// assert_eq!(normalize_depth(&[0.0, 0.25, 3.0, 20.0], 0.5, 5.0), [0.0, 0.0, 0.5555556, 1.0]);
/// ```
pub fn normalize_depth(depth: &[f32], min: f32, max: f32) -> Vec<f32> {
    depth
        .iter()
        .map(|&d| {
            if d <= 0.0 {
                0.0
            } else {
                (d.clamp(min, max) - min) / (max - min)
            }
        })
        .collect()
}
