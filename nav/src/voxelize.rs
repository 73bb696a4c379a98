//! Triangle rasterisation into rerecast's heightfield, as C++ Recast does it.
//!
//! rerecast 0.5's `rasterize_triangle` clips a triangle row by row and cell
//! by cell like Recast's `rasterizeTri`, but when the part left for the next
//! row (or cell) is empty its polygon splitter returns early without
//! resetting the output count, so the next row re-rasterises the previous
//! row's polygon: a triangle whose edge lies on a cell boundary (a box
//! corner at x = 7.5 m with 5 cm cells) gets spans one cell past its edge.
//! Those extra cells made obstacles a cell larger at some corners than
//! Habitat's navmesh, and our paths longer than Detour's there. The
//! heightfield's span lists are public, so homeseek clips and inserts
//! spans itself, with the same arithmetic as Recast (`f32`, the same split
//! rule and span merge), and leaves the rest of the pipeline to rerecast.

use rerecast::{AreaType, Heightfield, Span};

/// Which coordinate a split line is constant in.
#[derive(Clone, Copy)]
enum Axis {
    X = 0,
    Z = 2,
}

/// At most this many vertices after clipping a triangle to a cell.
const MAX_VERTICES: usize = 7;

/// Splits the convex polygon `poly` at `offset` along `axis`: the part on
/// the low side (coordinate `<= offset`) into `low`, the rest into `high`;
/// returns the two vertex counts. Vertices on the line go to both.
fn split(
    poly: &[[f32; 3]],
    low: &mut [[f32; 3]; MAX_VERTICES * 2],
    high: &mut [[f32; 3]; MAX_VERTICES * 2],
    offset: f32,
    axis: Axis,
) -> (usize, usize) {
    let a = axis as usize;
    let n = poly.len();
    let (mut nl, mut nh) = (0, 0);
    let delta = |v: &[f32; 3]| offset - v[a];
    for i in 0..n {
        let (cur, prev) = (&poly[i], &poly[(i + n - 1) % n]);
        let (dc, dp) = (delta(cur), delta(prev));
        if (dc >= 0.0) != (dp >= 0.0) {
            // The edge crosses the line: both parts get the crossing point.
            let s = dp / (dp - dc);
            let x = [0, 1, 2].map(|k| prev[k] + (cur[k] - prev[k]) * s);
            low[nl] = x;
            high[nh] = x;
            nl += 1;
            nh += 1;
            // The current vertex goes to its side unless it is on the line
            // (then the crossing point already stands for it).
            if dc > 0.0 {
                low[nl] = *cur;
                nl += 1;
            } else if dc < 0.0 {
                high[nh] = *cur;
                nh += 1;
            }
        } else {
            if dc >= 0.0 {
                low[nl] = *cur;
                nl += 1;
                if dc != 0.0 {
                    continue;
                }
            }
            high[nh] = *cur;
            nh += 1;
        }
    }
    (nl, nh)
}

/// The least and greatest coordinate `axis` of a non-empty polygon.
fn extent(poly: &[[f32; 3]], axis: usize) -> (f32, f32) {
    poly.iter()
        .fold((poly[0][axis], poly[0][axis]), |(lo, hi), v| {
            (lo.min(v[axis]), hi.max(v[axis]))
        })
}

/// Inserts a span into its column, merging it with the spans it overlaps;
/// where the tops are within `merge_threshold`, the higher area id wins.
fn add_span(hf: &mut Heightfield, x: usize, z: usize, mut new: Span, merge_threshold: u16) {
    let column = x + z * hf.width as usize;
    let mut prev: Option<rerecast::SpanKey> = None;
    let mut cur = hf.spans[column];
    while let Some(key) = cur {
        let s = hf.allocated_spans[key].clone();
        if s.min > new.max {
            break; // above the new span: insert before it
        }
        if s.max < new.min {
            prev = Some(key); // below: keep going
            cur = s.next;
            continue;
        }
        if s.min <= new.min && new.max <= s.max {
            // Inside a span (a detailed model's triangles, cell after
            // cell): the merge below would give back that span with the
            // higher of the two areas (the merged top is the span's own),
            // and the spans of a column never touch, so no other span is
            // reached. Done in place.
            let area = &mut hf.allocated_spans[key].area;
            *area = AreaType((**area).max(*new.area));
            return;
        }
        new.min = new.min.min(s.min);
        new.max = new.max.max(s.max);
        if (new.max as i32 - s.max as i32).unsigned_abs() <= merge_threshold as u32 {
            new.area = AreaType((*new.area).max(*s.area));
        }
        // The overlapped span is absorbed.
        hf.allocated_spans.remove(key);
        match prev {
            Some(p) => hf.allocated_spans[p].next = s.next,
            None => hf.spans[column] = s.next,
        }
        cur = s.next;
    }
    match prev {
        Some(p) => {
            new.next = hf.allocated_spans[p].next;
            let key = hf.allocated_spans.insert(new);
            hf.allocated_spans[p].next = Some(key);
        }
        None => {
            new.next = hf.spans[column];
            let key = hf.allocated_spans.insert(new);
            hf.spans[column] = Some(key);
        }
    }
}

