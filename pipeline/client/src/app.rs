//! The page's one entry point: commands as JSON in, answers as JSON out,
//! over the scene, the episode being played and the recording being
//! replayed. The wasm exports ([`crate::wasm`]) only move bytes to and from
//! this; the native tests drive it directly, so what they check is what the
//! browser runs.

use homeseek_tasks::{SceneContext, TaskConfig};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::assets::{AssetHashes, SceneAssets};
use crate::controls::{Key, tick_ms};
use crate::error::ClientError;
use crate::map::Image;
use crate::playback::Playback;
use crate::recording::{Chunk, EpisodeSpec, HOMESEEK_VERSION, Recording, RecordingHeader};
use crate::session::Session;
use homeseek_tasks::SCHEMA_VERSION;

/// The first-person frame's size (the paper's camera).
pub const FRAME_WIDTH: u32 = 640;
/// The first-person frame's height.
pub const FRAME_HEIGHT: u32 = 480;

/// A command from the page.
#[derive(Debug, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Command {
    /// Load the scene from the asset inputs.
    Load {
        /// The scene's name.
        name: String,
    },
    /// Start the episode in the payload input (JSON [`EpisodeSpec`]), or
    /// resume it from `chunks` kept by the page.
    Start {
        /// The recording's id.
        recording_id: String,
        /// Client time now, ms since the Unix epoch.
        now: f64,
        /// Chunks of an unfinished recording of this episode to resume.
        #[serde(default)]
        chunks: Vec<Value>,
    },
    /// A key went down or up (`KeyboardEvent.code`).
    Key {
        /// The code.
        code: String,
        /// Down or up.
        down: bool,
    },
    /// Every key went up (the window lost focus).
    Blur,
    /// One tick of the task's clock.
    Tick {
        /// Client time now.
        now: f64,
    },
    /// The Submit button (STOP).
    Submit {
        /// Client time now.
        now: f64,
    },
    /// The next chunk to upload, if one is due.
    TakeChunk,
    /// Replay the recording in the payload input.
    Playback {
        /// Require every field of every step (a client's recording), or
        /// only the fields the recording has (a dataset's demonstration).
        #[serde(default = "yes")]
        exact: bool,
    },
    /// Replay forward one step.
    Advance,
    /// Replay to a step.
    Seek {
        /// The step.
        step: usize,
    },
}

fn yes() -> bool {
    true
}

/// Inputs the page placed beside a command.
#[derive(Debug, Default)]
pub struct Inputs {
    /// The scene's `.glb`.
    pub glb: Vec<u8>,
    /// Its sidecar.
    pub semantic: Vec<u8>,
    /// Its navmesh.
    pub navmesh: Vec<u8>,
    /// An episode, a recording or chunks, as JSON.
    pub payload: Vec<u8>,
}

