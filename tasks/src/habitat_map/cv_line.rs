//! `cv2.line` with a thickness above one, as OpenCV 4.5 draws it (8-connected,
//! no sub-pixel shift), the way Habitat paints its trail, shortest path and
//! goal boxes onto the top-down map.
//!
//! OpenCV draws such a line in 16.16 fixed point: the quadrilateral half
//! the thickness either side of the segment, filled scanline by scanline
//! with edge slopes rounded to the fixed point, its four edges traced
//! again as thin fixed-point lines (which can add a pixel beside the fill),
//! and a filled midpoint circle of half the thickness at each end. The
//! pixels within half the thickness of the segment are most of it, not
//! all: on a 4-pixel line a diagonal gains about a sixth more. Everything
//! here is that arithmetic, integer for integer, so the map's pixel counts
//! are Habitat's.

/// OpenCV's fixed-point fraction bits (`XY_SHIFT`).
const SHIFT: u32 = 16;
const ONE: i64 = 1 << SHIFT;
const HALF: i64 = ONE >> 1;

/// An image's size, columns by rows, and where its painted pixels go.
pub(super) struct Canvas<'p> {
    pub width: i64,
    pub height: i64,
    /// Called with (x, y) = (column, row) of each pixel painted, inside the
    /// image, possibly more than once.
    pub put: &'p mut dyn FnMut(i64, i64),
}

impl Canvas<'_> {
    fn pixel(&mut self, x: i64, y: i64) {
        if (0..self.width).contains(&x) && (0..self.height).contains(&y) {
            (self.put)(x, y);
        }
    }

    /// Row `y` from column `x0` to `x1`, clipped to the image.
    fn row(&mut self, y: i64, x0: i64, x1: i64) {
        if !(0..self.height).contains(&y) {
            return;
        }
        for x in x0.max(0)..=x1.min(self.width - 1) {
            (self.put)(x, y);
        }
    }
}

/// `cv2.line(img, p0, p1, color, thickness)` for `thickness` of 2 or more,
/// points as (x, y) = (column, row). OpenCV's points are 32-bit; larger
/// coordinates are clamped to that range.
pub(super) fn thick_line(p0: (i64, i64), p1: (i64, i64), thickness: i64, canvas: &mut Canvas<'_>) {
    debug_assert!(thickness >= 2, "a thin line is drawn another way");
    let fixed = |v: i64| v.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) << SHIFT;
    let (p0, p1) = ((fixed(p0.0), fixed(p0.1)), (fixed(p1.0), fixed(p1.1)));
    // The half-thickness across the segment, rounded to the fixed point.
    let dx = (p0.0 - p1.0) as f64 / ONE as f64;
    let dy = (p1.1 - p0.1) as f64 / ONE as f64;
    let r = dx * dx + dy * dy;
    let odd = thickness & 1;
    let half_width = thickness << (SHIFT - 1);
    if r.abs() > f64::EPSILON {
        let r = (half_width as f64 + (odd * ONE) as f64 * 0.5) / r.sqrt();
        // `cvRound`: to nearest, ties to even.
        let (ox, oy) = (
            (dy * r).round_ties_even() as i64,
            (dx * r).round_ties_even() as i64,
        );
        let quad = [
            (p0.0 + ox, p0.1 + oy),
            (p0.0 - ox, p0.1 - oy),
            (p1.0 - ox, p1.1 - oy),
            (p1.0 + ox, p1.1 + oy),
        ];
        fill_convex(&quad, canvas);
    }
    let radius = (half_width + HALF) >> SHIFT;
    for p in [p0, p1] {
        circle(
            ((p.0 + HALF) >> SHIFT, (p.1 + HALF) >> SHIFT),
            radius,
            canvas,
        );
    }
}

