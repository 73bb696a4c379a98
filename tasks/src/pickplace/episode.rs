//! Pick-and-Place episodes: Habitat-Web's `PickPlaceDataset-v1` schema
//! (`reference/habitat_web.md` §1.7 and §3), instructions and their tokens,
//! and episode generation on homeseek scenes.

use homeseek_geometry::InstanceId;
use std::collections::BTreeMap;

use homeseek_geometry::math::{Point3, Pose, Vector3, quat_to_xyzw, yaw_rotation};
use homeseek_geometry::{ObjectCategory, Scene};
use homeseek_nav::NavMesh;
use homeseek_physics::{PhysicsSettings, PhysicsWorld};
use rand_core::Rng;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::TaskError;
use crate::schema::{DatasetLimits, ReplayStep, SCHEMA_VERSION, check_schema, gzip, parse_json_gz};

/// An object of a Pick-and-Place episode (the one to move, or the receptacle).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceObject {
    /// Its id: homeseek writes the scene's instance id.
    pub object_id: InstanceId,
    /// Habitat-Web's object config path; homeseek writes `"homeseek/<category>"`.
    pub object_template: String,
    /// Its position.
    pub position: [f32; 3],
    /// Its rotation `[x, y, z, w]`.
    pub rotation: [f32; 4],
    /// `"DYNAMIC"` for the object, `"STATIC"` for scene furniture.
    #[serde(default)]
    pub motion_type: Option<String>,
    /// Whether it is the receptacle.
    #[serde(default)]
    pub is_receptacle: bool,
    /// Other fields, kept.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

/// An instruction and its tokens.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Instruction {
    /// `"place the mug on the table"` (lower case, as Habitat-Web's parser).
    pub instruction_text: String,
    /// Token ids in the dataset's vocabulary, padded with 0 to [`INSTRUCTION_TOKENS`].
    #[serde(default)]
    pub instruction_tokens: Vec<u32>,
}

/// A Pick-and-Place episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceEpisode {
    /// Its id.
    pub episode_id: String,
    /// The scene.
    pub scene_id: String,
    /// Start position on the navmesh.
    pub start_position: [f32; 3],
    /// Start rotation `[x, y, z, w]`.
    pub start_rotation: [f32; 4],
    /// The object (first) and the receptacle.
    pub objects: Vec<PickPlaceObject>,
    /// What to do.
    pub instruction: Instruction,
    /// A demonstration, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_replay: Option<Vec<ReplayStep>>,
    /// Other fields (`goals`, `info`, ...), kept.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

impl crate::env::TaskEpisode for PickPlaceEpisode {
    fn episode_id(&self) -> &str {
        &self.episode_id
    }
    fn reference_replay(&self) -> Option<&[ReplayStep]> {
        self.reference_replay.as_deref()
    }
}

impl PickPlaceEpisode {
    fn find(&self, receptacle: bool) -> Result<&PickPlaceObject, TaskError> {
        self.objects
            .iter()
            .find(|o| o.is_receptacle == receptacle)
            .ok_or_else(|| TaskError::InvalidEpisode {
                episode: self.episode_id.clone(),
                problem: format!(
                    "no {} among its objects",
                    if receptacle {
                        "receptacle"
                    } else {
                        "object to move"
                    }
                ),
            })
    }

    /// The object to move.
    pub fn object(&self) -> Result<&PickPlaceObject, TaskError> {
        self.find(false)
    }

    /// The receptacle.
    pub fn receptacle(&self) -> Result<&PickPlaceObject, TaskError> {
        self.find(true)
    }
}

/// A Pick-and-Place dataset file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct PickPlaceDataset {
    /// homeseek's schema version.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub homeseek_schema: Option<u32>,
    /// `{"sentences": [...]}`: every instruction, for the vocabulary.
    #[serde(default)]
    pub instruction_vocab: Value,
    /// The episodes.
    #[serde(default)]
    pub episodes: Vec<PickPlaceEpisode>,
    /// Other fields, kept.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

