//! Frontiers of a fog of war: where the scripted explorers of both tasks go
//! next.

use homeseek_geometry::math::Point3;
use homeseek_nav::GeodesicField;

use crate::behavior::{SightCoverage, TopDownMap};
use crate::env::SceneContext;
use crate::error::TaskError;

/// The best-scored frontier cell: a seen navigable cell with an unseen
/// navigable neighbour (every other cell of the map's grid, layer by layer
/// in row-major order), at least 0.75 m from `from` by geodesic (`field`,
/// the geodesic field from `from`). `score` takes the cell's
/// centre (at `from`'s height) and its geodesic distance; the highest score
/// wins, the first of equal ones, and a score of minus infinity leaves the
/// cell out. `None` when no frontier is reachable.
pub(crate) fn best_frontier(
    ctx: &SceneContext,
    sight: &SightCoverage<'_>,
    from: &Point3,
    field: &GeodesicField<'_>,
    score: impl Fn(&Point3, f32) -> f32,
) -> Result<Option<Point3>, TaskError> {
    let map = &ctx.map;
    let seen = sight.seen();
    let [cols, rows] = map.size;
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
                if s > f32::NEG_INFINITY && best.is_none_or(|b| s > b.0) {
                    best = Some((s, p));
                }
            }
        }
    }
    Ok(best.map(|b| b.1))
}

/// A flight of stairs as the map holds it: the navigable cells whose surface
/// lies off their layer's floor, joined where a walk passes, with the floor
/// just past each end. People who see a staircase know it leads to another
/// storey, so a seen flight's far end is somewhere to explore until that
/// storey has been stood on: the fog of war alone sees a landing only
/// through the stairwell's narrow opening.
#[derive(Clone, Debug)]
struct Stairway {
    /// The cells from which the flight is in view (map indices): its own
    /// and the floor beside it (across a railing, a wall's end) within
    /// [`IN_VIEW`] and 2 m of height of one of its cells.
    view: Vec<usize>,
    /// The storeys (map layers) at its foot and at its head.
    storeys: [usize; 2],
    /// A point on the floor past its foot and one past its head.
    ends: [Point3; 2],
}

/// How far off its layer's floor a surface must be to be a step (metres).
const OFF_FLOOR: f32 = 0.25;
/// How near a flight (metres, across) floor must be seen for the flight to
/// be seen: people see a staircase over its railing.
const IN_VIEW: f32 = 0.6;
/// How near its floor a point must be to stand on a storey rather than on
/// a flight's last step (metres; a step rises up to 0.19 m).
const ON_FLOOR: f32 = 0.1;
/// How far past the middle of a flight's last steps its floor point may
/// lie (metres; the clear approach and landing are at least 0.75 m deep).
const PAST_END: [f32; 6] = [0.4, 0.6, 0.8, 1.0, 1.2, 1.4];

