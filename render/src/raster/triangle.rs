//! One triangle at a time: a camera's view (world to camera to screen,
//! frustum planes), near-plane clipping, the per-pixel depth plane and the
//! scan conversion over a tile, with the small vector helpers they share.
use crate::camera::Camera;
use homeseek_geometry::math::floor;

/// A camera's view of the mesh: the world-to-camera transform, every
/// vertex in camera space and on screen, and the frustum planes.
pub(super) struct View {
    pub(super) camera: Camera,
    pub(super) rot: [[f32; 3]; 3],
    pub(super) trans: [f32; 3],
    /// Inward frustum planes `n·p + d >= 0` in camera space.
    pub(super) planes: [[f32; 4]; 6],
    /// Pixels per metre of displacement per metre of depth, at most, for
    /// a point in view: `max(fx (1 + tx), fy (1 + ty))`, with `tx`, `ty`
    /// the largest `|x/z|`, `|y/z|` in the frustum (levels of detail).
    pub(super) lod_scale: f32,
}

impl View {
    #[inline]
    pub(super) fn new(camera: &Camera) -> View {
        let inv = camera.pose.inverse();
        let m = inv.rotation.to_rotation_matrix();
        let m = m.matrix();
        let rot = [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]);
        let t = inv.translation.vector;
        let trans = [t.x, t.y, t.z];
        let mut view = View {
            camera: *camera,
            rot,
            trans,
            planes: [[0.0; 4]; 6],
            lod_scale: 0.0,
        };
        let c = camera;
        let (w, h) = (c.width as f32, c.height as f32);
        view.planes = [
            [0.0, 0.0, -1.0, -c.near],
            [0.0, 0.0, 1.0, c.far],
            [c.fx, 0.0, -c.cx, 0.0],
            [-c.fx, 0.0, -(w - c.cx), 0.0],
            [0.0, -c.fy, -c.cy, 0.0],
            [0.0, c.fy, -(h - c.cy), 0.0],
        ];
        let tx = c.cx.max(w - c.cx) / c.fx;
        let ty = c.cy.max(h - c.cy) / c.fy;
        view.lod_scale = (c.fx * (1.0 + tx)).max(c.fy * (1.0 + ty));
        view
    }

    #[inline]
    pub(super) fn to_camera(&self, p: [f32; 3]) -> [f32; 3] {
        let r = &self.rot;
        let row = |i: usize| r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + self.trans[i];
        [row(0), row(1), row(2)]
    }

    #[inline]
    pub(super) fn project(&self, c: [f32; 3]) -> [f32; 3] {
        let iz = 1.0 / -c[2];
        let cam = &self.camera;
        [cam.cx + cam.fx * c[0] * iz, cam.cy - cam.fy * c[1] * iz, iz]
    }

    /// Conservative box-against-frustum test in camera space.
    #[inline]
    pub(super) fn box_visible(&self, center: [f32; 3], half: [f32; 3]) -> bool {
        let c = self.to_camera(center);
        let r = &self.rot;
        let ext =
            |i: usize| r[i][0].abs() * half[0] + r[i][1].abs() * half[1] + r[i][2].abs() * half[2];
        let e = [ext(0), ext(1), ext(2)];
        self.planes.iter().all(|p| {
            p[0] * c[0]
                + p[1] * c[1]
                + p[2] * c[2]
                + p[3]
                + p[0].abs() * e[0]
                + p[1].abs() * e[1]
                + p[2].abs() * e[2]
                >= 0.0
        })
    }

    /// The smallest depth (distance along the view axis, negative behind
    /// the camera) of any point of a box: the order of front-to-back
    /// drawing.
    #[inline]
    pub(super) fn nearest_depth(&self, center: [f32; 3], half: [f32; 3]) -> f32 {
        let c = self.to_camera(center);
        let r = &self.rot[2];
        -c[2] - (r[0].abs() * half[0] + r[1].abs() * half[1] + r[2].abs() * half[2])
    }

    /// A cluster's nearest `1/depth` and the inclusive range of pixels
    /// whose centres its box's projection can cover, or `None` when the box
    /// reaches the near plane (then nothing is known). The range is empty
    /// (`x0 > x1`) when no pixel centre can be covered.
    ///
    /// The corners are the camera-space centre plus or minus the box's
    /// three rotated half-axes (one transform, not eight). The bound is
    /// widened past rounding (the depth by a millionth of the sums' terms,
    /// the range by a thousandth of a pixel), so that no triangle of the
    /// box can come nearer or reach a pixel outside it however they round.
    #[inline]
    pub(super) fn cluster_screen(
        &self,
        center: [f32; 3],
        half: [f32; 3],
    ) -> Option<(f32, [i64; 4])> {
        let c = self.to_camera(center);
        let r = &self.rot;
        // Half-axis k in camera space: column k of the rotation, scaled.
        let axis = |k: usize| [r[0][k] * half[k], r[1][k] * half[k], r[2][k] * half[k]];
        let (a, b, e) = (axis(0), axis(1), axis(2));
        let mut xs = [0.0f32; 8];
        let mut ys = [0.0f32; 8];
        let mut ds = [0.0f32; 8];
        for i in 0..8 {
            let s = |k: usize| if i & (1 << k) == 0 { -1.0f32 } else { 1.0 };
            let (sa, sb, se) = (s(0), s(1), s(2));
            xs[i] = c[0] + sa * a[0] + sb * b[0] + se * e[0];
            ys[i] = c[1] + sa * a[1] + sb * b[1] + se * e[1];
            ds[i] = -(c[2] + sa * a[2] + sb * b[2] + se * e[2]);
        }
        const DEPTH_MARGIN: f32 = 1e-6;
        const PIXEL_MARGIN: f32 = 1e-3;
        let mut depth_min = f32::INFINITY;
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        let cam = &self.camera;
        for i in 0..8 {
            let d = ds[i];
            // Behind the near plane, or not a number: nothing is known.
            if d < cam.near || d.is_nan() {
                return None;
            }
            depth_min = depth_min.min(d);
            let iz = 1.0 / d;
            let sx = cam.cx + cam.fx * xs[i] * iz;
            let sy = cam.cy - cam.fy * ys[i] * iz;
            lo = [lo[0].min(sx), lo[1].min(sy)];
            hi = [hi[0].max(sx), hi[1].max(sy)];
        }
        // Rounding in these sums, and in moving the triangles' vertices,
        // is a few units in the last place of the largest term, not of
        // the (maybe tiny) depth: the margin scales with those terms.
        let scale = self.trans[2].abs() + c[2].abs() + a[2].abs() + b[2].abs() + e[2].abs();
        let depth_min = depth_min - DEPTH_MARGIN * (scale + depth_min);
        if depth_min <= 0.0 {
            return None;
        }
        // Pixel p is covered only if its centre p + 0.5 lies in [lo, hi].
        let (w, h) = (i64::from(cam.width), i64::from(cam.height));
        let first = |v: f32| (ceil(v - 0.5 - PIXEL_MARGIN) as i64).max(0);
        let last = |v: f32, n: i64| (floor(v - 0.5 + PIXEL_MARGIN) as i64).min(n - 1);
        Some((
            1.0 / depth_min,
            [first(lo[0]), first(lo[1]), last(hi[0], w), last(hi[1], h)],
        ))
    }

    /// `(1/far, 1/near)`: the accepted range of the z-buffer's `1/depth`.
    #[inline]
    pub(super) fn depth_range(&self) -> (f32, f32) {
        (1.0 / self.camera.far, 1.0 / self.camera.near)
    }
}

