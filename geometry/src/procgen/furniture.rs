//! Furniture and small objects, built from primitives so that each category
//! has its own shape and colour palette (an RGB camera can tell them apart).
//!
//! Every builder works in the local frame of [`super::shapes`]: footprint
//! `w × d` centred on the origin, floor at `y = 0`, front toward `+Z`.

use alloc::vec::Vec;

use super::sampler::Sampler;
use super::shapes::{Parts, jitter};
use crate::category::ObjectCategory;
use crate::mesh::Rgba;
use rand_core::Rng;

/// A built object before placement.
pub(crate) struct Item {
    pub(crate) category: ObjectCategory,
    pub(crate) parts: Parts,
    /// Footprint width (local x) and depth (local z), and height.
    pub(crate) w: f32,
    pub(crate) d: f32,
    pub(crate) h: f32,
    /// Placement surfaces in the local frame: `[x0, z0, x1, z1, y]`.
    pub(crate) surfaces: Vec<[f32; 5]>,
    pub(crate) pickable: bool,
}

const WOOD: [Rgba; 5] = [
    [139, 94, 60, 255],
    [160, 120, 80, 255],
    [101, 67, 33, 255],
    [193, 154, 107, 255],
    [80, 55, 40, 255],
];
const FABRIC: [Rgba; 5] = [
    [70, 90, 140, 255],
    [120, 60, 60, 255],
    [90, 110, 80, 255],
    [150, 150, 150, 255],
    [60, 60, 70, 255],
];
const VIVID: [Rgba; 6] = [
    [200, 80, 60, 255],
    [230, 180, 60, 255],
    [80, 140, 200, 255],
    [120, 180, 120, 255],
    [170, 90, 170, 255],
    [240, 120, 160, 255],
];
const CERAMIC: Rgba = [240, 240, 235, 255];
const METAL: Rgba = [165, 165, 175, 255];
const DARK: Rgba = [25, 25, 30, 255];

fn color<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, palette: &[Rgba]) -> Rgba {
    let c = *s.pick(palette);
    jitter(c, 12, s.unit())
}

fn item(category: ObjectCategory, parts: Parts, w: f32, d: f32, h: f32) -> Item {
    Item {
        category,
        parts,
        w,
        d,
        h,
        surfaces: Vec::new(),
        pickable: false,
    }
}

fn top_surface(w: f32, d: f32, y: f32, inset: f32) -> [f32; 5] {
    [
        -w * 0.5 + inset,
        -d * 0.5 + inset,
        w * 0.5 - inset,
        d * 0.5 - inset,
        y,
    ]
}

/// Four square legs under a `w × d` top, from the floor to `y`.
fn legs(p: &mut Parts, w: f32, d: f32, y: f32, t: f32, c: Rgba) {
    for sx in [-1.0, 1.0] {
        for sz in [-1.0, 1.0] {
            p.block(
                sx * (w * 0.5 - t * 0.5),
                sz * (d * 0.5 - t * 0.5),
                t,
                t,
                0.0,
                y,
                c,
            );
        }
    }
}

pub(crate) fn table<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, w: f32, d: f32, h: f32) -> Item {
    let c = color(s, &WOOD);
    let mut p = Parts::new();
    p.block(0.0, 0.0, w, d, h - 0.04, h, c);
    legs(
        &mut p,
        w - 0.06,
        d - 0.06,
        h - 0.04,
        0.05,
        jitter(c, 20, 0.2),
    );
    let mut it = item(ObjectCategory::Table, p, w, d, h);
    it.surfaces.push(top_surface(w, d, h, 0.03));
    it
}

pub(crate) fn chair<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, d, h) = (s.range(0.42, 0.5), s.range(0.45, 0.52), s.range(0.85, 0.95));
    let c = color(s, &WOOD);
    let seat = 0.46;
    let mut p = Parts::new();
    p.block(0.0, 0.0, w, d, seat - 0.05, seat, c);
    legs(&mut p, w, d, seat - 0.05, 0.04, c);
    p.block(0.0, -d * 0.5 + 0.025, w, 0.05, seat, h, jitter(c, 20, 0.8));
    item(ObjectCategory::Chair, p, w, d, h)
}

