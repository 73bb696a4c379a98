//! Homes of several storeys: one footprint stacked, a straight flight of
//! stairs from each storey to the next, and one scene from the stack.
//!
//! Each storey is planned and furnished as a single-storey home is, in its
//! own frame (its floor at `y = 0`), then lifted by its index times the
//! storey pitch (the ceiling height plus a [`SLAB`] between a ceiling and the
//! floor above). A flight stands against an outside wall in one room; the
//! room above it along the same stretch of wall has the flight's footprint
//! cut out of its floor (the stairwell), a railing on the stairwell's open
//! sides and a clear landing in line with the top step. Every step rises
//! less than Habitat's `agent_max_climb` and its voxel height (both 0.2 m),
//! so Recast walks the flight and the storeys become one island.

use super::*;

/// Between a storey's ceiling and the floor of the storey above (the
/// upper floor's slab).
pub(super) const SLAB: f32 = 0.2;
/// A flight's width, wall to railing.
const WIDTH: f32 = 1.0;
/// Tread depth, and the largest rise of a step.
const GOING: f32 = 0.22;
const MAX_RISE: f32 = 0.19;
/// Clear floor in line with the bottom and the top of a flight.
const APPROACH: f32 = 0.75;
/// Floor a room keeps beside its flight or stairwell (across the wall).
const BESIDE: f32 = 0.7;
const RAIL: f32 = 0.05;
/// The stairwell lining's thickness.
const LINING: f32 = 0.01;
const RAIL_HEIGHT: f32 = 0.9;

/// A straight flight of stairs from storey `below` to the one above.
#[derive(Clone, Copy, Debug)]
pub(super) struct Flight {
    below: usize,
    /// The room it stands in (index on storey `below`) and the room its
    /// stairwell opens into (on the storey above).
    lower_room: usize,
    upper_room: usize,
    /// The outside wall it stands against, and that wall's inner face.
    side: Side,
    face: f32,
    /// The bottom riser's coordinate along the wall; the flight climbs
    /// towards `start + dir * run`.
    start: f32,
    dir: f32,
    /// Risers (the last one rises onto the upper floor) and their height.
    steps: usize,
    rise: f32,
}

impl Flight {
    fn run(&self) -> f32 {
        (self.steps - 1) as f32 * GOING
    }

    /// The rectangle from `a` to `b` along the climb (from the bottom
    /// riser) and from `v0` to `v1` in from the wall.
    fn rect(&self, a: f32, b: f32, v0: f32, v1: f32) -> Rect {
        let (u0, u1) = ordered(self.start + self.dir * a, self.start + self.dir * b);
        let inward = match self.side {
            Side::N | Side::W => 1.0,
            Side::S | Side::E => -1.0,
        };
        let (w0, w1) = ordered(self.face + inward * v0, self.face + inward * v1);
        match self.side {
            Side::N | Side::S => Rect {
                x0: u0,
                z0: w0,
                x1: u1,
                z1: w1,
            },
            Side::W | Side::E => Rect {
                x0: w0,
                z0: u0,
                x1: w1,
                z1: u1,
            },
        }
    }

    fn footprint(&self) -> Rect {
        self.rect(0.0, self.run(), 0.0, WIDTH)
    }

    /// What the room below keeps clear: the flight and its approach.
    fn below_zones(&self) -> [Rect; 2] {
        [self.footprint(), self.rect(-APPROACH, 0.0, 0.0, WIDTH)]
    }

    /// What the room above keeps clear: the stairwell with its railings,
    /// and the landing.
    fn above_zones(&self) -> [Rect; 2] {
        [
            self.rect(-RAIL, self.run(), 0.0, WIDTH + RAIL),
            self.rect(self.run(), self.run() + APPROACH, 0.0, WIDTH),
        ]
    }

    /// The railings around the stairwell: along its open side and across
    /// its lower end.
    fn rails(&self) -> [Rect; 2] {
        [
            self.rect(-RAIL, self.run(), WIDTH, WIDTH + RAIL),
            self.rect(-RAIL, 0.0, 0.0, WIDTH),
        ]
    }
}

