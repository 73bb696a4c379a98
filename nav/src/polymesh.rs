//! The polygon layer of the navmesh: convex polygons with adjacency, the
//! detail triangles that give their heights, islands, and the grid index
//! that locates points. Everything here is read from the polygons alone;
//! the point queries on it are in [`crate::query`], the walk across storeys
//! in `walk`, `try_step` in [`crate::motion`]. The visibility structure
//! (`visibility`) is built from a [`PolyMesh`], and [`crate::NavMesh`] holds
//! both.

use alloc::vec;
use alloc::vec::Vec;
use core::ops::Range;

use homeseek_geometry::{Aabb, Point3, Vector2};

use crate::error::NavError;
use crate::plane::{EPS, xz};
use crate::settings::NavMeshSettings;

/// One convex polygon of the navmesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// Its corners, indices into [`PolyMesh::vertices`], in order around it.
    pub vertices: Vec<u32>,
    /// For edge `i` (from corner `i` to `i + 1`): the polygon across it, or
    /// `None` where the edge is a wall (a boundary of the walkable area).
    pub neighbours: Vec<Option<u32>>,
    /// The island (connected piece) it belongs to.
    pub island: u32,
    /// Its surface area (m², from the detail mesh).
    pub area: f32,
    /// Its detail triangles, a range of [`PolyMesh::detail_triangles`].
    pub detail: Range<u32>,
    /// Its bounds.
    pub aabb: Aabb,
}

/// A connected piece of the navmesh. Furniture tops and small patches are
/// islands of their own, which is why episode generators filter by radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Island {
    /// Index, 0 for the largest by area.
    pub id: u32,
    /// Total walkable area (m²).
    pub area: f32,
    /// Largest distance from `centroid` to one of its polygon corners (Habitat's `island_radius`).
    pub radius: f32,
    /// Centroid of its polygon corners.
    pub centroid: Point3,
    /// Number of polygons.
    pub polygons: u32,
}

/// The navmesh's polygons and what is derived from them alone: areas,
/// bounds, islands, the point index. A [`crate::NavMesh`] dereferences to
/// its `PolyMesh`, so every query here is a navmesh query.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyMesh {
    pub(crate) settings: NavMeshSettings,
    pub(crate) vertices: Vec<Point3>,
    pub(crate) polygons: Vec<Polygon>,
    pub(crate) detail: Vec<[Point3; 3]>,
    pub(crate) islands: Vec<Island>,
    pub(crate) index: GridIndex,
    pub(crate) bounds: Aabb,
}

/// Polygons binned on a uniform floor-plane grid, for point location.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GridIndex {
    pub(crate) x0: f32,
    pub(crate) z0: f32,
    pub(crate) nx: usize,
    pub(crate) nz: usize,
    pub(crate) bins: Vec<Vec<u32>>,
}

impl GridIndex {
    /// Bin size (m). A constant, so that binning a coordinate is a
    /// subtraction and a truncation (the visibility test bins every row of
    /// every segment it tests).
    pub(crate) const CELL: f32 = 1.0;

    fn new(bounds: &Aabb, polygons: &[Polygon]) -> Self {
        let cell = Self::CELL;
        let nx = (libm::ceilf((bounds.max.x - bounds.min.x) / cell) as usize).max(1);
        let nz = (libm::ceilf((bounds.max.z - bounds.min.z) / cell) as usize).max(1);
        let mut g = GridIndex {
            x0: bounds.min.x,
            z0: bounds.min.z,
            nx,
            nz,
            bins: vec![Vec::new(); nx * nz],
        };
        for (i, p) in polygons.iter().enumerate() {
            let (xs, zs) = g.span(p.aabb.min.x, p.aabb.max.x, p.aabb.min.z, p.aabb.max.z);
            for iz in zs.clone() {
                for ix in xs.clone() {
                    g.bins[iz * nx + ix].push(i as u32);
                }
            }
        }
        g
    }

