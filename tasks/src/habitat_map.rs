//! Sight coverage as Habitat-Web's behaviour table reads it off Habitat's
//! drawn top-down map, for comparing with the paper's people
//! (`reference/habitat_web.md` §4).
//!
//! [`SightCoverage`](crate::SightCoverage) is the exact share of the
//! navigable floor seen. Habitat-Web's `ExplorationMetrics` divides the
//! fog-of-war mask by the map's pixels whose value is 1 (navigable) or 10
//! and above (the agent's trail), on Habitat's `TopDownMap` with every
//! `DRAW_*` option on (the defaults of its config, `MAP_RESOLUTION` 256).
//! [`HabitatMap`] is that map pixel for pixel: habitat-sim's
//! `get_topdown_view` at the start's height, its pixel the shorter side of
//! the navmesh's bounds over 256, sampled at the pixels' corners from the
//! bounds' lower corner. Habitat paints over the floor before and while
//! the agent walks:
//!
//! - the border (2): navigable pixels beside one that is not;
//! - each goal's view points (8) and its centre (6) as squares of 9 pixels
//!   a side, goals on the start's floor only;
//! - each goal's box outline (9) and the shortest path from the start to the
//!   first goal (7), lines 4 pixels thick;
//! - the start (4), a square as the goals';
//! - each step, the trail from the last position (10 and above), 4 pixels
//!   thick, before that step's fog, except while the agent stands on the
//!   start's square.
//!
//! The fog counts painted pixels once seen, while the denominator leaves
//! out those painted 2 to 9; and the fog's rays stop only at pixels of value
//! 0, so painting over a wall or an object lets the view through it. Both
//! make the people's figure read higher than the exact share, and
//! [`HabitatSightCoverage`] reproduces them: it places points with
//! habitat-lab's `to_grid`, draws squares with NumPy's slicing (one that
//! starts off the map's top or left edge wraps round, as NumPy's negative
//! indices do), lines as OpenCV 4.5's `cv2.line` paints them 4 pixels
//! thick ([`habitat_line`]: its fixed-point arithmetic, integer for
//! integer, pixel for pixel the same as OpenCV's own on 240 segments), and
//! reveals the fog over a 90° cone of 5 m as Habitat's
//! `reveal_fog_of_war` does (one supercover line from the agent's pixel per
//! `1 / L` radians, `L` the range in pixels). [`SightCoverage`] instead
//! casts its rays from the agent's point on the env's own 5 cm cells and
//! follows stairways between storeys.

mod cv_line;

use homeseek_geometry::Aabb;
use homeseek_geometry::math::Point3;
use homeseek_nav::NavMesh;

use crate::error::TaskError;
use crate::measures::{Measure, StepInfo};

/// Habitat's `TOP_DOWN_MAP.MAP_RESOLUTION` in Habitat-Web's config: pixels
/// along the shorter side of the navmesh's bounds.
pub const HABITAT_MAP_RESOLUTION: u32 = 256;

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

/// Habitat's square padding and line thickness at resolution 256
/// (`2 * ceil(256 / 128)` and `round(256 * 2 / 128)`).
const POINT_PADDING: i64 = 4;
const LINE_THICKNESS: i64 = 4;

/// Habitat's top-down map of one storey, pixel for pixel: what habitat-sim's
/// `PathFinder.get_topdown_view` returns at Habitat-Web's resolution, with
/// the bounds habitat-lab's `to_grid` places points by.
///
/// ```
/// use homeseek_geometry::math::Point3;
/// use homeseek_geometry::procgen::{generate_home, HomeParams};
/// use homeseek_nav::{NavMesh, NavMeshSettings};
/// use homeseek_tasks::{HabitatMap, HABITAT_MAP_RESOLUTION};
/// let home = generate_home(&HomeParams { rooms: 3, ..HomeParams::default() }, 4).unwrap();
/// let nav = NavMesh::build(&home.mesh, &NavMeshSettings::objectnav()).unwrap();
/// let map = HabitatMap::new(&nav, home.levels[0].floor_y).unwrap();
/// // The shorter side has 256 pixels (or 255, as float division rounds).
/// let [columns, rows] = map.size();
/// assert!((255..=256).contains(&(columns.min(rows) as u32)));
/// assert_eq!(HABITAT_MAP_RESOLUTION, 256);
/// // A room's middle is navigable, and `to_grid` finds its pixel.
/// let c = home.rooms[0].aabb.center();
/// let (row, column) = map.to_grid(c.x, c.z).unwrap();
/// assert!(map.navigable()[row * columns + column]);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HabitatMap {
    lower: [f32; 2],
    upper: [f32; 2],
    meters_per_pixel: f32,
    size: [usize; 2],
    navigable: Vec<bool>,
}