fn ordered(a: f32, b: f32) -> (f32, f32) {
    if a <= b { (a, b) } else { (b, a) }
}

/// `r` without the `holes` (each inside `r`), as disjoint rectangles: strips
/// below and above each hole along z, and the pieces beside it.
pub(super) fn cut(r: &Rect, holes: &[Rect]) -> Vec<Rect> {
    let mut pieces = alloc::vec![*r];
    for h in holes {
        let mut next = Vec::new();
        for p in pieces {
            if !p.overlaps(h, 0.0) {
                next.push(p);
                continue;
            }
            let (z0, z1) = (h.z0.max(p.z0), h.z1.min(p.z1));
            for piece in [
                Rect { z1: z0, ..p },
                Rect { z0: z1, ..p },
                Rect {
                    x1: h.x0.max(p.x0),
                    z0,
                    z1,
                    ..p
                },
                Rect {
                    x0: h.x1.min(p.x1),
                    z0,
                    z1,
                    ..p
                },
            ] {
                if piece.width() > 1e-4 && piece.depth() > 1e-4 {
                    next.push(piece);
                }
            }
        }
        pieces = next;
    }
    pieces
}

/// A room's extent along a side's wall, and its depth in from it; `None`
/// when the room does not touch that side of the house.
fn on_side(r: &Rect, house: &Rect, side: Side) -> Option<((f32, f32), f32)> {
    const EPS: f32 = 1e-4;
    let touches = match side {
        Side::N => (r.z0 - house.z0).abs() < EPS,
        Side::S => (r.z1 - house.z1).abs() < EPS,
        Side::W => (r.x0 - house.x0).abs() < EPS,
        Side::E => (r.x1 - house.x1).abs() < EPS,
    };
    touches.then(|| match side {
        Side::N | Side::S => ((r.x0, r.x1), r.depth()),
        Side::W | Side::E => ((r.z0, r.z1), r.width()),
    })
}