/// Rasterises every triangle of `mesh` into `hf` (Recast's
/// `rcRasterizeTriangles`), with `merge_threshold` the walkable climb in
/// cells.
pub(crate) fn rasterize(hf: &mut Heightfield, mesh: &rerecast::TriMesh, merge_threshold: u16) {
    for (t, area) in mesh.indices.iter().zip(&mesh.area_types) {
        let tri = [t.x, t.y, t.z].map(|i| {
            let v = mesh.vertices[i as usize];
            [v.x, v.y, v.z]
        });
        rasterize_triangle(hf, tri, *area, merge_threshold);
    }
}

fn rasterize_triangle(hf: &mut Heightfield, tri: [[f32; 3]; 3], area: AreaType, merge: u16) {
    let (bmin, bmax) = (hf.aabb.min, hf.aabb.max);
    let cs = hf.cell_size;
    let (w, h) = (hf.width as i32, hf.height as i32);
    let lo = [0, 1, 2].map(|k| tri[0][k].min(tri[1][k]).min(tri[2][k]));
    let hi = [0, 1, 2].map(|k| tri[0][k].max(tri[1][k]).max(tri[2][k]));
    if lo[0] > bmax.x
        || hi[0] < bmin.x
        || lo[1] > bmax.y
        || hi[1] < bmin.y
        || lo[2] > bmax.z
        || hi[2] < bmin.z
    {
        return;
    }
    let ics = 1.0 / cs;
    // Rows the triangle touches; -1 so that the first cut falls at the
    // grid's edge.
    let z0 = (((lo[2] - bmin.z) * ics) as i32).clamp(-1, h - 1);
    let z1 = (((hi[2] - bmin.z) * ics) as i32).clamp(0, h - 1);
    // A triangle inside one cell (most of a detailed model's) is its own
    // clipped polygon: clipping would hand back its vertices unchanged, in
    // order, exactly when none lies past the cell's far edges as `split`
    // computes them, so the span comes straight from its heights.
    if z0 == z1 && z0 >= 0 {
        let x0 = ((lo[0] - bmin.x) * ics) as i32;
        let x1 = ((hi[0] - bmin.x) * ics) as i32;
        if x0 == x1 && (0..w).contains(&x0) {
            let edge_x = bmin.x + x0 as f32 * cs + cs;
            let edge_z = bmin.z + z0 as f32 * cs + cs;
            if tri.iter().all(|v| v[0] <= edge_x && v[2] <= edge_z) {
                add_cell(hf, x0, z0, (lo[1], hi[1]), area, merge);
                return;
            }
        }
    }
    if z0 == z1 && z0 >= 0 {
        // Within one row: cutting the row off would hand the triangle back
        // unchanged, in order, exactly when no corner lies past its far edge.
        let edge_z = bmin.z + z0 as f32 * cs + cs;
        if tri.iter().all(|v| v[2] <= edge_z) {
            rasterize_row(hf, &tri, area, merge, z0);
            return;
        }
    }
    rasterize_clipped(hf, &tri, area, merge, (z0, z1));
}

/// The cells of row `z` that the polygon `row` (all of it in that row)
/// covers, a span per piece.
fn rasterize_row(hf: &mut Heightfield, row: &[[f32; 3]], area: AreaType, merge: u16, z: i32) {
    let (bmin, cs, w) = (hf.aabb.min, hf.cell_size, hf.width as i32);
    let ics = 1.0 / cs;
    let (min_x, max_x) = extent(row, 0);
    let x0 = ((min_x - bmin.x) * ics) as i32;
    let x1 = ((max_x - bmin.x) * ics) as i32;
    if x1 < 0 || x0 >= w {
        return;
    }
    let (x0, x1) = (x0.clamp(-1, w - 1), x1.clamp(0, w - 1));
    for_each_strip(row, Axis::X, x0, x1, bmin.x, cs, |x, cell| {
        add_cell(hf, x, z, extent(cell, 1), area, merge);
    });
}

