//! # homeseek-client
//!
//! The browser client of the Habitat-Web paper's collection, as homeseek
//! builds it: the `tasks` crate's ObjectNav and Pick-and-Place [`Env`]s
//! (navmesh, physics, the CPU rasterizer) compiled to
//! `wasm32-unknown-unknown`, driven from the keyboard at the task's tick,
//! with Habitat-Web's HUD (instruction, crosshair and highlight, the
//! one-slot inventory, steps left, Submit as STOP) and every step recorded
//! in the datasets' `reference_replay` schema, cut into chunks the page
//! keeps until the server has them.
//!
//! No rule lives in JavaScript: the page (`web/`) forwards keys and ticks,
//! draws the frame and the HUD, and moves bytes. [`verify`] replays a
//! recording natively through the same [`Session`] and requires every step
//! bit for bit, which is how `homeseek replay` and the collection server
//! check what a browser sent.
//!
//! ```
//! use homeseek_client::{Controls, Key};
//! use homeseek_tasks::{Action, TaskKind};
//! let mut keys = Controls::new(TaskKind::PickPlace);
//! keys.press(Key::GrabRelease);
//! assert_eq!(keys.tick(), Some(Action::GrabRelease));
//! ```
//!
//! [`Env`]: homeseek_tasks::Env

mod app;
mod assets;
mod controls;
mod error;
mod map;
mod playback;
mod recording;
mod session;
pub mod wasm;
pub mod web;

pub use app::{App, Command, FRAME_HEIGHT, FRAME_WIDTH, Inputs};
pub use assets::{AssetHashes, MAX_ASSET_BYTES, SceneAssets};
pub use controls::{Controls, Key, QUEUE_LIMIT, tick_ms};
pub use error::ClientError;
pub use map::{Image, map_image};
pub use playback::Playback;
pub use recording::{
    CHUNK_FORMAT, Chunk, EpisodeSpec, HOMESEEK_VERSION, MAX_CHUNK_BYTES, MAX_RECORDING_BYTES,
    RECORDING_FORMAT, Recording, RecordingHeader, STEPS_PER_CHUNK, Task,
};
pub use session::{EpisodeResult, Hud, Session, Target, Verification, verify};
