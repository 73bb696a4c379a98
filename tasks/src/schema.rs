//! The schema every task shares: the replay steps of Habitat-Web's
//! `reference_replay` (agent and object states), the schema version, and the
//! json.gz container with its size limits (`reference/habitat.md` §3.2,
//! `reference/habitat_web.md` §1.7).
//!
//! One versioned schema serves every producer and consumer: the episode
//! generators, the demonstrators, the collection server, training and
//! evaluation. Fields homeseek does not interpret are kept (`extra`) and
//! written back unchanged.

use homeseek_geometry::InstanceId;
use std::collections::BTreeMap;
use std::io::{Read, Write};

use homeseek_geometry::math::{Point3, Rotation, quat_to_xyzw};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::TaskError;

/// The version of homeseek's dataset schema, written as `homeseek_schema`.
pub const SCHEMA_VERSION: u32 = 1;

/// A pose as Habitat writes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentStateRecord {
    /// Position (metres). Habitat-Web's Python writer says `translation`.
    #[serde(alias = "translation")]
    pub position: [f32; 3],
    /// Rotation `[x, y, z, w]`.
    pub rotation: [f32; 4],
    /// Other fields (`sensor_data`, ...), kept as they are.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

impl AgentStateRecord {
    /// From a position and rotation.
    pub fn new(position: &Point3, rotation: &Rotation) -> Self {
        AgentStateRecord {
            position: [position.x, position.y, position.z],
            rotation: quat_to_xyzw(rotation),
            extra: BTreeMap::new(),
        }
    }
}

/// An object's state in a replay step (Pick-and-Place).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectStateRecord {
    /// Its id.
    pub object_id: InstanceId,
    /// Position.
    #[serde(alias = "position")]
    pub translation: [f32; 3],
    /// Rotation `[x, y, z, w]`.
    pub rotation: [f32; 4],
    /// `"DYNAMIC"`, `"STATIC"`, ...
    #[serde(default)]
    pub motion_type: Option<String>,
}

/// One step of a `reference_replay`: the action and the state after it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplayStep {
    /// Habitat's action name (`"MOVE_FORWARD"`, ...).
    pub action: String,
    /// The agent's state after the action (Habitat's loader drops it to save memory).
    #[serde(default)]
    pub agent_state: Option<AgentStateRecord>,
    /// Object states after the action (Pick-and-Place).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_states: Option<Vec<ObjectStateRecord>>,
    /// Whether the move collided.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision: Option<bool>,
    /// Other fields (`timestamp`, `gripped_object_id`, ...), kept.
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

/// Size limits applied while reading a dataset, so a hostile file (a small
/// gzip that inflates to gigabytes) fails in bounded memory with an error
/// that names the limit, instead of exhausting the machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DatasetLimits {
    /// Largest file read, in bytes (compressed, as on disk).
    pub max_file_bytes: u64,
    /// Most bytes a file may decompress to.
    pub max_decompressed_bytes: u64,
}

impl Default for DatasetLimits {
    /// 1 GiB on disk and 1 GiB decompressed: above Habitat-Web's largest
    /// per-scene demonstration files, far below what a machine can hold.
    fn default() -> Self {
        DatasetLimits {
            max_file_bytes: 1 << 30,
            max_decompressed_bytes: 1 << 30,
        }
    }
}

impl DatasetLimits {
    /// Refuses `bytes` over [`DatasetLimits::max_file_bytes`].
    ///
    /// ```
    /// use homeseek_tasks::DatasetLimits;
    /// let tight = DatasetLimits { max_file_bytes: 4, ..DatasetLimits::default() };
    /// assert!(tight.check_file_size(10, "a.json.gz").is_err());
    /// assert!(tight.check_file_size(4, "a.json.gz").is_ok());
    /// ```
    pub fn check_file_size(&self, len: u64, what: &str) -> Result<(), TaskError> {
        if len > self.max_file_bytes {
            return Err(TaskError::Dataset {
                what: what.into(),
                problem: format!(
                    "is {len} bytes, over the {}-byte limit (DatasetLimits::max_file_bytes)",
                    self.max_file_bytes
                ),
            });
        }
        Ok(())
    }
}

/// Decompresses gzip bytes within the limits; plain JSON passes through.
pub(crate) fn gunzip(
    bytes: &[u8],
    what: &str,
    limits: &DatasetLimits,
) -> Result<Vec<u8>, TaskError> {
    limits.check_file_size(bytes.len() as u64, what)?;
    if !bytes.starts_with(&[0x1f, 0x8b]) {
        return Ok(bytes.to_vec());
    }
    let cap = limits.max_decompressed_bytes;
    let mut out = Vec::new();
    // One byte past the limit tells "exactly at the limit" from "over it".
    flate2::read::MultiGzDecoder::new(bytes)
        .take(cap.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(|e| TaskError::Dataset {
            what: what.into(),
            problem: format!("corrupt gzip: {e}"),
        })?;
    if out.len() as u64 > cap {
        return Err(TaskError::Dataset {
            what: what.into(),
            problem: format!(
                "decompresses to more than {cap} bytes (DatasetLimits::max_decompressed_bytes)"
            ),
        });
    }
    Ok(out)
}

/// Parses gzip or plain JSON bytes within `limits` as a `kind`.
pub(crate) fn parse_json_gz<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    what: &str,
    limits: &DatasetLimits,
    kind: &str,
) -> Result<T, TaskError> {
    let json = gunzip(bytes, what, limits)?;
    serde_json::from_slice(&json).map_err(|e| TaskError::Dataset {
        what: what.into(),
        problem: format!("not {kind}: {e}"),
    })
}

/// Refuses a file written by a newer homeseek (its `homeseek_schema`).
pub(crate) fn check_schema(version: Option<u32>, what: &str) -> Result<(), TaskError> {
    match version {
        Some(v) if v > SCHEMA_VERSION => Err(TaskError::Dataset {
            what: what.into(),
            problem: format!("homeseek_schema {v} is newer than this build's {SCHEMA_VERSION}"),
        }),
        _ => Ok(()),
    }
}

/// Compresses bytes with gzip.
pub(crate) fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(bytes).expect("writing to memory");
    enc.finish().expect("writing to memory")
}
