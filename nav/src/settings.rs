//! Navmesh build settings, with Habitat's defaults.

use crate::error::NavError;
use alloc::format;

/// How to build a navmesh: Habitat's `NavMeshSettings`, field for field, with
/// its defaults (`habitat-sim PathFinder.h setDefaults`).
///
/// ```
/// use homeseek_nav::NavMeshSettings;
/// let s = NavMeshSettings::objectnav();
/// assert_eq!((s.agent_radius, s.agent_height), (0.18, 0.88));
/// assert_eq!(s.walkable_radius_cells(), 4); // ceil(0.18 / 0.05): a 0.20 m erosion, as in Habitat
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavMeshSettings {
    /// Voxel size on the floor plane (m).
    pub cell_size: f32,
    /// Voxel height (m).
    pub cell_height: f32,
    /// Agent height: the clearance it needs (m).
    pub agent_height: f32,
    /// Agent radius: walls are eroded by this much, rounded up to cells (m).
    pub agent_radius: f32,
    /// Highest step the agent climbs (m).
    pub agent_max_climb: f32,
    /// Steepest walkable slope (degrees).
    pub agent_max_slope: f32,
    /// Regions smaller than this side length squared (cells) are dropped.
    pub region_min_size: f32,
    /// Regions smaller than this side squared (cells) are merged into neighbours.
    pub region_merge_size: f32,
    /// Longest polygon edge along a wall (m).
    pub edge_max_len: f32,
    /// Largest contour simplification error (cells).
    pub edge_max_error: f32,
    /// Most vertices per polygon (3 to 6).
    pub verts_per_poly: u16,
    /// Detail-mesh sampling distance, in cells (0 below 0.9).
    pub detail_sample_dist: f32,
    /// Largest detail-mesh height error, in cell heights.
    pub detail_sample_max_error: f32,
}

impl Default for NavMeshSettings {
    fn default() -> Self {
        NavMeshSettings {
            cell_size: 0.05,
            cell_height: 0.2,
            agent_height: 1.5,
            agent_radius: 0.1,
            agent_max_climb: 0.2,
            agent_max_slope: 45.0,
            region_min_size: 20.0,
            region_merge_size: 20.0,
            edge_max_len: 12.0,
            edge_max_error: 1.3,
            verts_per_poly: 6,
            detail_sample_dist: 6.0,
            detail_sample_max_error: 1.0,
        }
    }
}

impl NavMeshSettings {
    /// The ObjectNav agent (radius 0.18 m, height 0.88 m), for which Habitat
    /// rebuilds every scene's navmesh.
    pub fn objectnav() -> Self {
        NavMeshSettings {
            agent_radius: 0.18,
            agent_height: 0.88,
            ..Self::default()
        }
    }

    /// Agent height in cells: `ceil(agent_height / cell_height)`.
    pub fn walkable_height_cells(&self) -> u16 {
        libm::ceilf(self.agent_height / self.cell_height) as u16
    }

    /// Max climb in cells: `floor(agent_max_climb / cell_height)`.
    pub fn walkable_climb_cells(&self) -> u16 {
        libm::floorf(self.agent_max_climb / self.cell_height) as u16
    }

    /// Erosion in cells: `ceil(agent_radius / cell_size)`.
    pub fn walkable_radius_cells(&self) -> u16 {
        libm::ceilf(self.agent_radius / self.cell_size) as u16
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), NavError> {
        let check = |ok: bool, what: &str, v: f32| {
            if ok {
                Ok(())
            } else {
                Err(NavError::InvalidSettings(format!(
                    "{what} = {v} is out of range"
                )))
            }
        };
        let pos = |v: f32| v.is_finite() && v > 0.0;
        check(
            pos(self.cell_size) && self.cell_size >= 0.01,
            "cell_size",
            self.cell_size,
        )?;
        check(
            pos(self.cell_height) && self.cell_height >= 0.01,
            "cell_height",
            self.cell_height,
        )?;
        check(pos(self.agent_height), "agent_height", self.agent_height)?;
        check(
            self.agent_radius.is_finite() && self.agent_radius >= 0.0,
            "agent_radius",
            self.agent_radius,
        )?;
        check(
            self.agent_max_climb.is_finite() && self.agent_max_climb >= 0.0,
            "agent_max_climb",
            self.agent_max_climb,
        )?;
        check(
            self.agent_max_slope.is_finite() && (0.0..90.0).contains(&self.agent_max_slope),
            "agent_max_slope",
            self.agent_max_slope,
        )?;
        check(
            self.region_min_size.is_finite() && self.region_min_size >= 0.0,
            "region_min_size",
            self.region_min_size,
        )?;
        check(
            self.region_merge_size.is_finite() && self.region_merge_size >= 0.0,
            "region_merge_size",
            self.region_merge_size,
        )?;
        check(
            self.edge_max_len.is_finite() && self.edge_max_len >= 0.0,
            "edge_max_len",
            self.edge_max_len,
        )?;
        check(
            self.edge_max_error.is_finite() && self.edge_max_error >= 0.0,
            "edge_max_error",
            self.edge_max_error,
        )?;
        check(
            (3..=6).contains(&self.verts_per_poly),
            "verts_per_poly",
            self.verts_per_poly as f32,
        )?;
        check(
            self.detail_sample_dist.is_finite() && self.detail_sample_dist >= 0.0,
            "detail_sample_dist",
            self.detail_sample_dist,
        )?;
        check(
            self.detail_sample_max_error.is_finite() && self.detail_sample_max_error >= 0.0,
            "detail_sample_max_error",
            self.detail_sample_max_error,
        )?;
        if self.walkable_height_cells() < 3 {
            return Err(NavError::InvalidSettings(format!(
                "agent_height {} is under 3 cell heights ({})",
                self.agent_height, self.cell_height
            )));
        }
        Ok(())
    }
}
