//! Recordings on the wire: a header that names the episode, the scene (by
//! hash) and the build, the `reference_replay` steps in the schema the
//! datasets use (Habitat-Web v1 plus homeseek's fields), cut into numbered
//! chunks that the server takes one at a time and the page keeps until they
//! are acknowledged; and the assembled recording, an episode file with its
//! `reference_replay` filled in.
//!
//! Parsing and assembly check everything a forged or damaged upload could
//! get wrong (the format, a newer schema, sizes, chunk order, a header that
//! changes between chunks, steps after the last chunk) and name the
//! problem; what they accept is whole.

use homeseek_tasks::{ObjectNavEpisode, PickPlaceEpisode, ReplayStep, SCHEMA_VERSION, TaskKind};
use serde::{Deserialize, Serialize};

use crate::error::ClientError;

/// The `format` of a recording chunk.
pub const CHUNK_FORMAT: &str = "homeseek.recording.chunk";
/// The `format` of an assembled recording.
pub const RECORDING_FORMAT: &str = "homeseek.recording";
/// The largest chunk accepted, in bytes of JSON.
pub const MAX_CHUNK_BYTES: usize = 4 << 20;
/// The largest recording accepted, in bytes of JSON (a 1,500-step
/// Pick-and-Place episode is about 3 MB).
pub const MAX_RECORDING_BYTES: usize = 64 << 20;
/// Steps per chunk the client cuts (about 4 s of ObjectNav, 1.5 s of
/// Pick-and-Place).
pub const STEPS_PER_CHUNK: usize = 30;
/// The homeseek version every recording names.
pub const HOMESEEK_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The task, as recordings and the page name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// ObjectNav.
    ObjectNav,
    /// Pick-and-Place.
    PickPlace,
}

impl Task {
    /// Its action space.
    pub fn kind(self) -> TaskKind {
        match self {
            Task::ObjectNav => TaskKind::ObjectNav,
            Task::PickPlace => TaskKind::PickPlace,
        }
    }

    /// `"objectnav"` or `"pickplace"`.
    pub fn name(self) -> &'static str {
        match self {
            Task::ObjectNav => "objectnav",
            Task::PickPlace => "pickplace",
        }
    }

    /// The task [`Task::name`] names.
    ///
    /// ```
    /// use homeseek_client::Task;
    /// assert_eq!(Task::parse("pickplace"), Some(Task::PickPlace));
    /// assert_eq!(Task::parse("PickPlace"), None);
    /// ```
    pub fn parse(name: &str) -> Option<Task> {
        match name {
            "objectnav" => Some(Task::ObjectNav),
            "pickplace" => Some(Task::PickPlace),
            _ => None,
        }
    }
}

/// An episode of either task, as the page is given it (goals inline).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "task", content = "episode", rename_all = "lowercase")]
pub enum EpisodeSpec {
    /// An ObjectNav episode with its goals resolved.
    ObjectNav(ObjectNavEpisode),
    /// A Pick-and-Place episode.
    PickPlace(PickPlaceEpisode),
}

impl EpisodeSpec {
    /// Which task.
    pub fn task(&self) -> Task {
        match self {
            EpisodeSpec::ObjectNav(_) => Task::ObjectNav,
            EpisodeSpec::PickPlace(_) => Task::PickPlace,
        }
    }

    /// The episode's id.
    pub fn episode_id(&self) -> &str {
        match self {
            EpisodeSpec::ObjectNav(e) => &e.episode_id,
            EpisodeSpec::PickPlace(e) => &e.episode_id,
        }
    }

    /// The scene id it names.
    pub fn scene_id(&self) -> &str {
        match self {
            EpisodeSpec::ObjectNav(e) => &e.scene_id,
            EpisodeSpec::PickPlace(e) => &e.scene_id,
        }
    }

    /// Its `reference_replay`, if any.
    pub fn reference_replay(&self) -> Option<&[ReplayStep]> {
        match self {
            EpisodeSpec::ObjectNav(e) => e.reference_replay.as_deref(),
            EpisodeSpec::PickPlace(e) => e.reference_replay.as_deref(),
        }
    }

