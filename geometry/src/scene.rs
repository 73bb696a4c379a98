//! Scenes: static geometry plus semantics (levels, rooms, objects).

use crate::instance::InstanceId;
use alloc::collections::BTreeMap;
use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
use core::ops::Range;

use crate::aabb::Aabb;
use crate::category::{ObjectCategory, RoomCategory};
use crate::error::GeometryError;
use crate::math::{Point3, is_finite_point};
use crate::mesh::TriMesh;
use crate::obb::Obb;

/// One storey of a building.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Level {
    /// Index, 0 for the ground floor.
    pub index: u32,
    /// Height of the walkable floor (metres).
    pub floor_y: f32,
    /// Height of the ceiling (metres).
    pub ceiling_y: f32,
}

/// A room: a typed region of one level, described by its box.
///
/// The paper's goal-room time (GRTS) and peek metrics ask "which room is the
/// agent in"; [`Scene::room_at`] answers with these boxes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Room {
    /// Room id, unique in the scene.
    pub id: u32,
    /// What kind of room.
    pub category: RoomCategory,
    /// The level it is on.
    pub level: u32,
    /// Its region, from the floor to the ceiling.
    pub aabb: Aabb,
}

/// What an object rests on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    /// Unknown or not applicable (architecture, imported scenes).
    Unknown,
    /// Stands on the floor.
    Floor,
    /// Hangs on a wall.
    Wall,
    /// Rests on another object's surface (the instance id).
    Object(InstanceId),
}

/// A flat, horizontal surface objects can be placed on: `aabb.min.y == aabb.max.y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// The surface's rectangle at its height.
    pub aabb: Aabb,
}

impl Surface {
    /// The surface's height.
    pub fn height(&self) -> f32 {
        self.aabb.max.y
    }
}

/// A semantic object: an instance of a category with its boxes and flags.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    /// The instance id its triangles carry and the semantic sensor reports (never 0).
    pub instance_id: InstanceId,
    /// Its category.
    pub category: ObjectCategory,
    /// Axis-aligned bounds.
    pub aabb: Aabb,
    /// Gravity-aligned oriented bounds.
    pub obb: Obb,
    /// The room it lies in (`None` for walls and other shared architecture).
    pub room: Option<u32>,
    /// The level it is on.
    pub level: u32,
    /// Can be picked up with the magic pointer.
    pub pickable: bool,
    /// Other objects may be placed on it.
    pub receptacle: bool,
    /// What it rests on.
    pub support: Support,
    /// Its placement surfaces (receptacles only).
    pub surfaces: Vec<Surface>,
    /// Its triangles: a contiguous range of the scene mesh.
    pub triangles: Range<usize>,
}

/// A scene: one triangle mesh for the static geometry, plus its semantics.
///
/// Invariants, checked by [`Scene::validate`]: the mesh is valid; instance ids
/// are unique and non-zero; each object's triangle range lies in the mesh and
/// every triangle in it carries the object's id; rooms and objects name
/// levels and rooms that exist; boxes are finite.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// A short name (used for file names, `<name>.glb`).
    pub name: String,
    /// All static geometry.
    pub mesh: TriMesh,
    /// Storeys, by index.
    pub levels: Vec<Level>,
    /// Rooms.
    pub rooms: Vec<Room>,
    /// Objects, architecture included, sorted by instance id.
    pub objects: Vec<SceneObject>,
    /// Where third-party models in the scene come from, with their authors
    /// and licences (empty for homeseek's own geometry).
    pub credits: Vec<ModelCredit>,
}

/// A third-party model used in a scene: what it is, who made it, under
/// which licence, and which objects are made from it. Licences such as
/// CC-BY require this attribution wherever the scene is shown.
///
/// ```
/// use homeseek_geometry::{InstanceId, ModelCredit};
/// let c = ModelCredit {
///     model: "Blend Swap CC-0#armchair".into(),
///     name: "Armchair".into(),
///     creator: "Absfrm".into(),
///     license: "Public domain".into(),
///     source: "BlendSwap-CC-0.sh3f".into(),
///     instances: vec![InstanceId(7)],
/// };
/// assert_eq!(c.attribution(), "Armchair by Absfrm (Public domain), from BlendSwap-CC-0.sh3f");
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModelCredit {
    /// The model's id in its catalogue.
    pub model: String,
    /// Its display name.
    pub name: String,
    /// Its author.
    pub creator: String,
    /// Its licence, as the catalogue states it.
    pub license: String,
    /// The catalogue or file it came from.
    pub source: String,
    /// The scene objects made from it, ascending.
    pub instances: Vec<InstanceId>,
}

impl ModelCredit {
    /// One line of attribution: name, author, licence and source.
    pub fn attribution(&self) -> String {
        format!(
            "{} by {} ({}), from {}",
            self.name, self.creator, self.license, self.source
        )
    }
}

