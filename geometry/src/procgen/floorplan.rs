//! Floor plans: room rectangles, their adjacency, doors and wall pieces.
//!
//! A plan is a treemap-style recursive partition of the house rectangle by
//! target room areas, which gives rooms that tile the house exactly. Doors
//! join rooms along a random spanning tree of the adjacency graph (plus a few
//! extra loops), so every room is reachable by construction.

use alloc::vec;
use alloc::vec::Vec;

use super::sampler::Sampler;
use crate::category::RoomCategory;
use rand_core::Rng;

/// An axis-aligned rectangle on the floor plane, `[x0, x1] × [z0, z1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Minimum x.
    pub x0: f32,
    /// Minimum z.
    pub z0: f32,
    /// Maximum x.
    pub x1: f32,
    /// Maximum z.
    pub z1: f32,
}

impl Rect {
    /// Size along x.
    pub fn width(&self) -> f32 {
        self.x1 - self.x0
    }
    /// Size along z.
    pub fn depth(&self) -> f32 {
        self.z1 - self.z0
    }
    /// Area.
    pub fn area(&self) -> f32 {
        self.width() * self.depth()
    }
    /// Shrunk by `m` on every side.
    pub fn shrunk(&self, m: f32) -> Rect {
        Rect {
            x0: self.x0 + m,
            z0: self.z0 + m,
            x1: self.x1 - m,
            z1: self.z1 - m,
        }
    }
    /// True when the open interiors overlap by more than `eps`.
    pub fn overlaps(&self, o: &Rect, eps: f32) -> bool {
        self.x0 < o.x1 - eps && o.x0 < self.x1 - eps && self.z0 < o.z1 - eps && o.z0 < self.z1 - eps
    }
}

/// Which way a wall line runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Axis {
    /// A line of constant x, running along z.
    X,
    /// A line of constant z, running along x.
    Z,
}

/// A shared boundary between two rooms.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Adjacency {
    pub(crate) a: usize,
    pub(crate) b: usize,
    pub(crate) axis: Axis,
    /// The line's coordinate (x for `Axis::X`).
    pub(crate) at: f32,
    /// The shared interval along the line.
    pub(crate) lo: f32,
    pub(crate) hi: f32,
}

/// A doorway: a gap of `width` centred at `center` on a wall line.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Door {
    pub(crate) rooms: [usize; 2],
    pub(crate) axis: Axis,
    pub(crate) at: f32,
    pub(crate) center: f32,
    pub(crate) width: f32,
}

impl Door {
    pub(crate) fn lo(&self) -> f32 {
        self.center - self.width * 0.5
    }
    pub(crate) fn hi(&self) -> f32 {
        self.center + self.width * 0.5
    }
}

/// A straight piece of wall along a line, `[lo, hi]` along it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WallPiece {
    pub(crate) axis: Axis,
    pub(crate) at: f32,
    pub(crate) lo: f32,
    pub(crate) hi: f32,
    /// The piece ends at a corner or junction (not a door), so it is extended
    /// by half a wall thickness there to close the corner.
    pub(crate) closed_lo: bool,
    pub(crate) closed_hi: bool,
}

/// The plan of one level.
pub(crate) struct FloorPlan {
    pub(crate) rooms: Vec<(RoomCategory, Rect)>,
    pub(crate) doors: Vec<Door>,
    pub(crate) walls: Vec<WallPiece>,
}

impl FloorPlan {
    /// The house rectangle: the union of the rooms.
    pub(crate) fn bounds(&self) -> Rect {
        self.rooms.iter().fold(
            Rect {
                x0: f32::INFINITY,
                z0: f32::INFINITY,
                x1: f32::NEG_INFINITY,
                z1: f32::NEG_INFINITY,
            },
            |a, (_, r)| Rect {
                x0: a.x0.min(r.x0),
                z0: a.z0.min(r.z0),
                x1: a.x1.max(r.x1),
                z1: a.z1.max(r.z1),
            },
        )
    }
}

/// The room kinds of an `n`-room storey above the ground floor: bedrooms
/// and bathrooms first, as upstairs in most homes.
pub(crate) fn upper_program(n: usize) -> Vec<RoomCategory> {
    use RoomCategory::*;
    const ORDER: [RoomCategory; 12] = [
        Bedroom, Bathroom, Bedroom, Hallway, Office, Bedroom, LivingRoom, Bathroom, Bedroom,
        Office, Bedroom, Bathroom,
    ];
    ORDER[..n].to_vec()
}