pub(crate) fn sofa<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, single: bool) -> Item {
    let w = if single {
        s.range(0.8, 0.95)
    } else {
        s.range(1.7, 2.3)
    };
    let (d, h, seat, arm) = (s.range(0.85, 0.95), s.range(0.8, 0.9), 0.44, 0.15);
    let c = color(s, &FABRIC);
    let mut p = Parts::new();
    p.block(0.0, 0.05, w - 2.0 * arm, d - 0.1, 0.1, seat, c);
    p.block(0.0, -d * 0.5 + 0.1, w, 0.2, 0.1, h, jitter(c, 15, 0.3));
    for sx in [-1.0, 1.0] {
        p.block(
            sx * (w * 0.5 - arm * 0.5),
            0.0,
            arm,
            d,
            0.1,
            0.62,
            jitter(c, 15, 0.7),
        );
    }
    p.block(0.0, 0.0, w - 0.04, d - 0.04, 0.0, 0.1, DARK);
    let cat = if single {
        ObjectCategory::Seating
    } else {
        ObjectCategory::Sofa
    };
    let mut it = item(cat, p, w, d, h);
    it.surfaces.push([
        -w * 0.5 + arm + 0.02,
        -d * 0.5 + 0.22,
        w * 0.5 - arm - 0.02,
        d * 0.5 - 0.02,
        seat,
    ]);
    it
}

pub(crate) fn bench<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, d, h) = (s.range(1.0, 1.4), s.range(0.36, 0.45), s.range(0.42, 0.48));
    let c = color(s, &WOOD);
    let mut p = Parts::new();
    p.block(0.0, 0.0, w, d, h - 0.06, h, c);
    p.block(-w * 0.5 + 0.06, 0.0, 0.06, d - 0.04, 0.0, h - 0.06, c);
    p.block(w * 0.5 - 0.06, 0.0, 0.06, d - 0.04, 0.0, h - 0.06, c);
    let mut it = item(ObjectCategory::Seating, p, w, d, h);
    it.surfaces.push(top_surface(w, d, h, 0.03));
    it
}

pub(crate) fn bed<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, double: bool) -> Item {
    let w = if double {
        s.range(1.4, 1.8)
    } else {
        s.range(0.9, 1.05)
    };
    let d = s.range(2.0, 2.15);
    let frame = color(s, &WOOD);
    let sheets = color(
        s,
        &[
            [245, 245, 245, 255],
            [180, 200, 230, 255],
            [230, 190, 190, 255],
            [200, 220, 190, 255],
        ],
    );
    let mut p = Parts::new();
    p.block(0.0, 0.0, w, d, 0.0, 0.3, frame);
    p.block(0.0, 0.0, w - 0.06, d - 0.06, 0.3, 0.55, sheets);
    p.block(0.0, -d * 0.5 + 0.03, w, 0.06, 0.0, 1.0, frame);
    let pillows = if double { 2 } else { 1 };
    let pw = (w - 0.2) / pillows as f32;
    for i in 0..pillows {
        let x = -w * 0.5 + 0.1 + pw * (i as f32 + 0.5);
        p.block(x, -d * 0.5 + 0.27, pw - 0.06, 0.35, 0.55, 0.67, CERAMIC);
    }
    let mut it = item(ObjectCategory::Bed, p, w, d, 1.0);
    it.surfaces.push([
        -w * 0.5 + 0.06,
        -d * 0.5 + 0.5,
        w * 0.5 - 0.06,
        d * 0.5 - 0.06,
        0.55,
    ]);
    it
}