/// A triangle on screen `[x, y, 1/depth]`, its index and depth plane.
#[cfg(feature = "rayon")]
pub(super) type ScreenTriangle = ([[f32; 3]; 3], u32, DepthPlane, PixelBox);

/// `1/depth` over the screen for a triangle's plane: with the plane
/// `n·p = k` in camera space and the pixel ray `d = ((x - cx)/fx,
/// -(y - cy)/fy, -1)`, depth is `k / n·d`, so `1/depth` is linear in the
/// pixel coordinates. Taken from the camera-space triangle (not the
/// projected or clipped one) it keeps full precision for triangles reaching
/// far off screen.
#[derive(Clone, Copy, Debug)]
pub(super) struct DepthPlane {
    pub(super) gx: f32,
    pub(super) gy: f32,
    pub(super) g0: f32,
    pub(super) cx: f32,
    pub(super) cy: f32,
}

impl DepthPlane {
    #[inline]
    pub(super) fn new(cam: &Camera, n: [f32; 3], k: f32) -> DepthPlane {
        DepthPlane {
            gx: n[0] / (cam.fx * k),
            gy: -n[1] / (cam.fy * k),
            g0: -n[2] / k,
            cx: cam.cx,
            cy: cam.cy,
        }
    }

    /// `1/depth` at `x = cx` on the row through `y`.
    #[inline]
    pub(super) fn row(&self, y: f32) -> f32 {
        self.g0 + self.gy * (y - self.cy)
    }

