//! The CPU rasterizer: the reference backend.
//!
//! One frame is three passes:
//!
//! 1. **Cull and transform.** Triangles are grouped once, in
//!    [`Rasterizer::new`], into spatially compact clusters of at most
//!    [`CLUSTER_SIZE`]; a cluster whose box lies outside the view frustum is
//!    skipped whole (and a run of 16 consecutive clusters with one test of
//!    their common box). Vertices are moved to camera space and projected once
//!    each, a cluster's together (stored by coordinate, so several at a
//!    time), with the pixel range each could start or end a triangle's box:
//!    the test that rejects a triangle between pixel centres is then a few
//!    comparisons.
//! 2. **Visibility.** Every surviving triangle is clipped against the near
//!    plane (only when it crosses it), projected, and scanned over the pixel
//!    centres of its screen box with edge functions; the z-buffer holds
//!    `1/depth`, which is linear in screen space, so depth is
//!    perspective-correct. Only `1/depth` and the triangle index are written:
//!    a visibility buffer.
//! 3. **Resolve.** Each covered pixel turns its triangle index into the
//!    outputs asked for: depth, the instance id, and colour from barycentric
//!    coordinates found by intersecting the pixel's ray with the triangle
//!    (exact and perspective-correct, and the same for clipped triangles).
//!
//! The z-buffer keeps the nearest `1/depth` at each pixel and, where two
//! triangles are equally near, the lower index: the frame is a function of
//! the set of triangles drawn, not of their order.
//!
//! On meshes of many clusters (scans, dense homes) pass 2 first draws the
//! clusters largest on screen, then the others nearest first, and skips
//! every group or cluster whose box lies behind the depth drawn so far at
//! every pixel it could cover, and then every triangle whose plane lies
//! behind it over the triangle's pixel box: such a cluster or triangle could
//! win no pixel, not even a tie, so the frame's bits do not change
//! (`RasterOptions::occlusion_culling`), only what it costs.
//!
//! With `RasterOptions::level_of_detail`, a cluster far enough from the
//! camera is drawn in pass 2 from a simplified copy of itself (see the
//! `lod` module): which copy depends on the camera and the cluster alone,
//! so everything said here about order, culling and threads still holds of
//! the triangles drawn.
//!
//! With the `rayon` feature and more than one thread, pass 2 bins triangles
//! into screen tiles and rasterizes tiles in parallel (culled against a map
//! of the largest clusters alone), and [`Rasterizer::render_batch`] spreads
//! cameras over threads. Every pixel is computed from the triangle and the
//! pixel centre alone, and its winner does not depend on the order, so the
//! threaded frames are bit-identical to the single-threaded ones.

use alloc::borrow::Cow;
use alloc::vec;
use alloc::vec::Vec;

use homeseek_geometry::{Material, TriMesh, Vector3};

use crate::camera::Camera;
use crate::error::RenderError;
use crate::frame::{Frame, Outputs};

mod lod;
mod triangle;
mod vertices;
use lod::Lod;
#[cfg(feature = "rayon")]
use triangle::ScreenTriangle;
use triangle::{
    DepthPlane, PixelBox, Rect, View, barycentric_vectors, clip_near, corner_box, cross, dot,
    pixel_box, raster_triangle, sub,
};
use vertices::{ClusterPoints, Transformed};

/// The most triangles in one culling cluster.
pub const CLUSTER_SIZE: usize = 64;

/// Anything that renders frames for cameras: the CPU [`Rasterizer`] and,
/// with the `gpu` feature, the wgpu backend.
pub trait Renderer {
    /// Renders one frame per camera, in order.
    fn render_cameras(
        &self,
        cameras: &[Camera],
        outputs: Outputs,
    ) -> Result<Vec<Frame>, RenderError>;
}

/// Options of the CPU rasterizer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RasterOptions {
    /// Skip triangles seen from behind (counter-clockwise is the front, as
    /// [`TriMesh`] documents). Safe only for closed, consistently wound
    /// meshes: homes and scans have one-sided surfaces seen from both sides,
    /// so it is off by default.
    pub cull_back_faces: bool,
    /// Side in pixels of the square screen tiles used when one frame is
    /// split over threads (`rayon` feature).
    pub tile_size: u32,
    /// Skip clusters hidden behind the nearest ones (meshes of at least
    /// [`OCCLUSION_MIN_CLUSTERS`] clusters). Exact: frames are the same bits
    /// with it off, only slower on large meshes.
    pub occlusion_culling: bool,
    /// Draw clusters far from the camera simplified, within a tolerance
    /// on screen ([`LevelOfDetail`]); `None` (the default): every triangle
    /// as it is.
    pub level_of_detail: Option<LevelOfDetail>,
}

/// Simplified geometry where detail is too small to see: a cluster of
/// triangles far enough from the camera is drawn from a copy simplified by
/// vertex clustering on a world grid (cells of 1 mm to 64 mm), the
/// coarsest copy whose vertices each move at most `max_error_px` pixels on
/// screen. Frames are deterministic, the same with threads and with
/// occlusion culling, and no longer exact: a surface may shift by up to
/// the tolerance, and a thin gap of at most that width may open where
/// neighbouring clusters use different levels. Building the copies takes
/// time and memory when the rasterizer is made.
///
/// ```
/// use homeseek_geometry::procgen::{generate_home, HomeParams};
/// use homeseek_geometry::Point3;
/// use homeseek_render::{Camera, LevelOfDetail, Outputs, RasterOptions, Rasterizer};
/// let scene = generate_home(&HomeParams::default(), 1).unwrap();
/// let options = RasterOptions {
///     level_of_detail: Some(LevelOfDetail { max_error_px: 1.0 }),
///     ..RasterOptions::default()
/// };
/// let raster = Rasterizer::with_options(&scene.mesh, options);
/// let c = scene.rooms[0].aabb.center();
/// let cam = Camera::from_agent(64, 64, 79.0, Point3::new(c.x, 0.0, c.z), 0.0, 0.0, 0.88).unwrap();
/// let exact = Rasterizer::new(&scene.mesh).render_with(&cam, Outputs::DEPTH);
/// let simplified = raster.render_with(&cam, Outputs::DEPTH);
/// let close = exact.depth.iter().zip(&simplified.depth).filter(|(a, b)| (*a - *b).abs() < 0.05).count();
/// assert!(close * 100 >= 95 * exact.depth.len());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelOfDetail {
    /// The most a vertex in view may move on screen, in pixels (a
    /// negative or NaN tolerance simplifies nothing).
    pub max_error_px: f32,
}

