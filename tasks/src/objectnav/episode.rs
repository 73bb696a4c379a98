//! ObjectNav episodes and datasets in Habitat's json.gz schema
//! (`ObjectNav-v1`, with `reference_replay` as `-v2`), so Habitat's and
//! Habitat-Web's files load here and homeseek's load there.

use homeseek_geometry::InstanceId;
use std::collections::BTreeMap;

use homeseek_geometry::math::{Point3, Rotation, quat_from_xyzw};
use homeseek_geometry::{CategoryMap, ObjectCategory};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::TaskError;
use crate::schema::{
    AgentStateRecord, DatasetLimits, ReplayStep, SCHEMA_VERSION, check_schema, gzip, parse_json_gz,
};

/// A navigable position from which a goal object is visible.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewPoint {
    /// The agent's pose there, facing the object.
    pub agent_state: AgentStateRecord,
    /// Habitat's visibility score (homeseek: the fraction of sample rays
    /// from the camera that reach the object).
    pub iou: f32,
}

/// One goal instance (an element of `goals_by_category`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectGoal {
    /// The object's box centre.
    pub position: [f32; 3],
    /// Unused by ObjectNav (`null`).
    #[serde(default)]
    pub radius: Option<f32>,
    /// Its instance id in the scene.
    pub object_id: InstanceId,
    /// A name (`"<level>_<room>_<id>"` in MP3D).
    #[serde(default)]
    pub object_name: Option<String>,
    /// Its category name.
    pub object_category: String,
    /// The room it is in, if known.
    #[serde(default)]
    pub room_id: Option<String>,
    /// The room's name, if known.
    #[serde(default)]
    pub room_name: Option<String>,
    /// Where it can be seen from.
    #[serde(default)]
    pub view_points: Vec<ViewPoint>,
    /// Other fields, kept.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

/// Episode facts computed when it was generated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct EpisodeInfo {
    /// Geodesic from the start to the nearest view point.
    #[serde(default)]
    pub geodesic_distance: Option<f32>,
    /// Euclidean distance from the start to the closest goal's centre.
    #[serde(default)]
    pub euclidean_distance: Option<f32>,
    /// That goal's instance id.
    #[serde(default)]
    pub closest_goal_object_id: Option<InstanceId>,
    /// Other fields, kept.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

/// An ObjectNav episode (`ObjectNav-v1`, with `reference_replay` as `-v2`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectNavEpisode {
    /// Its id. Habitat's loader overwrites it with the index in the file;
    /// homeseek keeps what the file says.
    pub episode_id: String,
    /// The scene, e.g. `"homeseek/home_000007.glb"` or `"mp3d/x8F5xyUWy9e/x8F5xyUWy9e.glb"`.
    pub scene_id: String,
    /// Start position, on the navmesh.
    pub start_position: [f32; 3],
    /// Start rotation `[x, y, z, w]`, yaw only.
    pub start_rotation: [f32; 4],
    /// The goal category's name in the dataset.
    pub object_category: String,
    /// Generation facts.
    #[serde(default)]
    pub info: Option<EpisodeInfo>,
    /// Goals written inline; empty when they come from `goals_by_category`.
    #[serde(default)]
    pub goals: Vec<ObjectGoal>,
    /// Unused (`null`).
    #[serde(default)]
    pub start_room: Option<Value>,
    /// Habitat's stored action lists (kept, not interpreted).
    #[serde(default)]
    pub shortest_paths: Option<Value>,
    /// A demonstration: the action and state per step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_replay: Option<Vec<ReplayStep>>,
    /// Other fields (`scene_dataset_config`, `is_thda`, ...), kept.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

impl crate::env::TaskEpisode for ObjectNavEpisode {
    fn episode_id(&self) -> &str {
        &self.episode_id
    }
    fn reference_replay(&self) -> Option<&[ReplayStep]> {
        self.reference_replay.as_deref()
    }
}

impl ObjectNavEpisode {
    /// The start position, checked finite.
    pub fn start(&self) -> Result<(Point3, Rotation), TaskError> {
        let p = self.start_position;
        let bad = |problem: String| TaskError::InvalidEpisode {
            episode: self.episode_id.clone(),
            problem,
        };
        if !p.iter().all(|v| v.is_finite()) {
            return Err(bad(format!("start_position {p:?} is not finite")));
        }
        let q = quat_from_xyzw(self.start_rotation).ok_or_else(|| {
            bad(format!(
                "start_rotation {:?} is not a rotation",
                self.start_rotation
            ))
        })?;
        Ok((Point3::new(p[0], p[1], p[2]), q))
    }

    /// The scene's file name (`basename(scene_id)`), the key prefix of
    /// `goals_by_category`.
    pub fn scene_basename(&self) -> &str {
        self.scene_id.rsplit('/').next().unwrap_or(&self.scene_id)
    }

