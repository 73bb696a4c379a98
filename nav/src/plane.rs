//! Floor-plane (x, z) helpers shared by the navmesh queries.

use homeseek_geometry::{Point3, Vector2};

/// Distances below this (metres) count as touching: the tolerance of every
/// floor-plane test (segment visibility, point in polygon, the storey walk).
pub(crate) const EPS: f32 = 1e-5;

/// A point's floor-plane coordinates `(x, z)`.
#[inline]
pub(crate) fn xz(p: &Point3) -> Vector2 {
    Vector2::new(p.x, p.z)
}

/// The 2-D cross product (z-component of `a × b`).
#[inline]
pub(crate) fn cross(a: Vector2, b: Vector2) -> f32 {
    a.x * b.y - a.y * b.x
}

/// The closest point of segment `[a, b]` to `p`.
pub(crate) fn closest_on_segment(p: Vector2, a: Vector2, b: Vector2) -> Vector2 {
    let d = b - a;
    let len2 = d.norm_squared();
    if len2 <= 0.0 {
        return a;
    }
    a + d * ((p - a).dot(&d) / len2).clamp(0.0, 1.0)
}