    /// The same episode with `steps` as its `reference_replay`.
    pub fn with_replay(&self, steps: Vec<ReplayStep>) -> EpisodeSpec {
        let mut e = self.clone();
        match &mut e {
            EpisodeSpec::ObjectNav(x) => x.reference_replay = Some(steps),
            EpisodeSpec::PickPlace(x) => x.reference_replay = Some(steps),
        }
        e
    }

    /// The same episode without a `reference_replay` (what a participant is
    /// given to play).
    pub fn without_replay(&self) -> EpisodeSpec {
        let mut e = self.clone();
        match &mut e {
            EpisodeSpec::ObjectNav(x) => x.reference_replay = None,
            EpisodeSpec::PickPlace(x) => x.reference_replay = None,
        }
        e
    }

    /// Parses an episode the page was sent, within `max_bytes`.
    pub fn from_json(bytes: &[u8]) -> Result<EpisodeSpec, ClientError> {
        if bytes.len() > MAX_RECORDING_BYTES {
            return Err(ClientError::input(
                "episode",
                format!(
                    "is {} bytes, over the {MAX_RECORDING_BYTES}-byte limit",
                    bytes.len()
                ),
            ));
        }
        serde_json::from_slice(bytes).map_err(|e| ClientError::input("episode", e.to_string()))
    }
}

/// What every chunk of one recording carries, unchanged from the first
/// chunk to the last.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordingHeader {
    /// homeseek's dataset schema version ([`SCHEMA_VERSION`]).
    pub homeseek_schema: u32,
    /// The recording's id (the page draws it; the server may assign it).
    pub recording_id: String,
    /// The task.
    pub task: Task,
    /// The episode played.
    pub episode_id: String,
    /// The scene id the episode names.
    pub scene_id: String,
    /// SHA-256 of the scene's `.glb` and sidecar, as the client had them.
    pub scene_sha256: String,
    /// SHA-256 of the navmesh bytes.
    pub navmesh_sha256: String,
    /// The homeseek version of the client that recorded it.
    pub homeseek_version: String,
    /// When the episode started, client clock, ms since the Unix epoch.
    pub started_ms: f64,
}

/// One piece of a recording: steps `first_step ..` of its `reference_replay`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chunk {
    /// Always [`CHUNK_FORMAT`].
    pub format: String,
    /// The recording this belongs to.
    pub header: RecordingHeader,
    /// Its number, from 0.
    pub seq: u32,
    /// The index of its first step in the `reference_replay` (step 0 is the
    /// start state).
    pub first_step: u32,
    /// Whether the episode ended with this chunk.
    pub last: bool,
    /// The steps.
    pub steps: Vec<ReplayStep>,
}

impl Chunk {
    /// Parses a chunk, refusing oversized bodies, other formats and newer
    /// schemas by name.
    ///
    /// ```
    /// use homeseek_client::Chunk;
    /// let e = Chunk::from_json(b"{\"format\": \"x\"}").unwrap_err();
    /// assert!(e.to_string().starts_with("recording chunk:"));
    /// ```
    pub fn from_json(bytes: &[u8]) -> Result<Chunk, ClientError> {
        let what = "recording chunk";
        if bytes.len() > MAX_CHUNK_BYTES {
            return Err(ClientError::input(
                what,
                format!(
                    "is {} bytes, over the {MAX_CHUNK_BYTES}-byte limit",
                    bytes.len()
                ),
            ));
        }
        let value: serde_json::Value = serde_json::from_slice(bytes)
            .map_err(|e| ClientError::input(what, format!("not JSON: {e}")))?;
        check_envelope(&value, CHUNK_FORMAT, what, &["header", "homeseek_schema"])?;
        let chunk: Chunk =
            serde_json::from_value(value).map_err(|e| ClientError::input(what, e.to_string()))?;
        chunk.check()?;
        Ok(chunk)
    }