impl Default for RasterOptions {
    fn default() -> Self {
        RasterOptions {
            cull_back_faces: false,
            tile_size: 64,
            occlusion_culling: true,
            level_of_detail: None,
        }
    }
}

/// A culling cluster: a box and a range of [`Rasterizer::order`].
#[derive(Clone, Copy, Debug)]
struct Cluster {
    center: [f32; 3],
    half: [f32; 3],
    start: u32,
    end: u32,
    /// Range of [`Rasterizer::cluster_points`].
    vertices: (u32, u32),
    /// Range of its simplified copies in [`Lod::levels`] (empty without
    /// levels of detail).
    lods: (u32, u32),
}

/// Renders a mesh: holds it with per-triangle shading and culling clusters.
///
/// ```
/// use homeseek_geometry::procgen::{generate_home, HomeParams};
/// use homeseek_geometry::Point3;
/// use homeseek_render::{Camera, Outputs, Rasterizer};
/// let scene = generate_home(&HomeParams::default(), 1).unwrap();
/// let raster = Rasterizer::new(&scene.mesh);
/// let c = scene.rooms[0].aabb.center();
/// let cams: Vec<Camera> = (0..4)
///     .map(|k| Camera::from_agent(32, 32, 79.0, Point3::new(c.x, 0.0, c.z), k as f32 * 1.57, 0.0, 0.88).unwrap())
///     .collect();
/// let frames = raster.render_batch(&cams, Outputs::DEPTH);
/// assert_eq!(frames.len(), 4);
/// assert!(frames[0].rgb.is_empty() && frames[0].depth.len() == 32 * 32);
/// ```
pub struct Rasterizer<'a> {
    /// Borrowed from the caller, or owned ([`Rasterizer::owning`]) by a
    /// renderer that outlives the mesh's builder.
    mesh: Cow<'a, TriMesh>,
    shade: Vec<f32>,
    /// Triangle indices in cluster order.
    order: Vec<u32>,
    /// For each entry of `order`, its corners as indices into its
    /// cluster's vertex list.
    local: Vec<[u8; 3]>,
    /// Each cluster's distinct vertices, cluster after cluster, copied by
    /// coordinate: a visible cluster's are read in one run, not gathered
    /// across the mesh.
    cluster_points: ClusterPoints,
    clusters: Vec<Cluster>,
    /// Boxes of runs of [`CLUSTER_GROUP`] consecutive clusters (close in
    /// space, as the median splits made them): one frustum test can
    /// reject a whole run.
    groups: Vec<ClusterGroup>,
    /// The clusters' simplified copies, with levels of detail on.
    lod: Option<Lod>,
    options: RasterOptions,
}

/// How many consecutive clusters share one [`ClusterGroup`].
const CLUSTER_GROUP: usize = 16;

/// A box around a run of clusters, `first..last` of [`Rasterizer::clusters`].
#[derive(Clone, Copy, Debug)]
struct ClusterGroup {
    center: [f32; 3],
    half: [f32; 3],
    first: u32,
    last: u32,
}

/// The light direction of the simple shading (world space, up and aside).
fn light() -> Vector3 {
    Vector3::new(0.3, 0.9, 0.4).normalize()
}

impl<'a> Rasterizer<'a> {
    /// Prepares `mesh` for rendering with the default options.
    pub fn new(mesh: &'a TriMesh) -> Self {
        Self::with_options(mesh, RasterOptions::default())
    }

    /// Prepares `mesh` for rendering.
    pub fn with_options(mesh: &'a TriMesh, options: RasterOptions) -> Self {
        Self::prepare(Cow::Borrowed(mesh), options)
    }

