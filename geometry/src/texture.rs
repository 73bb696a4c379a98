//! Textures and the materials that put them on triangles.
//!
//! A [`Texture`] is an RGBA8 image with its whole mip chain, built once when
//! it is made (each level halves the one above, rounding down as GPUs size
//! them, by a 2×2 box filter in integers). [`Texture::sample`] filters
//! trilinearly: bilinear within the two levels around the level of detail
//! and linear between them, with texel centres at `(i + 0.5) / size` as
//! GPUs place them. Values are filtered as stored (the sRGB-encoded bytes of
//! the image, as vertex colours are), so the CPU rasterizer and the wgpu
//! backend filter the same numbers. Everything is plain `f32` arithmetic
//! with `libm`, so a sample is the same bits on every target.
//!
//! A [`Material`] binds a texture (shared by [`Arc`], never copied per
//! triangle or per instance) with its wrap modes and glTF's
//! `KHR_texture_transform`; a mesh's triangles name their material by
//! [`MaterialId`].

use alloc::sync::Arc;
use alloc::vec::Vec;

use crate::error::GeometryError;
use crate::math::floor;
use crate::mesh::Rgba;

/// The largest side of a texture, in texels (the most wgpu guarantees).
pub const MAX_TEXTURE_SIDE: u32 = 8192;

/// One level of a mip chain: its size and texels, row-major from the top
/// row (the image's first row, `v = 0`).
#[derive(Clone, Debug, PartialEq)]
pub struct MipLevel {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width * height` texels.
    pub texels: Vec<Rgba>,
}

/// An RGBA8 image with its mip chain.
///
/// ```
/// use homeseek_geometry::texture::{Texture, Wrap};
/// // A 2×2 checker of black and white.
/// let t = Texture::from_rgba8(2, 2, vec![[0, 0, 0, 255], [255; 4], [255; 4], [0, 0, 0, 255]]).unwrap();
/// assert_eq!(t.levels().len(), 2); // 2×2 and 1×1
/// // The top-left texel's centre is exactly black...
/// assert_eq!(t.sample([0.25, 0.25], 0.0, [Wrap::Repeat; 2]), [0.0, 0.0, 0.0, 1.0]);
/// // ...and far away the 1×1 level is the mean grey.
/// assert_eq!(t.sample([0.25, 0.25], 5.0, [Wrap::Repeat; 2])[0], 128.0 / 255.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    levels: Vec<MipLevel>,
}

impl Texture {
    /// A texture from `width * height` texels, row-major from the top;
    /// builds the mip chain down to 1×1.
    pub fn from_rgba8(
        width: u32,
        height: u32,
        texels: Vec<Rgba>,
    ) -> Result<Texture, GeometryError> {
        if width == 0 || height == 0 || width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE {
            return Err(GeometryError::InvalidTexture(alloc::format!(
                "{width}×{height} texels (each side must be 1 to {MAX_TEXTURE_SIDE})"
            )));
        }
        if texels.len() != width as usize * height as usize {
            return Err(GeometryError::InvalidTexture(alloc::format!(
                "{} texels for a {width}×{height} image",
                texels.len()
            )));
        }
        let mut levels = alloc::vec![MipLevel {
            width,
            height,
            texels
        }];
        while let Some(top) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            let next = downsample(top);
            levels.push(next);
        }
        Ok(Texture { levels })
    }

    /// Width of the full-size image.
    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    /// Height of the full-size image.
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// The mip chain, full size first.
    pub fn levels(&self) -> &[MipLevel] {
        &self.levels
    }

    /// Bytes held by the texels of every level.
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(|l| l.texels.len() * 4).sum()
    }

    /// The filtered colour at `uv` (`[0, 0]` the image's top-left corner,
    /// `[1, 1]` its bottom-right), each channel in `[0, 1]`, at level of
    /// detail `lod` (`log2` of texels per pixel: 0 or less is the full
    /// image, magnified bilinearly). Non-finite coordinates read `[0, 0]`.
    pub fn sample(&self, uv: [f32; 2], lod: f32, wrap: [Wrap; 2]) -> [f32; 4] {
        let uv = uv.map(|c| if c.is_finite() { c } else { 0.0 });
        let top = (self.levels.len() - 1) as f32;
        let lod = if lod.is_nan() {
            0.0
        } else {
            lod.clamp(0.0, top)
        };
        let l0 = floor(lod);
        let f = lod - l0;
        let l0 = l0 as usize;
        let a = bilinear(&self.levels[l0], uv, wrap);
        // Division, not a reciprocal's product: a full channel is exactly 1.
        if f <= 0.0 {
            return a.map(|c| c / 255.0);
        }
        let b = bilinear(&self.levels[l0 + 1], uv, wrap);
        [0, 1, 2, 3].map(|k| (a[k] + (b[k] - a[k]) * f) / 255.0)
    }
}