fn drawers(p: &mut Parts, w: f32, d: f32, y0: f32, y1: f32, rows: u32, c: Rgba) {
    let dh = (y1 - y0) / rows as f32;
    for i in 0..rows {
        let y = y0 + dh * i as f32;
        p.block(
            0.0,
            d * 0.5 - 0.01,
            w - 0.06,
            0.02,
            y + 0.02,
            y + dh - 0.02,
            jitter(c, 18, 0.9),
        );
        p.block(
            0.0,
            d * 0.5 + 0.0,
            0.16,
            0.0001,
            y + dh * 0.5 - 0.015,
            y + dh * 0.5 + 0.015,
            METAL,
        );
    }
}

pub(crate) fn chest_of_drawers<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, d, h) = (s.range(0.8, 1.2), s.range(0.42, 0.5), s.range(0.8, 1.1));
    let c = color(s, &WOOD);
    let mut p = Parts::new();
    p.block(0.0, -0.01, w, d - 0.02, 0.0, h, c);
    drawers(&mut p, w, d, 0.06, h - 0.04, 4, c);
    let mut it = item(ObjectCategory::ChestOfDrawers, p, w, d, h);
    it.surfaces.push(top_surface(w, d, h, 0.03));
    it
}

pub(crate) fn cabinet<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, w: f32, d: f32, h: f32) -> Item {
    let c = color(
        s,
        &[
            [235, 235, 230, 255],
            [120, 90, 60, 255],
            [90, 100, 110, 255],
            [170, 140, 100, 255],
        ],
    );
    let mut p = Parts::new();
    p.block(0.0, -0.01, w, d - 0.02, 0.0, h, c);
    let doors = if w > 0.7 { 2 } else { 1 };
    let dw = w / doors as f32;
    for i in 0..doors {
        let x = -w * 0.5 + dw * (i as f32 + 0.5);
        p.block(
            x,
            d * 0.5 - 0.01,
            dw - 0.03,
            0.02,
            0.05,
            h - 0.03,
            jitter(c, 25, 0.1),
        );
        let hx = x + if i == 0 && doors == 2 {
            dw * 0.35
        } else {
            -dw * 0.35
        };
        p.block(
            hx,
            d * 0.5,
            0.02,
            0.0001,
            h * 0.5 - 0.08,
            h * 0.5 + 0.08,
            METAL,
        );
    }
    let mut it = item(ObjectCategory::Cabinet, p, w, d, h);
    if h <= 1.3 {
        it.surfaces.push(top_surface(w, d, h, 0.03));
    }
    it
}

pub(crate) fn counter<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, w: f32) -> Item {
    let (d, h) = (0.6, s.range(0.88, 0.92));
    let top = color(
        s,
        &[
            [200, 200, 200, 255],
            [60, 60, 60, 255],
            [230, 220, 200, 255],
            [150, 110, 80, 255],
        ],
    );
    let base = color(
        s,
        &[[250, 250, 250, 255], [120, 90, 60, 255], [70, 90, 110, 255]],
    );
    let mut p = Parts::new();
    p.block(0.0, -0.03, w, d - 0.06, 0.0, h - 0.04, base);
    p.block(0.0, 0.0, w, d, h - 0.04, h, top);
    let n = ((w / 0.6) as u32).max(1);
    drawers(&mut p, w, d - 0.06, 0.1, h - 0.1, 1, base);
    let _ = n;
    let mut it = item(ObjectCategory::Counter, p, w, d, h);
    it.surfaces.push(top_surface(w, d, h, 0.03));
    it
}