    /// Prepares a mesh it keeps: a renderer that can live as long as its
    /// owner (an env that rebuilds its scene's mesh when objects move).
    ///
    /// ```
    /// use homeseek_geometry::TriMesh;
    /// use homeseek_render::{Rasterizer, RasterOptions};
    /// let raster = Rasterizer::owning(TriMesh::new(), RasterOptions::default());
    /// assert_eq!(raster.mesh().num_triangles(), 0);
    /// ```
    pub fn owning(mesh: TriMesh, options: RasterOptions) -> Rasterizer<'static> {
        Rasterizer::prepare(Cow::Owned(mesh), options)
    }

    /// Shading, clusters and their local vertex lists, borrowed or owned.
    fn prepare(held: Cow<'a, TriMesh>, options: RasterOptions) -> Self {
        let mesh: &TriMesh = &held;
        let l = light();
        let shade: Vec<f32> = (0..mesh.num_triangles())
            .map(|i| {
                let n = mesh.face_normal(i).unwrap_or_else(Vector3::zeros);
                0.55 + 0.45 * n.dot(&l).abs()
            })
            .collect();
        let mut order: Vec<u32> = (0..mesh.num_triangles() as u32).collect();
        let centroid = |t: u32| -> [f32; 3] {
            let [a, b, c] = mesh.triangles[t as usize].map(|i| mesh.positions[i as usize]);
            [
                (a.x + b.x + c.x) / 3.0,
                (a.y + b.y + c.y) / 3.0,
                (a.z + b.z + c.z) / 3.0,
            ]
        };
        let centroids: Vec<[f32; 3]> = order.iter().map(|&t| centroid(t)).collect();
        let mut clusters = Vec::new();
        // Median splits along the widest centroid axis until a range is
        // small: compact boxes that the frustum test can reject.
        let mut stack = vec![(0usize, order.len())];
        while let Some((s, e)) = stack.pop() {
            if e - s <= CLUSTER_SIZE {
                if e > s {
                    clusters.push(cluster_of(mesh, &order[s..e], s, e));
                }
                continue;
            }
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for &t in &order[s..e] {
                let c = centroids[t as usize];
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            let axis = (0..3)
                .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
                .unwrap_or(0);
            let mid = (e - s) / 2;
            order[s..e].select_nth_unstable_by(mid, |&a, &b| {
                centroids[a as usize][axis]
                    .total_cmp(&centroids[b as usize][axis])
                    .then(a.cmp(&b))
            });
            stack.push((s + mid, e));
            stack.push((s, s + mid));
        }
        clusters.sort_by_key(|c| c.start);
        // Local vertex lists: a stamp per mesh vertex says which cluster
        // last listed it and where.
        let mut slot = vec![(u32::MAX, 0u8); mesh.num_vertices()];
        let mut cluster_vertices = Vec::with_capacity(mesh.num_vertices());
        let mut local = Vec::with_capacity(order.len());
        for (k, cl) in clusters.iter_mut().enumerate() {
            let first = cluster_vertices.len();
            for &t in &order[cl.start as usize..cl.end as usize] {
                local.push(mesh.triangles[t as usize].map(|v| {
                    let entry = &mut slot[v as usize];
                    if entry.0 != k as u32 {
                        *entry = (k as u32, (cluster_vertices.len() - first) as u8);
                        cluster_vertices.push(v);
                    }
                    entry.1
                }));
            }
            cl.vertices = (first as u32, cluster_vertices.len() as u32);
        }
        // Before the groups: the levels grow their clusters' boxes.
        let lod = options
            .level_of_detail
            .map(|_| Lod::build(mesh, &order, &cluster_vertices, &mut clusters, &shade));
        let groups = clusters
            .chunks(CLUSTER_GROUP)
            .enumerate()
            .map(|(g, run)| {
                let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
                for cl in run {
                    for k in 0..3 {
                        lo[k] = lo[k].min(cl.center[k] - cl.half[k]);
                        hi[k] = hi[k].max(cl.center[k] + cl.half[k]);
                    }
                }
                // Grown by a hair, so that rounding can never reject a
                // group whose cluster the frustum test would keep.
                let pad = |k: usize| 1e-4 * (1.0 + lo[k].abs().max(hi[k].abs()));
                ClusterGroup {
                    center: [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k])),
                    half: [0, 1, 2].map(|k| 0.5 * (hi[k] - lo[k]) + pad(k)),
                    first: (g * CLUSTER_GROUP) as u32,
                    last: (g * CLUSTER_GROUP + run.len()) as u32,
                }
            })
            .collect();
        let cluster_points = ClusterPoints::new(&mesh.positions, &cluster_vertices);
        Rasterizer {
            mesh: held,
            shade,
            order,
            local,
            cluster_points,
            clusters,
            groups,
            lod,
            options,
        }
    }

    /// The mesh being rendered.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// RGB, depth and semantic ids for `camera`.
    pub fn render(&self, camera: &Camera) -> Frame {
        self.render_with(camera, Outputs::ALL)
    }

    /// The images in `outputs` for `camera`; with the `rayon` feature the
    /// frame is split into tiles over the current thread pool.
    pub fn render_with(&self, camera: &Camera, outputs: Outputs) -> Frame {
        let view = View::new(camera);
        #[cfg(feature = "rayon")]
        if rayon::current_num_threads() > 1 {
            let (z, ids) = self.visibility_tiled(&view);
            return self.resolve(&view, &z, &ids, outputs);
        }
        let (z, ids) = self.visibility(&view);
        self.resolve(&view, &z, &ids, outputs)
    }

    /// One frame per camera, in order. With the `rayon` feature cameras are
    /// spread over the current thread pool (or, when there are fewer
    /// cameras than threads, each frame is tiled).
    pub fn render_batch(&self, cameras: &[Camera], outputs: Outputs) -> Vec<Frame> {
        #[cfg(feature = "rayon")]
        {
            use rayon::prelude::*;
            if cameras.len() >= rayon::current_num_threads() {
                return cameras
                    .par_iter()
                    .map(|c| {
                        let view = View::new(c);
                        let (z, ids) = self.visibility(&view);
                        self.resolve(&view, &z, &ids, outputs)
                    })
                    .collect();
            }
        }
        cameras
            .iter()
            .map(|c| self.render_with(c, outputs))
            .collect()
    }

    /// Calls `emit` with every screen-space triangle `[x, y, 1/depth]` that
    /// survives culling and clipping and covers a pixel centre's box, with
    /// its triangle index, depth plane and [`PixelBox`], in order, for
    /// `clusters` (all in the view frustum: [`Rasterizer::visible_clusters`]).
    fn screen_triangles(
        &self,
        view: &View,
        clusters: &[Cluster],
        occlusion: Option<&Occlusion>,
        mut emit: impl FnMut(&[[f32; 3]; 3], u32, &DepthPlane, PixelBox),
    ) {
        let mut scratch = Transformed::new();
        for cl in clusters {
            if occlusion.is_some_and(|o| o.hides(view, cl)) {
                continue;
            }
            self.cluster_triangles(view, cl, &mut scratch, &mut emit);
        }
    }

    /// [`Rasterizer::screen_triangles`] for one cluster, its vertices
    /// transformed in `scratch`.
    #[inline]
    fn cluster_triangles(
        &self,
        view: &View,
        cl: &Cluster,
        scratch: &mut Transformed,
        emit: &mut impl FnMut(&[[f32; 3]; 3], u32, &DepthPlane, PixelBox),
    ) {
        let cam = &view.camera;
        let (near, far) = (cam.near, cam.far);
        let whole = Rect::whole(cam.width, cam.height);
        // The cluster as it is, or the simplified copy the view allows.
        let (points, order, locals, cl) = match self.level(view, cl) {
            Some((lod, level)) => (&lod.cluster_points, &lod.order, &lod.local, level),
            None => (&self.cluster_points, &self.order, &self.local, cl),
        };
        // A cluster's vertices in camera space, on screen and as pixel
        // ranges: only visible clusters transform theirs.
        let v = scratch;
        v.of(view, points, cl.vertices, whole);
        let range = cl.start as usize..cl.end as usize;
        for (&t, &[i0, i1, i2]) in order[range.clone()].iter().zip(&locals[range]) {
            let d = [v.depth(i0), v.depth(i1), v.depth(i2)];
            let in_front = d[0] >= near && d[1] >= near && d[2] >= near;
            if in_front {
                // Most triangles of detailed meshes fall between pixel
                // centres: reject them before any other work.
                let Some(bx) = corner_box([v.pixels(i0), v.pixels(i1), v.pixels(i2)]) else {
                    continue;
                };
                if d[0] > far && d[1] > far && d[2] > far {
                    continue;
                }
                let p = [v.camera(i0), v.camera(i1), v.camera(i2)];
                if let Some(plane) = self.plane(cam, &p) {
                    emit(&[v.screen(i0), v.screen(i1), v.screen(i2)], t, &plane, bx);
                }
            } else if d[0] >= near || d[1] >= near || d[2] >= near {
                let p = [v.camera(i0), v.camera(i1), v.camera(i2)];
                let Some(plane) = self.plane(cam, &p) else {
                    continue;
                };
                let (poly, n) = clip_near(&p, near);
                let s = poly.map(|q| view.project(q));
                for k in 1..n.saturating_sub(1) {
                    let sub_tri = [s[0], s[k], s[k + 1]];
                    if let Some(bx) = pixel_box(&sub_tri, whole) {
                        emit(&sub_tri, t, &plane, bx);
                    }
                }
            }
        }
    }

    /// The simplified copy of `cl` to draw from `view`: the coarsest whose
    /// vertices move at most the tolerance on screen. A vertex at depth
    /// `z` in view, moved by at most `e`, moves at most
    /// `f (1 + |x/z|) e / (z - e)` pixels along each axis (`f` the focal
    /// length in pixels, `|x/z|` at most the frustum's half-width over
    /// `f`: `View::lod_scale` is their product), and `z` is at least the
    /// box's nearest depth.
    #[inline]
    fn level<'s>(&'s self, view: &View, cl: &Cluster) -> Option<(&'s Lod, &'s Cluster)> {
        let lod = self.lod.as_ref()?;
        let tolerance = self.options.level_of_detail?.max_error_px;
        if cl.lods.0 == cl.lods.1 {
            return None;
        }
        let z = view.nearest_depth(cl.center, cl.half);
        if z.is_nan() || z <= view.camera.near {
            return None;
        }
        let allowed = tolerance * z / (view.lod_scale + tolerance);
        lod.levels[cl.lods.0 as usize..cl.lods.1 as usize]
            .iter()
            .rev()
            .find(|l| l.error <= allowed)
            .map(|l| (lod, &l.cluster))
    }

    /// The mesh holding triangle `t` of a frame (the mesh's own or a
    /// simplified copy's), its index there and its shading.
    #[inline]
    fn source(&self, t: usize) -> (&TriMesh, usize, f32) {
        let n = self.shade.len();
        match &self.lod {
            Some(lod) if t >= n => (&lod.mesh, t - n, lod.shade[t - n]),
            _ => (&self.mesh, t, self.shade[t]),
        }
    }

    /// The depth plane of a camera-space triangle, or `None` when it is
    /// culled as a back face or seen edge-on (then it covers no pixel).
    #[inline]
    fn plane(&self, cam: &Camera, p: &[[f32; 3]; 3]) -> Option<DepthPlane> {
        let normal = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let offset = dot(normal, p[0]);
        if (self.options.cull_back_faces && offset >= 0.0)
            || offset.abs() <= 1e-30
            || offset.is_nan()
        {
            return None;
        }
        Some(DepthPlane::new(cam, normal, offset))
    }

    /// The clusters whose box meets the view frustum, in order (whole runs
    /// rejected by their group's box first), and for each group kept, its
    /// index and where its clusters end in the list.
    fn visible_clusters(&self, view: &View) -> (Vec<Cluster>, Vec<(u32, u32)>) {
        let (mut out, mut runs) = (Vec::new(), Vec::new());
        for (i, g) in self.groups.iter().enumerate() {
            if !view.box_visible(g.center, g.half) {
                continue;
            }
            out.extend(
                self.clusters[g.first as usize..g.last as usize]
                    .iter()
                    .filter(|cl| view.box_visible(cl.center, cl.half)),
            );
            runs.push((i as u32, out.len() as u32));
        }
        (out, runs)
    }

    /// The clusters to draw: those in the frustum, the occlusion map
    /// built from them, and the groups it hides whole left out (each
    /// cluster left is tested on its own as it is drawn).
    #[cfg(feature = "rayon")]
    fn cull(&self, view: &View) -> (Vec<Cluster>, Option<Occlusion>) {
        let (visible, runs) = self.visible_clusters(view);
        let Some(occlusion) = Occlusion::build(self, view, &visible) else {
            return (visible, None);
        };
        let mut kept = Vec::with_capacity(visible.len());
        let mut start = 0;
        for (g, end) in runs {
            let g = &self.groups[g as usize];
            if !occlusion.hides_box(view, g.center, g.half) {
                kept.extend_from_slice(&visible[start..end as usize]);
            }
            start = end as usize;
        }
        (kept, Some(occlusion))
    }

    /// Pass 2 over the whole image on this thread. On a mesh large enough
    /// for occlusion culling, the clusters largest on screen are drawn
    /// first, and then the others, group by group nearest first, each
    /// group and cluster tested against the depth drawn so far.
    fn visibility(&self, view: &View) -> (Vec<f32>, Vec<u32>) {
        let (visible, runs) = self.visible_clusters(view);
        if !self.occludes() {
            return self.draw(view, &visible, None);
        }
        let (w, h) = (view.camera.width, view.camera.height);
        let mut z = vec![0.0f32; (w * h) as usize];
        let mut ids = vec![0u32; (w * h) as usize];
        let whole = Rect::whole(w, h);
        let depth_range = view.depth_range();
        let mut map = Occlusion::empty(w, h);
        let mut scratch = Transformed::new();
        let mut drawn = vec![false; visible.len()];
        let mut draw = |cl: &Cluster, z: &mut [f32], map: &mut Occlusion| {
            self.cluster_triangles(view, cl, &mut scratch, &mut |s, t, plane, bx| {
                if map.hides_triangle(plane, bx, z) {
                    return;
                }
                raster_triangle(s, plane, t + 1, whole, bx, (z, &mut ids), depth_range);
                map.touch(bx);
            });
        };
        for i in occluders(view, &visible) {
            drawn[i] = true;
            draw(&visible[i], &mut z, &mut map);
        }
        // Groups nearest first (ties by index: the order is deterministic,
        // though the frame does not depend on it).
        let mut start = 0u32;
        let mut groups: Vec<(f32, u32, u32, u32)> = runs
            .iter()
            .map(|&(g, end)| {
                let gr = &self.groups[g as usize];
                let run = (view.nearest_depth(gr.center, gr.half), g, start, end);
                start = end;
                run
            })
            .collect();
        groups.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (_, g, start, end) in groups {
            let gr = &self.groups[g as usize];
            if map.hides_box_live(view, gr.center, gr.half, &z) {
                continue;
            }
            for k in start as usize..end as usize {
                let cl = &visible[k];
                if drawn[k] || map.hides_box_live(view, cl.center, cl.half, &z) {
                    continue;
                }
                draw(cl, &mut z, &mut map);
            }
        }
        (z, ids)
    }

    /// Whether this mesh is large enough, and the options allow, to cull
    /// clusters hidden behind others.
    fn occludes(&self) -> bool {
        self.options.occlusion_culling && self.clusters.len() >= OCCLUSION_MIN_CLUSTERS
    }

    /// `clusters` drawn over the whole image on this thread: the z-buffer
    /// and the triangle index of each pixel.
    fn draw(
        &self,
        view: &View,
        clusters: &[Cluster],
        occlusion: Option<&Occlusion>,
    ) -> (Vec<f32>, Vec<u32>) {
        let (w, h) = (view.camera.width, view.camera.height);
        let mut z = vec![0.0f32; (w * h) as usize];
        let mut ids = vec![0u32; (w * h) as usize];
        let rect = Rect {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        };
        let depth_range = view.depth_range();
        self.screen_triangles(view, clusters, occlusion, |s, t, plane, bx| {
            raster_triangle(s, plane, t + 1, rect, bx, (&mut z, &mut ids), depth_range);
        });
        (z, ids)
    }

    /// Pass 2 binned into tiles, tiles over the rayon pool.
    #[cfg(feature = "rayon")]
    fn visibility_tiled(&self, view: &View) -> (Vec<f32>, Vec<u32>) {
        use rayon::prelude::*;
        let (w, h) = (view.camera.width, view.camera.height);
        let ts = self.options.tile_size.max(8);
        let (tx, ty) = (w.div_ceil(ts), h.div_ceil(ts));
        let (visible, occlusion) = self.cull(view);
        // Setup in parallel over runs of clusters, concatenated in order.
        let per = visible
            .len()
            .div_ceil(rayon::current_num_threads() * 4)
            .max(1);
        let parts: Vec<Vec<ScreenTriangle>> = visible
            .par_chunks(per)
            .map(|cls| {
                let mut out = Vec::new();
                self.screen_triangles(view, cls, occlusion.as_ref(), |s, t, plane, bx| {
                    if occlusion.as_ref().is_some_and(|o| o.tiles_hide(plane, bx)) {
                        return;
                    }
                    out.push((*s, t, *plane, bx));
                });
                out
            })
            .collect();
        let tris: Vec<ScreenTriangle> = parts.into_iter().flatten().collect();
        let mut bins: Vec<Vec<u32>> = vec![Vec::new(); (tx * ty) as usize];
        for (k, (_, _, _, (x0, y0, x1, y1))) in tris.iter().enumerate() {
            for by in y0 / ts..=y1 / ts {
                for bx in x0 / ts..=x1 / ts {
                    bins[(by * tx + bx) as usize].push(k as u32);
                }
            }
        }
        let depth_range = view.depth_range();
        let tiles: Vec<(Rect, Vec<f32>, Vec<u32>)> = bins
            .par_iter()
            .enumerate()
            .map(|(b, bin)| {
                let (bx, by) = (b as u32 % tx, b as u32 / tx);
                let rect = Rect {
                    x0: bx * ts,
                    y0: by * ts,
                    x1: ((bx + 1) * ts).min(w),
                    y1: ((by + 1) * ts).min(h),
                };
                let n = ((rect.x1 - rect.x0) * (rect.y1 - rect.y0)) as usize;
                let (mut z, mut ids) = (vec![0.0f32; n], vec![0u32; n]);
                for &k in bin {
                    let (s, t, plane, bx) = &tris[k as usize];
                    if let Some(bx) = rect.clip(*bx) {
                        raster_triangle(s, plane, t + 1, rect, bx, (&mut z, &mut ids), depth_range);
                    }
                }
                (rect, z, ids)
            })
            .collect();
        let mut z = vec![0.0f32; (w * h) as usize];
        let mut ids = vec![0u32; (w * h) as usize];
        for (rect, tz, tid) in tiles {
            let tw = (rect.x1 - rect.x0) as usize;
            for (row, y) in (rect.y0..rect.y1).enumerate() {
                let at = (y * w + rect.x0) as usize;
                z[at..at + tw].copy_from_slice(&tz[row * tw..(row + 1) * tw]);
                ids[at..at + tw].copy_from_slice(&tid[row * tw..(row + 1) * tw]);
            }
        }
        (z, ids)
    }

    /// Pass 3: the visibility buffer to the images asked for.
    fn resolve(&self, view: &View, z: &[f32], ids: &[u32], outputs: Outputs) -> Frame {
        let cam = &view.camera;
        let depth = if outputs.depth {
            z.iter()
                .map(|&iz| if iz > 0.0 { 1.0 / iz } else { 0.0 })
                .collect()
        } else {
            Vec::new()
        };
        let semantic = if outputs.semantic {
            ids.iter()
                .map(|&id| {
                    if id == 0 {
                        0
                    } else {
                        let (mesh, t, _) = self.source((id - 1) as usize);
                        mesh.triangle_instances[t].get()
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        let rgb = if outputs.rgb {
            self.resolve_rgb(view, ids)
        } else {
            Vec::new()
        };
        Frame {
            width: cam.width,
            height: cam.height,
            rgb,
            depth,
            semantic,
        }
    }
}

impl Rasterizer<'_> {
    /// The colour of every covered pixel: the shaded vertex colours at the
    /// pixel's barycentric coordinates, times the triangle's texture where
    /// it has a material.
    ///
    /// Barycentrics along the pixel ray d are u = d·A / d·D and
    /// v = d·B / d·D with vectors of the triangle alone (exact and
    /// perspective-correct, clipped or not); they, the shaded corner colours
    /// and the corner texture coordinates are cached while a run of pixels
    /// shows the same triangle. A texture's level of detail comes from the
    /// coordinates at the rays one pixel right and one pixel down, as a
    /// GPU's derivatives do.
    fn resolve_rgb(&self, view: &View, ids: &[u32]) -> Vec<[u8; 3]> {
        let cam = &view.camera;
        let mut rgb = vec![[0u8; 3]; ids.len()];
        let w = cam.width as usize;
        let mut cached = 0u32;
        let mut tri_vecs = ([0.0f32; 3], [0.0f32; 3], [0.0f32; 3]);
        let mut base = [0.0f32; 3];
        let mut du = [0.0f32; 3];
        let mut dv = [0.0f32; 3];
        let mut texture: Option<TexturedCorners<'_>> = None;
        let (step_x, step_y) = (1.0 / cam.fx, -1.0 / cam.fy);
        for (y, (id_row, rgb_row)) in ids.chunks(w).zip(rgb.chunks_mut(w)).enumerate() {
            let dy = -(y as f32 + 0.5 - cam.cy) / cam.fy;
            for (x, (&id, out)) in id_row.iter().zip(rgb_row.iter_mut()).enumerate() {
                if id == 0 {
                    continue;
                }
                if id != cached {
                    let (mesh, t, shade) = self.source((id - 1) as usize);
                    let tri = mesh.triangles[t];
                    tri_vecs = barycentric_vectors(tri.map(|v| {
                        let p = mesh.positions[v as usize];
                        view.to_camera([p.x, p.y, p.z])
                    }));
                    let col = tri.map(|v| mesh.colors[v as usize].map(|c| c as f32 * shade));
                    for k in 0..3 {
                        base[k] = col[0][k];
                        du[k] = col[1][k] - col[0][k];
                        dv[k] = col[2][k] - col[0][k];
                    }
                    texture = TexturedCorners::of(mesh, t);
                    cached = id;
                }
                let d = [(x as f32 + 0.5 - cam.cx) / cam.fx, dy, -1.0];
                let (u, v) = barycentrics(&tri_vecs, d);
                let (uc, vc) = (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0 - u.clamp(0.0, 1.0)));
                let tex = match &texture {
                    None => [1.0; 4],
                    Some(tc) => {
                        // The neighbours' rays differ from this one in one
                        // component: their dot products are this one's plus
                        // a step.
                        let (va, vb, vd) = &tri_vecs;
                        let (da, db, dd) = (dot(d, *va), dot(d, *vb), dot(d, *vd));
                        let near = |k: usize, s: f32| {
                            let den = dd + s * vd[k];
                            if den.abs() > 1e-30 {
                                let r = 1.0 / den;
                                ((da + s * va[k]) * r, (db + s * vb[k]) * r)
                            } else {
                                (0.0, 0.0)
                            }
                        };
                        tc.sample((uc, vc), (u, v), near(0, step_x), near(1, step_y))
                    }
                };
                let ch = |k: usize| {
                    ((base[k] + uc * du[k] + vc * dv[k]) * tex[k]).clamp(0.0, 255.0) as u8
                };
                *out = [ch(0), ch(1), ch(2)];
            }
        }
        rgb
    }
}

/// The barycentric coordinates `(u, v)` of the ray `d`'s hit (unclamped;
/// `(0, 0)` for a ray parallel to the triangle).
#[inline]
fn barycentrics((va, vb, vd): &([f32; 3], [f32; 3], [f32; 3]), d: [f32; 3]) -> (f32, f32) {
    let den = dot(d, *vd);
    if den.abs() > 1e-30 {
        let r = 1.0 / den;
        (dot(d, *va) * r, dot(d, *vb) * r)
    } else {
        (0.0, 0.0)
    }
}

/// A textured triangle's material and its corners' transformed texture
/// coordinates.
struct TexturedCorners<'m> {
    material: &'m Material,
    uv: [[f32; 2]; 3],
    size: [f32; 2],
}

