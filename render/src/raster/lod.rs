//! Levels of detail: simplified stand-ins for clusters far from the camera.
//!
//! Real models put thousands of triangles where a 128² camera has a few
//! pixels, and most of those triangles cover no pixel centre: they cost
//! their transform and rejection and change nothing. With
//! [`super::RasterOptions::level_of_detail`] each culling cluster gets
//! simplified copies, made by vertex clustering on world grids of cells
//! [`FINEST_CELL`], twice that, ... ([`LEVELS`] grids):
//!
//! - every vertex moves to the mean of the mesh's vertices in its cell, one
//!   mean per cell for the whole mesh, so neighbouring clusters at the same
//!   level still meet edge to edge;
//! - a triangle with two corners in one cell vanishes, and of triangles
//!   left with the same three cells, instance and material only the first
//!   is kept (double-sided surfaces keep one side);
//! - a corner keeps the colour and texture coordinates of the vertex it
//!   came from, one per cell and material in a cluster (a texture seam
//!   inside a cell takes one side's coordinates);
//! - a level is kept only when it has at most three quarters of the
//!   triangles of the finer one kept before it.
//!
//! No vertex moves farther than its cell's diagonal, and each level records
//! how far its cluster's vertices did move. When drawing, a cluster uses
//! the coarsest level whose move, projected at the nearest depth of the
//! cluster's box, is within the tolerance: a bound for every vertex in
//! view, however it is placed on the screen. The
//! choice depends on the camera and the cluster alone, so the frame is
//! still a function of the set of triangles drawn, and occlusion culling
//! and tiling change none of its bits.

use alloc::vec;
use alloc::vec::Vec;

use homeseek_geometry::{MaterialId, TriMesh};

use super::Cluster;
use super::vertices::ClusterPoints;
use homeseek_geometry::math::floor;

/// The side of the finest grid's cells, in metres.
pub const FINEST_CELL: f32 = 0.001;

/// How many grids, each of cells twice the size of the one before
/// ([`FINEST_CELL`] to 64 times it).
pub const LEVELS: usize = 7;

/// One simplified copy of a cluster.
#[derive(Clone, Copy, Debug)]
pub(super) struct Level {
    /// The farthest any of the cluster's vertices moved, in metres (at
    /// most its cell's diagonal).
    pub(super) error: f32,
    /// The side of the grid's cells, in metres (read by the tests that
    /// check the bound against the grid).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(super) side: f32,
    /// Ranges of [`Lod::order`], [`Lod::local`] and
    /// [`Lod::cluster_points`].
    pub(super) cluster: Cluster,
}

/// Every cluster's levels: their triangles in a mesh of their own.
pub(super) struct Lod {
    /// The simplified triangles; the renderer numbers them after the
    /// mesh's own (triangle `n + i` is this mesh's `i`).
    pub(super) mesh: TriMesh,
    /// The shading of each: that of the triangle it stands for.
    pub(super) shade: Vec<f32>,
    /// Triangle numbers (`n + i`) in level order.
    pub(super) order: Vec<u32>,
    /// For each entry of `order`, its corners in its level's vertex list.
    pub(super) local: Vec<[u8; 3]>,
    /// Each level's vertices, level after level, copied by coordinate (as
    /// the rasterizer's).
    pub(super) cluster_points: ClusterPoints,
    /// The levels, finest first within each cluster (a cluster's
    /// [`Cluster::lods`] range).
    pub(super) levels: Vec<Level>,
}

/// The cells of one grid: each vertex's cell and each cell's mean.
pub(super) struct Grid {
    pub(super) cell_of: Vec<u32>,
    pub(super) mean: Vec<[f32; 3]>,
}

impl Grid {
    pub(super) fn new(mesh: &TriMesh, side: f32) -> Grid {
        // `as` saturates and sends NaN to 0: every vertex gets a cell.
        let keys: Vec<[i64; 3]> = mesh
            .positions
            .iter()
            .map(|p| [p.x, p.y, p.z].map(|c| floor(c / side) as i64))
            .collect();
        let key = |v: u32| keys[v as usize];
        let mut by_cell: Vec<u32> = (0..mesh.num_vertices() as u32).collect();
        by_cell.sort_unstable_by_key(|&v| (key(v), v));
        let mut cell_of = vec![0u32; mesh.num_vertices()];
        let mut mean = Vec::new();
        let mut run = 0;
        while run < by_cell.len() {
            let k = key(by_cell[run]);
            let end = run + by_cell[run..].iter().take_while(|&&v| key(v) == k).count();
            let mut sum = [0.0f64; 3];
            for &v in &by_cell[run..end] {
                let p = mesh.positions[v as usize];
                sum[0] += f64::from(p.x);
                sum[1] += f64::from(p.y);
                sum[2] += f64::from(p.z);
                cell_of[v as usize] = mean.len() as u32;
            }
            let n = (end - run) as f64;
            mean.push(sum.map(|s| (s / n) as f32));
            run = end;
        }
        Grid { cell_of, mean }
    }
}

