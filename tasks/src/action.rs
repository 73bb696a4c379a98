//! The two tasks' discrete actions, with Habitat's ids and names.

use crate::error::TaskError;

/// Every action either task knows, named as in Habitat's datasets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Action {
    /// End the episode.
    Stop,
    /// Move forward (0.25 m ObjectNav, 0.15 m Pick-and-Place).
    MoveForward,
    /// Turn left (30° / 5°).
    TurnLeft,
    /// Turn right (30° / 5°).
    TurnRight,
    /// Tilt the camera up (30° / 5°).
    LookUp,
    /// Tilt the camera down (30° / 5°).
    LookDown,
    /// Grab the object under the crosshair, or release the held one.
    GrabRelease,
    /// Move backward (Pick-and-Place only).
    MoveBackward,
    /// Step physics for one 50 ms tick (Pick-and-Place only).
    NoOp,
}

impl Action {
    /// Habitat's name (`"MOVE_FORWARD"`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            Action::Stop => "STOP",
            Action::MoveForward => "MOVE_FORWARD",
            Action::TurnLeft => "TURN_LEFT",
            Action::TurnRight => "TURN_RIGHT",
            Action::LookUp => "LOOK_UP",
            Action::LookDown => "LOOK_DOWN",
            Action::GrabRelease => "GRAB_RELEASE",
            Action::MoveBackward => "MOVE_BACKWARD",
            Action::NoOp => "NO_OP",
        }
    }

    /// Whether it turns the body.
    pub const fn is_turn(self) -> bool {
        matches!(self, Action::TurnLeft | Action::TurnRight)
    }
}

/// Which task's action space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TaskKind {
    /// ObjectNav: ids 0-5.
    ObjectNav,
    /// Pick-and-Place: ids 0-8.
    PickPlace,
}

/// ObjectNav's actions by id (Habitat's `ACTION_SPACE_CONFIG: v1`).
pub const OBJECTNAV_ACTIONS: [Action; 6] = [
    Action::Stop,
    Action::MoveForward,
    Action::TurnLeft,
    Action::TurnRight,
    Action::LookUp,
    Action::LookDown,
];

/// Pick-and-Place's actions by id (Habitat-Web's `pickplace_mp3d.yaml` order).
pub const PICKPLACE_ACTIONS: [Action; 9] = [
    Action::Stop,
    Action::MoveForward,
    Action::TurnLeft,
    Action::TurnRight,
    Action::LookUp,
    Action::LookDown,
    Action::GrabRelease,
    Action::MoveBackward,
    Action::NoOp,
];

impl TaskKind {
    /// `"objectnav"` or `"pickplace"`.
    pub const fn name(self) -> &'static str {
        match self {
            TaskKind::ObjectNav => "objectnav",
            TaskKind::PickPlace => "pickplace",
        }
    }

    /// The actions, by id.
    pub const fn actions(self) -> &'static [Action] {
        match self {
            TaskKind::ObjectNav => &OBJECTNAV_ACTIONS,
            TaskKind::PickPlace => &PICKPLACE_ACTIONS,
        }
    }

    fn valid(self) -> String {
        self.actions()
            .iter()
            .enumerate()
            .map(|(i, a)| format!("{i} {}", a.name()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The action with this id.
    ///
    /// ```
    /// use homeseek_tasks::{Action, TaskKind};
    /// assert_eq!(TaskKind::ObjectNav.action(1).unwrap(), Action::MoveForward);
    /// assert!(TaskKind::ObjectNav.action(6).is_err()); // GRAB_RELEASE is Pick-and-Place only
    /// assert_eq!(TaskKind::PickPlace.action(6).unwrap(), Action::GrabRelease);
    /// ```
    pub fn action(self, id: u32) -> Result<Action, TaskError> {
        self.actions()
            .get(id as usize)
            .copied()
            .ok_or_else(|| TaskError::UnknownAction {
                task: self.name(),
                action: format!("id {id}"),
                valid: self.valid(),
            })
    }

    /// The id of an action, if the task has it.
    pub fn id(self, action: Action) -> Result<u32, TaskError> {
        self.actions()
            .iter()
            .position(|&a| a == action)
            .map(|i| i as u32)
            .ok_or_else(|| TaskError::UnknownAction {
                task: self.name(),
                action: action.name().into(),
                valid: self.valid(),
            })
    }

    /// The action with this Habitat name.
    pub fn action_by_name(self, name: &str) -> Result<Action, TaskError> {
        self.actions()
            .iter()
            .copied()
            .find(|a| a.name() == name)
            .ok_or_else(|| TaskError::UnknownAction {
                task: self.name(),
                action: format!("{name:?}"),
                valid: self.valid(),
            })
    }
}
