//! The agent's body for Pick-and-Place moves.

use homeseek_geometry::InstanceId;
use homeseek_geometry::math::{Point3, Pose, is_finite_point};
use rapier3d::prelude::SharedShape;

use crate::error::PhysicsError;
use crate::world::PhysicsWorld;

/// The agent as a vertical cylinder, contact-tested at a move's target
/// before the move is made (as the paper's client does).
///
/// The cylinder starts `step_clearance` above the agent's feet so the floor
/// (and things lower than a step, which the navmesh already handles) do not
/// count. The paper's client instead tests a full-height cylinder at several
/// small vertical offsets; one lifted cylinder gives the same answer on
/// flat floors with one test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentBody {
    /// Radius in metres (Habitat-Web's 0.18).
    pub radius: f32,
    /// Height in metres (Habitat-Web's 0.88).
    pub height: f32,
    /// Height of the cylinder's bottom above the feet (0.1 m).
    pub step_clearance: f32,
    /// Test against static geometry too (on). Callers that already keep the
    /// agent on a navmesh built from the same static geometry turn it off,
    /// so the test adds only what the navmesh does not know: dynamic objects.
    pub static_geometry: bool,
}

impl Default for AgentBody {
    fn default() -> Self {
        AgentBody {
            radius: 0.18,
            height: 0.88,
            step_clearance: 0.1,
            static_geometry: true,
        }
    }
}

impl PhysicsWorld {
    /// What the agent standing with its feet at `feet` would collide with:
    /// the lowest instance id among static parts and dynamic objects its
    /// cylinder overlaps, or `None` when the spot is free.
    ///
    /// Errors on a non-finite point or a body with a non-positive size.
    pub fn agent_collision(
        &self,
        agent: &AgentBody,
        feet: &Point3,
    ) -> Result<Option<InstanceId>, PhysicsError> {
        if !is_finite_point(feet) {
            return Err(PhysicsError::NotFinite {
                what: "agent position".into(),
                value: format!("{feet:?}"),
            });
        }
        let tall = agent.height - agent.step_clearance;
        if !(agent.radius.is_finite() && agent.radius > 0.0 && tall.is_finite() && tall > 0.0) {
            return Err(PhysicsError::InvalidSettings {
                name: "agent body",
                problem: format!(
                    "radius and height above the step clearance must be positive, got {agent:?}"
                ),
            });
        }
        let shape = SharedShape::cylinder(tall * 0.5, agent.radius);
        let center = Point3::new(feet.x, feet.y + agent.step_clearance + tall * 0.5, feet.z);
        let pose = Pose::from_parts(center.coords.into(), Default::default());
        if agent.static_geometry {
            Ok(self.overlap(shape.as_ref(), &pose, None))
        } else {
            Ok(self.overlap_dynamic(shape.as_ref(), &pose))
        }
    }
}
