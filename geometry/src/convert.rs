//! Conversions to and from the glam types that parry3d (and rapier3d) speak.
//!
//! homeseek's own API is nalgebra; parry3d 0.31 and rapier3d 0.36 take
//! `glam::Vec3` / `glam::Quat` (re-exported as `parry3d::math`). Every
//! crossing goes through this module so there is exactly one place where the
//! two worlds meet.

use crate::math::{Point3, Pose, Rotation, Vector3};
use parry3d::math as pm;

/// A point as parry's vector type.
#[inline]
pub fn point_to_parry(p: &Point3) -> pm::Vector {
    pm::Vector::new(p.x, p.y, p.z)
}

/// A vector as parry's vector type.
#[inline]
pub fn vector_to_parry(v: &Vector3) -> pm::Vector {
    pm::Vector::new(v.x, v.y, v.z)
}

/// parry's vector type as a point.
#[inline]
pub fn point_from_parry(v: pm::Vector) -> Point3 {
    Point3::new(v.x, v.y, v.z)
}

/// parry's vector type as a vector.
#[inline]
pub fn vector_from_parry(v: pm::Vector) -> Vector3 {
    Vector3::new(v.x, v.y, v.z)
}

/// A rotation as parry's rotation type (`glam::Quat`).
#[inline]
pub fn rotation_to_parry(r: &Rotation) -> pm::Rotation {
    let q = r.quaternion();
    pm::Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// parry's rotation type as a rotation.
#[inline]
pub fn rotation_from_parry(r: pm::Rotation) -> Rotation {
    Rotation::new_unchecked(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z))
}

/// A pose as parry's pose type.
#[inline]
pub fn pose_to_parry(p: &Pose) -> pm::Pose {
    pm::Pose::from_parts(
        vector_to_parry(&p.translation.vector),
        rotation_to_parry(&p.rotation),
    )
}

/// parry's pose type as a pose.
#[inline]
pub fn pose_from_parry(p: &pm::Pose) -> Pose {
    Pose::from_parts(
        nalgebra::Translation3::from(vector_from_parry(p.translation)),
        rotation_from_parry(p.rotation),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::yaw_rotation;

    #[test]
    fn round_trips_are_exact() {
        let p = Point3::new(1.5, -2.25, 3.0);
        assert_eq!(point_from_parry(point_to_parry(&p)), p);
        let r = yaw_rotation(0.7);
        assert_eq!(rotation_from_parry(rotation_to_parry(&r)), r);
        let pose = Pose::from_parts(nalgebra::Translation3::new(1.0, 2.0, 3.0), r);
        assert_eq!(pose_from_parry(&pose_to_parry(&pose)), pose);
    }
}
