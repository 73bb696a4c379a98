//! A conservative top-down occupancy grid: "can an agent walk here".
//!
//! The generator uses it to keep every home navigable while it places
//! furniture, and tests use [`WalkGrid::from_scene`] to check the finished
//! scene independently of how it was made. It is deliberately simpler and
//! more pessimistic than a navmesh: obstacles are box footprints grown by the
//! agent's clearance, and a cell is blocked when it touches one.

use alloc::vec;
use alloc::vec::Vec;

use super::floorplan::Rect;
use crate::category::ObjectCategory;
use crate::scene::Scene;

/// The occupancy grid of one level.
#[derive(Clone, Debug)]
pub struct WalkGrid {
    x0: f32,
    z0: f32,
    cell: f32,
    nx: usize,
    nz: usize,
    clearance: f32,
    floor: Vec<bool>,
    blocked: Vec<u16>,
}

/// What [`WalkGrid::report`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct WalkReport {
    /// Free (walkable) cells.
    pub free_cells: usize,
    /// Connected pieces of free space (4-neighbourhood). 1 means one island.
    pub components: usize,
    /// Cells in each piece, largest first.
    pub component_sizes: Vec<usize>,
}

impl WalkGrid {
    /// An empty grid over `bounds` (no floor yet) with square cells of `cell`
    /// metres; obstacles will be grown by `clearance` metres.
    pub fn new(bounds: Rect, cell: f32, clearance: f32) -> Self {
        let nx = (libm::ceilf(bounds.width() / cell) as usize).max(1) + 2;
        let nz = (libm::ceilf(bounds.depth() / cell) as usize).max(1) + 2;
        // Cells sit on one world lattice (multiples of `cell`), so two grids
        // of the same cell size over different bounds agree cell for cell.
        WalkGrid {
            x0: libm::floorf(bounds.x0 / cell) * cell - cell,
            z0: libm::floorf(bounds.z0 / cell) * cell - cell,
            cell,
            nx,
            nz,
            clearance,
            floor: vec![false; nx * nz],
            blocked: vec![0; nx * nz],
        }
    }

    /// Builds the grid of a finished scene's level 0 from its triangles
    /// ([`WalkGrid::from_scene_level`] with level 0).
    pub fn from_scene(scene: &Scene, cell: f32, clearance: f32, agent_height: f32) -> Self {
        Self::from_scene_level(scene, 0, cell, clearance, agent_height)
    }

    /// Builds the grid of one level of a finished scene from its
    /// triangles: floor is under the upward faces of the level's `floor`
    /// objects (a stairwell cut out of a floor stays open); every other
    /// triangle (ceilings aside) whose height range reaches into
    /// `(floor + 0.02, floor + agent_height)` blocks its footprint. Working
    /// from triangles rather than object boxes keeps door openings open (a
    /// door frame's box spans its opening).
    ///
    /// ```
    /// use homeseek_geometry::procgen::{generate_home, walkable::WalkGrid, HomeParams};
    /// let home = generate_home(&HomeParams { storeys: 2, ..HomeParams::default() }, 4).unwrap();
    /// for level in 0..2 {
    ///     let grid = WalkGrid::from_scene_level(&home, level, 0.1, 0.18, 1.5);
    ///     assert!(grid.report().free_cells > 1000);
    /// }
    /// ```
    pub fn from_scene_level(
        scene: &Scene,
        level: u32,
        cell: f32,
        clearance: f32,
        agent_height: f32,
    ) -> Self {
        let b = scene.mesh.aabb();
        let floor_y = scene
            .levels
            .iter()
            .find(|l| l.index == level)
            .map_or(0.0, |l| l.floor_y);
        let mut g = WalkGrid::new(
            Rect {
                x0: b.min.x,
                z0: b.min.z,
                x1: b.max.x,
                z1: b.max.z,
            },
            cell,
            clearance,
        );
        for o in scene
            .objects_of(ObjectCategory::Floor)
            .filter(|o| o.level == level)
        {
            for t in o.triangles.clone() {
                if scene.mesh.face_normal(t).is_some_and(|n| n.y > 0.99) {
                    let tb = crate::aabb::Aabb::from_points(scene.mesh.triangle(t).iter());
                    g.add_floor(&Rect {
                        x0: tb.min.x,
                        z0: tb.min.z,
                        x1: tb.max.x,
                        z1: tb.max.z,
                    });
                }
            }
        }
        let (lo, hi) = (floor_y + 0.02, floor_y + agent_height);
        for (t, &id) in scene.mesh.triangle_instances.iter().enumerate() {
            if matches!(
                scene.category_of(id),
                Some(ObjectCategory::Floor | ObjectCategory::Ceiling)
            ) {
                continue;
            }
            let tb = crate::aabb::Aabb::from_points(scene.mesh.triangle(t).iter());
            if tb.min.y < hi && tb.max.y > lo {
                g.stamp(
                    &Rect {
                        x0: tb.min.x,
                        z0: tb.min.z,
                        x1: tb.max.x,
                        z1: tb.max.z,
                    },
                    1,
                );
            }
        }
        g
    }

    /// Number of cells along x and z.
    pub fn size(&self) -> (usize, usize) {
        (self.nx, self.nz)
    }

    fn idx(&self, ix: usize, iz: usize) -> usize {
        iz * self.nx + ix
    }

