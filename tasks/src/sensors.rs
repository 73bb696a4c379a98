//! GPS and compass exactly as Habitat's `nav.py`, and the observation types.

use homeseek_geometry::math::{Point3, Rotation, Vector3, yaw_of};

/// Habitat's `gps`: the agent's position relative to its start, in the
/// start's frame, as `[forward, right]` (`[-p'.z, p'.x]` with
/// `p' = R_start⁻¹ (p − p_start)`).
///
/// ```
/// use homeseek_geometry::math::{Point3, yaw_rotation};
/// use homeseek_tasks::gps;
/// // Facing -Z at the origin, 1 m forward is (0, 0, -1).
/// let g = gps(&Point3::origin(), &yaw_rotation(0.0), &Point3::new(0.0, 0.0, -1.0));
/// assert_eq!(g, [1.0, 0.0]);
/// ```
pub fn gps(start: &Point3, start_rotation: &Rotation, position: &Point3) -> [f32; 2] {
    let p: Vector3 = start_rotation.inverse() * (position - start);
    [-p.z, p.x]
}

/// Habitat's `compass`: the heading relative to the start's, in [−π, π],
/// positive to the left: `atan2(h.x, −h.z)` of `h = R_agent⁻¹ R_start (0,0,−1)`,
/// which equals `yaw_agent − yaw_start` wrapped to [−π, π].
///
/// ```
/// use homeseek_geometry::math::yaw_rotation;
/// use homeseek_tasks::compass;
/// let c = compass(&yaw_rotation(0.0), &yaw_rotation(0.5));
/// assert!((c - 0.5).abs() < 1e-6);
/// ```
pub fn compass(start_rotation: &Rotation, rotation: &Rotation) -> f32 {
    let q = rotation.inverse() * start_rotation;
    let h = q * Vector3::new(0.0, 0.0, -1.0);
    // atan2(h.x, -h.z) of the start heading seen from the agent is the
    // agent's turn relative to the start, with turn_left positive.
    libm::atan2f(h.x, -h.z)
}

/// The yaw of a rotation (radians about +Y, 0 facing −Z, positive left).
pub fn heading(rotation: &Rotation) -> f32 {
    yaw_of(rotation)
}