    /// Bin ranges covering `[x0, x1] × [z0, z1]` (clamped to the grid).
    pub(crate) fn span(&self, x0: f32, x1: f32, z0: f32, z1: f32) -> (Range<usize>, Range<usize>) {
        // Truncating a non-negative value is its floor (and NaN clamps to 0
        // either way), without libm's software floor.
        let f = |v: f32, o: f32, n: usize| {
            (((v - o) * (1.0 / Self::CELL)).max(0.0) as usize).min(n - 1)
        };
        (
            f(x0, self.x0, self.nx)..f(x1, self.x0, self.nx) + 1,
            f(z0, self.z0, self.nz)..f(z1, self.z0, self.nz) + 1,
        )
    }
}

pub(crate) fn triangle_area(t: &[Point3; 3]) -> f32 {
    0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm()
}

impl PolyMesh {
    /// Derives areas, bounds, islands and the point index from stored
    /// vertices, polygons and detail triangles.
    pub(crate) fn assemble(
        settings: NavMeshSettings,
        vertices: Vec<Point3>,
        mut polygons: Vec<Polygon>,
        detail: Vec<[Point3; 3]>,
    ) -> PolyMesh {
        for p in &mut polygons {
            let mut aabb = Aabb::from_points(p.vertices.iter().map(|&v| &vertices[v as usize]));
            let mut area = 0.0;
            for t in &detail[p.detail.start as usize..p.detail.end as usize] {
                aabb = t.iter().fold(aabb, |b, q| b.including_point(q));
                area += triangle_area(t);
            }
            p.aabb = aabb;
            p.area = area;
        }
        let islands = label_islands(&mut polygons, &vertices);
        let bounds = polygons.iter().fold(Aabb::EMPTY, |b, p| b.union(&p.aabb));
        let index = GridIndex::new(&bounds, &polygons);
        PolyMesh {
            settings,
            vertices,
            polygons,
            detail,
            islands,
            index,
            bounds,
        }
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &NavMeshSettings {
        &self.settings
    }

    /// Polygon corner positions.
    pub fn vertices(&self) -> &[Point3] {
        &self.vertices
    }

    /// The polygons.
    pub fn polygons(&self) -> &[Polygon] {
        &self.polygons
    }

    /// The detail triangles (heights), grouped by polygon.
    pub fn detail_triangles(&self) -> &[[Point3; 3]] {
        &self.detail
    }

    /// Islands, largest first.
    pub fn islands(&self) -> &[Island] {
        &self.islands
    }

    /// Total walkable area (m²).
    pub fn navigable_area(&self) -> f32 {
        self.islands.iter().map(|i| i.area).sum()
    }

    /// Bounds of the walkable surface.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The island with this index.
    pub fn island(&self, id: u32) -> Result<&Island, NavError> {
        self.islands.get(id as usize).ok_or(NavError::NoSuchIsland {
            island: id,
            count: self.islands.len(),
        })
    }

    /// True when two polygons of the island overlap on the floor plane.
    pub(crate) fn island_overlaps(&self, island: u32) -> bool {
        for (bi, bin) in self.index.bins.iter().enumerate() {
            let _ = bi;
            for (k, &a) in bin.iter().enumerate() {
                let pa = &self.polygons[a as usize];
                if pa.island != island {
                    continue;
                }
                for &b in &bin[k + 1..] {
                    let pb = &self.polygons[b as usize];
                    if pb.island == island && self.polygons_overlap(a, b) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// True when the interiors of two convex polygons overlap on the floor
    /// plane (separating-axis test over both polygons' edges).
    fn polygons_overlap(&self, a: u32, b: u32) -> bool {
        let pts = |p: u32| -> Vec<Vector2> {
            self.polygons[p as usize]
                .vertices
                .iter()
                .map(|&v| xz(&self.vertices[v as usize]))
                .collect()
        };
        let (pa, pb) = (pts(a), pts(b));
        for poly in [&pa, &pb] {
            for i in 0..poly.len() {
                let e = poly[(i + 1) % poly.len()] - poly[i];
                let axis = Vector2::new(-e.y, e.x);
                let proj = |q: &[Vector2]| {
                    q.iter()
                        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                            (lo.min(axis.dot(p)), hi.max(axis.dot(p)))
                        })
                };
                let (a0, a1) = proj(&pa);
                let (b0, b1) = proj(&pb);
                let tol = EPS * axis.norm();
                if a1 <= b0 + tol || b1 <= a0 + tol {
                    return false;
                }
            }
        }
        true
    }

    /// Vertices whose incident polygons fall into more than one group when
    /// joined only across edges that contain the vertex.
    pub(crate) fn pinch_points(&self) -> Vec<Vector2> {
        let mut around: Vec<Vec<u32>> = vec![Vec::new(); self.vertices.len()];
        for (pi, p) in self.polygons.iter().enumerate() {
            for &v in &p.vertices {
                around[v as usize].push(pi as u32);
            }
        }
        let mut out = Vec::new();
        for (v, polys) in around.iter().enumerate() {
            if polys.len() < 2 {
                continue;
            }
            // Flood from the first polygon across edges through `v`.
            let mut reached = vec![polys[0]];
            let mut k = 0;
            while k < reached.len() {
                let p = &self.polygons[reached[k] as usize];
                k += 1;
                let n = p.vertices.len();
                for i in 0..n {
                    let (a, b) = (p.vertices[i], p.vertices[(i + 1) % n]);
                    if (a as usize == v || b as usize == v)
                        && let Some(nb) = p.neighbours[i]
                        && polys.contains(&nb)
                        && !reached.contains(&nb)
                    {
                        reached.push(nb);
                    }
                }
            }
            if reached.len() < polys.len() {
                out.push(xz(&self.vertices[v]));
            }
        }
        out
    }
}

/// Connected components over polygon adjacency, numbered largest area first.
fn label_islands(polygons: &mut [Polygon], vertices: &[Point3]) -> Vec<Island> {
    let mut comp = vec![u32::MAX; polygons.len()];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for start in 0..polygons.len() {
        if comp[start] != u32::MAX {
            continue;
        }
        let id = groups.len() as u32;
        let mut members = vec![start];
        comp[start] = id;
        let mut k = 0;
        while k < members.len() {
            let p = members[k];
            k += 1;
            for n in polygons[p].neighbours.iter().flatten() {
                if comp[*n as usize] == u32::MAX {
                    comp[*n as usize] = id;
                    members.push(*n as usize);
                }
            }
        }
        groups.push(members);
    }
    let mut islands: Vec<(f32, Vec<usize>)> = groups
        .into_iter()
        .map(|g| (g.iter().map(|&p| polygons[p].area).sum(), g))
        .collect();
    // Largest first; ties keep discovery order so the numbering is deterministic.
    islands.sort_by(|a, b| b.0.total_cmp(&a.0));
    islands
        .into_iter()
        .enumerate()
        .map(|(id, (area, members))| {
            let mut corners: Vec<u32> = members
                .iter()
                .flat_map(|&p| polygons[p].vertices.iter().copied())
                .collect();
            corners.sort_unstable();
            corners.dedup();
            let centroid = Point3::from(
                corners
                    .iter()
                    .map(|&v| vertices[v as usize].coords)
                    .sum::<homeseek_geometry::Vector3>()
                    / corners.len() as f32,
            );
            let radius = corners
                .iter()
                .map(|&v| (vertices[v as usize] - centroid).norm())
                .fold(0.0, f32::max);
            for &p in &members {
                polygons[p].island = id as u32;
            }
            Island {
                id: id as u32,
                area,
                radius,
                centroid,
                polygons: members.len() as u32,
            }
        })
        .collect()
}