    fn cell_center(&self, ix: usize, iz: usize) -> (f32, f32) {
        (
            self.x0 + (ix as f32 + 0.5) * self.cell,
            self.z0 + (iz as f32 + 0.5) * self.cell,
        )
    }

    /// Cell index range `[lo, hi)` whose cells overlap `[a, b]` (open overlap).
    fn span(&self, a: f32, b: f32, origin: f32, n: usize) -> (usize, usize) {
        let lo = libm::floorf((a - origin) / self.cell).max(0.0) as usize;
        let hi = (libm::ceilf((b - origin) / self.cell).max(0.0) as usize).min(n);
        (lo.min(n), hi)
    }

    /// Marks cells whose centre lies in `r` as floor.
    pub fn add_floor(&mut self, r: &Rect) {
        let (x_lo, x_hi) = self.span(r.x0, r.x1, self.x0, self.nx);
        let (z_lo, z_hi) = self.span(r.z0, r.z1, self.z0, self.nz);
        for iz in z_lo..z_hi {
            for ix in x_lo..x_hi {
                let (cx, cz) = self.cell_center(ix, iz);
                if cx >= r.x0 && cx <= r.x1 && cz >= r.z0 && cz <= r.z1 {
                    let i = self.idx(ix, iz);
                    self.floor[i] = true;
                }
            }
        }
    }

    /// Adds (`delta = 1`) or removes (`delta = -1`) an obstacle footprint,
    /// grown by the clearance; every cell it touches is blocked.
    pub fn stamp(&mut self, r: &Rect, delta: i32) {
        let c = self.clearance;
        let (x_lo, x_hi) = self.span(r.x0 - c, r.x1 + c, self.x0, self.nx);
        let (z_lo, z_hi) = self.span(r.z0 - c, r.z1 + c, self.z0, self.nz);
        for iz in z_lo..z_hi {
            for ix in x_lo..x_hi {
                let i = self.idx(ix, iz);
                self.blocked[i] = (self.blocked[i] as i32 + delta).max(0) as u16;
            }
        }
    }

    /// True when the cell is floor and touches no obstacle.
    pub fn is_free_cell(&self, ix: usize, iz: usize) -> bool {
        let i = self.idx(ix, iz);
        self.floor[i] && self.blocked[i] == 0
    }

    /// Counts free cells and their connected pieces.
    pub fn report(&self) -> WalkReport {
        let (report, _) = self.label();
        report
    }

    /// Keeps only the largest connected piece of free floor (the rest stops
    /// being floor), so queries like [`WalkGrid::free_near`] ask "reachable".
    pub fn keep_largest_component(&mut self) {
        let (_, labels) = self.label();
        let mut counts = alloc::collections::BTreeMap::new();
        for &l in labels.iter().flatten() {
            *counts.entry(l).or_insert(0usize) += 1;
        }
        let best = counts
            .iter()
            .max_by_key(|(l, c)| (**c, core::cmp::Reverse(**l)))
            .map(|(l, _)| *l);
        for (i, l) in labels.iter().enumerate() {
            if *l != best || l.is_none() {
                self.floor[i] = false;
            }
        }
    }

    fn label(&self) -> (WalkReport, Vec<Option<u32>>) {
        let mut labels: Vec<Option<u32>> = vec![None; self.floor.len()];
        let mut stack = Vec::new();
        let (mut free, mut sizes) = (0, Vec::new());
        for start in 0..self.floor.len() {
            if labels[start].is_some() || !self.is_free_cell(start % self.nx, start / self.nx) {
                continue;
            }
            let label = sizes.len() as u32;
            let mut size = 0;
            labels[start] = Some(label);
            stack.push(start);
            while let Some(i) = stack.pop() {
                size += 1;
                let (ix, iz) = (i % self.nx, i / self.nx);
                let mut visit = |jx: usize, jz: usize| {
                    let j = jz * self.nx + jx;
                    if labels[j].is_none() && self.is_free_cell(jx, jz) {
                        labels[j] = Some(label);
                        stack.push(j);
                    }
                };
                if ix > 0 {
                    visit(ix - 1, iz);
                }
                if ix + 1 < self.nx {
                    visit(ix + 1, iz);
                }
                if iz > 0 {
                    visit(ix, iz - 1);
                }
                if iz + 1 < self.nz {
                    visit(ix, iz + 1);
                }
            }
            free += size;
            sizes.push(size);
        }
        let components = sizes.len();
        sizes.sort_unstable_by(|a, b| b.cmp(a));
        (
            WalkReport {
                free_cells: free,
                components,
                component_sizes: sizes,
            },
            labels,
        )
    }

    /// True when some free cell's centre lies within `dist` (on the floor
    /// plane) of the rectangle `r`.
    pub fn free_near(&self, r: &Rect, dist: f32) -> bool {
        let (x_lo, x_hi) = self.span(r.x0 - dist, r.x1 + dist, self.x0, self.nx);
        let (z_lo, z_hi) = self.span(r.z0 - dist, r.z1 + dist, self.z0, self.nz);
        for iz in z_lo..z_hi {
            for ix in x_lo..x_hi {
                if !self.is_free_cell(ix, iz) {
                    continue;
                }
                let (cx, cz) = self.cell_center(ix, iz);
                let dx = (r.x0 - cx).max(cx - r.x1).max(0.0);
                let dz = (r.z0 - cz).max(cz - r.z1).max(0.0);
                if dx * dx + dz * dz <= dist * dist {
                    return true;
                }
            }
        }
        false
    }
}