/// A place for each flight: for storey `k` a room below and a room above
/// along the same outside wall, long and deep enough for the flight, its
/// approach, the stairwell and the landing, with none of them in front of
/// a door or on what an earlier flight keeps clear. `None` when the plans
/// leave no such place.
fn place_flights<R: Rng + ?Sized>(
    plans: &[FloorPlan],
    params: &HomeParams,
    s: &mut Sampler<'_, R>,
) -> Option<Vec<Flight>> {
    let t = params.wall_thickness;
    let house = plans[0].bounds();
    let pitch = params.ceiling_height + SLAB;
    let steps = libm::ceilf(pitch / MAX_RISE) as usize;
    let rise = pitch / steps as f32;
    let run = (steps - 1) as f32 * GOING;
    let mut reserved: Vec<Vec<Rect>> = alloc::vec![Vec::new(); plans.len()];
    let mut flights = Vec::new();
    for below in 0..plans.len() - 1 {
        // (lower room, upper room, side, face, dir, lowest and highest start)
        let mut options = Vec::new();
        for side in Side::ALL {
            let face = match side {
                Side::N => house.z0 + t * 0.5,
                Side::S => house.z1 - t * 0.5,
                Side::W => house.x0 + t * 0.5,
                Side::E => house.x1 - t * 0.5,
            };
            for (i, (_, lower)) in plans[below].rooms.iter().enumerate() {
                let Some(((l0, l1), ld)) = on_side(lower, &house, side) else {
                    continue;
                };
                for (j, (_, upper)) in plans[below + 1].rooms.iter().enumerate() {
                    let Some(((u0, u1), ud)) = on_side(upper, &house, side) else {
                        continue;
                    };
                    if ld.min(ud) - t < WIDTH + BESIDE {
                        continue;
                    }
                    // Interiors along the wall, and what each must hold on
                    // either side of the bottom riser: below, the approach
                    // and the run; above, a railing and the run and landing.
                    let (l0, l1, u0, u1) = (l0 + t * 0.5, l1 - t * 0.5, u0 + t * 0.5, u1 - t * 0.5);
                    for dir in [1.0f32, -1.0] {
                        let (lo, hi) = if dir > 0.0 {
                            (
                                (l0 + APPROACH).max(u0 + RAIL),
                                (l1 - run).min(u1 - run - APPROACH),
                            )
                        } else {
                            (
                                (l0 + run).max(u0 + run + APPROACH),
                                (l1 - APPROACH).min(u1 - RAIL),
                            )
                        };
                        if lo <= hi {
                            options.push((i, j, side, face, dir, lo, hi));
                        }
                    }
                }
            }
        }
        s.shuffle(&mut options);
        // Bedrooms and bathrooms need their walls for beds, baths and
        // toilets: flights go elsewhere where they can.
        let crowded =
            |c: RoomCategory| matches!(c, RoomCategory::Bedroom | RoomCategory::Bathroom) as u8;
        options.sort_by_key(|o| {
            crowded(plans[below].rooms[o.0].0) + crowded(plans[below + 1].rooms[o.1].0)
        });
        let mut chosen = None;
        'options: for &(lower_room, upper_room, side, face, dir, lo, hi) in &options {
            for _ in 0..4 {
                let f = Flight {
                    below,
                    lower_room,
                    upper_room,
                    side,
                    face,
                    start: s.range(lo, hi),
                    dir,
                    steps,
                    rise,
                };
                let clear = |zones: &[Rect], plan: &FloorPlan, taken: &[Rect]| {
                    zones.iter().all(|z| {
                        plan.doors
                            .iter()
                            .all(|d| !door_zone(d, t).overlaps(z, 1e-4))
                            && taken.iter().all(|r| !r.overlaps(z, 1e-4))
                    })
                };
                if clear(&f.below_zones(), &plans[below], &reserved[below])
                    && clear(&f.above_zones(), &plans[below + 1], &reserved[below + 1])
                {
                    chosen = Some(f);
                    break 'options;
                }
            }
        }
        let f = chosen?;
        reserved[below].extend(f.below_zones());
        reserved[below + 1].extend(f.above_zones());
        flights.push(f);
    }
    Some(flights)
}

