//! # homeseek-tasks
//!
//! ObjectNav and Pick-and-Place on homeseek's simulator crates: Habitat's
//! action spaces, GPS and compass, measures (DistanceToGoal, Success, SPL,
//! SoftSPL, Collisions) and the paper's behaviour metrics, episodes and
//! Habitat's json.gz datasets, episode generation, demonstrators and the
//! `Env` that composes scene, navmesh, physics and renderer.

mod action;
mod agent_run;
mod behavior;
mod env;
mod error;
mod frontier;
mod habitat_map;
mod inflection;
mod measures;
pub mod objectnav;
pub mod pickplace;
mod replay;
mod schema;
mod sensors;

pub use action::{Action, OBJECTNAV_ACTIONS, PICKPLACE_ACTIONS, TaskKind};
pub use behavior::{
    Beeline, GoalRoomTime, OccupancyCoverage, PanoramicTurns, Peeks, SightCoverage, TopDownMap,
    exhaustive_search, locobot_seconds,
};
pub use env::{AgentPose, Env, Observations, SceneContext, SensorConfig, TaskConfig, TaskEpisode};
pub use error::TaskError;
pub use habitat_map::{
    HABITAT_MAP_RESOLUTION, HabitatDrawing, HabitatGoal, HabitatMap, HabitatSightCoverage,
    habitat_line,
};
pub use inflection::{TrainingSequence, inflection_coefficient, replay_labels, training_sequence};
pub use measures::{Collisions, DistanceToGoal, Measure, SoftSpl, Spl, StepInfo, Success};
pub use objectnav::{
    Demonstration, Difficulty, EpisodeInfo, EpisodeMetrics, Explorer, ImitableExplorer,
    ImitableRun, Known, KnownMap, LookAround, ObjectGoal, ObjectNavDataset, ObjectNavEnv,
    ObjectNavEpisode, ObjectNavGenParams, RandomWalker, StepResult, ViewPoint, objectnav_dataset,
    objectnav_episode, ratio_sample_rate, room_prior, scene_goals, shortest_path_demo, view_points,
};
pub use pickplace::{
    DROP_ISLAND_RADIUS, HELD_OUT_PHRASINGS, INSTRUCTION_TOKENS, Instruction, InstructionSet,
    PHRASINGS, PickPlaceDataset, PickPlaceDemonstration, PickPlaceEnv, PickPlaceEpisode,
    PickPlaceExplorer, PickPlaceGenParams, PickPlaceMetrics, PickPlaceObject, PickPlaceStep,
    held_out_pair, held_out_phrasing, instruction_text, instruction_text_with, instruction_tokens,
    instruction_vocabulary, pickplace_dataset, pickplace_shortest_path_demo,
};
pub use replay::{Divergence, ReplayReport, replay};
pub use schema::{AgentStateRecord, DatasetLimits, ObjectStateRecord, ReplayStep, SCHEMA_VERSION};
pub use sensors::{compass, gps, heading};
