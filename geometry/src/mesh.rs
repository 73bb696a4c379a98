//! Indexed triangle meshes with per-vertex colour, optional textured
//! materials and per-triangle semantics.

use alloc::collections::BTreeMap;
use alloc::vec::Vec;

use crate::aabb::Aabb;
use crate::error::GeometryError;
use crate::instance::InstanceId;
use crate::math::{Point3, Pose, Vector3, is_finite_point};
use crate::texture::{Material, MaterialId};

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
/// A triangle may also name one of the mesh's [`Material`]s; its colour is
/// then its vertex colours times the material's texture at its UVs. Meshes
/// without textures keep `triangle_materials` empty and pay nothing.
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
    /// The textured materials triangles refer to.
    pub materials: Vec<Material>,
    /// Each triangle's material: empty when no triangle has one, else one
    /// per triangle ([`MaterialId::NONE`] for vertex colour alone).
    pub triangle_materials: Vec<MaterialId>,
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

    /// Adds a triangle with its instance id (and no material).
    pub fn push_triangle(&mut self, t: [u32; 3], instance: InstanceId) {
        self.triangles.push(t);
        self.triangle_instances.push(instance);
        if !self.triangle_materials.is_empty() {
            self.triangle_materials.push(MaterialId::NONE);
        }
    }

    /// Adds a material and returns its id. (A textured triangle needs UVs:
    /// this gives the mesh `[0, 0]` ones if it has none.)
    pub fn push_material(&mut self, material: Material) -> MaterialId {
        if self.uvs.is_none() {
            self.uvs = Some(alloc::vec![[0.0, 0.0]; self.positions.len()]);
        }
        self.materials.push(material);
        MaterialId(self.materials.len() as u32 - 1)
    }

    /// Adds a triangle with its instance id and material.
    ///
    /// ```
    /// use std::sync::Arc;
    /// use homeseek_geometry::{InstanceId, Material, Point3, Texture, TriMesh};
    /// let mut m = TriMesh::new();
    /// let red = m.push_material(Material::new(Arc::new(
    ///     Texture::from_rgba8(1, 1, vec![[255, 0, 0, 255]]).unwrap(),
    /// )));
    /// let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]
    ///     .map(|[x, y, z]| m.push_vertex(Point3::new(x, y, z), [255; 4]));
    /// m.push_textured_triangle(v, InstanceId::NONE, red);
    /// assert!(m.material_of(0).is_some());
    /// m.validate().unwrap();
    /// ```
    pub fn push_textured_triangle(
        &mut self,
        t: [u32; 3],
        instance: InstanceId,
        material: MaterialId,
    ) {
        if material != MaterialId::NONE || !self.triangle_materials.is_empty() {
            self.triangle_materials
                .resize(self.triangles.len(), MaterialId::NONE);
            self.triangle_materials.push(material);
        }
        self.triangles.push(t);
        self.triangle_instances.push(instance);
    }

    /// Triangle `i`'s material, if it has one.
    pub fn material_of(&self, i: usize) -> Option<&Material> {
        self.triangle_materials
            .get(i)
            .and_then(|m| m.index())
            .and_then(|m| self.materials.get(m))
    }

    /// The distinct textures the materials use (each once, however many
    /// materials share it), in first-use order.
    ///
    /// ```
    /// use std::sync::Arc;
    /// use homeseek_geometry::{Material, Texture, TriMesh};
    /// let t = Arc::new(Texture::from_rgba8(2, 2, vec![[9; 4]; 4]).unwrap());
    /// let mut m = TriMesh::new();
    /// m.push_material(Material::new(t.clone()));
    /// m.push_material(Material::new(t));
    /// assert_eq!(m.textures().len(), 1);
    /// assert_eq!(m.textures()[0].memory_bytes(), 4 * (4 + 1));
    /// ```
    pub fn textures(&self) -> Vec<&alloc::sync::Arc<crate::texture::Texture>> {
        let mut out: Vec<&alloc::sync::Arc<crate::texture::Texture>> = Vec::new();
        for m in &self.materials {
            if !out.iter().any(|t| alloc::sync::Arc::ptr_eq(t, &m.texture)) {
                out.push(&m.texture);
            }
        }
        out
    }

    /// True when some triangle has a material.
    pub fn is_textured(&self) -> bool {
        self.triangle_materials
            .iter()
            .any(|m| *m != MaterialId::NONE)
    }

    /// A new mesh of the triangles `triangles` (in that order) and only the
    /// vertices they use, with their colours, UVs, instance ids and
    /// materials (textures still shared).
    pub fn subset(&self, triangles: impl IntoIterator<Item = usize>) -> TriMesh {
        let mut out = TriMesh {
            uvs: self.uvs.as_ref().map(|_| Vec::new()),
            materials: self.materials.clone(),
            ..TriMesh::default()
        };
        let mut made: BTreeMap<u32, u32> = BTreeMap::new();
        for t in triangles {
            let tri = self.triangles[t].map(|v| {
                *made.entry(v).or_insert_with(|| {
                    let i = out.positions.len() as u32;
                    out.positions.push(self.positions[v as usize]);
                    out.colors.push(self.colors[v as usize]);
                    if let (Some(dst), Some(src)) = (&mut out.uvs, &self.uvs) {
                        dst.push(src[v as usize]);
                    }
                    i
                })
            });
            let material = self
                .triangle_materials
                .get(t)
                .copied()
                .unwrap_or(MaterialId::NONE);
            out.push_textured_triangle(tri, self.triangle_instances[t], material);
        }
        out
    }

    /// Every triangle split into four at its edge midpoints: the same
    /// surfaces in four times the triangles (colours and UVs interpolated;
    /// instance ids and materials kept). Benchmarks use it to make
    /// scan-sized meshes of a home.
    ///
    /// ```
    /// use homeseek_geometry::{InstanceId, TriMesh};
    /// let mut m = TriMesh::new();
    /// m.push_cuboid([0.0; 3], [1.0; 3], [90; 4], InstanceId(2));
    /// let d = m.subdivided();
    /// assert_eq!(d.num_triangles(), 48);
    /// let area = |m: &TriMesh| (0..m.num_triangles()).map(|t| m.triangle_area(t)).sum::<f32>();
    /// assert!((area(&d) - area(&m)).abs() < 1e-5);
    /// ```
    pub fn subdivided(&self) -> TriMesh {
        let mut out = TriMesh {
            uvs: self.uvs.as_ref().map(|_| Vec::new()),
            materials: self.materials.clone(),
            ..TriMesh::default()
        };
        let midpoint = |out: &mut TriMesh, i: usize, j: usize| {
            let p = Point3::from((self.positions[i].coords + self.positions[j].coords) * 0.5);
            let (a, b) = (self.colors[i], self.colors[j]);
            let c = [0, 1, 2, 3].map(|k| ((u16::from(a[k]) + u16::from(b[k])) / 2) as u8);
            let v = out.push_vertex(p, c);
            if let (Some(dst), Some(src)) = (&mut out.uvs, &self.uvs) {
                dst[v as usize] = [0, 1].map(|k| 0.5 * (src[i][k] + src[j][k]));
            }
            v
        };
        for t in 0..self.num_triangles() {
            let [a, b, c] = self.triangles[t].map(|v| v as usize);
            let (pa, pb, pc) = (
                midpoint(&mut out, a, a),
                midpoint(&mut out, b, b),
                midpoint(&mut out, c, c),
            );
            let (ab, bc, ca) = (
                midpoint(&mut out, a, b),
                midpoint(&mut out, b, c),
                midpoint(&mut out, c, a),
            );
            let id = self.triangle_instances[t];
            let material = self
                .triangle_materials
                .get(t)
                .copied()
                .unwrap_or(MaterialId::NONE);
            for tri in [[pa, ab, ca], [ab, pb, bc], [ca, bc, pc], [ab, bc, ca]] {
                out.push_textured_triangle(tri, id, material);
            }
        }
        out
    }

    /// Shortens the mesh to its first `vertices` vertices and `triangles`
    /// triangles (a snapshot taken before more were added). Materials stay.
    pub fn truncate(&mut self, vertices: usize, triangles: usize) {
        self.positions.truncate(vertices);
        self.colors.truncate(vertices);
        if let Some(uv) = &mut self.uvs {
            uv.truncate(vertices);
        }
        self.triangles.truncate(triangles);
        self.triangle_instances.truncate(triangles);
        self.triangle_materials.truncate(triangles);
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

    /// Appends `other`, re-indexing its vertices and materials (whose
    /// textures stay shared). UVs survive when both meshes have them, when
    /// this one is empty, or when either has materials (the side without
    /// them gets `[0, 0]`, which no textured triangle reads).
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        let had_vertices = !self.positions.is_empty();
        let keep = !self.materials.is_empty() || !other.materials.is_empty();
        let (nv_self, nv_other) = (self.positions.len(), other.positions.len());
        self.uvs = match (self.uvs.take(), &other.uvs) {
            (Some(mut a), Some(b)) => {
                a.extend_from_slice(b);
                Some(a)
            }
            (None, Some(b)) if !had_vertices => Some(b.clone()),
            (None, Some(b)) if keep => {
                let mut a = alloc::vec![[0.0, 0.0]; nv_self];
                a.extend_from_slice(b);
                Some(a)
            }
            (Some(mut a), None) if keep => {
                a.resize(nv_self + nv_other, [0.0, 0.0]);
                Some(a)
            }
            _ => None,
        };
        if !other.triangle_materials.is_empty() {
            let first = self.materials.len() as u32;
            self.materials.extend_from_slice(&other.materials);
            self.triangle_materials
                .resize(self.triangles.len(), MaterialId::NONE);
            self.triangle_materials
                .extend(other.triangle_materials.iter().map(|m| match m.index() {
                    Some(i) => MaterialId(first + i as u32),
                    None => MaterialId::NONE,
                }));
        } else if !self.triangle_materials.is_empty() {
            self.triangle_materials.resize(
                self.triangles.len() + other.triangles.len(),
                MaterialId::NONE,
            );
        }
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
        if !self.triangle_materials.is_empty() {
            if self.triangle_materials.len() != self.triangles.len() {
                return Err(GeometryError::InvalidMesh(alloc::format!(
                    "{} material ids for {} triangles",
                    self.triangle_materials.len(),
                    self.triangles.len()
                )));
            }
            let nm = self.materials.len();
            if let Some((i, m)) = self
                .triangle_materials
                .iter()
                .enumerate()
                .find(|(_, m)| m.index().is_some_and(|k| k >= nm))
            {
                return Err(GeometryError::InvalidMesh(alloc::format!(
                    "triangle {i} uses material {} but there are {nm}",
                    m.0
                )));
            }
            if self.uvs.is_none() && self.is_textured() {
                return Err(GeometryError::InvalidMesh(
                    "textured triangles but no texture coordinates".into(),
                ));
            }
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