impl<'m> TexturedCorners<'m> {
    fn of(mesh: &'m TriMesh, t: usize) -> Option<TexturedCorners<'m>> {
        let material = mesh.material_of(t)?;
        let uvs = mesh.uvs.as_ref()?;
        let uv = mesh.triangles[t].map(|v| material.transform.apply(uvs[v as usize]));
        let tex = &material.texture;
        Some(TexturedCorners {
            material,
            uv,
            size: [tex.width() as f32, tex.height() as f32],
        })
    }

    #[inline]
    fn at(&self, (u, v): (f32, f32)) -> [f32; 2] {
        let c = &self.uv;
        [0, 1].map(|k| c[0][k] + u * (c[1][k] - c[0][k]) + v * (c[2][k] - c[0][k]))
    }

    /// The texture at the clamped barycentrics `here`, its level of detail
    /// from the unclamped ones at this pixel and its right and lower
    /// neighbours.
    #[inline]
    fn sample(
        &self,
        here: (f32, f32),
        raw: (f32, f32),
        right: (f32, f32),
        down: (f32, f32),
    ) -> [f32; 4] {
        let (p, r, d) = (self.at(raw), self.at(right), self.at(down));
        let dx = [(r[0] - p[0]) * self.size[0], (r[1] - p[1]) * self.size[1]];
        let dy = [(d[0] - p[0]) * self.size[0], (d[1] - p[1]) * self.size[1]];
        let rho2 = (dx[0] * dx[0] + dx[1] * dx[1]).max(dy[0] * dy[0] + dy[1] * dy[1]);
        // log2(sqrt(rho2)); magnification (rho < 1) reads the full image.
        let lod = if rho2 > 1.0 {
            0.5 * homeseek_geometry::texture::fast_log2(rho2)
        } else {
            0.0
        };
        let m = self.material;
        m.texture.sample(self.at(here), lod, m.wrap)
    }
}

/// Meshes with at least this many clusters (64 triangles each) are culled
/// by occlusion; smaller ones draw every cluster in the frustum, which is
/// cheaper than building the occluders.
pub const OCCLUSION_MIN_CLUSTERS: usize = 1024;

/// How many visible clusters, the largest on screen, make the occluders.
const OCCLUDER_CLUSTERS: usize = 128;

/// Triangles whose pixel box has at most this many pixels are tested
/// against the z-buffer itself, larger ones against the tiles.
const SMALL_BOX: u32 = 16;

/// Side in pixels of the occlusion tiles.
const OCCLUSION_TILE: u32 = 8;

/// A conservative occlusion map: per screen tile, the farthest `1/depth`
/// of a z-buffer that never exceeds the frame's (it holds part of the
/// frame's triangles). A cluster whose nearest point is farther than the
/// map everywhere under it is behind what will be drawn at every pixel it
/// could cover: none of its triangles can win a pixel (not even a tie), so
/// skipping it changes no bit of the frame.
///
/// Two ways to fill it: [`Occlusion::build`] draws the clusters largest on
/// screen first (the tiled pass, whose triangles are set up in parallel),
/// and the single-threaded pass keeps it live over its own z-buffer,
/// tiles marked by [`Occlusion::touch`] recomputed when next read.
struct Occlusion {
    width: u32,
    height: u32,
    tiles_x: u32,
    tiles_y: u32,
    /// Per tile, the smallest `1/depth` of its pixels (0 where nothing).
    min: Vec<f32>,
    /// Tiles written since their `min` was computed.
    dirty: Vec<bool>,
}

/// The indices, in order, of the [`OCCLUDER_CLUSTERS`] clusters of
/// `visible` largest on screen (the box's squared radius over its squared
/// distance): the clusters that hide the most.
fn occluders(view: &View, visible: &[Cluster]) -> Vec<usize> {
    let mut near: Vec<(f32, usize)> = visible
        .iter()
        .enumerate()
        .map(|(i, cl)| {
            let c = view.to_camera(cl.center);
            let d2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
            let r2 = cl.half[0] * cl.half[0] + cl.half[1] * cl.half[1] + cl.half[2] * cl.half[2];
            (-(r2 / d2.max(1e-6)), i)
        })
        .collect();
    if near.len() > OCCLUDER_CLUSTERS {
        near.select_nth_unstable_by(OCCLUDER_CLUSTERS, |a, b| {
            a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
        });
        near.truncate(OCCLUDER_CLUSTERS);
    }
    let mut out: Vec<usize> = near.into_iter().map(|(_, i)| i).collect();
    out.sort_unstable();
    out
}

impl Occlusion {
    /// A map of an empty `width` x `height` z-buffer: it hides nothing.
    fn empty(width: u32, height: u32) -> Occlusion {
        let (tiles_x, tiles_y) = (
            width.div_ceil(OCCLUSION_TILE),
            height.div_ceil(OCCLUSION_TILE),
        );
        let n = (tiles_x * tiles_y) as usize;
        Occlusion {
            width,
            height,
            tiles_x,
            tiles_y,
            min: vec![0.0; n],
            dirty: vec![false; n],
        }
    }

