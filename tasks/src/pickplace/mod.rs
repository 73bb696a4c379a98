//! Pick-and-Place ("place the mug on the counter"): episodes with
//! instructions in Habitat-Web's schema, their generation, the environment
//! on physics, the shortest-path demonstrator and the human-like explorer.

mod demo;
mod env;
mod episode;
mod explorer;

pub use demo::{PickPlaceDemonstration, pickplace_shortest_path_demo};
pub use env::{DROP_ISLAND_RADIUS, PickPlaceEnv, PickPlaceMetrics, PickPlaceStep};
pub use episode::{
    HELD_OUT_PHRASINGS, INSTRUCTION_TOKENS, Instruction, InstructionSet, PHRASINGS,
    PickPlaceDataset, PickPlaceEpisode, PickPlaceGenParams, PickPlaceObject, held_out_pair,
    held_out_phrasing, instruction_text, instruction_text_with, instruction_tokens,
    instruction_vocabulary, pickplace_dataset,
};
pub use explorer::PickPlaceExplorer;
