//! The keyboard as Habitat-Web's people knew it, and the task's tick.
//!
//! The page forwards key presses and releases and calls [`Controls::tick`]
//! at [`tick_ms`]; which key means which action, how a held key repeats and
//! how a quick tap is never lost are decided here, in Rust, so the browser
//! and the tests run one rule.

use std::collections::VecDeque;

use homeseek_tasks::{Action, TaskKind};

/// A control key (by `KeyboardEvent.code`, so layouts do not matter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Key {
    /// W: move forward.
    Forward,
    /// S: move backward (Pick-and-Place).
    Backward,
    /// A or ←: turn left.
    TurnLeft,
    /// D or →: turn right.
    TurnRight,
    /// ↑: look up.
    LookUp,
    /// ↓: look down.
    LookDown,
    /// Space: grab or release (Pick-and-Place), once per press.
    GrabRelease,
}

impl Key {
    /// The key for a `KeyboardEvent.code` (`"KeyW"`, `"ArrowLeft"`, `"Space"`, ...).
    ///
    /// ```
    /// use homeseek_client::Key;
    /// assert_eq!(Key::from_code("KeyA"), Some(Key::TurnLeft));
    /// assert_eq!(Key::from_code("ArrowLeft"), Some(Key::TurnLeft));
    /// assert_eq!(Key::from_code("KeyQ"), None);
    /// ```
    pub fn from_code(code: &str) -> Option<Key> {
        Some(match code {
            "KeyW" => Key::Forward,
            "KeyS" => Key::Backward,
            "KeyA" | "ArrowLeft" => Key::TurnLeft,
            "KeyD" | "ArrowRight" => Key::TurnRight,
            "ArrowUp" => Key::LookUp,
            "ArrowDown" => Key::LookDown,
            "Space" => Key::GrabRelease,
            _ => return None,
        })
    }

    /// The action the key takes in `task`, if the task has it (ObjectNav
    /// has no backward move and no grab).
    pub fn action(self, task: TaskKind) -> Option<Action> {
        let a = match self {
            Key::Forward => Action::MoveForward,
            Key::Backward => Action::MoveBackward,
            Key::TurnLeft => Action::TurnLeft,
            Key::TurnRight => Action::TurnRight,
            Key::LookUp => Action::LookUp,
            Key::LookDown => Action::LookDown,
            Key::GrabRelease => Action::GrabRelease,
        };
        task.id(a).is_ok().then_some(a)
    }

    /// Whether holding the key repeats its action (grab/release does not).
    pub fn repeats(self) -> bool {
        self != Key::GrabRelease
    }
}

/// The task's tick in milliseconds: ObjectNav about 7 actions a second
/// (Habitat-Web's `frameRate = 7`), Pick-and-Place 20 Hz with a physics tick
/// each.
///
/// ```
/// use homeseek_client::tick_ms;
/// use homeseek_tasks::TaskKind;
/// assert_eq!(tick_ms(TaskKind::PickPlace), 50);
/// assert_eq!(tick_ms(TaskKind::ObjectNav), 143);
/// ```
pub fn tick_ms(task: TaskKind) -> u32 {
    match task {
        TaskKind::ObjectNav => 143,
        TaskKind::PickPlace => 50,
    }
}

/// How many taps may wait for their tick; more are dropped, so a mashed
/// key cannot queue seconds of motion.
pub const QUEUE_LIMIT: usize = 8;

/// Held keys and taps waiting for a tick.
///
/// A press queues its action at once, so a tap shorter than a tick still
/// acts exactly once; a key held through a whole tick repeats its action
/// on every tick after that, the most recently pressed held key winning.
///
/// ```
/// use homeseek_client::{Controls, Key};
/// use homeseek_tasks::{Action, TaskKind};
/// let mut c = Controls::new(TaskKind::ObjectNav);
/// c.press(Key::Forward);
/// c.release(Key::Forward); // a tap between two ticks
/// assert_eq!(c.tick(), Some(Action::MoveForward));
/// assert_eq!(c.tick(), None);
/// c.press(Key::TurnLeft); // held: once for the press, then every tick
/// assert_eq!(c.tick(), Some(Action::TurnLeft));
/// assert_eq!(c.tick(), Some(Action::TurnLeft));
/// ```
#[derive(Clone, Debug)]
pub struct Controls {
    task: TaskKind,
    /// Held keys in press order, each with whether a tick has passed since
    /// its press (only then does it repeat).
    held: Vec<(Key, bool)>,
    queue: VecDeque<Action>,
}

