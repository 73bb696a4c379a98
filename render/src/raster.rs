//! The CPU rasterizer: near-plane clipping, perspective-correct
//! interpolation, a z-buffer, and simple shading.

use alloc::vec;
use alloc::vec::Vec;

use homeseek_geometry::{TriMesh, Vector3};

use crate::camera::Camera;

/// One rendered view: row-major from the top-left, `width × height` each.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Colour, 8 bits per channel.
    pub rgb: Vec<[u8; 3]>,
    /// Planar depth (distance along the camera's -Z) in metres; 0 where no
    /// geometry is in view, as Habitat's depth sensor.
    pub depth: Vec<f32>,
    /// Semantic instance id of the visible triangle; 0 for none.
    pub semantic: Vec<u32>,
}

/// Habitat's depth normalisation: clip to `[min, max]` and map to `[0, 1]`;
/// pixels with no geometry stay 0.
pub fn normalize_depth(depth: &[f32], min: f32, max: f32) -> Vec<f32> {
    depth
        .iter()
        .map(|&d| {
            if d <= 0.0 {
                0.0
            } else {
                (d.clamp(min, max) - min) / (max - min)
            }
        })
        .collect()
}

/// Renders a mesh: holds it, with per-triangle normals for shading.
pub struct Rasterizer<'a> {
    mesh: &'a TriMesh,
    normals: Vec<Vector3>,
}

/// A vertex in camera space with its attributes.
#[derive(Clone, Copy)]
struct Cv {
    p: Vector3,
    color: [f32; 3],
}

impl<'a> Rasterizer<'a> {
    /// Prepares `mesh` for rendering.
    pub fn new(mesh: &'a TriMesh) -> Self {
        let normals = (0..mesh.num_triangles())
            .map(|i| mesh.face_normal(i).unwrap_or_else(Vector3::zeros))
            .collect();
        Rasterizer { mesh, normals }
    }

    /// RGB, depth and semantic ids for `camera`. Both sides of every
    /// triangle are drawn (scans and homes have one-sided surfaces).
    pub fn render(&self, camera: &Camera) -> Frame {
        let (w, h) = (camera.width as usize, camera.height as usize);
        let mut frame = Frame {
            width: camera.width,
            height: camera.height,
            rgb: vec![[0, 0, 0]; w * h],
            depth: vec![0.0; w * h],
            semantic: vec![0; w * h],
        };
        // The z-buffer holds 1/depth (larger is nearer); 0 is empty.
        let mut inv_z = vec![0.0f32; w * h];
        let world_to_cam = camera.pose.inverse();
        let light = Vector3::new(0.3, 0.9, 0.4).normalize();
        let cam_positions: Vec<Vector3> = self
            .mesh
            .positions
            .iter()
            .map(|p| (world_to_cam * p).coords)
            .collect();
        for (t, tri) in self.mesh.triangles.iter().enumerate() {
            let v = tri.map(|i| Cv {
                p: cam_positions[i as usize],
                color: self.mesh.colors[i as usize].map(|c| c as f32)[..3]
                    .try_into()
                    .expect("rgb"),
            });
            // Frustum rejection: all corners beyond the near or far plane.
            if v.iter().all(|c| -c.p.z < camera.near) || v.iter().all(|c| -c.p.z > camera.far) {
                continue;
            }
            let n = self.normals[t];
            let shade = 0.55 + 0.45 * n.dot(&light).abs();
            let id = self.mesh.triangle_instances[t];
            let clipped = clip_near(&v, camera.near);
            for k in 1..clipped.len().saturating_sub(1) {
                self.fill(
                    camera,
                    [clipped[0], clipped[k], clipped[k + 1]],
                    shade,
                    id,
                    &mut frame,
                    &mut inv_z,
                );
            }
        }
        for (d, &iz) in frame.depth.iter_mut().zip(&inv_z) {
            *d = if iz > 0.0 { 1.0 / iz } else { 0.0 };
        }
        frame
    }

