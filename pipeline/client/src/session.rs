//! One participant playing one episode: the task's [`Env`] stepped by the
//! keyboard at the task's tick, every step recorded in the datasets' schema
//! with the client's timestamp, the HUD's facts, the first-person frame, and
//! the chunks the page uploads.
//!
//! The same `Session` runs in the browser (wasm32) and natively, where
//! [`verify`] replays a recording through it and requires every recorded
//! step to come out bit for bit: the poses, the sensor's pose, every
//! object's pose, collisions, grabs and drops. Only the timestamps are the
//! client's own.

use homeseek_geometry::InstanceId;
use homeseek_geometry::math::{pitch_rotation, quat_to_xyzw, yaw_rotation};
use homeseek_physics::PointerOutcome;
use homeseek_tasks::{
    Action, AgentPose, Env, ObjectNavEnv, PickPlaceEnv, ReplayStep, SceneContext, SensorConfig,
    TaskConfig,
};
use serde::Serialize;
use serde_json::{Value, json};

use crate::controls::{Controls, Key};
use crate::error::ClientError;
use crate::recording::{CHUNK_FORMAT, Recording};
use crate::recording::{Chunk, EpisodeSpec, RecordingHeader, STEPS_PER_CHUNK, Task};

/// The environment of one task (boxed: they differ in size tenfold).
enum TaskEnv<'a> {
    ObjectNav(Box<ObjectNavEnv<'a>>),
    PickPlace(Box<PickPlaceEnv<'a>>),
}

/// What one step did, beyond the pose.
#[derive(Clone, Debug, Default)]
struct StepFacts {
    collided: bool,
    pointer: Option<PointerOutcome>,
}

/// The rules a session runs by: the task's config without sensors (the env
/// steps blind; frames are rendered on demand at `view`) and without the
/// behaviour metrics (Habitat's measures stay).
fn task_config(task: Task) -> TaskConfig {
    let mut c = match task {
        Task::ObjectNav => TaskConfig::objectnav(),
        Task::PickPlace => TaskConfig::pickplace(),
    };
    c.sensor.rgb = false;
    c.sensor.depth = false;
    c.sensor.semantic = false;
    // Neither the HUD nor validation shows them, and sight coverage alone
    // is half of a replayed step.
    c.behaviour_metrics = false;
    c
}

/// What the page draws over and around the frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Hud {
    /// The task.
    pub task: Task,
    /// The episode.
    pub episode_id: String,
    /// "Find a chair", "Place the mug on the counter".
    pub instruction: String,
    /// Actions taken.
    pub steps: u32,
    /// The task's step limit.
    pub max_steps: u32,
    /// Whether the episode is over (submitted, or out of steps).
    pub done: bool,
    /// What is held (Pick-and-Place's one inventory slot).
    pub held: Option<String>,
    /// The pickable object under the crosshair, if any.
    pub target: Option<Target>,
    /// What the last grab or release did, in words.
    pub message: Option<String>,
    /// Whether the last move was blocked.
    pub collided: bool,
    /// At the end: Habitat's success (1 or 0) and SPL.
    pub result: Option<EpisodeResult>,
}

/// The object the crosshair points at.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Target {
    /// Its instance id.
    pub instance_id: u32,
    /// Its category, in words.
    pub name: String,
    /// Whether a grab would take it now.
    pub in_reach: bool,
}

/// How an episode ended, by Habitat's measures.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EpisodeResult {
    /// 1 or 0.
    pub success: f32,
    /// Success weighted by path length.
    pub spl: f32,
    /// Actions taken.
    pub steps: u32,
}

/// One episode being played (or replayed).
pub struct Session<'a> {
    header: RecordingHeader,
    episode: EpisodeSpec,
    env: TaskEnv<'a>,
    controls: Controls,
    steps: Vec<ReplayStep>,
    /// Steps already cut into chunks, and the next chunk's number.
    cut: usize,
    next_seq: u32,
    last_cut: bool,
    facts: StepFacts,
    /// Whether replayed steps must match every field (see [`Session::compare`]).
    exact: bool,
}