impl PickPlaceDataset {
    /// Parses `.json.gz` bytes (or plain JSON) within the default
    /// [`DatasetLimits`].
    pub fn from_json_gz(bytes: &[u8], what: &str) -> Result<Self, TaskError> {
        Self::from_json_gz_within(bytes, what, &DatasetLimits::default())
    }

    /// Parses `.json.gz` bytes within `limits`; a newer `homeseek_schema`
    /// is refused.
    pub fn from_json_gz_within(
        bytes: &[u8],
        what: &str,
        limits: &DatasetLimits,
    ) -> Result<Self, TaskError> {
        let d: PickPlaceDataset = parse_json_gz(bytes, what, limits, "a Pick-and-Place dataset")?;
        check_schema(d.homeseek_schema, what)?;
        Ok(d)
    }

    /// Writes gzip-compressed JSON.
    pub fn to_json_gz(&self) -> Vec<u8> {
        gzip(&serde_json::to_vec(self).expect("datasets are plain data"))
    }
}

/// The instruction sensor's length (Habitat-Web's `InstructionSensor` is (11,)).
pub const INSTRUCTION_TOKENS: usize = 11;

/// homeseek's fixed instruction vocabulary: padding, unknown, the first
/// phrasing's words, every category name's words, then the other
/// phrasings' words. Token ids are indices into it, so they never depend on
/// which episodes a dataset holds (and the words added with the phrasings
/// came last, so the ids of the first phrasing's datasets never changed).
pub fn instruction_vocabulary() -> Vec<String> {
    let mut words: Vec<String> = ["<pad>", "<unk>", "place", "the", "on", "in"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut add = |w: &str| {
        if !words.iter().any(|x| x == w) {
            words.push(w.to_string());
        }
    };
    for c in ObjectCategory::ALL {
        for w in c.name().split('_') {
            add(w);
        }
    }
    for p in PHRASINGS {
        for w in p.split_whitespace().filter(|w| !w.starts_with('{')) {
            add(w);
        }
    }
    words
}

/// The instruction phrasings, `{object}`, `{prep}` ("on" or "in") and
/// `{receptacle}` filled in by [`instruction_text_with`]. The first is
/// Habitat-Web's one template; the last [`HELD_OUT_PHRASINGS`] are never
/// used for training episodes (the new-instructions split's).
pub const PHRASINGS: [&str; 6] = [
    "place the {object} {prep} the {receptacle}",
    "put the {object} {prep} the {receptacle}",
    "move the {object} to the {receptacle}",
    "bring the {object} over to the {receptacle}",
    "take the {object} and put it {prep} the {receptacle}",
    "set the {object} down {prep} the {receptacle}",
];

/// How many of [`PHRASINGS`], counted from the end, are held out of training.
pub const HELD_OUT_PHRASINGS: usize = 2;

/// Whether phrasing `k` of [`PHRASINGS`] is held out of training.
pub fn held_out_phrasing(k: usize) -> bool {
    k >= PHRASINGS.len() - HELD_OUT_PHRASINGS
}

/// Whether the object-receptacle category pair is held out of training (the
/// new-instructions split's pairs): a fixed quarter of all pairs, by an
/// FNV-1a hash of the two names, so every home and every run agrees and no
/// list has to be shipped. Each category on its own still appears in
/// training pairs (the paper's compositionally novel combinations; tested
/// for every pickable category and every receptacle the homes make).
///
/// ```
/// use homeseek_geometry::ObjectCategory as C;
/// use homeseek_tasks::held_out_pair;
/// let pairs: Vec<_> = [C::Mug, C::Book, C::Can].iter()
///     .flat_map(|&o| [C::Table, C::Counter, C::Bed].map(move |r| held_out_pair(o, r)))
///     .collect();
/// assert!(pairs.contains(&true) && pairs.contains(&false));
/// ```
pub fn held_out_pair(object: ObjectCategory, receptacle: ObjectCategory) -> bool {
    let mut h: u32 = 0x811c_9dc5;
    for b in object
        .name()
        .bytes()
        .chain(*b"/")
        .chain(receptacle.name().bytes())
    {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    h.is_multiple_of(4)
}

/// Tokens of an instruction: lower-cased words (underscores split) looked up
/// in [`instruction_vocabulary`], unknown words as 1, padded with 0 (or cut)
/// to [`INSTRUCTION_TOKENS`].
///
/// ```
/// use homeseek_tasks::instruction_tokens;
/// let t = instruction_tokens("Place the mug on the table");
/// assert_eq!(t.len(), 11);
/// assert_eq!(&t[..2], &[2, 3]); // "place", "the"
/// assert_eq!(t[6], 0);          // padding
/// ```
pub fn instruction_tokens(text: &str) -> Vec<u32> {
    let vocab = instruction_vocabulary();
    let mut out: Vec<u32> = text
        .to_lowercase()
        .split(|c: char| c.is_whitespace() || c == '_')
        .filter(|w| !w.is_empty())
        .map(|w| vocab.iter().position(|v| v == w).unwrap_or(1) as u32)
        .collect();
    out.resize(INSTRUCTION_TOKENS, 0);
    out
}

/// `"place the <object> on|in the <receptacle>"`: "in" for receptacles named
/// bowl, cube, bin or basket (Habitat-Web's `use_in_for_receptacle`).
pub fn instruction_text(object: ObjectCategory, receptacle: ObjectCategory) -> String {
    instruction_text_with(object, receptacle, 0)
}

/// The instruction in phrasing `k` of [`PHRASINGS`] (taken modulo their
/// number).
///
/// ```
/// use homeseek_geometry::ObjectCategory as C;
/// use homeseek_tasks::instruction_text_with;
/// assert_eq!(instruction_text_with(C::Mug, C::Counter, 0), "place the mug on the counter");
/// assert_eq!(instruction_text_with(C::Mug, C::Counter, 4), "take the mug and put it on the counter");
/// assert_eq!(instruction_text_with(C::Book, C::ChestOfDrawers, 2), "move the book to the chest of drawers");
/// ```
pub fn instruction_text_with(
    object: ObjectCategory,
    receptacle: ObjectCategory,
    k: usize,
) -> String {
    let r = receptacle.name().replace('_', " ");
    let prep = if ["bowl", "cube", "bin", "basket"]
        .iter()
        .any(|w| r.contains(w))
    {
        "in"
    } else {
        "on"
    };
    PHRASINGS[k % PHRASINGS.len()]
        .replace("{object}", &object.name().replace('_', " "))
        .replace("{prep}", prep)
        .replace("{receptacle}", &r)
}

/// Which instructions a generated dataset draws from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InstructionSet {
    /// Habitat-Web's one phrasing ("place the ... on the ..."), every pair.
    #[default]
    Template,
    /// The training instructions: phrasings and pairs not held out.
    Seen,
    /// The new-instructions split: held-out pairs in held-out phrasings
    /// ([`held_out_pair`], [`held_out_phrasing`]).
    Unseen,
}

impl InstructionSet {
    /// Whether a pair may be drawn.
    pub fn allows(self, object: ObjectCategory, receptacle: ObjectCategory) -> bool {
        match self {
            InstructionSet::Template => true,
            InstructionSet::Seen => !held_out_pair(object, receptacle),
            InstructionSet::Unseen => held_out_pair(object, receptacle),
        }
    }

    /// The phrasings it draws from.
    pub fn phrasings(self) -> core::ops::Range<usize> {
        let split = PHRASINGS.len() - HELD_OUT_PHRASINGS;
        match self {
            InstructionSet::Template => 0..1,
            InstructionSet::Seen => 0..split,
            InstructionSet::Unseen => split..PHRASINGS.len(),
        }
    }
}

/// The rules of Pick-and-Place episode generation.
#[derive(Clone, Debug, PartialEq)]
pub struct PickPlaceGenParams {
    /// Geodesic between the object and the receptacle (navmesh-snapped), at
    /// least (2 m; Habitat-Web's MP3D houses used 5 m).
    pub min_object_distance: f32,
    /// ... at most (30 m).
    pub max_object_distance: f32,
    /// Geodesic from the start to the object, at least (1 m).
    pub min_start_distance: f32,
    /// The start's island radius, at least (1.5 m).
    pub island_radius_limit: f32,
    /// Draws per episode before giving up (1000).
    pub max_tries: usize,
    /// The pairs and phrasings drawn from ([`InstructionSet::Template`]).
    pub instructions: InstructionSet,
    /// Start the object at a random free spot on another receptacle's
    /// surface (the paper's randomised initialisations) instead of where
    /// the home has it (false). Receptacles are the home's furniture and
    /// stay where it has them: the navmesh is built around them.
    pub randomize_object: bool,
}

impl Default for PickPlaceGenParams {
    fn default() -> Self {
        PickPlaceGenParams {
            min_object_distance: 2.0,
            max_object_distance: 30.0,
            min_start_distance: 1.0,
            island_radius_limit: 1.5,
            max_tries: 1000,
            instructions: InstructionSet::Template,
            randomize_object: false,
        }
    }
}

fn unit<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// `count` Pick-and-Place episodes in a scene: a pickable object where the
/// scene has it (on a real surface), a receptacle other than what it rests
/// on whose declared surface is large enough for the object's footprint,
/// their navmesh-snapped positions within the geodesic limits, a start on a
/// large island at least `min_start_distance` from the object, random yaw.
pub fn pickplace_dataset<R: Rng + ?Sized>(
    scene: &Scene,
    nav: &NavMesh,
    scene_id: &str,
    count: usize,
    params: &PickPlaceGenParams,
    rng: &mut R,
) -> Result<PickPlaceDataset, TaskError> {
    let objects: Vec<_> = scene.objects.iter().filter(|o| o.pickable).collect();
    let receptacles: Vec<_> = scene
        .objects
        .iter()
        .filter(|o| o.receptacle && !o.pickable && !o.surfaces.is_empty())
        .collect();
    let fail = |problem: String| TaskError::Generation {
        scene: scene_id.into(),
        problem,
    };
    if objects.is_empty() || receptacles.is_empty() {
        return Err(fail(format!(
            "needs pickable objects and receptacles with surfaces (has {} and {})",
            objects.len(),
            receptacles.len()
        )));
    }
    let snap = |p: &Point3| nav.snap_point(p);
    // The home's physics, to test that a random spot is free.
    let world = if params.randomize_object {
        Some(PhysicsWorld::from_scene(scene, PhysicsSettings::default())?)
    } else {
        None
    };
    let mut episodes = Vec::new();
    let mut sentences = Vec::new();
    let mut tries = 0;
    while episodes.len() < count {
        tries += 1;
        if tries > params.max_tries * count.max(1) {
            return Err(fail(format!(
                "found {} of {count} episodes in {tries} draws",
                episodes.len()
            )));
        }
        let o = objects[(rng.next_u32() as usize) % objects.len()];
        let r = receptacles[(rng.next_u32() as usize) % receptacles.len()];
        if !params.instructions.allows(o.category, r.category) {
            continue;
        }
        // Where the object starts: where the home has it, or a random free
        // spot on another receptacle.
        let placed = match world.as_ref() {
            None => None,
            Some(world) => {
                let hosts: Vec<_> = receptacles
                    .iter()
                    .filter(|h| h.instance_id != r.instance_id)
                    .collect();
                if hosts.is_empty() {
                    continue;
                }
                let host = hosts[(rng.next_u32() as usize) % hosts.len()];
                match random_spot(world, o, host, rng) {
                    Some(p) => Some((host.instance_id, p)),
                    None => continue,
                }
            }
        };
        let support = placed.map_or(o.support, |(h, _)| homeseek_geometry::Support::Object(h));
        if homeseek_geometry::Support::Object(r.instance_id) == support {
            continue;
        }
        let (oe, re) = (
            o.aabb.extents(),
            r.surfaces.iter().map(|s| s.aabb.extents()),
        );
        let fits = re
            .into_iter()
            .any(|e| e.x.min(e.z) >= oe.x.max(oe.z) + 0.04);
        if !fits {
            continue;
        }
        // The object's box centre where it starts.
        let shift = placed.map_or(Vector3::zeros(), |(_, p)| {
            p.translation.vector - o.obb.center.coords
        });
        let o_center = o.aabb.center() + shift;
        let (Some(op), Some(rp)) = (snap(&o_center)?, snap(&r.aabb.center())?) else {
            continue;
        };
        let Some(between) = nav.find_path(&op, &rp)? else {
            continue;
        };
        if between.length < params.min_object_distance
            || between.length > params.max_object_distance
        {
            continue;
        }
        let start = nav.random_navigable_point(rng, None)?.point;
        if nav.island_radius_at(&start)? < params.island_radius_limit {
            continue;
        }
        let Some(to_object) = nav.find_path(&start, &op)? else {
            continue;
        };
        if to_object.length < params.min_start_distance {
            continue;
        }
        let yaw = unit(rng) * core::f32::consts::TAU;
        let phrasings = params.instructions.phrasings();
        let k = if phrasings.len() > 1 {
            phrasings.start + (rng.next_u32() as usize) % phrasings.len()
        } else {
            phrasings.start
        };
        let text = instruction_text_with(o.category, r.category, k);
        let object_record = |ob: &homeseek_geometry::SceneObject, receptacle: bool| {
            let c = if receptacle {
                ob.obb.center
            } else {
                ob.obb.center + shift
            };
            PickPlaceObject {
                object_id: ob.instance_id,
                object_template: format!("homeseek/{}", ob.category.name()),
                position: [c.x, c.y, c.z],
                rotation: quat_to_xyzw(&ob.obb.rotation),
                motion_type: Some(if receptacle { "STATIC" } else { "DYNAMIC" }.into()),
                is_receptacle: receptacle,
                extra: BTreeMap::new(),
            }
        };
        let mut extra = BTreeMap::new();
        extra.insert(
            "info".to_string(),
            serde_json::json!({
                "geodesic_distance": to_object.length + between.length,
                "object_to_receptacle_geodesic": between.length,
                "phrasing": k,
            }),
        );
        sentences.push(text.clone());
        episodes.push(PickPlaceEpisode {
            episode_id: episodes.len().to_string(),
            scene_id: scene_id.into(),
            start_position: [start.x, start.y, start.z],
            start_rotation: quat_to_xyzw(&yaw_rotation(yaw)),
            objects: vec![object_record(o, false), object_record(r, true)],
            instruction: Instruction {
                instruction_tokens: instruction_tokens(&text),
                instruction_text: text,
            },
            reference_replay: None,
            extra,
        });
    }
    sentences.sort();
    sentences.dedup();
    Ok(PickPlaceDataset {
        homeseek_schema: Some(SCHEMA_VERSION),
        instruction_vocab: serde_json::json!({ "sentences": sentences }),
        episodes,
        extra: BTreeMap::new(),
    })
}

/// A random free spot for `object` on one of `host`'s surfaces, in the
/// object's own orientation: its footprint 3 cm inside the surface's edges,
/// its bottom 2 mm above it, its hull clear of everything in the home's
/// physics (other objects where the home has them included); `None` when
/// the draw does not fit.
fn random_spot<R: Rng + ?Sized>(
    world: &PhysicsWorld,
    object: &homeseek_geometry::SceneObject,
    host: &homeseek_geometry::SceneObject,
    rng: &mut R,
) -> Option<Pose> {
    let surface = &host.surfaces[(rng.next_u32() as usize) % host.surfaces.len()];
    let (s, e) = (surface.aabb, object.aabb.extents());
    let margin = 0.03;
    let (x0, x1) = (s.min.x + e.x * 0.5 + margin, s.max.x - e.x * 0.5 - margin);
    let (z0, z1) = (s.min.z + e.z * 0.5 + margin, s.max.z - e.z * 0.5 - margin);
    let (u, v) = (unit(rng), unit(rng));
    if x0 > x1 || z0 > z1 {
        return None;
    }
    // Box centre on the surface, then the obb's centre at the same offset.
    let c = object.aabb.center();
    let x = x0 + (x1 - x0) * u;
    let z = z0 + (z1 - z0) * v;
    let y = surface.height() + (c.y - object.aabb.min.y) + 0.002;
    let at = object.obb.center + (Point3::new(x, y, z) - c);
    let pose = Pose::from_parts(at.coords.into(), object.obb.rotation);
    world
        .object_overlap_at(object.instance_id, &pose)
        .is_none()
        .then_some(pose)
}