/// The room kinds of an `n`-room home, most important first.
pub(crate) fn room_program(n: usize) -> Vec<RoomCategory> {
    use RoomCategory::*;
    const ORDER: [RoomCategory; 12] = [
        LivingRoom, Bedroom, Bathroom, Kitchen, DiningRoom, Bedroom, Office, Bathroom, Hallway,
        Bedroom, Office, Bedroom,
    ];
    ORDER[..n].to_vec()
}

/// Target area range (m²), smallest side and largest aspect of a room kind.
fn room_shape(c: RoomCategory) -> (f32, f32, f32, f32) {
    use RoomCategory::*;
    match c {
        LivingRoom => (20.0, 30.0, 3.4, 2.2),
        Kitchen => (10.0, 14.0, 2.6, 2.4),
        Bathroom => (5.0, 7.5, 2.0, 2.0),
        Bedroom => (11.0, 16.0, 2.8, 2.0),
        DiningRoom => (10.0, 15.0, 2.8, 2.2),
        Office => (8.0, 11.0, 2.5, 2.2),
        Hallway => (5.0, 9.0, 1.6, 4.5),
        _ => (8.0, 12.0, 2.4, 2.5),
    }
}

/// The smallest area a room kind's required furniture reliably fits in.
fn min_area(c: RoomCategory) -> f32 {
    match c {
        RoomCategory::Bathroom => 6.0,
        RoomCategory::Bedroom => 10.5,
        _ => 0.0,
    }
}

fn partition(rect: Rect, rooms: &[(RoomCategory, f32)], out: &mut Vec<(RoomCategory, Rect)>) {
    if rooms.len() == 1 {
        out.push((rooms[0].0, rect));
        return;
    }
    let total: f32 = rooms.iter().map(|r| r.1).sum();
    // The split that best halves the area.
    let mut acc = 0.0;
    let mut best = (f32::INFINITY, 1, 0.5);
    for k in 1..rooms.len() {
        acc += rooms[k - 1].1;
        let f = acc / total;
        if (f - 0.5).abs() < best.0 {
            best = ((f - 0.5).abs(), k, f);
        }
    }
    let (_, k, f) = best;
    let (a, b) = if rect.width() >= rect.depth() {
        let x = rect.x0 + rect.width() * f;
        (Rect { x1: x, ..rect }, Rect { x0: x, ..rect })
    } else {
        let z = rect.z0 + rect.depth() * f;
        (Rect { z1: z, ..rect }, Rect { z0: z, ..rect })
    };
    partition(a, &rooms[..k], out);
    partition(b, &rooms[k..], out);
}

/// How badly a room misses its shape limits (0 when it meets them).
fn shape_penalty(c: RoomCategory, r: &Rect, slack: f32) -> f32 {
    let (_, _, min_side, max_aspect) = room_shape(c);
    let (s, l) = (r.width().min(r.depth()), r.width().max(r.depth()));
    (min_side * slack - s).max(0.0) + (l / s - max_aspect / slack).max(0.0)
}

pub(crate) fn adjacencies(rooms: &[(RoomCategory, Rect)]) -> Vec<Adjacency> {
    const EPS: f32 = 1e-4;
    let mut out = Vec::new();
    for a in 0..rooms.len() {
        for b in a + 1..rooms.len() {
            let (ra, rb) = (rooms[a].1, rooms[b].1);
            for (axis, at, lo, hi) in [
                (
                    Axis::X,
                    ra.x1,
                    ra.z0.max(rb.z0),
                    ra.z1.min(rb.z1),
                    (ra.x1 - rb.x0).abs(),
                ),
                (
                    Axis::X,
                    ra.x0,
                    ra.z0.max(rb.z0),
                    ra.z1.min(rb.z1),
                    (ra.x0 - rb.x1).abs(),
                ),
                (
                    Axis::Z,
                    ra.z1,
                    ra.x0.max(rb.x0),
                    ra.x1.min(rb.x1),
                    (ra.z1 - rb.z0).abs(),
                ),
                (
                    Axis::Z,
                    ra.z0,
                    ra.x0.max(rb.x0),
                    ra.x1.min(rb.x1),
                    (ra.z0 - rb.z1).abs(),
                ),
            ]
            .map(|(axis, at, lo, hi, gap)| (axis, if gap < EPS { at } else { f32::NAN }, lo, hi))
            {
                if at.is_finite() && hi - lo > EPS {
                    out.push(Adjacency {
                        a,
                        b,
                        axis,
                        at,
                        lo,
                        hi,
                    });
                }
            }
        }
    }
    out
}