impl Controls {
    /// No keys held, for `task`.
    pub fn new(task: TaskKind) -> Self {
        Controls {
            task,
            held: Vec::new(),
            queue: VecDeque::new(),
        }
    }

    /// A key went down. Returns whether the task uses it. The operating
    /// system's auto-repeat presses of a held key are ignored: the tick
    /// repeats it.
    pub fn press(&mut self, key: Key) -> bool {
        let Some(action) = key.action(self.task) else {
            return false;
        };
        if self.held.iter().any(|(k, _)| *k == key) {
            return true;
        }
        self.held.push((key, false));
        if self.queue.len() < QUEUE_LIMIT {
            self.queue.push_back(action);
        }
        true
    }

    /// A key went up.
    pub fn release(&mut self, key: Key) {
        self.held.retain(|(k, _)| *k != key);
    }

    /// Every key released, the queue emptied (the window lost focus).
    pub fn clear(&mut self) {
        self.held.clear();
        self.queue.clear();
    }

    /// The action of this tick, if any: a queued tap first, else the latest
    /// held repeating key that was already held at the previous tick.
    pub fn tick(&mut self) -> Option<Action> {
        let action = self.queue.pop_front().or_else(|| {
            self.held
                .iter()
                .rev()
                .find(|(k, armed)| *armed && k.repeats())
                .and_then(|(k, _)| k.action(self.task))
        });
        for (_, armed) in &mut self.held {
            *armed = true;
        }
        action
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objectnav_ignores_the_pick_and_place_keys() {
        let mut c = Controls::new(TaskKind::ObjectNav);
        assert!(!c.press(Key::Backward));
        assert!(!c.press(Key::GrabRelease));
        assert_eq!(c.tick(), None);
        let mut p = Controls::new(TaskKind::PickPlace);
        assert!(p.press(Key::GrabRelease));
        assert_eq!(p.tick(), Some(Action::GrabRelease));
        // Held, grab/release does not repeat.
        assert_eq!(p.tick(), None);
        assert_eq!(p.tick(), None);
    }

    #[test]
    fn taps_within_one_tick_each_act_once_in_order() {
        let mut c = Controls::new(TaskKind::ObjectNav);
        for k in [Key::Forward, Key::TurnLeft, Key::Forward] {
            c.press(k);
            c.release(k);
        }
        assert_eq!(c.tick(), Some(Action::MoveForward));
        assert_eq!(c.tick(), Some(Action::TurnLeft));
        assert_eq!(c.tick(), Some(Action::MoveForward));
        assert_eq!(c.tick(), None);
    }

    #[test]
    fn auto_repeat_keydowns_do_not_queue_more() {
        let mut c = Controls::new(TaskKind::ObjectNav);
        for _ in 0..20 {
            c.press(Key::Forward);
        }
        let acted: usize = (0..3).filter(|_| c.tick().is_some()).count();
        // Press, then a repeat on each later tick: one per tick, no backlog.
        assert_eq!(acted, 3);
        c.release(Key::Forward);
        assert_eq!(c.tick(), None);
    }

    #[test]
    fn the_queue_is_bounded() {
        let mut c = Controls::new(TaskKind::ObjectNav);
        for _ in 0..50 {
            c.press(Key::TurnRight);
            c.release(Key::TurnRight);
        }
        let n = std::iter::from_fn(|| c.tick()).count();
        assert_eq!(n, QUEUE_LIMIT);
    }

    #[test]
    fn the_latest_held_key_wins_and_releasing_it_returns_to_the_other() {
        let mut c = Controls::new(TaskKind::ObjectNav);
        c.press(Key::Forward);
        assert_eq!(c.tick(), Some(Action::MoveForward));
        c.press(Key::TurnLeft);
        assert_eq!(c.tick(), Some(Action::TurnLeft)); // its press
        assert_eq!(c.tick(), Some(Action::TurnLeft)); // its repeat
        c.release(Key::TurnLeft);
        assert_eq!(c.tick(), Some(Action::MoveForward));
        c.clear();
        assert_eq!(c.tick(), None);
    }
}