/// Counts that describe a scene (what `homeseek scene info` prints).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSummary {
    /// Scene name.
    pub name: String,
    /// Number of triangles.
    pub triangles: usize,
    /// Number of vertices.
    pub vertices: usize,
    /// Number of levels.
    pub levels: usize,
    /// Bounds of the whole mesh.
    pub bounds: Aabb,
    /// Rooms per category.
    pub rooms: BTreeMap<RoomCategory, usize>,
    /// Objects per category (architecture included).
    pub objects: BTreeMap<ObjectCategory, usize>,
    /// How many objects are pickable.
    pub pickable: usize,
    /// How many objects are receptacles.
    pub receptacles: usize,
}

impl Scene {
    /// The object with this instance id.
    pub fn object(&self, instance_id: InstanceId) -> Option<&SceneObject> {
        self.objects
            .binary_search_by_key(&instance_id, |o| o.instance_id)
            .ok()
            .map(|i| &self.objects[i])
    }

    /// The category of an instance id (what a semantic pixel means).
    pub fn category_of(&self, instance_id: InstanceId) -> Option<ObjectCategory> {
        self.object(instance_id).map(|o| o.category)
    }

    /// The room with this id.
    pub fn room(&self, id: u32) -> Option<&Room> {
        self.rooms.iter().find(|r| r.id == id)
    }

    /// The room containing `p`, if any (the first, should boxes overlap).
    ///
    /// ```
    /// use homeseek_geometry::{procgen::{HomeParams, generate_home}, Point3};
    /// let scene = generate_home(&HomeParams::default(), 3).unwrap();
    /// let room = &scene.rooms[0];
    /// assert_eq!(scene.room_at(&room.aabb.center()).unwrap().id, room.id);
    /// ```
    pub fn room_at(&self, p: &Point3) -> Option<&Room> {
        self.rooms.iter().find(|r| r.aabb.contains_point(p))
    }

    /// Objects of one category.
    pub fn objects_of(&self, category: ObjectCategory) -> impl Iterator<Item = &SceneObject> {
        self.objects.iter().filter(move |o| o.category == category)
    }

    /// The counts `homeseek scene info` prints.
    pub fn summary(&self) -> SceneSummary {
        let mut rooms = BTreeMap::new();
        for r in &self.rooms {
            *rooms.entry(r.category).or_insert(0) += 1;
        }
        let mut objects = BTreeMap::new();
        for o in &self.objects {
            *objects.entry(o.category).or_insert(0) += 1;
        }
        SceneSummary {
            name: self.name.clone(),
            triangles: self.mesh.num_triangles(),
            vertices: self.mesh.num_vertices(),
            levels: self.levels.len(),
            bounds: self.mesh.aabb(),
            rooms,
            objects,
            pickable: self.objects.iter().filter(|o| o.pickable).count(),
            receptacles: self.objects.iter().filter(|o| o.receptacle).count(),
        }
    }

    /// Writes each object's instance id onto its triangle range (after an
    /// import that had ranges but no per-triangle ids).
    pub fn stamp_instances(&mut self) -> Result<(), GeometryError> {
        let n = self.mesh.num_triangles();
        for o in &self.objects {
            if o.triangles.end > n || o.triangles.start > o.triangles.end {
                return Err(GeometryError::InvalidScene(format!(
                    "object {} ({}) names triangles {:?} but the mesh has {n}",
                    o.instance_id, o.category, o.triangles
                )));
            }
            self.mesh.triangle_instances[o.triangles.clone()].fill(o.instance_id);
        }
        Ok(())
    }

    /// The scene with its mesh [`TriMesh::subdivided`]: the same surfaces,
    /// rooms and objects in four times the triangles (each object's range
    /// scaled, since every triangle becomes four consecutive ones).
    ///
    /// ```
    /// use homeseek_geometry::procgen::{generate_home, HomeParams};
    /// let home = generate_home(&HomeParams::default(), 1).unwrap();
    /// let dense = home.subdivided();
    /// dense.validate().unwrap();
    /// assert_eq!(dense.mesh.num_triangles(), 4 * home.mesh.num_triangles());
    /// ```
    pub fn subdivided(&self) -> Scene {
        let mut out = self.clone();
        out.mesh = self.mesh.subdivided();
        for o in &mut out.objects {
            o.triangles = o.triangles.start * 4..o.triangles.end * 4;
        }
        out
    }

