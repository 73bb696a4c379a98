//! Sight coverage as Habitat-Web's behaviour table reads it off Habitat's
//! drawn top-down map, for comparing with the paper's people
//! (`reference/habitat_web.md` §4).
//!
//! [`SightCoverage`](crate::SightCoverage) is the exact share of the
//! navigable floor seen. Habitat-Web's `ExplorationMetrics` divides the
//! fog-of-war mask by the map's cells whose value is 1 (navigable) or 10 and
//! above (the agent's trail), on Habitat's `TopDownMap` with every `DRAW_*`
//! option on (the defaults of its config, `MAP_RESOLUTION` 256). That map
//! paints over the floor before and while the agent walks:
//!
//! - the border (2): navigable pixels beside one that is not;
//! - each goal's view points (8) and its centre (6) as squares of 9 pixels
//!   a side, goals on the start's floor only;
//! - each goal's box outline (9) and the shortest path from the start to the
//!   first goal (7), lines 4 pixels thick;
//! - the start (4), a square as the goals';
//! - each step, the trail from the last position (10 and above), 4 pixels
//!   thick, before that step's fog.
//!
//! The fog counts painted pixels once seen, while the denominator leaves
//! out those painted 2 to 9; and the fog's rays stop only at pixels of value
//! 0, so painting over a wall or an object lets the view through it. Both
//! make the people's figure read higher than the exact share, and
//! [`HabitatSightCoverage`] reproduces them: it keeps the map as Habitat
//! draws it on the cells of a [`TopDownMap`], with Habitat's pixel sizes in
//! metres (its pixel is the shorter side of the navmesh's bounds over 256),
//! and reveals the fog over a 90° cone of 5 m as Habitat's
//! `reveal_fog_of_war` does (one supercover line from the agent's cell per
//! `1 / L` radians, `L` the range in cells), where `SightCoverage` casts
//! its rays from the agent's point and follows stairways between storeys.

use homeseek_geometry::Aabb;
use homeseek_geometry::math::{Point3, floor};

use crate::behavior::TopDownMap;
use crate::measures::{Measure, StepInfo};

/// Habitat's `TOP_DOWN_MAP.MAP_RESOLUTION` in Habitat-Web's config: pixels
/// along the shorter side of the navmesh's bounds.
pub const HABITAT_MAP_RESOLUTION: f32 = 256.0;

/// Habitat's map values (`habitat/utils/visualizations/maps.py`).
const INVALID: u8 = 0;
const VALID: u8 = 1;
const BORDER: u8 = 2;
const SOURCE: u8 = 4;
const TARGET: u8 = 6;
const SHORTEST_PATH: u8 = 7;
const VIEW_POINT: u8 = 8;
const TARGET_BOX: u8 = 9;
/// The trail's colours start here (10 + the step's share of 245).
const TRAIL: u8 = 10;

/// What Habitat draws onto the map when an episode starts: its goals and
/// the shortest path to the first one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HabitatDrawing {
    /// Every goal's view points (drawn for goals on the start's floor).
    pub view_points: Vec<Point3>,
    /// Each goal's position (its box centre).
    pub goal_positions: Vec<Point3>,
    /// Each goal object's box (drawn on every floor, as Habitat does).
    pub goal_boxes: Vec<Aabb>,
    /// The shortest path's corners from the start to the first goal.
    pub shortest_path: Vec<Point3>,
}

/// Sight coverage and exhaustive search as Habitat-Web counts them (see the
/// module): the fog of war over the cells of the start's storey not painted
/// 2 to 9, capped at 1; and occupancy coverage over the same cells
/// ([`occupancy`](Self::occupancy)).
///
/// ```
/// use homeseek_geometry::math::{Point3, floor};
/// use homeseek_tasks::{HabitatDrawing, HabitatSightCoverage, Measure, SightCoverage, StepInfo, TopDownMap};
///
/// // A 2 m × 2 m room of 5 cm cells, seen whole by a look at each corner.
/// let mut map = TopDownMap {
///     cell: 0.05, origin: [0.0, 0.0], size: [44, 44], navigable: vec![false; 44 * 44],
///     navigable_cells: 0, floors: vec![0.0], heights: Vec::new(),
/// };
/// for r in 2..42 { for c in 2..42 { map.navigable[r * 44 + c] = true; } }
/// map.navigable_cells = 40 * 40;
/// let mut exact = SightCoverage::new(&map);
/// let mut habitat = HabitatSightCoverage::new(&map, HabitatDrawing::default());
/// let start = StepInfo::at_rest(Point3::new(1.1, 0.0, 1.1), 0.0);
/// exact.reset(&start);
/// habitat.reset(&start);
/// // Habitat leaves the border ring (156 cells) out of the floor and counts
/// // it seen: the same view reads higher.
/// assert!(habitat.value() > exact.value());
/// ```
#[derive(Clone, Debug)]
pub struct HabitatSightCoverage<'a> {
    map: &'a TopDownMap,
    drawing: HabitatDrawing,
    /// Field of view (radians, 90°).
    pub fov: f32,
    /// Range (metres, 5).
    pub range: f32,
    /// The storey's layer.
    layer: usize,
    /// Habitat's pixel (metres).
    pixel: f32,
    /// The map as Habitat has drawn it, over one layer.
    drawn: Vec<u8>,
    fog: Vec<bool>,
    fogged: usize,
    /// Cells of value 1 or 10 and above.
    floor: usize,
    /// Cells of value 10 and above: the trail.
    trail: usize,
    last: Option<(f32, f32)>,
}