    /// `1/depth` at the centre of pixel `x` on the row whose
    /// [`DepthPlane::row`] is `base`, computed as [`raster_triangle`] does.
    #[inline]
    pub(super) fn at(&self, base: f32, x: u32) -> f32 {
        base + self.gx * (x as f32 + 0.5 - self.cx)
    }

    /// The largest `1/depth` [`raster_triangle`] can compute at a pixel
    /// centre of `bx`: each step of that computation is monotone in `x`
    /// and `y`, so the largest is at a corner of the box. NaN when the
    /// plane is not finite.
    #[inline]
    pub(super) fn max_over(&self, (x0, y0, x1, y1): PixelBox) -> f32 {
        let (top, bottom) = (self.row(y0 as f32 + 0.5), self.row(y1 as f32 + 0.5));
        let corners = [
            self.at(top, x0),
            self.at(top, x1),
            self.at(bottom, x0),
            self.at(bottom, x1),
        ];
        let max = |a: f32, b: f32| if a > b || a.is_nan() { a } else { b };
        max(max(corners[0], corners[1]), max(corners[2], corners[3]))
    }
}

/// A pixel rectangle `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rect {
    pub(super) x0: u32,
    pub(super) y0: u32,
    pub(super) x1: u32,
    pub(super) y1: u32,
}

impl Rect {
    /// The part of `bx` inside this rectangle: a triangle's [`pixel_box`]
    /// in the whole image clipped to a tile is its box in the tile.
    #[cfg(feature = "rayon")]
    #[inline]
    pub(super) fn clip(&self, (x0, y0, x1, y1): PixelBox) -> Option<PixelBox> {
        let b = (
            x0.max(self.x0),
            y0.max(self.y0),
            x1.min(self.x1 - 1),
            y1.min(self.y1 - 1),
        );
        (b.0 <= b.2 && b.1 <= b.3).then_some(b)
    }

    /// The whole `w` x `h` image.
    #[inline]
    pub(super) fn whole(w: u32, h: u32) -> Rect {
        Rect {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        }
    }
}

/// An inclusive range of pixels `(x0, y0, x1, y1)`.
pub(super) type PixelBox = (u32, u32, u32, u32);

/// The inclusive range of pixels inside `rect` whose centres lie in the
/// triangle's screen box, or `None` when there are none or a corner is not
/// finite (such a triangle covers nothing).
///
/// Every triangle of a frame passes here (by its corners'
/// [`CornerPixels`]), so it avoids `f32::min`'s and `floor`'s NaN rules:
/// with finite corners, clamping to the rectangle's integer bounds before
/// rounding gives the same box, and the clamped values convert to integers
/// exactly.
#[inline]
pub(super) fn pixel_box(s: &[[f32; 3]; 3], rect: Rect) -> Option<PixelBox> {
    corner_box(s.map(|v| CornerPixels::new(v, rect)))
}