impl<'a> Session<'a> {
    /// Starts `episode` on `ctx` (the scene `header` names): the agent at
    /// its start, step 0 of the recording the start state, at
    /// `header.started_ms`.
    pub fn start(
        ctx: &'a SceneContext,
        episode: &EpisodeSpec,
        header: RecordingHeader,
    ) -> Result<Session<'a>, ClientError> {
        if header.task != episode.task() || header.episode_id != episode.episode_id() {
            return Err(ClientError::input(
                "recording header",
                format!(
                    "names {} episode {:?}, but the episode is {} {:?}",
                    header.task.name(),
                    header.episode_id,
                    episode.task().name(),
                    episode.episode_id()
                ),
            ));
        }
        let episode = episode.without_replay();
        let config = task_config(episode.task());
        let env = match &episode {
            EpisodeSpec::ObjectNav(e) => {
                let mut env = Box::new(ObjectNavEnv::new(ctx, config)?);
                env.reset(e)?;
                TaskEnv::ObjectNav(env)
            }
            EpisodeSpec::PickPlace(e) => {
                let mut env = Box::new(PickPlaceEnv::new(ctx, config)?);
                env.reset(e)?;
                TaskEnv::PickPlace(env)
            }
        };
        let mut s = Session {
            controls: Controls::new(episode.task().kind()),
            episode,
            env,
            steps: Vec::new(),
            cut: 0,
            next_seq: 0,
            last_cut: false,
            facts: StepFacts::default(),
            exact: true,
            header,
        };
        let start = s.record(Action::Stop, s.header.started_ms, None)?;
        s.steps.push(start);
        Ok(s)
    }

    /// Starts the recording's episode again and replays the steps the
    /// `chunks` hold (a reload, a new tab), checking each step bit for bit
    /// as [`verify`] does; recording goes on after them with the next
    /// chunk number.
    pub fn resume(
        ctx: &'a SceneContext,
        episode: &EpisodeSpec,
        chunks: &[Chunk],
    ) -> Result<Session<'a>, ClientError> {
        let mut sorted: Vec<&Chunk> = chunks.iter().collect();
        sorted.sort_by_key(|c| c.seq);
        let header = sorted
            .first()
            .ok_or_else(|| ClientError::input("stored recording", "has no chunks"))?
            .header
            .clone();
        let mut steps = Vec::new();
        for (i, c) in sorted.iter().enumerate() {
            if c.seq as usize != i || c.first_step as usize != steps.len() || c.header != header {
                return Err(ClientError::input(
                    "stored recording",
                    format!("chunk {} does not continue the chunks before it", c.seq),
                ));
            }
            steps.extend(c.steps.iter().cloned());
        }
        let mut s = Session::start(ctx, episode, header)?;
        s.replay(&steps)?;
        s.cut = s.steps.len();
        s.next_seq = sorted.len() as u32;
        s.last_cut = sorted.last().is_some_and(|c| c.last);
        Ok(s)
    }

    /// Replays recorded `steps` (step 0 the start state) through the env,
    /// failing at the first one that does not come out as recorded.
    fn replay(&mut self, steps: &[ReplayStep]) -> Result<(), ClientError> {
        let first = steps
            .first()
            .ok_or_else(|| ClientError::input("recording", "has no steps"))?;
        self.compare(0, first)?;
        for (i, want) in steps.iter().enumerate().skip(1) {
            self.step_as_recorded(i, want)?;
        }
        Ok(())
    }

    /// Takes recorded step `i`'s action at its timestamp and requires the
    /// outcome to be `want`.
    pub(crate) fn step_as_recorded(
        &mut self,
        i: usize,
        want: &ReplayStep,
    ) -> Result<(), ClientError> {
        if i != self.steps.len() {
            return Err(self.diverged(i, format!("expected step {}", self.steps.len())));
        }
        if self.done() {
            return Err(self.diverged(i, "the episode was over before this step".to_string()));
        }
        let action = self
            .header
            .task
            .kind()
            .action_by_name(&want.action)
            .map_err(|e| self.diverged(i, e.to_string()))?;
        let t = want
            .extra
            .get("timestamp")
            .and_then(Value::as_f64)
            .unwrap_or(0.0);
        self.apply(action, t)?;
        self.compare(i, want)
    }

    fn diverged(&self, step: usize, problem: String) -> ClientError {
        ClientError::Diverged {
            recording: self.header.recording_id.clone(),
            step,
            problem,
        }
    }

    /// Requires the session's step `i` to equal `want` in every field but
    /// the timestamp. Numbers compare by value: every pose is an `f32`, and
    /// an `f32` read back from its JSON equals the original exactly when its
    /// bits do, except that 0 and -0 are one (JavaScript's JSON, which the
    /// page's chunks pass through, writes both as `0`). A lenient session (replaying a dataset's
    /// demonstration, which lacks the client's own fields) compares only
    /// the fields the recording has.
    pub(crate) fn compare(&self, i: usize, want: &ReplayStep) -> Result<(), ClientError> {
        let mut have = serde_json::to_value(&self.steps[i]).expect("a step always serialises");
        let mut want = serde_json::to_value(want).expect("a step always serialises");
        for v in [&mut have, &mut want] {
            if let Some(m) = v.as_object_mut() {
                m.remove("timestamp");
            }
        }
        match difference("", &have, &want, self.exact) {
            None => Ok(()),
            Some(problem) => Err(self.diverged(i, problem)),
        }
    }

    /// From now on compare replayed steps only on the fields recordings
    /// have (a dataset's demonstrations lack the client's own).
    pub(crate) fn set_lenient(&mut self) {
        self.exact = false;
    }

    /// The recording's header.
    pub fn header(&self) -> &RecordingHeader {
        &self.header
    }

    /// The episode being played.
    pub fn episode(&self) -> &EpisodeSpec {
        &self.episode
    }

    /// Every step recorded so far (step 0 the start state).
    pub fn steps(&self) -> &[ReplayStep] {
        &self.steps
    }

    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        match &self.env {
            TaskEnv::ObjectNav(e) => e.done(),
            TaskEnv::PickPlace(e) => e.done(),
        }
    }

    /// The agent's pose.
    pub fn pose(&self) -> AgentPose {
        match &self.env {
            TaskEnv::ObjectNav(e) => e.pose(),
            TaskEnv::PickPlace(e) => e.pose(),
        }
        .expect("a session always runs an episode")
    }

    /// A key went down; returns whether the task uses it.
    pub fn press(&mut self, key: Key) -> bool {
        self.controls.press(key)
    }

    /// A key went up.
    pub fn release(&mut self, key: Key) {
        self.controls.release(key);
    }

    /// The window lost focus: no key is held any more.
    pub fn release_all(&mut self) {
        self.controls.clear();
    }

    /// One tick of the task's clock at `now_ms` (client time): the action
    /// the keys call for, or for Pick-and-Place a NO_OP while physics is
    /// still settling something. Returns the action taken, if any.
    pub fn tick(&mut self, now_ms: f64) -> Result<Option<Action>, ClientError> {
        if self.done() {
            return Ok(None);
        }
        let action = self.controls.tick().or_else(|| match &self.env {
            TaskEnv::PickPlace(e) if e.world().is_some_and(|w| !w.at_rest()) => Some(Action::NoOp),
            _ => None,
        });
        if let Some(a) = action {
            self.apply(a, now_ms)?;
        }
        Ok(action)
    }

    /// The Submit button: the STOP action, which ends the episode.
    pub fn submit(&mut self, now_ms: f64) -> Result<(), ClientError> {
        if self.done() {
            return Err(ClientError::Lifecycle("the episode is already over"));
        }
        self.apply(Action::Stop, now_ms)
    }

    /// Takes `action` and records the step.
    pub fn apply(&mut self, action: Action, now_ms: f64) -> Result<(), ClientError> {
        if !now_ms.is_finite() {
            return Err(ClientError::input(
                "tick",
                "the time is not a finite number",
            ));
        }
        let facts = match &mut self.env {
            TaskEnv::ObjectNav(e) => StepFacts {
                collided: e.step(action)?.collided,
                pointer: None,
            },
            TaskEnv::PickPlace(e) => {
                let r = e.step(action)?;
                StepFacts {
                    collided: r.collided,
                    pointer: r.pointer,
                }
            }
        };
        let step = self.record(action, now_ms, Some(&facts))?;
        self.facts = facts;
        self.steps.push(step);
        Ok(())
    }

    /// The env's record of the state after `action`, with what homeseek
    /// adds to Habitat-Web's fields: the sensor's pose, the collision, the
    /// grab/release outcome and drop point, what the crosshair points at,
    /// and the client's timestamp.
    fn record(
        &self,
        action: Action,
        now_ms: f64,
        facts: Option<&StepFacts>,
    ) -> Result<ReplayStep, ClientError> {
        let mut step = match &self.env {
            TaskEnv::ObjectNav(e) => e.record(action),
            TaskEnv::PickPlace(e) => e.record(action),
        }
        .ok_or(ClientError::Lifecycle("no episode is running"))?;
        let pose = self.pose();
        let sensor = match &self.env {
            TaskEnv::ObjectNav(e) => e.config().sensor,
            TaskEnv::PickPlace(e) => e.config().sensor,
        };
        let base = sensor.camera_base(&pose);
        let camera = yaw_rotation(pose.yaw) * pitch_rotation(pose.tilt);
        if let Some(agent) = &mut step.agent_state {
            agent.extra.insert(
                "sensor_data".into(),
                json!({ "rgb": {
                    "position": [base.x, base.y + sensor.sensor_height, base.z],
                    "rotation": quat_to_xyzw(&camera),
                }}),
            );
        }
        step.extra.insert("timestamp".into(), json!(now_ms));
        if let Some(f) = facts {
            step.collision = Some(f.collided);
        }
        if let TaskEnv::PickPlace(_) = &self.env {
            let pointer = facts.and_then(|f| f.pointer.as_ref());
            let grab = matches!(pointer, Some(PointerOutcome::Grabbed { .. }));
            let release = matches!(pointer, Some(PointerOutcome::Released { .. }));
            step.extra.insert("is_grab_action".into(), json!(grab));
            step.extra
                .insert("is_release_action".into(), json!(release));
            let drop = match pointer {
                Some(PointerOutcome::Released { pose, .. }) => {
                    let t = pose.translation.vector;
                    json!([t.x, t.y, t.z])
                }
                _ => json!([]),
            };
            step.extra.insert("object_drop_point".into(), drop);
            step.extra.insert(
                "object_under_cross_hair".into(),
                json!(self.target().map_or(-1, |t| i64::from(t.instance_id))),
            );
            if let Some(p) = pointer {
                step.extra.insert("pointer".into(), json!(self.describe(p)));
            }
        }
        Ok(step)
    }

    /// The camera the page shows: the task's sensor (640×480, HFOV 79°, at
    /// the task's height) at `width` × `height`, RGB, and for
    /// Pick-and-Place instance ids.
    fn view_sensor(&self, width: u32, height: u32) -> SensorConfig {
        let mut s = match self.header.task {
            Task::ObjectNav => TaskConfig::objectnav(),
            Task::PickPlace => TaskConfig::pickplace(),
        }
        .sensor;
        s.width = width;
        s.height = height;
        s.rgb = true;
        s.depth = false;
        // Instance ids only where an object can be outlined.
        s.semantic = self.header.task == Task::PickPlace;
        s
    }

    fn context(&self) -> &'a SceneContext {
        match &self.env {
            TaskEnv::ObjectNav(e) => e.context(),
            TaskEnv::PickPlace(e) => e.context(),
        }
    }

    fn object_name(&self, id: InstanceId) -> String {
        self.context().scene.object(id).map_or_else(
            || format!("object {id}"),
            |o| o.category.name().replace('_', " "),
        )
    }

    fn describe(&self, p: &PointerOutcome) -> String {
        match p {
            PointerOutcome::Grabbed { instance_id, .. } => {
                format!("Picked up the {}", self.object_name(*instance_id))
            }
            PointerOutcome::Released { instance_id, .. } => {
                format!("Put down the {}", self.object_name(*instance_id))
            }
            PointerOutcome::NothingInReach => "Nothing to pick up there".into(),
            PointerOutcome::OutOfReach { instance_id, .. } => {
                format!("The {} is out of reach", self.object_name(*instance_id))
            }
            PointerOutcome::NotPickable { instance_id, .. } => {
                format!("The {} cannot be picked up", self.object_name(*instance_id))
            }
            PointerOutcome::DropBlocked(why) => format!("Cannot put it down: {why}"),
        }
    }

    /// The pickable object under the crosshair (Pick-and-Place, nothing held).
    pub fn target(&self) -> Option<Target> {
        let TaskEnv::PickPlace(e) = &self.env else {
            return None;
        };
        let (world, pointer) = (e.world()?, e.pointer()?);
        if pointer.held().is_some() {
            return None;
        }
        let pose = e.pose()?;
        let view = e.view_with(pose.yaw, pose.tilt)?;
        let (id, in_reach) = match pointer.aim(world, &view).ok()? {
            PointerOutcome::Grabbed { instance_id, .. } => (instance_id, true),
            PointerOutcome::OutOfReach { instance_id, .. } => (instance_id, false),
            _ => return None,
        };
        Some(Target {
            instance_id: id.get(),
            name: self.object_name(id),
            in_reach,
        })
    }

    /// Habitat's measures now, as the HUD shows them at the end.
    fn result(&self) -> EpisodeResult {
        let (success, spl, steps) = match &self.env {
            TaskEnv::ObjectNav(e) => {
                let m = e.metrics().expect("running");
                (m.success, m.spl, m.steps)
            }
            TaskEnv::PickPlace(e) => {
                let m = e.metrics().expect("running");
                (m.success, m.spl, m.steps)
            }
        };
        EpisodeResult {
            success,
            spl,
            steps,
        }
    }

    /// The HUD's facts now.
    pub fn hud(&self) -> Hud {
        let (instruction, max_steps, held) = match (&self.env, &self.episode) {
            (TaskEnv::ObjectNav(e), EpisodeSpec::ObjectNav(ep)) => (
                format!("Find a {}", ep.object_category.replace('_', " ")),
                e.config().max_steps,
                None,
            ),
            (TaskEnv::PickPlace(e), EpisodeSpec::PickPlace(ep)) => {
                let text = &ep.instruction.instruction_text;
                let mut chars = text.chars();
                let instruction = chars
                    .next()
                    .map(|c| c.to_uppercase().chain(chars).collect())
                    .unwrap_or_default();
                let held = e
                    .pointer()
                    .and_then(|p| p.held())
                    .map(|id| self.object_name(id));
                (instruction, e.config().max_steps, held)
            }
            _ => unreachable!("the env is built from the episode"),
        };
        let result = self.result();
        let steps = result.steps;
        let done = self.done();
        Hud {
            task: self.header.task,
            episode_id: self.episode.episode_id().to_string(),
            instruction,
            steps,
            max_steps,
            done,
            held,
            target: self.target(),
            message: self.facts.pointer.as_ref().map(|p| self.describe(p)),
            collided: self.facts.collided,
            result: done.then_some(result),
        }
    }

    /// The first-person view at `width` × `height` as RGBA, with the object
    /// a grab would take outlined and tinted (the paper's client drew a box
    /// around it).
    pub fn frame_rgba(&self, width: u32, height: u32) -> Result<Vec<u8>, ClientError> {
        let sensor = self.view_sensor(width, height);
        let obs = match &self.env {
            TaskEnv::ObjectNav(e) => e.observations_with(&sensor)?,
            TaskEnv::PickPlace(e) => e.observations_with(&sensor)?,
        };
        let rgb = obs.rgb.unwrap_or_default();
        let ids = obs.semantic.unwrap_or_default();
        let mark = self.target().filter(|t| t.in_reach).map(|t| t.instance_id);
        let (w, h) = (width as usize, height as usize);
        let mut out = Vec::with_capacity(w * h * 4);
        for (i, p) in rgb.iter().enumerate() {
            let mut c = *p;
            if let Some(id) = mark
                && ids.get(i) == Some(&id)
            {
                let (x, y) = (i % w, i / w);
                let other = |j: usize| ids.get(j) != Some(&id);
                let edge = x == 0
                    || y == 0
                    || x + 1 == w
                    || y + 1 == h
                    || other(i - 1)
                    || other(i + 1)
                    || other(i - w)
                    || other(i + w);
                c = if edge {
                    [255, 214, 0]
                } else {
                    [
                        ((u16::from(c[0]) + 255) / 2) as u8,
                        ((u16::from(c[1]) + 214) / 2) as u8,
                        c[2] / 2,
                    ]
                };
            }
            out.extend_from_slice(&[c[0], c[1], c[2], 255]);
        }
        Ok(out)
    }

    /// The next chunk to upload, if one is due: every [`STEPS_PER_CHUNK`]
    /// steps, and everything left (marked last) once the episode is over.
    pub fn take_chunk(&mut self) -> Option<Chunk> {
        if self.last_cut {
            return None;
        }
        let pending = self.steps.len() - self.cut;
        let done = self.done();
        if pending == 0 && !done {
            return None;
        }
        let n = if done {
            pending.min(STEPS_PER_CHUNK)
        } else if pending >= STEPS_PER_CHUNK {
            STEPS_PER_CHUNK
        } else {
            return None;
        };
        let last = done && n == pending;
        let chunk = Chunk {
            format: CHUNK_FORMAT.into(),
            header: self.header.clone(),
            seq: self.next_seq,
            first_step: self.cut as u32,
            last,
            steps: self.steps[self.cut..self.cut + n].to_vec(),
        };
        self.cut += n;
        self.next_seq += 1;
        self.last_cut = last;
        Some(chunk)
    }
}

