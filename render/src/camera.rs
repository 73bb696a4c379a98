//! Pinhole cameras with Habitat's conventions: square pixels, the camera
//! looks along its -Z with +Y up, pixels row-major from the top-left.

use homeseek_geometry::math::{is_finite_pose, pitch_rotation, yaw_rotation};
use homeseek_geometry::{Point3, Pose, Vector3};

use crate::error::RenderError;

/// The largest image side accepted.
pub const MAX_SIDE: u32 = 8192;

/// A pinhole camera: intrinsics from the horizontal field of view and the
/// resolution (square pixels, as Habitat), and a camera-to-world pose.
///
/// ```
/// use homeseek_render::Camera;
/// use homeseek_geometry::Pose;
/// let cam = Camera::new(640, 480, 79.0, Pose::identity()).unwrap();
/// assert!((cam.fx - 388.19).abs() < 0.01); // Habitat's ObjectNav camera
/// assert_eq!(cam.fx, cam.fy);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length in pixels along x.
    pub fx: f32,
    /// Focal length in pixels along y (equal to `fx`).
    pub fy: f32,
    /// Principal point x (the image centre).
    pub cx: f32,
    /// Principal point y.
    pub cy: f32,
    /// Camera-to-world transform.
    pub pose: Pose,
    /// Near clip distance (m).
    pub near: f32,
    /// Far clip distance (m).
    pub far: f32,
}

impl Camera {
    /// A camera with near 0.01 m and far 1000 m.
    pub fn new(width: u32, height: u32, hfov_deg: f32, pose: Pose) -> Result<Camera, RenderError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(RenderError::Resolution {
                width,
                height,
                max: MAX_SIDE,
            });
        }
        if !(hfov_deg > 0.0 && hfov_deg < 180.0) {
            return Err(RenderError::FieldOfView(hfov_deg));
        }
        if !is_finite_pose(&pose) {
            return Err(RenderError::NotFinite("camera pose"));
        }
        let fx = (width as f32 * 0.5) / libm::tanf(hfov_deg.to_radians() * 0.5);
        Ok(Camera {
            width,
            height,
            fx,
            fy: fx,
            cx: width as f32 * 0.5,
            cy: height as f32 * 0.5,
            pose,
            near: 0.01,
            far: 1000.0,
        })
    }

    /// With other clip planes.
    pub fn with_clip(mut self, near: f32, far: f32) -> Result<Camera, RenderError> {
        if !(near > 0.0 && far > near && far.is_finite()) {
            return Err(RenderError::ClipPlanes { near, far });
        }
        self.near = near;
        self.far = far;
        Ok(self)
    }

    /// The camera of an agent standing at `agent` (on the floor) facing
    /// `yaw` (radians, 0 looks along -Z, positive turns left), with the
    /// sensor `sensor_height` above it, tilted by `tilt` (radians, positive
    /// looks up, as Habitat's LOOK_UP).
    pub fn from_agent(
        width: u32,
        height: u32,
        hfov_deg: f32,
        agent: Point3,
        yaw: f32,
        tilt: f32,
        sensor_height: f32,
    ) -> Result<Camera, RenderError> {
        if !(yaw.is_finite() && tilt.is_finite() && sensor_height.is_finite()) {
            return Err(RenderError::NotFinite("agent yaw, tilt or sensor height"));
        }
        let pose = Pose::from_parts(
            (agent.coords + Vector3::new(0.0, sensor_height, 0.0)).into(),
            yaw_rotation(yaw) * pitch_rotation(tilt),
        );
        Camera::new(width, height, hfov_deg, pose)
    }

    /// The vertical field of view in degrees.
    pub fn vfov_deg(&self) -> f32 {
        (2.0 * libm::atanf(self.cy / self.fy)).to_degrees()
    }

    /// The world-space ray through the centre of pixel `(x, y)`: origin and
    /// unit direction, and the factor turning ray distance into planar depth.
    pub fn pixel_ray(&self, x: u32, y: u32) -> (Point3, Vector3, f32) {
        let d = Vector3::new(
            (x as f32 + 0.5 - self.cx) / self.fx,
            -((y as f32 + 0.5 - self.cy) / self.fy),
            -1.0,
        );
        let len = d.norm();
        (
            self.pose * Point3::origin(),
            self.pose.rotation * (d / len),
            1.0 / len,
        )
    }
}
