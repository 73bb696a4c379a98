//! Frontiers of a fog of war: where the scripted explorers of both tasks go
//! next.

use homeseek_geometry::math::Point3;

use crate::behavior::SightCoverage;
use crate::env::SceneContext;
use crate::error::TaskError;

/// The best-scored frontier cell: a seen navigable cell with an unseen
/// navigable neighbour (every other cell of the map's grid, layer by layer
/// in row-major order), at least 0.75 m from `from` by geodesic. `score` takes the cell's
/// centre (at `from`'s height) and its geodesic distance; the highest score
/// wins, the first of equal ones. `None` when no frontier is reachable.
pub(crate) fn best_frontier(
    ctx: &SceneContext,
    sight: &SightCoverage<'_>,
    from: &Point3,
    score: impl Fn(&Point3, f32) -> f32,
) -> Result<Option<Point3>, TaskError> {
    let map = &ctx.map;
    let seen = sight.seen();
    let [cols, rows] = map.size;
    let field = ctx.nav.geodesic_field(&[*from])?;
    let mut best: Option<(f32, Point3)> = None;
    for layer in 0..map.floors.len() {
        for r in (1..rows.saturating_sub(1)).step_by(2) {
            for c in (1..cols.saturating_sub(1)).step_by(2) {
                let k = (layer * rows + r) * cols + c;
                if !map.navigable[k] || !seen[k] {
                    continue;
                }
                let open = [(-1, 0), (1, 0), (0, -1), (0, 1)]
                    .iter()
                    .filter_map(|&(dc, dr)| map.neighbour(k, dc, dr))
                    .any(|n| map.passable(k, n) && !seen[n]);
                if !open {
                    continue;
                }
                let (x, z) = map.centre_xz(k);
                let p = Point3::new(x, map.height(k, from.y), z);
                let d = field.distance(&p)?;
                if !d.is_finite() || d < 0.75 {
                    continue;
                }
                let s = score(&p, d);
                if best.is_none_or(|b| s > b.0) {
                    best = Some((s, p));
                }
            }
        }
    }
    Ok(best.map(|b| b.1))
}