impl Stairway {
    /// The flights of `ctx`'s map (none on a map of one layer). A flight
    /// whose ends do not lie on navigable floor of two storeys is left out.
    fn all(ctx: &SceneContext) -> Result<Vec<Stairway>, TaskError> {
        let map = &ctx.map;
        if map.floors.len() < 2 {
            return Ok(Vec::new());
        }
        let step = |k: usize| {
            let (layer, _, _) = map.layer_column_row(k);
            map.navigable[k] && (map.heights[k] - map.floors[layer]).abs() > OFF_FLOOR
        };
        let mut done = vec![false; map.navigable.len()];
        let mut flights = Vec::new();
        for k0 in 0..map.navigable.len() {
            if done[k0] || !step(k0) {
                continue;
            }
            done[k0] = true;
            let mut cells = vec![k0];
            let mut i = 0;
            while let Some(&k) = cells.get(i) {
                i += 1;
                for (dc, dr) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
                    if let Some(n) = map.neighbour(k, dc, dr)
                        && !done[n]
                        && step(n)
                        && map.passable(k, n)
                    {
                        done[n] = true;
                        cells.push(n);
                    }
                }
            }
            if cells.len() >= 4
                && let Some(flight) = Stairway::from_cells(ctx, cells)?
            {
                flights.push(flight);
            }
        }
        Ok(flights)
    }

    /// The flight of `cells`: its climb runs from the centre of its lowest
    /// cells to that of its highest, and each end's floor point lies on
    /// that line past the end.
    fn from_cells(ctx: &SceneContext, cells: Vec<usize>) -> Result<Option<Stairway>, TaskError> {
        let map = &ctx.map;
        let h = |k: usize| map.heights[k];
        let lo = cells.iter().map(|&k| h(k)).fold(f32::INFINITY, f32::min);
        let hi = cells
            .iter()
            .map(|&k| h(k))
            .fold(f32::NEG_INFINITY, f32::max);
        let centre = |keep: &dyn Fn(f32) -> bool| {
            let (mut x, mut z, mut n) = (0.0, 0.0, 0.0);
            for &k in cells.iter().filter(|&&k| keep(h(k))) {
                let (cx, cz) = map.centre_xz(k);
                (x, z, n) = (x + cx, z + cz, n + 1.0);
            }
            (x / n, z / n)
        };
        let foot = centre(&|y| y <= lo + 0.15);
        let head = centre(&|y| y >= hi - 0.15);
        let (dx, dz) = (head.0 - foot.0, head.1 - foot.1);
        let len = dx.hypot(dz);
        let below = map.layer_at_height(lo);
        if len < 0.5 || below + 1 >= map.floors.len() {
            return Ok(None);
        }
        let (ux, uz) = (dx / len, dz / len);
        let mut ends = [Point3::new(0.0, 0.0, 0.0); 2];
        for (end, (from, out, floor)) in ends.iter_mut().zip([
            (foot, -1.0, map.floors[below]),
            (head, 1.0, map.floors[below + 1]),
        ]) {
            // The first point on the line out from the end whose surface is
            // the floor's (a navmesh smooths the last steps into a ramp).
            let mut found = None;
            for past in PAST_END {
                let (x, z) = (from.0 + out * ux * past, from.1 + out * uz * past);
                if let Some(q) = ctx.nav.project(&Point3::new(x, floor, z))?
                    && (q.point.y - floor).abs() <= 0.05
                    && (q.point.x - x).hypot(q.point.z - z) <= 0.1
                {
                    found = Some(q.point);
                    break;
                }
            }
            match found {
                Some(p) => *end = p,
                None => return Ok(None),
            }
        }
        let reach = libm::ceilf(IN_VIEW / map.cell) as i64;
        let mut view = vec![false; map.navigable.len()];
        for &k in &cells {
            view[k] = true;
            let (_, c, r) = map.layer_column_row(k);
            for layer in 0..map.floors.len() {
                for dr in -reach..=reach {
                    for dc in -reach..=reach {
                        let (nc, nr) = (c as i64 + dc, r as i64 + dr);
                        if nc < 0 || nr < 0 || nc >= map.size[0] as i64 || nr >= map.size[1] as i64
                        {
                            continue;
                        }
                        let n = map.index(layer, nc as usize, nr as usize);
                        if map.navigable[n]
                            && (((dc * dc + dr * dr) as f32).sqrt() * map.cell) <= IN_VIEW
                            && (h(n) - h(k)).abs() <= 2.0
                        {
                            view[n] = true;
                        }
                    }
                }
            }
        }
        Ok(Some(Stairway {
            view: (0..view.len()).filter(|&k| view[k]).collect(),
            storeys: [below, below + 1],
            ends,
        }))
    }

    /// Where to go to look at a storey not yet stood on: the floor past the
    /// far end of a flight that `sight` has seen part of and that leaves
    /// storey `here`, toward a storey `visited` does not hold.
    fn far_end(
        &self,
        sight: &SightCoverage<'_>,
        here: usize,
        visited: &[bool],
    ) -> Option<(Point3, usize)> {
        let seen = sight.seen();
        let far = match self.storeys.iter().position(|&s| s == here)? {
            0 => 1,
            _ => 0,
        };
        (!visited.get(self.storeys[far]).copied().unwrap_or(true)
            && self.view.iter().any(|&k| seen[k]))
        .then_some((self.ends[far], self.storeys[far]))
    }
}

/// The storeys of a home as an explorer learns them: its flights of stairs
/// and the storeys it has stood on.
#[derive(Clone, Debug)]
pub(crate) struct Storeys {
    flights: Vec<Stairway>,
    stood_on: Vec<bool>,
    /// The storey stood on last (on a flight, the one it was entered from).
    last: usize,
}

impl Storeys {
    /// The flights of `ctx`'s map; no storey stood on yet.
    pub(crate) fn new(ctx: &SceneContext) -> Result<Self, TaskError> {
        Ok(Storeys {
            flights: Stairway::all(ctx)?,
            stood_on: vec![false; ctx.map.floors.len()],
            last: 0,
        })
    }