impl<'a> HabitatSightCoverage<'a> {
    /// Over `map`, drawing `drawing` at each reset.
    pub fn new(map: &'a TopDownMap, drawing: HabitatDrawing) -> Self {
        let [cols, rows] = map.size;
        // The navmesh's bounds lie a cell inside the map on every side.
        let span = |n: usize| (n.saturating_sub(2) as f32 * map.cell).max(map.cell);
        HabitatSightCoverage {
            map,
            drawing,
            fov: core::f32::consts::FRAC_PI_2,
            range: 5.0,
            layer: 0,
            pixel: span(cols).min(span(rows)) / HABITAT_MAP_RESOLUTION,
            drawn: Vec::new(),
            fog: Vec::new(),
            fogged: 0,
            floor: 0,
            trail: 0,
            last: None,
        }
    }

    /// Whether the episode so far is an exhaustive search as Habitat-Web
    /// counts it (this coverage above 0.75).
    pub fn exhaustive(&self) -> bool {
        crate::behavior::exhaustive_search(self.value())
    }

    /// Occupancy coverage as Habitat-Web's behaviour table counts it
    /// (`exploration_metrics.coverage`): the cells the trail has crossed
    /// over the same floor cells.
    pub fn occupancy(&self) -> f32 {
        if self.floor == 0 {
            return 0.0;
        }
        self.trail as f32 / self.floor as f32
    }

    /// The denominator: cells of the storey Habitat counts as floor (value
    /// 1, or 10 and above where the trail crossed).
    pub fn floor_cells(&self) -> usize {
        self.floor
    }

    /// The numerator: cells the fog of war has revealed, painted or not.
    pub fn seen_cells(&self) -> usize {
        self.fogged
    }

    /// The fog-of-war mask over the storey's cells, row by row (the map's
    /// layout within a layer): true where revealed.
    pub fn fog(&self) -> &[bool] {
        &self.fog
    }

    fn paint(&mut self, i: usize, v: u8) {
        let counted = |d: u8| d == VALID || d >= TRAIL;
        let old = self.drawn[i];
        self.floor = self.floor + usize::from(counted(v)) - usize::from(counted(old));
        self.trail = self.trail + usize::from(v >= TRAIL) - usize::from(old >= TRAIL);
        self.drawn[i] = v;
    }

    /// A square of 9 of Habitat's pixels a side centred on `p`
    /// (`_draw_point`, padding 4 pixels at resolution 256).
    fn square(&mut self, p: &Point3, v: u8) {
        let half = 4.5 * self.pixel;
        self.cells_within(p.x - half, p.z - half, p.x + half, p.z + half, |s, i| {
            s.paint(i, v)
        });
    }

