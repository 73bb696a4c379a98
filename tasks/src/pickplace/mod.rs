//! Pick-and-Place ("place the mug on the counter"): episodes with
//! instructions in Habitat-Web's schema, their generation, the environment
//! on physics, and the shortest-path demonstrator.

mod demo;
mod env;
mod episode;

pub use demo::{PickPlaceDemonstration, pickplace_shortest_path_demo};
pub use env::{DROP_ISLAND_RADIUS, PickPlaceEnv, PickPlaceMetrics, PickPlaceStep};
pub use episode::{
    INSTRUCTION_TOKENS, Instruction, PickPlaceDataset, PickPlaceEpisode, PickPlaceGenParams,
    PickPlaceObject, instruction_text, instruction_tokens, instruction_vocabulary,
    pickplace_dataset,
};