/// The pixel range a screen corner starts and ends: a triangle's
/// [`pixel_box`] is the smallest `first` and the largest `last` of its
/// corners', because rounding and clamping are monotone and so commute with
/// the minimum and the maximum. A cluster finds its vertices' once, so
/// that the test rejecting most triangles (those between pixel centres) is
/// a few comparisons per triangle. The pixels are whole numbers held as
/// `f32`, so that a cluster's are found without any conversion to integers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct CornerPixels {
    /// `ceil(v - 0.5)` per axis, clamped to the rectangle's `[lo, hi]`.
    first: [f32; 2],
    /// `floor(v - 0.5)` per axis, clamped to `[lo - 1, hi - 1]`.
    last: [f32; 2],
    finite: bool,
}

impl CornerPixels {
    #[inline]
    pub(super) fn from_parts(first: [f32; 2], last: [f32; 2], finite: bool) -> CornerPixels {
        CornerPixels {
            first,
            last,
            finite,
        }
    }

    #[inline]
    pub(super) fn new(v: [f32; 3], rect: Rect) -> CornerPixels {
        let (x0, x1, y0, y1) = (
            rect.x0 as f32,
            rect.x1 as f32,
            rect.y0 as f32,
            rect.y1 as f32,
        );
        CornerPixels {
            first: [first_centre(v[0], x0, x1), first_centre(v[1], y0, y1)],
            last: [last_centre(v[0], x0, x1), last_centre(v[1], y0, y1)],
            finite: v[0].is_finite() && v[1].is_finite(),
        }
    }
}

/// The first pixel whose centre `px + 0.5` is at or after `v`,
/// `ceil(v - 0.5)`, clamped to `[lo, hi]` (the clamp first, so that no
/// NaN rule of `f32::min` or `floor` is needed).
#[inline]
pub(super) fn first_centre(v: f32, lo: f32, hi: f32) -> f32 {
    ceil(clamp(v - 0.5, lo, hi))
}

/// The last pixel whose centre is at or before `v`, `floor(v - 0.5)`,
/// clamped to `[lo - 1, hi - 1]`.
#[inline]
pub(super) fn last_centre(v: f32, lo: f32, hi: f32) -> f32 {
    floor(clamp(v - 0.5, lo - 1.0, hi - 1.0))
}

/// Rectangles with sides up to this many pixels may use
/// [`first_centre_small`] and [`last_centre_small`].
pub(super) const SMALL_RECT: u32 = 1 << 22;

/// [`first_centre`] for bounds within [`SMALL_RECT`], by float operations
/// alone (so that the compiler can do several at once): the same value
/// (where that is `-0.0`, this may be `0.0`: the same pixel).
#[inline]
pub(super) fn first_centre_small(v: f32, lo: f32, hi: f32) -> f32 {
    let v = clamp(v - 0.5, lo, hi);
    let r = round_small(v);
    if r < v { r + 1.0 } else { r }
}

/// [`last_centre`] for bounds within [`SMALL_RECT`]: the same value.
#[inline]
pub(super) fn last_centre_small(v: f32, lo: f32, hi: f32) -> f32 {
    let v = clamp(v - 0.5, lo - 1.0, hi - 1.0);
    let r = round_small(v);
    if r > v { r - 1.0 } else { r }
}

/// The nearest integer to `v` (ties to even), exact for `|v| <= 2^22`:
/// `v + 1.5·2^23` lies in `[2^23, 2^24]`, where `f32` steps by one, so the
/// addition rounds `v` and the subtraction is exact.
#[inline]
fn round_small(v: f32) -> f32 {
    const SHIFT: f32 = 12_582_912.0;
    (v + SHIFT) - SHIFT
}

/// `v` clamped to `[lo, hi]`; NaN gives `lo`.
#[inline]
fn clamp(v: f32, lo: f32, hi: f32) -> f32 {
    let v = if v > lo { v } else { lo };
    if v < hi { v } else { hi }
}