    /// The key of this episode's goals in `goals_by_category`.
    pub fn goals_key(&self) -> String {
        format!("{}_{}", self.scene_basename(), self.object_category)
    }

    /// Every view point of every goal, as positions.
    pub fn view_points(&self) -> Vec<Point3> {
        self.goals
            .iter()
            .flat_map(|g| g.view_points.iter())
            .map(|v| {
                let p = v.agent_state.position;
                Point3::new(p[0], p[1], p[2])
            })
            .collect()
    }
}

/// An ObjectNav dataset file: episodes, goals by category and the category maps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct ObjectNavDataset {
    /// homeseek's schema version (absent in Habitat's files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub homeseek_schema: Option<u32>,
    /// The episodes.
    #[serde(default)]
    pub episodes: Vec<ObjectNavEpisode>,
    /// `"<scene basename>_<category>"` → every instance of it in the scene.
    #[serde(default)]
    pub goals_by_category: BTreeMap<String, Vec<ObjectGoal>>,
    /// Category name → the `objectgoal` sensor's id.
    #[serde(default)]
    pub category_to_task_category_id: BTreeMap<String, u32>,
    /// Category name → mpcat40 index (MP3D files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub category_to_mp3d_category_id: Option<BTreeMap<String, u32>>,
    /// Category name → scene annotation id (HM3D files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub category_to_scene_annotation_category_id: Option<BTreeMap<String, u32>>,
    /// Other fields, kept.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

impl ObjectNavDataset {
    /// An empty dataset with a category table's maps (MP3D's 21 categories
    /// with their mpcat40 indices, HM3D's 6, ...).
    pub fn with_categories(map: &CategoryMap) -> Self {
        let mut d = ObjectNavDataset {
            homeseek_schema: Some(SCHEMA_VERSION),
            ..Default::default()
        };
        for (name, category, id) in map.entries {
            d.category_to_task_category_id.insert(name.to_string(), *id);
            if map.dataset == "mp3d" {
                d.category_to_mp3d_category_id
                    .get_or_insert_with(BTreeMap::new)
                    .insert(name.to_string(), category.mpcat40_index());
            } else {
                d.category_to_scene_annotation_category_id
                    .get_or_insert_with(BTreeMap::new)
                    .insert(name.to_string(), *id);
            }
        }
        d
    }

    /// Parses a `.json.gz` file's bytes (gzip, or plain JSON) within the
    /// default [`DatasetLimits`].
    pub fn from_json_gz(bytes: &[u8], what: &str) -> Result<Self, TaskError> {
        Self::from_json_gz_within(bytes, what, &DatasetLimits::default())
    }

    /// Parses a `.json.gz` file's bytes within `limits`.
    pub fn from_json_gz_within(
        bytes: &[u8],
        what: &str,
        limits: &DatasetLimits,
    ) -> Result<Self, TaskError> {
        let d: ObjectNavDataset = parse_json_gz(bytes, what, limits, "an ObjectNav dataset")?;
        check_schema(d.homeseek_schema, what)?;
        Ok(d)
    }

    /// Writes the dataset as gzip-compressed JSON.
    pub fn to_json_gz(&self) -> Vec<u8> {
        let json = serde_json::to_vec(self).expect("datasets are plain data");
        gzip(&json)
    }

    /// Fills each episode's empty `goals` from `goals_by_category`, as
    /// Habitat's loader does. An episode whose key is missing is an error
    /// naming it.
    pub fn resolve_goals(&mut self) -> Result<(), TaskError> {
        for e in &mut self.episodes {
            if !e.goals.is_empty() {
                continue;
            }
            let key = e.goals_key();
            let goals = self
                .goals_by_category
                .get(&key)
                .ok_or_else(|| TaskError::Category {
                    episode: e.episode_id.clone(),
                    problem: format!("goals_by_category has no {key:?}"),
                })?;
            e.goals = goals.clone();
        }
        Ok(())
    }

    /// The category of an episode: its name looked up in `map`'s dataset
    /// names, then in homeseek's own names.
    pub fn category_of(
        &self,
        episode: &ObjectNavEpisode,
        map: &CategoryMap,
    ) -> Result<(ObjectCategory, u32), TaskError> {
        let name = episode.object_category.as_str();
        let id = self
            .category_to_task_category_id
            .get(name)
            .copied()
            .or_else(|| {
                map.category_by_dataset_name(name)
                    .and_then(|c| map.task_id(c))
            });
        let category = map
            .category_by_dataset_name(name)
            .or_else(|| ObjectCategory::from_name(name).ok());
        match (category, id) {
            (Some(c), Some(i)) => Ok((c, i)),
            _ => Err(TaskError::Category {
                episode: episode.episode_id.clone(),
                problem: format!(
                    "unknown object category {name:?} (not in the {} table)",
                    map.dataset
                ),
            }),
        }
    }
}
