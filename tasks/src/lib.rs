//! # homeseek-tasks
//!
//! ObjectNav and Pick-and-Place on homeseek's simulator crates: Habitat's
//! action spaces, GPS and compass, measures (DistanceToGoal, Success, SPL,
//! SoftSPL, Collisions) and the paper's behaviour metrics, episodes and
//! Habitat's json.gz datasets, episode generation, demonstrators and the
//! `Env` that composes scene, navmesh, physics and renderer.

mod action;
mod behavior;
mod demo;
mod env;
mod episode;
mod error;
mod explorer;
mod generate;
mod inflection;
mod measures;
mod pickplace;
mod pickplace_env;
mod replay;
mod sensors;

pub use action::{Action, OBJECTNAV_ACTIONS, PICKPLACE_ACTIONS, TaskKind};
pub use behavior::{
    Beeline, GoalRoomTime, OccupancyCoverage, PanoramicTurns, Peeks, SightCoverage, TopDownMap,
    exhaustive_search, locobot_seconds,
};
pub use demo::{Demonstration, shortest_path_demo};
pub use env::{
    AgentPose, Env, EpisodeMetrics, Observations, SceneContext, SensorConfig, StepResult,
    TaskConfig,
};
pub use episode::{
    AgentStateRecord, DatasetLimits, EpisodeInfo, ObjectGoal, ObjectNavDataset, ObjectNavEpisode,
    ObjectStateRecord, ReplayStep, SCHEMA_VERSION, ViewPoint,
};
pub use error::TaskError;
pub use explorer::{Explorer, room_prior};
pub use generate::{
    ObjectNavGenParams, objectnav_dataset, objectnav_episode, ratio_sample_rate, scene_goals,
    view_points,
};
pub use inflection::{TrainingSequence, inflection_coefficient, replay_labels, training_sequence};
pub use measures::{Collisions, DistanceToGoal, Measure, SoftSpl, Spl, StepInfo, Success};
pub use pickplace::{
    INSTRUCTION_TOKENS, Instruction, PickPlaceDataset, PickPlaceEpisode, PickPlaceGenParams,
    PickPlaceObject, instruction_text, instruction_tokens, instruction_vocabulary,
    pickplace_dataset,
};
pub use pickplace_env::{
    DROP_ISLAND_RADIUS, PickPlaceDemonstration, PickPlaceEnv, PickPlaceMetrics, PickPlaceStep,
    pickplace_shortest_path_demo,
};
pub use replay::{
    Divergence, PickPlaceReplayReport, ReplayReport, replay_objectnav, replay_pickplace,
};
pub use sensors::{compass, gps, heading};
