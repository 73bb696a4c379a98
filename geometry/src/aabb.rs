//! Axis-aligned bounding boxes.

use crate::math::{Point3, Pose, Vector3};

/// An axis-aligned box `[min, max]`.
///
/// The *empty* box ([`Aabb::EMPTY`]) has `min = +∞`, `max = -∞`; it is the
/// identity of [`Aabb::union`] and contains nothing. A box with
/// `min == max` is a single point and is not empty.
///
/// ```
/// use homeseek_geometry::{Aabb, Point3};
/// let a = Aabb::new(Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 1.0, 1.0));
/// let b = Aabb::new(Point3::new(0.5, 0.5, 0.5), Point3::new(2.0, 2.0, 2.0));
/// assert_eq!(a.intersection(&b).volume(), 0.125);
/// assert!(a.union(&b).contains_aabb(&a));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The corner with the smallest coordinates.
    pub min: Point3,
    /// The corner with the largest coordinates.
    pub max: Point3,
}

impl Aabb {
    /// The empty box: contains nothing, identity of union.
    pub const EMPTY: Aabb = Aabb {
        min: Point3::new(f32::INFINITY, f32::INFINITY, f32::INFINITY),
        max: Point3::new(f32::NEG_INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY),
    };

    /// The box with these corners (not reordered: `min > max` on an axis is empty).
    pub const fn new(min: Point3, max: Point3) -> Self {
        Aabb { min, max }
    }

    /// The box centred at `center` with half-extents `half`.
    pub fn from_center_half_extents(center: Point3, half: Vector3) -> Self {
        Aabb::new(center - half, center + half)
    }

    /// The smallest box containing every point (empty for no points).
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a Point3>) -> Self {
        points
            .into_iter()
            .fold(Aabb::EMPTY, |b, p| b.including_point(p))
    }

    /// True when the box contains no point.
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// The centre; meaningless for an empty box.
    pub fn center(&self) -> Point3 {
        nalgebra::center(&self.min, &self.max)
    }

    /// The size along each axis (zero for an empty box).
    pub fn extents(&self) -> Vector3 {
        if self.is_empty() {
            Vector3::zeros()
        } else {
            self.max - self.min
        }
    }

    /// Half the size along each axis.
    pub fn half_extents(&self) -> Vector3 {
        self.extents() * 0.5
    }

    /// The volume (zero for an empty box).
    pub fn volume(&self) -> f32 {
        let e = self.extents();
        e.x * e.y * e.z
    }

    /// The smallest box containing both.
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb::new(self.min.inf(&other.min), self.max.sup(&other.max))
    }

    /// The overlap of both boxes (possibly empty).
    pub fn intersection(&self, other: &Aabb) -> Aabb {
        let b = Aabb::new(self.min.sup(&other.min), self.max.inf(&other.max));
        if b.is_empty() { Aabb::EMPTY } else { b }
    }

    /// This box grown to include `p`.
    pub fn including_point(&self, p: &Point3) -> Aabb {
        Aabb::new(self.min.inf(p), self.max.sup(p))
    }

    /// This box grown by `margin` on every side (a negative margin shrinks it).
    pub fn expanded(&self, margin: f32) -> Aabb {
        let m = Vector3::repeat(margin);
        Aabb::new(self.min - m, self.max + m)
    }

    /// True when `p` lies inside or on the boundary.
    pub fn contains_point(&self, p: &Point3) -> bool {
        p.x >= self.min.x
            && p.x <= self.max.x
            && p.y >= self.min.y
            && p.y <= self.max.y
            && p.z >= self.min.z
            && p.z <= self.max.z
    }

    /// True when `other` lies entirely inside this box (an empty box is inside every box).
    pub fn contains_aabb(&self, other: &Aabb) -> bool {
        other.is_empty() || (self.contains_point(&other.min) && self.contains_point(&other.max))
    }

    /// True when the boxes share at least one point (touching counts).
    pub fn intersects(&self, other: &Aabb) -> bool {
        !self.is_empty()
            && !other.is_empty()
            && self.min.x <= other.max.x
            && other.min.x <= self.max.x
            && self.min.y <= other.max.y
            && other.min.y <= self.max.y
            && self.min.z <= other.max.z
            && other.min.z <= self.max.z
    }

    /// How deep the boxes overlap on their shallowest axis (`<= 0` when they
    /// are apart or only touch). Used for "does not intersect, touching allowed".
    pub fn penetration(&self, other: &Aabb) -> f32 {
        let dx = self.max.x.min(other.max.x) - self.min.x.max(other.min.x);
        let dy = self.max.y.min(other.max.y) - self.min.y.max(other.min.y);
        let dz = self.max.z.min(other.max.z) - self.min.z.max(other.min.z);
        dx.min(dy).min(dz)
    }

    /// The Euclidean distance from `p` to the box (zero inside).
    pub fn distance_to_point(&self, p: &Point3) -> f32 {
        let d = (self.min - p).sup(&(p - self.max)).sup(&Vector3::zeros());
        d.norm()
    }

    /// The eight corners (in x-fastest order).
    pub fn corners(&self) -> [Point3; 8] {
        let (a, b) = (self.min, self.max);
        core::array::from_fn(|i| {
            Point3::new(
                if i & 1 == 0 { a.x } else { b.x },
                if i & 2 == 0 { a.y } else { b.y },
                if i & 4 == 0 { a.z } else { b.z },
            )
        })
    }

    /// The box bounding this box after a rigid transform.
    pub fn transformed(&self, pose: &Pose) -> Aabb {
        if self.is_empty() {
            return Aabb::EMPTY;
        }
        Aabb::from_points(self.corners().map(|c| pose * c).iter())
    }
}

impl Default for Aabb {
    fn default() -> Self {
        Aabb::EMPTY
    }
}