    /// A line 4 of Habitat's pixels thick from `a` to `b` (`cv2.line`).
    fn line(&mut self, a: (f32, f32), b: (f32, f32), v: u8) {
        let half = 2.0 * self.pixel;
        let (x0, x1) = (a.0.min(b.0) - half, a.0.max(b.0) + half);
        let (z0, z1) = (a.1.min(b.1) - half, a.1.max(b.1) + half);
        let (dx, dz) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dz * dz;
        let cell = self.map.cell;
        let origin = self.map.origin;
        let cols = self.map.size[0];
        self.cells_within(x0, z0, x1, z1, |s, i| {
            let (c, r) = (i % cols, i / cols);
            let px = origin[0] + (c as f32 + 0.5) * cell;
            let pz = origin[1] + (r as f32 + 0.5) * cell;
            let t = if len2 > 0.0 {
                (((px - a.0) * dx + (pz - a.1) * dz) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qx, qz) = (a.0 + t * dx - px, a.1 + t * dz - pz);
            // Within half the thickness, and never thinner than a cell.
            if qx * qx + qz * qz <= half * half + 0.5 * cell * cell {
                s.paint(i, v);
            }
        });
    }

    /// Calls `f` with every cell of the storey whose centre lies in the box.
    fn cells_within(
        &mut self,
        x0: f32,
        z0: f32,
        x1: f32,
        z1: f32,
        mut f: impl FnMut(&mut Self, usize),
    ) {
        let m = self.map;
        let cols = m.size[0] as f32;
        let rows = m.size[1] as f32;
        let first = |v: f32, o: f32, n: f32| (-floor(0.5 - (v - o) / m.cell)).clamp(0.0, n);
        let last = |v: f32, o: f32, n: f32| floor((v - o) / m.cell - 0.5).clamp(-1.0, n - 1.0);
        let (c0, c1) = (first(x0, m.origin[0], cols), last(x1, m.origin[0], cols));
        let (r0, r1) = (first(z0, m.origin[1], rows), last(z1, m.origin[1], rows));
        if !(c0 <= c1 && r0 <= r1) {
            return;
        }
        for r in r0 as usize..=r1 as usize {
            for c in c0 as usize..=c1 as usize {
                f(self, r * m.size[0] + c);
            }
        }
    }

    /// Reveals the 90° cone of 5 m from `p` facing `yaw` as Habitat's
    /// `reveal_fog_of_war` does: with `L` the range in cells, a ray every
    /// `1 / L` radians from the cone's right edge up to (not including) its
    /// left one, each a supercover line of length `L` from the agent's cell
    /// that stops at the map's edge or at the first cell of value 0.
    fn reveal(&mut self, p: &Point3, yaw: f32) {
        let Some((c, r)) = self.map.cell_of(p.x, p.z) else {
            return;
        };
        let len = f64::from(self.range) / f64::from(self.map.cell);
        // The angles as Habitat takes them: `np.arange(-fov / 2, fov / 2,
        // 1 / L, dtype=np.float32)` about the heading on its map, which is
        // indexed (row, column), z then x, so that facing -z is `pi`.
        // Habitat's field of view is whole degrees (`np.deg2rad(90)`), and
        // NumPy fills a float32 range from its first two values.
        let degrees = libm::round(f64::from(self.fov).to_degrees() * 1e4) / 1e4;
        let fov = degrees * (core::f64::consts::PI / 180.0);
        let first = (-fov * 0.5) as f32;
        let step = (-fov * 0.5 + 1.0 / len) as f32 - first;
        let rays = libm::ceil(fov * len).max(1.0) as usize;
        let heading = f64::from(yaw) + core::f64::consts::PI;
        for i in 0..rays {
            let a = heading + f64::from(first + i as f32 * step);
            // The end point, as Habitat rounds it, less the start.
            let (r0, c0) = (r as f64, c as f64);
            let (dr, dc) = (
                (r0 + len * libm::cos(a)) - r0,
                (c0 + len * libm::sin(a)) - c0,
            );
            self.fog_line(r as i64, c as i64, dr, dc);
        }
    }

    /// Fogs the cells of Habitat's `bresenham_supercover_line` from cell
    /// (`x`, `y`) (row, column) by (`dx`, `dy`) cells, in its order, until
    /// one is off the map or of value 0. As Habitat's, it starts the error
    /// term at `dx` on both branches (the line it follows is Dedu's with
    /// that one change), and runs `dx` or `dy` truncated steps.
    fn fog_line(&mut self, mut x: i64, mut y: i64, dx: f64, dy: f64) {
        let (xstep, dx) = if dx < 0.0 { (-1, -dx) } else { (1, dx) };
        let (ystep, dy) = if dy < 0.0 { (-1, -dy) } else { (1, dy) };
        if !self.fog_cell((x, y)) {
            return;
        }
        let (ddx, ddy) = (2.0 * dx, 2.0 * dy);
        let (mut error, mut errorprev) = (dx, dx);
        // The major axis is x when `ddx > ddy`; the two branches of
        // Habitat's loop differ only in which axis is which.
        let x_major = ddx > ddy;
        let (steps, d_minor, d_major) = if x_major {
            (dx, ddy, ddx)
        } else {
            (dy, ddx, ddy)
        };
        for _ in 0..steps as u64 {
            if x_major {
                x += xstep;
            } else {
                y += ystep;
            }
            error += d_minor;
            if error > d_major {
                if x_major {
                    y += ystep;
                } else {
                    x += xstep;
                }
                error -= d_major;
                // The cells beside the corner the line passed: back a row,
                // back a column. Below the corner it crossed the one back
                // along the minor axis, above it the other, through it both
                // (Habitat adds the row's first).
                let (row_back, column_back) = ((x - xstep, y), (x, y - ystep));
                let (minor_back, major_back) = if x_major {
                    (column_back, row_back)
                } else {
                    (row_back, column_back)
                };
                let sum = error + errorprev;
                let fogged = if sum < d_major {
                    self.fog_cell(minor_back)
                } else if sum > d_major {
                    self.fog_cell(major_back)
                } else {
                    self.fog_cell(row_back) && self.fog_cell(column_back)
                };
                if !fogged {
                    return;
                }
            }
            if !self.fog_cell((x, y)) {
                return;
            }
            errorprev = error;
        }
    }

    /// Fogs cell (row `x`, column `y`) of the storey; false where the line
    /// stops (off the map, or of value 0).
    fn fog_cell(&mut self, (x, y): (i64, i64)) -> bool {
        let [cols, rows] = self.map.size;
        if x < 0 || y < 0 || x as usize >= rows || y as usize >= cols {
            return false;
        }
        let k = x as usize * cols + y as usize;
        if self.drawn[k] == INVALID {
            return false;
        }
        if !self.fog[k] {
            self.fog[k] = true;
            self.fogged += 1;
        }
        true
    }

    /// The trail from the last position to `p`, then the fog from there.
    fn walk(&mut self, p: &Point3, yaw: f32) {
        if let Some(last) = self.last {
            self.line(last, (p.x, p.z), TRAIL);
        }
        self.last = Some((p.x, p.z));
        self.reveal(p, yaw);
    }
}

impl Measure for HabitatSightCoverage<'_> {
    fn name(&self) -> &'static str {
        "habitat_sight_coverage"
    }

    /// Habitat's `TopDownMap.reset_metric`: the map with its border, the
    /// fog at the start, then the goals, the shortest path and the start.
    fn reset(&mut self, at: &StepInfo) {
        let map = self.map;
        let [cols, rows] = map.size;
        self.layer = map
            .cell_at(&at.position)
            .map_or(0, |k| map.layer_column_row(k).0);
        let base = self.layer * cols * rows;
        let nav = &map.navigable[base..base + cols * rows];
        self.drawn = nav
            .iter()
            .map(|&n| if n { VALID } else { INVALID })
            .collect();
        // `_outline_border`: navigable beside something else, along rows
        // and columns.
        let differs = |i: usize, j: usize| nav[i] != nav[j];
        for r in 0..rows {
            for c in 0..cols {
                let i = r * cols + c;
                if !nav[i] {
                    continue;
                }
                let beside = (c > 0 && differs(i, i - 1))
                    || (c + 1 < cols && differs(i, i + 1))
                    || (r > 0 && differs(i, i - cols))
                    || (r + 1 < rows && differs(i, i + cols));
                if beside {
                    self.drawn[i] = BORDER;
                }
            }
        }
        self.floor = self.drawn.iter().filter(|&&d| d == VALID).count();
        self.trail = 0;
        self.fog = vec![false; cols * rows];
        self.fogged = 0;
        self.last = Some((at.position.x, at.position.z));
        self.reveal(&at.position, at.yaw);
        // Goals on the start's floor: from 0.1 m under it to 2 m above
        // (`_is_on_same_floor`, a ceiling of 2 m).
        let floor_y = at.position.y;
        let same_floor = |y: f32| y >= floor_y - 0.1 && y < floor_y + 2.0;
        let drawing = core::mem::take(&mut self.drawing);
        for v in drawing.view_points.iter().filter(|v| same_floor(v.y)) {
            self.square(v, VIEW_POINT);
        }
        for b in &drawing.goal_boxes {
            let (x0, z0, x1, z1) = (b.min.x, b.min.z, b.max.x, b.max.z);
            let corners = [(x0, z0), (x1, z0), (x1, z1), (x0, z1), (x0, z0)];
            for w in corners.windows(2) {
                self.line(w[0], w[1], TARGET_BOX);
            }
        }
        for g in drawing.goal_positions.iter().filter(|g| same_floor(g.y)) {
            self.square(g, TARGET);
        }
        for w in drawing.shortest_path.windows(2) {
            self.line((w[0].x, w[0].z), (w[1].x, w[1].z), SHORTEST_PATH);
        }
        self.drawing = drawing;
        self.square(&at.position, SOURCE);
    }

    fn update(&mut self, at: &StepInfo) {
        self.walk(&at.position, at.yaw);
    }

    fn value(&self) -> f32 {
        if self.floor == 0 {
            return 0.0;
        }
        (self.fogged as f32 / self.floor as f32).min(1.0)
    }
}