/// Parameters of the plan that the caller fixes.
pub(crate) struct PlanParams {
    pub(crate) rooms: usize,
    pub(crate) size_scale: f32,
    pub(crate) wall_thickness: f32,
    pub(crate) door_width: f32,
}

/// Lays out rooms, doors and walls, or `None` when no valid layout was found.
pub(crate) fn plan<R: Rng + ?Sized>(p: &PlanParams, s: &mut Sampler<'_, R>) -> Option<FloorPlan> {
    let program = room_program(p.rooms);
    // Search areas, house proportions and orderings; keep the first layout
    // that meets the shape limits and whose door graph is connected. Later
    // tries relax the limits a little.
    for attempt in 0..600 {
        let mut targets = room_targets(&program, p, s);
        let total: f32 = targets.iter().map(|t| t.1).sum();
        let aspect = s.range(1.0, 1.6);
        let w = libm::sqrtf(total * aspect);
        let d = total / w;
        let house = Rect {
            x0: -w * 0.5,
            z0: -d * 0.5,
            x1: w * 0.5,
            z1: d * 0.5,
        };
        s.shuffle(&mut targets);
        let slack = if attempt < 300 { 1.0 } else { 0.85 };
        if let Some(plan) = layout(house, &targets, slack, p, s) {
            return Some(plan);
        }
    }
    None
}

/// Lays out `program`'s rooms inside a given house rectangle (an upper
/// storey over the one below), or `None` when no valid layout was found.
/// Target areas are drawn as [`plan`] draws them and scaled to fill `house`.
pub(crate) fn plan_within<R: Rng + ?Sized>(
    p: &PlanParams,
    program: &[RoomCategory],
    house: Rect,
    s: &mut Sampler<'_, R>,
) -> Option<FloorPlan> {
    for attempt in 0..600 {
        let mut targets = room_targets(program, p, s);
        let total: f32 = targets.iter().map(|t| t.1).sum();
        let k = house.area() / total;
        for t in &mut targets {
            t.1 *= k;
        }
        s.shuffle(&mut targets);
        let slack = if attempt < 300 { 1.0 } else { 0.85 };
        if let Some(plan) = layout(house, &targets, slack, p, s) {
            return Some(plan);
        }
    }
    None
}

/// A target area per room: drawn from its kind's range, scaled with the
/// house, never below a usable size (the smallest side that furniture and
/// a door approach need).
fn room_targets<R: Rng + ?Sized>(
    program: &[RoomCategory],
    p: &PlanParams,
    s: &mut Sampler<'_, R>,
) -> Vec<(RoomCategory, f32)> {
    program
        .iter()
        .map(|&c| {
            let (lo, hi, side, _) = room_shape(c);
            let scale = p.size_scale * p.size_scale;
            (
                c,
                (s.range(lo, hi) * scale)
                    .max(side * side * 1.3)
                    .max(min_area(c)),
            )
        })
        .collect()
}

/// Partitions `house` by the (ordered) targets; the plan, when every room
/// meets its shape limits and doors can join them all.
fn layout<R: Rng + ?Sized>(
    house: Rect,
    targets: &[(RoomCategory, f32)],
    slack: f32,
    p: &PlanParams,
    s: &mut Sampler<'_, R>,
) -> Option<FloorPlan> {
    let min_shared = p.door_width + p.wall_thickness + 0.3;
    let mut rooms = Vec::with_capacity(targets.len());
    partition(house, targets, &mut rooms);
    if rooms.iter().any(|(c, r)| shape_penalty(*c, r, slack) > 0.0) {
        return None;
    }
    let adj: Vec<Adjacency> = adjacencies(&rooms)
        .into_iter()
        .filter(|a| a.hi - a.lo >= min_shared)
        .collect();
    let doors = choose_doors(&rooms, &adj, p, s)?;
    let walls = wall_pieces(&rooms, &doors);
    Some(FloorPlan {
        rooms,
        doors,
        walls,
    })
}