impl Builder<'_> {
    /// Before the architecture: the openings and clear floor of the
    /// flights that stand on this storey (`storey`) or arrive at it.
    fn reserve(&mut self, storey: usize, flights: &[Flight]) {
        for f in flights {
            if f.below == storey {
                self.ceiling_holes.push((f.lower_room, f.footprint()));
                for z in f.below_zones() {
                    self.keep_clear.push((f.lower_room, z));
                }
            } else if f.below + 1 == storey {
                self.floor_holes.push((f.upper_room, f.footprint()));
                for z in f.above_zones() {
                    self.keep_clear.push((f.upper_room, z));
                }
            }
        }
    }

    /// After the architecture: the flights standing on this storey (solid
    /// steps, an obstacle on the walkability grids) and the railings of the
    /// stairwells arriving at it (the stairwell stays off the grids' floor).
    fn build_flights(&mut self, storey: usize, flights: &[Flight]) {
        for f in flights {
            if f.below == storey {
                let mut p = Parts::new();
                for k in 1..f.steps {
                    let tread = f.rect((k - 1) as f32 * GOING, k as f32 * GOING, 0.0, WIDTH);
                    p.cuboid(
                        [tread.x0, 0.0, tread.z0],
                        [tread.x1, k as f32 * f.rise, tread.z1],
                        rgb(150, 112, 80),
                    );
                }
                // The stairwell's lining: its sides from this storey's
                // ceiling to the floor above, inside the opening, so no slit
                // shows between the ceiling, the slab and the walls. The top
                // end is the slab's own edge over the top step.
                let (h, top) = (
                    self.params.ceiling_height,
                    self.params.ceiling_height + SLAB,
                );
                let along = f.run() - GOING;
                for r in [
                    f.rect(0.0, along, 0.0, LINING),
                    f.rect(0.0, along, WIDTH - LINING, WIDTH),
                    f.rect(0.0, LINING, 0.0, WIDTH),
                ] {
                    p.cuboid([r.x0, h, r.z0], [r.x1, top, r.z1], self.wall_color);
                }
                let foot = f.footprint();
                self.add_obstacle(p, ObjectCategory::Stairs, &foot, top, f.lower_room);
            } else if f.below + 1 == storey {
                let mut p = Parts::new();
                for r in f.rails() {
                    p.cuboid(
                        [r.x0, 0.0, r.z0],
                        [r.x1, RAIL_HEIGHT, r.z1],
                        rgb(90, 70, 55),
                    );
                }
                let well = f.above_zones()[0];
                self.add_obstacle(p, ObjectCategory::Railing, &well, RAIL_HEIGHT, f.upper_room);
            }
        }
    }

    /// Adds a piece of architecture standing on `foot` up to `top` in
    /// `room`, and stamps its footprint on the walkability grids.
    fn add_obstacle(
        &mut self,
        parts: Parts,
        category: ObjectCategory,
        foot: &Rect,
        top: f32,
        room: usize,
    ) {
        let aabb = Aabb::new(
            Point3::new(foot.x0, 0.0, foot.z0),
            Point3::new(foot.x1, top, foot.z1),
        );
        self.add_object(
            parts.mesh,
            category,
            Obb::from_aabb(&aabb),
            Some(room as u32),
            Support::Unknown,
            false,
            Vec::new(),
        );
        self.stamp(foot, 1);
    }

    /// True when this storey's free floor is one piece that reaches the
    /// approach or landing of every flight that stands on it or arrives.
    fn flights_reachable(&self, storey: usize, flights: &[Flight]) -> bool {
        self.grid.report().components == 1
            && flights.iter().all(|f| {
                if f.below == storey {
                    self.grid.free_near(&f.below_zones()[1], 0.0)
                } else if f.below + 1 == storey {
                    self.grid.free_near(&f.above_zones()[1], 0.0)
                } else {
                    true
                }
            })
    }
}

/// Builds a home of `params.storeys` storeys (more than one).
pub(super) fn build<R: Rng + ?Sized>(
    params: &HomeParams,
    s: &mut Sampler<'_, R>,
    library: Option<&dyn FurnitureLibrary>,
) -> Result<Scene, GeometryError> {
    let plan_params = PlanParams {
        rooms: params.rooms,
        size_scale: params.size_scale,
        wall_thickness: params.wall_thickness,
        door_width: params.door_width,
    };
    let upper = floorplan::upper_program(params.rooms);
    let mut last = String::from("no floor plan met the room shape limits");
    'attempt: for _ in 0..32 {
        let Some(ground) = floorplan::plan(&plan_params, s) else {
            continue;
        };
        let house = ground.bounds();
        let mut plans = alloc::vec![ground];
        // Upper storeys are redrawn until the flights find a place.
        let mut flights = None;
        for _ in 0..40 {
            plans.truncate(1);
            for _ in 1..params.storeys {
                match floorplan::plan_within(&plan_params, &upper, house, s) {
                    Some(p) => plans.push(p),
                    None => continue 'attempt,
                }
            }
            flights = place_flights(&plans, params, s);
            if flights.is_some() {
                break;
            }
        }
        let Some(flights) = flights else {
            last = String::from("no room along an outside wall fits a flight of stairs");
            continue;
        };
        let mut storeys = Vec::with_capacity(plans.len());
        for (k, plan) in plans.iter().enumerate() {
            let mut b = Builder::new(params, plan, library);
            if k > 0 {
                // The slab stops short of the ceiling below: coplanar faces
                // would fight for pixels on a GPU.
                b.slab = SLAB - 0.02;
            }
            b.reserve(k, &flights);
            b.architecture(plan);
            b.build_flights(k, &flights);
            if !b.flights_reachable(k, &flights) {
                last = String::from("a stairwell cuts a storey's floor in two");
                continue 'attempt;
            }
            let furnished = b.furnish_all(plan, s);
            if let Some(e) = b.failure.take() {
                return Err(e);
            }
            if let Err(reason) = furnished {
                last = reason;
                continue 'attempt;
            }
            storeys.push(b.finish());
        }
        return Ok(stack(storeys, params.ceiling_height + SLAB));
    }
    Err(GeometryError::GenerationFailed {
        seed: 0,
        reason: last,
    })
}

