//! Math types shared by every homeseek crate.
//!
//! homeseek follows Habitat's conventions: **Y is up**, the agent and cameras
//! face **-Z**, lengths are metres and the simulator works in `f32`. Yaw is a
//! rotation about +Y; a positive yaw turns left (counter-clockwise seen from
//! above), exactly as Habitat's `TURN_LEFT`.
//!
//! Trigonometry goes through [`libm`] so that the same seed gives the same
//! bits on every target (native and wasm32), which `std`'s platform maths does
//! not promise.

/// A point in world or local space (metres).
pub type Point3 = nalgebra::Point3<f32>;
/// A displacement or direction (metres).
pub type Vector3 = nalgebra::Vector3<f32>;
/// A 2-D vector on the floor plane, `(x, z)`.
pub type Vector2 = nalgebra::Vector2<f32>;
/// A rotation, stored as a unit quaternion.
pub type Rotation = nalgebra::UnitQuaternion<f32>;
/// A rigid transform: rotation then translation.
pub type Pose = nalgebra::Isometry3<f32>;

/// The world up axis, `+Y`.
pub const UP: Vector3 = Vector3::new(0.0, 1.0, 0.0);
/// The direction an agent or camera looks at zero yaw and tilt, `-Z`.
pub const FORWARD: Vector3 = Vector3::new(0.0, 0.0, -1.0);

/// A rotation of `yaw` radians about +Y (positive turns left).
///
/// Built from `libm` sine and cosine so it is bit-identical on every target.
///
/// ```
/// use homeseek_geometry::math::{yaw_rotation, FORWARD};
/// let left = yaw_rotation(core::f32::consts::FRAC_PI_2) * FORWARD;
/// assert!((left.x - -1.0).abs() < 1e-6 && left.z.abs() < 1e-6);
/// ```
pub fn yaw_rotation(yaw: f32) -> Rotation {
    let (s, c) = (libm::sinf(yaw * 0.5), libm::cosf(yaw * 0.5));
    Rotation::new_unchecked(nalgebra::Quaternion::new(c, 0.0, s, 0.0))
}

/// A rotation of `pitch` radians about +X: positive tilts the forward
/// direction (-Z) up toward +Y, as Habitat's LOOK_UP.
///
/// ```
/// use homeseek_geometry::math::{pitch_rotation, FORWARD};
/// let up = pitch_rotation(core::f32::consts::FRAC_PI_2) * FORWARD;
/// assert!((up.y - 1.0).abs() < 1e-6);
/// ```
pub fn pitch_rotation(pitch: f32) -> Rotation {
    let (s, c) = (libm::sinf(pitch * 0.5), libm::cosf(pitch * 0.5));
    Rotation::new_unchecked(nalgebra::Quaternion::new(c, s, 0.0, 0.0))
}

/// The yaw (rotation about +Y) of a rotation's forward direction, in `(-π, π]`.
///
/// For a pure yaw rotation this inverts [`yaw_rotation`]. For a rotation with
/// tilt or roll it is the heading of its forward vector projected on the floor.
pub fn yaw_of(rotation: &Rotation) -> f32 {
    let f = rotation * FORWARD;
    // Forward at yaw θ is (-sin θ, 0, -cos θ).
    libm::atan2f(-f.x, -f.z)
}

/// A quaternion as Habitat writes it in files: `[x, y, z, w]`.
pub fn quat_to_xyzw(rotation: &Rotation) -> [f32; 4] {
    let q = rotation.quaternion();
    [q.i, q.j, q.k, q.w]
}

/// Reads an `[x, y, z, w]` quaternion, rejecting non-finite or far from unit ones.
///
/// The quaternion is kept bit-for-bit when its norm is within `1e-3` of one, so
/// a value written by [`quat_to_xyzw`] reads back identical; otherwise it is
/// an error rather than a silent renormalisation.
pub fn quat_from_xyzw(q: [f32; 4]) -> Option<Rotation> {
    if !q.iter().all(|v| v.is_finite()) {
        return None;
    }
    let n2 = q.iter().map(|v| v * v).sum::<f32>();
    if (n2 - 1.0).abs() > 2e-3 {
        return None;
    }
    Some(Rotation::new_unchecked(nalgebra::Quaternion::new(
        q[3], q[0], q[1], q[2],
    )))
}

/// `floor`, inlined (`libm::floorf` is a call, and grids and texture
/// lookups run it in their innermost loops): exact for every `f32`, so the
/// same bits as `floorf` on every target; NaN and infinities pass through.
///
/// ```
/// use homeseek_geometry::math::floor;
/// for x in [2.5f32, -2.5, -0.0, 1e-30, -1e-30, 8_388_607.5, -8_388_607.5, 1e30, f32::INFINITY] {
///     assert_eq!(floor(x).to_bits(), libm::floorf(x).to_bits(), "{x}");
/// }
/// assert!(floor(f32::NAN).is_nan());
/// ```
#[inline]
pub fn floor(x: f32) -> f32 {
    // Beyond 2^23 every f32 is an integer; zero keeps its sign.
    if x.abs() >= 8_388_608.0 || x.is_nan() || x == 0.0 {
        return x;
    }
    let i = x as i32 as f32;
    if i > x { i - 1.0 } else { i }
}

/// True when every coordinate is finite.
pub fn is_finite_point(p: &Point3) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

/// True when every coordinate is finite.
pub fn is_finite_vector(v: &Vector3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

/// True when the pose's translation and rotation are finite.
pub fn is_finite_pose(p: &Pose) -> bool {
    is_finite_vector(&p.translation.vector) && p.rotation.coords.iter().all(|v| v.is_finite())
}
