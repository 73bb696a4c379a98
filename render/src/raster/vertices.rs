//! A cluster's vertices: stored by coordinate, cluster after cluster, and
//! moved to camera space, onto the screen and to pixel ranges together,
//! one coordinate array at a time, so that the compiler can do several
//! vertices per instruction. Each value is computed by the same operations
//! in the same order as [`View::to_camera`], [`View::project`] and
//! [`CornerPixels::new`], so the results are the same bits.
use alloc::vec::Vec;

use homeseek_geometry::Point3;

use super::CLUSTER_SIZE;
use super::triangle::{
    CornerPixels, Rect, SMALL_RECT, View, first_centre, first_centre_small, last_centre,
    last_centre_small,
};

/// The most distinct vertices of one cluster.
pub(super) const MAX_VERTICES: usize = 3 * CLUSTER_SIZE;

/// Room for every vertex a `u8` index can name, so that reading a
/// triangle's corners needs no bounds check.
const SLOTS: usize = u8::MAX as usize + 1;
const _: () = assert!(MAX_VERTICES <= SLOTS);

/// Vertex positions by coordinate, in clusters' vertex-list order.
#[derive(Default)]
pub(super) struct ClusterPoints {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

impl ClusterPoints {
    /// The positions of `vertices`, indices into `positions`.
    pub(super) fn new(positions: &[Point3], vertices: &[u32]) -> ClusterPoints {
        let at = |k: usize| vertices.iter().map(move |&v| positions[v as usize][k]);
        ClusterPoints {
            x: at(0).collect(),
            y: at(1).collect(),
            z: at(2).collect(),
        }
    }
}

/// One cluster's vertices after [`Transformed::of`]: camera space, screen
/// `[x, y, 1/depth]` and pixel ranges, by coordinate.
pub(super) struct Transformed {
    pub(super) len: usize,
    cam: [[f32; SLOTS]; 3],
    screen: [[f32; SLOTS]; 3],
    first: [[f32; SLOTS]; 2],
    last: [[f32; SLOTS]; 2],
    finite: [bool; SLOTS],
}

impl Transformed {
    pub(super) fn new() -> Transformed {
        Transformed {
            len: 0,
            cam: [[0.0; SLOTS]; 3],
            screen: [[0.0; SLOTS]; 3],
            first: [[0.0; SLOTS]; 2],
            last: [[0.0; SLOTS]; 2],
            finite: [false; SLOTS],
        }
    }

    /// Transforms the vertices `range` of `points` for `view`, with pixel
    /// ranges in `rect`.
    #[inline]
    pub(super) fn of(
        &mut self,
        view: &View,
        points: &ClusterPoints,
        (start, end): (u32, u32),
        rect: Rect,
    ) {
        let (start, end) = (start as usize, end as usize);
        let n = end - start;
        assert!(
            n <= MAX_VERTICES,
            "a cluster has at most {MAX_VERTICES} vertices"
        );
        self.len = n;
        let (px, py, pz) = (
            &points.x[start..end],
            &points.y[start..end],
            &points.z[start..end],
        );
        let (r, t) = (&view.rot, &view.trans);
        for k in 0..3 {
            let out = &mut self.cam[k][..n];
            let row = r[k];
            for (((o, &x), &y), &z) in out.iter_mut().zip(px).zip(py).zip(pz) {
                *o = row[0] * x + row[1] * y + row[2] * z + t[k];
            }
        }
        let c = &view.camera;
        let [cx, cy, cz] = &self.cam;
        let [sx, sy, iz] = &mut self.screen;
        for (i, &z) in iz[..n].iter_mut().zip(&cz[..n]) {
            *i = 1.0 / -z;
        }
        for ((s, &x), &i) in sx[..n].iter_mut().zip(&cx[..n]).zip(&iz[..n]) {
            *s = c.cx + c.fx * x * i;
        }
        for ((s, &y), &i) in sy[..n].iter_mut().zip(&cy[..n]).zip(&iz[..n]) {
            *s = c.cy - c.fy * y * i;
        }
        let small = rect.x1 <= SMALL_RECT && rect.y1 <= SMALL_RECT;
        for (axis, (v, lo, hi)) in [(&*sx, rect.x0, rect.x1), (&*sy, rect.y0, rect.y1)]
            .into_iter()
            .enumerate()
        {
            let (lo, hi) = (lo as f32, hi as f32);
            let (first, last) = (&mut self.first[axis][..n], &mut self.last[axis][..n]);
            if small {
                for (f, &v) in first.iter_mut().zip(&v[..n]) {
                    *f = first_centre_small(v, lo, hi);
                }
                for (l, &v) in last.iter_mut().zip(&v[..n]) {
                    *l = last_centre_small(v, lo, hi);
                }
            } else {
                for (f, &v) in first.iter_mut().zip(&v[..n]) {
                    *f = first_centre(v, lo, hi);
                }
                for (l, &v) in last.iter_mut().zip(&v[..n]) {
                    *l = last_centre(v, lo, hi);
                }
            }
        }
        for ((f, &x), &y) in self.finite[..n].iter_mut().zip(&sx[..n]).zip(&sy[..n]) {
            *f = x.is_finite() && y.is_finite();
        }
    }

