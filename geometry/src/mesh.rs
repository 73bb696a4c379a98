//! Indexed triangle meshes with per-vertex colour and per-triangle semantics.

use alloc::vec::Vec;

use crate::aabb::Aabb;
use crate::error::GeometryError;
use crate::instance::InstanceId;
use crate::math::{Point3, Pose, Vector3, is_finite_point};

/// An RGBA colour, 8 bits per channel.
pub type Rgba = [u8; 4];

/// An indexed triangle mesh.
///
/// Every vertex has a position and a colour (`colors.len() == positions.len()`);
/// texture coordinates are kept where a file provides them. Every triangle has
/// a semantic instance id (`triangle_instances.len() == triangles.len()`),
/// [`InstanceId::NONE`] for unlabelled geometry. Triangles are counter-clockwise
/// seen from their front side.
///
/// ```
/// use homeseek_geometry::{InstanceId, Point3, TriMesh};
/// let mut m = TriMesh::new();
/// let a = m.push_vertex(Point3::new(0.0, 0.0, 0.0), [255, 0, 0, 255]);
/// let b = m.push_vertex(Point3::new(1.0, 0.0, 0.0), [255, 0, 0, 255]);
/// let c = m.push_vertex(Point3::new(0.0, 0.0, -1.0), [255, 0, 0, 255]);
/// m.push_triangle([a, b, c], InstanceId(7));
/// assert_eq!(m.face_normal(0).unwrap().y, 1.0); // faces up
/// m.validate().unwrap();
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<Point3>,
    /// Vertex colours (same length as `positions`).
    pub colors: Vec<Rgba>,
    /// Texture coordinates, when the source had them (same length as `positions`).
    pub uvs: Option<Vec<[f32; 2]>>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Semantic instance id of each triangle.
    pub triangle_instances: Vec<InstanceId>,
}