    /// The map from `visible`, the clusters in the frustum.
    #[cfg(feature = "rayon")]
    fn build(raster: &Rasterizer<'_>, view: &View, visible: &[Cluster]) -> Option<Occlusion> {
        if !raster.occludes() {
            return None;
        }
        let occluders: Vec<Cluster> = occluders(view, visible)
            .into_iter()
            .map(|i| visible[i])
            .collect();
        let (z, _) = raster.draw(view, &occluders, None);
        let mut map = Occlusion::empty(view.camera.width, view.camera.height);
        for t in 0..map.min.len() {
            map.min[t] = map.tile_min(t, &z);
        }
        Some(map)
    }

    /// The smallest `1/depth` of tile `t`'s pixels in `z`.
    fn tile_min(&self, t: usize, z: &[f32]) -> f32 {
        let (tx, ty) = (t as u32 % self.tiles_x, t as u32 / self.tiles_x);
        let (x0, y0) = (tx * OCCLUSION_TILE, ty * OCCLUSION_TILE);
        let x1 = (x0 + OCCLUSION_TILE).min(self.width);
        let y1 = (y0 + OCCLUSION_TILE).min(self.height);
        let mut m = f32::INFINITY;
        for y in y0..y1 {
            let row = &z[(y * self.width + x0) as usize..(y * self.width + x1) as usize];
            m = row.iter().fold(m, |m, &v| m.min(v));
        }
        m
    }

