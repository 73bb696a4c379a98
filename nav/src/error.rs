//! The nav crate's error type.

use alloc::string::String;

/// What can go wrong building or querying a navmesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavError {
    /// The scene has no triangles.
    #[error("cannot build a navmesh: the scene has no triangles")]
    EmptyScene,
    /// The scene has triangles but no surface an agent can stand on.
    #[error(
        "cannot build a navmesh: no walkable surface (slope <= {max_slope_deg} deg, clearance >= {agent_height} m)"
    )]
    NoWalkableSurface {
        /// The settings' maximum slope.
        max_slope_deg: f32,
        /// The settings' agent height.
        agent_height: f32,
    },
    /// Settings out of range (the message says which).
    #[error("invalid navmesh settings: {0}")]
    InvalidSettings(String),
    /// The input mesh is broken (the message says how).
    #[error("invalid scene mesh: {0}")]
    InvalidMesh(String),
    /// A Recast stage failed (the message names it).
    #[error("navmesh build failed in {stage}: {message}")]
    Build {
        /// The Recast stage.
        stage: &'static str,
        /// What it reported.
        message: String,
    },
    /// A query was given a non-finite input.
    #[error("{what} is not finite")]
    NotFinite {
        /// What the input was (for example `"point"`).
        what: &'static str,
    },
    /// A navmesh file is damaged (the message says where).
    #[error("corrupt navmesh file: {0}")]
    Corrupt(String),
    /// The goal cannot be reached from the agent's position.
    #[error("the goal is unreachable from the agent's position")]
    Unreachable,
    /// The greedy follower found no action that makes progress.
    #[error("the greedy follower found no action that makes progress")]
    NoProgress,
    /// An island index that does not exist.
    #[error("island {island} does not exist (the navmesh has {count})")]
    NoSuchIsland {
        /// The index asked for.
        island: u32,
        /// How many islands there are.
        count: usize,
    },
}
