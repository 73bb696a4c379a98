//! The crate's error type.

use homeseek_nav::NavError;
use homeseek_physics::PhysicsError;
use homeseek_render::RenderError;
use thiserror::Error;

/// What can go wrong running a task, reading a dataset or generating episodes.
#[derive(Debug, Error)]
pub enum TaskError {
    /// An action id or name the task's action space does not have.
    #[error("unknown action {action} for {task} (valid: {valid})")]
    UnknownAction {
        /// The task ("objectnav" or "pickplace").
        task: &'static str,
        /// The id or name given.
        action: String,
        /// The valid ids and names.
        valid: String,
    },
    /// An episode names a scene that was not provided.
    #[error("episode {episode}: scene {scene} is missing ({detail})")]
    MissingScene {
        /// The episode id.
        episode: String,
        /// The scene id it names.
        scene: String,
        /// Where it was looked for.
        detail: String,
    },
    /// A category name no table knows, or one the scene does not hold.
    #[error("episode {episode}: {problem}")]
    Category {
        /// The episode id (or "dataset").
        episode: String,
        /// What is wrong.
        problem: String,
    },
    /// A dataset file that is not valid gzip or JSON, or breaks the schema.
    #[error("dataset {what}: {problem}")]
    Dataset {
        /// Which file or part.
        what: String,
        /// The problem.
        problem: String,
    },
    /// An episode that breaks a rule (a NaN start, no goals, ...).
    #[error("episode {episode}: {problem}")]
    InvalidEpisode {
        /// The episode id.
        episode: String,
        /// The problem.
        problem: String,
    },
    /// A configuration value out of range.
    #[error("invalid task config: {0}")]
    Config(String),
    /// Episode generation gave up.
    #[error("episode generation for {scene}: {problem}")]
    Generation {
        /// The scene.
        scene: String,
        /// Why it gave up.
        problem: String,
    },
    /// The env was stepped before `reset` or after the episode ended.
    #[error("{0}")]
    Lifecycle(&'static str),
    /// A navigation query failed.
    #[error(transparent)]
    Nav(#[from] NavError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// Physics failed.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// A scene query failed.
    #[error(transparent)]
    Geometry(#[from] homeseek_geometry::GeometryError),
}