pub(crate) fn sink<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, kitchen: bool) -> Item {
    let (w, d) = if kitchen {
        (s.range(0.6, 0.8), 0.6)
    } else {
        (s.range(0.55, 0.85), s.range(0.45, 0.52))
    };
    let h = if kitchen { 0.9 } else { 0.85 };
    let base = color(
        s,
        &[[250, 250, 250, 255], [110, 80, 55, 255], [80, 90, 100, 255]],
    );
    let mut p = Parts::new();
    p.block(0.0, -0.02, w, d - 0.04, 0.0, h - 0.04, base);
    p.block(0.0, 0.0, w, d, h - 0.04, h, CERAMIC);
    // The basin: a dark-grey recess drawn just above the top.
    p.block(
        0.0,
        0.03,
        w - 0.16,
        d - 0.2,
        h,
        h + 0.005,
        [120, 125, 130, 255],
    );
    p.cylinder(0.0, -d * 0.5 + 0.07, 0.02, h, h + 0.25, 8, METAL);
    p.block(0.0, -d * 0.5 + 0.14, 0.03, 0.14, h + 0.22, h + 0.25, METAL);
    item(ObjectCategory::Sink, p, w, d, h + 0.25)
}

pub(crate) fn toilet<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, d, h) = (0.4, s.range(0.62, 0.7), s.range(0.75, 0.82));
    let _ = s.unit();
    let mut p = Parts::new();
    p.block(0.0, -d * 0.5 + 0.09, w, 0.18, 0.38, h, CERAMIC);
    p.block(0.0, 0.0, 0.24, d * 0.6, 0.0, 0.3, CERAMIC);
    p.cylinder(0.0, d * 0.5 - 0.2, 0.19, 0.22, 0.4, 14, CERAMIC);
    p.cylinder(0.0, d * 0.5 - 0.2, 0.2, 0.4, 0.42, 14, [225, 225, 225, 255]);
    item(ObjectCategory::Toilet, p, w, d, h)
}

pub(crate) fn bathtub<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, w: f32) -> Item {
    let (d, h, t) = (s.range(0.7, 0.8), s.range(0.5, 0.58), 0.07);
    let shell = color(s, &[[245, 245, 245, 255], [230, 235, 240, 255]]);
    let mut p = Parts::new();
    p.block(0.0, 0.0, w, d, 0.0, 0.08, shell);
    p.block(0.0, -d * 0.5 + t * 0.5, w, t, 0.08, h, shell);
    p.block(0.0, d * 0.5 - t * 0.5, w, t, 0.08, h, shell);
    p.block(-w * 0.5 + t * 0.5, 0.0, t, d - 2.0 * t, 0.08, h, shell);
    p.block(w * 0.5 - t * 0.5, 0.0, t, d - 2.0 * t, 0.08, h, shell);
    p.block(
        0.0,
        0.0,
        w - 2.0 * t,
        d - 2.0 * t,
        0.08,
        0.1,
        [150, 190, 210, 255],
    );
    p.cylinder(-w * 0.5 + 0.04, 0.0, 0.02, h, h + 0.15, 8, METAL);
    item(ObjectCategory::Bathtub, p, w, d, h + 0.15)
}

pub(crate) fn shower<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let w = s.range(0.85, 1.0);
    let (d, h) = (w, 2.0);
    let glass = [175, 215, 225, 255];
    let mut p = Parts::new();
    p.block(0.0, 0.0, w, d, 0.0, 0.06, CERAMIC);
    // Glass on the open front and one side; the room's walls close the rest.
    p.block(0.0, d * 0.5 - 0.01, w, 0.02, 0.06, h, glass);
    p.block(w * 0.5 - 0.01, 0.0, 0.02, d - 0.02, 0.06, h, glass);
    p.cylinder(0.0, -d * 0.5 + 0.05, 0.015, 1.5, 1.95, 8, METAL);
    p.cylinder(0.0, -d * 0.5 + 0.12, 0.07, 1.9, 1.93, 10, METAL);
    p.block(
        -w * 0.5 + 0.02,
        -d * 0.5 + 0.02,
        0.0001,
        0.0001,
        0.06,
        0.061,
        glass,
    );
    item(ObjectCategory::Shower, p, w, d, h)
}