/// A random spanning tree over the adjacency graph (bathrooms kept as leaves
/// where possible), plus extra doors with some probability.
fn choose_doors<R: Rng + ?Sized>(
    rooms: &[(RoomCategory, Rect)],
    adj: &[Adjacency],
    p: &PlanParams,
    s: &mut Sampler<'_, R>,
) -> Option<Vec<Door>> {
    use RoomCategory::*;
    let kind = |i: usize| rooms[i].0;
    let mut weighted: Vec<(f32, usize)> = adj
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let (ka, kb) = (kind(a.a), kind(a.b));
            let mut w = s.unit();
            if ka == Bathroom || kb == Bathroom {
                w += 1.0;
            }
            if (ka == Bathroom && kb == Kitchen) || (kb == Bathroom && ka == Kitchen) {
                w += 2.0;
            }
            if matches!(ka, LivingRoom | Hallway) || matches!(kb, LivingRoom | Hallway) {
                w -= 0.5;
            }
            (w, i)
        })
        .collect();
    weighted.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut parent: Vec<usize> = (0..rooms.len()).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut doors = Vec::new();
    let mut joined_pairs: Vec<(usize, usize)> = Vec::new();
    let mut components = rooms.len();
    let mut extras = Vec::new();
    for &(_, i) in &weighted {
        let a = adj[i];
        let (ra, rb) = (find(&mut parent, a.a), find(&mut parent, a.b));
        if ra != rb {
            parent[ra] = rb;
            components -= 1;
            joined_pairs.push((a.a, a.b));
            doors.push(make_door(&a, p, s));
        } else {
            extras.push(a);
        }
    }
    if components != 1 {
        return None;
    }
    for a in extras {
        let pair_has_door = joined_pairs.contains(&(a.a, a.b));
        let bath = kind(a.a) == Bathroom || kind(a.b) == Bathroom;
        if !pair_has_door && !bath && s.chance(0.3) {
            joined_pairs.push((a.a, a.b));
            doors.push(make_door(&a, p, s));
        }
    }
    Some(doors)
}

fn make_door<R: Rng + ?Sized>(a: &Adjacency, p: &PlanParams, s: &mut Sampler<'_, R>) -> Door {
    let margin = p.wall_thickness * 0.5 + 0.15 + p.door_width * 0.5;
    let center = s.range(a.lo + margin, a.hi - margin);
    Door {
        rooms: [a.a, a.b],
        axis: a.axis,
        at: a.at,
        center,
        width: p.door_width,
    }
}

/// Every wall line's pieces: the union of the room sides on that line, minus
/// door gaps, extended by half a wall thickness at true ends so corners and
/// T-junctions close.
fn wall_pieces(rooms: &[(RoomCategory, Rect)], doors: &[Door]) -> Vec<WallPiece> {
    const EPS: f32 = 1e-4;
    // (axis, coordinate, intervals along the line)
    type Line = (Axis, f32, Vec<(f32, f32)>);
    let mut lines: Vec<Line> = Vec::new();
    let mut add = |axis: Axis, at: f32, lo: f32, hi: f32| {
        if let Some(l) = lines
            .iter_mut()
            .find(|l| l.0 == axis && (l.1 - at).abs() < EPS)
        {
            l.2.push((lo, hi));
        } else {
            lines.push((axis, at, vec![(lo, hi)]));
        }
    };
    for (_, r) in rooms {
        add(Axis::X, r.x0, r.z0, r.z1);
        add(Axis::X, r.x1, r.z0, r.z1);
        add(Axis::Z, r.z0, r.x0, r.x1);
        add(Axis::Z, r.z1, r.x0, r.x1);
    }
    let mut out = Vec::new();
    for (axis, at, mut ivs) in lines {
        ivs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f32, f32)> = Vec::new();
        for (lo, hi) in ivs {
            match merged.last_mut() {
                Some(m) if lo <= m.1 + EPS => m.1 = m.1.max(hi),
                _ => merged.push((lo, hi)),
            }
        }
        for (lo, hi) in merged {
            // Cut the door gaps out of [lo, hi]; `true` marks a real end.
            let mut gaps: Vec<&Door> = doors
                .iter()
                .filter(|d| {
                    d.axis == axis && (d.at - at).abs() < EPS && d.center > lo && d.center < hi
                })
                .collect();
            gaps.sort_by(|a, b| a.center.total_cmp(&b.center));
            let mut start = (lo, true);
            for g in gaps {
                out.push((axis, at, start, (g.lo(), false)));
                start = (g.hi(), false);
            }
            out.push((axis, at, start, (hi, true)));
        }
    }
    out.into_iter()
        .map(|(axis, at, (lo, closed_lo), (hi, closed_hi))| WallPiece {
            axis,
            at,
            lo,
            hi,
            closed_lo,
            closed_hi,
        })
        .collect()
}