/// Recast's general case: the triangle cut into rows `z0..=z1`, each row
/// into cells, a span per piece.
fn rasterize_clipped(
    hf: &mut Heightfield,
    tri: &[[f32; 3]; 3],
    area: AreaType,
    merge: u16,
    (z0, z1): (i32, i32),
) {
    let (origin, cs) = (hf.aabb.min.z, hf.cell_size);
    for_each_strip(tri, Axis::Z, z0, z1, origin, cs, |z, row| {
        rasterize_row(hf, row, area, merge, z);
    });
}

/// The span of a triangle's piece in cell `(x, z)` whose heights run from
/// `smin` to `smax` (world metres), rounded outwards to cell heights and
/// clamped to the field, as Recast does.
#[inline]
fn add_cell(
    hf: &mut Heightfield,
    x: i32,
    z: i32,
    (smin, smax): (f32, f32),
    area: AreaType,
    merge: u16,
) {
    let (bmin, bmax) = (hf.aabb.min, hf.aabb.max);
    let ich = 1.0 / hf.cell_height;
    let by = bmax.y - bmin.y;
    let (smin, smax) = (smin - bmin.y, smax - bmin.y);
    if smax < 0.0 || smin > by {
        return;
    }
    let (smin, smax) = (smin.max(0.0), smax.min(by));
    let top = u16::MAX as i32;
    // Both are at least 0 here, where truncation is the floor (and the
    // ceiling one more unless exact); `as` saturates, as the clamp would.
    let (lo, hi) = (smin * ich, smax * ich);
    let floor = lo as i32;
    let trunc = hi as i32;
    let ceil = if (trunc as f32) < hi {
        trunc.saturating_add(1)
    } else {
        trunc
    };
    let min = floor.clamp(0, top);
    let max = ceil.clamp(min + 1, top);
    let span = Span {
        min: min as u16,
        max: max as u16,
        area,
        next: None,
    };
    add_span(hf, x as usize, z as usize, span, merge);
}