pub(crate) fn towel<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, h) = (s.range(0.35, 0.6), s.range(0.5, 0.75));
    let c = color(
        s,
        &[
            [230, 230, 250, 255],
            [200, 60, 60, 255],
            [60, 120, 200, 255],
            [240, 200, 80, 255],
            [120, 200, 190, 255],
        ],
    );
    let mut p = Parts::new();
    p.cylinder(0.0, -0.01, 0.012, h - 0.03, h, 6, METAL);
    p.block(0.0, 0.0, w, 0.04, 0.0, h - 0.02, c);
    p.block(-w * 0.5 - 0.03, -0.015, 0.02, 0.01, h - 0.04, h, METAL);
    p.block(w * 0.5 + 0.03, -0.015, 0.02, 0.01, h - 0.04, h, METAL);
    item(ObjectCategory::Towel, p, w + 0.08, 0.04, h)
}

pub(crate) fn picture<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, h) = (s.range(0.4, 1.1), s.range(0.35, 0.8));
    let frame = color(
        s,
        &[
            [40, 30, 20, 255],
            [200, 180, 120, 255],
            [20, 20, 20, 255],
            [240, 240, 240, 255],
        ],
    );
    let mut p = Parts::new();
    p.block(0.0, -0.005, w, 0.03, 0.0, h, frame);
    let (a, b) = (color(s, &VIVID), color(s, &VIVID));
    p.block(-w * 0.2, 0.012, w * 0.5, 0.006, 0.06, h - 0.06, a);
    p.block(w * 0.25, 0.012, w * 0.4, 0.006, 0.06, h - 0.06, b);
    item(ObjectCategory::Picture, p, w, 0.04, h)
}

pub(crate) fn tv_monitor<R: Rng + ?Sized>(s: &mut Sampler<'_, R>, w: f32) -> Item {
    let h = w * 0.58 + 0.1;
    let _ = s.unit();
    let mut p = Parts::new();
    p.block(0.0, 0.0, w * 0.35, 0.18, 0.0, 0.02, DARK);
    p.block(0.0, -0.02, 0.06, 0.03, 0.02, 0.12, DARK);
    p.block(0.0, 0.0, w, 0.05, 0.1, h, DARK);
    p.block(
        0.0,
        0.026,
        w - 0.04,
        0.002,
        0.12,
        h - 0.02,
        [40, 50, 70, 255],
    );
    item(ObjectCategory::TvMonitor, p, w, 0.18, h)
}

pub(crate) fn plant<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let r = s.range(0.13, 0.2);
    let ph = s.range(0.25, 0.4);
    let fr = s.range(0.22, 0.32);
    let pot = color(
        s,
        &[[180, 90, 50, 255], [90, 90, 90, 255], [230, 230, 225, 255]],
    );
    let leaf = color(
        s,
        &[[50, 130, 60, 255], [70, 150, 50, 255], [40, 110, 70, 255]],
    );
    let mut p = Parts::new();
    p.cylinder(0.0, 0.0, r, 0.0, ph, 12, pot);
    p.sphere([0.0, ph + fr * 0.9, 0.0], fr, 6, 10, leaf);
    p.sphere(
        [fr * 0.3, ph + fr * 1.6, fr * 0.2],
        fr * 0.7,
        5,
        8,
        jitter(leaf, 20, 0.9),
    );
    let h = ph + fr * 2.3;
    item(
        ObjectCategory::Plant,
        p,
        2.0 * fr.max(r),
        2.0 * fr.max(r),
        h,
    )
}

pub(crate) fn cushion<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, d, h) = (s.range(0.35, 0.45), s.range(0.3, 0.4), s.range(0.1, 0.14));
    let c = color(s, &VIVID);
    let mut p = Parts::new();
    p.block(0.0, 0.0, w, d, 0.0, h, c);
    p.block(0.0, 0.0, w * 0.4, d * 0.4, h, h + 0.01, jitter(c, 40, 0.9));
    let mut it = item(ObjectCategory::Cushion, p, w, d, h + 0.01);
    it.pickable = true;
    it
}