/// The [`pixel_box`] of the triangle with these corners.
#[inline]
pub(super) fn corner_box([a, b, c]: [CornerPixels; 3]) -> Option<PixelBox> {
    // No NaN here: the corners' pixels are clamped.
    let lesser = |p: f32, q: f32| if p < q { p } else { q };
    let greater = |p: f32, q: f32| if p > q { p } else { q };
    let x0 = lesser(lesser(a.first[0], b.first[0]), c.first[0]);
    let x1 = greater(greater(a.last[0], b.last[0]), c.last[0]);
    let y0 = lesser(lesser(a.first[1], b.first[1]), c.first[1]);
    let y1 = greater(greater(a.last[1], b.last[1]), c.last[1]);
    if x0 <= x1 && y0 <= y1 && a.finite && b.finite && c.finite {
        Some((x0 as u32, y0 as u32, x1 as u32, y1 as u32))
    } else {
        None
    }
}

/// Scans one screen triangle over the pixels of `rect`, within `bx`, its
/// [`pixel_box`] in `rect`: the buffers are `rect`-local, row-major. Keeps the nearest `1/depth` within `range` and
/// writes `id` where it wins (the lower id where two are equally near).
/// Each row's span and each pixel's `1/depth` come from the triangle and
/// the pixel centre alone, so any tiling and any order of submission give
/// the same result.
#[inline]
pub(super) fn raster_triangle(
    s: &[[f32; 3]; 3],
    plane: &DepthPlane,
    id: u32,
    rect: Rect,
    (x0, y0, x1, y1): PixelBox,
    (z, ids): (&mut [f32], &mut [u32]),
    (far_inv, near_inv): (f32, f32),
) {
    let [a, b, c] = *s;
    let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    if area.abs() <= 1e-12 || area.is_nan() {
        return;
    }
    let sign = if area > 0.0 { 1.0 } else { -1.0 };
    let stride = (rect.x1 - rect.x0) as usize;
    // Edges as (from, to); inside is where every edge function has the
    // area's sign.
    let edges = [(b, c), (c, a), (a, b)];
    // Spans widen by this many pixels on each side, so that the pixel
    // centres on an edge shared by two triangles are covered by at least
    // one of them whatever the rounding.
    const SLACK: f32 = 1e-4;
    let (bx0, bx1) = (x0 as f32, x1 as f32);
    for py in y0..=y1 {
        let y = py as f32 + 0.5;
        let (mut lo, mut hi) = (bx0 + 0.5, bx1 + 0.5);
        let mut empty = false;
        for (p, q) in edges {
            // e(x) = (q.x - p.x)(y - p.y) - (q.y - p.y)(x - p.x)
            let r = (q[0] - p[0]) * (y - p[1]);
            let d = (q[1] - p[1]) * sign;
            if d > 0.0 {
                hi = hi.min(p[0] + r * sign / d + SLACK);
            } else if d < 0.0 {
                lo = lo.max(p[0] + r * sign / d - SLACK);
            } else if r * sign < 0.0 {
                empty = true;
            }
        }
        if empty || lo > hi || lo.is_nan() || hi.is_nan() {
            continue;
        }
        let first = ceil(lo - 0.5).max(bx0) as u32;
        let last = floor(hi - 0.5).min(bx1) as u32;
        if first > last {
            continue;
        }
        let base = plane.row(y);
        let row = (py - rect.y0) as usize * stride;
        let zs = &mut z[row + (first - rect.x0) as usize..=row + (last - rect.x0) as usize];
        let is = &mut ids[row + (first - rect.x0) as usize..=row + (last - rect.x0) as usize];
        for (k, (zp, ip)) in zs.iter_mut().zip(is.iter_mut()).enumerate() {
            let iz = plane.at(base, first + k as u32);
            // The nearer wins, and the lower id at a tie: the buffer is
            // a function of the set of triangles, not of their order.
            if (iz > *zp || (iz == *zp && id < *ip)) && iz >= far_inv && iz <= near_inv {
                *zp = iz;
                *ip = id;
            }
        }
    }
}