/// The next mip level: half the size (rounded down, at least 1), each texel
/// the rounded mean of the 2×2 block above it (1×2 or 2×1 where a side is
/// already 1).
fn downsample(src: &MipLevel) -> MipLevel {
    let (w, h) = ((src.width / 2).max(1), (src.height / 2).max(1));
    let mut texels = Vec::with_capacity(w as usize * h as usize);
    let at = |x: u32, y: u32| {
        src.texels[(y.min(src.height - 1) * src.width + x.min(src.width - 1)) as usize]
    };
    for y in 0..h {
        for x in 0..w {
            let (x0, y0) = (2 * x, 2 * y);
            let xs = if src.width > 1 { [x0, x0 + 1] } else { [0, 0] };
            let ys = if src.height > 1 { [y0, y0 + 1] } else { [0, 0] };
            let q = [
                at(xs[0], ys[0]),
                at(xs[1], ys[0]),
                at(xs[0], ys[1]),
                at(xs[1], ys[1]),
            ];
            texels.push([0, 1, 2, 3].map(|k| {
                let s: u32 = q.iter().map(|t| u32::from(t[k])).sum();
                ((s + 2) / 4) as u8
            }));
        }
    }
    MipLevel {
        width: w,
        height: h,
        texels,
    }
}

/// Bilinear filtering of one level, channels in `[0, 255]`.
fn bilinear(level: &MipLevel, uv: [f32; 2], wrap: [Wrap; 2]) -> [f32; 4] {
    let x = uv[0] * level.width as f32 - 0.5;
    let y = uv[1] * level.height as f32 - 0.5;
    let (fx0, fy0) = (floor(x), floor(y));
    let (fx, fy) = (x - fx0, y - fy0);
    let (x0, y0) = (fx0 as i64, fy0 as i64);
    let xs = [
        wrap[0].index(x0, level.width),
        wrap[0].index(x0 + 1, level.width),
    ];
    let ys = [
        wrap[1].index(y0, level.height),
        wrap[1].index(y0 + 1, level.height),
    ];
    let t = |x: u32, y: u32| level.texels[(y * level.width + x) as usize];
    let (a, b, c, d) = (
        t(xs[0], ys[0]),
        t(xs[1], ys[0]),
        t(xs[0], ys[1]),
        t(xs[1], ys[1]),
    );
    [0, 1, 2, 3].map(|k| {
        let top = f32::from(a[k]) + (f32::from(b[k]) - f32::from(a[k])) * fx;
        let bottom = f32::from(c[k]) + (f32::from(d[k]) - f32::from(c[k])) * fx;
        top + (bottom - top) * fy
    })
}

/// `log2(x)` for normal `x > 0` to about 1e-4: the exponent's bits plus a
/// quintic in the mantissa. Plain `f32` arithmetic, so the same bits everywhere; a
/// level of detail needs no more (GPUs approximate theirs too).
///
/// ```
/// use homeseek_geometry::texture::fast_log2;
/// for x in [1.0f32, 2.0, 3.0, 10.0, 1e-3, 12345.6] {
///     assert!((fast_log2(x) - x.log2()).abs() < 2e-4, "{x}");
/// }
/// ```
#[inline]
pub fn fast_log2(x: f32) -> f32 {
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127;
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    // A least-squares quintic in t = m - 1 on [0, 1) (error under 4e-5).
    let t = m - 1.0;
    let p = ((((0.043_428_91 * t - 0.187_722_64) * t + 0.408_721_74) * t - 0.705_704_16) * t
        + 1.441_267_4)
        * t
        + 3.190_8e-5;
    e as f32 + p
}

/// What a texture coordinate outside `[0, 1]` reads, per axis (glTF's
/// sampler wrap modes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// The image tiles (glTF's default).
    #[default]
    Repeat,
    /// The edge texels extend.
    ClampToEdge,
    /// The image tiles, every other copy mirrored.
    MirroredRepeat,
}