pub(crate) fn fireplace<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, d, h) = (s.range(1.2, 1.6), s.range(0.4, 0.5), s.range(1.0, 1.2));
    let stone = color(
        s,
        &[
            [150, 70, 50, 255],
            [170, 165, 155, 255],
            [210, 205, 195, 255],
        ],
    );
    let mut p = Parts::new();
    let side = 0.3;
    p.block(-w * 0.5 + side * 0.5, 0.0, side, d, 0.0, h - 0.15, stone);
    p.block(w * 0.5 - side * 0.5, 0.0, side, d, 0.0, h - 0.15, stone);
    p.block(0.0, 0.0, w, d, h - 0.15, h, jitter(stone, 20, 0.2));
    p.block(
        0.0,
        -d * 0.5 + 0.05,
        w - 2.0 * side,
        0.1,
        0.0,
        h - 0.15,
        [25, 20, 20, 255],
    );
    p.block(
        0.0,
        0.05,
        w - 2.0 * side,
        d - 0.1,
        0.0,
        0.05,
        [60, 50, 45, 255],
    );
    p.block(0.0, 0.0, 0.25, 0.12, 0.05, 0.14, [230, 110, 30, 255]);
    let mut it = item(ObjectCategory::Fireplace, p, w, d, h);
    it.surfaces.push(top_surface(w, d, h, 0.03));
    it
}

pub(crate) fn stool<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (r, h) = (s.range(0.16, 0.2), s.range(0.6, 0.75));
    let c = color(s, &WOOD);
    let mut p = Parts::new();
    p.cylinder(0.0, 0.0, r, h - 0.05, h, 12, c);
    let l = r * 0.7;
    for (x, z) in [(l, 0.0), (-l, 0.0), (0.0, l), (0.0, -l)] {
        p.block(x, z, 0.035, 0.035, 0.0, h - 0.05, METAL);
    }
    item(ObjectCategory::Stool, p, 2.0 * r, 2.0 * r, h)
}

pub(crate) fn gym_equipment<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let accent = color(
        s,
        &[[200, 30, 30, 255], [30, 90, 200, 255], [240, 200, 0, 255]],
    );
    let mut p = Parts::new();
    if s.chance(0.5) {
        // Treadmill.
        let (w, d) = (0.75, 1.7);
        p.block(0.0, 0.0, w, d, 0.0, 0.2, DARK);
        p.block(0.0, 0.05, w - 0.16, d - 0.3, 0.2, 0.21, [60, 60, 60, 255]);
        p.block(-w * 0.5 + 0.04, -d * 0.5 + 0.1, 0.06, 0.06, 0.2, 1.3, METAL);
        p.block(w * 0.5 - 0.04, -d * 0.5 + 0.1, 0.06, 0.06, 0.2, 1.3, METAL);
        p.block(0.0, -d * 0.5 + 0.12, w, 0.2, 1.2, 1.35, accent);
        item(ObjectCategory::GymEquipment, p, w, d, 1.35)
    } else {
        // Weight bench with a barbell rack.
        let (w, d) = (1.2, 1.4);
        p.block(0.0, 0.1, 0.3, 1.1, 0.4, 0.48, accent);
        p.block(0.0, 0.1, 0.08, 0.9, 0.0, 0.4, METAL);
        for sx in [-1.0, 1.0] {
            p.block(sx * 0.45, -d * 0.5 + 0.05, 0.06, 0.06, 0.0, 1.1, METAL);
        }
        p.cylinder(0.0, -d * 0.5 + 0.05, 0.015, 1.05, 1.08, 6, METAL);
        p.block(0.0, -d * 0.5 + 0.05, w, 0.03, 1.05, 1.08, METAL);
        for sx in [-1.0, 1.0] {
            p.block(
                sx * (w * 0.5 - 0.05),
                -d * 0.5 + 0.05,
                0.05,
                0.09,
                0.93,
                1.2,
                DARK,
            );
        }
        item(ObjectCategory::GymEquipment, p, w, d, 1.2)
    }
}