/// For the ray from the camera centre along `d` and the camera-space
/// triangle `p`, the barycentric coordinates of the hit are `u = d·A / d·D`
/// and `v = d·B / d·D` (Möller-Trumbore with the triple products
/// rearranged): returns `(A, B, D)`.
#[inline]
pub(super) fn barycentric_vectors(p: [[f32; 3]; 3]) -> ([f32; 3], [f32; 3], [f32; 3]) {
    let e1 = sub(p[1], p[0]);
    let e2 = sub(p[2], p[0]);
    let tv = [-p[0][0], -p[0][1], -p[0][2]];
    (cross(e2, tv), cross(tv, e1), cross(e2, e1))
}

/// Clips a camera-space triangle to the half-space in front of the near
/// plane (`-z >= near`), giving 0, 3 or 4 vertices (Sutherland-Hodgman).
#[inline]
pub(super) fn clip_near(v: &[[f32; 3]; 3], near: f32) -> ([[f32; 3]; 4], usize) {
    let inside = |c: &[f32; 3]| -c[2] >= near;
    let mut out = [[0.0; 3]; 4];
    let mut n = 0;
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        if inside(&a) {
            out[n] = a;
            n += 1;
        }
        if inside(&a) != inside(&b) {
            let t = (-near - a[2]) / (b[2] - a[2]);
            let lerp = |k: usize| a[k] + (b[k] - a[k]) * t;
            out[n] = [lerp(0), lerp(1), lerp(2)];
            // Exactly on the plane, whatever the rounding of t.
            out[n][2] = -near;
            n += 1;
        }
    }
    (out, n)
}

/// `ceil`, exact, from the inlined [`floor`].
#[inline]
pub(super) fn ceil(x: f32) -> f32 {
    -floor(-x)
}