    /// A 64-bit FNV-1a hash of everything in the scene, bit for bit: mesh,
    /// semantics and name. Equal scenes give equal fingerprints; homeseek uses
    /// it to check that a seed makes the same home on every target.
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv(0xcbf2_9ce4_8422_2325);
        h.bytes(self.name.as_bytes());
        let m = &self.mesh;
        for p in &m.positions {
            h.f32s(&[p.x, p.y, p.z]);
        }
        for c in &m.colors {
            h.bytes(c);
        }
        for uv in m.uvs.iter().flatten() {
            h.f32s(uv);
        }
        for (t, id) in m.triangles.iter().zip(&m.triangle_instances) {
            h.u32s(t);
            h.u32s(&[id.get()]);
        }
        for l in &self.levels {
            h.u32s(&[l.index]);
            h.f32s(&[l.floor_y, l.ceiling_y]);
        }
        for r in &self.rooms {
            h.u32s(&[r.id, r.category as u32, r.level]);
            h.aabb(&r.aabb);
        }
        for o in &self.objects {
            h.u32s(&[
                o.instance_id.get(),
                o.category as u32,
                o.room.map_or(u32::MAX, |r| r),
                o.level,
            ]);
            h.u32s(&[
                o.pickable as u32,
                o.receptacle as u32,
                o.triangles.start as u32,
                o.triangles.end as u32,
            ]);
            h.u32s(&[match o.support {
                Support::Unknown => u32::MAX,
                Support::Floor => u32::MAX - 1,
                Support::Wall => u32::MAX - 2,
                Support::Object(id) => id.get(),
            }]);
            h.aabb(&o.aabb);
            h.f32s(&[o.obb.center.x, o.obb.center.y, o.obb.center.z]);
            h.f32s(o.obb.half_extents.as_slice());
            h.f32s(o.obb.rotation.coords.as_slice());
            for s in &o.surfaces {
                h.aabb(&s.aabb);
            }
        }
        h.0
    }

    /// Checks every invariant listed on [`Scene`].
    pub fn validate(&self) -> Result<(), GeometryError> {
        let bad = |m: String| Err(GeometryError::InvalidScene(m));
        self.mesh.validate()?;
        for (i, l) in self.levels.iter().enumerate() {
            if l.index as usize != i {
                return bad(format!("level {i} has index {}", l.index));
            }
            if !(l.floor_y.is_finite() && l.ceiling_y.is_finite() && l.floor_y < l.ceiling_y) {
                return bad(format!(
                    "level {i} floor {} / ceiling {} is not a valid storey",
                    l.floor_y, l.ceiling_y
                ));
            }
        }
        let finite_box =
            |b: &Aabb| is_finite_point(&b.min) && is_finite_point(&b.max) && !b.is_empty();
        let mut room_ids = Vec::new();
        for r in &self.rooms {
            if r.level as usize >= self.levels.len() {
                return bad(format!(
                    "room {} is on level {} which does not exist",
                    r.id, r.level
                ));
            }
            if !finite_box(&r.aabb) {
                return bad(format!("room {} has an empty or non-finite box", r.id));
            }
            room_ids.push(r.id);
        }
        room_ids.sort_unstable();
        if room_ids.windows(2).any(|w| w[0] == w[1]) {
            return bad("two rooms share an id".into());
        }
        let n = self.mesh.num_triangles();
        let mut prev = None;
        for o in &self.objects {
            let id = o.instance_id;
            if id == InstanceId::NONE {
                return bad(format!(
                    "a {} object has instance id 0, which means 'no object'",
                    o.category
                ));
            }
            if prev.is_some_and(|p| p >= id) {
                return bad(format!(
                    "objects are not sorted by unique instance id at {id}"
                ));
            }
            prev = Some(id);
            if !finite_box(&o.aabb) || !is_finite_point(&o.obb.center) {
                return bad(format!(
                    "object {id} ({}) has an empty or non-finite box",
                    o.category
                ));
            }
            if let Some(r) = o.room
                && room_ids.binary_search(&r).is_err()
            {
                return bad(format!("object {id} is in room {r} which does not exist"));
            }
            if o.level as usize >= self.levels.len().max(1) {
                return bad(format!(
                    "object {id} is on level {} which does not exist",
                    o.level
                ));
            }
            if let Support::Object(s) = o.support
                && self.object(s).is_none()
            {
                return bad(format!(
                    "object {id} rests on object {s} which does not exist"
                ));
            }
            if o.triangles.start > o.triangles.end || o.triangles.end > n {
                return bad(format!(
                    "object {id} names triangles {:?} but the mesh has {n}",
                    o.triangles
                ));
            }
            if let Some(t) = o
                .triangles
                .clone()
                .find(|&t| self.mesh.triangle_instances[t] != id)
            {
                return bad(format!(
                    "triangle {t} lies in object {id}'s range but carries instance {}",
                    self.mesh.triangle_instances[t]
                ));
            }
        }
        for c in &self.credits {
            if let Some(id) = c.instances.iter().find(|&&id| self.object(id).is_none()) {
                return bad(format!(
                    "the credit for {:?} names object {id}, which does not exist",
                    c.model
                ));
            }
        }
        Ok(())
    }
}

/// FNV-1a, 64-bit: small, portable and stable across versions.
struct Fnv(u64);

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn u32s(&mut self, v: &[u32]) {
        for x in v {
            self.bytes(&x.to_le_bytes());
        }
    }
    fn f32s(&mut self, v: &[f32]) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
    fn aabb(&mut self, b: &Aabb) {
        self.f32s(&[b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z]);
    }
}