impl HabitatMap {
    /// The map of `nav` at `height` (the agent's at the episode's start), at
    /// [`HABITAT_MAP_RESOLUTION`].
    pub fn new(nav: &NavMesh, height: f32) -> Result<Self, TaskError> {
        Self::with_resolution(nav, height, HABITAT_MAP_RESOLUTION)
    }

    /// The map at `resolution` pixels along the bounds' shorter side.
    ///
    /// As habitat-sim does, in `f32`: the pixel counts are the spans over
    /// the pixel size, truncated; the sample point walks from the lower
    /// corner a pixel at a time by addition; each is navigable where
    /// Habitat's `is_navigable` (within 0.5 m vertically, 1 cm across)
    /// holds.
    pub fn with_resolution(nav: &NavMesh, height: f32, resolution: u32) -> Result<Self, TaskError> {
        let b = nav.bounds();
        let (xspan, zspan) = ((b.max.x - b.min.x).abs(), (b.max.z - b.min.z).abs());
        let mpp = xspan.min(zspan) / resolution as f32;
        if !(height.is_finite() && mpp.is_finite() && mpp > 0.0) {
            return Err(TaskError::Config(format!(
                "Habitat's top-down map needs a navmesh with area and a finite height; \
                 got bounds {xspan} x {zspan} m at resolution {resolution}, height {height}"
            )));
        }
        let (cols, rows) = ((xspan / mpp) as usize, (zspan / mpp) as usize);
        if cols.saturating_mul(rows) > 16_000_000 {
            return Err(TaskError::Config(format!(
                "Habitat's top-down map of {cols}x{rows} pixels is too large (resolution {resolution})"
            )));
        }
        let mut navigable = Vec::with_capacity(cols * rows);
        let mut z = b.min.z;
        for _ in 0..rows {
            let mut x = b.min.x;
            for _ in 0..cols {
                navigable.push(nav.is_navigable(&Point3::new(x, height, z), 0.5)?);
                x += mpp;
            }
            z += mpp;
        }
        Self::from_pixels(
            [b.min.x, b.min.z],
            [b.max.x, b.max.z],
            mpp,
            [cols, rows],
            navigable,
        )
    }

    /// A map from its parts: the bounds' lower and upper corners (x, z),
    /// the pixel size, the columns and rows, and each pixel's
    /// navigability, row-major. An error names what does not fit.
    ///
    /// ```
    /// use homeseek_tasks::HabitatMap;
    /// let map = HabitatMap::from_pixels([0.0, 0.0], [0.3, 0.2], 0.1, [3, 2], vec![true; 6]).unwrap();
    /// assert_eq!(map.to_grid(0.25, 0.15), Some((1, 2)));
    /// assert!(HabitatMap::from_pixels([0.0, 0.0], [0.3, 0.2], 0.1, [3, 2], vec![true; 5]).is_err());
    /// ```
    pub fn from_pixels(
        lower: [f32; 2],
        upper: [f32; 2],
        meters_per_pixel: f32,
        size: [usize; 2],
        navigable: Vec<bool>,
    ) -> Result<Self, TaskError> {
        let finite = lower.iter().chain(&upper).all(|v| v.is_finite());
        let problem = if !finite || upper[0] < lower[0] || upper[1] < lower[1] {
            Some(format!(
                "its bounds {lower:?} to {upper:?} are not finite and ordered"
            ))
        } else if !(meters_per_pixel.is_finite() && meters_per_pixel > 0.0) {
            Some(format!("its pixel of {meters_per_pixel} m is not positive"))
        } else if size[0].checked_mul(size[1]) != Some(navigable.len()) {
            Some(format!(
                "{} pixels do not fill {} columns by {} rows",
                navigable.len(),
                size[0],
                size[1]
            ))
        } else {
            None
        };
        match problem {
            Some(p) => Err(TaskError::Config(format!("Habitat's top-down map: {p}"))),
            None => Ok(HabitatMap {
                lower,
                upper,
                meters_per_pixel,
                size,
                navigable,
            }),
        }
    }