#[inline]
pub(super) fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub(super) fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(super) fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;
    use alloc::vec::Vec;
    use homeseek_geometry::Pose;
    use proptest::prelude::*;

    /// The box by its definition, with `f32` rounding: the oracle.
    fn pixel_box_by_definition(s: &[[f32; 3]; 3], rect: Rect) -> Option<PixelBox> {
        let min_x = s[0][0].min(s[1][0]).min(s[2][0]);
        let max_x = s[0][0].max(s[1][0]).max(s[2][0]);
        let min_y = s[0][1].min(s[1][1]).min(s[2][1]);
        let max_y = s[0][1].max(s[1][1]).max(s[2][1]);
        let x0 = libm::ceilf(min_x - 0.5).max(rect.x0 as f32);
        let x1 = libm::floorf(max_x - 0.5).min(rect.x1 as f32 - 1.0);
        let y0 = libm::ceilf(min_y - 0.5).max(rect.y0 as f32);
        let y1 = libm::floorf(max_y - 0.5).min(rect.y1 as f32 - 1.0);
        (x0 <= x1 && y0 <= y1).then_some((x0 as u32, y0 as u32, x1 as u32, y1 as u32))
    }

    /// A camera-space triangle on screen with its depth plane, or `None`
    /// when it is seen edge-on.
    fn on_screen(view: &View, p: [[f32; 3]; 3]) -> Option<([[f32; 3]; 3], DepthPlane)> {
        let normal = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let offset = dot(normal, p[0]);
        if offset.abs() <= 1e-30 {
            return None;
        }
        let plane = DepthPlane::new(&view.camera, normal, offset);
        Some((p.map(|q| view.project(q)), plane))
    }

    /// Screen coordinates around a small image: on pixel centres and
    /// edges, a few ulps either side of them, far off screen, huge, and
    /// not finite.
    fn coordinate() -> impl Strategy<Value = f32> {
        prop_oneof![
            -40.0f32..60.0,
            (-20i32..60, 0u32..2, -3i32..4).prop_map(|(i, half, ulps)| {
                let v = i as f32 + 0.5 * half as f32;
                f32::from_bits((v.to_bits() as i32 + ulps) as u32)
            }),
            prop_oneof![Just(1e30f32), Just(-1e30), Just(8_388_608.5), Just(-3e9)],
            prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]
        /// The fast box is the box by definition for finite corners, and
        /// none otherwise; in a tile it is the whole image's box clipped.
        #[test]
        fn the_pixel_box_is_its_definition(
            xy in prop::array::uniform6(coordinate()),
            (rx, ry) in (0u32..30, 0u32..20),
        ) {
            let s = [[xy[0], xy[1], 1.0], [xy[2], xy[3], 1.0], [xy[4], xy[5], 1.0]];
            let whole = Rect::whole(40, 24);
            let tile = Rect { x0: rx, y0: ry, x1: rx + 10, y1: ry + 4 };
            for rect in [whole, tile] {
                let want = if xy.iter().all(|v| v.is_finite()) {
                    pixel_box_by_definition(&s, rect)
                } else {
                    None
                };
                prop_assert_eq!(pixel_box(&s, rect), want);
            }
            let clipped = pixel_box(&s, whole).and_then(|bx| tile.clip(bx));
            prop_assert_eq!(clipped, pixel_box(&s, tile));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 20000, ..ProptestConfig::default() })]
        /// The float-only pixel rounding gives the same pixel as `ceil`
        /// and `floor` for every coordinate, on and beside pixel centres,
        /// far off screen and not finite, within rectangles up to
        /// `SMALL_RECT` a side.
        #[test]
        fn the_float_only_rounding_is_the_exact_one(
            v in prop_oneof![
                coordinate(),
                (-5_000_000i32..5_000_000, 0u32..2, -3i32..4).prop_map(|(i, half, ulps)| {
                    let v = i as f32 + 0.5 * half as f32;
                    f32::from_bits((v.to_bits() as i32 + ulps) as u32)
                }),
            ],
            (lo, side) in (0u32..100, prop_oneof![1u32..300, Just(SMALL_RECT - 100)]),
        ) {
            let (lo, hi) = (lo as f32, (lo + side) as f32);
            // The same pixel (zero's sign aside: both convert to pixel 0).
            prop_assert_eq!(first_centre_small(v, lo, hi), first_centre(v, lo, hi));
            prop_assert_eq!(last_centre_small(v, lo, hi), last_centre(v, lo, hi));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]
        /// Every point of a box in front of the camera is no nearer than
        /// the box's bound, and its projection lies within the box's pixel
        /// range: the range starts at or before the first pixel centre at or
        /// after it and ends at or after the last at or before it.
        #[test]
        fn a_box_bound_holds_every_point_of_the_box(
            center in prop::array::uniform3(-4.0f32..4.0),
            half in prop::array::uniform3(0.0f32..1.5),
            samples in prop::collection::vec(prop::array::uniform3(-1.0f32..=1.0), 12),
            (yaw, pitch) in (-3.2f32..3.2, -1.2f32..1.2),
        ) {
            let floor_point = homeseek_geometry::Point3::new(0.2, 0.0, -0.3);
            let cam = Camera::from_agent(40, 24, 79.0, floor_point, yaw, pitch, 1.1).unwrap();
            let view = View::new(&cam);
            let Some((iz_max, [x0, y0, x1, y1])) = view.cluster_screen(center, half) else {
                return Ok(());
            };
            // The corners, then points inside.
            let corners = (0..8).map(|i| [0, 1, 2].map(|k| if i & (1 << k) == 0 { -1.0 } else { 1.0 }));
            for t in corners.chain(samples) {
                let p = [0, 1, 2].map(|k| center[k] + t[k] * half[k]);
                let c = view.to_camera(p);
                prop_assert!(-c[2] >= cam.near);
                let s = view.project(c);
                prop_assert!(s[2] <= iz_max, "1/depth {} beyond the bound {iz_max}", s[2]);
                let (w, h) = (i64::from(cam.width), i64::from(cam.height));
                let beside = |v: f32, n: i64| {
                    let v = v - 0.5;
                    ((libm::ceilf(v) as i64).max(0), (libm::floorf(v) as i64).min(n - 1))
                };
                let ((cx, fx), (cy, fy)) = (beside(s[0], w), beside(s[1], h));
                if (0.0..=w as f32).contains(&s[0]) && (0.0..=h as f32).contains(&s[1]) {
                    prop_assert!(x0 <= cx && fx <= x1, "x {} outside {x0}..={x1}", s[0]);
                    prop_assert!(y0 <= cy && fy <= y1, "y {} outside {y0}..={y1}", s[1]);
                }
            }
        }
    }

    /// The largest `1/depth` the scan can write in a box is the plane's
    /// largest over the box's corners: no pixel of a triangle drawn alone
    /// exceeds it.
    #[test]
    fn no_pixel_of_a_triangle_is_nearer_than_its_box_bound() {
        let cam = Camera::new(24, 16, 79.0, Pose::identity()).unwrap();
        let view = View::new(&cam);
        let rect = Rect::whole(24, 16);
        let mut checked = 0;
        for k in 0..400u32 {
            // A deterministic spread of triangles, tilted every way.
            let f = |i: u32| ((k * 7919 + i * 104_729) % 1000) as f32 / 1000.0;
            let p = [0, 1, 2].map(|c| {
                let i = 3 * c;
                [
                    3.0 * f(i) - 1.5,
                    2.0 * f(i + 1) - 1.0,
                    -0.5 - 4.0 * f(i + 2),
                ]
            });
            let Some((s, plane)) = on_screen(&view, p) else {
                continue;
            };
            let Some(bx) = pixel_box(&s, rect) else {
                continue;
            };
            let (mut z, mut ids) = (vec![0.0f32; 24 * 16], vec![0u32; 24 * 16]);
            raster_triangle(
                &s,
                &plane,
                1,
                rect,
                bx,
                (&mut z, &mut ids),
                (0.0, f32::INFINITY),
            );
            let bound = plane.max_over(bx);
            for &v in &z {
                assert!(v <= bound, "triangle {k}: {v} above its bound {bound}");
            }
            checked += z.iter().filter(|&&v| v > 0.0).count();
        }
        assert!(checked > 1000, "only {checked} pixels were drawn");
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
        /// The z-buffer and the winners do not depend on the order the
        /// triangles come in, even where copies of one triangle tie at
        /// every pixel.
        #[test]
        fn the_winner_of_a_pixel_does_not_depend_on_the_order(
            tris in prop::collection::vec(
                (prop::array::uniform3((-1.5f32..1.5, -1.5f32..1.5, -4.0f32..-0.5)), 0usize..3),
                1..12,
            ),
            rotate in 0usize..12,
        ) {
            let cam = Camera::new(24, 16, 79.0, Pose::identity()).unwrap();
            let view = View::new(&cam);
            let rect = Rect::whole(24, 16);
            // Each triangle with 0 to 2 extra copies: ties at every pixel.
            let mut soup = Vec::new();
            for (p, copies) in &tris {
                for _ in 0..=*copies {
                    soup.push(p.map(|(x, y, z)| [x, y, z]));
                }
            }
            let draw = |order: &[usize]| {
                let (mut z, mut ids) = (vec![0.0f32; 24 * 16], vec![0u32; 24 * 16]);
                for &i in order {
                    let Some((s, plane)) = on_screen(&view, soup[i]) else {
                        continue;
                    };
                    if let Some(bx) = pixel_box(&s, rect) {
                        raster_triangle(&s, &plane, i as u32 + 1, rect, bx, (&mut z, &mut ids), view.depth_range());
                    }
                }
                (z, ids)
            };
            let forward: Vec<usize> = (0..soup.len()).collect();
            let mut other: Vec<usize> = forward.iter().rev().copied().collect();
            other.rotate_left(rotate % soup.len());
            let (a, b) = (draw(&forward), draw(&other));
            prop_assert_eq!(&a.1, &b.1);
            prop_assert!(a.0.iter().zip(&b.0).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
    }
}
