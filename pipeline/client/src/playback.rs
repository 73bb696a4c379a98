//! Replay mode: a recording (a demonstration, a policy's trajectory from
//! `eval`, a participant's episode) stepped through the same [`Session`]
//! the participant played, each step checked against the recording, with
//! the first-person frame and the top-down map.

use homeseek_geometry::math::Point3;
use homeseek_tasks::SceneContext;

use crate::error::ClientError;
use crate::map::{Image, map_image};
use crate::recording::{EpisodeSpec, Recording};
use crate::session::{Hud, Session};

/// A recording being played back.
pub struct Playback<'a> {
    ctx: &'a SceneContext,
    recording: Recording,
    session: Session<'a>,
    goals: Vec<Point3>,
    exact: bool,
}

impl<'a> Playback<'a> {
    /// At the recording's start state. With `exact`, every replayed step
    /// must match the recording in every field (a client's recording);
    /// without, in the fields it has (a dataset's demonstration).
    pub fn new(
        ctx: &'a SceneContext,
        recording: Recording,
        exact: bool,
    ) -> Result<Playback<'a>, ClientError> {
        let mut session = Session::start(ctx, &recording.episode, recording.header.clone())?;
        if !exact {
            session.set_lenient();
        }
        let goals = match &recording.episode {
            EpisodeSpec::ObjectNav(e) => e.view_points(),
            EpisodeSpec::PickPlace(e) => {
                e.objects.iter().map(|o| Point3::from(o.position)).collect()
            }
        };
        let first = recording
            .steps()
            .first()
            .ok_or_else(|| ClientError::input("recording", "has no reference_replay steps"))?;
        // Step 0 must be the start state the session begins in.
        session.compare(0, first)?;
        Ok(Playback {
            ctx,
            recording,
            session,
            goals,
            exact,
        })
    }

    /// The step shown now (0 is the start state).
    pub fn position(&self) -> usize {
        self.session.steps().len() - 1
    }

    /// How many steps the recording has (the start state included).
    pub fn len(&self) -> usize {
        self.recording.steps().len()
    }

    /// Whether the recording has only its start state.
    pub fn is_empty(&self) -> bool {
        self.len() <= 1
    }

    /// Plays the next recorded step; false at the end. A step that does not
    /// replay as recorded is an error naming it and the field.
    pub fn advance(&mut self) -> Result<bool, ClientError> {
        let i = self.position() + 1;
        let Some(want) = self.recording.steps().get(i).cloned() else {
            return Ok(false);
        };
        self.session.step_as_recorded(i, &want)?;
        Ok(true)
    }

    /// Back to the start state.
    pub fn restart(&mut self) -> Result<(), ClientError> {
        self.session = Session::start(
            self.ctx,
            &self.recording.episode,
            self.recording.header.clone(),
        )?;
        if !self.exact {
            self.session.set_lenient();
        }
        Ok(())
    }

    /// Plays forward (or restarts and plays) to step `target`.
    pub fn seek(&mut self, target: usize) -> Result<(), ClientError> {
        let target = target.min(self.len() - 1);
        if target < self.position() {
            self.restart()?;
        }
        while self.position() < target {
            self.advance()?;
        }
        Ok(())
    }

    /// The HUD at the step shown.
    pub fn hud(&self) -> Hud {
        self.session.hud()
    }

    /// The session being replayed.
    pub fn session(&self) -> &Session<'a> {
        &self.session
    }

    /// The first-person frame at the step shown.
    pub fn frame_rgba(&self, width: u32, height: u32) -> Result<Vec<u8>, ClientError> {
        self.session.frame_rgba(width, height)
    }

    /// The top-down map with the path up to the step shown.
    pub fn map(&self) -> Image {
        let path: Vec<Point3> = self
            .session
            .steps()
            .iter()
            .filter_map(|s| s.agent_state.as_ref())
            .map(|a| Point3::from(a.position))
            .collect();
        let pose = self.session.pose();
        map_image(&self.ctx.map, &self.goals, &path, (pose.position, pose.yaw))
    }
}