    /// Marks the tiles under the inclusive pixel box `(x0, y0, x1, y1)` as
    /// written.
    #[inline]
    fn touch(&mut self, (x0, y0, x1, y1): PixelBox) {
        for ty in y0 / OCCLUSION_TILE..=y1 / OCCLUSION_TILE {
            for tx in x0 / OCCLUSION_TILE..=x1 / OCCLUSION_TILE {
                self.dirty[(ty * self.tiles_x + tx) as usize] = true;
            }
        }
    }

    /// True when every pixel centre of `bx` already holds a nearer surface
    /// in `z` than the triangle of `plane` can have there (so it could win
    /// no pixel, not even a tie). Small boxes read `z`; larger ones the
    /// tiles' minima ([`Occlusion::tiles_hide`]).
    #[inline]
    fn hides_triangle(&self, plane: &DepthPlane, bx: PixelBox, z: &[f32]) -> bool {
        let (x0, y0, x1, y1) = bx;
        if (x1 - x0 + 1) * (y1 - y0 + 1) > SMALL_BOX {
            return self.tiles_hide(plane, bx);
        }
        let iz_max = plane.max_over(bx);
        (y0..=y1).all(|y| {
            let row = (y * self.width) as usize;
            z[row + x0 as usize..=row + x1 as usize]
                .iter()
                .all(|&v| v > iz_max)
        })
    }