    /// Vertex `i` in camera space.
    #[inline]
    pub(super) fn camera(&self, i: u8) -> [f32; 3] {
        let i = usize::from(i);
        [self.cam[0][i], self.cam[1][i], self.cam[2][i]]
    }

    /// Vertex `i`'s depth along the view axis.
    #[inline]
    pub(super) fn depth(&self, i: u8) -> f32 {
        -self.cam[2][usize::from(i)]
    }

    /// Vertex `i` on screen, `[x, y, 1/depth]`.
    #[inline]
    pub(super) fn screen(&self, i: u8) -> [f32; 3] {
        let i = usize::from(i);
        [self.screen[0][i], self.screen[1][i], self.screen[2][i]]
    }

    /// Vertex `i`'s pixel ranges.
    #[inline]
    pub(super) fn pixels(&self, i: u8) -> CornerPixels {
        let i = usize::from(i);
        CornerPixels::from_parts(
            [self.first[0][i], self.first[1][i]],
            [self.last[0][i], self.last[1][i]],
            self.finite[i],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]
        /// A cluster's vertices moved together are the same bits as each
        /// moved alone, in front of the camera, behind it, off screen and
        /// far away, in the whole image and in a tile.
        #[test]
        fn together_is_the_same_bits_as_one_at_a_time(
            points in prop::collection::vec(
                prop::array::uniform3(prop_oneof![-6.0f32..6.0, -1e6f32..1e6]),
                1..MAX_VERTICES,
            ),
            (yaw, pitch) in (-3.2f32..3.2, -1.0f32..1.0),
            tile in any::<bool>(),
        ) {
            let floor = Point3::new(0.3, 0.0, -0.4);
            let cam = Camera::from_agent(40, 24, 79.0, floor, yaw, pitch, 1.2).unwrap();
            let view = View::new(&cam);
            let rect = if tile {
                Rect { x0: 8, y0: 8, x1: 24, y1: 16 }
            } else {
                Rect::whole(40, 24)
            };
            let positions: Vec<Point3> = points.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
            // Another cluster's vertices first: the range starts inside.
            let list: Vec<u32> = (0..positions.len() as u32).rev().collect();
            let all: Vec<u32> = [0, 0, 0].into_iter().chain(list.iter().copied()).collect();
            let stored = ClusterPoints::new(&positions, &all);
            let mut t = Transformed::new();
            t.of(&view, &stored, (3, all.len() as u32), rect);
            let bits = |v: [f32; 3]| v.map(f32::to_bits);
            for (i, &v) in list.iter().enumerate() {
                let i = i as u8;
                let p = positions[v as usize];
                let c = view.to_camera([p.x, p.y, p.z]);
                let s = view.project(c);
                prop_assert_eq!(bits(t.camera(i)), bits(c));
                prop_assert_eq!(t.depth(i).to_bits(), (-c[2]).to_bits());
                prop_assert_eq!(bits(t.screen(i)), bits(s));
                let (got, want) = (t.pixels(i), CornerPixels::new(s, rect));
                prop_assert_eq!(got, want);
            }
        }
    }
}
