//! Placing one piece of furniture: the candidate poses each placement mode
//! offers (against a wall, in a corner, free, on a wall, around a table, on
//! a receptacle's surface) and the checks a pose must pass to be kept.

use crate::instance::InstanceId;
use rand_core::Rng;

use super::*;

impl Builder<'_> {
    /// Re-centres an item's mesh so its bounds are centred on the origin with
    /// the bottom at `y = 0`; sizes then come from the real mesh.
    pub(super) fn normalize(item: &mut Item) {
        let b = item.parts.mesh.aabb();
        let c = b.center();
        let off = Vector3::new(-c.x, -b.min.y, -c.z);
        for p in &mut item.parts.mesh.positions {
            *p += off;
        }
        for sf in &mut item.surfaces {
            sf[0] += off.x;
            sf[2] += off.x;
            sf[1] += off.z;
            sf[3] += off.z;
            sf[4] += off.y;
        }
        let e = b.extents();
        (item.w, item.h, item.d) = (e.x, e.y, e.z);
    }

    /// Gives `item` the look of a library model that fits its box, when the
    /// builder has a library with one; returns the model's index. The box
    /// and so every placement check stay as they are; surfaces move to the
    /// model's drop height.
    fn dress<R: Rng + ?Sized>(
        &mut self,
        item: &mut Item,
        room: &RoomCtx,
        s: &mut Sampler<'_, R>,
    ) -> Result<Option<usize>, GeometryError> {
        let Some(library) = self.library else {
            return Ok(None);
        };
        let models = library.models();
        // A model without a drop height can hold objects only at its top.
        let tops_only = item.surfaces.iter().all(|sf| (sf[4] - item.h).abs() < 0.02);
        let fits: Vec<(usize, Vector3)> = models
            .iter()
            .enumerate()
            .filter(|(_, m)| m.category == item.category)
            .filter(|(_, m)| m.drop_height.is_some() || tops_only)
            .filter_map(|(i, m)| m.fit(item.w, item.h, item.d).map(|k| (i, k)))
            .collect();
        if fits.is_empty() {
            return Ok(None);
        }
        let here: Vec<(usize, Vector3)> = fits
            .iter()
            .copied()
            .filter(|(i, _)| models[*i].room == Some(room.category))
            .collect();
        let pool = if here.is_empty() { &fits } else { &here };
        let (index, k) = *s.pick(pool);
        let shared = library.mesh(index)?;
        let mut mesh = TriMesh::clone(&shared);
        for p in &mut mesh.positions {
            *p = Point3::new(p.x * k.x, p.y * k.y, p.z * k.z);
        }
        if let Some(drop) = models[index].drop_height {
            for sf in &mut item.surfaces {
                sf[4] = (drop * k.y).min(item.h);
            }
        }
        item.parts.mesh = mesh;
        Ok(Some(index))
    }

    /// Tries to place `item` by `mode`; returns what was placed.
    pub(super) fn place<R: Rng + ?Sized>(
        &mut self,
        mut item: Item,
        mode: Mode,
        room: &RoomCtx,
        tries: usize,
        s: &mut Sampler<'_, R>,
    ) -> Option<Placed> {
        Self::normalize(&mut item);
        let model = match self.dress(&mut item, room, s) {
            Ok(m) => m,
            Err(e) => {
                self.failure.get_or_insert(e);
                return None;
            }
        };
        let iv = room.interior;
        for _ in 0..tries {
            let Some((turn, at, wall)) = self.candidate(&item, mode, iv, s) else {
                continue;
            };
            let (fx, fz) = turn.footprint(item.w, item.d);
            let aabb = Aabb::new(
                Point3::new(at[0] - fx * 0.5, at[1], at[2] - fz * 0.5),
                Point3::new(at[0] + fx * 0.5, at[1] + item.h, at[2] + fz * 0.5),
            );
            let foot = Rect {
                x0: aabb.min.x,
                z0: aabb.min.z,
                x1: aabb.max.x,
                z1: aabb.max.z,
            };
            let inside = foot.x0 >= iv.x0 - 1e-4
                && foot.x1 <= iv.x1 + 1e-4
                && foot.z0 >= iv.z0 - 1e-4
                && foot.z1 <= iv.z1 + 1e-4;
            if !inside || aabb.max.y > self.params.ceiling_height - 0.05 {
                continue;
            }
            let on = match mode {
                Mode::On(p, _) => Some(p.id),
                _ => None,
            };
            if on.is_none() && room.door_zones.iter().any(|z| z.overlaps(&foot, 1e-4)) {
                continue;
            }
            if self
                .placed
                .iter()
                .any(|p| Some(p.id) != on && p.aabb.penetration(&aabb) > 1e-4)
            {
                continue;
            }
            let blocks = aabb.min.y < AGENT_HEIGHT && aabb.max.y > 0.02;
            if blocks {
                self.stamp(&foot, 1);
            }
            let walkable = (!blocks || self.grid.report().components == 1)
                && self.grid.free_near(&foot, REACH)
                && (!blocks
                    || self
                        .placed
                        .iter()
                        .all(|p| self.grid.free_near(&rect_of(&p.aabb), REACH)))
                && (!blocks
                    || self
                        .pockets
                        .report()
                        .component_sizes
                        .iter()
                        .skip(1)
                        .all(|&c| c < MAX_POCKET_CELLS));
            if !walkable {
                if blocks {
                    self.stamp(&foot, -1);
                }
                continue;
            }
            let surfaces = item
                .surfaces
                .iter()
                .map(|sf| {
                    let (ax, az) = turn.apply(sf[0], sf[1]);
                    let (bx, bz) = turn.apply(sf[2], sf[3]);
                    let y = at[1] + sf[4];
                    Surface {
                        aabb: Aabb::new(
                            Point3::new(ax.min(bx) + at[0], y, az.min(bz) + at[2]),
                            Point3::new(ax.max(bx) + at[0], y, az.max(bz) + at[2]),
                        ),
                    }
                })
                .collect();
            let support = match (mode, on) {
                (_, Some(p)) => Support::Object(InstanceId(p)),
                (Mode::WallMounted(..), _) => Support::Wall,
                _ => Support::Floor,
            };
            let obb = Obb {
                center: aabb.center(),
                half_extents: Vector3::new(item.w, item.h, item.d) * 0.5,
                rotation: crate::math::yaw_rotation(turn.yaw()),
            };
            let (category, pickable) = (item.category, item.pickable);
            let mesh = item.parts.place(turn, at, InstanceId::NONE);
            let id = self.add_object(
                mesh,
                category,
                obb,
                Some(room.index as u32),
                support,
                pickable,
                surfaces,
            );
            let placed = Placed {
                id,
                aabb: self.objects[id as usize - 1].aabb,
                wall,
                turn,
                index: id as usize - 1,
            };
            self.placed.push(placed);
            if let Some(m) = model {
                self.used.push((m, id));
            }
            return Some(placed);
        }
        None
    }

    /// A candidate `(turn, position of the footprint centre at the bottom, wall side)`.
    pub(super) fn candidate<R: Rng + ?Sized>(
        &self,
        item: &Item,
        mode: Mode,
        iv: Rect,
        s: &mut Sampler<'_, R>,
    ) -> Option<(Quarter, [f32; 3], Option<Side>)> {
        let against = |side: Side, gap: f32, s: &mut Sampler<'_, R>, corner: bool| {
            let turn = side.facing_turn();
            let (fx, fz) = turn.footprint(item.w, item.d);
            let along = |lo: f32, hi: f32, half: f32, s: &mut Sampler<'_, R>| {
                let (a, b) = (lo + half + GAP, hi - half - GAP);
                if corner {
                    if s.chance(0.5) { a } else { b }
                } else {
                    s.range(a, b)
                }
            };
            let (x, z) = match side {
                Side::N => (along(iv.x0, iv.x1, fx * 0.5, s), iv.z0 + gap + fz * 0.5),
                Side::S => (along(iv.x0, iv.x1, fx * 0.5, s), iv.z1 - gap - fz * 0.5),
                Side::W => (iv.x0 + gap + fx * 0.5, along(iv.z0, iv.z1, fz * 0.5, s)),
                Side::E => (iv.x1 - gap - fx * 0.5, along(iv.z0, iv.z1, fz * 0.5, s)),
            };
            (turn, x, z)
        };
        match mode {
            Mode::Wall | Mode::Corner => {
                let side = *s.pick(&Side::ALL);
                let (turn, x, z) = against(side, GAP, s, matches!(mode, Mode::Corner));
                Some((turn, [x, 0.0, z], Some(side)))
            }
            Mode::WallMounted(lo, hi) => {
                let side = *s.pick(&Side::ALL);
                let (turn, x, z) = against(side, 0.002, s, false);
                Some((turn, [x, s.range(lo, hi), z], Some(side)))
            }
            Mode::Free => {
                let turn = Quarter(s.index(4) as u8);
                let (fx, fz) = turn.footprint(item.w, item.d);
                let x = s.range(iv.x0 + fx * 0.5 + 0.3, iv.x1 - fx * 0.5 - 0.3);
                let z = s.range(iv.z0 + fz * 0.5 + 0.3, iv.z1 - fz * 0.5 - 0.3);
                Some((turn, [x, 0.0, z], None))
            }
            Mode::Beside(anchor) => {
                let side = anchor.wall?;
                let turn = side.facing_turn();
                let (fx, fz) = turn.footprint(item.w, item.d);
                let a = anchor.aabb;
                let before = s.chance(0.5);
                let (x, z) = match side {
                    Side::N | Side::S => {
                        let x = if before {
                            a.min.x - GAP - fx * 0.5
                        } else {
                            a.max.x + GAP + fx * 0.5
                        };
                        let z = if side == Side::N {
                            iv.z0 + GAP + fz * 0.5
                        } else {
                            iv.z1 - GAP - fz * 0.5
                        };
                        (x, z)
                    }
                    Side::W | Side::E => {
                        let z = if before {
                            a.min.z - GAP - fz * 0.5
                        } else {
                            a.max.z + GAP + fz * 0.5
                        };
                        let x = if side == Side::W {
                            iv.x0 + GAP + fx * 0.5
                        } else {
                            iv.x1 - GAP - fx * 0.5
                        };
                        (x, z)
                    }
                };
                Some((turn, [x, 0.0, z], Some(side)))
            }
            Mode::Around(target, sides) => {
                let options: Vec<Side> = sides.iter().flatten().copied().collect();
                let side = *s.pick(&options);
                let turn = side.facing_turn();
                let (fx, fz) = turn.footprint(item.w, item.d);
                let a = target.aabb;
                let gap = 0.05;
                let (x, z) = match side {
                    Side::N => (
                        s.range(a.min.x + fx * 0.5, a.max.x - fx * 0.5),
                        a.min.z - gap - fz * 0.5,
                    ),
                    Side::S => (
                        s.range(a.min.x + fx * 0.5, a.max.x - fx * 0.5),
                        a.max.z + gap + fz * 0.5,
                    ),
                    Side::W => (
                        a.min.x - gap - fx * 0.5,
                        s.range(a.min.z + fz * 0.5, a.max.z - fz * 0.5),
                    ),
                    Side::E => (
                        a.max.x + gap + fx * 0.5,
                        s.range(a.min.z + fz * 0.5, a.max.z - fz * 0.5),
                    ),
                };
                Some((turn, [x, 0.0, z], None))
            }
            Mode::On(parent, fixed) => {
                let surfaces = &self.objects[parent.index].surfaces;
                if surfaces.is_empty() {
                    return None;
                }
                let sf = s.pick(surfaces).aabb;
                let turn = fixed.unwrap_or_else(|| Quarter(s.index(4) as u8));
                let (fx, fz) = turn.footprint(item.w, item.d);
                if fx > sf.max.x - sf.min.x || fz > sf.max.z - sf.min.z {
                    return None;
                }
                let x = s.range(sf.min.x + fx * 0.5, sf.max.x - fx * 0.5);
                let z = s.range(sf.min.z + fz * 0.5, sf.max.z - fz * 0.5);
                Some((turn, [x, sf.max.y, z], None))
            }
        }
    }
}