    /// [`Occlusion::hides_triangle`] by the tiles alone. Their minima may
    /// be stale: the z-buffer only grows, so a stale minimum is still a
    /// lower bound.
    #[inline]
    fn tiles_hide(&self, plane: &DepthPlane, bx: PixelBox) -> bool {
        let iz_max = plane.max_over(bx);
        let (x0, y0, x1, y1) = bx;
        let (tx0, tx1) = (x0 / OCCLUSION_TILE, x1 / OCCLUSION_TILE);
        (y0 / OCCLUSION_TILE..=y1 / OCCLUSION_TILE)
            .all(|ty| (tx0..=tx1).all(|tx| self.min[(ty * self.tiles_x + tx) as usize] > iz_max))
    }

    /// True when every pixel the cluster could cover already has a nearer
    /// surface in the map.
    fn hides(&self, view: &View, cl: &Cluster) -> bool {
        self.hides_box(view, cl.center, cl.half)
    }

    /// The tiles under a box's projection, or `None` when the box reaches
    /// the near plane; an empty range when it covers no pixel centre.
    fn tiles_under(
        &self,
        view: &View,
        center: [f32; 3],
        half: [f32; 3],
    ) -> Option<(f32, [u32; 4])> {
        let (iz_max, [x0, y0, x1, y1]) = view.cluster_screen(center, half)?;
        if x0 > x1 || y0 > y1 {
            return Some((iz_max, [1, 1, 0, 0]));
        }
        let t = i64::from(OCCLUSION_TILE);
        Some((
            iz_max,
            [
                (x0 / t) as u32,
                (y0 / t) as u32,
                ((x1 / t) as u32).min(self.tiles_x - 1),
                ((y1 / t) as u32).min(self.tiles_y - 1),
            ],
        ))
    }

    /// [`Occlusion::hides`] for any box: a group's hides every cluster in it.
    fn hides_box(&self, view: &View, center: [f32; 3], half: [f32; 3]) -> bool {
        let Some((iz_max, [tx0, ty0, tx1, ty1])) = self.tiles_under(view, center, half) else {
            return false;
        };
        (ty0..=ty1)
            .all(|ty| (tx0..=tx1).all(|tx| self.min[(ty * self.tiles_x + tx) as usize] > iz_max))
    }

    /// [`Occlusion::hides_box`] on the map of `z`, the z-buffer being
    /// drawn: tiles written since they were last read are recomputed first.
    fn hides_box_live(&mut self, view: &View, center: [f32; 3], half: [f32; 3], z: &[f32]) -> bool {
        let Some((iz_max, [tx0, ty0, tx1, ty1])) = self.tiles_under(view, center, half) else {
            return false;
        };
        for ty in ty0..=ty1 {
            for tx in tx0..=tx1 {
                let t = (ty * self.tiles_x + tx) as usize;
                if self.dirty[t] {
                    self.min[t] = self.tile_min(t, z);
                    self.dirty[t] = false;
                }
                if self.min[t] <= iz_max {
                    return false;
                }
            }
        }
        true
    }
}

impl Renderer for Rasterizer<'_> {
    fn render_cameras(
        &self,
        cameras: &[Camera],
        outputs: Outputs,
    ) -> Result<Vec<Frame>, RenderError> {
        Ok(self.render_batch(cameras, outputs))
    }
}

