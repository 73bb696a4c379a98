//! # homeseek-physics
//!
//! A deterministic rigid-body world for homeseek scenes, on rapier3d with
//! `enhanced-determinism`: static architecture and furniture, dynamic
//! pickable objects, a cylinder test for the agent's moves, and the
//! magic-pointer grab and release of the paper's Pick-and-Place task with one
//! rule set for every caller.
//!
//! The crate does no I/O and reads no clock, so it runs in the browser
//! (wasm32) as it does on the server, with the same bits.
//!
//! ```
//! use homeseek_geometry::procgen::{generate_home, HomeParams};
//! use homeseek_physics::{AgentBody, PhysicsSettings, PhysicsWorld};
//! let scene = generate_home(&HomeParams::default(), 3).unwrap();
//! let world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default()).unwrap();
//! // A cylinder at the scene's centre, 10 m up, touches nothing.
//! let agent = AgentBody::default();
//! let far_up = homeseek_geometry::math::Point3::new(0.0, 10.0, 0.0);
//! assert_eq!(world.agent_collision(&agent, &far_up).unwrap(), None);
//! ```

mod agent;
mod error;
mod object;
mod placement;
mod pointer;
mod settings;
mod world;

pub use agent::AgentBody;
pub use error::PhysicsError;
pub use placement::{SupportPolygon, fit_footprint};
pub use pointer::{AnyLanding, DropBlocked, DropFilter, MagicPointer, PointerOutcome, PointerView};
pub use settings::PhysicsSettings;
pub use world::{ObjectSpec, ObjectState, PhysicsWorld, WorldHit};