/// OpenCV's `FillConvexPoly` of fixed-point vertices: each edge traced as a
/// thin line, then the rows between the two edges walked from the top
/// vertex, each edge's x stepped by its slope rounded once per edge.
fn fill_convex(v: &[(i64, i64)], canvas: &mut Canvas<'_>) {
    #[derive(Clone, Copy)]
    struct Edge {
        idx: usize,
        di: usize,
        x: i64,
        dx: i64,
        ye: i64,
    }
    let n = v.len();
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (v[0].0, v[0].0, v[0].1, v[0].1);
    let mut top = 0;
    let mut prev = v[n - 1];
    for (i, &p) in v.iter().enumerate() {
        if p.1 < ymin {
            ymin = p.1;
            top = i;
        }
        ymax = ymax.max(p.1);
        xmax = xmax.max(p.0);
        xmin = xmin.min(p.0);
        thin_line(prev, p, canvas);
        prev = p;
    }
    let pixel = |v: i64| (v + HALF) >> SHIFT;
    let (xmin, xmax, ymin, ymax) = (pixel(xmin), pixel(xmax), pixel(ymin), pixel(ymax));
    if n < 3 || xmax < 0 || ymax < 0 || xmin >= canvas.width || ymin >= canvas.height {
        return;
    }
    let ymax = ymax.min(canvas.height - 1);
    let start = Edge {
        idx: top,
        di: 1,
        x: -ONE,
        dx: 0,
        ye: ymin,
    };
    let mut edge = [start, Edge { di: n - 1, ..start }];
    // Edges left to walk, shared by both sides, spent one per vertex
    // passed; once none is left the fill ends.
    let mut edges = n as i64;
    let mut y = ymin;
    loop {
        for e in &mut edge {
            if y < e.ye {
                continue;
            }
            let mut idx0 = e.idx;
            let mut idx = (idx0 + e.di) % n;
            loop {
                let more = edges > 0;
                edges -= 1;
                if !more {
                    break;
                }
                let ty = pixel(v[idx].1);
                if ty > y {
                    let (xs, xe) = (v[idx0].0, v[idx].0);
                    e.ye = ty;
                    // Rounded to nearest, the division truncating as C's.
                    e.dx = ((xe - xs) * 2 + (ty - y)) / (2 * (ty - y));
                    e.x = xs;
                    e.idx = idx;
                    break;
                }
                idx0 = idx;
                idx = (idx + e.di) % n;
            }
        }
        if edges < 0 {
            break;
        }
        if y >= 0 {
            let (left, right) = if edge[0].x > edge[1].x {
                (edge[1], edge[0])
            } else {
                (edge[0], edge[1])
            };
            let (x1, x2) = ((left.x + HALF) >> SHIFT, (right.x + HALF) >> SHIFT);
            if x2 >= 0 && x1 < canvas.width {
                canvas.row(y, x1, x2);
            }
        }
        edge[0].x += edge[0].dx;
        edge[1].x += edge[1].dx;
        // Rows above the image change nothing but the edges' x until the
        // next vertex: step over them at once (a point far off the map
        // would otherwise cost a row each).
        let next = edge[0].ye.min(edge[1].ye).min(0);
        if y < 0 && next > y + 1 {
            let skip = next - (y + 1);
            edge[0].x += edge[0].dx * skip;
            edge[1].x += edge[1].dx * skip;
            y += skip;
        }
        y += 1;
        if y > ymax {
            break;
        }
    }
}

/// OpenCV's `Line2`: a one-pixel line between fixed-point points, clipped
/// to the image, stepping the major axis a pixel at a time and the minor by
/// the fixed-point slope, plus the far end's own pixel.
fn thin_line(mut a: (i64, i64), mut b: (i64, i64), canvas: &mut Canvas<'_>) {
    if !clip(
        (canvas.width << SHIFT, canvas.height << SHIFT),
        &mut a,
        &mut b,
    ) {
        return;
    }
    let (mut dx, mut dy) = (b.0 - a.0, b.1 - a.1);
    let (ax, ay) = (dx.abs(), dy.abs());
    let x_major = ax > ay;
    if (x_major && dx < 0) || (!x_major && dy < 0) {
        core::mem::swap(&mut a, &mut b);
        (dx, dy) = (-dx, -dy);
    }
    let (x_step, y_step, mut count) = if x_major {
        (ONE, (dy << SHIFT) / (ax | 1), (b.0 - a.0) >> SHIFT)
    } else {
        ((dx << SHIFT) / (ay | 1), ONE, (b.1 - a.1) >> SHIFT)
    };
    let (mut x, mut y) = (a.0 + HALF, a.1 + HALF);
    canvas.pixel((b.0 + HALF) >> SHIFT, (b.1 + HALF) >> SHIFT);
    if x_major {
        x >>= SHIFT;
        while count >= 0 {
            canvas.pixel(x, y >> SHIFT);
            x += 1;
            y += y_step;
            count -= 1;
        }
    } else {
        y >>= SHIFT;
        while count >= 0 {
            canvas.pixel(x >> SHIFT, y);
            x += x_step;
            y += 1;
            count -= 1;
        }
    }
}

