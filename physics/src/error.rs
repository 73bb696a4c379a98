//! The crate's error type.

use homeseek_geometry::InstanceId;
use thiserror::Error;

/// What went wrong building or changing a [`crate::PhysicsWorld`].
///
/// Every variant names the thing (an instance id, a setting) and the problem.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PhysicsError {
    /// A setting is out of range or not finite.
    #[error("invalid physics setting {name}: {problem}")]
    InvalidSettings {
        /// The setting's name.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// A pose, point or direction given to the world has a NaN or infinite component.
    #[error("{what} is not finite: {value}")]
    NotFinite {
        /// What was given (for example "spawn pose of object 12").
        what: String,
        /// Its value, printed.
        value: String,
    },
    /// A mass or density is zero, negative or not finite.
    #[error("object {instance_id}: mass must be positive and finite, got {mass}")]
    InvalidMass {
        /// The object.
        instance_id: InstanceId,
        /// The mass given (kg).
        mass: f32,
    },
    /// An object's shape has no volume and no usable points.
    #[error("object {instance_id}: degenerate shape ({problem})")]
    DegenerateShape {
        /// The object.
        instance_id: InstanceId,
        /// What is degenerate about it.
        problem: String,
    },
    /// An object would start inside static geometry or another object, even
    /// after the documented lift fix-up.
    #[error(
        "object {instance_id} starts inside {blocker} (still colliding after lifting it {lifted_m} m)"
    )]
    SpawnBlocked {
        /// The object.
        instance_id: InstanceId,
        /// What it collides with, described.
        blocker: String,
        /// How far it was lifted before giving up (metres).
        lifted_m: f32,
    },
    /// The instance id is already in use by another object of the world.
    #[error("instance id {0} is already used by another object")]
    DuplicateInstance(InstanceId),
    /// No dynamic object has this instance id.
    #[error("no dynamic object with instance id {0}")]
    UnknownObject(InstanceId),
    /// The static geometry could not be turned into a collider.
    #[error("static geometry of {what}: {problem}")]
    StaticGeometry {
        /// Which part of the scene.
        what: String,
        /// The problem.
        problem: String,
    },
}