    fn fill(
        &self,
        cam: &Camera,
        v: [Cv; 3],
        shade: f32,
        id: u32,
        frame: &mut Frame,
        inv_z: &mut [f32],
    ) {
        let (w, h) = (cam.width as i64, cam.height as i64);
        // Screen positions and 1/depth at the corners.
        let s = v.map(|c| {
            let z = -c.p.z;
            (
                cam.cx + cam.fx * c.p.x / z,
                cam.cy - cam.fy * c.p.y / z,
                1.0 / z,
            )
        });
        let area = (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[2].0 - s[0].0) * (s[1].1 - s[0].1);
        if area.abs() < 1e-12 || !area.is_finite() {
            return;
        }
        let min_x = (libm::floorf(s.iter().map(|p| p.0).fold(f32::INFINITY, f32::min)).max(-1e9)
            as i64)
            .max(0);
        let max_x = (libm::ceilf(s.iter().map(|p| p.0).fold(f32::NEG_INFINITY, f32::max)).min(1e9)
            as i64)
            .min(w - 1);
        let min_y = (libm::floorf(s.iter().map(|p| p.1).fold(f32::INFINITY, f32::min)).max(-1e9)
            as i64)
            .max(0);
        let max_y = (libm::ceilf(s.iter().map(|p| p.1).fold(f32::NEG_INFINITY, f32::max)).min(1e9)
            as i64)
            .min(h - 1);
        let inv_area = 1.0 / area;
        let (near_inv, far_inv) = (1.0 / cam.near, 1.0 / cam.far);
        for py in min_y..=max_y {
            let y = py as f32 + 0.5;
            for px in min_x..=max_x {
                let x = px as f32 + 0.5;
                // Barycentric weights from edge functions.
                let w0 = ((s[1].0 - x) * (s[2].1 - y) - (s[2].0 - x) * (s[1].1 - y)) * inv_area;
                let w1 = ((s[2].0 - x) * (s[0].1 - y) - (s[0].0 - x) * (s[2].1 - y)) * inv_area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                // 1/z is linear in screen space: perspective-correct depth.
                let iz = w0 * s[0].2 + w1 * s[1].2 + w2 * s[2].2;
                let i = (py * w + px) as usize;
                if iz <= inv_z[i] || iz > near_inv || iz < far_inv {
                    continue;
                }
                inv_z[i] = iz;
                frame.semantic[i] = id;
                // Attributes interpolate as attr/z, then divide by 1/z.
                let (a, b, c) = (w0 * s[0].2 / iz, w1 * s[1].2 / iz, w2 * s[2].2 / iz);
                let mut rgb = [0u8; 3];
                for (k, out) in rgb.iter_mut().enumerate() {
                    *out = ((a * v[0].color[k] + b * v[1].color[k] + c * v[2].color[k]) * shade)
                        .clamp(0.0, 255.0) as u8;
                }
                frame.rgb[i] = rgb;
            }
        }
    }
}

/// Clips a camera-space triangle to the half-space in front of the near
/// plane (`-z >= near`), giving 0, 3 or 4 vertices (Sutherland-Hodgman).
fn clip_near(v: &[Cv; 3], near: f32) -> Vec<Cv> {
    let inside = |c: &Cv| -c.p.z >= near;
    let mut out = Vec::with_capacity(4);
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        if inside(&a) {
            out.push(a);
        }
        if inside(&a) != inside(&b) {
            let t = (-near - a.p.z) / (b.p.z - a.p.z);
            let lerp = |x: f32, y: f32| x + (y - x) * t;
            out.push(Cv {
                p: a.p + (b.p - a.p) * t,
                color: [
                    lerp(a.color[0], b.color[0]),
                    lerp(a.color[1], b.color[1]),
                    lerp(a.color[2], b.color[2]),
                ],
            });
        }
    }
    out
}