    /// Columns (along x) and rows (along z).
    pub fn size(&self) -> [usize; 2] {
        self.size
    }

    /// Metres per pixel: the bounds' shorter side over the resolution
    /// (habitat-lab's `calculate_meters_per_pixel`).
    pub fn meters_per_pixel(&self) -> f32 {
        self.meters_per_pixel
    }

    /// The navmesh's bounds: their lower and upper corners' x and z.
    pub fn bounds(&self) -> ([f32; 2], [f32; 2]) {
        (self.lower, self.upper)
    }

    /// Navigability, row-major: pixel (row `r`, column `c`) is the navmesh
    /// sampled at the lower corner plus (`c`, `r`) pixels, within 0.5 m of
    /// the height.
    pub fn navigable(&self) -> &[bool] {
        &self.navigable
    }

    /// habitat-lab's `to_grid`: the (row, column) of the pixel at world
    /// `x`, `z`, each the offset from the lower corner over the bounds' span
    /// per pixel, truncated toward zero (in `f32`, as NumPy computes it);
    /// `None` off the map.
    pub fn to_grid(&self, x: f32, z: f32) -> Option<(usize, usize)> {
        let [cols, rows] = self.size;
        let (r, c) = self.grid_of(x, z);
        ((0..rows as i64).contains(&r) && (0..cols as i64).contains(&c))
            .then_some((r as usize, c as usize))
    }

    /// `to_grid` on or off the map.
    fn grid_of(&self, x: f32, z: f32) -> (i64, i64) {
        let [cols, rows] = self.size;
        let along = |v: f32, lower: f32, upper: f32, n: usize| {
            let size = (upper - lower).abs() / n as f32;
            ((v - lower) / size) as i64
        };
        (
            along(z, self.lower[1], self.upper[1], rows),
            along(x, self.lower[0], self.upper[0], cols),
        )
    }
}

/// The pixels Habitat's `cv2.line(map, a, b, color, thickness)` paints on
/// a map of `size` = [columns, rows], as row-major indices in increasing
/// order: OpenCV 4.5's line of `thickness` 2 or more (Habitat's 4 at its
/// map resolution), in its 16.16 fixed point, between pixels `a` and `b`
/// given as (row, column), either of them on the map or off it. Thinner
/// lines are drawn another way in OpenCV and give no pixels here.
///
/// ```
/// use homeseek_tasks::habitat_line;
/// // A point is a disc of radius 2: 13 pixels.
/// assert_eq!(habitat_line((5, 5), (5, 5), 4, [10, 10]).len(), 13);
/// // Along a row: 5 rows of 5, and the end discs' 4 pixels beyond them
/// // at either end.
/// let along = habitat_line((5, 2), (5, 6), 4, [10, 10]);
/// assert_eq!(along.len(), 5 * 5 + 2 * 4);
/// assert!(along.contains(&(5 * 10)) && !along.contains(&(3 * 10 + 1)));
/// // Far off the map: nothing.
/// assert!(habitat_line((-50, -50), (-40, -60), 4, [10, 10]).is_empty());
/// ```
pub fn habitat_line(a: (i64, i64), b: (i64, i64), thickness: u32, size: [usize; 2]) -> Vec<usize> {
    let mut pixels = Vec::new();
    if thickness >= 2 {
        paint_line(a, b, i64::from(thickness), size, &mut |k| pixels.push(k));
    }
    pixels.sort_unstable();
    pixels.dedup();
    pixels
}