    /// What a chunk must hold whatever else is true.
    fn check(&self) -> Result<(), ClientError> {
        let what = format!("recording chunk {}", self.seq);
        if self.steps.is_empty() && !self.last {
            return Err(ClientError::input(what, "has no steps"));
        }
        if self.steps.len() > 2_000 {
            return Err(ClientError::input(
                what,
                format!("has {} steps, over 2000", self.steps.len()),
            ));
        }
        if self.first_step == 0 && self.steps.first().is_some_and(|s| s.action != "STOP") {
            return Err(ClientError::input(
                what,
                "step 0 must be the synthetic STOP holding the start state",
            ));
        }
        self.header.check(&what)
    }
}

impl RecordingHeader {
    /// The header of a new recording `recording_id` of `episode` on the
    /// scene whose digests are `hashes`, by this build, started at
    /// `started_ms` (client time).
    pub fn new(
        recording_id: impl Into<String>,
        episode: &EpisodeSpec,
        hashes: &crate::assets::AssetHashes,
        started_ms: f64,
    ) -> Self {
        RecordingHeader {
            homeseek_schema: SCHEMA_VERSION,
            recording_id: recording_id.into(),
            task: episode.task(),
            episode_id: episode.episode_id().to_string(),
            scene_id: episode.scene_id().to_string(),
            scene_sha256: hashes.scene_sha256.clone(),
            navmesh_sha256: hashes.navmesh_sha256.clone(),
            homeseek_version: HOMESEEK_VERSION.to_string(),
            started_ms,
        }
    }

    fn check(&self, what: &str) -> Result<(), ClientError> {
        if self.homeseek_schema > SCHEMA_VERSION {
            return Err(ClientError::input(
                what,
                format!(
                    "homeseek_schema {} is newer than this build's {SCHEMA_VERSION}; update homeseek",
                    self.homeseek_schema
                ),
            ));
        }
        let id_ok = |s: &str| {
            !s.is_empty()
                && s.len() <= 128
                && s.bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b"-_.:".contains(&b))
        };
        if !id_ok(&self.recording_id) {
            return Err(ClientError::input(
                what,
                format!(
                    "recording_id {:?} must be 1-128 of A-Z a-z 0-9 - _ . :",
                    self.recording_id
                ),
            ));
        }
        let hash_ok = |h: &str| h.len() == 64 && h.bytes().all(|b| b.is_ascii_hexdigit());
        if !hash_ok(&self.scene_sha256) || !hash_ok(&self.navmesh_sha256) {
            return Err(ClientError::input(
                what,
                "scene_sha256 and navmesh_sha256 must be 64 hex digits",
            ));
        }
        if !self.started_ms.is_finite() {
            return Err(ClientError::input(
                what,
                "started_ms is not a finite number",
            ));
        }
        Ok(())
    }
}

/// A recording: its header and the episode with the `reference_replay` the
/// participant produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// Always [`RECORDING_FORMAT`].
    pub format: String,
    /// Who, what and where.
    pub header: RecordingHeader,
    /// The episode, `reference_replay` filled in.
    #[serde(flatten)]
    pub episode: EpisodeSpec,
}

