//! Gravity-aligned oriented bounding boxes.

use crate::aabb::Aabb;
use crate::math::{Point3, Rotation, Vector3, yaw_rotation};

/// A box rotated only about +Y (gravity-aligned), as Habitat's semantic
/// scenes describe objects and as the ObjectNav view-point rule uses them.
///
/// ```
/// use homeseek_geometry::{Obb, Point3, Vector3};
/// let b = Obb::new(Point3::new(0.0, 0.5, 0.0), Vector3::new(1.0, 0.5, 0.25), core::f32::consts::FRAC_PI_2);
/// // Rotated by 90°, the long side now runs along Z.
/// let aabb = b.aabb();
/// assert!((aabb.max.z - 1.0).abs() < 1e-6 && (aabb.max.x - 0.25).abs() < 1e-6);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obb {
    /// Centre of the box.
    pub center: Point3,
    /// Half-size along the box's local axes.
    pub half_extents: Vector3,
    /// Rotation about +Y (positive turns left).
    pub rotation: Rotation,
}

impl Obb {
    /// A box with the given centre, half-extents and yaw (radians).
    pub fn new(center: Point3, half_extents: Vector3, yaw: f32) -> Self {
        Obb {
            center,
            half_extents,
            rotation: yaw_rotation(yaw),
        }
    }

    /// The OBB equal to an axis-aligned box.
    pub fn from_aabb(aabb: &Aabb) -> Self {
        Obb {
            center: aabb.center(),
            half_extents: aabb.half_extents(),
            rotation: Rotation::identity(),
        }
    }

    /// The eight corners in world space.
    pub fn corners(&self) -> [Point3; 8] {
        let h = self.half_extents;
        core::array::from_fn(|i| {
            let l = Vector3::new(
                if i & 1 == 0 { -h.x } else { h.x },
                if i & 2 == 0 { -h.y } else { h.y },
                if i & 4 == 0 { -h.z } else { h.z },
            );
            self.center + self.rotation * l
        })
    }

    /// The axis-aligned box bounding this box.
    pub fn aabb(&self) -> Aabb {
        Aabb::from_points(self.corners().iter())
    }

    /// `p` in the box's local frame (centre at the origin).
    pub fn to_local(&self, p: &Point3) -> Vector3 {
        self.rotation.inverse() * (p - self.center)
    }

    /// True when `p` lies inside or on the boundary (with `1e-5` m slack for rounding).
    pub fn contains_point(&self, p: &Point3) -> bool {
        let l = self.to_local(p);
        let h = self.half_extents;
        l.x.abs() <= h.x + 1e-5 && l.y.abs() <= h.y + 1e-5 && l.z.abs() <= h.z + 1e-5
    }

    /// The Euclidean distance from `p` to the box (zero inside).
    pub fn distance_to_point(&self, p: &Point3) -> f32 {
        let l = self.to_local(p);
        let h = self.half_extents;
        Vector3::new(
            (l.x.abs() - h.x).max(0.0),
            (l.y.abs() - h.y).max(0.0),
            (l.z.abs() - h.z).max(0.0),
        )
        .norm()
    }
}