impl Lod {
    /// The levels of every cluster of `mesh` (`order` and `clusters` as
    /// the renderer made them, `shade` per triangle). Each cluster's box
    /// grows to hold its levels, and its `lods` names them.
    pub(super) fn build(
        mesh: &TriMesh,
        order: &[u32],
        cluster_vertices: &[u32],
        clusters: &mut [Cluster],
        shade: &[f32],
    ) -> Lod {
        let n = mesh.num_triangles() as u32;
        // Each level's vertices (into the copies' mesh), level after level:
        // needed only to build the levels and their positions.
        let mut level_vertices: Vec<u32> = Vec::new();
        let mut lod = Lod {
            mesh: TriMesh {
                materials: mesh.materials.clone(),
                uvs: mesh.uvs.as_ref().map(|_| Vec::new()),
                ..TriMesh::default()
            },
            shade: Vec::new(),
            order: Vec::new(),
            local: Vec::new(),
            cluster_points: ClusterPoints::default(),
            levels: Vec::new(),
        };
        let grids: Vec<(f32, Grid)> = (0..LEVELS)
            .map(|k| {
                let side = FINEST_CELL * (1u32 << k) as f32;
                (side, Grid::new(mesh, side))
            })
            .collect();
        let material = |t: u32| {
            mesh.triangle_materials
                .get(t as usize)
                .copied()
                .unwrap_or(MaterialId::NONE)
        };
        let mut kept: Vec<(u32, [u32; 3])> = Vec::new();
        let mut seen: Vec<([u32; 3], u32, MaterialId)> = Vec::new();
        let mut slots: Vec<(u32, MaterialId, u8)> = Vec::new();
        for cl in clusters.iter_mut() {
            let first = lod.levels.len() as u32;
            let mut finer = (cl.end - cl.start) as usize;
            let (mut lo, mut hi) = (
                [0, 1, 2].map(|k| cl.center[k] - cl.half[k]),
                [0, 1, 2].map(|k| cl.center[k] + cl.half[k]),
            );
            for (side, grid) in &grids {
                kept.clear();
                seen.clear();
                for &t in &order[cl.start as usize..cl.end as usize] {
                    let cells = mesh.triangles[t as usize].map(|v| grid.cell_of[v as usize]);
                    if cells[0] == cells[1] || cells[1] == cells[2] || cells[0] == cells[2] {
                        continue;
                    }
                    let mut sorted = cells;
                    sorted.sort_unstable();
                    let id = (
                        sorted,
                        mesh.triangle_instances[t as usize].get(),
                        material(t),
                    );
                    if seen.contains(&id) {
                        continue;
                    }
                    seen.push(id);
                    kept.push((t, cells));
                }
                if kept.len() * 4 > finer * 3 {
                    continue;
                }
                finer = kept.len();
                let start = lod.order.len();
                let vfirst = level_vertices.len();
                slots.clear();
                for &(t, cells) in &kept {
                    let m = material(t);
                    let src = mesh.triangles[t as usize];
                    let mut corners = [0u32; 3];
                    let mut local = [0u8; 3];
                    for j in 0..3 {
                        let at = slots.iter().position(|s| s.0 == cells[j] && s.1 == m);
                        let slot = match at {
                            Some(i) => slots[i].2,
                            None => {
                                let p = grid.mean[cells[j] as usize];
                                for k in 0..3 {
                                    lo[k] = lo[k].min(p[k]);
                                    hi[k] = hi[k].max(p[k]);
                                }
                                let v = src[j] as usize;
                                let new = lod.mesh.push_vertex(p.into(), mesh.colors[v]);
                                if let (Some(out), Some(uvs)) = (&mut lod.mesh.uvs, &mesh.uvs) {
                                    out[new as usize] = uvs[v];
                                }
                                let s = (level_vertices.len() - vfirst) as u8;
                                level_vertices.push(new);
                                slots.push((cells[j], m, s));
                                s
                            }
                        };
                        local[j] = slot;
                        corners[j] = level_vertices[vfirst + slot as usize];
                    }
                    lod.order.push(n + lod.mesh.num_triangles() as u32);
                    lod.local.push(local);
                    lod.mesh.triangles.push(corners);
                    lod.mesh
                        .triangle_instances
                        .push(mesh.triangle_instances[t as usize]);
                    if !mesh.triangle_materials.is_empty() {
                        lod.mesh.triangle_materials.push(m);
                    }
                    lod.shade.push(shade[t as usize]);
                }
                // How far its vertices moved: at most the cell's diagonal,
                // and often much less.
                let verts = &cluster_vertices[cl.vertices.0 as usize..cl.vertices.1 as usize];
                let moved = verts
                    .iter()
                    .map(|&v| {
                        let (p, m) = (
                            mesh.positions[v as usize],
                            grid.mean[grid.cell_of[v as usize] as usize],
                        );
                        let d = [p.x - m[0], p.y - m[1], p.z - m[2]];
                        d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
                    })
                    .fold(0.0f32, f32::max);
                lod.levels.push(Level {
                    // Rounded up a hair, so the bound survives rounding.
                    error: libm::sqrtf(moved) * 1.0001 + 1e-7,
                    side: *side,
                    cluster: Cluster {
                        center: cl.center,
                        half: cl.half,
                        start: start as u32,
                        end: lod.order.len() as u32,
                        vertices: (vfirst as u32, level_vertices.len() as u32),
                        lods: (0, 0),
                    },
                });
            }
            cl.lods = (first, lod.levels.len() as u32);
            cl.center = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
            cl.half = [0, 1, 2].map(|k| 0.5 * (hi[k] - lo[k]));
        }
        lod.cluster_points = ClusterPoints::new(&lod.mesh.positions, &level_vertices);
        lod
    }
}