/// [`habitat_line`]'s pixels, each handed to `put` as a row-major index,
/// some more than once; `thickness` at least 2.
fn paint_line(
    a: (i64, i64),
    b: (i64, i64),
    thickness: i64,
    [cols, rows]: [usize; 2],
    put: &mut dyn FnMut(usize),
) {
    let mut at = |x: i64, y: i64| put(y as usize * cols + x as usize);
    let mut canvas = cv_line::Canvas {
        width: cols as i64,
        height: rows as i64,
        put: &mut at,
    };
    cv_line::thick_line((a.1, a.0), (b.1, b.0), thickness, &mut canvas);
}

/// How many start heights' maps an env keeps (about 100 KB each on a
/// generated home).
const KEPT_MAPS: usize = 8;

/// Habitat's top-down maps of one navmesh at the start heights an env met
/// last, so that a reset samples the map only at a new height. A home's
/// starts share a floor, but snapping to it gives heights a few ulps apart
/// (0 and 3e-8 on a generated home): keeping one map resampled it at
/// nearly every reset.
#[derive(Clone, Debug, Default)]
pub(crate) struct HabitatMaps {
    /// Each map with its height's bits, the latest last.
    kept: Vec<(u32, HabitatMap)>,
}

impl HabitatMaps {
    /// The map of `nav` at `height`, sampled only when none of the last
    /// [`KEPT_MAPS`] heights is this one.
    pub(crate) fn at(&mut self, nav: &NavMesh, height: f32) -> Result<HabitatMap, TaskError> {
        let bits = height.to_bits();
        if let Some((_, map)) = self.kept.iter().find(|(b, _)| *b == bits) {
            return Ok(map.clone());
        }
        let map = HabitatMap::new(nav, height)?;
        if self.kept.len() == KEPT_MAPS {
            self.kept.remove(0);
        }
        self.kept.push((bits, map.clone()));
        Ok(map)
    }
}

/// What Habitat draws onto the map when an episode starts: its goals and
/// the shortest path to the first one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HabitatDrawing {
    /// The episode's goals.
    pub goals: Vec<HabitatGoal>,
    /// The shortest path's corners from the start to the first goal.
    pub shortest_path: Vec<Point3>,
}

/// One goal as Habitat draws it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HabitatGoal {
    /// Its position (the object's box centre): its square, and with its
    /// view points, drawn when it is on the start's floor.
    pub position: Point3,
    /// Its view points.
    pub view_points: Vec<Point3>,
    /// The object's box, outlined on every floor (Habitat-Web's
    /// `_draw_goals_aabb` has no floor test); `None` when the scene has no
    /// such object.
    pub aabb: Option<Aabb>,
}

/// Sight coverage and exhaustive search as Habitat-Web counts them (see the
/// module): the fog of war over the pixels of the start's [`HabitatMap`]
/// not painted 2 to 9, capped at 1; occupancy coverage over the same
/// pixels ([`occupancy`](Self::occupancy)); and the coverage each step
/// added, which Habitat-Web's panoramic turns are counted on
/// ([`last_gain`](Self::last_gain)).
///
/// ```
/// use homeseek_geometry::math::Point3;
/// use homeseek_tasks::{HabitatDrawing, HabitatMap, HabitatSightCoverage, Measure, StepInfo};
///
/// // A 4 m × 4 m room of 10 cm pixels inside a map of 44 × 44.
/// let mut navigable = vec![false; 44 * 44];
/// for r in 2..42 { for c in 2..42 { navigable[r * 44 + c] = true; } }
/// let map = HabitatMap::from_pixels([0.0, 0.0], [4.4, 4.4], 0.1, [44, 44], navigable).unwrap();
/// let mut habitat = HabitatSightCoverage::new(map, HabitatDrawing::default());
/// habitat.reset(&StepInfo::at_rest(Point3::new(2.25, 0.0, 2.25), 0.0));
/// // The border ring (156 pixels) and the start's square (81) are left
/// // out of the floor.
/// assert_eq!(habitat.floor_cells(), 40 * 40 - 156 - 81);
/// assert!(habitat.value() > 0.0 && habitat.occupancy() == 0.0);
/// ```
#[derive(Clone, Debug)]
pub struct HabitatSightCoverage {
    map: HabitatMap,
    drawing: HabitatDrawing,
    /// Field of view (radians, 90°).
    pub fov: f32,
    /// Range (metres, 5).
    pub range: f32,
    /// The map as Habitat has drawn it.
    drawn: Vec<u8>,
    fog: Vec<bool>,
    fogged: usize,
    /// Pixels of value 1 or 10 and above.
    floor: usize,
    /// Pixels of value 10 and above: the trail.
    trail: usize,
    /// The agent's last pixel (row, column).
    last: Option<(usize, usize)>,
    /// The coverage before the last step and after it (0 before the
    /// first, as Habitat-Web's `prev_sight_coverage` starts).
    previous: f32,
    latest: f32,
}