/// Cuts the convex polygon `poly` into the strips `first..=last` along
/// `axis` (strip `i` spans `origin + i·cs` to the next multiple, as Recast
/// computes it) and calls `f` with each strip index `i >= 0` whose piece has
/// at least three vertices. Stops once nothing is left (rerecast 0.5 did
/// not, and re-used the previous piece).
fn for_each_strip(
    poly: &[[f32; 3]],
    axis: Axis,
    first: i32,
    last: i32,
    origin: f32,
    cs: f32,
    mut f: impl FnMut(i32, &[[f32; 3]]),
) {
    let mut buffers = [[[0.0f32; 3]; MAX_VERTICES * 2]; 2];
    let mut piece = [[0.0f32; 3]; MAX_VERTICES * 2];
    let [a, b] = &mut buffers;
    // What is left to cut and where the next cut's remainder goes: two
    // buffers that trade places by reference, never copied.
    let (mut rest, mut next) = (a, b);
    rest[..poly.len()].copy_from_slice(poly);
    let mut n_rest = poly.len();
    for i in first..=last {
        if n_rest == 0 {
            break;
        }
        let edge = origin + i as f32 * cs + cs;
        let (n_piece, n_next) = split(&rest[..n_rest], &mut piece, next, edge, axis);
        core::mem::swap(&mut rest, &mut next);
        n_rest = n_next;
        if n_piece >= 3 && i >= 0 {
            f(i, &piece[..n_piece]);
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use alloc::vec::Vec;
    use proptest::prelude::*;
    use rerecast::HeightfieldBuilder;

    fn field(size: f32) -> Heightfield {
        HeightfieldBuilder {
            aabb: rerecast::Aabb3d {
                min: glam::Vec3::ZERO,
                max: glam::Vec3::new(size, 3.0, size),
            },
            cell_size: 0.05,
            cell_height: 0.2,
        }
        .build()
        .unwrap()
    }

    /// Every column's spans, bottom up: `(x, z, min, max, area)`.
    fn spans(hf: &Heightfield) -> Vec<(usize, usize, u16, u16, u8)> {
        let mut out = Vec::new();
        for z in 0..hf.height as usize {
            for x in 0..hf.width as usize {
                let mut k = hf.spans[x + z * hf.width as usize];
                while let Some(key) = k {
                    let s = &hf.allocated_spans[key];
                    out.push((x, z, s.min, s.max, *s.area));
                    k = s.next;
                }
            }
        }
        out
    }

    /// The peer scene's box top: its far corner (7.5, 4.2) lies on the cell
    /// boundaries x = 150 cells and, after rounding, just below z = 84.
    /// Recast fills no cell of column 150 or row 84; rerecast 0.5 filled
    /// the diagonal cell (150, 84).
    #[test]
    fn a_corner_on_cell_boundaries_fills_no_cell_beyond_it() {
        let tri = [[6.0, 0.45, 3.0], [6.0, 0.45, 4.2], [7.5, 0.45, 4.2]];
        let mut ours = field(10.0);
        rasterize_triangle(&mut ours, tri, AreaType(63), 1);
        let cells = spans(&ours);
        assert!(!cells.is_empty());
        assert!(
            cells.iter().all(|&(x, z, ..)| x < 150 && z < 84),
            "a cell past the corner"
        );
        assert!(
            cells.iter().any(|&(x, z, ..)| x == 149 && z == 83),
            "the corner's own cell"
        );
        let mut theirs = field(10.0);
        theirs
            .rasterize_triangle(tri.map(glam::Vec3A::from), AreaType(63), 1)
            .unwrap();
        assert!(spans(&theirs).iter().any(|&(x, z, ..)| x == 150 && z == 84));
    }

    fn vertex() -> impl Strategy<Value = [f32; 3]> {
        // Off the cell grid, where rerecast's splitter is right.
        let c = || (0u32..1000).prop_map(|k| 0.2 + k as f32 * 0.004_37);
        (c(), 0.0f32..2.5, c()).prop_map(|(x, y, z)| [x, y, z])
    }

    /// A coordinate in cell `cell` of 5 cm cells: on its near or far edge,
    /// a few ulps either side of one, or anywhere between.
    fn in_cell(cell: u32) -> impl Strategy<Value = f32> {
        let edge = (0u32..2).prop_map(move |k| (cell + k) as f32 * 0.05);
        let base = cell as f32 * 0.05;
        prop_oneof![
            edge.clone(),
            (edge, -3i32..=3)
                .prop_map(|(e, ulps)| f32::from_bits((e.to_bits() as i64 + ulps as i64) as u32)),
            (0.0f32..1.0).prop_map(move |f| base + f * 0.05),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]
        /// A triangle inside one cell takes the shortcut; it gives the same
        /// span as cutting it, down to triangles a hair across an edge.
        #[test]
        fn the_one_cell_shortcut_equals_clipping(
            (corners, walkable) in (40u32..42, 40u32..42).prop_flat_map(|(cx, cz)| (
                prop::collection::vec((in_cell(cx), 0.0f32..2.5, in_cell(cz)), 3),
                0u8..2,
            )),
        ) {
            let tri = [0, 1, 2].map(|k| [corners[k].0, corners[k].1, corners[k].2]);
            let area = AreaType(if walkable == 1 { 63 } else { 0 });
            let (mut fast, mut clipped) = (field(5.0), field(5.0));
            // One triangle already in the field, so merging is exercised.
            let under = [[2.0, 0.3, 2.0], [2.2, 0.3, 2.0], [2.0, 0.3, 2.2]];
            for hf in [&mut fast, &mut clipped] {
                rasterize_clipped(hf, &under, AreaType(63), 1, (39, 44));
            }
            rasterize_triangle(&mut fast, tri, area, 1);
            let ics = 1.0 / clipped.cell_size;
            let lo = tri.iter().map(|v| v[2]).fold(f32::INFINITY, f32::min);
            let hi = tri.iter().map(|v| v[2]).fold(f32::NEG_INFINITY, f32::max);
            let z0 = ((lo * ics) as i32).clamp(-1, clipped.height as i32 - 1);
            let z1 = ((hi * ics) as i32).clamp(0, clipped.height as i32 - 1);
            rasterize_clipped(&mut clipped, &tri, area, 1, (z0, z1));
            prop_assert_eq!(spans(&fast), spans(&clipped));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
        /// Away from the boundary case, the same spans, areas and merges as
        /// rerecast's rasteriser, triangle after triangle into one field.
        #[test]
        fn equals_rerecast_off_the_grid(
            tris in prop::collection::vec(
                (vertex(), vertex(), vertex(), 0u8..2),
                1..6,
            )
        ) {
            let (mut ours, mut theirs) = (field(5.0), field(5.0));
            for (a, b, c, walkable) in &tris {
                let area = AreaType(if *walkable == 1 { 63 } else { 0 });
                rasterize_triangle(&mut ours, [*a, *b, *c], area, 1);
                theirs.rasterize_triangle([*a, *b, *c].map(glam::Vec3A::from), area, 1).unwrap();
            }
            prop_assert_eq!(spans(&ours), spans(&theirs));
        }
    }
}