fn cluster_of(mesh: &TriMesh, tris: &[u32], start: usize, end: usize) -> Cluster {
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for &t in tris {
        for v in mesh.triangles[t as usize] {
            let p = mesh.positions[v as usize];
            for (k, c) in [p.x, p.y, p.z].into_iter().enumerate() {
                lo[k] = lo[k].min(c);
                hi[k] = hi[k].max(c);
            }
        }
    }
    Cluster {
        center: [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k])),
        half: [0, 1, 2].map(|k| 0.5 * (hi[k] - lo[k])),
        start: start as u32,
        end: end as u32,
        vertices: (0, 0),
        lods: (0, 0),
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use homeseek_geometry::Point3;
    use homeseek_geometry::procgen::{HomeParams, generate_home};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
        /// A group's box test never rejects a cluster its own test keeps,
        /// so skipping rejected groups changes nothing.
        #[test]
        fn a_group_keeps_every_visible_cluster(
            seed in 0u64..3,
            (x, y, z) in (-2.0f32..14.0, 0.1f32..2.6, -2.0f32..14.0),
            (yaw, pitch) in (-3.2f32..3.2, -1.5f32..1.5),
        ) {
            let scene = generate_home(&HomeParams::default(), seed).unwrap();
            let raster = Rasterizer::new(&scene.mesh);
            let cam = Camera::from_agent(64, 48, 79.0, Point3::new(x, 0.0, z), yaw, pitch, y).unwrap();
            let view = View::new(&cam);
            prop_assert!(raster.groups.len() > 1);
            for g in &raster.groups {
                if view.box_visible(g.center, g.half) {
                    continue;
                }
                for cl in &raster.clusters[g.first as usize..g.last as usize] {
                    prop_assert!(!view.box_visible(cl.center, cl.half));
                }
            }
            let (visible, _) = raster.visible_clusters(&view);
            let each = raster.clusters.iter().filter(|cl| view.box_visible(cl.center, cl.half)).count();
            prop_assert_eq!(visible.len(), each);
        }
    }

    /// Every vertex in view that a chosen level moves (to its cell's mean)
    /// moves at most the tolerance on screen, and the levels are used.
    #[test]
    fn a_chosen_level_moves_no_vertex_in_view_beyond_the_tolerance() {
        use rand_core::{Rng, SeedableRng};
        let scene = generate_home(&HomeParams::default(), 2).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2);
        // Detail that the grids merge: a finely cut, slightly rough ball
        // of 0.3 m beside the middle of every room.
        let mut mesh = scene.mesh.clone();
        for room in &scene.rooms {
            let c = room.aabb.center();
            let (rings, segments) = (48u32, 96u32);
            let first = mesh.num_vertices() as u32;
            for i in 0..=rings {
                let theta = core::f32::consts::PI * i as f32 / rings as f32;
                for j in 0..segments {
                    let phi = core::f32::consts::TAU * j as f32 / segments as f32;
                    let r = 0.3 + 0.004 * (rng.next_u32() as f32 / u32::MAX as f32 - 0.5);
                    let p = Point3::new(
                        c.x + 1.0 + r * libm::sinf(theta) * libm::cosf(phi),
                        0.6 + r * libm::cosf(theta),
                        c.z + r * libm::sinf(theta) * libm::sinf(phi),
                    );
                    mesh.push_vertex(p, [200, 120, 60, 255]);
                }
            }
            for i in 0..rings {
                for j in 0..segments {
                    let at = |i: u32, j: u32| first + i * segments + j % segments;
                    let (a, b, c2, d) = (at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1));
                    mesh.push_triangle([a, c2, b], homeseek_geometry::InstanceId::NONE);
                    mesh.push_triangle([b, c2, d], homeseek_geometry::InstanceId::NONE);
                }
            }
        }
        let mut grids = alloc::collections::BTreeMap::new();
        let (mut checked, mut levels_used) = (0usize, alloc::collections::BTreeSet::new());
        let mut worst = 0.0f32;
        for tolerance in [0.5f32, 1.0, 3.0] {
            let raster = Rasterizer::with_options(
                &mesh,
                RasterOptions {
                    level_of_detail: Some(LevelOfDetail {
                        max_error_px: tolerance,
                    }),
                    ..RasterOptions::default()
                },
            );
            for _ in 0..12 {
                let mut unit = || rng.next_u32() as f32 / u32::MAX as f32;
                let room =
                    &scene.rooms[(unit() * scene.rooms.len() as f32) as usize % scene.rooms.len()];
                let c = room.aabb.center();
                let (w, h) = [(128, 128), (96, 64), (320, 240)][(unit() * 3.0) as usize % 3];
                let yaw = unit() * 6.4 - 3.2;
                let tilt = unit() * 2.0 - 1.0;
                let cam =
                    Camera::from_agent(w, h, 79.0, Point3::new(c.x, 0.0, c.z), yaw, tilt, 1.2)
                        .unwrap();
                let view = View::new(&cam);
                let (visible, _) = raster.visible_clusters(&view);
                for cl in &visible {
                    let Some((_, level)) = raster.level(&view, cl) else {
                        continue;
                    };
                    let side = raster.lod.as_ref().unwrap().levels
                        [cl.lods.0 as usize..cl.lods.1 as usize]
                        .iter()
                        .find(|l| core::ptr::eq(&l.cluster, level))
                        .unwrap()
                        .side;
                    levels_used.insert(side.to_bits());
                    let grid = grids
                        .entry(side.to_bits())
                        .or_insert_with(|| lod::Grid::new(&mesh, side));
                    let corners = raster.order[cl.start as usize..cl.end as usize]
                        .iter()
                        .flat_map(|&t| mesh.triangles[t as usize]);
                    for v in corners {
                        let p = mesh.positions[v as usize];
                        let a = view.to_camera([p.x, p.y, p.z]);
                        let s = view.project(a);
                        let in_view = -a[2] >= cam.near
                            && (0.0..=w as f32).contains(&s[0])
                            && (0.0..=h as f32).contains(&s[1]);
                        if !in_view {
                            continue;
                        }
                        let b = view
                            .project(view.to_camera(grid.mean[grid.cell_of[v as usize] as usize]));
                        let moved = (s[0] - b[0]).abs().max((s[1] - b[1]).abs());
                        assert!(
                            moved <= tolerance * 1.001 + 1e-3,
                            "{moved} px at {tolerance}"
                        );
                        worst = worst.max(moved / tolerance);
                        checked += 1;
                    }
                }
            }
        }
        // The bound is not slack beyond reason: some vertex comes near it.
        assert!(
            worst > 0.3,
            "the farthest move was {worst} of the tolerance"
        );
        assert!(checked > 10_000, "only {checked} vertices checked");
        assert!(levels_used.len() >= 3, "levels used: {}", levels_used.len());
    }
}