impl Wrap {
    /// The texel index that integer coordinate `i` reads on an axis of
    /// `size` texels.
    fn index(self, i: i64, size: u32) -> u32 {
        let n = i64::from(size);
        // Inside the image every mode reads the texel itself (the common
        // case, and no division).
        if (0..n).contains(&i) {
            return i as u32;
        }
        let j = match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::ClampToEdge => i.clamp(0, n - 1),
            Wrap::MirroredRepeat => {
                let j = i.rem_euclid(2 * n);
                if j >= n { 2 * n - 1 - j } else { j }
            }
        };
        j as u32
    }
}

/// glTF's `KHR_texture_transform`: the texture coordinates are scaled, then
/// rotated by `rotation` radians counter-clockwise about the origin, then
/// offset.
///
/// ```
/// use homeseek_geometry::texture::UvTransform;
/// let t = UvTransform { offset: [0.5, 0.0], rotation: 0.0, scale: [2.0, 2.0] };
/// assert_eq!(t.apply([0.25, 0.5]), [1.0, 1.0]);
/// assert!(UvTransform::IDENTITY.is_identity());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Added last.
    pub offset: [f32; 2],
    /// Radians, counter-clockwise in texture space.
    pub rotation: f32,
    /// Applied first.
    pub scale: [f32; 2],
}

impl UvTransform {
    /// No change.
    pub const IDENTITY: UvTransform = UvTransform {
        offset: [0.0, 0.0],
        rotation: 0.0,
        scale: [1.0, 1.0],
    };

    /// True when `apply` changes nothing.
    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// The 2×3 matrix `[[a, b, tx], [c, d, ty]]` that `apply` multiplies by.
    pub fn matrix(&self) -> [[f32; 3]; 2] {
        let (s, c) = (libm::sinf(self.rotation), libm::cosf(self.rotation));
        let [sx, sy] = self.scale;
        [
            [c * sx, s * sy, self.offset[0]],
            [-s * sx, c * sy, self.offset[1]],
        ]
    }

    /// The transformed coordinates.
    pub fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        if self.is_identity() {
            return uv;
        }
        let m = self.matrix();
        [
            m[0][0] * uv[0] + m[0][1] * uv[1] + m[0][2],
            m[1][0] * uv[0] + m[1][1] * uv[1] + m[1][2],
        ]
    }
}

impl Default for UvTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// A textured surface: the texture a triangle's colour is multiplied by,
/// how its coordinates wrap and are transformed. (A material's base colour
/// factor lives in the vertex colours, which it multiplies.)
///
/// ```
/// use std::sync::Arc;
/// use homeseek_geometry::texture::{Material, Texture};
/// let wood = Arc::new(Texture::from_rgba8(1, 1, vec![[160, 110, 60, 255]]).unwrap());
/// let a = Material::new(wood.clone());
/// let b = Material::new(wood); // shares the texels with `a`
/// assert!(std::ptr::eq(a.texture.as_ref(), b.texture.as_ref()));
/// ```
#[derive(Clone, Debug)]
pub struct Material {
    /// The base colour texture, shared.
    pub texture: Arc<Texture>,
    /// Wrap along `u` and `v`.
    pub wrap: [Wrap; 2],
    /// `KHR_texture_transform`.
    pub transform: UvTransform,
}

impl Material {
    /// A material with repeating, untransformed coordinates.
    pub fn new(texture: Arc<Texture>) -> Material {
        Material {
            texture,
            wrap: [Wrap::Repeat; 2],
            transform: UvTransform::IDENTITY,
        }
    }

    /// The filtered texture colour at untransformed coordinates `uv`.
    pub fn sample(&self, uv: [f32; 2], lod: f32) -> [f32; 4] {
        self.texture
            .sample(self.transform.apply(uv), lod, self.wrap)
    }
}

impl PartialEq for Material {
    /// Equal when they share one texture (or their textures are equal) and
    /// sample it the same way.
    fn eq(&self, other: &Material) -> bool {
        (Arc::ptr_eq(&self.texture, &other.texture) || self.texture == other.texture)
            && self.wrap == other.wrap
            && self.transform == other.transform
    }
}

/// Which of a mesh's materials a triangle uses; [`MaterialId::NONE`] is
/// vertex colour alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u32);

impl Default for MaterialId {
    fn default() -> Self {
        MaterialId::NONE
    }
}

impl MaterialId {
    /// No texture: the triangle shows its vertex colours.
    pub const NONE: MaterialId = MaterialId(u32::MAX);

    /// The index into the mesh's materials, or `None` for [`MaterialId::NONE`].
    pub fn index(self) -> Option<usize> {
        (self != Self::NONE).then_some(self.0 as usize)
    }
}