impl TriMesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn num_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// True when the mesh has no triangle.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Adds a vertex and returns its index. (A mesh with UVs gets `[0, 0]`.)
    pub fn push_vertex(&mut self, p: Point3, color: Rgba) -> u32 {
        let i = self.positions.len() as u32;
        self.positions.push(p);
        self.colors.push(color);
        if let Some(uv) = &mut self.uvs {
            uv.push([0.0, 0.0]);
        }
        i
    }

    /// Adds a triangle with its instance id.
    pub fn push_triangle(&mut self, t: [u32; 3], instance: InstanceId) {
        self.triangles.push(t);
        self.triangle_instances.push(instance);
    }

    /// The three corners of triangle `i`.
    pub fn triangle(&self, i: usize) -> [Point3; 3] {
        self.triangles[i].map(|v| self.positions[v as usize])
    }

    /// Appends an axis-aligned box `[min, max]`: 8 vertices of `color` and
    /// 12 triangles of `instance`, every face outward and counter-clockwise
    /// (a closed, consistently wound mesh).
    ///
    /// ```
    /// use homeseek_geometry::{InstanceId, TriMesh};
    /// let mut m = TriMesh::new();
    /// m.push_cuboid([-1.0, 0.0, -1.0], [1.0, 2.0, 1.0], [200, 200, 200, 255], InstanceId(3));
    /// assert_eq!((m.num_vertices(), m.num_triangles()), (8, 12));
    /// // Every face points away from the centre.
    /// for t in 0..12 {
    ///     let [a, ..] = m.triangle(t);
    ///     let out = a.coords - homeseek_geometry::Vector3::new(0.0, 1.0, 0.0);
    ///     assert!(m.face_normal(t).unwrap().dot(&out) > 0.0);
    /// }
    /// ```
    pub fn push_cuboid(&mut self, min: [f32; 3], max: [f32; 3], color: Rgba, instance: InstanceId) {
        let base = self.num_vertices() as u32;
        for i in 0..8 {
            let p = Point3::new(
                if i & 1 == 0 { min[0] } else { max[0] },
                if i & 2 == 0 { min[1] } else { max[1] },
                if i & 4 == 0 { min[2] } else { max[2] },
            );
            self.push_vertex(p, color);
        }
        // Vertex i has bit 0 = +x, bit 1 = +y, bit 2 = +z.
        const FACES: [[u32; 4]; 6] = [
            [0, 4, 6, 2], // -x
            [1, 3, 7, 5], // +x
            [0, 1, 5, 4], // -y
            [2, 6, 7, 3], // +y
            [0, 2, 3, 1], // -z
            [4, 5, 7, 6], // +z
        ];
        for f in FACES {
            self.push_triangle([base + f[0], base + f[1], base + f[2]], instance);
            self.push_triangle([base + f[0], base + f[2], base + f[3]], instance);
        }
    }

    /// Appends `other`, re-indexing its vertices. UVs survive only when both
    /// meshes have them (or this one is empty).
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        let had_vertices = !self.positions.is_empty();
        self.uvs = match (self.uvs.take(), &other.uvs) {
            (Some(mut a), Some(b)) => {
                a.extend_from_slice(b);
                Some(a)
            }
            (None, Some(b)) if !had_vertices => Some(b.clone()),
            _ => None,
        };
        self.positions.extend_from_slice(&other.positions);
        self.colors.extend_from_slice(&other.colors);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|v| v + base)));
        self.triangle_instances
            .extend_from_slice(&other.triangle_instances);
    }

    /// Moves every vertex by `pose`.
    pub fn transform(&mut self, pose: &Pose) {
        for p in &mut self.positions {
            *p = pose * *p;
        }
    }

    /// The bounding box of the vertices that triangles use.
    pub fn aabb(&self) -> Aabb {
        Aabb::from_points(self.positions.iter())
    }

    /// The bounding box of a range of triangles.
    pub fn triangles_aabb(&self, range: core::ops::Range<usize>) -> Aabb {
        self.triangles[range]
            .iter()
            .flat_map(|t| t.iter())
            .fold(Aabb::EMPTY, |b, &v| {
                b.including_point(&self.positions[v as usize])
            })
    }

    /// The unit normal of triangle `i`, or `None` when it is degenerate.
    pub fn face_normal(&self, i: usize) -> Option<Vector3> {
        let [a, b, c] = self.triangle(i);
        let n = (b - a).cross(&(c - a));
        let len = n.norm();
        (len > 1e-12 && len.is_finite()).then(|| n / len)
    }

    /// The area of triangle `i`.
    pub fn triangle_area(&self, i: usize) -> f32 {
        let [a, b, c] = self.triangle(i);
        0.5 * (b - a).cross(&(c - a)).norm()
    }

    /// Area-weighted vertex normals (zero for vertices no triangle uses).
    pub fn vertex_normals(&self) -> Vec<Vector3> {
        let mut n = alloc::vec![Vector3::zeros(); self.positions.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|v| self.positions[v as usize]);
            let w = (b - a).cross(&(c - a));
            for &v in t {
                n[v as usize] += w;
            }
        }
        for v in &mut n {
            let l = v.norm();
            if l > 1e-12 {
                *v /= l;
            }
        }
        n
    }

    /// Checks the invariants: parallel arrays agree, indices are in range,
    /// positions and UVs are finite.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let nv = self.positions.len();
        if self.colors.len() != nv {
            return Err(GeometryError::InvalidMesh(alloc::format!(
                "{} colours for {nv} vertices",
                self.colors.len()
            )));
        }
        if let Some(uv) = &self.uvs {
            if uv.len() != nv {
                return Err(GeometryError::InvalidMesh(alloc::format!(
                    "{} texture coordinates for {nv} vertices",
                    uv.len()
                )));
            }
            if let Some(i) = uv
                .iter()
                .position(|t| !t[0].is_finite() || !t[1].is_finite())
            {
                return Err(GeometryError::InvalidMesh(alloc::format!(
                    "texture coordinate {i} is not finite"
                )));
            }
        }
        if self.triangle_instances.len() != self.triangles.len() {
            return Err(GeometryError::InvalidMesh(alloc::format!(
                "{} instance ids for {} triangles",
                self.triangle_instances.len(),
                self.triangles.len()
            )));
        }
        if let Some(i) = self.positions.iter().position(|p| !is_finite_point(p)) {
            return Err(GeometryError::InvalidMesh(alloc::format!(
                "vertex {i} is not finite: {:?}",
                self.positions[i]
            )));
        }
        for (i, t) in self.triangles.iter().enumerate() {
            if let Some(&v) = t.iter().find(|&&v| v as usize >= nv) {
                return Err(GeometryError::InvalidMesh(alloc::format!(
                    "triangle {i} uses vertex {v} but there are {nv} vertices"
                )));
            }
        }
        Ok(())
    }
}