pub(crate) fn clothes<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    let (w, d) = (s.range(0.3, 0.4), s.range(0.25, 0.32));
    let n = s.int(2, 4);
    let mut p = Parts::new();
    for i in 0..n {
        let c = color(s, &VIVID);
        let y = i as f32 * 0.035;
        p.block(
            0.0,
            0.0,
            w - i as f32 * 0.02,
            d - i as f32 * 0.015,
            y,
            y + 0.035,
            c,
        );
    }
    item(ObjectCategory::Clothes, p, w, d, n as f32 * 0.035)
}

/// A small pickable object for Pick-and-Place.
pub(crate) fn pickable<R: Rng + ?Sized>(s: &mut Sampler<'_, R>) -> Item {
    use ObjectCategory as C;
    let cat = *s.pick(&[
        C::Mug,
        C::Bowl,
        C::Can,
        C::Bottle,
        C::Book,
        C::Toy,
        C::Box,
        C::Vase,
    ]);
    let c = color(s, &VIVID);
    let mut p = Parts::new();
    let (w, d, h) = match cat {
        C::Mug => {
            p.cylinder(0.0, 0.0, 0.045, 0.0, 0.1, 12, c);
            p.block(0.06, 0.0, 0.03, 0.012, 0.025, 0.075, c);
            (0.16, 0.1, 0.1)
        }
        C::Bowl => {
            p.cylinder(0.0, 0.0, 0.05, 0.0, 0.02, 12, c);
            p.cylinder(0.0, 0.0, 0.09, 0.02, 0.07, 14, c);
            (0.18, 0.18, 0.07)
        }
        C::Can => {
            p.cylinder(0.0, 0.0, 0.033, 0.0, 0.12, 10, c);
            p.cylinder(0.0, 0.0, 0.03, 0.12, 0.125, 10, METAL);
            (0.07, 0.07, 0.125)
        }
        C::Bottle => {
            p.cylinder(0.0, 0.0, 0.035, 0.0, 0.18, 10, [60, 140, 90, 255]);
            p.cylinder(0.0, 0.0, 0.014, 0.18, 0.26, 8, [60, 140, 90, 255]);
            p.cylinder(0.0, 0.0, 0.016, 0.26, 0.28, 8, c);
            (0.07, 0.07, 0.28)
        }
        C::Book => {
            let (bw, bd, bh) = (s.range(0.14, 0.2), s.range(0.2, 0.26), s.range(0.025, 0.05));
            p.block(0.0, 0.0, bw, bd, 0.0, bh, c);
            p.block(0.005, 0.0, bw - 0.01, bd - 0.01, 0.004, bh - 0.004, CERAMIC);
            (bw, bd, bh)
        }
        C::Toy => {
            p.sphere([0.0, 0.05, 0.0], 0.05, 5, 8, c);
            p.sphere([0.0, 0.125, 0.0], 0.035, 5, 8, jitter(c, 30, 0.9));
            p.sphere([0.028, 0.155, 0.0], 0.012, 3, 6, DARK);
            p.sphere([-0.028, 0.155, 0.0], 0.012, 3, 6, DARK);
            (0.1, 0.1, 0.167)
        }
        C::Box => {
            let e = s.range(0.12, 0.22);
            p.block(0.0, 0.0, e, e * 0.8, 0.0, e * 0.7, [190, 150, 100, 255]);
            p.block(
                0.0,
                0.0,
                0.03,
                e * 0.8 + 0.002,
                e * 0.7 - 0.0,
                e * 0.7 + 0.002,
                [150, 110, 70, 255],
            );
            (e, e * 0.8 + 0.002, e * 0.7 + 0.002)
        }
        _ => {
            p.cylinder(0.0, 0.0, 0.05, 0.0, 0.04, 10, c);
            p.cylinder(0.0, 0.0, 0.065, 0.04, 0.18, 12, c);
            p.cylinder(0.0, 0.0, 0.035, 0.18, 0.26, 10, c);
            (0.13, 0.13, 0.26)
        }
    };
    let mut it = item(cat, p, w, d, h);
    it.pickable = true;
    it
}
