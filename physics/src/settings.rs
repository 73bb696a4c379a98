//! World settings: the tick, sub-steps and material defaults.

use crate::error::PhysicsError;

/// How the world is stepped and what objects are made of.
///
/// The defaults follow the paper: one [`PhysicsWorld::step`](crate::PhysicsWorld::step)
/// is a 50 ms tick (its `NO_OP` action and the browser's 20 Hz loop), split into
/// sub-steps so small objects stay stable and do not tunnel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsSettings {
    /// Length of one tick in seconds (0.05, the paper's 50 ms).
    pub tick: f32,
    /// Rapier steps per tick (4, so 12.5 ms each).
    pub substeps: u32,
    /// Gravity along Y in m/s² (−9.81).
    pub gravity: f32,
    /// Density of dynamic objects whose mass is not given, kg/m³ (400: mugs
    /// and books come out at a few hundred grams).
    pub density: f32,
    /// Friction coefficient of every collider (0.7).
    pub friction: f32,
    /// Restitution of every collider (0.05: household objects barely bounce).
    pub restitution: f32,
    /// Continuous collision detection on dynamic objects (on: a dropped mug
    /// moves farther than its own size in one sub-step).
    pub ccd: bool,
    /// Lift applied when an object starts inside something, per try (1 cm).
    pub spawn_lift_step: f32,
    /// Tries of that lift before [`PhysicsError::SpawnBlocked`] (10).
    pub spawn_lift_tries: u32,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            tick: 0.05,
            substeps: 4,
            gravity: -9.81,
            density: 400.0,
            friction: 0.7,
            restitution: 0.05,
            ccd: true,
            spawn_lift_step: 0.01,
            spawn_lift_tries: 10,
        }
    }
}

impl PhysicsSettings {
    /// Checks every field's range.
    ///
    /// ```
    /// use homeseek_physics::PhysicsSettings;
    /// assert!(PhysicsSettings::default().validate().is_ok());
    /// let bad = PhysicsSettings { substeps: 0, ..Default::default() };
    /// assert!(bad.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<(), PhysicsError> {
        let bad = |name: &'static str, problem: String| {
            Err(PhysicsError::InvalidSettings { name, problem })
        };
        if !(self.tick.is_finite() && self.tick > 0.0 && self.tick <= 1.0) {
            return bad("tick", format!("must be in (0, 1] s, got {}", self.tick));
        }
        if !(1..=64).contains(&self.substeps) {
            return bad(
                "substeps",
                format!("must be 1 to 64, got {}", self.substeps),
            );
        }
        if !self.gravity.is_finite() {
            return bad("gravity", format!("must be finite, got {}", self.gravity));
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad("density", format!("must be positive, got {}", self.density));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", format!("must be >= 0, got {}", self.friction));
        }
        if !(self.restitution.is_finite() && (0.0..=1.0).contains(&self.restitution)) {
            return bad(
                "restitution",
                format!("must be in [0, 1], got {}", self.restitution),
            );
        }
        if !(self.spawn_lift_step.is_finite() && self.spawn_lift_step >= 0.0) {
            return bad(
                "spawn_lift_step",
                format!("must be >= 0, got {}", self.spawn_lift_step),
            );
        }
        Ok(())
    }
}