/// One scene from storeys built in their own frames: storey `k` lifted by
/// `k * pitch`, its rooms and instance ids numbered after those below, its
/// rooms and objects on level `k`, credits for one model merged.
fn stack(storeys: Vec<Scene>, pitch: f32) -> Scene {
    let mut out = Scene {
        name: String::from("home"),
        mesh: TriMesh::new(),
        levels: Vec::new(),
        rooms: Vec::new(),
        objects: Vec::new(),
        credits: Vec::new(),
    };
    let lift = |b: &Aabb, dy: f32| {
        Aabb::new(
            b.min + Vector3::new(0.0, dy, 0.0),
            b.max + Vector3::new(0.0, dy, 0.0),
        )
    };
    for (k, mut storey) in storeys.into_iter().enumerate() {
        let dy = k as f32 * pitch;
        let ids = out.objects.len() as u32;
        let rooms = out.rooms.len() as u32;
        let first = out.mesh.num_triangles();
        for p in &mut storey.mesh.positions {
            p.y += dy;
        }
        for id in &mut storey.mesh.triangle_instances {
            if *id != InstanceId::NONE {
                id.0 += ids;
            }
        }
        out.mesh.append(&storey.mesh);
        for l in &storey.levels {
            out.levels.push(Level {
                index: k as u32,
                floor_y: l.floor_y + dy,
                ceiling_y: l.ceiling_y + dy,
            });
        }
        for r in storey.rooms {
            out.rooms.push(Room {
                id: r.id + rooms,
                level: k as u32,
                aabb: lift(&r.aabb, dy),
                ..r
            });
        }
        for o in storey.objects {
            let mut obb = o.obb;
            obb.center.y += dy;
            out.objects.push(SceneObject {
                instance_id: InstanceId(o.instance_id.0 + ids),
                aabb: lift(&o.aabb, dy),
                obb,
                room: o.room.map(|r| r + rooms),
                level: k as u32,
                support: match o.support {
                    Support::Object(id) => Support::Object(InstanceId(id.0 + ids)),
                    other => other,
                },
                surfaces: o
                    .surfaces
                    .iter()
                    .map(|sf| Surface {
                        aabb: lift(&sf.aabb, dy),
                    })
                    .collect(),
                triangles: o.triangles.start + first..o.triangles.end + first,
                ..o
            });
        }
        for c in storey.credits {
            let instances = c.instances.iter().map(|id| InstanceId(id.0 + ids));
            match out.credits.iter_mut().find(|o| o.model == c.model) {
                Some(o) => o.instances.extend(instances),
                None => out.credits.push(crate::scene::ModelCredit {
                    instances: instances.collect(),
                    ..c
                }),
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cutting_holes_leaves_the_area_outside_them() {
        let r = Rect {
            x0: 0.0,
            z0: 0.0,
            x1: 4.0,
            z1: 3.0,
        };
        let holes = [
            Rect {
                x0: 0.0,
                z0: 0.0,
                x1: 1.0,
                z1: 2.5,
            },
            Rect {
                x0: 2.0,
                z0: 1.0,
                x1: 3.0,
                z1: 2.0,
            },
        ];
        let pieces = cut(&r, &holes);
        let area: f32 = pieces.iter().map(Rect::area).sum();
        assert!((area - (12.0 - 2.5 - 1.0)).abs() < 1e-5, "{area}");
        for (i, a) in pieces.iter().enumerate() {
            assert!(holes.iter().all(|h| !a.overlaps(h, 1e-5)));
            assert!(pieces[i + 1..].iter().all(|b| !a.overlaps(b, 1e-5)));
        }
        assert_eq!(cut(&r, &[]), alloc::vec![r]);
    }
}