impl HabitatSightCoverage {
    /// Over `map`, drawing `drawing` at each reset.
    pub fn new(map: HabitatMap, drawing: HabitatDrawing) -> Self {
        HabitatSightCoverage {
            map,
            drawing,
            fov: core::f32::consts::FRAC_PI_2,
            range: 5.0,
            drawn: Vec::new(),
            fog: Vec::new(),
            fogged: 0,
            floor: 0,
            trail: 0,
            last: None,
            previous: 0.0,
            latest: 0.0,
        }
    }

    /// The map it draws on.
    pub fn map(&self) -> &HabitatMap {
        &self.map
    }

    /// Whether the episode so far is an exhaustive search as Habitat-Web
    /// counts it (this coverage above 0.75).
    pub fn exhaustive(&self) -> bool {
        crate::behavior::exhaustive_search(self.value())
    }

    /// Occupancy coverage as Habitat-Web's behaviour table counts it
    /// (`exploration_metrics.coverage`): the pixels the trail has crossed
    /// over the same floor pixels.
    pub fn occupancy(&self) -> f32 {
        if self.floor == 0 {
            return 0.0;
        }
        self.trail as f32 / self.floor as f32
    }

    /// How much the last step raised this coverage (Habitat-Web's
    /// `delta_sight_coverage`, on which its panoramic turns are counted;
    /// the first step's is its whole coverage, as there).
    pub fn last_gain(&self) -> f32 {
        self.latest - self.previous
    }

    /// The denominator: pixels Habitat counts as floor (value 1, or 10 and
    /// above where the trail crossed).
    pub fn floor_cells(&self) -> usize {
        self.floor
    }

    /// The numerator: pixels the fog of war has revealed, painted or not.
    pub fn seen_cells(&self) -> usize {
        self.fogged
    }

    /// The fog-of-war mask over the map's pixels, row-major: true where
    /// revealed.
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

    /// `_draw_point`: `map[r - 4 : r + 5, c - 4 : c + 5] = v` with NumPy's
    /// slicing, so a start before the first row or column counts from the
    /// end, and a slice that then starts after its end is empty.
    fn square(&mut self, p: &Point3, v: u8) {
        let Some((r, c)) = self.map.to_grid(p.x, p.z) else {
            return;
        };
        let slice = |centre: usize, n: usize| {
            let n = n as i64;
            let (mut start, end) = (
                centre as i64 - POINT_PADDING,
                centre as i64 + POINT_PADDING + 1,
            );
            if start < 0 {
                start = (start + n).max(0);
            }
            start as usize..end.min(n).max(0) as usize
        };
        let [cols, rows] = self.map.size;
        for r in slice(r, rows) {
            for c in slice(c, cols) {
                self.paint(r * cols + c, v);
            }
        }
    }