    /// Notes the storey under `p` as stood on when `p` is on its floor (not
    /// on a flight).
    pub(crate) fn stand(&mut self, map: &TopDownMap, p: &Point3) {
        let layer = map.layer_at_height(p.y);
        if (p.y - map.floors[layer]).abs() <= ON_FLOOR {
            self.stood_on[layer] = true;
            self.last = layer;
        }
    }

    /// The floor past the far end of a flight `sight` has seen part of
    /// that leads from the storey last stood on to one not stood on yet
    /// (the nearest such to `p` by straight line), if any.
    pub(crate) fn unexplored_end(
        &self,
        sight: &SightCoverage<'_>,
        p: &Point3,
    ) -> Option<(Point3, usize)> {
        self.flights
            .iter()
            .filter_map(|f| f.far_end(sight, self.last, &self.stood_on))
            .min_by(|a, b| {
                let d = |q: &Point3| (q.x - p.x).hypot(q.z - p.z);
                d(&a.0).total_cmp(&d(&b.0))
            })
    }

    /// Notes `storey` as stood on: the explorer reached the floor past a
    /// flight's end.
    pub(crate) fn arrive(&mut self, storey: usize) {
        self.stood_on[storey] = true;
        self.last = storey;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::TaskConfig;
    use crate::measures::{Measure, StepInfo};
    use homeseek_geometry::procgen::{HomeParams, generate_home};

    /// A home of two storeys has one flight, whose ends lie on the two
    /// floors; its far end is somewhere to go only once part of the flight
    /// has been seen, and no longer once the storey beyond is stood on.
    #[test]
    fn a_seen_flight_leads_to_the_storey_not_yet_stood_on() {
        let params = HomeParams {
            rooms: 4,
            storeys: 2,
            ..HomeParams::default()
        };
        let ctx = SceneContext::new(generate_home(&params, 8).unwrap(), &TaskConfig::pickplace())
            .unwrap();
        let floors = ctx.map.floors.clone();
        let mut storeys = Storeys::new(&ctx).unwrap();
        assert_eq!(storeys.flights.len(), 1);
        let [foot, head] = storeys.flights[0].ends;
        assert!((foot.y - floors[0]).abs() <= 0.05, "{foot:?}");
        assert!((head.y - floors[1]).abs() <= 0.05, "{head:?}");
        // Both ends are walkable from each other: the flight joins them.
        let d = ctx
            .nav
            .geodesic_field(&[head])
            .unwrap()
            .distance(&foot)
            .unwrap();
        assert!(d.is_finite() && d > (head.y - foot.y), "{d}");

        let mut sight = SightCoverage::new(&ctx.map);
        storeys.stand(&ctx.map, &foot);
        assert_eq!(
            storeys.unexplored_end(&sight, &foot),
            None,
            "nothing seen yet"
        );
        // Standing at the foot looking up the flight.
        let yaw = libm::atan2f(-(head.x - foot.x), -(head.z - foot.z));
        sight.reset(&StepInfo::at_rest(foot, yaw));
        assert_eq!(storeys.unexplored_end(&sight, &foot), Some((head, 1)));
        // Looking away from it, from afar, the flight is not seen.
        let mut away = SightCoverage::new(&ctx.map);
        away.range = 0.5;
        away.reset(&StepInfo::at_rest(foot, yaw + core::f32::consts::PI));
        assert_eq!(storeys.unexplored_end(&away, &foot), None);
        // Upstairs once: the flight leads nowhere new.
        storeys.arrive(1);
        assert_eq!(storeys.unexplored_end(&sight, &head), None);
        // From upstairs (the storey stood on last) it leads down only if
        // the ground floor was never stood on.
        let mut fresh = Storeys::new(&ctx).unwrap();
        fresh.stand(&ctx.map, &head);
        assert_eq!(fresh.unexplored_end(&sight, &head), Some((foot, 0)));
    }

    /// A map of one storey has no flights.
    #[test]
    fn a_home_of_one_storey_has_no_flights() {
        let ctx = SceneContext::new(
            generate_home(&HomeParams::default(), 3).unwrap(),
            &TaskConfig::pickplace(),
        )
        .unwrap();
        assert!(Storeys::new(&ctx).unwrap().flights.is_empty());
    }
}
