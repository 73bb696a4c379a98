//! What furnishes each kind of room: the semantic priors of procedural
//! homes (a sofa against a wall in a living room, a table with chairs in a
//! dining room, a toilet and a sink in a bathroom, ...), with the chance of
//! each optional piece and where it goes, then small pickable objects on the
//! room's receptacles.
//!
//! The priors are written as code, one arm per room type, rather than as a
//! table of (category, probability, mode) rows: later pieces depend on
//! earlier ones (cushions on the sofa that was placed, chairs around the
//! table, a counter beside the sink, stools facing the counter's wall, a
//! failed dining room when no chair fits), sizes depend on the room's
//! extent, and the order of the random draws is each home's identity, so a
//! table interpreter would have to encode all of that and reproduce the
//! draw order exactly to keep every seed's home.

use alloc::vec::Vec;

use rand_core::Rng;

use super::sampler::Sampler;
use super::{Builder, Mode, Placed, RoomCtx, Side, furniture};
use crate::category::{ObjectCategory, RoomCategory};

impl Builder<'_> {
    /// Furnishes one room; false when a required piece did not fit.
    pub(super) fn furnish_room<R: Rng + ?Sized>(
        &mut self,
        room: &RoomCtx,
        s: &mut Sampler<'_, R>,
    ) -> bool {
        use furniture as f;
        let m = 0.5 + self.params.clutter;
        let p = |base: f32| (base * m).min(1.0);
        let iv = room.interior;
        let long = iv.width().max(iv.depth());
        let short = iv.width().min(iv.depth());
        macro_rules! maybe {
            ($prob:expr, $item:expr, $mode:expr) => {
                if s.chance(p($prob)) {
                    let it = $item;
                    self.place(it, $mode, room, 40, s)
                } else {
                    None
                }
            };
        }
        macro_rules! need {
            ($item:expr, $mode:expr) => {{
                let it = $item;
                match self.place(it, $mode, room, 120, s) {
                    Some(x) => x,
                    None => return false,
                }
            }};
        }
        match room.category {
            RoomCategory::LivingRoom => {
                let sofa = need!(f::sofa(s, false), Mode::Wall);
                for _ in 0..s.int(1, 3) {
                    let c = f::cushion(s);
                    self.place(c, Mode::On(sofa, Some(sofa.turn)), room, 10, s);
                }
                let (w, d, h) = (s.range(1.1, 1.6), s.range(0.4, 0.45), s.range(0.45, 0.55));
                if let Some(stand) = maybe!(0.85, f::cabinet(s, w, d, h), Mode::Wall) {
                    let tw = s.range(0.8, 1.2).min(w - 0.1);
                    let tv = f::tv_monitor(s, tw);
                    self.place(tv, Mode::On(stand, Some(stand.turn)), room, 10, s);
                }
                let (w, d, h) = (s.range(0.9, 1.2), s.range(0.5, 0.7), s.range(0.42, 0.48));
                maybe!(0.8, f::table(s, w, d, h), Mode::Free);
                maybe!(
                    0.5,
                    f::sofa(s, true),
                    if s.chance(0.5) {
                        Mode::Wall
                    } else {
                        Mode::Free
                    }
                );
                maybe!(0.45, f::fireplace(s), Mode::Wall);
                for _ in 0..2 {
                    maybe!(0.6, f::plant(s), Mode::Corner);
                }
                for _ in 0..s.int(1, 2) {
                    maybe!(0.9, f::picture(s), Mode::WallMounted(1.2, 1.5));
                }
            }
            RoomCategory::DiningRoom => {
                let (w, d) = (s.range(1.3, 2.0).min(long - 1.8), s.range(0.8, 1.0));
                let th = s.range(0.74, 0.78);
                let table = need!(f::table(s, w, d, th), Mode::Free);
                let mut chairs = 0;
                for _ in 0..s.int(2, 6) {
                    let c = f::chair(s);
                    chairs += self
                        .place(
                            c,
                            Mode::Around(
                                table,
                                [Some(Side::N), Some(Side::S), Some(Side::W), Some(Side::E)],
                            ),
                            room,
                            20,
                            s,
                        )
                        .is_some() as usize;
                }
                if chairs == 0 {
                    return false;
                }
                let (w, d, h) = (s.range(1.2, 1.8), s.range(0.42, 0.48), s.range(0.8, 0.9));
                maybe!(0.6, f::cabinet(s, w, d, h), Mode::Wall);
                maybe!(0.5, f::plant(s), Mode::Corner);
                for _ in 0..s.int(0, 2) {
                    maybe!(0.9, f::picture(s), Mode::WallMounted(1.2, 1.5));
                }
            }
            RoomCategory::Kitchen => {
                let sink = need!(f::sink(s, true), Mode::Wall);
                let w = s.range(1.2, 2.4).min(long - 1.0).max(0.8);
                let it = f::counter(s, w);
                let counter = match self.place(it, Mode::Beside(sink), room, 10, s) {
                    Some(c) => c,
                    None => need!(f::counter(s, w.min(1.4)), Mode::Wall),
                };
                let w2 = s.range(0.9, 1.8);
                maybe!(0.5, f::counter(s, w2), Mode::Wall);
                let (w, h) = (s.range(0.6, 0.9), s.range(1.9, 2.1));
                maybe!(0.6, f::cabinet(s, w, 0.6, h), Mode::Wall);
                if s.chance(p(0.6)) {
                    let front = counter.wall.map(Side::opposite);
                    for _ in 0..s.int(1, 3) {
                        let st = f::stool(s);
                        self.place(
                            st,
                            Mode::Around(counter, [front, None, None, None]),
                            room,
                            15,
                            s,
                        );
                    }
                }
                let e = s.range(0.7, 0.95);
                if let Some(t) = maybe!(0.3, f::table(s, e, e, 0.75), Mode::Free) {
                    for _ in 0..s.int(1, 2) {
                        let c = f::chair(s);
                        self.place(
                            c,
                            Mode::Around(
                                t,
                                [Some(Side::N), Some(Side::S), Some(Side::W), Some(Side::E)],
                            ),
                            room,
                            15,
                            s,
                        );
                    }
                }
                maybe!(0.3, f::plant(s), Mode::Corner);
            }
            RoomCategory::Bedroom => {
                let double = s.chance(0.6) && short > 2.9;
                let bed = need!(f::bed(s, double), Mode::Wall);
                let chest = need!(f::chest_of_drawers(s), Mode::Wall);
                let (w, h) = (s.range(1.0, 1.6), s.range(1.9, 2.1));
                maybe!(0.6, f::cabinet(s, w, 0.6, h), Mode::Wall);
                let host = if s.chance(0.6) { bed } else { chest };
                maybe!(0.6, f::clothes(s), Mode::On(host, None));
                maybe!(0.4, f::cushion(s), Mode::On(bed, Some(bed.turn)));
                let tw = s.range(0.5, 0.8);
                maybe!(
                    0.25,
                    f::tv_monitor(s, tw),
                    Mode::On(chest, Some(chest.turn))
                );
                for _ in 0..s.int(0, 2) {
                    maybe!(0.9, f::picture(s), Mode::WallMounted(1.2, 1.5));
                }
                maybe!(0.4, f::plant(s), Mode::Corner);
                maybe!(0.25, f::sofa(s, true), Mode::Wall);
                maybe!(0.12, f::gym_equipment(s), Mode::Free);
            }
            RoomCategory::Bathroom => {
                // The big fixtures first: they have the fewest places to go.
                let tub_w = s.range(1.5, 1.7).min(long - 0.1);
                let want_tub = long >= 2.0 && s.chance(0.6);
                let tub = if want_tub {
                    self.place(f::bathtub(s, tub_w), Mode::Wall, room, 60, s)
                } else {
                    None
                };
                let shower = if tub.is_none() || s.chance(p(0.25)) {
                    let sh = f::shower(s);
                    self.place(sh, Mode::Corner, room, 80, s)
                } else {
                    None
                };
                if tub.is_none() && shower.is_none() {
                    return false;
                }
                need!(f::toilet(s), Mode::Wall);
                need!(f::sink(s, false), Mode::Wall);
                // Towel rails hang above the fixtures.
                need!(f::towel(s), Mode::WallMounted(1.1, 1.2));
                maybe!(0.5, f::towel(s), Mode::WallMounted(1.1, 1.2));
                let w = s.range(0.4, 0.6);
                maybe!(
                    0.3,
                    f::cabinet(s, w, 0.25, 0.6),
                    Mode::WallMounted(1.4, 1.5)
                );
                maybe!(0.2, f::plant(s), Mode::Corner);
            }
            RoomCategory::Office => {
                let (w, d) = (s.range(1.1, 1.6), s.range(0.6, 0.75));
                let desk = need!(f::table(s, w, d, 0.75), Mode::Wall);
                let front = desk.wall.map(Side::opposite);
                maybe!(
                    0.95,
                    f::chair(s),
                    Mode::Around(desk, [front, None, None, None])
                );
                let tw = s.range(0.5, 0.7);
                maybe!(0.8, f::tv_monitor(s, tw), Mode::On(desk, Some(desk.turn)));
                let (w, d, h) = (s.range(0.8, 1.2), s.range(0.35, 0.45), s.range(1.8, 2.0));
                maybe!(0.7, f::cabinet(s, w, d, h), Mode::Wall);
                maybe!(0.35, f::gym_equipment(s), Mode::Free);
                maybe!(0.5, f::plant(s), Mode::Corner);
                for _ in 0..s.int(0, 2) {
                    maybe!(0.9, f::picture(s), Mode::WallMounted(1.2, 1.5));
                }
                maybe!(0.3, f::sofa(s, true), Mode::Wall);
            }
            RoomCategory::Hallway => {
                for _ in 0..s.int(1, 3) {
                    maybe!(0.9, f::picture(s), Mode::WallMounted(1.2, 1.5));
                }
                maybe!(0.4, f::plant(s), Mode::Corner);
                maybe!(0.5, f::bench(s), Mode::Wall);
                let (w, h) = (s.range(0.6, 1.0), s.range(0.8, 1.0));
                maybe!(0.4, f::cabinet(s, w, 0.35, h), Mode::Wall);
                maybe!(0.15, f::chest_of_drawers(s), Mode::Wall);
            }
            _ => {}
        }
        // Small pickable objects on this room's receptacles.
        let hosts: Vec<Placed> = self
            .placed
            .iter()
            .filter(|pl| {
                let o = &self.objects[pl.index];
                o.room == Some(room.index as u32)
                    && o.receptacle
                    && !matches!(o.category, ObjectCategory::Sofa | ObjectCategory::Seating)
            })
            .copied()
            .collect();
        let most = libm::ceilf(self.params.clutter * 3.0) as usize;
        for host in hosts {
            for _ in 0..s.int(0, most) {
                let it = f::pickable(s);
                self.place(it, Mode::On(host, None), room, 10, s);
            }
        }
        true
    }
}
