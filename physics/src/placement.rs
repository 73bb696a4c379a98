//! Where a released object goes: the nearest footprint that fits its support.
//!
//! An object of fixed yaw whose footprint corners are `o_k` (relative to its
//! centre `c`, in the horizontal plane) lies on a convex support polygon
//! `{x : n_i·x ≤ d_i}` exactly when `n_i·c ≤ d_i − max_k n_i·o_k` for every
//! edge `i`. Finding the centre nearest the crosshair's hit point `h` is then
//! the small convex program
//!
//! ```text
//! minimise |c − h|²   subject to   n_i·c ≤ d_i − max_k n_i·o_k − margin
//! ```
//!
//! which [`fit_footprint`] hands to the Clarabel interior-point solver
//! instead of trying positions one by one. The answer is rounded to a 0.1 mm
//! grid so that solver round-off can never reach the physics (whose replays
//! are compared bit for bit across targets).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use homeseek_geometry::Surface;
use homeseek_geometry::math::Point3;

/// A convex polygon in the horizontal plane (x, z) at a height.
#[derive(Clone, Debug, PartialEq)]
pub struct SupportPolygon {
    /// Corners (x, z), counter-clockwise seen from above (+y), no repeats.
    pub corners: Vec<[f32; 2]>,
    /// Height of the surface (metres).
    pub height: f32,
}

impl SupportPolygon {
    /// The rectangle of a scene [`Surface`].
    ///
    /// ```
    /// use homeseek_geometry::{Aabb, Surface};
    /// use homeseek_geometry::math::Point3;
    /// use homeseek_physics::SupportPolygon;
    /// let s = Surface { aabb: Aabb::new(Point3::new(0.0, 0.7, 0.0), Point3::new(1.0, 0.7, 0.5)) };
    /// let p = SupportPolygon::from_surface(&s);
    /// assert_eq!(p.corners.len(), 4);
    /// assert!(p.contains([0.5, 0.25]) && !p.contains([1.5, 0.25]));
    /// ```
    pub fn from_surface(surface: &Surface) -> Self {
        let (a, b) = (surface.aabb.min, surface.aabb.max);
        SupportPolygon {
            corners: ccw_hull(vec![[a.x, a.z], [b.x, a.z], [b.x, b.z], [a.x, b.z]]),
            height: surface.height(),
        }
    }

    /// The convex hull (seen from above) of the triangles lying within 1 cm
    /// of `height`, or `None` when fewer than three distinct corners remain.
    ///
    /// Used for supports without declared surfaces (imported furniture): a
    /// table top's triangles give its outline.
    pub fn from_triangles(triangles: &[[Point3; 3]], height: f32) -> Option<Self> {
        let mut pts = Vec::new();
        for t in triangles {
            if t.iter().all(|p| (p.y - height).abs() <= 0.01) {
                pts.extend(t.iter().map(|p| [p.x, p.z]));
            }
        }
        let corners = ccw_hull(pts);
        (corners.len() >= 3).then_some(SupportPolygon { corners, height })
    }

    /// The polygon's edges as half-planes `n·x ≤ d` with unit outward `n`.
    pub fn half_planes(&self) -> Vec<([f64; 2], f64)> {
        let k = self.corners.len();
        (0..k)
            .filter_map(|i| {
                let a = self.corners[i];
                let b = self.corners[(i + 1) % k];
                let (ex, ez) = ((b[0] - a[0]) as f64, (b[1] - a[1]) as f64);
                let len = (ex * ex + ez * ez).sqrt();
                // Counter-clockwise seen from +y in (x, z): the outward normal
                // of edge (ex, ez) is (-ez, ex).
                (len > 1e-9).then(|| {
                    let n = [-ez / len, ex / len];
                    (n, n[0] * a[0] as f64 + n[1] * a[1] as f64)
                })
            })
            .collect()
    }

    /// Whether a point (x, z) lies inside or on the polygon.
    pub fn contains(&self, p: [f32; 2]) -> bool {
        self.half_planes()
            .iter()
            .all(|(n, d)| n[0] * p[0] as f64 + n[1] * p[1] as f64 <= d + 1e-6)
    }
}