enum Mode {
    Idle,
    Play(Box<Session<'static>>),
    Replay(Box<Playback<'static>>),
}

/// The client's state: one scene per page, one episode or replay at a time.
pub struct App {
    scene: Option<(&'static SceneContext, AssetHashes)>,
    mode: Mode,
    /// Whether the frame changed since the page last took it.
    pub frame: Option<Vec<u8>>,
    /// The map, in replay mode.
    pub map: Option<Image>,
}

impl Default for App {
    fn default() -> Self {
        App {
            scene: None,
            mode: Mode::Idle,
            frame: None,
            map: None,
        }
    }
}

impl App {
    /// Runs one command; the answer is `{"ok": true, ...}` or
    /// `{"ok": false, "error": "..."}`.
    pub fn call(&mut self, command: &[u8], inputs: &Inputs) -> String {
        let answer = serde_json::from_slice::<Command>(command)
            .map_err(|e| ClientError::input("command", e.to_string()))
            .and_then(|c| self.run(c, inputs));
        match answer {
            Ok(mut v) => {
                v["ok"] = json!(true);
                v.to_string()
            }
            Err(e) => json!({ "ok": false, "error": e.to_string() }).to_string(),
        }
    }

    fn ctx(&self) -> Result<(&'static SceneContext, AssetHashes), ClientError> {
        self.scene
            .clone()
            .ok_or(ClientError::Lifecycle("no scene is loaded"))
    }

    fn run(&mut self, command: Command, inputs: &Inputs) -> Result<Value, ClientError> {
        match command {
            Command::Load { name } => {
                if self.scene.is_some() {
                    return Err(ClientError::Lifecycle(
                        "a scene is already loaded: reload the page for another",
                    ));
                }
                let assets = SceneAssets {
                    name,
                    glb: inputs.glb.clone(),
                    semantic: inputs.semantic.clone(),
                    navmesh: inputs.navmesh.clone(),
                };
                // Both tasks share the navmesh settings and the map cell.
                let ctx = assets.context(&TaskConfig::objectnav())?;
                let hashes = assets.hashes();
                let info = json!({
                    "scene": ctx.scene.name,
                    "triangles": ctx.scene.mesh.num_triangles(),
                    "rooms": ctx.scene.rooms.len(),
                    "hashes": hashes,
                    "homeseek_version": HOMESEEK_VERSION,
                    "schema": SCHEMA_VERSION,
                });
                // One scene per page, for the page's lifetime: the sessions
                // borrow it.
                self.scene = Some((Box::leak(Box::new(ctx)), hashes));
                Ok(info)
            }
            Command::Start {
                recording_id,
                now,
                chunks,
            } => {
                let (ctx, hashes) = self.ctx()?;
                let episode = EpisodeSpec::from_json(&inputs.payload)?;
                let session = if chunks.is_empty() {
                    let header = RecordingHeader::new(recording_id, &episode, &hashes, now);
                    Session::start(ctx, &episode, header)?
                } else {
                    let chunks = chunks
                        .into_iter()
                        .map(|c| Chunk::from_json(c.to_string().as_bytes()))
                        .collect::<Result<Vec<_>, _>>()?;
                    if chunks[0].header.scene_sha256 != hashes.scene_sha256 {
                        return Err(ClientError::input(
                            "stored recording",
                            "was made on another version of this scene",
                        ));
                    }
                    Session::resume(ctx, &episode, &chunks)?
                };
                let task = session.header().task;
                self.frame = Some(session.frame_rgba(FRAME_WIDTH, FRAME_HEIGHT)?);
                let hud = session.hud();
                let steps = session.steps().len();
                self.mode = Mode::Play(Box::new(session));
                self.map = None;
                Ok(
                    json!({ "hud": hud, "tick_ms": tick_ms(task.kind()), "resumed_steps": steps - 1 }),
                )
            }
            Command::Key { code, down } => {
                let session = self.session()?;
                let used = Key::from_code(&code).is_some_and(|k| {
                    if down {
                        session.press(k)
                    } else {
                        session.release(k);
                        true
                    }
                });
                Ok(json!({ "used": used }))
            }
            Command::Blur => {
                self.session()?.release_all();
                Ok(json!({}))
            }
            Command::Tick { now } => {
                let session = self.session()?;
                let action = session.tick(now)?;
                if action.is_some() {
                    let f = session.frame_rgba(FRAME_WIDTH, FRAME_HEIGHT)?;
                    let hud = session.hud();
                    self.frame = Some(f);
                    Ok(json!({ "action": action.map(|a| a.name()), "hud": hud }))
                } else {
                    Ok(json!({ "action": null }))
                }
            }
            Command::Submit { now } => {
                let session = self.session()?;
                session.submit(now)?;
                let hud = session.hud();
                Ok(json!({ "hud": hud }))
            }
            Command::TakeChunk => {
                let chunk = self.session()?.take_chunk();
                Ok(json!({ "chunk": chunk }))
            }
            Command::Playback { exact } => {
                let (ctx, _) = self.ctx()?;
                let recording = Recording::from_json(&inputs.payload)?;
                let p = Playback::new(ctx, recording, exact)?;
                self.mode = Mode::Replay(Box::new(p));
                self.replay_view()
            }
            Command::Advance => {
                let more = self.playback()?.advance()?;
                let mut v = self.replay_view()?;
                v["more"] = json!(more);
                Ok(v)
            }
            Command::Seek { step } => {
                self.playback()?.seek(step)?;
                self.replay_view()
            }
        }
    }

    fn session(&mut self) -> Result<&mut Session<'static>, ClientError> {
        match &mut self.mode {
            Mode::Play(s) => Ok(s),
            _ => Err(ClientError::Lifecycle("no episode is being played")),
        }
    }

    fn playback(&mut self) -> Result<&mut Playback<'static>, ClientError> {
        match &mut self.mode {
            Mode::Replay(p) => Ok(p),
            _ => Err(ClientError::Lifecycle("no recording is being replayed")),
        }
    }

    fn replay_view(&mut self) -> Result<Value, ClientError> {
        let p = self.playback()?;
        let frame = p.frame_rgba(FRAME_WIDTH, FRAME_HEIGHT)?;
        let map = p.map();
        let v = json!({
            "hud": p.hud(),
            "step": p.position(),
            "steps": p.len(),
            "action": p.session().steps().last().map(|s| s.action.clone()),
            "map_size": [map.width, map.height],
        });
        self.frame = Some(frame);
        self.map = Some(map);
        Ok(v)
    }
}
