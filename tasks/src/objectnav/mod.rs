//! ObjectNav ("find a chair"): episodes and datasets in Habitat's schema,
//! episode generation by the MP3D generator's rules, the environment, and
//! the shortest-path and human-like explorer demonstrators.

mod demo;
mod difficulty;
mod env;
mod episode;
mod explorer;
mod generate;
mod imitable;
mod walker;

pub use demo::{Demonstration, shortest_path_demo};
pub use difficulty::Difficulty;
pub use env::{EpisodeMetrics, ObjectNavEnv, StepResult};
pub use episode::{EpisodeInfo, ObjectGoal, ObjectNavDataset, ObjectNavEpisode, ViewPoint};
pub use explorer::{Explorer, room_prior};
pub use generate::{
    ObjectNavGenParams, objectnav_dataset, objectnav_episode, ratio_sample_rate, scene_goals,
    view_points,
};
pub use imitable::{ImitableExplorer, ImitableRun, Known, KnownMap, LookAround};
pub use walker::RandomWalker;
