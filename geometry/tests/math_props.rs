//! Property tests: AABB algebra, OBBs, transforms and quaternion round trips.

use homeseek_geometry::math::{quat_from_xyzw, quat_to_xyzw, yaw_of, yaw_rotation};
use homeseek_geometry::{Aabb, Obb, Point3, Pose, Vector3};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Point3> {
    (-50.0f32..50.0, -50.0f32..50.0, -50.0f32..50.0).prop_map(|(x, y, z)| Point3::new(x, y, z))
}

fn aabb() -> impl Strategy<Value = Aabb> {
    (point(), point()).prop_map(|(a, b)| Aabb::new(a.inf(&b), a.sup(&b)))
}

fn pose() -> impl Strategy<Value = Pose> {
    (point(), -3.2f32..3.2, -1.5f32..1.5, -3.2f32..3.2).prop_map(|(t, yaw, pitch, roll)| {
        Pose::from_parts(
            t.coords.into(),
            nalgebra::UnitQuaternion::from_euler_angles(roll, pitch, yaw),
        )
    })
}

proptest! {
    #[test]
    fn union_contains_both_and_is_commutative(a in aabb(), b in aabb()) {
        let u = a.union(&b);
        prop_assert!(u.contains_aabb(&a) && u.contains_aabb(&b));
        prop_assert_eq!(u, b.union(&a));
        prop_assert_eq!(a.union(&Aabb::EMPTY), a);
    }

    #[test]
    fn union_is_associative(a in aabb(), b in aabb(), c in aabb()) {
        prop_assert_eq!(a.union(&b).union(&c), a.union(&b.union(&c)));
    }

    #[test]
    fn intersection_is_inside_both(a in aabb(), b in aabb()) {
        let i = a.intersection(&b);
        prop_assert!(a.contains_aabb(&i) && b.contains_aabb(&i));
        prop_assert_eq!(i, b.intersection(&a));
        prop_assert!(i.volume() <= a.volume().min(b.volume()) + 1e-3);
        // Overlapping boxes have positive penetration exactly when the
        // intersection has volume.
        prop_assert_eq!(a.penetration(&b) > 0.0, i.volume() > 0.0);
        prop_assert_eq!(a.intersects(&b), !i.is_empty());
    }

    #[test]
    fn containment_agrees_with_distance(a in aabb(), p in point()) {
        prop_assert_eq!(a.contains_point(&p), a.distance_to_point(&p) == 0.0);
        prop_assert!(a.distance_to_point(&p) <= (p - a.center()).norm() + 1e-3);
    }

    #[test]
    fn transformed_box_contains_transformed_points(a in aabb(), t in pose(), u in 0.0f32..1.0, v in 0.0f32..1.0, w in 0.0f32..1.0) {
        let p = Point3::new(
            a.min.x + (a.max.x - a.min.x) * u,
            a.min.y + (a.max.y - a.min.y) * v,
            a.min.z + (a.max.z - a.min.z) * w,
        );
        prop_assert!(a.transformed(&t).expanded(1e-3).contains_point(&(t * p)));
    }

    #[test]
    fn poses_round_trip(t in pose(), p in point()) {
        let back = t.inverse() * (t * p);
        prop_assert!((back - p).norm() < 1e-3);
    }

    #[test]
    fn yaw_round_trips(yaw in -3.1f32..3.1) {
        prop_assert!((yaw_of(&yaw_rotation(yaw)) - yaw).abs() < 1e-5);
        let q = yaw_rotation(yaw);
        prop_assert_eq!(quat_from_xyzw(quat_to_xyzw(&q)).unwrap(), q);
    }

    #[test]
    fn obb_holds_its_corners_and_its_aabb_holds_it(c in point(), h in (0.01f32..5.0, 0.01f32..5.0, 0.01f32..5.0), yaw in -3.1f32..3.1) {
        let b = Obb::new(c, Vector3::new(h.0, h.1, h.2), yaw);
        let bb = b.aabb().expanded(1e-4);
        for k in b.corners() {
            prop_assert!(b.contains_point(&k));
            prop_assert!(b.distance_to_point(&k) < 1e-3);
            prop_assert!(bb.contains_point(&k));
        }
        prop_assert!(b.contains_point(&c));
    }
}

#[test]
fn bad_quaternions_are_rejected() {
    assert!(quat_from_xyzw([f32::NAN, 0.0, 0.0, 1.0]).is_none());
    assert!(quat_from_xyzw([0.0, 0.0, 0.0, 2.0]).is_none());
    assert!(quat_from_xyzw([0.0, 0.0, 0.0, 1.0]).is_some());
}

#[test]
fn empty_box_behaves() {
    let e = Aabb::EMPTY;
    assert!(e.is_empty() && e.volume() == 0.0 && !e.contains_point(&Point3::origin()));
    assert!(!e.intersects(&Aabb::new(Point3::origin(), Point3::new(1.0, 1.0, 1.0))));
}
