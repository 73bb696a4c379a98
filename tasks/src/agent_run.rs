//! What every task's running episode keeps of its agent: where it started,
//! where it is, its steps and STOP, the previous action, LoCoBot time and
//! the path-length ratio SPL needs. Both envs hold one, so the rules they
//! share (when an episode is over, what a step counts, what the GPS and
//! compass read) are written once.

use homeseek_geometry::math::{Point3, Rotation, yaw_of};

use crate::action::Action;
use crate::behavior::locobot_seconds;
use crate::env::{AgentPose, Observations, SensorConfig, TaskConfig, render_sensors};
use crate::error::TaskError;
use crate::schema::AgentStateRecord;
use crate::sensors::{compass, gps};

/// The agent's side of a running episode.
#[derive(Clone, Debug)]
pub(crate) struct AgentRun {
    /// The start, snapped to the navmesh (GPS origin).
    pub(crate) start: Point3,
    /// The start heading (compass origin).
    pub(crate) start_rotation: Rotation,
    /// Where the agent is.
    pub(crate) pose: AgentPose,
    /// Actions taken.
    pub(crate) steps: u32,
    /// Whether STOP was called.
    pub(crate) stop_called: bool,
    /// The previous action's id.
    pub(crate) previous_action: Option<u32>,
    /// LoCoBot time of the actions (s).
    pub(crate) locobot: f32,
}

impl AgentRun {
    /// At `start` (on the navmesh), facing `start_rotation`'s yaw, camera level.
    pub(crate) fn new(start: Point3, start_rotation: Rotation) -> AgentRun {
        AgentRun {
            start,
            start_rotation,
            pose: AgentPose {
                position: start,
                yaw: yaw_of(&start_rotation),
                tilt: 0.0,
            },
            steps: 0,
            stop_called: false,
            previous_action: None,
            locobot: 0.0,
        }
    }

    /// Over: STOP was called or the step limit reached.
    pub(crate) fn done(&self, config: &TaskConfig) -> bool {
        self.stop_called || self.steps >= config.max_steps
    }

    /// An error unless another step may be taken.
    pub(crate) fn check_running(&self, config: &TaskConfig) -> Result<(), TaskError> {
        if self.done(config) {
            return Err(TaskError::Lifecycle(
                "step called after the episode ended; call reset",
            ));
        }
        Ok(())
    }

    /// Counts an action (id `id`) once the body has moved: the step, STOP,
    /// the previous action and its LoCoBot time.
    pub(crate) fn count(&mut self, action: Action, id: u32, config: &TaskConfig) {
        if action == Action::Stop {
            self.stop_called = true;
        }
        self.steps += 1;
        self.previous_action = Some(id);
        self.locobot += locobot_seconds(action, config.turn_deg, config.forward_step);
    }

    /// Habitat's `gps`: `[forward, right]` from the start, in the start frame.
    pub(crate) fn gps(&self) -> [f32; 2] {
        gps(&self.start, &self.start_rotation, &self.pose.position)
    }

    /// Habitat's `compass`: the heading relative to the start.
    pub(crate) fn compass(&self) -> f32 {
        compass(&self.start_rotation, &self.pose.rotation())
    }

    /// What the agent senses now: the images `render` draws from its camera
    /// (only those `sensor` asks for), GPS, compass, the previous action,
    /// and the task's goal sensors (`objectgoal`, `instruction_tokens`).
    pub(crate) fn observations(
        &self,
        sensor: &SensorConfig,
        render: impl FnOnce(
            &homeseek_render::Camera,
            homeseek_render::Outputs,
        ) -> homeseek_render::Frame,
        objectgoal: u32,
        instruction_tokens: Vec<u32>,
    ) -> Result<Observations, TaskError> {
        let (rgb, depth, semantic) = render_sensors(sensor, &self.pose, render)?;
        Ok(Observations {
            size: [sensor.width, sensor.height],
            rgb,
            depth,
            semantic,
            gps: self.gps(),
            compass: self.compass(),
            objectgoal,
            instruction_tokens,
            previous_action: self.previous_action,
        })
    }

    /// The agent's state as a replay records it.
    pub(crate) fn state_record(&self) -> AgentStateRecord {
        AgentStateRecord::new(&self.pose.position, &self.pose.rotation())
    }
}