/// What a native replay of a recording found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verification {
    /// The recording.
    pub recording_id: String,
    /// Steps replayed, every one as recorded (step 0 included).
    pub steps: usize,
    /// Habitat's measures at the end.
    pub result: EpisodeResult,
    /// Whether the recording ends with the episode over.
    pub finished: bool,
}

/// Replays `recording` natively on `ctx` and requires every step to come
/// out as recorded, bit for bit (timestamps aside): what lets the server
/// trust a browser's recording without trusting the browser. The scene must
/// be the one the recording names (`hashes` are the scene's and navmesh's
/// digests here).
pub fn verify(
    ctx: &SceneContext,
    hashes: &crate::assets::AssetHashes,
    recording: &Recording,
) -> Result<Verification, ClientError> {
    let h = &recording.header;
    if h.scene_sha256 != hashes.scene_sha256 || h.navmesh_sha256 != hashes.navmesh_sha256 {
        return Err(ClientError::input(
            format!("recording {}", h.recording_id),
            format!(
                "was made on scene {} / navmesh {}, not on this scene's {} / {}",
                &h.scene_sha256[..12],
                &h.navmesh_sha256[..12],
                &hashes.scene_sha256[..12],
                &hashes.navmesh_sha256[..12]
            ),
        ));
    }
    let mut s = Session::start(ctx, &recording.episode, h.clone())?;
    s.replay(recording.steps())?;
    let m = s.result();
    Ok(Verification {
        recording_id: h.recording_id.clone(),
        steps: s.steps.len(),
        result: m,
        finished: s.done(),
    })
}

