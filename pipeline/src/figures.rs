//! PNG figures without a plotting stack: bars and top-down maps with
//! trajectories. No text is drawn; the Markdown beside each figure carries
//! the labels.

use std::path::Path;

use anyhow::Result;
use homeseek_experiment::Method;
use homeseek_tasks::TopDownMap;

use crate::render::write_png;

/// A method's colour in every figure.
pub fn colour(m: Method) -> [u8; 3] {
    match m {
        Method::IlShortestPath => [214, 39, 40],
        Method::IlExplorer => [31, 119, 180],
        Method::ShortestPathDemonstrator => [255, 127, 14],
        Method::ExplorerDemonstrator => [44, 160, 44],
    }
}

/// An RGB canvas.
pub struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(w: usize, h: usize) -> Self {
        Canvas {
            w,
            h,
            px: vec![255; w * h * 3],
        }
    }

    /// Fills `[x0, x1) × [y0, y1)`, clipped to the canvas.
    pub fn rect(&mut self, x0: usize, y0: usize, x1: usize, y1: usize, c: [u8; 3]) {
        for y in y0.min(self.h)..y1.min(self.h) {
            for x in x0.min(self.w)..x1.min(self.w) {
                self.px[(y * self.w + x) * 3..][..3].copy_from_slice(&c);
            }
        }
    }

    /// A line `width` pixels wide from `a` to `b` (pixel coordinates).
    pub fn line(&mut self, a: [f32; 2], b: [f32; 2], width: usize, c: [u8; 3]) {
        let n = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).max(1);
        for k in 0..=n {
            let t = k as f32 / n as f32;
            let (x, y) = (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t);
            if x < 0.0 || y < 0.0 {
                continue;
            }
            let (x, y) = (x as usize, y as usize);
            let r = width / 2;
            self.rect(
                x.saturating_sub(r),
                y.saturating_sub(r),
                x + width - r,
                y + width - r,
                c,
            );
        }
    }

    /// Grouped bars: `groups[g][k]` in [0, 1] (k: the colour `colors[k]`),
    /// over a bottom axis.
    pub fn bars_with(&mut self, groups: &[Vec<f64>], colors: &[[u8; 3]]) {
        let (w, h) = (self.w, self.h);
        let (left, bottom, top) = (20, h - 20, 10);
        self.rect(left, bottom, w - 10, bottom + 2, [0, 0, 0]);
        let gw = (w - left - 10) / groups.len().max(1);
        for (g, vals) in groups.iter().enumerate() {
            let bw = (gw * 8 / 10) / vals.len().max(1);
            for (k, v) in vals.iter().enumerate() {
                let x0 = left + g * gw + gw / 10 + k * bw;
                let hpx = ((bottom - top) as f64 * v.clamp(0.0, 1.0)) as usize;
                self.rect(
                    x0,
                    bottom - hpx,
                    x0 + bw.saturating_sub(1),
                    bottom,
                    colors[k % colors.len()],
                );
            }
        }
    }

    /// Grouped bars in the methods' colours ([`colour`]).
    pub fn bars(&mut self, groups: &[Vec<f64>]) {
        self.bars_with(groups, &Method::ALL.map(colour));
    }

    /// Writes the canvas as an 8-bit RGB PNG.
    pub fn save(&self, path: &Path) -> Result<()> {
        write_png(
            path,
            self.w as u32,
            self.h as u32,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            &self.px,
        )
    }
}

/// A top-down map (navigable cells light grey) with paths drawn over it in
/// the given colours (the first widest, under the others), the start as a black square and the goals as gold
/// squares. Positions are world `[x, y, z]`; `scale` pixels per map cell.
pub fn top_down_figure(
    map: &TopDownMap,
    scale: usize,
    paths: &[(&[[f32; 3]], [u8; 3])],
    start: [f32; 3],
    goals: &[[f32; 3]],
) -> Canvas {
    let [cols, rows] = map.size;
    let mut c = Canvas::new(cols * scale, rows * scale);
    for r in 0..rows {
        for q in 0..cols {
            if map.navigable[r * cols + q] {
                c.rect(
                    q * scale,
                    r * scale,
                    (q + 1) * scale,
                    (r + 1) * scale,
                    [225, 225, 225],
                );
            }
        }
    }
    let to_px = |p: &[f32; 3]| {
        [
            (p[0] - map.origin[0]) / map.cell * scale as f32,
            (p[2] - map.origin[1]) / map.cell * scale as f32,
        ]
    };
    // The first path is drawn widest, so that later paths over the same
    // corridor leave it visible at the sides.
    for (k, (path, color)) in paths.iter().enumerate() {
        let width = if k == 0 { 5 } else { 2 };
        for w in path.windows(2) {
            c.line(to_px(&w[0]), to_px(&w[1]), width, *color);
        }
    }
    let mut mark = |p: &[f32; 3], color: [u8; 3]| {
        let [x, y] = to_px(p);
        if x >= 0.0 && y >= 0.0 {
            let (x, y) = (x as usize, y as usize);
            c.rect(
                x.saturating_sub(4),
                y.saturating_sub(4),
                x + 5,
                y + 5,
                color,
            );
        }
    };
    for g in goals {
        mark(g, [230, 180, 0]);
    }
    mark(&start, [0, 0, 0]);
    c
}