    /// `cv2.line` 4 pixels thick between pixels `a` and `b` (row, column;
    /// either may lie off the map), as OpenCV 4.5 paints it.
    fn line(&mut self, a: (i64, i64), b: (i64, i64), v: u8) {
        let size = self.map.size;
        // A pixel painted twice is painted once: `paint` counts changes.
        paint_line(a, b, LINE_THICKNESS, size, &mut |k| self.paint(k, v));
    }

    /// A polyline of world points, each placed as `to_grid` places it, off
    /// the map or not (`draw_path`; `cv2.line` clips).
    fn path(&mut self, points: &[(f32, f32)], v: u8) {
        let pixels: Vec<_> = points
            .iter()
            .map(|&(x, z)| self.map.grid_of(x, z))
            .collect();
        for w in pixels.windows(2) {
            self.line(w[0], w[1], v);
        }
    }

    /// Reveals the 90° cone of 5 m from pixel `at` facing `yaw` as
    /// Habitat's `reveal_fog_of_war` does: with `L` the range in pixels, a
    /// ray every `1 / L` radians from the cone's right edge up to (not
    /// including) its left one, each a supercover line of length `L` from
    /// the agent's pixel that stops at the map's edge or at the first pixel
    /// of value 0.
    fn reveal(&mut self, (r, c): (usize, usize), yaw: f32) {
        let len = f64::from(self.range) / f64::from(self.map.meters_per_pixel);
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

    /// The trail from the last pixel to `p`'s (none while the agent stands
    /// on the start's square), then the fog from there.
    fn walk(&mut self, p: &Point3, yaw: f32) {
        let Some(at) = self.map.to_grid(p.x, p.z) else {
            return;
        };
        let [cols, _] = self.map.size;
        if self.drawn[at.0 * cols + at.1] != SOURCE
            && let Some((r, c)) = self.last
        {
            self.line((r as i64, c as i64), (at.0 as i64, at.1 as i64), TRAIL);
        }
        self.reveal(at, yaw);
        self.last = Some(at);
    }
}

impl Measure for HabitatSightCoverage {
    fn name(&self) -> &'static str {
        "habitat_sight_coverage"
    }

    /// Habitat's `TopDownMap.reset_metric`: the map with its border, the
    /// fog at the start, then the goals, the shortest path and the start.
    fn reset(&mut self, at: &StepInfo) {
        let [cols, rows] = self.map.size;
        let nav = &self.map.navigable;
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
        self.last = self.map.to_grid(at.position.x, at.position.z);
        if let Some(start) = self.last {
            self.reveal(start, at.yaw);
        }
        // Goals on the start's floor: from 0.1 m under it to 2 m above
        // (`_is_on_same_floor`, a ceiling of 2 m).
        let floor_y = at.position.y;
        let same_floor = |y: f32| y >= floor_y - 0.1 && y < floor_y + 2.0;
        let drawing = core::mem::take(&mut self.drawing);
        for g in drawing.goals.iter().filter(|g| same_floor(g.position.y)) {
            for v in &g.view_points {
                self.square(v, VIEW_POINT);
            }
        }
        for b in drawing.goals.iter().filter_map(|g| g.aabb) {
            let (x0, z0, x1, z1) = (b.min.x, b.min.z, b.max.x, b.max.z);
            self.path(
                &[(x0, z0), (x0, z1), (x1, z1), (x1, z0), (x0, z0)],
                TARGET_BOX,
            );
        }
        for g in drawing.goals.iter().filter(|g| same_floor(g.position.y)) {
            self.square(&g.position, TARGET);
        }
        let path: Vec<_> = drawing.shortest_path.iter().map(|p| (p.x, p.z)).collect();
        self.path(&path, SHORTEST_PATH);
        self.drawing = drawing;
        self.square(&at.position, SOURCE);
        self.previous = 0.0;
        self.latest = 0.0;
    }

    fn update(&mut self, at: &StepInfo) {
        self.walk(&at.position, at.yaw);
        self.previous = self.latest;
        self.latest = self.value();
    }

    fn value(&self) -> f32 {
        if self.floor == 0 {
            return 0.0;
        }
        (self.fogged as f32 / self.floor as f32).min(1.0)
    }
}