/// Convex hull (Andrew's monotone chain), counter-clockwise seen from +y.
///
/// Seen from +y with x to the right, +z points *down* the page, so the usual
/// counter-clockwise order in (x, z) coordinates is clockwise from above; the
/// hull is built in (x, z) and reversed to be counter-clockwise from above.
fn ccw_hull(mut pts: Vec<[f32; 2]>) -> Vec<[f32; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: [f32; 2], a: [f32; 2], b: [f32; 2]| {
        (a[0] - o[0]) as f64 * (b[1] - o[1]) as f64 - (a[1] - o[1]) as f64 * (b[0] - o[0]) as f64
    };
    let mut hull: Vec<[f32; 2]> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f32; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    // (x, z)-counter-clockwise is clockwise seen from +y: reverse it.
    hull.reverse();
    hull
}

/// The centre (x, z) nearest `target` at which a footprint with corners
/// `footprint` (offsets from the centre) lies inside `support`, at least
/// `margin` metres from its edges; `None` when it does not fit.
///
/// ```
/// use homeseek_geometry::{Aabb, Surface};
/// use homeseek_geometry::math::Point3;
/// use homeseek_physics::{SupportPolygon, fit_footprint};
/// let table = SupportPolygon::from_surface(&Surface {
///     aabb: Aabb::new(Point3::new(0.0, 0.75, 0.0), Point3::new(1.2, 0.75, 0.8)),
/// });
/// let mug = [[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]];
/// // Aimed at the table's edge: pulled in until the whole mug stands on it.
/// let c = fit_footprint(&table, &mug, [1.2, 0.4], 0.01).unwrap();
/// assert!((c[0] - 1.14).abs() < 1e-3 && (c[1] - 0.4).abs() < 1e-3);
/// // Too big for the table.
/// let rug = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
/// assert!(fit_footprint(&table, &rug, [0.6, 0.4], 0.0).is_none());
/// ```
pub fn fit_footprint(
    support: &SupportPolygon,
    footprint: &[[f32; 2]],
    target: [f32; 2],
    margin: f32,
) -> Option<[f32; 2]> {
    let planes = support.half_planes();
    if planes.len() < 3
        || footprint.is_empty()
        || !target.iter().all(|v| v.is_finite())
        || !footprint.iter().flatten().all(|v| v.is_finite())
    {
        return None;
    }
    let rows: Vec<[f64; 2]> = planes.iter().map(|(n, _)| *n).collect();
    let b: Vec<f64> = planes
        .iter()
        .map(|(n, d)| {
            let reach = footprint
                .iter()
                .map(|o| n[0] * o[0] as f64 + n[1] * o[1] as f64)
                .fold(f64::NEG_INFINITY, f64::max);
            d - reach - margin as f64
        })
        .collect();
    let (hx, hz) = (target[0] as f64, target[1] as f64);
    // ½ xᵀPx + qᵀx with P = 2I, q = −2h is |x − h|² up to a constant.
    let p = CscMatrix::from(&[[2.0, 0.0], [0.0, 2.0]]);
    let q = [-2.0 * hx, -2.0 * hz];
    let a = CscMatrix::from(&rows);
    let cones = [NonnegativeConeT(rows.len())];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .ok()?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        _ => return None,
    }
    let (x, z) = (solver.solution.x[0], solver.solution.x[1]);
    // Snap to the 0.1 mm grid, then step inside if rounding crossed an edge.
    let snap = |v: f64| (v * 1e4).round() / 1e4;
    let mut c = [snap(x), snap(z)];
    for _ in 0..4 {
        let worst = rows
            .iter()
            .zip(&b)
            .map(|(n, bi)| (n, n[0] * c[0] + n[1] * c[1] - bi))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((n, excess)) if excess > 1e-7 => {
                c = [
                    snap(c[0] - n[0] * (excess + 1e-4)),
                    snap(c[1] - n[1] * (excess + 1e-4)),
                ];
            }
            _ => break,
        }
    }
    // The grid may not hold a point of a sliver-thin region: allow the
    // grid's own 0.2 mm, which the edge margin absorbs.
    let ok = rows
        .iter()
        .zip(&b)
        .all(|(n, bi)| n[0] * c[0] + n[1] * c[1] <= bi + 2e-4);
    ok.then_some([c[0] as f32, c[1] as f32])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_is_counter_clockwise_from_above_and_drops_inner_points() {
        let h = ccw_hull(vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
        ]);
        assert_eq!(h.len(), 4);
        let poly = SupportPolygon {
            corners: h,
            height: 0.0,
        };
        // Outward normals point away from the centre.
        for (n, d) in poly.half_planes() {
            assert!(n[0] * 0.5 + n[1] * 0.5 < d);
        }
        assert!(poly.contains([0.2, 0.9]));
        assert!(!poly.contains([-0.1, 0.5]));
    }
}