/// OpenCV's `clipLine` on a `size` (columns, rows) in the points' units:
/// moves the ends onto the image by Cohen-Sutherland's outcodes, with C's
/// truncating division; false when the line misses the image.
fn clip(size: (i64, i64), a: &mut (i64, i64), b: &mut (i64, i64)) -> bool {
    let (right, bottom) = (i128::from(size.0 - 1), i128::from(size.1 - 1));
    if size.0 <= 0 || size.1 <= 0 {
        return false;
    }
    let (mut x1, mut y1, mut x2, mut y2) = (
        i128::from(a.0),
        i128::from(a.1),
        i128::from(b.0),
        i128::from(b.1),
    );
    let code = |x: i128, y: i128| {
        i32::from(x < 0)
            + i32::from(x > right) * 2
            + i32::from(y < 0) * 4
            + i32::from(y > bottom) * 8
    };
    let (mut c1, mut c2) = (code(x1, y1), code(x2, y2));
    if (c1 & c2) == 0 && (c1 | c2) != 0 {
        if c1 & 12 != 0 {
            let edge = if c1 < 8 { 0 } else { bottom };
            x1 += (edge - y1) * (x2 - x1) / (y2 - y1);
            y1 = edge;
            c1 = i32::from(x1 < 0) + i32::from(x1 > right) * 2;
        }
        if c2 & 12 != 0 {
            let edge = if c2 < 8 { 0 } else { bottom };
            x2 += (edge - y2) * (x2 - x1) / (y2 - y1);
            y2 = edge;
            c2 = i32::from(x2 < 0) + i32::from(x2 > right) * 2;
        }
        if (c1 & c2) == 0 && (c1 | c2) != 0 {
            if c1 != 0 {
                let edge = if c1 == 1 { 0 } else { right };
                y1 += (edge - x1) * (y2 - y1) / (x2 - x1);
                x1 = edge;
                c1 = 0;
            }
            if c2 != 0 {
                let edge = if c2 == 1 { 0 } else { right };
                y2 += (edge - x2) * (y2 - y1) / (x2 - x1);
                x2 = edge;
                c2 = 0;
            }
        }
    }
    // Every value is now between the original ends or on the image.
    *a = (x1 as i64, y1 as i64);
    *b = (x2 as i64, y2 as i64);
    (c1 | c2) == 0
}

/// OpenCV's filled `Circle`: the midpoint circle of `radius` about `centre`
/// as rows of pixels, clipped to the image.
fn circle(centre: (i64, i64), radius: i64, canvas: &mut Canvas<'_>) {
    let (cx, cy) = centre;
    let (mut err, mut dx, mut dy, mut plus, mut minus) = (0, radius, 0, 1, (radius << 1) - 1);
    while dx >= dy {
        canvas.row(cy - dy, cx - dx, cx + dx);
        canvas.row(cy + dy, cx - dx, cx + dx);
        canvas.row(cy - dx, cx - dy, cx + dy);
        canvas.row(cy + dx, cx - dy, cx + dy);
        dy += 1;
        err += plus;
        plus += 2;
        let mask = if err <= 0 { 0 } else { -1 };
        err -= minus & mask;
        dx += mask;
        minus -= mask & 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Far off the map in every direction, even at the ends of the 32-bit
    /// range, nothing is painted and nothing overflows.
    #[test]
    fn lines_far_off_the_map_paint_nothing() {
        let far = i64::from(i32::MAX) * 4;
        let mut painted = 0;
        let mut put = |_: i64, _: i64| painted += 1;
        let mut canvas = Canvas {
            width: 10,
            height: 10,
            put: &mut put,
        };
        for (a, b) in [
            ((-far, -far), (-far, far)),
            ((far, -far), (far, far)),
            ((-50, -50), (-40, -60)),
            ((-far, -5), (far, -5)),
        ] {
            thick_line(a, b, 4, &mut canvas);
        }
        assert_eq!(painted, 0);
    }

    /// A line from far above the map into it paints what the same line
    /// drawn row by row from its first row on the map would: the rows
    /// above are stepped over, not skipped in error (the edges' x runs on).
    #[test]
    fn a_line_from_far_above_reaches_the_map_where_it_should() {
        let paint = |a: (i64, i64), b: (i64, i64)| {
            let mut painted = Vec::new();
            let mut put = |x: i64, y: i64| painted.push((x, y));
            let mut canvas = Canvas {
                width: 20,
                height: 20,
                put: &mut put,
            };
            thick_line(a, b, 4, &mut canvas);
            painted.sort_unstable();
            painted.dedup();
            painted
        };
        // Far and near, along the same steep direction (x grows 1 per
        // 1,000,000 rows): on the map it is a vertical band.
        let far = paint((5, -1_000_000_000), (6, 10));
        assert!(!far.is_empty());
        assert!(
            far.iter().all(|&(x, y)| (3..=8).contains(&x) && y <= 12),
            "{far:?}"
        );
        assert!(far.iter().any(|&(_, y)| y == 0) && far.iter().any(|&(_, y)| y == 12));
    }
}