impl Recording {
    /// Assembles the chunks of one recording (in any order) for `episode`,
    /// checking that they are all there (0 to the last, no gaps, no
    /// repeats), that each continues where the one before ended, that they
    /// share one header naming `episode`, and that only the final one is
    /// marked last.
    pub fn assemble(episode: &EpisodeSpec, chunks: &[Chunk]) -> Result<Recording, ClientError> {
        let mut sorted: Vec<&Chunk> = chunks.iter().collect();
        sorted.sort_by_key(|c| c.seq);
        let first = sorted
            .first()
            .ok_or_else(|| ClientError::input("recording", "has no chunks"))?;
        let header = &first.header;
        let what = format!("recording {}", header.recording_id);
        if header.episode_id != episode.episode_id() || header.task != episode.task() {
            return Err(ClientError::input(
                what,
                format!(
                    "is of {} episode {:?}, not {} episode {:?}",
                    header.task.name(),
                    header.episode_id,
                    episode.task().name(),
                    episode.episode_id()
                ),
            ));
        }
        let mut steps = Vec::new();
        for (i, c) in sorted.iter().enumerate() {
            if c.seq as usize != i {
                return Err(ClientError::input(
                    &what,
                    format!("chunk {i} is missing (found chunk {} there)", c.seq),
                ));
            }
            if c.header != *header {
                return Err(ClientError::input(
                    &what,
                    format!("chunk {} has another header than chunk 0", c.seq),
                ));
            }
            if c.first_step as usize != steps.len() {
                return Err(ClientError::input(
                    &what,
                    format!(
                        "chunk {} starts at step {}, but the chunks before end at step {}",
                        c.seq,
                        c.first_step,
                        steps.len()
                    ),
                ));
            }
            if c.last != (i + 1 == sorted.len()) {
                return Err(ClientError::input(
                    &what,
                    if c.last {
                        format!("chunk {} is marked last but more follow", c.seq)
                    } else {
                        "the last chunk has not arrived".to_string()
                    },
                ));
            }
            steps.extend(c.steps.iter().cloned());
        }
        Ok(Recording {
            format: RECORDING_FORMAT.into(),
            header: header.clone(),
            episode: episode.with_replay(steps),
        })
    }

    /// The recorded steps.
    pub fn steps(&self) -> &[ReplayStep] {
        self.episode.reference_replay().unwrap_or_default()
    }

    /// Parses a recording file, refusing oversized files, other formats,
    /// newer schemas and a header that does not name its episode.
    pub fn from_json(bytes: &[u8]) -> Result<Recording, ClientError> {
        let what = "recording";
        if bytes.len() > MAX_RECORDING_BYTES {
            return Err(ClientError::input(
                what,
                format!(
                    "is {} bytes, over the {MAX_RECORDING_BYTES}-byte limit",
                    bytes.len()
                ),
            ));
        }
        let value: serde_json::Value = serde_json::from_slice(bytes)
            .map_err(|e| ClientError::input(what, format!("not JSON: {e}")))?;
        check_envelope(
            &value,
            RECORDING_FORMAT,
            what,
            &["header", "homeseek_schema"],
        )?;
        let r: Recording =
            serde_json::from_value(value).map_err(|e| ClientError::input(what, e.to_string()))?;
        r.header.check(what)?;
        if r.header.episode_id != r.episode.episode_id() || r.header.task != r.episode.task() {
            return Err(ClientError::input(
                what,
                "its header names another episode than it holds",
            ));
        }
        if r.steps().is_empty() {
            return Err(ClientError::input(what, "has no reference_replay steps"));
        }
        Ok(r)
    }

    /// As JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a recording always serialises")
    }
}

/// Checks `format` and the schema version before the full parse, so a
/// newer file says so instead of failing on a field it added.
fn check_envelope(
    value: &serde_json::Value,
    format: &str,
    what: &str,
    version_path: &[&str],
) -> Result<(), ClientError> {
    match value.get("format").and_then(|f| f.as_str()) {
        Some(f) if f == format => {}
        Some(f) => {
            return Err(ClientError::input(
                what,
                format!("format is {f:?}, expected {format:?}"),
            ));
        }
        None => {
            return Err(ClientError::input(
                what,
                format!("no \"format\": {format:?}"),
            ));
        }
    }
    let version = version_path
        .iter()
        .try_fold(value, |v, k| v.get(k))
        .and_then(|v| v.as_u64());
    if let Some(v) = version
        && v > u64::from(SCHEMA_VERSION)
    {
        return Err(ClientError::input(
            what,
            format!(
                "homeseek_schema {v} is newer than this build's {SCHEMA_VERSION}; update homeseek"
            ),
        ));
    }
    Ok(())
}