/// The first place `have` (replayed) differs from `want` (recorded), in
/// words; with `exact` false, fields only the replay has are ignored.
fn difference(path: &str, have: &Value, want: &Value, exact: bool) -> Option<String> {
    let at = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    let show = |v: &Value| {
        let s = v.to_string();
        if s.chars().count() > 200 {
            format!("{}...", s.chars().take(200).collect::<String>())
        } else {
            s
        }
    };
    match (have, want) {
        (Value::Object(h), Value::Object(w)) => {
            for (k, wv) in w {
                match h.get(k) {
                    Some(hv) => {
                        if let Some(d) = difference(&at(k), hv, wv, exact) {
                            return Some(d);
                        }
                    }
                    None if wv.is_null() => {}
                    None => {
                        return Some(format!(
                            "{} was recorded as {} but replays absent",
                            at(k),
                            show(wv)
                        ));
                    }
                }
            }
            if exact {
                for (k, hv) in h {
                    if !w.contains_key(k) && !hv.is_null() {
                        return Some(format!(
                            "{} replays as {} but was not recorded",
                            at(k),
                            show(hv)
                        ));
                    }
                }
            }
            None
        }
        (Value::Array(h), Value::Array(w)) if h.len() == w.len() => h
            .iter()
            .zip(w)
            .enumerate()
            .find_map(|(i, (hv, wv))| difference(&at(&i.to_string()), hv, wv, exact)),
        (Value::Number(h), Value::Number(w)) if same_number(h, w) => None,
        _ if have == want => None,
        _ => Some(format!(
            "{} replays as {} but was recorded as {}",
            if path.is_empty() { "the step" } else { path },
            show(have),
            show(want)
        )),
    }
}

/// Whether two JSON numbers are the same value: integers exactly, other
/// numbers as `f64` (0 and -0 alike).
fn same_number(a: &serde_json::Number, b: &serde_json::Number) -> bool {
    match (a.as_i64(), b.as_i64(), a.as_u64(), b.as_u64()) {
        (Some(x), Some(y), _, _) => x == y,
        (_, _, Some(x), Some(y)) => x == y,
        _ => a.as_f64() == b.as_f64(),
    }
}
