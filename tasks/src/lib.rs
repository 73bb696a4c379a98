//! # homeseek-tasks
//!
//! ObjectNav and Pick-and-Place on homeseek's simulator crates: Habitat's
//! action spaces, GPS and compass, measures (DistanceToGoal, Success, SPL,
//! SoftSPL, Collisions) and the paper's behaviour metrics, episodes and
//! Habitat's json.gz datasets, episode generation, demonstrators and the
//! `Env` that composes scene, navmesh, physics and renderer.

mod action;
mod behavior;
mod error;
mod measures;
mod sensors;

pub use action::{Action, OBJECTNAV_ACTIONS, PICKPLACE_ACTIONS, TaskKind};
pub use behavior::{
    Beeline, GoalRoomTime, OccupancyCoverage, PanoramicTurns, Peeks, SightCoverage, TopDownMap,
    exhaustive_search, locobot_seconds,
};
pub use error::TaskError;
pub use measures::{Collisions, DistanceToGoal, Measure, SoftSpl, Spl, StepInfo, Success};
pub use sensors::{compass, gps, heading};
